//! Cost per call of the generated C right-hand side against powerbond's native code
//! (docs/fmi.md): `cargo bench -p powerbond --bench export_c`. For each model, the C code
//! is compiled with `cc -O2` and timed by a small driver (clock_gettime), the native
//! `System::rhs` in this process, both over the same number of calls at the initial state.

use powerbond::compile::{compile, CompileOptions};
use powerbond::export::c::generate;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

const CALLS: usize = 200_000;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tmp = tempfile::tempdir().expect("temp dir");
    println!("model, native ns/call, C ns/call, C / native");
    for m in [
        "examples/shaker/models/simplified.toml",
        "examples/shaker/models/full_circuit.toml",
        "examples/verification/tank_two_orifices.toml",
    ] {
        let model = powerbond::model::load(&root.join(m)).expect("model");
        let sys = compile(&model, &CompileOptions::default()).expect("compile");
        let code = generate(&model, &sys).expect("C code");
        let pf = &code.prefix;
        let d = tmp.path();
        std::fs::write(d.join(format!("{pf}.h")), &code.header).unwrap();
        std::fs::write(d.join(format!("{pf}.c")), &code.source).unwrap();
        let driver = format!(
            r#"#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "{pf}.h"
int main(void)
{{
  static {pf}_model m;
  double x[{pf}_N_STATES + 1], dx[{pf}_N_STATES + 1], acc = 0.0;
  struct timespec a, b;
  long k;
  int i;
  {pf}_init(&m);
  for (i = 0; i < {pf}_N_STATES; i++) x[i] = m.x0[i];
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (k = 0; k < {CALLS}; k++) {{ {pf}_rhs(&m, 1e-9 * (double)k, x, dx); acc += dx[0]; }}
  clock_gettime(CLOCK_MONOTONIC, &b);
  printf("%.3f %g\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / {CALLS}.0, acc);
  return 0;
}}
"#
        );
        std::fs::write(d.join("bench.c"), driver).unwrap();
        let exe = d.join(format!("bench_{pf}"));
        let st = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
            .args(["-std=c99", "-O2", "-o"])
            .arg(&exe)
            .arg(d.join("bench.c"))
            .arg(d.join(format!("{pf}.c")))
            .arg("-lm")
            .status()
            .expect("cc");
        assert!(st.success());
        let out = Command::new(&exe).output().expect("driver");
        let c_ns: f64 = String::from_utf8_lossy(&out.stdout)
            .split_whitespace()
            .next()
            .and_then(|s| s.parse().ok())
            .expect("timing");
        let x = sys.x0().to_vec();
        let mut dx = vec![0.0; x.len()];
        let mut acc = 0.0;
        for k in 0..1000 {
            sys.rhs(1e-9 * k as f64, &x, &mut dx); // warm-up (and the native compilation)
        }
        let t0 = Instant::now();
        for k in 0..CALLS {
            sys.rhs(1e-9 * k as f64, &x, &mut dx);
            acc += dx[0];
        }
        let native_ns = t0.elapsed().as_nanos() as f64 / CALLS as f64;
        std::hint::black_box(acc);
        println!(
            "{}, {native_ns:.1}, {c_ns:.1}, {:.2}",
            model.name,
            c_ns / native_ns
        );
    }
}
