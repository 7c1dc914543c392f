//! `powerbond diagram`: the SVG is valid XML with every element, one half-arrow and one
//! causal stroke per bond at the textbook end; the DOT is well formed; derivative
//! causality and algebraic loops are highlighted; bad input exits with 2.

use std::process::Command;

mod common;
use common::root;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

fn stdout_of(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// The `kind:name` labels of every element of a model, from the library's own reader.
fn labels(file: &str) -> (Vec<String>, usize) {
    let m = powerbond::model::load(&root().join(file)).unwrap();
    let l = m
        .elements
        .iter()
        .map(|e| format!("{}:{}", e.kind.type_name(), e.name))
        .collect();
    (l, m.bonds.len())
}

fn has_class(n: &roxmltree::Node, c: &str) -> bool {
    n.attribute("class")
        .is_some_and(|a| a.split_whitespace().any(|x| x == c))
}

fn count_class(doc: &roxmltree::Document, c: &str) -> usize {
    doc.descendants().filter(|n| has_class(n, c)).count()
}

fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(str::to_string))
        .collect()
}

/// Parse an SVG and check the things every drawing must have.
fn check_svg(svg: &str, labels: &[String], bonds: usize) {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML: {e}"));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let t = texts(&doc);
    for l in labels {
        assert!(t.iter().any(|x| x == l), "label {l} missing");
    }
    assert_eq!(count_class(&doc, "bond"), bonds, "bond groups");
    assert_eq!(count_class(&doc, "half-arrow"), bonds, "half-arrows");
    assert_eq!(count_class(&doc, "causal-stroke"), bonds, "causal strokes");
    assert!(
        t.iter()
            .any(|x| x.starts_with("causal stroke: at the element that receives the effort")),
        "legend states the stroke convention"
    );
    assert!(t.iter().any(|x| x.starts_with("half-arrow:")), "legend");
}

#[test]
fn dc_motor_svg_is_xml_with_every_element_and_a_stroke_per_bond() {
    let dir = std::env::temp_dir().join(format!("pb-diagram-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("dc_motor.svg");
    let o = run(&[
        "diagram",
        "examples/verification/dc_motor.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    let (l, n) = labels("examples/verification/dc_motor.toml");
    assert_eq!(n, 7);
    check_svg(&svg, &l, n);
    // A junction is labelled like the other elements (kind:name).
    assert!(l.contains(&"1:E".to_string()) && l.contains(&"GY:G".to_string()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shaker_models_flat_and_by_component() {
    for file in [
        "examples/shaker/models/simplified.toml",
        "examples/shaker/models/full_circuit.toml",
    ] {
        let (l, n) = labels(file);
        let svg = stdout_of(&["diagram", file]);
        check_svg(&svg, &l, n);
    }
    // One node per component instance; only the 8 bonds written between instances.
    let svg = stdout_of(&[
        "diagram",
        "examples/shaker/models/simplified.toml",
        "--level",
        "components",
    ]);
    let comps = [
        "pressure_source:supply",
        "tank:tank",
        "servovalve:valve",
        "cylinder:cyl",
        "relief_valve:relief_A",
        "relief_valve:relief_B",
    ];
    let comps: Vec<String> = comps.iter().map(|s| s.to_string()).collect();
    check_svg(&svg, &comps, 8);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let t = texts(&doc);
    // The bond label names the ports it joins ("line_A = valve.A -> cyl.A").
    assert!(t.iter().any(|x| x == "A → A"), "{t:?}");
    assert!(
        !t.iter().any(|x| x.starts_with("C:valve.")),
        "no inner elements"
    );
}

/// The stroke ends of the DC motor, from the textbook rules (Karnopp, Margolis and
/// Rosenberg): a source's stroke is away from it; an I in integral causality receives
/// the effort; the R on a 1-junction whose flow the inductor sets receives the flow and
/// sets the effort (stroke at the junction); the GY passes the flow-in causality on.
#[test]
fn dot_strokes_follow_the_textbook_causality_of_the_dc_motor() {
    let dot = stdout_of(&[
        "diagram",
        "examples/verification/dc_motor.toml",
        "--format",
        "dot",
    ]);
    check_dot(&dot);
    let edge = |from: &str, to: &str| -> String {
        let id = |lab: &str| -> String {
            let line = dot
                .lines()
                .find(|l| l.contains(&format!("label=\"{lab}\"")) && !l.contains("->"))
                .unwrap_or_else(|| panic!("node {lab}"));
            line.split_whitespace().next().unwrap().to_string()
        };
        let (a, b) = (id(from), id(to));
        dot.lines()
            .find(|l| l.trim().starts_with(&format!("{a} -> {b} ")))
            .unwrap_or_else(|| panic!("edge {from} -> {to}"))
            .to_string()
    };
    // Stroke at the head (the power target): arrowhead has the tee.
    let at_head = |l: &str| l.contains("arrowhead=teelvee") && l.contains("arrowtail=none");
    let at_tail = |l: &str| l.contains("arrowhead=lvee") && l.contains("arrowtail=tee");
    assert!(at_head(&edge("Se:Vin", "1:E")), "Se sets the effort on E");
    assert!(at_head(&edge("1:E", "I:La")), "La in integral causality");
    assert!(at_tail(&edge("1:E", "R:Rw")), "Rw sets the effort");
    assert!(at_head(&edge("1:M", "I:Jr")), "Jr in integral causality");
    assert!(at_tail(&edge("1:M", "R:Bf")), "Bf sets the effort");
    assert!(at_head(&edge("GY:G", "1:M")), "the GY sets the torque on M");
}

/// DOT sanity without Graphviz: balanced braces and quotes, one graph, every node an
/// edge refers to declared; with Graphviz installed, `dot` accepts it too.
fn check_dot(dot: &str) {
    let mut depth = 0i32;
    let mut in_str = false;
    let mut prev = ' ';
    for c in dot.chars() {
        if c == '"' && prev != '\\' {
            in_str = !in_str;
        } else if !in_str && c == '{' {
            depth += 1;
        } else if !in_str && c == '}' {
            depth -= 1;
            assert!(depth >= 0, "unbalanced braces");
        }
        prev = c;
    }
    assert_eq!(depth, 0, "unbalanced braces");
    assert!(!in_str, "unbalanced quotes");
    assert_eq!(dot.matches("digraph ").count(), 1);
    let mut declared = std::collections::HashSet::new();
    let mut used = Vec::new();
    for l in dot.lines().map(str::trim) {
        if let Some((lhs, _)) = l.split_once(" [") {
            if let Some((a, b)) = lhs.split_once(" -> ") {
                used.push(a.to_string());
                used.push(b.to_string());
            } else if !matches!(lhs, "node" | "edge" | "graph") {
                declared.insert(lhs.to_string());
            }
        }
    }
    assert!(!used.is_empty());
    for u in &used {
        assert!(declared.contains(u), "node {u} used but not declared");
    }
    // Graphviz, when present, is the real judge.
    if let Ok(mut child) = Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
    {
        use std::io::Write;
        child
            .stdin
            .take()
            .unwrap()
            .write_all(dot.as_bytes())
            .unwrap();
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "dot rejected it: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn dot_of_the_full_circuit_is_well_formed() {
    let dir = std::env::temp_dir().join(format!("pb-diagram-dot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("full.dot");
    // The format follows the extension of --out.
    let o = run(&[
        "diagram",
        "examples/shaker/models/full_circuit.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dot = std::fs::read_to_string(&out).unwrap();
    check_dot(&dot);
    let (l, n) = labels("examples/shaker/models/full_circuit.toml");
    for lab in &l {
        assert!(dot.contains(&format!("label=\"{lab}\"")), "{lab}");
    }
    assert_eq!(dot.matches(" -> n").count(), n);
    let dot = stdout_of(&[
        "diagram",
        "examples/shaker/models/full_circuit.toml",
        "--level",
        "components",
        "--format",
        "dot",
    ]);
    check_dot(&dot);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn derivative_causality_and_algebraic_loops_are_highlighted() {
    // dc_motor_compliance: the GY imposes the torque on the 0-junction of Cs1, so Cs1 is
    // in derivative causality (the model's own comment and docs/causality.md).
    let svg = stdout_of(&["diagram", "examples/verification/dc_motor_compliance.toml"]);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let marked: Vec<String> = doc
        .descendants()
        .filter(|n| has_class(n, "derivative"))
        .filter_map(|n| n.descendants().find(|t| t.has_tag_name("text")))
        .filter_map(|t| t.text().map(str::to_string))
        .collect();
    assert_eq!(marked, vec!["C:Cs1".to_string()]);
    assert!(texts(&doc)
        .iter()
        .any(|t| t.starts_with("storage element in derivative causality")));
    // rr_loop: the two resistors form an algebraic loop.
    let svg = stdout_of(&["diagram", "examples/verification/rr_loop.toml"]);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let marked: Vec<String> = doc
        .descendants()
        .filter(|n| has_class(n, "algebraic"))
        .filter_map(|n| n.descendants().find(|t| t.has_tag_name("text")))
        .filter_map(|t| t.text().map(str::to_string))
        .collect();
    assert!(
        marked.contains(&"R:R1".to_string()) && marked.contains(&"R:R2".to_string()),
        "{marked:?}"
    );
    // The plain DC motor has neither, and its legend does not list them.
    let svg = stdout_of(&["diagram", "examples/verification/dc_motor.toml"]);
    assert!(!svg.contains("derivative causality (eliminated"));
    assert!(!svg.contains("class=\"node derivative"));
}

#[test]
fn bad_input_exits_with_2() {
    let o = run(&["diagram", "examples/no_such_model.toml"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&[
        "diagram",
        "examples/verification/dc_motor.toml",
        "--format",
        "png",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("svg") && e.contains("dot"), "{e}");
}
