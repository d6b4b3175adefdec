//! The only module that touches faer (its API changes between minor versions).
pub mod eigen;
