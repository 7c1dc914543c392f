//! Placeholder being written (component `pid`).

use crate::components::{ComponentDef, Expansion};
use crate::model::{ErrorKind, ModelError};

/// `pid` (being written).
pub static PID: ComponentDef = ComponentDef {
    type_name: "pid",
    category: "signal",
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
    Err(ex.error(ErrorKind::UnknownType, "component pid is not available yet"))
}
