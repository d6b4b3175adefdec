//! Convenience builders for the lander's strut models (vehicle.md section 9), from plain
//! parameters: a straight tube strut and the auxiliary frame (two tubes sharing the footpad
//! node), plus tuning and reduction in one call.
use nalgebra::Vector3;

use super::assembly::FeModel;
use super::basis::ModalDamping;
use super::beam::{tube_section, BeamTheory, Material};
use super::body::{build_modal_body, BodyFrame, ModalBody};
use super::modal::Reduction;
use super::tuning::{tune_mass, DensityScale, MassTarget, TuneReport};
use super::FeError;

/// A circular steel-like tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tube {
    /// Outer diameter, m.
    pub outer_diameter: f64,
    /// Wall thickness, m.
    pub wall: f64,
    /// Material.
    pub material: Material,
}

/// A straight strut of `n_elem` elements from `start` to `end` (model coordinates, m). Returns
/// the model and its end nodes `[start, end]` (the interface nodes of section 9).
pub fn tube_strut(start: Vector3<f64>, end: Vector3<f64>, n_elem: usize, tube: &Tube, theory: BeamTheory) -> Result<(FeModel, [usize; 2]), FeError> {
    let s = tube_section(tube.outer_diameter, tube.wall, tube.material.poisson())?;
    let m = FeModel::line(start, end, n_elem, s, tube.material, theory)?;
    Ok((m, [0, n_elem]))
}

/// Node ids of the auxiliary frame.
#[derive(Clone, Debug, PartialEq)]
pub struct AuxNodes {
    /// Node at A+.
    pub a_plus: usize,
    /// Node at A-.
    pub a_minus: usize,
    /// Shared node at C (footpad).
    pub c: usize,
    /// Nodes along the A+ tube, from A+ to C.
    pub tube_plus: Vec<usize>,
    /// Nodes along the A- tube, from A- to C.
    pub tube_minus: Vec<usize>,
}

impl AuxNodes {
    /// The mirror-image node pair (same index along both tubes) whose midpoint is nearest to
    /// `p` (e.g. the part's centre of mass): the attachment nodes for the tuning mass.
    pub fn mirror_pair_nearest(&self, model: &FeModel, p: &Vector3<f64>) -> Result<[usize; 2], FeError> {
        let mut best = None;
        for (&i, &j) in self.tube_plus.iter().zip(&self.tube_minus) {
            let d = ((model.node(i)? + model.node(j)?) * 0.5 - p).norm();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, [i, j]));
            }
        }
        best.map(|b| b.1).ok_or_else(|| FeError::InvalidInput("auxiliary frame has no nodes".into()))
    }
}

/// The auxiliary frame: tubes A+ -> C and A- -> C with `n_elem` elements each, sharing node C.
pub fn aux_frame(
    a_plus: Vector3<f64>,
    a_minus: Vector3<f64>,
    c: Vector3<f64>,
    n_elem: usize,
    tube: &Tube,
    theory: BeamTheory,
) -> Result<(FeModel, AuxNodes), FeError> {
    let s = tube_section(tube.outer_diameter, tube.wall, tube.material.poisson())?;
    let mut m = FeModel { nodes: vec![], elements: vec![], masses: vec![], theory };
    let l1 = m.add_line(a_plus, c, n_elem, s, tube.material, None, None)?;
    let l2 = m.add_line(a_minus, c, n_elem, s, tube.material, None, Some(l1[n_elem]))?;
    let nodes = AuxNodes { a_plus: l1[0], a_minus: l2[0], c: l1[n_elem], tube_plus: l1, tube_minus: l2 };
    Ok((m, nodes))
}

/// Tunes `model` to `target` (see [`tune_mass`]) and builds its modal body in `frame` with
/// `n_modes` modes, modal damping `damping`.
#[allow(clippy::too_many_arguments)]
pub fn tuned_modal_body(
    model: &FeModel,
    target: &MassTarget,
    scale: DensityScale,
    attach: &[usize],
    frame: &BodyFrame,
    interface_nodes: &[usize],
    reduction: Reduction,
    n_modes: usize,
    damping: ModalDamping,
) -> Result<(ModalBody, FeModel, TuneReport), FeError> {
    let (tuned, rep) = tune_mass(model, target, scale, attach)?;
    let body = build_modal_body(&tuned, frame, interface_nodes, reduction, n_modes, damping)?;
    Ok((body, tuned, rep))
}
