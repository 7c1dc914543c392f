//! Resolving symbols into expressions of states, time and parameters.

use super::sparse::{greedy_tears, solve_shared, GREEDY_AFTER};
use super::{decl_loc, elements_of_symbol, CompileError, DerivUnknown, StateDef};
use crate::compile::system::LoopInfo;
use crate::expr::{Pool, Var, E};
use crate::graph::{Model, SymbolKind};

/// Resolution state.
pub(crate) struct Resolver<'a> {
    model: &'a Model,
    pool: &'a mut Pool,
    defs: Vec<Option<E>>,
    resolved: Vec<Option<E>>,
    is_deriv: Vec<bool>,
    loops: Vec<LoopInfo>,
    newton: Vec<NewtonLoop>,
    /// The wall-clock deadline of the compilation, looked at between components.
    pub deadline: Option<super::Deadline>,
}

/// A nonlinear algebraic loop, solved by Newton at run time: residuals in the loop
/// unknowns `Var::Loop(first..first + n)`.
#[derive(Clone, Debug)]
pub(crate) struct NewtonLoop {
    /// Residuals (one per unknown), zero at the solution.
    pub residuals: Vec<E>,
    /// Names of the unknowns.
    pub names: Vec<String>,
    /// Elements on the loop.
    pub elements: Vec<String>,
}

/// The result of resolution.
pub(crate) struct ResolvedModel {
    /// Expression of every symbol.
    pub sym: Vec<E>,
    /// State derivatives.
    pub derivs: Vec<E>,
    /// Algebraic loops found and solved.
    pub loops: Vec<LoopInfo>,
    /// Nonlinear loops left to Newton at run time.
    pub newton: Vec<NewtonLoop>,
}

impl<'a> Resolver<'a> {
    pub fn new(
        model: &'a Model,
        pool: &'a mut Pool,
        defs: Vec<Option<E>>,
        deriv: &[DerivUnknown],
    ) -> Self {
        let n = defs.len();
        let mut is_deriv = vec![false; n];
        for d in deriv {
            is_deriv[d.sym as usize] = true;
        }
        Resolver {
            model,
            pool,
            defs,
            resolved: vec![None; n],
            is_deriv,
            loops: Vec::new(),
            newton: Vec::new(),
            deadline: None,
        }
    }

    fn deps(&self, s: usize) -> Vec<usize> {
        match self.defs[s] {
            Some(d) if !self.is_deriv[s] => self
                .pool
                .vars_of(&[d])
                .into_iter()
                .filter_map(|v| match v {
                    Var::Unknown(k) if !self.is_deriv[k as usize] => Some(k as usize),
                    _ => None,
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    /// Substitute resolved symbols into an expression.
    fn subst(&mut self, e: E) -> E {
        let resolved = &self.resolved;
        self.pool.subst(&[e], &mut |_, v| match v {
            Var::Unknown(k) => resolved[k as usize],
            _ => None,
        })[0]
    }

    /// Resolve every symbol, solving algebraic loops.
    pub fn run(&mut self) -> Result<(), CompileError> {
        let n = self.defs.len();
        for s in 0..n {
            if self.is_deriv[s] {
                let v = self.pool.var(Var::Unknown(s as u32));
                self.resolved[s] = Some(v);
            }
        }
        let adj: Vec<Vec<usize>> = (0..n).map(|s| self.deps(s)).collect();
        for (k, comp) in tarjan(&adj).into_iter().enumerate() {
            super::deadline::tick(self.deadline.as_ref(), k, 1024, "resolving the equations")?;
            let cyclic = comp.len() > 1 || adj[comp[0]].contains(&comp[0]);
            if !cyclic {
                let s = comp[0];
                if self.resolved[s].is_none() {
                    let d = self.defs[s].ok_or_else(|| {
                        CompileError::Internal(format!("no definition for {}", self.name(s)))
                    })?;
                    let r = self.subst(d);
                    self.resolved[s] = Some(r);
                }
                continue;
            }
            self.solve_loop(&comp, &adj)?;
        }
        Ok(())
    }

    fn name(&self, s: usize) -> String {
        self.model.symbols[s].name.clone()
    }

    fn solve_loop(&mut self, comp: &[usize], adj: &[Vec<usize>]) -> Result<(), CompileError> {
        if comp
            .iter()
            .all(|&s| matches!(self.model.symbols[s].kind, SymbolKind::Signal(_)))
        {
            let mut blocks: Vec<String> = comp.iter().map(|&s| self.name(s)).collect();
            blocks.sort();
            if let Some(first) = blocks.first().cloned() {
                blocks.push(first);
            }
            let loc = decl_loc(self.model, &blocks);
            return Err(CompileError::SignalLoop { blocks, loc });
        }
        let in_comp: std::collections::HashSet<usize> = comp.iter().copied().collect();
        let (mut tears, mut order) = tear(comp, adj, &in_comp);
        // The depth-first choice can tear far more symbols than needed (every branch of a
        // hub: a dense linear system of N unknowns, N^3 to eliminate); past a few tears a
        // greedy choice is tried, kept when it tears fewer (small loops keep the
        // depth-first tears, and so their equations).
        if tears.len() > GREEDY_AFTER {
            let (t2, o2) = greedy_tears(comp, adj);
            if t2.len() < tears.len() {
                (tears, order) = (t2, o2);
            }
        }
        // Resolve the non-tear members with the tears as unknowns.
        for &s in &order {
            let d = self.defs[s].ok_or_else(|| {
                CompileError::Internal(format!("no definition for {}", self.name(s)))
            })?;
            let r = self.subst(d);
            self.resolved[s] = Some(r);
        }
        // Residuals z - def(z) = 0, with the tears still unknown.
        let mut residuals = Vec::new();
        for &z in &tears {
            let d = self.defs[z].ok_or_else(|| {
                CompileError::Internal(format!("no definition for {}", self.name(z)))
            })?;
            let rd = self.subst(d);
            let zv = self.pool.var(Var::Unknown(z as u32));
            residuals.push(self.pool.sub(zv, rd));
        }
        let unknowns: Vec<u32> = tears.iter().map(|&z| z as u32).collect();
        // the loop's elements other than junctions, by index (a lookup by name per
        // symbol was members x elements: N^2 for a loop through N branches)
        let mut elements: Vec<String> = Vec::new();
        for &s in comp {
            let els = match self.model.symbols[s].kind {
                SymbolKind::Effort(b) | SymbolKind::Flow(b) => {
                    vec![self.model.bonds[b].from, self.model.bonds[b].to]
                }
                SymbolKind::Stored(el) => vec![el],
                // signal blocks (never an element's name: one name space)
                _ => {
                    elements.extend(elements_of_symbol(self.model, s as u32));
                    continue;
                }
            };
            for el in els {
                let e = &self.model.elements[el];
                if !e.kind.is_junction() {
                    elements.push(e.name.clone());
                }
            }
        }
        elements.sort();
        elements.dedup();
        let names: Vec<String> = tears.iter().map(|&z| self.name(z)).collect();
        let mut newton = false;
        let sol = match solve_linear(self.pool, &residuals, &unknowns, self.model, None) {
            Ok(sol) => sol,
            Err(LinErr::Nonlinear) => {
                // Left to Newton at run time: the tears become loop unknowns.
                newton = true;
                let first: u32 = self.newton.iter().map(|l| l.residuals.len() as u32).sum();
                let vars: Vec<E> = (0..unknowns.len() as u32)
                    .map(|j| {
                        let v = Var::Loop(first + j);
                        self.pool.set_name(v, names[j as usize].clone());
                        self.pool.var(v)
                    })
                    .collect();
                let res = self.pool.subst(&residuals, &mut |_, v| match v {
                    Var::Unknown(k) => unknowns.iter().position(|&u| u == k).map(|i| vars[i]),
                    _ => None,
                });
                self.newton.push(NewtonLoop {
                    residuals: res,
                    names: names.clone(),
                    elements: elements.clone(),
                });
                vars
            }
            Err(LinErr::Singular) => {
                return Err(CompileError::SingularLoop {
                    unknowns: names.clone(),
                    elements: elements.clone(),
                    loc: decl_loc(self.model, &elements),
                })
            }
        };
        // Substitute the solution into the tears and every member.
        let roots: Vec<E> = comp
            .iter()
            .map(|&s| {
                if tears.contains(&s) {
                    let k = tears.iter().position(|&z| z == s).unwrap_or(0);
                    sol[k]
                } else {
                    self.resolved[s].unwrap_or(sol[0])
                }
            })
            .collect();
        let subbed = self.pool.subst(&roots, &mut |_, v| match v {
            Var::Unknown(k) => unknowns.iter().position(|&u| u == k).map(|i| sol[i]),
            _ => None,
        });
        for (i, &s) in comp.iter().enumerate() {
            self.resolved[s] = Some(subbed[i]);
        }
        self.loops.push(LoopInfo {
            unknowns: names,
            elements,
            derivative: false,
            newton,
        });
        Ok(())
    }

    /// Eliminate derivative-causality unknowns and return the resolved model.
    pub fn finish(
        mut self,
        states: &[StateDef],
        deriv: &[DerivUnknown],
    ) -> Result<ResolvedModel, CompileError> {
        let mut derivs: Vec<E> = states.iter().map(|s| s.deriv).collect();
        for d in derivs.iter_mut() {
            *d = self.subst(*d);
        }
        let mut sym: Vec<E> = Vec::with_capacity(self.resolved.len());
        for (k, r) in self.resolved.iter().enumerate() {
            sym.push(r.ok_or_else(|| {
                CompileError::Internal(format!("symbol {} unresolved", self.model.symbols[k].name))
            })?);
        }
        if !deriv.is_empty() {
            let unknowns: Vec<u32> = deriv.iter().map(|d| d.sym).collect();
            let is_u = |v: Var| matches!(v, Var::Unknown(k) if unknowns.contains(&k));
            let mut residuals = Vec::new();
            let mut shared: Vec<(E, E)> = Vec::new(); // (dg/dt, sign * param) per row
            for d in deriv {
                let g = self.subst(d.input);
                let el = &self.model.elements[d.element];
                if self.pool.depends_on(g, |v| matches!(v, Var::Loop(_))) {
                    // dg/dt below is taken through the states only
                    return Err(CompileError::DerivativeNonlinear {
                        element: el.name.clone(),
                        hint: "what it receives is the solution of a nonlinear algebraic loop, whose rate is not eliminated; give it integral causality (a compliance or resistance between it and the loop)"
                            .into(),
                        loc: decl_loc(self.model, &[&el.name]),
                    });
                }
                if self.pool.depends_on(g, is_u) {
                    return Err(CompileError::DerivativeNonlinear {
                        element: el.name.clone(),
                        hint: "what it receives depends on another element in derivative causality"
                            .into(),
                        loc: decl_loc(self.model, &[&el.name]),
                    });
                }
                // dg/dt = sum_j dg/dx_j F_j + dg/dt|explicit
                let mut dg = self.pool.diff(g, Var::Time);
                for j in self.pool.state_deps(g) {
                    let p = self.pool.diff(g, Var::State(j));
                    let t = self.pool.mul(p, derivs[j as usize]);
                    dg = self.pool.add(dg, t);
                }
                // Scaled residual: u / (sign * param) - dg/dt = 0. In the element's own
                // conjugate variable w = sign * u this row is w / param - dg/dt, and the
                // matrix of the rows in w is diag(1 / param) + S^T H S for a
                // power-conserving junction structure S and the (positive definite) Hessian
                // H of the integral storage: symmetric positive definite at every state.
                let c = self.pool.c(d.out_sign);
                // (a nonlinear law's incremental parameter is a function of its stored
                // quantity, itself resolved by now)
                let param = self.subst(d.param);
                let cp = self.pool.mul(c, param);
                let u = self.pool.var(Var::Unknown(d.sym));
                let w = self.pool.div(u, cp);
                residuals.push(self.pool.sub(w, dg));
                shared.push((dg, cp));
            }
            let signs: Vec<f64> = deriv.iter().map(|d| d.out_sign).collect();
            let names: Vec<String> = deriv
                .iter()
                .map(|d| self.model.elements[d.element].name.clone())
                .collect();
            super::deadline::tick(
                self.deadline.as_ref(),
                0,
                1,
                "eliminating the elements in derivative causality",
            )?;
            let sol = solve_shared(self.pool, &residuals, &unknowns, &shared, self.model, &signs)
                .map_err(|e| {
                match e {
                    LinErr::Nonlinear => CompileError::DerivativeNonlinear {
                        element: names.join(", "),
                        hint: "the equations of the elements in derivative causality are not linear in their outputs".into(),
                        loc: decl_loc(self.model, &names),
                    },
                    LinErr::Singular => CompileError::SingularLoop {
                        unknowns: names.clone(),
                        elements: names.clone(),
                        loc: decl_loc(self.model, &names),
                    },
                }
            })?;
            let mut roots = derivs.clone();
            roots.extend_from_slice(&sym);
            for l in &self.newton {
                roots.extend_from_slice(&l.residuals);
            }
            let out = self.pool.subst(&roots, &mut |_, v| match v {
                Var::Unknown(k) => unknowns.iter().position(|&u| u == k).map(|i| sol[i]),
                _ => None,
            });
            let n = derivs.len();
            derivs.copy_from_slice(&out[..n]);
            let ns = sym.len();
            sym.copy_from_slice(&out[n..n + ns]);
            let mut k = n + ns;
            for l in self.newton.iter_mut() {
                let m = l.residuals.len();
                l.residuals.copy_from_slice(&out[k..k + m]);
                k += m;
            }
            self.loops.push(LoopInfo {
                unknowns: deriv
                    .iter()
                    .map(|d| self.model.symbols[d.sym as usize].name.clone())
                    .collect(),
                elements: names,
                derivative: true,
                newton: false,
            });
        }
        Ok(ResolvedModel {
            sym,
            derivs,
            loops: self.loops,
            newton: self.newton,
        })
    }
}

pub(super) enum LinErr {
    Nonlinear,
    Singular,
}

/// Solve residuals r(z) = 0 that are linear in the unknowns z, symbolically (Gaussian
/// elimination).
///
/// Pivots: with `col_signs` given (the rows of eliminated storage, see
/// [`Resolver::finish`]), the matrix `M = dr/dz diag(col_signs)` is tested for symmetry and
/// positive definiteness at several sample points; when it passes, the elimination takes
/// the diagonal pivots in order, which are then Schur complements of a symmetric positive
/// definite matrix and positive wherever the physical mass (or capacitance) matrix is
/// regular, at every state, angle and parameter value (a pivot chosen by its magnitude
/// at one sample can vanish elsewhere, e.g. `L^2 m sin(th) cos(th)` at `th = 0`).
/// Otherwise pivots are chosen by magnitude at a sample point of the parameters.
pub(super) fn solve_linear(
    pool: &mut Pool,
    residuals: &[E],
    unknowns: &[u32],
    model: &Model,
    col_signs: Option<&[f64]>,
) -> Result<Vec<E>, LinErr> {
    let m = unknowns.len();
    let unknown_set: crate::expr::FxHashSet<u32> = unknowns.iter().copied().collect();
    let is_u = |v: Var| matches!(v, Var::Unknown(k) if unknown_set.contains(&k));
    // The matrix column by column: one pass over all the residuals per unknown (they
    // share subexpressions, which a derivative per entry walked m times: m^3).
    let mut a = vec![vec![pool.c(0.0); m]; m];
    for j in 0..m {
        let col = pool.diff_many(residuals, Var::Unknown(unknowns[j]));
        for (i, d) in col.into_iter().enumerate() {
            a[i][j] = d;
        }
    }
    for row in &a {
        if row.iter().any(|&d| pool.depends_on(d, is_u)) {
            return Err(LinErr::Nonlinear);
        }
    }
    // b = -r(0)
    let r0 = pool.subst(residuals, &mut |p, v| is_u(v).then(|| p.c(0.0)));
    let b0: Vec<E> = r0.into_iter().map(|r| pool.neg(r)).collect();
    let mut b = b0;
    // Numeric sample for pivoting: parameters at their values, other variables at 1.1.
    let params: Vec<f64> = model.params.iter().map(|p| p.value).collect();
    // (constants, most entries of a sparse matrix, without an evaluation each)
    let sample = |pool: &Pool, e: E| -> f64 {
        pool.as_const(e).unwrap_or_else(|| {
            pool.eval(e, &|v| match v {
                Var::Param(i) => params.get(i as usize).copied().unwrap_or(1.0),
                _ => 1.1,
            })
        })
    };
    let mut an: Vec<Vec<f64>> = a
        .iter()
        .map(|row| row.iter().map(|&e| sample(pool, e)).collect())
        .collect();
    let diagonal = col_signs.is_some_and(|c| spd_at_samples(pool, &a, c, &params));
    let mut perm: Vec<usize> = (0..m).collect();
    for k in 0..m {
        // pivot
        let mut best = k;
        let mut bv = -1.0;
        for i in k..m {
            if diagonal && i > k {
                break;
            }
            let v = an[i][k].abs();
            let structural = !pool.is_const(a[i][k], 0.0);
            if structural && v.is_finite() && v > bv {
                bv = v;
                best = i;
            }
        }
        if pool.is_const(a[best][k], 0.0) || bv == 0.0 && pool.as_const(a[best][k]).is_some() {
            return Err(LinErr::Singular);
        }
        a.swap(k, best);
        an.swap(k, best);
        b.swap(k, best);
        perm.swap(k, best);
        for i in k + 1..m {
            if pool.is_const(a[i][k], 0.0) {
                continue;
            }
            let f = pool.div(a[i][k], a[k][k]);
            let fnum = an[i][k] / an[k][k];
            for j in k..m {
                let t = pool.mul(f, a[k][j]);
                a[i][j] = pool.sub(a[i][j], t);
                an[i][j] -= fnum * an[k][j];
            }
            a[i][k] = pool.c(0.0);
            let t = pool.mul(f, b[k]);
            b[i] = pool.sub(b[i], t);
        }
    }
    let mut z = vec![pool.c(0.0); m];
    for k in (0..m).rev() {
        let mut acc = b[k];
        for j in k + 1..m {
            let t = pool.mul(a[k][j], z[j]);
            acc = pool.sub(acc, t);
        }
        z[k] = pool.div(acc, a[k][k]);
    }
    Ok(z)
}

/// A value in [-2, 2) for variable `v` at sample `k` (deterministic, distinct per variable).
fn sample_value(v: Var, k: usize) -> f64 {
    let id: u64 = match v {
        Var::Time => 1,
        Var::State(i) => 2 + 5 * i as u64,
        Var::Param(i) => 3 + 5 * i as u64,
        Var::Unknown(i) => 4 + 5 * i as u64,
        Var::Input(i) => 5 + 5 * i as u64,
        Var::Loop(i) => 6 + 5 * i as u64,
    };
    let h = (id.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (k as u64 + 1).wrapping_mul(0xC2B2_AE3D_27D4_EB4F))
    .wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    (h >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
}

/// Is `a diag(signs)` symmetric positive definite at the parameter values and at a few
/// sample points of the other variables (states, time, loop unknowns)? Cholesky on each
/// sample; symmetry to 1e-9 of the diagonal scale.
fn spd_at_samples(pool: &Pool, a: &[Vec<E>], signs: &[f64], params: &[f64]) -> bool {
    let m = a.len();
    if signs.len() != m {
        return false;
    }
    for k in 0..4 {
        let val = |e: E| {
            pool.as_const(e).unwrap_or_else(|| {
                pool.eval(e, &|v| match v {
                    Var::Param(i) => params.get(i as usize).copied().unwrap_or(1.0),
                    other => sample_value(other, k),
                })
            })
        };
        let mut mm: Vec<Vec<f64>> = (0..m)
            .map(|i| (0..m).map(|j| val(a[i][j]) * signs[j]).collect())
            .collect();
        for i in 0..m {
            for j in 0..i {
                let scale = (mm[i][i].abs() * mm[j][j].abs()).sqrt();
                let d = (mm[i][j] - mm[j][i]).abs();
                // (NaN fails too)
                if d.is_nan() || d > 1e-9 * scale {
                    return false;
                }
            }
        }
        // Cholesky (lower), in place.
        for j in 0..m {
            let djj = mm[j][j] - mm[j][..j].iter().map(|v| v * v).sum::<f64>();
            if djj.is_nan() || djj <= 0.0 || !djj.is_finite() {
                return false;
            }
            let l = djj.sqrt();
            mm[j][j] = l;
            let row_j: Vec<f64> = mm[j][..j].to_vec();
            for row in mm.iter_mut().skip(j + 1) {
                let s = row[j] - row[..j].iter().zip(&row_j).map(|(a, b)| a * b).sum::<f64>();
                row[j] = s / l;
            }
        }
    }
    true
}

/// Strongly connected components (iterative Tarjan), dependencies first.
pub(super) fn tarjan(adj: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let n = adj.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut out = Vec::new();
    let mut counter = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut call: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = counter;
        low[root] = counter;
        counter += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            if *i < adj[v].len() {
                let w = adj[v][*i];
                *i += 1;
                if index[w] == usize::MAX {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut comp = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp.push(w);
                        if w == v {
                            break;
                        }
                    }
                    out.push(comp);
                }
            }
        }
    }
    out
}

/// Choose tear symbols of a cyclic component (targets of DFS back edges, which meet
/// every cycle) and an order of the other members with dependencies first.
fn tear(
    comp: &[usize],
    adj: &[Vec<usize>],
    in_comp: &std::collections::HashSet<usize>,
) -> (Vec<usize>, Vec<usize>) {
    use std::collections::HashMap;
    let mut color: HashMap<usize, u8> = comp.iter().map(|&s| (s, 0u8)).collect();
    let mut tears: Vec<usize> = Vec::new();
    let mut order = Vec::new();
    // Prefer starting from bond variables of non-junction elements: deterministic order.
    let mut starts: Vec<usize> = comp.to_vec();
    starts.sort_unstable();
    for &root in &starts {
        if color[&root] != 0 {
            continue;
        }
        let mut call: Vec<(usize, usize)> = vec![(root, 0)];
        color.insert(root, 1);
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            let next = adj[v][*i..]
                .iter()
                .position(|w| in_comp.contains(w))
                .map(|p| *i + p);
            match next {
                Some(p) => {
                    *i = p + 1;
                    let w = adj[v][p];
                    match color[&w] {
                        0 if !tears.contains(&w) => {
                            color.insert(w, 1);
                            call.push((w, 0));
                        }
                        1 if !tears.contains(&w) => tears.push(w),
                        _ => {}
                    }
                }
                None => {
                    call.pop();
                    color.insert(v, 2);
                    if !tears.contains(&v) {
                        order.push(v);
                    }
                }
            }
        }
    }
    // `order` is a post-order: dependencies first, but a node visited before it became
    // a tear may be listed; filter.
    order.retain(|s| !tears.contains(s));
    (tears, order)
}
