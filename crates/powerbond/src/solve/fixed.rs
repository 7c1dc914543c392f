//! Our fixed-step schemes: linearly implicit Euler (exact Jacobian) and classical RK4.
//!
//! Steps are exactly `h` from the start of each segment (t0, or the last restart); the last
//! step before a stop (time event, `t_end`) is shortened to land on it. Dense output is
//! linear for the linearly implicit Euler (first order, like the scheme) and the cubic Hermite
//! interpolant through both end slopes for RK4.

#![allow(clippy::needless_range_loop)] // index loops read like the formulas

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};

use super::counted::Counted;
use super::driver::{Ctx, SegEnd, Stepper};
use super::{FixedScheme, Solution, SolveError};

pub(crate) fn segment(
    ctx: &mut Ctx<'_, '_, '_>,
    sol: &mut Solution,
    scheme: FixedScheme,
    h: f64,
) -> Result<SegEnd, SolveError> {
    let sparse = ctx.opts.linear_solver.use_sparse(ctx.x.len());
    let mut st = FixedStepper::new(ctx.c, ctx.t, &ctx.x, scheme, h, sparse);
    ctx.drive(&mut st, sol)
}

struct FixedStepper<'c, 's> {
    c: &'c Counted<'s>,
    scheme: FixedScheme,
    h: f64,
    t: f64,
    x: Vec<f64>,
    t_old: f64,
    x_old: Vec<f64>,
    /// Slopes at the old and new point (RK4 Hermite output; `f_new` is the next `k1`).
    f_old: Vec<f64>,
    f_new: Vec<f64>,
    have_f: bool,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    lin: Option<LinSolver>,
    steps: usize,
    lu: usize,
}

impl<'c, 's> FixedStepper<'c, 's> {
    fn new(
        c: &'c Counted<'s>,
        t: f64,
        x: &[f64],
        scheme: FixedScheme,
        h: f64,
        sparse: bool,
    ) -> Self {
        let n = x.len();
        let lin = match scheme {
            FixedScheme::LinearlyImplicitEuler => Some(LinSolver::new(n, &c.pattern, sparse)),
            FixedScheme::Rk4 => None,
        };
        FixedStepper {
            c,
            scheme,
            h,
            t,
            x: x.to_vec(),
            t_old: t,
            x_old: x.to_vec(),
            f_old: vec![0.0; n],
            f_new: vec![0.0; n],
            have_f: false,
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
            lin,
            steps: 0,
            lu: 0,
        }
    }

    fn step_lie(&mut self, hh: f64) -> Result<(), SolveError> {
        let (t, c) = (self.t, self.c);
        c.rhs(t, &self.x, &mut self.k[0]);
        let nonfinite = |t: f64| {
            c.take_nonfinite().map(|(t0, index)| SolveError::NonFinite {
                t: t0.min(t),
                index,
            })
        };
        let Some(lin) = self.lin.as_mut() else {
            return Err(SolveError::Integrator {
                t,
                msg: "linear solver missing".into(),
            });
        };
        let factored = c.with_jacobian(t, &self.x, |vals| lin.factor(hh, vals));
        self.lu += 1;
        if let Some(e) = nonfinite(t) {
            return Err(e);
        }
        factored.map_err(|()| SolveError::SingularMatrix { t })?;
        lin.solve(&mut self.k[0])
            .map_err(|()| SolveError::SingularMatrix { t })?;
        self.x_old.copy_from_slice(&self.x);
        for (xi, ki) in self.x.iter_mut().zip(&self.k[0]) {
            *xi += hh * ki;
        }
        Ok(())
    }

    /// `t_hi` is the time for stage evaluations at the step's end: when the step lands on a
    /// stop it is the float just below the stop, so a source switching at a time event is
    /// seen with its left limit inside the step.
    fn step_rk4(&mut self, hh: f64, t_hi: f64) -> Result<(), SolveError> {
        let (t, c) = (self.t, self.c);
        if !self.have_f {
            c.rhs(t, &self.x, &mut self.f_new);
        }
        let [k1, k2, k3, k4] = &mut self.k;
        k1.copy_from_slice(&self.f_new);
        let x = &self.x;
        let tmp = &mut self.tmp;
        for i in 0..x.len() {
            tmp[i] = x[i] + 0.5 * hh * k1[i];
        }
        c.rhs(t + 0.5 * hh, tmp, k2);
        for i in 0..x.len() {
            tmp[i] = x[i] + 0.5 * hh * k2[i];
        }
        c.rhs(t + 0.5 * hh, tmp, k3);
        for i in 0..x.len() {
            tmp[i] = x[i] + hh * k3[i];
        }
        c.rhs(t_hi, tmp, k4);
        self.x_old.copy_from_slice(&self.x);
        for i in 0..self.x.len() {
            self.x[i] += hh / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.f_old.copy_from_slice(k1);
        c.rhs(t_hi, &self.x, &mut self.f_new);
        self.have_f = true;
        Ok(())
    }
}

impl Stepper for FixedStepper<'_, '_> {
    fn t(&self) -> f64 {
        self.t
    }

    fn x(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.x);
    }

    fn step(&mut self, stop: f64) -> Result<bool, SolveError> {
        let remaining = stop - self.t;
        // land on the stop rather than leave a sliver shorter than 1e-6 h
        let (hh, reached) = if self.h >= remaining * (1.0 - 1e-6) {
            (remaining, true)
        } else {
            (self.h, false)
        };
        if hh.is_nan() || hh <= 0.0 {
            return Err(SolveError::StepSizeTooSmall { t: self.t, h: hh });
        }
        match self.scheme {
            FixedScheme::LinearlyImplicitEuler => self.step_lie(hh)?,
            FixedScheme::Rk4 => {
                let t_hi = if reached { left_of(stop) } else { self.t + hh };
                self.step_rk4(hh, t_hi)?
            }
        }
        self.t_old = self.t;
        self.t = if reached { stop } else { self.t + hh };
        self.steps += 1;
        Ok(reached)
    }

    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), SolveError> {
        let h = self.t - self.t_old;
        if h <= 0.0 {
            out.copy_from_slice(&self.x);
            return Ok(());
        }
        let s = ((t - self.t_old) / h).clamp(0.0, 1.0);
        match self.scheme {
            FixedScheme::LinearlyImplicitEuler => {
                for i in 0..out.len() {
                    out[i] = self.x_old[i] + s * (self.x[i] - self.x_old[i]);
                }
            }
            FixedScheme::Rk4 => {
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                for i in 0..out.len() {
                    out[i] = h00 * self.x_old[i]
                        + h10 * h * self.f_old[i]
                        + h01 * self.x[i]
                        + h11 * h * self.f_new[i];
                }
            }
        }
        Ok(())
    }

    fn work(&self) -> (usize, usize, usize) {
        (self.steps, 0, self.lu)
    }
}

/// The largest float below `t`.
fn left_of(t: f64) -> f64 {
    if !t.is_finite() {
        t
    } else if t > 0.0 {
        f64::from_bits(t.to_bits() - 1)
    } else if t < 0.0 {
        f64::from_bits(t.to_bits() + 1)
    } else {
        -f64::from_bits(1)
    }
}

/// Solver for `(I - h J) k = b`: dense LU with partial pivoting, or faer sparse LU (symbolic analysis once per segment) from it on.
#[allow(clippy::large_enum_variant)] // one per segment
enum LinSolver {
    Dense {
        n: usize,
        pattern: Vec<(usize, usize)>,
        a: Vec<f64>,
        piv: Vec<usize>,
    },
    Sparse {
        n: usize,
        /// (row, col, index into the model pattern, is diagonal)
        entries: Vec<(usize, usize, Option<usize>, bool)>,
        symbolic: Option<SymbolicLu<usize>>,
        lu: Option<Lu<usize, f64>>,
        rhs: faer::Mat<f64>,
    },
}

impl LinSolver {
    fn new(n: usize, pattern: &[(usize, usize)], sparse: bool) -> Self {
        if !sparse {
            return LinSolver::Dense {
                n,
                pattern: pattern.to_vec(),
                a: vec![0.0; n * n],
                piv: vec![0; n],
            };
        }
        // merge the diagonal into the (column, row)-sorted pattern
        let mut entries = Vec::with_capacity(pattern.len() + n);
        let mut k = 0;
        for col in 0..n {
            let mut diag_done = false;
            while k < pattern.len() && pattern[k].1 == col {
                let r = pattern[k].0;
                if !diag_done && r > col {
                    entries.push((col, col, None, true));
                    diag_done = true;
                }
                let is_diag = r == col;
                diag_done |= is_diag;
                entries.push((r, col, Some(k), is_diag));
                k += 1;
            }
            if !diag_done {
                entries.push((col, col, None, true));
            }
        }
        LinSolver::Sparse {
            n,
            entries,
            symbolic: None,
            lu: None,
            rhs: faer::Mat::zeros(n, 1),
        }
    }

    fn factor(&mut self, h: f64, vals: &[f64]) -> Result<(), ()> {
        match self {
            LinSolver::Dense { n, pattern, a, piv } => {
                let n = *n;
                a.iter_mut().for_each(|v| *v = 0.0);
                for i in 0..n {
                    a[i * n + i] = 1.0;
                }
                for (k, &(r, c)) in pattern.iter().enumerate() {
                    a[r * n + c] -= h * vals[k];
                }
                dense_lu(n, a, piv)
            }
            LinSolver::Sparse {
                n,
                entries,
                symbolic,
                lu,
                ..
            } => {
                let trip: Vec<Triplet<usize, usize, f64>> = entries
                    .iter()
                    .map(|&(r, c, k, d)| {
                        let j = k.map_or(0.0, |k| vals[k]);
                        Triplet::new(r, c, if d { 1.0 } else { 0.0 } - h * j)
                    })
                    .collect();
                let m = SparseColMat::<usize, f64>::try_new_from_triplets(*n, *n, &trip)
                    .map_err(|_| ())?;
                if symbolic.is_none() {
                    *symbolic = Some(SymbolicLu::try_new(m.symbolic()).map_err(|_| ())?);
                }
                let Some(sym) = symbolic.as_ref() else {
                    return Err(());
                };
                *lu = Some(Lu::try_new_with_symbolic(sym.clone(), m.as_ref()).map_err(|_| ())?);
                Ok(())
            }
        }
    }

    fn solve(&mut self, b: &mut [f64]) -> Result<(), ()> {
        match self {
            LinSolver::Dense { n, a, piv, .. } => {
                dense_solve(*n, a, piv, b);
                Ok(())
            }
            LinSolver::Sparse { lu, rhs, .. } => {
                let Some(lu) = lu.as_ref() else {
                    return Err(());
                };
                for (i, v) in b.iter().enumerate() {
                    rhs[(i, 0)] = *v;
                }
                lu.solve_in_place(rhs.as_mut());
                for (i, v) in b.iter_mut().enumerate() {
                    *v = rhs[(i, 0)];
                }
                Ok(())
            }
        }
    }
}

/// In-place LU with partial pivoting of the row-major `n × n` matrix `a`.
fn dense_lu(n: usize, a: &mut [f64], piv: &mut [usize]) -> Result<(), ()> {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return Err(());
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            let l = a[i * n + k] / d;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    Ok(())
}

fn dense_solve(n: usize, a: &[f64], piv: &[usize], b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s / a[i * n + i];
    }
}
