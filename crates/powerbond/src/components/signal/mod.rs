//! Signal components (controllers, reference generators, signal processing).

pub(crate) mod blocks;
mod controllers;
mod pid;
pub(crate) mod reference;
mod reference_multisine;
mod servo_feedforward;

use super::ComponentDef;

pub use blocks::noise_phases;

/// Every signal component.
pub static ALL: &[&ComponentDef] = &[
    &pid::PID,
    &reference::REFERENCE_STEP,
    &reference::REFERENCE_SINE,
    &reference::REFERENCE_TABLE,
    &reference_multisine::REFERENCE_MULTISINE,
    &servo_feedforward::SERVO_FEEDFORWARD,
    &controllers::P_CONTROLLER,
    &controllers::PI_CONTROLLER,
    &controllers::PID_CONTROLLER,
    &blocks::FIRST_ORDER_LAG,
    &blocks::LIMITED_INTEGRATOR,
    &blocks::RATE_LIMITER,
    &blocks::DEAD_ZONE,
    &blocks::SATURATION,
    &blocks::HYSTERESIS,
    &blocks::LOOKUP_1D,
    &blocks::LOOKUP_2D,
    &blocks::NOISE_SOURCE,
];
