//! `powerbond shaker` from an empty folder: six CSVs, PNG and SVG plots, a summary.

use std::process::Command;

#[test]
fn shaker_writes_every_scenario_and_a_passing_summary() {
    let dir = std::env::temp_dir().join(format!("powerbond-shaker-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args(["shaker", "--out", "results"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let res = dir.join("results");
    for s in [
        "valve-bode",
        "valve-step",
        "step",
        "sine",
        "relief",
        "full-circuit",
    ] {
        for ext in ["csv", "png", "svg"] {
            let f = res.join(format!("{s}.{ext}"));
            let meta = std::fs::metadata(&f).unwrap_or_else(|_| panic!("{} missing", f.display()));
            assert!(meta.len() > 100, "{} is empty", f.display());
        }
        assert!(stdout.contains(s), "summary lists {s}");
    }
    let csv = std::fs::read_to_string(res.join("step.csv")).unwrap();
    assert!(
        csv.starts_with("time [s],r [m],x [m],v [m/s],p_A [Pa],p_B [Pa],x_v,u,"),
        "{}",
        &csv[..80.min(csv.len())]
    );
    let bode = std::fs::read_to_string(res.join("valve-bode.csv")).unwrap();
    assert!(bode.starts_with("frequency_hz,magnitude_db,phase_deg"));
    let summary = std::fs::read_to_string(res.join("summary.csv")).unwrap();
    assert!(summary.lines().count() > 10);
    assert!(!summary.contains("FAIL"), "{summary}");
    assert!(stdout.contains("0 failed"), "{stdout}");
    let png = std::fs::read(res.join("step.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shaker_quiet_and_no_plots() {
    let dir = std::env::temp_dir().join(format!("powerbond-shaker-q-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args(["shaker", "--quiet", "--no-plots", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(out.stdout.is_empty(), "quiet prints nothing");
    assert!(out.stderr.is_empty(), "quiet prints nothing");
    assert!(dir.join("step.csv").exists());
    assert!(!dir.join("step.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shaker_set_overrides_and_failing_bounds_exit_4() {
    // A weak controller cannot settle the step within 0.3 s.
    let dir = std::env::temp_dir().join(format!("powerbond-shaker-s-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args([
            "shaker",
            "--quiet",
            "--no-plots",
            "--set",
            "ctl.K_p=2 1/m",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert!(summary.contains("step,settling_time_2(x)"));
    assert!(summary.contains("FAIL"));
    let _ = std::fs::remove_dir_all(&dir);
    // an unknown parameter is bad input
    let out = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args([
            "shaker",
            "--quiet",
            "--no-plots",
            "--set",
            "nope=1",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ne!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown parameter 'nope'"));
    let _ = std::fs::remove_dir_all(&dir);
}
