//! Dimension checking of laws, signals and outputs (issue #14, section 2): every
//! accepted and rejected form, each function's rule, each domain's port dimensions, the
//! escape, the place in the message, and the whole example and component set passing.

use powerbond::dims::{self, Dim};
use powerbond::graph::Domain;
use powerbond::model::{build, load_str, read_model_file, read_model_str};
use powerbond::units::Dimension;
use std::path::{Path, PathBuf};

/// A hydraulic model with parameters of several dimensions; `law` is the effort of the
/// source, `out` an output.
fn model(law: &str, out: &str) -> String {
    format!(
        r#"[model]
name = "d"

[parameters]
P = "70 bar"
Q = "2 L/min"
L = "1 m"
A = "pi * L^2 / 4"
tau = "0.1 s"
w = "10 rad/s"
k = 3.5
[elements]
S  = {{ type = "Se", effort = "{law}", domain = "hydraulic" }}
R1 = {{ type = "R", R = "1e9 Pa*s/m^3" }}

[bonds]
b1 = "S -> R1"

[outputs]
y = "{out}"
"#
    )
}

fn ok(law: &str, out: &str) {
    if let Err(e) = load_str("d.toml", &model(law, out)) {
        panic!("law '{law}', output '{out}' rejected: {e}");
    }
}

fn bad(law: &str, out: &str, expect: &str) -> String {
    match load_str("d.toml", &model(law, out)) {
        Ok(_) => panic!("law '{law}', output '{out}' accepted"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.contains(expect), "law '{law}', output '{out}': {s}");
            s
        }
    }
}

#[test]
fn the_issue_example_is_rejected_with_both_dimensions_and_the_column() {
    let s = bad(
        "P",
        "70[bar] + 2[L/min]",
        "sum: pressure (Pa) and volume flow",
    );
    // The column of the '+' in `y = "70[bar] + 2[L/min]"` (line 20, the value starts at
    // column 6, the '+' is its 9th character).
    assert!(s.starts_with("d.toml:20:14:"), "{s}");
    assert!(s.contains("output 'y'"), "{s}");
}

#[test]
fn sums_differences_and_literals() {
    ok("P + 1[bar]", "Q - 1[L/min]");
    ok("P", "0 + L");
    ok("P + 0", "L * 0 + L");
    bad("P + 1", "L", "pressure (Pa) and dimensionless");
    bad("P", "L - 2", "difference: length (m) and dimensionless");
    ok("P * 2", "2 * L / 3");
    ok("P", "L / L + 1");
}

#[test]
fn element_laws_must_give_their_port_its_dimension() {
    ok("P * 2", "1");
    ok("Q * 1[Pa*s/m^3]", "1");
    bad("Q", "1", "is volume flow (m^3/s), expected pressure (Pa)");
    bad("L * 1[N]", "1", "expected pressure (Pa)");
    // A plain number is SI of whatever the field expects, as before.
    ok("7e6", "1");
    // A plain-number parameter is free: it adopts the place's dimension.
    ok("k", "k * L");
    ok("k * P", "1");
}

#[test]
fn transcendental_functions_need_dimensionless_arguments() {
    for f in [
        "sin", "cos", "tan", "exp", "ln", "log", "log10", "tanh", "atan", "asin", "acos", "sinh",
        "cosh",
    ] {
        ok("P", &format!("{f}(L / L)"));
        ok("P", &format!("{f}(w * t)"));
        bad(
            "P",
            &format!("{f}(t)"),
            "needs a dimensionless argument, got time (s)",
        );
    }
    bad(
        "P * sin(2 * pi * 50 * t)",
        "1",
        "sin() needs a dimensionless argument, got time (s)",
    );
    ok("P * sin(2 * pi * 50[Hz] * t)", "1");
}

#[test]
fn roots_and_powers() {
    ok("P", "sqrt(A) - L");
    ok("P", "A^0.5 - L");
    ok("P", "pow(L, 2) - A");
    ok("P", "L^(1/2) * L^(1/2) - L");
    ok("P", "sqrt(P) * sqrt(P) - P");
    ok("P", "L^-1 * L");
    bad("P", "sqrt(A) - A", "difference: length (m) and area");
    bad("P", "L^2 - L", "area");
    bad(
        "P",
        "L^(t / tau)",
        "raised to a power that is not a constant number",
    );
    bad(
        "P",
        "2^L",
        "the exponent of ^ needs a dimensionless argument",
    );
    // Powers of dimensionless values may be anything.
    ok("P", "(L / L)^(t / tau)");
    // Exponents finer than 1/12 are refused.
    bad("P", "L^(1/5)", "multiple of 1/12");
}

#[test]
fn sroot_min_max_clamp_atan2_abs_sign_step() {
    ok("sroot(P, 1[bar])^2", "1");
    bad("P", "sroot(P, 1[L/min])", "arguments of sroot(x, d)");
    ok("max(P, 1[bar], 0)", "min(L, 2[m])");
    bad("max(P, Q)", "1", "arguments of max()");
    bad("P", "min(L, 1)", "arguments of min()");
    ok("clamp(P, 0, 100[bar])", "clamp(L, 0[m], 1[m])");
    bad("clamp(P, 0, 100[L/min])", "1", "clamp() bound");
    ok("P * atan2(L, 2[m])", "1");
    bad("P", "atan2(L, t)", "arguments of atan2()");
    ok("abs(P)", "abs(L) - L");
    ok("P * sign(Q) * step(L - 1[m])", "1");
    bad("abs(Q)", "1", "expected pressure");
}

#[test]
fn if_branches_and_comparisons_agree() {
    ok("if(t > tau, P, 0)", "if(L >= 0, L, 2[m])");
    bad(
        "if(t > L, P, 0)",
        "1",
        "comparison: time (s) and length (m)",
    );
    bad("if(t > tau, P, Q)", "1", "branches of if()");
    bad(
        "P",
        "if(t < 1, L, 2[m])",
        "comparison: time (s) and dimensionless",
    );
}

#[test]
fn the_cast_escape_declares_a_dimension() {
    // An empirical law: a pressure proportional to the square root of a length.
    bad("1[bar] * sqrt(L)", "1", "expected pressure (Pa)");
    ok("cast(1[bar] * sqrt(L / 1[m]) * 3, 1[Pa])", "1");
    ok("cast(sqrt(L), 1[Pa])", "cast(L, 1[N]) / 1[N]");
    // The cast's value is its first argument.
    let m = load_str("d.toml", &model("cast(2 * P, 1[Pa])", "cast(L, 1[s])")).unwrap();
    let c = powerbond::compile::compile(&m, &Default::default()).unwrap();
    let r = powerbond::sim::simulate(
        &c,
        &powerbond::solve::SolverOptions {
            t_end: 0.1,
            dt_out: 0.1,
            ..Default::default()
        },
    );
    assert_eq!(r.column("y").unwrap()[0], 1.0);
}

/// A model with one capacitor, one resistor and one source in `domain`, with laws of
/// the domain's dimensions written as units.
fn domain_model(domain: &str, e: &str, q: &str, r: &str, c: &str) -> String {
    format!(
        r#"[model]
name = "dom"
[elements]
S  = {{ type = "Se", effort = "2[{e}] + 0 * t", domain = "{domain}" }}
J  = {{ type = "1" }}
C1 = {{ type = "C", effort = "q / 1[{c}]", q0 = "1[{q}]" }}
R1 = {{ type = "R", effort = "f * 1[{r}]" }}
R2 = {{ type = "R", flow = "e / 1[{r}]" }}
J0 = {{ type = "0" }}
[bonds]
b1 = "S -> J"
b2 = "J -> C1"
b3 = "J -> R1"
b4 = "J -> J0"
b5 = "J0 -> R2"
[outputs]
P = "C1.e * C1.f"
"#
    )
}

#[test]
fn every_domain_gives_its_ports_effort_flow_displacement_and_momentum() {
    let cases = [
        ("translation", "N", "m", "N*s/m", "m/N"),
        ("rotation", "N*m", "rad", "N*m*s", "rad/(N*m)"),
        ("electrical", "V", "C", "Ohm", "F"),
        ("hydraulic", "Pa", "m^3", "Pa*s/m^3", "m^3/Pa"),
    ];
    for (d, e, q, r, c) in cases {
        let text = domain_model(d, e, q, r, c);
        load_str("dom.toml", &text).unwrap_or_else(|err| panic!("{d}: {err}"));
        // effort x flow is a power in every domain.
        let dom = Domain::parse(d).unwrap();
        let p = dims::port_dims(Some(dom)).unwrap();
        assert_eq!(p[0].mul(p[1]), Dim::from(Dimension::POWER), "{d}");
        assert_eq!(
            p[2],
            Dim::from(Dimension::TIME).mul(p[1]),
            "{d}: q = integral of f"
        );
        assert_eq!(
            p[3],
            Dim::from(Dimension::TIME).mul(p[0]),
            "{d}: p = integral of e"
        );
        // A law of the wrong dimension in this domain is rejected, naming the element.
        let wrong = text.replace(&format!("q / 1[{c}]"), &format!("q / 1[{r}]"));
        let err = load_str("dom.toml", &wrong).unwrap_err().to_string();
        assert!(err.contains("element 'C1', field 'effort'"), "{d}: {err}");
        let wrong = text.replace(&format!("1[{q}]"), &format!("1[{e}]"));
        let err = load_str("dom.toml", &wrong).unwrap_err().to_string();
        assert!(err.contains("element 'C1', field 'q0'"), "{d}: {err}");
        let wrong = text.replace(&format!("e / 1[{r}]"), &format!("e * 1[{r}]"));
        let err = load_str("dom.toml", &wrong).unwrap_err().to_string();
        assert!(err.contains("element 'R2', field 'flow'"), "{d}: {err}");
    }
}

#[test]
fn signal_blocks_carry_the_dimension_they_are_fed() {
    let text = |extra: &str, out: &str| {
        format!(
            r#"[model]
name = "sig"
[parameters]
F0 = "10 N"
[signals]
src = {{ type = "step", t0 = "0.1 s", after = "F0" }}
g   = {{ type = "gain", input = "src", k = "2" }}
int = {{ type = "integrator", input = "g" }}
lim = {{ type = "limiter", input = "g", min = "-5 N", max = "5 N" }}
ex  = {{ type = "expression", expr = "int / 1[s] + lim" }}
{extra}
[outputs]
y = "{out}"
"#
        )
    };
    load_str("s.toml", &text("", "ex - 1[N]")).unwrap();
    load_str("s.toml", &text("", "int - 1[N*s]")).unwrap();
    let e = load_str("s.toml", &text("", "ex - 1[m]"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("force (N) and length (m)"), "{e}");
    let e = load_str(
        "s.toml",
        &text(r#"bad = { type = "sum", inputs = ["src", "int"] }"#, "1"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("signal 'bad'"), "{e}");
    let e = load_str(
        "s.toml",
        &text(
            r#"lim2 = { type = "limiter", input = "src", min = "0", max = "2 m" }"#,
            "1",
        ),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("signal 'lim2', field 'max'"), "{e}");
    // Dimensionless blocks stay dimensionless.
    load_str(
        "s.toml",
        &text(
            r#"s2 = { type = "sine", amplitude = "1", frequency = "2 Hz" }"#,
            "sin(s2)",
        ),
    )
    .unwrap();
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut v: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
    v.sort();
    for p in v {
        if p.is_dir() {
            model_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            if text.contains("[model]") && !text.contains("[experiment]") {
                out.push(p);
            }
        }
    }
}

/// Check one model and return its report (the components expanded as `build` does).
fn report(path: &Path) -> dims::DimsReport {
    let spec = read_model_file(path).unwrap_or_else(|e| panic!("{e}"));
    let model = build(&spec).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut expanded = spec.clone();
    powerbond::components::expand_all(&mut expanded).unwrap();
    dims::check(&expanded, &model).unwrap()
}

#[test]
fn every_example_and_validation_model_passes_and_the_laws_are_counted() {
    let mut files = Vec::new();
    for d in ["examples", "tests/validation"] {
        model_files(&root().join(d), &mut files);
    }
    assert!(files.len() >= 20, "{files:?}");
    let mut total = dims::DimsReport::default();
    for f in &files {
        let r = report(f);
        total.checked += r.checked;
        total.known += r.known;
        total.laws += r.laws;
    }
    eprintln!(
        "dimension check over {} model files: {} expressions checked ({} of fully known dimension), {} element laws and values checked against their port",
        files.len(),
        total.checked,
        total.known,
        total.laws
    );
    assert!(total.laws > 200, "{total:?}");
    assert!(total.known * 10 > total.checked * 8, "{total:?}");
}

/// A model holding one instance of a component with its defaults (and every required
/// parameter and input given).
fn component_model(def: &powerbond::components::ComponentDef) -> String {
    let mut fields = vec![format!("type = \"{}\"", def.type_name)];
    for p in def.params.iter().filter(|p| p.default.is_none()) {
        let unit = if p.unit == "1" { "" } else { p.unit };
        fields.push(format!("{} = \"1 {unit}\"", p.name));
    }
    for i in def.inputs {
        let v = match i.unit {
            "1" | "" => "1".to_string(),
            u => format!("1[{u}]"),
        };
        fields.push(format!("{} = \"{v}\"", i.name));
    }
    let fluid = if def.uses_fluid && def.type_name != "fluid" {
        "fluid = { type = \"fluid\" }\n"
    } else {
        ""
    };
    format!(
        "[model]\nname = \"one\"\n[components]\n{fluid}c = {{ {} }}\n",
        fields.join(", ")
    )
}

#[test]
fn every_component_passes_with_its_defaults() {
    let mut n = 0;
    for def in powerbond::components::registry() {
        let text = component_model(def);
        let spec = match read_model_str("one.toml", &text) {
            Ok(s) => s,
            Err(e) => panic!("{}: {e}\n{text}", def.type_name),
        };
        match build(&spec) {
            Ok(model) => {
                let mut ex = spec.clone();
                powerbond::components::expand_all(&mut ex).unwrap();
                let r = dims::check(&ex, &model).unwrap();
                assert!(r.checked > 0, "{}", def.type_name);
                n += 1;
            }
            Err(e) => {
                // Only a component that cannot stand alone may fail, and not on units.
                let s = e.to_string();
                assert!(
                    !matches!(e.kind, powerbond::model::ErrorKind::Unit),
                    "{}: {s}",
                    def.type_name
                );
            }
        }
    }
    assert!(n >= 8, "{n} components built alone");
}
