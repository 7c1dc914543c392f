//! Lumped hydraulic hose: wall compliance, laminar friction and fluid inertia.

use super::cylinder::{check, literal};
use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::{ErrorKind, ModelError};
use crate::units::Dimension;

/// Most segments a hose may be split into.
const MAX_SEGMENTS: usize = 1000;

/// `hose`: a hose from `a` (valve end) to `b` (far end) in N lumped segments.
pub static HOSE: ComponentDef = ComponentDef {
    type_name: "hose",
    category: "hydraulic",
    summary: "lumped hose: compliance (oil + wall), laminar friction, fluid inertia",
    doc: r#"A hose of inner diameter `D` and length `L` from port `a` (the valve end) to port
`b` (the far end), lumped into `segments` equal segments (Arvani et al. 2011, section 2.4:
compliance of the oil and of the radially expanding wall, wall friction after Hölcke 2002,
fluid inertia after Karnopp, Margolis and Rosenberg 2006). Per hose:

    A = pi D^2 / 4
    1/beta_h = 1/beta + D/(E t_wall)        (oil compressibility + radial wall expansion)
    R_h = 128 mu L / (pi D^4)               (laminar Hagen-Poiseuille friction)
    I_h = rho L / A                         (fluid inertia)
    C_h = A L / beta_h                      (compliance)

with `beta`, `mu`, `rho` from the fluid. Each of the N segments has length `L/N`, so
its C, R and I are `C_h/N`, `R_h/N` and `I_h/N`. Segment k is a 0-junction with the
compliance (pressure `p_k`) followed by a 1-junction with the friction and the inertia
(flow `q_k`, positive from a to b) towards the next segment:

    a = 0[C_1] - 1[R_1, I_1] - 0[C_2] - 1[R_2, I_2] - ... - 1[R_N, I_N] - 0 = b

    dp_k/dt = (q_{k-1} - q_k) / (C_h/N)          (q_0: the flow in at a)
    dq_k/dt = (p_k - p_{k+1} - (R_h/N) q_k) / (I_h/N)   (p_{N+1}: the pressure at b)

The compliance sits at the valve end and the friction and inertia at the far end, so
every storage element keeps integral causality when `b` joins a chamber (which sets the
pressure) and `a` a valve port (which sets the flow). Port `b` is a 0-junction joined
to the last 1-junction, so the hose works whatever the direction of the bonds written
at its ports; left unconnected, `b` is a closed end (`q_N = 0`).

`segments` must be written as a literal positive integer (it fixes the structure).

**Initial state:** every pressure `p0`, every flow 0.

Checked at expansion (literal values): `D`, `L`, `E`, `t_wall` positive.

Sources: Arvani et al. (2011), section 2.4 and the appendix table (areas 7.91e-4 and
5.06e-4 m^2, length 20 cm, E = 30 MPa); Karnopp, Margolis and Rosenberg (fluid inertia);
the wall thickness 6 mm is the project's assumed default."#,
    ports: &[
        PortDef {
            name: "a",
            domain: Domain::Hydraulic,
            description: "valve end (flow positive into the hose)",
        },
        PortDef {
            name: "b",
            domain: Domain::Hydraulic,
            description: "far end (flow positive out of the hose); unconnected: closed",
        },
    ],
    params: &[
        ParamDef {
            name: "D",
            unit: "m",
            dim: Dimension::LENGTH,
            default: None,
            description: "inner diameter",
        },
        ParamDef {
            name: "L",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0.2 m"),
            description: "length",
        },
        ParamDef {
            name: "E",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("30e6 Pa"),
            description: "elastic modulus of the hose wall",
        },
        ParamDef {
            name: "t_wall",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("6e-3 m"),
            description: "wall thickness",
        },
        ParamDef {
            name: "p0",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("0 Pa"),
            description: "initial pressure",
        },
        ParamDef {
            name: "segments",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1"),
            description: "number of lumped segments (a literal positive integer)",
        },
    ],
    inputs: &[],
    outputs: &[
        SignalDef {
            name: "p_a",
            unit: "Pa",
            description: "pressure at the a end (first compliance)",
        },
        SignalDef {
            name: "p_b",
            unit: "Pa",
            description: "pressure at port b",
        },
        SignalDef {
            name: "q_b",
            unit: "m^3/s",
            description: "flow out at the b end (last segment, from a to b)",
        },
        SignalDef {
            name: "p_k",
            unit: "Pa",
            description: "p_1 .. p_N: pressure of segment k (only when segments > 1)",
        },
        SignalDef {
            name: "q_k",
            unit: "m^3/s",
            description: "q_1 .. q_N: flow of segment k, a to b (only when segments > 1)",
        },
    ],
    uses_fluid: true,
    expand,
};

fn segments(ex: &Expansion<'_>) -> Result<usize, ModelError> {
    let bad = |what: String| {
        ex.error(
            ErrorKind::NonPhysical,
            format!(
                "component '{}' (hose), parameter 'segments' {what}; it must be a literal positive integer (1 to {MAX_SEGMENTS})",
                ex.name
            ),
        )
    };
    match literal(ex, "segments") {
        None => Err(bad("is not a literal number".into())),
        Some((n, loc)) => {
            if n.fract() != 0.0 || !(1.0..=MAX_SEGMENTS as f64).contains(&n) {
                let mut e = bad(format!("is {n}"));
                e.loc = loc;
                Err(e)
            } else {
                Ok(n as usize)
            }
        }
    }
}

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let pos = |v: f64| v > 0.0;
    check(ex, "D", "m", pos, "positive")?;
    check(ex, "L", "m", pos, "positive")?;
    check(ex, "E", "Pa", pos, "positive")?;
    check(ex, "t_wall", "m", pos, "positive")?;
    let n = segments(ex)?;

    let inst = ex.name.clone();
    let p = |s: &str| format!("{inst}.{s}");
    let (beta, mu, rho) = (ex.fluid("beta"), ex.fluid("mu"), ex.fluid("rho"));
    let (d, l) = (p("D"), p("L"));
    ex.derived("A", &format!("0.25 * pi * {d}^2"));
    ex.derived(
        "beta_h",
        &format!("1 / (1 / {beta} + {d} / ({} * {}))", p("E"), p("t_wall")),
    );
    ex.derived("R_h", &format!("128 * {mu} * {l} / (pi * {d}^4)"));
    ex.derived("I_h", &format!("{rho} * {l} / {}", p("A")));
    ex.derived("C_h", &format!("{} * {l} / {}", p("A"), p("beta_h")));
    let per = |x: &str| format!("{} / {n}", p(x));

    for k in 1..=n {
        let (nk, ck, sk, rk, ik) = (
            format!("N{k}"),
            format!("C{k}"),
            format!("S{k}"),
            format!("R{k}"),
            format!("I{k}"),
        );
        ex.element(&nk, "0", &[("domain", "hydraulic".into())]);
        ex.element(&ck, "C", &[("C", per("C_h")), ("e0", p("p0"))]);
        ex.element(&sk, "1", &[("domain", "hydraulic".into())]);
        ex.element(&ik, "I", &[("I", per("I_h"))]);
        ex.element(&rk, "R", &[("R", per("R_h"))]);
        ex.bond(&nk, &ck);
        ex.bond(&nk, &sk);
        ex.bond(&sk, &ik);
        ex.bond(&sk, &rk);
        if k > 1 {
            ex.bond(&format!("S{}", k - 1), &nk);
        }
    }
    ex.element("Nb", "0", &[("domain", "hydraulic".into())]);
    ex.bond(&format!("S{n}"), "Nb");
    ex.port("a", "N1");
    ex.port("b", "Nb");

    ex.output("p_a", &ex.q("C1.e"));
    ex.output("p_b", &ex.q("Nb.e"));
    ex.output("q_b", &ex.q(&format!("S{n}.f")));
    if n > 1 {
        for k in 1..=n {
            ex.output(&format!("p_{k}"), &ex.q(&format!("C{k}.e")));
            ex.output(&format!("q_{k}"), &ex.q(&format!("S{k}.f")));
        }
    }
    // Guard rail: the lowest segment pressure below the vapour pressure (the hose's
    // compliance is linear, so nothing in the model stops it going there).
    let pressures: Vec<String> = (1..=n).map(|k| ex.q(&format!("C{k}.e"))).collect();
    let lowest = min_tree(&pressures);
    let p_vap = ex.fluid("p_vap");
    ex.monitor(
        "cavitation",
        &lowest,
        crate::graph::MonitorKind::Below,
        &p_vap,
        "a segment pressure of the hose fell below the vapour pressure: the oil would cavitate, which this linear hose model does not represent",
    );
    Ok(())
}

/// `min(a, b, ...)` as a balanced tree of two-argument `min` (shallow for many segments).
fn min_tree(v: &[String]) -> String {
    match v.len() {
        0 => "0".into(),
        1 => v[0].clone(),
        n => format!("min({}, {})", min_tree(&v[..n / 2]), min_tree(&v[n / 2..])),
    }
}
