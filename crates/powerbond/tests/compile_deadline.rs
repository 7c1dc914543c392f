//! The wall-clock deadline of compilation (issue #20 item 6: `--wall-clock-limit` counts
//! compiling; a 1 s limit took 23.9 s on a 400-branch model because compilation never
//! looked at the clock). `CompileOptions::deadline` stops the compilation with
//! `CompileError::WallClockLimit` (class `Failed`, exit 3 in the CLI, the code of the
//! limit during a run); a deadline not reached changes nothing.

use powerbond::compile::{compile, CompileError, CompileOptions, Deadline};
use powerbond::{load_str, Class};
use std::time::{Duration, Instant};

/// A mass-spring chain of `n` cells (4n elements, 2n states).
fn chain(n: usize) -> String {
    let mut s = String::from(
        "[model]\nname = \"chain\"\n[parameters]\nm = \"1 kg\"\nc = \"1 m/N\"\n[elements]\n",
    );
    for k in 0..n {
        s += &format!("P{k} = {{ type = \"1\" }}\nI{k} = {{ type = \"I\", I = \"m\", p0 = \"0\" }}\nZ{k} = {{ type = \"0\" }}\nK{k} = {{ type = \"C\", C = \"c\", q0 = \"0\" }}\n");
    }
    s += "[bonds]\n";
    for k in 0..n {
        s +=
            &format!("i{k} = \"P{k} -> I{k}\"\na{k} = \"P{k} -> Z{k}\"\nk{k} = \"Z{k} -> K{k}\"\n");
        if k + 1 < n {
            s += &format!("n{k} = \"Z{k} -> P{}\"\n", k + 1);
        }
    }
    s + "[outputs]\nx = \"K0.q\"\n"
}

#[test]
fn a_used_up_deadline_stops_the_compilation_with_the_wall_clock_error() {
    let model = load_str("chain.toml", &chain(20)).unwrap();
    let opts = CompileOptions {
        deadline: Some(Deadline {
            start: Instant::now() - Duration::from_millis(10),
            limit: Duration::from_millis(1),
        }),
        ..Default::default()
    };
    let Err(e) = compile(&model, &opts) else {
        panic!("compiled past its deadline")
    };
    let msg = e.to_string();
    assert!(matches!(e, CompileError::WallClockLimit { .. }), "{msg}");
    assert!(
        msg.starts_with("the wall-clock limit of 0.001 s was used up before the simulation started: reading and compiling the model took "),
        "{msg}"
    );
    assert!(msg.contains("(stopped while assigning causality)"), "{msg}");
    let Err(placed) = powerbond::error::compile_placed(&model, &opts) else {
        panic!("no error")
    };
    assert_eq!(placed.class(), Class::Failed);
}

#[test]
fn a_large_model_stops_inside_the_compilation_and_a_distant_deadline_changes_nothing() {
    // 80,000 elements: a second or more of compilation on the test machines
    let model = load_str("chain.toml", &chain(20_000)).unwrap();
    let opts = CompileOptions {
        deadline: Some(Deadline::from_now(Duration::from_millis(20))),
        ..Default::default()
    };
    match compile(&model, &opts) {
        Err(CompileError::WallClockLimit { limit, spent, .. }) => {
            assert_eq!(limit, 0.02);
            assert!(spent >= 0.02, "{spent}");
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("80,000 elements compiled within 20 ms"),
    }
    let small = load_str("chain.toml", &chain(50)).unwrap();
    let far = CompileOptions {
        deadline: Some(Deadline::from_now(Duration::from_secs(3600))),
        ..Default::default()
    };
    let a = compile(&small, &far).unwrap();
    let b = compile(&small, &CompileOptions::default()).unwrap();
    assert_eq!(a.n_states(), 100);
    assert_eq!(a.state_names(), b.state_names());
    let x: Vec<f64> = (0..100).map(|i| (i as f64 * 0.37).sin()).collect();
    let (mut da, mut db) = (vec![0.0; 100], vec![0.0; 100]);
    a.rhs(0.0, &x, &mut da);
    b.rhs(0.0, &x, &mut db);
    assert_eq!(da, db);
}
