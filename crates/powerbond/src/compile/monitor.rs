//! Monitors (guard rails) of a compiled system: see [`crate::monitor`] for the idea.

use crate::graph::MonitorKind;

/// A monitor of a compiled system (its expressions are evaluated with the outputs, see
/// [`System::monitor_values`](super::System::monitor_values)).
#[derive(Clone, Debug, PartialEq)]
pub struct MonitorInfo {
    /// Qualified name.
    pub name: String,
    /// Which side of the limit is the trouble.
    pub kind: MonitorKind,
    /// What it means.
    pub message: String,
}
