//! Experiments (`run_experiment`, `run_experiments`: `powerbond run`) and sweeps
//! (`sweep`: `powerbond sweep`), with the acceptance checks and the sweep table.

use crate::errors::{lib_error, model_error, model_error_of, simulation_error, type_error};
use crate::result::SimResult;
use numpy::PyArray1;
use powerbond::experiment::{Experiment, FileSource};
use pyo3::exceptions::{PyImportError, PyKeyError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One checked acceptance bound.
#[pyclass(frozen, module = "powerbond", get_all)]
pub struct Check {
    /// Scenario (experiment) name.
    pub scenario: String,
    /// Metric and signal, e.g. `overshoot_percent(x)`.
    pub metric: String,
    /// Measured value (NaN when it could not be computed).
    pub value: f64,
    /// The bound as text.
    pub bound: String,
    /// Whether it holds.
    pub passed: bool,
    /// Why it could not be computed, if so.
    pub note: String,
}

#[pymethods]
impl Check {
    fn __repr__(&self) -> String {
        format!(
            "<powerbond.Check {} {} = {} ({}): {}>",
            self.scenario,
            self.metric,
            self.value,
            self.bound,
            if self.passed { "PASS" } else { "FAIL" }
        )
    }
}

/// The outcome of an experiment: the simulation (time experiments) or the frequency
/// response (frequency experiments) and the acceptance checks.
#[pyclass(frozen, module = "powerbond")]
pub struct ExperimentResult {
    /// The experiment's name.
    #[pyo3(get)]
    name: String,
    /// `"time"` or `"frequency"`.
    #[pyo3(get)]
    kind: String,
    /// The experiment file.
    #[pyo3(get)]
    file: String,
    /// The simulation with the experiment's columns (time experiments), else `None`.
    #[pyo3(get)]
    result: Option<Py<SimResult>>,
    /// The frequency response (frequency experiments), else `None`.
    #[pyo3(get)]
    frequency: Option<Py<crate::analysis::Bode>>,
    /// The checked acceptance bounds.
    #[pyo3(get)]
    checks: Vec<Py<Check>>,
    /// A failure that stopped the run (the partial result is kept), else `None`.
    #[pyo3(get)]
    error: Option<String>,
    /// Wall time of the run (s).
    #[pyo3(get)]
    seconds: f64,
    summary: String,
    all_pass: bool,
}

#[pymethods]
impl ExperimentResult {
    /// True when the run finished and every acceptance bound held.
    #[getter]
    fn passed(&self) -> bool {
        self.all_pass && self.error.is_none()
    }

    /// The acceptance table: a pandas DataFrame (columns scenario, metric, value, bound,
    /// passed, note) when pandas is installed, else a list of dicts.
    #[getter]
    fn acceptance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows = PyList::empty(py);
        for c in &self.checks {
            let c = c.get();
            let d = PyDict::new(py);
            d.set_item("scenario", &c.scenario)?;
            d.set_item("metric", &c.metric)?;
            d.set_item("value", c.value)?;
            d.set_item("bound", &c.bound)?;
            d.set_item("passed", c.passed)?;
            d.set_item("note", &c.note)?;
            rows.append(d)?;
        }
        match py.import("pandas") {
            Ok(pd) => {
                let kw = PyDict::new(py);
                kw.set_item(
                    "columns",
                    vec!["scenario", "metric", "value", "bound", "passed", "note"],
                )?;
                pd.getattr("DataFrame")?.call((rows,), Some(&kw))
            }
            Err(_) => Ok(rows.into_any()),
        }
    }

    /// The acceptance table as the `summary.csv` that `powerbond run` writes.
    fn summary_csv(&self) -> String {
        self.summary.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "<powerbond.ExperimentResult {} ({}): {} checks, {}>",
            self.name,
            self.kind,
            self.checks.len(),
            match (&self.error, self.all_pass) {
                (Some(e), _) => format!("failed: {e}"),
                (None, true) => "all passed".into(),
                (None, false) => "some bounds failed".into(),
            }
        )
    }
}

/// The parameter overrides of an experiment run, as text.
fn set_of(params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    crate::convert::overrides(params)
}

/// The experiments of a file or a folder, with the folder their models are read from.
fn experiments(py: Python<'_>, path: &Path) -> PyResult<Vec<(Experiment, PathBuf)>> {
    let list = powerbond::experiment::from_path(path).map_err(|e| model_error(py, &e))?;
    Ok(list
        .into_iter()
        .map(|(ex, _)| {
            let dir = Path::new(&ex.file)
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            (ex, dir)
        })
        .collect())
}

fn run_one(
    py: Python<'_>,
    ex: Experiment,
    dir: PathBuf,
    set: &[(String, String)],
    check: bool,
) -> PyResult<Py<ExperimentResult>> {
    let out = py.detach(|| powerbond::experiment::run(&ex, &FileSource { dir }, set));
    let r = out.map_err(|e| model_error_of(py, &e, set))?;
    let name = r.experiment.name.clone();
    let kind = match r.experiment.kind {
        powerbond::experiment::Kind::Time => "time",
        _ => "frequency",
    };
    let summary = powerbond::experiment::summary_csv(&r.checks);
    let all_pass = r.checks.iter().all(|c| c.pass);
    let mut checks = Vec::new();
    for c in &r.checks {
        checks.push(Py::new(
            py,
            Check {
                scenario: c.scenario.clone(),
                metric: c.metric.clone(),
                value: c.value,
                bound: c.bound.clone(),
                passed: c.pass,
                note: c.note.clone(),
            },
        )?);
    }
    let states: Vec<String> = Vec::new();
    let result = match r.sim {
        Some(s) => Some(Py::new(
            py,
            SimResult::new(py, s, &name)?.with_states(&states),
        )?),
        None => None,
    };
    let frequency = match r.freq {
        Some(fr) => Some(Py::new(py, crate::analysis::Bode::from_response(fr))?),
        None => None,
    };
    let error = r.error.clone();
    let out = Py::new(
        py,
        ExperimentResult {
            name: name.clone(),
            kind: kind.into(),
            file: r.experiment.file.clone(),
            result,
            frequency,
            checks,
            error: error.clone(),
            seconds: r.seconds,
            summary,
            all_pass,
        },
    )?;
    if let (Some(e), true) = (error, check) {
        return Err(simulation_error(
            py,
            format!("experiment {name} failed: {e}; the partial result is attached as .result"),
            out.into_any(),
            None,
        ));
    }
    Ok(out)
}

/// Run one experiment file (`powerbond run FILE`): its model read relative to it, the
/// experiment's and `params`' overrides applied. A run that stops early raises
/// `SimulationError` with the `ExperimentResult` as `.result` (unless `check=False`);
/// failed acceptance bounds do not raise: see `.passed` and `.acceptance`.
#[pyfunction]
#[pyo3(signature = (path, params = None, check = true))]
pub fn run_experiment(
    py: Python<'_>,
    path: PathBuf,
    params: Option<&Bound<'_, PyDict>>,
    check: bool,
) -> PyResult<Py<ExperimentResult>> {
    let set = set_of(params)?;
    if path.is_dir() {
        return Err(PyValueError::new_err(format!(
            "{} is a folder: run_experiment runs one experiment file (run_experiments runs a folder)",
            path.display()
        )));
    }
    let mut list = experiments(py, &path)?;
    let Some((ex, dir)) = list.pop() else {
        return Err(PyValueError::new_err(format!(
            "no experiment in {}",
            path.display()
        )));
    };
    run_one(py, ex, dir, &set, check)
}

/// Run every experiment of a folder (or one file), as `powerbond run FOLDER`: a list
/// of `ExperimentResult` in file-name order.
#[pyfunction]
#[pyo3(signature = (path, params = None, check = true))]
pub fn run_experiments(
    py: Python<'_>,
    path: PathBuf,
    params: Option<&Bound<'_, PyDict>>,
    check: bool,
) -> PyResult<Vec<Py<ExperimentResult>>> {
    let set = set_of(params)?;
    let mut out = Vec::new();
    for (ex, dir) in experiments(py, &path)? {
        out.push(run_one(py, ex, dir, &set, check)?);
    }
    Ok(out)
}

/// The table of a sweep (`sweep.csv` of `powerbond sweep`): one row per run.
#[pyclass(frozen, module = "powerbond")]
pub struct SweepResult {
    /// The table's text, as `powerbond sweep` writes it.
    #[pyo3(get)]
    table: String,
    /// The sweep id (a hash of what defines the runs).
    #[pyo3(get)]
    id: String,
    /// The varied parameters.
    #[pyo3(get)]
    params: Vec<String>,
    /// The SI unit of each varied parameter.
    #[pyo3(get)]
    units: Vec<String>,
    /// The metric columns.
    #[pyo3(get)]
    metrics: Vec<String>,
    /// Runs done.
    #[pyo3(get)]
    runs: usize,
    /// Runs that failed.
    #[pyo3(get)]
    failed: usize,
    /// Runs in which every acceptance bound held.
    #[pyo3(get)]
    passed: usize,
    /// The table's column names.
    #[pyo3(get)]
    columns: Vec<String>,
    parsed: powerbond::sweep::table::Table,
}

#[pymethods]
impl SweepResult {
    /// A column of the table as a numpy array (NaN where a run has no value).
    fn column<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !self.columns.iter().any(|c| c == name) {
            return Err(PyKeyError::new_err(format!(
                "no column '{name}' in the sweep table (columns: {})",
                self.columns.join(", ")
            )));
        }
        Ok(PyArray1::from_vec(py, self.parsed.column(name)))
    }

    /// The table as a DataFrame (`pandas.read_csv(..., comment="#")`). Needs pandas.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py
            .import("pandas")
            .map_err(|_| PyImportError::new_err("to_pandas() needs pandas: pip install pandas"))?;
        let io = py
            .import("io")?
            .getattr("StringIO")?
            .call1((self.table.clone(),))?;
        let kw = PyDict::new(py);
        kw.set_item("comment", "#")?;
        pd.getattr("read_csv")?.call((io,), Some(&kw))
    }

    /// Write the table to `path`.
    fn write(&self, path: PathBuf) -> PyResult<()> {
        std::fs::write(&path, &self.table)
            .map_err(|e| PyOSError::new_err(format!("writing {}: {e}", path.display())))
    }

    fn __len__(&self) -> usize {
        self.runs
    }

    fn __repr__(&self) -> String {
        format!(
            "<powerbond.SweepResult {}: {} runs, {} failed, all bounds held in {}>",
            self.id, self.runs, self.failed, self.passed
        )
    }
}

/// The `--vary` specs of `vary`: a dict name -> "START:STOP:COUNT", "V1,V2,...", a list
/// of values, or "~normal(MEAN,SD)" (and uniform, lognormal); or a list of whole specs.
fn vary_specs(vary: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let value = |name: &str, v: &Bound<'_, PyAny>| -> PyResult<String> {
        if let Ok(s) = v.cast::<PyString>() {
            let s = s.to_cow()?.trim().to_string();
            return Ok(if s.starts_with('~') {
                format!("{name}{s}")
            } else {
                format!("{name}={s}")
            });
        }
        let vals: Vec<Bound<'_, PyAny>> = v
            .try_iter()
            .map_err(|_| {
                type_error(
                    &format!("vary['{name}']"),
                    "a string or a list of values",
                    v,
                )
            })?
            .collect::<PyResult<_>>()?;
        let mut texts = Vec::new();
        for x in &vals {
            texts.push(crate::convert::value_text(name, x)?);
        }
        if texts.is_empty() {
            return Err(PyValueError::new_err(format!("vary['{name}']: no values")));
        }
        Ok(format!("{name}={}", texts.join(",")))
    };
    if let Ok(d) = vary.cast::<PyDict>() {
        let mut out = Vec::new();
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| type_error("vary key", "a parameter name (str)", &k))?;
            out.push(value(&name, &v)?);
        }
        return Ok(out);
    }
    if let Ok(s) = vary.cast::<PyString>() {
        return Ok(vec![s.to_cow()?.to_string()]);
    }
    vary.extract::<Vec<String>>().map_err(|_| {
        type_error(
            "vary",
            "a dict name -> values, or a list of specs such as \"b=4,8,16\"",
            vary,
        )
    })
}

/// Run an experiment over a grid or a Monte Carlo sample of parameters
/// (`powerbond sweep`), in parallel on `jobs` threads; `progress(done, of, failed)` is
/// called after each run. Returns a `SweepResult`; failed runs raise `SimulationError`
/// with the `SweepResult` attached (rows with status `failed`) unless `check=False`.
#[pyfunction]
#[pyo3(signature = (experiment, vary, samples = None, seed = 0, jobs = None, params = None, progress = None, check = true))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    experiment: PathBuf,
    vary: &Bound<'_, PyAny>,
    samples: Option<usize>,
    seed: u64,
    jobs: Option<usize>,
    params: Option<&Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
    check: bool,
) -> PyResult<Py<SweepResult>> {
    let vary = vary_specs(vary)?;
    if vary.is_empty() {
        return Err(PyValueError::new_err("vary: name at least one parameter"));
    }
    let set = set_of(params)?;
    if jobs == Some(0) {
        return Err(PyValueError::new_err("jobs must be at least 1"));
    }
    if experiment.is_dir() {
        return Err(PyValueError::new_err(format!(
            "{} is a folder: a sweep runs one experiment file",
            experiment.display()
        )));
    }
    let mut list = experiments(py, &experiment)?;
    let Some((ex, dir)) = list.pop() else {
        return Err(PyValueError::new_err(format!(
            "no experiment in {}",
            experiment.display()
        )));
    };
    let text = std::fs::read(&experiment)
        .map_err(|e| PyOSError::new_err(format!("reading {}: {e}", experiment.display())))?;
    let text = String::from_utf8_lossy(&text).into_owned();
    let callback_error: Mutex<Option<PyErr>> = Mutex::new(None);
    let outcome = py.detach(|| {
        let source = FileSource { dir };
        let sw = powerbond::sweep::Sweep::new(powerbond::sweep::SweepSpec {
            experiment_path: experiment.display().to_string(),
            vary: vary.clone(),
            set: set.clone(),
            samples,
            seed,
            shard: None,
            ..powerbond::sweep::SweepSpec::new(&ex, &source, &text)
        })?;
        let opts = powerbond::sweep::SweepRunOptions {
            jobs,
            runs_dir: None,
            cancel: None,
        };
        let out = sw.run(&opts, &mut |p| {
            if let Some(cb) = &progress {
                Python::attach(|py| {
                    if let Err(e) = cb.call1(py, (p.done, p.of, p.failed)) {
                        let mut slot = callback_error.lock().unwrap_or_else(|p| p.into_inner());
                        slot.get_or_insert(e);
                    }
                });
            }
        })?;
        Ok::<_, powerbond::sweep::SweepError>((sw, out))
    });
    let (sw, out) = outcome.map_err(|e| match e {
        powerbond::sweep::SweepError::Model(m) => model_error_of(py, &m, &set),
        e => lib_error(py, powerbond::Error::Sweep(e)),
    })?;
    if let Some(e) = callback_error
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
    {
        return Err(e);
    }
    let parsed = powerbond::sweep::table::Table::parse(&out.table, Path::new("sweep.csv"))
        .map_err(|e| lib_error(py, powerbond::Error::Sweep(e)))?;
    let res = Py::new(
        py,
        SweepResult {
            table: out.table,
            id: sw.id.clone(),
            params: sw.params.clone(),
            units: sw.units.clone(),
            metrics: sw.metrics.clone(),
            runs: out.rows,
            failed: out.failed,
            passed: out.passed,
            columns: parsed.columns.clone(),
            parsed,
        },
    )?;
    if out.failed > 0 && check {
        return Err(simulation_error(
            py,
            format!(
                "{} of {} runs failed (see the status and message columns of .result.table)",
                out.failed, out.rows
            ),
            res.into_any(),
            None,
        ));
    }
    Ok(res)
}
