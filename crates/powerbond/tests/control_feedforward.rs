//! The model-based feedforward of issue #19 (docs/control.md) against independent
//! calculations: the flow inversion against the servovalve's square-root law written
//! out here, and the component's expressions against that hand calculation at a state
//! of the shaker (the closed-loop figures are in control_band.rs).

use powerbond::compile::{compile, CompileOptions};
use powerbond::control::feedforward::ServoInverse;
use std::path::PathBuf;

fn model_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/shaker/control/models/simplified_ff.toml")
}

/// The spec's shaker values (shared/spec/shaker.md sections 1-3, 6), typed here.
fn shaker_inverse() -> ServoInverse {
    let d_p: f64 = 0.0635;
    let d_r: f64 = 0.04445;
    let a_a = std::f64::consts::PI / 4.0 * d_p * d_p;
    let a_b = a_a - std::f64::consts::PI / 4.0 * d_r * d_r;
    ServoInverse {
        a_a,
        a_b,
        v_a0: 2e-5,
        v_b0: 2e-5,
        stroke: 0.29,
        mass: 502.5,
        damping: 2000.0,
        beta: 1.5e9,
        q_n: 38e-3 / 60.0,
        dp_n: 7e6,
        rho_v: 1.0,
        p_s: 21e6,
        p_t: 0.0,
        omega_v: 205.6,
        zeta_v: 0.48,
        tau_c: 0.05 / 40.0,
        dp_min: 0.5e6,
        u_max: 1.0,
    }
}

/// The valve law of spec section 2 (without regularisation): the flow into A and out of
/// B for the spool position y at the chamber pressures.
fn valve_flows(inv: &ServoInverse, y: f64, p_a: f64, p_b: f64) -> (f64, f64) {
    let k_v = inv.q_n / inv.dp_n.sqrt();
    let k_pl = k_v * (1.0 + inv.rho_v.powi(2)).sqrt();
    let k_rl = k_pl / inv.rho_v;
    if y >= 0.0 {
        (
            k_pl * y * (inv.p_s - p_a).sqrt(),
            k_rl * y * (p_b - inv.p_t).sqrt(),
        )
    } else {
        (
            -k_rl * (-y) * (p_a - inv.p_t).sqrt(),
            -k_pl * (-y) * (inv.p_s - p_b).sqrt(),
        )
    }
}

#[test]
fn flow_inversion_gives_back_the_spool_position_of_the_valve_law() {
    let inv = shaker_inverse();
    for &(y, p_a, p_b) in &[
        (0.3, 7e6, 14e6),
        (0.9, 12e6, 9e6),
        (-0.4, 7e6, 14e6),
        (-0.05, 3e6, 18e6),
        (0.0, 7e6, 14e6),
    ] {
        let (q_in_a, q_out_b) = valve_flows(&inv, y, p_a, p_b);
        // The velocity that asks for these flows on both sides together.
        let w = (q_in_a + q_out_b) / (inv.a_a + inv.a_b);
        let got = inv.flow_inverse(w, p_a, p_b);
        assert!(
            (got - y).abs() < 1e-12 * (1.0 + y.abs()),
            "y = {y} at p_A = {p_a}, p_B = {p_b}: inverted {got}"
        );
    }
    // Saturation: a demand beyond the valve's travel is clamped, not extrapolated.
    let w_big = 10.0;
    assert_eq!(
        inv.command(0.15, [w_big, 0.0, 0.0, 0.0, 0.0, 0.0], 7e6, 14e6),
        1.0
    );
    assert_eq!(
        inv.command(0.15, [-w_big, 0.0, 0.0, 0.0, 0.0, 0.0], 7e6, 14e6),
        -1.0
    );
    // A vanishing land drop is floored at dp_min: the command stays finite.
    let u = inv.flow_inverse(0.01, inv.p_s, 0.0);
    assert!(u.is_finite() && u > 0.0);
}

#[test]
fn hydraulic_stiffness_is_the_spec_resonance() {
    // spec/position-loop-closed: omega_h / (2 pi) = 48.30 Hz at x = 0.15 m for 502.5 kg.
    let inv = shaker_inverse();
    let f_h = (inv.stiffness(0.15) / inv.mass).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((f_h - 48.30).abs() < 0.01, "{f_h}");
}

/// The component in the shaker model evaluates the same law as the hand calculation:
/// outputs at the initial state with a 5 Hz, 3 mm sine at t = 0.013 s.
#[test]
fn the_component_in_the_model_matches_the_hand_calculation() {
    let mut spec = powerbond::model::read_model_file(&model_path()).unwrap();
    spec.set("r_amp", "3 mm").set("f_ref", "5 Hz");
    spec.output("ff_u_raw", "ff.u_raw")
        .output("ff_vq", "ff.v_q");
    let model = powerbond::model::build(&spec).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    let t = 0.013;
    let mut out = vec![0.0; sys.output_names().len()];
    sys.outputs(t, sys.x0(), &mut out);
    let col = |n: &str| out[sys.output_names().iter().position(|o| o == n).unwrap()];
    let inv = shaker_inverse();
    let w = 2.0 * std::f64::consts::PI * 5.0;
    let a = 3e-3;
    // sine derivatives: d_n = a w^n sin(w t + n pi / 2)
    let d: Vec<f64> = (1..=6)
        .map(|n| a * w.powi(n) * (w * t + n as f64 * std::f64::consts::FRAC_PI_2).sin())
        .collect();
    let (p_a, p_b) = (col("p_A"), col("p_B"));
    let x = col("x");
    // By hand: valve-side velocity, spool/coil lead, valve law solved for y.
    let k_h = inv.beta
        * (inv.a_a.powi(2) / (inv.v_a0 + inv.a_a * x)
            + inv.a_b.powi(2) / (inv.v_b0 + inv.a_b * (inv.stroke - x)));
    let vq: Vec<f64> = (0..4)
        .map(|k| d[k] + (inv.mass * d[k + 2] + inv.damping * d[k + 1]) / k_h)
        .collect();
    let (wv, z, tc) = (inv.omega_v, inv.zeta_v, inv.tau_c);
    let lead = vq[0]
        + (2.0 * z / wv + tc) * vq[1]
        + (1.0 / wv.powi(2) + 2.0 * z * tc / wv) * vq[2]
        + tc / wv.powi(2) * vq[3];
    // y such that the valve law's flows (into A plus out of B) equal (A_A + A_B) lead
    let (qa1, qb1) = valve_flows(&inv, lead.signum(), p_a, p_b);
    let y = (inv.a_a + inv.a_b) * lead / (qa1 + qb1) * lead.signum();
    assert!((col("ff_vq") - vq[0]).abs() < 1e-9 * vq[0].abs().max(1e-6));
    assert!(
        (col("ff_u_raw") - y).abs() < 1e-6 * y.abs().max(1e-3),
        "component {} vs hand {y}",
        col("ff_u_raw")
    );
}
