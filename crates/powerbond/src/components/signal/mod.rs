//! Signal components (controllers, reference generators).

mod pid;
mod reference;
mod reference_multisine;
mod servo_feedforward;

use super::ComponentDef;

/// Every signal component.
pub static ALL: &[&ComponentDef] = &[
    &pid::PID,
    &reference::REFERENCE_STEP,
    &reference::REFERENCE_SINE,
    &reference::REFERENCE_TABLE,
    &reference_multisine::REFERENCE_MULTISINE,
    &servo_feedforward::SERVO_FEEDFORWARD,
];
