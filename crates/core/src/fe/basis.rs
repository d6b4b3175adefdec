//! The modal basis a run uses, from a part's full modal data (vehicle.md section 9): Craig-Bampton
//! with every interface constraint mode kept plus `N` fixed-interface normal modes
//! ([`interface_basis`], the default), or the `N` lowest modes ([`ModalBody::truncated`], the
//! paper's literal reading); and the modal damping on the modes kept ([`ModalDamping`]).
//!
//! [`interface_basis`] works on the data alone (interface slices, modal stiffness, invariants),
//! so it serves the built-in FE models and users' modal files alike. The body's modes `E`
//! (n_e of them, M-orthogonal to the rigid-body motion) and the six rigid motions `R` span a
//! space in coordinates `z = [a; b]` (displacement `R a + E b`) with mass
//! `M_z = blockdiag(M_R, I6)` and stiffness `K_z = blockdiag(0, K_E)`; the interface DOF (all six
//! of every interface point) are `C z`, `C = [B_R, B_E]`. Within that space, exactly as
//! Craig-Bampton does on the full FE model:
//! - fixed-interface modes: the eigenvectors of `(K_z, M_z)` on the null space of `C`, the `N`
//!   lowest kept;
//! - constraint modes: for each unit interface displacement, the `z` of least strain energy
//!   (`z = (I - Z0 (Z0^T K_z Z0)^-1 Z0^T K_z) C^+ e_i`, `Z0` a null-space basis of `C`);
//! - the basis `[constraint modes, fixed-interface modes]` orthonormalised by its reduced
//!   eigenproblem; the six rigid-body modes (which the constraint modes contain) dropped and all
//!   the others kept: `6 n_p - 6 + N` modes for `n_p` interface points.
//!
//! When the body's data are themselves a Craig-Bampton reduction on the same interface points
//! with at least `N` fixed-interface modes (touchdown's built-in parts keep 20), the constraint
//! and fixed-interface modes found in their span are exactly those of the FE model (the span
//! holds the FE constraint modes, which minimise the strain energy over the whole FE space, and
//! its zero-interface subspace is the span of the fixed-interface modes), so the result equals a
//! direct Craig-Bampton reduction with `N` fixed-interface modes to rounding (tested). For other
//! data (e.g. free-free modes) it is the Rayleigh-Ritz approximation of that reduction within
//! the data's span, and an error when the span cannot represent every interface displacement.
//!
//! The new modes are combinations `E X` of the body's modes, so every quantity transforms
//! exactly: slices `Phi X`, `Psi X`; `I3 X`, `I4 X`, `X^T I6 X`; `I5'_j = sum_a X_aj I5_a X`,
//! `I8'_j = sum_a X_aj I8_a`, `I9'_jk = sum_ab X_aj X_bk I9_ab`.
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::body::{InterfacePoint, Invariants, ModalBody};
use super::modal::{momentum_clusters, split_rigid};
use super::{skew, FeError};
use crate::linalg::eigen::{spd_solve, sym_generalized_eigen_blocked};
use crate::linalg::general::null_space;

/// Modal damping of the modes a run keeps (vehicle.md section 9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModalDamping {
    /// MSC Adams' default (CRATIO): 1 % of critical below 100 Hz, 10 % from 100 Hz to below
    /// 1000 Hz, 100 % from 1000 Hz.
    Adams,
    /// The same ratio of critical for every mode.
    Constant(f64),
}

impl ModalDamping {
    /// The damping ratio of a mode of frequency `f_hz`.
    pub fn ratio(&self, f_hz: f64) -> f64 {
        match *self {
            ModalDamping::Adams => {
                if f_hz < 100.0 {
                    0.01
                } else if f_hz < 1000.0 {
                    0.10
                } else {
                    1.0
                }
            }
            ModalDamping::Constant(z) => z,
        }
    }

    /// Checks a constant ratio is finite and `>= 0`.
    pub fn validate(&self) -> Result<(), FeError> {
        match *self {
            ModalDamping::Constant(z) if !(z.is_finite() && z >= 0.0) => Err(FeError::InvalidInput(format!("damping ratio must be >= 0, got {z}"))),
            _ => Ok(()),
        }
    }
}

impl ModalBody {
    /// The same body with modal damping `d`: `c_modal_j = 2 zeta(f_j) omega_j m_modal_j`.
    pub fn with_damping(&self, d: ModalDamping) -> Result<ModalBody, FeError> {
        d.validate()?;
        let mut b = self.clone();
        for j in 0..b.n_modes() {
            let w = b.k_modal[j].max(0.0).sqrt();
            b.c_modal[j] = 2.0 * d.ratio(b.freqs_hz[j]) * w * b.m_modal[j];
        }
        b.damping = d;
        Ok(b)
    }
}

/// Relative size of the rigid-body coupling invariants `I3`, `I4` accepted: the body's modes must
/// be M-orthogonal to the rigid-body motion (deformation modes only).
pub const RIGID_COUPLING_TOL: f64 = 1e-6;
/// Relative singular value below which the interface displacements count as not representable.
pub const RANK_TOL: f64 = 1e-9;

/// The Craig-Bampton basis with all interface constraint modes and `n_fixed` fixed-interface
/// modes, from `body`'s modes, with the interface points `body.interface` (all six DOF of each)
/// as the boundary (see the module documentation). Modes ascending in frequency, mass-normalised;
/// `damping` gives `c_modal`; the rigid data are kept. Errors name the problem: no interface
/// point, modes not orthogonal to rigid-body motion, interface displacements the modes cannot
/// represent, fewer fixed-interface modes in the data than `n_fixed`.
pub fn interface_basis(body: &ModalBody, n_fixed: usize, damping: ModalDamping) -> Result<ModalBody, FeError> {
    let (x, omega2) = interface_transform(body, n_fixed)?;
    if x.ncols() == body.n_modes() {
        // The data hold exactly `n_fixed` fixed-interface modes: the basis spans the data's
        // whole space, whose normal modes the data are (diagonal modal stiffness; the file
        // format requires it). Keep them as they are, so that data written from this function
        // reproduce it bitwise.
        return body.with_damping(damping);
    }
    transform(body, &x, &omega2).with_damping(damping)
}

/// The coefficients `X` (`n_e x n`) of [`interface_basis`]'s modes in `body`'s modes (new modes
/// `E X`, mass-normalised) and their squared circular frequencies, ascending.
pub fn interface_transform(body: &ModalBody, n_fixed: usize) -> Result<(DMatrix<f64>, Vec<f64>), FeError> {
    let ne = body.n_modes();
    let np = body.interface.len();
    if np == 0 {
        return Err(FeError::InvalidInput("the Craig-Bampton basis needs at least one interface point".into()));
    }
    let nb = 6 * np;
    let inv = &body.inv;
    let coupling = inv.i3.amax() / inv.i1.sqrt() + inv.i4.amax() / inv.i7.trace().sqrt();
    if !(coupling <= RIGID_COUPLING_TOL) {
        return Err(FeError::InvalidInput(format!(
            "the modes are not orthogonal to rigid-body motion (|I3| / sqrt(I1) + |I4| / sqrt(tr I7) = {coupling:.3e}, tolerance {RIGID_COUPLING_TOL:e}): give deformation modes only"
        )));
    }
    let nz = 6 + ne;
    // C = [B_R, B_E]: interface translations and rotations of z.
    let pos: Vec<Vector3<f64>> = body.interface.iter().map(|p| p.pos).collect();
    let mut c = DMatrix::zeros(nb, nz);
    c.columns_mut(0, 6).copy_from(&rigid_interface_matrix(&pos));
    c.columns_mut(6, ne).copy_from(&interface_matrix(body));
    // M_z, K_z.
    let mut mz = DMatrix::zeros(nz, nz);
    let ms2 = skew(&inv.i2);
    for a in 0..3 {
        mz[(a, a)] = inv.i1;
        for b in 0..3 {
            mz[(a, 3 + b)] = -ms2[(a, b)];
            mz[(3 + a, b)] = ms2[(a, b)];
            mz[(3 + a, 3 + b)] = 0.5 * (inv.i7[(a, b)] + inv.i7[(b, a)]);
        }
    }
    for i in 0..ne {
        for j in 0..ne {
            mz[(6 + i, 6 + j)] = 0.5 * (inv.i6[(i, j)] + inv.i6[(j, i)]);
        }
    }
    let mut kz = DMatrix::zeros(nz, nz);
    for j in 0..ne {
        kz[(6 + j, 6 + j)] = body.k_modal[j];
    }
    // Rank of C: every interface displacement must be representable.
    let sv = c.clone().svd(false, false).singular_values;
    let smax = sv.max();
    let rank = sv.iter().filter(|&&s| s > RANK_TOL * smax).count();
    if rank < nb {
        return Err(FeError::InvalidInput(format!(
            "the {ne} modes and the rigid-body motion represent only {rank} of the {nb} interface displacements ({np} points x 6): the Craig-Bampton basis needs modal data that hold the interface constraint modes (e.g. a Craig-Bampton export on these interface points)"
        )));
    }
    let z0 = null_space(&c, RANK_TOL).map_err(|e| FeError::InvalidInput(e.to_string()))?;
    let avail = z0.ncols();
    if n_fixed > avail {
        return Err(FeError::InvalidInput(format!(
            "{n_fixed} fixed-interface modes requested, the modal data hold only {avail} ({ne} modes, {} of them taken by the interface constraint modes)",
            ne - avail
        )));
    }
    // Fixed-interface modes.
    let kf = sym(&(z0.transpose() * &kz * &z0));
    let mf = sym(&(z0.transpose() * &mz * &z0));
    let mut fixed = DMatrix::zeros(nz, n_fixed);
    let mut kf_chol = None;
    if avail > 0 {
        let e = sym_generalized_eigen_blocked(&kf, &mf, 1)?;
        if !(e.values[0] > 0.0) {
            return Err(FeError::InvalidInput(format!(
                "a motion with the interface points fixed has no stiffness (eigenvalue {:e}): the modal data are not those of a connected structure",
                e.values[0]
            )));
        }
        // resolved within degenerate clusters by their rigid-body momentum, as the FE
        // reduction does (`momentum_clusters`)
        let mut fz = &z0 * e.vectors;
        let h = mz.rows(0, 6) * &fz;
        momentum_clusters(e.values.as_slice(), &mut fz, &h);
        fixed = fz.columns(0, n_fixed).into_owned();
        kf_chol = Some(kf);
    }
    // Constraint modes: least strain energy for each unit interface displacement.
    let cp = c.clone().svd(true, true).pseudo_inverse(RANK_TOL * smax).map_err(|e| FeError::InvalidInput(e.into()))?;
    let psi = match &kf_chol {
        Some(kf) => {
            let w = spd_solve(kf, &(z0.transpose() * &kz * &cp))?;
            &cp - &z0 * w
        }
        None => cp,
    };
    let mut t = DMatrix::zeros(nz, nb + n_fixed);
    t.columns_mut(0, nb).copy_from(&psi);
    t.columns_mut(nb, n_fixed).copy_from(&fixed);
    let kt = sym(&(t.transpose() * &kz * &t));
    let mt = sym(&(t.transpose() * &mz * &t));
    let e = sym_generalized_eigen_blocked(&kt, &mt, 1)?;
    split_rigid(e.values.as_slice())?;
    let n_new = nb + n_fixed - 6;
    let xz = &t * e.vectors.columns(6, n_new);
    // The elastic vectors are M-orthogonal to the rigid ones, so their rigid part vanishes (to
    // rounding): the new modes are E X.
    let mut x = xz.rows(6, ne).into_owned();
    let i6 = mz.view((6, 6), (ne, ne)).into_owned();
    for j in 0..n_new {
        for i in 0..j {
            let cij = x.column(j).dot(&(&i6 * x.column(i)));
            let ci = x.column(i).into_owned();
            x.column_mut(j).axpy(-cij, &ci, 1.0);
        }
        let nm = x.column(j).dot(&(&i6 * x.column(j))).sqrt();
        if !(nm.is_finite() && nm > 0.0) {
            return Err(FeError::RigidModes("a Craig-Bampton mode vanished after removing rigid-body motion".into()));
        }
        x.column_mut(j).scale_mut(1.0 / nm);
        let amax = x.column(j).amax();
        if let Some(v) = x.column(j).iter().find(|v| v.abs() > 0.1 * amax).copied() {
            if v < 0.0 {
                x.column_mut(j).neg_mut();
            }
        }
    }
    let omega2: Vec<f64> = e.values.iter().skip(6).take(n_new).copied().collect();
    Ok((x, omega2))
}

fn sym(a: &DMatrix<f64>) -> DMatrix<f64> {
    0.5 * (a + a.transpose())
}

/// The body with modes `E X` and squared circular frequencies `omega2` (rigid data kept; damping
/// to be set by the caller).
fn transform(body: &ModalBody, x: &DMatrix<f64>, omega2: &[f64]) -> ModalBody {
    let inv = &body.inv;
    let (ne, n) = (x.nrows(), x.ncols());
    let i5x: Vec<DMatrix<f64>> = inv.i5.iter().map(|m| m * x).collect();
    let i5 = (0..n)
        .map(|j| {
            let mut acc = DMatrix::zeros(3, n);
            for a in 0..ne {
                acc += &i5x[a] * x[(a, j)];
            }
            acc
        })
        .collect();
    let i8 = (0..n)
        .map(|j| {
            let mut acc = Matrix3::zeros();
            for a in 0..ne {
                acc += inv.i8[a] * x[(a, j)];
            }
            acc
        })
        .collect();
    // W_ak = sum_b I9_ab X_bk, then I9'_jk = sum_a X_aj W_ak.
    let w: Vec<Vec<Matrix3<f64>>> = (0..ne)
        .map(|a| {
            (0..n)
                .map(|k| {
                    let mut acc = Matrix3::zeros();
                    for b in 0..ne {
                        acc += inv.i9[a][b] * x[(b, k)];
                    }
                    acc
                })
                .collect()
        })
        .collect();
    let i9 = (0..n)
        .map(|j| {
            (0..n)
                .map(|k| {
                    let mut acc = Matrix3::zeros();
                    for a in 0..ne {
                        acc += w[a][k] * x[(a, j)];
                    }
                    acc
                })
                .collect()
        })
        .collect();
    let i6 = sym(&(x.transpose() * &inv.i6 * x));
    let k_modal = DVector::from_iterator(n, omega2.iter().copied());
    ModalBody {
        mass: body.mass,
        com: body.com,
        inertia: body.inertia,
        freqs_hz: omega2.iter().map(|w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect(),
        m_modal: DVector::from_iterator(n, (0..n).map(|j| i6[(j, j)])),
        k_modal,
        c_modal: DVector::zeros(n),
        damping: body.damping,
        interface: body.interface.iter().map(|p| InterfacePoint { node: p.node, pos: p.pos, phi: &p.phi * x, psi: &p.psi * x }).collect(),
        inv: Invariants { i1: inv.i1, i2: inv.i2, i3: &inv.i3 * x, i4: &inv.i4 * x, i5, i6, i7: inv.i7, i8, i9 },
    }
}

/// The interface DOF of a body's modes: `6 n_p x N` (per point: translations, rotations).
pub fn interface_matrix(body: &ModalBody) -> DMatrix<f64> {
    let n = body.n_modes();
    let mut b = DMatrix::zeros(6 * body.interface.len(), n);
    for (p, ip) in body.interface.iter().enumerate() {
        for a in 0..3 {
            for j in 0..n {
                b[(6 * p + a, j)] = ip.phi[(a, j)];
                b[(6 * p + 3 + a, j)] = ip.psi[(a, j)];
            }
        }
    }
    b
}

/// Rigid-body interface DOF `B_R` (6 n_p x 6) of unit translations and rotations about the frame
/// origin, for points at `pos`.
pub fn rigid_interface_matrix(pos: &[Vector3<f64>]) -> DMatrix<f64> {
    let mut b = DMatrix::zeros(6 * pos.len(), 6);
    for (p, s) in pos.iter().enumerate() {
        let ms = -skew(s);
        for a in 0..3 {
            b[(6 * p + a, a)] = 1.0;
            b[(6 * p + 3 + a, 3 + a)] = 1.0;
            for c in 0..3 {
                b[(6 * p + a, 3 + c)] = ms[(a, c)];
            }
        }
    }
    b
}
