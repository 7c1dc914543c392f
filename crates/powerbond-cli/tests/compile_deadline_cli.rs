//! `--wall-clock-limit` counts compilation (issue #20 item 6): on a model that takes
//! seconds to compile, a tiny limit stops inside the compilation with the wall-clock
//! error (exit 3) saying where it stopped; before, compilation ran to its end and the
//! limit was only looked at afterwards (a 1 s limit took 23.9 s).

mod common;
use common::*;

#[test]
fn a_tiny_wall_clock_limit_stops_the_compilation_of_a_large_model() {
    let dir = temp_dir("compile-deadline");
    let n = 20_000; // 80,000 elements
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
        "-o",
        p(&out),
        "--quiet",
    ]);
    assert_code(&o, 3, "a 10 ms limit on 80,000 elements");
    let e = stderr(&o);
    assert!(
        e.contains("the wall-clock limit of 0.01 s was used up before the simulation started: reading and compiling the model took ")
            && e.contains("(stopped while "),
        "{e}"
    );
    assert!(!out.exists());
}
