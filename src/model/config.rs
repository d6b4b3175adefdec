//! PLACEHOLDER (session 1 scaffolding, owned by the vehicle/config work): parameters by name.
use crate::model::vehicle::Vehicle;
use crate::sim::RunParams;

/// A resolved setup: the vehicle (with parameter overrides applied) and the run parameters
/// (with the case's defaults applied).
#[derive(Clone, Debug)]
pub struct Setup {
    pub vehicle: Vehicle,
    pub run: RunParams,
}
