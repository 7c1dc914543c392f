//! Circuit elements: ground, resistor, capacitor, inductor, voltage and current sources.

use crate::components::parts::{check_signs, input_q, pd, port, sig};
use crate::components::{ComponentDef, Expansion, PortDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const EL: &str = "electrical";
pub(super) const PN: &[PortDef] = &[
    port("p", Domain::Electrical, "positive terminal (potential v_p)"),
    port("n", Domain::Electrical, "negative terminal (potential v_n)"),
];

/// Terminals `p`, `n` (0-junctions) and a 1-junction `J` between them carrying the
/// current `i` from p to n with the voltage `v = v_p - v_n` (bonds p -> J -> n).
pub(super) fn two_terminal(ex: &mut Expansion<'_>) {
    ex.element("p", "0", &[("domain", EL.into())]);
    ex.element("n", "0", &[("domain", EL.into())]);
    ex.element("J", "1", &[("domain", EL.into())]);
    ex.bond("p", "J");
    ex.bond("J", "n");
    ex.port("p", "p");
    ex.port("n", "n");
}

/// `ground`: the 0 V reference.
pub static GROUND: ComponentDef = ComponentDef {
    type_name: "ground",
    category: "electrical",
    summary: "electrical ground: holds its node at 0 V",
    doc: "An effort source of 0 V on the node `p`: the reference of the potentials. \
Every circuit needs one (or a source tied to it).",
    ports: &[port("p", Domain::Electrical, "the grounded node")],
    params: &[],
    inputs: &[],
    outputs: &[sig("i", "A", "current into ground")],
    uses_fluid: false,
    expand: expand_ground,
};

fn expand_ground(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    ex.element(
        "S",
        "Se",
        &[("effort", "0 V".into()), ("domain", EL.into())],
    );
    ex.element("p", "0", &[("domain", EL.into())]);
    ex.bond("S", "p");
    ex.port("p", "p");
    let i = format!("-{}", ex.q("S.f"));
    ex.output("i", &i);
    Ok(())
}

/// `resistor`.
pub static RESISTOR: ComponentDef = ComponentDef {
    type_name: "resistor",
    category: "electrical",
    summary: "resistor v = R i",
    doc: "Ohm's law between `p` and `n`: `v_p - v_n = R i`, `i` from p to n (an R element \
on the 1-junction of the branch).",
    ports: PN,
    params: &[pd("R", "Ohm", D::RESISTANCE, None, "resistance (>= 0)")],
    inputs: &[],
    outputs: &[
        sig("i", "A", "current from p to n"),
        sig("v", "V", "voltage v_p - v_n"),
    ],
    uses_fluid: false,
    expand: expand_resistor,
};

fn expand_resistor(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &[], &["R"])?;
    two_terminal(ex);
    ex.element("R", "R", &[("R", ex.p("R"))]);
    ex.bond("J", "R");
    let (i, v) = (ex.q("R.f"), ex.q("R.e"));
    ex.output("i", &i);
    ex.output("v", &v);
    Ok(())
}

/// `capacitor`.
pub static CAPACITOR: ComponentDef = ComponentDef {
    type_name: "capacitor",
    category: "electrical",
    summary: "capacitor C dv/dt = i",
    doc: "An ideal capacitor between `p` and `n`: `C d(v_p - v_n)/dt = i`, initial voltage \
`v0` (a C element, state the charge `q = C v`).",
    ports: PN,
    params: &[
        pd("C", "F", D::CAPACITANCE, None, "capacitance (> 0)"),
        pd("v0", "V", D::VOLTAGE, Some("0 V"), "initial voltage"),
    ],
    inputs: &[],
    outputs: &[
        sig("i", "A", "current from p to n"),
        sig("v", "V", "voltage v_p - v_n"),
    ],
    uses_fluid: false,
    expand: expand_capacitor,
};

fn expand_capacitor(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["C"], &[])?;
    two_terminal(ex);
    ex.element("C", "C", &[("C", ex.p("C")), ("e0", ex.p("v0"))]);
    ex.bond("J", "C");
    let (i, v) = (ex.q("C.f"), ex.q("C.e"));
    ex.output("i", &i);
    ex.output("v", &v);
    Ok(())
}

/// `inductor`.
pub static INDUCTOR: ComponentDef = ComponentDef {
    type_name: "inductor",
    category: "electrical",
    summary: "inductor L di/dt = v",
    doc: "An ideal inductor between `p` and `n`: `L di/dt = v_p - v_n`, initial current \
`i0` (an I element, state the flux linkage `L i`).",
    ports: PN,
    params: &[
        pd("L", "H", D::INDUCTANCE, None, "inductance (> 0)"),
        pd("i0", "A", D::CURRENT, Some("0 A"), "initial current"),
    ],
    inputs: &[],
    outputs: &[
        sig("i", "A", "current from p to n"),
        sig("v", "V", "voltage v_p - v_n"),
    ],
    uses_fluid: false,
    expand: expand_inductor,
};

fn expand_inductor(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["L"], &[])?;
    two_terminal(ex);
    ex.element("L", "I", &[("I", ex.p("L")), ("f0", ex.p("i0"))]);
    ex.bond("J", "L");
    let (i, v) = (ex.q("L.f"), ex.q("L.e"));
    ex.output("i", &i);
    ex.output("v", &v);
    Ok(())
}

/// `voltage_source`.
pub static VOLTAGE_SOURCE: ComponentDef = ComponentDef {
    type_name: "voltage_source",
    category: "electrical",
    summary: "voltage source v_p - v_n = V (a signal)",
    doc: "An ideal voltage source: `v_p - v_n = V` (any expression of time and signals); \
the current `i` it delivers flows out of `p` through the external circuit into `n`.",
    ports: PN,
    params: &[],
    inputs: &[sig("V", "V", "source voltage (required)")],
    outputs: &[sig("i", "A", "current delivered (out of p)")],
    uses_fluid: false,
    expand: expand_vsource,
};

fn expand_vsource(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let v = input_q(ex, "V")?;
    ex.element("p", "0", &[("domain", EL.into())]);
    ex.element("n", "0", &[("domain", EL.into())]);
    ex.element("J", "1", &[("domain", EL.into())]);
    ex.element("S", "MSe", &[("effort", v)]);
    // n -> J -> p with the source into J: v_p = v_n + V.
    ex.bond("n", "J");
    ex.bond("S", "J");
    ex.bond("J", "p");
    ex.port("p", "p");
    ex.port("n", "n");
    let i = ex.q("S.f");
    ex.output("i", &i);
    Ok(())
}

/// `current_source`.
pub static CURRENT_SOURCE: ComponentDef = ComponentDef {
    type_name: "current_source",
    category: "electrical",
    summary: "current source: drives the current I out of p (into n)",
    doc: "An ideal current source: the current `I` (any expression) leaves the source at \
`p` and returns at `n`; the voltage across it is the output `v = v_p - v_n`.",
    ports: PN,
    params: &[],
    inputs: &[sig("I", "A", "source current (required)")],
    outputs: &[sig("v", "V", "voltage v_p - v_n")],
    uses_fluid: false,
    expand: expand_isource,
};

fn expand_isource(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let i = input_q(ex, "I")?;
    ex.element("p", "0", &[("domain", EL.into())]);
    ex.element("n", "0", &[("domain", EL.into())]);
    ex.element("J", "1", &[("domain", EL.into())]);
    ex.element("S", "MSf", &[("flow", i)]);
    ex.bond("n", "J");
    ex.bond("S", "J");
    ex.bond("J", "p");
    ex.port("p", "p");
    ex.port("n", "n");
    let v = format!("{} - {}", ex.q("p.e"), ex.q("n.e"));
    ex.output("v", &v);
    Ok(())
}
