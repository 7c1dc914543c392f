//! Hydraulic sensors: pressure, flow and hydraulic power (ideal: no flow drawn, no
//! pressure drop, no dynamics).

use crate::components::parts::{port, sig};
use crate::components::{ComponentDef, Expansion};
use crate::graph::Domain;
use crate::spec::ModelError;

/// `pressure_sensor`.
pub static PRESSURE_SENSOR: ComponentDef = ComponentDef {
    type_name: "pressure_sensor",
    category: "hydraulic",
    summary: "ideal pressure sensor at a node: output p",
    doc: "An ideal pressure sensor (no flow drawn, no dynamics): the port `a` is a \
0-junction bonded to the node, and the output `p` is its pressure.",
    ports: &[port("a", Domain::Hydraulic, "the measured node")],
    params: &[],
    inputs: &[],
    outputs: &[sig("p", "Pa", "pressure")],
    uses_fluid: false,
    expand: expand_p,
};

fn expand_p(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    ex.element("a", "0", &[("domain", "hydraulic".into())]);
    ex.port("a", "a");
    let p = ex.q("a.e");
    ex.output("p", &p);
    Ok(())
}

fn inline(ex: &mut Expansion<'_>) {
    ex.element("a", "0", &[("domain", "hydraulic".into())]);
    ex.element("b", "0", &[("domain", "hydraulic".into())]);
    ex.element("J", "1", &[("domain", "hydraulic".into())]);
    ex.bond("a", "J");
    ex.bond("J", "b");
    ex.port("a", "a");
    ex.port("b", "b");
    let q = ex.q("J.f");
    ex.output("q", &q);
}

/// `flow_sensor`.
pub static FLOW_SENSOR: ComponentDef = ComponentDef {
    type_name: "flow_sensor",
    category: "hydraulic",
    summary: "ideal in-line flow sensor: output q from a to b (no pressure drop)",
    doc: "An ideal in-line flow meter between `a` and `b` (no pressure drop, no \
dynamics): a 1-junction between the two port 0-junctions; `q` is the flow from `a` to `b`.",
    ports: &[
        port("a", Domain::Hydraulic, "inlet (flow positive from a to b)"),
        port("b", Domain::Hydraulic, "outlet"),
    ],
    params: &[],
    inputs: &[],
    outputs: &[sig("q", "m^3/s", "flow from a to b")],
    uses_fluid: false,
    expand: expand_q,
};

fn expand_q(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    inline(ex);
    Ok(())
}

/// `power_sensor`.
pub static POWER_SENSOR: ComponentDef = ComponentDef {
    type_name: "power_sensor",
    category: "hydraulic",
    summary: "ideal in-line hydraulic power sensor: P = p q (gauge), with p and q",
    doc: "An ideal in-line sensor between `a` and `b` (no pressure drop): the flow `q` \
from `a` to `b`, the pressure `p` and the hydraulic power `P = p q` carried past it \
(gauge pressure: the power relative to the tank).",
    ports: &[
        port("a", Domain::Hydraulic, "inlet (flow positive from a to b)"),
        port("b", Domain::Hydraulic, "outlet"),
    ],
    params: &[],
    inputs: &[],
    outputs: &[
        sig("P", "W", "hydraulic power p q"),
        sig("p", "Pa", "pressure"),
        sig("q", "m^3/s", "flow from a to b"),
    ],
    uses_fluid: false,
    expand: expand_power,
};

fn expand_power(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    inline(ex);
    let p = ex.q("a.e");
    ex.output("p", &p);
    let pw = format!("{} * {}", ex.q("p"), ex.q("q"));
    ex.output("P", &pw);
    Ok(())
}
