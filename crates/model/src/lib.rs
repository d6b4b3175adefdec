//! The lander model built from a vehicle description.
#![forbid(unsafe_code)]
pub mod cases;
pub mod error;
pub mod lander;
pub mod leg;
pub mod linear;
pub mod vehicle;
