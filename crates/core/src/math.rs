//! Small fixed-size 3-D math: Cardan 1-2-3 angles, their rate matrices, skew matrices.
//!
//! Convention (vehicle.md section 1): `A = R_x(theta1) R_y(theta2) R_z(theta3)` maps body-frame
//! components to global ones; the global angular velocity is `omega = K(theta) theta_dot` and the
//! body-frame one `omega_bar = B(theta) theta_dot` with `B = A^T K`.
use crate::fmath;
use nalgebra::{Matrix3, Vector3};

pub type V3 = Vector3<f64>;
pub type M3 = Matrix3<f64>;

/// Skew-symmetric cross-product matrix: `skew(a) b = a x b`.
#[inline]
pub fn skew(a: &V3) -> M3 {
    M3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

#[inline]
pub fn rot_x(a: f64) -> M3 {
    let (s, c) = fmath::sin_cos(a);
    M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
#[inline]
pub fn rot_y(a: f64) -> M3 {
    let (s, c) = fmath::sin_cos(a);
    M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
#[inline]
pub fn rot_z(a: f64) -> M3 {
    let (s, c) = fmath::sin_cos(a);
    M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation matrix of Cardan 1-2-3 angles.
#[inline]
pub fn cardan_a(th: &V3) -> M3 {
    rot_x(th.x) * rot_y(th.y) * rot_z(th.z)
}

/// `K(theta)`: global angular velocity from angle rates.
#[inline]
pub fn cardan_k(th: &V3) -> M3 {
    let (s1, c1) = fmath::sin_cos(th.x);
    let (s2, c2) = fmath::sin_cos(th.y);
    M3::new(1.0, 0.0, s2, 0.0, c1, -s1 * c2, 0.0, s1, c1 * c2)
}

/// `B(theta) = A^T K`: body-frame angular velocity from angle rates.
#[inline]
pub fn cardan_b(th: &V3) -> M3 {
    let (s2, c2) = fmath::sin_cos(th.y);
    let (s3, c3) = fmath::sin_cos(th.z);
    M3::new(c2 * c3, s3, 0.0, -c2 * s3, c3, 0.0, s2, 0.0, 1.0)
}

/// `B_dot(theta, theta_dot) * theta_dot`: the velocity-dependent part of `omega_bar_dot`.
#[inline]
pub fn cardan_bdot_thd(th: &V3, thd: &V3) -> V3 {
    let (s2, c2) = fmath::sin_cos(th.y);
    let (s3, c3) = fmath::sin_cos(th.z);
    let (d1, d2, d3) = (thd.x, thd.y, thd.z);
    V3::new((-s2 * c3 * d2 - c2 * s3 * d3) * d1 + c3 * d3 * d2, (s2 * s3 * d2 - c2 * c3 * d3) * d1 - s3 * d3 * d2, c2 * d2 * d1)
}

/// Cardan 1-2-3 angles of a rotation matrix: `theta2` in [-pi/2, pi/2], `theta1`, `theta3` in
/// [-pi, pi]. At the singularity (`|theta2| = pi/2` to round-off, `cos theta2 < 1e-12`) only
/// `theta1 + theta3` (at `+pi/2`) or `theta1 - theta3` (at `-pi/2`) is defined: `theta3 = 0`
/// is returned and `theta1` carries the whole angle.
pub fn cardan_from_matrix(a: &M3) -> V3 {
    // A = Rx Ry Rz: A[0,2] = s2, A[1,2] = -s1 c2, A[2,2] = c1 c2, A[0,0] = c2 c3, A[0,1] = -c2 s3.
    let th2 = fmath::asin(a[(0, 2)].clamp(-1.0, 1.0));
    if fmath::hypot(a[(1, 2)], a[(2, 2)]) < 1e-12 {
        // theta3 = 0: A = Rx(theta1) Ry(+-pi/2), whose second column is (0, c1, s1).
        return V3::new(fmath::atan2(a[(2, 1)], a[(1, 1)]), th2, 0.0);
    }
    let th1 = fmath::atan2(-a[(1, 2)], a[(2, 2)]);
    let th3 = fmath::atan2(-a[(0, 1)], a[(0, 0)]);
    V3::new(th1, th2, th3)
}

/// `|theta2|` beyond which a body's Cardan angles are re-based ([`rebase_cardan`]): 45 deg, half
/// way to the singularity at 90 deg (`cos theta2 = 0.71`: `K` well conditioned, the angle rates
/// at most 1.4 times the angular velocity; a step of the largest size turns a body by far less
/// than the 45 deg left), and far above the 9.5 deg the bodies reach in the paper's landings
/// (so those are never re-based). A tumbling body conserves energy better than with 60 deg
/// (measured, `crates/sim/tests/rigid_free_motion.rs`: 1.6e-4 against 7.5e-4 at tol 1e-6).
pub const REBASE_THETA2: f64 = std::f64::consts::FRAC_PI_4;

/// Whether Cardan angles `th` are to be re-based: `|theta2| > 45 deg` (the singularity is at
/// 90 deg), or `|theta1|` or `|theta3|` beyond pi (no singularity, but the angles of a spinning
/// body would grow without bound, and the integrator's error scale grows with `|q|`).
pub fn needs_rebase(th: &V3) -> bool {
    th.y.abs() > REBASE_THETA2 || th.x.abs() > std::f64::consts::PI || th.z.abs() > std::f64::consts::PI
}

/// A change of a body's orientation coordinates (a re-basing): the body's rotation is
/// `A = base A(theta)` with Cardan angles `theta` relative to a reference orientation `base`;
/// re-basing at `theta` makes `base A(theta)` the new reference and the new angles zero. The
/// rates and accelerations are mapped so that the body-frame angular velocity and angular
/// acceleration are unchanged: `theta_dot' = B(theta) theta_dot` (`B(0) = I`), and
/// `theta_ddot' = B(theta) theta_ddot + B_dot(theta) theta_dot - B_dot(0) theta_dot'`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CardanRebase {
    /// The new reference orientation `base A(theta)` (re-orthonormalised).
    pub base: M3,
    /// The new angle rates `B(theta) theta_dot`.
    pub thd: V3,
    b: M3,
    offset: V3,
}

/// The re-basing of Cardan angles `th` (rates `thd`) relative to `base` (see [`CardanRebase`]).
pub fn rebase_cardan(base: &M3, th: &V3, thd: &V3) -> CardanRebase {
    let r = base * cardan_a(th);
    // One Newton-Schulz step keeps the product of many re-basings orthonormal to round-off.
    let r = r * 1.5 - r * r.transpose() * r * 0.5;
    let b = cardan_b(th);
    let thd_new = b * thd;
    let offset = cardan_bdot_thd(th, thd) - cardan_bdot_thd(&V3::zeros(), &thd_new);
    CardanRebase { base: r, thd: thd_new, b, offset }
}

impl CardanRebase {
    /// An angle acceleration (or the generalized-alpha acceleration-like variable, mapped by the
    /// same affine map) in the new coordinates.
    pub fn accel(&self, thdd: &V3) -> V3 {
        self.b * thdd + self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_angle_rate(th: V3, thd: V3) -> (V3, V3) {
        // Numerical angular velocity from A(t) = A(theta + t thd): skew(omega) = A_dot A^T.
        let h = 1e-6;
        let a0 = cardan_a(&th);
        let ap = cardan_a(&(th + thd * h));
        let am = cardan_a(&(th - thd * h));
        let ad = (ap - am) / (2.0 * h);
        let w = ad * a0.transpose();
        let wb = a0.transpose() * ad;
        (V3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]), V3::new(wb[(2, 1)], wb[(0, 2)], wb[(1, 0)]))
    }

    #[test]
    fn k_and_b_match_numerical_angular_velocity() {
        let th = V3::new(0.3, -0.4, 1.1);
        let thd = V3::new(0.7, -1.3, 0.2);
        let (w, wb) = fd_angle_rate(th, thd);
        assert!((cardan_k(&th) * thd - w).norm() < 1e-8);
        assert!((cardan_b(&th) * thd - wb).norm() < 1e-8);
        assert!((cardan_a(&th).transpose() * cardan_k(&th) - cardan_b(&th)).norm() < 1e-14);
    }

    #[test]
    fn bdot_matches_numerical_derivative() {
        let th = V3::new(0.3, -0.4, 1.1);
        let thd = V3::new(0.7, -1.3, 0.2);
        let h = 1e-6;
        let bd = (cardan_b(&(th + thd * h)) - cardan_b(&(th - thd * h))) / (2.0 * h);
        assert!((bd * thd - cardan_bdot_thd(&th, &thd)).norm() < 1e-8);
    }

    #[test]
    fn angles_at_the_singularity() {
        // theta2 = +-90 deg: only theta1 +- theta3 is defined; theta3 = 0 is reported.
        for (th2, comb) in [(std::f64::consts::FRAC_PI_2, 1.0), (-std::f64::consts::FRAC_PI_2, -1.0)] {
            let th = V3::new(0.4, th2, 0.7);
            let a = cardan_a(&th);
            let back = cardan_from_matrix(&a);
            assert_eq!(back.z, 0.0);
            assert!((back.x - (0.4 + comb * 0.7)).abs() < 1e-12, "{back}");
            assert!((cardan_a(&back) - a).norm() < 1e-12);
        }
    }

    /// A re-basing keeps the rotation, the angular velocity and the angular acceleration.
    #[test]
    fn rebase_keeps_rotation_velocity_and_acceleration() {
        let base = cardan_a(&V3::new(-0.7, 1.2, 2.5));
        let th = V3::new(0.3, 1.1, -2.0);
        let thd = V3::new(0.7, -1.3, 0.2);
        let thdd = V3::new(-0.4, 0.9, 1.7);
        let rb = rebase_cardan(&base, &th, &thd);
        assert!((rb.base - base * cardan_a(&th)).norm() < 1e-14);
        assert!((rb.base.transpose() * rb.base - M3::identity()).norm() < 1e-15);
        // Global angular velocity: base K(theta) theta_dot = base' K(0) theta_dot'.
        let w_old = base * cardan_k(&th) * thd;
        let w_new = rb.base * cardan_k(&V3::zeros()) * rb.thd;
        assert!((w_old - w_new).norm() < 1e-14);
        // Body-frame angular acceleration B thdd + Bdot thd.
        let thdd_new = rb.accel(&thdd);
        let wd_old = cardan_b(&th) * thdd + cardan_bdot_thd(&th, &thd);
        let wd_new = thdd_new + cardan_bdot_thd(&V3::zeros(), &rb.thd);
        assert!((wd_old - wd_new).norm() < 1e-14);
        assert!(needs_rebase(&th) && !needs_rebase(&V3::zeros()) && !needs_rebase(&V3::new(3.0, 0.7, -3.0)));
        assert!(needs_rebase(&V3::new(3.2, 0.0, 0.0)) && needs_rebase(&V3::new(0.0, 0.0, -3.2)));
    }

    #[test]
    fn angles_round_trip() {
        let th = V3::new(-0.2, 0.5, 2.9);
        assert!((cardan_from_matrix(&cardan_a(&th)) - th).norm() < 1e-13);
    }
}
