//! The stability margin: the CoM's distance to the footprint's edge.
use super::*;
use touchdown_core::fmath;
use touchdown_core::math::V3;

/// Signed distance from `p` to the boundary of the convex hull of `pts` (positive inside).
pub fn signed_distance_to_hull(p: (f64, f64), pts: &mut [(f64, f64)]) -> f64 {
    let mut pd = [((0.0, 0.0), (0.0, 0.0)); LEGS];
    let m = pts.len().min(LEGS);
    for i in 0..m {
        pd[i].0 = pts[i];
    }
    let d = signed_distance_to_hull_tangent(p, (0.0, 0.0), &mut pd[..m]).0;
    for i in 0..m {
        pts[i] = pd[i].0;
    }
    d
}

/// [`signed_distance_to_hull`] and its first-order change: `p` moving by `dp`, each point by its
/// tangent (`pts`: (point, tangent)). The distance is a min over the hull's edges (inside) or
/// the distance to the nearest edge segment (outside): its derivative is the active edge's
/// (the hull's vertex set, the order and the active edge held: a one-sided derivative where
/// two edges tie).
/// A footprint point in the deck plane and its first-order change.
pub type PointTangent = ((f64, f64), (f64, f64));

pub fn signed_distance_to_hull_tangent(p: (f64, f64), dp: (f64, f64), pts: &mut [PointTangent]) -> (f64, f64) {
    // Sort by angle about the centroid (4 points: the hull of a leg pattern).
    let n = pts.len() as f64;
    let cx = pts.iter().map(|q| q.0 .0).sum::<f64>() / n;
    let cy = pts.iter().map(|q| q.0 .1).sum::<f64>() / n;
    pts.sort_by(|a, b| fmath::atan2(a.0 .1 - cy, a.0 .0 - cx).total_cmp(&fmath::atan2(b.0 .1 - cy, b.0 .0 - cx)));
    // Drop points that are not hull vertices (reflex).
    let m = pts.len();
    let mut hull: [((f64, f64), (f64, f64)); LEGS] = [((0.0, 0.0), (0.0, 0.0)); LEGS];
    let mut hn = 0;
    for i in 0..m {
        let a = pts[(i + m - 1) % m].0;
        let b = pts[i].0;
        let c = pts[(i + 1) % m].0;
        let cross = (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0);
        if cross > 0.0 && hn < LEGS {
            hull[hn] = pts[i];
            hn += 1;
        }
    }
    if hn < 3 {
        return (f64::NEG_INFINITY, 0.0);
    }
    let mut dmin = f64::INFINITY;
    let mut ddmin = 0.0;
    let mut inside = true;
    for i in 0..hn {
        let (a, da) = hull[i];
        let (b, db) = hull[(i + 1) % hn];
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let (dex, dey) = (db.0 - da.0, db.1 - da.1);
        let len = (ex * ex + ey * ey).sqrt();
        // Signed distance to the edge's line, positive on the inner (left) side.
        let num = ex * (p.1 - a.1) - ey * (p.0 - a.0);
        let d = num / len;
        if d < 0.0 {
            inside = false;
        }
        if d.abs() < dmin {
            let dnum = dex * (p.1 - a.1) + ex * (dp.1 - da.1) - dey * (p.0 - a.0) - ey * (dp.0 - da.0);
            let dlen = (ex * dex + ey * dey) / len;
            let dd = (dnum - d * dlen) / len;
            ddmin = if d < 0.0 { -dd } else { dd };
        }
        dmin = dmin.min(d.abs());
    }
    if inside {
        (dmin, ddmin)
    } else {
        // Outside: distance to the polygon (the nearest edge segment).
        let mut best = f64::INFINITY;
        let mut dbest = 0.0;
        for i in 0..hn {
            let (a, da) = hull[i];
            let (b, db) = hull[(i + 1) % hn];
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let (dex, dey) = (db.0 - da.0, db.1 - da.1);
            let ee = ex * ex + ey * ey;
            let t_raw = ((p.0 - a.0) * ex + (p.1 - a.1) * ey) / ee;
            let t = t_raw.clamp(0.0, 1.0);
            let dt = if t_raw > 0.0 && t_raw < 1.0 {
                ((dp.0 - da.0) * ex + (dp.1 - da.1) * ey + (p.0 - a.0) * dex + (p.1 - a.1) * dey - 2.0 * t_raw * (ex * dex + ey * dey)) / ee
            } else {
                0.0
            };
            let (dx, dy) = (p.0 - a.0 - t * ex, p.1 - a.1 - t * ey);
            let dist = (dx * dx + dy * dy).sqrt();
            if dist < best {
                let (ddx, ddy) = (dp.0 - da.0 - dt * ex - t * dex, dp.1 - da.1 - dt * ey - t * dey);
                dbest = if dist > 0.0 { (dx * ddx + dy * ddy) / dist } else { 0.0 };
            }
            best = best.min(dist);
        }
        (-best, -dbest)
    }
}

impl Lander {
    /// Stability margin (interface.md) at time `t`.
    pub fn stability_margin(&self, t: f64) -> f64 {
        self.stability_margin_tangent(t, &V3::zeros()).0
    }

    /// [`stability_margin`](Self::stability_margin) at time `t` and its first-order change when
    /// the deck's attitude turns by the small rotation vector `d_rot` (G) about its origin, the
    /// lander's state fixed (a translation of the deck moves every projected point alike and
    /// leaves the margin unchanged). The margin's edge is the active one, see
    /// [`signed_distance_to_hull_tangent`]; the choice of the in-plane axis `e1` is held.
    pub fn stability_margin_tangent(&self, t: f64, d_rot: &V3) -> (f64, f64) {
        let (o, n) = self.st.deck.plane(t);
        let dn = d_rot.cross(&n);
        let down = V3::new(0.0, 0.0, -1.0);
        // Project x along gravity onto the deck plane, then express in 2-D deck coordinates.
        let h = if n.x.abs() < 0.9 { V3::x() } else { V3::y() };
        let hp = h - n * h.dot(&n);
        let e1 = hp.normalize();
        let dhp = -(dn * h.dot(&n) + n * h.dot(&dn));
        let de1 = (dhp - e1 * e1.dot(&dhp)) / hp.norm();
        let e2 = n.cross(&e1);
        let de2 = dn.cross(&e1) + n.cross(&de1);
        let proj = |x: V3, dx: V3| {
            let dn_down = down.dot(&n);
            let s = (o - x).dot(&n) / dn_down;
            let ds = ((-dx).dot(&n) + (o - x).dot(&dn)) / dn_down - s * down.dot(&dn) / dn_down;
            let p = x + down * s - o;
            let dp = dx + down * ds;
            ((p.dot(&e1), p.dot(&e2)), (dp.dot(&e1) + p.dot(&de1), dp.dot(&e2) + p.dot(&de2)))
        };
        let (com, dcom) = proj(self.vehicle_com(), V3::zeros());
        let mut pts = [((0.0, 0.0), (0.0, 0.0)); LEGS];
        for (k, p) in pts.iter_mut().enumerate() {
            let leg = &self.legs[k];
            let centre = self.kin[leg.bodies[2]].point(&self.deformed(leg.bodies[2], leg.c_slot, &leg.c_aux).0);
            *p = proj(centre - n * self.contact.radius, -dn * self.contact.radius);
        }
        signed_distance_to_hull_tangent(com, dcom, &mut pts)
    }
}
