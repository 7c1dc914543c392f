//! What can go wrong compiling a model ([`CompileError`]), and the place of each error in
//! the model file: errors are raised with the declaration of the element, bond or signal
//! block they name ([`CompileError::loc`]).

use crate::causality;
use crate::graph::{Loc, Model, SymId, SymbolKind};

/// What can go wrong turning a valid model into equations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// Causality could not be assigned.
    #[error("causality: {error}")]
    Causality {
        /// What the causality assignment found (boxed: it is large; part of the
        /// message, so not also the error's `source`).
        error: Box<causality::CausalityError>,
        /// The declaration of the first element (or bond) the error names.
        loc: Loc,
    },
    /// A storage element in derivative causality that cannot be eliminated (a modulated
    /// linear parameter, a law of more than its own stored quantity, a port of a storage
    /// field); `hint` says why.
    #[error("element '{element}' ends in derivative causality and cannot be eliminated: {hint}")]
    DerivativeNonlinear {
        /// Element name.
        element: String,
        /// What to change.
        hint: String,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// An algebraic loop that is not linear in its unknowns (no Newton solver for it).
    #[error("nonlinear algebraic loop through {}: unknowns {}; the loop cannot be solved explicitly (add a small storage element to break it, or write the law in the other causal form)", elements.join(", "), unknowns.join(", "))]
    NonlinearLoop {
        /// Unknown symbols of the loop.
        unknowns: Vec<String>,
        /// Elements on the loop.
        elements: Vec<String>,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// An input name (for linearisation) that is no source, signal or parameter.
    #[error("unknown input '{name}': an input is a source element (Se, Sf), a signal block or a parameter; the model has {known}")]
    UnknownInput {
        /// The name given.
        name: String,
        /// What the model has.
        known: String,
    },
    /// A linear loop whose matrix is singular.
    #[error("the algebraic loop through {} is singular (its equations do not determine {})", elements.join(", "), unknowns.join(", "))]
    SingularLoop {
        /// Unknown symbols of the loop.
        unknowns: Vec<String>,
        /// Elements on the loop.
        elements: Vec<String>,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// An algebraic loop with no regular solution at the initial point: singular there at
    /// the parameter values (a vanishing determinant, a singular Newton Jacobian) or
    /// without a solution Newton can find.
    #[error("the algebraic loop through {} has no regular solution at the initial point (t = {} s), so the first evaluation would be NaN: {detail}; its unknowns {} are not determined there (check the signs and values of its laws' parameters, or add a small storage element to break the loop)", elements.join(", "), crate::solve::fmt_time(*t), unknowns.join(", "))]
    SingularLoopAt {
        /// Unknown symbols of the loop.
        unknowns: Vec<String>,
        /// Elements on the loop.
        elements: Vec<String>,
        /// The initial time (s).
        t: f64,
        /// What failed there.
        detail: String,
        /// Where the loop's first element is declared (file:line:col; line 0 when the
        /// model has no file).
        loc: Loc,
    },
    /// Signal blocks that feed each other without a state in between.
    #[error("signal blocks form a cycle without a state (algebraic loop of signals): {}", blocks.join(" -> "))]
    SignalLoop {
        /// Blocks on the cycle.
        blocks: Vec<String>,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// An initial state that evaluates to NaN or infinity (e.g. `q0 = "1 / z"` with `z = 0`).
    #[error("the initial value of the state {state} is {value}: it must be finite (check the initial-value field of its element and the parameters it uses)")]
    NonFiniteInitial {
        /// State name (`element.q`, `element.p`, ...).
        state: String,
        /// The value.
        value: f64,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// A linear resistor whose resistance is zero (or subnormal) at the parameter values
    /// but whose causality the graph forces into the conductance form `f = e / R`: no
    /// causal assignment keeps it regular.
    #[error("resistor '{element}' has R = {value:e}, but the bond graph forces it to set the flow (f = e / R), which divides by zero; no regular causality exists: give it a non-zero resistance or connect it where it can set the effort (e = R f)")]
    ZeroResistance {
        /// Element name.
        element: String,
        /// Its resistance at the parameter values.
        value: f64,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// A capacitance, inertia or TF/GY ratio that is zero (or subnormal, or `-0`) at the
    /// parameter values where the element's law, in the causality the graph gives it,
    /// divides by it (C: e = q / C; I: f = p / I; TF: e2 = e1 / n; GY: f = e / r), so
    /// the first evaluation would be infinite or NaN.
    #[error("element '{element}' has {quantity} = {value:e}, but in its causality its law divides by it ({law}); give it a non-zero {quantity}")]
    ZeroParameter {
        /// Element name.
        element: String,
        /// The parameter's role: `C`, `I`, `the ratio`.
        quantity: &'static str,
        /// Its value at the parameter values.
        value: f64,
        /// The law that divides by it, e.g. `e = q / C`.
        law: &'static str,
        /// Where it is declared in the model file (file:line:col; line 0 when the model
        /// has no file).
        loc: Loc,
    },
    /// The wall-clock limit ([`super::CompileOptions::deadline`]) was used up while the
    /// model was being read and compiled; exit code 3 in the CLI, as the limit during a
    /// run.
    #[error("the wall-clock limit of {} s was used up before the simulation started: reading and compiling the model took {} s (stopped while {stage})", crate::solve::fmt_time(*limit), crate::solve::fmt_time(*spent))]
    WallClockLimit {
        /// The limit (s).
        limit: f64,
        /// The time spent when compilation stopped (s).
        spent: f64,
        /// What compilation was doing.
        stage: String,
    },
    /// An internal inconsistency (a bug): please report it.
    #[error("internal error: {0}")]
    Internal(String),
}

impl CompileError {
    /// The declaration the error is about (file:line:col), taken from the built model
    /// when the error was found: the element, signal block or bond it names first.
    /// `None` for errors of the options (an unknown input) and internal errors.
    pub fn loc(&self) -> Option<&Loc> {
        match self {
            CompileError::Causality { loc, .. }
            | CompileError::DerivativeNonlinear { loc, .. }
            | CompileError::NonlinearLoop { loc, .. }
            | CompileError::SingularLoop { loc, .. }
            | CompileError::SingularLoopAt { loc, .. }
            | CompileError::SignalLoop { loc, .. }
            | CompileError::NonFiniteInitial { loc, .. }
            | CompileError::ZeroResistance { loc, .. }
            | CompileError::ZeroParameter { loc, .. } => Some(loc),
            CompileError::UnknownInput { .. }
            | CompileError::WallClockLimit { .. }
            | CompileError::Internal(_) => None,
        }
    }

    /// The elements (or signal blocks) the error is about, most relevant first.
    pub fn elements(&self) -> Vec<String> {
        match self {
            CompileError::Causality { error, .. } => causality_names(error),
            CompileError::DerivativeNonlinear { element, .. } => {
                element.split(", ").map(str::to_string).collect()
            }
            CompileError::NonlinearLoop { elements, .. }
            | CompileError::SingularLoop { elements, .. }
            | CompileError::SingularLoopAt { elements, .. } => elements.clone(),
            CompileError::SignalLoop { blocks, .. } => blocks.clone(),
            CompileError::NonFiniteInitial { state, .. } => {
                let el = state.rsplit_once('.').map_or(state.as_str(), |(e, _)| e);
                vec![el.to_string(), state.clone()]
            }
            CompileError::ZeroResistance { element, .. }
            | CompileError::ZeroParameter { element, .. } => vec![element.clone()],
            CompileError::UnknownInput { .. }
            | CompileError::WallClockLimit { .. }
            | CompileError::Internal(_) => vec![],
        }
    }
}

/// Names of the elements a symbol belongs to (for messages).
pub(crate) fn elements_of_symbol(model: &Model, s: SymId) -> Vec<String> {
    match model.symbols[s as usize].kind {
        SymbolKind::Effort(b) | SymbolKind::Flow(b) => {
            let bond = &model.bonds[b];
            vec![
                model.elements[bond.from].name.clone(),
                model.elements[bond.to].name.clone(),
            ]
        }
        SymbolKind::Stored(el) => vec![model.elements[el].name.clone()],
        SymbolKind::Signal(k) => vec![model
            .signals
            .get(k)
            .map(|s| s.block.clone())
            .unwrap_or_default()],
        SymbolKind::BlockState(_) => vec![],
    }
}

/// The elements a causality error names, most relevant first (the elements whose
/// assignments meet, then the node where they meet; `bond NAME` for a bond).
pub(super) fn causality_names(c: &causality::CausalityError) -> Vec<String> {
    use causality::{CausalityError as C, ConflictSite};
    let site = |s: &ConflictSite| match s {
        ConflictSite::Node { name, .. } => vec![name.clone()],
        ConflictSite::Bond { .. } => vec![],
    };
    match c {
        C::Conflict {
            site: s, elements, ..
        } => {
            let mut v = elements.clone();
            v.extend(site(s));
            v
        }
        C::BadArity { node, .. } => vec![node.clone()],
        C::SelfLoop { node, .. } => vec![node.clone()],
        C::BadBondEnd { .. } => vec![],
        C::Unassignable {
            element, elements, ..
        } => {
            let mut v = vec![element.clone()];
            v.extend(elements.iter().cloned());
            v
        }
    }
}

/// The declaration in `model` of the first of `names` (elements, `bond NAME`s or signal
/// blocks of the model, as the compiler names them in its errors) that has one, else
/// the model's file (or name). Used where a compile error is raised, so the error
/// carries its place.
pub(crate) fn decl_loc<S: AsRef<str>>(model: &Model, names: &[S]) -> Loc {
    for name in names {
        let name = name.as_ref();
        if let Some(b) = name.strip_prefix("bond ") {
            if let Some(bond) = model.bonds.iter().find(|x| x.name == b) {
                if bond.loc.line > 0 {
                    return bond.loc.clone();
                }
            }
            continue;
        }
        if let Some(el) = model.elements.iter().find(|x| x.name == name) {
            if el.loc.line > 0 {
                return el.loc.clone();
            }
        }
        if let Some(s) = model.signals.iter().find(|s| s.block == name) {
            if s.loc.line > 0 {
                return s.loc.clone();
            }
        }
        // a port of a storage field (`X.p2`)
        if let Some((el, _)) = name.rsplit_once('.') {
            if let Some(e) = model.elements.iter().find(|x| x.name == el) {
                if e.kind.field().is_some() && e.loc.line > 0 {
                    return e.loc.clone();
                }
            }
        }
    }
    model_loc(model)
}

/// The place of a compile error: the place it carries ([`CompileError::loc`]) when that
/// has a line, else the model's file (or name).
pub fn compile_error_place(model: &Model, e: &CompileError) -> Loc {
    match e.loc() {
        Some(l) if l.line > 0 => l.clone(),
        _ => model_loc(model),
    }
}

/// The model's file as a place without a line (its name when it has no file).
pub fn model_loc(model: &Model) -> Loc {
    let file = model
        .elements
        .first()
        .map(|e| e.loc.file.clone())
        .filter(|f| !f.is_empty())
        .unwrap_or_else(|| model.name.clone());
    Loc {
        file,
        line: 0,
        col: 0,
    }
}
