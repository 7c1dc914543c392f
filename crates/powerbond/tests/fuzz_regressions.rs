//! The fuzz targets' checks, run without cargo-fuzz on every input kept in the repository:
//! the crash cases the fuzzers found (`fuzz/regressions/<target>/`, each fixed since) and
//! the minimised corpora (`fuzz/corpus/<target>/`). A panic here is a regression.

#[path = "../../../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod harness;

use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut files = Vec::new();
    for dir in ["regressions", "corpus"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else {
            continue;
        };
        files.extend(entries.filter_map(|e| e.ok()).map(|e| e.path()));
    }
    files.sort();
    files
}

fn run_all(target: &str, check: fn(&[u8])) {
    let files = inputs(target);
    assert!(
        !files.is_empty(),
        "no inputs found for fuzz target {target}"
    );
    for f in &files {
        let data = std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let result = std::panic::catch_unwind(|| check(&data));
        assert!(result.is_ok(), "{target}: {} panics", f.display());
    }
    eprintln!("{target}: {} inputs", files.len());
}

#[test]
fn model_file_inputs() {
    run_all("model_file", harness::model_file);
}

#[test]
fn units_inputs() {
    run_all("units", harness::units);
}

#[test]
fn experiment_file_inputs() {
    run_all("experiment_file", harness::experiment_file);
}

/// The unit round trips the fuzz target asserts, on inputs written down by hand.
#[test]
fn unit_round_trips_on_known_inputs() {
    for s in [
        "70 bar",
        "38 L/min",
        "1e-12 m^3/(s*Pa)",
        "-2.5e3 N s/m",
        "1 m^127",
        "kg m^-1 s^-2",
        "rpm",
        "1",
    ] {
        harness::units(s.as_bytes());
    }
}
