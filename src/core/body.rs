//! Rigid bodies in reference-point coordinates `q = [r, theta]` (paper eqs. 3-12 with no modal
//! coordinates): position of the body frame origin in G and its Cardan 1-2-3 angles.
//!
//! A material point with body-frame position `u` is at `p = r + A u`; its velocity is
//! `r_dot - A skew(u) B theta_dot` and its acceleration
//! `r_ddot - A skew(u) B theta_ddot + A (w x (w x u)) - A skew(u) (B_dot theta_dot)` with
//! `w = B theta_dot` (body frame). The second line is the velocity-dependent part `zeta(u)` that
//! the constraint right-hand side `gamma` and the quadratic velocity vector are built from.
use crate::core::math::{cardan_a, cardan_b, cardan_bdot_thd, cardan_k, skew, M3, V3};
use nalgebra::{Matrix3x6, Matrix6, Vector6};

/// Inertial properties of a rigid body about its frame origin, in body-frame components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment `m c` (c: centre of mass in the body frame), kg m.
    pub first_moment: V3,
    /// Inertia tensor about the frame origin, kg m^2.
    pub inertia: M3,
}

impl RigidInertia {
    /// From mass, centre of mass (body frame) and inertia tensor about the centre of mass.
    pub fn from_com(mass: f64, com: V3, inertia_com: M3) -> Self {
        // Parallel-axis theorem: J_o = J_c + m (|c|^2 I - c c^T).
        let j = inertia_com + (M3::identity() * com.norm_squared() - com * com.transpose()) * mass;
        RigidInertia { mass, first_moment: com * mass, inertia: j }
    }
}

/// Kinematic quantities of one body at one (q, v), computed once per evaluation.
#[derive(Clone, Copy, Debug)]
pub struct BodyKin {
    pub r: V3,
    pub th: V3,
    pub rd: V3,
    pub thd: V3,
    /// Rotation matrix body -> global.
    pub a: M3,
    /// `omega_bar = B theta_dot`.
    pub b: M3,
    /// `omega = K theta_dot`.
    pub k: M3,
    /// Body-frame angular velocity.
    pub wb: V3,
    /// `B_dot theta_dot`.
    pub bdot_thd: V3,
}

impl BodyKin {
    pub fn new(q: &[f64], v: &[f64]) -> Self {
        let r = V3::new(q[0], q[1], q[2]);
        let th = V3::new(q[3], q[4], q[5]);
        let rd = V3::new(v[0], v[1], v[2]);
        let thd = V3::new(v[3], v[4], v[5]);
        let a = cardan_a(&th);
        let b = cardan_b(&th);
        let k = cardan_k(&th);
        BodyKin { r, th, rd, thd, a, b, k, wb: b * thd, bdot_thd: cardan_bdot_thd(&th, &thd) }
    }
    /// Global angular velocity.
    #[inline]
    pub fn omega(&self) -> V3 {
        self.a * self.wb
    }
    /// Global position of a body-fixed point.
    #[inline]
    pub fn point(&self, u: &V3) -> V3 {
        self.r + self.a * u
    }
    /// Global velocity of a body-fixed point.
    #[inline]
    pub fn point_vel(&self, u: &V3) -> V3 {
        self.rd + self.a * self.wb.cross(u)
    }
    /// Jacobian of a body-fixed point's position w.r.t. `q` (3x6): `[I, -A skew(u) B]`.
    #[inline]
    pub fn point_jac(&self, u: &V3) -> Matrix3x6<f64> {
        let mut j = Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&M3::identity());
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-self.a * skew(u) * self.b));
        j
    }
    /// Jacobian of a body-fixed direction `A v` w.r.t. the angles (3x3): `-A skew(v) B`.
    #[inline]
    pub fn vector_jac(&self, v: &V3) -> M3 {
        -self.a * skew(v) * self.b
    }
    /// `n^T d(A u)/d theta` for a global vector `n` and body-frame `u`, as a row:
    /// `n^T (-A skew(u) B) = -(B^T ((A^T n) x u))^T` (two mat-vecs instead of a 3x3 product).
    #[inline]
    pub fn rot_row(&self, n: &V3, u: &V3) -> V3 {
        -(self.b.transpose() * (self.a.transpose() * n).cross(u))
    }
    /// Time derivative of a body-fixed direction `A v`.
    #[inline]
    pub fn vector_rate(&self, v: &V3) -> V3 {
        self.a * self.wb.cross(v)
    }
    /// Velocity-dependent acceleration of a body-fixed point or direction `A u`:
    /// `A (w x (w x u) + (B_dot theta_dot) x u)`.
    #[inline]
    pub fn zeta(&self, u: &V3) -> V3 {
        self.a * (self.wb.cross(&self.wb.cross(u)) + self.bdot_thd.cross(u))
    }
    /// Jacobian (3x6) of the velocity of a material point at global offset `rho` from the origin:
    /// `[I, -skew(rho) K]` (for a point that is not body-fixed, e.g. the lowest point of a sphere).
    #[inline]
    pub fn offset_jac(&self, rho: &V3) -> Matrix3x6<f64> {
        let mut j = Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&M3::identity());
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(rho) * self.k));
        j
    }
}

impl RigidInertia {
    /// Generalized mass matrix (6x6) for Cardan coordinates:
    /// `[[m I, -A S~ B], [(.)^T, B^T J B]]`.
    pub fn mass_matrix(&self, kin: &BodyKin) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(M3::identity() * self.mass));
        let mtr = -kin.a * skew(&self.first_moment) * kin.b;
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&mtr);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&mtr.transpose());
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(kin.b.transpose() * self.inertia * kin.b));
        m
    }

    /// Quadratic velocity vector (6), to be added to the applied forces:
    /// translation `-A (w x (w x S) + (B_dot th_dot) x S)`,
    /// rotation `-B^T (w x J w + J B_dot th_dot)`.
    pub fn quadratic_velocity(&self, kin: &BodyKin) -> Vector6<f64> {
        let s = &self.first_moment;
        let w = &kin.wb;
        let qt = -kin.zeta(s);
        let qr = -kin.b.transpose() * (w.cross(&(self.inertia * w)) + self.inertia * kin.bdot_thd);
        Vector6::new(qt.x, qt.y, qt.z, qr.x, qr.y, qr.z)
    }

    /// Kinetic energy.
    pub fn kinetic_energy(&self, kin: &BodyKin) -> f64 {
        let vd = kin.a.transpose() * kin.rd; // body-frame velocity of the origin
        let w = &kin.wb;
        0.5 * self.mass * kin.rd.norm_squared()
            + vd.dot(&w.cross(&self.first_moment))
            + 0.5 * w.dot(&(self.inertia * w))
    }

    /// Global position of the centre of mass.
    pub fn com(&self, kin: &BodyKin) -> V3 {
        kin.point(&(self.first_moment / self.mass))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    fn body() -> RigidInertia {
        let j = M3::new(3.0, 0.2, -0.1, 0.2, 2.0, 0.3, -0.1, 0.3, 1.5);
        RigidInertia::from_com(4.0, V3::new(0.3, -0.2, 0.5), j)
    }

    /// Lagrange's equations by finite differences of T(q, v) give M and the quadratic terms.
    #[test]
    fn mass_matrix_and_quadratic_terms_match_lagrange() {
        let b = body();
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8];
        let v = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4];
        let t = |q: &[f64], v: &[f64]| b.kinetic_energy(&BodyKin::new(q, v));
        let h = 1e-5;
        let kin = BodyKin::new(&q, &v);
        let m = b.mass_matrix(&kin);
        // M = d2T/dv2.
        for i in 0..6 {
            for j in 0..6 {
                let mut vpp = v;
                vpp[i] += h;
                vpp[j] += h;
                let mut vpm = v;
                vpm[i] += h;
                vpm[j] -= h;
                let mut vmp = v;
                vmp[i] -= h;
                vmp[j] += h;
                let mut vmm = v;
                vmm[i] -= h;
                vmm[j] -= h;
                let d = (t(&q, &vpp) - t(&q, &vpm) - t(&q, &vmp) + t(&q, &vmm)) / (4.0 * h * h);
                assert!((d - m[(i, j)]).abs() < 1e-5, "M[{i},{j}] {} vs {}", m[(i, j)], d);
            }
        }
        // Qv = -(d/dt dT/dv - dT/dq) with qdd = 0:  d/dt(dT/dv) = (d2T/dvdq) v.
        let dtdv = |q: &[f64], v: &[f64]| -> DVector<f64> {
            DVector::from_fn(6, |i, _| {
                let mut vp = v.to_vec();
                vp[i] += h;
                let mut vm = v.to_vec();
                vm[i] -= h;
                (t(q, &vp) - t(q, &vm)) / (2.0 * h)
            })
        };
        let qp: Vec<f64> = (0..6).map(|i| q[i] + h * v[i]).collect();
        let qm: Vec<f64> = (0..6).map(|i| q[i] - h * v[i]).collect();
        let ddt = (dtdv(&qp, &v) - dtdv(&qm, &v)) / (2.0 * h);
        let qv = b.quadratic_velocity(&kin);
        for i in 0..6 {
            let mut qp = q;
            qp[i] += h;
            let mut qm = q;
            qm[i] -= h;
            let dtdq = (t(&qp, &v) - t(&qm, &v)) / (2.0 * h);
            let expect = -(ddt[i] - dtdq);
            assert!((qv[i] - expect).abs() < 1e-5, "Qv[{i}] {} vs {}", qv[i], expect);
        }
    }

    #[test]
    fn point_jacobian_and_zeta_match_numerical_derivatives() {
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8];
        let v = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4];
        let u = V3::new(0.4, -1.2, 0.7);
        let kin = BodyKin::new(&q, &v);
        let j = kin.point_jac(&u);
        let vel = j * Vector6::from_column_slice(&v);
        assert!((vel - kin.point_vel(&u)).norm() < 1e-14);
        // Acceleration with qdd = 0 along the path q(t) = q + v t + ...: p(t) second derivative.
        let h = 1e-4;
        let p = |s: f64| {
            let qs: Vec<f64> = (0..6).map(|i| q[i] + v[i] * s).collect();
            BodyKin::new(&qs, &v).point(&u)
        };
        let acc = (p(h) - 2.0 * p(0.0) + p(-h)) / (h * h);
        assert!((acc - kin.zeta(&u)).norm() < 1e-6, "{acc} vs {}", kin.zeta(&u));
    }
}
