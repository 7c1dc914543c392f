//! Run-time solution of nonlinear algebraic loops by damped Newton iteration, and the
//! chain rule that folds the loop into the exact Jacobian:
//! dF/dx = F_x + F_z Z_x with Z_x = -R_z^-1 R_x.

use crate::expr::tape::Tape;
use crate::expr::{Pool, Var, E};

/// Everything needed at run time for the nonlinear loops of a system.
pub(crate) struct LoopSolver {
    /// Number of loop unknowns.
    pub m: usize,
    /// Residuals R(t, x, z) (m outputs).
    res: Tape,
    /// dR/dz, dense row-major (m*m outputs).
    res_z: Tape,
    /// dR/dx at `res_x_pat` entries (row = residual, col = state).
    res_x: Tape,
    res_x_pat: Vec<(usize, usize)>,
    /// dF/dz at `rhs_z_pat` entries (row = rhs, col = loop unknown).
    rhs_z: Tape,
    rhs_z_pat: Vec<(usize, usize)>,
    /// Current (warm-start) values of the unknowns.
    pub z: Vec<f64>,
    r: Vec<f64>,
    jz: Vec<f64>,
    dz: Vec<f64>,
    trial: Vec<f64>,
    rt: Vec<f64>,
    piv: Vec<usize>,
    /// Names of the unknowns and the elements, for messages.
    pub names: Vec<String>,
    /// Elements on the loops.
    pub elements: Vec<String>,
    /// The last failure: (t, message).
    pub failure: Option<(f64, String)>,
}

/// A loop failed to converge.
#[derive(Debug)]
pub(crate) struct NoConvergence;

impl LoopSolver {
    /// Native code for the loop tapes once each has been evaluated `after` times (0:
    /// now; see [`crate::expr::tape::Tape::compile_native_after`]).
    pub fn compile_native_after(&mut self, after: usize) {
        for t in [
            &mut self.res,
            &mut self.res_z,
            &mut self.res_x,
            &mut self.rhs_z,
        ] {
            t.compile_native_after(after);
        }
    }

    /// Build from the stacked residuals (unknowns `Var::Loop(0..m)`).
    pub fn new(
        pool: &mut Pool,
        residuals: &[E],
        rhs: &[E],
        n_states: usize,
        names: Vec<String>,
        elements: Vec<String>,
    ) -> Result<LoopSolver, String> {
        let m = residuals.len();
        let mut rz = Vec::with_capacity(m * m);
        let mut by_z: Vec<Vec<E>> = Vec::with_capacity(m);
        for j in 0..m {
            by_z.push(pool.diff_many(residuals, Var::Loop(j as u32)));
        }
        for i in 0..m {
            for col in by_z.iter() {
                rz.push(col[i]);
            }
        }
        let mut res_x_pat = Vec::new();
        let mut res_x = Vec::new();
        for (i, &r) in residuals.iter().enumerate() {
            for j in pool.state_deps(r) {
                let d = pool.diff(r, Var::State(j));
                if !pool.is_const(d, 0.0) {
                    res_x_pat.push((i, j as usize));
                    res_x.push(d);
                }
            }
        }
        let mut rhs_z_pat = Vec::new();
        let mut rhs_z = Vec::new();
        for (i, &f) in rhs.iter().enumerate() {
            let loops: Vec<u32> = pool
                .vars_of(&[f])
                .into_iter()
                .filter_map(|v| match v {
                    Var::Loop(k) => Some(k),
                    _ => None,
                })
                .collect();
            for k in loops {
                let d = pool.diff(f, Var::Loop(k));
                if !pool.is_const(d, 0.0) {
                    rhs_z_pat.push((i, k as usize));
                    rhs_z.push(d);
                }
            }
        }
        let _ = n_states;
        let t = |e: &[E]| Tape::new(pool, e).map_err(|e| e.to_string());
        Ok(LoopSolver {
            m,
            res: t(residuals)?,
            res_z: t(&rz)?,
            res_x: t(&res_x)?,
            res_x_pat,
            rhs_z: t(&rhs_z)?,
            rhs_z_pat,
            z: vec![0.0; m],
            r: vec![0.0; m],
            jz: vec![0.0; m * m],
            dz: vec![0.0; m],
            trial: vec![0.0; m],
            rt: vec![0.0; m],
            piv: vec![0; m],
            names,
            elements,
            failure: None,
        })
    }

    /// Columns (states) that the residuals depend on.
    pub fn x_columns(&self) -> Vec<usize> {
        let mut c: Vec<usize> = self.res_x_pat.iter().map(|&(_, j)| j).collect();
        c.sort_unstable();
        c.dedup();
        c
    }

    /// Rows (right-hand sides) that depend on loop unknowns.
    pub fn z_rows(&self) -> Vec<usize> {
        let mut r: Vec<usize> = self.rhs_z_pat.iter().map(|&(i, _)| i).collect();
        r.sort_unstable();
        r.dedup();
        r
    }

    /// Run the parameter prologue of every tape.
    pub fn set_params(&mut self, p: &[f64]) {
        self.res.set_params(p);
        self.res_z.set_params(p);
        self.res_x.set_params(p);
        self.rhs_z.set_params(p);
    }

    /// Solve R(t, x, z) = 0 for z from the warm start; on failure record why.
    pub fn solve(&mut self, t: f64, x: &[f64]) -> Result<(), NoConvergence> {
        let m = self.m;
        let mut z = std::mem::take(&mut self.z);
        if z.iter().any(|v| !v.is_finite()) {
            z.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut ok = false;
        for _iter in 0..60 {
            self.res.eval_with_loops(t, x, &[], &z, &mut self.r);
            if self.r.iter().any(|v| !v.is_finite()) {
                break;
            }
            self.res_z.eval_with_loops(t, x, &[], &z, &mut self.jz);
            self.dz.copy_from_slice(&self.r);
            if !lu_factor(&mut self.jz, &mut self.piv, m) {
                break;
            }
            lu_apply(&self.jz, &self.piv, &mut self.dz, m);
            // Newton step with backtracking on the residual norm.
            let r0 = self.r.iter().map(|v| v * v).sum::<f64>();
            let mut lambda = 1.0;
            let mut accepted = false;
            for _ in 0..20 {
                for ((tr, zi), dzi) in self.trial.iter_mut().zip(&z).zip(&self.dz) {
                    *tr = zi - lambda * dzi;
                }
                self.res
                    .eval_with_loops(t, x, &[], &self.trial, &mut self.rt);
                let r1 = self.rt.iter().map(|v| v * v).sum::<f64>();
                if r1.is_finite() && (r1 <= r0 * (1.0 - 1e-4 * lambda) || r1 == 0.0) {
                    accepted = true;
                    break;
                }
                lambda *= 0.5;
            }
            if !accepted {
                // The residual is as small as rounding allows?
                let small = self
                    .r
                    .iter()
                    .zip(&z)
                    .all(|(r, z)| r.abs() <= 1e-9 * (1.0 + z.abs()));
                ok = small;
                break;
            }
            let step = (0..m)
                .map(|i| {
                    (lambda * self.dz[i]).abs() / (1e-300 + z[i].abs().max(self.trial[i].abs()))
                })
                .fold(0.0, f64::max);
            z.copy_from_slice(&self.trial);
            if step < 1e-12 || self.rt.iter().all(|v| *v == 0.0) {
                ok = true;
                break;
            }
        }
        self.z = z;
        if ok {
            Ok(())
        } else {
            let worst = self
                .r
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map(|(i, v)| {
                    format!(
                        "{} (residual {v:.3e})",
                        self.names.get(i).cloned().unwrap_or_default()
                    )
                })
                .unwrap_or_default();
            self.failure = Some((
                t,
                format!(
                    "the nonlinear algebraic loop through {} did not converge at t = {} s: {worst}",
                    self.elements.join(", "),
                    crate::solve::fmt_time(t)
                ),
            ));
            Err(NoConvergence)
        }
    }

    /// Add F_z Z_x to the Jacobian values: `direct(i, j)` gives the position of entry
    /// (i, j) in `values` (the pattern contains every (z_row, x_column) pair).
    pub fn add_chain_rule(
        &mut self,
        t: f64,
        x: &[f64],
        values: &mut [f64],
        position: &dyn Fn(usize, usize) -> Option<usize>,
    ) {
        let m = self.m;
        let cols = self.x_columns();
        // R_x dense (m x cols), R_z LU, Z_x = -R_z^-1 R_x
        let mut rx_vals = vec![0.0; self.res_x_pat.len()];
        self.res_x.eval_with_loops(t, x, &[], &self.z, &mut rx_vals);
        self.res_z.eval_with_loops(t, x, &[], &self.z, &mut self.jz);
        let nc = cols.len();
        let mut zx = vec![0.0; m * nc];
        for (k, &(i, j)) in self.res_x_pat.iter().enumerate() {
            if let Ok(c) = cols.binary_search(&j) {
                zx[i * nc + c] = -rx_vals[k];
            }
        }
        let mut lu = self.jz.clone();
        let mut piv = vec![0usize; m];
        if !lu_factor(&mut lu, &mut piv, m) {
            return;
        }
        let mut col = vec![0.0; m];
        for c in 0..nc {
            for i in 0..m {
                col[i] = zx[i * nc + c];
            }
            lu_apply(&lu, &piv, &mut col, m);
            for i in 0..m {
                zx[i * nc + c] = col[i];
            }
        }
        let mut fz = vec![0.0; self.rhs_z_pat.len()];
        self.rhs_z.eval_with_loops(t, x, &[], &self.z, &mut fz);
        for (k, &(i, kz)) in self.rhs_z_pat.iter().enumerate() {
            for (c, &j) in cols.iter().enumerate() {
                let v = fz[k] * zx[kz * nc + c];
                if v != 0.0 {
                    if let Some(p) = position(i, j) {
                        values[p] += v;
                    }
                }
            }
        }
    }
}

/// LU with partial pivoting in place (row-major n x n); false when singular.
fn lu_factor(a: &mut [f64], piv: &mut [usize], n: usize) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            if a[i * n + k].abs() > best {
                best = a[i * n + k].abs();
                p = i;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            let f = a[i * n + k] / d;
            a[i * n + k] = f;
            for j in k + 1..n {
                a[i * n + j] -= f * a[k * n + j];
            }
        }
    }
    true
}

fn lu_apply(lu: &[f64], piv: &[usize], b: &mut [f64], n: usize) {
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    for i in 0..n {
        for j in 0..i {
            b[i] -= lu[i * n + j] * b[j];
        }
    }
    for i in (0..n).rev() {
        for j in i + 1..n {
            b[i] -= lu[i * n + j] * b[j];
        }
        b[i] /= lu[i * n + i];
    }
}

/// Solve a x = b (a is overwritten); false when singular.
#[cfg(test)]
fn lu_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    let mut piv = vec![0usize; n];
    if !lu_factor(a, &mut piv, n) {
        return false;
    }
    lu_apply(a, &piv, b, n);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_pivoting_system() {
        let mut a = vec![0.0, 2.0, 1.0, 1.0];
        let mut b = vec![4.0, 3.0];
        assert!(lu_solve(&mut a, &mut b, 2));
        assert!((b[0] - 1.0).abs() < 1e-15 && (b[1] - 2.0).abs() < 1e-15);
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        let mut c = vec![1.0, 1.0];
        assert!(!lu_solve(&mut s, &mut c, 2));
    }
}
