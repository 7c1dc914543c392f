//! The checks behind powerbond's fuzz targets.
//!
//! Each public function takes the fuzzer's raw bytes and runs them through the library the
//! way the command-line tool does; it must never panic (a returned error is fine), and it
//! asserts the properties listed in its docs. The same file is compiled into the plain test
//! `crates/powerbond/tests/fuzz_regressions.rs`, which feeds it every input kept under
//! `fuzz/regressions/` and `fuzz/corpus/`, so the crash cases stay checked without
//! cargo-fuzz.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::experiment::read_experiment_str;
use powerbond::model::{load_str, text_of, ModelError};
use powerbond::units::{parse_expecting, parse_quantity, parse_unit, UnitError};

/// The file name the targets give their input, for messages.
pub const FILE: &str = "fuzz.toml";

/// Model files: bytes → UTF-8 check → reader and validator → (if valid) causality and
/// compilation, with and without the energy columns → one evaluation of every compiled
/// function at the initial state.
///
/// Checked: no panic; every [`ModelError`] names the file and a line inside the text; a
/// compiled system's sizes agree with each other.
pub fn model_file(data: &[u8]) {
    let text = match text_of(FILE, data) {
        Ok(t) => t,
        Err(e) => {
            check_model_error(&e, &String::from_utf8_lossy(data));
            return;
        }
    };
    let model = match load_str(FILE, text) {
        Ok(m) => m,
        Err(e) => {
            check_model_error(&e, text);
            return;
        }
    };
    for energy in [false, true] {
        let opts = CompileOptions {
            energy,
            ..Default::default()
        };
        match compile(&model, &opts) {
            Ok(sys) => exercise(&sys),
            Err(e) => {
                assert!(!e.to_string().is_empty());
                let _ = e.elements();
            }
        }
    }
}

fn check_model_error(e: &ModelError, text: &str) {
    let msg = e.to_string();
    assert!(!e.message.is_empty(), "empty error message: {e:?}");
    assert_eq!(e.loc.file, FILE, "error without its file: {msg}");
    let lines = text.split('\n').count();
    assert!(
        e.loc.line <= lines,
        "error at line {} of a {lines}-line text: {msg}",
        e.loc.line
    );
}

/// Evaluate every function of a compiled system once at its initial state.
fn exercise(sys: &System) {
    let n = sys.n_states();
    let x0 = sys.x0().to_vec();
    assert_eq!(x0.len(), n);
    assert_eq!(sys.state_names().len(), n);
    assert_eq!(sys.param_names().len(), sys.param_values().len());
    let mut dx = vec![0.0; n];
    sys.rhs(0.0, &x0, &mut dx);
    let pattern = sys.jacobian_pattern();
    for &(r, c) in pattern {
        assert!(
            r < n && c < n,
            "Jacobian entry ({r}, {c}) outside {n} states"
        );
    }
    let mut jac = vec![0.0; pattern.len()];
    sys.jacobian(0.0, &x0, &mut jac);
    let mut out = vec![0.0; sys.output_names().len()];
    sys.outputs(0.0, &x0, &mut out);
    let mut g = vec![0.0; sys.n_roots()];
    sys.roots(0.0, &x0, &mut g);
    let _ = sys.stored_energy_at(0.0, &x0);
    let _ = sys.time_events(0.0, 1.0);
    let _ = sys.equations_text();
    let _ = sys.equations_latex();
    if let Some(ec) = &sys.energy {
        for k in [
            ec.stored,
            ec.p_in,
            ec.p_diss,
            ec.e_in,
            ec.e_diss,
            ec.residual,
        ] {
            assert!(
                k < out.len(),
                "energy column {k} outside {} outputs",
                out.len()
            );
        }
    }
}

/// Experiment files: bytes → UTF-8 → the experiment reader.
///
/// Checked: no panic; every error names the file and a line inside the text; every
/// acceptance bound can be printed.
pub fn experiment_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match read_experiment_str(FILE, text) {
        Ok(ex) => {
            for a in &ex.acceptance {
                let _ = a.bound_text();
                let _ = a.holds(0.0);
            }
        }
        Err(e) => check_model_error(&e, text),
    }
}

/// Numbers with units and unit expressions ([`powerbond::units`]).
///
/// Checked: no panic; an error's offset lies inside the text on a character boundary; a
/// parsed quantity is finite and reads back equal from its SI form (`"{value:e} {dim}"`);
/// [`parse_expecting`] with the parsed dimension gives the same value; a parsed unit
/// expression `u` has a finite non-zero factor, its dimension's SI form parses to factor 1,
/// and `"1 u"` parses to the same factor and dimension.
pub fn units(data: &[u8]) {
    let Ok(s) = std::str::from_utf8(data) else {
        return;
    };
    match parse_quantity(s) {
        Ok(q) => {
            assert!(q.value.is_finite(), "{s:?} gave {}", q.value);
            let si = format!("{:e} {}", q.value, q.dim);
            let back = parse_quantity(&si)
                .unwrap_or_else(|e| panic!("{s:?} parsed, its SI form {si:?} did not: {e}"));
            assert_eq!(back.dim, q.dim, "{s:?} -> {si:?}");
            assert!(
                close(back.value, q.value),
                "{s:?} -> {si:?}: {} != {}",
                back.value,
                q.value
            );
            assert_eq!(parse_expecting(s, q.dim), Ok(q.value), "{s:?}");
        }
        Err(e) => check_unit_error(s, &e),
    }
    match parse_unit(s) {
        Ok((factor, dim)) => {
            assert!(
                factor.is_finite() && factor != 0.0,
                "{s:?}: factor {factor}"
            );
            let si = dim.to_string();
            let (f1, d1) = parse_unit(&si)
                .unwrap_or_else(|e| panic!("unit {s:?} parsed, its SI form {si:?} did not: {e}"));
            assert_eq!((f1, d1), (1.0, dim), "{s:?} -> {si:?}");
            let one = format!("1 {s}");
            let q = parse_quantity(&one)
                .unwrap_or_else(|e| panic!("unit {s:?} parsed, {one:?} did not: {e}"));
            assert_eq!(q.dim, dim, "{one:?}");
            assert!(close(q.value, factor), "{one:?}: {} != {factor}", q.value);
        }
        Err(e) => check_unit_error(s, &e),
    }
}

fn check_unit_error(s: &str, e: &UnitError) {
    let off = e.offset();
    assert!(
        off <= s.len() && s.is_char_boundary(off),
        "{s:?}: offset {off} of {e:?} is not a place in the text"
    );
    assert!(!e.to_string().is_empty());
}

/// Equal to within a few units in the last place.
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
}
