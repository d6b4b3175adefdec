//! Generalized symmetric-definite eigenproblem `K x = lambda M x` (faer has no generalized
//! symmetric solver): Cholesky `M = L L^T`, standard problem `C = L^-1 K L^-T`, faer's
//! self-adjoint eigendecomposition `C y = lambda y`, back-transform `x = L^-T y`.
//!
//! Inputs and outputs are nalgebra matrices so that faer stays inside `core::linalg`.
//! `K` may be singular (free-free structures: rigid-body eigenvalues come out near zero, possibly
//! slightly negative by rounding); `M` must be symmetric positive definite.
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Mat, Par, Side};
use nalgebra::{DMatrix, DVector};

/// Failure of the generalized eigen solver, naming the problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// The matrices are not square or not of the same size.
    #[error("eigenproblem: matrices must be square and of equal size (K {k_rows}x{k_cols}, M {m_rows}x{m_cols})")]
    Shape {
        /// Rows of K.
        k_rows: usize,
        /// Columns of K.
        k_cols: usize,
        /// Rows of M.
        m_rows: usize,
        /// Columns of M.
        m_cols: usize,
    },
    /// The problem has no unknowns.
    #[error("eigenproblem: empty matrices")]
    Empty,
    /// An input entry is NaN or infinite.
    #[error("eigenproblem: non-finite entry in {0}")]
    NonFiniteInput(&'static str),
    /// An input matrix is not symmetric (relative asymmetry given).
    #[error("eigenproblem: {which} is not symmetric (relative asymmetry {asym:e})")]
    NotSymmetric {
        /// "K" or "M".
        which: &'static str,
        /// max |A_ij - A_ji| / max |A_ij|.
        asym: f64,
    },
    /// The Cholesky factorisation of M failed: M is not positive definite.
    #[error("eigenproblem: mass matrix is not positive definite (pivot {index})")]
    MassNotPositiveDefinite {
        /// Index of the failing pivot.
        index: usize,
    },
    /// faer's eigendecomposition did not converge.
    #[error("eigenproblem: the symmetric eigendecomposition did not converge")]
    NoConvergence,
    /// The result contains NaN or infinity (faer does not always report this).
    #[error("eigenproblem: non-finite result")]
    NonFiniteResult,
}

/// Eigenpairs of `K x = lambda M x`, eigenvalues ascending.
#[derive(Clone, Debug)]
pub struct GenEigen {
    /// Eigenvalues `lambda = omega^2` (units of K/M, e.g. rad^2/s^2), ascending.
    pub values: DVector<f64>,
    /// Eigenvectors as columns, M-orthonormal: `X^T M X = I`, `X^T K X = diag(values)`.
    pub vectors: DMatrix<f64>,
}

fn check_symmetric(a: &DMatrix<f64>, which: &'static str) -> Result<(), EigenError> {
    if a.iter().any(|x| !x.is_finite()) {
        return Err(EigenError::NonFiniteInput(which));
    }
    let scale = a.amax();
    if scale == 0.0 {
        return Ok(());
    }
    let n = a.nrows();
    let mut asym = 0.0_f64;
    for j in 0..n {
        for i in 0..j {
            asym = asym.max((a[(i, j)] - a[(j, i)]).abs());
        }
    }
    let rel = asym / scale;
    if rel > 1e-10 {
        return Err(EigenError::NotSymmetric { which, asym: rel });
    }
    Ok(())
}

fn to_faer_sym(a: &DMatrix<f64>) -> Mat<f64> {
    // symmetrised copy
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// Solves `K x = lambda M x` for symmetric `K` (may be singular or indefinite) and symmetric
/// positive definite `M`. Returns all eigenpairs, eigenvalues ascending, eigenvectors
/// M-orthonormal. Errors name the problem (shape, asymmetry, M not positive definite,
/// non-convergence, non-finite output).
pub fn sym_generalized_eigen(k: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<GenEigen, EigenError> {
    sym_generalized_eigen_blocked(k, m, 1)
}

/// As [`sym_generalized_eigen`], equilibrating `M` by the inverse square roots of its diagonal
/// blocks of `block` DOF (e.g. 3 for the translation / rotation triples of FE nodes; falls back to
/// the diagonal when `block` does not divide the size). Better accuracy when the mass of a block
/// is strongly anisotropic in the chosen axes.
pub fn sym_generalized_eigen_blocked(k: &DMatrix<f64>, m: &DMatrix<f64>, block: usize) -> Result<GenEigen, EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(EigenError::Shape { k_rows: k.nrows(), k_cols: k.ncols(), m_rows: m.nrows(), m_cols: m.ncols() });
    }
    if n == 0 {
        return Err(EigenError::Empty);
    }
    check_symmetric(k, "K")?;
    check_symmetric(m, "M")?;
    // Equilibrate with D = blockdiag(M_pp^-1/2) (blocks of `block` DOF, or the diagonal):
    // M' = D M D has identity diagonal blocks, K' = D K D, the same eigenvalues, eigenvectors
    // x = D x'. Without it, small rotational masses in oblique axes inflate the rounding errors of
    // L^-1 K L^-T (rigid-body modes of a free beam came out at ~1 Hz instead of ~0).
    let bs = if block > 1 && n.is_multiple_of(block) { block } else { 1 };
    let mut dsc = DMatrix::zeros(n, n);
    for b0 in (0..n).step_by(bs) {
        let blk = m.view((b0, b0), (bs, bs)).into_owned();
        let blk = 0.5 * (&blk + blk.transpose());
        let e = blk.symmetric_eigen();
        if let Some(i) = (0..bs).find(|&i| !(e.eigenvalues[i] > 0.0)) {
            return Err(EigenError::MassNotPositiveDefinite { index: b0 + i });
        }
        let inv_sqrt = &e.eigenvectors * DMatrix::from_diagonal(&e.eigenvalues.map(|l| 1.0 / l.sqrt())) * e.eigenvectors.transpose();
        dsc.view_mut((b0, b0), (bs, bs)).copy_from(&inv_sqrt);
    }
    let m = &(&dsc * m * &dsc);
    let k = &(&dsc * k * &dsc);
    let mf = to_faer_sym(m);
    let llt = mf.llt(Side::Lower).map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => EigenError::MassNotPositiveDefinite { index },
    })?;
    let l = llt.L();
    // X = L^-1 K
    let mut x = to_faer_sym(k);
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    // C = L^-1 (L^-1 K)^T = L^-1 K L^-T
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let cs = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = cs.self_adjoint_eigen(Side::Lower).map_err(|_| EigenError::NoConvergence)?;
    let s = evd.S().column_vector();
    let mut y = evd.U().to_owned();
    // x = L^-T y
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let mut idx: Vec<usize> = (0..n).collect();
    let vals: Vec<f64> = (0..n).map(|i| s[i]).collect();
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(EigenError::NonFiniteResult);
    }
    idx.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
    let values = DVector::from_fn(n, |i, _| vals[idx[i]]);
    let vectors = &dsc * DMatrix::from_fn(n, n, |i, j| y[(i, idx[j])]);
    if vectors.iter().any(|v| !v.is_finite()) {
        return Err(EigenError::NonFiniteResult);
    }
    Ok(GenEigen { values, vectors })
}

/// Solves `A X = B` for symmetric positive definite `A` by Cholesky (faer). Errors when `A` is
/// not positive definite (e.g. an unconstrained structure) or the result is not finite.
pub fn spd_solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, EigenError> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n {
        return Err(EigenError::Shape { k_rows: a.nrows(), k_cols: a.ncols(), m_rows: b.nrows(), m_cols: b.ncols() });
    }
    if n == 0 {
        return Err(EigenError::Empty);
    }
    check_symmetric(a, "A")?;
    if b.iter().any(|x| !x.is_finite()) {
        return Err(EigenError::NonFiniteInput("B"));
    }
    let af = to_faer_sym(a);
    let llt = af.llt(Side::Lower).map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => EigenError::MassNotPositiveDefinite { index },
    })?;
    let l = llt.L();
    let mut x = Mat::from_fn(n, b.ncols(), |i, j| b[(i, j)]);
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    solve_upper_triangular_in_place(l.transpose(), x.as_mut(), Par::Seq);
    let out = DMatrix::from_fn(n, b.ncols(), |i, j| x[(i, j)]);
    if out.iter().any(|v| !v.is_finite()) {
        return Err(EigenError::NonFiniteResult);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_dof_spring_mass_matches_analytic() {
        // m1 = 1, m2 = 2; springs k1 = 3 (ground-1), k2 = 2 (1-2)
        let k = DMatrix::from_row_slice(2, 2, &[5.0, -2.0, -2.0, 2.0]);
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let e = sym_generalized_eigen(&k, &m).unwrap();
        // det(K - l M) = (5-l)(2-2l) - 4 = 2 l^2 - 12 l + 6 = 0 -> l = 3 -+ sqrt(6)
        let l1 = 3.0 - 6f64.sqrt();
        let l2 = 3.0 + 6f64.sqrt();
        assert!((e.values[0] - l1).abs() < 1e-12);
        assert!((e.values[1] - l2).abs() < 1e-12);
        let xtmx = e.vectors.transpose() * &m * &e.vectors;
        assert!((xtmx - DMatrix::identity(2, 2)).amax() < 1e-12);
        let r = &k * &e.vectors - &m * &e.vectors * DMatrix::from_diagonal(&e.values);
        assert!(r.amax() < 1e-12);
    }

    #[test]
    fn singular_k_gives_zero_eigenvalue() {
        let k = DMatrix::from_row_slice(2, 2, &[1.0, -1.0, -1.0, 1.0]);
        let m = DMatrix::identity(2, 2);
        let e = sym_generalized_eigen(&k, &m).unwrap();
        assert!(e.values[0].abs() < 1e-14);
        assert!((e.values[1] - 2.0).abs() < 1e-14);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let k = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        let m = DMatrix::identity(2, 2);
        assert!(matches!(sym_generalized_eigen(&k, &m), Err(EigenError::NotSymmetric { which: "K", .. })));
        let k = DMatrix::identity(2, 2);
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert!(matches!(sym_generalized_eigen(&k, &m), Err(EigenError::MassNotPositiveDefinite { .. })));
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, f64::NAN]);
        assert!(matches!(sym_generalized_eigen(&k, &m), Err(EigenError::NonFiniteInput("M"))));
        assert!(matches!(sym_generalized_eigen(&k, &DMatrix::identity(3, 3)), Err(EigenError::Shape { .. })));
    }

    #[test]
    fn spd_solve_solves() {
        let a = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 2.0]);
        let x = spd_solve(&a, &b).unwrap();
        assert!((&a * &x - &b).amax() < 1e-14);
        assert!(spd_solve(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]), &b).is_err());
    }
}
