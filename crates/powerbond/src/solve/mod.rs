//! Time integration of the compiled state equations `x' = f(t, x)`.
//!
//! One entry point, [`solve`], integrates an [`OdeSystem`] from `t0` to `t_end` and returns the
//! states on a uniform output grid, the located events and the solver statistics. The adaptive
//! methods ([`Method::Bdf`], [`Method::Esdirk`], [`Method::Explicit`]) are the `diffsol` crate's
//! BDF, ESDIRK34 and Tsit45 integrators driven step by step through an adapter that feeds them
//! our exact sparse Jacobian; the fixed-step schemes, the output grid, event location, time
//! events and every error check are ours. See `docs/solvers.md` for the measurements behind
//! the choice.
//!
//! # What the driver guarantees
//! * Output at exactly `t0, t0 + dt_out, t0 + 2 dt_out, …` and `t_end` (the last point is
//!   exactly `t_end`), taken from the integrator's dense output, never by forcing steps.
//! * Sign changes of [`OdeSystem::roots`] are looked for after every accepted step and located
//!   on the interpolant by the Illinois method to about `1e-12` relative in time; the integrator
//!   is restarted just past the crossing (the right-hand side may be discontinuous there) and
//!   the crossing is recorded in [`Solution::events`].
//! * Chattering guard: after root `i` fires it is *disarmed* until `|g_i|` has left a band of
//!   `1e-8 × max(1e-6, largest |g_i| seen so far)`; and if more than [`MAX_EVENT_BURST`] root
//!   events follow each other closer than `1e-6 × (t_end - t0)` apart the solve stops with
//!   [`SolveError::Chattering`].
//! * [`OdeSystem::time_events`] are never stepped over: the integrator stops exactly on each and
//!   restarts there.
//! * Any non-finite state, or a failure caused by a non-finite right-hand side, ends the solve
//!   with [`SolveError::NonFinite`]; nothing loops and no NaN is returned as a success.
//!
//! # Threading
//! The trait takes `&self` and does not require `Send` or `Sync`; a solve runs on the calling
//! thread (faer may use its own thread pool for large sparse factorizations).

mod counted;
mod driver;
mod ds;
mod ds_eqn;
mod fixed;
mod sparse_lu;
pub mod stability;
#[cfg(test)]
mod tests;

use std::fmt;
use std::str::FromStr;
use std::time::Duration;

/// `x' = f(t, x)` with an exact sparse Jacobian and zero-crossing functions. Methods take
/// `&self`; implementers use interior mutability for scratch space.
pub trait OdeSystem {
    /// Number of states `n`.
    fn n_states(&self) -> usize;
    /// Writes `f(t, x)` into `dx` (length `n`).
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// Structural non-zeros of df/dx as (row, col), sorted by column then row, no duplicates.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)>;
    /// Values of df/dx at the pattern's entries, same order.
    fn jacobian(&self, t: f64, x: &[f64], values: &mut [f64]);
    /// Number of switching functions; the solver locates their sign changes (events).
    fn n_roots(&self) -> usize {
        0
    }
    /// Writes the switching functions `g(t, x)` into `g` (length [`OdeSystem::n_roots`]).
    fn roots(&self, _t: f64, _x: &[f64], _g: &mut [f64]) {}
    /// Instants in (t0, t_end] where f is discontinuous in t (a switching source): the solver
    /// stops exactly there and restarts.
    fn time_events(&self, _t0: f64, _t_end: f64) -> Vec<f64> {
        Vec::new()
    }
    /// Why the right-hand side (feeding state `index`) is non-finite at `(t, x)`: which
    /// part of the model produced the first non-finite value and from which inputs.
    /// `None` (the default): no explanation.
    fn explain_non_finite(&self, _t: f64, _x: &[f64], _index: usize) -> Option<String> {
        None
    }
    /// The name of state `index`, for messages (`None`: unnamed).
    fn state_name(&self, _index: usize) -> Option<String> {
        None
    }
}

/// A time (s) for messages: the shortest text that reads back as the same number, in
/// exponent form when very large or small (`1e300`, `2.5e-9`, `0.125`, `3`), never
/// hundreds of digits.
pub fn fmt_time(t: f64) -> String {
    let a = t.abs();
    if a == 0.0 || (1e-4..1e7).contains(&a) || !a.is_finite() {
        format!("{t}")
    } else {
        format!("{t:e}")
    }
}

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Tsit45 when the Jacobian's spectral radius at `t0` says the problem is not stiff,
    /// else ESDIRK34 when it has many lightly damped stiff oscillatory pairs, else BDF (see
    /// [`auto_choice`]). The default.
    Auto,
    /// Variable-order (1–5) BDF (`diffsol::Bdf`), for stiff problems.
    Bdf,
    /// L-stable ESDIRK34 (`diffsol` ESDIRK34 tableau), one-step and robust on lightly damped
    /// stiff systems.
    Esdirk,
    /// TR-BDF2 (`diffsol` tableau): L-stable, second order, one-step.
    TrBdf2,
    /// Adaptive explicit Tsit45 (`diffsol` Tsitouras 5(4)), for non-stiff problems.
    Explicit,
    /// A fixed-step scheme with step `h` (the last step before a stop is shortened).
    FixedStep {
        /// The scheme.
        scheme: FixedScheme,
        /// Step size in seconds (> 0).
        h: f64,
    },
}

/// Fixed-step schemes (ours).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixedScheme {
    /// Linearly implicit (Rosenbrock) Euler with the exact Jacobian:
    /// `(I - h J) k = f(t, x)`, `x += h k`. First order, L-stable.
    LinearlyImplicitEuler,
    /// Classical fourth-order Runge–Kutta.
    Rk4,
}

/// The names [`Method::from_str`] accepts.
pub const METHOD_NAMES: &str =
    "auto, bdf, esdirk, tr-bdf2, explicit (or rk45, tsit45), fixed-rosenbrock:<h> (or lie:<h>), rk4:<h>";

impl FromStr for Method {
    type Err = SolveError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        let bad = || {
            SolveError::InvalidOptions(format!(
                "unknown solver method '{s}': valid methods are {METHOD_NAMES}"
            ))
        };
        let (name, arg) = match lower.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (lower.as_str(), None),
        };
        let scheme = match name {
            "auto" | "bdf" | "esdirk" | "esdirk34" | "tr-bdf2" | "trbdf2" | "explicit" | "rk45"
            | "tsit45"
                if arg.is_some() =>
            {
                return Err(bad())
            }
            "auto" => return Ok(Method::Auto),
            "bdf" => return Ok(Method::Bdf),
            "esdirk" | "esdirk34" => return Ok(Method::Esdirk),
            "tr-bdf2" | "trbdf2" => return Ok(Method::TrBdf2),
            "explicit" | "rk45" | "tsit45" => return Ok(Method::Explicit),
            "fixed-rosenbrock" | "rosenbrock" | "lie" | "linearly-implicit-euler" => {
                FixedScheme::LinearlyImplicitEuler
            }
            "rk4" => FixedScheme::Rk4,
            _ => return Err(bad()),
        };
        let Some(arg) = arg else {
            return Err(SolveError::InvalidOptions(format!(
                "solver method '{s}' needs a step size, e.g. '{name}:1e-4'"
            )));
        };
        let h: f64 = arg.parse().map_err(|_| {
            SolveError::InvalidOptions(format!("step size '{arg}' in '{s}' is not a number"))
        })?;
        if !(h.is_finite() && h > 0.0) {
            return Err(SolveError::InvalidOptions(format!(
                "step size in '{s}' must be positive and finite"
            )));
        }
        Ok(Method::FixedStep { scheme, h })
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Method::Auto => write!(f, "auto"),
            Method::Bdf => write!(f, "bdf"),
            Method::Esdirk => write!(f, "esdirk"),
            Method::TrBdf2 => write!(f, "tr-bdf2"),
            Method::Explicit => write!(f, "explicit"),
            Method::FixedStep {
                scheme: FixedScheme::LinearlyImplicitEuler,
                h,
            } => write!(f, "fixed-rosenbrock:{h:e}"),
            Method::FixedStep {
                scheme: FixedScheme::Rk4,
                h,
            } => write!(f, "rk4:{h:e}"),
        }
    }
}

/// Options of [`solve`].
#[derive(Debug, Clone)]
pub struct SolverOptions {
    /// Integration method.
    pub method: Method,
    /// Relative tolerance (> 0; ignored by the fixed-step schemes).
    pub rtol: f64,
    /// Absolute tolerance: one value for every state, or one per state (each > 0).
    pub atol: Vec<f64>,
    /// Start time.
    pub t0: f64,
    /// End time (> `t0`).
    pub t_end: f64,
    /// Output interval (> 0).
    pub dt_out: f64,
    /// Initial step hint for the adaptive methods (> 0 if given).
    pub h0: Option<f64>,
    /// Largest step of the adaptive methods (> 0 if given). For the `diffsol` methods it is
    /// enforced by a rolling stop time `t + h_max`, which lands steps on it.
    pub h_max: Option<f64>,
    /// Most accepted steps over the whole solve (all restarts together).
    pub max_steps: usize,
    /// Wall-clock budget, checked after every step.
    pub wall_clock_limit: Option<Duration>,
    /// Dense or sparse LU for the implicit methods.
    pub linear_solver: LinearSolverKind,
    /// Cancellation: when another thread (a signal handler, a GUI's stop button) sets the
    /// flag, the solve stops after the current step with [`SolveError::Interrupted`],
    /// keeping the output computed so far. Checked after every step, like the limits.
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// Which LU the implicit methods use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolverKind {
    /// Dense below [`SPARSE_THRESHOLD`] states, sparse from it on.
    #[default]
    Auto,
    /// Dense LU (nalgebra for `diffsol`, ours for the fixed-step scheme).
    Dense,
    /// Sparse LU (faer).
    Sparse,
}

impl LinearSolverKind {
    /// Whether a system of `n` states is solved with sparse LU.
    pub fn use_sparse(self, n: usize) -> bool {
        match self {
            LinearSolverKind::Auto => n >= SPARSE_THRESHOLD,
            LinearSolverKind::Dense => false,
            LinearSolverKind::Sparse => true,
        }
    }
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            method: Method::Auto,
            rtol: 1e-6,
            atol: vec![1e-9],
            t0: 0.0,
            t_end: 1.0,
            dt_out: 1e-2,
            h0: None,
            h_max: None,
            max_steps: 1_000_000,
            wall_clock_limit: None,
            linear_solver: LinearSolverKind::Auto,
            cancel: None,
        }
    }
}

/// Work counters of a solve.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts (error test or Newton failures).
    pub rejected_steps: usize,
    /// Calls of [`OdeSystem::rhs`].
    pub rhs_evals: usize,
    /// Calls of [`OdeSystem::jacobian`].
    pub jac_evals: usize,
    /// LU factorizations (for `diffsol`: its linear-solver setups).
    pub lu_factorizations: usize,
    /// Located root events.
    pub events: usize,
    /// Integrator restarts: at root events across which the right-hand side jumps, and
    /// at time events. Root events across which it is continuous (kinks such as `abs`,
    /// `min`, `max`, `clamp`) are recorded without a restart.
    pub restarts: usize,
}

impl std::fmt::Display for SolverStats {
    /// One line: `steps N (rejected R), rhs evaluations E, Jacobians J, LU factorisations
    /// L, events V (restarts S)` (what `powerbond simulate --stats` prints).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "steps {} (rejected {}), rhs evaluations {}, Jacobians {}, LU factorisations {}, events {} (restarts {})",
            self.steps,
            self.rejected_steps,
            self.rhs_evals,
            self.jac_evals,
            self.lu_factorizations,
            self.events,
            self.restarts
        )
    }
}

/// Result of [`solve`].
#[derive(Debug, Clone)]
pub struct Solution {
    /// Output times.
    pub t: Vec<f64>,
    /// States at each output time.
    pub x: Vec<Vec<f64>>,
    /// Located events: (time, root index).
    pub events: Vec<(f64, usize)>,
    /// Work counters.
    pub stats: SolverStats,
    /// What stopped the solve early; `t`/`x` keep what was computed up to then.
    pub error: Option<SolveError>,
    /// The method actually used (resolves [`Method::Auto`]).
    pub method: Method,
    /// With [`Method::Auto`]: what the choice was based on.
    pub auto: Option<AutoChoice>,
}

/// Where the output points of a solve go when they are not kept in the [`Solution`]
/// (see [`solve_into`]): a writer that streams them to disk, an accumulator.
pub trait OutputSink {
    /// One output point, in time order: the time (s) and the state there. An `Err`
    /// (its message) stops the solve with [`SolveError::Output`] at `t`.
    fn point(&mut self, t: f64, x: &[f64]) -> Result<(), String>;
}

/// Why a solve stopped early. Each names the time and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The adaptive step size fell below what the time resolution allows.
    #[error("step size {h:.3e} s too small at t = {} s", fmt_time(*t))]
    StepSizeTooSmall {
        /// Time reached.
        t: f64,
        /// Last step size.
        h: f64,
    },
    /// A state (or the right-hand side feeding it) became NaN or infinite.
    #[error("state {index} became non-finite (NaN or inf) at t = {} s", fmt_time(*t))]
    NonFinite {
        /// Time reached.
        t: f64,
        /// Index of the first offending state.
        index: usize,
    },
    /// [`SolveError::NonFinite`] with its source found: the state's name and which
    /// element's law gave the first non-finite value, with the values of its inputs.
    #[error("state {index} ({state}) became non-finite (NaN or inf) at t = {} s: {detail}", fmt_time(*t))]
    NonFiniteSource {
        /// Time reached.
        t: f64,
        /// Index of the first offending state.
        index: usize,
        /// Its name.
        state: String,
        /// The source: the element, its law's output and its inputs' values.
        detail: String,
    },
    /// [`SolverOptions::max_steps`] reached.
    #[error("maximum number of steps ({steps}) reached at t = {} s", fmt_time(*t))]
    MaxSteps {
        /// Time reached.
        t: f64,
        /// Steps taken.
        steps: usize,
    },
    /// The Newton iteration or the error test kept failing.
    #[error(
        "the integrator failed to converge at t = {} s (repeated Newton or error-test failures)", fmt_time(*t)
    )]
    ConvergenceFailure {
        /// Time reached.
        t: f64,
    },
    /// [`SolverOptions::wall_clock_limit`] exceeded.
    #[error("wall-clock limit of {limit:?} exceeded at t = {} s", fmt_time(*t))]
    WallClockLimit {
        /// Time reached.
        t: f64,
        /// The limit.
        limit: Duration,
    },
    /// [`SolverOptions::cancel`] was set: the run was stopped from outside (an
    /// interruption by SIGINT or SIGTERM in the `powerbond` tool).
    #[error("interrupted at t = {} s", fmt_time(*t))]
    Interrupted {
        /// Time reached (the last accepted step).
        t: f64,
    },
    /// Root events re-triggered too fast (see the chattering rule in the module docs).
    #[error("root {root} chatters at t = {} s: {count} events in quick succession", fmt_time(*t))]
    Chattering {
        /// Time reached.
        t: f64,
        /// The root that fired last.
        root: usize,
        /// Events in the burst.
        count: usize,
    },
    /// The Jacobian (I - γ h J) could not be factorized.
    #[error("singular iteration matrix at t = {} s", fmt_time(*t))]
    SingularMatrix {
        /// Time reached.
        t: f64,
    },
    /// The model's Jacobian pattern is malformed.
    #[error("invalid Jacobian pattern: {0}")]
    InvalidPattern(String),
    /// The steps stopped advancing at a switch: [`STALL_STEPS`] steps covered less than
    /// [`STALL_FRACTION`] of the span while no event was located (the right-hand side
    /// switches at every step: a relay that chatters, a sliding mode).
    #[error("root {root} chatters at t = {} s: the right-hand side switches at every step (a relay or a sliding mode the ODE cannot follow), {steps} steps advanced only from t = {} s without locating an event; smooth the switch (a boundary layer such as tanh(x / eps) or a hysteresis) or use a fixed-step method", fmt_time(*t), fmt_time(*from))]
    Stalled {
        /// Time reached (s).
        t: f64,
        /// The switching function nearest to zero there.
        root: usize,
        /// Steps taken in the window.
        steps: usize,
        /// Time at the start of the window (s).
        from: f64,
    },
    /// Options or initial state rejected before integrating.
    #[error("invalid solver options: {0}")]
    InvalidOptions(String),
    /// The [`OutputSink`] of [`solve_into`] refused an output point (writing a row to
    /// disk failed); the points before it were delivered.
    #[error("the output at t = {} s could not be written: {msg}", fmt_time(*t))]
    Output {
        /// Time of the refused point (s).
        t: f64,
        /// The sink's message.
        msg: String,
    },
    /// Any other failure reported by the integrator library.
    #[error("integrator failure at t = {} s: {msg}", fmt_time(*t))]
    Integrator {
        /// Time reached.
        t: f64,
        /// The library's message.
        msg: String,
    },
}

/// Root events closer together than `1e-6 × (t_end - t0)`, more than this many in a row, are
/// treated as chattering ([`SolveError::Chattering`]).
pub const MAX_EVENT_BURST: usize = 50;

/// A model with switching functions whose last [`STALL_STEPS`] accepted steps advanced
/// less than this fraction of `t_end - t0` is stuck at a switch
/// ([`SolveError::Stalled`]).
pub const STALL_FRACTION: f64 = 1e-6;

/// Steps of the stall window (see [`STALL_FRACTION`]).
pub const STALL_STEPS: usize = 20_000;

/// Below this many states the implicit methods use dense LU, from it on sparse LU (faer).
pub const SPARSE_THRESHOLD: usize = 30;

fn validate(sys: &dyn OdeSystem, x0: &[f64], opts: &SolverOptions) -> Result<(), SolveError> {
    let inv = |m: String| Err(SolveError::InvalidOptions(m));
    let n = sys.n_states();
    if x0.len() != n {
        return inv(format!(
            "x0 has {} entries but the system has {n} states",
            x0.len()
        ));
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return inv(format!("x0[{i}] is not finite"));
    }
    if !(opts.rtol.is_finite() && opts.rtol > 0.0) {
        return inv(format!(
            "rtol must be positive and finite, got {}",
            opts.rtol
        ));
    }
    if opts.atol.len() != 1 && opts.atol.len() != n {
        return inv(format!(
            "atol must have 1 or {n} entries, got {}",
            opts.atol.len()
        ));
    }
    if opts.atol.iter().any(|a| !(a.is_finite() && *a > 0.0)) {
        return inv("every atol must be positive and finite".into());
    }
    if !(opts.t0.is_finite() && opts.t_end.is_finite()) {
        return inv("t0 and t_end must be finite".into());
    }
    if opts.t_end <= opts.t0 {
        return inv(format!(
            "t_end ({}) must be greater than t0 ({})",
            opts.t_end, opts.t0
        ));
    }
    if !(opts.dt_out.is_finite() && opts.dt_out > 0.0) {
        return inv(format!("dt_out must be positive, got {}", opts.dt_out));
    }
    let span = opts.t_end - opts.t0;
    if span / opts.dt_out > 1e8 {
        return inv(format!(
            "dt_out = {} gives more than 1e8 output points",
            opts.dt_out
        ));
    }
    for (name, v) in [("h0", opts.h0), ("h_max", opts.h_max)] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return inv(format!("{name} must be positive and finite, got {v}"));
            }
        }
    }
    if let Method::FixedStep { h, .. } = opts.method {
        if !(h.is_finite() && h > 0.0) {
            return inv(format!("fixed step h must be positive and finite, got {h}"));
        }
        if span / h > 1e10 {
            return inv(format!("fixed step h = {h} needs more than 1e10 steps"));
        }
    }
    if opts.max_steps == 0 {
        return inv("max_steps must be at least 1".into());
    }
    Ok(())
}

/// Check the structural pattern: in range, sorted by column then row, no duplicates.
fn validate_pattern(n: usize, pattern: &[(usize, usize)]) -> Result<(), SolveError> {
    for (k, &(r, c)) in pattern.iter().enumerate() {
        if r >= n || c >= n {
            return Err(SolveError::InvalidPattern(format!(
                "entry {k} = ({r}, {c}) is outside a {n}x{n} matrix"
            )));
        }
        if k > 0 {
            let (pr, pc) = pattern[k - 1];
            if (pc, pr) >= (c, r) {
                return Err(SolveError::InvalidPattern(format!(
                    "entry {k} = ({r}, {c}) is not after ({pr}, {pc}) in column-then-row order"
                )));
            }
        }
    }
    Ok(())
}

/// [`Method::Auto`] calls a problem stiff when `ρ (t_end - t0) / N_acc` exceeds this
/// (see [`auto_choice`]; calibration in `docs/solvers.md`).
pub const AUTO_STIFF_RATIO: f64 = 1.5;

/// [`Method::Auto`] takes the L-stable one-step ESDIRK34 instead of BDF for a stiff problem
/// with at least this many lightly damped stiff oscillatory pairs (see [`auto_choice`]).
pub const AUTO_OSCILLATORY_PAIRS: usize = 32;

/// What [`auto_choice`] measured at `t0` and the method it picked.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoChoice {
    /// Spectral radius `ρ` of df/dx at `t0` (1/s), estimated by Gelfand's formula (the
    /// geometric mean of 60 power-iteration growth factors, after 20 to settle); infinite
    /// when the Jacobian is not finite there.
    pub spectral_radius: f64,
    /// `ρ (t_end - t0) / N_acc` with `N_acc = 50 rtol^(-1/5)`: how many times more steps
    /// an explicit method needs for stability than for accuracy (roughly).
    pub stiffness: f64,
    /// Lightly damped (ζ < 0.3) oscillatory state pairs of the Jacobian whose frequency is
    /// itself in the stiff range (`ω (t_end - t0) / N_acc > AUTO_STIFF_RATIO`).
    pub oscillatory_pairs: usize,
    /// The method chosen.
    pub method: Method,
}

/// The rule behind [`Method::Auto`], evaluated at `t0`:
///
/// 1. `ρ`, the spectral radius of the Jacobian, estimated by Gelfand's formula
///    `||J^k v||^(1/k)` over 80 power iterations (not the largest single growth factor,
///    which a badly scaled, non-normal Jacobian inflates by orders of magnitude). An explicit method
///    is stable for steps `h ≲ 3/ρ`; accuracy alone is expected to need about
///    `N_acc = 50 · rtol^(-1/5)` steps over the horizon. The *stiffness* is
///    `ρ (t_end - t0) / N_acc`.
/// 2. Stiffness ≤ [`AUTO_STIFF_RATIO`]: Tsit45 ([`Method::Explicit`]).
/// 3. Otherwise count the lightly damped oscillatory pairs (`J_ij J_ji < 0`, damping ratio
///    below 0.3) whose own frequency is stiff. With [`AUTO_OSCILLATORY_PAIRS`] or more (a
///    finely lumped hydraulic line, a chain of masses and springs) ESDIRK34: BDF orders 3 to
///    5 are not A-stable near the imaginary axis and crawl there, the L-stable ESDIRK does
///    not. Fewer: BDF.
///
/// A non-finite Jacobian at `t0` is treated as stiff (BDF). The estimate is taken at `t0`
/// only, so a problem that becomes stiff later (Robertson) can be misjudged: pass
/// [`Method::Bdf`] explicitly for such models.
pub fn auto_choice(sys: &dyn OdeSystem, x0: &[f64], opts: &SolverOptions) -> AutoChoice {
    let n = sys.n_states();
    let span = opts.t_end - opts.t0;
    let n_acc = 50.0 * opts.rtol.powf(-0.2);
    let Some((pattern, vals)) = counted::jacobian_at(sys, opts.t0, x0) else {
        return AutoChoice {
            spectral_radius: f64::INFINITY,
            stiffness: f64::INFINITY,
            oscillatory_pairs: 0,
            method: Method::Bdf,
        };
    };
    let rho = counted::spectral_radius_of(n, &pattern, &vals);
    let stiffness = rho * span / n_acc;
    // a pair is "fast" when its frequency exceeds what N_acc steps resolve over the run
    // (independent of the stiffness threshold above)
    let omega_min = n_acc / span;
    let oscillatory_pairs = counted::oscillatory_pairs(&pattern, &vals, omega_min);
    let method = if !stiffness.is_finite() {
        Method::Bdf
    } else if stiffness <= AUTO_STIFF_RATIO {
        Method::Explicit
    } else if oscillatory_pairs >= AUTO_OSCILLATORY_PAIRS {
        Method::Esdirk
    } else {
        Method::Bdf
    };
    AutoChoice {
        spectral_radius: rho,
        stiffness,
        oscillatory_pairs,
        method,
    }
}

/// The method [`Method::Auto`] resolves to for this problem ([`auto_choice`]).
pub fn choose_auto(sys: &dyn OdeSystem, x0: &[f64], opts: &SolverOptions) -> Method {
    auto_choice(sys, x0, opts).method
}

/// Integrate `sys` from `x0` over `[opts.t0, opts.t_end]`. Never panics on bad input: invalid
/// options come back as [`Solution::error`] with empty output, failures during integration
/// keep the output computed so far.
pub fn solve(sys: &dyn OdeSystem, x0: &[f64], opts: &SolverOptions) -> Solution {
    solve_impl(sys, x0, opts, None)
}

/// [`solve`], handing every output point to `sink` as it is reached instead of keeping
/// it: the returned [`Solution`]'s `t` and `x` are empty (its events, statistics, error
/// and method are filled), and the memory does not grow with the number of output
/// points. A sink that fails stops the solve with [`SolveError::Output`].
pub fn solve_into(
    sys: &dyn OdeSystem,
    x0: &[f64],
    opts: &SolverOptions,
    sink: &mut dyn OutputSink,
) -> Solution {
    solve_impl(sys, x0, opts, Some(sink))
}

fn solve_impl(
    sys: &dyn OdeSystem,
    x0: &[f64],
    opts: &SolverOptions,
    sink: Option<&mut dyn OutputSink>,
) -> Solution {
    let mut sol = Solution {
        t: Vec::new(),
        x: Vec::new(),
        events: Vec::new(),
        stats: SolverStats::default(),
        error: None,
        method: opts.method,
        auto: None,
    };
    if let Err(e) = validate(sys, x0, opts) {
        sol.error = Some(e);
        return sol;
    }
    let pattern = sys.jacobian_pattern();
    if let Err(e) = validate_pattern(sys.n_states(), &pattern) {
        sol.error = Some(e);
        return sol;
    }
    let method = match opts.method {
        Method::Auto => {
            let a = auto_choice(sys, x0, opts);
            let m = a.method;
            sol.auto = Some(a);
            m
        }
        m => m,
    };
    sol.method = method;
    driver::run(sys, pattern, x0, opts, method, &mut sol, sink);
    sol
}
