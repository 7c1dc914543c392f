//! Rotational mechanics: inertia, torsion spring, damper, friction, torque and speed
//! sources, gear, rack and pinion.

use super::common;
use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion, PortDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const RO: &str = "rotation";
const AB: &[PortDef] = &[
    port("a", Domain::Rotation, "shaft end a (angular velocity w_a)"),
    port("b", Domain::Rotation, "shaft end b (angular velocity w_b)"),
];

/// `inertia`: a rotor.
pub static INERTIA: ComponentDef = ComponentDef {
    type_name: "inertia",
    category: "mechanical",
    summary: "rotational inertia J w' = sum of torques, with optional end stops on the angle",
    doc: "A rigid rotor (Karnopp et al., *System Dynamics*, section 4.1): an I element `J` \
on the 1-junction of its ports `a` and `b` (both are the rotor), `J w' = sum of the \
torques`; the angle is `phi = phi0 + integral(w)`. Optional end stops (penalty contact, as \
the `mass`) beyond `x_min`, `x_max` (rad). `J` must be positive.",
    ports: &[
        port("a", Domain::Rotation, "the rotor (angular velocity w)"),
        port(
            "b",
            Domain::Rotation,
            "the rotor again, for a second attachment",
        ),
    ],
    params: &[
        pd("J", "kg m^2", D::INERTIA, None, "moment of inertia (> 0)"),
        pd("x0", "rad", D::ANGLE, Some("0 rad"), "initial angle"),
        pd(
            "v0",
            "rad/s",
            D::ANGULAR_VELOCITY,
            Some("0 rad/s"),
            "initial angular velocity",
        ),
        pd(
            "x_min",
            "rad",
            D::ANGLE,
            Some("-1e30 rad"),
            "lower end stop",
        ),
        pd("x_max", "rad", D::ANGLE, Some("1e30 rad"), "upper end stop"),
        pd(
            "k_stop",
            "N m/rad",
            D::ROT_STIFFNESS,
            Some("1e6 N*m/rad"),
            "end-stop stiffness",
        ),
        pd(
            "c_stop",
            "N m s/rad",
            D::ROT_DAMPING,
            Some("1e2 N*m*s/rad"),
            "end-stop damping",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("x", "rad", "angle"),
        sig("v", "rad/s", "angular velocity"),
        sig("F_stop", "N m", "end-stop torque"),
    ],
    uses_fluid: false,
    expand: |ex| common::inertia(ex, RO, "J"),
};

/// `torsion_spring`.
pub static TORSION_SPRING: ComponentDef = ComponentDef {
    type_name: "torsion_spring",
    category: "mechanical",
    summary: "linear torsion spring T = k phi, phi = s0 + integral(w_a - w_b)",
    doc: "A linear torsion spring (shaft compliance) between `a` and `b`: \
`phi = s0 + integral(w_a - w_b)`, `T = k phi` (Karnopp et al., section 3.2).",
    ports: AB,
    params: &[
        pd(
            "k",
            "N m/rad",
            D::ROT_STIFFNESS,
            None,
            "torsional stiffness (> 0)",
        ),
        pd("s0", "rad", D::ANGLE, Some("0 rad"), "initial twist"),
    ],
    inputs: &[],
    outputs: &[sig("s", "rad", "twist"), sig("F", "N m", "torque")],
    uses_fluid: false,
    expand: |ex| common::spring(ex, RO),
};

/// `rotational_damper`.
pub static ROTATIONAL_DAMPER: ComponentDef = ComponentDef {
    type_name: "rotational_damper",
    category: "mechanical",
    summary: "linear rotational damper T = b (w_a - w_b)",
    doc: "A linear viscous rotational damper (bearing loss) between `a` and `b`: \
`T = b (w_a - w_b)`. Connect `b` to a `speed_source` with `v = 0` for a damper to ground.",
    ports: AB,
    params: &[pd(
        "b",
        "N m s/rad",
        D::ROT_DAMPING,
        None,
        "damping coefficient (>= 0)",
    )],
    inputs: &[],
    outputs: &[
        sig("F", "N m", "torque"),
        sig("v_rel", "rad/s", "relative angular velocity"),
    ],
    uses_fluid: false,
    expand: |ex| common::damper(ex, RO),
};

/// `rotational_friction`.
pub static ROTATIONAL_FRICTION: ComponentDef = ComponentDef {
    type_name: "rotational_friction",
    category: "mechanical",
    summary: "Coulomb-Stribeck-viscous friction torque, regularised with tanh",
    doc: "The law of `friction` in rotation (torques in N m, velocities in rad/s): \
`T = (F_c + (F_s - F_c) exp(-(w / v_s)^2)) tanh(w / v_reg) + b w`, `w = w_a - w_b` \
(Armstrong-Helouvry et al. 1994). The regularisation error is as for `friction`: creep \
at `v_reg atanh(T_a / F_s)` instead of sticking.",
    ports: AB,
    params: &[
        pd(
            "F_c",
            "N m",
            D::TORQUE,
            Some("0 N*m"),
            "Coulomb friction torque (>= 0)",
        ),
        pd(
            "F_s",
            "N m",
            D::TORQUE,
            Some("F_c"),
            "breakaway torque (>= 0)",
        ),
        pd(
            "v_s",
            "rad/s",
            D::ANGULAR_VELOCITY,
            Some("0.01 rad/s"),
            "Stribeck velocity (> 0)",
        ),
        pd(
            "b",
            "N m s/rad",
            D::ROT_DAMPING,
            Some("0 N*m*s/rad"),
            "viscous coefficient (>= 0)",
        ),
        pd(
            "v_reg",
            "rad/s",
            D::ANGULAR_VELOCITY,
            Some("1e-3 rad/s"),
            "regularisation velocity (> 0)",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("F", "N m", "friction torque"),
        sig("v_rel", "rad/s", "relative angular velocity"),
    ],
    uses_fluid: false,
    expand: |ex| common::friction(ex, RO),
};

/// `torque_source`.
pub static TORQUE_SOURCE: ComponentDef = ComponentDef {
    type_name: "torque_source",
    category: "mechanical",
    summary: "torque source: drives its shaft with the torque T (a signal)",
    doc: "An effort source (MSe) on the shaft `a`: torque `T` (any expression).",
    ports: &[port("a", Domain::Rotation, "the driven shaft")],
    params: &[],
    inputs: &[sig("T", "N m", "torque (required)")],
    outputs: &[sig("v", "rad/s", "angular velocity of the shaft")],
    uses_fluid: false,
    expand: |ex| common::effort_source(ex, RO, "T"),
};

/// `speed_source`.
pub static SPEED_SOURCE: ComponentDef = ComponentDef {
    type_name: "speed_source",
    category: "mechanical",
    summary: "speed source: imposes the angular velocity w (a signal) on its shaft",
    doc: "A flow source (MSf) on the shaft `a`: angular velocity `w` (an electric motor \
at constant speed, a fixed housing with `w = 0`). The torque it delivers is `F`.",
    ports: &[port("a", Domain::Rotation, "the driven shaft")],
    params: &[],
    inputs: &[sig("w", "rad/s", "angular velocity (required)")],
    outputs: &[sig("F", "N m", "torque delivered by the source")],
    uses_fluid: false,
    expand: |ex| common::flow_source(ex, RO, "w"),
};

/// `gear`: an ideal gear pair.
pub static GEAR: ComponentDef = ComponentDef {
    type_name: "gear",
    category: "mechanical",
    summary: "ideal gear: w_b = w_a / n, T_b = n T_a (lossless)",
    doc: "An ideal (lossless, massless) gear pair of reduction ratio `n` (Karnopp et al., \
section 3.4, a TF): `w_b = w_a / n` and `T_a = T_b / n`. Put the inertias of the wheels \
in `inertia` components on either side; a negative `n` reverses the direction.",
    ports: AB,
    params: &[pd(
        "n",
        "1",
        D::NONE,
        None,
        "reduction ratio w_a / w_b (non-zero)",
    )],
    inputs: &[],
    outputs: &[],
    uses_fluid: false,
    expand: expand_gear,
};

fn expand_gear(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let r = format!("1 / {}", ex.p("n"));
    common::transformer(ex, RO, RO, &r)
}

/// `rack_pinion`.
pub static RACK_PINION: ComponentDef = ComponentDef {
    type_name: "rack_pinion",
    category: "mechanical",
    summary: "rack and pinion: v = r w, T = r F (lossless)",
    doc: "An ideal rack and pinion of pitch radius `r` (a TF between rotation and \
translation): the rack moves at `v = r w` and the pinion torque is `T = r F`.",
    ports: &[
        port("a", Domain::Rotation, "pinion shaft (angular velocity w)"),
        port("b", Domain::Translation, "rack (velocity v)"),
    ],
    params: &[pd("r", "m", D::LENGTH, None, "pitch radius (> 0)")],
    inputs: &[],
    outputs: &[],
    uses_fluid: false,
    expand: expand_rack,
};

fn expand_rack(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["r"], &[])?;
    let r = ex.p("r");
    common::transformer(ex, RO, "translation", &r)
}
