//! The bodies' reference orientations: each body's rotation is `A = R0 A(theta)`, Cardan 1-2-3
//! angles `theta` relative to a reference orientation `R0` (the identity until the first
//! re-basing). When a body's angles near the Cardan singularity (`|theta2| > 45 deg`, or
//! `|theta1|`, `|theta3|` beyond pi), its reference becomes its current orientation and its
//! angles zero, between two steps (`DaeModel::recoordinate`). The paper's formulation (Cardan
//! angles, `B = A^T K` in the mass matrix and the floating-frame inertia) holds unchanged in
//! every chart; only the rotation matrix and `K` gain the factor `R0`. A body never re-based
//! is evaluated exactly as before (no product with an identity).
use super::*;
use touchdown_core::integrator::StepState;
use touchdown_core::math::{needs_rebase, rebase_cardan, M3, V3};

/// Reference orientations of the bodies' angle coordinates (part of the lander's state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyFrames {
    /// Body `b` has been re-based: its angles are relative to `base[b]` (else to G's axes).
    pub based: [bool; BODIES],
    /// The reference orientations (identity while `based[b]` is false).
    pub base: [M3; BODIES],
    /// Re-basings so far (all bodies).
    pub switches: u64,
}

impl Default for BodyFrames {
    fn default() -> Self {
        BodyFrames { based: [false; BODIES], base: [M3::identity(); BODIES], switches: 0 }
    }
}

impl BodyFrames {
    /// Check a state read from outside (a deserialized image): finite rotation matrices,
    /// identities where not based.
    pub fn validate(&self) -> Result<(), String> {
        for b in 0..BODIES {
            let r = &self.base[b];
            if r.iter().any(|x| !x.is_finite()) {
                return Err(format!("reference orientation of body {b} is not finite"));
            }
            if (r.transpose() * r - M3::identity()).norm() > 1e-9 || r.determinant() < 0.0 {
                return Err(format!("reference orientation of body {b} is not a rotation"));
            }
            if !self.based[b] && *r != M3::identity() {
                return Err(format!("body {b} is not re-based but has a reference orientation"));
            }
        }
        Ok(())
    }
}

impl Lander {
    /// The bodies' reference orientations.
    pub fn frames(&self) -> &BodyFrames {
        &self.st.frames
    }

    /// Kinematics of body `b` from its coordinates and velocities (its first six entries).
    #[inline]
    pub(super) fn body_kin(&self, b: usize, q: &[f64], v: &[f64]) -> BodyKin {
        if self.st.frames.based[b] {
            BodyKin::with_base(q, v, &self.st.frames.base[b])
        } else {
            BodyKin::new(q, v)
        }
    }

    /// The angle coordinates of body `b` at the global `rotation`, for the initial state: its
    /// Cardan angles, or, when those would need a re-basing at once, zero angles relative to
    /// `rotation` as the body's new reference orientation.
    pub(super) fn initial_chart(&mut self, b: usize, rotation: &M3) -> V3 {
        let th = touchdown_core::math::cardan_from_matrix(rotation);
        if needs_rebase(&th) {
            self.st.frames.based[b] = true;
            self.st.frames.base[b] = *rotation;
            self.clear_caches();
            V3::zeros()
        } else {
            th
        }
    }

    /// The caches keyed by the coordinates (kinematics, ledger memos) do not know the reference
    /// orientations: clear them when those change.
    pub(super) fn clear_caches(&mut self) {
        self.kin_at.0.clear();
        self.kin_at.1.clear();
        self.ledger_memo.valid = false;
        self.trial_memo.valid = false;
    }

    /// Re-base every body whose angles need it in `s` (see the module docs); true if any was.
    pub(super) fn rebase_bodies(&mut self, s: &mut StepState) -> bool {
        let mut any = false;
        for b in 0..BODIES {
            let o = self.off[b] + 3;
            let th = V3::new(s.q[o], s.q[o + 1], s.q[o + 2]);
            if !needs_rebase(&th) {
                continue;
            }
            let thd = V3::new(s.v[o], s.v[o + 1], s.v[o + 2]);
            let f = &mut self.st.frames;
            let rb = rebase_cardan(&f.base[b], &th, &thd);
            let qdd = rb.accel(&V3::new(s.qdd[o], s.qdd[o + 1], s.qdd[o + 2]));
            let a = rb.accel(&V3::new(s.a[o], s.a[o + 1], s.a[o + 2]));
            for c in 0..3 {
                s.q[o + c] = 0.0;
                s.v[o + c] = rb.thd[c];
                s.qdd[o + c] = qdd[c];
                s.a[o + c] = a[c];
            }
            f.base[b] = rb.base;
            f.based[b] = true;
            f.switches += 1;
            any = true;
        }
        if any {
            self.clear_caches();
        }
        any
    }
}
