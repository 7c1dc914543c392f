//! Laminar restriction.

use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension;

/// `laminar_restriction`: q = (p_a - p_b) / R.
pub static LAMINAR: ComponentDef = ComponentDef {
    type_name: "laminar_restriction",
    category: "hydraulic",
    summary: "laminar restriction, p_a - p_b = R q",
    doc: "A linear R element on a 1-junction between the port 0-junctions `a` and `b`: \
`p_a - p_b = R q`, flow positive from a to b. For a pipe of length L and diameter D, \
Hagen-Poiseuille gives R = 128 mu L / (pi D^4).",
    ports: &[
        PortDef {
            name: "a",
            domain: Domain::Hydraulic,
            description: "inlet (flow positive from a to b)",
        },
        PortDef {
            name: "b",
            domain: Domain::Hydraulic,
            description: "outlet",
        },
    ],
    params: &[ParamDef {
        name: "R",
        unit: "Pa s/m^3",
        dim: Dimension::HYD_RESISTANCE,
        default: None,
        description: "resistance",
    }],
    inputs: &[],
    outputs: &[SignalDef {
        name: "q",
        unit: "m^3/s",
        description: "flow from a to b",
    }],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    ex.element("a", "0", &[("domain", "hydraulic".into())]);
    ex.element("b", "0", &[]);
    ex.element("J", "1", &[]);
    ex.element("R", "R", &[("R", ex.p("R"))]);
    ex.bond("a", "J");
    ex.bond("J", "b");
    ex.bond("J", "R");
    ex.port("a", "a");
    ex.port("b", "b");
    let q = ex.q("R.f");
    ex.output("q", &q);
    Ok(())
}
