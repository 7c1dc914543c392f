//! Electromechanical components: permanent-magnet DC motor and an average-model PWM
//! amplifier.

use super::circuit::{two_terminal, PN};
use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const KT: D = D::new(2, 1, -2, -1, 0, 0, 0);

/// `dc_motor`: armature circuit, gyrator, rotor.
pub static DC_MOTOR: ComponentDef = ComponentDef {
    type_name: "dc_motor",
    category: "electrical",
    summary: "permanent-magnet DC motor: L di/dt = v - R i - k_t w, J w' = k_t i - b w - T_load",
    doc: r#"A permanent-magnet DC motor (Karnopp, Margolis and Rosenberg, *System Dynamics*,
section 8.2, the GY model): the armature (R, L) on the 1-junction of the current between
the terminals `p` and `n`, a gyrator of constant `k_t` (torque per ampere = back-emf per
rad/s, in SI they are equal) and the rotor (J, b) on the 1-junction of the shaft `shaft`:

```text
L di/dt = (v_p - v_n) - R i - k_t w
J dw/dt = k_t i - b w - T_load       (T_load: torque of the bonds at `shaft`)
```

At a constant voltage `V` and no load the speed settles at
`w = k_t V / (R b + k_t^2)` with the current `i = b V / (R b + k_t^2)`."#,
    ports: &[
        PN[0],
        PN[1],
        port(
            "shaft",
            Domain::Rotation,
            "motor shaft (angular velocity w)",
        ),
    ],
    params: &[
        pd(
            "R",
            "Ohm",
            D::RESISTANCE,
            Some("1 Ohm"),
            "armature resistance (> 0)",
        ),
        pd(
            "L",
            "H",
            D::INDUCTANCE,
            Some("1 mH"),
            "armature inductance (> 0)",
        ),
        pd(
            "k_t",
            "N m/A",
            KT,
            Some("0.05 N*m/A"),
            "torque constant = back-emf constant (V s/rad) (> 0)",
        ),
        pd(
            "J",
            "kg m^2",
            D::INERTIA,
            Some("1e-4 kg*m^2"),
            "rotor inertia (> 0)",
        ),
        pd(
            "b",
            "N m s/rad",
            D::ROT_DAMPING,
            Some("1e-5 N*m*s/rad"),
            "viscous bearing friction (>= 0)",
        ),
        pd("i0", "A", D::CURRENT, Some("0 A"), "initial current"),
        pd(
            "w0",
            "rad/s",
            D::ANGULAR_VELOCITY,
            Some("0 rad/s"),
            "initial speed",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("i", "A", "armature current"),
        sig("w", "rad/s", "shaft speed"),
        sig("T", "N m", "electromagnetic torque k_t i"),
        sig("phi", "rad", "shaft angle"),
    ],
    uses_fluid: false,
    expand: expand_motor,
};

fn expand_motor(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["R", "L", "k_t", "J"], &["b"])?;
    two_terminal(ex);
    ex.element("Ra", "R", &[("R", ex.p("R"))]);
    ex.element("La", "I", &[("I", ex.p("L")), ("f0", ex.p("i0"))]);
    ex.bond("J", "Ra");
    ex.bond("J", "La");
    ex.element(
        "G",
        "GY",
        &[
            ("ratio", ex.p("k_t")),
            ("domain1", "electrical".into()),
            ("domain2", "rotation".into()),
        ],
    );
    ex.bond("J", "G.p1");
    ex.element("S", "1", &[("domain", "rotation".into())]);
    ex.bond("G.p2", "S");
    ex.element("Jr", "I", &[("I", ex.p("J")), ("f0", ex.p("w0"))]);
    ex.element("Br", "R", &[("R", ex.p("b"))]);
    ex.bond("S", "Jr");
    ex.bond("S", "Br");
    ex.port("shaft", "S");
    let (i, w) = (ex.q("La.f"), ex.q("Jr.f"));
    ex.output("i", &i);
    ex.output("w", &w);
    let t = format!("{} * {i}", ex.p("k_t"));
    ex.output("T", &t);
    ex.block("phi", "integrator", &[("input", w), ("x0", "0".into())]);
    Ok(())
}

/// `pwm_amplifier`: averaged PWM H-bridge.
pub static PWM_AMPLIFIER: ComponentDef = ComponentDef {
    type_name: "pwm_amplifier",
    category: "electrical",
    summary: "average-model PWM H-bridge: v_p - v_n = clamp(u, -1, 1) V_s - R_on i",
    doc: r#"An H-bridge driven by pulse-width modulation, averaged over the switching period
(the state-space averaging of Middlebrook and Cuk, 1976; Mohan, Undeland and Robbins,
*Power Electronics*, section 7.5): the output voltage is the duty cycle times the supply,
behind the on-resistance of the two conducting switches:

```text
d = clamp(u, -1, 1)            (duty cycle; negative: reversed bridge)
v_p - v_n = d V_s - R_on i     (i out of p)
```

The ripple at the switching frequency is not represented (valid when the load's
electrical time constant L/R is much longer than the PWM period). The supply current is
`d i` (lossless switches apart from R_on)."#,
    ports: PN,
    params: &[
        pd("V_s", "V", D::VOLTAGE, Some("24 V"), "supply voltage (> 0)"),
        pd(
            "R_on",
            "Ohm",
            D::RESISTANCE,
            Some("0.1 Ohm"),
            "on-resistance of the bridge (two switches) (>= 0)",
        ),
    ],
    inputs: &[sig("u", "1", "command -1..1 (required)")],
    outputs: &[
        sig("d", "1", "duty cycle"),
        sig("i", "A", "output current (out of p)"),
        sig("i_supply", "A", "current drawn from the supply"),
    ],
    uses_fluid: false,
    expand: expand_pwm,
};

fn expand_pwm(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["V_s"], &["R_on"])?;
    let u = ex.input("u")?;
    ex.output("d", &format!("clamp({u}, -1, 1)"));
    let v = format!("{} * {}", ex.q("d"), ex.p("V_s"));
    ex.element("p", "0", &[("domain", "electrical".into())]);
    ex.element("n", "0", &[("domain", "electrical".into())]);
    ex.element("J", "1", &[("domain", "electrical".into())]);
    ex.element("S", "MSe", &[("effort", v)]);
    ex.element("Ron", "R", &[("R", ex.p("R_on"))]);
    ex.bond("n", "J");
    ex.bond("S", "J");
    ex.bond("J", "Ron");
    ex.bond("J", "p");
    ex.port("p", "p");
    ex.port("n", "n");
    let i = ex.q("S.f");
    ex.output("i", &i);
    let is = format!("{} * {i}", ex.q("d"));
    ex.output("i_supply", &is);
    Ok(())
}
