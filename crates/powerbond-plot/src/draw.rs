//! Drawing a planned figure with plotters: frames, grid, ticks, labels, legends, lines.

use super::*;

/// A linear plotters coordinate over axis space whose grid lines are exactly our ticks.
pub(crate) struct TickedAxis {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) major: Vec<f64>,
    pub(crate) minor: Vec<f64>,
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
pub(crate) struct Sizes {
    pub(crate) pad: i32,
    pub(crate) title: f64,
    pub(crate) panel_title: f64,
    pub(crate) tick: f64,
    pub(crate) axis: f64,
    pub(crate) legend: f64,
    pub(crate) line: u32,
    pub(crate) grid: u32,
    pub(crate) frame: u32,
    pub(crate) tick_len: i32,
    pub(crate) gap: i32,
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

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

pub(crate) fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> i32 {
    area.estimate_text_size(text, &font(size))
        .map(|(w, _)| w as i32)
        .unwrap_or((text.chars().count() as f64 * size * 0.6) as i32)
}

pub(crate) fn draw_figure<DB: DrawingBackend>(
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

pub(crate) fn shape(style: LineStyle, width: u32) -> ShapeStyle {
    PALETTE[style.color % PALETTE.len()].stroke_width(width)
}

pub(crate) fn draw_panel<DB: DrawingBackend>(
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
pub(crate) fn legend_corner(pp: &PanelPlan, fw: f64, fh: f64) -> (usize, usize) {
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
