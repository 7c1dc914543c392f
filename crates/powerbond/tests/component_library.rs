//! The component library (issue #15 section 2) against independent references: closed
//! forms, or the component's ODE written out by hand here and solved with a classic RK4.

use powerbond::compile::compile;
use powerbond::model::{build, read_model_str};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::f64::consts::PI;

/// Simulate a model text (sections after `[model]`) with tight tolerances.
fn run(body: &str, t_end: f64, dt_out: f64) -> SimResult {
    let text = format!("[model]\nname = \"t\"\n\n{body}");
    let spec = read_model_str("t.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let model = build(&spec).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let r = simulate(
        &sys,
        &SolverOptions {
            method: Method::Bdf,
            rtol: 1e-9,
            atol: vec![1e-12],
            t_end,
            dt_out,
            ..Default::default()
        },
    );
    if let Some(e) = &r.error {
        panic!("solver failed: {e}");
    }
    r
}

/// The error message of building a model text.
fn build_error(body: &str) -> String {
    let text = format!("[model]\nname = \"t\"\n\n{body}");
    match read_model_str("t.toml", &text).and_then(|s| build(&s)) {
        Ok(_) => panic!("model built, expected an error"),
        Err(e) => e.to_string(),
    }
}

fn col(r: &SimResult, name: &str) -> Vec<f64> {
    r.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// max |sim - exact| over the output instants with t >= from (NaN exact values skipped).
fn max_err(r: &SimResult, name: &str, from: f64, exact: impl Fn(f64) -> f64) -> f64 {
    r.t.iter()
        .zip(col(r, name))
        .filter(|(&t, _)| t >= from)
        .filter_map(|(&t, v)| {
            let x = exact(t);
            (!x.is_nan()).then(|| (v - x).abs())
        })
        .fold(0.0, f64::max)
}

/// Classic RK4 of `x' = f(t, x)` from 0 with step `h`, sampled at the times `ts`.
fn rk4(x0: &[f64], h: f64, ts: &[f64], f: impl Fn(f64, &[f64]) -> Vec<f64>) -> Vec<Vec<f64>> {
    let mut x = x0.to_vec();
    let mut t = 0.0;
    let mut out = Vec::new();
    for &target in ts {
        while t < target - 1e-12 {
            let dt = h.min(target - t);
            let k1 = f(t, &x);
            let xa: Vec<f64> = x.iter().zip(&k1).map(|(a, k)| a + 0.5 * dt * k).collect();
            let k2 = f(t + 0.5 * dt, &xa);
            let xb: Vec<f64> = x.iter().zip(&k2).map(|(a, k)| a + 0.5 * dt * k).collect();
            let k3 = f(t + 0.5 * dt, &xb);
            let xc: Vec<f64> = x.iter().zip(&k3).map(|(a, k)| a + dt * k).collect();
            let k4 = f(t + dt, &xc);
            for i in 0..x.len() {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += dt;
        }
        out.push(x.clone());
    }
    out
}

// ---------------------------------------------------------------- signal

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

// ---------------------------------------------------------------- mechanical

#[test]
fn mass_spring_damper_from_components_matches_the_closed_form() {
    // M x'' + b x' + k x = F (step at 0): underdamped closed form.
    let (m, b, k, f) = (2.0f64, 4.0, 200.0, 10.0);
    let r = run(
        r#"
[components]
m = { type = "mass", M = "2 kg" }
k = { type = "spring", k = "200 N/m" }
d = { type = "damper", b = "4 N*s/m" }
g = { type = "velocity_source", v = "0" }
f = { type = "force_source", F = "10 N" }
[bonds]
b1 = "f.a -> m.a"
b2 = "m.b -> k.a"
b3 = "k.b -> g.a"
b4 = "m.b -> d.a"
b5 = "d.b -> g.a"
[outputs]
x = "m.x"
F = "k.F"
"#,
        2.0,
        0.01,
    );
    let wn = (k / m).sqrt();
    let z = b / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    let exact = |t: f64| {
        f / k * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin()))
    };
    let e = max_err(&r, "x", 0.0, exact);
    assert!(e < 1e-7 * f / k, "x error {e}");
    let e = max_err(&r, "F", 0.0, |t| k * exact(t));
    assert!(e < 1e-6 * f, "spring force error {e}");
}

#[test]
fn rotational_chain_inertia_torsion_damper() {
    let (j, b, k, t0) = (0.5f64, 1.0, 50.0, 2.0);
    let r = run(
        r#"
[components]
j = { type = "inertia", J = "0.5 kg*m^2" }
k = { type = "torsion_spring", k = "50 N*m/rad" }
d = { type = "rotational_damper", b = "1 N*m*s/rad" }
g = { type = "speed_source", w = "0" }
t = { type = "torque_source", T = "2 N*m" }
[bonds]
b1 = "t.a -> j.a"
b2 = "j.b -> k.a"
b3 = "k.b -> g.a"
b4 = "j.b -> d.a"
b5 = "d.b -> g.a"
[outputs]
phi = "j.x"
"#,
        2.0,
        0.01,
    );
    let wn = (k / j).sqrt();
    let z = b / (2.0 * (k * j).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    let exact = |t: f64| {
        t0 / k * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin()))
    };
    let e = max_err(&r, "phi", 0.0, exact);
    assert!(e < 1e-7 * t0 / k, "angle error {e}");
}

#[test]
fn regularised_friction_matches_its_ode_by_rk4() {
    // M v' = F - (F_c + (F_s - F_c) exp(-(v/v_s)^2)) tanh(v / v_reg) - b v
    let (m, f, fc, fs, vs, bb, vr) = (1.0, 10.0, 4.0, 6.0, 0.05, 2.0, 1e-3);
    let r = run(
        r#"
[components]
m  = { type = "mass", M = "1 kg" }
fr = { type = "friction", F_c = "4 N", F_s = "6 N", v_s = "0.05 m/s", b = "2 N*s/m", v_reg = "1 mm/s" }
g  = { type = "velocity_source", v = "0" }
f  = { type = "force_source", F = "10 N" }
[bonds]
b1 = "f.a -> m.a"
b2 = "m.b -> fr.a"
b3 = "fr.b -> g.a"
[outputs]
v = "m.v"
"#,
        2.0,
        0.01,
    );
    let refs = rk4(&[0.0], 2e-6, &r.t, |_, x| {
        let v = x[0];
        let fr = (fc + (fs - fc) * (-(v / vs).powi(2)).exp()) * (v / vr).tanh() + bb * v;
        vec![(f - fr) / m]
    });
    let e = col(&r, "v")
        .iter()
        .zip(&refs)
        .map(|(a, b)| (a - b[0]).abs())
        .fold(0.0, f64::max);
    assert!(e < 1e-5, "v error {e}");
    // and it settles at the viscous-Coulomb balance (F - F_c) / b = 3 m/s
    // and it approaches the viscous-Coulomb balance (F - F_c) / b = 3 m/s with the
    // time constant M / b = 0.5 s (the Stribeck term has died out above 0.2 m/s)
    let vl = *col(&r, "v").last().unwrap();
    assert!((vl - 3.0).abs() < 0.06 && vl < 3.0, "final v {vl}");
}

#[test]
fn a_stuck_friction_contact_creeps_as_the_regularisation_predicts() {
    // Under F_a = 3 N < F_s = F_c = 6 N the body creeps at v = v_reg atanh(F_a / F_s).
    let r = run(
        r#"
[components]
m  = { type = "mass", M = "1 kg" }
fr = { type = "friction", F_c = "6 N", v_reg = "1 mm/s" }
g  = { type = "velocity_source", v = "0" }
f  = { type = "force_source", F = "3 N" }
[bonds]
b1 = "f.a -> m.a"
b2 = "m.b -> fr.a"
b3 = "fr.b -> g.a"
[outputs]
v = "m.v"
"#,
        0.5,
        0.01,
    );
    let v = *col(&r, "v").last().unwrap();
    let exact = 1e-3 * (0.5f64).atanh();
    assert!((v - exact).abs() < 1e-9, "creep {v} vs {exact}");
}

#[test]
fn end_stops_hold_the_body_at_the_stop_plus_the_penetration() {
    let r = run(
        r#"
[components]
m = { type = "mass", M = "1 kg", x_max = "0.1 m", k_stop = "1e5 N/m", c_stop = "2e3 N*s/m" }
h = { type = "hard_stop", x_max = "0.05 m", x_min = "-0.2 m", k_stop = "1e5 N/m", c_stop = "2e3 N*s/m" }
f = { type = "force_source", F = "100 N" }
f2 = { type = "force_source", F = "-50 N" }
m2 = { type = "mass", M = "1 kg" }
[bonds]
b1 = "f.a -> m.a"
b2 = "f2.a -> m2.a"
b3 = "m2.b -> h.a"
[outputs]
x = "m.x"
x2 = "m2.x"
F = "m.F_stop"
"#,
        2.0,
        0.01,
    );
    let x = *col(&r, "x").last().unwrap();
    assert!((x - (0.1 + 100.0 / 1e5)).abs() < 1e-7, "x at rest {x}");
    let f = *col(&r, "F").last().unwrap();
    assert!((f - 100.0).abs() < 1e-3, "stop force {f}");
    let x2 = *col(&r, "x2").last().unwrap();
    assert!((x2 - (-0.2 - 50.0 / 1e5)).abs() < 1e-7, "x2 at rest {x2}");
    // before reaching the stop the body moves freely: x = F t^2 / (2 M)
    let e = max_err(
        &r,
        "x",
        0.0,
        |t| {
            if t < 0.04 {
                50.0 * t * t
            } else {
                f64::NAN
            }
        },
    );
    assert!(e < 1e-8, "free flight {e}");
}

#[test]
fn lever_gear_and_rack_transform_force_and_motion() {
    // lever: F on a, mass M on b, n = L_b / L_a = 2: M v_b' = F / n -> v_b = F t / (n M).
    // gear n = 4: torque T on a, inertia J on b: J w_b' = n T.
    // rack r = 0.05 m: torque T on the pinion, mass M on the rack: M v' = T / r.
    let r = run(
        r#"
[components]
f  = { type = "force_source", F = "10 N" }
lv = { type = "lever", L_a = "0.1 m", L_b = "0.2 m" }
m  = { type = "mass", M = "5 kg" }
t  = { type = "torque_source", T = "2 N*m" }
gr = { type = "gear", n = 4 }
j  = { type = "inertia", J = "0.8 kg*m^2" }
t2 = { type = "torque_source", T = "0.5 N*m" }
rp = { type = "rack_pinion", r = "0.05 m" }
m2 = { type = "mass", M = "4 kg" }
[bonds]
b1 = "f.a -> lv.a"
b2 = "lv.b -> m.a"
b3 = "t.a -> gr.a"
b4 = "gr.b -> j.a"
b5 = "t2.a -> rp.a"
b6 = "rp.b -> m2.a"
[outputs]
v = "m.v"
w = "j.v"
v2 = "m2.v"
"#,
        1.0,
        0.1,
    );
    let e = max_err(&r, "v", 0.0, |t| 10.0 * t / (2.0 * 5.0));
    assert!(e < 1e-9, "lever {e}");
    let e = max_err(&r, "w", 0.0, |t| 4.0 * 2.0 * t / 0.8);
    assert!(e < 1e-9, "gear {e}");
    let e = max_err(&r, "v2", 0.0, |t| 0.5 / 0.05 * t / 4.0);
    assert!(e < 1e-9, "rack {e}");
}

#[test]
fn backlash_transmits_nothing_inside_the_play() {
    // a moves at 0.1 m/s; b (a mass) stays until the play 2 mm / 2 is taken up at
    // t = 0.01 s, then is carried along at 0.1 m/s.
    let r = run(
        r#"
[components]
s  = { type = "velocity_source", v = "0.1 m/s" }
bl = { type = "backlash", gap = "2 mm", k = "1e6 N/m", c = "2e3 N*s/m" }
m  = { type = "mass", M = "1 kg" }
[bonds]
b1 = "s.a -> bl.a"
b2 = "bl.b -> m.a"
[outputs]
x = "m.x"
v = "m.v"
"#,
        0.2,
        0.001,
    );
    let e = max_err(&r, "x", 0.0, |t| if t <= 0.01 { 0.0 } else { f64::NAN });
    assert!(e < 1e-12, "moved inside the play: {e}");
    let e = max_err(&r, "v", 0.1, |_| 0.1);
    assert!(e < 1e-6, "not carried along: {e}");
}

// ---------------------------------------------------------------- electrical

#[test]
fn rc_rl_and_current_source_circuits() {
    let r = run(
        r#"
[components]
vs = { type = "voltage_source", V = "12 V" }
r1 = { type = "resistor", R = "1 kOhm" }
c1 = { type = "capacitor", C = "10 uF" }
g  = { type = "ground" }
vs2 = { type = "voltage_source", V = "6 V" }
r2 = { type = "resistor", R = "3 Ohm" }
l2 = { type = "inductor", L = "30 mH" }
is = { type = "current_source", I = "2 mA" }
r3 = { type = "resistor", R = "500 Ohm" }
[bonds]
b1 = "vs.p -> r1.p"
b2 = "r1.n -> c1.p"
b3 = "c1.n -> g.p"
b4 = "vs.n -> g.p"
b5 = "vs2.p -> r2.p"
b6 = "r2.n -> l2.p"
b7 = "l2.n -> g.p"
b8 = "vs2.n -> g.p"
b9 = "is.p -> r3.p"
b10 = "r3.n -> g.p"
b11 = "is.n -> g.p"
[outputs]
vc = "c1.v"
il = "l2.i"
v3 = "is.v"
"#,
        0.05,
        0.0005,
    );
    let e = max_err(&r, "vc", 0.0, |t| 12.0 * (1.0 - (-t / 0.01).exp()));
    assert!(e < 1e-7, "RC {e}");
    let e = max_err(&r, "il", 0.0, |t| 2.0 * (1.0 - (-t * 100.0).exp()));
    assert!(e < 1e-8, "RL {e}");
    let e = max_err(&r, "v3", 0.0, |_| 1.0);
    assert!(e < 1e-9, "I R {e}");
}

#[test]
fn dc_motor_on_a_pwm_amplifier_matches_its_ode() {
    // L i' = d V_s - (R + R_on) i - k w,  J w' = k i - b w
    let (rr, l, k, j, b, vs, ron, d) = (2.0, 5e-3, 0.1, 2e-4, 1e-4, 24.0, 0.5, 0.6);
    let r = run(
        r#"
[components]
amp = { type = "pwm_amplifier", u = "0.6", V_s = "24 V", R_on = "0.5 Ohm" }
mot = { type = "dc_motor", R = "2 Ohm", L = "5 mH", k_t = "0.1 N*m/A", J = "2e-4 kg*m^2", b = "1e-4 N*m*s/rad" }
g   = { type = "ground" }
[bonds]
b1 = "amp.p -> mot.p"
b2 = "mot.n -> g.p"
b3 = "amp.n -> g.p"
[outputs]
i = "mot.i"
w = "mot.w"
"#,
        0.6,
        0.002,
    );
    let refs = rk4(&[0.0, 0.0], 1e-6, &r.t, |_, x| {
        vec![
            (d * vs - (rr + ron) * x[0] - k * x[1]) / l,
            (k * x[0] - b * x[1]) / j,
        ]
    });
    let (is, ws) = (col(&r, "i"), col(&r, "w"));
    for (n, x) in refs.iter().enumerate() {
        assert!(
            (is[n] - x[0]).abs() < 1e-5,
            "i at {}: {} vs {}",
            r.t[n],
            is[n],
            x[0]
        );
        assert!(
            (ws[n] - x[1]).abs() < 1e-4,
            "w at {}: {} vs {}",
            r.t[n],
            ws[n],
            x[1]
        );
    }
    // steady state w = k V / ((R + R_on) b + k^2)
    let w_ss = k * d * vs / ((rr + ron) * b + k * k);
    assert!((ws[ws.len() - 1] / w_ss - 1.0).abs() < 1e-3);
}

// ---------------------------------------------------------------- hydraulic

/// Pressure source -> component -> tank, with the fluid.
const FLUID: &str = "fluid = { type = \"fluid\" }\n";

#[test]
fn check_valve_opens_above_cracking_and_blocks_backwards() {
    // q = Cd A x sqrt(2/rho) sroot(dp), x = clamp((dp - p_c)/dp_o, 0, 1), ports held by
    // ideal sources: dp = 1.5 bar (half open), 5 bar (open), -5 bar (closed).
    let (cd, a, rho, dl) = (0.61, 1e-5, 867.0f64, 1e4f64);
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    for dp in [1.5e5, 5e5, -5e5] {
        let r = run(
            &format!(
                r#"
[components]
{FLUID}src = {{ type = "pressure_source", P = "{p_in} Pa" }}
cv  = {{ type = "check_valve", A_max = "10 mm^2", p_crack = "1 bar", dp_open = "1 bar" }}
tk  = {{ type = "tank" }}
[bonds]
b1 = "src.out -> cv.in"
b2 = "cv.out -> tk.in"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
q = "cv.q"
"#,
                p_in = dp
            ),
            0.01,
            0.01,
        );
        let x = ((dp - 1e5) / 1e5_f64).clamp(0.0, 1.0);
        let q = cd * a * x * (2.0 / rho).sqrt() * sroot(dp);
        let e = max_err(&r, "q", 0.0, |_| q);
        assert!(e < 1e-12 + 1e-9 * q.abs(), "dp {dp}: q error {e}");
    }
}

#[test]
fn four_three_valve_lands_laps_and_centres() {
    // Ports held at P = 100 bar, T = 0, A = 40 bar, B = 20 bar; spool order 0.
    let (cd, rho, dl) = (0.61f64, 867.0f64, 1e4f64);
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    let k = cd * (2.0 / rho).sqrt();
    let (pp, pa, pb) = (100e5, 40e5, 20e5);
    let w = PI * 6e-3;
    let leak = 1e-10;
    let case = |extra: &str, u: f64| {
        run(
            &format!(
                r#"
[components]
{FLUID}sp = {{ type = "pressure_source", P = "100 bar" }}
sa = {{ type = "pressure_source", P = "40 bar" }}
sb = {{ type = "pressure_source", P = "20 bar" }}
tk = {{ type = "tank" }}
v  = {{ type = "valve_4_3", u = "{u}", x_max = "1 mm" {extra} }}
[bonds]
b1 = "sp.out -> v.P"
b2 = "sa.out -> v.A"
b3 = "sb.out -> v.B"
b4 = "v.T -> tk.in"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
qa = "v.q_A"
qb = "v.q_B"
"#
            ),
            0.01,
            0.01,
        )
    };
    // critical centre, u = 0.5: x = 0.5 mm, P->A and B->T open, P->B and A->T leak only.
    let r = case("", 0.5);
    let x = 0.5e-3;
    let qa = k * (w * x + leak) * sroot(pp - pa) - k * leak * sroot(pa);
    let qb = k * leak * sroot(pp - pb) - k * (w * x + leak) * sroot(pb);
    assert!((col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(), "q_A");
    assert!((col(&r, "qb")[0] - qb).abs() < 1e-9 * qb.abs(), "q_B");
    // overlap 0.2 mm on every land: opening x - 0.2 mm.
    let r = case(", lap_PA = \"0.2 mm\"", 0.5);
    let qa = k * (w * 0.3e-3 + leak) * sroot(pp - pa) - k * leak * sroot(pa);
    assert!(
        (col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(),
        "overlap q_A"
    );
    // underlap 0.1 mm at u = 0: all four lands open 0.1 mm.
    let r = case(", lap_PA = \"-0.1 mm\"", 0.0);
    let o = w * 0.1e-3 + leak;
    let qa = k * o * (sroot(pp - pa) - sroot(pa));
    assert!(
        (col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(),
        "underlap q_A"
    );
    // float centre at u = 0: A and B to T through A_c = w x_max.
    let r = case(", centre = 3", 0.0);
    let ac = w * 1e-3;
    let qa = k * leak * (sroot(pp - pa) - sroot(pa)) - k * ac * sroot(pa);
    assert!((col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(), "float q_A");
    // first-order spool: x = x_ref (1 - exp(-t / tau)) (no rate limit)
    let r = run(
        r#"
[components]
fluid = { type = "fluid" }
v  = { type = "valve_4_3", u = "1", spool_order = 1, tau = "5 ms" }
sp = { type = "pressure_source", P = "100 bar" }
tk = { type = "tank" }
[bonds]
b1 = "sp.out -> v.P"
b2 = "v.T -> tk.in"
b3 = "v.A -> v.B"
[outputs]
x = "v.x"
"#,
        0.05,
        0.001,
    );
    let e = max_err(&r, "x", 0.0, |t| 1e-3 * (1.0 - (-t / 5e-3).exp()));
    assert!(e < 1e-10, "spool lag {e}");
}

#[test]
fn pump_into_a_volume_and_a_relief_poppet_at_rest() {
    // A pump at 150 rad/s (D = 1 cm^3/rad) fills a 1 L volume drained by a laminar
    // restriction: V/beta p' = D w - C_l p - p / R, closed form.
    let (d, w, cl, rr, v, beta) = (1e-6, 150.0, 1e-12, 1e11, 1e-3, 1.5e9);
    let r = run(
        &format!(
            r#"
[components]
{FLUID}m  = {{ type = "speed_source", w = "150 rad/s" }}
pu = {{ type = "pump", D = "1e-6 m^3", C_leak = "1e-12 m^3/(s*Pa)" }}
tk = {{ type = "tank" }}
vo = {{ type = "volume", V = "1 L", p_knee = "0 Pa" }}
rl = {{ type = "laminar_restriction", R = "1e11 Pa*s/m^3" }}
tk2 = {{ type = "tank" }}
[bonds]
b1 = "m.a -> pu.shaft"
b2 = "tk.in -> pu.in"
b3 = "pu.out -> vo.a"
b4 = "vo.a -> rl.a"
b5 = "rl.b -> tk2.in"
[outputs]
p = "vo.p"
T = "pu.T"
"#
        ),
        0.2,
        0.002,
    );
    let g = cl + 1.0 / rr;
    let p_ss = d * w / g;
    let tau = v / beta / g;
    let e = max_err(&r, "p", 0.0, |t| p_ss * (1.0 - (-t / tau).exp()));
    assert!(e < 1e-6 * p_ss, "pressure error {e} of {p_ss}");
    let e = max_err(&r, "T", 0.0, |t| d * p_ss * (1.0 - (-t / tau).exp()));
    assert!(e < 1e-6 * d * p_ss, "torque error {e}");
}

#[test]
fn relief_poppet_lift_at_rest_balances_the_spring() {
    // With 150 bar on a 100 bar poppet (d = 5 mm, k = 5e4 N/m): x = (dp - p_c) A_s / k.
    let r = run(
        &format!(
            r#"
[components]
{FLUID}src = {{ type = "pressure_source", P = "150 bar" }}
rv  = {{ type = "relief_valve_poppet" }}
tk  = {{ type = "tank" }}
[bonds]
b1 = "src.out -> rv.in"
b2 = "rv.out -> tk.in"
[outputs]
x = "rv.x"
q = "rv.q"
"#
        ),
        0.5,
        0.01,
    );
    let a_s = 0.25 * PI * 25e-6;
    let x = 50e5 * a_s / 5e4;
    let xl = *col(&r, "x").last().unwrap();
    assert!((xl / x - 1.0).abs() < 1e-6, "lift {xl} vs {x}");
    let dl = 1e4f64;
    let q = 0.61 * PI * 5e-3 * x * (2.0 / 867.0f64).sqrt() * 150e5
        / (150e5f64.powi(2) + dl * dl).powf(0.25);
    let ql = *col(&r, "q").last().unwrap();
    assert!((ql / q - 1.0).abs() < 1e-6, "flow {ql} vs {q}");
}

#[test]
fn double_rod_cylinder_moves_at_flow_over_area() {
    // Flow source 1 L/min into A, B to tank through a small laminar resistance:
    // the piston moves at v = Q / A_p (after the compression transient).
    let r = run(
        &format!(
            r#"
[components]
{FLUID}q  = {{ type = "flow_source", Q = "1 L/min" }}
c  = {{ type = "double_rod_cylinder", b = "0 N*s/m" }}
rl = {{ type = "laminar_restriction", R = "1e9 Pa*s/m^3" }}
tk = {{ type = "tank" }}
ps = {{ type = "pressure_sensor" }}
[bonds]
b1 = "q.out -> c.A"
b2 = "c.B -> rl.a"
b3 = "rl.b -> tk.in"
b4 = "ps.a -> c.A"
[outputs]
v = "c.v"
pa = "c.p_A"
ps = "ps.p"
"#
        ),
        0.5,
        0.01,
    );
    let a_p = 0.25 * PI * (0.05f64.powi(2) - 0.028f64.powi(2));
    let v = 1e-3 / 60.0 / a_p;
    let e = max_err(&r, "v", 0.3, |_| v);
    assert!(e < 1e-6 * v, "v error {e} of {v}");
    // p_A = p_B = R A_p v at steady state (no friction, no load)
    let p = 1e9 * a_p * v;
    let e = max_err(&r, "pa", 0.3, |_| p);
    assert!(e < 1e-4 * p, "p_A error {e} of {p}");
    let e = max_err(&r, "ps", 0.0, |t| {
        let i = (t / 0.01).round() as usize;
        col(&r, "pa")[i]
    });
    assert!(e < 1e-9, "pressure sensor");
}

#[test]
fn bad_parameters_name_the_instance_and_the_place() {
    let e = build_error("[components]\nm = { type = \"mass\", M = \"-1 kg\" }\n");
    assert!(
        e.contains("t.toml:5:") && e.contains("'m'") && e.contains("'M'"),
        "{e}"
    );
    let e = build_error("[components]\ns = { type = \"saturation\", u = \"t\", lo = 2, hi = 1 }\n");
    assert!(
        e.contains("t.toml:5:") && e.contains("'s'") && e.contains("'lo'"),
        "{e}"
    );
    let e = build_error(
        "[components]\nfluid = { type = \"fluid\" }\nv = { type = \"valve_4_3\", u = \"0\", centre = 7 }\n",
    );
    assert!(
        e.contains("t.toml:6:") && e.contains("'centre'") && e.contains("0, 1, 2, 3"),
        "{e}"
    );
}

/// The servovalve with its ports held: P = 100 bar, T = 0, A = 40 bar, B = 20 bar.
fn servovalve_run(fields: &str, t_end: f64, dt: f64) -> SimResult {
    run(
        &format!(
            r#"
[components]
{FLUID}sp = {{ type = "pressure_source", P = "100 bar" }}
sa = {{ type = "pressure_source", P = "40 bar" }}
sb = {{ type = "pressure_source", P = "20 bar" }}
tk = {{ type = "tank" }}
v  = {{ type = "servovalve", G_ST = "0 m^3/(s*Pa)", {fields} }}
[bonds]
b1 = "sp.out -> v.P"
b2 = "sa.out -> v.A"
b3 = "sb.out -> v.B"
b4 = "v.T -> tk.in"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
y = "v.y"
q_PA = "v.q_PA"
q_AT = "v.q_AT"
q_BT = "v.q_BT"
"#
        ),
        t_end,
        dt,
    )
}

#[test]
fn servovalve_lap_options_shift_the_lands() {
    let kv = (38e-3 / 60.0) / (70e5f64).sqrt() * 2f64.sqrt();
    let dl = 1e4f64;
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    // overlap 0.1 at u = 0.5, static coil and spool: P-A open 0.4, A-T closed.
    let r = servovalve_run(
        "u = \"0.5\", lap = 0.1, coil_order = 0, spool_order = 0",
        0.01,
        0.01,
    );
    let q = kv * 0.4 * sroot(60e5);
    assert!((col(&r, "q_PA")[0] - q).abs() < 1e-9 * q, "overlap q_PA");
    assert!(col(&r, "q_AT")[0].abs() < 1e-15, "overlap q_AT");
    // inside the dead band nothing flows
    let r = servovalve_run(
        "u = \"0.05\", lap = 0.1, coil_order = 0, spool_order = 0",
        0.01,
        0.01,
    );
    assert!(col(&r, "q_PA")[0].abs() < 1e-15 && col(&r, "q_BT")[0].abs() < 1e-15);
    // underlap 0.1 at u = 0: every land open 0.1
    let r = servovalve_run(
        "u = \"0\", lap = -0.1, coil_order = 0, spool_order = 0",
        0.01,
        0.01,
    );
    let q = kv * 0.1 * sroot(40e5);
    assert!((col(&r, "q_AT")[0] - q).abs() < 1e-9 * q, "underlap q_AT");
}

#[test]
fn servovalve_coil_and_spool_orders_and_the_input_clamp() {
    // first-order spool, no coil: y = u (1 - exp(-t / tau_V))
    let r = servovalve_run(
        "u = \"0.5\", coil_order = 0, spool_order = 1, tau_V = \"4 ms\"",
        0.05,
        0.0005,
    );
    let e = max_err(&r, "y", 0.0, |t| 0.5 * (1.0 - (-t / 4e-3).exp()));
    assert!(e < 1e-8, "first-order spool {e}");
    // coil (L/R = 1.25 ms) and a second lag of the same time constant, static spool:
    // y = u (1 - (1 + t / tau) exp(-t / tau))
    let r = servovalve_run("u = \"0.5\", coil_order = 2, spool_order = 0", 0.02, 0.0002);
    let tau = 0.05 / 40.0;
    let e = max_err(&r, "y", 0.0, |t| {
        0.5 * (1.0 - (1.0 + t / tau) * (-t / tau).exp())
    });
    assert!(e < 1e-8, "double coil lag {e}");
    // clamp on the input: u = 2 is limited to 1 before the amplifier and the spool is not
    // clamped, so the second-order step overshoots past 1 (zeta 0.48).
    let r = servovalve_run("u = \"2\", coil_order = 0, clamp_input = 1", 0.06, 0.0002);
    let (w, z) = (205.6f64, 0.48f64);
    let wd = w * (1.0 - z * z).sqrt();
    let step = |t: f64| {
        1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
    };
    let e = max_err(&r, "y", 0.0, step);
    assert!(e < 1e-7, "input clamp {e}");
    let peak = col(&r, "y").into_iter().fold(0.0, f64::max);
    assert!(peak > 1.15, "no overshoot past 1: {peak}");
}
