//! The FMI 2.0 Co-Simulation interface of touchdown.fmu: the touchdown model
//! ([`instance::TouchdownFmu`], safe Rust) served by the generic FMI layer touchdown-fmi2, whose
//! macro exports the 34 common and co-simulation functions unprefixed from the cdylib
//! (`#[no_mangle] extern "C"`; a linker version script written by `build.rs` keeps every other
//! symbol local). This crate writes no `unsafe` code: the macro's expansion below is the only
//! unsafe code in it.
//!
//! touchdown-fmi2 checks the pointers and arrays, the state machine (the FMI 2.0 co-simulation
//! table), catches panics (`fmi2Fatal`), logs through the importer's logger with the format
//! `"%s"`, and keeps the FMU-state envelope; see its crate documentation.
//!
//! Directional derivatives (`providesDirectionalDerivative = true`): the outputs' feedthrough of
//! the inputs between steps, analytic (`TouchdownFmu::get_directional_derivative`).
//! Input derivatives (`canInterpolateInputs = true`) and output derivatives
//! (`maxOutputDerivativeOrder = 2`): see `TouchdownFmu::set_real_input_derivatives` and
//! `get_real_output_derivatives` (issue 12 item 3). Not supported (logged, `fmi2Error`):
//! `fmi2CancelStep` (`canRunAsynchronuously = false`).

pub mod instance;
pub mod state;
pub use touchdown_fmi2::{types, uri};

pub use instance::TouchdownFmu;
pub use types::*;

touchdown_fmi2::export_fmi2!(TouchdownFmu);
