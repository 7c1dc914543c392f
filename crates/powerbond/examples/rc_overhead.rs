//! The Rust reference of the Python package's overhead benchmark
//! (crates/powerbond-py/bench/overhead.py): 1,000 simulations of the compiled RC circuit
//! of examples/verification/rc_discharge.toml, each with a new resistance set in the
//! compiled system, the same loop the benchmark runs from Python.
//!
//! `cargo run --release -p powerbond --example rc_overhead [RUNS]` prints
//! `rust_seconds_per_run=...` and the last run's final voltage (to check both loops did
//! the same work).

use std::hint::black_box;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 1000,
    };
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/verification/rc_discharge.toml"
    );
    let model = powerbond::load(std::path::Path::new(path))?;
    let mut sys = powerbond::error::compile_placed(&model, &Default::default())?;
    let opts = powerbond::solver_options(&model, &sys, &Default::default())?;
    let mut last = 0.0;
    let start = Instant::now();
    for i in 0..runs {
        sys.set_param("R", 1.0 + i as f64 * 1e-3)?;
        let r = black_box(powerbond::simulate(&sys, &opts));
        if let Some(e) = &r.error {
            return Err(format!("run {i}: {e}").into());
        }
        last = r.last("v").unwrap_or(f64::NAN);
    }
    let secs = start.elapsed().as_secs_f64();
    println!("rust_seconds_per_run={:.9e}", secs / runs as f64);
    println!("last_v={last:e}");
    Ok(())
}
