//! `powerbond run` and `powerbond shaker`: run experiment files, write a CSV and plots per
//! scenario and a summary of the acceptance figures.

use crate::output::{save, save_csv, save_png, save_svg};
use crate::plot;
use crate::Failure;
use anyhow::Context;
use powerbond::experiment::{self, Check, Experiment, ExperimentResult, ModelSource};
use std::path::PathBuf;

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
    // Each override goes to the scenarios whose model has that parameter: every model
    // read and built once, with its overrides (experiment::prepare), and run as built.
    // A model that does not build without the overrides stops the batch; one that does
    // not build with them is that scenario's input error (reported when its turn comes).
    let mut prepared = Vec::new();
    let mut names = Vec::new();
    for (ex, source) in &list {
        match experiment::prepare(ex, source.as_ref(), &opts.set) {
            Ok(p) => {
                names.push(p.param_names.clone());
                prepared.push(Ok(p));
            }
            Err(e) => {
                let plain =
                    experiment::prepare(ex, source.as_ref(), &[]).map_err(crate::failure)?;
                names.push(plain.param_names);
                prepared.push(Err(e));
            }
        }
    }
    experiment::overrides_per_scenario(&names, &opts.set)
        .map_err(|m| crate::bad_input(anyhow::anyhow!(m)))?;
    let cancel = crate::signals::cancel_flag();
    for ((ex, source), prep) in list.into_iter().zip(prepared) {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            out.interrupted.get_or_insert(ex.name.clone());
            break;
        }
        if !opts.quiet {
            eprintln!(
                "running {} ({})",
                crate::tname(&ex.name),
                crate::tname(&ex.description)
            );
        }
        let run = prep
            .and_then(|p| crate::progress::run_experiment(&ex, source.as_ref(), &p, opts.quiet));
        let res = match run {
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

/// Write a scenario's CSVs (its time or frequency response, its result tables) and
/// figures ([`plot::experiment_figures`]); a write failure is an I/O failure, a `[plot]`
/// that does not fit the run's outputs bad input.
fn write_outputs(res: &ExperimentResult, opts: &RunOptions) -> Result<(), Failure> {
    let name = &res.experiment.name;
    let csv = opts.out.join(format!("{name}.csv"));
    if let Some(sim) = &res.sim {
        save_csv(sim, &csv)?;
    }
    if let Some(fr) = &res.freq {
        save(&csv, fr.to_csv().as_bytes())?;
    }
    // Band and drive-iteration experiments: their tables (docs/control.md).
    for tab in &res.tables {
        let path = opts.out.join(format!("{name}-{}.csv", tab.suffix));
        save(&path, tab.to_csv().as_bytes())?;
    }
    if opts.plots {
        let figs =
            plot::experiment_figures(res).map_err(|e| crate::bad_input(anyhow::anyhow!(e)))?;
        for (stem, fig) in &figs {
            save_png(fig, &opts.out.join(format!("{stem}.png")))?;
            save_svg(fig, &opts.out.join(format!("{stem}.svg")))?;
        }
    }
    Ok(())
}
