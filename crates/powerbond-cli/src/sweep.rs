//! `powerbond sweep` and `powerbond merge`: run one experiment over a grid or a Monte Carlo
//! sample of model parameters, in parallel, into one tidy table (`sweep.csv`), with plots
//! of each metric against a varied parameter; split a sweep into shards for a cluster and
//! join the shards' tables. See docs/sweeps.md.

use crate::{bad_input, plot, progress, Failure};
use anyhow::{anyhow, Context};
use powerbond::experiment::{self, Experiment, Kind, ModelSource};
use powerbond::model::ModelError;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::Distribution;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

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
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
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
}

/// The arguments of `powerbond merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shards' tables (sweep-shard-I-of-N.csv), in any order.
    #[arg(required = true)]
    pub tables: Vec<PathBuf>,
    /// The merged table to write.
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

const SPEC_HELP: &str = "expected NAME=START:STOP:COUNT (e.g. K_p=20:80:7), NAME=V1,V2,... (e.g. M_L=100,500,1000), NAME~normal(MEAN,SD), NAME~uniform(LOW,HIGH) or NAME~lognormal(MU,SIGMA), optionally followed by a unit (\"P_S=180:210:4 bar\")";

/// A Monte Carlo distribution of a parameter, in the spec's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Dist {
    Normal(f64, f64),
    Uniform(f64, f64),
    LogNormal(f64, f64),
}

/// The values of a varied parameter.
#[derive(Clone, Debug, PartialEq)]
enum Values {
    /// Grid values in the spec's unit.
    Grid(Vec<f64>),
    /// Monte Carlo draws.
    Dist(Dist),
}

/// One `--vary`.
#[derive(Clone, Debug, PartialEq)]
struct Vary {
    /// The model parameter (resolved full name).
    name: String,
    /// The unit written after the values, if any.
    unit: Option<String>,
    values: Values,
    /// The spec as written after the name, for the table's header.
    spec: String,
}

/// Parse a `--vary` spec (the name is not checked here).
fn parse_vary(s: &str) -> Result<Vary, String> {
    let bad = |why: &str| format!("--vary '{s}': {why}; {SPEC_HELP}");
    let i = s
        .find(['=', '~'])
        .ok_or_else(|| bad("no '=' or '~' after the name"))?;
    let name = s[..i].trim();
    if name.is_empty() {
        return Err(bad("no parameter name"));
    }
    let mut rest = s[i + 1..].trim();
    let mut unit = None;
    if let Some((head, tail)) = rest.rsplit_once(char::is_whitespace) {
        if tail.starts_with(|c: char| c.is_alphabetic()) {
            powerbond::units::parse_unit(tail).map_err(|e| bad(&format!("unit '{tail}': {e}")))?;
            unit = Some(tail.to_string());
            rest = head.trim();
        }
    }
    let number = |t: &str, what: &str| -> Result<f64, String> {
        let t = t.trim();
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(&format!("{what} '{t}' is not a finite number"))),
        }
    };
    let values = if s.as_bytes()[i] == b'=' {
        if rest.is_empty() {
            return Err(bad("no values"));
        }
        if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            if parts.len() != 3 {
                return Err(bad("a range has three parts START:STOP:COUNT"));
            }
            let a = number(parts[0], "the start")?;
            let b = number(parts[1], "the stop")?;
            let n: usize = parts[2]
                .trim()
                .parse()
                .ok()
                .filter(|n| *n >= 1)
                .ok_or_else(|| {
                    bad(&format!(
                        "the count '{}' is not a whole number of at least 1",
                        parts[2].trim()
                    ))
                })?;
            if n == 1 && a != b {
                return Err(bad("a range of one value needs START = STOP"));
            }
            Values::Grid(linspace(a, b, n))
        } else {
            let v = rest
                .split(',')
                .map(|t| number(t, "the value"))
                .collect::<Result<Vec<_>, _>>()?;
            Values::Grid(v)
        }
    } else {
        let open = rest
            .find('(')
            .ok_or_else(|| bad("a distribution is written DIST(A,B)"))?;
        if !rest.ends_with(')') {
            return Err(bad("a distribution is written DIST(A,B)"));
        }
        let dist = rest[..open].trim();
        let args: Vec<&str> = rest[open + 1..rest.len() - 1].split(',').collect();
        if args.len() != 2 {
            return Err(bad(&format!("{dist}(..) takes two numbers")));
        }
        let a = number(args[0], "the first argument")?;
        let b = number(args[1], "the second argument")?;
        Values::Dist(match dist {
            "normal" if b > 0.0 => Dist::Normal(a, b),
            "normal" => return Err(bad("the standard deviation must be positive")),
            "uniform" if b > a => Dist::Uniform(a, b),
            "uniform" => return Err(bad("uniform(LOW,HIGH) needs LOW < HIGH")),
            "lognormal" if b > 0.0 => Dist::LogNormal(a, b),
            "lognormal" => return Err(bad("lognormal(MU,SIGMA) needs SIGMA > 0")),
            other => {
                return Err(bad(&format!(
                    "unknown distribution '{other}' (normal, uniform, lognormal)"
                )))
            }
        })
    };
    Ok(Vary {
        name: name.to_string(),
        unit,
        values,
        spec: s[i..].trim().to_string(),
    })
}

/// `n` evenly spaced values from `a` to `b`, both included (`b` exactly).
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|k| {
            if k == n - 1 {
                b
            } else {
                a + (b - a) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Parse `I/N` into a 1-based shard and the shard count.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard '{s}': expected I/N with 1 <= I <= N, e.g. --shard 2/8");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Resolve a parameter name: exact, or the unique parameter whose last dotted part is it.
fn resolve(name: &str, names: &[String], what: &str) -> Result<String, String> {
    if names.iter().any(|n| n == name) {
        return Ok(name.to_string());
    }
    let suffix = format!(".{name}");
    let hits: Vec<&String> = names.iter().filter(|n| n.ends_with(&suffix)).collect();
    match hits.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(format!(
            "{what} '{name}': the model has no parameter '{name}' (parameters: {})",
            names.join(", ")
        )),
        many => Err(format!(
            "{what} '{name}': ambiguous, it may be {}",
            many.iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// A model source with one model text, shared by the worker threads.
struct FixedSource {
    text: String,
    name: String,
}

impl ModelSource for FixedSource {
    fn model_text(&self, _path: &str) -> Result<(String, String), ModelError> {
        Ok((self.text.clone(), self.name.clone()))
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

/// The runs of a sweep.
struct Plan {
    vary: Vec<Vary>,
    /// Grid points (outer) times samples (inner).
    grid_sizes: Vec<usize>,
    /// The Monte Carlo draws: `draws[sample][k]` for the k-th `~` parameter.
    draws: Vec<Vec<f64>>,
    samples: usize,
    total: usize,
}

impl Plan {
    fn new(vary: Vec<Vary>, samples: Option<usize>, seed: u64) -> Result<Plan, String> {
        let n_mc = vary
            .iter()
            .filter(|v| matches!(v.values, Values::Dist(_)))
            .count();
        let samples = match (samples, n_mc) {
            (Some(0), _) => return Err("--samples must be at least 1".into()),
            (Some(_), 0) => {
                return Err(
                    "--samples needs a Monte Carlo parameter, e.g. --vary 'M_L~normal(500,50)'"
                        .into(),
                )
            }
            (None, k) if k > 0 => {
                return Err("a --vary NAME~DIST(..) needs --samples N".into());
            }
            (s, _) => s.unwrap_or(1),
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let dists: Vec<Dist> = vary
            .iter()
            .filter_map(|v| match v.values {
                Values::Dist(d) => Some(d),
                Values::Grid(_) => None,
            })
            .collect();
        let mut draws = Vec::with_capacity(if n_mc > 0 { samples } else { 0 });
        if n_mc > 0 {
            for _ in 0..samples {
                let mut row = Vec::with_capacity(dists.len());
                for d in &dists {
                    let x = match *d {
                        Dist::Normal(m, s) => rand_distr::Normal::new(m, s)
                            .map_err(|e| e.to_string())?
                            .sample(&mut rng),
                        Dist::Uniform(a, b) => rand_distr::Uniform::new(a, b)
                            .map_err(|e| e.to_string())?
                            .sample(&mut rng),
                        Dist::LogNormal(m, s) => rand_distr::LogNormal::new(m, s)
                            .map_err(|e| e.to_string())?
                            .sample(&mut rng),
                    };
                    row.push(x);
                }
                draws.push(row);
            }
        }
        let grid_sizes: Vec<usize> = vary
            .iter()
            .filter_map(|v| match &v.values {
                Values::Grid(g) => Some(g.len()),
                Values::Dist(_) => None,
            })
            .collect();
        let total = grid_sizes
            .iter()
            .try_fold(samples, |acc, n| acc.checked_mul(*n))
            .filter(|t| *t <= 100_000_000)
            .ok_or("the sweep has more than 100 million runs")?;
        Ok(Plan {
            vary,
            grid_sizes,
            draws,
            samples,
            total,
        })
    }

    /// The value of each varied parameter in run `r`, in the spec's unit.
    fn values(&self, r: usize) -> Vec<f64> {
        let sample = r % self.samples;
        let mut g = r / self.samples;
        // Mixed radix, the last grid parameter fastest.
        let mut idx = vec![0; self.grid_sizes.len()];
        for k in (0..self.grid_sizes.len()).rev() {
            idx[k] = g % self.grid_sizes[k];
            g /= self.grid_sizes[k];
        }
        let (mut gk, mut mk) = (0, 0);
        self.vary
            .iter()
            .map(|v| match &v.values {
                Values::Grid(vals) => {
                    gk += 1;
                    vals[idx[gk - 1]]
                }
                Values::Dist(_) => {
                    mk += 1;
                    self.draws[sample][mk - 1]
                }
            })
            .collect()
    }
}

/// The value text handed to the model (`ModelSpec::set`).
fn value_text(v: f64, unit: &Option<String>) -> String {
    match unit {
        Some(u) => format!("{v} {u}"),
        None => format!("{v}"),
    }
}

/// The metric column names of an experiment, in the order of its acceptance bounds
/// (the names `powerbond run` prints in its summary), made unique.
fn metric_columns(ex: &Experiment) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for a in &ex.acceptance {
        let base = match (&ex.kind, &a.signal) {
            (Kind::Time, Some(s)) if !s.is_empty() => format!("{}({s})", a.metric),
            _ => a.metric.clone(),
        };
        let mut name = base.clone();
        let mut k = 2;
        while out.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        out.push(name);
    }
    out
}

/// A CSV field: quoted when it holds a comma, a quote, a space or a `#` (so that readers
/// skipping `#` comments keep it); newlines become spaces.
fn field(s: &str) -> String {
    let s = s.replace(['\n', '\r'], " ");
    if s.contains([',', '"', ' ', '#']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// Split a CSV line into fields (quotes as written by [`field`]).
fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// The SI unit of a parameter, from its dimension ("kg" for a mass; "-" when unknown).
fn si_unit(dim: Option<powerbond::units::Dimension>) -> String {
    match dim {
        Some(d) if d.is_dimensionless() => "-".into(),
        Some(d) => {
            let s = d.describe();
            match (s.rfind('('), s.ends_with(')')) {
                // "damping (kg/s = N s/m)": the first form.
                (Some(i), true) => s[i + 1..s.len() - 1]
                    .split(" = ")
                    .next()
                    .unwrap_or_default()
                    .to_string(),
                _ => s,
            }
        }
        None => "-".into(),
    }
}

/// The unit of a metric column, when the metric says it ("" when unknown).
fn metric_unit(col: &str) -> &'static str {
    let (m, sig) = match col.split_once('(') {
        Some((m, s)) => (m, s.split(')').next().unwrap_or_default()),
        None => (col, ""),
    };
    match m {
        "overshoot_percent" | "rms_error_percent" => "%",
        "settling_time_2" | "settling_time_5" | "rise_time" => "s",
        "peak_db" => "dB",
        "peak_hz" | "phase_crossing_hz" | "bandwidth_hz" => "Hz",
        "completed" => "-",
        _ => match sig {
            "x" | "r" => "m",
            "v" => "m/s",
            s if s.starts_with("p_") => "Pa",
            s if s.starts_with("q_") => "m^3/s",
            _ => "",
        },
    }
}

/// One finished run.
struct Row {
    index: usize,
    line: String,
    failed: bool,
    all_pass: bool,
}

/// Everything a worker needs for a run.
struct Ctx<'a> {
    ex: &'a Experiment,
    source: &'a FixedSource,
    base_set: &'a [(String, String)],
    plan: &'a Plan,
    n_metrics: usize,
    runs_dir: Option<PathBuf>,
    width: usize,
}

/// Run `r` and format its table row; only I/O errors are errors.
fn run_one(ctx: &Ctx<'_>, r: usize) -> anyhow::Result<Row> {
    let vals = ctx.plan.values(r);
    let mut set: Vec<(String, String)> = ctx.base_set.to_vec();
    let mut si = Vec::with_capacity(vals.len());
    for (v, x) in ctx.plan.vary.iter().zip(&vals) {
        let text = value_text(*x, &v.unit);
        si.push(
            powerbond::units::parse_quantity(&text)
                .map(|q| q.value)
                .unwrap_or(*x),
        );
        set.push((v.name.clone(), text));
    }
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        experiment::run(ctx.ex, ctx.source, &set)
    }));
    let mut line = format!("{r}");
    for v in &si {
        let _ = write!(line, ",{v}");
    }
    let mut message = String::new();
    let mut cells = vec![(String::new(), String::new()); ctx.n_metrics];
    let mut all_pass = false;
    let failed = match outcome {
        Err(_) => {
            message = "internal error: the run panicked".into();
            true
        }
        Ok(Err(e)) => {
            message = e.to_string();
            true
        }
        Ok(Ok(res)) => {
            all_pass = res.error.is_none() && res.checks.iter().all(|c| c.pass);
            let mut notes = Vec::new();
            for (k, c) in res.checks.iter().enumerate().take(ctx.n_metrics) {
                cells[k] = (
                    format!("{}", c.value),
                    if c.pass { "PASS" } else { "FAIL" }.to_string(),
                );
                if !c.note.is_empty() {
                    notes.push(format!("{}: {}", c.metric, c.note));
                }
            }
            if let Some(e) = &res.error {
                message = e.clone();
            }
            if !notes.is_empty() {
                if !message.is_empty() {
                    message.push_str("; ");
                }
                message.push_str(&notes.join("; "));
            }
            if let Some(dir) = &ctx.runs_dir {
                let path = dir.join(format!("run-{r:0w$}.csv", w = ctx.width));
                if let Some(sim) = &res.sim {
                    let mut f = std::fs::File::create(&path)
                        .with_context(|| format!("creating {}", path.display()))?;
                    sim.write_csv(&mut f)
                        .with_context(|| format!("writing {}", path.display()))?;
                } else if let Some(fr) = &res.freq {
                    std::fs::write(&path, fr.to_csv())
                        .with_context(|| format!("writing {}", path.display()))?;
                }
            }
            res.error.is_some()
        }
    };
    let _ = write!(line, ",{}", if failed { "failed" } else { "ok" });
    for (v, p) in &cells {
        let _ = write!(line, ",{v},{p}");
    }
    let _ = write!(
        line,
        ",{},{}",
        if all_pass { "PASS" } else { "FAIL" },
        field(&message)
    );
    Ok(Row {
        index: r,
        line,
        failed,
        all_pass,
    })
}

/// The column header of a sweep table.
fn columns(params: &[String], metrics: &[String]) -> String {
    let mut c = vec!["run".to_string()];
    c.extend(params.iter().cloned());
    c.push("status".into());
    for m in metrics {
        c.push(m.clone());
        c.push(format!("{m}_pass"));
    }
    c.push("all_pass".into());
    c.push("message".into());
    c.iter().map(|s| field(s)).collect::<Vec<_>>().join(",")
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
    let mut list = crate::runner::from_path(&a.experiment).map_err(bad_input)?;
    let (ex, source) = list
        .pop()
        .ok_or_else(|| bad(format!("no experiment in {}", a.experiment.display())))?;
    let (model_text, model_name) = source.model_text(&ex.model).map_err(bad_input)?;
    let src = FixedSource {
        text: model_text,
        name: model_name,
    };
    // The parameters of the model, with their dimensions (for the plots' units).
    let mut spec = powerbond::model::read_model_str(&src.name, &src.text).map_err(bad_input)?;
    for (k, v) in &ex.set {
        spec.set(k, v);
    }
    let model = powerbond::model::build(&spec).map_err(bad_input)?;
    let names: Vec<String> = model.params.iter().map(|p| p.name.clone()).collect();
    let mut base_set = Vec::new();
    for s in &a.set {
        let (k, v) = crate::parse_set(s)?;
        let k = resolve(&k, &names, "--set").map_err(bad)?;
        base_set.push((k, v));
    }
    let mut vary = Vec::new();
    for s in &a.vary {
        let mut v = parse_vary(s).map_err(bad)?;
        v.name = resolve(&v.name, &names, "--vary").map_err(bad)?;
        if vary.iter().any(|w: &Vary| w.name == v.name) {
            return Err(bad(format!(
                "--vary {}: the parameter is varied twice",
                v.name
            )));
        }
        if base_set.iter().any(|(k, _)| *k == v.name) {
            return Err(bad(format!(
                "--vary {}: the parameter is also given to --set",
                v.name
            )));
        }
        vary.push(v);
    }
    let plan = Plan::new(vary, a.samples, a.seed).map_err(bad)?;
    let shard = a
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()
        .map_err(bad)?;
    let jobs = match a.jobs {
        Some(0) => return Err(bad("--jobs must be at least 1".into())),
        Some(j) => j,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let params: Vec<String> = plan.vary.iter().map(|v| v.name.clone()).collect();
    let metrics = metric_columns(&ex);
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

    // The sweep id: a hash of what defines the runs (not of paths or of the shard).
    let exp_text = std::fs::read(&a.experiment)
        .with_context(|| format!("reading {}", a.experiment.display()))?;
    let mut key = exp_text;
    key.extend_from_slice(src.text.as_bytes());
    let _ = write!(
        SinkVec(&mut key),
        "|{}|seed={}|samples={:?}",
        env!("CARGO_PKG_VERSION"),
        a.seed,
        a.samples
    );
    for v in &plan.vary {
        let _ = write!(SinkVec(&mut key), "|{}{}", v.name, v.spec);
    }
    for (k, v) in &base_set {
        let _ = write!(SinkVec(&mut key), "|set {k}={v}");
    }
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
        ex.name,
        a.experiment.display()
    );
    let _ = writeln!(header, "# runs: {}", plan.total);
    for v in &plan.vary {
        let _ = writeln!(header, "# vary: {}{}", v.name, v.spec);
    }
    if a.samples.is_some() {
        let _ = writeln!(header, "# samples: {} seed: {}", plan.samples, a.seed);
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
    let shard_line = match shard {
        Some((i, n)) => format!("# shard: {i}/{n} (runs with index % {n} == {})\n", i - 1),
        None => "# shard: all\n".to_string(),
    };

    let indices: Vec<usize> = match shard {
        Some((i, n)) => (0..plan.total).filter(|r| r % n == i - 1).collect(),
        None => (0..plan.total).collect(),
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating the output folder {}", a.out.display()))?;
    let runs_dir = if a.trajectories {
        let d = a.out.join("runs");
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
        Some(d)
    } else {
        None
    };
    let width = format!("{}", plan.total.saturating_sub(1)).len();
    let ctx = Ctx {
        ex: &ex,
        source: &src,
        base_set: &base_set,
        plan: &plan,
        n_metrics: metrics.len(),
        runs_dir,
        width,
    };
    let plots: Vec<(String, String)> = if a.no_plots {
        Vec::new()
    } else {
        plot_requests(&a.plot, &metrics, &params, &names)?
    };
    if !a.quiet {
        eprintln!(
            "sweep {} of {}: {} runs{} on {} threads",
            id,
            ex.name,
            indices.len(),
            match shard {
                Some((i, n)) => format!(" (shard {i}/{n} of {})", plan.total),
                None => String::new(),
            },
            jobs.min(indices.len()).max(1)
        );
    }
    let start = std::time::Instant::now();
    let pb = progress::runs_bar(indices.len() as u64, a.quiet);
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<anyhow::Result<Row>>();
    let mut rows: Vec<Row> = Vec::with_capacity(indices.len());
    let mut first_err: Option<anyhow::Error> = None;
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(indices.len()).max(1) {
            let tx = tx.clone();
            let (ctx, next, indices) = (&ctx, &next, &indices);
            scope.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&r) = indices.get(k) else { break };
                let res = run_one(ctx, r);
                let stop = res.is_err();
                if tx.send(res).is_err() || stop {
                    // An I/O error: stop handing out runs.
                    next.store(usize::MAX / 2, Ordering::Relaxed);
                    break;
                }
            });
        }
        drop(tx);
        let mut failed = 0;
        for res in rx {
            match res {
                Ok(row) => {
                    failed += usize::from(row.failed);
                    rows.push(row);
                    pb.inc(1);
                    if failed > 0 {
                        pb.set_message(format!(", {failed} failed"));
                    }
                }
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
    });
    pb.finish_and_clear();
    if let Some(e) = first_err {
        return Err(e.into());
    }
    rows.sort_by_key(|r| r.index);
    let mut table = header.clone();
    table.push_str(&shard_line);
    let _ = writeln!(table, "{}", columns(&params, &metrics));
    for r in &rows {
        let _ = writeln!(table, "{}", r.line);
    }
    let file = match shard {
        Some((i, n)) => a.out.join(format!("sweep-shard-{i}-of-{n}.csv")),
        None => a.out.join("sweep.csv"),
    };
    std::fs::write(&file, &table).with_context(|| format!("writing {}", file.display()))?;
    let parsed = Table::parse(&table, &file).map_err(bad_input)?;
    let mut written = vec![file.display().to_string()];
    if shard.is_none() {
        for (m, p) in &plots {
            written.extend(draw_plot(&parsed, m, p, &a.out)?);
        }
    }
    let failed = rows.iter().filter(|r| r.failed).count();
    let passed = rows.iter().filter(|r| r.all_pass).count();
    if !a.quiet {
        let mut o = String::new();
        if rows.len() <= 40 {
            o.push_str(&parsed.text_table());
        }
        let _ = writeln!(
            o,
            "{} runs: {} ok, {failed} failed; all acceptance bounds held in {passed} ({:.2} s)",
            rows.len(),
            rows.len() - failed,
            start.elapsed().as_secs_f64()
        );
        for w in &written {
            let _ = writeln!(o, "written {w}");
        }
        print!("{o}");
    }
    if failed > 0 {
        return Err(Failure {
            code: 3,
            err: anyhow!(
                "{failed} of {} runs failed (see the status and message columns of {})",
                rows.len(),
                file.display()
            ),
        });
    }
    Ok(())
}

/// `write!` into a byte vector.
struct SinkVec<'a>(&'a mut Vec<u8>);

impl std::fmt::Write for SinkVec<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.extend_from_slice(s.as_bytes());
        Ok(())
    }
}

/// The (metric column, parameter) pairs to plot.
fn plot_requests(
    req: &[String],
    metrics: &[String],
    params: &[String],
    model_names: &[String],
) -> Result<Vec<(String, String)>, Failure> {
    if req.is_empty() {
        return Ok(match params.first() {
            Some(p) => metrics.iter().map(|m| (m.clone(), p.clone())).collect(),
            None => Vec::new(),
        });
    }
    req.iter()
        .map(|r| resolve_plot(r, metrics, params, model_names).map_err(|m| bad_input(anyhow!(m))))
        .collect()
}

/// Resolve `METRIC:PARAM` against a table's metric and parameter columns.
fn resolve_plot(
    r: &str,
    metrics: &[String],
    params: &[String],
    model_names: &[String],
) -> Result<(String, String), String> {
    let (m, p) = r.rsplit_once(':').ok_or_else(|| {
        format!("--plot '{r}': expected METRIC:PARAM, e.g. --plot overshoot_percent:K_p")
    })?;
    let (m, p) = (m.trim(), p.trim());
    let metric = if metrics.iter().any(|x| x == m) {
        m.to_string()
    } else {
        let hits: Vec<&String> = metrics
            .iter()
            .filter(|x| x.split('(').next() == Some(m))
            .collect();
        match hits.as_slice() {
            [one] => (*one).clone(),
            _ => {
                return Err(format!(
                    "--plot '{r}': '{m}' is not one metric of the table (metrics: {})",
                    metrics.join(", ")
                ))
            }
        }
    };
    let names = if model_names.is_empty() {
        params
    } else {
        model_names
    };
    let param = resolve(p, names, "--plot")?;
    if !params.contains(&param) {
        return Err(format!(
            "--plot '{r}': {param} is not varied (varied: {})",
            params.join(", ")
        ));
    }
    Ok((metric, param))
}

/// A parsed sweep table.
struct Table {
    /// The `#` lines before the columns, each with its newline.
    header: Vec<String>,
    /// The column line.
    columns_line: String,
    columns: Vec<String>,
    /// Data lines by run index (in file order).
    rows: Vec<(usize, String)>,
    id: String,
    total: usize,
}

impl Table {
    fn parse(text: &str, file: &Path) -> anyhow::Result<Table> {
        let place = file.display();
        let mut header = Vec::new();
        let mut lines = text.lines().enumerate();
        let mut columns_line = None;
        for (_, l) in lines.by_ref() {
            if l.starts_with('#') {
                header.push(format!("{l}\n"));
            } else {
                columns_line = Some(l.to_string());
                break;
            }
        }
        let columns_line =
            columns_line.ok_or_else(|| anyhow!("{place}: no column line: not a sweep table"))?;
        let columns = split_csv(&columns_line);
        if columns.first().map(String::as_str) != Some("run") {
            anyhow::bail!(
                "{place}:{}: not a sweep table (the first column is not 'run')",
                header.len() + 1
            );
        }
        let value = |key: &str| {
            header.iter().find_map(|h| {
                h.strip_prefix(&format!("# {key}: "))
                    .map(|s| s.trim().to_string())
            })
        };
        let id = value("sweep_id")
            .ok_or_else(|| anyhow!("{place}: no '# sweep_id:' line: not a sweep table"))?;
        let total: usize = value("runs")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| anyhow!("{place}: no '# runs:' line: not a sweep table"))?;
        let mut rows = Vec::new();
        for (n, l) in lines {
            if l.trim().is_empty() {
                continue;
            }
            let idx = l
                .split(',')
                .next()
                .and_then(|s| s.parse::<usize>().ok())
                .ok_or_else(|| anyhow!("{place}:{}: the run index is not a number", n + 1))?;
            if idx >= total {
                anyhow::bail!("{place}:{}: run {idx} is beyond the {total} runs", n + 1);
            }
            let fields = split_csv(l).len();
            if fields != columns.len() {
                anyhow::bail!(
                    "{place}:{}: {fields} fields, the columns are {}",
                    n + 1,
                    columns.len()
                );
            }
            rows.push((idx, l.to_string()));
        }
        Ok(Table {
            header,
            columns_line,
            columns,
            rows,
            id,
            total,
        })
    }

    /// The varied parameters: the columns between `run` and `status`.
    fn params(&self) -> Vec<String> {
        self.columns
            .iter()
            .skip(1)
            .take_while(|c| *c != "status")
            .cloned()
            .collect()
    }

    /// The metric columns.
    fn metrics(&self) -> Vec<String> {
        let n = self.params().len() + 2;
        self.columns
            .iter()
            .skip(n)
            .filter(|c| !c.ends_with("_pass") && *c != "message")
            .cloned()
            .collect()
    }

    fn header_value(&self, key: &str) -> Vec<String> {
        self.header
            .iter()
            .filter_map(|h| h.strip_prefix(&format!("# {key}: ")))
            .map(|s| s.trim().to_string())
            .collect()
    }

    /// A column as numbers (NaN where empty or not a number).
    fn column(&self, name: &str) -> Vec<f64> {
        let Some(k) = self.columns.iter().position(|c| c == name) else {
            return Vec::new();
        };
        self.rows
            .iter()
            .map(|(_, l)| {
                split_csv(l)
                    .get(k)
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(f64::NAN)
            })
            .collect()
    }

    /// The unit of a parameter from the `# units:` line.
    fn unit(&self, param: &str) -> String {
        self.header_value("units")
            .first()
            .and_then(|u| {
                u.split("; ")
                    .find_map(|kv| kv.strip_prefix(&format!("{param}=")).map(str::to_string))
            })
            .unwrap_or_else(|| "-".into())
    }

    /// The table aligned for the terminal: run, parameters, status, metrics, all_pass.
    fn text_table(&self) -> String {
        let keep: Vec<usize> = (0..self.columns.len())
            .filter(|&k| {
                let c = &self.columns[k];
                !c.ends_with("_pass") || c == "all_pass"
            })
            .filter(|&k| self.columns[k] != "message")
            .collect();
        let cells: Vec<Vec<String>> =
            std::iter::once(keep.iter().map(|&k| self.columns[k].clone()).collect())
                .chain(self.rows.iter().map(|(_, l)| {
                    let f = split_csv(l);
                    keep.iter()
                        .map(|&k| {
                            let s = f.get(k).cloned().unwrap_or_default();
                            match s.parse::<f64>() {
                                Ok(v) if k > 0 => fmt_value(v),
                                _ => s,
                            }
                        })
                        .collect()
                }))
                .collect();
        let widths: Vec<usize> = (0..keep.len())
            .map(|j| {
                cells
                    .iter()
                    .map(|r| r[j].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut s = String::new();
        for r in &cells {
            let line: Vec<String> = r
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            let _ = writeln!(s, "{}", line.join("  "));
        }
        s
    }
}

/// A number for the terminal table: 5 decimals, or 4 significant digits in exponent form
/// for very small or very large magnitudes.
fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        let s = format!("{v:.5}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// A file-name-safe form of a column name.
fn stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect::<String>()
        .trim_matches('_')
        .to_string()
}

/// Draw `metric` against `param` from a table into `dir` (PNG and SVG); returns the files.
fn draw_plot(t: &Table, metric: &str, param: &str, dir: &Path) -> anyhow::Result<Vec<String>> {
    let params = t.params();
    let x = t.column(param);
    let y = t.column(metric);
    // Monte Carlo parameters are drawn as dots; the other grid parameters make the groups.
    let mc: Vec<String> = t
        .header_value("vary")
        .iter()
        .filter_map(|v| {
            let i = v.find(['=', '~'])?;
            (v.as_bytes()[i] == b'~').then(|| v[..i].to_string())
        })
        .collect();
    let scatter = !mc.is_empty();
    let others: Vec<usize> = params
        .iter()
        .enumerate()
        .filter(|(_, p)| *p != param && !mc.contains(p))
        .map(|(k, _)| k)
        .collect();
    let other_cols: Vec<Vec<f64>> = others.iter().map(|&k| t.column(&params[k])).collect();
    let mut groups: BTreeMap<String, (usize, Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for i in 0..x.len() {
        let label: Vec<String> = others
            .iter()
            .zip(&other_cols)
            .map(|(&k, c)| {
                let u = t.unit(&params[k]);
                let u = if u == "-" {
                    String::new()
                } else {
                    format!(" {u}")
                };
                format!("{} = {}{u}", params[k], fmt_value(c[i]))
            })
            .collect();
        let n = groups.len();
        let g = groups
            .entry(label.join(", "))
            .or_insert((n, Vec::new(), Vec::new()));
        g.1.push(x[i]);
        g.2.push(y[i]);
    }
    let mut groups: Vec<(usize, plot::SweepGroup)> = groups
        .into_iter()
        .map(|(l, (n, xs, ys))| (n, (l, xs, ys)))
        .collect();
    groups.sort_by_key(|g| g.0);
    let unit = t.unit(param);
    let x_label = if unit == "-" {
        format!("{param} (-)")
    } else {
        format!("{param} ({unit})")
    };
    let mu = metric_unit(metric);
    let y_label = if mu.is_empty() {
        metric.to_string()
    } else {
        format!("{metric} ({mu})")
    };
    let exp = t
        .header_value("experiment")
        .first()
        .and_then(|e| e.split(' ').next().map(str::to_string))
        .unwrap_or_default();
    let fig = plot::sweep(
        &format!("{exp}: {metric} against {param}"),
        &x_label,
        &y_label,
        groups.into_iter().map(|g| g.1).collect(),
        scatter,
    );
    let name = format!("sweep-{}-vs-{}", stem(metric), stem(param));
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    plot::write_png(&fig, &png).with_context(|| format!("drawing {}", png.display()))?;
    plot::write_svg(&fig, &svg).with_context(|| format!("drawing {}", svg.display()))?;
    Ok(vec![png.display().to_string(), svg.display().to_string()])
}

/// `powerbond merge`.
pub fn merge(a: MergeArgs) -> Result<(), Failure> {
    let mut tables = Vec::new();
    for f in &a.tables {
        let text = std::fs::read_to_string(f)
            .with_context(|| format!("reading {}", f.display()))
            .map_err(bad_input)?;
        tables.push(Table::parse(&text, f).map_err(bad_input)?);
    }
    let first = &tables[0];
    for (t, f) in tables.iter().zip(&a.tables).skip(1) {
        if t.id != first.id {
            return Err(bad_input(anyhow!(
                "{}: sweep {} is not sweep {} of {} (different experiment, model, --vary, --set, --samples or --seed)",
                f.display(),
                t.id,
                first.id,
                a.tables[0].display()
            )));
        }
        if t.columns_line != first.columns_line {
            return Err(bad_input(anyhow!(
                "{}: the columns differ from those of {}",
                f.display(),
                a.tables[0].display()
            )));
        }
    }
    let mut rows: BTreeMap<usize, (String, usize)> = BTreeMap::new();
    let mut duplicates = Vec::new();
    for (k, t) in tables.iter().enumerate() {
        for (idx, line) in &t.rows {
            match rows.get(idx) {
                Some((l, from)) if l != line => {
                    return Err(bad_input(anyhow!(
                        "run {idx} differs between {} and {}",
                        a.tables[*from].display(),
                        a.tables[k].display()
                    )))
                }
                Some(_) => duplicates.push(*idx),
                None => {
                    rows.insert(*idx, (line.clone(), k));
                }
            }
        }
    }
    if !duplicates.is_empty() && !a.quiet {
        eprintln!(
            "warning: runs given twice (identical, kept once): {}",
            ranges(&duplicates)
        );
    }
    let missing: Vec<usize> = (0..first.total).filter(|r| !rows.contains_key(r)).collect();
    if !missing.is_empty() {
        let msg = format!(
            "runs missing: {} of {} ({}); is a shard left out?",
            missing.len(),
            first.total,
            ranges(&missing)
        );
        if !a.allow_missing {
            return Err(bad_input(anyhow!(
                "{msg} (--allow-missing writes the table anyway)"
            )));
        }
        eprintln!("warning: {msg}");
    }
    let mut out = String::new();
    for h in &first.header {
        if h.starts_with("# shard: ") {
            if missing.is_empty() {
                out.push_str("# shard: all\n");
            } else {
                let _ = writeln!(
                    out,
                    "# shard: partial ({} of {} runs)",
                    rows.len(),
                    first.total
                );
            }
        } else {
            out.push_str(h);
        }
    }
    let _ = writeln!(out, "{}", first.columns_line);
    for (line, _) in rows.values() {
        let _ = writeln!(out, "{line}");
    }
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&a.out, &out).with_context(|| format!("writing {}", a.out.display()))?;
    let merged = Table::parse(&out, &a.out).map_err(bad_input)?;
    let mut written = vec![a.out.display().to_string()];
    let dir = a
        .out
        .parent()
        .map(Path::to_path_buf)
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."));
    for r in &a.plot {
        let (m, p) = resolve_plot(r, &merged.metrics(), &merged.params(), &[])
            .map_err(|m| bad_input(anyhow!(m)))?;
        written.extend(draw_plot(&merged, &m, &p, &dir)?);
    }
    if !a.quiet {
        println!(
            "merged {} tables: {} of {} runs of sweep {}",
            tables.len(),
            rows.len(),
            first.total,
            first.id
        );
        for w in written {
            println!("written {w}");
        }
    }
    Ok(())
}

/// Indices as ranges: `0-3, 7, 9-10`.
fn ranges(v: &[usize]) -> String {
    let mut v = v.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            format!("{}", v[i])
        } else {
            format!("{}-{}", v[i], v[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_specs() {
        let v = parse_vary("K_p=20:80:7").unwrap();
        assert_eq!(v.name, "K_p");
        assert_eq!(
            v.values,
            Values::Grid(vec![20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0])
        );
        let v = parse_vary("P_S = 180, 210 bar").unwrap();
        assert_eq!(v.unit.as_deref(), Some("bar"));
        assert_eq!(v.values, Values::Grid(vec![180.0, 210.0]));
        let v = parse_vary("M_L~normal(500, 50) kg").unwrap();
        assert_eq!(v.values, Values::Dist(Dist::Normal(500.0, 50.0)));
        for bad in [
            "K_p",
            "=1,2",
            "K_p=20:80",
            "K_p=20:80:0",
            "K_p=a,b",
            "K_p~gauss(1,2)",
            "K_p~normal(1,-2)",
            "K_p~uniform(2,1)",
            "K_p=1:2:3 furlongs_per_fortnight",
        ] {
            assert!(parse_vary(bad).is_err(), "{bad} should be rejected");
        }
    }

    #[test]
    fn plan_order_and_draws() {
        let vary = vec![
            parse_vary("a=1,2").unwrap(),
            parse_vary("b=10,20,30").unwrap(),
        ];
        let p = Plan::new(vary, None, 0).unwrap();
        assert_eq!(p.total, 6);
        assert_eq!(p.values(0), vec![1.0, 10.0]);
        assert_eq!(p.values(2), vec![1.0, 30.0]);
        assert_eq!(p.values(3), vec![2.0, 10.0]);
        let vary = vec![
            parse_vary("a=1,2").unwrap(),
            parse_vary("m~uniform(5,6)").unwrap(),
        ];
        let p = Plan::new(vary.clone(), Some(3), 7).unwrap();
        assert_eq!(p.total, 6);
        // The same samples at each grid point.
        assert_eq!(p.values(1)[1], p.values(4)[1]);
        assert!((5.0..6.0).contains(&p.values(2)[1]));
        let q = Plan::new(vary, Some(3), 8).unwrap();
        assert_ne!(p.values(0)[1], q.values(0)[1]);
    }

    #[test]
    fn csv_fields_round_trip() {
        let line = [field("1"), field("a, \"b\""), field("c")].join(",");
        assert_eq!(split_csv(&line), vec!["1", "a, \"b\"", "c"]);
        assert_eq!(ranges(&[5, 0, 1, 2, 7, 8]), "0-2, 5, 7-8");
    }
}
