//! Laminar restriction whose conductance is a signal (a variable load or leak).

use crate::components::parts::{input_q, pd, port, sig};
use crate::components::{ComponentDef, Expansion};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

/// `variable_laminar_restriction`: q = max(K, 0) (p_a - p_b), K a signal.
pub static VARIABLE_LAMINAR: ComponentDef = ComponentDef {
    type_name: "variable_laminar_restriction",
    category: "hydraulic",
    summary: "laminar restriction with a signal conductance: q = max(K, 0) (p_a - p_b)",
    doc: r#"A laminar (Hagen-Poiseuille) restriction between `a` and `b` whose conductance is
a signal, for a load or a leak that changes during the run (Merritt 1967, eq. 3-21; the
laminar orifice of the Hopsan library, `HydraulicLaminarOrifice`, whose `Kc` may be
connected to a signal):

```text
q = max(K, 0) (p_a - p_b)      (flow positive from a to b)
```

`K` is an expression of time and signals, e.g.
`K = "if(t >= 5[s], 5e-12[m^3/(s*Pa)], 1e-11[m^3/(s*Pa)])"`; a
negative value is taken as a closed restriction. With a constant `K` it is the
`laminar_restriction` with `R = 1 / K`. An MR element on a 1-junction between the
port 0-junctions."#,
    ports: &[
        port("a", Domain::Hydraulic, "inlet (flow positive from a to b)"),
        port("b", Domain::Hydraulic, "outlet"),
    ],
    params: &[pd(
        "K0",
        "m^3/(s Pa)",
        D::HYD_CONDUCTANCE,
        Some("0 m^3/(s*Pa)"),
        "conductance used when the input K is not given",
    )],
    inputs: &[sig(
        "K",
        "m^3/(s Pa)",
        "conductance, an expression of time and signals (default: K0)",
    )],
    outputs: &[
        sig("q", "m^3/s", "flow from a to b"),
        sig("K_eff", "m^3/(s Pa)", "the conductance in use, max(K, 0)"),
    ],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let k = if ex.has_input("K") {
        input_q(ex, "K")?
    } else {
        ex.p("K0")
    };
    ex.output("K_eff", &format!("max({k}, 0)"));
    for n in ["a", "b"] {
        ex.element(n, "0", &[("domain", "hydraulic".into())]);
        ex.port(n, n);
    }
    ex.element("J", "1", &[("domain", "hydraulic".into())]);
    let law = format!("{} * e", ex.q("K_eff"));
    ex.element("R", "MR", &[("flow", law)]);
    ex.bond("a", "J");
    ex.bond("J", "b");
    ex.bond("J", "R");
    let q = ex.q("R.f");
    ex.output("q", &q);
    Ok(())
}
