//! Frequency response of a [`LinearModel`]: Bode data, refined peak, bandwidth, phase
//! crossing, gain and phase margins, poles (with natural frequency and damping) and zeros.
//!
//! `H(s) = C (sI - A)^-1 B + D` for one input and one output is evaluated at `s = j 2 pi f`
//! by a complex LU factorization of `sI - A` with partial pivoting per frequency (no matrix
//! inverse). Frequencies are in Hz, angular frequencies in rad/s, magnitudes in dB
//! (`20 log10 |H|`) unless named otherwise, phases in degrees.

use super::{AnalysisError, LinearModel};
use faer::linalg::solvers::Solve;
use faer::Mat;
use std::f64::consts::PI;

/// A complex number (`num_complex::Complex<f64>`, as re-exported by faer).
pub type Complex64 = faer::c64;

/// The single-input single-output part of a linear model.
#[derive(Clone, Debug, PartialEq)]
struct Siso {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    input: String,
    output: String,
}

impl Siso {
    fn new(lm: &LinearModel, input: &str, output: &str) -> Result<Self, AnalysisError> {
        let i = lm.input_index(input)?;
        let o = lm.output_index(output)?;
        let n = lm.n_states();
        let ok = lm.a.len() == n
            && lm.a.iter().all(|r| r.len() == n)
            && lm.b.len() == n
            && lm.b.iter().all(|r| r.len() > i)
            && lm.c.get(o).is_some_and(|r| r.len() == n)
            && lm.d.get(o).is_some_and(|r| r.len() > i);
        if !ok {
            return Err(AnalysisError::InvalidArgument(
                "the linear model's matrices do not match its state, input and output names".into(),
            ));
        }
        let b: Vec<f64> = lm.b.iter().map(|r| r[i]).collect();
        let c = &lm.c[o];
        // Keep the states that the input reaches and the output sees, through exactly
        // non-zero entries: the others do not take part in H(s) (an exact reduction), and
        // leaving them out keeps sI - A regular at their poles (e.g. H(0) with an
        // integrator that feeds nothing back).
        let keep = coupled_states(&lm.a, &b, c);
        Ok(Siso {
            a: keep
                .iter()
                .map(|&r| keep.iter().map(|&k| lm.a[r][k]).collect())
                .collect(),
            b: keep.iter().map(|&r| b[r]).collect(),
            c: keep.iter().map(|&k| c[k]).collect(),
            d: lm.d[o][i],
            input: input.to_string(),
            output: output.to_string(),
        })
    }

    /// H(s), or None when it is not finite.
    fn eval(&self, s: Complex64) -> Option<Complex64> {
        let n = self.b.len();
        if n == 0 {
            return Some(Complex64::new(self.d, 0.0));
        }
        let m = Mat::<Complex64>::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { Complex64::new(0.0, 0.0) };
            diag - Complex64::new(self.a[i][j], 0.0)
        });
        let rhs = Mat::<Complex64>::from_fn(n, 1, |i, _| Complex64::new(self.b[i], 0.0));
        let x = m.partial_piv_lu().solve(&rhs);
        let mut h = Complex64::new(self.d, 0.0);
        for (i, ci) in self.c.iter().enumerate() {
            h += x[(i, 0)] * *ci;
        }
        (h.re.is_finite() && h.im.is_finite()).then_some(h)
    }

    fn at_hz(&self, f: f64) -> Result<Complex64, AnalysisError> {
        self.eval(Complex64::new(0.0, 2.0 * PI * f)).ok_or_else(|| {
            AnalysisError::SingularResponse {
                input: self.input.clone(),
                output: self.output.clone(),
                frequency_hz: f,
            }
        })
    }
}

/// The states (sorted) that are reachable from the input column `b` and observed by the
/// output row `c` along exactly non-zero entries of `a` (`a[i][j] != 0`: state `j` drives
/// the derivative of state `i`).
fn coupled_states(a: &[Vec<f64>], b: &[f64], c: &[f64]) -> Vec<usize> {
    let n = b.len();
    let closure = |start: Vec<bool>, forward: bool| -> Vec<bool> {
        let mut set = start;
        let mut stack: Vec<usize> = (0..n).filter(|&k| set[k]).collect();
        while let Some(j) = stack.pop() {
            for k in 0..n {
                let entry = if forward { a[k][j] } else { a[j][k] };
                if !set[k] && entry != 0.0 {
                    set[k] = true;
                    stack.push(k);
                }
            }
        }
        set
    };
    let reached = closure(b.iter().map(|v| *v != 0.0).collect(), true);
    let seen = closure(c.iter().map(|v| *v != 0.0).collect(), false);
    (0..n).filter(|&k| reached[k] && seen[k]).collect()
}

/// `H(j 2 pi f)` from `input` to `output` of `lm` at one frequency `frequency_hz` (Hz).
pub fn response_at(
    lm: &LinearModel,
    input: &str,
    output: &str,
    frequency_hz: f64,
) -> Result<Complex64, AnalysisError> {
    if !frequency_hz.is_finite() {
        return Err(AnalysisError::NonFinite {
            what: "frequency".into(),
            index: None,
            value: frequency_hz,
        });
    }
    Siso::new(lm, input, output)?.at_hz(frequency_hz)
}

/// The static gain `H(0) = D - C A^-1 B` from `input` to `output`, or `None` when `A` is
/// singular (an integrator: the gain is infinite or undefined).
pub fn dc_gain(lm: &LinearModel, input: &str, output: &str) -> Result<Option<f64>, AnalysisError> {
    Ok(Siso::new(lm, input, output)?
        .eval(Complex64::new(0.0, 0.0))
        .map(|h| h.re))
}

/// A frequency response on a logarithmic grid.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyResponse {
    /// Input name.
    pub input: String,
    /// Output name.
    pub output: String,
    /// Grid frequencies (Hz), logarithmically spaced, first `f_min`, last `f_max`.
    pub frequency_hz: Vec<f64>,
    /// H(j 2 pi f) at each grid frequency (output units per input unit).
    pub response: Vec<Complex64>,
    /// 20 log10 |H| (dB).
    pub magnitude_db: Vec<f64>,
    /// Phase (degrees), unwrapped: continuous along the grid, the first value in (-180, 180].
    pub phase_deg: Vec<f64>,
    siso: Siso,
}

/// The frequency response of `lm` from `input` to `output` at `points` frequencies
/// logarithmically spaced from `f_min_hz` to `f_max_hz` (Hz, `0 < f_min < f_max`,
/// `points >= 2`).
pub fn bode(
    lm: &LinearModel,
    input: &str,
    output: &str,
    f_min_hz: f64,
    f_max_hz: f64,
    points: usize,
) -> Result<FrequencyResponse, AnalysisError> {
    if !(f_min_hz.is_finite() && f_max_hz.is_finite() && f_min_hz > 0.0 && f_max_hz > f_min_hz) {
        return Err(AnalysisError::InvalidArgument(format!(
            "frequency range [{f_min_hz}, {f_max_hz}] Hz: need 0 < f_min < f_max, both finite"
        )));
    }
    if points < 2 {
        return Err(AnalysisError::InvalidArgument(format!(
            "a frequency grid needs at least 2 points, got {points}"
        )));
    }
    let siso = Siso::new(lm, input, output)?;
    let ratio = f_max_hz / f_min_hz;
    let frequency_hz: Vec<f64> = (0..points)
        .map(|k| {
            if k + 1 == points {
                f_max_hz
            } else {
                f_min_hz * ratio.powf(k as f64 / (points - 1) as f64)
            }
        })
        .collect();
    let response = frequency_hz
        .iter()
        .map(|&f| siso.at_hz(f))
        .collect::<Result<Vec<_>, _>>()?;
    let magnitude_db = response.iter().map(|h| 20.0 * h.norm().log10()).collect();
    let mut phase_deg: Vec<f64> = Vec::with_capacity(points);
    for h in &response {
        let raw = h.im.atan2(h.re).to_degrees();
        let p = match phase_deg.last() {
            None if raw <= -180.0 => raw + 360.0,
            None => raw,
            Some(&prev) => unwrap_near(raw, prev),
        };
        phase_deg.push(p);
    }
    Ok(FrequencyResponse {
        input: input.to_string(),
        output: output.to_string(),
        frequency_hz,
        response,
        magnitude_db,
        phase_deg,
        siso,
    })
}

/// `raw + 360 k` nearest `near`.
fn unwrap_near(raw: f64, near: f64) -> f64 {
    raw + 360.0 * ((near - raw) / 360.0).round()
}

/// The largest magnitude of a frequency response.
#[derive(Clone, Debug, PartialEq)]
pub struct Peak {
    /// Frequency of the peak (Hz).
    pub frequency_hz: f64,
    /// |H| at the peak (absolute, output units per input unit).
    pub magnitude: f64,
    /// 20 log10 |H| at the peak (dB).
    pub magnitude_db: f64,
    /// True when the largest grid value is at an end of the grid (no interior maximum was
    /// refined; the true peak may lie outside the grid).
    pub at_edge: bool,
}

/// Gain and phase margins of a loop transfer function `L = H` (negative feedback).
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// `-20 log10 |L|` at the phase crossover (dB); `None` when the phase does not cross
    /// -180 deg (mod 360) on the grid.
    pub gain_margin_db: Option<f64>,
    /// Where the phase crosses -180 deg (mod 360), refined (Hz).
    pub phase_crossover_hz: Option<f64>,
    /// `180 + phase(L)` at the gain crossover, in (-180, 180] (deg); `None` when |L| does not
    /// cross 1 on the grid.
    pub phase_margin_deg: Option<f64>,
    /// Where |L| crosses 1 (0 dB), refined (Hz).
    pub gain_crossover_hz: Option<f64>,
}

const REFINE_ITERS: usize = 200;

impl FrequencyResponse {
    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.frequency_hz.len()
    }

    /// True for an empty grid (never produced by [`bode`]).
    pub fn is_empty(&self) -> bool {
        self.frequency_hz.is_empty()
    }

    /// |H| (absolute) at each grid frequency.
    pub fn magnitude(&self) -> Vec<f64> {
        self.response.iter().map(|h| h.norm()).collect()
    }

    /// CSV with header `frequency_hz,magnitude_db,phase_deg`, one line per grid point.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("frequency_hz,magnitude_db,phase_deg\n");
        for k in 0..self.len() {
            s.push_str(&format!(
                "{},{},{}\n",
                self.frequency_hz[k], self.magnitude_db[k], self.phase_deg[k]
            ));
        }
        s
    }

    /// |H| at `f` (Hz), exact (not interpolated).
    fn mag(&self, f: f64) -> Result<f64, AnalysisError> {
        Ok(self.siso.at_hz(f)?.norm())
    }

    /// Phase at `f` (Hz), unwrapped to the branch nearest `near` (deg).
    fn phase_near(&self, f: f64, near: f64) -> Result<f64, AnalysisError> {
        let h = self.siso.at_hz(f)?;
        Ok(unwrap_near(h.im.atan2(h.re).to_degrees(), near))
    }

    /// The peak magnitude: the largest grid value, refined by golden-section search on
    /// |H| (in log frequency) between its grid neighbours.
    pub fn peak(&self) -> Result<Peak, AnalysisError> {
        let mags = self.magnitude();
        let mut k = 0;
        for (i, m) in mags.iter().enumerate() {
            if *m > mags[k] {
                k = i;
            }
        }
        let last = mags.len().saturating_sub(1);
        if k == 0 || k == last {
            return Ok(Peak {
                frequency_hz: self.frequency_hz[k],
                magnitude: mags[k],
                magnitude_db: 20.0 * mags[k].log10(),
                at_edge: true,
            });
        }
        let (mut lo, mut hi) = (self.frequency_hz[k - 1].ln(), self.frequency_hz[k + 1].ln());
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let mut m1 = self.mag(x1.exp())?;
        let mut m2 = self.mag(x2.exp())?;
        for _ in 0..REFINE_ITERS {
            if hi - lo <= 1e-14 * hi.abs().max(1.0) {
                break;
            }
            if m1 < m2 {
                lo = x1;
                x1 = x2;
                m1 = m2;
                x2 = lo + g * (hi - lo);
                m2 = self.mag(x2.exp())?;
            } else {
                hi = x2;
                x2 = x1;
                m2 = m1;
                x1 = hi - g * (hi - lo);
                m1 = self.mag(x1.exp())?;
            }
        }
        let (f, m) = if m1 >= m2 {
            (x1.exp(), m1)
        } else {
            (x2.exp(), m2)
        };
        let (f, m) = if m >= mags[k] {
            (f, m)
        } else {
            (self.frequency_hz[k], mags[k])
        };
        Ok(Peak {
            frequency_hz: f,
            magnitude: m,
            magnitude_db: 20.0 * m.log10(),
            at_edge: false,
        })
    }

    /// The low-frequency gain the bandwidth refers to: |H(0)| when `A` is invertible,
    /// else |H| at the first grid frequency.
    pub fn low_frequency_gain(&self) -> f64 {
        match self.siso.eval(Complex64::new(0.0, 0.0)) {
            Some(h) => h.norm(),
            None => self.response.first().map_or(0.0, |h| h.norm()),
        }
    }

    /// The -3 dB bandwidth (Hz): the first frequency where |H| falls below the
    /// low-frequency gain divided by sqrt(2) (half power, -3.01 dB), refined by bisection.
    /// `None` when it does not happen on the grid (or the low-frequency gain is zero).
    pub fn bandwidth_hz(&self) -> Result<Option<f64>, AnalysisError> {
        let g0 = self.low_frequency_gain();
        if !(g0 > 0.0 && g0.is_finite()) {
            return Ok(None);
        }
        let target = g0 / 2f64.sqrt();
        let mags = self.magnitude();
        if mags.first().is_some_and(|m| *m < target) {
            return Ok(None);
        }
        match mags.iter().position(|m| *m < target) {
            Some(k) => Ok(Some(
                self.bisect(k, |s, f| Ok(s.mag(f)?.ln() - target.ln()))?,
            )),
            None => Ok(None),
        }
    }

    /// The first frequency (Hz) where the unwrapped phase crosses `phase_deg` (e.g. -90),
    /// refined by bisection; `None` when it does not cross on the grid.
    pub fn phase_crossing_hz(&self, phase_deg: f64) -> Result<Option<f64>, AnalysisError> {
        for k in 1..self.len() {
            let (p0, p1) = (
                self.phase_deg[k - 1] - phase_deg,
                self.phase_deg[k] - phase_deg,
            );
            if p0 == 0.0 {
                return Ok(Some(self.frequency_hz[k - 1]));
            }
            if p0 * p1 <= 0.0 {
                let f = self.bisect_phase(k, phase_deg)?;
                return Ok(Some(f));
            }
        }
        Ok(None)
    }

    /// Gain and phase margins, reading this response as a loop transfer function.
    pub fn margins(&self) -> Result<Margins, AnalysisError> {
        let mags = self.magnitude();
        let mut gain_crossover_hz = None;
        let mut phase_margin_deg = None;
        for k in 1..mags.len() {
            let (a, b) = (mags[k - 1].ln(), mags[k].ln());
            if a == 0.0 || a * b < 0.0 || b == 0.0 {
                let f = if a == 0.0 {
                    self.frequency_hz[k - 1]
                } else if b == 0.0 {
                    self.frequency_hz[k]
                } else {
                    self.bisect(k, |s, f| Ok(s.mag(f)?.ln()))?
                };
                let near = 0.5 * (self.phase_deg[k - 1] + self.phase_deg[k]);
                let ph = self.phase_near(f, near)?;
                let mut pm = 180.0 + ph;
                pm -= 360.0 * (pm / 360.0).round();
                if pm <= -180.0 {
                    pm += 360.0;
                }
                gain_crossover_hz = Some(f);
                phase_margin_deg = Some(pm);
                break;
            }
        }
        let mut phase_crossover_hz = None;
        let mut gain_margin_db = None;
        for k in 1..self.len() {
            let (p0, p1) = (self.phase_deg[k - 1], self.phase_deg[k]);
            // the odd multiple of 180 between them, if any
            let lo = p0.min(p1);
            let hi = p0.max(p1);
            let m = ((hi - 180.0) / 360.0).floor() * 360.0 + 180.0; // largest 180 + 360 j <= hi
            if m >= lo && hi > lo {
                let f = self.bisect_phase(k, m)?;
                phase_crossover_hz = Some(f);
                gain_margin_db = Some(-20.0 * self.mag(f)?.log10());
                break;
            }
        }
        Ok(Margins {
            gain_margin_db,
            phase_crossover_hz,
            phase_margin_deg,
            gain_crossover_hz,
        })
    }

    /// Bisection in log frequency between grid points k-1 and k on a function whose sign
    /// differs at the two ends.
    fn bisect(
        &self,
        k: usize,
        g: impl Fn(&Self, f64) -> Result<f64, AnalysisError>,
    ) -> Result<f64, AnalysisError> {
        let (mut lo, mut hi) = (self.frequency_hz[k - 1].ln(), self.frequency_hz[k].ln());
        let glo = g(self, lo.exp())?;
        for _ in 0..REFINE_ITERS {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let gm = g(self, mid.exp())?;
            if gm == 0.0 {
                return Ok(mid.exp());
            }
            if (gm < 0.0) == (glo < 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok((0.5 * (lo + hi)).exp())
    }

    fn bisect_phase(&self, k: usize, target: f64) -> Result<f64, AnalysisError> {
        let (p0, p1) = (self.phase_deg[k - 1], self.phase_deg[k]);
        let (l0, l1) = (self.frequency_hz[k - 1].ln(), self.frequency_hz[k].ln());
        self.bisect(k, move |s, f| {
            // unwrap to the branch nearest the linear interpolation of the bracket
            let w = (f.ln() - l0) / (l1 - l0);
            let near = p0 + w * (p1 - p0);
            Ok(s.phase_near(f, near)? - target)
        })
    }
}

/// The poles of `lm`: the eigenvalues of `A` (rad/s), sorted by increasing natural
/// frequency then imaginary part.
pub fn poles(lm: &LinearModel) -> Result<Vec<Complex64>, AnalysisError> {
    let n = lm.n_states();
    if lm.a.len() != n || lm.a.iter().any(|r| r.len() != n) {
        return Err(AnalysisError::InvalidArgument(
            "the A matrix is not square with one row per state".into(),
        ));
    }
    if n == 0 {
        return Ok(vec![]);
    }
    let a = balanced(&lm.a);
    let a = Mat::<f64>::from_fn(n, n, |i, j| a[i][j]);
    let mut p = a
        .eigenvalues()
        .map_err(|_| AnalysisError::Eigen("the eigenvalue iteration of A".into()))?;
    sort_complex(&mut p);
    Ok(p)
}

/// `D^-1 A D` with a diagonal `D` of powers of 2 that makes each row and column of
/// similar size (Parlett and Reinsch): the eigenvalues are unchanged, but computed far more
/// accurately for models that mix scales (pressures in Pa next to positions in m give
/// entries from 1e-5 to 1e10; unbalanced, a pole of such a model can be off by 1 %).
fn balanced(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    let mut a = a.to_vec();
    for _ in 0..200 {
        let mut converged = true;
        for i in 0..n {
            let mut c: f64 = (0..n).filter(|&j| j != i).map(|j| a[j][i].abs()).sum();
            let mut r: f64 = (0..n).filter(|&j| j != i).map(|j| a[i][j].abs()).sum();
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * s {
                converged = false;
                for row in a.iter_mut() {
                    row[i] *= f;
                }
                for v in a[i].iter_mut() {
                    *v /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    a
}

fn sort_complex(p: &mut [Complex64]) {
    p.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
}

/// One mode: a real pole, or a complex-conjugate pair (represented by the pole with
/// positive imaginary part).
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// The pole (rad/s).
    pub pole: Complex64,
    /// True for a complex pair.
    pub oscillatory: bool,
    /// Natural frequency |p| (rad/s).
    pub natural_frequency_rad_s: f64,
    /// Natural frequency |p| / (2 pi) (Hz).
    pub natural_frequency_hz: f64,
    /// Damping ratio -Re(p) / |p| (1 for a stable real pole, negative when unstable, NaN
    /// for a pole at the origin).
    pub damping_ratio: f64,
    /// Time constant -1 / Re(p) (s); infinite for Re(p) = 0, negative when unstable.
    pub time_constant_s: f64,
}

impl Mode {
    /// A pole whose real part is within this fraction of its modulus counts as on the
    /// imaginary axis (round-off of the eigenvalue iteration: a lossless LC pair at
    /// |p| = 2e4 rad/s comes out with Re p = 2.8e-14).
    pub const ROUND_OFF: f64 = 1e-9;

    /// True when the mode grows: `Re p > ROUND_OFF * |p|` (a scaled test, so that a
    /// lossless pole with a real part of round-off size is not called unstable).
    pub fn is_unstable(&self) -> bool {
        self.pole.re > Self::ROUND_OFF * self.pole.norm()
    }

    /// True when `|Re p| <= ROUND_OFF * |p|`: neither growing nor decaying (lossless);
    /// its time constant is then round-off, not a property of the model.
    pub fn on_imaginary_axis(&self) -> bool {
        self.pole.re.abs() <= Self::ROUND_OFF * self.pole.norm()
    }
}

/// The modes of `lm`: one per real pole and one per complex-conjugate pair, in the order of
/// [`poles`]. A pole counts as real when |Im p| <= 1e-10 |p|.
pub fn modes(lm: &LinearModel) -> Result<Vec<Mode>, AnalysisError> {
    let p = poles(lm)?;
    let mut out = Vec::new();
    for z in p {
        let wn = z.norm();
        let real = z.im.abs() <= 1e-10 * wn;
        if !real && z.im < 0.0 {
            continue;
        }
        let pole = if real { Complex64::new(z.re, 0.0) } else { z };
        out.push(Mode {
            pole,
            oscillatory: !real,
            natural_frequency_rad_s: wn,
            natural_frequency_hz: wn / (2.0 * PI),
            damping_ratio: if wn > 0.0 { -z.re / wn } else { f64::NAN },
            time_constant_s: -1.0 / z.re,
        });
    }
    Ok(out)
}

/// The finite zeros (rad/s) of the transfer function from `input` to `output`: the finite
/// generalized eigenvalues of the Rosenbrock pencil `([A B; C D], [I 0; 0 0])` by QZ, on
/// the states the input reaches and the output sees (see [`response_at`]'s reduction).
/// Eigenvalues with |z| > 1e8 (1 + ||[A B; C D]||) count as infinite. A zero that cancels a
/// pole because that mode is uncontrollable or unobservable (a decoupling zero, found by
/// the rank tests `sigma_min([A - zI, B])`, `sigma_min([A - zI; C])` <= 1e-8 (1 + ||[A B; C D]||))
/// is left out, so what remains are the zeros of the transfer function. Two modes with
/// the same pole of which only one is decoupled are beyond this test (the zero is dropped).
pub fn zeros(lm: &LinearModel, input: &str, output: &str) -> Result<Vec<Complex64>, AnalysisError> {
    let s = Siso::new(lm, input, output)?;
    let n = s.b.len();
    let m = Mat::<f64>::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
        (true, true) => s.a[i][j],
        (true, false) => s.b[i],
        (false, true) => s.c[j],
        (false, false) => s.d,
    });
    let e = Mat::<f64>::from_fn(n + 1, n + 1, |i, j| if i == j && i < n { 1.0 } else { 0.0 });
    let norm = (0..n + 1)
        .flat_map(|i| (0..n + 1).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)] * m[(i, j)])
        .sum::<f64>()
        .sqrt();
    let gev = m
        .generalized_eigen(&e)
        .map_err(|_| AnalysisError::Eigen("the QZ iteration of the Rosenbrock pencil".into()))?;
    let (sa, sb) = (gev.S_a().column_vector(), gev.S_b().column_vector());
    let mut z = Vec::new();
    for k in 0..n + 1 {
        let (alpha, beta) = (sa[k], sb[k]);
        let scale = alpha.norm().max(beta.norm());
        if scale == 0.0 || (alpha.norm() <= 1e-12 * norm.max(1.0) && beta.norm() <= 1e-12) {
            continue; // 0/0: singular pencil
        }
        if beta.norm() == 0.0 {
            continue;
        }
        let v = alpha / beta;
        if v.re.is_finite() && v.im.is_finite() && v.norm() <= 1e8 * (1.0 + norm) {
            let v = if v.im.abs() <= 1e-10 * v.norm() {
                Complex64::new(v.re, 0.0)
            } else {
                v
            };
            if !decoupling(&s, v, 1e-8 * (1.0 + norm))? {
                z.push(v);
            }
        }
    }
    sort_complex(&mut z);
    Ok(z)
}

/// True when `z` is an input- or output-decoupling zero of `s`: `[A - zI, B]` or
/// `[A - zI; C]` loses rank (smallest singular value at most `tol`).
fn decoupling(s: &Siso, z: Complex64, tol: f64) -> Result<bool, AnalysisError> {
    let n = s.b.len();
    let azi = |i: usize, j: usize| {
        let d = if i == j { z } else { Complex64::new(0.0, 0.0) };
        Complex64::new(s.a[i][j], 0.0) - d
    };
    let input = Mat::<Complex64>::from_fn(n, n + 1, |i, j| {
        if j < n {
            azi(i, j)
        } else {
            Complex64::new(s.b[i], 0.0)
        }
    });
    let output = Mat::<Complex64>::from_fn(n + 1, n, |i, j| {
        if i < n {
            azi(i, j)
        } else {
            Complex64::new(s.c[j], 0.0)
        }
    });
    for m in [input, output] {
        let sv = m
            .singular_values()
            .map_err(|_| AnalysisError::Eigen("the SVD of a rank test of a zero".into()))?;
        if sv.last().is_some_and(|v| *v <= tol) {
            return Ok(true);
        }
    }
    Ok(false)
}
