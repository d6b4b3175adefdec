//! The initial state: each leg in its hanging equilibrium, the vehicle placed above the deck and
//! moving as one rigid body.
use super::*;
use touchdown_core::linalg::DenseLu;
use touchdown_core::math::{cardan_a, M3, V3};

impl Lander {
    /// Place the vehicle for the start of a run: each leg hanging in its own equilibrium, the
    /// vehicle rotated by `r_gb`, its lowest footpad sphere `clearance` above the deck, moving
    /// as a rigid body with CoM velocity `vel` and angular velocity `omega` (about the cabin CoM).
    /// Starts the ledger: its energy scale and the initial total energy (the thrust, wind and deck
    /// must be set before).
    pub fn initial_state(&mut self, q_ref: &[f64], r_gb: &M3, clearance: f64, vel: V3, omega: V3, t0: f64) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
        let n = q_ref.len();
        let mut q = q_ref.to_vec();
        // The legs' equilibrium is solved in B, in the plain Cardan angles.
        if self.st.frames != BodyFrames::default() {
            self.st.frames = BodyFrames::default();
            self.clear_caches();
        }
        let g_body = r_gb.transpose() * V3::new(0.0, 0.0, -self.gravity);
        for k in 0..LEGS {
            self.leg_equilibrium(k, &mut q, g_body)?;
        }
        // Rigid placement.
        let cab_b = V3::new(q_ref[0], q_ref[1], q_ref[2]);
        let mut qg = vec![0.0; n];
        for b in 0..BODIES {
            let rb = V3::new(q[self.off[b]], q[self.off[b] + 1], q[self.off[b] + 2]);
            let rg = r_gb * (rb - cab_b);
            let ab = cardan_a(&V3::new(q[self.off[b] + 3], q[self.off[b] + 4], q[self.off[b] + 5]));
            let th = self.initial_chart(b, &(r_gb * ab));
            qg[self.off[b]..self.off[b] + 3].copy_from_slice(rg.as_slice());
            qg[self.off[b] + 3..self.off[b] + 6].copy_from_slice(th.as_slice());
        }
        // Height above the deck.
        let (_, nrm) = self.st.deck.plane(t0);
        if nrm.z.abs() < 1e-6 {
            return Err(ModelError::Placement("the deck plane is vertical".into()));
        }
        let dmin = self.lowest_gap(&qg, t0);
        let dz = (clearance - dmin) / nrm.z;
        for b in 0..BODIES {
            qg[self.off[b] + 2] += dz;
        }
        // Round-off can leave the lowest footpad a few 1e-16 m inside the deck (in contact at
        // t = 0 with clearance 0): lift by the deficit, at least a few ulps of the heights.
        for _ in 0..4 {
            let d = self.lowest_gap(&qg, t0);
            if d >= clearance {
                break;
            }
            let lift = ((clearance - d) / nrm.z).max(8.0 * f64::EPSILON * (1.0 + qg[2].abs()));
            for b in 0..BODIES {
                qg[self.off[b] + 2] += lift;
            }
        }
        // Rigid velocity field about the cabin CoM.
        let c = V3::new(qg[0], qg[1], qg[2]);
        let mut v = vec![0.0; n];
        for b in 0..BODIES {
            let r = V3::new(qg[self.off[b]], qg[self.off[b] + 1], qg[self.off[b] + 2]);
            let vb = vel + omega.cross(&(r - c));
            let th = V3::new(qg[self.off[b] + 3], qg[self.off[b] + 4], qg[self.off[b] + 5]);
            let kmat = touchdown_core::math::cardan_k(&th);
            // Angle rates relative to the body's reference orientation, if it has one.
            let w = if self.st.frames.based[b] { self.st.frames.base[b].transpose() * omega } else { omega };
            let thd = kmat.try_inverse().ok_or_else(|| ModelError::Placement("attitude at the Cardan singularity".into()))? * w;
            v[self.off[b]..self.off[b] + 3].copy_from_slice(vb.as_slice());
            v[self.off[b] + 3..self.off[b] + 6].copy_from_slice(thd.as_slice());
        }
        self.update_kin(&qg, &v);
        // The energy the step error test measures the ledger's per-step residual against.
        let ke0: f64 = (0..BODIES).map(|b| self.body_energies(b).0).sum();
        self.st.ledger.energy_scale = ke0.max(0.5 * self.total_mass());
        // The ledger's datum: the total energy at the start.
        let (ke, pe, se) = self.energies(t0);
        self.st.ledger.initial_total = ke + pe + se;
        Ok((qg, v))
    }

    /// Smallest gap between a footpad sphere and the deck plane at time `t`, with the bodies at
    /// `q` (undeformed footpad points). Leaves the kinematics at `(q, 0)`.
    fn lowest_gap(&mut self, q: &[f64], t: f64) -> f64 {
        self.update_kin(q, &vec![0.0; q.len()]);
        let (o, nrm) = self.st.deck.plane(t);
        let mut dmin = f64::INFINITY;
        for k in 0..LEGS {
            let leg = &self.legs[k];
            let c = self.kin[leg.bodies[2]].point(&leg.c_aux);
            dmin = dmin.min((c - o).dot(&nrm) - self.contact.radius);
        }
        dmin
    }

    /// Fill `lu` with the 18x18 Jacobian of leg `k`'s independent rows plus the stroke equation
    /// w.r.t. the leg's coordinates (cabin fixed) at the current kinematics; `phi` gets the row
    /// residuals (stroke row: `s - target`). Returns the spring evaluation.
    pub(super) fn leg_jacobian(&self, k: usize, target: f64, lu: &mut DenseLu, phi: &mut [f64; 18]) -> SpringEval {
        let bodies = self.legs[k].bodies;
        let col = |b: usize| bodies.iter().position(|&x| x == b);
        lu.clear();
        let mut i = 0;
        for &r in self.rigid_active.iter().filter(|&&r| self.full_rows[r].leg == k) {
            let fr = self.full_rows[r];
            let ev = self.row_eval(&fr, false).ev;
            phi[i] = ev.phi;
            for (b, jr) in [(fr.bi, ev.ji), (fr.bj, ev.jj)] {
                if let Some(c) = col(b) {
                    for d in 0..6 {
                        lu.set(i, 6 * c + d, lu.get(i, 6 * c + d) + jr[d]);
                    }
                }
            }
            i += 1;
        }
        let sp = self.spring_eval(k);
        phi[i] = sp.s - target;
        for d in 0..6 {
            lu.set(i, d, -sp.grad[d]);
            lu.set(i, 6 + d, -sp.grad[6 + d]);
        }
        sp
    }

    /// Solve leg `k`'s kinematics for stroke `s` (cabin fixed) by Newton on the independent rows
    /// plus the stroke equation. Updates `q` (leg coordinates) and the kinematics.
    pub(super) fn leg_kinematics(&mut self, k: usize, s: f64, q: &mut [f64], lu: &mut DenseLu) -> Result<(), ModelError> {
        let v0 = vec![0.0; q.len()];
        let bodies = self.legs[k].bodies;
        let mut phi = [0.0; 18];
        for _ in 0..50 {
            self.update_kin(q, &v0);
            self.leg_jacobian(k, s, lu, &mut phi);
            if phi.iter().all(|x| x.abs() < 1e-13) {
                return Ok(());
            }
            lu.factor().map_err(|e| ModelError::leg(k, format!("kinematics: {e}")))?;
            for x in phi.iter_mut() {
                *x = -*x;
            }
            lu.solve_in_place(&mut phi);
            for (c, &b) in bodies.iter().enumerate() {
                for d in 0..6 {
                    q[self.off[b] + d] += phi[6 * c + d];
                }
            }
        }
        Err(ModelError::leg(k, format!("kinematics did not converge for stroke {s} m")))
    }

    /// Virtual power of gravity (`g_body`, in the frame the leg is solved in) and the spring along
    /// the leg's stroke motion (`s_dot = 1`, cabin fixed).
    pub(super) fn leg_virtual_power(&mut self, k: usize, q: &[f64], g_body: V3, lu: &mut DenseLu) -> Result<f64, ModelError> {
        self.update_kin(q, &vec![0.0; q.len()]);
        let bodies = self.legs[k].bodies;
        let mut rhs = [0.0; 18];
        let sp = self.leg_jacobian(k, 0.0, lu, &mut rhs);
        rhs.fill(0.0);
        rhs[17] = 1.0;
        lu.factor().map_err(|e| ModelError::leg(k, format!("velocity: {e}")))?;
        lu.solve_in_place(&mut rhs);
        let mut p = 0.0;
        for (c, &b) in bodies.iter().enumerate() {
            let ine = &self.inertia[b];
            let jcom = self.kin[b].point_jac(&(ine.first_moment / ine.mass));
            let qg = jcom.transpose() * (g_body * ine.mass);
            for d in 0..6 {
                p += qg[d] * rhs[6 * c + d];
            }
        }
        // Spring: Q = F grad g, and grad g . q_dot = -s_dot = -1.
        Ok(p - sp.force)
    }

    pub(super) fn leg_equilibrium(&mut self, k: usize, q: &mut [f64], g_body: V3) -> Result<(), ModelError> {
        let mut lu = DenseLu::new(18, 1);
        let mut s0 = -4e-4;
        let mut s1 = -6e-4;
        self.leg_kinematics(k, s0, q, &mut lu)?;
        let mut p0 = self.leg_virtual_power(k, q, g_body, &mut lu)?;
        for _ in 0..60 {
            self.leg_kinematics(k, s1, q, &mut lu)?;
            let p1 = self.leg_virtual_power(k, q, g_body, &mut lu)?;
            // Converged to a relative 1e-9 of the spring force, or at the round-off floor.
            let scale = self.spring_eval(k).force.abs().max(1.0);
            if p1.abs() <= 1e-9 * scale || (s1 - s0).abs() < 1e-14 || p1 == p0 {
                return Ok(());
            }
            let s2 = s1 - p1 * (s1 - s0) / (p1 - p0);
            s0 = s1;
            p0 = p1;
            s1 = s2;
        }
        Err(ModelError::leg(k, "hanging equilibrium not found"))
    }
}
