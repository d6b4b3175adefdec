//! The model crate's error: what can go wrong building a lander or placing it.
use crate::vehicle::VehicleError;

/// Errors of building or initialising the lander. Every message names the part, leg or
/// parameter at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// More modes than the modal data carry.
    #[error("modes = {modes}: at most {max} modes per flexible body")]
    TooManyModes { modes: usize, max: usize },
    /// Flexible bodies with the hand-reduced joint set.
    #[error("flexible bodies (modes > 0) need the paper's joint topology (Redundant): their joints sit on the FE interface nodes A+, A-, B, C")]
    FlexNeedsRedundant,
    /// A part of the vehicle (an FE model, a modal file, a spring table) cannot be used; `what`
    /// names it (`flex.main_strut`, `spring.stiffness`, `main strut`, ...).
    #[error("{what}: {reason}")]
    Part { what: String, reason: String },
    /// The vehicle file's data (e.g. a modal file) failed its checks.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A leg's joints or kinematics (leg numbers 1..=4).
    #[error("leg {leg}: {reason}")]
    Leg { leg: usize, reason: String },
    /// The vehicle cannot be placed as asked (e.g. a vertical deck).
    #[error("{0}")]
    Placement(String),
}

impl ModelError {
    pub(crate) fn part(what: impl Into<String>, reason: impl std::fmt::Display) -> ModelError {
        ModelError::Part { what: what.into(), reason: reason.to_string() }
    }
    pub(crate) fn leg(k: usize, reason: impl Into<String>) -> ModelError {
        ModelError::Leg { leg: k + 1, reason: reason.into() }
    }
}
