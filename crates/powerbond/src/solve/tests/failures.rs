//! Failures and options: blow-up, NaN, limits, invalid options, method names, fixed-step orders.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use super::*;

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
