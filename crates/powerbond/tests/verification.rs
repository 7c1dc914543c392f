//! Verification cases: each example model simulated and compared with its closed form.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/verification")
        .join(name)
}

fn system(name: &str, energy: bool) -> System {
    let model = powerbond::model::load(&example(name)).unwrap_or_else(|e| panic!("{e}"));
    compile(
        &model,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn opts(method: Method, t_end: f64, dt_out: f64, rtol: f64, atol: f64) -> SolverOptions {
    SolverOptions {
        method,
        rtol,
        atol: vec![atol],
        t0: 0.0,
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

/// max over the run of |sim - exact| / scale
fn max_err(r: &SimResult, col: &str, exact: impl Fn(f64) -> f64, scale: f64) -> f64 {
    let c = r.column(col).unwrap_or_else(|| panic!("no column {col}"));
    r.t.iter()
        .zip(&c)
        .map(|(&t, &v)| (v - exact(t)).abs() / scale)
        .fold(0.0, f64::max)
}

const STIFF: [Method; 3] = [Method::Bdf, Method::Esdirk, Method::Explicit];

#[test]
fn rc_discharge_matches_exponential_with_every_adaptive_method() {
    let sys = system("rc_discharge.toml", false);
    assert_eq!(sys.n_states(), 1);
    for m in STIFF {
        let r = run(&sys, &opts(m, 5.0, 0.01, 1e-10, 1e-12));
        let e = max_err(&r, "q", |t| (-t).exp(), 1.0);
        assert!(e < 1e-6, "{m}: max error {e}");
        let rel = (r.last("q").unwrap() / (-5.0f64).exp() - 1.0).abs();
        assert!(rel < 1e-6, "{m}: relative error at t = 5: {rel}");
        assert_eq!(r.t.len(), 501);
        assert_eq!(*r.t.last().unwrap(), 5.0);
    }
}

#[test]
fn rc_discharge_fixed_step_converges() {
    let sys = system("rc_discharge.toml", false);
    let r = run(
        &sys,
        &opts(
            Method::FixedStep {
                scheme: powerbond::solve::FixedScheme::Rk4,
                h: 1e-3,
            },
            5.0,
            0.01,
            1e-6,
            1e-9,
        ),
    );
    let rel = (r.last("q").unwrap() / (-5.0f64).exp() - 1.0).abs();
    assert!(rel < 1e-9, "rk4 relative error {rel}");
}

#[test]
fn rc_driven_by_a_constant_and_a_sine_flow_source() {
    let mut sys = system("rc_flow_source.toml", false);
    let r = run(&sys, &opts(Method::Bdf, 5.0, 0.01, 1e-10, 1e-12));
    let want = 3.0 - 2.0 * (-5.0f64).exp();
    let rel = (r.last("q").unwrap() / want - 1.0).abs();
    assert!(rel < 1e-6, "f = 3: q(5) relative error {rel}");
    sys.set_param("dc", 0.0).unwrap();
    sys.set_param("amp", 1.0).unwrap();
    let r = run(&sys, &opts(Method::Bdf, 5.0, 0.01, 1e-10, 1e-12));
    let want = 1.4 * (-5.0f64).exp() + (10.0f64.sin() - 2.0 * 10.0f64.cos()) / 5.0;
    let rel = (r.last("q").unwrap() / want - 1.0).abs();
    assert!(
        rel < 1e-6,
        "f = sin 2t: q(5) = {} want {want}, rel {rel}",
        r.last("q").unwrap()
    );
}

#[test]
fn series_and_parallel_rlc() {
    let w = 3f64.sqrt() / 2.0;
    let s3 = 3f64.sqrt();
    let a = move |t: f64| (-t / 2.0).exp() * ((w * t).cos() - s3 * (w * t).sin());
    let b = move |t: f64| (-t / 2.0).exp() * ((w * t).cos() + s3 * (w * t).sin());
    for m in STIFF {
        let par = run(
            &system("rlc_parallel.toml", false),
            &opts(m, 10.0, 0.01, 1e-10, 1e-12),
        );
        assert!(max_err(&par, "q", a, 1.0) < 1e-6, "{m} parallel q");
        assert!(max_err(&par, "p", b, 1.0) < 1e-6, "{m} parallel p");
        let ser = run(
            &system("rlc_series.toml", false),
            &opts(m, 10.0, 0.01, 1e-10, 1e-12),
        );
        assert!(max_err(&ser, "q", b, 1.0) < 1e-6, "{m} series q");
        assert!(max_err(&ser, "p", a, 1.0) < 1e-6, "{m} series p");
    }
}

#[test]
fn mass_spring_damper_step_response() {
    let sys = system("mass_spring_damper.toml", false);
    let (m, k, b, f, t0): (f64, f64, f64, f64, f64) = (2.0, 200.0, 4.0, 10.0, 0.5);
    let wn = (k / m).sqrt();
    let zeta = b / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let exact = move |t: f64| {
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
    for meth in STIFF {
        let r = run(&sys, &opts(meth, 5.0, 0.001, 1e-10, 1e-12));
        let e = max_err(&r, "x", exact, f / k);
        assert!(e < 1e-6, "{meth}: error relative to F/k: {e}");
        // settles at F/k
        let xl = r.last("x").unwrap();
        assert!((xl / (f / k) - 1.0).abs() < 1e-2, "{meth}: final {xl}");
    }
}

#[test]
fn undamped_oscillator_keeps_its_energy_for_100_periods() {
    let mut sys = system("mass_spring_damper.toml", true);
    sys.set_param("b", 0.0).unwrap();
    sys.set_param("F", 0.0).unwrap();
    sys.set_param("x0", 0.01).unwrap();
    let period = 2.0 * PI * (2.0f64 / 200.0).sqrt();
    let r = run(
        &sys,
        &opts(
            Method::Explicit,
            100.0 * period,
            period / 50.0,
            1e-12,
            1e-14,
        ),
    );
    let e = r.column("E_stored").unwrap();
    let e0 = 0.5 * 200.0 * 0.01 * 0.01;
    assert!((e[0] / e0 - 1.0).abs() < 1e-12);
    let drift = e.iter().map(|v| (v / e0 - 1.0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-6, "relative energy drift {drift}");
}

#[test]
fn two_rigid_masses_become_one_state() {
    let sys = system("two_masses.toml", false);
    assert_eq!(sys.n_states(), 1, "{:?}", sys.state_names());
    assert_eq!(sys.report.derivative, vec!["M2".to_string()]);
    let (m1, m2, b, f) = (2.0, 3.0, 10.0, 20.0);
    let exact = move |t: f64| f / b * (1.0 - (-b * t / (m1 + m2)).exp());
    let r = run(&sys, &opts(Method::Bdf, 3.0, 0.01, 1e-10, 1e-12));
    assert!(max_err(&r, "v", exact, f / b) < 1e-6);
    assert!(max_err(&r, "v2", exact, f / b) < 1e-6);
    // the eliminated mass still reports its momentum m2 v
    assert!(max_err(&r, "p2", move |t| m2 * exact(t), m2 * f / b) < 1e-6);
}

#[test]
fn gear_train_inertia_reflects_through_the_transformer() {
    let sys = system("gear_train.toml", false);
    assert_eq!(sys.n_states(), 1);
    let (tq, j1, j2, r, b) = (2.0, 0.01, 0.04, 3.0, 0.05);
    let jeq = j1 + r * r * j2;
    let w_ss = tq / (r * r * b);
    let exact = move |t: f64| w_ss * (1.0 - (-r * r * b * t / jeq).exp());
    let res = run(&sys, &opts(Method::Bdf, 20.0, 0.01, 1e-10, 1e-12));
    assert!(max_err(&res, "omega1", exact, w_ss) < 1e-6);
    assert!(max_err(&res, "omega2", move |t| r * exact(t), r * w_ss) < 1e-6);
    // power in equals power out at the TF at every output instant
    let pin = res.column("P_tf_in").unwrap();
    let pout = res.column("P_tf_out").unwrap();
    let scale = pin.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (a, b) in pin.iter().zip(&pout) {
        assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
    }
}

/// Step response of K / (a s^2 + c s + d) written as w_ss (1 - e^{st}(cos wd t - s/wd sin wd t)).
fn second_order_step(a: f64, c: f64, d: f64, gain: f64) -> impl Fn(f64) -> f64 {
    let w_ss = gain / d;
    let sigma = -c / (2.0 * a);
    let wd = (d / a - sigma * sigma).sqrt();
    assert!(wd.is_finite(), "underdamped case only");
    move |t: f64| w_ss * (1.0 - (sigma * t).exp() * ((wd * t).cos() - sigma / wd * (wd * t).sin()))
}

#[test]
fn dc_motor_speed_follows_its_transfer_function() {
    let sys = system("dc_motor.toml", false);
    let (v, ra, l, k, j, b) = (12.0, 1.2, 0.005, 0.05, 2e-5, 1e-5);
    let exact = second_order_step(l * j, l * b + ra * j, ra * b + k * k, k * v);
    let w_ss = k * v / (ra * b + k * k);
    let r = run(&sys, &opts(Method::Bdf, 1.0, 0.001, 1e-10, 1e-12));
    assert!(max_err(&r, "omega", &exact, w_ss) < 1e-6);
    assert!((r.last("omega").unwrap() / w_ss - 1.0).abs() < 1e-6);
}

#[test]
fn dc_motor_compliance_adds_k2c_to_the_inductance() {
    let sys = system("dc_motor_compliance.toml", false);
    assert_eq!(sys.n_states(), 2, "{:?}", sys.state_names());
    assert_eq!(sys.report.derivative, vec!["Cs1".to_string()]);
    let (v, ra, l, k, c, j, b) = (12.0, 1.2, 0.005, 0.05, 2.0, 2e-5, 1e-5);
    let leff = l + k * k * c;
    let exact = second_order_step(leff * j, leff * b + ra * j, ra * b + k * k, k * v);
    let w_ss = k * v / (ra * b + k * k);
    let r = run(&sys, &opts(Method::Bdf, 0.2, 0.0005, 1e-10, 1e-12));
    assert!(max_err(&r, "omega", &exact, w_ss) < 1e-6);
}

#[test]
fn resistor_loop_is_solved_exactly() {
    let sys = system("rr_loop.toml", false);
    assert!(
        sys.report.loops.iter().any(|l| !l.derivative),
        "an algebraic loop is reported"
    );
    let r = run(&sys, &opts(Method::Bdf, 3.0, 0.01, 1e-10, 1e-12));
    let p3 = -10.0 * (-1.5f64).exp() * 1.5f64.sin();
    let q3 = 10.0 * (-1.5f64).exp() * 1.5f64.cos();
    assert!((r.last("p").unwrap() / p3 - 1.0).abs() < 1e-6);
    assert!((r.last("q").unwrap() / q3 - 1.0).abs() < 1e-6);
    let pe = |t: f64| -10.0 * (-t / 2.0).exp() * (t / 2.0).sin();
    assert!(max_err(&r, "p", pe, 10.0) < 1e-6);
}

#[test]
fn hydraulic_cylinder_steady_state_and_natural_frequency() {
    let sys = system("hydraulic_cylinder.toml", false);
    let (q, v, beta, a, m, b) = (1.0 / 60_000.0, 0.5e-3, 1.5e9, 20e-4, 100.0, 20_000.0);
    let c = v / beta;
    // C m s^2 + C b s + A^2 acting on v; steady v = Q/A
    let exact = second_order_step(c * m, c * b, a * a, q * a);
    let wn = a * (beta / (v * m)).sqrt();
    assert!((wn - (a * a / (c * m)).sqrt()).abs() < 1e-9 * wn);
    let r = run(&sys, &opts(Method::Bdf, 0.5, 0.0005, 1e-10, 1e-14));
    assert!(max_err(&r, "v", &exact, q / a) < 1e-6);
    assert!((r.last("v").unwrap() / (q / a) - 1.0).abs() < 1e-6);
    assert!((r.last("P").unwrap() / (b * q / (a * a)) - 1.0).abs() < 1e-6);
}

#[test]
fn tank_drains_with_sqrt_h_falling_linearly() {
    let sys = system("tank_orifice.toml", false);
    let (area, rho, g, h0, k): (f64, f64, f64, f64, f64) = (0.5, 1000.0, 9.81, 2.0, 2e-4);
    let rate = k * (rho * g).sqrt() / (2.0 * area);
    let t_empty = h0.sqrt() / rate;
    let r = run(&sys, &opts(Method::Bdf, 100.0, 0.1, 1e-10, 1e-12));
    let h = r.column("h").unwrap();
    for (&t, &hv) in r.t.iter().zip(&h) {
        if t < t_empty - 2.0 {
            let want = h0.sqrt() - rate * t;
            assert!(
                (hv.sqrt() - want).abs() < 1e-6 * h0.sqrt(),
                "t = {t}: sqrt h {} want {want}",
                hv.sqrt()
            );
        }
        assert!(hv > -1e-9, "level went negative: {hv} at t = {t}");
    }
    assert!(h.last().unwrap().abs() < 1e-6, "empty at the end");
}

#[test]
fn conservative_graph_keeps_stored_energy_and_balance_closes() {
    // LC on a 0-junction, built in code: no source, no R.
    let mut spec = powerbond::model::ModelSpec::new("lc");
    spec.param("L", 0.5).param("C", 2.0);
    spec.element("J", "0", &[]);
    spec.element("L1", "I", &[("I", "L".into()), ("p0", 1.0.into())]);
    spec.element("C1", "C", &[("C", "C".into()), ("q0", 0.3.into())]);
    spec.bond("J", "L1").bond("J", "C1");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile(
        &model,
        &CompileOptions {
            energy: true,
            ..Default::default()
        },
    )
    .unwrap();
    let r = run(&sys, &opts(Method::Explicit, 50.0, 0.05, 1e-12, 1e-14));
    let e = r.column("E_stored").unwrap();
    let e0 = 1.0 / (2.0 * 0.5) + 0.3 * 0.3 / (2.0 * 2.0);
    assert!((e[0] - e0).abs() < 1e-15);
    for v in &e {
        assert!((v / e0 - 1.0).abs() < 1e-7, "{v}");
    }
    // With a source and a resistor the balance E_stored - E0 - E_in + E_diss closes.
    let sys = system("rlc_series.toml", true);
    let mut sys = sys;
    sys.set_param("V", 2.0).unwrap();
    let r = run(&sys, &opts(Method::Bdf, 10.0, 0.01, 1e-10, 1e-12));
    let res = r.column("E_residual").unwrap();
    let ein = r.column("E_in").unwrap();
    assert!(ein.last().unwrap().abs() > 1.0, "the source did work");
    for v in res {
        assert!(v.abs() < 1e-7, "balance residual {v}");
    }
}

#[test]
fn nonlinear_loop_of_two_orifices_is_solved_by_newton() {
    let sys = system("tank_two_orifices.toml", false);
    assert!(
        sys.report.loops.iter().any(|l| l.newton),
        "{:?}",
        sys.report.loops
    );
    let (area, rho, g, h0, k1, k2): (f64, f64, f64, f64, f64, f64) =
        (0.5, 1000.0, 9.81, 2.0, 2e-4, 3e-4);
    let keff = 1.0 / (1.0 / (k1 * k1) + 1.0 / (k2 * k2)).sqrt();
    let rate = keff * (rho * g).sqrt() / (2.0 * area);
    let t_empty = h0.sqrt() / rate;
    for m in [Method::Bdf, Method::Esdirk, Method::Explicit] {
        let r = run(&sys, &opts(m, 100.0, 0.1, 1e-10, 1e-12));
        let h = r.column("h").unwrap();
        for (&t, &hv) in r.t.iter().zip(&h) {
            if t < t_empty - 2.0 {
                let want = h0.sqrt() - rate * t;
                assert!(
                    (hv.sqrt() - want).abs() < 1e-6 * h0.sqrt(),
                    "{m} t = {t}: sqrt h {} want {want}",
                    hv.sqrt()
                );
            }
        }
        // the pressure between the orifices divides the drop as 1/K^2
        let p_mid = r.column("p_mid").unwrap();
        let p_tank = h[10] * rho * g;
        let want = p_tank * (1.0 / (k2 * k2)) / (1.0 / (k1 * k1) + 1.0 / (k2 * k2));
        assert!(
            (p_mid[10] / want - 1.0).abs() < 1e-6,
            "{} vs {want}",
            p_mid[10]
        );
    }
}

#[test]
fn nonlinear_loop_without_solution_reports_time_and_elements() {
    // O2 always passes at least 0.01 - K2 m^3/s but O1 never more than K1: no solution.
    let text = std::fs::read_to_string(example("tank_two_orifices.toml"))
        .unwrap()
        .replace(
            "O1   = { type = \"R\", flow = \"K1 * sroot(e, dp_reg)\" }",
            "O1   = { type = \"R\", flow = \"K1 * tanh(e / 1[Pa])\" }",
        )
        .replace(
            "O2   = { type = \"R\", flow = \"K2 * sroot(e, dp_reg)\" }",
            "O2   = { type = \"R\", flow = \"0.01[m^3/s] + K2 * tanh(e / 1[Pa])\" }",
        );
    assert!(text.contains("tanh"));
    let model = powerbond::model::load_str("broken.toml", &text).unwrap();
    // No solution at the initial point already: an error of the compilation (issue #20
    // item 8), naming the loop and the time.
    let err = match compile(&model, &CompileOptions::default()) {
        Err(e) => e.to_string(),
        Ok(sys) => {
            let r = simulate(&sys, &opts(Method::Bdf, 100.0, 0.1, 1e-8, 1e-10));
            r.error.expect("the run must fail").to_string()
        }
    };
    assert!(err.contains("did not converge"), "{err}");
    assert!(err.contains("O1") && err.contains("O2"), "{err}");
    assert!(err.contains("t = "), "{err}");
}
