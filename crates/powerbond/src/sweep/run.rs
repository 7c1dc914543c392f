//! One run of a sweep: its values, the experiment run, its table row.

use super::plan::{value_text, Plan};
use super::table::field;
use super::SweepError;
use crate::compile::System;
use crate::experiment::{self, Experiment, ModelSource};
use crate::model::ModelError;
use crate::spec::ModelSpec;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// A model source with one model text, shared by the worker threads.
pub(super) struct FixedSource {
    pub(super) text: String,
    pub(super) name: String,
}

impl ModelSource for FixedSource {
    fn model_text(&self, _path: &str) -> Result<(String, String), ModelError> {
        Ok((self.text.clone(), self.name.clone()))
    }
}

/// One finished run.
pub(super) struct Row {
    pub(super) index: usize,
    pub(super) line: String,
    pub(super) failed: bool,
    pub(super) interrupted: bool,
    pub(super) all_pass: bool,
}

/// Everything a worker needs for a run.
pub(super) struct Ctx<'a> {
    pub(super) ex: &'a Experiment,
    pub(super) source: &'a FixedSource,
    pub(super) base_set: &'a [(String, String)],
    pub(super) plan: &'a Plan,
    pub(super) n_metrics: usize,
    pub(super) runs_dir: Option<PathBuf>,
    pub(super) width: usize,
    pub(super) cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Compile once, run many: `None` when every run reads, builds and compiles the model
    /// itself (band and ILC experiments).
    pub(super) reuse: Option<&'a Reuse>,
}

/// What a sweep needs to run its model without compiling it for every run: the model
/// file read once, and which varied parameters change the compiled system's structure.
pub(super) struct Reuse {
    /// The model as read, with the experiment's `[set]` and the sweep's `--set` applied.
    pub(super) spec: ModelSpec,
    /// Per varied parameter (in [`Plan::vary`] order): whether its value changes the
    /// compiled system beyond its parameter values (a run with a new value of it
    /// compiles; one compile per distinct value and thread).
    pub(super) structural: Vec<bool>,
}

/// A worker thread's compiled systems (a [`System`] is not `Sync`: one per thread), by
/// the bits of the structural parameters' values.
#[derive(Default)]
pub(super) struct Worker {
    cache: HashMap<Vec<u64>, System>,
}

/// Run the experiment of `ctx` with the varied values `varied` (`--set` pairs) and their
/// SI values `si` on a cached compiled system when there is one for the values of the
/// structural parameters: the model is still built for every run (it checks the values
/// as a model file's values are checked and evaluates them with their units, like
/// `--set`), but only compiled for a new structure.
fn run_reusing(
    ctx: &Ctx<'_>,
    reuse: &Reuse,
    worker: &mut Worker,
    varied: &[(String, String)],
    si: &[f64],
    control: &experiment::RunControl<'_>,
) -> Result<experiment::ExperimentResult, ModelError> {
    let start = std::time::Instant::now();
    let mut spec = reuse.spec.clone();
    for (k, v) in varied {
        spec.set(k, v);
    }
    let model = crate::model::build(&spec)?;
    // A parameter at zero may change the causality a compile chooses (a linear R of
    // zero resistance sets the effort) or be refused by it: such a run compiles afresh.
    let at_zero = si
        .iter()
        .zip(&reuse.structural)
        .any(|(v, s)| !s && v.abs() < f64::MIN_POSITIVE);
    let key: Vec<u64> = si
        .iter()
        .zip(&reuse.structural)
        .filter(|(_, s)| **s)
        .map(|(v, _)| v.to_bits())
        .collect();
    let mut result = if at_zero {
        let sys = experiment::compile_for(ctx.ex, &model)?;
        experiment::run_compiled(ctx.ex, &model, &sys, control)?
    } else {
        if let Some(sys) = worker.cache.get_mut(&key) {
            let values: Vec<f64> = model.params.iter().map(|p| p.value).collect();
            sys.set_param_values(&values).map_err(|e| {
                ModelError::new(
                    crate::model::ErrorKind::Expression,
                    crate::graph::Loc::default(),
                    e.to_string(),
                )
            })?;
        } else {
            let sys = experiment::compile_for(ctx.ex, &model)?;
            worker.cache.insert(key.clone(), sys);
        }
        let sys = worker.cache.get(&key).ok_or_else(|| {
            ModelError::new(
                crate::model::ErrorKind::Expression,
                crate::graph::Loc::default(),
                "internal error: the compiled system of the run is missing",
            )
        })?;
        experiment::run_compiled(ctx.ex, &model, sys, control)?
    };
    result.seconds = start.elapsed().as_secs_f64();
    Ok(result)
}

impl Ctx<'_> {
    /// The varied values of run `r` as `--set` pairs (with the base overrides) and in SI.
    fn values(&self, r: usize) -> (Vec<(String, String)>, Vec<f64>) {
        let vals = self.plan.values(r);
        let mut set: Vec<(String, String)> = self.base_set.to_vec();
        let mut si = Vec::with_capacity(vals.len());
        for (v, x) in self.plan.vary.iter().zip(&vals) {
            let text = value_text(*x, &v.unit);
            si.push(
                crate::units::parse_quantity(&text)
                    .map(|q| q.value)
                    .unwrap_or(*x),
            );
            set.push((v.name.clone(), text));
        }
        (set, si)
    }

    /// The table row of run `r`.
    fn line(
        &self,
        r: usize,
        si: &[f64],
        status: &str,
        cells: &[(String, String)],
        all_pass: bool,
        message: &str,
    ) -> String {
        let mut line = format!("{r}");
        for v in si {
            let _ = write!(line, ",{v}");
        }
        let _ = write!(line, ",{status}");
        for (v, p) in cells {
            let _ = write!(line, ",{v},{p}");
        }
        let _ = write!(
            line,
            ",{},{}",
            if all_pass { "PASS" } else { "FAIL" },
            field(message)
        );
        line
    }

    /// The row of a run that an interruption kept from starting.
    pub(super) fn not_started(&self, r: usize) -> Row {
        let (_, si) = self.values(r);
        let cells = vec![(String::new(), String::new()); self.n_metrics];
        Row {
            index: r,
            line: self.line(
                r,
                &si,
                "interrupted",
                &cells,
                false,
                "interrupted before the run started",
            ),
            failed: false,
            interrupted: true,
            all_pass: false,
        }
    }
}

/// Run `r` and format its table row; only I/O errors are errors.
pub(super) fn run_one(ctx: &Ctx<'_>, worker: &mut Worker, r: usize) -> Result<Row, SweepError> {
    let (set, si) = ctx.values(r);
    let control = experiment::RunControl {
        progress: None,
        cancel: ctx.cancel.clone(),
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match ctx.reuse {
        Some(reuse) => {
            let varied = &set[ctx.base_set.len()..];
            run_reusing(ctx, reuse, worker, varied, &si, &control)
        }
        None => experiment::run_controlled(ctx.ex, ctx.source, &set, &control),
    }));
    if outcome.is_err() {
        // a system left half-changed by a panic is not used again
        worker.cache.clear();
    }
    let mut interrupted = false;
    let mut message = String::new();
    let mut cells = vec![(String::new(), String::new()); ctx.n_metrics];
    let mut all_pass = false;
    let failed = match outcome {
        Err(_) => {
            message = "internal error: the run panicked".into();
            true
        }
        Ok(Err(e)) => {
            message = e.to_string();
            true
        }
        Ok(Ok(res)) => {
            interrupted = res.interrupted();
            all_pass = res.error.is_none() && res.checks.iter().all(|c| c.pass);
            let mut notes = Vec::new();
            for (k, c) in res.checks.iter().enumerate().take(ctx.n_metrics) {
                cells[k] = (
                    format!("{}", c.value),
                    if c.pass { "PASS" } else { "FAIL" }.to_string(),
                );
                if !c.note.is_empty() {
                    notes.push(format!("{}: {}", c.metric, c.note));
                }
            }
            if let Some(e) = &res.error {
                message = e.clone();
            }
            experiment::sweep_cell(&res, &mut cells, &mut notes);
            if !notes.is_empty() {
                if !message.is_empty() {
                    message.push_str("; ");
                }
                message.push_str(&notes.join("; "));
            }
            if let Some(dir) = &ctx.runs_dir {
                let path = dir.join(format!("run-{r:0w$}.csv", w = ctx.width));
                if let Some(sim) = &res.sim {
                    crate::io::write_atomic(&path, |w| sim.write_csv(w))
                        .map_err(|e| SweepError::io("writing", &path, e.source))?;
                } else if let Some(fr) = &res.freq {
                    crate::io::write::write_bytes(&path, fr.to_csv().as_bytes())
                        .map_err(|e| SweepError::io("writing", &path, e.source))?;
                }
            }
            res.error.is_some() && !interrupted
        }
    };
    if interrupted {
        // the metrics of a run cut short are not its figures
        cells = vec![(String::new(), String::new()); ctx.n_metrics];
    }
    let status = match (interrupted, failed) {
        (true, _) => "interrupted",
        (false, true) => "failed",
        (false, false) => "ok",
    };
    Ok(Row {
        index: r,
        line: ctx.line(r, &si, status, &cells, all_pass, &message),
        failed,
        interrupted,
        all_pass,
    })
}
