//! Analysis: linearisation, steady states, frequency response and time-domain metrics,
//! each compared with a closed form. One idea (the analysis against hand-derived
//! solutions, sharing the small models at the top), so the file stays whole.

use powerbond::analysis::{
    bode, dc_gain, linearize, modes, poles, response_at, state_at, steady_state, steady_state_with,
    step_metrics, tracking_error, zeros, AnalysisError, Complex64, Matrix, SteadyStateOptions,
    StepOptions,
};
use powerbond::compile::{compile, CompileOptions, System};
use powerbond::model::ModelSpec;
use powerbond::sim::simulate_from;
use powerbond::solve::{Method, SolverOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/verification")
        .join(name)
}

fn compile_with(model: &powerbond::graph::Model, inputs: &[&str]) -> System {
    compile(
        model,
        &CompileOptions {
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn example_system(name: &str, inputs: &[&str]) -> System {
    let model = powerbond::model::load(&example(name)).unwrap_or_else(|e| panic!("{e}"));
    compile_with(&model, inputs)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Mass-spring-damper Se(F) - 1 - (I m, C 1/k, R r) with m = 1, k = wn^2, r = 2 zeta wn:
/// q(s)/F(s) = 1 / (s^2 + 2 zeta wn s + wn^2).
fn second_order(zeta: f64, wn: f64) -> System {
    let mut spec = ModelSpec::new("msd");
    spec.param("m", 1.0)
        .param("k", wn * wn)
        .param("r", 2.0 * zeta * wn);
    spec.element("F", "Se", &[("effort", 0.0.into())]);
    spec.element("J", "1", &[]);
    spec.element("Mass", "I", &[("I", "m".into())]);
    spec.element("Spring", "C", &[("C", "1 / k".into())]);
    spec.element("Damper", "R", &[("R", "r".into())]);
    spec.bond("F", "J")
        .bond("J", "Mass")
        .bond("J", "Spring")
        .bond("J", "Damper");
    spec.output("x", "Spring.q").output("v", "Mass.f");
    let model = powerbond::model::build(&spec).unwrap_or_else(|e| panic!("{e}"));
    compile_with(&model, &["F"])
}

#[test]
fn second_order_peak_and_phase_crossing_match_closed_forms() {
    let wn = 2.0 * PI * 10.0; // 10 Hz
    for zeta in [0.1, 0.3, 0.48, 0.6] {
        let sys = second_order(zeta, wn);
        let lm = linearize(&sys, 0.0, sys.x0(), &["x"]).unwrap();
        let fr = bode(&lm, "F", "x", 0.01, 1000.0, 301).unwrap();
        // every grid point against the transfer function
        for (f, h) in fr.frequency_hz.iter().zip(&fr.response) {
            let s = Complex64::new(0.0, 2.0 * PI * f);
            let want = Complex64::new(1.0, 0.0) / (s * s + s * (2.0 * zeta * wn) + wn * wn);
            assert!((h - want).norm() <= 1e-9 * want.norm(), "zeta {zeta} f {f}");
        }
        let peak = fr.peak().unwrap();
        assert!(!peak.at_edge);
        let want_mag = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()) / (wn * wn);
        let want_f = wn * (1.0 - 2.0 * zeta * zeta).sqrt() / (2.0 * PI);
        assert!(
            rel(peak.magnitude, want_mag) < 1e-10,
            "zeta {zeta}: peak {peak:?}"
        );
        assert!(
            rel(peak.frequency_hz, want_f) < 1e-6,
            "zeta {zeta}: peak at {} Hz, want {want_f}",
            peak.frequency_hz
        );
        let f90 = fr.phase_crossing_hz(-90.0).unwrap().unwrap();
        assert!(rel(f90, 10.0) < 1e-9, "zeta {zeta}: -90 deg at {f90} Hz");
        // phase starts at 0 and ends near -180, continuous
        assert!(fr.phase_deg[0].abs() < 1.0);
        assert!((fr.phase_deg.last().unwrap() + 180.0).abs() < 1.0);
        for w in fr.phase_deg.windows(2) {
            assert!((w[1] - w[0]).abs() < 30.0);
        }
        // poles: -zeta wn +- j wn sqrt(1 - zeta^2)
        let m = modes(&lm).unwrap();
        assert_eq!(m.len(), 1);
        assert!(m[0].oscillatory);
        assert!(rel(m[0].natural_frequency_rad_s, wn) < 1e-12);
        assert!(rel(m[0].damping_ratio, zeta) < 1e-12);
        assert!(rel(m[0].pole.im, wn * (1.0 - zeta * zeta).sqrt()) < 1e-12);
        // no finite zeros from F to x; from F to v one zero at the origin
        assert!(zeros(&lm, "F", "x").unwrap().is_empty());
        let lm_v = linearize(&sys, 0.0, sys.x0(), &["v"]).unwrap();
        let z = zeros(&lm_v, "F", "v").unwrap();
        assert_eq!(z.len(), 1, "{z:?}");
        assert!(z[0].norm() < 1e-9 * wn, "{z:?}");
    }
}

#[test]
fn first_order_bandwidth_is_one_over_tau() {
    // Se - 1 - (R, C): v_C / v_s = 1 / (R C s + 1)
    let (r, c) = (1e3, 2e-6);
    let tau = r * c;
    let mut spec = ModelSpec::new("rc");
    spec.param("Rv", r).param("Cv", c);
    spec.element("Vs", "Se", &[("effort", 1.0.into())]);
    spec.element("J", "1", &[]);
    spec.element("Res", "R", &[("R", "Rv".into())]);
    spec.element("Cap", "C", &[("C", "Cv".into())]);
    spec.bond("Vs", "J").bond("J", "Res").bond("J", "Cap");
    spec.output("vc", "Cap.e");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile_with(&model, &["Vs"]);
    let lm = linearize(&sys, 0.0, sys.x0(), &[]).unwrap();
    let fr = bode(&lm, "Vs", "vc", 0.1, 1e5, 61).unwrap();
    assert!(rel(dc_gain(&lm, "Vs", "vc").unwrap().unwrap(), 1.0) < 1e-12);
    let bw = fr.bandwidth_hz().unwrap().unwrap();
    let want = 1.0 / (2.0 * PI * tau);
    assert!(rel(bw, want) < 1e-3, "bandwidth {bw} Hz, want {want}");
    assert!(
        rel(bw, want) < 1e-9,
        "bandwidth {bw} Hz, want {want} (refined)"
    );
    // -45 deg at the corner, phase within (-90, 0]
    let f45 = fr.phase_crossing_hz(-45.0).unwrap().unwrap();
    assert!(rel(f45, want) < 1e-9);
    // a first-order lag has no resonant peak: the maximum is at the low edge
    assert!(fr.peak().unwrap().at_edge);
    // CSV
    let csv = fr.to_csv();
    assert!(csv.starts_with("frequency_hz,magnitude_db,phase_deg\n"));
    assert_eq!(csv.lines().count(), 62);
}

#[test]
fn dc_motor_frequency_response_equals_transfer_function() {
    let (ra, l, k, j, b) = (1.2, 0.005, 0.05, 2e-5, 1e-5);
    let tf = |f: f64| {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let one = Complex64::new(1.0, 0.0);
        (one * k) / ((s * l + ra) * (s * j + b) + k * k)
    };
    for input in ["Vin", "V"] {
        let sys = example_system("dc_motor.toml", &[input]);
        let lm = linearize(&sys, 0.0, sys.x0(), &["omega"]).unwrap();
        assert_eq!(lm.input_names, vec![input.to_string()]);
        let fr = bode(&lm, input, "omega", 1e-3, 1e5, 200).unwrap();
        assert_eq!(fr.frequency_hz.len(), 200);
        assert!(rel(fr.frequency_hz[0], 1e-3) < 1e-15 && *fr.frequency_hz.last().unwrap() == 1e5);
        for (f, h) in fr.frequency_hz.iter().zip(&fr.response) {
            let want = tf(*f);
            assert!(
                (h - want).norm() <= 1e-9 * want.norm(),
                "{input}: f = {f}: {h} vs {want}"
            );
            let mag_db = 20.0 * want.norm().log10();
            let k = fr.frequency_hz.iter().position(|x| x == f).unwrap();
            assert!((fr.magnitude_db[k] - mag_db).abs() < 1e-8);
        }
        let h = response_at(&lm, input, "omega", 3.0).unwrap();
        assert!((h - tf(3.0)).norm() <= 1e-9 * tf(3.0).norm());
        // phase: from 0 to -180 continuously
        assert!(fr.phase_deg[0].abs() < 1.0);
        assert!((fr.phase_deg.last().unwrap() + 180.0).abs() < 1.0);
    }
}

#[test]
fn dc_motor_poles_and_zeros_are_the_polynomial_roots() {
    let (ra, l, k, j, b): (f64, f64, f64, f64, f64) = (1.2, 0.005, 0.05, 2e-5, 1e-5);
    let sys = example_system("dc_motor.toml", &["Vin"]);
    let lm = linearize(&sys, 0.0, sys.x0(), &["omega", "i"]).unwrap();
    // (L s + Ra)(J s + b) + K^2 = L J s^2 + (L b + Ra J) s + (Ra b + K^2)
    let (a2, a1, a0) = (l * j, l * b + ra * j, ra * b + k * k);
    let disc = a1 * a1 - 4.0 * a2 * a0;
    let p = poles(&lm).unwrap();
    assert_eq!(p.len(), 2);
    let roots: Vec<Complex64> = if disc >= 0.0 {
        vec![
            Complex64::new((-a1 - disc.sqrt()) / (2.0 * a2), 0.0),
            Complex64::new((-a1 + disc.sqrt()) / (2.0 * a2), 0.0),
        ]
    } else {
        let im = (-disc).sqrt() / (2.0 * a2);
        vec![
            Complex64::new(-a1 / (2.0 * a2), -im),
            Complex64::new(-a1 / (2.0 * a2), im),
        ]
    };
    for r in &roots {
        assert!(
            p.iter().any(|q| (q - r).norm() <= 1e-9 * r.norm()),
            "root {r} not among poles {p:?}"
        );
    }
    let wn = (a0 / a2).sqrt();
    let zeta = a1 / (2.0 * (a0 * a2).sqrt());
    let m = modes(&lm).unwrap();
    if zeta < 1.0 {
        assert_eq!(m.len(), 1);
        assert!(rel(m[0].natural_frequency_rad_s, wn) < 1e-9);
        assert!(rel(m[0].damping_ratio, zeta) < 1e-9);
        assert!(rel(m[0].natural_frequency_hz, wn / (2.0 * PI)) < 1e-9);
    } else {
        // overdamped: two real modes whose product and sum give wn and zeta
        assert_eq!(m.len(), 2);
        let (p1, p2) = (m[0].pole.re, m[1].pole.re);
        assert!(rel((p1 * p2).sqrt(), wn) < 1e-9);
        assert!(rel(-(p1 + p2) / (2.0 * wn), zeta) < 1e-9);
    }
    // zeros: none to omega; to i, (J s + b) -> s = -b/J
    assert!(zeros(&lm, "Vin", "omega").unwrap().is_empty());
    let z = zeros(&lm, "Vin", "i").unwrap();
    assert_eq!(z.len(), 1, "{z:?}");
    assert!(rel(z[0].re, -b / j) < 1e-9 && z[0].im == 0.0, "{z:?}");
}

#[test]
fn dc_motor_steady_state_matches_closed_form() {
    let (v, ra, k, b) = (12.0, 1.2, 0.05, 1e-5);
    let sys = example_system("dc_motor.toml", &["Vin"]);
    let x = steady_state(&sys, sys.x0(), 0.0).unwrap();
    let mut dx = vec![0.0; 2];
    sys.rhs(0.0, &x, &mut dx);
    let lm = linearize(&sys, 0.0, &x, &["omega", "i"]).unwrap();
    let omega = k * v / (ra * b + k * k);
    let i = b * omega / k;
    assert!(rel(lm.y_op[0], omega) < 1e-12, "omega {}", lm.y_op[0]);
    assert!(rel(lm.y_op[1], i) < 1e-12, "i {}", lm.y_op[1]);
    assert!(lm.dx_op.iter().all(|d| d.abs() < 1e-9));
    // the steady state equals the end of a long simulation
    let opts = SolverOptions {
        method: Method::Bdf,
        rtol: 1e-10,
        atol: vec![1e-12],
        t_end: 1.0,
        dt_out: 0.01,
        ..SolverOptions::default()
    };
    let xs = state_at(&sys, 1.0, &opts).unwrap();
    for (a, b) in xs.iter().zip(&x) {
        assert!(rel(*a, *b) < 1e-6, "{xs:?} vs {x:?}");
    }
    let x_half = state_at(&sys, 0.004, &opts).unwrap();
    assert!(x_half.iter().zip(&x).any(|(a, b)| rel(*a, *b) > 1e-3));
}

#[test]
fn pure_integrator_has_no_steady_state() {
    // Sf(Q) into a C: dq/dt = Q, no restoring term.
    let mut spec = ModelSpec::new("integrator");
    spec.param("Q", 1e-3).param("Cap", 1e-6);
    spec.element("Pump", "Sf", &[("flow", "Q".into())]);
    spec.element("Tank", "C", &[("C", "Cap".into())]);
    spec.bond("Pump", "Tank");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile_with(&model, &[]);
    let err = steady_state(&sys, sys.x0(), 0.0).unwrap_err();
    let msg = err.to_string();
    match &err {
        AnalysisError::NoEquilibrium {
            state,
            undetermined,
            residual,
        } => {
            assert_eq!(state, &sys.state_names()[0]);
            assert_eq!(undetermined, &vec![sys.state_names()[0].clone()]);
            assert!(rel(*residual, 1e-3) < 1e-12);
        }
        e => panic!("expected NoEquilibrium, got {e}"),
    }
    assert!(
        msg.contains("no steady state") && msg.contains(&sys.state_names()[0]),
        "{msg}"
    );

    // With a free mass added whose velocity decays (1 - (I, R)), the state is undetermined
    // but the equations are consistent: the position keeps the guess.
    let mut spec = ModelSpec::new("free");
    spec.param("m", 2.0).param("b", 3.0).param("k", 5.0);
    spec.element("J", "1", &[]);
    spec.element("Mass", "I", &[("I", "m".into()), ("p0", 1.0.into())]);
    spec.element("Fric", "R", &[("R", "b".into())]);
    spec.bond("J", "Mass").bond("J", "Fric");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile_with(&model, &[]);
    let ss = steady_state_with(&sys, &[1.0], 0.0, &SteadyStateOptions::default()).unwrap();
    assert!(ss.x[0].abs() < 1e-12);
    assert!(ss.undetermined.is_empty());
}

#[test]
fn steady_state_not_found_reports_iterations_and_state() {
    // Tank with inflow and orifice: Newton converges; with one iteration allowed it cannot.
    let sys = tank_with_inflow(&["Qin"]);
    let err = steady_state_with(
        &sys,
        sys.x0(),
        0.0,
        &SteadyStateOptions {
            max_iterations: 1,
            ..Default::default()
        },
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with("steady state not found after 1 Newton iterations (residual"),
        "{msg}"
    );
    assert!(msg.contains(&sys.state_names()[0]), "{msg}");
    // wrong length guess
    assert!(matches!(
        steady_state(&sys, &[1.0, 2.0], 0.0),
        Err(AnalysisError::Dimension { .. })
    ));
}

/// examples/verification/tank_orifice.toml with an inflow source Sf(Qin) on a 0-junction.
fn tank_with_inflow(inputs: &[&str]) -> System {
    let text = std::fs::read_to_string(example("tank_orifice.toml")).unwrap();
    let text = text
        .replace(
            "dp_reg = \"0.01 Pa\"",
            "dp_reg = \"0.01 Pa\"\nQin = \"1e-3 m^3/s\"",
        )
        .replace(
            "[elements]",
            "[elements]\nInflow = { type = \"Sf\", flow = \"Qin\", domain = \"hydraulic\" }\nN = { type = \"0\" }",
        )
        .replace(
            "b1 = \"Tank -> Hole\"",
            "b0 = \"Inflow -> N\"\nb1 = \"N -> Tank\"\nb2 = \"N -> Hole\"",
        );
    let model =
        powerbond::model::load_str("tank_inflow.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    compile_with(&model, inputs)
}

/// p with K p / (p^2 + d^2)^(1/4) = Q (the regularised orifice), solved exactly.
fn orifice_pressure(q: f64, k: f64, d: f64) -> f64 {
    let s4 = (q / k).powi(4);
    ((s4 + (s4 * s4 + 4.0 * s4 * d * d).sqrt()) / 2.0).sqrt()
}

#[test]
fn nonlinear_tank_steady_state_and_small_step_agree_with_linear_model() {
    let (a, rho, g, k, d) = (0.5, 1000.0, 9.81, 2e-4, 0.01);
    let q0 = 1e-3;
    let mut sys = tank_with_inflow(&["Qin"]);
    let x_ss = steady_state(&sys, sys.x0(), 0.0).unwrap();
    let h_ss = orifice_pressure(q0, k, d) / (rho * g);
    let lm = linearize(&sys, 0.0, &x_ss, &["h"]).unwrap();
    assert!(
        rel(lm.y_op[0], h_ss) < 1e-10,
        "h {} want {h_ss}",
        lm.y_op[0]
    );
    assert_eq!(lm.u_op, vec![q0]);
    // one state: d(dx)/dt = a11 dx + b1 du; dh = c1 dx
    let (a11, b1, c1) = (lm.a[0][0], lm.b[0][0], lm.c[0][0]);
    assert!(a11 < 0.0);
    // closed form of the linearisation: h' = (Qin - K sqrt(rho g h)) / A ->
    // a = -K sqrt(rho g) / (2 A sqrt(h)) (ignoring the tiny regularisation)
    assert!(rel(a11, -k * (rho * g).sqrt() / (2.0 * a * h_ss.sqrt())) < 1e-6);
    let du = 0.01 * q0; // 1 % step of the inflow
    sys.set_param("Qin", q0 + du).unwrap();
    let t_end = 5.0 / -a11;
    let opts = SolverOptions {
        method: Method::Bdf,
        rtol: 1e-10,
        atol: vec![1e-12],
        t_end,
        dt_out: t_end / 200.0,
        ..SolverOptions::default()
    };
    let r = simulate_from(&sys, &x_ss, &opts);
    assert!(r.error.is_none());
    let h = r.column("h").unwrap();
    let final_lin = c1 * (-b1 / a11) * du;
    let mut worst = 0.0f64;
    for (t, hv) in r.t.iter().zip(&h) {
        let lin = c1 * (-b1 / a11) * du * (1.0 - (a11 * t).exp());
        worst = worst.max(((hv - h_ss) - lin).abs() / final_lin.abs());
    }
    assert!(worst < 0.02, "nonlinear vs linear: {worst} of the step");
    // the nonlinear new steady state (h ~ Q^2) is 2.01 % up, the linear 2 %
    assert!(worst > 1e-4, "the model is nonlinear: {worst}");
}

#[test]
fn linearize_errors_and_writers() {
    let sys = example_system("dc_motor.toml", &["Vin"]);
    let err = linearize(&sys, 0.0, sys.x0(), &["speed"]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown output 'speed' (the system's outputs are: i, omega)"
    );
    assert!(matches!(
        linearize(&sys, 0.0, &[0.0], &[]),
        Err(AnalysisError::Dimension { .. })
    ));
    assert!(matches!(
        linearize(&sys, 0.0, &[f64::NAN, 0.0], &[]),
        Err(AnalysisError::NonFinite { .. })
    ));
    let lm = linearize(&sys, 0.0, sys.x0(), &[]).unwrap();
    assert_eq!(lm.output_names, vec!["i", "omega"]);
    let e = bode(&lm, "V", "omega", 1.0, 10.0, 10).unwrap_err();
    assert!(e.to_string().contains("Vin"), "{e}");
    assert!(bode(&lm, "Vin", "omega", 10.0, 1.0, 10).is_err());
    assert!(bode(&lm, "Vin", "omega", 1.0, 10.0, 1).is_err());
    // A of the DC motor (states are momenta p_L = L i, p_J = J omega):
    // dp_L/dt = V - Ra p_L / L - K p_J / J, dp_J/dt = K p_L / L - b p_J / J
    let (ra, l, k, j, b) = (1.2, 0.005, 0.05, 2e-5, 1e-5);
    let want_a = [[-ra / l, -k / j], [k / l, -b / j]];
    let names = lm.state_names.clone();
    let il = names.iter().position(|n| n.starts_with("La")).unwrap();
    let ij = 1 - il;
    let order = [il, ij];
    for r in 0..2 {
        for c in 0..2 {
            let got = lm.a[order[r]][order[c]];
            assert!(rel(got, want_a[r][c]) < 1e-12, "A[{r}][{c}] {got}");
        }
    }
    assert_eq!(lm.b[il][0], 1.0);
    assert_eq!(lm.b[ij][0], 0.0);
    let csv = lm.to_csv(Matrix::A);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0], format!("A,{},{}", names[0], names[1]));
    assert!(lines[1].starts_with(&format!("{},", names[0])));
    let vals: Vec<f64> = lines[1]
        .split(',')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(vals, lm.a[0]);
    let b_csv = lm.to_csv(Matrix::B);
    assert!(b_csv.starts_with("B,Vin\n"));
    let m = lm.to_matlab();
    assert!(m.contains("A = [") && m.contains("D = [0;") && m.contains("input_names = {'Vin'};"));
    let py = lm.to_python();
    assert!(py.contains("A_shape = (2, 2)") && py.contains("input_names = [\"Vin\"]"));
    // every number written round-trips
    for line in m.lines().filter(|l| l.starts_with("A = [")) {
        let inner = line.trim_start_matches("A = [");
        let first: f64 = inner.split_whitespace().next().unwrap().parse().unwrap();
        assert_eq!(first, lm.a[0][0]);
    }
}

#[test]
fn metrics_of_first_order_step() {
    let tau = 0.5;
    let n = 40_001;
    let t: Vec<f64> = (0..n)
        .map(|k| 20.0 * tau * k as f64 / (n - 1) as f64)
        .collect();
    let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
    let r = vec![1.0; n];
    let m = step_metrics(&t, &y, Some(&r), &StepOptions::default()).unwrap();
    assert!(rel(m.rise_time.unwrap(), tau * 9f64.ln()) < 1e-6, "{m:?}");
    assert!(rel(m.t10.unwrap(), tau * (1.0f64 / 0.9).ln()) < 1e-6);
    assert!(
        rel(m.settling_time_2.unwrap(), tau * 50f64.ln()) < 1e-6,
        "{m:?}"
    );
    assert!(
        rel(m.settling_time_5.unwrap(), tau * 20f64.ln()) < 1e-6,
        "{m:?}"
    );
    assert_eq!(m.overshoot_percent, 0.0);
    assert!(m.steady_state_error.unwrap().abs() < 1e-8);
    // a falling step gives the same times
    let yd: Vec<f64> = y.iter().map(|v| 3.0 - 2.0 * v).collect();
    let md = step_metrics(&t, &yd, None, &StepOptions::default()).unwrap();
    assert!(rel(md.rise_time.unwrap(), tau * 9f64.ln()) < 1e-6);
    assert!(rel(md.step, -2.0) < 1e-8);
    // a step at t = 1 s on a signal that is flat before
    let ys: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 1.0 {
                0.0
            } else {
                1.0 - (-(t - 1.0) / tau).exp()
            }
        })
        .collect();
    let ms = step_metrics(
        &t,
        &ys,
        None,
        &StepOptions {
            t_step: Some(1.0),
            final_value: Some(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        rel(ms.settling_time_2.unwrap(), tau * 50f64.ln()) < 1e-6,
        "{ms:?}"
    );
}

#[test]
fn metrics_of_underdamped_step() {
    let (zeta, wn) = (0.3, 2.0);
    let wd = wn * (1.0f64 - zeta * zeta).sqrt();
    let t_end = 40.0 / (zeta * wn);
    let n = 200_001;
    let t: Vec<f64> = (0..n).map(|k| t_end * k as f64 / (n - 1) as f64).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            1.0 - (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
        })
        .collect();
    let m = step_metrics(&t, &y, None, &StepOptions::default()).unwrap();
    let want = (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp() * 100.0;
    assert!(
        rel(m.overshoot_percent, want) < 1e-6,
        "{} vs {want}",
        m.overshoot_percent
    );
    assert!((m.peak_time - PI / wd).abs() <= t_end / (n - 1) as f64);
    // settling inside the 2 % band: the envelope bound e^(-zeta wn t)/sqrt(1-zeta^2) = 0.02
    let ts_env = -(0.02 * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
    let ts = m.settling_time_2.unwrap();
    assert!(
        ts <= ts_env && ts > 0.7 * ts_env,
        "{ts} vs envelope {ts_env}"
    );
}

#[test]
fn tracking_error_of_a_sine() {
    let (amp, f) = (0.3, 5.0);
    let n = 10_001;
    let t: Vec<f64> = (0..n).map(|k| 2.0 * k as f64 / (n - 1) as f64).collect();
    let r: Vec<f64> = t
        .iter()
        .map(|t| amp * (2.0 * PI * f * t).sin() + 1.0)
        .collect();
    let y = vec![1.0; n];
    let e = tracking_error(&t, &y, &r, 0.0, 2.0).unwrap();
    assert!(rel(e.rms, amp / 2f64.sqrt()) < 1e-5, "{e:?}");
    assert!(e.mean.abs() < 1e-9);
    assert!(rel(e.max_abs, amp) < 1e-6);
    // window of exactly one period not on sample instants
    let e1 = tracking_error(&t, &y, &r, 0.10003, 0.30003).unwrap();
    assert!(rel(e1.rms, amp / 2f64.sqrt()) < 1e-5, "{e1:?}");
    assert!(tracking_error(&t, &y, &r, 1.0, 3.0).is_err());
}

#[test]
fn metrics_reject_bad_signals() {
    let t = [0.0, 1.0, 2.0];
    assert!(matches!(
        step_metrics(&[], &[], None, &StepOptions::default()),
        Err(AnalysisError::Signal { .. })
    ));
    assert!(matches!(
        step_metrics(&[0.0], &[1.0], None, &StepOptions::default()),
        Err(AnalysisError::Signal { .. })
    ));
    assert!(matches!(
        step_metrics(&t, &[0.0, f64::NAN, 1.0], None, &StepOptions::default()),
        Err(AnalysisError::NonFinite { index: Some(1), .. })
    ));
    assert!(matches!(
        step_metrics(&t, &[0.0, 1.0], None, &StepOptions::default()),
        Err(AnalysisError::Dimension { .. })
    ));
    let e = step_metrics(&t, &[2.0, 3.0, 2.0], None, &StepOptions::default()).unwrap_err();
    assert!(matches!(e, AnalysisError::ZeroStep { .. }));
    assert!(e.to_string().contains("step is zero"), "{e}");
    assert!(step_metrics(
        &[0.0, 2.0, 1.0],
        &[0.0, 1.0, 2.0],
        None,
        &StepOptions::default()
    )
    .is_err());
}

/// A hand-built LinearModel: three first-order lags in series, L(s) = K / (s + 1)^3.
fn triple_lag(k: f64) -> powerbond::analysis::LinearModel {
    powerbond::analysis::LinearModel {
        a: vec![
            vec![-1.0, 0.0, 0.0],
            vec![1.0, -1.0, 0.0],
            vec![0.0, 1.0, -1.0],
        ],
        b: vec![vec![1.0], vec![0.0], vec![0.0]],
        c: vec![vec![0.0, 0.0, k]],
        d: vec![vec![0.0]],
        state_names: vec!["x1".into(), "x2".into(), "x3".into()],
        input_names: vec!["u".into()],
        output_names: vec!["y".into()],
        x_op: vec![0.0; 3],
        t_op: 0.0,
        u_op: vec![0.0],
        y_op: vec![0.0],
        dx_op: vec![0.0; 3],
    }
}

#[test]
fn margins_of_a_triple_lag_match_closed_forms() {
    let k = 4.0;
    let lm = triple_lag(k);
    let fr = bode(&lm, "u", "y", 1e-3, 1e3, 121).unwrap();
    let m = fr.margins().unwrap();
    // phase -180 deg where 3 atan(w) = 180 deg: w = tan 60 deg = sqrt 3; |L| = K / 8
    let w_pc = 3f64.sqrt();
    let f_pc = m.phase_crossover_hz.unwrap();
    assert!(rel(f_pc, w_pc / (2.0 * PI)) < 1e-9, "{m:?}");
    let gm = m.gain_margin_db.unwrap();
    assert!((gm - 20.0 * (8.0 / k).log10()).abs() < 1e-8, "{m:?}");
    // |L| = 1 where (1 + w^2)^(3/2) = K
    let w_gc = (k.powf(2.0 / 3.0) - 1.0).sqrt();
    let f_gc = m.gain_crossover_hz.unwrap();
    assert!(rel(f_gc, w_gc / (2.0 * PI)) < 1e-9, "{m:?}");
    let pm = m.phase_margin_deg.unwrap();
    assert!(
        (pm - (180.0 - 3.0 * w_gc.atan().to_degrees())).abs() < 1e-7,
        "{m:?}"
    );
    // the phase runs continuously from 0 to -270 deg
    assert!((fr.phase_deg.last().unwrap() + 270.0).abs() < 1.0);
    // a triple pole at -1 (a defective eigenvalue: accurate to about eps^(1/3))
    for p in poles(&lm).unwrap() {
        assert!((p - Complex64::new(-1.0, 0.0)).norm() < 1e-4, "{p}");
    }
    // no margins when the loop gain never reaches 1 and the phase never reaches -180
    let fr = bode(&triple_lag(0.5), "u", "y", 1e-3, 0.2, 50).unwrap();
    let m = fr.margins().unwrap();
    assert_eq!(m.gain_crossover_hz, None);
    assert_eq!(m.phase_crossover_hz, None);
}

#[test]
fn zeros_with_feedthrough() {
    // H(s) = 1/(s + 1) + 2 = (2 s + 3) / (s + 1): zero at -1.5
    let lm = powerbond::analysis::LinearModel {
        a: vec![vec![-1.0]],
        b: vec![vec![1.0]],
        c: vec![vec![1.0]],
        d: vec![vec![2.0]],
        state_names: vec!["x".into()],
        input_names: vec!["u".into()],
        output_names: vec!["y".into()],
        x_op: vec![0.0],
        t_op: 0.0,
        u_op: vec![0.0],
        y_op: vec![0.0],
        dx_op: vec![0.0],
    };
    let z = zeros(&lm, "u", "y").unwrap();
    assert_eq!(z.len(), 1);
    assert!((z[0] - Complex64::new(-1.5, 0.0)).norm() < 1e-12, "{z:?}");
    assert!(rel(dc_gain(&lm, "u", "y").unwrap().unwrap(), 3.0) < 1e-15);
}

#[test]
fn hydraulic_cylinder_steady_state_despite_badly_scaled_jacobian() {
    // C = V/beta ~ 3e-13 m^3/Pa: Jacobian entries span ~15 decades.
    let sys = example_system("hydraulic_cylinder.toml", &["Pump"]);
    let x = steady_state(&sys, sys.x0(), 0.0).unwrap();
    let lm = linearize(&sys, 0.0, &x, &["P", "v"]).unwrap();
    let (q, a, b): (f64, f64, f64) = (1e-3 / 60.0, 20e-4, 20000.0);
    assert!(rel(lm.y_op[1], q / a) < 1e-10, "v {}", lm.y_op[1]);
    assert!(rel(lm.y_op[0], b * q / (a * a)) < 1e-10, "P {}", lm.y_op[0]);
    // natural frequency A sqrt(beta / (V m)) of the oil-column/mass mode
    let (v, beta, m): (f64, f64, f64) = (0.5e-3, 1.5e9, 100.0);
    let wn = a * (beta / (v * m)).sqrt();
    let modes = modes(&lm).unwrap();
    let c = v / beta;
    // exact: m C s^2 + b C s + A^2 -> wn^2 = A^2 / (m C), zeta = b C / (2 sqrt(m C) A)
    let zeta = b * c / (2.0 * (m * c).sqrt() * a);
    assert_eq!(modes.len(), 1, "{modes:?}");
    assert!(rel(modes[0].natural_frequency_rad_s, wn) < 1e-9);
    assert!(rel(modes[0].damping_ratio, zeta) < 1e-9);
}

fn hand_model(
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
    inputs: &[&str],
) -> powerbond::analysis::LinearModel {
    let n = a.len();
    powerbond::analysis::LinearModel {
        state_names: (0..n).map(|i| format!("x{i}")).collect(),
        input_names: inputs.iter().map(|s| s.to_string()).collect(),
        output_names: vec!["y".into()],
        x_op: vec![0.0; n],
        t_op: 0.0,
        u_op: vec![0.0; inputs.len()],
        y_op: vec![0.0],
        dx_op: vec![0.0; n],
        a,
        b,
        c,
        d,
    }
}

#[test]
fn zeros_leave_out_decoupling_zeros() {
    // diag(-1, -2), B = [1; 1], C = [1, 0]: H = 1/(s + 1), the mode -2 unobservable.
    // In the coordinates x' = T x, T = [1 1; 0 1], every entry couples the two states
    // (no structural decoupling), but the Rosenbrock pencil still loses rank at -2.
    let a = vec![vec![-1.0, -1.0], vec![0.0, -2.0]];
    let b = vec![vec![2.0], vec![1.0]];
    let c = vec![vec![1.0, -1.0]];
    let lm = hand_model(a.clone(), b.clone(), c.clone(), vec![vec![0.0]], &["u"]);
    for f in [0.01, 0.3, 10.0] {
        let h = response_at(&lm, "u", "y", f).unwrap();
        let want = Complex64::new(1.0, 0.0) / Complex64::new(1.0, 2.0 * PI * f);
        assert!((h - want).norm() < 1e-12 * want.norm());
    }
    assert!(zeros(&lm, "u", "y").unwrap().is_empty());
    // with feedthrough 2: H = (2 s + 3)/(s + 1), the one zero -1.5 stays, -2 goes
    let lm = hand_model(a, b, c, vec![vec![2.0]], &["u"]);
    let z = zeros(&lm, "u", "y").unwrap();
    assert_eq!(z.len(), 1, "{z:?}");
    assert!((z[0] - Complex64::new(-1.5, 0.0)).norm() < 1e-10, "{z:?}");
    // a structurally unreachable state (x1 neither driven nor seen): no zero at its pole
    let lm = hand_model(
        vec![vec![-1.0, 0.0], vec![0.0, -5.0]],
        vec![vec![1.0], vec![0.0]],
        vec![vec![1.0, 1.0]],
        vec![vec![0.0]],
        &["u"],
    );
    assert!(zeros(&lm, "u", "y").unwrap().is_empty());
}

#[test]
fn loop_transfer_of_a_closed_triple_lag() {
    // Closed loop: the signal e = d - K x3 drives three lags; output e (D = 1).
    let k = 4.0;
    let lm = hand_model(
        vec![
            vec![-1.0, 0.0, -k],
            vec![1.0, -1.0, 0.0],
            vec![0.0, 1.0, -1.0],
        ],
        vec![vec![1.0], vec![0.0], vec![0.0]],
        vec![vec![0.0, 0.0, -k]],
        vec![vec![1.0]],
        &["d"],
    );
    let l = lm.loop_transfer("d", "y").unwrap();
    for f in [0.01, 0.2, 0.27, 3.0] {
        let h = response_at(&l, "d", "L", f).unwrap();
        let s1 = Complex64::new(1.0, 2.0 * PI * f);
        let want = Complex64::new(k, 0.0) / (s1 * s1 * s1);
        assert!((h - want).norm() < 1e-12 * want.norm(), "{h} {want}");
    }
    // the margins of L are those of K/(s + 1)^3
    let m = bode(&l, "d", "L", 1e-3, 1e3, 121)
        .unwrap()
        .margins()
        .unwrap();
    assert!((m.gain_margin_db.unwrap() - 20.0 * (8.0 / k).log10()).abs() < 1e-8);
    // the output must be the signal the input is added to
    let bad = hand_model(
        vec![vec![-1.0]],
        vec![vec![1.0]],
        vec![vec![1.0]],
        vec![vec![0.0]],
        &["d"],
    );
    assert!(matches!(
        bad.loop_transfer("d", "y"),
        Err(AnalysisError::InvalidArgument(_))
    ));
}

#[test]
fn rate_inputs_realise_the_derivative_exactly() {
    // x' = -x + u + u_dot, y = x: with u_dot = s u, H = (1 + s)/(s + 1) = 1
    let lm = hand_model(
        vec![vec![-1.0]],
        vec![vec![1.0, 1.0]],
        vec![vec![1.0]],
        vec![vec![0.0, 0.0]],
        &["u", "u_dot"],
    );
    let r = lm.with_rates("u", &["u_dot"]).unwrap();
    assert_eq!(r.input_names, vec!["u".to_string()]);
    for f in [0.01, 1.0, 100.0] {
        let h = response_at(&r, "u", "y", f).unwrap();
        assert!((h - Complex64::new(1.0, 0.0)).norm() < 1e-12, "{h}");
    }
    // Second derivative: x1' = x2, x2' = -x1 - x2 + u_ddot, y = x1: s^2/(s^2 + s + 1)
    let lm = hand_model(
        vec![vec![0.0, 1.0], vec![-1.0, -1.0]],
        vec![vec![0.0, 0.0, 0.0], vec![0.0, 0.0, 1.0]],
        vec![vec![1.0, 0.0]],
        vec![vec![0.0, 0.0, 0.0]],
        &["u", "u_dot", "u_ddot"],
    );
    let r = lm.with_rates("u", &["u_dot", "u_ddot"]).unwrap();
    for f in [0.05, 0.2, 3.0] {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let want = s * s / (s * s + s + 1.0);
        let h = response_at(&r, "u", "y", f).unwrap();
        assert!(
            (h - want).norm() < 1e-12 * want.norm().max(1e-3),
            "{h} {want}"
        );
    }
    // an output fed directly by the rate input would be improper
    let lm = hand_model(
        vec![vec![-1.0]],
        vec![vec![1.0, 0.0]],
        vec![vec![1.0]],
        vec![vec![0.0, 1.0]],
        &["u", "u_dot"],
    );
    assert!(lm.with_rates("u", &["u_dot"]).is_err());
}
