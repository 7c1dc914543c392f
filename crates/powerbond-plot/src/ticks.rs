//! Units and tick labels: SI prefixes per axis ([`auto_scale`]), linear and decade ticks.

/// SI prefixes from nano to giga, as (power of ten, symbol).
pub(crate) const PREFIXES: [(i32, &str); 7] = [
    (-9, "n"),
    (-6, "µ"),
    (-3, "m"),
    (0, ""),
    (3, "k"),
    (6, "M"),
    (9, "G"),
];

/// Base units that take an SI prefix directly (also as the numerator of a quotient such
/// as `m/s`).
pub(crate) const PREFIXABLE: [&str; 10] = ["m", "Pa", "N", "W", "J", "s", "Hz", "V", "A", "g"];

/// Units left alone whatever the magnitude.
pub(crate) const DIMENSIONLESS: [&str; 8] = ["", "-", "1", "dB", "deg", "°", "%", "rad"];

/// Pick a display unit for `values` (in `unit`) so that tick labels are short numbers.
///
/// Returns `(factor, unit_label)`: plot `value * factor` and label the axis
/// `unit_label`. Non-finite values are ignored; no finite non-zero value gives
/// `(1.0, unit)`.
///
/// * Prefixable SI units (`m`, `Pa`, `N`, `W`, `J`, `s`, `Hz`, `V`, `A`, `g` and
///   quotients like `m/s`) get the engineering prefix that puts the largest magnitude in
///   1…1000, except that magnitudes in 0.1…1 keep the bare unit: 0.05 m → mm, 0.3 m → m,
///   3.5e7 Pa → MPa, 2e5 Pa → kPa. Time (`s`) is never scaled up to ks.
/// * Volume flow `m^3/s` (or `m³/s`) below 0.1 m³/s is shown in L/min.
/// * Dimensionless units (`-`, `dB`, `deg`, `%`, `rad`, …) are never scaled.
/// * Any other unit gets a power-of-ten factor written into the label (`10⁻⁴ kg/s`) when
///   the magnitude is below 1e-3 or at least 1e4.
pub fn auto_scale(unit: &str, values: &[f64]) -> (f64, String) {
    let unit = unit.trim();
    let max = values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 || DIMENSIONLESS.contains(&unit) {
        return (1.0, unit.to_string());
    }
    if unit == "m^3/s" || unit == "m³/s" {
        if max < 0.1 {
            return (60_000.0, "L/min".to_string());
        }
        return (1.0, unit.to_string());
    }
    let (base, rest) = match unit.find('/') {
        Some(i) => (&unit[..i], &unit[i..]),
        None => (unit, ""),
    };
    if PREFIXABLE.contains(&base) {
        if (0.1..1.0).contains(&max) {
            return (1.0, unit.to_string());
        }
        let mut exp = 3 * (max.log10() / 3.0).floor() as i32;
        exp = exp.clamp(-9, 9);
        if base == "s" {
            exp = exp.min(0);
        }
        let prefix = PREFIXES
            .iter()
            .find(|(e, _)| *e == exp)
            .map(|(_, p)| *p)
            .unwrap_or("");
        return (10f64.powi(-exp), format!("{prefix}{base}{rest}"));
    }
    let exp = max.log10().floor() as i32;
    if !(1e-3..1e4).contains(&max) {
        let label = if unit.is_empty() {
            format!("10{}", superscript(exp))
        } else {
            format!("10{} {unit}", superscript(exp))
        };
        return (10f64.powi(-exp), label);
    }
    (1.0, unit.to_string())
}

/// Split `"pressure p (Pa)"` into `("pressure p", "Pa")`; a label without a trailing
/// parenthesis gives an empty unit.
pub(crate) fn split_unit(label: &str) -> (&str, &str) {
    let t = label.trim_end();
    if t.ends_with(')') {
        if let Some(open) = t.rfind('(') {
            return (t[..open].trim_end(), &t[open + 1..t.len() - 1]);
        }
    }
    (t, "")
}

/// `name (unit)`, or just `name` for an empty unit.
pub(crate) fn join_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

pub(crate) fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Format with `decimals` digits after the point, never as "-0".
pub(crate) fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "−")
    }
}

/// Tick positions and their labels for one axis, in axis space (log10 for a log axis).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    pub(crate) major: Vec<(f64, String)>,
    pub(crate) minor: Vec<f64>,
}

/// A "nice" tick step near `raw`: 1, 2 or 5 times a power of ten, or for angles in
/// degrees one of 1, 2, 5, 10, 15, 30, 45, 90, 180 (falling back to 1-2-5 otherwise).
/// Returns (step, number of minor intervals per step, power of ten of the step).
pub(crate) fn nice_step(raw: f64, degrees: bool) -> (f64, usize, i32) {
    if degrees && (7.0..=300.0).contains(&raw) {
        for (s, m) in [(10.0, 5), (15.0, 3), (45.0, 3), (90.0, 3), (180.0, 4)] {
            if s >= raw * 0.9 {
                return (s, m, 0);
            }
        }
    }
    let e = raw.log10().floor() as i32;
    let mag = 10f64.powi(e);
    let n = raw / mag;
    let (m, minor) = if n < 1.5 {
        (1.0, 5)
    } else if n < 3.5 {
        (2.0, 4)
    } else if n < 7.5 {
        (5.0, 5)
    } else {
        return (10.0 * mag, 5, e + 1);
    };
    (m * mag, minor, e)
}

/// Ticks for a linear axis over `[lo, hi]` (lo < hi, finite), aiming at `target` labels.
pub(crate) fn linear_ticks(lo: f64, hi: f64, target: usize, degrees: bool) -> Ticks {
    let span = hi - lo;
    let (step, minor_div, e) = nice_step(span / target.max(1) as f64, degrees);
    let k0 = (lo / step - 1e-9).ceil();
    let k1 = (hi / step + 1e-9).floor();
    let count = ((k1 - k0) as i64 + 1).clamp(0, 200) as usize;
    let values: Vec<f64> = (0..count).map(|i| (k0 + i as f64) * step).collect();
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = max_abs >= 1e6 || (max_abs > 0.0 && max_abs < 1e-3);
    let major = values
        .iter()
        .map(|&v| {
            let label = if v == 0.0 {
                "0".to_string()
            } else if sci {
                let big = max_abs.log10().floor() as i32;
                let digits = (big - e).clamp(0, 15) as usize;
                format!(
                    "{}×10{}",
                    fixed(v / 10f64.powi(big), digits),
                    superscript(big)
                )
            } else {
                fixed(v, (-e).max(0) as usize)
            };
            (v, label)
        })
        .collect();
    let sub = step / minor_div as f64;
    let j0 = (lo / sub - 1e-9).ceil();
    let j1 = (hi / sub + 1e-9).floor();
    let n = ((j1 - j0) as i64 + 1).clamp(0, 2000) as usize;
    let minor = (0..n)
        .map(|i| j0 + i as f64)
        .filter(|j| (j.rem_euclid(minor_div as f64)).abs() > 1e-6)
        .map(|j| j * sub)
        .collect();
    Ticks { major, minor }
}

/// Label for 10^d on a log axis.
pub(crate) fn decade_label(d: i32) -> String {
    if (-3..=5).contains(&d) {
        fixed(10f64.powi(d), (-d).max(0) as usize)
    } else {
        format!("10{}", superscript(d))
    }
}

/// Ticks for a log axis over `[lo, hi]` given in log10 space.
pub(crate) fn log_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let d0 = lo.floor() as i32;
    let d1 = hi.ceil() as i32;
    let inside = |v: f64| v >= lo - 1e-9 && v <= hi + 1e-9;
    let decades: Vec<i32> = (d0..=d1).filter(|&d| inside(d as f64)).collect();
    let mut major = Vec::new();
    let mut minor = Vec::new();
    if decades.len() >= 2 {
        let stride = decades.len().div_ceil(target.max(1)).max(1);
        for &d in &decades {
            if (d - decades[0]) as usize % stride == 0 {
                major.push((d as f64, decade_label(d)));
            } else {
                minor.push(d as f64);
            }
        }
        if stride == 1 {
            for d in d0..=d1 {
                for m in 2..=9 {
                    let v = d as f64 + (m as f64).log10();
                    if inside(v) {
                        minor.push(v);
                    }
                }
            }
        }
    } else {
        // Less than two decades showing: label 1, 2 and 5 (or every integer mantissa).
        let mut labelled: Vec<i32> = vec![1, 2, 5];
        let count = |set: &[i32]| {
            (d0..=d1)
                .flat_map(|d| set.iter().map(move |&m| d as f64 + (m as f64).log10()))
                .filter(|&v| inside(v))
                .count()
        };
        if count(&labelled) < 3 {
            labelled = (1..=9).collect();
        }
        for d in d0..=d1 {
            for m in 1..=9 {
                let v = d as f64 + (m as f64).log10();
                if !inside(v) {
                    continue;
                }
                if labelled.contains(&m) {
                    let x = m as f64 * 10f64.powi(d);
                    let label = if (-3..=5).contains(&d) {
                        fixed(x, (-d).max(0) as usize)
                    } else {
                        format!("{m}×10{}", superscript(d))
                    };
                    major.push((v, label));
                } else {
                    minor.push(v);
                }
            }
        }
    }
    Ticks { major, minor }
}
