//! `--wall-clock-limit` counts loading the model (issue #20 item 6): reading the file,
//! expanding its components and building it stop at the limit with the wall-clock error
//! (exit 3) naming the loading stage. Before, only compilation looked at the clock, so
//! a 10 ms limit on a model that takes seconds to read ran through the whole reading
//! and building and stopped "while assigning causality".

mod common;
use common::*;

#[test]
fn a_tiny_wall_clock_limit_stops_while_the_model_is_loaded() {
    let dir = temp_dir("load-deadline");
    let n = 20_000; // 80,000 elements, about a second to read and build
    let s = mass_spring_chain(n);
    let model = dir.join("chain.toml");
    std::fs::write(&model, s).unwrap();
    let out = dir.join("chain.csv");
    let o = run(&[
        "simulate",
        p(&model),
        "--t-end",
        "1e-3",
        "--wall-clock-limit",
        "0.01",
        "--set",
        "m=2",
        "-o",
        p(&out),
        "--quiet",
    ]);
    assert_code(&o, 3, "a 10 ms limit while 80,000 elements are read");
    let e = stderr(&o);
    assert!(
        e.contains("the wall-clock limit of 0.01 s was used up before the simulation started: reading and compiling the model took "),
        "{e}"
    );
    assert!(
        e.contains("(stopped while reading the model)")
            || e.contains("(stopped while building the model: "),
        "stopped after loading: {e}"
    );
    assert!(!out.exists());
    // a limit not reached changes nothing, --set included
    let small = dir.join("rc.toml");
    std::fs::write(&small, "[model]\nname = \"rc\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nJ = { type = \"0\" }\nC1 = { type = \"C\", C = \"C\", q0 = \"1\" }\nR1 = { type = \"R\", R = \"R\" }\n[bonds]\nb1 = \"J -> C1\"\nb2 = \"J -> R1\"\n[outputs]\nq = \"C1.q\"\n").unwrap();
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    let base = [
        "simulate",
        p(&small),
        "--t-end",
        "1",
        "--set",
        "R=2",
        "--quiet",
    ];
    let with: Vec<&str> = base
        .iter()
        .copied()
        .chain(["--wall-clock-limit", "3600", "-o", p(&a)])
        .collect();
    let without: Vec<&str> = base.iter().copied().chain(["-o", p(&b)]).collect();
    assert_code(&run(&with), 0, "a distant limit");
    assert_code(&run(&without), 0, "no limit");
    let (ta, tb) = (
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap(),
    );
    assert_eq!(ta, tb);
    // q(1) = exp(-1 / (R C)) with R = 2 from --set
    let last: Vec<f64> = ta
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((last[0] - 1.0).abs() < 1e-12);
    assert!((last[1] - (-0.5f64).exp()).abs() < 1e-4, "{last:?}");
}
