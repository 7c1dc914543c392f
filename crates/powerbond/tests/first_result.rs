//! The first result (issue 18): `powerbond run` needs a scenario's parameter names before
//! it runs the scenario; `experiment::prepare` reads and builds the model once (the
//! overrides that name its parameters included) and `experiment::run_prepared` runs that
//! model without building it again. The run must give the same trajectory, bit for bit,
//! as a plain `run_controlled`, with and without an override, and the model is read once
//! per scenario (it was read and built twice when an override was given: the store of
//! built models was keyed without the command line's overrides).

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
    let plain = experiment::prepare(&ex, source.as_ref(), &[]).expect("prepares");
    assert!(
        plain.param_names.iter().any(|n| n == "cyl.M_L"),
        "{:?}",
        plain.param_names
    );
    let r = experiment::run_prepared(&ex, source.as_ref(), &plain, &RunControl::default())
        .expect("runs");
    assert_eq!(bits(&r), fresh.0, "the run on the prepared model");
    // the override naming a parameter is applied; one naming none is left out
    let set = [
        ("cyl.M_L".to_string(), "650 kg".to_string()),
        ("no_such_parameter".to_string(), "1".to_string()),
    ];
    let counting = Counting {
        inner: source.as_ref(),
        reads: std::cell::Cell::new(0),
    };
    let prep = experiment::prepare(&ex, &counting, &set).expect("prepares");
    assert_eq!(prep.applied, set[..1].to_vec());
    let m = experiment::run_prepared(&ex, &counting, &prep, &RunControl::default()).expect("runs");
    assert_eq!(bits(&m), fresh.1, "a run with an override");
    assert_eq!(
        counting.reads.get(),
        1,
        "the model is read once per scenario"
    );
    assert_ne!(fresh.0, fresh.1, "the load mass changes the trajectory");
}

/// A model source that counts the reads of model files.
struct Counting<'a> {
    inner: &'a dyn experiment::ModelSource,
    reads: std::cell::Cell<usize>,
}

impl experiment::ModelSource for Counting<'_> {
    fn model_text(&self, path: &str) -> Result<(String, String), powerbond::ModelError> {
        self.reads.set(self.reads.get() + 1);
        self.inner.model_text(path)
    }
}
