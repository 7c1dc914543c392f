//! powerbond: bond-graph modelling and simulation.
//!
//! The data flow, one module per stage:
//! [`model`] (file or [`ModelSpec`] → validated [`graph::Model`]) →
//! [`causality`] (causal strokes) → [`compile`] (state equations in the [`expr`] IR,
//! exact Jacobian) → [`solve`] (trajectories) → [`sim`] (outputs, CSV); [`analysis`]
//! linearises compiled systems and measures responses, [`components`] is the library of
//! hydraulic and signal components, [`experiment`] runs scenario files with acceptance
//! checks, [`sweep`] runs one over a grid or a Monte Carlo sample of parameters;
//! [`error::Error`] is the one error type at the surface.
//!
//! # A model in code
//!
//! A model need not come from a file: [`ModelSpec`] has builder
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
//! The same model as a file is `examples/verification/rc_discharge.toml`;
//! [`model::load`] and [`model::load_str`] read files and texts.
//!
//! # The short way: load, set a parameter, simulate, read a column with its unit
//!
//! The crate root re-exports what a user needs ([`load`], [`ModelSpec`], [`System`],
//! [`solver_options`], [`simulate`], [`SimResult`], [`Error`], ...). The RC circuit of
//! `examples/verification/rc_discharge.toml` (R = 1 Ω, C = 1 F) with R set to 2 Ω: the
//! time constant becomes R C = 2 s, so the voltage after 2 s is `v(0) / e`. Every output
//! carries its unit ([`SimResult::unit`], inferred from the model: `v` is the capacitor's
//! effort, a voltage). Every stage's error converts into [`Error`] with `?`; a compile
//! error keeps the file:line:column of the element it is about.
//!
//! ```
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/verification/rc_discharge.toml");
//! let mut spec = powerbond::model::read_model_file(std::path::Path::new(path))?;
//! spec.set("R", "2 Ohm");
//! let model = powerbond::model::build(&spec)?;
//! let sys = powerbond::compile::compile(&model, &powerbond::CompileOptions::default())?;
//! let overrides = powerbond::SimOverrides { t_end: Some(2.0), ..Default::default() };
//! let opts = powerbond::solver_options(&model, &sys, &overrides)?;
//! let result: powerbond::SimResult = powerbond::simulate(&sys, &opts);
//! assert!(result.error.is_none());
//! let v = result.column("v").expect("the model has an output v");
//! let unit = result.unit("v").expect("every output has a unit");
//! assert_eq!(unit.symbol(), "V");
//! let (v0, v2) = (v[0], *v.last().unwrap());
//! assert!((v2 / v0 - (-1f64).exp()).abs() < 1e-4, "v(2 s) / v(0) = {}", v2 / v0);
//! println!("v(2 s) = {v2} {}", unit.symbol());
//! # Ok::<(), powerbond::Error>(())
//! ```

pub mod analysis;
pub mod causality;
pub mod clock;
pub mod compile;
pub mod components;
pub mod control;
pub mod diagram;
pub mod dims;
pub mod error;
pub mod experiment;
pub mod export;
pub mod expr;
pub mod graph;
pub mod io;
pub mod model;
pub mod monitor;
pub mod sim;
pub mod solve;
pub mod spec;
pub mod sweep;
pub mod units;
pub mod verify;

// The facade: the types a user needs, flat at the crate root.
pub use analysis::{FrequencyResponse, LinearModel, OperatingPoint};
pub use compile::{CompileOptions, System};
pub use error::{Class, Error};
pub use experiment::{solver_options, Experiment, ExperimentResult, SimOverrides};
pub use graph::Model;
pub use model::{load, load_str, ModelError, ModelSpec};
pub use sim::{simulate, SimResult};
pub use solve::{Method, SolverOptions};
pub use sweep::{Sweep, SweepSpec};
