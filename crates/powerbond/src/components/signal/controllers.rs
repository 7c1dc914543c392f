//! Plain P, PI and PID controllers: no feedforward, no hidden gains.

use crate::components::parts::{check_order, check_signs, pd, sig};
use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::spec::ModelError;
use crate::units::Dimension;

const N: Dimension = Dimension::NONE;

const IN: &[SignalDef] = &[
    sig("r", "any", "reference (required)"),
    sig("y", "same as r", "measurement (required)"),
];

const OUT: &[SignalDef] = &[
    sig("u", "unit of K_p times r", "limited control signal"),
    sig(
        "u_raw",
        "unit of K_p times r",
        "control signal before the limit",
    ),
    sig("e", "unit of r", "error r - y"),
    sig(
        "integral",
        "unit of r times s",
        "integral of the error (PI, PID; with anti-windup)",
    ),
    sig(
        "e_dot_f",
        "unit of r per s",
        "filtered error derivative (PID)",
    ),
];

const P_PARAMS: &[ParamDef] = &[
    pd(
        "K_p",
        "1",
        N,
        Some("1"),
        "proportional gain (units: u per unit of e)",
    ),
    pd(
        "u_min",
        "unit of u",
        N,
        Some("-1e30"),
        "lower output limit (default: none in practice)",
    ),
    pd(
        "u_max",
        "unit of u",
        N,
        Some("1e30"),
        "upper output limit (default: none in practice)",
    ),
];

const PI_PARAMS: &[ParamDef] = &[
    pd(
        "K_p",
        "1",
        N,
        Some("1"),
        "proportional gain (units: u per unit of e)",
    ),
    pd(
        "K_i",
        "1/s",
        N,
        Some("0"),
        "integral gain (units: u per unit of e and second)",
    ),
    pd(
        "u_min",
        "unit of u",
        N,
        Some("-1e30"),
        "lower output limit (default: none in practice)",
    ),
    pd(
        "u_max",
        "unit of u",
        N,
        Some("1e30"),
        "upper output limit (default: none in practice)",
    ),
    pd(
        "anti_windup",
        "1",
        N,
        Some("1"),
        "1: conditional integration while saturated; 0: always integrate",
    ),
];

const PID_PARAMS: &[ParamDef] = &[
    pd(
        "K_p",
        "1",
        N,
        Some("1"),
        "proportional gain (units: u per unit of e)",
    ),
    pd(
        "K_i",
        "1/s",
        N,
        Some("0"),
        "integral gain (units: u per unit of e and second)",
    ),
    pd(
        "K_d",
        "s",
        N,
        Some("0"),
        "derivative gain (units: u s per unit of e)",
    ),
    pd(
        "T_f",
        "s",
        Dimension::TIME,
        Some("1 ms"),
        "time constant of the derivative filter s/(T_f s + 1), > 0",
    ),
    pd(
        "e0",
        "unit of r",
        N,
        Some("0"),
        "initial error (starts the derivative filter at rest)",
    ),
    pd(
        "u_min",
        "unit of u",
        N,
        Some("-1e30"),
        "lower output limit (default: none in practice)",
    ),
    pd(
        "u_max",
        "unit of u",
        N,
        Some("1e30"),
        "upper output limit (default: none in practice)",
    ),
    pd(
        "anti_windup",
        "1",
        N,
        Some("1"),
        "1: conditional integration while saturated; 0: always integrate",
    ),
];

/// `p_controller`: `u = clamp(K_p (r - y), u_min, u_max)`.
pub static P_CONTROLLER: ComponentDef = ComponentDef {
    type_name: "p_controller",
    category: "signal",
    summary: "plain proportional controller u = clamp(K_p (r - y), u_min, u_max)",
    doc: r#"Proportional control (Ogata, *Modern Control Engineering*, chapter 5; Jelali and
Kroll, *Hydraulic Servo-systems*, 2003, section 7.2):

```text
e = r - y
u = clamp(K_p e, u_min, u_max)
```

No filter, no feedforward, no state. The gains carry the units of the loop: K_p is u per
unit of e (a bare number takes whatever dimension the loop needs). The default limits
(+-1e30) mean "no limit"."#,
    ports: &[],
    params: P_PARAMS,
    inputs: IN,
    outputs: OUT.split_at(3).0,
    uses_fluid: false,
    expand: expand_p,
};

/// `pi_controller`: PI with conditional-integration anti-windup.
pub static PI_CONTROLLER: ComponentDef = ComponentDef {
    type_name: "pi_controller",
    category: "signal",
    summary: "plain PI controller with output limit and conditional-integration anti-windup",
    doc: r#"Proportional-integral control (Ogata, *Modern Control Engineering*, chapter 8;
Jelali and Kroll 2003, section 7.2), with the output limit and the conditional
integration anti-windup of Astrom and Hagglund, *PID Controllers*, 1995, section 3.5:

```text
e         = r - y
u_raw     = K_p e + K_i integral
u         = clamp(u_raw, u_min, u_max)
integral' = 0 while u_raw > u_max and e > 0, or u_raw < u_min and e < 0; else e
integral(0) = 0
```

`anti_windup = 0` integrates always. No feedforward, no filter."#,
    ports: &[],
    params: PI_PARAMS,
    inputs: IN,
    outputs: OUT.split_at(4).0,
    uses_fluid: false,
    expand: expand_pi,
};

/// `pid_controller`: PID with filtered derivative, limit and anti-windup.
pub static PID_CONTROLLER: ComponentDef = ComponentDef {
    type_name: "pid_controller",
    category: "signal",
    summary: "plain PID controller: filtered derivative of the error, output limit, anti-windup, no feedforward",
    doc: r#"Parallel PID with a first-order filtered derivative (Astrom and Hagglund,
*PID Controllers*, 1995, sections 3.2-3.5):

```text
e         = r - y
e_dot_f   = (e - z) / T_f,  z' = (e - z) / T_f,  z(0) = e0   (e through s / (T_f s + 1))
u_raw     = K_p e + K_i integral + K_d e_dot_f
u         = clamp(u_raw, u_min, u_max)
integral' = e, or 0 while saturated in the direction of e (anti_windup = 1)
```

With `e0` equal to the initial error the derivative starts at rest; otherwise it starts
with a kick decaying with `T_f`. Unlike `pid` (the shaker's controller) it has no
reference feedforward inputs at all."#,
    ports: &[],
    params: PID_PARAMS,
    inputs: IN,
    outputs: OUT,
    uses_fluid: false,
    expand: expand_pid,
};

fn error_and_limits(ex: &mut Expansion<'_>) -> Result<String, ModelError> {
    check_order(ex, "u_min", "u_max")?;
    let r = ex.input("r")?;
    let y = ex.input("y")?;
    ex.output("e", &format!("{r} - {y}"));
    Ok(ex.q("e"))
}

fn limit(ex: &mut Expansion<'_>, u_raw: &str) {
    ex.output("u_raw", u_raw);
    let ur = ex.q("u_raw");
    let (lo, hi) = (ex.p("u_min"), ex.p("u_max"));
    ex.output("u", &format!("clamp({ur}, {lo}, {hi})"));
}

fn integral(ex: &mut Expansion<'_>, e: &str) {
    let ur = ex.q("u_raw");
    let (lo, hi) = (ex.p("u_min"), ex.p("u_max"));
    let rate = format!(
        "if({aw} > 0.5, if({ur} > {hi}, min({e}, 0), if({ur} < {lo}, max({e}, 0), {e})), {e})",
        aw = ex.p("anti_windup")
    );
    ex.block(
        "integral",
        "integrator",
        &[("input", rate), ("x0", "0".into())],
    );
}

fn expand_p(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let e = error_and_limits(ex)?;
    let u = format!("{} * {e}", ex.p("K_p"));
    limit(ex, &u);
    Ok(())
}

fn expand_pi(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let e = error_and_limits(ex)?;
    let u = format!(
        "{} * {e} + {} * {}",
        ex.p("K_p"),
        ex.p("K_i"),
        ex.q("integral")
    );
    limit(ex, &u);
    integral(ex, &e);
    Ok(())
}

fn expand_pid(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["T_f"], &[])?;
    let e = error_and_limits(ex)?;
    let tf = ex.p("T_f");
    ex.block(
        "z",
        "first_order",
        &[
            ("input", e.clone()),
            ("tau", tf.clone()),
            ("x0", ex.p("e0")),
        ],
    );
    ex.output("e_dot_f", &format!("({e} - {}) / {tf}", ex.q("z")));
    let u = format!(
        "{} * {e} + {} * {} + {} * {}",
        ex.p("K_p"),
        ex.p("K_i"),
        ex.q("integral"),
        ex.p("K_d"),
        ex.q("e_dot_f")
    );
    limit(ex, &u);
    integral(ex, &e);
    Ok(())
}
