//! The `powerbond` command-line tool: thin glue over the `powerbond` library.
//!
//! Exit codes: 0 success; 1 an I/O or internal problem; 2 bad input (model file,
//! arguments, parameters); 3 the simulation or analysis failed (what was computed is still
//! written); 4 an acceptance figure of an experiment failed; 130/143 interrupted by
//! SIGINT/SIGTERM (what was computed is written); 141 standard output closed by its reader.

mod analysis_cmd;
mod cli_docs;
mod diagram;
mod export;
mod output;
mod progress;
mod quick_plot;
mod runner;
mod signals;
mod sweep;

use clap::{Parser, Subcommand};
use powerbond::compile::{CompileOptions, System};
use powerbond::experiment::SimOverrides;
use powerbond::graph::Model;
use powerbond::model::catalogue;
use powerbond::solve::Method;
use powerbond_plot as plot;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "powerbond",
    version,
    about = "Bond-graph modelling and simulation: causality, state equations, stiff solvers",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Read and validate a model, assign causality and derive its equations; print a summary.
    Check {
        /// Model file (TOML).
        file: PathBuf,
    },
    /// Print every bond's causal stroke and the elements in derivative causality or in loops.
    Causality {
        /// Model file (TOML).
        file: PathBuf,
        /// Also print the assignment procedure step by step.
        #[arg(long)]
        steps: bool,
    },
    /// Print the state equations.
    Equations {
        /// Model file (TOML).
        file: PathBuf,
        /// Print LaTeX instead of text.
        #[arg(long)]
        latex: bool,
    },
    /// Simulate a model and write its outputs as CSV.
    #[command(allow_negative_numbers = true)]
    Simulate(SimArgs),
    /// Run an experiment file, or every experiment file in a folder: a CSV and plots per
    /// scenario and a summary of the acceptance figures (summary.csv).
    Run {
        /// Experiment file or folder.
        path: PathBuf,
        #[command(flatten)]
        run: RunArgs,
    },
    /// List the library components, or show one with its ports, parameters and equations.
    Components {
        /// Component type name.
        name: Option<String>,
        /// Print the whole catalogue as Markdown (the text of docs/components.md).
        #[arg(long, conflicts_with = "name")]
        markdown: bool,
    },
    #[command(about = shaker_about())]
    Shaker {
        #[command(flatten)]
        run: RunArgs,
        /// Run only this scenario (repeatable); default: all.
        #[arg(long = "only", value_name = "NAME")]
        only: Vec<String>,
    },
    /// Linearise about an operating point (initial state, steady state or a simulated time):
    /// print A, B, C, D with row and column names, the operating point and the poles, or
    /// write them as CSV, MATLAB or Python.
    #[command(allow_negative_numbers = true)]
    Linearize(analysis_cmd::LinearizeArgs),
    /// Frequency response of one output to one input about an operating point: write
    /// frequency_hz,magnitude_db,phase_deg as CSV and print the peak, the -3 dB bandwidth, the
    /// -90 deg frequency, gain and phase margins and the poles.
    #[command(allow_negative_numbers = true)]
    Bode(analysis_cmd::BodeArgs),
    /// Step-response and tracking metrics of a column of a CSV written by simulate or run:
    /// rise time, 2 % and 5 % settling, overshoot, steady-state and tracking error.
    #[command(allow_negative_numbers = true)]
    Metrics(analysis_cmd::MetricsArgs),
    /// Draw the bond graph (flat, or one node per component) as SVG or Graphviz DOT, with
    /// power half-arrows, causal strokes and the elements in derivative causality or in
    /// algebraic loops highlighted.
    Diagram(diagram::DiagramArgs),
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish).
    Completions(cli_docs::CompletionsArgs),
    /// Write the manual page (roff) of powerbond and of every subcommand.
    Man(cli_docs::ManArgs),
    /// Run one experiment over a grid or a Monte Carlo sample of model parameters, in
    /// parallel: one row per run in sweep.csv (the varied values, the acceptance metrics
    /// with PASS/FAIL, the status) and plots of each metric against a parameter.
    #[command(allow_negative_numbers = true)]
    Sweep(sweep::SweepArgs),
    /// Plot columns of a CSV written by simulate or run against time, one panel per unit
    /// (units from the header): a quick look without an experiment file.
    #[command(allow_negative_numbers = true)]
    Plot(quick_plot::PlotArgs),
    /// Join the tables of a sharded sweep (`sweep --shard I/N`) into one, sorted by run,
    /// checking they come from the same sweep and that no run is missing.
    Merge(sweep::MergeArgs),
    /// Export a model as portable C code (see docs/fmi.md).
    Export(export::ExportArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    /// Output folder for the CSVs, plots and summary.csv.
    #[arg(long, short, default_value = "out")]
    out: PathBuf,
    /// Override a parameter in every scenario: NAME=VALUE ("P_S=210 bar", "valve.Q_N=40 L/min").
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Do not draw plots.
    #[arg(long)]
    no_plots: bool,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct SimArgs {
    /// Model file (TOML).
    file: PathBuf,
    /// End time (s); default from the model's [simulation].
    #[arg(long, allow_hyphen_values = true)]
    t_end: Option<f64>,
    /// Output interval (s).
    #[arg(long, allow_hyphen_values = true)]
    dt_out: Option<f64>,
    /// CSV file to write (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Override a parameter: NAME=VALUE, the value with an optional unit ("R=2 kOhm").
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    #[arg(long, help = solver_help())]
    solver: Option<String>,
    /// Relative tolerance.
    #[arg(long, allow_hyphen_values = true)]
    rtol: Option<f64>,
    /// Absolute tolerance: a value (SI units of each state) or "nominal" (rtol times each
    /// state's nominal magnitude; see [simulation.nominal] in docs/model-format.md).
    #[arg(long, value_parser = powerbond::graph::Atol::parse)]
    atol: Option<powerbond::graph::Atol>,
    /// Add energy columns: E_stored, P_in, P_diss, E_in, E_diss, E_residual.
    #[arg(long)]
    energy: bool,
    /// Stop with an error when the run takes longer than this wall-clock time (s).
    #[arg(long, allow_hyphen_values = true)]
    wall_clock_limit: Option<f64>,
    /// Stop with an error after this many accepted solver steps (default 1000000).
    #[arg(long)]
    max_steps: Option<usize>,
    /// Print solver statistics to standard error.
    #[arg(long)]
    stats: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Also draw every output against time, one panel per unit, into this .png or .svg
    /// file.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Convergence check: solve again with rtol and atol ten times tighter (with the same
    /// method, or with METHOD: `--verify=esdirk34`) and warn about every output that moves
    /// by more than --verify-threshold of its range (docs/solvers.md).
    #[arg(long, value_name = "METHOD", num_args = 0..=1, require_equals = true, default_missing_value = "")]
    verify: Option<String>,
    /// Threshold of --verify: largest difference relative to the output's range (default
    /// 1e-3).
    #[arg(
        long,
        value_name = "FRACTION",
        requires = "verify",
        allow_hyphen_values = true
    )]
    verify_threshold: Option<f64>,
}

/// How a command failed; [`exit_code`] turns it into the process's exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Exit {
    /// An I/O or internal problem.
    Io,
    /// Bad input: a model or experiment file, an argument, a parameter.
    BadInput,
    /// The simulation or analysis failed (what was computed is kept).
    Failed,
    /// An acceptance figure of an experiment failed.
    Acceptance,
    /// Interrupted by SIGINT or SIGTERM (what was computed is written).
    Interrupted,
}

/// The one map from failures to exit codes (docs/errors.md): 0 success (no failure),
/// 1 I/O or internal, 2 bad input, 3 simulation or analysis failed, 4 acceptance failed.
fn exit_code(e: Exit) -> u8 {
    match e {
        Exit::Io => 1,
        Exit::BadInput => 2,
        Exit::Failed => 3,
        Exit::Acceptance => 4,
        Exit::Interrupted => signals::caught().map_or(130, |(_, code)| code),
    }
}

impl From<powerbond::Class> for Exit {
    fn from(c: powerbond::Class) -> Exit {
        match c {
            powerbond::Class::BadInput => Exit::BadInput,
            powerbond::Class::Failed => Exit::Failed,
            powerbond::Class::Io => Exit::Io,
        }
    }
}

/// An error with the kind of failure it is.
struct Failure {
    exit: Exit,
    err: anyhow::Error,
}

/// Any other error (an I/O problem with its context) is an I/O failure.
impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure {
            exit: Exit::Io,
            err: e.into(),
        }
    }
}

/// A library error, classified by the library.
fn failure(e: impl Into<powerbond::Error>) -> Failure {
    let e = e.into();
    Failure {
        exit: e.class().into(),
        err: e.into(),
    }
}

fn bad_input(e: impl Into<anyhow::Error>) -> Failure {
    Failure {
        exit: Exit::BadInput,
        err: e.into(),
    }
}

/// A simulation or analysis that failed.
fn failed(e: impl Into<anyhow::Error>) -> Failure {
    Failure {
        exit: Exit::Failed,
        err: e.into(),
    }
}

/// The help of `powerbond shaker`, from the embedded scenario list.
fn shaker_about() -> String {
    let names = powerbond::experiment::shaker_names();
    format!(
        "Run the {} scenarios of the electro-hydraulic shaker (Arvani et al. 2011) from the copies built into the binary: {}",
        names.len(),
        names.join(", ")
    )
}

/// The help of `--solver`, from the library's method names.
fn solver_help() -> String {
    format!(
        "Solver: {} (fixed step h in s); default from the model's [simulation]",
        powerbond::solve::METHOD_NAMES
    )
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    signals::install();
    match run(cli) {
        Ok(()) => match signals::caught() {
            // a command that ended normally although a signal came in
            Some((name, code)) => {
                eprintln!("error: interrupted by {name}");
                ExitCode::from(code)
            }
            None => ExitCode::SUCCESS,
        },
        Err(f) => {
            // A bare I/O error (no file named) is a write to standard output: every file
            // read or written names its path (powerbond::io).
            if let Some(e) = f.err.downcast_ref::<std::io::Error>() {
                if e.kind() == std::io::ErrorKind::BrokenPipe {
                    // the reader stopped (`| head`): end quietly, as after SIGPIPE
                    return ExitCode::from(141);
                }
                eprintln!("error: writing to standard output: {e}");
                return ExitCode::from(exit_code(Exit::Io));
            }
            eprintln!("error: {}", term(&format!("{:#}", f.err)));
            let code = match signals::caught() {
                Some((_, code)) => code,
                None => exit_code(f.exit),
            };
            ExitCode::from(code)
        }
    }
}

/// Untrusted text for the terminal: control characters (ESC sequences) escaped, line
/// breaks kept ([`powerbond::io::terminal_text`]).
fn term(s: &str) -> std::borrow::Cow<'_, str> {
    powerbond::io::terminal_text(s)
}

/// One name for the terminal, every control character escaped.
fn tname(s: &str) -> std::borrow::Cow<'_, str> {
    powerbond::io::terminal(s)
}

/// Names joined with ", ", each escaped for the terminal.
fn tnames(v: &[String]) -> String {
    v.iter().map(|n| tname(n)).collect::<Vec<_>>().join(", ")
}

/// An interruption by SIGINT or SIGTERM (exit 130 or 143).
fn interrupted(e: impl Into<anyhow::Error>) -> Failure {
    Failure {
        exit: Exit::Interrupted,
        err: e.into(),
    }
}

/// The name of the signal that interrupted the run ("SIGINT", "SIGTERM").
fn signal_name() -> &'static str {
    signals::caught().map_or("a signal", |(n, _)| n)
}

fn load(file: &Path) -> Result<Model, Failure> {
    powerbond::model::load(file).map_err(failure)
}

fn compile_model(model: &Model, energy: bool) -> Result<System, Failure> {
    powerbond::error::compile_placed(
        model,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
    .map_err(failure)
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Check { file } => {
            let model = load(&file)?;
            let sys = compile_model(&model, false)?;
            let mut o = std::io::stdout().lock();
            writeln!(o, "model {}: OK", tname(&model.name))?;
            writeln!(
                o,
                "  {} elements, {} bonds, {} signal equations, {} parameters",
                model.elements.len(),
                model.bonds.len(),
                model.signals.len(),
                model.params.len()
            )?;
            writeln!(
                o,
                "  {} states: {}",
                sys.n_states(),
                tnames(sys.state_names())
            )?;
            writeln!(o, "  outputs: {}", tnames(sys.output_names()))?;
            // the hierarchy of submodel instances, when there are any
            if let Ok(spec) = powerbond::model::read_model_file(&file) {
                let h = catalogue::hierarchy_text(&spec);
                if !h.is_empty() {
                    writeln!(o, "  submodel instances:")?;
                    for l in h.lines() {
                        writeln!(o, "    {}", term(l))?;
                    }
                }
            }
            for m in sys.initial_mismatches() {
                writeln!(o, "  warning: initial value: {}", term(&m.to_string()))?;
            }
            if !sys.report.derivative.is_empty() {
                writeln!(
                    o,
                    "  derivative causality (eliminated): {}",
                    tnames(&sys.report.derivative)
                )?;
            }
            for l in sys.report.loops.iter().filter(|l| !l.derivative) {
                writeln!(
                    o,
                    "  algebraic loop {}: {} (unknowns {})",
                    if l.newton {
                        "solved by Newton at each evaluation"
                    } else {
                        "solved exactly"
                    },
                    tnames(&l.elements),
                    tnames(&l.unknowns)
                )?;
            }
        }
        Command::Causality { file, steps } => {
            let model = load(&file)?;
            let sys = compile_model(&model, false)?;
            let mut o = std::io::stdout().lock();
            write!(o, "{}", term(&sys.report.text(steps)))?;
        }
        Command::Equations { file, latex } => {
            let model = load(&file)?;
            let sys = compile_model(&model, false)?;
            let mut o = std::io::stdout().lock();
            if latex {
                write!(o, "{}", term(&sys.equations_latex()))?;
            } else {
                write!(o, "{}", term(&sys.equations_text()))?;
            }
        }
        Command::Simulate(a) => simulate(a)?,
        Command::Run { path, run } => {
            let list = powerbond::experiment::from_path(&path).map_err(failure)?;
            run_batch(list, run)?
        }
        Command::Shaker { run, only } => {
            let list =
                powerbond::experiment::shaker(&only).map_err(|m| bad_input(anyhow::anyhow!(m)))?;
            run_batch(list, run)?
        }
        Command::Components { name, markdown } => {
            let text = match name {
                _ if markdown => powerbond::components::catalogue_markdown(),
                None => powerbond::components::listing() + &catalogue::submodels_listing(),
                // a submodel file (a path, or a name on POWERBOND_PATH), else a component
                Some(n) => match catalogue::find_submodel(&n) {
                    Some(path) => catalogue::describe(&path).map_err(failure)?,
                    None => powerbond::components::describe_named(&n)
                        .map_err(|m| bad_input(anyhow::anyhow!(m)))?,
                },
            };
            std::io::stdout().lock().write_all(text.as_bytes())?;
        }
        Command::Linearize(a) => analysis_cmd::linearize(a)?,
        Command::Bode(a) => analysis_cmd::bode(a)?,
        Command::Metrics(a) => analysis_cmd::metrics(a)?,
        Command::Diagram(a) => diagram::diagram(a)?,
        Command::Completions(a) => cli_docs::completions(a)?,
        Command::Man(a) => cli_docs::man(a)?,
        Command::Sweep(a) => sweep::sweep(a)?,
        Command::Merge(a) => sweep::merge(a)?,
        Command::Export(a) => export::export(a)?,
        Command::Plot(a) => quick_plot::csv(a)?,
    }
    Ok(())
}

fn run_batch(
    list: Vec<(
        powerbond::experiment::Experiment,
        Box<dyn powerbond::experiment::ModelSource>,
    )>,
    a: RunArgs,
) -> Result<(), Failure> {
    let mut set = Vec::new();
    for s in &a.set {
        set.push(parse_set(s)?);
    }
    let a_out = a.out.clone();
    let opts = runner::RunOptions {
        out: a.out,
        set,
        plots: !a.no_plots,
        quiet: a.quiet,
    };
    let outcome = runner::run_all(list, &opts)?;
    if let Some(name) = &outcome.interrupted {
        return Err(interrupted(anyhow::anyhow!(
            "interrupted by {} during scenario {name}: its CSV up to the interruption and summary.csv of the {} scenarios finished before it were written to {}",
            signal_name(),
            outcome.finished,
            a_out.display()
        )));
    }
    if !outcome.input_errors.is_empty() {
        let names: Vec<&str> = outcome
            .input_errors
            .iter()
            .map(|(n, _)| n.as_str())
            .collect();
        return Err(bad_input(anyhow::anyhow!(
            "scenarios with bad input: {}",
            names.join(", ")
        )));
    }
    if !outcome.failures.is_empty() {
        let names: Vec<&str> = outcome.failures.iter().map(|(n, _)| n.as_str()).collect();
        return Err(failed(anyhow::anyhow!(
            "scenarios failed: {}",
            names.join(", ")
        )));
    }
    let failed: Vec<String> = outcome
        .checks
        .iter()
        .filter(|c| !c.pass)
        .map(|c| format!("{} {}", c.scenario, c.metric))
        .collect();
    if !failed.is_empty() {
        return Err(Failure {
            exit: Exit::Acceptance,
            err: anyhow::anyhow!("acceptance figures failed: {}", failed.join(", ")),
        });
    }
    Ok(())
}

fn parse_set(s: &str) -> Result<(String, String), Failure> {
    let (name, value) = s.split_once('=').ok_or_else(|| {
        bad_input(anyhow::anyhow!(
            "--set '{s}': expected NAME=VALUE, e.g. --set R=2.2 or --set \"P_S=210 bar\""
        ))
    })?;
    Ok((name.trim().to_string(), value.trim().to_string()))
}

/// Read a model file with parameter overrides, validated like the file itself.
fn load_with(file: &Path, sets: &[String]) -> Result<Model, Failure> {
    let mut spec = powerbond::model::read_model_file(file).map_err(failure)?;
    for s in sets {
        let (name, value) = parse_set(s)?;
        spec.set(&name, &value);
    }
    powerbond::model::build(&spec).map_err(failure)
}

fn simulate(a: SimArgs) -> Result<(), Failure> {
    let started = std::time::Instant::now();
    let plot_format = match &a.plot {
        Some(p) => Some(quick_plot::image_format(p, "--plot")?),
        None => None,
    };
    for (flag, out) in [("--out", &a.out), ("--plot", &a.plot)] {
        if let Some(out) = out {
            output::refuse_input(out, &[&a.file], flag)?;
        }
    }
    let verify = match &a.verify {
        Some(m) => Some(
            powerbond::verify::VerifyOptions::from_flag(m, a.verify_threshold)
                .map_err(|e| bad_input(anyhow::anyhow!("--{e}")))?,
        ),
        None => None,
    };
    // the wall-clock limit counts reading, building and compiling the model too
    let deadline = a
        .wall_clock_limit
        .and_then(|w| powerbond::experiment::wall_clock_limit(w).ok())
        .map(|limit| powerbond::compile::Deadline {
            start: started,
            limit,
        });
    let sets = a
        .set
        .iter()
        .map(|s| parse_set(s))
        .collect::<Result<Vec<_>, _>>()?;
    let model =
        powerbond::model::load_within(&a.file, &sets, deadline.as_ref()).map_err(failure)?;
    let sys = powerbond::error::compile_placed(
        &model,
        &CompileOptions {
            energy: a.energy,
            deadline,
            ..Default::default()
        },
    )
    .map_err(failure)?;
    let method = match &a.solver {
        Some(s) => Some(
            s.parse::<Method>()
                .map_err(|e| bad_input(anyhow::anyhow!("--solver: {e}")))?,
        ),
        None => None,
    };
    let overrides = SimOverrides {
        method,
        rtol: a.rtol,
        atol: a.atol.clone(),
        t_end: a.t_end,
        dt_out: a.dt_out,
        wall_clock_limit: a
            .wall_clock_limit
            .map(|w| {
                powerbond::experiment::wall_clock_limit(w).map_err(|e| {
                    bad_input(anyhow::anyhow!(
                        "--wall-clock-limit {}: {e}",
                        powerbond::solve::fmt_time(w)
                    ))
                })
            })
            .transpose()?,
        max_steps: match a.max_steps {
            Some(0) => {
                return Err(bad_input(anyhow::anyhow!(
                    "--max-steps 0: must be at least 1"
                )))
            }
            n => n,
        },
    };
    let mut opts =
        powerbond::experiment::solver_options(&model, &sys, &overrides).map_err(failure)?;
    opts.cancel = Some(signals::cancel_flag());
    // Into a file without a plot or a verification, the rows go to the file as they are
    // computed (memory independent of their number); else the result is kept.
    let streamed = match (&a.out, &a.plot, &verify) {
        (Some(p), None, None) => Some(p),
        _ => None,
    };
    if streamed.is_none() {
        powerbond::sim::limits::check_result_size(&sys, &opts)
            .map_err(|m| bad_input(anyhow::anyhow!("{}: {m}", a.file.display())))?;
    }
    // the wall-clock limit counts reading and compiling the model too
    opts.wall_clock_limit =
        powerbond::experiment::remaining_wall_clock(opts.wall_clock_limit, started.elapsed())
            .map_err(failed)?;
    let (mut solution, kept) = match streamed {
        Some(p) => {
            let s = powerbond::sim::csv::stream_to_file(p, &sys, |sink| {
                progress::simulate_streaming(&sys, &opts, &model.name, a.quiet, sink)
            })?;
            (s.result, s.last_t)
        }
        None => {
            let result = progress::simulate(&sys, &opts, &model.name, a.quiet);
            // Write what was computed, even after a failure.
            match &a.out {
                Some(p) => output::save_csv(&result, p)?,
                None => result.write_csv(&mut std::io::stdout().lock())?,
            }
            let kept = result.t.last().copied();
            (result, kept)
        }
    };
    if !a.quiet {
        for (n, u) in solution.names.iter().zip(&solution.units) {
            if u.is_unknown() {
                eprintln!("note: the unit of output '{}' is not known (no unit in the CSV header; docs/plotting.md)", tname(n));
            }
        }
    }
    if let (Some(p), Some(f)) = (&a.plot, plot_format) {
        quick_plot::simulation(&solution, &model.name, p, f)?;
    }
    if let Some(v) = &verify {
        if let Ok(report) = powerbond::verify::annotate(&sys, &opts, &mut solution, v) {
            if !a.quiet {
                eprint!("{report}");
            }
        }
    }
    if a.stats {
        eprintln!("{}", solution.stats);
        match &solution.auto {
            Some(a) => eprintln!(
                "method {} (auto: spectral radius {:.3e} 1/s, stiffness {:.3}, oscillatory pairs {})",
                solution.method, a.spectral_radius, a.stiffness, a.oscillatory_pairs
            ),
            None => eprintln!("method {}", solution.method),
        }
    }
    for w in &solution.warnings {
        eprintln!("warning: {}", term(&w.to_string()));
    }
    if let Some(mut e) = solution.error {
        // the solver had what compiling left of the limit; name the whole limit
        if let (powerbond::solve::SolveError::WallClockLimit { limit, .. }, Some(w)) =
            (&mut e, overrides.wall_clock_limit)
        {
            *limit = w;
        }
        let kept = kept.unwrap_or(opts.t0);
        if let powerbond::solve::SolveError::Interrupted { .. } = e {
            return Err(interrupted(anyhow::anyhow!(
                "simulation of {} {e} by {}; the output up to t = {kept} s was written",
                a.file.display(),
                signal_name()
            )));
        }
        let state = match &e {
            powerbond::solve::SolveError::NonFinite { index, .. } => sys
                .state_names()
                .get(*index)
                .map(|n| format!(" (state {index} is {n})"))
                .unwrap_or_default(),
            _ => String::new(),
        };
        return Err(failed(anyhow::anyhow!(
            "simulation of {} failed: {e}{state}; the output up to t = {kept} s was written",
            a.file.display()
        )));
    }
    Ok(())
}
