//! Planning a figure before drawing (backend independent): axis ranges, ticks, clipped
//! and decimated polylines.

use super::*;

/// Points of one unbroken line, in axis space.
pub(crate) type Polyline = Vec<(f64, f64)>;

#[derive(Debug, Clone)]
pub(crate) struct AxisPlan {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) ticks: Ticks,
    /// Number of labels aimed at.
    pub(crate) target: usize,
    /// Degree-friendly steps.
    pub(crate) degrees: bool,
    /// The range came from the data (may be widened to make room for a legend).
    pub(crate) auto: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct SeriesPlan {
    pub(crate) label: String,
    pub(crate) style: LineStyle,
    /// Clipped polylines in axis space.
    pub(crate) lines: Vec<Vec<(f64, f64)>>,
    /// Isolated points (a finite point between gaps).
    pub(crate) dots: Vec<(f64, f64)>,
}

#[derive(Debug, Clone)]
pub(crate) struct PanelPlan {
    pub(crate) x: AxisPlan,
    pub(crate) y: AxisPlan,
    pub(crate) series: Vec<SeriesPlan>,
    pub(crate) markers: Vec<(f64, String)>,
    pub(crate) empty: bool,
    pub(crate) show_x_ticks: bool,
    pub(crate) show_x_label: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct FigurePlan {
    pub(crate) panels: Vec<PanelPlan>,
}

/// Finite points of a series in axis space, split at gaps.
pub(crate) fn runs(s: &Series, log_x: bool) -> Vec<Vec<(f64, f64)>> {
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
pub(crate) fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

/// Widen a degenerate (constant or nearly so) range; `None` if it is not finite.
pub(crate) fn pad_range(lo: f64, hi: f64, margin: f64) -> Option<(f64, f64)> {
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
pub(crate) fn clip_segment(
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
pub(crate) fn clip_polyline(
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
pub(crate) fn decimate(pts: Vec<(f64, f64)>, xr: (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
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

pub(crate) fn is_degrees(label: &str) -> bool {
    matches!(split_unit(label).1.trim(), "deg" | "°")
}

pub(crate) fn plan_figure(fig: &Figure) -> Result<FigurePlan, PlotError> {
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
