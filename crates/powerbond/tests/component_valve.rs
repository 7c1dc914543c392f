//! The servovalve and relief valve components, compared with their formulas
//! (spec sections 2 and 4; Arvani et al. 2011 eq. 1-10).

use powerbond::compile::{compile, System};
use powerbond::model::{ErrorKind, ModelSpec, Spanned};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::path::PathBuf;

const Q_N: f64 = 38e-3 / 60.0; // 38 L/min
const DP_N: f64 = 70e5; // 70 bar
const DP_LAM: f64 = 1e4;
const ZETA: f64 = 0.48;
const OMEGA: f64 = 205.6;

fn k_vpl() -> f64 {
    Q_N / DP_N.sqrt() * 2f64.sqrt()
}

fn sroot(x: f64, d: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x / (x * x + d * d).sqrt().sqrt()
    }
}

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/components")
        .join(name)
}

fn s(v: &str) -> Spanned {
    v.into()
}

fn sys_of(spec: &ModelSpec) -> System {
    let model = powerbond::model::build(spec).unwrap_or_else(|e| panic!("{e}"));
    compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn run(sys: &System, t_end: f64, dt_out: f64) -> SimResult {
    let r = simulate(
        sys,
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

fn param(sys: &System, name: &str) -> f64 {
    let i = sys
        .param_names()
        .iter()
        .position(|p| p == name)
        .unwrap_or_else(|| panic!("no parameter {name}: {:?}", sys.param_names()));
    sys.param_values()[i]
}

/// A valve between ideal pressures: P_S at P, 0 at T, p_A at A, p_B at B, command u.
fn bench(p_s: f64, p_a: f64, p_b: f64, u: &str, extra: &[(&str, Spanned)]) -> ModelSpec {
    let mut m = ModelSpec::new("bench");
    let mut fields = vec![("u", s(u))];
    fields.extend(extra.iter().cloned());
    m.component("supply", "pressure_source", &[("P", p_s.into())])
        .component("tank", "tank", &[])
        .component("la", "pressure_source", &[("P", p_a.into())])
        .component("lb", "pressure_source", &[("P", p_b.into())])
        .component("valve", "servovalve", &fields)
        .bond("supply.out", "valve.P")
        .bond("valve.T", "tank.in")
        .bond("valve.A", "la.out")
        .bond("valve.B", "lb.out");
    for o in [
        "x_v", "y", "i", "i_n", "q_A", "q_B", "q_PA", "q_BT", "q_PB", "q_AT", "q_ST",
    ] {
        m.output(o, &format!("valve.{o}"));
    }
    m.output("q_supply", "supply.q");
    m
}

#[test]
fn derived_coefficients_follow_eq_2_4_5() {
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "0", &[("rho_V", 2.0.into())]));
    let kv = Q_N / DP_N.sqrt();
    let r = |a: f64, b: f64| ((a / b) - 1.0).abs();
    assert!(r(param(&sys, "valve.K_V"), kv) < 1e-12);
    assert!(r(param(&sys, "valve.K_VPL"), kv * 5f64.sqrt()) < 1e-12);
    assert!(r(param(&sys, "valve.K_VRL"), kv * 5f64.sqrt() / 2.0) < 1e-12);
    // eq. 6: the two lands in series give K_V back
    let (pl, rl) = (param(&sys, "valve.K_VPL"), param(&sys, "valve.K_VRL"));
    assert!(r(pl * rl / (pl * pl + rl * rl).sqrt(), kv) < 1e-12);
    assert!(r(param(&sys, "valve.omega"), OMEGA) < 1e-12);
    assert!(r(param(&sys, "valve.zeta"), ZETA) < 1e-12);
    // states: coil current and the two spool states
    assert_eq!(sys.n_states(), 3, "{:?}", sys.state_names());
}

#[test]
fn flow_against_pressure_drop_for_several_openings() {
    // paper figure 3: q = K_V i sqrt(dP); here per land, q_A = K_VPL y sqrt(P_S - p_A).
    let p_s = 21e6;
    let kvpl = k_vpl();
    for &u in &[0.05, 0.25, 0.5, 1.0, -0.5] {
        for &p_a in &[1e6, 8e6, 15e6, 20e6] {
            let p_b = p_s - p_a; // the symmetric load
            let sys = sys_of(&bench(p_s, p_a, p_b, &format!("{u}"), &[]));
            let r = run(&sys, 0.3, 0.01);
            let y = r.last("y").unwrap();
            assert!((y - u).abs() < 1e-9, "u = {u}: y = {y}");
            let q_a = r.last("q_A").unwrap();
            let q_b = r.last("q_B").unwrap();
            let (want_a, want_b) = if u > 0.0 {
                (kvpl * u * (p_s - p_a).sqrt(), -kvpl * u * p_b.sqrt())
            } else {
                (-kvpl * -u * p_a.sqrt(), kvpl * -u * (p_s - p_b).sqrt())
            };
            // regularisation error (1 + (dp_lam/dp)^2)^(-1/4) - 1 < 1e-4 here
            let ea = (q_a / want_a - 1.0).abs();
            let eb = (q_b / want_b - 1.0).abs();
            assert!(
                ea < 1e-4,
                "u = {u}, p_A = {p_a}: q_A = {q_a}, want {want_a}"
            );
            assert!(
                eb < 1e-4,
                "u = {u}, p_B = {p_b}: q_B = {q_b}, want {want_b}"
            );
            // and exactly the regularised law
            let exact_a = if u > 0.0 {
                kvpl * u * sroot(p_s - p_a, DP_LAM)
            } else {
                kvpl * u * sroot(p_a, DP_LAM)
            };
            assert!((q_a / exact_a - 1.0).abs() < 1e-7);
            // supply flow = the P land plus the leakage
            let q_st = r.last("q_ST").unwrap();
            assert!((q_st / (1e-12 * p_s) - 1.0).abs() < 1e-9);
            let q_sup = r.last("q_supply").unwrap();
            let q_p = r.last("q_PA").unwrap() + r.last("q_PB").unwrap();
            assert!((q_sup - q_p - q_st).abs() < 1e-12 * q_p.abs().max(1e-9));
        }
    }
}

#[test]
fn rated_flow_at_rated_drop_with_ideal_pressures() {
    // 35 bar across each land: Q_N through P -> A and B -> T
    let sys = sys_of(&bench(70e5, 35e5, 35e5, "1", &[]));
    let r = run(&sys, 0.3, 0.01);
    let q = r.last("q_A").unwrap();
    assert!((q / Q_N - 1.0).abs() < 1e-3, "q_A = {q}, Q_N = {Q_N}");
    assert!((r.last("q_B").unwrap() / -Q_N - 1.0).abs() < 1e-3);
}

#[test]
fn rated_flow_with_both_lands_in_series_through_a_zero_drop_load() {
    // 70 bar across the valve (P_S = 70 bar, tank 0), A bonded straight to B (a load
    // with zero pressure drop) and a small volume on the line: the line pressure
    // settles at 35 bar and the flow at Q_N.
    let mut m = ModelSpec::new("series");
    m.component("supply", "pressure_source", &[("P", s("70 bar"))])
        .component("tank", "tank", &[])
        .component("valve", "servovalve", &[("u", s("1"))])
        .element(
            "line",
            "C",
            &[("C", s("1e-12 m^3/Pa")), ("domain", s("hydraulic"))],
        )
        .bond("supply.out", "valve.P")
        .bond("valve.T", "tank.in")
        .bond("valve.A", "line")
        .bond("valve.A", "valve.B")
        .output("q_A", "valve.q_A")
        .output("q_B", "valve.q_B")
        .output("p", "line.e");
    let sys = sys_of(&m);
    let r = run(&sys, 0.5, 0.01);
    let q = r.last("q_A").unwrap();
    let p = r.last("p").unwrap();
    eprintln!(
        "series: q_A = {q} (Q_N = {Q_N}, ratio {}), p_line = {p}",
        q / Q_N
    );
    assert!((q / Q_N - 1.0).abs() < 0.01, "q_A = {q}, Q_N = {Q_N}");
    assert!((p / 35e5 - 1.0).abs() < 1e-3, "p = {p}");
    assert!((r.last("q_B").unwrap() + q).abs() < 1e-6 * Q_N);
}

#[test]
fn regularised_root_zero_drop_and_finite_jacobian() {
    // p_A = P_S and p_B = P_T: no flow, and a Jacobian with finite entries.
    let p_s = 21e6;
    let mut m = ModelSpec::new("zero");
    m.component("supply", "pressure_source", &[("P", p_s.into())])
        .component("tank", "tank", &[])
        .component("valve", "servovalve", &[("u", s("0.5"))])
        .element(
            "CA",
            "C",
            &[
                ("C", s("1e-13 m^3/Pa")),
                ("e0", p_s.into()),
                ("domain", s("hydraulic")),
            ],
        )
        .element(
            "CB",
            "C",
            &[("C", s("1e-13 m^3/Pa")), ("domain", s("hydraulic"))],
        )
        .bond("supply.out", "valve.P")
        .bond("valve.T", "tank.in")
        .bond("valve.A", "CA")
        .bond("valve.B", "CB")
        .output("q_A", "valve.q_A")
        .output("q_B", "valve.q_B")
        .output("pA", "CA.e");
    let sys = sys_of(&m);
    assert_eq!(sys.n_states(), 5, "{:?}", sys.state_names());
    let names = sys.state_names().to_vec();
    let mut x = sys.x0().to_vec();
    let pa = names.iter().position(|n| n.contains("CA")).unwrap();
    assert!((x[pa] - 1e-13 * p_s).abs() < 1e-20, "{names:?} {x:?}");
    // put the spool open at y = 0.5 (states: x_v and its rate)
    let xv = names
        .iter()
        .position(|n| n.contains("x_v") && !n.contains("dy"))
        .unwrap_or_else(|| panic!("{names:?}"));
    x[xv] = 0.5;
    let mut out = vec![0.0; sys.output_names().len()];
    sys.outputs(0.0, &x, &mut out);
    let col = |n: &str| out[sys.output_names().iter().position(|o| o == n).unwrap()];
    assert_eq!(col("q_A"), 0.0, "zero drop P -> A: no flow");
    assert_eq!(col("q_B"), 0.0, "zero drop B -> T: no flow");
    let mut jac = vec![0.0; sys.jacobian_pattern().len()];
    sys.jacobian(0.0, &x, &mut jac);
    assert!(jac.iter().all(|v| v.is_finite()), "{jac:?}");
    // d(dq_A/dt)/dp_A at zero drop: the linear slope K_VPL y / sqrt(dp_lam) / C
    let k = sys
        .jacobian_pattern()
        .iter()
        .position(|&(r, c)| r == pa && c == pa)
        .unwrap();
    let want = -k_vpl() * 0.5 / DP_LAM.sqrt();
    let got = jac[k]; // d(q_CA)/d(q_CA) = -K_VPL y sroot'(0) / C
    assert!(
        (got / (want / 1e-13) - 1.0).abs() < 1e-9,
        "jac {got}, want {}",
        want / 1e-13
    );
    // and a run from that state stays finite
    let r = run(&sys, 0.05, 0.001);
    assert!(r.rows.iter().flatten().all(|v| v.is_finite()));
}

/// Overshoot and 2 % settling time of a step response around its final value 1.
fn step_metrics(t: &[f64], x: &[f64]) -> (f64, f64) {
    let peak = x.iter().cloned().fold(f64::MIN, f64::max);
    let mut ts = 0.0;
    for k in 1..t.len() {
        if (x[k] - 1.0).abs() > 0.02 {
            // interpolate the crossing of the band after this sample
            let (a, b) = (
                (x[k] - 1.0).abs(),
                (x[(k + 1).min(t.len() - 1)] - 1.0).abs(),
            );
            ts = if k + 1 < t.len() && b <= 0.02 {
                t[k] + (t[k + 1] - t[k]) * (a - 0.02) / (a - b)
            } else {
                t[k]
            };
        }
    }
    (peak - 1.0, ts)
}

#[test]
fn spool_step_overshoot_and_settling_time() {
    // A unit step of i_n: a tiny coil inductance makes i_n follow u within 2.5 ns.
    let m = bench(21e6, 10e6, 5e6, "1", &[("L_c", s("1e-7 H"))]);
    let sys = sys_of(&m);
    let r = run(&sys, 0.1, 1e-5);
    let x = r.column("x_v").unwrap();
    let (os, ts) = step_metrics(&r.t, &x);
    eprintln!(
        "spool step (L_c tiny): overshoot {:.3} %, 2 % settling {ts:.5} s",
        os * 100.0
    );
    assert!((os - 0.179).abs() < 0.01, "overshoot {os}");
    assert!((ts / 0.040 - 1.0).abs() < 0.05, "settling time {ts}");
    // closed form of the second-order step response
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    let phi = ZETA.acos();
    let exact = |t: f64| {
        1.0 - (-ZETA * OMEGA * t).exp() / (1.0 - ZETA * ZETA).sqrt() * (wd * t + phi).sin()
    };
    let err =
        r.t.iter()
            .zip(&x)
            .map(|(&t, &v)| (v - exact(t)).abs())
            .fold(0.0, f64::max);
    assert!(err < 1e-5, "max deviation from the closed form {err}");
}

#[test]
fn spool_step_with_the_coil_lag_matches_a_hand_written_ode() {
    // Default coil: i_n lags u by L_c/R_c = 1.25 ms. Reference: RK4 of
    // i_n' = (u - i_n) R_c/L_c, x'' = w^2 (i_n - x) - 2 z w x'.
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "1", &[]));
    let r = run(&sys, 0.1, 1e-5);
    let x = r.column("x_v").unwrap();
    let i_n = r.column("i_n").unwrap();
    let a = 40.0 / 0.05;
    let f = |s: [f64; 3]| {
        [
            a * (1.0 - s[0]),
            s[2],
            OMEGA * OMEGA * (s[0] - s[1]) - 2.0 * ZETA * OMEGA * s[2],
        ]
    };
    let h = 1e-6;
    let mut st = [0.0f64; 3];
    let mut t = 0.0;
    let mut max_err = 0.0f64;
    for (k, &tk) in r.t.iter().enumerate() {
        while t < tk - 1e-12 {
            let k1 = f(st);
            let k2 = f(std::array::from_fn(|j| st[j] + 0.5 * h * k1[j]));
            let k3 = f(std::array::from_fn(|j| st[j] + 0.5 * h * k2[j]));
            let k4 = f(std::array::from_fn(|j| st[j] + h * k3[j]));
            for j in 0..3 {
                st[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            t += h;
        }
        max_err = max_err
            .max((x[k] - st[1]).abs())
            .max((i_n[k] - st[0]).abs());
    }
    assert!(max_err < 1e-5, "deviation from the reference ODE {max_err}");
    let (os, ts) = step_metrics(&r.t, &x);
    eprintln!(
        "spool step (default coil): overshoot {:.3} %, 2 % settling {ts:.5} s",
        os * 100.0
    );
    // the coil lag delays the response a little: settling still within 5 % of 0.04 s
    assert!((ts / 0.040 - 1.0).abs() < 0.05, "settling time {ts}");
}

#[test]
fn spool_is_clamped() {
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "1.5", &[]));
    let r = run(&sys, 0.1, 1e-4);
    let x = r.column("x_v").unwrap();
    let y = r.column("y").unwrap();
    assert!(
        x.iter().cloned().fold(f64::MIN, f64::max) > 1.5,
        "x_v overshoots 1.5"
    );
    assert!(y.iter().all(|&v| (-1.0..=1.0).contains(&v)));
    assert!((r.last("y").unwrap() - 1.0).abs() < 1e-12);
    // at full opening the flow is that of y = 1
    let want = k_vpl() * sroot(11e6, DP_LAM);
    assert!((r.last("q_A").unwrap() / want - 1.0).abs() < 1e-7);
    // and the other way
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "-1.5", &[]));
    let r = run(&sys, 0.1, 1e-4);
    assert!(r
        .column("y")
        .unwrap()
        .iter()
        .all(|&v| (-1.0..=1.0).contains(&v)));
    assert!((r.last("y").unwrap() + 1.0).abs() < 1e-12);
}

#[test]
fn datasheet_forms_of_the_spool_dynamics() {
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "0", &[("peak_dB", 1.49.into())]));
    let z = param(&sys, "valve.zeta");
    let m = 10f64.powf(1.49 / 20.0);
    assert!((1.0 / (2.0 * z * (1.0 - z * z).sqrt()) / m - 1.0).abs() < 1e-12);
    assert!((z - 0.48).abs() < 1e-3, "zeta = {z}");
    // the defaults of the datasheet forms are the equivalents of zeta_V and omega_V
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "0", &[]));
    let pk = param(&sys, "valve.peak_dB");
    let mz = 1.0 / (2.0 * ZETA * (1.0 - ZETA * ZETA).sqrt());
    assert!((pk - 20.0 * mz.log10()).abs() < 1e-12, "peak_dB = {pk}");
    assert!((param(&sys, "valve.f_V") - OMEGA / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
    // f_V overrides omega_V, also when both are given
    let sys = sys_of(&bench(
        21e6,
        10e6,
        5e6,
        "0",
        &[("f_V", s("40 Hz")), ("omega_V", s("100 rad/s"))],
    ));
    let w = param(&sys, "valve.omega");
    assert!(
        (w - 80.0 * std::f64::consts::PI).abs() < 1e-9,
        "omega = {w}"
    );
    assert_eq!(param(&sys, "valve.zeta"), 0.48);
    // and the spool follows it: the step response peaks at pi / omega_d
    let sys = sys_of(&bench(
        21e6,
        10e6,
        5e6,
        "1",
        &[("f_V", s("40 Hz")), ("L_c", s("1e-7 H"))],
    ));
    let r = run(&sys, 0.1, 1e-5);
    let x = r.column("x_v").unwrap();
    let kmax = (0..x.len()).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
    let tp = std::f64::consts::PI / (w * (1.0 - ZETA * ZETA).sqrt());
    assert!(
        (r.t[kmax] - tp).abs() < 2e-5,
        "peak at {} want {tp}",
        r.t[kmax]
    );
    // zeta_V above 1/sqrt(2) (no peaking) still builds
    let sys = sys_of(&bench(21e6, 10e6, 5e6, "0", &[("zeta_V", 0.9.into())]));
    assert_eq!(param(&sys, "valve.zeta"), 0.9);
}

#[test]
fn servovalve_example_file() {
    let model = powerbond::model::load(&example("servovalve_test.toml")).unwrap();
    let sys = compile(&model, &Default::default()).unwrap();
    let r = run(&sys, 0.2, 1e-3);
    let u = 0.5;
    let want_a = k_vpl() * u * sroot(110e5, DP_LAM);
    let want_b = -k_vpl() * u * sroot(50e5, DP_LAM);
    assert!((r.last("q_A").unwrap() / want_a - 1.0).abs() < 1e-7);
    assert!((r.last("q_B").unwrap() / want_b - 1.0).abs() < 1e-7);
    assert!((r.last("x_v").unwrap() - u).abs() < 1e-7);
}

fn relief(p: f64, extra: &[(&str, Spanned)]) -> System {
    let mut m = ModelSpec::new("relief");
    m.component("src", "pressure_source", &[("P", p.into())])
        .component("tank", "tank", &[])
        .component("rv", "relief_valve", extra)
        .bond("src.out", "rv.in")
        .bond("rv.out", "tank.in")
        .output("q", "rv.q")
        .output("q_tank", "tank.q");
    sys_of(&m)
}

fn outputs_at(sys: &System, t: f64) -> Vec<f64> {
    let mut out = vec![0.0; sys.output_names().len()];
    sys.outputs(t, sys.x0(), &mut out);
    out
}

#[test]
fn relief_flow_against_pressure() {
    for &p in &[0.0, 10e6, 23.9e6, 24e6, 24.5e6, 26e6, 30e6] {
        let sys = relief(p, &[]);
        assert_eq!(sys.n_states(), 0);
        let out = outputs_at(&sys, 0.0);
        let want = 1e-9 * (p - 24e6).max(0.0);
        assert!((out[0] - want).abs() < 1e-15, "p = {p}: q = {}", out[0]);
        assert!((out[1] - want).abs() < 1e-15, "tank flow {}", out[1]);
    }
    // parameters
    let sys = relief(
        16e6,
        &[("p_crack", s("15 MPa")), ("K_rv", s("2e-9 m^3/(s*Pa)"))],
    );
    assert!((outputs_at(&sys, 0.0)[0] - 2e-3).abs() < 1e-15);
    // bonds written the other way round give the same flow (ports are 0-junctions)
    let mut m = ModelSpec::new("relief_rev");
    m.component("src", "pressure_source", &[("P", 25e6.into())])
        .component("tank", "tank", &[])
        .component("rv", "relief_valve", &[])
        .bond("rv.in", "src.out")
        .bond("tank.in", "rv.out")
        .output("q", "rv.q");
    let sys = sys_of(&m);
    assert!((outputs_at(&sys, 0.0)[0] - 1e-3).abs() < 1e-15);
    // backwards pressure: no flow
    let mut m = ModelSpec::new("relief_back");
    m.component("src", "pressure_source", &[("P", 30e6.into())])
        .component("tank", "tank", &[])
        .component("rv", "relief_valve", &[])
        .bond("src.out", "rv.out")
        .bond("rv.in", "tank.in")
        .output("q", "rv.q");
    assert_eq!(outputs_at(&sys_of(&m), 0.0)[0], 0.0);
}

#[test]
fn relief_example_file_relieves_a_chamber() {
    // the example: a pressure ramp 0 -> 30 MPa over 1 s
    let model = powerbond::model::load(&example("relief_test.toml")).unwrap();
    let sys = compile(&model, &Default::default()).unwrap();
    for &t in &[0.0, 0.5, 0.8, 0.81, 0.9, 1.0] {
        let out = outputs_at(&sys, t);
        let names = sys.output_names();
        let q = out[names.iter().position(|n| n == "q").unwrap()];
        let want = 1e-9 * (30e6 * t - 24e6).max(0.0);
        assert!((q - want).abs() < 1e-12, "t = {t}: q = {q}, want {want}");
    }
    // a flow source into a chamber protected by the relief valve: the pressure
    // settles where the relief flow equals the inflow, p = p_crack + Q / K_rv.
    let mut m = ModelSpec::new("chamber");
    m.component("pump", "flow_source", &[("Q", s("6 L/min"))])
        .component("tank", "tank", &[])
        .component("rv", "relief_valve", &[])
        .element("N", "0", &[])
        .element(
            "V",
            "C",
            &[("C", s("1e-13 m^3/Pa")), ("domain", s("hydraulic"))],
        )
        .bond("pump.out", "N")
        .bond("N", "V")
        .bond("N", "rv.in")
        .bond("rv.out", "tank.in")
        .output("p", "V.e")
        .output("q", "rv.q");
    let sys = sys_of(&m);
    let r = run(&sys, 1.0, 0.01);
    let want = 24e6 + 1e-4 / 1e-9;
    let p = r.last("p").unwrap();
    assert!((p / want - 1.0).abs() < 1e-6, "p = {p}, want {want}");
    assert!((r.last("q").unwrap() / 1e-4 - 1.0).abs() < 1e-6);
}

#[test]
fn bad_inputs_are_model_errors_naming_the_component() {
    // unknown parameter
    let mut m = bench(21e6, 1e6, 1e6, "0", &[("Q_rated", s("38 L/min"))]);
    let e = powerbond::model::build(&m).unwrap_err();
    assert_eq!(e.kind, ErrorKind::UnknownKey, "{e}");
    assert!(
        e.message.contains("'valve'") && e.message.contains("Q_rated"),
        "{e}"
    );
    assert!(e.message.contains("Q_N"), "lists the parameters: {e}");
    // a rated flow given in bar
    m = bench(21e6, 1e6, 1e6, "0", &[("Q_N", s("38 bar"))]);
    let e = powerbond::model::build(&m).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Unit, "{e}");
    assert!(
        e.message.contains("'valve'") && e.message.contains("Q_N"),
        "{e}"
    );
    // no command
    let mut m = ModelSpec::new("nou");
    m.component("supply", "pressure_source", &[("P", 21e6.into())])
        .component("tank", "tank", &[])
        .component("valve", "servovalve", &[])
        .bond("supply.out", "valve.P")
        .bond("valve.T", "tank.in");
    let e = powerbond::model::build(&m).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Missing, "{e}");
    assert!(
        e.message.contains("'valve'") && e.message.contains("'u'"),
        "{e}"
    );
    // relief: a cracking pressure in L/min, and a port that does not exist
    let mut m = ModelSpec::new("rv");
    m.component("src", "pressure_source", &[("P", 21e6.into())])
        .component("rv", "relief_valve", &[("p_crack", s("24 L/min"))])
        .component("tank", "tank", &[])
        .bond("src.out", "rv.in")
        .bond("rv.out", "tank.in");
    let e = powerbond::model::build(&m).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Unit, "{e}");
    assert!(
        e.message.contains("'rv'") && e.message.contains("p_crack"),
        "{e}"
    );
    let mut m = ModelSpec::new("rv2");
    m.component("src", "pressure_source", &[("P", 21e6.into())])
        .component("rv", "relief_valve", &[])
        .component("tank", "tank", &[])
        .bond("src.out", "rv.A")
        .bond("rv.out", "tank.in");
    let e = powerbond::model::build(&m).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Port, "{e}");
    assert!(
        e.message.contains("'rv'") && e.message.contains("in, out"),
        "{e}"
    );
}
