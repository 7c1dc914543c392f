//! Placeholder being written (component `cylinder`).

use crate::components::{ComponentDef, Expansion};
use crate::model::{ErrorKind, ModelError};

/// `cylinder` (being written).
pub static CYLINDER: ComponentDef = ComponentDef {
    type_name: "cylinder",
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
        "component cylinder is not available yet",
    ))
}
