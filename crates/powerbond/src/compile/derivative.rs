//! Storage elements in derivative causality: the stored quantity follows from what the
//! element receives, and its output from the rate of that input.
//!
//! A C in derivative causality receives its effort e = g(x, t) from the rest of the
//! graph. With a law e = phi(q) its stored quantity solves phi(q) = g (symbolically when
//! phi is linear in q, by Newton at run time otherwise, as a one-unknown algebraic loop),
//! and its flow is f = dq/dt = (dg/dt) / phi'(q): the element is one row
//! `f phi'(q) - dg/dt = 0` of the linear system the compiler eliminates
//! ([`super::resolve::Resolver::finish`]), with the incremental capacitance 1 / phi'(q)
//! in the place of the constant C of a linear law. An I with f = phi(p) is the same with
//! effort and flow exchanged; a co-energy law (state e, de/dt = f / C(e)) has q-rate
//! f = C(g) dg/dt. The Jacobian stays exact: the loop's chain rule
//! ([`super::newton::LoopSolver::add_chain_rule`]) carries dq/dx.
//!
//! What is refused, with the reason: a linear law with a modulated parameter (its
//! rate d(C e)/dt has a term e dC/dt that is not modelled here), and a law that depends
//! on anything besides the element's own stored quantity (effort, co-energy state) and
//! parameters.

use super::{decl_loc, implicit_def, CompileError, DerivUnknown, InitialMismatch};
use crate::expr::{Pool, Var, E};
use crate::graph::{ElementKind, Model, StorageLaw, SymId};

/// A storage element that ends in derivative causality.
pub(super) struct Eliminated<'a> {
    /// Element index.
    pub el: usize,
    /// Its law.
    pub law: &'a StorageLaw,
    /// Its stored-quantity symbol (q, p, or the co-energy e, f).
    pub stored: SymId,
    /// The symbol it outputs (C: bond flow; I: bond effort).
    pub unknown: SymId,
    /// What it receives (C: effort; I: flow into it), in symbols.
    pub input: E,
    /// `unknown = out_sign * param * d(input)/dt`.
    pub out_sign: f64,
}

/// Define the element's stored quantity (in `defs`) and return its row of the
/// elimination.
pub(super) fn storage(
    model: &Model,
    pool: &mut Pool,
    defs: &mut [Option<E>],
    x: Eliminated<'_>,
) -> Result<DerivUnknown, CompileError> {
    let e = &model.elements[x.el];
    let is_c = matches!(e.kind, ElementKind::C(_));
    let refuse = |hint: String| CompileError::DerivativeNonlinear {
        element: e.name.clone(),
        hint,
        loc: decl_loc(model, &[&e.name]),
    };
    let (q, eff, flo) = if is_c {
        ("q", "effort", "flow")
    } else {
        ("p", "flow", "effort")
    };
    let stored = x.stored;
    // Besides parameters, a law here may depend on the element's own stored quantity only.
    let foreign = |pool: &Pool, l: E| {
        pool.depends_on(l, |v| {
            !matches!(v, Var::Param(_)) && v != Var::Unknown(stored)
        })
    };
    let own = |pool: &Pool, l: E| pool.depends_on(l, |v| v == Var::Unknown(stored));
    let param = match x.law {
        StorageLaw::Linear(p) => {
            if pool.depends_on(*p, |v| !matches!(v, Var::Param(_))) {
                return Err(refuse(format!(
                    "its parameter is modulated (depends on signals, states or time), so its {flo} would be d({} {eff})/dt with a term in the parameter's rate, which is not eliminated; give it integral causality (a compliance or resistance between it and what sets its {eff})",
                    if is_c { "C" } else { "I" }
                )));
            }
            // q = C e
            let qv = pool.mul(*p, x.input);
            defs[stored as usize] = Some(qv);
            *p
        }
        StorageLaw::Nonlinear(l) => {
            if foreign(pool, *l) {
                return Err(refuse(format!(
                    "its law depends on more than its own {q} and parameters (on time, signals or other quantities), and only a law {eff} = law({q}) can be inverted for {q}; give it integral causality"
                )));
            }
            if !own(pool, *l) {
                return Err(refuse(format!(
                    "its law does not depend on {q}, so {q} cannot be found from the {eff} it receives"
                )));
            }
            // law(q) = input: q is the unknown of a one-symbol loop (solved symbolically
            // when linear in q, else by Newton at run time)
            let qv = pool.var(Var::Unknown(stored));
            let res = pool.sub(x.input, *l);
            implicit_def(defs, stored, qv, res, pool);
            // the incremental capacitance (inertance) dq/de = 1 / law'(q)
            let dl = pool.diff(*l, Var::Unknown(stored));
            let one = pool.c(1.0);
            pool.div(one, dl)
        }
        StorageLaw::CoenergyState(cap) => {
            if foreign(pool, *cap) {
                return Err(refuse(format!(
                    "its {} depends on more than its own state and parameters (on time, signals or other quantities), so its rate is not cap * d{eff}/dt; give it integral causality",
                    if is_c { "capacitance" } else { "inertance" }
                )));
            }
            // the state is the effort (flow) it receives; dq/dt = cap(e) de/dt
            defs[stored as usize] = Some(x.input);
            *cap
        }
    };
    Ok(DerivUnknown {
        sym: x.unknown,
        input: x.input,
        param,
        out_sign: x.out_sign,
        element: x.el,
    })
}

/// The initial value given to an element with a nonlinear law in derivative causality,
/// against the initial states: its q is found at run time, so the effort (flow) its
/// given q0 (p0) implies through the law is compared with the one it receives
/// initially. `None` when the element has no such law; `Some(vec![])` when they agree
/// (to 1e-9 relative). `sym` holds the resolved symbols, `at` the initial values.
pub(super) fn nonlinear_initial(
    model: &Model,
    pool: &Pool,
    d: &DerivUnknown,
    given: f64,
    sym: &[E],
    at: &dyn Fn(Var) -> f64,
) -> Option<Vec<InitialMismatch>> {
    let e = &model.elements[d.element];
    let (ElementKind::C(StorageLaw::Nonlinear(l)) | ElementKind::I(StorageLaw::Nonlinear(l))) =
        &e.kind
    else {
        return None;
    };
    let stored = e.stored?;
    let value = |k: u32| sym.get(k as usize).map_or(f64::NAN, |&x| pool.eval(x, at));
    let from_law = pool.eval(*l, &|v| match v {
        Var::Unknown(k) if k == stored => given,
        Var::Unknown(k) => value(k),
        other => at(other),
    });
    let received = pool.eval(d.input, &|v| match v {
        Var::Unknown(k) => value(k),
        other => at(other),
    });
    if !(from_law.is_finite() && received.is_finite()) {
        return Some(Vec::new());
    }
    if (from_law - received).abs() <= 1e-9 * from_law.abs().max(received.abs()) {
        return Some(Vec::new());
    }
    let mut partners: Vec<String> = Vec::new();
    for v in pool.vars_of(&[d.input]) {
        if let Var::Unknown(k) = v {
            if let Some(&x) = sym.get(k as usize) {
                for i in pool.state_deps(x) {
                    partners.push(pool.var_name(Var::State(i)));
                }
            }
        }
    }
    partners.sort();
    partners.dedup();
    let (q, out) = if matches!(e.kind, ElementKind::C(_)) {
        ("q0", "e")
    } else {
        ("p0", "f")
    };
    Some(vec![InitialMismatch {
        element: e.name.clone(),
        quantity: format!("{}.{out} (by its law, from its {q})", e.name),
        given: from_law,
        used: received,
        partners: if partners.is_empty() {
            "the sources".into()
        } else {
            partners.join(", ")
        },
    }])
}
