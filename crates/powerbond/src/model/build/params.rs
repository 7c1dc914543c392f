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
    let weights: Vec<usize> = spec
        .params
        .iter()
        .map(|p| match &p.value.value {
            Value::Text(s) => 1 + nesting(s),
            _ => 1,
        })
        .collect();
    resolve_derived_params(&mut ctx.model, &weights)?;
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

/// Most levels of parameter definitions a model may stack: along the deepest chain of
/// parameters defined through each other (`p0 = "p1"`, `p1 = "2*p2"`, ...), each
/// parameter counts 1 plus the parentheses nested in its definition. The checks that
/// follow the chain (units and dimensions) recurse once per level, so the limit keeps
/// them well inside a thread's stack (2 MB for a sweep's workers); a deeper model is
/// refused at the parameter where the chain passes the limit.
pub const MAX_PARAM_DEPTH: usize = 500;

/// The deepest nesting of parentheses in `s`.
fn nesting(s: &str) -> usize {
    let (mut d, mut most) = (0usize, 0usize);
    for c in s.chars() {
        match c {
            '(' => {
                d += 1;
                most = most.max(d);
            }
            ')' => d = d.saturating_sub(1),
            _ => {}
        }
    }
    most
}

/// Substitute derived parameters in dependency order; report cycles and chains deeper
/// than [`MAX_PARAM_DEPTH`] (`weights[i]`: the levels parameter `i` itself adds). The
/// depth-first walk keeps its own stack (a chain of 30,000 parameters each defined by
/// the next must not overflow the thread's stack, issue #20).
fn resolve_derived_params(model: &mut Model, weights: &[usize]) -> Result<(), ModelError> {
    let n = model.params.len();
    let mut state = vec![0u8; n]; // 0 new, 1 visiting, 2 done
    let mut depth = vec![0usize; n];
    // (parameter, the parameters its definition uses, the next of them to visit)
    let mut stack: Vec<(usize, Vec<usize>, usize)> = Vec::new();
    let deps = |model: &Model, i: usize| -> Vec<usize> {
        match model.params[i].derived {
            Some(e) => model
                .pool
                .vars_of(&[e])
                .into_iter()
                .filter_map(|v| match v {
                    Var::Param(j) => Some(j as usize),
                    _ => None,
                })
                .collect(),
            None => Vec::new(),
        }
    };
    for root in 0..n {
        if state[root] != 0 {
            continue;
        }
        state[root] = 1;
        stack.push((root, deps(model, root), 0));
        while let Some(top) = stack.last_mut() {
            if top.2 < top.1.len() {
                let j = top.1[top.2];
                top.2 += 1;
                match state[j] {
                    2 => {}
                    1 => {
                        let names: Vec<String> = stack
                            .iter()
                            .map(|f| f.0)
                            .skip_while(|&k| k != j)
                            .map(|k| model.params[k].name.clone())
                            .chain(std::iter::once(model.params[j].name.clone()))
                            .collect();
                        return Err(ModelError::new(
                            ErrorKind::Cycle,
                            model.params[j].loc.clone(),
                            format!(
                                "parameters refer to each other in a cycle: {}",
                                names.join(" -> ")
                            ),
                        ));
                    }
                    _ => {
                        state[j] = 1;
                        let d = deps(model, j);
                        stack.push((j, d, 0));
                    }
                }
            } else {
                let i = top.0;
                let d = weights.get(i).copied().unwrap_or(1)
                    + top.1.iter().map(|&j| depth[j]).max().unwrap_or(0);
                if d > MAX_PARAM_DEPTH {
                    let mut chain: Vec<usize> = stack.iter().map(|f| f.0).collect();
                    // the parameters below `i` that make it deep
                    let mut k = i;
                    while let Some(&j) = deps(model, k).iter().max_by_key(|&&j| depth[j]) {
                        if depth[j] == 0 {
                            break;
                        }
                        chain.push(j);
                        k = j;
                    }
                    let names: Vec<&str> = chain
                        .iter()
                        .map(|&k| model.params[k].name.as_str())
                        .collect();
                    let shown = if names.len() > 6 {
                        format!(
                            "{} -> ... -> {} ({} parameters)",
                            names[..3].join(" -> "),
                            names[names.len() - 2..].join(" -> "),
                            names.len()
                        )
                    } else {
                        names.join(" -> ")
                    };
                    return Err(ModelError::new(
                        ErrorKind::Expression,
                        model.params[i].loc.clone(),
                        format!(
                            "parameter '{}' is defined through parameters nested more than {MAX_PARAM_DEPTH} levels deep (each parameter of the chain counts 1 plus the parentheses of its definition): {shown}; define it with fewer steps",
                            model.params[i].name
                        ),
                    ));
                }
                depth[i] = d;
                stack.pop();
                if let Some(e) = model.params[i].derived {
                    let params = &model.params;
                    let val = model.pool.eval(e, &|v| match v {
                        Var::Param(j) => params[j as usize].value,
                        _ => f64::NAN,
                    });
                    model.params[i].value = val;
                }
                state[i] = 2;
            }
        }
    }
    Ok(())
}
