//! Linearisation about an operating point and writers for the state-space matrices (the
//! operating points themselves are found in [`operating`](super::operating)).
//!
//! About `(t, x_op, u_op)` the compiled system `dx/dt = f(t, x, u)`, `y = g(t, x, u)` is
//! approximated by
//!
//! ```text
//! d(dx)/dt = A dx + B du,    dy = C dx + D du
//! A = df/dx,  B = df/du,  C = dg/dx,  D = dg/du
//! ```
//!
//! with every entry an exact symbolic derivative evaluated at the operating point (no finite
//! differences). The inputs `u` are those chosen at compile time
//! ([`CompileOptions::inputs`](crate::compile::CompileOptions)): an additive input on a
//! source's effort or flow, on a signal block's output, or a parameter itself.

use super::{check_finite, AnalysisError};
use crate::compile::System;
use crate::expr::Var;

// The operating points moved to `analysis::operating`; their old paths stay.
pub use super::operating::{
    state_at, steady_state, steady_state_with, SteadyState, SteadyStateOptions,
};

/// A linear state-space model `d(dx)/dt = A dx + B du`, `dy = C dx + D du` about an
/// operating point. Matrices are dense and row-major (`a[i][j]` is row `i`, column `j`);
/// their units are those of the states, inputs and outputs (SI) divided as the
/// derivatives require, e.g. `A` in 1/s for like states.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// `n x n`: d(dx_i/dt)/dx_j.
    pub a: Vec<Vec<f64>>,
    /// `n x m`: d(dx_i/dt)/du_k.
    pub b: Vec<Vec<f64>>,
    /// `p x n`: dy_o/dx_j.
    pub c: Vec<Vec<f64>>,
    /// `p x m`: dy_o/du_k.
    pub d: Vec<Vec<f64>>,
    /// State names (length `n`).
    pub state_names: Vec<String>,
    /// Input names (length `m`), as given in `CompileOptions::inputs`.
    pub input_names: Vec<String>,
    /// Output names (length `p`).
    pub output_names: Vec<String>,
    /// The operating point's state.
    pub x_op: Vec<f64>,
    /// The operating point's time (s).
    pub t_op: f64,
    /// The inputs at the operating point: 0 for source and signal inputs (they are
    /// additive perturbations), the parameter's value for parameter inputs.
    pub u_op: Vec<f64>,
    /// The outputs at the operating point.
    pub y_op: Vec<f64>,
    /// dx/dt at the operating point (zero at a steady state).
    pub dx_op: Vec<f64>,
}

/// One of the four state-space matrices (for the writers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Matrix {
    /// State matrix.
    A,
    /// Input matrix.
    B,
    /// Output matrix.
    C,
    /// Feedthrough matrix.
    D,
}

impl Matrix {
    /// The matrix's letter: `"A"`, `"B"`, `"C"` or `"D"`.
    pub fn name(self) -> &'static str {
        match self {
            Matrix::A => "A",
            Matrix::B => "B",
            Matrix::C => "C",
            Matrix::D => "D",
        }
    }
}

/// Linearise `sys` about the state `x` at time `t` (inputs at their operating values).
///
/// `outputs` names the outputs to keep, in order (each among `sys.output_names()`); an empty
/// slice keeps them all. A system compiled without inputs gives empty `B` and `D`.
pub fn linearize(
    sys: &System,
    t: f64,
    x: &[f64],
    outputs: &[&str],
) -> Result<LinearModel, AnalysisError> {
    let n = sys.n_states();
    if x.len() != n {
        return Err(AnalysisError::Dimension {
            what: "operating-point state".into(),
            expected: n,
            got: x.len(),
        });
    }
    check_finite("operating-point state", x)?;
    if !t.is_finite() {
        return Err(AnalysisError::NonFinite {
            what: "operating-point time".into(),
            index: None,
            value: t,
        });
    }
    // Output selection.
    let all = sys.output_names();
    let idx: Vec<usize> = if outputs.is_empty() {
        (0..all.len()).collect()
    } else {
        outputs
            .iter()
            .map(|o| {
                all.iter()
                    .position(|a| a == o)
                    .ok_or_else(|| AnalysisError::UnknownOutput {
                        name: o.to_string(),
                        known: all.join(", "),
                    })
            })
            .collect::<Result<_, _>>()?
    };
    let out_exprs: Vec<_> = idx.iter().map(|&k| sys.output_exprs()[k]).collect();

    // A from the exact sparse Jacobian.
    let pattern = sys.jacobian_pattern();
    let mut vals = vec![0.0; pattern.len()];
    sys.jacobian(t, x, &mut vals);
    let mut a = vec![vec![0.0; n]; n];
    for (&(i, j), &v) in pattern.iter().zip(&vals) {
        a[i][j] += v;
    }
    check_rows("A", &a)?;

    let inputs = sys.input_vars();
    let in_vars: Vec<Var> = inputs.iter().map(|(_, v)| *v).collect();
    let m = in_vars.len();
    let state_vars: Vec<Var> = (0..n).map(|j| Var::State(j as u32)).collect();

    // B: derivatives(rhs, u)[k][i] = d f_i / d u_k.
    let db = sys.derivatives(sys.rhs_exprs(), &in_vars, t, x);
    let b: Vec<Vec<f64>> = (0..n).map(|i| (0..m).map(|k| db[k][i]).collect()).collect();
    check_rows("B", &b)?;
    let p = out_exprs.len();
    let dc = sys.derivatives(&out_exprs, &state_vars, t, x);
    let c: Vec<Vec<f64>> = (0..p).map(|o| (0..n).map(|j| dc[j][o]).collect()).collect();
    check_rows("C", &c)?;
    let dd = sys.derivatives(&out_exprs, &in_vars, t, x);
    let d: Vec<Vec<f64>> = (0..p).map(|o| (0..m).map(|k| dd[k][o]).collect()).collect();
    check_rows("D", &d)?;

    let mut y_all = vec![0.0; all.len()];
    sys.outputs(t, x, &mut y_all);
    let mut dx_op = vec![0.0; n];
    sys.rhs(t, x, &mut dx_op);
    let u_op = in_vars
        .iter()
        .map(|v| match v {
            Var::Param(i) => sys.param_values().get(*i as usize).copied().unwrap_or(0.0),
            _ => 0.0,
        })
        .collect();
    Ok(LinearModel {
        a,
        b,
        c,
        d,
        state_names: sys.state_names().to_vec(),
        input_names: inputs.iter().map(|(s, _)| s.clone()).collect(),
        output_names: idx.iter().map(|&k| all[k].clone()).collect(),
        x_op: x.to_vec(),
        t_op: t,
        u_op,
        y_op: idx.iter().map(|&k| y_all[k]).collect(),
        dx_op,
    })
}

fn improper(output: &str, rate: &str, order: usize) -> AnalysisError {
    AnalysisError::InvalidArgument(format!(
        "the output '{output}' depends on the rate input '{rate}' (derivative order {order})          too directly: the response grows without bound with frequency (improper); choose          another output"
    ))
}

pub(crate) fn check_rows(what: &str, m: &[Vec<f64>]) -> Result<(), AnalysisError> {
    for (i, row) in m.iter().enumerate() {
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(AnalysisError::NonFinite {
                what: format!("{what}[{i}][{j}] at the operating point"),
                index: None,
                value: row[j],
            });
        }
    }
    Ok(())
}

impl LinearModel {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.state_names.len()
    }

    /// Index of an input by name.
    pub fn input_index(&self, name: &str) -> Result<usize, AnalysisError> {
        self.input_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| AnalysisError::UnknownInput {
                name: name.to_string(),
                known: if self.input_names.is_empty() {
                    "the system was compiled without inputs; name them in CompileOptions::inputs"
                        .into()
                } else {
                    format!(
                        "the linearisation inputs are: {}",
                        self.input_names.join(", ")
                    )
                },
            })
    }

    /// The model driven by `input` together with its time derivatives: `rates[k]` names
    /// the input that carries the `(k+1)`-th derivative of `input` (a reference generator's
    /// velocity and acceleration signals, e.g. `ref_dot`, `ref_ddot`). With
    /// `u_rates[k] = s^(k+1) u`, the response `H(s) = H_0(s) + sum_k s^(k+1) H_k(s)` is
    /// realised exactly on the same states through
    /// `s^m (sI - A)^-1 = A^m (sI - A)^-1 + sum_{j<m} s^(m-1-j) A^j`:
    ///
    /// ```text
    /// B' = B_0 + sum_m A^m B_m,    D' = D_0 + sum_m C A^(m-1) B_m
    /// ```
    ///
    /// which needs `D_m = 0` and `C A^j B_m = 0` for `j < m - 1` (else the response grows
    /// with frequency, an improper transfer function, and an error names the output).
    /// The result has the inputs of `self` without the rate inputs; `input` keeps its name.
    pub fn with_rates(&self, input: &str, rates: &[&str]) -> Result<LinearModel, AnalysisError> {
        let i0 = self.input_index(input)?;
        let idx: Vec<usize> = rates
            .iter()
            .map(|r| self.input_index(r))
            .collect::<Result<_, _>>()?;
        if let Some(r) = rates
            .iter()
            .zip(&idx)
            .find(|(_, &k)| k == i0)
            .map(|(r, _)| r)
        {
            return Err(AnalysisError::InvalidArgument(format!(
                "the rate input '{r}' is the input itself"
            )));
        }
        let p = self.output_names.len();
        let col = |m: &[Vec<f64>], k: usize| -> Vec<f64> { m.iter().map(|r| r[k]).collect() };
        let mat_vec = |m: &[Vec<f64>], v: &[f64]| -> Vec<f64> {
            m.iter()
                .map(|r| r.iter().zip(v).map(|(a, b)| a * b).sum())
                .collect()
        };
        let mut b = col(&self.b, i0);
        let mut d = col(&self.d, i0);
        for (m1, &k) in idx.iter().enumerate() {
            let m = m1 + 1; // derivative order
                            // powers[j] = A^j B_m, j = 0..=m
            let mut v = col(&self.b, k);
            for j in 0..m {
                // C A^j B_m must vanish for j < m - 1; it adds to D for j = m - 1.
                let cv = mat_vec(&self.c, &v);
                for o in 0..p {
                    if j + 1 < m {
                        // zero up to the roundoff of its terms
                        let terms: f64 = self.c[o].iter().zip(&v).map(|(a, b)| (a * b).abs()).sum();
                        if cv[o].abs() > 1e-12 * terms {
                            return Err(improper(&self.output_names[o], rates[m1], m));
                        }
                    } else {
                        d[o] += cv[o];
                    }
                }
                v = mat_vec(&self.a, &v);
            }
            for (bi, vi) in b.iter_mut().zip(&v) {
                *bi += vi;
            }
            for o in 0..p {
                if self.d[o][k] != 0.0 {
                    return Err(improper(&self.output_names[o], rates[m1], m));
                }
            }
        }
        check_finite("the input column with rates", &b)?;
        let keep: Vec<usize> = (0..self.input_names.len())
            .filter(|j| !idx.contains(j))
            .collect();
        let pick = |m: &[Vec<f64>], c: &[f64]| -> Vec<Vec<f64>> {
            m.iter()
                .zip(c)
                .map(|(r, ci)| {
                    keep.iter()
                        .map(|&j| if j == i0 { *ci } else { r[j] })
                        .collect()
                })
                .collect()
        };
        let mut out = self.clone();
        out.b = pick(&self.b, &b);
        out.d = pick(&self.d, &d);
        out.input_names = keep.iter().map(|&j| self.input_names[j].clone()).collect();
        out.u_op = keep.iter().map(|&j| self.u_op[j]).collect();
        Ok(out)
    }

    /// The loop transfer function `L(s)` of a feedback loop broken at a signal.
    ///
    /// `input` must be an additive input on a signal inside the loop and `output` that
    /// signal's value, so that (negative feedback, `L` the product of the transfer functions
    /// around the loop) the linear model holds the sensitivity `S = 1 / (1 + L)` from
    /// `input` to `output`, with `D = 1`. Then `L = S^-1 - 1` is realised on the same states:
    ///
    /// ```text
    /// A_L = A - B C,   B_L = B,   C_L = -C,   D_L = 0
    /// ```
    ///
    /// (`A - B C` is the system with that signal cut: its eigenvalues are the open-loop
    /// poles). The result has the one input `input` and the one output `L`; its margins
    /// ([`FrequencyResponse::margins`](crate::analysis::FrequencyResponse::margins)) are the
    /// loop's gain and phase margins.
    pub fn loop_transfer(&self, input: &str, output: &str) -> Result<LinearModel, AnalysisError> {
        let i = self.input_index(input)?;
        let o = self.output_index(output)?;
        let d = self.d[o][i];
        if (d - 1.0).abs() > 1e-9 {
            return Err(AnalysisError::InvalidArgument(format!(
                "to break the loop at '{input}', the output must be the value of the signal the                  input is added to (dy/du = 1), but d({output})/d({input}) = {d}"
            )));
        }
        let n = self.n_states();
        let b: Vec<f64> = self.b.iter().map(|r| r[i]).collect();
        let c = &self.c[o];
        let a: Vec<Vec<f64>> = (0..n)
            .map(|r| (0..n).map(|k| self.a[r][k] - b[r] * c[k]).collect())
            .collect();
        let mut out = self.clone();
        out.a = a;
        out.b = b.iter().map(|v| vec![*v]).collect();
        out.c = vec![c.iter().map(|v| -v).collect()];
        out.d = vec![vec![0.0]];
        out.input_names = vec![input.to_string()];
        out.u_op = vec![self.u_op[i]];
        out.output_names = vec!["L".to_string()];
        out.y_op = vec![self.y_op[o]];
        Ok(out)
    }

    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Result<usize, AnalysisError> {
        self.output_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| AnalysisError::UnknownOutput {
                name: name.to_string(),
                known: self.output_names.join(", "),
            })
    }

    /// The matrix, its row names and its column names.
    pub fn matrix(&self, which: Matrix) -> (&[Vec<f64>], &[String], &[String]) {
        match which {
            Matrix::A => (&self.a, &self.state_names, &self.state_names),
            Matrix::B => (&self.b, &self.state_names, &self.input_names),
            Matrix::C => (&self.c, &self.output_names, &self.state_names),
            Matrix::D => (&self.d, &self.output_names, &self.input_names),
        }
    }

    /// One matrix as CSV: a header with the matrix name (`A`, ...) in the first cell and the
    /// column names, then one line per row starting with the row name. Numbers round-trip exactly.
    pub fn to_csv(&self, which: Matrix) -> String {
        let (m, rows, cols) = self.matrix(which);
        let mut s = String::new();
        s.push_str(which.name());
        for c in cols {
            s.push(',');
            s.push_str(&csv_field(c));
        }
        s.push('\n');
        for (r, row) in rows.iter().zip(m) {
            s.push_str(&csv_field(r));
            for v in row {
                s.push(',');
                s.push_str(&num(*v, NumStyle::Plain));
            }
            s.push('\n');
        }
        s
    }

    /// A MATLAB/Octave script defining `A`, `B`, `C`, `D`, `x_op`, `u_op`, `y_op`, `t_op`
    /// and the name lists `state_names`, `input_names`, `output_names` (cell arrays).
    pub fn to_matlab(&self) -> String {
        let mut s = String::from("% powerbond linear model: dx' = A dx + B du, dy = C dx + D du\n");
        for w in [Matrix::A, Matrix::B, Matrix::C, Matrix::D] {
            let (m, rows, cols) = self.matrix(w);
            s.push_str(&matlab_matrix(w.name(), m, rows.len(), cols.len()));
        }
        for (name, v) in [
            ("x_op", &self.x_op),
            ("u_op", &self.u_op),
            ("y_op", &self.y_op),
        ] {
            let vals: Vec<String> = v.iter().map(|x| num(*x, NumStyle::Matlab)).collect();
            s.push_str(&format!("{name} = [{}]';\n", vals.join(" ")));
        }
        s.push_str(&format!("t_op = {};\n", num(self.t_op, NumStyle::Matlab)));
        for (name, v) in [
            ("state_names", &self.state_names),
            ("input_names", &self.input_names),
            ("output_names", &self.output_names),
        ] {
            let q: Vec<String> = v
                .iter()
                .map(|x| format!("'{}'", x.replace('\'', "''")))
                .collect();
            s.push_str(&format!("{name} = {{{}}};\n", q.join(", ")));
        }
        s
    }

    /// A Python module text defining the same names as [`LinearModel::to_matlab`] as
    /// nested lists of floats (`numpy.array(A)` gives the matrix) and lists of strings;
    /// the shape of each matrix is in `A_shape`, ... (a 0 x k matrix is `[]`).
    pub fn to_python(&self) -> String {
        let mut s = String::from(
            "# powerbond linear model: dx' = A dx + B du, dy = C dx + D du\ninf = float('inf')\nnan = float('nan')\n",
        );
        for w in [Matrix::A, Matrix::B, Matrix::C, Matrix::D] {
            let (m, rows, cols) = self.matrix(w);
            let body: Vec<String> = m
                .iter()
                .map(|r| {
                    let v: Vec<String> = r.iter().map(|x| num(*x, NumStyle::Python)).collect();
                    format!("[{}]", v.join(", "))
                })
                .collect();
            s.push_str(&format!("{} = [{}]\n", w.name(), body.join(",\n     ")));
            s.push_str(&format!(
                "{}_shape = ({}, {})\n",
                w.name(),
                rows.len(),
                cols.len()
            ));
        }
        for (name, v) in [
            ("x_op", &self.x_op),
            ("u_op", &self.u_op),
            ("y_op", &self.y_op),
        ] {
            let vals: Vec<String> = v.iter().map(|x| num(*x, NumStyle::Python)).collect();
            s.push_str(&format!("{name} = [{}]\n", vals.join(", ")));
        }
        s.push_str(&format!("t_op = {}\n", num(self.t_op, NumStyle::Python)));
        for (name, v) in [
            ("state_names", &self.state_names),
            ("input_names", &self.input_names),
            ("output_names", &self.output_names),
        ] {
            let q: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            s.push_str(&format!("{name} = [{}]\n", q.join(", ")));
        }
        s
    }
}

#[derive(Clone, Copy)]
enum NumStyle {
    Plain,
    Matlab,
    Python,
}

/// Shortest round-trip text of a number, in the style's spelling of inf and NaN.
fn num(v: f64, style: NumStyle) -> String {
    if v.is_nan() {
        return match style {
            NumStyle::Plain => "NaN",
            NumStyle::Matlab => "NaN",
            NumStyle::Python => "nan",
        }
        .into();
    }
    if v.is_infinite() {
        let s = match style {
            NumStyle::Plain | NumStyle::Matlab => "Inf",
            NumStyle::Python => "inf",
        };
        return if v < 0.0 { format!("-{s}") } else { s.into() };
    }
    let a = v.abs();
    let p = if a == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    };
    if matches!(style, NumStyle::Python) && !p.contains(['.', 'e']) {
        format!("{p}.0")
    } else {
        p
    }
}

pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn matlab_matrix(name: &str, m: &[Vec<f64>], rows: usize, cols: usize) -> String {
    if rows == 0 || cols == 0 {
        return format!("{name} = zeros({rows}, {cols});\n");
    }
    let body: Vec<String> = m
        .iter()
        .map(|r| {
            let v: Vec<String> = r.iter().map(|x| num(*x, NumStyle::Matlab)).collect();
            v.join(" ")
        })
        .collect();
    format!("{name} = [{}];\n", body.join(";\n     "))
}
