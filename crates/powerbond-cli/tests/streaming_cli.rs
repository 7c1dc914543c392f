//! `simulate -o FILE` streams its rows to the file as the solver produces them (#20
//! item 5): a run of millions of rows passes under an address-space limit (RLIMIT_AS, set
//! on the child process with `prlimit --as`) that the kept result exceeds, and its file
//! equals the kept run's output byte for byte. Writes that fail (a full device) are an
//! error naming the file, and an output path that is a device is written, not replaced.

mod common;
use common::*;
use std::process::{Command, Output, Stdio};

/// Run the binary with `args` under an address-space limit of `mb` MiB, standard output
/// into `stdout` (a file: millions of rows must not go through a pipe into this test).
fn run_as_limited(mb: u64, args: &[&str], stdout: &std::path::Path) -> Output {
    let out = std::fs::File::create(stdout).unwrap();
    let bytes = (mb << 20).to_string();
    let mut cmd = if Command::new("prlimit").arg("--version").output().is_ok() {
        let mut c = Command::new("prlimit");
        c.arg(format!("--as={bytes}")).arg(bin());
        c
    } else {
        // the same limit through the shell (KiB)
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(format!("ulimit -v {}; exec \"$0\" \"$@\"", mb << 10))
            .arg(bin());
        c
    };
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(Stdio::piped())
        .output()
        .expect("running the binary under a memory limit")
}

#[test]
fn three_million_rows_stream_under_a_memory_limit_the_kept_result_exceeds() {
    let dir = temp_dir("stream");
    let model = root().join("examples/verification/rc_discharge.toml");
    let model = p(&model);
    let streamed = dir.join("streamed.csv");
    let kept = dir.join("kept.csv");
    let none = dir.join("stdout.txt");
    // 3,000,001 rows of time and three outputs: about 370 MB kept in memory (states,
    // outputs and their vectors), a few MB streamed
    let run_args = [
        "simulate", model, "--t-end", "30", "--dt-out", "1e-5", "--quiet",
    ];
    let limit_mb = 200;

    let mut args = run_args.to_vec();
    args.extend(["-o", p(&streamed)]);
    let o = run_as_limited(limit_mb, &args, &none);
    assert_code(&o, 0, "streamed run under the limit");

    // the kept result (standard output) does not fit under the same limit ...
    let o = run_as_limited(limit_mb, &run_args, &kept);
    assert!(
        !o.status.success(),
        "the kept run fits under {limit_mb} MiB: the limit does not test streaming"
    );
    // ... and without the limit it writes the same bytes as the streamed file
    let o = run_as_limited(1 << 20, &run_args, &kept);
    assert_code(&o, 0, "kept run without a limit");
    let (a, b) = (
        std::fs::read(&streamed).unwrap(),
        std::fs::read(&kept).unwrap(),
    );
    assert_eq!(a.len(), b.len(), "streamed and kept files differ in length");
    assert!(a == b, "streamed and kept files differ");
    // every row is there, and is the closed form q0 exp(-t / (R C)), R = C = q0 = 1
    let text = String::from_utf8(a).unwrap();
    let mut n = 0;
    for line in text.lines().skip(1) {
        let mut f = line.split(',').map(|v| v.parse::<f64>().unwrap());
        let (t, q) = (f.next().unwrap(), f.next().unwrap());
        assert!((q - (-t).exp()).abs() < 1e-7, "q({t}) = {q}");
        n += 1;
    }
    assert_eq!(n, 3_000_001);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_streamed_write_that_fails_names_the_file_and_leaves_none() {
    let dir = temp_dir("stream-fail");
    let model = root().join("examples/verification/rc_discharge.toml");
    // a full device: the error names it, exit 1, and /dev/full stays a device
    if std::fs::metadata("/dev/full").is_ok_and(|m| {
        use std::os::unix::fs::FileTypeExt;
        m.file_type().is_char_device()
    }) {
        let o = run(&[
            "simulate",
            p(&model),
            "--dt-out",
            "1e-4",
            "--quiet",
            "-o",
            "/dev/full",
        ]);
        assert_code(&o, 1, "simulate -o /dev/full");
        assert!(stderr(&o).contains("writing /dev/full: "), "{}", stderr(&o));
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata("/dev/full")
            .unwrap()
            .file_type()
            .is_char_device());
    }
    // a file-size limit below the result (SIGXFSZ ignored: the write fails with EFBIG)
    let out = dir.join("r.csv");
    let o = Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 200; exec \"$0\" \"$@\"")
        .arg(bin())
        .args([
            "simulate",
            p(&model),
            "--dt-out",
            "1e-5",
            "--quiet",
            "-o",
            p(&out),
        ])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_code(&o, 1, "simulate into a file-size limit");
    assert!(
        stderr(&o).contains(&format!("writing {}", out.display())),
        "{}",
        stderr(&o)
    );
    // the cause is printed once
    let cause = "File too large";
    assert!(stderr(&o).matches(cause).count() <= 1, "{}", stderr(&o));
    // neither the file nor a temporary file is left
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_device_output_is_written_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let model = root().join("examples/verification/rc_discharge.toml");
    let o = run(&["simulate", p(&model), "--quiet", "-o", "/dev/null"]);
    assert_code(&o, 0, "simulate -o /dev/null");
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
}
