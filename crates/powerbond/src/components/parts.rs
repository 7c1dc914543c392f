//! Small helpers shared by the component files: `const` constructors for the port,
//! parameter and signal tables, structural choices read when the model is built, and
//! literal parameter checks.

use crate::components::{Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::{ErrorKind, ModelError};
use crate::units::Dimension;

pub(crate) use crate::components::hydraulic::{check, literal};

/// A parameter row.
pub(crate) const fn pd(
    name: &'static str,
    unit: &'static str,
    dim: Dimension,
    default: Option<&'static str>,
    description: &'static str,
) -> ParamDef {
    ParamDef {
        name,
        unit,
        dim,
        default,
        description,
    }
}

/// A power port row.
pub(crate) const fn port(name: &'static str, domain: Domain, description: &'static str) -> PortDef {
    PortDef {
        name,
        domain,
        description,
    }
}

/// A signal input or output row.
pub(crate) const fn sig(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
) -> SignalDef {
    SignalDef {
        name,
        unit,
        description,
    }
}

/// A structural choice of an instance (an order, a variant): the parameter must be
/// written as a plain integer among `allowed`, since it fixes the structure of the
/// expansion. The error names the instance, the parameter and the place.
pub(crate) fn choice(ex: &Expansion<'_>, param: &str, allowed: &[i64]) -> Result<i64, ModelError> {
    let list = allowed
        .iter()
        .map(|a| a.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    match literal(ex, param) {
        Some((v, loc)) => {
            let k = v.round() as i64;
            if (v - k as f64).abs() > 0.0 || !allowed.contains(&k) {
                Err(ModelError::new(
                    ErrorKind::NonPhysical,
                    loc,
                    format!(
                        "component '{}' ({}), parameter '{param}' is {v}; it must be one of {list}",
                        ex.name, ex.def.type_name
                    ),
                ))
            } else {
                Ok(k)
            }
        }
        None => Err(ex.error(
            ErrorKind::Type,
            format!(
                "component '{}' ({}), parameter '{param}' must be written as a number (one of {list}): it fixes the structure of the component",
                ex.name, ex.def.type_name
            ),
        )),
    }
}

/// Check that the literal values of two parameters satisfy `lo < hi` (when both are
/// written as numbers); the error names the instance and the upper one's place.
pub(crate) fn check_order(ex: &Expansion<'_>, lo: &str, hi: &str) -> Result<(), ModelError> {
    if let (Some((a, _)), Some((b, loc))) = (literal(ex, lo), literal(ex, hi)) {
        if a >= b {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc,
                format!(
                    "component '{}' ({}): '{lo}' is {a} and '{hi}' is {b}; '{lo}' must be less than '{hi}'",
                    ex.name, ex.def.type_name
                ),
            ));
        }
    }
    Ok(())
}

/// Positive literal parameters (`> 0`) and non-negative ones (`>= 0`).
pub(crate) fn check_signs(
    ex: &Expansion<'_>,
    positive: &[&str],
    nonneg: &[&str],
) -> Result<(), ModelError> {
    for p in positive {
        let unit = unit_of(ex, p);
        check(ex, p, unit, |v| v > 0.0, "positive")?;
    }
    for p in nonneg {
        let unit = unit_of(ex, p);
        check(ex, p, unit, |v| v >= 0.0, "zero or positive")?;
    }
    Ok(())
}

fn unit_of(ex: &Expansion<'_>, p: &str) -> &'static str {
    ex.def
        .params
        .iter()
        .find(|d| d.name == p)
        .map(|d| d.unit)
        .unwrap_or("")
}

/// A signal input that may also be written as a quantity (`"10 N"`, read as `10[N]`), or
/// an expression as usual.
pub(crate) fn input_q(ex: &Expansion<'_>, name: &str) -> Result<String, ModelError> {
    let s = ex.input(name)?;
    let inner = s.trim_start_matches('(').trim_end_matches(')').trim();
    if let Some((num, unit)) = inner.split_once(char::is_whitespace) {
        if crate::units::parse_quantity(inner).is_ok() && num.parse::<f64>().is_ok() {
            return Ok(format!("({num}[{}])", unit.trim()));
        }
    }
    Ok(s)
}
