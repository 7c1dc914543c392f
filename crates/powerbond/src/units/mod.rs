//! Physical units for parameter values in model files.
//!
//! A parameter value is written as a number followed by an optional unit
//! expression, e.g. `"70 bar"`, `"38 L/min"`, `"1e-12 m^3/(s*Pa)"` or
//! `"2000 N s/m"`. [`parse_quantity`] turns such a string into a
//! [`Quantity`]: the magnitude in coherent SI units plus its [`Dimension`]
//! (exponents of the seven SI base units). [`parse_expecting`] additionally
//! checks the dimension and returns the SI magnitude; [`parse_unit`] parses a
//! unit expression on its own.
//!
//! # Grammar
//!
//! ```text
//! quantity := ws* number (ws* unit-expr)? ws*
//! number   := [+-]? (digits | digits '.' digits? | '.' digits) ([eE] [+-]? digits)?
//! unit-expr:= term (op? term)*          -- no op (whitespace/adjacency) means '*'
//! op       := '*' | '·' | '⋅' | '/'
//! term     := factor (('^' int) | superscript-int)?
//! int      := [+-]? digits | '(' [+-]? digits ')'
//! factor   := unit | '1' | '(' unit-expr ')'
//! ```
//!
//! * Multiplication and division have the same precedence and associate to
//!   the left: `N/m/s` is `N/(m s)`, `N s/m` is `(N s)/m`, and — note —
//!   `kg/m s` is `(kg/m) s`. Use parentheses (`kg/(m s)`) when in doubt.
//! * Exponents are integers (`m^3`, `s^-2`, `s^(-2)`, `m²`, `s⁻¹`), at most
//!   one per factor, with magnitude at most 127.
//! * The only number allowed inside a unit expression is `1`, as in `1/s`.
//! * Parentheses may be nested at most [`MAX_DEPTH`] levels.
//! * A bare number is dimensionless. `nan`, `inf` and values that are not
//!   finite after conversion (e.g. `1e999`) are rejected.
//! * Names are case-sensitive: `M` is mega, `m` is milli or metre.
//!
//! # Prefixes
//!
//! SI prefixes may precede the units marked "yes" in the table below:
//! `Y` 1e24, `Z` 1e21, `E` 1e18, `P` 1e15, `T` 1e12, `G` 1e9, `M` 1e6,
//! `k` 1e3, `h` 1e2, `da` 1e1, `d` 1e-1, `c` 1e-2, `m` 1e-3,
//! `u`/`µ`/`μ` 1e-6, `n` 1e-9, `p` 1e-12, `f` 1e-15, `a` 1e-18.
//!
//! A name is first looked up exactly in the table, so `min` is the minute
//! (not milli-inch), `Pa` the pascal, `h` the hour, `cd` the candela and `Nm`
//! the newton metre (`nm` is the nanometre). Otherwise it is split into a
//! prefix and a prefixable unit; the table is built so that this split is
//! unique (a unit test checks it), e.g. `mm`, `cSt`, `kHz`, `uF`, `dam`.
//! A prefix may not stand alone and at most one prefix is allowed.
//!
//! # Units
//!
//! | Symbol | Quantity | Value in SI | Prefixes |
//! |--------|----------|-------------|----------|
//! | `m` | length | 1 m | yes |
//! | `g` | mass | 1e-3 kg | yes |
//! | `s` | time | 1 s | yes |
//! | `A` | current | 1 A | yes |
//! | `K` | temperature | 1 K | yes |
//! | `mol` | amount of substance | 1 mol | yes |
//! | `cd` | luminous intensity | 1 cd | yes |
//! | `rad` | angle | 1 (dimensionless) | yes |
//! | `N` | force | 1 kg m s^-2 | yes |
//! | `Pa` | pressure | 1 N/m^2 | yes |
//! | `J` | energy | 1 N m | yes |
//! | `W` | power | 1 J/s | yes |
//! | `V` | voltage | 1 W/A | yes |
//! | `Ohm`, `Ω` (U+2126 or U+03A9) | resistance | 1 V/A | yes |
//! | `F` | capacitance | 1 C/V | yes |
//! | `H` | inductance | 1 V s/A | yes |
//! | `C` | charge | 1 A s | yes |
//! | `Wb` | magnetic flux | 1 V s | yes |
//! | `Hz` | frequency | 1 s^-1 | yes |
//! | `L`, `l` | volume (litre) | 1e-3 m^3 | yes |
//! | `bar` | pressure | 1e5 Pa | yes |
//! | `St` | kinematic viscosity (stokes) | 1e-4 m^2/s | yes |
//! | `P` | dynamic viscosity (poise) | 0.1 Pa s | yes |
//! | `Nm` | torque (newton metre) | 1 N m | yes |
//! | `min` | time (minute) | 60 s | no |
//! | `h` | time (hour) | 3600 s | no |
//! | `in` | length (inch) | 0.0254 m | no |
//! | `ft` | length (foot) | 0.3048 m | no |
//! | `lb` | mass (pound) | 0.45359237 kg | no |
//! | `lbf` | force (pound-force) | 4.4482216152605 N | no |
//! | `psi` | pressure (lbf/in^2) | 6894.757293168362 Pa | no |
//! | `gal` | volume (US gallon, 231 in^3) | 3.785411784e-3 m^3 | no |
//! | `cc` | volume (cm^3) | 1e-6 m^3 | no |
//! | `hp` | power (mechanical, 550 ft lbf/s) | 745.6998715822702 W | no |
//! | `atm` | pressure (standard atmosphere) | 101325 Pa | no |
//! | `deg`, `°` | angle | pi/180 | no |
//! | `rev` | angle (revolution) | 2 pi | no |
//! | `rpm` | angular velocity (rev/min) | 2 pi/60 s^-1 | no |
//!
//! Angles are dimensionless (radians are 1), so `rpm` and `rad/s` have
//! dimension 1/s like `Hz`. Temperature offsets (`degC`, `degF`, `°C`, `°F`,
//! `℃`, `℉`) are rejected with [`UnitError::TemperatureOffset`]: give absolute
//! temperatures in K. The day is deliberately not supported so that `d`
//! only ever means deci.
//!
//! To add a unit, append a row to the private `UNITS` list (and to the table
//! above; a test checks the two agree).
//!
//! # Errors
//!
//! Every [`UnitError`] carries the byte offset (0-based) into the parsed
//! string where the problem is, available via [`UnitError::offset`] and shown
//! as "column" in the message. For ASCII input the byte offset is the column.

mod dimension;
mod parse;
mod table;
#[cfg(test)]
mod tests;

pub use dimension::Dimension;
use parse::{parse_quantity_spanned, Parser};

/// Maximum nesting depth of parentheses in a unit expression.
pub const MAX_DEPTH: usize = 64;

/// A parsed value: SI magnitude and its dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// Magnitude in coherent SI units (e.g. Pa for pressure, m^3/s for flow).
    pub value: f64,
    /// Dimension of the value.
    pub dim: Dimension,
}

impl std::str::FromStr for Quantity {
    type Err = UnitError;
    /// Same as [`parse_quantity`].
    fn from_str(s: &str) -> Result<Quantity, UnitError> {
        parse_quantity(s)
    }
}

/// Error from parsing a value or unit. Every variant carries `offset`, the
/// 0-based byte offset into the parsed string where the problem is (shown as
/// "column" in the message).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// No number where one was expected (also for empty input).
    #[error("expected a number at column {offset}")]
    ExpectedNumber {
        /// Byte offset of the problem.
        offset: usize,
    },
    /// The number is NaN or infinite, or the SI value overflows.
    #[error("value is not finite at column {offset}")]
    NotFinite {
        /// Byte offset of the number (or of the unit expression).
        offset: usize,
    },
    /// A unit name that is not in the unit table.
    #[error("unknown unit '{unit}' at column {offset}")]
    UnknownUnit {
        /// The unit name as written.
        unit: String,
        /// Byte offset of the name.
        offset: usize,
    },
    /// A temperature scale with an offset (degC, degF, ...).
    #[error(
        "temperature offset unit '{unit}' at column {offset} is not supported; \
         give absolute temperatures in K"
    )]
    TemperatureOffset {
        /// The unit name as written.
        unit: String,
        /// Byte offset of the name.
        offset: usize,
    },
    /// A character that cannot appear here.
    #[error("unexpected character '{ch}' at column {offset}")]
    UnexpectedChar {
        /// The offending character.
        ch: char,
        /// Byte offset of the character.
        offset: usize,
    },
    /// A unit was expected (after an operator, inside `()`, ...).
    #[error("expected a unit at column {offset}")]
    ExpectedUnit {
        /// Byte offset of the problem.
        offset: usize,
    },
    /// A `(` without `)` or a `)` without `(`.
    #[error("unbalanced parenthesis at column {offset}")]
    UnbalancedParen {
        /// Byte offset of the unmatched parenthesis.
        offset: usize,
    },
    /// Missing or non-integer exponent after `^`.
    #[error("exponent must be an integer at column {offset}")]
    BadExponent {
        /// Byte offset of the exponent.
        offset: usize,
    },
    /// Exponent too large, or the resulting dimension exponents overflow.
    #[error("exponent out of range at column {offset}")]
    ExponentOutOfRange {
        /// Byte offset of the exponent (or operator).
        offset: usize,
    },
    /// A number other than `1` inside a unit expression.
    #[error("only the number 1 may appear in a unit expression (as in '1/s'), at column {offset}")]
    NumberInUnit {
        /// Byte offset of the number.
        offset: usize,
    },
    /// Parentheses nested more than [`MAX_DEPTH`] levels.
    #[error(
        "parentheses nested too deeply (more than {} levels) at column {offset}",
        MAX_DEPTH
    )]
    TooDeep {
        /// Byte offset of the first parenthesis beyond the limit.
        offset: usize,
    },
    /// The value's dimension is not the expected one ([`parse_expecting`]).
    #[error("{}", mismatch_message(.unit, .found, .expected))]
    DimensionMismatch {
        /// The unit expression as written (empty for a bare number).
        unit: String,
        /// Dimension of the value.
        found: Dimension,
        /// Dimension the caller expected.
        expected: Dimension,
        /// Byte offset of the unit expression (end of the number if none).
        offset: usize,
    },
}

fn mismatch_message(unit: &str, found: &Dimension, expected: &Dimension) -> String {
    if unit.is_empty() {
        format!(
            "value has no unit (dimensionless), expected {}",
            expected.describe()
        )
    } else {
        format!(
            "unit '{unit}' is {}, expected {}",
            found.describe(),
            expected.describe()
        )
    }
}

impl UnitError {
    /// Byte offset (0-based column for ASCII input) of the problem.
    pub fn offset(&self) -> usize {
        match self {
            UnitError::ExpectedNumber { offset }
            | UnitError::NotFinite { offset }
            | UnitError::UnknownUnit { offset, .. }
            | UnitError::TemperatureOffset { offset, .. }
            | UnitError::UnexpectedChar { offset, .. }
            | UnitError::ExpectedUnit { offset }
            | UnitError::UnbalancedParen { offset }
            | UnitError::BadExponent { offset }
            | UnitError::ExponentOutOfRange { offset }
            | UnitError::NumberInUnit { offset }
            | UnitError::TooDeep { offset }
            | UnitError::DimensionMismatch { offset, .. } => *offset,
        }
    }
}

/// Parse "number [unit-expression]"; a bare number is dimensionless.
///
/// The returned [`Quantity::value`] is in coherent SI units (Pa, m^3/s,
/// m^2/s, ...), e.g. `"70 bar"` gives 7e6 with [`Dimension::PRESSURE`]
/// and `"38 L/min"` gives 6.333e-4 with [`Dimension::VOLUME_FLOW`].
/// See the [module docs](self) for the grammar and the unit table.
pub fn parse_quantity(s: &str) -> Result<Quantity, UnitError> {
    parse_quantity_spanned(s).map(|(q, _, _)| q)
}

/// Parse a unit expression alone ("L/min", "m^3/(s Pa)"): returns the SI
/// factor (SI value of one such unit, e.g. 1e-3/60 m^3/s for `L/min`) and
/// the dimension. Error offsets are relative to `s`. An empty expression is
/// an error ([`UnitError::ExpectedUnit`]); use `"1"` for dimensionless.
pub fn parse_unit(s: &str) -> Result<(f64, Dimension), UnitError> {
    let scale = Parser::new(s, 0).full_unit()?;
    let factor = scale.si();
    if !factor.is_finite() || factor == 0.0 {
        let offset = s.len() - s.trim_start().len();
        return Err(UnitError::NotFinite { offset });
    }
    Ok((factor, scale.dim))
}

/// Convert a quantity to SI checking the expected dimension; the error says
/// e.g. "unit 'L/min' is volume flow (m^3/s), expected pressure (Pa)".
///
/// Returns the magnitude in coherent SI units of `expected` (e.g. Pa for
/// [`Dimension::PRESSURE`]). A bare number is accepted only when `expected`
/// is [`Dimension::NONE`] (which includes angles).
pub fn parse_expecting(s: &str, expected: Dimension) -> Result<f64, UnitError> {
    let (q, unit_start, unit_end) = parse_quantity_spanned(s)?;
    if q.dim != expected {
        return Err(UnitError::DimensionMismatch {
            unit: s[unit_start..unit_end].to_string(),
            found: q.dim,
            expected,
            offset: unit_start,
        });
    }
    Ok(q.value)
}
