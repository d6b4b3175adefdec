//! Joint reaction forces from the minimum-norm multipliers of the full (redundant) row set.
use super::*;
use touchdown_core::math::V3;

impl Lander {
    /// Joint reaction forces of leg `k` from the integrator multipliers `lam` (independent rows),
    /// using the minimum-norm multipliers of the full redundant set:
    /// (main joint B on the main strut, A+ plus A- on the aux struts, C on the footpad).
    pub fn joint_forces(&mut self, k: usize, lam: &[f64]) -> (V3, V3, V3) {
        let range = self.legs[k].row_range.clone();
        let nr = range.len();
        self.lam_leg[..nr].fill(0.0);
        for (j, &r) in self.active.iter().enumerate() {
            if range.contains(&r) {
                self.lam_leg[r - range.start] = lam[j];
            }
        }
        self.fill_leg_jacobian(k);
        let mut lam_leg = std::mem::take(&mut self.lam_leg);
        let jleg = std::mem::take(&mut self.jleg);
        let _ = self.projectors[k].project(&jleg, &mut lam_leg[..nr]);
        self.jleg = jleg;
        let leg = &self.legs[k];
        let force_on = |joint: usize, body: usize, lam_leg: &[f64]| -> V3 {
            let mut f = V3::zeros();
            for (li, fr) in self.full_rows[range.clone()].iter().enumerate() {
                if fr.joint != joint {
                    continue;
                }
                let ev = self.row_eval(fr, false).ev;
                let jt = if fr.bj == body { ev.jj } else { ev.ji };
                f -= V3::new(jt[0], jt[1], jt[2]) * lam_leg[li];
            }
            f
        };
        let fb = force_on(leg.joint_b, leg.bodies[0], &lam_leg);
        let mut fa = V3::zeros();
        for &j in &leg.joint_aux {
            fa += force_on(j, leg.bodies[2], &lam_leg);
        }
        let fc = force_on(leg.joint_c, leg.bodies[2], &lam_leg);
        self.lam_leg = lam_leg;
        (fb, fa, fc)
    }
}
