//! Placeholder being written (component `relief_valve`).

use crate::components::{ComponentDef, Expansion};
use crate::model::{ErrorKind, ModelError};

/// `relief_valve` (being written).
pub static RELIEF_VALVE: ComponentDef = ComponentDef {
    type_name: "relief_valve",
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
        "component relief_valve is not available yet",
    ))
}
