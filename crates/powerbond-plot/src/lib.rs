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
//! Files: this one holds the figure model ([`Figure`], [`Panel`], [`Series`], styles,
//! [`PlotError`]); `figures.rs` the generic builders from results and experiments,
//! `builders.rs` the Bode and sweep figures, `sweep_table.rs` the figures of a sweep
//! table (labels, units and groups from its header), `ticks.rs` unit prefixes and ticks,
//! `plan.rs` the backend-independent plan (ranges, clipping, decimation), `draw.rs` the
//! plotters drawing, `output.rs` PNG/SVG rendering and writing.

mod figures;
mod sweep_table;
mod tables;
pub use figures::{
    csv_figure, experiment_figure, experiment_figures, quantity_name, result_panels, signal_panels,
    time_panels, tracking, Signal,
};
pub use sweep_table::{sweep_figure_stem, sweep_plot_pairs, sweep_table_figure};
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

/// The I/O error of [`PlotError::Io`] is part of the message, so it is not also given as
/// the `source` (a chain printer such as anyhow's `{:#}` would repeat it).
impl std::error::Error for PlotError {}

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Draw(e.to_string())
}

mod builders;
mod draw;
mod output;
mod plan;
#[cfg(test)]
mod tests;
mod ticks;

pub use builders::{bode, sweep, SweepGroup};
pub use output::{render_png, render_svg, write_png, write_svg};
pub use ticks::auto_scale;
#[allow(unused_imports)]
use {builders::*, draw::*, output::*, plan::*, ticks::*};
