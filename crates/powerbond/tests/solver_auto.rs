//! `--solver auto` (the default): the method it picks from the Jacobian at t0, and that the
//! picked method still reproduces closed-form solutions and conservation laws.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{auto_choice, Method, SolverOptions};
use std::path::PathBuf;

fn compiled(model: powerbond::graph::Model, energy: bool) -> System {
    compile(
        &model,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn example(name: &str) -> System {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/verification")
        .join(name);
    compiled(
        powerbond::model::load(&p).unwrap_or_else(|e| panic!("{e}")),
        false,
    )
}

fn from_text(text: &str, energy: bool) -> System {
    compiled(
        powerbond::model::load_str("inline.toml", text).unwrap_or_else(|e| panic!("{e}")),
        energy,
    )
}

fn auto_opts(t_end: f64, dt_out: f64, rtol: f64, atol: f64) -> SolverOptions {
    SolverOptions {
        rtol,
        atol: vec![atol],
        t_end,
        dt_out,
        ..SolverOptions::default()
    }
}

fn run(sys: &System, o: &SolverOptions) -> SimResult {
    let r = simulate(sys, o);
    if let Some(e) = &r.error {
        panic!("{}: solver failed: {e}", sys.name);
    }
    r
}

#[test]
fn auto_is_the_default_method() {
    assert_eq!(SolverOptions::default().method, Method::Auto);
    // a model file without a `solver` line gets auto
    let model = powerbond::model::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/verification/rc_discharge.toml"),
    )
    .unwrap();
    assert_eq!(model.sim.solver, "auto");
}

/// A lightly damped mass-spring-damper (10 rad/s over 5 s) is not stiff: Tsit45, and the
/// step response matches the closed form.
#[test]
fn non_stiff_mass_spring_damper_picks_tsit45_and_matches_the_closed_form() {
    let sys = example("mass_spring_damper.toml");
    let o = auto_opts(5.0, 0.001, 1e-10, 1e-12);
    let a = auto_choice(&sys, sys.x0(), &o);
    assert_eq!(a.method, Method::Explicit, "{a:?}");
    // |lambda| = sqrt(k/m) = 10 1/s; the power iteration's growth factor bounds it from
    // above on this non-normal matrix (||J v|| / ||v|| >= |lambda| for some v)
    assert!(
        a.spectral_radius >= 9.9 && a.spectral_radius < 30.0,
        "rho = {}",
        a.spectral_radius
    );
    assert!(a.stiffness < 0.1, "{a:?}");
    let r = run(&sys, &o);
    assert_eq!(r.method, Method::Explicit);
    assert!(r.auto.is_some());
    let (m, k, b, f, t0): (f64, f64, f64, f64, f64) = (2.0, 200.0, 4.0, 10.0, 0.5);
    let wn = (k / m).sqrt();
    let zeta = b / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let exact = |t: f64| {
        if t <= t0 {
            0.0
        } else {
            let s = t - t0;
            f / k
                * (1.0
                    - (-zeta * wn * s).exp()
                        * ((wd * s).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * s).sin()))
        }
    };
    let x = r.column("x").unwrap();
    let err =
        r.t.iter()
            .zip(&x)
            .map(|(&t, &v)| (v - exact(t)).abs() / (f / k))
            .fold(0.0, f64::max);
    assert!(err < 1e-6, "error relative to F/k: {err}");
}

/// A hydraulic capacitance charged through a laminar resistance from a 10 MPa source:
/// tau = R C = 1 ms over a 5 s run is stiff for an explicit method and has no oscillatory
/// mode, so BDF; p(t) = P (1 - exp(-t / tau)).
const HYDRAULIC_RC: &str = r#"
[model]
name = "hydraulic_rc"
version = 1

[parameters]
P = "10 MPa"
R = "1e9 Pa*s/m^3"
C = "1e-12 m^3/Pa"

[elements]
S  = { type = "Se", effort = "P", domain = "hydraulic" }
J  = { type = "1" }
Rl = { type = "R", R = "R" }
V  = { type = "C", C = "C" }

[bonds]
b1 = "S -> J"
b2 = "J -> Rl"
b3 = "J -> V"

[outputs]
p = "V.e"
"#;

#[test]
fn stiff_hydraulic_capacitance_picks_bdf_and_matches_the_exponential() {
    let sys = from_text(HYDRAULIC_RC, false);
    // the state is the stored volume (about 1e-5 m^3): atol in m^3
    let o = auto_opts(5.0, 1e-4, 1e-7, 1e-14);
    let a = auto_choice(&sys, sys.x0(), &o);
    assert_eq!(a.method, Method::Bdf, "{a:?}");
    assert!(
        (a.spectral_radius - 1000.0).abs() < 1.0,
        "rho = {} (1 / RC = 1000)",
        a.spectral_radius
    );
    assert_eq!(a.oscillatory_pairs, 0);
    let r = run(&sys, &o);
    assert_eq!(r.method, Method::Bdf);
    let tau = 1e9 * 1e-12;
    let p = r.column("p").unwrap();
    let err =
        r.t.iter()
            .zip(&p)
            .map(|(&t, &v)| (v - 10e6 * (1.0 - (-t / tau).exp())).abs() / 10e6)
            .fold(0.0, f64::max);
    assert!(err < 1e-5, "error relative to P: {err}");
}

/// A 1 in hose in 40 lumped segments, closed at the far end and pressurised through a
/// resistance near its characteristic impedance: about 78 lightly damped oscillatory pairs
/// near 18000 rad/s, so the L-stable one-step ESDIRK34. Checks: every pressure ends at
/// the source pressure (the reflections die out) and the energy balance closes.
const HOSE_LINE: &str = r#"
[model]
name = "hose_40"
version = 1

[components]
fluid  = { type = "fluid" }
supply = { type = "pressure_source", p = "10e6", R = "1e8 Pa*s/m^3" }
hose   = { type = "hose", D = "1 in", segments = 40 }

[bonds]
b1 = "supply.out -> hose.a"

[outputs]
p_a = "hose.p_a"
p_b = "hose.p_b"
q_1 = "hose.q_1"
"#;

#[test]
fn finely_lumped_hose_picks_esdirk_and_settles_with_a_closed_energy_balance() {
    let sys = from_text(HOSE_LINE, true);
    // 40 pressures, 39 flows (the closed far end fixes q_40 = 0), E_in, E_diss
    assert_eq!(sys.n_states(), 79 + 2);
    let o = auto_opts(0.1, 1e-4, 1e-6, 1e-9);
    let a = auto_choice(&sys, sys.x0(), &o);
    assert_eq!(a.method, Method::Esdirk, "{a:?}");
    assert!(a.oscillatory_pairs >= 70, "{a:?}");
    let r = run(&sys, &o);
    assert_eq!(r.method, Method::Esdirk);
    for col in ["p_a", "p_b"] {
        let v = r.last(col).unwrap();
        assert!((v / 10e6 - 1.0).abs() < 1e-3, "{col} ends at {v} Pa");
    }
    // the flow into the line has fallen to a thousandth of its start, P / R = 0.1 m^3/s
    let q1 = r.last("q_1").unwrap();
    assert!(q1.abs() < 1e-4, "q_1 ends at {q1} m^3/s");
    let stored = r.column("E_stored").unwrap();
    let resid = r.column("E_residual").unwrap();
    let scale = stored.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = resid.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        worst < 1e-4 * scale,
        "energy residual {worst} J against stored {scale} J"
    );
}
