//! Multiport storage fields (`CF`, `IF`): their ports and domains, the names of their
//! quantities (`X.e1`, `X.f1`, `X.q1` or `X.p1`, ...) and their stored-energy law.
//!
//! A C-field of n ports stores the displacements q1..qn with an energy H(q1..qn): the
//! effort of port i is e_i = dH/dq_i; an I-field stores the momenta p1..pn with
//! f_i = dH/dp_i. The derivatives are taken symbolically by the compiler; here the
//! energy is read, checked to depend on every port's state, and the initial states read.

use super::ctx::{domain_dims, err, text_of, Ctx, Ref, DISP, MOM};
use super::elements::ElementIn;
use crate::expr::Var;
use crate::graph::{Domain, ElementKind, FieldLaw, Loc, SymbolKind};
use crate::spec::{ErrorKind, ItemSpec, ModelError, Value};

/// The most ports a field may have.
pub(super) const MAX_PORTS: usize = 64;

/// The domain of each port of field `it`: `ports = n` (required), then `domain` (every
/// port) or `domains = [...]` (one per port), or none (undeclared, taken from the bonds).
pub(super) fn declare_ports(
    it: &ItemSpec,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<Vec<Option<Domain>>, ModelError> {
    let Some(pf) = it.field("ports") else {
        return Err(err(
            ErrorKind::Missing,
            &floc(&it.loc),
            format!(
                "element '{}' ({}) needs 'ports', its number of ports (ports = 2: ports p1 and p2)",
                it.name, it.type_name
            ),
        ));
    };
    let n = match pf.value.value {
        Value::Number(x) if x.fract() == 0.0 && (1.0..=MAX_PORTS as f64).contains(&x) => x as usize,
        _ => {
            return Err(err(
                ErrorKind::Type,
                &floc(&pf.value.loc),
                format!(
                    "element '{}', field 'ports': expected a whole number from 1 to {MAX_PORTS}",
                    it.name
                ),
            ))
        }
    };
    let parse = |v: &crate::spec::Spanned, what: &str| -> Result<Domain, ModelError> {
        let s = text_of(v, what)?;
        Domain::parse(&s).ok_or_else(|| {
            err(
                ErrorKind::UnknownName,
                &floc(&v.loc),
                format!("unknown domain '{s}' (known: {})", Domain::NAMES.join(", ")),
            )
        })
    };
    match (it.field("domain"), it.field("domains")) {
        (Some(_), Some(f)) => Err(err(
            ErrorKind::Duplicate,
            &floc(&f.key_loc),
            format!(
                "element '{}' gives both 'domain' and 'domains'; give one",
                it.name
            ),
        )),
        (Some(f), None) => {
            let d = parse(&f.value, &format!("'domain' of element '{}'", it.name))?;
            Ok(vec![Some(d); n])
        }
        (None, Some(f)) => {
            let Value::List(items) = &f.value.value else {
                return Err(err(
                    ErrorKind::Type,
                    &floc(&f.value.loc),
                    format!(
                        "element '{}', field 'domains': expected a list of {n} domains, one per port",
                        it.name
                    ),
                ));
            };
            if items.len() != n {
                return Err(err(
                    ErrorKind::Type,
                    &floc(&f.value.loc),
                    format!(
                        "element '{}', field 'domains': {} domains for {n} ports; give one per port",
                        it.name,
                        items.len()
                    ),
                ));
            }
            items
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    parse(v, &format!("domain {} of element '{}'", k + 1, it.name)).map(Some)
                })
                .collect()
        }
        (None, None) => Ok(vec![None; n]),
    }
}

/// Name a field's quantities: `X.e<k>` and `X.f<k>` of port k (flow into the field
/// positive, whichever way the bond points) and its stored quantities `X.q<k>` (C-field)
/// or `X.p<k>` (I-field), which become its states.
pub(super) fn name_quantities(ctx: &mut Ctx, el: usize, is_c: bool, bl: &[(usize, usize)]) {
    let name = ctx.model.elements[el].name.clone();
    for &(b, p) in bl {
        let bond = &ctx.model.bonds[b];
        let (e, f, into) = (bond.e, bond.f, bond.to == el);
        ctx.names.insert(format!("{name}.e{}", p + 1), Ref::Sym(e));
        ctx.names.insert(
            format!("{name}.f{}", p + 1),
            if into { Ref::Sym(f) } else { Ref::NegSym(f) },
        );
    }
    let q = if is_c { "q" } else { "p" };
    for k in 1..=ctx.model.elements[el].domains.len() {
        let s = ctx
            .model
            .add_symbol(format!("{name}.{q}{k}"), SymbolKind::Stored(el));
        ctx.names.insert(format!("{name}.{q}{k}"), Ref::Sym(s));
    }
}

/// CF: `H`, the stored energy of the displacements q1..qn; initial `q0 = [..]`.
pub(super) fn c_field(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    field_law(ctx, inp, true).map(ElementKind::CField)
}

/// IF: `H`, the stored energy of the momenta p1..pn; initial `p0 = [..]`.
pub(super) fn i_field(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    field_law(ctx, inp, false).map(ElementKind::IField)
}

fn field_law(ctx: &mut Ctx, inp: &ElementIn<'_>, is_c: bool) -> Result<FieldLaw, ModelError> {
    let name = &inp.item.name;
    let n = inp.domains.len();
    let q = if is_c { "q" } else { "p" };
    let stored: Vec<u32> = (1..=n)
        .map(|k| match ctx.names.get(&format!("{name}.{q}{k}")) {
            Some(Ref::Sym(s)) => Ok(*s),
            _ => Err(err(
                ErrorKind::Missing,
                &inp.loc,
                format!("internal: field '{name}' has no {q}{k}"),
            )),
        })
        .collect::<Result<_, _>>()?;
    let local_names: Vec<String> = (1..=n).map(|k| format!("{q}{k}")).collect();
    let locals: Vec<(&str, Ref)> = local_names
        .iter()
        .zip(&stored)
        .map(|(l, &s)| (l.as_str(), Ref::Sym(s)))
        .collect();
    let hv = inp.need("H")?;
    let energy = ctx.expr(
        &hv,
        &locals,
        Some(crate::units::Dimension::ENERGY),
        &inp.what("H"),
    )?;
    // Every port's state must enter H, else that port's output is identically zero (and
    // the port's state is free: no law ties it to anything).
    for (k, &s) in stored.iter().enumerate() {
        if !ctx.model.pool.depends_on(energy, |v| v == Var::Unknown(s)) {
            let (out, qty) = if is_c {
                ("effort", "displacement")
            } else {
                ("flow", "momentum")
            };
            return Err(err(
                ErrorKind::Expression,
                &hv.loc,
                format!(
                    "{}: the stored energy does not depend on {q}{k1} (the {qty} of port p{k1}), so the port's {out} dH/d{q}{k1} would be zero; write H as a function of {}",
                    inp.what("H"),
                    local_names.join(", "),
                    k1 = k + 1
                ),
            ));
        }
    }
    // Initial states: a list of one value per port (parameters only), default zero.
    let key = if is_c { "q0" } else { "p0" };
    let mut initial = vec![ctx.model.pool.c(0.0); n];
    if let Some(v) = inp.get(key) {
        let Value::List(items) = &v.value else {
            return Err(err(
                ErrorKind::Type,
                &v.loc,
                format!(
                    "{}: expected a list of {n} initial values, one per port ({key} = [{}])",
                    inp.what(key),
                    vec!["0"; n].join(", ")
                ),
            ));
        };
        if items.len() != n {
            return Err(err(
                ErrorKind::Type,
                &v.loc,
                format!(
                    "{}: {} values for {n} ports; give one per port",
                    inp.what(key),
                    items.len()
                ),
            ));
        }
        for (k, item) in items.iter().enumerate() {
            let mut item = item.clone();
            item.loc = inp.place(&item.loc);
            let item = &item;
            let dim = inp.domains[k]
                .and_then(domain_dims)
                .map(|d| d[if is_c { DISP } else { MOM }]);
            let what = format!("{}, port {}", inp.what(key), k + 1);
            let x = ctx.expr(item, &[], dim, &what)?;
            if ctx
                .model
                .pool
                .depends_on(x, |v| !matches!(v, Var::Param(_)))
            {
                return Err(err(
                    ErrorKind::Expression,
                    &item.loc,
                    format!("{what}: an initial value may only depend on parameters"),
                ));
            }
            initial[k] = x;
        }
    }
    Ok(FieldLaw {
        energy,
        stored,
        initial,
    })
}
