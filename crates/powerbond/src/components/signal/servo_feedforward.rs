//! `servo_feedforward`: the model-based feedforward of a valve-controlled cylinder (flow
//! inversion through the valve's square-root law, hydraulic stiffness, spool and coil
//! inverse), the law of [`crate::control::feedforward`].

use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::spec::ModelError;
use crate::units::Dimension;

const D: Dimension = Dimension::NONE;

const fn p(
    name: &'static str,
    unit: &'static str,
    dim: Dimension,
    default: Option<&'static str>,
    description: &'static str,
) -> ParamDef {
    ParamDef {
        name,
        unit,
        dim,
        default,
        description,
    }
}

const fn s(name: &'static str, unit: &'static str, description: &'static str) -> SignalDef {
    SignalDef {
        name,
        unit,
        description,
    }
}

/// `servo_feedforward`: the valve command that makes a valve-controlled cylinder follow a
/// reference, from the reference's derivatives and the measured chamber pressures.
pub static SERVO_FEEDFORWARD: ComponentDef = ComponentDef {
    type_name: "servo_feedforward",
    category: "signal",
    summary: "model-based feedforward of a valve-controlled cylinder (flow inversion, hydraulic stiffness, spool/coil inverse)",
    doc: r#"The inverse of the servovalve and cylinder (docs/control.md): the normalised valve
command `u` that passes the flows the reference needs, given the reference velocity `v`
and its derivatives, the measured position `x` and chamber pressures `p_A`, `p_B`.

```text
V_A = V_A0 + A_A x,  V_B = V_B0 + A_B (stroke - x)
k_h = beta (A_A^2 / V_A + A_B^2 / V_B)                hydraulic stiffness
v_q = v + k_stiff (M j + b a) / k_h                   velocity the valve must feed
w   = v_q + k_dyn (c1 v_q' + c2 v_q'' + c3 v_q''')    spool and coil inverse
      c1 = 2 zeta_V / omega_V + tau_c,  c2 = 1 / omega_V^2 + 2 zeta_V tau_c / omega_V,
      c3 = tau_c / omega_V^2   (v_q' = a + k_stiff (M d4 + b j) / k_h, ...)
den = K_PL sqrt(max(P_S - p_A, dp_min)/dP_N) + K_RL sqrt(max(p_B - P_T, dp_min)/dP_N)   (w >= 0)
      K_RL sqrt(max(p_A - P_T, dp_min)/dP_N) + K_PL sqrt(max(P_S - p_B, dp_min)/dP_N)   (w < 0)
u_raw = (A_A + A_B) w / (Q_N den),   u = clamp(u_raw, -u_max, u_max)
```

with `K_PL = sqrt(1 + rho_V^2)`, `K_RL = K_PL / rho_V` (the valve's land coefficients over
`Q_N / sqrt(dP_N)`). The last two lines are the servovalve's square-root law with the
flows `A_A w` into chamber A and `A_B w` out of chamber B, added and solved for the spool
position: the standard flow inversion of a valve-controlled cylinder, with the measured
pressures. The floor `dp_min` keeps the command finite when a land's drop vanishes, and
the clamp is the valve's travel (saturation). `v_q - v` is the compression flow of the
oil that accelerates the load through the hydraulic spring (acceleration feedforward
through the load mass and the hydraulic stiffness); `w` inverts the torque motor
(`tau_c = L_c / R_c`) and the spool (`omega_V`, `zeta_V`) to third order. The switches
`k_stiff` and `k_dyn` (1 on, 0 off) leave out either part.

Every parameter is to be given from the model (e.g. `A_A = "cyl.A_A"`, `Q_N = "valve.Q_N"`,
`beta = "fluid.beta"`), so the controller is derived from the same values as the plant.
The reference derivatives `j`, `d4`, `d5`, `d6` (m/s^3 ... m/s^6) default to 0 when not
given; a `reference_multisine` or an expression of a sine gives them exactly.

Outputs: `u`, `u_raw`, `v_q` (m/s), `w` (m/s), `k_h` (N/m)."#,
    ports: &[],
    params: &[
        p("A_A", "m^2", Dimension::AREA, None, "cap-side piston area"),
        p("A_B", "m^2", Dimension::AREA, None, "rod-side piston area"),
        p("V_A0", "m^3", Dimension::VOLUME, None, "dead volume of chamber A"),
        p("V_B0", "m^3", Dimension::VOLUME, None, "dead volume of chamber B"),
        p("stroke", "m", Dimension::LENGTH, None, "stroke"),
        p("M", "kg", Dimension::MASS, None, "moving mass (piston, rod and load)"),
        p("b", "N s/m", Dimension::DAMPING, Some("0 N*s/m"), "viscous friction"),
        p("beta", "Pa", Dimension::PRESSURE, None, "oil bulk modulus"),
        p("Q_N", "m^3/s", Dimension::VOLUME_FLOW, None, "rated valve flow at dP_N"),
        p("dP_N", "Pa", Dimension::PRESSURE, None, "rated total valve drop"),
        p("rho_V", "1", D, Some("1"), "valve ratio"),
        p("P_S", "Pa", Dimension::PRESSURE, None, "supply pressure"),
        p("P_T", "Pa", Dimension::PRESSURE, Some("0 Pa"), "tank pressure"),
        p("omega_V", "rad/s", Dimension::ANGULAR_VELOCITY, None, "spool natural frequency"),
        p("zeta_V", "1", D, None, "spool damping ratio"),
        p("tau_c", "s", Dimension::TIME, Some("0 s"), "coil time constant L_c / R_c"),
        p("dp_min", "Pa", Dimension::PRESSURE, Some("0.5 MPa"), "floor of each land's pressure drop"),
        p("u_max", "1", D, Some("1"), "command limit"),
        p("k_stiff", "1", D, Some("1"), "1: hydraulic-stiffness (acceleration) term on; 0: off"),
        p("k_dyn", "1", D, Some("1"), "1: spool and coil inverse on; 0: off"),
    ],
    inputs: &[
        s("v", "m/s", "reference velocity (required)"),
        s("a", "m/s^2", "reference acceleration (required)"),
        s("j", "m/s^3", "reference jerk (optional, 0)"),
        s("d4", "m/s^4", "4th derivative of the reference (optional, 0)"),
        s("d5", "m/s^5", "5th derivative of the reference (optional, 0)"),
        s("d6", "m/s^6", "6th derivative of the reference (optional, 0)"),
        s("x", "m", "measured piston position (required)"),
        s("p_A", "Pa", "measured pressure of chamber A (required)"),
        s("p_B", "Pa", "measured pressure of chamber B (required)"),
    ],
    outputs: &[
        s("u", "1", "clamped valve command"),
        s("u_raw", "1", "valve command before the clamp"),
        s("v_q", "m/s", "velocity the valve must feed"),
        s("w", "m/s", "v_q with the spool and coil lead"),
        s("k_h", "N/m", "hydraulic stiffness at x"),
    ],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let v = ex.input("v")?;
    let a = ex.input("a")?;
    let opt = |ex: &Expansion<'_>, n: &str, unit: &str| -> Result<String, ModelError> {
        if ex.has_input(n) {
            ex.input(n)
        } else {
            Ok(format!("(0[{unit}])"))
        }
    };
    let j = opt(ex, "j", "m/s^3")?;
    let d4 = opt(ex, "d4", "m/s^4")?;
    let d5 = opt(ex, "d5", "m/s^5")?;
    let d6 = opt(ex, "d6", "m/s^6")?;
    let x = ex.input("x")?;
    let pa = ex.input("p_A")?;
    let pb = ex.input("p_B")?;
    let inst = ex.name.clone();
    let q = |n: &str| format!("{inst}.{n}");
    let (aa, ab) = (q("A_A"), q("A_B"));
    let kh = format!(
        "{beta} * ({aa}^2 / ({va0} + {aa} * {x}) + {ab}^2 / ({vb0} + {ab} * ({st} - {x})))",
        beta = q("beta"),
        va0 = q("V_A0"),
        vb0 = q("V_B0"),
        st = q("stroke")
    );
    ex.output("k_h", &kh);
    let k = ex.q("k_h");
    let (m, b, ks) = (q("M"), q("b"), q("k_stiff"));
    let der =
        |x0: &str, x1: &str, x2: &str| format!("({x0} + {ks} * ({m} * {x2} + {b} * {x1}) / {k})");
    let vq0 = der(&v, &a, &j);
    let vq1 = der(&a, &j, &d4);
    let vq2 = der(&j, &d4, &d5);
    let vq3 = der(&d4, &d5, &d6);
    ex.output("v_q", &vq0);
    let (om, ze, tc) = (q("omega_V"), q("zeta_V"), q("tau_c"));
    ex.derived("c1", &format!("2 * {ze} / {om} + {tc}"));
    ex.derived("c2", &format!("1 / {om}^2 + 2 * {ze} * {tc} / {om}"));
    ex.derived("c3", &format!("{tc} / {om}^2"));
    let w = format!(
        "{vq0} + {kd} * ({c1} * {vq1} + {c2} * {vq2} + {c3} * {vq3})",
        kd = q("k_dyn"),
        c1 = ex.q("c1"),
        c2 = ex.q("c2"),
        c3 = ex.q("c3")
    );
    ex.output("w", &w);
    let rho = q("rho_V");
    ex.derived("K_PL", &format!("sqrt(1 + {rho}^2)"));
    ex.derived("K_RL", &format!("sqrt(1 + {rho}^2) / {rho}"));
    let (kpl, krl, dpn, dpm) = (ex.q("K_PL"), ex.q("K_RL"), q("dP_N"), q("dp_min"));
    let sq = |d: String| format!("sqrt(max({d}, {dpm}) / {dpn})");
    let (ps, pt) = (q("P_S"), q("P_T"));
    let den_pos = format!(
        "({kpl} * {} + {krl} * {})",
        sq(format!("{ps} - {pa}")),
        sq(format!("{pb} - {pt}"))
    );
    let den_neg = format!(
        "({krl} * {} + {kpl} * {})",
        sq(format!("{pa} - {pt}")),
        sq(format!("{ps} - {pb}"))
    );
    let wq = ex.q("w");
    let u_raw = format!(
        "({aa} + {ab}) * {wq} / ({qn} * if({wq} >= 0[m/s], {den_pos}, {den_neg}))",
        qn = q("Q_N")
    );
    ex.output("u_raw", &u_raw);
    let umax = q("u_max");
    ex.output("u", &format!("clamp({}, -{umax}, {umax})", ex.q("u_raw")));
    Ok(())
}
