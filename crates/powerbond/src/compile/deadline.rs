//! A wall-clock deadline for compilation ([`CompileOptions::deadline`]): the command's
//! `--wall-clock-limit` counts reading and compiling the model, so the long loops of
//! [`compile`](super::compile) look at the clock and stop with
//! [`CompileError::WallClockLimit`] instead of running on past the limit.

use super::CompileError;
pub use crate::clock::Deadline;
use crate::clock::WallClockStop;

impl From<WallClockStop> for CompileError {
    fn from(s: WallClockStop) -> Self {
        CompileError::WallClockLimit {
            limit: s.limit,
            spent: s.spent,
            stage: s.stage,
        }
    }
}

/// [`crate::clock::tick`] as a [`CompileError::WallClockLimit`].
pub(crate) fn tick(
    d: Option<&Deadline>,
    k: usize,
    every: usize,
    stage: &str,
) -> Result<(), CompileError> {
    crate::clock::tick(d, k, every, stage).map_err(CompileError::from)
}
