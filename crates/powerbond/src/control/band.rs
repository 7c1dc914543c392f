//! Tracking across a frequency band: the largest sine amplitude the stroke and the valve
//! allow at each frequency, and the amplitude ratio, phase lag and RMS error of one
//! closed-loop run at one frequency.

use super::fit::{fit_sine, rms_difference, wrap_phase};

/// The amplitude limits of sine tests of a valve-controlled cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandLimits {
    /// Largest piston velocity the valve can feed (m/s): `Q_max / A`, the valve's flow at
    /// the full supply drop over the larger piston area.
    pub v_max: f64,
    /// Largest amplitude the stroke allows about the centre of the test (m).
    pub stroke_amplitude: f64,
    /// Fraction of `v_max` a test may use (1 = all; the rest is left for the pressure
    /// drop of the load and for the feedback), in (0, 1].
    pub margin: f64,
    /// An upper bound on the amplitude (m), e.g. the amplitude of a standard test.
    pub cap: Option<f64>,
}

impl BandLimits {
    /// The test amplitude at `frequency_hz` (m):
    /// `min(stroke_amplitude, margin v_max / (2 pi f), cap)`.
    pub fn amplitude(&self, frequency_hz: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        let a = self.stroke_amplitude.min(self.margin * self.v_max / w);
        match self.cap {
            Some(c) => a.min(c),
            None => a,
        }
    }
}

/// The rated flow of a servovalve at the full supply drop (m^3/s): the flow grows with the
/// square root of the drop, `Q_max = Q_N sqrt((P_S - P_T) / dP_N)`, with `Q_N` (m^3/s) the
/// rated flow at the total valve drop `dP_N` (Pa).
pub fn valve_max_flow(q_n: f64, dp_n: f64, p_s: f64, p_t: f64) -> f64 {
    q_n * ((p_s - p_t).max(0.0) / dp_n).sqrt()
}

/// The tracking figures at one frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandPoint {
    /// Drive frequency (Hz).
    pub frequency_hz: f64,
    /// Commanded amplitude (m).
    pub amplitude: f64,
    /// Amplitude ratio response / reference at the drive frequency (1).
    pub gain: f64,
    /// The same in dB.
    pub gain_db: f64,
    /// Phase of the response relative to the reference (deg, negative: the response lags).
    pub phase_deg: f64,
    /// RMS of reference - response over the whole periods after the transient (m).
    pub rms_error: f64,
    /// `rms_error` as a percentage of the amplitude.
    pub rms_error_percent: f64,
    /// Start of the measured window (s).
    pub t_from: f64,
    /// End of the measured window (s).
    pub t_to: f64,
}

/// Measure one sine run: fit `offset + a sin + b cos` at `frequency_hz` to the reference
/// `r` and the response `x` over the whole periods after `t_from`, and take the RMS of
/// `r - x` over the same window. `amplitude` (m) scales the percentage.
pub fn measure(
    t: &[f64],
    r: &[f64],
    x: &[f64],
    frequency_hz: f64,
    amplitude: f64,
    t_from: f64,
) -> Result<BandPoint, String> {
    let fr = fit_sine(t, r, frequency_hz, t_from)?;
    let fx = fit_sine(t, x, frequency_hz, t_from)?;
    if fr.amplitude <= 0.0 {
        return Err(format!(
            "the reference has no component at {frequency_hz} Hz"
        ));
    }
    let gain = fx.amplitude / fr.amplitude;
    let rms = rms_difference(t, r, x, fr.t_from, fr.t_to)
        .ok_or_else(|| format!("no samples in the window at {frequency_hz} Hz"))?;
    Ok(BandPoint {
        frequency_hz,
        amplitude,
        gain,
        gain_db: 20.0 * gain.log10(),
        phase_deg: wrap_phase(fx.phase - fr.phase).to_degrees(),
        rms_error: rms,
        rms_error_percent: 100.0 * rms / amplitude,
        t_from: fr.t_from,
        t_to: fr.t_to,
    })
}
