//! PLACEHOLDER (session 1 scaffolding, owned by the vehicle/config work).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vehicle {}
