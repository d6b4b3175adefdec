//! Building the lander from a vehicle: bodies, the joints of each leg, redundancy detection.
use super::*;
use touchdown_core::body::{BodyKin, FlexInertia, ModalCoords, ModalVec, RigidInertia, MAX_MODES};
use touchdown_core::joint::{Joint, Row, RowModes, RIGID_SLOT};
use touchdown_core::linalg::{independent_rows, MinNormProjector};
use touchdown_core::math::{rot_z, M3, V3};
use touchdown_core::spline::Akima;
use crate::vehicle::Vehicle;

/// Body-frame/part-frame helper: rotation whose columns are (x_p, y_p, z_p) with z along `axis`
/// and y along `t`.
pub(super) fn part_frame(axis: V3, t: V3) -> M3 {
    let z = axis.normalize();
    let y = t.normalize();
    let x = y.cross(&z);
    M3::from_columns(&[x, y, z])
}

/// Leg-plane point (rho, t, z) of leg with azimuth `psi` in the body frame B.
pub(super) fn leg_point(p: [f64; 3], psi: f64) -> V3 {
    let rho = V3::new(psi.cos(), psi.sin(), 0.0);
    let t = V3::new(-psi.sin(), psi.cos(), 0.0);
    rho * p[0] + t * p[1] + V3::z() * p[2]
}

impl Lander {
    /// Build the rigid model from a vehicle. Returns the model and the reference configuration
    /// `q_ref` (B frame, cabin CoM at its B-frame position, all orientations zero, stroke 0).
    pub fn new(veh: &Vehicle, topology: Topology) -> Result<(Lander, Vec<f64>), String> {
        Self::with_modes(veh, topology, 0)
    }

    /// Build with `modes` deformation modes per flexible body (main strut, spring rod, auxiliary
    /// struts + footpad of every leg; vehicle.md section 9); `modes = 0` is exactly [`Lander::new`].
    /// Flexible bodies need the paper's (redundant) joint set: their joints sit on FE nodes.
    pub fn with_modes(veh: &Vehicle, topology: Topology, modes: usize) -> Result<(Lander, Vec<f64>), String> {
        if modes > MAX_MODES {
            return Err(format!("modes = {modes}: at most {MAX_MODES} modes per flexible body"));
        }
        if modes > 0 && topology != Topology::Redundant {
            return Err("flexible bodies (modes > 0) need the paper's joint topology (Redundant): their joints sit on the FE interface nodes A+, A-, B, C".into());
        }
        let parts = if modes > 0 { flexible_parts(veh, modes)? } else { Vec::new() };
        let g = &veh.geometry;
        let cab_com = V3::from(veh.cabin.com);
        let mut inertia = vec![RigidInertia::from_com(veh.cabin.mass, V3::zeros(), M3::from_diagonal(&V3::from(veh.cabin.inertia)))];
        let mut flex: Vec<Option<FlexInertia>> = vec![None];
        let mut off = vec![0usize; BODIES + 1];
        for b in 0..BODIES {
            let nb = if b == 0 { 6 } else { 6 + modes };
            off[b + 1] = off[b] + nb;
        }
        let mut q_ref = vec![0.0; off[BODIES]];
        q_ref[..3].copy_from_slice(cab_com.as_slice());
        let mut joints = Vec::new();
        let mut full_rows = Vec::new();
        let mut legs = Vec::new();
        let mut mvec: Vec<ModalVec> = Vec::new();
        let part = |pm: &crate::vehicle::PartMass, frame: M3| {
            let j = frame * M3::from_diagonal(&V3::from(pm.inertia)) * frame.transpose();
            RigidInertia::from_com(pm.mass, V3::zeros(), j)
        };
        for k in 0..LEGS {
            let psi = g.azimuths_deg[k].to_radians();
            let t = V3::new(-psi.sin(), psi.cos(), 0.0);
            let a = leg_point(g.a, psi);
            let b = leg_point(g.b, psi);
            let c = leg_point(g.c, psi);
            let ap = a + t * g.aux_half_spacing;
            let am = a - t * g.aux_half_spacing;
            let ubc = (c - b).normalize();
            let (im, ir, ia) = (1 + 3 * k, 2 + 3 * k, 3 + 3 * k);
            let com_m = b + ubc * veh.legs.main_strut.com_distance;
            let com_r = c - ubc * veh.legs.spring_rod.com_distance;
            let uac = (c - a).normalize();
            let com_a = a + uac * veh.legs.aux.com_distance;
            let rot = rot_z(psi);
            if modes > 0 {
                for p in &parts {
                    let fi = flex_inertia(p, &rot);
                    inertia.push(fi.rigid);
                    flex.push(Some(fi));
                }
            } else {
                inertia.push(part(&veh.legs.main_strut, part_frame(ubc, t)));
                inertia.push(part(&veh.legs.spring_rod, part_frame(-ubc, t)));
                inertia.push(part(&veh.legs.aux, part_frame(uac, t)));
                flex.extend([None, None, None]);
            }
            for (i, com) in [(im, com_m), (ir, com_r), (ia, com_a)] {
                q_ref[off[i]..off[i] + 3].copy_from_slice(com.as_slice());
            }
            let p_node = b + ubc * g.main_strut_length;
            let q_node = c - ubc * g.spring_rod_length;
            let first_joint = joints.len();
            let jl = |name: &str| format!("leg[{}].{}", k + 1, name);
            let (joint_aux, joint_b, joint_c);
            match topology {
                Topology::Redundant => {
                    joints.push(Joint::revolute(&jl("A+"), 0, ia, ap, t, cab_com, com_a));
                    joints.push(Joint::revolute(&jl("A-"), 0, ia, am, t, cab_com, com_a));
                    joints.push(Joint::revolute(&jl("B"), 0, im, b, t, cab_com, com_m));
                    // Flexible: the line through the main strut's lower node (where the cylinder
                    // guides the rod); rigid: the same line, through B (kept for N = 0 identity).
                    let line_pt = if modes > 0 { p_node } else { b };
                    joints.push(Joint::cylindrical(&jl("cyl"), im, ir, line_pt, q_node, ubc, com_m, com_r));
                    joints.push(Joint::revolute(&jl("C"), ir, ia, c, t, com_r, com_a));
                    joint_aux = vec![first_joint, first_joint + 1];
                    joint_b = first_joint + 2;
                    joint_c = first_joint + 4;
                }
                Topology::Reduced => {
                    joints.push(Joint::revolute(&jl("A"), 0, ia, a, t, cab_com, com_a));
                    joints.push(Joint::revolute(&jl("B"), 0, im, b, t, cab_com, com_m));
                    joints.push(Joint::planar_cylindrical(&jl("cyl"), im, ir, b, q_node, ubc, t, com_m, com_r));
                    joints.push(Joint::revolute(&jl("C"), ir, ia, c, t, com_r, com_a));
                    joint_aux = vec![first_joint];
                    joint_b = first_joint + 1;
                    joint_c = first_joint + 3;
                }
            }
            // Modal vectors: a point on interface `ip` of part `pi` (0 main, 1 rod, 2 aux), or a
            // direction `v0` rotating with that node.
            let push_pt = |pi: usize, ip: usize, mvec: &mut Vec<ModalVec>| -> u16 {
                if modes == 0 {
                    return RIGID_SLOT;
                }
                let f = &parts[pi].interface[ip];
                let mut mv = ModalVec { n: modes, cols: [V3::zeros(); MAX_MODES] };
                for j in 0..modes {
                    mv.cols[j] = rot * V3::new(f.phi[(0, j)], f.phi[(1, j)], f.phi[(2, j)]);
                }
                mvec.push(mv);
                (mvec.len() - 1) as u16
            };
            let mut slots = Vec::new();
            let r0 = full_rows.len();
            for (ji, jt) in joints.iter().enumerate().skip(first_joint) {
                for row in &jt.rows {
                    let role = ji - first_joint;
                    // (part, interface) of body i and body j of this joint, if flexible.
                    let (si, sj): (Option<(usize, usize)>, Option<(usize, usize)>) = match role {
                        0 => (None, Some((2, 0))),
                        1 => (None, Some((2, 1))),
                        2 => (None, Some((0, 0))),
                        3 => (Some((0, 1)), Some((1, 1))),
                        _ => (Some((1, 0)), Some((2, 2))),
                    };
                    slots.push((full_rows.len(), *row, si, sj));
                    full_rows.push(FullRow { joint: ji, bi: jt.bi, bj: jt.bj, row: *row, leg: k, modes: RowModes::RIGID });
                }
            }
            let (mut p_slot, mut u_slot, mut q_slot, mut c_slot) = (RIGID_SLOT, RIGID_SLOT, RIGID_SLOT, RIGID_SLOT);
            if modes > 0 {
                let push_dir = |pi: usize, ip: usize, v0: V3, mvec: &mut Vec<ModalVec>| -> u16 {
                    let f = &parts[pi].interface[ip];
                    let mut mv = ModalVec { n: modes, cols: [V3::zeros(); MAX_MODES] };
                    for j in 0..modes {
                        mv.cols[j] = (rot * V3::new(f.psi[(0, j)], f.psi[(1, j)], f.psi[(2, j)])).cross(&v0);
                    }
                    mvec.push(mv);
                    (mvec.len() - 1) as u16
                };
                for (fi, row, si, sj) in slots {
                    let m = match row {
                        Row::Point { .. } => RowModes {
                            i: [si.map_or(RIGID_SLOT, |(p, i)| push_pt(p, i, &mut mvec)), RIGID_SLOT],
                            j: sj.map_or(RIGID_SLOT, |(p, i)| push_pt(p, i, &mut mvec)),
                        },
                        Row::Perp { a: va, b: vb } => RowModes {
                            i: [si.map_or(RIGID_SLOT, |(p, i)| push_dir(p, i, va, &mut mvec)), RIGID_SLOT],
                            j: sj.map_or(RIGID_SLOT, |(p, i)| push_dir(p, i, vb, &mut mvec)),
                        },
                        Row::Offset { f, .. } => {
                            let (p, i) = si.expect("offset rows are on the main strut");
                            let fs = push_dir(p, i, f, &mut mvec);
                            let ps = push_pt(p, i, &mut mvec);
                            RowModes { i: [fs, ps], j: sj.map_or(RIGID_SLOT, |(p, i)| push_pt(p, i, &mut mvec)) }
                        }
                    };
                    full_rows[fi].modes = m;
                }
                p_slot = push_pt(0, 1, &mut mvec);
                u_slot = push_dir(0, 1, ubc, &mut mvec);
                q_slot = push_pt(1, 1, &mut mvec);
                c_slot = push_pt(2, 2, &mut mvec);
            }
            let nb = 6 + modes;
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
                cols: [0, 6, 6 + nb, 6 + 2 * nb],
                ncols: 6 + 3 * nb,
            });
        }
        let stiffness = Akima::new(&veh.spring.stiffness.x, &veh.spring.stiffness.y).map_err(|e| format!("spring.stiffness: {e}"))?;
        let damping = Akima::new(&veh.spring.damping.x, &veh.spring.damping.y).map_err(|e| format!("spring.damping: {e}"))?;
        let nbmax = 6 + modes;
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
            profile: veh.thrust.profile,
            wind: veh.wind.load,
            thrust_point: -cab_com,
            wind_point: V3::new(0.0, 0.0, veh.wind.load.height) - cab_com,
            topology,
            deck: Deck::default(),
            thrust: ThrustState { mode: 0, t0: veh.thrust.t0, command: 0.0, cutoff: None },
            wind_enable: false,
            wind_force: V3::zeros(),
            ledger: Ledger::default(),
            modes,
            off,
            flex,
            mvec,
            modal_parts: parts,
            kin: vec![BodyKin::new(&[0.0; 6], &[0.0; 6]); BODIES],
            kin_at: (Vec::new(), Vec::new()),
            mc: vec![ModalCoords::none(); BODIES],
            mbuf: vec![0.0; nbmax * nbmax],
            projectors: Vec::new(),
            jleg: Vec::new(),
            lam_leg: Vec::new(),
            ledger_memo: LedgerMemo::default(),
            trial_memo: LedgerMemo::default(),
        };
        // The floor of the step error test's energy scale; `initial_state` raises it to KE0.
        lander.ledger.energy_scale = 0.5 * lander.total_mass();
        lander.detect_redundancy(&q_ref)?;
        Ok((lander, q_ref))
    }

    pub(super) fn detect_redundancy(&mut self, q_ref: &[f64]) -> Result<(), String> {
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
                return Err(format!("leg {}: the joints leave {} independent constraint equations, expected 17 (1 degree of freedom per leg)", k + 1, ind.len()));
            }
            if self.modes > 0 && (ind.len() < 17 || ind.len() >= w - 6) {
                return Err(format!("leg {}: the joints leave {} independent constraint equations for {} leg coordinates", k + 1, ind.len(), w - 6));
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
                    return Err(format!("leg {}: {} independent rigid constraint equations, expected 17", k + 1, ind_r.len()));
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
