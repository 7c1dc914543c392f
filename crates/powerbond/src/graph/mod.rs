//! The validated bond graph: elements, ports, domains, bonds and signal equations.
//!
//! A [`Model`] is what the file reader ([`crate::model`]) produces and what the
//! compiler ([`crate::compile`]) consumes. Every physical quantity the equations refer
//! to (the effort and flow of each bond, the stored quantity of each storage element,
//! the output and states of each signal block) is a *symbol*: a [`Var::Unknown`] of the
//! model's expression [`Pool`]. Constitutive laws are expressions of symbols, parameters
//! and time; the compiler decides, after causality assignment, which symbol is computed
//! from which.

mod monitor;

pub use monitor::{Monitor, MonitorKind};

use crate::expr::{Pool, Var, E};
use crate::units::Dimension;
use std::fmt;

/// Physical domain of a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Domain {
    /// Translational mechanics: effort force (N), flow velocity (m/s).
    Translation,
    /// Rotational mechanics: effort torque (N m), flow angular velocity (rad/s).
    Rotation,
    /// Electrical: effort voltage (V), flow current (A).
    Electrical,
    /// Hydraulic: effort pressure (Pa), flow volume flow (m^3/s).
    Hydraulic,
    /// Signal (information only, no power).
    Signal,
}

impl Domain {
    /// Parse a domain name as written in model files.
    pub fn parse(s: &str) -> Option<Domain> {
        Some(match s {
            "translation" | "mechanical" | "mechanical-translation" | "translational" => {
                Domain::Translation
            }
            "rotation" | "rotational" | "mechanical-rotation" => Domain::Rotation,
            "electrical" | "electric" => Domain::Electrical,
            "hydraulic" | "hydraulics" => Domain::Hydraulic,
            "signal" => Domain::Signal,
            _ => return None,
        })
    }

    /// The names accepted by [`Domain::parse`] (canonical spelling).
    pub const NAMES: [&'static str; 5] = [
        "translation",
        "rotation",
        "electrical",
        "hydraulic",
        "signal",
    ];

    /// Dimensions of effort, flow, displacement (integral of flow) and momentum (integral
    /// of effort); `None` for signals.
    pub fn dimensions(self) -> Option<[Dimension; 4]> {
        Some(match self {
            Domain::Translation => [
                Dimension::FORCE,
                Dimension::VELOCITY,
                Dimension::LENGTH,
                Dimension::MOMENTUM,
            ],
            Domain::Rotation => [
                Dimension::TORQUE,
                Dimension::ANGULAR_VELOCITY,
                Dimension::ANGLE,
                Dimension::TORQUE.mul(Dimension::TIME),
            ],
            Domain::Electrical => [
                Dimension::VOLTAGE,
                Dimension::CURRENT,
                Dimension::CHARGE,
                Dimension::VOLTAGE.mul(Dimension::TIME),
            ],
            Domain::Hydraulic => [
                Dimension::PRESSURE,
                Dimension::VOLUME_FLOW,
                Dimension::VOLUME,
                Dimension::PRESSURE.mul(Dimension::TIME),
            ],
            Domain::Signal => return None,
        })
    }

    /// Default nominal (effort, flow) magnitudes in SI units, for nominal absolute
    /// tolerances: 1 in SI units for mechanics and electrics (the Modelica default nominal),
    /// 1 bar and 6 l/min (1e5 Pa, 1e-4 m^3/s) for hydraulics, where 1 Pa and 1 m^3/s are far
    /// from any real circuit; 1 for signals.
    pub fn default_nominal(self) -> (f64, f64) {
        match self {
            Domain::Hydraulic => (1e5, 1e-4),
            _ => (1.0, 1.0),
        }
    }

    /// Canonical name.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Translation => "translation",
            Domain::Rotation => "rotation",
            Domain::Electrical => "electrical",
            Domain::Hydraulic => "hydraulic",
            Domain::Signal => "signal",
        }
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A place in a model file (1-based line and column), for messages.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Loc {
    /// File name as given by the user (may be empty for models built in code).
    pub file: String,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub col: usize,
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.file.is_empty(), self.line) {
            (true, 0) => f.write_str("<model>"),
            (false, 0) => f.write_str(&self.file),
            (true, l) => write!(f, "line {l}, column {}", self.col),
            (false, l) => write!(f, "{}:{l}:{}", self.file, self.col),
        }
    }
}

/// Index of a symbol (the `k` of `Var::Unknown(k)`).
pub type SymId = u32;

/// What a symbol stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymbolKind {
    /// Effort of bond `b`.
    Effort(usize),
    /// Flow of bond `b`.
    Flow(usize),
    /// Stored quantity (q of a C, p of an I; or the effort/flow for co-energy state
    /// forms) of element `el`.
    Stored(usize),
    /// Output of signal equation `k`.
    Signal(usize),
    /// State `j` of signal block states.
    BlockState(usize),
}

/// A named model quantity.
#[derive(Clone, Debug)]
pub struct Symbol {
    /// Display name, e.g. `C1.q`, `b3.f`, `pid.out`.
    pub name: String,
    /// What it stands for.
    pub kind: SymbolKind,
}

/// Law of a storage element (C or I).
#[derive(Clone, Debug)]
pub enum StorageLaw {
    /// Linear: C: e = q / param; I: f = p / param.
    Linear(E),
    /// Nonlinear in the stored quantity: C: e = law(q); I: f = law(p); `law` refers to the
    /// element's stored-quantity symbol.
    Nonlinear(E),
    /// Co-energy state: C: the state is the effort e with de/dt = f / cap; I: the state is
    /// the flow with df/dt = e / cap; `cap` may depend on the state itself and on others.
    CoenergyState(E),
}

/// Law of a multiport storage field (a C-field or an I-field): a stored-energy function
/// `H` of the stored quantities of its ports (displacements q_i of a C-field, momenta p_i
/// of an I-field), from which each port's output follows: C-field e_i = dH/dq_i,
/// I-field f_i = dH/dp_i (f_i positive into the field). Every port is in integral
/// causality: d q_i / dt = f_i (C-field), d p_i / dt = e_i (I-field).
#[derive(Clone, Debug)]
pub struct FieldLaw {
    /// The stored energy H (J), an expression of the symbols in `stored` and of
    /// parameters (it may also depend on time and signals: a modulated field).
    pub energy: E,
    /// The stored-quantity symbol of each port, in port order (`X.q1`, `X.q2`, ... or
    /// `X.p1`, ...).
    pub stored: Vec<SymId>,
    /// Initial value of each stored quantity (expressions of parameters; 0 when not given).
    pub initial: Vec<E>,
}

/// Law of an R element.
#[derive(Clone, Debug)]
pub enum RLaw {
    /// e = r f (r may be modulated).
    Linear(E),
    /// e = law(f): `law` refers to the element's local flow through `local_flow`.
    EffortOfFlow(E),
    /// f = law(e): `law` refers to the element's effort.
    FlowOfEffort(E),
}

/// Element kind with its constitutive law.
#[derive(Clone, Debug)]
pub enum ElementKind {
    /// Effort source: e = value.
    Se(E),
    /// Flow source: f = value.
    Sf(E),
    /// Capacitive storage.
    C(StorageLaw),
    /// Inertive storage.
    I(StorageLaw),
    /// Resistor.
    R(RLaw),
    /// Transformer: e1 = ratio e2, f2 = ratio f1.
    TF(E),
    /// Gyrator: e1 = ratio f2, e2 = ratio f1.
    GY(E),
    /// Multiport capacitive field: e_i = dH/dq_i on port i (any number of ports).
    CField(FieldLaw),
    /// Multiport inertive field: f_i = dH/dp_i on port i.
    IField(FieldLaw),
    /// 0-junction (common effort).
    Zero,
    /// 1-junction (common flow).
    One,
}

impl ElementKind {
    /// Short type name (`Se`, `C`, `0`, ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            ElementKind::Se(_) => "Se",
            ElementKind::Sf(_) => "Sf",
            ElementKind::C(_) => "C",
            ElementKind::I(_) => "I",
            ElementKind::R(_) => "R",
            ElementKind::TF(_) => "TF",
            ElementKind::GY(_) => "GY",
            ElementKind::CField(_) => "CF",
            ElementKind::IField(_) => "IF",
            ElementKind::Zero => "0",
            ElementKind::One => "1",
        }
    }

    /// True for 0- and 1-junctions.
    pub fn is_junction(&self) -> bool {
        matches!(self, ElementKind::Zero | ElementKind::One)
    }

    /// True for TF and GY.
    pub fn is_two_port(&self) -> bool {
        matches!(self, ElementKind::TF(_) | ElementKind::GY(_))
    }

    /// The law of a C-field or I-field.
    pub fn field(&self) -> Option<&FieldLaw> {
        match self {
            ElementKind::CField(f) | ElementKind::IField(f) => Some(f),
            _ => None,
        }
    }
}

/// A bond-graph element.
#[derive(Clone, Debug)]
pub struct Element {
    /// Unique name.
    pub name: String,
    /// Kind and law.
    pub kind: ElementKind,
    /// Declared domain of each port (one-ports: `[d]`; TF/GY: `[d1, d2]`; fields: one
    /// per port; junctions: `[d]`, shared by all bonds).
    pub domains: Vec<Option<Domain>>,
    /// Symbol of the stored quantity (C and I only; a field's are in its [`FieldLaw`]).
    pub stored: Option<SymId>,
    /// Initial value of the stored quantity (expression of parameters), C and I only.
    pub initial: Option<E>,
    /// Where it was declared.
    pub loc: Loc,
    /// Component instance it was expanded from, if any.
    pub component: Option<String>,
}

/// A bond, with positive power from `from` to `to`.
#[derive(Clone, Debug)]
pub struct Bond {
    /// Name (`b1`, ... unless given).
    pub name: String,
    /// Source element index.
    pub from: usize,
    /// Port index at the source (0 for one-ports and junctions; 0 or 1 for TF/GY; 0 to
    /// n - 1 for a field of n ports).
    pub from_port: usize,
    /// Target element index.
    pub to: usize,
    /// Port index at the target.
    pub to_port: usize,
    /// Effort symbol.
    pub e: SymId,
    /// Flow symbol.
    pub f: SymId,
    /// Where it was declared.
    pub loc: Loc,
}

/// An algebraic signal equation `sym = def`.
#[derive(Clone, Debug)]
pub struct SignalEq {
    /// Output symbol.
    pub sym: SymId,
    /// Defining expression.
    pub def: E,
    /// Owning block name.
    pub block: String,
    /// Where it was declared.
    pub loc: Loc,
}

/// A state of a signal block (always integrated): `d sym / dt = deriv`.
#[derive(Clone, Debug)]
pub struct BlockState {
    /// State symbol.
    pub sym: SymId,
    /// Initial value (expression of parameters).
    pub initial: E,
    /// Time derivative.
    pub deriv: E,
    /// Owning block name.
    pub block: String,
}

/// A model parameter.
#[derive(Clone, Debug)]
pub struct Param {
    /// Name.
    pub name: String,
    /// SI value (for derived parameters, the value at definition time).
    pub value: f64,
    /// Expression in other parameters for derived parameters.
    pub derived: Option<E>,
    /// Dimension, when the value was given with a unit.
    pub dim: Option<crate::units::Dimension>,
    /// Unit as written, for display.
    pub unit: Option<String>,
    /// Description.
    pub description: String,
    /// Where it was declared.
    pub loc: Loc,
}

/// A named output (a column of the result table).
#[derive(Clone, Debug)]
pub struct Output {
    /// Column name.
    pub name: String,
    /// Expression.
    pub expr: E,
    /// Where it was declared.
    pub loc: Loc,
}

/// Default simulation settings of a model (all overridable).
#[derive(Clone, Debug, PartialEq)]
pub struct SimSettings {
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Output interval (s).
    pub dt_out: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance: one value for every state, or from each state's nominal magnitude.
    pub atol: Atol,
    /// Typical magnitudes of the domains' efforts and flows, and of single states, for
    /// `atol = "nominal"` (`[simulation.nominal]`).
    pub nominal: Nominals,
    /// Solver name (see `powerbond simulate --help`).
    pub solver: String,
}

/// The absolute tolerance of the integrator.
#[derive(Clone, Debug, PartialEq)]
pub enum Atol {
    /// The same absolute tolerance on every state, in the state's SI units.
    Value(f64),
    /// `atol_i = rtol * nominal_i` with the nominal magnitude of each state (see
    /// [`Nominals`]): the tolerance follows the size of each state, so a hose split into
    /// more segments (smaller volumes and momenta per segment) keeps the same accuracy per
    /// segment in pressure and flow.
    Nominal,
}

impl Atol {
    /// Whether `s` is the word that selects [`Atol::Nominal`] (`"nominal"`, any case).
    pub fn is_nominal(s: &str) -> bool {
        s.trim().eq_ignore_ascii_case("nominal")
    }

    /// Read `"nominal"` or a positive number (SI, units allowed: `"1e-9"`).
    pub fn parse(s: &str) -> Result<Atol, String> {
        let s = s.trim();
        if Atol::is_nominal(s) {
            return Ok(Atol::Nominal);
        }
        let v = crate::units::parse_quantity(s)
            .map(|q| q.value)
            .map_err(|e| format!("atol '{s}': expected a positive number or \"nominal\" ({e})"))?;
        Atol::value(v)
    }

    /// A positive, finite value.
    pub fn value(v: f64) -> Result<Atol, String> {
        if v.is_finite() && v > 0.0 {
            Ok(Atol::Value(v))
        } else {
            Err(format!("atol {v} must be positive and finite"))
        }
    }
}

impl fmt::Display for Atol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Atol::Value(v) => write!(f, "{v:e}"),
            Atol::Nominal => f.write_str("nominal"),
        }
    }
}

/// Typical magnitudes for nominal absolute tolerances.
///
/// The nominal magnitude of a state follows from its element: a linear C with capacity C
/// stores `q = C e`, so its nominal is `C * e_nom` of its domain; a linear I with inertance I,
/// `I * f_nom`; a storage whose state is the effort (or flow) itself, `e_nom` (or `f_nom`); a
/// nonlinear law, `e_nom / |de/dq|` at the initial state (or `f_nom / |df/dp|`); a signal
/// block's state, 1. A storage element of no known domain uses `e_nom = f_nom = 1`. An
/// entry in `states` replaces the derived value of that state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Nominals {
    /// Per domain: nominal effort and flow (SI), replacing [`Domain::default_nominal`].
    pub domains: Vec<(Domain, f64, f64)>,
    /// Per state (`element.q`, `element.p`, `element.e`, `element.f`, a block's state):
    /// the nominal magnitude in the state's SI units, with where it was written.
    pub states: Vec<(String, f64, Loc)>,
}

impl Nominals {
    /// Nominal (effort, flow) of a domain: the model's own or the default.
    pub fn of(&self, d: Domain) -> (f64, f64) {
        self.domains
            .iter()
            .rev()
            .find(|(dd, _, _)| *dd == d)
            .map_or_else(|| d.default_nominal(), |&(_, e, f)| (e, f))
    }
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            t_start: 0.0,
            t_end: 1.0,
            dt_out: 0.01,
            rtol: 1e-6,
            atol: Atol::Value(1e-9),
            nominal: Nominals::default(),
            solver: "auto".into(),
        }
    }
}

/// A whole validated model.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// Expression arena for every law of the model.
    pub pool: Pool,
    /// Parameters (`Var::Param(i)` is `params[i]`).
    pub params: Vec<Param>,
    /// Symbols (`Var::Unknown(k)` is `symbols[k]`).
    pub symbols: Vec<Symbol>,
    /// Elements.
    pub elements: Vec<Element>,
    /// Bonds.
    pub bonds: Vec<Bond>,
    /// Algebraic signal equations.
    pub signals: Vec<SignalEq>,
    /// Signal block states.
    pub block_states: Vec<BlockState>,
    /// Named outputs.
    pub outputs: Vec<Output>,
    /// Default simulation settings.
    pub sim: SimSettings,
    /// Guard rails: conditions reported as warnings after a run.
    pub monitors: Vec<Monitor>,
}

impl Model {
    /// A new symbol.
    pub fn add_symbol(&mut self, name: impl Into<String>, kind: SymbolKind) -> SymId {
        let id = self.symbols.len() as SymId;
        let name = name.into();
        self.pool.set_name(Var::Unknown(id), name.clone());
        self.symbols.push(Symbol { name, kind });
        id
    }

    /// Expression of a symbol.
    pub fn sym(&mut self, s: SymId) -> E {
        self.pool.var(Var::Unknown(s))
    }

    /// Index of a parameter by name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Index of an element by name.
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }

    /// The bonds attached to element `el`, in declaration order, as (bond index, port).
    pub fn bonds_of(&self, el: usize) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for (k, b) in self.bonds.iter().enumerate() {
            if b.from == el {
                v.push((k, b.from_port));
            }
            if b.to == el {
                v.push((k, b.to_port));
            }
        }
        v
    }

    /// The bonds of every element in one pass over the bonds: `bond_lists()[el]` equals
    /// [`Model::bonds_of`]`(el)`. Use it in loops over all elements (linear, where calling
    /// `bonds_of` per element is quadratic in the model size).
    pub fn bond_lists(&self) -> Vec<Vec<(usize, usize)>> {
        let mut v = vec![Vec::new(); self.elements.len()];
        for (k, b) in self.bonds.iter().enumerate() {
            if let Some(l) = v.get_mut(b.from) {
                l.push((k, b.from_port));
            }
            if let Some(l) = v.get_mut(b.to) {
                l.push((k, b.to_port));
            }
        }
        v
    }

    /// +1 when bond `b` points into element `el`, -1 when it points out of it.
    pub fn sign_into(&self, b: usize, el: usize) -> f64 {
        if self.bonds[b].to == el {
            1.0
        } else {
            -1.0
        }
    }
}
