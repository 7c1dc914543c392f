//! Physics guard rails through the real binary: warnings (not failures) for cavitation,
//! end stops, valve saturation and the energy balance, printed by `simulate`, and by
//! `run` after the summary table and in warnings.csv. Each warning is checked against
//! the CSV of the same run (the instant it names is the first at which the condition
//! holds in the data).

use std::path::Path;
use std::process::Output;

mod common;
use common::{root, run, temp_path};

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Header (names without units) and rows of a result CSV.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let (h, _, r) = common::result_csv(path);
    (h, r)
}

/// The rows of warnings.csv: (scenario, warning, first_t, count).
fn warnings_csv(dir: &Path) -> Vec<(String, String, f64, usize)> {
    let t = std::fs::read_to_string(dir.join("warnings.csv")).expect("warnings.csv");
    let mut l = t.lines();
    assert_eq!(
        l.next(),
        Some("scenario,warning,first_t,last_t,count,of,extreme,limit,message")
    );
    l.map(|x| {
        let f: Vec<&str> = x.splitn(9, ',').collect();
        (
            f[0].to_string(),
            f[1].to_string(),
            f[2].parse().expect("first_t"),
            f[4].parse().expect("count"),
        )
    })
    .collect()
}

fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {h:?}"))
}

/// First time and count of rows where `cond` holds.
fn first(rows: &[Vec<f64>], cond: impl Fn(&[f64]) -> bool) -> Option<(f64, usize)> {
    let hits: Vec<f64> = rows.iter().filter(|r| cond(r)).map(|r| r[0]).collect();
    hits.first().map(|t| (*t, hits.len()))
}

#[test]
fn relief_scenario_warns_of_cavitation_and_valve_saturation() {
    let out = temp_path("relief");
    let ex = root().join("examples/shaker/experiments/relief.toml");
    let o = run(&[
        "run",
        ex.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--no-plots",
    ]);
    let (so, se) = text(&o);
    // Warnings are not failures: the acceptance figures pass, exit 0.
    assert_eq!(o.status.code(), Some(0), "{so}\n{se}");
    let w = warnings_csv(&out);
    let (h, rows) = csv(&out.join("relief.csv"));
    // p_vap = -1e5 Pa (gauge): the warning holds within 1 kPa of it.
    let (ia, ib) = (col(&h, "p_A"), col(&h, "p_B"));
    let data_a = first(&rows, |r| r[ia] < -1e5 + 1e3);
    let data_b = first(&rows, |r| r[ib] < -1e5 + 1e3);
    let find = |name: &str| w.iter().find(|x| x.1 == name).cloned();
    let cav = [("cyl.cavitation_A", data_a), ("cyl.cavitation_B", data_b)];
    assert!(
        cav.iter().any(|(_, d)| d.is_some()),
        "the relief scenario pulls a chamber to p_vap: {w:?}"
    );
    for (name, data) in cav {
        match (find(name), data) {
            (Some(x), Some((t, n))) => {
                assert_eq!(x.0, "relief");
                assert!(
                    (x.2 - t).abs() < 1e-12,
                    "{name}: first at {} vs data {t}",
                    x.2
                );
                assert_eq!(x.3, n, "{name}: count");
                assert!(so.contains(&format!("warning: relief: {name}:")), "{so}");
            }
            (None, None) => {}
            (w, d) => panic!("{name}: warning {w:?} but data {d:?}"),
        }
    }
    // u = 1 (the rated command) for 0.1 s: the underdamped spool overshoots past its
    // travel limit |x_v| = 1 (zeta 0.48 gives 18 % overshoot), so the valve saturates.
    let ix = col(&h, "x_v");
    let data = first(&rows, |r| r[ix].abs() > 1.001).expect("x_v overshoots 1");
    let sat = find("valve.spool_limit").expect("spool limit warning");
    assert!(
        (sat.2 - data.0).abs() < 1e-12 && sat.3 == data.1,
        "{sat:?} vs {data:?}"
    );
    // The command is exactly the rating, never beyond it.
    assert!(find("valve.command_limit").is_none(), "{w:?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn step_scenario_warns_only_of_the_spool_overshoot() {
    // The closed-loop 5 cm step: the pressures stay far above p_vap and the piston within
    // its stroke, the command within its rating (|u| <= 1), but the large initial error
    // drives the command near 1 and the underdamped spool (zeta 0.48) overshoots past its
    // travel limit for a few tens of ms: exactly one warning, valve.spool_limit, at the
    // instants where |x_v| > 1 in the CSV.
    let out = temp_path("step");
    let ex = root().join("examples/shaker/experiments/step.toml");
    let o = run(&[
        "run",
        ex.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--no-plots",
    ]);
    let (so, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{so}\n{se}");
    let w = warnings_csv(&out);
    let (h, rows) = csv(&out.join("step.csv"));
    let (ia, ib, ix) = (col(&h, "p_A"), col(&h, "p_B"), col(&h, "x"));
    let (iv, iu) = (col(&h, "x_v"), col(&h, "u"));
    for r in &rows {
        assert!(r[ia] > -0.99e5 && r[ib] > -0.99e5, "{r:?}");
        assert!(r[ix] > 0.0 && r[ix] < 0.29, "{r:?}");
        assert!(r[iu].abs() <= 1.0, "{r:?}");
    }
    match first(&rows, |r| r[iv].abs() > 1.001) {
        Some((t, n)) => {
            assert_eq!(w.len(), 1, "{w:?}");
            assert_eq!(w[0].1, "valve.spool_limit");
            assert!(
                (w[0].2 - t).abs() < 1e-12 && w[0].3 == n,
                "{w:?} vs {t}, {n}"
            );
            assert!(so.contains("1 warning(s) (not failures)"), "{so}");
        }
        None => assert!(w.is_empty(), "{w:?}"),
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn valve_command_beyond_its_rating_warns() {
    let m = root().join("examples/shaker/models/valve_rig.toml");
    let f = temp_path("valve.csv");
    let o = run(&[
        "simulate",
        m.to_str().expect("utf-8"),
        "--set",
        "u_step=1.5",
        "--t-end",
        "0.05",
        "--dt-out",
        "0.001",
        "--out",
        f.to_str().expect("utf-8"),
    ]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{se}");
    // u = 1.5 from t = 0 on: at every output instant.
    assert!(
        se.contains("warning: valve.command_limit: the command is beyond the rated current (|u| > 1) (from t = 0 s to t = 0.05 s, 51 of 51 output instants; extreme 1.5"),
        "{se}"
    );
    let _ = std::fs::remove_file(&f);
}

#[test]
fn cylinder_driven_into_its_end_stop_warns() {
    // Open loop, valve fully open for the whole run: the piston extends at full speed
    // from x = 0.15 m to the rod-end stop (stroke 0.29 m).
    let m = root().join("examples/shaker/models/simplified.toml");
    let f = temp_path("stop.csv");
    let o = run(&[
        "simulate",
        m.to_str().expect("utf-8"),
        "--set",
        "open_loop=1",
        "--set",
        "u_ol1=1",
        "--set",
        "t_ol1=10 s",
        "--set",
        "t_ol2=10 s",
        "--t-end",
        "1",
        "--out",
        f.to_str().expect("utf-8"),
    ]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{se}");
    let (h, rows) = csv(&f);
    let ix = col(&h, "x");
    let (t, n) = first(&rows, |r| r[ix] > 0.29 + 1e-12).expect("the piston reaches the stop");
    let line = se
        .lines()
        .find(|l| l.starts_with("warning: cyl.end_stop_rod:"))
        .unwrap_or_else(|| panic!("no end-stop warning: {se}"));
    assert!(line.contains(&format!("from t = {t} s")), "{line} vs {t}");
    assert!(
        line.contains(&format!(", {n} of {} output instants", rows.len())),
        "{line}"
    );
    assert!(!se.contains("end_stop_cap"), "{se}");
    let _ = std::fs::remove_file(&f);
}

#[test]
fn energy_balance_residual_beyond_tolerance_warns() {
    // The undamped mass-spring (b = 0, no force) with RK4 at h = 0.2 s against a period
    // of 0.63 s: RK4 damps it numerically, the stored energy falls while nothing is
    // dissipated, so the residual E_stored - E_stored(0) - E_in + E_diss grows.
    let m = root().join("examples/verification/mass_spring_damper.toml");
    let f = temp_path("energy.csv");
    let args = |solver: &'static str| {
        vec![
            "simulate".to_string(),
            m.display().to_string(),
            "--energy".into(),
            "--set".into(),
            "b=0".into(),
            "--set".into(),
            "F=0".into(),
            "--set".into(),
            "x0=0.1 m".into(),
            "--solver".into(),
            solver.into(),
            "--dt-out".into(),
            "0.2".into(),
            "--out".into(),
            f.display().to_string(),
        ]
    };
    let a = args("rk4:0.2");
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{se}");
    assert!(se.contains("warning: energy_balance:"), "{se}");
    let (h, rows) = csv(&f);
    let (ie, ir) = (col(&h, "E_stored"), col(&h, "E_residual"));
    let e0 = rows[0][ie];
    assert!(
        (e0 - 0.5 * 200.0 * 0.01).abs() < 1e-12,
        "E_stored(0) = k x0^2 / 2"
    );
    let last = rows.last().expect("rows");
    assert!(
        last[ie] < 0.5 * e0,
        "RK4 at h = 0.2 s loses energy: {last:?}"
    );
    assert!(
        (last[ir] - (last[ie] - e0)).abs() < 1e-9,
        "residual = E - E0 here"
    );
    // With the default solver and tolerances the balance closes: no warning.
    let a = args("auto");
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{se}");
    assert!(!se.contains("warning"), "{se}");
    let _ = std::fs::remove_file(&f);
}

#[test]
fn experiment_with_energy_checks_the_balance_in_the_run_summary() {
    // The same undamped mass-spring as above, as an experiment with `energy = true`:
    // RK4 at h = 0.2 s must put an energy_balance warning into the run summary and
    // warnings.csv (its first instant where the residual is beyond the tolerance taken
    // from the CSV's own columns); the default solver must not.
    let dir = temp_path("energy-exp");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let model = root().join("examples/verification/mass_spring_damper.toml");
    let write = |solver: &str| {
        let text = format!(
            "[experiment]\nname = \"msd-energy\"\nmodel = {:?}\nkind = \"time\"\n\n\
             [set]\nb = \"0\"\nF = \"0\"\nx0 = \"0.1 m\"\n\n\
             [simulation]\nt_end = 10.0\ndt_out = 0.2\nsolver = \"{solver}\"\nenergy = true\n",
            model.display().to_string()
        );
        let f = dir.join("msd-energy.toml");
        std::fs::write(&f, text).expect("write experiment");
        f
    };
    let out = dir.join("out");
    let f = write("rk4:0.2");
    let o = run(&[
        "run",
        f.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--no-plots",
    ]);
    let (so, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{so}\n{se}");
    assert!(so.contains("warning: msd-energy: energy_balance:"), "{so}");
    let w = warnings_csv(&out);
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(
        (w[0].0.as_str(), w[0].1.as_str()),
        ("msd-energy", "energy_balance")
    );
    let (h, rows) = csv(&out.join("msd-energy.csv"));
    let (ie, ir) = (col(&h, "E_stored"), col(&h, "E_residual"));
    // The stored energy falls (RK4 damps numerically) while nothing is dissipated.
    let e0 = rows[0][ie];
    assert!(
        (e0 - 0.5 * 200.0 * 0.01).abs() < 1e-12,
        "E_stored(0) = k x0^2 / 2"
    );
    assert!(rows.last().expect("rows")[ie] < 0.5 * e0);
    // The first flagged instant: |residual| > max(1000 rtol, 1e-6) = 1e-6 (the model's
    // rtol is 1e-10) times the largest energy so far; here that is E_stored(0).
    let tol = 1e-6 * e0 + 1e-12;
    let data_first = rows
        .iter()
        .find(|r| r[ir].abs() > tol)
        .map(|r| r[0])
        .expect("residual beyond the tolerance");
    assert!((w[0].2 - data_first).abs() < 1e-12, "{w:?} vs {data_first}");
    // Default solver: the balance closes, no warning.
    let _ = std::fs::remove_dir_all(&out);
    let f = write("auto");
    let o = run(&[
        "run",
        f.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--no-plots",
    ]);
    let (so, se) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{so}\n{se}");
    assert!(!so.contains("warning"), "{so}");
    let _ = std::fs::remove_dir_all(&dir);
}
