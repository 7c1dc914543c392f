//! Library errors as the package's Python exceptions (defined in `powerbond/_errors.py`):
//! the class follows the library's [`powerbond::Class`] and the stage, the text is the
//! one the CLI prints after `error: `.

use powerbond::graph::Loc;
use powerbond::model::ModelError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::BoundObject;

/// An exception class of `powerbond._errors`, called with `message` and keyword
/// arguments; a `RuntimeError` with the message when the module cannot be imported.
fn raise(py: Python<'_>, class: &str, message: String, kw: &[(&str, Py<PyAny>)]) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let cls = py.import("powerbond._errors")?.getattr(class)?;
        let kwargs = PyDict::new(py);
        for (k, v) in kw {
            kwargs.set_item(*k, v.bind(py))?;
        }
        let inst = cls.call((message.clone(),), Some(&kwargs))?;
        Ok(PyErr::from_value(inst))
    })();
    made.unwrap_or_else(|e| PyRuntimeError::new_err(format!("{message} ({e})")))
}

fn obj<'py, T: IntoPyObject<'py>>(py: Python<'py>, v: T) -> Py<PyAny> {
    match v.into_pyobject(py) {
        Ok(b) => b.into_any().unbind(),
        Err(_) => py.None(),
    }
}

/// The snake-case name of a model error kind (`UnknownName` -> `unknown_name`).
pub fn kind_name(kind: &powerbond::model::ErrorKind) -> String {
    let debug = format!("{kind:?}");
    let mut s = String::new();
    for (i, ch) in debug.chars().enumerate() {
        if ch.is_uppercase() {
            if i > 0 {
                s.push('_');
            }
            s.extend(ch.to_lowercase());
        } else {
            s.push(ch);
        }
    }
    s
}

/// `powerbond.ModelError` at `loc`.
pub fn model_error_at(py: Python<'_>, text: String, loc: &Loc, kind: &str, message: &str) -> PyErr {
    let line = (loc.line > 0).then_some(loc.line);
    let column = (loc.col > 0).then_some(loc.col);
    raise(
        py,
        "ModelError",
        text,
        &[
            ("file", obj(py, loc.file.clone())),
            ("line", obj(py, line)),
            ("column", obj(py, column)),
            ("kind", obj(py, kind)),
            ("detail", obj(py, message)),
        ],
    )
}

/// A model error. An error of a parameter override (the library places those at
/// `--set NAME`) is a bad argument: a `ValueError` naming `params['NAME']`.
pub fn model_error(py: Python<'_>, e: &ModelError) -> PyErr {
    if let Some(name) = e.loc.file.strip_prefix("--set ") {
        return PyValueError::new_err(format!("params['{name}']: {}", e.message));
    }
    model_error_text(py, e)
}

/// A model error of a run whose overrides come partly from a file (an experiment's
/// `[set]`): an override among `user` (the `params` argument) is a `ValueError` naming
/// `params['NAME']`, any other a `ModelError` with the CLI's text.
pub fn model_error_of(py: Python<'_>, e: &ModelError, user: &[(String, String)]) -> PyErr {
    match e.loc.file.strip_prefix("--set ") {
        Some(name) if user.iter().any(|(k, _)| k == name) => model_error(py, e),
        _ => model_error_text(py, e),
    }
}

fn model_error_text(py: Python<'_>, e: &ModelError) -> PyErr {
    if e.kind == powerbond::model::ErrorKind::Io {
        return PyOSError::new_err(e.to_string());
    }
    model_error_at(py, e.to_string(), &e.loc, &kind_name(&e.kind), &e.message)
}

/// `powerbond.SimulationError` with the partial result and the failure's time.
pub fn simulation_error(py: Python<'_>, text: String, result: Py<PyAny>, t: Option<f64>) -> PyErr {
    raise(
        py,
        "SimulationError",
        text,
        &[("result", result), ("time", obj(py, t))],
    )
}

/// `powerbond.AnalysisError`: an analysis that failed on good input.
pub fn analysis_failed(py: Python<'_>, text: String) -> PyErr {
    raise(py, "AnalysisError", text, &[])
}

/// Any library error, by its class: bad input is a `ModelError` (model and compile
/// errors, with the place) or a `ValueError`; a failed computation a `SimulationError`
/// (without a result: the callers that have one attach it) or an `AnalysisError`; the
/// file system an `OSError`.
pub fn lib_error(py: Python<'_>, e: powerbond::Error) -> PyErr {
    use powerbond::{Class, Error};
    let text = chain_text(&e);
    match &e {
        Error::Model(m) => model_error(py, m),
        Error::Compile { loc, error } => {
            let kind = match **error {
                powerbond::compile::CompileError::Internal(_) => "internal",
                _ => "compile",
            };
            if kind == "internal" {
                PyRuntimeError::new_err(text)
            } else {
                model_error_at(py, text, loc, kind, &error.to_string())
            }
        }
        Error::Sweep(powerbond::sweep::SweepError::Model(m)) => model_error(py, m),
        Error::Solve(_) if e.class() == Class::Failed => {
            simulation_error(py, text, py.None(), None)
        }
        _ => match e.class() {
            Class::BadInput => PyValueError::new_err(text),
            Class::Failed => analysis_failed(py, text),
            Class::Io => PyOSError::new_err(text),
        },
    }
}

/// The error and its sources joined by `: `, as the CLI prints it (anyhow's `{:#}`).
pub fn chain_text(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(x) = src {
        s.push_str(": ");
        s.push_str(&x.to_string());
        src = x.source();
    }
    s
}

/// `TypeError` for an argument of the wrong type.
pub fn type_error(what: &str, expected: &str, got: &Bound<'_, PyAny>) -> PyErr {
    let tn = got
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    PyTypeError::new_err(format!("{what}: expected {expected}, got {tn}"))
}
