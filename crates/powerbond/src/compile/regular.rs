//! Which causal form of a linear resistor stays regular (issue #14 1b).
//!
//! A linear resistor `e = R f` can be written in resistance form (`e = R f`, the R sets
//! the effort) or conductance form (`f = e / R`, the R sets the flow). Where `R` can reach
//! zero the conductance form divides by zero; where it can grow without bound the
//! resistance form overflows. [`linear_r_preference`] looks at the expression of `R`
//! and says which form to prefer when the causality is a free choice.

use crate::causality::{RCausality, RPreference};
use crate::expr::{Func1, Func2, Node, Pool, Var, E};

/// The preference of a linear resistor with resistance `r` (an expression of parameters,
/// signals, states and time), `params` the current parameter values:
///
/// - `R` is zero (or subnormal) at the current parameter values: hard preference
///   [`RPreference::SetsEffort`] (the conductance form cannot be evaluated at all);
/// - `R` can grow without bound (a division by something that can reach zero, `tan`,
///   `ln` of something that can reach zero): [`RPreference::Regular`] with `SetsFlow`;
/// - `R` can reach zero (a parameter, which `--set` or a sweep can set to 0; `max(0, ..)`,
///   `cos`, `sin`, a difference, a state or a signal): `Regular(SetsEffort)`;
/// - otherwise (a non-zero constant): no preference.
pub(crate) fn linear_r_preference(pool: &Pool, r: E, params: &[f64]) -> RPreference {
    let only_params = !pool.depends_on(r, |v| !matches!(v, Var::Param(_)));
    if only_params {
        let v = value_at_params(pool, r, params);
        if v.is_finite() && v.abs() < f64::MIN_POSITIVE {
            return RPreference::SetsEffort;
        }
    }
    if let Some(c) = pool.as_const(r) {
        return if c.abs() < f64::MIN_POSITIVE {
            RPreference::SetsEffort
        } else {
            RPreference::None
        };
    }
    if may_blow(pool, r) {
        RPreference::Regular(RCausality::SetsFlow)
    } else if may_vanish(pool, r) {
        RPreference::Regular(RCausality::SetsEffort)
    } else {
        RPreference::None
    }
}

/// The value of a parameter-only expression at the given parameter values.
pub(crate) fn value_at_params(pool: &Pool, e: E, params: &[f64]) -> f64 {
    pool.eval(e, &|v| match v {
        Var::Param(i) => params.get(i as usize).copied().unwrap_or(f64::NAN),
        _ => f64::NAN,
    })
}

/// Can the expression take the value 0 during a run (conservatively: true unless shown
/// otherwise)?
fn may_vanish(pool: &Pool, e: E) -> bool {
    if let Some(c) = pool.as_const(e) {
        return c == 0.0;
    }
    match pool.node(e) {
        Node::Const(_) => false,
        Node::Var(_) => true,
        Node::Mul(a, b) => may_vanish(pool, a) || may_vanish(pool, b),
        Node::Div(a, b) => may_vanish(pool, a) || may_blow(pool, b),
        Node::Pow(a, _) => may_vanish(pool, a),
        Node::F1(f, a) => match f {
            Func1::Exp | Func1::Cosh => false,
            Func1::Neg
            | Func1::Abs
            | Func1::Sqrt
            | Func1::Sign
            | Func1::Tanh
            | Func1::Atan
            | Func1::Asin
            | Func1::Sinh
            | Func1::Tan => may_vanish(pool, a),
            _ => true,
        },
        Node::F2(Func2::Max, a, b) => !(positive_const(pool, a) || positive_const(pool, b)),
        Node::F2(Func2::Min, a, b) => !(negative_const(pool, a) || negative_const(pool, b)),
        Node::Clamp(_, lo, hi) => !(positive_const(pool, lo) || negative_const(pool, hi)),
        Node::IfPos(_, a, b) => may_vanish(pool, a) || may_vanish(pool, b),
        _ => true,
    }
}

/// Can the expression grow without bound (or become infinite) during a run while its
/// inputs stay finite?
fn may_blow(pool: &Pool, e: E) -> bool {
    if pool.as_const(e).is_some() {
        return false;
    }
    match pool.node(e) {
        Node::Const(_) | Node::Var(_) => false,
        Node::Add(a, b) | Node::Mul(a, b) => may_blow(pool, a) || may_blow(pool, b),
        Node::Div(a, b) => may_blow(pool, a) || may_vanish(pool, b),
        Node::Pow(a, b) => {
            may_blow(pool, a)
                || may_blow(pool, b)
                || (pool.as_const(b).is_none_or(|c| c < 0.0) && may_vanish(pool, a))
        }
        Node::F1(f, a) => match f {
            Func1::Tan => true,
            Func1::Ln => may_vanish(pool, a) || may_blow(pool, a),
            _ => may_blow(pool, a),
        },
        Node::F2(_, a, b) => may_blow(pool, a) || may_blow(pool, b),
        Node::Clamp(_, lo, hi) => may_blow(pool, lo) || may_blow(pool, hi),
        Node::IfPos(_, a, b) => may_blow(pool, a) || may_blow(pool, b),
        Node::Table(..) => false,
    }
}

fn positive_const(pool: &Pool, e: E) -> bool {
    pool.as_const(e).is_some_and(|c| c > 0.0)
}

fn negative_const(pool: &Pool, e: E) -> bool {
    pool.as_const(e).is_some_and(|c| c < 0.0)
}

/// `Err(ZeroParameter)` when `p` (the C or I of a linear storage element, or a TF/GY
/// ratio) depends on parameters only and is zero, `-0` or subnormal at their values,
/// where the element's law in its causality divides by it (`law`, e.g. `e = q / C`): the
/// first evaluation would be infinite or NaN. Found at compile time, exit 2, naming the
/// element, instead of a non-finite state at run time.
pub(crate) fn nonzero_divisor(
    model: &crate::graph::Model,
    pool: &Pool,
    p: E,
    params: &[f64],
    element: &str,
    quantity: &'static str,
    law: &'static str,
) -> Result<(), super::CompileError> {
    if pool.depends_on(p, |v| !matches!(v, Var::Param(_))) {
        return Ok(());
    }
    let value = value_at_params(pool, p, params);
    if value.is_finite() && value.abs() < f64::MIN_POSITIVE {
        return Err(super::CompileError::ZeroParameter {
            element: element.to_string(),
            quantity,
            value,
            law,
            loc: super::decl_loc(model, &[element]),
        });
    }
    Ok(())
}
