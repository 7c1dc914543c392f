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
