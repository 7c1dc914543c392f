//! Cost per call of the generated C right-hand side against powerbond's native code
//! (docs/fmi.md): `cargo bench -p powerbond --bench export_c`. For each model, the C code
//! is compiled with `cc -O2` and driven by a small C program, the native `System::rhs` in
//! this process, both at the initial state. Two measures:
//!
//! - time: the median over 7 alternating repeats (C, native, C, native, ...) of the mean
//!   time of a call over 100,000 calls, in ns (a median, so one repeat slowed by another
//!   process on the machine does not move it);
//! - instructions per call, counted by valgrind's callgrind (independent of the machine's
//!   load): each program is run under callgrind for N1 and N2 calls and the difference of
//!   the counts divided by N2 - N1, so start-up, model loading and native compilation
//!   cancel out. Skipped, and said so, without valgrind.
//!
//! `POWERBOND_EXPORT_C_NATIVE=MODEL:N` runs only N native calls of MODEL (a path relative
//! to the workspace) and exits: the form in which the bench runs itself under callgrind.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::export::c::generate;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Calls per timed repeat.
const CALLS: usize = 100_000;
/// Timed repeats of each side.
const REPEATS: usize = 7;
/// The two call counts of the instruction count.
const N1: usize = 2_000;
const N2: usize = 12_000;
/// Calls before anything is measured natively (warm-up, and the native compilation).
const WARM: usize = 1_000;

const MODELS: [&str; 3] = [
    "examples/shaker/models/simplified.toml",
    "examples/shaker/models/full_circuit.toml",
    "examples/verification/tank_two_orifices.toml",
];

fn system(root: &Path, m: &str) -> (powerbond::graph::Model, System) {
    let model = powerbond::model::load(&root.join(m)).expect("model");
    let sys = compile(&model, &CompileOptions::default()).expect("compile");
    (model, sys)
}

/// `calls` native calls at the initial state; returns ns per call.
fn native_calls(sys: &System, calls: usize) -> f64 {
    let x = sys.x0().to_vec();
    let mut dx = vec![0.0; x.len()];
    let mut acc = 0.0;
    let t0 = Instant::now();
    for k in 0..calls {
        sys.rhs(1e-9 * k as f64, &x, &mut dx);
        acc += dx[0];
    }
    std::hint::black_box(acc);
    t0.elapsed().as_nanos() as f64 / calls as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// The total instruction count (`Ir`) of `cmd` under callgrind, or None without valgrind.
fn instructions(cmd: &Path, args: &[String], envs: &[(&str, String)], out: &Path) -> Option<f64> {
    let o = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(cmd)
        .args(args)
        .envs(envs.iter().map(|(k, v)| (k, v)))
        .output()
        .ok()?;
    if !o.status.success() {
        eprintln!(
            "valgrind {} failed: {}",
            cmd.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        return None;
    }
    let text = std::fs::read_to_string(out).ok()?;
    // "summary: N" (or "totals: N") holds the event totals, Ir first
    text.lines()
        .find_map(|l| {
            l.strip_prefix("summary:")
                .or_else(|| l.strip_prefix("totals:"))
        })
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    if let Ok(spec) = std::env::var("POWERBOND_EXPORT_C_NATIVE") {
        let (m, n) = spec.rsplit_once(':').expect("MODEL:N");
        let (_, sys) = system(&root, m);
        native_calls(&sys, WARM);
        native_calls(&sys, n.parse().expect("N"));
        return;
    }
    let valgrind = Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !valgrind {
        println!("(valgrind not found: instruction counts skipped, times only)");
    }
    let me: PathBuf = std::env::current_exe().expect("bench executable");
    let tmp = tempfile::tempdir().expect("temp dir");
    println!(
        "model, native ns/call, C ns/call, C / native (time, median of {REPEATS}), \
         native instr/call, C instr/call, C / native (instructions)"
    );
    for m in MODELS {
        let (model, sys) = system(&root, m);
        let code = generate(&model, &sys).expect("C code");
        let pf = &code.prefix;
        let d = tmp.path();
        std::fs::write(d.join(format!("{pf}.h")), &code.header).unwrap();
        std::fs::write(d.join(format!("{pf}.c")), &code.source).unwrap();
        // the driver: argv[1] calls (after WARM unmeasured ones), prints ns per call
        let driver = format!(
            r#"#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{pf}.h"
int main(int argc, char **argv)
{{
  static {pf}_model m;
  double x[{pf}_N_STATES + 1], dx[{pf}_N_STATES + 1], acc = 0.0;
  struct timespec a, b;
  long k, calls = argc > 1 ? atol(argv[1]) : {CALLS};
  int i;
  {pf}_init(&m);
  for (i = 0; i < {pf}_N_STATES; i++) x[i] = m.x0[i];
  for (k = 0; k < {WARM}; k++) {{ {pf}_rhs(&m, 1e-9 * (double)k, x, dx); acc += dx[0]; }}
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (k = 0; k < calls; k++) {{ {pf}_rhs(&m, 1e-9 * (double)k, x, dx); acc += dx[0]; }}
  clock_gettime(CLOCK_MONOTONIC, &b);
  printf("%.3f %g\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / (double)calls, acc);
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
        let c_run = || -> f64 {
            let out = Command::new(&exe).output().expect("driver");
            String::from_utf8_lossy(&out.stdout)
                .split_whitespace()
                .next()
                .and_then(|s| s.parse().ok())
                .expect("timing")
        };
        native_calls(&sys, WARM);
        let (mut c_ns, mut nat_ns) = (Vec::new(), Vec::new());
        for _ in 0..REPEATS {
            c_ns.push(c_run());
            nat_ns.push(native_calls(&sys, CALLS));
        }
        let (c_ns, nat_ns) = (median(c_ns), median(nat_ns));
        let mut line = format!(
            "{}, {nat_ns:.1}, {c_ns:.1}, {:.2}",
            model.name,
            c_ns / nat_ns
        );
        if valgrind {
            let out = d.join("callgrind.out");
            let per_call =
                |cmd: &Path,
                 args: &dyn Fn(usize) -> Vec<String>,
                 env: &dyn Fn(usize) -> Vec<(&'static str, String)>| {
                    let a = instructions(cmd, &args(N1), &env(N1), &out)?;
                    let b = instructions(cmd, &args(N2), &env(N2), &out)?;
                    Some((b - a) / (N2 - N1) as f64)
                };
            let c_ir = per_call(&exe, &|n| vec![n.to_string()], &|_| vec![]);
            let nat_ir = per_call(&me, &|_| vec![], &|n| {
                vec![("POWERBOND_EXPORT_C_NATIVE", format!("{m}:{n}"))]
            });
            match (nat_ir, c_ir) {
                (Some(n), Some(c)) => line += &format!(", {n:.0}, {c:.0}, {:.2}", c / n),
                _ => line += ", -, -, -",
            }
        }
        println!("{line}");
    }
}
