//! Helpers shared by the CLI test binaries: running the real `powerbond` binary, reading
//! its output, and fresh temporary paths. Each test binary uses a part of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_powerbond")
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run the binary with `args`.
pub fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("cannot run the powerbond binary")
}

/// A path as `&str` (the test paths are UTF-8).
pub fn p(path: &Path) -> &str {
    path.to_str().expect("paths are UTF-8")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert the exit code and that the binary did not panic, with the output in the message.
pub fn assert_code(o: &Output, code: i32, what: &str) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "{what}: exit status {:?}, expected {code}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        stdout(o),
        stderr(o)
    );
    assert!(
        !stderr(o).contains("panicked"),
        "{what}: the binary panicked:\n{}",
        stderr(o)
    );
}

/// Standard output of a run that must succeed.
pub fn stdout_of(args: &[&str]) -> String {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    String::from_utf8(o.stdout).expect("the output is UTF-8")
}

/// A fresh path in the temp directory (unique per process and call).
pub fn temp_path(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let k = N.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!(
        "powerbond-cli-test-{}-{k}-{name}",
        std::process::id()
    ))
}

/// A fresh, empty folder in the temp directory.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = temp_path(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("creating a temp dir");
    d
}

/// A result CSV of `simulate` or `run` read with the library's reader (either header
/// form): the column names without units (time first), their units (`""` for none) and
/// the rows.
pub fn result_csv(path: &Path) -> (Vec<String>, Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let t = powerbond::sim::read_csv(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rows = (0..t.lines.len())
        .map(|i| t.columns.iter().map(|c| c[i]).collect())
        .collect();
    (t.names, t.units, rows)
}

/// A mass-spring chain of `n` cells (a 1-junction with a mass, a 0-junction with a
/// spring, 4n elements) with the first spring's displacement `x` as its output: a model
/// that takes about a second per 20,000 cells to read, build and compile.
pub fn mass_spring_chain(n: usize) -> String {
    let mut s = String::from(
        "[model]\nname = \"chain\"\n[parameters]\nm = \"1 kg\"\nc = \"1 m/N\"\n[elements]\n",
    );
    for k in 0..n {
        s += &format!("P{k} = {{ type = \"1\" }}\nI{k} = {{ type = \"I\", I = \"m\", p0 = \"0\" }}\nZ{k} = {{ type = \"0\" }}\nK{k} = {{ type = \"C\", C = \"c\", q0 = \"0\" }}\n");
    }
    s += "[bonds]\n";
    for k in 0..n {
        s +=
            &format!("i{k} = \"P{k} -> I{k}\"\na{k} = \"P{k} -> Z{k}\"\nk{k} = \"Z{k} -> K{k}\"\n");
        if k + 1 < n {
            s += &format!("n{k} = \"Z{k} -> P{}\"\n", k + 1);
        }
    }
    s += "[outputs]\nx = \"K0.q\"\n";
    s
}
