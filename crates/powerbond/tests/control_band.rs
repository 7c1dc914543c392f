//! Band experiments (issue #19 section 1, docs/control.md): the sine fit against
//! synthetic signals of known gain and phase, the amplitude limits against the spec's
//! valve and piston, and the feedforward's tracking against the ideal inverse (gain 1,
//! phase 0) with the paper's PID for comparison.

use powerbond::control::band::{measure, valve_max_flow, BandLimits};
use powerbond::control::fit::fit_sine;
use powerbond::experiment::{read_experiment_str, run, FileSource};
use std::f64::consts::PI;
use std::path::PathBuf;

fn control_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/control")
}

#[test]
fn sine_fit_recovers_known_amplitude_phase_and_offset() {
    let f = 7.3;
    let w = 2.0 * PI * f;
    let t: Vec<f64> = (0..4000).map(|i| i as f64 * 2.5e-4).collect();
    // a transient that the window must leave out, a harmonic the fit must ignore
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            0.15 + 2e-3 * (w * t - 0.6).sin()
                + 3e-4 * (3.0 * w * t).cos()
                + if t < 0.2 {
                    0.01 * (-t / 0.02).exp()
                } else {
                    0.0
                }
        })
        .collect();
    let fit = fit_sine(&t, &y, f, 0.25).unwrap();
    // (the window holds whole periods up to a fraction of a sample: leakage ~1e-4 relative)
    assert!((fit.amplitude - 2e-3).abs() < 2e-7, "{fit:?}");
    assert!((fit.phase + 0.6).abs() < 1e-4, "{fit:?}");
    assert!((fit.offset - 0.15).abs() < 2e-7, "{fit:?}");
    // whole periods only
    let periods = (fit.t_to - fit.t_from) * f;
    assert!((periods - periods.round()).abs() < 1e-9 && periods >= 1.0);
    // gain and phase of a response against its reference
    let r: Vec<f64> = t.iter().map(|&t| 0.15 + 2e-3 * (w * t).sin()).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|&t| 0.15 + 0.8 * 2e-3 * (w * t - 0.3).sin())
        .collect();
    let p = measure(&t, &r, &x, f, 2e-3, 0.25).unwrap();
    assert!((p.gain - 0.8).abs() < 1e-4, "{p:?}");
    assert!((p.gain_db - 20.0 * 0.8f64.log10()).abs() < 1e-3);
    assert!((p.phase_deg + 0.3f64.to_degrees()).abs() < 1e-2);
    // RMS of the difference of two sines: |1 - 0.8 e^{-0.3 i}| A / sqrt(2)
    let d = ((1.0 - 0.8 * 0.3f64.cos()).powi(2) + (0.8 * 0.3f64.sin()).powi(2)).sqrt();
    assert!((p.rms_error / (d * 2e-3 / 2f64.sqrt()) - 1.0).abs() < 1e-3);
    // errors name the problem
    assert!(fit_sine(&t, &y, 7.3, 0.99)
        .unwrap_err()
        .contains("less than one period"));
    assert!(fit_sine(&t, &y, -1.0, 0.0)
        .unwrap_err()
        .contains("positive"));
}

#[test]
fn amplitude_limits_follow_the_valve_flow_and_the_stroke() {
    // spec section 2-3: Q_N = 38 L/min at 70 bar, P_S = 21 MPa, D_p = 2.5 in
    let q = valve_max_flow(38e-3 / 60.0, 7e6, 21e6, 0.0);
    assert!((q - 38e-3 / 60.0 * 3f64.sqrt()).abs() < 1e-12);
    let a_a = PI / 4.0 * 0.0635f64.powi(2);
    let lim = BandLimits {
        v_max: q / a_a,
        stroke_amplitude: 0.1,
        margin: 0.5,
        cap: Some(0.02),
    };
    assert_eq!(lim.amplitude(0.1), 0.02); // the cap
    let f = 20.0;
    assert!((lim.amplitude(f) - 0.5 * q / a_a / (2.0 * PI * f)).abs() < 1e-15);
    let no_cap = BandLimits { cap: None, ..lim };
    assert_eq!(no_cap.amplitude(0.01), 0.1); // the stroke
}

fn band(name: &str, body: &str) -> powerbond::ExperimentResult {
    let dir = control_dir();
    let text = format!("[experiment]\nname = \"{name}\"\nmodel = \"{body}");
    let ex = read_experiment_str(&dir.join("t.toml").display().to_string(), &text)
        .unwrap_or_else(|e| panic!("{e}"));
    run(&ex, &FileSource { dir }, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The model-based feedforward makes the loop an identity below the hydraulic mode: at
/// the valve's amplitude limit the response is within 2 % and 1 degree of the reference
/// up to 10 Hz, where the paper's PID is 23 % and 20 degrees off (band-pid.toml).
#[test]
fn feedforward_tracks_like_an_inverse_below_the_hydraulic_mode() {
    let body = |model: &str| {
        format!(
            r#"{model}"
kind = "band"
[set]
r_step = "0 m"
[band]
frequencies = [1, 10]
v_max = "valve.Q_N * sqrt((P_S - P_T) / valve.dP_N) / cyl.A_A"
stroke_amplitude = "0.1 m"
margin = 0.5
max_amplitude = "20 mm"
periods = 2
[[acceptance]]
metric = "band_rms_error_percent"
f_to = 1.0
max = 1.0
"#
        )
    };
    let ff = band("ff", &body("models/simplified_ff.toml"));
    let pid = band("pid", &body("../models/simplified.toml"));
    let g = ff.tables[0].column("gain").unwrap();
    let p = ff.tables[0].column("phase_deg").unwrap();
    for k in 0..2 {
        assert!((g[k] - 1.0).abs() < 0.02 && p[k].abs() < 1.0, "{g:?} {p:?}");
    }
    let gp = pid.tables[0].column("gain").unwrap();
    assert!((gp[1] - 1.0).abs() > 0.1, "{gp:?}");
    // the 1 Hz, 20 mm target of issue #19: PASS with the feedforward, FAIL with the PID
    assert!(ff.checks[0].pass, "{:?}", ff.checks[0]);
    assert!(
        !pid.checks[0].pass && pid.checks[0].value > 4.0,
        "{:?}",
        pid.checks[0]
    );
}

#[test]
fn band_sections_are_checked_with_their_place() {
    let bad = [
        ("kind = \"band\"\n", "needs a [band] section"),
        ("kind = \"band\"\n[band]\nv_max = \"1 m/s\"\nstroke_amplitude = \"1 m\"\n", "needs frequencies"),
        ("kind = \"band\"\n[band]\nfrequencies = [1]\nv_max = \"1 m/s\"\nstroke_amplitude = \"1 m\"\nmargin = 2\n", "(0, 1]"),
        ("kind = \"band\"\n[band]\nfrequencies = [1, -2]\n", "positive"),
        ("kind = \"band\"\n[band]\nfrequencie = [1]\n", "unknown key 'frequencie'"),
        ("kind = \"time\"\n[band]\nfrequencies = [1]\nv_max = \"1 m/s\"\nstroke_amplitude = \"1 m\"\n", "belong to experiments of kind"),
    ];
    for (body, msg) in bad {
        let text = format!("[experiment]\nname = \"b\"\nmodel = \"m.toml\"\n{body}");
        let e = read_experiment_str("b.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(msg) && e.starts_with("b.toml:"), "{body}: {e}");
    }
}
