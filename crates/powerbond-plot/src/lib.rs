//! Figures of powerbond results, written as PNG or SVG.
//!
//! The figures are generic: axis labels come from the signals' names and units (a
//! result's [`units`](powerbond::sim::SimResult::units), a CSV header's `name [unit]`)
//! and from an experiment's `[plot]` section ([`experiment_figure`], docs/plotting.md),
//! never from what a column is called.
//!
//! A [`Figure`] is a stack of [`Panel`]s, each an x–y line plot of one or more
//! [`Series`]. Rendering is pure Rust (`plotters` with its bitmap and SVG backends);
//! text is drawn with DejaVu Sans embedded in the binary (the `dejavu` crate) through
//! plotters' `ab_glyph` feature, so no system font, font-config or FreeType library is
//! needed or consulted: a machine without any fonts installed writes the same PNG.
//!
//! Odd data never panics: non-finite points are skipped (a line breaks at them), an
//! empty panel is drawn with a "no data" note, a constant series gets a padded range,
//! and lengths of `x` and `y` that differ are truncated to the shorter. Problems that
//! cannot be drawn (no panels, an absurd image size, a range that overflows `f64`, an
//! unwritable path) come back as a [`PlotError`].
//!
//! The builders [`time_panels`] (every signal, one panel per unit), [`signal_panels`],
//! [`tracking`], [`bode`] and [`sweep`] make the standard figures and choose a unit
//! prefix per axis with [`auto_scale`] (for example Pa → MPa, m → mm).
//!
//! The renderer (planning the axes, ticks, legends, clipping and drawing) stays one
//! file: its parts share the private plan types and read best in order.

mod figures;
mod tables;
pub use figures::{experiment_figure, quantity_name, signal_panels, time_panels, tracking, Signal};
pub use tables::table_figure;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Default image width in pixels (the SVG uses the same size and so the same aspect).
pub const DEFAULT_WIDTH: u32 = 1600;
/// Default image height in pixels.
pub const DEFAULT_HEIGHT: u32 = 1000;

/// Smallest accepted image side in pixels.
const MIN_SIDE: u32 = 200;
/// Largest accepted image side in pixels.
const MAX_SIDE: u32 = 10_000;

/// The font family name the embedded font is registered under. It is also what the SVG
/// asks its viewer for, so a viewer with DejaVu Sans shows the same metrics and any other
/// falls back to its sans-serif face.
const FONT: &str = "DejaVu Sans, sans-serif";

/// Okabe–Ito colour-blind-safe palette (without its yellow, too pale on white):
/// blue, vermillion, bluish green, reddish purple, orange, sky blue, black.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0x00, 0x00, 0x00),
];

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// A continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
}

/// Stroke of one series: dash pattern and colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LineStyle {
    /// Dash pattern.
    pub dash: Dash,
    /// Index into [`PALETTE`] (taken modulo its length).
    pub color: usize,
}

impl LineStyle {
    /// A solid line in palette colour `color`.
    pub fn solid(color: usize) -> Self {
        LineStyle {
            dash: Dash::Solid,
            color,
        }
    }
    /// A dashed line in palette colour `color`.
    pub fn dashed(color: usize) -> Self {
        LineStyle {
            dash: Dash::Dashed,
            color,
        }
    }
    /// A dotted line in palette colour `color`.
    pub fn dotted(color: usize) -> Self {
        LineStyle {
            dash: Dash::Dotted,
            color,
        }
    }
    /// The `i`-th of a sequence of distinguishable styles: colours cycle through the
    /// palette and the dash pattern cycles solid, dashed, dotted, so series stay apart in
    /// greyscale print too.
    pub fn nth(i: usize) -> Self {
        let dash = match i % 3 {
            0 => Dash::Solid,
            1 => Dash::Dashed,
            _ => Dash::Dotted,
        };
        LineStyle { dash, color: i }
    }
}

/// One line in a panel. Points are `(x[i], y[i])` for `i` below the shorter length;
/// points with a non-finite coordinate (or `x <= 0` on a log axis) are skipped and the
/// line is broken there.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text (legends are shown only in panels with more than one series).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Stroke.
    pub style: LineStyle,
}

impl Series {
    /// A series from its parts.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: LineStyle) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style,
        }
    }
}

/// A vertical line across a panel at abscissa `x`, with an optional label at its top
/// (for example a natural frequency in a Bode plot).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marker {
    /// Abscissa, in the panel's x units.
    pub x: f64,
    /// Text shown beside the top of the line; empty for none.
    pub label: String,
}

/// One x–y plot in a figure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title drawn above the panel, if any.
    pub title: Option<String>,
    /// X axis label with units, e.g. `"time t (s)"`.
    pub x_label: String,
    /// Y axis label with units, e.g. `"position x (m)"`. A label ending in `(deg)` or
    /// `(°)` gets ticks at multiples of 15, 30, 45, 90 or 180.
    pub y_label: String,
    /// The lines, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Logarithmic x axis (decades with 2…9 minor grid lines).
    pub log_x: bool,
    /// Fixed y range `(low, high)`; `None` fits the data with a 5 % margin. Data outside
    /// a fixed range is clipped at the frame.
    pub y_range: Option<(f64, f64)>,
    /// Vertical marker lines.
    pub markers: Vec<Marker>,
}

impl Panel {
    /// An empty linear panel with the given axis labels.
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Panel {
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }
}

/// A figure: a title over panels stacked vertically. When every panel has the same x
/// label (and the same log/linear x axis) the panels share one x range and only the
/// bottom one carries x tick labels and the x axis label.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Figure title (empty for none).
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Width in pixels ([`DEFAULT_WIDTH`]); the SVG has the same size.
    pub width: u32,
    /// Height in pixels ([`DEFAULT_HEIGHT`]).
    pub height: u32,
}

impl Figure {
    /// An empty figure of the default size.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
        }
    }
}

/// Why a figure could not be drawn or written.
#[derive(Debug)]
pub enum PlotError {
    /// The figure has no panels.
    NoPanels,
    /// Width or height outside 200..=10000 pixels.
    BadSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// An axis range cannot be represented (it overflows `f64` or is not finite).
    BadRange {
        /// Index of the panel.
        panel: usize,
        /// What is wrong.
        reason: String,
    },
    /// The embedded font could not be loaded.
    Font,
    /// The drawing library reported an error.
    Draw(String),
    /// Writing the output file failed.
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::NoPanels => write!(f, "the figure has no panels"),
            PlotError::BadSize { width, height } => write!(
                f,
                "image size {width}x{height} is outside {MIN_SIDE}..={MAX_SIDE} pixels per side"
            ),
            PlotError::BadRange { panel, reason } => {
                write!(
                    f,
                    "panel {}: cannot draw the axis range: {reason}",
                    panel + 1
                )
            }
            PlotError::Font => write!(f, "the embedded font could not be loaded"),
            PlotError::Draw(m) => write!(f, "drawing failed: {m}"),
            PlotError::Io { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Draw(e.to_string())
}

// ---------------------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------------------

/// Render `fig` and write it to `path` as a PNG (whatever the file extension).
pub fn write_png(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    let bytes = render_png(fig)?;
    std::fs::write(path, bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Render `fig` and write it to `path` as an SVG document of the same pixel size.
pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    let text = render_svg(fig)?;
    std::fs::write(path, text).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Render `fig` to the bytes of an 8-bit RGB PNG file.
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    check_figure(fig)?;
    let plan = plan_figure(fig)?;
    let (w, h) = (fig.width, fig.height);
    // Draw at twice the size and average 2x2 blocks: plotters' bitmap lines are not
    // anti-aliased, the downsampling smooths them (and keeps thin steep lines full width).
    let ss: u32 = if w as u64 * h as u64 <= 16_000_000 {
        2
    } else {
        1
    };
    let (bw, bh) = (w * ss, h * ss);
    let mut big = vec![0u8; bw as usize * bh as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        draw_figure(&root, fig, &plan, (bw, bh))?;
        root.present().map_err(draw_err)?;
    }
    let buf = if ss == 1 {
        big
    } else {
        downsample2(&big, w as usize, h as usize)
    };
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| PlotError::Draw(format!("PNG encoding: {e}")))?;
        writer
            .write_image_data(&buf)
            .map_err(|e| PlotError::Draw(format!("PNG encoding: {e}")))?;
    }
    Ok(out)
}

/// Average 2x2 pixel blocks of an RGB image of size `2w` x `2h`.
fn downsample2(big: &[u8], w: usize, h: usize) -> Vec<u8> {
    let bw = 2 * w;
    let mut out = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let at = |yy: usize, xx: usize| big[(yy * bw + xx) * 3 + c] as u32;
                let sum = at(2 * y, 2 * x)
                    + at(2 * y, 2 * x + 1)
                    + at(2 * y + 1, 2 * x)
                    + at(2 * y + 1, 2 * x + 1);
                out[(y * w + x) * 3 + c] = ((sum + 2) / 4) as u8;
            }
        }
    }
    out
}

/// Render `fig` to the text of an SVG document.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    check_figure(fig)?;
    let plan = plan_figure(fig)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (fig.width, fig.height)).into_drawing_area();
        draw_figure(&root, fig, &plan, (fig.width, fig.height))?;
        root.present().map_err(draw_err)?;
    }
    Ok(text)
}

fn check_figure(fig: &Figure) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::NoPanels);
    }
    let ok = |s: u32| (MIN_SIDE..=MAX_SIDE).contains(&s);
    if !ok(fig.width) || !ok(fig.height) {
        return Err(PlotError::BadSize {
            width: fig.width,
            height: fig.height,
        });
    }
    register_font()
}

/// Register the embedded DejaVu Sans with plotters, once per process.
fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

// ---------------------------------------------------------------------------------------
// Units and tick labels
// ---------------------------------------------------------------------------------------

/// SI prefixes from nano to giga, as (power of ten, symbol).
const PREFIXES: [(i32, &str); 7] = [
    (-9, "n"),
    (-6, "µ"),
    (-3, "m"),
    (0, ""),
    (3, "k"),
    (6, "M"),
    (9, "G"),
];

/// Base units that take an SI prefix directly (also as the numerator of a quotient such
/// as `m/s`).
const PREFIXABLE: [&str; 10] = ["m", "Pa", "N", "W", "J", "s", "Hz", "V", "A", "g"];

/// Units left alone whatever the magnitude.
const DIMENSIONLESS: [&str; 8] = ["", "-", "1", "dB", "deg", "°", "%", "rad"];

/// Pick a display unit for `values` (in `unit`) so that tick labels are short numbers.
///
/// Returns `(factor, unit_label)`: plot `value * factor` and label the axis
/// `unit_label`. Non-finite values are ignored; no finite non-zero value gives
/// `(1.0, unit)`.
///
/// * Prefixable SI units (`m`, `Pa`, `N`, `W`, `J`, `s`, `Hz`, `V`, `A`, `g` and
///   quotients like `m/s`) get the engineering prefix that puts the largest magnitude in
///   1…1000, except that magnitudes in 0.1…1 keep the bare unit: 0.05 m → mm, 0.3 m → m,
///   3.5e7 Pa → MPa, 2e5 Pa → kPa. Time (`s`) is never scaled up to ks.
/// * Volume flow `m^3/s` (or `m³/s`) below 0.1 m³/s is shown in L/min.
/// * Dimensionless units (`-`, `dB`, `deg`, `%`, `rad`, …) are never scaled.
/// * Any other unit gets a power-of-ten factor written into the label (`10⁻⁴ kg/s`) when
///   the magnitude is below 1e-3 or at least 1e4.
pub fn auto_scale(unit: &str, values: &[f64]) -> (f64, String) {
    let unit = unit.trim();
    let max = values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 || DIMENSIONLESS.contains(&unit) {
        return (1.0, unit.to_string());
    }
    if unit == "m^3/s" || unit == "m³/s" {
        if max < 0.1 {
            return (60_000.0, "L/min".to_string());
        }
        return (1.0, unit.to_string());
    }
    let (base, rest) = match unit.find('/') {
        Some(i) => (&unit[..i], &unit[i..]),
        None => (unit, ""),
    };
    if PREFIXABLE.contains(&base) {
        if (0.1..1.0).contains(&max) {
            return (1.0, unit.to_string());
        }
        let mut exp = 3 * (max.log10() / 3.0).floor() as i32;
        exp = exp.clamp(-9, 9);
        if base == "s" {
            exp = exp.min(0);
        }
        let prefix = PREFIXES
            .iter()
            .find(|(e, _)| *e == exp)
            .map(|(_, p)| *p)
            .unwrap_or("");
        return (10f64.powi(-exp), format!("{prefix}{base}{rest}"));
    }
    let exp = max.log10().floor() as i32;
    if !(1e-3..1e4).contains(&max) {
        let label = if unit.is_empty() {
            format!("10{}", superscript(exp))
        } else {
            format!("10{} {unit}", superscript(exp))
        };
        return (10f64.powi(-exp), label);
    }
    (1.0, unit.to_string())
}

/// Split `"pressure p (Pa)"` into `("pressure p", "Pa")`; a label without a trailing
/// parenthesis gives an empty unit.
fn split_unit(label: &str) -> (&str, &str) {
    let t = label.trim_end();
    if t.ends_with(')') {
        if let Some(open) = t.rfind('(') {
            return (t[..open].trim_end(), &t[open + 1..t.len() - 1]);
        }
    }
    (t, "")
}

/// `name (unit)`, or just `name` for an empty unit.
pub(crate) fn join_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Format with `decimals` digits after the point, never as "-0".
fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "−")
    }
}

/// Tick positions and their labels for one axis, in axis space (log10 for a log axis).
#[derive(Debug, Clone, PartialEq)]
struct Ticks {
    major: Vec<(f64, String)>,
    minor: Vec<f64>,
}

/// A "nice" tick step near `raw`: 1, 2 or 5 times a power of ten, or for angles in
/// degrees one of 1, 2, 5, 10, 15, 30, 45, 90, 180 (falling back to 1-2-5 otherwise).
/// Returns (step, number of minor intervals per step, power of ten of the step).
fn nice_step(raw: f64, degrees: bool) -> (f64, usize, i32) {
    if degrees && (7.0..=300.0).contains(&raw) {
        for (s, m) in [(10.0, 5), (15.0, 3), (45.0, 3), (90.0, 3), (180.0, 4)] {
            if s >= raw * 0.9 {
                return (s, m, 0);
            }
        }
    }
    let e = raw.log10().floor() as i32;
    let mag = 10f64.powi(e);
    let n = raw / mag;
    let (m, minor) = if n < 1.5 {
        (1.0, 5)
    } else if n < 3.5 {
        (2.0, 4)
    } else if n < 7.5 {
        (5.0, 5)
    } else {
        return (10.0 * mag, 5, e + 1);
    };
    (m * mag, minor, e)
}

/// Ticks for a linear axis over `[lo, hi]` (lo < hi, finite), aiming at `target` labels.
fn linear_ticks(lo: f64, hi: f64, target: usize, degrees: bool) -> Ticks {
    let span = hi - lo;
    let (step, minor_div, e) = nice_step(span / target.max(1) as f64, degrees);
    let k0 = (lo / step - 1e-9).ceil();
    let k1 = (hi / step + 1e-9).floor();
    let count = ((k1 - k0) as i64 + 1).clamp(0, 200) as usize;
    let values: Vec<f64> = (0..count).map(|i| (k0 + i as f64) * step).collect();
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = max_abs >= 1e6 || (max_abs > 0.0 && max_abs < 1e-3);
    let major = values
        .iter()
        .map(|&v| {
            let label = if v == 0.0 {
                "0".to_string()
            } else if sci {
                let big = max_abs.log10().floor() as i32;
                let digits = (big - e).clamp(0, 15) as usize;
                format!(
                    "{}×10{}",
                    fixed(v / 10f64.powi(big), digits),
                    superscript(big)
                )
            } else {
                fixed(v, (-e).max(0) as usize)
            };
            (v, label)
        })
        .collect();
    let sub = step / minor_div as f64;
    let j0 = (lo / sub - 1e-9).ceil();
    let j1 = (hi / sub + 1e-9).floor();
    let n = ((j1 - j0) as i64 + 1).clamp(0, 2000) as usize;
    let minor = (0..n)
        .map(|i| j0 + i as f64)
        .filter(|j| (j.rem_euclid(minor_div as f64)).abs() > 1e-6)
        .map(|j| j * sub)
        .collect();
    Ticks { major, minor }
}

/// Label for 10^d on a log axis.
fn decade_label(d: i32) -> String {
    if (-3..=5).contains(&d) {
        fixed(10f64.powi(d), (-d).max(0) as usize)
    } else {
        format!("10{}", superscript(d))
    }
}

/// Ticks for a log axis over `[lo, hi]` given in log10 space.
fn log_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let d0 = lo.floor() as i32;
    let d1 = hi.ceil() as i32;
    let inside = |v: f64| v >= lo - 1e-9 && v <= hi + 1e-9;
    let decades: Vec<i32> = (d0..=d1).filter(|&d| inside(d as f64)).collect();
    let mut major = Vec::new();
    let mut minor = Vec::new();
    if decades.len() >= 2 {
        let stride = decades.len().div_ceil(target.max(1)).max(1);
        for &d in &decades {
            if (d - decades[0]) as usize % stride == 0 {
                major.push((d as f64, decade_label(d)));
            } else {
                minor.push(d as f64);
            }
        }
        if stride == 1 {
            for d in d0..=d1 {
                for m in 2..=9 {
                    let v = d as f64 + (m as f64).log10();
                    if inside(v) {
                        minor.push(v);
                    }
                }
            }
        }
    } else {
        // Less than two decades showing: label 1, 2 and 5 (or every integer mantissa).
        let mut labelled: Vec<i32> = vec![1, 2, 5];
        let count = |set: &[i32]| {
            (d0..=d1)
                .flat_map(|d| set.iter().map(move |&m| d as f64 + (m as f64).log10()))
                .filter(|&v| inside(v))
                .count()
        };
        if count(&labelled) < 3 {
            labelled = (1..=9).collect();
        }
        for d in d0..=d1 {
            for m in 1..=9 {
                let v = d as f64 + (m as f64).log10();
                if !inside(v) {
                    continue;
                }
                if labelled.contains(&m) {
                    let x = m as f64 * 10f64.powi(d);
                    let label = if (-3..=5).contains(&d) {
                        fixed(x, (-d).max(0) as usize)
                    } else {
                        format!("{m}×10{}", superscript(d))
                    };
                    major.push((v, label));
                } else {
                    minor.push(v);
                }
            }
        }
    }
    Ticks { major, minor }
}

// ---------------------------------------------------------------------------------------
// Planning: ranges, ticks, clipped polylines (backend independent)
// ---------------------------------------------------------------------------------------

/// Points of one unbroken line, in axis space.
type Polyline = Vec<(f64, f64)>;

#[derive(Debug, Clone)]
struct AxisPlan {
    lo: f64,
    hi: f64,
    ticks: Ticks,
    /// Number of labels aimed at.
    target: usize,
    /// Degree-friendly steps.
    degrees: bool,
    /// The range came from the data (may be widened to make room for a legend).
    auto: bool,
}

#[derive(Debug, Clone)]
struct SeriesPlan {
    label: String,
    style: LineStyle,
    /// Clipped polylines in axis space.
    lines: Vec<Vec<(f64, f64)>>,
    /// Isolated points (a finite point between gaps).
    dots: Vec<(f64, f64)>,
}

#[derive(Debug, Clone)]
struct PanelPlan {
    x: AxisPlan,
    y: AxisPlan,
    series: Vec<SeriesPlan>,
    markers: Vec<(f64, String)>,
    empty: bool,
    show_x_ticks: bool,
    show_x_label: bool,
}

#[derive(Debug, Clone)]
struct FigurePlan {
    panels: Vec<PanelPlan>,
}

/// Finite points of a series in axis space, split at gaps.
fn runs(s: &Series, log_x: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&x, &y) in s.x.iter().zip(s.y.iter()) {
        let xa = if log_x {
            if x > 0.0 {
                x.log10()
            } else {
                f64::NAN
            }
        } else {
            x
        };
        if xa.is_finite() && y.is_finite() {
            cur.push((xa, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Min and max of finite values, if any.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

/// Widen a degenerate (constant or nearly so) range; `None` if it is not finite.
fn pad_range(lo: f64, hi: f64, margin: f64) -> Option<(f64, f64)> {
    if !lo.is_finite() || !hi.is_finite() {
        return None;
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    if !span.is_finite() {
        return None;
    }
    if span <= mag * 1e-9 || span < 1e-290 {
        let mid = lo / 2.0 + hi / 2.0;
        let d = if mid.abs() > 1e-290 {
            mid.abs() * 0.1
        } else {
            1.0
        };
        return Some((mid - d, mid + d));
    }
    let (a, b) = (lo - span * margin, hi + span * margin);
    if a.is_finite() && b.is_finite() && (b - a).is_finite() {
        Some((a, b))
    } else {
        Some((lo, hi))
    }
}

/// Liang–Barsky: the part of segment a→b inside the rectangle, if any.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    if !dx.is_finite() || !dy.is_finite() {
        return None;
    }
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Clip a polyline to the rectangle; returns the pieces inside and isolated points.
fn clip_polyline(
    pts: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> (Vec<Polyline>, Vec<(f64, f64)>) {
    let inside = |p: (f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
    if pts.len() == 1 {
        return (
            Vec::new(),
            pts.iter().copied().filter(|&p| inside(p)).collect(),
        );
    }
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], xr, yr) {
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
            Some((c, d)) => {
                if cur.last() != Some(&c) {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(c);
                }
                cur.push(d);
                if d != w[1] {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    (out, Vec::new())
}

/// Reduce a polyline with more points than `buckets` pixel columns to the first, lowest,
/// highest and last point of each column, which keeps its drawn envelope. Only applied
/// where x never decreases.
fn decimate(pts: Vec<(f64, f64)>, xr: (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
    if pts.len() <= 4 * buckets || pts.windows(2).any(|w| w[1].0 < w[0].0) {
        return pts;
    }
    let width = (xr.1 - xr.0) / buckets as f64;
    let col = |x: f64| ((x - xr.0) / width).floor() as i64;
    let mut out = Vec::with_capacity(4 * buckets + 4);
    let mut i = 0;
    while i < pts.len() {
        let c = col(pts[i].0);
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < pts.len() && col(pts[j].0) == c {
            if pts[j].1 < pts[lo].1 {
                lo = j;
            }
            if pts[j].1 > pts[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut idx = [i, lo, hi, j - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(pts[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

fn is_degrees(label: &str) -> bool {
    matches!(split_unit(label).1.trim(), "deg" | "°")
}

fn plan_figure(fig: &Figure) -> Result<FigurePlan, PlotError> {
    let first = &fig.panels[0];
    let shared = fig
        .panels
        .iter()
        .all(|p| p.x_label == first.x_label && p.log_x == first.log_x);
    let panel_runs: Vec<Vec<Vec<Polyline>>> = fig
        .panels
        .iter()
        .map(|p| p.series.iter().map(|s| runs(s, p.log_x)).collect())
        .collect();
    let x_extent =
        |runs: &Vec<Vec<Vec<(f64, f64)>>>| extent(runs.iter().flatten().flatten().map(|p| p.0));
    let shared_x = if shared {
        panel_runs
            .iter()
            .filter_map(x_extent)
            .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
    } else {
        None
    };
    let n = fig.panels.len();
    let mut panels = Vec::with_capacity(n);
    for (i, (panel, runs)) in fig.panels.iter().zip(&panel_runs).enumerate() {
        let bad = |reason: &str| PlotError::BadRange {
            panel: i,
            reason: reason.to_string(),
        };
        let xe = if shared { shared_x } else { x_extent(runs) };
        let ye = extent(runs.iter().flatten().flatten().map(|p| p.1));
        let empty = ye.is_none();
        let (xlo, xhi) = match xe {
            Some((a, b)) => pad_range(a, b, 0.0).ok_or_else(|| bad("x values overflow"))?,
            None if panel.log_x => (0.0, 1.0),
            None => (0.0, 1.0),
        };
        let y_auto = !matches!(panel.y_range, Some((a, b)) if a.is_finite() && b.is_finite());
        let (ylo, yhi) = match (panel.y_range, ye) {
            (Some((a, b)), _) if a.is_finite() && b.is_finite() => {
                pad_range(a, b, 0.0).ok_or_else(|| bad("y range overflows"))?
            }
            (_, Some((a, b))) => pad_range(a, b, 0.05).ok_or_else(|| bad("y values overflow"))?,
            _ => (0.0, 1.0),
        };
        let h_share = 1.0 / n as f64;
        let y_target = ((8.0 * h_share * 1.6).round() as usize).clamp(3, 8);
        let x_ticks = if panel.log_x {
            log_ticks(xlo, xhi, 10)
        } else {
            linear_ticks(xlo, xhi, 8, false)
        };
        let y_ticks = linear_ticks(ylo, yhi, y_target, is_degrees(&panel.y_label));
        let buckets = 2 * fig.width as usize;
        let series = panel
            .series
            .iter()
            .zip(runs)
            .map(|(s, rs)| {
                let mut lines = Vec::new();
                let mut dots = Vec::new();
                for r in rs {
                    let (ls, ds) = clip_polyline(r, (xlo, xhi), (ylo, yhi));
                    lines.extend(ls.into_iter().map(|l| decimate(l, (xlo, xhi), buckets)));
                    dots.extend(ds);
                }
                SeriesPlan {
                    label: s.label.clone(),
                    style: s.style,
                    lines,
                    dots,
                }
            })
            .collect();
        let markers = panel
            .markers
            .iter()
            .filter_map(|m| {
                let x = if panel.log_x {
                    if m.x > 0.0 {
                        m.x.log10()
                    } else {
                        f64::NAN
                    }
                } else {
                    m.x
                };
                (x.is_finite() && x >= xlo && x <= xhi).then(|| (x, m.label.clone()))
            })
            .collect();
        let last = i + 1 == n;
        panels.push(PanelPlan {
            x: AxisPlan {
                lo: xlo,
                hi: xhi,
                ticks: x_ticks,
                target: 8,
                degrees: false,
                auto: false,
            },
            y: AxisPlan {
                lo: ylo,
                hi: yhi,
                ticks: y_ticks,
                target: y_target,
                degrees: is_degrees(&panel.y_label),
                auto: y_auto,
            },
            series,
            markers,
            empty,
            show_x_ticks: !shared || last,
            show_x_label: !shared || last,
        });
    }
    Ok(FigurePlan { panels })
}

// ---------------------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------------------

/// A linear plotters coordinate over axis space whose grid lines are exactly our ticks.
struct TickedAxis {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickedAxis {
    fn new(a: &AxisPlan) -> Self {
        TickedAxis {
            lo: a.lo,
            hi: a.hi,
            major: a.ticks.major.iter().map(|t| t.0).collect(),
            minor: a.ticks.minor.clone(),
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + t * (limit.1 - limit.0) as f64;
        // Clipping keeps drawn points inside; the clamp only guards the conversion.
        px.round().clamp(-1e7, 1e7) as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Pixel sizes, scaled with the image.
struct Sizes {
    pad: i32,
    title: f64,
    panel_title: f64,
    tick: f64,
    axis: f64,
    legend: f64,
    line: u32,
    grid: u32,
    frame: u32,
    tick_len: i32,
    gap: i32,
}

impl Sizes {
    fn for_size((w, h): (u32, u32)) -> Self {
        let s = (w as f64 / DEFAULT_WIDTH as f64)
            .min(h as f64 / DEFAULT_HEIGHT as f64)
            .max(0.25);
        let px = |v: f64| (v * s).round().max(1.0);
        Sizes {
            pad: px(24.0) as i32,
            title: px(42.0),
            panel_title: px(32.0),
            tick: px(28.0),
            axis: px(31.0),
            legend: px(27.0),
            line: px(3.0) as u32,
            grid: px(1.0) as u32,
            frame: px(2.0) as u32,
            tick_len: px(9.0) as i32,
            gap: px(22.0) as i32,
        }
    }
}

fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> i32 {
    area.estimate_text_size(text, &font(size))
        .map(|(w, _)| w as i32)
        .unwrap_or((text.chars().count() as f64 * size * 0.6) as i32)
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    plan: &FigurePlan,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let z = Sizes::for_size(size);
    root.fill(&WHITE).map_err(draw_err)?;
    let (w, h) = (size.0 as i32, size.1 as i32);

    let mut top = z.pad;
    if !fig.title.trim().is_empty() {
        root.draw(&Text::new(
            fig.title.clone(),
            (w / 2, z.pad),
            font(z.title).pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(draw_err)?;
        top += (z.title * 1.45) as i32;
    }

    // One y label area for all panels so that their plot frames line up.
    let widest_tick = plan
        .panels
        .iter()
        .flat_map(|p| p.y.ticks.major.iter())
        .map(|(_, l)| text_width(root, l, z.tick))
        .max()
        .unwrap_or(0);
    let y_area = widest_tick + z.tick_len + (z.axis * 1.9) as i32;

    let x_area_full = z.tick_len + (z.tick * 1.3) as i32 + (z.axis * 1.5) as i32;
    let x_area_bare = z.tick_len + 4;
    let overhead: Vec<i32> = fig
        .panels
        .iter()
        .zip(&plan.panels)
        .map(|(p, pp)| {
            let caption = if p.title.is_some() {
                (z.panel_title * 1.5) as i32
            } else {
                z.gap / 2
            };
            caption
                + if pp.show_x_label {
                    x_area_full
                } else {
                    x_area_bare
                }
        })
        .collect();
    let n = fig.panels.len() as i32;
    let avail = h - top - z.pad - (n - 1) * z.gap - overhead.iter().sum::<i32>();
    let plot_h = (avail / n).max(20);

    let mut y = top;
    for (i, (panel, pp)) in fig.panels.iter().zip(&plan.panels).enumerate() {
        let ph = plot_h + overhead[i];
        let area = root
            .clone()
            .shrink((z.pad, y), ((w - 2 * z.pad).max(10), ph.max(10)));
        draw_panel(&area, panel, pp, &z, y_area, x_area_full, x_area_bare)?;
        y += ph + z.gap;
    }
    Ok(())
}

fn shape(style: LineStyle, width: u32) -> ShapeStyle {
    PALETTE[style.color % PALETTE.len()].stroke_width(width)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    pp: &PanelPlan,
    z: &Sizes,
    y_area: i32,
    x_area_full: i32,
    x_area_bare: i32,
) -> Result<(), PlotError> {
    let (aw, ah) = area.dim_in_pixel();
    let top = match &panel.title {
        Some(t) => {
            area.draw(&Text::new(
                t.clone(),
                (aw as i32 / 2, 0),
                font(z.panel_title).pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(draw_err)?;
            (z.panel_title * 1.5) as i32
        }
        None => z.gap / 2,
    };
    let x_area = if pp.show_x_label {
        x_area_full
    } else {
        x_area_bare
    };
    // The plotting rectangle, known before the chart is built.
    let pw = (aw as i32 - y_area - z.pad).max(1);
    let ph = (ah as i32 - top - x_area).max(1);

    // Legend: size as plotters lays it out, corner with the least data under it; when
    // every corner is covered and the y range is automatic, raise the top of the range
    // so the legend sits above the data.
    let legend_margin = (z.legend * 0.45) as i32;
    let legend_sample = (z.legend * 2.6) as i32;
    let inset = (z.legend * 0.5) as i32;
    let mut pp = pp.clone();
    let mut legend_at = None;
    if pp.series.len() > 1 {
        let style = font(z.legend);
        let mut text = MultiLineText::<_, &str>::new((0, 0), &style);
        for s in &pp.series {
            text.push_line(s.label.as_str());
        }
        let (tw, th) = text
            .estimate_dimension()
            .map_err(|e| PlotError::Draw(format!("{e:?}")))?;
        let (lw, lh) = (
            tw + legend_sample + 2 * legend_margin,
            th + 2 * legend_margin,
        );
        let fw = (lw + 2 * inset) as f64 / pw as f64;
        let fh = (lh + 2 * inset) as f64 / ph as f64;
        let (mut corner, hits) = legend_corner(&pp, fw, fh);
        if hits > 0 && pp.y.auto && fh < 0.5 {
            let hi = pp.y.lo + (pp.y.hi - pp.y.lo) / (1.0 - fh);
            if hi.is_finite() {
                pp.y.hi = hi;
                pp.y.ticks = linear_ticks(pp.y.lo, hi, pp.y.target, pp.y.degrees);
                corner = 0;
            }
        }
        let (x, y) = match corner {
            0 => (pw - lw - inset, inset),
            1 => (inset, inset),
            2 => (pw - lw - inset, ph - lh - inset),
            _ => (inset, ph - lh - inset),
        };
        legend_at = Some(SeriesLabelPosition::Coordinate(x, y));
    }
    let pp = &pp;

    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(top)
        .margin_right(z.pad)
        .y_label_area_size(y_area)
        .x_label_area_size(x_area);
    let mut chart = builder
        .build_cartesian_2d(TickedAxis::new(&pp.x), TickedAxis::new(&pp.y))
        .map_err(draw_err)?;

    let lookup = |ticks: &Ticks, v: f64| -> String {
        ticks
            .major
            .iter()
            .find(|(p, _)| (p - v).abs() <= 1e-9 * (1.0 + v.abs()))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    };
    let show_x = pp.show_x_ticks;
    let xfmt = |v: &f64| {
        if show_x {
            lookup(&pp.x.ticks, *v)
        } else {
            String::new()
        }
    };
    let yfmt = |v: &f64| lookup(&pp.y.ticks, *v);
    let frame = RGBColor(40, 40, 40);
    let mut mesh = chart.configure_mesh();
    mesh.bold_line_style(RGBColor(200, 200, 200).stroke_width(z.grid))
        .light_line_style(RGBColor(234, 234, 234).stroke_width(z.grid))
        .axis_style(frame.stroke_width(z.frame))
        .set_all_tick_mark_size(z.tick_len)
        .x_labels(1000)
        .y_labels(1000)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(font(z.tick))
        .axis_desc_style(font(z.axis))
        .y_desc(panel.y_label.clone());
    if pp.show_x_label {
        mesh.x_desc(panel.x_label.clone());
    }
    mesh.draw().map_err(draw_err)?;

    // Marker lines under the data.
    let marker_style = RGBColor(90, 90, 90).stroke_width(z.frame);
    for (x, label) in &pp.markers {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(*x, pp.y.lo), (*x, pp.y.hi)],
                (z.tick * 0.5) as i32,
                (z.tick * 0.3) as i32,
                marker_style,
            )))
            .map_err(draw_err)?;
        if !label.is_empty() {
            let right_half = (x - pp.x.lo) / (pp.x.hi - pp.x.lo) > 0.75;
            let off = (z.tick * 0.35) as i32;
            let (dx, anchor) = if right_half {
                (-off, HPos::Right)
            } else {
                (off, HPos::Left)
            };
            let style = font(z.legend)
                .color(&RGBColor(60, 60, 60))
                .pos(Pos::new(anchor, VPos::Top));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((*x, pp.y.hi)) + Text::new(label.clone(), (dx, off), style),
                ))
                .map_err(draw_err)?;
        }
    }

    let lw = z.line;
    for s in &pp.series {
        let st = shape(s.style, lw);
        let dash = (lw * 6) as i32;
        let gap = (lw * 3) as i32;
        let dot = lw as i32;
        let dot_gap = (lw * 3) as i32;
        let legend = pp.series.len() > 1;
        let len = (z.legend * 2.2) as i32;
        let mut lines: Vec<&Vec<(f64, f64)>> = s.lines.iter().collect();
        let empty = Vec::new();
        if lines.is_empty() {
            lines.push(&empty);
        }
        for (k, line) in lines.into_iter().enumerate() {
            let pts = line.clone();
            let anno = match s.style.dash {
                Dash::Solid => chart.draw_series(std::iter::once(PathElement::new(pts, st))),
                Dash::Dashed => {
                    chart.draw_series(std::iter::once(DashedPathElement::new(pts, dash, gap, st)))
                }
                Dash::Dotted => chart.draw_series(std::iter::once(DashedPathElement::new(
                    pts, dot, dot_gap, st,
                ))),
            }
            .map_err(draw_err)?;
            if k == 0 && legend {
                anno.label(s.label.clone());
                match s.style.dash {
                    Dash::Solid => {
                        anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + len, y)], st));
                    }
                    Dash::Dashed => {
                        anno.legend(move |(x, y)| {
                            DashedPathElement::new(vec![(x, y), (x + len, y)], dash, gap, st)
                        });
                    }
                    Dash::Dotted => {
                        anno.legend(move |(x, y)| {
                            DashedPathElement::new(vec![(x, y), (x + len, y)], dot, dot_gap, st)
                        });
                    }
                }
            }
        }
        if !s.dots.is_empty() {
            let filled = PALETTE[s.style.color % PALETTE.len()].filled();
            chart
                .draw_series(
                    s.dots
                        .iter()
                        .map(|&p| Circle::new(p, (lw as i32 + 1).max(2), filled)),
                )
                .map_err(draw_err)?;
        }
    }

    if pp.empty {
        let xc = pp.x.lo / 2.0 + pp.x.hi / 2.0;
        let yc = pp.y.lo / 2.0 + pp.y.hi / 2.0;
        chart
            .draw_series(std::iter::once(Text::new(
                "no data",
                (xc, yc),
                font(z.axis)
                    .color(&RGBColor(120, 120, 120))
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(draw_err)?;
    }

    // Frame on all four sides.
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![
                (pp.x.lo, pp.y.lo),
                (pp.x.hi, pp.y.lo),
                (pp.x.hi, pp.y.hi),
                (pp.x.lo, pp.y.hi),
                (pp.x.lo, pp.y.lo),
            ],
            frame.stroke_width(z.frame),
        )))
        .map_err(draw_err)?;

    if let Some(position) = legend_at {
        chart
            .configure_series_labels()
            .position(position)
            .margin(legend_margin)
            .legend_area_size(legend_sample)
            .label_font(font(z.legend))
            .background_style(WHITE.mix(0.92))
            .border_style(RGBColor(150, 150, 150))
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The corner (0 upper right, 1 upper left, 2 lower right, 3 lower left) whose box of
/// `fw` x `fh` (fractions of the plot) covers the least of the drawn data, and how much
/// data it covers (in samples along the lines).
fn legend_corner(pp: &PanelPlan, fw: f64, fh: f64) -> (usize, usize) {
    let corners = [
        (1.0 - fw, 1.0, 1.0 - fh, 1.0),
        (0.0, fw, 1.0 - fh, 1.0),
        (1.0 - fw, 1.0, 0.0, fh),
        (0.0, fw, 0.0, fh),
    ];
    let mut hits = [0usize; 4];
    let nx = |x: f64| (x - pp.x.lo) / (pp.x.hi - pp.x.lo);
    let ny = |y: f64| (y - pp.y.lo) / (pp.y.hi - pp.y.lo);
    let mut count = |u: f64, v: f64| {
        for (k, c) in corners.iter().enumerate() {
            if u >= c.0 && u <= c.1 && v >= c.2 && v <= c.3 {
                hits[k] += 1;
            }
        }
    };
    for s in &pp.series {
        for line in &s.lines {
            for seg in line.windows(2) {
                let (a, b) = (seg[0], seg[1]);
                let (ua, va, ub, vb) = (nx(a.0), ny(a.1), nx(b.0), ny(b.1));
                let steps = (((ub - ua).abs() + (vb - va).abs()) * 100.0)
                    .ceil()
                    .clamp(1.0, 100.0) as usize;
                for k in 0..steps {
                    let t = k as f64 / steps as f64;
                    count(ua + t * (ub - ua), va + t * (vb - va));
                }
            }
            if let Some(&p) = line.last() {
                count(nx(p.0), ny(p.1));
            }
        }
        for &p in &s.dots {
            count(nx(p.0), ny(p.1));
        }
    }
    let best = (0..4).min_by_key(|&k| hits[k]).unwrap_or(0);
    (best, hits[best])
}

// ---------------------------------------------------------------------------------------
// Builders
// ---------------------------------------------------------------------------------------

pub(crate) fn scaled(v: &[f64], factor: f64) -> Vec<f64> {
    v.iter().map(|x| x * factor).collect()
}

/// Bode diagram (paper figure 5): magnitude (dB) over phase (deg) versus frequency (Hz)
/// on a logarithmic axis with decade and 2…9 grid lines. Each marker `(f, label)` draws a
/// vertical dashed line at `f` Hz in both panels, labelled in the top one (for example
/// `(f_v, "ω_V")`). Non-positive frequencies are skipped.
pub fn bode(
    title: &str,
    f_hz: &[f64],
    mag_db: &[f64],
    phase_deg: &[f64],
    markers: &[(f64, &str)],
) -> Figure {
    let x_label = "frequency f (Hz)";
    let mut mag = Panel::new(x_label, "magnitude (dB)");
    mag.log_x = true;
    mag.series.push(Series::new(
        "magnitude",
        f_hz.to_vec(),
        mag_db.to_vec(),
        LineStyle::solid(0),
    ));
    let mut phase = Panel::new(x_label, "phase (deg)");
    phase.log_x = true;
    phase.series.push(Series::new(
        "phase",
        f_hz.to_vec(),
        phase_deg.to_vec(),
        LineStyle::solid(1),
    ));
    for &(f, label) in markers {
        mag.markers.push(Marker {
            x: f,
            label: label.to_string(),
        });
        phase.markers.push(Marker {
            x: f,
            label: String::new(),
        });
    }
    Figure {
        panels: vec![mag, phase],
        ..Figure::new(title)
    }
}

/// One group of points for [`sweep`]: `(legend label, x values, y values)`.
pub type SweepGroup = (String, Vec<f64>, Vec<f64>);

/// A metric of a parameter sweep against one varied parameter: one panel with
/// `y_label` over `x_label` (each `"name (unit)"`, the unit rescaled with
/// [`auto_scale`]). Each group (e.g. one value of another varied parameter) is a line
/// through its points sorted by x, or, with `scatter` (Monte Carlo samples), unconnected
/// dots. Points with a non-finite coordinate (a failed run) are left out.
pub fn sweep(
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: Vec<SweepGroup>,
    scatter: bool,
) -> Figure {
    let (xn, xu) = split_unit(x_label);
    let (yn, yu) = split_unit(y_label);
    let all_x: Vec<f64> = groups.iter().flat_map(|g| g.1.iter().copied()).collect();
    let all_y: Vec<f64> = groups.iter().flat_map(|g| g.2.iter().copied()).collect();
    let (xf, xu) = auto_scale(xu, &all_x);
    let (yf, yu) = auto_scale(yu, &all_y);
    let mut panel = Panel::new(join_unit(xn, &xu), join_unit(yn, &yu));
    for (i, (label, x, y)) in groups.into_iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = x
            .iter()
            .zip(&y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (a * xf, b * yf))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (xs, ys): (Vec<f64>, Vec<f64>) = if scatter {
            // A NaN between two points breaks the line: each point is drawn as a dot.
            pts.iter()
                .flat_map(|&(a, b)| [(a, b), (f64::NAN, f64::NAN)])
                .unzip()
        } else {
            pts.into_iter().unzip()
        };
        let style = if scatter {
            LineStyle::solid(i)
        } else {
            LineStyle::nth(i)
        };
        panel.series.push(Series::new(label, xs, ys, style));
    }
    Figure {
        panels: vec![panel],
        ..Figure::new(title)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("powerbond-plot-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// PNG signature and IHDR size.
    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 33, "PNG too short");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    fn write_both(fig: &Figure, name: &str) -> (Vec<u8>, String) {
        let dir = tmp_dir(name);
        let png_path = dir.join(format!("{name}.png"));
        let svg_path = dir.join(format!("{name}.svg"));
        write_png(fig, &png_path).unwrap();
        write_svg(fig, &svg_path).unwrap();
        let png = std::fs::read(&png_path).unwrap();
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        if let Ok(out) = std::env::var("PLOT_SAMPLES") {
            let out = PathBuf::from(out);
            std::fs::create_dir_all(&out).unwrap();
            std::fs::copy(&png_path, out.join(format!("{name}.png"))).unwrap();
            std::fs::copy(&svg_path, out.join(format!("{name}.svg"))).unwrap();
        }
        let _ = std::fs::remove_dir_all(&dir);
        (png, svg)
    }

    /// The text contents of the SVG's `<text>` elements.
    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..];
                Some(body[..body.find("</text>")?].trim().to_string())
            })
            .collect()
    }

    fn svg_has(svg: &str, text: &str) {
        let texts = svg_texts(svg);
        assert!(
            texts.iter().any(|t| t == text),
            "SVG lacks text {text:?}; it has {texts:?}"
        );
    }

    fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect()
    }

    #[test]
    fn tracking_png_and_svg() {
        let t = linspace(0.0, 2.0, 2001);
        let r: Vec<f64> = t
            .iter()
            .map(|&t| if t < 0.2 { 0.0 } else { 0.02 })
            .collect();
        let x: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.2 {
                    0.0
                } else {
                    let s = t - 0.2;
                    0.02 * (1.0 - (-s / 0.05).exp() * (s * 40.0).cos())
                }
            })
            .collect();
        let u: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.2 {
                    0.0
                } else {
                    (0.9 * (-(t - 0.2) / 0.04).exp()).clamp(-1.0, 1.0)
                }
            })
            .collect();
        let sig = |name, unit, values| Signal { name, unit, values };
        let fig = tracking(
            "Position step response",
            &t,
            sig("x", "m", &x),
            Some(sig("r", "m", &r)),
            Some(sig("u", "", &u)),
            true,
        );
        assert_eq!(fig.panels.len(), 3);
        let (png, svg) = write_both(&fig, "tracking");
        assert_eq!(png_size(&png), (DEFAULT_WIDTH, 1350));
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains(r#"width="1600""#) && svg.contains(r#"height="1350""#));
        // labels from the units: m is a position, rescaled to mm
        svg_has(&svg, "position (mm)");
        svg_has(&svg, "error r - x (mm)");
        svg_has(&svg, "u");
        svg_has(&svg, "time t (s)");
        svg_has(&svg, "Position step response");
        // the error panel is reference - response, in the response's scale
        let e = &fig.panels[1].series[0];
        for k in [0, 500, 1000, 2000] {
            assert!((e.y[k] - (r[k] - x[k]) * 1e3).abs() < 1e-9, "{k}");
        }
    }

    #[test]
    fn bode_png_and_svg() {
        let f: Vec<f64> = (0..400)
            .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 399.0))
            .collect();
        let wn = 2.0 * std::f64::consts::PI * 35.0;
        let zeta = 0.2;
        let (mut mag, mut ph) = (Vec::new(), Vec::new());
        for &fi in &f {
            let w = 2.0 * std::f64::consts::PI * fi;
            let re = 1.0 - (w / wn).powi(2);
            let im = 2.0 * zeta * w / wn;
            // Integrator times second-order lag.
            let m = 1.0 / ((w / 10.0) * (re * re + im * im).sqrt());
            mag.push(20.0 * m.log10());
            ph.push(-90.0 - im.atan2(re).to_degrees());
        }
        let fig = bode(
            "Valve-cylinder open loop",
            &f,
            &mag,
            &ph,
            &[(35.0, "ω_V = 35 Hz")],
        );
        let (png, svg) = write_both(&fig, "bode");
        assert_eq!(png_size(&png), (1600, 1000));
        svg_has(&svg, "magnitude (dB)");
        svg_has(&svg, "phase (deg)");
        svg_has(&svg, "frequency f (Hz)");
        svg_has(&svg, "ω_V = 35 Hz");
        // Decade tick labels on the log axis.
        svg_has(&svg, "0.1");
        svg_has(&svg, "1000");
    }

    #[test]
    fn time_panels_group_by_unit() {
        let t = linspace(0.0, 0.05, 501);
        let p1: Vec<f64> = t.iter().map(|&t| 1e7 + 5e6 * (t * 300.0).sin()).collect();
        let p2: Vec<f64> = t.iter().map(|&t| 8e6 - 3e6 * (t * 300.0).cos()).collect();
        let q: Vec<f64> = t.iter().map(|&t| 1e-4 * (t * 200.0).sin()).collect();
        let v: Vec<f64> = t.iter().map(|&t| 0.03 * t).collect();
        let sig = |name, unit, values| Signal { name, unit, values };
        let fig = time_panels(
            "Chamber pressures",
            &t,
            &[
                sig("p_A", "Pa", &p1),
                sig("Q_A", "m^3/s", &q),
                sig("p_B", "Pa", &p2),
                // a column called x that is a voltage
                sig("x", "V", &v),
            ],
        );
        assert_eq!(fig.panels.len(), 3);
        assert_eq!(fig.panels[0].series.len(), 2);
        let (png, svg) = write_both(&fig, "time_panels");
        assert_eq!(png_size(&png), (1600, 1350));
        svg_has(&svg, "pressure (MPa)");
        svg_has(&svg, "flow Q_A (L/min)");
        svg_has(&svg, "voltage x (mV)");
        svg_has(&svg, "time t (ms)");
        svg_has(&svg, "p_A");
        svg_has(&svg, "p_B");
    }

    #[test]
    fn odd_data_never_panics() {
        let nan = f64::NAN;
        let sig = |name, unit, values| Signal { name, unit, values };
        let c = vec![1e5; 3];
        let z = vec![0.0; 3];
        let cases: Vec<(&str, Figure)> = vec![
            (
                "empty",
                tracking("empty", &[], sig("x", "m", &[]), None, None, false),
            ),
            (
                "nan",
                tracking(
                    "nan",
                    &[0.0, 1.0, 2.0, 3.0, 4.0],
                    sig("x", "m", &[0.0, nan, 1.0, 2.0, nan]),
                    Some(sig("r", "m", &[nan, nan, nan, nan, nan])),
                    Some(sig("u", "", &[nan, nan, nan, nan, nan])),
                    true,
                ),
            ),
            (
                "constant",
                time_panels(
                    "constant",
                    &[0.0, 1.0, 2.0],
                    &[sig("c", "Pa", &c), sig("z", "", &z)],
                ),
            ),
            (
                "huge",
                time_panels(
                    "huge",
                    &[0.0, 1.0, 2.0],
                    &[sig("e", "J", &[-1e300, 1e300, 1e307])],
                ),
            ),
            (
                "tiny",
                time_panels(
                    "tiny",
                    &[0.0, 1e-12, 2e-12],
                    &[sig("y", "", &[1e-300, 3e-300, 2e-300])],
                ),
            ),
            (
                "mismatched",
                time_panels(
                    "mismatched",
                    &[0.0, 1.0, 2.0, 3.0],
                    &[sig("y", "kg m^-5", &[1.0, 2.0])],
                ),
            ),
            (
                "bode-nonpositive",
                bode(
                    "b",
                    &[-1.0, 0.0, 5.0],
                    &[1.0, 2.0, 3.0],
                    &[0.0, nan, -90.0],
                    &[(0.0, "x")],
                ),
            ),
            ("bode-empty", bode("b", &[], &[], &[], &[(10.0, "m")])),
        ];
        for (name, fig) in cases {
            let png = render_png(&fig).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(png_size(&png), (1600, fig.height), "{name}");
            let svg = render_svg(&fig).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(svg.contains("</svg>"), "{name}");
        }
        // Overflowing ranges and impossible figures: clean errors.
        let mut p = Panel::new("x", "y");
        p.series.push(Series::new(
            "s",
            vec![0.0, 1.0],
            vec![-f64::MAX, f64::MAX],
            LineStyle::solid(0),
        ));
        let fig = Figure {
            panels: vec![p],
            ..Figure::new("overflow")
        };
        assert!(matches!(render_png(&fig), Err(PlotError::BadRange { .. })));
        assert!(matches!(
            render_svg(&Figure::new("none")),
            Err(PlotError::NoPanels)
        ));
        let mut tiny = fig_ok();
        tiny.width = 10;
        assert!(matches!(render_png(&tiny), Err(PlotError::BadSize { .. })));
        let err = write_png(&fig_ok(), Path::new("/nonexistent-dir/x.png")).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err}");
    }

    fn fig_ok() -> Figure {
        let s = Signal {
            name: "x",
            unit: "m",
            values: &[0.0, 1.0],
        };
        time_panels("t", &[0.0, 1.0], &[s])
    }

    #[test]
    fn y_range_clips_and_inverted_range_is_accepted() {
        let mut p = Panel::new("x (-)", "y (-)");
        p.y_range = Some((1.0, -1.0));
        p.series.push(Series::new(
            "a",
            linspace(0.0, 1.0, 50),
            linspace(-5.0, 5.0, 50),
            LineStyle::solid(0),
        ));
        let plan = plan_figure(&Figure {
            panels: vec![p],
            ..Figure::new("")
        })
        .unwrap();
        let pp = &plan.panels[0];
        assert_eq!((pp.y.lo, pp.y.hi), (-1.0, 1.0));
        for line in &pp.series[0].lines {
            for &(_, y) in line {
                assert!((-1.0..=1.0).contains(&y));
            }
        }
    }

    #[test]
    fn auto_scale_picks_si_prefixes() {
        assert_eq!(auto_scale("m", &[0.0, 0.05]), (1e3, "mm".to_string()));
        assert_eq!(auto_scale("m", &[0.3]), (1.0, "m".to_string()));
        assert_eq!(auto_scale("m", &[2.5]), (1.0, "m".to_string()));
        assert_eq!(auto_scale("Pa", &[1e7, 3.5e7]), (1e-6, "MPa".to_string()));
        assert_eq!(auto_scale("Pa", &[2e5]), (1e-3, "kPa".to_string()));
        assert_eq!(auto_scale("Pa", &[1e8]), (1e-6, "MPa".to_string()));
        assert_eq!(auto_scale("s", &[0.0, 0.05]), (1e3, "ms".to_string()));
        assert_eq!(auto_scale("s", &[0.0, 5e4]), (1.0, "s".to_string()));
        assert_eq!(auto_scale("m/s", &[0.02]), (1e3, "mm/s".to_string()));
        assert_eq!(auto_scale("m", &[2e-5]), (1e6, "µm".to_string()));
        assert_eq!(auto_scale("m^3/s", &[1e-4]), (6e4, "L/min".to_string()));
        assert_eq!(auto_scale("-", &[1e-7]), (1.0, "-".to_string()));
        assert_eq!(auto_scale("dB", &[1e5]), (1.0, "dB".to_string()));
        assert_eq!(auto_scale("kg/s", &[3e-4]), (1e4, "10⁻⁴ kg/s".to_string()));
        assert_eq!(auto_scale("Pa", &[f64::NAN]), (1.0, "Pa".to_string()));
        assert_eq!(auto_scale("Pa", &[]), (1.0, "Pa".to_string()));
    }

    #[test]
    fn tick_labels_are_clean() {
        let t = linear_ticks(0.0, 0.9, 5, false);
        let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
        assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8"]);
        let t = linear_ticks(-0.35, 0.35, 6, false);
        let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
        assert_eq!(labels, ["−0.3", "−0.2", "−0.1", "0", "0.1", "0.2", "0.3"]);
        let t = linear_ticks(0.0, 3e7, 6, false);
        assert_eq!(t.major[1].1, "0.5×10⁷");
        let t = linear_ticks(-200.0, 0.0, 5, true);
        let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
        assert_eq!(labels, ["−180", "−135", "−90", "−45", "0"]);
        let t = log_ticks(-1.0, 3.0, 10);
        let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
        assert_eq!(labels, ["0.1", "1", "10", "100", "1000"]);
        assert_eq!(t.minor.len(), 4 * 8);
        let t = log_ticks(1.0, 1.5, 10);
        let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
        assert_eq!(labels, ["10", "20", "30"]);
    }
}
