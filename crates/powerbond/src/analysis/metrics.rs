//! Time-domain metrics of a sampled signal `(t, y)`: step-response figures (rise time,
//! settling time, overshoot, steady-state error) and tracking error against a reference.
//!
//! Samples are joined by straight lines: crossing times are interpolated linearly between
//! samples, and window integrals are exact integrals of the piecewise-linear signal. Times
//! are in the units of `t` (seconds for simulation results); step-relative figures are
//! fractions of the step `final - initial`, so they work for falling steps too.

use super::{check_finite, AnalysisError};

/// Options of [`step_metrics`].
#[derive(Clone, Debug, PartialEq)]
pub struct StepOptions {
    /// Time of the step (s); `None` takes the first sample. Samples before it are ignored
    /// and every reported time is measured from it.
    pub t_step: Option<f64>,
    /// The final value; `None` takes the last sample.
    pub final_value: Option<f64>,
    /// Length of the tail window for the steady-state error, as a fraction of the time from
    /// the step to the last sample (0 < fraction <= 1).
    pub tail_fraction: f64,
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions {
            t_step: None,
            final_value: None,
            tail_fraction: 0.05,
        }
    }
}

/// Step-response figures of a signal.
#[derive(Clone, Debug, PartialEq)]
pub struct StepMetrics {
    /// Value at the step time.
    pub initial: f64,
    /// Final value.
    pub final_value: f64,
    /// `final_value - initial`.
    pub step: f64,
    /// Time from the step to the first 10 % crossing (s).
    pub t10: Option<f64>,
    /// Time from the step to the first 90 % crossing after the 10 % one (s).
    pub t90: Option<f64>,
    /// Rise time `t90 - t10` (s); `None` when the signal does not reach 90 %.
    pub rise_time: Option<f64>,
    /// Time after which the signal stays within 2 % of the step around the final value (s);
    /// `None` when the last sample is still outside.
    pub settling_time_2: Option<f64>,
    /// Same within 5 % (s).
    pub settling_time_5: Option<f64>,
    /// Overshoot beyond the final value, % of the step (0 when none).
    pub overshoot_percent: f64,
    /// Extreme value in the direction of the step (the peak).
    pub peak_value: f64,
    /// Time from the step to the peak sample (s).
    pub peak_time: f64,
    /// With a reference: its final value minus the mean of the signal over the tail window.
    pub steady_state_error: Option<f64>,
}

fn signal_err(what: &str, problem: impl Into<String>) -> AnalysisError {
    AnalysisError::Signal {
        what: what.to_string(),
        problem: problem.into(),
    }
}

fn check_signal(t: &[f64], y: &[f64], what: &str) -> Result<(), AnalysisError> {
    if t.is_empty() {
        return Err(signal_err("t", "is empty"));
    }
    if y.len() != t.len() {
        return Err(AnalysisError::Dimension {
            what: format!("signal {what}"),
            expected: t.len(),
            got: y.len(),
        });
    }
    if t.len() < 2 {
        return Err(signal_err(
            what,
            "has a single sample; at least 2 are needed",
        ));
    }
    check_finite("time t", t)?;
    check_finite(&format!("signal {what}"), y)?;
    if let Some(k) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(signal_err(
            "t",
            format!("decreases at index {} ({} after {})", k + 1, t[k + 1], t[k]),
        ));
    }
    if t[t.len() - 1] <= t[0] {
        return Err(signal_err(
            "t",
            "spans no time (all samples at one instant)",
        ));
    }
    Ok(())
}

/// Linear interpolation of (t, y) at `tq` (inside [t0, t_end]).
fn interp(t: &[f64], y: &[f64], tq: f64) -> f64 {
    let k = t.partition_point(|&v| v <= tq);
    if k == 0 {
        return y[0];
    }
    if k >= t.len() {
        return y[t.len() - 1];
    }
    let (t0, t1) = (t[k - 1], t[k]);
    if t1 <= t0 {
        return y[k];
    }
    y[k - 1] + (y[k] - y[k - 1]) * (tq - t0) / (t1 - t0)
}

/// Time where the segment from (t0, z0) to (t1, z1) meets `level`.
fn cross(t0: f64, z0: f64, t1: f64, z1: f64, level: f64) -> f64 {
    if z1 == z0 {
        t1
    } else {
        t0 + (t1 - t0) * (level - z0) / (z1 - z0)
    }
}

/// Step-response metrics of `(t, y)`; `reference` (same instants) gives the steady-state
/// error. The step is `final - initial` (see [`StepOptions`]); errors for empty, too short,
/// non-finite or non-monotonic signals and a zero step.
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    reference: Option<&[f64]>,
    opts: &StepOptions,
) -> Result<StepMetrics, AnalysisError> {
    check_signal(t, y, "y")?;
    if let Some(r) = reference {
        check_signal(t, r, "reference")?;
    }
    let t_end = t[t.len() - 1];
    let ts = opts.t_step.unwrap_or(t[0]);
    if !(ts.is_finite() && ts >= t[0] && ts < t_end) {
        return Err(AnalysisError::InvalidArgument(format!(
            "step time {ts} s is outside the signal's time span [{}, {t_end}) s",
            t[0]
        )));
    }
    if !(opts.tail_fraction > 0.0 && opts.tail_fraction <= 1.0) {
        return Err(AnalysisError::InvalidArgument(format!(
            "tail fraction {} must be in (0, 1]",
            opts.tail_fraction
        )));
    }
    // Samples from the step on, with the step instant itself first.
    let k0 = t.partition_point(|&v| v <= ts);
    let mut tt = vec![ts];
    let mut yy = vec![interp(t, y, ts)];
    tt.extend_from_slice(&t[k0..]);
    yy.extend_from_slice(&y[k0..]);
    let initial = yy[0];
    let final_value = match opts.final_value {
        Some(v) if v.is_finite() => v,
        Some(v) => {
            return Err(AnalysisError::NonFinite {
                what: "final value".into(),
                index: None,
                value: v,
            })
        }
        None => yy[yy.len() - 1],
    };
    let step = final_value - initial;
    if step == 0.0 || step.abs() <= 1e-14 * initial.abs().max(final_value.abs()) {
        return Err(AnalysisError::ZeroStep {
            initial,
            final_value,
        });
    }
    // Normalized response: 0 at the step, 1 at the final value.
    let z: Vec<f64> = yy.iter().map(|v| (v - initial) / step).collect();

    let first_cross = |from: usize, level: f64| -> Option<(usize, f64)> {
        (from.max(1)..z.len())
            .find(|&k| z[k] >= level)
            .map(|k| (k, cross(tt[k - 1], z[k - 1], tt[k], z[k], level)))
    };
    let c10 = first_cross(1, 0.1);
    let c90 = c10.and_then(|(k, _)| first_cross(k, 0.9));
    let t10 = c10.map(|(_, t)| t - ts);
    let t90 = c90.map(|(_, t)| t - ts);
    let rise_time = match (t10, t90) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };

    let settling = |band: f64| -> Option<f64> {
        let last_out = (0..z.len()).rev().find(|&k| (z[k] - 1.0).abs() > band);
        match last_out {
            None => Some(0.0),
            Some(k) if k + 1 == z.len() => None,
            Some(k) => {
                let level = if z[k] > 1.0 { 1.0 + band } else { 1.0 - band };
                Some(cross(tt[k], z[k], tt[k + 1], z[k + 1], level) - ts)
            }
        }
    };

    let mut kp = 0;
    for k in 0..z.len() {
        if z[k] > z[kp] {
            kp = k;
        }
    }
    let overshoot_percent = ((z[kp] - 1.0) * 100.0).max(0.0);

    let steady_state_error = match reference {
        Some(r) => {
            let r_final = r[r.len() - 1];
            let w0 = t_end - opts.tail_fraction * (t_end - ts);
            let (mean, _, _) = window_stats(t, y, None, w0, t_end);
            Some(r_final - mean)
        }
        None => None,
    };

    Ok(StepMetrics {
        initial,
        final_value,
        step,
        t10,
        t90,
        rise_time,
        settling_time_2: settling(0.02),
        settling_time_5: settling(0.05),
        overshoot_percent,
        peak_value: yy[kp],
        peak_time: tt[kp] - ts,
        steady_state_error,
    })
}

/// Tracking error `e = reference - y` over a window.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingError {
    /// Root mean square of `e` over the window (units of y).
    pub rms: f64,
    /// Mean of `e` over the window (units of y).
    pub mean: f64,
    /// Largest |e| over the window (units of y).
    pub max_abs: f64,
    /// Time of the largest |e| (s).
    pub time_of_max: f64,
}

/// Mean, RMS and (max |v|, time) of `a - b` (or `a` alone) over [w0, w1], exact for the
/// piecewise-linear interpolant.
fn window_stats(
    t: &[f64],
    a: &[f64],
    b: Option<&[f64]>,
    w0: f64,
    w1: f64,
) -> (f64, f64, (f64, f64)) {
    let val = |k: usize| a[k] - b.map_or(0.0, |b| b[k]);
    let at = |tq: f64| interp(t, a, tq) - b.map_or(0.0, |b| interp(t, b, tq));
    let mut pts: Vec<(f64, f64)> = vec![(w0, at(w0))];
    for (k, &tk) in t.iter().enumerate() {
        if tk > w0 && tk < w1 {
            pts.push((tk, val(k)));
        }
    }
    pts.push((w1, at(w1)));
    let (mut int1, mut int2) = (0.0, 0.0);
    let mut mx = (pts[0].1.abs(), pts[0].0);
    for w in pts.windows(2) {
        let ((ta, ea), (tb, eb)) = (w[0], w[1]);
        let h = tb - ta;
        int1 += h * (ea + eb) / 2.0;
        int2 += h * (ea * ea + ea * eb + eb * eb) / 3.0;
        if eb.abs() > mx.0 {
            mx = (eb.abs(), tb);
        }
    }
    let len = w1 - w0;
    if len <= 0.0 {
        let v = pts[0].1;
        return (v, v.abs(), mx);
    }
    (int1 / len, (int2 / len).max(0.0).sqrt(), mx)
}

/// RMS, mean and maximum of the tracking error `reference - y` over [t_from, t_to] (s),
/// within the signal's time span.
pub fn tracking_error(
    t: &[f64],
    y: &[f64],
    reference: &[f64],
    t_from: f64,
    t_to: f64,
) -> Result<TrackingError, AnalysisError> {
    check_signal(t, y, "y")?;
    check_signal(t, reference, "reference")?;
    let (t0, t1) = (t[0], t[t.len() - 1]);
    if !(t_from.is_finite() && t_to.is_finite() && t_from >= t0 && t_to <= t1 && t_from < t_to) {
        return Err(AnalysisError::InvalidArgument(format!(
            "window [{t_from}, {t_to}] s must be non-empty and inside the signal's span [{t0}, {t1}] s"
        )));
    }
    let (mean, rms, (max_abs, time_of_max)) = window_stats(t, reference, Some(y), t_from, t_to);
    Ok(TrackingError {
        rms,
        mean,
        max_abs,
        time_of_max,
    })
}
