//! Amplitude and phase of a periodic response at one known frequency: a least-squares
//! fit of `c + a sin(w t) + b cos(w t)` over whole periods.

/// The fit of `y(t) ~ offset + amplitude sin(w t + phase)` at `w = 2 pi frequency_hz`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SineFit {
    /// Drive frequency (Hz).
    pub frequency_hz: f64,
    /// Amplitude (unit of the signal).
    pub amplitude: f64,
    /// Phase (rad) of `sin(w t + phase)`, in (-pi, pi].
    pub phase: f64,
    /// Mean (unit of the signal).
    pub offset: f64,
    /// Start of the window used (s).
    pub t_from: f64,
    /// End of the window used (s); `t_to - t_from` is a whole number of periods.
    pub t_to: f64,
    /// Number of samples in the window.
    pub samples: usize,
}

/// Fit `offset + a sin(w t) + b cos(w t)` (`w = 2 pi frequency_hz`) by least squares to the
/// samples `(t[i], y[i])` with `t >= t_from`, over the largest whole number of periods that
/// fits in the data after `t_from` (at least one). Samples need not be evenly spaced.
///
/// Errors name what is wrong: a non-positive frequency, fewer than one period of data
/// after `t_from`, fewer than 8 samples in the window, or non-finite samples.
pub fn fit_sine(t: &[f64], y: &[f64], frequency_hz: f64, t_from: f64) -> Result<SineFit, String> {
    if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
        return Err(format!(
            "sine fit: the frequency must be positive (got {frequency_hz} Hz)"
        ));
    }
    if t.len() != y.len() {
        return Err(format!(
            "sine fit: {} times but {} values",
            t.len(),
            y.len()
        ));
    }
    let period = 1.0 / frequency_hz;
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    let start = t
        .iter()
        .position(|&ti| ti >= t_from - 1e-12)
        .ok_or_else(|| {
            format!("sine fit: no samples after t = {t_from} s (the run ends at {t_last} s)")
        })?;
    let t0 = t[start];
    let periods = ((t_last - t0) / period + 1e-9).floor();
    if periods < 1.0 {
        return Err(format!(
            "sine fit at {frequency_hz} Hz: less than one period ({period} s) of data after t = {t0} s (the run ends at {t_last} s)"
        ));
    }
    let t_to = t0 + periods * period;
    let w = 2.0 * std::f64::consts::PI * frequency_hz;
    // Normal equations of [1, sin, cos]; the window ends half a sample before a repeat of
    // the first sample so evenly spaced data covers whole periods exactly once.
    let dt_tail = if start + 1 < t.len() {
        0.5 * (t[start + 1] - t[start])
    } else {
        0.0
    };
    let mut m = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    let mut n = 0usize;
    for (&ti, &yi) in t[start..].iter().zip(&y[start..]) {
        if ti > t_to - dt_tail {
            break;
        }
        if !(ti.is_finite() && yi.is_finite()) {
            return Err(format!(
                "sine fit: a non-finite sample at t = {ti} s (value {yi})"
            ));
        }
        let phi = [1.0, (w * ti).sin(), (w * ti).cos()];
        for r in 0..3 {
            rhs[r] += phi[r] * yi;
            for c in 0..3 {
                m[r][c] += phi[r] * phi[c];
            }
        }
        n += 1;
    }
    if n < 8 {
        return Err(format!(
            "sine fit at {frequency_hz} Hz: only {n} samples in the window [{t0}, {t_to}] s (at least 8 needed; shorten the output interval)"
        ));
    }
    let sol = solve3(m, rhs).ok_or_else(|| {
        format!("sine fit at {frequency_hz} Hz: the samples do not resolve sine and cosine (the output interval aliases the frequency)")
    })?;
    let (c, a, b) = (sol[0], sol[1], sol[2]);
    Ok(SineFit {
        frequency_hz,
        amplitude: a.hypot(b),
        phase: b.atan2(a),
        offset: c,
        t_from: t0,
        t_to,
        samples: n,
    })
}

/// Solve a 3x3 system by Gaussian elimination with partial pivoting (`None` if singular).
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    let scale = m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    for k in 0..3 {
        let p = (k..3).max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))?;
        if m[p][k].abs() <= 1e-12 * scale {
            return None;
        }
        m.swap(k, p);
        r.swap(k, p);
        for i in k + 1..3 {
            let f = m[i][k] / m[k][k];
            let row_k = m[k];
            for (v, &pivot) in m[i].iter_mut().zip(&row_k).skip(k) {
                *v -= f * pivot;
            }
            r[i] -= f * r[k];
        }
    }
    let mut x = [0.0; 3];
    for k in (0..3).rev() {
        let s: f64 = (k + 1..3).map(|j| m[k][j] * x[j]).sum();
        x[k] = (r[k] - s) / m[k][k];
    }
    Some(x)
}

/// The phase difference `a - b` wrapped into (-pi, pi] (rad).
pub fn wrap_phase(d: f64) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    let mut x = d % tau;
    if x > std::f64::consts::PI {
        x -= tau;
    } else if x <= -std::f64::consts::PI {
        x += tau;
    }
    x
}

/// Root mean square of `a[i] - b[i]` over the samples with `t_from <= t[i] < t_to`
/// (`None` when the window holds no sample).
pub fn rms_difference(t: &[f64], a: &[f64], b: &[f64], t_from: f64, t_to: f64) -> Option<f64> {
    let mut s = 0.0;
    let mut n = 0usize;
    for ((&ti, &ai), &bi) in t.iter().zip(a).zip(b) {
        if ti >= t_from - 1e-12 && ti < t_to - 1e-12 {
            s += (ai - bi).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}
