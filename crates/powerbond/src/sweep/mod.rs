//! Parameter sweeps: one experiment run over a grid or a Monte Carlo sample of model
//! parameters, in parallel, into one tidy table (one row per run: the varied values, the
//! acceptance metrics with PASS/FAIL, the status); shards of a sweep for a cluster and
//! their merging. `powerbond sweep` and `powerbond merge` are front-ends of this module;
//! docs/sweeps.md describes the table.
//!
//! * [`plan`]: the `--vary` specs, the grid and the Monte Carlo draws, the shards;
//! * [`table`]: the table's format, reading it back, [`table::merge`];
//! * [`Sweep`]: a planned sweep of one experiment, [`Sweep::run`] runs it on threads
//!   with a progress callback.
//!
//! # Example: a damping sweep from Rust
//!
//! A mass-spring-damper (m = 1 kg, k = 100 N/m) pushed by a 1 N step force; the damping
//! takes three values. The final position is F/k = 0.01 m whatever the damping, and the
//! table has one row per run:
//!
//! ```
//! use powerbond::experiment::{read_experiment_str, EmbeddedSource};
//! use powerbond::sweep::{Sweep, SweepSpec, SweepRunOptions};
//!
//! static FILES: &[(&str, &str)] = &[(
//!     "msd.toml",
//!     r#"
//!     [model]
//!     name = "msd"
//!     [parameters]
//!     m = "1 kg"
//!     k = "100 N/m"
//!     b = "5 N*s/m"
//!     [elements]
//!     F = { type = "Se", effort = "1 N" }
//!     J = { type = "1" }
//!     M = { type = "I", I = "m", domain = "translation" }
//!     K = { type = "C", C = "1/k" }
//!     D = { type = "R", R = "b" }
//!     [bonds]
//!     b0 = "F -> J"
//!     b1 = "J -> M"
//!     b2 = "J -> K"
//!     b3 = "J -> D"
//!     [outputs]
//!     x = "K.q"
//!     [simulation]
//!     t_end = 5.0
//!     dt_out = 0.01
//!     rtol = 1e-8
//!     atol = 1e-12
//!     "#,
//! )];
//! let text = r#"
//! [experiment]
//! name = "damping"
//! model = "msd.toml"
//! [[acceptance]]
//! metric = "final"
//! signal = "x"
//! target = 0.01
//! tol_percent = 1
//! "#;
//! let ex = read_experiment_str("damping.toml", text)?;
//! let source = EmbeddedSource { files: FILES };
//! let sweep = Sweep::new(SweepSpec {
//!     vary: vec!["b=10,20,40".into()],
//!     ..SweepSpec::new(&ex, &source, text)
//! })?;
//! let out = sweep.run(&SweepRunOptions::default(), &mut |_| {})?;
//! assert_eq!(out.rows, 3);
//! assert_eq!(out.failed, 0);
//! assert_eq!(out.passed, 3); // x(5 s) is within 1 % of F/k for every damping
//! let table = powerbond::sweep::table::Table::parse(&out.table, "sweep.csv".as_ref())?;
//! assert_eq!(table.params(), ["b"]);
//! assert_eq!(table.column("b"), [10.0, 20.0, 40.0]);
//! for x in table.column("final(x)") {
//!     assert!((x - 0.01).abs() < 1e-4, "{x}");
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod arrow_schema;
pub mod cluster;
mod columns;
pub mod parquet;
pub mod plan;
mod run;
pub mod table;

pub use columns::{metric_columns, metric_unit, si_unit};
pub use plan::{parse_shard, parse_vary, resolve, Dist, Plan, Values, Vary};
pub use table::{merge, Merged, Table};

use crate::experiment::{Experiment, Kind, ModelSource};
use crate::model::ModelError;
use run::{run_one, Ctx, FixedSource, Reuse, Row, Worker};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use table::columns;

/// What can go wrong in a sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A bad request: a `--vary` spec, a parameter name, a shard, a table that is not a
    /// sweep table or tables that do not belong together.
    #[error("{0}")]
    Invalid(String),
    /// The experiment's model is bad.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Reading or writing a file. The message names the operating system's error
    /// (`writing out/runs/run-3.csv: No space left on device`), so the error is not also
    /// its [`std::error::Error::source`]: a chain printed whole (`{:#}`) names it once.
    #[error("{what} {path}: {cause}")]
    Io {
        /// "creating", "writing", "reading", "removing".
        what: &'static str,
        /// The file.
        path: String,
        /// What went wrong.
        cause: std::io::Error,
    },
}

impl SweepError {
    /// A bad request.
    pub fn invalid(m: impl Into<String>) -> SweepError {
        SweepError::Invalid(m.into())
    }

    /// An I/O error on `path`.
    pub fn io(what: &'static str, path: &Path, cause: std::io::Error) -> SweepError {
        SweepError::Io {
            what,
            path: path.display().to_string(),
            cause,
        }
    }
}

/// FNV-1a, 64 bit: the sweep id is a hash of what defines the runs.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Most values of a varied parameter [`classify`] compiles the model at.
const PROBES: usize = 5;

/// Per varied parameter of `plan`: whether it is structural. The model (`spec`, with the
/// sweep's fixed overrides) is compiled at up to [`PROBES`] of the parameter's planned
/// values (the smallest, the largest and quantiles between; the other varied parameters
/// at their values in run 0) and the compiled systems are compared
/// ([`crate::compile::System::structure_fingerprint`]): a parameter is structural when
/// they differ. A value at which the model cannot be built or compiled proves nothing
/// (that run fails on its own) and is left out.
fn classify(ex: &Experiment, spec: &crate::spec::ModelSpec, plan: &Plan) -> Vec<bool> {
    let base = plan.values(0);
    (0..plan.vary.len())
        .map(|k| {
            let mut vals: Vec<f64> = (0..plan.total).map(|r| plan.values(r)[k]).collect();
            vals.sort_by(f64::total_cmp);
            vals.dedup_by(|a, b| a.to_bits() == b.to_bits());
            let probes: Vec<f64> = if vals.len() <= PROBES {
                vals
            } else {
                let mut p: Vec<f64> = (0..PROBES)
                    .map(|q| vals[q * (vals.len() - 1) / (PROBES - 1)])
                    .collect();
                p.dedup_by(|a, b| a.to_bits() == b.to_bits());
                p
            };
            let mut first: Option<String> = None;
            for x in probes {
                let mut s = spec.clone();
                for (j, v) in plan.vary.iter().enumerate() {
                    let at = if j == k { x } else { base[j] };
                    s.set(&v.name, &plan::value_text(at, &v.unit));
                }
                let Ok(model) = crate::model::build(&s) else {
                    continue;
                };
                let Ok(sys) = crate::experiment::compile_for(ex, &model) else {
                    continue;
                };
                let f = sys.structure_fingerprint();
                match &first {
                    None => first = Some(f),
                    Some(g) if *g != f => return true,
                    Some(_) => {}
                }
            }
            false
        })
        .collect()
}

/// Most parallel runs per core of a sweep ([`Sweep::threads`]).
pub const MAX_JOBS_PER_CORE: usize = 4;

/// The cores available to this process (1 when unknown).
pub fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// The most threads a sweep runs on: [`MAX_JOBS_PER_CORE`] times [`cores`].
pub fn max_jobs() -> usize {
    MAX_JOBS_PER_CORE * cores()
}

/// What defines a sweep: the experiment, where its model comes from, the varied
/// parameters and the fixed overrides. [`SweepSpec::new`] gives one without variations.
#[derive(Clone)]
pub struct SweepSpec<'a> {
    /// The experiment every run runs.
    pub experiment: &'a Experiment,
    /// Where its model comes from.
    pub source: &'a dyn ModelSource,
    /// The experiment file's text (part of the sweep id).
    pub experiment_text: &'a str,
    /// Where the experiment file is, for the table's header.
    pub experiment_path: String,
    /// The varied parameters, as `powerbond sweep --vary` takes them ([`parse_vary`]).
    pub vary: Vec<String>,
    /// Overrides in every run (NAME, VALUE), names resolved like the varied ones.
    pub set: Vec<(String, String)>,
    /// Monte Carlo samples (needed with a `~` parameter).
    pub samples: Option<usize>,
    /// The seed of the Monte Carlo draws.
    pub seed: u64,
    /// Run only shard I of N (1-based): the runs whose index modulo N is I - 1.
    pub shard: Option<(usize, usize)>,
}

impl<'a> SweepSpec<'a> {
    /// A sweep of `experiment` (its file's text `experiment_text`) with nothing varied
    /// yet, seed 0, every run.
    pub fn new(
        experiment: &'a Experiment,
        source: &'a dyn ModelSource,
        experiment_text: &'a str,
    ) -> SweepSpec<'a> {
        SweepSpec {
            experiment,
            source,
            experiment_text,
            experiment_path: experiment.file.clone(),
            vary: Vec::new(),
            set: Vec::new(),
            samples: None,
            seed: 0,
            shard: None,
        }
    }
}

/// How [`Sweep::run`] runs.
#[derive(Clone, Debug, Default)]
pub struct SweepRunOptions {
    /// Runs in parallel (None: the number of cores).
    pub jobs: Option<usize>,
    /// Write each run's trajectory (or frequency response) as `run-INDEX.csv` here.
    pub runs_dir: Option<PathBuf>,
    /// Set from outside to interrupt the sweep: no new run starts, the running ones stop
    /// after their current step, and the table has every run, those not finished with
    /// status `interrupted` ([`SweepOutcome::interrupted`]).
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// Progress of [`Sweep::run`], reported after each finished run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweepProgress {
    /// Runs finished.
    pub done: usize,
    /// Runs of this sweep (or shard).
    pub of: usize,
    /// Runs that failed so far.
    pub failed: usize,
}

/// What [`Sweep::run`] gives.
#[derive(Clone, Debug)]
pub struct SweepOutcome {
    /// The table (header, columns, rows sorted by run).
    pub table: String,
    /// Runs done.
    pub rows: usize,
    /// Runs that failed (bad values, a failed simulation).
    pub failed: usize,
    /// Runs in which every acceptance bound held.
    pub passed: usize,
    /// Runs stopped or never started because the sweep was interrupted
    /// ([`SweepRunOptions::cancel`]); status `interrupted` in the table.
    pub interrupted: usize,
    /// Runs that built the model from its text. The other runs of a time or frequency
    /// experiment set their values on a model and a compiled system a worker thread
    /// already has (docs/sweeps.md, "Compile once, run many"): a run builds when it is
    /// its thread's first of a structure, when the build's checks of its values cannot
    /// be replayed without it (a sign change, a value the build refuses: the run then
    /// fails with the build's message) or when a value is zero. Band and ILC runs build
    /// their models themselves and are not counted.
    pub builds: usize,
}

/// A planned sweep.
pub struct Sweep {
    ex: Experiment,
    src: FixedSource,
    base_set: Vec<(String, String)>,
    /// The runs.
    pub plan: Plan,
    /// The model's parameter names (after component expansion).
    pub model_params: Vec<String>,
    /// The varied parameters (resolved names).
    pub params: Vec<String>,
    /// The metric columns.
    pub metrics: Vec<String>,
    /// The SI unit of each varied parameter ("-" when dimensionless or unknown).
    pub units: Vec<String>,
    /// The unit of each metric ("" when unknown).
    pub metric_units: Vec<String>,
    /// The sweep id: a hash of what defines the runs (not of paths or of the shard).
    pub id: String,
    /// The shard run, if any.
    pub shard: Option<(usize, usize)>,
    header: String,
    reuse: Option<Reuse>,
}

impl Sweep {
    /// Plan the sweep: read the model, resolve the names, draw the samples.
    pub fn new(spec: SweepSpec<'_>) -> Result<Sweep, SweepError> {
        let ex = spec.experiment;
        let (model_text, model_name) = spec.source.model_text(&ex.model)?;
        let src = FixedSource {
            text: model_text,
            name: model_name,
        };
        // The parameters of the model, with their dimensions (for the units).
        let mut mspec = crate::model::read_model_str(&src.name, &src.text)?;
        for (k, v) in &ex.set {
            mspec.set(k, v);
        }
        let model = crate::model::build(&mspec)?;
        let names: Vec<String> = model.params.iter().map(|p| p.name.clone()).collect();
        let mut base_set = Vec::new();
        for (k, v) in &spec.set {
            let k = resolve(k, &names, "--set").map_err(SweepError::Invalid)?;
            base_set.push((k, v.clone()));
        }
        let mut vary = Vec::new();
        for s in &spec.vary {
            let mut v = parse_vary(s).map_err(SweepError::Invalid)?;
            v.name = resolve(&v.name, &names, "--vary").map_err(SweepError::Invalid)?;
            if vary.iter().any(|w: &Vary| w.name == v.name) {
                return Err(SweepError::invalid(format!(
                    "--vary {}: the parameter is varied twice",
                    v.name
                )));
            }
            if base_set.iter().any(|(k, _)| *k == v.name) {
                return Err(SweepError::invalid(format!(
                    "--vary {}: the parameter is also given to --set",
                    v.name
                )));
            }
            vary.push(v);
        }
        let plan = Plan::new(vary, spec.samples, spec.seed).map_err(SweepError::Invalid)?;
        if let Some((i, n)) = spec.shard {
            if i == 0 || n == 0 || i > n {
                return Err(SweepError::invalid(format!(
                    "shard {i}/{n}: need 1 <= I <= N"
                )));
            }
        }
        let params: Vec<String> = plan.vary.iter().map(|v| v.name.clone()).collect();
        let reuse = match ex.kind {
            Kind::Time | Kind::Frequency { .. } => {
                let mut spec = mspec.clone();
                for (k, v) in &base_set {
                    spec.set(k, v);
                }
                let structural = classify(ex, &spec, &plan);
                Some(Reuse { spec, structural })
            }
            Kind::Band(_) | Kind::Ilc(_) => None,
        };
        let metrics = metric_columns(ex);
        let units: Vec<String> = params
            .iter()
            .map(|n| {
                si_unit(
                    model
                        .params
                        .iter()
                        .find(|p| &p.name == n)
                        .and_then(|p| p.dim),
                )
            })
            .collect();
        // A metric in its signal's unit (max(x), final(x)) takes the output's unit
        // inferred from the model (`System::output_units`, the CSV header's unit).
        let out_names: Vec<String> = model.outputs.iter().map(|o| o.name.clone()).collect();
        let out_units = crate::compile::output_units::output_units(&model, &out_names, false);
        let metric_units: Vec<String> = metrics
            .iter()
            .zip(&ex.acceptance)
            .map(|(m, a)| {
                let unit = a.signal.as_ref().and_then(|s| {
                    out_names
                        .iter()
                        .position(|n| n == s)
                        .and_then(|k| out_units.get(k))
                        .filter(|u| !u.is_unknown())
                        .map(|u| u.symbol().to_string())
                });
                metric_unit(m, unit.as_deref())
            })
            .collect();

        let mut key = spec.experiment_text.as_bytes().to_vec();
        key.extend_from_slice(src.text.as_bytes());
        let mut tail = format!(
            "|{}|seed={}|samples={:?}",
            env!("CARGO_PKG_VERSION"),
            spec.seed,
            spec.samples
        );
        for v in &plan.vary {
            let _ = write!(tail, "|{}{}", v.name, v.spec);
        }
        for (k, v) in &base_set {
            let _ = write!(tail, "|set {k}={v}");
        }
        if let Some(v) = &ex.verify {
            let _ = write!(tail, "|verify {:?} {}", v.method, v.threshold);
        }
        key.extend_from_slice(tail.as_bytes());
        let id = format!("{:016x}", fnv1a(&key));

        let mut header = String::new();
        let _ = writeln!(
            header,
            "# powerbond sweep table (docs/sweeps.md); read with pandas.read_csv(path, comment=\"#\")"
        );
        let _ = writeln!(header, "# sweep_id: {id}");
        let _ = writeln!(
            header,
            "# experiment: {} ({})",
            ex.name, spec.experiment_path
        );
        let _ = writeln!(header, "# runs: {}", plan.total);
        for v in &plan.vary {
            let _ = writeln!(header, "# vary: {}{}", v.name, v.spec);
        }
        if spec.samples.is_some() {
            let _ = writeln!(header, "# samples: {} seed: {}", plan.samples, spec.seed);
        }
        for (k, v) in &base_set {
            let _ = writeln!(header, "# set: {k}={v}");
        }
        let _ = writeln!(
            header,
            "# units: {}",
            params
                .iter()
                .zip(&units)
                .map(|(p, u)| format!("{p}={u}"))
                .collect::<Vec<_>>()
                .join("; ")
        );
        let known: Vec<String> = metrics
            .iter()
            .zip(&metric_units)
            .filter(|(_, u)| !u.is_empty())
            .map(|(m, u)| format!("{m}={u}"))
            .collect();
        if !known.is_empty() {
            let _ = writeln!(header, "# metric_units: {}", known.join("; "));
        }
        Ok(Sweep {
            ex: ex.clone(),
            src,
            base_set,
            plan,
            model_params: names,
            params,
            metrics,
            units,
            metric_units,
            id,
            shard: spec.shard,
            header,
            reuse,
        })
    }

    /// The varied parameters (in [`Sweep::params`] order) whose values change the compiled
    /// system's structure: a run with a new value of one of them compiles the model, once
    /// per distinct value and thread; the others are set on a compiled system
    /// ([`crate::compile::System::set_param_values`]). Empty for band and ILC experiments,
    /// whose runs build their own models.
    pub fn structural_params(&self) -> Vec<String> {
        match &self.reuse {
            Some(r) => self
                .params
                .iter()
                .zip(&r.structural)
                .filter(|(_, s)| **s)
                .map(|(p, _)| p.clone())
                .collect(),
            None => Vec::new(),
        }
    }

    /// The experiment.
    pub fn experiment(&self) -> &Experiment {
        &self.ex
    }

    /// The indices of the runs of this sweep (or shard).
    pub fn indices(&self) -> Vec<usize> {
        match self.shard {
            Some((i, n)) => (0..self.plan.total).filter(|r| r % n == i - 1).collect(),
            None => (0..self.plan.total).collect(),
        }
    }

    /// The table's file name: `sweep.csv`, or `sweep-shard-I-of-N.csv` for a shard.
    pub fn table_name(&self) -> String {
        match self.shard {
            Some((i, n)) => format!("sweep-shard-{i}-of-{n}.csv"),
            None => "sweep.csv".into(),
        }
    }

    /// The lock file of this sweep's output folder: `.sweep.csv.lock`, or
    /// `.sweep-shard-I-of-N.csv.lock` for a shard (the shards of one sweep may write into
    /// one folder, two processes writing the same table may not; [`crate::io::lock`]).
    pub fn lock_name(&self) -> String {
        format!(".{}.lock", self.table_name())
    }

    /// The trajectory file name of run `r` (`run-007.csv`, zero-padded to the digits of
    /// the last run index).
    pub fn run_file_name(&self, r: usize) -> String {
        let width = format!("{}", self.plan.total.saturating_sub(1)).len();
        format!("run-{r:0width$}.csv")
    }

    /// Remove from `runs_dir` the trajectory files (`run-DIGITS.csv`) that are not files
    /// of this sweep, so that an earlier, larger sweep's files do not look like part of
    /// this one; with `keep_own` false (no trajectories asked for) every run file goes.
    /// Returns how many were removed. Other files are left alone.
    pub fn remove_stale_runs(&self, runs_dir: &Path, keep_own: bool) -> Result<usize, SweepError> {
        let entries = match std::fs::read_dir(runs_dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
            Err(e) => return Err(SweepError::io("reading", runs_dir, e)),
        };
        let width = format!("{}", self.plan.total.saturating_sub(1)).len();
        let mut removed = 0;
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(digits) = name
                .strip_prefix("run-")
                .and_then(|n| n.strip_suffix(".csv"))
            else {
                continue;
            };
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                continue;
            }
            let own = keep_own
                && digits.len() == width
                && digits.parse::<usize>().is_ok_and(|r| r < self.plan.total);
            if !own {
                let path = entry.path();
                std::fs::remove_file(&path).map_err(|e| SweepError::io("removing", &path, e))?;
                removed += 1;
            }
        }
        Ok(removed)
    }

    /// The threads `opts` asks for, for this many runs, at most
    /// [`MAX_JOBS_PER_CORE`] per core (each thread holds a model and a result in memory;
    /// more threads than that only multiply the memory).
    pub fn threads(&self, opts: &SweepRunOptions) -> usize {
        let cores = cores();
        let jobs = opts.jobs.unwrap_or(cores).min(max_jobs());
        jobs.min(self.indices().len()).max(1)
    }

    /// Run the sweep on [`Sweep::threads`] threads, calling `progress` (on the calling
    /// thread) after each run. A run that fails is a row with status `failed` and its
    /// message; only I/O errors (writing a trajectory) stop the sweep.
    pub fn run(
        &self,
        opts: &SweepRunOptions,
        progress: &mut dyn FnMut(SweepProgress),
    ) -> Result<SweepOutcome, SweepError> {
        if opts.jobs == Some(0) {
            return Err(SweepError::invalid("--jobs must be at least 1"));
        }
        let indices = self.indices();
        if let Some(d) = &opts.runs_dir {
            std::fs::create_dir_all(d).map_err(|e| SweepError::io("creating", d, e))?;
        }
        let ctx = Ctx {
            ex: &self.ex,
            source: &self.src,
            base_set: &self.base_set,
            plan: &self.plan,
            n_metrics: self.metrics.len(),
            runs_dir: opts.runs_dir.clone(),
            width: format!("{}", self.plan.total.saturating_sub(1)).len(),
            cancel: opts.cancel.clone(),
            reuse: self.reuse.as_ref(),
        };
        let cancelled = || {
            opts.cancel
                .as_ref()
                .is_some_and(|c| c.load(Ordering::Relaxed))
        };
        let threads = self.threads(opts);
        let next = AtomicUsize::new(0);
        let builds = AtomicUsize::new(0);
        let (tx, rx) = std::sync::mpsc::channel::<Result<Row, SweepError>>();
        let mut rows: Vec<Row> = Vec::with_capacity(indices.len());
        let mut first_err: Option<SweepError> = None;
        std::thread::scope(|scope| {
            for _ in 0..threads {
                let tx = tx.clone();
                let (ctx, next, indices, builds) = (&ctx, &next, &indices, &builds);
                scope.spawn(move || {
                    let mut worker = Worker::default();
                    loop {
                        if cancelled() {
                            break;
                        }
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&r) = indices.get(k) else { break };
                        let res = run_one(ctx, &mut worker, r);
                        let stop = res.is_err();
                        if tx.send(res).is_err() || stop {
                            // An I/O error: stop handing out runs.
                            next.store(usize::MAX / 2, Ordering::Relaxed);
                            break;
                        }
                    }
                    builds.fetch_add(worker.builds, Ordering::Relaxed);
                });
            }
            drop(tx);
            let mut failed = 0;
            for res in rx {
                match res {
                    Ok(row) => {
                        failed += usize::from(row.failed);
                        rows.push(row);
                        progress(SweepProgress {
                            done: rows.len(),
                            of: indices.len(),
                            failed,
                        });
                    }
                    Err(e) => {
                        first_err.get_or_insert(e);
                    }
                }
            }
        });
        if let Some(e) = first_err {
            return Err(e);
        }
        if rows.len() < indices.len() {
            // interrupted: the runs that did not start
            let mut done = vec![false; self.plan.total];
            for r in &rows {
                done[r.index] = true;
            }
            for &r in &indices {
                if !done[r] {
                    rows.push(ctx.not_started(r));
                }
            }
        }
        rows.sort_by_key(|r| r.index);
        let mut table = self.header.clone();
        table.push_str(&match self.shard {
            Some((i, n)) => format!("# shard: {i}/{n} (runs with index % {n} == {})\n", i - 1),
            None => "# shard: all\n".to_string(),
        });
        let _ = writeln!(table, "{}", columns(&self.params, &self.metrics));
        for r in &rows {
            let _ = writeln!(table, "{}", r.line);
        }
        Ok(SweepOutcome {
            table,
            rows: rows.len(),
            failed: rows.iter().filter(|r| r.failed).count(),
            passed: rows.iter().filter(|r| r.all_pass).count(),
            interrupted: rows.iter().filter(|r| r.interrupted).count(),
            builds: builds.load(Ordering::Relaxed),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::SweepError;

    /// An I/O error is named once, in the message and not again as the source, however
    /// the chain is printed.
    #[test]
    fn io_error_is_named_once() {
        let e = SweepError::io(
            "writing",
            "out/run-1.csv".as_ref(),
            std::io::Error::other("disk full"),
        );
        assert_eq!(e.to_string(), "writing out/run-1.csv: disk full");
        assert!(std::error::Error::source(&e).is_none());
        // the whole chain, as anyhow's `{:#}` prints it
        let top = crate::Error::Sweep(e);
        let mut whole = top.to_string();
        let mut s = std::error::Error::source(&top);
        while let Some(c) = s {
            whole.push_str(&format!(": {c}"));
            s = c.source();
        }
        assert_eq!(whole.matches("disk full").count(), 1, "{whole}");
    }
}
