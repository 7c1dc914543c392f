//! Linearisation about an operating point, operating points (simulation, steady state) and
//! writers for the state-space matrices.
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
use crate::sim::simulate_from;
use crate::solve::SolverOptions;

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
    fn name(self) -> &'static str {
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

fn check_rows(what: &str, m: &[Vec<f64>]) -> Result<(), AnalysisError> {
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

fn csv_field(s: &str) -> String {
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

/// The state at time `t` of a simulation of `sys` from its initial state with `opts`
/// (its `t_end` is replaced by `t`; `t` must not precede `opts.t0`).
pub fn state_at(sys: &System, t: f64, opts: &SolverOptions) -> Result<Vec<f64>, AnalysisError> {
    if !t.is_finite() || t < opts.t0 {
        return Err(AnalysisError::InvalidArgument(format!(
            "operating-point time {t} s must be finite and not before the start time {} s",
            opts.t0
        )));
    }
    if t == opts.t0 {
        return Ok(sys.x0().to_vec());
    }
    let mut o = opts.clone();
    o.t_end = t;
    if !(o.dt_out > 0.0 && o.dt_out <= t - o.t0) {
        o.dt_out = t - o.t0;
    }
    let r = simulate_from(sys, sys.x0(), &o);
    if let Some(e) = r.error {
        return Err(AnalysisError::Simulation(e.to_string()));
    }
    match (r.t.last(), r.states.last()) {
        (Some(&tl), Some(x)) if (tl - t).abs() <= 1e-9 * t.abs().max(1.0) => Ok(x.clone()),
        (Some(&tl), _) => Err(AnalysisError::Simulation(format!(
            "the run ended at t = {tl} s instead of {t} s"
        ))),
        _ => Err(AnalysisError::Simulation(
            "the run produced no output".into(),
        )),
    }
}

/// Options of [`steady_state_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyStateOptions {
    /// Most Newton iterations.
    pub max_iterations: usize,
    /// Relative tolerance on the Newton step (per state).
    pub rtol: f64,
    /// Absolute tolerance on the Newton step, in state units (per state).
    pub atol: f64,
    /// Relative threshold on the singular values of the equilibrated Jacobian below which
    /// a direction counts as undetermined.
    pub singular_tol: f64,
    /// States held at their guess: their own derivative need not vanish and they take no
    /// part in the Newton iteration. For a state that feeds nothing back, e.g. the integral
    /// of a controller with `K_i = 0`, which drifts with the remaining error at any
    /// operating point; the linearisation about the result is still exact.
    pub hold: Vec<String>,
}

impl Default for SteadyStateOptions {
    fn default() -> Self {
        SteadyStateOptions {
            max_iterations: 50,
            rtol: 1e-10,
            atol: 1e-12,
            singular_tol: 1e-11,
            hold: Vec::new(),
        }
    }
}

/// A steady state found by [`steady_state_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyState {
    /// The state where dx/dt = 0.
    pub x: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Largest |dx_i/dt| left (state units per second).
    pub residual: f64,
    /// States the equations leave undetermined (singular Jacobian with a consistent
    /// right-hand side): they keep the value of the guess (minimum-norm Newton steps).
    pub undetermined: Vec<String>,
}

/// The steady state of `sys` at time `t` (inputs at 0) nearest `x_guess`: Newton with the
/// exact Jacobian, see [`steady_state_with`] with the default options.
pub fn steady_state(sys: &System, x_guess: &[f64], t: f64) -> Result<Vec<f64>, AnalysisError> {
    steady_state_with(sys, x_guess, t, &SteadyStateOptions::default()).map(|s| s.x)
}

/// Newton's method on `f(t, x) = 0` with the exact Jacobian.
///
/// Each step solves the row- and column-equilibrated Newton system by a truncated SVD
/// (a least-squares, minimum-norm step when the Jacobian is singular) and is damped by a
/// backtracking line search on the equilibrated residual. Converged when the step is within
/// `rtol |x_i| + atol` for every state and the residual is consistent. Errors: no
/// convergence ([`AnalysisError::SteadyStateNotFound`], naming the state with the largest
/// residual), or a singular Jacobian with a right-hand side that cannot vanish
/// ([`AnalysisError::NoEquilibrium`], naming the undetermined states). States named in
/// [`SteadyStateOptions::hold`] keep their guess and their derivative is left out.
pub fn steady_state_with(
    sys: &System,
    x_guess: &[f64],
    t: f64,
    opts: &SteadyStateOptions,
) -> Result<SteadyState, AnalysisError> {
    let n = sys.n_states();
    if x_guess.len() != n {
        return Err(AnalysisError::Dimension {
            what: "steady-state guess".into(),
            expected: n,
            got: x_guess.len(),
        });
    }
    check_finite("steady-state guess", x_guess)?;
    if !(opts.rtol >= 0.0 && opts.atol > 0.0 && opts.singular_tol >= 0.0) {
        return Err(AnalysisError::InvalidArgument(
            "steady-state tolerances must be non-negative (atol > 0)".into(),
        ));
    }
    let names = sys.state_names();
    let mut held = vec![false; n];
    for h in &opts.hold {
        let i = names.iter().position(|s| s == h).ok_or_else(|| {
            AnalysisError::InvalidArgument(format!(
                "the held state '{h}' is not a state of the system (its states are: {})",
                names.join(", ")
            ))
        })?;
        held[i] = true;
    }
    // Held states: their derivative is not part of the residual.
    let rhs = |x: &[f64], f: &mut [f64]| {
        sys.rhs(t, x, f);
        for (fi, h) in f.iter_mut().zip(&held) {
            if *h && fi.is_finite() {
                *fi = 0.0;
            }
        }
    };
    let mut x = x_guess.to_vec();
    let mut f = vec![0.0; n];
    rhs(&x, &mut f);
    check_finite("dx/dt at the steady-state guess", &f)?;
    if n == 0 {
        return Ok(SteadyState {
            x,
            iterations: 0,
            residual: 0.0,
            undetermined: vec![],
        });
    }
    let f_guess: Vec<f64> = f.iter().map(|v| v.abs()).collect();
    let pattern = sys.jacobian_pattern();
    let mut vals = vec![0.0; pattern.len()];
    let worst = |f: &[f64], tol: &[f64]| -> usize {
        let mut k = 0;
        let mut w = -1.0;
        for i in 0..f.len() {
            let r = f[i].abs() / tol[i].max(f64::MIN_POSITIVE);
            if r > w {
                w = r;
                k = i;
            }
        }
        k
    };
    let mut last_tol = vec![f64::MIN_POSITIVE; n];
    for it in 0..opts.max_iterations {
        sys.jacobian(t, &x, &mut vals);
        let mut jac = vec![vec![0.0; n]; n];
        for (&(i, j), &v) in pattern.iter().zip(&vals) {
            jac[i][j] += v;
        }
        // A held state: unit row, empty column, zero residual, so its Newton step is 0.
        for i in (0..n).filter(|&i| held[i]) {
            for row in jac.iter_mut() {
                row[i] = 0.0;
            }
            jac[i].iter_mut().for_each(|v| *v = 0.0);
            jac[i][i] = 1.0;
        }
        check_rows("the Jacobian during the steady-state search", &jac)?;
        let step = newton_step(&jac, &f, opts.singular_tol)?;
        // Residual tolerance per state: roundoff of the terms J_ij x_j, and a relative
        // decrease from the guess.
        let tol: Vec<f64> = (0..n)
            .map(|i| {
                let s: f64 = (0..n)
                    .map(|j| jac[i][j].abs() * (x[j].abs() + opts.atol))
                    .sum();
                1e-9 * s + 1e-9 * f_guess[i]
            })
            .collect();
        last_tol.clone_from(&tol);
        let step_ok = (0..n).all(|i| step.delta[i].abs() <= opts.rtol * x[i].abs() + opts.atol);
        let resid_ok = (0..n).all(|i| f[i].abs() <= tol[i]);
        let undetermined: Vec<String> =
            step.null_states.iter().map(|&i| names[i].clone()).collect();
        if step_ok && (resid_ok || step.null_states.is_empty()) {
            // Take the (tiny) last step when it does not increase the residual.
            let xn: Vec<f64> = x.iter().zip(&step.delta).map(|(a, d)| a + d).collect();
            let mut fnew = vec![0.0; n];
            rhs(&xn, &mut fnew);
            let (x, f) = if fnew.iter().all(|v| v.is_finite())
                && merit(&fnew, &step.row_scale) <= merit(&f, &step.row_scale)
            {
                (xn, fnew)
            } else {
                (x, f)
            };
            return Ok(SteadyState {
                x,
                iterations: it,
                residual: f.iter().fold(0.0, |m, v| m.max(v.abs())),
                undetermined,
            });
        }
        if step_ok {
            let k = worst(&f, &tol);
            return Err(AnalysisError::NoEquilibrium {
                state: names[k].clone(),
                residual: f[k],
                undetermined,
            });
        }
        // Backtracking line search on the equilibrated residual.
        let m0 = merit(&f, &step.row_scale);
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..30 {
            let xn: Vec<f64> = x
                .iter()
                .zip(&step.delta)
                .map(|(a, d)| a + lambda * d)
                .collect();
            let mut fnew = vec![0.0; n];
            rhs(&xn, &mut fnew);
            if fnew.iter().all(|v| v.is_finite()) {
                let m1 = merit(&fnew, &step.row_scale);
                if m1 <= (1.0 - 1e-4 * lambda) * m0 || m0 == 0.0 {
                    accepted = Some((xn, fnew));
                    break;
                }
            }
            lambda *= 0.5;
        }
        match accepted {
            Some((xn, fnew)) => {
                x = xn;
                f = fnew;
            }
            None => {
                let k = worst(&f, &tol);
                let hint = if step.null_states.is_empty() {
                    "; the line search found no decrease along the Newton direction (try another guess)".to_string()
                } else {
                    format!(
                        "; the Jacobian is singular in {} (try another guess)",
                        undetermined.join(", ")
                    )
                };
                return Err(AnalysisError::SteadyStateNotFound {
                    iterations: it + 1,
                    residual: f[k].abs(),
                    state: names[k].clone(),
                    hint,
                });
            }
        }
    }
    let k = worst(&f, &last_tol);
    Err(AnalysisError::SteadyStateNotFound {
        iterations: opts.max_iterations,
        residual: f[k].abs(),
        state: names[k].clone(),
        hint: String::new(),
    })
}

fn merit(f: &[f64], row_scale: &[f64]) -> f64 {
    f.iter()
        .zip(row_scale)
        .map(|(v, r)| (v * r) * (v * r))
        .sum::<f64>()
        .sqrt()
}

struct Step {
    delta: Vec<f64>,
    row_scale: Vec<f64>,
    /// States with a large component in a null direction of the Jacobian.
    null_states: Vec<usize>,
}

/// Newton step `J delta = -f` on the equilibrated system `(R J C) y = -R f`, `delta = C y`,
/// by a truncated SVD.
fn newton_step(jac: &[Vec<f64>], f: &[f64], singular_tol: f64) -> Result<Step, AnalysisError> {
    let n = f.len();
    let mut r = vec![1.0; n];
    let mut c = vec![1.0; n];
    for _ in 0..4 {
        for i in 0..n {
            let m = (0..n).fold(0.0f64, |m, j| m.max((jac[i][j] * c[j]).abs()));
            r[i] = if m > 0.0 && m.is_finite() {
                1.0 / m
            } else {
                1.0
            };
        }
        for j in 0..n {
            let m = (0..n).fold(0.0f64, |m, i| m.max((r[i] * jac[i][j]).abs()));
            c[j] = if m > 0.0 && m.is_finite() {
                1.0 / m
            } else {
                1.0
            };
        }
    }
    let js = faer::Mat::<f64>::from_fn(n, n, |i, j| r[i] * jac[i][j] * c[j]);
    let svd = js
        .svd()
        .map_err(|_| AnalysisError::Eigen("the SVD of the Jacobian".into()))?;
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let smax = (0..n).fold(0.0f64, |m, k| m.max(s[k]));
    let thr = singular_tol * smax;
    let mut y = vec![0.0; n];
    let mut null_states = Vec::new();
    for k in 0..n {
        if s[k] > thr && s[k] > 0.0 {
            // y += v_k (u_k . (-R f)) / s_k
            let proj: f64 = (0..n).map(|i| u[(i, k)] * (-r[i] * f[i])).sum();
            let coef = proj / s[k];
            for (j, yj) in y.iter_mut().enumerate() {
                *yj += v[(j, k)] * coef;
            }
        } else {
            for j in 0..n {
                if v[(j, k)].abs() > 0.3 && !null_states.contains(&j) {
                    null_states.push(j);
                }
            }
        }
    }
    null_states.sort_unstable();
    let delta = y.iter().zip(&c).map(|(a, b)| a * b).collect();
    Ok(Step {
        delta,
        row_scale: r,
        null_states,
    })
}
