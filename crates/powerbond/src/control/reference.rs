//! Band-limited random displacement profiles for drive iteration: a multisine (sines on
//! the harmonics of `1 / duration` between `f_min` and `f_max` with seeded random phases
//! and a flat velocity spectrum) faded in and out by a C6-smooth window, with exact
//! derivatives up to the sixth (the inverse feedforward needs them).

use rand_chacha::rand_core::SeedableRng;
use rand_distr::Distribution;

/// Highest derivative order the profile provides.
pub const ORDER: usize = 6;

/// A multisine profile `r(t) = w(t) sum_k a_k sin(omega_k t + phi_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Multisine {
    /// Angular frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Amplitudes (m).
    pub amplitude: Vec<f64>,
    /// Phases (rad).
    pub phase: Vec<f64>,
    /// Length of the profile (s); the window is 0 outside `[0, duration]`.
    pub duration: f64,
    /// Fade-in and fade-out time of the window (s).
    pub fade: f64,
}

impl Multisine {
    /// The profile on the harmonics `k / duration` in `[f_min, f_max]` (Hz), phases
    /// uniform in `[0, 2 pi)` drawn from ChaCha8 seeded with `seed`, equal velocity
    /// amplitudes scaled so that the velocity of the un-faded sum has the RMS `v_rms`
    /// (m/s). Errors name the bad argument.
    pub fn new(
        seed: u64,
        f_min: f64,
        f_max: f64,
        duration: f64,
        fade: f64,
        v_rms: f64,
    ) -> Result<Multisine, String> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(format!("duration must be positive (got {duration} s)"));
        }
        if !(f_min.is_finite() && f_max.is_finite() && f_min > 0.0 && f_max >= f_min) {
            return Err(format!(
                "the band must satisfy 0 < f_min <= f_max (got {f_min} .. {f_max} Hz)"
            ));
        }
        if !(fade.is_finite() && fade >= 0.0 && 2.0 * fade <= duration) {
            return Err(format!(
                "fade must be in [0, duration / 2] (got {fade} s for {duration} s)"
            ));
        }
        if !(v_rms.is_finite() && v_rms >= 0.0) {
            return Err(format!("v_rms must be non-negative (got {v_rms} m/s)"));
        }
        let df = 1.0 / duration;
        let k0 = (f_min / df - 1e-9).ceil() as u64;
        let k1 = (f_max / df + 1e-9).floor() as u64;
        if k1 < k0 {
            return Err(format!(
                "no harmonic of 1/duration = {df} Hz lies in {f_min} .. {f_max} Hz"
            ));
        }
        let n = (k1 - k0 + 1) as usize;
        if n > 5000 {
            return Err(format!(
                "{n} sines (band {f_min} .. {f_max} Hz over {duration} s); at most 5000"
            ));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let uni =
            rand_distr::Uniform::new(0.0, 2.0 * std::f64::consts::PI).map_err(|e| e.to_string())?;
        let vel = v_rms * (2.0 / n as f64).sqrt();
        let mut m = Multisine {
            omega: Vec::with_capacity(n),
            amplitude: Vec::with_capacity(n),
            phase: Vec::with_capacity(n),
            duration,
            fade,
        };
        for k in k0..=k1 {
            let w = 2.0 * std::f64::consts::PI * k as f64 * df;
            m.omega.push(w);
            m.amplitude.push(vel / w);
            m.phase.push(uni.sample(&mut rng));
        }
        Ok(m)
    }

    /// The n-th derivative (n <= [`ORDER`]) of the un-faded sum at `t`.
    pub fn sum_derivative(&self, n: usize, t: f64) -> f64 {
        let mut s = 0.0;
        for ((&w, &a), &p) in self.omega.iter().zip(&self.amplitude).zip(&self.phase) {
            let arg = w * t + p + n as f64 * std::f64::consts::FRAC_PI_2;
            s += a * w.powi(n as i32) * arg.sin();
        }
        s
    }

    /// The n-th derivative (n <= [`ORDER`]) of the window at `t` (1/s^n).
    pub fn window_derivative(&self, n: usize, t: f64) -> f64 {
        let (d, f) = (self.duration, self.fade);
        if f == 0.0 {
            return if n == 0 && (0.0..=d).contains(&t) {
                1.0
            } else {
                0.0
            };
        }
        if t <= 0.0 || t >= d {
            0.0
        } else if t < f {
            smooth_step_derivative(n, t / f) / f.powi(n as i32)
        } else if t > d - f {
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            sign * smooth_step_derivative(n, (d - t) / f) / f.powi(n as i32)
        } else if n == 0 {
            1.0
        } else {
            0.0
        }
    }

    /// The n-th derivative (n <= [`ORDER`]) of the profile at `t` (m/s^n), by Leibniz's rule.
    pub fn derivative(&self, n: usize, t: f64) -> f64 {
        (0..=n)
            .map(|k| binomial(n, k) * self.window_derivative(k, t) * self.sum_derivative(n - k, t))
            .sum()
    }
}

/// `C(n, k)`.
pub fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Coefficients (ascending powers of s) of the C6 smooth step
/// `S(s) = s^7 sum_{m=0}^{6} C(6+m, m) C(13, 6-m) (-s)^m` on [0, 1]: `S(0) = 0`, `S(1) = 1`,
/// its first six derivatives vanish at both ends.
pub fn smooth_step_coefficients() -> [f64; 14] {
    let mut c = [0.0; 14];
    for m in 0..=6usize {
        let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
        c[7 + m] = sign * binomial(6 + m, m) * binomial(13, 6 - m);
    }
    c
}

/// The coefficients of the n-th derivative of a polynomial given by ascending coefficients.
pub fn polynomial_derivative(c: &[f64], n: usize) -> Vec<f64> {
    let mut c = c.to_vec();
    for _ in 0..n {
        c = c
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, &v)| i as f64 * v)
            .collect();
    }
    c
}

/// The n-th derivative of the smooth step at `s` in [0, 1] (with respect to s).
pub fn smooth_step_derivative(n: usize, s: f64) -> f64 {
    let c = polynomial_derivative(&smooth_step_coefficients(), n);
    c.iter().rev().fold(0.0, |acc, &v| acc * s + v)
}
