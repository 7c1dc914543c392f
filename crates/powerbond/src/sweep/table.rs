//! The sweep table (`sweep.csv`): `#` header lines (sweep id, experiment, runs, varied
//! parameters, units, shard), a column line `run,PARAMS...,status,METRIC,METRIC_pass,...,
//! all_pass,message` and one row per run; reading it back, joining the tables of a sharded
//! sweep ([`merge`]) and the terminal form of a table. Format: docs/sweeps.md.

use super::plan::resolve;
use super::SweepError;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// A CSV field: quoted when it holds a comma, a quote, a space or a `#` (so that readers
/// skipping `#` comments keep it); newlines become spaces.
pub fn field(s: &str) -> String {
    let s = crate::io::terminal(&s.replace(['\n', '\r'], " ")).into_owned();
    if s.contains([',', '"', ' ', '#']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// Split a CSV line into fields (quotes as written by [`field`]), as
/// [`crate::sim::csv::split_fields`].
pub fn split_csv(line: &str) -> Vec<String> {
    crate::sim::csv::split_fields(line)
}
/// The 1-based character column where each field of a CSV line starts (quote-aware, as
/// [`split_csv`]).
fn field_starts(line: &str) -> Vec<usize> {
    let mut starts = vec![1];
    let mut quoted = false;
    let mut chars = line.chars().enumerate().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            '"' if quoted && chars.peek().map(|p| p.1) == Some('"') => {
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => starts.push(i + 2),
            _ => {}
        }
    }
    starts
}

/// Check the cells of a data row: no NUL or other control character anywhere, the
/// varied values and the metric values numbers (a metric may be empty: not computed),
/// the status `ok`, `failed` or `interrupted`, the pass cells `PASS`, `FAIL` or empty.
/// `at` is `file:line`; the message adds the column.
fn check_cells(at: &str, line: &str, columns: &[String]) -> Result<(), SweepError> {
    if let Some((i, c)) = line.chars().enumerate().find(|(_, c)| c.is_control()) {
        return Err(SweepError::invalid(format!(
            "{at}:{}: a control character ({}) in the table: not a sweep table written by powerbond",
            i + 1,
            crate::io::terminal(&c.to_string())
        )));
    }
    let cells = split_csv(line);
    let starts = field_starts(line);
    let status = columns
        .iter()
        .position(|c| c == "status")
        .unwrap_or(columns.len());
    let bad = |k: usize, what: &str| {
        SweepError::invalid(format!(
            "{at}:{}: column '{}': '{}' {what}",
            starts.get(k).copied().unwrap_or(1),
            columns[k],
            crate::io::terminal(cells[k].trim())
        ))
    };
    let n = columns.len();
    for (k, cell) in cells.iter().enumerate().take(n) {
        let v = cell.trim();
        let numeric = |v: &str| v.parse::<f64>().is_ok();
        if k == 0 {
            continue; // the run index, checked by the caller
        } else if k < status {
            if !numeric(v) {
                return Err(bad(k, "is not a number"));
            }
        } else if k == status {
            if !matches!(v, "ok" | "failed" | "interrupted") {
                return Err(bad(k, "is not a status (ok, failed, interrupted)"));
            }
        } else if k + 1 == n {
            // the message: any text
        } else if k + 2 == n || columns[k].ends_with("_pass") {
            if !matches!(v, "PASS" | "FAIL" | "") {
                return Err(bad(k, "is not PASS or FAIL"));
            }
        } else if !v.is_empty() && !numeric(v) {
            return Err(bad(k, "is not a number"));
        }
    }
    Ok(())
}

/// The column header of a sweep table.
pub fn columns(params: &[String], metrics: &[String]) -> String {
    let mut c = vec!["run".to_string()];
    c.extend(params.iter().cloned());
    c.push("status".into());
    for m in metrics {
        c.push(m.clone());
        c.push(format!("{m}_pass"));
    }
    c.push("all_pass".into());
    c.push("message".into());
    c.iter().map(|s| field(s)).collect::<Vec<_>>().join(",")
}
/// Resolve `METRIC:PARAM` against a table's metric and parameter columns (`model_names`:
/// the model's parameters, to resolve a short name; empty: the table's).
pub fn resolve_plot(
    r: &str,
    metrics: &[String],
    params: &[String],
    model_names: &[String],
) -> Result<(String, String), String> {
    let (m, p) = r.rsplit_once(':').ok_or_else(|| {
        format!("--plot '{r}': expected METRIC:PARAM, e.g. --plot overshoot_percent:K_p")
    })?;
    let (m, p) = (m.trim(), p.trim());
    let metric = if metrics.iter().any(|x| x == m) {
        m.to_string()
    } else {
        let hits: Vec<&String> = metrics
            .iter()
            .filter(|x| x.split('(').next() == Some(m))
            .collect();
        match hits.as_slice() {
            [one] => (*one).clone(),
            _ => {
                return Err(format!(
                    "--plot '{r}': '{m}' is not one metric of the table (metrics: {})",
                    metrics.join(", ")
                ))
            }
        }
    };
    let names = if model_names.is_empty() {
        params
    } else {
        model_names
    };
    let param = resolve(p, names, "--plot")?;
    if !params.contains(&param) {
        return Err(format!(
            "--plot '{r}': {param} is not varied (varied: {})",
            params.join(", ")
        ));
    }
    Ok((metric, param))
}
/// A parsed sweep table.
pub struct Table {
    /// The `#` lines before the columns, each with its newline.
    pub header: Vec<String>,
    /// The column line.
    pub columns_line: String,
    /// The column names.
    pub columns: Vec<String>,
    /// Data lines by run index (in file order).
    pub rows: Vec<(usize, String)>,
    /// The sweep id (a hash of what defines the runs).
    pub id: String,
    /// Runs of the whole sweep.
    pub total: usize,
}

impl Table {
    /// Read a table from its text (`file` names it in messages).
    pub fn parse(text: &str, file: &Path) -> Result<Table, SweepError> {
        let place = file.display();
        for (n, l) in text.lines().enumerate() {
            if let Some((i, c)) = l.chars().enumerate().find(|(_, c)| c.is_control()) {
                return Err(SweepError::invalid(format!(
                    "{place}:{}:{}: a control character ({}) in the table: not a sweep table written by powerbond",
                    n + 1,
                    i + 1,
                    crate::io::terminal(&c.to_string())
                )));
            }
        }
        let mut header = Vec::new();
        let mut lines = text.lines().enumerate();
        let mut columns_line = None;
        for (_, l) in lines.by_ref() {
            if l.starts_with('#') {
                header.push(format!("{l}\n"));
            } else {
                columns_line = Some(l.to_string());
                break;
            }
        }
        let columns_line = columns_line.ok_or_else(|| {
            SweepError::invalid(format!("{place}: no column line: not a sweep table"))
        })?;
        let columns = split_csv(&columns_line);
        if columns.first().map(String::as_str) != Some("run") {
            return Err(SweepError::invalid(format!(
                "{place}:{}: not a sweep table (the first column is not 'run')",
                header.len() + 1
            )));
        }
        let value = |key: &str| {
            header.iter().find_map(|h| {
                h.strip_prefix(&format!("# {key}: "))
                    .map(|s| s.trim().to_string())
            })
        };
        let id = value("sweep_id").ok_or_else(|| {
            SweepError::invalid(format!("{place}: no '# sweep_id:' line: not a sweep table"))
        })?;
        let total: usize = value("runs").and_then(|s| s.parse().ok()).ok_or_else(|| {
            SweepError::invalid(format!("{place}: no '# runs:' line: not a sweep table"))
        })?;
        let mut rows = Vec::new();
        for (n, l) in lines {
            if l.trim().is_empty() {
                continue;
            }
            let idx = l
                .split(',')
                .next()
                .and_then(|s| s.parse::<usize>().ok())
                .ok_or_else(|| {
                    SweepError::invalid(format!("{place}:{}: the run index is not a number", n + 1))
                })?;
            if idx >= total {
                return Err(SweepError::invalid(format!(
                    "{place}:{}: run {idx} is beyond the {total} runs",
                    n + 1
                )));
            }
            let fields = split_csv(l).len();
            if fields != columns.len() {
                return Err(SweepError::invalid(format!(
                    "{place}:{}: {fields} fields, the columns are {}",
                    n + 1,
                    columns.len()
                )));
            }
            check_cells(&format!("{place}:{}", n + 1), l, &columns)?;
            rows.push((idx, l.to_string()));
        }
        Ok(Table {
            header,
            columns_line,
            columns,
            rows,
            id,
            total,
        })
    }

    /// The varied parameters: the columns between `run` and `status`.
    pub fn params(&self) -> Vec<String> {
        self.columns
            .iter()
            .skip(1)
            .take_while(|c| *c != "status")
            .cloned()
            .collect()
    }

    /// The metric columns.
    pub fn metrics(&self) -> Vec<String> {
        let n = self.params().len() + 2;
        self.columns
            .iter()
            .skip(n)
            .filter(|c| !c.ends_with("_pass") && *c != "message")
            .cloned()
            .collect()
    }

    /// The values of the `# KEY: VALUE` header lines with this key.
    pub fn header_value(&self, key: &str) -> Vec<String> {
        self.header
            .iter()
            .filter_map(|h| h.strip_prefix(&format!("# {key}: ")))
            .map(|s| s.trim().to_string())
            .collect()
    }

    /// A column as numbers (NaN where empty or not a number).
    pub fn column(&self, name: &str) -> Vec<f64> {
        let Some(k) = self.columns.iter().position(|c| c == name) else {
            return Vec::new();
        };
        self.rows
            .iter()
            .map(|(_, l)| {
                split_csv(l)
                    .get(k)
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(f64::NAN)
            })
            .collect()
    }

    /// A column as text, its quotes removed (empty strings where a row is short): the
    /// `status` and `message` columns.
    pub fn column_text(&self, name: &str) -> Vec<String> {
        let Some(k) = self.columns.iter().position(|c| c == name) else {
            return Vec::new();
        };
        self.rows
            .iter()
            .map(|(_, l)| split_csv(l).get(k).cloned().unwrap_or_default())
            .collect()
    }

    /// The unit of a parameter from the `# units:` line ("-" when the table does not say).
    pub fn unit(&self, param: &str) -> String {
        self.unit_in("units", param).unwrap_or_else(|| "-".into())
    }

    /// The unit of a metric column from the `# metric_units:` line ("" when the table
    /// does not say).
    pub fn metric_unit(&self, metric: &str) -> String {
        self.unit_in("metric_units", metric).unwrap_or_default()
    }

    fn unit_in(&self, key: &str, column: &str) -> Option<String> {
        self.header_value(key).first().and_then(|u| {
            u.split("; ")
                .find_map(|kv| kv.strip_prefix(&format!("{column}=")).map(str::to_string))
        })
    }

    /// The table aligned for the terminal: run, parameters, status, metrics, all_pass.
    pub fn text_table(&self) -> String {
        let keep: Vec<usize> = (0..self.columns.len())
            .filter(|&k| {
                let c = &self.columns[k];
                !c.ends_with("_pass") || c == "all_pass"
            })
            .filter(|&k| self.columns[k] != "message")
            .collect();
        let cells: Vec<Vec<String>> =
            std::iter::once(keep.iter().map(|&k| self.columns[k].clone()).collect())
                .chain(self.rows.iter().map(|(_, l)| {
                    let f = split_csv(l);
                    keep.iter()
                        .map(|&k| {
                            let s = f.get(k).cloned().unwrap_or_default();
                            match s.parse::<f64>() {
                                Ok(v) if k > 0 => fmt_value(v),
                                _ => s,
                            }
                        })
                        .collect()
                }))
                .collect();
        let widths: Vec<usize> = (0..keep.len())
            .map(|j| {
                cells
                    .iter()
                    .map(|r| r[j].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut s = String::new();
        for r in &cells {
            let line: Vec<String> = r
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            let _ = writeln!(s, "{}", line.join("  "));
        }
        s
    }
}

/// A number for the terminal table: 5 decimals, or 4 significant digits in exponent form
/// for very small or very large magnitudes.
pub fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        let s = format!("{v:.5}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}
/// The tables of a sharded sweep joined by [`merge`].
#[derive(Clone, Debug)]
pub struct Merged {
    /// The merged table's text (header with `# shard: all`, or partial when runs are
    /// missing; rows sorted by run).
    pub text: String,
    /// Runs in the merged table.
    pub runs: usize,
    /// Runs of the whole sweep.
    pub total: usize,
    /// The sweep id.
    pub id: String,
    /// Runs given in more than one table (identical, kept once).
    pub duplicates: Vec<usize>,
    /// Runs in no table.
    pub missing: Vec<usize>,
}

/// Join the tables of a sharded sweep: `tables` with a name each (for messages), in any
/// order. They must come from the same sweep (id and columns) and agree on every run
/// they share.
pub fn merge(tables: &[(Table, String)]) -> Result<Merged, SweepError> {
    let Some((first, first_name)) = tables.first() else {
        return Err(SweepError::invalid("no tables to merge".to_string()));
    };
    for (t, f) in tables.iter().skip(1) {
        if t.id != first.id {
            return Err(SweepError::invalid(format!(
                "{f}: sweep {} is not sweep {} of {first_name} (different experiment, model, --vary, --set, --samples or --seed)",
                t.id, first.id
            )));
        }
        if t.columns_line != first.columns_line {
            return Err(SweepError::invalid(format!(
                "{f}: the columns differ from those of {first_name}"
            )));
        }
    }
    let mut rows: BTreeMap<usize, (String, usize)> = BTreeMap::new();
    let mut duplicates = Vec::new();
    for (k, (t, _)) in tables.iter().enumerate() {
        for (idx, line) in &t.rows {
            match rows.get(idx) {
                Some((l, from)) if l != line => {
                    return Err(SweepError::invalid(format!(
                        "run {idx} differs between {} and {}",
                        tables[*from].1, tables[k].1
                    )))
                }
                Some(_) => duplicates.push(*idx),
                None => {
                    rows.insert(*idx, (line.clone(), k));
                }
            }
        }
    }
    let missing: Vec<usize> = (0..first.total).filter(|r| !rows.contains_key(r)).collect();
    let mut out = String::new();
    for h in &first.header {
        if h.starts_with("# shard: ") {
            if missing.is_empty() {
                out.push_str("# shard: all\n");
            } else {
                let _ = writeln!(
                    out,
                    "# shard: partial ({} of {} runs)",
                    rows.len(),
                    first.total
                );
            }
        } else {
            out.push_str(h);
        }
    }
    let _ = writeln!(out, "{}", first.columns_line);
    for (line, _) in rows.values() {
        let _ = writeln!(out, "{line}");
    }
    Ok(Merged {
        text: out,
        runs: rows.len(),
        total: first.total,
        id: first.id.clone(),
        duplicates,
        missing,
    })
}

/// Indices as ranges: `0-3, 7, 9-10`.
pub fn ranges(v: &[usize]) -> String {
    let mut v = v.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            format!("{}", v[i])
        } else {
            format!("{}-{}", v[i], v[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_round_trip() {
        let line = [field("1"), field("a, \"b\""), field("c")].join(",");
        assert_eq!(split_csv(&line), vec!["1", "a, \"b\"", "c"]);
        assert_eq!(ranges(&[5, 0, 1, 2, 7, 8]), "0-2, 5, 7-8");
    }
}
