//! The solver options of a run: a model's `[simulation]` defaults with the overrides of
//! an experiment file or a command line, assembled and checked in one place
//! ([`solver_options`]), for `powerbond simulate`, `linearize`, `bode`, experiments and
//! sweeps alike.

use crate::compile::System;
use crate::graph::{Atol, Model};
use crate::solve::{fmt_time, Method, SolverOptions};
use std::time::Duration;

/// Overrides of a model's `[simulation]` settings; `None` keeps the model's value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimOverrides {
    /// Integration method.
    pub method: Option<Method>,
    /// Relative tolerance.
    pub rtol: Option<f64>,
    /// Absolute tolerance: a value (SI units of each state) or nominal.
    pub atol: Option<Atol>,
    /// End time (s).
    pub t_end: Option<f64>,
    /// Output interval (s).
    pub dt_out: Option<f64>,
    /// Wall-clock budget.
    pub wall_clock_limit: Option<Duration>,
    /// Most accepted solver steps.
    pub max_steps: Option<usize>,
}

/// Options that cannot run: the message names the setting and the value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct OptionsError(pub String);

/// Most output points a run may ask for (`(t_end - t0) / dt_out`).
pub const MAX_OUTPUT_POINTS: f64 = 1e8;

/// Shortest simulated span `t_end - t0` (s): below it the solvers cannot take a step.
pub const MIN_SPAN: f64 = 1e-12;

/// Output instants and the span must be at least this fraction of the largest time
/// `max(|t0|, |t_end|)`, so that the output instants are distinct numbers (an interval
/// near the rounding of the time itself is not one).
pub const MIN_RELATIVE_INTERVAL: f64 = 1e-9;

/// Longest wall-clock limit (s) that [`wall_clock_limit`] accepts (about 31.7 years).
pub const MAX_WALL_CLOCK_LIMIT: f64 = 1e9;

/// A wall-clock limit given in seconds (`--wall-clock-limit`): a finite positive number
/// of at least 1 ns and at most [`MAX_WALL_CLOCK_LIMIT`] s.
pub fn wall_clock_limit(secs: f64) -> Result<Duration, OptionsError> {
    if !(secs.is_finite() && secs > 0.0) {
        return Err(OptionsError(format!(
            "the wall-clock limit {} s must be a positive number of seconds",
            fmt_time(secs)
        )));
    }
    if secs > MAX_WALL_CLOCK_LIMIT {
        return Err(OptionsError(format!(
            "the wall-clock limit {} s is more than {} s (about 31.7 years); leave the limit out for none",
            fmt_time(secs),
            fmt_time(MAX_WALL_CLOCK_LIMIT)
        )));
    }
    let d = Duration::from_secs_f64(secs);
    if d.is_zero() {
        return Err(OptionsError(format!(
            "the wall-clock limit {} s is below 1 ns",
            fmt_time(secs)
        )));
    }
    Ok(d)
}

/// What is left of a wall-clock `limit` after `spent` (reading and compiling the
/// model), for the solver: the limit counts the whole run. An error when nothing is
/// left, saying how long the preparation took.
pub fn remaining_wall_clock(
    limit: Option<Duration>,
    spent: Duration,
) -> Result<Option<Duration>, OptionsError> {
    match limit {
        None => Ok(None),
        Some(l) if spent >= l => Err(OptionsError(format!(
            "the wall-clock limit of {} s was used up before the simulation started: reading and compiling the model took {} s",
            fmt_time(l.as_secs_f64()),
            fmt_time(spent.as_secs_f64())
        ))),
        Some(l) => Ok(Some(l - spent)),
    }
}

/// The solver options of `sys` (compiled from `model`): the model's `[simulation]`
/// settings with `o` applied, the absolute tolerances resolved per state (nominal: rtol
/// times each state's nominal magnitude), checked by [`check_options`].
pub fn solver_options(
    model: &Model,
    sys: &System,
    o: &SimOverrides,
) -> Result<SolverOptions, OptionsError> {
    let sim = &model.sim;
    let method = match o.method {
        Some(m) => m,
        None => sim
            .solver
            .parse()
            .map_err(|e| OptionsError(format!("[simulation] solver: {e}")))?,
    };
    let rtol = o.rtol.unwrap_or(sim.rtol);
    let defaults = SolverOptions::default();
    let opts = SolverOptions {
        method,
        rtol,
        atol: sys.absolute_tolerances(o.atol.as_ref().unwrap_or(&sim.atol), rtol),
        t0: sim.t_start,
        t_end: o.t_end.unwrap_or(sim.t_end),
        dt_out: o.dt_out.unwrap_or(sim.dt_out),
        wall_clock_limit: o.wall_clock_limit,
        max_steps: o.max_steps.unwrap_or(defaults.max_steps),
        ..defaults
    };
    check_options(&opts, sys.state_names())?;
    Ok(opts)
}

/// Check the time, output and tolerance settings before a run: a finite end time after
/// the start, a positive output interval giving at most [`MAX_OUTPUT_POINTS`] points, a
/// positive rtol, a positive absolute tolerance for every state (`states` names them), a
/// positive wall-clock limit and step budget.
pub fn check_options(o: &SolverOptions, states: &[String]) -> Result<(), OptionsError> {
    let bad = |m: String| Err(OptionsError(m));
    if !(o.t0.is_finite() && o.t_end.is_finite()) || o.t_end <= o.t0 {
        return bad(format!(
            "the end time {} s must be finite and after the start time {} s",
            fmt_time(o.t_end),
            fmt_time(o.t0)
        ));
    }
    let span = o.t_end - o.t0;
    let scale = o.t0.abs().max(o.t_end.abs());
    if span < MIN_SPAN || span < MIN_RELATIVE_INTERVAL * scale {
        return bad(format!(
            "the simulated span from {} s to {} s is too short: it must be at least {} s and {MIN_RELATIVE_INTERVAL:e} of the end time",
            fmt_time(o.t0),
            fmt_time(o.t_end),
            fmt_time(MIN_SPAN)
        ));
    }
    if !(o.dt_out.is_finite() && o.dt_out > 0.0) {
        return bad(format!(
            "the output interval {} s must be positive",
            fmt_time(o.dt_out)
        ));
    }
    if span / o.dt_out > MAX_OUTPUT_POINTS {
        return bad(format!(
            "the output interval {} s gives more than {MAX_OUTPUT_POINTS:e} output points from {} s to {} s; take a larger dt_out",
            fmt_time(o.dt_out),
            fmt_time(o.t0),
            fmt_time(o.t_end)
        ));
    }
    if o.dt_out < MIN_RELATIVE_INTERVAL * scale {
        return bad(format!(
            "the output interval {} s is below {MIN_RELATIVE_INTERVAL:e} of the time {} s: the output instants would not be distinct; take a larger dt_out",
            fmt_time(o.dt_out),
            fmt_time(scale)
        ));
    }
    if !(o.rtol.is_finite() && o.rtol > 0.0 && o.rtol < 1.0) {
        return bad(format!("rtol {} must be positive and below 1", o.rtol));
    }
    // a value given as atol is checked where it is read; a bad entry here is rtol times a
    // nominal magnitude that underflowed
    if let Some(i) = o.atol.iter().position(|a| !(a.is_finite() && *a > 0.0)) {
        return bad(format!(
            "the absolute tolerance of the state {} is {} (rtol times its nominal magnitude): it must be positive; give it a larger nominal in [simulation.nominal]",
            states.get(i).map_or("?", String::as_str),
            o.atol[i]
        ));
    }
    if let Some(w) = o.wall_clock_limit {
        if w.is_zero() {
            return bad("the wall-clock limit must be positive".into());
        }
    }
    if o.max_steps == 0 {
        return bad("the step budget (max_steps) must be at least 1".into());
    }
    if let Method::FixedStep { h, .. } = o.method {
        if !(h.is_finite() && h > 0.0) {
            return bad(format!("the fixed step {} s must be positive", fmt_time(h)));
        }
        if span / h > o.max_steps as f64 {
            return bad(format!(
                "the fixed step {} s needs {:.3e} steps from {} s to {} s, more than the step budget {} (max_steps); take a larger step or a larger budget",
                fmt_time(h),
                span / h,
                fmt_time(o.t0),
                fmt_time(o.t_end),
                o.max_steps
            ));
        }
    }
    Ok(())
}
