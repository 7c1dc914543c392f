//! Hydraulic components. Efforts are gauge pressures (Pa), flows volume flows (m^3/s).

mod accumulator;
mod cylinder;
mod fluid;
mod hose;
mod laminar;
mod orifice;
mod relief_valve;
mod servovalve;
mod sources;

use super::ComponentDef;

/// Every hydraulic component.
pub static ALL: &[&ComponentDef] = &[
    &fluid::FLUID,
    &sources::PRESSURE_SOURCE,
    &sources::TANK,
    &sources::FLOW_SOURCE,
    &orifice::ORIFICE,
    &laminar::LAMINAR,
    &servovalve::SERVOVALVE,
    &relief_valve::RELIEF_VALVE,
    &cylinder::CYLINDER,
    &accumulator::ACCUMULATOR,
    &hose::HOSE,
];
