//! Pressure source, tank and flow source.

use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension;

/// `pressure_source`: an ideal pressure P at port `out`, or P behind a laminar
/// resistance R when R is given.
pub static PRESSURE_SOURCE: ComponentDef = ComponentDef {
    type_name: "pressure_source",
    category: "hydraulic",
    summary: "ideal pressure source, optionally behind a laminar resistance",
    doc: "Port `out` (a 0-junction, so any number of bonds and either direction) is at pressure `P` (an Se element). When `R` is given the source is \
behind a laminar resistance: `p_out = P - R q` (Se and R on a 1-junction). \
`P` may also be given as an expression of time or signals through the input `p`.",
    ports: &[PortDef {
        name: "out",
        domain: Domain::Hydraulic,
        description: "supply port, flow positive out of the source",
    }],
    params: &[
        ParamDef {
            name: "P",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("0 Pa"),
            description: "supply pressure (gauge)",
        },
        ParamDef {
            name: "R",
            unit: "Pa s/m^3",
            dim: Dimension::HYD_RESISTANCE,
            default: Some("0 Pa*s/m^3"),
            description: "internal laminar resistance (0: ideal source)",
        },
    ],
    inputs: &[SignalDef {
        name: "p",
        unit: "Pa",
        description: "pressure as an expression (replaces P)",
    }],
    outputs: &[SignalDef {
        name: "q",
        unit: "m^3/s",
        description: "delivered flow",
    }],
    uses_fluid: false,
    expand: expand_source,
};

/// `tank`: the reservoir, an ideal pressure (default 0) at port `in`.
pub static TANK: ComponentDef = ComponentDef {
    type_name: "tank",
    category: "hydraulic",
    summary: "reservoir at a constant pressure (default 0 gauge)",
    doc: "Port `in` (a 0-junction: any number of bonds) is at pressure `P` (default 0): an Se element; flow positive into the \
tank. With `R` given, the tank is behind a laminar resistance.",
    ports: &[PortDef {
        name: "in",
        domain: Domain::Hydraulic,
        description: "return port, flow positive into the tank",
    }],
    params: &[
        ParamDef {
            name: "P",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("0 Pa"),
            description: "tank pressure (gauge)",
        },
        ParamDef {
            name: "R",
            unit: "Pa s/m^3",
            dim: Dimension::HYD_RESISTANCE,
            default: Some("0 Pa*s/m^3"),
            description: "laminar resistance before the tank (0: ideal)",
        },
    ],
    inputs: &[],
    outputs: &[SignalDef {
        name: "q",
        unit: "m^3/s",
        description: "flow into the tank",
    }],
    uses_fluid: false,
    expand: expand_tank,
};

/// `flow_source`: an ideal flow source at port `out`.
pub static FLOW_SOURCE: ComponentDef = ComponentDef {
    type_name: "flow_source",
    category: "hydraulic",
    summary: "ideal flow source (pump)",
    doc: "Port `out` delivers the flow `Q` (an Sf element), or the input `q` when given.",
    ports: &[PortDef {
        name: "out",
        domain: Domain::Hydraulic,
        description: "flow positive out of the source",
    }],
    params: &[ParamDef {
        name: "Q",
        unit: "m^3/s",
        dim: Dimension::VOLUME_FLOW,
        default: Some("0 m^3/s"),
        description: "delivered flow",
    }],
    inputs: &[SignalDef {
        name: "q",
        unit: "m^3/s",
        description: "flow as an expression (replaces Q)",
    }],
    outputs: &[SignalDef {
        name: "p",
        unit: "Pa",
        description: "pressure at the port",
    }],
    uses_fluid: false,
    expand: expand_flow,
};

fn expand_source(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let p = if ex.has_input("p") {
        ex.input("p")?
    } else {
        ex.p("P")
    };
    ex.element("S", "Se", &[("effort", p), ("domain", "hydraulic".into())]);
    ex.element("out", "0", &[]);
    if ex.given("R") {
        ex.element("J", "1", &[]);
        ex.element("Ri", "R", &[("R", ex.p("R"))]);
        ex.bond("S", "J");
        ex.bond("J", "Ri");
        ex.bond("J", "out");
    } else {
        ex.bond("S", "out");
    }
    ex.port("out", "out");
    let q = ex.q("S.f");
    ex.output("q", &q);
    Ok(())
}

fn expand_tank(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    ex.element(
        "S",
        "Se",
        &[("effort", ex.p("P")), ("domain", "hydraulic".into())],
    );
    ex.element("in", "0", &[]);
    if ex.given("R") {
        ex.element("J", "1", &[]);
        ex.element("Ri", "R", &[("R", ex.p("R"))]);
        ex.bond("in", "J");
        ex.bond("J", "Ri");
        ex.bond("J", "S");
    } else {
        ex.bond("in", "S");
    }
    ex.port("in", "in");
    // S.f is positive out of the source; into the tank is its negative.
    let q = format!("-{}", ex.q("S.f"));
    ex.output("q", &q);
    Ok(())
}

fn expand_flow(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let q = if ex.has_input("q") {
        ex.input("q")?
    } else {
        ex.p("Q")
    };
    ex.element("S", "Sf", &[("flow", q), ("domain", "hydraulic".into())]);
    ex.element("out", "0", &[]);
    ex.bond("S", "out");
    ex.port("out", "out");
    let p = ex.q("S.e");
    ex.output("p", &p);
    Ok(())
}
