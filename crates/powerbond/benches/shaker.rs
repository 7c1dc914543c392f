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

#[path = "common/shaker_ode.rs"]
mod shaker_ode;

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

/// The repository root.
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shaker_dir() -> PathBuf {
    root().join("examples/shaker")
}

/// Run settings.
struct Cfg {
    /// Smoke run: one repetition of the slow figures, shorter scaling runs.
    quick: bool,
    /// Repetitions of a timed run (its median is reported).
    reps: usize,
}

/// One line of the final table.
struct Row {
    figure: String,
    measured: String,
    target: String,
    verdict: String,
}

#[derive(Default)]
struct Table {
    rows: Vec<Row>,
}

impl Table {
    fn add(&mut self, figure: &str, measured: String, target: &str, verdict: &str) {
        println!("  {figure}: {measured}   [target {target}: {verdict}]");
        self.rows.push(Row {
            figure: figure.into(),
            measured,
            target: target.into(),
            verdict: verdict.into(),
        });
    }

    fn print(&self) {
        let w0 = self.rows.iter().map(|r| r.figure.len()).max().unwrap_or(6);
        let w1 = self
            .rows
            .iter()
            .map(|r| r.measured.len())
            .max()
            .unwrap_or(8);
        let w2 = self.rows.iter().map(|r| r.target.len()).max().unwrap_or(6);
        println!(
            "\n| {:w0$} | {:w1$} | {:w2$} | verdict |",
            "figure", "measured", "target"
        );
        println!(
            "|{}|{}|{}|---------|",
            "-".repeat(w0 + 2),
            "-".repeat(w1 + 2),
            "-".repeat(w2 + 2)
        );
        for r in &self.rows {
            println!(
                "| {:w0$} | {:w1$} | {:w2$} | {} |",
                r.figure, r.measured, r.target, r.verdict
            );
        }
    }
}

fn pass(ok: bool) -> &'static str {
    if ok {
        "pass"
    } else {
        "FAIL"
    }
}

/// CPU time (s) of this process so far, summed over its threads from
/// `/proc/self/task/*/schedstat` (nanoseconds on the CPU; Linux). `None` elsewhere.
fn cpu_now() -> Option<f64> {
    let mut ns: u64 = 0;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let path = task.ok()?.path().join("schedstat");
        let text = std::fs::read_to_string(path).ok()?;
        ns += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// The clock the figures use: process CPU time where the OS gives it (the machines this
/// runs on are shared, and CPU time does not count the time other processes hold the
/// cores), wall time otherwise.
fn clock_name() -> &'static str {
    if cpu_now().is_some() {
        "process CPU time"
    } else {
        "wall time"
    }
}

/// Shortest batch of calls timed as one sample (s of wall time): the CPU clock read from
/// `/proc` advances in scheduler ticks (4 ms here), so a short run is repeated in a batch
/// and the batch's time divided by its length.
const MIN_BATCH: f64 = 0.3;

/// Median time per call (s, see [`clock_name`]) over `reps` samples of `f`, and the last
/// result.
fn timed<R>(reps: usize, mut f: impl FnMut() -> R) -> (f64, R) {
    let c0 = cpu_now();
    let t0 = Instant::now();
    let mut last = f();
    let first_wall = t0.elapsed().as_secs_f64();
    let first = match (c0, cpu_now()) {
        (Some(a), Some(b)) => b - a,
        _ => first_wall,
    };
    let batch = if c0.is_some() {
        ((MIN_BATCH / first_wall.max(1e-7)).ceil() as usize).clamp(1, 100_000)
    } else {
        1
    };
    if batch == 1 && reps <= 1 {
        return (first, last);
    }
    let mut times = Vec::with_capacity(reps.max(1));
    for _ in 0..reps.max(1) {
        let c0 = cpu_now();
        let t0 = Instant::now();
        for _ in 0..batch {
            last = f();
        }
        let wall = t0.elapsed().as_secs_f64();
        let t = match (c0, cpu_now()) {
            (Some(a), Some(b)) => b - a,
            _ => wall,
        };
        times.push(t / batch as f64);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], last)
}

fn ms(s: f64) -> String {
    if s >= 10.0 {
        format!("{s:.1} s")
    } else if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else {
        format!("{:.2} ms", s * 1e3)
    }
}

/// Model text -> ready `System` (what the compilation figure times).
fn compile_text(name: &str, text: &str, set: &[(String, String)]) -> Result<System, String> {
    compile_text_sim(name, text, set).map(|(sys, _)| sys)
}

/// Model text -> ready `System` and the model file's `[simulation]` settings.
fn compile_text_sim(
    name: &str,
    text: &str,
    set: &[(String, String)],
) -> Result<(System, SimSettings), String> {
    let mut spec = read_model_str(name, text).map_err(|e| e.to_string())?;
    for (k, v) in set {
        spec.set(k, v);
    }
    let model = build(&spec).map_err(|e| e.to_string())?;
    let sys = compile(&model, &CompileOptions::default()).map_err(|e| e.to_string())?;
    Ok((sys, model.sim))
}

/// A time experiment of examples/shaker: its compiled system and solver options.
fn load_experiment(file: &str) -> Result<(System, SolverOptions), String> {
    let path = shaker_dir().join("experiments").join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let ex = read_experiment_str(&path.display().to_string(), &text).map_err(|e| e.to_string())?;
    let mpath = shaker_dir().join("experiments").join(&ex.model);
    let mtext = std::fs::read_to_string(&mpath).map_err(|e| format!("{}: {e}", mpath.display()))?;
    let mut spec =
        read_model_str(&mpath.display().to_string(), &mtext).map_err(|e| e.to_string())?;
    for (k, v) in &ex.set {
        spec.set(k, v);
    }
    let model = build(&spec).map_err(|e| e.to_string())?;
    let sys = compile(&model, &CompileOptions::default()).map_err(|e| e.to_string())?;
    let method: Method = ex
        .solver
        .clone()
        .unwrap_or_else(|| model.sim.solver.clone())
        .parse()
        .map_err(|e: powerbond::solve::SolveError| e.to_string())?;
    let opts = SolverOptions {
        method,
        rtol: ex.rtol.unwrap_or(model.sim.rtol),
        atol: sys.absolute_tolerances(
            ex.atol.as_ref().unwrap_or(&model.sim.atol),
            ex.rtol.unwrap_or(model.sim.rtol),
        ),
        t0: model.sim.t_start,
        t_end: ex.t_end.unwrap_or(model.sim.t_end),
        dt_out: ex.dt_out.unwrap_or(model.sim.dt_out),
        ..SolverOptions::default()
    };
    Ok((sys, opts))
}

/// The hose-line model with hose A in `n` segments.
fn hose_line_text(n: usize) -> Result<String, String> {
    let path = shaker_dir().join("models/hose_line.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let key = "segments = \"1\"";
    if !text.contains(key) {
        return Err(format!("{}: no `{key}` to rewrite", path.display()));
    }
    Ok(text.replace(key, &format!("segments = \"{n}\"")))
}

/// The hand-written simplified shaker behind powerbond's `OdeSystem` trait.
struct HandOde {
    p: Params,
    pattern: Vec<(usize, usize)>,
}

impl HandOde {
    fn new(p: Params) -> Self {
        HandOde {
            p,
            pattern: shaker_ode::jacobian_pattern(),
        }
    }
}

fn state(x: &[f64]) -> [f64; N] {
    let mut s = [0.0; N];
    s.copy_from_slice(&x[..N]);
    s
}

impl OdeSystem for HandOde {
    fn n_states(&self) -> usize {
        N
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(&self.p.rhs(t, &state(x)));
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.pattern.clone()
    }
    fn jacobian(&self, t: f64, x: &[f64], values: &mut [f64]) {
        let j = self.p.jacobian(t, &state(x));
        for (v, &(r, c)) in values.iter_mut().zip(&self.pattern) {
            *v = j[r][c];
        }
    }
}

/// Largest relative difference between the analytic Jacobian and forward differences
/// along a few states of a trajectory (a check of the transcription). Forward, because
/// the analytic Jacobian is one-sided at the kinks (the valve at `x_v = 0`, where the
/// trajectory starts).
fn jacobian_check(p: &Params, states: &[Vec<f64>]) -> (f64, String) {
    let mut worst: (f64, String) = (0.0, String::new());
    let pat = shaker_ode::jacobian_pattern();
    for (k, x) in states.iter().enumerate().step_by(states.len().max(10) / 10) {
        let t = k as f64 * 1e-3 + 1e-4;
        let s = state(x);
        let j = p.jacobian(t, &s);
        for c in 0..N {
            let h = 1e-7 * s[c].abs().max(1e-6);
            let mut sp = s;
            sp[c] += h;
            let (fp, f0) = (p.rhs(t, &sp), p.rhs(t, &s));
            for r in 0..N {
                let fd = (fp[r] - f0[r]) / h;
                let scale = fd.abs().max(j[r][c].abs()).max(1e-3);
                let d = (fd - j[r][c]).abs() / scale;
                if d > 1e-8 && !pat.contains(&(r, c)) {
                    return (f64::INFINITY, format!("({r}, {c}) outside the pattern"));
                }
                if d > worst.0 {
                    worst = (
                        d,
                        format!(
                            "at ({r}, {c}), t = {t}: analytic {:e}, differences {fd:e}",
                            j[r][c]
                        ),
                    );
                }
            }
        }
    }
    worst
}

/// What the external harnesses print: `key value` lines.
struct External {
    seconds: f64,
    fields: Vec<(String, String)>,
}

impl External {
    fn get(&self, k: &str) -> Option<&str> {
        self.fields
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    fn num(&self, k: &str) -> Option<f64> {
        self.get(k).and_then(|v| v.parse().ok())
    }
}

fn run_external(cmd: &mut Command) -> Result<External, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("cannot start {cmd:?}: {e} (run bench/setup.sh)"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<(String, String)> = text
        .lines()
        .filter_map(|l| l.split_once(' '))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let ext = External {
        seconds: 0.0,
        fields,
    };
    let seconds = ext
        .num("median_seconds")
        .ok_or_else(|| format!("{cmd:?}: no median_seconds in its output:\n{text}"))?;
    Ok(External { seconds, ..ext })
}

/// Final (x, v, p_A, p_B, x_v) from an external harness.
fn ext_final(e: &External) -> Option<[f64; 5]> {
    Some([
        e.num("final_x")?,
        e.num("final_v")?,
        e.num("final_pA")?,
        e.num("final_pB")?,
        e.num("final_xv")?,
    ])
}

/// Final (x, v, p_A, p_B, x_v) of a powerbond run.
fn sim_final(r: &SimResult) -> Option<[f64; 5]> {
    Some([
        r.last("x")?,
        r.last("v")?,
        r.last("p_A")?,
        r.last("p_B")?,
        r.last("x_v")?,
    ])
}

fn diff_text(a: &[f64; 5], b: &[f64; 5]) -> (String, bool) {
    let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| (a - b).abs()).collect();
    // bounds of tests/shaker_reference.rs: 0.05 mm, 0.1 mm/s, 0.05 MPa, 1e-4
    let ok = d[0] < 0.05e-3 && d[1] < 1e-4 && d[2] < 0.05e6 && d[3] < 0.05e6 && d[4] < 1e-4;
    (
        format!(
            "|dx| {:.1e} m, |dv| {:.1e} m/s, |dp_A| {:.1e} Pa, |dp_B| {:.1e} Pa, |dx_v| {:.1e}",
            d[0], d[1], d[2], d[3], d[4]
        ),
        ok,
    )
}

fn hand_final(sol: &powerbond::solve::Solution) -> Option<[f64; 5]> {
    let x = sol.x.last()?;
    Some([x[X], x[V], x[PA], x[PB], x[XV]])
}

const SOLVERS: [(&str, Method); 5] = [
    ("auto", Method::Auto),
    ("bdf", Method::Bdf),
    ("esdirk34", Method::Esdirk),
    ("trbdf2", Method::TrBdf2),
    ("tsit45", Method::Explicit),
];

/// What one run of a benchmark gives the solver sweep: its error, its work, the method used.
type RunOutcome = (Option<String>, SolverStats, Method);

/// Median time of each solver on one benchmark (None: failed or over the time limit).
fn solver_sweep(
    name: &str,
    reps: usize,
    limit: Duration,
    run: &dyn Fn(&SolverOptions) -> RunOutcome,
    base: &SolverOptions,
    table: &mut Table,
) {
    let mut times: Vec<(&str, Option<f64>)> = Vec::new();
    let mut auto_pick = String::new();
    for (sname, m) in SOLVERS {
        let opts = SolverOptions {
            method: m,
            wall_clock_limit: Some(limit),
            ..base.clone()
        };
        // one run first: a failing or very slow solver is not repeated
        let (first, (err, stats, used)) = timed(1, || run(&opts));
        let t = if err.is_some() {
            None
        } else if first > 2.0 {
            Some(first)
        } else {
            Some(timed(reps, || run(&opts)).0)
        };
        if m == Method::Auto {
            auto_pick = used.to_string();
        }
        println!(
            "    {name} --solver {sname}: {} ({}){}",
            t.map_or("-".into(), ms),
            stats,
            err.map_or(String::new(), |e| format!(" FAILED: {e}"))
        );
        times.push((sname, t));
    }
    let best = times
        .iter()
        .skip(1)
        .filter_map(|(n, t)| t.map(|t| (*n, t)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let auto = times[0].1;
    match (auto, best) {
        (Some(a), Some((bn, b))) => {
            let r = a / b;
            table.add(
                &format!("auto / best solver: {name}"),
                format!("{r:.2} (auto = {auto_pick} {}, best {bn} {})", ms(a), ms(b)),
                "<= 1.5",
                pass(r <= 1.5),
            );
        }
        _ => table.add(
            &format!("auto / best solver: {name}"),
            "auto or every solver failed".into(),
            "<= 1.5",
            "FAIL",
        ),
    }
}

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

/// Section 6: the hose line with hose A in N = 1, 10, 100, 1000 segments.
fn scaling_section(cfg: &Cfg, table: &mut Table) -> Result<(), String> {
    println!("== scaling: hose A in N segments (examples/shaker/models/hose_line.toml, step)");
    // The same window for every N: the first 20 ms of the step, the valve saturated (the
    // hardest part of the run). Tolerances: the model file's (rtol 1e-6, atol = "nominal":
    // rtol times each state's nominal magnitude, so every N is asked the same accuracy
    // per segment), and for comparison one scalar atol of 1e-9 on every state (which asks
    // 10x more of each segment flow at N = 1000 than at N = 100).
    let t_end = if cfg.quick { 0.005 } else { 0.02 };
    // per tolerance mode (the file's, then the scalar 1e-9) and N: (time per simulated
    // second, time per step, steps), None for a failed run; each N compiled once
    let mut per_second: [Vec<Option<(f64, f64, usize)>>; 2] = [Vec::new(), Vec::new()];
    for n in [1usize, 10, 100, 1000] {
        let text = hose_line_text(n)?;
        let (sys, sim) = compile_text_sim("hose_line.toml", &text, &[])?;
        for (mode, atol) in [sim.atol.clone(), Atol::Value(1e-9)]
            .into_iter()
            .enumerate()
        {
            let target = mode == 0;
            let opts = SolverOptions {
                t_end,
                dt_out: 1e-3,
                rtol: sim.rtol,
                atol: sys.absolute_tolerances(&atol, sim.rtol),
                wall_clock_limit: Some(Duration::from_secs(120)),
                method: Method::Auto,
                ..SolverOptions::default()
            };
            let r = match (cfg.quick, n) {
                (true, _) => 1,
                (false, 1000) => 3,
                (false, _) => 5,
            };
            let (t, sol) = timed(r, || solve(&sys, sys.x0(), &opts));
            let fail = sol.error.as_ref().map(|e| e.to_string());
            println!(
                "  atol {atol}, N = {n}: {} states, {} for {t_end} s ({}){}",
                sys.n_states(),
                ms(t),
                sol.stats,
                fail.clone()
                    .map_or(String::new(), |e| format!(" FAILED: {e}"))
            );
            if target {
                table.add(
                    &format!(
                        "hose N = {n}: time per simulated second (auto = {})",
                        sol.method
                    ),
                    match &fail {
                        None => format!(
                            "{} ({} states, {} steps)",
                            ms(t / t_end),
                            sys.n_states(),
                            sol.stats.steps
                        ),
                        Some(e) => format!("failed: {e}"),
                    },
                    "-",
                    "info",
                );
            }
            per_second[mode].push(fail.is_none().then_some((
                t / t_end,
                t / sol.stats.steps.max(1) as f64,
                sol.stats.steps,
            )));
        }
    }
    for (mode, runs) in per_second.iter().enumerate() {
        let target = mode == 0;
        let what = if target {
            "scaling: time(N=1000) / time(N=100)"
        } else {
            "scaling with one scalar atol 1e-9: time(N=1000) / time(N=100)"
        };
        match (runs[2], runs[3]) {
            (Some((a, step_a, n_a)), Some((b, step_b, n_b))) => {
                let r = b / a;
                if target {
                    table.add(
                        "scaling, per step: (time/step)(N=1000) / (time/step)(N=100)",
                        format!(
                            "{:.1} ({} vs {} per step)",
                            step_b / step_a,
                            ms(step_b),
                            ms(step_a)
                        ),
                        "-",
                        "info",
                    );
                    table.add(what, format!("{r:.1}"), "<= 12", pass(r <= 12.0));
                } else {
                    table.add(what, format!("{r:.1} (steps {n_a} -> {n_b})"), "-", "info");
                }
            }
            _ => table.add(
                what,
                "a run failed".into(),
                if target { "<= 12" } else { "-" },
                if target { "FAIL" } else { "info" },
            ),
        }
    }

    Ok(())
}

/// Section 8: model text -> ready `System` for the full circuit and the N = 1000 hose line.
fn compile_section(cfg: &Cfg, table: &mut Table) -> Result<(), String> {
    println!("== model compilation (read file, validate, causality, equations, Jacobian)");
    {
        let path = shaker_dir().join("models/full_circuit.toml");
        let (t, sys) = timed(if cfg.quick { 1 } else { 5 }, || {
            let text = std::fs::read_to_string(&path).map_err(|e| e.to_string())?;
            compile_text("full_circuit.toml", &text, &[])
        });
        let sys = sys?;
        table.add(
            "compile full_circuit.toml",
            format!("{} ({} states)", ms(t), sys.n_states()),
            "<= 10 ms",
            pass(t <= 10e-3),
        );
        let text = hose_line_text(1000)?;
        let (t, sys) = timed(if cfg.quick { 1 } else { 3 }, || {
            compile_text("hose_line.toml", &text, &[])
        });
        let sys = sys?;
        table.add(
            "compile hose_line.toml, N = 1000",
            format!("{} ({} states)", ms(t), sys.n_states()),
            "<= 200 ms",
            pass(t <= 0.2),
        );
    }

    Ok(())
}

fn run_all(cfg: &Cfg, table: &mut Table) -> Result<(), String> {
    let reps = cfg.reps;
    // ---- 1. the shaker scenarios
    println!("== shaker scenarios (rtol, atol and solver of the files; output every 1 ms)");
    let mut scen = Vec::new();
    let mut auto_times = Vec::new();
    for (name, file) in [
        ("step", "step.toml"),
        ("sine", "sine.toml"),
        ("full-circuit", "full-circuit.toml"),
    ] {
        let (sys, opts) = load_experiment(file)?;
        // as a user runs it: the file's settings (solver auto), with the output columns
        let (t_auto_sim, r_auto) = timed(reps, || simulate(&sys, &opts));
        if let Some(e) = &r_auto.error {
            return Err(format!("{name}: {e}"));
        }
        let (t_auto, _) = timed(reps, || solve(&sys, sys.x0(), &opts));
        table.add(
            &format!(
                "{name}: time (auto = {}, rtol {:e})",
                r_auto.method, opts.rtol
            ),
            format!(
                "{} solve, {} with the output columns ({} states)",
                ms(t_auto),
                ms(t_auto_sim),
                sys.n_states()
            ),
            "-",
            "info",
        );
        // BDF, the integrator of the hand-written, CVODE and scipy comparisons; the solve
        // alone (states on the output grid), as those runs are timed
        let opts = SolverOptions {
            method: Method::Bdf,
            ..opts
        };
        let r = simulate(&sys, &opts);
        if let Some(e) = &r.error {
            return Err(format!("{name} (bdf): {e}"));
        }
        let (t, _) = timed(reps, || solve(&sys, sys.x0(), &opts));
        table.add(
            &format!("{name}: time (bdf)"),
            format!("{} solve; {}", ms(t), r.stats),
            "-",
            "info",
        );
        scen.push((name, sys, opts, t, r));
        auto_times.push((t_auto, r_auto.method, sim_final(&r_auto)));
    }

    // ---- 2. the hand-written ODE through the same integrator
    println!("== hand-written simplified shaker, same integrator (diffsol BDF via OdeSystem)");
    for (k, (name, p)) in [("step", Params::step()), ("sine", Params::sine())]
        .into_iter()
        .enumerate()
    {
        let (_, _, opts, t_pb, r_pb) = &scen[k];
        let ode = HandOde::new(p.clone());
        let x0 = p.initial();
        let (t, sol) = timed(reps, || solve(&ode, &x0, opts));
        if let Some(e) = &sol.error {
            return Err(format!("hand-written {name}: {e}"));
        }
        if k == 0 {
            let (jc, at) = jacobian_check(&p, &sol.x);
            println!(
                "  analytic Jacobian vs forward differences: max rel. difference {jc:.1e} {at}"
            );
        }
        let same = match (hand_final(&sol), sim_final(r_pb)) {
            (Some(a), Some(b)) => diff_text(&a, &b),
            _ => ("no final state".into(), false),
        };
        println!(
            "  {name}: final state hand-written vs powerbond: {}",
            same.0
        );
        let ratio = t_pb / t;
        table.add(
            &format!("{name}: powerbond / hand-written Rust (same BDF)"),
            format!(
                "{ratio:.2} ({} vs {}; hand: {})",
                ms(*t_pb),
                ms(t),
                sol.stats
            ),
            "<= 1.2",
            pass(ratio <= 1.2),
        );
    }

    // ---- 3. SUNDIALS CVODE on the same equations
    println!("== SUNDIALS CVODE (bench/cvode/shaker_cvode.c)");
    let cvode = root().join("target/bench/shaker_cvode");
    for (k, name) in ["step", "sine"].into_iter().enumerate() {
        let (_, _, opts, t_pb, r_pb) = &scen[k];
        let n = if cfg.quick { 3 } else { 20 };
        let res = run_external(
            Command::new(&cvode)
                .arg(name)
                .arg(format!("{}", opts.t_end))
                .arg(n.to_string()),
        );
        match res {
            Ok(e) => {
                let same = match (ext_final(&e), sim_final(r_pb)) {
                    (Some(a), Some(b)) => diff_text(&a, &b),
                    _ => ("no final state".into(), false),
                };
                println!(
                    "  {name}: CVODE {} ({} steps, {} rhs, {} jac, {} LU setups; {}); final state vs powerbond: {}",
                    ms(e.seconds),
                    e.get("steps").unwrap_or("?"),
                    e.get("rhs_evals").unwrap_or("?"),
                    e.get("jac_evals").unwrap_or("?"),
                    e.get("lu_setups").unwrap_or("?"),
                    e.get("jacobian").unwrap_or("?"),
                    same.0
                );
                let verdict = |ratio: f64| {
                    if !same.1 {
                        "FAIL (trajectories differ)"
                    } else if ratio <= 0.5 {
                        "pass"
                    } else if ratio <= 1.0 {
                        "FAIL (but < 1.0)"
                    } else {
                        "FAIL"
                    }
                };
                let within = |ok: bool| if ok { "within bounds" } else { "OUT of bounds" };
                // as a user runs it (the default solver, auto), and method for method
                let (t_auto, m_auto, final_auto) = auto_times[k];
                let same_auto = match (ext_final(&e), final_auto) {
                    (Some(a), Some(b)) => diff_text(&a, &b).1,
                    _ => false,
                };
                let ratio = t_auto / e.seconds;
                table.add(
                    &format!("{name}: powerbond (auto = {m_auto}) / CVODE"),
                    format!(
                        "{ratio:.2} ({} vs {}; final-state diff {})",
                        ms(t_auto),
                        ms(e.seconds),
                        within(same_auto)
                    ),
                    "<= 0.5, never > 1.0",
                    if same_auto {
                        verdict(ratio)
                    } else {
                        "FAIL (trajectories differ)"
                    },
                );
                let ratio = t_pb / e.seconds;
                table.add(
                    &format!("{name}: powerbond BDF / CVODE BDF"),
                    format!(
                        "{ratio:.2} ({} vs {}; final-state diff {})",
                        ms(*t_pb),
                        ms(e.seconds),
                        within(same.1)
                    ),
                    "<= 0.5, never > 1.0",
                    verdict(ratio),
                );
            }
            Err(e) => table.add(
                &format!("{name}: powerbond / CVODE"),
                format!("not measured: {e}"),
                "<= 0.5, never > 1.0",
                "n/a",
            ),
        }
    }

    // ---- 4. scipy solve_ivp BDF
    println!("== scipy solve_ivp BDF (bench/scipy/shaker_scipy.py)");
    {
        let (_, _, opts, t_pb, r_pb) = &scen[0];
        let n = if cfg.quick { 1 } else { 3 };
        let res = run_external(
            Command::new("python3")
                .arg(root().join("bench/scipy/shaker_scipy.py"))
                .arg("step")
                .arg(format!("{}", opts.t_end))
                .arg(n.to_string()),
        );
        match res {
            Ok(e) => {
                let same = match (ext_final(&e), sim_final(r_pb)) {
                    (Some(a), Some(b)) => diff_text(&a, &b),
                    _ => ("no final state".into(), false),
                };
                println!(
                    "  step: scipy {} ({} rhs, {} jac, {} LU); final state vs powerbond: {}",
                    ms(e.seconds),
                    e.get("rhs_evals").unwrap_or("?"),
                    e.get("jac_evals").unwrap_or("?"),
                    e.get("lu_setups").unwrap_or("?"),
                    same.0
                );
                let speedup = e.seconds / t_pb;
                table.add(
                    "step: scipy BDF / powerbond",
                    format!("{speedup:.0}x ({} vs {})", ms(e.seconds), ms(*t_pb)),
                    ">= 100x",
                    pass(speedup >= 100.0),
                );
            }
            Err(e) => table.add(
                "step: scipy BDF / powerbond",
                format!("not measured: {e}"),
                ">= 100x",
                "n/a",
            ),
        }
    }

    // ---- 5. auto against every solver
    println!("== --solver auto against each solver");
    let limit = Duration::from_secs(if cfg.quick { 10 } else { 30 });
    let sreps = if cfg.quick { 1 } else { 3 };
    for (name, sys, opts, _, _) in &scen {
        solver_sweep(name, sreps, limit, &sim_runner(sys), opts, table);
    }
    {
        let ode = HandOde::new(Params::step());
        let x0 = ode.p.initial();
        let run = |o: &SolverOptions| {
            let sol = solve(&ode, &x0, o);
            (sol.error.map(|e| e.to_string()), sol.stats, sol.method)
        };
        solver_sweep("hand-written step", sreps, limit, &run, &scen[0].2, table);
    }

    // ---- 6. scaling with the hose segments
    scaling_section(cfg, table)?;

    // ---- 7. fixed step at 10 kHz
    println!("== fixed step h = 1e-4 s on the simplified shaker (step, 1 s)");
    {
        let (_, sys, opts, _, _) = &scen[0];
        for (label, scheme) in [
            (
                "linearly implicit Euler",
                FixedScheme::LinearlyImplicitEuler,
            ),
            ("RK4", FixedScheme::Rk4),
        ] {
            let o = SolverOptions {
                method: Method::FixedStep { scheme, h: 1e-4 },
                ..opts.clone()
            };
            let (t, sol) = timed(reps, || solve(sys, sys.x0(), &o));
            let steps = sol.stats.steps.max(1);
            let us = t / steps as f64 * 1e6;
            match &sol.error {
                None => table.add(
                    &format!("fixed step 10 kHz ({label}): time per step"),
                    format!("{us:.2} µs ({steps} steps)"),
                    "<= 5 µs",
                    pass(us <= 5.0),
                ),
                Some(e) => table.add(
                    &format!("fixed step 10 kHz ({label}): time per step"),
                    format!("failed: {e}"),
                    "<= 5 µs",
                    "FAIL",
                ),
            }
        }
    }

    // ---- 8. compilation, file -> ready System
    compile_section(cfg, table)?;

    // ---- 9. peak memory of a 10 s run
    println!("== peak memory: 10 s step run, 1 ms output, in a child process");
    {
        let exe = std::env::current_exe().map_err(|e| e.to_string())?;
        let out = Command::new(&exe)
            .arg("--child-peak-memory")
            .output()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let kb: Option<f64> = text
            .lines()
            .find_map(|l| l.strip_prefix("vmhwm_kb "))
            .and_then(|v| v.trim().parse().ok());
        match (out.status.success(), kb) {
            (true, Some(kb)) => {
                let mb = kb / 1024.0;
                table.add(
                    "peak memory (VmHWM), 10 s step, 1 ms output",
                    format!("{mb:.1} MB"),
                    "<= 50 MB",
                    pass(mb <= 50.0),
                );
            }
            _ => table.add(
                "peak memory (VmHWM), 10 s step, 1 ms output",
                format!(
                    "not measured: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
                "<= 50 MB",
                "FAIL",
            ),
        }
    }
    Ok(())
}
