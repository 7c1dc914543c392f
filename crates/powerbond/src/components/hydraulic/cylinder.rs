//! Double-acting single-rod cylinder with the load mass attached (Arvani et al. 2011,
//! section 2.2; chamber law of Merritt, *Hydraulic Control Systems*, 1967, section 3.3).

use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::{Domain, Loc};
use crate::spec::{ErrorKind, ModelError, Value};
use crate::units::{self, Dimension};

/// `cylinder`: chambers A (cap side) and B (rod side), annular leakage, piston and load
/// mass, viscous friction and end stops.
pub static CYLINDER: ComponentDef = ComponentDef {
    type_name: "cylinder",
    category: "hydraulic",
    summary: "double-acting single-rod cylinder with load mass, leakage and end stops",
    doc: r#"A double-acting, single-rod cylinder with the load rigidly attached to the rod
(Arvani et al. 2011, section 2.2 and figure 8).

**Conventions.** The position `x` is measured from the cap end, positive extending;
`x` in `[0, stroke]`, `stroke = L_barrel - L_piston`. Chamber A is on the cap side
(area `A_A = pi/4 D_p^2`), chamber B on the rod side (`A_B = A_A - pi/4 D_r^2`).
Flows at `A` and `B` are positive into the chambers. A force bonded into `rod`
(`F -> cyl.rod`) pushes in `+x`. Pressures are gauge.

**Chambers** (C elements with a pressure state, on the 0-junctions of ports A and B;
the continuity equation of Merritt, *Hydraulic Control Systems*, 1967, eq. 3-47):

    V_A = V_A0 + A_A x                 V_B = V_B0 + A_B (stroke - x)
    dp_A/dt = beta_e(p_A)/V_A (q_A - A_A v - q_leak)
    dp_B/dt = beta_e(p_B)/V_B (q_B + A_B v + q_leak)
    beta_e(p) = beta s/(s + p_knee),   s = max(p - p_vap, s_min)

`beta` and `p_vap` come from the fluid. The effective bulk modulus falls towards zero at
the vapour pressure (entrained air and vapour: the knee `p_knee`), so the pressure is
held near `p_vap` when the chamber is pulled apart. Below `p_vap + s_min` the bulk
modulus is held at its floor value `beta_min = beta s_min/(s_min + p_knee)`: the chamber
then behaves as a soft volume, and the pressure deficit stands for the void (vapour and
released air) that opens in it,

    V_void = V (p_vap + s_min - p) / beta_min     (p < p_vap + s_min)

(output `V_void_A`, `V_void_B`). The void refills when flow returns. The default floor
`s_min = 1e-3 p_knee` (so `beta_min` is about `beta/1000`) is set from the chamber's own
pressure scale: a floor far below the knee stores the void volume in the logarithm of a
tiny pressure difference and makes the result depend on the solver and its tolerance.
With the default, a void of 1 % of the chamber volume puts the pressure
`0.01 beta_min` (15 kPa for `beta` = 1.5 GPa) below `p_vap`. `p_knee = 0` gives the constant
`beta` of the paper (the floor is then 1e-3 Pa and has no effect above `p_vap`). The
volumes are floored at 1 % of the dead volume (reached only far beyond the end stops).

**Leakage** A -> B through the annular clearance (Hagen-Poiseuille):
`q_leak = G_leak (p_A - p_B)`, `G_leak = pi D_p c_r^3 / (12 mu L_piston)`, an R element
on a 1-junction between the chambers (`c_r = 0`: no leakage).

**Mechanics** (one 1-junction at the rod velocity `v`): two TFs (`p_A = F_A/A_A`,
`F_B = A_B p_B`, `q_B = A_B v`), the masses `m_p` and `M_L` (one I element ends in
derivative causality and is eliminated: one state with `M = m_p + M_L`), the viscous
friction `b`, the end stops, and the rod port:

    (m_p + M_L) dv/dt = p_A A_A - p_B A_B - b v + F_stop + F_rod
    F_stop = -k_stop (max(x - stroke, 0) + min(x, 0)) - c_stop v [x < 0 or x > stroke]

The position is the stored quantity of the end-stop C element (`q0 = x0`); the stop
damping is an MR element active only outside `[0, stroke]`.

**Initial state:** `x0`, `v0`, `p_A0`, `p_B0`.

**Checked at expansion** (values written as literals): dead volumes, diameters,
lengths, masses, stiffness and damping must be physical (`D_r < D_p`,
`L_piston < L_barrel`, `V_A0, V_B0 > 0`, masses >= 0 with `m_p + M_L > 0`, ...).

Sources: Arvani, Rideout, Krouglicof, Butt (2011), sections 2.2 and appendix A
(diameters, lengths, masses); Merritt (1967) for the chamber continuity equation and the
annular leakage; dead volumes, clearance, friction, stop values, the knee and the floor
are assumed defaults of this library."#,
    ports: &[
        PortDef {
            name: "A",
            domain: Domain::Hydraulic,
            description: "cap-side chamber (flow positive into the chamber)",
        },
        PortDef {
            name: "B",
            domain: Domain::Hydraulic,
            description: "rod-side chamber (flow positive into the chamber)",
        },
        PortDef {
            name: "rod",
            domain: Domain::Translation,
            description: "external force on the rod, positive extending (may stay unconnected)",
        },
    ],
    params: &[
        ParamDef {
            name: "D_p",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("2.5 in"),
            description: "piston diameter",
        },
        ParamDef {
            name: "D_r",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("1.75 in"),
            description: "rod diameter",
        },
        ParamDef {
            name: "L_barrel",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0.3 m"),
            description: "barrel length",
        },
        ParamDef {
            name: "L_piston",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0.01 m"),
            description: "piston length (also the leakage gap length)",
        },
        ParamDef {
            name: "V_A0",
            unit: "m^3",
            dim: Dimension::VOLUME,
            default: Some("2e-5 m^3"),
            description: "dead volume of chamber A (at x = 0)",
        },
        ParamDef {
            name: "V_B0",
            unit: "m^3",
            dim: Dimension::VOLUME,
            default: Some("2e-5 m^3"),
            description: "dead volume of chamber B (at x = stroke)",
        },
        ParamDef {
            name: "c_r",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("10e-6 m"),
            description: "radial piston clearance (0: no leakage)",
        },
        ParamDef {
            name: "m_p",
            unit: "kg",
            dim: Dimension::MASS,
            default: Some("2.5 kg"),
            description: "piston and rod mass",
        },
        ParamDef {
            name: "M_L",
            unit: "kg",
            dim: Dimension::MASS,
            default: Some("500 kg"),
            description: "load mass, rigidly attached to the rod",
        },
        ParamDef {
            name: "b",
            unit: "N s/m",
            dim: Dimension::DAMPING,
            default: Some("2000 N*s/m"),
            description: "viscous friction coefficient",
        },
        ParamDef {
            name: "k_stop",
            unit: "N/m",
            dim: Dimension::STIFFNESS,
            default: Some("1e9 N/m"),
            description: "end-stop stiffness (beyond [0, stroke])",
        },
        ParamDef {
            name: "c_stop",
            unit: "N s/m",
            dim: Dimension::DAMPING,
            default: Some("1e6 N*s/m"),
            description: "end-stop damping (beyond [0, stroke])",
        },
        ParamDef {
            name: "p_knee",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("1e5 Pa"),
            description: "knee of the effective bulk modulus above p_vap (0: constant beta)",
        },
        ParamDef {
            name: "s_min",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("max(1e-3 * p_knee, 1e-3[Pa])"),
            description: "floor of p - p_vap in beta_e (default 1e-3 p_knee; below it the pressure deficit stands for a void volume)",
        },
        ParamDef {
            name: "x0",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0.15 m"),
            description: "initial position (from the cap end)",
        },
        ParamDef {
            name: "v0",
            unit: "m/s",
            dim: Dimension::VELOCITY,
            default: Some("0 m/s"),
            description: "initial velocity",
        },
        ParamDef {
            name: "p_A0",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("0 Pa"),
            description: "initial pressure of chamber A",
        },
        ParamDef {
            name: "p_B0",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("0 Pa"),
            description: "initial pressure of chamber B",
        },
    ],
    inputs: &[],
    outputs: &[
        SignalDef {
            name: "x",
            unit: "m",
            description: "piston position from the cap end",
        },
        SignalDef {
            name: "v",
            unit: "m/s",
            description: "piston velocity, positive extending",
        },
        SignalDef {
            name: "p_A",
            unit: "Pa",
            description: "pressure of chamber A",
        },
        SignalDef {
            name: "p_B",
            unit: "Pa",
            description: "pressure of chamber B",
        },
        SignalDef {
            name: "V_A",
            unit: "m^3",
            description: "volume of chamber A",
        },
        SignalDef {
            name: "V_B",
            unit: "m^3",
            description: "volume of chamber B",
        },
        SignalDef {
            name: "F_stop",
            unit: "N",
            description: "force of the end stops on the piston (positive extending)",
        },
        SignalDef {
            name: "q_leak",
            unit: "m^3/s",
            description: "internal leakage flow from A to B",
        },
        SignalDef {
            name: "q_A_in",
            unit: "m^3/s",
            description: "flow into chamber A from port A",
        },
        SignalDef {
            name: "q_B_in",
            unit: "m^3/s",
            description: "flow into chamber B from port B",
        },
        SignalDef {
            name: "V_void_A",
            unit: "m^3",
            description: "void (vapour and air) volume in chamber A: V_A (p_vap + s_min - p_A) / beta_min when positive",
        },
        SignalDef {
            name: "V_void_B",
            unit: "m^3",
            description: "void (vapour and air) volume in chamber B",
        },
    ],
    uses_fluid: true,
    expand,
};

/// The value of a parameter of the instance when it is written as a number or a
/// quantity (or as the name of another such parameter of the same instance), with the
/// place it was written; `None` for expressions.
pub(crate) fn literal(ex: &Expansion<'_>, param: &str) -> Option<(f64, Loc)> {
    let mut name = ex.p(param);
    for _ in 0..8 {
        let p = ex.spec.params.iter().rev().find(|p| p.name == name)?;
        match &p.value.value {
            Value::Number(x) => return Some((*x, p.value.loc.clone())),
            Value::Text(s) => {
                if let Ok(q) = units::parse_quantity(s.trim()) {
                    return Some((q.value, p.value.loc.clone()));
                }
                // A reference to another parameter of this instance (a default such as
                // `p_init = p_0`): follow it.
                let s = s.trim();
                let own = s
                    .strip_prefix(ex.name.as_str())
                    .is_some_and(|r| r.starts_with('.'));
                if own && ex.spec.params.iter().any(|p| p.name == s) {
                    name = s.to_string();
                    continue;
                }
                return None;
            }
            _ => return None,
        }
    }
    None
}

/// Check a literal parameter value with `ok`; the error names the component and the
/// parameter and says what is required.
pub(crate) fn check(
    ex: &Expansion<'_>,
    param: &str,
    unit: &str,
    ok: impl Fn(f64) -> bool,
    need: &str,
) -> Result<(), ModelError> {
    if let Some((v, loc)) = literal(ex, param) {
        if !ok(v) || !v.is_finite() {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' ({}), parameter '{param}' is {v} {unit}; it must be {need}",
                    ex.name, ex.def.type_name
                ),
            ));
        }
    }
    Ok(())
}

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let pos = |v: f64| v > 0.0;
    let nonneg = |v: f64| v >= 0.0;
    check(ex, "D_p", "m", pos, "positive")?;
    check(ex, "D_r", "m", nonneg, "zero or positive")?;
    check(ex, "L_barrel", "m", pos, "positive")?;
    check(ex, "L_piston", "m", pos, "positive")?;
    check(ex, "V_A0", "m^3", pos, "positive (a dead volume)")?;
    check(ex, "V_B0", "m^3", pos, "positive (a dead volume)")?;
    check(ex, "c_r", "m", nonneg, "zero or positive")?;
    check(ex, "m_p", "kg", nonneg, "zero or positive")?;
    check(ex, "M_L", "kg", nonneg, "zero or positive")?;
    check(ex, "b", "N s/m", nonneg, "zero or positive")?;
    check(ex, "k_stop", "N/m", nonneg, "zero or positive")?;
    check(ex, "c_stop", "N s/m", nonneg, "zero or positive")?;
    check(ex, "p_knee", "Pa", nonneg, "zero or positive")?;
    check(ex, "s_min", "Pa", pos, "positive")?;
    let lit = |n: &str| literal(ex, n);
    if let (Some((dp, _)), Some((dr, loc))) = (lit("D_p"), lit("D_r")) {
        if dr >= dp {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' (cylinder), parameter 'D_r' is {dr} m; the rod must be thinner than the piston (D_p = {dp} m)",
                    ex.name
                ),
            ));
        }
    }
    if let (Some((lb, _)), Some((lp, loc))) = (lit("L_barrel"), lit("L_piston")) {
        if lp >= lb {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' (cylinder), parameter 'L_piston' is {lp} m; it must be shorter than the barrel (L_barrel = {lb} m)",
                    ex.name
                ),
            ));
        }
    }
    if let (Some((lb, _)), Some((lp, _)), Some((x0, loc))) =
        (lit("L_barrel"), lit("L_piston"), lit("x0"))
    {
        let stroke = lb - lp;
        if !(0.0..=stroke).contains(&x0) {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' (cylinder), parameter 'x0' is {x0} m; the initial position must lie within the stroke [0, {stroke}] m (L_barrel - L_piston)",
                    ex.name
                ),
            ));
        }
    }
    let m_p = lit("m_p").map(|v| v.0);
    let m_l = lit("M_L").map(|v| v.0);
    if let (Some(a), Some((b, loc))) = (m_p, lit("M_L")) {
        if a + b <= 0.0 {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' (cylinder): the moving mass m_p + M_L is {}; it must be positive",
                    ex.name,
                    a + b
                ),
            ));
        }
    }

    // Qualified names (closures over a copy of the instance name, not over `ex`).
    let inst = ex.name.clone();
    let p = |n: &str| format!("{inst}.{n}");
    let q = p;
    let (beta, p_vap, mu) = (ex.fluid("beta"), ex.fluid("p_vap"), ex.fluid("mu"));
    let pi4 = "0.25 * pi";
    ex.derived("A_A", &format!("{pi4} * {}^2", p("D_p")));
    ex.derived("A_B", &format!("{} - {pi4} * {}^2", p("A_A"), p("D_r")));
    ex.derived("stroke", &format!("{} - {}", p("L_barrel"), p("L_piston")));
    ex.derived(
        "G_leak",
        &format!(
            "pi * {} * {}^3 / (12 * {} * {})",
            p("D_p"),
            p("c_r"),
            mu,
            p("L_piston")
        ),
    );
    ex.derived("M", &format!("{} + {}", p("m_p"), p("M_L")));
    // The floor of the effective bulk modulus (at p <= p_vap + s_min).
    ex.derived(
        "beta_min",
        &format!(
            "{beta} * {} / ({} + {})",
            p("s_min"),
            p("s_min"),
            p("p_knee")
        ),
    );

    let x = q("Stop.q");
    let (a_a, a_b, stroke) = (p("A_A"), p("A_B"), p("stroke"));
    let v_a = format!("max({} + {a_a} * {x}, 0.01 * {})", p("V_A0"), p("V_A0"));
    let v_b = format!(
        "max({} + {a_b} * ({stroke} - {x}), 0.01 * {})",
        p("V_B0"),
        p("V_B0")
    );
    // capacitance = V / beta_e(e) = V (s + p_knee) / (beta s), s = max(e - p_vap, s_min)
    let s = format!("max(e - {p_vap}, {})", p("s_min"));
    let cap = |v: &str| format!("{v} * ({s} + {}) / ({beta} * {s})", p("p_knee"));

    // Chambers: storage elements first, so they take integral causality.
    ex.element("JA", "0", &[("domain", "hydraulic".into())]);
    ex.element("CA", "C", &[("capacitance", cap(&v_a)), ("e0", p("p_A0"))]);
    ex.element("JB", "0", &[("domain", "hydraulic".into())]);
    ex.element("CB", "C", &[("capacitance", cap(&v_b)), ("e0", p("p_B0"))]);
    ex.bond("JA", "CA");
    ex.bond("JB", "CB");

    // Mechanics: masses (zero ones left out), friction, end stops.
    ex.element("JM", "1", &[("domain", "translation".into())]);
    let mut masses = Vec::new();
    if m_p != Some(0.0) {
        masses.push(("Mp", "m_p"));
    }
    if m_l != Some(0.0) {
        masses.push(("ML", "M_L"));
    }
    let first_mass = masses[0].0;
    for (k, (local, param)) in masses.iter().enumerate() {
        let mut fields = vec![("I", p(param))];
        if k == 0 {
            fields.push(("f0", p("v0")));
        }
        ex.element(local, "I", &fields);
        ex.bond("JM", local);
    }
    ex.element(
        "Stop",
        "C",
        &[
            (
                "effort",
                format!("{} * (max(q - {stroke}, 0) + min(q, 0))", p("k_stop")),
            ),
            ("q0", p("x0")),
        ],
    );
    ex.bond("JM", "Stop");
    ex.element("Rb", "R", &[("R", p("b"))]);
    ex.bond("JM", "Rb");
    ex.element(
        "Dstop",
        "R",
        &[(
            "effort",
            format!(
                "if({x} > {stroke}, {c} * f, if({x} < 0, {c} * f, 0))",
                c = p("c_stop")
            ),
        )],
    );
    ex.bond("JM", "Dstop");

    // Pistons: p_A = F_A / A_A (hydraulic side on p1), F_B = A_B p_B.
    ex.element(
        "TA",
        "TF",
        &[
            ("ratio", format!("1 / {a_a}")),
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
            ("ratio", a_b.clone()),
            ("domain1", "translation".into()),
            ("domain2", "hydraulic".into()),
        ],
    );
    ex.bond("JM", "TB.p1");
    ex.bond("TB.p2", "JB");

    // Annular leakage A -> B.
    ex.element("JL", "1", &[("domain", "hydraulic".into())]);
    ex.element("RL", "R", &[("flow", format!("{} * e", p("G_leak")))]);
    ex.bond("JA", "JL");
    ex.bond("JL", "JB");
    ex.bond("JL", "RL");

    ex.port("A", "JA");
    ex.port("B", "JB");
    ex.port("rod", "JM");

    ex.output("x", &x);
    ex.output("v", &q(&format!("{first_mass}.f")));
    ex.output("p_A", &q("CA.e"));
    ex.output("p_B", &q("CB.e"));
    ex.output("V_A", &v_a);
    ex.output("V_B", &v_b);
    ex.output("F_stop", &format!("-({} + {})", q("Stop.e"), q("Dstop.e")));
    ex.output("q_leak", &q("RL.f"));
    ex.output(
        "q_A_in",
        &format!("{} + {} + {}", q("CA.f"), q("TA.f1"), q("RL.f")),
    );
    ex.output(
        "q_B_in",
        &format!("{} - {} - {}", q("CB.f"), q("TB.f2"), q("RL.f")),
    );

    // Void volumes: the pressure deficit below p_vap + s_min at the floor modulus.
    let void = |v: &str, c: &str| {
        format!(
            "{v} * max({p_vap} + {} - {}, 0) / {}",
            p("s_min"),
            q(c),
            p("beta_min")
        )
    };
    let (void_a, void_b) = (void(&v_a, "CA.e"), void(&v_b, "CB.e"));
    ex.output("V_void_A", &void_a);
    ex.output("V_void_B", &void_b);

    // Guard rails (warnings): cavitation and the end stops.
    use crate::graph::MonitorKind::{Above, Below};
    let near_vap = format!("{p_vap} + 1000[Pa]");
    for (side, c, vv) in [("A", "CA.e", &void_a), ("B", "CB.e", &void_b)] {
        ex.monitor(
            &format!("cavitation_{side}"),
            &q(c),
            Below,
            &near_vap,
            &format!("the pressure in chamber {side} came within 1 kPa of the vapour pressure p_vap: the oil cavitates (the extreme is the lowest pressure; the limit is p_vap + 1 kPa)"),
        );
        ex.monitor(
            &format!("void_{side}"),
            vv,
            Above,
            "0",
            &format!("a void (vapour and released air) opened in chamber {side}: its pressure went below p_vap + s_min, and the deficit stands for a void volume at the floor bulk modulus beta_min (the extreme is the largest void volume, m^3; output V_void_{side}); the result is only as good as that cavitation model"),
        );
    }
    ex.monitor(
        "end_stop_cap",
        &x,
        Below,
        "0",
        "the piston ran into the cap-end stop (x < 0)",
    );
    ex.monitor(
        "end_stop_rod",
        &x,
        Above,
        &stroke,
        "the piston ran into the rod-end stop (x > stroke)",
    );
    Ok(())
}
