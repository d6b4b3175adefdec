//! The lander as a [`DaeModel`] for the generalized-alpha integrator.
use super::*;
use nalgebra::{Matrix6, Vector6};
use touchdown_core::integrator::{DaeModel, StepState};
use touchdown_core::joint::FlexRowEval;
use touchdown_core::math::{M3, V3};

impl DaeModel for Lander {
    fn n(&self) -> usize {
        self.off[BODIES]
    }
    fn m(&self) -> usize {
        self.active.len()
    }
    fn partition(&self) -> (Vec<Vec<usize>>, Vec<usize>) {
        let n = self.n();
        let mut groups = vec![Vec::new(); LEGS];
        for (k, leg) in self.legs.iter().enumerate() {
            for &b in &leg.bodies {
                groups[k].extend(self.off[b]..self.off[b + 1]);
            }
        }
        for (j, &r) in self.active.iter().enumerate() {
            groups[self.full_rows[r].leg].push(n + j);
        }
        (groups, (0..6).collect())
    }
    fn residual(&mut self, t: f64, q: &[f64], v: &[f64], qdd: &[f64], lam: &[f64], r: &mut [f64]) {
        let n = self.n();
        self.update_kin(q, v);
        self.applied_forces(t, &mut r[..n]);
        for x in r[..n].iter_mut() {
            *x = -*x;
        }
        for b in 0..BODIES {
            let o = self.off[b];
            if let Some(fl) = &self.flex[b] {
                let e = self.off[b + 1];
                fl.mass_times_with(&self.kin[b], &self.fterms[b], &qdd[o..e], &mut r[o..e]);
                continue;
            }
            let m = self.inertia[b].mass_matrix(&self.kin[b]);
            let a = Vector6::from_column_slice(&qdd[o..o + 6]);
            let ma = m * a;
            for c in 0..6 {
                r[o + c] += ma[c];
            }
        }
        let mut fe = FlexRowEval::zero();
        for j in 0..self.active.len() {
            let fr = self.full_rows[self.active[j]];
            let (oi, oj) = (self.off[fr.bi], self.off[fr.bj]);
            if fr.modes.is_rigid() {
                let ev = fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], false);
                for c in 0..6 {
                    r[oi + c] += ev.ji[c] * lam[j];
                    r[oj + c] += ev.jj[c] * lam[j];
                }
                r[n + j] = ev.phi;
            } else {
                self.row_eval_into(&fr, false, &mut fe);
                for c in 0..6 {
                    r[oi + c] += fe.ev.ji[c] * lam[j];
                    r[oj + c] += fe.ev.jj[c] * lam[j];
                }
                for c in 0..self.mc[fr.bi].n {
                    r[oi + 6 + c] += fe.mi[c] * lam[j];
                }
                for c in 0..self.mc[fr.bj].n {
                    r[oj + 6 + c] += fe.mj[c] * lam[j];
                }
                r[n + j] = fe.ev.phi;
            }
        }
    }
    fn constraints(&mut self, _t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        self.update_kin_with(q, v, false);
        let mut fe = FlexRowEval::zero();
        for (j, o) in out.iter_mut().enumerate() {
            let fr = &self.full_rows[self.active[j]];
            *o = if fr.modes.is_rigid() {
                fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], false).phi
            } else {
                self.row_eval_into(fr, false, &mut fe);
                fe.ev.phi
            };
        }
    }
    fn iteration_matrix(&mut self, t: f64, q: &[f64], v: &[f64], _qdd: &[f64], _lam: &[f64], cv: f64, ck: f64, mat: &mut [f64]) {
        let n = self.n();
        let nt = n + self.m();
        // Zero the block-arrow pattern only (the cabin's rows and columns, each leg's block): the
        // rest of `mat` is never written, so it stays as the caller allocated it (zero); a
        // nonzero there would be reported by the factorization's pattern check.
        for r in 0..6 {
            mat[r * nt..(r + 1) * nt].fill(0.0);
        }
        let mut j0 = 0;
        for (k, leg) in self.legs.iter().enumerate() {
            let coords = self.off[leg.bodies[0]]..self.off[leg.bodies[2] + 1];
            let mut j1 = j0;
            while j1 < self.active.len() && self.full_rows[self.active[j1]].leg == k {
                j1 += 1;
            }
            let rows = n + j0..n + j1;
            for r in coords.clone().chain(rows.clone()) {
                let row = &mut mat[r * nt..(r + 1) * nt];
                row[..6].fill(0.0);
                row[coords.clone()].fill(0.0);
                row[rows.clone()].fill(0.0);
            }
            j0 = j1;
        }
        debug_assert_eq!(j0, self.active.len(), "active rows in leg order");
        self.update_kin(q, v);
        let off = &self.off;
        let add6 = |mat: &mut [f64], bi: usize, bj: usize, blk: &Matrix6<f64>, s: f64| {
            for r in 0..6 {
                for c in 0..6 {
                    mat[(off[bi] + r) * nt + off[bj] + c] += s * blk[(r, c)];
                }
            }
        };
        let mut mbuf = std::mem::take(&mut self.mbuf);
        for b in 0..BODIES {
            if let Some(fl) = &self.flex[b] {
                let nb = 6 + fl.n;
                let o = off[b];
                fl.mass_matrix_with(&self.kin[b], &self.fterms[b], &mut mbuf);
                for r in 0..nb {
                    for c in 0..nb {
                        mat[(o + r) * nt + o + c] += mbuf[r * nb + c];
                    }
                }
                for j in 0..fl.n {
                    mat[(o + 6 + j) * nt + o + 6 + j] += ck * fl.k[j] + cv * fl.c[j];
                }
                continue;
            }
            let m = self.inertia[b].mass_matrix(&self.kin[b]);
            add6(mat, b, b, &m, 1.0);
        }
        self.mbuf = mbuf;
        if cv != 0.0 || ck != 0.0 {
            for k in 0..LEGS {
                let sp = self.spring_eval(k);
                let (im, ir) = (self.legs[k].bodies[0], self.legs[k].bodies[1]);
                let w = ck * sp.df_ds + cv * sp.df_dsdot;
                let (nm, nr) = (self.mc[im].n, self.mc[ir].n);
                // Gradient entries: 12 rigid (main, rod), then the modal ones.
                let idx = |i: usize| {
                    if i < 6 {
                        off[im] + i
                    } else if i < 12 {
                        off[ir] + i - 6
                    } else if i < 12 + nm {
                        off[im] + 6 + i - 12
                    } else {
                        off[ir] + 6 + i - 12 - nm
                    }
                };
                let gv = |i: usize| {
                    if i < 12 {
                        sp.grad[i]
                    } else if i < 12 + nm {
                        sp.gm[i - 12]
                    } else {
                        sp.gr[i - 12 - nm]
                    }
                };
                let ng = 12 + nm + nr;
                for a in 0..ng {
                    for b in 0..ng {
                        mat[idx(a) * nt + idx(b)] += w * gv(a) * gv(b);
                    }
                }
                let ce = self.contact_eval(k, t);
                add_contact_block(mat, nt, off[self.legs[k].bodies[2]], &ce, cv, ck);
            }
            for e in 0..CABIN_CONTACTS {
                let ce = self.cabin_contact_eval(e, t);
                add_contact_block(mat, nt, off[0], &ce, cv, ck);
            }
        }
        for j in 0..self.active.len() {
            let fr = self.full_rows[self.active[j]];
            let (oi, oj) = (off[fr.bi], off[fr.bj]);
            if fr.modes.is_rigid() {
                let ev = fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], false);
                for c in 0..6 {
                    mat[(n + j) * nt + oi + c] += ev.ji[c];
                    mat[(n + j) * nt + oj + c] += ev.jj[c];
                    mat[(oi + c) * nt + n + j] += ev.ji[c];
                    mat[(oj + c) * nt + n + j] += ev.jj[c];
                }
            } else {
                let fe = self.row_eval(&fr, false);
                for c in 0..6 {
                    mat[(n + j) * nt + oi + c] += fe.ev.ji[c];
                    mat[(n + j) * nt + oj + c] += fe.ev.jj[c];
                    mat[(oi + c) * nt + n + j] += fe.ev.ji[c];
                    mat[(oj + c) * nt + n + j] += fe.ev.jj[c];
                }
                for c in 0..self.mc[fr.bi].n {
                    mat[(n + j) * nt + oi + 6 + c] += fe.mi[c];
                    mat[(oi + 6 + c) * nt + n + j] += fe.mi[c];
                }
                for c in 0..self.mc[fr.bj].n {
                    mat[(n + j) * nt + oj + 6 + c] += fe.mj[c];
                    mat[(oj + 6 + c) * nt + n + j] += fe.mj[c];
                }
            }
        }
    }
    fn gamma(&mut self, _t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        self.update_kin(q, v);
        for j in 0..self.active.len() {
            let fr = self.full_rows[self.active[j]];
            out[j] = if fr.modes.is_rigid() { self.active_row(j, true).1.gamma } else { self.row_eval(&fr, true).ev.gamma };
        }
    }
    /// Rigid coordinates: 1 (m, rad). Modal coordinate `j` of a flexible body: the largest
    /// displacement per unit coordinate of its interface nodes, `max_p |Phi_p e_j|` (m), so that
    /// the tolerance is a deflection in metres at the joints, as it is a displacement for the
    /// rigid coordinates (a mass-normalised coordinate is ~ 1/sqrt(m_part) m per unit).
    fn error_weights(&self, w: &mut [f64]) {
        w.fill(1.0);
        for b in 0..BODIES {
            if let Some(p) = self.flex_part_of(b) {
                let o = self.off[b] + 6;
                for j in 0..p.n_modes() {
                    let m = p.interface.iter().map(|ip| ip.phi.column(j).norm()).fold(0.0f64, f64::max);
                    w[o + j] = m;
                }
            }
        }
    }
    /// The footpads' penetrations, then the cabin's (its two rims).
    fn n_events(&self) -> usize {
        LEGS + CABIN_CONTACTS
    }
    fn events(&mut self, t: f64, q: &[f64], v: &[f64], g: &mut [f64], gdot: &mut [f64]) {
        self.update_kin(q, v);
        for k in 0..LEGS {
            let ce = self.contact_eval(k, t);
            g[k] = ce.delta;
            gdot[k] = ce.delta_dot;
        }
        for e in 0..CABIN_CONTACTS {
            let ce = self.cabin_contact_eval(e, t);
            g[LEGS + e] = ce.delta;
            gdot[LEGS + e] = ce.delta_dot;
        }
    }
    /// The energy ledger's residual over the step, relative to `tol * energy_scale`: a step that
    /// does not close the energy balance is retaken smaller. (This resolves the contacts' first
    /// tens of microseconds, where the damping stops the footpad, which the position test
    /// alone passes over; elsewhere the position test is the stricter.)
    fn step_error(&mut self, s0: &StepState, s1: &StepState, tol: f64) -> f64 {
        let a = self.terms_at(s0);
        self.update_kin(&s1.q, &s1.v);
        let b = self.ledger_terms(s1.t);
        Self::remember(&mut self.trial_memo, s1, b);
        if !self.energy_step_test {
            return 0.0;
        }
        Self::step_residual(&a, &b, s1.t - s0.t).abs() / (STEP_ENERGY_FACTOR * tol * self.st.ledger.energy_scale)
    }
    fn accept(&mut self, s0: &StepState, s1: &StepState) {
        self.ledger_step(s0, s1);
    }
    /// Re-base the bodies whose Cardan angles near the singularity (`lander/frames.rs`).
    fn recoordinate(&mut self, s: &mut StepState) -> bool {
        self.rebase_bodies(s)
    }
}

/// Add a contact's stiffness and damping (`ck dQ/dq + cv dQ/dv`, with the sign of the residual)
/// to the diagonal block of the body whose coordinates start at `oa`: IMPACT `dF/d delta`,
/// `dF/d delta_dot`, friction `dF/dv_t` and `dF/dF_n`, including the modal columns of a flexible
/// footpad body (`ce.nm`).
fn add_contact_block(mat: &mut [f64], nt: usize, oa: usize, ce: &ContactEval, cv: f64, ck: f64) {
    if !(ce.fn_ > 0.0 || ce.dfn_dd != 0.0 || ce.dfn_ddot != 0.0) {
        return;
    }
    let ntc = ce.n.transpose() * ce.jc; // 1x6: d delta/dq = -ntc
    let jcn = ce.jc.transpose() * ce.n; // 6x1
    let jpd = ce.jp.transpose() * ce.dft_dfn; // 6x1
    let tproj = M3::identity() - ce.n * ce.n.transpose();
    let kmat: Matrix6<f64> = (jcn + jpd) * ntc * ce.dfn_dd;
    let cmat: Matrix6<f64> = (jcn + jpd) * ntc * ce.dfn_ddot - ce.jp.transpose() * ce.dft_dvt * tproj * ce.jp;
    let blk = kmat * ck + cmat * cv;
    for r in 0..6 {
        for c in 0..6 {
            mat[(oa + r) * nt + oa + c] += 1.0 * blk[(r, c)];
        }
    }
    if ce.nm > 0 {
        // Modal columns of the contact Jacobians (both A Phi_C): the pairs not in the 6x6 block
        // above.
        let nb = 6 + ce.nm;
        let jcx = |x: usize| if x < 6 { V3::new(ce.jc[(0, x)], ce.jc[(1, x)], ce.jc[(2, x)]) } else { ce.jm[x - 6] };
        let jpx = |x: usize| if x < 6 { V3::new(ce.jp[(0, x)], ce.jp[(1, x)], ce.jp[(2, x)]) } else { ce.jm[x - 6] };
        let wn = ck * ce.dfn_dd + cv * ce.dfn_ddot;
        let dtp = ce.dft_dvt * tproj;
        for x in 0..nb {
            for y in 0..nb {
                if x < 6 && y < 6 {
                    continue;
                }
                let val = (ce.n.dot(&jcx(x)) + ce.dft_dfn.dot(&jpx(x))) * ce.n.dot(&jcx(y)) * wn - cv * jpx(x).dot(&(dtp * jpx(y)));
                mat[(oa + x) * nt + oa + y] += val;
            }
        }
    }
}
