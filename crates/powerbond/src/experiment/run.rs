//! Running an experiment: its model from a [`ModelSource`] (files beside the experiment,
//! or texts built into a program), the overrides applied, compiled, simulated or analysed
//! in frequency about its operating point, and checked.

use super::checks::{check_freq, check_time};
use super::{file_loc, solver_options, Experiment, ExperimentResult, Kind, SimOverrides};
use crate::analysis;
use crate::compile::{compile, CompileOptions};
use crate::graph::Loc;
use crate::model::{ErrorKind, ModelError};
use crate::sim::simulate;
use crate::solve::Method;

/// Where model files come from: the file system (relative to the experiment) or an
/// embedded set (the shaker scenarios in the binary).
pub trait ModelSource {
    /// The text of the model `path` (as written in the experiment) and its display name.
    fn model_text(&self, path: &str) -> Result<(String, String), ModelError>;
}

/// Models next to the experiment file.
pub struct FileSource {
    /// The experiment's folder.
    pub dir: std::path::PathBuf,
}

impl ModelSource for FileSource {
    fn model_text(&self, path: &str) -> Result<(String, String), ModelError> {
        let p = self.dir.join(path);
        let name = p.display().to_string();
        let bytes = crate::model::read_input_file(&p, "cannot read the model file")?;
        let text = crate::model::text_of(&name, &bytes)?.to_string();
        Ok((text, name))
    }
}

/// Models embedded as (name, text) pairs; a name is the path as an experiment writes it,
/// without leading `../` or `./` (`models/simplified.toml`).
pub struct EmbeddedSource {
    /// The files.
    pub files: &'static [(&'static str, &'static str)],
}

impl ModelSource for EmbeddedSource {
    fn model_text(&self, path: &str) -> Result<(String, String), ModelError> {
        // `../models/x.toml` and `models/x.toml` name the same embedded file.
        let mut key = path;
        while let Some(k) = key.strip_prefix("../").or_else(|| key.strip_prefix("./")) {
            key = k;
        }
        self.files
            .iter()
            .find(|(n, _)| *n == key)
            .map(|(n, t)| (t.to_string(), format!("(embedded) {n}")))
            .ok_or_else(|| {
                ModelError::new(
                    ErrorKind::UnknownName,
                    Loc::default(),
                    format!("no embedded model '{path}'"),
                )
            })
    }
}

/// A scenario's model read and built once ([`prepare`]), for [`run_prepared`]: a
/// front-end that needs the parameter names before it runs (to send each `--set` to the
/// scenarios whose model has that parameter) builds each model once, overrides included.
pub struct Prepared {
    /// The model, built with the experiment's `[set]` and the overrides in `applied`.
    pub model: crate::graph::Model,
    /// The names of its parameters (after component expansion): the names an override
    /// may give.
    pub param_names: Vec<String>,
    /// The overrides of `extra_set` that were applied: those naming one of
    /// `param_names`, in their order.
    pub applied: Vec<(String, String)>,
    /// Seconds spent reading and building (counted in the run's
    /// [`ExperimentResult::seconds`]).
    pub seconds: f64,
}

/// Read and build the model of `ex` once: the experiment's `[set]`, then those of the
/// front-end's overrides `extra_set` that name one of its parameters (the others are
/// left out, listed by neither; [`super::overrides_per_scenario`] reports an override that
/// no scenario has). Run it with [`run_prepared`].
pub fn prepare(
    ex: &Experiment,
    source: &dyn ModelSource,
    extra_set: &[(String, String)],
) -> Result<Prepared, ModelError> {
    let start = std::time::Instant::now();
    let (text, name) = source.model_text(&ex.model)?;
    let mut spec = crate::model::read_model_str(&name, &text)?;
    for (k, v) in &ex.set {
        spec.set(k, v);
    }
    // the names an override may give: the parameters after component expansion (what
    // the builder matches overrides against)
    let param_names: Vec<String> = if extra_set.is_empty() {
        Vec::new()
    } else {
        let mut expanded = spec.clone();
        crate::components::expand_all(&mut expanded)
            .map_err(|e| crate::model::submodel::with_chain(&spec, e))?;
        expanded.params.iter().map(|p| p.name.clone()).collect()
    };
    let applied: Vec<(String, String)> = extra_set
        .iter()
        .filter(|(k, _)| param_names.contains(k))
        .cloned()
        .collect();
    for (k, v) in &applied {
        spec.set(k, v);
    }
    let model = crate::model::build(&spec)?;
    let param_names = model.params.iter().map(|p| p.name.clone()).collect();
    Ok(Prepared {
        model,
        param_names,
        applied,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Run an experiment on its [`prepare`]d model (not read nor built again for a time or
/// frequency experiment; band and drive-iteration experiments build the models of their
/// own runs from `source`, with the overrides `prepared.applied`).
pub fn run_prepared(
    ex: &Experiment,
    source: &dyn ModelSource,
    prepared: &Prepared,
    control: &RunControl<'_>,
) -> Result<ExperimentResult, ModelError> {
    match &ex.kind {
        Kind::Band(b) => {
            return super::band::run(ex, b, source, &prepared.applied, control.cancel.as_ref())
        }
        Kind::Ilc(s) => {
            return super::ilc::run(ex, s, source, &prepared.applied, control.cancel.as_ref())
        }
        _ => {}
    }
    let start = std::time::Instant::now();
    let sys = compile_for(ex, &prepared.model)?;
    let mut result = run_compiled(ex, &prepared.model, &sys, control)?;
    result.seconds = prepared.seconds + start.elapsed().as_secs_f64();
    Ok(result)
}

/// Run an experiment; `extra_set` are overrides from the command line, applied after the
/// experiment's own.
pub fn run(
    ex: &Experiment,
    source: &dyn ModelSource,
    extra_set: &[(String, String)],
) -> Result<ExperimentResult, ModelError> {
    run_with_progress(ex, source, extra_set, None)
}

/// [`run`], reporting the simulated time of a time experiment to `progress` (see
/// [`crate::sim::simulate_with_progress`]).
pub fn run_with_progress(
    ex: &Experiment,
    source: &dyn ModelSource,
    extra_set: &[(String, String)],
    progress: Option<&dyn Fn(crate::sim::Progress)>,
) -> Result<ExperimentResult, ModelError> {
    run_controlled(
        ex,
        source,
        extra_set,
        &RunControl {
            progress,
            cancel: None,
        },
    )
}

/// How a front-end watches and stops a run of [`run_controlled`].
#[derive(Clone, Default)]
pub struct RunControl<'a> {
    /// Called with the simulated time of a time experiment (see
    /// [`crate::sim::simulate_with_progress`]).
    pub progress: Option<&'a dyn Fn(crate::sim::Progress)>,
    /// Set from outside to stop the simulation after its current step
    /// ([`crate::solve::SolverOptions::cancel`]); the result then has the rows computed so
    /// far, `error` says "interrupted at t = ...", and [`ExperimentResult::interrupted`]
    /// says so.
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// [`run`] with a progress hook and a cancel flag ([`RunControl`]).
pub fn run_controlled(
    ex: &Experiment,
    source: &dyn ModelSource,
    extra_set: &[(String, String)],
    control: &RunControl<'_>,
) -> Result<ExperimentResult, ModelError> {
    match &ex.kind {
        Kind::Band(b) => {
            return super::band::run(ex, b, source, extra_set, control.cancel.as_ref())
        }
        Kind::Ilc(s) => return super::ilc::run(ex, s, source, extra_set, control.cancel.as_ref()),
        _ => {}
    }
    let start = std::time::Instant::now();
    let (text, name) = source.model_text(&ex.model)?;
    let set: Vec<(String, String)> = ex.set.iter().chain(extra_set).cloned().collect();
    let mut spec = crate::model::read_model_str(&name, &text)?;
    for (k, v) in &set {
        spec.set(k, v);
    }
    let model = crate::model::build(&spec)?;
    let sys = compile_for(ex, &model)?;
    let mut result = run_compiled(ex, &model, &sys, control)?;
    result.seconds = start.elapsed().as_secs_f64();
    Ok(result)
}

/// Compile `model` (built from the experiment's model file with its overrides) the way
/// [`run_controlled`] does for a time or frequency experiment (the energy columns, the
/// linearisation inputs). With [`run_compiled`], a caller that runs one model many times
/// (a sweep) compiles once and changes parameters with
/// [`crate::compile::System::set_param_values`].
pub fn compile_for(
    ex: &Experiment,
    model: &crate::graph::Model,
) -> Result<crate::compile::System, ModelError> {
    let inputs = match &ex.kind {
        Kind::Frequency { input, rates, .. } => {
            let mut v = vec![input.clone()];
            v.extend(rates.iter().cloned());
            v
        }
        Kind::Time | Kind::Band(_) | Kind::Ilc(_) => Vec::new(),
    };
    let sys = compile(
        model,
        &CompileOptions {
            energy: ex.energy && matches!(ex.kind, Kind::Time),
            inputs,
            ..Default::default()
        },
    )
    .map_err(|e| {
        ModelError::new(
            ErrorKind::Expression,
            crate::compile::compile_error_place(model, &e),
            e.to_string(),
        )
    })?;
    Ok(sys)
}

/// The rest of [`run_controlled`] for a time or frequency experiment, on a compiled
/// system `sys` of `model` (from [`compile_for`], its parameters at `model`'s values):
/// the solve or the frequency response, then the acceptance checks. `seconds` counts
/// from the call. Band and ILC experiments are not run here (they run many models of
/// their own): they give an empty result.
pub fn run_compiled(
    ex: &Experiment,
    model: &crate::graph::Model,
    sys: &crate::compile::System,
    control: &RunControl<'_>,
) -> Result<ExperimentResult, ModelError> {
    let progress = control.progress;
    let start = std::time::Instant::now();
    let method = match &ex.solver {
        Some(s) => Some(s.parse::<Method>().map_err(|e| {
            ModelError::new(ErrorKind::UnknownName, file_loc(&ex.file), e.to_string())
        })?),
        None => None,
    };
    let overrides = SimOverrides {
        method,
        rtol: ex.rtol,
        atol: ex.atol.clone(),
        t_end: ex.t_end,
        dt_out: ex.dt_out,
        ..SimOverrides::default()
    };
    let mut opts = solver_options(model, sys, &overrides)
        .map_err(|e| ModelError::new(ErrorKind::NonPhysical, file_loc(&ex.file), e.0))?;
    opts.cancel = control.cancel.clone();
    if matches!(ex.kind, Kind::Time) {
        crate::sim::limits::check_result_size(sys, &opts)
            .map_err(|m| ModelError::new(ErrorKind::NonPhysical, file_loc(&ex.file), m))?;
    }
    let mut result = ExperimentResult {
        experiment: ex.clone(),
        sim: None,
        freq: None,
        checks: Vec::new(),
        verify: None,
        error: None,
        seconds: 0.0,
        tables: Vec::new(),
    };
    match &ex.kind {
        Kind::Time => {
            let mut sim = match progress {
                Some(hook) => crate::sim::simulate_with_progress(sys, sys.x0(), &opts, hook),
                None => simulate(sys, &opts),
            };
            if let Some(e) = &sim.error {
                result.error = Some(e.to_string());
            }
            if let Some(v) = &ex.verify {
                result.verify = crate::verify::annotate(sys, &opts, &mut sim, v).ok();
            }
            if !ex.columns.is_empty() {
                let mut idx = Vec::new();
                for c in &ex.columns {
                    let k = sim.names.iter().position(|n| n == c).ok_or_else(|| {
                        ModelError::new(
                            ErrorKind::UnknownName,
                            file_loc(&ex.file),
                            format!(
                                "column '{c}' is not an output of the model (outputs: {})",
                                sim.names.join(", ")
                            ),
                        )
                    })?;
                    idx.push(k);
                }
                // every column is available to the metrics; then only the kept ones
                // stay (no copy of the whole result)
                result.checks = check_time(ex, &sim, result.error.is_none());
                sim.units = idx.iter().map(|&k| sim.units[k].clone()).collect();
                sim.names = ex.columns.clone();
                for r in &mut sim.rows {
                    *r = idx.iter().map(|&k| r[k]).collect();
                }
            } else {
                result.checks = check_time(ex, &sim, result.error.is_none());
            }
            result.sim = Some(sim);
        }
        Kind::Frequency {
            input,
            output,
            f_min,
            f_max,
            points,
            rates,
            response,
            at,
            hold,
            settle,
        } => {
            let req = analysis::OperatingPointRequest {
                at: at.clone(),
                hold: hold.clone(),
                settle: *settle,
            };
            let freq = analysis::FrequencyRequest {
                input: input.clone(),
                output: output.clone(),
                rates: rates.clone(),
                response: *response,
                f_min: *f_min,
                f_max: *f_max,
                points: *points,
            };
            let out = analysis::find_operating_point(sys, &req, &opts)
                .and_then(|op| analysis::frequency_response(sys, op.t, &op.x, &freq))
                .map(|fa| fa.response);
            match out {
                Ok(fr) => {
                    result.checks = check_freq(ex, &fr);
                    result.freq = Some(fr);
                }
                Err(e) => result.error = Some(e.to_string()),
            }
        }
        Kind::Band(_) | Kind::Ilc(_) => {}
    }
    result.seconds = start.elapsed().as_secs_f64();
    Ok(result)
}

impl ExperimentResult {
    /// Whether the run was stopped by its cancel flag ([`RunControl::cancel`]) rather
    /// than finishing or failing: its rows are complete up to then, its acceptance
    /// figures are not meaningful.
    pub fn interrupted(&self) -> bool {
        self.sim
            .as_ref()
            .is_some_and(|s| matches!(s.error, Some(crate::solve::SolveError::Interrupted { .. })))
    }
}
