//! Rigid bodies in reference-point coordinates `q = [r, theta]` (paper eqs. 3-12 with no modal
//! coordinates): position of the body frame origin in G and its Cardan 1-2-3 angles.
//!
//! A material point with body-frame position `u` is at `p = r + A u`; its velocity is
//! `r_dot - A skew(u) B theta_dot` and its acceleration
//! `r_ddot - A skew(u) B theta_ddot + A (w x (w x u)) - A skew(u) (B_dot theta_dot)` with
//! `w = B theta_dot` (body frame). The second line is the velocity-dependent part `zeta(u)` that
//! the constraint right-hand side `gamma` and the quadratic velocity vector are built from.
use crate::math::{cardan_a, cardan_b, cardan_bdot_thd, cardan_k, skew, M3, V3};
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
    /// As [`new`](Self::new) for a body whose angles are Cardan angles relative to a
    /// reference orientation `base` (see [`crate::math::OrientationChart`]): `A = base A(theta)`,
    /// global `omega = base K(theta) theta_dot`; the body-frame `omega_bar = B(theta) theta_dot`
    /// and `B_dot theta_dot` are those of the angles alone. Every formula that uses the fields
    /// (`a` and `k` for global quantities, `b`, `wb`, `bdot_thd` for body-frame ones) holds
    /// unchanged, because `B = A^T K` still.
    pub fn with_base(q: &[f64], v: &[f64], base: &M3) -> Self {
        let mut kin = Self::new(q, v);
        kin.a = base * kin.a;
        kin.k = base * kin.k;
        kin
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
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(kin.b.transpose() * self.inertia * kin.b));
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
        0.5 * self.mass * kin.rd.norm_squared() + vd.dot(&w.cross(&self.first_moment)) + 0.5 * w.dot(&(self.inertia * w))
    }

    /// Global position of the centre of mass.
    pub fn com(&self, kin: &BodyKin) -> V3 {
        kin.point(&(self.first_moment / self.mass))
    }
}

/// Largest number of modal coordinates per flexible body: the lander's auxiliary frame with the
/// Craig-Bampton basis has `12 + N` (3 interface nodes x 6 - 6 constraint modes, plus `N <= 20`
/// fixed-interface modes). Sizes the fixed arrays of the stepping loop ([`ModalCoords`],
/// [`ModalVec`], the rows' modal Jacobians); loops run over the body's own count only.
pub const MAX_MODES: usize = 32;

/// Modal coordinates `a` and their rates of one flexible body (the tail of its `q`, `v`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalCoords {
    /// Number of modes N.
    pub n: usize,
    /// Modal coordinates (first `n` used), sqrt(kg) m.
    pub a: [f64; MAX_MODES],
    /// Modal velocities.
    pub ad: [f64; MAX_MODES],
}

impl ModalCoords {
    /// From the modal parts of `q` and `v` (the entries after the first six).
    pub fn new(q: &[f64], v: &[f64]) -> Self {
        let n = q.len() - 6;
        let mut m = ModalCoords { n, a: [0.0; MAX_MODES], ad: [0.0; MAX_MODES] };
        m.a[..n].copy_from_slice(&q[6..]);
        m.ad[..n].copy_from_slice(&v[6..6 + n]);
        m
    }
    /// Set from the modal parts of `q` and `v` in place (as [`new`](Self::new); the entries
    /// beyond the new count are zeroed only if the count shrinks, so that they stay zero).
    pub fn set(&mut self, q: &[f64], v: &[f64]) {
        let n = q.len() - 6;
        if n < self.n {
            self.a[n..self.n].fill(0.0);
            self.ad[n..self.n].fill(0.0);
        }
        self.n = n;
        self.a[..n].copy_from_slice(&q[6..]);
        self.ad[..n].copy_from_slice(&v[6..6 + n]);
    }
    /// No modes (a rigid body).
    pub fn none() -> Self {
        ModalCoords { n: 0, a: [0.0; MAX_MODES], ad: [0.0; MAX_MODES] }
    }
}

/// A body-frame vector that moves with the deformation: `v(a) = v0 + sum_j cols[j] a_j`
/// (a point `u0 + Phi a`, or a direction `v0 + (Psi a) x v0`, i.e. `cols[j] = psi_j x v0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalVec {
    /// Number of modes.
    pub n: usize,
    /// Columns (body frame), per unit modal coordinate.
    pub cols: [V3; MAX_MODES],
}

impl ModalVec {
    /// Deformed offset `sum cols_j a_j` and its rate `sum cols_j ad_j`.
    #[inline]
    pub fn offset(&self, m: &ModalCoords) -> (V3, V3) {
        let mut d = V3::zeros();
        let mut dd = V3::zeros();
        for j in 0..self.n {
            d += self.cols[j] * m.a[j];
            dd += self.cols[j] * m.ad[j];
        }
        (d, dd)
    }
}

/// The deformation-dependent inertia of a flexible body at one state (its modal coordinates),
/// computed once per state by [`FlexInertia::terms`] and shared by the mass matrix, the
/// quadratic velocity vector and the kinetic energy (each needs `J(a)` and `N(a)`, and the
/// quadratic terms every `dJ/da_j`: `O(N^2)` 3x3 products, the bulk of a flexible body's cost).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlexTerms {
    /// First moment `S(a) = I2 + I3 a`.
    pub s: V3,
    /// Inertia about the origin `J(a)`.
    pub j: M3,
    /// Columns of `N(a) = I4 + I5_j a_j` (first N used).
    pub ncol: [V3; MAX_MODES],
    /// `dJ/da_j` (first N used).
    pub dj: [M3; MAX_MODES],
}

impl FlexTerms {
    /// All zero (the terms of no modes).
    pub fn zero() -> Self {
        FlexTerms { s: V3::zeros(), j: M3::zeros(), ncol: [V3::zeros(); MAX_MODES], dj: [M3::zeros(); MAX_MODES] }
    }
}

impl BodyKin {
    /// Global velocity of a moving body-frame point `u` whose body-frame rate is `ud`.
    #[inline]
    pub fn point_vel_def(&self, u: &V3, ud: &V3) -> V3 {
        self.rd + self.a * (self.wb.cross(u) + ud)
    }
    /// Time derivative of `A v` for a body-frame vector `v` with body-frame rate `vd`.
    #[inline]
    pub fn vector_rate_def(&self, v: &V3, vd: &V3) -> V3 {
        self.a * (self.wb.cross(v) + vd)
    }
    /// Velocity-dependent acceleration of `A v` for a moving body-frame vector (rate `vd`,
    /// acceleration linear in the modal accelerations):
    /// `A (w x (w x v) + (B_dot theta_dot) x v + 2 w x vd)`.
    #[inline]
    pub fn zeta_def(&self, v: &V3, vd: &V3) -> V3 {
        self.a * (self.wb.cross(&self.wb.cross(v)) + self.bdot_thd.cross(v) + self.wb.cross(vd) * 2.0)
    }
}

/// A flexible body in the floating frame of reference, `q = [r, theta, a]` (paper eqs. 3-12,
/// 19-23), with **full inertia coupling** from Adams' nine invariants (field-notes.md). Kinetic
/// energy (body-frame velocity of the origin `v = A^T r_dot`, `w = B theta_dot`):
/// `T = 1/2 I1 r_dot^2 + v.(w x S) + v.(I3 a_dot) + 1/2 w.J w + w.N a_dot + 1/2 a_dot.I6 a_dot`,
/// `S = I2 + I3 a`, `J = I7 - (I8_j + I8_j^T) a_j - I9_jk a_j a_k`, `N = I4 + I5_j a_j`.
/// The mass matrix and the quadratic velocity vector are exactly Lagrange's equations of this
/// `T` (tested by finite differences). Modal stiffness `K` and damping `C` are diagonal.
#[derive(Clone, Debug, PartialEq)]
pub struct FlexInertia {
    /// Rigid part: I1, I2 (first moment), I7 (inertia about the origin).
    pub rigid: RigidInertia,
    /// Number of modes N.
    pub n: usize,
    /// I3 columns (N).
    pub i3: Vec<V3>,
    /// I4 columns (N).
    pub i4: Vec<V3>,
    /// I5: `i5[j * n + k]` is column k of I5_j.
    pub i5: Vec<V3>,
    /// I6 (N x N, row-major).
    pub i6: Vec<f64>,
    /// I8_j (N).
    pub i8: Vec<M3>,
    /// I9_jk, `i9[j * n + k]`; must satisfy `I9_kj = I9_jk^T` (true for the invariants'
    /// definition), so that `J(a)` is symmetric.
    pub i9: Vec<M3>,
    /// Modal stiffness (diagonal), per unit modal coordinate.
    pub k: Vec<f64>,
    /// Modal damping (diagonal).
    pub c: Vec<f64>,
    /// The invariants rearranged for [`terms`](Self::terms) (built by [`new`](Self::new)).
    lay: FlexLayout,
}

/// Invariants rearranged for the per-state terms: `I8_j + I8_j^T`, the symmetric
/// `I9_jk + I9_jk^T` as 6 entries (`xx, yy, zz, xy, xz, yz`) contiguous over `k`, and `I5`
/// transposed (`i5t[k * n + j]` = column k of `I5_j`), so that every sum of the terms runs over
/// contiguous data.
#[derive(Clone, Debug, PartialEq, Default)]
struct FlexLayout {
    i8s: Vec<M3>,
    s9: Vec<[f64; 6]>,
    i5t: Vec<V3>,
}

impl FlexInertia {
    /// A flexible body from its invariants (layouts in the doc of each field), modal stiffness
    /// and damping. `I9_kj = I9_jk^T` is required (true for the invariants' definition).
    #[allow(clippy::too_many_arguments)]
    pub fn new(rigid: RigidInertia, n: usize, i3: Vec<V3>, i4: Vec<V3>, i5: Vec<V3>, i6: Vec<f64>, i8: Vec<M3>, i9: Vec<M3>, k: Vec<f64>, c: Vec<f64>) -> Self {
        let i8s = i8.iter().map(|m| m + m.transpose()).collect();
        let s9 = i9
            .iter()
            .map(|m| {
                let x = m + m.transpose();
                [x[(0, 0)], x[(1, 1)], x[(2, 2)], x[(0, 1)], x[(0, 2)], x[(1, 2)]]
            })
            .collect();
        let mut i5t = vec![V3::zeros(); n * n];
        for j in 0..n {
            for kk in 0..n {
                i5t[kk * n + j] = i5[j * n + kk];
            }
        }
        FlexInertia { rigid, n, i3, i4, i5, i6, i8, i9, k, c, lay: FlexLayout { i8s, s9, i5t } }
    }

    /// First moment `S(a)`.
    #[inline]
    pub fn s(&self, m: &ModalCoords) -> V3 {
        let mut s = self.rigid.first_moment;
        for j in 0..self.n {
            s += self.i3[j] * m.a[j];
        }
        s
    }
    /// Inertia about the origin `J(a)`.
    #[inline]
    pub fn j(&self, m: &ModalCoords) -> M3 {
        let n = self.n;
        let mut jm = self.rigid.inertia;
        for j in 0..n {
            jm -= (self.i8[j] + self.i8[j].transpose()) * m.a[j];
            for k in 0..n {
                jm -= self.i9[j * n + k] * (m.a[j] * m.a[k]);
            }
        }
        jm
    }
    /// Column `k` of `N(a) = I4 + I5_j a_j` (the direct formula; tests compare [`terms`](Self::terms)).
    #[cfg(test)]
    fn ncol(&self, m: &ModalCoords, k: usize) -> V3 {
        let mut c = self.i4[k];
        for j in 0..self.n {
            c += self.i5[j * self.n + k] * m.a[j];
        }
        c
    }
    /// `dJ/da_j` (the direct formula; tests compare [`terms`](Self::terms)).
    #[cfg(test)]
    fn dj(&self, m: &ModalCoords, j: usize) -> M3 {
        let n = self.n;
        let mut d = -(self.i8[j] + self.i8[j].transpose());
        for k in 0..n {
            d -= (self.i9[j * n + k] + self.i9[k * n + j]) * m.a[k];
        }
        d
    }

    /// The deformation-dependent inertia terms at `m` into `t` (see [`FlexTerms`]): `S(a)`,
    /// `J(a)`, the columns of `N(a)` and `dJ/da_j`. With `H_j = sum_k (I9_jk + I9_jk^T) a_k`
    /// (using `I9_kj = I9_jk^T`): `dJ/da_j = -(I8_j + I8_j^T) - H_j` and
    /// `J = I7 - sum_j a_j (I8_j + I8_j^T + H_j / 2)` (exactly symmetric): `n^2` symmetric 3x3 and
    /// `n^2` 3-vector products over contiguous data.
    pub fn terms(&self, m: &ModalCoords, t: &mut FlexTerms) {
        let n = self.n;
        let lay = &self.lay;
        debug_assert_eq!(lay.s9.len(), n * n, "FlexInertia built by FlexInertia::new");
        t.s = self.s(m);
        let a = &m.a[..n];
        let mut jm = self.rigid.inertia;
        for j in 0..n {
            let mut h = [0.0; 6];
            for (s, &ak) in lay.s9[j * n..(j + 1) * n].iter().zip(a) {
                for e in 0..6 {
                    h[e] += s[e] * ak;
                }
            }
            let hm = M3::new(h[0], h[3], h[4], h[3], h[1], h[5], h[4], h[5], h[2]);
            let i8s = lay.i8s[j];
            t.dj[j] = -(i8s + hm);
            jm -= (i8s + hm * 0.5) * a[j];
        }
        t.j = jm;
        for k in 0..n {
            let mut c = self.i4[k];
            for (i5, &aj) in lay.i5t[k * n..(k + 1) * n].iter().zip(a) {
                c += i5 * aj;
            }
            t.ncol[k] = c;
        }
    }

    /// Kinetic energy, J.
    pub fn kinetic_energy(&self, kin: &BodyKin, m: &ModalCoords) -> f64 {
        let mut t = FlexTerms::zero();
        self.terms(m, &mut t);
        self.kinetic_energy_with(kin, m, &t)
    }

    /// [`kinetic_energy`](Self::kinetic_energy) with the terms `t` of `m` ([`terms`](Self::terms)).
    pub fn kinetic_energy_with(&self, kin: &BodyKin, m: &ModalCoords, t: &FlexTerms) -> f64 {
        let n = self.n;
        let vb = kin.a.transpose() * kin.rd;
        let w = &kin.wb;
        let mut i3ad = V3::zeros();
        let mut nad = V3::zeros();
        let mut mm = 0.0;
        for k in 0..n {
            i3ad += self.i3[k] * m.ad[k];
            nad += t.ncol[k] * m.ad[k];
            for l in 0..n {
                mm += m.ad[k] * self.i6[k * n + l] * m.ad[l];
            }
        }
        0.5 * self.rigid.mass * kin.rd.norm_squared() + vb.dot(&(w.cross(&t.s) + i3ad)) + 0.5 * w.dot(&(t.j * w)) + w.dot(&nad) + 0.5 * mm
    }

    /// Generalized mass matrix, `(6+N)^2` row-major into `out`:
    /// `[[I1 E, -A skew(S) B, A I3], [., B^T J B, B^T N], [., ., I6]]`.
    pub fn mass_matrix(&self, kin: &BodyKin, m: &ModalCoords, out: &mut [f64]) {
        let mut t = FlexTerms::zero();
        self.terms(m, &mut t);
        self.mass_matrix_with(kin, &t, out)
    }

    /// [`mass_matrix`](Self::mass_matrix) with the terms `t` of the state ([`terms`](Self::terms)).
    pub fn mass_matrix_with(&self, kin: &BodyKin, t: &FlexTerms, out: &mut [f64]) {
        let n = self.n;
        let nb = 6 + n;
        out[..nb * nb].fill(0.0);
        let mtr = -kin.a * skew(&t.s) * kin.b;
        let mrr = kin.b.transpose() * t.j * kin.b;
        for r in 0..3 {
            out[r * nb + r] = self.rigid.mass;
            for c in 0..3 {
                out[r * nb + 3 + c] = mtr[(r, c)];
                out[(3 + c) * nb + r] = mtr[(r, c)];
                out[(3 + r) * nb + 3 + c] = mrr[(r, c)];
            }
        }
        for k in 0..n {
            let tm = kin.a * self.i3[k];
            let rm = kin.b.transpose() * t.ncol[k];
            for r in 0..3 {
                out[r * nb + 6 + k] = tm[r];
                out[(6 + k) * nb + r] = tm[r];
                out[(3 + r) * nb + 6 + k] = rm[r];
                out[(6 + k) * nb + 3 + r] = rm[r];
            }
            out[(6 + k) * nb + 6..(6 + k) * nb + 6 + n].copy_from_slice(&self.i6[k * n..(k + 1) * n]);
        }
    }

    /// `out += M x` for the generalized mass matrix `M` ([`mass_matrix`](Self::mass_matrix)) with
    /// the terms `t` of the state, without forming `M` (`x`, `out`: 6 + N entries).
    pub fn mass_times_with(&self, kin: &BodyKin, t: &FlexTerms, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        let xt = V3::new(x[0], x[1], x[2]);
        let xr = V3::new(x[3], x[4], x[5]);
        let xa = &x[6..6 + n];
        let mut i3x = V3::zeros();
        let mut nx = V3::zeros();
        for k in 0..n {
            i3x += self.i3[k] * xa[k];
            nx += t.ncol[k] * xa[k];
        }
        let mtr = -kin.a * skew(&t.s) * kin.b;
        let bxr = kin.b * xr;
        let ot = xt * self.rigid.mass + mtr * xr + kin.a * i3x;
        let or = mtr.transpose() * xt + kin.b.transpose() * (t.j * bxr + nx);
        for c in 0..3 {
            out[c] += ot[c];
            out[3 + c] += or[c];
        }
        let atx = kin.a.transpose() * xt;
        for k in 0..n {
            let row = &self.i6[k * n..(k + 1) * n];
            let mut acc = self.i3[k].dot(&atx) + t.ncol[k].dot(&bxr);
            for (m, &xl) in row.iter().zip(xa) {
                acc += m * xl;
            }
            out[6 + k] += acc;
        }
    }

    /// Quadratic velocity vector (6+N) into `out` (added to the applied forces):
    /// translation `-A (w x (w x S) + c x S + 2 w x I3 a_dot)`,
    /// rotation `-B^T (J_dot w + J c + N_dot a_dot + w x (J w) + w x (N a_dot))`,
    /// modal `1/2 w.(dJ/da_j) w + w.(I5_j a_dot) - a_dot_k I5_k[:, j].w - N_j.c`,
    /// with `c = B_dot theta_dot`.
    pub fn quadratic_velocity(&self, kin: &BodyKin, m: &ModalCoords, out: &mut [f64]) {
        let mut t = FlexTerms::zero();
        self.terms(m, &mut t);
        self.quadratic_velocity_with(kin, m, &t, out)
    }

    /// [`quadratic_velocity`](Self::quadratic_velocity) with the terms `t` of `m`
    /// ([`terms`](Self::terms)).
    pub fn quadratic_velocity_with(&self, kin: &BodyKin, m: &ModalCoords, t: &FlexTerms, out: &mut [f64]) {
        let n = self.n;
        let w = kin.wb;
        let c = kin.bdot_thd;
        let s = t.s;
        let jm = t.j;
        let mut i3ad = V3::zeros();
        let mut nad = V3::zeros();
        let mut jdot = M3::zeros();
        // I5_j a_dot for every j; N_dot a_dot = sum_j a_dot_j I5_j a_dot
        let mut i5ad = [V3::zeros(); MAX_MODES];
        let mut ndot_ad = V3::zeros();
        for j in 0..n {
            i3ad += self.i3[j] * m.ad[j];
            nad += t.ncol[j] * m.ad[j];
            jdot += t.dj[j] * m.ad[j];
            let mut acc = V3::zeros();
            for (i5, &ak) in self.i5[j * n..(j + 1) * n].iter().zip(&m.ad[..n]) {
                acc += i5 * ak;
            }
            i5ad[j] = acc;
            ndot_ad += acc * m.ad[j];
        }
        let qt = -(kin.a * (w.cross(&w.cross(&s)) + c.cross(&s) + w.cross(&i3ad) * 2.0));
        let qr = -(kin.b.transpose() * (jdot * w + jm * c + ndot_ad + w.cross(&(jm * w)) + w.cross(&nad)));
        out[..3].copy_from_slice(qt.as_slice());
        out[3..6].copy_from_slice(qr.as_slice());
        for j in 0..n {
            let mut back = V3::zeros();
            for (i5, &ak) in self.lay.i5t[j * n..(j + 1) * n].iter().zip(&m.ad[..n]) {
                back += i5 * ak;
            }
            out[6 + j] = 0.5 * w.dot(&(t.dj[j] * w)) + w.dot(&i5ad[j]) - back.dot(&w) - t.ncol[j].dot(&c);
        }
    }

    /// Generalized gravity force (6+N) for the gravity vector `g` (global): translation `I1 g`,
    /// rotation `B^T (S x A^T g)`, modal `I3^T A^T g`; into `out` (overwritten).
    pub fn gravity(&self, kin: &BodyKin, m: &ModalCoords, g: &V3, out: &mut [f64]) {
        let gb = kin.a.transpose() * g;
        let f = g * self.rigid.mass;
        let tr = kin.b.transpose() * self.s(m).cross(&gb);
        out[..3].copy_from_slice(f.as_slice());
        out[3..6].copy_from_slice(tr.as_slice());
        for j in 0..self.n {
            out[6 + j] = self.i3[j].dot(&gb);
        }
    }

    /// Global position of the centre of mass.
    pub fn com(&self, kin: &BodyKin, m: &ModalCoords) -> V3 {
        kin.point(&(self.s(m) / self.rigid.mass))
    }

    /// Modal strain energy `1/2 a^T K a`, J.
    pub fn strain_energy(&self, m: &ModalCoords) -> f64 {
        (0..self.n).map(|j| 0.5 * self.k[j] * m.a[j] * m.a[j]).sum()
    }

    /// Modal damping power `a_dot^T C a_dot` (dissipated), W, and elastic power `a^T K a_dot`.
    pub fn modal_powers(&self, m: &ModalCoords) -> (f64, f64) {
        let mut pd = 0.0;
        let mut pe = 0.0;
        for j in 0..self.n {
            pd += self.c[j] * m.ad[j] * m.ad[j];
            pe += self.k[j] * m.a[j] * m.ad[j];
        }
        (pd, pe)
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
        check_lagrange(&BodyKin::new);
    }

    /// The same with angles relative to a reference orientation (a re-based body).
    #[test]
    fn based_mass_matrix_and_quadratic_terms_match_lagrange() {
        let base = crate::math::cardan_a(&V3::new(1.1, -1.4, 2.3));
        check_lagrange(&|q, v| BodyKin::with_base(q, v, &base));
    }

    fn check_lagrange(kin_of: &dyn Fn(&[f64], &[f64]) -> BodyKin) {
        let b = body();
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8];
        let v = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4];
        let t = |q: &[f64], v: &[f64]| b.kinetic_energy(&kin_of(q, v));
        let h = 1e-5;
        let kin = kin_of(&q, &v);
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
        check_point_kinematics(&BodyKin::new);
        let base = crate::math::cardan_a(&V3::new(-0.6, 1.3, 0.4));
        check_point_kinematics(&|q, v| BodyKin::with_base(q, v, &base));
    }

    fn check_point_kinematics(kin_of: &dyn Fn(&[f64], &[f64]) -> BodyKin) {
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8];
        let v = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4];
        let u = V3::new(0.4, -1.2, 0.7);
        let kin = kin_of(&q, &v);
        let j = kin.point_jac(&u);
        let vel = j * Vector6::from_column_slice(&v);
        assert!((vel - kin.point_vel(&u)).norm() < 1e-14);
        // Acceleration with qdd = 0 along the path q(t) = q + v t + ...: p(t) second derivative.
        let h = 1e-4;
        let p = |s: f64| {
            let qs: Vec<f64> = (0..6).map(|i| q[i] + v[i] * s).collect();
            kin_of(&qs, &v).point(&u)
        };
        let acc = (p(h) - 2.0 * p(0.0) + p(-h)) / (h * h);
        assert!((acc - kin.zeta(&u)).norm() < 1e-6, "{acc} vs {}", kin.zeta(&u));
        // The global angular velocity and the offset Jacobian [I, -skew(rho) K] agree with the
        // body-fixed point's Jacobian.
        let ad = (kin_of(&(0..6).map(|i| q[i] + v[i] * 1e-6).collect::<Vec<_>>(), &v).a
            - kin_of(&(0..6).map(|i| q[i] - v[i] * 1e-6).collect::<Vec<_>>(), &v).a)
            / 2e-6;
        let w = ad * kin.a.transpose();
        assert!((V3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]) - kin.omega()).norm() < 1e-8);
        assert!((kin.offset_jac(&(kin.a * u)) - j).norm() < 1e-13);
    }

    fn flex_body(n: usize) -> FlexInertia {
        // Arbitrary (deterministic) invariants: Lagrange's equations hold for any T of this form.
        let f = |i: usize| ((i as f64 * 0.7548776662).fract() - 0.5) * 0.6;
        let mut c = 0usize;
        let mut nx = || {
            c += 1;
            f(c)
        };
        let v3 = |g: &mut dyn FnMut() -> f64| V3::new(g(), g(), g());
        let m3 = |g: &mut dyn FnMut() -> f64| M3::new(g(), g(), g(), g(), g(), g(), g(), g(), g());
        let i3 = (0..n).map(|_| v3(&mut nx)).collect();
        let i4 = (0..n).map(|_| v3(&mut nx)).collect();
        let i5 = (0..n * n).map(|_| v3(&mut nx)).collect();
        let mut i6 = vec![0.0; n * n];
        for j in 0..n {
            i6[j * n + j] = 1.0;
        }
        if n > 1 {
            i6[1] = 0.1;
            i6[n] = 0.1;
        }
        let i8 = (0..n).map(|_| m3(&mut nx)).collect();
        let mut i9: Vec<M3> = (0..n * n).map(|_| m3(&mut nx)).collect();
        for j in 0..n {
            for k in 0..j {
                i9[k * n + j] = i9[j * n + k].transpose(); // I9_kj = I9_jk^T, as for real invariants
            }
            i9[j * n + j] = i9[j * n + j] + i9[j * n + j].transpose();
        }
        FlexInertia::new(body(), n, i3, i4, i5, i6, i8, i9, vec![1.0; n], vec![0.0; n])
    }

    /// Full-coupling mass matrix and quadratic velocity vector vs Lagrange's equations of T.
    #[test]
    fn mass_times_equals_the_mass_matrix_product() {
        let n = 4;
        let fl = flex_body(n);
        let q: Vec<f64> = (0..6 + n).map(|i| 0.07 * (i as f64 - 3.0)).collect();
        let v: Vec<f64> = (0..6 + n).map(|i| 0.2 - 0.05 * i as f64).collect();
        let (kin, m) = (BodyKin::new(&q, &v), ModalCoords::new(&q, &v));
        let mut t = FlexTerms::zero();
        fl.terms(&m, &mut t);
        let nb = 6 + n;
        let mut mm = vec![0.0; nb * nb];
        fl.mass_matrix_with(&kin, &t, &mut mm);
        let x: Vec<f64> = (0..nb).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut y = vec![0.5; nb];
        fl.mass_times_with(&kin, &t, &x, &mut y);
        for r in 0..nb {
            let want = 0.5 + (0..nb).map(|c| mm[r * nb + c] * x[c]).sum::<f64>();
            assert!((y[r] - want).abs() < 1e-13, "row {r}: {} vs {want}", y[r]);
        }
    }

    #[test]
    fn terms_equal_the_direct_formulas() {
        let n = 5;
        let fl = flex_body(n);
        let q: Vec<f64> = (0..6 + n).map(|i| 0.05 * (i as f64 - 2.5)).collect();
        let v: Vec<f64> = (0..6 + n).map(|i| 0.3 - 0.07 * i as f64).collect();
        let m = ModalCoords::new(&q, &v);
        let mut t = FlexTerms::zero();
        fl.terms(&m, &mut t);
        assert!((t.s - fl.s(&m)).norm() < 1e-15);
        assert!((t.j - fl.j(&m)).amax() < 1e-14, "{} vs {}", t.j, fl.j(&m));
        for j in 0..n {
            assert!((t.dj[j] - fl.dj(&m, j)).amax() < 1e-14);
            assert!((t.ncol[j] - fl.ncol(&m, j)).norm() < 1e-15);
        }
    }

    #[test]
    fn flexible_mass_matrix_and_quadratic_terms_match_lagrange() {
        check_flexible_lagrange(&|q, v| BodyKin::new(&q[..6], &v[..6]));
        // Angles relative to a reference orientation (a re-based body): the floating-frame terms
        // use A and B = A^T K, which stay consistent.
        let base = crate::math::cardan_a(&V3::new(0.9, 1.35, -2.0));
        check_flexible_lagrange(&|q, v| BodyKin::with_base(&q[..6], &v[..6], &base));
    }

    fn check_flexible_lagrange(kin_of: &dyn Fn(&[f64], &[f64]) -> BodyKin) {
        let n = 3;
        let b = flex_body(n);
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8, 0.05, -0.08, 0.03];
        let v = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4, 0.9, -0.6, 1.3];
        let nb = 6 + n;
        let t = |q: &[f64], v: &[f64]| b.kinetic_energy(&kin_of(q, v), &ModalCoords::new(q, v));
        let h = 1e-5;
        let kin = kin_of(&q, &v);
        let mc = ModalCoords::new(&q, &v);
        let mut m = vec![0.0; nb * nb];
        b.mass_matrix(&kin, &mc, &mut m);
        for i in 0..nb {
            for j in 0..nb {
                let e = |di: f64, dj: f64| {
                    let mut vv = v;
                    vv[i] += di;
                    vv[j] += dj;
                    t(&q, &vv)
                };
                let d = (e(h, h) - e(h, -h) - e(-h, h) + e(-h, -h)) / (4.0 * h * h);
                assert!((d - m[i * nb + j]).abs() < 1e-5, "M[{i},{j}] {} vs {}", m[i * nb + j], d);
            }
        }
        // Kinetic energy is 1/2 v^T M v.
        let vm: f64 = (0..nb).map(|i| (0..nb).map(|j| v[i] * m[i * nb + j] * v[j]).sum::<f64>()).sum();
        assert!((0.5 * vm - t(&q, &v)).abs() < 1e-12 * t(&q, &v).abs().max(1.0));
        let dtdv = |q: &[f64], v: &[f64]| -> DVector<f64> {
            DVector::from_fn(nb, |i, _| {
                let mut vp = v.to_vec();
                vp[i] += h;
                let mut vm = v.to_vec();
                vm[i] -= h;
                (t(q, &vp) - t(q, &vm)) / (2.0 * h)
            })
        };
        let qp: Vec<f64> = (0..nb).map(|i| q[i] + h * v[i]).collect();
        let qm: Vec<f64> = (0..nb).map(|i| q[i] - h * v[i]).collect();
        let ddt = (dtdv(&qp, &v) - dtdv(&qm, &v)) / (2.0 * h);
        let mut qv = vec![0.0; nb];
        b.quadratic_velocity(&kin, &mc, &mut qv);
        for i in 0..nb {
            let mut qp = q;
            qp[i] += h;
            let mut qm = q;
            qm[i] -= h;
            let dtdq = (t(&qp, &v) - t(&qm, &v)) / (2.0 * h);
            let expect = -(ddt[i] - dtdq);
            assert!((qv[i] - expect).abs() < 1e-5, "Qv[{i}] {} vs {}", qv[i], expect);
        }
        // With N = 0 the flexible formulas are the rigid body's.
        let b0 = flex_body(0);
        let kin0 = BodyKin::new(&q[..6], &v[..6]);
        let mut m0 = vec![0.0; 36];
        b0.mass_matrix(&kin0, &ModalCoords::none(), &mut m0);
        let mr = b0.rigid.mass_matrix(&kin0);
        for i in 0..6 {
            for j in 0..6 {
                assert!((m0[i * 6 + j] - mr[(i, j)]).abs() < 1e-12);
            }
        }
    }

    /// Gravity of the flexible body is minus the gradient of `-g . (I1 r + A S(a))`.
    #[test]
    fn flexible_gravity_is_the_potential_gradient() {
        let n = 3;
        let b = flex_body(n);
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8, 0.05, -0.08, 0.03];
        let g = V3::new(0.0, 0.0, -9.81);
        let pot = |q: &[f64]| {
            let kin = BodyKin::new(q, &[0.0; 9]);
            -g.dot(&(b.com(&kin, &ModalCoords::new(q, &[0.0; 9])) * b.rigid.mass))
        };
        let mut out = vec![0.0; 9];
        b.gravity(&BodyKin::new(&q, &[0.0; 9]), &ModalCoords::new(&q, &[0.0; 9]), &g, &mut out);
        let h = 1e-6;
        for i in 0..9 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let d = -(pot(&qp) - pot(&qm)) / (2.0 * h);
            assert!((d - out[i]).abs() < 1e-6, "Qg[{i}] {} vs {d}", out[i]);
        }
    }

    /// The deformed-vector kinematics: velocity and zeta against the second derivative along a
    /// straight path in (q, a).
    #[test]
    fn deformed_point_velocity_and_zeta_match_numerical_derivatives() {
        let q = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8, 0.05, -0.08];
        let v = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4, 0.9, -0.6];
        let mut mv = ModalVec { n: 2, cols: [V3::zeros(); MAX_MODES] };
        mv.cols[0] = V3::new(0.2, -0.1, 0.3);
        mv.cols[1] = V3::new(-0.4, 0.25, 0.1);
        let u0 = V3::new(0.4, -1.2, 0.7);
        let p = |s: f64| {
            let qs: Vec<f64> = (0..8).map(|i| q[i] + v[i] * s).collect();
            let kin = BodyKin::new(&qs[..6], &v[..6]);
            let (d, _) = mv.offset(&ModalCoords::new(&qs, &v));
            kin.point(&(u0 + d))
        };
        let kin = BodyKin::new(&q[..6], &v[..6]);
        let (d, dd) = mv.offset(&ModalCoords::new(&q, &v));
        let u = u0 + d;
        let hs = 1e-4;
        let vel = (p(hs) - p(-hs)) / (2.0 * hs);
        assert!((vel - kin.point_vel_def(&u, &dd)).norm() < 1e-7);
        let acc = (p(hs) - 2.0 * p(0.0) + p(-hs)) / (hs * hs);
        assert!((acc - kin.zeta_def(&u, &dd)).norm() < 1e-5, "{acc} vs {}", kin.zeta_def(&u, &dd));
    }
}
