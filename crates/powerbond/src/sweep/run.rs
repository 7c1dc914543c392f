//! One run of a sweep: its values, the experiment run, its table row.

use super::plan::{value_text, Plan};
use super::table::field;
use super::SweepError;
use crate::compile::System;
use crate::experiment::{self, Experiment, ModelSource};
use crate::model::build::revalue::{literal_value, Revalue};
use crate::model::ModelError;
use crate::spec::ModelSpec;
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

/// Most compiled systems a worker thread keeps (one per set of values of the structural
/// parameters): beyond this the least recently used one is dropped, so a sweep over many
/// structures (hose segment counts) holds at most this many systems per thread.
pub(super) const MAX_SYSTEMS: usize = 8;

/// A compiled system of a worker and the model it was built from, whose parameter values
/// [`Revalue`] changes for a run of the same structure.
pub(super) struct Entry {
    sys: System,
    model: crate::graph::Model,
    revalue: Revalue,
    /// The model's index of each varied parameter (in [`Plan::vary`] order).
    index: Vec<Option<usize>>,
    /// The SI values of the varied parameters in the run that built the model.
    base: Vec<f64>,
}

/// A small cache that keeps its `limit` most recently used values.
pub(super) struct Lru<K, V> {
    limit: usize,
    tick: u64,
    items: Vec<(K, V, u64)>,
}

impl<K: PartialEq, V> Lru<K, V> {
    /// An empty cache of at most `limit` (at least 1) values.
    pub(super) fn new(limit: usize) -> Lru<K, V> {
        Lru {
            limit: limit.max(1),
            tick: 0,
            items: Vec::new(),
        }
    }

    /// The value of `key`, now the most recently used.
    pub(super) fn get_mut(&mut self, key: &K) -> Option<&mut V> {
        self.tick += 1;
        let tick = self.tick;
        self.items.iter_mut().find(|(k, _, _)| k == key).map(|it| {
            it.2 = tick;
            &mut it.1
        })
    }

    /// Insert `value` for `key` (a new key), dropping the least recently used value when
    /// the cache is full; returns the inserted value.
    pub(super) fn insert(&mut self, key: K, value: V) -> &mut V {
        self.items.retain(|(k, _, _)| *k != key);
        if self.items.len() >= self.limit {
            if let Some(old) = (0..self.items.len()).min_by_key(|&i| self.items[i].2) {
                self.items.swap_remove(old);
            }
        }
        self.tick += 1;
        self.items.push((key, value, self.tick));
        let last = self.items.len() - 1;
        &mut self.items[last].1
    }

    /// How many values it holds.
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.items.len()
    }

    /// Drop every value.
    pub(super) fn clear(&mut self) {
        self.items.clear();
    }
}

/// A worker thread's compiled systems (a [`System`] is not `Sync`: one per thread), by
/// the bits of the structural parameters' values, and what its runs did.
pub(super) struct Worker {
    cache: Lru<Vec<u64>, Entry>,
    /// Runs that built the model from its text (the others changed the values of a
    /// built model: [`Revalue`]).
    pub(super) builds: usize,
}

impl Default for Worker {
    fn default() -> Worker {
        Worker {
            cache: Lru::new(MAX_SYSTEMS),
            builds: 0,
        }
    }
}

/// The values of run `varied` (`--set` pairs of the varied parameters, `si` their SI
/// values) set on `entry`'s model without a build, when they differ from the entry's
/// only in values the build checks the same way: each non-structural value finite, of
/// the sign of the entry's, a literal; the derived parameters and the build's checks
/// then evaluated again ([`Revalue::apply`]). False (nothing changed) otherwise.
fn revalue(entry: &mut Entry, reuse: &Reuse, varied: &[(String, String)], si: &[f64]) -> bool {
    let mut set = Vec::with_capacity(varied.len());
    for (k, (_, text)) in varied.iter().enumerate() {
        let (Some(Some(i)), Some(&x), Some(&b)) =
            (entry.index.get(k), si.get(k), entry.base.get(k))
        else {
            return false;
        };
        let structural = reuse.structural.get(k).copied().unwrap_or(true);
        // a sign change may change what the text is (a number, a negated number) to
        // the build's checks of units: such a run builds
        if !structural && (!x.is_finite() || x.is_sign_negative() != b.is_sign_negative()) {
            return false;
        }
        match literal_value(text) {
            Some(v) => set.push((*i, v)),
            None => return false,
        }
    }
    entry.revalue.apply(&mut entry.model, &set)
}

/// Run the experiment of `ctx` with the varied values `varied` (`--set` pairs) and their
/// SI values `si` on a cached compiled system when there is one for the values of the
/// structural parameters. A run that changes only values the build checks in ways it
/// can replay ([`revalue`]) neither builds nor compiles; another run of a cached
/// structure builds the model (for the build's checks and messages) but does not
/// compile it; a new structure builds and compiles.
fn run_reusing(
    ctx: &Ctx<'_>,
    reuse: &Reuse,
    worker: &mut Worker,
    varied: &[(String, String)],
    si: &[f64],
    control: &experiment::RunControl<'_>,
) -> Result<experiment::ExperimentResult, ModelError> {
    let start = std::time::Instant::now();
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
    let internal = |m: String| {
        ModelError::new(
            crate::model::ErrorKind::Expression,
            crate::graph::Loc::default(),
            m,
        )
    };
    if !at_zero {
        if let Some(entry) = worker.cache.get_mut(&key) {
            if revalue(entry, reuse, varied, si) {
                let values: Vec<f64> = entry.model.params.iter().map(|p| p.value).collect();
                entry
                    .sys
                    .set_param_values(&values)
                    .map_err(|e| internal(e.to_string()))?;
                let mut result =
                    experiment::run_compiled(ctx.ex, &entry.model, &entry.sys, control)?;
                result.seconds = start.elapsed().as_secs_f64();
                return Ok(result);
            }
        }
    }
    let mut spec = reuse.spec.clone();
    for (k, v) in varied {
        spec.set(k, v);
    }
    worker.builds += 1;
    let (model, checks) = crate::model::build::build_checked(&spec)?;
    let mut result = if at_zero {
        let sys = experiment::compile_for(ctx.ex, &model)?;
        experiment::run_compiled(ctx.ex, &model, &sys, control)?
    } else if let Some(entry) = worker.cache.get_mut(&key) {
        let values: Vec<f64> = model.params.iter().map(|p| p.value).collect();
        entry
            .sys
            .set_param_values(&values)
            .map_err(|e| internal(e.to_string()))?;
        experiment::run_compiled(ctx.ex, &model, &entry.sys, control)?
    } else {
        let sys = experiment::compile_for(ctx.ex, &model)?;
        let index = varied
            .iter()
            .map(|(k, _)| model.params.iter().position(|p| &p.name == k))
            .collect();
        let revalue = Revalue::new(&model, checks);
        let entry = worker.cache.insert(
            key,
            Entry {
                sys,
                model,
                revalue,
                index,
                base: si.to_vec(),
            },
        );
        experiment::run_compiled(ctx.ex, &entry.model, &entry.sys, control)?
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

#[cfg(test)]
mod tests {
    use super::Lru;

    /// The cache holds at most its limit and drops the least recently used value.
    #[test]
    fn lru_is_bounded() {
        let mut c: Lru<u32, String> = Lru::new(3);
        for k in 0..3 {
            c.insert(k, format!("v{k}"));
        }
        assert_eq!(c.len(), 3);
        // 0 used now: 1 is the least recently used
        assert_eq!(c.get_mut(&0).map(|v| v.clone()), Some("v0".into()));
        c.insert(3, "v3".into());
        assert_eq!(c.len(), 3);
        assert!(c.get_mut(&1).is_none(), "1 was dropped");
        for k in [0, 2, 3] {
            assert!(c.get_mut(&k).is_some(), "{k} is kept");
        }
        // a hundred more keys: never more than three
        for k in 10..110 {
            c.insert(k, String::new());
            assert!(c.len() <= 3);
        }
        assert!(c.get_mut(&109).is_some() && c.get_mut(&108).is_some());
        c.clear();
        assert_eq!(c.len(), 0);
    }
}
