//! Physical dimensions: exponents of the SI base units, the named dimensions of the
//! quantities a bond graph uses, and how they are described in messages.

use std::fmt;

/// Largest magnitude of an exponent written in a unit expression.
pub(super) const MAX_EXPONENT: i32 = 127;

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

    pub(super) fn checked_mul(self, o: Dimension) -> Option<Dimension> {
        let mut exps = [0i8; 7];
        for (i, e) in exps.iter_mut().enumerate() {
            *e = fit_exponent(i32::from(self.exps[i]) + i32::from(o.exps[i]))?;
        }
        Some(Dimension { exps })
    }

    pub(super) fn checked_div(self, o: Dimension) -> Option<Dimension> {
        let mut exps = [0i8; 7];
        for (i, e) in exps.iter_mut().enumerate() {
            *e = fit_exponent(i32::from(self.exps[i]) - i32::from(o.exps[i]))?;
        }
        Some(Dimension { exps })
    }

    pub(super) fn checked_powi(self, n: i32) -> Option<Dimension> {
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
pub(super) const KNOWN_DIMENSIONS: &[(Dimension, &str)] = &[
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
