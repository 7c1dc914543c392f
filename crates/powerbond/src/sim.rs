//! Running a compiled [`System`] and collecting its outputs.

use crate::compile::System;
use crate::solve::{solve, AutoChoice, Method, OdeSystem, SolveError, SolverOptions, SolverStats};
use std::fmt::Write as _;
use std::io::Write;

impl OdeSystem for System {
    fn n_states(&self) -> usize {
        System::n_states(self)
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        System::rhs(self, t, x, dx)
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        System::jacobian_pattern(self).to_vec()
    }
    fn jacobian(&self, t: f64, x: &[f64], values: &mut [f64]) {
        System::jacobian(self, t, x, values)
    }
    fn n_roots(&self) -> usize {
        System::n_roots(self)
    }
    fn roots(&self, t: f64, x: &[f64], g: &mut [f64]) {
        System::roots(self, t, x, g)
    }
    fn time_events(&self, t0: f64, t_end: f64) -> Vec<f64> {
        System::time_events(self, t0, t_end)
    }
}

/// The outputs of a run at its output instants.
#[derive(Clone, Debug)]
pub struct SimResult {
    /// Output column names (without `time`).
    pub names: Vec<String>,
    /// Output instants (s).
    pub t: Vec<f64>,
    /// One row of outputs per instant.
    pub rows: Vec<Vec<f64>>,
    /// States at each instant.
    pub states: Vec<Vec<f64>>,
    /// Solver statistics.
    pub stats: SolverStats,
    /// What stopped the run early, if anything (the rows computed before are kept).
    pub error: Option<SolveError>,
    /// The integration method actually used (what `auto` resolved to).
    pub method: Method,
    /// With `--solver auto`: the stiffness figures the choice was based on.
    pub auto: Option<AutoChoice>,
}

impl SimResult {
    /// The column of an output by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Value of an output at the last instant.
    pub fn last(&self, name: &str) -> Option<f64> {
        let k = self.names.iter().position(|n| n == name)?;
        self.rows.last().map(|r| r[k])
    }

    /// Write as CSV: a header `time,<output>,...` then one row per instant.
    pub fn write_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let mut s = String::with_capacity(32 * (self.names.len() + 1) * (self.t.len() + 1));
        s.push_str("time");
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for (t, row) in self.t.iter().zip(&self.rows) {
            // `write!` into the buffer formats in place (no String per value)
            let _ = write!(s, "{t}");
            for v in row {
                let _ = write!(s, ",{v}");
            }
            s.push('\n');
        }
        w.write_all(s.as_bytes())
    }
}

/// Simulate `sys` from its initial state with `opts`.
pub fn simulate(sys: &System, opts: &SolverOptions) -> SimResult {
    simulate_from(sys, sys.x0(), opts)
}

/// Simulate `sys` from the state `x0`.
pub fn simulate_from(sys: &System, x0: &[f64], opts: &SolverOptions) -> SimResult {
    let sol = solve(sys, x0, opts);
    let mut rows = Vec::with_capacity(sol.t.len());
    let mut out = vec![0.0; sys.output_names().len()];
    for (t, x) in sol.t.iter().zip(&sol.x) {
        sys.outputs(*t, x, &mut out);
        rows.push(out.clone());
    }
    // A nonlinear loop that stopped converging shows as a non-finite state: say so.
    let error = match (sol.error, sys.loop_failure()) {
        (Some(_), Some((t, msg))) => Some(SolveError::Integrator { t, msg }),
        (e, _) => e,
    };
    SimResult {
        names: sys.output_names().to_vec(),
        t: sol.t,
        rows,
        states: sol.x,
        stats: sol.stats,
        error,
        method: sol.method,
        auto: sol.auto,
    }
}
