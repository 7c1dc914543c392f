//! Sweeps on a cluster scheduler: the shard of a Slurm job-array task or a Kubernetes
//! Indexed Job pod read from its environment ([`shard_from_env`], `sweep --shard auto`),
//! and the job files that run a sweep's shards and merge them ([`slurm_files`],
//! [`k8s_files`], `sweep --emit slurm|k8s DIR`). docs/sweeps.md shows both.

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
    fn quoting() {
        assert_eq!(shell_quote("a/b.toml"), "a/b.toml");
        assert_eq!(shell_quote("M_L~normal(500,50)"), "'M_L~normal(500,50)'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
    }
}
