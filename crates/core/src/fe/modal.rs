//! Modal reduction: free-free normal modes or Craig-Bampton, orthonormalised, rigid-body modes
//! removed, the N lowest deformation modes kept.
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

use super::assembly::{select, FeModel, Fixity};
use super::FeError;
use crate::linalg::eigen::{spd_solve, sym_generalized_eigen_blocked};

/// Reduction method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reduction {
    /// Free-free normal modes of the full model; the 6 rigid-body modes dropped.
    FreeFree,
    /// Craig-Bampton: static constraint modes of all 6 DOF of every interface node plus
    /// `fixed_interface_modes` fixed-interface normal modes; the reduced eigenproblem is solved
    /// to orthonormalise, the 6 rigid modes dropped. The default (better for pin-loaded members).
    CraigBampton {
        /// Number of fixed-interface normal modes kept in the reduction basis.
        fixed_interface_modes: usize,
    },
}

impl Default for Reduction {
    fn default() -> Self {
        Reduction::CraigBampton { fixed_interface_modes: 20 }
    }
}

/// Deformation modes of a free body.
#[derive(Clone, Debug)]
pub struct ModalBasis {
    /// Squared circular frequencies `omega^2`, rad^2/s^2, ascending (length N).
    pub omega2: Vec<f64>,
    /// Mode shapes as columns (n_dof x N), model axes, mass-normalised (`Phi^T M Phi = I`, kg)
    /// and M-orthogonal to the rigid-body modes.
    pub shapes: DMatrix<f64>,
}

impl ModalBasis {
    /// Natural frequencies in Hz.
    pub fn freqs_hz(&self) -> Vec<f64> {
        self.omega2.iter().map(|w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect()
    }
}

/// Relative gap below which the 6 lowest eigenvalues count as rigid-body modes.
const RIGID_RATIO: f64 = 1e-3;

/// Checks the 6 lowest eigenvalues are rigid-body modes (near zero against the 7th).
pub(crate) fn split_rigid(values: &[f64]) -> Result<(), FeError> {
    if values.len() < 7 {
        return Err(FeError::RigidModes(format!("only {} modes in the basis, need more than 6", values.len())));
    }
    let l6 = values[6];
    if !(l6 > 0.0) {
        return Err(FeError::RigidModes(format!("7th eigenvalue {l6:e} is not positive: mechanism or disconnected model")));
    }
    if values[5].abs() > RIGID_RATIO * l6 {
        return Err(FeError::RigidModes(format!(
            "6th eigenvalue {:e} is not near zero against the 7th {l6:e}: the model is constrained or ill-conditioned",
            values[5]
        )));
    }
    Ok(())
}

/// Makes `shapes` exactly M-orthogonal to the rigid modes `r` and M-orthonormal (modified
/// Gram-Schmidt; the corrections are at rounding level for true eigenvectors). The eigenvalues
/// are kept from the solver: Rayleigh quotients of the vectors are less accurate (rounding noise
/// in a vector is weighted by the highest mesh frequencies).
fn clean(shapes: &mut DMatrix<f64>, r: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<(), FeError> {
    let mr = r.transpose() * m * r;
    let chol = mr.clone().cholesky().ok_or_else(|| FeError::RigidModes("rigid-body mass matrix is singular".into()))?;
    let proj = chol.solve(&(r.transpose() * m * &*shapes));
    *shapes -= r * proj;
    let n = shapes.ncols();
    for j in 0..n {
        for i in 0..j {
            let mi = m * shapes.column(i);
            let c = shapes.column(j).dot(&mi);
            let ci = shapes.column(i).into_owned();
            shapes.column_mut(j).axpy(-c, &ci, 1.0);
        }
        let nm = shapes.column(j).dot(&(m * shapes.column(j))).sqrt();
        if !(nm.is_finite() && nm > 0.0) {
            return Err(FeError::RigidModes("a deformation mode vanished after removing rigid-body motion".into()));
        }
        shapes.column_mut(j).scale_mut(1.0 / nm);
    }
    Ok(())
}

/// Keeps eigenpairs 6..6+n of a free problem, checked.
fn keep_elastic(values: &[f64], vectors: &DMatrix<f64>, n: usize) -> Result<(Vec<f64>, DMatrix<f64>), FeError> {
    split_rigid(values)?;
    if 6 + n > values.len() {
        return Err(FeError::InvalidInput(format!("{n} deformation modes requested, the basis has only {}", values.len() - 6)));
    }
    // a few extra modes so that a degenerate cluster cut by the truncation is resolved
    // deterministically (see `canonicalise`)
    let n_ext = (n + 4).min(values.len() - 6);
    Ok((values[6..6 + n_ext].to_vec(), vectors.columns(6, n_ext).into_owned()))
}

/// The `n_modes` lowest deformation modes of the free (unconstrained) model with stiffness `k`
/// and mass `m` (assembled from `model`), by `reduction`; `interface_nodes` are the
/// Craig-Bampton boundary nodes (all 6 DOF each; ignored for free-free).
pub fn reduce(
    model: &FeModel,
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    interface_nodes: &[usize],
    reduction: Reduction,
    n_modes: usize,
) -> Result<ModalBasis, FeError> {
    let ndof = model.n_dof();
    if k.nrows() != ndof || m.nrows() != ndof {
        return Err(FeError::InvalidInput("K/M size does not match the model".into()));
    }
    let r = model.rigid_modes(&Vector3::zeros());
    if n_modes == 0 {
        return Ok(ModalBasis { omega2: vec![], shapes: DMatrix::zeros(ndof, 0) });
    }
    let (omega2, mut shapes) = match reduction {
        Reduction::FreeFree => {
            let e = sym_generalized_eigen_blocked(k, m, 3)?;
            keep_elastic(e.values.as_slice(), &e.vectors, n_modes)?
        }
        Reduction::CraigBampton { fixed_interface_modes } => {
            if interface_nodes.is_empty() {
                return Err(FeError::InvalidInput("Craig-Bampton needs at least one interface node".into()));
            }
            let mut is_b = vec![false; ndof];
            for &nd in interface_nodes {
                if nd >= model.nodes.len() {
                    return Err(FeError::InvalidInput(format!("interface node {nd} out of range")));
                }
                for d in 0..6 {
                    is_b[6 * nd + d] = true;
                }
            }
            let b: Vec<usize> = (0..ndof).filter(|&i| is_b[i]).collect();
            let i: Vec<usize> = (0..ndof).filter(|&i| !is_b[i]).collect();
            let nb = b.len();
            let ni = i.len();
            let nfi = fixed_interface_modes.min(ni);
            let mut t = DMatrix::zeros(ndof, nb + nfi);
            for (c, &row) in b.iter().enumerate() {
                t[(row, c)] = 1.0;
            }
            if ni > 0 {
                let kii = select(k, &i, &i);
                let kib = select(k, &i, &b);
                let psi = -spd_solve(&kii, &kib).map_err(|e| {
                    FeError::InvalidInput(format!("interior stiffness with fixed interfaces is not positive definite ({e}): is the model connected?"))
                })?;
                for (rr, &row) in i.iter().enumerate() {
                    for c in 0..nb {
                        t[(row, c)] = psi[(rr, c)];
                    }
                }
                if nfi > 0 {
                    let mii = select(m, &i, &i);
                    let e = sym_generalized_eigen_blocked(&kii, &mii, 3)?;
                    // Fixed-interface modes resolved within degenerate clusters by their
                    // rigid-body momentum (see `momentum_clusters`), looking past the cut.
                    let n_ext = (nfi + 4).min(ni);
                    let mut full = DMatrix::zeros(ndof, n_ext);
                    for (rr, &row) in i.iter().enumerate() {
                        for c in 0..n_ext {
                            full[(row, c)] = e.vectors[(rr, c)];
                        }
                    }
                    let h = r.transpose() * m * &full;
                    momentum_clusters(&e.values.as_slice()[..n_ext], &mut full, &h);
                    for &row in &i {
                        for c in 0..nfi {
                            t[(row, nb + c)] = full[(row, c)];
                        }
                    }
                }
            }
            let kr = t.transpose() * k * &t;
            let mr = t.transpose() * m * &t;
            let kr = 0.5 * (&kr + kr.transpose());
            let mr = 0.5 * (&mr + mr.transpose());
            let e = sym_generalized_eigen_blocked(&kr, &mr, 1)?;
            let (w2, q) = keep_elastic(e.values.as_slice(), &e.vectors, n_modes)?;
            (w2, t * q)
        }
    };
    clean(&mut shapes, &r, m)?;
    let (omega2, shapes) = canonicalise(omega2, shapes, n_modes);
    Ok(ModalBasis { omega2, shapes })
}

/// Relative eigenvalue gap below which modes count as one (degenerate) cluster.
pub(crate) const CLUSTER_TOL: f64 = 1e-6;

/// Resolves the basis within each cluster of (nearly) equal eigenvalues `values` of the vectors
/// `vecs` (columns) by their rigid-body momenta `h` (6 x n: the M-products with the unit rigid
/// translations and rotations): the cluster is rotated to diagonalise `H_c^T W H_c`, `W` weighting
/// the six components by 1..6, ascending. Used for the fixed-interface modes of Craig-Bampton,
/// which have no interface displacement to tell them apart: when `N` cuts a degenerate pair (the
/// two bending planes of a tube), the mode kept is set by the data, and the same by the FE
/// reduction and by [`interface_basis`](super::basis::interface_basis) on modal data (the
/// momentum is a physical quantity both can compute). For a strut in the leg plane the in-plane
/// member comes first.
pub(crate) fn momentum_clusters(values: &[f64], vecs: &mut DMatrix<f64>, h: &DMatrix<f64>) {
    let total = values.len();
    let mut start = 0;
    while start < total {
        let mut end = start + 1;
        while end < total && (values[end] - values[start]).abs() <= CLUSTER_TOL * values[start].abs().max(1e-300) {
            end += 1;
        }
        let k = end - start;
        if k > 1 {
            let hc = h.columns(start, k);
            let b = DMatrix::from_fn(k, k, |i, j| (0..6).map(|d| (d + 1) as f64 * hc[(d, i)] * hc[(d, j)]).sum::<f64>());
            let se = nalgebra::SymmetricEigen::new(b);
            let mut order: Vec<usize> = (0..k).collect();
            order.sort_by(|&a, &c| se.eigenvalues[a].total_cmp(&se.eigenvalues[c]));
            let q = DMatrix::from_fn(k, k, |i, j| se.eigenvectors[(i, order[j])]);
            let rotated = vecs.columns(start, k) * q;
            vecs.columns_mut(start, k).copy_from(&rotated);
        }
        start = end;
    }
}

/// Makes the basis deterministic: within each cluster of (nearly) equal eigenvalues — e.g. the
/// two bending planes of a tube — the eigenvectors are rotated to diagonalise
/// `B = Phi_c^T W Phi_c`, with `W` weighting the x, y, z translations of every node by 1, 2, 3, so
/// each mode of a pair bends in a definite plane (for a strut whose axis lies in a coordinate
/// plane: in that plane and normal to it) instead of one chosen by rounding; then the sign is
/// fixed (the first component above 10 % of the largest is positive). The rotation is orthogonal
/// within the cluster, so M-orthonormality is kept; eigenvalues become the diagonal of the
/// rotated `diag(omega2)`. Modes are computed beyond `n` so that a cluster cut by the truncation is
/// resolved the same way; the first `n` are returned.
fn canonicalise(omega2: Vec<f64>, mut shapes: DMatrix<f64>, n: usize) -> (Vec<f64>, DMatrix<f64>) {
    let total = omega2.len();
    let mut w2 = omega2.clone();
    let mut start = 0;
    while start < total {
        let mut end = start + 1;
        while end < total && (omega2[end] - omega2[start]).abs() <= CLUSTER_TOL * omega2[start].abs().max(1e-300) {
            end += 1;
        }
        let k = end - start;
        if k > 1 {
            let pc = shapes.columns(start, k).into_owned();
            let mut b = DMatrix::zeros(k, k);
            for i in 0..k {
                for j in 0..k {
                    let mut acc = 0.0;
                    for row in 0..pc.nrows() {
                        let dof = row % 6;
                        if dof < 3 {
                            acc += (dof + 1) as f64 * pc[(row, i)] * pc[(row, j)];
                        }
                    }
                    b[(i, j)] = acc;
                }
            }
            let e = nalgebra::SymmetricEigen::new(b);
            let mut order: Vec<usize> = (0..k).collect();
            order.sort_by(|&a, &c| e.eigenvalues[a].total_cmp(&e.eigenvalues[c]));
            let q = DMatrix::from_fn(k, k, |i, j| e.eigenvectors[(i, order[j])]);
            let rotated = &pc * &q;
            let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&omega2[start..end]));
            let lr = q.transpose() * lam * &q;
            shapes.columns_mut(start, k).copy_from(&rotated);
            for i in 0..k {
                w2[start + i] = lr[(i, i)];
            }
        }
        start = end;
    }
    for j in 0..shapes.ncols() {
        let amax = shapes.column(j).amax();
        if let Some(v) = shapes.column(j).iter().find(|v| v.abs() > 0.1 * amax).copied() {
            if v < 0.0 {
                shapes.column_mut(j).neg_mut();
            }
        }
    }
    let n = n.min(total);
    (w2[..n].to_vec(), shapes.columns(0, n).into_owned())
}

/// Normal modes of the model with the boundary conditions `fixity` (all modes, ascending), as
/// full-length shapes (fixed DOF zero). For checks against analytic cases.
pub fn constrained_modes(model: &FeModel, fixity: &Fixity) -> Result<(Vec<f64>, DMatrix<f64>), FeError> {
    let (k, m) = model.assemble()?;
    let free = fixity.free_dofs(model.nodes.len())?;
    if free.is_empty() {
        return Err(FeError::InvalidInput("all DOF are fixed".into()));
    }
    let e = sym_generalized_eigen_blocked(&select(&k, &free, &free), &select(&m, &free, &free), 3)?;
    let mut shapes = DMatrix::zeros(model.n_dof(), free.len());
    for (r, &row) in free.iter().enumerate() {
        for c in 0..free.len() {
            shapes[(row, c)] = e.vectors[(r, c)];
        }
    }
    Ok((e.values.iter().copied().collect(), shapes))
}
