//! Dense tools for the linearised system's modes: an orthonormal null-space basis (faer's SVD)
//! and the eigenvalues and eigenvectors of a general real matrix (faer's real Schur form).
//! Inputs and outputs are nalgebra matrices so that faer stays inside `core::linalg`.
//! (faer's decompositions can return NaN without an error: every result is checked.)
use faer::Mat;
use nalgebra::DMatrix;

/// Errors of the general dense tools.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeneralError {
    /// An input holds NaN or infinity.
    #[error("{0}: non-finite input")]
    NonFiniteInput(&'static str),
    /// The matrix is not square.
    #[error("{what}: {rows} x {cols} matrix, square required")]
    NotSquare { what: &'static str, rows: usize, cols: usize },
    /// faer's decomposition did not converge.
    #[error("{0}: the decomposition did not converge")]
    NoConvergence(&'static str),
    /// The result holds NaN or infinity.
    #[error("{0}: non-finite result")]
    NonFiniteResult(&'static str),
}

fn to_faer(a: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

fn check(a: &DMatrix<f64>, what: &'static str) -> Result<(), GeneralError> {
    if a.iter().any(|x| !x.is_finite()) {
        return Err(GeneralError::NonFiniteInput(what));
    }
    Ok(())
}

/// Orthonormal basis (columns) of the null space of `a` (`rows x cols`): the right singular
/// vectors of the singular values below `rel_tol` times the largest, plus those beyond the rank
/// when `rows < cols`.
pub fn null_space(a: &DMatrix<f64>, rel_tol: f64) -> Result<DMatrix<f64>, GeneralError> {
    check(a, "null space")?;
    let (r, c) = a.shape();
    if r == 0 {
        return Ok(DMatrix::identity(c, c));
    }
    let svd = to_faer(a).svd().map_err(|_| GeneralError::NoConvergence("null space (SVD)"))?;
    let s = svd.S().column_vector();
    let v = svd.V();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0f64, f64::max);
    if !smax.is_finite() || (0..v.nrows()).any(|i| (0..v.ncols()).any(|j| !v[(i, j)].is_finite())) {
        return Err(GeneralError::NonFiniteResult("null space (SVD)"));
    }
    let rank = (0..s.nrows()).filter(|&i| s[i] > rel_tol * smax).count();
    // faer orders singular values non-increasingly: the null space is V's last columns.
    Ok(DMatrix::from_fn(c, c - rank, |i, j| v[(i, rank + j)]))
}

/// Eigenvalues (`re`, `im`) and right eigenvectors (real and imaginary parts, as columns) of a
/// general real square matrix.
pub struct GeneralEigen {
    pub re: Vec<f64>,
    pub im: Vec<f64>,
    pub vec_re: DMatrix<f64>,
    pub vec_im: DMatrix<f64>,
}

/// Eigen-decomposition of a general real square matrix.
pub fn general_eigen(a: &DMatrix<f64>) -> Result<GeneralEigen, GeneralError> {
    check(a, "eigen-decomposition")?;
    let (n, c) = a.shape();
    if n != c {
        return Err(GeneralError::NotSquare { what: "eigen-decomposition", rows: n, cols: c });
    }
    let e = to_faer(a).eigen().map_err(|_| GeneralError::NoConvergence("eigen-decomposition"))?;
    let s = e.S().column_vector();
    let u = e.U();
    let re: Vec<f64> = (0..n).map(|i| s[i].re).collect();
    let im: Vec<f64> = (0..n).map(|i| s[i].im).collect();
    let vec_re = DMatrix::from_fn(n, n, |i, j| u[(i, j)].re);
    let vec_im = DMatrix::from_fn(n, n, |i, j| u[(i, j)].im);
    if re.iter().chain(&im).chain(vec_re.iter()).chain(vec_im.iter()).any(|x| !x.is_finite()) {
        return Err(GeneralError::NonFiniteResult("eigen-decomposition"));
    }
    Ok(GeneralEigen { re, im, vec_re, vec_im })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_space_is_orthonormal_and_annihilated() {
        let a = DMatrix::from_row_slice(2, 4, &[1.0, 2.0, 0.0, 1.0, 2.0, 4.0, 0.0, 2.0]);
        let n = null_space(&a, 1e-12).unwrap();
        assert_eq!(n.ncols(), 3, "rank 1 in 4 columns");
        assert!((&a * &n).amax() < 1e-14);
        assert!((n.transpose() * &n - DMatrix::identity(3, 3)).amax() < 1e-14);
        assert!(null_space(&DMatrix::from_row_slice(1, 2, &[f64::NAN, 1.0]), 1e-12).is_err());
    }

    #[test]
    fn damped_oscillator_eigenvalues() {
        // x'' + 2 zeta w x' + w^2 x = 0: lambda = -zeta w +- i w sqrt(1 - zeta^2).
        let (w, z) = (2.0 * std::f64::consts::PI * 24.0, 0.02);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let e = general_eigen(&a).unwrap();
        for k in 0..2 {
            assert!((e.re[k] + z * w).abs() < 1e-9 * w);
            assert!((e.im[k].abs() - w * (1.0 - z * z).sqrt()).abs() < 1e-9 * w);
            // A v = lambda v (complex).
            let (vr, vi) = (e.vec_re.column(k), e.vec_im.column(k));
            let (ar, ai) = (&a * vr, &a * vi);
            let (lr, li) = (e.re[k], e.im[k]);
            assert!((ar - (vr * lr - vi * li)).amax() < 1e-9 * w);
            assert!((ai - (vi * lr + vr * li)).amax() < 1e-9 * w);
        }
        assert!(general_eigen(&DMatrix::zeros(2, 3)).is_err());
    }
}
