//! `valve_4_3_ls`: the 4/3 proportional valve of `valve_4_3` with a load-sensing port.

use super::valve_4_3::{expand_43, OUTPUTS_43, PARAMS_43};
use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const H: Domain = Domain::Hydraulic;

const N43: usize = PARAMS_43.len();

const EXTRA: [ParamDef; 2] = [
    pd(
        "R_L",
        "Pa s/m^3",
        D::HYD_RESISTANCE,
        Some("1e9 Pa*s/m^3"),
        "resistance of the load-sensing passage between the sensed pressure and L (> 0)",
    ),
    pd(
        "x_sw",
        "m",
        D::LENGTH,
        Some("1e-6 m"),
        "spool travel over which the sensed pressure passes from p_B to p_A (> 0)",
    ),
];

const PARAMS: [ParamDef; N43 + 2] = {
    let mut out = [EXTRA[0]; N43 + 2];
    let mut i = 0;
    while i < N43 {
        out[i] = PARAMS_43[i];
        i += 1;
    }
    out[N43] = EXTRA[0];
    out[N43 + 1] = EXTRA[1];
    out
};

const OUTPUTS: [SignalDef; 9] = {
    let mut out = [OUTPUTS_43[0]; 9];
    let mut i = 0;
    while i < 7 {
        out[i] = OUTPUTS_43[i];
        i += 1;
    }
    out[7] = sig(
        "p_load",
        "Pa",
        "sensed load pressure: p_A for x > x_sw, p_B for x < -x_sw",
    );
    out[8] = sig(
        "q_L",
        "m^3/s",
        "flow out of the valve at L into the load-sensing line",
    );
    out
};

/// `valve_4_3_ls`.
pub static VALVE_4_3_LS: ComponentDef = ComponentDef {
    type_name: "valve_4_3_ls",
    category: "hydraulic",
    summary:
        "4/3 proportional valve with a load-sensing port L: the pressure of the open work port",
    doc: r#"The four-way proportional valve of `valve_4_3` (same spool, lands, centre
variants and parameters) with a load-sensing port `L`, the valve of a load-sensing
system (Manring, *Hydraulic Control Systems*, 2005, section 4.9; the closed-centre LS
valve of Hopsan's `Hydraulic43LoadSensingValve`, Hopsan/hopsan, Apache-2.0). The port
senses the pressure of the work port the spool opens to the supply, `p_A` for `x > 0`
and `p_B` for `x < 0`, so that a shuttle-valve network (`shuttle_valve`) can pass the
highest load pressure to a load-sensing pump (`ls_pump`):

```text
s      = clamp(0.5 + x / (2 x_sw), 0, 1)
p_load = p_B + s (p_A - p_B)
q_L    = (p_load - p_L) / R_L                 (flow out of the valve at L)
```

The sensing passage is a laminar resistance `R_L` from an ideal source at `p_load`: the
flow of the LS line is not taken from the work port (it is tiny), as in Hopsan, whose
port is the ideal source itself (`R_L -> 0`). Hopsan switches at `x = 0` exactly; here
the switch is spread over `|x| < x_sw` (default 1 um) so that the sensed pressure stays
continuous when the spool crosses the centre."#,
    ports: &[
        port("P", H, "supply"),
        port("T", H, "tank"),
        port("A", H, "work port A (q_A positive out of the valve)"),
        port("B", H, "work port B (q_B positive out of the valve)"),
        port("L", H, "load-sensing port (pressure of the open work port)"),
    ],
    params: &PARAMS,
    inputs: &[sig("u", "1", "command -1..1 (required)")],
    outputs: &OUTPUTS,
    uses_fluid: true,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["R_L", "x_sw"], &[])?;
    expand_43(ex)?;
    let s = format!("clamp(0.5 + {} / (2 * {}), 0, 1)", ex.q("x"), ex.p("x_sw"));
    let (pa, pb) = (ex.q("A.e"), ex.q("B.e"));
    ex.output("p_load", &format!("{pb} + ({s}) * ({pa} - {pb})"));
    ex.element(
        "SL",
        "Se",
        &[("effort", ex.q("p_load")), ("domain", "hydraulic".into())],
    );
    ex.element("JL", "1", &[("domain", "hydraulic".into())]);
    ex.element("RL", "R", &[("R", ex.p("R_L"))]);
    ex.element("L", "0", &[("domain", "hydraulic".into())]);
    ex.bond("SL", "JL");
    ex.bond("JL", "RL");
    ex.bond("JL", "L");
    ex.port("L", "L");
    let q = ex.q("RL.f");
    ex.output("q_L", &q);
    Ok(())
}
