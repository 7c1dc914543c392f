//! The 4/3 proportional directional valve (`valve_4_3`): spool geometry, per-land overlap,
//! spool dynamics and the centre variants. Its own file because `valves.rs` grew past 800
//! lines; its parameter and output tables are shared with `valve_4_3_ls` (ls_valve.rs).
//! The metering law and its source are in the opening comment of valves.rs.

use super::valves::{orifice, path, ports, CD, DP_LAM};
use crate::components::parts::{check_signs, choice, pd, port, sig};
use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const H: Domain = Domain::Hydraulic;
/// The parameters of `valve_4_3` (shared with `valve_4_3_ls`).
pub(super) const PARAMS_43: [ParamDef; 18] = [
    CD,
    pd(
        "d_spool",
        "m",
        D::LENGTH,
        Some("6 mm"),
        "spool diameter (sets the default area gradient)",
    ),
    pd(
        "w",
        "m",
        D::LENGTH,
        Some("pi * d_spool"),
        "area gradient dA/dx of each land (> 0)",
    ),
    pd(
        "x_max",
        "m",
        D::LENGTH,
        Some("1 mm"),
        "stroke at u = 1 (> 0)",
    ),
    pd(
        "lap_PA",
        "m",
        D::LENGTH,
        Some("0 m"),
        "lap of land P-A (+ overlap, - underlap)",
    ),
    pd("lap_BT", "m", D::LENGTH, Some("lap_PA"), "lap of land B-T"),
    pd("lap_PB", "m", D::LENGTH, Some("lap_PA"), "lap of land P-B"),
    pd("lap_AT", "m", D::LENGTH, Some("lap_PA"), "lap of land A-T"),
    pd(
        "A_leak",
        "m^2",
        D::AREA,
        Some("1e-10 m^2"),
        "leakage area of a closed land (>= 0)",
    ),
    pd(
        "centre",
        "1",
        D::NONE,
        Some("0"),
        "centre variant: 0 closed, 1 open, 2 tandem, 3 float (literal)",
    ),
    pd(
        "A_c",
        "m^2",
        D::AREA,
        Some("w * x_max"),
        "area of each centre passage at x = 0 (>= 0)",
    ),
    pd(
        "x_c",
        "m",
        D::LENGTH,
        Some("0.2 * x_max"),
        "stroke that closes the centre passages (> 0)",
    ),
    pd(
        "spool_order",
        "1",
        D::NONE,
        Some("0"),
        "spool dynamics: 0 none, 1 first order, 2 second order (literal)",
    ),
    pd(
        "tau",
        "s",
        D::TIME,
        Some("5 ms"),
        "time constant (order 1, > 0)",
    ),
    pd(
        "omega",
        "rad/s",
        D::FREQUENCY,
        Some("300 rad/s"),
        "natural frequency (order 2, > 0)",
    ),
    pd(
        "zeta",
        "1",
        D::NONE,
        Some("0.7"),
        "damping ratio (order 2, >= 0)",
    ),
    pd(
        "v_max",
        "m/s",
        D::VELOCITY,
        Some("1e3 m/s"),
        "largest spool speed (orders 1, 2; > 0)",
    ),
    DP_LAM,
];

/// The signal outputs of `valve_4_3` (shared with `valve_4_3_ls`).
pub(super) const OUTPUTS_43: [SignalDef; 7] = [
    sig("x", "m", "spool position"),
    sig("q_A", "m^3/s", "flow out at A"),
    sig("q_B", "m^3/s", "flow out at B"),
    sig("q_PA", "m^3/s", "flow P to A"),
    sig("q_BT", "m^3/s", "flow B to T"),
    sig("q_PB", "m^3/s", "flow P to B"),
    sig("q_AT", "m^3/s", "flow A to T"),
];

/// `valve_4_3`.
pub static VALVE_4_3: ComponentDef = ComponentDef {
    type_name: "valve_4_3",
    category: "hydraulic",
    summary: "4/3 proportional valve with spool geometry, per-land laps, spool order 0/1/2, centre variants",
    doc: r#"A four-way, three-position proportional (or directional) valve with spool
geometry (Merritt 1967, sections 3.4-3.7 (critical, open and closed centre lands); Manring
2005, chapter 4; Jelali and Kroll 2003, section 3.2).

**Spool.** The command `u` (-1..1, clamped) sets the reference stroke `x_ref = u x_max`;
the spool position `x` follows with `spool_order`:
0: `x = x_ref`; 1: `x' = clamp((x_ref - x) / tau, -v_max, v_max)`;
2: `v' = omega^2 (x_ref - x) - 2 zeta omega v`, `x' = clamp(v, -v_max, v_max)` (the rate
limit acts on the stroke rate; a large `v_max`, the default, removes it).

**Lands.** The area gradient `w` (m^2 per m of stroke; `pi d_spool` for a full
circumferential port, the default with `d_spool`) and the lap of each land (positive:
overlap, the land opens only after that stroke; negative: underlap, open at centre):

```text
A_PA = w max( x - lap_PA, 0) + A_leak      A_BT = w max( x - lap_BT, 0) + A_leak
A_PB = w max(-x - lap_PB, 0) + A_leak      A_AT = w max(-x - lap_AT, 0) + A_leak
q_path = Cd A_path sqrt(2/rho) sroot(dp_path, dp_lam)
```

**Centre** (`centre`, the symbol of the middle position): 0 closed (all ports blocked:
the lands alone), 1 open (P, A, B, T all connected), 2 tandem (P to T, A and B blocked),
3 float (A and B to T, P blocked). The centre passages have the area
`A_c max(1 - |x| / x_c, 0)`: fully open at `x = 0` and closed once the spool has moved
`x_c`. Flows: `q_A = q_PA - q_AT` and `q_B = q_PB - q_BT` out of the valve into the lines."#,
    ports: &[
        port("P", H, "supply"),
        port("T", H, "tank"),
        port("A", H, "work port A (q_A positive out of the valve)"),
        port("B", H, "work port B (q_B positive out of the valve)"),
    ],
    params: &PARAMS_43,
    inputs: &[sig("u", "1", "command -1..1 (required)")],
    outputs: &OUTPUTS_43,
    uses_fluid: true,
    expand: expand_43,
};

pub(super) fn expand_43(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &["w", "x_max", "x_c", "tau", "omega", "v_max", "dp_lam"],
        &["A_leak", "A_c", "zeta", "Cd"],
    )?;
    let centre = choice(ex, "centre", &[0, 1, 2, 3])?;
    let order = choice(ex, "spool_order", &[0, 1, 2])?;
    let u = ex.input("u")?;
    ports(ex, &["P", "T", "A", "B"]);
    ex.output("x_ref", &format!("clamp({u}, -1, 1) * {}", ex.p("x_max")));
    let xr = ex.q("x_ref");
    let vm = ex.p("v_max");
    match order {
        0 => ex.output("x", &xr),
        1 => {
            let x = ex.q("x");
            let rate = format!("clamp(({xr} - {x}) / {}, -{vm}, {vm})", ex.p("tau"));
            ex.block("x", "integrator", &[("input", rate), ("x0", "0".into())]);
        }
        _ => {
            let (x, v) = (ex.q("x"), ex.q("v"));
            let w = ex.p("omega");
            let acc = format!("{w}^2 * ({xr} - {x}) - 2 * {} * {w} * {v}", ex.p("zeta"));
            ex.block("v", "integrator", &[("input", acc), ("x0", "0".into())]);
            ex.block(
                "x",
                "integrator",
                &[
                    ("input", format!("clamp({v}, -{vm}, {vm})")),
                    ("x0", "0".into()),
                ],
            );
        }
    }
    let x = ex.q("x");
    let (w, leak) = (ex.p("w"), ex.p("A_leak"));
    let lands = [
        ("PA", "P", "A", format!("max({x} - {}, 0)", ex.p("lap_PA"))),
        ("BT", "B", "T", format!("max({x} - {}, 0)", ex.p("lap_BT"))),
        ("PB", "P", "B", format!("max(-{x} - {}, 0)", ex.p("lap_PB"))),
        ("AT", "A", "T", format!("max(-{x} - {}, 0)", ex.p("lap_AT"))),
    ];
    for (name, from, to, open) in lands {
        let law = orifice(ex, &format!("({w} * {open} + {leak})"));
        path(ex, name, from, to, &law);
    }
    let c_area = format!("{} * max(1 - abs({x}) / {}, 0)", ex.p("A_c"), ex.p("x_c"));
    let centre_paths: &[(&str, &str, &str)] = match centre {
        1 => &[
            ("cPA", "P", "A"),
            ("cPB", "P", "B"),
            ("cAT", "A", "T"),
            ("cBT", "B", "T"),
        ],
        2 => &[("cPT", "P", "T")],
        3 => &[("cAT", "A", "T"), ("cBT", "B", "T")],
        _ => &[],
    };
    for (name, from, to) in centre_paths {
        let law = orifice(ex, &format!("({c_area})"));
        path(ex, name, from, to, &law);
    }
    let q = |ex: &Expansion<'_>, n: &str| ex.q(n);
    let mut qa = format!("{} - {}", q(ex, "q_PA"), q(ex, "q_AT"));
    let mut qb = format!("{} - {}", q(ex, "q_PB"), q(ex, "q_BT"));
    if centre == 1 {
        qa = format!("{qa} + {} - {}", q(ex, "q_cPA"), q(ex, "q_cAT"));
        qb = format!("{qb} + {} - {}", q(ex, "q_cPB"), q(ex, "q_cBT"));
    } else if centre == 3 {
        qa = format!("{qa} - {}", q(ex, "q_cAT"));
        qb = format!("{qb} - {}", q(ex, "q_cBT"));
    }
    ex.output("q_A", &qa);
    ex.output("q_B", &qb);
    Ok(())
}
