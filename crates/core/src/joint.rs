//! Joint constraints with analytic Jacobians and acceleration right-hand sides (paper eqs. 14-16).
//!
//! Every joint is a set of scalar equations of three primitive kinds between bodies `i` and `j`
//! (body-frame vectors are constant for rigid bodies):
//! - `Point`: one global component `e_k . (p_i - p_j)` of a point coincidence;
//! - `Perp`: `(A_i a) . (A_j b) = 0`, two directions kept perpendicular;
//! - `Offset`: `(A_i f) . (p_j - p_i) = 0`, a point kept on a plane/line of body `i`.
//!
//! A revolute joint is 3 `Point` + 2 `Perp` rows, a cylindrical joint 2 `Offset` + 2 `Perp` rows.
//! For each row: value `Phi`, Jacobian rows w.r.t. `q_i` and `q_j`, and
//! `gamma = -(Phi_q q_dot)_q q_dot` (so that `Phi_q q_ddot = gamma`).
use crate::body::{BodyKin, ModalCoords, ModalVec, MAX_MODES};
use crate::math::V3;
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
                let gamma = if with_gamma { -(ki.zeta(&a).dot(&bg) + 2.0 * ki.vector_rate(&a).dot(&kj.vector_rate(&b)) + ag.dot(&kj.zeta(&b))) } else { 0.0 };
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

/// Slot value of [`RowModes`]: the vector is body-fixed (rigid).
pub const RIGID_SLOT: u16 = u16::MAX;

/// Which of a row's body-frame vectors move with the deformation: indices into a table of
/// [`ModalVec`] (or [`RIGID_SLOT`]). `Point`: `i[0]` = ui, `j` = uj; `Perp`: `i[0]` = a, `j` = b;
/// `Offset`: `i[0]` = f, `i[1]` = ui, `j` = uj.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowModes {
    /// Slots of body i's vectors.
    pub i: [u16; 2],
    /// Slot of body j's vector.
    pub j: u16,
}

impl RowModes {
    /// All vectors body-fixed.
    pub const RIGID: RowModes = RowModes { i: [RIGID_SLOT; 2], j: RIGID_SLOT };
    /// True when no vector of the row deforms.
    pub fn is_rigid(&self) -> bool {
        *self == Self::RIGID
    }
}

/// A row evaluated on flexible bodies: the rigid-coordinate part plus the Jacobians w.r.t. the
/// modal coordinates of bodies i and j (first N_i, N_j entries).
#[derive(Clone, Copy, Debug)]
pub struct FlexRowEval {
    /// Value, rigid-coordinate Jacobians and gamma.
    pub ev: RowEval,
    /// Jacobian w.r.t. body i's modal coordinates.
    pub mi: [f64; MAX_MODES],
    /// Jacobian w.r.t. body j's modal coordinates.
    pub mj: [f64; MAX_MODES],
}

impl FlexRowEval {
    /// All zero.
    pub fn zero() -> Self {
        FlexRowEval { ev: RowEval { phi: 0.0, ji: RowVector6::zeros(), jj: RowVector6::zeros(), gamma: 0.0 }, mi: [0.0; MAX_MODES], mj: [0.0; MAX_MODES] }
    }
}

/// A vector of a row at the current state: deformed body-frame value, its body-frame rate, and
/// its modal columns.
struct DefVec<'a> {
    v: V3,
    vd: V3,
    cols: Option<&'a ModalVec>,
}

fn def_vec<'a>(slot: u16, v0: V3, m: &ModalCoords, table: &'a [ModalVec], offsets: Option<&[(V3, V3)]>) -> DefVec<'a> {
    if slot == RIGID_SLOT {
        DefVec { v: v0, vd: V3::zeros(), cols: None }
    } else {
        let mv = &table[slot as usize];
        let (d, dd) = match offsets {
            Some(o) => o[slot as usize],
            None => mv.offset(m),
        };
        DefVec { v: v0 + d, vd: dd, cols: Some(mv) }
    }
}

/// `out[k] += s * (A^T n) . cols_k`: derivative of `n . A v(a)` w.r.t. the modal coordinates.
fn add_modal(out: &mut [f64; MAX_MODES], k: &BodyKin, n: &V3, dv: &DefVec, s: f64) {
    if let Some(mv) = dv.cols {
        let nb = k.a.transpose() * n;
        for c in 0..mv.n {
            out[c] += s * nb.dot(&mv.cols[c]);
        }
    }
}

impl Row {
    /// Evaluate at deformed points/directions (paper eqs. 11-12): a point `r + A (u0 + Phi a)`,
    /// a direction `A (v0 + (Psi a) x v0)` (the table's columns), with the Jacobians w.r.t. the
    /// modal coordinates. A row with no deforming vector is exactly [`Row::eval`].
    #[allow(clippy::too_many_arguments)]
    pub fn eval_flex(
        &self,
        modes: &RowModes,
        ki: &BodyKin,
        mi: &ModalCoords,
        kj: &BodyKin,
        mj: &ModalCoords,
        table: &[ModalVec],
        with_gamma: bool,
    ) -> FlexRowEval {
        let zero = RowEval { phi: 0.0, ji: RowVector6::zeros(), jj: RowVector6::zeros(), gamma: 0.0 };
        let mut out = FlexRowEval { ev: zero, mi: [0.0; MAX_MODES], mj: [0.0; MAX_MODES] };
        self.eval_flex_into(modes, ki, mi, kj, mj, table, with_gamma, &mut out);
        out
    }

    /// As [`eval_flex`](Self::eval_flex), into a reused `out`: only the first `mi.n` / `mj.n`
    /// modal entries are written (the rest keep what they held; callers read only those).
    #[allow(clippy::too_many_arguments)]
    pub fn eval_flex_into(
        &self,
        modes: &RowModes,
        ki: &BodyKin,
        mi: &ModalCoords,
        kj: &BodyKin,
        mj: &ModalCoords,
        table: &[ModalVec],
        with_gamma: bool,
        out: &mut FlexRowEval,
    ) {
        self.eval_flex_impl(modes, ki, mi, kj, mj, table, None, with_gamma, out)
    }

    /// As [`eval_flex_into`](Self::eval_flex_into), with every table vector's deformation
    /// `offsets[slot] = table[slot].offset(m)` of its body already computed (once per state for
    /// all rows sharing the vector): the same numbers.
    #[allow(clippy::too_many_arguments)]
    pub fn eval_flex_offsets_into(
        &self,
        modes: &RowModes,
        ki: &BodyKin,
        mi: &ModalCoords,
        kj: &BodyKin,
        mj: &ModalCoords,
        table: &[ModalVec],
        offsets: &[(V3, V3)],
        with_gamma: bool,
        out: &mut FlexRowEval,
    ) {
        self.eval_flex_impl(modes, ki, mi, kj, mj, table, Some(offsets), with_gamma, out)
    }

    #[allow(clippy::too_many_arguments)]
    fn eval_flex_impl(
        &self,
        modes: &RowModes,
        ki: &BodyKin,
        mi: &ModalCoords,
        kj: &BodyKin,
        mj: &ModalCoords,
        table: &[ModalVec],
        offsets: Option<&[(V3, V3)]>,
        with_gamma: bool,
        out: &mut FlexRowEval,
    ) {
        out.mi[..mi.n].fill(0.0);
        out.mj[..mj.n].fill(0.0);
        if modes.is_rigid() {
            out.ev = self.eval(ki, kj, with_gamma);
            return;
        }
        let mut ji = RowVector6::zeros();
        let mut jj = RowVector6::zeros();
        let set_rot = |j: &mut RowVector6<f64>, r: V3, s: f64| {
            j[3] += s * r.x;
            j[4] += s * r.y;
            j[5] += s * r.z;
        };
        let ev = match *self {
            Row::Point { axis, ui, uj } => {
                let n = e(axis);
                let di = def_vec(modes.i[0], ui, mi, table, offsets);
                let dj = def_vec(modes.j, uj, mj, table, offsets);
                let pi = ki.point(&di.v);
                let pj = kj.point(&dj.v);
                ji[axis] = 1.0;
                jj[axis] = -1.0;
                set_rot(&mut ji, ki.rot_row(&n, &di.v), 1.0);
                set_rot(&mut jj, kj.rot_row(&n, &dj.v), -1.0);
                add_modal(&mut out.mi, ki, &n, &di, 1.0);
                add_modal(&mut out.mj, kj, &n, &dj, -1.0);
                let gamma = if with_gamma { -(ki.zeta_def(&di.v, &di.vd) - kj.zeta_def(&dj.v, &dj.vd))[axis] } else { 0.0 };
                RowEval { phi: (pi - pj)[axis], ji, jj, gamma }
            }
            Row::Perp { a, b } => {
                let da = def_vec(modes.i[0], a, mi, table, offsets);
                let db = def_vec(modes.j, b, mj, table, offsets);
                let ag = ki.a * da.v;
                let bg = kj.a * db.v;
                set_rot(&mut ji, ki.rot_row(&bg, &da.v), 1.0);
                set_rot(&mut jj, kj.rot_row(&ag, &db.v), 1.0);
                add_modal(&mut out.mi, ki, &bg, &da, 1.0);
                add_modal(&mut out.mj, kj, &ag, &db, 1.0);
                let gamma = if with_gamma {
                    -(ki.zeta_def(&da.v, &da.vd).dot(&bg)
                        + 2.0 * ki.vector_rate_def(&da.v, &da.vd).dot(&kj.vector_rate_def(&db.v, &db.vd))
                        + ag.dot(&kj.zeta_def(&db.v, &db.vd)))
                } else {
                    0.0
                };
                RowEval { phi: ag.dot(&bg), ji, jj, gamma }
            }
            Row::Offset { f, ui, uj } => {
                let df = def_vec(modes.i[0], f, mi, table, offsets);
                let di = def_vec(modes.i[1], ui, mi, table, offsets);
                let dj = def_vec(modes.j, uj, mj, table, offsets);
                let fg = ki.a * df.v;
                let d = kj.point(&dj.v) - ki.point(&di.v);
                for c in 0..3 {
                    ji[c] = -fg[c];
                    jj[c] = fg[c];
                }
                set_rot(&mut ji, ki.rot_row(&fg, &di.v), -1.0);
                set_rot(&mut ji, ki.rot_row(&d, &df.v), 1.0);
                set_rot(&mut jj, kj.rot_row(&fg, &dj.v), 1.0);
                add_modal(&mut out.mi, ki, &d, &df, 1.0);
                add_modal(&mut out.mi, ki, &fg, &di, -1.0);
                add_modal(&mut out.mj, kj, &fg, &dj, 1.0);
                let gamma = if with_gamma {
                    let dd = kj.point_vel_def(&dj.v, &dj.vd) - ki.point_vel_def(&di.v, &di.vd);
                    -(ki.zeta_def(&df.v, &df.vd).dot(&d)
                        + 2.0 * ki.vector_rate_def(&df.v, &df.vd).dot(&dd)
                        + fg.dot(&(kj.zeta_def(&dj.v, &dj.vd) - ki.zeta_def(&di.v, &di.vd))))
                } else {
                    0.0
                };
                RowEval { phi: fg.dot(&d), ji, jj, gamma }
            }
        };
        out.ev = ev;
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
    pub fn planar_cylindrical(name: &str, bi: usize, bj: usize, pi: V3, pj: V3, axis: V3, normal: V3, ri0: V3, rj0: V3) -> Joint {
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
                let d = (row.eval(&kin(&qp, &vi), &kin(&qj, &vj), false).phi - row.eval(&kin(&qm, &vi), &kin(&qj, &vj), false).phi) / (2.0 * h);
                assert!((d - ev.ji[c]).abs() < 1e-8, "{row:?} ji[{c}]");
                let (mut qp, mut qm) = (qj, qj);
                qp[c] += h;
                qm[c] -= h;
                let d = (row.eval(&kin(&qi, &vi), &kin(&qp, &vj), false).phi - row.eval(&kin(&qi, &vi), &kin(&qm, &vj), false).phi) / (2.0 * h);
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
        let rot = crate::math::rot_y(ang);
        let rj = p + rot * (V3::new(1.0, 0.0, 0.0) - p);
        let qi = [0.0; 6];
        let qj = [rj.x, rj.y, rj.z, 0.0, ang, 0.0];
        for row in &j.rows {
            let ev = row.eval(&kin(&qi, &[0.0; 6]), &kin(&qj, &[0.0; 6]), false);
            assert!(ev.phi.abs() < 1e-14, "{row:?} {}", ev.phi);
        }
        // Rotated about x instead: the orientation rows see it.
        let qj = [1.0, 0.0, 0.0, 0.1, 0.0, 0.0];
        let worst = j.rows.iter().map(|r| r.eval(&kin(&qi, &[0.0; 6]), &kin(&qj, &[0.0; 6]), false).phi.abs()).fold(0.0, f64::max);
        assert!(worst > 0.05);
    }

    /// Flexible rows: Jacobians w.r.t. (q, a) vs finite differences; gamma vs the second
    /// derivative along the straight path in (q, a).
    #[test]
    fn flexible_rows_match_finite_differences() {
        let qi = [0.1, 0.2, 0.3, 0.3, -0.4, 0.8, 0.04, -0.03];
        let qj = [-0.3, 0.5, 0.1, -0.2, 0.1, 0.4, -0.05, 0.02];
        let vi = [0.5, -0.3, 0.2, 0.7, -1.1, 0.4, 0.8, -1.2];
        let vj = [-0.2, 0.4, 0.6, -0.5, 0.3, 0.9, 1.1, 0.7];
        let mk = |a: V3, b: V3| {
            let mut m = ModalVec { n: 2, cols: [V3::zeros(); MAX_MODES] };
            m.cols[0] = a;
            m.cols[1] = b;
            m
        };
        let table = [
            mk(V3::new(0.2, -0.1, 0.3), V3::new(-0.4, 0.25, 0.1)),
            mk(V3::new(-0.15, 0.3, 0.05), V3::new(0.1, 0.2, -0.3)),
            mk(V3::new(0.3, 0.1, -0.2), V3::new(0.05, -0.35, 0.2)),
        ];
        let rows = [
            (Row::Point { axis: 1, ui: V3::new(0.3, -0.5, 0.8), uj: V3::new(-0.2, 0.1, 0.4) }, RowModes { i: [0, RIGID_SLOT], j: 1 }),
            (Row::Perp { a: V3::new(0.0, 0.6, 0.8), b: V3::new(1.0, 0.0, 0.0) }, RowModes { i: [2, RIGID_SLOT], j: 1 }),
            (Row::Offset { f: V3::new(0.6, 0.0, 0.8), ui: V3::new(0.3, -0.5, 0.8), uj: V3::new(-0.2, 0.1, 0.4) }, RowModes { i: [2, 0], j: 1 }),
        ];
        let ev_at = |row: &Row, m: &RowModes, qi: &[f64], vi: &[f64], qj: &[f64], vj: &[f64], g: bool| {
            row.eval_flex(
                m,
                &BodyKin::new(&qi[..6], &vi[..6]),
                &ModalCoords::new(qi, vi),
                &BodyKin::new(&qj[..6], &vj[..6]),
                &ModalCoords::new(qj, vj),
                &table,
                g,
            )
        };
        let h = 1e-6;
        for (row, m) in rows {
            let ev = ev_at(&row, &m, &qi, &vi, &qj, &vj, true);
            for c in 0..8 {
                let (mut qp, mut qm) = (qi, qi);
                qp[c] += h;
                qm[c] -= h;
                let d = (ev_at(&row, &m, &qp, &vi, &qj, &vj, false).ev.phi - ev_at(&row, &m, &qm, &vi, &qj, &vj, false).ev.phi) / (2.0 * h);
                let an = if c < 6 { ev.ev.ji[c] } else { ev.mi[c - 6] };
                assert!((d - an).abs() < 1e-8, "{row:?} ji[{c}] {an} vs {d}");
                let (mut qp, mut qm) = (qj, qj);
                qp[c] += h;
                qm[c] -= h;
                let d = (ev_at(&row, &m, &qi, &vi, &qp, &vj, false).ev.phi - ev_at(&row, &m, &qi, &vi, &qm, &vj, false).ev.phi) / (2.0 * h);
                let an = if c < 6 { ev.ev.jj[c] } else { ev.mj[c - 6] };
                assert!((d - an).abs() < 1e-8, "{row:?} jj[{c}] {an} vs {d}");
            }
            let hs = 1e-4;
            let phi_at = |s: f64| {
                let a: [f64; 8] = std::array::from_fn(|k| qi[k] + vi[k] * s);
                let b: [f64; 8] = std::array::from_fn(|k| qj[k] + vj[k] * s);
                ev_at(&row, &m, &a, &vi, &b, &vj, false).ev.phi
            };
            let d2 = (phi_at(hs) - 2.0 * phi_at(0.0) + phi_at(-hs)) / (hs * hs);
            assert!((d2 + ev.ev.gamma).abs() < 1e-5, "{row:?}: {d2} vs {}", -ev.ev.gamma);
        }
    }
}
