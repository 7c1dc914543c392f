//! Cost of the shapes that put many unknowns in one algebraic loop (issue #20 item 6,
//! docs/performance.md "Scaling with model size"). A hub of N R-C branches on one
//! 0-junction fed through a resistor has one loop through every branch resistor; its
//! solution (the hub's effort) is in every state derivative, so the Jacobian is dense.
//! It was differentiated one entry at a time, each walk covering the shared loop
//! solution: N^3 (200 branches 3.6 s, 600 about 100 s). Now one pass per column: N^2,
//! the size of the Jacobian. The test compiles 600 branches under a deadline far above
//! what that takes now and far below what it took, and checks the equations and the
//! Jacobian against the circuit's closed form.

use powerbond::compile::{compile, CompileOptions, Deadline};
use powerbond::load_str;
use std::time::Duration;

/// Se (1 V) - 1-junction with RS - 0-junction hub - n x (1-junction with R and C).
fn hub(n: usize, rs: f64, r: f64, c: f64) -> String {
    let mut s = format!("[model]\nname = \"hub\"\n[parameters]\nR = \"{r} Ohm\"\nRS = \"{rs} Ohm\"\nC = \"{c} F\"\n[elements]\nJ = {{ type = \"0\" }}\nS = {{ type = \"Se\", effort = \"1\" }}\nJS = {{ type = \"1\" }}\nRS = {{ type = \"R\", R = \"RS\" }}\n");
    for k in 0..n {
        s += &format!("J{k} = {{ type = \"1\" }}\nR{k} = {{ type = \"R\", R = \"R\" }}\nC{k} = {{ type = \"C\", C = \"C\", q0 = \"0\" }}\n");
    }
    s += "[bonds]\ns = \"S -> JS\"\nr = \"JS -> RS\"\nh = \"JS -> J\"\n";
    for k in 0..n {
        s += &format!("a{k} = \"J -> J{k}\"\nb{k} = \"J{k} -> R{k}\"\nc{k} = \"J{k} -> C{k}\"\n");
    }
    s + "[outputs]\nq = \"C0.q\"\n"
}

#[test]
fn a_hub_of_600_branches_compiles_quickly_with_the_circuit_equations() {
    let (n, rs, r, c) = (600, 2.0, 1.5, 0.5);
    let model = load_str("hub.toml", &hub(n, rs, r, c)).unwrap();
    // about 1 s of CPU now (0.07 s at 200 branches); the per-entry derivatives took
    // about 100 s (3.6 s at 200, cubic)
    let opts = CompileOptions {
        deadline: Some(Deadline::from_now(Duration::from_secs(40))),
        ..Default::default()
    };
    let sys = compile(&model, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sys.n_states(), n);
    // The hub effort e: (1 - e) / RS = sum_k (e - q_k / C) / R, so
    // e = (1 / RS + sum_k q_k / (C R)) / (1 / RS + n / R); dq_k/dt = (e - q_k / C) / R.
    let x: Vec<f64> = (0..n)
        .map(|k| ((k * 37 % 101) as f64 - 50.0) * 0.01)
        .collect();
    let den = 1.0 / rs + n as f64 / r;
    let e = (1.0 / rs + x.iter().sum::<f64>() / (c * r)) / den;
    let mut dx = vec![0.0; n];
    sys.rhs(0.0, &x, &mut dx);
    for k in 0..n {
        let want = (e - x[k] / c) / r;
        assert!(
            (dx[k] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "row {k}"
        );
    }
    // d(dq_k/dt)/dq_j = 1 / (C R^2 den) - [k = j] / (C R): dense
    let pat = sys.jacobian_pattern();
    assert_eq!(pat.len(), n * n, "the Jacobian is dense");
    let mut v = vec![0.0; pat.len()];
    sys.jacobian(0.0, &x, &mut v);
    let off = 1.0 / (c * r * r * den);
    for (&(i, j), &got) in pat.iter().zip(&v) {
        let want = off - if i == j { 1.0 / (c * r) } else { 0.0 };
        assert!(
            (got - want).abs() <= 1e-12,
            "entry ({i}, {j}): {got} vs {want}"
        );
    }
}
