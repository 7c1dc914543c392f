//! Nonlinear storage in derivative causality (issue #15): the stored quantity of the
//! eliminated element is the root of its law (Newton at run time), its output the rate of
//! what it receives over the law's slope. Each case against the reduced ODE written by
//! hand (the cubic laws inverted by Cardano's formula, integrated by RK4), the exact
//! Jacobian against a difference quotient of the hand right-hand side, the energy balance
//! with the eliminated element's energy, and the refusals that remain, naming the element.

use powerbond::compile::{compile, CompileError, CompileOptions, System};
use powerbond::sim::simulate;
use powerbond::solve::{Method, SolverOptions};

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

fn system(text: &str, energy: bool) -> Result<System, CompileError> {
    let m = powerbond::load_str("deriv.toml", text).unwrap_or_else(|e| panic!("{e}"));
    compile(
        &m,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
}

/// The real root of p^3 + a p - b = 0 with a > 0 (Cardano).
fn cubic_root(a: f64, b: f64) -> f64 {
    let d = ((b / 2.0).powi(2) + (a / 3.0).powi(3)).sqrt();
    (b / 2.0 + d).cbrt() + (b / 2.0 - d).cbrt()
}

/// RK4 of a scalar ODE y' = f(t, y), the value at every step.
fn rk4(f: &dyn Fn(f64, f64) -> f64, y0: f64, t_end: f64, h: f64) -> Vec<f64> {
    let n = (t_end / h).round() as usize;
    let mut y = y0;
    let mut out = vec![y];
    for k in 0..n {
        let t = k as f64 * h;
        let k1 = f(t, y);
        let k2 = f(t + h / 2.0, y + h / 2.0 * k1);
        let k3 = f(t + h / 2.0, y + h / 2.0 * k2);
        let k4 = f(t + h, y + h * k3);
        y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        out.push(y);
    }
    out
}

// ---- two capacitors on one 0-junction, one nonlinear (e = q/C1 + q^3/kc)

const C1: f64 = 1.0;
const KC: f64 = 0.5;
const C2: f64 = 2.0;
const R: f64 = 1.5;
const I0: f64 = 1.0;

const PAIR: &str = r#"
[model]
name = "nonlinear_pair"

[parameters]
C1 = 1.0
kc = 0.5
C2 = 2.0
R = 1.5
I0 = 1.0

[elements]
S  = { type = "Sf", flow = "I0 * cos(1[Hz]*t)" }
J  = { type = "0" }
Cl = { type = "C", C = "C2", q0 = 1.0 }
Cn = { type = "C", effort = "q/C1 + q^3/kc" }
Rd = { type = "R", R = "R" }

[bonds]
b1 = "S -> J"
b2 = "J -> Cl"
b3 = "J -> Cn"
b4 = "J -> Rd"

[outputs]
e = "Cl.e"
q1 = "Cn.q"
f1 = "Cn.f"
"#;

/// The charge on Cn for the common effort e: q^3/kc + q/C1 = e.
fn pair_q1(e: f64) -> f64 {
    cubic_root(KC / C1, KC * e)
}

/// The reduced ODE in q2 (the linear capacitor's charge), by hand: with e = q2/C2 and
/// q1 = q1(e), the flow into Cn is f1 = (de/dt) / phi'(q1) = f2 / (C2 phi'(q1)), and
/// f1 + f2 = I(t) - e/R, so q2' = f2 = (I(t) - e/R) / (1 + 1/(C2 phi'(q1))).
fn pair_rhs(t: f64, q2: f64) -> f64 {
    let e = q2 / C2;
    let q1 = pair_q1(e);
    let slope = 1.0 / C1 + 3.0 * q1 * q1 / KC;
    (I0 * t.cos() - e / R) / (1.0 + 1.0 / (C2 * slope))
}

#[test]
fn a_nonlinear_capacitor_in_derivative_causality_follows_the_hand_reduced_ode() {
    let sys = system(PAIR, true).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sys.report.derivative, vec!["Cn".to_string()]);
    assert_eq!(sys.state_names(), &["Cl.q", "E_in", "E_diss"]);
    let r = simulate(&sys, &opts(8.0, 0.02));
    assert!(r.error.is_none(), "{:?}", r.error);
    let h = 1e-4;
    let hand = rk4(&pair_rhs, 1.0, 8.0, h);
    let (e, q1, f1) = (
        r.column("e").unwrap(),
        r.column("q1").unwrap(),
        r.column("f1").unwrap(),
    );
    let mut worst: f64 = 0.0;
    for (k, &t) in r.t.iter().enumerate() {
        let q2 = hand[(t / h).round() as usize];
        let eh = q2 / C2;
        let q1h = pair_q1(eh);
        let slope = 1.0 / C1 + 3.0 * q1h * q1h / KC;
        let f1h = pair_rhs(t, q2) / (C2 * slope);
        worst = worst
            .max((e[k] - eh).abs())
            .max((q1[k] - q1h).abs())
            .max((f1[k] - f1h).abs());
    }
    eprintln!("nonlinear pair: worst difference to the hand-reduced ODE {worst:.2e}");
    assert!(worst < 1e-7, "{worst}");
    // the law holds on the eliminated element at every output instant
    for k in 0..r.t.len() {
        let law = q1[k] / C1 + q1[k].powi(3) / KC;
        assert!(
            (law - e[k]).abs() < 1e-9,
            "t = {}: {law} vs {}",
            r.t[k],
            e[k]
        );
    }
    // the energy balance includes the eliminated element's energy q^2/(2 C1) + q^4/(4 kc)
    let res = r.column("E_residual").unwrap();
    let es = r.column("E_stored").unwrap();
    let scale = es.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let big = res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("nonlinear pair: energy residual {big:.2e} of {scale:.3} J");
    assert!(big < 1e-6 * scale, "{big}");
    let k = r.t.len() / 2;
    let want =
        (C2 * e[k]).powi(2) / (2.0 * C2) + q1[k].powi(2) / (2.0 * C1) + q1[k].powi(4) / (4.0 * KC);
    assert!((es[k] - want).abs() < 1e-9 * want, "{} {want}", es[k]);
}

#[test]
fn the_jacobian_with_an_eliminated_nonlinear_capacitor_is_exact() {
    let sys = system(PAIR, false).unwrap_or_else(|e| panic!("{e}"));
    for &(t, q2) in &[(0.3, 1.0), (1.1, -0.4), (2.0, 3.0)] {
        let mut v = vec![0.0; sys.jacobian_pattern().len()];
        // the loop's warm start is whatever the last solve left: evaluate the rhs first
        let mut dx = [0.0];
        sys.rhs(t, &[q2], &mut dx);
        assert!(
            (dx[0] - pair_rhs(t, q2)).abs() < 1e-12,
            "{} {}",
            dx[0],
            pair_rhs(t, q2)
        );
        sys.jacobian(t, &[q2], &mut v);
        let d = 1e-5;
        let fd = (pair_rhs(t, q2 + d) - pair_rhs(t, q2 - d)) / (2.0 * d);
        assert_eq!(sys.jacobian_pattern(), &[(0, 0)]);
        assert!(
            (v[0] - fd).abs() < 1e-8 * fd.abs().max(1.0),
            "{} vs {fd}",
            v[0]
        );
    }
}

// ---- two masses on one 1-junction, one nonlinear (f = p/m2 + p^3/c)

const M1: f64 = 2.0;
const M2: f64 = 1.0;
const CP: f64 = 0.8;
const B: f64 = 0.7;
const F0: f64 = 3.0;

const MASSES: &str = r#"
[model]
name = "nonlinear_masses"

[parameters]
m1 = 2.0
m2 = 1.0
c = 0.8
b = 0.7
F0 = 3.0

[elements]
F  = { type = "Se", effort = "F0 * sin(3[Hz]*t)" }
J  = { type = "1" }
Ml = { type = "I", I = "m1" }
Mn = { type = "I", flow = "p/m2 + p^3/c" }
D  = { type = "R", R = "b" }

[bonds]
b1 = "F -> J"
b2 = "J -> Ml"
b3 = "J -> Mn"
b4 = "J -> D"

[outputs]
v = "Ml.f"
p2 = "Mn.p"
e2 = "Mn.e"
"#;

/// The reduced ODE in p1 by hand: v = p1/m1, p2 = p2(v) from p^3 + (c/m2) p - c v = 0,
/// the rigid coupling makes dp2/dt = (dv/dt) / phi'(p2), and the efforts sum to the
/// force: dp1/dt + dp2/dt = F - b v, so dv/dt = (F - b v) / (m1 + 1/phi'(p2)).
fn masses_rhs(t: f64, p1: f64) -> f64 {
    let v = p1 / M1;
    let p2 = cubic_root(CP / M2, CP * v);
    let slope = 1.0 / M2 + 3.0 * p2 * p2 / CP;
    M1 * (F0 * (3.0 * t).sin() - B * v) / (M1 + 1.0 / slope)
}

#[test]
fn a_nonlinear_inertia_rigidly_coupled_to_a_mass_follows_the_hand_reduced_ode() {
    let sys = system(MASSES, false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sys.report.derivative, vec!["Mn".to_string()]);
    let r = simulate(&sys, &opts(6.0, 0.02));
    assert!(r.error.is_none(), "{:?}", r.error);
    let h = 1e-4;
    let hand = rk4(&masses_rhs, 0.0, 6.0, h);
    let (v, p2, e2) = (
        r.column("v").unwrap(),
        r.column("p2").unwrap(),
        r.column("e2").unwrap(),
    );
    let mut worst: f64 = 0.0;
    for (k, &t) in r.t.iter().enumerate() {
        let p1 = hand[(t / h).round() as usize];
        let vh = p1 / M1;
        let p2h = cubic_root(CP / M2, CP * vh);
        let slope = 1.0 / M2 + 3.0 * p2h * p2h / CP;
        let e2h = masses_rhs(t, p1) / M1 / slope;
        worst = worst
            .max((v[k] - vh).abs())
            .max((p2[k] - p2h).abs())
            .max((e2[k] - e2h).abs());
    }
    eprintln!("nonlinear masses: worst difference to the hand-reduced ODE {worst:.2e}");
    assert!(worst < 1e-7, "{worst}");
}

// ---- a co-energy capacitor (state e, capacitance C0 (1 + a e^2)) in derivative causality

#[test]
fn a_co_energy_capacitor_in_derivative_causality_follows_the_hand_reduced_ode() {
    let text = PAIR
        .replace(
            "Cn = { type = \"C\", effort = \"q/C1 + q^3/kc\" }",
            "Cn = { type = \"C\", capacitance = \"C1 * (1 + 0.5*e^2)\" }",
        )
        .replace("q1 = \"Cn.q\"\n", "");
    let sys = system(&text, false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sys.report.derivative, vec!["Cn".to_string()]);
    let r = simulate(&sys, &opts(8.0, 0.02));
    assert!(r.error.is_none(), "{:?}", r.error);
    // by hand, in e: (C2 + C1 (1 + e^2/2)) de/dt = I(t) - e/R
    let rhs = |t: f64, e: f64| (I0 * t.cos() - e / R) / (C2 + C1 * (1.0 + 0.5 * e * e));
    let h = 1e-4;
    let hand = rk4(&rhs, 1.0 / C2, 8.0, h);
    let e = r.column("e").unwrap();
    let f1 = r.column("f1").unwrap();
    let mut worst: f64 = 0.0;
    for (k, &t) in r.t.iter().enumerate() {
        let eh = hand[(t / h).round() as usize];
        worst = worst
            .max((e[k] - eh).abs())
            .max((f1[k] - C1 * (1.0 + 0.5 * eh * eh) * rhs(t, eh)).abs());
    }
    eprintln!("co-energy capacitor: worst difference {worst:.2e}");
    assert!(worst < 1e-7, "{worst}");
}

// ---- what is still refused says why, naming the element

fn refusal(text: &str) -> String {
    match system(text, false) {
        Ok(_) => panic!("compiled"),
        Err(e) => {
            assert!(e.loc().is_some_and(|l| l.line > 0), "{e}");
            e.to_string()
        }
    }
}

#[test]
fn a_modulated_linear_capacitor_in_derivative_causality_is_refused_with_the_reason() {
    let msg = refusal(&PAIR.replace(
        "Cn = { type = \"C\", effort = \"q/C1 + q^3/kc\" }",
        "Cn = { type = \"C\", C = \"C1 * (1 + 0.1[Hz]*t)\" }",
    ));
    assert!(
        msg.contains("element 'Cn' ends in derivative causality"),
        "{msg}"
    );
    assert!(msg.contains("modulated"), "{msg}");
}

#[test]
fn a_law_of_more_than_its_own_state_in_derivative_causality_is_refused_with_the_reason() {
    let msg = refusal(&PAIR.replace("q/C1 + q^3/kc", "q/C1 + q^3/kc + 0.01[V/s]*t"));
    assert!(msg.contains("element 'Cn'"), "{msg}");
    assert!(msg.contains("depends on more than its own q"), "{msg}");
}

#[test]
fn an_initial_charge_of_the_eliminated_nonlinear_capacitor_is_checked_against_its_law() {
    let with_q0 = |q0: &str| {
        PAIR.replace(
            "effort = \"q/C1 + q^3/kc\" }",
            &format!("effort = \"q/C1 + q^3/kc\", q0 = {q0} }}"),
        )
    };
    // the common voltage starts at q2(0)/C2 = 0.5 V: q1(0) is the root of the law there
    let q1 = pair_q1(1.0 / C2);
    let sys = system(&with_q0(&format!("{q1:e}")), false).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        sys.initial_mismatches().is_empty(),
        "{:?}",
        sys.initial_mismatches()
    );
    let sys = system(&with_q0("2.0"), false).unwrap_or_else(|e| panic!("{e}"));
    let m = sys.initial_mismatches();
    assert_eq!(m.len(), 1, "{m:?}");
    let text = m[0].to_string();
    assert!(
        text.contains("element 'Cn'") && text.contains("Cl.q"),
        "{text}"
    );
    // the law at q0 = 2: 2/C1 + 8/kc = 18 V, against the 0.5 V it receives
    assert!(
        (m[0].given - (2.0 / C1 + 8.0 / KC)).abs() < 1e-12,
        "{}",
        m[0].given
    );
    assert!((m[0].used - 0.5).abs() < 1e-12, "{}", m[0].used);
}
