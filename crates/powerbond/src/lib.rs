//! powerbond: bond-graph modelling and simulation.
//!
//! The data flow, one module per stage:
//! `model` (file → raw model) → `graph` (validated bond graph) → `causality`
//! (causal strokes) → `compile` (state equations in the `expr` IR) → `solve`
//! (trajectories).

pub mod solve;
pub mod units;
