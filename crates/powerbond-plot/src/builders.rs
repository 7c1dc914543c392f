//! Builders of the frequency-response ([`bode`]) and sweep ([`sweep`]) figures.

use super::*;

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
