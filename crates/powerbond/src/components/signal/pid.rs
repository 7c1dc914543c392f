//! Feedforward PID position controller with filtered derivatives, output limit and
//! anti-windup (the feedforward PID of Arvani et al. 2011, section 3, after Caputo 1996).

use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::spec::ModelError;
use crate::units::Dimension;

const PER_M: Dimension = Dimension::new(-1, 0, 0, 0, 0, 0, 0);
const PER_M_S: Dimension = Dimension::new(-1, 0, -1, 0, 0, 0, 0);
const S_PER_M: Dimension = Dimension::new(-1, 0, 1, 0, 0, 0, 0);
const S2_PER_M: Dimension = Dimension::new(-1, 0, 2, 0, 0, 0, 0);

/// `pid`: feedforward PID, `u = clamp(K_p e + K_i int(e) + K_d e_dot_f + K_v r_dot + K_a
/// r_ddot, u_min, u_max)`.
pub static PID: ComponentDef = ComponentDef {
    type_name: "pid",
    category: "signal",
    summary: "PID with filtered derivative, output limit, anti-windup and optional velocity/acceleration feedforward (off by default)",
    doc: r#"Position controller of the shaker: the feedforward PID of Arvani et al. (2011),
section 3, after Caputo (1996). With the reference `r` and the measurement `y` (both in m):

```text
e        = r - y
u_raw    = K_p e + K_i integral + K_d e_dot_f + K_v r_dot_f + K_a r_ddot_f
u        = clamp(u_raw, u_min, u_max)
```

**Filtered derivatives.** `e_dot_f` is `e` through `s / (T_f s + 1)`: a first-order state
`z_e' = (e - z_e) / T_f` and `e_dot_f = (e - z_e) / T_f`. The velocity feedforward
`r_dot_f` is `r` through the same filter (state `z_r`), and `r_ddot_f` is `r_dot_f` through
it once more (state `z_rd`). A ramp `r = a t` gives `r_dot_f = a (1 - exp(-t / T_f))`; a sine
of angular frequency w gives `r_dot` scaled by `1 / sqrt(1 + (w T_f)^2)` and delayed by the
phase `atan(w T_f)`.

**Exact derivatives.** When the optional inputs `r_dot` (m/s) and `r_ddot` (m/s^2) are given
(a reference generator's outputs, e.g. `reference_sine`), they replace the filtered ones:
`r_dot_f = r_dot`, `r_ddot_f = r_ddot`. With only `r_dot` given, `r_ddot_f` is `r_dot`
through the filter.

**Initial filter states.** Expressions of signals cannot be evaluated when the model is
built, so the filter states start from parameters: `z_e(0) = r0 - y0`, `z_r(0) = r0`,
`z_rd(0) = rd0`. When `r0`, `y0` (and `rd0`, the initial reference velocity) equal the
initial values of `r`, `y` (and of the velocity fed to the second filter), every filtered
derivative starts at 0 and a constant input gives zero derivative output from t = 0.
Otherwise the derivative terms start with a decaying kick of time constant `T_f`.

**Anti-windup** (conditional integration): the integrator stops while the output saturates
in the direction of the error,

```text
integral' = 0   if (u_raw > u_max and e > 0) or (u_raw < u_min and e < 0)
integral' = e   otherwise
```

written `if(u_raw > u_max, min(e, 0), if(u_raw < u_min, max(e, 0), e))`. Setting
`anti_windup = 0` integrates `e` always (for comparison). `integral(0) = 0`.

**Defaults**: K_p = 40 1/m, K_i = 0, K_d = 0, limits -1..1 (the normalised valve
command), and **no feedforward** (K_v = 0, K_a = 0): a plain PID unless asked. The shaker
models ask for the velocity feedforward explicitly (`K_v = "2.5 s/m"` in
examples/shaker/models/*.toml; the paper does not give its gains, so they are *assumed*).
For a plain P, PI or PID without the filters and feedforward inputs, see `p_controller`,
`pi_controller` and `pid_controller`. Further assumptions not in the paper:
the derivative filter time constant T_f = 2 ms, the conditional-integration anti-windup
rule, and the use of one filter time constant for the error and the reference derivatives.

Outputs: `u`, `u_raw`, `e`, `e_dot_f`, `r_dot_f`, `r_ddot_f`, `integral`."#,
    ports: &[],
    params: &[
        ParamDef {
            name: "K_p",
            unit: "1/m",
            dim: PER_M,
            default: Some("40 1/m"),
            description: "proportional gain",
        },
        ParamDef {
            name: "K_i",
            unit: "1/(m s)",
            dim: PER_M_S,
            default: Some("0 1/(m*s)"),
            description: "integral gain",
        },
        ParamDef {
            name: "K_d",
            unit: "s/m",
            dim: S_PER_M,
            default: Some("0 s/m"),
            description: "derivative gain (on the filtered error derivative)",
        },
        ParamDef {
            name: "T_f",
            unit: "s",
            dim: Dimension::TIME,
            default: Some("0.002 s"),
            description: "time constant of the derivative filters s/(T_f s + 1) (assumed)",
        },
        ParamDef {
            name: "K_v",
            unit: "s/m",
            dim: S_PER_M,
            default: Some("0 s/m"),
            description: "velocity feedforward gain (0: none unless asked)",
        },
        ParamDef {
            name: "K_a",
            unit: "s^2/m",
            dim: S2_PER_M,
            default: Some("0 s^2/m"),
            description: "acceleration feedforward gain",
        },
        ParamDef {
            name: "u_min",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("-1"),
            description: "lower output limit",
        },
        ParamDef {
            name: "u_max",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1"),
            description: "upper output limit",
        },
        ParamDef {
            name: "anti_windup",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1"),
            description: "1: conditional integration while saturated; 0: always integrate",
        },
        ParamDef {
            name: "r0",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0 m"),
            description: "initial reference (starts the filters at rest)",
        },
        ParamDef {
            name: "y0",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0 m"),
            description: "initial measurement (starts the error filter at rest)",
        },
        ParamDef {
            name: "rd0",
            unit: "m/s",
            dim: Dimension::VELOCITY,
            default: Some("0 m/s"),
            description: "initial reference velocity (starts the second reference filter at rest)",
        },
    ],
    inputs: &[
        SignalDef {
            name: "r",
            unit: "m",
            description: "reference position (required)",
        },
        SignalDef {
            name: "y",
            unit: "m",
            description: "measured position (required)",
        },
        SignalDef {
            name: "r_dot",
            unit: "m/s",
            description: "exact reference velocity (optional; replaces the filtered one)",
        },
        SignalDef {
            name: "r_ddot",
            unit: "m/s^2",
            description: "exact reference acceleration (optional; replaces the filtered one)",
        },
    ],
    outputs: &[
        SignalDef {
            name: "u",
            unit: "1",
            description: "limited control signal",
        },
        SignalDef {
            name: "u_raw",
            unit: "1",
            description: "control signal before the limit",
        },
        SignalDef {
            name: "e",
            unit: "m",
            description: "error r - y",
        },
        SignalDef {
            name: "e_dot_f",
            unit: "m/s",
            description: "filtered error derivative",
        },
        SignalDef {
            name: "r_dot_f",
            unit: "m/s",
            description: "reference velocity used by the feedforward (filtered or exact)",
        },
        SignalDef {
            name: "r_ddot_f",
            unit: "m/s^2",
            description: "reference acceleration used by the feedforward (filtered or exact)",
        },
        SignalDef {
            name: "integral",
            unit: "m s",
            description: "integral of the error (with anti-windup)",
        },
    ],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let r = ex.input("r")?;
    let y = ex.input("y")?;
    let r_dot = if ex.has_input("r_dot") {
        Some(ex.input("r_dot")?)
    } else {
        None
    };
    let r_ddot = if ex.has_input("r_ddot") {
        Some(ex.input("r_ddot")?)
    } else {
        None
    };
    let tf = ex.p("T_f");

    // Error and its filtered derivative.
    ex.output("e", &format!("{r} - {y}"));
    let e = ex.q("e");
    ex.block(
        "z_e",
        "first_order",
        &[
            ("input", e.clone()),
            ("tau", tf.clone()),
            ("x0", format!("{} - {}", ex.p("r0"), ex.p("y0"))),
        ],
    );
    ex.output("e_dot_f", &format!("({e} - {}) / {tf}", ex.q("z_e")));

    // Reference velocity: exact or filtered.
    match r_dot {
        Some(rd) => ex.output("r_dot_f", &rd),
        None => {
            ex.block(
                "z_r",
                "first_order",
                &[
                    ("input", r.clone()),
                    ("tau", tf.clone()),
                    ("x0", ex.p("r0")),
                ],
            );
            ex.output("r_dot_f", &format!("({r} - {}) / {tf}", ex.q("z_r")));
        }
    }
    let rdf = ex.q("r_dot_f");
    // Reference acceleration: exact or the velocity through the filter.
    match r_ddot {
        Some(rdd) => ex.output("r_ddot_f", &rdd),
        None => {
            ex.block(
                "z_rd",
                "first_order",
                &[
                    ("input", rdf.clone()),
                    ("tau", tf.clone()),
                    ("x0", ex.p("rd0")),
                ],
            );
            ex.output("r_ddot_f", &format!("({rdf} - {}) / {tf}", ex.q("z_rd")));
        }
    }

    // Control law before and after the limit.
    let integral = ex.q("integral");
    let u_raw = format!(
        "{} * {e} + {} * {integral} + {} * {} + {} * {rdf} + {} * {}",
        ex.p("K_p"),
        ex.p("K_i"),
        ex.p("K_d"),
        ex.q("e_dot_f"),
        ex.p("K_v"),
        ex.p("K_a"),
        ex.q("r_ddot_f"),
    );
    ex.output("u_raw", &u_raw);
    let ur = ex.q("u_raw");
    let (lo, hi) = (ex.p("u_min"), ex.p("u_max"));
    ex.output("u", &format!("clamp({ur}, {lo}, {hi})"));

    // Integral with conditional integration (anti-windup).
    let rate = format!(
        "if({aw} > 0.5, if({ur} > {hi}, min({e}, 0), if({ur} < {lo}, max({e}, 0), {e})), {e})",
        aw = ex.p("anti_windup")
    );
    ex.block(
        "integral",
        "integrator",
        &[("input", rate), ("x0", "0".to_string())],
    );
    Ok(())
}
