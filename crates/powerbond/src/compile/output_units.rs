//! The unit of every output column, inferred from the model (no guessing from names).
//!
//! This is dimension *inference*, not checking: one pass over an output's expression
//! in the [expression IR](crate::expr) with the dimensions the model knows for its
//! leaves, using the [`Dimension`] algebra of [`crate::units`]:
//!
//! * time `t`: s;
//! * a parameter written with a unit (`"70 bar"`): its dimension; a derived parameter
//!   (`"pi/4 * D^2"`): the dimension of its expression; a parameter written as a bare
//!   number (`2.5`, `"2.5"`, which the model format takes as SI of whatever is needed):
//!   **not known**;
//! * the effort and flow of a bond: those of its domain (translation N and m/s, rotation
//!   N m and 1/s, electrical V and A, hydraulic Pa and m^3/s); the stored quantity of a C
//!   (displacement m, rad, C, m^3) or an I (momentum N s, N m s, V s, Pa s), or the
//!   effort or flow itself for a co-energy state;
//! * a signal: the dimension of its defining expression; a block state: its derivative's
//!   dimension times s (or its initial value's);
//! * a numeric literal: a pure number, dimensionless as a factor and taking the
//!   dimension of the other terms in a sum (`x - 0.01` is a length when `x` is).
//!
//! Products, quotients and integer (or, where the exponents allow it, fractional) powers
//! combine dimensions; the terms of a sum, the branches of `if`, `max`, `min` and the
//! bounds of `clamp` must agree (a term whose dimension is not known takes the others');
//! `sqrt` and `sroot` halve exponents; `sin`, `exp`, `ln`, `atan2`, `sign`, `step` and
//! the like are dimensionless. An output whose terms have different dimensions, a
//! fractional exponent that does not divide, a table lookup, or a leaf whose dimension is
//! not known gives [`Unit::Unknown`]: its CSV column has no unit in the header, as a
//! dimensionless one, and plots show no unit for it.
//!
//! The energy columns (`simulate --energy`) are J and W by definition.
//!
//! Dimension *checking* of the laws (is every sum consistent?) is a separate job; this
//! module only answers "what is the unit of this column", and says "unknown" rather
//! than guess.

use crate::expr::{Func1, Func2, Node, Var, E};
use crate::graph::{ElementKind, Model, StorageLaw, SymbolKind};
use crate::units::Dimension;
use std::collections::HashMap;

/// The unit of an output column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A pure number (no unit).
    Dimensionless,
    /// A dimension and its SI spelling, e.g. `Pa`, `m^3/s`, `N m`, `kg m^-5`.
    Si {
        /// The dimension.
        dim: Dimension,
        /// SI spelling (see [`si_symbol`]).
        symbol: String,
    },
    /// Not inferred (see the [module docs](self)); shown without a unit.
    Unknown,
}

impl Unit {
    /// The unit of a dimension, spelled by [`si_symbol`] (dimensionless for
    /// [`Dimension::NONE`]).
    pub fn of(dim: Dimension) -> Unit {
        if dim.is_dimensionless() {
            Unit::Dimensionless
        } else {
            Unit::Si {
                dim,
                symbol: si_symbol(dim),
            }
        }
    }

    /// The spelling written into a CSV header and a plot label: `"Pa"`, or `""` for a
    /// dimensionless or unknown unit.
    pub fn symbol(&self) -> &str {
        match self {
            Unit::Si { symbol, .. } => symbol,
            _ => "",
        }
    }

    /// The dimension, `None` when unknown ([`Dimension::NONE`] when dimensionless).
    pub fn dimension(&self) -> Option<Dimension> {
        match self {
            Unit::Dimensionless => Some(Dimension::NONE),
            Unit::Si { dim, .. } => Some(*dim),
            Unit::Unknown => None,
        }
    }

    /// Whether the unit could not be inferred.
    pub fn is_unknown(&self) -> bool {
        matches!(self, Unit::Unknown)
    }
}

/// Named SI spellings, one per dimension; a dimension shared by two quantities gets the
/// spelling right for both (`N m` for energy and torque, `1/s` for frequency and angular
/// velocity, `kg/s` for mass flow and damping).
const SYMBOLS: &[(Dimension, &str)] = &[
    (Dimension::LENGTH, "m"),
    (Dimension::MASS, "kg"),
    (Dimension::TIME, "s"),
    (Dimension::CURRENT, "A"),
    (Dimension::TEMPERATURE, "K"),
    (Dimension::AMOUNT, "mol"),
    (Dimension::LUMINOUS_INTENSITY, "cd"),
    (Dimension::AREA, "m^2"),
    (Dimension::VOLUME, "m^3"),
    (Dimension::VELOCITY, "m/s"),
    (Dimension::ACCELERATION, "m/s^2"),
    (Dimension::FORCE, "N"),
    (Dimension::PRESSURE, "Pa"),
    (Dimension::VOLUME_FLOW, "m^3/s"),
    (Dimension::MASS_FLOW, "kg/s"),
    (Dimension::ENERGY, "N m"),
    (Dimension::POWER, "W"),
    (Dimension::FREQUENCY, "1/s"),
    (Dimension::ANGULAR_ACCELERATION, "1/s^2"),
    (Dimension::VOLTAGE, "V"),
    (Dimension::RESISTANCE, "Ohm"),
    (Dimension::INDUCTANCE, "H"),
    (Dimension::CAPACITANCE, "F"),
    (Dimension::CHARGE, "C"),
    (Dimension::MAGNETIC_FLUX, "V s"),
    (Dimension::DENSITY, "kg/m^3"),
    (Dimension::DYNAMIC_VISCOSITY, "Pa s"),
    (Dimension::KINEMATIC_VISCOSITY, "m^2/s"),
    (Dimension::STIFFNESS, "N/m"),
    (Dimension::ROT_DAMPING, "N m s"),
    (Dimension::INERTIA, "kg m^2"),
    (Dimension::HYD_RESISTANCE, "Pa s/m^3"),
    (Dimension::HYD_CAPACITANCE, "m^3/Pa"),
    (Dimension::HYD_INERTANCE, "Pa s^2/m^3"),
    (Dimension::HYD_CONDUCTANCE, "m^3/(s Pa)"),
    (Dimension::MOMENTUM, "N s"),
];

/// The SI spelling of a dimension: the named unit of the quantities a bond graph uses
/// (`Pa`, `N`, `m^3/s`, `V`, `N m`, ...), otherwise the base-unit form of the units
/// module (`kg m^-5`); `""` for dimensionless. Every spelling reads back with
/// [`crate::units::parse_unit`] as the same dimension with scale 1.
pub fn si_symbol(dim: Dimension) -> String {
    if dim.is_dimensionless() {
        return String::new();
    }
    match SYMBOLS.iter().find(|(d, _)| *d == dim) {
        Some((_, s)) => (*s).to_string(),
        None => dim.to_string(),
    }
}

/// What is known about the dimension of a sub-expression.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Inf {
    /// This dimension.
    Dim(Dimension),
    /// A numeric literal: dimensionless as a factor, any dimension as a term.
    Num,
    /// Not known (a bare-number parameter, a table, ...): a term takes the others'.
    Unknown,
    /// Terms of different dimensions, or an exponent that does not divide: unknown,
    /// and it stays so in sums.
    Mixed,
}

/// Dimension of a terms of a sum (or the branches of `if`, `max`, ...).
fn join(a: Inf, b: Inf) -> Inf {
    use Inf::*;
    match (a, b) {
        (Mixed, _) | (_, Mixed) => Mixed,
        (Dim(x), Dim(y)) if x == y => Dim(x),
        (Dim(_), Dim(_)) => Mixed,
        (Dim(x), _) | (_, Dim(x)) => Dim(x),
        (Unknown, _) | (_, Unknown) => Unknown,
        (Num, Num) => Num,
    }
}

fn product(a: Inf, b: Inf, div: bool) -> Inf {
    use Inf::*;
    match (a, b) {
        (Mixed, _) | (_, Mixed) => Mixed,
        (Unknown, _) | (_, Unknown) => Unknown,
        (Num, Num) => Num,
        (Num, Dim(y)) => Dim(if div { y.inv() } else { y }),
        (Dim(x), Num) => Dim(x),
        (Dim(x), Dim(y)) => Dim(if div { x.div(y) } else { x.mul(y) }),
    }
}

/// `a` raised to the rational power `num / den`, when every exponent divides.
fn power(a: Inf, num: i32, den: i32) -> Inf {
    match a {
        Inf::Dim(d) => {
            let mut exps = [0i8; 7];
            for (e, &x) in exps.iter_mut().zip(&d.exps) {
                let p = i32::from(x) * num;
                if p % den != 0 {
                    return Inf::Mixed;
                }
                match i8::try_from(p / den) {
                    Ok(v) => *e = v,
                    Err(_) => return Inf::Mixed,
                }
            }
            Inf::Dim(Dimension { exps })
        }
        other => other,
    }
}

/// A constant exponent as a small fraction `num / den` (den up to 12).
fn fraction(v: f64) -> Option<(i32, i32)> {
    if !v.is_finite() || v.abs() > 64.0 {
        return None;
    }
    (1..=12).find_map(|den| {
        let n = v * f64::from(den);
        (n.round() - n)
            .abs()
            .lt(&1e-9)
            .then_some((n.round() as i32, den))
    })
}

/// Inference over one model's pool, memoised per node and per symbol.
struct Infer<'a> {
    model: &'a Model,
    nodes: HashMap<E, Inf>,
    symbols: HashMap<u32, Inf>,
    params: HashMap<u32, Inf>,
}

impl<'a> Infer<'a> {
    fn new(model: &'a Model) -> Self {
        Infer {
            model,
            nodes: HashMap::new(),
            symbols: HashMap::new(),
            params: HashMap::new(),
        }
    }

    fn expr(&mut self, e: E) -> Inf {
        if let Some(&v) = self.nodes.get(&e) {
            return v;
        }
        let pool = &self.model.pool;
        let v = match pool.node(e) {
            Node::Const(_) => Inf::Num,
            Node::Var(v) => self.var(v),
            Node::Add(a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                join(a, b)
            }
            Node::Mul(a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                product(a, b, false)
            }
            Node::Div(a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                product(a, b, true)
            }
            Node::Pow(a, b) => {
                let base = self.expr(a);
                match (base, pool.as_const(b).and_then(fraction)) {
                    (Inf::Num, _) => Inf::Num,
                    (Inf::Dim(d), _) if d.is_dimensionless() => base,
                    (_, Some((n, d))) => power(base, n, d),
                    (Inf::Dim(_), None) => Inf::Mixed,
                    (other, None) => other,
                }
            }
            Node::F1(f, a) => {
                let a = self.expr(a);
                match f {
                    Func1::Neg | Func1::Abs => a,
                    Func1::Sqrt => power(a, 1, 2),
                    _ => Inf::Dim(Dimension::NONE),
                }
            }
            Node::F2(f, a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                match f {
                    Func2::Max | Func2::Min => join(a, b),
                    Func2::Sroot => power(join(a, b), 1, 2),
                    Func2::Atan2 => Inf::Dim(Dimension::NONE),
                }
            }
            Node::Clamp(x, lo, hi) => {
                let (x, lo, hi) = (self.expr(x), self.expr(lo), self.expr(hi));
                join(join(x, lo), hi)
            }
            Node::IfPos(_, a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                join(a, b)
            }
            Node::Table(..) => Inf::Unknown,
        };
        self.nodes.insert(e, v);
        v
    }

    fn var(&mut self, v: Var) -> Inf {
        match v {
            Var::Time => Inf::Dim(Dimension::TIME),
            Var::Param(i) => self.param(i),
            Var::Unknown(s) => self.symbol(s),
            _ => Inf::Unknown,
        }
    }

    fn param(&mut self, i: u32) -> Inf {
        if let Some(&v) = self.params.get(&i) {
            return v;
        }
        self.params.insert(i, Inf::Unknown); // (a cycle ends here)
        let v = match self.model.params.get(i as usize) {
            Some(p) => match (p.derived, p.dim, &p.unit) {
                (Some(e), _, _) => self.expr(e),
                // written with a unit
                (None, Some(d), Some(_)) => Inf::Dim(d),
                // a bare number is SI of whatever the place needs: not known
                _ => Inf::Unknown,
            },
            None => Inf::Unknown,
        };
        self.params.insert(i, v);
        v
    }

    fn symbol(&mut self, s: u32) -> Inf {
        if let Some(&v) = self.symbols.get(&s) {
            return v;
        }
        self.symbols.insert(s, Inf::Unknown); // (a cycle ends here)
        let m = self.model;
        let v = match m.symbols.get(s as usize).map(|x| x.kind) {
            Some(SymbolKind::Effort(b)) => bond_dim(m, b, 0),
            Some(SymbolKind::Flow(b)) => bond_dim(m, b, 1),
            Some(SymbolKind::Stored(el)) => match m.elements.get(el).and_then(|e| e.kind.field()) {
                Some(f) => field_stored_dim(m, el, f.stored.iter().position(|&x| x == s)),
                None => stored_dim(m, el),
            },
            Some(SymbolKind::Signal(_)) | Some(SymbolKind::BlockState(_)) => {
                if let Some(sig) = m.signals.iter().find(|q| q.sym == s) {
                    self.expr(sig.def)
                } else if let Some(bs) = m.block_states.iter().find(|q| q.sym == s) {
                    match self.expr(bs.deriv) {
                        Inf::Dim(d) => Inf::Dim(d.mul(Dimension::TIME)),
                        _ => match self.expr(bs.initial) {
                            Inf::Dim(d) => Inf::Dim(d),
                            _ => Inf::Unknown,
                        },
                    }
                } else {
                    Inf::Unknown
                }
            }
            None => Inf::Unknown,
        };
        self.symbols.insert(s, v);
        v
    }
}

/// Effort (`k = 0`) or flow (`k = 1`) dimension of bond `b`.
fn bond_dim(m: &Model, b: usize, k: usize) -> Inf {
    let Some(bond) = m.bonds.get(b) else {
        return Inf::Unknown;
    };
    let Some(el) = m.elements.get(bond.from) else {
        return Inf::Unknown;
    };
    let port = if el.domains.len() >= 2 {
        bond.from_port
    } else {
        0
    };
    match el
        .domains
        .get(port)
        .copied()
        .flatten()
        .and_then(|d| d.dimensions())
    {
        Some(dims) => Inf::Dim(dims[k]),
        None => Inf::Unknown,
    }
}

/// Dimension of the stored quantity (the state) of storage element `el`.
fn stored_dim(m: &Model, el: usize) -> Inf {
    let Some(e) = m.elements.get(el) else {
        return Inf::Unknown;
    };
    let Some(dims) = e
        .domains
        .first()
        .copied()
        .flatten()
        .and_then(|d| d.dimensions())
    else {
        return Inf::Unknown;
    };
    match &e.kind {
        ElementKind::C(StorageLaw::CoenergyState(_)) => Inf::Dim(dims[0]),
        ElementKind::I(StorageLaw::CoenergyState(_)) => Inf::Dim(dims[1]),
        ElementKind::C(_) => Inf::Dim(dims[2]),
        ElementKind::I(_) => Inf::Dim(dims[3]),
        _ => Inf::Unknown,
    }
}

/// Dimension of stored quantity `port` of field `el` (C-field: a displacement, I-field:
/// a momentum of that port's domain).
fn field_stored_dim(m: &Model, el: usize, port: Option<usize>) -> Inf {
    let e = &m.elements[el];
    let dims = port
        .and_then(|k| e.domains.get(k).copied().flatten())
        .and_then(|d| d.dimensions());
    match (dims, &e.kind) {
        (Some(d), ElementKind::CField(_)) => Inf::Dim(d[2]),
        (Some(d), ElementKind::IField(_)) => Inf::Dim(d[3]),
        _ => Inf::Unknown,
    }
}

fn to_unit(v: Inf) -> Unit {
    match v {
        Inf::Dim(d) => Unit::of(d),
        Inf::Num => Unit::Dimensionless,
        Inf::Unknown | Inf::Mixed => Unit::Unknown,
    }
}

/// The unit of an expression of `model`'s pool (in the model's symbols, parameters and
/// time, as [`crate::graph::Output::expr`]).
pub fn unit_of_expr(model: &Model, e: E) -> Unit {
    to_unit(Infer::new(model).expr(e))
}

/// The units of a compiled system's output columns, in its order: the model's
/// `[outputs]` (or, when it has none, its states, named `names[k]` after their
/// symbols), then with `energy` the six energy columns (`E_stored` J, `P_in` W,
/// `P_diss` W, `E_in` J, `E_diss` J, `E_residual` J).
pub fn output_units(model: &Model, names: &[String], energy: bool) -> Vec<Unit> {
    let mut inf = Infer::new(model);
    let n_energy = if energy { 6 } else { 0 };
    let n_base = names.len().saturating_sub(n_energy);
    let mut units: Vec<Unit> = if model.outputs.is_empty() {
        names[..n_base]
            .iter()
            .map(|n| match model.symbols.iter().position(|s| &s.name == n) {
                Some(k) => to_unit(inf.symbol(k as u32)),
                None => Unit::Unknown,
            })
            .collect()
    } else {
        model
            .outputs
            .iter()
            .take(n_base)
            .map(|o| to_unit(inf.expr(o.expr)))
            .collect()
    };
    units.resize(n_base, Unit::Unknown);
    if energy {
        let j = || Unit::Si {
            dim: Dimension::ENERGY,
            symbol: "J".into(),
        };
        let w = || Unit::Si {
            dim: Dimension::POWER,
            symbol: "W".into(),
        };
        units.extend([j(), w(), w(), j(), j(), j()]);
    }
    units
}
