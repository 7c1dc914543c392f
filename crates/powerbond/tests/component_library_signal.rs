//! The component library (issue #15 section 2), signal blocks, against independent references:
//! closed forms, or the component's ODE written out by hand here and solved with a classic
//! RK4 (helpers in `common/`).

mod common;
use common::{col, max_err, rk4, run};
use std::f64::consts::PI;

#[test]
fn p_and_pi_controllers_on_an_integrator_plant() {
    // P: y' = K_p (r - y) -> y = r (1 - exp(-K_p t)).
    let r = run(
        r#"
[components]
c = { type = "p_controller", r = "0.5", y = "plant", K_p = 3 }
[signals]
plant = { type = "integrator", input = "c.u" }
[outputs]
y = "plant"
u = "c.u"
"#,
        2.0,
        0.01,
    );
    let e = max_err(&r, "y", 0.0, |t| 0.5 * (1.0 - (-3.0 * t).exp()));
    assert!(e < 1e-7, "P: y error {e}");
    // PI: y' = K_p (r - y) + K_i I, I' = r - y; by hand with RK4.
    let (kp, ki, rr) = (2.0, 5.0, 1.0);
    let r = run(
        r#"
[components]
c = { type = "pi_controller", r = "1", y = "plant", K_p = 2, K_i = 5 }
[signals]
plant = { type = "integrator", input = "c.u" }
[outputs]
y = "plant"
"#,
        3.0,
        0.01,
    );
    let refs = rk4(&[0.0, 0.0], 1e-4, &r.t, |_, x| {
        vec![kp * (rr - x[0]) + ki * x[1], rr - x[0]]
    });
    let ys = col(&r, "y");
    let e = ys
        .iter()
        .zip(&refs)
        .map(|(a, b)| (a - b[0]).abs())
        .fold(0.0, f64::max);
    assert!(e < 1e-6, "PI: y error {e}");
}

#[test]
fn pi_anti_windup_stops_the_integral_while_saturated() {
    // Plant y' = u with u limited to 0.1: the integral stops while u_raw > u_max and e > 0.
    let r = run(
        r#"
[components]
c = { type = "pi_controller", r = "1", y = "plant", K_p = 0, K_i = 10, u_max = 0.1 }
[signals]
plant = { type = "integrator", input = "c.u" }
[outputs]
y = "plant"
i = "c.integral"
"#,
        1.0,
        0.01,
    );
    // u_raw = 10 I reaches 0.1 at I = 0.01 (t = 0.01 s with e = 1 - y ~ 1), then I stays
    // at 0.01 while y ramps at 0.1 m/s: y = 0.1 t, I <= 0.0101.
    let imax = col(&r, "i").into_iter().fold(0.0, f64::max);
    assert!(imax < 0.0102, "integral wound up to {imax}");
    // (u ramps as 10 t for the first 0.01 s: y = 5 t^2 there, then 0.1 t - 5e-4)
    let e = max_err(&r, "y", 0.02, |t| 0.1 * t - 5e-4);
    assert!(e < 2e-5, "y error {e}");
}

#[test]
fn pid_controller_derivative_of_a_ramp() {
    // K_d = 1, T_f = 10 ms on e = a t: u = a (1 - exp(-t / T_f)).
    let (a, tf) = (0.3, 0.01);
    let r = run(
        r#"
[components]
c = { type = "pid_controller", r = "0.3 * t", y = "0", K_p = 0, K_d = 1, T_f = "10 ms" }
[signals]
dummy = { type = "integrator", input = "0" }
[outputs]
u = "c.u"
"#,
        0.1,
        0.001,
    );
    let e = max_err(&r, "u", 0.0, |t| a * (1.0 - (-t / tf).exp()));
    assert!(e < 1e-7, "u error {e}");
}

#[test]
fn lag_limited_integrator_rate_limiter() {
    let r = run(
        r#"
[components]
lag  = { type = "first_order_lag", u = "2", K = 1.5, tau = "0.2 s" }
int  = { type = "limited_integrator", u = "if(t < 1[s], 1, -1)", K = 2, y_min = -1, y_max = 1 }
rate = { type = "rate_limiter", u = "if(t < 0.1[s], 0, 1)", R_rise = 2, tau = "1 ms" }
[outputs]
lag = "lag.y"
int = "int.y"
rate = "rate.y"
"#,
        2.0,
        0.005,
    );
    let e = max_err(&r, "lag", 0.0, |t| 3.0 * (1.0 - (-t / 0.2).exp()));
    assert!(e < 1e-7, "lag error {e}");
    // limited integrator: 2t up to 1 at t = 0.5, held, then down at once from t = 1
    // (no wind-up), reaching -1 at t = 2.
    let e = max_err(&r, "int", 0.0, |t| {
        if t < 1.0 {
            (2.0 * t).min(1.0)
        } else {
            1.0 - 2.0 * (t - 1.0)
        }
    });
    assert!(e < 1e-6, "limited integrator error {e}");
    // rate limiter: ramp 2/s from t = 0.1 until 1 - y = R tau, then an exponential tail.
    let (rr, tau) = (2.0, 1e-3);
    let t1 = 0.1 + (1.0 - rr * tau) / rr;
    let e = max_err(&r, "rate", 0.0, |t| {
        if t <= 0.1 {
            0.0
        } else if t < t1 {
            rr * (t - 0.1)
        } else {
            1.0 - rr * tau * (-(t - t1) / tau).exp()
        }
    });
    assert!(e < 1e-6, "rate limiter error {e}");
}

#[test]
fn dead_zone_saturation_hysteresis_on_a_sine() {
    let r = run(
        r#"
[components]
dz  = { type = "dead_zone", u = "sin(2 * pi * 1[Hz] * t)", lo = -0.3, hi = 0.5 }
sat = { type = "saturation", u = "sin(2 * pi * 1[Hz] * t)", lo = -0.3, hi = 0.5 }
hy  = { type = "hysteresis", u = "sin(2 * pi * 1[Hz] * t)", u_on = 0.5, u_off = -0.5, y_on = 2, y_off = -1 }
[outputs]
dz = "dz.y"
sat = "sat.y"
hy = "hy.y"
"#,
        2.0,
        0.001,
    );
    let u = |t: f64| (2.0 * PI * t).sin();
    let e = max_err(&r, "dz", 0.0, |t| u(t) - u(t).clamp(-0.3, 0.5));
    assert!(e < 1e-12, "dead zone {e}");
    let e = max_err(&r, "sat", 0.0, |t| u(t).clamp(-0.3, 0.5));
    assert!(e < 1e-12, "saturation {e}");
    // Hysteresis: on when sin rises through 0.5 (t = 1/12 + k), off when it falls
    // through -0.5 (t = 7/12 + k); switches lag by tau_s ln 2 = 69 us. Skip 1 ms around
    // each switch.
    let exact = |t: f64| {
        let ph = t.fract();
        let near = |s: f64| (ph - s).abs() < 1e-3;
        if near(1.0 / 12.0) || near(7.0 / 12.0) {
            f64::NAN
        } else if t < 1.0 / 12.0 {
            -1.0
        } else if (1.0 / 12.0..7.0 / 12.0).contains(&ph) {
            2.0
        } else {
            -1.0
        }
    };
    let e = max_err(&r, "hy", 0.0, exact);
    assert!(e < 1e-12, "hysteresis {e}");
}

#[test]
fn lookup_tables_interpolate_linearly_and_bilinearly() {
    let r = run(
        r#"
[components]
l1 = { type = "lookup_1d", u = "t", x = [0, 1, 3], y = [1, 3, -1] }
l2 = { type = "lookup_2d", u = "t", v = "0.5 * t", x = [0, 1, 2], y = [0, 0.5, 1], z = [[0, 1, 2], [10, 12, 14], [20, 30, 40]] }
[signals]
dummy = { type = "integrator", input = "0" }
[outputs]
l1 = "l1.out"
l2 = "l2.out"
"#,
        4.0,
        0.01,
    );
    let interp = |xs: &[f64], ys: &[f64], v: f64| {
        if v <= xs[0] {
            return ys[0];
        }
        for k in 1..xs.len() {
            if v <= xs[k] {
                let a = (v - xs[k - 1]) / (xs[k] - xs[k - 1]);
                return ys[k - 1] + a * (ys[k] - ys[k - 1]);
            }
        }
        ys[ys.len() - 1]
    };
    let e = max_err(&r, "l1", 0.0, |t| {
        interp(&[0.0, 1.0, 3.0], &[1.0, 3.0, -1.0], t)
    });
    assert!(e < 1e-12, "lookup_1d {e}");
    let (xg, yg) = ([0.0, 1.0, 2.0], [0.0, 0.5, 1.0]);
    let z = [[0.0, 1.0, 2.0], [10.0, 12.0, 14.0], [20.0, 30.0, 40.0]];
    let bilinear = |u: f64, v: f64| {
        let u = u.clamp(0.0, 2.0);
        let v = v.clamp(0.0, 1.0);
        let i = if u >= 1.0 { 1 } else { 0 };
        let j = if v >= 0.5 { 1 } else { 0 };
        let a = (u - xg[i]) / (xg[i + 1] - xg[i]);
        let b = (v - yg[j]) / (yg[j + 1] - yg[j]);
        z[j][i] * (1.0 - a) * (1.0 - b)
            + z[j][i + 1] * a * (1.0 - b)
            + z[j + 1][i] * (1.0 - a) * b
            + z[j + 1][i + 1] * a * b
    };
    let e = max_err(&r, "l2", 0.0, |t| bilinear(t, 0.5 * t));
    assert!(e < 1e-9, "lookup_2d {e}");
}

#[test]
fn noise_source_is_deterministic_with_the_stated_mean_and_rms() {
    let body = |seed: u32| {
        format!(
            r#"
[components]
n = {{ type = "noise_source", sigma = 0.2, mean = 1, f_max = "50 Hz", n = 25, seed = {seed} }}
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
y = "n.y"
"#
        )
    };
    // One period is n / f_max = 0.5 s; sample it finely.
    let a = run(&body(7), 0.5, 1e-4);
    let b = run(&body(7), 0.5, 1e-4);
    let c = run(&body(8), 0.5, 1e-4);
    let (ya, yb, yc) = (col(&a, "y"), col(&b, "y"), col(&c, "y"));
    assert_eq!(ya, yb, "same seed, same signal");
    let diff = ya
        .iter()
        .zip(&yc)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(
        diff > 0.1,
        "different seeds give different signals ({diff})"
    );
    // Mean and RMS over the period (rectangle rule over a full period is exact for
    // trigonometric polynomials of lower degree than the number of samples).
    let m = ya.len() - 1;
    let mean = ya[..m].iter().sum::<f64>() / m as f64;
    let rms = (ya[..m].iter().map(|v| (v - 1.0).powi(2)).sum::<f64>() / m as f64).sqrt();
    assert!((mean - 1.0).abs() < 1e-9, "mean {mean}");
    assert!((rms - 0.2).abs() < 1e-9, "rms {rms}");
}
