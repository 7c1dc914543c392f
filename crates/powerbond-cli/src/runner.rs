//! `powerbond run` and `powerbond shaker`: run experiment files, write a CSV and plots per
//! scenario and a summary of the acceptance figures.

use crate::plot;
use anyhow::Context;
use powerbond::experiment::{
    self, Check, EmbeddedSource, Experiment, ExperimentResult, FileSource, ModelSource,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The shaker scenarios and models, embedded so `powerbond shaker` runs from any folder.
pub static SHAKER_FILES: &[(&str, &str)] = &[
    (
        "simplified.toml",
        include_str!("../../../examples/shaker/simplified.toml"),
    ),
    (
        "full_circuit.toml",
        include_str!("../../../examples/shaker/full_circuit.toml"),
    ),
    (
        "valve_rig.toml",
        include_str!("../../../examples/shaker/valve_rig.toml"),
    ),
];

/// The shaker experiments in the order of spec section 8, then the position loop's open
/// and closed frequency responses (docs/analysis.md).
pub static SHAKER_EXPERIMENTS: &[(&str, &str)] = &[
    (
        "valve-bode.toml",
        include_str!("../../../examples/shaker/valve-bode.toml"),
    ),
    (
        "valve-step.toml",
        include_str!("../../../examples/shaker/valve-step.toml"),
    ),
    (
        "step.toml",
        include_str!("../../../examples/shaker/step.toml"),
    ),
    (
        "sine.toml",
        include_str!("../../../examples/shaker/sine.toml"),
    ),
    (
        "relief.toml",
        include_str!("../../../examples/shaker/relief.toml"),
    ),
    (
        "full-circuit.toml",
        include_str!("../../../examples/shaker/full-circuit.toml"),
    ),
    (
        "position-loop-open.toml",
        include_str!("../../../examples/shaker/position-loop-open.toml"),
    ),
    (
        "position-loop-closed.toml",
        include_str!("../../../examples/shaker/position-loop-closed.toml"),
    ),
];

/// Options of a run.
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
}

/// Run a list of experiments.
pub fn run_all(
    list: Vec<(Experiment, Box<dyn ModelSource>)>,
    opts: &RunOptions,
) -> anyhow::Result<Outcome> {
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating the output folder {}", opts.out.display()))?;
    let mut out = Outcome {
        checks: Vec::new(),
        failures: Vec::new(),
        input_errors: Vec::new(),
        warnings: Vec::new(),
    };
    // An override applies to the scenarios whose model has that parameter; one that no
    // scenario has is a mistake.
    let mut names = Vec::new();
    for (ex, source) in &list {
        names.push(experiment::model_param_names(ex, source.as_ref())?);
    }
    for (k, _) in &opts.set {
        if !names.iter().any(|n| n.contains(k)) {
            anyhow::bail!(
                "--set {k}: unknown parameter '{k}' (no scenario's model has it; e.g. {})",
                names
                    .first()
                    .map(|n| n.iter().take(12).cloned().collect::<Vec<_>>().join(", "))
                    .unwrap_or_default()
            );
        }
    }
    for ((ex, source), params) in list.into_iter().zip(names) {
        let set: Vec<(String, String)> = opts
            .set
            .iter()
            .filter(|(k, _)| params.contains(k))
            .cloned()
            .collect();
        if !opts.quiet {
            eprintln!("running {} ({})", ex.name, ex.description);
        }
        let res = match crate::progress::run_experiment(&ex, source.as_ref(), &set, opts.quiet) {
            Ok(r) => r,
            Err(e) => {
                out.input_errors.push((ex.name.clone(), e.to_string()));
                eprintln!("error: {}: {e}", ex.name);
                continue;
            }
        };
        write_outputs(&res, opts)?;
        if let Some(e) = &res.error {
            eprintln!("error: {}: {e}", ex.name);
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
    let summary = summary_csv(&out.checks);
    std::fs::write(opts.out.join("summary.csv"), summary)
        .with_context(|| format!("writing {}", opts.out.join("summary.csv").display()))?;
    let warnings = opts.out.join("warnings.csv");
    std::fs::write(&warnings, warnings_csv(&out.warnings))
        .with_context(|| format!("writing {}", warnings.display()))?;
    if !opts.quiet {
        print!("{}", summary_table(&out.checks));
        print!("{}", warnings_text(&out.warnings));
        println!("written to {}", opts.out.display());
    }
    Ok(out)
}

fn write_outputs(res: &ExperimentResult, opts: &RunOptions) -> anyhow::Result<()> {
    let name = &res.experiment.name;
    let csv = opts.out.join(format!("{name}.csv"));
    if let Some(sim) = &res.sim {
        let mut f =
            std::fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?;
        sim.write_csv(&mut f)
            .with_context(|| format!("writing {}", csv.display()))?;
        if opts.plots && !sim.t.is_empty() {
            let fig = time_figure(res, sim)?;
            draw(&fig, &opts.out, name)?;
        }
    }
    if let Some(fr) = &res.freq {
        std::fs::write(&csv, fr.to_csv()).with_context(|| format!("writing {}", csv.display()))?;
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
    Ok(())
}

fn draw(fig: &plot::Figure, dir: &Path, name: &str) -> anyhow::Result<()> {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    plot::write_png(fig, &png).with_context(|| format!("drawing {}", png.display()))?;
    plot::write_svg(fig, &svg).with_context(|| format!("drawing {}", svg.display()))?;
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

fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}

/// The summary as CSV.
pub fn summary_csv(checks: &[Check]) -> String {
    let mut s = String::from("scenario,metric,value,bound,result,note\n");
    for c in checks {
        let _ = writeln!(
            s,
            "{},{},{},\"{}\",{},\"{}\"",
            c.scenario,
            c.metric,
            c.value,
            c.bound,
            if c.pass { "PASS" } else { "FAIL" },
            c.note.replace('"', "'")
        );
    }
    s
}

/// The guard-rail warnings as CSV: one row per scenario and monitor that held.
pub fn warnings_csv(w: &[(String, powerbond::monitor::Warning)]) -> String {
    let mut s = String::from("scenario,warning,first_t,last_t,count,of,extreme,limit,message\n");
    for (sc, w) in w {
        let _ = writeln!(
            s,
            "{sc},{},{},{},{},{},{},{},\"{}\"",
            w.name,
            w.first_t,
            w.last_t,
            w.count,
            w.of,
            w.extreme,
            w.limit,
            w.message.replace('"', "'")
        );
    }
    s
}

/// The guard-rail warnings as text lines (nothing when there are none).
pub fn warnings_text(w: &[(String, powerbond::monitor::Warning)]) -> String {
    let mut s = String::new();
    if !w.is_empty() {
        let _ = writeln!(s, "\n{} warning(s) (not failures):", w.len());
        for (sc, w) in w {
            let _ = writeln!(s, "warning: {sc}: {w}");
        }
    }
    s
}

/// The summary as an aligned table.
pub fn summary_table(checks: &[Check]) -> String {
    let w0 = checks
        .iter()
        .map(|c| c.scenario.len())
        .max()
        .unwrap_or(8)
        .max(8);
    let w1 = checks
        .iter()
        .map(|c| c.metric.len())
        .max()
        .unwrap_or(6)
        .max(6);
    let w3 = checks
        .iter()
        .map(|c| c.bound.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n{:w0$}  {:w1$}  {:>12}  {:w3$}  result",
        "scenario", "metric", "value", "bound"
    );
    for c in checks {
        let pad = w3 - c.bound.chars().count().min(w3);
        let _ = writeln!(
            s,
            "{:w0$}  {:w1$}  {:>12}  {}{}  {}{}",
            c.scenario,
            c.metric,
            fmt_value(c.value),
            c.bound,
            " ".repeat(pad),
            if c.pass { "PASS" } else { "FAIL" },
            if c.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", c.note)
            }
        );
    }
    let passed = checks.iter().filter(|c| c.pass).count();
    let _ = writeln!(s, "{passed} passed, {} failed", checks.len() - passed);
    s
}

/// Experiments from a file or every experiment file in a folder.
pub fn from_path(path: &Path) -> anyhow::Result<Vec<(Experiment, Box<dyn ModelSource>)>> {
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("reading {}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        v.sort();
        v
    } else {
        vec![path.to_path_buf()]
    };
    let mut list: Vec<(Experiment, Box<dyn ModelSource>)> = Vec::new();
    for f in files {
        let bytes = std::fs::read(&f).with_context(|| format!("reading {}", f.display()))?;
        let name = f.display().to_string();
        let text = powerbond::model::text_of(&name, &bytes)?;
        // In a folder, model files sit beside the experiments: take only experiments.
        if path.is_dir() && !text.contains("[experiment]") {
            continue;
        }
        let ex = experiment::read_experiment_str(&name, text)?;
        let dir = f.parent().map(Path::to_path_buf).unwrap_or_default();
        list.push((ex, Box::new(FileSource { dir })));
    }
    if list.is_empty() {
        anyhow::bail!("no experiment files in {}", path.display());
    }
    Ok(list)
}

/// The embedded shaker experiments.
pub fn shaker() -> anyhow::Result<Vec<(Experiment, Box<dyn ModelSource>)>> {
    SHAKER_EXPERIMENTS
        .iter()
        .map(|(name, text)| {
            let ex = experiment::read_experiment_str(&format!("(embedded) {name}"), text)?;
            let src: Box<dyn ModelSource> = Box::new(EmbeddedSource {
                files: SHAKER_FILES,
            });
            Ok((ex, src))
        })
        .collect()
}
