//! The solver options of a run: a model's `[simulation]` defaults with the overrides of
//! an experiment file or a command line, assembled and checked in one place
//! ([`solver_options`]), for `powerbond simulate`, `linearize`, `bode`, experiments and
//! sweeps alike.

use crate::compile::System;
use crate::graph::{Atol, Model};
use crate::solve::{Method, SolverOptions};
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
            o.t_end, o.t0
        ));
    }
    if !(o.dt_out.is_finite() && o.dt_out > 0.0) {
        return bad(format!(
            "the output interval {} s must be positive",
            o.dt_out
        ));
    }
    if (o.t_end - o.t0) / o.dt_out > MAX_OUTPUT_POINTS {
        return bad(format!(
            "the output interval {} s gives more than {MAX_OUTPUT_POINTS:e} output points from {} s to {} s; take a larger dt_out",
            o.dt_out, o.t0, o.t_end
        ));
    }
    if !(o.rtol.is_finite() && o.rtol > 0.0) {
        return bad(format!("rtol {} must be positive", o.rtol));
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
    Ok(())
}
