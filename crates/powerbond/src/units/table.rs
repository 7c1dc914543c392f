//! The unit table, the SI prefixes and the look-up of a unit name (with or without a
//! prefix). The table in the module docs of [`crate::units`] lists the same units (a
//! test checks it).

use super::Dimension;
use std::f64::consts::PI;

/// One row of the unit table: SI value is `factor * 10^decade`.
pub(super) struct UnitDef {
    pub(super) name: &'static str,
    pub(super) factor: f64,
    pub(super) decade: i32,
    pub(super) dim: Dimension,
    pub(super) prefixable: bool,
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
pub(super) static UNITS: &[UnitDef] = &[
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
pub(super) const TEMPERATURE_OFFSETS: &[&str] = &["degC", "degF", "°C", "°F", "℃", "℉", "degR"];

/// SI prefixes as (symbol, power of ten). Multi-character prefixes first.
pub(super) const PREFIXES: &[(&str, i32)] = &[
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
pub(super) fn apply_decade(mut x: f64, mut d: i32) -> f64 {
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
pub(super) struct Scale {
    pub(super) factor: f64,
    pub(super) decade: i32,
    pub(super) dim: Dimension,
}

impl Scale {
    pub(super) const ONE: Scale = Scale {
        factor: 1.0,
        decade: 0,
        dim: Dimension::NONE,
    };

    pub(super) fn si(&self) -> f64 {
        apply_decade(self.factor, self.decade)
    }
}

pub(super) fn lookup(name: &str) -> Option<Scale> {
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
