//! Finite-element models of the flexible struts and their modal reduction (vehicle.md section 9):
//! 3-D beam elements ([`beam`]), assembly and boundary conditions ([`assembly`]), free-free and
//! Craig-Bampton reduction ([`modal`]), inertia invariants and modal-body data for the floating
//! frame of reference ([`body`]), mass tuning to the rigid-part properties ([`tuning`]) and the
//! modal data file format ([`mod@file`], docs/modal-file.md). See docs/flexible-bodies.md.
//!
//! Independent of the vehicle description: everything takes plain parameters.
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
pub mod assembly;
pub mod basis;
pub mod beam;
pub mod body;
pub mod file;
pub mod modal;
pub mod parts;
pub mod tuning;

pub use assembly::{BeamElement, FeModel, Fixity, PointMass};
pub use basis::{interface_basis, ModalDamping};
pub use beam::{tube_section, BeamTheory, Material, Section};
pub use body::{build_modal_body, BodyFrame, InterfacePoint, Invariants, ModalBody};
pub use modal::{ModalBasis, Reduction};
pub use parts::{aux_frame, tube_strut, tuned_modal_body, AuxNodes, Tube};
pub use tuning::{tune_mass, DensityScale, MassTarget, TuneReport};

use nalgebra::{Matrix3, Vector3};

use crate::linalg::eigen::EigenError;

/// Errors of the FE / modal code, each naming the problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FeError {
    /// An input is out of range or inconsistent.
    #[error("FE model: {0}")]
    InvalidInput(String),
    /// The eigen solver failed.
    #[error("FE model: {0}")]
    Eigen(#[from] EigenError),
    /// The rigid-body modes could not be identified (the model is a mechanism or disconnected).
    #[error("FE model: rigid-body modes not identified: {0}")]
    RigidModes(String),
    /// The mass tuning target cannot be reached.
    #[error("mass tuning: {0}")]
    Tuning(String),
    /// A modal data file could not be read or written.
    #[error("modal file: {0}")]
    File(String),
}

/// Cross-product matrix: `skew(a) b = a x b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// True when the symmetric inertia tensor `j` is physical: positive semi-definite and satisfying
/// the triangle inequalities, i.e. the second-moment tensor `tr(j)/2 E - j` is positive
/// semi-definite (within `rel_tol` of the trace).
pub fn is_physical_inertia(j: &Matrix3<f64>, rel_tol: f64) -> bool {
    if j.iter().any(|x| !x.is_finite()) {
        return false; // (and never hand NaN to an iterative eigen solver)
    }
    let js = 0.5 * (j + j.transpose());
    let c = Matrix3::identity() * (0.5 * js.trace()) - js;
    let ev = c.symmetric_eigenvalues();
    let tol = rel_tol * js.trace().abs().max(1e-300);
    ev.iter().all(|&e| e >= -tol) && js.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests;
