//! Bonds: their ends and ports (explicit `X.p1` first, then a two-port's free port by
//! direction), every port connected, the physical domains spread along bonds
//! (union-find over ports; a junction is one node), and each bond's effort and flow
//! symbols, named after the element they enter (`C1.e`, `TF1.f2`) or the bond (`b3.e`).

use super::ctx::{err, Ctx, Ref};
use super::elements::Kind;
use crate::graph::{Bond, Domain, Loc, SymbolKind};
use crate::spec::{ErrorKind, ModelError, ModelSpec};
use std::collections::HashMap;

/// Connect the elements: bonds, ports, domains and the bond symbols; `kinds` is each
/// element's kind.
#[allow(clippy::needless_range_loop)] // element index shared by several tables
pub(super) fn connect(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    kinds: &[Kind],
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<(), ModelError> {
    // ---- bonds
    let el_index: HashMap<&str, usize> = spec
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.name.as_str(), i))
        .collect();
    let mut port_use: Vec<Vec<Option<usize>>> = kinds
        .iter()
        .enumerate()
        .map(|(el, k)| match k {
            Kind::TF | Kind::GY => vec![None, None],
            Kind::CField | Kind::IField => vec![None; ctx.model.elements[el].domains.len()],
            Kind::Zero | Kind::One => vec![],
            _ => vec![None],
        })
        .collect();
    let mut raw_bonds = Vec::new();
    for (bi, b) in spec.bonds.iter().enumerate() {
        let end = |text: &str, loc: &Loc| -> Result<(usize, Option<usize>), ModelError> {
            let text = text.trim();
            let (name, port) = if el_index.contains_key(text) {
                (text, None)
            } else {
                match text.rsplit_once('.') {
                    Some((n, p)) => (n.trim(), Some(p.trim())),
                    None => (text, None),
                }
            };
            let Some(&el) = el_index.get(name) else {
                let hint = if spec.blocks.iter().any(|x| x.name == name) {
                    " (it is a signal block; signals connect through expressions, not bonds)"
                } else {
                    ""
                };
                return Err(err(
                    ErrorKind::UnknownName,
                    &floc(loc),
                    format!(
                        "bond '{} -> {}': unknown element '{name}'{hint}",
                        b.from, b.to
                    ),
                ));
            };
            let port = match (kinds[el], port) {
                (Kind::CField | Kind::IField, None) => {
                    let n = port_use[el].len();
                    if n > 1 {
                        return Err(err(
                            ErrorKind::Port,
                            &floc(loc),
                            format!(
                                "bond '{} -> {}': name the port of field '{name}' ('{name}.p1' to '{name}.p{n}')",
                                b.from, b.to
                            ),
                        ));
                    }
                    Some(0)
                }
                (_, None) => None,
                (Kind::TF | Kind::GY, Some("p1" | "1")) => Some(0),
                (Kind::TF | Kind::GY, Some("p2" | "2")) => Some(1),
                (Kind::Zero | Kind::One, Some(p)) => {
                    return Err(err(
                        ErrorKind::Port,
                        &floc(loc),
                        format!(
                            "junction '{name}' has no named ports (found '.{p}'); bond to '{name}' itself"
                        ),
                    ))
                }
                (Kind::CField | Kind::IField, Some(p)) => {
                    let n = port_use[el].len();
                    match field_port(p) {
                        Some(k) if k < n => Some(k),
                        _ => {
                            return Err(err(
                                ErrorKind::Port,
                                &floc(loc),
                                format!(
                                    "field '{name}' has no port '{p}' (its ports are p1 to p{n})"
                                ),
                            ))
                        }
                    }
                }
                (Kind::TF | Kind::GY, Some(p)) => {
                    return Err(err(
                        ErrorKind::Port,
                        &floc(loc),
                        format!("'{name}' has no port '{p}' (its ports are p1 and p2)"),
                    ))
                }
                (_, Some("p")) => Some(0),
                (_, Some(p)) => {
                    return Err(err(
                        ErrorKind::Port,
                        &floc(loc),
                        format!("'{name}' has no port '{p}' (its only port is p)"),
                    ))
                }
            };
            Ok((el, port))
        };
        let (from, fp) = end(&b.from, &b.from_loc)?;
        let (to, tp) = end(&b.to, &b.to_loc)?;
        if from == to {
            return Err(err(
                ErrorKind::Connection,
                &floc(&b.from_loc),
                format!(
                    "bond '{} -> {}' joins element '{}' to itself",
                    b.from, b.to, spec.elements[from].name
                ),
            ));
        }
        raw_bonds.push((bi, from, fp, to, tp));
    }
    // Port assignment: explicit ports first, then TF/GY: into the element -> p1, out -> p2.
    let mut ports = vec![(0usize, 0usize); raw_bonds.len()];
    for pass in 0..2 {
        for (k, &(bi, from, fp, to, tp)) in raw_bonds.iter().enumerate() {
            for (el, p, is_to) in [(from, fp, false), (to, tp, true)] {
                let slots = &mut port_use[el];
                if slots.is_empty() {
                    continue; // junction
                }
                let chosen = match p {
                    Some(p) if pass == 0 => p,
                    Some(_) => continue,
                    None if pass == 0 => continue,
                    None => {
                        if slots.len() == 2 {
                            let pref = if is_to { 0 } else { 1 };
                            if slots[pref].is_none() {
                                pref
                            } else {
                                1 - pref
                            }
                        } else {
                            0
                        }
                    }
                };
                if let Some(prev) = slots[chosen] {
                    let b = &spec.bonds[bi];
                    let pb = &spec.bonds[raw_bonds[prev].0];
                    let pname = if slots.len() >= 2 {
                        format!("port p{} of", chosen + 1)
                    } else {
                        "the port of".to_string()
                    };
                    return Err(err(
                        ErrorKind::Port,
                        &floc(if is_to { &b.to_loc } else { &b.from_loc }),
                        format!(
                            "{pname} '{}' is already bonded ('{} -> {}'); a {} element takes {}",
                            spec.elements[el].name,
                            pb.from,
                            pb.to,
                            spec.elements[el].type_name,
                            if slots.len() >= 2 {
                                "one bond per port"
                            } else {
                                "exactly one bond"
                            }
                        ),
                    ));
                }
                slots[chosen] = Some(k);
                if is_to {
                    ports[k].1 = chosen;
                } else {
                    ports[k].0 = chosen;
                }
            }
        }
    }
    let mut bonded = vec![false; port_use.len()];
    for b in &raw_bonds {
        (bonded[b.1], bonded[b.3]) = (true, true);
    }
    for (el, slots) in port_use.iter().enumerate() {
        let it = &spec.elements[el];
        if let Some(p) = slots.iter().position(|s| s.is_none()) {
            let pname = if slots.len() >= 2 {
                format!("port p{}", p + 1)
            } else {
                "its port".into()
            };
            return Err(err(
                ErrorKind::Connection,
                &floc(&it.loc),
                format!(
                    "element '{}' is not connected: {pname} has no bond",
                    it.name
                ),
            ));
        }
        if slots.is_empty() && !bonded[el] {
            return Err(err(
                ErrorKind::Connection,
                &floc(&it.loc),
                format!("junction '{}' has no bond", it.name),
            ));
        }
    }

    // ---- domains: union-find over port nodes (junction: one node for all its bonds)
    let mut node_of = Vec::new(); // (element, port) -> node
    let mut base = 0;
    for ports in port_use.iter() {
        node_of.push(base);
        base += ports.len().max(1);
    }
    let mut dsu = Dsu {
        parent: (0..base).collect(),
    };
    for (k, &(_, from, _, to, _)) in raw_bonds.iter().enumerate() {
        let a = node_of[from]
            + if port_use[from].len() >= 2 {
                ports[k].0
            } else {
                0
            };
        let b = node_of[to]
            + if port_use[to].len() >= 2 {
                ports[k].1
            } else {
                0
            };
        dsu.union(a, b);
    }
    let mut declared: HashMap<usize, (Domain, usize, usize)> = HashMap::new();
    for (el, e) in ctx.model.elements.iter().enumerate() {
        for (p, d) in e.domains.iter().enumerate() {
            if let Some(d) = d {
                let root = dsu.find(node_of[el] + p);
                match declared.get(&root) {
                    Some(&(d0, el0, p0)) if d0 != *d => {
                        let pn = |el: usize, p: usize| {
                            let e = &ctx.model.elements[el];
                            if e.domains.len() >= 2 {
                                format!("{}.p{}", e.name, p + 1)
                            } else {
                                e.name.clone()
                            }
                        };
                        return Err(err(
                            ErrorKind::Domain,
                            &e.loc,
                            format!(
                                "domain mismatch: port {} is {} but port {} is {}; they are bonded without a TF or GY between them",
                                pn(el0, p0),
                                d0,
                                pn(el, p),
                                d
                            ),
                        ));
                    }
                    Some(_) => {}
                    None => {
                        declared.insert(root, (*d, el, p));
                    }
                }
            }
        }
    }
    // Every port gets its set's domain.
    for el in 0..ctx.model.elements.len() {
        let n = ctx.model.elements[el].domains.len();
        for p in 0..n {
            let root = dsu.find(node_of[el] + p);
            if let Some(&(d, _, _)) = declared.get(&root) {
                ctx.model.elements[el].domains[p] = Some(d);
            }
        }
    }

    // ---- bonds and their symbols
    for (k, &(bi, from, _, to, _)) in raw_bonds.iter().enumerate() {
        let b = &spec.bonds[bi];
        let name = b.name.clone().unwrap_or_else(|| format!("b{}", k + 1));
        let label = |el: usize, port: usize, into: bool| -> Option<String> {
            match kinds[el] {
                Kind::Zero | Kind::One => None,
                Kind::TF | Kind::GY | Kind::CField | Kind::IField => {
                    Some(format!("{}.{{}}{}", spec.elements[el].name, port + 1))
                }
                _ if into || matches!(kinds[el], Kind::Se | Kind::Sf) => {
                    Some(format!("{}.{{}}", spec.elements[el].name))
                }
                _ => None,
            }
        };
        let pattern = label(to, ports[k].1, true)
            .or_else(|| label(from, ports[k].0, false))
            .unwrap_or_else(|| format!("{name}.{{}}"));
        let e = ctx
            .model
            .add_symbol(pattern.replace("{}", "e"), SymbolKind::Effort(k));
        let f = ctx
            .model
            .add_symbol(pattern.replace("{}", "f"), SymbolKind::Flow(k));
        ctx.model.bonds.push(Bond {
            name,
            from,
            from_port: ports[k].0,
            to,
            to_port: ports[k].1,
            e,
            f,
            loc: floc(&b.from_loc),
        });
    }
    Ok(())
}

/// The port index of a field's port name: `p1` or `1` is 0.
fn field_port(p: &str) -> Option<usize> {
    let digits = p.strip_prefix('p').unwrap_or(p);
    match digits.parse::<usize>() {
        Ok(k) if k >= 1 && !digits.starts_with('+') => Some(k - 1),
        _ => None,
    }
}

/// Union-find over port nodes, for domains.
struct Dsu {
    parent: Vec<usize>,
}

impl Dsu {
    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.parent[a] = b;
        }
    }
}

/// The bond quantities `b.e`, `b.f` as names (named bonds, and `b1, b2, ...` for unnamed
/// ones). An element's own quantity of the same name wins; a bond named in the file may not
/// take an element quantity's name.
pub(super) fn name_quantities(ctx: &mut Ctx, spec: &ModelSpec) -> Result<(), ModelError> {
    for k in 0..ctx.model.bonds.len() {
        let bond = &ctx.model.bonds[k];
        let named = spec
            .bonds
            .get(k)
            .is_some_and(|b| b.name.as_deref() == Some(&bond.name));
        for (q, sym) in [("e", bond.e), ("f", bond.f)] {
            let key = format!("{}.{q}", bond.name);
            if ctx.names.contains_key(&key) {
                if named {
                    return Err(err(
                        ErrorKind::Duplicate,
                        &bond.loc,
                        format!("bond '{}' has the name of an element", bond.name),
                    ));
                }
                continue;
            }
            ctx.names.insert(key, Ref::Sym(sym));
        }
    }
    Ok(())
}
