//! The compiled system: states, right-hand side, Jacobian, outputs, events, energy.
//!
//! Building it from a causal model is in `build.rs`; the explanations and printouts
//! (non-finite values, equations as text and LaTeX) in `describe.rs`.

use super::resolve::ResolvedModel;
use super::MonitorInfo;
use super::{CompileError, CompileOptions, DerivUnknown, StateDef};
use crate::causality::{CausalityResult, EffortSetter, StorageCausality};
use crate::expr::print::{to_latex, to_text};
use crate::expr::tape::Tape;
use crate::expr::{Node, Pool, Var, E};
use crate::graph::{Atol, ElementKind, Model, RLaw, StorageLaw};
use std::cell::RefCell;

/// An algebraic loop (or a set of derivative-causality unknowns) found and solved.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopInfo {
    /// The unknown symbols that were solved for.
    pub unknowns: Vec<String>,
    /// Elements on the loop.
    pub elements: Vec<String>,
    /// True for the equations of storage elements in derivative causality.
    pub derivative: bool,
    /// True when the loop is nonlinear and solved by Newton at each evaluation.
    pub newton: bool,
}

/// The causal stroke of one bond.
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeInfo {
    /// Bond name.
    pub bond: String,
    /// Power source end.
    pub from: String,
    /// Power target end.
    pub to: String,
    /// Element at the stroke end (the one that receives the effort).
    pub stroke_at: String,
    /// Element that sets the effort.
    pub effort_by: String,
}

/// What causality assignment and compilation decided.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CausalReport {
    /// Per bond.
    pub strokes: Vec<StrokeInfo>,
    /// Storage elements in integral causality.
    pub integral: Vec<String>,
    /// Storage elements in derivative causality (eliminated).
    pub derivative: Vec<String>,
    /// R elements whose causality was a free choice.
    pub arbitrary: Vec<String>,
    /// Algebraic loops solved.
    pub loops: Vec<LoopInfo>,
    /// The assignment log.
    pub steps: Vec<String>,
}

/// Indices of the energy columns among the outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyColumns {
    /// Column of the stored energy (J).
    pub stored: usize,
    /// Column of the power delivered by the sources (W).
    pub p_in: usize,
    /// Column of the power dissipated in R elements (W).
    pub p_diss: usize,
    /// Column of the energy delivered by the sources since the start (J).
    pub e_in: usize,
    /// Column of the energy dissipated since the start (J).
    pub e_diss: usize,
    /// Column of the balance residual E_stored - E_stored(0) - E_in + E_diss (J).
    pub residual: usize,
}

/// Tiered evaluation: the evaluations after which the right-hand side, root and loop
/// tapes compile themselves to native code, by default
/// ([`super::CompileOptions::native_after`]). Measured with callgrind (Cranelift `speed`):
/// 100 gave 38.96 M instructions for `powerbond run` of the shaker step scenario
/// (39.33 M compiling at once, 39.66 M at 750) and 2,047 M for 20 ms of a 1,000-segment
/// hose line (2,043 M at once, 2,173 M at 750; docs/performance.md, "Tiered evaluation").
pub const DEFAULT_NATIVE_AFTER: usize = 100;

/// The least threshold of the Jacobian, output and monitor tapes (the value main used
/// before tiered evaluation: with Cranelift's optimiser on, compiling them for a run of
/// 1,000 rows cost more than it saved).
const LATE_NATIVE_AFTER: usize = 2000;

struct Tapes {
    rhs: Tape,
    jac: Tape,
    out: Tape,
    roots: Tape,
    /// The stored energy alone (for the balance residual), kept out of `out` so that
    /// ordinary output rows do not pay for its quadrature.
    energy: Tape,
    /// Quantity and limit of every monitor (guard rail).
    monitors: Tape,
    loops: Option<super::newton::LoopSolver>,
}

impl Tapes {
    /// Native code for every tape once it has been evaluated `after` times (0: now):
    /// a short run stays interpreted, a long one pays the code generation once.
    /// The Jacobian, output and monitor tapes wait for at least [`LATE_NATIVE_AFTER`]
    /// evaluations unless `after` is 0: they are evaluated far less often than the
    /// right-hand side and cost as much to compile.
    fn compile_native_after(&mut self, after: usize) {
        for t in [&mut self.rhs, &mut self.roots] {
            t.compile_native_after(after);
        }
        let late = if after == 0 {
            0
        } else {
            after.max(LATE_NATIVE_AFTER)
        };
        for t in [&mut self.jac, &mut self.out, &mut self.monitors] {
            t.compile_native_after(late);
        }
        if let Some(l) = self.loops.as_mut() {
            l.compile_native_after(after);
        }
    }

    /// Solve the nonlinear loops at (t, x); false when they did not converge.
    fn solve_loops(&mut self, t: f64, x: &[f64]) -> bool {
        match self.loops.as_mut() {
            Some(l) => l.solve(t, x).is_ok(),
            None => true,
        }
    }
}

/// How the nominal magnitude of a state is found.
#[derive(Clone, Copy, Debug)]
enum Nominal {
    /// Written in `[simulation.nominal]`.
    Given(f64),
    /// `co / |slope|` with the slope d output / d state (an expression) at the initial
    /// state; the element's output has nominal magnitude `co`.
    Slope(E, f64),
    /// 1 in the state's units.
    Unit,
}

/// A compiled model, ready to simulate.
pub struct System {
    /// Model name.
    pub name: String,
    pool: Pool,
    state_names: Vec<String>,
    initial: Vec<E>,
    x0: Vec<f64>,
    nominal: Vec<Nominal>,
    /// The model's start time (s), where nominal slopes are evaluated.
    t_start: f64,
    params: Vec<f64>,
    param_names: Vec<String>,
    derived: Vec<Option<E>>,
    rhs: Vec<E>,
    jac_pattern: Vec<(usize, usize)>,
    output_names: Vec<String>,
    /// Unit of each output column (inferred by [`super::output_units`]).
    output_units: Vec<super::Unit>,
    outputs: Vec<E>,
    roots: Vec<E>,
    time_event_exprs: Vec<E>,
    /// Energy columns, when compiled with energy.
    pub energy: Option<EnergyColumns>,
    /// What causality decided.
    pub report: CausalReport,
    tapes: RefCell<Tapes>,
    /// Linearisation inputs: name and the variable to differentiate by.
    pub(crate) input_vars: Vec<(String, Var)>,
    /// Stored energy at the initial state (J), for the balance residual column.
    stored_energy0: f64,
    /// Guard rails (see [`crate::monitor`]); their quantity and limit pairs are the
    /// `monitors` tape.
    monitors: Vec<MonitorInfo>,
    /// The residuals of the nonlinear loops (unknowns `Var::Loop(k)`), stacked, and the
    /// loops' elements: kept for the C back end (`export_view.rs`).
    loop_residuals: Vec<E>,
    loop_elements: Vec<String>,
    /// Every symbol's value and its law's inputs, for [`System::explain_non_finite`].
    pub(crate) diag: Vec<DiagSym>,
    /// Eliminated storage whose given initial value is not the one used.
    pub(crate) initial_mismatches: Vec<super::InitialMismatch>,
}

/// One symbol of the model for failure reports: its resolved value, the element or block
/// whose law defines it, and that law's direct inputs.
#[derive(Clone, Debug)]
pub(crate) struct DiagSym {
    /// Symbol name (`R1.f`, `C1.q`, a signal's name).
    pub name: String,
    /// `element 'R1'`, `signal block 'u'`.
    pub owner: String,
    /// Its value in states, time and parameters.
    pub value: E,
    /// The law's inputs: names and values.
    pub inputs: Vec<(String, E)>,
    /// Parameters the law uses.
    pub params: Vec<u32>,
    /// Eliminated (derivative causality): its value comes from the solve of the
    /// eliminated storage.
    pub eliminated: bool,
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("name", &self.name)
            .field("states", &self.state_names)
            .field("outputs", &self.output_names)
            .finish()
    }
}

mod build;
mod describe;
mod export_view;
pub(crate) use build::build;
pub use export_view::ExportView;

/// A parameter name that is not in the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown parameter '{name}' (the model's parameters are: {known})")]
pub struct UnknownParam {
    /// The name given.
    pub name: String,
    /// The parameters the model has.
    pub known: String,
}

/// Instruction counts of a system's evaluation tapes (a measure of the cost of one
/// evaluation, excluding the parameter-only prologue).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TapeSizes {
    /// Right-hand side.
    pub rhs: usize,
    /// Jacobian entries.
    pub jac: usize,
    /// Switching functions.
    pub roots: usize,
    /// Output columns.
    pub out: usize,
    /// Whether the tapes run as native code (see [`super::CompileOptions::interpret`]).
    pub native: bool,
}

impl System {
    /// Instruction counts of the evaluation tapes.
    pub fn tape_sizes(&self) -> TapeSizes {
        let t = self.tapes.borrow();
        TapeSizes {
            rhs: t.rhs.dynamic_len(),
            jac: t.jac.dynamic_len(),
            roots: t.roots.dynamic_len(),
            out: t.out.dynamic_len(),
            native: t.rhs.is_native(),
        }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.state_names.len()
    }

    /// State names.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// Initial state for the current parameters.
    pub fn x0(&self) -> &[f64] {
        &self.x0
    }

    /// Output column names.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// The unit of each output, parallel to [`System::output_names`] (see
    /// [`super::output_units`]: inferred from the model, unknown rather than guessed).
    pub fn output_units(&self) -> &[super::Unit] {
        &self.output_units
    }

    /// Parameter names.
    pub fn param_names(&self) -> &[String] {
        &self.param_names
    }

    /// Current parameter values (SI).
    pub fn param_values(&self) -> &[f64] {
        &self.params
    }

    /// The nominal magnitude of each state (its SI units), from `[simulation.nominal]` and
    /// the storage laws (see [`crate::graph::Nominals`]) at the current parameters, the
    /// initial state and the model's start time (inputs and loop unknowns at 0). A slope
    /// that is zero or not finite there (a dead band, an end stop not yet touched) falls
    /// back to |x0| (or 1 when x0 = 0).
    pub fn nominals(&self) -> Vec<f64> {
        let p = &self.params;
        let x0 = &self.x0;
        self.nominal
            .iter()
            .zip(x0)
            .map(|(n, &x)| {
                let v = match *n {
                    Nominal::Given(v) => v,
                    Nominal::Slope(d, co) => {
                        let s = self.pool.eval(d, &|v| match v {
                            Var::Param(j) => p[j as usize],
                            Var::State(j) => x0[j as usize],
                            Var::Time => self.t_start,
                            _ => 0.0,
                        });
                        co / s.abs()
                    }
                    Nominal::Unit => 1.0,
                };
                if v.is_finite() && v > 0.0 {
                    v
                } else if x != 0.0 && x.is_finite() {
                    x.abs()
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// Absolute tolerances for [`crate::solve::SolverOptions::atol`]: `[a]` (one value for
    /// every state) for [`Atol::Value`]`(a)`, `rtol * nominal_i` per state for
    /// [`Atol::Nominal`].
    pub fn absolute_tolerances(&self, atol: &Atol, rtol: f64) -> Vec<f64> {
        match atol {
            Atol::Value(a) => vec![*a],
            Atol::Nominal => self.nominals().into_iter().map(|v| rtol * v).collect(),
        }
    }

    /// Change a parameter (SI value); derived parameters and the initial state follow.
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), UnknownParam> {
        let i = self
            .param_names
            .iter()
            .position(|p| p == name)
            .ok_or_else(|| UnknownParam {
                name: name.to_string(),
                known: self.param_names.join(", "),
            })?;
        self.params[i] = value;
        self.derived[i] = None; // an explicit value overrides a formula
        self.apply_params();
        Ok(())
    }

    /// Give every parameter a new SI value at once (`values[i]` for
    /// [`System::param_names`]`[i]`) and re-run the parameter prologue once: derived
    /// parameters keep their formulas (their entries in `values` are only starting values)
    /// and follow, as do the initial state and the tapes' parameter-only values. The system
    /// is then the one [`crate::compile::compile`] gives for a model with these values, when
    /// the values change nothing of its structure (see [`System::structure_fingerprint`]).
    /// Fails, changing nothing, when `values` does not have one entry per parameter.
    pub fn set_param_values(&mut self, values: &[f64]) -> Result<(), UnknownParam> {
        if values.len() != self.params.len() {
            return Err(UnknownParam {
                name: format!("{} values", values.len()),
                known: self.param_names.join(", "),
            });
        }
        self.params.copy_from_slice(values);
        self.apply_params();
        Ok(())
    }

    /// A text that is equal for two systems of one model exactly when they differ at most
    /// in their parameter values: the expressions of the derivatives, outputs, switching
    /// functions, time events, initial states, nominal rules and derived parameters (each
    /// as a hash of its tree, with every constant folded in while compiling, whatever the
    /// order in which the nodes were made), the names of the states, outputs and
    /// parameters, the Jacobian pattern and the causality report. A sweep compiles its
    /// model at a few values of a varied parameter and compares these to decide whether
    /// [`System::set_param_values`] may stand in for a new compile (the parameter is then
    /// non-structural).
    pub fn structure_fingerprint(&self) -> String {
        use std::hash::{Hash, Hasher};
        // a hash per node, children first (the arena holds children before parents)
        let pool = &self.pool;
        let mut h: Vec<u64> = Vec::with_capacity(pool.len());
        let at = |h: &Vec<u64>, e: E| h.get(e.index()).copied().unwrap_or(u64::MAX);
        for i in 0..pool.len() {
            let mut s = std::collections::hash_map::DefaultHasher::new();
            let node = pool.node(E(i as u32));
            std::mem::discriminant(&node).hash(&mut s);
            match node {
                Node::Const(bits) => bits.hash(&mut s),
                Node::Var(v) => v.hash(&mut s),
                Node::Table(t, x) => {
                    let tab = pool.table(t);
                    for v in tab.x.iter().chain(&tab.y) {
                        v.to_bits().hash(&mut s);
                    }
                    at(&h, x).hash(&mut s);
                }
                Node::F1(f, x) => {
                    f.hash(&mut s);
                    at(&h, x).hash(&mut s);
                }
                Node::F2(f, x, y) => {
                    f.hash(&mut s);
                    at(&h, x).hash(&mut s);
                    at(&h, y).hash(&mut s);
                }
                Node::Add(x, y) | Node::Mul(x, y) | Node::Div(x, y) | Node::Pow(x, y) => {
                    at(&h, x).hash(&mut s);
                    at(&h, y).hash(&mut s);
                }
                Node::Clamp(x, y, z) | Node::IfPos(x, y, z) => {
                    at(&h, x).hash(&mut s);
                    at(&h, y).hash(&mut s);
                    at(&h, z).hash(&mut s);
                }
            }
            h.push(s.finish());
        }
        let list = |es: &[E]| -> Vec<u64> { es.iter().map(|&e| at(&h, e)).collect() };
        let nominal: Vec<(u64, u64)> = self
            .nominal
            .iter()
            .map(|n| match *n {
                Nominal::Given(v) => (0, v.to_bits()),
                Nominal::Slope(d, co) => (at(&h, d), co.to_bits()),
                Nominal::Unit => (1, 0),
            })
            .collect();
        let derived: Vec<Option<u64>> = self.derived.iter().map(|d| d.map(|e| at(&h, e))).collect();
        format!(
            "{:?}|{:?}|{nominal:?}|{:?}|{:?}|{derived:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
            self.state_names,
            list(&self.initial),
            self.t_start.to_bits(),
            self.param_names,
            list(&self.rhs),
            self.jac_pattern,
            self.output_names,
            list(&self.outputs),
            list(&self.roots),
            list(&self.time_event_exprs),
            self.monitors,
            self.report,
        )
    }

    fn apply_params(&mut self) {
        // Derived parameters, in as many passes as needed (the reader rejected cycles).
        for _ in 0..self.params.len().max(1) {
            let mut changed = false;
            for i in 0..self.params.len() {
                if let Some(e) = self.derived[i] {
                    let p = &self.params;
                    let v = self.pool.eval(e, &|v| match v {
                        Var::Param(j) => p[j as usize],
                        _ => f64::NAN,
                    });
                    if v.to_bits() != self.params[i].to_bits() {
                        self.params[i] = v;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let p = &self.params;
        self.x0 = self
            .initial
            .iter()
            .map(|&e| {
                self.pool.eval(e, &|v| match v {
                    Var::Param(j) => p[j as usize],
                    _ => 0.0,
                })
            })
            .collect();
        let t = self.tapes.get_mut();
        t.rhs.set_params(&self.params);
        t.jac.set_params(&self.params);
        t.out.set_params(&self.params);
        t.roots.set_params(&self.params);
        t.energy.set_params(&self.params);
        t.monitors.set_params(&self.params);
        if let Some(l) = t.loops.as_mut() {
            l.set_params(&self.params);
        }
        if self.energy.is_some() {
            self.stored_energy0 = self.stored_energy_at(0.0, &self.x0);
        }
    }

    /// Right-hand side dx/dt at (t, x).
    pub fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let mut tp = self.tapes.borrow_mut();
        if !tp.solve_loops(t, x) {
            dx.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        }
        let tp = &mut *tp;
        let z = tp.loops.as_ref().map(|l| l.z.as_slice()).unwrap_or(&[]);
        tp.rhs.eval_with_loops(t, x, &[], z, dx);
    }

    /// Why the last evaluation failed, when a nonlinear algebraic loop did not converge:
    /// (time, message).
    pub fn loop_failure(&self) -> Option<(f64, String)> {
        self.tapes
            .borrow()
            .loops
            .as_ref()
            .and_then(|l| l.failure.clone())
    }

    /// Structural non-zeros of the Jacobian, sorted by column then row.
    pub fn jacobian_pattern(&self) -> &[(usize, usize)] {
        &self.jac_pattern
    }

    /// Jacobian values at the pattern's entries.
    pub fn jacobian(&self, t: f64, x: &[f64], values: &mut [f64]) {
        let mut tp = self.tapes.borrow_mut();
        if !tp.solve_loops(t, x) {
            values.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        }
        let tp = &mut *tp;
        match tp.loops.as_mut() {
            None => tp.jac.eval(t, x, &[], values),
            Some(l) => {
                tp.jac.eval_with_loops(t, x, &[], &l.z, values);
                let pat = &self.jac_pattern;
                let position =
                    |i: usize, j: usize| pat.binary_search_by_key(&(j, i), |&(r, c)| (c, r)).ok();
                l.add_chain_rule(t, x, values, &position);
            }
        }
    }

    /// Number of switching functions (state events).
    pub fn n_roots(&self) -> usize {
        self.roots.len()
    }

    /// Switching functions at (t, x).
    pub fn roots(&self, t: f64, x: &[f64], g: &mut [f64]) {
        let mut tp = self.tapes.borrow_mut();
        if !tp.solve_loops(t, x) {
            g.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        }
        let tp = &mut *tp;
        let z = tp.loops.as_ref().map(|l| l.z.as_slice()).unwrap_or(&[]);
        tp.roots.eval_with_loops(t, x, &[], z, g);
    }

    /// Outputs at (t, x) into `out` (length `output_names().len()`). Does not allocate.
    pub fn outputs(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let k = self.outputs.len().min(out.len());
        let out = &mut out[..k];
        {
            let mut tp = self.tapes.borrow_mut();
            if tp.solve_loops(t, x) {
                let tp = &mut *tp;
                let z = tp.loops.as_ref().map(|l| l.z.as_slice()).unwrap_or(&[]);
                tp.out.eval_with_loops(t, x, &[], z, out);
            } else {
                out.iter_mut().for_each(|v| *v = f64::NAN);
            }
        }
        if let Some(ec) = &self.energy {
            // The residual column holds E_stored - E_in + E_diss; subtract E_stored(0).
            if let Some(r) = out.get_mut(ec.residual) {
                *r -= self.stored_energy0;
            }
        }
    }

    /// The caller is about to evaluate the outputs and monitors at `rows` output instants
    /// (a finished run's rows): their tapes compile to native code now when that many
    /// evaluations reach the tiered threshold ([`super::CompileOptions::native_after`]),
    /// instead of after interpreting the first rows. The results are the same.
    pub fn expect_output_rows(&self, rows: usize) {
        let mut tp = self.tapes.borrow_mut();
        tp.out.expect_evals(rows);
        tp.monitors.expect_evals(rows);
    }

    /// The guard rails of this system (see [`crate::monitor`]).
    pub fn monitors(&self) -> &[MonitorInfo] {
        &self.monitors
    }

    /// The quantity and the limit of every monitor at (t, x) into `out` (length
    /// `2 * monitors().len()`: quantity, limit, quantity, limit, ...). Does not allocate.
    pub fn monitor_values(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let k = (2 * self.monitors.len()).min(out.len());
        let out = &mut out[..k];
        let mut tp = self.tapes.borrow_mut();
        if tp.solve_loops(t, x) {
            let tp = &mut *tp;
            let z = tp.loops.as_ref().map(|l| l.z.as_slice()).unwrap_or(&[]);
            tp.monitors.eval_with_loops(t, x, &[], z, out);
        } else {
            out.iter_mut().for_each(|v| *v = f64::NAN);
        }
    }

    /// Stored energy (J) at (t, x).
    pub fn stored_energy_at(&self, t: f64, x: &[f64]) -> f64 {
        let mut tp = self.tapes.borrow_mut();
        if !tp.solve_loops(t, x) {
            return f64::NAN;
        }
        let tp = &mut *tp;
        let z = tp.loops.as_ref().map(|l| l.z.as_slice()).unwrap_or(&[]);
        let mut e = [0.0];
        tp.energy.eval_with_loops(t, x, &[], z, &mut e);
        e[0]
    }

    /// Instants in (t0, t_end] where a source switches.
    pub fn time_events(&self, t0: f64, t_end: f64) -> Vec<f64> {
        let p = &self.params;
        let mut v: Vec<f64> = self
            .time_event_exprs
            .iter()
            .map(|&e| {
                self.pool.eval(e, &|w| match w {
                    Var::Param(j) => p[j as usize],
                    _ => 0.0,
                })
            })
            .filter(|&t| t.is_finite() && t > t0 && t <= t_end)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }

    /// Elements in derivative causality whose initial value in the model differs from the
    /// one the initial states imply (that one is used); each is also a warning
    /// (`initial_value`) of every simulation of the system.
    pub fn initial_mismatches(&self) -> &[super::InitialMismatch] {
        &self.initial_mismatches
    }

    /// The expression pool (for analysis and printing).
    pub fn pool(&self) -> &Pool {
        &self.pool
    }

    /// The right-hand-side expressions.
    pub fn rhs_exprs(&self) -> &[E] {
        &self.rhs
    }

    /// The output expressions.
    pub fn output_exprs(&self) -> &[E] {
        &self.outputs
    }

    /// The linearisation inputs given at compile time: name and the variable
    /// (`Var::Input(k)` for sources and signals, `Var::Param(i)` for parameters).
    pub fn input_vars(&self) -> &[(String, Var)] {
        &self.input_vars
    }

    /// Evaluate expressions of this system's pool at (t, x), inputs at 0 (slow path, for
    /// analysis).
    pub fn eval_exprs(&self, exprs: &[E], t: f64, x: &[f64]) -> Vec<f64> {
        eval_in(&self.pool, &self.params, exprs, t, x)
    }

    /// Exact partial derivatives of `exprs` by each variable of `by`, evaluated at
    /// (t, x) with inputs at 0: `result[k][i] = d exprs[i] / d by[k]`. A derivative by a
    /// parameter follows the derived parameters computed from it (their formulas are
    /// substituted first, so `d/dK` of an expression of `K2 = 2 K` counts `K2` too); a
    /// derived parameter given as `by` is differentiated as an independent value. Works on
    /// a copy of the pool, so the system's tapes are unaffected.
    pub fn derivatives(&self, exprs: &[E], by: &[Var], t: f64, x: &[f64]) -> Vec<Vec<f64>> {
        let mut pool = self.pool.clone();
        by.iter()
            .map(|&v| {
                let mut roots = exprs.to_vec();
                if let Var::Param(i) = v {
                    // Inline the derived parameters (other than `v` itself), as often as
                    // the chain is long (the reader rejected cycles).
                    let derived = &self.derived;
                    for _ in 0..derived.len() {
                        let mut changed = false;
                        roots = pool.subst(&roots, &mut |_, w| match w {
                            Var::Param(j) if j != i => {
                                let e = derived.get(j as usize).copied().flatten();
                                changed |= e.is_some();
                                e
                            }
                            _ => None,
                        });
                        if !changed {
                            break;
                        }
                    }
                }
                let d = pool.diff_many(&roots, v);
                eval_in(&pool, &self.params, &d, t, x)
            })
            .collect()
    }
}

fn eval_in(pool: &Pool, params: &[f64], exprs: &[E], t: f64, x: &[f64]) -> Vec<f64> {
    pool.eval_many(exprs, &|v| match v {
        Var::Time => t,
        Var::State(i) => x.get(i as usize).copied().unwrap_or(f64::NAN),
        Var::Param(i) => params.get(i as usize).copied().unwrap_or(f64::NAN),
        Var::Input(_) => 0.0,
        Var::Unknown(_) | Var::Loop(_) => f64::NAN,
    })
}
