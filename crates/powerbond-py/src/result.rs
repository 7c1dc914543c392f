//! `SimResult`: the outputs of a run as numpy arrays, made once from the library's rows
//! (one block per table, each output a contiguous row of it: `r["x"]` is a view, not a
//! copy), with units, solver statistics and warnings.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyImportError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A guard-rail warning of a run (a monitor that held, the energy balance); not a
/// failure.
#[pyclass(frozen, module = "powerbond", get_all)]
pub struct Warning {
    /// The monitor's name, or `energy_balance`.
    pub name: String,
    /// What it means.
    pub message: String,
    /// First output instant at which it held (s).
    pub first_t: f64,
    /// Last output instant at which it held (s).
    pub last_t: f64,
    /// Output instants at which it held.
    pub count: usize,
    /// Output instants of the run.
    pub of: usize,
    /// The most extreme value of the quantity while it held.
    pub extreme: f64,
    /// The limit at that instant.
    pub limit: f64,
    /// The line `powerbond simulate` prints (the same as `str()`).
    pub text: String,
}

#[pymethods]
impl Warning {
    fn __str__(&self) -> String {
        self.text.clone()
    }
    fn __repr__(&self) -> String {
        format!("<powerbond.Warning {}: {}>", self.name, self.text)
    }
}

/// The outputs of a simulation.
#[pyclass(frozen, module = "powerbond")]
pub struct SimResult {
    n: usize,
    names: Vec<String>,
    units: Vec<Option<String>>,
    state_names: Vec<String>,
    time: Py<PyArray1<f64>>,
    values: Py<PyArray2<f64>>,
    /// The states per instant, made into an array when first asked for.
    raw_states: Vec<Vec<f64>>,
    states: std::sync::OnceLock<Py<PyArray2<f64>>>,
    stats: powerbond::solve::SolverStats,
    warnings: Vec<Py<Warning>>,
    error: Option<String>,
    method: String,
    model: String,
}

/// A `(rows, cols)` array from `cols` columns of `rows` values, `f(c, r)` the value.
fn block(
    py: Python<'_>,
    rows: usize,
    cols: usize,
    f: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let mut v = Vec::with_capacity(rows * cols);
    for c in 0..rows {
        for r in 0..cols {
            v.push(f(c, r));
        }
    }
    PyArray1::from_vec(py, v).reshape([rows, cols])
}

impl SimResult {
    /// Wrap a library result (`model` names the model in messages).
    pub fn new(py: Python<'_>, r: powerbond::SimResult, model: &str) -> PyResult<SimResult> {
        let n = r.t.len();
        let values = block(py, r.names.len(), n, |k, i| r.rows[i][k])?;
        let mut warnings = Vec::new();
        for w in &r.warnings {
            warnings.push(Py::new(
                py,
                Warning {
                    name: w.name.clone(),
                    message: w.message.clone(),
                    first_t: w.first_t,
                    last_t: w.last_t,
                    count: w.count,
                    of: w.of,
                    extreme: w.extreme,
                    limit: w.limit,
                    text: w.to_string(),
                },
            )?);
        }
        Ok(SimResult {
            n,
            units: r
                .units
                .iter()
                .map(|u| (!u.is_unknown()).then(|| u.symbol().to_string()))
                .collect(),
            state_names: Vec::new(),
            stats: r.stats.clone(),
            error: r.error.as_ref().map(|e| e.to_string()),
            method: r.method.to_string(),
            names: r.names,
            time: PyArray1::from_vec(py, r.t).unbind(),
            values: values.unbind(),
            raw_states: r.states,
            states: std::sync::OnceLock::new(),
            warnings,
            model: model.to_string(),
        })
    }

    /// With the state names (the rows of `states`).
    pub fn with_states(mut self, names: &[String]) -> SimResult {
        self.state_names = names.to_vec();
        self
    }

    /// The last output instant (s), if any.
    pub fn last_time(&self, py: Python<'_>) -> Option<f64> {
        let n = self.n;
        (n > 0)
            .then(|| self.time.bind(py).get_owned(n - 1))
            .flatten()
    }

    fn index(&self, name: &str) -> PyResult<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no output '{name}' in the result of {} (outputs: time, {})",
                self.model,
                self.names.join(", ")
            ))
        })
    }
}

#[pymethods]
impl SimResult {
    /// Output instants (s), a read-only-by-convention numpy array.
    #[getter]
    fn time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.time.bind(py).clone()
    }

    /// Output names, in the model's order (without `time`).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// All outputs as one `(len(names), len(time))` array: row `k` is output `names[k]`.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.values.bind(py).clone()
    }

    /// The states as a `(len(state_names), len(time))` array (SI units).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if let Some(s) = self.states.get() {
            return Ok(s.bind(py).clone());
        }
        let n_states = self
            .raw_states
            .first()
            .map_or(self.state_names.len(), Vec::len);
        let made = block(py, n_states, self.n, |k, i| self.raw_states[i][k])?.unbind();
        let s = self.states.get_or_init(|| made);
        Ok(s.bind(py).clone())
    }

    /// State names (the rows of `states`; empty for an experiment's result, whose states
    /// the experiment runner does not name).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.state_names.clone()
    }

    /// The unit of each output (`time` too): a symbol such as `"m"` or `"Pa"`, `""` for
    /// a dimensionless output, `None` where the unit cannot be inferred.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("time", "s")?;
        for (n, u) in self.names.iter().zip(&self.units) {
            d.set_item(n, u.clone())?;
        }
        Ok(d)
    }

    /// Solver statistics: steps, rejected_steps, rhs_evals, jac_evals,
    /// lu_factorizations, events, restarts; `text` is the line of `simulate --stats`.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.stats;
        let d = PyDict::new(py);
        d.set_item("steps", s.steps)?;
        d.set_item("rejected_steps", s.rejected_steps)?;
        d.set_item("rhs_evals", s.rhs_evals)?;
        d.set_item("jac_evals", s.jac_evals)?;
        d.set_item("lu_factorizations", s.lu_factorizations)?;
        d.set_item("events", s.events)?;
        d.set_item("restarts", s.restarts)?;
        d.set_item("text", self.stats.to_string())?;
        Ok(d)
    }

    /// Guard-rail warnings of the run (`powerbond.Warning`), as `simulate` prints them.
    #[getter]
    fn warnings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.warnings.iter().map(|w| w.clone_ref(py)))
    }

    /// What stopped the run early (`None` when it reached the end time).
    #[getter]
    fn error(&self) -> Option<String> {
        self.error.clone()
    }

    /// True when the run reached its end time.
    #[getter]
    fn ok(&self) -> bool {
        self.error.is_none()
    }

    /// The integration method used (what `auto` chose).
    #[getter]
    fn method(&self) -> String {
        self.method.clone()
    }

    /// The output `name` (or `"time"`) as a numpy view into `values` (no copy).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        if name == "time" {
            return Ok(self.time.bind(py).clone().into_any());
        }
        let k = self.index(name)?;
        self.values.bind(py).as_any().get_item(k)
    }

    fn __contains__(&self, name: &str) -> bool {
        name == "time" || self.names.iter().any(|n| n == name)
    }

    /// `time` and the output names.
    fn keys(&self) -> Vec<String> {
        let mut v = vec!["time".to_string()];
        v.extend(self.names.iter().cloned());
        v
    }

    fn __len__(&self) -> usize {
        self.n
    }

    /// The value of an output at the last instant.
    fn last(&self, py: Python<'_>, name: &str) -> PyResult<f64> {
        let k = self.index(name)?;
        let n = self.n;
        if n == 0 {
            return Err(PyKeyError::new_err("the result has no rows"));
        }
        self.values
            .bind(py)
            .get_owned([k, n - 1])
            .ok_or_else(|| PyKeyError::new_err("out of range"))
    }

    /// A pandas DataFrame: a `time` column and one column per output; the units are in
    /// `df.attrs["units"]`. Needs pandas (`pip install pandas`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py
            .import("pandas")
            .map_err(|_| PyImportError::new_err("to_pandas() needs pandas: pip install pandas"))?;
        let data = PyDict::new(py);
        data.set_item("time", self.time.bind(py))?;
        let values = self.values.bind(py);
        for (k, n) in self.names.iter().enumerate() {
            data.set_item(n, values.as_any().get_item(k)?)?;
        }
        let df = pd.getattr("DataFrame")?.call1((data,))?;
        df.getattr("attrs")?.set_item("units", self.units(py)?)?;
        Ok(df)
    }

    fn __repr__(&self) -> String {
        format!(
            "<powerbond.SimResult of {}: {} instants, outputs {}{}>",
            self.model,
            self.n,
            self.names.join(", "),
            match &self.error {
                Some(e) => format!("; stopped early: {e}"),
                None => String::new(),
            }
        )
    }
}
