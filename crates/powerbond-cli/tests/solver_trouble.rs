//! Solver trouble through the real binary: each run ends with exit code 3, a message
//! naming the time and the reason, and the CSV rows computed up to the failure, which are
//! checked against the closed-form solution. (The finite-time blow-up x' = x^2 with the
//! default solver, a step-size floor, is tests/cli.rs `blow_up_exits_3_and_keeps_rows`.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{stderr, temp_path};

/// Write `model` to a temp file and run `simulate` on it with `extra` options; the
/// output and the CSV path.
fn simulate(model: &str, extra: &[&str]) -> (Output, PathBuf) {
    let f = temp_path("model.toml");
    std::fs::write(&f, model).expect("write model");
    let csv = temp_path("out.csv");
    let mut args = vec![
        "simulate".to_string(),
        f.display().to_string(),
        "--out".into(),
        csv.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args(&args)
        .output()
        .expect("run powerbond");
    let _ = std::fs::remove_file(&f);
    (o, csv)
}

/// Exit code 3, no panic, and the time of the failure from "at t = T s".
fn failed_at(o: &Output, what: &str) -> f64 {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(3), "{what}: {e}");
    assert!(!e.contains("panicked"), "{what}: {e}");
    assert!(e.contains("failed"), "{what}: {e}");
    assert!(e.contains("the output up to t = "), "{what}: {e}");
    e.split("at t = ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.trim_end_matches([';', ',']).parse::<f64>().ok())
        .unwrap_or_else(|| panic!("{what}: no 'at t = ...' in: {e}"))
}

/// The rows of a CSV (time first).
fn rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let _ = std::fs::remove_file(path);
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse::<f64>().expect("number"))
                .collect()
        })
        .collect()
}

#[test]
fn unstable_linear_model_overflows_and_keeps_rows() {
    // x' = 50 x, x(0) = 1: x = exp(50 t) overflows f64 (1.8e308) at t = ln(1.8e308)/50
    // = 14.2 s.
    let m = r#"
[model]
name = "unstable"
[signals]
x = { type = "integrator", input = "50 * x", x0 = 1 }
[outputs]
x = "x"
[simulation]
t_end = 100.0
dt_out = 0.5
"#;
    let (o, csv) = simulate(m, &[]);
    let t = failed_at(&o, "unstable");
    let e = stderr(&o);
    let overflow = (f64::MAX.ln()) / 50.0;
    assert!(
        t > overflow - 1.0 && t <= overflow + 1e-6,
        "failure at t = {t}, overflow at {overflow}: {e}"
    );
    assert!(
        e.contains("non-finite") || e.contains("too small") || e.contains("failed to converge"),
        "the reason: {e}"
    );
    let r = rows(&csv);
    assert!(!r.is_empty());
    let last = r.last().expect("rows")[0];
    assert!(last <= t + 1e-9, "rows past the failure: {last} > {t}");
    assert!(last >= overflow - 1.5, "rows stop early at {last}");
    // ln x = 50 t to 1e-2 (the relative error grows with the 675 e-foldings).
    for row in &r {
        assert!(
            (row[1].ln() - 50.0 * row[0]).abs() < 1e-2,
            "x({}) = {} vs exp(50 t)",
            row[0],
            row[1]
        );
    }
}

#[test]
fn discontinuity_every_step_stops_the_run_near_its_start() {
    // x' = -sign(x), x(0) = 0.5: x = 0.5 - t until t = 0.5, then the right-hand side
    // switches at every step (a sliding mode the ODE cannot follow): the events come in
    // a burst (chattering) or the steps shrink until the step budget is spent.
    let m = r#"
[model]
name = "relay"
[signals]
x = { type = "integrator", input = "if(x > 0, -1, 1)", x0 = 0.5 }
[outputs]
x = "x"
[simulation]
t_end = 2.0
dt_out = 0.01
"#;
    let (o, csv) = simulate(m, &["--max-steps", "100000"]);
    let t = failed_at(&o, "relay");
    let e = stderr(&o);
    assert!(
        e.contains("chatters") || e.contains("maximum number of steps (100000)"),
        "the reason: {e}"
    );
    assert!((0.5..0.7).contains(&t), "stuck after t = 0.5, got {t}: {e}");
    let r = rows(&csv);
    let before: Vec<&Vec<f64>> = r.iter().filter(|x| x[0] < 0.5 - 1e-9).collect();
    assert_eq!(before.len(), 50, "rows t = 0 .. 0.49");
    for row in before {
        assert!((row[1] - (0.5 - row[0])).abs() < 1e-6, "{row:?}");
    }
    // After t = 0.5 the state slides along x = 0.
    for row in r.iter().filter(|x| x[0] >= 0.5) {
        assert!(row[0] <= t + 1e-12 && row[1].abs() < 1e-3, "{row:?}");
    }
}

#[test]
fn stiff_model_on_the_explicit_solver_hits_max_steps() {
    // x' = -1e6 (x - cos t): stiff (eigenvalue -1e6); the explicit solver is held to
    // |h| < 2.8e-6 by stability, so 2000 steps reach only t ~ 5e-3 s. x follows cos t.
    let m = r#"
[model]
name = "stiff"
[signals]
x = { type = "integrator", input = "-1e6 * (x - cos(t / 1[s]))", x0 = 1 }
[outputs]
x = "x"
[simulation]
t_end = 10.0
dt_out = 0.0005
"#;
    let (o, csv) = simulate(m, &["--solver", "explicit", "--max-steps", "2000"]);
    let t = failed_at(&o, "stiff explicit");
    let e = stderr(&o);
    assert!(
        e.contains("maximum number of steps (2000)"),
        "the reason: {e}"
    );
    // Stability bound of Tsit5 along the negative axis is about 3.5 / 1e6 per step.
    assert!(t > 0.0 && t < 2000.0 * 4e-6, "t = {t}: {e}");
    let r = rows(&csv);
    assert!(!r.is_empty());
    for row in &r {
        assert!(row[0] <= t + 1e-12);
        assert!((row[1] - row[0].cos()).abs() < 1e-5, "{row:?}");
    }
    // The same model with the default (implicit) solver runs to the end.
    let (o, csv) = simulate(m, &["--t-end", "1", "--dt-out", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = rows(&csv);
    assert_eq!(r.len(), 11);
    for row in &r {
        assert!((row[1] - row[0].cos()).abs() < 1e-5, "{row:?}");
    }
}

#[test]
fn blow_up_on_the_explicit_solver_reaches_its_step_floor() {
    // x' = x^2, x(0) = 1: x = 1 / (1 - t). The explicit solver's step shrinks towards the
    // singularity at t = 1 until it is below the time resolution (or x overflows).
    let m = r#"
[model]
name = "blowup"
[signals]
x = { type = "integrator", input = "x * x", x0 = 1 }
[outputs]
x = "x"
[simulation]
t_end = 2.0
dt_out = 0.01
"#;
    let (o, csv) = simulate(m, &["--solver", "explicit"]);
    let t = failed_at(&o, "blowup explicit");
    let e = stderr(&o);
    assert!(
        e.contains("too small") || e.contains("non-finite"),
        "the reason: {e}"
    );
    assert!((t - 1.0).abs() < 0.01, "t = {t}: {e}");
    let r = rows(&csv);
    let before: Vec<&Vec<f64>> = r.iter().filter(|x| x[0] < 1.0 - 1e-9).collect();
    assert_eq!(before.len(), 100);
    for row in before {
        let exact = 1.0 / (1.0 - row[0]);
        assert!((row[1] - exact).abs() < 1e-3 * exact, "{row:?}");
    }
}

#[test]
fn wall_clock_limit_stops_a_run_that_would_not_end() {
    // The stiff model on the explicit solver to t = 1000 s needs ~3e8 steps: it cannot
    // end within 0.3 s; the limit stops it and keeps the rows so far.
    let m = r#"
[model]
name = "stiff"
[signals]
x = { type = "integrator", input = "-1e6 * (x - cos(t / 1[s]))", x0 = 1 }
[outputs]
x = "x"
[simulation]
t_end = 1000.0
dt_out = 0.0001
"#;
    let (o, csv) = simulate(
        m,
        &[
            "--solver",
            "explicit",
            "--max-steps",
            "4000000000",
            "--wall-clock-limit",
            "0.3",
        ],
    );
    let t = failed_at(&o, "wall clock");
    let e = stderr(&o);
    assert!(e.contains("wall-clock limit of 300ms exceeded"), "{e}");
    assert!(t < 1000.0);
    let r = rows(&csv);
    for row in &r {
        assert!(row[0] <= t + 1e-12);
        assert!((row[1] - row[0].cos()).abs() < 1e-5, "{row:?}");
    }
}

#[test]
fn bad_limits_are_usage_errors() {
    let m =
        "[model]\nname = \"x\"\n[signals]\nx = { type = \"integrator\", input = \"-x\", x0 = 1 }\n";
    for (opt, val, want) in [
        ("--max-steps", "0", "--max-steps 0"),
        ("--wall-clock-limit", "0", "--wall-clock-limit 0"),
        ("--wall-clock-limit", "-1", "--wall-clock-limit -1"),
    ] {
        let (o, _) = simulate(m, &[&format!("{opt}={val}")]);
        assert_eq!(o.status.code(), Some(2), "{opt} {val}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{}", stderr(&o));
    }
}
