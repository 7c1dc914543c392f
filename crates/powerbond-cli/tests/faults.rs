//! Faults outside the model text (issue #20): inputs that are devices or pipes, outputs
//! on a full disk, interruption by signals, concurrent processes, untrusted names.
//! Each test runs the real binary in a child process.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Run the binary with `args`, killed after `secs` (a test that would block forever on a
/// FIFO fails instead of hanging).
fn run_within(args: &[&str], secs: u64) -> Output {
    let mut child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot run the powerbond binary");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("waiting").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let o = child.wait_with_output().expect("output");
            panic!(
                "{args:?} did not finish within {secs} s (blocked?)\nstderr:\n{}",
                stderr(&o)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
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
        .filter(|n| n != ".powerbond.lock")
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
