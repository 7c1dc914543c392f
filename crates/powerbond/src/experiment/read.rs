//! Reading an experiment file: the sections `[experiment]`, `[set]`, `[simulation]`,
//! `[outputs]`, `[frequency]` and `[[acceptance]]` (`[plot]` is read in `plot.rs`), every
//! problem with its file:line:col.

use super::*;
use crate::model::{ErrorKind, ModelError, SourceMap};
use toml::de::{DeTable, DeValue};

pub(super) fn err(
    map: &SourceMap,
    off: usize,
    kind: ErrorKind,
    msg: impl Into<String>,
) -> ModelError {
    ModelError::new(kind, map.loc(off), msg)
}

pub(super) type SV<'a> = toml::Spanned<DeValue<'a>>;

pub(super) fn num(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<f64, ModelError> {
    let bad = || {
        err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a number"),
        )
    };
    let x = match v.get_ref() {
        DeValue::Integer(i) => i
            .as_str()
            .replace('_', "")
            .parse::<f64>()
            .map_err(|_| bad())?,
        DeValue::Float(f) => f
            .as_str()
            .replace('_', "")
            .parse::<f64>()
            .map_err(|_| bad())?,
        DeValue::String(s) => crate::units::parse_quantity(s)
            .map(|q| q.value)
            .map_err(|e| err(map, v.span().start, ErrorKind::Unit, format!("{what}: {e}")))?,
        _ => return Err(bad()),
    };
    if !x.is_finite() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::NonPhysical,
            format!("{what} is not finite"),
        ));
    }
    Ok(x)
}

/// A number that must be positive (times, tolerances).
pub(super) fn positive(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<f64, ModelError> {
    let x = num(map, v, what)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(err(
            map,
            v.span().start,
            ErrorKind::NonPhysical,
            format!("{what} is {x}; it must be positive"),
        ))
    }
}

pub(super) fn text(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<String, ModelError> {
    match v.get_ref() {
        DeValue::String(s) => Ok(s.to_string()),
        DeValue::Integer(i) => Ok(i.as_str().to_string()),
        DeValue::Float(f) => Ok(f.as_str().to_string()),
        other => Err(err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a string, found {}", other.type_str()),
        )),
    }
}

pub(super) fn strings(map: &SourceMap, v: &SV<'_>, what: &str) -> Result<Vec<String>, ModelError> {
    match v.get_ref() {
        DeValue::Array(a) => a.iter().map(|x| text(map, x, what)).collect(),
        _ => Err(err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a list of strings"),
        )),
    }
}

pub(super) fn table<'a, 'b>(
    map: &SourceMap,
    v: &'b SV<'a>,
    what: &str,
) -> Result<&'b DeTable<'a>, ModelError> {
    v.get_ref().as_table().ok_or_else(|| {
        err(
            map,
            v.span().start,
            ErrorKind::Type,
            format!("{what} must be a table"),
        )
    })
}

pub(super) fn unknown(
    map: &SourceMap,
    off: usize,
    key: &str,
    section: &str,
    expected: &str,
) -> ModelError {
    err(
        map,
        off,
        ErrorKind::UnknownKey,
        format!("unknown key '{key}' in {section} (expected {expected})"),
    )
}

/// Read an experiment from TOML text (`file` names it in messages).
pub fn read_experiment_str(file: &str, src: &str) -> Result<Experiment, ModelError> {
    let map = SourceMap::new(file, src);
    if src.trim().is_empty() {
        return Err(err(
            &map,
            0,
            ErrorKind::Syntax,
            "the experiment file is empty",
        ));
    }
    crate::model::guard_text(&map, src)?;
    let doc = DeTable::parse(src).map_err(|e| {
        let off = e.span().map(|s| s.start).unwrap_or(0);
        err(
            &map,
            off,
            ErrorKind::Syntax,
            format!("TOML syntax error: {}", e.message().trim()),
        )
    })?;
    let mut ex = Experiment {
        name: String::new(),
        description: String::new(),
        model: String::new(),
        set: Vec::new(),
        t_end: None,
        dt_out: None,
        rtol: None,
        atol: None,
        solver: None,
        energy: false,
        verify: None,
        columns: Vec::new(),
        kind: Kind::Time,
        plot: PlotSpec::default(),
        acceptance: Vec::new(),
        file: file.to_string(),
    };
    let mut kind = "time".to_string();
    let mut verify: Option<(String, usize)> = None;
    let mut verify_threshold: Option<(f64, usize)> = None;
    let mut freq: Option<(String, String, f64, f64, usize)> = None;
    let mut freq_extra = FreqExtra::default();
    let mut band_spec: Option<BandSpec> = None;
    let mut ilc_spec: Option<IlcSpec> = None;
    let mut saw = false;
    let mut plot_at: Option<usize> = None;
    for (k, v) in doc.get_ref().iter() {
        let off = k.span().start;
        match k.get_ref().as_ref() {
            "experiment" => {
                saw = true;
                for (kk, vv) in table(&map, v, "[experiment]")?.iter() {
                    match kk.get_ref().as_ref() {
                        "name" => ex.name = text(&map, vv, "name")?,
                        "description" => ex.description = text(&map, vv, "description")?,
                        "model" => ex.model = text(&map, vv, "model")?,
                        "kind" => kind = text(&map, vv, "kind")?,
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[experiment]",
                                "name, description, model, kind",
                            ))
                        }
                    }
                }
            }
            "band" => band_spec = Some(super::band::read(&map, v)?),
            "ilc" => ilc_spec = Some(super::ilc::read(&map, v)?),
            "set" => {
                for (kk, vv) in table(&map, v, "[set]")?.iter() {
                    ex.set
                        .push((kk.get_ref().to_string(), text(&map, vv, "a [set] value")?));
                }
            }
            "simulation" => {
                for (kk, vv) in table(&map, v, "[simulation]")?.iter() {
                    let w = format!("[simulation] {}", kk.get_ref());
                    match kk.get_ref().as_ref() {
                        "t_end" => ex.t_end = Some(positive(&map, vv, &w)?),
                        "dt_out" => ex.dt_out = Some(positive(&map, vv, &w)?),
                        "rtol" => ex.rtol = Some(positive(&map, vv, &w)?),
                        "atol" => {
                            ex.atol = Some(match vv.get_ref() {
                                DeValue::String(s) if crate::graph::Atol::is_nominal(s) => {
                                    crate::graph::Atol::Nominal
                                }
                                _ => crate::graph::Atol::Value(positive(&map, vv, &w)?),
                            })
                        }
                        "solver" => {
                            let s = text(&map, vv, &w)?;
                            if let Err(e) = s.parse::<Method>() {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::UnknownName,
                                    format!("{w}: {e}"),
                                ));
                            }
                            ex.solver = Some(s);
                        }
                        "energy" => match vv.get_ref() {
                            DeValue::Boolean(b) => ex.energy = *b,
                            _ => {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::Type,
                                    format!("{w} must be true or false"),
                                ))
                            }
                        },
                        "verify" => {
                            let at = vv.span().start;
                            verify = match vv.get_ref() {
                                DeValue::Boolean(true) => Some((String::new(), at)),
                                DeValue::Boolean(false) => None,
                                DeValue::String(s) => Some((s.to_string(), at)),
                                _ => {
                                    return Err(err(
                                        &map,
                                        at,
                                        ErrorKind::Type,
                                        format!("{w} must be true, false or a method name"),
                                    ))
                                }
                            }
                        }
                        "verify_threshold" => {
                            verify_threshold = Some((positive(&map, vv, &w)?, vv.span().start))
                        }
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[simulation]",
                                "t_end, dt_out, rtol, atol, solver, energy, verify, verify_threshold",
                            ))
                        }
                    }
                }
            }
            "outputs" => {
                for (kk, vv) in table(&map, v, "[outputs]")?.iter() {
                    match kk.get_ref().as_ref() {
                        "columns" => ex.columns = strings(&map, vv, "columns")?,
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[outputs]",
                                "columns",
                            ))
                        }
                    }
                }
            }
            "plot" => {
                plot_at = Some(off);
                ex.plot = plot::read_plot(&map, v)?;
            }
            "frequency" => {
                let t = table(&map, v, "[frequency]")?;
                let (mut i, mut o, mut a, mut b, mut n) =
                    (String::new(), String::new(), 1.0, 1000.0, 400usize);
                for (kk, vv) in t.iter() {
                    match kk.get_ref().as_ref() {
                        "input" => i = text(&map, vv, "input")?,
                        "output" => o = text(&map, vv, "output")?,
                        "f_min" => a = num(&map, vv, "f_min")?,
                        "f_max" => b = num(&map, vv, "f_max")?,
                        "points" => n = num(&map, vv, "points")? as usize,
                        "rates" => freq_extra.rates = strings(&map, vv, "rates")?,
                        "hold" => freq_extra.hold = strings(&map, vv, "hold")?,
                        "settle" => {
                            let t = num(&map, vv, "settle")?;
                            if t <= 0.0 {
                                return Err(err(
                                    &map,
                                    vv.span().start,
                                    ErrorKind::NonPhysical,
                                    "settle must be a positive time (s)",
                                ));
                            }
                            freq_extra.settle = Some(t);
                        }
                        "response" => {
                            freq_extra.response = match text(&map, vv, "response")?.as_str() {
                                "direct" => Response::Direct,
                                "loop" => Response::Loop,
                                other => {
                                    return Err(err(
                                        &map,
                                        vv.span().start,
                                        ErrorKind::UnknownType,
                                        format!("unknown response '{other}' (direct, loop)"),
                                    ))
                                }
                            }
                        }
                        "at" => {
                            let w = text(&map, vv, "at")?;
                            freq_extra.at = parse_operating_point(&w).map_err(|m| {
                                err(&map, vv.span().start, ErrorKind::Type, m)
                            })?;
                        }
                        other => {
                            return Err(unknown(
                                &map,
                                kk.span().start,
                                other,
                                "[frequency]",
                                "input, output, f_min, f_max, points, rates, response, at, hold, settle",
                            ))
                        }
                    }
                }
                if i.is_empty() || o.is_empty() {
                    return Err(err(
                        &map,
                        off,
                        ErrorKind::Missing,
                        "[frequency] needs an input and an output",
                    ));
                }
                if !(a > 0.0 && a < b) {
                    return Err(err(
                        &map,
                        off,
                        ErrorKind::NonPhysical,
                        format!("[frequency] range [{a}, {b}] Hz: need 0 < f_min < f_max"),
                    ));
                }
                freq = Some((i, o, a, b, n));
            }
            "acceptance" => {
                let DeValue::Array(a) = v.get_ref() else {
                    return Err(err(
                        &map,
                        off,
                        ErrorKind::Type,
                        "acceptance bounds are written as [[acceptance]] tables",
                    ));
                };
                for item in a.iter() {
                    ex.acceptance.push(read_acceptance(&map, item)?);
                }
            }
            "model" | "parameters" | "elements" | "components" | "bonds" | "signals"
                if !saw =>
            {
                return Err(err(
                    &map,
                    off,
                    ErrorKind::UnknownKey,
                    format!(
                        "this is a model file (it has [{}]), not an experiment file: `powerbond run` and `sweep` take experiment files (an [experiment] section naming a model), `powerbond simulate` takes model files",
                        k.get_ref()
                    ),
                ))
            }
            other => {
                return Err(unknown(
                    &map,
                    off,
                    other,
                    "the experiment file",
                    "experiment, set, simulation, outputs, plot, frequency, acceptance",
                ))
            }
        }
    }
    if !saw || ex.model.is_empty() {
        return Err(err(
            &map,
            0,
            ErrorKind::Missing,
            "an experiment file needs an [experiment] section with a model",
        ));
    }
    if ex.name.is_empty() {
        ex.name = std::path::Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "experiment".into());
    }
    ex.kind = match (kind.as_str(), freq) {
        ("time", _) => Kind::Time,
        ("band", _) => Kind::Band(Box::new(band_spec.take().ok_or_else(|| {
            err(
                &map,
                0,
                ErrorKind::Missing,
                "a band experiment needs a [band] section",
            )
        })?)),
        ("ilc", _) => Kind::Ilc(Box::new(ilc_spec.take().ok_or_else(|| {
            err(
                &map,
                0,
                ErrorKind::Missing,
                "an ilc experiment needs an [ilc] section",
            )
        })?)),
        ("frequency", Some((input, output, f_min, f_max, points))) => Kind::Frequency {
            input,
            output,
            f_min,
            f_max,
            points,
            rates: freq_extra.rates,
            response: freq_extra.response,
            at: freq_extra.at,
            hold: freq_extra.hold,
            settle: freq_extra.settle,
        },
        ("frequency", None) => {
            return Err(err(
                &map,
                0,
                ErrorKind::Missing,
                "a frequency experiment needs a [frequency] section",
            ))
        }
        (other, _) => {
            return Err(err(
                &map,
                0,
                ErrorKind::UnknownType,
                format!("unknown experiment kind '{other}' (time, frequency, band, ilc)"),
            ))
        }
    };
    if band_spec.is_some() || ilc_spec.is_some() {
        return Err(err(
            &map,
            0,
            ErrorKind::UnknownKey,
            "[band] and [ilc] belong to experiments of kind \"band\" and \"ilc\"",
        ));
    }
    ex.verify = match (verify, verify_threshold) {
        (Some((m, at)), th) => {
            if !matches!(kind.as_str(), "time") {
                return Err(err(
                    &map,
                    at,
                    ErrorKind::Type,
                    "[simulation] verify: the convergence check is made on time experiments only",
                ));
            }
            Some(
                crate::verify::VerifyOptions::from_flag(&m, th.map(|t| t.0)).map_err(|e| {
                    err(
                        &map,
                        at,
                        ErrorKind::NonPhysical,
                        format!("[simulation] {e}"),
                    )
                })?,
            )
        }
        (None, Some((_, at))) => {
            return Err(err(
                &map,
                at,
                ErrorKind::Missing,
                "[simulation] verify_threshold needs verify = true (or a method name)",
            ))
        }
        (None, None) => None,
    };
    if let Some(off) = plot_at {
        plot::check_plot(&map, off, &ex)?;
    }
    Ok(ex)
}

/// The optional keys of `[frequency]`.
#[derive(Default)]
struct FreqExtra {
    rates: Vec<String>,
    response: Response,
    at: OperatingPoint,
    hold: Vec<String>,
    settle: Option<f64>,
}

fn read_acceptance(map: &SourceMap, v: &SV<'_>) -> Result<Acceptance, ModelError> {
    let t = table(map, v, "an [[acceptance]] entry")?;
    let mut a = Acceptance {
        metric: String::new(),
        signal: None,
        reference: None,
        t_from: None,
        t_to: None,
        scale: None,
        phase: None,
        min: None,
        max: None,
        f_from: None,
        f_to: None,
        target: None,
        tol: None,
        tol_percent: None,
        label: String::new(),
    };
    for (k, x) in t.iter() {
        let w = format!("acceptance {}", k.get_ref());
        match k.get_ref().as_ref() {
            "metric" => {
                a.metric = text(map, x, &w)?;
                let known = METRICS
                    .split(", ")
                    .filter_map(|m| m.split_whitespace().next());
                if !known.clone().any(|m| m == a.metric) {
                    return Err(err(
                        map,
                        x.span().start,
                        ErrorKind::UnknownName,
                        format!("unknown metric '{}' (known: {METRICS})", a.metric),
                    ));
                }
            }
            "signal" => a.signal = Some(text(map, x, &w)?),
            "reference" => a.reference = Some(text(map, x, &w)?),
            "t_from" => a.t_from = Some(num(map, x, &w)?),
            "t_to" => a.t_to = Some(num(map, x, &w)?),
            "scale" => a.scale = Some(num(map, x, &w)?),
            "phase" => a.phase = Some(num(map, x, &w)?),
            "min" => a.min = Some(num(map, x, &w)?),
            "max" => a.max = Some(num(map, x, &w)?),
            "f_from" => a.f_from = Some(num(map, x, &w)?),
            "f_to" => a.f_to = Some(num(map, x, &w)?),
            "target" => a.target = Some(num(map, x, &w)?),
            "tol" => a.tol = Some(num(map, x, &w)?),
            "tol_percent" => a.tol_percent = Some(num(map, x, &w)?),
            "label" => a.label = text(map, x, &w)?,
            other => {
                return Err(unknown(
                    map,
                    k.span().start,
                    other,
                    "[[acceptance]]",
                    "metric, signal, reference, t_from, t_to, scale, phase, min, max, f_from, f_to, target, tol, tol_percent, label",
                ))
            }
        }
    }
    if a.metric.is_empty() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            format!("an acceptance bound needs a metric ({METRICS})"),
        ));
    }
    if a.min.is_none() && a.max.is_none() && a.target.is_none() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            format!(
                "the acceptance bound on {} needs min, max or target",
                a.metric
            ),
        ));
    }
    if a.target.is_some() && a.tol.is_none() && a.tol_percent.is_none() {
        return Err(err(
            map,
            v.span().start,
            ErrorKind::Missing,
            format!(
                "the acceptance bound on {} has a target but no tol or tol_percent",
                a.metric
            ),
        ));
    }
    Ok(a)
}
