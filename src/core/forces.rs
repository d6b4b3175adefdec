//! Force laws of the lander, as pure functions with analytic derivatives.
//! Parameter structs are shared with the vehicle description.
use serde::{Deserialize, Serialize};

/// Adams IMPACT contact of a sphere against a plane (vehicle.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// k, N/m^e.
    pub stiffness: f64,
    /// e (dimensionless, >= 1).
    pub exponent: f64,
    /// c_max, N s/m.
    pub damping: f64,
    /// d_max: penetration over which the damping ramps in, m.
    pub dmax: f64,
    /// Footpad sphere radius, m.
    pub radius: f64,
}

/// Adams' regularised Coulomb friction (vehicle.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    pub mu_static: f64,
    pub mu_dynamic: f64,
    /// v_s, m/s.
    pub v_stiction: f64,
    /// v_d, m/s.
    pub v_friction: f64,
}

/// Thrust aftereffect profile `f(t) = p0 + sum p_i tanh(alpha_i t + beta_i)` (paper eq. 1, n = 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrustProfile {
    pub p0: f64,
    pub p: [f64; 3],
    pub alpha: [f64; 3],
    pub beta: [f64; 3],
}

/// Wind-load model `f_w = 0.5 rho v^2 C_w S` at height `height` on the cabin axis (section 7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindParams {
    /// Air density, kg/m^3.
    pub density: f64,
    /// Drag coefficient C_w.
    pub cw: f64,
    /// Windward area S, m^2.
    pub area: f64,
    /// Centre of pressure, z_B in m.
    pub height: f64,
}
