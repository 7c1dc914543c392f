//! FMUs checked by an independent importer, FMPy (installed into target/pyenv by
//! crates/powerbond-py/setup.sh, which .ci/run runs before cargo's tests):
//! - `fmpy.validation.validate_fmu` finds no problem in the FMUs of the shaker scenarios and
//!   every example model (FMI 3.0 and 2.0, model exchange and co-simulation in one FMU);
//! - FMPy's model exchange (its CVODE at rtol 1e-6; the FMUs' state nominals give it the
//!   model's own absolute tolerances) reproduces `powerbond simulate` (rtol 1e-9) within
//!   1e-4 of each output's range on the shaker step and sine scenarios and the verification
//!   models; on the relief scenario (events) and the full circuit, where no integrator is
//!   within 1e-4 at rtol 1e-6 (powerbond's own `simulate` neither), within 3 times
//!   powerbond's own error at rtol 1e-6, and within 1e-4 at CVODE's rtol 1e-10;
//! - co-simulation with a 1e-4 s communication step (internal RK4 step 1e-4 s) within 1e-3 on
//!   the shaker step;
//! - a start value set through FMPy changes the result as `--set` does.
//!
//! Every check runs on the FMI 3.0 and the FMI 2.0 FMU of each model. Each model is exported
//! once per version and every check runs in one Python process. Without FMPy the
//! test fails and says how to install it, unless `POWERBOND_SKIP_FMPY=1`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn powerbond(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "powerbond {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn python() -> Option<PathBuf> {
    let py = std::env::var_os("POWERBOND_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target/pyenv/bin/python"));
    let ok = Command::new(&py)
        .args(["-c", "import fmpy, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(py)
}

/// The sections of a simple TOML file as (section, key, value-text) triples, string
/// values unquoted (enough for the experiment files and `[simulation]` tables read here).
fn sections(path: &str) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(root().join(path)).unwrap();
    let mut sec = String::new();
    let mut out = Vec::new();
    for l in text.lines() {
        let l = l.trim();
        if l.starts_with('[') {
            sec = l.trim_matches(|c| c == '[' || c == ']').to_string();
        } else if let Some((k, v)) = l.split_once('=') {
            if l.starts_with('#') {
                continue;
            }
            let k = k.trim().trim_matches('"').to_string();
            let v = v
                .split(" #")
                .next()
                .unwrap()
                .trim()
                .trim_matches('"')
                .to_string();
            out.push((sec.clone(), k, v));
        }
    }
    out
}

fn get(s: &[(String, String, String)], sec: &str, key: &str) -> Option<String> {
    s.iter()
        .find(|(a, b, _)| a == sec && b == key)
        .map(|x| x.2.clone())
}

/// The `[set]` table of an experiment file as `--set` arguments, its model (relative to the
/// workspace), end time and output interval.
fn scenario(exp: &str) -> (Vec<String>, String, f64, f64) {
    let s = sections(exp);
    let sets = s
        .iter()
        .filter(|x| x.0 == "set")
        .map(|x| format!("{}={}", x.1, x.2))
        .collect();
    let model = Path::new(exp)
        .parent()
        .unwrap()
        .join(get(&s, "experiment", "model").unwrap());
    let f = |k: &str, d: f64| get(&s, "simulation", k).map_or(d, |v| v.parse().unwrap());
    (
        sets,
        model.to_string_lossy().into_owned(),
        f("t_end", 1.0),
        f("dt_out", 1e-3),
    )
}

fn model_sim(model: &str) -> (f64, f64) {
    let s = sections(model);
    let f = |k: &str, d: f64| get(&s, "simulation", k).map_or(d, |v| v.parse().unwrap());
    (f("t_end", 1.0), f("dt_out", 1e-2))
}

const SCRIPT: &str = r#"
import sys, os, csv, zipfile, numpy as np
import fmpy
from lxml import etree
from fmpy import simulate_fmu, read_model_description
from fmpy.validation import validate_fmu

def read_ref(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [h.split(' [')[0] for h in rows[0]]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return names, data

for line in open(sys.argv[1]):
    name, fmu, ref, t_end, dt, what, starts, rtol = line.rstrip('\n').split('|')
    t_end, dt, rtol = float(t_end), float(dt), float(rtol)
    start_values = {}
    if starts:
        for kv in starts.split(','):
            k, v = kv.split('=')
            start_values[k] = float(v)
    if what == 'validate':
        problems = validate_fmu(fmu)
        # FMI 3: sources/buildDescription.xml against the standard's schema (shipped by FMPy)
        with zipfile.ZipFile(fmu) as zf:
            if 'fmiVersion="3.0"' in zf.read('modelDescription.xml').decode():
                schema = etree.XMLSchema(etree.parse(os.path.join(os.path.dirname(fmpy.__file__), 'schema', 'fmi3', 'fmi3BuildDescription.xsd')))
                doc = etree.fromstring(zf.read('sources/buildDescription.xml'))
                if not schema.validate(doc):
                    problems.append('buildDescription.xml: ' + str(schema.error_log))
                # ... and names the sources that are there, as FMPy reads it
                md = read_model_description(fmu)
                names = set(zf.namelist())
                for b in md.buildConfigurations:
                    for fs in b.sourceFileSets:
                        for src in fs.sourceFiles:
                            if 'sources/' + src not in names:
                                problems.append('buildDescription.xml: missing source ' + src)
                if not md.buildConfigurations or md.buildConfigurations[0].modelIdentifier != md.modelExchange.modelIdentifier:
                    problems.append('buildDescription.xml: no build configuration of the model')
        print('VALIDATE|%s|%d|%s' % (name, len(problems), ' / '.join(problems).replace('\n', ' ')))
        continue
    names, data = read_ref(ref)
    kind = 'ModelExchange' if what == 'me' else 'CoSimulation'
    opts = dict(fmi_type=kind, stop_time=t_end, output_interval=dt, start_values=start_values)
    if kind == 'ModelExchange':
        opts.update(relative_tolerance=rtol, solver='CVode')
    try:
        res = simulate_fmu(fmu, **opts)
    except Exception as e:
        print('FAIL|%s|%s|%s' % (name, what, str(e).replace('\n', ' ')))
        continue
    t = data[:, 0]
    for k, col in enumerate(names[1:], start=1):
        if col not in res.dtype.names and col + '_out' in res.dtype.names:
            col_fmu = col + '_out'  # (renamed: the name is a parameter's or a state's)
        else:
            col_fmu = col
        if col_fmu not in res.dtype.names:
            print('MISSING|%s|%s|%s' % (name, what, col))
            continue
        y = np.interp(t, res['time'], res[col_fmu])
        ref_col = data[:, k]
        rng = ref_col.max() - ref_col.min()
        err = np.abs(y - ref_col).max()
        print('CMP|%s|%s|%s|%.3e|%.3e' % (name, what, col, err, rng))
"#;

/// The FMI versions every FMU check runs on.
const VERSIONS: [&str; 2] = ["3", "2"];

/// `DIR/NAME-fmiV.fmu` for `DIR/NAME.fmu`.
fn versioned(fmu: &Path, ver: &str) -> PathBuf {
    let stem = fmu.file_stem().unwrap().to_string_lossy();
    fmu.with_file_name(format!("{stem}-fmi{ver}.fmu"))
}

struct Case {
    name: String,
    model: String,
    sets: Vec<String>,
    t_end: f64,
    dt: f64,
}

#[test]
fn fmus_pass_fmpy_validation_and_reproduce_powerbond() {
    let Some(py) = python() else {
        if std::env::var("POWERBOND_SKIP_FMPY").is_ok_and(|v| v == "1") {
            eprintln!("\n!!!!!!!! POWERBOND_SKIP_FMPY=1: the FMU checks with FMPy were SKIPPED !!!!!!!!\n");
            return;
        }
        panic!(
            "FMPy is missing: the FMU tests need it in target/pyenv. Install it with \
             `bash crates/powerbond-py/setup.sh` (or point POWERBOND_PYTHON at a Python with \
             fmpy and numpy), or set POWERBOND_SKIP_FMPY=1 to skip these checks"
        );
    };
    let tmp = common::temp_dir("fmi");
    let d = tmp.as_path();
    let mut cases = Vec::new();
    for (name, exp) in [
        ("step", "examples/shaker/experiments/step.toml"),
        ("sine", "examples/shaker/experiments/sine.toml"),
        (
            "full_circuit",
            "examples/shaker/experiments/full-circuit.toml",
        ),
        ("relief", "examples/shaker/experiments/relief.toml"),
    ] {
        let (sets, model, t_end, dt) = scenario(exp);
        cases.push(Case {
            name: name.into(),
            model,
            sets,
            t_end,
            dt,
        });
    }
    let mut models: Vec<PathBuf> = Vec::new();
    for dir in [
        "examples/verification",
        "examples/components",
        "examples/shaker/models",
    ] {
        let mut f: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        f.sort();
        models.extend(f);
    }
    let mut lines = String::new();
    // every check on the FMUs of both versions: `name/fmiV@rtol` in the report (CVODE's
    // relative tolerance 1e-6, the issue's; the FMUs' state nominals give CVODE the
    // model's own absolute tolerances, see `state_nominals`)
    let line_at =
        |name: &str, fmu: &Path, r: &Path, t: f64, dt: f64, what: &str, st: &str, rtol: f64| {
            let mut l = String::new();
            for ver in VERSIONS {
                l += &format!(
                    "{name}/fmi{ver}@{rtol:e}|{}|{}|{t}|{dt}|{what}|{st}|{rtol:e}\n",
                    versioned(fmu, ver).display(),
                    r.display(),
                );
            }
            l
        };
    let line = |name: &str, fmu: &Path, r: &Path, t: f64, dt: f64, what: &str, st: &str| {
        line_at(name, fmu, r, t, dt, what, st, 1e-6)
    };
    // Where no integrator is within 1e-4 of the converged solution at rtol 1e-6 (the
    // relief scenario, the full circuit: powerbond's own `simulate` at rtol 1e-6 is 1.2e-2
    // and 1.5e-3 off, CVODE with nominals 1e-4 times smaller no better: the local error
    // control's global error, not the FMU), FMPy at rtol 1e-6 is held to at most 3 times
    // powerbond's own error at rtol 1e-6, and at rtol 1e-10 to 1e-4.
    let mut own_error: std::collections::BTreeMap<String, f64> = Default::default();
    // every example: validation; the verification models also against simulate
    for m in &models {
        let stem = m.file_stem().unwrap().to_string_lossy().into_owned();
        let fmu = d.join(format!("{stem}.fmu"));
        for ver in VERSIONS {
            powerbond(&[
                "export",
                "fmu",
                m.to_str().unwrap(),
                "--fmi",
                ver,
                "--out",
                versioned(&fmu, ver).to_str().unwrap(),
            ]);
        }
        lines += &line(&stem, &fmu, Path::new(""), 0.0, 0.0, "validate", "");
        if m.to_string_lossy().contains("verification") {
            let rel = m
                .strip_prefix(root())
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let (t_end, dt) = model_sim(&rel);
            let r = d.join(format!("{stem}.csv"));
            powerbond(&[
                "simulate",
                m.to_str().unwrap(),
                "--rtol",
                "1e-9",
                "--quiet",
                "-o",
                r.to_str().unwrap(),
            ]);
            lines += &line(&stem, &fmu, &r, t_end, dt, "me", "");
        }
    }
    for c in &cases {
        let model = root().join(&c.model);
        let fmu = d.join(format!("{}.fmu", c.name));
        let mut args = vec![
            "export".to_string(),
            "fmu".into(),
            model.to_string_lossy().into_owned(),
            "--out".into(),
            fmu.to_string_lossy().into_owned(),
        ];
        for s in &c.sets {
            args.push("--set".into());
            args.push(s.clone());
        }
        for ver in VERSIONS {
            let mut a = args.clone();
            a[4] = versioned(&fmu, ver).to_string_lossy().into_owned();
            a.extend(["--fmi".to_string(), ver.to_string()]);
            powerbond(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>());
        }
        lines += &line(&c.name, &fmu, Path::new(""), 0.0, 0.0, "validate", "");
        let r = d.join(format!("{}.csv", c.name));
        let mut sim = vec![
            "simulate".to_string(),
            model.to_string_lossy().into_owned(),
            "--rtol".into(),
            "1e-9".into(),
            "--quiet".into(),
            "--t-end".into(),
            c.t_end.to_string(),
            "--dt-out".into(),
            c.dt.to_string(),
            "-o".into(),
            r.to_string_lossy().into_owned(),
        ];
        for s in &c.sets {
            sim.push("--set".into());
            sim.push(s.clone());
        }
        powerbond(&sim.iter().map(|s| s.as_str()).collect::<Vec<_>>());
        lines += &line(&c.name, &fmu, &r, c.t_end, c.dt, "me", "");
        if RTOL_BOUND.contains(&c.name.as_str()) {
            lines += &line_at(&c.name, &fmu, &r, c.t_end, c.dt, "me", "", 1e-10);
            // powerbond's own error at rtol 1e-6 (the model's atol), against the same
            // reference
            let r6 = d.join(format!("{}_rtol6.csv", c.name));
            let r_text = r.to_string_lossy().into_owned();
            let sim6: Vec<String> = sim
                .iter()
                .map(|a| match a.as_str() {
                    "1e-9" => "1e-6".to_string(),
                    _ if *a == r_text => r6.to_string_lossy().into_owned(),
                    _ => a.clone(),
                })
                .collect();
            powerbond(&sim6.iter().map(|s| s.as_str()).collect::<Vec<_>>());
            let e = largest_error(&r, &r6);
            eprintln!(
                "{}: powerbond simulate at rtol 1e-6: largest error / range {e:.2e}",
                c.name
            );
            own_error.insert(c.name.clone(), e);
        }
        if c.name == "step" {
            lines += &line(&c.name, &fmu, &r, c.t_end, 1e-4, "cs", "");
            // a start value through FMPy against --set: the supply pressure at 150 bar
            let r2 = d.join("step_ps.csv");
            let r_text = r.to_string_lossy().into_owned();
            let mut sim2: Vec<String> = sim
                .iter()
                .map(|a| {
                    if *a == r_text {
                        r2.to_string_lossy().into_owned()
                    } else {
                        a.clone()
                    }
                })
                .collect();
            sim2.push("--set".into());
            sim2.push("P_S=150 bar".into());
            powerbond(&sim2.iter().map(|s| s.as_str()).collect::<Vec<_>>());
            // (the start value matters: the two references differ by far more than 1e-4)
            let (_, _, a) = common::result_csv(&r);
            let (_, _, b) = common::result_csv(&r2);
            let moved = a.iter().zip(&b).any(|(x, y)| {
                x.iter()
                    .zip(y)
                    .any(|(u, v)| (u - v).abs() > 1e-2 * u.abs().max(v.abs()))
            });
            assert!(moved, "P_S=150 bar does not change the step response");
            lines += &line("step_P_S", &fmu, &r2, c.t_end, c.dt, "me", "P_S=1.5e7");
        }
    }
    let list = d.join("cases.txt");
    std::fs::write(&list, &lines).unwrap();
    let script = d.join("check.py");
    std::fs::write(&script, SCRIPT).unwrap();
    let out = Command::new(&py).arg(&script).arg(&list).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the FMPy script failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut failures = Vec::new();
    let mut worst: std::collections::BTreeMap<String, f64> = Default::default();
    let (mut validated, mut problems) = (0usize, 0usize);
    for l in stdout.lines() {
        let f: Vec<&str> = l.split('|').collect();
        match f[0] {
            "VALIDATE" => {
                validated += 1;
                problems += f[2].parse::<usize>().unwrap_or(1);
                if f[2] != "0" {
                    failures.push(format!("{}: validation: {}", f[1], f[3]));
                }
            }
            "CMP" => {
                let (err, range): (f64, f64) = (f[4].parse().unwrap(), f[5].parse().unwrap());
                let (case, rtol) = f[1].split_once('@').unwrap();
                let base = case.split('/').next().unwrap();
                let tol = if f[2] == "cs" {
                    1e-3
                } else if rtol == "1e-6" && own_error.contains_key(base) {
                    1e-4_f64.max(3.0 * own_error[base])
                } else {
                    1e-4
                };
                // a constant output (range 0) is compared to its size
                let scale = if range > 0.0 { range } else { 1.0 };
                let rel = err / scale;
                let key = format!("{} {}", f[1], f[2]);
                let w = worst.entry(key).or_insert(0.0);
                *w = w.max(rel);
                if rel.is_nan() || rel > tol {
                    failures.push(format!(
                        "{} {} {}: error {err:e} of range {range:e}",
                        f[1], f[2], f[3]
                    ));
                }
            }
            _ => failures.push(l.to_string()),
        }
    }
    eprintln!("fmpy.validation.validate_fmu: {validated} FMUs, {problems} problems");
    for (k, w) in &worst {
        eprintln!("{k}: largest error / range {w:.2e}");
    }
    assert!(
        failures.is_empty(),
        "FMPy checks failed:\n{}",
        failures.join("\n")
    );
}

/// The scenarios where the integrator's global error at rtol 1e-6 exceeds 1e-4 of the
/// range whatever the implementation (see the test).
const RTOL_BOUND: [&str; 2] = ["relief", "full_circuit"];

/// The largest error over the columns of `b` against `a`, each divided by the column's
/// range in `a` (1 for a constant column, as the FMPy comparison).
fn largest_error(a: &Path, b: &Path) -> f64 {
    let (na, _, ra) = common::result_csv(a);
    let (nb, _, rb) = common::result_csv(b);
    assert_eq!(na, nb);
    assert_eq!(ra.len(), rb.len());
    let mut worst = 0.0_f64;
    for k in 1..na.len() {
        let col: Vec<f64> = ra.iter().map(|r| r[k]).collect();
        let lo = col.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = col.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let scale = if hi > lo { hi - lo } else { 1.0 };
        for (x, y) in ra.iter().zip(&rb) {
            worst = worst.max((x[k] - y[k]).abs() / scale);
        }
    }
    worst
}

/// Refusals: exit 2 and the reason, and no file left behind.
#[test]
fn export_refusals_leave_no_partial_output() {
    let d = common::temp_dir("fmi-refuse");
    let model = root().join("examples/verification/rc_discharge.toml");
    let fmu = d.join("m.fmu");
    let run = |extra: &[&str], env: Option<(&str, &str)>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_powerbond"));
        c.args(["export", "fmu"])
            .arg(&model)
            .arg("--out")
            .arg(&fmu)
            .args(extra);
        if let Some((k, v)) = env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let o = run(&["--fmi", "4"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected 3 (FMI 3.0) or 2 (FMI 2.0)"));
    assert!(!fmu.exists());
    let o = run(&["--step", "0"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(!fmu.exists());
    // no C compiler: a clear error (not bad input: exit 1), and no FMU
    let o = run(&[], Some(("CC", "/nonexistent/cc")));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no C compiler found"));
    assert!(!fmu.exists());
    // ... while --sources-only needs none
    let o = run(&["--sources-only"], Some(("CC", "/nonexistent/cc")));
    assert!(o.status.success());
    assert!(fmu.exists());
}
