//! The library's one error type at its surface: [`Error`], with the error of each stage
//! inside it (converted with `?` through `From`, as diffsol's `DiffsolError`), the place
//! (file:line:column) kept wherever one is known, and a [`Class`] that says whether the
//! input was bad, the computation failed, or the file system or the program let the user
//! down. A front-end maps the class to its own convention (the CLI: exit codes 2, 3, 1).

use crate::analysis::AnalysisError;
use crate::compile::CompileError;
use crate::experiment::OptionsError;
use crate::graph::{Loc, Model};
use crate::model::ModelError;
use crate::solve::SolveError;

/// Any error of the library's stages.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or validating a model or an experiment file (with its place).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Deriving the equations failed; `loc` is the declaration of the element or signal
    /// block the error is about (the model's file when none is named).
    #[error("{loc}: {source}")]
    Compile {
        /// Where.
        loc: Loc,
        /// What (boxed: a compile error is large).
        #[source]
        source: Box<CompileError>,
    },
    /// Solver options that cannot run (an end time before the start, a zero interval, ...).
    #[error(transparent)]
    Options(#[from] OptionsError),
    /// The integration failed (the time and the reason).
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// A linearisation, operating point, frequency response or metric failed, or was asked
    /// for something the model does not have.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A sweep that cannot be planned, run or merged.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        #[source]
        source: std::io::Error,
    },
}

/// What kind of failure an [`Error`] is, for a front-end's reaction (the CLI's exit code).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// The input is wrong: a model, an experiment, an argument, a name, a parameter.
    BadInput,
    /// The input is fine but the computation failed: the solver, Newton, an eigenvalue
    /// problem, a pole on the imaginary axis.
    Failed,
    /// The file system (a file that cannot be read or written) or an internal error.
    Io,
}

impl Error {
    /// The class of the error.
    pub fn class(&self) -> Class {
        match self {
            // (A model file that cannot be read is reported as a model error today; when
            // it gets its own error kind it belongs to `Class::Io`.)
            Error::Model(_) => Class::BadInput,
            Error::Compile { source, .. } => match **source {
                CompileError::Internal(_) => Class::Io,
                _ => Class::BadInput,
            },
            Error::Options(_) => Class::BadInput,
            Error::Solve(SolveError::InvalidOptions(_)) => Class::BadInput,
            Error::Solve(_) => Class::Failed,
            Error::Analysis(e) => analysis_class(e),
            Error::Sweep(e) => e.class(),
            Error::Io { .. } => Class::Io,
        }
    }

    /// The place the error is about, when one is known.
    pub fn loc(&self) -> Option<&Loc> {
        match self {
            Error::Model(e) => Some(&e.loc),
            Error::Compile { loc, .. } => Some(loc),
            _ => None,
        }
    }

    /// A compile error of `model`, placed at the declaration of what it names.
    pub fn compile(model: &Model, source: CompileError) -> Error {
        Error::Compile {
            loc: compile_error_place(model, &source),
            source: Box::new(source),
        }
    }
}

/// The class of an analysis error: a bad request (unknown names, wrong lengths, invalid
/// arguments, unusable signals) or a failed analysis.
pub fn analysis_class(e: &AnalysisError) -> Class {
    match e {
        AnalysisError::UnknownOutput { .. }
        | AnalysisError::UnknownInput { .. }
        | AnalysisError::Dimension { .. }
        | AnalysisError::InvalidArgument(_)
        | AnalysisError::Signal { .. } => Class::BadInput,
        _ => Class::Failed,
    }
}

/// The place of a compile error: the declaration of the first element or signal block it
/// names that has one, else the model's file (or name).
pub fn compile_error_place(model: &Model, e: &CompileError) -> Loc {
    for name in e.elements() {
        let name = name.strip_prefix("bond ").unwrap_or(&name);
        if let Some(el) = model.elements.iter().find(|x| x.name == name) {
            if el.loc.line > 0 {
                return el.loc.clone();
            }
        }
        if let Some(s) = model.signals.iter().find(|s| s.block == name) {
            if s.loc.line > 0 {
                return s.loc.clone();
            }
        }
    }
    model_loc(model)
}

/// The model's file as a place without a line (its name when it has no file).
pub fn model_loc(model: &Model) -> Loc {
    let file = model
        .elements
        .first()
        .map(|e| e.loc.file.clone())
        .filter(|f| !f.is_empty())
        .unwrap_or_else(|| model.name.clone());
    Loc {
        file,
        line: 0,
        col: 0,
    }
}

/// [`crate::compile::compile`] with its error placed in the model ([`Error::Compile`]).
pub fn compile_placed(
    model: &Model,
    opts: &crate::compile::CompileOptions,
) -> Result<crate::compile::System, Error> {
    crate::compile::compile(model, opts).map_err(|e| Error::compile(model, e))
}
