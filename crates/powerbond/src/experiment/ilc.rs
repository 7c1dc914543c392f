//! `kind = "ilc"`: drive iteration on one test profile (docs/control.md).
//!
//! ```toml
//! [ilc]
//! iterations = 8       # learning updates (runs = iterations + 1)
//! gain = 1.0           # learning gain
//! filter_hz = 40.0     # corner of the zero-phase filter (Hz)
//! f_max = 60.0         # highest harmonic of the correction (Hz; default 1.5 filter_hz)
//! drive = "r_corr"     # an expression signal of the model, replaced by the correction
//! unit = "m"           # the drive's unit (the correction's coefficients carry it)
//! reference = "r"      # desired response (output)
//! response = "x"
//! at = "steady"        # operating point of the linearisation (as in [frequency])
//! hold = ["ctl.integral.x"]
//! settle = 1.0
//! t_from = 0.0         # window of the RMS figures (s); default the whole run
//! variants = [{ name = "M_L +20 %", set = { k_M = "1.2" } }]
//! ```
//!
//! The closed loop `T(f)` from `drive` to `response` is linearised once about the
//! operating point of the nominal model; every run after the first adds the update of
//! [`crate::control::ilc::update`] to the correction, a Fourier series over the run
//! length whose coefficients are model parameters `ilc_a<k>`, `ilc_b<k>` (the drive's unit). A variant
//! repeats the iterations on its perturbed plant with the nominal `T`.

use super::band::{prepare, read_variants, Variant};
use super::read::{err, num, positive, strings, table, text, unknown, SV};
use super::tables::{check, ResultTable};
use super::{Experiment, ExperimentResult};
use crate::analysis;
use crate::control::ilc::{fourier, update, Cx};
use crate::model::{ErrorKind, ModelError, SourceMap};

/// The `[ilc]` section.
#[derive(Clone, Debug, PartialEq)]
pub struct IlcSpec {
    /// Learning updates.
    pub iterations: usize,
    /// Learning gain.
    pub gain: f64,
    /// Zero-phase filter corner (Hz).
    pub filter_hz: f64,
    /// Highest harmonic of the correction (Hz).
    pub f_max: Option<f64>,
    /// The expression signal replaced by the correction.
    pub drive: String,
    /// The drive's unit (SI text, e.g. `m`, `V`).
    pub unit: String,
    /// Desired response.
    pub reference: String,
    /// Response.
    pub response: String,
    /// Operating point of the linearisation.
    pub at: analysis::OperatingPoint,
    /// States held in the steady-state search.
    pub hold: Vec<String>,
    /// Simulated settling before the steady-state search (s).
    pub settle: Option<f64>,
    /// Window start of the figures (s).
    pub t_from: Option<f64>,
    /// Window end of the figures (s).
    pub t_to: Option<f64>,
    /// Robustness variants.
    pub variants: Vec<Variant>,
}

/// Read `[ilc]`.
pub(super) fn read(map: &SourceMap, v: &SV<'_>) -> Result<IlcSpec, ModelError> {
    let mut s = IlcSpec {
        iterations: 8,
        gain: 1.0,
        filter_hz: 40.0,
        f_max: None,
        drive: String::new(),
        unit: "m".into(),
        reference: "r".into(),
        response: "x".into(),
        at: analysis::OperatingPoint::Initial,
        hold: Vec::new(),
        settle: None,
        t_from: None,
        t_to: None,
        variants: Vec::new(),
    };
    for (k, x) in table(map, v, "[ilc]")?.iter() {
        let w = format!("[ilc] {}", k.get_ref());
        match k.get_ref().as_ref() {
            "iterations" => {
                let n = num(map, x, &w)?;
                if !(n >= 0.0 && n.fract() == 0.0 && n <= 100.0) {
                    return Err(err(map, x.span().start, ErrorKind::NonPhysical, format!("{w} must be a whole number from 0 to 100 (got {n})")));
                }
                s.iterations = n as usize;
            }
            "gain" => s.gain = positive(map, x, &w)?,
            "filter_hz" => s.filter_hz = positive(map, x, &w)?,
            "f_max" => s.f_max = Some(positive(map, x, &w)?),
            "drive" => s.drive = text(map, x, &w)?,
            "unit" => {
                s.unit = text(map, x, &w)?;
                crate::units::parse_quantity(&format!("1 {}", s.unit)).map_err(|e| err(map, x.span().start, ErrorKind::Unit, format!("{w}: {e}")))?;
            }
            "reference" => s.reference = text(map, x, &w)?,
            "response" => s.response = text(map, x, &w)?,
            "at" => {
                let t = text(map, x, &w)?;
                s.at = analysis::parse_operating_point(&t).map_err(|e| err(map, x.span().start, ErrorKind::Type, format!("{w}: {e}")))?;
            }
            "hold" => s.hold = strings(map, x, &w)?,
            "settle" => s.settle = Some(positive(map, x, &w)?),
            "t_from" => s.t_from = Some(num(map, x, &w)?),
            "t_to" => s.t_to = Some(num(map, x, &w)?),
            "variants" => s.variants = read_variants(map, x, &w)?,
            other => {
                return Err(unknown(
                    map,
                    k.span().start,
                    other,
                    "[ilc]",
                    "iterations, gain, filter_hz, f_max, drive, unit, reference, response, at, hold, settle, t_from, t_to, variants",
                ))
            }
        }
    }
    if s.drive.is_empty() {
        return Err(err(map, v.span().start, ErrorKind::Missing, "[ilc] needs drive (the name of an expression signal of the model that the correction replaces)"));
    }
    Ok(s)
}

/// The figures of one run: RMS error (m), RMS error in % of the reference's RMS about its
/// mean, largest error (m), and the error samples.
struct RunFigures {
    rms: f64,
    percent: f64,
    max: f64,
    error: Vec<f64>,
}

fn figures(s: &IlcSpec, sim: &crate::sim::SimResult) -> Result<RunFigures, String> {
    let r = sim.column(&s.reference).ok_or_else(|| {
        format!(
            "no output '{}' (outputs: {})",
            s.reference,
            sim.names.join(", ")
        )
    })?;
    let y = sim
        .column(&s.response)
        .ok_or_else(|| format!("no output '{}'", s.response))?;
    let (lo, hi) = (
        s.t_from.unwrap_or(f64::NEG_INFINITY),
        s.t_to.unwrap_or(f64::INFINITY),
    );
    let error: Vec<f64> = r.iter().zip(&y).map(|(a, b)| a - b).collect();
    let idx: Vec<usize> = (0..sim.t.len())
        .filter(|&i| sim.t[i] >= lo && sim.t[i] <= hi)
        .collect();
    if idx.is_empty() {
        return Err("no samples in the window".into());
    }
    let n = idx.len() as f64;
    let mean_r = idx.iter().map(|&i| r[i]).sum::<f64>() / n;
    let rms_r = (idx.iter().map(|&i| (r[i] - mean_r).powi(2)).sum::<f64>() / n).sqrt();
    let rms = (idx.iter().map(|&i| error[i].powi(2)).sum::<f64>() / n).sqrt();
    let max = idx.iter().map(|&i| error[i].abs()).fold(0.0, f64::max);
    Ok(RunFigures {
        rms,
        percent: 100.0 * rms / rms_r,
        max,
        error,
    })
}

/// The correction series as an expression of the coefficient parameters.
fn series_expr(n_bins: usize, period: f64) -> String {
    let mut terms = vec!["ilc_a0".to_string()];
    for k in 1..=n_bins {
        let w = 2.0 * std::f64::consts::PI * k as f64 / period;
        terms.push(format!(
            "ilc_a{k} * cos({w:e}[1/s] * t) + ilc_b{k} * sin({w:e}[1/s] * t)"
        ));
    }
    terms.join(" + ")
}

/// The iterations on one plant: per-run figures, the last run, and why it stopped early.
#[allow(clippy::type_complexity)]
fn iterate(
    ex: &Experiment,
    s: &IlcSpec,
    source: &dyn super::ModelSource,
    set: &[(String, String)],
    t_k: Option<&[Cx]>,
    cancel: Option<&std::sync::Arc<std::sync::atomic::AtomicBool>>,
) -> Result<
    (
        Vec<RunFigures>,
        Option<crate::sim::SimResult>,
        Vec<Cx>,
        Option<String>,
    ),
    ModelError,
> {
    // The record: one period of the correction.
    let probe = prepare(ex, source, set, &[], &[], Vec::new())?;
    let (t0, period) = (probe.opts.t0, probe.opts.t_end - probe.opts.t0);
    let f_max = s.f_max.unwrap_or(1.5 * s.filter_hz);
    let n_bins = ((f_max * period).floor() as usize).max(1);
    if n_bins > 4000 {
        return Err(ModelError::new(ErrorKind::NonPhysical, super::file_loc(&ex.file), format!("[ilc]: {n_bins} harmonics up to {f_max} Hz over {period} s; at most 4000 (lower f_max or the run length)")));
    }
    let zero = format!("0 {}", s.unit);
    let mut extra = vec![("ilc_a0".to_string(), zero.clone())];
    for k in 1..=n_bins {
        extra.push((format!("ilc_a{k}"), zero.clone()));
        extra.push((format!("ilc_b{k}"), zero.clone()));
    }
    let drive = vec![(s.drive.clone(), series_expr(n_bins, period))];
    let mut p = prepare(ex, source, set, &extra, &drive, Vec::new())?;
    // an interruption stops the iteration at its run (that run is returned as the last)
    p.opts.cancel = cancel.cloned();
    // The closed loop's response at the bins, from the linearised nominal model.
    let owned;
    let t_k = match t_k {
        Some(t) => t,
        None => {
            let lin = prepare(
                ex,
                source,
                set,
                &[],
                &[(s.drive.clone(), zero.clone())],
                vec![s.drive.clone()],
            )?;
            let req = analysis::OperatingPointRequest {
                at: s.at.clone(),
                hold: s.hold.clone(),
                settle: s.settle,
            };
            let here = super::file_loc(&ex.file);
            let op = analysis::find_operating_point(&lin.sys, &req, &lin.opts).map_err(|e| {
                ModelError::new(
                    ErrorKind::NonPhysical,
                    here.clone(),
                    format!("[ilc] operating point: {e}"),
                )
            })?;
            let lm = analysis::linearize(&lin.sys, op.t, &op.x, &[s.response.as_str()]).map_err(
                |e| {
                    ModelError::new(
                        ErrorKind::NonPhysical,
                        here.clone(),
                        format!("[ilc] linearisation: {e}"),
                    )
                },
            )?;
            let mut v = Vec::with_capacity(n_bins + 1);
            for k in 0..=n_bins {
                let f = (k as f64 / period).max(1e-4);
                let h = analysis::response_at(&lm, &s.drive, &s.response, f).map_err(|e| {
                    ModelError::new(
                        ErrorKind::NonPhysical,
                        here.clone(),
                        format!("[ilc] closed-loop response at {f} Hz: {e}"),
                    )
                })?;
                v.push((h.re, h.im));
            }
            owned = v;
            &owned
        }
    };
    let mut c: Vec<Cx> = vec![(0.0, 0.0); n_bins + 1];
    let mut runs = Vec::new();
    let mut last = None;
    for it in 0..=s.iterations {
        let sim = crate::sim::simulate(&p.sys, &p.opts);
        if let Some(e) = &sim.error {
            let msg = format!("iteration {it}: {e}");
            return Ok((runs, Some(sim), t_k.to_vec(), Some(msg)));
        }
        let fig = figures(s, &sim).map_err(|e| {
            ModelError::new(
                ErrorKind::UnknownName,
                super::file_loc(&ex.file),
                format!("[ilc]: {e}"),
            )
        })?;
        if it < s.iterations {
            let e = fourier(&sim.t, &fig.error, t0, period, n_bins);
            update(&mut c, &e, t_k, period, s.gain, s.filter_hz);
            let mut set_all = || -> Result<(), String> {
                p.sys
                    .set_param("ilc_a0", c[0].0)
                    .map_err(|e| e.to_string())?;
                for (k, &(re, im)) in c.iter().enumerate().skip(1) {
                    p.sys
                        .set_param(&format!("ilc_a{k}"), re)
                        .map_err(|e| e.to_string())?;
                    p.sys
                        .set_param(&format!("ilc_b{k}"), -im)
                        .map_err(|e| e.to_string())?;
                }
                Ok(())
            };
            set_all().map_err(|e| {
                ModelError::new(ErrorKind::UnknownName, super::file_loc(&ex.file), e)
            })?;
        }
        runs.push(fig);
        last = Some(sim);
    }
    Ok((runs, last, t_k.to_vec(), None))
}

/// Run a drive-iteration experiment.
pub(super) fn run(
    ex: &Experiment,
    s: &IlcSpec,
    source: &dyn super::ModelSource,
    extra_set: &[(String, String)],
    cancel: Option<&std::sync::Arc<std::sync::atomic::AtomicBool>>,
) -> Result<ExperimentResult, ModelError> {
    let start = std::time::Instant::now();
    let mut set: Vec<(String, String)> = ex.set.clone();
    set.extend(extra_set.iter().cloned());
    let (runs, last, t_k, mut error) = iterate(ex, s, source, &set, None, cancel)?;
    let mut var_runs = Vec::new();
    for v in &s.variants {
        let mut vs = set.clone();
        vs.extend(v.set.iter().cloned());
        let (r, _, _, e) = iterate(ex, s, source, &vs, Some(&t_k), cancel)?;
        if let Some(e) = e {
            error = Some(match error {
                Some(x) => format!("{x}; {}: {e}", v.name),
                None => format!("{}: {e}", v.name),
            });
        }
        var_runs.push(r);
    }
    // Per-iteration table.
    let mut names: Vec<String> = ["iteration", "rms_error", "rms_error_percent", "max_error"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    let mut units: Vec<String> = ["1", "m", "%", "m"].iter().map(|x| x.to_string()).collect();
    for v in &s.variants {
        names.push(format!("rms_error_percent {}", v.name));
        units.push("%".into());
    }
    let rows: Vec<Vec<f64>> = (0..=s.iterations)
        .map(|i| {
            let mut row = match runs.get(i) {
                Some(f) => vec![i as f64, f.rms, f.percent, f.max],
                None => vec![i as f64, f64::NAN, f64::NAN, f64::NAN],
            };
            for vr in &var_runs {
                row.push(vr.get(i).map_or(f64::NAN, |f| f.percent));
            }
            row
        })
        .collect();
    let mut conv_panel = vec![2];
    conv_panel.extend(4..4 + s.variants.len());
    let iterations = ResultTable {
        suffix: "iterations".into(),
        title: format!("{}: convergence of the drive iteration", ex.name),
        names,
        units,
        rows,
        x: 0,
        log_x: false,
        panels: vec![conv_panel],
    };
    // The error of every run against time.
    let mut tables = vec![iterations.clone()];
    if let Some(sim) = &last {
        let mut names = vec!["time".to_string()];
        let mut units = vec!["s".to_string()];
        for i in 0..runs.len() {
            names.push(format!("e_{i}"));
            units.push("m".into());
        }
        let rows = (0..sim.t.len())
            .map(|k| {
                let mut row = vec![sim.t[k]];
                row.extend(
                    runs.iter()
                        .map(|f| f.error.get(k).copied().unwrap_or(f64::NAN)),
                );
                row
            })
            .collect();
        tables.push(ResultTable {
            suffix: "errors".into(),
            title: format!("{}: tracking error per iteration", ex.name),
            names,
            units,
            rows,
            x: 0,
            log_x: false,
            panels: vec![(1..=runs.len()).collect()],
        });
    }
    // Checks: the ILC figures from the table, the standard time metrics on the last run.
    let mut checks = Vec::new();
    let standard: Vec<super::Acceptance> = ex
        .acceptance
        .iter()
        .filter(|a| !is_ilc_metric(&a.metric))
        .cloned()
        .collect();
    for a in ex.acceptance.iter().filter(|a| is_ilc_metric(&a.metric)) {
        let last_of = |col: usize| -> Result<f64, String> {
            iterations
                .rows
                .last()
                .map(|r| r[col])
                .filter(|v| v.is_finite())
                .ok_or_else(|| "the iterations did not complete".to_string())
        };
        let v = match a.metric.as_str() {
            "ilc_rms_error_percent" => last_of(2),
            "ilc_first_rms_error_percent" => iterations
                .rows
                .first()
                .map(|r| r[2])
                .filter(|v| v.is_finite())
                .ok_or_else(|| "the first run did not complete".to_string()),
            _ => {
                if s.variants.is_empty() {
                    Err("robust_error_ratio needs [ilc] variants".into())
                } else {
                    let nominal = last_of(2);
                    (0..s.variants.len()).try_fold(f64::NEG_INFINITY, |m, k| {
                        Ok::<f64, String>(m.max(last_of(4 + k)? / nominal.clone()?))
                    })
                }
            }
        };
        checks.push(check(ex, a, a.metric.clone(), v));
    }
    let mut sim_out = None;
    if let Some(sim) = last {
        let std_ex = Experiment {
            acceptance: standard,
            ..ex.clone()
        };
        checks.extend(super::checks::check_time(&std_ex, &sim, error.is_none()));
        sim_out = Some(keep_columns(ex, sim)?);
    }
    Ok(ExperimentResult {
        verify: None,
        experiment: ex.clone(),
        sim: sim_out,
        freq: None,
        checks,
        error,
        seconds: start.elapsed().as_secs_f64(),
        tables,
    })
}

fn is_ilc_metric(m: &str) -> bool {
    matches!(
        m,
        "ilc_rms_error_percent" | "ilc_first_rms_error_percent" | "robust_error_ratio"
    )
}

/// The run with only the experiment's `[outputs] columns` (all when none are listed).
fn keep_columns(
    ex: &Experiment,
    mut sim: crate::sim::SimResult,
) -> Result<crate::sim::SimResult, ModelError> {
    if ex.columns.is_empty() {
        return Ok(sim);
    }
    let mut idx = Vec::new();
    for c in &ex.columns {
        let k = sim.names.iter().position(|n| n == c).ok_or_else(|| {
            ModelError::new(
                ErrorKind::UnknownName,
                super::file_loc(&ex.file),
                format!(
                    "column '{c}' is not an output of the model (outputs: {})",
                    sim.names.join(", ")
                ),
            )
        })?;
        idx.push(k);
    }
    sim.units = idx.iter().map(|&k| sim.units[k].clone()).collect();
    sim.rows = sim
        .rows
        .iter()
        .map(|r| idx.iter().map(|&k| r[k]).collect())
        .collect();
    sim.names = ex.columns.clone();
    Ok(sim)
}
