//! The analysis reports of `analysis::report` (what `powerbond metrics` and `linearize`
//! print, for every front-end) against closed forms: the step metrics of a first-order
//! response `y = 1 - exp(-t / tau)` (rise time 10-90 % = tau ln 9, 2 % settling time
//! = tau ln 50, 5 %: tau ln 20, no overshoot), and a signal that does not step.

use powerbond::analysis::report::{metrics_text, MetricsRequest, MetricsTextError};

/// The number after `label` in `text` (up to the next blank).
fn number_after(text: &str, label: &str) -> f64 {
    let rest = &text[text
        .find(label)
        .unwrap_or_else(|| panic!("no '{label}' in\n{text}"))
        + label.len()..];
    rest.split_whitespace()
        .next()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no number after '{label}' in\n{text}"))
}

#[test]
fn first_order_step_metrics_match_the_closed_form() {
    let tau = 0.2;
    // 20 tau: the final value is 1 - 2e-9, so the band around it is that of 1.
    let t: Vec<f64> = (0..=40_000).map(|k| k as f64 * 1e-4).collect();
    let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
    let req = MetricsRequest {
        place: "first_order.csv",
        signal: "y",
        reference: None,
        from: 0.0,
        to: 4.0,
        t_step: None,
    };
    let text = metrics_text(&req, &t, &y, None).expect("a report");
    assert!(
        text.starts_with("metrics of y in first_order.csv over [0, 4] s"),
        "{text}"
    );
    for (label, want) in [
        ("rise time (10-90 %):", tau * 9f64.ln()),
        ("settling time (2 %):", tau * 50f64.ln()),
        ("settling time (5 %):", tau * 20f64.ln()),
    ] {
        let got = number_after(&text, label);
        assert!(
            (got - want).abs() < 1e-3 * want,
            "{label} {got} s, closed form {want} s\n{text}"
        );
    }
    assert!(number_after(&text, "overshoot:").abs() < 1e-6, "{text}");
    assert!(text.contains("steady-state error:   n/a"), "{text}");
}

#[test]
fn a_signal_that_does_not_step_and_no_reference_is_nothing_computed() {
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let y = vec![3.0; t.len()];
    let req = MetricsRequest {
        place: "flat.csv",
        signal: "y",
        reference: None,
        from: 0.0,
        to: 1.0,
        t_step: None,
    };
    match metrics_text(&req, &t, &y, None) {
        Err(MetricsTextError::NothingComputed { place, .. }) => assert_eq!(place, "flat.csv"),
        other => panic!("expected NothingComputed, got {other:?}"),
    }
    // With a reference the tracking error is still reported: r - y = 1 everywhere.
    let r = vec![4.0; t.len()];
    let req = MetricsRequest {
        reference: Some("r"),
        ..req
    };
    let text = metrics_text(&req, &t, &y, Some(&r)).expect("a report");
    assert!(text.contains("step metrics: undefined"), "{text}");
    assert!((number_after(&text, "RMS:") - 1.0).abs() < 1e-12, "{text}");
}
