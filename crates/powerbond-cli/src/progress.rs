//! Progress bars on standard error: the simulated time of a single simulation, the runs
//! done of a sweep, each with an estimate of the time left. Silent when standard error is
//! not a terminal (a pipe, a file, a batch job) or with `--quiet`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use powerbond::compile::System;
use powerbond::experiment::{self, Experiment, ExperimentResult, ModelSource};
use powerbond::model::ModelError;
use powerbond::sim::{Progress, SimResult};
use powerbond::solve::SolverOptions;
use std::io::IsTerminal;

/// Steps of a simulation bar: the simulated span is shown in this many parts.
const SIM_STEPS: u64 = 10_000;

/// Whether bars are drawn: standard error is a terminal and `--quiet` was not given.
pub fn enabled(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// A bar of `len` steps drawn on standard error at most 10 times a second, or a hidden
/// one when bars are off.
fn bar(len: u64, quiet: bool) -> ProgressBar {
    if enabled(quiet) {
        ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr_with_hz(10))
    } else {
        ProgressBar::hidden()
    }
}

/// A bar for the simulated time of one run: `step: t = 0.4210 / 1 s [=====>   ] ETA 3s`.
pub fn sim_bar(label: &str, quiet: bool) -> SimBar {
    let pb = bar(SIM_STEPS, quiet);
    if let Ok(s) = ProgressStyle::with_template("{msg} [{bar:30}] ETA {eta}") {
        pb.set_style(s.progress_chars("=> "));
    }
    let label = powerbond::io::terminal(label).into_owned();
    pb.set_message(label.clone());
    SimBar { pb, label }
}

/// A bar of the simulated time, with the run's name.
pub struct SimBar {
    pb: ProgressBar,
    label: String,
}

impl SimBar {
    /// Whether the bar is drawn.
    pub fn is_hidden(&self) -> bool {
        self.pb.is_hidden()
    }

    /// Show how far the run has come.
    pub fn show(&self, p: Progress) {
        let span = p.t_end - p.t0;
        if !(span > 0.0 && span.is_finite()) {
            return;
        }
        let f = ((p.t - p.t0) / span).clamp(0.0, 1.0);
        let pos = (f * SIM_STEPS as f64).round() as u64;
        if pos != self.pb.position() {
            self.pb.set_position(pos);
            self.pb
                .set_message(format!("{}: t = {:.4} / {} s", self.label, p.t, p.t_end));
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        self.pb.finish_and_clear();
    }
}

/// A bar for the runs of a sweep: `sweep [=====>   ] 12/21 runs, 1 failed, ETA 4s`.
pub fn runs_bar(n: u64, quiet: bool) -> ProgressBar {
    let pb = bar(n, quiet);
    if let Ok(s) = ProgressStyle::with_template("sweep [{bar:30}] {pos}/{len} runs{msg}, ETA {eta}")
    {
        pb.set_style(s.progress_chars("=> "));
    }
    pb
}

/// Simulate `sys` with a bar of the simulated time (see [`powerbond::sim::simulate`]).
pub fn simulate(sys: &System, opts: &SolverOptions, label: &str, quiet: bool) -> SimResult {
    let pb = sim_bar(label, quiet);
    let res = if pb.is_hidden() {
        powerbond::sim::simulate(sys, opts)
    } else {
        powerbond::sim::simulate_with_progress(sys, sys.x0(), opts, &|p| pb.show(p))
    };
    pb.finish();
    res
}

/// [`simulate`], the rows handed to `sink` as they are computed (see
/// [`powerbond::sim::simulate_streaming`]).
pub fn simulate_streaming(
    sys: &System,
    opts: &SolverOptions,
    label: &str,
    quiet: bool,
    sink: &mut dyn powerbond::sim::RowSink,
) -> powerbond::sim::Streamed {
    let pb = sim_bar(label, quiet);
    let show = |p: Progress| pb.show(p);
    let hook: Option<&dyn Fn(Progress)> = if pb.is_hidden() { None } else { Some(&show) };
    let res = powerbond::sim::simulate_streaming(sys, sys.x0(), opts, hook, sink);
    pb.finish();
    res
}

/// Run an experiment on its prepared model with a bar of the simulated time, stopped by
/// SIGINT/SIGTERM (see [`powerbond::experiment::run_prepared`]).
pub fn run_experiment(
    ex: &Experiment,
    source: &dyn ModelSource,
    prepared: &experiment::Prepared,
    quiet: bool,
) -> Result<ExperimentResult, ModelError> {
    let pb = sim_bar(&ex.name, quiet);
    let show = |p: Progress| pb.show(p);
    let control = experiment::RunControl {
        progress: if pb.is_hidden() { None } else { Some(&show) },
        cancel: Some(crate::signals::cancel_flag()),
    };
    let res = experiment::run_prepared(ex, source, prepared, &control);
    pb.finish();
    res
}
