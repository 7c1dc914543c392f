//! `reference_multisine`: a band-limited random displacement profile with exact
//! derivatives up to the sixth ([`crate::control::reference::Multisine`]).

use crate::components::{ComponentDef, Expansion, ParamDef, SignalDef};
use crate::control::reference::{
    binomial, polynomial_derivative, smooth_step_coefficients, Multisine, ORDER,
};
use crate::spec::{ErrorKind, ModelError, Value};
use crate::units::Dimension;

const fn s(name: &'static str, unit: &'static str, description: &'static str) -> SignalDef {
    SignalDef {
        name,
        unit,
        description,
    }
}

/// `reference_multisine`: `r = offset + scale w(t) sum_k a_k sin(omega_k t + phi_k)`.
pub static REFERENCE_MULTISINE: ComponentDef = ComponentDef {
    type_name: "reference_multisine",
    category: "signal",
    summary:
        "band-limited random (multisine) displacement profile with exact derivatives up to the 6th",
    doc: r#"A seeded band-limited random displacement profile for drive iteration
(docs/control.md):

```text
r(t) = offset + scale w(t) sum_k a_k sin(omega_k t + phi_k)
omega_k = 2 pi k / duration   for every k with f_min <= k / duration <= f_max
a_k     = v_rms sqrt(2 / N) / omega_k           (flat velocity spectrum, N sines)
phi_k   uniform in [0, 2 pi), ChaCha8 seeded with `seed`
w(t)    = S(t / fade) on [0, fade], 1, S((duration - t) / fade) on [duration - fade, duration], 0 after
S(s)    = the C6 smooth step s^7 sum_{m=0}^{6} C(6+m, m) C(13, 6-m) (-s)^m
```

so `v_rms` (m/s) is the RMS velocity of the un-faded sum and the profile starts and ends
at rest with its first six derivatives zero. Outputs `r`, `r_dot`, `r_ddot`, `r_d3` ...
`r_d6` are exact (Leibniz's rule on window and sum). `seed`, `f_min`, `f_max`,
`duration` and `fade` are numbers fixed when the model is built (they decide how many
sines there are); `offset`, `scale` and `v_rms` are parameters (`--set`)."#,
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
            name: "v_rms",
            unit: "m/s",
            dim: Dimension::VELOCITY,
            default: None,
            description: "RMS velocity of the un-faded sum",
        },
        ParamDef {
            name: "scale",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1"),
            description: "factor on the whole profile (0 switches it off)",
        },
    ],
    inputs: &[
        s("seed", "1", "seed of the phases (integer, fixed at build)"),
        s("f_min", "Hz", "lowest frequency (fixed at build)"),
        s("f_max", "Hz", "highest frequency (fixed at build)"),
        s(
            "duration",
            "s",
            "length of the profile and its fundamental period (fixed at build)",
        ),
        s("fade", "s", "fade-in and fade-out time (fixed at build)"),
    ],
    outputs: &[
        s("r", "m", "profile"),
        s("r_dot", "m/s", "1st derivative"),
        s("r_ddot", "m/s^2", "2nd derivative"),
        s("r_d3", "m/s^3", "3rd derivative"),
        s("r_d4", "m/s^4", "4th derivative"),
        s("r_d5", "m/s^5", "5th derivative"),
        s("r_d6", "m/s^6", "6th derivative"),
    ],
    uses_fluid: false,
    expand,
};

/// A build-time number field (a number or a quantity such as "5 s").
fn number(ex: &Expansion<'_>, name: &str) -> Result<f64, ModelError> {
    let v = ex.raw_input(name).ok_or_else(|| {
        ex.error(
            ErrorKind::Missing,
            format!(
                "component '{}' (reference_multisine) needs '{name}'",
                ex.name
            ),
        )
    })?;
    match &v.value {
        Value::Number(x) => Ok(*x),
        Value::Text(t) => {
            // "5 s", or the expression form of a quantity, "5[s]"
            let t = match t.trim().strip_suffix(']').and_then(|x| x.split_once('[')) {
                Some((num, unit)) => format!("{num} {unit}"),
                None => t.clone(),
            };
            crate::units::parse_quantity(&t)
                .map(|q| q.value)
                .map_err(|e| {
                    ModelError::new(
                        ErrorKind::Unit,
                        v.loc.clone(),
                        format!("component '{}': '{name}': {e}", ex.name),
                    )
                })
        }
        _ => Err(ModelError::new(
            ErrorKind::Type,
            v.loc.clone(),
            format!("component '{}': '{name}' must be a number", ex.name),
        )),
    }
}

/// Horner text of a polynomial in `s`.
fn horner(c: &[f64], s: &str) -> String {
    let mut out = String::from("0");
    for &v in c.iter().rev() {
        out = format!("(({out}) * {s} + {v:e})");
    }
    out
}

/// `[unit]` of a time power `s^p`.
fn time_unit(p: i32) -> String {
    match p {
        0 => String::new(),
        1 => "[s]".into(),
        _ if p < 0 => format!("[1/s^{}]", -p),
        _ => format!("[s^{p}]"),
    }
}

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let seed_f = number(ex, "seed")?;
    if !(seed_f >= 0.0 && seed_f.fract() == 0.0 && seed_f < 2f64.powi(53)) {
        return Err(ex.error(
            ErrorKind::NonPhysical,
            format!(
                "component '{}': seed must be a non-negative integer (got {seed_f})",
                ex.name
            ),
        ));
    }
    let ms = Multisine::new(
        seed_f as u64,
        number(ex, "f_min")?,
        number(ex, "f_max")?,
        number(ex, "duration")?,
        number(ex, "fade")?,
        1.0,
    )
    .map_err(|e| {
        ex.error(
            ErrorKind::NonPhysical,
            format!("component '{}': {e}", ex.name),
        )
    })?;
    let v_rms = ex.p("v_rms");
    // The un-faded sum per derivative order, per unit v_rms: a_k omega_k^n sin(arg + n pi/2).
    for n in 0..=ORDER {
        let mut terms = Vec::with_capacity(ms.omega.len());
        for ((&w, &a), &p) in ms.omega.iter().zip(&ms.amplitude).zip(&ms.phase) {
            let c = a * w.powi(n as i32);
            let (sign, f) = match n % 4 {
                0 => ("", "sin"),
                1 => ("", "cos"),
                2 => ("-", "sin"),
                _ => ("-", "cos"),
            };
            terms.push(format!(
                "{sign}{c:e}{} * {f}({w:e}[1/s] * t + {p:e})",
                time_unit(1 - n as i32)
            ));
        }
        ex.block(
            &format!("m{n}"),
            "expression",
            &[("expr", format!("{v_rms} * ({})", terms.join(" + ")))],
        );
    }
    // The window and its derivatives.
    let (d, f) = (ms.duration, ms.fade);
    let coef = smooth_step_coefficients();
    for n in 0..=ORDER {
        let expr = if f == 0.0 {
            if n == 0 {
                format!("if(t <= {d:e}[s], 1, 0)")
            } else {
                format!("0{}", time_unit(-(n as i32)))
            }
        } else {
            let c = polynomial_derivative(&coef, n);
            let scale = format!("{:e}{}", 1.0 / f.powi(n as i32), time_unit(-(n as i32)));
            let rise = format!("{scale} * {}", horner(&c, &format!("(t / {f:e}[s])")));
            let sign = if n % 2 == 0 { "" } else { "-" };
            let fall = format!(
                "{sign}{scale} * {}",
                horner(&c, &format!("(({d:e}[s] - t) / {f:e}[s])"))
            );
            let mid = if n == 0 {
                "1".to_string()
            } else {
                format!("0{}", time_unit(-(n as i32)))
            };
            let zero = format!("0{}", time_unit(-(n as i32)));
            format!(
                "if(t <= 0[s], {zero}, if(t < {f:e}[s], {rise}, if(t <= {:e}[s], {mid}, if(t < {d:e}[s], {fall}, {zero}))))",
                d - f
            )
        };
        ex.block(&format!("w{n}"), "expression", &[("expr", expr)]);
    }
    let names = ["r", "r_dot", "r_ddot", "r_d3", "r_d4", "r_d5", "r_d6"];
    let scale = ex.p("scale");
    let offset = ex.p("offset");
    for (n, name) in names.iter().enumerate() {
        let sum: Vec<String> = (0..=n)
            .map(|k| {
                format!(
                    "{:e} * {} * {}",
                    binomial(n, k),
                    ex.q(&format!("w{k}")),
                    ex.q(&format!("m{}", n - k))
                )
            })
            .collect();
        let body = format!("{scale} * ({})", sum.join(" + "));
        let expr = if n == 0 {
            format!("{offset} + {body}")
        } else {
            body
        };
        ex.output(name, &expr);
    }
    Ok(())
}
