//! Multiport storage fields (C-field, I-field) in the compiler: one causal node per port,
//! every port in integral causality, and the port laws derived from the stored energy.
//!
//! A C-field with energy H(q1..qn) has, on port i, e_i = dH/dq_i and dq_i/dt = f_i (flow
//! into the field); an I-field with H(p1..pn) has f_i = dH/dp_i and dp_i/dt = e_i. The
//! derivatives are symbolic ([`crate::expr::Pool::diff`]), so the right-hand side and its
//! exact Jacobian (the Hessian of H times the junction structure) follow as for any law.

use super::{decl_loc, CompileError, StateDef};
use crate::causality::{CausalNode, CausalityResult, RPreference, StorageCausality};
use crate::expr::{Pool, Var, E};
use crate::graph::{FieldLaw, Model};

/// The causal node of each (element, port): port 0 of every element is the element's
/// own node; port k > 0 of a field of n ports is an extra one-port storage node.
pub(super) struct PortNodes {
    /// `first[el]`: the node of port 1 of field `el` (ports 1.. are consecutive).
    first: Vec<usize>,
}

impl PortNodes {
    /// The node of port `port` of element `el`.
    pub(super) fn node(&self, el: usize, port: usize) -> usize {
        if port == 0 || self.first[el] == usize::MAX {
            el
        } else {
            self.first[el] + port - 1
        }
    }
}

/// Add the nodes of ports 2..n of every field to `nodes` (named `X.p2`, ...; port 1 is
/// the element's node, named `X.p1`), of the field's storage kind.
pub(super) fn port_nodes(model: &Model, nodes: &mut Vec<CausalNode>) -> PortNodes {
    let mut first = vec![usize::MAX; model.elements.len()];
    for (el, e) in model.elements.iter().enumerate() {
        let Some(f) = e.kind.field() else { continue };
        first[el] = nodes.len();
        let kind = nodes[el].kind;
        for k in 1..f.stored.len() {
            nodes.push(CausalNode {
                name: format!("{}.p{}", e.name, k + 1),
                kind,
                r_preference: RPreference::None,
            });
        }
    }
    PortNodes { first }
}

/// Check that every port of every field is in integral causality, then fold the port
/// nodes back into their elements: the result's per-node tables have one entry per
/// element again.
pub(super) fn fold_port_nodes(
    model: &Model,
    ports: &PortNodes,
    caus: &mut CausalityResult,
) -> Result<(), CompileError> {
    let n_el = model.elements.len();
    for (el, e) in model.elements.iter().enumerate() {
        let Some(f) = e.kind.field() else { continue };
        let c_field = matches!(e.kind, crate::graph::ElementKind::CField(_));
        for k in 0..f.stored.len() {
            let node = ports.node(el, k);
            if caus.storage.get(node).copied().flatten() == Some(StorageCausality::Derivative) {
                let (gets, needs) = if c_field {
                    ("its effort", "its flow")
                } else {
                    ("its flow", "its effort")
                };
                return Err(CompileError::DerivativeNonlinear {
                    element: e.name.clone(),
                    hint: format!(
                        "port p{} of the storage field receives {gets} from the graph (a source or another storage sets it), but every port of a field must be in integral causality (receive {needs}); put a resistance or a compliance between that port and what sets it",
                        k + 1
                    ),
                    loc: decl_loc(model, &[&e.name]),
                });
            }
        }
    }
    caus.storage.truncate(n_el);
    caus.resistor.truncate(n_el);
    Ok(())
}

/// The laws of field `el`: for port k with bond b, the state `X.q<k>` (`X.p<k>`) with
/// derivative the port's flow (effort) into the field, and the port's output
/// dH/dq_k (dH/dp_k), with the state's nominal magnitude from that output.
#[allow(clippy::too_many_arguments)]
pub(super) fn field_laws(
    model: &Model,
    pool: &mut Pool,
    el: usize,
    f: &FieldLaw,
    is_c: bool,
    bl: &[(usize, usize)],
    defs: &mut [Option<E>],
    states: &mut Vec<StateDef>,
) -> Result<(), CompileError> {
    let e = &model.elements[el];
    let mut by_port = vec![usize::MAX; f.stored.len()];
    for &(b, p) in bl {
        if let Some(slot) = by_port.get_mut(p) {
            *slot = b;
        }
    }
    if let Some(p) = by_port.iter().position(|&b| b == usize::MAX) {
        return Err(CompileError::Internal(format!(
            "field {} has no bond on port p{}",
            e.name,
            p + 1
        )));
    }
    for (k, &b) in by_port.iter().enumerate() {
        let bond = &model.bonds[b];
        let stored = f.stored[k];
        let s = model.sign_into(b, el);
        let sign = pool.c(s);
        let e_b = pool.var(Var::Unknown(bond.e));
        let f_b = pool.var(Var::Unknown(bond.f));
        let f_local = pool.mul(sign, f_b);
        let out = pool.diff(f.energy, Var::Unknown(stored));
        let idx = states.len() as u32;
        let xv = pool.var(Var::State(idx));
        defs[stored as usize] = Some(xv);
        let name = model.symbols[stored as usize].name.clone();
        pool.set_name(Var::State(idx), name.clone());
        let deriv = if is_c {
            defs[bond.e as usize] = Some(out);
            f_local
        } else {
            defs[bond.f as usize] = Some(pool.mul(sign, out));
            e_b
        };
        let co = e.domains.get(k).copied().flatten().map_or(1.0, |d| {
            let (en, fl) = model.sim.nominal.of(d);
            if is_c {
                en
            } else {
                fl
            }
        });
        states.push(StateDef {
            name,
            initial: f.initial[k],
            deriv,
            nominal_of: Some((out, co)),
        });
    }
    Ok(())
}
