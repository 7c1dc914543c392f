//! Signal components (controllers, reference generators).

mod pid;
mod reference;

use super::ComponentDef;

/// Every signal component.
pub static ALL: &[&ComponentDef] = &[
    &pid::PID,
    &reference::REFERENCE_STEP,
    &reference::REFERENCE_SINE,
    &reference::REFERENCE_TABLE,
];
