//! The stability margin: the CoM's distance to the footprint's edge.
use touchdown_core::fmath;
use super::*;
use touchdown_core::math::V3;

/// Signed distance from `p` to the boundary of the convex hull of `pts` (positive inside).
pub fn signed_distance_to_hull(p: (f64, f64), pts: &mut [(f64, f64)]) -> f64 {
    // Sort by angle about the centroid (4 points: the hull of a leg pattern).
    let n = pts.len() as f64;
    let cx = pts.iter().map(|q| q.0).sum::<f64>() / n;
    let cy = pts.iter().map(|q| q.1).sum::<f64>() / n;
    pts.sort_by(|a, b| fmath::atan2(a.1 - cy, a.0 - cx).total_cmp(&fmath::atan2(b.1 - cy, b.0 - cx)));
    // Drop points that are not hull vertices (reflex).
    let m = pts.len();
    let mut hull: [(f64, f64); LEGS] = [(0.0, 0.0); LEGS];
    let mut hn = 0;
    for i in 0..m {
        let a = pts[(i + m - 1) % m];
        let b = pts[i];
        let c = pts[(i + 1) % m];
        let cross = (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0);
        if cross > 0.0 && hn < LEGS {
            hull[hn] = b;
            hn += 1;
        }
    }
    if hn < 3 {
        return f64::NEG_INFINITY;
    }
    let mut dmin = f64::INFINITY;
    let mut inside = true;
    for i in 0..hn {
        let a = hull[i];
        let b = hull[(i + 1) % hn];
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = (ex * ex + ey * ey).sqrt();
        // Signed distance to the edge's line, positive on the inner (left) side.
        let d = (ex * (p.1 - a.1) - ey * (p.0 - a.0)) / len;
        if d < 0.0 {
            inside = false;
        }
        dmin = dmin.min(d.abs());
    }
    if inside {
        dmin
    } else {
        // Outside: distance to the polygon (the nearest edge segment).
        let mut best = f64::INFINITY;
        for i in 0..hn {
            let a = hull[i];
            let b = hull[(i + 1) % hn];
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * ex + (p.1 - a.1) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
            let (dx, dy) = (p.0 - a.0 - t * ex, p.1 - a.1 - t * ey);
            best = best.min((dx * dx + dy * dy).sqrt());
        }
        -best
    }
}

impl Lander {
    /// Stability margin (interface.md) at time `t`.
    pub fn stability_margin(&self, t: f64) -> f64 {
        let (o, n) = self.st.deck.plane(t);
        let down = V3::new(0.0, 0.0, -1.0);
        // Project x along gravity onto the deck plane, then express in 2-D deck coordinates.
        let e1 = {
            let h = if n.x.abs() < 0.9 { V3::x() } else { V3::y() };
            (h - n * h.dot(&n)).normalize()
        };
        let e2 = n.cross(&e1);
        let proj = |x: V3| {
            let s = (o - x).dot(&n) / down.dot(&n);
            let p = x + down * s - o;
            (p.dot(&e1), p.dot(&e2))
        };
        let com = proj(self.vehicle_com());
        let mut pts = [(0.0, 0.0); LEGS];
        for (k, p) in pts.iter_mut().enumerate() {
            let leg = &self.legs[k];
            let centre = self.kin[leg.bodies[2]].point(&self.deformed(leg.bodies[2], leg.c_slot, &leg.c_aux).0);
            *p = proj(centre - n * self.contact.radius);
        }
        signed_distance_to_hull(com, &mut pts)
    }
}
