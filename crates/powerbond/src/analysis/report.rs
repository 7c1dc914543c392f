//! Reports of analysis results as text, shared by every front-end (the CLI's
//! `linearize`, `bode` and `metrics` print them; a Python or web front-end can show the
//! same): aligned tables of operating points and matrices, poles as modes, the summary
//! of a frequency response (gains, peak, bandwidth, margins, poles, zeros) and of the
//! step and tracking metrics of a signal. Numbers in the style of [`fmt_num`]; units as
//! in the text (s, Hz, rad/s, dB, deg).

use super::linearize::csv_field;
use super::{
    dc_gain, fmt_num, fmt_sig, modes, poles, step_metrics, tracking_error, zeros, AnalysisError,
    Complex64, FoundOperatingPoint, FrequencyAnalysis, FrequencyRequest, FrequencyResponse,
    LinearModel, Matrix, Mode, Response, StepOptions,
};
use std::fmt::Write as _;

/// The operating point as CSV: `kind,name,value` with kinds t, x, dxdt, u, y.
pub fn operating_point_csv(lm: &LinearModel) -> String {
    let mut s = String::from("kind,name,value\n");
    let _ = writeln!(s, "t,time,{}", lm.t_op);
    for (n, v) in lm.state_names.iter().zip(&lm.x_op) {
        let _ = writeln!(s, "x,{},{v}", csv_field(n));
    }
    for (n, v) in lm.state_names.iter().zip(&lm.dx_op) {
        let _ = writeln!(s, "dxdt,{},{v}", csv_field(n));
    }
    for (n, v) in lm.input_names.iter().zip(&lm.u_op) {
        let _ = writeln!(s, "u,{},{v}", csv_field(n));
    }
    for (n, v) in lm.output_names.iter().zip(&lm.y_op) {
        let _ = writeln!(s, "y,{},{v}", csv_field(n));
    }
    s
}

/// `n one` or `n ones`.
pub fn plural(n: usize, one: &str) -> String {
    if n == 1 {
        format!("{n} {one}")
    } else {
        format!("{n} {one}s")
    }
}

/// An aligned table: a corner label, column names, and rows of (name, values).
pub fn text_table(corner: &str, cols: &[String], rows: &[(String, Vec<String>)]) -> String {
    let w0 = rows
        .iter()
        .map(|(n, _)| n.chars().count())
        .chain([corner.chars().count()])
        .max()
        .unwrap_or(0);
    let widths: Vec<usize> = (0..cols.len())
        .map(|j| {
            rows.iter()
                .filter_map(|(_, v)| v.get(j).map(|x| x.chars().count()))
                .chain([cols[j].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut s = format!("  {corner:w0$}");
    for (c, w) in cols.iter().zip(&widths) {
        let _ = write!(s, "  {c:>w$}");
    }
    s.push('\n');
    for (n, v) in rows {
        let _ = write!(s, "  {n:w0$}");
        for (x, w) in v.iter().zip(&widths) {
            let _ = write!(s, "  {x:>w$}");
        }
        s.push('\n');
    }
    s
}

/// The operating point of `lm` as aligned tables (states with x and dx/dt, inputs, outputs).
pub fn operating_point_text(lm: &LinearModel) -> String {
    let mut s = format!("\noperating point (t = {} s):\n", fmt_num(lm.t_op));
    let rows: Vec<(String, Vec<String>)> = lm
        .state_names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), vec![fmt_num(lm.x_op[i]), fmt_num(lm.dx_op[i])]))
        .collect();
    s.push_str(&text_table("state", &["x".into(), "dx/dt".into()], &rows));
    let rows: Vec<(String, Vec<String>)> = lm
        .input_names
        .iter()
        .zip(&lm.u_op)
        .map(|(n, v)| (n.clone(), vec![fmt_num(*v)]))
        .collect();
    if !rows.is_empty() {
        s.push_str(&text_table("input", &["u".into()], &rows));
    }
    let rows: Vec<(String, Vec<String>)> = lm
        .output_names
        .iter()
        .zip(&lm.y_op)
        .map(|(n, v)| (n.clone(), vec![fmt_num(*v)]))
        .collect();
    if !rows.is_empty() {
        s.push_str(&text_table("output", &["y".into()], &rows));
    }
    s
}

/// One matrix of `lm` as an aligned table, headed by its meaning and size.
pub fn matrix_text(lm: &LinearModel, which: Matrix) -> String {
    let (m, rows, cols) = lm.matrix(which);
    let what = match which {
        Matrix::A => "d(dx/dt)/dx",
        Matrix::B => "d(dx/dt)/du",
        Matrix::C => "dy/dx",
        Matrix::D => "dy/du",
    };
    let mut s = format!(
        "{} = {what} ({} x {}):\n",
        which.name(),
        rows.len(),
        cols.len()
    );
    if rows.is_empty() || cols.is_empty() {
        s.push_str("  (empty)\n");
        return s;
    }
    let body: Vec<(String, Vec<String>)> = rows
        .iter()
        .zip(m)
        .map(|(r, v)| (r.clone(), v.iter().map(|x| fmt_num(*x)).collect()))
        .collect();
    s.push_str(&text_table("", cols, &body));
    s
}

/// A pole as text: `re` or `re ± im j` (rad/s).
pub fn pole_text(p: Complex64, oscillatory: bool) -> String {
    if oscillatory {
        format!("{} ± {}j", fmt_num(p.re), fmt_num(p.im.abs()))
    } else {
        fmt_num(p.re)
    }
}

/// One mode as a line: pole, natural frequency (rad/s and Hz), damping ratio, time
/// constant (s), and whether it is unstable.
pub fn mode_line(m: &Mode) -> String {
    let p = pole_text(m.pole, m.oscillatory);
    if m.natural_frequency_rad_s == 0.0 {
        return format!("{p} rad/s: an integrator (pole at the origin)");
    }
    let tau = if m.time_constant_s.is_finite() && !m.on_imaginary_axis() {
        format!("time constant {} s", fmt_num(m.time_constant_s))
    } else {
        "no decay (on the imaginary axis)".to_string()
    };
    let kind = if m.oscillatory { "pair" } else { "real" };
    let unstable = if m.is_unstable() { ", UNSTABLE" } else { "" };
    format!(
        "{p} rad/s ({kind}): natural frequency {} rad/s ({} Hz), damping ratio {}, {tau}{unstable}",
        fmt_num(m.natural_frequency_rad_s),
        fmt_num(m.natural_frequency_hz),
        fmt_num(m.damping_ratio)
    )
}

/// The poles of `lm` (eigenvalues of A) as a heading and one [`mode_line`] each.
pub fn poles_text(lm: &LinearModel) -> Result<String, AnalysisError> {
    let modes = modes(lm)?;
    let n = poles(lm)?.len();
    let mut s = format!("poles (eigenvalues of A, {}):\n", plural(n, "pole"));
    if modes.is_empty() {
        s.push_str("  none (no states)\n");
    }
    for m in &modes {
        let _ = writeln!(s, "  {}", mode_line(m));
    }
    Ok(s)
}

/// The heading of a linear model of `model_name` about `op`: where, the notes of the
/// operating-point search, and the sizes.
pub fn linear_model_header(model_name: &str, op: &FoundOperatingPoint, lm: &LinearModel) -> String {
    let mut s = format!(
        "linear model of {model_name} about {} (t = {} s)\n",
        op.what,
        fmt_num(op.t)
    );
    for n in &op.notes {
        let _ = writeln!(s, "  {n}");
    }
    let _ = writeln!(
        s,
        "  d(dx)/dt = A dx + B du,  dy = C dx + D du: {}, {}, {}",
        plural(lm.n_states(), "state"),
        plural(lm.input_names.len(), "input"),
        plural(lm.output_names.len(), "output")
    );
    s
}

/// The matrices A, B, C and D of `lm` as aligned tables, separated by blank lines.
pub fn matrices_text(lm: &LinearModel) -> String {
    [Matrix::A, Matrix::B, Matrix::C, Matrix::D]
        .iter()
        .map(|m| matrix_text(lm, *m))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A file format of a linear model (`powerbond linearize --out PREFIX --format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelFileFormat {
    /// The matrices as aligned tables ([`matrices_text`]): `PREFIX.txt`.
    Text,
    /// One CSV per matrix and the operating point ([`operating_point_csv`]):
    /// `PREFIX_A.csv`, `PREFIX_B.csv`, `PREFIX_C.csv`, `PREFIX_D.csv`, `PREFIX_op.csv`.
    Csv,
    /// A MATLAB/Octave script ([`LinearModel::to_matlab`]): `PREFIX.m`.
    Matlab,
    /// A Python module ([`LinearModel::to_python`]): `PREFIX.py`.
    Python,
}

/// The files of `lm` in `format`, as (what follows the prefix in the file name, text),
/// in the order they are listed when written (see [`ModelFileFormat`]).
pub fn model_files(lm: &LinearModel, format: ModelFileFormat) -> Vec<(String, String)> {
    match format {
        ModelFileFormat::Text => vec![(".txt".into(), matrices_text(lm))],
        ModelFileFormat::Csv => {
            let mut v: Vec<(String, String)> = [Matrix::A, Matrix::B, Matrix::C, Matrix::D]
                .iter()
                .map(|m| (format!("_{}.csv", m.name()), lm.to_csv(*m)))
                .collect();
            v.push(("_op.csv".into(), operating_point_csv(lm)));
            v
        }
        ModelFileFormat::Matlab => vec![(".m".into(), lm.to_matlab())],
        ModelFileFormat::Python => vec![(".py".into(), lm.to_python())],
    }
}

/// A number printed with an explicit sign, in the style of [`fmt_num`].
struct Signed(f64);

impl std::fmt::Display for Signed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = fmt_num(self.0);
        if v.starts_with('-') {
            write!(f, "{v}")
        } else {
            write!(f, "+{v}")
        }
    }
}

/// The summary of a frequency analysis `fa` of `model_name` about `op` for `req`: what was
/// computed, the static gain, peak, -3 dB bandwidth, -90 deg crossing, gain and phase
/// margins, the poles (open and closed loop for a loop transfer function) and the zeros.
/// `written_to` names where the response table went (added to the grid line).
pub fn frequency_text(
    model_name: &str,
    op: &FoundOperatingPoint,
    req: &FrequencyRequest,
    fa: &FrequencyAnalysis,
    written_to: Option<&str>,
) -> Result<String, AnalysisError> {
    let (fr, lm, closed_loop, output) = (&fa.response, &fa.model, &fa.closed_loop, &fa.output);
    let is_loop = req.response == Response::Loop;
    let peak = fr.peak()?;
    let bw = fr.bandwidth_hz()?;
    let f90 = fr.phase_crossing_hz(-90.0)?;
    let mg = fr.margins()?;
    let range = format!("{} and {} Hz", fmt_num(req.f_min), fmt_num(req.f_max));

    let what = if is_loop {
        format!(
            "loop transfer function L (loop broken at {}, L = 1/S - 1, S = {} -> {})",
            req.input, req.input, req.output
        )
    } else if req.rates.is_empty() {
        format!("frequency response {} -> {}", req.input, req.output)
    } else {
        format!(
            "frequency response {} (with its derivatives {}) -> {}",
            req.input,
            req.rates.join(", "),
            req.output
        )
    };
    let mut s = format!(
        "{what} of {model_name} about {} (t = {} s)\n",
        op.what,
        fmt_num(op.t)
    );
    for n in &op.notes {
        let _ = writeln!(s, "  {n}");
    }
    let _ = writeln!(
        s,
        "  {} points from {} Hz to {} Hz{}",
        req.points,
        fmt_num(req.f_min),
        fmt_num(req.f_max),
        written_to
            .map(|w| format!(" written to {w}"))
            .unwrap_or_default()
    );
    let g0 = fr.low_frequency_gain();
    let g0_db = 20.0 * g0.log10();
    match dc_gain(lm, &req.input, output)? {
        Some(g) => {
            let _ = writeln!(
                s,
                "  static gain:        {} ({} dB)",
                fmt_num(g),
                fmt_num(g0_db)
            );
        }
        None => {
            let _ = writeln!(
                s,
                "  static gain:        infinite or undefined (A is singular); {} dB at {} Hz",
                fmt_num(g0_db),
                fmt_num(req.f_min)
            );
        }
    }
    let _ = writeln!(
        s,
        "  peak magnitude:     {} dB at {} Hz (|H| = {}){}",
        fmt_num(peak.magnitude_db),
        fmt_num(peak.frequency_hz),
        fmt_num(peak.magnitude),
        if peak.at_edge {
            "; at the edge of the grid, the true peak may lie outside"
        } else {
            ""
        }
    );
    let _ = match bw {
        Some(f) => writeln!(s, "  -3 dB bandwidth:    {} Hz", fmt_num(f)),
        None => writeln!(
            s,
            "  -3 dB bandwidth:    none (|H| stays above the low-frequency gain - 3 dB between {range})"
        ),
    };
    let _ = match f90 {
        Some(f) => writeln!(s, "  phase -90 deg at:   {} Hz", fmt_num(f)),
        None => writeln!(
            s,
            "  phase -90 deg at:   none (the phase does not cross -90 deg between {range})"
        ),
    };
    let _ = match (mg.gain_margin_db, mg.phase_crossover_hz) {
        (Some(g), Some(f)) => writeln!(
            s,
            "  gain margin:        {} dB at {} Hz (phase crossover, as a loop transfer function)",
            fmt_num(g),
            fmt_num(f)
        ),
        _ => writeln!(
            s,
            "  gain margin:        infinite on the grid (the phase does not cross -180 deg between {range})"
        ),
    };
    let _ = match (mg.phase_margin_deg, mg.gain_crossover_hz) {
        (Some(pm), Some(f)) => writeln!(
            s,
            "  phase margin:       {} deg at {} Hz (gain crossover, as a loop transfer function)",
            fmt_num(pm),
            fmt_num(f)
        ),
        _ => writeln!(
            s,
            "  phase margin:       infinite on the grid (|H| does not cross 0 dB between {range})"
        ),
    };
    if is_loop {
        s.push_str("open-loop ");
        s.push_str(&poles_text(lm)?);
        s.push_str("closed-loop ");
        s.push_str(&poles_text(closed_loop)?);
    } else {
        s.push_str(&poles_text(lm)?);
    }
    match zeros(lm, &req.input, output) {
        Ok(z) if z.is_empty() => s.push_str("zeros: none (finite)\n"),
        Ok(z) => {
            let v: Vec<String> = z
                .iter()
                .map(|z| {
                    if z.im.abs() <= 1e-10 * z.norm() {
                        fmt_num(z.re)
                    } else {
                        format!("{}{}j", fmt_num(z.re), Signed(z.im))
                    }
                })
                .collect();
            let _ = writeln!(s, "zeros (rad/s): {}", v.join(", "));
        }
        Err(e) => {
            let _ = writeln!(s, "zeros: not computed ({e})");
        }
    }
    Ok(s)
}

/// The markers of a Bode figure of `fr`: the peak (unless at the grid's edge) and the
/// -90 deg crossing, as (frequency in Hz, label).
pub fn bode_markers(fr: &FrequencyResponse) -> Result<Vec<(f64, String)>, AnalysisError> {
    let peak = fr.peak()?;
    let mut markers = Vec::new();
    if !peak.at_edge {
        markers.push((
            peak.frequency_hz,
            format!("peak {} dB", fmt_sig(peak.magnitude_db, 4)),
        ));
    }
    if let Some(f) = fr.phase_crossing_hz(-90.0)? {
        markers.push((f, format!("-90° at {} Hz", fmt_sig(f, 4))));
    }
    Ok(markers)
}

/// What [`metrics_text`] reports about a sampled signal.
#[derive(Clone, Copy, Debug)]
pub struct MetricsRequest<'a> {
    /// Where the samples come from (a file name), for the heading.
    pub place: &'a str,
    /// The signal's name.
    pub signal: &'a str,
    /// The reference's name, when a reference is given.
    pub reference: Option<&'a str>,
    /// Start of the window (s).
    pub from: f64,
    /// End of the window (s).
    pub to: f64,
    /// Time of the step (s); the window's start when `None`.
    pub t_step: Option<f64>,
}

/// Why [`metrics_text`] has no report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsTextError {
    /// A metric failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The signal does not step and no reference was given: nothing could be computed.
    #[error("{place}: {error}; give a reference for the tracking error")]
    NothingComputed {
        /// Where the samples come from.
        place: String,
        /// Why the step metrics are undefined.
        error: AnalysisError,
    },
}

/// The step metrics (rise and settling times in s, overshoot in %, peak, steady-state
/// error) of `y` over the window of `req`, and the tracking error against `r` when a
/// reference is given. `t` (s), `y` and `r` are the samples of the whole record.
pub fn metrics_text(
    req: &MetricsRequest<'_>,
    t: &[f64],
    y: &[f64],
    r: Option<&[f64]>,
) -> Result<String, MetricsTextError> {
    let (from, to) = (req.from, req.to);
    let mut sigs: Vec<&[f64]> = vec![y];
    if let Some(r) = r {
        sigs.push(r);
    }
    let (tw, sw) = super::table::window(t, &sigs, from, to);
    let yw = &sw[0];
    let rw = sw.get(1);
    let ts = req.t_step.unwrap_or(from);
    let mut s = format!(
        "metrics of {} in {} over [{}, {}] s, step at {} s ({} samples in the window)\n",
        req.signal,
        req.place,
        fmt_num(from),
        fmt_num(to),
        fmt_num(ts),
        tw.len()
    );
    let opts = StepOptions {
        t_step: Some(ts),
        ..Default::default()
    };
    let settled = |v: Option<f64>| match v {
        Some(v) => format!("{} s", fmt_num(v)),
        None => "not settled (the last sample is outside the band)".into(),
    };
    let step = step_metrics(&tw, yw, rw.map(|v| v.as_slice()), &opts);
    match &step {
        Ok(m) => {
            let rise = match m.rise_time {
                Some(v) => format!("{} s", fmt_num(v)),
                None => "not reached".into(),
            };
            let _ = writeln!(
                s,
                "  initial value:        {} (at the step)",
                fmt_num(m.initial)
            );
            let _ = writeln!(
                s,
                "  final value:          {} (at the end of the window)",
                fmt_num(m.final_value)
            );
            let _ = writeln!(s, "  step:                 {}", fmt_num(m.step));
            let _ = writeln!(s, "  rise time (10-90 %):  {rise}");
            let _ = writeln!(s, "  settling time (2 %):  {}", settled(m.settling_time_2));
            let _ = writeln!(s, "  settling time (5 %):  {}", settled(m.settling_time_5));
            let _ = writeln!(
                s,
                "  overshoot:            {} %",
                fmt_num(m.overshoot_percent)
            );
            let _ = writeln!(
                s,
                "  peak:                 {} at {} s",
                fmt_num(m.peak_value),
                fmt_num(m.peak_time)
            );
            let _ = match (m.steady_state_error, req.reference) {
                (Some(e), Some(rname)) => writeln!(
                    s,
                    "  steady-state error:   {} (final {rname} minus the mean of {} over the last 5 % of the window)",
                    fmt_num(e),
                    req.signal
                ),
                _ => writeln!(s, "  steady-state error:   n/a (give --reference)"),
            };
            s.push_str("  (times from the step)\n");
        }
        Err(AnalysisError::ZeroStep {
            initial,
            final_value,
        }) => {
            let _ = writeln!(
                s,
                "  step metrics: undefined, the signal does not step (from {} to {})",
                fmt_num(*initial),
                fmt_num(*final_value)
            );
        }
        Err(e) => return Err(e.clone().into()),
    }
    if let (Some(rw), Some(rname)) = (rw, req.reference) {
        let te = tracking_error(&tw, yw, rw, from, to)?;
        let _ = writeln!(
            s,
            "tracking error {rname} - {} over [{}, {}] s:",
            req.signal,
            fmt_num(from),
            fmt_num(to)
        );
        let _ = writeln!(s, "  RMS:                  {}", fmt_num(te.rms));
        let _ = writeln!(s, "  mean:                 {}", fmt_num(te.mean));
        let _ = writeln!(
            s,
            "  max |error|:          {} at t = {} s",
            fmt_num(te.max_abs),
            fmt_num(te.time_of_max)
        );
    } else if let Err(error) = step {
        return Err(MetricsTextError::NothingComputed {
            place: req.place.to_string(),
            error,
        });
    }
    Ok(s)
}
