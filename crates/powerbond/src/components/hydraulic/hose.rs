//! Placeholder being written (component `hose`).

use crate::components::{ComponentDef, Expansion};
use crate::model::{ErrorKind, ModelError};

/// `hose` (being written).
pub static HOSE: ComponentDef = ComponentDef {
    type_name: "hose",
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
        "component hose is not available yet",
    ))
}
