//! What the code generators of [`crate::export`] read of a compiled [`System`]: its
//! expressions (in the system's pool), names and the parameter prologue.

use super::System;
use crate::expr::{Pool, E};

/// A read-only view of a compiled system's expressions for code generation.
#[derive(Clone, Copy, Debug)]
pub struct ExportView<'a> {
    /// The expression pool every expression below lives in.
    pub pool: &'a Pool,
    /// State names, in state order.
    pub state_names: &'a [String],
    /// Initial state expressions (in parameters only).
    pub initial: &'a [E],
    /// Parameter names, in parameter order.
    pub param_names: &'a [String],
    /// Current parameter values (SI).
    pub params: &'a [f64],
    /// The formula of each derived parameter (in other parameters), `None` for a given
    /// value.
    pub derived: &'a [Option<E>],
    /// Right-hand side dx/dt, one expression per state (may use `Var::Loop` unknowns).
    pub rhs: &'a [E],
    /// Structural non-zeros (row, column) of the Jacobian, sorted by column then row.
    pub jac_pattern: &'a [(usize, usize)],
    /// Output names.
    pub output_names: &'a [String],
    /// Output expressions.
    pub outputs: &'a [E],
    /// Switching functions (state events).
    pub roots: &'a [E],
    /// Instants of time events, as expressions in parameters (s).
    pub time_events: &'a [E],
    /// Residuals of the nonlinear algebraic loops in the unknowns `Var::Loop(0..m)`.
    pub loop_residuals: &'a [E],
    /// Elements on the nonlinear loops (for messages).
    pub loop_elements: &'a [String],
    /// True when the system was compiled with energy columns.
    pub energy: bool,
    /// True when the system was compiled with linearisation inputs.
    pub inputs: bool,
}

impl System {
    /// The system's expressions and names for the code generators of [`crate::export`].
    pub fn export_view(&self) -> ExportView<'_> {
        ExportView {
            pool: &self.pool,
            state_names: &self.state_names,
            initial: &self.initial,
            param_names: &self.param_names,
            params: &self.params,
            derived: &self.derived,
            rhs: &self.rhs,
            jac_pattern: &self.jac_pattern,
            output_names: &self.output_names,
            outputs: &self.outputs,
            roots: &self.roots,
            time_events: &self.time_event_exprs,
            loop_residuals: &self.loop_residuals,
            loop_elements: &self.loop_elements,
            energy: self.energy.is_some(),
            inputs: !self.input_vars.is_empty(),
        }
    }
}
