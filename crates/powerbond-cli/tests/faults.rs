//! Faults outside the model text (issue #20): inputs that are devices or pipes, outputs
//! on a full disk, interruption by signals, concurrent processes, untrusted names.
//! Each test runs the real binary in a child process. One idea (the faults, in its
//! item order, sharing the child-process helpers), so the file stays whole.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Run the binary with `args`, killed after `secs` (a test that would block forever on a
/// FIFO fails instead of hanging).
fn run_within(args: &[&str], secs: u64) -> Output {
    let child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot run the powerbond binary");
    let pid = child.id();
    // collect the output on a thread (a large output must not fill the pipe and block)
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(o) => o.expect("output"),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("{args:?} did not finish within {secs} s (blocked?)");
        }
    }
}

fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("running mkfifo");
    assert!(st.success(), "mkfifo {}", path.display());
}

fn example(rel: &str) -> PathBuf {
    root().join(rel)
}

// ---------------------------------------------------------------------------------------
// Item 4: every path read is a regular file, read within its limit.

#[test]
fn devices_fifos_and_folders_are_refused_as_inputs_without_blocking() {
    let dir = temp_dir("nonregular");
    let fifo = dir.join("pipe.toml");
    mkfifo(&fifo);
    let exp = example("examples/shaker/experiments/step.toml");
    let table = dir.join("t.csv");
    std::fs::write(&table, "time,x\n0,1\n1,2\n").unwrap();
    for (path, kind) in [
        ("/dev/zero", "a character device"),
        ("/dev/urandom", "a character device"),
        (p(&fifo), "a FIFO (named pipe)"),
        (p(&dir), "a directory"),
    ] {
        let expect = format!("{path}: cannot read the file: it is {kind}, not a regular file");
        let mut cases: Vec<(Vec<&str>, i32, String)> = vec![
            (vec!["check", path], 2, expect.clone()),
            (vec!["simulate", path], 2, expect.clone()),
            (vec!["diagram", path], 2, expect.clone()),
            (
                vec!["plot", path, "--out", "/nonexistent/x.png"],
                2,
                format!("{path}: it is {kind}"),
            ),
            (
                vec!["metrics", path, "--signal", "x"],
                2,
                format!("{path}: it is {kind}"),
            ),
            (
                vec!["merge", path, p(&table)],
                2,
                format!("{path}: it is {kind}"),
            ),
        ];
        if kind != "a directory" {
            // a folder is a folder of experiments for `run` (tested elsewhere)
            cases.push((vec!["run", path], 2, expect.clone()));
            cases.push((vec!["sweep", path, "--vary", "K=1,2"], 2, expect.clone()));
        }
        let _ = &exp;
        for (args, code, msg) in cases {
            let o = run_within(&args, 20);
            assert_code(&o, code, &format!("{args:?}"));
            assert!(
                stderr(&o).contains(&msg),
                "{args:?}: expected '{msg}' in:\n{}",
                stderr(&o)
            );
        }
    }
    // a model that names a FIFO as its experiment's model
    let e = dir.join("exp.toml");
    std::fs::write(&e, "[experiment]\nname = \"e\"\nmodel = \"pipe.toml\"\n").unwrap();
    let o = run_within(&["run", p(&e), "--out", p(&dir.join("out"))], 20);
    assert_code(&o, 2, "run with a FIFO model");
    assert!(
        stderr(&o)
            .contains("cannot read the model file: it is a FIFO (named pipe), not a regular file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_oversized_model_is_refused_from_its_size_before_reading() {
    let dir = temp_dir("big");
    let big = dir.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    // a sparse 20 GB file: reading it whole would exhaust memory
    f.set_len(20_000_000_000).unwrap();
    let o = run_within(&["check", p(&big)], 20);
    assert_code(&o, 2, "check of a 20 GB file");
    assert!(
        stderr(&o).contains(&format!(
            "{}:1:1: the file is 20000.0 MB; model and experiment files are limited to 16 MB",
            p(&big)
        )),
        "{}",
        stderr(&o)
    );
    let o = run_within(&["merge", p(&big)], 20);
    assert_code(&o, 2, "merge of a 20 GB file");
    assert!(
        stderr(&o).contains("the limit is 1024 MB"),
        "{}",
        stderr(&o)
    );
}

// ---------------------------------------------------------------------------------------
// Item 2: outputs are written whole or not at all.

/// Run the binary under a file-size limit of `kb` KiB (RLIMIT_FSIZE, with SIGXFSZ
/// ignored so a write beyond it fails with EFBIG as on a full disk).
fn run_fsize_limited(kb: u32, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {}; exec \"$0\" \"$@\"",
            kb * 2 // 512-byte blocks in sh, 1024 in bash: at most 2 kb KiB either way
        ))
        .arg(bin())
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("running sh")
}

/// The files of a folder other than the lock file, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !(n.starts_with('.') && n.ends_with(".lock")))
        .collect();
    v.sort();
    v
}

#[test]
fn a_full_disk_leaves_no_half_file_and_exits_1_naming_the_file() {
    let dir = temp_dir("fsize");
    let model = example("examples/verification/rc_discharge.toml");
    let out = dir.join("r.csv");
    std::fs::write(&out, "old complete file\n").unwrap();
    // 50,001 rows of 4 numbers: about 3 MB, far above the 64 KiB allowed
    let o = run_fsize_limited(
        64,
        &[
            "simulate",
            p(&model),
            "--dt-out",
            "1e-4",
            "-o",
            p(&out),
            "--quiet",
        ],
    );
    assert_code(&o, 1, "simulate into a full disk");
    assert!(
        stderr(&o).contains(&format!("writing {}: File too large", p(&out))),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "old complete file\n"
    );
    assert_eq!(listing(&dir), ["r.csv"], "a temporary file was left behind");

    // `run`: the scenario CSV does not fit: exit 1 (an I/O failure, not bad input), no
    // torn CSV under its name
    let exp = dir.join("e.toml");
    std::fs::copy(&model, dir.join("rc.toml")).unwrap();
    std::fs::write(
        &exp,
        "[experiment]\nname = \"rc\"\nmodel = \"rc.toml\"\n[simulation]\ndt_out = 1e-4\n",
    )
    .unwrap();
    let run_out = dir.join("out");
    let o = run_fsize_limited(
        64,
        &[
            "run",
            p(&exp),
            "--out",
            p(&run_out),
            "--no-plots",
            "--quiet",
        ],
    );
    assert_code(&o, 1, "run into a full disk");
    assert!(
        stderr(&o).contains(&format!(
            "writing {}: File too large",
            p(&run_out.join("rc.csv"))
        )),
        "{}",
        stderr(&o)
    );
    assert!(listing(&run_out).is_empty(), "{:?}", listing(&run_out));
}

// ---------------------------------------------------------------------------------------
// Item 1: SIGINT/SIGTERM stop the run at the next step and keep what was computed.

/// Start the binary, send `signal` ("INT", "TERM") after `after`, and collect its output.
fn interrupt_after(args: &[&str], signal: &str, after: Duration) -> Output {
    let child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot run the powerbond binary");
    std::thread::sleep(after);
    let st = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("running kill");
    assert!(
        st.success(),
        "kill -{signal}: the process had already ended"
    );
    child.wait_with_output().expect("output")
}

/// The shaker's hose line with a 1,000-segment hose: over a minute to simulate 30 s.
fn long_hose_model(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(example("examples/shaker/models/hose_line.toml")).unwrap();
    let text = text.replace("segments = \"1\"", "segments = \"1000\"");
    assert!(text.contains("segments = \"1000\""));
    let path = dir.join("hose1000.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every data row of a CSV has the header's number of numeric fields, the file ends
/// with a line break; returns the times.
fn complete_rows(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "{}: cut last line", path.display());
    let t = powerbond::sim::read_csv(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    t.columns[0].clone()
}

#[test]
fn an_interrupted_simulation_writes_its_rows_and_exits_130_or_143() {
    let dir = temp_dir("int-sim");
    let model = long_hose_model(&dir);
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.join(format!("{sig}.csv"));
        let o = interrupt_after(
            &[
                "simulate",
                p(&model),
                "--t-end",
                "30",
                "-o",
                p(&out),
                "--quiet",
            ],
            sig,
            Duration::from_secs(3),
        );
        assert_code(&o, code, &format!("simulate interrupted by SIG{sig}"));
        let err = stderr(&o);
        assert!(
            err.contains("interrupted at t = ")
                && err.contains(&format!("by SIG{sig}; the output up to t = ")),
            "{err}"
        );
        let t = complete_rows(&out);
        assert!(t.len() >= 2, "only {} rows", t.len());
        assert!(*t.last().unwrap() < 30.0);
        // the output instants are the 1 ms grid from 0 without a gap
        for (k, tk) in t.iter().enumerate() {
            assert!((tk - k as f64 * 1e-3).abs() < 1e-9, "row {k}: t = {tk}");
        }
        assert_eq!(
            listing(&dir).iter().filter(|n| n.ends_with(".tmp")).count(),
            0
        );
    }
}

/// An RC discharge experiment (q(t) = exp(-t / (R C)), C = 1 F) on a fixed-step RK4 of
/// 2e-6 s: about 0.2 s of work per run.
fn rc_experiment(dir: &Path, name: &str, model: &str, t_end: f64) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "[experiment]\nname = \"{name}\"\nmodel = \"{model}\"\n[simulation]\nt_end = {t_end}\nsolver = \"rk4:2e-6\"\n[[acceptance]]\nmetric = \"final\"\nsignal = \"q\"\nmax = 1.0\n"
        ),
    )
    .unwrap();
    path
}

#[test]
fn an_interrupted_sweep_writes_every_run_marking_the_unfinished_ones() {
    let dir = temp_dir("int-sweep");
    std::fs::copy(
        example("examples/verification/rc_discharge.toml"),
        dir.join("rc.toml"),
    )
    .unwrap();
    let exp = rc_experiment(&dir, "sweep_rc", "rc.toml", 1.0);
    let out = dir.join("out");
    let o = interrupt_after(
        &[
            "sweep",
            p(&exp),
            "--vary",
            "R=1:2:60",
            "--out",
            p(&out),
            "--no-plots",
            "--quiet",
            "--jobs",
            "2",
        ],
        "INT",
        Duration::from_secs(2),
    );
    assert_code(&o, 130, "sweep interrupted");
    assert!(
        stderr(&o).contains("sweep interrupted by SIGINT"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(powerbond::sweep::table::split_csv)
        .collect();
    assert_eq!(rows.len(), 60, "every run has its row");
    let (mut ok, mut stopped) = (0, 0);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k.to_string());
        let rr: f64 = r[1].parse().unwrap();
        match r[2].as_str() {
            "ok" => {
                ok += 1;
                let q: f64 = r[3].parse().unwrap();
                assert!((q - (-1.0 / rr).exp()).abs() < 1e-9, "run {k}: q(1) = {q}");
            }
            "interrupted" => {
                stopped += 1;
                assert_eq!(r[3], "", "an interrupted run has no figure");
                assert!(r[6].starts_with("interrupted"), "{:?}", r);
            }
            s => panic!("run {k}: status {s}"),
        }
    }
    assert!(ok > 0 && stopped > 0, "{ok} ok, {stopped} interrupted");
}

#[test]
fn an_interrupted_batch_writes_the_summary_of_the_finished_scenarios() {
    let dir = temp_dir("int-run");
    let batch = dir.join("batch");
    std::fs::create_dir_all(&batch).unwrap();
    std::fs::copy(
        example("examples/verification/rc_discharge.toml"),
        dir.join("rc.toml"),
    )
    .unwrap();
    long_hose_model(&dir);
    rc_experiment(&batch, "a", "../rc.toml", 1.0);
    std::fs::write(
        batch.join("b.toml"),
        "[experiment]\nname = \"b\"\nmodel = \"../hose1000.toml\"\n[simulation]\nt_end = 30\n",
    )
    .unwrap();
    rc_experiment(&batch, "c", "../rc.toml", 1.0);
    let out = dir.join("out");
    let o = interrupt_after(
        &["run", p(&batch), "--out", p(&out), "--no-plots", "--quiet"],
        "TERM",
        Duration::from_secs(4),
    );
    assert_code(&o, 143, "run interrupted");
    assert!(
        stderr(&o).contains("interrupted by SIGTERM during scenario b"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        listing(&out),
        ["a.csv", "b.csv", "summary.csv", "warnings.csv"]
    );
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert_eq!(lines.len(), 2, "{summary}");
    assert!(lines[1].starts_with("a,final(q),"), "{summary}");
    let t = complete_rows(&out.join("b.csv"));
    assert!(*t.last().unwrap() < 30.0);
}

// ---------------------------------------------------------------------------------------
// Item 5 (memory): sizes are checked before anything is allocated.

#[test]
fn a_result_too_large_for_memory_and_a_huge_sample_are_refused_at_once() {
    let dir = temp_dir("memory");
    let model = example("examples/verification/rc_discharge.toml");
    let out = dir.join("r.csv");
    // 2e7 instants of 1 state and 3 outputs: 2.4 GB, kept in memory for the plot (into a
    // file alone the rows are streamed, tests/streaming_cli.rs)
    let o = run_within(
        &[
            "simulate",
            p(&model),
            "--dt-out",
            "1e-7",
            "--t-end",
            "2",
            "-o",
            p(&out),
            "--plot",
            p(&dir.join("r.png")),
        ],
        10,
    );
    assert_code(&o, 2, "simulate with a too fine dt_out");
    assert!(
        stderr(&o).contains("the result would take about 2.4 GB in memory (20000002 output instants of 1 states and 3 outputs, 120 bytes each), above the limit of 2 GB"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    std::fs::copy(&model, dir.join("rc.toml")).unwrap();
    let exp = rc_experiment(&dir, "mc", "rc.toml", 1.0);
    let o = run_within(
        &[
            "sweep",
            p(&exp),
            "--vary",
            "R~normal(1,0.1)",
            "--samples",
            "200000000",
            "--out",
            p(&dir.join("o")),
        ],
        10,
    );
    assert_code(&o, 2, "sweep with 2e8 samples");
    assert!(
        stderr(&o).contains("the sweep has more than 100 million runs (200000000 samples)"),
        "{}",
        stderr(&o)
    );
}

// ---------------------------------------------------------------------------------------
// Item 3: one process per output folder (per table for sweeps); no stale run files.

/// Wait until `path` exists (the first process has taken its lock), at most 20 s.
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_second_process_into_the_same_output_is_refused() {
    let dir = temp_dir("lock");
    std::fs::copy(
        example("examples/verification/rc_discharge.toml"),
        dir.join("rc.toml"),
    )
    .unwrap();
    let exp = rc_experiment(&dir, "lock_rc", "rc.toml", 1.0);
    let out = dir.join("out");
    let sweep = |n: &str| -> Vec<String> {
        [
            "sweep",
            p(&exp),
            "--vary",
            &format!("R=1:2:{n}"),
            "--out",
            p(&out),
            "--no-plots",
            "--quiet",
            "--jobs",
            "1",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let first_args = sweep("100");
    let mut first = Command::new(bin())
        .args(&first_args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&out.join(".sweep.csv.lock"));
    std::thread::sleep(Duration::from_millis(300));
    let second_args = sweep("3");
    let args: Vec<&str> = second_args.iter().map(String::as_str).collect();
    let o = run_within(&args, 20);
    let _ = first.kill();
    let _ = first.wait();
    assert_code(&o, 1, "a second sweep into the same folder");
    assert!(
        stderr(&o).contains(&format!(
            "the output folder {} is in use by another powerbond process (process {})",
            p(&out),
            first.id()
        )),
        "{}",
        stderr(&o)
    );
    // the same for `run`
    let batch_out = dir.join("batch-out");
    let slow = dir.join("slow.toml");
    long_hose_model(&dir);
    std::fs::write(
        &slow,
        "[experiment]\nname = \"slow\"\nmodel = \"hose1000.toml\"\n[simulation]\nt_end = 30\n",
    )
    .unwrap();
    let mut first = Command::new(bin())
        .args([
            "run",
            p(&slow),
            "--out",
            p(&batch_out),
            "--quiet",
            "--no-plots",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&batch_out);
    std::thread::sleep(Duration::from_millis(1500)); // reading and compiling: 0.7 s
    let o = run_within(
        &[
            "run",
            p(&exp),
            "--out",
            p(&batch_out),
            "--quiet",
            "--no-plots",
        ],
        20,
    );
    let _ = first.kill();
    let _ = first.wait();
    assert_code(&o, 1, "a second run into the same folder");
    assert!(
        stderr(&o).contains("is in use by another powerbond process"),
        "{}",
        stderr(&o)
    );
    // a killed holder does not block the next run (the lock is the OS's)
    let o = run_within(
        &[
            "run",
            p(&exp),
            "--out",
            p(&batch_out),
            "--quiet",
            "--no-plots",
        ],
        60,
    );
    assert_code(&o, 0, "a run after the holder was killed");
}

#[test]
fn a_smaller_sweep_into_an_old_folder_leaves_only_its_own_run_files() {
    let dir = temp_dir("stale");
    std::fs::copy(
        example("examples/verification/rc_discharge.toml"),
        dir.join("rc.toml"),
    )
    .unwrap();
    std::fs::write(
        dir.join("fast.toml"),
        "[experiment]\nname = \"fast\"\nmodel = \"rc.toml\"\n[simulation]\nt_end = 1.0\n[[acceptance]]\nmetric = \"final\"\nsignal = \"q\"\nmax = 1.0\n",
    )
    .unwrap();
    let exp = dir.join("fast.toml");
    let out = dir.join("out");
    let sweep = |vary: &str, traj: bool| {
        let mut args = vec![
            "sweep",
            p(&exp),
            "--vary",
            vary,
            "--out",
            p(&out),
            "--no-plots",
            "--quiet",
        ];
        if traj {
            args.push("--trajectories");
        }
        let o = run_within(&args, 120);
        assert_code(&o, 0, vary);
    };
    sweep("R=1:2:12", true);
    assert_eq!(listing(&out.join("runs")).len(), 12);
    std::fs::write(out.join("runs").join("notes.txt"), "mine").unwrap();
    sweep("R=1:2:3", true);
    assert_eq!(
        listing(&out.join("runs")),
        ["notes.txt", "run-0.csv", "run-1.csv", "run-2.csv"]
    );
    sweep("R=1:2:2", false);
    assert_eq!(listing(&out.join("runs")), ["notes.txt"]);
}

// ---------------------------------------------------------------------------------------
// Item 7: untrusted text is escaped for the terminal and for each format.

const EVIL_MODEL: &str = "[model]\nname = \"evil\\u001b[31mRED\\nline */ <&> -- \\\\ \\\"q\\\"\"\n[elements]\nC = { type = \"C\", C = 1 }\nJ = { type = \"0\" }\nR = { type = \"R\", R = 1 }\n[bonds]\nb1 = \"J -> C\"\nb2 = \"J -> R\"\n";

#[test]
fn control_characters_in_names_never_reach_the_terminal_or_break_a_format() {
    let dir = temp_dir("escape");
    let model = dir.join("evil.toml");
    std::fs::write(&model, EVIL_MODEL).unwrap();
    let o = run_within(&["check", p(&model)], 20);
    assert_code(&o, 0, "check");
    let out = stdout(&o);
    assert!(!out.contains('\u{1b}'), "{out:?}");
    assert!(
        out.starts_with("model evil\\x1b[31mRED\\nline */ <&> -- \\ \"q\": OK\n"),
        "{out:?}"
    );
    // an error message echoing a name
    let o = run_within(&["simulate", p(&model), "--set", "a\u{1b}[2J=1"], 20);
    assert_code(&o, 2, "--set of an unknown name");
    assert!(!stderr(&o).contains('\u{1b}'), "{:?}", stderr(&o));
    assert!(stderr(&o).contains("a\\x1b[2J"), "{}", stderr(&o));
    // DOT: the name stays inside its comment and its string
    let o = run_within(&["diagram", p(&model), "--format", "dot"], 20);
    assert_code(&o, 0, "diagram --format dot");
    let dot = stdout(&o);
    assert!(!dot.chars().any(|c| c.is_control() && c != '\n'), "{dot:?}");
    for l in dot.lines().take_while(|l| !l.starts_with("digraph")) {
        assert!(
            l.starts_with("// "),
            "a line broke out of the comment: {l:?}"
        );
    }
    let head = dot.lines().find(|l| l.starts_with("digraph")).unwrap();
    assert_eq!(
        head,
        "digraph \"evil\\x1b[31mRED\\nline */ <&> -- \\\\ \\\"q\\\"\" {"
    );
    // SVG: well-formed XML with the name as text
    let svg = dir.join("evil.svg");
    let o = run_within(&["diagram", p(&model), "-o", p(&svg)], 60);
    assert_code(&o, 0, "diagram to SVG");
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the SVG is well-formed XML");
    assert!(
        doc.descendants().any(|n| n
            .text()
            .is_some_and(|t| t.contains("evil\\x1b[31mRED\\nline */ <&> -- \\ \"q\""))),
        "the escaped name is not a text of the SVG"
    );
}

// ---------------------------------------------------------------------------------------
// Item 9: small ones.

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = temp_dir("same");
    let model = dir.join("m.toml");
    std::fs::copy(example("examples/verification/rc_discharge.toml"), &model).unwrap();
    let before = std::fs::read(&model).unwrap();
    for args in [
        vec!["simulate", p(&model), "-o", p(&model)],
        vec!["diagram", p(&model), "-o", p(&model)],
    ] {
        let o = run_within(&args, 20);
        assert_code(&o, 2, &format!("{args:?}"));
        assert!(
            stderr(&o).contains("the output is an input of this command"),
            "{}",
            stderr(&o)
        );
    }
    // through another spelling of the same path
    let other = format!(
        "{}/../{}/m.toml",
        p(&dir),
        dir.file_name().unwrap().to_str().unwrap()
    );
    let o = run_within(&["simulate", p(&model), "-o", &other], 20);
    assert_code(&o, 2, "simulate -o the model by another path");
    assert_eq!(
        std::fs::read(&model).unwrap(),
        before,
        "the model was overwritten"
    );
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_failed_stdout_says_so() {
    let model = example("examples/verification/rc_discharge.toml");
    let mut child = Command::new(bin())
        .args(["simulate", p(&model), "--dt-out", "1e-5", "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    std::io::Read::read_exact(child.stdout.as_mut().unwrap(), &mut first).unwrap();
    drop(child.stdout.take()); // `| head -c 16`
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "a closed pipe is not an error to report");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(bin())
        .args(["simulate", p(&model)])
        .stdout(full)
        .output()
        .unwrap();
    assert_code(&o, 1, "simulate > /dev/full");
    assert!(
        stderr(&o).contains("error: writing to standard output: No space left on device"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn merge_refuses_bad_cells_nul_bytes_and_an_output_among_its_inputs() {
    let dir = temp_dir("merge");
    std::fs::copy(
        example("examples/verification/rc_discharge.toml"),
        dir.join("rc.toml"),
    )
    .unwrap();
    std::fs::write(
        dir.join("fast.toml"),
        "[experiment]\nname = \"fast\"\nmodel = \"rc.toml\"\n[simulation]\nt_end = 1.0\n[[acceptance]]\nmetric = \"final\"\nsignal = \"q\"\nmax = 1.0\n",
    )
    .unwrap();
    let exp = dir.join("fast.toml");
    for i in 1..=2 {
        let o = run_within(
            &[
                "sweep",
                p(&exp),
                "--vary",
                "R=1:2:4",
                "--shard",
                &format!("{i}/2"),
                "--out",
                p(&dir),
                "--no-plots",
                "--quiet",
            ],
            120,
        );
        assert_code(&o, 0, "a shard");
    }
    let s1 = dir.join("sweep-shard-1-of-2.csv");
    let s2 = dir.join("sweep-shard-2-of-2.csv");
    let o = run_within(&["merge", p(&s1), p(&s2), "--out", p(&s2)], 20);
    assert_code(&o, 2, "merge --out one of its inputs");
    assert!(
        stderr(&o).contains("the output is an input of this command"),
        "{}",
        stderr(&o)
    );
    let good = std::fs::read_to_string(&s1).unwrap();
    let data_line = good.lines().position(|l| l.starts_with("0,")).unwrap() + 1;
    for (bad, what, col) in [
        (
            good.replace("\n0,1,ok,", "\n0,abc,ok,"),
            "column 'R': 'abc' is not a number",
            3,
        ),
        (
            good.replace("\n0,1,ok,", "\n0,1,fine,"),
            "column 'status': 'fine' is not a status",
            5,
        ),
        (
            good.replace("\n0,1,ok,", "\n0,1,ok\u{0},"),
            "a control character (\\x00)",
            7,
        ),
    ] {
        let f = dir.join("bad.csv");
        std::fs::write(&f, bad).unwrap();
        let o = run_within(
            &["merge", p(&f), p(&s2), "--out", p(&dir.join("m.csv"))],
            20,
        );
        assert_code(&o, 2, what);
        let place = format!("{}:{data_line}:{col}: ", p(&f));
        assert!(
            stderr(&o).contains(&format!("{place}{what}"))
                || stderr(&o).contains(&place) && stderr(&o).contains(what),
            "expected '{place}{what}' in {}",
            stderr(&o)
        );
    }
    let o = run_within(
        &["merge", p(&s1), p(&s2), "--out", p(&dir.join("m.csv"))],
        20,
    );
    assert_code(&o, 0, "the good shards merge");
}

// ---------------------------------------------------------------------------------------
// Item 6 (diagram): a graph too large for the SVG layout is refused at once.

#[test]
fn a_diagram_too_large_for_the_svg_layout_is_refused_at_once() {
    let dir = temp_dir("bigdiagram");
    let model = long_hose_model(&dir); // 1,000 segments: over 5,000 nodes
    let start = Instant::now();
    let o = run_within(&["diagram", p(&model), "-o", p(&dir.join("h.svg"))], 30);
    assert_code(&o, 2, "diagram of 5,000 nodes to SVG");
    assert!(start.elapsed() < Duration::from_secs(30));
    assert!(
        stderr(&o).contains("nodes; the SVG layout is limited to 2000"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("h.svg").exists());
    // DOT has no limit
    let o = run_within(&["diagram", p(&model), "--format", "dot"], 30);
    assert_code(&o, 0, "diagram of 5,000 nodes to DOT");
    assert!(stdout(&o).matches(" -> ").count() > 5000);
}
