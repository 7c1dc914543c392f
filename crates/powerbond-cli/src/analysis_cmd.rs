//! `powerbond linearize`, `powerbond bode` and `powerbond metrics`: linear analysis about an
//! operating point and time-domain metrics of a CSV written by `simulate` or `run`.
//!
//! Exit codes as for the other commands: 2 for bad input (unknown input or output names,
//! a malformed CSV, a missing column), 3 when the analysis itself fails (no steady state,
//! a failed simulation to the operating point, a pole on the imaginary axis).

use crate::{bad_input, load_with, plot, Failure};
use anyhow::{anyhow, Context};
use powerbond::analysis::table::ResultTable;
use powerbond::analysis::{
    self, AnalysisError, FoundOperatingPoint, LinearModel, Matrix, Mode, OperatingPoint,
    OperatingPointRequest,
};
use powerbond::compile::{CompileOptions, System};
use powerbond::graph::Model;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The operating point and the model options shared by `linearize` and `bode`.
#[derive(clap::Args)]
pub struct OperatingPointArgs {
    /// Model file (TOML).
    pub file: PathBuf,
    /// Operating point: `initial` (the initial state at the start time), `steady` (a steady
    /// state found by Newton from the initial state, inputs at zero) or `t=T` (the state at
    /// time T in s of a simulation with the model's [simulation] settings).
    #[arg(long, default_value = "initial", value_name = "initial|steady|t=T", value_parser = powerbond::analysis::parse_operating_point)]
    pub at: OperatingPoint,
    /// Override a parameter: NAME=VALUE, the value with an optional unit ("R=2 kOhm").
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// With `--at steady`: a state the Newton search leaves at its initial value and whose
    /// derivative need not vanish (an integrator that feeds nothing back, e.g. a
    /// controller's integral with K_i = 0). Repeat for several.
    #[arg(long = "hold", value_name = "STATE")]
    pub hold: Vec<String>,
    /// With `--at steady`: start the Newton search from the state of a simulation of T s
    /// (the model's [simulation] settings) instead of the initial state, for models whose
    /// initial state is too far from equilibrium (or on a non-smooth point) for Newton.
    #[arg(long, value_name = "T")]
    pub settle: Option<f64>,
}

/// Output format of `linearize`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Readable tables (with --out: PREFIX.txt).
    Text,
    /// One CSV per matrix: PREFIX_A.csv, PREFIX_B.csv, PREFIX_C.csv, PREFIX_D.csv, and the
    /// operating point in PREFIX_op.csv.
    Csv,
    /// A MATLAB/Octave script PREFIX.m defining A, B, C, D, x_op, u_op, y_op, t_op.
    Matlab,
    /// A Python module PREFIX.py defining the same names as nested lists.
    Python,
}

#[derive(clap::Args)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub op: OperatingPointArgs,
    /// An input u: a source element (Se, Sf: an additive input on its effort or flow), a
    /// signal block (an additive input on its output) or a parameter. Repeat for several.
    #[arg(long = "input", value_name = "U", required = true)]
    pub inputs: Vec<String>,
    /// An output y (a name from the model's [outputs]). Repeat for several; default: all.
    #[arg(long = "output", value_name = "Y")]
    pub outputs: Vec<String>,
    /// Write the matrices to files named from PREFIX instead of printing them (see --format).
    #[arg(long, value_name = "PREFIX")]
    pub out: Option<PathBuf>,
    /// Format: text (default without --out), csv (default with --out), matlab, python.
    /// Without --out the chosen format goes to standard output.
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

#[derive(clap::Args)]
pub struct BodeArgs {
    #[command(flatten)]
    pub op: OperatingPointArgs,
    /// The input u: a source element, a signal block or a parameter.
    #[arg(long, value_name = "U")]
    pub input: String,
    /// The output y (a name from the model's [outputs]).
    #[arg(long, value_name = "Y")]
    pub output: String,
    /// An input (source or signal) that carries the time derivative of --input, e.g. a
    /// reference's velocity signal; a second --rate the second derivative. The response is
    /// then that of the input with its derivatives (e.g. including velocity feedforward).
    #[arg(long = "rate", value_name = "U_DOT")]
    pub rates: Vec<String>,
    /// Show the loop transfer function L(s) of the feedback loop broken at the signal
    /// --input (additive input on a signal inside the loop; --output must be that signal's
    /// value), negative feedback: L = 1/S - 1 with S the response input -> output. The
    /// margins printed are then the loop's margins.
    #[arg(long = "loop")]
    pub loop_: bool,
    /// Lowest frequency (Hz).
    #[arg(long, default_value_t = 1.0)]
    pub f_min: f64,
    /// Highest frequency (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub f_max: f64,
    /// Number of frequencies, logarithmically spaced from --f-min to --f-max.
    #[arg(long, default_value_t = 400)]
    pub points: usize,
    /// CSV to write: frequency_hz,magnitude_db,phase_deg.
    #[arg(long, short, default_value = "result.csv")]
    pub out: PathBuf,
    /// Draw the Bode diagram to this PNG file and to an SVG beside it (same name, .svg).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct MetricsArgs {
    /// CSV written by `powerbond simulate` or `powerbond run` (header `time [s],x [m],...`
    /// or the older `time,x,...`).
    pub file: PathBuf,
    /// The column to analyse.
    #[arg(long, value_name = "COLUMN")]
    pub signal: String,
    /// A reference column: adds the steady-state error and the tracking error
    /// (reference - signal: RMS, mean, largest).
    #[arg(long, value_name = "COLUMN")]
    pub reference: Option<String>,
    /// Start of the window (s); default the first sample.
    #[arg(long, value_name = "T")]
    pub from: Option<f64>,
    /// End of the window (s); default the last sample.
    #[arg(long, value_name = "T")]
    pub to: Option<f64>,
    /// Time of the step (s); default the start of the window. Step-response times are
    /// measured from it.
    #[arg(long, value_name = "T")]
    pub t_step: Option<f64>,
}

/// An analysis error: a bad request (exit 2) or a failed analysis (exit 3).
fn analysis_failure(e: AnalysisError) -> Failure {
    crate::failure(e)
}

/// A model compiled with linearisation inputs, and the chosen operating point.
struct Prepared {
    model: Model,
    sys: System,
    op: FoundOperatingPoint,
}

fn prepare(
    op: &OperatingPointArgs,
    inputs: &[String],
    outputs: &[&str],
) -> Result<Prepared, Failure> {
    let model = load_with(&op.file, &op.set)?;
    let sys = powerbond::error::compile_placed(
        &model,
        &CompileOptions {
            energy: false,
            inputs: inputs.to_vec(),
            ..Default::default()
        },
    )
    .map_err(crate::failure)?;
    // Check the outputs before a possibly long search for the operating point.
    let known = sys.output_names();
    for o in outputs {
        if !known.iter().any(|k| k == o) {
            return Err(analysis_failure(AnalysisError::UnknownOutput {
                name: o.to_string(),
                known: known.join(", "),
            }));
        }
    }
    let req = OperatingPointRequest {
        at: op.at.clone(),
        hold: op.hold.clone(),
        settle: op.settle,
    };
    // Flag names in the messages of a bad combination.
    req.validate().map_err(|e| {
        let m = e.to_string();
        let m = m
            .replace("invalid argument: hold ", "--hold ")
            .replace("invalid argument: settle", "--settle")
            .replace("(at = steady)", "(--at steady)");
        bad_input(anyhow!(m))
    })?;
    let opts = match op.at {
        OperatingPoint::Initial => None,
        _ => Some(
            powerbond::experiment::solver_options(&model, &sys, &Default::default())
                .map_err(crate::failure)?,
        ),
    };
    let found = match &opts {
        Some(o) => analysis::find_operating_point(&sys, &req, o),
        None => Ok(FoundOperatingPoint {
            t: model.sim.t_start,
            x: sys.x0().to_vec(),
            what: "the initial state".into(),
            notes: vec![],
        }),
    }
    .map_err(|e| match (&e, &op.at) {
        (AnalysisError::InvalidArgument(m), OperatingPoint::Time(_)) => {
            bad_input(anyhow!("--{}", m))
        }
        _ => analysis_failure(e),
    })?;
    Ok(Prepared {
        model,
        sys,
        op: found,
    })
}

/// `powerbond linearize`.
pub fn linearize(a: LinearizeArgs) -> Result<(), Failure> {
    let outputs: Vec<&str> = a.outputs.iter().map(String::as_str).collect();
    let p = prepare(&a.op, &a.inputs, &outputs)?;
    let lm = analysis::linearize(&p.sys, p.op.t, &p.op.x, &outputs).map_err(analysis_failure)?;
    let format = a.format.unwrap_or(if a.out.is_some() {
        Format::Csv
    } else {
        Format::Text
    });
    let mut o = std::io::stdout().lock();
    match (&a.out, format) {
        (None, Format::Text) => {
            write!(o, "{}", header_text(&p, &lm))?;
            write!(o, "{}", operating_point_text(&lm))?;
            for m in [Matrix::A, Matrix::B, Matrix::C, Matrix::D] {
                write!(o, "\n{}", matrix_text(&lm, m))?;
            }
            write!(o, "\n{}", poles_text(&lm)?)?;
        }
        (None, Format::Csv) => {
            let blocks: Vec<String> = [Matrix::A, Matrix::B, Matrix::C, Matrix::D]
                .iter()
                .map(|m| lm.to_csv(*m))
                .collect();
            write!(o, "{}", blocks.join("\n"))?;
        }
        (None, Format::Matlab) => write!(o, "{}", lm.to_matlab())?,
        (None, Format::Python) => write!(o, "{}", lm.to_python())?,
        (Some(prefix), f) => {
            let written = write_model_files(&lm, prefix, f)?;
            write!(o, "{}", header_text(&p, &lm))?;
            writeln!(o, "written: {}", written.join(", "))?;
            write!(o, "{}", operating_point_text(&lm))?;
            write!(o, "\n{}", poles_text(&lm)?)?;
        }
    }
    Ok(())
}

fn with_suffix(prefix: &Path, suffix: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

fn write_file(path: &Path, text: &str) -> Result<String, Failure> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    crate::output::save(path, text.as_bytes())?;
    Ok(path.display().to_string())
}

fn write_model_files(lm: &LinearModel, prefix: &Path, f: Format) -> Result<Vec<String>, Failure> {
    let mut written = Vec::new();
    match f {
        Format::Text | Format::Csv => {
            if f == Format::Text {
                written.push(write_file(
                    &with_suffix(prefix, ".txt"),
                    &[Matrix::A, Matrix::B, Matrix::C, Matrix::D]
                        .iter()
                        .map(|m| matrix_text(lm, *m))
                        .collect::<Vec<_>>()
                        .join("\n"),
                )?);
            } else {
                for m in [Matrix::A, Matrix::B, Matrix::C, Matrix::D] {
                    let name = format!("_{}.csv", matrix_name(m));
                    written.push(write_file(&with_suffix(prefix, &name), &lm.to_csv(m))?);
                }
                written.push(write_file(
                    &with_suffix(prefix, "_op.csv"),
                    &operating_point_csv(lm),
                )?);
            }
        }
        Format::Matlab => written.push(write_file(&with_suffix(prefix, ".m"), &lm.to_matlab())?),
        Format::Python => written.push(write_file(&with_suffix(prefix, ".py"), &lm.to_python())?),
    }
    Ok(written)
}

fn matrix_name(m: Matrix) -> &'static str {
    match m {
        Matrix::A => "A",
        Matrix::B => "B",
        Matrix::C => "C",
        Matrix::D => "D",
    }
}

/// The operating point as CSV: `kind,name,value` with kinds t, x, dxdt, u, y.
fn operating_point_csv(lm: &LinearModel) -> String {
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

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn plural(n: usize, one: &str) -> String {
    if n == 1 {
        format!("{n} {one}")
    } else {
        format!("{n} {one}s")
    }
}

fn header_text(p: &Prepared, lm: &LinearModel) -> String {
    let mut s = format!(
        "linear model of {} about {} (t = {} s)\n",
        p.model.name,
        p.op.what,
        fmt_num(p.op.t)
    );
    for n in &p.op.notes {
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

/// An aligned table: a corner label, column names, and rows of (name, values).
fn table(corner: &str, cols: &[String], rows: &[(String, Vec<String>)]) -> String {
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

fn operating_point_text(lm: &LinearModel) -> String {
    let mut s = format!("\noperating point (t = {} s):\n", fmt_num(lm.t_op));
    let rows: Vec<(String, Vec<String>)> = lm
        .state_names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), vec![fmt_num(lm.x_op[i]), fmt_num(lm.dx_op[i])]))
        .collect();
    s.push_str(&table("state", &["x".into(), "dx/dt".into()], &rows));
    let rows: Vec<(String, Vec<String>)> = lm
        .input_names
        .iter()
        .zip(&lm.u_op)
        .map(|(n, v)| (n.clone(), vec![fmt_num(*v)]))
        .collect();
    if !rows.is_empty() {
        s.push_str(&table("input", &["u".into()], &rows));
    }
    let rows: Vec<(String, Vec<String>)> = lm
        .output_names
        .iter()
        .zip(&lm.y_op)
        .map(|(n, v)| (n.clone(), vec![fmt_num(*v)]))
        .collect();
    if !rows.is_empty() {
        s.push_str(&table("output", &["y".into()], &rows));
    }
    s
}

fn matrix_text(lm: &LinearModel, which: Matrix) -> String {
    let (m, rows, cols) = lm.matrix(which);
    let what = match which {
        Matrix::A => "d(dx/dt)/dx",
        Matrix::B => "d(dx/dt)/du",
        Matrix::C => "dy/dx",
        Matrix::D => "dy/du",
    };
    let mut s = format!(
        "{} = {what} ({} x {}):\n",
        matrix_name(which),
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
    s.push_str(&table("", cols, &body));
    s
}

fn pole_text(p: analysis::Complex64, oscillatory: bool) -> String {
    if oscillatory {
        format!("{} ± {}j", fmt_num(p.re), fmt_num(p.im.abs()))
    } else {
        fmt_num(p.re)
    }
}

fn mode_line(m: &Mode) -> String {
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

fn poles_text(lm: &LinearModel) -> Result<String, Failure> {
    let modes = analysis::modes(lm).map_err(analysis_failure)?;
    let n = analysis::poles(lm).map_err(analysis_failure)?.len();
    let mut s = format!("poles (eigenvalues of A, {}):\n", plural(n, "pole"));
    if modes.is_empty() {
        s.push_str("  none (no states)\n");
    }
    for m in &modes {
        let _ = writeln!(s, "  {}", mode_line(m));
    }
    Ok(s)
}

/// `powerbond bode`.
pub fn bode(a: BodeArgs) -> Result<(), Failure> {
    if !(a.f_min.is_finite() && a.f_max.is_finite() && a.f_min > 0.0 && a.f_max > a.f_min) {
        return Err(bad_input(anyhow!(
            "--f-min {} and --f-max {}: need 0 < f-min < f-max (Hz)",
            a.f_min,
            a.f_max
        )));
    }
    if a.points < 2 {
        return Err(bad_input(anyhow!(
            "--points {}: at least 2 are needed",
            a.points
        )));
    }
    let mut inputs = vec![a.input.clone()];
    inputs.extend(a.rates.iter().cloned());
    let p = prepare(&a.op, &inputs, &[a.output.as_str()])?;
    let fa = analysis::frequency_response(
        &p.sys,
        p.op.t,
        &p.op.x,
        &analysis::FrequencyRequest {
            input: a.input.clone(),
            output: a.output.clone(),
            rates: a.rates.clone(),
            response: if a.loop_ {
                analysis::Response::Loop
            } else {
                analysis::Response::Direct
            },
            f_min: a.f_min,
            f_max: a.f_max,
            points: a.points,
        },
    )
    .map_err(analysis_failure)?;
    let (fr, lm, closed_loop, output) = (fa.response, fa.model, fa.closed_loop, fa.output);
    write_file(&a.out, &fr.to_csv())?;

    let peak = fr.peak().map_err(analysis_failure)?;
    let bw = fr.bandwidth_hz().map_err(analysis_failure)?;
    let f90 = fr.phase_crossing_hz(-90.0).map_err(analysis_failure)?;
    let mg = fr.margins().map_err(analysis_failure)?;
    let range = format!("{} and {} Hz", fmt_num(a.f_min), fmt_num(a.f_max));

    let what = if a.loop_ {
        format!(
            "loop transfer function L (loop broken at {}, L = 1/S - 1, S = {} -> {})",
            a.input, a.input, a.output
        )
    } else if a.rates.is_empty() {
        format!("frequency response {} -> {}", a.input, a.output)
    } else {
        format!(
            "frequency response {} (with its derivatives {}) -> {}",
            a.input,
            a.rates.join(", "),
            a.output
        )
    };
    let mut s = format!(
        "{what} of {} about {} (t = {} s)\n",
        p.model.name,
        p.op.what,
        fmt_num(p.op.t)
    );
    for n in &p.op.notes {
        let _ = writeln!(s, "  {n}");
    }
    let _ = writeln!(
        s,
        "  {} points from {} Hz to {} Hz written to {}",
        a.points,
        fmt_num(a.f_min),
        fmt_num(a.f_max),
        a.out.display()
    );
    let g0 = fr.low_frequency_gain();
    let g0_db = 20.0 * g0.log10();
    match analysis::dc_gain(&lm, &a.input, &output).map_err(analysis_failure)? {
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
                fmt_num(a.f_min)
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
    if a.loop_ {
        s.push_str("open-loop ");
        s.push_str(&poles_text(&lm)?);
        s.push_str("closed-loop ");
        s.push_str(&poles_text(&closed_loop)?);
    } else {
        s.push_str(&poles_text(&lm)?);
    }
    match analysis::zeros(&lm, &a.input, &output) {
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

    if let Some(png) = &a.plot {
        let png = if png.extension().is_some_and(|e| e == "png") {
            png.clone()
        } else {
            png.with_extension("png")
        };
        let svg = png.with_extension("svg");
        let mut markers: Vec<(f64, String)> = Vec::new();
        if !peak.at_edge {
            markers.push((
                peak.frequency_hz,
                format!("peak {} dB", fmt_short(peak.magnitude_db)),
            ));
        }
        if let Some(f) = f90 {
            markers.push((f, format!("-90° at {} Hz", fmt_short(f))));
        }
        let m: Vec<(f64, &str)> = markers.iter().map(|(f, l)| (*f, l.as_str())).collect();
        let fig = plot::bode(
            &format!("{}: {} -> {}", p.model.name, a.input, output),
            &fr.frequency_hz,
            &fr.magnitude_db,
            &fr.phase_deg,
            &m,
        );
        for path in [&png, &svg] {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
            }
        }
        crate::output::save_png(&fig, &png)?;
        crate::output::save_svg(&fig, &svg)?;
        let _ = writeln!(s, "plot: {} and {}", png.display(), svg.display());
    }
    print!("{s}");
    Ok(())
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

use powerbond::analysis::fmt_num;

fn fmt_short(v: f64) -> String {
    powerbond::analysis::fmt_sig(v, 4)
}

// ---------------------------------------------------------------- metrics

fn opt_time(v: Option<f64>) -> String {
    match v {
        Some(v) => format!("{} s", fmt_num(v)),
        None => "not reached".into(),
    }
}

/// `powerbond metrics`.
pub fn metrics(a: MetricsArgs) -> Result<(), Failure> {
    let place = a.file.display().to_string();
    let table = ResultTable::read(&a.file).map_err(|m| bad_input(anyhow!(m)))?;
    let col = |name: &str| {
        table
            .column(name, &place)
            .map_err(|m| bad_input(anyhow!(m)))
    };
    let t = col("time")?;
    if let Some(k) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(bad_input(anyhow!(
            "{place}: line {}: time {} is before the previous {}",
            table.lines[k + 1],
            t[k + 1],
            t[k]
        )));
    }
    let y = col(&a.signal)?;
    let r = match &a.reference {
        Some(name) => Some(col(name)?),
        None => None,
    };
    let (t0, t1) = (t[0], t[t.len() - 1]);
    if t1 <= t0 {
        return Err(bad_input(anyhow!(
            "{place}: the rows span no time (all at t = {t0} s); at least two instants are needed"
        )));
    }
    for (flag, v) in [("--from", a.from), ("--to", a.to), ("--t-step", a.t_step)] {
        if let Some(v) = v {
            if !v.is_finite() {
                return Err(bad_input(anyhow!("{flag} {v}: must be a finite time in s")));
            }
        }
    }
    let from = a.from.unwrap_or(t0);
    let to = a.to.unwrap_or(t1);
    if !(from >= t0 && to <= t1 && from < to) {
        return Err(bad_input(anyhow!(
            "the window [{}, {}] s must be non-empty and inside the file's time span [{}, {}] s",
            fmt_num(from),
            fmt_num(to),
            fmt_num(t0),
            fmt_num(t1)
        )));
    }
    if let Some(ts) = a.t_step {
        if !(ts >= from && ts < to) {
            return Err(bad_input(anyhow!(
                "--t-step {}: the step time must lie in the window [{}, {}) s",
                fmt_num(ts),
                fmt_num(from),
                fmt_num(to)
            )));
        }
    }
    let mut sigs: Vec<&[f64]> = vec![y];
    if let Some(r) = r {
        sigs.push(r);
    }
    let (tw, sw) = powerbond::analysis::table::window(t, &sigs, from, to);
    let yw = &sw[0];
    let rw = sw.get(1);

    let ts = a.t_step.unwrap_or(from);
    let mut s = format!(
        "metrics of {} in {place} over [{}, {}] s, step at {} s ({} samples in the window)\n",
        a.signal,
        fmt_num(from),
        fmt_num(to),
        fmt_num(ts),
        tw.len()
    );
    let opts = analysis::StepOptions {
        t_step: Some(ts),
        ..Default::default()
    };
    let step = analysis::step_metrics(&tw, yw, rw.map(|v| v.as_slice()), &opts);
    match &step {
        Ok(m) => {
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
            let _ = writeln!(s, "  rise time (10-90 %):  {}", opt_time(m.rise_time));
            let _ = writeln!(
                s,
                "  settling time (2 %):  {}",
                match m.settling_time_2 {
                    Some(v) => format!("{} s", fmt_num(v)),
                    None => "not settled (the last sample is outside the band)".into(),
                }
            );
            let _ = writeln!(
                s,
                "  settling time (5 %):  {}",
                match m.settling_time_5 {
                    Some(v) => format!("{} s", fmt_num(v)),
                    None => "not settled (the last sample is outside the band)".into(),
                }
            );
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
            let _ = match (m.steady_state_error, &a.reference) {
                (Some(e), Some(rname)) => writeln!(
                    s,
                    "  steady-state error:   {} (final {rname} minus the mean of {} over the last 5 % of the window)",
                    fmt_num(e),
                    a.signal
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
        Err(e) => return Err(analysis_failure(e.clone())),
    }
    if let (Some(rw), Some(rname)) = (rw, &a.reference) {
        let te = analysis::tracking_error(&tw, yw, rw, from, to).map_err(analysis_failure)?;
        let _ = writeln!(
            s,
            "tracking error {rname} - {} over [{}, {}] s:",
            a.signal,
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
    } else if let Err(e) = step {
        // Nothing could be computed.
        return Err(crate::failed(anyhow!(
            "{place}: {e}; give --reference for the tracking error"
        )));
    }
    print!("{s}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(-240.0), "-240");
        assert_eq!(fmt_num(238.853503184713), "238.8535");
        assert_eq!(fmt_num(1e-5), "1e-5");
        assert_eq!(fmt_num(-2.5e7), "-2.5e7");
        assert_eq!(fmt_num(0.5), "0.5");
        assert_eq!(fmt_num(-1e-300), "-1e-300");
    }
}
