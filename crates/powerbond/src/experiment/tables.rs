//! Extra result tables of an experiment (per-frequency figures of a band experiment,
//! per-iteration errors of drive iteration): written as `<name>-<suffix>.csv` and drawn
//! as `<name>-<suffix>.png/.svg` by `powerbond run`.

/// A table of numbers with named, unit-carrying columns and a description of its plot.
#[derive(Clone, Debug, PartialEq)]
pub struct ResultTable {
    /// File-name suffix: the table is written to `<experiment>-<suffix>.csv`.
    pub suffix: String,
    /// Title of the plot.
    pub title: String,
    /// Column names (CSV header without units).
    pub names: Vec<String>,
    /// Column units (SI text, `1` for none), parallel to `names`.
    pub units: Vec<String>,
    /// Rows of values, one per line of the CSV.
    pub rows: Vec<Vec<f64>>,
    /// The column drawn on the x axis.
    pub x: usize,
    /// Whether the x axis is logarithmic.
    pub log_x: bool,
    /// The columns drawn, one panel per inner list.
    pub panels: Vec<Vec<usize>>,
}

impl ResultTable {
    /// The CSV text: a header `name [unit],...` then one line per row (`NaN` for a value
    /// that could not be measured).
    pub fn to_csv(&self) -> String {
        let mut s = self
            .names
            .iter()
            .zip(&self.units)
            .map(|(n, u)| format!("{n} [{u}]"))
            .collect::<Vec<_>>()
            .join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// A checked bound from a measured value, or from why it could not be measured.
pub(super) fn check(
    ex: &super::Experiment,
    a: &super::Acceptance,
    metric: String,
    v: Result<f64, String>,
) -> super::Check {
    let (value, note) = match v {
        Ok(v) => (v, String::new()),
        Err(e) => (f64::NAN, e),
    };
    super::Check {
        scenario: ex.name.clone(),
        metric,
        value,
        bound: a.bound_text(),
        pass: a.holds(value),
        note,
    }
}
