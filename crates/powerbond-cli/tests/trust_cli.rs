//! Trust in what the CLI says (issues #14 and #20): `check` names inconsistent initial
//! values, bad sizes and durations are bad input (exit 2) with a message, deep inputs are
//! errors rather than stack overflows, and misleading exits name their cause.

mod common;
use common::*;
use std::path::PathBuf;

fn write(name: &str, text: &str) -> PathBuf {
    let f = temp_path(name);
    std::fs::write(&f, text).unwrap();
    f
}

/// Two capacitors in parallel on a 0-junction: one is eliminated (derivative causality),
/// and its q0 = 3 C disagrees with the common effort q1/C = 1 V, which implies 1 C.
#[test]
fn check_prints_inconsistent_initial_values() {
    let f = write(
        "two_caps.toml",
        r#"
[model]
name = "two_caps"
[elements]
C1 = { type = "C", C = "1 F", q0 = "1 C", domain = "electrical" }
C2 = { type = "C", C = "1 F", q0 = "3 C", domain = "electrical" }
R1 = { type = "R", R = "1 Ohm" }
J = { type = "0" }
[bonds]
b1 = "J -> C1"
b2 = "J -> C2"
b3 = "J -> R1"
[outputs]
v = "C1.e"
"#,
    );
    let o = run(&["check", p(&f)]);
    assert_code(&o, 0, "check");
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.contains("initial value"))
        .unwrap_or_else(|| panic!("no initial-value line:\n{out}"));
    // whichever capacitor is eliminated, the given value and the used one are both named
    let named_c2 = line.contains("'C2'") && line.contains("C2.q = 3") && line.contains("C2.q = 1");
    let named_c1 = line.contains("'C1'") && line.contains("C1.q = 1") && line.contains("C1.q = 3");
    assert!(named_c1 || named_c2, "{line}");
    // consistent values: no line
    let g = write(
        "two_caps_ok.toml",
        &std::fs::read_to_string(&f).unwrap().replace("q0 = \"3 C\"", "q0 = \"1 C\""),
    );
    let out = stdout_of(&["check", p(&g)]);
    assert!(!out.contains("initial value"), "{out}");
}
