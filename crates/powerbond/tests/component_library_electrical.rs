//! The component library (issue #15 section 2), electrical and electromechanical, against independent references:
//! closed forms, or the component's ODE written out by hand here and solved with a classic
//! RK4 (helpers in `common/`).

mod common;
use common::{col, max_err, rk4, run};

#[test]
fn rc_rl_and_current_source_circuits() {
    let r = run(
        r#"
[components]
vs = { type = "voltage_source", V = "12 V" }
r1 = { type = "resistor", R = "1 kOhm" }
c1 = { type = "capacitor", C = "10 uF" }
g  = { type = "ground" }
vs2 = { type = "voltage_source", V = "6 V" }
r2 = { type = "resistor", R = "3 Ohm" }
l2 = { type = "inductor", L = "30 mH" }
is = { type = "current_source", I = "2 mA" }
r3 = { type = "resistor", R = "500 Ohm" }
[bonds]
b1 = "vs.p -> r1.p"
b2 = "r1.n -> c1.p"
b3 = "c1.n -> g.p"
b4 = "vs.n -> g.p"
b5 = "vs2.p -> r2.p"
b6 = "r2.n -> l2.p"
b7 = "l2.n -> g.p"
b8 = "vs2.n -> g.p"
b9 = "is.p -> r3.p"
b10 = "r3.n -> g.p"
b11 = "is.n -> g.p"
[outputs]
vc = "c1.v"
il = "l2.i"
v3 = "is.v"
"#,
        0.05,
        0.0005,
    );
    let e = max_err(&r, "vc", 0.0, |t| 12.0 * (1.0 - (-t / 0.01).exp()));
    assert!(e < 1e-7, "RC {e}");
    let e = max_err(&r, "il", 0.0, |t| 2.0 * (1.0 - (-t * 100.0).exp()));
    assert!(e < 1e-8, "RL {e}");
    let e = max_err(&r, "v3", 0.0, |_| 1.0);
    assert!(e < 1e-9, "I R {e}");
}

#[test]
fn dc_motor_on_a_pwm_amplifier_matches_its_ode() {
    // L i' = d V_s - (R + R_on) i - k w,  J w' = k i - b w
    let (rr, l, k, j, b, vs, ron, d) = (2.0, 5e-3, 0.1, 2e-4, 1e-4, 24.0, 0.5, 0.6);
    let r = run(
        r#"
[components]
amp = { type = "pwm_amplifier", u = "0.6", V_s = "24 V", R_on = "0.5 Ohm" }
mot = { type = "dc_motor", R = "2 Ohm", L = "5 mH", k_t = "0.1 N*m/A", J = "2e-4 kg*m^2", b = "1e-4 N*m*s/rad" }
g   = { type = "ground" }
[bonds]
b1 = "amp.p -> mot.p"
b2 = "mot.n -> g.p"
b3 = "amp.n -> g.p"
[outputs]
i = "mot.i"
w = "mot.w"
"#,
        0.6,
        0.002,
    );
    let refs = rk4(&[0.0, 0.0], 1e-6, &r.t, |_, x| {
        vec![
            (d * vs - (rr + ron) * x[0] - k * x[1]) / l,
            (k * x[0] - b * x[1]) / j,
        ]
    });
    let (is, ws) = (col(&r, "i"), col(&r, "w"));
    for (n, x) in refs.iter().enumerate() {
        assert!(
            (is[n] - x[0]).abs() < 1e-5,
            "i at {}: {} vs {}",
            r.t[n],
            is[n],
            x[0]
        );
        assert!(
            (ws[n] - x[1]).abs() < 1e-4,
            "w at {}: {} vs {}",
            r.t[n],
            ws[n],
            x[1]
        );
    }
    // steady state w = k V / ((R + R_on) b + k^2)
    let w_ss = k * d * vs / ((rr + ron) * b + k * k);
    assert!((ws[ws.len() - 1] / w_ss - 1.0).abs() < 1e-3);
}
