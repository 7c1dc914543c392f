//! The table's column names and units: the metric columns of an experiment, the SI unit
//! of a parameter, the unit of a metric.

use crate::experiment::{Experiment, Kind};

/// The metric column names of an experiment, in the order of its acceptance bounds
/// (the names `powerbond run` prints in its summary), made unique.
pub fn metric_columns(ex: &Experiment) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for a in &ex.acceptance {
        let base = match (&ex.kind, &a.signal) {
            (Kind::Time, Some(s)) if !s.is_empty() => format!("{}({s})", a.metric),
            _ => a.metric.clone(),
        };
        let mut name = base.clone();
        let mut k = 2;
        while out.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        out.push(name);
    }
    if ex.verify.is_some() {
        // the convergence check's column (see [`crate::verify`])
        let mut name = "verify".to_string();
        let mut k = 2;
        while out.contains(&name) {
            name = format!("verify_{k}");
            k += 1;
        }
        out.push(name);
    }
    out
}
/// The SI unit of a parameter, from its dimension ("kg" for a mass; "-" when unknown).
pub fn si_unit(dim: Option<crate::units::Dimension>) -> String {
    match dim {
        Some(d) if d.is_dimensionless() => "-".into(),
        Some(d) => {
            let s = d.describe();
            match (s.rfind('('), s.ends_with(')')) {
                // "damping (kg/s = N s/m)": the first form.
                (Some(i), true) => s[i + 1..s.len() - 1]
                    .split(" = ")
                    .next()
                    .unwrap_or_default()
                    .to_string(),
                _ => s,
            }
        }
        None => "-".into(),
    }
}

/// The unit of a metric column (`overshoot_percent(x)`, `peak_hz`, ...): from the metric
/// itself (%, s, dB, Hz, deg, - for `completed`), or for a metric in the signal's own unit
/// (max, min, mean, final, steady_state_error, rms_error, max_error) `signal_unit`, the
/// unit of the signal; "" when unknown.
pub fn metric_unit(col: &str, signal_unit: Option<&str>) -> String {
    let m = col.split('(').next().unwrap_or(col);
    // A repeated metric is made unique with a suffix `_2`, `_3`.
    let m = match m.rsplit_once('_') {
        Some((head, n))
            if n.chars().all(|c| c.is_ascii_digit())
                && !n.is_empty()
                && head != "settling_time" =>
        {
            head
        }
        _ => m,
    };
    match m {
        "overshoot_percent" | "rms_error_percent" => "%".into(),
        "settling_time_2" | "settling_time_5" | "rise_time" => "s".into(),
        "peak_db" | "dc_gain_db" | "gain_margin_db" => "dB".into(),
        "peak_hz" | "phase_crossing_hz" | "bandwidth_hz" | "phase_crossover_hz"
        | "gain_crossover_hz" => "Hz".into(),
        "phase_margin_deg" => "deg".into(),
        "completed" => "-".into(),
        "max" | "min" | "mean" | "final" | "steady_state_error" | "rms_error" | "max_error" => {
            signal_unit.unwrap_or_default().to_string()
        }
        _ => String::new(),
    }
}
