//! Control of the shaker as a vibration-test machine (issue #19): measuring tracking
//! across a band, model-based feedforward, reference generation and drive iteration
//! (iterative learning control). docs/control.md shows how they are used and what they
//! achieve.
//!
//! - [`fit`]: amplitude and phase of a response at a known frequency (least squares over
//!   whole periods);
//! - [`band`]: the amplitude the stroke and the valve allow per frequency, and the figures
//!   of one sine run;
//! - [`feedforward`]: the inverse of the valve-controlled cylinder (flow inversion
//!   through the valve's square-root law, hydraulic stiffness, spool and coil dynamics);
//! - [`reference`]: band-limited random (multisine) profiles with exact derivatives;
//! - [`ilc`]: the drive update of time-waveform replication.

pub mod band;
pub mod feedforward;
pub mod fit;
pub mod ilc;
pub mod reference;
