//! Running a compiled [`System`] and collecting its outputs, with their units
//! ([`output_units`]), and writing and reading them as CSV ([`csv`]).

pub mod csv;
/// The output units are inferred at compile time; their old path stays.
pub use crate::compile::output_units;

pub use crate::compile::Unit;
pub use csv::{read_csv, CsvError, CsvSink, CsvTable};

pub mod limits;
pub mod monitor;

use crate::compile::System;
use crate::solve::{
    solve, solve_into, AutoChoice, Method, OdeSystem, OutputSink, SolveError, SolverOptions,
    SolverStats,
};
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
    fn explain_non_finite(&self, t: f64, x: &[f64], index: usize) -> Option<String> {
        System::explain_non_finite(self, t, x, index)
    }
    fn state_name(&self, index: usize) -> Option<String> {
        self.state_names().get(index).cloned()
    }
}

/// The outputs of a run at its output instants.
#[derive(Clone, Debug)]
pub struct SimResult {
    /// Output column names (without `time`).
    pub names: Vec<String>,
    /// The unit of each output, parallel to `names` (inferred from the model, see
    /// [`output_units`]; [`Unit::Unknown`] where it cannot be).
    pub units: Vec<Unit>,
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
    /// Guard rails that held during the run (see [`crate::monitor`]); not failures.
    pub warnings: Vec<monitor::Warning>,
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

    /// The unit of an output by name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        let k = self.names.iter().position(|n| n == name)?;
        self.units.get(k)
    }

    /// Value of an output at the last instant.
    pub fn last(&self, name: &str) -> Option<f64> {
        let k = self.names.iter().position(|n| n == name)?;
        self.rows.last().map(|r| r[k])
    }

    /// Write as CSV: a header `time [s],<output> [<unit>],...` (a dimensionless or
    /// unknown output keeps its bare name, see [`csv`]), then one row per instant, each
    /// value in the shortest form that reads back to the same `f64`.
    pub fn write_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let units: Vec<&str> = (0..self.names.len())
            .map(|k| self.units.get(k).map(Unit::symbol).unwrap_or(""))
            .collect();
        csv::write_table(w, &self.names, &units, &self.t, &self.rows)
    }
}

/// Simulate `sys` from its initial state with `opts`.
///
/// The outputs are sampled every `opts.dt_out` from `opts.t0` to `opts.t_end`; a solver
/// failure does not panic but stops the run, keeps the rows computed so far and says
/// why in [`SimResult::error`].
///
/// A mass of 1 kg on a spring of 4 N/m, released from 0.1 m, oscillates as
/// `x(t) = 0.1 cos(2 t)` m and keeps its energy `k x0^2 / 2 = 20 mJ`:
///
/// ```
/// let model = powerbond::model::load_str(
///     "oscillator.toml",
///     r#"
///     [model]
///     name = "oscillator"
///     [parameters]
///     m = "1 kg"
///     k = "4 N/m"
///     [elements]
///     J = { type = "1" }
///     M = { type = "I", I = "m", domain = "translation" }
///     K = { type = "C", C = "1/k", q0 = "0.1 m" }
///     [bonds]
///     b1 = "J -> M"
///     b2 = "J -> K"
///     [outputs]
///     x = "K.q"
///     E = "M.p^2 / (2 * m) + k * K.q^2 / 2"
///     "#,
/// )?;
/// let sys = powerbond::compile::compile(&model, &Default::default())?;
/// let opts = powerbond::solve::SolverOptions {
///     t_end: 10.0,
///     dt_out: 0.25,
///     rtol: 1e-10,
///     atol: vec![1e-12],
///     ..Default::default()
/// };
/// let r = powerbond::sim::simulate(&sys, &opts);
/// assert!(r.error.is_none());
/// assert_eq!(r.t.len(), 41); // 0, 0.25, ..., 10 s
/// for ((t, x), e) in r.t.iter().zip(r.column("x").unwrap()).zip(r.column("E").unwrap()) {
///     assert!((x - 0.1 * (2.0 * t).cos()).abs() < 1e-6, "x({t}) = {x}");
///     assert!((e - 0.02).abs() < 1e-8, "E({t}) = {e}");
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate(sys: &System, opts: &SolverOptions) -> SimResult {
    simulate_from(sys, sys.x0(), opts)
}

/// Simulate `sys` from the state `x0`.
pub fn simulate_from(sys: &System, x0: &[f64], opts: &SolverOptions) -> SimResult {
    finish(sys, solve(sys, x0, opts), opts)
}

/// How far a running simulation has come, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Start time (s).
    pub t0: f64,
    /// The latest time the solver has evaluated the model at (s).
    pub t: f64,
    /// End time (s).
    pub t_end: f64,
}

/// How many right-hand-side evaluations pass between two calls of a progress hook.
const PROGRESS_EVERY: u32 = 64;

/// The system as the solver sees it, reporting the time it reaches to a hook.
struct Watched<'a> {
    sys: &'a System,
    hook: &'a dyn Fn(Progress),
    t0: f64,
    t_end: f64,
    calls: std::cell::Cell<u32>,
    reached: std::cell::Cell<f64>,
}

impl OdeSystem for Watched<'_> {
    fn n_states(&self) -> usize {
        System::n_states(self.sys)
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        System::rhs(self.sys, t, x, dx);
        let n = self.calls.get().wrapping_add(1);
        self.calls.set(n);
        if n % PROGRESS_EVERY == 0 && t > self.reached.get() {
            self.reached.set(t);
            (self.hook)(Progress {
                t0: self.t0,
                t,
                t_end: self.t_end,
            });
        }
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        System::jacobian_pattern(self.sys).to_vec()
    }
    fn jacobian(&self, t: f64, x: &[f64], values: &mut [f64]) {
        System::jacobian(self.sys, t, x, values)
    }
    fn n_roots(&self) -> usize {
        System::n_roots(self.sys)
    }
    fn roots(&self, t: f64, x: &[f64], g: &mut [f64]) {
        System::roots(self.sys, t, x, g)
    }
    fn time_events(&self, t0: f64, t_end: f64) -> Vec<f64> {
        System::time_events(self.sys, t0, t_end)
    }
    fn explain_non_finite(&self, t: f64, x: &[f64], index: usize) -> Option<String> {
        System::explain_non_finite(self.sys, t, x, index)
    }
    fn state_name(&self, index: usize) -> Option<String> {
        self.sys.state_names().get(index).cloned()
    }
}

/// Like [`simulate_from`], calling `hook` with the time reached every few dozen
/// right-hand-side evaluations (cheap: one counter per evaluation) and once at the end.
/// The hook runs on the solver's thread; it should return quickly.
pub fn simulate_with_progress(
    sys: &System,
    x0: &[f64],
    opts: &SolverOptions,
    hook: &dyn Fn(Progress),
) -> SimResult {
    let watched = Watched {
        sys,
        hook,
        t0: opts.t0,
        t_end: opts.t_end,
        calls: std::cell::Cell::new(0),
        reached: std::cell::Cell::new(f64::NEG_INFINITY),
    };
    let res = finish(sys, solve(&watched, x0, opts), opts);
    hook(Progress {
        t0: opts.t0,
        t: res.t.last().copied().unwrap_or(opts.t0),
        t_end: opts.t_end,
    });
    res
}

/// Where the rows of a streamed run go (see [`simulate_streaming`]): a CSV writer
/// ([`csv::CsvSink`]), an accumulator, a network stream.
pub trait RowSink {
    /// One output instant, in time order: the time (s), the state there and the outputs
    /// (in the order of [`System::output_names`]). An error stops the run
    /// ([`SolveError::Output`]); the rows before it were delivered.
    fn row(&mut self, t: f64, states: &[f64], outputs: &[f64]) -> std::io::Result<()>;
}

/// What a streamed run returns besides the rows it delivered to its sink.
#[derive(Debug)]
pub struct Streamed {
    /// The run's result without its trajectory: `t`, `rows` and `states` are empty; the
    /// names, units, statistics, error, warnings (gathered as the rows went by, the same
    /// as [`simulate`]'s) and method are filled.
    pub result: SimResult,
    /// Rows delivered to the sink.
    pub rows: usize,
    /// Time of the last row delivered (s).
    pub last_t: Option<f64>,
    /// The sink's error that stopped the run, if one did (`result.error` is then
    /// [`SolveError::Output`]).
    pub sink_error: Option<std::io::Error>,
}

/// The solver's sink of a streamed run: the outputs of each point, the monitors, then
/// the row sink.
struct Rows<'a, 'r> {
    sys: &'a System,
    out: Vec<f64>,
    acc: monitor::Accumulator<'a>,
    sink: &'r mut dyn RowSink,
    rows: usize,
    last_t: Option<f64>,
    error: Option<std::io::Error>,
}

impl OutputSink for Rows<'_, '_> {
    fn point(&mut self, t: f64, x: &[f64]) -> Result<(), String> {
        self.sys.outputs(t, x, &mut self.out);
        self.acc.push(t, x, &self.out);
        match self.sink.row(t, x, &self.out) {
            Ok(()) => {
                self.rows += 1;
                self.last_t = Some(t);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(e);
                Err(msg)
            }
        }
    }
}

/// Simulate `sys` from the state `x0`, handing each output instant to `sink` as the
/// solver reaches it instead of keeping it: the memory does not grow with the number
/// of output instants (a run of 10^8 rows streams to disk as one of 10 does). The
/// warnings come from running accumulators and equal [`simulate`]'s; what needs the
/// whole trajectory (plots, acceptance metrics, `verify`) needs [`simulate`].
/// `progress`, when given, is called as in [`simulate_with_progress`].
///
/// A sink that fails (a full disk) stops the run at that row with
/// [`SolveError::Output`] in `result.error` and the sink's error in
/// [`Streamed::sink_error`]; a solver failure or an interruption stops it after the
/// last complete row, as for [`simulate`].
pub fn simulate_streaming(
    sys: &System,
    x0: &[f64],
    opts: &SolverOptions,
    progress: Option<&dyn Fn(Progress)>,
    sink: &mut dyn RowSink,
) -> Streamed {
    // the rows to come, for the output and monitor tapes' tiered native code
    let span = (opts.t_end - opts.t0) / opts.dt_out;
    if span.is_finite() && span >= 0.0 {
        sys.expect_output_rows((span as usize).saturating_add(1));
    }
    let mut rows = Rows {
        sys,
        out: vec![0.0; sys.output_names().len()],
        acc: monitor::Accumulator::new(sys, opts),
        sink,
        rows: 0,
        last_t: None,
        error: None,
    };
    let sol = match progress {
        Some(hook) => {
            let watched = Watched {
                sys,
                hook,
                t0: opts.t0,
                t_end: opts.t_end,
                calls: std::cell::Cell::new(0),
                reached: std::cell::Cell::new(f64::NEG_INFINITY),
            };
            let sol = solve_into(&watched, x0, opts, &mut rows);
            hook(Progress {
                t0: opts.t0,
                t: rows.last_t.unwrap_or(opts.t0),
                t_end: opts.t_end,
            });
            sol
        }
        None => solve_into(sys, x0, opts, &mut rows),
    };
    let Rows {
        acc,
        rows: n,
        last_t,
        error,
        ..
    } = rows;
    let start = (n > 0).then_some((opts.t0, x0));
    let result = assemble(sys, sol, Vec::new(), acc.finish(), opts, n, start);
    Streamed {
        result,
        rows: n,
        last_t,
        sink_error: error,
    }
}

/// Outputs and the error of a finished solve.
fn finish(sys: &System, sol: crate::solve::Solution, opts: &SolverOptions) -> SimResult {
    sys.expect_output_rows(sol.t.len());
    let n_out = sys.output_names().len();
    let mut rows = Vec::with_capacity(sol.t.len());
    for (t, x) in sol.t.iter().zip(&sol.x) {
        let mut row = vec![0.0; n_out];
        sys.outputs(*t, x, &mut row);
        rows.push(row);
    }
    let warnings = monitor::evaluate(sys, &sol.t, &sol.x, &rows, opts);
    let n = sol.t.len();
    let first = sol.x.first().cloned();
    let start = sol.t.first().copied().zip(first);
    let start = start.as_ref().map(|(t, x)| (*t, x.as_slice()));
    assemble(sys, sol, rows, warnings, opts, n, start)
}

/// A result from a solve, its output rows and the monitors' warnings: the loop failure
/// named, the initial-value and fixed-step warnings added. `n` is the number of output
/// instants of the run, `start` its first instant and state (none when the run made no
/// output).
fn assemble(
    sys: &System,
    sol: crate::solve::Solution,
    rows: Vec<Vec<f64>>,
    mut warnings: Vec<monitor::Warning>,
    opts: &SolverOptions,
    n: usize,
    start: Option<(f64, &[f64])>,
) -> SimResult {
    // A nonlinear loop that stopped converging shows as a non-finite state: say so.
    let error = match (sol.error, sys.loop_failure()) {
        (Some(SolveError::Output { t, msg }), _) => Some(SolveError::Output { t, msg }),
        (Some(_), Some((t, msg))) => Some(SolveError::Integrator { t, msg }),
        (e, _) => e,
    };
    // initial values of eliminated storage that the model gives but cannot be used
    for m in sys.initial_mismatches() {
        warnings.push(monitor::Warning {
            name: "initial_value".into(),
            message: m.to_string(),
            first_t: opts.t0,
            last_t: opts.t0,
            count: 1,
            of: n,
            extreme: m.given,
            limit: m.used,
            symbol: "!=",
        });
    }
    // a fixed step beyond the stability the model's eigenvalues allow
    if let Some((t0, x0)) = start {
        if let Some((m, r, limit)) =
            crate::solve::stability::fixed_step_check(sys, t0, x0, sol.method)
        {
            warnings.push(monitor::Warning {
                name: "fixed_step.stability".into(),
                message: m,
                first_t: t0,
                last_t: t0,
                count: 1,
                of: n,
                extreme: r,
                limit,
                symbol: ">",
            });
        }
    }
    SimResult {
        warnings,
        names: sys.output_names().to_vec(),
        units: sys.output_units().to_vec(),
        t: sol.t,
        rows,
        states: sol.x,
        stats: sol.stats,
        error,
        method: sol.method,
        auto: sol.auto,
    }
}
