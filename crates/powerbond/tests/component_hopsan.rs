//! The components added for the Hopsan comparisons (docs/validation.md), each against an
//! independent reference: `relief_valve_lag` against the closed form of its first-order
//! lag (below and at full opening) and against its steady characteristic solved by
//! bisection here; `variable_laminar_restriction` against `q = K dp` and the closed-form
//! discharge of a volume.

mod common;
use common::{build_error, col, run_tol};
use powerbond::sim::SimResult;

/// Simulate a model text (sections after `[model]`) at rtol 1e-10, atol 1e-14.
fn run(body: &str, t_end: f64, dt_out: f64) -> SimResult {
    run_tol(body, t_end, dt_out, 1e-10, 1e-14)
}

// Hopsan's defaults of HydraulicPressureReliefValve, with p_crack = 199 bar (gauge).
const K_CS: f64 = 1e-8;
const K_CF: f64 = 1e-8;
const Q_NOM: f64 = 1e-3;
const P_NOM: f64 = 7e6;
const P_CRACK: f64 = 199e5;
const TAU: f64 = 0.01;

/// The steady relative opening (unclamped) at the pressure drop `dp`.
fn y_ss(dp: f64) -> f64 {
    (dp - P_CRACK) / (Q_NOM / K_CS + dp.max(0.0) * Q_NOM / (K_CF * P_NOM))
}

/// A relief valve between two ideal pressures: `dp` across it.
fn relief_between(dp: f64) -> String {
    format!(
        r#"
[components]
hi = {{ type = "pressure_source", P = "{dp} Pa" }}
lo = {{ type = "tank" }}
rv = {{ type = "relief_valve_lag", p_crack = "{P_CRACK} Pa", q_nom = "{Q_NOM} m^3/s", tau = "{TAU} s" }}
[bonds]
b1 = "hi.out -> rv.in"
b2 = "rv.out -> lo.in"
[outputs]
y = "rv.y"
q = "rv.q"
yss = "rv.y_ss"
"#
    )
}

#[test]
fn relief_lag_opens_as_its_first_order_closed_form() {
    // Below full opening: y = y_ss (1 - exp(-t / tau)), q = y q_nom sqrt(dp / p_nom).
    let dp = P_CRACK + 2e5;
    let yss = y_ss(dp);
    assert!(yss > 0.0 && yss < 1.0, "y_ss {yss}");
    let r = run(&relief_between(dp), 0.1, 0.001);
    let (ys, qs) = (col(&r, "y"), col(&r, "q"));
    let (mut ey, mut eq) = (0.0f64, 0.0f64);
    for (i, &t) in r.t.iter().enumerate() {
        let y = yss * (1.0 - (-t / TAU).exp());
        ey = ey.max((ys[i] - y).abs());
        eq = eq.max((qs[i] - y * Q_NOM * (dp / P_NOM).sqrt()).abs());
    }
    assert!(ey < 1e-7 * yss.max(1e-3), "opening error {ey} (y_ss {yss})");
    assert!(eq < 1e-7 * Q_NOM, "flow error {eq}");
    assert!((col(&r, "yss")[5] - yss).abs() < 1e-12 * yss);
}

#[test]
fn relief_lag_stops_at_full_opening_and_stays_shut_below_cracking() {
    // y_ss > 1: the lag reaches 1 at t* = -tau ln(1 - 1 / y_ss) and holds it (no
    // wind-up); the flow is then the full-open orifice q_nom sqrt(dp / p_nom).
    let dp = P_CRACK + 80e5;
    let yss = y_ss(dp);
    assert!(yss > 1.0, "y_ss {yss}");
    let t_star = -TAU * (1.0 - 1.0 / yss).ln();
    let r = run(&relief_between(dp), 0.1, 0.0005);
    let (ys, qs) = (col(&r, "y"), col(&r, "q"));
    let mut e = 0.0f64;
    for (i, &t) in r.t.iter().enumerate() {
        let y = if t < t_star {
            yss * (1.0 - (-t / TAU).exp())
        } else {
            1.0
        };
        // the instant the stop is reached is located by the solver: skip one sample
        if (t - t_star).abs() > 0.001 {
            e = e.max((ys[i] - y).abs());
        }
        assert!(
            ys[i] <= 1.0 + 1e-12,
            "opening {} beyond full at t = {t}",
            ys[i]
        );
    }
    assert!(e < 1e-6, "opening error {e}");
    let q_full = Q_NOM * (dp / P_NOM).sqrt();
    assert!((qs.last().unwrap() - q_full).abs() < 1e-9 * q_full);
    // Below cracking the steady opening is negative: the valve stays shut.
    let r = run(&relief_between(P_CRACK - 5e5), 0.05, 0.001);
    assert!(col(&r, "y").iter().all(|&y| y == 0.0));
    assert!(col(&r, "q").iter().all(|&q| q.abs() < 1e-15));
}

#[test]
fn relief_lag_holds_the_pressure_its_characteristic_gives() {
    // A flow source Q into a volume guarded by the valve: at rest Q = q(p), q(p) =
    // y_ss(p) q_nom sqrt(p / p_nom), solved here by bisection.
    let q_in = 4e-4;
    let q_of = |p: f64| y_ss(p).clamp(0.0, 1.0) * Q_NOM * (p / P_NOM).sqrt();
    let (mut lo, mut hi) = (P_CRACK, P_CRACK + 100e5);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if q_of(mid) > q_in {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let p_ref = 0.5 * (lo + hi);
    let r = run(
        &format!(
            r#"
[components]
fluid = {{ type = "fluid", beta = "1e9 Pa" }}
src = {{ type = "flow_source", Q = "{q_in} m^3/s" }}
vol = {{ type = "volume", V = "1e-3 m^3", p0 = "{p0} Pa" }}
rv = {{ type = "relief_valve_lag", p_crack = "{P_CRACK} Pa", q_nom = "{Q_NOM} m^3/s", tau = "{TAU} s" }}
tank = {{ type = "tank" }}
[bonds]
b1 = "src.out -> vol.a"
b2 = "vol.a -> rv.in"
b3 = "rv.out -> tank.in"
[outputs]
p = "vol.p"
q = "rv.q"
"#,
            p0 = P_CRACK - 1e5
        ),
        1.0,
        0.01,
    );
    let p = *col(&r, "p").last().unwrap();
    assert!(
        (p - p_ref).abs() < 1e-6 * p_ref,
        "steady pressure {p}, characteristic {p_ref}"
    );
    assert!((col(&r, "q").last().unwrap() - q_in).abs() < 1e-9);
}

#[test]
fn relief_lag_rejects_a_non_positive_time_constant() {
    let e = build_error(
        r#"
[components]
rv = { type = "relief_valve_lag", tau = "0 s" }
"#,
    );
    assert!(e.contains("rv") && e.contains("tau"), "{e}");
}

#[test]
fn variable_laminar_restriction_follows_its_signal() {
    // Between two ideal pressures: q = max(K, 0) dp, K stepping from 2e-11 to -1 (shut).
    let r = run(
        r#"
[components]
hi = { type = "pressure_source", P = "50 bar" }
lo = { type = "pressure_source", P = "10 bar" }
r = { type = "variable_laminar_restriction", K = "if(t >= 0.5[s], -1[m^3/(s*Pa)], 2e-11[m^3/(s*Pa)])" }
[bonds]
b1 = "hi.out -> r.a"
b2 = "r.b -> lo.out"
[outputs]
q = "r.q"
"#,
        1.0,
        0.1,
    );
    for (t, q) in r.t.iter().zip(col(&r, "q")) {
        let exact = if *t >= 0.5 { 0.0 } else { 2e-11 * 40e5 };
        assert!((q - exact).abs() < 1e-15, "t = {t}: q {q}, exact {exact}");
    }
    // A volume discharging through it: p = p0 exp(-K beta t / V), K halving at 0.2 s.
    let (beta, v, p0, k1, k2) = (1e9, 1e-3, 100e5, 2e-12, 1e-12);
    let r = run(
        &format!(
            r#"
[components]
fluid = {{ type = "fluid", beta = "{beta} Pa" }}
vol = {{ type = "volume", V = "{v} m^3", p0 = "{p0} Pa", p_knee = "1e-3 Pa" }}
r = {{ type = "variable_laminar_restriction", K = "if(t >= 0.2[s], {k2}[m^3/(s*Pa)], {k1}[m^3/(s*Pa)])" }}
tank = {{ type = "tank" }}
[bonds]
b1 = "vol.a -> r.a"
b2 = "r.b -> tank.in"
[outputs]
p = "vol.p"
"#
        ),
        1.0,
        0.01,
    );
    let mut e = 0.0f64;
    for (t, p) in r.t.iter().zip(col(&r, "p")) {
        let exact = if *t < 0.2 {
            p0 * (-k1 * beta * t / v).exp()
        } else {
            p0 * (-k1 * beta * 0.2 / v).exp() * (-k2 * beta * (t - 0.2) / v).exp()
        };
        e = e.max((p - exact).abs() / p0);
    }
    assert!(e < 1e-7, "discharge error {e}");
}
