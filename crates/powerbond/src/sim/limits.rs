//! The memory a run's result takes, checked before the run: a result is kept in memory
//! (its states and outputs at every output instant, for the monitors, the metrics and
//! the plots), so an output interval far too fine for the span is refused at once with
//! the figures, instead of exhausting memory after minutes of work.

use crate::compile::System;
use crate::solve::SolverOptions;

/// Largest result kept in memory: 2 GiB (about 10 million output instants of a model with
/// a few dozen states and outputs).
pub const MAX_RESULT_BYTES: u64 = 2 << 30;

/// The bytes one output instant takes in a [`super::SimResult`]: the time, the states and
/// the outputs (8 bytes each), and the two row vectors' headers and allocations.
pub fn row_bytes(n_states: usize, n_outputs: usize) -> u64 {
    8 * (1 + n_states as u64 + n_outputs as u64) + 2 * (24 + 16)
}

/// The output instants of a run with `opts`: `t0, t0 + dt_out, ...` and `t_end`.
pub fn output_points(opts: &SolverOptions) -> u64 {
    let n = ((opts.t_end - opts.t0) / opts.dt_out).floor();
    if n.is_finite() && n >= 0.0 {
        (n as u64).saturating_add(2)
    } else {
        u64::MAX
    }
}

/// Refuse a run whose result would take more than [`MAX_RESULT_BYTES`], with a message
/// giving the figures and the fix.
pub fn check_result_size(sys: &System, opts: &SolverOptions) -> Result<(), String> {
    let points = output_points(opts);
    let per = row_bytes(sys.n_states(), sys.output_names().len());
    let bytes = points.saturating_mul(per);
    if bytes > MAX_RESULT_BYTES {
        return Err(format!(
            "the result would take about {:.1} GB in memory ({points} output instants of {} states and {} outputs, {per} bytes each), above the limit of {} GB: raise the output interval dt_out (now {} s) or shorten the run",
            bytes as f64 / 1e9,
            sys.n_states(),
            sys.output_names().len(),
            MAX_RESULT_BYTES >> 30,
            opts.dt_out
        ));
    }
    Ok(())
}
