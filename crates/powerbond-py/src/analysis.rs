//! Linearisation (`LinearModel`), frequency responses (`Bode`) and step/tracking metrics,
//! as `powerbond linearize`, `bode` and `metrics` compute them.

use crate::convert;
use crate::errors::lib_error;
use crate::model::{compile, Model};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use powerbond::analysis::{self, AnalysisError, OperatingPointRequest};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn matrix<'py>(
    py: Python<'py>,
    m: &[Vec<f64>],
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = m.len();
    let mut v = Vec::with_capacity(rows * cols);
    for r in m {
        v.extend_from_slice(r);
    }
    PyArray1::from_vec(py, v).reshape([rows, cols])
}

fn complex_array<'py>(
    py: Python<'py>,
    v: &[num_complex::Complex64],
) -> Bound<'py, PyArray1<num_complex::Complex64>> {
    PyArray1::from_slice(py, v)
}

/// An analysis error as a Python exception: a bad request is a `ValueError`, a failed
/// analysis an `AnalysisError`.
pub fn analysis_error(py: Python<'_>, e: AnalysisError) -> PyErr {
    lib_error(py, powerbond::Error::Analysis(e))
}

/// A linear state-space model `dx' = A dx + B du`, `dy = C dx + D du` about an operating
/// point; matrices as numpy arrays, rows and columns named by `state_names`,
/// `input_names`, `output_names` (SI units).
#[pyclass(frozen, module = "powerbond")]
pub struct LinearModel {
    lm: analysis::LinearModel,
    /// How the operating point was found (Newton iterations, held states, warnings).
    #[pyo3(get)]
    notes: Vec<String>,
    /// What the operating point is ("the initial state", "a steady state", ...).
    #[pyo3(get)]
    operating_point: String,
}

#[pymethods]
impl LinearModel {
    /// State matrix (n x n, 1/s for like states).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.lm.a, self.lm.state_names.len())
    }
    /// Input matrix (n x m).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.lm.b, self.lm.input_names.len())
    }
    /// Output matrix (p x n).
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.lm.c, self.lm.state_names.len())
    }
    /// Feedthrough matrix (p x m).
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.lm.d, self.lm.input_names.len())
    }
    /// State names (rows of A and B, columns of A and C).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.lm.state_names.clone()
    }
    /// Input names (columns of B and D).
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.lm.input_names.clone()
    }
    /// Output names (rows of C and D).
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.lm.output_names.clone()
    }
    /// The operating point's state.
    #[getter]
    fn x_op<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.lm.x_op)
    }
    /// The operating point's time (s).
    #[getter]
    fn t_op(&self) -> f64 {
        self.lm.t_op
    }
    /// The inputs at the operating point.
    #[getter]
    fn u_op<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.lm.u_op)
    }
    /// The outputs at the operating point.
    #[getter]
    fn y_op<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.lm.y_op)
    }
    /// dx/dt at the operating point (zero at a steady state).
    #[getter]
    fn dx_op<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.lm.dx_op)
    }
    /// The poles (eigenvalues of A, rad/s) as a complex numpy array.
    fn poles<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray1<num_complex::Complex64>>> {
        let p = analysis::poles(&self.lm).map_err(|e| analysis_error(py, e))?;
        Ok(complex_array(py, &p))
    }
    /// The four matrices as pandas DataFrames with named rows and columns:
    /// `{"A": ..., "B": ..., "C": ..., "D": ...}`. Needs pandas.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pd = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err("to_pandas() needs pandas: pip install pandas")
        })?;
        let d = PyDict::new(py);
        let (s, i, o) = (
            &self.lm.state_names,
            &self.lm.input_names,
            &self.lm.output_names,
        );
        for (name, m, rows, cols) in [
            ("A", self.a(py)?, s, s),
            ("B", self.b(py)?, s, i),
            ("C", self.c(py)?, o, s),
            ("D", self.d(py)?, o, i),
        ] {
            let kw = PyDict::new(py);
            kw.set_item("index", rows.clone())?;
            kw.set_item("columns", cols.clone())?;
            d.set_item(name, pd.getattr("DataFrame")?.call((m,), Some(&kw))?)?;
        }
        Ok(d)
    }
    /// The model as a MATLAB script (`powerbond linearize --format matlab`).
    fn to_matlab(&self) -> String {
        self.lm.to_matlab()
    }
    fn __repr__(&self) -> String {
        format!(
            "<powerbond.LinearModel {} states, inputs {}, outputs {} about {}>",
            self.lm.state_names.len(),
            self.lm.input_names.join(", "),
            self.lm.output_names.join(", "),
            self.operating_point
        )
    }
}

/// A frequency response on a logarithmic grid with its figures (`powerbond bode`).
#[pyclass(frozen, module = "powerbond")]
pub struct Bode {
    fr: analysis::FrequencyResponse,
    lm: Option<analysis::LinearModel>,
    /// The input name.
    #[pyo3(get)]
    input: String,
    /// The output name (`"L"` for a loop transfer function).
    #[pyo3(get)]
    output: String,
}

fn opt_dict<'py>(py: Python<'py>, items: &[(&str, Option<f64>)]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in items {
        d.set_item(*k, *v)?;
    }
    Ok(d)
}

impl Bode {
    /// A response without its linear model (an experiment's).
    pub fn from_response(fr: analysis::FrequencyResponse) -> Bode {
        Bode {
            input: fr.input.clone(),
            output: fr.output.clone(),
            fr,
            lm: None,
        }
    }
}

#[pymethods]
impl Bode {
    /// Grid frequencies (Hz).
    #[getter]
    fn frequency_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.fr.frequency_hz)
    }
    /// 20 log10 |H| (dB).
    #[getter]
    fn magnitude_db<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.fr.magnitude_db)
    }
    /// |H| (output units per input unit).
    #[getter]
    fn magnitude<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.fr.magnitude())
    }
    /// Phase (deg), unwrapped along the grid.
    #[getter]
    fn phase_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.fr.phase_deg)
    }
    /// H(j 2 pi f) as a complex array.
    #[getter]
    fn response<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<num_complex::Complex64>> {
        complex_array(py, &self.fr.response)
    }
    /// The peak: `frequency_hz`, `magnitude`, `magnitude_db`, `at_edge`.
    fn peak<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.fr.peak().map_err(|e| analysis_error(py, e))?;
        let d = PyDict::new(py);
        d.set_item("frequency_hz", p.frequency_hz)?;
        d.set_item("magnitude", p.magnitude)?;
        d.set_item("magnitude_db", p.magnitude_db)?;
        d.set_item("at_edge", p.at_edge)?;
        Ok(d)
    }
    /// The -3 dB bandwidth (Hz) relative to the low-frequency gain; `None` when the
    /// magnitude does not fall 3 dB below it on the grid.
    fn bandwidth_hz(&self, py: Python<'_>) -> PyResult<Option<f64>> {
        self.fr.bandwidth_hz().map_err(|e| analysis_error(py, e))
    }
    /// Where the phase first crosses `phase_deg` (Hz), or `None`.
    #[pyo3(signature = (phase_deg = -90.0))]
    fn phase_crossing_hz(&self, py: Python<'_>, phase_deg: f64) -> PyResult<Option<f64>> {
        self.fr
            .phase_crossing_hz(phase_deg)
            .map_err(|e| analysis_error(py, e))
    }
    /// Gain and phase margins (of a loop transfer function): `gain_margin_db`,
    /// `phase_crossover_hz`, `phase_margin_deg`, `gain_crossover_hz` (each `None` when
    /// there is no crossing on the grid).
    fn margins<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.fr.margins().map_err(|e| analysis_error(py, e))?;
        opt_dict(
            py,
            &[
                ("gain_margin_db", m.gain_margin_db),
                ("phase_crossover_hz", m.phase_crossover_hz),
                ("phase_margin_deg", m.phase_margin_deg),
                ("gain_crossover_hz", m.gain_crossover_hz),
            ],
        )
    }
    /// The poles of the linear model (rad/s).
    fn poles<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray1<num_complex::Complex64>>> {
        let Some(lm) = &self.lm else {
            return Err(PyValueError::new_err(
                "the frequency response of an experiment has no linear model; use Model.bode",
            ));
        };
        let p = analysis::poles(lm).map_err(|e| analysis_error(py, e))?;
        Ok(complex_array(py, &p))
    }
    /// The CSV `powerbond bode` writes (frequency_hz,magnitude_db,phase_deg).
    fn to_csv(&self) -> String {
        self.fr.to_csv()
    }
    /// A DataFrame with the columns frequency_hz, magnitude_db, phase_deg. Needs pandas.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err("to_pandas() needs pandas: pip install pandas")
        })?;
        let d = PyDict::new(py);
        d.set_item("frequency_hz", self.frequency_hz(py))?;
        d.set_item("magnitude_db", self.magnitude_db(py))?;
        d.set_item("phase_deg", self.phase_deg(py))?;
        pd.getattr("DataFrame")?.call1((d,))
    }
    fn __len__(&self) -> usize {
        self.fr.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "<powerbond.Bode {} -> {}: {} frequencies>",
            self.input,
            self.output,
            self.fr.len()
        )
    }
}

/// Where to linearise, as the Python arguments give it.
pub struct OpArgs<'py> {
    pub at: Bound<'py, PyAny>,
    pub hold: Option<Bound<'py, PyAny>>,
    pub settle: Option<f64>,
    pub params: Option<Bound<'py, PyDict>>,
}

/// The model (with overrides) compiled with `inputs`, and its operating point.
fn prepare(
    py: Python<'_>,
    m: &Model,
    op: &OpArgs<'_>,
    inputs: Vec<String>,
    outputs: &[String],
) -> PyResult<(powerbond::compile::System, analysis::FoundOperatingPoint)> {
    let set = convert::overrides(op.params.as_ref())?;
    let req = OperatingPointRequest {
        at: convert::operating_point(&op.at)?,
        hold: convert::names("hold", op.hold.as_ref())?,
        settle: op.settle,
    };
    req.validate()
        .map_err(|e| PyValueError::new_err(e.to_string().replace("invalid argument: ", "")))?;
    let done = py.detach(|| {
        let model = m.with_overrides(&set)?;
        let sys = compile(&model, false, inputs)?;
        let outs: Vec<&str> = outputs.iter().map(String::as_str).collect();
        analysis::check_outputs(&sys, &outs)?;
        let found = powerbond::experiment::operating_point(&model, &sys, &req)?;
        Ok((sys, found))
    });
    done.map_err(|e| lib_error(py, e))
}

/// `Model.linearize`.
pub fn linearize(
    py: Python<'_>,
    m: &Model,
    inputs: Vec<String>,
    outputs: Vec<String>,
    op: OpArgs<'_>,
) -> PyResult<LinearModel> {
    if inputs.is_empty() {
        return Err(PyValueError::new_err(
            "inputs: name at least one input (a source, a signal block or a parameter)",
        ));
    }
    let (sys, found) = prepare(py, m, &op, inputs, &outputs)?;
    let outs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let (notes, operating_point) = (found.notes.clone(), found.what.clone());
    let lm = py
        .detach(move || analysis::linearize(&sys, found.t, &found.x, &outs))
        .map_err(|e| analysis_error(py, e))?;
    Ok(LinearModel {
        lm,
        notes,
        operating_point,
    })
}

/// The frequency grid of `Model.bode`.
pub struct Grid {
    pub f_min: f64,
    pub f_max: f64,
    pub points: usize,
}

/// `Model.bode`.
#[allow(clippy::too_many_arguments)]
pub fn bode(
    py: Python<'_>,
    m: &Model,
    input: String,
    output: String,
    rates: Vec<String>,
    loop_: bool,
    grid: Grid,
    op: OpArgs<'_>,
) -> PyResult<Bode> {
    if !(grid.f_min.is_finite()
        && grid.f_max.is_finite()
        && grid.f_min > 0.0
        && grid.f_max > grid.f_min)
    {
        return Err(PyValueError::new_err(format!(
            "f_min {} and f_max {}: need 0 < f_min < f_max (Hz)",
            grid.f_min, grid.f_max
        )));
    }
    if grid.points < 2 {
        return Err(PyValueError::new_err(format!(
            "points {}: at least 2 are needed",
            grid.points
        )));
    }
    let mut inputs = vec![input.clone()];
    inputs.extend(rates.iter().cloned());
    let (sys, found) = prepare(py, m, &op, inputs, std::slice::from_ref(&output))?;
    let req = analysis::FrequencyRequest {
        input: input.clone(),
        output,
        rates,
        response: if loop_ {
            analysis::Response::Loop
        } else {
            analysis::Response::Direct
        },
        f_min: grid.f_min,
        f_max: grid.f_max,
        points: grid.points,
    };
    let fa = py
        .detach(move || analysis::frequency_response(&sys, found.t, &found.x, &req))
        .map_err(|e| analysis_error(py, e))?;
    Ok(Bode {
        fr: fa.response,
        lm: Some(fa.model),
        input,
        output: fa.output,
    })
}

/// Step-response and tracking metrics of `signal` against `time` (as `powerbond
/// metrics`): over the window [`t_from`, `t_to`] (default: the whole signal), the step
/// at `t_step` (default: the window's start). Returns a dict: initial, final_value,
/// step, t10, t90, rise_time, settling_time_2, settling_time_5, overshoot_percent,
/// peak_value, peak_time (times in s from the step, `None` when not reached), and with
/// a `reference` steady_state_error and tracking_rms, tracking_mean, tracking_max_abs,
/// tracking_time_of_max.
#[pyfunction]
#[pyo3(signature = (time, signal, reference = None, t_from = None, t_to = None, t_step = None))]
pub fn metrics<'py>(
    py: Python<'py>,
    time: &Bound<'py, PyAny>,
    signal: &Bound<'py, PyAny>,
    reference: Option<&Bound<'py, PyAny>>,
    t_from: Option<f64>,
    t_to: Option<f64>,
    t_step: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = convert::floats("time", time)?;
    let y = convert::floats("signal", signal)?;
    let r = match reference {
        Some(r) if !r.is_none() => Some(convert::floats("reference", r)?),
        _ => None,
    };
    for (what, v) in [
        ("signal", Some(y.len())),
        ("reference", r.as_ref().map(Vec::len)),
    ] {
        if let Some(n) = v {
            if n != t.len() {
                return Err(PyValueError::new_err(format!(
                    "{what} has {n} values but time has {}",
                    t.len()
                )));
            }
        }
    }
    if t.len() < 2 {
        return Err(PyValueError::new_err(
            "time: at least two instants are needed",
        ));
    }
    if let Some(k) = t.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!("time[{k}] is not finite")));
    }
    if let Some(k) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(PyValueError::new_err(format!(
            "time[{}] = {} is before time[{k}] = {}",
            k + 1,
            t[k + 1],
            t[k]
        )));
    }
    let (t0, t1) = (t[0], t[t.len() - 1]);
    if t1 <= t0 {
        return Err(PyValueError::new_err(format!(
            "the samples span no time (all at t = {t0} s)"
        )));
    }
    for (what, v) in [("t_from", t_from), ("t_to", t_to), ("t_step", t_step)] {
        if let Some(v) = v {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "{what} {v}: must be a finite time in s"
                )));
            }
        }
    }
    let from = t_from.unwrap_or(t0);
    let to = t_to.unwrap_or(t1);
    if !(from >= t0 && to <= t1 && from < to) {
        return Err(PyValueError::new_err(format!(
            "the window [{from}, {to}] s must be non-empty and inside the time span [{t0}, {t1}] s"
        )));
    }
    if let Some(ts) = t_step {
        if !(ts >= from && ts < to) {
            return Err(PyValueError::new_err(format!(
                "t_step {ts}: the step time must lie in the window [{from}, {to}) s"
            )));
        }
    }
    let mut sigs: Vec<&[f64]> = vec![&y];
    if let Some(r) = &r {
        sigs.push(r);
    }
    let (tw, sw) = analysis::table::window(&t, &sigs, from, to);
    let rw = sw.get(1).map(Vec::as_slice);
    let opts = analysis::StepOptions {
        t_step: Some(t_step.unwrap_or(from)),
        ..Default::default()
    };
    let m = analysis::step_metrics(&tw, &sw[0], rw, &opts).map_err(|e| analysis_error(py, e))?;
    let d = PyDict::new(py);
    d.set_item("initial", m.initial)?;
    d.set_item("final_value", m.final_value)?;
    d.set_item("step", m.step)?;
    d.set_item("t10", m.t10)?;
    d.set_item("t90", m.t90)?;
    d.set_item("rise_time", m.rise_time)?;
    d.set_item("settling_time_2", m.settling_time_2)?;
    d.set_item("settling_time_5", m.settling_time_5)?;
    d.set_item("overshoot_percent", m.overshoot_percent)?;
    d.set_item("peak_value", m.peak_value)?;
    d.set_item("peak_time", m.peak_time)?;
    if let Some(r) = rw {
        d.set_item("steady_state_error", m.steady_state_error)?;
        let te = analysis::tracking_error(&tw, &sw[0], r, from, to)
            .map_err(|e| analysis_error(py, e))?;
        d.set_item("tracking_rms", te.rms)?;
        d.set_item("tracking_mean", te.mean)?;
        d.set_item("tracking_max_abs", te.max_abs)?;
        d.set_item("tracking_time_of_max", te.time_of_max)?;
    }
    Ok(d)
}
