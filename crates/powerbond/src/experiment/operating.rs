//! The operating point of a model for a linear analysis (`powerbond linearize` and
//! `bode`, Python's `Model.linearize` and `Model.bode`): the initial state at the model's
//! start time, or a steady state or a simulated state found by
//! [`crate::analysis::find_operating_point`] with the model's `[simulation]` settings
//! ([`super::solver_options`]). Times in s, states in their SI units.

use super::{solver_options, OptionsError};
use crate::analysis::{
    find_operating_point, AnalysisError, FoundOperatingPoint, OperatingPoint, OperatingPointRequest,
};
use crate::compile::System;
use crate::graph::Model;

/// Why [`operating_point`] found none.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OperatingPointError {
    /// The model's `[simulation]` settings cannot run (a steady or time point needs them).
    #[error(transparent)]
    Options(#[from] OptionsError),
    /// The request is invalid, or the search or the simulation to the point failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

/// The operating point `req` of `sys`, compiled from `model`: the initial state at the
/// start time of the model's `[simulation]` for [`OperatingPoint::Initial`] (without
/// checking its other settings), else the point [`find_operating_point`] finds with the
/// model's `[simulation]` settings (start time, tolerances, solver).
pub fn operating_point(
    model: &Model,
    sys: &System,
    req: &OperatingPointRequest,
) -> Result<FoundOperatingPoint, OperatingPointError> {
    if req.at == OperatingPoint::Initial {
        req.validate()?;
        return Ok(FoundOperatingPoint {
            t: model.sim.t_start,
            x: sys.x0().to_vec(),
            what: "the initial state".into(),
            notes: vec![],
        });
    }
    let opts = solver_options(model, sys, &Default::default())?;
    Ok(find_operating_point(sys, req, &opts)?)
}
