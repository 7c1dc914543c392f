//! The CSV header of `powerbond shaker --only step` gives every column with a physical
//! dimension its unit (`name [unit]`), taken from the model (positions m, velocity m/s,
//! chamber pressures Pa, relief flows m^3/s); the normalised spool position `x_v` and
//! command `u` (Arvani et al. 2011: both in [-1, 1]) are dimensionless, written bare.

mod common;
use common::{assert_code, p, run, temp_dir};

#[test]
fn the_step_csv_header_carries_the_units() {
    let dir = temp_dir("shaker-units");
    let o = run(&["shaker", "--only", "step", "--out", p(&dir)]);
    assert_code(&o, 0, "shaker --only step");
    let text = std::fs::read_to_string(dir.join("step.csv")).unwrap();
    let header = text
        .lines()
        .find(|l| !l.starts_with('#'))
        .expect("a header");
    let want = [
        "time [s]",
        "r [m]",
        "x [m]",
        "v [m/s]",
        "p_A [Pa]",
        "p_B [Pa]",
        "x_v",
        "u",
        "q_rvA [m^3/s]",
        "q_rvB [m^3/s]",
    ];
    let got: Vec<&str> = header.split(',').collect();
    assert_eq!(got, want, "header of step.csv");
}
