//! `Model` (a validated model with its compiled system), `Compiled` (a system re-run
//! with new parameter values without recompiling), `Parameter`, `Causality`.

use crate::convert::{self, SimArgs};
use crate::errors::{lib_error, model_error, simulation_error};
use crate::result::SimResult;
use powerbond::compile::{CompileOptions, System};
use powerbond::graph::Model as LibModel;
use powerbond::model::ModelSpec;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex, MutexGuard};

/// A parameter of a model: its SI value, the unit it was written with, its description.
#[pyclass(frozen, module = "powerbond", get_all)]
pub struct Parameter {
    /// Name (`valve.Q_N` for a component's parameter).
    pub name: String,
    /// Value in coherent SI units (for a derived parameter, its value from the formula).
    pub value: f64,
    /// The unit as written in the model (`None` for a plain number or an expression).
    pub unit: Option<String>,
    /// The SI unit of `value` (`"-"` when dimensionless or unknown).
    pub si_unit: String,
    /// Description from the model file.
    pub description: String,
    /// True when the parameter is a formula in other parameters.
    pub derived: bool,
}

#[pymethods]
impl Parameter {
    fn __repr__(&self) -> String {
        format!(
            "<powerbond.Parameter {} = {} {}{}>",
            self.name,
            self.value,
            self.si_unit,
            if self.derived { " (derived)" } else { "" }
        )
    }
}

/// The causal stroke of one bond.
#[pyclass(frozen, module = "powerbond", get_all)]
pub struct Stroke {
    /// Bond name.
    pub bond: String,
    /// The element power flows from.
    pub from_: String,
    /// The element power flows to.
    pub to: String,
    /// The element at the stroke end (the one that receives the effort).
    pub stroke_at: String,
    /// The element that sets the effort.
    pub effort_by: String,
}

#[pymethods]
impl Stroke {
    fn __repr__(&self) -> String {
        format!(
            "<powerbond.Stroke {}: {} -> {}, stroke at {}>",
            self.bond, self.from_, self.to, self.stroke_at
        )
    }
}

/// An algebraic loop, or storage in derivative causality, that compilation resolved.
#[pyclass(frozen, module = "powerbond", get_all)]
pub struct Loop {
    /// Elements on the loop.
    pub elements: Vec<String>,
    /// The unknowns solved for.
    pub unknowns: Vec<String>,
    /// True for the equations of storage elements in derivative causality.
    pub derivative: bool,
    /// True when the loop is nonlinear and solved by Newton at each evaluation.
    pub newton: bool,
}

/// What causality assignment decided; `str()` is the text of `powerbond causality`.
#[pyclass(frozen, module = "powerbond", get_all)]
pub struct Causality {
    /// Every bond's stroke.
    pub strokes: Vec<Py<Stroke>>,
    /// Storage elements in integral causality (each a state).
    pub integral: Vec<String>,
    /// Storage elements in derivative causality (eliminated).
    pub derivative: Vec<String>,
    /// Resistors whose causality was a free choice.
    pub arbitrary: Vec<String>,
    /// Loops resolved by compilation.
    pub loops: Vec<Py<Loop>>,
    /// The assignment procedure step by step.
    pub steps: Vec<String>,
    /// The report as `powerbond causality` prints it (the same as `str()`).
    pub text: String,
}

#[pymethods]
impl Causality {
    fn __str__(&self) -> String {
        self.text.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "<powerbond.Causality: {} bonds, integral {}, derivative {}>",
            self.strokes.len(),
            list(&self.integral),
            list(&self.derivative)
        )
    }
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

/// A validated model: read from a file or a text, its causality assigned and its state
/// equations derived (so a model that loads also compiles).
#[pyclass(frozen, module = "powerbond")]
pub struct Model {
    pub(crate) spec: ModelSpec,
    pub(crate) model: Arc<LibModel>,
    pub(crate) source: String,
    /// The model compiled without energy columns or inputs, reused by runs without
    /// parameter overrides (a second thread compiles its own while it is busy).
    pub(crate) sys: Mutex<System>,
}

/// Compile `model`, the error placed in it.
pub(crate) fn compile(
    model: &LibModel,
    energy: bool,
    inputs: Vec<String>,
) -> Result<System, powerbond::Error> {
    powerbond::error::compile_placed(
        model,
        &CompileOptions {
            energy,
            inputs,
            ..Default::default()
        },
    )
}

fn lock(m: &Mutex<System>) -> MutexGuard<'_, System> {
    // A panic while holding the lock cannot leave a half-updated system the solver would
    // misread: parameters are set before a run, and a run only reads.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The outcome of a run before it is handed to Python.
pub(crate) struct Run {
    pub result: powerbond::SimResult,
    pub states: Vec<String>,
}

/// Wrap a run: a `SimResult`, or `SimulationError` with the partial result attached
/// when the run stopped early and `check` is set.
pub(crate) fn finish_run(
    py: Python<'_>,
    run: Run,
    name: &str,
    check: bool,
) -> PyResult<Py<SimResult>> {
    let err = run.result.error.clone();
    let kept_index = run.result.t.len();
    let res = SimResult::new(py, run.result, name)?.with_states(&run.states);
    let t_kept = res.last_time(py);
    let res = Py::new(py, res)?;
    if let (Some(e), true) = (err, check) {
        let state = match &e {
            powerbond::solve::SolveError::NonFinite { index, .. } => run
                .states
                .get(*index)
                .map(|n| format!(" (state {index} is {n})"))
                .unwrap_or_default(),
            _ => String::new(),
        };
        let kept = match t_kept {
            Some(t) => {
                format!("the result up to t = {t} s ({kept_index} instants) is attached as .result")
            }
            None => "no output instant was computed".to_string(),
        };
        return Err(simulation_error(
            py,
            format!("simulation of {name} failed: {e}{state}; {kept}"),
            res.into_any(),
            t_kept,
        ));
    }
    Ok(res)
}

/// Read and validate a model from a spec (a file's or a text's), then compile it.
fn from_spec(py: Python<'_>, spec: ModelSpec, source: String) -> PyResult<Model> {
    let built = py.detach(|| {
        let model = powerbond::model::build(&spec).map_err(powerbond::Error::from)?;
        let sys = compile(&model, false, Vec::new())?;
        Ok::<_, powerbond::Error>((model, sys))
    });
    let (model, sys) = built.map_err(|e| lib_error(py, e))?;
    Ok(Model {
        spec,
        model: Arc::new(model),
        source,
        sys: Mutex::new(sys),
    })
}

/// Read, validate and compile the model file `path` (TOML, docs/model-format.md).
#[pyfunction]
pub fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Model> {
    let spec = py
        .detach(|| powerbond::model::read_model_file(&path))
        .map_err(|e| model_error(py, &e))?;
    from_spec(py, spec, path.display().to_string())
}

/// Read, validate and compile a model from its TOML text; `name` stands for the file in
/// messages.
#[pyfunction]
#[pyo3(signature = (text, name = "<string>"))]
pub fn loads(py: Python<'_>, text: &str, name: &str) -> PyResult<Model> {
    let spec = powerbond::model::read_model_str(name, text).map_err(|e| model_error(py, &e))?;
    from_spec(py, spec, name.to_string())
}

impl Model {
    /// The model with parameter overrides applied (validated like the file).
    pub(crate) fn with_overrides(
        &self,
        set: &[(String, String)],
    ) -> Result<Arc<LibModel>, powerbond::Error> {
        if set.is_empty() {
            return Ok(self.model.clone());
        }
        let mut spec = self.spec.clone();
        for (k, v) in set {
            spec.set(k, v);
        }
        Ok(Arc::new(powerbond::model::build(&spec)?))
    }

    /// Run `f` on the model's compiled system, or on a fresh one when another thread is
    /// using it.
    fn with_system<R>(
        &self,
        f: impl FnOnce(&System) -> Result<R, powerbond::Error>,
    ) -> Result<R, powerbond::Error> {
        match self.sys.try_lock() {
            Ok(g) => f(&g),
            Err(std::sync::TryLockError::Poisoned(p)) => f(&p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => {
                let sys = compile(&self.model, false, Vec::new())?;
                f(&sys)
            }
        }
    }
}

#[pymethods]
impl Model {
    /// The model's name (`[model] name`).
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// The model's description.
    #[getter]
    fn description(&self) -> String {
        self.model.description.clone()
    }

    /// The file the model was read from (or the name given to `loads`).
    #[getter]
    fn file(&self) -> String {
        self.source.clone()
    }

    /// The parameters (after component expansion), name -> `Parameter`, in the model's
    /// order.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in &self.model.params {
            d.set_item(
                &p.name,
                Parameter {
                    name: p.name.clone(),
                    value: p.value,
                    unit: p.unit.clone(),
                    si_unit: powerbond::sweep::si_unit(p.dim),
                    description: p.description.clone(),
                    derived: p.derived.is_some(),
                },
            )?;
        }
        Ok(d)
    }

    /// The state names (storage elements in integral causality and signal states).
    #[getter]
    fn states(&self) -> Vec<String> {
        lock(&self.sys).state_names().to_vec()
    }

    /// The initial state (SI units), parallel to `states`.
    #[getter]
    fn x0(&self) -> Vec<f64> {
        lock(&self.sys).x0().to_vec()
    }

    /// The output names (the model's `[outputs]`).
    #[getter]
    fn outputs(&self) -> Vec<String> {
        lock(&self.sys).output_names().to_vec()
    }

    /// The unit of each output: a symbol, `""` when dimensionless, `None` when unknown.
    #[getter]
    fn output_units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sys = lock(&self.sys);
        let d = PyDict::new(py);
        for (n, u) in sys.output_names().iter().zip(sys.output_units()) {
            d.set_item(n, (!u.is_unknown()).then(|| u.symbol().to_string()))?;
        }
        Ok(d)
    }

    /// The causal strokes and what causality decided (`powerbond causality`).
    fn causality(&self) -> PyResult<Causality> {
        Python::attach(|py| {
            let sys = lock(&self.sys);
            let r = &sys.report;
            let mut strokes = Vec::new();
            for s in &r.strokes {
                strokes.push(Py::new(
                    py,
                    Stroke {
                        bond: s.bond.clone(),
                        from_: s.from.clone(),
                        to: s.to.clone(),
                        stroke_at: s.stroke_at.clone(),
                        effort_by: s.effort_by.clone(),
                    },
                )?);
            }
            let mut loops = Vec::new();
            for l in &r.loops {
                loops.push(Py::new(
                    py,
                    Loop {
                        elements: l.elements.clone(),
                        unknowns: l.unknowns.clone(),
                        derivative: l.derivative,
                        newton: l.newton,
                    },
                )?);
            }
            Ok(Causality {
                strokes,
                integral: r.integral.clone(),
                derivative: r.derivative.clone(),
                arbitrary: r.arbitrary.clone(),
                loops,
                steps: r.steps.clone(),
                text: r.text(false),
            })
        })
    }

    /// The state equations as text, or as LaTeX with `latex=True` (`powerbond
    /// equations`).
    #[pyo3(signature = (latex = false))]
    fn equations(&self, latex: bool) -> String {
        let sys = lock(&self.sys);
        if latex {
            sys.equations_latex()
        } else {
            sys.equations_text()
        }
    }

    /// The bond graph drawn as SVG text (or Graphviz DOT with `format="dot"`), with power
    /// half-arrows, causal strokes and derivative causality and algebraic loops marked:
    /// `level` "flat" (every element) or "components" (one node per component),
    /// `direction` "lr" or "tb" (`powerbond diagram`).
    #[pyo3(signature = (level = "flat", direction = "lr", format = "svg"))]
    fn diagram(&self, level: &str, direction: &str, format: &str) -> PyResult<String> {
        use powerbond::diagram as d;
        let bad = |e: d::ParseOptionError| PyValueError::new_err(e.to_string());
        let level: d::Level = level.parse().map_err(bad)?;
        let direction: d::Direction = direction.parse().map_err(bad)?;
        let format: d::Format = format.parse().map_err(bad)?;
        let sys = lock(&self.sys);
        d::diagram(
            &self.spec,
            &self.model,
            &sys.report,
            level,
            direction,
            format,
        )
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// The SVG drawing, for notebooks (`None` when the layout fails).
    fn _repr_svg_(&self) -> Option<String> {
        self.diagram("flat", "lr", "svg").ok()
    }

    /// A copy of the model with parameters overridden: name -> number (SI units) or
    /// string ("210 bar", an expression), checked like `powerbond simulate --set`.
    fn with_params(&self, py: Python<'_>, params: &Bound<'_, PyDict>) -> PyResult<Model> {
        let set = convert::overrides(Some(params))?;
        let mut spec = self.spec.clone();
        for (k, v) in &set {
            spec.set(k, v);
        }
        from_spec(py, spec, self.source.clone())
    }

    /// Simulate; every setting left at `None` takes the model's `[simulation]` value.
    /// Returns a `SimResult`; a run that stops early raises `SimulationError` with the
    /// partial result as `.result` (with `check=False` the result is returned and its
    /// `.error` says why). The GIL is released while compiling and solving.
    #[pyo3(signature = (t_end = None, dt_out = None, params = None, solver = None, rtol = None, atol = None, energy = false, wall_clock_limit = None, max_steps = None, check = true))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        t_end: Option<f64>,
        dt_out: Option<f64>,
        params: Option<&Bound<'_, PyDict>>,
        solver: Option<String>,
        rtol: Option<f64>,
        atol: Option<Bound<'_, PyAny>>,
        energy: bool,
        wall_clock_limit: Option<f64>,
        max_steps: Option<usize>,
        check: bool,
    ) -> PyResult<Py<SimResult>> {
        let set = convert::overrides(params)?;
        let ov = SimArgs {
            t_end,
            dt_out,
            solver,
            rtol,
            atol,
            wall_clock_limit,
            max_steps,
        }
        .overrides()?;
        let run = py.detach(|| {
            let go = |model: &LibModel, sys: &System| {
                let opts = powerbond::solver_options(model, sys, &ov)?;
                Ok(Run {
                    result: powerbond::simulate(sys, &opts),
                    states: sys.state_names().to_vec(),
                })
            };
            if set.is_empty() && !energy {
                self.with_system(|sys| go(&self.model, sys))
            } else {
                let model = self.with_overrides(&set)?;
                let sys = compile(&model, energy, Vec::new())?;
                go(&model, &sys)
            }
        });
        let run = run.map_err(|e| lib_error(py, e))?;
        finish_run(py, run, &self.model.name, check)
    }

    /// Compile for repeated runs: `Compiled.simulate(params=...)` sets parameter values
    /// in the compiled system instead of recompiling. `params` here are overrides
    /// compiled in (expressions allowed); `energy` adds the energy columns.
    #[pyo3(signature = (params = None, energy = false))]
    fn compile(
        &self,
        py: Python<'_>,
        params: Option<&Bound<'_, PyDict>>,
        energy: bool,
    ) -> PyResult<Compiled> {
        let set = convert::overrides(params)?;
        let made = py.detach(|| {
            let model = self.with_overrides(&set)?;
            let sys = compile(&model, energy, Vec::new())?;
            Ok::<_, powerbond::Error>((model, sys))
        });
        let (model, sys) = made.map_err(|e| lib_error(py, e))?;
        Ok(Compiled {
            model,
            energy,
            inner: Mutex::new(Inner {
                sys,
                set: Vec::new(),
                derived_changed: false,
            }),
        })
    }

    /// Linearise about an operating point (`powerbond linearize`): `inputs` are sources
    /// (an additive input on their effort or flow), signal blocks or parameters;
    /// `outputs` default to all; `at` is "initial", "steady", "t=T" or a time in s;
    /// `hold` and `settle` tune the steady-state search; `params` override parameters.
    #[pyo3(signature = (inputs, outputs = None, at = None, hold = None, settle = None, params = None))]
    #[allow(clippy::too_many_arguments)]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        inputs: &Bound<'py, PyAny>,
        outputs: Option<&Bound<'py, PyAny>>,
        at: Option<Bound<'py, PyAny>>,
        hold: Option<Bound<'py, PyAny>>,
        settle: Option<f64>,
        params: Option<Bound<'py, PyDict>>,
    ) -> PyResult<crate::analysis::LinearModel> {
        let inputs = convert::names("inputs", Some(inputs))?;
        let outputs = convert::names("outputs", outputs)?;
        let at = at.unwrap_or_else(|| pyo3::types::PyString::new(py, "initial").into_any());
        crate::analysis::linearize(
            py,
            self,
            inputs,
            outputs,
            crate::analysis::OpArgs {
                at,
                hold,
                settle,
                params,
            },
        )
    }

    /// The frequency response `input -> output` about an operating point (`powerbond
    /// bode`): `rates` are inputs carrying the input's derivatives, `loop=True` gives the
    /// loop transfer function of the loop broken at the signal `input`; `points`
    /// frequencies logarithmically spaced from `f_min` to `f_max` (Hz); the operating
    /// point as for `linearize`.
    #[pyo3(signature = (input, output, rates = None, r#loop = false, f_min = 1.0, f_max = 1000.0, points = 400, at = None, hold = None, settle = None, params = None))]
    #[allow(clippy::too_many_arguments)]
    fn bode<'py>(
        &self,
        py: Python<'py>,
        input: String,
        output: String,
        rates: Option<&Bound<'py, PyAny>>,
        r#loop: bool,
        f_min: f64,
        f_max: f64,
        points: usize,
        at: Option<Bound<'py, PyAny>>,
        hold: Option<Bound<'py, PyAny>>,
        settle: Option<f64>,
        params: Option<Bound<'py, PyDict>>,
    ) -> PyResult<crate::analysis::Bode> {
        let rates = convert::names("rates", rates)?;
        let at = at.unwrap_or_else(|| pyo3::types::PyString::new(py, "initial").into_any());
        crate::analysis::bode(
            py,
            self,
            input,
            output,
            rates,
            r#loop,
            crate::analysis::Grid {
                f_min,
                f_max,
                points,
            },
            crate::analysis::OpArgs {
                at,
                hold,
                settle,
                params,
            },
        )
    }

    fn __repr__(&self) -> String {
        let sys = lock(&self.sys);
        format!(
            "<powerbond.Model {} ({}): states {}; outputs {}>",
            self.model.name,
            self.source,
            sys.state_names().join(", "),
            sys.output_names().join(", ")
        )
    }
}

struct Inner {
    sys: System,
    /// The parameters the last run changed.
    set: Vec<String>,
    /// A derived parameter was overridden (its formula is gone from `sys`).
    derived_changed: bool,
}

/// A compiled model for many runs: each `simulate(params=...)` sets the given parameter
/// values (the others back to the model's) and solves, without recompiling. Runs on one
/// `Compiled` take turns; use one per thread to run in parallel.
#[pyclass(frozen, module = "powerbond")]
pub struct Compiled {
    model: Arc<LibModel>,
    energy: bool,
    inner: Mutex<Inner>,
}

impl Compiled {
    /// Set `values` (SI) on the system, the parameters of the previous run that are not
    /// among them back to the model's values.
    fn apply(&self, inner: &mut Inner, values: &[(String, f64)]) -> Result<(), powerbond::Error> {
        if inner.derived_changed {
            inner.sys = compile(&self.model, self.energy, Vec::new())?;
            inner.set.clear();
            inner.derived_changed = false;
        }
        for name in std::mem::take(&mut inner.set) {
            if values.iter().any(|(n, _)| *n == name) {
                continue;
            }
            if let Some(p) = self.model.params.iter().find(|p| p.name == name) {
                let _ = inner.sys.set_param(&name, p.value);
            }
        }
        for (name, v) in values {
            // si_value checked the name
            let _ = inner.sys.set_param(name, *v);
            if self
                .model
                .params
                .iter()
                .any(|p| p.name == *name && p.derived.is_some())
            {
                inner.derived_changed = true;
            }
            inner.set.push(name.clone());
        }
        Ok(())
    }
}

#[pymethods]
impl Compiled {
    /// The parameter names.
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.model.params.iter().map(|p| p.name.clone()).collect()
    }

    /// The state names.
    #[getter]
    fn states(&self) -> Vec<String> {
        self.inner
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .sys
            .state_names()
            .to_vec()
    }

    /// The output names.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.inner
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .sys
            .output_names()
            .to_vec()
    }

    /// Simulate with `params` (name -> number in SI units, or a string with a unit of
    /// the parameter's dimension such as "210 bar") set in the compiled system; the other
    /// settings as `Model.simulate`. Parameters not given have the model's values.
    #[pyo3(signature = (params = None, t_end = None, dt_out = None, solver = None, rtol = None, atol = None, wall_clock_limit = None, max_steps = None, check = true))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        params: Option<&Bound<'_, PyDict>>,
        t_end: Option<f64>,
        dt_out: Option<f64>,
        solver: Option<String>,
        rtol: Option<f64>,
        atol: Option<Bound<'_, PyAny>>,
        wall_clock_limit: Option<f64>,
        max_steps: Option<usize>,
        check: bool,
    ) -> PyResult<Py<SimResult>> {
        let mut values = Vec::new();
        if let Some(d) = params {
            for (k, v) in d.iter() {
                let name: String = k.extract().map_err(|_| {
                    crate::errors::type_error("params key", "a parameter name (str)", &k)
                })?;
                let x = convert::si_value(&self.model, &name, &v)?;
                values.push((name, x));
            }
        }
        let ov = SimArgs {
            t_end,
            dt_out,
            solver,
            rtol,
            atol,
            wall_clock_limit,
            max_steps,
        }
        .overrides()?;
        let run = py.detach(|| {
            let mut inner = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            self.apply(&mut inner, &values)?;
            let opts = powerbond::solver_options(&self.model, &inner.sys, &ov)?;
            Ok::<_, powerbond::Error>(Run {
                result: powerbond::simulate(&inner.sys, &opts),
                states: inner.sys.state_names().to_vec(),
            })
        });
        let run = run.map_err(|e| lib_error(py, e))?;
        finish_run(py, run, &self.model.name, check)
    }

    fn __repr__(&self) -> String {
        format!("<powerbond.Compiled {}>", self.model.name)
    }
}
