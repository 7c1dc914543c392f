//! Subnormal values that a law divides by (issue #20 item 8; an exact 0 or -0 is refused
//! when the model is built, a subnormal passed that check): a C or I in
//! integral causality (e = q / C, f = p / I), a C in derivative causality (its eliminated
//! row divides by C), a TF or GY ratio where the causality makes the element divide by it.
//! Each is a compile error naming the element (exit 2 in the CLI), found before the first
//! evaluation; before, they compiled and the run stopped with "state 0 became
//! non-finite" (or ran on with infinities). The same models with a regular value, and a
//! subnormal ratio in the form that only multiplies by it, still compile.

use powerbond::compile::{compile, CompileError, CompileOptions};
use powerbond::load_str;

fn compile_text(text: &str) -> Result<powerbond::System, CompileError> {
    let m = load_str("degenerate.toml", text).expect("the model builds");
    compile(&m, &CompileOptions::default())
}

/// An exact zero (and `-0`) is refused already when the model is built ("must be
/// positive" / "must be finite and non-zero", naming the element); subnormal values
/// pass that check and are the compiler's to refuse.
fn refused_at_build(text: &str, element: &str) {
    let Err(e) = load_str("degenerate.toml", text) else {
        panic!("built")
    };
    assert!(e.to_string().contains(&format!("'{element}'")), "{e}");
}

/// RC discharge with C given by `c`.
fn rc(c: &str) -> String {
    format!(
        "[model]\nname = \"rc\"\n[parameters]\nR = \"1 Ohm\"\nC = \"{c}\"\n[elements]\nJ = {{ type = \"0\" }}\nC1 = {{ type = \"C\", C = \"C\", q0 = \"1\" }}\nR1 = {{ type = \"R\", R = \"R\" }}\n[bonds]\nb1 = \"J -> C1\"\nb2 = \"J -> R1\"\n"
    )
}

/// Mass on a damper driven by a force, mass `m`.
fn mass(m: &str) -> String {
    format!(
        "[model]\nname = \"m\"\n[parameters]\nm = \"{m}\"\n[elements]\nF = {{ type = \"Se\", effort = \"1\" }}\nJ = {{ type = \"1\" }}\nM1 = {{ type = \"I\", I = \"m\", p0 = \"0\" }}\nB = {{ type = \"R\", R = \"1\" }}\n[bonds]\nb0 = \"F -> J\"\nb1 = \"J -> M1\"\nb2 = \"J -> B\"\n"
    )
}

/// A source `src` (Se or Sf) through a two-port `kind` (TF or GY) of ratio `n` into a
/// resistor.
fn two_port(src: &str, kind: &str, n: &str) -> String {
    let val = if src == "Se" { "effort" } else { "flow" };
    format!(
        "[model]\nname = \"tp\"\n[parameters]\nn = \"{n}\"\n[elements]\nS = {{ type = \"{src}\", {val} = \"1\" }}\nT = {{ type = \"{kind}\", ratio = \"n\" }}\nR1 = {{ type = \"R\", R = \"2\" }}\n[bonds]\nb1 = \"S -> T\"\nb2 = \"T -> R1\"\n"
    )
}

fn assert_zero_param(r: Result<powerbond::System, CompileError>, element: &str, what: &str) {
    let e = match r {
        Ok(_) => panic!("{what}: compiled"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(
        matches!(e, CompileError::ZeroParameter { .. }),
        "{what}: {msg}"
    );
    assert!(
        msg.contains(&format!("element '{element}'")),
        "{what}: {msg}"
    );
    assert!(msg.contains("divides by it"), "{what}: {msg}");
    assert_eq!(e.elements(), vec![element.to_string()], "{what}");
}

#[test]
fn a_zero_or_subnormal_capacitance_is_a_compile_error_naming_it() {
    for c in ["0", "-0"] {
        refused_at_build(&rc(c), "C1");
    }
    for c in ["5e-320", "1e-310", "4.9e-324"] {
        assert_zero_param(compile_text(&rc(c)), "C1", &format!("C = {c}"));
    }
    // the smallest normal value divides without overflow: compiled
    for c in ["2.3e-308", "1 F"] {
        assert!(compile_text(&rc(c)).is_ok(), "C = {c}");
    }
}

#[test]
fn a_zero_or_subnormal_inertia_is_a_compile_error_naming_it() {
    refused_at_build(&mass("0"), "M1");
    for m in ["4e-320", "1e-315"] {
        assert_zero_param(compile_text(&mass(m)), "M1", &format!("I = {m}"));
    }
    assert!(compile_text(&mass("2 kg")).is_ok());
}

#[test]
fn a_zero_capacitance_in_derivative_causality_is_refused_too() {
    // two capacitors in parallel: C2 is in derivative causality (its row divides by C2)
    let text = "[model]\nname = \"cc\"\n[parameters]\nC2v = \"3e-320\"\n[elements]\nJ = { type = \"0\" }\nC1 = { type = \"C\", C = \"1\", q0 = \"1\" }\nC2 = { type = \"C\", C = \"C2v\" }\nR1 = { type = \"R\", R = \"1\" }\n[bonds]\nb1 = \"J -> C1\"\nb2 = \"J -> C2\"\nb3 = \"J -> R1\"\n";
    let Err(e) = compile_text(text) else {
        panic!("C2 = 3e-320 compiles")
    };
    assert!(
        matches!(e, CompileError::ZeroParameter { ref element, .. } if element == "C2"),
        "{e}"
    );
    assert!(compile_text(&text.replace("C2v = \"3e-320\"", "C2v = \"1\"")).is_ok());
}

#[test]
fn a_zero_ratio_is_refused_only_where_the_two_port_divides_by_it() {
    for kind in ["TF", "GY"] {
        // an effort source into port 1: the two-port takes e1 and divides by the ratio
        refused_at_build(&two_port("Se", kind, "0"), "T");
        for n in ["1e-315", "-2e-320"] {
            assert_zero_param(
                compile_text(&two_port("Se", kind, n)),
                "T",
                &format!("Se -> {kind}({n})"),
            );
        }
        assert!(compile_text(&two_port("Se", kind, "3")).is_ok());
        // a flow source into port 1: e1 = n e2 (TF) or e1 = r f2 (GY), no division
        let sys = compile_text(&two_port("Sf", kind, "1e-315"));
        assert!(sys.is_ok(), "Sf -> {kind}(1e-315): {:?}", sys.err());
    }
}
