//! Acceptance checks: the metrics of a time or frequency result measured and compared
//! with the bounds of an experiment's `[[acceptance]]` entries.

use super::{Acceptance, Check, Experiment, METRICS};
use crate::analysis::{self, FrequencyResponse, StepOptions};
use crate::sim::SimResult;

impl Acceptance {
    /// The bound as text.
    pub fn bound_text(&self) -> String {
        let mut parts = Vec::new();
        if let Some(t) = self.target {
            match (self.tol, self.tol_percent) {
                (Some(d), _) => parts.push(format!("{t} ± {d}")),
                (None, Some(p)) => parts.push(format!("{t} ± {p} %")),
                _ => parts.push(format!("{t}")),
            }
        }
        if let Some(m) = self.min {
            parts.push(format!(">= {m}"));
        }
        if let Some(m) = self.max {
            parts.push(format!("<= {m}"));
        }
        parts.join(", ")
    }

    /// Whether `v` satisfies the bound.
    pub fn holds(&self, v: f64) -> bool {
        if !v.is_finite() {
            return false;
        }
        if let Some(m) = self.min {
            if v < m {
                return false;
            }
        }
        if let Some(m) = self.max {
            if v > m {
                return false;
            }
        }
        if let Some(t) = self.target {
            let tol = self
                .tol
                .or(self.tol_percent.map(|p| p / 100.0 * t.abs()))
                .unwrap_or(0.0);
            if (v - t).abs() > tol {
                return false;
            }
        }
        true
    }
}

pub(crate) fn check_time(ex: &Experiment, sim: &SimResult, completed: bool) -> Vec<Check> {
    ex.acceptance
        .iter()
        .map(|a| {
            let sig = a.signal.clone().unwrap_or_default();
            let label = if sig.is_empty() {
                a.metric.clone()
            } else {
                format!("{}({sig})", a.metric)
            };
            make_check(ex, a, label, time_metric(a, sim, completed))
        })
        .collect()
}

/// A checked bound from a measured value, or from why it could not be measured.
fn make_check(ex: &Experiment, a: &Acceptance, metric: String, v: Result<f64, String>) -> Check {
    let (value, note) = match v {
        Ok(v) => (v, String::new()),
        Err(e) => (f64::NAN, e),
    };
    Check {
        scenario: ex.name.clone(),
        metric,
        value,
        bound: a.bound_text(),
        pass: a.holds(value),
        note,
    }
}

fn window(t: &[f64], y: &[f64], a: &Acceptance) -> Vec<f64> {
    t.iter()
        .zip(y)
        .filter(|(tt, _)| a.t_from.is_none_or(|f| **tt >= f) && a.t_to.is_none_or(|g| **tt <= g))
        .map(|(_, v)| *v)
        .collect()
}

fn time_metric(a: &Acceptance, sim: &SimResult, completed: bool) -> Result<f64, String> {
    if a.metric == "completed" {
        return Ok(if completed { 1.0 } else { 0.0 });
    }
    let name = a
        .signal
        .as_deref()
        .ok_or_else(|| format!("metric {} needs a signal", a.metric))?;
    let y = sim
        .column(name)
        .ok_or_else(|| format!("no output '{name}' (outputs: {})", sim.names.join(", ")))?;
    let t = &sim.t;
    let r = match &a.reference {
        Some(rn) => Some(
            sim.column(rn)
                .ok_or_else(|| format!("no output '{rn}' for the reference"))?,
        ),
        None => None,
    };
    let step = || {
        analysis::step_metrics(
            t,
            &y,
            r.as_deref(),
            &StepOptions {
                t_step: a.t_from,
                final_value: r.as_ref().and_then(|r| r.last().copied()),
                ..StepOptions::default()
            },
        )
        .map_err(|e| e.to_string())
    };
    let track = || {
        let r = r.as_ref().ok_or("a tracking error needs a reference")?;
        analysis::tracking_error(
            t,
            &y,
            r,
            a.t_from.unwrap_or(t[0]),
            a.t_to.unwrap_or(*t.last().unwrap_or(&0.0)),
        )
        .map_err(|e| e.to_string())
    };
    let w = window(t, &y, a);
    let nonempty = |w: &[f64]| {
        if w.is_empty() {
            Err("no samples in the window".to_string())
        } else {
            Ok(())
        }
    };
    match a.metric.as_str() {
        "overshoot_percent" => step().map(|m| m.overshoot_percent),
        "settling_time_2" => step()?
            .settling_time_2
            .ok_or("does not settle within 2 %".into()),
        "settling_time_5" => step()?
            .settling_time_5
            .ok_or("does not settle within 5 %".into()),
        "rise_time" => step()?.rise_time.ok_or("does not reach 90 %".into()),
        "steady_state_error" => step()?
            .steady_state_error
            .map(f64::abs)
            .ok_or("a steady-state error needs a reference".into()),
        "rms_error" => track().map(|e| e.rms),
        "rms_error_percent" => {
            let s = a.scale.ok_or("rms_error_percent needs a scale")?;
            track().map(|e| 100.0 * e.rms / s)
        }
        "max_error" => track().map(|e| e.max_abs),
        "max" => nonempty(&w).map(|_| w.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
        "min" => nonempty(&w).map(|_| w.iter().copied().fold(f64::INFINITY, f64::min)),
        "mean" => nonempty(&w).map(|_| w.iter().sum::<f64>() / w.len() as f64),
        "final" => y.last().copied().ok_or("no samples".into()),
        other => Err(format!("unknown metric '{other}' ({METRICS})")),
    }
}

pub(crate) fn check_freq(ex: &Experiment, fr: &FrequencyResponse) -> Vec<Check> {
    ex.acceptance
        .iter()
        .map(|a| {
            let v: Result<f64, String> = match a.metric.as_str() {
                "peak_db" => fr.peak().map(|p| p.magnitude_db).map_err(|e| e.to_string()),
                "peak_hz" => fr.peak().map(|p| p.frequency_hz).map_err(|e| e.to_string()),
                "phase_crossing_hz" => fr
                    .phase_crossing_hz(a.phase.unwrap_or(-90.0))
                    .map_err(|e| e.to_string())
                    .and_then(|o| o.ok_or("the phase does not cross".into())),
                "bandwidth_hz" => fr
                    .bandwidth_hz()
                    .map_err(|e| e.to_string())
                    .and_then(|o| o.ok_or("no -3 dB crossing in the range".into())),
                "dc_gain_db" => Ok(20.0 * fr.low_frequency_gain().log10()),
                "gain_margin_db" => fr.margins().map_err(|e| e.to_string()).and_then(|m| {
                    m.gain_margin_db
                        .ok_or("the phase does not cross -180 deg in the range".into())
                }),
                "phase_crossover_hz" => fr.margins().map_err(|e| e.to_string()).and_then(|m| {
                    m.phase_crossover_hz
                        .ok_or("the phase does not cross -180 deg in the range".into())
                }),
                "phase_margin_deg" => fr.margins().map_err(|e| e.to_string()).and_then(|m| {
                    m.phase_margin_deg
                        .ok_or("|L| does not cross 0 dB in the range".into())
                }),
                "gain_crossover_hz" => fr.margins().map_err(|e| e.to_string()).and_then(|m| {
                    m.gain_crossover_hz
                        .ok_or("|L| does not cross 0 dB in the range".into())
                }),
                other => Err(format!("unknown frequency metric '{other}' ({METRICS})")),
            };
            make_check(ex, a, a.metric.clone(), v)
        })
        .collect()
}
