//! The `pid` controller and the reference generators against closed forms.

use powerbond::compile::{compile, System};
use powerbond::model::{build, ErrorKind, ModelSpec, Spanned};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{Method, SolverOptions};
use std::f64::consts::PI;

fn sp(s: &str) -> Spanned {
    s.into()
}

fn system(spec: &ModelSpec) -> System {
    let model = build(spec).unwrap_or_else(|e| panic!("{e}"));
    compile(&model, &Default::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn run(spec: &ModelSpec, t_end: f64, dt_out: f64) -> SimResult {
    let sys = system(spec);
    let r = simulate(
        &sys,
        &SolverOptions {
            method: Method::Bdf,
            rtol: 1e-10,
            atol: vec![1e-12],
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

fn col(r: &SimResult, name: &str) -> Vec<f64> {
    r.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// max over the output instants (t >= from) of |sim - exact| (instants where `exact` is NaN
/// are skipped)
fn max_err(r: &SimResult, name: &str, from: f64, exact: impl Fn(f64) -> f64) -> f64 {
    r.t.iter()
        .zip(col(r, name))
        .filter(|(&t, _)| t >= from)
        .filter_map(|(&t, v)| {
            let x = exact(t);
            (!x.is_nan()).then(|| (v - x).abs())
        })
        .fold(0.0, f64::max)
}

/// A pid `ctl` on the plant `y' = u` (an integrator block `plant`).
fn integrator_loop(r: &str, pid: &[(&str, &str)]) -> ModelSpec {
    let mut fields: Vec<(&str, Spanned)> = vec![("r", sp(r)), ("y", sp("plant"))];
    fields.extend(pid.iter().map(|(k, v)| (*k, sp(v))));
    let mut s = ModelSpec::new("t");
    s.component("ctl", "pid", &fields).block(
        "plant",
        "integrator",
        &[("input", sp("ctl.u")), ("k", sp("1 m/s"))],
    );
    for o in [
        "u", "u_raw", "e", "e_dot_f", "r_dot_f", "r_ddot_f", "integral",
    ] {
        s.output(o, &format!("ctl.{o}"));
    }
    s.output("y", "plant");
    s
}

#[test]
fn p_control_of_an_integrator_plant_is_a_first_order_lag() {
    let kp = 2.0;
    let r0 = 0.1;
    let spec = integrator_loop(
        "0.1",
        &[
            ("K_p", "2 1/m"),
            ("K_v", "0 s/m"),
            ("u_max", "100"),
            ("u_min", "-100"),
            ("r0", "0.1 m"),
        ],
    );
    let r = run(&spec, 3.0, 0.01);
    let ey = max_err(&r, "y", 0.0, |t| r0 * (1.0 - (-kp * t).exp()));
    assert!(ey < 1e-8, "y error {ey}");
    let eu = max_err(&r, "u", 0.0, |t| kp * r0 * (-kp * t).exp());
    assert!(eu < 1e-8, "u error {eu}");
    let ee = max_err(&r, "e", 0.0, |t| r0 * (-kp * t).exp());
    assert!(ee < 1e-8, "e error {ee}");
    // No feedforward from a constant reference when r0 is right.
    let ev = max_err(&r, "r_dot_f", 0.0, |_| 0.0);
    assert!(ev < 1e-12, "r_dot_f {ev}");
}

#[test]
fn filtered_derivative_of_a_ramp_converges_with_t_f() {
    let (a, tf) = (0.3, 0.01);
    let mut s = ModelSpec::new("t");
    s.block("ref", "ramp", &[("slope", sp("0.3 m/s"))])
        .component(
            "ctl",
            "pid",
            &[
                ("r", sp("ref")),
                ("y", sp("0")),
                ("T_f", sp("10 ms")),
                ("K_p", sp("0 1/m")),
                ("K_d", sp("1 s/m")),
                ("K_v", sp("0 s/m")),
                ("u_max", sp("100")),
            ],
        )
        .output("r_dot_f", "ctl.r_dot_f")
        .output("r_ddot_f", "ctl.r_ddot_f")
        .output("e_dot_f", "ctl.e_dot_f")
        .output("u", "ctl.u");
    let r = run(&s, 0.1, 0.001);
    let first = |t: f64| a * (1.0 - (-t / tf).exp());
    let e1 = max_err(&r, "r_dot_f", 0.0, first);
    assert!(e1 < 1e-8, "r_dot_f error {e1}");
    let e2 = max_err(&r, "e_dot_f", 0.0, first);
    assert!(e2 < 1e-8, "e_dot_f error {e2}");
    // K_d = 1 s/m: u = e_dot_f
    let e3 = max_err(&r, "u", 0.0, first);
    assert!(e3 < 1e-8, "u error {e3}");
    // Second filter: r_ddot_f = a t exp(-t/T_f) / T_f^2 (the ramp's acceleration is an
    // impulse at t = 0 seen through 1/(T_f s + 1)^2).
    let e4 = max_err(&r, "r_ddot_f", 0.0, |t| a * t * (-t / tf).exp() / (tf * tf));
    assert!(e4 < 1e-6 * a / tf, "r_ddot_f error {e4}");
    // After 10 T_f the filtered derivative is within e^-10 of the slope.
    assert!((r.last("r_dot_f").unwrap() - a).abs() < 1e-4 * a);
}

/// u = K_v r_dot_f for a sine reference with the other gains 0.
fn feedforward_run(exact: bool) -> (SimResult, f64, f64, f64, f64) {
    let (amp, f, tf, kv) = (0.01, 20.0, 0.002, 2.5);
    let mut s = ModelSpec::new("t");
    s.component(
        "ref",
        "reference_sine",
        &[("amplitude", sp("10 mm")), ("frequency", sp("20 Hz"))],
    );
    let mut fields = vec![
        ("r", sp("ref.r")),
        ("y", sp("0")),
        ("K_p", sp("0 1/m")),
        ("K_v", sp("2.5 s/m")),
        ("u_max", sp("100")),
        ("u_min", sp("-100")),
    ];
    if exact {
        fields.push(("r_dot", sp("ref.r_dot")));
        fields.push(("r_ddot", sp("ref.r_ddot")));
    }
    s.component("ctl", "pid", &fields)
        .block("dummy", "integrator", &[("input", sp("0"))])
        .output("u", "ctl.u")
        .output("r_ddot_f", "ctl.r_ddot_f");
    (run(&s, 0.2, 0.0005), amp, f, tf, kv)
}

#[test]
fn velocity_feedforward_on_a_sine_has_the_gain_and_phase_of_the_filter() {
    let (r, amp, f, tf, kv) = feedforward_run(false);
    let w = 2.0 * PI * f;
    let g = 1.0 / (1.0 + (w * tf).powi(2)).sqrt();
    let ph = (w * tf).atan();
    // steady state of s/(T_f s + 1) on A sin(w t), plus the transient that makes it start at 0
    let ss = |t: f64| kv * amp * w * g * (w * t - ph).cos();
    let exact = |t: f64| ss(t) - ss(0.0) * (-t / tf).exp();
    let e = max_err(&r, "u", 0.0, exact);
    let scale = kv * amp * w;
    assert!(e < 1e-7 * scale, "u error {e} (amplitude {scale})");
    // Amplitude and phase over the last period.
    let u = col(&r, "u");
    let peak = u
        .iter()
        .zip(&r.t)
        .filter(|(_, &t)| t >= 0.15)
        .map(|(v, _)| v.abs())
        .fold(0.0, f64::max);
    assert!((peak / (scale * g) - 1.0).abs() < 1e-3, "peak {peak}");
    assert!(
        g < 0.97 && ph > 0.24,
        "the filter visibly lags: g {g}, phase {ph}"
    );
}

#[test]
fn exact_reference_derivatives_override_the_filter() {
    let (r, amp, f, _, kv) = feedforward_run(true);
    let w = 2.0 * PI * f;
    let e = max_err(&r, "u", 0.0, |t| kv * amp * w * (w * t).cos());
    assert!(e < 1e-9, "u error {e}");
    let e = max_err(&r, "r_ddot_f", 0.0, |t| -amp * w * w * (w * t).sin());
    assert!(e < 1e-8, "r_ddot_f error {e}");
}

/// r = 1 on y' = u with K_p = 10, K_i = 20, |u| <= 1.
fn windup_run(anti_windup: &str) -> SimResult {
    let spec = integrator_loop(
        "1",
        &[
            ("K_p", "10 1/m"),
            ("K_i", "20 1/(m*s)"),
            ("K_v", "0 s/m"),
            ("r0", "1 m"),
            ("anti_windup", anti_windup),
        ],
    );
    run(&spec, 6.0, 0.005)
}

#[test]
fn output_is_limited_and_anti_windup_stops_the_integral_while_saturated() {
    let aw = windup_run("1");
    let no = windup_run("0");
    for r in [&aw, &no] {
        for (&t, (u, ur)) in r.t.iter().zip(col(r, "u").iter().zip(col(r, "u_raw"))) {
            assert!((-1.0..=1.0).contains(u), "u = {u} at t = {t}");
            assert!((u - ur.clamp(-1.0, 1.0)).abs() < 1e-12);
        }
    }
    // Saturated until e = 0.1 (u_raw = K_p e = 1, the integral frozen at 0): y = t.
    let ey = max_err(&aw, "y", 0.0, |t| t.min(0.9));
    let sat: Vec<(f64, f64, f64)> =
        aw.t.iter()
            .zip(col(&aw, "y").into_iter().zip(col(&aw, "integral")))
            .filter(|(&t, _)| t <= 0.89)
            .map(|(&t, (y, i))| (t, y, i))
            .collect();
    for (t, y, i) in &sat {
        assert!(
            (y - t).abs() < 1e-8,
            "y = {y} at t = {t} while saturated ({ey})"
        );
        assert!(i.abs() < 1e-12, "integral {i} at t = {t} while saturated");
    }
    // Then linear: e'' + K_p e' + K_i e = 0 from e = 0.1, e' = -1 (real roots).
    let (s1, s2) = (-5.0 + 5f64.sqrt(), -5.0 - 5f64.sqrt());
    let c1 = (-1.0 - 0.1 * s2) / (s1 - s2);
    let c2 = 0.1 - c1;
    let ee = max_err(&aw, "e", 0.95, |t| {
        c1 * (s1 * (t - 0.9)).exp() + c2 * (s2 * (t - 0.9)).exp()
    });
    assert!(ee < 1e-6, "e after saturation: error {ee}");
    let over = |r: &SimResult| col(r, "y").into_iter().fold(f64::MIN, f64::max) - 1.0;
    let (o_aw, o_no) = (over(&aw), over(&no));
    assert!(o_aw < 0.02, "overshoot with anti-windup {o_aw}");
    assert!(o_no > 0.3, "overshoot without anti-windup {o_no}");
    // Without anti-windup the integral grows during saturation.
    let i_no = col(&no, "integral");
    let k = no.t.iter().position(|&t| t >= 0.85).unwrap();
    assert!(i_no[k] > 0.4, "integral without anti-windup {}", i_no[k]);
    // Both settle.
    assert!((aw.last("y").unwrap() - 1.0).abs() < 1e-4);
}

#[test]
fn reference_sine_and_step_match_their_closed_forms() {
    let (a, f, ph, off) = (0.02, 5.0, 0.3, 0.15);
    let w = 2.0 * PI * f;
    let mut s = ModelSpec::new("t");
    s.component(
        "ref",
        "reference_sine",
        &[
            ("amplitude", sp("2 cm")),
            ("frequency", sp("5 Hz")),
            ("phase", sp("0.3")),
            ("offset", sp("0.15 m")),
        ],
    )
    .component(
        "st",
        "reference_step",
        &[
            ("t0", sp("0.1 s")),
            ("before", sp("0.15 m")),
            ("after", sp("0.2 m")),
            ("t_rise", sp("0.2 s")),
        ],
    )
    .component(
        "ideal",
        "reference_step",
        &[("t0", sp("0.1 s")), ("after", sp("0.05 m"))],
    )
    .block("dummy", "integrator", &[("input", sp("0"))]);
    for o in ["r", "r_dot", "r_ddot"] {
        s.output(o, &format!("ref.{o}"));
        s.output(&format!("st_{o}"), &format!("st.{o}"));
        s.output(&format!("ideal_{o}"), &format!("ideal.{o}"));
    }
    let r = run(&s, 0.5, 0.001);
    let tol = 1e-12;
    let e = max_err(&r, "r", 0.0, |t| off + a * (w * t + ph).sin());
    assert!(e < tol, "r {e}");
    let e = max_err(&r, "r_dot", 0.0, |t| a * w * (w * t + ph).cos());
    assert!(e < tol * w, "r_dot {e}");
    let e = max_err(&r, "r_ddot", 0.0, |t| -a * w * w * (w * t + ph).sin());
    assert!(e < tol * w * w, "r_ddot {e}");
    // smoothstep
    let sf = |t: f64| ((t - 0.1) / 0.2).clamp(0.0, 1.0);
    let h = 0.05;
    let e = max_err(&r, "st_r", 0.0, |t| {
        let s = sf(t);
        0.15 + h * s * s * (3.0 - 2.0 * s)
    });
    assert!(e < tol, "step r {e}");
    let e = max_err(&r, "st_r_dot", 0.0, |t| {
        let s = sf(t);
        h * 6.0 * s * (1.0 - s) / 0.2
    });
    assert!(e < tol, "step r_dot {e}");
    let e = max_err(&r, "st_r_ddot", 0.0, |t| {
        // (the instants t0 and t0 + t_rise are on the jumps: either side is right)
        if (t - 0.1).abs() < 1e-9 || (t - 0.3).abs() < 1e-9 {
            f64::NAN
        } else if t > 0.1 && t < 0.3 {
            h * 6.0 * (1.0 - 2.0 * sf(t)) / 0.04
        } else {
            0.0
        }
    });
    assert!(e < 1e-9, "step r_ddot {e}");
    let e = max_err(&r, "ideal_r", 0.0, |t| if t > 0.1 { 0.05 } else { 0.0 });
    assert!(e < tol, "ideal step {e}");
    let e = max_err(&r, "ideal_r_dot", 0.0, |_| 0.0) + max_err(&r, "ideal_r_ddot", 0.0, |_| 0.0);
    assert!(e == 0.0, "ideal step derivatives {e}");
}

#[test]
fn missing_input_names_the_component_and_the_input() {
    let mut s = ModelSpec::new("t");
    s.component("ctl", "pid", &[("y", sp("0"))]).block(
        "dummy",
        "integrator",
        &[("input", sp("ctl.u"))],
    );
    let err = build(&s).expect_err("a pid without r must be rejected");
    assert_eq!(err.kind, ErrorKind::Missing);
    assert!(
        err.message.contains("'ctl'") && err.message.contains("'r'"),
        "{}",
        err.message
    );
    // A gain with a wrong unit is rejected too, naming the parameter.
    let mut s = ModelSpec::new("t");
    s.component(
        "ctl",
        "pid",
        &[("r", sp("0")), ("y", sp("0")), ("K_p", sp("40 s/m"))],
    );
    let err = build(&s).expect_err("K_p in s/m must be rejected");
    assert_eq!(err.kind, ErrorKind::Unit);
    assert!(err.message.contains("K_p"), "{}", err.message);
}
