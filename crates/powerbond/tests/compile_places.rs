//! Compile errors carry their place: every error that comes from an element, bond or
//! signal block of a model file holds the file:line:column of that declaration
//! (`CompileError::loc`), straight from `compile::compile`, and keeps it when converted
//! into the library's `Error`. The expected line is found in the model text by the
//! declaration's name, so the tests check the place against the file, not against a
//! number the code printed.

use powerbond::compile::{compile, CompileError, CompileOptions};
use powerbond::Error;

/// The 1-based line of `text` that declares `name` (starts with `name` and a blank or `=`).
fn line_of(text: &str, name: &str) -> usize {
    text.lines()
        .position(|l| {
            l.strip_prefix(name)
                .is_some_and(|r| r.starts_with(' ') || r.starts_with('='))
        })
        .unwrap_or_else(|| panic!("no declaration of {name}"))
        + 1
}

/// Compile `text` as the file `file`; the error it must give.
fn compile_err(file: &str, text: &str) -> CompileError {
    let model = powerbond::load_str(file, text).expect("the model is valid");
    compile(&model, &CompileOptions::default()).expect_err("must not compile")
}

/// The error's place is `file`, the line declaring `name`, column 1; the one error type
/// prints it first.
fn assert_placed(e: CompileError, file: &str, text: &str, name: &str) {
    let line = line_of(text, name);
    let loc = e.loc().unwrap_or_else(|| panic!("no place: {e}")).clone();
    assert_eq!(
        (loc.file.as_str(), loc.line, loc.col),
        (file, line, 1),
        "{e}"
    );
    let msg = e.to_string();
    let err = Error::from(e);
    assert_eq!(err.to_string(), format!("{file}:{line}:1: {msg}"));
    assert_eq!(err.loc().map(|l| l.line), Some(line));
}

const CONFLICT: &str = r#"[model]
name = "conflict"

[elements]
J  = { type = "0" }
R1 = { type = "R", R = 1.0 }
S1 = { type = "Se", effort = "1 V", domain = "electrical" }
S2 = { type = "Se", effort = "2 V" }

[bonds]
b1 = "S1 -> J"
b2 = "S2 -> J"
b3 = "J -> R1"
"#;

#[test]
fn a_causal_conflict_is_placed_at_the_first_source_it_names() {
    let e = compile_err("conflict.toml", CONFLICT);
    assert!(matches!(e, CompileError::Causality { .. }), "{e}");
    // The conflict names S1 and S2 (their assignments meet at J); S1 comes first.
    assert_eq!(e.elements().first().map(String::as_str), Some("S1"), "{e}");
    assert_placed(e, "conflict.toml", CONFLICT, "S1");
}

const SIGNAL_CYCLE: &str = r#"[model]
name = "cycle"

[elements]
S  = { type = "MSe", effort = "g1", domain = "electrical" }
R1 = { type = "R", R = 1.0 }

[signals]
g2 = { type = "gain", input = "g1", k = 0.5 }
g1 = { type = "gain", input = "g2", k = 2 }

[bonds]
b1 = "S -> R1"
"#;

#[test]
fn a_signal_cycle_is_placed_at_its_first_block() {
    let e = compile_err("cycle.toml", SIGNAL_CYCLE);
    assert!(matches!(e, CompileError::SignalLoop { .. }), "{e}");
    // The cycle is listed from g1 (sorted); g1 is declared on the later line.
    assert_placed(e, "cycle.toml", SIGNAL_CYCLE, "g1");
}

const NAN_INITIAL: &str = r#"[model]
name = "nan"

[parameters]
z = 0.0

[elements]
J  = { type = "0" }
R1 = { type = "R", R = 1.0 }
C1 = { type = "C", C = 1.0, q0 = "1 / z", domain = "electrical" }

[bonds]
b1 = "J -> C1"
b2 = "J -> R1"
"#;

#[test]
fn a_non_finite_initial_state_is_placed_at_its_element() {
    let e = compile_err("nan.toml", NAN_INITIAL);
    assert!(matches!(e, CompileError::NonFiniteInitial { .. }), "{e}");
    assert_placed(e, "nan.toml", NAN_INITIAL, "C1");
}

const ZERO_R: &str = r#"[model]
name = "zero_r"

[elements]
Pump = { type = "Sf", flow = "0.5 A", domain = "electrical" }
N    = { type = "0" }
K    = { type = "C", C = "1 F", q0 = "1 C" }
R1   = { type = "MR", R = "0" }

[bonds]
a1 = "Pump -> N"
a2 = "N -> K"
a3 = "N -> R1"
"#;

#[test]
fn a_zero_resistance_in_conductance_form_is_placed_at_the_resistor() {
    let e = compile_err("zero_r.toml", ZERO_R);
    assert!(matches!(e, CompileError::ZeroResistance { .. }), "{e}");
    assert_placed(e, "zero_r.toml", ZERO_R, "R1");
}

#[test]
fn errors_of_a_model_built_in_code_have_no_line() {
    // The same conflict from the builder: no file, so line 0 and the model's name.
    let mut spec = powerbond::ModelSpec::new("coded");
    spec.element("J", "0", &[])
        .element("S1", "Se", &[("effort", "1".into())])
        .element("S2", "Se", &[("effort", "2".into())])
        .element("R1", "R", &[("R", "1".into())])
        .bond("S1", "J")
        .bond("S2", "J")
        .bond("J", "R1");
    let model = powerbond::model::build(&spec).expect("valid");
    let e = compile(&model, &CompileOptions::default()).expect_err("conflict");
    let placed = powerbond::error::compile_error_place(&model, &e);
    assert_eq!((placed.file.as_str(), placed.line), ("coded", 0), "{e}");
}
