//! Events, switches, kinks, time events and the output grid.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use super::*;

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
