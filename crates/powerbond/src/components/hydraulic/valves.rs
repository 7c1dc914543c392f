//! Hydraulic valves of the library: check and pilot-operated check valves, 2/2 and 3/2
//! directional valves (the 4/3 is in valve_4_3.rs), relief valve with poppet dynamics,
//! pressure-reducing valve, pressure-compensated flow control and shuttle valve.
//!
//! Every port is an inner 0-junction, every metering path an MR element on its own
//! 1-junction between two ports (so `e` of the law is the pressure drop along the path
//! and the direction of the outer bonds does not matter), with the turbulent orifice law
//! `q = Cd A sqrt(2 / rho) sroot(dp, dp_lam)` (Merritt, *Hydraulic Control Systems*,
//! 1967, eq. 3-5, regularised below `dp_lam` as in `orifice`).

use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::{ComponentDef, Expansion, ParamDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const H: Domain = Domain::Hydraulic;

/// Declare the hydraulic ports (inner 0-junctions).
pub(super) fn ports(ex: &mut Expansion<'_>, names: &[&str]) {
    for n in names {
        ex.element(n, "0", &[("domain", "hydraulic".into())]);
        ex.port(n, n);
    }
}

/// A metering path `from -> to` with the flow law `law` (of `e`, the drop); output `q_NAME`.
pub(super) fn path(ex: &mut Expansion<'_>, name: &str, from: &str, to: &str, law: &str) {
    let (j, r) = (format!("J_{name}"), format!("R_{name}"));
    ex.element(&j, "1", &[("domain", "hydraulic".into())]);
    ex.element(&r, "MR", &[("flow", law.to_string())]);
    ex.bond(from, &j);
    ex.bond(&j, to);
    ex.bond(&j, &r);
    let q = ex.q(&format!("{r}.f"));
    ex.output(&format!("q_{name}"), &q);
}

/// The orifice coefficient `Cd sqrt(2 / rho)` times an area expression, and `sroot(e)`.
pub(super) fn orifice(ex: &Expansion<'_>, area: &str) -> String {
    format!(
        "{} * {area} * sqrt(2 / {}) * sroot(e, {})",
        ex.p("Cd"),
        ex.fluid("rho"),
        ex.p("dp_lam")
    )
}

pub(super) const CD: ParamDef = pd("Cd", "1", D::NONE, Some("0.61"), "discharge coefficient");
pub(super) const DP_LAM: ParamDef = pd(
    "dp_lam",
    "Pa",
    D::PRESSURE,
    Some("1e4 Pa"),
    "regularisation pressure of the square root",
);

/// `check_valve`.
pub static CHECK_VALVE: ComponentDef = ComponentDef {
    type_name: "check_valve",
    category: "hydraulic",
    summary: "check valve: opens from in to out above p_crack, fully open dp_open later",
    doc: r#"A check (non-return) valve from `in` to `out` with a cracking pressure and a
smooth (continuous) opening, the static poppet characteristic of Manring, *Hydraulic
Control Systems*, 2005, section 4.6 (spring-loaded poppet, the poppet force balance
solved for the opening):

```text
dp = p_in - p_out
x  = clamp((dp - p_crack) / dp_open, 0, 1)              (relative opening)
q  = Cd A_max x sqrt(2 / rho) sroot(dp, dp_lam)          (q >= 0: no reverse flow)
```

Closed below `p_crack`; the opening grows linearly to full over `dp_open`. Since `x` is
0 for dp < p_crack >= 0, there is no flow backwards."#,
    ports: &[
        port("in", H, "inlet (flow positive from in to out)"),
        port("out", H, "outlet"),
    ],
    params: &[
        CD,
        pd(
            "A_max",
            "m^2",
            D::AREA,
            None,
            "flow area when fully open (> 0)",
        ),
        pd(
            "p_crack",
            "Pa",
            D::PRESSURE,
            Some("0.5 bar"),
            "cracking pressure (>= 0)",
        ),
        pd(
            "dp_open",
            "Pa",
            D::PRESSURE,
            Some("1 bar"),
            "pressure rise from cracking to full opening (> 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[
        sig("q", "m^3/s", "flow from in to out"),
        sig("x", "1", "relative opening 0..1"),
    ],
    uses_fluid: true,
    expand: expand_check,
};

fn expand_check(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["A_max", "dp_open", "dp_lam"], &["p_crack", "Cd"])?;
    ports(ex, &["in", "out"]);
    let x = format!(
        "clamp(({} - {} - {}) / {}, 0, 1)",
        ex.q("in.e"),
        ex.q("out.e"),
        ex.p("p_crack"),
        ex.p("dp_open")
    );
    ex.output("x", &x);
    let law = orifice(ex, &format!("{} * {}", ex.p("A_max"), ex.q("x")));
    path(ex, "io", "in", "out", &law);
    let q = ex.q("q_io");
    ex.output("q", &q);
    Ok(())
}

/// `pilot_check_valve`.
pub static PILOT_CHECK_VALVE: ComponentDef = ComponentDef {
    type_name: "pilot_check_valve",
    category: "hydraulic",
    summary:
        "pilot-operated check valve: free flow in -> out; the pilot pressure opens it both ways",
    doc: r#"A pilot-operated check valve (Manring 2005, section 4.6; the pilot piston of
area ratio `k_pilot` pushes the poppet off its seat). The opening force balance gives

```text
x = clamp((p_in - p_out + k_pilot p_X - p_crack) / dp_open, 0, 1)
q = Cd A_max x sqrt(2 / rho) sroot(p_in - p_out, dp_lam)     (in -> out)
```

So it is a check valve from `in` to `out` while the pilot port `X` is low, and once
`k_pilot p_X > p_crack + (p_out - p_in)` it is opened and passes flow in both directions
(load lowering). The pilot port takes no flow."#,
    ports: &[
        port("in", H, "inlet of the free direction"),
        port("out", H, "outlet (load side)"),
        port("X", H, "pilot port (no flow)"),
    ],
    params: &[
        CD,
        pd(
            "A_max",
            "m^2",
            D::AREA,
            None,
            "flow area when fully open (> 0)",
        ),
        pd(
            "p_crack",
            "Pa",
            D::PRESSURE,
            Some("0.5 bar"),
            "cracking pressure (>= 0)",
        ),
        pd(
            "dp_open",
            "Pa",
            D::PRESSURE,
            Some("1 bar"),
            "pressure from cracking to full opening (> 0)",
        ),
        pd(
            "k_pilot",
            "1",
            D::NONE,
            Some("3"),
            "pilot area ratio (pilot piston / seat) (>= 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[
        sig(
            "q",
            "m^3/s",
            "flow from in to out (negative when piloted open backwards)",
        ),
        sig("x", "1", "relative opening 0..1"),
    ],
    uses_fluid: true,
    expand: expand_pilot_check,
};

fn expand_pilot_check(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &["A_max", "dp_open", "dp_lam"],
        &["p_crack", "Cd", "k_pilot"],
    )?;
    ports(ex, &["in", "out", "X"]);
    let x = format!(
        "clamp(({} - {} + {} * {} - {}) / {}, 0, 1)",
        ex.q("in.e"),
        ex.q("out.e"),
        ex.p("k_pilot"),
        ex.q("X.e"),
        ex.p("p_crack"),
        ex.p("dp_open")
    );
    ex.output("x", &x);
    let law = orifice(ex, &format!("{} * {}", ex.p("A_max"), ex.q("x")));
    path(ex, "io", "in", "out", &law);
    let q = ex.q("q_io");
    ex.output("q", &q);
    Ok(())
}

/// `valve_2_2`.
pub static VALVE_2_2: ComponentDef = ComponentDef {
    type_name: "valve_2_2",
    category: "hydraulic",
    summary: "2/2 valve (on/off or proportional): q = Cd A_max clamp(u, 0, 1) sqrt(2/rho) sroot(p_a - p_b)",
    doc: "A 2/2 (two ports, two positions) valve, on/off or proportional: the command \
`u` (0 closed .. 1 open, clamped) scales the flow area linearly (Merritt 1967, section \
3.2): `q = Cd A_max clamp(u, 0, 1) sqrt(2 / rho) sroot(p_a - p_b, dp_lam)`, flow in both \
directions. For a normally-open valve give `u = \"1 - cmd\"`.",
    ports: &[
        port("a", H, "port a (flow positive from a to b)"),
        port("b", H, "port b"),
    ],
    params: &[
        CD,
        pd("A_max", "m^2", D::AREA, None, "flow area when fully open (> 0)"),
        DP_LAM,
    ],
    inputs: &[sig("u", "1", "opening command 0..1 (required)")],
    outputs: &[sig("q", "m^3/s", "flow from a to b")],
    uses_fluid: true,
    expand: expand_22,
};

fn expand_22(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["A_max", "dp_lam"], &["Cd"])?;
    let u = ex.input("u")?;
    ports(ex, &["a", "b"]);
    let law = orifice(ex, &format!("{} * clamp({u}, 0, 1)", ex.p("A_max")));
    path(ex, "ab", "a", "b", &law);
    let q = ex.q("q_ab");
    ex.output("q", &q);
    Ok(())
}

/// `valve_3_2`.
pub static VALVE_3_2: ComponentDef = ComponentDef {
    type_name: "valve_3_2",
    category: "hydraulic",
    summary: "3/2 valve: u = 1 connects P to A, u = 0 connects A to T (proportional between)",
    doc: r#"A 3/2 valve (ports P, A, T; two positions), proportional between its positions:
with `s = clamp(u, 0, 1)`

```text
q_PA = Cd A_max s       sqrt(2/rho) sroot(p_P - p_A, dp_lam)
q_AT = Cd A_max (1 - s) sqrt(2/rho) sroot(p_A - p_T, dp_lam)
```

(Merritt 1967, section 3.2, one metering orifice per path, areas linear in the stroke).
At `u = 0.5` both paths are half open (an open-centre transition)."#,
    ports: &[
        port("P", H, "supply"),
        port("A", H, "work port"),
        port("T", H, "tank"),
    ],
    params: &[
        CD,
        pd(
            "A_max",
            "m^2",
            D::AREA,
            None,
            "flow area of a fully open path (> 0)",
        ),
        DP_LAM,
    ],
    inputs: &[sig("u", "1", "command 0 (A to T) .. 1 (P to A) (required)")],
    outputs: &[
        sig("q_PA", "m^3/s", "flow P to A"),
        sig("q_AT", "m^3/s", "flow A to T"),
        sig("q_A", "m^3/s", "flow out of the valve at A: q_PA - q_AT"),
    ],
    uses_fluid: true,
    expand: expand_32,
};

fn expand_32(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["A_max", "dp_lam"], &["Cd"])?;
    let u = ex.input("u")?;
    ports(ex, &["P", "A", "T"]);
    ex.output("s", &format!("clamp({u}, 0, 1)"));
    let s = ex.q("s");
    let a = ex.p("A_max");
    let l1 = orifice(ex, &format!("{a} * {s}"));
    path(ex, "PA", "P", "A", &l1);
    let l2 = orifice(ex, &format!("{a} * (1 - {s})"));
    path(ex, "AT", "A", "T", &l2);
    let qa = format!("{} - {}", ex.q("q_PA"), ex.q("q_AT"));
    ex.output("q_A", &qa);
    Ok(())
}

/// `relief_valve_poppet`.
pub static RELIEF_VALVE_POPPET: ComponentDef = ComponentDef {
    type_name: "relief_valve_poppet",
    category: "hydraulic",
    summary: "direct-acting relief valve with poppet dynamics (mass, spring, damping, seat)",
    doc: r#"A direct-acting poppet relief valve from `in` to `out` with the poppet's
dynamics (Merritt 1967, section 3.10; Manring 2005, section 4.6). The pressure drop acts
on the seat area `A_s = pi d^2 / 4` against the spring (preload set by the cracking
pressure, `F_0 = p_crack A_s`), a viscous damper and the seat:

```text
m_p x'' = (p_in - p_out) A_s - F_0 - k x - c x' + F_seat
F_seat = k_seat max(-x, 0) - c_seat x' (while x < 0)      (penalty seat at x = 0)
q = Cd pi d max(x, 0) sqrt(2 / rho) sroot(p_in - p_out, dp_lam)
```

The flow area is the curtain area `pi d x` of a flat poppet. At rest above cracking,
`x = ((p_in - p_out) - p_crack) A_s / k`. The flow forces and the poppet's displaced
volume are neglected. Starts closed on its seat (`x = 0`)."#,
    ports: &[
        port("in", H, "protected side (flow positive from in to out)"),
        port("out", H, "discharge side"),
    ],
    params: &[
        CD,
        pd("d", "m", D::LENGTH, Some("5 mm"), "seat diameter (> 0)"),
        pd(
            "p_crack",
            "Pa",
            D::PRESSURE,
            Some("100 bar"),
            "cracking pressure (>= 0)",
        ),
        pd(
            "k",
            "N/m",
            D::STIFFNESS,
            Some("5e4 N/m"),
            "spring stiffness (> 0)",
        ),
        pd("m_p", "kg", D::MASS, Some("0.01 kg"), "poppet mass (> 0)"),
        pd(
            "c",
            "N s/m",
            D::DAMPING,
            Some("20 N*s/m"),
            "poppet damping (>= 0)",
        ),
        pd(
            "k_seat",
            "N/m",
            D::STIFFNESS,
            Some("1e7 N/m"),
            "seat contact stiffness (>= 0)",
        ),
        pd(
            "c_seat",
            "N s/m",
            D::DAMPING,
            Some("100 N*s/m"),
            "seat contact damping (>= 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[
        sig("x", "m", "poppet lift (negative: pressed into the seat)"),
        sig("v", "m/s", "poppet velocity"),
        sig("q", "m^3/s", "flow from in to out"),
    ],
    uses_fluid: true,
    expand: expand_relief_poppet,
};

fn expand_relief_poppet(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &["d", "k", "m_p", "dp_lam"],
        &["p_crack", "c", "k_seat", "c_seat", "Cd"],
    )?;
    ports(ex, &["in", "out"]);
    ex.derived("A_s", &format!("0.25 * pi * {}^2", ex.p("d")));
    let (x, v) = (ex.q("x"), ex.q("v"));
    let dp = format!("({} - {})", ex.q("in.e"), ex.q("out.e"));
    let force = format!(
        "({dp} - {pc}) * {a} - {k} * {x} - {c} * {v} + if({x} < 0, -{ks} * {x} - {cs} * {v}, 0)",
        pc = ex.p("p_crack"),
        a = ex.p("A_s"),
        k = ex.p("k"),
        c = ex.p("c"),
        ks = ex.p("k_seat"),
        cs = ex.p("c_seat"),
    );
    ex.block(
        "v",
        "integrator",
        &[
            ("input", format!("({force}) / {}", ex.p("m_p"))),
            ("x0", "0".into()),
        ],
    );
    ex.block("x", "integrator", &[("input", v), ("x0", "0".into())]);
    let law = orifice(ex, &format!("pi * {} * max({x}, 0)", ex.p("d")));
    path(ex, "io", "in", "out", &law);
    let q = ex.q("q_io");
    ex.output("q", &q);
    Ok(())
}

/// `pressure_reducing_valve`.
pub static PRESSURE_REDUCING_VALVE: ComponentDef = ComponentDef {
    type_name: "pressure_reducing_valve",
    category: "hydraulic",
    summary: "direct-acting pressure-reducing valve: throttles in -> out to hold p_out near p_set",
    doc: r#"A direct-acting pressure-reducing valve (normally open; Manring 2005, section
4.7), static: the outlet pressure acts on the spool against the spring, and the spool
closes the inlet path as `p_out` approaches the set pressure:

```text
x = clamp((p_set - p_out) / dp_band, 0, 1)       (relative opening)
q = Cd A_max x sqrt(2 / rho) sroot(p_in - p_out, dp_lam)
```

So the valve is fully open while `p_out <= p_set - dp_band` and closed at `p_out >=
p_set`; in between it regulates with the droop `dp_band` (the proportional band of the
spring). Pressures relative to the tank (no drain port modelled)."#,
    ports: &[
        port("in", H, "inlet (supply)"),
        port("out", H, "regulated outlet"),
    ],
    params: &[
        CD,
        pd(
            "A_max",
            "m^2",
            D::AREA,
            None,
            "flow area when fully open (> 0)",
        ),
        pd(
            "p_set",
            "Pa",
            D::PRESSURE,
            None,
            "outlet pressure at which the valve closes",
        ),
        pd(
            "dp_band",
            "Pa",
            D::PRESSURE,
            Some("5 bar"),
            "proportional band (> 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[
        sig("q", "m^3/s", "flow from in to out"),
        sig("x", "1", "relative opening"),
    ],
    uses_fluid: true,
    expand: expand_prv,
};

fn expand_prv(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["A_max", "dp_band", "dp_lam"], &["Cd"])?;
    ports(ex, &["in", "out"]);
    let x = format!(
        "clamp(({} - {}) / {}, 0, 1)",
        ex.p("p_set"),
        ex.q("out.e"),
        ex.p("dp_band")
    );
    ex.output("x", &x);
    let law = orifice(ex, &format!("{} * {}", ex.p("A_max"), ex.q("x")));
    path(ex, "io", "in", "out", &law);
    let q = ex.q("q_io");
    ex.output("q", &q);
    Ok(())
}

/// `flow_control_valve`.
pub static FLOW_CONTROL_VALVE: ComponentDef = ComponentDef {
    type_name: "flow_control_valve",
    category: "hydraulic",
    summary: "pressure-compensated flow control: q = Q_set above dp_c, orifice-like below",
    doc: r#"A two-way pressure-compensated flow-control valve (Manring 2005, section 4.8;
the compensator holds the drop across the metering orifice at `dp_c`), static:

```text
q = Q_set clamp(sroot(p_in - p_out, dp_lam) / sqrt(dp_c), -1, 1)
```

Above the compensator pressure `dp_c` the flow is `Q_set` whatever the load; below it
the compensator is wide open and the metering orifice alone passes
`Q_set sqrt(dp / dp_c)`. Reverse flow is limited the same way (give a `check_valve` in
parallel for free reverse flow)."#,
    ports: &[
        port("in", H, "inlet (flow positive from in to out)"),
        port("out", H, "outlet"),
    ],
    params: &[
        pd("Q_set", "m^3/s", D::VOLUME_FLOW, None, "set flow (>= 0)"),
        pd(
            "dp_c",
            "Pa",
            D::PRESSURE,
            Some("5 bar"),
            "compensator pressure drop (> 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[sig("q", "m^3/s", "flow from in to out")],
    uses_fluid: false,
    expand: expand_fcv,
};

fn expand_fcv(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["dp_c", "dp_lam"], &["Q_set"])?;
    ports(ex, &["in", "out"]);
    let law = format!(
        "{} * clamp(sroot(e, {}) / sqrt({}), -1, 1)",
        ex.p("Q_set"),
        ex.p("dp_lam"),
        ex.p("dp_c")
    );
    path(ex, "io", "in", "out", &law);
    let q = ex.q("q_io");
    ex.output("q", &q);
    Ok(())
}

/// `shuttle_valve`.
pub static SHUTTLE_VALVE: ComponentDef = ComponentDef {
    type_name: "shuttle_valve",
    category: "hydraulic",
    summary: "shuttle valve: the outlet C connects to the higher of A and B",
    doc: r#"A shuttle (OR) valve: the ball moves towards the lower of the inlets `A`, `B`
and connects the outlet `C` to the higher one (the load-sensing selector of Manring
2005, section 4.9), with a smooth switch over `dp_sw`:

```text
s    = clamp((p_A - p_B) / dp_sw, -1, 1)
q_AC = Cd A_max (1 + s) / 2 sqrt(2/rho) sroot(p_A - p_C, dp_lam)
q_BC = Cd A_max (1 - s) / 2 sqrt(2/rho) sroot(p_B - p_C, dp_lam)
```"#,
    ports: &[
        port("A", H, "inlet A"),
        port("B", H, "inlet B"),
        port("C", H, "outlet (the higher of A and B)"),
    ],
    params: &[
        CD,
        pd(
            "A_max",
            "m^2",
            D::AREA,
            Some("10 mm^2"),
            "flow area of an open seat (> 0)",
        ),
        pd(
            "dp_sw",
            "Pa",
            D::PRESSURE,
            Some("0.5 bar"),
            "pressure difference of the full switch (> 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[
        sig("q_AC", "m^3/s", "flow A to C"),
        sig("q_BC", "m^3/s", "flow B to C"),
    ],
    uses_fluid: true,
    expand: expand_shuttle,
};

fn expand_shuttle(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["A_max", "dp_sw", "dp_lam"], &["Cd"])?;
    ports(ex, &["A", "B", "C"]);
    let s = format!(
        "clamp(({} - {}) / {}, -1, 1)",
        ex.q("A.e"),
        ex.q("B.e"),
        ex.p("dp_sw")
    );
    ex.output("s", &s);
    let s = ex.q("s");
    let a = ex.p("A_max");
    let l1 = orifice(ex, &format!("{a} * (1 + {s}) / 2"));
    path(ex, "AC", "A", "C", &l1);
    let l2 = orifice(ex, &format!("{a} * (1 - {s}) / 2"));
    path(ex, "BC", "B", "C", &l2);
    Ok(())
}
