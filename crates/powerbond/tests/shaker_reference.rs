//! An independent reference for the simplified shaker (spec `shaker.md`, sections 2-6).
//!
//! The simplified model of `examples/shaker/models/simplified.toml` is built from library
//! components and solved by powerbond's BDF solver. Here the same physics is written
//! again as a plain, hand-coded ODE straight from the spec and integrated by two
//! integrators written in this file (an adaptive Dormand-Prince 5(4) with tight
//! tolerances, and a fixed-step classical RK4 as a convergence cross-check). The two
//! computations share nothing but the spec, so a sign, a term or a parameter that
//! differs between the bond graph and the spec shows up as a trajectory deviation.
//!
//! States of the reference (nine, as in the bond-graph model):
//! `i` (coil current), `x_v`, `x_v'` (spool), `p_A`, `p_B`, `x`, `v`, `z_e` (error
//! filter of the PID) and the PID integral. With the default gains `K_i = K_d = 0` the
//! last two do not reach `u`; they are kept so that the state counts match and so that
//! the controller law is the full one of spec section 5.
//!
//! **Stiffness and the explicit integrators.** The eigenvalues of the linearised model
//! along these trajectories:
//! - the hydraulic-mechanical mode `omega_h = sqrt(beta (A_A^2/V_A + A_B^2/V_B) / M)`,
//!   about 300 rad/s (a complex pair near the imaginary axis; single chambers
//!   `sqrt(beta A^2/(V M))` 180-250 rad/s over x in [0.15, 0.20] m);
//! - coil `R_c/L_c = 800 1/s`, PID filter `1/T_f = 500 1/s`, spool `omega_V = 205.6 rad/s`;
//! - the local chamber rates `beta_e/V * d(q)/dp` of the lands: small (order 1 1/s) at
//!   large land drops, but up to `beta/V_B * K_VPL |y| / sqrt(dp_lam)`, about 3e4 1/s,
//!   when a land drop falls into the regularised range `|dp| < dp_lam`; the relief valve
//!   (`beta K_rv / V`, about 9e3 1/s) and the cavitation knee (`beta/p_knee * |q|/V`)
//!   are of the same order or below. The worst case over the whole stroke is the dead
//!   volume alone: `beta/V_0 * K_VPL / sqrt(dp_lam)`, about 2.5e5 1/s.
//!
//! The stability limits of RK4 (real axis 2.78, imaginary axis 2.83) and of DP5 (about
//! 3.3 and 3.0) are therefore met with `h = 1e-6 s` for RK4 (`|lambda| h <= 0.25` even in
//! the worst case) and, for DP45, the error control keeps the step inside the stability
//! region (the step is also capped at 1e-4 s). The test measures the fastest diagonal
//! chamber rate along the trajectory and checks `h |lambda| < 1` for the RK4 step.

use powerbond::experiment::{read_experiment_str, run, FileSource};
use std::path::PathBuf;
use std::time::Instant;

#[path = "../benches/common/shaker_ode.rs"]
mod shaker_ode;
use shaker_ode::{Params, State, N, PA, PB, V, X, XV};

fn axpy(y: &State, h: f64, terms: &[(f64, &State)]) -> State {
    let mut out = *y;
    for (c, k) in terms {
        for j in 0..N {
            out[j] += h * c * k[j];
        }
    }
    out
}

/// Integration statistics.
#[derive(Debug, Default)]
struct Stats {
    steps: usize,
    rejected: usize,
    evals: usize,
    h_min: f64,
    h_max: f64,
}

/// Adaptive Dormand-Prince 5(4) (FSAL, local extrapolation), max-norm error control
/// `|err_j| <= atol_j + rtol max(|y_j|, |y_new_j|)`, step landing exactly on every
/// output instant. Returns the state at each instant of `t_out` (t_out[0] is the start).
fn dopri45(
    p: &Params,
    y0: State,
    t_out: &[f64],
    rtol: f64,
    atol: &State,
    h_cap: f64,
) -> (Vec<State>, Stats) {
    const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
    const A2: [f64; 1] = [0.2];
    const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
    const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
    const A5: [f64; 4] = [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ];
    const A6: [f64; 5] = [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ];
    const B: [f64; 6] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];
    // b - b_hat (error weights), seven stages
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    let mut st = Stats {
        h_min: f64::INFINITY,
        ..Stats::default()
    };
    let mut out = vec![y0];
    let mut t = t_out[0];
    let mut y = y0;
    let mut k1 = p.rhs(t, &y);
    st.evals += 1;
    let mut h: f64 = 1e-7;
    for &t_next in &t_out[1..] {
        while t < t_next {
            let last = t + h >= t_next * (1.0 - 1e-15);
            let hs = if last { t_next - t } else { h };
            let k2 = p.rhs(t + C[1] * hs, &axpy(&y, hs, &[(A2[0], &k1)]));
            let k3 = p.rhs(t + C[2] * hs, &axpy(&y, hs, &[(A3[0], &k1), (A3[1], &k2)]));
            let k4 = p.rhs(
                t + C[3] * hs,
                &axpy(&y, hs, &[(A4[0], &k1), (A4[1], &k2), (A4[2], &k3)]),
            );
            let k5 = p.rhs(
                t + C[4] * hs,
                &axpy(
                    &y,
                    hs,
                    &[(A5[0], &k1), (A5[1], &k2), (A5[2], &k3), (A5[3], &k4)],
                ),
            );
            let k6 = p.rhs(
                t + C[5] * hs,
                &axpy(
                    &y,
                    hs,
                    &[
                        (A6[0], &k1),
                        (A6[1], &k2),
                        (A6[2], &k3),
                        (A6[3], &k4),
                        (A6[4], &k5),
                    ],
                ),
            );
            let y_new = axpy(
                &y,
                hs,
                &[
                    (B[0], &k1),
                    (B[2], &k3),
                    (B[3], &k4),
                    (B[4], &k5),
                    (B[5], &k6),
                ],
            );
            let t_new = if last { t_next } else { t + hs };
            let k7 = p.rhs(t_new, &y_new);
            st.evals += 6;
            let ks = [&k1, &k2, &k3, &k4, &k5, &k6, &k7];
            let mut err: f64 = 0.0;
            for j in 0..N {
                let mut ej = 0.0;
                for (e, k) in E.iter().zip(ks.iter()) {
                    ej += e * k[j];
                }
                let sc = atol[j] + rtol * y[j].abs().max(y_new[j].abs());
                err = err.max((hs * ej).abs() / sc);
            }
            assert!(err.is_finite(), "DP45: non-finite error at t = {t}");
            let fac = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                t = t_new;
                y = y_new;
                k1 = k7;
                st.steps += 1;
                st.h_min = st.h_min.min(hs);
                st.h_max = st.h_max.max(hs);
                // Do not let a short landing step shrink the working step.
                h = if last {
                    h.max(hs * fac)
                } else {
                    hs * fac.min(5.0)
                }
                .min(h_cap);
            } else {
                st.rejected += 1;
                h = hs * fac.min(1.0);
                assert!(h > 1e-14, "DP45: step size underflow at t = {t}");
            }
        }
        out.push(y);
    }
    (out, st)
}

/// Fixed-step classical RK4 with (about) step `h`, landing on every output instant.
fn rk4(p: &Params, y0: State, t_out: &[f64], h: f64) -> Vec<State> {
    let mut out = vec![y0];
    let mut y = y0;
    for w in t_out.windows(2) {
        let n = ((w[1] - w[0]) / h).round().max(1.0) as usize;
        let hs = (w[1] - w[0]) / n as f64;
        for k in 0..n {
            let t = w[0] + k as f64 * hs;
            let k1 = p.rhs(t, &y);
            let k2 = p.rhs(t + 0.5 * hs, &axpy(&y, hs, &[(0.5, &k1)]));
            let k3 = p.rhs(t + 0.5 * hs, &axpy(&y, hs, &[(0.5, &k2)]));
            let k4 = p.rhs(t + hs, &axpy(&y, hs, &[(1.0, &k3)]));
            y = axpy(
                &y,
                hs,
                &[
                    (1.0 / 6.0, &k1),
                    (1.0 / 3.0, &k2),
                    (1.0 / 3.0, &k3),
                    (1.0 / 6.0, &k4),
                ],
            );
        }
        out.push(y);
    }
    out
}

/// Absolute tolerances of DP45, per state (scaled to the magnitude of each state).
const ATOL: State = [
    1e-13, // i (A)
    1e-11, // x_v
    1e-9,  // x_v'
    1e-4,  // p_A (Pa)
    1e-4,  // p_B (Pa)
    1e-12, // x (m)
    1e-11, // v (m/s)
    1e-12, // z_e (m)
    1e-13, // integral (m s)
];
const RTOL: f64 = 1e-10;
const H_RK4: f64 = 1e-6;

struct Model {
    t: Vec<f64>,
    cols: Vec<(String, Vec<f64>)>,
    n_states: usize,
    seconds: f64,
}

impl Model {
    fn col(&self, name: &str) -> &[f64] {
        &self
            .cols
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no column {name}"))
            .1
    }
}

/// Run a scenario file of examples/shaker/experiments through the library.
fn run_model(file: &str) -> Model {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker/experiments");
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let ex = read_experiment_str(&path.display().to_string(), &text).unwrap_or_else(|e| {
        panic!("{e}");
    });
    let res = run(&ex, &FileSource { dir }, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!(res.error.is_none(), "{file}: {:?}", res.error);
    let sim = res.sim.expect("a time experiment");
    assert!(sim.error.is_none(), "{file}: {:?}", sim.error);
    let cols = ["r", "x", "v", "p_A", "p_B", "x_v", "u"]
        .iter()
        .map(|c| {
            (
                c.to_string(),
                sim.column(c)
                    .unwrap_or_else(|| panic!("{file}: no column {c}")),
            )
        })
        .collect();
    Model {
        n_states: sim.states.first().map_or(0, |s| s.len()),
        t: sim.t,
        cols,
        seconds: res.seconds,
    }
}

/// The reference's output columns at each instant.
fn ref_columns(p: &Params, t: &[f64], ys: &[State]) -> Vec<(String, Vec<f64>)> {
    let pick = |f: &dyn Fn(f64, &State) -> f64| -> Vec<f64> {
        t.iter().zip(ys).map(|(&t, y)| f(t, y)).collect()
    };
    vec![
        ("r".into(), pick(&|t, _| p.reference(t).0)),
        ("x".into(), pick(&|_, y| y[X])),
        ("v".into(), pick(&|_, y| y[V])),
        ("p_A".into(), pick(&|_, y| y[PA])),
        ("p_B".into(), pick(&|_, y| y[PB])),
        ("x_v".into(), pick(&|_, y| y[XV])),
        ("u".into(), pick(&|t, y| p.control(t, y).0)),
    ]
}

/// Max |a - b| and the instant where it occurs.
fn max_dev(t: &[f64], a: &[f64], b: &[f64]) -> (f64, f64) {
    let mut worst = (0.0, 0.0);
    for ((&t, &a), &b) in t.iter().zip(a).zip(b) {
        let d = (a - b).abs();
        assert!(d.is_finite(), "non-finite value at t = {t}");
        if d > worst.0 {
            worst = (d, t);
        }
    }
    worst
}

/// One compared signal: name, max deviation, where, its bound, display unit and scale.
type Deviation = (&'static str, f64, f64, f64, &'static str, f64);

/// Max deviation of each compared signal between the model and a reference.
fn deviations(model: &Model, reference: &[(String, Vec<f64>)]) -> Vec<Deviation> {
    let get = |n: &str| &reference.iter().find(|(c, _)| c == n).unwrap().1;
    [
        ("r", 1e-12, "m", 1.0),
        ("x", BOUNDS.x, "mm", 1e3),
        ("v", BOUNDS.v, "mm/s", 1e3),
        ("p_A", BOUNDS.p, "MPa", 1e-6),
        ("p_B", BOUNDS.p, "MPa", 1e-6),
        ("x_v", BOUNDS.x_v, "", 1.0),
        ("u", BOUNDS.u, "", 1.0),
    ]
    .into_iter()
    .map(|(sig, bound, unit, scale)| {
        let (d, at) = max_dev(&model.t, model.col(sig), get(sig));
        (sig, d, at, bound, unit, scale)
    })
    .collect()
}

/// Bounds on |model - reference| at every output instant.
struct Bounds {
    x: f64,
    v: f64,
    p: f64,
    x_v: f64,
    u: f64,
}

const BOUNDS: Bounds = Bounds {
    x: 0.05e-3,
    v: 1e-4,
    p: 0.05e6,
    x_v: 1e-4,
    u: 1e-3,
};

struct Compared {
    p: Params,
    t: Vec<f64>,
    reference: Vec<(String, Vec<f64>)>,
    states: Vec<State>,
}

impl Compared {
    fn col(&self, name: &str) -> &[f64] {
        &self.reference.iter().find(|(n, _)| n == name).unwrap().1
    }
}

/// Integrate the reference, run the model, compare and assert.
fn compare(name: &str, file: &str, p: Params, t_end: f64) -> Compared {
    let clock = Instant::now();
    let model = run_model(file);
    let t = model.t.clone();
    assert!(
        (t[0]).abs() < 1e-12 && (t[t.len() - 1] - t_end).abs() < 1e-9,
        "{name}: output instants {} .. {}",
        t[0],
        t[t.len() - 1]
    );
    assert_eq!(
        t.len(),
        (t_end / 1e-3).round() as usize + 1,
        "{name}: 1 ms grid"
    );

    let y0 = p.initial();
    let clock_ref = Instant::now();
    let (ys, stats) = dopri45(&p, y0, &t, RTOL, &ATOL, 1e-4);
    let s_dp = clock_ref.elapsed().as_secs_f64();
    let clock_rk = Instant::now();
    let ys_rk4 = rk4(&p, y0, &t, H_RK4);
    let s_rk = clock_rk.elapsed().as_secs_f64();

    println!(
        "\n== {name}: model ({}) {:.2} s, {} states; reference DP45 {:.2} s ({} steps, {} rejected, {} evals, h in [{:.2e}, {:.2e}] s), RK4 h = {:.0e} s {:.2} s",
        file, model.seconds, model.n_states, s_dp, stats.steps, stats.rejected, stats.evals, stats.h_min, stats.h_max, H_RK4, s_rk
    );
    assert_eq!(
        model.n_states, N,
        "{name}: state count of the bond-graph model"
    );

    // 1. The two integrations of the reference agree (the reference is converged).
    let mut worst_rate: f64 = 0.0;
    for (k, (a, b)) in ys.iter().zip(&ys_rk4).enumerate() {
        let dx = (a[X] - b[X]).abs();
        let dp = (a[PA] - b[PA]).abs().max((a[PB] - b[PB]).abs());
        let dxv = (a[XV] - b[XV]).abs();
        assert!(
            dx < 1e-8 && dp < 100.0 && dxv < 1e-6,
            "{name}: DP45 and RK4 disagree at t = {}: dx {dx:e} m, dp {dp:e} Pa, dx_v {dxv:e}",
            t[k]
        );
        worst_rate = worst_rate.max(p.chamber_rate(t[k], a));
    }
    let conv = |j: usize| {
        ys.iter()
            .zip(&ys_rk4)
            .map(|(a, b)| (a[j] - b[j]).abs())
            .fold(0.0, f64::max)
    };
    println!(
        "   reference self-check DP45 vs RK4: x {:.2e} m, p_A {:.2e} Pa, p_B {:.2e} Pa, x_v {:.2e}; fastest chamber rate {:.3e} 1/s (RK4 h|lambda| = {:.3})",
        conv(X),
        conv(PA),
        conv(PB),
        conv(XV),
        worst_rate,
        worst_rate * H_RK4
    );
    assert!(
        worst_rate * H_RK4 < 1.0,
        "{name}: RK4 step near its stability limit"
    );

    // 2. Model against reference.
    let reference = ref_columns(&p, &t, &ys);
    let mut failures = Vec::new();
    for (sig, d, at, bound, unit, scale) in deviations(&model, &reference) {
        let ok = d <= bound;
        println!(
            "   {sig:>4}: max |model - reference| = {:.4e} {unit} at t = {at:.3} s (bound {:.1e} {unit}) {}",
            d * scale,
            bound * scale,
            if ok { "ok" } else { "FAIL" }
        );
        if !ok {
            failures.push(format!("{sig}: {:.4e} {unit} at t = {at:.3} s", d * scale));
        }
    }
    println!("   total wall time {:.2} s", clock.elapsed().as_secs_f64());
    assert!(
        failures.is_empty(),
        "{name}: the bond-graph model departs from the spec reference: {}",
        failures.join("; ")
    );
    Compared {
        p,
        t,
        reference,
        states: ys,
    }
}

/// Physical sanity of a reference trajectory: pressures between the vapour pressure and
/// the cracking pressure (no relief flow), position inside the stroke.
fn sane(c: &Compared, name: &str) {
    let p = &c.p;
    let (mut p_min, mut p_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for y in &c.states {
        for k in [PA, PB] {
            p_min = p_min.min(y[k]);
            p_max = p_max.max(y[k]);
        }
        assert!(
            y[X] > 0.0 && y[X] < p.stroke(),
            "{name}: piston at {}",
            y[X]
        );
    }
    println!(
        "   reference pressures in [{:.4} MPa, {:.4} MPa]",
        p_min * 1e-6,
        p_max * 1e-6
    );
    assert!(p_min > p.p_vap && p_max < p.p_crack, "{name}: pressures");
}

#[test]
fn shaker_step_matches_reference() {
    let c = compare("step", "step.toml", Params::step(), 1.0);
    sane(&c, "step");
    // The reference itself: no overshoot above 1 %, 2 % settling under 0.3 s, steady
    // error under 0.1 mm (spec section 8), final value 0.20 m.
    let x = c.col("x");
    let (x0, target) = (0.15, 0.20);
    let peak = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let overshoot = (peak - target) / (target - x0) * 100.0;
    let band = 0.02 * (target - x0);
    let settle =
        c.t.iter()
            .zip(x)
            .rev()
            .find(|(_, &x)| (x - target).abs() > band)
            .map_or(0.0, |(&t, _)| t);
    let last = *x.last().unwrap();
    println!(
        "   reference: x(1 s) = {last:.6} m, overshoot {overshoot:.3} %, 2 % settling {settle:.3} s, max p_A {:.3} MPa",
        c.col("p_A").iter().cloned().fold(f64::NEG_INFINITY, f64::max) * 1e-6
    );
    assert!((last - target).abs() < 1e-4, "reference settles at 0.20 m");
    assert!(overshoot < 1.0, "reference overshoot {overshoot} %");
    assert!(settle < 0.3, "reference settling {settle} s");
    // It moved: the valve opened fully at the start (u saturated) and the piston
    // travelled the whole 50 mm.
    assert!(c.col("u")[0] == 1.0, "u saturates at the step");
    assert!(x.iter().any(|&x| x > 0.199));
}

#[test]
fn shaker_sine_matches_reference() {
    let c = compare("sine", "sine.toml", Params::sine(), 2.0);
    sane(&c, "sine");
    // The reference tracks the sine: RMS error over t >= 0.5 s under 6 % of 0.02 m.
    let (mut sum, mut n) = (0.0, 0);
    let mut x_max = f64::NEG_INFINITY;
    for ((&t, &x), &r) in c.t.iter().zip(c.col("x")).zip(c.col("r")) {
        if t >= 0.5 {
            sum += (x - r) * (x - r);
            n += 1;
            x_max = x_max.max(x);
        }
    }
    let rms = (sum / n as f64).sqrt() / 0.02 * 100.0;
    println!("   reference: RMS tracking error (t >= 0.5 s) {rms:.3} % of the amplitude, max x {x_max:.5} m");
    assert!(rms < 6.0, "reference RMS error {rms} %");
    assert!(x_max > 0.165, "the piston follows the sine");
}

/// The comparison discriminates: references with one term or parameter changed from the
/// spec (a plausible implementation slip) land outside the bounds against the model.
#[test]
fn shaker_reference_detects_slips() {
    let model = run_model("step.toml");
    let base = Params::step();
    let mutants: Vec<(&str, Params)> = vec![
        (
            "friction b +10 %",
            Params {
                b: 2200.0,
                ..base.clone()
            },
        ),
        (
            "rated flow Q_N +2 %",
            Params {
                q_n: base.q_n * 1.02,
                ..base.clone()
            },
        ),
        (
            "bulk modulus beta -10 %",
            Params {
                beta: 1.35e9,
                ..base.clone()
            },
        ),
        (
            "load mass M_L +2 %",
            Params {
                m_l: 510.0,
                ..base.clone()
            },
        ),
        (
            "spool omega_V +5 %",
            Params {
                omega_v: base.omega_v * 1.05,
                ..base.clone()
            },
        ),
        (
            "valve ratio rho_V = 1.1",
            Params {
                rho_v: 1.1,
                ..base.clone()
            },
        ),
        (
            "coil L_c +20 %",
            Params {
                l_c: 0.06,
                ..base.clone()
            },
        ),
        (
            "K_p +2 %",
            Params {
                k_p: 40.8,
                ..base.clone()
            },
        ),
        (
            "no bulk-modulus knee (p_knee = 0)",
            Params {
                p_knee: 0.0,
                ..base.clone()
            },
        ),
        (
            "leakage x 27 (c_r x 3)",
            Params {
                c_r: 30e-6,
                ..base.clone()
            },
        ),
        (
            "dead volume V_B0 +20 %",
            Params {
                v_b0: 2.4e-5,
                ..base.clone()
            },
        ),
        // c_r^3 < 0: the leakage A -> B with the wrong sign
        (
            "leakage sign reversed",
            Params {
                c_r: -10e-6,
                ..base.clone()
            },
        ),
        (
            "no leakage",
            Params {
                c_r: 0.0,
                ..base.clone()
            },
        ),
    ];
    let mut caught = 0;
    for (what, p) in &mutants {
        let (ys, _) = dopri45(p, p.initial(), &model.t, 1e-8, &ATOL, 1e-4);
        let out: Vec<String> = deviations(&model, &ref_columns(p, &model.t, &ys))
            .iter()
            .filter(|d| d.1 > d.3)
            .map(|d| format!("{} {:.3e} {}", d.0, d.1 * d.5, d.4))
            .collect();
        println!("   mutant {what}: outside the bounds: {}", out.join(", "));
        if !out.is_empty() {
            caught += 1;
        }
    }
    assert_eq!(caught, mutants.len(), "every slip is detected");
}
