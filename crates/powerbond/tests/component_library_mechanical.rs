//! The component library (issue #15 section 2), mechanical (translation and rotation), against independent references:
//! closed forms, or the component's ODE written out by hand here and solved with a classic
//! RK4 (helpers in `common/`).

mod common;
use common::{col, max_err, rk4, run};

#[test]
fn mass_spring_damper_from_components_matches_the_closed_form() {
    // M x'' + b x' + k x = F (step at 0): underdamped closed form.
    let (m, b, k, f) = (2.0f64, 4.0, 200.0, 10.0);
    let r = run(
        r#"
[components]
m = { type = "mass", M = "2 kg" }
k = { type = "spring", k = "200 N/m" }
d = { type = "damper", b = "4 N*s/m" }
g = { type = "velocity_source", v = "0" }
f = { type = "force_source", F = "10 N" }
[bonds]
b1 = "f.a -> m.a"
b2 = "m.b -> k.a"
b3 = "k.b -> g.a"
b4 = "m.b -> d.a"
b5 = "d.b -> g.a"
[outputs]
x = "m.x"
F = "k.F"
"#,
        2.0,
        0.01,
    );
    let wn = (k / m).sqrt();
    let z = b / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    let exact = |t: f64| {
        f / k * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin()))
    };
    let e = max_err(&r, "x", 0.0, exact);
    assert!(e < 1e-7 * f / k, "x error {e}");
    let e = max_err(&r, "F", 0.0, |t| k * exact(t));
    assert!(e < 1e-6 * f, "spring force error {e}");
}

#[test]
fn rotational_chain_inertia_torsion_damper() {
    let (j, b, k, t0) = (0.5f64, 1.0, 50.0, 2.0);
    let r = run(
        r#"
[components]
j = { type = "inertia", J = "0.5 kg*m^2" }
k = { type = "torsion_spring", k = "50 N*m/rad" }
d = { type = "rotational_damper", b = "1 N*m*s/rad" }
g = { type = "speed_source", w = "0" }
t = { type = "torque_source", T = "2 N*m" }
[bonds]
b1 = "t.a -> j.a"
b2 = "j.b -> k.a"
b3 = "k.b -> g.a"
b4 = "j.b -> d.a"
b5 = "d.b -> g.a"
[outputs]
phi = "j.x"
"#,
        2.0,
        0.01,
    );
    let wn = (k / j).sqrt();
    let z = b / (2.0 * (k * j).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    let exact = |t: f64| {
        t0 / k * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin()))
    };
    let e = max_err(&r, "phi", 0.0, exact);
    assert!(e < 1e-7 * t0 / k, "angle error {e}");
}

#[test]
fn regularised_friction_matches_its_ode_by_rk4() {
    // M v' = F - (F_c + (F_s - F_c) exp(-(v/v_s)^2)) tanh(v / v_reg) - b v
    let (m, f, fc, fs, vs, bb, vr) = (1.0, 10.0, 4.0, 6.0, 0.05, 2.0, 1e-3);
    let r = run(
        r#"
[components]
m  = { type = "mass", M = "1 kg" }
fr = { type = "friction", F_c = "4 N", F_s = "6 N", v_s = "0.05 m/s", b = "2 N*s/m", v_reg = "1 mm/s" }
g  = { type = "velocity_source", v = "0" }
f  = { type = "force_source", F = "10 N" }
[bonds]
b1 = "f.a -> m.a"
b2 = "m.b -> fr.a"
b3 = "fr.b -> g.a"
[outputs]
v = "m.v"
"#,
        2.0,
        0.01,
    );
    let refs = rk4(&[0.0], 2e-6, &r.t, |_, x| {
        let v = x[0];
        let fr = (fc + (fs - fc) * (-(v / vs).powi(2)).exp()) * (v / vr).tanh() + bb * v;
        vec![(f - fr) / m]
    });
    let e = col(&r, "v")
        .iter()
        .zip(&refs)
        .map(|(a, b)| (a - b[0]).abs())
        .fold(0.0, f64::max);
    assert!(e < 1e-5, "v error {e}");
    // and it settles at the viscous-Coulomb balance (F - F_c) / b = 3 m/s
    // and it approaches the viscous-Coulomb balance (F - F_c) / b = 3 m/s with the
    // time constant M / b = 0.5 s (the Stribeck term has died out above 0.2 m/s)
    let vl = *col(&r, "v").last().unwrap();
    assert!((vl - 3.0).abs() < 0.06 && vl < 3.0, "final v {vl}");
}

#[test]
fn a_stuck_friction_contact_creeps_as_the_regularisation_predicts() {
    // Under F_a = 3 N < F_s = F_c = 6 N the body creeps at v = v_reg atanh(F_a / F_s).
    let r = run(
        r#"
[components]
m  = { type = "mass", M = "1 kg" }
fr = { type = "friction", F_c = "6 N", v_reg = "1 mm/s" }
g  = { type = "velocity_source", v = "0" }
f  = { type = "force_source", F = "3 N" }
[bonds]
b1 = "f.a -> m.a"
b2 = "m.b -> fr.a"
b3 = "fr.b -> g.a"
[outputs]
v = "m.v"
"#,
        0.5,
        0.01,
    );
    let v = *col(&r, "v").last().unwrap();
    let exact = 1e-3 * (0.5f64).atanh();
    assert!((v - exact).abs() < 1e-9, "creep {v} vs {exact}");
}

#[test]
fn end_stops_hold_the_body_at_the_stop_plus_the_penetration() {
    let r = run(
        r#"
[components]
m = { type = "mass", M = "1 kg", x_max = "0.1 m", k_stop = "1e5 N/m", c_stop = "2e3 N*s/m" }
h = { type = "hard_stop", x_max = "0.05 m", x_min = "-0.2 m", k_stop = "1e5 N/m", c_stop = "2e3 N*s/m" }
f = { type = "force_source", F = "100 N" }
f2 = { type = "force_source", F = "-50 N" }
m2 = { type = "mass", M = "1 kg" }
[bonds]
b1 = "f.a -> m.a"
b2 = "f2.a -> m2.a"
b3 = "m2.b -> h.a"
[outputs]
x = "m.x"
x2 = "m2.x"
F = "m.F_stop"
"#,
        2.0,
        0.01,
    );
    let x = *col(&r, "x").last().unwrap();
    assert!((x - (0.1 + 100.0 / 1e5)).abs() < 1e-7, "x at rest {x}");
    let f = *col(&r, "F").last().unwrap();
    assert!((f - 100.0).abs() < 1e-3, "stop force {f}");
    let x2 = *col(&r, "x2").last().unwrap();
    assert!((x2 - (-0.2 - 50.0 / 1e5)).abs() < 1e-7, "x2 at rest {x2}");
    // before reaching the stop the body moves freely: x = F t^2 / (2 M)
    let e = max_err(
        &r,
        "x",
        0.0,
        |t| {
            if t < 0.04 {
                50.0 * t * t
            } else {
                f64::NAN
            }
        },
    );
    assert!(e < 1e-8, "free flight {e}");
}

#[test]
fn lever_gear_and_rack_transform_force_and_motion() {
    // lever: F on a, mass M on b, n = L_b / L_a = 2: M v_b' = F / n -> v_b = F t / (n M).
    // gear n = 4: torque T on a, inertia J on b: J w_b' = n T.
    // rack r = 0.05 m: torque T on the pinion, mass M on the rack: M v' = T / r.
    let r = run(
        r#"
[components]
f  = { type = "force_source", F = "10 N" }
lv = { type = "lever", L_a = "0.1 m", L_b = "0.2 m" }
m  = { type = "mass", M = "5 kg" }
t  = { type = "torque_source", T = "2 N*m" }
gr = { type = "gear", n = 4 }
j  = { type = "inertia", J = "0.8 kg*m^2" }
t2 = { type = "torque_source", T = "0.5 N*m" }
rp = { type = "rack_pinion", r = "0.05 m" }
m2 = { type = "mass", M = "4 kg" }
[bonds]
b1 = "f.a -> lv.a"
b2 = "lv.b -> m.a"
b3 = "t.a -> gr.a"
b4 = "gr.b -> j.a"
b5 = "t2.a -> rp.a"
b6 = "rp.b -> m2.a"
[outputs]
v = "m.v"
w = "j.v"
v2 = "m2.v"
"#,
        1.0,
        0.1,
    );
    let e = max_err(&r, "v", 0.0, |t| 10.0 * t / (2.0 * 5.0));
    assert!(e < 1e-9, "lever {e}");
    let e = max_err(&r, "w", 0.0, |t| 4.0 * 2.0 * t / 0.8);
    assert!(e < 1e-9, "gear {e}");
    let e = max_err(&r, "v2", 0.0, |t| 0.5 / 0.05 * t / 4.0);
    assert!(e < 1e-9, "rack {e}");
}

#[test]
fn backlash_transmits_nothing_inside_the_play() {
    // a moves at 0.1 m/s; b (a mass) stays until the play 2 mm / 2 is taken up at
    // t = 0.01 s, then is carried along at 0.1 m/s.
    let r = run(
        r#"
[components]
s  = { type = "velocity_source", v = "0.1 m/s" }
bl = { type = "backlash", gap = "2 mm", k = "1e6 N/m", c = "2e3 N*s/m" }
m  = { type = "mass", M = "1 kg" }
[bonds]
b1 = "s.a -> bl.a"
b2 = "bl.b -> m.a"
[outputs]
x = "m.x"
v = "m.v"
"#,
        0.2,
        0.001,
    );
    let e = max_err(&r, "x", 0.0, |t| if t <= 0.01 { 0.0 } else { f64::NAN });
    assert!(e < 1e-12, "moved inside the play: {e}");
    let e = max_err(&r, "v", 0.1, |_| 0.1);
    assert!(e < 1e-6, "not carried along: {e}");
}
