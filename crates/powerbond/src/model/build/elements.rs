//! Elements: the table of element types (a type's names, the keys its table accepts and
//! the builder of its constitutive law), declaring the elements of a model, naming their
//! quantities (`X.e`, `X.f`, `X.q`, `X.e1`, ...) and building their laws.
//!
//! A new element type is one [`ElementDef`] in [`ELEMENTS`] with its law builder here;
//! the causality and compile stages then need its [`ElementKind`].

use super::ctx::{domain_dims, err, field, text_of, Ctx, Ref, DISP, EFFORT, FLOW, MOM};
use crate::expr::Var;
use crate::graph::{Domain, Element, ElementKind, Loc, RLaw, StorageLaw, SymbolKind};
use crate::spec::{ErrorKind, ItemSpec, ModelError, ModelSpec, Spanned};
use crate::units::Dimension;

/// The structural class of an element type: its ports and the quantities it names.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Kind {
    /// Effort source.
    Se,
    /// Flow source.
    Sf,
    /// Capacitive storage.
    C,
    /// Inertial storage.
    I,
    /// Resistor.
    R,
    /// Transformer (two ports).
    TF,
    /// Gyrator (two ports).
    GY,
    /// Multiport capacitive field (`ports` ports).
    CField,
    /// Multiport inertive field (`ports` ports).
    IField,
    /// 0-junction (common effort).
    Zero,
    /// 1-junction (common flow).
    One,
}

impl Kind {
    /// Two ports, p1 and p2 (TF, GY).
    pub(super) fn two_port(self) -> bool {
        matches!(self, Kind::TF | Kind::GY)
    }

    /// A storage field: n ports p1..pn (CF, IF).
    pub(super) fn field(self) -> bool {
        matches!(self, Kind::CField | Kind::IField)
    }

    /// Named ports p1, p2, ... (TF, GY, fields).
    pub(super) fn multi_port(self) -> bool {
        self.two_port() || self.field()
    }

    /// A junction: any number of bonds, no named ports (0, 1).
    pub(super) fn junction(self) -> bool {
        matches!(self, Kind::Zero | Kind::One)
    }
}

/// The builder of an element's law: reads the element's fields (through
/// [`ElementIn`]) into its [`ElementKind`].
type LawBuilder = fn(&mut Ctx, &ElementIn<'_>) -> Result<ElementKind, ModelError>;

/// One element type.
pub(super) struct ElementDef {
    /// The type name as written (`Se`, `0`).
    pub(super) name: &'static str,
    /// The name of its modulated form (`MSe`): the same element, named so that a reader
    /// sees its law depends on signals (any law may).
    pub(super) modulated: Option<&'static str>,
    /// Other spellings accepted and not listed in messages (`zero`, `0-junction`).
    pub(super) aliases: &'static [&'static str],
    /// Ports and quantity names.
    pub(super) kind: Kind,
    /// The keys its table accepts.
    pub(super) keys: &'static [&'static str],
    /// Builds its law.
    pub(super) law: LawBuilder,
}

/// Every element type, in the order of the messages.
pub(super) const ELEMENTS: &[ElementDef] = &[
    ElementDef {
        name: "Se",
        modulated: Some("MSe"),
        aliases: &[],
        kind: Kind::Se,
        keys: &["effort", "domain", "description"],
        law: effort_source,
    },
    ElementDef {
        name: "Sf",
        modulated: Some("MSf"),
        aliases: &[],
        kind: Kind::Sf,
        keys: &["flow", "domain", "description"],
        law: flow_source,
    },
    ElementDef {
        name: "C",
        modulated: Some("MC"),
        aliases: &[],
        kind: Kind::C,
        keys: &[
            "C",
            "effort",
            "capacitance",
            "q0",
            "e0",
            "domain",
            "description",
        ],
        law: capacitor,
    },
    ElementDef {
        name: "I",
        modulated: Some("MI"),
        aliases: &[],
        kind: Kind::I,
        keys: &[
            "I",
            "flow",
            "inertance",
            "p0",
            "f0",
            "domain",
            "description",
        ],
        law: inertia,
    },
    ElementDef {
        name: "R",
        modulated: Some("MR"),
        aliases: &[],
        kind: Kind::R,
        keys: &["R", "effort", "flow", "domain", "description"],
        law: resistor,
    },
    ElementDef {
        name: "TF",
        modulated: Some("MTF"),
        aliases: &[],
        kind: Kind::TF,
        keys: &["ratio", "domain1", "domain2", "description"],
        law: transformer,
    },
    ElementDef {
        name: "GY",
        modulated: Some("MGY"),
        aliases: &[],
        kind: Kind::GY,
        keys: &["ratio", "domain1", "domain2", "description"],
        law: gyrator,
    },
    ElementDef {
        name: "CF",
        modulated: None,
        aliases: &["C-field", "Cfield"],
        kind: Kind::CField,
        keys: &["ports", "H", "q0", "domain", "domains", "description"],
        law: super::fields::c_field,
    },
    ElementDef {
        name: "IF",
        modulated: None,
        aliases: &["I-field", "Ifield"],
        kind: Kind::IField,
        keys: &["ports", "H", "p0", "domain", "domains", "description"],
        law: super::fields::i_field,
    },
    ElementDef {
        name: "0",
        modulated: None,
        aliases: &["zero", "0-junction"],
        kind: Kind::Zero,
        keys: &["domain", "description"],
        law: |_, _| Ok(ElementKind::Zero),
    },
    ElementDef {
        name: "1",
        modulated: None,
        aliases: &["one", "1-junction"],
        kind: Kind::One,
        keys: &["domain", "description"],
        law: |_, _| Ok(ElementKind::One),
    },
];

/// The element type named `t` (its name, modulated name or an alias).
pub(super) fn element_def(t: &str) -> Option<&'static ElementDef> {
    ELEMENTS
        .iter()
        .find(|d| d.name == t || d.modulated == Some(t) || d.aliases.contains(&t))
}

/// The element types for messages: the names, then the modulated names.
pub(super) fn element_types() -> String {
    let names = ELEMENTS.iter().map(|d| d.name);
    let modulated = ELEMENTS.iter().filter_map(|d| d.modulated);
    names.chain(modulated).collect::<Vec<_>>().join(", ")
}

/// Check each element's type and keys and read its domains; the elements go into the
/// model with a placeholder kind (their laws need the bonds). Returns each element's type.
pub(super) fn declare(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<Vec<&'static ElementDef>, ModelError> {
    let mut defs = Vec::new();
    for it in &spec.elements {
        let def = element_def(&it.type_name).ok_or_else(|| {
            err(
                ErrorKind::UnknownType,
                &floc(&it.type_loc),
                format!(
                    "unknown element type '{}' for '{}' (known types: {})",
                    it.type_name,
                    it.name,
                    element_types()
                ),
            )
        })?;
        let k = def.kind;
        for f in &it.fields {
            if !def.keys.contains(&f.key.as_str()) {
                return Err(err(
                    ErrorKind::UnknownKey,
                    &floc(&f.key_loc),
                    format!(
                        "element '{}' ({}) has no field '{}' (expected one of: {})",
                        it.name,
                        it.type_name,
                        f.key,
                        def.keys.join(", ")
                    ),
                ));
            }
        }
        defs.push(def);
        if k.field() {
            let domains = super::fields::declare_ports(it, floc)?;
            ctx.model.elements.push(Element {
                name: it.name.clone(),
                kind: ElementKind::Zero, // set by the law builder
                domains,
                stored: None,
                initial: None,
                loc: floc(&it.loc),
                component: it.component.clone(),
            });
            continue;
        }
        let n_ports = if k.two_port() { 2 } else { 1 };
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
    Ok(defs)
}

/// Name each element's quantities: `X.e` and `X.f` (flow into the element positive, out
/// of a source), `X.q` / `X.p` (or the co-energy `X.e` / `X.f`) and `X.state` for storage,
/// `X.e1`, `X.f2` for two-ports, the common `X.e` / `X.f` of a junction.
pub(super) fn name_quantities(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    defs: &[&'static ElementDef],
) -> Result<(), ModelError> {
    let bond_lists = ctx.model.bond_lists();
    for el in 0..ctx.model.elements.len() {
        let name = ctx.model.elements[el].name.clone();
        let bl = bond_lists[el].clone();
        match defs[el].kind {
            Kind::Zero | Kind::One => {
                if let Some(&(b, _)) = bl.first() {
                    let bond = &ctx.model.bonds[b];
                    let (e, f) = (bond.e, bond.f);
                    if defs[el].kind == Kind::Zero {
                        ctx.names.insert(format!("{name}.e"), Ref::Sym(e));
                    } else {
                        ctx.names.insert(format!("{name}.f"), Ref::Sym(f));
                    }
                }
            }
            Kind::CField | Kind::IField => {
                super::fields::name_quantities(ctx, el, defs[el].kind == Kind::CField, &bl);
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
                let positive = match defs[el].kind {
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
                if matches!(defs[el].kind, Kind::C | Kind::I) {
                    let q = if defs[el].kind == Kind::C { "q" } else { "p" };
                    let it = &spec.elements[el];
                    let coenergy =
                        field(it, "capacitance").is_some() || field(it, "inertance").is_some();
                    let sname = if coenergy {
                        format!(
                            "{name}.{}",
                            if defs[el].kind == Kind::C { "e" } else { "f" }
                        )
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
    Ok(())
}

/// What a law builder reads: one element, its place, its domains and the references of
/// its own effort and flow.
pub(super) struct ElementIn<'a> {
    /// The element's index.
    pub(super) el: usize,
    /// The element as written.
    pub(super) item: &'a ItemSpec,
    /// Its place (in the file).
    pub(super) loc: Loc,
    /// The domain of each port.
    pub(super) domains: Vec<Option<Domain>>,
    /// Effort, flow, displacement and momentum dimensions of port 1's domain.
    pub(super) dims: Option<[Dimension; 4]>,
    /// The element's effort (one-port elements).
    pub(super) e_ref: Ref,
    /// The element's flow (one-port elements).
    pub(super) f_ref: Ref,
    floc: &'a dyn Fn(&Loc) -> Loc,
}

impl ElementIn<'_> {
    /// Dimension `i` ([`EFFORT`], [`FLOW`], ...) of port 1's domain.
    fn dim(&self, i: usize) -> Option<Dimension> {
        self.dims.map(|d| d[i])
    }

    /// "element 'X', field 'key'", for messages.
    pub(super) fn what(&self, key: &str) -> String {
        format!("element '{}', field '{key}'", self.item.name)
    }

    /// A place of the element's text, in the file.
    pub(super) fn place(&self, l: &Loc) -> Loc {
        (self.floc)(l)
    }

    /// The field `key`, placed in the file.
    pub(super) fn get(&self, key: &str) -> Option<Spanned> {
        field(self.item, key).map(|f| {
            let mut v = f.value.clone();
            v.loc = (self.floc)(&v.loc);
            v
        })
    }

    /// The field `key`, which must be there.
    pub(super) fn need(&self, key: &str) -> Result<Spanned, ModelError> {
        self.get(key).ok_or_else(|| {
            err(
                ErrorKind::Missing,
                &self.loc,
                format!(
                    "element '{}' ({}) needs '{key}'",
                    self.item.name, self.item.type_name
                ),
            )
        })
    }

    /// Exactly one of `keys`: its key and value.
    fn one_of(&self, keys: &[&str]) -> Result<(String, Spanned), ModelError> {
        let present: Vec<&str> = keys
            .iter()
            .copied()
            .filter(|k| self.get(k).is_some())
            .collect();
        match present.as_slice() {
            [one] => Ok((
                one.to_string(),
                self.get(one).unwrap_or_else(|| Spanned::from(0.0)),
            )),
            [] => Err(err(
                ErrorKind::Missing,
                &self.loc,
                format!(
                    "element '{}' ({}) needs one of: {}",
                    self.item.name,
                    self.item.type_name,
                    keys.join(", ")
                ),
            )),
            many => Err(err(
                ErrorKind::Duplicate,
                &self.loc,
                format!(
                    "element '{}' gives both '{}' and '{}'; give one",
                    self.item.name, many[0], many[1]
                ),
            )),
        }
    }
}

/// Build every element's law (the bonds and all names exist by now).
pub(super) fn laws(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    defs: &[&'static ElementDef],
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<(), ModelError> {
    let bond_lists = ctx.model.bond_lists();
    for el in 0..ctx.model.elements.len() {
        let it = &spec.elements[el];
        let def = defs[el];
        let domains = ctx.model.elements[el].domains.clone();
        let (e_ref, f_ref) =
            if bond_lists[el].len() == 1 && !(def.kind.junction() || def.kind.multi_port()) {
                (
                    ctx.names[&format!("{}.e", it.name)],
                    ctx.names[&format!("{}.f", it.name)],
                )
            } else {
                (Ref::Param(0), Ref::Param(0))
            };
        let inp = ElementIn {
            el,
            item: it,
            loc: ctx.model.elements[el].loc.clone(),
            dims: domains[0].and_then(domain_dims),
            domains,
            e_ref,
            f_ref,
            floc,
        };
        let kind = (def.law)(ctx, &inp)?;
        ctx.model.elements[el].kind = kind;
    }
    Ok(())
}

/// Se: `effort` (an expression of anything, the effort's dimension).
fn effort_source(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    Ok(ElementKind::Se(ctx.expr(
        &inp.need("effort")?,
        &[],
        inp.dim(EFFORT),
        &inp.what("effort"),
    )?))
}

/// Sf: `flow`.
fn flow_source(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    Ok(ElementKind::Sf(ctx.expr(
        &inp.need("flow")?,
        &[],
        inp.dim(FLOW),
        &inp.what("flow"),
    )?))
}

/// C: `C` (linear, q = C e), `effort` (e of q) or `capacitance` (co-energy state e);
/// initial `q0` or `e0`.
fn capacitor(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    storage(ctx, inp, true)
}

/// I: `I` (linear, p = I f), `flow` (f of p) or `inertance` (co-energy state f);
/// initial `p0` or `f0`.
fn inertia(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    storage(ctx, inp, false)
}

/// The law and initial value of a storage element (C when `is_c`, else I).
fn storage(ctx: &mut Ctx, inp: &ElementIn<'_>, is_c: bool) -> Result<ElementKind, ModelError> {
    let stored = ctx.model.elements[inp.el].stored.unwrap_or(0);
    let (lin, law, co) = if is_c {
        ("C", "effort", "capacitance")
    } else {
        ("I", "flow", "inertance")
    };
    let (key, v) = inp.one_of(&[lin, law, co])?;
    // Dimensions: C = q/e, I = p/f.
    let pdim = inp.dims.map(|d| {
        if is_c {
            d[DISP].div(d[EFFORT])
        } else {
            d[MOM].div(d[FLOW])
        }
    });
    let qname = if is_c { "q" } else { "p" };
    let locals = [
        (qname, Ref::Sym(stored)),
        ("e", inp.e_ref),
        ("f", inp.f_ref),
    ];
    let co_locals = [
        (if is_c { "e" } else { "f" }, Ref::Sym(stored)),
        if is_c {
            ("f", inp.f_ref)
        } else {
            ("e", inp.e_ref)
        },
    ];
    let law_e = if key == lin {
        let x = ctx.expr(&v, &[], pdim, &inp.what(&key))?;
        ctx.check_positive(x, &v.loc, &inp.what(&key), false)?;
        StorageLaw::Linear(x)
    } else if key == co {
        let x = ctx.expr(&v, &co_locals, pdim, &inp.what(&key))?;
        ctx.check_positive(x, &v.loc, &inp.what(&key), false)?;
        StorageLaw::CoenergyState(x)
    } else {
        let out_dim = inp.dim(if is_c { EFFORT } else { FLOW });
        StorageLaw::Nonlinear(ctx.expr(&v, &locals, out_dim, &inp.what(&key))?)
    };
    // Initial value.
    let (k_stored, k_co) = if is_c { ("q0", "e0") } else { ("p0", "f0") };
    let initial = match (&law_e, inp.get(k_stored), inp.get(k_co)) {
        (_, Some(_), Some(_)) => {
            return Err(err(
                ErrorKind::Duplicate,
                &inp.loc,
                format!(
                    "element '{}' gives both '{k_stored}' and '{k_co}'; give one",
                    inp.item.name
                ),
            ))
        }
        (StorageLaw::CoenergyState(_), Some(v), None) => {
            return Err(err(
                ErrorKind::UnknownKey,
                &v.loc,
                format!(
                    "element '{}' has a co-energy state: give its initial value as '{k_co}'",
                    inp.item.name
                ),
            ))
        }
        (StorageLaw::CoenergyState(_), None, Some(v)) => ctx.expr(
            &v,
            &[],
            inp.dim(if is_c { EFFORT } else { FLOW }),
            &inp.what(k_co),
        )?,
        (StorageLaw::Linear(param), None, Some(v)) => {
            let x0 = ctx.expr(
                &v,
                &[],
                inp.dim(if is_c { EFFORT } else { FLOW }),
                &inp.what(k_co),
            )?;
            ctx.model.pool.mul(*param, x0)
        }
        (StorageLaw::Nonlinear(_), None, Some(v)) => {
            return Err(err(
                ErrorKind::UnknownKey,
                &v.loc,
                format!(
                    "element '{}' has a nonlinear law: give its initial value as '{k_stored}'",
                    inp.item.name
                ),
            ))
        }
        (_, Some(v), None) => ctx.expr(
            &v,
            &[],
            inp.dim(if is_c { DISP } else { MOM }),
            &inp.what(k_stored),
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
            &inp.loc,
            format!(
                "the initial value of element '{}' may only depend on parameters",
                inp.item.name
            ),
        ));
    }
    // None when the file gives no initial value (0 is then used, and an element in
    // derivative causality has nothing to check against)
    let given = inp.get(k_stored).is_some() || inp.get(k_co).is_some();
    ctx.model.elements[inp.el].initial = given.then_some(initial);
    Ok(if is_c {
        ElementKind::C(law_e)
    } else {
        ElementKind::I(law_e)
    })
}

/// R: `R` (linear, e = R f), `effort` (e of f) or `flow` (f of e).
fn resistor(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    let (key, v) = inp.one_of(&["R", "effort", "flow"])?;
    let rdim = inp.dims.map(|d| d[EFFORT].div(d[FLOW]));
    Ok(match key.as_str() {
        "R" => {
            let x = ctx.expr(&v, &[], rdim, &inp.what("R"))?;
            ctx.check_positive(x, &v.loc, &inp.what("R"), true)?;
            ElementKind::R(RLaw::Linear(x))
        }
        "effort" => ElementKind::R(RLaw::EffortOfFlow(ctx.expr(
            &v,
            &[("f", inp.f_ref), ("e", inp.e_ref)],
            inp.dim(EFFORT),
            &inp.what("effort"),
        )?)),
        _ => ElementKind::R(RLaw::FlowOfEffort(ctx.expr(
            &v,
            &[("e", inp.e_ref), ("f", inp.f_ref)],
            inp.dim(FLOW),
            &inp.what("flow"),
        )?)),
    })
}

/// TF: `ratio` m, e1 = m e2 and f2 = m f1.
fn transformer(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    two_port(ctx, inp, true)
}

/// GY: `ratio` r, e1 = r f2 and e2 = r f1.
fn gyrator(ctx: &mut Ctx, inp: &ElementIn<'_>) -> Result<ElementKind, ModelError> {
    two_port(ctx, inp, false)
}

/// The ratio of a TF (`is_tf`) or GY: finite, non-zero, of the dimension its two domains
/// give.
fn two_port(ctx: &mut Ctx, inp: &ElementIn<'_>, is_tf: bool) -> Result<ElementKind, ModelError> {
    let v = inp.need("ratio")?;
    let d2 = inp.domains[1].and_then(domain_dims);
    let rdim = match (inp.dims, d2) {
        (Some(a), Some(b)) => Some(if is_tf {
            a[EFFORT].div(b[EFFORT])
        } else {
            a[EFFORT].div(b[FLOW])
        }),
        _ => None,
    };
    let x = ctx.expr(&v, &[], rdim, &inp.what("ratio"))?;
    if let Some(r) = ctx.param_value(x) {
        ctx.checks.push(super::ctx::ValueCheck::FiniteNonZero(x));
        if super::ctx::ratio_fails(r) {
            return Err(err(
                ErrorKind::NonPhysical,
                &v.loc,
                format!(
                    "{}: the ratio is {r}; it must be finite and non-zero",
                    inp.what("ratio")
                ),
            ));
        }
    }
    Ok(if is_tf {
        ElementKind::TF(x)
    } else {
        ElementKind::GY(x)
    })
}
