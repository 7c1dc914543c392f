//! Translational mechanics: mass with end stops, spring, damper, friction, hard stop,
//! backlash, force and velocity sources, lever.

use super::common;
use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion, PortDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const TR: &str = "translation";
const AB: &[PortDef] = &[
    port("a", Domain::Translation, "end a (velocity v_a)"),
    port("b", Domain::Translation, "end b (velocity v_b)"),
];

/// `mass`: a rigid body with optional end stops.
pub static MASS: ComponentDef = ComponentDef {
    type_name: "mass",
    category: "mechanical",
    summary: "mass M v' = sum of forces, with optional end stops at x_min, x_max",
    doc: r#"A rigid body in translation (Karnopp, Margolis and Rosenberg, *System Dynamics*,
5th ed., section 4.1): an I element `M` on the 1-junction of its ports `a` and `b` (both
are the body: same velocity), so `M v' = sum of the forces of the bonds`. The position is
`x = x0 + integral(v)`. End stops (the penalty contact of Karnopp et al. section 9.2): a
spring `k_stop` and a damper `c_stop` act beyond `x_min` and `x_max`:

```text
F_stop = k_stop (max(x - x_max, 0) + min(x - x_min, 0)) + c_stop v  (c_stop only beyond a stop)
```

Without stops (the defaults +-1e30 m) it is a plain mass. `M` must be positive."#,
    ports: &[
        port("a", Domain::Translation, "the body (velocity v)"),
        port(
            "b",
            Domain::Translation,
            "the body again (same velocity), for a second attachment",
        ),
    ],
    params: &[
        pd("M", "kg", D::MASS, None, "mass (> 0)"),
        pd("x0", "m", D::LENGTH, Some("0 m"), "initial position"),
        pd("v0", "m/s", D::VELOCITY, Some("0 m/s"), "initial velocity"),
        pd("x_min", "m", D::LENGTH, Some("-1e30 m"), "lower end stop"),
        pd("x_max", "m", D::LENGTH, Some("1e30 m"), "upper end stop"),
        pd(
            "k_stop",
            "N/m",
            D::STIFFNESS,
            Some("1e8 N/m"),
            "end-stop stiffness",
        ),
        pd(
            "c_stop",
            "N s/m",
            D::DAMPING,
            Some("1e4 N*s/m"),
            "end-stop damping",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("x", "m", "position"),
        sig("v", "m/s", "velocity"),
        sig(
            "F_stop",
            "N",
            "end-stop force on the body (opposing, positive beyond x_max)",
        ),
    ],
    uses_fluid: false,
    expand: |ex| common::inertia(ex, TR, "M"),
};

/// `spring`: linear spring between two ends.
pub static SPRING: ComponentDef = ComponentDef {
    type_name: "spring",
    category: "mechanical",
    summary: "linear spring F = k s, s = s0 + integral(v_a - v_b)",
    doc: "A linear spring between `a` and `b` (Karnopp et al., *System Dynamics*, section \
3.2, a C element `1/k` on the 0-junction of the relative velocity): the deflection is \
`s = s0 + integral(v_a - v_b)` (positive when `a` moves towards +x relative to `b`) and \
the force `F = k s` pushes `a` back (towards -x) and `b` forward.",
    ports: AB,
    params: &[
        pd("k", "N/m", D::STIFFNESS, None, "stiffness (> 0)"),
        pd("s0", "m", D::LENGTH, Some("0 m"), "initial deflection"),
    ],
    inputs: &[],
    outputs: &[sig("s", "m", "deflection"), sig("F", "N", "spring force")],
    uses_fluid: false,
    expand: |ex| common::spring(ex, TR),
};

/// `damper`: linear viscous damper.
pub static DAMPER: ComponentDef = ComponentDef {
    type_name: "damper",
    category: "mechanical",
    summary: "linear damper F = b (v_a - v_b)",
    doc: "A linear viscous damper between `a` and `b` (Karnopp et al., section 3.1, an R \
element on the 0-junction of the relative velocity): `F = b (v_a - v_b)`, opposing the \
relative motion.",
    ports: AB,
    params: &[pd(
        "b",
        "N s/m",
        D::DAMPING,
        None,
        "damping coefficient (>= 0)",
    )],
    inputs: &[],
    outputs: &[
        sig("F", "N", "damper force"),
        sig("v_rel", "m/s", "relative velocity v_a - v_b"),
    ],
    uses_fluid: false,
    expand: |ex| common::damper(ex, TR),
};

const FRICTION_DOC: &str = r#"Friction between `a` and `b` as a function of the relative
velocity `v = v_a - v_b`: Coulomb, Stribeck and viscous terms (Armstrong-Helouvry, Dupont
and Canudas de Wit, "A survey of models, analysis tools and compensation methods for the
control of machines with friction", Automatica 30(7), 1994, eq. 2), with the sign function
regularised by `tanh` so that the law is smooth and does not chatter:

```text
F = (F_c + (F_s - F_c) exp(-(v / v_s)^2)) tanh(v / v_reg) + b v
```

**The error of the regularisation.** There is no true sticking: under an applied force
`F_a < F_s` the contact creeps at `v = v_reg atanh(F_a / F_s)` instead of 0 (about
`0.55 v_reg` at half the breakaway force), and the friction force reaches its Coulomb
level only once `|v| >> v_reg` (`tanh(3) = 0.995`). Choose `v_reg` well below the
velocities of interest (default 1 mm/s or 1 mrad/s); a smaller one makes the system
stiffer (use the `bdf` solver). For exact sticking use Karnopp's stick-slip model
instead (not in this component)."#;

/// `friction`: Coulomb + Stribeck + viscous friction, regularised.
pub static FRICTION: ComponentDef = ComponentDef {
    type_name: "friction",
    category: "mechanical",
    summary: "Coulomb-Stribeck-viscous friction, regularised with tanh (no chatter)",
    doc: FRICTION_DOC,
    ports: AB,
    params: &[
        pd(
            "F_c",
            "N",
            D::FORCE,
            Some("0 N"),
            "Coulomb (kinetic) friction force (>= 0)",
        ),
        pd(
            "F_s",
            "N",
            D::FORCE,
            Some("F_c"),
            "static (breakaway) friction force (>= 0)",
        ),
        pd(
            "v_s",
            "m/s",
            D::VELOCITY,
            Some("0.01 m/s"),
            "Stribeck velocity (> 0)",
        ),
        pd(
            "b",
            "N s/m",
            D::DAMPING,
            Some("0 N*s/m"),
            "viscous coefficient (>= 0)",
        ),
        pd(
            "v_reg",
            "m/s",
            D::VELOCITY,
            Some("1 mm/s"),
            "regularisation velocity of tanh (> 0)",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("F", "N", "friction force (opposing v_rel)"),
        sig("v_rel", "m/s", "relative velocity v_a - v_b"),
    ],
    uses_fluid: false,
    expand: |ex| common::friction(ex, TR),
};

/// `hard_stop`: penalty contact on a node.
pub static HARD_STOP: ComponentDef = ComponentDef {
    type_name: "hard_stop",
    category: "mechanical",
    summary: "hard stop: penalty spring-damper beyond x_min or x_max on the position of a node",
    doc: "A hard stop on the node `a` (Karnopp et al., section 9.2, a penalty contact): the \
position `x = x0 + integral(v_a)` is tracked, and beyond `x_max` (or below `x_min`) a \
spring `k_stop` and a damper `c_stop` push back: \
`F = k_stop (max(x - x_max, 0) + min(x - x_min, 0)) + c_stop v` (damping only in contact). \
The penetration at rest under a force `F` is `F / k_stop`.",
    ports: &[port("a", Domain::Translation, "the guarded node")],
    params: &[
        pd(
            "x0",
            "m",
            D::LENGTH,
            Some("0 m"),
            "initial position of the node",
        ),
        pd("x_min", "m", D::LENGTH, Some("-1e30 m"), "lower stop"),
        pd("x_max", "m", D::LENGTH, None, "upper stop"),
        pd(
            "k_stop",
            "N/m",
            D::STIFFNESS,
            Some("1e8 N/m"),
            "contact stiffness (>= 0)",
        ),
        pd(
            "c_stop",
            "N s/m",
            D::DAMPING,
            Some("1e4 N*s/m"),
            "contact damping (>= 0)",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("x", "m", "position of the node"),
        sig("F", "N", "contact force"),
    ],
    uses_fluid: false,
    expand: |ex| common::hard_stop(ex, TR),
};

/// `backlash`: dead-zone contact between two ends.
pub static BACKLASH: ComponentDef = ComponentDef {
    type_name: "backlash",
    category: "mechanical",
    summary: "backlash: free play of width gap, then a stiff spring-damper contact",
    doc: "Backlash (free play) between `a` and `b` (Nordin and Gutman, \"Controlling \
mechanical systems with backlash - a survey\", Automatica 38, 2002, the dead-zone model): \
with the relative displacement `s = s0 + integral(v_a - v_b)`, the force is zero inside \
the play `|s| <= gap / 2` and a contact spring-damper beyond: \
`F = k (s - clamp(s, -gap/2, gap/2)) + c (v_a - v_b)` (damping only in contact).",
    ports: AB,
    params: &[
        pd("gap", "m", D::LENGTH, None, "total free play (>= 0)"),
        pd(
            "k",
            "N/m",
            D::STIFFNESS,
            Some("1e8 N/m"),
            "contact stiffness (> 0)",
        ),
        pd(
            "c",
            "N s/m",
            D::DAMPING,
            Some("1e3 N*s/m"),
            "contact damping (>= 0)",
        ),
        pd(
            "s0",
            "m",
            D::LENGTH,
            Some("0 m"),
            "initial relative displacement",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("s", "m", "relative displacement"),
        sig("F", "N", "transmitted force"),
    ],
    uses_fluid: false,
    expand: |ex| common::backlash(ex, TR),
};

/// `force_source`: a prescribed force.
pub static FORCE_SOURCE: ComponentDef = ComponentDef {
    type_name: "force_source",
    category: "mechanical",
    summary: "force source: pushes its node with the force F (a signal)",
    doc: "An effort source (MSe) on the node `a`: it pushes the node towards +x with the \
force `F` (any expression of time and signals).",
    ports: &[port("a", Domain::Translation, "the driven node")],
    params: &[],
    inputs: &[sig("F", "N", "force (required)")],
    outputs: &[sig("v", "m/s", "velocity of the node")],
    uses_fluid: false,
    expand: |ex| common::effort_source(ex, TR, "F"),
};

/// `velocity_source`: a prescribed velocity.
pub static VELOCITY_SOURCE: ComponentDef = ComponentDef {
    type_name: "velocity_source",
    category: "mechanical",
    summary: "velocity source: imposes the velocity v (a signal) on its node",
    doc: "A flow source (MSf) on the node `a`: the node moves with the velocity `v`. The \
force the source needs is the output `F`. (An inertia on the same node is then in \
derivative causality, which powerbond handles.)",
    ports: &[port("a", Domain::Translation, "the driven node")],
    params: &[],
    inputs: &[sig("v", "m/s", "velocity (required)")],
    outputs: &[sig("F", "N", "force delivered by the source")],
    uses_fluid: false,
    expand: |ex| common::flow_source(ex, TR, "v"),
};

/// `lever`: a massless lever.
pub static LEVER: ComponentDef = ComponentDef {
    type_name: "lever",
    category: "mechanical",
    summary: "massless lever: v_b = (L_b / L_a) v_a, F_a = (L_b / L_a) F_b",
    doc: "A massless rigid lever with arms `L_a` and `L_b` about a fixed pivot (Karnopp \
et al., section 3.4, a TF): `v_b = (L_b / L_a) v_a` and `F_a = (L_b / L_a) F_b`, so the \
power in at `a` leaves at `b`. A negative `L_b` models the other side of the pivot \
(motion reversed).",
    ports: AB,
    params: &[
        pd("L_a", "m", D::LENGTH, None, "arm of end a (> 0)"),
        pd(
            "L_b",
            "m",
            D::LENGTH,
            None,
            "arm of end b (non-zero; negative: other side)",
        ),
    ],
    inputs: &[],
    outputs: &[],
    uses_fluid: false,
    expand: expand_lever,
};

fn expand_lever(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["L_a"], &[])?;
    let r = format!("{} / {}", ex.p("L_b"), ex.p("L_a"));
    common::transformer(ex, TR, TR, &r)
}
