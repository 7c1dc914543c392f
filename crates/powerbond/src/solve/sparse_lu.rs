//! The sparse LU behind the stiff integrators from [`super::SPARSE_THRESHOLD`] states on.
//!
//! faer's factorisation (COLAMD column ordering, simplicial left-looking LU with partial
//! pivoting) and its sparse triangular solves, with the two row permutations of each solve
//! done by plain index loops. `diffsol`'s own `FaerSparseLU` calls faer's generic
//! `permute_rows_in_place`, which copies a one-column right-hand side element by element
//! through a strided row view: about 90 instructions per element, half of the whole solve
//! for the hose line in 1,000 segments (1,101 M of 2,171 M instructions, callgrind). Here
//! the permutation costs a few instructions per element. One batch only (powerbond never
//! batches): the factorisation is of the matrix's first block.

use std::cell::RefCell;

use diffsol::{FaerContext, FaerSparseMat, FaerVec, Matrix, MatrixCommon, Vector};
use diffsol_la::error::{LaError, LinearSolverError};
use diffsol_la::{LinearOp, LinearSolver};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::lu::factorize_symbolic_lu;
use faer::sparse::linalg::lu::simplicial::{
    factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch, SimplicialLu,
};
use faer::sparse::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Conj, MatMut, Par};

/// Factorisation state: the matrix, its column ordering and its numeric factors.
struct Lu {
    a: FaerSparseMat<f64>,
    n: usize,
    col_fwd: Vec<usize>,
    col_inv: Vec<usize>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    lu: SimplicialLu<usize, f64>,
    factor_scratch: MemBuffer,
    /// Whether the last factorisation succeeded (a structurally singular matrix fails).
    factored: bool,
    work: RefCell<Vec<f64>>,
}

/// Sparse LU for `diffsol`'s Newton iterations (see the module documentation).
#[derive(Default)]
pub(crate) struct PlainSparseLu {
    lu: Option<Lu>,
}

impl LinearSolver<FaerSparseMat<f64>> for PlainSparseLu {
    fn set_sparsity<C>(&mut self, op: &C)
    where
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    {
        let (nrows, ncols) = (op.nrows(), op.ncols());
        let a = FaerSparseMat::<f64>::new_from_sparsity(nrows, ncols, op.sparsity(), *op.context());
        debug_assert_eq!(a.inner().len(), 1, "PlainSparseLu factors one batch");
        // the fill-reducing column ordering of faer's symbolic analysis
        let (col_fwd, col_inv) =
            match factorize_symbolic_lu(a.inner()[0].symbolic(), Default::default()) {
                Ok(sym) => {
                    let (f, i) = sym.col_perm().arrays();
                    (f.to_vec(), i.to_vec())
                }
                // no ordering (out of memory for the analysis): the identity
                Err(_) => ((0..ncols).collect(), (0..ncols).collect()),
            };
        self.lu = Some(Lu {
            n: nrows,
            factor_scratch: MemBuffer::new(factorize_simplicial_numeric_lu_scratch::<usize, f64>(
                nrows, ncols,
            )),
            a,
            col_fwd,
            col_inv,
            row_fwd: vec![0; nrows],
            row_inv: vec![0; nrows],
            lu: SimplicialLu::new(),
            factored: false,
            work: RefCell::new(vec![0.0; nrows]),
        });
    }

    fn set_linearisation<C>(&mut self, op: &C)
    where
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    {
        let Some(s) = self.lu.as_mut() else { return };
        op.matrix_inplace(&mut s.a);
        // SAFETY of the permutation: `col_fwd`/`col_inv` come from faer's own analysis (or
        // are the identity) and are inverse to each other.
        let col = PermRef::new_checked(&s.col_fwd, &s.col_inv, s.n);
        s.factored = factorize_simplicial_numeric_lu(
            &mut s.row_fwd,
            &mut s.row_inv,
            &mut s.lu,
            s.a.inner()[0].as_ref(),
            col,
            MemStack::new(&mut s.factor_scratch),
        )
        .is_ok();
    }

    fn solve_in_place(&self, b: &mut FaerVec<f64>) -> Result<(), LaError> {
        let s = self.ready()?;
        let mut work = s.work.borrow_mut();
        let w = work.as_mut_slice();
        b.for_each_batch_host([], |x, [], _| {
            // A = P_r^T L U P_c^T: w = P_r x, solve L U w, x = P_c w
            for (wi, &r) in w.iter_mut().zip(&s.row_fwd) {
                *wi = x[r];
            }
            {
                let mut m = MatMut::from_column_major_slice_mut(&mut *w, s.n, 1);
                solve_unit_lower_triangular_in_place(
                    s.lu.l_factor_unsorted(),
                    Conj::No,
                    m.as_mut(),
                    Par::Seq,
                );
                solve_upper_triangular_in_place(s.lu.u_factor_unsorted(), Conj::No, m, Par::Seq);
            }
            for (xi, &c) in x.iter_mut().zip(&s.col_inv) {
                *xi = w[c];
            }
        });
        Ok(())
    }

    fn solve_transpose_in_place(&self, b: &mut FaerVec<f64>) -> Result<(), LaError> {
        let s = self.ready()?;
        let row = PermRef::new_checked(&s.row_fwd, &s.row_inv, s.n);
        let col = PermRef::new_checked(&s.col_fwd, &s.col_inv, s.n);
        let mut scratch = MemBuffer::new(faer::perm::permute_rows_in_place_scratch::<usize, f64>(
            s.n, 1,
        ));
        b.for_each_batch_host([], |x, [], _| {
            let m = MatMut::from_column_major_slice_mut(x, s.n, 1);
            s.lu.solve_transpose_in_place_with_conj(
                row,
                col,
                Conj::No,
                m,
                Par::Seq,
                MemStack::new(&mut scratch),
            );
        });
        Ok(())
    }
}

impl PlainSparseLu {
    fn ready(&self) -> Result<&Lu, LaError> {
        let s = self.lu.as_ref().ok_or(LaError::LinearSolverError(
            LinearSolverError::LuNotInitialized,
        ))?;
        if !s.factored {
            return Err(LaError::LinearSolverError(LinearSolverError::LuSolveFailed));
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use diffsol::matrix::sparsity::MatrixSparsity;

    /// A fixed sparse matrix as a linear operator.
    struct Op {
        n: usize,
        entries: Vec<(usize, usize, f64)>,
        ctx: FaerContext,
    }

    impl LinearOp for Op {
        type T = f64;
        type V = FaerVec<f64>;
        type M = FaerSparseMat<f64>;
        type C = FaerContext;
        fn nrows(&self) -> usize {
            self.n
        }
        fn ncols(&self) -> usize {
            self.n
        }
        fn context(&self) -> &FaerContext {
            &self.ctx
        }
        fn matrix_inplace(&self, y: &mut FaerSparseMat<f64>) {
            let (idx, val): (Vec<_>, Vec<_>) =
                self.entries.iter().map(|&(r, c, v)| ((r, c), v)).unzip();
            *y = FaerSparseMat::try_from_triplets(self.n, self.n, idx, val, self.ctx)
                .expect("triplets");
        }
        fn sparsity(&self) -> Option<<FaerSparseMat<f64> as Matrix>::Sparsity> {
            let idx = self.entries.iter().map(|&(r, c, _)| (r, c)).collect();
            Some(
                MatrixSparsity::<FaerSparseMat<f64>>::try_from_indices(self.n, self.n, idx)
                    .expect("sparsity"),
            )
        }
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Random sparse matrices whose diagonal is small (so partial pivoting must swap rows)
    /// and whose pattern makes COLAMD reorder the columns: `A x = b` and `A^T x = b` are
    /// solved to round-off, checked by the residual against the matrix itself.
    #[test]
    fn solves_match_the_matrix_with_pivoting_and_reordering() {
        let mut seed = 7u64;
        for n in [1usize, 2, 5, 40, 200] {
            let mut dense = vec![0.0; n * n]; // row-major
            let mut entries = Vec::new();
            for c in 0..n {
                let mut rows: Vec<usize> = (0..4)
                    .map(|_| (lcg(&mut seed) * n as f64) as usize)
                    .collect();
                rows.push(c);
                rows.push((c + 1) % n);
                rows.sort_unstable();
                rows.dedup();
                for r in rows {
                    let v = if r == c {
                        1e-3 * (1.0 + lcg(&mut seed))
                    } else {
                        lcg(&mut seed) - 0.5 + if r == (c + 1) % n { 2.0 } else { 0.0 }
                    };
                    dense[r * n + c] += v;
                    entries.push((r, c, v));
                }
            }
            let op = Op {
                n,
                entries,
                ctx: FaerContext::default(),
            };
            let mut lu = PlainSparseLu::default();
            lu.set_sparsity(&op);
            lu.set_linearisation(&op);
            let b: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect();
            for transpose in [false, true] {
                let mut x = FaerVec::from_vec(b.clone(), FaerContext::default());
                if transpose {
                    lu.solve_transpose_in_place(&mut x).expect("solve");
                } else {
                    lu.solve_in_place(&mut x).expect("solve");
                }
                let x = x.clone_as_vec();
                let scale: f64 = x.iter().map(|v| v.abs()).fold(1.0, f64::max);
                for i in 0..n {
                    let ax: f64 = (0..n)
                        .map(|j| if transpose { dense[j * n + i] } else { dense[i * n + j] } * x[j])
                        .sum();
                    assert!(
                        (ax - b[i]).abs() <= 1e-10 * scale,
                        "n = {n}, transpose {transpose}, row {i}: {ax} vs {}",
                        b[i]
                    );
                }
            }
        }
    }

    #[test]
    fn a_singular_matrix_is_an_error_not_a_panic() {
        // column 1 is empty: structurally singular
        let op = Op {
            n: 3,
            entries: vec![(0, 0, 1.0), (1, 0, 1.0), (2, 2, 1.0)],
            ctx: FaerContext::default(),
        };
        let mut lu = PlainSparseLu::default();
        lu.set_sparsity(&op);
        lu.set_linearisation(&op);
        let mut x = FaerVec::from_vec(vec![1.0; 3], FaerContext::default());
        assert!(lu.solve_in_place(&mut x).is_err());
        let unset = PlainSparseLu::default();
        assert!(unset.solve_in_place(&mut x).is_err());
    }
}
