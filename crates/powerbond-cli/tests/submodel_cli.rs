//! Submodels from the command line: `components` lists those on POWERBOND_PATH and shows
//! one's interface, `check` prints the hierarchy, `diagram --level components --expand`
//! opens an instance.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(args: &[&str], path_var: Option<&str>) -> (i32, String, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_powerbond"));
    c.args(args).current_dir(root());
    match path_var {
        Some(p) => c.env("POWERBOND_PATH", p),
        None => c.env_remove("POWERBOND_PATH"),
    };
    let o = c.output().expect("run powerbond");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

const LIB: &str = "crates/powerbond/tests/submodel/lib";
const TOP: &str = "crates/powerbond/tests/submodel/top.toml";

#[test]
fn components_lists_and_shows_submodels_on_the_path() {
    let (code, out, err) = run(&["components"], Some(LIB));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("submodels on POWERBOND_PATH:"), "{out}");
    let line = out
        .lines()
        .find(|l| l.starts_with("rc "))
        .expect("rc listed");
    assert!(line.contains("series RC"), "{line}");
    assert!(out.lines().any(|l| l.starts_with("filter ")), "{out}");
    // without the variable: the built-in list only
    let (_, out, _) = run(&["components"], None);
    assert!(!out.contains("submodels on POWERBOND_PATH"), "{out}");
    // one submodel: ports, parameters with unit and range, outputs
    let (code, out, err) = run(&["components", "rc"], Some(LIB));
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("ports:") && out.contains("electrical"),
        "{out}"
    );
    let r = out
        .lines()
        .find(|l| l.trim_start().starts_with("R "))
        .expect("R");
    assert!(r.contains("Ohm") && r.contains(">= 0"), "{r}");
    let c = out
        .lines()
        .find(|l| l.trim_start().starts_with("C "))
        .expect("C");
    assert!(c.contains("[0, 10]"), "{c}");
    assert!(
        out.contains("signal outputs") && out.contains("C1.q"),
        "{out}"
    );
    // by path, without the variable
    let (code, out, _) = run(&["components", &format!("{LIB}/filter.toml")], None);
    assert_eq!(code, 0);
    assert!(out.contains("R_f"), "{out}");
    // a missing file is named
    let (code, _, err) = run(&["components", "no/such.toml"], None);
    assert_ne!(code, 0);
    assert!(err.contains("such.toml"), "{err}");
}

#[test]
fn check_prints_the_hierarchy() {
    let (code, out, err) = run(&["check", TOP], None);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("submodel instances:"), "{out}");
    let f = out
        .lines()
        .position(|l| {
            l.trim()
                == format!(
                    "f = lib/filter.toml ({})",
                    "crates/powerbond/tests/submodel/lib/filter.toml"
                )
        })
        .expect(&out);
    let rc = out.lines().nth(f + 1).unwrap();
    assert!(
        rc.contains("  f.rc = rc (") && rc.ends_with("rc.toml)"),
        "{rc}"
    );
}

#[test]
fn diagram_draws_an_instance_as_one_node_or_opens_it() {
    let dot = |extra: &[&str]| {
        let mut a = vec!["diagram", TOP, "--format", "dot", "--level", "components"];
        a.extend(extra);
        let (code, out, err) = run(&a, None);
        assert_eq!(code, 0, "{err}");
        out
    };
    let closed = dot(&[]);
    assert!(closed.contains("filter.toml:f"), "{closed}");
    assert!(!closed.contains("C1"), "{closed}");
    let open = dot(&["--expand", "f"]);
    assert!(
        open.contains("0:f.J0") && open.contains("rc:f.rc"),
        "{open}"
    );
    assert!(!open.contains("C1"), "{open}");
    let deep = dot(&["--expand", "f", "--expand", "f.rc"]);
    assert!(
        deep.contains("C:f.rc.C1") && deep.contains("1:f.rc.J"),
        "{deep}"
    );
    let (code, _, err) = run(
        &["diagram", TOP, "--level", "components", "--expand", "g"],
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--expand 'g'"), "{err}");
}
