//! Small fixed-size 3-D math: Cardan 1-2-3 angles, their rate matrices, skew matrices.
//!
//! Convention (vehicle.md section 1): `A = R_x(theta1) R_y(theta2) R_z(theta3)` maps body-frame
//! components to global ones; the global angular velocity is `omega = K(theta) theta_dot` and the
//! body-frame one `omega_bar = B(theta) theta_dot` with `B = A^T K`.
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
    let (s, c) = a.sin_cos();
    M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
#[inline]
pub fn rot_y(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
#[inline]
pub fn rot_z(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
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
    let (s1, c1) = th.x.sin_cos();
    let (s2, c2) = th.y.sin_cos();
    M3::new(1.0, 0.0, s2, 0.0, c1, -s1 * c2, 0.0, s1, c1 * c2)
}

/// `B(theta) = A^T K`: body-frame angular velocity from angle rates.
#[inline]
pub fn cardan_b(th: &V3) -> M3 {
    let (s2, c2) = th.y.sin_cos();
    let (s3, c3) = th.z.sin_cos();
    M3::new(c2 * c3, s3, 0.0, -c2 * s3, c3, 0.0, s2, 0.0, 1.0)
}

/// `B_dot(theta, theta_dot) * theta_dot`: the velocity-dependent part of `omega_bar_dot`.
#[inline]
pub fn cardan_bdot_thd(th: &V3, thd: &V3) -> V3 {
    let (s2, c2) = th.y.sin_cos();
    let (s3, c3) = th.z.sin_cos();
    let (d1, d2, d3) = (thd.x, thd.y, thd.z);
    V3::new(
        (-s2 * c3 * d2 - c2 * s3 * d3) * d1 + c3 * d3 * d2,
        (s2 * s3 * d2 - c2 * c3 * d3) * d1 - s3 * d3 * d2,
        c2 * d2 * d1,
    )
}

/// Cardan 1-2-3 angles of a rotation matrix (`theta2` in (-pi/2, pi/2)).
pub fn cardan_from_matrix(a: &M3) -> V3 {
    // A = Rx Ry Rz: A[0,2] = s2, A[1,2] = -s1 c2, A[2,2] = c1 c2, A[0,0] = c2 c3, A[0,1] = -c2 s3.
    let th2 = a[(0, 2)].clamp(-1.0, 1.0).asin();
    let th1 = (-a[(1, 2)]).atan2(a[(2, 2)]);
    let th3 = (-a[(0, 1)]).atan2(a[(0, 0)]);
    V3::new(th1, th2, th3)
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
    fn angles_round_trip() {
        let th = V3::new(-0.2, 0.5, 2.9);
        assert!((cardan_from_matrix(&cardan_a(&th)) - th).norm() < 1e-13);
    }
}
