//! Pumps and motors with a shaft port: fixed and variable displacement,
//! pressure-compensated pump, with volumetric (leakage) and mechanical (friction) losses.

use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion, ParamDef, PortDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

pub(super) const DISP: D = D::VOLUME; // m^3/rad (rad is dimensionless)

pub(super) const PORTS: &[PortDef] = &[
    port("in", Domain::Hydraulic, "suction (low-pressure) port"),
    port("out", Domain::Hydraulic, "delivery (high-pressure) port"),
    port(
        "shaft",
        Domain::Rotation,
        "drive shaft (angular velocity w)",
    ),
];

pub(super) const LOSSES: [ParamDef; 4] = [
    pd(
        "C_leak",
        "m^3/(s Pa)",
        D::HYD_CONDUCTANCE,
        Some("1e-12 m^3/(s*Pa)"),
        "internal leakage conductance out -> in (>= 0)",
    ),
    pd(
        "b",
        "N m s/rad",
        D::ROT_DAMPING,
        Some("0 N*m*s/rad"),
        "viscous friction on the shaft (>= 0)",
    ),
    pd(
        "T_c",
        "N m",
        D::TORQUE,
        Some("0 N*m"),
        "Coulomb friction torque on the shaft (>= 0)",
    ),
    pd(
        "w_reg",
        "rad/s",
        D::ANGULAR_VELOCITY,
        Some("0.1 rad/s"),
        "regularisation speed of the Coulomb term (> 0)",
    ),
];

pub(super) const OUTS: &[crate::components::SignalDef] = &[
    sig(
        "q",
        "m^3/s",
        "delivered flow out of `out` (ideal flow minus leakage)",
    ),
    sig("q_i", "m^3/s", "ideal flow eps D w"),
    sig("w", "rad/s", "shaft speed"),
    sig("T", "N m", "torque on the shaft (ideal plus friction)"),
    sig("eps", "1", "displacement fraction"),
];

/// The machine graph: shaft 1-junction `S` -> MTF (ratio `disp`) -> 1-junction `H`
/// between `in` and `out` (ideal flow `disp w`, torque `disp (p_out - p_in)`), leakage
/// R between `out` and `in`, friction R on the shaft.
pub(super) fn machine(ex: &mut Expansion<'_>, disp: &str) -> Result<(), ModelError> {
    check_signs(ex, &["w_reg"], &["C_leak", "b", "T_c"])?;
    for n in ["in", "out"] {
        ex.element(n, "0", &[("domain", "hydraulic".into())]);
        ex.port(n, n);
    }
    ex.element("S", "1", &[("domain", "rotation".into())]);
    ex.port("shaft", "S");
    ex.element("H", "1", &[("domain", "hydraulic".into())]);
    ex.element(
        "X",
        "MTF",
        &[
            ("ratio", disp.to_string()),
            ("domain1", "rotation".into()),
            ("domain2", "hydraulic".into()),
        ],
    );
    ex.bond("S", "X.p1");
    ex.bond("X.p2", "H");
    ex.bond("in", "H");
    ex.bond("H", "out");
    ex.element("JL", "1", &[("domain", "hydraulic".into())]);
    ex.element("RL", "R", &[("flow", format!("{} * e", ex.p("C_leak")))]);
    ex.bond("out", "JL");
    ex.bond("JL", "in");
    ex.bond("JL", "RL");
    let fr = format!(
        "{} * f + {} * tanh(f / {})",
        ex.p("b"),
        ex.p("T_c"),
        ex.p("w_reg")
    );
    ex.element("Rf", "R", &[("effort", fr)]);
    ex.bond("S", "Rf");
    let w = ex.q("S.f");
    ex.output("w", &w);
    let qi = ex.q("H.f");
    ex.output("q_i", &qi);
    let q = format!("{qi} - {}", ex.q("RL.f"));
    ex.output("q", &q);
    let t = format!("{} + {}", ex.q("X.e1"), ex.q("Rf.e"));
    ex.output("T", &t);
    Ok(())
}

/// `pump`: fixed displacement.
pub static PUMP: ComponentDef = ComponentDef {
    type_name: "pump",
    category: "hydraulic",
    summary: "fixed-displacement pump with leakage and friction: q = D w - C_leak dp",
    doc: "A fixed-displacement pump (Merritt 1967, section 6.2; Manring 2005, chapter 7), \
driven through its `shaft`: the ideal flow `q_i = D w` from `in` to `out` and the ideal \
torque `T_i = D (p_out - p_in)` (an MTF between the shaft and the flow path), so \
`q = D w - C_leak (p_out - p_in)` and `T = D (p_out - p_in) + b w + T_c tanh(w / w_reg)`. \
Drive the shaft with a `speed_source` (an electric motor) or a `dc_motor`. Displacement \
per radian: `D = V_rev / (2 pi)`.",
    ports: PORTS,
    params: &[
        pd(
            "D",
            "m^3/rad",
            DISP,
            None,
            "displacement per radian (V per revolution / 2 pi) (> 0)",
        ),
        LOSSES[0],
        LOSSES[1],
        LOSSES[2],
        LOSSES[3],
    ],
    inputs: &[],
    outputs: OUTS,
    uses_fluid: false,
    expand: expand_pump,
};

fn expand_pump(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["D"], &[])?;
    ex.output("eps", "1");
    let d = ex.p("D");
    machine(ex, &d)
}

/// `variable_pump`.
pub static VARIABLE_PUMP: ComponentDef = ComponentDef {
    type_name: "variable_pump",
    category: "hydraulic",
    summary: "variable-displacement pump: q = eps D_max w - C_leak dp, eps a signal (-1..1)",
    doc: "A variable-displacement pump (swash plate; Manring 2005, chapter 7): as `pump` \
with the displacement `eps D_max`, `eps = clamp(eps_in, -1, 1)` the displacement \
fraction (a signal; negative: over-centre, flow reversed). The ideal torque is \
`eps D_max (p_out - p_in)`.",
    ports: PORTS,
    params: &[
        pd(
            "D_max",
            "m^3/rad",
            DISP,
            None,
            "largest displacement per radian (> 0)",
        ),
        LOSSES[0],
        LOSSES[1],
        LOSSES[2],
        LOSSES[3],
    ],
    inputs: &[sig("eps", "1", "displacement fraction -1..1 (required)")],
    outputs: OUTS,
    uses_fluid: false,
    expand: expand_var_pump,
};

fn expand_var_pump(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["D_max"], &[])?;
    let e = ex.input("eps")?;
    ex.output("eps", &format!("clamp({e}, -1, 1)"));
    let d = format!("{} * {}", ex.q("eps"), ex.p("D_max"));
    machine(ex, &d)
}

/// `pc_pump`: pressure-compensated pump.
pub static PC_PUMP: ComponentDef = ComponentDef {
    type_name: "pc_pump",
    category: "hydraulic",
    summary:
        "pressure-compensated variable pump: full displacement below p_c, destroking over dp_band",
    doc: r#"A pressure-compensated variable-displacement pump (Manring 2005, section 7.6;
Merritt 1967, section 6.5): the compensator spool sets the displacement fraction from
the delivery pressure, with the swash-plate dynamics as a first-order lag:

```text
eps_ss = clamp((p_c + dp_band - p_out) / dp_band, 0, 1)
tau eps' = eps_ss - eps,  eps(0) = eps0
q = eps D_max w - C_leak (p_out - p_in)
```

Full displacement up to `p_c`, zero (dead-head) at `p_c + dp_band`: the pump holds its
delivery pressure within the band whatever the flow demand."#,
    ports: PORTS,
    params: &[
        pd(
            "D_max",
            "m^3/rad",
            DISP,
            None,
            "largest displacement per radian (> 0)",
        ),
        pd(
            "p_c",
            "Pa",
            D::PRESSURE,
            None,
            "compensator setting (destroking begins)",
        ),
        pd(
            "dp_band",
            "Pa",
            D::PRESSURE,
            Some("10 bar"),
            "pressure band of full destroking (> 0)",
        ),
        pd(
            "tau",
            "s",
            D::TIME,
            Some("20 ms"),
            "swash-plate time constant (> 0)",
        ),
        pd(
            "eps0",
            "1",
            D::NONE,
            Some("1"),
            "initial displacement fraction",
        ),
        LOSSES[0],
        LOSSES[1],
        LOSSES[2],
        LOSSES[3],
    ],
    inputs: &[],
    outputs: OUTS,
    uses_fluid: false,
    expand: expand_pc_pump,
};

fn expand_pc_pump(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["D_max", "dp_band", "tau"], &[])?;
    let ss = format!(
        "clamp(({} + {} - {}) / {}, 0, 1)",
        ex.p("p_c"),
        ex.p("dp_band"),
        ex.q("out.e"),
        ex.p("dp_band")
    );
    ex.block(
        "eps",
        "first_order",
        &[("input", ss), ("tau", ex.p("tau")), ("x0", ex.p("eps0"))],
    );
    let d = format!("{} * {}", ex.q("eps"), ex.p("D_max"));
    machine(ex, &d)
}

/// `hydraulic_motor`.
pub static HYDRAULIC_MOTOR: ComponentDef = ComponentDef {
    type_name: "hydraulic_motor",
    category: "hydraulic",
    summary:
        "fixed-displacement hydraulic motor with leakage and friction: w = (q - C_leak dp) / D",
    doc: "A fixed-displacement hydraulic motor (Merritt 1967, section 6.3; Manring 2005, \
chapter 8): flow from `in` (high pressure) to `out` turns the shaft, `D w` of it is \
swallowed ideally and `C_leak (p_in - p_out)` leaks past; the shaft torque is \
`D (p_in - p_out) - b w - T_c tanh(w / w_reg)`. It is the graph of `pump` with the power \
flowing the other way: the flow `q_i = D w` from `in` to `out` turns the shaft forward \
(w > 0), and the output `T` keeps the pump's sign (the torque the shaft takes in): \
`T = -D (p_in - p_out) + b w + T_c tanh(w / w_reg)`, negative while motoring.",
    ports: &[
        port(
            "in",
            Domain::Hydraulic,
            "inlet (high pressure when motoring)",
        ),
        port("out", Domain::Hydraulic, "outlet (return)"),
        port(
            "shaft",
            Domain::Rotation,
            "output shaft (angular velocity w)",
        ),
    ],
    params: &[
        pd("D", "m^3/rad", DISP, None, "displacement per radian (> 0)"),
        LOSSES[0],
        LOSSES[1],
        LOSSES[2],
        LOSSES[3],
    ],
    inputs: &[],
    outputs: OUTS,
    uses_fluid: false,
    expand: expand_motor,
};

fn expand_motor(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["D"], &[])?;
    ex.output("eps", "1");
    // The pump graph is also the motor: flow from in to out turns the shaft forward.
    let d = ex.p("D");
    machine(ex, &d)
}
