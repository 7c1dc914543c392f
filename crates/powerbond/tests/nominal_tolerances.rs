//! Nominal absolute tolerances (`atol = "nominal"`, `[simulation.nominal]`): each state's
//! nominal magnitude follows from its storage law and the domain's nominal effort and
//! flow, the tolerances follow the size of the states (a hose in N segments gets
//! tolerances that shrink as 1/N), and a run with them meets closed-form solutions where
//! one scalar atol would leave a tiny state uncontrolled.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::graph::Atol;
use powerbond::model::{load_str, ErrorKind};
use powerbond::sim::simulate;
use powerbond::solve::SolverOptions;

fn system(text: &str) -> (System, powerbond::graph::Model) {
    let model = load_str("inline.toml", text).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    (sys, model)
}

fn nominal_of(sys: &System, state: &str) -> f64 {
    let i = sys
        .state_names()
        .iter()
        .position(|s| s == state)
        .unwrap_or_else(|| panic!("no state {state} in {:?}", sys.state_names()));
    sys.nominals()[i]
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs()
}

/// One storage element of each kind: a linear hydraulic C, a hydraulic volume whose state
/// is its pressure, a mass, a cubic spring (nonlinear C) away from and at its origin, an
/// electrical inductance and an integrator block.
const MIXED: &str = r#"
[model]
name = "mixed"
version = 1

[parameters]
k = "4e6 N/m^3"

[elements]
Ps   = { type = "Se", effort = "10 MPa", domain = "hydraulic" }
Jh   = { type = "1", domain = "hydraulic" }
Rh   = { type = "R", R = "1e9 Pa*s/m^3" }
V    = { type = "C", C = "2e-15 m^3/Pa", e0 = "1 MPa" }
Jh2  = { type = "0", domain = "hydraulic" }
W    = { type = "C", capacitance = "5e-14 m^3/Pa", e0 = "1 MPa" }
Jw   = { type = "1", domain = "hydraulic" }
Rw   = { type = "R", R = "1e10 Pa*s/m^3" }
F    = { type = "Se", effort = "10 N", domain = "translation" }
Jm   = { type = "1", domain = "translation" }
M    = { type = "I", I = "3 kg" }
Sp   = { type = "C", effort = "k * q^3", q0 = "0.5 m" }
Sp0  = { type = "C", effort = "k * q^3" }
Dm   = { type = "R", R = "10 N*s/m" }
U    = { type = "Se", effort = "1 V", domain = "electrical" }
Je   = { type = "1", domain = "electrical" }
L    = { type = "I", I = "0.2 H" }
Re   = { type = "R", R = "5 Ohm" }

[signals]
acc = { type = "integrator", input = "M.f" }

[bonds]
h1 = "Ps -> Jh"
h2 = "Jh -> Rh"
h3 = "Jh -> Jh2"
h4 = "Jh2 -> V"
h5 = "Jh2 -> Jw"
h6 = "Jw -> Rw"
h7 = "Jw -> W"
m1 = "F -> Jm"
m2 = "Jm -> M"
m3 = "Jm -> Sp"
m4 = "Jm -> Sp0"
m5 = "Jm -> Dm"
e1 = "U -> Je"
e2 = "Je -> L"
e3 = "Je -> Re"

[simulation]
atol = "nominal"
"#;

#[test]
fn nominal_magnitudes_follow_the_storage_laws() {
    let (sys, model) = system(MIXED);
    assert_eq!(model.sim.atol, Atol::Nominal);
    // defaults: hydraulic 1e5 Pa and 1e-4 m^3/s, 1 in SI units elsewhere
    assert!(close(nominal_of(&sys, "V.q"), 2e-15 * 1e5));
    assert!(close(nominal_of(&sys, "W.e"), 1e5));
    assert!(close(nominal_of(&sys, "M.p"), 3.0));
    assert!(close(nominal_of(&sys, "L.p"), 0.2));
    // cubic spring: 1 N / (dF/dq = 3 k q0^2)
    assert!(close(nominal_of(&sys, "Sp.q"), 1.0 / (3.0 * 4e6 * 0.25)));
    // at its origin the slope is 0 and q0 = 0: the fallback 1
    assert!(close(nominal_of(&sys, "Sp0.q"), 1.0));
    assert!(close(nominal_of(&sys, "acc.x"), 1.0));
    // the tolerances are rtol times the nominals, one per state
    let a = sys.absolute_tolerances(&Atol::Nominal, 1e-6);
    assert_eq!(a.len(), sys.n_states());
    for (ai, ni) in a.iter().zip(sys.nominals()) {
        assert!(close(*ai, 1e-6 * ni));
    }
    assert_eq!(
        sys.absolute_tolerances(&Atol::Value(1e-9), 1e-6),
        vec![1e-9]
    );
}

#[test]
fn domain_and_state_nominals_replace_the_defaults() {
    let text = format!(
        "{MIXED}\n[simulation.nominal]\nhydraulic = {{ effort = \"210 bar\" }}\ntranslation = {{ flow = \"0.5 m/s\" }}\n\"L.p\" = 0.004\n"
    );
    let (sys, _) = system(&text);
    assert!(close(nominal_of(&sys, "V.q"), 2e-15 * 2.1e7));
    assert!(close(nominal_of(&sys, "W.e"), 2.1e7));
    assert!(close(nominal_of(&sys, "M.p"), 1.5));
    // the domain's effort is unchanged where only its flow was given
    assert!(close(nominal_of(&sys, "Sp.q"), 1.0 / (3.0 * 4e6 * 0.25)));
    assert!(close(nominal_of(&sys, "L.p"), 0.004));
}

#[test]
fn bad_nominal_settings_name_the_place() {
    let cases: [(&str, ErrorKind, &str); 8] = [
        ("\"V.q\" = \"1 bar\"", ErrorKind::Type, "plain number"),
        (
            "hydraulic = { effort = 1e6 }\nhydraulics = { flow = 1e-3 }",
            ErrorKind::Duplicate,
            "given twice",
        ),
        (
            "\"M.q\" = 1.0",
            ErrorKind::UnknownName,
            "'M.q' is neither a domain",
        ),
        (
            "hydraulic = { effort = \"2 m\" }",
            ErrorKind::Unit,
            "effort",
        ),
        (
            "hydraulic = { flow = -1.0 }",
            ErrorKind::NonPhysical,
            "positive",
        ),
        (
            "hydraulic = { pressure = 1.0 }",
            ErrorKind::UnknownKey,
            "expected effort, flow",
        ),
        (
            "signal = { effort = 1.0 }",
            ErrorKind::Domain,
            "signals carry no effort",
        ),
        ("\"acc.x\" = 0", ErrorKind::NonPhysical, "positive"),
    ];
    for (line, kind, words) in cases {
        let text = format!("{MIXED}\n[simulation.nominal]\n{line}\n");
        let want_line = text.lines().count();
        let e = load_str("inline.toml", &text).expect_err(line);
        assert_eq!(e.kind, kind, "{line}: {e}");
        assert!(e.to_string().contains(words), "{line}: {e}");
        assert_eq!(e.loc.line, want_line, "{line}: {e}");
    }
    for bad in ["atol = 0", "atol = \"tight\"", "atol = -1e-9"] {
        let text = MIXED.replace("atol = \"nominal\"", bad);
        let e = load_str("inline.toml", &text).expect_err(bad);
        assert!(e.to_string().contains("atol"), "{bad}: {e}");
    }
}

/// A pressure source charging a 1 cm^3 oil volume (C = 6.7e-16 m^3/Pa) through a
/// resistance: p(t) = P (1 - exp(-t / (R C))). The stored volume is about 7e-9 m^3.
const SMALL_VOLUME: &str = r#"
[model]
name = "small_volume"
version = 1

[parameters]
C = "6.666666666666667e-16 m^3/Pa"
R = "1.5e12 Pa*s/m^3"

[elements]
Ps = { type = "Se", effort = "10 MPa", domain = "hydraulic" }
J  = { type = "1", domain = "hydraulic" }
Ro = { type = "R", R = "R" }
V  = { type = "C", C = "C" }

[bonds]
b1 = "Ps -> J"
b2 = "J -> Ro"
b3 = "J -> V"

[outputs]
p = "V.e"

[simulation]
t_end = 0.01
dt_out = 1e-4
rtol = 1e-6
atol = "nominal"
"#;

#[test]
fn nominal_tolerances_keep_a_tiny_volume_accurate() {
    let (sys, model) = system(SMALL_VOLUME);
    let c = 1e-6 / 1.5e9;
    let tau = 1.5e12 * c;
    let rtol = model.sim.rtol;
    let err_for = |atol: &Atol| {
        let o = SolverOptions {
            rtol,
            atol: sys.absolute_tolerances(atol, rtol),
            t_end: model.sim.t_end,
            dt_out: model.sim.dt_out,
            ..SolverOptions::default()
        };
        let r = simulate(&sys, &o);
        assert!(r.error.is_none(), "{:?}", r.error);
        let p = r.column("p").unwrap();
        r.t.iter()
            .zip(&p)
            .map(|(&t, &v)| (v - 10e6 * (1.0 - (-t / tau).exp())).abs() / 10e6)
            .fold(0.0, f64::max)
    };
    // atol = 1e-5 * 1e5 Pa * C on the stored volume: pressure errors of a few Pa at most
    let e_nominal = err_for(&Atol::Nominal);
    assert!(e_nominal < 1e-5, "nominal: error {e_nominal:e} of P");
    // a scalar atol of 1e-9 m^3 is 15 % of the stored volume: the same run is far less
    // accurate (this is what nominal tolerances are for)
    let e_scalar = err_for(&Atol::Value(1e-9));
    assert!(
        e_scalar > 10.0 * e_nominal,
        "scalar atol 1e-9: error {e_scalar:e}, nominal {e_nominal:e}"
    );
}

/// The hose's segment states shrink as 1/N and so do their nominal tolerances: the
/// pressure and flow accuracy asked of each segment is the same for every N.
#[test]
fn hose_segment_tolerances_scale_with_the_segment() {
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/shaker/models/hose_line.toml"),
    )
    .unwrap();
    let tol = |n: usize, state: &str| {
        let text = base.replace("segments = \"1\"", &format!("segments = \"{n}\""));
        let (sys, model) = system(&text);
        assert_eq!(model.sim.atol, Atol::Nominal);
        let a = sys.absolute_tolerances(&model.sim.atol, model.sim.rtol);
        let i = sys.state_names().iter().position(|s| s == state).unwrap();
        (
            a[i],
            sys.param_values()[sys
                .param_names()
                .iter()
                .position(|p| p == "hose_A.I_h")
                .unwrap()],
        )
    };
    let (c10, _) = tol(10, "hose_A.C1.q");
    let (c40, _) = tol(40, "hose_A.C1.q");
    assert!(close(c10, 4.0 * c40), "{c10:e} vs {c40:e}");
    let (i10, ih) = tol(10, "hose_A.I3.p");
    let (i40, _) = tol(40, "hose_A.I3.p");
    assert!(close(i10, 4.0 * i40), "{i10:e} vs {i40:e}");
    // the flow tolerance is rtol times the file's nominal flow, 38 L/min
    assert!(close(i10, 1e-6 * (ih / 10.0) * 38e-3 / 60.0), "{i10:e}");
}

/// A time-varying capacitance: the slope de/dq = 1 / (C0 (1 + t)) is taken at the model's
/// start time, t = 1 s, so the nominal is e_nom C0 (1 + 1).
#[test]
fn nominal_slopes_are_taken_at_the_start_time() {
    let text = r#"
[model]
name = "varying"
version = 1

[elements]
U  = { type = "Se", effort = "1 V", domain = "electrical" }
J  = { type = "1", domain = "electrical" }
R  = { type = "R", R = "1 Ohm" }
Cv = { type = "C", effort = "q / (1e-3[F] * (1 + t / 1[s]))" }

[bonds]
b1 = "U -> J"
b2 = "J -> R"
b3 = "J -> Cv"

[simulation]
t_start = 1.0
t_end = 2.0
atol = "nominal"
"#;
    let (sys, _) = system(text);
    assert!(
        close(nominal_of(&sys, "Cv.q"), 2e-3),
        "{}",
        nominal_of(&sys, "Cv.q")
    );
}
