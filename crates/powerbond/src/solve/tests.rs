//! Tests of the solver against analytic answers.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use std::time::{Duration, Instant};

use super::*;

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

#[test]
fn event_located_on_ramp() {
    let sys = ramp_with_root();
    for m in all_methods() {
        let sol = solve(&sys, &[0.0], &opts(m, 1.0, 0.1, 1e-8, 1e-10));
        ok(&sol);
        assert_eq!(sol.events.len(), 1, "{m}: {:?}", sol.events);
        let (te, i) = sol.events[0];
        assert_eq!(i, 0);
        assert!((te - 0.5).abs() < 1e-9, "{m}: event at {te}");
        assert_eq!(sol.stats.events, 1);
        // x' = 1 is the same on both sides: recorded, no restart
        assert_eq!(sol.stats.restarts, 0, "{m}");
        let Some(last) = sol.x.last() else {
            panic!("no output")
        };
        assert!((last[0] - 1.0).abs() < 1e-9);
    }
}

#[test]
fn discontinuous_rhs_switch_located() {
    // x' = -1 while x > 0, -2 after: x = 1 - t, then -2 (t - 1)
    let sys = Sys::new(
        1,
        Box::new(|_, x, dx| dx[0] = if x[0] > 0.0 { -1.0 } else { -2.0 }),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = 0.0),
    )
    .with_roots(1, Box::new(|_, x, g| g[0] = x[0]));
    for m in all_methods() {
        let sol = solve(&sys, &[1.0], &opts(m, 2.0, 0.25, 1e-8, 1e-10));
        ok(&sol);
        assert_eq!(sol.events.len(), 1, "{m}: {:?}", sol.events);
        // a fixed step that straddles the switch sees the new slope in its late stages:
        // O(h) error there, so the fixed schemes get a tolerance of one step
        let tol = match m {
            Method::FixedStep { h, .. } => h,
            _ => 1e-6,
        };
        assert!((sol.events[0].0 - 1.0).abs() < tol, "{m}: {:?}", sol.events);
        // the slope jumps from -1 to -2: the integrator restarts there
        assert_eq!(sol.stats.restarts, 1, "{m}");
        let Some(last) = sol.x.last() else {
            panic!("no output")
        };
        assert!(
            (last[0] + 2.0).abs() < 2.0 * tol + 1e-6,
            "{m}: x(2) = {}",
            last[0]
        );
    }
}

#[test]
fn kink_is_recorded_without_restart_and_stays_accurate() {
    // x' = -|x - 0.5| (continuous, kinked at x = 0.5) from x = 1: x - 0.5 = 0.5 / (1 + t/2)
    // never reaches 0.5, so add a drive: x' = -1 - |x - 0.5|, exact piecewise solution
    //   x > 0.5: x - 0.5 = e^{-t} (0.5 + 1) - 1  -> crosses 0.5 at t* = ln 1.5
    //   x < 0.5: x - 0.5 = 1 - e^{t - t*}
    let sys = Sys::new(
        1,
        Box::new(|_, x, dx| dx[0] = -1.0 - (x[0] - 0.5).abs()),
        vec![(0, 0)],
        Box::new(|_, x, v| v[0] = -(x[0] - 0.5).signum()),
    )
    .with_roots(1, Box::new(|_, x, g| g[0] = x[0] - 0.5));
    let ts = 1.5f64.ln();
    let exact = |t: f64| {
        if t <= ts {
            0.5 + 1.5 * (-t).exp() - 1.0
        } else {
            0.5 + 1.0 - (t - ts).exp()
        }
    };
    for m in ADAPTIVE {
        let sol = solve(&sys, &[1.0], &opts(m, 1.0, 0.05, 1e-9, 1e-12));
        ok(&sol);
        assert_eq!(sol.events.len(), 1, "{m}: {:?}", sol.events);
        assert!((sol.events[0].0 - ts).abs() < 1e-6, "{m}: {:?}", sol.events);
        assert_eq!(
            sol.stats.restarts, 0,
            "{m}: a kink restarted the integrator"
        );
        for (t, x) in sol.t.iter().zip(&sol.x) {
            assert!((x[0] - exact(*t)).abs() < 1e-6, "{m}: x({t}) = {}", x[0]);
        }
    }
}

#[test]
fn time_event_restarts_only_where_the_rhs_jumps() {
    // x' = -x + a H(t - 0.3): a = 1 jumps at t = 0.3, a = 0 (the switch multiplied away)
    // does not; exact: x = e^{-t}, plus a (1 - e^{-(t - 0.3)}) after 0.3
    for a in [1.0, 0.0] {
        let mut sys = Sys::new(
            1,
            Box::new(move |t, x, dx| dx[0] = -x[0] + if t >= 0.3 { a } else { 0.0 }),
            vec![(0, 0)],
            Box::new(|_, _, v| v[0] = -1.0),
        );
        sys.tev = vec![0.3];
        let exact = |t: f64| {
            (-t).exp()
                + if t >= 0.3 {
                    a * (1.0 - (0.3 - t).exp())
                } else {
                    0.0
                }
        };
        for m in ADAPTIVE {
            let sol = solve(&sys, &[1.0], &opts(m, 1.0, 0.05, 1e-9, 1e-12));
            ok(&sol);
            let want = if a == 1.0 { 1 } else { 0 };
            assert_eq!(sol.stats.restarts, want, "{m}, a = {a}");
            for (t, x) in sol.t.iter().zip(&sol.x) {
                assert!(
                    (x[0] - exact(*t)).abs() < 1e-6,
                    "{m}, a = {a}: x({t}) = {}",
                    x[0]
                );
            }
        }
    }
}

#[test]
fn chattering_switch_terminates() {
    // x' = -sign(x): a sliding mode at x = 0 from t = 1 on
    let sys = Sys::new(
        1,
        Box::new(|_, x, dx| dx[0] = if x[0] > 0.0 { -1.0 } else { 1.0 }),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = 0.0),
    )
    .with_roots(1, Box::new(|_, x, g| g[0] = x[0]));
    for m in all_methods() {
        let mut o = opts(m, 2.0, 0.25, 1e-6, 1e-8);
        o.max_steps = 200_000;
        let started = Instant::now();
        let sol = solve(&sys, &[1.0], &o);
        assert!(started.elapsed() < Duration::from_secs(20));
        // RK4 with a step across the switch can settle near x = 0 without crossing it, so
        // the first-event check is for the adaptive methods only
        if !matches!(m, Method::FixedStep { .. }) {
            assert!(!sol.events.is_empty());
            assert!(
                (sol.events[0].0 - 1.0).abs() < 1e-6,
                "{m}: {:?}",
                sol.events
            );
        }
        match &sol.error {
            None
            | Some(SolveError::Chattering { .. })
            | Some(SolveError::Stalled { .. })
            | Some(SolveError::MaxSteps { .. })
            | Some(SolveError::ConvergenceFailure { .. })
            | Some(SolveError::StepSizeTooSmall { .. }) => {}
            Some(e) => panic!("{m}: unexpected {e}"),
        }
        assert!(
            sol.events.len() <= MAX_EVENT_BURST + 2,
            "{m}: {}",
            sol.events.len()
        );
        // whatever happened, what was output before t = 1 is right
        for (t, x) in sol.t.iter().zip(&sol.x) {
            if *t < 1.0 {
                assert!((x[0] - (1.0 - t)).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn time_event_heaviside() {
    let mut sys = Sys::new(
        1,
        Box::new(|t, _, dx| dx[0] = if t >= 1.0 { 1.0 } else { 0.0 }),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = 0.0),
    );
    sys.tev = vec![1.0, 5.0, f64::NAN];
    for m in all_methods() {
        let sol = solve(&sys, &[0.0], &opts(m, 2.0, 0.3, 1e-8, 1e-10));
        ok(&sol);
        let Some(last) = sol.x.last() else {
            panic!("no output")
        };
        assert!((last[0] - 1.0).abs() < 1e-9, "{m}: x(2) = {}", last[0]);
        assert_eq!(sol.t.last(), Some(&2.0));
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let exact = (t - 1.0).max(0.0);
            assert!((x[0] - exact).abs() < 1e-9, "{m}: x({t}) = {}", x[0]);
        }
    }
}

#[test]
fn output_grid_is_exact() {
    let sys = decay(1.0);
    for (t0, t_end, dt) in [
        (0.1, 1.05, 0.1),
        (0.0, 1.1, 0.1),
        (-3.0, 7.0, 0.7),
        (0.0, 1e-3, 1.0),
    ] {
        let mut o = opts(Method::Bdf, t_end, dt, 1e-6, 1e-9);
        o.t0 = t0;
        let sol = solve(&sys, &[1.0], &o);
        ok(&sol);
        assert_eq!(sol.t.len(), sol.x.len());
        assert_eq!(sol.t[0], t0);
        assert_eq!(sol.t.last(), Some(&t_end));
        let m = sol.t.len() - 1;
        for k in 0..m {
            assert_eq!(sol.t[k], t0 + k as f64 * dt);
        }
        assert!(sol.t.windows(2).all(|w| w[1] > w[0]));
        // no grid point left out before t_end
        assert!(sol.t[m] - sol.t[m.saturating_sub(1)] <= dt * (1.0 + 1e-9) || m == 0);
    }
}

#[test]
fn blow_up_reports_error_keeps_output() {
    let sys = Sys::new(
        1,
        Box::new(|_, x, dx| dx[0] = x[0] * x[0]),
        vec![(0, 0)],
        Box::new(|_, x, v| v[0] = 2.0 * x[0]),
    );
    for m in ADAPTIVE {
        let sol = solve(&sys, &[1.0], &opts(m, 2.0, 0.01, 1e-8, 1e-10));
        // at a finite tolerance the last accepted step can land a little past the pole
        // (observed: up to 5e-7 for ESDIRK34, 1e-8 for Tsit45 at rtol 1e-8)
        let t_max = 1.0 + 1e-5;
        let Some(e) = &sol.error else {
            panic!("{m}: no error")
        };
        let t = match e {
            SolveError::StepSizeTooSmall { t, .. }
            | SolveError::NonFinite { t, .. }
            | SolveError::ConvergenceFailure { t }
            | SolveError::Integrator { t, .. } => *t,
            other => panic!("{m}: {other}"),
        };
        assert!((0.99..=t_max).contains(&t), "{m}: {e}");
        let Some(&t_last) = sol.t.last() else {
            panic!("no output")
        };
        assert!(
            (0.98..=t_max).contains(&t_last),
            "{m}: last output {t_last}"
        );
        for (t, x) in sol.t.iter().zip(&sol.x) {
            if *t < 0.9 {
                let exact = 1.0 / (1.0 - t);
                assert!((x[0] - exact).abs() / exact < 1e-3, "{m}: t={t}");
            }
        }
    }
}

#[test]
fn nan_in_rhs_is_nonfinite() {
    let sys = Sys::new(
        2,
        Box::new(|t, x, dx| {
            dx[0] = -x[0];
            dx[1] = if t > 0.5 { f64::NAN } else { 1.0 };
        }),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = -1.0),
    );
    for m in all_methods() {
        let sol = solve(&sys, &[1.0, 0.0], &opts(m, 1.0, 0.1, 1e-6, 1e-9));
        match sol.error {
            Some(SolveError::NonFinite { t, index }) => {
                assert_eq!(index, 1, "{m}");
                assert!((0.49..=0.6).contains(&t), "{m}: t = {t}");
            }
            other => panic!("{m}: expected NonFinite, got {other:?}"),
        }
        assert!(sol.t.len() >= 5, "{m}: output before 0.5 kept");
        assert!(sol.x.iter().flatten().all(|v| v.is_finite()));
    }
}

#[test]
fn max_steps_and_wall_clock() {
    let sys = oscillator();
    for m in all_methods() {
        let mut o = opts(m, 100.0, 1.0, 1e-8, 1e-10);
        o.max_steps = 10;
        let sol = solve(&sys, &[1.0, 0.0], &o);
        assert!(
            matches!(sol.error, Some(SolveError::MaxSteps { steps: 10, .. })),
            "{m}: {:?}",
            sol.error
        );
        assert_eq!(sol.stats.steps, 10);
    }
    let slow = Sys::new(
        1,
        Box::new(|_, x, dx| {
            std::thread::sleep(Duration::from_millis(1));
            dx[0] = -x[0];
        }),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = -1.0),
    );
    for m in [
        Method::Bdf,
        Method::FixedStep {
            scheme: FixedScheme::Rk4,
            h: 1e-4,
        },
    ] {
        let mut o = opts(m, 1e3, 1.0, 1e-10, 1e-12);
        o.wall_clock_limit = Some(Duration::from_millis(50));
        let started = Instant::now();
        let sol = solve(&slow, &[1.0], &o);
        assert!(started.elapsed() < Duration::from_secs(2));
        assert!(
            matches!(sol.error, Some(SolveError::WallClockLimit { .. })),
            "{m}: {:?}",
            sol.error
        );
    }
}

#[test]
fn invalid_options_are_errors() {
    let sys = decay(1.0);
    let base = opts(Method::Bdf, 1.0, 0.1, 1e-6, 1e-9);
    let cases: Vec<(SolverOptions, Vec<f64>)> = vec![
        (
            SolverOptions {
                rtol: 0.0,
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                rtol: f64::NAN,
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                t_end: 0.0,
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                dt_out: 0.0,
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                dt_out: -1.0,
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                atol: vec![1e-9, 1e-9],
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                atol: vec![],
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                atol: vec![-1.0],
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                h_max: Some(0.0),
                ..base.clone()
            },
            vec![1.0],
        ),
        (
            SolverOptions {
                method: Method::FixedStep {
                    scheme: FixedScheme::Rk4,
                    h: -1.0,
                },
                ..base.clone()
            },
            vec![1.0],
        ),
        (base.clone(), vec![1.0, 2.0]),
        (base.clone(), vec![f64::NAN]),
    ];
    for (o, x0) in cases {
        let sol = solve(&sys, &x0, &o);
        assert!(
            matches!(sol.error, Some(SolveError::InvalidOptions(_))),
            "{o:?} {x0:?}: {:?}",
            sol.error
        );
        assert!(sol.t.is_empty());
    }
    // a malformed Jacobian pattern
    let bad = Sys::new(
        2,
        Box::new(|_, _, dx| dx.fill(0.0)),
        vec![(0, 1), (0, 0)],
        Box::new(|_, _, v| v.fill(0.0)),
    );
    let sol = solve(&bad, &[0.0, 0.0], &base);
    assert!(matches!(sol.error, Some(SolveError::InvalidPattern(_))));
    let bad = Sys::new(
        1,
        Box::new(|_, _, dx| dx.fill(0.0)),
        vec![(3, 0)],
        Box::new(|_, _, v| v.fill(0.0)),
    );
    assert!(matches!(
        solve(&bad, &[0.0], &base).error,
        Some(SolveError::InvalidPattern(_))
    ));
}

#[test]
fn method_from_str() {
    assert_eq!("auto".parse::<Method>(), Ok(Method::Auto));
    assert_eq!("BDF".parse::<Method>(), Ok(Method::Bdf));
    assert_eq!("esdirk".parse::<Method>(), Ok(Method::Esdirk));
    assert_eq!("tr-bdf2".parse::<Method>(), Ok(Method::TrBdf2));
    assert_eq!("rk45".parse::<Method>(), Ok(Method::Explicit));
    assert_eq!("explicit".parse::<Method>(), Ok(Method::Explicit));
    assert_eq!(
        "fixed-rosenbrock:1e-4".parse::<Method>(),
        Ok(Method::FixedStep {
            scheme: FixedScheme::LinearlyImplicitEuler,
            h: 1e-4
        })
    );
    assert_eq!(
        "rk4:0.5".parse::<Method>(),
        Ok(Method::FixedStep {
            scheme: FixedScheme::Rk4,
            h: 0.5
        })
    );
    for bad in [
        "", "euler", "rk4", "rk4:", "rk4:-1", "rk4:abc", "bdf:1e-3", "rk4:inf",
    ] {
        let Err(e) = bad.parse::<Method>() else {
            panic!("'{bad}' parsed")
        };
        assert!(matches!(e, SolveError::InvalidOptions(_)));
    }
    let Err(e) = "euler".parse::<Method>() else {
        panic!()
    };
    assert!(e.to_string().contains("bdf") && e.to_string().contains("rk4:<h>"));
    for m in all_methods() {
        assert_eq!(m.to_string().parse::<Method>(), Ok(m));
    }
}

#[test]
fn error_messages_name_time() {
    let e = SolveError::StepSizeTooSmall {
        t: 0.0123,
        h: 1.2e-15,
    };
    assert_eq!(
        e.to_string(),
        "step size 1.200e-15 s too small at t = 0.0123 s"
    );
    let e = SolveError::NonFinite { t: 0.5, index: 3 };
    assert!(e.to_string().contains("state 3") && e.to_string().contains("t = 0.5"));
}

/// Fixed-step convergence order: halving h divides the error by about 2^p.
#[test]
fn fixed_step_orders() {
    // non-autonomous: x' = -x + sin(t), x(0) = 1
    let sys = Sys::new(
        1,
        Box::new(|t, x, dx| dx[0] = -x[0] + t.sin()),
        vec![(0, 0)],
        Box::new(|_, _, v| v[0] = -1.0),
    );
    let exact = |t: f64| 1.5 * (-t).exp() + 0.5 * (t.sin() - t.cos());
    for (scheme, p, h0) in [
        (FixedScheme::LinearlyImplicitEuler, 1.0, 0.02),
        (FixedScheme::Rk4, 4.0, 0.05),
    ] {
        let errs: Vec<f64> = (0..4)
            .map(|k| {
                let h = h0 / 2f64.powi(k);
                let sol = solve(
                    &sys,
                    &[1.0],
                    &opts(Method::FixedStep { scheme, h }, 2.0, 1.0, 1e-6, 1e-9),
                );
                ok(&sol);
                let Some(last) = sol.x.last() else {
                    panic!("no output")
                };
                (last[0] - exact(2.0)).abs()
            })
            .collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - p).abs() < 0.3,
                "{scheme:?}: order {order} from {errs:?}"
            );
        }
    }
}

/// The figures in docs/solvers.md:
/// `cargo test --release -p powerbond --lib solve::tests::benchmark -- --ignored --nocapture`
#[test]
#[ignore]
fn benchmark() {
    let cases: Vec<(&str, Sys, Vec<f64>, f64, f64, f64)> = vec![
        (
            "robertson t=40",
            robertson(),
            vec![1.0, 0.0, 0.0],
            40.0,
            1e-6,
            1e-10,
        ),
        (
            "van der pol mu=1000",
            van_der_pol(1000.0),
            vec![2.0, 0.0],
            3000.0,
            1e-6,
            1e-8,
        ),
        ("chain n=100", chain(100), vec![0.0; 100], 1.0, 1e-6, 1e-10),
        (
            "oscillator 100 periods",
            oscillator(),
            vec![1.0, 0.0],
            200.0 * std::f64::consts::PI,
            1e-8,
            1e-10,
        ),
    ];
    println!("| problem | method | steps | rejected | rhs | jac | LU | wall ms |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, sys, x0, t_end, rtol, atol) in &cases {
        for m in [
            Method::Bdf,
            Method::Esdirk,
            Method::TrBdf2,
            Method::Explicit,
        ] {
            let mut o = opts(m, *t_end, *t_end / 100.0, *rtol, *atol);
            o.max_steps = 2_000_000;
            o.wall_clock_limit = Some(Duration::from_secs(20));
            let started = Instant::now();
            let sol = solve(sys, x0, &o);
            let ms = started.elapsed().as_secs_f64() * 1e3;
            let s = &sol.stats;
            let err = sol.error.map(|e| format!(" ({e})")).unwrap_or_default();
            println!(
                "| {name} | {m} | {} | {} | {} | {} | {} | {ms:.1}{err} |",
                s.steps, s.rejected_steps, s.rhs_evals, s.jac_evals, s.lu_factorizations
            );
        }
    }
}
