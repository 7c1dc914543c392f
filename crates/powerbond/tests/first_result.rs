//! The first result (issue 18): `powerbond run` asks for a scenario's parameter names
//! (`experiment::model_param_names`, which builds the model) before it runs the scenario;
//! the run takes that model instead of building it again. The run must give the same
//! trajectory, bit for bit, as a run on a thread that never asked for the names, and a
//! run with other overrides must not take a model built without them.

use powerbond::experiment::{self, RunControl};
use std::path::Path;

fn step() -> (experiment::Experiment, Box<dyn experiment::ModelSource>) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/experiments/step.toml");
    let mut list = experiment::from_path(&path).expect("the experiment reads");
    list.pop().expect("one experiment")
}

/// Every row of both runs' trajectories, as bits.
fn bits(r: &experiment::ExperimentResult) -> Vec<Vec<u64>> {
    let sim = r.sim.as_ref().expect("a time experiment");
    sim.rows
        .iter()
        .map(|row| row.iter().map(|x| x.to_bits()).collect())
        .collect()
}

#[test]
fn a_run_after_the_names_equals_a_fresh_run() {
    // a fresh thread: nothing built before
    let fresh = std::thread::spawn(|| {
        let control = RunControl::default();
        let (ex, source) = step();
        let r = experiment::run_controlled(&ex, source.as_ref(), &[], &control).expect("runs");
        let m = experiment::run_controlled(
            &ex,
            source.as_ref(),
            &[("cyl.M_L".into(), "650 kg".into())],
            &RunControl::default(),
        )
        .expect("runs");
        (bits(&r), bits(&m))
    })
    .join()
    .expect("the thread");
    let (ex, source) = step();
    let names = experiment::model_param_names(&ex, source.as_ref()).expect("the names");
    assert!(names.iter().any(|n| n == "cyl.M_L"), "{names:?}");
    let r = experiment::run_controlled(&ex, source.as_ref(), &[], &RunControl::default())
        .expect("runs");
    assert_eq!(
        bits(&r),
        fresh.0,
        "the run on the model built for the names"
    );
    // built for the names without the override: a run with it builds its own model
    let _ = experiment::model_param_names(&ex, source.as_ref()).expect("the names");
    let m = experiment::run_controlled(
        &ex,
        source.as_ref(),
        &[("cyl.M_L".into(), "650 kg".into())],
        &RunControl::default(),
    )
    .expect("runs");
    assert_eq!(bits(&m), fresh.1, "a run with an override");
    assert_ne!(fresh.0, fresh.1, "the load mass changes the trajectory");
}
