//! From a causal bond graph to state equations: [`compile`] turns a [`Model`] into a
//! [`System`] (states, right-hand side, exact sparse Jacobian, outputs, events, energy).
//!
//! Every bond effort and flow, stored quantity and signal is a symbol with one defining
//! equation chosen by causality. Symbols are resolved in dependency order (Tarjan's
//! strongly connected components); a component with a cycle is an algebraic loop: its
//! tear symbols stay unknown, and the loop equations are solved exactly when they are
//! linear in the unknowns. Storage elements in derivative causality contribute unknowns
//! whose equations involve the state derivatives; for linear storage these equations
//! are linear and are eliminated the same way, which leaves one state with the
//! combined parameter (m1 + m2, J1 + r^2 J2, C1 + C2, L + K^2 C).

pub(crate) mod deadline;
mod derivative;
mod error;
mod fields;
mod monitor;
mod newton;
pub mod output_units;
mod regular;
mod resolve;
mod singular;
mod sparse;
mod system;

pub use deadline::Deadline;
use error::causality_names;
pub use error::{compile_error_place, model_loc, CompileError};
pub(crate) use error::{decl_loc, elements_of_symbol};
pub use monitor::MonitorInfo;
pub use output_units::Unit;
/// What the C and FMU back ends ([`crate::export`]) read of a compiled system.
pub use system::ExportView;
pub use system::{CausalReport, EnergyColumns, LoopInfo, StrokeInfo, System, TapeSizes};

use crate::causality::{self, CausalBond, CausalNode, EffortSetter, NodeKind, RPreference};
use crate::expr::{Pool, Var, E};
use crate::graph::{ElementKind, Model, RLaw, StorageLaw, SymId, SymbolKind};

pub use system::DEFAULT_NATIVE_AFTER;

/// Options of [`compile`].
#[derive(Clone, Debug, Default)]
pub struct CompileOptions {
    /// Add the energy columns (stored energy, power in, power dissipated, their
    /// integrals and the balance residual) as outputs, and two quadrature states.
    pub energy: bool,
    /// Inputs for linearisation: names of source elements (their effort or flow gets an
    /// additive input u_k), signal blocks (their output gets u_k) or parameters.
    pub inputs: Vec<String>,
    /// Evaluate the equations with the tape interpreter instead of native code
    /// (Cranelift, feature `jit`). The results are the same; native code is several times
    /// faster to evaluate and costs a few milliseconds to generate. Also set by the
    /// environment variable `POWERBOND_INTERPRET=1`.
    pub interpret: bool,
    /// Tiered evaluation: after how many evaluations each tape compiles itself to native
    /// code. `None`: the measured default ([`DEFAULT_NATIVE_AFTER`]), or the environment
    /// variable `POWERBOND_NATIVE_AFTER=N` when set; `Some(0)`: every tape with the model;
    /// `Some(usize::MAX)`: never (as `interpret`). The results are the same whatever the
    /// threshold.
    pub native_after: Option<usize>,
    /// Stop with [`CompileError::WallClockLimit`] once this wall-clock deadline has
    /// passed (the CLI's `--wall-clock-limit`, which counts compilation too); checked
    /// between the stages and inside the long loops. `None`: no limit.
    pub deadline: Option<Deadline>,
}

/// Compile a model into a [`System`].
pub fn compile(model: &Model, opts: &CompileOptions) -> Result<System, CompileError> {
    let mut pool = model.pool.clone();
    let param_values: Vec<f64> = model.params.iter().map(|p| p.value).collect();
    // ---- causality
    let mut nodes: Vec<CausalNode> = model
        .elements
        .iter()
        .map(|e| CausalNode {
            name: match e.kind.field() {
                Some(_) => format!("{}.p1", e.name),
                None => e.name.clone(),
            },
            kind: match &e.kind {
                ElementKind::Se(_) => NodeKind::Se,
                ElementKind::Sf(_) => NodeKind::Sf,
                ElementKind::C(_) | ElementKind::CField(_) => NodeKind::C,
                ElementKind::I(_) | ElementKind::IField(_) => NodeKind::I,
                ElementKind::R(_) => NodeKind::R,
                ElementKind::TF(_) => NodeKind::TF,
                ElementKind::GY(_) => NodeKind::GY,
                ElementKind::Zero => NodeKind::Zero,
                ElementKind::One => NodeKind::One,
            },
            r_preference: match &e.kind {
                ElementKind::R(RLaw::EffortOfFlow(_)) => RPreference::SetsEffort,
                ElementKind::R(RLaw::FlowOfEffort(_)) => RPreference::SetsFlow,
                ElementKind::R(RLaw::Linear(r)) => {
                    regular::linear_r_preference(&pool, *r, &param_values)
                }
                _ => RPreference::None,
            },
        })
        .collect();
    // Port k > 1 of a storage field is a causal node of its own, a one-port C or I: each
    // port's causality is chosen like a one-port storage's (port 1 is the element's node).
    let ports = fields::port_nodes(model, &mut nodes);
    let bonds: Vec<CausalBond> = model
        .bonds
        .iter()
        .map(|b| CausalBond {
            name: b.name.clone(),
            from: ports.node(b.from, b.from_port),
            to: ports.node(b.to, b.to_port),
        })
        .collect();
    let deadline = opts.deadline.as_ref();
    deadline::tick(deadline, 0, 1, "assigning causality")?;
    let mut caus = causality::assign(&nodes, &bonds).map_err(|error| CompileError::Causality {
        loc: decl_loc(model, &causality_names(&error)),
        error: Box::new(error),
    })?;
    fields::fold_port_nodes(model, &ports, &mut caus)?;
    // Does element `el` set the effort of bond `b`?
    let sets_effort = |b: usize, el: usize| -> bool {
        let bond = &model.bonds[b];
        match caus.effort_setter[b] {
            EffortSetter::From => bond.from == el,
            EffortSetter::To => bond.to == el,
        }
    };

    let n_sym = model.symbols.len();
    let mut defs: Vec<Option<E>> = vec![None; n_sym];
    let mut deriv_unknowns: Vec<DerivUnknown> = Vec::new();
    let mut states: Vec<StateDef> = Vec::new();
    let usym = |pool: &mut Pool, s: SymId| pool.var(Var::Unknown(s));

    let bond_lists = model.bond_lists();
    let mut owner: Vec<Option<usize>> = vec![None; n_sym];
    for (el, e) in model.elements.iter().enumerate() {
        let bl = &bond_lists[el];
        let du_start = deriv_unknowns.len();
        deadline::tick(deadline, el, 1024, "writing the element laws")?;
        match &e.kind {
            ElementKind::Se(v) => {
                let (b, _) = bl[0];
                defs[model.bonds[b].e as usize] = Some(*v);
            }
            ElementKind::Sf(v) => {
                let (b, _) = bl[0];
                defs[model.bonds[b].f as usize] = Some(*v);
            }
            ElementKind::C(law) | ElementKind::I(law) => {
                let is_c = matches!(e.kind, ElementKind::C(_));
                let (b, _) = bl[0];
                let bond = &model.bonds[b];
                let s = model.sign_into(b, el);
                let stored = e.stored.ok_or_else(|| {
                    CompileError::Internal(format!("storage {} has no stored symbol", e.name))
                })?;
                let integral = sets_effort(b, el) == is_c;
                let sign = pool.c(s);
                let e_b = usym(&mut pool, bond.e);
                let f_b = usym(&mut pool, bond.f);
                let f_local = pool.mul(sign, f_b);
                let st = usym(&mut pool, stored);
                let quantity = if is_c { "C" } else { "I" };
                match law {
                    StorageLaw::Linear(p) => {
                        let l = match (is_c, integral) {
                            (true, true) => "e = q / C",
                            (false, true) => "f = p / I",
                            (true, false) => "the eliminated row f / C = de/dt",
                            (false, false) => "the eliminated row e / I = df/dt",
                        };
                        regular::nonzero_divisor(
                            model,
                            &pool,
                            *p,
                            &param_values,
                            &e.name,
                            quantity,
                            l,
                        )?;
                    }
                    StorageLaw::CoenergyState(cap) if integral => {
                        let l = if is_c {
                            "de/dt = f / C"
                        } else {
                            "df/dt = e / I"
                        };
                        regular::nonzero_divisor(
                            model,
                            &pool,
                            *cap,
                            &param_values,
                            &e.name,
                            quantity,
                            l,
                        )?;
                    }
                    _ => {}
                }
                if integral {
                    let idx = states.len() as u32;
                    let xv = pool.var(Var::State(idx));
                    defs[stored as usize] = Some(xv);
                    let name = model.symbols[stored as usize].name.clone();
                    pool.set_name(Var::State(idx), name.clone());
                    // output of the element: C -> effort, I -> local flow
                    let (out_sym, deriv) = match law {
                        StorageLaw::Linear(p) => {
                            let o = pool.div(st, *p);
                            (o, if is_c { f_local } else { e_b })
                        }
                        StorageLaw::Nonlinear(l) => (*l, if is_c { f_local } else { e_b }),
                        StorageLaw::CoenergyState(cap) => {
                            let inflow = if is_c { f_local } else { e_b };
                            (st, pool.div(inflow, *cap))
                        }
                    };
                    if is_c {
                        defs[bond.e as usize] = Some(out_sym);
                    } else {
                        // f_b = s * f_local
                        defs[bond.f as usize] = Some(pool.mul(sign, out_sym));
                    }
                    let initial = e.initial.unwrap_or_else(|| pool.c(0.0));
                    // nominal magnitude: (effort or flow nominal) / |d out / d state|; an
                    // element of no known domain uses 1
                    let co = e.domains.first().copied().flatten().map_or(1.0, |d| {
                        let (en, fl) = model.sim.nominal.of(d);
                        if is_c {
                            en
                        } else {
                            fl
                        }
                    });
                    states.push(StateDef {
                        name,
                        initial,
                        deriv,
                        nominal_of: Some((out_sym, co)),
                    });
                } else {
                    // C: receives effort e_b, outputs f_local = C de/dt -> unknown f_b.
                    // I: receives f_local, outputs e_b = I df_local/dt -> unknown e_b.
                    let (unknown, input) = if is_c {
                        (bond.f, e_b)
                    } else {
                        (bond.e, f_local)
                    };
                    let du = derivative::storage(
                        model,
                        &mut pool,
                        &mut defs,
                        derivative::Eliminated {
                            el,
                            law,
                            stored,
                            unknown,
                            input,
                            out_sign: if is_c { s } else { 1.0 },
                        },
                    )?;
                    deriv_unknowns.push(du);
                }
            }
            ElementKind::CField(f) | ElementKind::IField(f) => {
                let is_c = matches!(e.kind, ElementKind::CField(_));
                fields::field_laws(model, &mut pool, el, f, is_c, bl, &mut defs, &mut states)?;
            }
            ElementKind::R(law) => {
                let (b, _) = bl[0];
                let bond = &model.bonds[b];
                let s = model.sign_into(b, el);
                let sign = pool.c(s);
                let e_b = usym(&mut pool, bond.e);
                let f_b = usym(&mut pool, bond.f);
                let f_local = pool.mul(sign, f_b);
                let r_sets_effort = sets_effort(b, el);
                match (law, r_sets_effort) {
                    (RLaw::Linear(r), true) => defs[bond.e as usize] = Some(pool.mul(*r, f_local)),
                    (RLaw::Linear(r), false) => {
                        if !pool.depends_on(*r, |v| !matches!(v, Var::Param(_))) {
                            let value = regular::value_at_params(&pool, *r, &param_values);
                            if value.is_finite() && value.abs() < f64::MIN_POSITIVE {
                                return Err(CompileError::ZeroResistance {
                                    element: e.name.clone(),
                                    value,
                                    loc: decl_loc(model, &[&e.name]),
                                });
                            }
                        }
                        let fl = pool.div(e_b, *r);
                        defs[bond.f as usize] = Some(pool.mul(sign, fl));
                    }
                    (RLaw::EffortOfFlow(l), true) => defs[bond.e as usize] = Some(*l),
                    (RLaw::FlowOfEffort(l), false) => {
                        defs[bond.f as usize] = Some(pool.mul(sign, *l))
                    }
                    // The law is written in the other form: the output is an unknown
                    // with an implicit equation law(output) = input.
                    (RLaw::EffortOfFlow(l), false) => {
                        // e = l(f): unknown f_b with residual e_b - l(f_b)
                        let res = pool.sub(e_b, *l);
                        implicit_def(&mut defs, bond.f, f_b, res, &mut pool);
                    }
                    (RLaw::FlowOfEffort(l), true) => {
                        // f_local = l(e): unknown e_b with residual f_local - l(e_b)
                        let res = pool.sub(f_local, *l);
                        implicit_def(&mut defs, bond.e, e_b, res, &mut pool);
                    }
                }
            }
            ElementKind::TF(n) | ElementKind::GY(n) => {
                let is_tf = matches!(e.kind, ElementKind::TF(_));
                let (mut b1, mut b2) = (usize::MAX, usize::MAX);
                for &(b, p) in bl {
                    if p == 0 {
                        b1 = b
                    } else {
                        b2 = b
                    }
                }
                if b1 == usize::MAX || b2 == usize::MAX {
                    return Err(CompileError::Internal(format!(
                        "two-port {} lacks a port",
                        e.name
                    )));
                }
                let (bd1, bd2) = (&model.bonds[b1], &model.bonds[b2]);
                // local: f1 flows into port 1, f2 out of port 2
                let s1 = if bd1.to == el { 1.0 } else { -1.0 };
                let s2 = if bd2.from == el { 1.0 } else { -1.0 };
                let (e1, f1b, e2, f2b) = (
                    usym(&mut pool, bd1.e),
                    usym(&mut pool, bd1.f),
                    usym(&mut pool, bd2.e),
                    usym(&mut pool, bd2.f),
                );
                let c1 = pool.c(s1);
                let c2 = pool.c(s2);
                let f1 = pool.mul(c1, f1b);
                let f2 = pool.mul(c2, f2b);
                // the forms that divide by the ratio (TF: e2 = e1 / n; GY: f = e / r)
                if !sets_effort(b1, el) {
                    let law = if is_tf {
                        "e2 = e1 / n, f1 = f2 / n"
                    } else {
                        "f2 = e1 / r, f1 = e2 / r"
                    };
                    regular::nonzero_divisor(
                        model,
                        &pool,
                        *n,
                        &param_values,
                        &e.name,
                        "the ratio",
                        law,
                    )?;
                }
                if is_tf {
                    // e1 = n e2, f2 = n f1
                    if sets_effort(b1, el) {
                        defs[bd1.e as usize] = Some(pool.mul(*n, e2));
                        let nf1 = pool.mul(*n, f1);
                        defs[bd2.f as usize] = Some(pool.mul(c2, nf1));
                    } else {
                        defs[bd2.e as usize] = Some(pool.div(e1, *n));
                        let f2n = pool.div(f2, *n);
                        defs[bd1.f as usize] = Some(pool.mul(c1, f2n));
                    }
                } else {
                    // e1 = r f2, e2 = r f1
                    if sets_effort(b1, el) {
                        defs[bd1.e as usize] = Some(pool.mul(*n, f2));
                        defs[bd2.e as usize] = Some(pool.mul(*n, f1));
                    } else {
                        let a = pool.div(e1, *n);
                        defs[bd2.f as usize] = Some(pool.mul(c2, a));
                        let b = pool.div(e2, *n);
                        defs[bd1.f as usize] = Some(pool.mul(c1, b));
                    }
                }
            }
            ElementKind::Zero | ElementKind::One => {
                let zero = matches!(e.kind, ElementKind::Zero);
                // The strong bond: 0: the neighbour sets the effort; 1: the junction sets it.
                let strong = bl
                    .iter()
                    .map(|&(b, _)| b)
                    .find(|&b| sets_effort(b, el) != zero)
                    .ok_or_else(|| {
                        CompileError::Internal(format!("junction {} has no strong bond", e.name))
                    })?;
                let s_strong = model.sign_into(strong, el);
                let mut sum = pool.c(0.0);
                for &(b, _) in bl {
                    if b == strong {
                        continue;
                    }
                    let bond = &model.bonds[b];
                    let sk = model.sign_into(b, el);
                    let (common_sym, other) = if zero {
                        (model.bonds[strong].e, bond.f)
                    } else {
                        (model.bonds[strong].f, bond.e)
                    };
                    let common = usym(&mut pool, common_sym);
                    if zero {
                        defs[bond.e as usize] = Some(common);
                    } else {
                        defs[bond.f as usize] = Some(common);
                    }
                    let v = usym(&mut pool, other);
                    let c = pool.c(sk);
                    let t = pool.mul(c, v);
                    sum = pool.add(sum, t);
                }
                // s_strong x_strong + sum = 0
                let c = pool.c(-s_strong);
                let v = pool.mul(c, sum);
                let target = if zero {
                    model.bonds[strong].f
                } else {
                    model.bonds[strong].e
                };
                defs[target as usize] = Some(v);
            }
        }
        // every symbol defined by this element's law is owned by it (for messages): an
        // element's law defines only its bonds' efforts and flows and its stored
        // quantity, so only those are looked at (a scan of every symbol per element made
        // this quadratic in the model size)
        let own = bl
            .iter()
            .flat_map(|&(b, _)| [model.bonds[b].e, model.bonds[b].f])
            .chain(e.stored)
            .chain(
                e.kind
                    .field()
                    .map_or(&[][..], |f| &f.stored[..])
                    .iter()
                    .copied(),
            );
        for k in own {
            if defs[k as usize].is_some() && owner[k as usize].is_none() {
                owner[k as usize] = Some(el);
            }
        }
        for du in &deriv_unknowns[du_start..] {
            owner[du.sym as usize].get_or_insert(el);
        }
    }
    // Signals and block states.
    for s in &model.signals {
        defs[s.sym as usize] = Some(s.def);
    }
    for bs in &model.block_states {
        let idx = states.len() as u32;
        let xv = pool.var(Var::State(idx));
        let name = model.symbols[bs.sym as usize].name.clone();
        pool.set_name(Var::State(idx), name.clone());
        defs[bs.sym as usize] = Some(xv);
        states.push(StateDef {
            name,
            initial: bs.initial,
            deriv: bs.deriv,
            nominal_of: None,
        });
    }
    for du in &deriv_unknowns {
        defs[du.sym as usize] = None; // an unknown, solved below
    }
    // Linearisation inputs.
    let mut input_vars = Vec::new();
    for (k, name) in opts.inputs.iter().enumerate() {
        let u = pool.var(Var::Input(k as u32));
        pool.set_name(Var::Input(k as u32), format!("u_{name}"));
        let target = if let Some(el) = model.element_index(name) {
            let e = &model.elements[el];
            let (b, _) = model.bonds_of(el)[0];
            match e.kind {
                ElementKind::Se(_) => Some(model.bonds[b].e),
                ElementKind::Sf(_) => Some(model.bonds[b].f),
                _ => None,
            }
        } else {
            model
                .signals
                .iter()
                .find(|s| s.block == *name)
                .map(|s| s.sym)
        };
        if let Some(sym) = target {
            let d = defs[sym as usize]
                .ok_or_else(|| CompileError::Internal(format!("input {name} has no definition")))?;
            defs[sym as usize] = Some(pool.add(d, u));
            input_vars.push((name.clone(), Var::Input(k as u32)));
        } else if let Some(i) = model.param_index(name) {
            input_vars.push((name.clone(), Var::Param(i as u32)));
        } else {
            let mut known: Vec<String> = model
                .elements
                .iter()
                .filter(|e| matches!(e.kind, ElementKind::Se(_) | ElementKind::Sf(_)))
                .map(|e| e.name.clone())
                .collect();
            known.extend(model.signals.iter().map(|s| s.block.clone()));
            let params: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
            let sources = if known.is_empty() {
                "no sources or signals".to_string()
            } else {
                format!("sources and signals {}", known.join(", "))
            };
            let params = if params.is_empty() {
                "no parameters".to_string()
            } else {
                format!("parameters {}", params.join(", "))
            };
            return Err(CompileError::UnknownInput {
                name: name.clone(),
                known: format!("{sources}; {params}"),
            });
        }
    }
    // Every symbol must now have a definition, except derivative unknowns.
    let mut is_deriv = vec![false; n_sym];
    for u in &deriv_unknowns {
        is_deriv[u.sym as usize] = true;
    }
    for (k, d) in defs.iter().enumerate() {
        if d.is_none() && !is_deriv[k] {
            return Err(CompileError::Internal(format!(
                "symbol {} has no defining equation after causality",
                model.symbols[k].name
            )));
        }
    }

    let defs_copy = defs.clone();
    deadline::tick(deadline, 0, 1, "resolving the equations")?;
    let mut res = resolve::Resolver::new(model, &mut pool, defs, &deriv_unknowns);
    res.deadline = opts.deadline;
    res.run()?;
    let resolved = res.finish(&states, &deriv_unknowns)?;
    let mismatches = eliminated_initials(
        model,
        &pool,
        &states,
        &resolved.sym,
        &deriv_unknowns,
        &param_values,
    );
    let diag = diagnostics(model, &mut pool, &states, &resolved.sym, &defs_copy, &owner);
    deadline::tick(deadline, 0, 1, "building the evaluation code")?;
    let mut sys = system::build(model, pool, &caus, states, resolved, &deriv_unknowns, opts)?;
    deadline::tick(deadline, 0, 1, "building the evaluation code")?;
    sys.input_vars = input_vars;
    sys.diag = diag;
    sys.initial_mismatches = mismatches;
    singular::check_initial(&sys, model, model.sim.t_start)?;
    Ok(sys)
}

/// An element in derivative causality has no state: its stored quantity follows from the
/// integral states. When the file gives it an initial value, that value must agree with
/// the one the initial states imply (to 1e-9 relative); every disagreement is returned
/// (and reported as a warning by the simulation), else the file's value would be dropped
/// without a word.
fn eliminated_initials(
    model: &Model,
    pool: &Pool,
    states: &[StateDef],
    sym: &[E],
    deriv: &[DerivUnknown],
    params: &[f64],
) -> Vec<InitialMismatch> {
    let mut out = Vec::new();
    if deriv.is_empty() {
        return out;
    }
    let x0: Vec<f64> = states
        .iter()
        .map(|s| regular::value_at_params(pool, s.initial, params))
        .collect();
    let t0 = model.sim.t_start;
    let at = |v: Var| match v {
        Var::Time => t0,
        Var::State(i) => x0.get(i as usize).copied().unwrap_or(f64::NAN),
        Var::Param(i) => params.get(i as usize).copied().unwrap_or(f64::NAN),
        Var::Input(_) => 0.0,
        Var::Unknown(_) | Var::Loop(_) => f64::NAN,
    };
    for d in deriv {
        let e = &model.elements[d.element];
        let (Some(init), Some(stored)) = (e.initial, e.stored) else {
            continue;
        };
        let given = regular::value_at_params(pool, init, params);
        let Some(&expr) = sym.get(stored as usize) else {
            continue;
        };
        let used = pool.eval(expr, &at);
        if let (false, Some(m)) = (
            used.is_finite(),
            derivative::nonlinear_initial(model, pool, d, given, sym, &at),
        ) {
            // a nonlinear law: q is a root found at run time; compare the efforts
            out.extend(m);
            continue;
        }
        if !(given.is_finite() && used.is_finite()) {
            continue;
        }
        let scale = given.abs().max(used.abs());
        if (given - used).abs() > 1e-9 * scale {
            let mut partners: Vec<String> = pool
                .state_deps(expr)
                .into_iter()
                .filter_map(|i| states.get(i as usize).map(|s| s.name.clone()))
                .collect();
            partners.sort();
            let partners = if partners.is_empty() {
                "the sources".to_string()
            } else {
                partners.join(", ")
            };
            out.push(InitialMismatch {
                element: e.name.clone(),
                quantity: model.symbols[stored as usize].name.clone(),
                given,
                used,
                partners,
            });
        }
    }
    out
}

/// An element in derivative causality whose initial value, given in the model, differs
/// from the value its integral partners' initial states imply. It has no state of its
/// own, so the given value cannot be used: [`System::initial_mismatches`] lists these,
/// and a simulation reports each as a warning (`initial_value`).
#[derive(Clone, Debug, PartialEq)]
pub struct InitialMismatch {
    /// Element name.
    pub element: String,
    /// Its stored quantity (`C2.q`, `M2.p`).
    pub quantity: String,
    /// The initial value given (its q or p, SI units).
    pub given: f64,
    /// The value used: implied by the initial states of `partners`.
    pub used: f64,
    /// The states (or "the sources") that imply it.
    pub partners: String,
}

impl std::fmt::Display for InitialMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "element '{}' is in derivative causality (no state of its own): the model gives {} = {} initially, but the initial states of {} imply {} = {}, which is used (give the consistent value or leave it out)",
            self.element,
            self.quantity,
            crate::solve::fmt_time(self.given),
            self.partners,
            self.quantity,
            crate::solve::fmt_time(self.used)
        )
    }
}

/// What [`System::explain_non_finite`] needs of every symbol: its resolved value, the
/// element (or block) whose law defines it and that law's direct inputs.
fn diagnostics(
    model: &Model,
    pool: &mut Pool,
    states: &[StateDef],
    sym: &[E],
    defs: &[Option<E>],
    owner: &[Option<usize>],
) -> Vec<system::DiagSym> {
    let mut out = Vec::with_capacity(sym.len());
    for (k, &value) in sym.iter().enumerate() {
        let s = &model.symbols[k];
        let owner_name = match (owner.get(k).copied().flatten(), &s.kind) {
            (Some(el), _) => format!("element '{}'", model.elements[el].name),
            (None, SymbolKind::Signal(b)) => format!(
                "signal block '{}'",
                model
                    .signals
                    .get(*b)
                    .map_or(s.name.as_str(), |x| x.block.as_str())
            ),
            (None, _) => format!("'{}'", s.name),
        };
        let mut inputs = Vec::new();
        let mut params = Vec::new();
        let def = defs.get(k).copied().flatten();
        if let Some(d) = def {
            for v in pool.vars_of(&[d]) {
                match v {
                    Var::Unknown(j) if j as usize != k => {
                        if let Some(&e) = sym.get(j as usize) {
                            inputs.push((model.symbols[j as usize].name.clone(), e));
                        }
                    }
                    Var::State(i) => {
                        if let Some(st) = states.get(i as usize) {
                            inputs.push((st.name.clone(), pool.var(v)));
                        }
                    }
                    Var::Time => inputs.push(("t".into(), pool.var(v))),
                    Var::Param(i) => params.push(i),
                    _ => {}
                }
            }
        }
        out.push(system::DiagSym {
            name: s.name.clone(),
            owner: owner_name,
            value,
            inputs,
            params,
            eliminated: def.is_none(),
        });
    }
    out
}

/// An implicit definition: the symbol is an unknown of a 1x1 loop with this residual.
fn implicit_def(defs: &mut [Option<E>], sym: SymId, var: E, residual: E, pool: &mut Pool) {
    // sym = sym + residual  (fixed point form; the loop solver sees the cycle and solves
    // residual = 0 for sym exactly when it is linear)
    defs[sym as usize] = Some(pool.add(var, residual));
}

/// A state of the compiled system.
#[derive(Clone, Debug)]
pub(crate) struct StateDef {
    pub name: String,
    pub initial: E,
    /// Derivative in terms of symbols.
    pub deriv: E,
    /// For a storage element: its output (C: effort, I: flow) in symbols and the nominal
    /// magnitude of that output; the state's nominal is `co / |d output / d state|`.
    /// `None`: nominal 1 (signal blocks, energy integrals).
    pub nominal_of: Option<(E, f64)>,
}

/// The unknown output of a storage element in derivative causality.
#[derive(Clone, Debug)]
pub(crate) struct DerivUnknown {
    /// The unknown symbol (C: bond flow; I: bond effort).
    pub sym: SymId,
    /// What the element receives (C: effort; I: local flow), in symbols.
    pub input: E,
    /// Its parameter (C or I), in symbols: the incremental capacitance dq/de (inertance
    /// dp/df) of a nonlinear law, a function of the element's stored quantity.
    pub param: E,
    /// sym = out_sign * param * d(input)/dt.
    pub out_sign: f64,
    /// Element index.
    pub element: usize,
}
