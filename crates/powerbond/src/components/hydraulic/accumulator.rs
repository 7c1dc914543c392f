//! Gas-charged accumulator with a polytropic gas law.

use super::cylinder::check;
use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension;

/// `accumulator`: gas-charged (bladder/piston) accumulator behind a laminar inlet.
pub static ACCUMULATOR: ComponentDef = ComponentDef {
    type_name: "accumulator",
    category: "hydraulic",
    summary: "gas-charged accumulator, polytropic gas law, laminar inlet",
    doc: r#"A gas-charged accumulator (the three accumulators of Arvani et al. 2011, section 2.5
and figure 10, which gives no equations for them; the polytropic gas law below is the
project's model).

The liquid volume `V_l` is the stored quantity of a nonlinear C element; the gas
(precharge `p_0` at the gas volume `V_0`) is compressed polytropically:

    p_gas = p_0 (V_0 / (V_0 - V_l))^kappa          0 <= V_l <= V_lmax
    p_gas = p_0 + (beta / V_eps) V_l                V_l < 0 (empty: the fluid's stiffness)

with `beta` from the fluid. The law is continuous at `V_l = 0`. It is singular at
`V_l = V_0`; above `V_lmax = 0.99 V_0` (a pressure ratio 100^kappa = 631 with kappa = 1.4)
it is continued by its tangent, `p = p(V_lmax) (1 + kappa (V_l - V_lmax)/(V_0 - V_lmax))`,
so the pressure stays finite and increasing.

The inlet is a laminar resistance `R_in` in series (a 1-junction between the port's
0-junction and the C): `p_port - p_gas = R_in q`, `q` positive into the accumulator.

**Initial state:** the liquid volume consistent with the initial pressure `p_init`
(default `p_0`):

    V_l0 = V_0 (1 - (p_0/p_init)^(1/kappa))    if p_init > p_0
    V_l0 = (p_init - p_0) V_eps / beta          otherwise

Pressures are gauge, as everywhere in the shaker model (the precharge law is applied to
gauge pressures).
Checked at expansion (literal values): `V_0 > 0`, `p_0 > 0`, `kappa > 0`, `R_in > 0`,
`V_eps > 0`.

Sources: Arvani et al. (2011), section 2.5 and figure 10 (three accumulators); the gas
law, the precharge, the volumes and the inlet resistance are the project's (*assumed*):
V_0 = 1 L and p_0 = 14 MPa at the supply, 0.5 L and 0.1 MPa at the return in the
shaker's full circuit."#,
    ports: &[PortDef {
        name: "port",
        domain: Domain::Hydraulic,
        description: "liquid port (flow positive into the accumulator)",
    }],
    params: &[
        ParamDef {
            name: "V_0",
            unit: "m^3",
            dim: Dimension::VOLUME,
            default: None,
            description: "gas volume at the precharge pressure",
        },
        ParamDef {
            name: "p_0",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: None,
            description: "precharge pressure",
        },
        ParamDef {
            name: "kappa",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1.4"),
            description: "polytropic exponent",
        },
        ParamDef {
            name: "R_in",
            unit: "Pa s/m^3",
            dim: Dimension::HYD_RESISTANCE,
            default: Some("1e7 Pa*s/m^3"),
            description: "inlet laminar resistance",
        },
        ParamDef {
            name: "p_init",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("p_0"),
            description: "initial liquid pressure",
        },
        ParamDef {
            name: "V_eps",
            unit: "m^3",
            dim: Dimension::VOLUME,
            default: Some("1e-6 m^3"),
            description: "stiffness volume when empty (p = p_0 + beta V_l / V_eps)",
        },
    ],
    inputs: &[],
    outputs: &[
        SignalDef {
            name: "p_gas",
            unit: "Pa",
            description: "gas pressure (the liquid pressure behind the inlet)",
        },
        SignalDef {
            name: "V_l",
            unit: "m^3",
            description: "liquid volume",
        },
        SignalDef {
            name: "q",
            unit: "m^3/s",
            description: "flow into the accumulator",
        },
    ],
    uses_fluid: true,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let pos = |v: f64| v > 0.0;
    check(ex, "V_0", "m^3", pos, "positive")?;
    check(ex, "p_0", "Pa", pos, "positive (the precharge)")?;
    check(ex, "kappa", "", pos, "positive")?;
    check(ex, "R_in", "Pa s/m^3", pos, "positive")?;
    check(ex, "V_eps", "m^3", pos, "positive")?;

    let inst = ex.name.clone();
    let p = |n: &str| format!("{inst}.{n}");
    let (v0, p0, kappa, beta, veps) =
        (p("V_0"), p("p_0"), p("kappa"), ex.fluid("beta"), p("V_eps"));
    ex.derived("V_lmax", &format!("0.99 * {v0}"));
    ex.derived(
        "V_l0",
        &format!(
            "if({pi} > {p0}, {v0} * (1 - ({p0} / {pi})^(1 / {kappa})), ({pi} - {p0}) * {veps} / {beta})",
            pi = p("p_init")
        ),
    );
    let vmax = p("V_lmax");
    let law = format!(
        "if(q < 0, {p0} + {beta} / {veps} * q, \
         {p0} * ({v0} / ({v0} - min(q, {vmax})))^{kappa} \
         * (1 + {kappa} * max(q - {vmax}, 0) / ({v0} - {vmax})))"
    );
    ex.element("N", "0", &[("domain", "hydraulic".into())]);
    ex.element("J", "1", &[("domain", "hydraulic".into())]);
    ex.element("Gas", "C", &[("effort", law), ("q0", p("V_l0"))]);
    ex.element("Rin", "R", &[("R", p("R_in"))]);
    ex.bond("N", "J");
    ex.bond("J", "Gas");
    ex.bond("J", "Rin");
    ex.port("port", "N");
    ex.output("p_gas", &ex.q("Gas.e"));
    ex.output("V_l", &ex.q("Gas.q"));
    ex.output("q", &ex.q("Gas.f"));
    Ok(())
}
