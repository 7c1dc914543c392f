//! Units (placeholder, being written in the `units` branch).
//!
//! Temporary stand-in so that the expression parser's `number[unit]` syntax compiles
//! in this branch; it knows only `bar`, `Pa`, `mm` and `L/min` and is to be replaced
//! by the real module at merge time.

/// Physical dimension (placeholder).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dimension;

/// Error from parsing a unit (placeholder).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown unit '{0}'")]
pub struct UnitError(pub String);

/// SI factor and dimension of a unit expression (placeholder: four units only).
pub fn parse_unit(s: &str) -> Result<(f64, Dimension), UnitError> {
    let f = match s.trim() {
        "bar" => 1e5,
        "Pa" => 1.0,
        "mm" => 1e-3,
        "L/min" => 1e-3 / 60.0,
        other => return Err(UnitError(other.to_string())),
    };
    Ok((f, Dimension))
}
