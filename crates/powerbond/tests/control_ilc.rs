//! Drive iteration and its reference profile (issue #19 sections 2-3, docs/control.md):
//! the multisine's derivatives against finite differences and its spectrum against the
//! definition, the Fourier update against a plant whose response is known in closed
//! form, and an ilc experiment on a first-order lag that must converge.

use powerbond::control::ilc::{fourier, series, update, zero_phase_filter};
use powerbond::control::reference::{smooth_step_derivative, Multisine};
use powerbond::experiment::{read_experiment_str, run, FileSource};
use std::f64::consts::PI;

#[test]
fn multisine_derivatives_match_finite_differences_and_its_rms_velocity() {
    let m = Multisine::new(7, 1.0, 30.0, 5.0, 0.5, 0.05).unwrap();
    assert_eq!(m.omega.len(), 146); // harmonics 5..150 of 0.2 Hz
    let h = 1e-5;
    for &t in &[0.1, 0.37, 0.49, 2.0, 4.7] {
        for n in 0..6 {
            let fd = (m.derivative(n, t + h) - m.derivative(n, t - h)) / (2.0 * h);
            let exact = m.derivative(n + 1, t);
            let scale = m
                .omega
                .iter()
                .map(|w| w.powi(n as i32 + 1))
                .fold(0.0, f64::max)
                * 1e-3;
            assert!(
                (fd - exact).abs() < 1e-5 * scale,
                "t = {t}, order {}: {fd} vs {exact}",
                n + 1
            );
        }
    }
    // rest at both ends (all six derivatives), full profile in the middle
    for n in 0..=6 {
        assert_eq!(m.derivative(n, 0.0), 0.0);
        assert_eq!(m.derivative(n, 5.0), 0.0);
    }
    for n in 1..=6 {
        assert!(
            smooth_step_derivative(n, 0.0).abs() < 1e-9
                && smooth_step_derivative(n, 1.0).abs() < 1e-6
        );
    }
    assert!((smooth_step_derivative(0, 1.0) - 1.0).abs() < 1e-12);
    // RMS velocity of the un-faded sum over one period is v_rms
    let n = 50_000;
    let s: f64 = (0..n)
        .map(|i| m.sum_derivative(1, 5.0 * i as f64 / n as f64).powi(2))
        .sum();
    assert!(((s / n as f64).sqrt() - 0.05).abs() < 1e-6);
    // errors
    assert!(Multisine::new(1, 2.0, 1.0, 5.0, 0.5, 0.05).is_err());
    assert!(Multisine::new(1, 1.0, 2.0, 5.0, 3.0, 0.05)
        .unwrap_err()
        .contains("fade"));
}

#[test]
fn fourier_series_round_trip_and_exact_inverse_update() {
    let period = 2.0;
    let dt = 1e-3;
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * dt).collect();
    // a band-limited signal: mean, 1.5 Hz and 7 Hz
    let e: Vec<f64> = t
        .iter()
        .map(|&t| 0.1 + 0.3 * (2.0 * PI * 1.5 * t).cos() - 0.2 * (2.0 * PI * 7.0 * t + 0.4).sin())
        .collect();
    let c = fourier(&t, &e, 0.0, period, 40);
    for (i, &ti) in t.iter().enumerate().step_by(97) {
        assert!((series(&c, ti, 0.0, period) - e[i]).abs() < 1e-9);
    }
    // a first-order lag T(s) = 1 / (1 + s tau): one update with gain 1 and a filter far
    // above the band gives the input whose output is e (within the filter's 1e-8)
    let tau = 0.05;
    let t_k: Vec<(f64, f64)> = (0..=40)
        .map(|k| {
            let w = 2.0 * PI * k as f64 / period;
            let d = 1.0 + (w * tau).powi(2);
            (1.0 / d, -w * tau / d)
        })
        .collect();
    let mut u = vec![(0.0, 0.0); 41];
    update(&mut u, &c, &t_k, period, 1.0, 1e3);
    // the lag applied to u, bin by bin, is e again
    for k in 0..=40 {
        let (ur, ui) = u[k];
        let (tr, ti) = t_k[k];
        let y = (ur * tr - ui * ti, ur * ti + ui * tr);
        assert!(
            (y.0 - c[k].0).abs() < 1e-7 && (y.1 - c[k].1).abs() < 1e-7,
            "bin {k}"
        );
    }
    // the zero-phase filter: 1 at 0, 1/2 at the corner, small far above
    assert_eq!(zero_phase_filter(0.0, 40.0), 1.0);
    assert!((zero_phase_filter(40.0, 40.0) - 0.5).abs() < 1e-12);
    assert!(zero_phase_filter(120.0, 40.0) < 2e-4);
}

/// An RC lag driven by `ref + corr` (a bond-graph model written here) must follow a
/// two-tone reference after a few iterations, far better than without correction.
#[test]
fn ilc_experiment_converges_on_a_first_order_lag() {
    let dir = std::env::temp_dir().join(format!("powerbond-ilc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("lag.toml"),
        r#"[model]
name = "lag"
[parameters]
R = "1 Ohm"
C = "0.02 F"
[elements]
src = { type = "MSe", effort = "ref + corr", domain = "electrical" }
j = { type = "1" }
r = { type = "R", R = "R" }
c = { type = "C", C = "C" }
[signals]
ref = { type = "expression", expr = "1[V] * (sin(2 * pi * 1[Hz] * t) + 0.5 * sin(2 * pi * 3[Hz] * t))" }
corr = { type = "expression", expr = "0 V" }
[bonds]
b1 = "src -> j"
b2 = "j -> r"
b3 = "j -> c"
[outputs]
r = "ref"
x = "c.e"
[simulation]
t_end = 2.0
dt_out = 0.002
rtol = 1e-8
atol = 1e-10
"#,
    )
    .unwrap();
    let text = r#"[experiment]
name = "lag-ilc"
model = "lag.toml"
kind = "ilc"
[ilc]
iterations = 4
gain = 1.0
filter_hz = 20.0
drive = "corr"
unit = "V"
t_from = 0.5
[[acceptance]]
metric = "ilc_rms_error_percent"
max = 1.0
"#;
    let ex = read_experiment_str(&dir.join("e.toml").display().to_string(), text).unwrap();
    let res = run(&ex, &FileSource { dir: dir.clone() }, &[]).unwrap();
    assert!(res.error.is_none(), "{:?}", res.error);
    let it = &res.tables[0];
    let p = it.column("rms_error_percent").unwrap();
    assert_eq!(p.len(), 5);
    // the lag's error without correction: |1 - 1/(1 + i w RC)| per tone, tens of percent
    assert!(p[0] > 20.0, "{p:?}");
    assert!(p[4] < 0.05 * p[0] && res.checks[0].pass, "{p:?}");
    // one error column per run in the second table
    assert_eq!(res.tables[1].names.len(), 6);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ilc_sections_are_checked_with_their_place() {
    for (body, msg) in [
        ("kind = \"ilc\"\n", "needs an [ilc] section"),
        ("kind = \"ilc\"\n[ilc]\niterations = 3\n", "needs drive"),
        (
            "kind = \"ilc\"\n[ilc]\ndrive = \"c\"\niterations = 2.5\n",
            "whole number",
        ),
        (
            "kind = \"ilc\"\n[ilc]\ndrive = \"c\"\ngain = -1\n",
            "positive",
        ),
        (
            "kind = \"ilc\"\n[ilc]\ndrive = \"c\"\nat = \"sometime\"\n",
            "[ilc] at",
        ),
    ] {
        let text = format!("[experiment]\nname = \"b\"\nmodel = \"m.toml\"\n{body}");
        let e = read_experiment_str("b.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(msg) && e.starts_with("b.toml:"), "{body}: {e}");
    }
}
