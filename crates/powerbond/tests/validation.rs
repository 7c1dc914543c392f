//! The standing validation suite (docs/validation.md): record and replay.
//!
//! Every folder of `tests/validation/` is one case: `model.toml` (the model),
//! `reference.csv` (a reference trajectory from an independent source: a closed form, an
//! ODE derived by hand and solved by scipy at rtol 1e-12, or another tool's published
//! results (the `hopsan_*` cases: Hopsan's recorded validation data), written by the
//! folder's `gen.py`; the test only reads the CSV), `case.toml` (where the reference comes from,
//! the solver(s) and tolerances, and one tolerance per signal with the reason for it) and
//! a README line. The test simulates each case with each of its solvers and compares
//! every listed signal at every reference instant: the error is
//! `max_t |sim - ref| / scale` with `scale` the largest `|ref|` of the signal (or the
//! case's own `scale`), optionally only over a window `from <= t <= to` of the signal
//! (the same output may be listed again with another window and tolerance). It prints every measured error (`cargo test --release -p
//! powerbond --test validation -- --nocapture`) and fails when one exceeds its tolerance.

use powerbond::compile::{compile, CompileOptions};
use powerbond::sim::simulate;
use powerbond::solve::{Method, SolverOptions};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/validation")
}

struct Signal {
    name: String,
    tol: f64,
    scale: Option<f64>,
    /// Compare only at the instants `from <= t <= to` (s); the whole run by default.
    /// The scale is still the whole run's largest `|ref|`.
    from: f64,
    to: f64,
}

struct Case {
    name: String,
    solvers: Vec<String>,
    rtol: f64,
    atol: f64,
    signals: Vec<Signal>,
}

/// A TOML value, converted from the parser's document (the crate's `toml` has no serde).
enum V {
    S(String),
    N(f64),
    A(Vec<V>),
    T(Vec<(String, V)>),
    Other,
}

impl V {
    fn get(&self, key: &str) -> Option<&V> {
        match self {
            V::T(items) => items.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
    fn str(&self) -> Option<&str> {
        match self {
            V::S(s) => Some(s),
            _ => None,
        }
    }
    fn num(&self) -> Option<f64> {
        match self {
            V::N(x) => Some(*x),
            _ => None,
        }
    }
}

fn conv(v: &toml::de::DeValue<'_>) -> V {
    use toml::de::DeValue;
    match v {
        DeValue::String(s) => V::S(s.to_string()),
        DeValue::Integer(i) => V::N(i.as_str().replace('_', "").parse().unwrap()),
        DeValue::Float(f) => V::N(f.as_str().replace('_', "").parse().unwrap()),
        DeValue::Array(a) => V::A(a.iter().map(|x| conv(x.get_ref())).collect()),
        DeValue::Table(t) => V::T(
            t.iter()
                .map(|(k, x)| (k.get_ref().to_string(), conv(x.get_ref())))
                .collect(),
        ),
        _ => V::Other,
    }
}

fn read_case(dir: &Path) -> Case {
    let name = dir.file_name().unwrap().to_string_lossy().to_string();
    let text = std::fs::read_to_string(dir.join("case.toml"))
        .unwrap_or_else(|e| panic!("{name}/case.toml: {e}"));
    let doc = toml::de::DeTable::parse(&text)
        .unwrap_or_else(|e| panic!("{name}/case.toml: {}", e.message()));
    let v = V::T(
        doc.get_ref()
            .iter()
            .map(|(k, x)| (k.get_ref().to_string(), conv(x.get_ref())))
            .collect(),
    );
    let f = |k: &str| {
        v.get(k)
            .and_then(V::num)
            .unwrap_or_else(|| panic!("{name}/case.toml: '{k}' must be a number"))
    };
    for key in ["source", "covers"] {
        assert!(
            v.get(key).and_then(V::str).is_some_and(|s| !s.is_empty()),
            "{name}/case.toml: '{key}' must say where the reference comes from / what it covers"
        );
    }
    let solvers = match (v.get("solvers"), v.get("solver")) {
        (Some(V::A(list)), _) => list.iter().map(|s| s.str().unwrap().to_string()).collect(),
        (None, Some(s)) => vec![s.str().unwrap().to_string()],
        _ => vec!["bdf".to_string()],
    };
    let Some(V::A(sigs)) = v.get("signal") else {
        panic!("{name}/case.toml: no [[signal]]")
    };
    let signals = sigs
        .iter()
        .map(|t| {
            assert!(
                t.get("reason")
                    .and_then(V::str)
                    .is_some_and(|r| !r.is_empty()),
                "{name}: every signal's tolerance needs a reason"
            );
            Signal {
                name: t.get("name").and_then(V::str).unwrap().to_string(),
                tol: t.get("tol").and_then(V::num).unwrap(),
                scale: t.get("scale").and_then(V::num),
                from: t.get("from").and_then(V::num).unwrap_or(f64::NEG_INFINITY),
                to: t.get("to").and_then(V::num).unwrap_or(f64::INFINITY),
            }
        })
        .collect();
    let (rtol, atol) = (f("rtol"), f("atol"));
    Case {
        name,
        solvers,
        rtol,
        atol,
        signals,
    }
}

/// (header without `time`, times, rows)
fn read_csv(path: &Path) -> (Vec<String>, Vec<f64>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(str::to_string)
        .collect();
    let mut t = Vec::new();
    let mut rows = Vec::new();
    for l in lines.filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
        t.push(v[0]);
        rows.push(v[1..].to_vec());
    }
    (header, t, rows)
}

/// Run one case with one solver; the measured error of every signal.
fn run_case(dir: &Path, case: &Case, solver: &str) -> Vec<(String, f64, f64)> {
    let model = powerbond::model::load(&dir.join("model.toml"))
        .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    let sys = compile(&model, &CompileOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    let method: Method = solver
        .parse()
        .unwrap_or_else(|e| panic!("{}: solver {solver}: {e:?}", case.name));
    let (header, t_ref, rows) = read_csv(&dir.join("reference.csv"));
    let opts = SolverOptions {
        method,
        rtol: case.rtol,
        atol: vec![case.atol],
        t0: model.sim.t_start,
        t_end: model.sim.t_end,
        dt_out: model.sim.dt_out,
        ..SolverOptions::default()
    };
    let r = simulate(&sys, &opts);
    if let Some(e) = &r.error {
        panic!("{} ({solver}): the simulation failed: {e}", case.name);
    }
    assert_eq!(
        r.t.len(),
        t_ref.len(),
        "{} ({solver}): {} output rows, the reference has {}",
        case.name,
        r.t.len(),
        t_ref.len()
    );
    for (a, b) in r.t.iter().zip(&t_ref) {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
            "{}: time {a} vs {b}",
            case.name
        );
    }
    let mut out = Vec::new();
    for s in &case.signals {
        let j = header
            .iter()
            .position(|h| *h == s.name)
            .unwrap_or_else(|| panic!("{}: no column {} in reference.csv", case.name, s.name));
        let sim = r
            .column(&s.name)
            .unwrap_or_else(|| panic!("{}: no output {}", case.name, s.name));
        let scale = s
            .scale
            .unwrap_or_else(|| rows.iter().map(|row| row[j].abs()).fold(0.0, f64::max));
        assert!(
            scale > 0.0,
            "{}: signal {} has zero scale",
            case.name,
            s.name
        );
        let err = sim
            .iter()
            .zip(&rows)
            .zip(&t_ref)
            .filter(|(_, &t)| t >= s.from && t <= s.to)
            .map(|((v, row), _)| (v - row[j]).abs() / scale)
            .fold(
                0.0,
                |a: f64, b| if b.is_nan() { f64::INFINITY } else { a.max(b) },
            );
        let label = if s.from.is_finite() || s.to.is_finite() {
            let to = if s.to.is_finite() {
                format!("{}", s.to)
            } else {
                "end".to_string()
            };
            format!("{}[{}..{to}]", s.name, s.from.max(model.sim.t_start))
        } else {
            s.name.clone()
        };
        out.push((label, err, s.tol));
    }
    out
}

#[test]
fn every_validation_case_matches_its_reference() {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("model.toml").exists())
        .collect();
    dirs.sort();
    assert!(
        dirs.len() >= 10,
        "expected at least ten validation cases, found {}",
        dirs.len()
    );
    let mut failures = Vec::new();
    for dir in &dirs {
        assert!(
            dir.join("README.md").exists() && dir.join("reference.csv").exists(),
            "{}: every case has a README.md and a reference.csv",
            dir.display()
        );
        let case = read_case(dir);
        for solver in &case.solvers {
            let measured = match std::panic::catch_unwind(|| run_case(dir, &case, solver)) {
                Ok(m) => m,
                Err(p) => {
                    let msg = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    println!("validation {:<32} {solver:<10} FAILED: {msg}", case.name);
                    failures.push(format!("{} ({solver}): {msg}", case.name));
                    continue;
                }
            };
            for (sig, err, tol) in measured {
                let verdict = if err <= tol { "ok" } else { "FAIL" };
                println!(
                    "validation {:<32} {:<10} {:<6} error {:.2e} (tolerance {:.0e}) {verdict}",
                    case.name, solver, sig, err, tol
                );
                if err > tol {
                    failures.push(format!(
                        "{} ({solver}) {sig}: error {err:.3e} > {tol:.0e}",
                        case.name
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
