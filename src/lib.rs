//! touchdown.fmu: the FMI 2.0 Co-Simulation unit of the touchdown lander simulation. This crate
//! is the thin FMI boundary over the `Simulation` API (`touchdown-sim`); the physics lives in
//! `touchdown-model` and `touchdown-core`. It writes no `unsafe` code: the 34 exported functions
//! are the expansion of touchdown-fmi2's `export_fmi2!` (in [`fmi`]).
#![forbid(unsafe_code)]
pub mod fmi;
pub mod vars;
