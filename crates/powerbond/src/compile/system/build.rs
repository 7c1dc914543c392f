//! Building a [`System`] from a model after causality: the state equations, outputs,
//! Jacobian, events and energy, compiled to tapes.

use super::*;

/// Gauss-Legendre nodes and weights on [0, 1] (8 points).
const GL8: [(f64, f64); 8] = [
    (0.019855071751231856, 0.05061426814518813),
    (0.10166676129318664, 0.11119051722668724),
    (0.2372337950418355, 0.15685332293894363),
    (0.4082826787521751, 0.181341891689181),
    (0.591717321247825, 0.181341891689181),
    (0.7627662049581645, 0.15685332293894363),
    (0.8983332387068134, 0.11119051722668724),
    (0.9801449282487681, 0.05061426814518813),
];

/// integral_0^x law(s) ds where `law` is an expression of the variable `v` (which takes
/// the value s), by 8-point Gauss-Legendre.
fn integral(pool: &mut Pool, law: E, v: Var, x: E) -> E {
    let mut acc = pool.c(0.0);
    for (node, w) in GL8 {
        let c = pool.c(node);
        let s = pool.mul(c, x);
        let val = pool.replace(law, v, s);
        let wc = pool.c(w);
        let t = pool.mul(wc, val);
        acc = pool.add(acc, t);
    }
    pool.mul(acc, x)
}

pub(crate) fn build(
    model: &Model,
    mut pool: Pool,
    caus: &CausalityResult,
    mut states: Vec<StateDef>,
    resolved: ResolvedModel,
    _deriv: &[DerivUnknown],
    opts: &CompileOptions,
) -> Result<System, CompileError> {
    let ResolvedModel {
        sym,
        mut derivs,
        loops,
        newton,
    } = resolved;
    let subst_syms = |pool: &mut Pool, e: E| -> E {
        pool.subst(&[e], &mut |_, v| match v {
            Var::Unknown(k) => sym.get(k as usize).copied(),
            _ => None,
        })[0]
    };

    // ---- energy
    let mut stored_terms = Vec::new();
    let mut p_in_terms = Vec::new();
    let mut p_diss_terms = Vec::new();
    let bond_lists = model.bond_lists();
    for (el, e) in model.elements.iter().enumerate() {
        let bl = &bond_lists[el];
        let Some(&(b, _)) = bl.first() else { continue };
        let bond = &model.bonds[b];
        let s = model.sign_into(b, el);
        let eb = sym[bond.e as usize];
        let fb = sym[bond.f as usize];
        let pin = pool.mul(eb, fb);
        let sc = pool.c(s);
        let p_into = pool.mul(sc, pin);
        match &e.kind {
            ElementKind::Se(_) | ElementKind::Sf(_) => p_in_terms.push(pool.neg(p_into)),
            ElementKind::R(_) => p_diss_terms.push(p_into),
            ElementKind::CField(f) | ElementKind::IField(f) => {
                // H itself, in the states
                let h = subst_syms(&mut pool, f.energy);
                stored_terms.push(h);
            }
            ElementKind::C(law) | ElementKind::I(law) => {
                let Some(st) = e.stored else { continue };
                let x = sym[st as usize];
                let half = pool.c(0.5);
                let energy = match law {
                    StorageLaw::Linear(p) => {
                        // q^2 / (2 C) (also right in derivative causality: q = C e)
                        let x2 = pool.mul(x, x);
                        let t = pool.div(x2, *p);
                        pool.mul(half, t)
                    }
                    StorageLaw::Nonlinear(l) => {
                        // integral_0^q law(s) ds, law in terms of the stored symbol (in
                        // derivative causality too: q is then the root of law(q) = e)
                        let l = pool.subst(&[*l], &mut |_, v| match v {
                            Var::Unknown(k) if k == st => None,
                            Var::Unknown(k) => sym.get(k as usize).copied(),
                            _ => None,
                        })[0];
                        integral(&mut pool, l, Var::Unknown(st), x)
                    }
                    StorageLaw::CoenergyState(cap) => {
                        // integral_0^e s C(s) ds (state-function part)
                        let s_var = pool.var(Var::Unknown(st));
                        let cap = pool.subst(&[*cap], &mut |_, v| match v {
                            Var::Unknown(k) if k == st => None,
                            Var::Unknown(k) => sym.get(k as usize).copied(),
                            _ => None,
                        })[0];
                        let integrand = pool.mul(s_var, cap);
                        integral(&mut pool, integrand, Var::Unknown(st), x)
                    }
                };
                stored_terms.push(energy);
            }
            _ => {}
        }
    }
    let stored_energy = pool.sum(&stored_terms);
    let p_in = pool.sum(&p_in_terms);
    let p_diss = pool.sum(&p_diss_terms);

    // ---- outputs
    let mut output_names = Vec::new();
    let mut outputs = Vec::new();
    if model.outputs.is_empty() {
        for (i, s) in states.iter().enumerate() {
            output_names.push(s.name.clone());
            outputs.push(pool.var(Var::State(i as u32)));
        }
    } else {
        for o in &model.outputs {
            output_names.push(o.name.clone());
            outputs.push(subst_syms(&mut pool, o.expr));
        }
    }
    let mut energy = None;
    if opts.energy {
        let n = states.len() as u32;
        for (k, (name, d)) in [("E_in", p_in), ("E_diss", p_diss)].into_iter().enumerate() {
            pool.set_name(Var::State(n + k as u32), name);
            let zero = pool.c(0.0);
            states.push(StateDef {
                name: name.into(),
                initial: zero,
                deriv: d,
                nominal_of: None,
            });
            derivs.push(d);
        }
        let base = outputs.len();
        let e_in = pool.var(Var::State(n));
        let e_diss = pool.var(Var::State(n + 1));
        // residual = E_stored - E_stored(0) - E_in + E_diss; E_stored(0) is a parameter-
        // and initial-state constant computed per run, stored as an extra output offset.
        let a = pool.sub(stored_energy, e_in);
        let resid = pool.add(a, e_diss);
        for (name, e) in [
            ("E_stored", stored_energy),
            ("P_in", p_in),
            ("P_diss", p_diss),
            ("E_in", e_in),
            ("E_diss", e_diss),
            ("E_residual", resid),
        ] {
            output_names.push(name.into());
            outputs.push(e);
        }
        energy = Some(EnergyColumns {
            stored: base,
            p_in: base + 1,
            p_diss: base + 2,
            e_in: base + 3,
            e_diss: base + 4,
            residual: base + 5,
        });
    }

    let output_units =
        crate::compile::output_units::output_units(model, &output_names, opts.energy);

    // ---- check: every right-hand side only uses states, time, parameters
    for (i, d) in derivs.iter().enumerate() {
        if pool.depends_on(*d, |v| matches!(v, Var::Unknown(_))) {
            return Err(CompileError::Internal(format!(
                "derivative of {} still refers to an unresolved quantity",
                states[i].name
            )));
        }
    }

    // ---- nominal magnitudes: an override by name, or co / |d output / d state|
    let mut nominal = Vec::with_capacity(states.len());
    for (i, st) in states.iter().enumerate() {
        let given = model
            .sim
            .nominal
            .states
            .iter()
            .rev()
            .find(|(n, _, _)| *n == st.name);
        nominal.push(match (given, st.nominal_of) {
            (Some(&(_, v, _)), _) => Nominal::Given(v),
            (None, Some((out, co))) => {
                let o = subst_syms(&mut pool, out);
                if pool.depends_on(o, |v| matches!(v, Var::Unknown(_))) {
                    Nominal::Unit
                } else {
                    Nominal::Slope(pool.diff(o, Var::State(i as u32)), co)
                }
            }
            (None, None) => Nominal::Unit,
        });
    }

    // ---- Jacobian (exact, sparse): column by column, each column over the rows that
    // depend on its state, in one pass over their shared expressions (a derivative per
    // entry walked a shared subexpression once per entry: N^3 for a hub of N branches
    // whose rows all hold one loop solution; docs/performance.md, "Scaling with model
    // size"). The entries are the same expressions either way.
    let n = states.len();
    let mut entries = jacobian_entries(&mut pool, &derivs, n);
    // Nonlinear loops: the chain rule adds entries (rows fed by loop unknowns) x
    // (states the loop residuals depend on).
    let loop_solver = if newton.is_empty() {
        None
    } else {
        let mut residuals = Vec::new();
        let mut names = Vec::new();
        let mut elements = Vec::new();
        for l in &newton {
            residuals.extend_from_slice(&l.residuals);
            names.extend(l.names.iter().cloned());
            elements.extend(l.elements.iter().cloned());
        }
        elements.sort();
        elements.dedup();
        let ls = crate::compile::newton::LoopSolver::new(
            &mut pool, &residuals, &derivs, n, names, elements,
        )
        .map_err(CompileError::Internal)?;
        let zero = pool.c(0.0);
        let present: crate::expr::FxHashSet<(usize, usize)> =
            entries.iter().map(|&(a, b, _)| (a, b)).collect();
        for i in ls.z_rows() {
            for j in ls.x_columns() {
                if !present.contains(&(i, j)) {
                    entries.push((i, j, zero));
                }
            }
        }
        Some(ls)
    };
    entries.sort_by_key(|&(i, j, _)| (j, i));
    let jac_pattern: Vec<(usize, usize)> = entries.iter().map(|&(i, j, _)| (i, j)).collect();
    let jac: Vec<E> = entries.iter().map(|&(_, _, e)| e).collect();

    // ---- events: switching functions of the right-hand side
    let mut roots = Vec::new();
    let mut time_event_exprs = Vec::new();
    for s in pool.switching_functions(&derivs) {
        let only_time = !pool.depends_on(s, |v| matches!(v, Var::State(_) | Var::Input(_)));
        if only_time {
            let ds = pool.diff(s, Var::Time);
            if !pool.depends_on(ds, |v| matches!(v, Var::Time)) && !pool.is_const(ds, 0.0) {
                // affine in t: t* = t - s/s'
                let t = pool.time();
                let q = pool.div(s, ds);
                let te = pool.sub(t, q);
                let zero = pool.c(0.0);
                let te = pool.replace(te, Var::Time, zero);
                time_event_exprs.push(te);
                continue;
            }
            if pool.is_const(ds, 0.0) {
                continue; // parameter-only: never changes sign during a run
            }
        }
        roots.push(s);
    }

    let rhs_tape = Tape::new(&pool, &derivs).map_err(|e| CompileError::Internal(e.to_string()))?;
    let jac_tape = Tape::new(&pool, &jac).map_err(|e| CompileError::Internal(e.to_string()))?;
    let out_tape = Tape::new(&pool, &outputs).map_err(|e| CompileError::Internal(e.to_string()))?;
    let energy_tape =
        Tape::new(&pool, &[stored_energy]).map_err(|e| CompileError::Internal(e.to_string()))?;
    // ---- monitors: quantity and limit of each, in their own tape (evaluated at output instants)
    let mut monitor_exprs = Vec::new();
    let mut monitors = Vec::new();
    for m in &model.monitors {
        let q = subst_syms(&mut pool, m.quantity);
        let l = subst_syms(&mut pool, m.limit);
        if pool.depends_on(q, |v| matches!(v, Var::Unknown(_)))
            || pool.depends_on(l, |v| matches!(v, Var::Unknown(_)))
        {
            continue; // refers to a quantity eliminated by causality: not monitored
        }
        monitor_exprs.push(q);
        monitor_exprs.push(l);
        monitors.push(MonitorInfo {
            name: m.name.clone(),
            kind: m.kind,
            message: m.message.clone(),
        });
    }
    let monitor_tape =
        Tape::new(&pool, &monitor_exprs).map_err(|e| CompileError::Internal(e.to_string()))?;
    let root_tape = Tape::new(&pool, &roots).map_err(|e| CompileError::Internal(e.to_string()))?;

    // ---- report
    let mut report = CausalReport {
        steps: caus.steps.clone(),
        loops,
        ..Default::default()
    };
    for (k, b) in model.bonds.iter().enumerate() {
        let (setter, receiver) = match caus.effort_setter[k] {
            EffortSetter::From => (b.from, b.to),
            EffortSetter::To => (b.to, b.from),
        };
        report.strokes.push(crate::compile::StrokeInfo {
            bond: b.name.clone(),
            from: model.elements[b.from].name.clone(),
            to: model.elements[b.to].name.clone(),
            stroke_at: model.elements[receiver].name.clone(),
            effort_by: model.elements[setter].name.clone(),
        });
    }
    for (i, s) in caus.storage.iter().enumerate() {
        match s {
            Some(StorageCausality::Integral) => {
                report.integral.push(model.elements[i].name.clone())
            }
            Some(StorageCausality::Derivative) => {
                report.derivative.push(model.elements[i].name.clone())
            }
            None => {}
        }
    }
    for &i in &caus.arbitrary {
        report.arbitrary.push(model.elements[i].name.clone());
    }
    let _ = RLaw::Linear;

    let params: Vec<f64> = model.params.iter().map(|p| p.value).collect();
    let mut sys = System {
        name: model.name.clone(),
        state_names: states.iter().map(|s| s.name.clone()).collect(),
        initial: states.iter().map(|s| s.initial).collect(),
        x0: vec![0.0; n],
        nominal,
        t_start: model.sim.t_start,
        param_names: model.params.iter().map(|p| p.name.clone()).collect(),
        derived: model.params.iter().map(|p| p.derived).collect(),
        params,
        rhs: derivs,
        jac_pattern,
        output_names,
        output_units,
        outputs,
        roots,
        time_event_exprs,
        energy,
        report,
        tapes: RefCell::new({
            let mut t = Tapes {
                rhs: rhs_tape,
                jac: jac_tape,
                out: out_tape,
                roots: root_tape,
                energy: energy_tape,
                monitors: monitor_tape,
                loops: loop_solver,
            };
            if let Some(after) = native_after(opts) {
                t.compile_native_after(after);
            }
            t
        }),
        input_vars: Vec::new(),
        diag: Vec::new(),
        initial_mismatches: Vec::new(),
        stored_energy0: 0.0,
        monitors,
        loop_residuals: newton.iter().flat_map(|l| l.residuals.clone()).collect(),
        loop_elements: {
            let mut e: Vec<String> = newton.iter().flat_map(|l| l.elements.clone()).collect();
            e.sort();
            e.dedup();
            e
        },
        pool,
    };
    sys.apply_params();
    if let Some(i) = sys.x0.iter().position(|v| !v.is_finite()) {
        let state = sys.state_names[i].clone();
        let el = state.rsplit_once('.').map_or(state.as_str(), |(e, _)| e);
        let loc = crate::compile::decl_loc(model, &[el, state.as_str()]);
        return Err(CompileError::NonFiniteInitial {
            state,
            value: sys.x0[i],
            loc,
        });
    }
    Ok(sys)
}

/// The structurally non-zero entries `(row, column, d derivs[row] / d x_column)` of the
/// Jacobian of `derivs` with respect to the `n` states. One [`Pool::diff_many`] per
/// column over the rows that depend on that state: the cost is the size of those rows'
/// expressions per column, so a shared subexpression (the solution of an algebraic loop
/// that every row uses) is differentiated once per column, not once per entry.
fn jacobian_entries(pool: &mut Pool, derivs: &[E], n: usize) -> Vec<(usize, usize, E)> {
    let mut rows_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, &f) in derivs.iter().enumerate() {
        for j in pool.state_deps(f) {
            if let Some(r) = rows_of.get_mut(j as usize) {
                r.push(i);
            }
        }
    }
    let mut entries = Vec::new();
    for (j, rows) in rows_of.iter().enumerate() {
        if rows.is_empty() {
            continue;
        }
        let roots: Vec<E> = rows.iter().map(|&i| derivs[i]).collect();
        let col = pool.diff_many(&roots, Var::State(j as u32));
        for (&i, d) in rows.iter().zip(col) {
            if !pool.is_const(d, 0.0) {
                entries.push((i, j, d));
            }
        }
    }
    entries
}

/// After how many evaluations the tapes compile to native code; `None`: never
/// ([`CompileOptions::interpret`], `POWERBOND_INTERPRET=1`, or a threshold of
/// `usize::MAX`).
fn native_after(opts: &CompileOptions) -> Option<usize> {
    let env_interpret = std::env::var_os("POWERBOND_INTERPRET").is_some_and(|v| v != "0");
    if opts.interpret || env_interpret {
        return None;
    }
    let after = opts.native_after.unwrap_or_else(|| {
        std::env::var("POWERBOND_NATIVE_AFTER")
            .ok()
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(super::DEFAULT_NATIVE_AFTER)
    });
    (after != usize::MAX).then_some(after)
}
