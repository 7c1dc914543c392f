//! Operating points: the state a linearisation is taken about. The initial state, the
//! state of a simulation at a time ([`state_at`]), or a steady state found by Newton on the
//! right-hand side ([`steady_state_with`]); [`OperatingPoint`] names the choice (the `at`
//! of an experiment's `[frequency]` section and of `powerbond linearize --at`) and
//! [`find_operating_point`] finds it, with the held states and the settling run both the
//! CLI and the experiments use. [`frequency_response`] is the chain linearise → rates →
//! loop transfer → Bode that a frequency analysis runs about it.
//!
//! Units: times in s, states in their SI units.

use super::linearize::check_rows;
use super::{check_finite, AnalysisError};
use crate::compile::System;
use crate::sim::simulate_from;
use crate::solve::SolverOptions;

/// Where to linearise.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum OperatingPoint {
    /// The model's initial state at its start time.
    #[default]
    Initial,
    /// A steady state found by Newton from the initial state (or a settled state) at the
    /// start time, inputs at zero.
    Steady,
    /// The state at this time (s) of a simulation from the initial state.
    Time(f64),
}

/// `initial`, `steady` or `t=T` (T in s, an optional trailing `s`).
pub fn parse_operating_point(s: &str) -> Result<OperatingPoint, String> {
    let v = s.trim();
    match v {
        "initial" => return Ok(OperatingPoint::Initial),
        "steady" => return Ok(OperatingPoint::Steady),
        _ => {}
    }
    if let Some(rest) = v.strip_prefix("t=") {
        let num = rest.trim();
        let num = num.strip_suffix('s').map(str::trim_end).unwrap_or(num);
        if let Ok(t) = num.parse::<f64>() {
            if t.is_finite() {
                return Ok(OperatingPoint::Time(t));
            }
        }
        return Err(format!(
            "operating point '{s}': the time after 't=' must be a finite number of seconds, e.g. t=0.5"
        ));
    }
    Err(format!(
        "operating point '{s}': expected initial, steady or t=T (T in s, e.g. t=0.5)"
    ))
}

/// What [`find_operating_point`] is asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OperatingPointRequest {
    /// Where.
    pub at: OperatingPoint,
    /// With [`OperatingPoint::Steady`]: states the Newton search leaves at their initial
    /// value and whose derivative need not vanish (see [`SteadyStateOptions::hold`]).
    pub hold: Vec<String>,
    /// With [`OperatingPoint::Steady`]: start the Newton search from the state of a
    /// simulation of this length (s, > 0) instead of the initial state.
    pub settle: Option<f64>,
}

impl OperatingPointRequest {
    /// Check the request against itself (hold and settle need a steady point, settle is a
    /// positive time) before any work is done.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let steady = self.at == OperatingPoint::Steady;
        if !self.hold.is_empty() && !steady {
            return Err(AnalysisError::InvalidArgument(format!(
                "hold {}: holding states applies to the steady-state search (at = steady)",
                self.hold.join(", ")
            )));
        }
        if let Some(ts) = self.settle {
            if !steady {
                return Err(AnalysisError::InvalidArgument(
                    "settle applies to the steady-state search (at = steady)".into(),
                ));
            }
            if !(ts.is_finite() && ts > 0.0) {
                return Err(AnalysisError::InvalidArgument(format!(
                    "settle {ts}: must be a positive time in s"
                )));
            }
        }
        Ok(())
    }
}

/// An operating point found by [`find_operating_point`].
#[derive(Clone, Debug, PartialEq)]
pub struct FoundOperatingPoint {
    /// Time (s).
    pub t: f64,
    /// State.
    pub x: Vec<f64>,
    /// What it is, for a report: "the initial state", "a steady state", "the state of a
    /// simulation at t = 0.5 s".
    pub what: String,
    /// How it was found (Newton iterations and residual, undetermined and held states);
    /// lines beginning `warning:` are warnings.
    pub notes: Vec<String>,
}

/// Check that every name of `outputs` is an output of `sys` (before a possibly long
/// search for an operating point): else [`AnalysisError::UnknownOutput`] naming the
/// system's outputs.
pub fn check_outputs(sys: &System, outputs: &[&str]) -> Result<(), AnalysisError> {
    let known = sys.output_names();
    match outputs.iter().find(|o| !known.iter().any(|k| k == *o)) {
        Some(o) => Err(AnalysisError::UnknownOutput {
            name: o.to_string(),
            known: known.join(", "),
        }),
        None => Ok(()),
    }
}

/// Find the operating point `req` of `sys`; `opts` are the simulation settings (start
/// time, tolerances) of the runs a time or settled point needs.
pub fn find_operating_point(
    sys: &System,
    req: &OperatingPointRequest,
    opts: &SolverOptions,
) -> Result<FoundOperatingPoint, AnalysisError> {
    req.validate()?;
    let t0 = opts.t0;
    match req.at {
        OperatingPoint::Initial => Ok(FoundOperatingPoint {
            t: t0,
            x: sys.x0().to_vec(),
            what: "the initial state".into(),
            notes: vec![],
        }),
        OperatingPoint::Steady => {
            // Held states keep their initial value, also after settling.
            let guess = match req.settle {
                Some(ts) => {
                    let mut x = state_at(sys, t0 + ts, opts)?;
                    for h in &req.hold {
                        if let Some(i) = sys.state_names().iter().position(|s| s == h) {
                            x[i] = sys.x0()[i];
                        }
                    }
                    x
                }
                None => sys.x0().to_vec(),
            };
            let ss = steady_state_with(
                sys,
                &guess,
                t0,
                &SteadyStateOptions {
                    hold: req.hold.clone(),
                    ..Default::default()
                },
            )?;
            let from = match req.settle {
                Some(ts) => format!("the state simulated at t = {} s", super::fmt_num(t0 + ts)),
                None => "the initial state".to_string(),
            };
            let mut notes = vec![format!(
                "steady state found by Newton from {from} in {} iteration{}, largest |dx/dt| {}",
                ss.iterations,
                if ss.iterations == 1 { "" } else { "s" },
                super::fmt_num(ss.residual)
            )];
            if !ss.undetermined.is_empty() {
                notes.push(format!(
                    "warning: the equations leave {} undetermined; they keep their initial values",
                    ss.undetermined.join(", ")
                ));
            }
            if !req.hold.is_empty() {
                notes.push(format!(
                    "held at their initial values (their derivative is not zero): {}",
                    req.hold.join(", ")
                ));
            }
            Ok(FoundOperatingPoint {
                t: t0,
                x: ss.x,
                what: "a steady state".into(),
                notes,
            })
        }
        OperatingPoint::Time(t) => {
            if t < t0 {
                return Err(AnalysisError::InvalidArgument(format!(
                    "at t={t}: the time must not precede the start time {t0} s"
                )));
            }
            let x = state_at(sys, t, opts)?;
            Ok(FoundOperatingPoint {
                t,
                x,
                what: format!("the state of a simulation at t = {} s", super::fmt_num(t)),
                notes: vec![],
            })
        }
    }
}

/// Which transfer function a frequency analysis shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Response {
    /// `input -> output` of the linearised model.
    #[default]
    Direct,
    /// The loop transfer function `L` of the feedback loop broken at the signal `input`
    /// (`output` must be that signal's value), see
    /// [`LinearModel::loop_transfer`](super::LinearModel::loop_transfer).
    Loop,
}

/// A frequency analysis about an operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyRequest {
    /// Input (source, signal or parameter name; compiled as a linearisation input).
    pub input: String,
    /// Output name.
    pub output: String,
    /// Inputs carrying the 1st, 2nd, ... time derivative of `input`, see
    /// [`LinearModel::with_rates`](super::LinearModel::with_rates).
    pub rates: Vec<String>,
    /// Direct response or loop transfer function.
    pub response: Response,
    /// Lowest frequency (Hz, > 0).
    pub f_min: f64,
    /// Highest frequency (Hz, > `f_min`).
    pub f_max: f64,
    /// Grid points (logarithmically spaced, >= 2).
    pub points: usize,
}

/// What [`frequency_response`] gives: the response, and the linear models it came from.
#[derive(Clone, Debug)]
pub struct FrequencyAnalysis {
    /// The response on the grid.
    pub response: super::FrequencyResponse,
    /// The linear model whose response it is (`L` for a loop, with output `"L"`).
    pub model: super::LinearModel,
    /// The linear model `input (with its rates) -> output` before the loop was broken (the
    /// closed loop when [`Response::Loop`]; equal to `model` otherwise).
    pub closed_loop: super::LinearModel,
    /// The output name of `model`: `output`, or `"L"` for a loop.
    pub output: String,
}

/// Linearise `sys` about `(t, x)`, add the input's rates, break the loop if asked and
/// compute the frequency response on the grid of `req`.
pub fn frequency_response(
    sys: &System,
    t: f64,
    x: &[f64],
    req: &FrequencyRequest,
) -> Result<FrequencyAnalysis, AnalysisError> {
    let lm = super::linearize(sys, t, x, &[req.output.as_str()])?;
    let lm = if req.rates.is_empty() {
        lm
    } else {
        let r: Vec<&str> = req.rates.iter().map(String::as_str).collect();
        lm.with_rates(&req.input, &r)?
    };
    let (model, output) = match req.response {
        Response::Direct => (lm.clone(), req.output.clone()),
        Response::Loop => (lm.loop_transfer(&req.input, &req.output)?, "L".to_string()),
    };
    let response = super::bode(
        &model, &req.input, &output, req.f_min, req.f_max, req.points,
    )?;
    Ok(FrequencyAnalysis {
        response,
        model,
        closed_loop: lm,
        output,
    })
}

/// The state at time `t` of a simulation of `sys` from its initial state with `opts`
/// (its `t_end` is replaced by `t`; `t` must not precede `opts.t0`).
pub fn state_at(sys: &System, t: f64, opts: &SolverOptions) -> Result<Vec<f64>, AnalysisError> {
    if !t.is_finite() || t < opts.t0 {
        return Err(AnalysisError::InvalidArgument(format!(
            "operating-point time {t} s must be finite and not before the start time {} s",
            opts.t0
        )));
    }
    if t == opts.t0 {
        return Ok(sys.x0().to_vec());
    }
    let mut o = opts.clone();
    o.t_end = t;
    if !(o.dt_out > 0.0 && o.dt_out <= t - o.t0) {
        o.dt_out = t - o.t0;
    }
    let r = simulate_from(sys, sys.x0(), &o);
    if let Some(e) = r.error {
        return Err(AnalysisError::Simulation(e.to_string()));
    }
    match (r.t.last(), r.states.last()) {
        (Some(&tl), Some(x)) if (tl - t).abs() <= 1e-9 * t.abs().max(1.0) => Ok(x.clone()),
        (Some(&tl), _) => Err(AnalysisError::Simulation(format!(
            "the run ended at t = {tl} s instead of {t} s"
        ))),
        _ => Err(AnalysisError::Simulation(
            "the run produced no output".into(),
        )),
    }
}

/// Options of [`steady_state_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyStateOptions {
    /// Most Newton iterations.
    pub max_iterations: usize,
    /// Relative tolerance on the Newton step (per state).
    pub rtol: f64,
    /// Absolute tolerance on the Newton step, in state units (per state).
    pub atol: f64,
    /// Relative threshold on the singular values of the equilibrated Jacobian below which
    /// a direction counts as undetermined.
    pub singular_tol: f64,
    /// States held at their guess: their own derivative need not vanish and they take no
    /// part in the Newton iteration. For a state that feeds nothing back, e.g. the integral
    /// of a controller with `K_i = 0`, which drifts with the remaining error at any
    /// operating point; the linearisation about the result is still exact.
    pub hold: Vec<String>,
}

impl Default for SteadyStateOptions {
    fn default() -> Self {
        SteadyStateOptions {
            max_iterations: 50,
            rtol: 1e-10,
            atol: 1e-12,
            singular_tol: 1e-11,
            hold: Vec::new(),
        }
    }
}

/// A steady state found by [`steady_state_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyState {
    /// The state where dx/dt = 0.
    pub x: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Largest |dx_i/dt| left (state units per second).
    pub residual: f64,
    /// States the equations leave undetermined (singular Jacobian with a consistent
    /// right-hand side): they keep the value of the guess (minimum-norm Newton steps).
    pub undetermined: Vec<String>,
}

/// The steady state of `sys` at time `t` (inputs at 0) nearest `x_guess`: Newton with the
/// exact Jacobian, see [`steady_state_with`] with the default options.
pub fn steady_state(sys: &System, x_guess: &[f64], t: f64) -> Result<Vec<f64>, AnalysisError> {
    steady_state_with(sys, x_guess, t, &SteadyStateOptions::default()).map(|s| s.x)
}

/// Newton's method on `f(t, x) = 0` with the exact Jacobian.
///
/// Each step solves the row- and column-equilibrated Newton system by a truncated SVD
/// (a least-squares, minimum-norm step when the Jacobian is singular) and is damped by a
/// backtracking line search on the equilibrated residual. Converged when the step is within
/// `rtol |x_i| + atol` for every state and the residual is consistent. Errors: no
/// convergence ([`AnalysisError::SteadyStateNotFound`], naming the state with the largest
/// residual), or a singular Jacobian with a right-hand side that cannot vanish
/// ([`AnalysisError::NoEquilibrium`], naming the undetermined states). States named in
/// [`SteadyStateOptions::hold`] keep their guess and their derivative is left out.
pub fn steady_state_with(
    sys: &System,
    x_guess: &[f64],
    t: f64,
    opts: &SteadyStateOptions,
) -> Result<SteadyState, AnalysisError> {
    let n = sys.n_states();
    if x_guess.len() != n {
        return Err(AnalysisError::Dimension {
            what: "steady-state guess".into(),
            expected: n,
            got: x_guess.len(),
        });
    }
    check_finite("steady-state guess", x_guess)?;
    if !(opts.rtol >= 0.0 && opts.atol > 0.0 && opts.singular_tol >= 0.0) {
        return Err(AnalysisError::InvalidArgument(
            "steady-state tolerances must be non-negative (atol > 0)".into(),
        ));
    }
    let names = sys.state_names();
    let mut held = vec![false; n];
    for h in &opts.hold {
        let i = names.iter().position(|s| s == h).ok_or_else(|| {
            AnalysisError::InvalidArgument(format!(
                "the held state '{h}' is not a state of the system (its states are: {})",
                names.join(", ")
            ))
        })?;
        held[i] = true;
    }
    // Held states: their derivative is not part of the residual.
    let rhs = |x: &[f64], f: &mut [f64]| {
        sys.rhs(t, x, f);
        for (fi, h) in f.iter_mut().zip(&held) {
            if *h && fi.is_finite() {
                *fi = 0.0;
            }
        }
    };
    let mut x = x_guess.to_vec();
    let mut f = vec![0.0; n];
    rhs(&x, &mut f);
    check_finite("dx/dt at the steady-state guess", &f)?;
    if n == 0 {
        return Ok(SteadyState {
            x,
            iterations: 0,
            residual: 0.0,
            undetermined: vec![],
        });
    }
    let f_guess: Vec<f64> = f.iter().map(|v| v.abs()).collect();
    let pattern = sys.jacobian_pattern();
    let mut vals = vec![0.0; pattern.len()];
    let worst = |f: &[f64], tol: &[f64]| -> usize {
        let mut k = 0;
        let mut w = -1.0;
        for i in 0..f.len() {
            let r = f[i].abs() / tol[i].max(f64::MIN_POSITIVE);
            if r > w {
                w = r;
                k = i;
            }
        }
        k
    };
    let mut last_tol = vec![f64::MIN_POSITIVE; n];
    for it in 0..opts.max_iterations {
        sys.jacobian(t, &x, &mut vals);
        let mut jac = vec![vec![0.0; n]; n];
        for (&(i, j), &v) in pattern.iter().zip(&vals) {
            jac[i][j] += v;
        }
        // A held state: unit row, empty column, zero residual, so its Newton step is 0.
        for i in (0..n).filter(|&i| held[i]) {
            for row in jac.iter_mut() {
                row[i] = 0.0;
            }
            jac[i].iter_mut().for_each(|v| *v = 0.0);
            jac[i][i] = 1.0;
        }
        check_rows("the Jacobian during the steady-state search", &jac)?;
        let step = newton_step(&jac, &f, opts.singular_tol)?;
        // Residual tolerance per state: roundoff of the terms J_ij x_j, and a relative
        // decrease from the guess.
        let tol: Vec<f64> = (0..n)
            .map(|i| {
                let s: f64 = (0..n)
                    .map(|j| jac[i][j].abs() * (x[j].abs() + opts.atol))
                    .sum();
                1e-9 * s + 1e-9 * f_guess[i]
            })
            .collect();
        last_tol.clone_from(&tol);
        let step_ok = (0..n).all(|i| step.delta[i].abs() <= opts.rtol * x[i].abs() + opts.atol);
        let resid_ok = (0..n).all(|i| f[i].abs() <= tol[i]);
        let undetermined: Vec<String> =
            step.null_states.iter().map(|&i| names[i].clone()).collect();
        if step_ok && (resid_ok || step.null_states.is_empty()) {
            // Take the (tiny) last step when it does not increase the residual.
            let xn: Vec<f64> = x.iter().zip(&step.delta).map(|(a, d)| a + d).collect();
            let mut fnew = vec![0.0; n];
            rhs(&xn, &mut fnew);
            let (x, f) = if fnew.iter().all(|v| v.is_finite())
                && merit(&fnew, &step.row_scale) <= merit(&f, &step.row_scale)
            {
                (xn, fnew)
            } else {
                (x, f)
            };
            return Ok(SteadyState {
                x,
                iterations: it,
                residual: f.iter().fold(0.0, |m, v| m.max(v.abs())),
                undetermined,
            });
        }
        if step_ok {
            let k = worst(&f, &tol);
            return Err(AnalysisError::NoEquilibrium {
                state: names[k].clone(),
                residual: f[k],
                undetermined,
            });
        }
        // Backtracking line search on the equilibrated residual.
        let m0 = merit(&f, &step.row_scale);
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..30 {
            let xn: Vec<f64> = x
                .iter()
                .zip(&step.delta)
                .map(|(a, d)| a + lambda * d)
                .collect();
            let mut fnew = vec![0.0; n];
            rhs(&xn, &mut fnew);
            if fnew.iter().all(|v| v.is_finite()) {
                let m1 = merit(&fnew, &step.row_scale);
                if m1 <= (1.0 - 1e-4 * lambda) * m0 || m0 == 0.0 {
                    accepted = Some((xn, fnew));
                    break;
                }
            }
            lambda *= 0.5;
        }
        match accepted {
            Some((xn, fnew)) => {
                x = xn;
                f = fnew;
            }
            None => {
                let k = worst(&f, &tol);
                let hint = if step.null_states.is_empty() {
                    "; the line search found no decrease along the Newton direction (try another guess)".to_string()
                } else {
                    format!(
                        "; the Jacobian is singular in {} (try another guess)",
                        undetermined.join(", ")
                    )
                };
                return Err(AnalysisError::SteadyStateNotFound {
                    iterations: it + 1,
                    residual: f[k].abs(),
                    state: names[k].clone(),
                    hint,
                });
            }
        }
    }
    let k = worst(&f, &last_tol);
    Err(AnalysisError::SteadyStateNotFound {
        iterations: opts.max_iterations,
        residual: f[k].abs(),
        state: names[k].clone(),
        hint: String::new(),
    })
}

fn merit(f: &[f64], row_scale: &[f64]) -> f64 {
    f.iter()
        .zip(row_scale)
        .map(|(v, r)| (v * r) * (v * r))
        .sum::<f64>()
        .sqrt()
}

struct Step {
    delta: Vec<f64>,
    row_scale: Vec<f64>,
    /// States with a large component in a null direction of the Jacobian.
    null_states: Vec<usize>,
}

/// Newton step `J delta = -f` on the equilibrated system `(R J C) y = -R f`, `delta = C y`,
/// by a truncated SVD.
fn newton_step(jac: &[Vec<f64>], f: &[f64], singular_tol: f64) -> Result<Step, AnalysisError> {
    let n = f.len();
    let mut r = vec![1.0; n];
    let mut c = vec![1.0; n];
    for _ in 0..4 {
        for i in 0..n {
            let m = (0..n).fold(0.0f64, |m, j| m.max((jac[i][j] * c[j]).abs()));
            r[i] = if m > 0.0 && m.is_finite() {
                1.0 / m
            } else {
                1.0
            };
        }
        for j in 0..n {
            let m = (0..n).fold(0.0f64, |m, i| m.max((r[i] * jac[i][j]).abs()));
            c[j] = if m > 0.0 && m.is_finite() {
                1.0 / m
            } else {
                1.0
            };
        }
    }
    let js = faer::Mat::<f64>::from_fn(n, n, |i, j| r[i] * jac[i][j] * c[j]);
    let svd = js
        .svd()
        .map_err(|_| AnalysisError::Eigen("the SVD of the Jacobian".into()))?;
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let smax = (0..n).fold(0.0f64, |m, k| m.max(s[k]));
    let thr = singular_tol * smax;
    let mut y = vec![0.0; n];
    let mut null_states = Vec::new();
    for k in 0..n {
        if s[k] > thr && s[k] > 0.0 {
            // y += v_k (u_k . (-R f)) / s_k
            let proj: f64 = (0..n).map(|i| u[(i, k)] * (-r[i] * f[i])).sum();
            let coef = proj / s[k];
            for (j, yj) in y.iter_mut().enumerate() {
                *yj += v[(j, k)] * coef;
            }
        } else {
            for j in 0..n {
                if v[(j, k)].abs() > 0.3 && !null_states.contains(&j) {
                    null_states.push(j);
                }
            }
        }
    }
    null_states.sort_unstable();
    let delta = y.iter().zip(&c).map(|(a, b)| a * b).collect();
    Ok(Step {
        delta,
        row_scale: r,
        null_states,
    })
}
