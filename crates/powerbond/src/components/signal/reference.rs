//! Reference generators with exact time derivatives (for the controller feedforward).

use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::model::ModelError;
use crate::units::Dimension;

const OUTPUTS: &[SignalDef] = &[
    SignalDef {
        name: "r",
        unit: "m",
        description: "reference",
    },
    SignalDef {
        name: "r_dot",
        unit: "m/s",
        description: "exact first time derivative of r",
    },
    SignalDef {
        name: "r_ddot",
        unit: "m/s^2",
        description: "exact second time derivative of r",
    },
];

/// `reference_step`: a step from `before` to `after` at `t0`, ideal or smoothed over
/// `t_rise`.
pub static REFERENCE_STEP: ComponentDef = ComponentDef {
    type_name: "reference_step",
    category: "signal",
    summary: "step reference (ideal or smoothstep over t_rise) with exact derivatives",
    doc: r#"A step of the reference from `before` to `after` at time `t0` (the paper's first
scenario: a 5 cm extension). With `t_rise = 0` (default) the step is ideal:
`r = after` for `t > t0`, else `before`, and `r_dot = r_ddot = 0` (the impulse at `t0` is
not represented). With `t_rise > 0` the step is the smoothstep (cubic) ramp

```text
s      = clamp((t - t0) / t_rise, 0, 1)
r      = before + (after - before) s^2 (3 - 2 s)
r_dot  = (after - before) 6 s (1 - s) / t_rise
r_ddot = (after - before) 6 (1 - 2 s) / t_rise^2   for t0 < t < t0 + t_rise, else 0
```

so `r` and `r_dot` are continuous and `r_ddot` jumps at both ends of the ramp.
Outputs: `r`, `r_dot`, `r_ddot`."#,
    ports: &[],
    params: &[
        ParamDef {
            name: "t0",
            unit: "s",
            dim: Dimension::TIME,
            default: Some("0 s"),
            description: "step time (start of the ramp)",
        },
        ParamDef {
            name: "before",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0 m"),
            description: "value before the step",
        },
        ParamDef {
            name: "after",
            unit: "m",
            dim: Dimension::LENGTH,
            default: None,
            description: "value after the step",
        },
        ParamDef {
            name: "t_rise",
            unit: "s",
            dim: Dimension::TIME,
            default: Some("0 s"),
            description: "smoothstep rise time (0: ideal step)",
        },
    ],
    inputs: &[],
    outputs: OUTPUTS,
    uses_fluid: false,
    expand: expand_step,
};

/// `reference_sine`: `r = offset + amplitude sin(2 pi frequency t + phase)`.
pub static REFERENCE_SINE: ComponentDef = ComponentDef {
    type_name: "reference_sine",
    category: "signal",
    summary: "sinusoidal reference with exact derivatives",
    doc: r#"A sinusoidal reference (the paper's second scenario, oscillation tracking):

```text
w      = 2 pi frequency
r      = offset + amplitude sin(w t + phase)
r_dot  = amplitude w cos(w t + phase)
r_ddot = -amplitude w^2 sin(w t + phase)
```

Outputs: `r`, `r_dot`, `r_ddot`; the derived parameter `omega` = w."#,
    ports: &[],
    params: &[
        ParamDef {
            name: "offset",
            unit: "m",
            dim: Dimension::LENGTH,
            default: Some("0 m"),
            description: "mean value",
        },
        ParamDef {
            name: "amplitude",
            unit: "m",
            dim: Dimension::LENGTH,
            default: None,
            description: "amplitude",
        },
        ParamDef {
            name: "frequency",
            unit: "Hz",
            dim: Dimension::FREQUENCY,
            default: None,
            description: "frequency",
        },
        ParamDef {
            name: "phase",
            unit: "rad",
            dim: Dimension::ANGLE,
            default: Some("0"),
            description: "phase at t = 0",
        },
    ],
    inputs: &[],
    outputs: OUTPUTS,
    uses_fluid: false,
    expand: expand_sine,
};

fn expand_step(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let (t0, tr) = (ex.p("t0"), ex.p("t_rise"));
    let (b, a) = (ex.p("before"), ex.p("after"));
    // A positive stand-in for t_rise in denominators (the smooth branch is only taken
    // when t_rise > 0).
    ex.derived("t_rise_pos", &format!("max({tr}, 1e-30)"));
    let trp = ex.q("t_rise_pos");
    ex.block(
        "s",
        "expression",
        &[("expr", format!("clamp((t - {t0}) / {trp}, 0, 1)"))],
    );
    let s = ex.q("s");
    ex.output(
        "r",
        &format!(
            "if({tr} > 0, {b} + ({a} - {b}) * {s} * {s} * (3 - 2 * {s}), if(t > {t0}, {a}, {b}))"
        ),
    );
    ex.output(
        "r_dot",
        &format!("if({tr} > 0, ({a} - {b}) * 6 * {s} * (1 - {s}) / {trp}, 0)"),
    );
    ex.output(
        "r_ddot",
        &format!(
            "if({tr} > 0, if(t > {t0}, if(t < {t0} + {tr}, ({a} - {b}) * 6 * (1 - 2 * {s}) / ({trp} * {trp}), 0), 0), 0)"
        ),
    );
    Ok(())
}

fn expand_sine(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    ex.derived("omega", &format!("2 * pi * {}", ex.p("frequency")));
    let (w, a, ph, off) = (
        ex.q("omega"),
        ex.p("amplitude"),
        ex.p("phase"),
        ex.p("offset"),
    );
    let arg = format!("({w} * t + {ph})");
    ex.output("r", &format!("{off} + {a} * sin{arg}"));
    ex.output("r_dot", &format!("{a} * {w} * cos{arg}"));
    ex.output("r_ddot", &format!("-{a} * {w} * {w} * sin{arg}"));
    Ok(())
}
