//! The component library (issue #15 section 2), hydraulic, against independent references:
//! closed forms, or the component's ODE written out by hand here and solved with a classic
//! RK4 (helpers in `common/`).

mod common;
use common::{build_error, col, max_err, run};
use powerbond::sim::SimResult;
use std::f64::consts::PI;

/// Pressure source -> component -> tank, with the fluid.
const FLUID: &str = "fluid = { type = \"fluid\" }\n";

#[test]
fn check_valve_opens_above_cracking_and_blocks_backwards() {
    // q = Cd A x sqrt(2/rho) sroot(dp), x = clamp((dp - p_c)/dp_o, 0, 1), ports held by
    // ideal sources: dp = 1.5 bar (half open), 5 bar (open), -5 bar (closed).
    let (cd, a, rho, dl) = (0.61, 1e-5, 867.0f64, 1e4f64);
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    for dp in [1.5e5, 5e5, -5e5] {
        let r = run(
            &format!(
                r#"
[components]
{FLUID}src = {{ type = "pressure_source", P = "{p_in} Pa" }}
cv  = {{ type = "check_valve", A_max = "10 mm^2", p_crack = "1 bar", dp_open = "1 bar" }}
tk  = {{ type = "tank" }}
[bonds]
b1 = "src.out -> cv.in"
b2 = "cv.out -> tk.in"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
q = "cv.q"
"#,
                p_in = dp
            ),
            0.01,
            0.01,
        );
        let x = ((dp - 1e5) / 1e5_f64).clamp(0.0, 1.0);
        let q = cd * a * x * (2.0 / rho).sqrt() * sroot(dp);
        let e = max_err(&r, "q", 0.0, |_| q);
        assert!(e < 1e-12 + 1e-9 * q.abs(), "dp {dp}: q error {e}");
    }
}

#[test]
fn four_three_valve_lands_laps_and_centres() {
    // Ports held at P = 100 bar, T = 0, A = 40 bar, B = 20 bar; spool order 0.
    let (cd, rho, dl) = (0.61f64, 867.0f64, 1e4f64);
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    let k = cd * (2.0 / rho).sqrt();
    let (pp, pa, pb) = (100e5, 40e5, 20e5);
    let w = PI * 6e-3;
    let leak = 1e-10;
    let case = |extra: &str, u: f64| {
        run(
            &format!(
                r#"
[components]
{FLUID}sp = {{ type = "pressure_source", P = "100 bar" }}
sa = {{ type = "pressure_source", P = "40 bar" }}
sb = {{ type = "pressure_source", P = "20 bar" }}
tk = {{ type = "tank" }}
v  = {{ type = "valve_4_3", u = "{u}", x_max = "1 mm" {extra} }}
[bonds]
b1 = "sp.out -> v.P"
b2 = "sa.out -> v.A"
b3 = "sb.out -> v.B"
b4 = "v.T -> tk.in"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
qa = "v.q_A"
qb = "v.q_B"
"#
            ),
            0.01,
            0.01,
        )
    };
    // critical centre, u = 0.5: x = 0.5 mm, P->A and B->T open, P->B and A->T leak only.
    let r = case("", 0.5);
    let x = 0.5e-3;
    let qa = k * (w * x + leak) * sroot(pp - pa) - k * leak * sroot(pa);
    let qb = k * leak * sroot(pp - pb) - k * (w * x + leak) * sroot(pb);
    assert!((col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(), "q_A");
    assert!((col(&r, "qb")[0] - qb).abs() < 1e-9 * qb.abs(), "q_B");
    // overlap 0.2 mm on every land: opening x - 0.2 mm.
    let r = case(", lap_PA = \"0.2 mm\"", 0.5);
    let qa = k * (w * 0.3e-3 + leak) * sroot(pp - pa) - k * leak * sroot(pa);
    assert!(
        (col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(),
        "overlap q_A"
    );
    // underlap 0.1 mm at u = 0: all four lands open 0.1 mm.
    let r = case(", lap_PA = \"-0.1 mm\"", 0.0);
    let o = w * 0.1e-3 + leak;
    let qa = k * o * (sroot(pp - pa) - sroot(pa));
    assert!(
        (col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(),
        "underlap q_A"
    );
    // float centre at u = 0: A and B to T through A_c = w x_max.
    let r = case(", centre = 3", 0.0);
    let ac = w * 1e-3;
    let qa = k * leak * (sroot(pp - pa) - sroot(pa)) - k * ac * sroot(pa);
    assert!((col(&r, "qa")[0] - qa).abs() < 1e-9 * qa.abs(), "float q_A");
    // first-order spool: x = x_ref (1 - exp(-t / tau)) (no rate limit)
    let r = run(
        r#"
[components]
fluid = { type = "fluid" }
v  = { type = "valve_4_3", u = "1", spool_order = 1, tau = "5 ms" }
sp = { type = "pressure_source", P = "100 bar" }
tk = { type = "tank" }
[bonds]
b1 = "sp.out -> v.P"
b2 = "v.T -> tk.in"
b3 = "v.A -> v.B"
[outputs]
x = "v.x"
"#,
        0.05,
        0.001,
    );
    let e = max_err(&r, "x", 0.0, |t| 1e-3 * (1.0 - (-t / 5e-3).exp()));
    assert!(e < 1e-10, "spool lag {e}");
}

#[test]
fn pump_into_a_volume_and_a_relief_poppet_at_rest() {
    // A pump at 150 rad/s (D = 1 cm^3/rad) fills a 1 L volume drained by a laminar
    // restriction: V/beta p' = D w - C_l p - p / R, closed form.
    let (d, w, cl, rr, v, beta) = (1e-6, 150.0, 1e-12, 1e11, 1e-3, 1.5e9);
    let r = run(
        &format!(
            r#"
[components]
{FLUID}m  = {{ type = "speed_source", w = "150 rad/s" }}
pu = {{ type = "pump", D = "1e-6 m^3", C_leak = "1e-12 m^3/(s*Pa)" }}
tk = {{ type = "tank" }}
vo = {{ type = "volume", V = "1 L", p_knee = "0 Pa" }}
rl = {{ type = "laminar_restriction", R = "1e11 Pa*s/m^3" }}
tk2 = {{ type = "tank" }}
[bonds]
b1 = "m.a -> pu.shaft"
b2 = "tk.in -> pu.in"
b3 = "pu.out -> vo.a"
b4 = "vo.a -> rl.a"
b5 = "rl.b -> tk2.in"
[outputs]
p = "vo.p"
T = "pu.T"
"#
        ),
        0.2,
        0.002,
    );
    let g = cl + 1.0 / rr;
    let p_ss = d * w / g;
    let tau = v / beta / g;
    let e = max_err(&r, "p", 0.0, |t| p_ss * (1.0 - (-t / tau).exp()));
    assert!(e < 1e-6 * p_ss, "pressure error {e} of {p_ss}");
    let e = max_err(&r, "T", 0.0, |t| d * p_ss * (1.0 - (-t / tau).exp()));
    assert!(e < 1e-6 * d * p_ss, "torque error {e}");
}

#[test]
fn relief_poppet_lift_at_rest_balances_the_spring() {
    // With 150 bar on a 100 bar poppet (d = 5 mm, k = 5e4 N/m): x = (dp - p_c) A_s / k.
    let r = run(
        &format!(
            r#"
[components]
{FLUID}src = {{ type = "pressure_source", P = "150 bar" }}
rv  = {{ type = "relief_valve_poppet" }}
tk  = {{ type = "tank" }}
[bonds]
b1 = "src.out -> rv.in"
b2 = "rv.out -> tk.in"
[outputs]
x = "rv.x"
q = "rv.q"
"#
        ),
        0.5,
        0.01,
    );
    let a_s = 0.25 * PI * 25e-6;
    let x = 50e5 * a_s / 5e4;
    let xl = *col(&r, "x").last().unwrap();
    assert!((xl / x - 1.0).abs() < 1e-6, "lift {xl} vs {x}");
    let dl = 1e4f64;
    let q = 0.61 * PI * 5e-3 * x * (2.0 / 867.0f64).sqrt() * 150e5
        / (150e5f64.powi(2) + dl * dl).powf(0.25);
    let ql = *col(&r, "q").last().unwrap();
    assert!((ql / q - 1.0).abs() < 1e-6, "flow {ql} vs {q}");
}

#[test]
fn double_rod_cylinder_moves_at_flow_over_area() {
    // Flow source 1 L/min into A, B to tank through a small laminar resistance:
    // the piston moves at v = Q / A_p (after the compression transient).
    let r = run(
        &format!(
            r#"
[components]
{FLUID}q  = {{ type = "flow_source", Q = "1 L/min" }}
c  = {{ type = "double_rod_cylinder", b = "0 N*s/m" }}
rl = {{ type = "laminar_restriction", R = "1e9 Pa*s/m^3" }}
tk = {{ type = "tank" }}
ps = {{ type = "pressure_sensor" }}
[bonds]
b1 = "q.out -> c.A"
b2 = "c.B -> rl.a"
b3 = "rl.b -> tk.in"
b4 = "ps.a -> c.A"
[outputs]
v = "c.v"
pa = "c.p_A"
ps = "ps.p"
"#
        ),
        0.5,
        0.01,
    );
    let a_p = 0.25 * PI * (0.05f64.powi(2) - 0.028f64.powi(2));
    let v = 1e-3 / 60.0 / a_p;
    let e = max_err(&r, "v", 0.3, |_| v);
    assert!(e < 1e-6 * v, "v error {e} of {v}");
    // p_A = p_B = R A_p v at steady state (no friction, no load)
    let p = 1e9 * a_p * v;
    let e = max_err(&r, "pa", 0.3, |_| p);
    assert!(e < 1e-4 * p, "p_A error {e} of {p}");
    let e = max_err(&r, "ps", 0.0, |t| {
        let i = (t / 0.01).round() as usize;
        col(&r, "pa")[i]
    });
    assert!(e < 1e-9, "pressure sensor");
}

#[test]
fn bad_parameters_name_the_instance_and_the_place() {
    let e = build_error("[components]\nm = { type = \"mass\", M = \"-1 kg\" }\n");
    assert!(
        e.contains("t.toml:5:") && e.contains("'m'") && e.contains("'M'"),
        "{e}"
    );
    let e = build_error("[components]\ns = { type = \"saturation\", u = \"t\", lo = 2, hi = 1 }\n");
    assert!(
        e.contains("t.toml:5:") && e.contains("'s'") && e.contains("'lo'"),
        "{e}"
    );
    let e = build_error(
        "[components]\nfluid = { type = \"fluid\" }\nv = { type = \"valve_4_3\", u = \"0\", centre = 7 }\n",
    );
    assert!(
        e.contains("t.toml:6:") && e.contains("'centre'") && e.contains("0, 1, 2, 3"),
        "{e}"
    );
}

/// The servovalve with its ports held: P = 100 bar, T = 0, A = 40 bar, B = 20 bar.
fn servovalve_run(fields: &str, t_end: f64, dt: f64) -> SimResult {
    run(
        &format!(
            r#"
[components]
{FLUID}sp = {{ type = "pressure_source", P = "100 bar" }}
sa = {{ type = "pressure_source", P = "40 bar" }}
sb = {{ type = "pressure_source", P = "20 bar" }}
tk = {{ type = "tank" }}
v  = {{ type = "servovalve", G_ST = "0 m^3/(s*Pa)", {fields} }}
[bonds]
b1 = "sp.out -> v.P"
b2 = "sa.out -> v.A"
b3 = "sb.out -> v.B"
b4 = "v.T -> tk.in"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
y = "v.y"
q_PA = "v.q_PA"
q_AT = "v.q_AT"
q_BT = "v.q_BT"
"#
        ),
        t_end,
        dt,
    )
}

#[test]
fn servovalve_lap_options_shift_the_lands() {
    let kv = (38e-3 / 60.0) / (70e5f64).sqrt() * 2f64.sqrt();
    let dl = 1e4f64;
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    // overlap 0.1 at u = 0.5, static coil and spool: P-A open 0.4, A-T closed.
    let r = servovalve_run(
        "u = \"0.5\", lap = 0.1, coil_order = 0, spool_order = 0",
        0.01,
        0.01,
    );
    let q = kv * 0.4 * sroot(60e5);
    assert!((col(&r, "q_PA")[0] - q).abs() < 1e-9 * q, "overlap q_PA");
    assert!(col(&r, "q_AT")[0].abs() < 1e-15, "overlap q_AT");
    // inside the dead band nothing flows
    let r = servovalve_run(
        "u = \"0.05\", lap = 0.1, coil_order = 0, spool_order = 0",
        0.01,
        0.01,
    );
    assert!(col(&r, "q_PA")[0].abs() < 1e-15 && col(&r, "q_BT")[0].abs() < 1e-15);
    // underlap 0.1 at u = 0: every land open 0.1
    let r = servovalve_run(
        "u = \"0\", lap = -0.1, coil_order = 0, spool_order = 0",
        0.01,
        0.01,
    );
    let q = kv * 0.1 * sroot(40e5);
    assert!((col(&r, "q_AT")[0] - q).abs() < 1e-9 * q, "underlap q_AT");
}

#[test]
fn servovalve_coil_and_spool_orders_and_the_input_clamp() {
    // first-order spool, no coil: y = u (1 - exp(-t / tau_V))
    let r = servovalve_run(
        "u = \"0.5\", coil_order = 0, spool_order = 1, tau_V = \"4 ms\"",
        0.05,
        0.0005,
    );
    let e = max_err(&r, "y", 0.0, |t| 0.5 * (1.0 - (-t / 4e-3).exp()));
    assert!(e < 1e-8, "first-order spool {e}");
    // coil (L/R = 1.25 ms) and a second lag of the same time constant, static spool:
    // y = u (1 - (1 + t / tau) exp(-t / tau))
    let r = servovalve_run("u = \"0.5\", coil_order = 2, spool_order = 0", 0.02, 0.0002);
    let tau = 0.05 / 40.0;
    let e = max_err(&r, "y", 0.0, |t| {
        0.5 * (1.0 - (1.0 + t / tau) * (-t / tau).exp())
    });
    assert!(e < 1e-8, "double coil lag {e}");
    // clamp on the input: u = 2 is limited to 1 before the amplifier and the spool is not
    // clamped, so the second-order step overshoots past 1 (zeta 0.48).
    let r = servovalve_run("u = \"2\", coil_order = 0, clamp_input = 1", 0.06, 0.0002);
    let (w, z) = (205.6f64, 0.48f64);
    let wd = w * (1.0 - z * z).sqrt();
    let step = |t: f64| {
        1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
    };
    let e = max_err(&r, "y", 0.0, step);
    assert!(e < 1e-7, "input clamp {e}");
    let peak = col(&r, "y").into_iter().fold(0.0, f64::max);
    assert!(peak > 1.15, "no overshoot past 1: {peak}");
}

#[test]
fn counterbalance_valve_holds_the_load_until_piloted_and_fills_it_freely() {
    // The static law with ideal sources at load, valve and X (p_set 200 bar, k_pilot 3,
    // dp_open 10 bar, check cracking 0.5 bar over 1 bar, both paths 10 mm^2):
    // q = Cd A (x sroot(p_l - p_v) - x_c sroot(p_v - p_l)) sqrt(2/rho).
    let (cd, a, rho, dl) = (0.61, 1e-5, 867.0f64, 1e4f64);
    let sroot = |x: f64| x / (x * x + dl * dl).powf(0.25);
    // (p_load, p_valve, p_X, x, x_c)
    let cases = [
        (150e5, 0.0, 0.0, 0.0, 0.0),    // holds: below p_set, no pilot
        (150e5, 0.0, 20e5, 1.0, 0.0),   // piloted fully open: 150 + 3 * 20 - 200 = 10 bar
        (150e5, 0.0, 18e5, 0.4, 0.0),   // piloted partly: 4 bar of 10
        (205e5, 0.0, 0.0, 0.5, 0.0),    // as a relief valve: 5 bar above p_set
        (10e5, 11e5, 0.0, 0.0, 0.5),    // free flow into the load through the check
        (10e5, 10.2e5, 30e5, 0.0, 0.0), // below the check's cracking, pilot too weak
    ];
    for (pl, pv, px, x, xc) in cases {
        let r = run(
            &format!(
                r#"
[components]
{FLUID}sl = {{ type = "pressure_source", P = "{pl} Pa" }}
sv = {{ type = "pressure_source", P = "{pv} Pa" }}
sx = {{ type = "pressure_source", P = "{px} Pa" }}
cb = {{ type = "counterbalance_valve", A_max = "10 mm^2", p_set = "200 bar" }}
[bonds]
b1 = "sl.out -> cb.load"
b2 = "cb.valve -> sv.out"
b3 = "sx.out -> cb.X"
[signals]
dummy = {{ type = "integrator", input = "0" }}
[outputs]
q = "cb.q"
x = "cb.x"
xc = "cb.x_c"
"#
            ),
            0.01,
            0.01,
        );
        let k = cd * a * (2.0 / rho).sqrt();
        let q = k * (x * sroot(pl - pv) - xc * sroot(pv - pl));
        let (qs, xs, xcs) = (col(&r, "q")[0], col(&r, "x")[0], col(&r, "xc")[0]);
        assert!(
            (xs - x).abs() < 1e-12 && (xcs - xc).abs() < 1e-12,
            "{pl} {pv} {px}: x {xs} x_c {xcs}"
        );
        assert!(
            (qs - q).abs() <= 1e-12 * q.abs().max(1e-9),
            "{pl} {pv} {px}: q {qs}, closed form {q}"
        );
    }
}

#[test]
fn counterbalance_valve_rejects_a_non_positive_setting() {
    let e = build_error(
        r#"
[components]
fluid = { type = "fluid" }
cb = { type = "counterbalance_valve", A_max = "10 mm^2", p_set = "0 bar" }
"#,
    );
    assert!(e.contains("cb") && e.contains("p_set"), "{e}");
}
