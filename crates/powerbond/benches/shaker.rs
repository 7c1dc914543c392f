//! The speed benchmark of issue 7 (docs/performance.md): every figure, measured in one run
//! as the median over repeated runs, printed in a table beside its target.
//!
//! ```sh
//! bench/setup.sh                                  # SUNDIALS, scipy, the CVODE harness
//! cargo bench -p powerbond --bench shaker         # the full run (a few minutes)
//! cargo bench -p powerbond --bench shaker -- --quick   # a smoke run (fewer repetitions)
//! ```
//!
//! A `harness = false` binary rather than criterion: the figures are ratios between
//! measurements of one run (powerbond against the hand-written ODE, CVODE, scipy, the
//! solvers against each other), targets and solver statistics, which a statistics
//! harness does not print; and it needs no extra dependency.

#[path = "shaker_parts/reference.rs"]
mod reference;
#[path = "shaker_parts/sections.rs"]
mod sections;
#[path = "common/shaker_ode.rs"]
mod shaker_ode;
#[path = "shaker_parts/support.rs"]
mod support;

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::experiment::read_experiment_str;
use powerbond::graph::{Atol, SimSettings};
use powerbond::model::{build, read_model_str};
use powerbond::sim::{simulate, SimResult};
use powerbond::solve::{solve, FixedScheme, Method, OdeSystem, SolverOptions, SolverStats};
use shaker_ode::{Params, N, PA, PB, V, X, XV};
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};
#[allow(unused_imports)]
use {reference::*, sections::*, support::*};

fn sim_runner(sys: &System) -> impl Fn(&SolverOptions) -> RunOutcome + '_ {
    move |o: &SolverOptions| {
        let sol = solve(sys, sys.x0(), o);
        (sol.error.map(|e| e.to_string()), sol.stats, sol.method)
    }
}

/// The child process of the peak-memory figure: a 10 s step run with 1 ms output, then
/// the peak resident set size (VmHWM) of this process.
fn child_peak_memory() -> Result<(), String> {
    let (sys, opts) = load_experiment("step.toml")?;
    let opts = SolverOptions {
        t_end: 10.0,
        ..opts
    };
    let r = simulate(&sys, &opts);
    if let Some(e) = &r.error {
        return Err(format!("10 s step run failed: {e}"));
    }
    let status = std::fs::read_to_string("/proc/self/status").map_err(|e| e.to_string())?;
    let hwm = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .ok_or("no VmHWM in /proc/self/status")?;
    println!("rows {}", r.rows.len());
    println!("vmhwm_kb {}", hwm.trim().trim_end_matches("kB").trim());
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--child-peak-memory") {
        if let Err(e) = child_peak_memory() {
            eprintln!("error: {e}");
            std::process::exit(3);
        }
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--profile-step") {
        // one step-scenario run and nothing else, for `valgrind --tool=callgrind`; an
        // optional solver name after the flag replaces the file's (auto)
        let method: Option<Method> = args.get(k + 1).and_then(|m| m.parse().ok());
        let run = |(sys, mut opts): (System, SolverOptions)| {
            if let Some(m) = method {
                opts.method = m;
            }
            (simulate(&sys, &opts), sys)
        };
        match load_experiment("step.toml").map(run) {
            Ok((r, sys)) => println!(
                "{}; {} roots; tapes {:?}",
                r.stats,
                sys.n_roots(),
                sys.tape_sizes()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(3);
            }
        }
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--profile-hand") {
        // one run of the hand-written step ODE, for callgrind (solver as --profile-step)
        let method: Option<Method> = args.get(k + 1).and_then(|m| m.parse().ok());
        match load_experiment("step.toml") {
            Ok((_, mut opts)) => {
                if let Some(m) = method {
                    opts.method = m;
                }
                let p = Params::step();
                let sol = solve(&HandOde::new(p.clone()), &p.initial(), &opts);
                println!("{}", sol.stats);
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(3);
            }
        }
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--profile-hose") {
        // one 20 ms run of the hose line with N segments (default 100), for callgrind
        let n: usize = args.get(k + 1).and_then(|v| v.parse().ok()).unwrap_or(100);
        let run = || -> Result<String, String> {
            let (sys, sim) = compile_text_sim("hose_line.toml", &hose_line_text(n)?, &[])?;
            let opts = SolverOptions {
                t_end: 0.02,
                dt_out: 1e-3,
                rtol: sim.rtol,
                atol: sys.absolute_tolerances(&sim.atol, sim.rtol),
                ..SolverOptions::default()
            };
            let sol = solve(&sys, sys.x0(), &opts);
            Ok(format!(
                "N = {n}: {} states, {}: {}",
                sys.n_states(),
                sol.method,
                sol.stats
            ))
        };
        match run() {
            Ok(s) => println!("{s}"),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(3);
            }
        }
        return;
    }
    type Section = fn(&Cfg, &mut Table) -> Result<(), String>;
    for (flag, section) in [
        ("--scaling-only", scaling_section as Section),
        ("--compile-only", compile_section),
    ] {
        if args.iter().any(|a| a == flag) {
            let cfg = Cfg {
                quick: false,
                reps: 5,
            };
            let mut table = Table::default();
            let res = section(&cfg, &mut table);
            table.print();
            if let Err(e) = res {
                eprintln!("error: {e}");
                std::process::exit(3);
            }
            return;
        }
    }
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!(
            "powerbond speed benchmark (docs/performance.md)\n\n\
             usage: cargo bench -p powerbond --bench shaker [-- --quick]\n\n\
             --quick   smoke run: one repetition, short scaling runs\n\
             --profile-step [SOLVER]   only one run of the step scenario (for callgrind)\n\
             --profile-hand [SOLVER]   only one run of the hand-written step ODE\n\
             --compile-only   only the model-compilation figures\n\
             --scaling-only   only the scaling figures (hose line, N = 1 .. 1000)\n\
             --profile-hose N   only one 20 ms run of the hose line with N segments\n\
             Run bench/setup.sh first for the CVODE and scipy comparisons."
        );
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let cfg = Cfg {
        quick,
        reps: if quick { 1 } else { 5 },
    };
    let clock = Instant::now();
    println!(
        "times: {}, median of {} runs (--quick: 1); see docs/performance.md",
        clock_name(),
        cfg.reps
    );
    let mut table = Table::default();
    if let Err(e) = run_all(&cfg, &mut table) {
        eprintln!("error: {e}");
        table.print();
        std::process::exit(3);
    }
    table.print();
    println!(
        "\n(times: {}; machine: {}, {} cores; total {:.0} s wall{})",
        clock_name(),
        cpu_name(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        clock.elapsed().as_secs_f64(),
        if cfg.quick { ", --quick" } else { "" }
    );
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|l| l.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}
