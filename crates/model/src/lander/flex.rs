//! The flexible parts of a leg (vehicle.md section 9): FE models reduced to modal bodies, and
//! their floating-frame inertia in the lander's body frames.
use touchdown_core::body::{FlexInertia, RigidInertia, MAX_MODES};
use touchdown_core::fe::{self, BeamTheory, BodyFrame, DensityScale, Material, MassTarget, ModalBody, Reduction, Tube};
use touchdown_core::math::{M3, V3};
use crate::error::ModelError;
use crate::leg::LegLayout;
use crate::vehicle::{FlexPart, Vehicle};

/// The three flexible parts of a leg (vehicle.md section 9) in leg 1's frame (azimuth 0, B axes:
/// rho along x, t along y): FE models (Timoshenko; main strut 20, spring rod 16, each auxiliary
/// tube 20 elements), mass-tuned to section 2 (default density fraction), reduced by
/// Craig-Bampton with interface nodes [B, lower end], [C, upper end], [A+, A-, C] to
/// [`MAX_MODES`] modes each, of which the first `modes` are kept ([`ModalBody::truncated`]);
/// body frames at the parts' centres of mass, parallel to B.
///
/// A part whose `[flex.<part>]` names a `modal_file` takes that file's data instead (checked
/// against the vehicle and reordered by [`Vehicle::file_modal_part`], its first `modes` modes;
/// its `c_modal` as given, `flex.damping_ratio` does not apply); error when the file has fewer
/// than `modes` modes.
pub fn flexible_parts(veh: &Vehicle, modes: usize) -> Result<Vec<ModalBody>, ModelError> {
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
    let (aux, an) = fe::aux_frame(lay.a_plus, lay.a_minus, lay.c, 20, &tube(&veh.flex.aux_strut), th).map_err(err("flex.aux_strut"))?;
    let pair = an.mirror_pair_nearest(&aux, &lay.com_of(FlexPart::AuxStruts)).map_err(err("flex.aux_strut"))?;
    // Interface nodes in the order of `LegLayout::interface`: [B, P], [C, Q], [A+, A-, C].
    let specs = [
        ("main strut", main, target(FlexPart::MainStrut), vec![0, 20], vec![]),
        ("spring rod", rod, target(FlexPart::SpringRod), vec![0, 16], vec![]),
        ("auxiliary struts", aux, target(FlexPart::AuxStruts), vec![an.a_plus, an.a_minus, an.c], pair.to_vec()),
    ];
    let mut out = Vec::new();
    for (part, (name, model, tg, iface, attach)) in FlexPart::ALL.into_iter().zip(specs) {
        if let Some(body) = veh.file_modal_part(part)? {
            let have = body.n_modes();
            if modes > have {
                let file = veh.tube(part).modal_file.as_ref().map_or_else(|| "modal data".into(), |f| f.display().to_string());
                return Err(ModelError::part(format!("flex.{}.modal_file", part.key()), format!("{file}: modes = {modes}, but the file has only {have} modes (use modes <= {have}, or a file with more modes)")));
            }
            out.push(body.truncated(modes).map_err(|e| ModelError::part(name, e))?);
            continue;
        }
        let frame = BodyFrame { origin: tg.com, axes: M3::identity() };
        // Always the MAX_MODES-mode reduction, truncated: the products that clean and
        // canonicalise the mode shapes and form the invariants round differently for different
        // column counts (1e-16 relative), so reducing to `modes` directly would not be bitwise
        // the first `modes` modes of a MAX_MODES-mode modal file (tests/modal_file.rs).
        let (body, _, _) = fe::tuned_modal_body(&model, &tg, DensityScale::default(), &attach, &frame, &iface, Reduction::default(), MAX_MODES.max(modes), veh.flex.damping_ratio)
            .map_err(|e| ModelError::part(name, e))?;
        out.push(body.truncated(modes).map_err(|e| ModelError::part(name, e))?);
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
    FlexInertia {
        rigid,
        n,
        i3: (0..n).map(|j| col(&inv.i3, j)).collect(),
        i4: (0..n).map(|j| col(&inv.i4, j)).collect(),
        i5: (0..n * n).map(|jk| col(&inv.i5[jk / n], jk % n)).collect(),
        i6: (0..n * n).map(|jk| 0.5 * (inv.i6[(jk / n, jk % n)] + inv.i6[(jk % n, jk / n)])).collect(),
        i8: (0..n).map(|j| rr(&inv.i8[j])).collect(),
        i9,
        k: p.k_modal.iter().copied().collect(),
        c: p.c_modal.iter().copied().collect(),
    }
}
