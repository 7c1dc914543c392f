//! Tiered evaluation (issue 18): a run starts on the tape interpreter and its tapes
//! compile themselves to native code after a number of evaluations
//! (`CompileOptions::native_after`). The native code computes what the interpreter
//! computes, so the threshold must not change a single bit of a result: the same run
//! with the threshold at 0 (native code from the start), at infinity (interpreted
//! throughout) and in the middle of the run (switching over while the solver runs) gives
//! identical output columns, states and step statistics. Checked on the shaker's step
//! scenario (events, the hydraulic laws) and on a tank draining through two orifices,
//! whose pressure between them is a nonlinear loop solved by Newton at every evaluation
//! (the loop tapes tier too); the tank's level is also compared with its closed form.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::experiment::{solver_options, SimOverrides};
use powerbond::sim::{simulate, SimResult};
use std::path::Path;

fn example(rel: &str) -> powerbond::graph::Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(rel);
    powerbond::model::load(&path).expect("the example model loads")
}

fn run(model: &powerbond::graph::Model, native_after: usize) -> (System, SimResult) {
    let sys = compile(
        model,
        &CompileOptions {
            native_after: Some(native_after),
            ..Default::default()
        },
    )
    .expect("compiles");
    let opts = solver_options(model, &sys, &SimOverrides::default()).expect("options");
    let r = simulate(&sys, &opts);
    assert!(r.error.is_none(), "{:?}", r.error);
    (sys, r)
}

/// A result's times, output rows and states as bits, and its step counts.
type Bits = (Vec<u64>, Vec<Vec<u64>>, Vec<Vec<u64>>, String);

/// Every number of a result as bits: times, output rows, states, and the step counts.
fn bits(r: &SimResult) -> Bits {
    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (
        b(&r.t),
        r.rows.iter().map(|row| b(row)).collect(),
        r.states.iter().map(|x| b(x)).collect(),
        format!("{:?}", r.stats),
    )
}

fn same_for_every_threshold(model: &powerbond::graph::Model) -> SimResult {
    let (sys_never, never) = run(model, usize::MAX);
    assert!(!sys_never.tape_sizes().native, "interpreted throughout");
    let (sys_now, now) = run(model, 0);
    if !sys_now.tape_sizes().native {
        eprintln!("no native code on this platform: only the interpreter was compared");
    }
    let reference = bits(&never);
    assert_eq!(
        bits(&now),
        reference,
        "native from the start vs interpreted"
    );
    // part-way through the solve (the rhs runs hundreds of times in both models)
    for after in [1, 37, 400] {
        let (sys_mid, mid) = run(model, after);
        assert_eq!(
            sys_mid.tape_sizes().native,
            sys_now.tape_sizes().native,
            "the rhs tape switched to native code after {after} evaluations"
        );
        assert_eq!(bits(&mid), reference, "switching after {after} evaluations");
    }
    never
}

#[test]
fn shaker_step_is_identical_native_interpreted_and_switched_mid_run() {
    let model = example("shaker/models/simplified.toml");
    let r = same_for_every_threshold(&model);
    assert!(r.t.len() > 100, "{} rows", r.t.len());
}

#[test]
fn newton_loop_tapes_tier_without_changing_the_result() {
    let model = example("verification/tank_two_orifices.toml");
    let r = same_for_every_threshold(&model);
    // the closed form: sqrt(h) falls linearly while the tank drains (see the model file)
    let (area, rho, g, h0, k1, k2): (f64, f64, f64, f64, f64, f64) =
        (0.5, 1000.0, 9.81, 2.0, 2e-4, 3e-4);
    let keff = 1.0 / (1.0 / (k1 * k1) + 1.0 / (k2 * k2)).sqrt();
    let rate = keff * (rho * g).sqrt() / (2.0 * area);
    let t_empty = h0.sqrt() / rate;
    let h = r.column("h").expect("an output h");
    let mut checked = 0;
    for (&t, &hv) in r.t.iter().zip(&h) {
        if t < t_empty - 2.0 {
            let want = h0.sqrt() - rate * t;
            assert!(
                (hv.sqrt() - want).abs() < 1e-4 * h0.sqrt(),
                "t = {t}: sqrt h {} want {want}",
                hv.sqrt()
            );
            checked += 1;
        }
    }
    assert!(checked > 10, "{checked} instants checked");
}
