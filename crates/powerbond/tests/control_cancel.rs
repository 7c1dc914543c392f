//! Band and drive-iteration (ilc) experiments obey the cancel flag of
//! `experiment::RunControl` (SIGINT/SIGTERM in the tool, #20 item 6): they stop at the
//! running simulation, keep it (its rows up to then) and say they were interrupted; the
//! runs after it do not start.

use powerbond::experiment::{read_experiment_str, run_controlled, FileSource, RunControl};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn control_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/control")
}

/// A control that is cancelled from the start.
fn cancelled() -> RunControl<'static> {
    RunControl {
        progress: None,
        cancel: Some(Arc::new(AtomicBool::new(true))),
    }
}

#[test]
fn a_cancelled_band_stops_at_its_first_run_and_says_so() {
    let dir = control_dir();
    let text = r#"[experiment]
name = "band-cancel"
model = "models/simplified_ff.toml"
kind = "band"
[set]
r_step = "0 m"
[band]
frequencies = [1, 2, 5, 10]
v_max = "valve.Q_N * sqrt((P_S - P_T) / valve.dP_N) / cyl.A_A"
stroke_amplitude = "0.1 m"
margin = 0.5
max_amplitude = "20 mm"
periods = 2
"#;
    let ex = read_experiment_str(&dir.join("t.toml").display().to_string(), text).unwrap();
    let res = run_controlled(&ex, &FileSource { dir }, &[], &cancelled()).unwrap();
    assert!(res.interrupted(), "{:?}", res.error);
    // the interrupted run is kept: it ended right after its first step
    let sim = res.sim.as_ref().unwrap();
    assert!(sim.t.len() <= 2, "{} rows", sim.t.len());
    // no frequency has figures; the ones after the first were not run
    let tab = &res.tables[0];
    assert_eq!(tab.rows.len(), 4);
    assert!(tab.column("gain").unwrap().iter().all(|g| g.is_nan()));
    let err = res.error.as_deref().unwrap_or("");
    assert!(err.contains("1 Hz: interrupted at t = "), "{err}");
    assert!(err.contains("10 Hz: not run (interrupted)"), "{err}");
}

#[test]
fn a_cancelled_drive_iteration_stops_at_its_first_run_and_says_so() {
    let dir = std::env::temp_dir().join(format!("powerbond-ilc-cancel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("lag.toml"),
        r#"[model]
name = "lag"
[parameters]
R = "1 Ohm"
C = "0.02 F"
[elements]
src = { type = "MSe", effort = "ref + corr", domain = "electrical" }
j = { type = "1" }
r = { type = "R", R = "R" }
c = { type = "C", C = "C" }
[signals]
ref = { type = "expression", expr = "1[V] * sin(2 * pi * 1[Hz] * t)" }
corr = { type = "expression", expr = "0 V" }
[bonds]
b1 = "src -> j"
b2 = "j -> r"
b3 = "j -> c"
[outputs]
r = "ref"
x = "c.e"
[simulation]
t_end = 2.0
dt_out = 0.002
"#,
    )
    .unwrap();
    let text = r#"[experiment]
name = "lag-ilc"
model = "lag.toml"
kind = "ilc"
[ilc]
iterations = 4
gain = 1.0
filter_hz = 20.0
drive = "corr"
unit = "V"
t_from = 0.5
"#;
    let ex = read_experiment_str(&dir.join("e.toml").display().to_string(), text).unwrap();
    let res = run_controlled(&ex, &FileSource { dir: dir.clone() }, &[], &cancelled()).unwrap();
    assert!(res.interrupted(), "{:?}", res.error);
    let sim = res.sim.as_ref().unwrap();
    assert!(sim.t.len() <= 2, "{} rows", sim.t.len());
    let err = res.error.as_deref().unwrap_or("");
    assert!(err.contains("iteration 0: interrupted at t = "), "{err}");
    // no iteration has figures
    let p = res.tables[0].column("rms_error_percent").unwrap();
    assert!(p.iter().all(|v| v.is_nan()), "{p:?}");
    std::fs::remove_dir_all(&dir).ok();
}
