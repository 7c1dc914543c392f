//! powerbond: bond-graph modelling and simulation.
//!
//! The data flow, one module per stage:
//! [`model`] (file or [`ModelSpec`](model::ModelSpec) → validated [`graph::Model`]) →
//! [`causality`] (causal strokes) → [`compile`] (state equations in the [`expr`] IR,
//! exact Jacobian) → [`solve`] (trajectories) → [`sim`] (outputs, CSV); [`analysis`]
//! linearises compiled systems and measures responses, [`components`] is the library of
//! hydraulic and signal components, [`experiment`] runs scenario files with acceptance
//! checks.
//!
//! # A model in code
//!
//! A model need not come from a file: [`ModelSpec`](model::ModelSpec) has builder
//! methods for parameters, elements, components, signal blocks, bonds and outputs, with
//! the same field names and value syntax as the TOML format (docs/model-format.md). Here a
//! capacitor `C1` of 500 µF charged to 1 mC discharges through a 2 kΩ resistor `R1`, both on
//! a 0-junction; the capacitor voltage is `v(t) = (q0 / C) exp(-t / (R C))`, with
//! `R C = 1 s`:
//!
//! ```
//! use powerbond::compile::{compile, CompileOptions};
//! use powerbond::model::{build, ModelSpec};
//! use powerbond::solve::SolverOptions;
//!
//! let mut spec = ModelSpec::new("rc_discharge");
//! spec.param("R", "2 kOhm")
//!     .param("C", "500 uF")
//!     .param("q0", "1 mC")
//!     .element("J", "0", &[])
//!     .element(
//!         "C1",
//!         "C",
//!         &[("C", "C".into()), ("q0", "q0".into()), ("domain", "electrical".into())],
//!     )
//!     .element("R1", "R", &[("R", "R".into())])
//!     .bond("J", "C1") // power positive from the junction into C1 ...
//!     .bond("J", "R1") // ... and into R1
//!     .output("v", "C1.e")
//!     .output("i", "R1.f");
//!
//! // Validate (units, names, ports), assign causality, derive the state equations.
//! let model = build(&spec)?;
//! let sys = compile(&model, &CompileOptions::default())?;
//! assert_eq!(sys.state_names(), ["C1.q"]);
//!
//! let opts = SolverOptions {
//!     t_end: 3.0,
//!     dt_out: 0.5,
//!     rtol: 1e-9,
//!     atol: vec![1e-12],
//!     ..SolverOptions::default()
//! };
//! let result = powerbond::sim::simulate(&sys, &opts);
//! assert!(result.error.is_none());
//! let (r, c, q0) = (2e3, 500e-6, 1e-3);
//! let v = result.column("v").unwrap();
//! let i = result.column("i").unwrap();
//! for (k, t) in result.t.iter().enumerate() {
//!     let exact = q0 / c * (-t / (r * c)).exp();
//!     assert!((v[k] - exact).abs() < 1e-6 * exact.max(1e-3), "v({t}) = {}", v[k]);
//!     // The resistor current: i = v / R, flowing out of the capacitor.
//!     assert!((i[k] - v[k] / r).abs() < 1e-9);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The same model as a file is `examples/rc_discharge.toml`;
//! [`model::load`] and [`model::load_str`] read files and texts.

pub mod analysis;
pub mod causality;
pub mod compile;
pub mod components;
pub mod dims;
pub mod experiment;
pub mod expr;
pub mod graph;
pub mod model;
pub mod monitor;
pub mod sim;
pub mod solve;
pub mod units;
pub mod verify;
