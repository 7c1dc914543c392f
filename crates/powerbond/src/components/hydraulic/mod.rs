//! Hydraulic components. Efforts are gauge pressures (Pa), flows volume flows (m^3/s).

mod accumulator;
mod actuators;
mod counterbalance;
mod cylinder;
mod fluid;
mod hose;
mod laminar;
mod laminar_variable;
mod ls_pump;
mod ls_valve;
mod machines;
mod orifice;
mod relief_valve;
mod relief_valve_lag;
mod sensors;
mod servovalve;
mod sources;
mod valve_4_3;
mod valves;

pub(crate) use cylinder::{check, literal};

use super::ComponentDef;

/// Every hydraulic component.
pub static ALL: &[&ComponentDef] = &[
    &fluid::FLUID,
    &sources::PRESSURE_SOURCE,
    &sources::TANK,
    &sources::FLOW_SOURCE,
    &orifice::ORIFICE,
    &laminar::LAMINAR,
    &laminar_variable::VARIABLE_LAMINAR,
    &servovalve::SERVOVALVE,
    &relief_valve::RELIEF_VALVE,
    &relief_valve_lag::RELIEF_VALVE_LAG,
    &cylinder::CYLINDER,
    &accumulator::ACCUMULATOR,
    &hose::HOSE,
    &actuators::VOLUME,
    &actuators::DOUBLE_ROD_CYLINDER,
    &actuators::SINGLE_ACTING_CYLINDER,
    &valves::CHECK_VALVE,
    &valves::PILOT_CHECK_VALVE,
    &valves::VALVE_2_2,
    &valves::VALVE_3_2,
    &valve_4_3::VALVE_4_3,
    &ls_valve::VALVE_4_3_LS,
    &valves::RELIEF_VALVE_POPPET,
    &valves::PRESSURE_REDUCING_VALVE,
    &valves::FLOW_CONTROL_VALVE,
    &valves::SHUTTLE_VALVE,
    &counterbalance::COUNTERBALANCE_VALVE,
    &machines::PUMP,
    &machines::VARIABLE_PUMP,
    &machines::PC_PUMP,
    &ls_pump::LS_PUMP,
    &machines::HYDRAULIC_MOTOR,
    &sensors::PRESSURE_SENSOR,
    &sensors::FLOW_SENSOR,
    &sensors::POWER_SENSOR,
];
