//! Building the lander from a vehicle: bodies, the joints of each leg, redundancy detection.
use super::flex::FIXED_INTERFACE_MODES;
use super::*;
use crate::leg::{joint_specs, JointKind, JointRole, LegLayout};
use crate::vehicle::{FlexPart, Vehicle};
use touchdown_core::body::{BodyKin, FlexInertia, FlexTerms, ModalCoords, ModalVec, RigidInertia, MAX_MODES};
use touchdown_core::joint::{Joint, Row, RowModes, RIGID_SLOT};
use touchdown_core::linalg::{independent_rows, MinNormProjector};
use touchdown_core::math::{rot_z, M3, V3};
use touchdown_core::spline::Akima;

impl Lander {
    /// Build the rigid model from a vehicle. Returns the model and the reference configuration
    /// `q_ref` (B frame, cabin CoM at its B-frame position, all orientations zero, stroke 0).
    pub fn new(veh: &Vehicle, topology: Topology) -> Result<(Lander, Vec<f64>), ModelError> {
        Self::with_modes(veh, topology, 0)
    }

    /// Build with `modes = N` per flexible body (main strut, spring rod, auxiliary struts +
    /// footpad of every leg; vehicle.md section 9): with `flex.basis = "craig_bampton"` its
    /// interface constraint modes plus `N` fixed-interface modes (`6 + N`, `6 + N`, `12 + N`
    /// modal coordinates), with `"lowest"` its `N` lowest modes ([`flexible_parts`]); `modes = 0`
    /// is exactly [`Lander::new`]. Flexible bodies need the paper's (redundant) joint set: their
    /// joints sit on FE nodes.
    pub fn with_modes(veh: &Vehicle, topology: Topology, modes: usize) -> Result<(Lander, Vec<f64>), ModelError> {
        if modes > FIXED_INTERFACE_MODES {
            return Err(ModelError::TooManyModes { modes, max: FIXED_INTERFACE_MODES });
        }
        if modes > 0 && topology != Topology::Redundant {
            return Err(ModelError::FlexNeedsRedundant);
        }
        let parts = if modes > 0 { flexible_parts(veh, modes)? } else { Vec::new() };
        // Modal coordinates per part (main strut, spring rod, auxiliary frame).
        let nm: [usize; 3] = std::array::from_fn(|i| parts.get(i).map_or(0, |p| p.n_modes()));
        if let Some(i) = (0..3).find(|&i| nm[i] > MAX_MODES) {
            return Err(ModelError::part(FlexPart::ALL[i].name(), format!("{} modal coordinates, at most {MAX_MODES} per body", nm[i])));
        }
        let cab_com = V3::from(veh.cabin.com);
        let mut inertia = vec![RigidInertia::from_com(veh.cabin.mass, V3::zeros(), M3::from_diagonal(&V3::from(veh.cabin.inertia)))];
        let mut flex: Vec<Option<FlexInertia>> = vec![None];
        let mut off = vec![0usize; BODIES + 1];
        for b in 0..BODIES {
            let nb = if b == 0 { 6 } else { 6 + nm[(b - 1) % 3] };
            off[b + 1] = off[b] + nb;
        }
        let mut q_ref = vec![0.0; off[BODIES]];
        q_ref[..3].copy_from_slice(cab_com.as_slice());
        let mut joints = Vec::new();
        let mut full_rows = Vec::new();
        let mut legs = Vec::new();
        // modal vectors with their body (one per distinct vector of a leg: rows share them)
        let mut mvec: Vec<(ModalVec, usize)> = Vec::new();
        let part = |pm: &crate::vehicle::PartMass, frame: M3| {
            let j = frame * M3::from_diagonal(&V3::from(pm.inertia)) * frame.transpose();
            RigidInertia::from_com(pm.mass, V3::zeros(), j)
        };
        for k in 0..LEGS {
            let lay = LegLayout::new(veh, k);
            let [com_m, com_r, com_a] = lay.com;
            let (im, ir, ia) = (1 + 3 * k, 2 + 3 * k, 3 + 3 * k);
            let rot = rot_z(lay.psi);
            if modes > 0 {
                for p in &parts {
                    let fi = flex_inertia(p, &rot);
                    inertia.push(fi.rigid);
                    flex.push(Some(fi));
                }
            } else {
                for fp in FlexPart::ALL {
                    inertia.push(part(veh.part_mass(fp), lay.frame_of(fp)));
                }
                flex.extend([None, None, None]);
            }
            for (i, com) in [(im, com_m), (ir, com_r), (ia, com_a)] {
                q_ref[off[i]..off[i] + 3].copy_from_slice(com.as_slice());
            }
            let (p_node, q_node, ubc, c) = (lay.p, lay.q, lay.u_bc, lay.c);
            let body_com = |b: usize| if b == 0 { cab_com } else { lay.com[(b - 1) % 3] };
            let first_joint = joints.len();
            let specs = joint_specs(&lay, topology, modes > 0);
            let mut joint_aux = Vec::new();
            let (mut joint_b, mut joint_c) = (usize::MAX, usize::MAX);
            for (n, spec) in specs.iter().enumerate() {
                let (bi, bj) = (spec.i.body(k), spec.j.body(k));
                let name = format!("leg[{}].{}", k + 1, spec.name);
                let (ci, cj) = (body_com(bi), body_com(bj));
                joints.push(match spec.kind {
                    JointKind::Revolute { at, axis } => Joint::revolute(&name, bi, bj, at, axis, ci, cj),
                    JointKind::Cylindrical { line, q, axis } => Joint::cylindrical(&name, bi, bj, line, q, axis, ci, cj),
                    JointKind::PlanarCylindrical { line, q, axis, normal } => Joint::planar_cylindrical(&name, bi, bj, line, q, axis, normal, ci, cj),
                });
                match spec.role {
                    JointRole::Aux => joint_aux.push(first_joint + n),
                    JointRole::Main => joint_b = first_joint + n,
                    JointRole::Foot => joint_c = first_joint + n,
                    JointRole::Cylinder => {}
                }
            }
            // Modal vectors: a point on interface `ip` of part `pi`, or a direction `v0` rotating
            // with that node.
            let first_slot = mvec.len();
            let push_pt = |(pi, ip): (FlexPart, usize), mvec: &mut Vec<(ModalVec, usize)>| -> u16 {
                if modes == 0 {
                    return RIGID_SLOT;
                }
                let f = &parts[pi.index()].interface[ip];
                let n = nm[pi.index()];
                let mut mv = ModalVec { n, cols: [V3::zeros(); MAX_MODES] };
                for j in 0..n {
                    mv.cols[j] = rot * V3::new(f.phi[(0, j)], f.phi[(1, j)], f.phi[(2, j)]);
                }
                intern(mvec, first_slot, mv, [im, ir, ia][pi.index()])
            };
            let mut slots = Vec::new();
            let r0 = full_rows.len();
            for (ji, jt) in joints.iter().enumerate().skip(first_joint) {
                let spec = &specs[ji - first_joint];
                for row in &jt.rows {
                    slots.push((full_rows.len(), *row, spec.i.node(), spec.j.node()));
                    full_rows.push(FullRow { joint: ji, bi: jt.bi, bj: jt.bj, row: *row, leg: k, modes: RowModes::RIGID });
                }
            }
            let (mut p_slot, mut u_slot, mut q_slot, mut c_slot) = (RIGID_SLOT, RIGID_SLOT, RIGID_SLOT, RIGID_SLOT);
            if modes > 0 {
                let push_dir = |(pi, ip): (FlexPart, usize), v0: V3, mvec: &mut Vec<(ModalVec, usize)>| -> u16 {
                    let f = &parts[pi.index()].interface[ip];
                    let n = nm[pi.index()];
                    let mut mv = ModalVec { n, cols: [V3::zeros(); MAX_MODES] };
                    for j in 0..n {
                        mv.cols[j] = (rot * V3::new(f.psi[(0, j)], f.psi[(1, j)], f.psi[(2, j)])).cross(&v0);
                    }
                    intern(mvec, first_slot, mv, [im, ir, ia][pi.index()])
                };
                for (fi, row, si, sj) in slots {
                    let m = match row {
                        Row::Point { .. } => {
                            RowModes { i: [si.map_or(RIGID_SLOT, |n| push_pt(n, &mut mvec)), RIGID_SLOT], j: sj.map_or(RIGID_SLOT, |n| push_pt(n, &mut mvec)) }
                        }
                        Row::Perp { a: va, b: vb } => RowModes {
                            i: [si.map_or(RIGID_SLOT, |n| push_dir(n, va, &mut mvec)), RIGID_SLOT],
                            j: sj.map_or(RIGID_SLOT, |n| push_dir(n, vb, &mut mvec)),
                        },
                        Row::Offset { f, .. } => {
                            let n = si.expect("offset rows are on the main strut");
                            let fs = push_dir(n, f, &mut mvec);
                            let ps = push_pt(n, &mut mvec);
                            RowModes { i: [fs, ps], j: sj.map_or(RIGID_SLOT, |n| push_pt(n, &mut mvec)) }
                        }
                    };
                    full_rows[fi].modes = m;
                }
                p_slot = push_pt((FlexPart::MainStrut, 1), &mut mvec);
                u_slot = push_dir((FlexPart::MainStrut, 1), ubc, &mut mvec);
                q_slot = push_pt((FlexPart::SpringRod, 1), &mut mvec);
                c_slot = push_pt((FlexPart::AuxStruts, 2), &mut mvec);
            }
            let nb = nm.map(|n| 6 + n);
            legs.push(LegDef {
                bodies: [im, ir, ia],
                p_main: p_node - com_m,
                q_rod: q_node - com_r,
                u_main: ubc,
                g_ref: (q_node - p_node).dot(&ubc),
                c_aux: c - com_a,
                joint_b,
                joint_aux,
                joint_c,
                row_range: r0..full_rows.len(),
                n_dependent: 0,
                p_slot,
                u_slot,
                q_slot,
                c_slot,
                cols: [0, 6, 6 + nb[0], 6 + nb[0] + nb[1]],
                ncols: 6 + nb[0] + nb[1] + nb[2],
            });
        }
        let stiffness = Akima::new(&veh.spring.stiffness.x, &veh.spring.stiffness.y).map_err(|e| ModelError::part("spring.stiffness", e))?;
        let damping = Akima::new(&veh.spring.damping.x, &veh.spring.damping.y).map_err(|e| ModelError::part("spring.damping", e))?;
        let nbmax = 6 + nm.iter().copied().max().unwrap_or(0);
        let mut lander = Lander {
            gravity: veh.gravity,
            inertia,
            joints,
            full_rows,
            active: Vec::new(),
            rigid_active: Vec::new(),
            legs,
            stiffness,
            damping,
            s_max: veh.spring.s_max,
            ext_stop: (veh.spring.extension_stop.stiffness, veh.spring.extension_stop.damping),
            bot_stop: (veh.spring.bottoming_stop.stiffness, veh.spring.bottoming_stop.damping),
            contact: veh.contact,
            friction: veh.friction,
            cabin_cyl: CabinCylinder {
                caps: [-cab_com, V3::new(0.0, 0.0, veh.cabin_contact.length) - cab_com],
                axis: V3::z(),
                contact: veh.cabin_contact.contact_params(),
                friction: veh.cabin_contact.friction_params(),
            },
            profile: veh.thrust.profile,
            wind: veh.wind.load,
            thrust_point: -cab_com,
            wind_point: V3::new(0.0, 0.0, veh.wind.load.height) - cab_com,
            topology,
            wind_enable: false,
            st: LanderState {
                deck: Deck::default(),
                thrust: ThrustState::held(0, veh.thrust.t0, 0.0, 0.0),
                wind_force: V3::zeros(),
                ledger: Ledger::default(),
                frames: BodyFrames::default(),
            },
            modes,
            off,
            flex,
            moff: vec![(V3::zeros(), V3::zeros()); mvec.len()],
            mvec_body: mvec.iter().map(|m| m.1).collect(),
            mvec: mvec.into_iter().map(|m| m.0).collect(),
            modal_parts: parts,
            kin: vec![BodyKin::new(&[0.0; 6], &[0.0; 6]); BODIES],
            kin_at: (Vec::new(), Vec::new()),
            mc: vec![ModalCoords::none(); BODIES],
            fterms: vec![FlexTerms::zero(); if modes > 0 { BODIES } else { 0 }],
            terms_ok: false,
            mbuf: vec![0.0; nbmax * nbmax],
            projectors: Vec::new(),
            jleg: Vec::new(),
            lam_leg: Vec::new(),
            ledger_memo: LedgerMemo::default(),
            energy_step_test: true,
            trial_memo: LedgerMemo::default(),
        };
        // The floor of the step error test's energy scale; `initial_state` raises it to KE0.
        lander.st.ledger.energy_scale = 0.5 * lander.total_mass();
        lander.st.ledger.tipped_time = -1.0;
        lander.detect_redundancy(&q_ref)?;
        Ok((lander, q_ref))
    }

    pub(super) fn detect_redundancy(&mut self, q_ref: &[f64]) -> Result<(), ModelError> {
        let v0 = vec![0.0; q_ref.len()];
        self.update_kin(q_ref, &v0);
        self.active.clear();
        self.rigid_active.clear();
        self.projectors.clear();
        for k in 0..LEGS {
            self.fill_leg_jacobian(k);
            let nr = self.legs[k].row_range.len();
            let w = self.legs[k].ncols;
            // Relative pivot tolerance: the Jacobian's entries are O(1) (unit directions, lever
            // arms of metres, mode slices of 0.01-1 m per unit modal coordinate).
            let (ind, dep) = independent_rows(&self.jleg, nr, w, 1e-9);
            if self.modes == 0 && ind.len() != 17 {
                return Err(ModelError::leg(
                    k,
                    format!("the joints leave {} independent constraint equations, expected 17 (1 degree of freedom per leg)", ind.len()),
                ));
            }
            if self.modes > 0 && (ind.len() < 17 || ind.len() >= w - 6) {
                return Err(ModelError::leg(k, format!("the joints leave {} independent constraint equations for {} leg coordinates", ind.len(), w - 6)));
            }
            let r0 = self.legs[k].row_range.start;
            if self.modes > 0 {
                // Rows independent in the rigid coordinates alone (modal coordinates frozen): the
                // 17 equations of the initial-state kinematics.
                let cols = self.legs[k].cols;
                let mut jr = vec![0.0; nr * 24];
                for r in 0..nr {
                    for (bi, &c0) in cols.iter().enumerate() {
                        for c in 0..6 {
                            jr[r * 24 + 6 * bi + c] = self.jleg[r * w + c0 + c];
                        }
                    }
                }
                let (ind_r, _) = independent_rows(&jr, nr, 24, 1e-9);
                if ind_r.len() != 17 {
                    return Err(ModelError::leg(k, format!("{} independent rigid constraint equations, expected 17", ind_r.len())));
                }
                self.rigid_active.extend(ind_r.iter().map(|&i| r0 + i));
            } else {
                self.rigid_active.extend(ind.iter().map(|&i| r0 + i));
            }
            self.active.extend(ind.iter().map(|&i| r0 + i));
            self.legs[k].n_dependent = dep.len();
            self.projectors.push(MinNormProjector::new(nr, w, ind, dep));
        }
        self.lam_leg = vec![0.0; self.full_rows.len()];
        let n = q_ref.len();
        self.ledger_memo = LedgerMemo { q: vec![0.0; n], v: vec![0.0; n], ..LedgerMemo::default() };
        self.trial_memo = self.ledger_memo.clone();
        Ok(())
    }
}

/// The slot of modal vector `mv` of body `body` in `mvec`: an equal one of the same leg (from
/// `first`) is shared (rows on the same node and vector then share its per-state deformation).
fn intern(mvec: &mut Vec<(ModalVec, usize)>, first: usize, mv: ModalVec, body: usize) -> u16 {
    let slot = match (first..mvec.len()).find(|&i| mvec[i].1 == body && mvec[i].0 == mv) {
        Some(i) => i,
        None => {
            mvec.push((mv, body));
            mvec.len() - 1
        }
    };
    u16::try_from(slot).expect("fewer than 65535 modal vectors")
}
