//! Analysis of compiled systems: linearisation about an operating point, steady states,
//! frequency response (Bode, margins, poles, zeros) and time-domain metrics of signals.
//!
//! * [`linearize`](mod@linearize): `dx/dt = A dx + B du`, `dy = C dx + D du` from the exact
//!   symbolic Jacobian and partial derivatives of the compiled [`System`](crate::compile::System);
//!   operating points from the initial state, a simulation ([`state_at`]) or Newton on the
//!   right-hand side ([`steady_state`]); writers for CSV, MATLAB and Python.
//! * [`operating`]: where to linearise ([`OperatingPoint`], found by
//!   [`find_operating_point`]) and the frequency analysis about it ([`frequency_response`]:
//!   linearise, add rates, break the loop, Bode), shared by `powerbond linearize`/`bode` and
//!   the experiments.
//! * [`freq`]: `H(jw) = C (jwI - A)^-1 B + D` on a logarithmic grid ([`bode`]), with refined
//!   peak, bandwidth, phase crossing, gain and phase margins, poles and SISO zeros.
//! * [`report`]: the results as text (tables of operating points and matrices, modes,
//!   the summary of a frequency response, step and tracking metrics) for every front-end.
//! * [`metrics`]: rise time, settling time, overshoot, steady-state and tracking error of a
//!   sampled signal.
//!
//! Units: time in seconds, frequency in Hz (arguments and grids) or rad/s (where named
//! `_rad_s`), magnitudes in dB (`20 log10 |H|`) or absolute, phases in degrees.
//!
//! # Example: the poles of a mass-spring-damper
//!
//! `m x'' + b x' + k x = 0` with m = 2 kg, b = 4 N s/m, k = 200 N/m has the poles
//! `-b/(2m) ± j sqrt(k/m - (b/(2m))^2) = -1 ± j sqrt(99)` rad/s:
//!
//! ```
//! use powerbond::analysis::{linearize, poles};
//!
//! let model = powerbond::model::load_str(
//!     "msd.toml",
//!     r#"
//!     [model]
//!     name = "msd"
//!     [parameters]
//!     m = "2 kg"
//!     b = "4 N*s/m"
//!     k = "200 N/m"
//!     [elements]
//!     J = { type = "1" }
//!     M = { type = "I", I = "m", domain = "translation" }
//!     K = { type = "C", C = "1/k" }
//!     D = { type = "R", R = "b" }
//!     [bonds]
//!     b1 = "J -> M"
//!     b2 = "J -> K"
//!     b3 = "J -> D"
//!     "#,
//! )?;
//! let sys = powerbond::compile::compile(&model, &Default::default())?;
//! // Linear already, so any operating point gives the same A; take the initial state.
//! let lm = linearize(&sys, 0.0, sys.x0(), &[])?;
//! let p = poles(&lm)?;
//! assert_eq!(p.len(), 2);
//! for s in &p {
//!     assert!((s.re + 1.0).abs() < 1e-9, "{s:?}");
//!     assert!((s.im.abs() - 99f64.sqrt()).abs() < 1e-9, "{s:?}");
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod freq;
pub mod linearize;
pub mod metrics;
pub mod operating;
pub mod report;
pub mod table;

pub use freq::{
    bode, dc_gain, modes, poles, response_at, zeros, Complex64, FrequencyResponse, Margins, Mode,
    Peak,
};
pub use linearize::{linearize, LinearModel, Matrix};
pub use metrics::{step_metrics, tracking_error, StepMetrics, StepOptions, TrackingError};
pub use operating::{
    check_outputs, find_operating_point, frequency_response, parse_operating_point, state_at,
    steady_state, steady_state_with, FoundOperatingPoint, FrequencyAnalysis, FrequencyRequest,
    OperatingPoint, OperatingPointRequest, Response, SteadyState, SteadyStateOptions,
};

/// What can go wrong in an analysis. Each message names the quantity that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// An output name that the system does not have.
    #[error("unknown output '{name}' (the system's outputs are: {known})")]
    UnknownOutput {
        /// The name given.
        name: String,
        /// The outputs the system (or linear model) has.
        known: String,
    },
    /// An input name that is not among the linearisation inputs.
    #[error("unknown input '{name}' ({known})")]
    UnknownInput {
        /// The name given.
        name: String,
        /// The inputs available, or a hint how to declare them.
        known: String,
    },
    /// A vector of the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Dimension {
        /// Which vector.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinity where a finite number is needed.
    #[error("{what} is not finite ({value}){at}", at = at_index(*.index))]
    NonFinite {
        /// Which quantity.
        what: String,
        /// Index of the offending entry, if it is one entry of a vector.
        index: Option<usize>,
        /// The value found.
        value: f64,
    },
    /// An argument out of its range.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// Newton on the right-hand side did not converge.
    #[error("steady state not found after {iterations} Newton iterations (residual {residual:.3e} in state {state}){hint}")]
    SteadyStateNotFound {
        /// Iterations done.
        iterations: usize,
        /// Largest |dx/dt| left (state units per second).
        residual: f64,
        /// The state whose derivative is largest.
        state: String,
        /// Extra explanation (may be empty).
        hint: String,
    },
    /// The Jacobian is singular and the right-hand side cannot vanish: no equilibrium.
    #[error("no steady state: d({state})/dt = {residual:.3e} cannot be made zero; the Jacobian is singular and leaves {} undetermined (an integrator without restoring term, e.g. a position or a level fed by a constant flow)", undetermined.join(", "))]
    NoEquilibrium {
        /// The state whose derivative stays largest.
        state: String,
        /// Its derivative (state units per second).
        residual: f64,
        /// States in the null space of the Jacobian.
        undetermined: Vec<String>,
    },
    /// A simulation needed for the operating point failed.
    #[error("simulation to the operating point failed: {0}")]
    Simulation(String),
    /// An eigenvalue or generalized eigenvalue computation did not converge.
    #[error("{0} did not converge")]
    Eigen(String),
    /// The frequency response is not finite (a pole on the imaginary axis).
    #[error("the frequency response from {input} to {output} is not finite at {frequency_hz} Hz (a pole on the imaginary axis)")]
    SingularResponse {
        /// Input name.
        input: String,
        /// Output name.
        output: String,
        /// Frequency (Hz).
        frequency_hz: f64,
    },
    /// A signal given to a metric is unusable.
    #[error("signal {what}: {problem}")]
    Signal {
        /// Which signal ("y", "reference", "t").
        what: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A step metric asked of a signal that does not move.
    #[error("the step is zero: the signal starts at {initial} and ends at {final_value}, so step-relative metrics are undefined")]
    ZeroStep {
        /// Initial value.
        initial: f64,
        /// Final value.
        final_value: f64,
    },
}

/// A number for reports: seven significant digits, trailing zeros dropped; scientific
/// notation outside [1e-3, 1e7) (`238.8535`, `1e-5`, `-2.5e7`).
pub fn fmt_num(v: f64) -> String {
    fmt_sig(v, 7)
}

/// `v` with `sig` significant digits in the style of [`fmt_num`].
pub fn fmt_sig(v: f64, sig: i32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e7).contains(&a) {
        let decimals = (sig - 1 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    } else {
        let s = format!("{:.*e}", (sig - 1).max(0) as usize, v);
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

fn at_index(i: Option<usize>) -> String {
    match i {
        Some(i) => format!(" at index {i}"),
        None => String::new(),
    }
}

/// Check that every entry is finite.
pub(crate) fn check_finite(what: &str, v: &[f64]) -> Result<(), AnalysisError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(AnalysisError::NonFinite {
            what: what.to_string(),
            index: Some(i),
            value: v[i],
        }),
        None => Ok(()),
    }
}
