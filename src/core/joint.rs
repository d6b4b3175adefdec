//! Joint constraints with analytic Jacobians and acceleration right-hand sides (paper eqs. 14-16).
//!
//! Every joint is a set of scalar equations of three primitive kinds between bodies `i` and `j`
//! (body-frame vectors are constant for rigid bodies):
//! - `Point`: one global component `e_k . (p_i - p_j)` of a point coincidence;
//! - `Perp`: `(A_i a) . (A_j b) = 0`, two directions kept perpendicular;
//! - `Offset`: `(A_i f) . (p_j - p_i) = 0`, a point kept on a plane/line of body `i`.
//! A revolute joint is 3 `Point` + 2 `Perp` rows, a cylindrical joint 2 `Offset` + 2 `Perp` rows.
//! For each row: value `Phi`, Jacobian rows w.r.t. `q_i` and `q_j`, and
//! `gamma = -(Phi_q q_dot)_q q_dot` (so that `Phi_q q_ddot = gamma`).
use crate::core::body::BodyKin;
use crate::core::math::V3;
use nalgebra::RowVector6;

/// One scalar constraint equation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Row {
    /// `e_axis . (p_i(ui) - p_j(uj))`.
    Point { axis: usize, ui: V3, uj: V3 },
    /// `(A_i a) . (A_j b)`.
    Perp { a: V3, b: V3 },
    /// `(A_i f) . (p_j(uj) - p_i(ui))`.
    Offset { f: V3, ui: V3, uj: V3 },
}

/// Value, Jacobians and gamma of one row.
#[derive(Clone, Copy, Debug)]
pub struct RowEval {
    pub phi: f64,
    pub ji: RowVector6<f64>,
    pub jj: RowVector6<f64>,
    pub gamma: f64,
}

#[inline]
fn e(axis: usize) -> V3 {
    let mut v = V3::zeros();
    v[axis] = 1.0;
    v
}

impl Row {
    /// Evaluate at the kinematic state of bodies i and j. `with_gamma` = false skips gamma.
    pub fn eval(&self, ki: &BodyKin, kj: &BodyKin, with_gamma: bool) -> RowEval {
        let mut ji = RowVector6::zeros();
        let mut jj = RowVector6::zeros();
        let set_rot = |j: &mut RowVector6<f64>, r: V3, s: f64| {
            j[3] += s * r.x;
            j[4] += s * r.y;
            j[5] += s * r.z;
        };
        match *self {
            Row::Point { axis, ui, uj } => {
                let n = e(axis);
                let pi = ki.point(&ui);
                let pj = kj.point(&uj);
                ji[axis] = 1.0;
                jj[axis] = -1.0;
                set_rot(&mut ji, ki.rot_row(&n, &ui), 1.0);
                set_rot(&mut jj, kj.rot_row(&n, &uj), -1.0);
                let gamma = if with_gamma { -(ki.zeta(&ui) - kj.zeta(&uj))[axis] } else { 0.0 };
                RowEval { phi: (pi - pj)[axis], ji, jj, gamma }
            }
            Row::Perp { a, b } => {
                let ag = ki.a * a;
                let bg = kj.a * b;
                set_rot(&mut ji, ki.rot_row(&bg, &a), 1.0);
                set_rot(&mut jj, kj.rot_row(&ag, &b), 1.0);
                let gamma = if with_gamma {
                    -(ki.zeta(&a).dot(&bg) + 2.0 * ki.vector_rate(&a).dot(&kj.vector_rate(&b)) + ag.dot(&kj.zeta(&b)))
                } else {
                    0.0
                };
                RowEval { phi: ag.dot(&bg), ji, jj, gamma }
            }
            Row::Offset { f, ui, uj } => {
                let fg = ki.a * f;
                let d = kj.point(&uj) - ki.point(&ui);
                for c in 0..3 {
                    ji[c] = -fg[c];
                    jj[c] = fg[c];
                }
                set_rot(&mut ji, ki.rot_row(&fg, &ui), -1.0);
                set_rot(&mut ji, ki.rot_row(&d, &f), 1.0);
                set_rot(&mut jj, kj.rot_row(&fg, &uj), 1.0);
                let gamma = if with_gamma {
                    let dd = kj.point_vel(&uj) - ki.point_vel(&ui);
                    -(ki.zeta(&f).dot(&d) + 2.0 * ki.vector_rate(&f).dot(&dd) + fg.dot(&(kj.zeta(&uj) - ki.zeta(&ui))))
                } else {
                    0.0
                };
                RowEval { phi: fg.dot(&d), ji, jj, gamma }
            }
        }
    }
}

/// The kind of a joint (for reporting).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Cylindrical,
    /// A cylindrical joint reduced by hand to its two in-plane equations (planar loops only).
    PlanarCylindrical,
}

/// A joint between bodies `bi` and `bj`: a list of rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub bi: usize,
    pub bj: usize,
    pub rows: Vec<Row>,
}

/// Two unit vectors completing `t` to a right-handed orthonormal triad.
pub fn perpendiculars(t: &V3) -> (V3, V3) {
    let t = t.normalize();
    let helper = if t.x.abs() < 0.9 { V3::x() } else { V3::y() };
    let f = t.cross(&helper).normalize();
    let g = t.cross(&f);
    (f, g)
}

impl Joint {
    /// Revolute joint at global point `p` with axis `axis`, defined in a configuration where body
    /// `i` has origin `ri0` and body `j` origin `rj0`, both with identity orientation.
    pub fn revolute(name: &str, bi: usize, bj: usize, p: V3, axis: V3, ri0: V3, rj0: V3) -> Joint {
        let ui = p - ri0;
        let uj = p - rj0;
        let (f, g) = perpendiculars(&axis);
        let t = axis.normalize();
        let rows = vec![
            Row::Point { axis: 0, ui, uj },
            Row::Point { axis: 1, ui, uj },
            Row::Point { axis: 2, ui, uj },
            Row::Perp { a: t, b: f },
            Row::Perp { a: t, b: g },
        ];
        Joint { name: name.into(), kind: JointKind::Revolute, bi, bj, rows }
    }

    /// Cylindrical joint: body `j`'s point `pj` stays on body `i`'s line through `pi` along `axis`,
    /// and the bodies' axes stay parallel (reference configuration as for `revolute`).
    pub fn cylindrical(name: &str, bi: usize, bj: usize, pi: V3, pj: V3, axis: V3, ri0: V3, rj0: V3) -> Joint {
        let (f, g) = perpendiculars(&axis);
        let u = axis.normalize();
        let rows = vec![
            Row::Offset { f, ui: pi - ri0, uj: pj - rj0 },
            Row::Offset { f: g, ui: pi - ri0, uj: pj - rj0 },
            Row::Perp { a: f, b: u },
            Row::Perp { a: g, b: u },
        ];
        Joint { name: name.into(), kind: JointKind::Cylindrical, bi, bj, rows }
    }

    /// Cylindrical joint of a planar loop with hinge axes along `normal`, reduced by hand to its two
    /// in-plane equations (the in-plane perpendicular offset and the in-plane angle); the two
    /// out-of-plane equations are implied by the loop's revolutes.
    pub fn planar_cylindrical(
        name: &str,
        bi: usize,
        bj: usize,
        pi: V3,
        pj: V3,
        axis: V3,
        normal: V3,
        ri0: V3,
        rj0: V3,
    ) -> Joint {
        let u = axis.normalize();
        let g = normal.normalize().cross(&u).normalize(); // in-plane, perpendicular to the axis
        let rows = vec![Row::Offset { f: g, ui: pi - ri0, uj: pj - rj0 }, Row::Perp { a: g, b: u }];
        Joint { name: name.into(), kind: JointKind::PlanarCylindrical, bi, bj, rows }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kin(q: &[f64; 6], v: &[f64; 6]) -> BodyKin {
        BodyKin::new(q, v)
    }

    /// Jacobians vs finite differences, gamma vs the second time derivative along q(t) = q + v t.
    #[test]
    fn rows_match_finite_differences() {
        let qi = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8];
        let qj = [-0.3, 0.5, 0.1, -0.2, 0.1, 0.4];
        let vi = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4];
        let vj = [-0.2, 0.4, 0.6, -0.5, 0.3, 0.9];
        let rows = [
            Row::Point { axis: 1, ui: V3::new(0.3, -0.5, 0.8), uj: V3::new(-0.2, 0.1, 0.4) },
            Row::Perp { a: V3::new(0.0, 0.6, 0.8), b: V3::new(1.0, 0.0, 0.0) },
            Row::Offset { f: V3::new(0.6, 0.0, 0.8), ui: V3::new(0.3, -0.5, 0.8), uj: V3::new(-0.2, 0.1, 0.4) },
        ];
        let h = 1e-6;
        for row in rows {
            let ev = row.eval(&kin(&qi, &vi), &kin(&qj, &vj), true);
            for c in 0..6 {
                let (mut qp, mut qm) = (qi, qi);
                qp[c] += h;
                qm[c] -= h;
                let d = (row.eval(&kin(&qp, &vi), &kin(&qj, &vj), false).phi
                    - row.eval(&kin(&qm, &vi), &kin(&qj, &vj), false).phi)
                    / (2.0 * h);
                assert!((d - ev.ji[c]).abs() < 1e-8, "{row:?} ji[{c}]");
                let (mut qp, mut qm) = (qj, qj);
                qp[c] += h;
                qm[c] -= h;
                let d = (row.eval(&kin(&qi, &vi), &kin(&qp, &vj), false).phi
                    - row.eval(&kin(&qi, &vi), &kin(&qm, &vj), false).phi)
                    / (2.0 * h);
                assert!((d - ev.jj[c]).abs() < 1e-8, "{row:?} jj[{c}]");
            }
            // Second derivative of phi along the straight path (q_ddot = 0) equals -gamma.
            let hs = 1e-4;
            let phi_at = |s: f64| {
                let a: [f64; 6] = std::array::from_fn(|k| qi[k] + vi[k] * s);
                let b: [f64; 6] = std::array::from_fn(|k| qj[k] + vj[k] * s);
                row.eval(&kin(&a, &vi), &kin(&b, &vj), false).phi
            };
            let d2 = (phi_at(hs) - 2.0 * phi_at(0.0) + phi_at(-hs)) / (hs * hs);
            assert!((d2 + ev.gamma).abs() < 1e-5, "{row:?}: {d2} vs {}", -ev.gamma);
        }
    }

    #[test]
    fn revolute_allows_only_rotation_about_its_axis() {
        let p = V3::new(1.0, 0.0, 0.5);
        let t = V3::new(0.0, 1.0, 0.0);
        let j = Joint::revolute("r", 0, 1, p, t, V3::zeros(), V3::new(1.0, 0.0, 0.0));
        // Body 1 rotated about y through p: all rows vanish.
        let ang = 0.3;
        let rot = crate::core::math::rot_y(ang);
        let rj = p + rot * (V3::new(1.0, 0.0, 0.0) - p);
        let qi = [0.0; 6];
        let qj = [rj.x, rj.y, rj.z, 0.0, ang, 0.0];
        for row in &j.rows {
            let ev = row.eval(&kin(&qi, &[0.0; 6]), &kin(&qj, &[0.0; 6]), false);
            assert!(ev.phi.abs() < 1e-14, "{row:?} {}", ev.phi);
        }
        // Rotated about x instead: the orientation rows see it.
        let qj = [1.0, 0.0, 0.0, 0.1, 0.0, 0.0];
        let worst = j
            .rows
            .iter()
            .map(|r| r.eval(&kin(&qi, &[0.0; 6]), &kin(&qj, &[0.0; 6]), false).phi.abs())
            .fold(0.0, f64::max);
        assert!(worst > 0.05);
    }
}
