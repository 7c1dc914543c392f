//! Placeholder being written (component `servovalve`).

use crate::components::{ComponentDef, Expansion};
use crate::model::{ErrorKind, ModelError};

/// `servovalve` (being written).
pub static SERVOVALVE: ComponentDef = ComponentDef {
    type_name: "servovalve",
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
        "component servovalve is not available yet",
    ))
}
