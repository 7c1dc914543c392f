//! Multiport storage fields (issue #15): an I-field of two coupled coils against the
//! closed form of their hand-written ODE (and its exact Jacobian against the hand matrix),
//! a nonlinear two-port C-field (a capacitor microphone: charge and plate gap) against
//! the hand-written Hamiltonian equations and the conservation of its energy, and the
//! errors of the field syntax.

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
    let m = powerbond::load_str("field.toml", text).unwrap_or_else(|e| panic!("{e}"));
    compile(
        &m,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
}

/// The error building `text`.
fn build_error(text: &str) -> powerbond::ModelError {
    match powerbond::load_str("field.toml", text) {
        Ok(_) => panic!("the model built"),
        Err(e) => e,
    }
}

// ---- coupled coils: an I-field with the inverse inductance matrix as its energy

const L1: f64 = 1.0;
const L2: f64 = 2.0;
const M: f64 = 0.8;
const R1: f64 = 1.0;
const R2: f64 = 3.0;
const V0: f64 = 10.0;

const COILS: &str = r#"
[model]
name = "coupled_coils"

[parameters]
L1 = "1 H"
L2 = "2 H"
M = "0.8 H"
R1 = "1 Ohm"
R2 = "3 Ohm"
V0 = "10 V"

[elements]
V  = { type = "Se", effort = "V0", domain = "electrical" }
J1 = { type = "1" }
Ra = { type = "R", R = "R1" }
L  = { type = "IF", ports = 2, domain = "electrical", H = "(L2*p1^2 - 2*M*p1*p2 + L1*p2^2) / (2*(L1*L2 - M^2))" }
J2 = { type = "1" }
Rb = { type = "R", R = "R2" }

[bonds]
b1 = "V -> J1"
b2 = "J1 -> Ra"
b3 = "J1 -> L.p1"
b4 = "J2 -> L.p2"
b5 = "J2 -> Rb"

[outputs]
i1 = "L.f1"
i2 = "L.f2"
"#;

/// The hand-written ODE of two coupled coils, flux linkages x = (lam1, lam2) with
/// lam = L i (L = [[L1, M], [M, L2]]): x' = (V0, 0) - diag(R1, R2) L^-1 x, i.e. x' = A x + b.
fn coils_matrix() -> [[f64; 2]; 2] {
    let det = L1 * L2 - M * M;
    [
        [-R1 * L2 / det, R1 * M / det],
        [R2 * M / det, -R2 * L1 / det],
    ]
}

/// Closed form of the coils from rest: x(t) = x_ss + e^{At} (0 - x_ss), with
/// x_ss = L (V0/R1, 0) and e^{At} from the two (real, negative) eigenvalues of A.
fn coils_currents(t: f64) -> [f64; 2] {
    let a = coils_matrix();
    let tr = a[0][0] + a[1][1];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let disc = (tr * tr / 4.0 - det).sqrt();
    let (la, lb) = (tr / 2.0 + disc, tr / 2.0 - disc);
    let (ea, eb) = ((la * t).exp(), (lb * t).exp());
    // e^{At} = (ea (A - lb I) - eb (A - la I)) / (la - lb)
    let mut e = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            let id = if i == j { 1.0 } else { 0.0 };
            e[i][j] = (ea * (a[i][j] - lb * id) - eb * (a[i][j] - la * id)) / (la - lb);
        }
    }
    let xss = [L1 * V0 / R1, M * V0 / R1];
    let x = [
        xss[0] - (e[0][0] * xss[0] + e[0][1] * xss[1]),
        xss[1] - (e[1][0] * xss[0] + e[1][1] * xss[1]),
    ];
    let d = L1 * L2 - M * M;
    [(L2 * x[0] - M * x[1]) / d, (-M * x[0] + L1 * x[1]) / d]
}

#[test]
fn coupled_coils_follow_the_closed_form_of_their_ode() {
    let sys = system(COILS, true).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sys.state_names(), &["L.p1", "L.p2", "E_in", "E_diss"]);
    let r = simulate(&sys, &opts(5.0, 0.05));
    assert!(r.error.is_none(), "{:?}", r.error);
    let (i1, i2) = (r.column("i1").unwrap(), r.column("i2").unwrap());
    let mut worst: f64 = 0.0;
    for (k, &t) in r.t.iter().enumerate() {
        let want = coils_currents(t);
        worst = worst
            .max((i1[k] - want[0]).abs() / (V0 / R1))
            .max((i2[k] - want[1]).abs() / (V0 / R1));
    }
    eprintln!("coupled coils: worst current error {worst:.2e} of V0/R1");
    assert!(worst < 1e-7, "{worst}");
    // the secondary current is induced: negative first (Lenz), back to zero
    let min2 = i2.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(min2 < -0.5, "{min2}");
    // stored energy 1/2 i^T L i, against the energy column
    let es = r.column("E_stored").unwrap();
    let k = r.t.len() / 3;
    let want = 0.5 * (L1 * i1[k] * i1[k] + 2.0 * M * i1[k] * i2[k] + L2 * i2[k] * i2[k]);
    assert!((es[k] - want).abs() < 1e-9 * want, "{} {want}", es[k]);
    let res = r.column("E_residual").unwrap();
    let e_in = r.column("E_in").unwrap();
    let big = res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(big < 1e-6 * e_in.last().unwrap(), "energy residual {big}");
}

#[test]
fn the_jacobian_of_the_coils_is_the_hand_matrix() {
    let sys = system(COILS, false).unwrap_or_else(|e| panic!("{e}"));
    let a = coils_matrix();
    let pat = sys.jacobian_pattern().to_vec();
    let mut v = vec![0.0; pat.len()];
    sys.jacobian(0.3, &[0.7, -0.2], &mut v);
    let mut got = [[0.0; 2]; 2];
    for (&(i, j), &x) in pat.iter().zip(&v) {
        got[i][j] = x;
    }
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (got[i][j] - a[i][j]).abs() < 1e-13 * a[i][j].abs().max(1.0),
                "J[{i}][{j}] = {} not {}",
                got[i][j],
                a[i][j]
            );
        }
    }
}

// ---- a capacitor microphone: a nonlinear two-port C-field (charge, plate gap)

const EA: f64 = 1.0;
const D0: f64 = 1.0;
const K: f64 = 4.0;
const MASS: f64 = 0.5;
const LC: f64 = 0.2;

/// A closed conservative system: the field H(q, x) = q^2 (d0 + x) / (2 eps A) + k x^2 / 2
/// (a plate capacitor whose gap is the mechanical port's displacement, on a spring), a
/// coil on the electrical port and a mass on the mechanical one.
const MIC: &str = r#"
[model]
name = "microphone"

[parameters]
eA = 1.0
d0 = 1.0
k = 4.0
m = 0.5
Lc = 0.2

[elements]
K  = { type = "CF", ports = 2, domains = ["electrical", "translation"], H = "q1^2 * (d0 + q2) / (2*eA) + 0.5*k*q2^2", q0 = [0.3, 0.05] }
J1 = { type = "1" }
Lcoil = { type = "I", I = "Lc", p0 = 0.02 }
J2 = { type = "1" }
Mass = { type = "I", I = "m", p0 = 0.1 }

[bonds]
b1 = "J1 -> K.p1"
b2 = "J1 -> Lcoil"
b3 = "J2 -> K.p2"
b4 = "J2 -> Mass"

[outputs]
q = "K.q1"
x = "K.q2"
v_el = "K.e1"
force = "K.e2"
"#;

/// The hand-written Hamiltonian equations, y = (q, x, lam, p):
/// q' = lam/Lc, x' = p/m, lam' = -dH/dq = -q (d0 + x)/eA, p' = -dH/dx = -(q^2/(2 eA) + k x).
fn mic_rhs(y: [f64; 4]) -> [f64; 4] {
    let [q, x, lam, p] = y;
    [
        lam / LC,
        p / MASS,
        -q * (D0 + x) / EA,
        -(q * q / (2.0 * EA) + K * x),
    ]
}

fn rk4(y0: [f64; 4], t_end: f64, h: f64) -> Vec<[f64; 4]> {
    let n = (t_end / h).round() as usize;
    let mut y = y0;
    let mut out = vec![y];
    for _ in 0..n {
        let add = |a: [f64; 4], b: [f64; 4], s: f64| std::array::from_fn(|i| a[i] + s * b[i]);
        let k1 = mic_rhs(y);
        let k2 = mic_rhs(add(y, k1, h / 2.0));
        let k3 = mic_rhs(add(y, k2, h / 2.0));
        let k4 = mic_rhs(add(y, k3, h));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        out.push(y);
    }
    out
}

#[test]
fn a_nonlinear_two_port_field_follows_its_hamiltonian_equations_and_keeps_its_energy() {
    let sys = system(MIC, true).unwrap_or_else(|e| panic!("{e}"));
    let r = simulate(&sys, &opts(6.0, 0.01));
    assert!(r.error.is_none(), "{:?}", r.error);
    let h = 1e-4;
    let hand = rk4([0.3, 0.05, 0.02, 0.1], 6.0, h);
    let (q, x) = (r.column("q").unwrap(), r.column("x").unwrap());
    let (ve, fo) = (r.column("v_el").unwrap(), r.column("force").unwrap());
    let mut worst: f64 = 0.0;
    for (k, &t) in r.t.iter().enumerate() {
        let y = hand[(t / h).round() as usize];
        worst = worst
            .max((q[k] - y[0]).abs())
            .max((x[k] - y[1]).abs())
            .max((ve[k] - y[0] * (D0 + y[1]) / EA).abs())
            .max((fo[k] - (y[0] * y[0] / (2.0 * EA) + K * y[1])).abs());
    }
    eprintln!("microphone: worst difference to the hand-written equations {worst:.2e}");
    assert!(worst < 1e-6, "{worst}");
    // closed and lossless: the stored energy stays at its initial value
    let es = r.column("E_stored").unwrap();
    let e0 = 0.3f64.powi(2) * (D0 + 0.05) / (2.0 * EA)
        + 0.5 * K * 0.05 * 0.05
        + 0.02 * 0.02 / (2.0 * LC)
        + 0.1 * 0.1 / (2.0 * MASS);
    let drift = es.iter().fold(0.0f64, |m, e| m.max((e - e0).abs()));
    eprintln!("microphone: energy {e0:.6} J, largest drift {drift:.2e} J");
    assert!(drift < 1e-7 * e0, "{drift}");
    // the energy really moves between the ports and the two storages
    let xs = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(xs > 0.05, "{xs}");
}

// ---- errors of the field syntax

fn coils_with(from: &str, to: &str) -> String {
    COILS.replace(from, to)
}

#[test]
fn a_port_left_unbonded_is_named() {
    let e = build_error(&coils_with("b4 = \"J2 -> L.p2\"\n", ""));
    let msg = e.to_string();
    assert!(
        msg.contains("element 'L' is not connected: port p2 has no bond"),
        "{msg}"
    );
    assert!(e.loc.line > 0, "{msg}");
}

#[test]
fn an_energy_without_a_port_state_is_refused() {
    let e = build_error(&coils_with(
        "H = \"(L2*p1^2 - 2*M*p1*p2 + L1*p2^2) / (2*(L1*L2 - M^2))\"",
        "H = \"p1^2 / (2*L1)\"",
    ));
    let msg = e.to_string();
    assert!(msg.contains("element 'L', field 'H'"), "{msg}");
    assert!(msg.contains("does not depend on p2"), "{msg}");
    assert!(e.loc.line > 0, "{msg}");
}

#[test]
fn an_energy_of_the_wrong_dimension_is_refused() {
    // p1 * p2 / L1 is an energy; p1 + p2 is a flux linkage (V s)
    let e = build_error(&coils_with(
        "H = \"(L2*p1^2 - 2*M*p1*p2 + L1*p2^2) / (2*(L1*L2 - M^2))\"",
        "H = \"p1 + p2\"",
    ));
    let msg = e.to_string();
    assert!(msg.contains("field 'H'"), "{msg}");
    assert!(msg.contains("energy"), "{msg}");
}

#[test]
fn ports_must_be_named_and_exist() {
    let e = build_error(&coils_with("\"J2 -> L.p2\"", "\"J2 -> L.p3\""));
    assert!(
        e.to_string()
            .contains("field 'L' has no port 'p3' (its ports are p1 to p2)"),
        "{e}"
    );
    let e = build_error(&coils_with("\"J2 -> L.p2\"", "\"J2 -> L\""));
    assert!(e.to_string().contains("name the port of field 'L'"), "{e}");
    let e = build_error(&coils_with("ports = 2, ", ""));
    assert!(e.to_string().contains("needs 'ports'"), "{e}");
    let e = build_error(&coils_with("ports = 2, ", "ports = 2.5, "));
    assert!(e.to_string().contains("whole number"), "{e}");
    let e = build_error(&coils_with("ports = 2, ", "ports = 2, p0 = [1], "));
    assert!(e.to_string().contains("1 values for 2 ports"), "{e}");
}

#[test]
fn a_field_port_in_derivative_causality_is_refused_naming_the_port() {
    // a current source directly on port 2 imposes its flow: that port of the I-field
    // would differentiate (derivative causality)
    let text = coils_with(
        "b4 = \"J2 -> L.p2\"\nb5 = \"J2 -> Rb\"\n",
        "b4 = \"I2 -> L.p2\"\n",
    )
    .replace(
        "J2 = { type = \"1\" }\nRb = { type = \"R\", R = \"R2\" }",
        "I2 = { type = \"Sf\", flow = \"0.5 A\" }",
    );
    let e = match system(&text, false) {
        Ok(_) => panic!("compiled"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(msg.contains("element 'L'"), "{msg}");
    assert!(msg.contains("port p2 of the storage field"), "{msg}");
    assert!(e.loc().is_some_and(|l| l.line > 0), "{msg}");
}
