//! Force laws of the lander, as pure functions with analytic derivatives.
//! Parameter structs are shared with the vehicle description.
use crate::fmath;
use nalgebra::{Matrix3, Vector3};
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

/// Checks that `v` is finite, naming `field` otherwise.
fn finite(field: &str, v: f64) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{field} must be finite, got {v}"))
    }
}

/// Checks that `v` is finite and `> 0`.
fn positive(field: &str, v: f64) -> Result<(), String> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(format!("{field} must be > 0, got {v}"))
    }
}

/// Checks that `v` is finite and `>= 0`.
fn non_negative(field: &str, v: f64) -> Result<(), String> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{field} must be >= 0, got {v}"))
    }
}

/// Adams' cubic `STEP(x, x0, h0, x1, h1)`: `h0` for `x <= x0`, `h1` for `x >= x1`, else
/// `h0 + (h1 - h0) u^2 (3 - 2u)` with `u = (x - x0)/(x1 - x0)`. C1 continuous.
///
/// Returns `(value, d value / dx)`. Requires `x0 < x1` (for `x0 >= x1` it is a jump at `x0`).
/// Units: `h` in any unit, the derivative in that unit per unit of `x`.
#[inline]
pub fn step(x: f64, x0: f64, h0: f64, x1: f64, h1: f64) -> (f64, f64) {
    if x <= x0 {
        (h0, 0.0)
    } else if x >= x1 {
        (h1, 0.0)
    } else {
        let w = x1 - x0;
        let u = (x - x0) / w;
        let dh = h1 - h0;
        (h0 + dh * u * u * (3.0 - 2.0 * u), dh * 6.0 * u * (1.0 - u) / w)
    }
}

/// Result of the IMPACT contact law for one penetration state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impact {
    /// Normal force `F_n >= 0`, N (pushes the bodies apart).
    pub force: f64,
    /// `dF_n / d delta`, N/m (zero where the force is zero or clipped).
    pub d_ddelta: f64,
    /// `dF_n / d delta_dot`, N s/m (zero where the force is zero or clipped).
    pub d_ddot: f64,
    /// True when `max(0, .)` cut off a negative (pulling) force while in contact.
    pub clipped: bool,
    /// Elastic energy stored in the contact spring, `k delta^(e+1) / (e+1)`, J (0 without contact).
    pub stored: f64,
}

/// Adams IMPACT normal force (vehicle.md section 5) for penetration `delta` (m, > 0 in contact)
/// and its rate `delta_dot` (m/s, > 0 penetrating further):
/// `F = max(0, k delta^e + STEP(delta, 0, 0, d_max, c_max) delta_dot)` for `delta > 0`, else 0.
/// With analytic partial derivatives; no allocation.
#[inline]
pub fn impact(delta: f64, delta_dot: f64, p: &ContactParams) -> Impact {
    if delta <= 0.0 {
        return Impact { force: 0.0, d_ddelta: 0.0, d_ddot: 0.0, clipped: false, stored: 0.0 };
    }
    let e = p.exponent;
    let de1 = fmath::powf(delta, e - 1.0);
    let elastic = p.stiffness * de1 * delta;
    let d_elastic = p.stiffness * e * de1;
    let stored = elastic * delta / (e + 1.0);
    let (c, dc) = step(delta, 0.0, 0.0, p.dmax, p.damping);
    let f = elastic + c * delta_dot;
    if f < 0.0 {
        Impact { force: 0.0, d_ddelta: 0.0, d_ddot: 0.0, clipped: true, stored }
    } else {
        Impact { force: f, d_ddelta: d_elastic + dc * delta_dot, d_ddot: c, clipped: false, stored }
    }
}

impl ContactParams {
    /// Reference footpad contact (vehicle.md section 5): `k = 1e8 N/m^2`, `e = 2`,
    /// `c_max = 1e7 N s/m`, `d_max = 1e-4 m`, sphere radius 0.20 m.
    pub fn reference() -> Self {
        ContactParams { stiffness: 1e8, exponent: 2.0, damping: 1e7, dmax: 1e-4, radius: 0.2 }
    }

    /// Checks the parameters; the error message names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        positive("contact.stiffness", self.stiffness)?;
        finite("contact.exponent", self.exponent)?;
        if self.exponent < 1.0 {
            return Err(format!("contact.exponent must be >= 1, got {}", self.exponent));
        }
        non_negative("contact.damping", self.damping)?;
        positive("contact.dmax", self.dmax)?;
        positive("contact.radius", self.radius)
    }
}

/// Friction coefficient `mu(v)` of Adams' regularised Coulomb law (vehicle.md section 5) and
/// `d mu / dv` (s/m), for slip speed `v` (m/s, `>= 0`):
/// `STEP(v, -v_s, -mu_s, v_s, mu_s)` below `v_s` (so `mu(0) = 0`, slope `1.5 mu_s / v_s`),
/// `STEP(v, v_s, mu_s, v_d, mu_d)` up to `v_d`, `mu_d` above. Negative `v` gives the odd
/// extension `mu(-v) = -mu(v)`.
#[inline]
pub fn friction_mu(v: f64, p: &FrictionParams) -> (f64, f64) {
    if v < 0.0 {
        let (m, d) = friction_mu(-v, p);
        return (-m, d);
    }
    if v < p.v_stiction {
        // STEP(v, -vs, -mus, vs, mus) simplifies to mus w (3 - w^2) / 2, w = v / vs.
        let w = v / p.v_stiction;
        (0.5 * p.mu_static * w * (3.0 - w * w), 1.5 * p.mu_static / p.v_stiction * (1.0 - w * w))
    } else {
        step(v, p.v_stiction, p.mu_static, p.v_friction, p.mu_dynamic)
    }
}

/// Friction force with its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Friction force, N: `-mu(|v_t|) f_n v_t / |v_t|` (zero at zero slip).
    pub force: Vector3<f64>,
    /// `d force / d v_t`, N s/m (3x3; `-f_n mu'(0) I` at zero slip).
    pub d_dvt: Matrix3<f64>,
    /// `d force / d f_n`, dimensionless vector.
    pub d_dfn: Vector3<f64>,
}

/// Regularised Coulomb friction force for tangential slip velocity `vt` (m/s, in the contact
/// plane) and normal force `fn_ >= 0` (N): `F = -mu(|vt|) fn vt/|vt|`.
///
/// Writing `F = -fn g(v) vt` with `g = mu(v)/v`, the Jacobian is
/// `dF/dvt = -fn [g I + (mu' - g) n n^T]`, `n = vt/|vt|`. Below `v_s`,
/// `g = mu_s (3 - w^2) / (2 v_s)` and `mu' - g = -mu_s w^2 / v_s` (`w = v/v_s`), so
/// `dF/dvt = -fn [g I - (mu_s / v_s^3) vt vt^T]`: evaluated in this form there is no division
/// by `|vt|`, no NaN at zero slip, and the limit `-fn (1.5 mu_s / v_s) I` is reached smoothly.
/// No allocation.
#[inline]
pub fn friction_force(vt: &Vector3<f64>, fn_: f64, p: &FrictionParams) -> Friction {
    let v2 = vt.norm_squared();
    let vs = p.v_stiction;
    let (g, dd) = if v2 < vs * vs {
        // dF/dvt = -fn [g I + h vt vt^T], h = -mu_s / vs^3.
        let g = 0.5 * p.mu_static / vs * (3.0 - v2 / (vs * vs));
        (g, -p.mu_static / (vs * vs * vs))
    } else {
        let v = v2.sqrt();
        let (mu, dmu) = friction_mu(v, p);
        let g = mu / v;
        (g, (dmu - g) / v2)
    };
    let force = -fn_ * g * vt;
    let d_dvt = -fn_ * (Matrix3::identity() * g + dd * vt * vt.transpose());
    Friction { force, d_dvt, d_dfn: -g * vt }
}

impl FrictionParams {
    /// Reference footpad friction (vehicle.md section 5): `mu_s = 0.6`, `mu_d = 0.4`,
    /// `v_s = 0.1 m/s`, `v_d = 1.0 m/s`.
    pub fn reference() -> Self {
        FrictionParams { mu_static: 0.6, mu_dynamic: 0.4, v_stiction: 0.1, v_friction: 1.0 }
    }

    /// Checks the parameters; the error message names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        non_negative("friction.mu_static", self.mu_static)?;
        non_negative("friction.mu_dynamic", self.mu_dynamic)?;
        positive("friction.v_stiction", self.v_stiction)?;
        finite("friction.v_friction", self.v_friction)?;
        if self.v_friction <= self.v_stiction {
            return Err(format!("friction.v_friction ({}) must be > friction.v_stiction ({})", self.v_friction, self.v_stiction));
        }
        Ok(())
    }
}

impl ThrustProfile {
    /// Reference aftereffect (vehicle.md section 6): `p0 = 0.5`, `p = (-0.25, -0.15, -0.10)`,
    /// `alpha = (28.7, 24.5, 17.0) 1/s`, `beta = (-8.61, -22.05, -27.2)`.
    pub fn reference() -> Self {
        ThrustProfile { p0: 0.5, p: [-0.25, -0.15, -0.10], alpha: [28.7, 24.5, 17.0], beta: [-8.61, -22.05, -27.2] }
    }

    /// Normalised thrust `f(t) = p0 + sum p_i tanh(alpha_i t + beta_i)` at `t` s after cut-off
    /// (dimensionless; multiply by `T0`).
    #[inline]
    pub fn f(&self, t: f64) -> f64 {
        let mut s = self.p0;
        for i in 0..3 {
            s += self.p[i] * fmath::tanh(self.alpha[i] * t + self.beta[i]);
        }
        s
    }

    /// `df/dt = sum p_i alpha_i sech^2(alpha_i t + beta_i)`, 1/s.
    #[inline]
    pub fn df(&self, t: f64) -> f64 {
        let mut s = 0.0;
        for i in 0..3 {
            let c = fmath::cosh(self.alpha[i] * t + self.beta[i]);
            s += self.p[i] * self.alpha[i] / (c * c);
        }
        s
    }

    /// Checks the parameters (all finite, `alpha_i >= 0`); the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        finite("thrust.p0", self.p0)?;
        for i in 0..3 {
            finite(&format!("thrust.p[{i}]"), self.p[i])?;
            non_negative(&format!("thrust.alpha[{i}]"), self.alpha[i])?;
            finite(&format!("thrust.beta[{i}]"), self.beta[i])?;
        }
        Ok(())
    }
}

impl WindParams {
    /// Reference wind (vehicle.md section 7): `rho = 1.29 kg/m^3`, `C_w = 0.9`, `S = 45.3 m^2`,
    /// centre of pressure at `z_B = 7.70 m`.
    pub fn reference() -> Self {
        WindParams { density: 1.29, cw: 0.9, area: 45.3, height: 7.70 }
    }

    /// Wind force `0.5 rho v |v| C_w S`, N, for wind speed `speed` (m/s); the sign follows the
    /// speed's, so `force(10.0) = 2629.7 N` with the reference values.
    #[inline]
    pub fn force(&self, speed: f64) -> f64 {
        0.5 * self.density * speed * speed.abs() * self.cw * self.area
    }

    /// Checks the parameters (density, C_w, area >= 0, height finite); the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        non_negative("wind.density", self.density)?;
        non_negative("wind.cw", self.cw)?;
        non_negative("wind.area", self.area)?;
        finite("wind.height", self.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central difference of a scalar function.
    fn cd(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
    }

    #[test]
    fn step_values_and_derivative() {
        assert_eq!(step(-1.0, 0.0, 2.0, 1.0, 5.0), (2.0, 0.0));
        assert_eq!(step(1.5, 0.0, 2.0, 1.0, 5.0), (5.0, 0.0));
        let (v, d) = step(0.5, 0.0, 2.0, 1.0, 5.0);
        assert!((v - 3.5).abs() < 1e-15 && (d - 4.5).abs() < 1e-14);
        for k in 1..40 {
            let x = 0.2 + 1.6 * k as f64 / 40.0;
            let fd = cd(|x| step(x, 0.2, -1.0, 1.8, 3.0).0, x, 1e-6);
            assert!(close(fd, step(x, 0.2, -1.0, 1.8, 3.0).1, 1e-7, 1e-8), "x={x}");
        }
        // C1 at the ends: the slope vanishes there.
        assert!(step(0.2 + 1e-9, 0.2, -1.0, 1.8, 3.0).1.abs() < 1e-7);
        assert!(step(1.8 - 1e-9, 0.2, -1.0, 1.8, 3.0).1.abs() < 1e-7);
    }

    #[test]
    fn impact_check_value_23_kn() {
        let p = ContactParams::reference();
        let i = impact(15.17e-3, 0.0, &p);
        assert!((i.force - 23.0e3).abs() < 50.0, "F = {}", i.force);
        assert!((i.force - 1e8 * 15.17e-3f64.powi(2)).abs() < 1e-6);
        assert!(!i.clipped);
        assert!((i.stored - 1e8 * 15.17e-3f64.powi(3) / 3.0).abs() < 1e-9);
        // Damping saturates beyond d_max.
        assert_eq!(i.d_ddot, 1e7);
    }

    #[test]
    fn impact_no_contact_and_clipping() {
        let p = ContactParams::reference();
        let z = impact(-1e-3, -5.0, &p);
        assert_eq!((z.force, z.d_ddelta, z.d_ddot, z.clipped, z.stored), (0.0, 0.0, 0.0, false, 0.0));
        assert_eq!(impact(0.0, 3.0, &p).force, 0.0);
        // Separating fast: damping would pull, max(0, .) clips.
        let c = impact(1e-3, -1.0, &p);
        assert!(c.clipped && c.force == 0.0 && c.d_ddelta == 0.0 && c.d_ddot == 0.0);
        assert!(c.stored > 0.0);
        assert!(impact(f64::NAN, 0.0, &p).force.is_nan(), "NaN must propagate");
    }

    #[test]
    fn impact_derivatives_match_finite_differences() {
        for p in [ContactParams::reference(), ContactParams { exponent: 1.5, ..ContactParams::reference() }] {
            for &delta in &[2e-5, 5e-5, 9.9e-5, 1.5e-4, 3e-3, 1.517e-2] {
                for &dd in &[-0.05, 0.0, 0.3, 1.8] {
                    let i = impact(delta, dd, &p);
                    if i.clipped || impact(delta, dd - 1e-6, &p).clipped {
                        continue;
                    }
                    let hd = 1e-4 * delta.min((delta - p.dmax).abs());
                    // Round-off floor of a central difference of a force of size |F|.
                    let ro = 4.0 * f64::EPSILON * i.force.abs() / hd;
                    let fd_d = cd(|x| impact(x, dd, &p).force, delta, hd);
                    let fd_v = cd(|v| impact(delta, v, &p).force, dd, 1e-6);
                    assert!(close(fd_d, i.d_ddelta, 1e-6, ro), "delta={delta} dd={dd}: {fd_d} vs {}", i.d_ddelta);
                    assert!(close(fd_v, i.d_ddot, 1e-7, 1e-6), "delta={delta} dd={dd}");
                    // Stored energy is the integral of the elastic part: d stored / d delta = k delta^e.
                    let fd_s = cd(|x| impact(x, 0.0, &p).stored, delta, hd);
                    assert!(close(fd_s, p.stiffness * fmath::powf(delta, p.exponent), 1e-6, 1e-9));
                }
            }
        }
    }

    #[test]
    fn contact_validation_names_field() {
        assert!(ContactParams::reference().validate().is_ok());
        let r = ContactParams::reference();
        let e = ContactParams { stiffness: 0.0, ..r }.validate().unwrap_err();
        assert!(e.contains("stiffness"), "{e}");
        let e = ContactParams { exponent: 0.5, ..r }.validate().unwrap_err();
        assert!(e.contains("exponent"), "{e}");
        let e = ContactParams { dmax: -1.0, ..r }.validate().unwrap_err();
        assert!(e.contains("dmax"), "{e}");
        let e = ContactParams { radius: f64::NAN, ..r }.validate().unwrap_err();
        assert!(e.contains("radius"), "{e}");
        let e = ContactParams { damping: -1.0, ..r }.validate().unwrap_err();
        assert!(e.contains("damping"), "{e}");
    }

    #[test]
    fn friction_mu_values_and_slopes() {
        let p = FrictionParams::reference();
        assert_eq!(friction_mu(0.0, &p), (0.0, 1.5 * 0.6 / 0.1));
        // The closed form equals the Adams STEP below v_s.
        for k in 0..20 {
            let v = 0.1 * k as f64 / 20.0;
            let s = step(v, -0.1, -0.6, 0.1, 0.6);
            let m = friction_mu(v, &p);
            assert!(close(m.0, s.0, 1e-14, 1e-15) && close(m.1, s.1, 1e-12, 1e-12), "v={v}");
        }
        assert!(close(friction_mu(0.1, &p).0, 0.6, 1e-15, 0.0));
        assert!(close(friction_mu(0.55, &p).0, 0.5, 1e-15, 0.0));
        assert_eq!(friction_mu(1.0, &p).0, 0.4);
        assert_eq!(friction_mu(7.0, &p), (0.4, 0.0));
        for k in 1..300 {
            let v = 1.5 * k as f64 / 300.0 + 1e-4;
            let fd = cd(|v| friction_mu(v, &p).0, v, 1e-7);
            assert!(close(fd, friction_mu(v, &p).1, 1e-6, 1e-6), "v={v}");
        }
        // Continuity at v_s and v_d (value and slope).
        for v in [0.1, 1.0] {
            let (a, b) = (friction_mu(v - 1e-10, &p), friction_mu(v + 1e-10, &p));
            assert!((a.0 - b.0).abs() < 1e-8 && (a.1 - b.1).abs() < 1e-7, "v={v}");
        }
        // Odd extension.
        assert_eq!(friction_mu(-0.03, &p).0, -friction_mu(0.03, &p).0);
    }

    /// Finite-difference Jacobian of the friction force with respect to vt.
    fn fd_jac(vt: Vector3<f64>, fn_: f64, p: &FrictionParams, h: f64) -> Matrix3<f64> {
        let mut j = Matrix3::zeros();
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = h;
            let col = (friction_force(&(vt + e), fn_, p).force - friction_force(&(vt - e), fn_, p).force) / (2.0 * h);
            j.set_column(c, &col);
        }
        j
    }

    #[test]
    fn friction_force_direction_magnitude_and_jacobian() {
        let p = FrictionParams::reference();
        let fn_ = 23_005.0;
        for &(vx, vy) in &[(0.03, -0.02), (0.07, 0.069), (0.2, 0.1), (-0.6, 0.3), (1.5, -2.0), (0.0999, 0.0)] {
            let vt = Vector3::new(vx, vy, 0.0);
            let fr = friction_force(&vt, fn_, &p);
            let v = vt.norm();
            let mu = friction_mu(v, &p).0;
            // Opposes the slip with magnitude mu fn.
            assert!(close(fr.force.norm(), mu * fn_, 1e-12, 1e-9));
            assert!((fr.force.normalize() + vt / v).norm() < 1e-12);
            let h = 1e-7 * v.max(1e-3);
            let jf = fd_jac(vt, fn_, &p, h);
            assert!((jf - fr.d_dvt).norm() < 1e-5 * fr.d_dvt.norm(), "vt={vt:?}\n{jf}\n{}", fr.d_dvt);
            let fd_n = (friction_force(&vt, fn_ + 1.0, &p).force - friction_force(&vt, fn_ - 1.0, &p).force) / 2.0;
            assert!((fd_n - fr.d_dfn).norm() < 1e-10 * fr.d_dfn.norm().max(1e-12));
        }
    }

    #[test]
    fn friction_at_zero_and_tiny_slip_is_finite_and_smooth() {
        let p = FrictionParams::reference();
        let fn_ = 1000.0;
        let limit = -fn_ * 1.5 * 0.6 / 0.1;
        let z = friction_force(&Vector3::zeros(), fn_, &p);
        assert_eq!(z.force, Vector3::zeros());
        assert_eq!(z.d_dfn, Vector3::zeros());
        assert!((z.d_dvt - Matrix3::identity() * limit).norm() < 1e-14 * limit.abs());
        let vt = Vector3::new(1e-12, -0.7e-12, 0.0);
        let t = friction_force(&vt, fn_, &p);
        assert!(t.force.iter().all(|c| c.is_finite()) && t.d_dvt.iter().all(|c| c.is_finite()));
        assert!((t.d_dvt - Matrix3::identity() * limit).norm() < 1e-9 * limit.abs());
        assert!((t.force - limit * vt).norm() < 1e-9 * (limit * vt).norm());
        // Finite differences with a step far larger than the slip itself still agree.
        let jf = fd_jac(vt, fn_, &p, 1e-8);
        assert!((jf - t.d_dvt).norm() < 1e-6 * limit.abs(), "{jf}");
    }

    #[test]
    fn friction_validation_names_field() {
        let r = FrictionParams::reference();
        assert!(r.validate().is_ok());
        let e = FrictionParams { v_friction: 0.05, ..r }.validate().unwrap_err();
        assert!(e.contains("v_friction") && e.contains("v_stiction"), "{e}");
        let e = FrictionParams { v_stiction: 0.0, ..r }.validate().unwrap_err();
        assert!(e.contains("v_stiction"), "{e}");
        let e = FrictionParams { mu_dynamic: -0.1, ..r }.validate().unwrap_err();
        assert!(e.contains("mu_dynamic"), "{e}");
        let e = FrictionParams { mu_static: f64::INFINITY, ..r }.validate().unwrap_err();
        assert!(e.contains("mu_static"), "{e}");
    }

    #[test]
    fn thrust_check_values() {
        let t = ThrustProfile::reference();
        assert!(t.validate().is_ok());
        let r5 = |x: f64| (x * 1e5).round() / 1e5;
        assert_eq!(r5(t.f(0.0)), 1.0);
        assert_eq!(r5(t.f(0.3)), 0.75);
        assert_eq!(r5(t.f(1.0)), 0.20222);
        assert!((t.f(2.0) - 2.5e-7).abs() < 0.05e-7, "f(2) = {:e}", t.f(2.0));
        // f(0) falls short of 1 by 2 p_i exp(2 beta_i): about 1.66e-8 (first stage dominates).
        let short: f64 = (0..3).map(|i| -2.0 * t.p[i] * fmath::exp(2.0 * t.beta[i])).sum();
        assert!(((1.0 - t.f(0.0)) - short).abs() < 1e-15, "1 - f(0) = {:e}", 1.0 - t.f(0.0));
        assert!(1.0 - t.f(0.0) > 1.6e-8 && 1.0 - t.f(0.0) < 1.7e-8);
    }

    #[test]
    fn thrust_derivative_matches_finite_difference() {
        let t = ThrustProfile::reference();
        for k in 0..=300 {
            let x = -0.2 + 3.0 * k as f64 / 300.0;
            let fd = cd(|x| t.f(x), x, 1e-6);
            assert!(close(fd, t.df(x), 1e-6, 1e-8), "t={x}: {fd} vs {}", t.df(x));
        }
        // Peak decline rate of the first stage: p1 alpha1 at t1 = 0.3 s.
        assert!(close(t.df(0.3), -0.25 * 28.7, 1e-3, 0.0));
        assert!(t.df(1e3).abs() < 1e-300 && t.df(1e3).is_finite());
        let e = ThrustProfile { alpha: [1.0, -1.0, 1.0], ..t }.validate().unwrap_err();
        assert!(e.contains("alpha[1]"), "{e}");
    }

    #[test]
    fn wind_check_value() {
        let w = WindParams::reference();
        assert!(w.validate().is_ok());
        assert!((w.force(10.0) - 2629.7).abs() < 0.05, "{}", w.force(10.0));
        assert_eq!(w.force(-10.0), -w.force(10.0));
        assert_eq!(w.force(0.0), 0.0);
        let e = WindParams { area: -1.0, ..w }.validate().unwrap_err();
        assert!(e.contains("area"), "{e}");
    }
}
