//! The CLI as a front-end (issue #13): `shaker --only`, help texts derived from the
//! embedded scenarios and the library's solver list, experiments told from models by
//! their folder and content, places of compile errors in experiments, and options
//! validated once (too many output points is bad input).

mod common;
use common::{assert_code, p, root, run, stderr, stdout, temp_dir};
use std::path::PathBuf;

/// The scenario names of examples/shaker/experiments, read from the files (`name = ...`
/// of their [experiment] section), in file order.
fn scenario_names() -> Vec<String> {
    let dir = root().join("examples/shaker/experiments");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("examples/shaker/experiments")
        .map(|e| e.expect("entry").path())
        .filter(|f| f.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).expect("experiment text");
            // `name = "..."` in the [experiment] section, which comes first.
            let line = text
                .lines()
                .skip_while(|l| l.trim() != "[experiment]")
                .find(|l| l.trim_start().starts_with("name"))
                .expect("an experiment name");
            line.split('"').nth(1).expect("a quoted name").to_string()
        })
        .collect()
}

#[test]
fn shaker_help_names_every_embedded_scenario() {
    let names = scenario_names();
    assert_eq!(names.len(), 8, "{names:?}");
    let o = run(&["shaker", "--help"]);
    assert_code(&o, 0, "shaker --help");
    let help = stdout(&o);
    assert!(
        help.contains(&format!("Run the {} scenarios", names.len())),
        "{help}"
    );
    for n in &names {
        assert!(help.contains(n.as_str()), "{n} missing from: {help}");
    }
    assert!(help.contains("--only <NAME>"), "{help}");
}

#[test]
fn solver_help_lists_every_method_the_parser_takes() {
    let o = run(&["simulate", "--help"]);
    assert_code(&o, 0, "simulate --help");
    let help = stdout(&o);
    for m in [
        "auto",
        "bdf",
        "esdirk",
        "tr-bdf2",
        "explicit",
        "rk4:",
        "fixed-rosenbrock:",
    ] {
        assert!(help.contains(m), "{m} missing from: {help}");
    }
}

#[test]
fn shaker_only_runs_the_named_scenarios() {
    let dir = temp_dir("only");
    let o = run(&[
        "shaker",
        "--only",
        "step",
        "--only",
        "valve-bode",
        "--no-plots",
        "--quiet",
        "--out",
        p(&dir),
    ]);
    assert_code(&o, 0, "shaker --only step --only valve-bode");
    let mut csvs: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    csvs.sort();
    assert_eq!(
        csvs,
        ["step.csv", "summary.csv", "valve-bode.csv", "warnings.csv"]
    );
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let scenarios: std::collections::BTreeSet<&str> = summary
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next())
        .collect();
    assert_eq!(
        scenarios.into_iter().collect::<Vec<_>>(),
        ["step", "valve-bode"]
    );
}

#[test]
fn shaker_only_an_unknown_name_exits_2_listing_the_names() {
    let dir = temp_dir("only-bad");
    let o = run(&["shaker", "--only", "stepp", "--quiet", "--out", p(&dir)]);
    assert_code(&o, 2, "shaker --only stepp");
    let e = stderr(&o);
    assert!(e.contains("--only stepp: no such shaker scenario"), "{e}");
    for n in scenario_names() {
        assert!(e.contains(n.as_str()), "{n} missing from: {e}");
    }
    assert!(!dir.join("summary.csv").exists(), "nothing is run");
}

#[test]
fn run_reads_a_folder_of_experiments_and_the_shaker_folder() {
    let names = scenario_names();
    for folder in ["examples/shaker/experiments", "examples/shaker"] {
        let dir = temp_dir("folder");
        let o = run(&[
            "run",
            p(&root().join(folder)),
            "--no-plots",
            "--quiet",
            "--out",
            p(&dir),
        ]);
        assert_code(&o, 0, folder);
        for n in &names {
            assert!(dir.join(format!("{n}.csv")).exists(), "{folder}: {n}.csv");
        }
    }
}

#[test]
fn a_model_file_given_to_run_is_a_clear_error() {
    let model = root().join("examples/shaker/models/simplified.toml");
    let o = run(&["run", p(&model), "--quiet", "--out", p(&temp_dir("model"))]);
    assert_code(&o, 2, "run MODEL");
    let e = stderr(&o);
    // The place: the first table of the model file is [model] on some line, column 1.
    let text = std::fs::read_to_string(&model).unwrap();
    let line = text
        .lines()
        .position(|l| l.trim_start().starts_with('['))
        .unwrap()
        + 1;
    assert!(
        e.contains(&format!("simplified.toml:{line}:")),
        "line {line}: {e}"
    );
    assert!(e.contains("is a model file"), "{e}");
    assert!(e.contains("powerbond simulate"), "{e}");
}

#[test]
fn compile_errors_of_an_experiment_name_the_element_declaration() {
    let dir = temp_dir("cc");
    let model = root().join("tests/bad-input/models/causal_conflict.toml");
    let text = std::fs::read_to_string(&model).unwrap();
    std::fs::write(dir.join("conflict.toml"), &text).unwrap();
    std::fs::write(
        dir.join("exp.toml"),
        "[experiment]\nname = \"cc\"\nmodel = \"conflict.toml\"\n",
    )
    .unwrap();
    let o = run(&[
        "run",
        p(&dir.join("exp.toml")),
        "--quiet",
        "--out",
        p(&dir.join("out")),
    ]);
    assert_code(&o, 2, "run with a causal conflict");
    let e = stderr(&o);
    // The conflict names S1 first; its declaration is the line starting with `S1 `.
    let line = text.lines().position(|l| l.starts_with("S1 ")).unwrap() + 1;
    assert!(
        e.contains(&format!(
            "conflict.toml:{line}:1: causality: causal conflict"
        )),
        "line {line}: {e}"
    );
    // `check` gives the same place.
    let c = run(&["check", p(&dir.join("conflict.toml"))]);
    assert_code(&c, 2, "check");
    assert!(
        stderr(&c).contains(&format!("conflict.toml:{line}:1:")),
        "{}",
        stderr(&c)
    );
}

/// A copy of examples/verification/rc_discharge.toml asking for 1e9 output points.
fn many_points(dir: &std::path::Path) -> PathBuf {
    let text =
        std::fs::read_to_string(root().join("examples/verification/rc_discharge.toml")).unwrap();
    let i = text.find("[simulation]").expect("a [simulation] section");
    let model = dir.join("many_points.toml");
    std::fs::write(
        &model,
        format!(
            "{}[simulation]\nt_end = 1000.0\ndt_out = 1e-6\n",
            &text[..i]
        ),
    )
    .unwrap();
    model
}

#[test]
fn too_many_output_points_in_a_model_file_is_bad_input() {
    let dir = temp_dir("points");
    let model = many_points(&dir);
    let o = run(&[
        "simulate",
        p(&model),
        "--quiet",
        "--out",
        p(&dir.join("r.csv")),
    ]);
    assert_code(&o, 2, "simulate with 1e9 output points");
    assert!(
        stderr(&o).contains("more than 1e8 output points"),
        "{}",
        stderr(&o)
    );
    // The same model behind an experiment: bad input too (it was a failed run).
    std::fs::write(
        dir.join("exp.toml"),
        "[experiment]\nname = \"mp\"\nmodel = \"many_points.toml\"\n",
    )
    .unwrap();
    let o = run(&[
        "run",
        p(&dir.join("exp.toml")),
        "--quiet",
        "--out",
        p(&dir.join("out")),
    ]);
    assert_code(&o, 2, "run with 1e9 output points");
    assert!(
        stderr(&o).contains("more than 1e8 output points"),
        "{}",
        stderr(&o)
    );
}
