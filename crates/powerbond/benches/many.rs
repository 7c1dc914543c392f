//! The figures of issue 18 (docs/performance.md, "Many runs and the first result"),
//! measured side by side in one run:
//!
//! * the whole process of `powerbond run examples/shaker/experiments/step.toml --no-plots
//!   --quiet` against the whole process of the C CVODE program on the same equations
//!   (`target/bench/shaker_cvode step 1 1`, built by bench/setup.sh), target 0.7x;
//! * a 1,000-run Monte Carlo sweep of the step scenario (`M_L~normal(500,50)`, one
//!   thread): CPU time per run against one run of the compiled scenario (solve and
//!   acceptance checks, the part of a run a sweep cannot share), target 1.3x.
//!
//! ```sh
//! bash bench/setup.sh && cargo build --release -p powerbond-cli
//! cargo bench -p powerbond --bench many            # about a minute
//! cargo bench -p powerbond --bench many -- --quick # a smoke run
//! ```
//!
//! Times are CPU time from /proc (this process, its threads, its children; Linux), in
//! clock ticks of 10 ms, so each figure is a total over many repetitions divided by their
//! number; the two sides of a ratio alternate in one loop so that a slower hour of a
//! shared machine slows both.

use powerbond::experiment::{self, RunControl};
use powerbond::sweep::{Sweep, SweepRunOptions, SweepSpec};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Clock ticks per second of /proc/*/stat (USER_HZ, 100 on Linux).
const TICK: f64 = 0.01;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// (this process's user + system CPU, its waited-for children's), in seconds.
fn cpu() -> (f64, f64) {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // the fields after the command name, which is in parentheses
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // fields 14-17 of stat(5): utime stime cutime cstime (index 11.. after the name)
    let g = |k: usize| f.get(k).copied().unwrap_or(0.0) * TICK;
    (g(11) + g(12), g(13) + g(14))
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let root = root();
    println!(
        "== issue 18: many runs and the first result ({})",
        if quick { "quick" } else { "full" }
    );

    // ---- 1. whole process: powerbond run against the C CVODE program
    let pb = root.join("target/release/powerbond");
    let cvode = root.join("target/bench/shaker_cvode");
    let step = root.join("examples/shaker/experiments/step.toml");
    let out = std::env::temp_dir().join(format!("powerbond-bench-many-{}", std::process::id()));
    if pb.exists() && cvode.exists() {
        let reps = if quick { 10 } else { 100 };
        let (mut t_pb, mut t_c) = (0.0, 0.0);
        for _ in 0..reps {
            let c0 = cpu().1;
            let s = Command::new(&pb)
                .arg("run")
                .arg(&step)
                .args(["--no-plots", "--quiet", "--out"])
                .arg(&out)
                .status();
            let c1 = cpu().1;
            let s2 = Command::new(&cvode).args(["step", "1", "1"]).output();
            let c2 = cpu().1;
            if !s.is_ok_and(|s| s.success()) || !s2.is_ok_and(|o| o.status.success()) {
                println!("  a run failed: no whole-process figure");
                break;
            }
            t_pb += c1 - c0;
            t_c += c2 - c1;
        }
        let (a, b) = (t_pb / reps as f64, t_c / reps as f64);
        println!(
            "  whole process, step: powerbond run {:.1} ms, CVODE program {:.1} ms: ratio {:.2} (target <= 0.7)",
            a * 1e3,
            b * 1e3,
            a / b
        );
        let _ = std::fs::remove_dir_all(&out);
    } else {
        println!(
            "  whole process: skipped ({} or {} missing: bash bench/setup.sh && cargo build --release -p powerbond-cli)",
            pb.display(),
            cvode.display()
        );
    }

    // ---- 2. a Monte Carlo sweep: CPU per run against one run of the compiled scenario
    let mut list = match experiment::from_path(&step) {
        Ok(l) => l,
        Err(e) => {
            println!("  {}: {e}", step.display());
            std::process::exit(1);
        }
    };
    let Some((ex, source)) = list.pop() else {
        println!("  no experiment in {}", step.display());
        std::process::exit(1);
    };
    let text = std::fs::read_to_string(&step).unwrap_or_default();
    let samples = if quick { 100 } else { 1000 };
    let control = RunControl {
        progress: None,
        cancel: None,
    };
    // one run of the compiled scenario, repeated
    let single = || -> Result<f64, String> {
        let (mtext, name) = source.model_text(&ex.model).map_err(|e| e.to_string())?;
        let mut spec =
            powerbond::model::read_model_str(&name, &mtext).map_err(|e| e.to_string())?;
        for (k, v) in &ex.set {
            spec.set(k, v);
        }
        let model = powerbond::model::build(&spec).map_err(|e| e.to_string())?;
        let sys = experiment::compile_for(&ex, &model).map_err(|e| e.to_string())?;
        let reps = samples / 5;
        let c0 = cpu().0;
        for _ in 0..reps {
            let r =
                experiment::run_compiled(&ex, &model, &sys, &control).map_err(|e| e.to_string())?;
            if let Some(e) = r.error {
                return Err(e);
            }
        }
        Ok((cpu().0 - c0) / reps as f64)
    };
    let sweep = || -> Result<f64, String> {
        let sw = Sweep::new(SweepSpec {
            vary: vec!["M_L~normal(500,50)".into()],
            samples: Some(samples),
            seed: 1,
            ..SweepSpec::new(&ex, source.as_ref(), &text)
        })
        .map_err(|e| e.to_string())?;
        let c0 = cpu().0;
        let o = sw
            .run(
                &SweepRunOptions {
                    jobs: Some(1),
                    ..SweepRunOptions::default()
                },
                &mut |_| {},
            )
            .map_err(|e| e.to_string())?;
        if o.failed > 0 {
            return Err(format!("{} runs failed", o.failed));
        }
        Ok((cpu().0 - c0) / samples as f64)
    };
    // alternate: single, sweep, single
    match (single(), sweep(), single()) {
        (Ok(s1), Ok(w), Ok(s2)) => {
            let s = 0.5 * (s1 + s2);
            println!(
                "  Monte Carlo sweep of {samples} runs (1 thread): {:.2} ms CPU per run; one run of the compiled scenario {:.2} ms ({:.2}, {:.2}): ratio {:.2} (target <= 1.3)",
                w * 1e3,
                s * 1e3,
                s1 * 1e3,
                s2 * 1e3,
                w / s
            );
        }
        (a, b, c) => {
            for e in [a.err(), b.err(), c.err()].into_iter().flatten() {
                println!("  failed: {e}");
            }
            std::process::exit(1);
        }
    }
}
