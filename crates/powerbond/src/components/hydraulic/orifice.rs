//! Sharp-edged orifice with the regularised square-root law.

use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension;

/// `orifice`: turbulent orifice between ports `a` and `b`.
pub static ORIFICE: ComponentDef = ComponentDef {
    type_name: "orifice",
    category: "hydraulic",
    summary: "turbulent orifice, q = Cd A sqrt(2/rho) sroot(p_a - p_b)",
    doc: "Flow from `a` to `b`: `q = Cd * A * sqrt(2 / rho) * sroot(p_a - p_b, dp_lam)`, the \
turbulent sharp-edged orifice equation (Merritt 1967, Hydraulic Control Systems, chapter 3; \
Cd = 0.61 is its classic sharp-edged value) with the project's regularised root `sroot(dp, d) = dp / (dp^2 + d^2)^(1/4)`, which tends to \
sign(dp) sqrt(|dp|) above `dp_lam` and is linear (laminar) below it, so the Jacobian \
stays finite at zero pressure drop. An MR element on a 1-junction between the two port 0-junctions. \
The input `opening` (0..1) scales the area when given.",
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
    params: &[
        ParamDef {
            name: "Cd",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("0.61"),
            description: "discharge coefficient",
        },
        ParamDef {
            name: "A",
            unit: "m^2",
            dim: Dimension::AREA,
            default: None,
            description: "orifice area",
        },
        ParamDef {
            name: "dp_lam",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("1e4 Pa"),
            description: "regularisation pressure of the square root",
        },
    ],
    inputs: &[SignalDef {
        name: "opening",
        unit: "1",
        description: "area fraction (default 1)",
    }],
    outputs: &[SignalDef {
        name: "q",
        unit: "m^3/s",
        description: "flow from a to b",
    }],
    uses_fluid: true,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let open = if ex.has_input("opening") {
        format!("{} * ", ex.input("opening")?)
    } else {
        String::new()
    };
    let law = format!(
        "{open}{} * {} * sqrt(2 / {}) * sroot(e, {})",
        ex.p("Cd"),
        ex.p("A"),
        ex.fluid("rho"),
        ex.p("dp_lam")
    );
    // Each port is its own 0-junction, so the law follows the port pressures whatever
    // the direction of the outer bonds.
    ex.element("a", "0", &[("domain", "hydraulic".into())]);
    ex.element("b", "0", &[]);
    ex.element("J", "1", &[]);
    ex.element("R", "MR", &[("flow", law)]);
    ex.bond("a", "J");
    ex.bond("J", "b");
    ex.bond("J", "R");
    ex.port("a", "a");
    ex.port("b", "b");
    let q = ex.q("R.f");
    ex.output("q", &q);
    Ok(())
}
