//! Every shaker scenario of spec section 8 meets its acceptance figures.

use powerbond::experiment::{read_experiment_str, run, FileSource};
use std::path::PathBuf;

fn shaker_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/experiments")
}

fn check(name: &str) -> powerbond::experiment::ExperimentResult {
    let dir = shaker_dir();
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let ex =
        read_experiment_str(&path.display().to_string(), &text).unwrap_or_else(|e| panic!("{e}"));
    let res = run(&ex, &FileSource { dir }, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(res.error.is_none(), "{name}: {:?}", res.error);
    assert!(!res.checks.is_empty(), "{name} has acceptance bounds");
    for c in &res.checks {
        assert!(
            c.pass,
            "{name}: {} = {} violates {} {}",
            c.metric, c.value, c.bound, c.note
        );
    }
    res
}

#[test]
fn valve_bode_peak_and_phase() {
    let r = check("valve-bode.toml");
    let fr = r.freq.expect("a frequency response");
    assert_eq!(fr.frequency_hz.len(), 400);
    // the spool alone is second order: the phase tends to -180 deg at 1 kHz
    assert!(*fr.phase_deg.last().unwrap() < -170.0);
}

#[test]
fn valve_step_settling_and_overshoot() {
    check("valve-step.toml");
}

#[test]
fn step_scenario() {
    let r = check("step.toml");
    let sim = r.sim.unwrap();
    assert_eq!(
        sim.names,
        ["r", "x", "v", "p_A", "p_B", "x_v", "u", "q_rvA", "q_rvB"]
    );
    assert_eq!(sim.t.len(), 1001);
}

#[test]
fn sine_scenario() {
    check("sine.toml");
}

#[test]
fn relief_scenario() {
    let r = check("relief.toml");
    let sim = r.sim.unwrap();
    for row in &sim.rows {
        assert!(row.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn full_circuit_scenario() {
    let r = check("full-circuit.toml");
    let sim = r.sim.unwrap();
    for c in ["p_P", "p_T", "p_S0"] {
        assert!(sim.column(c).is_some(), "{c}");
    }
}
