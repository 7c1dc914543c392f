//! Trust in what the CLI says (issues #14 and #20): `check` names inconsistent initial
//! values, bad sizes and durations are bad input (exit 2) with a message, deep inputs are
//! errors rather than stack overflows, and misleading exits name their cause.

mod common;
use common::*;
use std::path::PathBuf;

fn write(name: &str, text: &str) -> PathBuf {
    let f = temp_path(name);
    std::fs::write(&f, text).unwrap();
    f
}

/// Two capacitors in parallel on a 0-junction: one is eliminated (derivative causality),
/// and its q0 = 3 C disagrees with the common effort q1/C = 1 V, which implies 1 C.
#[test]
fn check_prints_inconsistent_initial_values() {
    let f = write(
        "two_caps.toml",
        r#"
[model]
name = "two_caps"
[elements]
C1 = { type = "C", C = "1 F", q0 = "1 C", domain = "electrical" }
C2 = { type = "C", C = "1 F", q0 = "3 C", domain = "electrical" }
R1 = { type = "R", R = "1 Ohm" }
J = { type = "0" }
[bonds]
b1 = "J -> C1"
b2 = "J -> C2"
b3 = "J -> R1"
[outputs]
v = "C1.e"
"#,
    );
    let o = run(&["check", p(&f)]);
    assert_code(&o, 0, "check");
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.contains("initial value"))
        .unwrap_or_else(|| panic!("no initial-value line:\n{out}"));
    // whichever capacitor is eliminated, the given value and the used one are both named
    let named_c2 = line.contains("'C2'") && line.contains("C2.q = 3") && line.contains("C2.q = 1");
    let named_c1 = line.contains("'C1'") && line.contains("C1.q = 1") && line.contains("C1.q = 3");
    assert!(named_c1 || named_c2, "{line}");
    // consistent values: no line
    let g = write(
        "two_caps_ok.toml",
        &std::fs::read_to_string(&f)
            .unwrap()
            .replace("q0 = \"3 C\"", "q0 = \"1 C\""),
    );
    let out = stdout_of(&["check", p(&g)]);
    assert!(!out.contains("initial value"), "{out}");
}

fn rc_model() -> String {
    p(&root().join("examples/verification/rc_discharge.toml")).to_string()
}

/// Durations and sizes from the command line: exit 2 with a message naming the setting,
/// never a panic (exit 101), never "simulation failed" (exit 3).
#[test]
fn bad_durations_and_sizes_are_bad_input() {
    let out = temp_path("durations.csv");
    let m = rc_model();
    for (args, needle) in [
        (vec!["--wall-clock-limit", "1e20"], "wall-clock limit"),
        (vec!["--wall-clock-limit", "1e-300"], "wall-clock limit"),
        (vec!["--wall-clock-limit", "-1"], "wall-clock limit"),
        (vec!["--wall-clock-limit", "inf"], "wall-clock limit"),
        (vec!["--t-end", "1e300"], "output points"),
        (vec!["--t-end", "1e-300"], "too short"),
        (vec!["--dt-out", "1e-300"], "output points"),
        (
            vec!["--dt-out", "-0.1"],
            "output interval -0.1 s must be positive",
        ),
        (
            vec!["--dt-out=-0.1"],
            "output interval -0.1 s must be positive",
        ),
        (vec!["--t-end", "-5"], "end time -5 s"),
        (vec!["--rtol", "2"], "rtol 2"),
        (vec!["--rtol", "-1e-6"], "rtol"),
        (vec!["--solver", "rk4:1e-300"], "fixed step 1e-300 s"),
        (vec!["--max-steps", "0"], "max-steps"),
    ] {
        let mut a = vec!["simulate", m.as_str(), "-o", p(&out)];
        a.extend(args.iter());
        let o = run(&a);
        assert_code(&o, 2, &format!("{args:?}"));
        let e = stderr(&o);
        assert!(e.contains(needle), "{args:?}: {e}");
        // no time printed with hundreds of digits
        assert!(!e.contains("00000000000000000000"), "{args:?}: {e}");
    }
    // A huge but valid limit is fine.
    let o = run(&["simulate", &m, "-o", p(&out), "--wall-clock-limit", "1e6"]);
    assert_code(&o, 0, "--wall-clock-limit 1e6");
}

/// The wall-clock limit counts the compilation: a limit shorter than reading and
/// compiling the model stops before the solver starts, saying so (exit 3, like the
/// solver's own limit).
#[test]
fn the_wall_clock_limit_counts_compilation() {
    let out = temp_path("wall.csv");
    let full = root().join("examples/shaker/models/full_circuit.toml");
    let o = run(&[
        "simulate",
        p(&full),
        "-o",
        p(&out),
        "--wall-clock-limit",
        "1e-6",
        "--quiet",
    ]);
    assert_code(&o, 3, "--wall-clock-limit 1e-6");
    let e = stderr(&o);
    assert!(e.contains("used up before the simulation started"), "{e}");
}

/// `p0 = "p1"`, `p1 = "p2"`, ..., `pN = "1 Ohm"`: the resistance of an RC circuit.
fn param_chain(n: usize) -> String {
    let mut s = String::from("[model]\nname = \"chain\"\n[parameters]\n");
    for i in 0..n {
        s.push_str(&format!("p{i} = \"p{}\"\n", i + 1));
    }
    s.push_str(&format!("p{n} = \"1 Ohm\"\n"));
    s.push_str(RC_TAIL);
    s
}

const RC_TAIL: &str = r#"[elements]
C1 = { type = "C", C = "1 F", q0 = "1 C", domain = "electrical" }
R1 = { type = "R", R = "p0" }
[bonds]
b1 = "C1 -> R1"
[outputs]
v = "C1.e"
[simulation]
t_end = 1.0
dt_out = 0.1
"#;

/// `s0` a sine, `s(i+1) = s(i) * 0.5 + 0.1` (expression blocks), the last one an output.
fn signal_chain(n: usize) -> String {
    let mut s = String::from(
        "[model]\nname = \"signals\"\n[parameters]\np0 = \"1 Ohm\"\n[signals]\ns0 = { type = \"sine\", amplitude = 1, frequency = 1 }\n",
    );
    for i in 0..n {
        s.push_str(&format!(
            "s{} = {{ type = \"expression\", expr = \"s{i} * 0.5 + 0.1\" }}\n",
            i + 1
        ));
    }
    s.push_str(&RC_TAIL.replace("v = \"C1.e\"", &format!("v = \"C1.e\"\ny = \"s{n}\"")));
    s
}

fn experiment_for(model: &std::path::Path, vary: &str) -> (PathBuf, String) {
    let f = temp_path("deep-experiment.toml");
    std::fs::write(
        &f,
        format!(
            "[experiment]\nname = \"deep\"\nmodel = \"{}\"\n[[acceptance]]\nmetric = \"completed\"\nmin = 1\n",
            p(model)
        ),
    )
    .unwrap();
    (f, vary.to_string())
}

/// Deep inputs (issue #20 item 5): 30,000 parameters each defined by the next, 30,000
/// signal blocks each computed from the next, nested parentheses, right-nested sums: an
/// error naming the place (exit 2) in `check`, `simulate` and a sweep (whose workers
/// have small stacks), never a stack overflow (exit 134); chains within the stated
/// limits still run.
#[test]
fn deep_inputs_are_errors_not_stack_overflows() {
    let deep_params = write("deep-params.toml", &param_chain(30_000));
    let deep_signals = write("deep-signals.toml", &signal_chain(30_000));
    let parens = write(
        "deep-parens.toml",
        &param_chain(0).replace(
            "p0 = \"1 Ohm\"",
            &format!("p0 = \"{}1{} Ohm\"", "(".repeat(50_000), ")".repeat(50_000)),
        ),
    );
    let right = write(
        "deep-right.toml",
        &param_chain(1).replace(
            "p0 = \"p1\"",
            &format!("p0 = \"{}p1{}\"", "p1+(".repeat(50_000), ")".repeat(50_000)),
        ),
    );
    for (f, needle) in [
        (&deep_params, "parameter 'p"),
        (&deep_signals, "signal 's"),
        (&parens, "nested too deeply"),
        (&right, "nested too deeply"),
    ] {
        for cmd in ["check", "simulate"] {
            let o =
                run(&[cmd, p(f), "-o", p(&temp_path("deep.csv"))]
                    [..if cmd == "check" { 2 } else { 4 }]);
            assert_code(&o, 2, &format!("{cmd} {}", f.display()));
            let e = stderr(&o);
            assert!(e.contains(needle), "{cmd}: {e}");
            // file:line:col
            assert!(
                e.contains(&format!("{}:", f.file_name().unwrap().to_string_lossy())),
                "{cmd}: {e}"
            );
        }
    }
    // a sweep over the deep models: a clear error, not an abort
    for (f, vary) in [(&deep_params, "p30000=1,2"), (&deep_signals, "p0=1,2")] {
        let (ex, vary) = experiment_for(f, vary);
        let out = temp_dir("deep-sweep");
        let o = run(&[
            "sweep",
            p(&ex),
            "--vary",
            &vary,
            "-o",
            p(&out),
            "--no-plots",
            "--quiet",
        ]);
        assert_code(&o, 2, &format!("sweep {}", f.display()));
    }
    // within the limits (499 levels): check, simulate and a sweep run; R = 1 Ohm, so
    // v = exp(-t) at t = 1 s
    let ok_params = write("ok-params.toml", &param_chain(498));
    let ok_signals = write("ok-signals.toml", &signal_chain(499));
    for f in [&ok_params, &ok_signals] {
        let out = temp_path("ok.csv");
        assert_code(&run(&["check", p(f)]), 0, "check within the limit");
        let o = run(&["simulate", p(f), "-o", p(&out), "--quiet"]);
        assert_code(&o, 0, "simulate within the limit");
        let (names, _, rows) = result_csv(&out);
        let v = names.iter().position(|n| n == "v").unwrap();
        let last = rows.last().unwrap();
        assert!((last[v] - (-1.0f64).exp()).abs() < 1e-4, "{last:?}");
    }
    let (ex, vary) = experiment_for(&ok_params, "p498=1,2");
    let out = temp_dir("ok-sweep");
    let o = run(&[
        "sweep",
        p(&ex),
        "--vary",
        &vary,
        "-o",
        p(&out),
        "--no-plots",
        "--quiet",
    ]);
    assert_code(&o, 0, "sweep within the limit");
}

/// A loop R1 (e = ra f) - R2 (f = e / rb) on a 1-junction with a capacitor: with
/// rb = -ra its equation `f (ra + rb) = e_K` is singular at every point.
const SINGULAR_LOOP: &str = r#"
[model]
name = "singular_loop"
[parameters]
ra = "1 Ohm"
rb = "-1 Ohm"
[elements]
K  = { type = "C", C = "1 F", q0 = "2 C", domain = "electrical" }
J  = { type = "1" }
R1 = { type = "R", effort = "ra * f" }
R2 = { type = "R", flow = "e / rb" }
[bonds]
a1 = "K -> J"
a2 = "J -> R1"
a3 = "J -> R2"
[outputs]
q = "K.q"
"#;

/// Issue #20 item 8: an algebraic loop that is singular at the initial point is an error
/// at `check` (exit 2) naming the loop's elements, not NaN at t = 0 in `simulate`; the
/// same loop with regular values still runs (q' = -q / (ra + rb) = -q / 2 for rb = 1).
#[test]
fn singular_loops_are_errors_at_check() {
    let exact = write("singular_exact.toml", SINGULAR_LOOP);
    // Newton loop: R1 e = r1 f + r3 f^3, R2 f = g1 e + g3 e^3 with r1 = -1, g1 = 1,
    // r3 = g3 = 0: the loop residual f - g1 (e_K - r1 f) = -e_K has no root.
    let newton = root().join("tests/validation/nonlinear_loop_cubic/model.toml");
    let out = temp_path("singular.csv");
    for (args, what) in [
        (vec!["check", p(&exact)], "exact check"),
        (vec!["simulate", p(&exact), "-o", p(&out)], "exact simulate"),
        (
            vec![
                "simulate",
                p(&newton),
                "--set",
                "r1=-1",
                "--set",
                "r3=0",
                "--set",
                "g3=0",
                "-o",
                p(&out),
            ],
            "newton simulate",
        ),
    ] {
        let o = run(&args);
        assert_code(&o, 2, what);
        let e = stderr(&o);
        assert!(e.contains("algebraic loop through R1, R2"), "{what}: {e}");
        assert!(e.contains("initial point"), "{what}: {e}");
    }
    let regular = write(
        "regular_loop.toml",
        &SINGULAR_LOOP.replace("rb = \"-1 Ohm\"", "rb = \"1 Ohm\""),
    );
    let o = run(&[
        "simulate",
        p(&regular),
        "-o",
        p(&out),
        "--t-end",
        "1",
        "--rtol",
        "1e-9",
    ]);
    assert_code(&o, 0, "regular loop");
    let (_, _, rows) = result_csv(&out);
    let last = rows.last().unwrap();
    assert!(
        (last[1] - 2.0 * (-last[0] / 2.0).exp()).abs() < 1e-6,
        "{last:?}"
    );
}

/// A relay x' = -sign(x) chatters at x = 0 from t = 0.5: every adaptive method ends
/// with the chattering message (was "maximum number of steps" after 1e6 steps).
#[test]
fn a_chattering_relay_ends_with_the_chattering_message() {
    let f = write(
        "relay.toml",
        r#"
[model]
name = "relay"
[signals]
x = { type = "integrator", input = "if(x > 0, -1, 1)", x0 = 0.5 }
[outputs]
x = "x"
[simulation]
t_end = 2.0
dt_out = 0.01
"#,
    );
    let out = temp_path("relay.csv");
    for solver in ["auto", "bdf", "esdirk34", "tr-bdf2", "tsit45"] {
        let o = run(&[
            "simulate",
            p(&f),
            "--solver",
            solver,
            "-o",
            p(&out),
            "--quiet",
        ]);
        assert_code(&o, 3, solver);
        let e = stderr(&o);
        assert!(e.contains("chatters"), "{solver}: {e}");
        assert!(!e.contains("maximum number of steps"), "{solver}: {e}");
        // the rows before the switch are kept: x = 0.5 - t
        let (_, _, rows) = result_csv(&out);
        assert!(rows.len() >= 50, "{solver}");
        for r in rows.iter().filter(|r| r[0] < 0.499) {
            assert!((r[1] - (0.5 - r[0])).abs() < 1e-6, "{solver}: {r:?}");
        }
    }
}

/// A fixed step beyond the stability the eigenvalues allow warns loudly: RK4 with
/// h |lambda| = 10 on x' = -1e4 (x - 1), the linearly implicit Euler with h lambda = 2 on
/// the growth x' = 10 x (which it turns into a sign flip, x(1) = -1 against e^10); a step
/// within the limits does not.
#[test]
fn fixed_steps_beyond_stability_warn() {
    let stiff = write(
        "stiff_fixed.toml",
        "[model]\nname = \"stiff\"\n[signals]\nx = { type = \"integrator\", input = \"-1e4 * (x - 1)\", x0 = 0 }\n[outputs]\nx = \"x\"\n[simulation]\nt_end = 0.01\ndt_out = 0.001\n",
    );
    let growth = write(
        "growth_fixed.toml",
        "[model]\nname = \"growth\"\n[signals]\nx = { type = \"integrator\", input = \"10 * x\", x0 = 1 }\n[outputs]\nx = \"x\"\n[simulation]\nt_end = 1.0\ndt_out = 0.1\n",
    );
    let out = temp_path("fixed.csv");
    for (f, solver, warn) in [
        (&stiff, "rk4:1e-3", true),
        (&stiff, "rk4:1e-4", false),
        (&stiff, "rosenbrock:1e-3", false), // L-stable on a decaying mode
        (&growth, "rosenbrock:0.2", true),
        (&growth, "rosenbrock:1e-3", false),
        (&growth, "rk4:1e-2", false),
    ] {
        let o = run(&[
            "simulate",
            p(f),
            "--solver",
            solver,
            "-o",
            p(&out),
            "--quiet",
        ]);
        let e = stderr(&o);
        assert!(!e.contains("panicked"), "{e}");
        assert_eq!(
            e.contains("warning: fixed_step.stability"),
            warn,
            "{solver} on {}: {e}",
            f.display()
        );
        if warn {
            assert!(e.contains("eigenvalue"), "{e}");
        }
    }
}

/// R = -0 and a subnormal R where the graph forces the conductance form, and a
/// subnormal C, name the element (issue #20 item 8; was "state 0 became non-finite").
#[test]
fn degenerate_values_name_the_element() {
    let rc =
        std::fs::read_to_string(root().join("examples/verification/rc_discharge.toml")).unwrap();
    let out = temp_path("degenerate.csv");
    for (from, to, element) in [
        ("R = \"1 Ohm\"", "R = \"-0\"", "R1"),
        ("R = \"1 Ohm\"", "R = \"5e-320 Ohm\"", "R1"),
        ("C = \"1 F\"", "C = \"5e-320 F\"", "C1"),
    ] {
        assert!(rc.contains(from));
        let f = write("degenerate.toml", &rc.replacen(from, to, 1));
        let o = run(&["simulate", p(&f), "-o", p(&out), "--quiet"]);
        assert!(
            o.status.code() == Some(2) || o.status.code() == Some(3),
            "{to}"
        );
        let e = stderr(&o);
        assert!(e.contains(&format!("'{element}'")), "{to}: {e}");
    }
}
