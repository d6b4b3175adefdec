//! Force elements: the hydro-pneumatic spring with end stops, IMPACT contact with friction,
//! thrust and wind, assembled into the generalized applied forces.
use super::*;
use nalgebra::Matrix3x6;
use touchdown_core::body::MAX_MODES;
use touchdown_core::forces::{friction_force, impact};
use touchdown_core::forces::{ContactParams, FrictionParams, Impact};
use touchdown_core::joint::RIGID_SLOT;
use touchdown_core::math::{M3, V3};

/// The IMPACT normal force and, while it presses, the friction force on the tangential part of
/// the relative velocity, with their derivatives: the one contact law of the footpads and the
/// cabin's rims. Returns (impact, friction force, d friction / d v_t, d friction / d Fn).
fn contact_law(delta: f64, delta_dot: f64, v_rel: &V3, n: &V3, contact: &ContactParams, friction: &FrictionParams) -> (Impact, V3, M3, V3) {
    let imp = impact(delta, delta_dot, contact);
    if imp.force > 0.0 {
        let vt = v_rel - n * v_rel.dot(n);
        let fr = friction_force(&vt, imp.force, friction);
        (imp, fr.force, fr.d_dvt, fr.d_dfn)
    } else {
        (imp, V3::zeros(), M3::zeros(), V3::zeros())
    }
}

/// Spring of one leg, evaluated.
#[derive(Clone, Copy, Debug)]
pub struct SpringEval {
    pub s: f64,
    pub sdot: f64,
    /// Total force pushing B and C apart, N.
    pub force: f64,
    pub df_ds: f64,
    pub df_dsdot: f64,
    /// Elastic energy (gas spring integral + stops), J.
    pub stored: f64,
    /// Gradient of `g = (Q - P) . u` w.r.t. main-strut then spring-rod coordinates.
    pub grad: [f64; 12],
    /// Gradient of `g` w.r.t. the main strut's modal coordinates (flexible; first N used).
    pub gm: [f64; MAX_MODES],
    /// Gradient of `g` w.r.t. the spring rod's modal coordinates.
    pub gr: [f64; MAX_MODES],
}

/// Contact of one footpad, evaluated.
#[derive(Clone, Copy, Debug)]
pub struct ContactEval {
    pub delta: f64,
    pub delta_dot: f64,
    pub fn_: f64,
    pub dfn_dd: f64,
    pub dfn_ddot: f64,
    pub ft: V3,
    pub dft_dvt: M3,
    pub dft_dfn: V3,
    pub n: V3,
    /// Total contact force on the footpad (normal + friction), N.
    pub force: V3,
    pub stored: f64,
    /// Velocity of the footpad's contact point relative to the deck, and of the deck point.
    pub v_rel: V3,
    pub v_deck: V3,
    /// Jacobians of the sphere centre and of the contact material point (3x6, footpad coordinates;
    /// for the cabin both are the rim point's, cabin coordinates).
    pub jc: Matrix3x6<f64>,
    pub jp: Matrix3x6<f64>,
    /// Sphere centre (for the cabin: the end cap's centre).
    pub centre: V3,
    /// Contact point (sphere's lowest point w.r.t. the deck; for the cabin the rim's).
    pub point: V3,
    /// Modal columns of both Jacobians (global, first `nm` used): `A Phi_C`, m per unit modal
    /// coordinate.
    pub jm: [V3; MAX_MODES],
    /// Number of modal columns (0: rigid footpad body).
    pub nm: usize,
}

impl Lander {
    /// Spring of leg `k` at the current kinematics.
    pub fn spring_eval(&self, k: usize) -> SpringEval {
        let leg = &self.legs[k];
        let (bm, br) = (leg.bodies[0], leg.bodies[1]);
        let (km, kr) = (&self.kin[bm], &self.kin[br]);
        let (pl, _) = self.deformed(bm, leg.p_slot, &leg.p_main);
        let (ul, _) = self.deformed(bm, leg.u_slot, &leg.u_main);
        let (ql, _) = self.deformed(br, leg.q_slot, &leg.q_rod);
        let p = km.point(&pl);
        let q = kr.point(&ql);
        let u = km.a * ul;
        let d = q - p;
        let gval = d.dot(&u);
        let mut grad = [0.0; 12];
        let gm_th = -(u.transpose() * km.vector_jac(&pl)) + d.transpose() * km.vector_jac(&ul);
        let gr_th = u.transpose() * kr.vector_jac(&ql);
        let mut gm = [0.0; MAX_MODES];
        let mut gr = [0.0; MAX_MODES];
        let (mm, mr) = (&self.mc[bm], &self.mc[br]);
        if leg.p_slot != RIGID_SLOT {
            let (ub, db) = (km.a.transpose() * u, km.a.transpose() * d);
            let (cp, cu) = (&self.mvec[leg.p_slot as usize], &self.mvec[leg.u_slot as usize]);
            for j in 0..mm.n {
                gm[j] = -ub.dot(&cp.cols[j]) + db.dot(&cu.cols[j]);
            }
        }
        if leg.q_slot != RIGID_SLOT {
            let ur = kr.a.transpose() * u;
            let cq = &self.mvec[leg.q_slot as usize];
            for j in 0..mr.n {
                gr[j] = ur.dot(&cq.cols[j]);
            }
        }
        for c in 0..3 {
            grad[c] = -u[c];
            grad[3 + c] = gm_th[c];
            grad[6 + c] = u[c];
            grad[9 + c] = gr_th[c];
        }
        let mut gdot = 0.0;
        for c in 0..3 {
            gdot += grad[c] * km.rd[c] + grad[3 + c] * km.thd[c] + grad[6 + c] * kr.rd[c] + grad[9 + c] * kr.thd[c];
        }
        for j in 0..mm.n {
            gdot += gm[j] * mm.ad[j];
        }
        for j in 0..mr.n {
            gdot += gr[j] * mr.ad[j];
        }
        let s = leg.g_ref - gval;
        let sdot = -gdot;
        let (fk, dfk) = self.stiffness.eval(s);
        let (fc, dfc) = self.damping.eval(sdot);
        let mut force = fk + fc;
        let (mut df_ds, mut df_dsdot) = (dfk, dfc);
        let mut stored = self.stiffness.integral_from_start(s) - self.stiffness.integral_from_start(0.0);
        if s < 0.0 {
            let (ks, cs) = self.ext_stop;
            let f = ks * s + cs * sdot;
            if f < 0.0 {
                force += f;
                df_ds += ks;
                df_dsdot += cs;
            }
            stored += 0.5 * ks * s * s;
        } else if s > self.s_max {
            let (ks, cs) = self.bot_stop;
            let x = s - self.s_max;
            let f = ks * x + cs * sdot;
            if f > 0.0 {
                force += f;
                df_ds += ks;
                df_dsdot += cs;
            }
            stored += 0.5 * ks * x * x;
        }
        SpringEval { s, sdot, force, df_ds, df_dsdot, stored, grad, gm, gr }
    }

    /// Contact of leg `k`'s footpad at time `t` at the current kinematics.
    pub fn contact_eval(&self, k: usize, t: f64) -> ContactEval {
        let leg = &self.legs[k];
        let bf = leg.bodies[2];
        let kf = &self.kin[bf];
        let (o, n) = self.st.deck.plane(t);
        let (cl, cld) = self.deformed(bf, leg.c_slot, &leg.c_aux);
        let centre = kf.point(&cl);
        let r = self.contact.radius;
        let delta = r - (centre - o).dot(&n);
        let point = centre - n * r;
        let rho = point - kf.r;
        let mut v_p = kf.rd + kf.omega().cross(&rho);
        let mut jm = [V3::zeros(); MAX_MODES];
        let mut nm = 0;
        if leg.c_slot != RIGID_SLOT {
            // The footpad (rigid, on node C) moves with the node: its deformation velocity
            // `A Phi_C a_dot`; the node's rotation rate is neglected in the lever (-n r).
            v_p += kf.a * cld;
            let cc = &self.mvec[leg.c_slot as usize];
            nm = cc.n;
            for j in 0..nm {
                jm[j] = kf.a * cc.cols[j];
            }
        }
        let v_deck = self.st.deck.velocity(t) + self.st.deck.omega.cross(&(point - o));
        let v_rel = v_p - v_deck;
        let delta_dot = -v_rel.dot(&n);
        let (imp, ft, dft_dvt, dft_dfn) = contact_law(delta, delta_dot, &v_rel, &n, &self.contact, &self.friction);
        ContactEval {
            delta,
            delta_dot,
            fn_: imp.force,
            dfn_dd: imp.d_ddelta,
            dfn_ddot: imp.d_ddot,
            ft,
            dft_dvt,
            dft_dfn,
            n,
            force: n * imp.force + ft,
            stored: imp.stored,
            v_rel,
            v_deck,
            jc: kf.point_jac(&cl),
            jp: kf.offset_jac(&rho),
            centre,
            point,
            jm,
            nm,
        }
    }

    /// Contact `e` of the cabin with the deck at time `t` (0: the bottom end cap's rim, 1: the
    /// top's), at the current kinematics. The lowest point of a finite cylinder w.r.t. a plane
    /// lies on one of its two rims (it is convex, and its extreme points are the rims): the rim
    /// point of cap `e` lowest along the deck normal `n` is `c_e - R u`, `u` the unit part of
    /// `n` (body frame) perpendicular to the axis. A cylinder lying on a generator line touches
    /// with both; standing on a cap, its whole rim is at that height (one point then stands for
    /// the cap, whose direction `u` is arbitrary). By the envelope theorem the penetration
    /// `delta = R |n_perp| - n . (c_e - o)` has the gradient of the material point at the
    /// lowest point, `-n^T [I, -A skew(p) B]`: the contact acts as a body-fixed point contact
    /// there (`jc = jp`), with the same IMPACT law and friction as a footpad.
    pub fn cabin_contact_eval(&self, e: usize, t: f64) -> ContactEval {
        let kc = &self.kin[0];
        let cyl = &self.cabin_cyl;
        let (o, n) = self.st.deck.plane(t);
        let nb = kc.a.transpose() * n;
        let perp = nb - cyl.axis * nb.dot(&cyl.axis);
        let sp = perp.norm();
        let u = if sp > 1e-12 { perp / sp } else { cyl.axis.cross(&V3::y()).normalize() };
        let pb = cyl.caps[e] - u * cyl.contact.radius;
        let point = kc.point(&pb);
        let delta = -(point - o).dot(&n);
        let v_deck = self.st.deck.velocity(t) + self.st.deck.omega.cross(&(point - o));
        let v_rel = kc.point_vel(&pb) - v_deck;
        let delta_dot = -v_rel.dot(&n);
        let (imp, ft, dft_dvt, dft_dfn) = contact_law(delta, delta_dot, &v_rel, &n, &cyl.contact, &cyl.friction);
        let jp = kc.point_jac(&pb);
        ContactEval {
            delta,
            delta_dot,
            fn_: imp.force,
            dfn_dd: imp.d_ddelta,
            dfn_ddot: imp.d_ddot,
            ft,
            dft_dvt,
            dft_dfn,
            n,
            force: n * imp.force + ft,
            stored: imp.stored,
            v_rel,
            v_deck,
            jc: jp,
            jp,
            centre: kc.point(&cyl.caps[e]),
            point,
            jm: [V3::zeros(); MAX_MODES],
            nm: 0,
        }
    }

    /// The wrench the lander applies to the deck at time `t` (current kinematics), in G, about
    /// the deck-frame origin at `t`: minus the contact forces (normal and friction) of the four
    /// footpads and of the cabin's rims, at their contact points. Its power `F . v_o + M . w`
    /// (deck-origin velocity `v_o`, angular velocity `w`) is minus the deck's part of the
    /// ledger's external power (`p_ext`: each contact force times its deck point's velocity).
    /// Returns `(force N, moment N m)`.
    pub fn deck_wrench(&self, t: f64) -> (V3, V3) {
        let contacts: [ContactEval; LEGS] = std::array::from_fn(|k| self.contact_eval(k, t));
        let cabin: [ContactEval; CABIN_CONTACTS] = std::array::from_fn(|e| self.cabin_contact_eval(e, t));
        self.deck_wrench_from(t, contacts.iter().chain(&cabin))
    }

    /// [`deck_wrench`](Self::deck_wrench) from the contacts' evaluations at time `t` (every
    /// footpad and cabin contact, for a caller that has them already).
    pub fn deck_wrench_from<'a>(&self, t: f64, contacts: impl Iterator<Item = &'a ContactEval>) -> (V3, V3) {
        let (o, _) = self.st.deck.plane(t);
        let (mut f, mut m) = (V3::zeros(), V3::zeros());
        for ce in contacts {
            if ce.fn_ > 0.0 {
                f -= ce.force;
                m -= (ce.point - o).cross(&ce.force);
            }
        }
        (f, m)
    }

    pub(super) fn thrust_force(&self, t: f64) -> V3 {
        let kc = &self.kin[0];
        kc.a * V3::z() * self.st.thrust.thrust(&self.profile, t)
    }

    /// Generalized applied forces `Q` (gravity, quadratic velocity, force elements) into `out`.
    pub(super) fn applied_forces(&self, t: f64, out: &mut [f64]) {
        let gvec = V3::new(0.0, 0.0, -self.gravity);
        for b in 0..BODIES {
            let o = self.off[b];
            let kin = &self.kin[b];
            if let Some(fl) = &self.flex[b] {
                let nb = 6 + fl.n;
                let mc = &self.mc[b];
                let mut qg = [0.0; 6 + MAX_MODES];
                fl.quadratic_velocity_with(kin, mc, &self.fterms[b], &mut out[o..o + nb]);
                fl.gravity(kin, mc, &gvec, &mut qg);
                for c in 0..nb {
                    out[o + c] += qg[c];
                }
                for j in 0..fl.n {
                    out[o + 6 + j] -= fl.k[j] * mc.a[j] + fl.c[j] * mc.ad[j];
                }
                continue;
            }
            let ine = &self.inertia[b];
            let mut qb = ine.quadratic_velocity(kin);
            let jcom = kin.point_jac(&(ine.first_moment / ine.mass));
            qb += jcom.transpose() * (gvec * ine.mass);
            out[o..o + 6].copy_from_slice(qb.as_slice());
        }
        for k in 0..LEGS {
            let sp = self.spring_eval(k);
            let (im, ir) = (self.legs[k].bodies[0], self.legs[k].bodies[1]);
            let (om, or) = (self.off[im], self.off[ir]);
            for c in 0..6 {
                out[om + c] += sp.force * sp.grad[c];
                out[or + c] += sp.force * sp.grad[6 + c];
            }
            for j in 0..self.mc[im].n {
                out[om + 6 + j] += sp.force * sp.gm[j];
            }
            for j in 0..self.mc[ir].n {
                out[or + 6 + j] += sp.force * sp.gr[j];
            }
            let ce = self.contact_eval(k, t);
            if ce.fn_ > 0.0 {
                let ia = self.legs[k].bodies[2];
                let oa = self.off[ia];
                let qf = ce.jp.transpose() * ce.force;
                for c in 0..6 {
                    out[oa + c] += qf[c];
                }
                for j in 0..ce.nm {
                    out[oa + 6 + j] += ce.jm[j].dot(&ce.force);
                }
            }
        }
        for e in 0..CABIN_CONTACTS {
            let ce = self.cabin_contact_eval(e, t);
            if ce.fn_ > 0.0 {
                let qf = ce.jp.transpose() * ce.force;
                for c in 0..6 {
                    out[c] += qf[c];
                }
            }
        }
        let kc = &self.kin[0];
        let ft = self.thrust_force(t);
        if ft.norm_squared() > 0.0 {
            let q = kc.point_jac(&self.thrust_point).transpose() * ft;
            for c in 0..6 {
                out[c] += q[c];
            }
        }
        if self.wind_enable {
            let q = kc.point_jac(&self.wind_point).transpose() * self.st.wind_force;
            for c in 0..6 {
                out[c] += q[c];
            }
        }
    }
}
