//! The FMI 2.0 Co-Simulation boundary of the touchdown FMUs.
pub mod types;
pub mod uri;

pub use types::*;
