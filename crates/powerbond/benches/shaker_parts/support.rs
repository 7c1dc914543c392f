//! Paths, the results table, timing and the model loaders of the benchmark.

use super::*;

/// The repository root.
pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub(crate) fn shaker_dir() -> PathBuf {
    root().join("examples/shaker")
}

/// Run settings.
pub(crate) struct Cfg {
    /// Smoke run: one repetition of the slow figures, shorter scaling runs.
    pub(crate) quick: bool,
    /// Repetitions of a timed run (its median is reported).
    pub(crate) reps: usize,
}

/// One line of the final table.
pub(crate) struct Row {
    pub(crate) figure: String,
    pub(crate) measured: String,
    pub(crate) target: String,
    pub(crate) verdict: String,
}

#[derive(Default)]
pub(crate) struct Table {
    pub(crate) rows: Vec<Row>,
}

impl Table {
    pub(crate) fn add(&mut self, figure: &str, measured: String, target: &str, verdict: &str) {
        println!("  {figure}: {measured}   [target {target}: {verdict}]");
        self.rows.push(Row {
            figure: figure.into(),
            measured,
            target: target.into(),
            verdict: verdict.into(),
        });
    }

    pub(crate) fn print(&self) {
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

pub(crate) fn pass(ok: bool) -> &'static str {
    if ok {
        "pass"
    } else {
        "FAIL"
    }
}

/// CPU time (s) of this process so far, summed over its threads from
/// `/proc/self/task/*/schedstat` (nanoseconds on the CPU; Linux). `None` elsewhere.
pub(crate) fn cpu_now() -> Option<f64> {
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
pub(crate) fn clock_name() -> &'static str {
    if cpu_now().is_some() {
        "process CPU time"
    } else {
        "wall time"
    }
}

/// Shortest batch of calls timed as one sample (s of wall time): the CPU clock read from
/// `/proc` advances in scheduler ticks (4 ms here), so a short run is repeated in a batch
/// and the batch's time divided by its length.
pub(crate) const MIN_BATCH: f64 = 0.3;

/// Median time per call (s, see [`clock_name`]) over `reps` samples of `f`, and the last
/// result.
pub(crate) fn timed<R>(reps: usize, mut f: impl FnMut() -> R) -> (f64, R) {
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

pub(crate) fn ms(s: f64) -> String {
    if s >= 10.0 {
        format!("{s:.1} s")
    } else if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else {
        format!("{:.2} ms", s * 1e3)
    }
}

/// Model text -> ready `System` (what the compilation figure times), with the native code of every tape generated at once
/// (`native_after = 0`): the compilation figure includes code generation, as before
/// tiered evaluation moved it into the first evaluations of a run.
pub(crate) fn compile_text_native(name: &str, text: &str) -> Result<System, String> {
    let spec = read_model_str(name, text).map_err(|e| e.to_string())?;
    let model = build(&spec).map_err(|e| e.to_string())?;
    let opts = CompileOptions {
        native_after: Some(0),
        ..CompileOptions::default()
    };
    compile(&model, &opts).map_err(|e| e.to_string())
}

/// Model text -> ready `System` and the model file's `[simulation]` settings.
pub(crate) fn compile_text_sim(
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
pub(crate) fn load_experiment(file: &str) -> Result<(System, SolverOptions), String> {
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
pub(crate) fn hose_line_text(n: usize) -> Result<String, String> {
    let path = shaker_dir().join("models/hose_line.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let key = "segments = \"1\"";
    if !text.contains(key) {
        return Err(format!("{}: no `{key}` to rewrite", path.display()));
    }
    Ok(text.replace(key, &format!("segments = \"{n}\"")))
}
