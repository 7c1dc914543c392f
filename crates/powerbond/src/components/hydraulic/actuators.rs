//! Hydraulic volume with the cylinder's cavitation law, double-rod (equal-area) and
//! single-acting spring-return cylinders.

use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

/// The capacitance law of a chamber of volume `v` with the cylinder's cavitation law
/// (the effective bulk modulus `beta (s / (s + p_knee))`, `s = max(e - p_vap, s_min)`).
fn cap(ex: &Expansion<'_>, v: &str) -> String {
    let s = format!("max(e - {}, {})", ex.fluid("p_vap"), ex.p("s_min"));
    format!(
        "{v} * ({s} + {}) / ({} * {s})",
        ex.p("p_knee"),
        ex.fluid("beta")
    )
}

/// `volume`.
pub static VOLUME: ComponentDef = ComponentDef {
    type_name: "volume",
    category: "hydraulic",
    summary: "hydraulic volume (node capacitance) dp/dt = beta_e(p) q / V, with the cylinder's cavitation law",
    doc: r#"A fixed volume of oil (a hydraulic node; Merritt 1967, eq. 2-8, the continuity
equation of a control volume), with the cylinder's law for the effective bulk modulus
near the vapour pressure (the `cylinder` component's cavitation law):

```text
dp/dt = q_in / capacitance(p),   capacitance = V (s + p_knee) / (beta s)
s = max(p - p_vap, s_min)
```

Above a few `p_knee` the bulk modulus is the fluid's `beta` (`dp/dt = beta q / V`); as
the pressure nears the vapour pressure released air and vapour soften the oil, and at
`p - p_vap <= s_min` the pressure deficit stands for a void. Any number of bonds may
join its port `a`; the flows into it sum to `q_in`."#,
    ports: &[port("a", Domain::Hydraulic, "the node (pressure p)")],
    params: &[
        pd("V", "m^3", D::VOLUME, None, "volume (> 0)"),
        pd("p0", "Pa", D::PRESSURE, Some("0 Pa"), "initial pressure (gauge)"),
        pd("p_knee", "Pa", D::PRESSURE, Some("1e5 Pa"), "pressure scale of the softening near p_vap (>= 0)"),
        pd("s_min", "Pa", D::PRESSURE, Some("max(1e-3 * p_knee, 1e-3[Pa])"), "floor of p - p_vap (> 0)"),
    ],
    inputs: &[],
    outputs: &[sig("p", "Pa", "pressure"), sig("q_in", "m^3/s", "net flow into the volume")],
    uses_fluid: true,
    expand: expand_volume,
};

fn expand_volume(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["V", "s_min"], &["p_knee"])?;
    ex.element("a", "0", &[("domain", "hydraulic".into())]);
    let c = cap(ex, &ex.p("V"));
    ex.element("C", "C", &[("capacitance", c), ("e0", ex.p("p0"))]);
    ex.bond("a", "C");
    ex.port("a", "a");
    let (p, q) = (ex.q("C.e"), ex.q("C.f"));
    ex.output("p", &p);
    ex.output("q_in", &q);
    Ok(())
}

/// Chamber `name` (a 0-junction with its C) of volume `v`.
fn chamber(ex: &mut Expansion<'_>, name: &str, v: &str) {
    let j = format!("J{name}");
    let c = format!("C{name}");
    ex.element(&j, "0", &[("domain", "hydraulic".into())]);
    let law = cap(ex, v);
    ex.element(
        &c,
        "C",
        &[("capacitance", law), ("e0", ex.p(&format!("p_{name}0")))],
    );
    ex.bond(&j, &c);
    ex.port(name, &j);
}

/// The moving part: 1-junction `JM` with the mass, viscous friction and the end stops
/// (a C whose displacement is the position), returning the position name.
fn carriage(ex: &mut Expansion<'_>, extra_force: &str) -> String {
    ex.element("JM", "1", &[("domain", "translation".into())]);
    ex.element("M", "I", &[("I", ex.p("m_p")), ("f0", "0 m/s".into())]);
    ex.bond("JM", "M");
    let (st, k) = (ex.p("stroke"), ex.p("k_stop"));
    ex.element(
        "Stop",
        "C",
        &[
            (
                "effort",
                format!("{k} * (max(q - {st}, 0) + min(q, 0)){extra_force}"),
            ),
            ("q0", ex.p("x0")),
        ],
    );
    ex.bond("JM", "Stop");
    ex.element("Rb", "R", &[("R", ex.p("b"))]);
    ex.bond("JM", "Rb");
    ex.port("rod", "JM");
    let x = ex.q("Stop.q");
    ex.output("x", &x);
    let v = ex.q("M.f");
    ex.output("v", &v);
    x
}

/// `double_rod_cylinder`.
pub static DOUBLE_ROD_CYLINDER: ComponentDef = ComponentDef {
    type_name: "double_rod_cylinder",
    category: "hydraulic",
    summary: "double-rod (equal-area) cylinder: chambers A and B, piston mass, friction, end stops",
    doc: r#"A double-rod (through-rod, equal-area) cylinder (Merritt 1967, section 5.2;
Jelali and Kroll 2003, section 3.4): both chambers have the annulus area
`A_p = pi (D_p^2 - D_r^2) / 4`; the piston position `x` runs from 0 to `stroke`:

```text
V_A = V_A0 + A_p x,  V_B = V_B0 + A_p (stroke - x)
dp_A/dt = (q_A - A_p v) / C_A(p_A),  dp_B/dt = (q_B + A_p v) / C_B(p_B)
m_p v' = A_p (p_A - p_B) - b v - F_stop - F_rod
```

with the chamber capacitances of `volume` (the cavitation law) and penalty end stops
(`k_stop` beyond 0 and `stroke`). The rod port `rod` carries the load force (`F_rod`,
positive resisting extension) and moves with `v`. Chamber A pushes the piston towards +x."#,
    ports: &[
        port("A", Domain::Hydraulic, "chamber A (pushes towards +x)"),
        port("B", Domain::Hydraulic, "chamber B"),
        port("rod", Domain::Translation, "rod (velocity v)"),
    ],
    params: &[
        pd(
            "D_p",
            "m",
            D::LENGTH,
            Some("50 mm"),
            "piston diameter (> 0)",
        ),
        pd(
            "D_r",
            "m",
            D::LENGTH,
            Some("28 mm"),
            "rod diameter, both sides (>= 0, < D_p)",
        ),
        pd("stroke", "m", D::LENGTH, Some("0.2 m"), "stroke (> 0)"),
        pd(
            "V_A0",
            "m^3",
            D::VOLUME,
            Some("1e-5 m^3"),
            "dead volume of A (> 0)",
        ),
        pd(
            "V_B0",
            "m^3",
            D::VOLUME,
            Some("1e-5 m^3"),
            "dead volume of B (> 0)",
        ),
        pd(
            "m_p",
            "kg",
            D::MASS,
            Some("5 kg"),
            "moving mass (piston and rod) (> 0)",
        ),
        pd(
            "b",
            "N s/m",
            D::DAMPING,
            Some("500 N*s/m"),
            "viscous friction (>= 0)",
        ),
        pd(
            "k_stop",
            "N/m",
            D::STIFFNESS,
            Some("1e9 N/m"),
            "end-stop stiffness (>= 0)",
        ),
        pd(
            "x0",
            "m",
            D::LENGTH,
            Some("0.5 * stroke"),
            "initial position",
        ),
        pd(
            "p_A0",
            "Pa",
            D::PRESSURE,
            Some("0 Pa"),
            "initial pressure in A",
        ),
        pd(
            "p_B0",
            "Pa",
            D::PRESSURE,
            Some("0 Pa"),
            "initial pressure in B",
        ),
        pd(
            "p_knee",
            "Pa",
            D::PRESSURE,
            Some("1e5 Pa"),
            "cavitation softening scale (>= 0)",
        ),
        pd(
            "s_min",
            "Pa",
            D::PRESSURE,
            Some("max(1e-3 * p_knee, 1e-3[Pa])"),
            "floor of p - p_vap (> 0)",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("x", "m", "piston position"),
        sig("v", "m/s", "piston velocity"),
        sig("p_A", "Pa", "pressure in A"),
        sig("p_B", "Pa", "pressure in B"),
    ],
    uses_fluid: true,
    expand: expand_double_rod,
};

fn expand_double_rod(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &["D_p", "stroke", "V_A0", "V_B0", "m_p", "s_min"],
        &["D_r", "b", "k_stop", "p_knee"],
    )?;
    if let (Some((dp, _)), Some((dr, loc))) = (
        crate::components::parts::literal(ex, "D_p"),
        crate::components::parts::literal(ex, "D_r"),
    ) {
        if dr >= dp {
            return Err(crate::spec::ModelError::new(
                crate::spec::ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' (double_rod_cylinder), parameter 'D_r' is {dr} m; the rod must be thinner than the piston (D_p = {dp} m)",
                    ex.name
                ),
            ));
        }
    }
    ex.derived(
        "A_p",
        &format!("0.25 * pi * ({}^2 - {}^2)", ex.p("D_p"), ex.p("D_r")),
    );
    let x = carriage(ex, "");
    let a = ex.p("A_p");
    let va = format!("max({} + {a} * {x}, 0.01 * {})", ex.p("V_A0"), ex.p("V_A0"));
    let vb = format!(
        "max({} + {a} * ({} - {x}), 0.01 * {})",
        ex.p("V_B0"),
        ex.p("stroke"),
        ex.p("V_B0")
    );
    chamber(ex, "A", &va);
    chamber(ex, "B", &vb);
    // A: p_A = F / A_p (hydraulic on p1); B: F = A_p p_B, q_B = A_p v (translation on p1).
    ex.element(
        "TA",
        "TF",
        &[
            ("ratio", format!("1 / {a}")),
            ("domain1", "hydraulic".into()),
            ("domain2", "translation".into()),
        ],
    );
    ex.bond("JA", "TA.p1");
    ex.bond("TA.p2", "JM");
    ex.element(
        "TB",
        "TF",
        &[
            ("ratio", a.clone()),
            ("domain1", "translation".into()),
            ("domain2", "hydraulic".into()),
        ],
    );
    ex.bond("JM", "TB.p1");
    ex.bond("TB.p2", "JB");
    let (pa, pb) = (ex.q("CA.e"), ex.q("CB.e"));
    ex.output("p_A", &pa);
    ex.output("p_B", &pb);
    Ok(())
}

/// `single_acting_cylinder`.
pub static SINGLE_ACTING_CYLINDER: ComponentDef = ComponentDef {
    type_name: "single_acting_cylinder",
    category: "hydraulic",
    summary:
        "single-acting cylinder with spring return: one chamber A, return spring k, preload F0",
    doc: r#"A single-acting cylinder with a return spring (Merritt 1967, section 5.2): the
chamber A (piston area `A_p = pi D_p^2 / 4`) pushes the piston towards +x against the
spring, which pulls it back to 0 when the chamber is vented:

```text
V_A = V_A0 + A_p x
dp_A/dt = (q_A - A_p v) / C_A(p_A)
m_p v' = A_p p_A - (F0 + k x) - b v - F_stop - F_rod
```

The spring force `F0 + k x` (preload `F0` at x = 0) and the end stops at 0 and `stroke`
act on the piston; the chamber capacitance is that of `volume`. The piston starts at
`x0` (default 0, against the lower stop under the preload)."#,
    ports: &[
        port("A", Domain::Hydraulic, "the chamber"),
        port("rod", Domain::Translation, "rod (velocity v)"),
    ],
    params: &[
        pd(
            "D_p",
            "m",
            D::LENGTH,
            Some("40 mm"),
            "piston diameter (> 0)",
        ),
        pd("stroke", "m", D::LENGTH, Some("0.1 m"), "stroke (> 0)"),
        pd(
            "V_A0",
            "m^3",
            D::VOLUME,
            Some("1e-5 m^3"),
            "dead volume (> 0)",
        ),
        pd("m_p", "kg", D::MASS, Some("2 kg"), "moving mass (> 0)"),
        pd(
            "b",
            "N s/m",
            D::DAMPING,
            Some("200 N*s/m"),
            "viscous friction (>= 0)",
        ),
        pd(
            "k",
            "N/m",
            D::STIFFNESS,
            Some("1e4 N/m"),
            "return spring stiffness (>= 0)",
        ),
        pd(
            "F0",
            "N",
            D::FORCE,
            Some("100 N"),
            "spring preload at x = 0 (>= 0)",
        ),
        pd(
            "k_stop",
            "N/m",
            D::STIFFNESS,
            Some("1e9 N/m"),
            "end-stop stiffness (>= 0)",
        ),
        pd("x0", "m", D::LENGTH, Some("0 m"), "initial position"),
        pd("p_A0", "Pa", D::PRESSURE, Some("0 Pa"), "initial pressure"),
        pd(
            "p_knee",
            "Pa",
            D::PRESSURE,
            Some("1e5 Pa"),
            "cavitation softening scale (>= 0)",
        ),
        pd(
            "s_min",
            "Pa",
            D::PRESSURE,
            Some("max(1e-3 * p_knee, 1e-3[Pa])"),
            "floor of p - p_vap (> 0)",
        ),
    ],
    inputs: &[],
    outputs: &[
        sig("x", "m", "piston position"),
        sig("v", "m/s", "piston velocity"),
        sig("p_A", "Pa", "chamber pressure"),
    ],
    uses_fluid: true,
    expand: expand_single,
};

fn expand_single(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &["D_p", "stroke", "V_A0", "m_p", "s_min"],
        &["b", "k", "F0", "k_stop", "p_knee"],
    )?;
    ex.derived("A_p", &format!("0.25 * pi * {}^2", ex.p("D_p")));
    let spring = format!(" + {} + {} * q", ex.p("F0"), ex.p("k"));
    let x = carriage(ex, &spring);
    let a = ex.p("A_p");
    let va = format!("max({} + {a} * {x}, 0.01 * {})", ex.p("V_A0"), ex.p("V_A0"));
    chamber(ex, "A", &va);
    ex.element(
        "TA",
        "TF",
        &[
            ("ratio", format!("1 / {a}")),
            ("domain1", "hydraulic".into()),
            ("domain2", "translation".into()),
        ],
    );
    ex.bond("JA", "TA.p1");
    ex.bond("TA.p2", "JM");
    let pa = ex.q("CA.e");
    ex.output("p_A", &pa);
    Ok(())
}
