//! Reference generators with exact time derivatives (for the controller feedforward).

use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::spec::{ErrorKind, ModelError, Spanned, Value};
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
    ex.derived("t_rise_pos", &format!("max({tr}, 1e-30[s])"));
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

/// `reference_table`: a reference given as a time table, linear between the points.
pub static REFERENCE_TABLE: ComponentDef = ComponentDef {
    type_name: "reference_table",
    category: "signal",
    summary: "reference from a time table (linear interpolation), with its slope",
    doc: "Outputs `r`, linear interpolation of `values` over `times` (s, strictly \
increasing), held at the end values outside; `r_dot`, the slope of the current segment \
(piecewise constant); `r_ddot` = 0 (the slope jumps at the points are not represented). \
`times` and `values` are lists of numbers or quantities, e.g. \
`times = [0, 0.5, 1.0]`, `values = [\"0.15 m\", \"0.2 m\", \"0.2 m\"]`.",
    ports: &[],
    params: &[],
    inputs: &[
        SignalDef {
            name: "times",
            unit: "s",
            description: "table times (list)",
        },
        SignalDef {
            name: "values",
            unit: "m",
            description: "table values (list)",
        },
    ],
    outputs: &[
        SignalDef {
            name: "r",
            unit: "m",
            description: "reference",
        },
        SignalDef {
            name: "r_dot",
            unit: "m/s",
            description: "slope of the current segment",
        },
        SignalDef {
            name: "r_ddot",
            unit: "m/s^2",
            description: "0",
        },
    ],
    uses_fluid: false,
    expand: expand_table,
};

pub(crate) fn list_numbers(ex: &Expansion<'_>, name: &str) -> Result<Vec<f64>, ModelError> {
    let v = ex.raw_input(name).ok_or_else(|| {
        ex.error(
            ErrorKind::Missing,
            format!(
                "component '{}' ({}) needs the list '{name}'",
                ex.name, ex.def.type_name
            ),
        )
    })?;
    let Value::List(items) = &v.value else {
        return Err(ModelError::new(
            ErrorKind::Type,
            v.loc.clone(),
            format!("component '{}': '{name}' must be a list", ex.name),
        ));
    };
    items
        .iter()
        .map(|it| match &it.value {
            Value::Number(x) => Ok(*x),
            Value::Text(s) => crate::units::parse_quantity(s)
                .map(|q| q.value)
                .map_err(|e| {
                    ModelError::new(
                        ErrorKind::Unit,
                        it.loc.clone(),
                        format!("component '{}', {name}: {e}", ex.name),
                    )
                }),
            _ => Err(ModelError::new(
                ErrorKind::Type,
                it.loc.clone(),
                format!("component '{}': '{name}' must hold numbers", ex.name),
            )),
        })
        .collect()
}

fn expand_table(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let t = list_numbers(ex, "times")?;
    let v = list_numbers(ex, "values")?;
    if t.len() != v.len() || t.len() < 2 {
        return Err(ex.error(
            ErrorKind::Type,
            format!(
                "component '{}': times and values need the same length, at least 2 ({} and {})",
                ex.name,
                t.len(),
                v.len()
            ),
        ));
    }
    if t.windows(2).any(|w| w[1] <= w[0]) || t.iter().chain(&v).any(|x| !x.is_finite()) {
        return Err(ex.error(
            ErrorKind::NonPhysical,
            format!(
                "component '{}': times must be finite and strictly increasing",
                ex.name
            ),
        ));
    }
    let list = |xs: &[f64]| {
        Spanned::new(Value::List(
            xs.iter().map(|&x| Spanned::new(Value::Number(x))).collect(),
        ))
    };
    ex.block_values("r", "table", vec![("x", list(&t)), ("y", list(&v))]);
    // The slope as a table with two points per segment just inside its ends.
    let (mut st, mut sv) = (Vec::new(), Vec::new());
    for k in 1..t.len() {
        let s = (v[k] - v[k - 1]) / (t[k] - t[k - 1]);
        let eps = (t[k] - t[k - 1]) * 1e-9;
        st.push(t[k - 1] + eps);
        sv.push(s);
        st.push(t[k] - eps);
        sv.push(s);
    }
    // zero slope outside the table
    st.insert(0, t[0] - 1e-9 * (t[1] - t[0]).abs().max(1e-12));
    sv.insert(0, 0.0);
    let last = *t.last().unwrap_or(&0.0);
    st.push(last + 1e-9 * (t[t.len() - 1] - t[t.len() - 2]).abs().max(1e-12));
    sv.push(0.0);
    ex.block_values("r_dot", "table", vec![("x", list(&st)), ("y", list(&sv))]);
    ex.output("r_ddot", "0");
    Ok(())
}
