//! Placeholder being written (component `accumulator`).

use crate::components::{ComponentDef, Expansion};
use crate::model::{ErrorKind, ModelError};

/// `accumulator` (being written).
pub static ACCUMULATOR: ComponentDef = ComponentDef {
    type_name: "accumulator",
    category: "hydraulic",
    summary: "(being written)",
    doc: "",
    ports: &[],
    params: &[],
    inputs: &[],
    outputs: &[],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    Err(ex.error(
        ErrorKind::UnknownType,
        "component accumulator is not available yet",
    ))
}
