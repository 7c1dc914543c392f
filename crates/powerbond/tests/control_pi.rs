//! The model-based controller with filtered pressures and PI feedback
//! (examples/shaker/control/models/simplified_ff_pi.toml, docs/control.md section 2)
//! against independent calculations: the derived gains against the servovalve's
//! square-root law written out here, the pressure filter's corner against the spool's
//! natural frequency, and the closed loop at 20 and 30 Hz against the ideal inverse
//! (gain 1, phase 0) with the measured-pressure controller of simplified_ff.toml as
//! contrast; and the load-pressure feedback of models/full_circuit_ff.toml against its
//! derivation (the damping ratio of the hoses' mode in the linearised full circuit).

use powerbond::analysis::{
    find_operating_point, linearize, poles, OperatingPoint, OperatingPointRequest,
};
use powerbond::compile::{compile, CompileOptions};
use powerbond::experiment::{read_experiment_str, run, FileSource};
use powerbond::solve::SolverOptions;
use std::path::PathBuf;

fn control_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/control")
}

/// The spec's valve and cylinder (shared/spec/shaker.md sections 2-3), typed here: the
/// velocity (A_A + A_B)-weighted flow per unit command at the rest pressures, from the
/// valve law `q = K_V sqrt(1 + rho^2) y sqrt(dp)` per land (rho = 1), the mean of the two
/// flow directions.
fn hand_k_x() -> f64 {
    let d_p: f64 = 0.0635;
    let d_r: f64 = 0.04445;
    let a_a = std::f64::consts::PI / 4.0 * d_p * d_p;
    let a_b = a_a - std::f64::consts::PI / 4.0 * d_r * d_r;
    let (p_s, q_n, dp_n): (f64, f64, f64) = (21e6, 38e-3 / 60.0, 7e6);
    let k_l = q_n / dp_n.sqrt() * 2f64.sqrt();
    let p_a0 = p_s * a_b / (a_a + a_b);
    let p_b0 = p_s * a_a / (a_a + a_b);
    // y = +1: P -> A and B -> T; y = -1: P -> B and A -> T
    let q_pos = k_l * (p_s - p_a0).sqrt() + k_l * p_b0.sqrt();
    let q_neg = k_l * p_a0.sqrt() + k_l * (p_s - p_b0).sqrt();
    0.5 * (q_pos + q_neg) / (a_a + a_b)
}

#[test]
fn derived_gains_follow_the_valve_law_and_the_spool() {
    let path = control_dir().join("models/simplified_ff_pi.toml");
    let mut spec = powerbond::model::read_model_file(&path).unwrap();
    spec.output("o_K_x", "K_x")
        .output("o_K_i", "K_i_fb")
        .output("o_f_p", "f_p")
        .output("o_pfA", "pf_A.y")
        .output("o_pA", "cyl.p_A");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    let mut out = vec![0.0; sys.output_names().len()];
    sys.outputs(0.0, sys.x0(), &mut out);
    let col = |n: &str| out[sys.output_names().iter().position(|o| o == n).unwrap()];
    let k_x = hand_k_x();
    assert!(
        (col("o_K_x") - k_x).abs() < 1e-9 * k_x,
        "{} vs {k_x}",
        col("o_K_x")
    );
    // PI zero at a third of the P loop's crossover K_fb K_x, K_fb = 40 1/m
    let k_i = 40.0 * (40.0 * k_x) / 3.0;
    assert!((col("o_K_i") - k_i).abs() < 1e-9 * k_i);
    // half the spool's natural frequency (omega_V = 205.6 rad/s)
    let f_p = 205.6 / (4.0 * std::f64::consts::PI);
    assert!((col("o_f_p") - f_p).abs() < 1e-9 * f_p);
    // the filtered pressure starts at the chamber's rest pressure
    assert!((col("o_pfA") - col("o_pA")).abs() < 1e-6 * col("o_pA"));
}

fn band(name: &str, model: &str) -> powerbond::ExperimentResult {
    let dir = control_dir();
    let text = format!(
        r#"[experiment]
name = "{name}"
model = "{model}"
kind = "band"
[set]
r_step = "0 m"
[band]
frequencies = [20, 30]
v_max = "valve.Q_N * sqrt((P_S - P_T) / valve.dP_N) / cyl.A_A"
stroke_amplitude = "0.1 m"
margin = 0.5
max_amplitude = "20 mm"
periods = 4
"#
    );
    let ex = read_experiment_str(&dir.join("t.toml").display().to_string(), &text)
        .unwrap_or_else(|e| panic!("{e}"));
    run(&ex, &FileSource { dir }, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// At 20 and 30 Hz, at the valve's amplitude limit, the filtered-pressure controller is
/// within 1 dB and 10 degrees of the ideal inverse, where the measured-pressure one
/// overshoots by more than 2.5 dB at 30 Hz (the pressure feedback through the spool lag).
#[test]
fn filtered_pressures_keep_the_inverse_up_to_30_hz() {
    let pi = band("pi", "models/simplified_ff_pi.toml");
    let ff = band("ff", "models/simplified_ff.toml");
    let g = pi.tables[0].column("gain_db").unwrap();
    let p = pi.tables[0].column("phase_deg").unwrap();
    for k in 0..2 {
        assert!(g[k].abs() < 1.0 && p[k].abs() < 10.0, "{g:?} {p:?}");
    }
    let gf = ff.tables[0].column("gain_db").unwrap();
    assert!(gf[1] > 2.5, "{gf:?}");
}

/// The damping ratio and frequency (Hz) of the oscillatory pole pair of the full circuit
/// between 3 and 15 Hz (the hoses' hydraulic mode), linearised at a steady state with the feedback
/// loop open (`K_fb = 0`, `K_i = 0`) and the load-pressure feedback at `zeta_d`.
fn hose_mode(zeta_d: &str) -> (f64, f64) {
    let path = control_dir().join("models/full_circuit_ff.toml");
    let mut spec = powerbond::model::read_model_file(&path).unwrap();
    spec.set("zeta_d", zeta_d)
        .set("K_fb", "0 1/m")
        .set("ctl.K_i", "0 1/(m*s)");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    // at a steady state (the valve's lands are one-sided at y = 0 exactly, where the
    // initial state has no flow gain)
    let req = OperatingPointRequest {
        at: OperatingPoint::Steady,
        hold: vec!["ctl.integral.x".into()],
        settle: None,
    };
    let op = find_operating_point(&sys, &req, &SolverOptions::default()).unwrap();
    let lm = linearize(&sys, op.t, &op.x, &[]).unwrap();
    let p = poles(&lm).unwrap();
    let modes: Vec<(f64, f64)> = p
        .iter()
        .filter(|z| z.im > 0.0)
        .map(|z| (-z.re / z.norm(), z.norm() / (2.0 * std::f64::consts::PI)))
        .filter(|&(_, f)| (3.0..15.0).contains(&f))
        .collect();
    assert_eq!(modes.len(), 1, "{modes:?}");
    modes[0]
}

/// `u_pf = -2 zeta_d (F - F_ref) / (sqrt(k_h M) K_x)` is derived to give the mass on the
/// oil spring (with the hoses) the damping ratio `zeta_d`: the linearised full circuit's
/// mode has it (within 0.03), where without the term it is below 0.1.
#[test]
fn load_pressure_feedback_gives_the_hose_mode_the_derived_damping() {
    let (z0, f0) = hose_mode("0");
    assert!(z0 < 0.1 && (5.5..7.5).contains(&f0), "{z0} {f0}");
    let (z, f) = hose_mode("0.5");
    assert!((z - 0.5).abs() < 0.03, "damping ratio {z} at {f} Hz");
}
