//! What every stage of the builder shares: the model under construction, its name table,
//! and reading a value as an expression or a quantity with its unit checked.

use crate::expr::parse::parse as parse_expr;
use crate::expr::{Pool, Var, E};
use crate::graph::{Domain, Loc, Model, SymId};
use crate::spec::{ErrorKind, Field, ItemSpec, ModelError, Spanned, Value};
use crate::units::{self, Dimension};
use std::collections::HashMap;

/// Effort, flow, displacement and momentum dimensions of a domain.
pub(super) fn domain_dims(d: Domain) -> Option<[Dimension; 4]> {
    d.dimensions()
}

/// Index of the effort dimension in [`domain_dims`].
pub(super) const EFFORT: usize = 0;
/// Index of the flow dimension.
pub(super) const FLOW: usize = 1;
/// Index of the displacement dimension.
pub(super) const DISP: usize = 2;
/// Index of the momentum dimension.
pub(super) const MOM: usize = 3;

/// How an expression name resolves.
#[derive(Clone, Copy, Debug)]
pub(super) enum Ref {
    /// A symbol of the model (a bond's effort or flow, a stored quantity, a signal).
    Sym(SymId),
    /// The negated symbol (a flow counted the other way).
    NegSym(SymId),
    /// Parameter number i.
    Param(u32),
}

/// The model under construction and its name table, shared by the stages.
pub(super) struct Ctx {
    /// The model being built.
    pub(super) model: Model,
    /// What each name of the model's expressions stands for.
    pub(super) names: HashMap<String, Ref>,
    /// The checks made so far on values of parameter-only expressions, to be replayed
    /// on other parameter values without a build ([`super::revalue`]).
    pub(super) checks: Vec<ValueCheck>,
}

/// A check the build made on the value of a parameter-only expression (or of one
/// parameter): [`super::revalue::Revalue`] replays it on new parameter values. Each
/// rule's `fails` is the one the build's message comes from.
#[derive(Clone, Debug)]
pub(crate) enum ValueCheck {
    /// Positive and finite (or zero too with `allow_zero`): [`positive_fails`].
    Positive(E, bool),
    /// Not zero (a transfer function's leading denominator coefficient).
    NonZero(E),
    /// Finite and not zero (a TF or GY ratio): [`ratio_fails`].
    FiniteNonZero(E),
    /// The first not above the second (a limiter's min and max).
    NotAbove(E, E),
    /// Parameter number `.0` in a submodel's declared range (`min`, `max`, SI).
    Range(usize, Option<f64>, Option<f64>),
}

/// The rule of [`ValueCheck::Positive`].
pub(super) fn positive_fails(v: f64, allow_zero: bool) -> bool {
    !v.is_finite() || v < 0.0 || (!allow_zero && v == 0.0)
}

/// The rule of [`ValueCheck::FiniteNonZero`].
pub(super) fn ratio_fails(r: f64) -> bool {
    r == 0.0 || !r.is_finite()
}

/// The rule of [`ValueCheck::Range`] (the messages are [`crate::model::submodel`]'s).
pub(super) fn range_fails(x: f64, min: Option<f64>, max: Option<f64>) -> bool {
    min.is_some_and(|m| x < m || x.is_nan()) || max.is_some_and(|m| x > m || x.is_nan())
}

impl ValueCheck {
    /// Whether the check fails with the parameter values `params` (every parameter, in
    /// the model's order, derived ones included).
    pub(crate) fn fails(&self, pool: &Pool, params: &[f64]) -> bool {
        let at = |e: E| {
            pool.eval(e, &|v| match v {
                Var::Param(i) => params[i as usize],
                _ => f64::NAN,
            })
        };
        match *self {
            ValueCheck::Positive(e, allow_zero) => positive_fails(at(e), allow_zero),
            ValueCheck::NonZero(e) => at(e) == 0.0,
            ValueCheck::FiniteNonZero(e) => ratio_fails(at(e)),
            ValueCheck::NotAbove(a, b) => at(a) > at(b),
            ValueCheck::Range(i, min, max) => range_fails(params[i], min, max),
        }
    }
}

/// An error at `loc`.
pub(super) fn err(kind: ErrorKind, loc: &Loc, msg: impl Into<String>) -> ModelError {
    ModelError::new(kind, loc.clone(), msg)
}

impl Ctx {
    /// Parse a value as an expression with extra local names.
    pub(super) fn expr(
        &mut self,
        v: &Spanned,
        locals: &[(&str, Ref)],
        expected: Option<Dimension>,
        what: &str,
    ) -> Result<E, ModelError> {
        match &v.value {
            Value::Number(x) => {
                if !x.is_finite() {
                    return Err(err(
                        ErrorKind::NonPhysical,
                        &v.loc,
                        format!("{what}: value is not finite"),
                    ));
                }
                Ok(self.model.pool.c(*x))
            }
            Value::Bool(_) | Value::List(_) => Err(err(
                ErrorKind::Type,
                &v.loc,
                format!("{what}: expected a number or an expression"),
            )),
            Value::Text(s) => match self.text_value(s, v, locals, what)? {
                TextValue::Quantity(q) => {
                    if let Some(exp) = expected {
                        if q.dim != exp && q.dim != Dimension::NONE {
                            return Err(err(
                                ErrorKind::Unit,
                                &v.loc,
                                format!(
                                    "{what}: '{s}' is {}, expected {}",
                                    q.dim.describe(),
                                    exp.describe()
                                ),
                            ));
                        }
                    }
                    Ok(self.model.pool.c(q.value))
                }
                TextValue::Expr(e) => {
                    // A lone parameter name: check its unit when it has one.
                    if let (Some(exp), Some(Ref::Param(i))) = (expected, self.names.get(s.trim())) {
                        if let Some(d) = self.model.params[*i as usize].dim {
                            if d != exp && d != Dimension::NONE {
                                return Err(err(
                                    ErrorKind::Unit,
                                    &v.loc,
                                    format!(
                                        "{what}: parameter '{}' is {}, expected {}",
                                        s.trim(),
                                        d.describe(),
                                        exp.describe()
                                    ),
                                ));
                            }
                        }
                    }
                    Ok(e)
                }
            },
        }
    }

    /// A text value: an expression (names and operators) when it parses as one,
    /// otherwise a number with a unit ("70 bar").
    pub(super) fn text_value(
        &mut self,
        s: &str,
        v: &Spanned,
        locals: &[(&str, Ref)],
        what: &str,
    ) -> Result<TextValue, ModelError> {
        let mut pool = std::mem::take(&mut self.model.pool);
        let names = &self.names;
        let mut resolve = |p: &mut Pool, name: &str| -> Option<E> {
            let r = locals
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, r)| *r)
                .or_else(|| names.get(name).copied());
            match r {
                Some(Ref::Sym(s)) => Some(p.var(Var::Unknown(s))),
                Some(Ref::NegSym(s)) => {
                    let x = p.var(Var::Unknown(s));
                    Some(p.neg(x))
                }
                Some(Ref::Param(i)) => Some(p.var(Var::Param(i))),
                None if name == "t" || name == "time" => Some(p.var(Var::Time)),
                None => None,
            }
        };
        let r = parse_expr(&mut pool, s, &mut resolve);
        self.model.pool = pool;
        match r {
            Ok(e) => Ok(TextValue::Expr(e)),
            Err(pe) => match units::parse_quantity(s.trim()) {
                Ok(q) => Ok(TextValue::Quantity(q)),
                Err(ue) if looks_like_quantity(s) => {
                    Err(err(ErrorKind::Unit, &v.loc, format!("{what}: {ue}")))
                }
                Err(_) => Err(err(
                    ErrorKind::Expression,
                    &v.loc_at(pe.offset),
                    format!("{what}: {}", pe.message),
                )),
            },
        }
    }

    /// Evaluate a parameter-only expression with the current parameter values.
    pub(super) fn param_value(&self, e: E) -> Option<f64> {
        let params = &self.model.params;
        let mut ok = true;
        let v = self.model.pool.eval(e, &|v| match v {
            Var::Param(i) => params[i as usize].value,
            _ => f64::NAN,
        });
        if self
            .model
            .pool
            .depends_on(e, |v| !matches!(v, Var::Param(_)))
        {
            ok = false;
        }
        ok.then_some(v)
    }

    /// Check that a parameter-only expression is positive (or non-negative).
    pub(super) fn check_positive(
        &mut self,
        e: E,
        loc: &Loc,
        what: &str,
        allow_zero: bool,
    ) -> Result<(), ModelError> {
        if let Some(v) = self.param_value(e) {
            self.checks.push(ValueCheck::Positive(e, allow_zero));
            if positive_fails(v, allow_zero) {
                let need = if allow_zero {
                    "zero or positive"
                } else {
                    "positive"
                };
                return Err(err(
                    ErrorKind::NonPhysical,
                    loc,
                    format!("{what} is {v}, it must be {need}"),
                ));
            }
        }
        Ok(())
    }
}

/// What a text value turned out to be.
pub(super) enum TextValue {
    /// An expression of the model.
    Expr(E),
    /// A number with a unit.
    Quantity(units::Quantity),
}

/// True for texts written as a number followed by a unit ("70 barr"), so that a failed
/// parse reports the unit, not the expression syntax.
fn looks_like_quantity(s: &str) -> bool {
    let t = s.trim();
    let num_end = t
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || ((c == '-' || c == '+')
                    && (i == 0 || matches!(t.as_bytes()[i - 1], b'e' | b'E')))
                || ((c == 'e' || c == 'E') && i > 0))
        })
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (num, rest) = t.split_at(num_end);
    num.parse::<f64>().is_ok()
        && rest.starts_with(char::is_whitespace)
        && rest
            .trim()
            .chars()
            .next()
            .is_some_and(|c| !"+-*/^(".contains(c))
}

/// A value that must be a string.
pub(super) fn text_of(v: &Spanned, what: &str) -> Result<String, ModelError> {
    match &v.value {
        Value::Text(s) => Ok(s.clone()),
        _ => Err(err(
            ErrorKind::Type,
            &v.loc,
            format!("{what} must be a string"),
        )),
    }
}

/// The field `key` of an item.
pub(super) fn field<'a>(item: &'a ItemSpec, key: &str) -> Option<&'a Field> {
    item.field(key)
}
