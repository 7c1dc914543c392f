//! Structure that keeps large linear systems of the compiler small: the rows of
//! elements in derivative causality that receive the same quantity merged, independent
//! blocks solved apart ([`solve_shared`]), and a greedy choice of tear symbols for
//! algebraic loops where the depth-first one tears too many ([`greedy_tears`]). Both
//! only act past a size (a few unknowns), so the equations of small models are those
//! of the plain elimination (issue #20 item 6: a hub of N branches was N^3).

use super::resolve::{solve_linear, tarjan, LinErr};
use crate::expr::{Pool, Var, E};
use crate::graph::Model;

/// Past this many elements in derivative causality, rows with the same dg/dt are merged
/// and independent blocks solved apart ([`solve_shared`]).
pub(super) const SHARED_AFTER: usize = 8;

/// The rows of the elements in derivative causality, `w_i - dg_i/dt = 0` with
/// `w_i = u_i / c_i` (`shared[i] = (dg_i/dt, c_i)`), solved for the `u`. Elements that
/// receive the same quantity (capacitors on one 0-junction, masses on one 1-junction)
/// have the same dg/dt, hence `w_i = w_r` for the first of them, `r`: with more than
/// [`SHARED_AFTER`] rows, `u_i = (c_i / c_r) u_r` is substituted and only the first row
/// of each group is solved. N capacitors on one 0-junction are then one unknown, not a
/// dense system of N - 1 (N^3 to eliminate). Up to that size the rows are solved as they
/// are (the equations of small models do not change).
pub(super) fn solve_shared(
    pool: &mut Pool,
    residuals: &[E],
    unknowns: &[u32],
    shared: &[(E, E)],
    model: &Model,
    signs: &[f64],
) -> Result<Vec<E>, LinErr> {
    let m = unknowns.len();
    let mut rep = (0..m).collect::<Vec<usize>>();
    if m > SHARED_AFTER {
        let mut first: crate::expr::FxHashMap<E, usize> = Default::default();
        for (i, &(dg, _)) in shared.iter().enumerate() {
            rep[i] = *first.entry(dg).or_insert(i);
        }
    }
    let reps: Vec<usize> = (0..m).filter(|&i| rep[i] == i).collect();
    if m <= SHARED_AFTER {
        return solve_linear(pool, residuals, unknowns, model, Some(signs));
    }
    // u_i = (c_i / c_r) u_r for the other members of a group
    let ratio: Vec<Option<E>> = (0..m)
        .map(|i| (rep[i] != i).then(|| pool.div(shared[i].1, shared[rep[i]].1)))
        .collect();
    let scaled: Vec<Option<E>> = (0..m)
        .map(|i| {
            ratio[i].map(|q| {
                let ur = pool.var(Var::Unknown(unknowns[rep[i]]));
                pool.mul(q, ur)
            })
        })
        .collect();
    let index: crate::expr::FxHashMap<u32, usize> =
        unknowns.iter().enumerate().map(|(i, &u)| (u, i)).collect();
    let rows: Vec<E> = reps.iter().map(|&r| residuals[r]).collect();
    let rows = pool.subst(&rows, &mut |_, v| match v {
        Var::Unknown(k) => index.get(&k).and_then(|&i| scaled[i]),
        _ => None,
    });
    // Independent blocks (rows coupled through their unknowns, union-find) are solved
    // apart: a sparse system (each capacitor of a ladder coupled to its own junction)
    // costs the sum of its blocks' cubes, not the cube of its size. Row k always holds
    // its own unknown k (w_k = u_k / c_k), so each block is square.
    let local: crate::expr::FxHashMap<u32, usize> = reps
        .iter()
        .enumerate()
        .map(|(k, &r)| (unknowns[r], k))
        .collect();
    let mut parent: Vec<usize> = (0..reps.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (k, &row) in rows.iter().enumerate() {
        for v in pool.vars_of(&[row]) {
            if let Var::Unknown(u) = v {
                if let Some(&j) = local.get(&u) {
                    let (a, b) = (find(&mut parent, k), find(&mut parent, j));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut blocks: crate::expr::FxHashMap<usize, Vec<usize>> = Default::default();
    let mut block_order = Vec::new();
    for k in 0..reps.len() {
        let root = find(&mut parent, k);
        blocks
            .entry(root)
            .or_insert_with(|| {
                block_order.push(root);
                Vec::new()
            })
            .push(k);
    }
    let mut full = vec![pool.c(0.0); m];
    for root in block_order {
        let ks = &blocks[&root];
        let b_rows: Vec<E> = ks.iter().map(|&k| rows[k]).collect();
        let b_u: Vec<u32> = ks.iter().map(|&k| unknowns[reps[k]]).collect();
        let b_s: Vec<f64> = ks.iter().map(|&k| signs[reps[k]]).collect();
        let sol = solve_linear(pool, &b_rows, &b_u, model, Some(&b_s))?;
        for (&k, z) in ks.iter().zip(sol) {
            full[reps[k]] = z;
        }
    }
    for i in 0..m {
        if let Some(q) = ratio[i] {
            full[i] = pool.mul(q, full[rep[i]]);
        }
    }
    Ok(full)
}

/// Past this many depth-first tears, [`greedy_tears`] is tried.
pub(super) const GREEDY_AFTER: usize = 8;

/// Tear symbols of a cyclic component chosen greedily: in every cyclic strongly connected
/// part of what is not torn yet, the member with the most paths through it (in-degree
/// times out-degree within the part; the lowest symbol on a tie), until no cycle is
/// left. Also the order of the other members, dependencies first. Each round costs one
/// pass over the component's edges.
pub(super) fn greedy_tears(comp: &[usize], adj: &[Vec<usize>]) -> (Vec<usize>, Vec<usize>) {
    let c = comp.len();
    let local: crate::expr::FxHashMap<usize, usize> =
        comp.iter().enumerate().map(|(i, &s)| (s, i)).collect();
    let ladj: Vec<Vec<usize>> = comp
        .iter()
        .map(|&s| {
            adj[s]
                .iter()
                .filter_map(|w| local.get(w).copied())
                .collect()
        })
        .collect();
    let mut torn = vec![false; c];
    let mut tears = Vec::new();
    let sub = |torn: &[bool]| -> Vec<Vec<usize>> {
        (0..c)
            .map(|i| {
                if torn[i] {
                    Vec::new()
                } else {
                    ladj[i].iter().copied().filter(|&j| !torn[j]).collect()
                }
            })
            .collect()
    };
    loop {
        let g = sub(&torn);
        let mut cut = false;
        let mut part = vec![usize::MAX; c];
        for (pi, scc) in tarjan(&g).into_iter().enumerate() {
            if scc.len() == 1 && !g[scc[0]].contains(&scc[0]) {
                continue;
            }
            for &i in &scc {
                part[i] = pi;
            }
            let (mut indeg, mut outdeg) = (vec![0usize; scc.len()], vec![0usize; scc.len()]);
            let pos: crate::expr::FxHashMap<usize, usize> =
                scc.iter().enumerate().map(|(k, &i)| (i, k)).collect();
            for (k, &i) in scc.iter().enumerate() {
                for &j in &g[i] {
                    if part[j] == pi {
                        outdeg[k] += 1;
                        indeg[pos[&j]] += 1;
                    }
                }
            }
            let best = (0..scc.len())
                .max_by(|&a, &b| {
                    (indeg[a] * outdeg[a])
                        .cmp(&(indeg[b] * outdeg[b]))
                        .then(comp[scc[b]].cmp(&comp[scc[a]]))
                })
                .map(|k| scc[k]);
            if let Some(b) = best {
                torn[b] = true;
                tears.push(comp[b]);
                cut = true;
            }
        }
        if !cut {
            let order = tarjan(&g)
                .into_iter()
                .flatten()
                .filter(|&i| !torn[i])
                .map(|i| comp[i])
                .collect();
            return (tears, order);
        }
    }
}
