//! Electrical and electromechanical components. An electrical node (a port) is a
//! 0-junction: its bonds share the potential (V), and the currents (A) into it sum to
//! zero. Potentials are relative to a `ground` component (0 V).

mod circuit;
mod motor;

use super::ComponentDef;

/// Every electrical component.
pub static ALL: &[&ComponentDef] = &[
    &circuit::GROUND,
    &circuit::RESISTOR,
    &circuit::CAPACITOR,
    &circuit::INDUCTOR,
    &circuit::VOLTAGE_SOURCE,
    &circuit::CURRENT_SOURCE,
    &motor::DC_MOTOR,
    &motor::PWM_AMPLIFIER,
];
