//! The energy balance of the simplified shaker, against the one term its chamber law is
//! known to miss.
//!
//! The chamber law of the paper, `dp/dt = beta_e(p)/V(x) (q - A v)` with the piston force
//! `p A`, is not a conservative C-field: the compressed oil's energy `V(x) g(p)`, with
//! `g(p) = integral of p'/beta_e(p') dp'` from 0 to `p`, changes with `x` at constant `p`,
//! and that work `A v g(p)` appears in no bond. So the bond-graph balance
//! `E_stored - E_stored(0) - E_in + E_diss` must equal
//! `integral of v (A_A g(p_A) - A_B g(p_B)) dt`, independently of the solver tolerance,
//! and nothing else. This checks the energy bookkeeping of every element of the shaker
//! (valve lands, relief valves, leakage, friction, masses, chambers) to the size of that
//! term; see docs/errors.md.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::sim::simulate;
use powerbond::solve::{Method, SolverOptions};
use std::path::PathBuf;

fn shaker() -> System {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/shaker/models/simplified.toml");
    let model = powerbond::model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    compile(
        &model,
        &CompileOptions {
            energy: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn param(sys: &System, name: &str) -> f64 {
    let i = sys
        .param_names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no parameter {name}: {:?}", sys.param_names()));
    sys.param_values()[i]
}

#[test]
fn residual_is_the_volume_change_work_of_the_chamber_law() {
    let sys = shaker();
    let (d_p, d_r) = (param(&sys, "cyl.D_p"), param(&sys, "cyl.D_r"));
    let a_a = std::f64::consts::PI / 4.0 * d_p * d_p;
    let a_b = a_a - std::f64::consts::PI / 4.0 * d_r * d_r;
    let beta = param(&sys, "fluid.beta");
    let p_vap = param(&sys, "fluid.p_vap");
    let p_knee = param(&sys, "cyl.p_knee");
    assert!(p_vap < 0.0, "the closed form below needs p_vap < 0 (gauge)");
    // g(p) for beta_e = beta s/(s + p_knee), s = p - p_vap (the chambers stay far above
    // p_vap in this window, so the floor s_min never acts), in closed form.
    let g =
        |p: f64| p * p / (2.0 * beta) + p_knee / beta * (p + p_vap * ((p - p_vap) / -p_vap).ln());
    for rtol in [1e-6, 1e-9] {
        let opts = SolverOptions {
            method: Method::Bdf,
            rtol,
            atol: vec![1e-12],
            t0: 0.0,
            t_end: 0.05,
            dt_out: 1e-4,
            ..SolverOptions::default()
        };
        let r = simulate(&sys, &opts);
        assert!(r.error.is_none(), "{:?}", r.error);
        let col = |n: &str| r.column(n).unwrap_or_else(|| panic!("no column {n}"));
        let (v, p_a, p_b, res) = (col("v"), col("p_A"), col("p_B"), col("E_residual"));
        let e_in = col("E_in");
        assert!(
            p_a.iter().chain(&p_b).all(|&p| p > 1e5),
            "a chamber near p_vap"
        );
        let rate: Vec<f64> = (0..r.t.len())
            .map(|k| v[k] * (a_a * g(p_a[k]) - a_b * g(p_b[k])))
            .collect();
        let (mut predicted, mut worst, mut biggest) = (0.0, 0.0f64, 0.0f64);
        for k in 1..r.t.len() {
            predicted += 0.5 * (rate[k] + rate[k - 1]) * (r.t[k] - r.t[k - 1]);
            worst = worst.max((res[k] - predicted).abs());
            biggest = biggest.max(res[k].abs());
        }
        let turned_over = e_in.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        // The missing term is of relative size p/(2 beta) of the chambers' energy: 0.34 J,
        // about 3e-4 of the 1.25 kJ put in over the 50 ms, far above the solver's error
        // at either tolerance ...
        assert!(
            biggest > 0.1 && biggest > 1e-4 * turned_over,
            "rtol {rtol}: residual {biggest} J of {turned_over} J"
        );
        // ... and it is all of the residual (trapezoid on a 0.1 ms grid: < 2 %).
        assert!(
            worst < 0.02 * biggest,
            "rtol {rtol}: residual differs from the volume-change work by {worst} J (largest residual {biggest} J)"
        );
    }
}
