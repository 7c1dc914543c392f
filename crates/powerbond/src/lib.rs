//! powerbond: bond-graph modelling and simulation.
//!
//! The data flow, one module per stage:
//! [`model`] (file → validated [`graph::Model`]) → [`causality`] (causal strokes) →
//! [`compile`] (state equations in the [`expr`] IR, exact Jacobian) → [`solve`]
//! (trajectories) → [`sim`] (outputs, CSV).

pub mod analysis;
pub mod causality;
pub mod compile;
pub mod components;
pub mod experiment;
pub mod expr;
pub mod graph;
pub mod model;
pub mod monitor;
pub mod sim;
pub mod solve;
pub mod units;
