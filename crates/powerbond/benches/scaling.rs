//! Cost against model size (issue #20, item 6; docs/performance.md, "Scaling with model
//! size"): each generated shape on a doubling series N, 2N, 4N, 8N, timed from the model
//! text to a compiled system (`model::load_str` then `compile`, what `powerbond check`
//! does), with the fitted exponent p of time ~ N^p (least squares on log-log).
//!
//! ```sh
//! cargo bench -p powerbond --bench scaling            # a few minutes on a shared machine
//! cargo bench -p powerbond --bench scaling -- --quick # the three smaller sizes
//! cargo bench -p powerbond --bench scaling -- hub bridge ring # only these shapes
//! ```
//!
//! Shapes:
//! * `chain`: a mass-spring chain, N (1-junction with I, 0-junction with C) cells, 4N
//!   elements;
//! * `ladder`: an RC ladder of N cells driven by an effort source (0-junction with C,
//!   1-junction with R);
//! * `star`: one 0-junction with N series R-C branches (a 1-junction each);
//! * `doubled`: the ladder with a second capacitor on each 0-junction (N capacitors in
//!   derivative causality, each coupled to its neighbours only: a sparse linear system);
//! * `hub`: the star fed through a resistor (Se, 1-junction with R, then the hub): one
//!   algebraic loop through every branch resistor (one tear), whose solution every state
//!   derivative holds: a dense Jacobian of N^2 entries, so N^2 at best;
//! * `bridge`: N resistors in parallel between two 0-junctions, fed through a resistor,
//!   a capacitor on the far side: one loop through every resistor;
//! * `ring`: a ring of N 0-junctions, each with a resistor to ground, joined by
//!   resistors, fed by a flow source into a capacitor on the first: one loop of about N
//!   tears (a sparse cyclic linear system, eliminated symbolically);
//! * `parallel`: one 0-junction with N capacitors and N resistors directly on it (N - 1
//!   capacitors in derivative causality: one dense linear system of N - 1 unknowns);
//! * `sum`: one parameter defined as a sum of N constants;
//! * `outputs`: an RC model with N outputs.
//!
//! Times are the CPU time of the thread (`/proc/thread-self/schedstat`), the best of a
//! few repetitions for runs under 0.2 s; the ratio between sizes, not the absolute
//! figure, is the result.

use powerbond::compile::{compile, CompileOptions};
use powerbond::model::load_str;
use std::time::Instant;

/// The model text of `shape` at size `n`.
fn model(shape: &str, n: usize) -> String {
    let mut s = String::new();
    let mut line = |t: String| {
        s.push_str(&t);
        s.push('\n');
    };
    match shape {
        "chain" => {
            line(
                "[model]\nname = \"chain\"\n[parameters]\nm = \"1 kg\"\nc = \"1 m/N\"\n[elements]"
                    .into(),
            );
            for k in 0..n {
                line(format!("P{k} = {{ type = \"1\" }}\nI{k} = {{ type = \"I\", I = \"m\", p0 = \"0\" }}\nZ{k} = {{ type = \"0\" }}\nK{k} = {{ type = \"C\", C = \"c\", q0 = \"0\" }}"));
            }
            line("[bonds]".into());
            for k in 0..n {
                line(format!(
                    "i{k} = \"P{k} -> I{k}\"\na{k} = \"P{k} -> Z{k}\"\nk{k} = \"Z{k} -> K{k}\""
                ));
                if k + 1 < n {
                    line(format!("n{k} = \"Z{k} -> P{}\"", k + 1));
                }
            }
            line("[outputs]\nx = \"K0.q\"".into());
        }
        "ladder" => {
            line("[model]\nname = \"ladder\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nS = { type = \"Se\", effort = \"1\" }\nJ1_0 = { type = \"1\" }\nR_0 = { type = \"R\", R = \"R\" }".into());
            for k in 0..n {
                line(format!("J0_{k} = {{ type = \"0\" }}\nC_{k} = {{ type = \"C\", C = \"C\", q0 = \"0\" }}\nJ1_{} = {{ type = \"1\" }}\nR_{} = {{ type = \"R\", R = \"R\" }}", k + 1, k + 1));
            }
            line("[bonds]\ns = \"S -> J1_0\"\nr0 = \"J1_0 -> R_0\"".into());
            for k in 0..n {
                line(format!("a{k} = \"J1_{k} -> J0_{k}\"\nc{k} = \"J0_{k} -> C_{k}\"\nb{k} = \"J0_{k} -> J1_{}\"\nr{} = \"J1_{} -> R_{}\"", k + 1, k + 1, k + 1, k + 1));
            }
            line("[outputs]\nq = \"C_0.q\"".into());
        }
        "doubled" => {
            line("[model]\nname = \"doubled\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nS = { type = \"Se\", effort = \"1\" }\nJ1_0 = { type = \"1\" }\nR_0 = { type = \"R\", R = \"R\" }".into());
            for k in 0..n {
                line(format!("J0_{k} = {{ type = \"0\" }}\nC_{k} = {{ type = \"C\", C = \"C\", q0 = \"0\" }}\nD_{k} = {{ type = \"C\", C = \"C\" }}\nJ1_{} = {{ type = \"1\" }}\nR_{} = {{ type = \"R\", R = \"R\" }}", k + 1, k + 1));
            }
            line("[bonds]\ns = \"S -> J1_0\"\nr0 = \"J1_0 -> R_0\"".into());
            for k in 0..n {
                line(format!("a{k} = \"J1_{k} -> J0_{k}\"\nc{k} = \"J0_{k} -> C_{k}\"\nd{k} = \"J0_{k} -> D_{k}\"\nb{k} = \"J0_{k} -> J1_{}\"\nr{} = \"J1_{} -> R_{}\"", k + 1, k + 1, k + 1, k + 1));
            }
            line("[outputs]\nq = \"C_0.q\"".into());
        }
        "star" => {
            line("[model]\nname = \"star\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nJ = { type = \"0\" }\nS = { type = \"Se\", effort = \"1\" }".into());
            for k in 0..n {
                line(format!("J{k} = {{ type = \"1\" }}\nR{k} = {{ type = \"R\", R = \"R\" }}\nC{k} = {{ type = \"C\", C = \"C\", q0 = \"0\" }}"));
            }
            line("[bonds]\ns = \"S -> J\"".into());
            for k in 0..n {
                line(format!(
                    "a{k} = \"J -> J{k}\"\nb{k} = \"J{k} -> R{k}\"\nc{k} = \"J{k} -> C{k}\""
                ));
            }
            line("[outputs]\nq = \"C0.q\"".into());
        }
        "hub" => {
            line("[model]\nname = \"hub\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nJ = { type = \"0\" }\nS = { type = \"Se\", effort = \"1\" }\nJS = { type = \"1\" }\nRS = { type = \"R\", R = \"R\" }".into());
            for k in 0..n {
                line(format!("J{k} = {{ type = \"1\" }}\nR{k} = {{ type = \"R\", R = \"R\" }}\nC{k} = {{ type = \"C\", C = \"C\", q0 = \"0\" }}"));
            }
            line("[bonds]\ns = \"S -> JS\"\nr = \"JS -> RS\"\nh = \"JS -> J\"".into());
            for k in 0..n {
                line(format!(
                    "a{k} = \"J -> J{k}\"\nb{k} = \"J{k} -> R{k}\"\nc{k} = \"J{k} -> C{k}\""
                ));
            }
            line("[outputs]\nq = \"C0.q\"".into());
        }
        "bridge" => {
            line("[model]\nname = \"bridge\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nS = { type = \"Se\", effort = \"1\" }\nJS = { type = \"1\" }\nRS = { type = \"R\", R = \"R\" }\nA = { type = \"0\" }\nB = { type = \"0\" }\nCL = { type = \"C\", C = \"C\", q0 = \"0\" }".into());
            for k in 0..n {
                line(format!(
                    "J{k} = {{ type = \"1\" }}\nR{k} = {{ type = \"R\", R = \"R\" }}"
                ));
            }
            line(
                "[bonds]\ns = \"S -> JS\"\nr = \"JS -> RS\"\nh = \"JS -> A\"\nl = \"B -> CL\""
                    .into(),
            );
            for k in 0..n {
                line(format!(
                    "a{k} = \"A -> J{k}\"\nb{k} = \"J{k} -> R{k}\"\nc{k} = \"J{k} -> B\""
                ));
            }
            line("[outputs]\nq = \"CL.q\"".into());
        }
        "ring" => {
            line("[model]\nname = \"ring\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nF = { type = \"Sf\", flow = \"1\" }\nCL = { type = \"C\", C = \"C\", q0 = \"0\" }".into());
            for k in 0..n {
                line(format!("Z{k} = {{ type = \"0\" }}\nG{k} = {{ type = \"R\", R = \"R\" }}\nJ{k} = {{ type = \"1\" }}\nR{k} = {{ type = \"R\", R = \"R\" }}"));
            }
            line("[bonds]\nf = \"F -> Z0\"\nl = \"Z0 -> CL\"".into());
            for k in 0..n {
                line(format!(
                    "g{k} = \"Z{k} -> G{k}\"\na{k} = \"Z{k} -> J{k}\"\nr{k} = \"J{k} -> R{k}\"\nb{k} = \"J{k} -> Z{}\"",
                    (k + 1) % n
                ));
            }
            line("[outputs]\nq = \"CL.q\"".into());
        }
        "parallel" => {
            line("[model]\nname = \"parallel\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nJ = { type = \"0\" }".into());
            for k in 0..n {
                line(format!("R{k} = {{ type = \"R\", R = \"R\" }}\nC{k} = {{ type = \"C\", C = \"C\", q0 = \"1\" }}"));
            }
            line("[bonds]".into());
            for k in 0..n {
                line(format!("b{k} = \"J -> R{k}\"\nc{k} = \"J -> C{k}\""));
            }
            line("[outputs]\nq = \"C0.q\"".into());
        }
        "sum" => {
            let terms = vec!["1"; n].join(" + ");
            line(format!("[model]\nname = \"sum\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\nk = \"{terms}\"\n[elements]\nJ = {{ type = \"0\" }}\nC1 = {{ type = \"C\", C = \"C\", q0 = \"k\" }}\nR1 = {{ type = \"R\", R = \"R\" }}\n[bonds]\nb1 = \"J -> C1\"\nb2 = \"J -> R1\"\n[outputs]\nq = \"C1.q\""));
        }
        "outputs" => {
            line("[model]\nname = \"outputs\"\n[parameters]\nR = \"1 Ohm\"\nC = \"1 F\"\n[elements]\nJ = { type = \"0\" }\nC1 = { type = \"C\", C = \"C\", q0 = \"1\" }\nR1 = { type = \"R\", R = \"R\" }\n[bonds]\nb1 = \"J -> C1\"\nb2 = \"J -> R1\"\n[outputs]".into());
            for k in 0..n {
                line(format!("o{k} = \"C1.q\""));
            }
        }
        other => panic!("unknown shape {other}"),
    }
    s
}

/// CPU time of this thread in seconds (`/proc/thread-self/schedstat`, nanoseconds on the
/// CPU; Linux), or wall-clock time from `origin` where that file is missing. CPU time,
/// because the machines these figures come from are shared: wall time varies severalfold
/// between identical runs there.
fn clock(origin: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or_else(|| origin.elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

/// Seconds from text to compiled system (best of up to 3 when short).
fn time(text: &str) -> f64 {
    let origin = Instant::now();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = clock(origin);
        let m = load_str("bench.toml", text).expect("the generated model loads");
        let sys = compile(&m, &CompileOptions::default()).expect("the generated model compiles");
        std::hint::black_box(&sys);
        let dt = clock(origin) - t0;
        best = best.min(dt);
        if dt > 0.2 {
            break;
        }
    }
    best
}

/// Least-squares slope of log t against log n.
fn exponent(pts: &[(usize, f64)]) -> f64 {
    let xs: Vec<f64> = pts.iter().map(|p| (p.0 as f64).ln()).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.1.max(1e-6).ln()).collect();
    let k = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / k, ys.iter().sum::<f64>() / k);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    // shape names after `--` run only those (`-- parallel hub`)
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    // (shape, N): the series is N, 2N, 4N, 8N
    let shapes: [(&str, usize); 10] = [
        ("chain", 5_000),
        ("ladder", 5_000),
        ("star", 5_000),
        ("doubled", 1_000),
        ("hub", 100),
        ("bridge", 5_000),
        ("ring", 50),
        ("parallel", 1_000),
        ("sum", 25_000),
        ("outputs", 10_000),
    ];
    println!(
        "== issue 20: cost against model size, text to compiled system ({})",
        if quick { "quick" } else { "full" }
    );
    let mut table = Vec::new();
    for (shape, n0) in shapes {
        if !only.is_empty() && !only.iter().any(|o| o == shape) {
            continue;
        }
        let steps = if quick { 3 } else { 4 };
        let mut pts = Vec::new();
        for k in 0..steps {
            let n = n0 << k;
            let text = model(shape, n);
            let t = time(&text);
            println!("{shape:>9} N = {n:>7}: {t:8.3} s");
            pts.push((n, t));
        }
        table.push((shape, pts.clone(), exponent(&pts)));
    }
    println!("\n| shape | N | 2N | 4N | 8N | exponent |\n|---|---|---|---|---|---|");
    for (shape, pts, p) in table {
        let cells: Vec<String> = pts.iter().map(|(n, t)| format!("{n}: {t:.3} s")).collect();
        println!("| {shape} | {} | {p:.2} |", cells.join(" | "));
    }
}
