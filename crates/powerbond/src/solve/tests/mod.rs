//! Tests of the solver against analytic answers.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use std::time::{Duration, Instant};

use super::*;

mod events;
mod failures;

type F = Box<dyn Fn(f64, &[f64], &mut [f64])>;

/// A closure-built test system.
struct Sys {
    n: usize,
    f: F,
    pat: Vec<(usize, usize)>,
    j: F,
    nr: usize,
    g: F,
    tev: Vec<f64>,
}

impl Sys {
    fn new(n: usize, f: F, pat: Vec<(usize, usize)>, j: F) -> Self {
        Sys {
            n,
            f,
            pat,
            j,
            nr: 0,
            g: Box::new(|_, _, _| {}),
            tev: Vec::new(),
        }
    }
    fn with_roots(mut self, nr: usize, g: F) -> Self {
        self.nr = nr;
        self.g = g;
        self
    }
}

impl OdeSystem for Sys {
    fn n_states(&self) -> usize {
        self.n
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        (self.f)(t, x, dx)
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.pat.clone()
    }
    fn jacobian(&self, t: f64, x: &[f64], v: &mut [f64]) {
        (self.j)(t, x, v)
    }
    fn n_roots(&self) -> usize {
        self.nr
    }
    fn roots(&self, t: f64, x: &[f64], g: &mut [f64]) {
        (self.g)(t, x, g)
    }
    fn time_events(&self, _t0: f64, _t_end: f64) -> Vec<f64> {
        self.tev.clone()
    }
}

const ADAPTIVE: [Method; 4] = [
    Method::Bdf,
    Method::Esdirk,
    Method::TrBdf2,
    Method::Explicit,
];

fn opts(method: Method, t_end: f64, dt_out: f64, rtol: f64, atol: f64) -> SolverOptions {
    SolverOptions {
        method,
        rtol,
        atol: vec![atol],
        t_end,
        dt_out,
        ..Default::default()
    }
}

fn ok(sol: &Solution) {
    assert!(
        sol.error.is_none(),
        "{:?} failed: {:?}",
        sol.method,
        sol.error
    );
}

fn decay(k: f64) -> Sys {
    Sys::new(
        1,
        Box::new(move |_, x, dx| dx[0] = -k * x[0]),
        vec![(0, 0)],
        Box::new(move |_, _, v| v[0] = -k),
    )
}

fn oscillator() -> Sys {
    Sys::new(
        2,
        Box::new(|_, x, dx| {
            dx[0] = x[1];
            dx[1] = -x[0];
        }),
        vec![(1, 0), (0, 1)],
        Box::new(|_, _, v| {
            v[0] = -1.0;
            v[1] = 1.0;
        }),
    )
}

fn robertson() -> Sys {
    Sys::new(
        3,
        Box::new(|_, y, dy| {
            dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
            dy[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
            dy[2] = 3e7 * y[1] * y[1];
        }),
        vec![(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (0, 2), (1, 2)],
        Box::new(|_, y, v| {
            v[0] = -0.04;
            v[1] = 0.04;
            v[2] = 1e4 * y[2];
            v[3] = -1e4 * y[2] - 6e7 * y[1];
            v[4] = 6e7 * y[1];
            v[5] = 1e4 * y[1];
            v[6] = -1e4 * y[1];
        }),
    )
}

fn van_der_pol(mu: f64) -> Sys {
    Sys::new(
        2,
        Box::new(move |_, x, dx| {
            dx[0] = x[1];
            dx[1] = mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
        }),
        vec![(1, 0), (0, 1), (1, 1)],
        Box::new(move |_, x, v| {
            v[0] = -2.0 * mu * x[0] * x[1] - 1.0;
            v[1] = 1.0;
            v[2] = mu * (1.0 - x[0] * x[0]);
        }),
    )
}

/// x_i' = -k_i x_i + x_{i-1}, k_i from 1 to 1e5 (log-spaced), a stiff lower-bidiagonal chain.
fn chain(n: usize) -> Sys {
    let k: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(5.0 * i as f64 / (n - 1) as f64))
        .collect();
    let k2 = k.clone();
    let mut pat = Vec::new();
    for c in 0..n {
        pat.push((c, c));
        if c + 1 < n {
            pat.push((c + 1, c));
        }
    }
    Sys::new(
        n,
        Box::new(move |_, x, dx| {
            for i in 0..x.len() {
                dx[i] = -k[i] * x[i] + if i > 0 { x[i - 1] } else { 1.0 };
            }
        }),
        pat,
        Box::new(move |_, _, v| {
            let n = k2.len();
            let mut m = 0;
            for c in 0..n {
                v[m] = -k2[c];
                m += 1;
                if c + 1 < n {
                    v[m] = 1.0;
                    m += 1;
                }
            }
        }),
    )
}

#[test]
fn exponential_decay_every_method() {
    let k = 2.0;
    let sys = decay(k);
    let mut methods: Vec<Method> = ADAPTIVE.to_vec();
    methods.push(Method::Auto);
    methods.push(Method::FixedStep {
        scheme: FixedScheme::Rk4,
        h: 1e-3,
    });
    methods.push(Method::FixedStep {
        scheme: FixedScheme::LinearlyImplicitEuler,
        h: 4e-7,
    });
    for m in methods {
        // TR-BDF2 (our extra, second order) accumulates slightly more global error
        let rtol = if m == Method::TrBdf2 { 1e-9 } else { 1e-8 };
        let mut o = opts(m, 1.0, 0.1, rtol, 1e-12);
        o.max_steps = 5_000_000;
        let sol = solve(&sys, &[1.0], &o);
        ok(&sol);
        assert_eq!(sol.t.len(), 11);
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let exact = (-k * t).exp();
            let rel = (x[0] - exact).abs() / exact;
            assert!(rel <= 1e-6, "{m}: t={t} rel err {rel:e}");
        }
    }
}

#[test]
fn harmonic_oscillator_100_periods() {
    let sys = oscillator();
    let t_end = 200.0 * std::f64::consts::PI;
    for m in [Method::Bdf, Method::Esdirk, Method::Explicit, Method::Auto] {
        let sol = solve(&sys, &[1.0, 0.0], &opts(m, t_end, 0.5, 1e-9, 1e-12));
        ok(&sol);
        let mut max_err: f64 = 0.0;
        let mut max_drift: f64 = 0.0;
        for (t, x) in sol.t.iter().zip(&sol.x) {
            max_err = max_err
                .max((x[0] - t.cos()).abs())
                .max((x[1] + t.sin()).abs());
            max_drift = max_drift.max((x[0] * x[0] + x[1] * x[1] - 1.0).abs());
        }
        assert!(max_err < 1e-4, "{m}: state error {max_err:e}");
        assert!(max_drift < 1e-4, "{m}: energy drift {max_drift:e}");
    }
    assert_eq!(
        solve(
            &sys,
            &[1.0, 0.0],
            &opts(Method::Auto, t_end, 0.5, 1e-9, 1e-12)
        )
        .method,
        Method::Explicit
    );
}

#[test]
fn robertson_to_40() {
    let sys = robertson();
    for m in [Method::Bdf, Method::Esdirk, Method::TrBdf2] {
        let mut o = opts(m, 40.0, 1.0, 1e-6, 1e-10);
        o.atol = vec![1e-10, 1e-14, 1e-10];
        let sol = solve(&sys, &[1.0, 0.0, 0.0], &o);
        ok(&sol);
        let Some(last) = sol.x.last() else {
            panic!("no output")
        };
        let (y1, y3) = (0.7158270687, 0.2841637457);
        assert!((last[0] - y1).abs() / y1 < 1e-4, "{m}: y1 = {}", last[0]);
        assert!((last[2] - y3).abs() / y3 < 1e-4, "{m}: y3 = {}", last[2]);
        assert!(sol.stats.jac_evals > 0 && sol.stats.lu_factorizations > 0);
    }
}

#[test]
fn van_der_pol_mu_1000_bdf() {
    let sys = van_der_pol(1000.0);
    let sol = solve(
        &sys,
        &[2.0, 0.0],
        &opts(Method::Bdf, 3000.0, 10.0, 1e-6, 1e-8),
    );
    ok(&sol);
    assert!(sol.stats.steps < 5000, "steps {}", sol.stats.steps);
    // the limit cycle has period ~ (3 - 2 ln 2) mu = 1614: x stays in [-2.1, 2.1]
    assert!(sol.x.iter().all(|x| x[0].abs() < 2.1));
    // Auto sees it as stiff
    assert_eq!(
        choose_auto(
            &sys,
            &[2.0, 0.0],
            &opts(Method::Auto, 3000.0, 10.0, 1e-6, 1e-8)
        ),
        Method::Bdf
    );
}

#[test]
fn stiff_chain_sparse_equals_dense() {
    let n = 100;
    let sys = chain(n);
    let x0 = vec![0.0; n];
    for m in [
        Method::Bdf,
        Method::Esdirk,
        Method::FixedStep {
            scheme: FixedScheme::LinearlyImplicitEuler,
            h: 1e-3,
        },
    ] {
        let mut o = opts(m, 1.0, 0.1, 1e-8, 1e-12);
        o.linear_solver = LinearSolverKind::Sparse;
        let sp = solve(&sys, &x0, &o);
        o.linear_solver = LinearSolverKind::Dense;
        let de = solve(&sys, &x0, &o);
        ok(&sp);
        ok(&de);
        assert_eq!(sp.t, de.t);
        for (a, b) in sp.x.iter().zip(&de.x) {
            for (p, q) in a.iter().zip(b) {
                assert!((p - q).abs() <= 1e-9 * (1.0 + q.abs()), "{m}: {p} vs {q}");
            }
        }
        // first state: x0' = -x0 + 1 -> 1 - e^{-t} (tolerance of the method)
        let Some(last) = sp.x.last() else {
            panic!("no output")
        };
        let tol = if matches!(m, Method::FixedStep { .. }) {
            1e-3
        } else {
            1e-6
        };
        assert!(
            (last[0] - (1.0 - (-1.0f64).exp())).abs() < tol,
            "{m}: {}",
            last[0]
        );
    }
    assert_eq!(
        choose_auto(&sys, &x0, &opts(Method::Auto, 1.0, 0.1, 1e-6, 1e-9)),
        Method::Bdf
    );
}

fn ramp_with_root() -> Sys {
    Sys::new(
        1,
        Box::new(|_, _, dx| dx[0] = 1.0),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = 0.0),
    )
    .with_roots(1, Box::new(|_, x, g| g[0] = x[0] - 0.5))
}

fn all_methods() -> Vec<Method> {
    let mut m = ADAPTIVE.to_vec();
    m.push(Method::FixedStep {
        scheme: FixedScheme::Rk4,
        h: 0.03,
    });
    m.push(Method::FixedStep {
        scheme: FixedScheme::LinearlyImplicitEuler,
        h: 0.03,
    });
    m
}
