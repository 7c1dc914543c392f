//! `kind = "band"`: closed-loop sine tests across a frequency band (docs/control.md).
//!
//! ```toml
//! [band]
//! frequencies = [0.5, 1, 2, 5, 10, 20, 30, 40]   # Hz
//! amplitude = "r_amp"          # the model parameter set to the test amplitude (m)
//! frequency = "f_ref"          # the model parameter set to the test frequency (Hz)
//! reference = "r"              # outputs compared
//! response = "x"
//! v_max = "valve.Q_N * sqrt((P_S - P_T) / valve.dP_N) / cyl.A_A"   # m/s, a model expression
//! stroke_amplitude = "0.1 m"   # or an expression of the model's parameters
//! margin = 0.5                 # fraction of v_max a test uses
//! max_amplitude = "20 mm"      # optional cap
//! settle = 0.5                 # s of transient before the measured window (at least 2 periods)
//! periods = 4                  # whole periods measured
//! variants = [{ name = "M_L +20 %", set = { k_M = "1.2" } }]   # robustness runs
//! ```
//!
//! The amplitude at `f` is `min(stroke_amplitude, margin v_max / (2 pi f), max_amplitude)`
//! ([`crate::control::band::BandLimits`]). Each run's amplitude ratio and phase come from a
//! least-squares sine fit over whole periods after the transient, its RMS error from the
//! same window ([`crate::control::band::measure`]).

use super::read::{err, num, positive, table, text, unknown, SV};
use super::tables::ResultTable;
use super::{Experiment, ExperimentResult, SimOverrides};
use crate::control::band::{measure, BandLimits, BandPoint};
use crate::model::{ErrorKind, ModelError, SourceMap};
use crate::spec::{ParamSpec, Spanned, Value};
use toml::de::DeValue;

/// A robustness variant: parameter overrides of the plant, the controller left as designed.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Name, for the table and the summary.
    pub name: String,
    /// Overrides (parameter, value) applied after the experiment's own.
    pub set: Vec<(String, String)>,
}

/// The `[band]` section.
#[derive(Clone, Debug, PartialEq)]
pub struct BandSpec {
    /// Test frequencies (Hz).
    pub frequencies: Vec<f64>,
    /// The model parameter that sets the amplitude (m).
    pub amplitude: String,
    /// The model parameter that sets the frequency (Hz).
    pub frequency: String,
    /// Reference output.
    pub reference: String,
    /// Response output.
    pub response: String,
    /// Largest piston velocity (m/s): a model expression.
    pub v_max: String,
    /// Largest amplitude within the stroke (m): a model expression.
    pub stroke_amplitude: String,
    /// Fraction of `v_max` used.
    pub margin: f64,
    /// Upper bound on the amplitude (m).
    pub max_amplitude: Option<f64>,
    /// Shortest transient before the window (s).
    pub settle: f64,
    /// Periods measured.
    pub periods: usize,
    /// Robustness variants.
    pub variants: Vec<Variant>,
}

/// Read `[band]`.
pub(super) fn read(map: &SourceMap, v: &SV<'_>) -> Result<BandSpec, ModelError> {
    let mut b = BandSpec {
        frequencies: Vec::new(),
        amplitude: "r_amp".into(),
        frequency: "f_ref".into(),
        reference: "r".into(),
        response: "x".into(),
        v_max: String::new(),
        stroke_amplitude: String::new(),
        margin: 0.5,
        max_amplitude: None,
        settle: 0.5,
        periods: 4,
        variants: Vec::new(),
    };
    for (k, x) in table(map, v, "[band]")?.iter() {
        let w = format!("[band] {}", k.get_ref());
        match k.get_ref().as_ref() {
            "frequencies" => {
                let DeValue::Array(a) = x.get_ref() else {
                    return Err(err(map, x.span().start, ErrorKind::Type, format!("{w} must be a list of frequencies (Hz)")));
                };
                for f in a {
                    b.frequencies.push(positive(map, f, &w)?);
                }
            }
            "amplitude" => b.amplitude = text(map, x, &w)?,
            "frequency" => b.frequency = text(map, x, &w)?,
            "reference" => b.reference = text(map, x, &w)?,
            "response" => b.response = text(map, x, &w)?,
            "v_max" => b.v_max = text(map, x, &w)?,
            "stroke_amplitude" => b.stroke_amplitude = text(map, x, &w)?,
            "margin" => {
                b.margin = positive(map, x, &w)?;
                if b.margin > 1.0 {
                    return Err(err(map, x.span().start, ErrorKind::NonPhysical, format!("{w} is {}; it must be in (0, 1]", b.margin)));
                }
            }
            "max_amplitude" => b.max_amplitude = Some(positive(map, x, &w)?),
            "settle" => b.settle = num(map, x, &w)?.max(0.0),
            "periods" => {
                let p = positive(map, x, &w)?;
                if p.fract() != 0.0 || p > 1000.0 {
                    return Err(err(map, x.span().start, ErrorKind::NonPhysical, format!("{w} must be a whole number of periods from 1 to 1000 (got {p})")));
                }
                b.periods = p as usize;
            }
            "variants" => b.variants = read_variants(map, x, &w)?,
            other => {
                return Err(unknown(
                    map,
                    k.span().start,
                    other,
                    "[band]",
                    "frequencies, amplitude, frequency, reference, response, v_max, stroke_amplitude, margin, max_amplitude, settle, periods, variants",
                ))
            }
        }
    }
    if b.frequencies.is_empty() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            "[band] needs frequencies (a list in Hz)",
        ));
    }
    for (key, val) in [
        ("v_max", &b.v_max),
        ("stroke_amplitude", &b.stroke_amplitude),
    ] {
        if val.is_empty() {
            return Err(err(
                map,
                v.span().start,
                ErrorKind::Missing,
                format!(
                    "[band] needs {key} (a quantity or an expression of the model's parameters)"
                ),
            ));
        }
    }
    Ok(b)
}

/// `variants = [{ name = "...", set = { k = "v" } }, ...]` (band and ilc).
pub(super) fn read_variants(
    map: &SourceMap,
    x: &SV<'_>,
    w: &str,
) -> Result<Vec<Variant>, ModelError> {
    let DeValue::Array(a) = x.get_ref() else {
        return Err(err(
            map,
            x.span().start,
            ErrorKind::Type,
            format!("{w} must be a list of {{ name = \"...\", set = {{ ... }} }}"),
        ));
    };
    let mut out = Vec::new();
    for item in a {
        let t = table(map, item, w)?;
        let mut var = Variant {
            name: String::new(),
            set: Vec::new(),
        };
        for (k, y) in t.iter() {
            match k.get_ref().as_ref() {
                "name" => var.name = text(map, y, w)?,
                "set" => {
                    for (kk, vv) in table(map, y, w)?.iter() {
                        var.set.push((kk.get_ref().to_string(), text(map, vv, w)?));
                    }
                }
                other => return Err(unknown(map, k.span().start, other, w, "name, set")),
            }
        }
        if var.name.is_empty() || var.set.is_empty() {
            return Err(err(
                map,
                item.span().start,
                ErrorKind::Missing,
                format!("{w}: a variant needs a name and a set table"),
            ));
        }
        out.push(var);
    }
    Ok(out)
}

/// A model read, overridden, built and compiled, with its solver options.
pub(super) struct Prepared {
    pub(super) model: crate::graph::Model,
    pub(super) sys: crate::compile::System,
    pub(super) opts: crate::solve::SolverOptions,
}

/// Read the experiment's model, apply `set`, add `extra` parameters (name, expression),
/// change signal expressions (`signals`: name, expression), build and compile it.
pub(super) fn prepare(
    ex: &Experiment,
    source: &dyn super::ModelSource,
    set: &[(String, String)],
    extra: &[(String, String)],
    signals: &[(String, String)],
    inputs: Vec<String>,
) -> Result<Prepared, ModelError> {
    let (text, name) = source.model_text(&ex.model)?;
    let mut spec = crate::model::read_model_str(&name, &text)?;
    for (n, e) in extra {
        spec.params.push(ParamSpec {
            name: n.clone(),
            value: Spanned {
                value: Value::Text(e.clone()),
                loc: super::file_loc(&ex.file),
            },
            description: String::new(),
            loc: super::file_loc(&ex.file),
            component: None,
        });
    }
    for (n, e) in signals {
        let b = spec.blocks.iter_mut().find(|b| &b.name == n).ok_or_else(|| {
            ModelError::new(ErrorKind::UnknownName, super::file_loc(&ex.file), format!("the model has no signal '{n}' (the drive needs an expression signal of that name)"))
        })?;
        if b.type_name != "expression" {
            return Err(ModelError::new(
                ErrorKind::Type,
                b.loc.clone(),
                format!(
                    "signal '{n}' must be an expression (it is a {})",
                    b.type_name
                ),
            ));
        }
        for f in b.fields.iter_mut().filter(|f| f.key == "expr") {
            f.value.value = Value::Text(e.clone());
        }
    }
    for (k, v) in set {
        spec.set(k, v);
    }
    let model = crate::model::build(&spec)?;
    let sys = crate::compile::compile(
        &model,
        &crate::compile::CompileOptions {
            inputs,
            ..Default::default()
        },
    )
    .map_err(|e| {
        ModelError::new(
            ErrorKind::Expression,
            crate::compile::compile_error_place(&model, &e),
            e.to_string(),
        )
    })?;
    let method = match &ex.solver {
        Some(s) => Some(s.parse::<crate::solve::Method>().map_err(|e| {
            ModelError::new(
                ErrorKind::UnknownName,
                super::file_loc(&ex.file),
                e.to_string(),
            )
        })?),
        None => None,
    };
    let overrides = SimOverrides {
        method,
        rtol: ex.rtol,
        atol: ex.atol.clone(),
        t_end: ex.t_end,
        dt_out: ex.dt_out,
        ..SimOverrides::default()
    };
    let opts = super::solver_options(&model, &sys, &overrides)
        .map_err(|e| ModelError::new(ErrorKind::NonPhysical, super::file_loc(&ex.file), e.0))?;
    Ok(Prepared { model, sys, opts })
}

/// The value of a model parameter after the build.
pub(super) fn param(p: &Prepared, name: &str) -> Option<f64> {
    p.model
        .params
        .iter()
        .find(|q| q.name == name)
        .map(|q| q.value)
}

/// The flag that stops a run from outside ([`super::RunControl::cancel`]).
type Cancel = std::sync::Arc<std::sync::atomic::AtomicBool>;

/// One sweep over the band with the given overrides: the points (an error per failed run)
/// and, when `cancel` stopped it, the interrupted run (the frequencies after it are not
/// run: an error each).
#[allow(clippy::type_complexity)]
fn sweep(
    ex: &Experiment,
    b: &BandSpec,
    source: &dyn super::ModelSource,
    set: &[(String, String)],
    limits: Option<BandLimits>,
    cancel: Option<&Cancel>,
) -> Result<
    (
        BandLimits,
        Vec<Result<BandPoint, String>>,
        Option<crate::sim::SimResult>,
    ),
    ModelError,
> {
    let extra = [
        ("band_v_max".to_string(), b.v_max.clone()),
        (
            "band_stroke_amplitude".to_string(),
            b.stroke_amplitude.clone(),
        ),
    ];
    let mut p = prepare(ex, source, set, &extra, &[], Vec::new())?;
    let limits = match limits {
        Some(l) => l,
        None => {
            let v_max = param(&p, "band_v_max").unwrap_or(f64::NAN);
            let stroke = param(&p, "band_stroke_amplitude").unwrap_or(f64::NAN);
            if !(v_max.is_finite() && v_max > 0.0 && stroke.is_finite() && stroke > 0.0) {
                return Err(ModelError::new(ErrorKind::NonPhysical, super::file_loc(&ex.file), format!("[band] v_max = {v_max} m/s and stroke_amplitude = {stroke} m must be positive")));
            }
            BandLimits {
                v_max,
                stroke_amplitude: stroke,
                margin: b.margin,
                cap: b.max_amplitude,
            }
        }
    };
    for n in [&b.amplitude, &b.frequency] {
        if !p.sys.param_names().iter().any(|q| q == n) {
            return Err(ModelError::new(
                ErrorKind::UnknownName,
                super::file_loc(&ex.file),
                format!("[band]: the model has no parameter '{n}'"),
            ));
        }
    }
    let mut base = p.opts.clone();
    base.cancel = cancel.cloned();
    let mut points = Vec::new();
    let mut stopped = None;
    for &f in &b.frequencies {
        if stopped.is_some() {
            points.push(Err(format!("{f} Hz: not run (interrupted)")));
            continue;
        }
        let amp = limits.amplitude(f);
        let set_ok = p
            .sys
            .set_param(&b.amplitude, amp)
            .and_then(|_| p.sys.set_param(&b.frequency, f));
        if let Err(e) = set_ok {
            points.push(Err(e.to_string()));
            continue;
        }
        let period = 1.0 / f;
        let t_from = base.t0 + b.settle.max(2.0 * period);
        let mut o = base.clone();
        o.t_end = t_from + b.periods as f64 * period + 0.5 * base.dt_out.min(period / 40.0);
        o.dt_out = base.dt_out.min(period / 40.0);
        let sim = crate::sim::simulate(&p.sys, &o);
        let point = (|| {
            if let Some(e) = &sim.error {
                return Err(format!("{f} Hz: {e}"));
            }
            let r = sim
                .column(&b.reference)
                .ok_or_else(|| format!("no output '{}'", b.reference))?;
            let x = sim
                .column(&b.response)
                .ok_or_else(|| format!("no output '{}'", b.response))?;
            measure(&sim.t, &r, &x, f, amp, t_from).map_err(|e| format!("{f} Hz: {e}"))
        })();
        points.push(point);
        if matches!(
            sim.error,
            Some(crate::solve::SolveError::Interrupted { .. })
        ) {
            stopped = Some(sim);
        }
    }
    Ok((limits, points, stopped))
}

/// Run a band experiment.
pub(super) fn run(
    ex: &Experiment,
    b: &BandSpec,
    source: &dyn super::ModelSource,
    extra_set: &[(String, String)],
    cancel: Option<&Cancel>,
) -> Result<ExperimentResult, ModelError> {
    let start = std::time::Instant::now();
    let mut set: Vec<(String, String)> = ex.set.clone();
    set.extend(extra_set.iter().cloned());
    let (limits, nominal, mut stopped) = sweep(ex, b, source, &set, None, cancel)?;
    let mut variants = Vec::new();
    for v in &b.variants {
        let mut s = set.clone();
        s.extend(v.set.iter().cloned());
        if stopped.is_some() {
            // interrupted: the variants after it do not start
            let not_run = |f: &f64| Err(format!("{} {f} Hz: not run (interrupted)", v.name));
            variants.push(b.frequencies.iter().map(not_run).collect());
            continue;
        }
        let (_, points, st) = sweep(ex, b, source, &s, Some(limits), cancel)?;
        stopped = stopped.or(st);
        variants.push(points);
    }
    let mut names: Vec<String> = [
        "frequency_hz",
        "amplitude",
        "gain",
        "gain_db",
        "phase_deg",
        "rms_error",
        "rms_error_percent",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut units: Vec<String> = ["Hz", "m", "1", "dB", "deg", "m", "%"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for v in &b.variants {
        names.push(format!("rms_error_percent {}", v.name));
        units.push("%".into());
    }
    let mut rows = Vec::new();
    let mut errors = Vec::new();
    for (i, (&f, p)) in b.frequencies.iter().zip(&nominal).enumerate() {
        let mut row = match p {
            Ok(p) => vec![
                f,
                p.amplitude,
                p.gain,
                p.gain_db,
                p.phase_deg,
                p.rms_error,
                p.rms_error_percent,
            ],
            Err(e) => {
                errors.push(e.clone());
                let mut r = vec![f, limits.amplitude(f)];
                r.extend([f64::NAN; 5]);
                r
            }
        };
        for var in &variants {
            row.push(match &var[i] {
                Ok(p) => p.rms_error_percent,
                Err(e) => {
                    errors.push(e.clone());
                    f64::NAN
                }
            });
        }
        rows.push(row);
    }
    let mut panels = vec![vec![6]];
    panels[0].extend(7..7 + b.variants.len());
    panels.push(vec![3]);
    panels.push(vec![4]);
    let tab = ResultTable {
        suffix: "band".into(),
        title: format!("{}: tracking across the band", ex.name),
        names,
        units,
        rows,
        x: 0,
        log_x: true,
        panels,
    };
    let checks = ex
        .acceptance
        .iter()
        .map(|a| {
            let v = band_metric(a, &tab, b.variants.len());
            super::tables::check(ex, a, a.metric.clone(), v)
        })
        .collect();
    Ok(ExperimentResult {
        verify: None,
        experiment: ex.clone(),
        // the run an interruption stopped, with its rows up to then (a band result has
        // no trajectory otherwise); ExperimentResult::interrupted() says so
        sim: stopped,
        freq: None,
        checks,
        error: if errors.is_empty() {
            None
        } else {
            Some(errors.join("; "))
        },
        seconds: start.elapsed().as_secs_f64(),
        tables: vec![tab],
    })
}

/// The band metrics over the rows with `f_from <= f <= f_to`.
fn band_metric(a: &super::Acceptance, tab: &ResultTable, n_variants: usize) -> Result<f64, String> {
    let (lo, hi) = (a.f_from.unwrap_or(0.0), a.f_to.unwrap_or(f64::INFINITY));
    let rows: Vec<&Vec<f64>> = tab
        .rows
        .iter()
        .filter(|r| r[0] >= lo && r[0] <= hi)
        .collect();
    if rows.is_empty() {
        return Err(format!("no test frequency in [{lo}, {hi}] Hz"));
    }
    let worst = |k: usize, abs: bool| -> Result<f64, String> {
        let mut m = f64::NEG_INFINITY;
        for r in &rows {
            let v = if abs { r[k].abs() } else { r[k] };
            if !v.is_finite() {
                return Err(format!("the run at {} Hz gave no figure", r[0]));
            }
            m = m.max(v);
        }
        Ok(m)
    };
    match a.metric.as_str() {
        "band_rms_error_percent" => worst(6, false),
        "band_gain_error_db" => worst(3, true),
        "band_phase_error_deg" => worst(4, true),
        "robust_error_ratio" => {
            if n_variants == 0 {
                return Err("robust_error_ratio needs [band] variants".into());
            }
            let nominal = worst(6, false)?;
            let mut m = f64::NEG_INFINITY;
            for k in 0..n_variants {
                m = m.max(worst(7 + k, false)? / nominal);
            }
            Ok(m)
        }
        other => Err(format!("metric '{other}' does not apply to a band experiment (band_rms_error_percent, band_gain_error_db, band_phase_error_deg, robust_error_ratio)")),
    }
}
