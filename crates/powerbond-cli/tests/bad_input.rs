//! The bad-input corpus (tests/bad-input at the repository root): every case of
//! tests/bad-input/cases.toml is run through the real binary (`check` for models, `run`
//! for experiments) and must exit with its code (2: bad input) within 20 s, without a
//! panic, with every expected part of the message on standard error and, where the case
//! names one, the place `file:line:column`.
//!
//! Cases with `generate` are written at run time into a temp folder (a 50 MB file, deep
//! nesting), so the repository does not carry them.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use toml::de::{DeTable, DeValue};

/// Longest a case may take.
const TIMEOUT: Duration = Duration::from_secs(20);

fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-input")
}

/// One case of the manifest.
#[derive(Debug)]
struct Case {
    /// File relative to the corpus folder, or the name of a generated file.
    file: String,
    /// Generator name, for files written at run time.
    generate: Option<String>,
    /// `check` (a model) or `run` (an experiment).
    command: String,
    /// Parts of the message that must all appear on standard error.
    expect: Vec<String>,
    /// `line:column` of the place, when the message has one.
    at: Option<String>,
    /// Exit code.
    code: i32,
}

fn cases() -> Vec<Case> {
    let path = corpus().join("cases.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let doc = DeTable::parse(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let list = doc
        .get_ref()
        .get("case")
        .and_then(|v| v.get_ref().as_array())
        .unwrap_or_else(|| panic!("{path:?}: no [[case]]"));
    let s = |t: &DeTable<'_>, k: &str| {
        t.get(k)
            .and_then(|v| v.get_ref().as_str())
            .map(String::from)
    };
    list.iter()
        .map(|v| {
            let t = v.get_ref().as_table().expect("[[case]] is a table");
            let expect = match t.get("expect").map(|v| v.get_ref()) {
                Some(DeValue::Array(a)) => a
                    .iter()
                    .map(|x| x.get_ref().as_str().expect("expect: strings").to_string())
                    .collect(),
                Some(DeValue::String(x)) => vec![x.to_string()],
                _ => panic!("case {t:?}: no expect"),
            };
            let code = match t.get("code").map(|v| v.get_ref()) {
                Some(DeValue::Integer(i)) => i.as_str().parse().expect("code"),
                _ => 2,
            };
            Case {
                file: s(t, "file").expect("case: file"),
                generate: s(t, "generate"),
                command: s(t, "command").unwrap_or_else(|| "check".into()),
                expect,
                at: s(t, "at"),
                code,
            }
        })
        .collect()
}

/// Write a generated case into `dir`; the path.
fn generate(kind: &str, dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    let head = "[model]\nname = \"generated\"\n";
    let text: String = match kind {
        // 50 MB: a valid header and then 50 MB of parameters.
        "huge" => {
            let mut s = String::with_capacity(51 << 20);
            s.push_str(head);
            s.push_str("[parameters]\n");
            let mut k = 0;
            while s.len() < 50_000_000 {
                s.push_str(&format!("p{k} = \"{k} Pa\"  # padding padding padding\n"));
                k += 1;
            }
            s
        }
        "deep_arrays" => format!(
            "{head}[parameters]\nx = {}{}\n",
            "[".repeat(10_000),
            "]".repeat(10_000)
        ),
        "deep_inline_tables" => format!(
            "{head}[parameters]\nx = {}1{}\n",
            "{ a = ".repeat(10_000),
            " }".repeat(10_000)
        ),
        "deep_dotted_key" => format!("{head}[parameters]\n{} = 1\n", vec!["a"; 10_000].join(".")),
        "deep_header" => format!("{head}[{}]\n", vec!["a"; 10_000].join(".")),
        "deep_expression" => format!(
            "{head}[parameters]\nx = \"{}1{}\"\n",
            "(".repeat(10_000),
            ")".repeat(10_000)
        ),
        "deep_unit" => format!(
            "{head}[parameters]\nx = \"1 {}m{}\"\n",
            "(".repeat(10_000),
            ")".repeat(10_000)
        ),
        "deep_experiment" => format!(
            "[experiment]\nname = \"x\"\nmodel = \"m.toml\"\n[outputs]\ncolumns = {}{}\n",
            "[".repeat(10_000),
            "]".repeat(10_000)
        ),
        "huge_experiment" => {
            let mut s = String::from("[experiment]\nname = \"x\"\nmodel = \"m.toml\"\n");
            while s.len() < 50_000_000 {
                s.push_str("# padding padding padding padding padding padding padding\n");
            }
            s
        }
        other => panic!("unknown generator '{other}'"),
    };
    std::fs::write(&p, text).expect("write generated case");
    p
}

/// Run the binary, polling for at most [`TIMEOUT`]: (exit code, stderr, elapsed).
fn run_limited(args: &[&str], cwd: &Path) -> (Option<i32>, String, Duration) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start the powerbond binary");
    // Read stderr on a thread so a full pipe cannot block the child.
    let mut err = child.stderr.take().expect("piped stderr");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let status = loop {
        match child.try_wait().expect("waiting for the child") {
            Some(st) => break Some(st),
            None if start.elapsed() > TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    };
    let stderr = reader.join().unwrap_or_default();
    (status.and_then(|s| s.code()), stderr, start.elapsed())
}

#[test]
fn corpus_has_enough_cases() {
    let c = cases();
    assert!(c.len() >= 40, "only {} cases", c.len());
    let models = c.iter().filter(|c| c.command == "check").count();
    let experiments = c.iter().filter(|c| c.command == "run").count();
    assert!(
        models >= 20 && experiments >= 10,
        "{models} models, {experiments} experiments"
    );
    // Every file of the corpus is a case (or the one valid model the experiments use).
    for sub in ["models", "experiments"] {
        for e in std::fs::read_dir(corpus().join(sub)).expect("corpus folder") {
            let name = format!("{sub}/{}", e.expect("entry").file_name().to_string_lossy());
            assert!(
                name == "experiments/model_rc.toml" || c.iter().any(|c| c.file == name),
                "{name} is in the corpus but not in cases.toml"
            );
        }
    }
}

#[test]
fn every_bad_input_exits_2_with_its_message() {
    let tmp = std::env::temp_dir().join(format!("powerbond-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let out = tmp.join("out");
    let mut failures = Vec::new();
    let all = cases();
    for case in &all {
        let path = match &case.generate {
            Some(kind) => generate(kind, &tmp, &case.file),
            None => corpus().join(&case.file),
        };
        assert!(path.exists(), "{}: no such file", case.file);
        let p = path.to_str().expect("UTF-8 path");
        let args: Vec<&str> = match case.command.as_str() {
            "check" => vec!["check", p],
            "run" => vec![
                "run",
                p,
                "--out",
                out.to_str().expect("UTF-8"),
                "--no-plots",
                "--quiet",
            ],
            other => panic!("{}: unknown command {other}", case.file),
        };
        let (code, stderr, took) = run_limited(&args, &tmp);
        let mut problems = Vec::new();
        if code.is_none() {
            problems.push(format!("no exit code after {took:?} (hang or signal)"));
        }
        if code == Some(101) || stderr.contains("panicked") {
            problems.push("panicked".to_string());
        }
        if code != Some(case.code) && code.is_some() {
            problems.push(format!("exit code {code:?}, expected {}", case.code));
        }
        for w in &case.expect {
            if !stderr.contains(w.as_str()) {
                problems.push(format!("message lacks '{w}'"));
            }
        }
        if let Some(at) = &case.at {
            // The place: the file's name, then :line:column.
            let file_name = path.file_name().and_then(|s| s.to_str()).unwrap_or("");
            let place = format!("{file_name}:{at}");
            if !stderr.contains(&place) {
                problems.push(format!("message lacks the place '{place}'"));
            }
        }
        if case.generate.is_some() {
            let _ = std::fs::remove_file(&path);
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{} ({}): {}\n  stderr: {}",
                case.file,
                case.command,
                problems.join("; "),
                stderr.trim()
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    assert!(
        failures.is_empty(),
        "{} of {} bad-input cases failed:\n{}",
        failures.len(),
        all.len(),
        failures.join("\n")
    );
}

/// The variants of `pub enum NAME` in a source file.
fn variants(file: &str, name: &str) -> Vec<String> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../powerbond/src")
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let start = text
        .find(&format!("pub enum {name} {{"))
        .unwrap_or_else(|| panic!("no enum {name} in {file}"));
    let mut v = Vec::new();
    for line in text[start..].lines().skip(1) {
        if line.starts_with('}') {
            break;
        }
        // A variant: four spaces then a capitalised name.
        let Some(rest) = line.strip_prefix("    ") else {
            continue;
        };
        let ident: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if ident.starts_with(|c: char| c.is_ascii_uppercase()) {
            v.push(ident);
        }
    }
    assert!(!v.is_empty(), "no variants found in {name}");
    v
}

#[test]
fn docs_errors_md_covers_every_error_kind() {
    let doc_path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/errors.md");
    let doc = std::fs::read_to_string(&doc_path).expect("docs/errors.md");
    let mut missing = Vec::new();
    for (file, name) in [
        ("spec/error.rs", "ErrorKind"),
        ("compile/error.rs", "CompileError"),
        ("causality/mod.rs", "CausalityError"),
        ("units/mod.rs", "UnitError"),
        ("solve/mod.rs", "SolveError"),
        ("analysis/mod.rs", "AnalysisError"),
        ("expr/tape.rs", "TapeError"),
    ] {
        for v in variants(file, name) {
            if !doc.contains(&format!("`{v}`")) {
                missing.push(format!("{name}::{v}"));
            }
        }
    }
    for w in [
        "cavitation_A",
        "end_stop_rod",
        "spool_limit",
        "command_limit",
        "energy_balance",
    ] {
        if !doc.contains(w) {
            missing.push(format!("warning {w}"));
        }
    }
    assert!(
        missing.is_empty(),
        "docs/errors.md does not mention: {}",
        missing.join(", ")
    );
}
