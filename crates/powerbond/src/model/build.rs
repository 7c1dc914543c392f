//! Validation: [`ModelSpec`] → [`Model`].

use super::error::{ErrorKind, ModelError};
use super::spec::{Field, ItemSpec, ModelSpec, Spanned, Value};
use crate::expr::parse::parse as parse_expr;
use crate::expr::{Func1, LookupTable, Pool, Var, E};
use crate::graph::{
    BlockState, Bond, Domain, Element, ElementKind, Loc, Model, Output, Param, RLaw, SignalEq,
    StorageLaw, SymId, SymbolKind,
};
use crate::units::{self, Dimension};
use std::collections::HashMap;

/// Effort, flow, displacement and momentum dimensions of a domain.
fn domain_dims(d: Domain) -> Option<[Dimension; 4]> {
    d.dimensions()
}

const EFFORT: usize = 0;
const FLOW: usize = 1;
const DISP: usize = 2;
const MOM: usize = 3;

/// The element types the reader accepts, for messages.
pub const ELEMENT_TYPES: &str = "Se, Sf, C, I, R, TF, GY, 0, 1, MSe, MSf, MC, MI, MR, MTF, MGY";

/// The signal block types the reader accepts, for messages.
pub const BLOCK_TYPES: &str = "constant, gain, sum, product, integrator, first_order, second_order, transfer_function, limiter, step, ramp, sine, chirp, table, expression";

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Se,
    Sf,
    C,
    I,
    R,
    TF,
    GY,
    Zero,
    One,
}

fn kind_of(t: &str) -> Option<Kind> {
    Some(match t {
        "Se" | "MSe" => Kind::Se,
        "Sf" | "MSf" => Kind::Sf,
        "C" | "MC" => Kind::C,
        "I" | "MI" => Kind::I,
        "R" | "MR" => Kind::R,
        "TF" | "MTF" => Kind::TF,
        "GY" | "MGY" => Kind::GY,
        "0" | "zero" | "0-junction" => Kind::Zero,
        "1" | "one" | "1-junction" => Kind::One,
        _ => return None,
    })
}

fn allowed_keys(k: Kind) -> &'static [&'static str] {
    match k {
        Kind::Se => &["effort", "domain", "description"],
        Kind::Sf => &["flow", "domain", "description"],
        Kind::C => &[
            "C",
            "effort",
            "capacitance",
            "q0",
            "e0",
            "domain",
            "description",
        ],
        Kind::I => &[
            "I",
            "flow",
            "inertance",
            "p0",
            "f0",
            "domain",
            "description",
        ],
        Kind::R => &["R", "effort", "flow", "domain", "description"],
        Kind::TF | Kind::GY => &["ratio", "domain1", "domain2", "description"],
        Kind::Zero | Kind::One => &["domain", "description"],
    }
}

/// How an expression name resolves.
#[derive(Clone, Copy, Debug)]
enum Ref {
    Sym(SymId),
    NegSym(SymId),
    Param(u32),
}

struct Ctx {
    model: Model,
    names: HashMap<String, Ref>,
    file: String,
}

fn err(kind: ErrorKind, loc: &Loc, msg: impl Into<String>) -> ModelError {
    ModelError::new(kind, loc.clone(), msg)
}

impl Ctx {
    /// Parse a value as an expression with extra local names.
    fn expr(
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
    fn text_value(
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
    fn param_value(&self, e: E) -> Option<f64> {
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
    fn check_positive(
        &self,
        e: E,
        loc: &Loc,
        what: &str,
        allow_zero: bool,
    ) -> Result<(), ModelError> {
        if let Some(v) = self.param_value(e) {
            let bad = !v.is_finite() || v < 0.0 || (!allow_zero && v == 0.0);
            if bad {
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
enum TextValue {
    Expr(E),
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

fn text_of(v: &Spanned, what: &str) -> Result<String, ModelError> {
    match &v.value {
        Value::Text(s) => Ok(s.clone()),
        _ => Err(err(
            ErrorKind::Type,
            &v.loc,
            format!("{what} must be a string"),
        )),
    }
}

fn field<'a>(item: &'a ItemSpec, key: &str) -> Option<&'a Field> {
    item.field(key)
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

/// Validate a model as written.
#[allow(clippy::needless_range_loop)] // element index shared by several tables
pub fn build(spec: &ModelSpec) -> Result<Model, ModelError> {
    let mut spec = spec.clone();
    crate::components::expand_all(&mut spec)?;
    apply_overrides(&mut spec)?;
    let file = spec.file.clone();
    let floc = |l: &Loc| -> Loc {
        let mut l = l.clone();
        if l.file.is_empty() {
            l.file = file.clone();
        }
        l
    };
    let mut ctx = Ctx {
        model: Model {
            name: spec.name.clone(),
            description: spec.description.clone(),
            sim: spec.sim.clone(),
            ..Default::default()
        },
        names: HashMap::new(),
        file: file.clone(),
    };
    if spec.name.is_empty() {
        ctx.model.name = std::path::Path::new(&file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "model".into());
    }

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

    // ---- parameters: names first (so they may refer to each other), then values
    for (i, p) in spec.params.iter().enumerate() {
        if !valid_name(&p.name, p.component.is_some()) {
            return Err(err(
                ErrorKind::Syntax,
                &floc(&p.loc),
                format!("'{}' is not a valid parameter name", p.name),
            ));
        }
        if ctx.names.contains_key(&p.name) || seen.contains_key(&p.name) && is_block(&spec, &p.name)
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

    // ---- elements
    let mut kinds = Vec::new();
    for it in &spec.elements {
        let k = kind_of(&it.type_name).ok_or_else(|| {
            err(
                ErrorKind::UnknownType,
                &floc(&it.type_loc),
                format!(
                    "unknown element type '{}' for '{}' (known types: {ELEMENT_TYPES})",
                    it.type_name, it.name
                ),
            )
        })?;
        for f in &it.fields {
            if !allowed_keys(k).contains(&f.key.as_str()) {
                return Err(err(
                    ErrorKind::UnknownKey,
                    &floc(&f.key_loc),
                    format!(
                        "element '{}' ({}) has no field '{}' (expected one of: {})",
                        it.name,
                        it.type_name,
                        f.key,
                        allowed_keys(k).join(", ")
                    ),
                ));
            }
        }
        kinds.push(k);
        let n_ports = if matches!(k, Kind::TF | Kind::GY) {
            2
        } else {
            1
        };
        let mut domains = vec![None; n_ports];
        let keys: &[&str] = if n_ports == 2 {
            &["domain1", "domain2"]
        } else {
            &["domain"]
        };
        for (pi, key) in keys.iter().enumerate() {
            if let Some(f) = field(it, key) {
                let s = text_of(&f.value, &format!("'{}' of element '{}'", key, it.name))?;
                domains[pi] = Some(Domain::parse(&s).ok_or_else(|| {
                    err(
                        ErrorKind::UnknownName,
                        &floc(&f.value.loc),
                        format!("unknown domain '{s}' (known: {})", Domain::NAMES.join(", ")),
                    )
                })?);
            }
        }
        ctx.model.elements.push(Element {
            name: it.name.clone(),
            kind: ElementKind::Zero, // set below, once bonds and symbols exist
            domains,
            stored: None,
            initial: None,
            loc: floc(&it.loc),
            component: it.component.clone(),
        });
    }

    // ---- bonds
    let el_index: HashMap<&str, usize> = spec
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.name.as_str(), i))
        .collect();
    let mut port_use: Vec<Vec<Option<usize>>> = kinds
        .iter()
        .map(|k| match k {
            Kind::TF | Kind::GY => vec![None, None],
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
                    let pname = if slots.len() == 2 {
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
                            if slots.len() == 2 {
                                "one bond per port (p1, p2)"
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
    for (el, slots) in port_use.iter().enumerate() {
        let it = &spec.elements[el];
        if let Some(p) = slots.iter().position(|s| s.is_none()) {
            let pname = if slots.len() == 2 {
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
        if slots.is_empty() && !raw_bonds.iter().any(|b| b.1 == el || b.3 == el) {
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
            + if port_use[from].len() == 2 {
                ports[k].0
            } else {
                0
            };
        let b = node_of[to]
            + if port_use[to].len() == 2 {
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
                            if e.domains.len() == 2 {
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
                Kind::TF | Kind::GY => Some(format!("{}.", spec.elements[el].name))
                    .map(|s| format!("{s}{{}}{}", port + 1)),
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

    // ---- element quantity names: X.e, X.f, (X.q | X.p), X.e1 ...
    let bond_lists = ctx.model.bond_lists();
    for el in 0..ctx.model.elements.len() {
        let name = ctx.model.elements[el].name.clone();
        let bl = bond_lists[el].clone();
        match kinds[el] {
            Kind::Zero | Kind::One => {
                if let Some(&(b, _)) = bl.first() {
                    let bond = &ctx.model.bonds[b];
                    let (e, f) = (bond.e, bond.f);
                    if kinds[el] == Kind::Zero {
                        ctx.names.insert(format!("{name}.e"), Ref::Sym(e));
                    } else {
                        ctx.names.insert(format!("{name}.f"), Ref::Sym(f));
                    }
                }
            }
            Kind::TF | Kind::GY => {
                for &(b, p) in &bl {
                    let bond = &ctx.model.bonds[b];
                    let (e, f) = (bond.e, bond.f);
                    // p1: flow into the element; p2: flow out of it.
                    let along = if p == 0 {
                        bond.to == el
                    } else {
                        bond.from == el
                    };
                    ctx.names.insert(format!("{name}.e{}", p + 1), Ref::Sym(e));
                    ctx.names.insert(
                        format!("{name}.f{}", p + 1),
                        if along { Ref::Sym(f) } else { Ref::NegSym(f) },
                    );
                }
            }
            _ => {
                let (b, _) = bl[0];
                let bond = &ctx.model.bonds[b];
                let (e, f) = (bond.e, bond.f);
                // Sources: flow out of the source positive; others: flow into the element.
                let positive = match kinds[el] {
                    Kind::Se | Kind::Sf => bond.from == el,
                    _ => bond.to == el,
                };
                ctx.names.insert(format!("{name}.e"), Ref::Sym(e));
                ctx.names.insert(
                    format!("{name}.f"),
                    if positive {
                        Ref::Sym(f)
                    } else {
                        Ref::NegSym(f)
                    },
                );
                if matches!(kinds[el], Kind::C | Kind::I) {
                    let q = if kinds[el] == Kind::C { "q" } else { "p" };
                    let it = &spec.elements[el];
                    let coenergy =
                        field(it, "capacitance").is_some() || field(it, "inertance").is_some();
                    let sname = if coenergy {
                        format!("{name}.{}", if kinds[el] == Kind::C { "e" } else { "f" })
                    } else {
                        format!("{name}.{q}")
                    };
                    let s = ctx.model.add_symbol(sname, SymbolKind::Stored(el));
                    ctx.model.elements[el].stored = Some(s);
                    if !coenergy {
                        ctx.names.insert(format!("{name}.{q}"), Ref::Sym(s));
                    }
                    ctx.names.insert(format!("{name}.state"), Ref::Sym(s));
                }
            }
        }
    }

    // ---- signal blocks: names first
    let mut block_syms = Vec::new();
    for b in &spec.blocks {
        let s = ctx
            .model
            .add_symbol(b.name.clone(), SymbolKind::Signal(block_syms.len()));
        if ctx.names.contains_key(&b.name) {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&b.loc),
                format!("the signal '{}' has the name of a parameter", b.name),
            ));
        }
        ctx.names.insert(b.name.clone(), Ref::Sym(s));
        block_syms.push(s);
    }

    // ---- element laws
    for el in 0..ctx.model.elements.len() {
        let it = spec.elements[el].clone();
        let k = kinds[el];
        let dom = ctx.model.elements[el].domains.clone();
        let dims = dom[0].and_then(domain_dims);
        let dim = |i: usize| dims.map(|d| d[i]);
        let what = |key: &str| format!("element '{}', field '{key}'", it.name);
        let loc = ctx.model.elements[el].loc.clone();
        let get = |key: &str| {
            field(&it, key).map(|f| {
                let mut v = f.value.clone();
                v.loc = floc(&v.loc);
                v
            })
        };
        let bl = bond_lists[el].clone();
        let (e_ref, f_ref) = if bl.len() == 1 && !k_is_junction(k) {
            (
                ctx.names[&format!("{}.e", it.name)],
                ctx.names[&format!("{}.f", it.name)],
            )
        } else {
            (Ref::Param(0), Ref::Param(0))
        };
        let need = |key: &str| -> Result<Spanned, ModelError> {
            get(key).ok_or_else(|| {
                err(
                    ErrorKind::Missing,
                    &loc,
                    format!("element '{}' ({}) needs '{key}'", it.name, it.type_name),
                )
            })
        };
        let one_of = |keys: &[&str]| -> Result<(String, Spanned), ModelError> {
            let present: Vec<&str> = keys.iter().copied().filter(|k| get(k).is_some()).collect();
            match present.as_slice() {
                [one] => Ok((
                    one.to_string(),
                    get(one).unwrap_or_else(|| Spanned::from(0.0)),
                )),
                [] => Err(err(
                    ErrorKind::Missing,
                    &loc,
                    format!(
                        "element '{}' ({}) needs one of: {}",
                        it.name,
                        it.type_name,
                        keys.join(", ")
                    ),
                )),
                many => Err(err(
                    ErrorKind::Duplicate,
                    &loc,
                    format!(
                        "element '{}' gives both '{}' and '{}'; give one",
                        it.name, many[0], many[1]
                    ),
                )),
            }
        };
        let kind = match k {
            Kind::Se => {
                ElementKind::Se(ctx.expr(&need("effort")?, &[], dim(EFFORT), &what("effort"))?)
            }
            Kind::Sf => ElementKind::Sf(ctx.expr(&need("flow")?, &[], dim(FLOW), &what("flow"))?),
            Kind::C | Kind::I => {
                let is_c = k == Kind::C;
                let stored = ctx.model.elements[el].stored.unwrap_or(0);
                let (lin, law, co) = if is_c {
                    ("C", "effort", "capacitance")
                } else {
                    ("I", "flow", "inertance")
                };
                let (key, v) = one_of(&[lin, law, co])?;
                // Dimensions: C = q/e, I = p/f.
                let pdim = dims.map(|d| {
                    if is_c {
                        d[DISP].div(d[EFFORT])
                    } else {
                        d[MOM].div(d[FLOW])
                    }
                });
                let qname = if is_c { "q" } else { "p" };
                let locals = [(qname, Ref::Sym(stored)), ("e", e_ref), ("f", f_ref)];
                let co_locals = [
                    (if is_c { "e" } else { "f" }, Ref::Sym(stored)),
                    if is_c { ("f", f_ref) } else { ("e", e_ref) },
                ];
                let law_e = if key == lin {
                    let x = ctx.expr(&v, &[], pdim, &what(&key))?;
                    ctx.check_positive(x, &v.loc, &what(&key), false)?;
                    StorageLaw::Linear(x)
                } else if key == co {
                    let x = ctx.expr(&v, &co_locals, pdim, &what(&key))?;
                    ctx.check_positive(x, &v.loc, &what(&key), false)?;
                    StorageLaw::CoenergyState(x)
                } else {
                    let out_dim = dim(if is_c { EFFORT } else { FLOW });
                    StorageLaw::Nonlinear(ctx.expr(&v, &locals, out_dim, &what(&key))?)
                };
                // Initial value.
                let (k_stored, k_co) = if is_c { ("q0", "e0") } else { ("p0", "f0") };
                let initial = match (&law_e, get(k_stored), get(k_co)) {
                    (_, Some(_), Some(_)) => {
                        return Err(err(
                            ErrorKind::Duplicate,
                            &loc,
                            format!(
                                "element '{}' gives both '{k_stored}' and '{k_co}'; give one",
                                it.name
                            ),
                        ))
                    }
                    (StorageLaw::CoenergyState(_), Some(v), None) => {
                        return Err(err(
                            ErrorKind::UnknownKey,
                            &v.loc,
                            format!(
                                "element '{}' has a co-energy state: give its initial value as '{k_co}'",
                                it.name
                            ),
                        ))
                    }
                    (StorageLaw::CoenergyState(_), None, Some(v)) => ctx.expr(
                        &v,
                        &[],
                        dim(if is_c { EFFORT } else { FLOW }),
                        &what(k_co),
                    )?,
                    (StorageLaw::Linear(param), None, Some(v)) => {
                        let x0 = ctx.expr(
                            &v,
                            &[],
                            dim(if is_c { EFFORT } else { FLOW }),
                            &what(k_co),
                        )?;
                        ctx.model.pool.mul(*param, x0)
                    }
                    (StorageLaw::Nonlinear(_), None, Some(v)) => {
                        return Err(err(
                            ErrorKind::UnknownKey,
                            &v.loc,
                            format!(
                                "element '{}' has a nonlinear law: give its initial value as '{k_stored}'",
                                it.name
                            ),
                        ))
                    }
                    (_, Some(v), None) => ctx.expr(
                        &v,
                        &[],
                        dim(if is_c { DISP } else { MOM }),
                        &what(k_stored),
                    )?,
                    (_, None, None) => ctx.model.pool.c(0.0),
                };
                if ctx
                    .model
                    .pool
                    .depends_on(initial, |v| !matches!(v, Var::Param(_)))
                {
                    return Err(err(
                        ErrorKind::Expression,
                        &loc,
                        format!(
                            "the initial value of element '{}' may only depend on parameters",
                            it.name
                        ),
                    ));
                }
                ctx.model.elements[el].initial = Some(initial);
                if is_c {
                    ElementKind::C(law_e)
                } else {
                    ElementKind::I(law_e)
                }
            }
            Kind::R => {
                let (key, v) = one_of(&["R", "effort", "flow"])?;
                let rdim = dims.map(|d| d[EFFORT].div(d[FLOW]));
                match key.as_str() {
                    "R" => {
                        let x = ctx.expr(&v, &[], rdim, &what("R"))?;
                        ctx.check_positive(x, &v.loc, &what("R"), true)?;
                        ElementKind::R(RLaw::Linear(x))
                    }
                    "effort" => ElementKind::R(RLaw::EffortOfFlow(ctx.expr(
                        &v,
                        &[("f", f_ref), ("e", e_ref)],
                        dim(EFFORT),
                        &what("effort"),
                    )?)),
                    _ => ElementKind::R(RLaw::FlowOfEffort(ctx.expr(
                        &v,
                        &[("e", e_ref), ("f", f_ref)],
                        dim(FLOW),
                        &what("flow"),
                    )?)),
                }
            }
            Kind::TF | Kind::GY => {
                let v = need("ratio")?;
                let d2 = dom[1].and_then(domain_dims);
                let rdim = match (dims, d2) {
                    (Some(a), Some(b)) => Some(if k == Kind::TF {
                        a[EFFORT].div(b[EFFORT])
                    } else {
                        a[EFFORT].div(b[FLOW])
                    }),
                    _ => None,
                };
                let x = ctx.expr(&v, &[], rdim, &what("ratio"))?;
                if let Some(r) = ctx.param_value(x) {
                    if r == 0.0 || !r.is_finite() {
                        return Err(err(
                            ErrorKind::NonPhysical,
                            &v.loc,
                            format!(
                                "{}: the ratio is {r}; it must be finite and non-zero",
                                what("ratio")
                            ),
                        ));
                    }
                }
                if k == Kind::TF {
                    ElementKind::TF(x)
                } else {
                    ElementKind::GY(x)
                }
            }
            Kind::Zero => ElementKind::Zero,
            Kind::One => ElementKind::One,
        };
        ctx.model.elements[el].kind = kind;
    }

    // ---- signal blocks
    for (bi, b) in spec.blocks.iter().enumerate() {
        build_block(&mut ctx, b, block_syms[bi], &floc)?;
    }

    // ---- outputs
    for o in &spec.outputs {
        let mut v = o.value.clone();
        v.loc = floc(&v.loc);
        let e = ctx.expr(&v, &[], None, &format!("output '{}'", o.name))?;
        if o.name == "time" {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&o.loc),
                "the output name 'time' is taken by the time column; choose another name",
            ));
        }
        if ctx.model.outputs.iter().any(|x| x.name == o.name) {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&o.loc),
                format!("the output '{}' is declared twice", o.name),
            ));
        }
        ctx.model.outputs.push(Output {
            name: o.name.clone(),
            expr: e,
            loc: floc(&o.loc),
        });
    }
    // ---- monitors (guard rails declared by components)
    for m in &spec.monitors {
        let loc = floc(&m.loc);
        let side = |s: &str| Spanned {
            value: Value::Text(s.to_string()),
            loc: loc.clone(),
        };
        let what = format!("monitor '{}'", m.name);
        let quantity = ctx.expr(&side(&m.quantity), &[], None, &what)?;
        let limit = ctx.expr(&side(&m.limit), &[], None, &what)?;
        ctx.model.monitors.push(crate::monitor::Monitor {
            name: m.name.clone(),
            quantity,
            kind: m.kind,
            limit,
            message: m.message.clone(),
        });
    }
    // ---- [simulation.nominal]: every state name must name a state of the model
    let model = &ctx.model;
    let state_names: Vec<&str> = model
        .elements
        .iter()
        .filter_map(|e| e.stored)
        .chain(model.block_states.iter().map(|b| b.sym))
        .map(|s| model.symbols[s as usize].name.as_str())
        .collect();
    for (name, _, loc) in &model.sim.nominal.states {
        if !state_names.contains(&name.as_str()) {
            let mut close: Vec<&str> = state_names
                .iter()
                .copied()
                .filter(|s| s.split('.').next() == name.split('.').next())
                .collect();
            if close.is_empty() {
                close = state_names.to_vec();
            }
            close.truncate(8);
            return Err(err(
                ErrorKind::UnknownName,
                &floc(loc),
                format!(
                    "[simulation.nominal]: '{name}' is neither a domain ({}) nor a state of the model (states such as {})",
                    Domain::NAMES[..4].join(", "),
                    close.join(", ")
                ),
            ));
        }
    }
    let _ = &ctx.file;
    crate::dims::check(&spec, &ctx.model)?;
    Ok(ctx.model)
}

/// Apply `--set` overrides: the parameter must exist, and a value with a unit must have
/// the dimension of the value it replaces.
fn apply_overrides(spec: &mut ModelSpec) -> Result<(), ModelError> {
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

fn k_is_junction(k: Kind) -> bool {
    matches!(k, Kind::Zero | Kind::One | Kind::TF | Kind::GY)
}

fn is_block(spec: &ModelSpec, name: &str) -> bool {
    spec.blocks.iter().any(|b| b.name == name)
}

/// Letters, digits and `_`, not starting with a digit; names made by components are
/// such names joined by dots (`valve.K_V`).
fn valid_name(s: &str, dotted: bool) -> bool {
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

/// Keys each block type accepts.
fn block_keys(t: &str) -> Option<&'static [&'static str]> {
    Some(match t {
        "constant" => &["value"],
        "gain" => &["input", "k"],
        "sum" => &["inputs", "signs"],
        "product" => &["inputs"],
        "integrator" => &["input", "k", "x0"],
        "first_order" => &["input", "k", "tau", "x0"],
        "second_order" => &["input", "k", "omega", "frequency", "zeta", "x0", "dx0"],
        "transfer_function" => &["input", "num", "den"],
        "limiter" => &["input", "min", "max"],
        "step" => &["t0", "before", "after", "amplitude"],
        "ramp" => &["t0", "slope", "offset"],
        "sine" => &["amplitude", "frequency", "omega", "phase", "offset"],
        "chirp" => &["amplitude", "f0", "f1", "duration", "offset"],
        "table" => &["x", "y", "input"],
        "expression" => &["expr"],
        _ => return None,
    })
}

fn build_block(
    ctx: &mut Ctx,
    b: &ItemSpec,
    out: SymId,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<(), ModelError> {
    let loc = floc(&b.loc);
    let keys = block_keys(&b.type_name).ok_or_else(|| {
        err(
            ErrorKind::UnknownType,
            &floc(&b.type_loc),
            format!(
                "unknown signal block type '{}' for '{}' (known types: {BLOCK_TYPES})",
                b.type_name, b.name
            ),
        )
    })?;
    for f in &b.fields {
        if !keys.contains(&f.key.as_str()) && f.key != "description" {
            return Err(err(
                ErrorKind::UnknownKey,
                &floc(&f.key_loc),
                format!(
                    "signal block '{}' ({}) has no field '{}' (expected one of: {})",
                    b.name,
                    b.type_name,
                    f.key,
                    keys.join(", ")
                ),
            ));
        }
    }
    let get = |key: &str| {
        b.field(key).map(|f| {
            let mut v = f.value.clone();
            v.loc = floc(&v.loc);
            v
        })
    };
    let what = |key: &str| format!("signal '{}', field '{key}'", b.name);
    // Optional expression field with default.
    let opt = |ctx: &mut Ctx, key: &str, default: f64| -> Result<E, ModelError> {
        match get(key) {
            Some(v) => ctx.expr(&v, &[], None, &what(key)),
            None => Ok(ctx.model.pool.c(default)),
        }
    };
    let need = |ctx: &mut Ctx, key: &str| -> Result<E, ModelError> {
        match get(key) {
            Some(v) => ctx.expr(&v, &[], None, &what(key)),
            None => Err(err(
                ErrorKind::Missing,
                &loc,
                format!("signal block '{}' ({}) needs '{key}'", b.name, b.type_name),
            )),
        }
    };
    let list = |ctx: &mut Ctx, key: &str| -> Result<Vec<E>, ModelError> {
        match get(key) {
            Some(Spanned {
                value: Value::List(items),
                ..
            }) => {
                let mut v = Vec::new();
                for it in items {
                    let mut it = it.clone();
                    it.loc = floc(&it.loc);
                    v.push(ctx.expr(&it, &[], None, &what(key))?);
                }
                Ok(v)
            }
            Some(v) => Err(err(
                ErrorKind::Type,
                &v.loc,
                format!("{} must be a list", what(key)),
            )),
            None => Err(err(
                ErrorKind::Missing,
                &loc,
                format!("signal block '{}' ({}) needs '{key}'", b.name, b.type_name),
            )),
        }
    };
    // An angular frequency given as omega (rad/s) or frequency (Hz).
    let angular = |ctx: &mut Ctx| -> Result<E, ModelError> {
        match (get("omega"), get("frequency")) {
            (Some(v), None) => ctx.expr(&v, &[], None, &what("omega")),
            (None, Some(v)) => {
                let f = ctx.expr(&v, &[], None, &what("frequency"))?;
                let tp = ctx.model.pool.c(2.0 * std::f64::consts::PI);
                Ok(ctx.model.pool.mul(tp, f))
            }
            _ => Err(err(
                ErrorKind::Missing,
                &loc,
                format!(
                    "signal block '{}' ({}) needs one of omega (rad/s), frequency (Hz)",
                    b.name, b.type_name
                ),
            )),
        }
    };
    let name = b.name.clone();
    let mut states: Vec<(String, E, E)> = Vec::new(); // (name, initial, deriv) with deriv in terms of state syms
                                                      // Helper to allocate state symbols.
    let new_state = |ctx: &mut Ctx, suffix: &str| -> (SymId, E) {
        let s = ctx.model.add_symbol(
            format!("{name}.{suffix}"),
            SymbolKind::BlockState(ctx.model.block_states.len() + 1000),
        );
        let e = ctx.model.pool.var(Var::Unknown(s));
        (s, e)
    };
    let p = |ctx: &mut Ctx| -> *mut Pool { &mut ctx.model.pool as *mut Pool };
    let _ = p;
    let def: E;
    let mut state_defs: Vec<(SymId, E, E)> = Vec::new();
    match b.type_name.as_str() {
        "constant" => def = need(ctx, "value")?,
        "gain" => {
            let u = need(ctx, "input")?;
            let k = opt(ctx, "k", 1.0)?;
            def = ctx.model.pool.mul(k, u);
        }
        "sum" => {
            let ins = list(ctx, "inputs")?;
            let signs = match get("signs") {
                Some(v) => text_of(&v, &what("signs"))?,
                None => "+".repeat(ins.len()),
            };
            if signs.chars().count() != ins.len() || signs.chars().any(|c| c != '+' && c != '-') {
                return Err(err(
                    ErrorKind::Type,
                    &loc,
                    format!(
                        "signal '{}': 'signs' must have one '+' or '-' per input ({} inputs)",
                        b.name,
                        ins.len()
                    ),
                ));
            }
            let mut acc = ctx.model.pool.c(0.0);
            for (s, x) in signs.chars().zip(ins) {
                acc = if s == '+' {
                    ctx.model.pool.add(acc, x)
                } else {
                    ctx.model.pool.sub(acc, x)
                };
            }
            def = acc;
        }
        "product" => {
            let ins = list(ctx, "inputs")?;
            def = ctx.model.pool.product(&ins);
        }
        "integrator" => {
            let u = need(ctx, "input")?;
            let k = opt(ctx, "k", 1.0)?;
            let x0 = opt(ctx, "x0", 0.0)?;
            let (s, xe) = new_state(ctx, "x");
            let d = ctx.model.pool.mul(k, u);
            state_defs.push((s, x0, d));
            def = xe;
        }
        "first_order" => {
            let u = need(ctx, "input")?;
            let k = opt(ctx, "k", 1.0)?;
            let tau = need(ctx, "tau")?;
            ctx.check_positive(tau, &loc, &what("tau"), false)?;
            let x0 = opt(ctx, "x0", 0.0)?;
            let (s, xe) = new_state(ctx, "x");
            let pool = &mut ctx.model.pool;
            let ku = pool.mul(k, u);
            let num = pool.sub(ku, xe);
            let d = pool.div(num, tau);
            state_defs.push((s, x0, d));
            def = xe;
        }
        "second_order" => {
            let u = need(ctx, "input")?;
            let k = opt(ctx, "k", 1.0)?;
            let w = angular(ctx)?;
            ctx.check_positive(w, &loc, &what("omega"), false)?;
            let z = need(ctx, "zeta")?;
            ctx.check_positive(z, &loc, &what("zeta"), true)?;
            let x0 = opt(ctx, "x0", 0.0)?;
            let dx0 = opt(ctx, "dx0", 0.0)?;
            let (s1, y) = new_state(ctx, "y");
            let (s2, yd) = new_state(ctx, "dy");
            let pool = &mut ctx.model.pool;
            // y'' = w^2 (k u - y) - 2 z w y'
            let w2 = pool.mul(w, w);
            let ku = pool.mul(k, u);
            let e = pool.sub(ku, y);
            let t1 = pool.mul(w2, e);
            let two = pool.c(2.0);
            let zw = pool.mul(z, w);
            let zw2 = pool.mul(two, zw);
            let t2 = pool.mul(zw2, yd);
            let acc = pool.sub(t1, t2);
            state_defs.push((s1, x0, yd));
            state_defs.push((s2, dx0, acc));
            def = y;
        }
        "transfer_function" => {
            let u = need(ctx, "input")?;
            let num = list(ctx, "num")?;
            let den = list(ctx, "den")?;
            if den.is_empty() || num.len() > den.len() {
                return Err(err(
                    ErrorKind::Type,
                    &loc,
                    format!(
                        "signal '{}': a transfer function needs a denominator at least as long as its numerator (proper), found num {} / den {}",
                        b.name,
                        num.len(),
                        den.len()
                    ),
                ));
            }
            let n = den.len() - 1; // order
            let a_n = den[0];
            if ctx.param_value(a_n) == Some(0.0) {
                return Err(err(
                    ErrorKind::NonPhysical,
                    &loc,
                    format!(
                        "signal '{}': the leading denominator coefficient is zero",
                        b.name
                    ),
                ));
            }
            // Normalise: a_i / a_n, b_i / a_n, ascending powers.
            let pool = &mut ctx.model.pool;
            let a: Vec<E> = den.iter().rev().map(|&c| pool.div(c, a_n)).collect(); // a[0..=n], a[n] = 1
            let mut bb: Vec<E> = num.iter().rev().map(|&c| pool.div(c, a_n)).collect();
            while bb.len() < n + 1 {
                bb.push(pool.c(0.0));
            }
            if n == 0 {
                def = ctx.model.pool.mul(bb[0], u);
            } else {
                let mut xs = Vec::new();
                for i in 0..n {
                    xs.push(new_state(ctx, &format!("x{}", i + 1)));
                }
                let pool = &mut ctx.model.pool;
                // Controllable canonical form: x_i' = x_{i+1}; x_n' = u - sum a_i x_{i+1}
                let mut last = u;
                for i in 0..n {
                    let t = pool.mul(a[i], xs[i].1);
                    last = pool.sub(last, t);
                }
                for i in 0..n {
                    let d = if i + 1 < n { xs[i + 1].1 } else { last };
                    let zero = pool.c(0.0);
                    state_defs.push((xs[i].0, zero, d));
                }
                // y = sum (b_i - b_n a_i) x_{i+1} + b_n u
                let bn = bb[n];
                let mut y = pool.mul(bn, u);
                for i in 0..n {
                    let ba = pool.mul(bn, a[i]);
                    let c = pool.sub(bb[i], ba);
                    let t = pool.mul(c, xs[i].1);
                    y = pool.add(y, t);
                }
                def = y;
            }
        }
        "limiter" => {
            let u = need(ctx, "input")?;
            let lo = need(ctx, "min")?;
            let hi = need(ctx, "max")?;
            if let (Some(l), Some(h)) = (ctx.param_value(lo), ctx.param_value(hi)) {
                if l > h {
                    return Err(err(
                        ErrorKind::NonPhysical,
                        &loc,
                        format!("signal '{}': min {l} is above max {h}", b.name),
                    ));
                }
            }
            def = ctx.model.pool.clamp(u, lo, hi);
        }
        "step" => {
            let t0 = opt(ctx, "t0", 0.0)?;
            let before = opt(ctx, "before", 0.0)?;
            let after = match (get("after"), get("amplitude")) {
                (Some(v), None) => ctx.expr(&v, &[], None, &what("after"))?,
                (None, Some(v)) => {
                    let a = ctx.expr(&v, &[], None, &what("amplitude"))?;
                    ctx.model.pool.add(before, a)
                }
                (None, None) => ctx.model.pool.c(1.0),
                (Some(_), Some(_)) => {
                    return Err(err(
                        ErrorKind::Duplicate,
                        &loc,
                        format!("signal '{}': give 'after' or 'amplitude', not both", b.name),
                    ))
                }
            };
            let pool = &mut ctx.model.pool;
            let t = pool.time();
            let arg = pool.sub(t, t0);
            def = pool.if_pos(arg, after, before);
            // At exactly t0 the value is `after` too (if_pos(0) picks `before`; the
            // difference is a single instant).
        }
        "ramp" => {
            let t0 = opt(ctx, "t0", 0.0)?;
            let slope = need(ctx, "slope")?;
            let off = opt(ctx, "offset", 0.0)?;
            let pool = &mut ctx.model.pool;
            let t = pool.time();
            let dt = pool.sub(t, t0);
            let zero = pool.c(0.0);
            let m = pool.max(dt, zero);
            let r = pool.mul(slope, m);
            def = pool.add(off, r);
        }
        "sine" => {
            let a = opt(ctx, "amplitude", 1.0)?;
            let w = angular(ctx)?;
            let ph = opt(ctx, "phase", 0.0)?;
            let off = opt(ctx, "offset", 0.0)?;
            let pool = &mut ctx.model.pool;
            let t = pool.time();
            let wt = pool.mul(w, t);
            let arg = pool.add(wt, ph);
            let s = pool.f1(Func1::Sin, arg);
            let as_ = pool.mul(a, s);
            def = pool.add(off, as_);
        }
        "chirp" => {
            let a = opt(ctx, "amplitude", 1.0)?;
            let f0 = need(ctx, "f0")?;
            let f1 = need(ctx, "f1")?;
            let dur = need(ctx, "duration")?;
            ctx.check_positive(dur, &loc, &what("duration"), false)?;
            let off = opt(ctx, "offset", 0.0)?;
            let pool = &mut ctx.model.pool;
            let t = pool.time();
            // phase = 2 pi (f0 tc + (f1 - f0) tc^2 / (2 T)) + 2 pi f1 (t - tc), tc = min(t, T)
            let tc = pool.min(t, dur);
            let df = pool.sub(f1, f0);
            let tc2 = pool.mul(tc, tc);
            let two = pool.c(2.0);
            let twot = pool.mul(two, dur);
            let q = pool.div(tc2, twot);
            let dq = pool.mul(df, q);
            let f0t = pool.mul(f0, tc);
            let ph1 = pool.add(f0t, dq);
            let rest = pool.sub(t, tc);
            let f1r = pool.mul(f1, rest);
            let ph = pool.add(ph1, f1r);
            let tp = pool.c(2.0 * std::f64::consts::PI);
            let arg = pool.mul(tp, ph);
            let s = pool.f1(Func1::Sin, arg);
            let as_ = pool.mul(a, s);
            def = pool.add(off, as_);
        }
        "table" => {
            let nums = |key: &str| -> Result<Vec<f64>, ModelError> {
                match get(key) {
                    Some(Spanned {
                        value: Value::List(items),
                        loc: l,
                    }) => items
                        .iter()
                        .map(|it| match &it.value {
                            Value::Number(x) if x.is_finite() => Ok(*x),
                            Value::Text(s) => {
                                units::parse_quantity(s).map(|q| q.value).map_err(|e| {
                                    err(
                                        ErrorKind::Unit,
                                        &floc(&it.loc),
                                        format!("{}: {e}", what(key)),
                                    )
                                })
                            }
                            _ => Err(err(
                                ErrorKind::Type,
                                &floc(&l),
                                format!("{} must be a list of numbers", what(key)),
                            )),
                        })
                        .collect(),
                    Some(v) => Err(err(
                        ErrorKind::Type,
                        &v.loc,
                        format!("{} must be a list of numbers", what(key)),
                    )),
                    None => Err(err(
                        ErrorKind::Missing,
                        &loc,
                        format!("signal block '{}' (table) needs '{key}'", b.name),
                    )),
                }
            };
            let x = nums("x")?;
            let y = nums("y")?;
            if x.len() != y.len() || x.is_empty() {
                return Err(err(
                    ErrorKind::Type,
                    &loc,
                    format!(
                        "signal '{}': x and y must be non-empty and of equal length ({} vs {})",
                        b.name,
                        x.len(),
                        y.len()
                    ),
                ));
            }
            if x.windows(2).any(|w| w[1] <= w[0]) {
                return Err(err(
                    ErrorKind::NonPhysical,
                    &loc,
                    format!(
                        "signal '{}': the x values of a table must be strictly increasing",
                        b.name
                    ),
                ));
            }
            let arg = match get("input") {
                Some(v) => ctx.expr(&v, &[], None, &what("input"))?,
                None => ctx.model.pool.time(),
            };
            let t = ctx.model.pool.add_table(LookupTable { x, y });
            def = ctx.model.pool.table_lookup(t, arg);
        }
        "expression" => def = need(ctx, "expr")?,
        other => return unreachable_block(other),
    }
    for (s, x0, d) in state_defs {
        if ctx
            .model
            .pool
            .depends_on(x0, |v| !matches!(v, Var::Param(_)))
        {
            return Err(err(
                ErrorKind::Expression,
                &loc,
                format!(
                    "signal '{}': initial values may only depend on parameters",
                    b.name
                ),
            ));
        }
        ctx.model.block_states.push(BlockState {
            sym: s,
            initial: x0,
            deriv: d,
            block: b.name.clone(),
        });
        states.push((String::new(), x0, d));
    }
    let k = ctx.model.signals.len();
    ctx.model.signals.push(SignalEq {
        sym: out,
        def,
        block: b.name.clone(),
        loc,
    });
    let _ = k;
    Ok(())
}

fn unreachable_block(t: &str) -> Result<(), ModelError> {
    Err(ModelError::new(
        ErrorKind::UnknownType,
        Loc::default(),
        format!("unknown signal block type '{t}'"),
    ))
}
