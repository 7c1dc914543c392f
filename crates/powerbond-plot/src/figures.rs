//! Generic figures of results: signals against time grouped by unit, a tracking figure
//! (response against reference), and the figure an experiment's `[plot]` section asks
//! for, and every figure of an experiment's result ([`experiment_figures`]). Labels come from the signals' names and units (and the `[plot]` section), never
//! from what a column is called: a column `x` in V is labelled a voltage.

use crate::{auto_scale, bode, join_unit, scaled, table_figure, Figure, LineStyle, Panel, Series};
use powerbond::experiment::{Experiment, ExperimentResult, PlotKind, PlotPanel};
use powerbond::sim::{CsvTable, SimResult};
use powerbond::units::{parse_unit, Dimension};

/// One signal to plot: its name (the legend), unit (`""` for none) and values.
#[derive(Clone, Copy, Debug)]
pub struct Signal<'a> {
    /// Name, shown in the legend or the axis label.
    pub name: &'a str,
    /// Unit as in a CSV header (`"Pa"`, `"m^3/s"`), `""` for none.
    pub unit: &'a str,
    /// Values at the figure's time instants.
    pub values: &'a [f64],
}

/// One panel for [`signal_panels`]: an optional y label and its signals.
pub type LabelledPanel<'a> = (Option<&'a str>, Vec<Signal<'a>>);

/// The name of the quantity a unit measures, for axis labels; `None` when the unit is
/// shared by several common quantities (`N m`: energy or torque) or not in the list.
pub fn quantity_name(unit: &str) -> Option<&'static str> {
    let (scale, dim) = parse_unit(unit).ok()?;
    if scale != 1.0 {
        return None;
    }
    const NAMES: &[(Dimension, &str)] = &[
        (Dimension::LENGTH, "position"),
        (Dimension::VELOCITY, "velocity"),
        (Dimension::ACCELERATION, "acceleration"),
        (Dimension::FORCE, "force"),
        (Dimension::PRESSURE, "pressure"),
        (Dimension::VOLUME_FLOW, "flow"),
        (Dimension::VOLUME, "volume"),
        (Dimension::MOMENTUM, "momentum"),
        (Dimension::CURRENT, "current"),
        (Dimension::VOLTAGE, "voltage"),
        (Dimension::CHARGE, "charge"),
        (Dimension::POWER, "power"),
        (Dimension::MASS, "mass"),
        (Dimension::TIME, "time"),
    ];
    NAMES.iter().find(|(d, _)| *d == dim).map(|(_, n)| *n)
}

/// The y label of a panel before the unit is rescaled: `(text, unit)`.
///
/// With `label` given it is the text. Otherwise one signal is named by its quantity and
/// name (`"pressure p_T"`), several signals of one unit by their quantity
/// (`"pressure"`, the legend names them) or, when the unit names no quantity, by their
/// names (`"x_v, i_n"`). Signals of different units are listed with their units and
/// the axis has none.
fn panel_label(signals: &[Signal<'_>], label: Option<&str>) -> (String, String) {
    let first = signals.first().map(|s| s.unit).unwrap_or("");
    let same = signals.iter().all(|s| s.unit == first);
    if !same {
        let list: Vec<String> = signals.iter().map(|s| join_unit(s.name, s.unit)).collect();
        let text = match label {
            Some(l) => format!("{l}: {}", list.join(", ")),
            None => list.join(", "),
        };
        return (text, String::new());
    }
    let names: Vec<&str> = signals.iter().map(|s| s.name).collect();
    let text = match (label, quantity_name(first), signals.len()) {
        (Some(l), _, _) => l.to_string(),
        (None, Some(q), 1) => format!("{q} {}", names[0]),
        (None, Some(q), _) => q.to_string(),
        (None, None, _) => names.join(", "),
    };
    (text, first.to_string())
}

/// One panel of signals against the scaled time `ts`: units rescaled with
/// [`auto_scale`], distinct line styles ([`LineStyle::nth`]).
fn signal_panel(x_label: &str, ts: &[f64], signals: &[Signal<'_>], label: Option<&str>) -> Panel {
    let (text, unit) = panel_label(signals, label);
    let all: Vec<f64> = signals
        .iter()
        .flat_map(|s| s.values.iter().copied())
        .collect();
    let (f, u) = if unit.is_empty() {
        (1.0, String::new())
    } else {
        auto_scale(&unit, &all)
    };
    let mut p = Panel::new(x_label, join_unit(&text, &u));
    p.series = signals
        .iter()
        .enumerate()
        .map(|(i, s)| Series::new(s.name, ts.to_vec(), scaled(s.values, f), LineStyle::nth(i)))
        .collect();
    p
}

/// Time `t` (s) rescaled for the axis, and the axis label.
fn time_axis(t: &[f64]) -> (Vec<f64>, String) {
    let (tf, tu) = auto_scale("s", t);
    (scaled(t, tf), join_unit("time t", &tu))
}

/// Grow a figure of many panels so each keeps a readable height.
fn fit_height(mut fig: Figure) -> Figure {
    let n = fig.panels.len() as u32;
    if n > 2 {
        fig.height = (450 * n).min(10_000);
    }
    fig
}

/// Every signal against time `t` (s), one panel per unit in the order the units first
/// appear; the signals of a panel share its y axis (and the legend names them).
pub fn time_panels(title: &str, t: &[f64], signals: &[Signal<'_>]) -> Figure {
    let (ts, x_label) = time_axis(t);
    let mut groups: Vec<Vec<Signal<'_>>> = Vec::new();
    for s in signals {
        match groups.iter_mut().find(|g| g[0].unit == s.unit) {
            Some(g) => g.push(*s),
            None => groups.push(vec![*s]),
        }
    }
    let panels = groups
        .iter()
        .map(|g| signal_panel(&x_label, &ts, g, None))
        .collect();
    fit_height(Figure {
        panels,
        ..Figure::new(title)
    })
}

/// Every output of a simulation result against time, one panel per unit (its
/// [`units`](SimResult::units)), as [`time_panels`] draws them.
pub fn result_panels(title: &str, result: &SimResult) -> Figure {
    let cols: Vec<Vec<f64>> = (0..result.names.len())
        .map(|k| result.rows.iter().map(|r| r[k]).collect())
        .collect();
    let signals: Vec<Signal<'_>> = result
        .names
        .iter()
        .zip(&result.units)
        .zip(&cols)
        .map(|((name, unit), values)| Signal {
            name,
            unit: unit.symbol(),
            values,
        })
        .collect();
    time_panels(title, &result.t, &signals)
}

/// Columns of a result table read from CSV (`powerbond plot RESULT.csv --y ...`) against
/// its time column, one panel per unit (the units of its header), as [`time_panels`]
/// draws them: the columns named in `wanted` (surrounding blanks ignored), in that order,
/// or every column besides time when `wanted` is empty. A name that is not a column, or a
/// table with no column besides time, is an error beginning with `place` (the file).
pub fn csv_figure(
    title: &str,
    table: &CsvTable,
    wanted: &[String],
    place: &str,
) -> Result<Figure, String> {
    let wanted: Vec<&str> = if wanted.is_empty() {
        table.names.iter().skip(1).map(String::as_str).collect()
    } else {
        wanted.iter().map(|s| s.trim()).collect()
    };
    let mut signals = Vec::new();
    for name in wanted {
        let Some(k) = table.index(name).filter(|&k| k > 0) else {
            return Err(format!(
                "{place}: no column '{name}' to plot; the columns are: {}",
                table.names[1..].join(", ")
            ));
        };
        signals.push(Signal {
            name: &table.names[k],
            unit: &table.units[k],
            values: &table.columns[k],
        });
    }
    if signals.is_empty() {
        return Err(format!("{place}: the table has no columns besides time"));
    }
    Ok(time_panels(title, table.time(), &signals))
}

/// Stacked panels of the given signal groups against time `t` (s), each with an optional
/// label (see [`time_panels`] for the labels made from units).
pub fn signal_panels(title: &str, t: &[f64], panels: &[LabelledPanel<'_>]) -> Figure {
    let (ts, x_label) = time_axis(t);
    let panels = panels
        .iter()
        .map(|(label, g)| signal_panel(&x_label, &ts, g, *label))
        .collect();
    fit_height(Figure {
        panels,
        ..Figure::new(title)
    })
}

/// A tracking figure against time `t` (s): the response (solid) with the reference
/// (dashed) in the top panel; with `error`, a panel of `reference - response` in the
/// response's unit; with `control`, a panel of the control signal.
pub fn tracking(
    title: &str,
    t: &[f64],
    response: Signal<'_>,
    reference: Option<Signal<'_>>,
    control: Option<Signal<'_>>,
    error: bool,
) -> Figure {
    let (ts, x_label) = time_axis(t);
    let mut top_signals = vec![response];
    if let Some(r) = reference {
        top_signals.push(r);
    }
    let mut top = signal_panel(&x_label, &ts, &top_signals, None);
    // the response solid, the reference dashed
    if let Some(s) = top.series.get_mut(0) {
        s.style = LineStyle::solid(0);
    }
    if let Some(s) = top.series.get_mut(1) {
        s.style = LineStyle::dashed(1);
    }
    let mut panels = vec![top];
    let err_name;
    let err_values: Vec<f64>;
    if let (true, Some(r)) = (error, reference) {
        err_values = r
            .values
            .iter()
            .zip(response.values)
            .map(|(a, b)| a - b)
            .collect();
        err_name = format!("error {} - {}", r.name, response.name);
        let e = Signal {
            name: &err_name,
            unit: response.unit,
            values: &err_values,
        };
        let mut p = signal_panel(&x_label, &ts, &[e], Some(&err_name));
        p.series[0].style = LineStyle::solid(3);
        panels.push(p);
    }
    if let Some(c) = control {
        let mut p = signal_panel(&x_label, &ts, &[c], None);
        p.series[0].style = LineStyle::solid(2);
        panels.push(p);
    }
    fit_height(Figure {
        panels,
        ..Figure::new(title)
    })
}

/// A column of a result as a [`Signal`], or a message naming the outputs.
fn signal<'a>(
    sim: &'a SimResult,
    cols: &'a [Vec<f64>],
    name: &'a str,
    what: &str,
) -> Result<Signal<'a>, String> {
    let k = sim.names.iter().position(|n| n == name).ok_or_else(|| {
        format!(
            "[plot] {what}: '{name}' is not an output of the run (outputs: {})",
            sim.names.join(", ")
        )
    })?;
    Ok(Signal {
        name: &sim.names[k],
        unit: sim.units.get(k).map(|u| u.symbol()).unwrap_or(""),
        values: &cols[k],
    })
}

/// The figure of a time experiment's result as its `[plot]` section asks
/// (docs/plotting.md): `time` every output one panel per unit, `signals` the listed
/// panels, `tracking` the response against the reference (error and control panels
/// below) followed by the listed panels. A column that is not an output of the run is an
/// error naming the outputs.
pub fn experiment_figure(ex: &Experiment, sim: &SimResult) -> Result<Figure, String> {
    let title = format!("{}: {}", ex.name, ex.description);
    let cols: Vec<Vec<f64>> = (0..sim.names.len())
        .map(|k| sim.rows.iter().map(|r| r[k]).collect())
        .collect();
    let spec = &ex.plot;
    match spec.kind_or_default() {
        PlotKind::Time | PlotKind::Bode => {
            let all: Vec<Signal<'_>> = (0..sim.names.len())
                .map(|k| Signal {
                    name: &sim.names[k],
                    unit: sim.units.get(k).map(|u| u.symbol()).unwrap_or(""),
                    values: &cols[k],
                })
                .collect();
            Ok(time_panels(&title, &sim.t, &all))
        }
        PlotKind::Signals => {
            let p = listed_panels(sim, &cols, &spec.panels)?;
            Ok(signal_panels(&title, &sim.t, &p))
        }
        PlotKind::Tracking => {
            let name = spec.response.as_deref().unwrap_or_default();
            let response = signal(sim, &cols, name, "response")?;
            let reference = match &spec.reference {
                Some(r) => Some(signal(sim, &cols, r, "reference")?),
                None => None,
            };
            let control = match &spec.control {
                Some(c) => Some(signal(sim, &cols, c, "control")?),
                None => None,
            };
            let mut fig = tracking(&title, &sim.t, response, reference, control, spec.error);
            let p = listed_panels(sim, &cols, &spec.panels)?;
            let extra = signal_panels(&title, &sim.t, &p);
            fig.panels.extend(extra.panels);
            Ok(fit_height(fig))
        }
    }
}

/// The signals of `[plot] panels`, each panel with its label.
fn listed_panels<'a>(
    sim: &'a SimResult,
    cols: &'a [Vec<f64>],
    list: &'a [PlotPanel],
) -> Result<Vec<LabelledPanel<'a>>, String> {
    list.iter()
        .map(|p| {
            let s = p
                .columns
                .iter()
                .map(|c| signal(sim, cols, c, "panels"))
                .collect::<Result<Vec<_>, _>>()?;
            Ok((p.label.as_deref(), s))
        })
        .collect()
}

/// Every figure of an experiment's result, as (file stem, figure), named as `powerbond
/// run` names its files: `NAME` for the time response as the `[plot]` section asks
/// ([`experiment_figure`]; none when the run has no rows) or for the Bode diagram of a
/// frequency response (with the `[plot] markers`), and `NAME-SUFFIX` for each result
/// table with rows ([`table_figure`]: band and drive-iteration experiments). A `[plot]`
/// that does not fit the run's outputs is an error naming the experiment file.
pub fn experiment_figures(res: &ExperimentResult) -> Result<Vec<(String, Figure)>, String> {
    let ex = &res.experiment;
    let mut figs = Vec::new();
    if let Some(sim) = res.sim.as_ref().filter(|s| !s.t.is_empty()) {
        let fig = experiment_figure(ex, sim).map_err(|e| format!("{}: {e}", ex.file))?;
        figs.push((ex.name.clone(), fig));
    }
    if let Some(fr) = &res.freq {
        let markers: Vec<(f64, &str)> = ex
            .plot
            .markers
            .iter()
            .map(|(f, l)| (*f, l.as_str()))
            .collect();
        let fig = bode(
            &format!("{}: {}", ex.name, ex.description),
            &fr.frequency_hz,
            &fr.magnitude_db,
            &fr.phase_deg,
            &markers,
        );
        figs.push((ex.name.clone(), fig));
    }
    for tab in res.tables.iter().filter(|t| !t.rows.is_empty()) {
        figs.push((format!("{}-{}", ex.name, tab.suffix), table_figure(tab)));
    }
    Ok(figs)
}
