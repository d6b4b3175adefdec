//! Modal-body data for the floating frame of reference: rigid mass properties, modal mass,
//! stiffness and damping, interface mode slices and Adams' nine inertia invariants, all in the
//! body's reference frame.
//!
//! The invariants come from the **consistent** mass matrix `M` of the FE model (beam elements plus
//! rigid point masses), not from a lumped approximation: with `S_t` the three unit rigid
//! translations, `S_r` the three unit rigid rotations about the frame origin and `Phi` the mode
//! shapes (all n_dof-vectors in body axes),
//! `I1 E = S_t^T M S_t`, `-skew(I2) = S_t^T M S_r`, `I3 = S_t^T M Phi`, `I4 = S_r^T M Phi`,
//! `I6 = Phi^T M Phi`, `I7 = S_r^T M S_r`. These reduce to the lumped sums of field-notes.md for a
//! diagonal (lumped) M, and with M consistent they make `N = 0` exactly the rigid body whose
//! mass, CoM and inertia the FE model has, and `I6 = E` exactly for the mass-normalised modes.
//! The deformation-dependent invariants use `G_j`, the vector whose node translations are
//! `-skew(phi_pj)` (rotations zero), i.e. the nodal interpolation of `omega x u_j`:
//! `I5_j = G_j^T M Phi`, `I8_j = -S_r^T M G_j`, `I9_jk = -G_j^T M G_k`;
//! for a lumped M they equal the field-notes sums; for the consistent beam mass they are an
//! approximation converging with mesh refinement (they are second-order terms, which Adams'
//! default partial coupling drops). In [`build_modal_body`] they are taken from the beams' M
//! only, and each rigid point mass adds its exact lumped terms at its own centre
//! `s = s_p + d` with its own displacement `phi_pm = phi_p + psi_p x d` (a rigid offset mass
//! moves with its node's rotation, which `G_j` of the node would miss).
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::assembly::{mass_properties_of, FeModel};
use super::basis::ModalDamping;
use super::modal::{reduce, Reduction};
use super::{skew, FeError};

/// Reference frame of a body in model coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyFrame {
    /// Origin, model coordinates, m.
    pub origin: Vector3<f64>,
    /// Rotation model <- body: its columns are the body axes in model coordinates (orthonormal,
    /// right-handed).
    pub axes: Matrix3<f64>,
}

impl BodyFrame {
    /// Checks the axes are a proper rotation (1e-9).
    pub fn validate(&self) -> Result<(), FeError> {
        let e = self.axes.transpose() * self.axes - Matrix3::identity();
        if !(e.amax() < 1e-9 && (self.axes.determinant() - 1.0).abs() < 1e-9) || self.origin.iter().any(|x| !x.is_finite()) {
            return Err(FeError::InvalidInput("body frame axes must be a rotation matrix and the origin finite".into()));
        }
        Ok(())
    }
}

/// Adams' nine inertia invariants (field-notes.md), body frame, SI units (kg, kg m, kg m^2).
#[derive(Clone, Debug, PartialEq)]
pub struct Invariants {
    /// I1: mass, kg.
    pub i1: f64,
    /// I2: first moment of mass about the frame origin (= mass * CoM), kg m.
    pub i2: Vector3<f64>,
    /// I3 (3 x N): `sum m_p Phi_p`.
    pub i3: DMatrix<f64>,
    /// I4 (3 x N): `sum (m_p skew(s_p) Phi_p + I_p Psi_p)`.
    pub i4: DMatrix<f64>,
    /// I5_j (N matrices 3 x N): `sum m_p skew(phi_pj) Phi_p`.
    pub i5: Vec<DMatrix<f64>>,
    /// I6 (N x N): generalised mass, identity for mass-normalised modes.
    pub i6: DMatrix<f64>,
    /// I7: inertia tensor about the frame origin, kg m^2.
    pub i7: Matrix3<f64>,
    /// I8_j (N matrices 3x3): `sum m_p skew(s_p) skew(phi_pj)`.
    pub i8: Vec<Matrix3<f64>>,
    /// I9_jk (N x N matrices 3x3, row j then column k): `sum m_p skew(phi_pj) skew(phi_pk)`.
    pub i9: Vec<Vec<Matrix3<f64>>>,
}

impl Invariants {
    /// Number of modes N.
    pub fn n_modes(&self) -> usize {
        self.i6.nrows()
    }
}

/// A joint/interface point of a flexible body.
#[derive(Clone, Debug, PartialEq)]
pub struct InterfacePoint {
    /// FE node index.
    pub node: usize,
    /// Undeformed position in the body frame, m.
    pub pos: Vector3<f64>,
    /// Translational mode slice Phi (3 x N), m per unit modal coordinate, body axes.
    pub phi: DMatrix<f64>,
    /// Rotational mode slice Psi (3 x N), rad per unit modal coordinate, body axes.
    pub psi: DMatrix<f64>,
}

/// Modal body data for the floating frame of reference.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalBody {
    /// Total mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body axes, kg m^2.
    pub inertia: Matrix3<f64>,
    /// Natural frequencies of the kept modes, Hz (ascending).
    pub freqs_hz: Vec<f64>,
    /// Modal mass (1 for mass-normalised modes), kg (unit modal coordinate).
    pub m_modal: DVector<f64>,
    /// Modal stiffness `omega^2`, N/m per kg (unit modal coordinate).
    pub k_modal: DVector<f64>,
    /// Modal damping `2 zeta omega m_modal`, per unit modal coordinate.
    pub c_modal: DVector<f64>,
    /// The damping model `c_modal` was computed with (informative for data read from a file).
    pub damping: ModalDamping,
    /// Interface points.
    pub interface: Vec<InterfacePoint>,
    /// Inertia invariants.
    pub inv: Invariants,
}

impl ModalBody {
    /// Number of kept deformation modes N.
    pub fn n_modes(&self) -> usize {
        self.k_modal.len()
    }

    /// The same body with only its first `n` modes (`n <= N`): frequencies, modal mass, stiffness
    /// and damping, the first `n` columns of every interface's Phi and Psi, and the invariants
    /// restricted to those modes (I3, I4 columns; I5_j for j < n with n columns; the leading
    /// n x n block of I6; I8_j and I9_jk for j, k < n). The rigid data (mass, CoM, inertia, I1,
    /// I2, I7) do not depend on the modes and are kept. Every kept number is copied, not
    /// recomputed, so a body truncated from N modes is bitwise the body a reduction to `n`
    /// modes gives whenever that reduction's first `n` modes are bitwise those of the N-mode
    /// one. Error when `n > N`, naming both counts.
    pub fn truncated(&self, n: usize) -> Result<ModalBody, FeError> {
        let have = self.n_modes();
        if n > have {
            return Err(FeError::InvalidInput(format!("{n} modes requested, the modal data have only {have}")));
        }
        let cols = |m: &DMatrix<f64>| m.columns(0, n).into_owned();
        let inv = &self.inv;
        Ok(ModalBody {
            mass: self.mass,
            com: self.com,
            inertia: self.inertia,
            freqs_hz: self.freqs_hz[..n].to_vec(),
            m_modal: self.m_modal.rows(0, n).into_owned(),
            k_modal: self.k_modal.rows(0, n).into_owned(),
            c_modal: self.c_modal.rows(0, n).into_owned(),
            damping: self.damping,
            interface: self.interface.iter().map(|p| InterfacePoint { node: p.node, pos: p.pos, phi: cols(&p.phi), psi: cols(&p.psi) }).collect(),
            inv: Invariants {
                i1: inv.i1,
                i2: inv.i2,
                i3: cols(&inv.i3),
                i4: cols(&inv.i4),
                i5: inv.i5[..n].iter().map(cols).collect(),
                i6: inv.i6.view((0, 0), (n, n)).into_owned(),
                i7: inv.i7,
                i8: inv.i8[..n].to_vec(),
                i9: inv.i9[..n].iter().map(|row| row[..n].to_vec()).collect(),
            },
        })
    }
}

/// Block-diagonal rotation of nodal vectors into body axes: `v_body = A^T v_model` per 3-block.
fn to_body(a: &Matrix3<f64>, v: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = v.clone();
    let at = a.transpose();
    for b in 0..v.nrows() / 3 {
        for c in 0..v.ncols() {
            let x = Vector3::new(v[(3 * b, c)], v[(3 * b + 1, c)], v[(3 * b + 2, c)]);
            let y = at * x;
            for d in 0..3 {
                out[(3 * b + d, c)] = y[d];
            }
        }
    }
    out
}

/// Computes the invariants from the mass matrix `m_body` (body axes), node positions in the body
/// frame and mode shapes `phi` (body axes, n_dof x N). See the module documentation.
pub fn invariants(m_body: &DMatrix<f64>, nodes_body: &[Vector3<f64>], phi: &DMatrix<f64>) -> Invariants {
    let ndof = 6 * nodes_body.len();
    let n = phi.ncols();
    let mut st = DMatrix::zeros(ndof, 3);
    let mut sr = DMatrix::zeros(ndof, 3);
    for (p, s) in nodes_body.iter().enumerate() {
        let ms = -skew(s);
        for a in 0..3 {
            st[(6 * p + a, a)] = 1.0;
            sr[(6 * p + 3 + a, a)] = 1.0;
            for b in 0..3 {
                sr[(6 * p + a, b)] = ms[(a, b)];
            }
        }
    }
    // G_j: translations -skew(phi_pj), rotations 0 (ndof x 3 each)
    let g: Vec<DMatrix<f64>> = (0..n)
        .map(|j| {
            let mut gj = DMatrix::zeros(ndof, 3);
            for p in 0..nodes_body.len() {
                let v = Vector3::new(phi[(6 * p, j)], phi[(6 * p + 1, j)], phi[(6 * p + 2, j)]);
                let ms = -skew(&v);
                for a in 0..3 {
                    for b in 0..3 {
                        gj[(6 * p + a, b)] = ms[(a, b)];
                    }
                }
            }
            gj
        })
        .collect();
    let mst = m_body * &st;
    let msr = m_body * &sr;
    let tt = st.transpose() * &mst;
    let tr = st.transpose() * &msr;
    let i1 = tt.trace() / 3.0;
    let i2 = Vector3::new(tr[(2, 1)] - tr[(1, 2)], tr[(0, 2)] - tr[(2, 0)], tr[(1, 0)] - tr[(0, 1)]) * -0.5;
    let i3 = mst.transpose() * phi;
    let i4 = msr.transpose() * phi;
    let i6 = phi.transpose() * m_body * phi;
    let i7m = sr.transpose() * &msr;
    let i7 = Matrix3::from_fn(|a, b| 0.5 * (i7m[(a, b)] + i7m[(b, a)]));
    let mphi = m_body * phi;
    // lumped: G_j^T M Phi = sum (-skew(phi_j))^T m Phi = sum m skew(phi_j) Phi
    let i5 = g.iter().map(|gj| gj.transpose() * &mphi).collect();
    // lumped: S_r^T M G_j = sum skew(s) m (-skew(phi_j)) -> I8_j = -S_r^T M G_j
    let i8 = g
        .iter()
        .map(|gj| {
            let x = -(msr.transpose() * gj);
            Matrix3::from_fn(|a, b| x[(a, b)])
        })
        .collect();
    // lumped: G_j^T M G_k = sum skew(phi_j)^T... = -sum m skew(phi_j) skew(phi_k)
    let mg: Vec<DMatrix<f64>> = g.iter().map(|gk| m_body * gk).collect();
    let i9 = g
        .iter()
        .map(|gj| {
            mg.iter()
                .map(|mgk| {
                    let x = -(gj.transpose() * mgk);
                    Matrix3::from_fn(|a, b| x[(a, b)])
                })
                .collect()
        })
        .collect();
    Invariants { i1, i2, i3, i4, i5, i6, i7, i8, i9 }
}

/// Adds the lumped I5, I8, I9 terms of a point mass `m` at `s` (body frame) with translational
/// mode slice `ph` (3 x N).
fn add_point_mass_deformation_terms(inv: &mut Invariants, m: f64, s: &Vector3<f64>, ph: &DMatrix<f64>) {
    let n = ph.ncols();
    let col = |j: usize| Vector3::new(ph[(0, j)], ph[(1, j)], ph[(2, j)]);
    for j in 0..n {
        let sj = skew(&col(j));
        inv.i5[j] += sj * ph * m;
        inv.i8[j] += skew(s) * sj * m;
        for k in 0..n {
            inv.i9[j][k] += sj * skew(&col(k)) * m;
        }
    }
}

/// Builds the modal body of `model`: assembles K and M, reduces by `reduction` with the given
/// interface nodes (also the points reported in `interface`), keeps `n_modes` deformation
/// modes, expresses everything in `frame` and applies modal damping `damping`
/// ([`ModalBody::with_damping`]). `n_modes = 0` gives the rigid body.
pub fn build_modal_body(
    model: &FeModel,
    frame: &BodyFrame,
    interface_nodes: &[usize],
    reduction: Reduction,
    n_modes: usize,
    damping: ModalDamping,
) -> Result<ModalBody, FeError> {
    frame.validate()?;
    damping.validate()?;
    let (k, m) = model.assemble()?;
    let basis = reduce(model, &k, &m, interface_nodes, reduction, n_modes)?;
    let m_body = {
        // M_body = G^T M G with G = diag(A): rotate rows and columns
        let half = to_body(&frame.axes, &m);
        to_body(&frame.axes, &half.transpose())
    };
    let phi = to_body(&frame.axes, &basis.shapes);
    let nodes_body: Vec<Vector3<f64>> = model.nodes.iter().map(|p| frame.axes.transpose() * (Vector3::from(*p) - frame.origin)).collect();
    let mut inv = invariants(&m_body, &nodes_body, &phi);
    if !model.masses.is_empty() && n_modes > 0 {
        // deformation terms: beams by G_j with their own M, point masses exactly (lumped)
        let beams = FeModel { masses: vec![], ..model.clone() };
        let (_, mb) = beams.assemble()?;
        let mb_body = to_body(&frame.axes, &to_body(&frame.axes, &mb).transpose());
        let inv_b = invariants(&mb_body, &nodes_body, &phi);
        inv.i5 = inv_b.i5;
        inv.i8 = inv_b.i8;
        inv.i9 = inv_b.i9;
        for pm in &model.masses {
            let d = frame.axes.transpose() * Vector3::from(pm.offset);
            let s = nodes_body[pm.node] + d;
            let rot = skew(&d) * phi.rows(6 * pm.node + 3, 3);
            let ph = phi.rows(6 * pm.node, 3).into_owned() - DMatrix::from_iterator(3, phi.ncols(), rot.iter().copied());
            add_point_mass_deformation_terms(&mut inv, pm.mass, &s, &ph);
        }
    }
    let (mass, com_model, inertia_model) = mass_properties_of(model, &m);
    if !(mass > 0.0) {
        return Err(FeError::InvalidInput("FE model has no mass".into()));
    }
    let com = frame.axes.transpose() * (com_model - frame.origin);
    let inertia = frame.axes.transpose() * inertia_model * frame.axes;
    let n = basis.omega2.len();
    let k_modal = DVector::from_iterator(n, basis.omega2.iter().copied());
    let m_modal = DVector::from_iterator(n, (0..n).map(|j| inv.i6[(j, j)]));
    let mut interface = Vec::with_capacity(interface_nodes.len());
    for &nd in interface_nodes {
        let pos = *nodes_body.get(nd).ok_or_else(|| FeError::InvalidInput(format!("interface node {nd} out of range")))?;
        interface.push(InterfacePoint { node: nd, pos, phi: phi.rows(6 * nd, 3).into_owned(), psi: phi.rows(6 * nd + 3, 3).into_owned() });
    }
    ModalBody { mass, com, inertia, freqs_hz: basis.freqs_hz(), m_modal, k_modal, c_modal: DVector::zeros(n), damping, interface, inv }.with_damping(damping)
}

#[cfg(test)]
mod truncation_tests {
    use super::*;
    use crate::fe::{aux_frame, BeamTheory, Material, Tube};

    fn tube() -> Tube {
        Tube { outer_diameter: 0.11, wall: 0.01, material: Material::steel() }
    }

    /// An asymmetric two-tube frame (like the auxiliary struts, with unequal tubes' lengths) in an
    /// oblique body frame, so every invariant is populated.
    fn frame_body(n: usize) -> ModalBody {
        let (model, an) =
            aux_frame(Vector3::new(1.5, 0.4, 0.3), Vector3::new(1.4, -0.5, 0.2), Vector3::new(3.4, 0.0, -1.0), 8, &tube(), BeamTheory::Timoshenko).unwrap();
        let c = std::f64::consts::FRAC_1_SQRT_2;
        let frame = BodyFrame { origin: Vector3::new(2.0, 0.1, -0.2), axes: Matrix3::new(c, -c, 0.0, c, c, 0.0, 0.0, 0.0, 1.0) };
        let iface = [an.a_plus, an.a_minus, an.c];
        build_modal_body(&model, &frame, &iface, Reduction::default(), n, ModalDamping::Constant(0.02)).unwrap()
    }

    #[test]
    fn truncation_keeps_the_leading_modes_of_every_quantity() {
        let full = frame_body(8);
        let t = full.truncated(3).unwrap();
        assert_eq!(t.n_modes(), 3);
        // Every kept number is the full body's, bitwise.
        assert_eq!(t.freqs_hz, full.freqs_hz[..3]);
        for j in 0..3 {
            assert_eq!(t.k_modal[j], full.k_modal[j]);
            assert_eq!(t.c_modal[j], full.c_modal[j]);
            assert_eq!(t.m_modal[j], full.m_modal[j]);
            assert_eq!(t.inv.i8[j], full.inv.i8[j]);
            for r in 0..3 {
                assert_eq!(t.inv.i3[(r, j)], full.inv.i3[(r, j)]);
                assert_eq!(t.inv.i4[(r, j)], full.inv.i4[(r, j)]);
                for (a, b) in t.interface.iter().zip(&full.interface) {
                    assert_eq!(a.phi[(r, j)], b.phi[(r, j)]);
                    assert_eq!(a.psi[(r, j)], b.psi[(r, j)]);
                }
            }
            for k in 0..3 {
                assert_eq!(t.inv.i6[(j, k)], full.inv.i6[(j, k)]);
                assert_eq!(t.inv.i9[j][k], full.inv.i9[j][k]);
                assert_eq!(t.inv.i5[j].column(k), full.inv.i5[j].column(k));
            }
        }
        assert_eq!(t.inv.i5.len(), 3);
        assert!(t.inv.i5.iter().all(|m| m.shape() == (3, 3)));
        assert!(t.inv.i9.iter().all(|r| r.len() == 3));
        assert_eq!((t.inv.i1, t.inv.i2, t.inv.i7), (full.inv.i1, full.inv.i2, full.inv.i7));
        assert_eq!((t.mass, t.com, t.inertia), (full.mass, full.com, full.inertia));
        // The body is populated: a test on zeros would prove nothing (I3, I4 are rounding-level:
        // the modes are M-orthogonal to the rigid-body modes).
        assert!(t.inv.i5[1].amax() > 1e-3 && t.inv.i8[0].amax() > 1e-3 && t.inv.i9[0][2].amax() > 1e-3);
        assert!(t.interface[2].phi.amax() > 1e-3 && t.interface[0].psi.amax() > 1e-3);
        // Keeping all modes is the identity; more than N is an error naming both counts.
        assert_eq!(full.truncated(8).unwrap(), full);
        let e = full.truncated(9).unwrap_err().to_string();
        assert!(e.contains("9 modes requested") && e.contains("only 8"), "{e}");
    }

    /// Largest difference of two bodies' arrays, each relative to the array's largest entry.
    fn max_rel_diff(a: &ModalBody, b: &ModalBody) -> f64 {
        let dd = |x: &[f64], y: &[f64], floor: f64| {
            assert_eq!(x.len(), y.len());
            let s = x.iter().fold(floor, |m: f64, v| m.max(v.abs()));
            x.iter().zip(y).map(|(p, q)| (p - q).abs() / s).fold(0.0, f64::max)
        };
        let d = |x: &[f64], y: &[f64]| dd(x, y, 1e-300);
        // I3, I4 vanish for modes M-orthogonal to the rigid-body modes (they are rounding
        // noise): measured against the size of `M Phi` for mass-normalised modes, sqrt(mass).
        let sm = a.mass.sqrt();
        let mut w = d(&a.freqs_hz, &b.freqs_hz)
            .max(d(a.k_modal.as_slice(), b.k_modal.as_slice()))
            .max(d(a.c_modal.as_slice(), b.c_modal.as_slice()))
            .max(d(a.m_modal.as_slice(), b.m_modal.as_slice()))
            .max(dd(a.inv.i3.as_slice(), b.inv.i3.as_slice(), sm))
            .max(dd(a.inv.i4.as_slice(), b.inv.i4.as_slice(), sm))
            .max(d(a.inv.i6.as_slice(), b.inv.i6.as_slice()));
        for (p, q) in a.interface.iter().zip(&b.interface) {
            w = w.max(d(p.phi.as_slice(), q.phi.as_slice())).max(d(p.psi.as_slice(), q.psi.as_slice()));
        }
        for j in 0..a.n_modes() {
            w = w.max(d(a.inv.i5[j].as_slice(), b.inv.i5[j].as_slice())).max(d(a.inv.i8[j].as_slice(), b.inv.i8[j].as_slice()));
            for k in 0..a.n_modes() {
                w = w.max(d(a.inv.i9[j][k].as_slice(), b.inv.i9[j][k].as_slice()));
            }
        }
        w
    }

    #[test]
    fn truncating_the_reduction_equals_reducing_to_fewer_modes_to_rounding() {
        // The reduction computes the same modes however many are kept (the cluster
        // canonicalisation looks 4 modes ahead), but the products that clean the shapes and form
        // the invariants round differently for different column counts: equal to 1e-12, not
        // bitwise (measured 1.4e-15). Hence the lander always reduces to MAX_MODES and truncates.
        let full = frame_body(8);
        for n in [1, 3, 5] {
            let (t, direct) = (full.truncated(n).unwrap(), frame_body(n));
            assert_eq!(t.inv.i5.len(), direct.inv.i5.len());
            let e = max_rel_diff(&t, &direct);
            assert!(e < 1e-12, "n = {n}: {e:e}");
        }
        assert_eq!(full.truncated(0).unwrap(), frame_body(0), "the rigid body is the same bitwise");
    }
}
