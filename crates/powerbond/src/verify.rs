//! A convergence check: solve again with a tighter tolerance (and optionally another
//! method) and report how far every output moved.
//!
//! A result that changes when the tolerance is tightened was not converged: the solver's
//! error control accepted it, but it depends on the tolerance (an ill-conditioned model,
//! a chattering switch, a state that lives in the noise of its absolute tolerance). The
//! check solves the compiled system a second time, the *reference run*, with
//!
//! - the relative tolerance divided by [`VerifyOptions::factor`] (default 10) and every
//!   absolute tolerance divided by the same factor (a nominal tolerance `rtol * nominal`
//!   follows its `rtol`); a fixed-step method instead has its step divided by the factor;
//! - the same method as the checked run (what `auto` resolved to), or
//!   [`VerifyOptions::method`] when given;
//!
//! and compares the two on their common output instants. For every output column
//! (including energy columns, when the run has them) it reports the largest absolute
//! difference, divided by the output's range over the reference run (max - min; where
//! the output is constant, by its largest magnitude, or 1 when that is 0), and the time
//! where it occurs. Outputs whose relative difference exceeds
//! [`VerifyOptions::threshold`] (default 1e-3) become [`Warning`]s of the kind the run
//! summary and `warnings.csv` carry: the name `verify.OUTPUT`, the time of the largest
//! difference, its size (`extreme`) against the threshold (`limit`).
//!
//! ```
//! use powerbond::compile::{compile, CompileOptions};
//! use powerbond::model::load_str;
//! use powerbond::solve::SolverOptions;
//! use powerbond::verify::{check, VerifyOptions};
//!
//! let model = load_str("rc.toml", r#"
//! [model]
//! name = "rc"
//! [elements]
//! C1 = { type = "C", C = "1 F", q0 = "1 C", domain = "electrical" }
//! R1 = { type = "R", R = "1 Ohm" }
//! [bonds]
//! b1 = "C1 -> R1"
//! [outputs]
//! v = "C1.e"
//! "#)?;
//! let sys = compile(&model, &CompileOptions::default())?;
//! let opts = SolverOptions { t_end: 3.0, dt_out: 0.1, rtol: 1e-6, atol: vec![1e-9], ..SolverOptions::default() };
//! let report = check(&sys, &opts, &VerifyOptions::default())?;
//! assert!(report.warnings().is_empty(), "{report}");
//! assert!(report.outputs[0].relative < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::compile::System;
use crate::monitor::Warning;
use crate::sim::{simulate, SimResult};
use crate::solve::{Method, SolveError, SolverOptions};
use std::fmt;

/// Settings of the convergence check.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyOptions {
    /// How much tighter the reference run is: its rtol and atol are divided by this
    /// (a fixed step is divided by it). Must be > 1; default 10.
    pub factor: f64,
    /// Method of the reference run; `None` (default): the method the checked run used.
    pub method: Option<Method>,
    /// Relative difference (of the output's range) above which an output is flagged;
    /// default 1e-3.
    pub threshold: f64,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            factor: 10.0,
            method: None,
            threshold: 1e-3,
        }
    }
}

/// Why the check could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VerifyError {
    /// The options are unusable (factor <= 1, threshold not positive, ...).
    #[error("verify: {0}")]
    Options(String),
    /// The run to be checked stopped early, so there is nothing complete to compare.
    #[error("verify: the checked run failed ({0}); nothing to compare")]
    Checked(SolveError),
    /// The reference run (tighter tolerance or other method) failed.
    #[error("verify: the reference run ({method}, rtol {}) failed: {error}", short_e(*.rtol))]
    Reference {
        /// Method of the reference run.
        method: Method,
        /// Its relative tolerance.
        rtol: f64,
        /// What stopped it.
        error: SolveError,
    },
}

/// The comparison of one output column.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputDifference {
    /// Output name (the CSV column).
    pub name: String,
    /// Largest absolute difference between the runs, in the output's SI unit.
    pub absolute: f64,
    /// `absolute` divided by the output's range over the reference run (see the module
    /// documentation); dimensionless.
    pub relative: f64,
    /// Time (s) of the largest difference.
    pub t: f64,
    /// Number of output instants where the difference exceeds the threshold times the
    /// range.
    pub count: usize,
}

/// The result of [`check`] or [`compare`].
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyReport {
    /// Method of the checked run.
    pub method: Method,
    /// Relative tolerance of the checked run.
    pub rtol: f64,
    /// Method of the reference run.
    pub reference_method: Method,
    /// Relative tolerance of the reference run.
    pub reference_rtol: f64,
    /// Threshold used (relative to the range).
    pub threshold: f64,
    /// Number of output instants compared.
    pub instants: usize,
    /// One entry per output column, in the order of the run's columns.
    pub outputs: Vec<OutputDifference>,
}

impl VerifyReport {
    /// The outputs above the threshold, as warnings (`verify.NAME`), largest first.
    pub fn warnings(&self) -> Vec<Warning> {
        let mut v: Vec<&OutputDifference> = self
            .outputs
            .iter()
            .filter(|o| o.relative > self.threshold || o.relative.is_nan())
            .collect();
        v.sort_by(|a, b| b.relative.total_cmp(&a.relative));
        v.into_iter()
            .map(|o| Warning {
                name: format!("verify.{}", o.name),
                message: format!(
                    "output '{}' changes by {:.3e} of its range ({:.6e} in SI units) at t = {} s when solved again with {} at rtol {}: the result of {} at rtol {} is not converged (the extreme is the relative difference, the limit the threshold)",
                    o.name,
                    o.relative,
                    o.absolute,
                    fmt_t(o.t),
                    self.reference_method,
                    short_e(self.reference_rtol),
                    self.method,
                    short_e(self.rtol)
                ),
                first_t: o.t,
                last_t: o.t,
                count: o.count,
                of: self.instants,
                extreme: o.relative,
                limit: self.threshold,
                symbol: ">",
            })
            .collect()
    }

    /// The largest relative difference over all outputs (0 without outputs).
    pub fn worst(&self) -> f64 {
        self.outputs
            .iter()
            .map(|o| o.relative)
            .fold(0.0, |a, b| if b.is_nan() || b > a { b } else { a })
    }
}

impl fmt::Display for VerifyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "verify: {} rtol {} against {} rtol {}, {} instants, threshold {:e}",
            self.method,
            short_e(self.rtol),
            self.reference_method,
            short_e(self.reference_rtol),
            self.instants,
            self.threshold
        )?;
        for o in &self.outputs {
            let flag = if o.relative > self.threshold || o.relative.is_nan() {
                "  NOT CONVERGED"
            } else {
                ""
            };
            writeln!(
                f,
                "  {:<16} {:.3e} of range at t = {} s{flag}",
                o.name,
                o.relative,
                fmt_t(o.t)
            )?;
        }
        Ok(())
    }
}

/// A tolerance in a message: four significant digits (1e-11, not 1.0000000000000001e-11).
fn short_e(x: f64) -> String {
    let s = format!("{x:.3e}");
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => s,
    }
}

pub(crate) fn fmt_t(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

fn validate(v: &VerifyOptions) -> Result<(), VerifyError> {
    if !(v.factor > 1.0 && v.factor.is_finite()) {
        return Err(VerifyError::Options(format!(
            "the tightening factor must be a finite number > 1 (got {})",
            v.factor
        )));
    }
    if !(v.threshold > 0.0 && v.threshold.is_finite()) {
        return Err(VerifyError::Options(format!(
            "the threshold must be a finite positive number (got {})",
            v.threshold
        )));
    }
    if v.method == Some(Method::Auto) {
        return Err(VerifyError::Options(
            "the reference method must be a named method, not auto".into(),
        ));
    }
    Ok(())
}

/// The options of the reference run for a checked run with `opts` that used `used`.
pub fn reference_options(opts: &SolverOptions, used: Method, v: &VerifyOptions) -> SolverOptions {
    let mut r = opts.clone();
    r.method = v.method.unwrap_or(used);
    r.rtol = opts.rtol / v.factor;
    r.atol = opts.atol.iter().map(|a| a / v.factor).collect();
    if let Method::FixedStep { scheme, h } = r.method {
        r.method = Method::FixedStep {
            scheme,
            h: h / v.factor,
        };
    }
    // A tighter solve takes more steps; keep the step budget proportionate.
    r.max_steps = opts.max_steps.saturating_mul(v.factor.ceil() as usize);
    r
}

/// Solve `sys` with `opts` and check the result against a reference run.
pub fn check(
    sys: &System,
    opts: &SolverOptions,
    v: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    validate(v)?;
    let run = simulate(sys, opts);
    compare(sys, opts, &run, v)
}

/// Check a run already made (`run`, solved with `opts`) against a reference run.
pub fn compare(
    sys: &System,
    opts: &SolverOptions,
    run: &SimResult,
    v: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    validate(v)?;
    if let Some(e) = &run.error {
        return Err(VerifyError::Checked(e.clone()));
    }
    let ropts = reference_options(opts, run.method, v);
    let reference = simulate(sys, &ropts);
    if let Some(e) = &reference.error {
        return Err(VerifyError::Reference {
            method: ropts.method,
            rtol: ropts.rtol,
            error: e.clone(),
        });
    }
    Ok(differences(
        run,
        &reference,
        opts.rtol,
        ropts.rtol,
        v.threshold,
    ))
}

/// Compare two runs of the same system column by column (see the module documentation);
/// `reference` gives the ranges.
pub fn differences(
    run: &SimResult,
    reference: &SimResult,
    rtol: f64,
    reference_rtol: f64,
    threshold: f64,
) -> VerifyReport {
    let n = run.rows.len().min(reference.rows.len());
    let mut outputs = Vec::new();
    for (k, name) in run.names.iter().enumerate() {
        let Some(kr) = reference.names.iter().position(|m| m == name) else {
            continue;
        };
        let (mut lo, mut hi, mut mag) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for row in &reference.rows[..n] {
            let y = row[kr];
            lo = lo.min(y);
            hi = hi.max(y);
            mag = mag.max(y.abs());
        }
        let range = hi - lo;
        let scale = if range > 0.0 {
            range
        } else if mag > 0.0 {
            mag
        } else {
            1.0
        };
        let (mut absolute, mut t, mut count) = (0.0f64, run.t.first().copied().unwrap_or(0.0), 0);
        for i in 0..n {
            let d = (run.rows[i][k] - reference.rows[i][kr]).abs();
            let d = if d.is_nan() { f64::INFINITY } else { d };
            if d > absolute {
                absolute = d;
                t = run.t[i];
            }
            if d > threshold * scale {
                count += 1;
            }
        }
        outputs.push(OutputDifference {
            name: name.clone(),
            absolute,
            relative: absolute / scale,
            t,
            count,
        });
    }
    VerifyReport {
        method: run.method,
        rtol,
        reference_method: reference.method,
        reference_rtol,
        threshold,
        instants: n,
        outputs,
    }
}

/// Read the method of a `--verify[=METHOD]` flag or a `verify = "METHOD"` setting: an
/// empty text or `same` means the checked run's own method (`None`), anything else must
/// be a named method (`bdf`, `esdirk34`, `rk4:1e-4`, ...; not `auto`).
pub fn parse_method(s: &str) -> Result<Option<Method>, VerifyError> {
    let s = s.trim();
    if s.is_empty() || s.eq_ignore_ascii_case("same") {
        return Ok(None);
    }
    match s.parse::<Method>() {
        Ok(Method::Auto) => Err(VerifyError::Options(
            "the reference method must be a named method, not auto".into(),
        )),
        Ok(m) => Ok(Some(m)),
        Err(e) => Err(VerifyError::Options(format!("reference method '{s}': {e}"))),
    }
}

/// Check the finished run `run` (solved with `opts`) with [`compare`] and add what the
/// check found to the run's warnings: one `verify.OUTPUT` warning per output above the
/// threshold ([`VerifyReport::warnings`]), or a `verify` warning saying why the check
/// could not be made when the reference run failed. A run that itself stopped early is
/// left as it is (its error is the failure to report) and gives
/// [`VerifyError::Checked`].
pub fn annotate(
    sys: &System,
    opts: &SolverOptions,
    run: &mut SimResult,
    v: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    let out = compare(sys, opts, run, v);
    match &out {
        Ok(report) => run.warnings.extend(report.warnings()),
        Err(e @ VerifyError::Reference { .. }) => {
            let t = run.t.last().copied().unwrap_or(opts.t0);
            run.warnings.push(Warning {
                name: "verify".into(),
                message: format!(
                    "the convergence check could not be made, so the result is not verified: {e}"
                ),
                first_t: t,
                last_t: t,
                count: 0,
                of: run.t.len(),
                extreme: f64::NAN,
                limit: v.threshold,
                symbol: ">",
            })
        }
        Err(_) => {}
    }
    out
}

impl VerifyOptions {
    /// The options of a `--verify[=METHOD]` flag (`method` as [`parse_method`] reads it)
    /// with an optional threshold (default 1e-3), validated.
    pub fn from_flag(method: &str, threshold: Option<f64>) -> Result<VerifyOptions, VerifyError> {
        let v = VerifyOptions {
            method: parse_method(method)?,
            threshold: threshold.unwrap_or(VerifyOptions::default().threshold),
            ..VerifyOptions::default()
        };
        validate(&v)?;
        Ok(v)
    }
}
