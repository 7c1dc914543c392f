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
use crate::model::{ErrorKind, ModelError, SourceMap};
use crate::sim::SimResult;
use crate::solve::Method;

mod band;
mod checks;
mod files;
mod ilc;
mod options;
mod report;
mod run;
mod tables;
pub use band::{BandSpec, Variant};
pub use files::{from_path, Scenario};
pub use ilc::IlcSpec;
pub use options::{check_options, solver_options, OptionsError, SimOverrides, MAX_OUTPUT_POINTS};
pub use report::{summary_csv, summary_table, warnings_csv, warnings_text};
pub use run::{model_param_names, run, run_with_progress, EmbeddedSource, FileSource, ModelSource};
pub use tables::ResultTable;

/// The place of a whole file (no line known).
fn file_loc(file: &str) -> Loc {
    Loc {
        file: file.to_string(),
        line: 0,
        col: 0,
    }
}
use toml::de::{DeTable, DeValue};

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

/// What a plot of an experiment shows (`[plot] kind`, docs/plotting.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// Every kept output against time, one panel per unit.
    Time,
    /// The panels listed in `panels`, against time.
    Signals,
    /// The `response` (with the `reference`, dashed) in the top panel, then the tracking
    /// error (`error = true`), the `control` signal and the listed `panels`.
    Tracking,
    /// A Bode diagram of a frequency experiment (magnitude and phase, `markers`).
    Bode,
}

impl PlotKind {
    /// The kinds `[plot] kind` accepts, for messages.
    pub const NAMES: &'static str = "time, signals, tracking, bode";

    /// The kind of a name in `[plot] kind`.
    pub fn parse(s: &str) -> Option<PlotKind> {
        Some(match s {
            "time" => PlotKind::Time,
            "signals" => PlotKind::Signals,
            "tracking" => PlotKind::Tracking,
            "bode" => PlotKind::Bode,
            _ => return None,
        })
    }
}

/// One panel of `[plot] panels`: a list of columns, or a table
/// `{ label = "...", columns = [...] }`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotPanel {
    /// Y axis text (the unit is added); `None`: made from the columns' units.
    pub label: Option<String>,
    /// Columns drawn in the panel.
    pub columns: Vec<String>,
}

/// How to draw the result (`[plot]`, docs/plotting.md).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotSpec {
    /// The kind as written; `None` when not given (see [`PlotSpec::kind_or_default`]).
    pub kind: Option<PlotKind>,
    /// Reference column (tracking).
    pub reference: Option<String>,
    /// Response column (tracking; the key `position` is accepted for it too).
    pub response: Option<String>,
    /// Control column (tracking).
    pub control: Option<String>,
    /// Draw the tracking error `reference - response` (tracking with a reference).
    pub error: bool,
    /// Extra stacked panels.
    pub panels: Vec<PlotPanel>,
    /// Vertical markers on a Bode plot: (frequency Hz, label).
    pub markers: Vec<(f64, String)>,
}

impl PlotSpec {
    /// The kind to draw: as written, otherwise `tracking` when a response is named,
    /// `signals` when panels are listed, else `time` (a frequency experiment is always
    /// drawn as a Bode diagram).
    pub fn kind_or_default(&self) -> PlotKind {
        match self.kind {
            Some(k) => k,
            None if self.response.is_some() => PlotKind::Tracking,
            None if !self.panels.is_empty() => PlotKind::Signals,
            None => PlotKind::Time,
        }
    }
}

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
    /// A failure that stopped the run (the partial result is kept).
    pub error: Option<String>,
    /// Wall time of the run (s).
    pub seconds: f64,
    /// Extra tables (band and ilc experiments), written as `<name>-<suffix>.csv`.
    pub tables: Vec<ResultTable>,
}

fn err(map: &SourceMap, off: usize, kind: ErrorKind, msg: impl Into<String>) -> ModelError {
    ModelError::new(kind, map.loc(off), msg)
}

type SV<'a> = toml::Spanned<DeValue<'a>>;

fn num(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<f64, ModelError> {
    let bad = || {
        err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a number"),
        )
    };
    let x = match v.get_ref() {
        DeValue::Integer(i) => i
            .as_str()
            .replace('_', "")
            .parse::<f64>()
            .map_err(|_| bad())?,
        DeValue::Float(f) => f
            .as_str()
            .replace('_', "")
            .parse::<f64>()
            .map_err(|_| bad())?,
        DeValue::String(s) => crate::units::parse_quantity(s)
            .map(|q| q.value)
            .map_err(|e| err(map, v.span().start, ErrorKind::Unit, format!("{what}: {e}")))?,
        _ => return Err(bad()),
    };
    if !x.is_finite() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::NonPhysical,
            format!("{what} is not finite"),
        ));
    }
    Ok(x)
}

/// A number that must be positive (times, tolerances).
fn positive(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<f64, ModelError> {
    let x = num(map, v, what)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(err(
            map,
            v.span().start,
            ErrorKind::NonPhysical,
            format!("{what} is {x}; it must be positive"),
        ))
    }
}

fn text(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<String, ModelError> {
    match v.get_ref() {
        DeValue::String(s) => Ok(s.to_string()),
        DeValue::Integer(i) => Ok(i.as_str().to_string()),
        DeValue::Float(f) => Ok(f.as_str().to_string()),
        other => Err(err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a string, found {}", other.type_str()),
        )),
    }
}

fn strings(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<Vec<String>, ModelError> {
    match v.get_ref() {
        DeValue::Array(a) => a.iter().map(|x| text(map, x, what)).collect(),
        _ => Err(err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a list of strings"),
        )),
    }
}

fn table<'a, 'b>(
    map: &SourceMap,
    v: &'b SV<'a>,
    what: &str,
) -> Result<&'b DeTable<'a>, ModelError> {
    v.get_ref().as_table().ok_or_else(|| {
        err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a table"),
        )
    })
}

fn unknown(map: &SourceMap, off: usize, key: &str, section: &str, expected: &str) -> ModelError {
    err(
        map,
        off,
        ErrorKind::UnknownKey,
        format!("unknown key '{key}' in {section} (expected {expected})"),
    )
}

/// Read an experiment from TOML text (`file` names it in messages).
pub fn read_experiment_str(file: &str, src: &str) -> Result<Experiment, ModelError> {
    let map = SourceMap::new(file, src);
    if src.trim().is_empty() {
        return Err(err(
            &map,
            0,
            ErrorKind::Syntax,
            "the experiment file is empty",
        ));
    }
    crate::model::guard_text(&map, src)?;
    let doc = DeTable::parse(src).map_err(|e| {
        let off = e.span().map(|s| s.start).unwrap_or(0);
        err(
            &map,
            off,
            ErrorKind::Syntax,
            format!("TOML syntax error: {}", e.message().trim()),
        )
    })?;
    let mut ex = Experiment {
        name: String::new(),
        description: String::new(),
        model: String::new(),
        set: Vec::new(),
        t_end: None,
        dt_out: None,
        rtol: None,
        atol: None,
        solver: None,
        energy: false,
        columns: Vec::new(),
        kind: Kind::Time,
        plot: PlotSpec::default(),
        acceptance: Vec::new(),
        file: file.to_string(),
    };
    let mut kind = "time".to_string();
    let mut freq: Option<(String, String, f64, f64, usize)> = None;
    let mut freq_extra = FreqExtra::default();
    let mut band_spec: Option<BandSpec> = None;
    let mut ilc_spec: Option<IlcSpec> = None;
    let mut saw = false;
    let mut plot_at: Option<usize> = None;
    for (k, v) in doc.get_ref().iter() {
        let off = k.span().start;
        match k.get_ref().as_ref() {
            "experiment" => {
                saw = true;
                for (kk, vv) in table(&map, v, "[experiment]")?.iter() {
                    match kk.get_ref().as_ref() {
                        "name" => ex.name = text(&map, vv, "name")?,
                        "description" => ex.description = text(&map, vv, "description")?,
                        "model" => ex.model = text(&map, vv, "model")?,
                        "kind" => kind = text(&map, vv, "kind")?,
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[experiment]",
                                "name, description, model, kind",
                            ))
                        }
                    }
                }
            }
            "band" => band_spec = Some(band::read(&map, v)?),
            "ilc" => ilc_spec = Some(ilc::read(&map, v)?),
            "set" => {
                for (kk, vv) in table(&map, v, "[set]")?.iter() {
                    ex.set
                        .push((kk.get_ref().to_string(), text(&map, vv, "a [set] value")?));
                }
            }
            "simulation" => {
                for (kk, vv) in table(&map, v, "[simulation]")?.iter() {
                    let w = format!("[simulation] {}", kk.get_ref());
                    match kk.get_ref().as_ref() {
                        "t_end" => ex.t_end = Some(positive(&map, vv, &w)?),
                        "dt_out" => ex.dt_out = Some(positive(&map, vv, &w)?),
                        "rtol" => ex.rtol = Some(positive(&map, vv, &w)?),
                        "atol" => {
                            ex.atol = Some(match vv.get_ref() {
                                DeValue::String(s) if crate::graph::Atol::is_nominal(s) => {
                                    crate::graph::Atol::Nominal
                                }
                                _ => crate::graph::Atol::Value(positive(&map, vv, &w)?),
                            })
                        }
                        "solver" => {
                            let s = text(&map, vv, &w)?;
                            if let Err(e) = s.parse::<Method>() {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::UnknownName,
                                    format!("{w}: {e}"),
                                ));
                            }
                            ex.solver = Some(s);
                        }
                        "energy" => match vv.get_ref() {
                            DeValue::Boolean(b) => ex.energy = *b,
                            _ => {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::Type,
                                    format!("{w} must be true or false"),
                                ))
                            }
                        },
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[simulation]",
                                "t_end, dt_out, rtol, atol, solver, energy",
                            ))
                        }
                    }
                }
            }
            "outputs" => {
                for (kk, vv) in table(&map, v, "[outputs]")?.iter() {
                    match kk.get_ref().as_ref() {
                        "columns" => ex.columns = strings(&map, vv, "columns")?,
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[outputs]",
                                "columns",
                            ))
                        }
                    }
                }
            }
            "plot" => {
                plot_at = Some(off);
                for (kk, vv) in table(&map, v, "[plot]")?.iter() {
                    match kk.get_ref().as_ref() {
                        "kind" => {
                            let k = text(&map, vv, "plot kind")?;
                            ex.plot.kind = Some(PlotKind::parse(&k).ok_or_else(|| {
                                err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::UnknownType,
                                    format!(
                                        "unknown plot kind '{k}' (expected {})",
                                        PlotKind::NAMES
                                    ),
                                )
                            })?);
                        }
                        "reference" => ex.plot.reference = Some(text(&map, vv, "reference")?),
                        "response" | "position" => {
                            if ex.plot.response.is_some() {
                                return Err(err(
                                    &map,
                                    kk.span().start,
                                    ErrorKind::Duplicate,
                                    "[plot] names the response twice (response and position are the same key)",
                                ));
                            }
                            ex.plot.response = Some(text(&map, vv, "response")?)
                        }
                        "control" => ex.plot.control = Some(text(&map, vv, "control")?),
                        "error" => match vv.get_ref() {
                            DeValue::Boolean(b) => ex.plot.error = *b,
                            _ => {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::Type,
                                    "[plot] error must be true or false",
                                ))
                            }
                        },
                        "panels" => {
                            let DeValue::Array(a) = vv.get_ref() else {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::Type,
                                    "panels must be a list of panels, each a list of column names or { label = \"...\", columns = [...] }",
                                ));
                            };
                            for p in a.iter() {
                                ex.plot.panels.push(read_panel(&map, p)?);
                            }
                        }
                        "markers" => {
                            let t = table(&map, vv, "markers")?;
                            for (mk, mv) in t.iter() {
                                ex.plot
                                    .markers
                                    .push((num(&map, mv, "a marker")?, mk.get_ref().to_string()));
                            }
                        }
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[plot]",
                                "kind, reference, response (or position), control, error, panels, markers",
                            ))
                        }
                    }
                }
            }
            "frequency" => {
                let t = table(&map, v, "[frequency]")?;
                let (mut i, mut o, mut a, mut b, mut n) =
                    (String::new(), String::new(), 1.0, 1000.0, 400usize);
                for (kk, vv) in t.iter() {
                    match kk.get_ref().as_ref() {
                        "input" => i = text(&map, vv, "input")?,
                        "output" => o = text(&map, vv, "output")?,
                        "f_min" => a = num(&map, vv, "f_min")?,
                        "f_max" => b = num(&map, vv, "f_max")?,
                        "points" => n = num(&map, vv, "points")? as usize,
                        "rates" => freq_extra.rates = strings(&map, vv, "rates")?,
                        "hold" => freq_extra.hold = strings(&map, vv, "hold")?,
                        "settle" => {
                            let t = num(&map, vv, "settle")?;
                            if t <= 0.0 {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::NonPhysical,
                                    "settle must be a positive time (s)",
                                ));
                            }
                            freq_extra.settle = Some(t);
                        }
                        "response" => {
                            freq_extra.response = match text(&map, vv, "response")?.as_str() {
                                "direct" => Response::Direct,
                                "loop" => Response::Loop,
                                other => {
                                    return Err(err(
                                        &map,
                                        vv.span().start,
                                        ErrorKind::UnknownType,
                                        format!("unknown response '{other}' (direct, loop)"),
                                    ))
                                }
                            }
                        }
                        "at" => {
                            let w = text(&map, vv, "at")?;
                            freq_extra.at = parse_operating_point(&w).map_err(|m| {
                                err(&map, vv.span().start, ErrorKind::Type, m)
                            })?;
                        }
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[frequency]",
                                "input, output, f_min, f_max, points, rates, response, at, hold, settle",
                            ))
                        }
                    }
                }
                if i.is_empty() || o.is_empty() {
                    return Err(err(
                        &map,
                        off,
                        ErrorKind::Missing,
                        "[frequency] needs an input and an output",
                    ));
                }
                if !(a > 0.0 && a < b) {
                    return Err(err(
                        &map,
                        off,
                        ErrorKind::NonPhysical,
                        format!("[frequency] range [{a}, {b}] Hz: need 0 < f_min < f_max"),
                    ));
                }
                freq = Some((i, o, a, b, n));
            }
            "acceptance" => {
                let DeValue::Array(a) = v.get_ref() else {
                    return Err(err(
                        &map,
                        off,
                        ErrorKind::Type,
                        "acceptance bounds are written as [[acceptance]] tables",
                    ));
                };
                for item in a.iter() {
                    ex.acceptance.push(read_acceptance(&map, item)?);
                }
            }
            "model" | "parameters" | "elements" | "components" | "bonds" | "signals"
                if !saw =>
            {
                return Err(err(
                    &map,
                    off,
                    ErrorKind::UnknownKey,
                    format!(
                        "this is a model file (it has [{}]), not an experiment file: `powerbond run` and `sweep` take experiment files (an [experiment] section naming a model), `powerbond simulate` takes model files",
                        k.get_ref()
                    ),
                ))
            }
            other => {
                return Err(unknown(
                    &map,
                    off,
                    other,
                    "the experiment file",
                    "experiment, set, simulation, outputs, plot, frequency, acceptance",
                ))
            }
        }
    }
    if !saw || ex.model.is_empty() {
        return Err(err(
            &map,
            0,
            ErrorKind::Missing,
            "an experiment file needs an [experiment] section with a model",
        ));
    }
    if ex.name.is_empty() {
        ex.name = std::path::Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "experiment".into());
    }
    ex.kind = match (kind.as_str(), freq) {
        ("time", _) => Kind::Time,
        ("band", _) => Kind::Band(Box::new(band_spec.take().ok_or_else(|| {
            err(
                &map,
                0,
                ErrorKind::Missing,
                "a band experiment needs a [band] section",
            )
        })?)),
        ("ilc", _) => Kind::Ilc(Box::new(ilc_spec.take().ok_or_else(|| {
            err(
                &map,
                0,
                ErrorKind::Missing,
                "an ilc experiment needs an [ilc] section",
            )
        })?)),
        ("frequency", Some((input, output, f_min, f_max, points))) => Kind::Frequency {
            input,
            output,
            f_min,
            f_max,
            points,
            rates: freq_extra.rates,
            response: freq_extra.response,
            at: freq_extra.at,
            hold: freq_extra.hold,
            settle: freq_extra.settle,
        },
        ("frequency", None) => {
            return Err(err(
                &map,
                0,
                ErrorKind::Missing,
                "a frequency experiment needs a [frequency] section",
            ))
        }
        (other, _) => {
            return Err(err(
                &map,
                0,
                ErrorKind::UnknownType,
                format!("unknown experiment kind '{other}' (time, frequency, band, ilc)"),
            ))
        }
    };
    if band_spec.is_some() || ilc_spec.is_some() {
        return Err(err(
            &map,
            0,
            ErrorKind::UnknownKey,
            "[band] and [ilc] belong to experiments of kind \"band\" and \"ilc\"",
        ));
    }
    if let Some(off) = plot_at {
        check_plot(&map, off, &ex)?;
    }
    Ok(ex)
}

/// One entry of `[plot] panels`.
fn read_panel(map: &SourceMap, p: &SV<'_>) -> Result<PlotPanel, ModelError> {
    let panel = match p.get_ref() {
        DeValue::Table(_) => {
            let mut panel = PlotPanel::default();
            for (k, v) in table(map, p, "a panel")?.iter() {
                match k.get_ref().as_ref() {
                    "label" => panel.label = Some(text(map, v, "a panel label")?),
                    "columns" => panel.columns = strings(map, v, "a panel's columns")?,
                    other => {
                        return Err(unknown(
                            map,
                            k.span().start,
                            other,
                            "a [plot] panel",
                            "label, columns",
                        ))
                    }
                }
            }
            panel
        }
        _ => PlotPanel {
            label: None,
            columns: strings(map, p, "a panel")?,
        },
    };
    if panel.columns.is_empty() {
        return Err(err(
            map,
            p.span().start,
            ErrorKind::Missing,
            "a [plot] panel needs at least one column",
        ));
    }
    Ok(panel)
}

/// The `[plot]` section (at byte `off`) fits the experiment: the kind suits the
/// analysis, and has what it draws.
fn check_plot(map: &SourceMap, off: usize, ex: &Experiment) -> Result<(), ModelError> {
    let p = &ex.plot;
    let frequency = matches!(ex.kind, Kind::Frequency { .. });
    // (a frequency experiment is drawn as a Bode diagram unless told otherwise)
    let kind = match p.kind {
        None if frequency => PlotKind::Bode,
        _ => p.kind_or_default(),
    };
    let bad = |msg: String| Err(err(map, off, ErrorKind::Type, msg));
    match kind {
        PlotKind::Bode if !frequency => {
            return bad("[plot] kind = \"bode\" is for frequency experiments; a time experiment plots as time, signals or tracking".into())
        }
        PlotKind::Time | PlotKind::Signals | PlotKind::Tracking if frequency => {
            return bad(format!("[plot] kind = \"{}\" is for time experiments; a frequency experiment plots as bode", match kind { PlotKind::Time => "time", PlotKind::Signals => "signals", _ => "tracking" }))
        }
        _ => {}
    }
    let time_keys = p.reference.is_some() || p.response.is_some() || p.control.is_some() || p.error;
    match kind {
        PlotKind::Tracking if p.response.is_none() => {
            bad("[plot] kind = \"tracking\" needs the response column (response = \"x\")".into())
        }
        PlotKind::Tracking if p.error && p.reference.is_none() => {
            bad("[plot] error = true needs a reference column".into())
        }
        PlotKind::Signals if p.panels.is_empty() => bad(
            "[plot] kind = \"signals\" needs panels (panels = [[\"a\", \"b\"], [\"c\"]])".into(),
        ),
        PlotKind::Time | PlotKind::Signals | PlotKind::Bode if time_keys => bad(
            "[plot] reference, response, control and error belong to kind = \"tracking\"".into(),
        ),
        PlotKind::Time | PlotKind::Bode if !p.panels.is_empty() => bad(format!(
            "[plot] panels belong to kind = \"signals\" or \"tracking\"; kind = \"{}\" draws {}",
            if kind == PlotKind::Time {
                "time"
            } else {
                "bode"
            },
            if kind == PlotKind::Time {
                "every output, one panel per unit"
            } else {
                "magnitude and phase"
            }
        )),
        PlotKind::Time | PlotKind::Signals | PlotKind::Tracking if !p.markers.is_empty() => {
            bad("[plot] markers belong to kind = \"bode\"".into())
        }
        _ => Ok(()),
    }
}

/// The optional keys of `[frequency]`.
#[derive(Default)]
struct FreqExtra {
    rates: Vec<String>,
    response: Response,
    at: OperatingPoint,
    hold: Vec<String>,
    settle: Option<f64>,
}

fn read_acceptance(map: &SourceMap, v: &SV<'_>) -> Result<Acceptance, ModelError> {
    let t = table(map, v, "an [[acceptance]] entry")?;
    let mut a = Acceptance {
        metric: String::new(),
        signal: None,
        reference: None,
        t_from: None,
        t_to: None,
        scale: None,
        phase: None,
        min: None,
        max: None,
        f_from: None,
        f_to: None,
        target: None,
        tol: None,
        tol_percent: None,
        label: String::new(),
    };
    for (k, x) in t.iter() {
        let w = format!("acceptance {}", k.get_ref());
        match k.get_ref().as_ref() {
            "metric" => {
                a.metric = text(map, x, &w)?;
                let known = METRICS
                    .split(", ")
                    .filter_map(|m| m.split_whitespace().next());
                if !known.clone().any(|m| m == a.metric) {
                    return Err(err(
                        map,
                        x.span().start,
                        ErrorKind::UnknownName,
                        format!("unknown metric '{}' (known: {METRICS})", a.metric),
                    ));
                }
            }
            "signal" => a.signal = Some(text(map, x, &w)?),
            "reference" => a.reference = Some(text(map, x, &w)?),
            "t_from" => a.t_from = Some(num(map, x, &w)?),
            "t_to" => a.t_to = Some(num(map, x, &w)?),
            "scale" => a.scale = Some(num(map, x, &w)?),
            "phase" => a.phase = Some(num(map, x, &w)?),
            "min" => a.min = Some(num(map, x, &w)?),
            "max" => a.max = Some(num(map, x, &w)?),
            "f_from" => a.f_from = Some(num(map, x, &w)?),
            "f_to" => a.f_to = Some(num(map, x, &w)?),
            "target" => a.target = Some(num(map, x, &w)?),
            "tol" => a.tol = Some(num(map, x, &w)?),
            "tol_percent" => a.tol_percent = Some(num(map, x, &w)?),
            "label" => a.label = text(map, x, &w)?,
            other => {
                return Err(unknown(
                    map,
                    k.span().start,
                    other,
                    "[[acceptance]]",
                    "metric, signal, reference, t_from, t_to, scale, phase, min, max, f_from, f_to, target, tol, tol_percent, label",
                ))
            }
        }
    }
    if a.metric.is_empty() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            format!("an acceptance bound needs a metric ({METRICS})"),
        ));
    }
    if a.min.is_none() && a.max.is_none() && a.target.is_none() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            format!(
                "the acceptance bound on {} needs min, max or target",
                a.metric
            ),
        ));
    }
    if a.target.is_some() && a.tol.is_none() && a.tol_percent.is_none() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            format!(
                "the acceptance bound on {} has a target but no tol or tol_percent",
                a.metric
            ),
        ));
    }
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Atol;

    fn with_plot(kind: &str, plot: &str) -> Result<Experiment, ModelError> {
        let freq = if kind == "frequency" {
            "\n[frequency]\ninput = \"u\"\noutput = \"y\"\n"
        } else {
            ""
        };
        let text = format!(
            "[experiment]\nname = \"e\"\nmodel = \"m.toml\"\nkind = \"{kind}\"\n{freq}\n[plot]\n{plot}\n"
        );
        read_experiment_str("e.toml", &text)
    }

    #[test]
    fn plot_kinds_default_by_experiment_and_are_checked() {
        // a frequency experiment with markers only is a Bode plot
        let ex = with_plot("frequency", "markers = { f1 = 10.0 }").unwrap();
        assert_eq!(ex.plot.kind, None);
        assert_eq!(ex.plot.markers, [(10.0, "f1".to_string())]);
        // a time experiment: tracking when a response is named, else signals or time
        let ex = with_plot("time", "position = \"x\"\nreference = \"r\"").unwrap();
        assert_eq!(ex.plot.kind_or_default(), PlotKind::Tracking);
        assert_eq!(ex.plot.response.as_deref(), Some("x"));
        let ex = with_plot(
            "time",
            "panels = [[\"a\"], { label = \"L\", columns = [\"b\", \"c\"] }]",
        )
        .unwrap();
        assert_eq!(ex.plot.kind_or_default(), PlotKind::Signals);
        assert_eq!(ex.plot.panels[1].label.as_deref(), Some("L"));
        assert_eq!(ex.plot.panels[1].columns, ["b", "c"]);
        assert_eq!(
            with_plot("time", "").unwrap().plot.kind_or_default(),
            PlotKind::Time
        );
        // misfits
        for (kind, plot, msg) in [
            ("time", "markers = { f1 = 10.0 }", "markers belong"),
            ("frequency", "kind = \"time\"", "for time experiments"),
            ("frequency", "panels = [[\"a\"]]", "panels belong"),
            ("time", "response = \"x\"\nposition = \"y\"", "twice"),
            ("time", "error = 1", "true or false"),
        ] {
            let e = with_plot(kind, plot).unwrap_err();
            assert!(e.to_string().contains(msg), "{plot}: {e}");
            assert!(e.loc.line > 0, "{plot}: {e}");
        }
    }

    fn with_atol(line: &str) -> Result<Experiment, ModelError> {
        let text = format!(
            "[experiment]\nname = \"e\"\nmodel = \"m.toml\"\nkind = \"time\"\n\n[simulation]\n{line}\n"
        );
        read_experiment_str("e.toml", &text)
    }

    #[test]
    fn atol_is_a_value_or_nominal() {
        assert_eq!(
            with_atol("atol = 1e-9").unwrap().atol,
            Some(Atol::Value(1e-9))
        );
        assert_eq!(
            with_atol("atol = \"nominal\"").unwrap().atol,
            Some(Atol::Nominal)
        );
        for bad in ["atol = 0", "atol = \"tight\"", "atol = -1.0"] {
            let e = with_atol(bad).expect_err(bad);
            assert!(e.to_string().contains("atol"), "{bad}: {e}");
            assert_eq!(e.loc.line, 7, "{bad}: {e}");
        }
    }
}
