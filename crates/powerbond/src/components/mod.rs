//! The component library: each component expands into bond-graph elements, signal
//! blocks and bonds of a [`ModelSpec`], with its ports bound to inner elements.

use crate::model::{ErrorKind, ModelError, ModelSpec};

/// Expand every component instance of `spec` into elements, blocks and bonds.
pub fn expand_all(spec: &mut ModelSpec) -> Result<(), ModelError> {
    if let Some(c) = spec.components.first() {
        let mut loc = c.type_loc.clone();
        if loc.file.is_empty() {
            loc.file = spec.file.clone();
        }
        return Err(ModelError::new(
            ErrorKind::UnknownType,
            loc,
            format!(
                "unknown component type '{}' for '{}' (the component library is empty in this version)",
                c.type_name, c.name
            ),
        ));
    }
    Ok(())
}
