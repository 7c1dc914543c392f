//! A counting, caching view of an [`OdeSystem`] shared by all steppers.

use std::cell::{Cell, RefCell};

use super::OdeSystem;

/// Wraps the model: counts rhs/Jacobian calls, remembers the first non-finite rhs output, and
/// caches the last Jacobian so repeated Jacobian-vector products at the same `(t, x)` (how
/// `diffsol` assembles its matrix) cost one model Jacobian.
pub(crate) struct Counted<'a> {
    pub sys: &'a dyn OdeSystem,
    pub n: usize,
    pub pattern: Vec<(usize, usize)>,
    pub rhs_evals: Cell<usize>,
    pub jac_evals: Cell<usize>,
    /// First (t, index) at which rhs or the Jacobian returned a non-finite value since the
    /// last [`Counted::take_nonfinite`].
    nonfinite: Cell<Option<(f64, usize)>>,
    /// The latest (t, x) with a finite x at which rhs returned a non-finite value (kept
    /// for the failure report: which element's law produced it).
    pub last_bad: RefCell<Option<(f64, Vec<f64>)>>,
    cache: RefCell<JacCache>,
}

struct JacCache {
    valid: bool,
    t: f64,
    x: Vec<f64>,
    values: Vec<f64>,
}

impl<'a> Counted<'a> {
    pub fn new(sys: &'a dyn OdeSystem, pattern: Vec<(usize, usize)>) -> Self {
        let n = sys.n_states();
        let nnz = pattern.len();
        Counted {
            sys,
            n,
            pattern,
            rhs_evals: Cell::new(0),
            jac_evals: Cell::new(0),
            nonfinite: Cell::new(None),
            last_bad: RefCell::new(None),
            cache: RefCell::new(JacCache {
                valid: false,
                t: 0.0,
                x: vec![0.0; n],
                values: vec![0.0; nnz],
            }),
        }
    }

    pub fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.rhs_evals.set(self.rhs_evals.get() + 1);
        self.sys.rhs(t, x, dx);
        // One branch-free pass over dx on every call (it vectorises); x is looked at only
        // when dx has a non-finite value, which is rare. The first version scanned x twice
        // and dx twice per call: 3 % of a 2,009-state hose line's solve.
        if !all_finite(dx) && all_finite(x) {
            if self.nonfinite.get().is_none() {
                if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
                    self.nonfinite.set(Some((t, i)));
                }
            }
            *self.last_bad.borrow_mut() = Some((t, x.to_vec()));
        }
    }

    pub fn take_nonfinite(&self) -> Option<(f64, usize)> {
        self.nonfinite.take()
    }

    /// Jacobian values at (t, x), evaluated once per distinct point.
    pub fn with_jacobian<R>(&self, t: f64, x: &[f64], f: impl FnOnce(&[f64]) -> R) -> R {
        let mut c = self.cache.borrow_mut();
        let same = c.valid
            && c.t.to_bits() == t.to_bits()
            && c.x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            self.jac_evals.set(self.jac_evals.get() + 1);
            c.values.iter_mut().for_each(|v| *v = 0.0);
            self.sys.jacobian(t, x, &mut c.values);
            c.t = t;
            c.x.copy_from_slice(x);
            c.valid = true;
            if self.nonfinite.get().is_none() && x.iter().all(|v| v.is_finite()) {
                if let Some(k) = c.values.iter().position(|v| !v.is_finite()) {
                    self.nonfinite.set(Some((t, self.pattern[k].0)));
                }
            }
        }
        f(&c.values)
    }

    /// y = J(t, x) v.
    pub fn jvp(&self, t: f64, x: &[f64], v: &[f64], y: &mut [f64]) {
        let pattern = &self.pattern;
        self.with_jacobian(t, x, |vals| {
            y.iter_mut().for_each(|e| *e = 0.0);
            for (k, &(r, c)) in pattern.iter().enumerate() {
                y[r] += vals[k] * v[c];
            }
        });
    }
}

/// Whether every value is finite, without an early exit (the loop vectorises).
fn all_finite(v: &[f64]) -> bool {
    v.iter().fold(true, |ok, e| ok & e.is_finite())
}

/// A sparse matrix as its (row, col) pattern and the values at those entries.
pub(crate) type SparseValues = (Vec<(usize, usize)>, Vec<f64>);

/// The Jacobian's pattern and values at (t, x), `None` when a value is not finite.
pub(crate) fn jacobian_at(sys: &dyn OdeSystem, t: f64, x: &[f64]) -> Option<SparseValues> {
    let pattern = sys.jacobian_pattern();
    let mut vals = vec![0.0; pattern.len()];
    sys.jacobian(t, x, &mut vals);
    if vals.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some((pattern, vals))
}

/// Spectral-radius estimate of the sparse matrix (`pattern`, `vals`) of size `n`, by
/// Gelfand's formula `ρ = lim ||A^k v||^(1/k)`: 80 power iterations from a fixed start
/// vector, and the geometric mean of the growth factors `||A v_k|| / ||v_k||` over the
/// last 60 (`(||A^80 v|| / ||A^20 v||)^(1/60)`). The mean, unlike the largest single
/// growth factor, is not inflated by the non-normal transient of a badly scaled matrix
/// (an LC ladder with `1/C = 1e9`, `1/L = 1e-3` has `||A|| = 1e9` but `ρ = 2 / sqrt(L C)`),
/// and averages the oscillation of complex pairs out: on a matrix whose dominant
/// eigenvalues have one modulus it converges to that modulus.
pub(crate) fn spectral_radius_of(n: usize, pattern: &[(usize, usize)], vals: &[f64]) -> f64 {
    const ITERS: usize = 80;
    const SKIP: usize = 20;
    if n == 0 {
        return 0.0;
    }
    let mut v: Vec<f64> = (0..n)
        .map(|i| 1.0 + 0.37 * ((i as f64) * 1.3).sin())
        .collect();
    let mut w = vec![0.0; n];
    let norm = |a: &[f64]| a.iter().map(|e| e * e).sum::<f64>().sqrt();
    let mut log_sum = 0.0;
    let mut counted = 0usize;
    let mut largest: f64 = 0.0;
    for it in 0..ITERS {
        let nv = norm(&v);
        if nv == 0.0 || !nv.is_finite() {
            break;
        }
        v.iter_mut().for_each(|e| *e /= nv);
        w.iter_mut().for_each(|e| *e = 0.0);
        for (k, &(r, c)) in pattern.iter().enumerate() {
            if r < n && c < n {
                w[r] += vals[k] * v[c];
            }
        }
        let g = norm(&w);
        if !g.is_finite() {
            return f64::INFINITY;
        }
        largest = largest.max(g);
        if g == 0.0 {
            // A v = 0: nilpotent on this start (or zero): nothing grows.
            return if counted == 0 {
                0.0
            } else {
                (log_sum / counted as f64).exp()
            };
        }
        if it >= SKIP {
            log_sum += g.ln();
            counted += 1;
        }
        std::mem::swap(&mut v, &mut w);
    }
    if counted == 0 {
        return largest;
    }
    (log_sum / counted as f64).exp()
}

/// Lightly damped oscillatory 2x2 couplings of the Jacobian faster than `omega_min` (rad/s).
///
/// A pair of states (i, j) with `J_ij J_ji < 0` exchanges energy like a C and an I element
/// on one bond: alone, it oscillates at `omega = sqrt(-J_ij J_ji)` with the decay rate
/// `sigma = -(J_ii + J_jj) / 2`, damping ratio `zeta = sigma / omega`. Counted when
/// `omega > omega_min` and `zeta < 0.3` (each unordered pair once). A lumped line of N
/// segments has 2N - 1 such pairs; a valve spool or a mass on an oil column has one each.
pub(crate) fn oscillatory_pairs(pattern: &[(usize, usize)], vals: &[f64], omega_min: f64) -> usize {
    // pattern is sorted by (column, row)
    let at = |r: usize, c: usize| -> f64 {
        pattern
            .binary_search_by_key(&(c, r), |&(pr, pc)| (pc, pr))
            .map(|k| vals[k])
            .unwrap_or(0.0)
    };
    let mut count = 0;
    for (k, &(r, c)) in pattern.iter().enumerate() {
        if r >= c {
            continue;
        }
        let prod = vals[k] * at(c, r);
        if prod.is_nan() || prod >= 0.0 {
            continue;
        }
        let omega = (-prod).sqrt();
        let sigma = -0.5 * (at(r, r) + at(c, c));
        if omega > omega_min && sigma < 0.3 * omega {
            count += 1;
        }
    }
    count
}
