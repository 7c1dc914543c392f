//! The model-based controller with adaptive harmonic cancellation
//! (examples/shaker/control/models/simplified_ff_afc.toml, docs/control.md section 2)
//! against independent calculations: its derived limits against the hydraulic mode of the
//! spec's cylinder and load written out here; the decay of the fundamental of the error
//! against the averaged law of the demodulating integrators, `exp(-f t / n_afc)`; and the
//! converged closed loop at 20 Hz against the ideal inverse (gain 1, phase 0, no error at
//! the fundamental) on the nominal plant and on plants with the bulk modulus 20 % low and
//! the load mass 20 % high, where the same controller without the correction is off by
//! several percent.

use powerbond::compile::{compile, CompileOptions};
use powerbond::experiment::{read_experiment_str, run, solver_options, FileSource, SimOverrides};
use powerbond::sim::simulate;
use std::f64::consts::PI;
use std::path::PathBuf;

fn control_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/control")
}

fn model_path() -> PathBuf {
    control_dir().join("models/simplified_ff_afc.toml")
}

/// The hydraulic mode (Hz) of the spec's cylinder (2.5 in bore, 1.75 in rod, 0.29 m stroke,
/// 2e-5 m^3 dead volumes) with 502.5 kg moving and beta = 1.5 GPa, at x = 0.15 m.
fn hand_mode_hz() -> f64 {
    let a_a = PI / 4.0 * 0.0635f64.powi(2);
    let a_b = a_a - PI / 4.0 * 0.04445f64.powi(2);
    let (v0, stroke, x, beta, m) = (2e-5, 0.29, 0.15, 1.5e9, 502.5);
    let k_h = beta * (a_a * a_a / (v0 + a_a * x) + a_b * a_b / (v0 + a_b * (stroke - x)));
    (k_h / m).sqrt() / (2.0 * PI)
}

/// The derived parameters at the test frequency `f_ref` (Hz): (f_afc_max, K_afc1, K_afc2).
fn derived(f_ref: f64) -> (f64, f64, f64) {
    let mut spec = powerbond::model::read_model_file(&model_path()).unwrap();
    spec.set("f_ref", &format!("{f_ref} Hz"))
        .set("r_amp", "1 mm")
        .output("o_fmax", "f_afc_max")
        .output("o_K1", "K_afc1")
        .output("o_K2", "K_afc2");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    let mut out = vec![0.0; sys.output_names().len()];
    sys.outputs(0.0, sys.x0(), &mut out);
    let col = |n: &str| out[sys.output_names().iter().position(|o| o == n).unwrap()];
    (col("o_fmax"), col("o_K1"), col("o_K2"))
}

/// The highest corrected harmonic is the hydraulic mode with the bulk modulus 20 % low
/// (f_h / sqrt(1.25) = 43.2 Hz); each harmonic's gain is 2 f_ref / n_afc (n_afc = 3) below
/// it and 0 above: at 20 Hz both harmonics are corrected, at 25 Hz only the fundamental.
#[test]
fn derived_limits_follow_the_hydraulic_mode() {
    let f_h = hand_mode_hz();
    assert!((f_h - 48.30).abs() < 0.01, "{f_h}");
    let (fmax, k1, k2) = derived(20.0);
    let want = f_h / 1.25f64.sqrt();
    assert!((fmax - want).abs() < 1e-6 * want, "{fmax} vs {want}");
    assert!(
        (k1 - 40.0 / 3.0).abs() < 1e-9 && (k2 - 40.0 / 3.0).abs() < 1e-9,
        "{k1} {k2}"
    );
    let (_, k1, k2) = derived(25.0);
    assert!((k1 - 50.0 / 3.0).abs() < 1e-9 && k2 == 0.0, "{k1} {k2}");
}

/// Amplitude (m) of the component of `e` at `f` (Hz) over the whole periods in [t0, t1).
fn fundamental(t: &[f64], e: &[f64], f: f64, t0: f64, t1: f64) -> f64 {
    let (mut c, mut s, mut n) = (0.0, 0.0, 0usize);
    for (&ti, &ei) in t.iter().zip(e) {
        if ti >= t0 - 1e-9 && ti < t1 - 1e-9 {
            c += ei * (2.0 * PI * f * ti).cos();
            s += ei * (2.0 * PI * f * ti).sin();
            n += 1;
        }
    }
    2.0 * c.hypot(s) / n as f64
}

/// Averaged over a period, `a' = K e cos(w t)` with the error's fundamental `E - a`
/// (the path through the inverse ~ 1) gives `a' = -(K / 2) a`: the fundamental of the
/// error decays as `exp(-K t / 2) = exp(-f t / n_afc)`. At 20 Hz (1.38 mm, the valve's
/// amplitude) between the windows [0.1, 0.2) s and [0.5, 0.6) s that is exp(-2.67); the
/// simulated closed loop gives the exponent within 20 %.
#[test]
fn the_fundamental_of_the_error_decays_as_the_averaged_law() {
    let f = 20.0;
    let mut spec = powerbond::model::read_model_file(&model_path()).unwrap();
    spec.set("f_ref", "20 Hz")
        .set("r_amp", "1.378 mm")
        .set("r_step", "0 m");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    let o = SimOverrides {
        t_end: Some(0.6),
        dt_out: Some(2.5e-4),
        ..SimOverrides::default()
    };
    let opts = solver_options(&model, &sys, &o).unwrap();
    let r = simulate(&sys, &opts);
    assert!(r.error.is_none(), "{:?}", r.error);
    let e = r.column("e").unwrap();
    let a0 = fundamental(&r.t, &e, f, 0.1, 0.2);
    let a1 = fundamental(&r.t, &e, f, 0.5, 0.6);
    let predicted = -0.4 * f / 3.0;
    let measured = (a1 / a0).ln();
    assert!(
        (measured / predicted - 1.0).abs() < 0.2,
        "fundamental {a0} -> {a1} m: exponent {measured}, averaged law {predicted}"
    );
    // it starts as a visible error (over 2 % of the amplitude)
    assert!(a0 > 0.02 * 1.378e-3, "{a0}");
}

/// A band experiment at 20 Hz with the plant's bulk modulus 20 % low and the load 20 %
/// heavier as variants; `afc` 1 or 0.
fn band_20(afc: u8) -> powerbond::ExperimentResult {
    let dir = control_dir();
    let text = format!(
        r#"[experiment]
name = "afc{afc}"
model = "models/simplified_ff_afc.toml"
kind = "band"
[set]
r_step = "0 m"
afc = "{afc}"
[band]
frequencies = [20]
v_max = "valve.Q_N * sqrt((P_S - P_T) / valve.dP_N) / cyl.A_A"
stroke_amplitude = "0.1 m"
margin = 0.5
max_amplitude = "20 mm"
settle = 1.0
periods = 4
variants = [
  {{ name = "beta -20 %", set = {{ k_beta = "0.8" }} }},
  {{ name = "M_L +20 %", set = {{ k_M = "1.2" }} }},
]
"#
    );
    let ex = read_experiment_str(&dir.join("t.toml").display().to_string(), &text)
        .unwrap_or_else(|e| panic!("{e}"));
    run(&ex, &FileSource { dir }, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// Converged, the closed loop is the ideal inverse at 20 Hz (within 0.05 dB and 0.5 deg)
/// and the RMS error of the nominal plant and of both varied plants is below 1 % of the
/// amplitude (the harmonics above the second are left); without the correction the same
/// controller gives over 4 % nominal and over 8 % on the varied plants.
#[test]
fn converged_loop_is_the_ideal_inverse_on_the_varied_plants() {
    let on = band_20(1);
    let t = &on.tables[0];
    let (g, p) = (t.column("gain_db").unwrap(), t.column("phase_deg").unwrap());
    assert!(g[0].abs() < 0.05 && p[0].abs() < 0.5, "{g:?} {p:?}");
    let cols = [
        "rms_error_percent",
        "rms_error_percent beta -20 %",
        "rms_error_percent M_L +20 %",
    ];
    for c in cols {
        let v = t.column(c).unwrap_or_else(|| panic!("{c}: {:?}", t.names))[0];
        assert!(v < 1.0, "{c}: {v} %");
    }
    let off = band_20(0);
    let t = &off.tables[0];
    assert!(t.column(cols[0]).unwrap()[0] > 4.0);
    for c in &cols[1..] {
        let v = t.column(c).unwrap()[0];
        assert!(v > 8.0, "{c} without the correction: {v} %");
    }
}
