//! The tables of a batch of experiments: the acceptance summary (`summary.csv` and its
//! terminal form) and the guard-rail warnings (`warnings.csv` and text lines).

use super::Check;
use crate::monitor::Warning;
use std::fmt::Write as _;

fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}

/// The summary as CSV.
pub fn summary_csv(checks: &[Check]) -> String {
    let mut s = String::from("scenario,metric,value,bound,result,note\n");
    for c in checks {
        let _ = writeln!(
            s,
            "{},{},{},\"{}\",{},\"{}\"",
            c.scenario,
            c.metric,
            c.value,
            c.bound,
            if c.pass { "PASS" } else { "FAIL" },
            c.note.replace('"', "'")
        );
    }
    s
}

/// The guard-rail warnings as CSV: one row per scenario and monitor that held.
pub fn warnings_csv(w: &[(String, Warning)]) -> String {
    let mut s = String::from("scenario,warning,first_t,last_t,count,of,extreme,limit,message\n");
    for (sc, w) in w {
        let _ = writeln!(
            s,
            "{sc},{},{},{},{},{},{},{},\"{}\"",
            w.name,
            w.first_t,
            w.last_t,
            w.count,
            w.of,
            w.extreme,
            w.limit,
            w.message.replace('"', "'")
        );
    }
    s
}

/// The guard-rail warnings as text lines (nothing when there are none).
pub fn warnings_text(w: &[(String, Warning)]) -> String {
    let mut s = String::new();
    if !w.is_empty() {
        let _ = writeln!(s, "\n{} warning(s) (not failures):", w.len());
        for (sc, w) in w {
            let _ = writeln!(s, "warning: {sc}: {w}");
        }
    }
    s
}

/// The summary as an aligned table.
pub fn summary_table(checks: &[Check]) -> String {
    let w0 = checks
        .iter()
        .map(|c| c.scenario.len())
        .max()
        .unwrap_or(8)
        .max(8);
    let w1 = checks
        .iter()
        .map(|c| c.metric.len())
        .max()
        .unwrap_or(6)
        .max(6);
    let w3 = checks
        .iter()
        .map(|c| c.bound.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n{:w0$}  {:w1$}  {:>12}  {:w3$}  result",
        "scenario", "metric", "value", "bound"
    );
    for c in checks {
        let pad = w3 - c.bound.chars().count().min(w3);
        let _ = writeln!(
            s,
            "{:w0$}  {:w1$}  {:>12}  {}{}  {}{}",
            c.scenario,
            c.metric,
            fmt_value(c.value),
            c.bound,
            " ".repeat(pad),
            if c.pass { "PASS" } else { "FAIL" },
            if c.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", c.note)
            }
        );
    }
    let passed = checks.iter().filter(|c| c.pass).count();
    let _ = writeln!(s, "{passed} passed, {} failed", checks.len() - passed);
    s
}

/// The sweep table's `verify` cells of one run (the last metric cell: the largest
/// relative difference and PASS/FAIL against the threshold) and its notes for the
/// `message` column (the outputs above the threshold, or why the check could not be
/// made). Nothing when the experiment does not ask for the check.
pub(crate) fn sweep_cell(
    res: &super::ExperimentResult,
    cells: &mut [(String, String)],
    notes: &mut Vec<String>,
) {
    let Some(v) = &res.experiment.verify else {
        return;
    };
    let Some(cell) = cells.last_mut() else {
        return;
    };
    match &res.verify {
        Some(report) => {
            let worst = report.worst();
            *cell = (
                format!("{worst}"),
                if worst <= v.threshold { "PASS" } else { "FAIL" }.to_string(),
            );
            for w in report.warnings() {
                notes.push(format!(
                    "{}: {:.3e} of the range at t = {} s",
                    w.name,
                    w.extreme,
                    crate::verify::fmt_t(w.first_t)
                ));
            }
        }
        None => {
            *cell = (String::new(), "FAIL".into());
            if res.error.is_none() {
                let why = res
                    .sim
                    .as_ref()
                    .and_then(|s| s.warnings.iter().find(|w| w.name == "verify"))
                    .map(|w| w.message.clone())
                    .unwrap_or_else(|| "the convergence check could not be made".into());
                notes.push(format!("verify: {why}"));
            }
        }
    }
}
