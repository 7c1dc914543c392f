//! Result tables as CSV, with the units in the header.
//!
//! [`SimResult::write_csv`](super::SimResult::write_csv) writes a header of
//! `name [unit]` fields, the time column first:
//!
//! ```text
//! time [s],x [m],p_A [Pa],q_A [m^3/s],u
//! 0,0.15,7000000,0,1
//! ```
//!
//! A dimensionless output keeps its bare name (`u`), and so does an output whose unit
//! could not be inferred ([`Unit::Unknown`](super::Unit::Unknown)): a bare name says
//! "no unit stated". [`read_csv`] reads this header and the older one without units
//! (`time,x,p_A,...`); the time column is in s in both.

use std::fmt;

/// A result table read from CSV: the time column first, then the outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    /// Column names without units, `names[0] == "time"`.
    pub names: Vec<String>,
    /// The unit of each column as written in the header (`"Pa"`, `"m^3/s"`); `""` for a
    /// bare name (dimensionless, or a unit not known). The time column's is `"s"`.
    pub units: Vec<String>,
    /// One vector of values per column, `columns[0]` the time (s).
    pub columns: Vec<Vec<f64>>,
    /// The file line (1-based) of each row, for messages.
    pub lines: Vec<usize>,
}

impl CsvTable {
    /// The index of a column by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of a column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.index(name).map(|k| self.columns[k].as_slice())
    }

    /// The unit of a column by name (`""` for none).
    pub fn unit(&self, name: &str) -> Option<&str> {
        self.index(name).map(|k| self.units[k].as_str())
    }

    /// The time column (s).
    pub fn time(&self) -> &[f64] {
        &self.columns[0]
    }
}

/// Why a CSV table could not be read; `line` is 1-based (0 for the whole file).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsvError {
    /// The line of the problem (0: the file as a whole).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            f.write_str(&self.message)
        } else {
            write!(f, "line {}: {}", self.line, self.message)
        }
    }
}

impl std::error::Error for CsvError {}

/// Write a result table: the header `time [s],NAME [UNIT],...` (names quoted where
/// they must be, see [`crate::io::csv_field`]), then one row per instant, each value in
/// the shortest form that reads back to the same `f64` ([`push_number`]). The rows go
/// out through a buffer of 64 KiB as they are formatted (the table is never built as
/// one string).
pub fn write_table(
    w: &mut dyn std::io::Write,
    names: &[String],
    units: &[&str],
    t: &[f64],
    rows: &[Vec<f64>],
) -> std::io::Result<()> {
    let b = std::io::BufWriter::with_capacity(1 << 16, w);
    let mut sink = CsvSink::new(b, names, units)?;
    for (t, row) in t.iter().zip(rows) {
        sink.write_row(*t, row)?;
    }
    sink.into_inner()?;
    Ok(())
}

/// A result table written row by row as a run produces it (a
/// [`RowSink`](super::RowSink) for [`simulate_streaming`](super::simulate_streaming)):
/// the header when created, then each row in the format of [`write_table`]. The writer
/// should be buffered (an [`AtomicFile`](crate::io::AtomicFile) is).
pub struct CsvSink<W: std::io::Write> {
    w: W,
    line: String,
}

impl<W: std::io::Write> CsvSink<W> {
    /// Write the header `time [s],NAME [UNIT],...` into `w`.
    pub fn new(mut w: W, names: &[String], units: &[&str]) -> std::io::Result<CsvSink<W>> {
        let mut line = String::with_capacity(64 * (names.len() + 1));
        line.push_str(&header_field("time", "s"));
        for (k, n) in names.iter().enumerate() {
            line.push(',');
            let unit = units.get(k).copied().unwrap_or("");
            line.push_str(&crate::io::csv_field(&header_field(n, unit)));
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
        Ok(CsvSink { w, line })
    }

    /// Write one row: the time (s), then the values.
    pub fn write_row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.line.clear();
        push_number(&mut self.line, t);
        for v in values {
            self.line.push(',');
            push_number(&mut self.line, *v);
        }
        self.line.push('\n');
        self.w.write_all(self.line.as_bytes())
    }

    /// Flush and give the writer back.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        self.w.flush()?;
        Ok(self.w)
    }
}

impl<W: std::io::Write> super::RowSink for CsvSink<W> {
    fn row(&mut self, t: f64, _states: &[f64], outputs: &[f64]) -> std::io::Result<()> {
        self.write_row(t, outputs)
    }
}

/// Stream a run's rows into the file `path` as CSV while `run` computes them (give `run`'s
/// sink to [`simulate_streaming`](super::simulate_streaming)), atomically
/// ([`crate::io::AtomicFile`]): the file appears once the run ends, complete up to its
/// end, a solver failure or an interruption (the rows so far are kept); a failed write
/// leaves no file and is the error, naming the file.
pub fn stream_to_file(
    path: &std::path::Path,
    sys: &crate::compile::System,
    run: impl FnOnce(&mut dyn super::RowSink) -> super::Streamed,
) -> Result<super::Streamed, crate::io::WriteError> {
    let at = |source| crate::io::WriteError {
        path: path.to_path_buf(),
        source,
    };
    let file = crate::io::AtomicFile::create(path)?;
    let units: Vec<&str> = sys.output_units().iter().map(super::Unit::symbol).collect();
    let mut sink = CsvSink::new(file, sys.output_names(), &units).map_err(at)?;
    let mut streamed = run(&mut sink);
    if let Some(e) = streamed.sink_error.take() {
        // the temporary file is removed with the sink
        return Err(at(e));
    }
    sink.into_inner().map_err(at)?.commit()?;
    Ok(streamed)
}

/// Append `v` in the shortest form that reads back to the same `f64` (zmij's
/// Schubfach-based formatter: `0.15`, `7092715.231788081`, `2.0734219883943246e-5`,
/// `1e300`), with an integral value written without `.0` (`0`, `1`, `-0`, as Rust's
/// `Display` writes it) and `NaN`, `inf`, `-inf` for the non-finite values. Every form
/// parses back (Rust's `str::parse`, Python's `float`, spreadsheets) to the exact bits.
pub fn push_number(line: &mut String, v: f64) {
    let mut b = zmij::Buffer::new();
    let s = b.format(v);
    line.push_str(s.strip_suffix(".0").unwrap_or(s));
}

/// A header field: `name [unit]`, or the bare `name` for an empty unit.
pub fn header_field(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// Split a header field into its name and unit: `"p_A [Pa]"` gives `("p_A", "Pa")`,
/// a bare `"u"` gives `("u", "")`.
pub fn split_header_field(field: &str) -> (&str, &str) {
    let f = field.trim();
    if let Some(body) = f.strip_suffix(']') {
        if let Some(open) = body.rfind('[') {
            return (body[..open].trim(), body[open + 1..].trim());
        }
    }
    (f, "")
}

/// One line split at commas outside double quotes (`""` inside quotes is a quote),
/// fields as written (not trimmed); the one CSV field splitter of the library (sweep
/// tables use it too).
pub fn split_fields(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// [`split_fields`] with each field trimmed.
fn split_line(line: &str) -> Vec<String> {
    split_fields(line)
        .into_iter()
        .map(|f| f.trim().to_string())
        .collect()
}

/// Read a result table written by `powerbond simulate` or `powerbond run` (either
/// header form, see the [module docs](self)). Blank lines, a byte-order mark and `\r\n`
/// line ends are accepted; every row must have as many fields as the header, each a
/// number (`NaN` and `inf` included).
pub fn read_csv(text: &str) -> Result<CsvTable, CsvError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(CsvError {
            line: 0,
            message: "the file is empty".into(),
        });
    };
    let fields = split_line(header.trim_start_matches('\u{feff}'));
    let mut names = Vec::with_capacity(fields.len());
    let mut units = Vec::with_capacity(fields.len());
    for f in &fields {
        let (n, u) = split_header_field(f);
        names.push(n.to_string());
        units.push(u.to_string());
    }
    if names.first().map(String::as_str) != Some("time") {
        return Err(CsvError {
            line: hline,
            message: format!(
                "the header must start with a 'time' column (a CSV written by powerbond simulate or run), found '{}'",
                names.first().cloned().unwrap_or_default()
            ),
        });
    }
    match units[0].as_str() {
        "" | "s" => units[0] = "s".into(),
        other => {
            return Err(CsvError {
                line: hline,
                message: format!("the time column must be in s, found 'time [{other}]'"),
            })
        }
    }
    if let Some(k) = names.iter().position(|n| n.is_empty()) {
        return Err(CsvError {
            line: hline,
            message: format!("column {} of the header has no name", k + 1),
        });
    }
    if let Some(k) = (1..names.len()).find(|&k| names[..k].contains(&names[k])) {
        return Err(CsvError {
            line: hline,
            message: format!("the column '{}' appears twice in the header", names[k]),
        });
    }
    let mut columns = vec![Vec::new(); names.len()];
    let mut line_nos = Vec::new();
    for (no, line) in lines {
        let fields = split_line(line);
        if fields.len() != names.len() {
            return Err(CsvError {
                line: no,
                message: format!(
                    "{} fields, but the header has {} ({})",
                    fields.len(),
                    names.len(),
                    names.join(",")
                ),
            });
        }
        for (k, f) in fields.iter().enumerate() {
            let v: f64 = f.parse().map_err(|_| CsvError {
                line: no,
                message: format!("column '{}': '{f}' is not a number", names[k]),
            })?;
            columns[k].push(v);
        }
        line_nos.push(no);
    }
    if line_nos.is_empty() {
        return Err(CsvError {
            line: 0,
            message: "no data rows after the header".into(),
        });
    }
    Ok(CsvTable {
        names,
        units,
        columns,
        lines: line_nos,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_fields_split_and_join() {
        assert_eq!(split_header_field("p_A [Pa]"), ("p_A", "Pa"));
        assert_eq!(split_header_field(" q [m^3/(s Pa)] "), ("q", "m^3/(s Pa)"));
        assert_eq!(split_header_field("u"), ("u", ""));
        assert_eq!(header_field("T", "N m"), "T [N m]");
        assert_eq!(header_field("u", ""), "u");
        for (n, u) in [("x", "m"), ("u", ""), ("E", "N m")] {
            assert_eq!(split_header_field(&header_field(n, u)), (n, u));
        }
    }

    #[test]
    fn fields_split_outside_quotes() {
        assert_eq!(split_line("a, b,\"c,d\""), vec!["a", "b", "c,d"]);
        assert_eq!(split_line("\"say \"\"hi\"\"\",1"), vec!["say \"hi\"", "1"]);
    }

    #[test]
    fn old_and_new_headers_read_alike() {
        let old = read_csv("time,x,u\n0,1,2\n0.5,3,4\n").unwrap();
        let new = read_csv("\u{feff}time [s],x [m],u\r\n\r\n0,1,2\r\n0.5,3,4\r\n").unwrap();
        assert_eq!(old.names, new.names);
        assert_eq!(old.columns, new.columns);
        assert_eq!(old.units, ["s", "", ""]);
        assert_eq!(new.units, ["s", "m", ""]);
        assert_eq!(new.lines, [3, 4]);
        assert_eq!(new.column("x"), Some(&[1.0, 3.0][..]));
        assert_eq!(new.unit("x"), Some("m"));
        assert_eq!(new.time(), &[0.0, 0.5]);
    }

    #[test]
    fn bad_tables_name_the_line() {
        let e = |t: &str| read_csv(t).unwrap_err();
        assert_eq!(e("").message, "the file is empty");
        assert_eq!(e("x,y\n1,2\n").line, 1);
        assert!(e("time [ms],x\n0,1\n").message.contains("must be in s"));
        assert!(e("time,x,\n0,1,2\n").message.contains("column 3"));
        assert!(e("time,x,x\n0,1,2\n").message.contains("twice"));
        let r = e("time,x\n0,1\n\n0.1,abc\n");
        assert_eq!((r.line, r.to_string().contains("'abc'")), (4, true));
        assert_eq!(e("time,x\n0,1,2\n").line, 2);
        assert_eq!(e("time,x\n").message, "no data rows after the header");
    }
}
