//! `powerbond sweep` and `powerbond merge`: the arguments, the progress bar, the printed
//! summary and the files of a sweep; planning, running, the table and merging are the
//! library's [`powerbond::sweep`], the job files of `--emit` its `sweep::cluster`, the
//! figures `powerbond-plot`'s. See docs/sweeps.md.

use crate::{bad_input, plot, progress, Failure};
use anyhow::{anyhow, Context};
use powerbond::sweep::table::{ranges, resolve_plot, Table};
use powerbond::sweep::{Sweep, SweepRunOptions, SweepSpec};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The arguments of `powerbond sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Experiment file (TOML), as for `powerbond run`.
    pub experiment: PathBuf,
    /// A varied model parameter (a name `--set` accepts; a unique last part such as K_p
    /// for ctl.K_p also works): NAME=START:STOP:COUNT (COUNT values, both ends included),
    /// NAME=V1,V2,... (a list), or NAME~normal(MEAN,SD), NAME~uniform(LOW,HIGH),
    /// NAME~lognormal(MU,SIGMA) (Monte Carlo, ln of the value normal; needs --samples). A
    /// unit may follow, for every value: "P_S=180:210:4 bar". Repeat for more parameters:
    /// the grid is the cartesian product, the first --vary varying slowest.
    #[arg(long = "vary", value_name = "SPEC", required = true)]
    pub vary: Vec<String>,
    /// Monte Carlo samples drawn for the ~ parameters (for each grid point, the same
    /// samples).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the Monte Carlo draws (ChaCha8); the same seed gives the same table
    /// whatever --jobs and --shard.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Runs in parallel (default: the number of cores).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (1 <= I <= N): the runs whose index modulo N is I - 1. The
    /// table is then sweep-shard-I-of-N.csv; join the shards with `powerbond merge`.
    /// `auto`: I and N from a Slurm job array's task (SLURM_ARRAY_TASK_ID, _MIN, _COUNT
    /// or _MAX) or a Kubernetes Indexed Job's pod (JOB_COMPLETION_INDEX and
    /// POWERBOND_SHARD_COUNT).
    #[arg(long, value_name = "I/N|auto")]
    pub shard: Option<String>,
    /// Do not run: write the job files that run this sweep in --shards shards on a
    /// cluster and merge them into OUT/sweep.csv, into DIR: `slurm` (sweep.sbatch, a job
    /// array; merge.sbatch; submit.sh) or `k8s` (sweep-job.yaml, an Indexed Job;
    /// merge-job.yaml; submit-k8s.sh). See docs/sweeps.md.
    #[arg(long, num_args = 2, value_names = ["slurm|k8s", "DIR"], conflicts_with = "shard")]
    pub emit: Option<Vec<String>>,
    /// Shards of --emit (default: 8, at most the number of runs).
    #[arg(long, value_name = "N", requires = "emit")]
    pub shards: Option<usize>,
    /// Container image of --emit k8s (it must hold the powerbond program).
    #[arg(
        long,
        value_name = "IMAGE",
        default_value = "powerbond:latest",
        requires = "emit"
    )]
    pub image: String,
    /// Persistent volume claim of --emit k8s, mounted at /work in every pod (the
    /// experiment, its model and --out are paths relative to it).
    #[arg(
        long,
        value_name = "NAME",
        default_value = "powerbond-work",
        requires = "emit"
    )]
    pub claim: String,
    /// Output folder for sweep.csv, the plots and the trajectories.
    #[arg(long, short, default_value = "out")]
    pub out: PathBuf,
    /// Also write each run's trajectory (or frequency response) as runs/run-INDEX.csv.
    #[arg(long)]
    pub trajectories: bool,
    /// Plot a metric against a varied parameter (repeatable); default: each metric
    /// against the first varied parameter. METRIC is a column of the table, or its name
    /// without the signal (overshoot_percent for overshoot_percent(x)).
    #[arg(long = "plot", value_name = "METRIC:PARAM")]
    pub plot: Vec<String>,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Override a parameter in every run: NAME=VALUE ("P_S=210 bar").
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Print nothing but errors (and no progress bar).
    #[arg(long)]
    pub quiet: bool,
    /// Convergence check of every run (as `simulate --verify[=METHOD]`): a `verify` column
    /// with the largest difference relative to an output's range, `verify_pass` FAIL above
    /// --verify-threshold (default 1e-3), the outputs named in `message`.
    #[arg(long, value_name = "METHOD", num_args = 0..=1, require_equals = true, default_missing_value = "")]
    pub verify: Option<String>,
    /// Threshold of --verify (default 1e-3).
    #[arg(long, value_name = "FRACTION", requires = "verify")]
    pub verify_threshold: Option<f64>,
    /// `parquet`: also write the table as Apache Parquet (sweep.parquet beside
    /// sweep.csv; units in the file's metadata, docs/sweeps.md). `merge` reads either.
    #[arg(long, value_name = "csv|parquet", default_value = "csv", value_parser = ["csv", "parquet"])]
    pub table_format: String,
}

/// The arguments of `powerbond merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shards' tables (sweep-shard-I-of-N.csv, or .parquet as `--table-format parquet`
    /// writes them), in any order.
    #[arg(required = true)]
    pub tables: Vec<PathBuf>,
    /// The merged table to write: Parquet when its name ends in `.parquet`, CSV otherwise.
    #[arg(long, short, default_value = "sweep.csv")]
    pub out: PathBuf,
    /// Write the merged table even when runs are missing (they are listed on standard
    /// error).
    #[arg(long)]
    pub allow_missing: bool,
    /// Plot a metric against a varied parameter, next to the merged table (repeatable).
    #[arg(long = "plot", value_name = "METRIC:PARAM")]
    pub plot: Vec<String>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

fn sweep_failure(e: powerbond::sweep::SweepError) -> Failure {
    crate::failure(powerbond::Error::Sweep(e))
}

/// `powerbond sweep`.
pub fn sweep(a: SweepArgs) -> Result<(), Failure> {
    let bad = |m: String| bad_input(anyhow!(m));
    if a.experiment.is_dir() {
        return Err(bad(format!(
            "{} is a folder: a sweep runs one experiment file",
            a.experiment.display()
        )));
    }
    let mut list = powerbond::experiment::from_path(&a.experiment).map_err(crate::failure)?;
    let (mut ex, source) = list
        .pop()
        .ok_or_else(|| bad(format!("no experiment in {}", a.experiment.display())))?;
    if let Some(m) = &a.verify {
        ex.verify = Some(
            powerbond::verify::VerifyOptions::from_flag(m, a.verify_threshold)
                .map_err(|e| bad(format!("--{e}")))?,
        );
    }
    let mut set = Vec::new();
    for s in &a.set {
        set.push(crate::parse_set(s)?);
    }
    let shard = match a.shard.as_deref().map(str::trim) {
        Some("auto") => Some(
            powerbond::sweep::cluster::shard_from_env(&|k| std::env::var(k).ok()).map_err(bad)?,
        ),
        Some(s) => Some(powerbond::sweep::parse_shard(s).map_err(bad)?),
        None => None,
    };
    if a.jobs == Some(0) {
        return Err(bad("--jobs must be at least 1".into()));
    }
    if let Some(j) = a.jobs.filter(|j| *j > powerbond::sweep::max_jobs()) {
        eprintln!(
            "warning: --jobs {j} is more than {} per core on {} cores: running {} at a time (more only multiply the memory)",
            powerbond::sweep::MAX_JOBS_PER_CORE,
            powerbond::sweep::cores(),
            powerbond::sweep::max_jobs()
        );
    }
    // The experiment's text is part of the sweep id.
    let exp_bytes =
        powerbond::io::read_bounded(&a.experiment, powerbond::model::MAX_FILE_BYTES as u64)
            .map_err(|e| bad_input(anyhow!("reading {e}")))?;
    let exp_text = String::from_utf8_lossy(&exp_bytes);
    let sw = Sweep::new(SweepSpec {
        experiment_path: a.experiment.display().to_string(),
        vary: a.vary.clone(),
        set,
        samples: a.samples,
        seed: a.seed,
        shard,
        ..SweepSpec::new(&ex, source.as_ref(), &exp_text)
    })
    .map_err(sweep_failure)?;
    if let Some(e) = &a.emit {
        return emit(&a, &sw, e);
    }
    let indices = sw.indices();
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating the output folder {}", a.out.display()))?;
    // held until the table is written: a second process writing this table is refused
    let _lock = powerbond::io::FolderLock::acquire_named(&a.out, &sw.lock_name())?;
    let removed = sw
        .remove_stale_runs(&a.out.join("runs"), a.trajectories)
        .map_err(sweep_failure)?;
    if removed > 0 && !a.quiet {
        eprintln!(
            "note: removed {removed} trajectory files of an earlier sweep from {}",
            a.out.join("runs").display()
        );
    }
    let opts = SweepRunOptions {
        jobs: a.jobs,
        runs_dir: a.trajectories.then(|| a.out.join("runs")),
        cancel: Some(crate::signals::cancel_flag()),
    };
    let plots: Vec<(String, String)> = if a.no_plots {
        Vec::new()
    } else {
        plot::sweep_plot_pairs(&a.plot, &sw.metrics, &sw.params, &sw.model_params)
            .map_err(|m| bad_input(anyhow!(m)))?
    };
    if !a.quiet {
        eprintln!(
            "sweep {} of {}: {} runs{} on {} threads",
            sw.id,
            crate::tname(&ex.name),
            indices.len(),
            match shard {
                Some((i, n)) => format!(" (shard {i}/{n} of {})", sw.plan.total),
                None => String::new(),
            },
            sw.threads(&opts)
        );
    }
    let start = std::time::Instant::now();
    let pb = progress::runs_bar(indices.len() as u64, a.quiet);
    let outcome = sw.run(&opts, &mut |p| {
        pb.set_position(p.done as u64);
        if p.failed > 0 {
            pb.set_message(format!(", {} failed", p.failed));
        }
    });
    pb.finish_and_clear();
    let outcome = outcome.map_err(sweep_failure)?;
    let file = a.out.join(sw.table_name());
    crate::output::save(&file, outcome.table.as_bytes())?;
    let parsed = Table::parse(&outcome.table, &file).map_err(sweep_failure)?;
    let mut written = vec![file.display().to_string()];
    if a.table_format == "parquet" {
        let pq = file.with_extension("parquet");
        let bytes = powerbond::sweep::parquet::to_parquet(&parsed).map_err(sweep_failure)?;
        crate::output::save(&pq, &bytes)?;
        written.push(pq.display().to_string());
    }
    if shard.is_none() {
        for (m, p) in &plots {
            written.extend(draw_plot(&parsed, m, p, &a.out)?);
        }
    }
    let (rows, failed, passed) = (outcome.rows, outcome.failed, outcome.passed);
    if outcome.interrupted > 0 {
        return Err(crate::interrupted(anyhow!(
            "sweep interrupted by {}: {} of {rows} runs finished; the table {} has every run, the {} others with status 'interrupted'",
            crate::signal_name(),
            rows - outcome.interrupted,
            file.display(),
            outcome.interrupted
        )));
    }
    if !a.quiet {
        let mut o = String::new();
        if rows <= 40 {
            o.push_str(&parsed.text_table());
        }
        let _ = writeln!(
            o,
            "{rows} runs: {} ok, {failed} failed; all acceptance bounds held in {passed} ({:.2} s)",
            rows - failed,
            start.elapsed().as_secs_f64()
        );
        for w in &written {
            let _ = writeln!(o, "written {w}");
        }
        std::io::Write::write_all(&mut std::io::stdout().lock(), crate::term(&o).as_bytes())?;
    }
    if failed > 0 {
        return Err(crate::failed(anyhow!(
            "{failed} of {rows} runs failed (see the status and message columns of {})",
            file.display()
        )));
    }
    Ok(())
}

/// `powerbond sweep ... --emit slurm|k8s DIR`: the job files of a sharded run of `sw`
/// (made by the library's [`powerbond::sweep::cluster`]), written into DIR.
fn emit(a: &SweepArgs, sw: &Sweep, e: &[String]) -> Result<(), Failure> {
    use powerbond::sweep::cluster::{shard_count, Scheduler, SweepCommand, Target};
    let bad = |m: String| bad_input(anyhow!(m));
    let (kind, dir) = match e {
        [k, d] => (k.as_str(), PathBuf::from(d)),
        _ => return Err(bad("--emit takes a kind (slurm or k8s) and a folder".into())),
    };
    let shards = shard_count(a.shards, sw.plan.total).map_err(bad)?;
    let scheduler = Scheduler::parse(kind).map_err(bad)?;
    // The paths as given: Slurm tasks start in this folder (on the cluster's shared file
    // system), Kubernetes pods in the volume's root; the tables then name the experiment
    // as a sweep run here does.
    let cwd = std::env::current_dir()
        .context("finding the current folder")?
        .display()
        .to_string();
    let cmd = SweepCommand {
        experiment: a.experiment.display().to_string(),
        vary: a.vary.clone(),
        samples: a.samples,
        seed: a.seed,
        set: a.set.clone(),
        trajectories: a.trajectories,
        verify: a.verify.clone(),
        verify_threshold: a.verify_threshold,
        plot: a.plot.clone(),
        out: a.out.display().to_string(),
        jobs: a.jobs,
    };
    let target = match scheduler {
        Scheduler::Kubernetes => Target::Kubernetes {
            image: a.image.clone(),
            claim: a.claim.clone(),
        },
        Scheduler::Slurm => Target::Slurm {
            program: std::env::current_exe()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|_| "powerbond".into()),
            dir: std::path::absolute(&dir)
                .unwrap_or_else(|_| dir.clone())
                .display()
                .to_string(),
            workdir: cwd,
        },
    };
    let files = cmd.job_files(&sw.id, shards, &target);
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("creating the folder {}", dir.display()))?;
    let mut o = format!(
        "sweep {}: {} runs in {shards} shards; job files for {}:\n",
        sw.id,
        sw.plan.total,
        scheduler.name()
    );
    for (name, text) in &files {
        let f = dir.join(name);
        crate::output::save(&f, text.as_bytes())?;
        if name.ends_with(".sh") {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o755))
                    .with_context(|| format!("making {} executable", f.display()))?;
            }
        }
        let _ = writeln!(o, "written {}", f.display());
    }
    let submit = dir.join(scheduler.submit_script());
    let _ = writeln!(
        o,
        "submit with {} (the merged table: {}/sweep.csv)",
        submit.display(),
        cmd.out
    );
    if !a.quiet {
        std::io::Write::write_all(&mut std::io::stdout().lock(), crate::term(&o).as_bytes())?;
    }
    Ok(())
}

/// Draw `metric` against `param` from a table into `dir` (PNG and SVG); returns the files.
fn draw_plot(t: &Table, metric: &str, param: &str, dir: &Path) -> anyhow::Result<Vec<String>> {
    let fig = plot::sweep_table_figure(t, metric, param);
    let name = plot::sweep_figure_stem(metric, param);
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    crate::output::save_png(&fig, &png)?;
    crate::output::save_svg(&fig, &svg)?;
    Ok(vec![png.display().to_string(), svg.display().to_string()])
}

/// A table file named `*.parquet`.
fn is_parquet(p: &Path) -> bool {
    p.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}

/// `powerbond merge`.
pub fn merge(a: MergeArgs) -> Result<(), Failure> {
    let inputs: Vec<&Path> = a.tables.iter().map(PathBuf::as_path).collect();
    crate::output::refuse_input(&a.out, &inputs, "--out")?;
    let mut tables = Vec::new();
    for f in &a.tables {
        let t = if is_parquet(f) {
            let file = std::fs::File::open(f)
                .map_err(|e| bad_input(anyhow!("reading {}: {e}", f.display())))?;
            powerbond::sweep::parquet::read_parquet(file, f).map_err(sweep_failure)?
        } else {
            let text = powerbond::io::read_text_bounded(f, powerbond::io::MAX_TABLE_BYTES)
                .map_err(|e| bad_input(anyhow!("reading {e}")))?;
            Table::parse(&text, f).map_err(sweep_failure)?
        };
        tables.push((t, f.display().to_string()));
    }
    let m = powerbond::sweep::merge(&tables).map_err(sweep_failure)?;
    if !m.duplicates.is_empty() && !a.quiet {
        eprintln!(
            "warning: runs given twice (identical, kept once): {}",
            ranges(&m.duplicates)
        );
    }
    if !m.missing.is_empty() {
        let msg = format!(
            "runs missing: {} of {} ({}); is a shard left out?",
            m.missing.len(),
            m.total,
            ranges(&m.missing)
        );
        if !a.allow_missing {
            return Err(bad_input(anyhow!(
                "{msg} (--allow-missing writes the table anyway)"
            )));
        }
        eprintln!("warning: {msg}");
    }
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let merged = Table::parse(&m.text, &a.out).map_err(sweep_failure)?;
    if is_parquet(&a.out) {
        let bytes = powerbond::sweep::parquet::to_parquet(&merged).map_err(sweep_failure)?;
        crate::output::save(&a.out, &bytes)?;
    } else {
        crate::output::save(&a.out, m.text.as_bytes())?;
    }
    let mut written = vec![a.out.display().to_string()];
    let dir = a
        .out
        .parent()
        .map(Path::to_path_buf)
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."));
    for r in &a.plot {
        let (mc, p) = resolve_plot(r, &merged.metrics(), &merged.params(), &[])
            .map_err(|m| bad_input(anyhow!(m)))?;
        written.extend(draw_plot(&merged, &mc, &p, &dir)?);
    }
    if !a.quiet {
        let mut o = format!(
            "merged {} tables: {} of {} runs of sweep {}\n",
            tables.len(),
            m.runs,
            m.total,
            m.id
        );
        for w in written {
            let _ = writeln!(o, "written {w}");
        }
        std::io::Write::write_all(&mut std::io::stdout().lock(), crate::term(&o).as_bytes())?;
    }
    Ok(())
}
