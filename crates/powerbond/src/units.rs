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

use std::f64::consts::PI;
use std::fmt;

/// Maximum nesting depth of parentheses in a unit expression.
pub const MAX_DEPTH: usize = 64;

/// Largest magnitude of an exponent written in a unit expression.
const MAX_EXPONENT: i32 = 127;

/// Exponents of the SI base units (m, kg, s, A, K, mol, cd).
///
/// `exps[0]` is the exponent of the metre, `exps[1]` of the kilogram,
/// `exps[2]` of the second, `exps[3]` of the ampere, `exps[4]` of the kelvin,
/// `exps[5]` of the mole and `exps[6]` of the candela. The named constants
/// give the dimensions of the quantities a bond graph uses; their docs state
/// the SI unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dimension {
    /// Exponents of m, kg, s, A, K, mol, cd, in that order.
    pub exps: [i8; 7],
}

impl Dimension {
    /// Builds a dimension from the exponents of m, kg, s, A, K, mol, cd.
    pub const fn new(m: i8, kg: i8, s: i8, a: i8, k: i8, mol: i8, cd: i8) -> Dimension {
        Dimension {
            exps: [m, kg, s, a, k, mol, cd],
        }
    }

    /// Dimensionless (SI unit 1).
    pub const NONE: Dimension = Dimension::new(0, 0, 0, 0, 0, 0, 0);
    /// Length (m).
    pub const LENGTH: Dimension = Dimension::new(1, 0, 0, 0, 0, 0, 0);
    /// Mass (kg).
    pub const MASS: Dimension = Dimension::new(0, 1, 0, 0, 0, 0, 0);
    /// Time (s).
    pub const TIME: Dimension = Dimension::new(0, 0, 1, 0, 0, 0, 0);
    /// Electric current (A).
    pub const CURRENT: Dimension = Dimension::new(0, 0, 0, 1, 0, 0, 0);
    /// Thermodynamic temperature (K).
    pub const TEMPERATURE: Dimension = Dimension::new(0, 0, 0, 0, 1, 0, 0);
    /// Amount of substance (mol).
    pub const AMOUNT: Dimension = Dimension::new(0, 0, 0, 0, 0, 1, 0);
    /// Luminous intensity (cd).
    pub const LUMINOUS_INTENSITY: Dimension = Dimension::new(0, 0, 0, 0, 0, 0, 1);
    /// Area (m^2).
    pub const AREA: Dimension = Dimension::new(2, 0, 0, 0, 0, 0, 0);
    /// Volume (m^3).
    pub const VOLUME: Dimension = Dimension::new(3, 0, 0, 0, 0, 0, 0);
    /// Velocity (m/s).
    pub const VELOCITY: Dimension = Dimension::new(1, 0, -1, 0, 0, 0, 0);
    /// Acceleration (m/s^2).
    pub const ACCELERATION: Dimension = Dimension::new(1, 0, -2, 0, 0, 0, 0);
    /// Force (N = kg m/s^2).
    pub const FORCE: Dimension = Dimension::new(1, 1, -2, 0, 0, 0, 0);
    /// Pressure (Pa = N/m^2).
    pub const PRESSURE: Dimension = Dimension::new(-1, 1, -2, 0, 0, 0, 0);
    /// Volume flow rate (m^3/s).
    pub const VOLUME_FLOW: Dimension = Dimension::new(3, 0, -1, 0, 0, 0, 0);
    /// Mass flow rate (kg/s); same dimension as [`Dimension::DAMPING`].
    pub const MASS_FLOW: Dimension = Dimension::new(0, 1, -1, 0, 0, 0, 0);
    /// Energy (J = N m); same dimension as [`Dimension::TORQUE`].
    pub const ENERGY: Dimension = Dimension::new(2, 1, -2, 0, 0, 0, 0);
    /// Power (W = J/s).
    pub const POWER: Dimension = Dimension::new(2, 1, -3, 0, 0, 0, 0);
    /// Frequency (Hz = 1/s).
    pub const FREQUENCY: Dimension = Dimension::new(0, 0, -1, 0, 0, 0, 0);
    /// Plane angle (rad); dimensionless, equal to [`Dimension::NONE`].
    pub const ANGLE: Dimension = Dimension::NONE;
    /// Angular velocity (rad/s = 1/s); same dimension as [`Dimension::FREQUENCY`].
    pub const ANGULAR_VELOCITY: Dimension = Dimension::new(0, 0, -1, 0, 0, 0, 0);
    /// Angular acceleration (rad/s^2 = 1/s^2).
    pub const ANGULAR_ACCELERATION: Dimension = Dimension::new(0, 0, -2, 0, 0, 0, 0);
    /// Torque (N m); same dimension as [`Dimension::ENERGY`].
    pub const TORQUE: Dimension = Dimension::new(2, 1, -2, 0, 0, 0, 0);
    /// Rotational stiffness (N m/rad = N m); same dimension as [`Dimension::TORQUE`].
    pub const ROT_STIFFNESS: Dimension = Dimension::new(2, 1, -2, 0, 0, 0, 0);
    /// Voltage (V = W/A).
    pub const VOLTAGE: Dimension = Dimension::new(2, 1, -3, -1, 0, 0, 0);
    /// Electric resistance (Ohm = V/A).
    pub const RESISTANCE: Dimension = Dimension::new(2, 1, -3, -2, 0, 0, 0);
    /// Inductance (H = V s/A).
    pub const INDUCTANCE: Dimension = Dimension::new(2, 1, -2, -2, 0, 0, 0);
    /// Capacitance (F = C/V).
    pub const CAPACITANCE: Dimension = Dimension::new(-2, -1, 4, 2, 0, 0, 0);
    /// Electric charge (C = A s).
    pub const CHARGE: Dimension = Dimension::new(0, 0, 1, 1, 0, 0, 0);
    /// Magnetic flux / flux linkage (Wb = V s).
    pub const MAGNETIC_FLUX: Dimension = Dimension::new(2, 1, -2, -1, 0, 0, 0);
    /// Density (kg/m^3).
    pub const DENSITY: Dimension = Dimension::new(-3, 1, 0, 0, 0, 0, 0);
    /// Dynamic viscosity (Pa s).
    pub const DYNAMIC_VISCOSITY: Dimension = Dimension::new(-1, 1, -1, 0, 0, 0, 0);
    /// Kinematic viscosity (m^2/s).
    pub const KINEMATIC_VISCOSITY: Dimension = Dimension::new(2, 0, -1, 0, 0, 0, 0);
    /// Translational stiffness (N/m).
    pub const STIFFNESS: Dimension = Dimension::new(0, 1, -2, 0, 0, 0, 0);
    /// Translational damping (N s/m); same dimension as [`Dimension::MASS_FLOW`].
    pub const DAMPING: Dimension = Dimension::new(0, 1, -1, 0, 0, 0, 0);
    /// Rotational damping (N m s/rad = N m s).
    pub const ROT_DAMPING: Dimension = Dimension::new(2, 1, -1, 0, 0, 0, 0);
    /// Angular momentum (N m s); same dimension as [`Dimension::ROT_DAMPING`].
    pub const ANGULAR_MOMENTUM: Dimension = Dimension::new(2, 1, -1, 0, 0, 0, 0);
    /// Moment of inertia (kg m^2).
    pub const INERTIA: Dimension = Dimension::new(2, 1, 0, 0, 0, 0, 0);
    /// Hydraulic resistance (Pa s/m^3).
    pub const HYD_RESISTANCE: Dimension = Dimension::new(-4, 1, -1, 0, 0, 0, 0);
    /// Hydraulic capacitance (m^3/Pa).
    pub const HYD_CAPACITANCE: Dimension = Dimension::new(4, -1, 2, 0, 0, 0, 0);
    /// Hydraulic inertance (Pa s^2/m^3).
    pub const HYD_INERTANCE: Dimension = Dimension::new(-4, 1, 0, 0, 0, 0, 0);
    /// Hydraulic conductance (m^3/(s Pa)).
    pub const HYD_CONDUCTANCE: Dimension = Dimension::new(4, -1, 1, 0, 0, 0, 0);
    /// Linear momentum (N s = kg m/s).
    pub const MOMENTUM: Dimension = Dimension::new(1, 1, -1, 0, 0, 0, 0);

    /// Product of two dimensions (exponents added).
    ///
    /// Exponents saturate at the `i8` range instead of overflowing.
    pub const fn mul(self, o: Dimension) -> Dimension {
        let mut exps = [0i8; 7];
        let mut i = 0;
        while i < 7 {
            exps[i] = self.exps[i].saturating_add(o.exps[i]);
            i += 1;
        }
        Dimension { exps }
    }

    /// Quotient of two dimensions (exponents subtracted).
    ///
    /// Exponents saturate at the `i8` range instead of overflowing.
    pub const fn div(self, o: Dimension) -> Dimension {
        self.mul(o.inv())
    }

    /// Integer power of a dimension (exponents multiplied by `n`).
    ///
    /// Exponents saturate at the `i8` range instead of overflowing.
    pub const fn powi(self, n: i32) -> Dimension {
        let mut exps = [0i8; 7];
        let mut i = 0;
        while i < 7 {
            let e = (self.exps[i] as i64) * (n as i64);
            exps[i] = if e > i8::MAX as i64 {
                i8::MAX
            } else if e < i8::MIN as i64 {
                i8::MIN
            } else {
                e as i8
            };
            i += 1;
        }
        Dimension { exps }
    }

    /// Reciprocal dimension (exponents negated; `-128` saturates to `127`).
    pub const fn inv(self) -> Dimension {
        let mut exps = [0i8; 7];
        let mut i = 0;
        while i < 7 {
            exps[i] = self.exps[i].saturating_neg();
            i += 1;
        }
        Dimension { exps }
    }

    /// Whether this is [`Dimension::NONE`].
    pub const fn is_dimensionless(&self) -> bool {
        let mut i = 0;
        while i < 7 {
            if self.exps[i] != 0 {
                return false;
            }
            i += 1;
        }
        true
    }

    /// Human-readable description for error messages: the quantity name and
    /// SI unit for known dimensions, e.g. `"pressure (Pa)"`, otherwise the SI
    /// form from [`Display`](fmt::Display), e.g. `"kg m^-5"`.
    pub fn describe(&self) -> String {
        match KNOWN_DIMENSIONS.iter().find(|(d, _)| d == self) {
            Some((_, name)) => (*name).to_string(),
            None => self.to_string(),
        }
    }

    fn checked_mul(self, o: Dimension) -> Option<Dimension> {
        let mut exps = [0i8; 7];
        for (i, e) in exps.iter_mut().enumerate() {
            *e = fit_exponent(i32::from(self.exps[i]) + i32::from(o.exps[i]))?;
        }
        Some(Dimension { exps })
    }

    fn checked_div(self, o: Dimension) -> Option<Dimension> {
        let mut exps = [0i8; 7];
        for (i, e) in exps.iter_mut().enumerate() {
            *e = fit_exponent(i32::from(self.exps[i]) - i32::from(o.exps[i]))?;
        }
        Some(Dimension { exps })
    }

    fn checked_powi(self, n: i32) -> Option<Dimension> {
        let mut exps = [0i8; 7];
        for (i, e) in exps.iter_mut().enumerate() {
            *e = fit_exponent(i32::from(self.exps[i]).checked_mul(n)?)?;
        }
        Some(Dimension { exps })
    }
}

impl std::ops::Mul for Dimension {
    type Output = Dimension;
    /// Same as [`Dimension::mul`].
    fn mul(self, o: Dimension) -> Dimension {
        Dimension::mul(self, o)
    }
}

impl std::ops::Div for Dimension {
    type Output = Dimension;
    /// Same as [`Dimension::div`].
    fn div(self, o: Dimension) -> Dimension {
        Dimension::div(self, o)
    }
}

/// Known quantities for [`Dimension::describe`]; dimensions are distinct.
const KNOWN_DIMENSIONS: &[(Dimension, &str)] = &[
    (Dimension::NONE, "dimensionless (1)"),
    (Dimension::LENGTH, "length (m)"),
    (Dimension::MASS, "mass (kg)"),
    (Dimension::TIME, "time (s)"),
    (Dimension::CURRENT, "current (A)"),
    (Dimension::TEMPERATURE, "temperature (K)"),
    (Dimension::AMOUNT, "amount of substance (mol)"),
    (Dimension::LUMINOUS_INTENSITY, "luminous intensity (cd)"),
    (Dimension::AREA, "area (m^2)"),
    (Dimension::VOLUME, "volume (m^3)"),
    (Dimension::VELOCITY, "velocity (m/s)"),
    (Dimension::ACCELERATION, "acceleration (m/s^2)"),
    (Dimension::FORCE, "force (N)"),
    (Dimension::PRESSURE, "pressure (Pa)"),
    (Dimension::VOLUME_FLOW, "volume flow (m^3/s)"),
    (Dimension::MASS_FLOW, "mass flow or damping (kg/s = N s/m)"),
    (Dimension::ENERGY, "energy or torque (J = N m)"),
    (Dimension::POWER, "power (W)"),
    (Dimension::FREQUENCY, "frequency or angular velocity (1/s)"),
    (
        Dimension::ANGULAR_ACCELERATION,
        "angular acceleration (1/s^2)",
    ),
    (Dimension::VOLTAGE, "voltage (V)"),
    (Dimension::RESISTANCE, "resistance (Ohm)"),
    (Dimension::INDUCTANCE, "inductance (H)"),
    (Dimension::CAPACITANCE, "capacitance (F)"),
    (Dimension::CHARGE, "charge (C)"),
    (Dimension::MAGNETIC_FLUX, "magnetic flux (Wb = V s)"),
    (Dimension::DENSITY, "density (kg/m^3)"),
    (Dimension::DYNAMIC_VISCOSITY, "dynamic viscosity (Pa s)"),
    (
        Dimension::KINEMATIC_VISCOSITY,
        "kinematic viscosity (m^2/s)",
    ),
    (Dimension::STIFFNESS, "stiffness (N/m)"),
    (
        Dimension::ROT_DAMPING,
        "rotational damping or angular momentum (N m s)",
    ),
    (Dimension::INERTIA, "moment of inertia (kg m^2)"),
    (Dimension::HYD_RESISTANCE, "hydraulic resistance (Pa s/m^3)"),
    (Dimension::HYD_CAPACITANCE, "hydraulic capacitance (m^3/Pa)"),
    (Dimension::HYD_INERTANCE, "hydraulic inertance (Pa s^2/m^3)"),
    (
        Dimension::HYD_CONDUCTANCE,
        "hydraulic conductance (m^3/(s Pa))",
    ),
    (Dimension::MOMENTUM, "momentum (N s)"),
];

impl fmt::Display for Dimension {
    /// SI form with base units in the order kg m s A K mol cd, exponent 1
    /// omitted, e.g. `"kg m^-1 s^-2"` for pressure; `"1"` if dimensionless.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // (index into exps, symbol) in display order.
        const ORDER: [(usize, &str); 7] = [
            (1, "kg"),
            (0, "m"),
            (2, "s"),
            (3, "A"),
            (4, "K"),
            (5, "mol"),
            (6, "cd"),
        ];
        let mut first = true;
        for (i, sym) in ORDER {
            let e = self.exps[i];
            if e == 0 {
                continue;
            }
            if !first {
                f.write_str(" ")?;
            }
            first = false;
            if e == 1 {
                f.write_str(sym)?;
            } else {
                write!(f, "{sym}^{e}")?;
            }
        }
        if first {
            f.write_str("1")?;
        }
        Ok(())
    }
}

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

// ---------------------------------------------------------------------------
// Unit table
// ---------------------------------------------------------------------------

/// One row of the unit table: SI value is `factor * 10^decade`.
struct UnitDef {
    name: &'static str,
    factor: f64,
    decade: i32,
    dim: Dimension,
    prefixable: bool,
}

const fn unit(
    name: &'static str,
    factor: f64,
    decade: i32,
    dim: Dimension,
    prefixable: bool,
) -> UnitDef {
    UnitDef {
        name,
        factor,
        decade,
        dim,
        prefixable,
    }
}

/// Pound-force in newtons (exact by definition).
const LBF: f64 = 4.4482216152605;

/// The unit table (documented in the module docs; keep the two in sync).
static UNITS: &[UnitDef] = &[
    // SI base units (the kilogram is the prefixed gram).
    unit("m", 1.0, 0, Dimension::LENGTH, true),
    unit("g", 1.0, -3, Dimension::MASS, true),
    unit("s", 1.0, 0, Dimension::TIME, true),
    unit("A", 1.0, 0, Dimension::CURRENT, true),
    unit("K", 1.0, 0, Dimension::TEMPERATURE, true),
    unit("mol", 1.0, 0, Dimension::AMOUNT, true),
    unit("cd", 1.0, 0, Dimension::LUMINOUS_INTENSITY, true),
    unit("rad", 1.0, 0, Dimension::ANGLE, true),
    // Derived SI units.
    unit("N", 1.0, 0, Dimension::FORCE, true),
    unit("Pa", 1.0, 0, Dimension::PRESSURE, true),
    unit("J", 1.0, 0, Dimension::ENERGY, true),
    unit("W", 1.0, 0, Dimension::POWER, true),
    unit("V", 1.0, 0, Dimension::VOLTAGE, true),
    unit("Ohm", 1.0, 0, Dimension::RESISTANCE, true),
    unit("\u{2126}", 1.0, 0, Dimension::RESISTANCE, true), // Ω OHM SIGN
    unit("\u{03A9}", 1.0, 0, Dimension::RESISTANCE, true), // Ω GREEK CAPITAL OMEGA
    unit("F", 1.0, 0, Dimension::CAPACITANCE, true),
    unit("H", 1.0, 0, Dimension::INDUCTANCE, true),
    unit("C", 1.0, 0, Dimension::CHARGE, true),
    unit("Wb", 1.0, 0, Dimension::MAGNETIC_FLUX, true),
    unit("Hz", 1.0, 0, Dimension::FREQUENCY, true),
    unit("Nm", 1.0, 0, Dimension::TORQUE, true),
    // Accepted non-coherent metric units.
    unit("L", 1.0, -3, Dimension::VOLUME, true),
    unit("l", 1.0, -3, Dimension::VOLUME, true),
    unit("bar", 1.0, 5, Dimension::PRESSURE, true),
    unit("St", 1.0, -4, Dimension::KINEMATIC_VISCOSITY, true),
    unit("P", 1.0, -1, Dimension::DYNAMIC_VISCOSITY, true),
    unit("cc", 1.0, -6, Dimension::VOLUME, false),
    unit("min", 60.0, 0, Dimension::TIME, false),
    unit("h", 3600.0, 0, Dimension::TIME, false),
    unit("atm", 101325.0, 0, Dimension::PRESSURE, false),
    // Angles.
    unit("deg", PI / 180.0, 0, Dimension::ANGLE, false),
    unit("\u{00B0}", PI / 180.0, 0, Dimension::ANGLE, false), // °
    unit("rev", 2.0 * PI, 0, Dimension::ANGLE, false),
    unit(
        "rpm",
        2.0 * PI / 60.0,
        0,
        Dimension::ANGULAR_VELOCITY,
        false,
    ),
    // US customary / imperial.
    unit("in", 0.0254, 0, Dimension::LENGTH, false),
    unit("ft", 0.3048, 0, Dimension::LENGTH, false),
    unit("lb", 0.45359237, 0, Dimension::MASS, false),
    unit("lbf", LBF, 0, Dimension::FORCE, false),
    unit("psi", 6894.757293168362, 0, Dimension::PRESSURE, false),
    unit("gal", 3.785411784e-3, 0, Dimension::VOLUME, false),
    unit("hp", 745.6998715822702, 0, Dimension::POWER, false),
];

/// Temperature scales with an offset, rejected with a hint to use K.
const TEMPERATURE_OFFSETS: &[&str] = &["degC", "degF", "°C", "°F", "℃", "℉", "degR"];

/// SI prefixes as (symbol, power of ten). Multi-character prefixes first.
const PREFIXES: &[(&str, i32)] = &[
    ("da", 1),
    ("Y", 24),
    ("Z", 21),
    ("E", 18),
    ("P", 15),
    ("T", 12),
    ("G", 9),
    ("M", 6),
    ("k", 3),
    ("h", 2),
    ("d", -1),
    ("c", -2),
    ("m", -3),
    ("u", -6),
    ("\u{00B5}", -6), // µ MICRO SIGN
    ("\u{03BC}", -6), // μ GREEK SMALL MU
    ("n", -9),
    ("p", -12),
    ("f", -15),
    ("a", -18),
];

/// Exact powers of ten 1e0 ..= 1e22 (all exactly representable).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `x * 10^d`, dividing by exact powers of ten for negative `d` so that e.g.
/// `27 * 10^-6` rounds exactly like the literal `27e-6`.
fn apply_decade(mut x: f64, mut d: i32) -> f64 {
    while d > 22 && x.is_finite() && x != 0.0 {
        x *= 1e22;
        d -= 22;
    }
    while d < -22 && x.is_finite() && x != 0.0 {
        x /= 1e22;
        d += 22;
    }
    let d = d.clamp(-22, 22);
    if d >= 0 {
        x * POW10[d as usize]
    } else {
        x / POW10[d.unsigned_abs() as usize]
    }
}

/// Value of a (sub)expression: SI factor `factor * 10^decade` and dimension.
#[derive(Clone, Copy, Debug)]
struct Scale {
    factor: f64,
    decade: i32,
    dim: Dimension,
}

impl Scale {
    const ONE: Scale = Scale {
        factor: 1.0,
        decade: 0,
        dim: Dimension::NONE,
    };

    fn si(&self) -> f64 {
        apply_decade(self.factor, self.decade)
    }
}

fn lookup(name: &str) -> Option<Scale> {
    if let Some(u) = UNITS.iter().find(|u| u.name == name) {
        return Some(Scale {
            factor: u.factor,
            decade: u.decade,
            dim: u.dim,
        });
    }
    for &(p, pd) in PREFIXES {
        if let Some(rest) = name.strip_prefix(p) {
            if let Some(u) = UNITS.iter().find(|u| u.prefixable && u.name == rest) {
                return Some(Scale {
                    factor: u.factor,
                    decade: u.decade + pd,
                    dim: u.dim,
                });
            }
        }
    }
    None
}

// ---------------------------------------------------------------------------
// Parser
// ---------------------------------------------------------------------------

fn is_name_char(c: char) -> bool {
    c.is_alphabetic() || matches!(c, '°' | '℃' | '℉')
}

fn superscript_digit(c: char) -> Option<u32> {
    match c {
        '⁰' => Some(0),
        '¹' => Some(1),
        '²' => Some(2),
        '³' => Some(3),
        '⁴' => Some(4),
        '⁵' => Some(5),
        '⁶' => Some(6),
        '⁷' => Some(7),
        '⁸' => Some(8),
        '⁹' => Some(9),
        _ => None,
    }
}

fn is_superscript_start(c: char) -> bool {
    matches!(c, '⁻' | '⁺') || superscript_digit(c).is_some()
}

/// A dimension exponent within +-MAX_EXPONENT, the range an exponent can be written in:
/// so every parsed dimension's SI form (e.g. `s^-127`) reads back (`Pa^64` would give
/// `s^-128`, which fits an i8 but cannot be written, and is refused).
fn fit_exponent(e: i32) -> Option<i8> {
    if e.abs() <= MAX_EXPONENT {
        i8::try_from(e).ok()
    } else {
        None
    }
}

fn finish_exponent(magnitude: Option<u64>, negative: bool, start: usize) -> Result<i32, UnitError> {
    match magnitude.and_then(|m| i32::try_from(m).ok()) {
        Some(m) if m <= MAX_EXPONENT => Ok(if negative { -m } else { m }),
        _ => Err(UnitError::ExponentOutOfRange { offset: start }),
    }
}

struct Parser<'a> {
    s: &'a str,
    pos: usize,
    depth: usize,
}

impl<'a> Parser<'a> {
    fn new(s: &'a str, pos: usize) -> Self {
        Parser { s, pos, depth: 0 }
    }

    fn rest(&self) -> &'a str {
        &self.s[self.pos..]
    }

    fn peek(&self) -> Option<char> {
        self.rest().chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        Some(c)
    }

    fn skip_ws(&mut self) {
        while let Some(c) = self.peek() {
            if c.is_whitespace() {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
    }

    /// Consumes characters while `f` holds; returns the consumed slice.
    fn take_while(&mut self, f: impl Fn(char) -> bool) -> &'a str {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if f(c) {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
        &self.s[start..self.pos]
    }

    /// unit-expr := term (op? term)*
    fn expr(&mut self) -> Result<Scale, UnitError> {
        let mut acc = self.term()?;
        loop {
            self.skip_ws();
            let op_pos = self.pos;
            let divide = match self.peek() {
                None | Some(')') => return Ok(acc),
                Some('*' | '·' | '⋅') => {
                    self.bump();
                    false
                }
                Some('/') => {
                    self.bump();
                    true
                }
                Some(c) if is_name_char(c) || c == '(' || c.is_ascii_digit() => false,
                Some(ch) => return Err(UnitError::UnexpectedChar { ch, offset: op_pos }),
            };
            let rhs = self.term()?;
            let dim = if divide {
                acc.dim.checked_div(rhs.dim)
            } else {
                acc.dim.checked_mul(rhs.dim)
            };
            let decade = if divide {
                acc.decade.checked_sub(rhs.decade)
            } else {
                acc.decade.checked_add(rhs.decade)
            };
            let (Some(dim), Some(decade)) = (dim, decade) else {
                return Err(UnitError::ExponentOutOfRange { offset: op_pos });
            };
            let factor = if divide {
                acc.factor / rhs.factor
            } else {
                acc.factor * rhs.factor
            };
            acc = Scale {
                factor,
                decade,
                dim,
            };
        }
    }

    /// term := factor (('^' int) | superscript-int)?
    fn term(&mut self) -> Result<Scale, UnitError> {
        let base = self.factor()?;
        self.skip_ws();
        let exp_pos = self.pos;
        let n = match self.peek() {
            Some('^') => {
                self.bump();
                self.caret_exponent()?
            }
            Some(c) if is_superscript_start(c) => self.superscript_exponent()?,
            _ => return Ok(base),
        };
        let (Some(dim), Some(decade)) = (base.dim.checked_powi(n), base.decade.checked_mul(n))
        else {
            return Err(UnitError::ExponentOutOfRange { offset: exp_pos });
        };
        Ok(Scale {
            factor: base.factor.powi(n),
            decade,
            dim,
        })
    }

    /// Signed integer after `^`, optionally in parentheses.
    fn caret_exponent(&mut self) -> Result<i32, UnitError> {
        self.skip_ws();
        if self.peek() == Some('(') {
            let open = self.pos;
            self.bump();
            self.skip_ws();
            let n = self.signed_int()?;
            self.skip_ws();
            if self.peek() != Some(')') {
                return Err(UnitError::UnbalancedParen { offset: open });
            }
            self.bump();
            Ok(n)
        } else {
            self.signed_int()
        }
    }

    fn signed_int(&mut self) -> Result<i32, UnitError> {
        let start = self.pos;
        let negative = match self.peek() {
            Some('-' | '−') => {
                self.bump();
                true
            }
            Some('+') => {
                self.bump();
                false
            }
            _ => false,
        };
        let digits = self.take_while(|c| c.is_ascii_digit());
        if digits.is_empty() || matches!(self.peek(), Some('.' | ',')) {
            return Err(UnitError::BadExponent { offset: start });
        }
        finish_exponent(digits.parse::<u64>().ok(), negative, start)
    }

    fn superscript_exponent(&mut self) -> Result<i32, UnitError> {
        let start = self.pos;
        let negative = match self.peek() {
            Some('⁻') => {
                self.bump();
                true
            }
            Some('⁺') => {
                self.bump();
                false
            }
            _ => false,
        };
        let mut value: Option<u64> = Some(0);
        let mut any = false;
        while let Some(d) = self.peek().and_then(superscript_digit) {
            self.bump();
            any = true;
            value = value
                .and_then(|v| v.checked_mul(10))
                .and_then(|v| v.checked_add(u64::from(d)));
        }
        if !any {
            return Err(UnitError::BadExponent { offset: start });
        }
        finish_exponent(value, negative, start)
    }

    /// factor := unit | '1' | '(' unit-expr ')'
    fn factor(&mut self) -> Result<Scale, UnitError> {
        self.skip_ws();
        let start = self.pos;
        match self.peek() {
            None | Some('*' | '·' | '⋅' | '/' | '^') => {
                Err(UnitError::ExpectedUnit { offset: start })
            }
            Some(')') => {
                if self.depth == 0 {
                    Err(UnitError::UnbalancedParen { offset: start })
                } else {
                    Err(UnitError::ExpectedUnit { offset: start })
                }
            }
            Some('(') => {
                if self.depth >= MAX_DEPTH {
                    return Err(UnitError::TooDeep { offset: start });
                }
                self.bump();
                self.depth += 1;
                let inner = self.expr()?;
                self.skip_ws();
                if self.peek() != Some(')') {
                    return Err(UnitError::UnbalancedParen { offset: start });
                }
                self.bump();
                self.depth -= 1;
                Ok(inner)
            }
            Some(c) if c.is_ascii_digit() => {
                let num = self.take_while(|c| c.is_ascii_digit() || c == '.');
                if num == "1" {
                    Ok(Scale::ONE)
                } else {
                    Err(UnitError::NumberInUnit { offset: start })
                }
            }
            Some(c) if is_name_char(c) => {
                let name = self.take_while(is_name_char);
                if TEMPERATURE_OFFSETS.contains(&name) {
                    return Err(UnitError::TemperatureOffset {
                        unit: name.to_string(),
                        offset: start,
                    });
                }
                lookup(name).ok_or_else(|| UnitError::UnknownUnit {
                    unit: name.to_string(),
                    offset: start,
                })
            }
            Some(ch) => Err(UnitError::UnexpectedChar { ch, offset: start }),
        }
    }

    /// Parses a whole unit expression up to the end of the input.
    fn full_unit(&mut self) -> Result<Scale, UnitError> {
        let scale = self.expr()?;
        self.skip_ws();
        match self.peek() {
            None => Ok(scale),
            Some(')') => Err(UnitError::UnbalancedParen { offset: self.pos }),
            Some(ch) => Err(UnitError::UnexpectedChar {
                ch,
                offset: self.pos,
            }),
        }
    }

    /// number := [+-]? (digits | digits '.' digits? | '.' digits) ([eE] [+-]? digits)?
    fn number(&mut self) -> Result<f64, UnitError> {
        self.skip_ws();
        let start = self.pos;
        let bytes = self.s.as_bytes();
        let mut i = self.pos;
        if i < bytes.len() && matches!(bytes[i], b'+' | b'-') {
            i += 1;
        }
        // Reject the words Rust's float parser would accept.
        let word_end = i + bytes[i..]
            .iter()
            .take_while(|b| b.is_ascii_alphabetic())
            .count();
        let word = &self.s[i..word_end];
        if ["nan", "inf", "infinity"]
            .iter()
            .any(|w| word.eq_ignore_ascii_case(w))
        {
            return Err(UnitError::NotFinite { offset: start });
        }
        let count_digits = |from: usize| {
            bytes[from..]
                .iter()
                .take_while(|b| b.is_ascii_digit())
                .count()
        };
        let int_digits = count_digits(i);
        i += int_digits;
        let mut frac_digits = 0;
        if i < bytes.len() && bytes[i] == b'.' {
            frac_digits = count_digits(i + 1);
            if int_digits > 0 || frac_digits > 0 {
                i += 1 + frac_digits;
            }
        }
        if int_digits == 0 && frac_digits == 0 {
            return Err(UnitError::ExpectedNumber { offset: start });
        }
        if i < bytes.len() && matches!(bytes[i], b'e' | b'E') {
            let mut j = i + 1;
            if j < bytes.len() && matches!(bytes[j], b'+' | b'-') {
                j += 1;
            }
            let exp_digits = count_digits(j);
            if exp_digits > 0 {
                i = j + exp_digits;
            }
        }
        let text = &self.s[start..i];
        let value: f64 = text
            .parse()
            .map_err(|_| UnitError::ExpectedNumber { offset: start })?;
        if !value.is_finite() {
            return Err(UnitError::NotFinite { offset: start });
        }
        self.pos = i;
        Ok(value)
    }
}

/// Parsed quantity plus the byte range of its unit expression.
fn parse_quantity_spanned(s: &str) -> Result<(Quantity, usize, usize), UnitError> {
    let mut p = Parser::new(s, 0);
    let value = p.number()?;
    let number_start = s.len() - s.trim_start().len();
    let number_end = p.pos;
    p.skip_ws();
    if p.peek().is_none() {
        return Ok((
            Quantity {
                value,
                dim: Dimension::NONE,
            },
            number_end,
            number_end,
        ));
    }
    let unit_start = p.pos;
    let scale = p.full_unit()?;
    let unit_end = s.trim_end().len();
    let si = apply_decade(value * scale.factor, scale.decade);
    if !si.is_finite() {
        return Err(UnitError::NotFinite {
            offset: number_start,
        });
    }
    Ok((
        Quantity {
            value: si,
            dim: scale.dim,
        },
        unit_start,
        unit_end,
    ))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    #[track_caller]
    fn check(s: &str, value: f64, dim: Dimension) {
        let q = parse_quantity(s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
        assert!(
            close(q.value, value, 1e-12),
            "{s:?}: got {} expected {}",
            q.value,
            value
        );
        assert_eq!(q.dim, dim, "{s:?}: got {} expected {}", q.dim, dim);
        // parse_expecting agrees.
        assert_eq!(parse_expecting(s, dim), Ok(q.value), "{s:?}");
    }

    #[track_caller]
    fn err(s: &str) -> UnitError {
        match parse_quantity(s) {
            Ok(q) => panic!("{s:?} parsed as {q:?}, expected an error"),
            Err(e) => e,
        }
    }

    #[test]
    fn brief_examples() {
        use Dimension as D;
        check("70 bar", 7e6, D::PRESSURE);
        check("38 L/min", 6.333_333_333_333_333e-4, D::VOLUME_FLOW);
        check("2.5 in", 0.0635, D::LENGTH);
        check("27 cSt", 27e-6, D::KINEMATIC_VISCOSITY);
        check("1e-12 m^3/(s*Pa)", 1e-12, D::HYD_CONDUCTANCE);
        check("2000 N*s/m", 2000.0, D::DAMPING);
        check("2000 N s/m", 2000.0, D::DAMPING);
        check("205.6 rad/s", 205.6, D::ANGULAR_VELOCITY);
        check("1.5 GPa", 1.5e9, D::PRESSURE);
        check("0.023409 Pa s", 0.023409, D::DYNAMIC_VISCOSITY);
        check("40 Ohm", 40.0, D::RESISTANCE);
        check("0.05 H", 0.05, D::INDUCTANCE);
        check("30 mA", 0.03, D::CURRENT);
        check("1 kHz", 1000.0, D::FREQUENCY);
        check("5 ms", 0.005, D::TIME);
        check("867 kg/m^3", 867.0, D::DENSITY);
        check("0.3", 0.3, D::NONE);
        check("-1e5 Pa", -1e5, D::PRESSURE);
        check("1e9 Pa*s/m^3", 1e9, D::HYD_RESISTANCE);
        check("10 um", 1e-5, D::LENGTH);
        check("1 µm", 1e-6, D::LENGTH);
        check("1 μm", 1e-6, D::LENGTH);
        check("90 deg", PI / 2.0, D::ANGLE);
        check("3000 rpm", 100.0 * PI, D::ANGULAR_VELOCITY);
        check("3000 rpm", 314.159_265_358_979_3, D::FREQUENCY);
        check("14 MPa", 14e6, D::PRESSURE);
        check("1 L", 1e-3, D::VOLUME);
        check("1 psi", 6894.757293168362, D::PRESSURE);
        check("1 lbf", 4.448_221_615_260_5, D::FORCE);
        check("1 ft", 0.3048, D::LENGTH);
        check("1 gal", 3.785_411_784e-3, D::VOLUME);
        check("1 cc", 1e-6, D::VOLUME);
        check("1 hp", 745.699_871_582_270_2, D::POWER);
        check("1 kW", 1000.0, D::POWER);
        check("12 V", 12.0, D::VOLTAGE);
        check("1 uF", 1e-6, D::CAPACITANCE);
        check("1 mH", 1e-3, D::INDUCTANCE);
        check("1 Nm", 1.0, D::TORQUE);
        check("1 N*m", 1.0, D::TORQUE);
        check("1 kg*m^2", 1.0, D::INERTIA);
        check("1 cm^3", 1e-6, D::VOLUME);
        check("1 mm^2", 1e-6, D::AREA);
    }

    #[test]
    fn exact_decimal_results() {
        // Prefix scaling by exact powers of ten rounds like the literal.
        assert_eq!(parse_quantity("27 cSt").unwrap().value, 27e-6);
        assert_eq!(parse_quantity("30 mA").unwrap().value, 0.03);
        assert_eq!(parse_quantity("10 um").unwrap().value, 1e-5);
        assert_eq!(parse_quantity("70 bar").unwrap().value, 7e6);
        assert_eq!(parse_quantity("2.5 in").unwrap().value, 2.5 * 0.0254);
        assert_eq!(parse_quantity("1 kg").unwrap().value, 1.0);
        assert_eq!(parse_quantity("1 mm^2").unwrap().value, 1e-6);
    }

    #[test]
    fn more_units() {
        use Dimension as D;
        check("1 min", 60.0, D::TIME);
        check("2 h", 7200.0, D::TIME);
        check("1 atm", 101325.0, D::PRESSURE);
        check("1 lb", 0.45359237, D::MASS);
        check("1 rev", 2.0 * PI, D::NONE);
        check("60 rev/min", 2.0 * PI, D::ANGULAR_VELOCITY);
        check("10 cc/rev", 1e-5 / (2.0 * PI), D::VOLUME);
        check("1 mm", 1e-3, D::LENGTH);
        check("1 nm", 1e-9, D::LENGTH);
        check("1 dam", 10.0, D::LENGTH);
        check("1 daN", 10.0, D::FORCE);
        check("1 hPa", 100.0, D::PRESSURE);
        check("1 mbar", 100.0, D::PRESSURE);
        check("1 kNm", 1000.0, D::TORQUE);
        check("5 cP", 5e-3, D::DYNAMIC_VISCOSITY);
        check("1 mL", 1e-6, D::VOLUME);
        check("1 ml", 1e-6, D::VOLUME);
        check("2 kΩ", 2000.0, D::RESISTANCE);
        check("2 MΩ", 2e6, D::RESISTANCE);
        check("1 Ω", 1.0, D::RESISTANCE);
        check("1 mrad", 1e-3, D::ANGLE);
        check("90°", PI / 2.0, D::ANGLE);
        check("1 mWb", 1e-3, D::MAGNETIC_FLUX);
        check("300 K", 300.0, D::TEMPERATURE);
        check("1 mol", 1.0, D::AMOUNT);
        check("1 cd", 1.0, D::LUMINOUS_INTENSITY);
        check("1 C", 1.0, D::CHARGE);
        check("1 J", 1.0, D::ENERGY);
        check("1 pF", 1e-12, D::CAPACITANCE);
        check("1 fs", 1e-15, D::TIME);
        check("1 as", 1e-18, D::TIME);
        check("1 Ym", 1e24, D::LENGTH);
        check("1 Zm", 1e21, D::LENGTH);
        check("1 Em", 1e18, D::LENGTH);
        check("1 Pm", 1e15, D::LENGTH);
        check("1 Tm", 1e12, D::LENGTH);
        check("1 dm^3", 1e-3, D::VOLUME);
        check("1 km/h", 1.0 / 3.6, D::VELOCITY);
        check("9.81 m/s^2", 9.81, D::ACCELERATION);
        check("9.81 m s^-2", 9.81, D::ACCELERATION);
        check("9.81 m s^(-2)", 9.81, D::ACCELERATION);
        check("9.81 m/s²", 9.81, D::ACCELERATION);
        check("9.81 m s⁻²", 9.81, D::ACCELERATION);
        check("1 m³", 1.0, D::VOLUME);
        check("1 m·s", 1.0, D::new(1, 0, 1, 0, 0, 0, 0));
        check("1 m⋅s", 1.0, D::new(1, 0, 1, 0, 0, 0, 0));
        check("1e4 N/m", 1e4, D::STIFFNESS);
        check("1 N m s", 1.0, D::ROT_DAMPING);
        check("2 N m/rad", 2.0, D::ROT_STIFFNESS);
        check("1 N s", 1.0, D::MOMENTUM);
        check("1e10 Pa s^2/m^3", 1e10, D::HYD_INERTANCE);
        check("1e-12 m^3/Pa", 1e-12, D::HYD_CAPACITANCE);
        check("1 kg/s", 1.0, D::MASS_FLOW);
        check("50 Hz", 50.0, D::FREQUENCY);
        check("100 1/s", 100.0, D::FREQUENCY);
        check("1 1/(s Pa)", 1.0, D::new(1, -1, 1, 0, 0, 0, 0));
        check("1 m^0", 1.0, D::NONE);
        check("1 m/m", 1.0, D::NONE);
        check(
            "1 psi/in",
            6894.757293168362 / 0.0254,
            D::new(-2, 1, -2, 0, 0, 0, 0),
        );
    }

    #[test]
    fn number_syntax() {
        use Dimension as D;
        check("  +1.5e3   Pa  ", 1500.0, D::PRESSURE);
        check(".5 m", 0.5, D::LENGTH);
        check("5. m", 5.0, D::LENGTH);
        check("1.e3 m", 1000.0, D::LENGTH);
        check("1E-3 m", 1e-3, D::LENGTH);
        check("70bar", 7e6, D::PRESSURE);
        check("1e3m", 1000.0, D::LENGTH);
        check("\t42\n", 42.0, D::NONE);
        check("-0", 0.0, D::NONE);
        // 'E' as exa prefix after a number without exponent digits.
        check("1Em", 1e18, D::LENGTH);
    }

    #[test]
    fn division_is_left_associative() {
        let (f, d) = parse_unit("N/m/s").unwrap();
        assert_eq!((f, d), parse_unit("N/(m s)").unwrap());
        assert_eq!(d, Dimension::new(0, 1, -3, 0, 0, 0, 0));
        // Juxtaposition has the same precedence as '/': (kg/m) s.
        let (_, d) = parse_unit("kg/m s").unwrap();
        assert_eq!(
            d,
            Dimension::new(-1, 1, -1, 0, 0, 0, 0).mul(Dimension::TIME.powi(2))
        );
        assert_eq!(
            parse_unit("kg/(m s)").unwrap().1,
            Dimension::DYNAMIC_VISCOSITY
        );
    }

    #[test]
    fn unit_round_trips() {
        use Dimension as D;
        let cases: &[(&str, f64, Dimension)] = &[
            ("m^3/(s Pa)", 1.0, D::HYD_CONDUCTANCE),
            ("m^3/(s*Pa)", 1.0, D::HYD_CONDUCTANCE),
            ("Pa s/m^3", 1.0, D::HYD_RESISTANCE),
            ("Pa s^2/m^3", 1.0, D::HYD_INERTANCE),
            ("m^3/Pa", 1.0, D::HYD_CAPACITANCE),
            ("L/min", 1e-3 / 60.0, D::VOLUME_FLOW),
            ("N s/m", 1.0, D::DAMPING),
            ("N m s", 1.0, D::ROT_DAMPING),
            ("kg m^2", 1.0, D::INERTIA),
            ("kg m/s", 1.0, D::MOMENTUM),
            ("N/m", 1.0, D::STIFFNESS),
            ("m^2/s", 1.0, D::KINEMATIC_VISCOSITY),
            ("Pa s", 1.0, D::DYNAMIC_VISCOSITY),
            ("kg/m^3", 1.0, D::DENSITY),
            ("A s", 1.0, D::CHARGE),
            ("C/V", 1.0, D::CAPACITANCE),
            ("V s/A", 1.0, D::INDUCTANCE),
            ("V/A", 1.0, D::RESISTANCE),
            ("W/A", 1.0, D::VOLTAGE),
            ("J/s", 1.0, D::POWER),
            ("N m", 1.0, D::ENERGY),
            ("N/m^2", 1.0, D::PRESSURE),
            ("kg m/s^2", 1.0, D::FORCE),
            ("m/s^2", 1.0, D::ACCELERATION),
            ("rad/s^2", 1.0, D::ANGULAR_ACCELERATION),
            ("1/s", 1.0, D::FREQUENCY),
            ("kg/s", 1.0, D::MASS_FLOW),
            ("V s", 1.0, D::MAGNETIC_FLUX),
            ("1", 1.0, D::NONE),
            ("rad", 1.0, D::ANGLE),
            ("rpm", 2.0 * PI / 60.0, D::ANGULAR_VELOCITY),
            ("cSt", 1e-6, D::KINEMATIC_VISCOSITY),
            ("((m))", 1.0, D::LENGTH),
        ];
        for &(s, f, d) in cases {
            let (gf, gd) = parse_unit(s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
            assert!(close(gf, f, 1e-12), "{s:?}: factor {gf} expected {f}");
            assert_eq!(gd, d, "{s:?}: {gd} expected {d}");
        }
        // The SI form printed by Display parses back to the same dimension.
        for &(d, _) in KNOWN_DIMENSIONS {
            let text = d.to_string();
            assert_eq!(parse_unit(&text), Ok((1.0, d)), "{text}");
        }
    }

    #[test]
    fn dimension_algebra_and_display() {
        use Dimension as D;
        assert_eq!(D::FORCE.div(D::AREA), D::PRESSURE);
        assert_eq!(D::FORCE / D::AREA, D::PRESSURE);
        assert_eq!(D::PRESSURE.mul(D::VOLUME_FLOW), D::POWER);
        assert_eq!(D::PRESSURE * D::VOLUME_FLOW, D::POWER);
        assert_eq!(D::VOLTAGE.mul(D::CURRENT), D::POWER);
        assert_eq!(D::FORCE.mul(D::VELOCITY), D::POWER);
        assert_eq!(D::TORQUE.mul(D::ANGULAR_VELOCITY), D::POWER);
        assert_eq!(D::VOLUME_FLOW.div(D::PRESSURE), D::HYD_CONDUCTANCE);
        assert_eq!(D::HYD_RESISTANCE.inv(), D::HYD_CONDUCTANCE);
        assert_eq!(D::LENGTH.powi(3), D::VOLUME);
        assert_eq!(D::TIME.powi(-1), D::FREQUENCY);
        assert_eq!(D::LENGTH.powi(0), D::NONE);
        assert_eq!(D::LENGTH.powi(1000).exps[0], i8::MAX);
        assert_eq!(D::LENGTH.powi(-1000).exps[0], i8::MIN);
        assert_eq!(D::ANGLE, D::NONE);
        assert!(D::NONE.is_dimensionless());
        assert!(!D::LENGTH.is_dimensionless());
        assert_eq!(D::default(), D::NONE);

        assert_eq!(D::PRESSURE.to_string(), "kg m^-1 s^-2");
        assert_eq!(D::NONE.to_string(), "1");
        assert_eq!(D::FREQUENCY.to_string(), "s^-1");
        assert_eq!(D::CAPACITANCE.to_string(), "kg^-1 m^-2 s^4 A^2");
        assert_eq!(D::new(0, 0, 0, 0, 1, -1, 1).to_string(), "K mol^-1 cd");

        assert_eq!(D::PRESSURE.describe(), "pressure (Pa)");
        assert_eq!(D::VOLUME_FLOW.describe(), "volume flow (m^3/s)");
        assert_eq!(D::new(-5, 1, 0, 0, 0, 0, 0).describe(), "kg m^-5");
        assert_eq!(D::NONE.describe(), "dimensionless (1)");
    }

    #[test]
    fn known_dimensions_are_distinct() {
        for (i, (a, na)) in KNOWN_DIMENSIONS.iter().enumerate() {
            for (b, nb) in &KNOWN_DIMENSIONS[i + 1..] {
                assert_ne!(a, b, "{na} and {nb}");
            }
        }
    }

    #[test]
    fn unit_table_is_unambiguous() {
        for (i, u) in UNITS.iter().enumerate() {
            // Names are unique.
            for v in &UNITS[i + 1..] {
                assert_ne!(u.name, v.name);
            }
            // No exact name is also prefix + prefixable unit.
            for &(p, _) in PREFIXES {
                if let Some(rest) = u.name.strip_prefix(p) {
                    assert!(
                        !UNITS.iter().any(|v| v.prefixable && v.name == rest),
                        "{} is also {p} + {rest}",
                        u.name
                    );
                }
            }
            assert!(!TEMPERATURE_OFFSETS.contains(&u.name));
        }
        // Every prefix + prefixable unit has exactly one decomposition.
        for u in UNITS.iter().filter(|u| u.prefixable) {
            for &(p, _) in PREFIXES {
                let name = format!("{p}{}", u.name);
                let splits = PREFIXES
                    .iter()
                    .filter(|(q, _)| {
                        name.strip_prefix(q).is_some_and(|rest| {
                            UNITS.iter().any(|v| v.prefixable && v.name == rest)
                        })
                    })
                    .count();
                assert_eq!(splits, 1, "{name} is ambiguous");
                assert!(lookup(&name).is_some(), "{name}");
            }
        }
    }

    #[test]
    fn module_doc_table_lists_every_unit() {
        let src = include_str!("units.rs");
        let doc_rows: Vec<&str> = src.lines().filter(|l| l.starts_with("//! | `")).collect();
        for u in UNITS {
            // Both omega code points are documented on the `Ohm` row.
            let doc_name = match u.name {
                "\u{2126}" | "\u{03A9}" => "Ohm",
                other => other,
            };
            let needle = format!("`{doc_name}`");
            let found = doc_rows.iter().any(|row| row.contains(&needle));
            assert!(found, "unit {} missing from the module doc table", u.name);
            let prefix_col = if u.prefixable { "| yes |" } else { "| no |" };
            assert!(
                doc_rows
                    .iter()
                    .any(|row| row.contains(&needle) && row.ends_with(prefix_col)),
                "unit {} has the wrong prefix column in the doc table",
                u.name
            );
        }
    }

    #[test]
    fn error_cases_with_offsets() {
        use UnitError as E;
        assert_eq!(
            err("70 barr"),
            E::UnknownUnit {
                unit: "barr".into(),
                offset: 3
            }
        );
        assert_eq!(
            err("70 barr").to_string(),
            "unknown unit 'barr' at column 3"
        );
        assert_eq!(
            err("1 m/xyz"),
            E::UnknownUnit {
                unit: "xyz".into(),
                offset: 4
            }
        );
        assert_eq!(err("1 m;"), E::UnexpectedChar { ch: ';', offset: 3 });
        assert_eq!(err("1 m ;"), E::UnexpectedChar { ch: ';', offset: 4 });
        assert_eq!(err("1.2.3"), E::UnexpectedChar { ch: '.', offset: 3 });
        assert_eq!(err("1 m, 2 m"), E::UnexpectedChar { ch: ',', offset: 3 });
        assert_eq!(err(""), E::ExpectedNumber { offset: 0 });
        assert_eq!(err("").to_string(), "expected a number at column 0");
        assert_eq!(err("   "), E::ExpectedNumber { offset: 3 });
        assert_eq!(err("bar"), E::ExpectedNumber { offset: 0 });
        assert_eq!(err("  bar"), E::ExpectedNumber { offset: 2 });
        assert_eq!(err("-"), E::ExpectedNumber { offset: 0 });
        assert_eq!(err("- 5"), E::ExpectedNumber { offset: 0 });
        assert_eq!(err("."), E::ExpectedNumber { offset: 0 });
        assert_eq!(err("1e999"), E::NotFinite { offset: 0 });
        assert_eq!(err("1e999").to_string(), "value is not finite at column 0");
        assert_eq!(err("  -1e999 Pa"), E::NotFinite { offset: 2 });
        assert_eq!(err("1e300 GPa^3"), E::NotFinite { offset: 0 });
        assert_eq!(err("nan"), E::NotFinite { offset: 0 });
        assert_eq!(err("NaN m"), E::NotFinite { offset: 0 });
        assert_eq!(err("inf"), E::NotFinite { offset: 0 });
        assert_eq!(err("-inf"), E::NotFinite { offset: 0 });
        assert_eq!(err("+Infinity"), E::NotFinite { offset: 0 });
        assert_eq!(err("1 m^"), E::BadExponent { offset: 4 });
        assert_eq!(
            err("1 m^").to_string(),
            "exponent must be an integer at column 4"
        );
        assert_eq!(err("1 m^2.5"), E::BadExponent { offset: 4 });
        assert_eq!(err("1 m^x"), E::BadExponent { offset: 4 });
        assert_eq!(err("1 m^-"), E::BadExponent { offset: 4 });
        assert_eq!(err("1 m^200"), E::ExponentOutOfRange { offset: 4 });
        assert_eq!(
            err("1 m^99999999999999999999999"),
            E::ExponentOutOfRange { offset: 4 }
        );
        assert_eq!(err("1 (m^100)^100"), E::ExponentOutOfRange { offset: 9 });
        assert_eq!(err("1 m^100 m^100"), E::ExponentOutOfRange { offset: 8 });
        // Found by the fuzzer: Pa^64 has s^-128, which fits an i8 but cannot be written
        // back; dimension exponents stay within +-127 like written ones.
        assert_eq!(err("1Pa^64"), E::ExponentOutOfRange { offset: 3 });
        assert_eq!(err("1 s^-64 s^-64"), E::ExponentOutOfRange { offset: 8 });
        assert!(parse_quantity("1 s^-127").is_ok());
        assert!(parse_quantity("1 s^-64 s^-63").is_ok());
        assert_eq!(err("1 m^(2"), E::UnbalancedParen { offset: 4 });
        assert_eq!(err("1 (m"), E::UnbalancedParen { offset: 2 });
        assert_eq!(
            err("1 (m").to_string(),
            "unbalanced parenthesis at column 2"
        );
        assert_eq!(err("1 m)"), E::UnbalancedParen { offset: 3 });
        assert_eq!(err("1 )"), E::UnbalancedParen { offset: 2 });
        assert_eq!(err("1 (m))"), E::UnbalancedParen { offset: 5 });
        assert_eq!(err("1 ((m)"), E::UnbalancedParen { offset: 2 });
        assert_eq!(err("1 ()"), E::ExpectedUnit { offset: 3 });
        assert_eq!(err("1 m/"), E::ExpectedUnit { offset: 4 });
        assert_eq!(err("1 m*"), E::ExpectedUnit { offset: 4 });
        assert_eq!(err("1 m**2"), E::ExpectedUnit { offset: 4 });
        assert_eq!(err("1 /s"), E::ExpectedUnit { offset: 2 });
        assert_eq!(err("1 2 m"), E::NumberInUnit { offset: 2 });
        assert_eq!(err("1 m 2"), E::NumberInUnit { offset: 4 });
        assert_eq!(err("1 m^2^3"), E::UnexpectedChar { ch: '^', offset: 5 });
        assert_eq!(
            err("1 degC"),
            E::TemperatureOffset {
                unit: "degC".into(),
                offset: 2
            }
        );
        let msg = err("20 degC").to_string();
        assert!(msg.contains("'degC'") && msg.contains(" K"), "{msg}");
        assert!(matches!(
            err("20 degF"),
            E::TemperatureOffset { offset: 3, .. }
        ));
        assert!(matches!(
            err("20 °C"),
            E::TemperatureOffset { offset: 3, .. }
        ));
        assert!(matches!(
            err("20 ℃"),
            E::TemperatureOffset { offset: 3, .. }
        ));
        // Case sensitivity: "MM" is not a unit, "Mm" is the megametre.
        assert!(matches!(err("1 MM"), E::UnknownUnit { .. }));
        assert_eq!(parse_quantity("1 Mm").unwrap().value, 1e6);
        // Prefixes on non-prefixable units, and bare or doubled prefixes.
        assert!(matches!(err("1 kft"), E::UnknownUnit { .. }));
        assert!(matches!(err("1 mmin"), E::UnknownUnit { .. }));
        assert!(matches!(err("1 k"), E::UnknownUnit { .. }));
        assert!(matches!(err("1 da"), E::UnknownUnit { .. }));
        assert!(matches!(err("1 kkm"), E::UnknownUnit { .. }));
        assert!(matches!(err("1 d"), E::UnknownUnit { .. }));
        // Greek letters are names: offset is the byte offset.
        assert_eq!(
            err("1 µx"),
            E::UnknownUnit {
                unit: "µx".into(),
                offset: 2
            }
        );
        assert_eq!(err("1 µm !"), E::UnexpectedChar { ch: '!', offset: 6 });

        // parse_unit offsets are relative to the unit string.
        assert_eq!(
            parse_unit("L/mn"),
            Err(E::UnknownUnit {
                unit: "mn".into(),
                offset: 2
            })
        );
        assert_eq!(parse_unit(""), Err(E::ExpectedUnit { offset: 0 }));
        assert_eq!(parse_unit("  "), Err(E::ExpectedUnit { offset: 2 }));
        assert_eq!(parse_unit("2 m"), Err(E::NumberInUnit { offset: 0 }));
        assert_eq!(parse_unit("(Ym)^127"), Err(E::NotFinite { offset: 0 }));
        for e in [err("1 m;"), err("1 (m"), err("nan"), err("1 m^")] {
            let off = e.offset();
            assert!(e.to_string().contains(&format!("column {off}")), "{e}");
        }
    }

    #[test]
    fn parse_expecting_checks_dimension() {
        assert_eq!(parse_expecting("70 bar", Dimension::PRESSURE), Ok(7e6));
        let e = parse_expecting("38 L/min", Dimension::PRESSURE).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unit 'L/min' is volume flow (m^3/s), expected pressure (Pa)"
        );
        assert_eq!(e.offset(), 3);
        assert_eq!(
            e,
            UnitError::DimensionMismatch {
                unit: "L/min".into(),
                found: Dimension::VOLUME_FLOW,
                expected: Dimension::PRESSURE,
                offset: 3,
            }
        );
        let e = parse_expecting(" 1 kg m^-5 ", Dimension::DENSITY).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unit 'kg m^-5' is kg m^-5, expected density (kg/m^3)"
        );
        let e = parse_expecting("0.3", Dimension::PRESSURE).unwrap_err();
        assert_eq!(
            e.to_string(),
            "value has no unit (dimensionless), expected pressure (Pa)"
        );
        assert_eq!(e.offset(), 3);
        assert_eq!(parse_expecting("0.3", Dimension::NONE), Ok(0.3));
        assert!(close(
            parse_expecting("90 deg", Dimension::ANGLE).unwrap(),
            PI / 2.0,
            1e-15
        ));
        // Syntax errors pass through unchanged.
        assert_eq!(
            parse_expecting("1 (m", Dimension::LENGTH),
            Err(UnitError::UnbalancedParen { offset: 2 })
        );
        assert_eq!("70 bar".parse::<Quantity>().unwrap().value, 7e6);
    }

    #[test]
    fn nesting_depth_is_limited() {
        let ok = format!("1 {}m{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
        assert_eq!(parse_quantity(&ok).unwrap().dim, Dimension::LENGTH);
        let deep = format!(
            "1 {}m{}",
            "(".repeat(MAX_DEPTH + 1),
            ")".repeat(MAX_DEPTH + 1)
        );
        assert_eq!(
            parse_quantity(&deep),
            Err(UnitError::TooDeep {
                offset: 2 + MAX_DEPTH
            })
        );
        let huge = format!("1 {}", "(".repeat(1_000_000));
        assert!(matches!(
            parse_quantity(&huge),
            Err(UnitError::TooDeep { .. })
        ));
    }

    /// Checks the no-panic contract and that offsets point into the string.
    fn no_panic(s: &str) {
        let results = [
            parse_quantity(s).err(),
            parse_unit(s).err(),
            parse_expecting(s, Dimension::PRESSURE).err(),
        ];
        for e in results.into_iter().flatten() {
            let off = e.offset();
            assert!(off <= s.len(), "{s:?}: offset {off} > len {}", s.len());
            assert!(
                s.is_char_boundary(off),
                "{s:?}: offset {off} not on a char boundary"
            );
            let _ = e.to_string();
        }
        if let Ok(q) = parse_quantity(s) {
            assert!(q.value.is_finite(), "{s:?}");
        }
        if let Ok((f, _)) = parse_unit(s) {
            assert!(f.is_finite(), "{s:?}");
        }
    }

    #[test]
    fn odd_inputs_do_not_panic() {
        let fixed = [
            "",
            " ",
            "\0",
            "\u{feff}1 m",
            "1\u{a0}m",
            "1 m\u{200b}",
            "١ m",
            "１ m",
            "1 ｍ",
            "𝟙 m",
            "1 🦀",
            "🦀",
            "1 m🦀",
            "1 é",
            "1 µ",
            "1 μ",
            "1 Ω Ω",
            "1 ⁻",
            "1 m⁻",
            "1 m⁻⁻1",
            "1 m²³⁴⁵⁶⁷⁸⁹⁰",
            "1 m¹²⁷",
            "1 m¹²⁸",
            "1 m⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹",
            "1 °",
            "1 °°",
            "1 ^",
            "1 ^2",
            "1 m^^2",
            "1 m^(",
            "1 m^()",
            "1 m^(-)",
            "1 m^(--2)",
            "1 m^−2",
            "1 (",
            ")",
            "1 )(",
            "1 ()()",
            "1 (*)",
            "1 (/)",
            "1 */",
            "1 1",
            "1 1 1",
            "1 11",
            "1 1.",
            "1 .",
            "1 ..",
            "1e",
            "1e+",
            "1e-",
            "1ee5",
            "1e5e5",
            "1e-999999999999",
            "1e99999999999999999999",
            "0e999999",
            "-0 m",
            "++1",
            "+-1",
            "--1",
            ".e5",
            "e5",
            "0x10",
            "1_000",
            "1,5 m",
            "1 m/s/",
            "1 m//s",
            "1 (m/s",
            "1 m/(s",
            "1 (((m)))",
            "1 degC/s",
            "1 kdegC",
            "1 mdeg",
            "1 Ym^127",
            "1 ym^-127",
            "1 (Ym/m)^127",
            "1 (ym/m)^-127 (ym/m)^-127",
            "1 in^-127 in^-127",
            "0 in^-127 in^-127 in^-127",
            "1e-300 ym^-10",
            "1e308 Ym",
            "1 · m",
            "1 ··",
            "1 ⋅",
            "nanm",
            "infm",
            "1 nan",
            "1 inf",
            "NAN",
            "iNf",
            "-nan",
            "1\n m",
            "1\r\nm\r\n",
            "1 m\t/\ts",
        ];
        for s in fixed {
            no_panic(s);
        }
        // Long inputs.
        no_panic(&"m*".repeat(50_000));
        no_panic(&format!("1 {}m", "m*".repeat(50_000)));
        no_panic(&format!("1 {}m", "m/".repeat(200)));
        no_panic(&format!("1 {}", "(m)".repeat(10_000)));
        no_panic(&format!("1 {}", ")".repeat(10_000)));
        no_panic(&"9".repeat(10_000));
        no_panic(&format!("0.{}1 m", "0".repeat(10_000)));
        no_panic(&format!("1 {}", "k".repeat(10_000)));
        no_panic(&"(".repeat(100_000));
        no_panic(&format!("1 {}m{}", "(".repeat(63), ")".repeat(10)));
        no_panic(&format!("1 {}m^2)^2", "(".repeat(60)));

        // Random strings from an alphabet of interesting pieces (deterministic LCG).
        let pieces = [
            "1", "0", "9", ".", "e", "E", "-", "+", " ", "m", "k", "g", "s", "Pa", "bar", "L",
            "min", "/", "*", "·", "^", "(", ")", "²", "⁻", "³", "µ", "Ω", "°", "C", "deg", "in",
            "da", "h", "nan", "\u{0}", "🦀", "é", "\t", "1e308", "127", "-127", "Y", "y",
        ];
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize
        };
        for _ in 0..20_000 {
            let len = next() % 12;
            let s: String = (0..len).map(|_| pieces[next() % pieces.len()]).collect();
            no_panic(&s);
            no_panic(&format!("1 {s}"));
        }
    }
}
