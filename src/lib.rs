//! touchdown.fmu: the FMI 2.0 Co-Simulation unit of the touchdown lander simulation. This crate
//! is the thin FMI boundary over the `Simulation` API (`touchdown-sim`); the physics lives in
//! `touchdown-model` and `touchdown-core`.
pub mod fmi;
pub mod packaging;
pub mod vars;
