//! touchdown: flexible-rigid coupled landing dynamics of a four-legged reusable rocket.
pub mod core;
pub mod model;
pub mod sim;
pub mod cli;
pub mod fmi;
pub mod packaging;
pub mod vars;
