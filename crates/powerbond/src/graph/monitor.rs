//! Monitors (guard rails) of a validated model: see [`crate::monitor`] for the idea.

use crate::expr::E;

/// Which side of the limit is the trouble.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MonitorKind {
    /// The warning holds while `quantity < limit`.
    Below,
    /// The warning holds while `quantity > limit`.
    Above,
}

impl MonitorKind {
    /// Whether `value` is on the wrong side of `limit` (false for NaN).
    pub fn holds(self, value: f64, limit: f64) -> bool {
        match self {
            MonitorKind::Below => value < limit,
            MonitorKind::Above => value > limit,
        }
    }

    /// `<` or `>`.
    pub fn symbol(self) -> &'static str {
        match self {
            MonitorKind::Below => "<",
            MonitorKind::Above => ">",
        }
    }
}

/// A monitor of a validated model: both sides as expressions of the model's pool.
#[derive(Clone, Debug)]
pub struct Monitor {
    /// Qualified name.
    pub name: String,
    /// The watched quantity.
    pub quantity: E,
    /// Which side of the limit is the trouble.
    pub kind: MonitorKind,
    /// The limit.
    pub limit: E,
    /// What it means.
    pub message: String,
}
