//! The flexible parts of a leg (vehicle.md section 9): FE models reduced to modal bodies, and
//! their floating-frame inertia in the lander's body frames.
use crate::error::ModelError;
use crate::leg::LegLayout;
use crate::vehicle::{FlexBasis, FlexPart, Vehicle};
use touchdown_core::body::{FlexInertia, RigidInertia};
use touchdown_core::fe::{self, BeamTheory, BodyFrame, DensityScale, FeModel, MassTarget, Material, ModalBody, PointMass, Reduction, Tube, TuneReport};
use touchdown_core::math::{M3, V3};

/// Fixed-interface normal modes of the built-in Craig-Bampton reduction of every part: the
/// largest `modes` (a run with `modes = N` takes its basis from these data).
pub const FIXED_INTERFACE_MODES: usize = 20;

/// A flexible part's FE model, mass-tuned to section 2, in leg 1's frame (azimuth 0, B axes).
#[derive(Clone, Debug)]
pub struct PartModel {
    /// Which part.
    pub part: FlexPart,
    /// The tuned model (beams with scaled density, the footpad and the tuning masses).
    pub model: FeModel,
    /// Interface nodes in the order of `LegLayout::interface`: [B, P], [C, Q], [A+, A-, C].
    pub interface: Vec<usize>,
    /// Body frame: at the part's centre of mass, B axes.
    pub frame: BodyFrame,
    /// What the mass tuning did.
    pub tuning: TuneReport,
}

/// The three parts' FE models (vehicle.md section 9) in leg 1's frame: Timoshenko beams (main
/// strut 20, spring rod 16, each auxiliary tube 20 elements), the footpad (`flex.footpad`) a
/// lumped mass with rotary inertia on the auxiliary frame's node C, each model tuned to section 2
/// by the default density fraction (docs/flexible-bodies.md section 6; for the auxiliary frame
/// the footpad is a fixed mass of the tuning, the rest goes into the tubes and the tuning masses).
pub fn part_models(veh: &Vehicle) -> Result<Vec<PartModel>, ModelError> {
    let lay = LegLayout::modal_frame(veh);
    let tube = |ts: &crate::vehicle::TubeSection| Tube {
        outer_diameter: ts.outer_diameter,
        wall: ts.wall,
        material: Material { youngs: ts.youngs_modulus, shear: ts.shear_modulus, density: ts.density },
    };
    let target = |part: FlexPart| {
        let (pm, frame) = (veh.part_mass(part), lay.frame_of(part));
        MassTarget { mass: pm.mass, com: lay.com_of(part), inertia: frame * M3::from_diagonal(&V3::from(pm.inertia)) * frame.transpose() }
    };
    let th = BeamTheory::Timoshenko;
    let err = |what: &'static str| move |e: fe::FeError| ModelError::part(what, e);
    let (main, _) = fe::tube_strut(lay.b, lay.p, 20, &tube(&veh.flex.main_strut), th).map_err(err("flex.main_strut"))?;
    let (rod, _) = fe::tube_strut(lay.c, lay.q, 16, &tube(&veh.flex.spring_rod), th).map_err(err("flex.spring_rod"))?;
    let (mut aux, an) = fe::aux_frame(lay.a_plus, lay.a_minus, lay.c, 20, &tube(&veh.flex.aux_strut), th).map_err(err("flex.aux_strut"))?;
    let fp = &veh.flex.footpad;
    if fp.mass > 0.0 {
        // leg-plane axes (rho, t, z) are the model's x, y, z at azimuth 0
        let j = fp.inertia;
        aux.masses.push(PointMass { node: an.c, offset: [0.0; 3], mass: fp.mass, inertia: [[j[0], 0.0, 0.0], [0.0, j[1], 0.0], [0.0, 0.0, j[2]]] });
    }
    let pair = an.mirror_pair_nearest(&aux, &lay.com_of(FlexPart::AuxStruts)).map_err(err("flex.aux_strut"))?;
    let specs = [(main, vec![0, 20], vec![]), (rod, vec![0, 16], vec![]), (aux, vec![an.a_plus, an.a_minus, an.c], pair.to_vec())];
    let mut out = Vec::new();
    for (part, (model, interface, attach)) in FlexPart::ALL.into_iter().zip(specs) {
        let tg = target(part);
        let (model, tuning) = fe::tune_mass(&model, &tg, DensityScale::default(), &attach).map_err(|e| ModelError::part(part.name(), e))?;
        out.push(PartModel { part, model, interface, frame: BodyFrame { origin: tg.com, axes: M3::identity() }, tuning });
    }
    Ok(out)
}

/// Each part's full modal data, all modes (leg 1's frame, body frame at the CoM, interface
/// points in the lander's order): the part's modal file when `[flex.<part>]` names one (checked
/// and reordered by [`Vehicle::file_modal_part`]), else the Craig-Bampton reduction of its FE
/// model ([`part_models`]) with [`FIXED_INTERFACE_MODES`] fixed-interface modes, every mode kept
/// (`6 n_p - 6 + 20`: 26, 26, 32). Modal damping by `flex.damping` (informative here: a run's
/// basis sets its own).
pub fn full_modal_parts(veh: &Vehicle) -> Result<Vec<ModalBody>, ModelError> {
    let damping = veh.flex.modal_damping();
    let mut models: Option<Vec<PartModel>> = None;
    let mut out = Vec::new();
    for part in FlexPart::ALL {
        if let Some(body) = veh.file_modal_part(part)? {
            out.push(body);
            continue;
        }
        if models.is_none() {
            models = Some(part_models(veh)?);
        }
        let pm = &models.as_ref().expect("built above")[part.index()];
        let n_all = 6 * pm.interface.len() - 6 + FIXED_INTERFACE_MODES;
        let body =
            fe::build_modal_body(&pm.model, &pm.frame, &pm.interface, Reduction::CraigBampton { fixed_interface_modes: FIXED_INTERFACE_MODES }, n_all, damping)
                .map_err(|e| ModelError::part(part.name(), e))?;
        out.push(body);
    }
    Ok(out)
}

/// The three flexible parts' modal bodies of a run with `modes = N > 0` (leg 1's frame), from
/// [`full_modal_parts`] by `flex.basis`: Craig-Bampton with every interface constraint mode and
/// `N` fixed-interface modes ([`fe::interface_basis`]; `6 n_p - 6 + N` modes: main strut and
/// spring rod `6 + N`, auxiliary frame `12 + N`), or the `N` lowest modes
/// ([`ModalBody::truncated`]). Damping by `flex.damping` on the modes kept, also for modal files
/// (their `c_modal` describe the file's modes, which the Craig-Bampton basis recombines). Errors
/// name the part (and the file) and the counts when the data hold too few modes.
pub fn flexible_parts(veh: &Vehicle, modes: usize) -> Result<Vec<ModalBody>, ModelError> {
    let damping = veh.flex.modal_damping();
    let full = full_modal_parts(veh)?;
    let mut out = Vec::new();
    for (part, body) in FlexPart::ALL.into_iter().zip(full) {
        let file = veh.tube(part).modal_file.as_ref().map(|f| f.display().to_string());
        let fail = |reason: String| match &file {
            Some(f) => ModelError::part(format!("flex.{}.modal_file", part.key()), format!("{f}: {reason}")),
            None => ModelError::part(part.name(), reason),
        };
        let b = match veh.flex.basis {
            FlexBasis::CraigBampton => {
                // fixed-interface modes the data hold beyond the constraint modes' directions
                let have = body.n_modes().saturating_sub(6 * body.interface.len() - 6);
                if file.is_some() && modes > have && body.n_modes() >= 6 * body.interface.len() - 6 {
                    return Err(fail(format!("modes = {modes}, but the file has only {have} fixed-interface modes beyond its {} interface constraint modes (use modes <= {have}, or a file with more modes)", 6 * body.interface.len() - 6)));
                }
                fe::interface_basis(&body, modes, damping).map_err(|e| fail(e.to_string()))?
            }
            FlexBasis::Lowest => {
                let have = body.n_modes();
                if modes > have {
                    return Err(fail(format!("modes = {modes}, but the file has only {have} modes (use modes <= {have}, or a file with more modes)")));
                }
                body.truncated(modes).and_then(|b| b.with_damping(damping)).map_err(|e| fail(e.to_string()))?
            }
        };
        out.push(b);
    }
    Ok(out)
}

/// Floating-frame inertia of a modal body whose data are rotated by `rot` into the lander's body
/// frame (B axes of the leg). `I9_jk` is symmetrised to `I9_kj = I9_jk^T` (rounding only).
pub fn flex_inertia(p: &ModalBody, rot: &M3) -> FlexInertia {
    let inv = &p.inv;
    let n = p.n_modes();
    let col = |m: &nalgebra::DMatrix<f64>, j: usize| rot * V3::new(m[(0, j)], m[(1, j)], m[(2, j)]);
    let rr = |m: &M3| rot * m * rot.transpose();
    let mut i9 = vec![M3::zeros(); n * n];
    for j in 0..n {
        for k in 0..n {
            i9[j * n + k] = rr(&((inv.i9[j][k] + inv.i9[k][j].transpose()) * 0.5));
        }
    }
    let rigid = RigidInertia { mass: inv.i1, first_moment: rot * inv.i2, inertia: rr(&((inv.i7 + inv.i7.transpose()) * 0.5)) };
    FlexInertia::new(
        rigid,
        n,
        (0..n).map(|j| col(&inv.i3, j)).collect(),
        (0..n).map(|j| col(&inv.i4, j)).collect(),
        (0..n * n).map(|jk| col(&inv.i5[jk / n], jk % n)).collect(),
        (0..n * n).map(|jk| 0.5 * (inv.i6[(jk / n, jk % n)] + inv.i6[(jk % n, jk / n)])).collect(),
        (0..n).map(|j| rr(&inv.i8[j])).collect(),
        i9,
        p.k_modal.iter().copied().collect(),
        p.c_modal.iter().copied().collect(),
    )
}
