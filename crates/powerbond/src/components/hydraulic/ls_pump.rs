//! `ls_pump`: a load-sensing variable pump (pressure-compensated with an LS margin).

use super::machines::{machine, DISP, LOSSES, OUTS, PORTS};
use crate::components::parts::{check_signs, pd, port};
use crate::components::{ComponentDef, Expansion, ParamDef, PortDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension as D;

const LS_PORTS: [PortDef; 4] = [
    PORTS[0],
    PORTS[1],
    PORTS[2],
    port(
        "LS",
        Domain::Hydraulic,
        "load-sensing port: the highest load pressure (takes no flow)",
    ),
];

const OWN: [ParamDef; 12] = [
    pd(
        "D_max",
        "m^3/rad",
        DISP,
        None,
        "largest displacement per radian (> 0)",
    ),
    pd(
        "dp_margin",
        "Pa",
        D::PRESSURE,
        Some("20 bar"),
        "load-sensing margin: the delivery pressure held above p_LS",
    ),
    pd(
        "r_p",
        "Pa s/m^3",
        D::HYD_RESISTANCE,
        Some("1e9 Pa*s/m^3"),
        "static characteristic of the regulator: pressure error per flow (> 0)",
    ),
    pd(
        "l_p",
        "Pa s^2/m^3",
        D::HYD_INERTANCE,
        Some("7e7 Pa*s^2/m^3"),
        "regulator inductance at p_nom and w_nom (> 0)",
    ),
    pd(
        "omega_1",
        "rad/s",
        D::FREQUENCY,
        Some("200 rad/s"),
        "lead frequency of the regulator (> 0)",
    ),
    pd(
        "tau_v",
        "s",
        D::TIME,
        Some("1 ms"),
        "time constant of the control valve (> 0)",
    ),
    pd(
        "t_up",
        "s",
        D::TIME,
        Some("0.39 s"),
        "time from zero to full displacement at p_nom, the fastest (> 0)",
    ),
    pd(
        "t_down",
        "s",
        D::TIME,
        Some("0.35 s"),
        "time from full to zero displacement at p_nom, the fastest (> 0)",
    ),
    pd(
        "p_nom",
        "Pa",
        D::PRESSURE,
        Some("70 bar"),
        "nominal pressure of l_p and of the rate limits (> 0)",
    ),
    pd(
        "w_nom",
        "rad/s",
        D::ANGULAR_VELOCITY,
        Some("125 rad/s"),
        "nominal speed of l_p (> 0)",
    ),
    pd(
        "p_atm",
        "Pa",
        D::PRESSURE,
        Some("1 bar"),
        "absolute pressure of gauge zero (l_p scales with the absolute pressure) (> 0)",
    ),
    pd(
        "eps0",
        "1",
        D::NONE,
        Some("0"),
        "initial displacement fraction 0..1",
    ),
];

const PARAMS: [ParamDef; 16] = {
    let mut out = [OWN[0]; 16];
    let mut i = 0;
    while i < 12 {
        out[i] = OWN[i];
        i += 1;
    }
    while i < 16 {
        out[i] = LOSSES[i - 12];
        i += 1;
    }
    out
};

/// `ls_pump`.
pub static LS_PUMP: ComponentDef = ComponentDef {
    type_name: "ls_pump",
    category: "hydraulic",
    summary: "load-sensing variable pump: holds p_out at p_LS + dp_margin (regulator with lead, lag, rate limits)",
    doc: r#"A load-sensing variable-displacement pump (Manring, *Hydraulic Control
Systems*, 2005, section 7.7): its regulator sets the displacement so that the delivery
pressure stays a margin `dp_margin` above the load-sensing pressure `p_LS` (the highest
load pressure, brought by a shuttle-valve network from the `valve_4_3_ls` valves). The
regulator is Krus's model as in Hopsan's `HydraulicPressureControlledPump` (Hopsan/hopsan,
Apache-2.0; written there as a bilinear discretisation, here as the continuous ODE it
discretises): the pressure error drives a regulator flow `z` through an inductance and
the static characteristic `r_p`, with a lead at `omega_1`, and the control valve
follows with the lag `tau_v`:

```text
e        = p_LS + dp_margin - p_out
l        = l_p sqrt(p_nom / max(p_out + p_atm, 1 Pa)) w_nom / max(|w|, w_reg)
l z'     = e - r_p z,  z(0) = 0                          (m^3/s)
q_c      = z + z' / omega_1                              (flow command)
q_full   = D_max max(|w|, w_reg)
tau_v eps' = q_c / q_full - eps,  limited to  -r_dn <= eps' <= r_up,  0 <= eps <= 1
r_up     = sqrt(max(|p_out|, 1 bar) / p_nom) / t_up,  r_dn = the same with t_down
q        = eps D_max w - C_leak (p_out - p_in)
```

In words: `q = (1 + s/omega_1) / ((l s + r_p)(1 + tau_v s)) e` at a constant speed, a
proportional regulator of droop `r_p` (1 bar of error per `1e5 / r_p` m^3/s) whose
inductance grows at low absolute pressure and low speed, with the displacement rate
limited as the control piston, driven by the delivery pressure, allows (the `1 bar`
floor keeps the pump able to stroke at gauge zero, where Hopsan's absolute-pressure
formula gives 1 bar). Hopsan's `t_p` and `t_m` (s) are `t_up^2` and `t_down^2` (s^2)
here: its rate `q_max sqrt(|p| / (p_nom t_p))`. At rest `q = eps D_max w = e / r_p`
(minus the leakage): the delivery pressure is `p_LS + dp_margin - r_p q`. The port `LS`
takes no flow."#,
    ports: &LS_PORTS,
    params: &PARAMS,
    inputs: &[],
    outputs: OUTS,
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(
        ex,
        &[
            "D_max", "r_p", "l_p", "omega_1", "tau_v", "t_up", "t_down", "p_nom", "w_nom", "p_atm",
        ],
        &["eps0"],
    )?;
    ex.element("LS", "0", &[("domain", "hydraulic".into())]);
    ex.port("LS", "LS");
    let (p, pls, w) = (ex.q("out.e"), ex.q("LS.e"), ex.q("S.f"));
    let wr = format!("max(abs({w}), {})", ex.p("w_reg"));
    ex.output("e", &format!("{pls} + {} - {p}", ex.p("dp_margin")));
    ex.output(
        "l",
        &format!(
            "{} * sqrt({} / max({p} + {}, 1[Pa])) * {} / {wr}",
            ex.p("l_p"),
            ex.p("p_nom"),
            ex.p("p_atm"),
            ex.p("w_nom")
        ),
    );
    let (e, l, z) = (ex.q("e"), ex.q("l"), ex.q("z"));
    ex.output("dz", &format!("({e} - {} * {z}) / {l}", ex.p("r_p")));
    let dz = ex.q("dz");
    ex.block(
        "z",
        "integrator",
        &[("input", dz.clone()), ("x0", "0".into())],
    );
    ex.output("q_c", &format!("{z} + {dz} / {}", ex.p("omega_1")));
    let eps = ex.q("eps_s");
    let root = format!("sqrt(max(abs({p}), 1e5[Pa]) / {})", ex.p("p_nom"));
    let rate = format!(
        "clamp(({} / ({} * {wr}) - {eps}) / {}, -{root} / {}, {root} / {})",
        ex.q("q_c"),
        ex.p("D_max"),
        ex.p("tau_v"),
        ex.p("t_down"),
        ex.p("t_up"),
    );
    ex.output("r", &rate);
    let r = ex.q("r");
    let limited = format!("if({eps} >= 1, min({r}, 0), if({eps} <= 0, max({r}, 0), {r}))");
    ex.block(
        "eps_s",
        "integrator",
        &[("input", limited), ("x0", ex.p("eps0"))],
    );
    ex.output("eps", &format!("clamp({eps}, 0, 1)"));
    let d = format!("{} * {}", ex.q("eps"), ex.p("D_max"));
    machine(ex, &d)
}
