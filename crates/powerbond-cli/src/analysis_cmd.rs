//! `powerbond linearize`, `powerbond bode` and `powerbond metrics`: linear analysis about an
//! operating point and time-domain metrics of a CSV written by `simulate` or `run`.
//!
//! Exit codes as for the other commands: 2 for bad input (unknown input or output names,
//! a malformed CSV, a missing column), 3 when the analysis itself fails (no steady state,
//! a failed simulation to the operating point, a pole on the imaginary axis).

use crate::{bad_input, load_with, plot, Failure};
use anyhow::{anyhow, Context};
use powerbond::analysis::report::{self, MetricsRequest, MetricsTextError, ModelFileFormat};
use powerbond::analysis::table::ResultTable;
use powerbond::analysis::{
    self, AnalysisError, FoundOperatingPoint, LinearModel, Matrix, OperatingPoint,
    OperatingPointRequest,
};
use powerbond::compile::{CompileOptions, System};
use powerbond::experiment::OperatingPointError;
use powerbond::graph::Model;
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
    analysis::check_outputs(&sys, outputs).map_err(analysis_failure)?;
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
    let found = powerbond::experiment::operating_point(&model, &sys, &req).map_err(|e| {
        match (e, &op.at) {
            (
                OperatingPointError::Analysis(AnalysisError::InvalidArgument(m)),
                OperatingPoint::Time(_),
            ) => bad_input(anyhow!("--{}", m)),
            (e, _) => crate::failure(e),
        }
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
            write!(
                o,
                "{}",
                report::linear_model_header(&p.model.name, &p.op, &lm)
            )?;
            write!(o, "{}", report::operating_point_text(&lm))?;
            for m in [Matrix::A, Matrix::B, Matrix::C, Matrix::D] {
                write!(o, "\n{}", report::matrix_text(&lm, m))?;
            }
            write!(
                o,
                "\n{}",
                report::poles_text(&lm).map_err(analysis_failure)?
            )?;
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
            write!(
                o,
                "{}",
                report::linear_model_header(&p.model.name, &p.op, &lm)
            )?;
            writeln!(o, "written: {}", written.join(", "))?;
            write!(o, "{}", report::operating_point_text(&lm))?;
            write!(
                o,
                "\n{}",
                report::poles_text(&lm).map_err(analysis_failure)?
            )?;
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
    let format = match f {
        Format::Text => ModelFileFormat::Text,
        Format::Csv => ModelFileFormat::Csv,
        Format::Matlab => ModelFileFormat::Matlab,
        Format::Python => ModelFileFormat::Python,
    };
    report::model_files(lm, format)
        .iter()
        .map(|(suffix, text)| write_file(&with_suffix(prefix, suffix), text))
        .collect()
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
    let req = analysis::FrequencyRequest {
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
    };
    let fa =
        analysis::frequency_response(&p.sys, p.op.t, &p.op.x, &req).map_err(analysis_failure)?;
    write_file(&a.out, &fa.response.to_csv())?;
    let written = a.out.display().to_string();
    let mut s = report::frequency_text(&p.model.name, &p.op, &req, &fa, Some(&written))
        .map_err(analysis_failure)?;
    if let Some(png) = &a.plot {
        let png = if png.extension().is_some_and(|e| e == "png") {
            png.clone()
        } else {
            png.with_extension("png")
        };
        let svg = png.with_extension("svg");
        let fr = &fa.response;
        let markers = report::bode_markers(fr).map_err(analysis_failure)?;
        let m: Vec<(f64, &str)> = markers.iter().map(|(f, l)| (*f, l.as_str())).collect();
        let fig = plot::bode(
            &format!("{}: {} -> {}", p.model.name, a.input, fa.output),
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
        s.push_str(&format!("plot: {} and {}\n", png.display(), svg.display()));
    }
    std::io::stdout().lock().write_all(s.as_bytes())?;
    Ok(())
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
            analysis::fmt_num(from),
            analysis::fmt_num(to),
            analysis::fmt_num(t0),
            analysis::fmt_num(t1)
        )));
    }
    if let Some(ts) = a.t_step {
        if !(ts >= from && ts < to) {
            return Err(bad_input(anyhow!(
                "--t-step {}: the step time must lie in the window [{}, {}) s",
                analysis::fmt_num(ts),
                analysis::fmt_num(from),
                analysis::fmt_num(to)
            )));
        }
    }
    let req = MetricsRequest {
        place: &place,
        signal: &a.signal,
        reference: a.reference.as_deref(),
        from,
        to,
        t_step: a.t_step,
    };
    let s = report::metrics_text(&req, t, y, r).map_err(|e| match e {
        MetricsTextError::Analysis(e) => analysis_failure(e),
        MetricsTextError::NothingComputed { place, error } => crate::failed(anyhow!(
            "{place}: {error}; give --reference for the tracking error"
        )),
    })?;
    std::io::stdout().lock().write_all(s.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use powerbond::analysis::fmt_num;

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
