//! `counterbalance_valve`: a pilot-assisted relief path from the load, with a free-flow
//! check in the other direction.

use super::valves::{orifice, path, ports, CD, DP_LAM};
use crate::components::parts::{check_signs, pd, port, sig};
use crate::components::ComponentDef;
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const H: Domain = Domain::Hydraulic;

/// `counterbalance_valve`.
pub static COUNTERBALANCE_VALVE: ComponentDef = ComponentDef {
    type_name: "counterbalance_valve",
    category: "hydraulic",
    summary: "counterbalance valve: holds the load until p_load + k_pilot p_X exceeds p_set; free flow into the load",
    doc: r#"A counterbalance (over-centre) valve between a cylinder chamber (`load`) and
its directional valve (`valve`), piloted by the opposite line (`X`) (Manring,
*Hydraulic Control Systems*, 2005, section 4.6, the pilot-assisted relief valve; the
static characteristic, the poppet's force balance solved for the opening). The load
pressure and the pilot pressure, on the area ratio `k_pilot`, open the relief path
against the spring set to `p_set`; a check valve in parallel lets the flow into the
load pass freely:

```text
x   = clamp((p_load - p_valve + k_pilot p_X - p_set) / dp_open, 0, 1)
q_r = Cd A_max x sqrt(2 / rho) sroot(p_load - p_valve, dp_lam)          (load -> valve)
x_c = clamp((p_valve - p_load - p_check) / dp_check, 0, 1)
q_c = Cd A_check x_c sqrt(2 / rho) sroot(p_valve - p_load, dp_lam)      (valve -> load)
```

So with `p_X` low the valve holds the load up to `p_set` (as a relief valve), and
lowering the load needs the pilot pressure `p_X > (p_set - (p_load - p_valve)) / k_pilot`:
the load cannot run away ahead of the pump. The pilot port takes no flow; the spring
chamber is vented to the `valve` port."#,
    ports: &[
        port("load", H, "the load side (cylinder chamber)"),
        port("valve", H, "the directional-valve side"),
        port("X", H, "pilot port (the opposite line; no flow)"),
    ],
    params: &[
        CD,
        pd(
            "A_max",
            "m^2",
            D::AREA,
            None,
            "flow area of the relief path when fully open (> 0)",
        ),
        pd(
            "p_set",
            "Pa",
            D::PRESSURE,
            None,
            "spring setting: opening pressure without pilot (> 0)",
        ),
        pd(
            "k_pilot",
            "1",
            D::NONE,
            Some("3"),
            "pilot area ratio (pilot area / seat area) (>= 0)",
        ),
        pd(
            "dp_open",
            "Pa",
            D::PRESSURE,
            Some("10 bar"),
            "pressure rise from opening to full opening (> 0)",
        ),
        pd(
            "A_check",
            "m^2",
            D::AREA,
            Some("A_max"),
            "flow area of the check path when fully open (> 0)",
        ),
        pd(
            "p_check",
            "Pa",
            D::PRESSURE,
            Some("0.5 bar"),
            "cracking pressure of the check path (>= 0)",
        ),
        pd(
            "dp_check",
            "Pa",
            D::PRESSURE,
            Some("1 bar"),
            "pressure rise from cracking to full opening of the check path (> 0)",
        ),
        DP_LAM,
    ],
    inputs: &[],
    outputs: &[
        sig("q", "m^3/s", "flow from load to valve (q_r - q_c)"),
        sig("q_r", "m^3/s", "flow of the relief path, load to valve"),
        sig("q_c", "m^3/s", "flow of the check path, valve to load"),
        sig("x", "1", "relative opening of the relief path"),
        sig("x_c", "1", "relative opening of the check path"),
    ],
    uses_fluid: true,
    expand: |ex| {
        check_signs(
            ex,
            &["A_max", "p_set", "dp_open", "A_check", "dp_check", "dp_lam"],
            &["k_pilot", "p_check", "Cd"],
        )?;
        ports(ex, &["load", "valve", "X"]);
        let (pl, pv, px) = (ex.q("load.e"), ex.q("valve.e"), ex.q("X.e"));
        let x = format!(
            "clamp(({pl} - {pv} + {} * {px} - {}) / {}, 0, 1)",
            ex.p("k_pilot"),
            ex.p("p_set"),
            ex.p("dp_open")
        );
        ex.output("x", &x);
        let xc = format!(
            "clamp(({pv} - {pl} - {}) / {}, 0, 1)",
            ex.p("p_check"),
            ex.p("dp_check")
        );
        ex.output("x_c", &xc);
        let law = orifice(ex, &format!("{} * {}", ex.p("A_max"), ex.q("x")));
        path(ex, "r", "load", "valve", &law);
        let law = orifice(ex, &format!("{} * {}", ex.p("A_check"), ex.q("x_c")));
        path(ex, "c", "valve", "load", &law);
        let q = format!("{} - {}", ex.q("q_r"), ex.q("q_c"));
        ex.output("q", &q);
        Ok::<(), ModelError>(())
    },
};
