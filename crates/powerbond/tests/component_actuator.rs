//! The actuator components (cylinder, accumulator, hose) against closed forms and
//! independent references.

use powerbond::compile::{compile, System};
use powerbond::model::{build, ErrorKind, ModelError, ModelSpec};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

// Spec values (section 1 and 3).
const BETA: f64 = 1.5e9;
const RHO: f64 = 867.0;
const MU: f64 = 867.0 * 27e-6;
const D_P: f64 = 2.5 * 0.0254;
const D_R: f64 = 1.75 * 0.0254;
const STROKE: f64 = 0.29;
const M: f64 = 502.5;
const K_STOP: f64 = 1e9;

fn a_a() -> f64 {
    PI / 4.0 * D_P * D_P
}
fn a_b() -> f64 {
    a_a() - PI / 4.0 * D_R * D_R
}

fn sys_of(spec: &ModelSpec) -> System {
    let model = build(spec).unwrap_or_else(|e| panic!("{e}"));
    compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn run(sys: &System, t_end: f64, dt_out: f64, rtol: f64, atol: f64) -> SimResult {
    let r = simulate(
        sys,
        &SolverOptions {
            method: Method::Bdf,
            rtol,
            atol: vec![atol],
            t_end,
            dt_out,
            ..Default::default()
        },
    );
    assert!(r.error.is_none(), "solver: {:?}", r.error);
    r
}

fn col(r: &SimResult, name: &str) -> Vec<f64> {
    r.column(name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", r.names))
}

fn last(r: &SimResult, name: &str) -> f64 {
    *col(r, name).last().unwrap()
}

fn param(sys: &System, name: &str) -> f64 {
    let k = sys
        .param_names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no parameter {name}"));
    sys.param_values()[k]
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs(),
        "{what}: {a} vs {b} (rel. error {:.3e}, allowed {rel:e})",
        (a - b).abs() / b.abs()
    );
}

fn spec_with_fluid(name: &str) -> ModelSpec {
    let mut s = ModelSpec::new(name);
    s.component("fluid", "fluid", &[]);
    s
}

fn cylinder_outputs(s: &mut ModelSpec) {
    for o in [
        "x", "v", "p_A", "p_B", "V_A", "V_B", "F_stop", "q_leak", "q_A_in", "q_B_in",
    ] {
        s.output(o, &format!("cyl.{o}"));
    }
}

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/components")
        .join(name)
}

fn model_error(spec: &ModelSpec) -> ModelError {
    match build(spec) {
        Ok(_) => panic!("the model should be rejected"),
        Err(e) => e,
    }
}

// ---------------------------------------------------------------- cylinder

#[test]
fn cylinder_derived_parameters_and_one_mechanical_state() {
    let mut s = spec_with_fluid("cyl_struct");
    s.component("cyl", "cylinder", &[]);
    cylinder_outputs(&mut s);
    let sys = sys_of(&s);
    close(param(&sys, "cyl.A_A"), a_a(), 1e-12, "A_A");
    close(param(&sys, "cyl.A_B"), a_b(), 1e-12, "A_B");
    close(param(&sys, "cyl.stroke"), STROKE, 1e-12, "stroke");
    close(param(&sys, "cyl.M"), M, 1e-12, "M");
    let g = PI * D_P * 1e-15 / (12.0 * MU * 0.01);
    close(param(&sys, "cyl.G_leak"), g, 1e-12, "G_leak");
    // States: two chamber pressures, one momentum (the other mass eliminated), position.
    assert_eq!(sys.n_states(), 4, "states: {:?}", sys.state_names());
    assert_eq!(sys.report.derivative, vec!["cyl.ML".to_string()]);
    for n in ["cyl.CA.e", "cyl.CB.e", "cyl.Mp.p", "cyl.Stop.q"] {
        assert!(sys.state_names().iter().any(|s| s == n), "{n}");
    }
    // Initial state from the parameters.
    let x0 = sys.x0();
    let k = sys
        .state_names()
        .iter()
        .position(|n| n == "cyl.Stop.q")
        .unwrap();
    assert_eq!(x0[k], 0.15);
}

/// Both ports fed from pressure sources behind small laminar resistances: the steady
/// velocity satisfies b v = p_A A_A - p_B A_B, and with the resistances and the leakage
/// the steady state is the solution of a 3x3 linear system.
#[test]
fn cylinder_steady_velocity_between_pressure_sources() {
    let (pa_s, pb_s, r, b) = (3e6, 2e6, 1e6, 1e5);
    let mut s = spec_with_fluid("cyl_v");
    s.component(
        "sa",
        "pressure_source",
        &[("P", "3 MPa".into()), ("R", "1e6 Pa*s/m^3".into())],
    );
    s.component(
        "sb",
        "pressure_source",
        &[("P", "2 MPa".into()), ("R", "1e6 Pa*s/m^3".into())],
    );
    s.component(
        "cyl",
        "cylinder",
        &[
            ("b", "1e5 N*s/m".into()),
            ("p_A0", "2.9 MPa".into()),
            ("p_B0", "2.1 MPa".into()),
        ],
    );
    s.bond("sa.out", "cyl.A");
    s.bond("sb.out", "cyl.B");
    cylinder_outputs(&mut s);
    let sys = sys_of(&s);
    let res = run(&sys, 0.2, 1e-3, 1e-10, 1e-12);
    let (v, pa, pb) = (last(&res, "v"), last(&res, "p_A"), last(&res, "p_B"));
    // Mechanics, with the chamber pressures as computed.
    close(
        v,
        (pa * a_a() - pb * a_b()) / b,
        1e-7,
        "b v = p_A A_A - p_B A_B",
    );
    // The whole steady state, with the resistances and the leakage.
    let g = PI * D_P * 1e-15 / (12.0 * MU * 0.01);
    let sol = steady(pa_s, pb_s, r, b, g);
    close(v, sol[0], 1e-6, "steady v");
    close(pa, sol[1], 1e-8, "steady p_A");
    close(pb, sol[2], 1e-8, "steady p_B");
    // Ideal-source limit (resistances negligible): (P_A A_A - P_B A_B)/b within 0.1 %.
    close(
        v,
        (pa_s * a_a() - pb_s * a_b()) / b,
        1e-3,
        "ideal-source velocity",
    );
    // Flow into the chambers from the ports: q_A_in = A_A v + q_leak, q_B_in = -A_B v - q_leak.
    let (qa, qb, ql) = (
        last(&res, "q_A_in"),
        last(&res, "q_B_in"),
        last(&res, "q_leak"),
    );
    close(qa, a_a() * v + ql, 1e-6, "q_A_in");
    close(qb, -a_b() * v - ql, 1e-6, "q_B_in");
    close(ql, g * (pa - pb), 1e-9, "q_leak");
    close(last(&res, "q_A_in"), (pa_s - pa) / r, 1e-5, "port flow A");
}

/// Steady state [v, p_A, p_B] of the cylinder between two pressure sources P_A, P_B behind
/// laminar resistances R (b v = p_A A_A - p_B A_B, (P_A - p_A)/R = A_A v + G (p_A - p_B),
/// (P_B - p_B)/R = -A_B v - G (p_A - p_B)), by Cramer's rule.
fn steady(pa_s: f64, pb_s: f64, r: f64, b: f64, g: f64) -> [f64; 3] {
    let m = [
        [b, -a_a(), a_b()],
        [a_a(), 1.0 / r + g, -g],
        [-a_b(), -g, 1.0 / r + g],
    ];
    let rhs = [0.0, pa_s / r, pb_s / r];
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let mut sol = [0.0; 3];
    for (j, out) in sol.iter_mut().enumerate() {
        let mut mj = m;
        for (row, rv) in mj.iter_mut().zip(rhs) {
            row[j] = rv;
        }
        *out = det(&mj) / d;
    }
    sol
}

/// A cylinder port directly on an ideal pressure source puts the chamber's pressure-state
/// C in derivative causality: compilation must refuse it with a clear message.
#[test]
fn cylinder_on_ideal_pressure_source_is_refused_clearly() {
    let mut s = spec_with_fluid("cyl_ideal");
    s.component("sa", "pressure_source", &[("P", "3 MPa".into())]);
    s.component("cyl", "cylinder", &[]);
    s.bond("sa.out", "cyl.A");
    let model = build(&s).unwrap_or_else(|e| panic!("{e}"));
    let err = compile(&model, &Default::default()).expect_err("derivative causality");
    let msg = err.to_string();
    eprintln!("ideal source on port A: {msg}");
    assert!(msg.contains("cyl.CA"), "{msg}");
}

/// Zero crossings (upward) of `y - mean`, linearly interpolated.
fn crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let mut out = Vec::new();
    for k in 1..y.len() {
        let (a, b) = (y[k - 1] - mean, y[k] - mean);
        if a < 0.0 && b >= 0.0 {
            out.push(t[k - 1] + (t[k] - t[k - 1]) * (-a) / (b - a));
        }
    }
    out
}

/// Blocked chambers (ports A and B closed by zero-flow sources, or left unconnected):
/// a small velocity disturbance about mid-stroke oscillates at the hydraulic natural
/// frequency omega_h^2 = (beta/M)(A_A^2/V_A + A_B^2/V_B).
#[test]
fn cylinder_hydraulic_natural_frequency() {
    let x0 = 0.145;
    let p_b0 = 5e6;
    let p_a0 = p_b0 * a_b() / a_a(); // force balance
    let v_a = 2e-5 + a_a() * x0;
    let v_b = 2e-5 + a_b() * (STROKE - x0);
    let omega = (BETA / M * (a_a().powi(2) / v_a + a_b().powi(2) / v_b)).sqrt();
    for closed_by_sources in [true, false] {
        let mut s = spec_with_fluid("cyl_freq");
        let pa = format!("{p_a0} Pa");
        let pb = format!("{p_b0} Pa");
        s.component(
            "cyl",
            "cylinder",
            &[
                ("p_knee", "0 Pa".into()),
                ("b", "1 N*s/m".into()),
                ("c_r", "0 m".into()),
                ("x0", "0.145 m".into()),
                ("v0", "0.01 m/s".into()),
                ("p_A0", pa.as_str().into()),
                ("p_B0", pb.as_str().into()),
            ],
        );
        if closed_by_sources {
            s.component("qa", "flow_source", &[("Q", "0 m^3/s".into())]);
            s.component("qb", "flow_source", &[("Q", "0 m^3/s".into())]);
            s.bond("qa.out", "cyl.A");
            s.bond("qb.out", "cyl.B");
        }
        cylinder_outputs(&mut s);
        let sys = sys_of(&s);
        let res = run(&sys, 0.25, 2e-5, 1e-10, 1e-12);
        let c = crossings(&res.t, &col(&res, "v"));
        assert!(c.len() >= 8, "{} crossings", c.len());
        let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
        let measured = 2.0 * PI / period;
        eprintln!(
            "natural frequency (closed by sources: {closed_by_sources}): measured {measured:.4} rad/s ({:.4} Hz), formula {omega:.4} rad/s ({:.4} Hz), rel. error {:.2e}",
            measured / (2.0 * PI),
            omega / (2.0 * PI),
            (measured - omega).abs() / omega
        );
        close(measured, omega, 1e-2, "omega_h (1 %)");
        close(measured, omega, 1e-3, "omega_h (0.1 %)");
        // Closed ports: nothing flows in.
        for q in ["q_A_in", "q_B_in"] {
            let m = col(&res, q).iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(m < 1e-12, "{q} = {m}");
        }
    }
}

/// Pushed by a rod force against the far end stop with the chambers drained to a tank
/// at 2 MPa: the piston rests at x = stroke + F/k_stop, F the net force on the piston.
#[test]
fn cylinder_end_stop_holds_the_piston() {
    for (force, x0, end) in [(2e3, 0.28, STROKE), (-1e4, 0.01, 0.0)] {
        let mut s = spec_with_fluid("cyl_stop");
        s.component(
            "ta",
            "tank",
            &[("P", "2 MPa".into()), ("R", "1e7 Pa*s/m^3".into())],
        );
        s.component(
            "tb",
            "tank",
            &[("P", "2 MPa".into()), ("R", "1e7 Pa*s/m^3".into())],
        );
        let x0s = format!("{x0} m");
        s.component(
            "cyl",
            "cylinder",
            &[
                ("b", "2e4 N*s/m".into()),
                ("x0", x0s.as_str().into()),
                ("p_A0", "2 MPa".into()),
                ("p_B0", "2 MPa".into()),
            ],
        );
        let fs = format!("{force}");
        s.element(
            "F",
            "Se",
            &[
                ("effort", fs.as_str().into()),
                ("domain", "translation".into()),
            ],
        );
        s.bond("cyl.A", "ta.in");
        s.bond("cyl.B", "tb.in");
        s.bond("F", "cyl.rod");
        cylinder_outputs(&mut s);
        let sys = sys_of(&s);
        let res = run(&sys, 0.5, 1e-3, 1e-9, 1e-12);
        let (x, pa, pb) = (last(&res, "x"), last(&res, "p_A"), last(&res, "p_B"));
        let f_net = force + pa * a_a() - pb * a_b();
        let pen = x - end;
        eprintln!(
            "end stop at {end}: penetration {pen:.4e} m, F/k_stop {:.4e} m, F_stop {:.1} N",
            f_net / K_STOP,
            last(&res, "F_stop")
        );
        close(pen, f_net / K_STOP, 1e-4, "penetration = F/k_stop");
        close(last(&res, "F_stop"), -f_net, 1e-4, "F_stop");
        assert!(last(&res, "v").abs() < 1e-9);
        close(pa, 2e6, 1e-6, "p_A drained");
    }
}

/// Blocked ports (unconnected), pressure difference, leakage only: no flow at the ports,
/// the leakage out of A is the leakage into B, and at every instant the oil volume is
/// conserved: sum over chambers of V/beta_e(p) dp/dt + dV/dt = 0 (with the rhs as
/// computed, beta_e from the spec's formula).
#[test]
fn cylinder_leakage_conserves_the_oil_volume() {
    let mut s = spec_with_fluid("cyl_leak");
    s.component(
        "cyl",
        "cylinder",
        &[
            ("p_A0", "10 MPa".into()),
            ("p_B0", "1 MPa".into()),
            ("c_r", "40e-6 m".into()),
        ],
    );
    cylinder_outputs(&mut s);
    let sys = sys_of(&s);
    let res = run(&sys, 0.5, 1e-3, 1e-9, 1e-12);
    let names = sys.state_names().to_vec();
    let idx = |n: &str| names.iter().position(|s| s == n).unwrap();
    let (ia, ib, ix) = (idx("cyl.CA.e"), idx("cyl.CB.e"), idx("cyl.Stop.q"));
    let beta_e = |p: f64| {
        let s = (p + 1e5).max(1e-3 * 1e5); // the component default s_min = 1e-3 p_knee
        BETA * s / (s + 1e5)
    };
    let g = PI * D_P * 64e-15 / (12.0 * MU * 0.01);
    let mut dx = vec![0.0; sys.n_states()];
    let mut worst: f64 = 0.0;
    for (k, (t, x)) in res.t.iter().zip(&res.states).enumerate() {
        sys.rhs(*t, x, &mut dx);
        let (pa, pb, pos) = (x[ia], x[ib], x[ix]);
        let v = dx[ix];
        let va = 2e-5 + a_a() * pos;
        let vb = 2e-5 + a_b() * (STROKE - pos);
        let q_leak = g * (pa - pb);
        let row = &res.rows[k];
        let out = |n: &str| row[res.names.iter().position(|c| c == n).unwrap()];
        close(out("q_leak"), q_leak, 1e-9, "q_leak = G (p_A - p_B)");
        assert!(out("q_A_in").abs() < 1e-15 && out("q_B_in").abs() < 1e-15);
        // each chamber: V/beta_e dp/dt + dV/dt = -+ q_leak
        let a = va / beta_e(pa) * dx[ia] + a_a() * v;
        let b = vb / beta_e(pb) * dx[ib] - a_b() * v;
        let scale = q_leak.abs() + a_a() * v.abs();
        assert!(
            (a + q_leak).abs() <= 1e-9 * scale,
            "chamber A: {a} vs {}",
            -q_leak
        );
        assert!(
            (b - q_leak).abs() <= 1e-9 * scale,
            "chamber B: {b} vs {q_leak}"
        );
        worst = worst.max((a + b).abs() / scale);
    }
    eprintln!("oil volume balance: worst relative residual {worst:.2e}");
    assert!(worst < 1e-9);
    // The piston moved out towards the force balance p_A A_A = p_B A_B (a lightly
    // damped oscillation about it): on average p_A fell and p_B rose.
    let mean = |n: &str| {
        let c = col(&res, n);
        let h = c.len() / 2;
        c[h..].iter().sum::<f64>() / (c.len() - h) as f64
    };
    let (pa, pb) = (mean("p_A"), mean("p_B"));
    eprintln!(
        "leakage run: mean p_A {pa:.4e} Pa, mean p_B {pb:.4e} Pa, x {:.6} m",
        last(&res, "x")
    );
    assert!(pa < 10e6 && pb > 1e6 && last(&res, "x") > 0.15);
}

#[test]
fn cylinder_example_extends_onto_the_stop() {
    let model =
        powerbond::model::load(&example("cylinder_test.toml")).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let res = run(&sys, 2.0, 1e-3, 1e-8, 1e-10);
    let (p, r, b) = (5e6, 1e10, 2000.0);
    let g = PI * D_P * 1e-15 / (12.0 * MU * 0.01);
    // Travel: the steady state between the sources (leakage included), and the
    // leakage-free closed form of the example's comment.
    let v_travel = steady(p, 0.0, r, b, g)[0];
    let v_simple = p * a_a() / (b + r * (a_a().powi(2) + a_b().powi(2)));
    close(v_travel, v_simple, 1e-3, "leakage is small");
    let (t, v) = (&res.t, col(&res, "v"));
    let k = t.iter().position(|&t| t >= 0.5).unwrap();
    eprintln!(
        "example: travel speed {:.6} m/s, steady-state formula {v_travel:.6} m/s",
        v[k]
    );
    close(v[k], v_travel, 1e-5, "travel speed");
    // At rest on the stop: only the leakage flows, p_A - p_B = P/(1 + 2 R G).
    let dp = p / (1.0 + 2.0 * r * g);
    let p_b = r * g * dp;
    let p_a = p_b + dp;
    close(last(&res, "p_A"), p_a, 1e-6, "p_A at rest");
    close(last(&res, "p_B"), p_b, 1e-6, "p_B at rest");
    let x_end = STROKE + (p_a * a_a() - p_b * a_b()) / K_STOP;
    close(
        last(&res, "x") - STROKE,
        x_end - STROKE,
        1e-4,
        "penetration",
    );
}

#[test]
fn cylinder_rejects_non_physical_values() {
    let cases: &[(&str, &str, &str)] = &[
        ("V_A0", "0 m^3", "V_A0"),
        ("V_B0", "-1e-5 m^3", "V_B0"),
        ("m_p", "-2 kg", "m_p"),
        ("M_L", "-500 kg", "M_L"),
        ("D_r", "2.5 in", "D_r"),
        ("D_r", "3 in", "D_r"),
        ("L_piston", "0.3 m", "L_piston"),
    ];
    for (param, value, named) in cases {
        let mut s = spec_with_fluid("bad");
        s.component("cyl", "cylinder", &[(*param, (*value).into())]);
        let e = model_error(&s);
        assert_eq!(e.kind, ErrorKind::NonPhysical, "{e}");
        assert!(
            e.message.contains("'cyl'") && e.message.contains(named),
            "{param} = {value}: {e}"
        );
        eprintln!("{param} = {value}: {e}");
    }
    // Both masses zero.
    let mut s = spec_with_fluid("bad");
    s.component(
        "cyl",
        "cylinder",
        &[("m_p", "0 kg".into()), ("M_L", "0 kg".into())],
    );
    assert_eq!(model_error(&s).kind, ErrorKind::NonPhysical);
    // A load-free piston (M_L = 0) is fine: one mass, no elimination.
    let mut s = spec_with_fluid("ok");
    s.component("cyl", "cylinder", &[("M_L", "0 kg".into())]);
    let sys = sys_of(&s);
    assert!(sys.report.derivative.is_empty());
    assert_eq!(sys.n_states(), 4);
}

// ---------------------------------------------------------------- accumulator

const V0: f64 = 1e-3;
const P0: f64 = 14e6;
const KAPPA: f64 = 1.4;

fn polytropic(vl: f64) -> f64 {
    P0 * (V0 / (V0 - vl)).powf(KAPPA)
}

fn acc_spec(p_init: Option<&str>, q: &str) -> ModelSpec {
    let mut s = spec_with_fluid("acc");
    let mut f: Vec<(&str, powerbond::model::Spanned)> =
        vec![("V_0", "1 L".into()), ("p_0", "14 MPa".into())];
    if let Some(p) = p_init {
        f.push(("p_init", p.into()));
    }
    s.component("acc", "accumulator", &f);
    s.component("pump", "flow_source", &[("q", q.into())]);
    s.bond("pump.out", "acc.port");
    for o in ["p_gas", "V_l", "q"] {
        s.output(o, &format!("acc.{o}"));
    }
    s.output("p_port", "pump.p");
    s
}

#[test]
fn accumulator_follows_the_polytropic_law() {
    let q = 1e-5;
    let sys = sys_of(&acc_spec(None, "1e-5"));
    let res = run(&sys, 80.0, 0.5, 1e-10, 1e-14);
    let (t, p, vl) = (res.t.clone(), col(&res, "p_gas"), col(&res, "V_l"));
    let mut checked = 0;
    for k in 0..t.len() {
        close(vl[k] + 1e-30, q * t[k] + 1e-30, 1e-8, "V_l = Q t");
        if vl[k] > 0.0 {
            close(p[k], polytropic(vl[k]), 1e-10, "p_gas(V_l)");
            checked += 1;
        }
    }
    assert!(checked > 100);
    // At half and at 80 % fill.
    let at = |tt: f64| p[t.iter().position(|&x| (x - tt).abs() < 1e-9).unwrap()];
    close(at(50.0), P0 * 2f64.powf(KAPPA), 1e-7, "half full");
    close(at(80.0), P0 * 5f64.powf(KAPPA), 1e-7, "80 % full");
    // Port pressure = gas pressure + R_in q.
    close(
        last(&res, "p_port"),
        last(&res, "p_gas") + 1e7 * q,
        1e-9,
        "inlet drop",
    );
    close(last(&res, "q"), q, 1e-12, "q");
}

#[test]
fn accumulator_initial_volume_is_consistent_with_p_init() {
    // Above the precharge: on the polytropic branch.
    let sys = sys_of(&acc_spec(Some("20 MPa"), "0"));
    let vl0 = V0 * (1.0 - (P0 / 20e6).powf(1.0 / KAPPA));
    close(param(&sys, "acc.V_l0"), vl0, 1e-12, "V_l0");
    let res = run(&sys, 0.1, 0.01, 1e-10, 1e-14);
    close(col(&res, "p_gas")[0], 20e6, 1e-10, "p_gas(0)");
    close(last(&res, "p_gas"), 20e6, 1e-10, "p_gas at rest");
    // Below the precharge: empty, on the stiff branch; filling passes p_0 continuously.
    let sys = sys_of(&acc_spec(Some("1 MPa"), "1e-8"));
    let vl0 = (1e6 - P0) * 1e-6 / BETA;
    close(param(&sys, "acc.V_l0"), vl0, 1e-12, "V_l0 (empty)");
    let res = run(&sys, 1.0, 1e-3, 1e-10, 1e-16);
    let (t, p) = (res.t.clone(), col(&res, "p_gas"));
    close(p[0], 1e6, 1e-9, "p_gas(0), empty");
    for k in 0..t.len() {
        let vl = vl0 + 1e-8 * t[k];
        let expect = if vl < 0.0 {
            P0 + BETA / 1e-6 * vl
        } else {
            polytropic(vl)
        };
        close(p[k], expect, 1e-6, "p_gas while filling");
    }
    assert!(*p.last().unwrap() > P0);
    // Default p_init = p_0: V_l0 = 0.
    let sys = sys_of(&acc_spec(None, "0"));
    assert_eq!(param(&sys, "acc.V_l0"), 0.0);
}

#[test]
fn accumulator_charges_from_a_pressure_source() {
    let mut s = spec_with_fluid("acc_p");
    s.component(
        "acc",
        "accumulator",
        &[("V_0", "1 L".into()), ("p_0", "14 MPa".into())],
    );
    s.component("src", "pressure_source", &[("P", "20 MPa".into())]);
    s.bond("src.out", "acc.port");
    s.output("p_gas", "acc.p_gas");
    s.output("V_l", "acc.V_l");
    let sys = sys_of(&s);
    assert_eq!(sys.n_states(), 1);
    let res = run(&sys, 0.05, 1e-3, 1e-10, 1e-14);
    close(last(&res, "p_gas"), 20e6, 1e-8, "p_gas");
    let vl = V0 * (1.0 - (P0 / 20e6).powf(1.0 / KAPPA));
    close(last(&res, "V_l"), vl, 1e-7, "V_l");
}

#[test]
fn accumulator_example_runs() {
    let model =
        powerbond::model::load(&example("accumulator_test.toml")).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let res = run(&sys, 50.0, 0.1, 1e-8, 1e-12);
    close(
        last(&res, "p_gas"),
        P0 * 2f64.powf(KAPPA),
        1e-6,
        "half full",
    );
}

#[test]
fn accumulator_rejects_non_physical_values() {
    for (param, value) in [("V_0", "0 m^3"), ("p_0", "-1 MPa"), ("V_eps", "0 m^3")] {
        let mut s = spec_with_fluid("bad");
        let mut f: Vec<(&str, powerbond::model::Spanned)> =
            vec![("V_0", "1 L".into()), ("p_0", "14 MPa".into())];
        f.retain(|(k, _)| *k != param);
        f.push((param, value.into()));
        s.component("acc", "accumulator", &f);
        let e = model_error(&s);
        assert_eq!(e.kind, ErrorKind::NonPhysical, "{e}");
        assert!(
            e.message.contains("'acc'") && e.message.contains(param),
            "{e}"
        );
    }
    // V_0 and p_0 are required.
    let mut s = spec_with_fluid("bad");
    s.component("acc", "accumulator", &[("V_0", "1 L".into())]);
    let e = model_error(&s);
    assert_eq!(e.kind, ErrorKind::Missing, "{e}");
    assert!(e.message.contains("p_0"), "{e}");
}

// ---------------------------------------------------------------- hose

const D_HOSE: f64 = 0.0254;

fn r_h() -> f64 {
    128.0 * MU * 0.2 / (PI * D_HOSE.powi(4))
}

#[test]
fn hose_derived_parameters() {
    let mut s = spec_with_fluid("hose_p");
    s.component("hose", "hose", &[("D", "1 in".into())]);
    let sys = sys_of(&s);
    let a = PI * D_HOSE * D_HOSE / 4.0;
    let beta_h = 1.0 / (1.0 / BETA + D_HOSE / (30e6 * 6e-3));
    close(param(&sys, "hose.A"), a, 1e-12, "A");
    close(param(&sys, "hose.beta_h"), beta_h, 1e-12, "beta_h");
    close(param(&sys, "hose.R_h"), r_h(), 1e-12, "R_h");
    close(param(&sys, "hose.I_h"), RHO * 0.2 / a, 1e-12, "I_h");
    close(param(&sys, "hose.C_h"), a * 0.2 / beta_h, 1e-12, "C_h");
    eprintln!(
        "1 in hose: beta_h = {beta_h:.4e} Pa, C_h = {:.4e} m^3/Pa, R_h = {:.4e} Pa s/m^3, I_h = {:.4e} kg/m^4",
        a * 0.2 / beta_h,
        r_h(),
        RHO * 0.2 / a
    );
    // Unconnected: both ends closed, one pressure state (C) and the I eliminated.
    assert_eq!(sys.n_states(), 1, "{:?}", sys.state_names());
}

#[test]
fn hose_steady_laminar_flow() {
    let dp = 1e3;
    for n in ["1", "5"] {
        let mut s = spec_with_fluid("hose_q");
        s.component("src", "pressure_source", &[("P", "1 kPa".into())]);
        s.component(
            "hose",
            "hose",
            &[("D", "1 in".into()), ("segments", n.into())],
        );
        s.component("tank", "tank", &[]);
        s.bond("src.out", "hose.a");
        s.bond("hose.b", "tank.in");
        s.output("q_b", "hose.q_b");
        s.output("p_a", "hose.p_a");
        s.output("p_b", "hose.p_b");
        let sys = sys_of(&s);
        let nn: usize = n.parse().unwrap();
        // a-end C eliminated (ideal source), the rest integral.
        assert_eq!(sys.n_states(), 2 * nn - 1, "{:?}", sys.state_names());
        let res = run(&sys, 15.0, 0.01, 1e-10, 1e-14);
        eprintln!(
            "hose N = {n}: steady q_b = {:.6e} m^3/s, dp/R_h = {:.6e}",
            last(&res, "q_b"),
            dp / r_h()
        );
        close(last(&res, "q_b"), dp / r_h(), 1e-6, "q = dp / R_h");
        close(last(&res, "p_a"), dp, 1e-9, "p_a");
        assert!(last(&res, "p_b").abs() < 1e-9);
    }
}

#[test]
fn hose_pressure_equalises_behind_a_closed_end() {
    let model =
        powerbond::model::load(&example("hose_test.toml")).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    // 5 pressures + 4 flows (the last I is eliminated by the closed end).
    assert_eq!(sys.n_states(), 9, "{:?}", sys.state_names());
    let res = run(&sys, 2.0, 1e-3, 1e-8, 1e-10);
    for p in ["p_a", "p_3", "p_b"] {
        close(last(&res, p), 10e6, 1e-4, p);
    }
    for q in ["q_1", "q_b"] {
        assert!(last(&res, q).abs() < 1e-8, "{q} = {}", last(&res, q));
    }
    // During the ramp the far end lags the near end only a little (quasi-static).
    let (pa, pb) = (col(&res, "p_a"), col(&res, "p_b"));
    let k = res.t.iter().position(|&t| t >= 0.25).unwrap();
    assert!(pb[k] > 0.9 * pa[k] && pb[k] < 1.1 * pa[k]);
    // A closed end by a zero-flow source behaves the same.
    let mut s = spec_with_fluid("hose_c");
    s.component(
        "src",
        "pressure_source",
        &[
            ("p", "min(t / 0.5[s], 1) * 10[MPa]".into()),
            ("R", "1e8 Pa*s/m^3".into()),
        ],
    );
    s.component(
        "hose",
        "hose",
        &[("D", "1 in".into()), ("segments", "5".into())],
    );
    s.component("plug", "flow_source", &[("Q", "0 m^3/s".into())]);
    s.bond("src.out", "hose.a");
    s.bond("plug.out", "hose.b");
    s.output("p_b", "hose.p_b");
    let res2 = run(&sys_of(&s), 2.0, 1e-3, 1e-8, 1e-10);
    close(
        last(&res2, "p_b"),
        last(&res, "p_b"),
        1e-6,
        "closed by a source",
    );
}

#[test]
fn hose_segments_must_be_a_positive_integer() {
    for bad in ["2.5", "0", "-1", "N"] {
        let mut s = spec_with_fluid("hose_bad");
        s.param("N", 3.0);
        s.component(
            "hose",
            "hose",
            &[("D", "1 in".into()), ("segments", bad.into())],
        );
        let e = model_error(&s);
        assert_eq!(e.kind, ErrorKind::NonPhysical, "{bad}: {e}");
        assert!(
            e.message.contains("'hose'") && e.message.contains("segments"),
            "{e}"
        );
    }
    // A plain number works too.
    let mut s = spec_with_fluid("hose_ok");
    s.component(
        "hose",
        "hose",
        &[("D", "1 in".into()), ("segments", 3.0.into())],
    );
    let sys = sys_of(&s);
    assert_eq!(sys.n_states(), 5);
    // Diameter checked.
    let mut s = spec_with_fluid("hose_bad");
    s.component("hose", "hose", &[("D", "0 m".into())]);
    let e = model_error(&s);
    assert!(e.message.contains("'D'"), "{e}");
}
