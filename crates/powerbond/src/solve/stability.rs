//! Is a fixed step within the stability the model allows? (issue #20 item 8)
//!
//! A fixed-step run never rejects a step, so a step beyond the stability of the scheme
//! for the model's eigenvalues gives a wrong answer that looks like any other: RK4
//! blows up or oscillates when `h |λ|` leaves its stability region (about 2.78 on the
//! negative real axis, 2.83 on the imaginary one), and the linearly implicit Euler turns
//! a growing mode `e^(λ t)` (λ > 0) into a decaying one with the wrong sign once
//! `h λ >= 1` (its amplification `1 / (1 - h λ)`). [`fixed_step_check`] looks at the
//! eigenvalues of the Jacobian at the start and says when the step is beyond them.

use super::{counted, FixedScheme, Method, OdeSystem};
use faer::Mat;

/// Largest `h |λ|` RK4 is taken to be stable for (its real-axis limit 2.785).
pub const RK4_LIMIT: f64 = 2.78;

/// Largest `h λ` for a growing real mode the linearly implicit Euler is taken to follow
/// (at 1 its amplification is infinite, beyond it has the wrong sign).
pub const EULER_GROWTH_LIMIT: f64 = 0.5;

/// Most states for which the eigenvalues are computed (a dense eigenvalue problem);
/// larger models are not checked.
pub const MAX_CHECKED_STATES: usize = 400;

/// A message, `h |λ|` (RK4) or `h Re(λ)` (Euler) and its limit, when `method` is a fixed step beyond the stability the eigenvalues of the
/// Jacobian of `sys` at (`t0`, `x0`) allow; `None` when it is within, when the method is
/// not a fixed step, or when the model is too large to check ([`MAX_CHECKED_STATES`]).
pub fn fixed_step_check(
    sys: &dyn OdeSystem,
    t0: f64,
    x0: &[f64],
    method: Method,
) -> Option<(String, f64, f64)> {
    let Method::FixedStep { scheme, h } = method else {
        return None;
    };
    let n = sys.n_states();
    if n == 0 || n > MAX_CHECKED_STATES {
        return None;
    }
    let (pattern, vals) = counted::jacobian_at(sys, t0, x0)?;
    let mut a = Mat::<f64>::zeros(n, n);
    for (&(i, j), v) in pattern.iter().zip(&vals) {
        a[(i, j)] += *v;
    }
    let eig = a.eigenvalues().ok()?;
    match scheme {
        FixedScheme::Rk4 => {
            let worst = eig.iter().max_by(|p, q| p.norm().total_cmp(&q.norm()))?;
            let r = h * worst.norm();
            (r > RK4_LIMIT).then(|| {
                format!(
                    "the fixed step h = {} s is beyond RK4's stability: the Jacobian at t = {} s has the eigenvalue {:.4e}{:+.4e}i 1/s, h |lambda| = {r:.3e} > {RK4_LIMIT} (RK4's stability limit); the result is not to be trusted: take h below {:.3e} s or an implicit method",
                    super::fmt_time(h),
                    super::fmt_time(t0),
                    worst.re,
                    worst.im,
                    RK4_LIMIT / worst.norm()
                )
            })
            .map(|m| (m, r, RK4_LIMIT))
        }
        FixedScheme::LinearlyImplicitEuler => {
            let worst = eig.iter().max_by(|p, q| p.re.total_cmp(&q.re))?;
            let r = h * worst.re;
            (r > EULER_GROWTH_LIMIT).then(|| {
                format!(
                    "the fixed step h = {} s is too long for a growing mode of the model: the Jacobian at t = {} s has the eigenvalue {:.4e}{:+.4e}i 1/s, h Re(lambda) = {r:.3e} > {EULER_GROWTH_LIMIT}; the linearly implicit Euler step damps such a mode{} instead of following its growth: take h below {:.3e} s or an adaptive method",
                    super::fmt_time(h),
                    super::fmt_time(t0),
                    worst.re,
                    worst.im,
                    if r >= 1.0 { " and flips its sign" } else { "" },
                    EULER_GROWTH_LIMIT / worst.re
                )
            })
            .map(|m| (m, r, EULER_GROWTH_LIMIT))
        }
    }
}
