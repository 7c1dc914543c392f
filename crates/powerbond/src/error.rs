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
use crate::sweep::SweepError;

/// Any error of the library's stages.
///
/// Every message is whole in its `Display` (`{}`): an error that puts its cause into the
/// message (a compile error with its place, an I/O error after the path) does not give
/// that cause again as its [`source`](std::error::Error::source), so a chain printer
/// (`{:#}` of `anyhow`) prints it once. The wrapped stage errors are transparent: their
/// message and source are the error's.
#[derive(Debug)]
pub enum Error {
    /// Reading or validating a model or an experiment file (with its place).
    Model(ModelError),
    /// Deriving the equations failed; `loc` is the declaration of the element or signal
    /// block the error is about (the model's file when none is named).
    Compile {
        /// Where.
        loc: Loc,
        /// What (boxed: a compile error is large).
        error: Box<CompileError>,
    },
    /// Solver options that cannot run (an end time before the start, a zero interval, ...).
    Options(OptionsError),
    /// The integration failed (the time and the reason).
    Solve(SolveError),
    /// A linearisation, operating point, frequency response or metric failed, or was asked
    /// for something the model does not have.
    Analysis(AnalysisError),
    /// A sweep that cannot be planned, run or merged.
    Sweep(crate::sweep::SweepError),
    /// Reading or writing a file: the message is `PATH: CAUSE`.
    Io {
        /// The file.
        path: String,
        /// What went wrong (part of the message, not also the error's source).
        source: std::io::Error,
    },
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Model(e) => e.fmt(f),
            Error::Compile { loc, error } => write!(f, "{loc}: {error}"),
            Error::Options(e) => e.fmt(f),
            Error::Solve(e) => e.fmt(f),
            Error::Analysis(e) => e.fmt(f),
            Error::Sweep(e) => e.fmt(f),
            Error::Io { path, source } => write!(f, "{path}: {source}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Model(e) => e.source(),
            Error::Options(e) => e.source(),
            Error::Solve(e) => e.source(),
            Error::Analysis(e) => e.source(),
            Error::Sweep(e) => e.source(),
            // the cause is in the message
            Error::Compile { .. } | Error::Io { .. } => None,
        }
    }
}

/// An error and its chain of sources, `message: source: source ...`, as a chain printer
/// (`anyhow`'s `{:#}`) shows it.
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(c) = next {
        s.push_str(": ");
        s.push_str(&c.to_string());
        next = c.source();
    }
    s
}

macro_rules! from_stage {
    ($($variant:ident($ty:ty)),*) => {$(
        impl From<$ty> for Error {
            fn from(e: $ty) -> Error {
                Error::$variant(e)
            }
        }
    )*};
}
from_stage!(
    Model(ModelError),
    Options(OptionsError),
    Solve(SolveError),
    Analysis(AnalysisError),
    Sweep(crate::sweep::SweepError)
);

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
    /// The wall-clock limit used up while the model `file` was read or built (class
    /// `Failed`, exit code 3 in the CLI, as during compilation).
    pub(crate) fn wall_clock(file: &str, stop: crate::clock::WallClockStop) -> Error {
        Error::Compile {
            loc: crate::graph::Loc {
                file: file.to_string(),
                line: 0,
                col: 0,
            },
            error: Box::new(crate::compile::CompileError::from(stop)),
        }
    }

    /// The class of the error.
    pub fn class(&self) -> Class {
        match self {
            Error::Model(e) => model_class(e),
            Error::Compile { error, .. } => match **error {
                CompileError::Internal(_) => Class::Io,
                CompileError::WallClockLimit { .. } => Class::Failed,
                _ => Class::BadInput,
            },
            Error::Options(_) => Class::BadInput,
            Error::Solve(SolveError::InvalidOptions(_)) => Class::BadInput,
            Error::Solve(SolveError::Output { .. }) => Class::Io,
            Error::Solve(_) => Class::Failed,
            Error::Analysis(e) => analysis_class(e),
            Error::Sweep(e) => match e {
                SweepError::Model(e) => model_class(e),
                SweepError::Invalid(_) => Class::BadInput,
                SweepError::Io { .. } => Class::Io,
            },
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
            error: Box::new(source),
        }
    }
}

impl From<crate::experiment::OperatingPointError> for Error {
    fn from(e: crate::experiment::OperatingPointError) -> Error {
        match e {
            crate::experiment::OperatingPointError::Options(e) => Error::Options(e),
            crate::experiment::OperatingPointError::Analysis(e) => Error::Analysis(e),
        }
    }
}

impl From<CompileError> for Error {
    /// A compile error at the place it carries ([`CompileError::loc`]; `<model>` for the
    /// errors without one, an unknown input or an internal error). [`Error::compile`]
    /// names the model's file for those.
    fn from(source: CompileError) -> Error {
        Error::Compile {
            loc: source.loc().cloned().unwrap_or_default(),
            error: Box::new(source),
        }
    }
}

/// The class of a model error: bad input, every kind of it. A model or experiment file
/// that cannot be read ([`crate::spec::ErrorKind::Io`]) is a wrong path given as input, so it is bad
/// input too (the CLI's exit code 2, as it always was); writing a result is what can be
/// an I/O failure ([`Class::Io`]).
pub fn model_class(_e: &ModelError) -> Class {
    Class::BadInput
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

// The place of a compile error is found in `compile` (the layer that knows its errors);
// the old paths stay.
pub use crate::compile::{compile_error_place, model_loc};

/// [`crate::compile::compile`] with its error placed in the model ([`Error::Compile`]).
pub fn compile_placed(
    model: &Model,
    opts: &crate::compile::CompileOptions,
) -> Result<crate::compile::System, Error> {
    crate::compile::compile(model, opts).map_err(|e| Error::compile(model, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The operating system's text for "file not found".
    fn not_found() -> String {
        std::fs::File::open("/no-such-folder/no-such-file")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn an_io_cause_is_printed_once_in_the_chain() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.toml");
        // the library's error
        let e = Error::Io {
            path: missing.display().to_string(),
            source: std::fs::File::open(&missing).unwrap_err(),
        };
        let c = chain(&e);
        assert_eq!(c.matches(&not_found()).count(), 1, "{c}");
        assert!(c.starts_with(&missing.display().to_string()), "{c}");
        // reading an input
        let e = crate::io::read_bounded(&missing, 1 << 20).unwrap_err();
        let c = chain(&e);
        assert_eq!(c.matches(&not_found()).count(), 1, "{c}");
        // a model file that is not there, through the facade
        let e = Error::from(crate::model::load(&missing).unwrap_err());
        let c = chain(&e);
        assert_eq!(c.matches(&not_found()).count(), 1, "{c}");
        assert!(c.contains("missing.toml"), "{c}");
    }
}
