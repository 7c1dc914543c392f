//! Physics guard rails: conditions that do not stop a run but make its result suspect.
//!
//! A **monitor** is a named condition `quantity < limit` or `quantity > limit` with a
//! message. Components declare them at expansion ([`crate::components::Expansion::monitor`]):
//! the cylinder for its chamber pressures reaching the vapour pressure and for the piston
//! running into an end stop, the servovalve for its spool at the travel limit and a
//! command beyond the rated current, the hose for a segment pressure below the vapour
//! pressure. Both sides are expressions of the model (states, outputs, parameters, `t`).
//!
//! The simulation evaluates every monitor at the output instants
//! ([`crate::sim::simulate`]) and reports each one that held at least once as a
//! [`Warning`]: the first and last instant, how many instants and the extreme value. When
//! the system was compiled with energy columns, the energy balance residual is checked too
//! (see [`energy_tolerance`]). Warnings never fail a run; `powerbond simulate` prints them
//! to standard error, `powerbond run` and `powerbond shaker` print them after the summary
//! table and write them to `warnings.csv`.
//!
//! Each piece lives in the stage that makes it, and is re-exported here:
//! [`MonitorSpec`] (as written by a component) in [`crate::spec`], [`Monitor`] and
//! [`MonitorKind`] (of a validated model) in [`crate::graph`], [`MonitorInfo`] (of a
//! compiled system) in [`crate::compile`], [`Warning`], [`evaluate`] and
//! [`energy_tolerance`] (of a run) in [`crate::sim::monitor`].

pub use crate::compile::MonitorInfo;
pub use crate::graph::{Monitor, MonitorKind};
pub use crate::sim::monitor::{energy_tolerance, evaluate, Warning};
pub use crate::spec::MonitorSpec;
