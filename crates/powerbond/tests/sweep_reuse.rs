//! Compile once, run many: a sweep sets the varied values on a compiled system instead of
//! reading, building and compiling the model for every run. These tests check the sweep's
//! table against runs done here the old way, one `experiment::run_controlled` per run
//! (read, build, compile, solve, with the values as `--set` pairs): every metric must be
//! the same `f64`, bit for bit.

use powerbond::experiment::{self, Experiment, ModelSource, RunControl};
use powerbond::sweep::table::Table;
use powerbond::sweep::{plan::value_text, Sweep, SweepRunOptions, SweepSpec};
use std::path::Path;

fn examples() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn load(path: &Path) -> (Experiment, Box<dyn ModelSource>, String) {
    let mut list = experiment::from_path(path).expect("the experiment reads");
    let (ex, source) = list.pop().expect("one experiment");
    let text = std::fs::read_to_string(path).expect("the experiment file");
    (ex, source, text)
}

/// Every metric of every row of `out` is the one a fresh run with `set(r)` gives.
fn assert_rebuild_equal(
    sw: &Sweep,
    ex: &Experiment,
    source: &dyn ModelSource,
    table: &str,
    set: &dyn Fn(usize) -> Vec<(String, String)>,
) {
    let t = Table::parse(table, "sweep.csv".as_ref()).expect("the table parses");
    let control = RunControl {
        progress: None,
        cancel: None,
    };
    let status = t.column_text("status");
    let message = t.column_text("message");
    for r in 0..sw.plan.total {
        let res = experiment::run_controlled(ex, source, &set(r), &control);
        match res {
            Err(e) => {
                assert_eq!(status[r], "failed", "run {r}");
                assert_eq!(message[r], e.to_string(), "run {r}");
            }
            Ok(res) => {
                assert_eq!(status[r], "ok", "run {r}: {:?}", res.error);
                for (m, c) in sw.metrics.iter().zip(&res.checks) {
                    let cell = t.column(m)[r];
                    assert_eq!(
                        cell.to_bits(),
                        c.value.to_bits(),
                        "run {r}, {m}: sweep {cell}, a fresh run {}",
                        c.value
                    );
                }
            }
        }
    }
}

/// The shaker's closed-loop step (algebraic loops, relief valves, a PID) over a
/// Monte Carlo load mass and a grid of gains, on two threads (one compiled system each):
/// the table is the one of a rebuild per run.
#[test]
fn shaker_sweep_equals_a_rebuild_per_run() {
    let path = examples().join("shaker/experiments/step.toml");
    let (ex, source, text) = load(&path);
    let sw = Sweep::new(SweepSpec {
        vary: vec!["K_p=40,60".into(), "M_L~normal(500,50) kg".into()],
        samples: Some(3),
        seed: 11,
        ..SweepSpec::new(&ex, source.as_ref(), &text)
    })
    .expect("the sweep plans");
    assert!(
        sw.structural_params().is_empty(),
        "gains and masses change no structure: {:?}",
        sw.structural_params()
    );
    let out = sw
        .run(
            &SweepRunOptions {
                jobs: Some(2),
                ..SweepRunOptions::default()
            },
            &mut |_| {},
        )
        .expect("the sweep runs");
    assert_eq!(out.rows, 6);
    assert_eq!(out.failed, 0, "{}", out.table);
    // one build per thread: the other runs set their values on the built model
    assert!(
        out.builds <= 2,
        "{} builds for 6 runs on 2 threads",
        out.builds
    );
    let set = |r: usize| -> Vec<(String, String)> {
        let vals = sw.plan.values(r);
        sw.plan
            .vary
            .iter()
            .zip(vals)
            .map(|(v, x)| (v.name.clone(), value_text(x, &v.unit)))
            .collect()
    };
    assert_rebuild_equal(&sw, &ex, source.as_ref(), &out.table, &set);
}

const RC: &str = r#"
[model]
name = "rc"
[parameters]
r = "2 Pa*s/m^3"
c = "0.5 m^3/Pa"
tau = "r * c"
[elements]
S = { type = "Sf", flow = "1 m^3/s" }
J = { type = "0" }
C = { type = "C", C = "c" }
R = { type = "R", R = "r" }
[bonds]
b0 = "S -> J"
b1 = "J -> C"
b2 = "J -> R"
[outputs]
p = "C.e"
tau_out = "tau"
[simulation]
t_end = 2.0
dt_out = 0.1
rtol = 1e-9
atol = 1e-12
"#;

const RC_EXP: &str = r#"
[experiment]
name = "rc"
model = "rc.toml"
[[acceptance]]
metric = "final"
signal = "p"
max = 100
[[acceptance]]
metric = "max"
signal = "tau_out"
max = 100
"#;

static RC_FILES: &[(&str, &str)] = &[("rc.toml", RC)];

/// A parameter given with units in `--vary` and `--set` behaves as `--set` does in a fresh
/// run with the same quantity written in other units; a derived parameter (`tau = r c`)
/// follows the varied one; a value that makes the model invalid (a negative capacitance)
/// and a zero resistance (which changes what the compile may do) fail the same way as in
/// a fresh run. The final pressure is checked against the analytic solution too:
/// p(t) = r q (1 - exp(-t / (r c))).
#[test]
fn units_derived_and_bad_values_behave_as_set() {
    let ex = experiment::read_experiment_str("rc-exp.toml", RC_EXP).expect("the experiment");
    let source = experiment::EmbeddedSource { files: RC_FILES };
    let sw = Sweep::new(SweepSpec {
        vary: vec!["r=0,1500,3000 mPa*s/m^3".into()],
        set: vec![("c".into(), "0.4 m^3/Pa".into())],
        ..SweepSpec::new(&ex, &source, RC_EXP)
    })
    .expect("the sweep plans");
    let out = sw
        .run(&SweepRunOptions::default(), &mut |_| {})
        .expect("the sweep runs");
    assert_eq!(out.rows, 3);
    // the same quantities in other units, as a user's --set would write them
    let set = |r: usize| -> Vec<(String, String)> {
        vec![
            ("c".into(), "400 dm^3/Pa".into()),
            ("r".into(), format!("{} Pa*s/m^3", [0.0, 1.5, 3.0][r])),
        ]
    };
    assert_rebuild_equal(&sw, &ex, &source, &out.table, &set);
    let t = Table::parse(&out.table, "sweep.csv".as_ref()).expect("the table parses");
    for (k, r) in [(1usize, 1.5f64), (2, 3.0)] {
        let p = t.column("final(p)")[k];
        let exact = r * (1.0 - (-2.0 / (r * 0.4f64)).exp());
        assert!(
            (p - exact).abs() < 1e-6 * exact,
            "r = {r}: {p} against {exact}"
        );
        assert_eq!(t.column("max(tau_out)")[k], r * 0.4, "tau follows r");
    }

    // a negative capacitance: the build refuses it in every run, as in a fresh run
    let bad = Sweep::new(SweepSpec {
        vary: vec!["c=0.5,-0.5".into()],
        ..SweepSpec::new(&ex, &source, RC_EXP)
    })
    .expect("the sweep plans");
    let out = bad
        .run(&SweepRunOptions::default(), &mut |_| {})
        .expect("the sweep runs");
    assert_eq!(out.failed, 1, "{}", out.table);
    assert_eq!(out.builds, 2, "a sign change builds");
    let set = |r: usize| vec![("c".to_string(), ["0.5", "-0.5"][r].to_string())];
    assert_rebuild_equal(&bad, &ex, &source, &out.table, &set);
}

const RC2: &str = r#"
[model]
name = "rc2"
[parameters]
r = "2 Pa*s/m^3"
c = "0.5 m^3/Pa"
c0 = "0.1 m^3/Pa"
c_eff = "c - c0"
[elements]
S = { type = "Sf", flow = "1 m^3/s" }
J = { type = "0" }
C = { type = "C", C = "c_eff" }
R = { type = "R", R = "r" }
[bonds]
b0 = "S -> J"
b1 = "J -> C"
b2 = "J -> R"
[outputs]
p = "C.e"
[simulation]
t_end = 2.0
dt_out = 0.1
rtol = 1e-9
atol = 1e-12
"#;

const RC2_EXP: &str = r#"
[experiment]
name = "rc2"
model = "rc2.toml"
[[acceptance]]
metric = "final"
signal = "p"
max = 100
"#;

static RC2_FILES: &[(&str, &str)] = &[("rc2.toml", RC2)];

/// Without a build per run, a run whose values the build would refuse still fails with
/// the build's message: a capacitance `c - c0` that a positive `c` makes negative. On
/// one thread, the first run builds, the refused one builds (for its message) and the
/// others do not; the final pressures are the analytic r q (1 - exp(-t / (r C))).
#[test]
fn a_refused_value_fails_as_a_build_would_without_a_build_per_run() {
    let ex = experiment::read_experiment_str("rc2-exp.toml", RC2_EXP).expect("the experiment");
    let source = experiment::EmbeddedSource { files: RC2_FILES };
    let sw = Sweep::new(SweepSpec {
        vary: vec!["c=0.5,0.05,0.3,0.7".into()],
        ..SweepSpec::new(&ex, &source, RC2_EXP)
    })
    .expect("the sweep plans");
    let out = sw
        .run(
            &SweepRunOptions {
                jobs: Some(1),
                ..SweepRunOptions::default()
            },
            &mut |_| {},
        )
        .expect("the sweep runs");
    assert_eq!(out.rows, 4);
    assert_eq!(out.failed, 1, "{}", out.table);
    assert_eq!(out.builds, 2, "{}", out.table);
    let t = Table::parse(&out.table, "sweep.csv".as_ref()).expect("the table parses");
    assert!(
        t.column_text("message")[1].contains("must be positive"),
        "{}",
        out.table
    );
    let set = |r: usize| {
        vec![(
            "c".to_string(),
            ["0.5", "0.05", "0.3", "0.7"][r].to_string(),
        )]
    };
    assert_rebuild_equal(&sw, &ex, &source, &out.table, &set);
    for (k, c) in [(0usize, 0.5f64), (2, 0.3), (3, 0.7)] {
        let p = t.column("final(p)")[k];
        let cap = c - 0.1;
        let exact = 2.0 * (1.0 - (-2.0 / (2.0 * cap)).exp());
        assert!(
            (p - exact).abs() < 1e-6 * exact,
            "c = {c}: {p} against {exact}"
        );
    }
}
