//! Tests of `powerbond sweep` and `powerbond merge`: the real binary on the shaker's step
//! scenario and on the mass-spring-damper, checked against separate `powerbond run`s,
//! against the textbook overshoot of a second-order system, and for the determinism of
//! shards and Monte Carlo draws.

use std::path::Path;

mod common;
use common::{assert_code, p, root, run, stderr, stdout, temp_dir};

fn example(name: &str) -> String {
    root().join("examples").join(name).display().to_string()
}

/// A sweep table: the column names and the rows, fields split (no quoted commas in the
/// fields these tests read).
struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let columns = lines
            .next()
            .expect("a column line")
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        Table { columns, rows }
    }

    fn col(&self, name: &str) -> Vec<String> {
        let k = self
            .columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns));
        self.rows.iter().map(|r| r[k].clone()).collect()
    }

    fn num(&self, name: &str) -> Vec<f64> {
        self.col(name)
            .iter()
            .map(|s| s.parse().unwrap_or_else(|_| panic!("{name}: '{s}'")))
            .collect()
    }
}

#[test]
fn grid_sweep_of_the_step_scenario_agrees_with_separate_runs() {
    let dir = temp_dir("step-grid");
    let o = run(&[
        "sweep",
        &example("shaker/experiments/step.toml"),
        "--vary",
        "K_p=20:80:3",
        "--jobs",
        "2",
        "--no-plots",
        "--out",
        p(&dir),
    ]);
    // The fig. 11 settling bound fails at some gains: acceptance results are data here.
    assert_code(&o, 0, "sweep");
    let t = Table::read(&dir.join("sweep.csv"));
    assert_eq!(
        t.columns.join(","),
        "run,ctl.K_p,status,overshoot_percent(x),overshoot_percent(x)_pass,\
         settling_time_2(x),settling_time_2(x)_pass,steady_state_error(x),\
         steady_state_error(x)_pass,max(p_A),max(p_A)_pass,all_pass,message"
    );
    assert_eq!(t.col("run"), ["0", "1", "2"]);
    assert_eq!(t.col("ctl.K_p"), ["20", "50", "80"]);
    assert_eq!(t.col("status"), ["ok", "ok", "ok"]);
    let out = stdout(&o);
    assert!(
        out.starts_with("run  ctl.K_p  status  overshoot_percent(x)  settling_time_2(x)"),
        "{out}"
    );
    assert!(out.contains("\n3 runs: 3 ok, 0 failed; all acceptance bounds held in "));
    for (k, kp) in ["20", "50", "80"].iter().enumerate() {
        let d = dir.join(format!("run-{kp}"));
        let r = run(&[
            "run",
            &example("shaker/experiments/step.toml"),
            "--set",
            &format!("ctl.K_p={kp}"),
            "--no-plots",
            "--quiet",
            "--out",
            p(&d),
        ]);
        assert!(matches!(r.status.code(), Some(0 | 4)), "{}", stderr(&r));
        let summary = std::fs::read_to_string(d.join("summary.csv")).unwrap();
        let mut n = 0;
        for line in summary.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (metric, value, result) = (f[1], f[2], f[4]);
            assert_eq!(t.col(metric)[k], value, "K_p = {kp}, {metric}");
            assert_eq!(t.col(&format!("{metric}_pass"))[k], result, "{metric}");
            n += 1;
        }
        assert_eq!(n, 4, "four acceptance bounds in step.toml");
    }
    // A higher gain settles faster on this servo: the sweep shows a trend, not one value.
    let ts = t.num("settling_time_2(x)");
    assert!(ts[0] > ts[2], "settling times {ts:?}");
}

/// zeta = b / (2 sqrt(k m)) and the overshoot of a second-order step in %.
fn overshoot(b: f64, m: f64) -> f64 {
    let zeta = b / (2.0 * (200.0 * m).sqrt());
    100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
}

#[test]
fn damping_sweep_matches_the_textbook_overshoot() {
    let dir = temp_dir("msd");
    let o = run(&[
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "b=4,8,16",
        "--trajectories",
        "--out",
        p(&dir),
    ]);
    assert_code(&o, 0, "sweep");
    let t = Table::read(&dir.join("sweep.csv"));
    assert_eq!(t.num("b"), [4.0, 8.0, 16.0]);
    let os = t.num("overshoot_percent(x)");
    let peak = t.num("max(x)");
    for (k, b) in [4.0, 8.0, 16.0].iter().enumerate() {
        let want = overshoot(*b, 2.0);
        assert!(
            (os[k] - want).abs() < 1e-3 * want,
            "b = {b}: overshoot {} %, textbook {want} %",
            os[k]
        );
        let want_peak = 0.05 * (1.0 + want / 100.0);
        assert!(
            (peak[k] - want_peak).abs() < 1e-6,
            "b = {b}: peak {}",
            peak[k]
        );
    }
    assert_eq!(t.col("all_pass"), ["PASS", "PASS", "PASS"]);
    // Trajectories: the run's outputs, settled at F/k.
    for k in 0..3 {
        let csv = std::fs::read_to_string(dir.join(format!("runs/run-{k}.csv"))).unwrap();
        assert!(csv.starts_with("time [s],x [m],v [m/s],F [N]\n"));
        let last: Vec<f64> = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect();
        assert!((last[0] - 20.0).abs() < 1e-9 && (last[1] - 0.05).abs() < 1e-6);
    }
    // The default plots: each metric against b.
    for m in ["overshoot_percent_x", "max_x", "final_x"] {
        let png = std::fs::read(dir.join(format!("sweep-{m}-vs-b.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(dir.join(format!("sweep-{m}-vs-b.svg"))).unwrap();
        assert!(svg.contains("<svg"));
    }
}

#[test]
fn shards_merged_give_the_unsharded_table() {
    let dir = temp_dir("shards");
    let spec = [
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "b=2:16:5",
        "--vary",
        "m=1,2",
        "--no-plots",
        "--quiet",
    ]
    .map(String::from);
    let go = |extra: &[&str]| {
        let mut a: Vec<&str> = spec.iter().map(String::as_str).collect();
        a.extend_from_slice(extra);
        run(&a)
    };
    let whole = dir.join("whole");
    let o = go(&["--out", p(&whole)]);
    assert_code(&o, 0, "unsharded sweep");
    assert_eq!(stdout(&o), "", "--quiet prints nothing");
    let parts = dir.join("parts");
    for s in ["1/2", "2/2"] {
        let o = go(&["--shard", s, "--jobs", "1", "--out", p(&parts)]);
        assert_code(&o, 0, s);
    }
    let s1 = parts.join("sweep-shard-1-of-2.csv");
    let s2 = parts.join("sweep-shard-2-of-2.csv");
    assert_eq!(Table::read(&s1).col("run"), ["0", "2", "4", "6", "8"]);
    assert_eq!(Table::read(&s2).col("run"), ["1", "3", "5", "7", "9"]);
    let merged = dir.join("merged.csv");
    let o = run(&["merge", p(&s2), p(&s1), "--out", p(&merged)]);
    assert_code(&o, 0, "merge");
    let want = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), want);
    let t = Table::read(&merged);
    assert_eq!(
        t.num("b"),
        [2.0, 2.0, 5.5, 5.5, 9.0, 9.0, 12.5, 12.5, 16.0, 16.0]
    );
    assert_eq!(
        t.num("m"),
        [1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0]
    );
    let os = t.num("overshoot_percent(x)");
    for (k, (b, m)) in t.num("b").iter().zip(t.num("m")).enumerate() {
        let want = overshoot(*b, m);
        assert!((os[k] - want).abs() < 1e-3 * want, "b {b} m {m}: {}", os[k]);
    }

    // One shard alone: the missing runs are named.
    let o = run(&["merge", p(&s1), "--out", p(&dir.join("half.csv"))]);
    assert_code(&o, 2, "merge of one shard");
    assert_eq!(
        stderr(&o),
        "error: runs missing: 5 of 10 (1, 3, 5, 7, 9); is a shard left out? \
         (--allow-missing writes the table anyway)\n"
    );
    // A shard given twice is kept once.
    let o = run(&["merge", p(&s1), p(&s2), p(&s1), "--out", p(&merged)]);
    assert_code(&o, 0, "merge with a duplicate");
    assert_eq!(
        stderr(&o),
        "warning: runs given twice (identical, kept once): 0, 2, 4, 6, 8\n"
    );
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), want);
    // A table of another sweep is refused.
    let other = dir.join("other");
    let o = run(&[
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "b=2:16:5",
        "--vary",
        "m=1,3",
        "--no-plots",
        "--quiet",
        "--shard",
        "2/2",
        "--out",
        p(&other),
    ]);
    assert_code(&o, 0, "other sweep");
    let o = run(&[
        "merge",
        p(&s1),
        p(&other.join("sweep-shard-2-of-2.csv")),
        "--out",
        p(&merged),
    ]);
    assert_code(&o, 2, "merge of two sweeps");
    assert!(stderr(&o).contains("is not sweep"), "{}", stderr(&o));
}

#[test]
fn monte_carlo_is_reproducible_for_a_seed() {
    let dir = temp_dir("mc");
    let go = |seed: &str, jobs: &str, out: &Path| {
        let o = run(&[
            "sweep",
            &example("sweeps/msd-damping.toml"),
            "--vary",
            "b~uniform(2,6)",
            "--vary",
            "m~normal(2,0.1) kg",
            "--samples",
            "6",
            "--seed",
            seed,
            "--jobs",
            jobs,
            "--quiet",
            "--out",
            p(out),
        ]);
        assert_code(&o, 0, "Monte Carlo sweep");
        std::fs::read_to_string(out.join("sweep.csv")).unwrap()
    };
    let a = go("7", "1", &dir.join("a"));
    let b = go("7", "2", &dir.join("b"));
    let c = go("8", "2", &dir.join("c"));
    assert_ne!(a, c, "another seed gives other draws");
    assert_eq!(a, b, "the same seed gives the same table whatever --jobs");
    let (ta, tc) = (
        Table::read(&dir.join("a/sweep.csv")),
        Table::read(&dir.join("c/sweep.csv")),
    );
    let (ba, bc) = (ta.num("b"), tc.num("b"));
    assert_eq!(ba.len(), 6);
    assert!(ba.iter().zip(&bc).all(|(x, y)| x != y), "{ba:?} {bc:?}");
    assert!(ba.iter().all(|b| (2.0..6.0).contains(b)), "{ba:?}");
    let ma = ta.num("m");
    assert!(ma.iter().all(|m| (1.5..2.5).contains(m)), "{ma:?}");
    assert!(ma.windows(2).any(|w| w[0] != w[1]));
    // Each sampled run still obeys the textbook overshoot.
    let os = ta.num("overshoot_percent(x)");
    for k in 0..6 {
        let want = overshoot(ba[k], ma[k]);
        assert!(
            (os[k] - want).abs() < 1e-3 * want,
            "run {k}: {} vs {want}",
            os[k]
        );
    }
    assert!(a.contains("\n# samples: 6 seed: 7\n"), "{a}");
}

#[test]
fn a_failing_run_does_not_stop_the_sweep() {
    let dir = temp_dir("fail");
    let o = run(&[
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "m=-1,2",
        "--no-plots",
        "--out",
        p(&dir),
    ]);
    assert_code(&o, 3, "sweep with a bad value");
    assert!(
        stderr(&o).contains("error: 1 of 2 runs failed"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 3);
    assert!(
        rows[1].starts_with("0,-1,failed,,,,,,,FAIL,\""),
        "{}",
        rows[1]
    );
    assert!(rows[1].contains("must be positive"), "{}", rows[1]);
    assert!(rows[2].starts_with("1,2,ok,"), "{}", rows[2]);
}

#[test]
fn bad_sweep_arguments_exit_2_with_a_message() {
    let msd = example("sweeps/msd-damping.toml");
    let cases: &[(&[&str], &str)] = &[
        (
            &["--vary", "b=1:2"],
            "error: --vary 'b=1:2': a range has three parts START:STOP:COUNT; expected \
             NAME=START:STOP:COUNT (e.g. K_p=20:80:7), NAME=V1,V2,... (e.g. M_L=100,500,1000), \
             NAME~normal(MEAN,SD), NAME~uniform(LOW,HIGH) or NAME~lognormal(MU,SIGMA), \
             optionally followed by a unit (\"P_S=180:210:4 bar\")\n",
        ),
        (
            &["--vary", "nope=1,2"],
            "error: --vary 'nope': the model has no parameter 'nope' \
             (parameters: m, k, b, F, t_step, x0)\n",
        ),
        (
            &["--vary", "b~normal(1,0.1)"],
            "error: a --vary NAME~DIST(..) needs --samples N\n",
        ),
        (
            &["--vary", "b=1,2", "--samples", "4"],
            "error: --samples needs a Monte Carlo parameter, e.g. --vary 'M_L~normal(500,50)'\n",
        ),
        (
            &["--vary", "b=1,2", "--vary", "b=3"],
            "error: --vary b: the parameter is varied twice\n",
        ),
        (
            &["--vary", "b=1,2", "--shard", "3/2"],
            "error: --shard '3/2': expected I/N with 1 <= I <= N, e.g. --shard 2/8\n",
        ),
        (
            &["--vary", "b=1,2", "--plot", "nope:b"],
            "error: --plot 'nope:b': 'nope' is not one metric of the table \
             (metrics: overshoot_percent(x), max(x), final(x))\n",
        ),
    ];
    let dir = temp_dir("bad");
    for (extra, want) in cases {
        let mut a = vec!["sweep", msd.as_str(), "--out", p(&dir)];
        a.extend_from_slice(extra);
        let o = run(&a);
        assert_code(&o, 2, &format!("{extra:?}"));
        assert_eq!(stderr(&o), *want, "{extra:?}");
    }
    // The shaker's parameters by their last part, and a wrong unit.
    let o = run(&[
        "sweep",
        &example("shaker/experiments/step.toml"),
        "--vary",
        "K_x=1,2",
        "--out",
        p(&dir),
    ]);
    assert_code(&o, 2, "unknown shaker parameter");
    assert!(
        stderr(&o).starts_with(
            "error: --vary 'K_x': the model has no parameter 'K_x' (parameters: P_S, P_T,"
        ),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("ctl.K_p"));
}

#[test]
fn simulate_draws_no_progress_bar_off_a_terminal() {
    let dir = temp_dir("sim");
    let csv = dir.join("rc.csv");
    let o = run(&[
        "simulate",
        &example("verification/rc_discharge.toml"),
        "--out",
        p(&csv),
    ]);
    assert_code(&o, 0, "simulate");
    assert_eq!(stderr(&o), "", "no bar when standard error is a pipe");
    let text = std::fs::read_to_string(&csv).unwrap();
    // q(t) = exp(-t) at the last row, t = 5 s: the hook leaves the result unchanged.
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    assert!((last[1] - (-5.0f64).exp()).abs() < 1e-8, "{last:?}");
}

/// `merge` of Parquet shards: the merged Parquet file is the unsharded sweep's, byte for
/// byte, and reads back (the parquet crate's reader, through the library) to the
/// unsharded CSV table's cells; a CSV merge of the same shards' CSV tables agrees.
#[test]
fn parquet_shards_merged_give_the_unsharded_parquet_table() {
    let dir = temp_dir("shards-parquet");
    let spec = [
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "b=-2:16:4",
        "--table-format",
        "parquet",
        "--no-plots",
        "--quiet",
    ]
    .map(String::from);
    let go = |extra: &[&str]| {
        let mut a: Vec<&str> = spec.iter().map(String::as_str).collect();
        a.extend_from_slice(extra);
        run(&a)
    };
    let whole = dir.join("whole");
    // b = -2 is a negative damping the build refuses: a failed run (exit code 3), with
    // empty metric cells that become nulls
    let o = go(&["--out", p(&whole)]);
    assert_code(&o, 3, "unsharded sweep");
    let parts = dir.join("parts");
    for s in ["1/2", "2/2"] {
        let o = go(&["--shard", s, "--jobs", "1", "--out", p(&parts)]);
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{s}: {}",
            stderr(&o)
        );
    }
    let merged = dir.join("merged.parquet");
    let o = run(&[
        "merge",
        p(&parts.join("sweep-shard-2-of-2.parquet")),
        p(&parts.join("sweep-shard-1-of-2.parquet")),
        "--out",
        p(&merged),
    ]);
    assert_code(&o, 0, "merge of the Parquet shards");
    let want = std::fs::read(whole.join("sweep.parquet")).expect("the unsharded Parquet");
    assert!(
        std::fs::read(&merged).expect("merged.parquet") == want,
        "the merged Parquet is not the unsharded one"
    );
    let read = |f: &Path| {
        powerbond::sweep::parquet::read_parquet(std::fs::File::open(f).expect("opens"), f)
            .expect("reads back")
    };
    let csv_path = whole.join("sweep.csv");
    let csv = std::fs::read_to_string(&csv_path).expect("sweep.csv");
    let csv = powerbond::sweep::table::Table::parse(&csv, &csv_path).expect("the CSV table");
    let back = read(&merged);
    assert_eq!(back.header, csv.header);
    assert_eq!(back.columns, csv.columns);
    assert_eq!(back.rows, csv.rows, "every cell of every run");
    assert_eq!(back.column_text("status")[0], "failed");
    // the Parquet shards merge into CSV too, the same table as the CSV shards give
    let merged_csv = dir.join("merged.csv");
    let o = run(&[
        "merge",
        p(&parts.join("sweep-shard-1-of-2.parquet")),
        p(&parts.join("sweep-shard-2-of-2.csv")),
        "--out",
        p(&merged_csv),
    ]);
    assert_code(&o, 0, "merge of a Parquet and a CSV shard into CSV");
    assert_eq!(
        std::fs::read_to_string(&merged_csv).expect("merged.csv"),
        std::fs::read_to_string(&csv_path).expect("sweep.csv")
    );
    // a file that is not Parquet is refused with its name
    let bad = dir.join("bad.parquet");
    std::fs::write(&bad, "run,b\n").expect("written");
    let o = run(&["merge", p(&bad), "--out", p(&dir.join("x.parquet"))]);
    assert_code(&o, 2, "merge of a file that is not Parquet");
    assert!(stderr(&o).contains("bad.parquet"), "{}", stderr(&o));
}

#[test]
fn table_format_parquet_writes_the_csv_table_as_parquet() {
    let dir = temp_dir("msd-parquet");
    let o = run(&[
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "b=4,8,16",
        "--table-format",
        "parquet",
        "--out",
        p(&dir),
    ]);
    assert_code(&o, 0, "sweep --table-format parquet");
    let csv_path = dir.join("sweep.csv");
    let csv = std::fs::read_to_string(&csv_path).expect("sweep.csv is still written");
    let bytes = std::fs::read(dir.join("sweep.parquet")).expect("sweep.parquet");
    // A Parquet file opens and closes with its magic; it holds the CSV table's cells (the
    // library's writer on the CSV the sweep wrote; tests/sweep_parquet.rs reads such a
    // file back cell by cell).
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
    let table = powerbond::sweep::table::Table::parse(&csv, &csv_path).expect("the table");
    let want = powerbond::sweep::parquet::to_parquet(&table).expect("Parquet");
    assert!(
        bytes == want,
        "sweep.parquet is not the CSV table's Parquet"
    );
    assert!(stdout(&o).contains("sweep.parquet"), "{}", stdout(&o));
    // An unknown format is refused before anything runs.
    let bad = temp_dir("msd-parquet-bad");
    let o = run(&[
        "sweep",
        &example("sweeps/msd-damping.toml"),
        "--vary",
        "b=4",
        "--table-format",
        "xlsx",
        "--out",
        p(&bad),
    ]);
    assert_code(&o, 2, "sweep --table-format xlsx");
    assert!(stderr(&o).contains("xlsx"), "{}", stderr(&o));
    assert!(!bad.join("sweep.csv").exists());
}
