//! The native part of the `powerbond` Python package (`powerbond._powerbond`), built with
//! PyO3 for the stable ABI of CPython 3.9 and newer. The Python package
//! (`python/powerbond/`) re-exports these classes and functions, adds the progress bar of
//! sweeps and carries the type stubs; docs/python.md is the user's guide.
//!
//! Every library call that can take long (compiling, solving, sweeping) runs with the GIL
//! released, so that Python threads simulate in parallel. Errors become the package's
//! exceptions (`powerbond._errors`): `ModelError` with the place, `SimulationError` with
//! the partial result, `AnalysisError`, and `ValueError`/`TypeError`/`OSError` for bad
//! arguments and files; nothing reachable from Python panics.

// PyO3's macros expand to code that the workspace lints would flag.
#![allow(unsafe_code)]

mod analysis;
mod convert;
mod errors;
mod experiment;
mod model;
mod result;

use pyo3::prelude::*;

/// The native module `powerbond._powerbond`.
#[pymodule]
fn _powerbond(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<model::Model>()?;
    m.add_class::<model::Compiled>()?;
    m.add_class::<model::Parameter>()?;
    m.add_class::<model::Causality>()?;
    m.add_class::<model::Stroke>()?;
    m.add_class::<model::Loop>()?;
    m.add_class::<result::SimResult>()?;
    m.add_class::<result::Warning>()?;
    m.add_class::<analysis::LinearModel>()?;
    m.add_class::<analysis::Bode>()?;
    m.add_class::<experiment::ExperimentResult>()?;
    m.add_class::<experiment::Check>()?;
    m.add_class::<experiment::SweepResult>()?;
    m.add_function(wrap_pyfunction!(model::load, m)?)?;
    m.add_function(wrap_pyfunction!(model::loads, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::metrics, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_experiments, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::sweep, m)?)?;
    Ok(())
}
