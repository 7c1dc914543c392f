//! Engine bugs of issue #14, section 1 (a, b, d, e, f, g): each test compares with a
//! closed form or an independent hand derivation, or checks that bad input is refused with
//! a message that names its source.

use powerbond::compile::{compile, CompileError, CompileOptions, System};
use powerbond::sim::simulate;
use powerbond::solve::{fmt_time, Method, SolveError, SolverOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

fn case(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/validation")
        .join(name)
        .join("model.toml")
}

fn system_of(name: &str) -> System {
    let model = powerbond::model::load(&case(name)).unwrap_or_else(|e| panic!("{e}"));
    compile(&model, &CompileOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn compile_text(text: &str) -> Result<System, CompileError> {
    let model = powerbond::model::load_str("test.toml", text).unwrap_or_else(|e| panic!("{e}"));
    compile(&model, &CompileOptions::default())
}

fn opts(t_end: f64, dt_out: f64) -> SolverOptions {
    SolverOptions {
        method: Method::Bdf,
        rtol: 1e-10,
        atol: vec![1e-12],
        t0: 0.0,
        t_end,
        dt_out,
        ..SolverOptions::default()
    }
}

fn state_index(sys: &System, name: &str) -> usize {
    sys.state_names()
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name} in {:?}", sys.state_names()))
}

// ---- 1a: derivative causality behind modulated transformers

/// The flywheel with a point mass in Cartesian coordinates: at every angle the
/// eliminated system must give `J0 dw/dt = J0 tau / (J0 + m L^2)` for the flywheel's own
/// momentum `p = J0 w` (hand derivation: the kinetic energy is (J0 + m L^2) w^2 / 2).
#[test]
fn flywheel_rhs_matches_the_closed_form_at_every_angle() {
    let sys = system_of("flywheel_cartesian");
    assert_eq!(sys.n_states(), 2, "{:?}", sys.state_names());
    let (ip, ith) = (state_index(&sys, "Fly.p"), state_index(&sys, "th.x"));
    let (j0, m, l, tau0) = (0.2, 2.0, 1.0, 1.0);
    let jeff = j0 + m * l * l;
    let mut worst: f64 = 0.0;
    for th in [
        0.0,
        1e-8,
        -1e-8,
        1e-300,
        PI / 2.0,
        PI,
        -PI / 2.0,
        1.1,
        -0.5,
        3.0 * PI / 4.0,
    ] {
        for w in [1.0, -2.5] {
            let mut x = vec![0.0; 2];
            x[ip] = j0 * w;
            x[ith] = th;
            let mut dx = vec![0.0; 2];
            sys.rhs(0.0, &x, &mut dx);
            let exact = j0 * tau0 / jeff;
            let rel = (dx[ip] - exact).abs() / exact;
            println!("flywheel th = {th:e}, w = {w}: dp/dt relative error {rel:.2e}");
            assert!(
                rel < 1e-13,
                "th = {th}, w = {w}: dp/dt = {}, exact {exact}",
                dx[ip]
            );
            assert!((dx[ith] - w).abs() <= 1e-15 * w.abs());
            worst = worst.max(rel);
        }
    }
    println!("flywheel: largest relative error of dp/dt over the angles {worst:.2e}");
}

/// From exactly th = 0 through pi/2 and pi in one run: w and th against their closed
/// forms.
#[test]
fn flywheel_simulation_matches_the_closed_form_through_singular_angles() {
    let sys = system_of("flywheel_cartesian");
    let r = simulate(&sys, &opts(4.0, 0.01));
    assert!(r.error.is_none(), "{:?}", r.error);
    let (j0, m, l, tau0, om, w0, th0) = (0.2, 2.0, 1.0, 1.0, 3.0, 1.0, 0.0);
    let jeff = j0 + m * l * l;
    let w = r.column("w").unwrap();
    let th = r.column("th").unwrap();
    let mut err: f64 = 0.0;
    for (k, &t) in r.t.iter().enumerate() {
        let we = w0 + tau0 * (om * t).sin() / (om * jeff);
        let the = th0 + w0 * t + tau0 * (1.0 - (om * t).cos()) / (om * om * jeff);
        err = err.max((w[k] - we).abs()).max((th[k] - the).abs());
    }
    assert!(
        th[0] == 0.0 && *th.last().unwrap() > PI,
        "the run starts at 0, passes pi/2 and pi"
    );
    println!("flywheel: largest error of w, th over the run {err:.2e}");
    assert!(err < 1e-7, "max error {err}");
}

/// The printed equations divide by no expression that vanishes at a physical angle: the
/// right-hand side is finite and exact on a fine grid of angles including the exact zeros
/// of sin and cos (the old pivot `L^2 cos(th) sin(th) m / J0` was zero there).
#[test]
fn flywheel_equations_stay_finite_on_a_fine_grid_of_angles() {
    let sys = system_of("flywheel_cartesian");
    let text = sys.equations_text();
    println!("{text}");
    let (ip, ith) = (state_index(&sys, "Fly.p"), state_index(&sys, "th.x"));
    let exact = 0.2 / (0.2 + 2.0);
    for k in 0..=4000 {
        let th = -2.0 * PI + 4.0 * PI * k as f64 / 4000.0;
        let mut x = vec![0.0; 2];
        x[ip] = 0.2 * 0.7;
        x[ith] = th;
        let mut dx = vec![0.0; 2];
        sys.rhs(0.0, &x, &mut dx);
        assert!(
            (dx[ip] - exact).abs() < 1e-13,
            "th = {th}: dp/dt = {}",
            dx[ip]
        );
    }
}

// ---- 1b: R = 0 where causality is free

fn rr_loop(b1: f64, b2: f64) -> String {
    let text = std::fs::read_to_string(case("rr_loop_short")).unwrap();
    text.replace("b1 = 0.0", &format!("b1 = {b1:?}"))
        .replace("b2 = 1.0", &format!("b2 = {b2:?}"))
}

/// The same loop with the short circuit in either resistor: each compiles and runs (the
/// full comparison with the closed forms is in tests/validation/rr_loop_*).
#[test]
fn rr_loop_with_either_resistor_shorted_stays_regular() {
    for (b1, b2) in [(0.0, 1.0), (1.0, 0.0), (-0.0, 1.0), (1.0, 5e-324)] {
        let sys =
            compile_text(&rr_loop(b1, b2)).unwrap_or_else(|e| panic!("b1 {b1}, b2 {b2}: {e}"));
        let r = simulate(&sys, &opts(3.0, 0.01));
        assert!(r.error.is_none(), "b1 {b1}, b2 {b2}: {:?}", r.error);
        let q = r.last("q").unwrap();
        assert!(q.is_finite());
        if b1 == 0.0 {
            // q = 10 exp(-t)
            assert!((q - 10.0 * (-3.0f64).exp()).abs() < 1e-7, "q(3) = {q}");
        }
    }
}

/// Both resistors shorted: one of them must be in conductance form, so no regular
/// causality exists; `check` refuses naming the resistor.
#[test]
fn rr_loop_with_both_resistors_shorted_is_refused_naming_the_resistor() {
    let e = compile_text(&rr_loop(0.0, 0.0)).expect_err("must be refused");
    let msg = e.to_string();
    assert!(matches!(e, CompileError::ZeroResistance { .. }), "{msg}");
    assert!(
        msg.contains("'R2'") && msg.contains("no regular causality"),
        "{msg}"
    );
    assert_eq!(e.elements(), vec!["R2".to_string()]);
}

const FORCED_CONDUCTANCE: &str = r#"
[model]
name = "forced_conductance"

[parameters]
b = 1.0

[elements]
Pump = { type = "Sf", flow = "0.5 A", domain = "electrical" }
N    = { type = "0" }
K    = { type = "C", C = "1 F", q0 = "1 C" }
R1   = { type = "MR", R = "RVALUE" }

[bonds]
a1 = "Pump -> N"
a2 = "N -> K"
a3 = "N -> R1"

[outputs]
e = "K.e"
"#;

/// A resistor forced into conductance form (its 0-junction's effort is set by the
/// capacitor) with R = 0, -0 or a subnormal value: a compile error naming it, not NaN.
#[test]
fn zero_negative_zero_and_subnormal_r_in_conductance_form_are_refused() {
    for r in ["0", "-0.0", "5e-324", "b * 0", "1e-310"] {
        let text = FORCED_CONDUCTANCE.replace("RVALUE", r);
        let e = compile_text(&text)
            .err()
            .unwrap_or_else(|| panic!("R = {r} must be refused"));
        let msg = e.to_string();
        assert!(
            matches!(e, CompileError::ZeroResistance { .. }) && msg.contains("'R1'"),
            "R = {r}: {msg}"
        );
    }
    // a regular value passes
    assert!(compile_text(&FORCED_CONDUCTANCE.replace("RVALUE", "2")).is_ok());
}

/// A resistance that reaches zero during the run in conductance form: the run stops with
/// an error naming the resistor, its output and its inputs (R's parameter and the time),
/// and keeps the rows computed before. Also when the parameter is set to 0 after compiling
/// (as a sweep does).
#[test]
fn resistance_reaching_zero_in_conductance_form_names_the_element() {
    let text = FORCED_CONDUCTANCE.replace("RVALUE", "b * max(0, cos(t / 1[s]))");
    let sys = compile_text(&text).unwrap();
    let r = simulate(&sys, &opts(3.0, 0.01));
    let e = r.error.clone().expect("R reaches 0 at t = pi/2");
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, SolveError::NonFiniteSource { .. }), "{msg}");
    assert!(
        msg.contains("element 'R1'") && msg.contains("K.q") && msg.contains("b = 1"),
        "{msg}"
    );
    let t_last = *r.t.last().unwrap();
    assert!(
        t_last > 1.4 && t_last < PI / 2.0 + 1e-9,
        "kept rows up to {t_last}"
    );

    let mut sys = compile_text(&FORCED_CONDUCTANCE.replace("RVALUE", "b")).unwrap();
    sys.set_param("b", 0.0).unwrap();
    let r = simulate(&sys, &opts(1.0, 0.01));
    let msg = r.error.expect("b = 0 after compiling").to_string();
    println!("{msg}");
    assert!(
        msg.contains("element 'R1'") && msg.contains("b = 0"),
        "{msg}"
    );
}

/// The semi-active damper of the issue: R = b1 max(0, cos(w t)) in series with a
/// spring-damper mount runs through the valve's closures (against the hand ODE in
/// tests/validation/semi_active_damper) — here: no error, and the valve force is 0
/// whenever the valve is closed.
#[test]
fn semi_active_damper_runs_through_the_closed_valve() {
    let sys = system_of("semi_active_damper");
    let r = simulate(&sys, &opts(4.0, 0.01));
    assert!(r.error.is_none(), "{:?}", r.error);
    let f = r.column("F").unwrap();
    for (k, &t) in r.t.iter().enumerate() {
        if (3.0 * t).cos() < -1e-3 {
            assert!(f[k].abs() < 1e-9, "t = {t}: valve closed but F = {}", f[k]);
        }
    }
}

// ---- 1d: a non-finite value names its source

/// An orifice law `f = sqrt(e)` fed a negative pressure (the tank is pumped empty): the
/// error names the element, its output, the state and the input's (negative) value.
#[test]
fn non_finite_law_is_named_with_its_inputs() {
    let text = r#"
[model]
name = "sqrt_of_negative"

[elements]
Out = { type = "Sf", flow = "-2", domain = "hydraulic" }
N   = { type = "0" }
K   = { type = "C", C = 1.0, q0 = 1.0 }
Or  = { type = "R", flow = "1[m^3/s] * sqrt(e / 1[Pa])" }

[bonds]
a1 = "Out -> N"
a2 = "N -> K"
a3 = "N -> Or"

[outputs]
p = "K.e"
"#;
    let sys = compile_text(text).unwrap();
    let r = simulate(&sys, &opts(2.0, 0.01));
    let e = r.error.expect("the pressure goes negative");
    let msg = e.to_string();
    println!("{msg}");
    let SolveError::NonFiniteSource { state, detail, .. } = &e else {
        panic!("expected the source of the non-finite value: {msg}")
    };
    assert_eq!(state, "K.q");
    assert!(
        detail.contains("element 'Or'") && detail.contains("NaN"),
        "{msg}"
    );
    // the input is the (negative) pressure
    let neg = detail
        .split(" from ")
        .nth(1)
        .and_then(|s| s.split(" = ").nth(1))
        .and_then(|v| v.split(',').next())
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no input value in {msg}"));
    assert!(neg < 0.0, "{msg}");
    assert!(r.t.len() > 10, "the rows before the failure are kept");
}

// ---- 1e: bond quantities

/// Named bonds (`b1.e`, `b2.f`) and the default names of unnamed bonds (`b1, b2, ...`)
/// work in outputs, signals and laws, with the documented signs (flow positive along
/// the bond).
#[test]
fn bond_quantities_work_in_laws_signals_and_outputs() {
    let named = r#"
[model]
name = "rc_named_bonds"

[signals]
half = { type = "gain", input = "b2.f", k = 0.5 }

[elements]
J  = { type = "0", domain = "electrical" }
C1 = { type = "C", C = "1 F", q0 = "1 C" }
R1 = { type = "R", R = "1 Ohm" }
Src = { type = "MSf", flow = "-0.5[A/V] * b1.e" }

[bonds]
b1 = "J -> C1"
b2 = "J -> R1"
b3 = "Src -> J"

[outputs]
e1 = "b1.e"
f1 = "b1.f"
f2 = "b2.f"
half = "half"
vc = "C1.e"
ic = "C1.f"
ir = "R1.f"
"#;
    let sys = compile_text(named).unwrap();
    let r = simulate(&sys, &opts(2.0, 0.1));
    assert!(r.error.is_none());
    // q' = -0.5 q - q = -1.5 q (source -0.5 e, resistor e / 1): q = exp(-1.5 t)
    for (k, &t) in r.t.iter().enumerate() {
        let row = &r.rows[k];
        let col = |n: &str| row[r.names.iter().position(|x| x == n).unwrap()];
        assert!((col("e1") - (-1.5 * t).exp()).abs() < 1e-8, "t = {t}");
        assert_eq!(col("e1"), col("vc"));
        assert_eq!(col("f1"), col("ic"));
        assert_eq!(col("f2"), col("ir"));
        assert!((col("half") - 0.5 * col("ir")).abs() < 1e-15);
    }
    let unnamed = r#"
bonds = ["J -> C1", "J -> R1"]

[model]
name = "rc_bond_list"

[elements]
J   = { type = "0", domain = "electrical" }
C1  = { type = "C", C = "1 F", q0 = "1 C" }
R1  = { type = "R", R = "1 Ohm" }

[outputs]
e = "b1.e"
f = "b2.f"
"#;
    let sys = compile_text(unnamed).unwrap();
    let r = simulate(&sys, &opts(1.0, 0.5));
    assert!((r.last("e").unwrap() - (-1.0f64).exp()).abs() < 1e-8);
    assert!((r.last("f").unwrap() - (-1.0f64).exp()).abs() < 1e-8);
}

// ---- 1f: initial values of eliminated storage

fn two_caps(q1: &str, q2: &str) -> String {
    format!(
        r#"
[model]
name = "two_caps"

[elements]
N  = {{ type = "0", domain = "electrical" }}
C1 = {{ type = "C", C = "1 F"{q1} }}
C2 = {{ type = "C", C = "3 F"{q2} }}
R1 = {{ type = "R", R = "1 Ohm" }}

[bonds]
a1 = "N -> C1"
a2 = "N -> C2"
a3 = "N -> R1"
"#
    )
}

/// The mismatches of a model (element, given, used), and that a simulation reports each
/// as an `initial_value` warning naming the element.
fn mismatches(text: &str) -> Vec<(String, f64, f64)> {
    let sys = compile_text(text).unwrap_or_else(|e| panic!("{e}"));
    let m: Vec<(String, f64, f64)> = sys
        .initial_mismatches()
        .iter()
        .map(|m| (m.element.clone(), m.given, m.used))
        .collect();
    let r = simulate(&sys, &opts(0.1, 0.05));
    let warned: Vec<&powerbond::monitor::Warning> = r
        .warnings
        .iter()
        .filter(|w| w.name == "initial_value")
        .collect();
    assert_eq!(warned.len(), m.len(), "{:?}", r.warnings);
    for (w, (el, _, _)) in warned.iter().zip(&m) {
        println!("warning: {w}");
        assert!(w.message.contains(&format!("'{el}'")), "{w}");
    }
    m
}

#[test]
fn inconsistent_initial_value_of_an_eliminated_capacitor_is_reported() {
    // C1 integral with q = 1 (e = 1 V); C2 eliminated: its charge is 3 F * 1 V = 3 C.
    let m = mismatches(&two_caps(", q0 = 1.0", ", q0 = 5.0"));
    assert_eq!(m.len(), 1);
    assert_eq!((m[0].0.as_str(), m[0].1), ("C2", 5.0));
    assert!((m[0].2 - 3.0).abs() < 1e-15, "{m:?}");
    // consistent values (also given as e0) and no value at all pass quietly
    assert!(mismatches(&two_caps(", q0 = 1.0", ", q0 = 3.0")).is_empty());
    assert!(mismatches(&two_caps(", e0 = 2.0", ", e0 = 2.0")).is_empty());
    assert!(mismatches(&two_caps(", q0 = 1.0", "")).is_empty());
    // e0 = 1 V on C2 is q = 3 C; e0 = 2 V on C1 implies 6 C
    let m = mismatches(&two_caps(", e0 = 2.0", ", e0 = 1.0"));
    assert_eq!(m.len(), 1);
    assert!(m[0].0 == "C2" && (m[0].1 - 3.0).abs() < 1e-15 && (m[0].2 - 6.0).abs() < 1e-15);
}

#[test]
fn inconsistent_initial_momenta_of_rigid_masses_and_gears_are_reported() {
    let masses = |p2: &str| {
        format!(
            r#"
[model]
name = "two_masses"

[elements]
F  = {{ type = "Se", effort = "1 N", domain = "translation" }}
J  = {{ type = "1" }}
M1 = {{ type = "I", I = "1 kg", p0 = 2.0 }}
M2 = {{ type = "I", I = "4 kg", p0 = {p2} }}

[bonds]
a1 = "F -> J"
a2 = "J -> M1"
a3 = "J -> M2"
"#
        )
    };
    // v = 2 m/s: M2 carries 8 N s
    let m = mismatches(&masses("1.0"));
    assert!(
        m.len() == 1 && m[0].0 == "M2" && m[0].1 == 1.0 && (m[0].2 - 8.0).abs() < 1e-14,
        "{m:?}"
    );
    assert!(mismatches(&masses("8.0")).is_empty());
    let gears = |f2: &str| {
        format!(
            r#"
[model]
name = "gears"

[elements]
T  = {{ type = "Se", effort = "1 N*m", domain = "rotation" }}
J1 = {{ type = "1" }}
I1 = {{ type = "I", I = "1 kg*m^2", f0 = 3.0 }}
G  = {{ type = "TF", ratio = 2 }}
J2 = {{ type = "1" }}
I2 = {{ type = "I", I = "1 kg*m^2", f0 = {f2} }}

[bonds]
a1 = "T -> J1"
a2 = "J1 -> I1"
a3 = "J1 -> G"
a4 = "G -> J2"
a5 = "J2 -> I2"
"#
        )
    };
    // w2 = 2 w1 = 6 rad/s
    let m = mismatches(&gears("1.0"));
    assert!(
        m.len() == 1 && m[0].0 == "I2" && (m[0].2 - 6.0).abs() < 1e-14,
        "{m:?}"
    );
    assert!(mismatches(&gears("6.0")).is_empty());
}

// ---- 1g: poles, times, spectral radius

#[test]
fn times_in_messages_are_short() {
    assert_eq!(fmt_time(1e300), "1e300");
    assert_eq!(fmt_time(-2.5e-12), "-2.5e-12");
    assert_eq!(fmt_time(0.125), "0.125");
    assert_eq!(fmt_time(3.0), "3");
    assert_eq!(fmt_time(0.0), "0");
    for t in [
        1e300,
        1e-300,
        123456789.123,
        f64::MAX,
        f64::MIN_POSITIVE,
        5e-324,
    ] {
        assert_eq!(fmt_time(t).parse::<f64>().unwrap(), t, "round trip of {t}");
        let e = SolveError::StepSizeTooSmall { t, h: 1e-300 };
        assert!(e.to_string().len() < 80, "{e}");
        let e = SolveError::NonFinite { t, index: 0 };
        assert!(e.to_string().len() < 80, "{e}");
    }
}

/// The lossless LC ladder's poles are all on the imaginary axis (closed form
/// `w_j = 2 / sqrt(L C) sin((2j - 1) pi / 22)`): none is called unstable, whatever the
/// round-off of the eigenvalue iteration.
#[test]
fn lossless_poles_are_not_unstable() {
    use powerbond::analysis::{linearize, modes, Complex64, Mode};
    let sys = system_of("lc_ladder_energy");
    let lm = linearize(&sys, 0.0, sys.x0(), &[]).unwrap();
    let ms = modes(&lm).unwrap();
    assert_eq!(ms.len(), 5);
    for (j, m) in ms.iter().enumerate() {
        let w = 2.0 / (1e3f64 * 1e-9).sqrt() * ((2 * j + 1) as f64 * PI / 22.0).sin();
        println!(
            "pole {:e} {:+e}i (closed form {w:e}i)",
            m.pole.re, m.pole.im
        );
        assert!((m.natural_frequency_rad_s - w).abs() < 1e-8 * w);
        assert!(!m.is_unstable() && m.on_imaginary_axis(), "{m:?}");
    }
    let mode = |re: f64, im: f64| Mode {
        pole: Complex64::new(re, im),
        oscillatory: true,
        natural_frequency_rad_s: (re * re + im * im).sqrt(),
        natural_frequency_hz: 0.0,
        damping_ratio: 0.0,
        time_constant_s: -1.0 / re,
    };
    assert!(!mode(2.8e-14, 2e4).is_unstable());
    assert!(mode(1e-3, 2e4).is_unstable());
    assert!(!mode(-1e-3, 2e4).is_unstable());
}

/// The `auto` solver's spectral radius on the badly scaled ladder (||J|| = 1e9, largest
/// eigenvalue modulus 1919 rad/s in closed form): a real estimate, within 5 %.
#[test]
fn auto_spectral_radius_of_a_badly_scaled_ladder_is_close_to_the_closed_form() {
    let sys = system_of("lc_ladder_energy");
    let rho = 2.0 / (1e3f64 * 1e-9).sqrt() * (9.0 * PI / 22.0).sin();
    let a = powerbond::solve::auto_choice(&sys, sys.x0(), &opts(0.05, 1e-4));
    println!(
        "spectral radius: estimate {:.6e}, closed form {rho:.6e}, ratio {:.4}",
        a.spectral_radius,
        a.spectral_radius / rho
    );
    assert!(
        (a.spectral_radius / rho - 1.0).abs() < 0.05,
        "{}",
        a.spectral_radius
    );
}
