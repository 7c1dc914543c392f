//! Drive iteration (time-waveform replication): the update of a drive correction from
//! the error of one run through the inverse of the linearised closed loop, with a
//! learning gain and a zero-phase low-pass filter, in the frequency domain.
//!
//! The correction is a Fourier series over the record length `T`:
//! `c(t) = sum_k (alpha_k cos(omega_k t) + beta_k sin(omega_k t))`, `omega_k = 2 pi k / T`,
//! written as the complex coefficient `C_k = alpha_k - i beta_k` (`c = sum Re(C_k e^{i omega_k t})`).
//! After a run with error `e = r - y` and Fourier coefficients `E_k`:
//!
//! ```text
//! C_k <- C_k + gain Q(f_k) E_k / T(i omega_k),   Q(f) = 1 / (1 + (f / f_c)^8)
//! ```
//!
//! `T` is the closed loop from the correction to the response, `Q` the magnitude of a
//! fourth-order Butterworth filter run forwards and backwards (zero phase). With an exact
//! `T`, `gain = 1` removes the error below `f_c` in one iteration; a mismatch (the
//! nonlinear plant about a moving operating point) converges when
//! `|1 - gain Q T_true / T| < 1`.

use std::f64::consts::PI;

/// A complex number (re, im).
pub type Cx = (f64, f64);

/// The zero-phase filter magnitude `1 / (1 + (f / f_c)^8)` (1).
pub fn zero_phase_filter(f_hz: f64, f_c: f64) -> f64 {
    1.0 / (1.0 + (f_hz / f_c).powi(8))
}

/// Fourier coefficients `E_k` (k = 0..n_bins) of the samples `e[i]` at `t[i]` over one
/// period `period` starting at `t0`: `E_0 = mean`, `E_k = (2 / N) sum e_i exp(-i omega_k (t_i - t0))`.
/// The samples must be evenly spaced and cover `[t0, t0 + period)`; those at or after
/// `t0 + period` are left out.
pub fn fourier(t: &[f64], e: &[f64], t0: f64, period: f64, n_bins: usize) -> Vec<Cx> {
    let idx: Vec<usize> = (0..t.len().min(e.len()))
        .filter(|&i| t[i] >= t0 - 1e-12 && t[i] < t0 + period - 1e-9)
        .collect();
    let n = idx.len().max(1) as f64;
    (0..=n_bins)
        .map(|k| {
            let w = 2.0 * PI * k as f64 / period;
            let (mut re, mut im) = (0.0, 0.0);
            for &i in &idx {
                let a = w * (t[i] - t0);
                re += e[i] * a.cos();
                im -= e[i] * a.sin();
            }
            let f = if k == 0 { 1.0 / n } else { 2.0 / n };
            (re * f, im * f)
        })
        .collect()
}

/// The series `sum Re(C_k exp(i omega_k (t - t0)))` at `t`.
pub fn series(c: &[Cx], t: f64, t0: f64, period: f64) -> f64 {
    c.iter()
        .enumerate()
        .map(|(k, &(re, im))| {
            let a = 2.0 * PI * k as f64 / period * (t - t0);
            re * a.cos() - im * a.sin()
        })
        .sum()
}

/// One learning step: `C_k += gain Q(f_k) E_k / T_k` for every bin (`t_k` the closed
/// loop's response at bin k, `f_k = k / period`). A bin whose `|T_k|` is below `1e-6` is
/// left unchanged (the loop does not pass it).
pub fn update(c: &mut [Cx], e: &[Cx], t_k: &[Cx], period: f64, gain: f64, f_c: f64) {
    for k in 0..c.len().min(e.len()).min(t_k.len()) {
        let (tr, ti) = t_k[k];
        let m2 = tr * tr + ti * ti;
        if m2 < 1e-12 {
            continue;
        }
        let q = gain * zero_phase_filter(k as f64 / period, f_c);
        // E / T = E conj(T) / |T|^2
        let (er, ei) = e[k];
        let re = (er * tr + ei * ti) / m2;
        let im = (ei * tr - er * ti) / m2;
        c[k].0 += q * re;
        c[k].1 += q * im;
    }
}
