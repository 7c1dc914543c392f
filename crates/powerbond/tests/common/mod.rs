//! Helpers shared by the component test files (`mod common;` in each): simulate a model
//! text, read a column, the error against an exact solution, and a classic RK4 for ODEs
//! written out by hand in a test. Not every test file uses every helper.
#![allow(dead_code)]

use powerbond::compile::compile;
use powerbond::model::{build, read_model_str};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};

/// Simulate a model text (sections after `[model]`) with BDF at rtol 1e-9, atol 1e-12.
pub fn run(body: &str, t_end: f64, dt_out: f64) -> SimResult {
    run_tol(body, t_end, dt_out, 1e-9, 1e-12)
}

/// Simulate a model text (sections after `[model]`) with BDF at the given tolerances;
/// panics with the message of a read, build, compile or solver failure.
pub fn run_tol(body: &str, t_end: f64, dt_out: f64, rtol: f64, atol: f64) -> SimResult {
    let text = format!("[model]\nname = \"t\"\n\n{body}");
    let spec = read_model_str("t.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let model = build(&spec).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let r = simulate(
        &sys,
        &SolverOptions {
            method: Method::Bdf,
            rtol,
            atol: vec![atol],
            t_end,
            dt_out,
            ..Default::default()
        },
    );
    if let Some(e) = &r.error {
        panic!("solver failed: {e}");
    }
    r
}

/// The error message of building a model text.
pub fn build_error(body: &str) -> String {
    let text = format!("[model]\nname = \"t\"\n\n{body}");
    match read_model_str("t.toml", &text).and_then(|s| build(&s)) {
        Ok(_) => panic!("model built, expected an error"),
        Err(e) => e.to_string(),
    }
}

pub fn col(r: &SimResult, name: &str) -> Vec<f64> {
    r.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// max |sim - exact| over the output instants with t >= from (NaN exact values skipped).
pub fn max_err(r: &SimResult, name: &str, from: f64, exact: impl Fn(f64) -> f64) -> f64 {
    r.t.iter()
        .zip(col(r, name))
        .filter(|(&t, _)| t >= from)
        .filter_map(|(&t, v)| {
            let x = exact(t);
            (!x.is_nan()).then(|| (v - x).abs())
        })
        .fold(0.0, f64::max)
}

/// Classic RK4 of `x' = f(t, x)` from 0 with step `h`, sampled at the times `ts`.
pub fn rk4(x0: &[f64], h: f64, ts: &[f64], f: impl Fn(f64, &[f64]) -> Vec<f64>) -> Vec<Vec<f64>> {
    let mut x = x0.to_vec();
    let mut t = 0.0;
    let mut out = Vec::new();
    for &target in ts {
        while t < target - 1e-12 {
            let dt = h.min(target - t);
            let k1 = f(t, &x);
            let xa: Vec<f64> = x.iter().zip(&k1).map(|(a, k)| a + 0.5 * dt * k).collect();
            let k2 = f(t + 0.5 * dt, &xa);
            let xb: Vec<f64> = x.iter().zip(&k2).map(|(a, k)| a + 0.5 * dt * k).collect();
            let k3 = f(t + 0.5 * dt, &xb);
            let xc: Vec<f64> = x.iter().zip(&k3).map(|(a, k)| a + dt * k).collect();
            let k4 = f(t + dt, &xc);
            for i in 0..x.len() {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += dt;
        }
        out.push(x.clone());
    }
    out
}
