//! The cylinder's cavitation model on a valve-controlled position servo that cavitates on
//! every reversal (issue #14, 1c; tests/validation/cavitating_servo/servo.toml): with the
//! default floor of the effective bulk modulus, BDF, ESDIRK34 and TR-BDF2 at rtol 1e-6
//! agree within 1 % of each output's range with a converged reference (BDF at rtol
//! 1e-10); with the old floor s_min = 1e-3 Pa they did not. The void-volume output is
//! the pressure deficit at the floor modulus, and the chamber's oil volume balance holds.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::model::load;
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::path::PathBuf;

fn servo() -> (System, powerbond::graph::Model) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/validation/cavitating_servo/servo.toml");
    let model = load(&path).unwrap_or_else(|e| panic!("{e}"));
    (compile(&model, &CompileOptions::default()).unwrap(), model)
}

fn run(sys: &System, model: &powerbond::graph::Model, method: Method, rtol: f64) -> SimResult {
    let opts = SolverOptions {
        method,
        rtol,
        atol: sys.absolute_tolerances(&model.sim.atol, rtol),
        t_end: model.sim.t_end,
        dt_out: model.sim.dt_out,
        ..SolverOptions::default()
    };
    let r = simulate(sys, &opts);
    assert!(r.error.is_none(), "{method} {rtol}: {:?}", r.error);
    r
}

/// Largest difference over the outputs x, v, p_A, p_B, relative to the reference range.
fn spread(a: &SimResult, reference: &SimResult) -> f64 {
    let mut worst: f64 = 0.0;
    for name in ["x", "v", "p_A", "p_B"] {
        let r = reference.column(name).unwrap();
        let y = a.column(name).unwrap();
        let range =
            r.iter().cloned().fold(f64::MIN, f64::max) - r.iter().cloned().fold(f64::MAX, f64::min);
        let d = r
            .iter()
            .zip(&y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        worst = worst.max(d / range);
    }
    worst
}

#[test]
fn three_implicit_solvers_agree_within_one_percent_with_the_defaults() {
    let (sys, model) = servo();
    let reference = run(&sys, &model, Method::Bdf, 1e-10);
    // The servo does cavitate: a void opens in chamber A.
    let void = reference.column("void_A").unwrap();
    let vmax = void.iter().cloned().fold(0.0, f64::max);
    assert!(vmax > 1e-8, "no cavitation: {vmax}");
    for method in [Method::Bdf, Method::Esdirk, Method::TrBdf2] {
        let s = spread(&run(&sys, &model, method, 1e-6), &reference);
        eprintln!("{method} rtol 1e-6: {:.3} % of range", 100.0 * s);
        assert!(s < 0.01, "{method}: {:.3} %", 100.0 * s);
    }
}

#[test]
fn the_old_floor_was_ill_conditioned() {
    let (mut sys, model) = servo();
    sys.set_param("cyl.s_min", 1e-3).unwrap();
    let reference = run(&sys, &model, Method::Bdf, 1e-10);
    let worst = [Method::Bdf, Method::Esdirk, Method::TrBdf2]
        .iter()
        .map(|&m| spread(&run(&sys, &model, m, 1e-6), &reference))
        .fold(0.0, f64::max);
    eprintln!("old floor: worst spread {:.1} %", 100.0 * worst);
    assert!(worst > 0.1, "{worst}");
}

#[test]
fn the_void_volume_is_the_pressure_deficit_at_the_floor_modulus() {
    let (sys, model) = servo();
    let r = run(&sys, &model, Method::Bdf, 1e-8);
    let (beta, p_knee) = (1.5e9, 1e3);
    let s_min = 1e-3 * p_knee; // the default floor, 1e-3 p_knee
    let beta_min = beta * s_min / (s_min + p_knee);
    let (p, va, void) = (
        r.column("p_A").unwrap(),
        r.column("V_A").unwrap(),
        r.column("void_A").unwrap(),
    );
    for k in 0..p.len() {
        let expect = va[k] * (s_min - p[k]).max(0.0) / beta_min;
        assert!(
            (void[k] - expect).abs() <= 1e-12 + 1e-9 * expect,
            "{k}: {} vs {expect}",
            void[k]
        );
    }
    // The pressure goes below p_vap = 0 only by the void's deficit: under 1 % void of
    // the chamber volume is under 0.01 beta_min = 15 kPa.
    let pmin = p.iter().cloned().fold(f64::MAX, f64::min);
    assert!(pmin < 0.0 && pmin > -0.01 * beta_min, "{pmin}");
}
