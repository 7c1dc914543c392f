//! Wall-clock deadlines (the CLI's `--wall-clock-limit`): one [`Deadline`] counts reading,
//! building and compiling a model, so that every stage can stop when it has passed. This
//! module sits at the bottom of the layers (docs/architecture.md) because the model
//! reader, the component expansion and the compiler all look at the same clock; each stage
//! turns a [`WallClockStop`] into its own error (`CompileError::WallClockLimit`, exit 3).

use std::time::{Duration, Instant};

/// When the work must stop: `limit` after `start` (the start of the command, so that
/// reading the model counts too).
#[derive(Clone, Copy, Debug)]
pub struct Deadline {
    /// When the limit started counting.
    pub start: Instant,
    /// The whole wall-clock limit (s).
    pub limit: Duration,
}

/// The limit was used up: how long it was, how long was spent, and what was being done.
#[derive(Clone, Debug, PartialEq)]
pub struct WallClockStop {
    /// The limit (s).
    pub limit: f64,
    /// The time spent when the work stopped (s).
    pub spent: f64,
    /// What was being done ("reading the model", "resolving the equations", ...).
    pub stage: String,
}

impl Deadline {
    /// A deadline `limit` from now.
    pub fn from_now(limit: Duration) -> Self {
        Deadline {
            start: Instant::now(),
            limit,
        }
    }

    /// `Err` when the limit is used up; `stage` names what was being done.
    pub fn check(&self, stage: &str) -> Result<(), WallClockStop> {
        let spent = self.start.elapsed();
        if spent >= self.limit {
            return Err(WallClockStop {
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
) -> Result<(), WallClockStop> {
    match d {
        Some(d) if k % every == 0 => d.check(stage),
        _ => Ok(()),
    }
}
