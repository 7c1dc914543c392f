//! Reading a result CSV back (the files `powerbond simulate` and `run` write: a header
//! starting with `time`, one row of numbers per output time) for the metrics of
//! [`metrics`](super::metrics), and cutting a window of it with the signals interpolated
//! at both ends. Every message names the file and line.

use std::path::Path;

/// A CSV table of numbers with a `time` first column (time in s, the other columns in
/// their SI units), read by the one result reader, [`crate::sim::read_csv`] (both header
/// forms, `time,x` and `time [s],x [m]`).
#[derive(Clone, Debug, PartialEq)]
pub struct ResultTable {
    /// Column names without units, `names[0] == "time"`.
    pub names: Vec<String>,
    /// The unit of each column as written in the header (`""` for none).
    pub units: Vec<String>,
    /// One vector per column, `cols[0]` the time.
    pub cols: Vec<Vec<f64>>,
    /// The file line of each row (1-based).
    pub lines: Vec<usize>,
}

impl ResultTable {
    /// Read the file at `path`.
    pub fn read(path: &Path) -> Result<ResultTable, String> {
        let bytes = crate::io::read_bounded(path, crate::io::MAX_TABLE_BYTES)
            .map_err(|e| format!("reading {e}"))?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|e| format!("{}: not UTF-8 text ({e})", path.display()))?;
        ResultTable::parse(&path.display().to_string(), text)
    }

    /// Read a table from its text; `place` names it in messages.
    pub fn parse(place: &str, text: &str) -> Result<ResultTable, String> {
        let t = crate::sim::read_csv(text).map_err(|e| match e.line {
            0 => format!("{place}: {}", e.message),
            n => format!("{place}: line {n}: {}", e.message),
        })?;
        Ok(ResultTable {
            names: t.names,
            units: t.units,
            cols: t.columns,
            lines: t.lines,
        })
    }

    /// A column by name, checked to be finite; `place` names the file in messages.
    pub fn column(&self, name: &str, place: &str) -> Result<&[f64], String> {
        let k = self.names.iter().position(|n| n == name).ok_or_else(|| {
            format!(
                "{place}: no column '{name}'; the columns are: {}",
                self.names.join(", ")
            )
        })?;
        let c = &self.cols[k];
        if let Some(i) = c.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "{place}: line {}: column '{name}' is not finite ({})",
                self.lines[i], c[i]
            ));
        }
        Ok(c)
    }
}

/// `y` at `tq`, linear between samples, held beyond the ends (`t` non-decreasing).
pub fn interp(t: &[f64], y: &[f64], tq: f64) -> f64 {
    let k = t.partition_point(|&v| v <= tq);
    if k == 0 {
        return y[0];
    }
    if k >= t.len() {
        return y[t.len() - 1];
    }
    let (t0, t1) = (t[k - 1], t[k]);
    if t1 <= t0 {
        return y[k];
    }
    y[k - 1] + (y[k] - y[k - 1]) * (tq - t0) / (t1 - t0)
}

/// The samples strictly inside (from, to) with the signals interpolated at both ends:
/// the window's times and each signal on them.
pub fn window(t: &[f64], sigs: &[&[f64]], from: f64, to: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut tw = vec![from];
    let mut sw: Vec<Vec<f64>> = sigs.iter().map(|y| vec![interp(t, y, from)]).collect();
    for (k, &tk) in t.iter().enumerate() {
        if tk > from && tk < to {
            tw.push(tk);
            for (w, y) in sw.iter_mut().zip(sigs) {
                w.push(y[k]);
            }
        }
    }
    tw.push(to);
    for (w, y) in sw.iter_mut().zip(sigs) {
        w.push(interp(t, y, to));
    }
    (tw, sw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_interpolates_the_ends() {
        // y = 2 t sampled at t = 0, 1, 2, 3: the window [0.5, 2.5] keeps t = 1, 2 and
        // adds the ends, on the line.
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 2.0, 4.0, 6.0];
        let (tw, sw) = window(&t, &[&y], 0.5, 2.5);
        assert_eq!(tw, vec![0.5, 1.0, 2.0, 2.5]);
        assert_eq!(sw[0], vec![1.0, 2.0, 4.0, 5.0]);
    }

    #[test]
    fn bad_tables_name_the_line() {
        let e = ResultTable::parse("r.csv", "time,x\n0,1\n1,oops\n").unwrap_err();
        assert_eq!(e, "r.csv: line 3: column 'x': 'oops' is not a number");
        let e = ResultTable::parse("r.csv", "t,x\n0,1\n").unwrap_err();
        assert!(
            e.starts_with("r.csv: line 1: the header must start with a 'time' column"),
            "{e}"
        );
    }
}
