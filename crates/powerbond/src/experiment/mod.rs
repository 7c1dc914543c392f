//! Experiment files: which model, its parameter overrides, the solver settings, the
//! outputs to keep, the analysis (a time response or a frequency response) and the
//! acceptance bounds. `powerbond run` runs them; the shaker scenarios are experiments.
//!
//! ```toml
//! [experiment]
//! name = "step"
//! model = "simplified.toml"      # relative to this file
//! kind = "time"                  # or "frequency"
//! description = "..."
//!
//! [set]                          # parameter overrides, validated like the model's own
//! "ref.after" = "0.20 m"
//!
//! [simulation]                   # overrides the model's [simulation]
//! t_end = 1.0
//!
//! [outputs]
//! columns = ["r", "x", "u"]      # default: every output of the model
//!
//! [plot]                         # docs/plotting.md
//! kind = "tracking"              # time | signals | tracking | bode
//! reference = "r"
//! response = "x"                 # (or position = "x")
//! control = "u"
//! panels = [["p_A", "p_B"]]      # extra stacked panels
//!
//! [frequency]                    # kind = "frequency"
//! input = "valve.i_n"
//! output = "x_v"
//! f_min = 1.0
//! f_max = 1000.0
//! points = 400
//! at = "initial"                 # or "steady" (Newton) or "t=0.5" (simulated)
//! hold = []                      # states the steady-state search leaves alone
//! settle = 1.0                   # steady: Newton from the state simulated at t0 + 1 s
//! rates = []                     # inputs carrying d(input)/dt, d2(input)/dt2, ...
//! response = "direct"            # or "loop": L(s) of the loop broken at `input`
//!
//! [[acceptance]]
//! metric = "overshoot_percent"   # see `METRICS`
//! signal = "x"
//! max = 1.0
//! ```

use crate::analysis::FrequencyResponse;
use crate::graph::Loc;
use crate::sim::SimResult;
use crate::solve::Method;

mod band;
mod checks;
mod files;
mod ilc;
mod options;
mod plot;
mod read;
mod report;
pub(crate) use report::sweep_cell;
mod operating;
mod run;
mod tables;
#[cfg(test)]
mod tests;
pub use band::{BandSpec, Variant};
pub use files::{
    from_path, overrides_per_scenario, shaker, shaker_names, Scenario, SHAKER_EXPERIMENTS,
    SHAKER_FILES,
};
pub use ilc::IlcSpec;
pub use operating::{operating_point, OperatingPointError};
pub use options::{
    check_options, remaining_wall_clock, solver_options, wall_clock_limit, OptionsError,
    SimOverrides, MAX_OUTPUT_POINTS, MAX_WALL_CLOCK_LIMIT, MIN_RELATIVE_INTERVAL, MIN_SPAN,
};
pub use plot::{PlotKind, PlotPanel, PlotSpec};
pub use read::read_experiment_str;
pub use report::{summary_csv, summary_table, warnings_csv, warnings_text};
pub use run::{
    compile_for, prepare, run, run_compiled, run_controlled, run_prepared, run_with_progress,
    EmbeddedSource, FileSource, ModelSource, Prepared, RunControl,
};
pub use tables::ResultTable;

/// The place of a whole file (no line known).
fn file_loc(file: &str) -> Loc {
    Loc {
        file: file.to_string(),
        line: 0,
        col: 0,
    }
}

/// The metrics an acceptance bound can name.
pub const METRICS: &str = "overshoot_percent, settling_time_2, settling_time_5, rise_time, steady_state_error, rms_error, rms_error_percent (of `scale`), max_error, max, min, final, mean, peak_db, peak_hz, phase_crossing_hz (at `phase`, default -90 deg), bandwidth_hz, dc_gain_db, gain_margin_db, phase_crossover_hz, phase_margin_deg, gain_crossover_hz, completed (1 when the run reached its end), band_rms_error_percent (band: the largest over f_from..f_to), band_gain_error_db, band_phase_error_deg, ilc_rms_error_percent (ilc: the last iteration), ilc_first_rms_error_percent, robust_error_ratio (band, ilc: worst variant over nominal)";

/// What an experiment analyses.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A simulation.
    Time,
    /// A frequency response of the linearised model.
    Frequency {
        /// Input (source, signal or parameter name).
        input: String,
        /// Output name.
        output: String,
        /// Lowest frequency (Hz).
        f_min: f64,
        /// Highest frequency (Hz).
        f_max: f64,
        /// Grid points.
        points: usize,
        /// Inputs carrying the 1st, 2nd, ... time derivative of `input` (a reference's
        /// velocity and acceleration signals), see
        /// [`LinearModel::with_rates`](crate::analysis::LinearModel::with_rates).
        rates: Vec<String>,
        /// Direct response, or the loop transfer function broken at `input`.
        response: Response,
        /// Where to linearise.
        at: OperatingPoint,
        /// States held at their initial value in the steady-state search.
        hold: Vec<String>,
        /// With a steady operating point: start the Newton search from the state of a
        /// simulation of this length (s) instead of the initial state.
        settle: Option<f64>,
    },
    /// Closed-loop sine tests across a frequency band (`[band]`, docs/control.md).
    Band(Box<BandSpec>),
    /// Drive iteration on one profile (`[ilc]`, docs/control.md).
    Ilc(Box<IlcSpec>),
}

// The operating point and the response kind live in `analysis`; their old paths stay.
pub use crate::analysis::{parse_operating_point, OperatingPoint, Response};

/// An acceptance bound.
#[derive(Clone, Debug, PartialEq)]
pub struct Acceptance {
    /// Metric name (see [`METRICS`]).
    pub metric: String,
    /// Signal the metric is computed on.
    pub signal: Option<String>,
    /// Reference signal (tracking errors).
    pub reference: Option<String>,
    /// Window start (s).
    pub t_from: Option<f64>,
    /// Window end (s).
    pub t_to: Option<f64>,
    /// Scale for percentages (e.g. the sine amplitude).
    pub scale: Option<f64>,
    /// Phase for `phase_crossing_hz` (deg).
    pub phase: Option<f64>,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
    /// Lowest frequency of a band metric (Hz).
    pub f_from: Option<f64>,
    /// Highest frequency of a band metric (Hz).
    pub f_to: Option<f64>,
    /// Target with a tolerance: |value - target| <= tol (or tol_percent of the target).
    pub target: Option<f64>,
    /// Absolute tolerance around the target.
    pub tol: Option<f64>,
    /// Relative tolerance around the target (%).
    pub tol_percent: Option<f64>,
    /// What the bound says, for the summary.
    pub label: String,
}

/// A parsed experiment.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Name (the CSV and plot file stem).
    pub name: String,
    /// Description.
    pub description: String,
    /// Model path as written.
    pub model: String,
    /// Parameter overrides.
    pub set: Vec<(String, String)>,
    /// Simulation overrides: t_end, dt_out, rtol, atol, solver.
    pub t_end: Option<f64>,
    /// Output interval override (s).
    pub dt_out: Option<f64>,
    /// Relative tolerance override.
    pub rtol: Option<f64>,
    /// Absolute tolerance override (a value, or `"nominal"`: rtol times each state's
    /// nominal magnitude).
    pub atol: Option<crate::graph::Atol>,
    /// Solver override.
    pub solver: Option<String>,
    /// `[simulation] energy = true`: add the energy columns (E_stored, P_in, P_diss, E_in,
    /// E_diss, E_residual) and check the energy balance (an `energy_balance` warning when
    /// the residual exceeds the tolerance; see `docs/errors.md`).
    pub energy: bool,
    /// `[simulation] verify = true` (or `"METHOD"`) with an optional `verify_threshold`:
    /// check the run's convergence with [`crate::verify::annotate`] (time experiments).
    pub verify: Option<crate::verify::VerifyOptions>,
    /// Columns to keep (empty: all).
    pub columns: Vec<String>,
    /// Analysis.
    pub kind: Kind,
    /// Plot.
    pub plot: PlotSpec,
    /// Acceptance bounds.
    pub acceptance: Vec<Acceptance>,
    /// Where the file is (for messages).
    pub file: String,
}

/// One checked bound.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Scenario name.
    pub scenario: String,
    /// Metric and signal, e.g. `overshoot_percent(x)`.
    pub metric: String,
    /// Measured value (NaN when it could not be computed).
    pub value: f64,
    /// The bound as text.
    pub bound: String,
    /// Whether it holds.
    pub pass: bool,
    /// Why it could not be computed, if so.
    pub note: String,
}

/// The outcome of running an experiment.
#[derive(Debug)]
pub struct ExperimentResult {
    /// The experiment.
    pub experiment: Experiment,
    /// The simulation (time experiments), with the kept columns.
    pub sim: Option<SimResult>,
    /// The frequency response (frequency experiments).
    pub freq: Option<FrequencyResponse>,
    /// Checked bounds.
    pub checks: Vec<Check>,
    /// The convergence check, when the experiment asks for it and it could be made.
    pub verify: Option<crate::verify::VerifyReport>,
    /// A failure that stopped the run (the partial result is kept).
    pub error: Option<String>,
    /// Wall time of the run (s).
    pub seconds: f64,
    /// Extra tables (band and ilc experiments), written as `<name>-<suffix>.csv`.
    pub tables: Vec<ResultTable>,
}
