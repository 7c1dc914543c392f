//! Submodels (model files used as component types): the same results as the elements
//! written inline, the closed form of the circuit, qualified `--set`, and the errors
//! naming the chain of instances.

use powerbond::compile::{compile, CompileOptions};
use powerbond::model::{build, read_model_file, ErrorKind};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/submodel")
}

fn run_spec(spec: &powerbond::model::ModelSpec) -> SimResult {
    let model = build(spec).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let r = simulate(
        &sys,
        &SolverOptions {
            method: Method::Bdf,
            rtol: 1e-10,
            atol: vec![1e-12],
            t0: 0.0,
            t_end: 5.0,
            dt_out: 0.01,
            ..SolverOptions::default()
        },
    );
    assert!(r.error.is_none(), "{:?}", r.error);
    r
}

fn run(file: &Path, set: &[(&str, &str)]) -> SimResult {
    let mut spec = read_model_file(file).unwrap_or_else(|e| panic!("{e}"));
    for (k, v) in set {
        spec.set(k, v);
    }
    run_spec(&spec)
}

/// max |a - b| / scale over the run
fn max_diff(a: &[f64], b: &[f64], scale: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn a_nested_submodel_gives_the_inline_result() {
    let sub = run(&dir().join("top.toml"), &[]);
    let inl = run(&dir().join("inline.toml"), &[]);
    assert_eq!(sub.t, inl.t);
    let (qs, qi) = (sub.column("q").unwrap(), inl.column("q").unwrap());
    // q reaches C E = 0.5 C
    assert!(
        max_diff(&qs, &qi, 0.5) < 1e-12,
        "{}",
        max_diff(&qs, &qi, 0.5)
    );
    // the submodel's own outputs are signals of the instance
    assert!(max_diff(&sub.column("q_out").unwrap(), &qi, 0.5) < 1e-12);
    let (is, ii) = (sub.column("i").unwrap(), inl.column("i").unwrap());
    assert!(max_diff(&is, &ii, 0.5) < 1e-12);
}

/// q(t) = C E (1 - exp(-t / (R C))) with E = 1 V.
fn closed_form(r: &SimResult, res: f64, cap: f64) -> f64 {
    let q = r.column("q").unwrap();
    let exact: Vec<f64> =
        r.t.iter()
            .map(|&t| cap * (1.0 - (-t / (res * cap)).exp()))
            .collect();
    max_diff(&q, &exact, cap)
}

#[test]
fn qualified_set_reaches_parameters_at_every_level() {
    let top = dir().join("top.toml");
    // defaults: the filter gives R = 2 Ohm, C = 0.5 F to its rc
    assert!(closed_form(&run(&top, &[]), 2.0, 0.5) < 1e-7);
    // the filter's parameter
    assert!(closed_form(&run(&top, &[("f.R_f", "4 Ohm")]), 4.0, 0.5) < 1e-7);
    // the inner instance's parameter, two levels down, over the filter's binding
    assert!(closed_form(&run(&top, &[("f.rc.C", "0.25 F")]), 2.0, 0.25) < 1e-7);
}

#[test]
fn ranges_and_units_of_instance_parameters_are_checked() {
    // --set below the declared min, two levels down: the place is the command line
    let mut spec = read_model_file(&dir().join("top.toml")).unwrap();
    spec.set("f.rc.R", "-1 Ohm");
    let e = build(&spec).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NonPhysical, "{e}");
    let s = e.to_string();
    assert!(s.starts_with("--set f.rc.R"), "{s}");
    assert!(
        s.contains("instance 'f.rc', parameter 'R' is -1, below its min 0"),
        "{s}"
    );
    // above the max: the filter's parameter is in range, the value it gives its rc is not;
    // the place is the filter's binding, named by the chain
    let mut spec = read_model_file(&dir().join("top.toml")).unwrap();
    spec.set("f.C_f", "20 F");
    let e = build(&spec).unwrap_err();
    let s = e.to_string();
    assert!(e.loc.file.ends_with("top.toml"), "{s}");
    assert!(s.contains("in instance 'f' ("), "{s}");
    assert!(s.contains("filter.toml:"), "{s}");
    assert!(s.contains("parameter 'C' is 20, above its max 10"), "{s}");
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

const TOP_HEAD: &str = "[model]\nname = \"t\"\n[elements]\nS = { type = \"Se\", effort = \"1\", domain = \"electrical\" }\n";

fn read_err(text: &str, files: &[(&str, &str)]) -> powerbond::model::ModelError {
    let tmp = tempfile::tempdir().unwrap();
    for (n, t) in files {
        write(tmp.path(), n, t);
    }
    let top = write(tmp.path(), "top.toml", text);
    match read_model_file(&top).and_then(|s| build(&s)) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            // the place is always in the top file, the chain in the message
            assert!(e.loc.file.ends_with("top.toml"), "{e}");
            e
        }
    }
}

const RC: &str = "[model]\nname = \"rc\"\n[ports]\np = { at = \"J\", domain = \"electrical\" }\n[parameters]\nR = { value = \"1 Ohm\", unit = \"Ohm\", min = 0.0 }\n[elements]\nJ = { type = \"1\" }\nC1 = { type = \"C\", C = \"1\" }\nR1 = { type = \"R\", R = \"R\" }\n[bonds]\nb1 = \"J -> C1\"\nb2 = \"J -> R1\"\n";

#[test]
fn submodel_errors_name_the_chain() {
    let with =
        |comp: &str, bonds: &str| format!("{TOP_HEAD}[components]\n{comp}\n[bonds]\n{bonds}\n");
    // missing file
    let e = read_err(
        &with("x = { type = \"lib/none.toml\" }", "b1 = \"S -> x.p\""),
        &[],
    );
    assert_eq!(e.kind, ErrorKind::Missing);
    assert!(e.message.contains("none.toml' not found"), "{e}");
    // cycle a -> b -> a
    let a = "[model]\nname = \"a\"\n[components]\nb = { type = \"b.toml\" }\n";
    let b = "[model]\nname = \"b\"\n[components]\na = { type = \"a.toml\" }\n";
    let e = read_err(
        &with("x = { type = \"lib/a.toml\" }", ""),
        &[("lib/a.toml", a), ("lib/b.toml", b)],
    );
    assert_eq!(e.kind, ErrorKind::Cycle, "{e}");
    assert!(
        e.message.contains("in instance 'x'") && e.message.contains("in instance 'b'"),
        "{e}"
    );
    assert!(e.message.contains("cycle"), "{e}");
    // port bonded twice
    let e = read_err(
        &with(
            "x = { type = \"lib/rc.toml\" }",
            "b1 = \"S -> x.p\"\nb2 = \"S -> x.p\"",
        ),
        &[("lib/rc.toml", RC)],
    );
    assert_eq!(e.kind, ErrorKind::Port, "{e}");
    assert!(e.message.contains("bonded twice"), "{e}");
    // port left open
    let e = read_err(
        &format!("{TOP_HEAD}[components]\nx = {{ type = \"lib/rc.toml\" }}\n"),
        &[("lib/rc.toml", RC)],
    );
    assert_eq!(e.kind, ErrorKind::Connection, "{e}");
    assert!(
        e.message.contains("port 'p' of submodel instance 'x'") && e.message.contains("left open"),
        "{e}"
    );
    // no such port
    let e = read_err(
        &with("x = { type = \"lib/rc.toml\" }", "b1 = \"S -> x.q\""),
        &[("lib/rc.toml", RC)],
    );
    assert!(e.message.contains("has no port 'q' (its ports: p)"), "{e}");
    // unit mismatch at the instance
    let e = read_err(
        &with(
            "x = { type = \"lib/rc.toml\", R = \"3 bar\" }",
            "b1 = \"S -> x.p\"",
        ),
        &[("lib/rc.toml", RC)],
    );
    assert_eq!(e.kind, ErrorKind::Unit, "{e}");
    assert!(
        e.message.contains("parameter 'R': '3 bar' is pressure"),
        "{e}"
    );
    // min at the instance
    let e = read_err(
        &with(
            "x = { type = \"lib/rc.toml\", R = \"-3 Ohm\" }",
            "b1 = \"S -> x.p\"",
        ),
        &[("lib/rc.toml", RC)],
    );
    assert_eq!(e.kind, ErrorKind::NonPhysical, "{e}");
    // unknown field
    let e = read_err(
        &with(
            "x = { type = \"lib/rc.toml\", L = \"3\" }",
            "b1 = \"S -> x.p\"",
        ),
        &[("lib/rc.toml", RC)],
    );
    assert!(
        e.message
            .contains("has no parameter or input 'L' (expected one of: R)"),
        "{e}"
    );
    // an error inside the submodel file, found when the flat model is built
    let bad = RC.replace("R = \"R\"", "R = \"R * nope\"");
    let e = read_err(
        &with("x = { type = \"lib/rc.toml\" }", "b1 = \"S -> x.p\""),
        &[("lib/rc.toml", &bad)],
    );
    assert!(e.message.starts_with("in instance 'x' ("), "{e}");
    assert!(e.message.contains("rc.toml:"), "{e}");
}

#[test]
fn types_are_found_by_name_in_uses_folders() {
    let tmp = tempfile::tempdir().unwrap();
    write(tmp.path(), "parts/rc.toml", RC);
    let top = write(
        tmp.path(),
        "top.toml",
        &format!(
            "{}[components]\nx = {{ type = \"rc\", R = \"2 Ohm\" }}\n[bonds]\nb1 = \"S -> x.p\"\n",
            TOP_HEAD.replace("name = \"t\"", "name = \"t\"\nuses = [\"parts\"]")
        ),
    );
    let spec = read_model_file(&top).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec.instances.len(), 1);
    assert_eq!(spec.instances[0].name, "x");
    let model = build(&spec).unwrap_or_else(|e| panic!("{e}"));
    let r = model.params.iter().find(|p| p.name == "x.R").unwrap();
    assert_eq!(r.value, 2.0);
}

fn run_model_settings(file: &Path) -> SimResult {
    let model = powerbond::model::load(file).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let opts = powerbond::experiment::solver_options(&model, &sys, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let r = simulate(&sys, &opts);
    assert!(r.error.is_none(), "{:?}", r.error);
    r
}

#[test]
fn the_shaker_supply_line_as_a_submodel_gives_the_full_circuit_results() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/models");
    let a = run_model_settings(&root.join("full_circuit.toml"));
    let b = run_model_settings(&root.join("full_circuit_sub.toml"));
    assert_eq!(a.t.len(), b.t.len());
    let mut worst = (0.0_f64, String::new());
    for name in [
        "x", "v", "p_A", "p_B", "x_v", "p_P", "p_T", "p_S0", "p_acc1", "p_acc3", "q_rvA",
    ] {
        let (ca, cb) = (a.column(name).unwrap(), b.column(name).unwrap());
        let scale = ca.iter().fold(0.0_f64, |m, x| m.max(x.abs())).max(1e-300);
        let d = max_diff(&ca, &cb, scale);
        if d > worst.0 {
            worst = (d, name.to_string());
        }
    }
    assert!(
        worst.0 <= 1e-9,
        "largest relative difference {:e} in {}",
        worst.0,
        worst.1
    );
}
