//! Pressure relief valve with a first-order spool and a stroke limit: the steady
//! characteristic of a spring- and flow-force-balanced spool, reached through a lag.

use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

/// `relief_valve_lag`.
pub static RELIEF_VALVE_LAG: ComponentDef = ComponentDef {
    type_name: "relief_valve_lag",
    category: "hydraulic",
    summary: "relief valve with a first-order spool lag, spring and flow-force characteristic and a full-open limit",
    doc: r#"A direct-acting pressure relief valve from `in` to `out` whose spool follows its
steady opening through a first-order lag and stops at full opening. The steady opening
balances the pressure force against the spring (characteristic `k_cs`) and the flow
force (characteristic `k_cf`), both given as flow gains at the nominal pressure `p_nom`;
the equations are those of the relief valve of the Hopsan default library
(`HydraulicPressureReliefValve`, Hopsan/hopsan, Apache-2.0; Krus, Jansson and Palmberg,
*Distributed simulation of hydromechanical systems*, 1990), written in continuous time
with the opening `y` relative to full opening:

```text
dp   = p_in - p_out
y_ss = (dp - p_crack) / (q_nom / k_cs + max(dp, 0) q_nom / (k_cf p_nom))
tau y' = y_ss - y,   y held within [0, 1] (no wind-up at either end),  y(0) = y0
q    = y q_nom sroot(dp, dp_lam) / sqrt(p_nom)
```

Below `p_crack` the valve closes (with the lag); above it the steady flow grows with
the overpressure, by `k_cs k_cf / (k_cs + k_cf)` per pascal where the pressure drop is
`p_nom`, and at full opening (`y = 1`) the valve is an orifice passing `q_nom` at `p_nom`. Hopsan's spool lag is the same first-order filter;
its cut-off `(1 + b2 / b1) / tau` with the transmission-line impedance in `b2` is the
discrete form of the pressure feedback that the continuous model has through its
neighbouring volumes. Hopsan's setting `p_max` is an absolute inlet pressure: with the
outlet at a tank of `p_t` (absolute), `p_crack = p_max - p_t`. Hysteresis (Hopsan's `p_h`)
is not modelled."#,
    ports: &[
        port("in", Domain::Hydraulic, "protected side (flow positive from in to out)"),
        port("out", Domain::Hydraulic, "discharge side (tank)"),
    ],
    params: &[
        pd(
            "p_crack",
            "Pa",
            D::PRESSURE,
            Some("200 bar"),
            "cracking pressure difference in -> out (>= 0)",
        ),
        pd(
            "k_cs",
            "m^3/(s Pa)",
            D::HYD_CONDUCTANCE,
            Some("1e-8 m^3/(s*Pa)"),
            "steady flow gain due to the spring (> 0)",
        ),
        pd(
            "k_cf",
            "m^3/(s Pa)",
            D::HYD_CONDUCTANCE,
            Some("1e-8 m^3/(s*Pa)"),
            "steady flow gain due to the flow forces (> 0)",
        ),
        pd(
            "q_nom",
            "m^3/s",
            D::VOLUME_FLOW,
            Some("1e-3 m^3/s"),
            "flow of the fully open valve at the pressure drop p_nom (> 0)",
        ),
        pd(
            "p_nom",
            "Pa",
            D::PRESSURE,
            Some("70 bar"),
            "nominal pressure drop of q_nom and of the gains (> 0; Hopsan: 7 MPa)",
        ),
        pd(
            "tau",
            "s",
            D::TIME,
            Some("10 ms"),
            "time constant of the spool (> 0)",
        ),
        pd(
            "y0",
            "1",
            D::NONE,
            Some("0"),
            "initial relative opening (0..1)",
        ),
        pd(
            "dp_lam",
            "Pa",
            D::PRESSURE,
            Some("1e3 Pa"),
            "regularisation pressure of the square root (> 0)",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("q", "m^3/s", "flow from in to out"),
        sig("y", "1", "relative opening 0..1"),
        sig("y_ss", "1", "steady opening the spool moves to (unclamped)"),
    ],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &["k_cs", "k_cf", "q_nom", "p_nom", "tau", "dp_lam"],
        &["p_crack"],
    )?;
    for n in ["in", "out"] {
        ex.element(n, "0", &[("domain", "hydraulic".into())]);
        ex.port(n, n);
    }
    let dp = format!("({} - {})", ex.q("in.e"), ex.q("out.e"));
    let (qn, pn) = (ex.p("q_nom"), ex.p("p_nom"));
    let ss = format!(
        "({dp} - {pc}) / ({qn} / {kcs} + max({dp}, 0) * {qn} / ({kcf} * {pn}))",
        pc = ex.p("p_crack"),
        kcs = ex.p("k_cs"),
        kcf = ex.p("k_cf"),
    );
    ex.output("y_ss", &ss);
    let (yss, y, tau) = (ex.q("y_ss"), ex.q("x"), ex.p("tau"));
    let rate = format!(
        "if({y} >= 1, min(({yss} - {y}) / {tau}, 0), if({y} <= 0, max(({yss} - {y}) / {tau}, 0), ({yss} - {y}) / {tau}))"
    );
    ex.block("x", "integrator", &[("input", rate), ("x0", ex.p("y0"))]);
    ex.output("y", &format!("clamp({y}, 0, 1)"));
    let yc = ex.q("y");
    ex.element("J", "1", &[("domain", "hydraulic".into())]);
    let law = format!("{yc} * {qn} * sroot(e, {}) / sqrt({pn})", ex.p("dp_lam"));
    ex.element("R", "MR", &[("flow", law)]);
    ex.bond("in", "J");
    ex.bond("J", "out");
    ex.bond("J", "R");
    let q = ex.q("R.f");
    ex.output("q", &q);
    Ok(())
}
