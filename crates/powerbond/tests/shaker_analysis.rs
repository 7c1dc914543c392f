//! The shaker's position loop about mid-stroke (spec sections 3, 5, 6): the hydraulic
//! natural frequency against omega_h^2 = beta/M (A_A^2/V_A + A_B^2/V_B) and against a
//! hand-written linear model of the cylinder, the gain and phase margins of the default
//! controller against an independent evaluation of L(jw) and against the closed-loop
//! poles at the critical gain, and the linear against the nonlinear step response.
//!
//! The operating point is the steady state at the reference position: Newton from a 1 s
//! simulation of the model at rest, with the controller's integral held (K_i = 0: it feeds
//! nothing back and drifts with the ~13 um steady error).

use powerbond::analysis::{
    bode, linearize, modes, poles, state_at, steady_state_with, Complex64, LinearModel, Mode,
    SteadyStateOptions,
};
use powerbond::compile::{compile, CompileOptions, System};
use powerbond::sim::simulate_from;
use powerbond::solve::{Method, SolverOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

// ---- spec values (shared/spec/shaker.md), written out independently of the model files
const BETA: f64 = 1.5e9; // Pa
const P_S: f64 = 21e6; // Pa
const D_P: f64 = 0.0635; // m
const D_R: f64 = 0.04445; // m
const STROKE: f64 = 0.29; // m
const V0: f64 = 2e-5; // m^3, dead volume of each chamber
const M: f64 = 502.5; // kg, piston + rod + load
const B_VISC: f64 = 2000.0; // N s/m
const MU: f64 = 867.0 * 27e-6; // Pa s
const C_R: f64 = 10e-6; // m
const L_PISTON: f64 = 0.01; // m
const P_VAP: f64 = -1e5; // Pa
const P_KNEE: f64 = 1e5; // Pa
const Q_N: f64 = 38e-3 / 60.0; // m^3/s
const DP_N: f64 = 7e6; // Pa
const DP_LAM: f64 = 1e4; // Pa
const ZETA_V: f64 = 0.48;
const OMEGA_V: f64 = 205.6; // rad/s
const TAU_COIL: f64 = 0.05 / 40.0; // s, L_c / R_c
const K_P: f64 = 40.0; // 1/m

fn a_a() -> f64 {
    PI / 4.0 * D_P * D_P
}

fn a_b() -> f64 {
    a_a() - PI / 4.0 * D_R * D_R
}

/// omega_h = sqrt(beta/M (A_A^2/V_A + A_B^2/V_B)) at position x (rad/s).
fn omega_h(x: f64) -> f64 {
    let v_a = V0 + a_a() * x;
    let v_b = V0 + a_b() * (STROKE - x);
    (BETA / M * (a_a().powi(2) / v_a + a_b().powi(2) / v_b)).sqrt()
}

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

/// The simplified shaker with the reference and the piston at `x` (m), compiled with the
/// given linearisation inputs.
fn shaker_at(x: f64, inputs: &[&str]) -> System {
    let model = powerbond::model::load(&example("shaker/models/simplified.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut sys = compile(
        &model,
        &CompileOptions {
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    for (k, v) in [
        ("r_step", 0.0),
        ("r_amp", 0.0),
        ("r_base", x),
        ("cyl.x0", x),
        ("ctl.y0", x),
    ] {
        sys.set_param(k, v).unwrap_or_else(|e| panic!("{e}"));
    }
    sys
}

fn solver(t_end: f64, dt_out: f64) -> SolverOptions {
    SolverOptions {
        method: Method::Bdf,
        rtol: 1e-8,
        atol: vec![1e-10],
        t_end,
        dt_out,
        ..SolverOptions::default()
    }
}

const HOLD: &str = "ctl.integral.x";

/// The steady state: Newton from the state after 1 s at rest, the integral held.
fn operating_point(sys: &System) -> Vec<f64> {
    let mut guess = state_at(sys, 1.0, &solver(1.0, 0.1)).unwrap_or_else(|e| panic!("{e}"));
    let k = state(sys, HOLD);
    guess[k] = 0.0;
    newton_from(sys, &guess)
}

/// The steady state by Newton from `guess`, the integral held.
fn newton_from(sys: &System, guess: &[f64]) -> Vec<f64> {
    let ss = steady_state_with(
        sys,
        guess,
        0.0,
        &SteadyStateOptions {
            hold: vec![HOLD.into()],
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    ss.x
}

fn state(sys: &System, name: &str) -> usize {
    sys.state_names()
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name} in {:?}", sys.state_names()))
}

/// The loop broken at the valve command: L = C P (A - B C of the closed loop).
fn open_loop(sys: &System, x_op: &[f64]) -> LinearModel {
    let lm = linearize(sys, 0.0, x_op, &["u"]).unwrap_or_else(|e| panic!("{e}"));
    lm.loop_transfer("u_cmd", "u")
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The lightly damped oscillatory mode above 50 rad/s (the hydraulic one; the spool has
/// zeta 0.48; the near-zero poles of the position integrator and the slow pressure-level
/// mode are left out).
fn hydraulic_mode(lm: &LinearModel) -> Mode {
    modes(lm)
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .filter(|m| m.oscillatory && m.natural_frequency_rad_s > 50.0)
        .min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio))
        .unwrap_or_else(|| panic!("no oscillatory mode"))
}

/// d sroot(dp)/d dp of the valve's regularised root dp / (dp^2 + dp_lam^2)^(1/4).
fn sroot(dp: f64) -> f64 {
    dp / (dp * dp + DP_LAM * DP_LAM).powf(0.25)
}

fn sroot_slope(dp: f64) -> f64 {
    let s = dp * dp + DP_LAM * DP_LAM;
    (0.5 * dp * dp + DP_LAM * DP_LAM) / s.powf(1.25)
}

/// Hand-written linear model of cylinder + load about (x, p_A, p_B, y) with v = 0, states
/// (v, p_A, p_B, x) and input the spool position y (retracting lands open, y < 0): the
/// spec's chamber equations with beta_e(p), the annular leakage, viscous friction and the
/// valve's flow-pressure coefficients. Returns (A, b).
fn cylinder_model(x: f64, p_a: f64, p_b: f64, y: f64) -> ([[f64; 4]; 4], [f64; 4]) {
    assert!(y < 0.0, "the operating point has the retracting lands open");
    let beta_e = |p: f64| {
        let s = p - P_VAP;
        BETA * s / (s + P_KNEE)
    };
    let c_a = (V0 + a_a() * x) / beta_e(p_a);
    let c_b = (V0 + a_b() * (STROKE - x)) / beta_e(p_b);
    let k_v = Q_N / DP_N.sqrt() * 2f64.sqrt(); // K_VPL = K_VRL with rho_V = 1
    let g = PI * D_P * C_R.powi(3) / (12.0 * MU * L_PISTON);
    // y < 0: q_A = K y sroot(p_A), q_B = -K y sroot(P_S - p_B)
    let dqa_dpa = k_v * y * sroot_slope(p_a);
    let dqb_dpb = k_v * y * sroot_slope(P_S - p_b);
    let dqa_dy = k_v * sroot(p_a);
    let dqb_dy = -k_v * sroot(P_S - p_b);
    let a = [
        [-B_VISC / M, a_a() / M, -a_b() / M, 0.0],
        [-a_a() / c_a, (dqa_dpa - g) / c_a, g / c_a, 0.0],
        [a_b() / c_b, g / c_b, (dqb_dpb - g) / c_b, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ];
    let b = [0.0, dqa_dy / c_a, dqb_dy / c_b, 0.0];
    (a, b)
}

/// The root near `guess` of the characteristic polynomial det(sI - A) of the (v, p_A, p_B)
/// block of [`cylinder_model`], by Newton's method (the coefficients are sums of products
/// of the entries, free of the matrix's bad scaling).
fn oscillatory_root(a: &[[f64; 4]; 4], guess: Complex64) -> Complex64 {
    let c2 = -(a[0][0] + a[1][1] + a[2][2]);
    let c1 = a[0][0] * a[1][1] - a[0][1] * a[1][0] + a[0][0] * a[2][2] - a[0][2] * a[2][0]
        + a[1][1] * a[2][2]
        - a[1][2] * a[2][1];
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let c0 = -det;
    let mut s = guess;
    for _ in 0..100 {
        let p = ((s + c2) * s + c1) * s + c0;
        let dp = (s * 3.0 + 2.0 * c2) * s + c1;
        s -= p / dp;
    }
    s
}

fn op_values(sys: &System, x_op: &[f64]) -> (f64, f64, f64, f64) {
    (
        x_op[state(sys, "cyl.Stop.q")],
        x_op[state(sys, "cyl.CA.e")],
        x_op[state(sys, "cyl.CB.e")],
        x_op[state(sys, "valve.x_v.y")],
    )
}

/// Solve the complex n x n system m z = r by Gaussian elimination with partial pivoting.
#[allow(clippy::needless_range_loop)] // textbook elimination on rows k and i
fn solve_complex(mut m: Vec<Vec<Complex64>>, mut r: Vec<Complex64>) -> Vec<Complex64> {
    let n = r.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i][k].norm().total_cmp(&m[j][k].norm()))
            .unwrap_or(k);
        m.swap(k, p);
        r.swap(k, p);
        for i in k + 1..n {
            let f = m[i][k] / m[k][k];
            for j in k..n {
                let v = m[k][j];
                m[i][j] -= f * v;
            }
            let v = r[k];
            r[i] -= f * v;
        }
    }
    let mut z = vec![Complex64::new(0.0, 0.0); n];
    for k in (0..n).rev() {
        let mut s = r[k];
        for j in k + 1..n {
            s -= m[k][j] * z[j];
        }
        z[k] = s / m[k][k];
    }
    z
}

/// Independent L(jw) = K_p * coil * spool * cylinder: the hand-written transfer functions
/// 1/(tau s + 1), omega_V^2/(s^2 + 2 zeta_V omega_V s + omega_V^2) and x/y of
/// [`cylinder_model`].
fn loop_by_hand(cyl: &([[f64; 4]; 4], [f64; 4]), f_hz: f64) -> Complex64 {
    let s = Complex64::new(0.0, 2.0 * PI * f_hz);
    let (a, b) = cyl;
    let m: Vec<Vec<Complex64>> = (0..4)
        .map(|i| {
            (0..4)
                .map(|j| {
                    let d = if i == j { s } else { Complex64::new(0.0, 0.0) };
                    d - Complex64::new(a[i][j], 0.0)
                })
                .collect()
        })
        .collect();
    let z = solve_complex(m, b.iter().map(|v| Complex64::new(*v, 0.0)).collect());
    let cyl_xy = z[3];
    let one = Complex64::new(1.0, 0.0);
    let coil = one / (s * TAU_COIL + one);
    let w2 = Complex64::new(OMEGA_V * OMEGA_V, 0.0);
    let spool = w2 / (s * s + s * (2.0 * ZETA_V * OMEGA_V) + w2);
    cyl_xy * coil * spool * K_P
}

/// Bisection in log frequency of g on [lo, hi] (Hz), g changing sign.
fn bisect(lo: f64, hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (lo.ln(), hi.ln());
    let g_lo = g(lo.exp());
    assert!(g_lo * g(hi.exp()) < 0.0, "no sign change in the bracket");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (g(mid.exp()) < 0.0) == (g_lo < 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

#[test]
fn hydraulic_natural_frequency_matches_the_spec_formula_and_a_hand_model() {
    println!(
        "x (m)  omega_h formula (rad/s)  model (rad/s)  model (Hz)  damping  friction-only damping"
    );
    for x in [0.05, 0.15, 0.25] {
        let sys = shaker_at(x, &["u_cmd"]);
        let x_op = operating_point(&sys);
        let ol = open_loop(&sys, &x_op);
        let m = hydraulic_mode(&ol);
        let wh = omega_h(x);
        let zeta_b = B_VISC / (2.0 * M * wh);
        println!(
            "{x:.2}   {wh:.2}                 {:.2}         {:.3}      {:.5}  {zeta_b:.5}",
            m.natural_frequency_rad_s, m.natural_frequency_hz, m.damping_ratio
        );
        // The spec formula takes the bulk modulus beta; the model's chambers have
        // beta_e(p) = beta (p - p_vap)/(p - p_vap + p_knee), 1.4 % below beta at
        // p_A = 7.1 MPa and 0.7 % below at p_B = 13.9 MPa, which lowers omega_h by
        // 0.35 .. 0.7 % (half of it, by the square root, weighted by the chamber that
        // dominates the stiffness); the valve and leakage coefficients move it by less than
        // 0.01 %. Measured: -0.66 %, -0.57 %, -0.44 % at x = 0.05, 0.15, 0.25 m.
        let dev = m.natural_frequency_rad_s / wh - 1.0;
        assert!(
            (-0.0075..-0.003).contains(&dev),
            "x = {x}: omega {} vs formula {wh} ({:+.3} %)",
            m.natural_frequency_rad_s,
            100.0 * dev
        );
        // Damping: the friction alone gives b/(2 M omega_h); the valve's flow-pressure
        // coefficient and the piston leakage add a little (a few 1e-3), never less.
        assert!(
            m.damping_ratio > zeta_b && m.damping_ratio < zeta_b + 0.005,
            "x = {x}: damping {} vs friction-only {zeta_b}",
            m.damping_ratio
        );

        // The hand-written cylinder model at the same operating point: its oscillatory
        // pair must be a pole of the open loop (the spool and coil feed the cylinder but
        // not back, so the open loop's A is block triangular).
        let (xp, pa, pb, y) = op_values(&sys, &x_op);
        let (a, _) = cylinder_model(xp, pa, pb, y);
        let hand = oscillatory_root(&a, Complex64::new(0.0, wh));
        let d = (hand - m.pole).norm() / hand.norm();
        assert!(d < 1e-6, "x = {x}: hand model pole {hand} vs {}", m.pole);
        let zeta_hand = -hand.re / hand.norm();
        assert!((zeta_hand - m.damping_ratio).abs() < 1e-5);
    }
}

#[test]
fn margins_of_the_default_controller() {
    let sys = shaker_at(0.15, &["u_cmd"]);
    let x_op = operating_point(&sys);
    let ol = open_loop(&sys, &x_op);
    let fr = bode(&ol, "u_cmd", "L", 0.1, 1000.0, 500).unwrap_or_else(|e| panic!("{e}"));
    let mg = fr.margins().unwrap_or_else(|e| panic!("{e}"));
    let (gm, f_pc) = (mg.gain_margin_db.unwrap(), mg.phase_crossover_hz.unwrap());
    let (pm, f_gc) = (mg.phase_margin_deg.unwrap(), mg.gain_crossover_hz.unwrap());
    println!("gain margin {gm:.3} dB at {f_pc:.3} Hz, phase margin {pm:.3} deg at {f_gc:.3} Hz");

    // 1. An independent L(jw) from the hand-written transfer functions.
    let (xp, pa, pb, y) = op_values(&sys, &x_op);
    let cyl = cylinder_model(xp, pa, pb, y);
    let l = |f: f64| loop_by_hand(&cyl, f);
    // |L| = 1 between 0.5 and 10 Hz; phase -180 deg (Im L = 0, Re L < 0) between 10 and
    // 45 Hz (below the hydraulic resonance at ~48 Hz).
    let f_gc_hand = bisect(0.5, 10.0, |f| l(f).norm().ln());
    let pm_hand = 180.0 + l(f_gc_hand).arg().to_degrees();
    let f_pc_hand = bisect(10.0, 45.0, |f| l(f).im);
    assert!(l(f_pc_hand).re < 0.0);
    let gm_hand = -20.0 * l(f_pc_hand).norm().log10();
    println!("by hand: gain margin {gm_hand:.3} dB at {f_pc_hand:.3} Hz, phase margin {pm_hand:.3} deg at {f_gc_hand:.3} Hz");
    assert!((gm - gm_hand).abs() < 0.01, "gm {gm} vs {gm_hand}");
    assert!((pm - pm_hand).abs() < 0.01, "pm {pm} vs {pm_hand}");
    assert!((f_pc / f_pc_hand - 1.0).abs() < 1e-4);
    assert!((f_gc / f_gc_hand - 1.0).abs() < 1e-4);
    // Classical design rules the default controller meets.
    assert!(gm > 6.0 && pm > 45.0);

    // 2. Raising K_p by the gain margin puts a closed-loop pole pair on the imaginary axis
    // at the phase crossover frequency: just below it the loop is stable, just above not.
    let k_crit = 10f64.powf(gm / 20.0);
    let mut rightmost = Vec::new();
    for factor in [0.99, 1.01] {
        let mut s = shaker_at(0.15, &["u_cmd"]);
        s.set_param("ctl.K_p", K_P * k_crit * factor).unwrap();
        // (Newton from the default gain's steady state: the same valve opening, the
        // steady error smaller by the gain ratio)
        let x_op = newton_from(&s, &x_op);
        let lm = linearize(&s, 0.0, &x_op, &["u"]).unwrap();
        let p = poles(&lm).unwrap();
        let top = p
            .into_iter()
            .filter(|z| z.im > 1.0)
            .max_by(|a, b| a.re.total_cmp(&b.re))
            .unwrap();
        rightmost.push(top);
    }
    println!("rightmost closed-loop pair at 0.99 / 1.01 x the critical gain: {rightmost:?}");
    assert!(rightmost[0].re < 0.0, "stable below the critical gain");
    assert!(rightmost[1].re > 0.0, "unstable above the critical gain");
    for z in &rightmost {
        assert!((z.im / (2.0 * PI) / f_pc - 1.0).abs() < 0.01);
    }
}

#[test]
fn small_step_linear_and_nonlinear_agree() {
    // A 1 mm retracting step of the reference at mid-stroke. Retracting keeps the valve on
    // the lands that are open at the operating point (it feeds the piston leakage with
    // y = -5.4e-4): the critically centred valve's flow gain differs by direction
    // (K sqrt(p_A) retracting, K sqrt(P_S - p_A) extending), so a linear model about one
    // side only holds for steps in that direction.
    let step = -1e-3;
    let mut sys = shaker_at(0.15, &["ref"]);
    let x_op = operating_point(&sys);
    let lm = linearize(&sys, 0.0, &x_op, &["x"]).unwrap();
    let x0 = lm.y_op[0];

    // nonlinear: the reference steps at t = 0 (the model's r_dot stays 0 for a step, as
    // in the linear model with the input on `ref` alone)
    sys.set_param("r_step", step).unwrap();
    let (t_end, dt) = (0.4, 1e-3);
    let r = simulate_from(&sys, &x_op, &solver(t_end, dt));
    assert!(r.error.is_none(), "{:?}", r.error);
    let x = r.column("x").unwrap();

    // linear: RK4 on d(dx)/dt = A dx + B du with 100 sub-steps per output interval
    let n = lm.n_states();
    let f = |z: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| lm.a[i][j] * z[j]).sum::<f64>() + lm.b[i][0] * step)
            .collect()
    };
    let mut z = vec![0.0; n];
    let h = dt / 100.0;
    let mut worst = 0.0f64;
    for (k, t) in r.t.iter().enumerate() {
        if k > 0 {
            for _ in 0..100 {
                let k1 = f(&z);
                let z2: Vec<f64> = (0..n).map(|i| z[i] + 0.5 * h * k1[i]).collect();
                let k2 = f(&z2);
                let z3: Vec<f64> = (0..n).map(|i| z[i] + 0.5 * h * k2[i]).collect();
                let k3 = f(&z3);
                let z4: Vec<f64> = (0..n).map(|i| z[i] + h * k3[i]).collect();
                let k4 = f(&z4);
                for i in 0..n {
                    z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
        let lin: f64 = (0..n).map(|j| lm.c[0][j] * z[j]).sum::<f64>() + lm.d[0][0] * step;
        let d = ((x[k] - x0) - lin).abs();
        worst = worst.max(d);
        if k == r.t.len() - 1 {
            assert!((t - t_end).abs() < 1e-9);
            // both have settled at the new reference
            assert!(((x[k] - x0) / step - 1.0).abs() < 0.02);
        }
    }
    println!(
        "largest |nonlinear - linear| = {:.3e} m = {:.3} % of the step",
        worst,
        100.0 * worst / step.abs()
    );
    assert!(worst < 0.02 * step.abs(), "{worst} m");
}

#[test]
fn parameter_input_follows_the_derived_parameters() {
    // The valve's land coefficients K_VPL, K_VRL are derived from K_V = Q_N / sqrt(dP_N):
    // d(rhs)/d(Q_N) must go through them. Reference: central differences of the
    // right-hand side with Q_N changed by +-1e-6 (set_param recomputes the derived ones).
    let mut sys = shaker_at(0.15, &["valve.Q_N"]);
    let x_op = operating_point(&sys);
    let lm = linearize(&sys, 0.0, &x_op, &["x"]).unwrap();
    let q = Q_N;
    let n = sys.n_states();
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    let h = 1e-6 * q;
    sys.set_param("valve.Q_N", q + h).unwrap();
    sys.rhs(0.0, &x_op, &mut fp);
    sys.set_param("valve.Q_N", q - h).unwrap();
    sys.rhs(0.0, &x_op, &mut fm);
    let mut nonzero = 0;
    for i in 0..n {
        let fd = (fp[i] - fm[i]) / (2.0 * h);
        let b = lm.b[i][0];
        assert!(
            (b - fd).abs() <= 1e-6 * fd.abs().max(1e-3),
            "{}: d/dQ_N {b} vs central difference {fd}",
            sys.state_names()[i]
        );
        if b != 0.0 {
            nonzero += 1;
        }
    }
    assert_eq!(nonzero, 2, "the two chamber pressures depend on Q_N");
}
