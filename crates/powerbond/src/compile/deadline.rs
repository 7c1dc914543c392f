//! A wall-clock deadline for compilation ([`CompileOptions::deadline`]): the command's
//! `--wall-clock-limit` counts reading and compiling the model, so the long loops of
//! [`compile`](super::compile) look at the clock and stop with
//! [`CompileError::WallClockLimit`] instead of running on past the limit.

use super::CompileError;
use std::time::{Duration, Instant};

/// When a compilation must stop: `limit` after `start` (the start of the command, so
/// that reading the model counts too).
#[derive(Clone, Copy, Debug)]
pub struct Deadline {
    /// When the limit started counting.
    pub start: Instant,
    /// The whole wall-clock limit (s).
    pub limit: Duration,
}

impl Deadline {
    /// A deadline `limit` from now.
    pub fn from_now(limit: Duration) -> Self {
        Deadline {
            start: Instant::now(),
            limit,
        }
    }

    /// `Err(WallClockLimit)` when the limit is used up; `stage` names what was being done.
    pub fn check(&self, stage: &str) -> Result<(), CompileError> {
        let spent = self.start.elapsed();
        if spent >= self.limit {
            return Err(CompileError::WallClockLimit {
                limit: self.limit.as_secs_f64(),
                spent: spent.as_secs_f64(),
                stage: stage.to_string(),
            });
        }
        Ok(())
    }
}

/// [`Deadline::check`] on an optional deadline, every `every`-th call of a loop
/// (`k % every == 0`): the clock costs tens of nanoseconds, a loop step less.
pub(crate) fn tick(
    d: Option<&Deadline>,
    k: usize,
    every: usize,
    stage: &str,
) -> Result<(), CompileError> {
    match d {
        Some(d) if k % every == 0 => d.check(stage),
        _ => Ok(()),
    }
}

/// What stopped loading a model under a deadline ([`crate::model::build_within`]): a
/// problem of the model, or the wall-clock limit ([`CompileError::WallClockLimit`]).
#[derive(Debug)]
pub(crate) enum LoadStop {
    /// The model is wrong (exit code 2 in the CLI).
    Model(crate::model::ModelError),
    /// The limit was used up (exit code 3).
    Clock(CompileError),
}

impl From<crate::model::ModelError> for LoadStop {
    fn from(e: crate::model::ModelError) -> Self {
        LoadStop::Model(e)
    }
}

impl From<LoadStop> for crate::Error {
    fn from(s: LoadStop) -> Self {
        match s {
            LoadStop::Model(e) => crate::Error::Model(e),
            LoadStop::Clock(e) => e.into(),
        }
    }
}

/// [`Deadline::check`] on an optional deadline, as a [`LoadStop`].
pub(crate) fn at(d: Option<&Deadline>, stage: &str) -> Result<(), LoadStop> {
    d.map_or(Ok(()), |d| d.check(stage))
        .map_err(LoadStop::Clock)
}
