//! The components added for the Hopsan comparisons (docs/validation.md), each against an
//! independent reference: `relief_valve_lag` against the closed form of its first-order
//! lag (below and at full opening) and against its steady characteristic solved by
//! bisection here; `variable_laminar_restriction` against `q = K dp` and the closed-form
//! discharge of a volume; `ls_pump` against its regulator ODE written out here (RK4) and
//! the closed-form steady state of its droop; `valve_4_3_ls` against the closed-form
//! charge of a volume on its LS port and the orifice law of its lands.

mod common;
use common::{build_error, col, rk4, run_tol};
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

/// A load-sensing pump at 100 rad/s (D_max 1e-4 m^3/rad) into 1 L drained by a laminar
/// load K; its LS port held at 30 bar, margin 20 bar, r_p 1e8 Pa s/m^3.
const LS_K: f64 = 1e-9;
const LS_RP: f64 = 1e8;
fn ls_pump_model(c_leak: f64) -> String {
    format!(
        r#"
[components]
fluid = {{ type = "fluid", beta = "1e9 Pa" }}
drive = {{ type = "speed_source", w = "100 rad/s" }}
tank = {{ type = "tank" }}
pump = {{ type = "ls_pump", D_max = "1e-4 m^3", dp_margin = "20 bar", r_p = "{LS_RP} Pa*s/m^3", C_leak = "{c_leak} m^3/(s*Pa)", t_up = "0.05 s", t_down = "0.04 s", eps0 = 0.2 }}
ls = {{ type = "pressure_source", P = "30 bar" }}
vol = {{ type = "volume", V = "1e-3 m^3", p0 = "40 bar", p_knee = "1e-3 Pa" }}
load = {{ type = "laminar_restriction", R = "{r} Pa*s/m^3" }}
[bonds]
b1 = "drive.a -> pump.shaft"
b2 = "tank.in -> pump.in"
b3 = "pump.out -> vol.a"
b4 = "vol.a -> load.a"
b5 = "load.b -> tank.in"
b6 = "ls.out -> pump.LS"
[outputs]
p = "vol.p"
eps = "pump.eps"
q = "pump.q"
"#,
        r = 1.0 / LS_K
    )
}

#[test]
fn ls_pump_follows_its_regulator_ode() {
    // The documented equations, written out: states p, z, eps (defaults l_p 7e7,
    // omega_1 200, tau_v 1 ms, p_nom 70 bar, w_nom 125, p_atm 1 bar).
    let (w, d, beta, v) = (100.0, 1e-4, 1e9, 1e-3);
    let (lp, om1, tauv, pnom, wnom, patm) = (7e7, 200.0, 1e-3, 70e5, 125.0, 1e5);
    let (tup, tdn, pls, dm) = (0.05, 0.04, 30e5, 20e5);
    let f = |_t: f64, x: &[f64]| {
        let (p, z, eps) = (x[0], x[1], x[2]);
        let e = pls + dm - p;
        let l = lp * (pnom / (p + patm).max(1.0)).sqrt() * wnom / w;
        let dz = (e - LS_RP * z) / l;
        let qc = z + dz / om1;
        let rt = ((p.abs()).max(1e5) / pnom).sqrt();
        let mut r = ((qc / (d * w) - eps) / tauv).clamp(-rt / tdn, rt / tup);
        if (eps >= 1.0 && r > 0.0) || (eps <= 0.0 && r < 0.0) {
            r = 0.0;
        }
        let q = eps.clamp(0.0, 1.0) * d * w;
        vec![(q - LS_K * p) * beta / v, dz, r]
    };
    let r = run(&ls_pump_model(0.0), 0.4, 0.002);
    let xs = rk4(&[40e5, 0.0, 0.2], 2e-6, &r.t, f);
    let (ps, es) = (col(&r, "p"), col(&r, "eps"));
    let (mut ep, mut ee) = (0.0f64, 0.0f64);
    for i in 0..r.t.len() {
        ep = ep.max((ps[i] - xs[i][0]).abs());
        ee = ee.max((es[i] - xs[i][2]).abs());
    }
    // the pressure swings between about 25 and 60 bar on the way
    assert!(ep < 1e-4 * 50e5, "pressure error {ep} Pa");
    assert!(ee < 1e-4, "displacement error {ee}");
}

#[test]
fn ls_pump_holds_the_margin_minus_its_droop() {
    // At rest q = e / r_p = K p (no leakage): p = (p_LS + dp_margin) / (1 + r_p K);
    // with leakage C: e / r_p - C p = K p.
    for c in [0.0, 2e-10] {
        let r = run(&ls_pump_model(c), 2.0, 0.01);
        let p = *col(&r, "p").last().unwrap();
        let exact = 50e5 / (1.0 + LS_RP * (LS_K + c));
        assert!(
            (p - exact).abs() < 1e-6 * exact,
            "C_leak {c}: steady p {p}, closed form {exact}"
        );
        let q = *col(&r, "q").last().unwrap();
        assert!((q - LS_K * exact).abs() < 1e-6 * LS_K * exact, "q {q}");
    }
}

#[test]
fn ls_valve_senses_the_open_work_port() {
    // P 100 bar, A 40 bar, B 20 bar (sources), L into 1e-5 m^3 through R_L = 1e11:
    // tau = R_L V / beta = 1 ms. The spool steps from +0.5 to -0.5 at 0.05 s (order 0),
    // so p_L = p_A (1 - exp(-t / tau)), then p_B + (p_L(0.05) - p_B) exp(-(t - 0.05) / tau).
    let (pa, pb, tau) = (40e5, 20e5, 1e-3);
    let r = run(
        r#"
[components]
fluid = { type = "fluid", beta = "1e9 Pa", rho = "850 kg/m^3" }
sp = { type = "pressure_source", P = "100 bar" }
sa = { type = "pressure_source", P = "40 bar" }
sb = { type = "pressure_source", P = "20 bar" }
tank = { type = "tank" }
v = { type = "valve_4_3_ls", u = "if(t >= 0.05[s], -0.5, 0.5)", Cd = 0.7, d_spool = "5 mm", x_max = "2 mm", lap_PA = "1e-4 m", A_leak = "0 m^2", dp_lam = "1e3 Pa", R_L = "1e11 Pa*s/m^3" }
vl = { type = "volume", V = "1e-5 m^3", p0 = "0 Pa", p_knee = "1e-3 Pa" }
[bonds]
b1 = "sp.out -> v.P"
b2 = "v.T -> tank.in"
b3 = "v.A -> sa.out"
b4 = "v.B -> sb.out"
b5 = "v.L -> vl.a"
[outputs]
pl = "vl.p"
q_PA = "v.q_PA"
q_PB = "v.q_PB"
q_L = "v.q_L"
"#,
        0.1,
        0.0005,
    );
    let pl1 = pa * (1.0 - (-0.05f64 / tau).exp());
    let (pls, qpa, qpb) = (col(&r, "pl"), col(&r, "q_PA"), col(&r, "q_PB"));
    let k = 0.7 * std::f64::consts::PI * 5e-3 * (2.0f64 / 850.0).sqrt();
    let open = 0.5 * 2e-3 - 1e-4;
    let mut e = 0.0f64;
    for (i, &t) in r.t.iter().enumerate() {
        let (exact, qa, qb) = if t < 0.05 {
            (
                pa * (1.0 - (-t / tau).exp()),
                k * open * (60e5f64).sqrt(),
                0.0,
            )
        } else {
            (
                pb + (pl1 - pb) * (-(t - 0.05) / tau).exp(),
                0.0,
                k * open * (80e5f64).sqrt(),
            )
        };
        if (t - 0.05).abs() > 1e-9 {
            e = e.max((pls[i] - exact).abs());
            assert!(
                (qpa[i] - qa).abs() < 1e-7 * 1.2e-3,
                "t {t}: q_PA {}, exact {qa}",
                qpa[i]
            );
            assert!(
                (qpb[i] - qb).abs() < 1e-7 * 1.2e-3,
                "t {t}: q_PB {}, exact {qb}",
                qpb[i]
            );
        }
    }
    assert!(e < 1e-6 * pa, "LS pressure error {e} Pa");
    // the LS flow is the volume's charge: q_L = C dp_L/dt = (p_B - p_L) / R_L at the end
    let ql = *col(&r, "q_L").last().unwrap();
    let pend = *pls.last().unwrap();
    assert!((ql - (pb - pend) / 1e11).abs() < 1e-15, "q_L {ql}");
}

#[test]
fn ls_valve_blends_the_sensed_pressure_across_the_centre() {
    // u = 0: x = 0, s = 0.5, p_load = (p_A + p_B) / 2; u = 0.5 x_sw / x_max: s = 0.75.
    for (u, s) in [(0.0, 0.5), (0.25e-3, 0.75)] {
        // (atol 1e-6 Pa: the LS volume starts at 0 Pa with a 10 us time constant)
        let r = run_tol(
            &format!(
                r#"
[components]
fluid = {{ type = "fluid" }}
sp = {{ type = "pressure_source", P = "100 bar" }}
sa = {{ type = "pressure_source", P = "40 bar" }}
sb = {{ type = "pressure_source", P = "20 bar" }}
tank = {{ type = "tank" }}
v = {{ type = "valve_4_3_ls", u = "{u}", x_max = "2 mm", x_sw = "1e-6 m" }}
vl = {{ type = "volume", V = "1e-5 m^3", p_knee = "1e-3 Pa" }}
[bonds]
b1 = "sp.out -> v.P"
b2 = "v.T -> tank.in"
b3 = "v.A -> sa.out"
b4 = "v.B -> sb.out"
b5 = "v.L -> vl.a"
[outputs]
pload = "v.p_load"
pl = "vl.p"
"#
            ),
            0.01,
            0.001,
            1e-10,
            1e-6,
        );
        let want = 20e5 + s * 20e5;
        assert!((col(&r, "pload")[3] - want).abs() < 1e-6, "u {u}");
        assert!((col(&r, "pl").last().unwrap() - want).abs() < 1e-3 * want);
    }
}
