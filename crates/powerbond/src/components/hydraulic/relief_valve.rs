//! Direct-acting pressure relief valve with a linear opening characteristic.

use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension;

/// `relief_valve`: q = K_rv max(0, (p_in - p_out) - p_crack).
pub static RELIEF_VALVE: ComponentDef = ComponentDef {
    type_name: "relief_valve",
    category: "hydraulic",
    summary: "pressure relief valve, q = K_rv max(0, p_in - p_out - p_crack)",
    doc: r#"Pressure relief valve from port `in` to port `out` (the port relief valves A -> T
and B -> T of Arvani et al. 2011, section 2.3 and figures 9-10, which bleed fluid when the
pressure exceeds a threshold; the linear characteristic below is the project's):

    q = K_rv * max(0, (p_in - p_out) - p_crack)

closed below the cracking pressure difference `p_crack`, then a linear
pressure-flow characteristic of conductance `K_rv`; it never flows backwards.
An MR element on a 1-junction between two inner 0-junctions that are the ports, so the
direction of the outer bonds does not matter; `q` is positive from `in` to `out`.

Defaults (*assumed*: the paper gives no values): `p_crack` 24 MPa, `K_rv` 1e-9 m^3/(s Pa)."#,
    ports: &[
        PortDef {
            name: "in",
            domain: Domain::Hydraulic,
            description: "protected side (flow positive from in to out)",
        },
        PortDef {
            name: "out",
            domain: Domain::Hydraulic,
            description: "discharge side (tank)",
        },
    ],
    params: &[
        ParamDef {
            name: "p_crack",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("24 MPa"),
            description: "cracking pressure difference",
        },
        ParamDef {
            name: "K_rv",
            unit: "m^3/(s Pa)",
            dim: Dimension::HYD_CONDUCTANCE,
            default: Some("1e-9 m^3/(s*Pa)"),
            description: "flow gain above the cracking pressure",
        },
    ],
    inputs: &[],
    outputs: &[SignalDef {
        name: "q",
        unit: "m^3/s",
        description: "flow from in to out",
    }],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    ex.element("In", "0", &[("domain", "hydraulic".into())]);
    ex.element("Out", "0", &[("domain", "hydraulic".into())]);
    ex.element("J", "1", &[("domain", "hydraulic".into())]);
    let law = format!("{} * max(0, e - {})", ex.p("K_rv"), ex.p("p_crack"));
    ex.element("R", "MR", &[("flow", law)]);
    ex.bond("In", "J");
    ex.bond("J", "Out");
    ex.bond("J", "R");
    ex.port("in", "In");
    ex.port("out", "Out");
    let q = ex.q("R.f");
    ex.output("q", &q);
    Ok(())
}
