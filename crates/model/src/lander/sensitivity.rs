//! First-order sensitivities of the contact outputs to the deck's inputs at a fixed state of the
//! lander (the feedthrough of `fmi2GetDirectionalDerivative`): a change of the deck's pose and
//! twist at time `t` (the deck re-anchored at `t`, as new inputs re-anchor it) carried through
//! the contact geometry (penetration, its rate, the contact point, the relative velocity) into
//! the contact law's analytic derivatives (`contact_law`: IMPACT and regularised Coulomb
//! friction), the deck wrench and the stability margin. Forward mode: one tangent per call, no
//! allocation.
use super::forces::ContactEval;
use super::*;
use touchdown_core::math::V3;

/// A first-order change of the deck at time `t`: of its origin (m), of its attitude as a small
/// rotation vector in G about the origin (rad), of its velocity and angular velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeckTangent {
    pub d_pos: V3,
    pub d_rot: V3,
    pub d_vel: V3,
    pub d_omega: V3,
}

/// The change of one contact's evaluation ([`ContactEval`]) under a [`DeckTangent`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactTangent {
    pub d_delta: f64,
    pub d_delta_dot: f64,
    pub d_fn: f64,
    /// Of the friction force (vector, G).
    pub d_ft: V3,
    /// Of the total contact force `n F_n + F_t`.
    pub d_force: V3,
    /// Of the contact point.
    pub d_point: V3,
    /// Of the stored (elastic) energy of the contact, J.
    pub d_stored: f64,
}

impl Lander {
    /// The rotation axes (G) of the deck inputs roll, pitch and yaw at its attitude at time `t`
    /// (`R = Rx(roll) Ry(pitch) Rz(yaw)`, interface.md): a change `d roll` turns the deck about
    /// `x` of G, `d pitch` about `Rx(roll) y = n x x / |n x x|` (`n` the deck normal: so no
    /// Cardan angles need recovering, valid for |pitch| < 90 deg), `d yaw` about `R z = n`.
    pub fn deck_attitude_axes(&self, t: f64) -> [V3; 3] {
        let (_, n) = self.st.deck.plane(t);
        let c = n.cross(&V3::x());
        let pitch = if c.norm() > 0.0 { c / c.norm() } else { V3::y() };
        [V3::x(), pitch, n]
    }

    /// The contact law's response to a change of the geometry and the relative velocity.
    fn law_tangent(ce: &ContactEval, d_delta: f64, dv_rel: &V3, dn: &V3, d_point: V3, elastic: f64) -> ContactTangent {
        let n = &ce.n;
        let d_delta_dot = -dv_rel.dot(n) - ce.v_rel.dot(dn);
        let mut ct = ContactTangent { d_delta, d_delta_dot, d_point, ..ContactTangent::default() };
        if ce.delta > 0.0 {
            ct.d_stored = elastic * d_delta;
        }
        if ce.fn_ > 0.0 {
            ct.d_fn = ce.dfn_dd * d_delta + ce.dfn_ddot * d_delta_dot;
            let vn = ce.v_rel.dot(n);
            let dvt = dv_rel - dn * vn - n * (dv_rel.dot(n) + ce.v_rel.dot(dn));
            ct.d_ft = ce.dft_dvt * dvt + ce.dft_dfn * ct.d_fn;
            ct.d_force = dn * ce.fn_ + n * ct.d_fn + ct.d_ft;
        }
        ct
    }

    /// Elastic part of IMPACT at penetration `delta` (`d stored / d delta`).
    fn impact_elastic(p: &touchdown_core::forces::ContactParams, delta: f64) -> f64 {
        if delta > 0.0 {
            p.stiffness * touchdown_core::fmath::powf(delta, p.exponent)
        } else {
            0.0
        }
    }

    /// Change of footpad `k`'s contact `ce` (its [`contact_eval`](Self::contact_eval) at `t`)
    /// under the deck change `dt`, the lander's state fixed.
    pub fn contact_tangent(&self, k: usize, t: f64, ce: &ContactEval, dt: &DeckTangent) -> ContactTangent {
        let kf = &self.kin[self.legs[k].bodies[2]];
        let (o, n) = self.st.deck.plane(t);
        let dn = dt.d_rot.cross(&n);
        let r = self.contact.radius;
        // delta = r - (centre - o) . n, the contact point centre - n r.
        let d_delta = dt.d_pos.dot(&n) - (ce.centre - o).dot(&dn);
        let d_point = -dn * r;
        let dv_p = kf.omega().cross(&d_point);
        let om = self.st.deck.omega;
        let dv_deck = dt.d_vel + dt.d_omega.cross(&(ce.point - o)) + om.cross(&(d_point - dt.d_pos));
        Self::law_tangent(ce, d_delta, &(dv_p - dv_deck), &dn, d_point, Self::impact_elastic(&self.contact, ce.delta))
    }

    /// Change of the cabin's contact `e` (`ce`, its [`cabin_contact_eval`](Self::cabin_contact_eval)
    /// at `t`) under the deck change `dt`: the rim's lowest point moves along the rim as the
    /// normal turns (`u` the unit part of the body-frame normal perpendicular to the axis; when
    /// the cabin stands on a cap, `|n_perp| = 0`, `u` is arbitrary and held).
    pub fn cabin_contact_tangent(&self, ce: &ContactEval, t: f64, dt: &DeckTangent) -> ContactTangent {
        let kc = &self.kin[0];
        let cyl = &self.cabin_cyl;
        let (o, n) = self.st.deck.plane(t);
        let dn = dt.d_rot.cross(&n);
        let nb = kc.a.transpose() * n;
        let perp = nb - cyl.axis * nb.dot(&cyl.axis);
        let sp = perp.norm();
        let d_point = if sp > 1e-12 {
            let u = perp / sp;
            let dnb = kc.a.transpose() * dn;
            let dperp = dnb - cyl.axis * dnb.dot(&cyl.axis);
            let du = (dperp - u * u.dot(&dperp)) / sp;
            kc.a * (-du * cyl.contact.radius)
        } else {
            V3::zeros()
        };
        // delta = -(point - o) . n
        let d_delta = -(d_point - dt.d_pos).dot(&n) - (ce.point - o).dot(&dn);
        let dv_p = kc.omega().cross(&d_point);
        let om = self.st.deck.omega;
        let dv_deck = dt.d_vel + dt.d_omega.cross(&(ce.point - o)) + om.cross(&(d_point - dt.d_pos));
        Self::law_tangent(ce, d_delta, &(dv_p - dv_deck), &dn, d_point, Self::impact_elastic(&cyl.contact, ce.delta))
    }

    /// Change of [`deck_wrench_from`](Self::deck_wrench_from) (force, moment about the deck
    /// origin) from the contacts' evaluations and their tangents under `dt`.
    pub fn deck_wrench_tangent<'a>(&self, dt: &DeckTangent, contacts: impl Iterator<Item = (&'a ContactEval, &'a ContactTangent)>, t: f64) -> (V3, V3) {
        let (o, _) = self.st.deck.plane(t);
        let (mut f, mut m) = (V3::zeros(), V3::zeros());
        for (ce, ct) in contacts {
            if ce.fn_ > 0.0 {
                f -= ct.d_force;
                m -= (ct.d_point - dt.d_pos).cross(&ce.force) + (ce.point - o).cross(&ct.d_force);
            }
        }
        (f, m)
    }
}
