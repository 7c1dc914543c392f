//! Evaluating the monitors (guard rails) of a run into [`Warning`]s: see
//! [`crate::monitor`] for the idea.

use crate::compile::{EnergyColumns, System};
use crate::solve::SolverOptions;
use std::fmt;

/// A guard rail that held during a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// The monitor's name, or `energy_balance`.
    pub name: String,
    /// What it means.
    pub message: String,
    /// First output instant at which it held (s).
    pub first_t: f64,
    /// Last output instant at which it held (s).
    pub last_t: f64,
    /// Output instants at which it held.
    pub count: usize,
    /// Output instants of the run.
    pub of: usize,
    /// The most extreme value of the quantity while it held (for the energy balance: the
    /// largest |residual|, J).
    pub extreme: f64,
    /// The limit at that instant.
    pub limit: f64,
    /// `<` or `>`.
    pub symbol: &'static str,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} (from t = {} s to t = {} s, {} of {} output instants; extreme {:.6e} {} limit {:.6e})",
            self.name,
            self.message,
            short_time(self.first_t),
            short_time(self.last_t),
            self.count,
            self.of,
            self.extreme,
            self.symbol,
            self.limit
        )
    }
}

/// A time (s) for a message: at most 9 decimals (ns), trailing zeros dropped, so that an
/// output instant like 0.013000000000000001 reads 0.013.
fn short_time(t: f64) -> String {
    let s = format!("{t:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// The energy balance tolerance relative to the energy turned over: the residual
/// `E_stored - E_stored(0) - E_in + E_diss` is flagged when `|residual| >
/// energy_tolerance(rtol) * S + 1e-12 J`, with `S` the largest of `|E_stored|`,
/// `|E_stored - E_stored(0)|`, `E_in` and `E_diss` so far. `max(1000 rtol, 1e-6)`: the quadratures carry the
/// integrator's local error, which accumulates over the run.
pub fn energy_tolerance(rtol: f64) -> f64 {
    (1000.0 * rtol).max(1e-6)
}

/// Collect the warnings of a run: each monitor of `sys` at each output instant `(t[k],
/// x[k])`, and the energy balance from the energy columns of `rows` when there are any.
pub fn evaluate(
    sys: &System,
    t: &[f64],
    x: &[Vec<f64>],
    rows: &[Vec<f64>],
    opts: &SolverOptions,
) -> Vec<Warning> {
    let mut acc = Accumulator::new(sys, opts);
    for ((tk, xk), r) in t.iter().zip(x).zip(rows) {
        acc.push(*tk, xk, r);
    }
    acc.finish()
}

/// The warnings of a run gathered one output instant at a time, for a result that is
/// streamed rather than kept: [`evaluate`] is this over a kept result, and gives the same
/// warnings.
pub struct Accumulator<'a> {
    sys: &'a System,
    found: Vec<Option<Warning>>,
    buf: Vec<f64>,
    /// Output instants seen.
    n: usize,
    energy: Option<EnergyAcc<'a>>,
}

/// The running state of the energy balance check.
struct EnergyAcc<'a> {
    ec: &'a EnergyColumns,
    tol: f64,
    e0: Option<f64>,
    scale: f64,
    w: Option<Warning>,
}

impl<'a> Accumulator<'a> {
    /// Nothing seen yet; the energy balance tolerance comes from `opts.rtol`.
    pub fn new(sys: &'a System, opts: &SolverOptions) -> Accumulator<'a> {
        let n_mon = sys.monitors().len();
        Accumulator {
            sys,
            found: vec![None; n_mon],
            buf: vec![0.0; 2 * n_mon],
            n: 0,
            energy: sys.energy.as_ref().map(|ec| EnergyAcc {
                ec,
                tol: energy_tolerance(opts.rtol),
                e0: None,
                scale: 0.0,
                w: None,
            }),
        }
    }

    /// One output instant: time `t` (s), state `x`, outputs `row`.
    pub fn push(&mut self, t: f64, x: &[f64], row: &[f64]) {
        self.n += 1;
        let sys = self.sys;
        let mons = sys.monitors();
        if !mons.is_empty() {
            sys.monitor_values(t, x, &mut self.buf);
            for (i, m) in mons.iter().enumerate() {
                let (v, lim) = (self.buf[2 * i], self.buf[2 * i + 1]);
                if !m.kind.holds(v, lim) {
                    continue;
                }
                let w = self.found[i].get_or_insert_with(|| Warning {
                    name: m.name.clone(),
                    message: m.message.clone(),
                    first_t: t,
                    last_t: t,
                    count: 0,
                    of: 0,
                    extreme: v,
                    limit: lim,
                    symbol: m.kind.symbol(),
                });
                w.last_t = t;
                w.count += 1;
                // "more extreme": further past the limit.
                if (v - lim).abs() > (w.extreme - w.limit).abs() {
                    w.extreme = v;
                    w.limit = lim;
                }
            }
        }
        if let Some(e) = &mut self.energy {
            e.push(t, row);
        }
    }

    /// The warnings, each with the number of output instants seen.
    pub fn finish(self) -> Vec<Warning> {
        let n = self.n;
        let mut out: Vec<Warning> = self.found.into_iter().flatten().collect();
        out.extend(self.energy.and_then(|e| e.w));
        for w in &mut out {
            w.of = n;
        }
        out
    }
}

impl EnergyAcc<'_> {
    fn push(&mut self, tk: f64, r: &[f64]) {
        let ec = self.ec;
        let e0 = *self.e0.get_or_insert(r[ec.stored]);
        let s = r[ec.stored]
            .abs()
            .max((r[ec.stored] - e0).abs())
            .max(r[ec.e_in].abs())
            .max(r[ec.e_diss].abs());
        if s.is_finite() {
            self.scale = self.scale.max(s);
        }
        let res = r[ec.residual].abs();
        let lim = self.tol * self.scale + 1e-12;
        if res.is_nan() || res <= lim {
            return;
        }
        let tol = self.tol;
        let w = self.w.get_or_insert_with(|| Warning {
            name: "energy_balance".into(),
            message: format!(
                "the energy balance residual E_stored - E_stored(0) - E_in + E_diss exceeds {tol:e} of the energy turned over: the solution is not accurate (tighten rtol/atol or shorten the fixed step)"
            ),
            first_t: tk,
            last_t: tk,
            count: 0,
            of: 0,
            extreme: res,
            limit: lim,
            symbol: ">",
        });
        w.last_t = tk;
        w.count += 1;
        if res > w.extreme {
            w.extreme = res;
            w.limit = lim;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::short_time;

    #[test]
    fn times_in_messages_are_short() {
        assert_eq!(short_time(0.013000000000000001), "0.013");
        assert_eq!(short_time(0.0), "0");
        assert_eq!(short_time(-0.0), "0");
        assert_eq!(short_time(2.5), "2.5");
        assert_eq!(short_time(1e-10), "0");
        assert_eq!(short_time(0.1234567894), "0.123456789");
    }
}
