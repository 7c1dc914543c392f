//! Names and parameters: every name is unique and valid, `--set` overrides replace
//! parameter values (with the same dimension), parameters get their values (numbers,
//! quantities with units, or expressions of other parameters, resolved in dependency
//! order).

use super::ctx::{err, Ctx, Ref, TextValue};
use crate::expr::Var;
use crate::graph::{Loc, Model, Param};
use crate::spec::{ErrorKind, ModelError, ModelSpec, Spanned, Value};
use crate::units::{self, Dimension};
use std::collections::HashMap;

/// Element and signal names must be unique, valid and not reserved; returns each name's
/// place.
pub(super) fn check_names(
    spec: &ModelSpec,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<HashMap<String, Loc>, ModelError> {
    // ---- names must be unique
    let mut seen: HashMap<String, Loc> = HashMap::new();
    for it in spec.elements.iter().chain(&spec.blocks) {
        if matches!(it.name.as_str(), "t" | "time" | "pi") {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&it.loc),
                format!(
                    "'{}' is reserved (time and the constant pi) and cannot name an element or signal",
                    it.name
                ),
            ));
        }
        if let Some(prev) = seen.insert(it.name.clone(), floc(&it.loc)) {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&it.loc),
                format!("the name '{}' is used twice (first at {prev})", it.name),
            ));
        }
        if !valid_name(&it.name, it.component.is_some()) {
            return Err(err(
                ErrorKind::Syntax,
                &floc(&it.loc),
                format!(
                    "'{}' is not a valid name (letters, digits and _, not starting with a digit)",
                    it.name
                ),
            ));
        }
    }
    Ok(seen)
}

/// Declare the parameters (names first, so that they may refer to each other), then
/// give them their values; `seen` holds the element and signal names.
pub(super) fn params(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    seen: &HashMap<String, Loc>,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<(), ModelError> {
    // ---- parameters: names first (so they may refer to each other), then values
    for (i, p) in spec.params.iter().enumerate() {
        if !valid_name(&p.name, p.component.is_some()) {
            return Err(err(
                ErrorKind::Syntax,
                &floc(&p.loc),
                format!("'{}' is not a valid parameter name", p.name),
            ));
        }
        if ctx.names.contains_key(&p.name) || seen.contains_key(&p.name) && is_block(spec, &p.name)
        {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&p.loc),
                format!("the parameter '{}' is declared twice", p.name),
            ));
        }
        if p.name == "t" || p.name == "time" || p.name == "pi" {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&p.loc),
                format!("'{}' is reserved and cannot be a parameter name", p.name),
            ));
        }
        ctx.names.insert(p.name.clone(), Ref::Param(i as u32));
        ctx.model
            .pool
            .set_name(Var::Param(i as u32), p.name.clone());
        ctx.model.params.push(Param {
            name: p.name.clone(),
            value: f64::NAN,
            derived: None,
            dim: None,
            unit: None,
            description: p.description.clone(),
            loc: floc(&p.loc),
        });
    }
    for (i, p) in spec.params.iter().enumerate() {
        let mut v = p.value.clone();
        v.loc = floc(&v.loc);
        match &v.value {
            Value::Number(x) => ctx.model.params[i].value = *x,
            Value::Text(s) => {
                match ctx.text_value(s, &v, &[], &format!("parameter '{}'", p.name))? {
                    TextValue::Quantity(q) => {
                        let pr = &mut ctx.model.params[i];
                        pr.value = q.value;
                        pr.dim = Some(q.dim);
                        pr.unit = s
                            .trim()
                            .split_once(char::is_whitespace)
                            .map(|(_, u)| u.trim().to_string());
                    }
                    TextValue::Expr(e) => {
                        if ctx
                            .model
                            .pool
                            .depends_on(e, |w| !matches!(w, Var::Param(_)))
                        {
                            return Err(err(
                                ErrorKind::Expression,
                                &v.loc,
                                format!(
                                    "parameter '{}' may only refer to other parameters",
                                    p.name
                                ),
                            ));
                        }
                        match ctx.model.pool.as_const(e) {
                            Some(c) => ctx.model.params[i].value = c,
                            None => ctx.model.params[i].derived = Some(e),
                        }
                    }
                }
            }
            _ => {
                return Err(err(
                    ErrorKind::Type,
                    &v.loc,
                    format!("parameter '{}' must be a number or a string", p.name),
                ))
            }
        }
    }
    resolve_derived_params(&mut ctx.model)?;
    for p in &ctx.model.params {
        if !p.value.is_finite() {
            return Err(err(
                ErrorKind::NonPhysical,
                &p.loc,
                format!("parameter '{}' is not finite ({})", p.name, p.value),
            ));
        }
    }
    Ok(())
}

/// Apply `--set` overrides: the parameter must exist, and a value with a unit must have
/// the dimension of the value it replaces.
pub(super) fn apply_overrides(spec: &mut ModelSpec) -> Result<(), ModelError> {
    let overrides = std::mem::take(&mut spec.overrides);
    for (name, value) in overrides {
        let here = Loc {
            file: format!("--set {name}"),
            line: 0,
            col: 0,
        };
        let Some(p) = spec.params.iter_mut().find(|p| p.name == name) else {
            let names: Vec<&str> = spec.params.iter().map(|p| p.name.as_str()).collect();
            return Err(err(
                ErrorKind::UnknownName,
                &here,
                format!(
                    "unknown parameter '{name}' (the model's parameters are: {})",
                    names.join(", ")
                ),
            ));
        };
        let new_q = units::parse_quantity(value.trim()).ok();
        let old_q = match &p.value.value {
            Value::Text(s) => units::parse_quantity(s.trim()).ok(),
            _ => None,
        };
        if let (Some(n), Some(o)) = (new_q, old_q) {
            let n_bare = n.dim == Dimension::NONE && !value.trim().contains(char::is_whitespace);
            if n.dim != o.dim && !n_bare {
                return Err(err(
                    ErrorKind::Unit,
                    &here,
                    format!(
                        "parameter '{name}' is {}, but '{value}' is {}",
                        o.dim.describe(),
                        n.dim.describe()
                    ),
                ));
            }
        }
        p.value = Spanned {
            value: Value::Text(value.clone()),
            loc: here,
        };
    }
    Ok(())
}

/// Whether `name` is a signal block of `spec`.
fn is_block(spec: &ModelSpec, name: &str) -> bool {
    spec.blocks.iter().any(|b| b.name == name)
}

/// Letters, digits and `_`, not starting with a digit; names made by components are
/// such names joined by dots (`valve.K_V`).
pub(super) fn valid_name(s: &str, dotted: bool) -> bool {
    let part = |p: &str| {
        let mut c = p.chars();
        matches!(c.next(), Some(ch) if ch.is_alphabetic() || ch == '_')
            && p.chars().all(|ch| ch.is_alphanumeric() || ch == '_')
    };
    if dotted {
        s.split('.').all(part)
    } else {
        part(s)
    }
}

/// Substitute derived parameters in dependency order; report cycles.
fn resolve_derived_params(model: &mut Model) -> Result<(), ModelError> {
    let n = model.params.len();
    let mut state = vec![0u8; n]; // 0 new, 1 visiting, 2 done
    fn visit(
        model: &mut Model,
        i: usize,
        state: &mut Vec<u8>,
        path: &mut Vec<usize>,
    ) -> Result<(), ModelError> {
        if state[i] == 2 {
            return Ok(());
        }
        if state[i] == 1 {
            let names: Vec<String> = path
                .iter()
                .skip_while(|&&k| k != i)
                .map(|&k| model.params[k].name.clone())
                .chain(std::iter::once(model.params[i].name.clone()))
                .collect();
            return Err(ModelError::new(
                ErrorKind::Cycle,
                model.params[i].loc.clone(),
                format!(
                    "parameters refer to each other in a cycle: {}",
                    names.join(" -> ")
                ),
            ));
        }
        state[i] = 1;
        path.push(i);
        if let Some(e) = model.params[i].derived {
            for v in model.pool.vars_of(&[e]) {
                if let Var::Param(j) = v {
                    visit(model, j as usize, state, path)?;
                }
            }
            let params = &model.params;
            let val = model.pool.eval(e, &|v| match v {
                Var::Param(j) => params[j as usize].value,
                _ => f64::NAN,
            });
            model.params[i].value = val;
        }
        path.pop();
        state[i] = 2;
        Ok(())
    }
    let mut path = Vec::new();
    for i in 0..n {
        visit(model, i, &mut state, &mut path)?;
    }
    Ok(())
}
