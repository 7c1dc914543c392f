//! Signal-processing components: lag, limited integrator, rate limiter, dead zone,
//! saturation, hysteresis, 1-D and 2-D lookup tables and a seeded noise source.

use crate::components::parts::{check_order, check_signs, choice, literal, pd, sig};
use crate::components::signal::reference::list_numbers;
use crate::components::{ComponentDef, Expansion, SignalDef};
use crate::spec::{ErrorKind, ModelError, Spanned, Value};
use crate::units::Dimension;

const N: Dimension = Dimension::NONE;
const T: Dimension = Dimension::TIME;
const U_IN: &[SignalDef] = &[sig("u", "any", "input signal (required)")];
const Y_OUT: &[SignalDef] = &[sig("y", "unit of u", "output signal")];

/// `first_order_lag`: `tau y' = K u - y`.
pub static FIRST_ORDER_LAG: ComponentDef = ComponentDef {
    type_name: "first_order_lag",
    category: "signal",
    summary: "first-order lag tau y' = K u - y, y(0) = y0",
    doc: "The first-order lag `Y(s)/U(s) = K / (tau s + 1)` (Ogata, *Modern Control \
Engineering*, section 5-3): `tau y' = K u - y`, `y(0) = y0`. A step of height `a` gives \
`y = K a (1 - exp(-t / tau))`. `tau` must be positive.",
    ports: &[],
    params: &[
        pd("K", "1", N, Some("1"), "static gain"),
        pd("tau", "s", T, Some("0.01 s"), "time constant (> 0)"),
        pd("y0", "unit of y", N, Some("0"), "initial output"),
    ],
    inputs: U_IN,
    outputs: Y_OUT,
    uses_fluid: false,
    expand: expand_lag,
};

fn expand_lag(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["tau"], &[])?;
    let u = ex.input("u")?;
    ex.block(
        "y",
        "first_order",
        &[
            ("input", u),
            ("k", ex.p("K")),
            ("tau", ex.p("tau")),
            ("x0", ex.p("y0")),
        ],
    );
    Ok(())
}

/// `limited_integrator`: an integrator that stops at its limits without winding up.
pub static LIMITED_INTEGRATOR: ComponentDef = ComponentDef {
    type_name: "limited_integrator",
    category: "signal",
    summary: "integrator y' = K u held within [y_min, y_max] without wind-up",
    doc: r#"A limited (non-winding) integrator (Astrom and Hagglund 1995, section 3.5; the
"limited integrator" of Simulink and Hopsan): the state stops at a limit and leaves it as
soon as the input turns back, with no stored excess:

```text
x' = 0 if x >= y_max and K u > 0, or x <= y_min and K u < 0; else K u
y  = clamp(x, y_min, y_max),  x(0) = y0
```

(The clamp removes the overshoot of the state by one solver step at a limit.) `y_min`
must be less than `y_max`."#,
    ports: &[],
    params: &[
        pd(
            "K",
            "1/s",
            N,
            Some("1"),
            "gain (units: y per unit of u and second)",
        ),
        pd("y_min", "unit of y", N, Some("-1"), "lower limit"),
        pd("y_max", "unit of y", N, Some("1"), "upper limit"),
        pd("y0", "unit of y", N, Some("0"), "initial output"),
    ],
    inputs: U_IN,
    outputs: Y_OUT,
    uses_fluid: false,
    expand: expand_lim_int,
};

fn expand_lim_int(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_order(ex, "y_min", "y_max")?;
    let u = ex.input("u")?;
    let x = ex.q("x");
    let (lo, hi, k) = (ex.p("y_min"), ex.p("y_max"), ex.p("K"));
    let rate = format!(
        "if({x} >= {hi}, min({k} * {u}, 0), if({x} <= {lo}, max({k} * {u}, 0), {k} * {u}))"
    );
    ex.block("x", "integrator", &[("input", rate), ("x0", ex.p("y0"))]);
    ex.output("y", &format!("clamp({x}, {lo}, {hi})"));
    Ok(())
}

/// `rate_limiter`: the output follows the input with a bounded slope.
pub static RATE_LIMITER: ComponentDef = ComponentDef {
    type_name: "rate_limiter",
    category: "signal",
    summary: "rate limiter: y follows u with slope within [-R_fall, R_rise]",
    doc: r#"A rate limiter written as a tracking state (so it is smooth enough for the
implicit solvers):

```text
y' = clamp((u - y) / tau, -R_fall, R_rise),  y(0) = y0
```

While the input moves faster than the limits, `y` ramps at `R_rise` (or `-R_fall`); once
it has caught up it follows `u` through a first-order lag of time constant `tau`
(default 1 ms): a step of height `a > R_rise tau` gives `y = R_rise t` until
`a - y = R_rise tau`, then `y = a - R_rise tau exp(-(t - t1) / tau)`. The tracking lag
`tau` is the price of the continuous formulation: choose it small against the time
scales of the signal (the error on a slow input of slope s is `s tau`)."#,
    ports: &[],
    params: &[
        pd(
            "R_rise",
            "unit of u per s",
            N,
            Some("1"),
            "largest rising slope (> 0)",
        ),
        pd(
            "R_fall",
            "unit of u per s",
            N,
            Some("R_rise"),
            "largest falling slope, as a positive number (> 0)",
        ),
        pd("tau", "s", T, Some("1 ms"), "tracking time constant (> 0)"),
        pd("y0", "unit of u", N, Some("0"), "initial output"),
    ],
    inputs: U_IN,
    outputs: Y_OUT,
    uses_fluid: false,
    expand: expand_rate,
};

fn expand_rate(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["R_rise", "R_fall", "tau"], &[])?;
    let u = ex.input("u")?;
    let y = ex.q("y");
    let rate = format!(
        "clamp(({u} - {y}) / {}, -{}, {})",
        ex.p("tau"),
        ex.p("R_fall"),
        ex.p("R_rise")
    );
    ex.block("y", "integrator", &[("input", rate), ("x0", ex.p("y0"))]);
    Ok(())
}

/// `dead_zone`: zero inside [lo, hi], the excess outside.
pub static DEAD_ZONE: ComponentDef = ComponentDef {
    type_name: "dead_zone",
    category: "signal",
    summary: "dead zone y = u - clamp(u, lo, hi)",
    doc: "A dead zone (Slotine and Li, *Applied Nonlinear Control*, section 5.1): zero \
for `lo <= u <= hi`, `u - hi` above and `u - lo` below: `y = u - clamp(u, lo, hi)`. \
`lo` must be less than `hi`.",
    ports: &[],
    params: &[
        pd("lo", "unit of u", N, Some("-0.1"), "lower edge of the zone"),
        pd("hi", "unit of u", N, Some("0.1"), "upper edge of the zone"),
    ],
    inputs: U_IN,
    outputs: Y_OUT,
    uses_fluid: false,
    expand: expand_dead,
};

fn expand_dead(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_order(ex, "lo", "hi")?;
    let u = ex.input("u")?;
    let e = format!("{u} - clamp({u}, {}, {})", ex.p("lo"), ex.p("hi"));
    ex.output("y", &e);
    Ok(())
}

/// `saturation`: clamp.
pub static SATURATION: ComponentDef = ComponentDef {
    type_name: "saturation",
    category: "signal",
    summary: "saturation y = clamp(u, lo, hi)",
    doc: "A saturation: `y = clamp(u, lo, hi)`, `lo < hi`.",
    ports: &[],
    params: &[
        pd("lo", "unit of u", N, Some("-1"), "lower limit"),
        pd("hi", "unit of u", N, Some("1"), "upper limit"),
    ],
    inputs: U_IN,
    outputs: Y_OUT,
    uses_fluid: false,
    expand: expand_sat,
};

fn expand_sat(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_order(ex, "lo", "hi")?;
    let u = ex.input("u")?;
    let e = format!("clamp({u}, {}, {})", ex.p("lo"), ex.p("hi"));
    ex.output("y", &e);
    Ok(())
}

/// `hysteresis`: a relay with hysteresis (Schmitt trigger).
pub static HYSTERESIS: ComponentDef = ComponentDef {
    type_name: "hysteresis",
    category: "signal",
    summary: "relay with hysteresis: y_on once u >= u_on, y_off once u <= u_off",
    doc: r#"A relay with hysteresis (Slotine and Li 1991, section 5.1): the output switches to
`y_on` when `u` rises to `u_on` and back to `y_off` when it falls to `u_off < u_on`, and
keeps its last value between. The memory is a continuous state `s` in [-1, 1]:

```text
target = 1 if u >= u_on;  -1 if u <= u_off;  else sign of s (1 at 0)
s' = (target - s) / tau_s,  s(0) = 1 if on0 = 1, else -1
y  = y_on if s >= 0 else y_off
```

So the output switches `tau_s ln 2` after the threshold crossing (69 us with the default
`tau_s` = 0.1 ms): this delay is the error of the formulation; make `tau_s` small
against the signal's time scales."#,
    ports: &[],
    params: &[
        pd("u_on", "unit of u", N, Some("0.1"), "switch-on threshold"),
        pd(
            "u_off",
            "unit of u",
            N,
            Some("-0.1"),
            "switch-off threshold (< u_on)",
        ),
        pd("y_on", "any", N, Some("1"), "output when on"),
        pd("y_off", "any", N, Some("0"), "output when off"),
        pd(
            "tau_s",
            "s",
            T,
            Some("0.1 ms"),
            "switching time constant of the memory state (> 0)",
        ),
        pd("on0", "1", N, Some("0"), "initial state: 1 on, 0 off"),
    ],
    inputs: U_IN,
    outputs: Y_OUT,
    uses_fluid: false,
    expand: expand_hyst,
};

fn expand_hyst(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_order(ex, "u_off", "u_on")?;
    check_signs(ex, &["tau_s"], &[])?;
    let u = ex.input("u")?;
    let s = ex.q("s");
    let target = format!(
        "if({u} >= {on}, 1, if({u} <= {off}, -1, if({s} >= 0, 1, -1)))",
        on = ex.p("u_on"),
        off = ex.p("u_off")
    );
    let tau = ex.p("tau_s");
    ex.block(
        "s",
        "integrator",
        &[
            ("input", format!("({target} - {s}) / {tau}")),
            ("k", "1".into()),
            ("x0", format!("if({} > 0.5, 1, -1)", ex.p("on0"))),
        ],
    );
    ex.output(
        "y",
        &format!("if({s} >= 0, {}, {})", ex.p("y_on"), ex.p("y_off")),
    );
    Ok(())
}

fn num_list(xs: &[f64]) -> Spanned {
    Spanned::new(Value::List(
        xs.iter().map(|&x| Spanned::new(Value::Number(x))).collect(),
    ))
}

fn check_axis(ex: &Expansion<'_>, name: &str, xs: &[f64]) -> Result<(), ModelError> {
    if xs.len() < 2 || xs.windows(2).any(|w| w[1] <= w[0]) || xs.iter().any(|x| !x.is_finite()) {
        let loc = ex
            .raw_input(name)
            .map(|v| v.loc.clone())
            .unwrap_or_else(|| ex.loc.clone());
        return Err(ModelError::new(
            ErrorKind::NonPhysical,
            loc,
            format!(
                "component '{}' ({}): '{name}' must hold at least 2 finite, strictly increasing numbers",
                ex.name, ex.def.type_name
            ),
        ));
    }
    Ok(())
}

/// `lookup_1d`: linear interpolation in a table.
pub static LOOKUP_1D: ComponentDef = ComponentDef {
    type_name: "lookup_1d",
    category: "signal",
    summary: "1-D lookup table: linear interpolation of (x, y) at u, ends held",
    doc: "A 1-D lookup table: `y` is the linear interpolation of the points `(x_i, y_i)` \
at the input `u` (default `t`), held at the end values outside `[x_0, x_n]`. `x` and `y` \
are lists of numbers or quantities of the same length (at least 2), `x` strictly \
increasing: `x = [0, 1, 2]`, `y = [\"0 N\", \"5 N\", \"6 N\"]`.",
    ports: &[],
    params: &[],
    inputs: &[
        sig("u", "unit of x", "table input (default: time t)"),
        sig("x", "any", "abscissae (list, strictly increasing)"),
        sig("y", "any", "ordinates (list, same length)"),
    ],
    outputs: &[sig("out", "unit of y", "interpolated value")],
    uses_fluid: false,
    expand: expand_lut1,
};

fn expand_lut1(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let x = list_numbers(ex, "x")?;
    let y = list_numbers(ex, "y")?;
    check_axis(ex, "x", &x)?;
    if y.len() != x.len() || y.iter().any(|v| !v.is_finite()) {
        return Err(ex.error(
            ErrorKind::Type,
            format!(
                "component '{}' (lookup_1d): 'x' and 'y' need the same length of finite numbers ({} and {})",
                ex.name,
                x.len(),
                y.len()
            ),
        ));
    }
    let u = if ex.has_input("u") {
        ex.input("u")?
    } else {
        "t".to_string()
    };
    ex.block_values(
        "out",
        "table",
        vec![
            ("x", num_list(&x)),
            ("y", num_list(&y)),
            ("input", Spanned::new(Value::Text(u))),
        ],
    );
    Ok(())
}

/// `lookup_2d`: bilinear interpolation in a grid.
pub static LOOKUP_2D: ComponentDef = ComponentDef {
    type_name: "lookup_2d",
    category: "signal",
    summary: "2-D lookup table: bilinear interpolation of z(x, y) at (u, v), edges held",
    doc: r#"A 2-D lookup table on a rectangular grid: `z` is a list of rows, one per value of
`y`, each with one value per `x` (`z[j][i] = z(x_i, y_j)`). The output is the bilinear
interpolation at `(u, v)`, held at the edges outside the grid:

```text
out(u, v) = sum_j w_j(v) * row_j(u)
```

where `row_j` is the linear interpolation of row j in x and `w_j` is the hat function of
the grid point `y_j` (1 at `y_j`, 0 at its neighbours): inside a cell this is exactly
`z00 (1-a)(1-b) + z10 a (1-b) + z01 (1-a) b + z11 a b` with `a`, `b` the fractions of the
cell."#,
    ports: &[],
    params: &[],
    inputs: &[
        sig("u", "unit of x", "first input (required)"),
        sig("v", "unit of y", "second input (required)"),
        sig("x", "any", "grid abscissae (list, strictly increasing)"),
        sig("y", "any", "grid ordinates (list, strictly increasing)"),
        sig(
            "z",
            "any",
            "values: a list of rows (one per y), each a list (one per x)",
        ),
    ],
    outputs: &[sig("out", "unit of z", "interpolated value")],
    uses_fluid: false,
    expand: expand_lut2,
};

fn expand_lut2(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    let x = list_numbers(ex, "x")?;
    let y = list_numbers(ex, "y")?;
    check_axis(ex, "x", &x)?;
    check_axis(ex, "y", &y)?;
    let zv = ex.raw_input("z").cloned().ok_or_else(|| {
        ex.error(
            ErrorKind::Missing,
            format!(
                "component '{}' (lookup_2d) needs the list of rows 'z'",
                ex.name
            ),
        )
    })?;
    let bad = |loc: &crate::graph::Loc, what: String| {
        ModelError::new(
            ErrorKind::Type,
            loc.clone(),
            format!("component '{}' (lookup_2d): {what}", ex.name),
        )
    };
    let Value::List(rows) = &zv.value else {
        return Err(bad(&zv.loc, "'z' must be a list of rows".into()));
    };
    if rows.len() != y.len() {
        return Err(bad(
            &zv.loc,
            format!("'z' has {} rows, 'y' has {} values", rows.len(), y.len()),
        ));
    }
    let mut z = Vec::new();
    for (j, row) in rows.iter().enumerate() {
        let Value::List(items) = &row.value else {
            return Err(bad(&row.loc, format!("row {j} of 'z' must be a list")));
        };
        let mut r = Vec::new();
        for it in items {
            let v = match &it.value {
                Value::Number(v) => *v,
                Value::Text(s) => crate::units::parse_quantity(s)
                    .map(|q| q.value)
                    .map_err(|e| bad(&it.loc, format!("z: {e}")))?,
                _ => return Err(bad(&it.loc, "'z' must hold numbers".into())),
            };
            if !v.is_finite() {
                return Err(bad(&it.loc, "'z' must hold finite numbers".into()));
            }
            r.push(v);
        }
        if r.len() != x.len() {
            return Err(bad(
                &row.loc,
                format!("row {j} of 'z' has {} values, 'x' has {}", r.len(), x.len()),
            ));
        }
        z.push(r);
    }
    let u = ex.input("u")?;
    let v = ex.input("v")?;
    let mut terms = Vec::new();
    for (j, row) in z.iter().enumerate() {
        let mut hat = vec![0.0; y.len()];
        hat[j] = 1.0;
        let (rn, wn) = (format!("row{j}"), format!("w{j}"));
        ex.block_values(
            &rn,
            "table",
            vec![
                ("x", num_list(&x)),
                ("y", num_list(row)),
                ("input", Spanned::new(Value::Text(u.clone()))),
            ],
        );
        ex.block_values(
            &wn,
            "table",
            vec![
                ("x", num_list(&y)),
                ("y", num_list(&hat)),
                ("input", Spanned::new(Value::Text(v.clone()))),
            ],
        );
        terms.push(format!("{} * {}", ex.q(&wn), ex.q(&rn)));
    }
    ex.output("out", &terms.join(" + "));
    Ok(())
}

/// `noise_source`: deterministic band-limited noise from a seed.
pub static NOISE_SOURCE: ComponentDef = ComponentDef {
    type_name: "noise_source",
    category: "signal",
    summary:
        "seeded band-limited noise: sum of equal sines with random phases (deterministic per seed)",
    doc: r#"Band-limited noise as a random-phase multisine (Pintelon and Schoukens, *System
Identification: A Frequency Domain Approach*, 2012, section 3.4): `n` sines of equal
amplitude on the grid `f_k = k f_max / n` (k = 1..n), with phases drawn uniformly from
[0, 2 pi) by a SplitMix64 generator started from `seed`:

```text
y = mean + sigma sqrt(2 / n) sum_k sin(2 pi f_k t + phi_k)
```

The same seed gives the same signal on every machine; different seeds give independent
phases. Over one period `n / f_max` the mean of `y` is exactly `mean` and its RMS about
the mean exactly `sigma`; the spectrum is flat up to `f_max` and zero above (no white
noise, so the solvers keep their accuracy). `seed` and `n` are fixed when the model is
built (literal numbers)."#,
    ports: &[],
    params: &[
        pd(
            "sigma",
            "any",
            N,
            Some("1"),
            "standard deviation (RMS about the mean)",
        ),
        pd("mean", "unit of sigma", N, Some("0"), "mean value"),
        pd(
            "f_max",
            "Hz",
            Dimension::FREQUENCY,
            Some("100 Hz"),
            "band edge (> 0)",
        ),
        pd(
            "n",
            "1",
            N,
            Some("64"),
            "number of sines (literal, 1 to 1000)",
        ),
        pd(
            "seed",
            "1",
            N,
            Some("1"),
            "generator seed (literal non-negative integer)",
        ),
    ],
    inputs: &[],
    outputs: &[sig("y", "unit of sigma", "noise signal")],
    uses_fluid: false,
    expand: expand_noise,
};

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014): the next value of the sequence and the new state.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The phases (rad, in [0, 2 pi)) of the noise source for a seed.
pub fn noise_phases(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| (splitmix64(&mut s) >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU)
        .collect()
}

fn expand_noise(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    check_signs(ex, &["f_max"], &[])?;
    let all: Vec<i64> = (1..=1000).collect();
    let n = choice(ex, "n", &all)? as usize;
    let seed = match literal(ex, "seed") {
        Some((v, _)) if v >= 0.0 && v.fract() == 0.0 && v < 9.007_199_254_740_992e15 => v as u64,
        Some((v, loc)) => {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' (noise_source), parameter 'seed' is {v}; it must be a non-negative integer",
                    ex.name
                ),
            ))
        }
        None => {
            return Err(ex.error(
                ErrorKind::Type,
                format!(
                    "component '{}' (noise_source), parameter 'seed' must be written as a number",
                    ex.name
                ),
            ))
        }
    };
    let ph = noise_phases(seed, n);
    let fm = ex.p("f_max");
    let terms: Vec<String> = ph
        .iter()
        .enumerate()
        .map(|(k, p)| format!("sin(2 * pi * {} * {fm} / {n} * t + {p:e})", k + 1))
        .collect();
    ex.output(
        "y",
        &format!(
            "{} + {} * sqrt(2 / {n}) * ({})",
            ex.p("mean"),
            ex.p("sigma"),
            terms.join(" + ")
        ),
    );
    Ok(())
}
