//! Python arguments into the library's types: parameter values (numbers in SI units or
//! strings with a unit), solver settings, operating points, arrays.

use crate::errors::type_error;
use powerbond::analysis::OperatingPoint;
use powerbond::experiment::SimOverrides;
use powerbond::graph::{Atol, Model};
use powerbond::solve::Method;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

/// A parameter value as the model format's text: a string as it is (a number with an
/// optional unit, or an expression), a number (SI units) in the shortest form that reads
/// back to the same `f64`.
pub fn value_text(name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    let what = format!("params['{name}']");
    if v.is_instance_of::<PyBool>() {
        return Err(type_error(&what, "a number or a string with a unit", v));
    }
    if let Ok(s) = v.cast::<PyString>() {
        let s = s.to_cow()?.trim().to_string();
        if s.is_empty() {
            return Err(PyValueError::new_err(format!("{what}: empty value")));
        }
        return Ok(s);
    }
    if v.is_instance_of::<pyo3::types::PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(i.to_string());
        }
    }
    match v.extract::<f64>() {
        Ok(x) if x.is_finite() => Ok(format!("{x:?}")),
        Ok(x) => Err(PyValueError::new_err(format!(
            "{what}: {x} is not a finite number"
        ))),
        Err(_) => Err(type_error(&what, "a number or a string with a unit", v)),
    }
}

/// `params` as (name, value text) pairs in the dict's order.
pub fn overrides(params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| type_error("params key", "a parameter name (str)", &k))?;
            let text = value_text(&name, &v)?;
            out.push((name, text));
        }
    }
    Ok(out)
}

/// The SI value of a parameter given to a compiled model: a number as it is, a string
/// read as a number with a unit of the parameter's dimension (the check `--set` makes).
pub fn si_value(model: &Model, name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let Some(p) = model.params.iter().find(|p| p.name == name) else {
        let names: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
        return Err(PyValueError::new_err(format!(
            "params['{name}']: unknown parameter '{name}' (the model's parameters are: {})",
            names.join(", ")
        )));
    };
    let text = value_text(name, v)?;
    if !v.is_instance_of::<PyString>() {
        // value_text checked it is a finite number
        return v.extract::<f64>();
    }
    let q = powerbond::units::parse_quantity(&text).map_err(|e| {
        PyValueError::new_err(format!(
            "params['{name}']: '{text}': {e} (a compiled model takes a number with an optional unit; expressions need Model.simulate(params=...))"
        ))
    })?;
    let bare = q.dim == powerbond::units::Dimension::NONE && !text.contains(char::is_whitespace);
    if let Some(d) = p.dim {
        if q.dim != d && !bare {
            return Err(PyValueError::new_err(format!(
                "params['{name}']: parameter '{name}' is {}, but '{text}' is {}",
                d.describe(),
                q.dim.describe()
            )));
        }
    }
    if !q.value.is_finite() {
        return Err(PyValueError::new_err(format!(
            "params['{name}']: '{text}' is not finite"
        )));
    }
    Ok(q.value)
}

/// The solver settings of `simulate`, `None` keeping the model's `[simulation]` value.
#[derive(Default)]
pub struct SimArgs<'py> {
    pub t_end: Option<f64>,
    pub dt_out: Option<f64>,
    pub solver: Option<String>,
    pub rtol: Option<f64>,
    pub atol: Option<Bound<'py, PyAny>>,
    pub wall_clock_limit: Option<f64>,
    pub max_steps: Option<usize>,
}

impl SimArgs<'_> {
    /// The library's overrides, each argument checked (the library checks the rest).
    pub fn overrides(&self) -> PyResult<SimOverrides> {
        let method = match &self.solver {
            Some(s) => Some(
                s.parse::<Method>()
                    .map_err(|e| PyValueError::new_err(format!("solver: {e}")))?,
            ),
            None => None,
        };
        let atol = match &self.atol {
            None => None,
            Some(a) if a.is_none() => None,
            Some(a) => {
                if let Ok(s) = a.cast::<PyString>() {
                    Some(
                        Atol::parse(&s.to_cow()?)
                            .map_err(|e| PyValueError::new_err(format!("atol: {e}")))?,
                    )
                } else if a.is_instance_of::<PyBool>() {
                    return Err(type_error("atol", "a number or \"nominal\"", a));
                } else {
                    let v: f64 = a
                        .extract()
                        .map_err(|_| type_error("atol", "a number or \"nominal\"", a))?;
                    Some(Atol::Value(v))
                }
            }
        };
        for (what, v) in [
            ("t_end", self.t_end),
            ("dt_out", self.dt_out),
            ("rtol", self.rtol),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(PyValueError::new_err(format!("{what} {v}: must be finite")));
                }
            }
        }
        let wall_clock_limit = match self.wall_clock_limit {
            Some(w) if w.is_finite() && w > 0.0 => Some(std::time::Duration::from_secs_f64(w)),
            Some(w) => {
                return Err(PyValueError::new_err(format!(
                    "wall_clock_limit {w}: must be a positive number of seconds"
                )))
            }
            None => None,
        };
        if self.max_steps == Some(0) {
            return Err(PyValueError::new_err("max_steps 0: must be at least 1"));
        }
        Ok(SimOverrides {
            method,
            rtol: self.rtol,
            atol,
            t_end: self.t_end,
            dt_out: self.dt_out,
            wall_clock_limit,
            max_steps: self.max_steps,
        })
    }
}

/// An operating point: `"initial"`, `"steady"`, `"t=T"`, or a time in s.
pub fn operating_point(at: &Bound<'_, PyAny>) -> PyResult<OperatingPoint> {
    if let Ok(s) = at.cast::<PyString>() {
        return powerbond::analysis::parse_operating_point(&s.to_cow()?)
            .map_err(|e| PyValueError::new_err(format!("at: {e}")));
    }
    if at.is_instance_of::<PyBool>() {
        return Err(type_error(
            "at",
            "\"initial\", \"steady\", \"t=T\" or a time in s",
            at,
        ));
    }
    match at.extract::<f64>() {
        Ok(t) if t.is_finite() => Ok(OperatingPoint::Time(t)),
        Ok(t) => Err(PyValueError::new_err(format!(
            "at {t}: the time must be finite (s)"
        ))),
        Err(_) => Err(type_error(
            "at",
            "\"initial\", \"steady\", \"t=T\" or a time in s",
            at,
        )),
    }
}

/// A sequence of numbers (a list, a tuple, a numpy array).
pub fn floats(what: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = v.extract::<numpy::PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    if v.is_instance_of::<PyString>() {
        return Err(type_error(what, "a sequence of numbers", v));
    }
    v.extract::<Vec<f64>>()
        .map_err(|_| type_error(what, "a sequence of numbers", v))
}

/// A list of names given as one string or a sequence of strings.
pub fn names(what: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    match v {
        None => Ok(Vec::new()),
        Some(v) if v.is_none() => Ok(Vec::new()),
        Some(v) => {
            if let Ok(s) = v.cast::<PyString>() {
                return Ok(vec![s.to_cow()?.to_string()]);
            }
            v.extract::<Vec<String>>()
                .map_err(|_| type_error(what, "a name or a list of names", v))
        }
    }
}
