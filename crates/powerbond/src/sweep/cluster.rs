//! Sweeps on a cluster scheduler: the shard of a Slurm job-array task or a Kubernetes
//! Indexed Job pod read from its environment ([`shard_from_env`], `sweep --shard auto`),
//! and the job files that run a sweep's shards and merge them (`sweep --emit slurm|k8s
//! DIR`): [`SweepCommand::job_files`] from a structured description of the sweep (what
//! any front-end can fill in), or [`slurm_files`] and [`k8s_files`] from a
//! [`ClusterJob`]. docs/sweeps.md shows both.

/// The environment variable that gives a Kubernetes Indexed Job's shard count (its
/// `completions`): Kubernetes sets `JOB_COMPLETION_INDEX` in each pod but not the count.
pub const K8S_COUNT_VAR: &str = "POWERBOND_SHARD_COUNT";

/// The shard (I, N), 1 <= I <= N, of this process from its scheduler's environment
/// (`var` looks a variable up; `std::env::var(..).ok()` in the CLI):
///
/// * Slurm job array: `SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_MIN` and
///   `SLURM_ARRAY_TASK_COUNT` or `SLURM_ARRAY_TASK_MAX`: I = ID - MIN + 1, N = COUNT
///   (or MAX - MIN + 1). An array with a step or holes (`--array=1-9:2`, `1,4,7`) is
///   refused: its task ids do not number the shards.
/// * Kubernetes Indexed Job: `JOB_COMPLETION_INDEX` (0-based) with the count in
///   [`K8S_COUNT_VAR`]: I = INDEX + 1.
///
/// Missing, non-numeric or inconsistent variables are an error naming them and their
/// values; so is an environment of both kinds.
pub fn shard_from_env(var: &dyn Fn(&str) -> Option<String>) -> Result<(usize, usize), String> {
    let num = |name: &str| -> Result<Option<usize>, String> {
        match var(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<usize>()
                .map(Some)
                .map_err(|_| format!("--shard auto: {name}='{v}' is not a whole number >= 0")),
        }
    };
    let slurm = num("SLURM_ARRAY_TASK_ID")?;
    let k8s = num("JOB_COMPLETION_INDEX")?;
    match (slurm, k8s) {
        (Some(_), Some(_)) => Err(
            "--shard auto: both SLURM_ARRAY_TASK_ID (Slurm) and JOB_COMPLETION_INDEX (Kubernetes) are set: give --shard I/N".into(),
        ),
        (Some(id), None) => {
            let min = num("SLURM_ARRAY_TASK_MIN")?.ok_or_else(|| {
                format!("--shard auto: SLURM_ARRAY_TASK_ID={id} but SLURM_ARRAY_TASK_MIN is not set (Slurm sets both in a job array's task)")
            })?;
            let count = num("SLURM_ARRAY_TASK_COUNT")?;
            let max = num("SLURM_ARRAY_TASK_MAX")?;
            let n = match (count, max) {
                (None, None) => {
                    return Err(format!("--shard auto: SLURM_ARRAY_TASK_ID={id} but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is set"));
                }
                (Some(c), Some(x)) => {
                    if x < min || x - min + 1 != c {
                        return Err(format!("--shard auto: the job array's tasks SLURM_ARRAY_TASK_MIN={min} to SLURM_ARRAY_TASK_MAX={x} are not SLURM_ARRAY_TASK_COUNT={c} consecutive ids (an array with a step or holes does not number shards: use --array=1-{c})"));
                    }
                    c
                }
                (Some(c), None) => c,
                (None, Some(x)) => {
                    if x < min {
                        return Err(format!("--shard auto: SLURM_ARRAY_TASK_MAX={x} is below SLURM_ARRAY_TASK_MIN={min}"));
                    }
                    x - min + 1
                }
            };
            if id < min || id - min >= n || n == 0 {
                return Err(format!("--shard auto: SLURM_ARRAY_TASK_ID={id} is not among the {n} tasks from SLURM_ARRAY_TASK_MIN={min}"));
            }
            Ok((id - min + 1, n))
        }
        (None, Some(idx)) => {
            let n = num(K8S_COUNT_VAR)?.ok_or_else(|| {
                format!("--shard auto: JOB_COMPLETION_INDEX={idx} but {K8S_COUNT_VAR} is not set: set it to the Indexed Job's completions")
            })?;
            if idx >= n {
                return Err(format!("--shard auto: JOB_COMPLETION_INDEX={idx} is not below {K8S_COUNT_VAR}={n}"));
            }
            Ok((idx + 1, n))
        }
        (None, None) => Err(format!(
            "--shard auto: no scheduler found: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job, with {K8S_COUNT_VAR}) is set"
        )),
    }
}

/// The scheduler `sweep --emit` writes job files for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheduler {
    /// A Slurm job array and a dependent merge job ([`slurm_files`]).
    Slurm,
    /// A Kubernetes Indexed Job and a merge Job ([`k8s_files`]).
    Kubernetes,
}

impl Scheduler {
    /// `slurm`, or `k8s` (also `kubernetes`); anything else is an error naming it.
    pub fn parse(kind: &str) -> Result<Scheduler, String> {
        match kind {
            "slurm" => Ok(Scheduler::Slurm),
            "k8s" | "kubernetes" => Ok(Scheduler::Kubernetes),
            k => Err(format!(
                "--emit '{k}': expected slurm or k8s, then a folder"
            )),
        }
    }

    /// The scheduler's name for a report: "Slurm", "Kubernetes".
    pub fn name(self) -> &'static str {
        match self {
            Scheduler::Slurm => "Slurm",
            Scheduler::Kubernetes => "Kubernetes",
        }
    }

    /// The file among the job files that submits them: `submit.sh`, `submit-k8s.sh`.
    pub fn submit_script(self) -> &'static str {
        match self {
            Scheduler::Slurm => "submit.sh",
            Scheduler::Kubernetes => "submit-k8s.sh",
        }
    }
}

/// The number of shards of an emitted sweep of `total` runs: `requested` (at least 1, at
/// most `total`), by default 8 (at most `total`).
pub fn shard_count(requested: Option<usize>, total: usize) -> Result<usize, String> {
    match requested {
        Some(0) => Err("--shards must be at least 1".into()),
        Some(n) if n > total => Err(format!("--shards {n}: the sweep has only {total} runs")),
        Some(n) => Ok(n),
        None => Ok(total.clamp(1, 8)),
    }
}

/// Where the job files of [`SweepCommand::job_files`] run.
#[derive(Clone, Debug)]
pub enum Target {
    /// A Slurm cluster: every task starts in `workdir` (an absolute path on the cluster's
    /// shared file system, where the sweep's relative paths are) and runs `program` (the
    /// powerbond program, an absolute path there); Slurm's logs go to `dir`, the absolute
    /// folder the job files are written to.
    Slurm {
        /// The powerbond program.
        program: String,
        /// The folder of the job files (absolute).
        dir: String,
        /// The folder every task starts in (absolute).
        workdir: String,
    },
    /// A Kubernetes cluster: every pod runs `powerbond` from the container `image` and
    /// mounts the persistent volume claim `claim` at `/work`, where it starts (the sweep's
    /// paths are relative to the volume's root).
    Kubernetes {
        /// The container image (it must hold the powerbond program).
        image: String,
        /// The persistent volume claim.
        claim: String,
    },
}

/// A sweep as the arguments of `powerbond sweep` describe it: what every shard of an
/// emitted cluster job runs again (with `--shard auto`), and the merge after them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepCommand {
    /// The experiment file, as given (relative to where the jobs start).
    pub experiment: String,
    /// The `--vary` specifications (`b=1:9:5`, `m~uniform(0.5,2)`).
    pub vary: Vec<String>,
    /// Monte Carlo samples (`--samples`).
    pub samples: Option<usize>,
    /// Seed of the Monte Carlo draws (`--seed`).
    pub seed: u64,
    /// Parameter overrides `NAME=VALUE` (`--set`), the values with their units.
    pub set: Vec<String>,
    /// Also write each run's trajectory (`--trajectories`).
    pub trajectories: bool,
    /// The convergence check: `Some("")` with the run's own method, `Some(METHOD)` with
    /// another (`--verify[=METHOD]`).
    pub verify: Option<String>,
    /// Threshold of the convergence check (a fraction of an output's range).
    pub verify_threshold: Option<f64>,
    /// The plots the merge draws (`METRIC:PARAM`, `--plot`).
    pub plot: Vec<String>,
    /// The output folder of the shards' tables and of the merged `sweep.csv`.
    pub out: String,
    /// Runs in parallel within a shard (default 1: one CPU per shard).
    pub jobs: Option<usize>,
}

impl SweepCommand {
    /// The arguments of `powerbond sweep` that give this sweep, without `--shard`,
    /// `--jobs` and `--out` (the experiment file first).
    pub fn args(&self) -> Vec<String> {
        let mut args = vec![self.experiment.clone()];
        for v in &self.vary {
            args.extend(["--vary".to_string(), v.clone()]);
        }
        if let Some(n) = self.samples {
            args.extend(["--samples".to_string(), n.to_string()]);
        }
        args.extend(["--seed".to_string(), self.seed.to_string()]);
        for s in &self.set {
            args.extend(["--set".to_string(), s.clone()]);
        }
        if self.trajectories {
            args.push("--trajectories".into());
        }
        match self.verify.as_deref() {
            Some("") => args.push("--verify".into()),
            Some(m) => args.push(format!("--verify={m}")),
            None => {}
        }
        if let Some(t) = self.verify_threshold {
            args.extend(["--verify-threshold".to_string(), t.to_string()]);
        }
        args
    }

    /// The job of `shards` shards of this sweep (its id `id`) run by `program`.
    pub fn cluster_job(&self, id: &str, program: &str, shards: usize) -> ClusterJob {
        ClusterJob {
            program: program.to_string(),
            sweep_args: self.args(),
            out: self.out.clone(),
            shards,
            jobs: self.jobs.unwrap_or(1),
            merge_args: self
                .plot
                .iter()
                .flat_map(|p| ["--plot".to_string(), p.clone()])
                .collect(),
            id: id.to_string(),
        }
    }

    /// The job files (file name, text) that run this sweep (its id `id`) in `shards`
    /// shards on `target` and merge them into `OUT/sweep.csv`: [`slurm_files`] or
    /// [`k8s_files`].
    pub fn job_files(&self, id: &str, shards: usize, target: &Target) -> Vec<(String, String)> {
        match target {
            Target::Slurm {
                program,
                dir,
                workdir,
            } => slurm_files(&self.cluster_job(id, program, shards), dir, workdir),
            Target::Kubernetes { image, claim } => {
                k8s_files(&self.cluster_job(id, "powerbond", shards), image, claim)
            }
        }
    }
}

/// What the job files of a sharded sweep run.
#[derive(Clone, Debug)]
pub struct ClusterJob {
    /// The powerbond program (an absolute path on the cluster's shared file system for
    /// Slurm; a command in the container's PATH for Kubernetes).
    pub program: String,
    /// The arguments of `powerbond sweep` every shard runs, without `--shard` and `--out`
    /// (the experiment file, `--vary`, `--samples`, ...).
    pub sweep_args: Vec<String>,
    /// The output folder every shard writes its table into and the merged table goes to.
    pub out: String,
    /// Number of shards (array tasks, pods).
    pub shards: usize,
    /// Runs in parallel within a shard (`--jobs`, and the CPUs asked for).
    pub jobs: usize,
    /// Extra arguments of `powerbond merge` (`--plot`).
    pub merge_args: Vec<String>,
    /// The sweep id (names the jobs).
    pub id: String,
}

/// A word quoted for a POSIX shell (single quotes).
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+%@".contains(&b))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', r"'\''"))
}

impl ClusterJob {
    fn shard_tables(&self) -> Vec<String> {
        (1..=self.shards)
            .map(|i| format!("{}/sweep-shard-{i}-of-{}.csv", self.out, self.shards))
            .collect()
    }

    fn sweep_command(&self) -> Vec<String> {
        let mut c = vec![self.program.clone(), "sweep".into()];
        c.extend(self.sweep_args.iter().cloned());
        c.extend([
            "--shard".into(),
            "auto".into(),
            "--jobs".into(),
            self.jobs.to_string(),
            "--out".into(),
            self.out.clone(),
            "--no-plots".into(),
            "--quiet".into(),
        ]);
        c
    }

    fn merge_command(&self) -> Vec<String> {
        let mut c = vec![self.program.clone(), "merge".into()];
        c.extend(self.shard_tables());
        c.extend(["--out".into(), format!("{}/sweep.csv", self.out)]);
        c.extend(self.merge_args.iter().cloned());
        c
    }
}

fn shell_line(words: &[String]) -> String {
    words
        .iter()
        .map(|w| shell_quote(w))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The Slurm files of a sharded sweep, (file name, text): `sweep.sbatch`, a job array of
/// `shards` tasks each running `powerbond sweep ... --shard auto` (exit code 3, some runs
/// failed, counts as success: their rows are in the table); `merge.sbatch`, the
/// merge of their tables into `OUT/sweep.csv`; `submit.sh`, which submits the array and
/// the merge with `--dependency=afterok` on it (run it where `sbatch` works). Slurm's
/// logs go to `slurm-*.out` in `dir` (where the files are written, an absolute path);
/// every job starts in `workdir` (absolute), where the job's relative paths are.
pub fn slurm_files(job: &ClusterJob, dir: &str, workdir: &str) -> Vec<(String, String)> {
    let name = format!("powerbond-{}", job.id);
    let sweep = format!(
        "#!/bin/bash\n\
         # powerbond sweep {id}: {n} shards as a Slurm job array (docs/sweeps.md).\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={jobs}\n\
         #SBATCH --output={dir}/slurm-sweep-%A_%a.out\n\
         set -euo pipefail\n\
         cd {qwd}\n\
         # exit code 3: some runs failed; their rows are in the table, the merge goes on\n\
         status=0\n\
         {cmd} || status=$?\n\
         [ $status -eq 0 ] || [ $status -eq 3 ]\n",
        qwd = shell_quote(workdir),
        id = job.id,
        n = job.shards,
        jobs = job.jobs,
        dir = dir,
        cmd = shell_line(&job.sweep_command()),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # powerbond sweep {id}: the merge of the {n} shard tables into {out}/sweep.csv.\n\
         #SBATCH --job-name={name}-merge\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={dir}/slurm-merge-%j.out\n\
         set -euo pipefail\n\
         cd {qwd}\n\
         exec {cmd}\n",
        qwd = shell_quote(workdir),
        id = job.id,
        n = job.shards,
        out = job.out,
        dir = dir,
        cmd = shell_line(&job.merge_command()),
    );
    let submit = format!(
        "#!/bin/sh\n\
         # Submit the sweep's job array and, once every task has succeeded, the merge.\n\
         set -eu\n\
         array=$(sbatch --parsable {dir}/sweep.sbatch)\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:$array {dir}/merge.sbatch)\n\
         merge=${{merge%%;*}}\n\
         echo \"submitted the sweep array $array ({n} tasks) and the merge $merge: the table will be {out}/sweep.csv\"\n",
        dir = shell_quote(dir),
        n = job.shards,
        out = job.out,
    );
    vec![
        ("sweep.sbatch".into(), sweep),
        ("merge.sbatch".into(), merge),
        ("submit.sh".into(), submit),
    ]
}

fn yaml_list(words: &[String], indent: &str) -> String {
    words
        .iter()
        .map(|w| format!("{indent}- {}\n", yaml_str(w)))
        .collect()
}

/// A YAML double-quoted string.
fn yaml_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// The Kubernetes files of a sharded sweep, (file name, text): `sweep-job.yaml`, an
/// Indexed Job of `shards` completions each running `powerbond sweep ... --shard auto`
/// (through `/bin/sh -c`, so that exit code 3, some runs failed, completes the index)
/// (the count in [`K8S_COUNT_VAR`]); `merge-job.yaml`, a Job merging their tables;
/// `submit-k8s.sh`, which applies the first, waits for it to complete and applies the
/// second. Every pod mounts the volume claim `claim` at `/work` and starts there: the
/// experiment, its model and the output folder are paths on it. The image `image` must
/// hold the `powerbond` program.
pub fn k8s_files(job: &ClusterJob, image: &str, claim: &str) -> Vec<(String, String)> {
    let name = format!("powerbond-{}", job.id);
    let pod = |cmd: &[String], extra_env: &str| -> String {
        format!(
            "  template:\n    spec:\n      restartPolicy: Never\n      containers:\n        - name: powerbond\n          image: {image}\n          workingDir: /work\n          command:\n{cmd}          env:\n{extra_env}          resources:\n            requests:\n              cpu: \"{jobs}\"\n          volumeMounts:\n            - name: work\n              mountPath: /work\n      volumes:\n        - name: work\n          persistentVolumeClaim:\n            claimName: {claim}\n",
            image = yaml_str(image),
            cmd = yaml_list(cmd, "            "),
            jobs = job.jobs,
            claim = yaml_str(claim),
        )
    };
    let sweep = format!(
        "# powerbond sweep {id}: {n} shards as a Kubernetes Indexed Job (docs/sweeps.md).\n\
         apiVersion: batch/v1\nkind: Job\nmetadata:\n  name: {name}\nspec:\n  completionMode: Indexed\n  completions: {n}\n  parallelism: {n}\n  backoffLimitPerIndex: 1\n{pod}",
        id = job.id,
        n = job.shards,
        pod = pod(
            &[
                "/bin/sh".to_string(),
                "-c".to_string(),
                // exit code 3: some runs failed; their rows are in the table
                format!("{} || [ $? -eq 3 ]", shell_line(&job.sweep_command())),
            ],
            &format!(
                "            - name: {K8S_COUNT_VAR}\n              value: \"{}\"\n",
                job.shards
            )
        ),
    );
    let merge = format!(
        "# powerbond sweep {id}: the merge of the {n} shard tables into {out}/sweep.csv.\n\
         apiVersion: batch/v1\nkind: Job\nmetadata:\n  name: {name}-merge\nspec:\n  backoffLimit: 0\n{pod}",
        id = job.id,
        n = job.shards,
        out = job.out,
        pod = pod(&job.merge_command(), "            []\n").replace("env:\n            []\n", "env: []\n"),
    );
    let submit = format!(
        "#!/bin/sh\n\
         # Run the sweep's Indexed Job, wait for every index to complete, then merge.\n\
         set -eu\n\
         here=$(dirname \"$0\")\n\
         kubectl apply -f \"$here/sweep-job.yaml\"\n\
         kubectl wait --for=condition=complete --timeout=-1s job/{name}\n\
         kubectl apply -f \"$here/merge-job.yaml\"\n\
         kubectl wait --for=condition=complete --timeout=-1s job/{name}-merge\n\
         echo \"merged: {out}/sweep.csv on the volume {claim}\"\n",
        out = job.out,
    );
    vec![
        ("sweep-job.yaml".into(), sweep),
        ("merge-job.yaml".into(), merge),
        ("submit-k8s.sh".into(), submit),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k: &str| m.get(k).cloned()
    }

    #[test]
    fn slurm_and_k8s_shards() {
        let s = |p: &[(&str, &str)]| shard_from_env(&env(p));
        // --array=1-8, task 3: shard 3 of 8, from COUNT or from MAX
        let a = [("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "1")];
        assert_eq!(
            s(&[a[0], a[1], ("SLURM_ARRAY_TASK_COUNT", "8")]),
            Ok((3, 8))
        );
        assert_eq!(s(&[a[0], a[1], ("SLURM_ARRAY_TASK_MAX", "8")]), Ok((3, 8)));
        // --array=0-7: task 0 is shard 1 of 8
        assert_eq!(
            s(&[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
            ]),
            Ok((1, 8))
        );
        // a step: ids 1,3,5,7 (COUNT 4, MAX 7) do not number shards
        let e = s(&[
            a[0],
            a[1],
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
        ])
        .unwrap_err();
        assert!(e.contains("step or holes"), "{e}");
        let e = s(&[a[0], a[1]]).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_COUNT"), "{e}");
        let e = s(&[a[0]]).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_MIN"), "{e}");
        let e = s(&[("SLURM_ARRAY_TASK_ID", "x")]).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID='x'"), "{e}");
        let e = s(&[
            ("SLURM_ARRAY_TASK_ID", "9"),
            a[1],
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ])
        .unwrap_err();
        assert!(e.contains("not among"), "{e}");
        // Kubernetes
        let k = [("JOB_COMPLETION_INDEX", "0"), (K8S_COUNT_VAR, "4")];
        assert_eq!(s(&k), Ok((1, 4)));
        assert!(s(&k[..1]).unwrap_err().contains(K8S_COUNT_VAR));
        assert!(s(&[("JOB_COMPLETION_INDEX", "4"), (K8S_COUNT_VAR, "4")])
            .unwrap_err()
            .contains("not below"));
        assert!(s(&[k[0], k[1], a[0]]).unwrap_err().contains("both"));
        assert!(s(&[]).unwrap_err().contains("no scheduler"));
    }

    #[test]
    fn the_command_line_of_a_sweep() {
        let cmd = SweepCommand {
            experiment: "exp.toml".into(),
            vary: vec!["b=1:9:5".into(), "m~uniform(0.5,2)".into()],
            samples: Some(2),
            seed: 7,
            set: vec!["k=150 N/m".into()],
            trajectories: true,
            verify: Some("bdf".into()),
            verify_threshold: Some(0.01),
            plot: vec!["max:b".into()],
            out: "out".into(),
            jobs: None,
        };
        let want = [
            "exp.toml",
            "--vary",
            "b=1:9:5",
            "--vary",
            "m~uniform(0.5,2)",
            "--samples",
            "2",
            "--seed",
            "7",
            "--set",
            "k=150 N/m",
            "--trajectories",
            "--verify=bdf",
            "--verify-threshold",
            "0.01",
        ];
        assert_eq!(cmd.args(), want);
        // the defaults: the seed is always given, the convergence check by its flag alone
        let plain = SweepCommand {
            experiment: "e.toml".into(),
            verify: Some(String::new()),
            ..Default::default()
        };
        assert_eq!(plain.args(), ["e.toml", "--seed", "0", "--verify"]);
        let job = cmd.cluster_job("abc", "/bin/powerbond", 3);
        assert_eq!(job.jobs, 1, "one run at a time per shard by default");
        assert_eq!(job.merge_args, ["--plot", "max:b"]);
        assert_eq!(job.sweep_command()[..2], ["/bin/powerbond", "sweep"]);
        assert_eq!(job.sweep_command()[2..17], want);
        assert_eq!(
            job.merge_command()[2..5],
            [
                "out/sweep-shard-1-of-3.csv",
                "out/sweep-shard-2-of-3.csv",
                "out/sweep-shard-3-of-3.csv"
            ]
        );
        // the files of each scheduler; Kubernetes runs powerbond from the image's PATH
        let slurm = Target::Slurm {
            program: "/bin/powerbond".into(),
            dir: "/w/jobs".into(),
            workdir: "/w".into(),
        };
        let files = cmd.job_files("abc", 3, &slurm);
        let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "sweep.sbatch",
                "merge.sbatch",
                Scheduler::Slurm.submit_script()
            ]
        );
        assert!(
            files[0].1.contains("#SBATCH --array=1-3\n"),
            "{}",
            files[0].1
        );
        assert!(
            files[0].1.contains("/bin/powerbond sweep exp.toml"),
            "{}",
            files[0].1
        );
        assert!(files[0].1.contains("'k=150 N/m'"), "{}", files[0].1);
        let k8s = Target::Kubernetes {
            image: "img:1".into(),
            claim: "work".into(),
        };
        let files = cmd.job_files("abc", 3, &k8s);
        let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "sweep-job.yaml",
                "merge-job.yaml",
                Scheduler::Kubernetes.submit_script()
            ]
        );
        assert!(files[0].1.contains("completions: 3\n"), "{}", files[0].1);
        assert!(
            files[0].1.contains("powerbond sweep exp.toml"),
            "{}",
            files[0].1
        );
        assert!(!files[0].1.contains("/bin/powerbond"), "{}", files[0].1);
    }

    #[test]
    fn schedulers_and_shard_counts() {
        assert_eq!(Scheduler::parse("slurm"), Ok(Scheduler::Slurm));
        assert_eq!(Scheduler::parse("k8s"), Ok(Scheduler::Kubernetes));
        assert_eq!(Scheduler::parse("kubernetes"), Ok(Scheduler::Kubernetes));
        assert_eq!(
            Scheduler::parse("pbs"),
            Err("--emit 'pbs': expected slurm or k8s, then a folder".into())
        );
        assert_eq!(shard_count(None, 100), Ok(8));
        assert_eq!(shard_count(None, 3), Ok(3));
        assert_eq!(shard_count(Some(3), 3), Ok(3));
        assert_eq!(
            shard_count(Some(4), 3),
            Err("--shards 4: the sweep has only 3 runs".into())
        );
        assert_eq!(
            shard_count(Some(0), 3),
            Err("--shards must be at least 1".into())
        );
    }

    #[test]
    fn quoting() {
        assert_eq!(shell_quote("a/b.toml"), "a/b.toml");
        assert_eq!(shell_quote("M_L~normal(500,50)"), "'M_L~normal(500,50)'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
    }
}
