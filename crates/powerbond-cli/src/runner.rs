//! `powerbond run` and `powerbond shaker`: run experiment files, write a CSV and plots per
//! scenario and a summary of the acceptance figures.

use crate::output::{save, save_csv, save_png, save_svg};
use crate::plot;
use crate::Failure;
use anyhow::Context;
use powerbond::experiment::{
    self, Check, EmbeddedSource, Experiment, ExperimentResult, ModelSource, Scenario,
};
use std::path::{Path, PathBuf};

/// The shaker scenarios and models, embedded so `powerbond shaker` runs from any folder.
pub static SHAKER_FILES: &[(&str, &str)] = &[
    (
        "models/simplified.toml",
        include_str!("../../../examples/shaker/models/simplified.toml"),
    ),
    (
        "models/full_circuit.toml",
        include_str!("../../../examples/shaker/models/full_circuit.toml"),
    ),
    (
        "models/valve_rig.toml",
        include_str!("../../../examples/shaker/models/valve_rig.toml"),
    ),
];

/// The shaker experiments in the order of spec section 8, then the position loop's open
/// and closed frequency responses (docs/analysis.md).
pub static SHAKER_EXPERIMENTS: &[(&str, &str)] = &[
    (
        "valve-bode.toml",
        include_str!("../../../examples/shaker/experiments/valve-bode.toml"),
    ),
    (
        "valve-step.toml",
        include_str!("../../../examples/shaker/experiments/valve-step.toml"),
    ),
    (
        "step.toml",
        include_str!("../../../examples/shaker/experiments/step.toml"),
    ),
    (
        "sine.toml",
        include_str!("../../../examples/shaker/experiments/sine.toml"),
    ),
    (
        "relief.toml",
        include_str!("../../../examples/shaker/experiments/relief.toml"),
    ),
    (
        "full-circuit.toml",
        include_str!("../../../examples/shaker/experiments/full-circuit.toml"),
    ),
    (
        "position-loop-open.toml",
        include_str!("../../../examples/shaker/experiments/position-loop-open.toml"),
    ),
    (
        "position-loop-closed.toml",
        include_str!("../../../examples/shaker/experiments/position-loop-closed.toml"),
    ),
];

/// Options of a run.
#[derive(Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Parameter overrides.
    pub set: Vec<(String, String)>,
    /// Draw plots.
    pub plots: bool,
    /// Print nothing but errors.
    pub quiet: bool,
}

/// How a batch ended.
pub struct Outcome {
    /// Every checked bound.
    pub checks: Vec<Check>,
    /// Scenarios whose run failed (name, message).
    pub failures: Vec<(String, String)>,
    /// Scenarios that could not start: bad model or experiment (name, message).
    pub input_errors: Vec<(String, String)>,
    /// Guard rails that held (scenario, warning); not failures.
    pub warnings: Vec<(String, powerbond::monitor::Warning)>,
    /// The scenario an interruption (SIGINT/SIGTERM) stopped; the batch stops there.
    pub interrupted: Option<String>,
    /// Scenarios run to their end (their figures are in the summary).
    pub finished: usize,
}

/// Run a list of experiments.
pub fn run_all(
    list: Vec<(Experiment, Box<dyn ModelSource>)>,
    opts: &RunOptions,
) -> Result<Outcome, Failure> {
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating the output folder {}", opts.out.display()))?;
    // held until summary.csv is written: a second `run` into this folder is refused
    let _lock = powerbond::io::FolderLock::acquire(&opts.out)?;
    let mut out = Outcome {
        checks: Vec::new(),
        failures: Vec::new(),
        input_errors: Vec::new(),
        warnings: Vec::new(),
        interrupted: None,
        finished: 0,
    };
    // An override applies to the scenarios whose model has that parameter; one that no
    // scenario has is a mistake.
    let mut names = Vec::new();
    for (ex, source) in &list {
        names.push(experiment::model_param_names(ex, source.as_ref()).map_err(crate::failure)?);
    }
    for (k, _) in &opts.set {
        if !names.iter().any(|n| n.contains(k)) {
            return Err(crate::bad_input(anyhow::anyhow!(
                "--set {k}: unknown parameter '{k}' (no scenario's model has it; e.g. {})",
                names
                    .first()
                    .map(|n| n.iter().take(12).cloned().collect::<Vec<_>>().join(", "))
                    .unwrap_or_default()
            )));
        }
    }
    let cancel = crate::signals::cancel_flag();
    for ((ex, source), params) in list.into_iter().zip(names) {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            out.interrupted.get_or_insert(ex.name.clone());
            break;
        }
        let set: Vec<(String, String)> = opts
            .set
            .iter()
            .filter(|(k, _)| params.contains(k))
            .cloned()
            .collect();
        if !opts.quiet {
            eprintln!(
                "running {} ({})",
                crate::tname(&ex.name),
                crate::tname(&ex.description)
            );
        }
        let res = match crate::progress::run_experiment(&ex, source.as_ref(), &set, opts.quiet) {
            Ok(r) => r,
            Err(e) => {
                out.input_errors.push((ex.name.clone(), e.to_string()));
                eprintln!(
                    "error: {}: {}",
                    crate::tname(&ex.name),
                    crate::term(&e.to_string())
                );
                continue;
            }
        };
        if res.interrupted() {
            // the rows up to the interruption; its figures are not the scenario's
            write_outputs(
                &res,
                &RunOptions {
                    plots: false,
                    set: Vec::new(),
                    ..opts.clone()
                },
            )?;
            out.interrupted = Some(ex.name.clone());
            break;
        }
        write_outputs(&res, opts)?;
        out.finished += 1;
        if let Some(e) = &res.error {
            eprintln!("error: {}: {}", crate::tname(&ex.name), crate::term(e));
            out.failures.push((ex.name.clone(), e.clone()));
        }
        if !opts.quiet {
            eprintln!("  done in {:.2} s", res.seconds);
        }
        if let Some(sim) = &res.sim {
            for w in &sim.warnings {
                out.warnings.push((ex.name.clone(), w.clone()));
            }
        }
        out.checks.extend(res.checks);
    }
    let summary = experiment::summary_csv(&out.checks);
    save(&opts.out.join("summary.csv"), summary.as_bytes())?;
    let warnings = opts.out.join("warnings.csv");
    save(
        &warnings,
        experiment::warnings_csv(&out.warnings).as_bytes(),
    )?;
    if !opts.quiet {
        use std::io::Write as _;
        let mut o = std::io::stdout().lock();
        write!(
            o,
            "{}",
            crate::term(&experiment::summary_table(&out.checks))
        )?;
        write!(
            o,
            "{}",
            crate::term(&experiment::warnings_text(&out.warnings))
        )?;
        writeln!(
            o,
            "written to {}",
            crate::term(&opts.out.display().to_string())
        )?;
    }
    Ok(out)
}

/// Write a scenario's CSV and plots; a write failure is an I/O failure, a `[plot]` that
/// does not fit the run's outputs bad input.
fn write_outputs(res: &ExperimentResult, opts: &RunOptions) -> Result<(), Failure> {
    let name = &res.experiment.name;
    let csv = opts.out.join(format!("{name}.csv"));
    if let Some(sim) = &res.sim {
        save_csv(sim, &csv)?;
        if opts.plots && !sim.t.is_empty() {
            let fig = time_figure(res, sim).map_err(crate::bad_input)?;
            draw(&fig, &opts.out, name)?;
        }
    }
    if let Some(fr) = &res.freq {
        save(&csv, fr.to_csv().as_bytes())?;
        if opts.plots {
            let markers: Vec<(f64, &str)> = res
                .experiment
                .plot
                .markers
                .iter()
                .map(|(f, l)| (*f, l.as_str()))
                .collect();
            let fig = plot::bode(
                &format!("{name}: {}", res.experiment.description),
                &fr.frequency_hz,
                &fr.magnitude_db,
                &fr.phase_deg,
                &markers,
            );
            draw(&fig, &opts.out, name)?;
        }
    }
    // Band and drive-iteration experiments: their tables and plots (docs/control.md).
    for tab in &res.tables {
        let stem = format!("{name}-{}", tab.suffix);
        let path = opts.out.join(format!("{stem}.csv"));
        crate::output::save(&path, tab.to_csv().as_bytes())?;
        if opts.plots && !tab.rows.is_empty() {
            draw(&plot::table_figure(tab), &opts.out, &stem)?;
        }
    }
    Ok(())
}

fn draw(fig: &plot::Figure, dir: &Path, name: &str) -> anyhow::Result<()> {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    save_png(fig, &png)?;
    save_svg(fig, &svg)?;
    Ok(())
}

/// The figure of a time experiment, as its `[plot]` section asks (docs/plotting.md).
fn time_figure(
    res: &ExperimentResult,
    sim: &powerbond::sim::SimResult,
) -> anyhow::Result<plot::Figure> {
    plot::experiment_figure(&res.experiment, sim)
        .map_err(|e| anyhow::anyhow!("{}: {e}", res.experiment.file))
}

/// The names of the embedded shaker scenarios, in run order: the file stems, which are
/// the experiments' names (`front_cli.rs` checks they agree). Cheap: the help text of
/// every invocation is built from them, without parsing the experiments.
pub fn shaker_names() -> Vec<String> {
    SHAKER_EXPERIMENTS
        .iter()
        .map(|(file, _)| file.trim_end_matches(".toml").to_string())
        .collect()
}

/// The embedded shaker experiments, all or those named in `only` (each must be one).
pub fn shaker(only: &[String]) -> Result<Vec<Scenario>, String> {
    let mut list = Vec::new();
    for (name, text) in SHAKER_EXPERIMENTS {
        let ex = experiment::read_experiment_str(&format!("(embedded) experiments/{name}"), text)
            .map_err(|e| e.to_string())?;
        if only.is_empty() || only.contains(&ex.name) {
            let src: Box<dyn ModelSource> = Box::new(EmbeddedSource {
                files: SHAKER_FILES,
            });
            list.push((ex, src));
        }
    }
    if let Some(bad) = only
        .iter()
        .find(|n| !list.iter().any(|(e, _)| &e.name == *n))
    {
        return Err(format!(
            "--only {bad}: no such shaker scenario (scenarios: {})",
            shaker_names().join(", ")
        ));
    }
    Ok(list)
}
