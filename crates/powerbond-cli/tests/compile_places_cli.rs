//! Compile errors through the binary: `check`, `simulate`, `linearize`, `run` (an
//! experiment) and `sweep` print `file:line:col: message` for a model whose compile error
//! is on a known line (the line is found in the model text by the declaration's name),
//! with exit code 2, and print the message once (the place is not followed by a repeat
//! of the error's chain).

mod common;
use common::{assert_code, p, run, stderr, temp_dir};

/// A signal cycle whose first block (g1, the cycle is listed sorted) is declared after g2.
const CYCLE: &str = r#"[model]
name = "cycle"

[parameters]
k = 2.0

[elements]
S  = { type = "MSe", effort = "g1", domain = "electrical" }
R1 = { type = "R", R = 1.0 }

[signals]
g2 = { type = "gain", input = "g1", k = 0.5 }
g1 = { type = "gain", input = "g2", k = "k" }

[bonds]
b1 = "S -> R1"
"#;

const MESSAGE: &str = "signal blocks form a cycle without a state";

/// The folder with cycle.toml and an experiment exp.toml of it; the expected place.
fn setup(name: &str) -> (std::path::PathBuf, String) {
    let dir = temp_dir(name);
    std::fs::write(dir.join("cycle.toml"), CYCLE).unwrap();
    std::fs::write(
        dir.join("exp.toml"),
        "[experiment]\nname = \"e\"\nmodel = \"cycle.toml\"\n",
    )
    .unwrap();
    let line = CYCLE.lines().position(|l| l.starts_with("g1 ")).unwrap() + 1;
    let place = format!("{}:{line}:1: {MESSAGE}", dir.join("cycle.toml").display());
    (dir, place)
}

fn assert_placed_once(text: &str, place: &str, what: &str) {
    assert!(text.contains(place), "{what}: no '{place}' in:\n{text}");
    assert_eq!(
        text.matches(MESSAGE).count(),
        1,
        "{what}: the message is repeated:\n{text}"
    );
}

#[test]
fn check_simulate_and_linearize_print_the_place_of_a_compile_error() {
    let (dir, place) = setup("cp-model");
    let model = dir.join("cycle.toml");
    let out = dir.join("o.csv");
    for args in [
        vec!["check", p(&model)],
        vec!["simulate", p(&model), "--out", p(&out)],
        vec!["linearize", p(&model), "--input", "k"],
    ] {
        let o = run(&args);
        assert_code(&o, 2, args[0]);
        assert_placed_once(&stderr(&o), &place, args[0]);
    }
}

#[test]
fn experiments_and_sweeps_print_the_place_of_a_compile_error() {
    let (dir, place) = setup("cp-exp");
    let exp = dir.join("exp.toml");
    let o = run(&[
        "run",
        p(&exp),
        "--quiet",
        "--no-plots",
        "--out",
        p(&dir.join("out")),
    ]);
    assert_code(&o, 2, "run");
    assert!(stderr(&o).contains(&place), "run:\n{}", stderr(&o));

    let sw = dir.join("sw");
    let o = run(&[
        "sweep",
        p(&exp),
        "--vary",
        "k=1,2",
        "--no-plots",
        "--out",
        p(&sw),
    ]);
    assert!(
        !o.status.success(),
        "a sweep whose runs all fail must not exit 0"
    );
    let table = std::fs::read_to_string(sw.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = table.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 3, "header and two runs:\n{table}");
    for row in &rows[1..] {
        assert!(row.contains(&place), "sweep row without the place: {row}");
    }
}
