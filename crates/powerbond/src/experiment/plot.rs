//! The `[plot]` section of an experiment: what a figure of the result shows
//! (docs/plotting.md), read and checked against the experiment with file:line:col.

use super::read::{err, num, strings, table, text, unknown, SV};
use super::{Experiment, Kind};
use crate::model::{ErrorKind, ModelError, SourceMap};
use toml::de::DeValue;

/// What a plot of an experiment shows (`[plot] kind`, docs/plotting.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// Every kept output against time, one panel per unit.
    Time,
    /// The panels listed in `panels`, against time.
    Signals,
    /// The `response` (with the `reference`, dashed) in the top panel, then the tracking
    /// error (`error = true`), the `control` signal and the listed `panels`.
    Tracking,
    /// A Bode diagram of a frequency experiment (magnitude and phase, `markers`).
    Bode,
}

impl PlotKind {
    /// The kinds `[plot] kind` accepts, for messages.
    pub const NAMES: &'static str = "time, signals, tracking, bode";

    /// The kind of a name in `[plot] kind`.
    pub fn parse(s: &str) -> Option<PlotKind> {
        Some(match s {
            "time" => PlotKind::Time,
            "signals" => PlotKind::Signals,
            "tracking" => PlotKind::Tracking,
            "bode" => PlotKind::Bode,
            _ => return None,
        })
    }
}

/// One panel of `[plot] panels`: a list of columns, or a table
/// `{ label = "...", columns = [...] }`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotPanel {
    /// Y axis text (the unit is added); `None`: made from the columns' units.
    pub label: Option<String>,
    /// Columns drawn in the panel.
    pub columns: Vec<String>,
}

/// How to draw the result (`[plot]`, docs/plotting.md).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotSpec {
    /// The kind as written; `None` when not given (see [`PlotSpec::kind_or_default`]).
    pub kind: Option<PlotKind>,
    /// Reference column (tracking).
    pub reference: Option<String>,
    /// Response column (tracking; the key `position` is accepted for it too).
    pub response: Option<String>,
    /// Control column (tracking).
    pub control: Option<String>,
    /// Draw the tracking error `reference - response` (tracking with a reference).
    pub error: bool,
    /// Extra stacked panels.
    pub panels: Vec<PlotPanel>,
    /// Vertical markers on a Bode plot: (frequency Hz, label).
    pub markers: Vec<(f64, String)>,
}

impl PlotSpec {
    /// The kind to draw: as written, otherwise `tracking` when a response is named,
    /// `signals` when panels are listed, else `time` (a frequency experiment is always
    /// drawn as a Bode diagram).
    pub fn kind_or_default(&self) -> PlotKind {
        match self.kind {
            Some(k) => k,
            None if self.response.is_some() => PlotKind::Tracking,
            None if !self.panels.is_empty() => PlotKind::Signals,
            None => PlotKind::Time,
        }
    }
}

/// Read the `[plot]` table `v`.
pub(super) fn read_plot(map: &SourceMap, v: &SV<'_>) -> Result<PlotSpec, ModelError> {
    let mut plot = PlotSpec::default();
    for (kk, vv) in table(map, v, "[plot]")?.iter() {
        match kk.get_ref().as_ref() {
            "kind" => {
                let k = text(map, vv, "plot kind")?;
                plot.kind = Some(PlotKind::parse(&k).ok_or_else(|| {
                    err(
                        map,
                        vv.span().start,
                        ErrorKind::UnknownType,
                        format!("unknown plot kind '{k}' (expected {})", PlotKind::NAMES),
                    )
                })?);
            }
            "reference" => plot.reference = Some(text(map, vv, "reference")?),
            "response" | "position" => {
                if plot.response.is_some() {
                    return Err(err(
                        map,
                        kk.span().start,
                        ErrorKind::Duplicate,
                        "[plot] names the response twice (response and position are the same key)",
                    ));
                }
                plot.response = Some(text(map, vv, "response")?)
            }
            "control" => plot.control = Some(text(map, vv, "control")?),
            "error" => match vv.get_ref() {
                DeValue::Boolean(b) => plot.error = *b,
                _ => {
                    return Err(err(
                        map,
                        vv.span().start,
                        ErrorKind::Type,
                        "[plot] error must be true or false",
                    ))
                }
            },
            "panels" => {
                let DeValue::Array(a) = vv.get_ref() else {
                    return Err(err(
                            map,
                            vv.span().start,
                            ErrorKind::Type,
                            "panels must be a list of panels, each a list of column names or { label = \"...\", columns = [...] }",
                        ));
                };
                for p in a.iter() {
                    plot.panels.push(read_panel(map, p)?);
                }
            }
            "markers" => {
                let t = table(map, vv, "markers")?;
                for (mk, mv) in t.iter() {
                    plot.markers
                        .push((num(map, mv, "a marker")?, mk.get_ref().to_string()));
                }
            }
            other => {
                return Err(unknown(
                    map,
                    kk.span().start,
                    other,
                    "[plot]",
                    "kind, reference, response (or position), control, error, panels, markers",
                ))
            }
        }
    }
    Ok(plot)
}
/// One entry of `[plot] panels`.
pub(super) fn read_panel(map: &SourceMap, p: &SV<'_>) -> Result<PlotPanel, ModelError> {
    let panel = match p.get_ref() {
        DeValue::Table(_) => {
            let mut panel = PlotPanel::default();
            for (k, v) in table(map, p, "a panel")?.iter() {
                match k.get_ref().as_ref() {
                    "label" => panel.label = Some(text(map, v, "a panel label")?),
                    "columns" => panel.columns = strings(map, v, "a panel's columns")?,
                    other => {
                        return Err(unknown(
                            map,
                            k.span().start,
                            other,
                            "a [plot] panel",
                            "label, columns",
                        ))
                    }
                }
            }
            panel
        }
        _ => PlotPanel {
            label: None,
            columns: strings(map, p, "a panel")?,
        },
    };
    if panel.columns.is_empty() {
        return Err(err(
            map,
            p.span().start,
            ErrorKind::Missing,
            "a [plot] panel needs at least one column",
        ));
    }
    Ok(panel)
}

/// The `[plot]` section (at byte `off`) fits the experiment: the kind suits the
/// analysis, and has what it draws.
pub(super) fn check_plot(map: &SourceMap, off: usize, ex: &Experiment) -> Result<(), ModelError> {
    let p = &ex.plot;
    let frequency = matches!(ex.kind, Kind::Frequency { .. });
    // (a frequency experiment is drawn as a Bode diagram unless told otherwise)
    let kind = match p.kind {
        None if frequency => PlotKind::Bode,
        _ => p.kind_or_default(),
    };
    let bad = |msg: String| Err(err(map, off, ErrorKind::Type, msg));
    match kind {
        PlotKind::Bode if !frequency => {
            return bad("[plot] kind = \"bode\" is for frequency experiments; a time experiment plots as time, signals or tracking".into())
        }
        PlotKind::Time | PlotKind::Signals | PlotKind::Tracking if frequency => {
            return bad(format!("[plot] kind = \"{}\" is for time experiments; a frequency experiment plots as bode", match kind { PlotKind::Time => "time", PlotKind::Signals => "signals", _ => "tracking" }))
        }
        _ => {}
    }
    let time_keys = p.reference.is_some() || p.response.is_some() || p.control.is_some() || p.error;
    match kind {
        PlotKind::Tracking if p.response.is_none() => {
            bad("[plot] kind = \"tracking\" needs the response column (response = \"x\")".into())
        }
        PlotKind::Tracking if p.error && p.reference.is_none() => {
            bad("[plot] error = true needs a reference column".into())
        }
        PlotKind::Signals if p.panels.is_empty() => bad(
            "[plot] kind = \"signals\" needs panels (panels = [[\"a\", \"b\"], [\"c\"]])".into(),
        ),
        PlotKind::Time | PlotKind::Signals | PlotKind::Bode if time_keys => bad(
            "[plot] reference, response, control and error belong to kind = \"tracking\"".into(),
        ),
        PlotKind::Time | PlotKind::Bode if !p.panels.is_empty() => bad(format!(
            "[plot] panels belong to kind = \"signals\" or \"tracking\"; kind = \"{}\" draws {}",
            if kind == PlotKind::Time {
                "time"
            } else {
                "bode"
            },
            if kind == PlotKind::Time {
                "every output, one panel per unit"
            } else {
                "magnitude and phase"
            }
        )),
        PlotKind::Time | PlotKind::Signals | PlotKind::Tracking if !p.markers.is_empty() => {
            bad("[plot] markers belong to kind = \"bode\"".into())
        }
        _ => Ok(()),
    }
}
