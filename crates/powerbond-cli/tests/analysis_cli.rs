//! Tests of `powerbond linearize`, `powerbond bode` and `powerbond metrics`: the real binary
//! on the examples, compared with closed-form results, and on bad input (exit codes 2 and 3).

use std::path::{Path, PathBuf};

mod common;
use common::{assert_code, p, run, stderr, stdout, temp_dir};

fn example(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    p.to_str().expect("UTF-8 path").to_string()
}

/// The first number after `label` on the first line containing it.
fn number_after(text: &str, label: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.contains(label))
        .unwrap_or_else(|| panic!("no line with '{label}' in:\n{text}"));
    let rest = &line[line.find(label).unwrap() + label.len()..];
    let tok = rest
        .split_whitespace()
        .next()
        .unwrap_or_else(|| panic!("nothing after '{label}' in '{line}'"));
    tok.trim_end_matches([',', ';', '%'])
        .parse()
        .unwrap_or_else(|_| panic!("'{tok}' after '{label}' is not a number in '{line}'"))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

// DC motor parameters (examples/verification/dc_motor.toml).
const V: f64 = 12.0;
const RA: f64 = 1.2;
const L: f64 = 0.005;
const K: f64 = 0.05;
const JM: f64 = 2e-5;
const B: f64 = 1e-5;

/// K / ((L s + Ra)(J s + b) + K^2) at s = j w.
fn motor_h(f_hz: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    // (L jw + Ra)(J jw + b) + K^2 = (Ra b - L J w^2 + K^2) + j w (L b + Ra J)
    let re = RA * B - L * JM * w * w + K * K;
    let im = w * (L * B + RA * JM);
    let den2 = re * re + im * im;
    // K / (re + j im) = K (re - j im) / den2
    (K * re / den2, -K * im / den2)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("reading a CSV");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    (header, rows)
}

/// A matrix CSV written by `linearize --format csv`: (column names, (row name, values)).
fn read_matrix(path: &Path) -> (Vec<String>, Vec<(String, Vec<f64>)>) {
    let text = std::fs::read_to_string(path).expect("reading a matrix CSV");
    let mut lines = text.lines();
    let cols: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .skip(1)
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            let mut f = l.split(',');
            let name = f.next().expect("a row name").to_string();
            (name, f.map(|x| x.parse().expect("a number")).collect())
        })
        .collect();
    (cols, rows)
}

/// The printed matrix `name` (text format): (column names, rows).
fn printed_matrix(text: &str, name: &str) -> (Vec<String>, Vec<(String, Vec<f64>)>) {
    let mut lines = text
        .lines()
        .skip_while(|l| !l.starts_with(&format!("{name} = ")));
    lines
        .next()
        .unwrap_or_else(|| panic!("no matrix {name} in:\n{text}"));
    let cols: Vec<String> = lines
        .next()
        .expect("column names")
        .split_whitespace()
        .map(str::to_string)
        .collect();
    let rows = lines
        .take_while(|l| !l.trim().is_empty())
        .map(|l| {
            let mut f = l.split_whitespace();
            let n = f.next().expect("a row name").to_string();
            (n, f.map(|x| x.parse().expect("a number")).collect())
        })
        .collect();
    (cols, rows)
}

fn entry(m: &(Vec<String>, Vec<(String, Vec<f64>)>), row: &str, col: &str) -> f64 {
    let j =
        m.0.iter()
            .position(|c| c == col)
            .unwrap_or_else(|| panic!("no column {col} in {:?}", m.0));
    let r =
        m.1.iter()
            .find(|(n, _)| n == row)
            .unwrap_or_else(|| panic!("no row {row}"));
    r.1[j]
}

fn motor_steady_omega() -> f64 {
    K * V / (RA * B + K * K)
}

// ------------------------------------------------------------------ bode

#[test]
fn bode_dc_motor_matches_the_transfer_function() {
    let d = temp_dir("bode-motor");
    let csv = d.join("motor.csv");
    let o = run(&[
        "bode",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--out",
        p(&csv),
    ]);
    assert_code(&o, 0, "bode dc_motor");
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, ["frequency_hz", "magnitude_db", "phase_deg"]);
    assert_eq!(rows.len(), 400, "default --points 400");
    assert!(close(rows[0][0], 1.0, 1e-12) && close(rows[399][0], 1000.0, 1e-12));
    for k in [0, 57, 133, 200, 311, 399] {
        let (f, mag, ph) = (rows[k][0], rows[k][1], rows[k][2]);
        let (re, im) = motor_h(f);
        let want = 20.0 * (re * re + im * im).sqrt().log10();
        assert!(
            (mag - want).abs() < 1e-6,
            "row {k}: {f} Hz: {mag} dB, expected {want} dB"
        );
        let want_ph = im.atan2(re).to_degrees();
        let diff = (ph - want_ph + 180.0).rem_euclid(360.0) - 180.0;
        assert!(diff.abs() < 1e-6, "row {k}: phase {ph}, expected {want_ph}");
    }
    // The derived figures are printed; the static gain is K / (Ra b + K^2).
    let out = stdout(&o);
    let g = number_after(&out, "static gain:");
    assert!(
        close(g, K / (RA * B + K * K), 1e-6),
        "static gain {g}\n{out}"
    );
    for label in [
        "peak magnitude:",
        "-3 dB bandwidth:",
        "phase -90 deg at:",
        "gain margin:",
        "phase margin:",
        "poles",
    ] {
        assert!(out.contains(label), "no '{label}' in:\n{out}");
    }
}

#[test]
fn bode_valve_rig_peak_phase_and_plot() {
    let d = temp_dir("bode-valve");
    let csv = d.join("valve.csv");
    let png = d.join("plots/bode.png");
    let o = run(&[
        "bode",
        &example("shaker/models/valve_rig.toml"),
        "--input",
        "valve.i_n",
        "--output",
        "x_v",
        "--out",
        p(&csv),
        "--plot",
        p(&png),
    ]);
    assert_code(&o, 0, "bode valve_rig");
    let out = stdout(&o);
    let peak = number_after(&out, "peak magnitude:");
    assert!((peak - 1.49).abs() <= 0.05, "peak {peak} dB\n{out}");
    let f90 = number_after(&out, "phase -90 deg at:");
    assert!(close(f90, 32.7223, 0.01), "-90 deg at {f90} Hz\n{out}");
    let bytes = std::fs::read(&png).expect("the PNG is written");
    assert!(bytes.starts_with(b"\x89PNG"), "not a PNG");
    let svg = std::fs::read_to_string(png.with_extension("svg")).expect("the SVG is written");
    assert!(svg.contains("<svg"), "not an SVG");
    assert!(csv.exists());
}

// ------------------------------------------------------------------ linearize

#[test]
fn linearize_dc_motor_prints_the_matrices() {
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
    ]);
    assert_code(&o, 0, "linearize dc_motor");
    let out = stdout(&o);
    let a = printed_matrix(&out, "A");
    assert_eq!(a.0, ["La.p", "Jr.p"], "state order\n{out}");
    // 7 significant digits are printed.
    let rel = 1e-6;
    assert!(close(entry(&a, "La.p", "La.p"), -RA / L, rel), "{out}");
    assert!(close(entry(&a, "La.p", "Jr.p"), -K / JM, rel), "{out}");
    assert!(close(entry(&a, "Jr.p", "La.p"), K / L, rel), "{out}");
    assert!(close(entry(&a, "Jr.p", "Jr.p"), -B / JM, rel), "{out}");
    let b = printed_matrix(&out, "B");
    assert_eq!(b.0, ["Vin"]);
    assert!(close(entry(&b, "La.p", "Vin"), 1.0, rel));
    assert_eq!(entry(&b, "Jr.p", "Vin"), 0.0);
    let c = printed_matrix(&out, "C");
    assert_eq!(entry(&c, "omega", "La.p"), 0.0);
    assert!(close(entry(&c, "omega", "Jr.p"), 1.0 / JM, rel));
    let dm = printed_matrix(&out, "D");
    assert_eq!(entry(&dm, "omega", "Vin"), 0.0);
    // The operating point (the initial state) and the poles with wn and damping:
    // s^2 + (Ra/L + b/J) s + (Ra b + K^2)/(L J).
    assert!(out.contains("operating point"), "{out}");
    let wn = ((RA * B + K * K) / (L * JM)).sqrt();
    let zeta = (RA / L + B / JM) / (2.0 * wn);
    let got_wn = number_after(&out, "natural frequency");
    let got_z = number_after(&out, "damping ratio");
    assert!(close(got_wn, wn, 1e-6), "wn {got_wn} vs {wn}\n{out}");
    assert!(close(got_z, zeta, 1e-6), "zeta {got_z} vs {zeta}\n{out}");
}

#[test]
fn linearize_dc_motor_csv_files() {
    let d = temp_dir("lin-csv");
    let prefix = d.join("motor");
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--output",
        "i",
        "--out",
        p(&prefix),
        "--format",
        "csv",
    ]);
    assert_code(&o, 0, "linearize --format csv");
    let a = read_matrix(&d.join("motor_A.csv"));
    let rel = 1e-12;
    assert!(close(entry(&a, "La.p", "La.p"), -RA / L, rel));
    assert!(close(entry(&a, "La.p", "Jr.p"), -K / JM, rel));
    assert!(close(entry(&a, "Jr.p", "La.p"), K / L, rel));
    assert!(close(entry(&a, "Jr.p", "Jr.p"), -B / JM, rel));
    let b = read_matrix(&d.join("motor_B.csv"));
    assert_eq!(entry(&b, "La.p", "Vin"), 1.0);
    let c = read_matrix(&d.join("motor_C.csv"));
    assert_eq!(
        c.1.iter().map(|r| r.0.as_str()).collect::<Vec<_>>(),
        ["omega", "i"]
    );
    assert!(close(entry(&c, "omega", "Jr.p"), 1.0 / JM, rel));
    assert!(close(entry(&c, "i", "La.p"), 1.0 / L, rel));
    let dm = read_matrix(&d.join("motor_D.csv"));
    assert_eq!(entry(&dm, "i", "Vin"), 0.0);
    let op = std::fs::read_to_string(d.join("motor_op.csv")).expect("operating point CSV");
    assert!(op.starts_with("kind,name,value\n"), "{op}");
    // The poles are printed also when writing files.
    assert!(stdout(&o).contains("poles"), "{}", stdout(&o));
    // MATLAB and Python writers.
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--out",
        p(&prefix),
        "--format",
        "matlab",
    ]);
    assert_code(&o, 0, "linearize --format matlab");
    let m = std::fs::read_to_string(d.join("motor.m")).expect("MATLAB file");
    assert!(m.contains("A = [") && m.contains("output_names = {"), "{m}");
}

#[test]
fn linearize_dc_motor_at_steady_state() {
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--at",
        "steady",
    ]);
    assert_code(&o, 0, "linearize --at steady");
    let out = stdout(&o);
    let w = motor_steady_omega();
    // The operating-point table: "omega  238.8535".
    let line = out
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("output"))
        .find(|l| l.trim_start().starts_with("omega"))
        .unwrap_or_else(|| panic!("no omega in the operating point:\n{out}"));
    let got = number_after(line, "omega");
    assert!(close(got, w, 1e-6), "omega {got}, expected {w}\n{out}");
    assert!(out.contains("a steady state"), "{out}");

    // Exact through the Python writer.
    let d = temp_dir("lin-steady");
    let prefix = d.join("motor");
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--at",
        "steady",
        "--format",
        "python",
        "--out",
        p(&prefix),
    ]);
    assert_code(&o, 0, "linearize --at steady --format python");
    let py = std::fs::read_to_string(d.join("motor.py")).expect("Python file");
    let y: f64 = py
        .lines()
        .find_map(|l| l.strip_prefix("y_op = ["))
        .and_then(|l| l.strip_suffix(']'))
        .expect("y_op")
        .parse()
        .expect("a number");
    assert!(close(y, w, 1e-9), "y_op {y}, expected {w}");

    // --set changes the operating point: V = 6 V halves the speed.
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--at",
        "steady",
        "--set",
        "V=6 V",
        "--format",
        "python",
    ]);
    assert_code(&o, 0, "linearize --set");
    let y: f64 = stdout(&o)
        .lines()
        .find_map(|l| l.strip_prefix("y_op = ["))
        .and_then(|l| l.strip_suffix(']'))
        .expect("y_op")
        .parse()
        .expect("a number");
    assert!(close(y, w / 2.0, 1e-9), "y_op {y}, expected {}", w / 2.0);
}

#[test]
fn linearize_at_a_simulated_time() {
    // After 0.5 s (60 time constants) the motor is at its steady speed.
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--at",
        "t=0.5",
        "--format",
        "python",
    ]);
    assert_code(&o, 0, "linearize --at t=0.5");
    let out = stdout(&o);
    let y: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("y_op = ["))
        .and_then(|l| l.strip_suffix(']'))
        .expect("y_op")
        .parse()
        .expect("a number");
    assert!(close(y, motor_steady_omega(), 1e-6), "omega(0.5) = {y}");
    assert!(out.contains("t_op = 0.5"), "{out}");
}

// ------------------------------------------------------------------ metrics

/// y = 1 - exp(-t/tau), r = 1, sampled every dt on [0, t_end].
fn first_order_csv(dir: &Path, tau: f64, dt: f64, t_end: f64) -> PathBuf {
    let mut s = String::from("time,y,r\n");
    let n = (t_end / dt).round() as usize;
    for k in 0..=n {
        let t = k as f64 * dt;
        s.push_str(&format!("{t},{},1\n", 1.0 - (-t / tau).exp()));
    }
    let p = dir.join("first_order.csv");
    std::fs::write(&p, s).expect("writing a CSV");
    p
}

#[test]
fn metrics_of_a_first_order_step() {
    let d = temp_dir("metrics-first-order");
    let (tau, dt, t_end) = (0.1, 1e-3, 2.0);
    let csv = first_order_csv(&d, tau, dt, t_end);
    let o = run(&["metrics", p(&csv), "--signal", "y", "--reference", "r"]);
    assert_code(&o, 0, "metrics");
    let out = stdout(&o);
    let ts2 = number_after(&out, "settling time (2 %):");
    assert!(
        (ts2 - tau * 50f64.ln()).abs() <= dt,
        "2 % settling {ts2}, expected {}\n{out}",
        tau * 50f64.ln()
    );
    let ts5 = number_after(&out, "settling time (5 %):");
    assert!((ts5 - tau * 20f64.ln()).abs() <= dt, "5 % settling {ts5}");
    let tr = number_after(&out, "rise time (10-90 %):");
    assert!((tr - tau * 9f64.ln()).abs() <= dt, "rise time {tr}");
    assert_eq!(number_after(&out, "overshoot:"), 0.0);
    let sse = number_after(&out, "steady-state error:");
    assert!(sse.abs() < 1e-7, "steady-state error {sse}");
    // Tracking error e = exp(-t/tau): RMS^2 = tau/(2 T) (1 - exp(-2T/tau)); max 1 at t = 0.
    let rms = number_after(&out, "RMS:");
    let want = (tau / (2.0 * t_end) * (1.0 - (-2.0 * t_end / tau).exp())).sqrt();
    assert!(close(rms, want, 1e-4), "RMS {rms}, expected {want}\n{out}");
    assert!(close(number_after(&out, "max |error|:"), 1.0, 1e-12));
    let max_line = out
        .lines()
        .find(|l| l.contains("max |error|:"))
        .expect("max line");
    assert_eq!(number_after(max_line, "at t ="), 0.0);

    // A window: over [1, 2] s the largest error is exp(-10) at t = 1.
    let o = run(&[
        "metrics",
        p(&csv),
        "--signal",
        "y",
        "--reference",
        "r",
        "--from",
        "1",
        "--to",
        "2",
    ]);
    assert_code(&o, 0, "metrics --from --to");
    let out = stdout(&o);
    let mx = number_after(&out, "max |error|:");
    assert!(close(mx, (-10f64).exp(), 1e-6), "max error {mx}\n{out}");

    // --t-step: a step at 0.2 s measures times from there (the signal is 1 - exp(-t/tau),
    // so from 0.2 s on it is again a first-order response with the same tau).
    let o = run(&["metrics", p(&csv), "--signal", "y", "--t-step", "0.2"]);
    assert_code(&o, 0, "metrics --t-step");
    let ts2 = number_after(&stdout(&o), "settling time (2 %):");
    assert!(
        (ts2 - tau * 50f64.ln()).abs() <= dt,
        "settling from 0.2 s: {ts2}"
    );
}

#[test]
fn metrics_of_a_simulate_output() {
    let d = temp_dir("metrics-sim");
    let csv = d.join("motor.csv");
    let o = run(&[
        "simulate",
        &example("verification/dc_motor.toml"),
        "--out",
        p(&csv),
    ]);
    assert_code(&o, 0, "simulate dc_motor");
    let o = run(&["metrics", p(&csv), "--signal", "omega"]);
    assert_code(&o, 0, "metrics of the motor speed");
    let out = stdout(&o);
    // A second-order step response without zeros: overshoot exp(-zeta pi / sqrt(1 - zeta^2)),
    // peak at pi / wd.
    let wn = ((RA * B + K * K) / (L * JM)).sqrt();
    let zeta = (RA / L + B / JM) / (2.0 * wn);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let os = 100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    let got = number_after(&out, "overshoot:");
    assert!(
        (got - os).abs() < 0.01,
        "overshoot {got} %, expected {os} %\n{out}"
    );
    let peak_line = out
        .lines()
        .find(|l| l.contains("peak:"))
        .expect("peak line");
    let t_peak = number_after(peak_line, " at ");
    assert!(
        (t_peak - std::f64::consts::PI / wd).abs() <= 1e-3,
        "peak time {t_peak}, expected {}",
        std::f64::consts::PI / wd
    );
    let fin = number_after(&out, "final value:");
    assert!(close(fin, motor_steady_omega(), 1e-6), "final value {fin}");
}

// ------------------------------------------------------------------ bad input

#[test]
fn unknown_input_and_output_names() {
    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Nope",
    ]);
    assert_code(&o, 2, "unknown input");
    let e = stderr(&o);
    assert!(
        e.contains("Nope") && e.contains("Vin") && e.contains("Ra"),
        "{e}"
    );

    let o = run(&[
        "bode",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "speed",
    ]);
    assert_code(&o, 2, "unknown output");
    let e = stderr(&o);
    assert!(
        e.contains("speed") && e.contains("omega") && e.contains("i"),
        "{e}"
    );

    let o = run(&[
        "bode",
        &example("verification/dc_motor.toml"),
        "--output",
        "omega",
    ]);
    assert_code(&o, 2, "bode without --input");
    assert!(stderr(&o).contains("--input"), "{}", stderr(&o));
    let o = run(&["linearize", &example("verification/dc_motor.toml")]);
    assert_code(&o, 2, "linearize without --input");
    assert!(stderr(&o).contains("--input"), "{}", stderr(&o));

    let o = run(&[
        "linearize",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--at",
        "soon",
    ]);
    assert_code(&o, 2, "--at soon");
    assert!(stderr(&o).contains("steady"), "{}", stderr(&o));

    let o = run(&[
        "bode",
        &example("verification/dc_motor.toml"),
        "--input",
        "Vin",
        "--output",
        "omega",
        "--f-min",
        "10",
        "--f-max",
        "1",
    ]);
    assert_code(&o, 2, "f-min above f-max");
}

#[test]
fn no_steady_state_is_an_analysis_failure() {
    // A free mass pushed by a constant force accelerates for ever.
    let d = temp_dir("no-steady");
    let model = d.join("free_mass.toml");
    std::fs::write(
        &model,
        r#"[model]
name = "free_mass"
version = 1

[parameters]
F = 1.0
m = 2.0

[elements]
S = { type = "Se", effort = "F" }
J = { type = "1" }
M = { type = "I", I = "m" }

[bonds]
b1 = "S -> J"
b2 = "J -> M"

[outputs]
v = "M.f"
"#,
    )
    .expect("writing a model");
    let o = run(&["linearize", p(&model), "--input", "S", "--at", "steady"]);
    assert_code(&o, 3, "no steady state");
    assert!(stderr(&o).contains("steady state"), "{}", stderr(&o));
    // About the initial state it linearises fine.
    let o = run(&["linearize", p(&model), "--input", "S"]);
    assert_code(&o, 0, "free mass about the initial state");
}

#[test]
fn metrics_bad_csv() {
    let d = temp_dir("metrics-bad");
    let csv = first_order_csv(&d, 0.1, 1e-2, 1.0);

    let o = run(&["metrics", p(&csv), "--signal", "x"]);
    assert_code(&o, 2, "missing column");
    let e = stderr(&o);
    assert!(
        e.contains("'x'") && e.contains("time, y, r"),
        "the columns are listed: {e}"
    );

    let bad = d.join("malformed.csv");
    std::fs::write(&bad, "time,y\n0,0\n0.1,abc\n0.2,1\n").expect("writing");
    let o = run(&["metrics", p(&bad), "--signal", "y"]);
    assert_code(&o, 2, "malformed CSV");
    let e = stderr(&o);
    assert!(e.contains("line 3") && e.contains("abc"), "{e}");

    std::fs::write(&bad, "time,y\n0,0\n0.1,0.5,7\n").expect("writing");
    let o = run(&["metrics", p(&bad), "--signal", "y"]);
    assert_code(&o, 2, "wrong field count");
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));

    std::fs::write(&bad, "time,y\n0,0\n0.1,NaN\n0.2,1\n").expect("writing");
    let o = run(&["metrics", p(&bad), "--signal", "y"]);
    assert_code(&o, 2, "non-finite value");
    let e = stderr(&o);
    assert!(e.contains("line 3") && e.contains("not finite"), "{e}");

    std::fs::write(&bad, "t,y\n0,0\n1,1\n").expect("writing");
    let o = run(&["metrics", p(&bad), "--signal", "y"]);
    assert_code(&o, 2, "no time column");
    assert!(stderr(&o).contains("time"), "{}", stderr(&o));

    let o = run(&["metrics", p(&d.join("absent.csv")), "--signal", "y"]);
    assert_code(&o, 2, "missing file");

    let o = run(&["metrics", p(&csv), "--signal", "y", "--from", "5"]);
    assert_code(&o, 2, "window outside the data");
}
