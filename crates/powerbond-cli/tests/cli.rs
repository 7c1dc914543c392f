//! Tests of the `powerbond` command-line tool: the real binary run on the examples and on
//! bad input (tests/fixtures and the corpus tests/bad-input), checking exit codes (0 ok, 2 bad input, 3 solver failure),
//! messages and the CSV it writes.

use std::path::{Path, PathBuf};

mod common;
use common::{assert_code, p, root, run, stderr, stdout, temp_path};

fn example(name: &str) -> PathBuf {
    root().join("examples").join(name)
}

/// A test model: tests/fixtures, or the bad-input corpus tests/bad-input/models at the
/// repository root.
fn fixture(name: &str) -> PathBuf {
    let local = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name);
    if local.exists() {
        local
    } else {
        root().join("tests/bad-input/models").join(name)
    }
}

fn all_examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples/verification"))
        .expect("examples directory")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    assert!(
        v.len() >= 9,
        "expected the verification examples, found {v:?}"
    );
    v
}

/// A parsed CSV: header and rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_csv(path: &Path) -> Csv {
    let (header, _, rows) = common::result_csv(path);
    Csv { header, rows }
}

/// The keys of `[outputs]` and the `t_start`, `t_end`, `dt_out` of a model file (the
/// simple layout of the examples: one `key = value` per line).
struct Meta {
    outputs: Vec<String>,
    t_start: f64,
    t_end: f64,
    dt_out: f64,
}

fn meta(path: &Path) -> Meta {
    let text = std::fs::read_to_string(path).expect("model file");
    let mut section = String::new();
    let mut m = Meta {
        outputs: Vec::new(),
        t_start: 0.0,
        t_end: 1.0,
        dt_out: 0.01,
    };
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.starts_with('[') {
            section = line.trim_matches(['[', ']']).to_string();
            continue;
        }
        let Some((k, v)) = line.split_once('=') else {
            continue;
        };
        let (k, v) = (k.trim(), v.trim());
        match section.as_str() {
            "outputs" => m.outputs.push(k.to_string()),
            "simulation" => {
                let x = v.parse::<f64>();
                match (k, x) {
                    ("t_start", Ok(x)) => m.t_start = x,
                    ("t_end", Ok(x)) => m.t_end = x,
                    ("dt_out", Ok(x)) => m.dt_out = x,
                    _ => {}
                }
            }
            _ => {}
        }
    }
    m
}

fn expected_rows(t_start: f64, t_end: f64, dt_out: f64) -> usize {
    ((t_end - t_start) / dt_out).round() as usize + 1
}

// ---------------------------------------------------------------------------------------
// The examples

#[test]
fn every_example_passes_check_causality_equations() {
    for ex in all_examples() {
        let f = p(&ex);
        for args in [
            vec!["check", f],
            vec!["causality", f],
            vec!["causality", "--steps", f],
            vec!["equations", f],
            vec!["equations", "--latex", f],
        ] {
            let o = run(&args);
            assert_code(&o, 0, &args.join(" "));
            assert!(!stdout(&o).is_empty(), "{}: no output", args.join(" "));
        }
        let o = run(&["check", f]);
        assert!(stdout(&o).contains(": OK"), "{f}: {}", stdout(&o));
        let o = run(&["equations", f]);
        assert!(stdout(&o).contains("/dt = "), "{f}: {}", stdout(&o));
        let o = run(&["equations", "--latex", f]);
        assert!(stdout(&o).contains("\\frac{d"), "{f}: {}", stdout(&o));
    }
}

#[test]
fn every_example_simulates() {
    for ex in all_examples() {
        let out = temp_path("example.csv");
        let o = run(&["simulate", p(&ex), "--out", p(&out)]);
        assert_code(&o, 0, &format!("simulate {}", ex.display()));
        let m = meta(&ex);
        let csv = read_csv(&out);
        assert_eq!(csv.header[0], "time", "{}", ex.display());
        assert_eq!(csv.header[1..], m.outputs[..], "{}", ex.display());
        assert_eq!(
            csv.rows.len(),
            expected_rows(m.t_start, m.t_end, m.dt_out),
            "{}: row count",
            ex.display()
        );
        assert!((csv.rows[0][0] - m.t_start).abs() < 1e-12);
        let last = csv.rows.last().expect("rows")[0];
        assert!((last - m.t_end).abs() < 1e-9 * m.t_end.max(1.0), "{last}");
        assert!(
            csv.rows.iter().flatten().all(|x| x.is_finite()),
            "{}: non-finite value",
            ex.display()
        );
        let _ = std::fs::remove_file(&out);
    }
}

#[test]
fn simulate_to_stdout() {
    let o = run(&[
        "simulate",
        p(&example("verification/rc_discharge.toml")),
        "--t-end",
        "1",
        "--dt-out",
        "0.5",
    ]);
    assert_code(&o, 0, "simulate to stdout");
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    // units from the model: a charge, the capacitor's voltage, the resistor's current
    assert_eq!(lines[0], "time [s],q [C],v [V],i [A]");
    assert_eq!(lines.len(), 4, "{text}");
}

/// Run rc_discharge (q(t) = q0 exp(-t/(RC))) with extra arguments; its CSV.
fn rc(extra: &[&str]) -> Csv {
    let out = temp_path("rc.csv");
    let ex = example("verification/rc_discharge.toml");
    let mut args = vec!["simulate", p(&ex), "--out", p(&out)];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert_code(&o, 0, &args.join(" "));
    let csv = read_csv(&out);
    let _ = std::fs::remove_file(&out);
    csv
}

fn col(csv: &Csv, name: &str) -> usize {
    csv.header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", csv.header))
}

#[test]
fn simulate_t_end_and_dt_out() {
    let csv = rc(&["--t-end", "2", "--dt-out", "0.25"]);
    assert_eq!(csv.rows.len(), 9);
    let last = csv.rows.last().expect("rows");
    assert!((last[0] - 2.0).abs() < 1e-12);
    assert!((last[col(&csv, "q")] - (-2.0f64).exp()).abs() < 1e-6);
}

#[test]
fn simulate_set_parameters() {
    // R = 2: q(1) = exp(-1/2); with a unit: R = 2 kOhm -> q(1) = exp(-1/2000).
    let csv = rc(&["--t-end", "1", "--dt-out", "0.5", "--set", "R=2"]);
    let q = col(&csv, "q");
    assert!((csv.rows[2][q] - (-0.5f64).exp()).abs() < 1e-6);
    let csv = rc(&["--t-end", "1", "--dt-out", "0.5", "--set", "R=2 kOhm"]);
    assert!((csv.rows[2][q] - (-0.0005f64).exp()).abs() < 1e-8);
    // Two overrides: R = 2, C = 0.5 -> RC = 1.
    let csv = rc(&[
        "--t-end", "1", "--dt-out", "0.5", "--set", "R=2", "--set", "C=0.5",
    ]);
    assert!((csv.rows[2][q] - (-1.0f64).exp()).abs() < 1e-6);
    // The initial value follows a parameter: q0 = 3.
    let csv = rc(&["--t-end", "1", "--dt-out", "0.5", "--set", "q0=3 C"]);
    assert!((csv.rows[0][q] - 3.0).abs() < 1e-12);
}

#[test]
fn simulate_solvers() {
    for s in [
        "auto",
        "bdf",
        "esdirk",
        "tr-bdf2",
        "explicit",
        "rk45",
        "rk4:1e-4",
        "fixed-rosenbrock:1e-4",
    ] {
        let csv = rc(&["--t-end", "1", "--dt-out", "0.5", "--solver", s]);
        let q = csv.rows[2][col(&csv, "q")];
        let tol = if s.starts_with("fixed") { 1e-3 } else { 1e-6 };
        assert!((q - (-1.0f64).exp()).abs() < tol, "solver {s}: q(1) = {q}");
    }
}

#[test]
fn simulate_tolerances() {
    let loose = rc(&[
        "--t-end", "1", "--dt-out", "0.5", "--rtol", "1e-3", "--atol", "1e-3",
    ]);
    let tight = rc(&[
        "--t-end", "1", "--dt-out", "0.5", "--rtol", "1e-11", "--atol", "1e-13",
    ]);
    let exact = (-1.0f64).exp();
    let q = col(&loose, "q");
    let e_loose = (loose.rows[2][q] - exact).abs();
    let e_tight = (tight.rows[2][q] - exact).abs();
    assert!(e_loose < 1e-2, "{e_loose}");
    assert!(e_tight < 1e-9, "{e_tight}");
    // nominal: atol = rtol * C * 1 V on the charge (C = 1 F)
    let nominal = rc(&[
        "--t-end", "1", "--dt-out", "0.5", "--rtol", "1e-9", "--atol", "nominal",
    ]);
    let e_nominal = (nominal.rows[2][q] - exact).abs();
    assert!(e_nominal < 1e-7, "{e_nominal}");
}

#[test]
fn simulate_energy_columns() {
    let csv = rc(&["--t-end", "1", "--dt-out", "0.5", "--energy"]);
    let names = ["E_stored", "P_in", "P_diss", "E_in", "E_diss", "E_residual"];
    assert_eq!(csv.header[..4], ["time", "q", "v", "i"]);
    assert_eq!(csv.header[4..], names);
    // C = 1: E_stored = q^2 / 2; all energy goes to the resistor.
    for r in &csv.rows {
        let q = r[col(&csv, "q")];
        assert!((r[col(&csv, "E_stored")] - q * q / 2.0).abs() < 1e-8);
        assert!(r[col(&csv, "E_residual")].abs() < 1e-6);
    }
    let last = csv.rows.last().expect("rows");
    assert!((last[col(&csv, "E_diss")] - (0.5 - (-2.0f64).exp() / 2.0)).abs() < 1e-6);
}

#[test]
fn set_unknown_parameter_exits_2() {
    let o = run(&[
        "simulate",
        p(&example("verification/rc_discharge.toml")),
        "--set",
        "Rx=2",
    ]);
    assert_code(&o, 2, "--set Rx=2");
    let e = stderr(&o);
    assert!(e.contains("unknown parameter 'Rx'"), "{e}");
    assert!(e.contains("R, C, q0"), "{e}");
}

#[test]
fn set_malformed_exits_2() {
    let ex = example("verification/rc_discharge.toml");
    for bad in ["R", "R=abc", "R=1 barr"] {
        let o = run(&["simulate", p(&ex), "--set", bad]);
        assert_code(&o, 2, &format!("--set {bad}"));
        assert!(stderr(&o).contains("--set"), "{}", stderr(&o));
    }
}

#[test]
fn bad_solver_exits_2_listing_valid_names() {
    let ex = example("verification/rc_discharge.toml");
    let o = run(&["simulate", p(&ex), "--solver", "magic"]);
    assert_code(&o, 2, "--solver magic");
    let e = stderr(&o);
    assert!(e.contains("unknown solver method 'magic'"), "{e}");
    for name in [
        "auto",
        "bdf",
        "esdirk",
        "tr-bdf2",
        "explicit",
        "rk4:",
        "fixed-rosenbrock:",
    ] {
        assert!(e.contains(name), "'{name}' not listed: {e}");
    }
    let o = run(&["simulate", p(&ex), "--solver", "rk4"]);
    assert_code(&o, 2, "--solver rk4 (no step)");
    assert!(stderr(&o).contains("needs a step size"), "{}", stderr(&o));
}

#[test]

fn bad_time_options_exit_2() {
    let ex = example("verification/rc_discharge.toml");
    for bad in [
        "--dt-out=0",
        "--dt-out=-1",
        "--t-end=-1",
        "--t-end=nan",
        "--rtol=-1",
        "--atol=0",
        "--atol=tight",
    ] {
        let o = run(&["simulate", p(&ex), bad]);
        assert_code(&o, 2, bad);
    }
}

#[test]

fn set_non_physical_value_exits_2() {
    let o = run(&[
        "simulate",
        p(&example("verification/rc_discharge.toml")),
        "--set",
        "C=0",
    ]);
    assert_code(&o, 2, "--set C=0");
    assert!(stderr(&o).contains("C"), "{}", stderr(&o));
}

#[test]

fn set_wrong_unit_exits_2() {
    let o = run(&[
        "simulate",
        p(&example("verification/rc_discharge.toml")),
        "--set",
        "R=1 bar",
    ]);
    assert_code(&o, 2, "--set R=1 bar");
}

// ---------------------------------------------------------------------------------------
// Exact text output

#[test]
fn causality_of_two_masses() {
    let o = run(&["causality", p(&example("verification/two_masses.toml"))]);
    assert_code(&o, 0, "causality two_masses");
    // Se sets the force on J; M1 takes it and sets the common velocity (integral
    // causality); M2 gets that velocity imposed (derivative causality: its effort m2 dv/dt
    // goes back to J); the damper gets the velocity and returns its force.
    let expected = "\
bond  power     causal stroke at (effort set by)
b1    Fin -> J  J (effort from Fin)
b2    J -> M1   M1 (effort from J)
b3    J -> M2   J (effort from M2)
b4    J -> D    J (effort from D)

integral causality: M1
derivative causality: M2
R with a free choice: none
loops: M2 [derivative causality, eliminated; unknowns M2.e]
";
    assert_eq!(stdout(&o), expected);
}

#[test]
fn equations_of_rc_discharge() {
    let o = run(&["equations", p(&example("verification/rc_discharge.toml"))]);
    assert_code(&o, 0, "equations rc_discharge");
    // dq/dt = -i = -e/R = -q/(C R); v = q/C; i = v/R.
    let expected = "\
d(C1.q)/dt = -C1.q / C / R

q = C1.q
v = C1.q / C
i = C1.q / C / R
";
    assert_eq!(stdout(&o), expected);
}

#[test]
fn check_summary_of_rc_discharge() {
    let o = run(&["check", p(&example("verification/rc_discharge.toml"))]);
    assert_code(&o, 0, "check rc_discharge");
    let expected = "\
model rc_discharge: OK
  3 elements, 2 bonds, 0 signal equations, 3 parameters
  1 states: C1.q
  outputs: q, v, i
";
    assert_eq!(stdout(&o), expected);
}

// ---------------------------------------------------------------------------------------
// Bad input: exit code 2, no panic, a message with the place

/// Every command on a bad fixture exits 2 without panicking; `check`'s message contains
/// every `want` (a place `name.toml:L:C:` is written as ":L:C:" and completed here).
fn bad(name: &str, want: &[&str]) {
    let f = fixture(name);
    for cmd in ["check", "causality", "equations", "simulate"] {
        let out = temp_path("bad.csv");
        let o = if cmd == "simulate" {
            run(&[cmd, p(&f), "--out", p(&out)])
        } else {
            run(&[cmd, p(&f)])
        };
        assert_code(&o, 2, &format!("{cmd} {name}"));
        let e = stderr(&o);
        assert!(e.starts_with("error: "), "{cmd} {name}: {e}");
        for w in want {
            let w = if w.starts_with(':') {
                format!("{name}{w}")
            } else {
                w.to_string()
            };
            assert!(e.contains(&w), "{cmd} {name}: '{w}' not in: {e}");
        }
        let _ = std::fs::remove_file(&out);
    }
}

#[test]
fn bad_malformed_toml() {
    bad("malformed.toml", &[":5:10:", "TOML syntax error"]);
}

#[test]
fn bad_empty_file() {
    bad("empty.toml", &[":1:1:", "the model file is empty"]);
}

#[test]
fn bad_binary_junk() {
    bad("binary.toml", &[":2:10:", "not UTF-8"]);
}

#[test]
fn bad_no_model_section() {
    bad("no_model.toml", &[":1:1:", "no [model] section"]);
}

#[test]
fn bad_unknown_element_type() {
    bad(
        "unknown_type.toml",
        &[
            ":5:16:",
            "unknown element type 'Capacitor' for 'C1'",
            "Se, Sf, C, I, R",
        ],
    );
}

#[test]
fn bad_unknown_field() {
    bad(
        "unknown_field.toml",
        &[":5:29:", "element 'C1' (C) has no field 'capacity'"],
    );
}

#[test]
fn bad_unknown_port_of_tf() {
    bad(
        "unknown_port_tf.toml",
        &[":11:7:", "'T1' has no port 'p3' (its ports are p1 and p2)"],
    );
}

#[test]
fn bad_unknown_port_of_c() {
    bad(
        "unknown_port_c.toml",
        &[":9:7:", "'C1' has no port 'x' (its only port is p)"],
    );
}

#[test]
fn bad_unknown_element_in_bond() {
    bad(
        "unknown_element_bond.toml",
        &[":9:13:", "bond 'C1 -> R2': unknown element 'R2'"],
    );
}

#[test]
fn bad_unknown_parameter_in_expression() {
    bad(
        "unknown_param.toml",
        &[":8:25:", "element 'C1', field 'C'", "unknown name 'Cap'"],
    );
}

#[test]
fn bad_missing_required_field() {
    bad(
        "missing_field.toml",
        &[
            ":5:1:",
            "element 'C1' (C) needs one of: C, effort, capacitance",
        ],
    );
}

#[test]
fn bad_unit_of_hydraulic_c() {
    bad(
        "unit_mismatch_c.toml",
        &[
            ":5:27:",
            "element 'Tank', field 'C': '1 bar' is pressure (Pa), expected hydraulic capacitance (m^3/Pa)",
        ],
    );
}

#[test]
fn bad_unit_of_electrical_se() {
    bad(
        "unit_mismatch_se.toml",
        &[
            ":5:31:",
            "element 'S', field 'effort': '3 m/s' is velocity (m/s), expected voltage (V)",
        ],
    );
}

#[test]
fn bad_unknown_unit() {
    bad(
        "unknown_unit.toml",
        &[":5:", "parameter 'P_S'", "unknown unit 'barr'"],
    );
}

#[test]
fn bad_dangling_element() {
    bad("dangling.toml", &[":7:1:", "element 'C1' is not connected"]);
}

#[test]
fn bad_bond_to_itself() {
    bad(
        "self_bond.toml",
        &[":10:7:", "bond 'J -> J' joins element 'J' to itself"],
    );
}

#[test]
fn bad_port_bonded_twice() {
    bad(
        "port_twice.toml",
        &[
            ":11:7:",
            "'C1'",
            "is already bonded ('J -> C1')",
            "exactly one bond",
        ],
    );
}

#[test]
fn bad_duplicate_element_name() {
    // TOML itself rejects a key written twice.
    bad("duplicate_name.toml", &[":6:1:", "duplicate key"]);
}

#[test]
fn bad_domain_mismatch() {
    bad(
        "domain_mismatch.toml",
        &[
            ":7:1:",
            "domain mismatch",
            "Oil is hydraulic",
            "R1 is electrical",
        ],
    );
}

#[test]
fn bad_negative_mass() {
    bad(
        "negative_mass.toml",
        &[
            ":7:23:",
            "element 'M', field 'I' is -1, it must be positive",
        ],
    );
}

#[test]
fn bad_zero_capacitance() {
    bad(
        "zero_capacitance.toml",
        &[
            ":5:24:",
            "element 'C1', field 'C' is 0, it must be positive",
        ],
    );
}

#[test]
fn bad_negative_resistance() {
    bad(
        "negative_r.toml",
        &[
            ":9:24:",
            "element 'D', field 'R' is -4, it must be zero or positive",
        ],
    );
}

#[test]
fn bad_tf_ratio_zero() {
    bad(
        "tf_ratio_zero.toml",
        &[":6:29:", "element 'T1', field 'ratio'", "the ratio is 0"],
    );
}

#[test]
fn bad_parameter_cycle() {
    bad(
        "param_cycle.toml",
        &[
            ":5:1:",
            "parameters refer to each other in a cycle: a -> b -> c -> a",
        ],
    );
}

#[test]
fn bad_signal_cycle_without_state() {
    bad(
        "signal_cycle.toml",
        &[
            "signal_cycle.toml",
            "signal blocks form a cycle without a state",
            "g1 -> g2 -> g1",
        ],
    );
}

#[test]
fn bad_causal_conflict() {
    bad(
        "causal_conflict.toml",
        &[
            "causal_conflict.toml",
            "causal conflict at 0-junction J: S1 and S2 both impose effort",
        ],
    );
}

#[test]
fn bad_nan_division() {
    bad(
        "nan_div.toml",
        &[":5:26:", "element 'C1', field 'C'", "division by zero"],
    );
}

#[test]
fn bad_nan_sqrt() {
    bad("nan_sqrt.toml", &[":5:6:", "parameter 'x'", "not finite"]);
}

#[test]
fn bad_table_where_value_expected() {
    bad(
        "wrong_type.toml",
        &[":5:30:", "element 'S', field 'effort'", "found a table"],
    );
}

#[test]
fn bad_table_where_string_expected() {
    bad(
        "wrong_type_string.toml",
        &[":2:8:", "model name must be a string, found table"],
    );
}

#[test]
fn bad_unsupported_version() {
    bad(
        "version2.toml",
        &[":3:11:", "model format version 2 is not supported"],
    );
}

#[test]
fn bad_missing_file_is_not_a_panic() {
    let f = fixture("does_not_exist.toml");
    let o = run(&["check", p(&f)]);
    assert!(o.status.code() != Some(0) && o.status.code() != Some(101));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot read the file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_model_written_to_temp_dir() {
    // The same checks work on files outside the repository (a unique temp file).
    let f = temp_path("unknown_section.toml");
    std::fs::write(
        &f,
        "[model]\nname = \"x\"\n\n[elemnts]\nC1 = { type = \"C\", C = 1 }\n",
    )
    .expect("write temp model");
    let o = run(&["check", p(&f)]);
    assert_code(&o, 2, "unknown section");
    let e = stderr(&o);
    assert!(e.contains(":4:2:"), "{e}");
    assert!(e.contains("unknown section 'elemnts'"), "{e}");
    let _ = std::fs::remove_file(&f);
}

#[test]

fn bad_signal_named_t() {
    bad("signal_named_t.toml", &[":5:1:", "'t'", "reserved"]);
}

// ---------------------------------------------------------------------------------------
// Solver failure: exit 3, the time and the reason, and the rows computed so far

#[test]
fn blow_up_exits_3_and_keeps_rows() {
    // x' = x^2, x(0) = 1: x = 1 / (1 - t), infinite at t = 1.
    let f = fixture("blowup.toml");
    let out = temp_path("blowup.csv");
    let o = run(&["simulate", p(&f), "--out", p(&out)]);
    assert_code(&o, 3, "simulate blowup");
    let e = stderr(&o);
    assert!(e.contains("failed"), "{e}");
    assert!(e.contains("too small"), "the reason: {e}");
    // The time of the failure, "at t = 1.00...".
    let at = e
        .split("at t = ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.trim_end_matches(['s', ';', ',']).parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no 'at t = ...' in: {e}"));
    assert!((at - 1.0).abs() < 0.01, "failure at t = {at}: {e}");
    let csv = read_csv(&out);
    assert_eq!(csv.header, ["time", "x"]);
    let before: Vec<&Vec<f64>> = csv.rows.iter().filter(|r| r[0] < 1.0 - 1e-9).collect();
    assert_eq!(before.len(), 100, "rows t = 0, 0.01, ..., 0.99");
    for r in &before {
        assert!(r[1].is_finite(), "{r:?}");
        let exact = 1.0 / (1.0 - r[0]);
        assert!((r[1] - exact).abs() < 1e-3 * exact, "{r:?} vs {exact}");
    }
    assert!(
        csv.rows.iter().all(|r| r[0] <= 1.0 + 1e-9),
        "rows past t = 1"
    );
    let _ = std::fs::remove_file(&out);
}
