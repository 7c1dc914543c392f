//! Sweeps on a cluster scheduler: `sweep --shard auto` from a Slurm or Kubernetes
//! environment, the job files of `sweep --emit slurm|k8s DIR`, and a real single-node
//! Slurm cluster (tests/slurm/setup.sh; skipped with its reason where it cannot start)
//! that runs the emitted job array and merge. Each checks that the merged table is byte
//! for byte the table of the same sweep run unsharded.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{assert_code, bin, root, stderr, stdout, temp_dir};

const MSD: &str = r#"
[model]
name = "msd"
[parameters]
m = "1 kg"
k = "100 N/m"
b = "5 N*s/m"
[elements]
F = { type = "Se", effort = "1 N" }
J = { type = "1" }
M = { type = "I", I = "m", domain = "translation" }
K = { type = "C", C = "1/k" }
D = { type = "R", R = "b" }
[bonds]
b0 = "F -> J"
b1 = "J -> M"
b2 = "J -> K"
b3 = "J -> D"
[outputs]
x = "K.q"
[simulation]
t_end = 2.0
dt_out = 0.01
"#;

const EXP: &str = r#"
[experiment]
name = "msd"
model = "msd.toml"
[[acceptance]]
metric = "max"
signal = "x"
max = 1
"#;

/// A folder with the model and the experiment.
fn project(name: &str) -> std::path::PathBuf {
    let d = temp_dir(name);
    std::fs::write(d.join("msd.toml"), MSD).expect("writing the model");
    std::fs::write(d.join("exp.toml"), EXP).expect("writing the experiment");
    d
}

/// Run powerbond in `dir` with `env`.
fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(bin());
    c.current_dir(dir).args(args);
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
        "POWERBOND_SHARD_COUNT",
    ] {
        c.env_remove(v);
    }
    c.envs(env.iter().copied());
    c.output().expect("running powerbond")
}

const VARY: [&str; 4] = ["--vary", "b=1:9:5", "--vary", "m~uniform(0.5,2)"];

/// The unsharded table of the sweep in `dir`.
fn unsharded(dir: &Path) -> String {
    let mut args = vec!["sweep", "exp.toml"];
    args.extend(VARY);
    args.extend(["--samples", "2", "--out", "full", "--quiet", "--no-plots"]);
    let o = run_in(dir, &args, &[]);
    assert_code(&o, 0, "the unsharded sweep");
    std::fs::read_to_string(dir.join("full/sweep.csv")).expect("the unsharded table")
}

fn emit(dir: &Path, kind: &str, shards: &str) -> Output {
    let mut args = vec!["sweep", "exp.toml"];
    args.extend(VARY);
    args.extend([
        "--samples",
        "2",
        "--out",
        "out",
        "--emit",
        kind,
        "jobs",
        "--shards",
        shards,
    ]);
    run_in(dir, &args, &[])
}

/// `--shard auto` takes the shard from a Slurm array task or a Kubernetes pod; without
/// either, or with inconsistent variables, it is a bad-input error naming them.
#[test]
fn shard_auto_from_the_environment() {
    let dir = project("shard-auto");
    let base = [
        "sweep",
        "exp.toml",
        "--vary",
        "b=1:9:5",
        "--out",
        "o",
        "--quiet",
        "--no-plots",
    ];
    let with = |extra: &[&str], env: &[(&str, &str)]| {
        let mut a = base.to_vec();
        a.extend(extra);
        run_in(&dir, &a, env)
    };
    let o = with(&["--shard", "2/3"], &[]);
    assert_code(&o, 0, "--shard 2/3");
    let explicit = std::fs::read_to_string(dir.join("o/sweep-shard-2-of-3.csv")).expect("table");
    std::fs::remove_file(dir.join("o/sweep-shard-2-of-3.csv")).expect("removing");
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "5"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_MAX", "6"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    let o = with(&["--shard", "auto"], &slurm);
    assert_code(&o, 0, "--shard auto in a Slurm task");
    let auto = std::fs::read_to_string(dir.join("o/sweep-shard-2-of-3.csv")).expect("table");
    assert_eq!(auto, explicit);
    std::fs::remove_file(dir.join("o/sweep-shard-2-of-3.csv")).expect("removing");
    let k8s = [
        ("JOB_COMPLETION_INDEX", "1"),
        ("POWERBOND_SHARD_COUNT", "3"),
    ];
    let o = with(&["--shard", "auto"], &k8s);
    assert_code(&o, 0, "--shard auto in a Kubernetes pod");
    let auto = std::fs::read_to_string(dir.join("o/sweep-shard-2-of-3.csv")).expect("table");
    assert_eq!(auto, explicit);

    let o = with(&["--shard", "auto"], &[]);
    assert_code(&o, 2, "--shard auto without a scheduler");
    assert!(stderr(&o).contains("SLURM_ARRAY_TASK_ID"), "{}", stderr(&o));
    let o = with(&["--shard", "auto"], &[("JOB_COMPLETION_INDEX", "1")]);
    assert_code(&o, 2, "--shard auto without a count");
    assert!(
        stderr(&o).contains("POWERBOND_SHARD_COUNT"),
        "{}",
        stderr(&o)
    );
    let o = with(
        &["--shard", "auto"],
        &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ],
    );
    assert_code(&o, 2, "--shard auto in an array with a step");
    assert!(
        stderr(&o).contains("SLURM_ARRAY_TASK_COUNT=5"),
        "{}",
        stderr(&o)
    );
}

/// The emitted Slurm scripts, run by hand as Slurm would (each array task with its
/// SLURM_ARRAY_* variables, then the merge), give the unsharded table.
#[test]
fn emitted_slurm_scripts_give_the_unsharded_table() {
    let dir = project("emit-slurm");
    let full = unsharded(&dir);
    let o = emit(&dir, "slurm", "3");
    assert_code(&o, 0, "--emit slurm");
    let sweep = std::fs::read_to_string(dir.join("jobs/sweep.sbatch")).expect("sweep.sbatch");
    assert!(sweep.contains("#SBATCH --array=1-3"), "{sweep}");
    assert!(sweep.contains("--shard auto"), "{sweep}");
    let merge = std::fs::read_to_string(dir.join("jobs/merge.sbatch")).expect("merge.sbatch");
    let submit = std::fs::read_to_string(dir.join("jobs/submit.sh")).expect("submit.sh");
    assert!(submit.contains("--dependency=afterok:"), "{submit}");
    assert!(merge.contains("sweep-shard-3-of-3.csv"), "{merge}");
    for i in ["1", "2", "3"] {
        let o = Command::new("bash")
            .arg(dir.join("jobs/sweep.sbatch"))
            .current_dir("/")
            .env("SLURM_ARRAY_TASK_ID", i)
            .env("SLURM_ARRAY_TASK_MIN", "1")
            .env("SLURM_ARRAY_TASK_MAX", "3")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .output()
            .expect("bash");
        assert_code(&o, 0, &format!("array task {i}"));
    }
    let o = Command::new("bash")
        .arg(dir.join("jobs/merge.sbatch"))
        .current_dir("/")
        .output()
        .expect("bash");
    assert_code(&o, 0, "the merge job");
    let merged = std::fs::read_to_string(dir.join("out/sweep.csv")).expect("the merged table");
    assert_eq!(merged, full);
}

/// The Kubernetes files: an Indexed Job of N completions with the count in
/// POWERBOND_SHARD_COUNT, a merge Job, a submit script that waits in between.
#[test]
fn emitted_k8s_manifests() {
    let dir = project("emit-k8s");
    let o = emit(&dir, "k8s", "4");
    assert_code(&o, 0, "--emit k8s");
    let job = std::fs::read_to_string(dir.join("jobs/sweep-job.yaml")).expect("sweep-job.yaml");
    for s in [
        "completionMode: Indexed",
        "completions: 4",
        "name: POWERBOND_SHARD_COUNT\n              value: \"4\"",
        "--shard auto",
        "'m~uniform(0.5,2)'",
        "|| [ $? -eq 3 ]",
    ] {
        assert!(job.contains(s), "{s} not in\n{job}");
    }
    let merge = std::fs::read_to_string(dir.join("jobs/merge-job.yaml")).expect("merge-job.yaml");
    assert!(
        merge.contains("- \"out/sweep-shard-4-of-4.csv\""),
        "{merge}"
    );
    let submit = std::fs::read_to_string(dir.join("jobs/submit-k8s.sh")).expect("submit");
    assert!(
        submit.contains("kubectl wait --for=condition=complete"),
        "{submit}"
    );
    let o = emit(&dir, "pbs", "4");
    assert_code(&o, 2, "--emit pbs");
    assert!(stderr(&o).contains("slurm or k8s"), "{}", stderr(&o));
    let o = emit(&dir, "slurm", "11");
    assert_code(&o, 2, "more shards than runs");
    assert!(stderr(&o).contains("only 10 runs"), "{}", stderr(&o));
}

/// A real single-node Slurm cluster (Debian's slurm-wlm and munge, started by
/// tests/slurm/setup.sh): `submit.sh` submits the emitted array and its dependent merge;
/// the merged table is the unsharded one. Skipped, saying why, where Slurm cannot start.
#[test]
fn a_sweep_on_a_real_slurm_cluster() {
    let setup = root().join("crates/powerbond-cli/tests/slurm/setup.sh");
    let state = std::env::temp_dir().join("powerbond-slurm-test");
    let o = Command::new("bash")
        .arg(&setup)
        .arg(&state)
        .output()
        .expect("bash");
    let out = stdout(&o);
    if !o.status.success() {
        println!(
            "skipping the Slurm test: {}",
            out.lines().last().unwrap_or("setup.sh failed")
        );
        return;
    }
    // stops the daemons setup.sh started, however the test ends
    struct Stop<'a>(&'a Path, &'a Path);
    impl Drop for Stop<'_> {
        fn drop(&mut self) {
            let _ = Command::new("bash")
                .arg(self.0)
                .arg(self.1)
                .arg("stop")
                .output();
        }
    }
    let _stop = Stop(&setup, &state);
    let conf = out
        .lines()
        .last()
        .and_then(|l| l.strip_prefix("SLURM_CONF="))
        .expect("setup.sh names the configuration")
        .to_string();
    let dir = project("real-slurm");
    let full = unsharded(&dir);
    let o = emit(&dir, "slurm", "3");
    assert_code(&o, 0, "--emit slurm");
    let o = Command::new("sh")
        .arg("jobs/submit.sh")
        .current_dir(&dir)
        .env("SLURM_CONF", &conf)
        .output()
        .expect("sh");
    assert_code(&o, 0, "submit.sh");
    let merged = dir.join("out/sweep.csv");
    let t0 = std::time::Instant::now();
    while !merged.exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(250));
    }
    let logs: String = std::fs::read_dir(dir.join("jobs"))
        .map(|d| {
            d.flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with("slurm-"))
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect()
        })
        .unwrap_or_default();
    // the merge writes the table atomically: once it exists it is whole
    let merged = std::fs::read_to_string(&merged)
        .unwrap_or_else(|e| panic!("no merged table after 120 s ({e}); the jobs' logs:\n{logs}"));
    assert_eq!(merged, full, "the jobs' logs:\n{logs}");
}
