//! Mechanical components, translation and rotation. A mechanical node (a port) is a
//! 1-junction: every bond to it shares its velocity (m/s) or angular velocity (rad/s),
//! and the forces (N) or torques (N m) of its bonds sum to zero. Positive motion is
//! along +x (translation) or counter-clockwise (rotation) for every port.

mod common;
mod rotation;
mod translation;

use super::ComponentDef;

/// Every mechanical component.
pub static ALL: &[&ComponentDef] = &[
    &translation::MASS,
    &translation::SPRING,
    &translation::DAMPER,
    &translation::FRICTION,
    &translation::HARD_STOP,
    &translation::BACKLASH,
    &translation::FORCE_SOURCE,
    &translation::VELOCITY_SOURCE,
    &translation::LEVER,
    &rotation::INERTIA,
    &rotation::TORSION_SPRING,
    &rotation::ROTATIONAL_DAMPER,
    &rotation::ROTATIONAL_FRICTION,
    &rotation::TORQUE_SOURCE,
    &rotation::SPEED_SOURCE,
    &rotation::GEAR,
    &rotation::RACK_PINION,
];
