//! The lander model built from a vehicle description.
pub mod cases;
pub mod config;
pub mod lander;
pub mod linear;
pub mod vehicle;
