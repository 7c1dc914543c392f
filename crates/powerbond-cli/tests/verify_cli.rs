//! The convergence check's front-ends (issue #14, section 3): `simulate --verify[=METHOD]`
//! with `--verify-threshold`, `[simulation] verify` in experiment files, `sweep --verify`.
//! The cavitating servo with the old cavitation floor (`cyl.s_min = 1e-3 Pa`, an
//! ill-conditioned chamber law whose result moved by 11 % with the tolerance, issue #14 1c)
//! must be flagged; an RC discharge (error far below 1e-3 of its range at rtol 1e-6) must
//! not.

mod common;
use common::*;

fn servo() -> String {
    p(&root().join("tests/validation/cavitating_servo/servo.toml")).to_string()
}

fn rc() -> String {
    p(&root().join("examples/verification/rc_discharge.toml")).to_string()
}

/// The largest relative difference a `verify.NAME` warning line reports ("changes by X of
/// its range").
fn reported(stderr: &str, name: &str) -> Option<f64> {
    let line = stderr
        .lines()
        .find(|l| l.starts_with(&format!("warning: verify.{name}:")))?;
    let rest = line.split("changes by ").nth(1)?;
    rest.split_whitespace().next()?.parse().ok()
}

#[test]
fn simulate_verify_flags_the_servo_with_the_old_floor() {
    let out = temp_path("servo.csv");
    let o = run(&[
        "simulate",
        &servo(),
        "--set",
        "cyl.s_min=1e-3 Pa",
        "--solver",
        "bdf",
        "--rtol",
        "1e-6",
        "--verify",
        "-o",
        p(&out),
        "--quiet",
    ]);
    assert_code(&o, 0, "simulate --verify");
    let e = stderr(&o);
    let rel = reported(&e, "p_A").unwrap_or_else(|| panic!("p_A not flagged:\n{e}"));
    // The reference run (rtol 1e-7) moves p_A by several percent of its range.
    assert!(rel > 1e-2, "{rel}\n{e}");
    assert!(e.contains("not converged") && e.contains("at t = "), "{e}");
    // The result is still written, whole.
    let (names, _, rows) = result_csv(&out);
    assert!(names.iter().any(|n| n == "p_A"));
    assert_eq!(rows.len(), 3001);
    // With a second method as the reference, and a threshold too large to flag anything.
    let o = run(&[
        "simulate",
        &servo(),
        "--set",
        "cyl.s_min=1e-3 Pa",
        "--solver",
        "bdf",
        "--verify=esdirk34",
        "-o",
        p(&out),
    ]);
    assert_code(&o, 0, "simulate --verify=esdirk34");
    assert!(reported(&stderr(&o), "p_A").is_some(), "{}", stderr(&o));
    assert!(stderr(&o).contains("against esdirk"), "{}", stderr(&o));
    let o = run(&[
        "simulate",
        &servo(),
        "--set",
        "cyl.s_min=1e-3 Pa",
        "--solver",
        "bdf",
        "--verify",
        "--verify-threshold",
        "10",
        "-o",
        p(&out),
    ]);
    assert_code(&o, 0, "simulate --verify --verify-threshold 10");
    assert!(!stderr(&o).contains("warning: verify."), "{}", stderr(&o));
    let _ = std::fs::remove_file(&out);
}

#[test]
fn simulate_verify_is_quiet_on_rc_and_prints_the_figures() {
    let out = temp_path("rc.csv");
    for flag in ["--verify", "--verify=bdf", "--verify=esdirk34"] {
        let o = run(&["simulate", &rc(), flag, "-o", p(&out)]);
        assert_code(&o, 0, flag);
        let e = stderr(&o);
        assert!(!e.contains("warning: verify"), "{flag}: {e}");
        // one line per output with its relative difference
        let v = e
            .lines()
            .find(|l| l.trim_start().starts_with("v "))
            .unwrap_or_else(|| panic!("{flag}: no line for v:\n{e}"));
        let rel: f64 = v.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(rel < 1e-4, "{flag}: {v}");
    }
    let _ = std::fs::remove_file(&out);
}

#[test]
fn bad_verify_arguments_are_bad_input() {
    let out = temp_path("bad.csv");
    let model = rc();
    for args in [
        vec!["--verify=auto"],
        vec!["--verify=nonsense"],
        vec!["--verify", "--verify-threshold", "0"],
        vec!["--verify", "--verify-threshold", "-1"],
        vec!["--verify", "--verify-threshold", "nan"],
        vec!["--verify-threshold", "0.1"],
    ] {
        let mut a = vec!["simulate", model.as_str(), "-o", p(&out)];
        a.extend(args.iter());
        let o = run(&a);
        assert_code(&o, 2, &format!("{args:?}"));
        assert!(stderr(&o).contains("verify"), "{args:?}: {}", stderr(&o));
    }
}

fn experiment(dir: &std::path::Path, name: &str, model: &str, extra: &str) -> std::path::PathBuf {
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(
        &f,
        format!(
            "[experiment]\nname = \"{name}\"\nmodel = \"{model}\"\n{extra}\n[[acceptance]]\nmetric = \"completed\"\nmin = 1\n"
        ),
    )
    .unwrap();
    f
}

#[test]
fn experiments_with_verify_warn_in_the_summary_and_warnings_csv() {
    let dir = temp_dir("verify-exp");
    let servo_ex = experiment(
        &dir,
        "servo",
        &servo(),
        "[set]\n\"cyl.s_min\" = \"1e-3 Pa\"\n[simulation]\nsolver = \"bdf\"\nrtol = 1e-6\nverify = true\n",
    );
    let rc_ex = experiment(
        &dir,
        "rc",
        &rc(),
        "[simulation]\nverify = \"esdirk34\"\nverify_threshold = 1e-4\n",
    );
    let out = dir.join("out");
    let o = run(&["run", p(&servo_ex), "-o", p(&out), "--no-plots"]);
    assert_code(&o, 0, "run servo");
    assert!(stdout(&o).contains("verify.p_A"), "{}", stdout(&o));
    let w = std::fs::read_to_string(out.join("warnings.csv")).unwrap();
    let row = w
        .lines()
        .find(|l| l.starts_with("servo,verify.p_A,"))
        .unwrap_or_else(|| panic!("no verify.p_A row:\n{w}"));
    let extreme: f64 = row.split(',').nth(6).unwrap().parse().unwrap();
    assert!(extreme > 1e-2, "{row}");

    let out2 = dir.join("out2");
    let o = run(&["run", p(&rc_ex), "-o", p(&out2), "--no-plots"]);
    assert_code(&o, 0, "run rc");
    let w = std::fs::read_to_string(out2.join("warnings.csv")).unwrap();
    assert!(!w.contains("verify"), "{w}");

    // Bad settings name the place.
    for (extra, needle) in [
        ("[simulation]\nverify = 3\n", "verify"),
        ("[simulation]\nverify = \"auto\"\n", "auto"),
        ("[simulation]\nverify_threshold = 0.1\n", "verify_threshold"),
        (
            "[simulation]\nverify = true\nverify_threshold = 0\n",
            "verify_threshold",
        ),
    ] {
        let f = experiment(&dir, "bad", &rc(), extra);
        let o = run(&["run", p(&f), "-o", p(&dir.join("bad-out")), "--no-plots"]);
        assert_code(&o, 2, extra);
        let e = stderr(&o);
        assert!(
            e.contains("bad.toml:") && e.contains(needle),
            "{extra}: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_verify_adds_a_column() {
    let dir = temp_dir("verify-sweep");
    let ex = experiment(
        &dir,
        "servo",
        &servo(),
        "[simulation]\nsolver = \"bdf\"\nrtol = 1e-6\n",
    );
    let out = dir.join("out");
    let o = run(&[
        "sweep",
        p(&ex),
        "--vary",
        "cyl.s_min=1e-3,1",
        "--verify",
        "-o",
        p(&out),
        "--no-plots",
        "--quiet",
    ]);
    assert_code(&o, 0, "sweep --verify");
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let t = powerbond::sweep::Table::parse(&table, "sweep.csv".as_ref()).unwrap();
    assert!(t.metrics().contains(&"verify".to_string()), "{table}");
    let v = t.column("verify");
    assert_eq!(v.len(), 2, "{table}");
    // the old floor is flagged, the 1 Pa floor (all solvers within 0.5 %) is not
    assert!(v[0] > 1e-2, "{table}");
    assert!(v[1] < 1e-3, "{table}");
    let lines: Vec<&str> = table.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(
        lines[1].contains(",FAIL,") && lines[1].contains("verify.p_A"),
        "{table}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
