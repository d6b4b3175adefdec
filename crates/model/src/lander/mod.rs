//! The rigid lander (13 bodies, 10 degrees of freedom) assembled from a [`Vehicle`](crate::vehicle::Vehicle): bodies in
//! reference-point coordinates, the leg joints with their redundant constraints, and the force
//! elements (gravity, hydro-pneumatic spring with end stops, IMPACT contact with regularised
//! Coulomb friction against a moving deck, thrust aftereffect, wind). It implements
//! [`DaeModel`](touchdown_core::integrator::DaeModel) for the generalized-alpha integrator and keeps the energy ledger.
//!
//! Invariants:
//! - body 0 is the cabin; leg `k` owns bodies `1 + 3k` (main strut), `2 + 3k` (spring rod),
//!   `3 + 3k` (auxiliary struts + footpad); each body's reference point is its centre of mass and
//!   its frame is parallel to B in the reference configuration (upright, stroke 0);
//! - the full constraint rows are stored leg by leg; the integrator sees only the independent
//!   rows (`active`), found once by a rank-revealing QR at the reference configuration; the
//!   dependent rows are implied (constant rank: all hinge axes of a leg stay parallel);
//! - the Newton matrix is block-arrow: a leg couples only to itself and to the cabin.

use touchdown_core::body::{BodyKin, FlexInertia, FlexTerms, ModalCoords, ModalVec, RigidInertia};
use touchdown_core::fe::ModalBody;
use touchdown_core::forces::{ContactParams, FrictionParams, ThrustProfile, WindParams};
use touchdown_core::joint::{FlexRowEval, Joint, Row, RowEval, RowModes, RIGID_SLOT};
use touchdown_core::linalg::MinNormProjector;
use touchdown_core::math::V3;
use touchdown_core::spline::Akima;
mod construct;
mod dae;
mod environment;
mod flex;
mod forces;
mod frames;
mod initial;
mod ledger;
mod reactions;
mod sensitivity;
mod stability;

pub use crate::error::ModelError;
pub use crate::leg::Topology;
pub use environment::{Deck, ThrustState, INPUT_ORDERS};
pub use flex::{flex_inertia, flexible_parts, full_modal_parts, part_models, PartModel, FIXED_INTERFACE_MODES};
pub use forces::{ContactEval, SpringEval};
pub use frames::BodyFrames;
pub use ledger::{Ledger, LedgerAt, StepBooking};
use ledger::{LedgerMemo, STEP_ENERGY_FACTOR};
pub use sensitivity::{ContactTangent, DeckTangent};
pub use stability::{signed_distance_to_hull, signed_distance_to_hull_tangent};

/// Number of legs.
pub const LEGS: usize = 4;

/// Bodies: cabin + 3 per leg.
pub const BODIES: usize = 1 + 3 * LEGS;

/// Per-leg definitions.
#[derive(Clone, Debug)]
pub struct LegDef {
    pub bodies: [usize; 3],
    /// Spring: P on the main strut, Q on the spring rod, axis u on the main strut (body frames).
    pub p_main: V3,
    pub q_rod: V3,
    pub u_main: V3,
    pub g_ref: f64,
    /// Sphere centre in the footpad body's frame.
    pub c_aux: V3,
    /// Indices into `Lander::joints`: for reporting [main (B), aux (A+, A- or A), foot (C)].
    pub joint_b: usize,
    pub joint_aux: Vec<usize>,
    pub joint_c: usize,
    /// Full rows of this leg: `full_rows[row_range]`.
    pub row_range: std::ops::Range<usize>,
    pub n_dependent: usize,
    /// Modal-vector slots (indices into `Lander::mvec`, `RIGID_SLOT` if rigid): spring point P and
    /// axis u on the main strut's lower node, Q on the spring rod's upper node, sphere centre C.
    pub p_slot: u16,
    /// Slot of the spring axis u at P.
    pub u_slot: u16,
    /// Slot of the spring rod's node Q.
    pub q_slot: u16,
    /// Slot of the footpad sphere centre (aux node C).
    pub c_slot: u16,
    /// Start columns of [cabin, main, rod, aux] in the leg's Jacobian block, and its width.
    pub cols: [usize; 4],
    pub ncols: usize,
}

/// One scalar row of the full (redundant) constraint set.
#[derive(Clone, Copy, Debug)]
pub struct FullRow {
    pub joint: usize,
    pub bi: usize,
    pub bj: usize,
    pub row: Row,
    pub leg: usize,
    /// Deforming vectors of the row (flexible bodies).
    pub modes: RowModes,
}

/// Number of cabin-deck contact points: the lowest point of each end cap's rim.
pub const CABIN_CONTACTS: usize = 2;

/// The cabin as a contact cylinder (`vehicle::CabinContact`), in the cabin's body frame.
#[derive(Clone, Copy, Debug)]
pub struct CabinCylinder {
    /// Centres of the bottom and the top end cap (body frame, relative to the cabin CoM), m.
    pub caps: [V3; CABIN_CONTACTS],
    /// Axis (body frame, unit).
    pub axis: V3,
    /// IMPACT law (`radius`: the cylinder's radius).
    pub contact: ContactParams,
    pub friction: FrictionParams,
}

/// The model's restorable state besides the integrator's coordinates: the environment in force
/// (set by the simulation between steps) and the energy ledger (accumulated over the steps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanderState {
    /// The deck: pose at a reference time and twist.
    pub deck: Deck,
    /// Thrust mode, command and cut-off.
    pub thrust: ThrustState,
    /// Wind force in G (applied when the wind is enabled), N.
    pub wind_force: V3,
    /// Impulses, dissipated energy, work, latches.
    pub ledger: Ledger,
    /// The bodies' reference orientations (changed between steps by re-basings).
    pub frames: BodyFrames,
}

/// The lander model.
#[derive(Clone, Debug)]
pub struct Lander {
    gravity: f64,
    inertia: Vec<RigidInertia>,
    joints: Vec<Joint>,
    full_rows: Vec<FullRow>,
    /// Independent rows (indices into `full_rows`), in leg order: the integrator's constraints.
    active: Vec<usize>,
    /// Rows independent in the rigid coordinates (17 per leg; = `active` when rigid).
    rigid_active: Vec<usize>,
    legs: Vec<LegDef>,
    stiffness: Akima,
    damping: Akima,
    s_max: f64,
    ext_stop: (f64, f64),
    bot_stop: (f64, f64),
    contact: ContactParams,
    friction: FrictionParams,
    cabin_cyl: CabinCylinder,
    profile: ThrustProfile,
    wind: WindParams,
    /// Cabin points relative to its CoM (body frame): thrust point (bottom centre), wind point.
    thrust_point: V3,
    wind_point: V3,
    topology: Topology,
    wind_enable: bool,
    /// The environment in force (deck, thrust, wind force) and the energy ledger: the model's
    /// part of the simulation state besides the coordinates.
    st: LanderState,
    /// The `modes` parameter N (0: the rigid model): fixed-interface modes per flexible body on
    /// top of its constraint modes (Craig-Bampton basis), or its lowest modes (`lowest`); the
    /// bodies' modal coordinates are `off`'s slices.
    modes: usize,
    /// Coordinate offsets: body `b` owns `q[off[b]..off[b + 1]]` (`[r, theta, a]`).
    off: Vec<usize>,
    /// Flexible-body data per body (`None`: rigid).
    flex: Vec<Option<FlexInertia>>,
    /// Modal vectors of the joint/force points (rows' and legs' slots index into it).
    mvec: Vec<ModalVec>,
    /// The body whose modal coordinates move each modal vector.
    mvec_body: Vec<usize>,
    /// Each modal vector's deformation `sum cols_j a_j` and its rate at the current state.
    moff: Vec<(V3, V3)>,
    /// Modal data of the three flexible parts (leg 1 frame), when flexible: main, rod, aux.
    modal_parts: Vec<ModalBody>,
    // Workspaces.
    kin: Vec<BodyKin>,
    /// The `(q, v)` that `kin` and `mc` were computed from (bit patterns), so that repeated
    /// updates at the same state (Newton's constraint check, the step and energy tests, events,
    /// the ledger) skip the recomputation.
    kin_at: (Vec<u64>, Vec<u64>),
    mc: Vec<ModalCoords>,
    /// The flexible bodies' deformation-dependent inertia at the current state (computed with
    /// `kin` and `mc`).
    fterms: Vec<FlexTerms>,
    /// Whether `fterms` belong to the state of `kin` and `mc`.
    terms_ok: bool,
    mbuf: Vec<f64>,
    projectors: Vec<MinNormProjector>,
    jleg: Vec<f64>,
    lam_leg: Vec<f64>,
    ledger_memo: LedgerMemo,
    /// The ledger terms of the last trial state the step error test evaluated.
    trial_memo: LedgerMemo,
    /// Whether `step_error` applies the energy step test (default on; off only to test the
    /// ledger against an integration that does not control it, issue 13).
    energy_step_test: bool,
}

impl Lander {
    /// Switch the energy step test (`DaeModel::step_error`: a step whose ledger residual exceeds
    /// `3 tol E` is retaken) on or off. On by default. Off, the ledger's residual is no longer
    /// error-controlled, so it measures the integration's energy error (tests of the ledger).
    pub fn set_energy_step_test(&mut self, on: bool) {
        self.energy_step_test = on;
    }

    /// Total number of dependent constraint rows found (28 for the paper's topology).
    pub fn dependent_rows(&self) -> usize {
        self.legs.iter().map(|l| l.n_dependent).sum()
    }

    /// Local start column of body `b` in a leg's Jacobian block [cabin, main, rod, aux].
    fn leg_col(leg: &LegDef, b: usize) -> usize {
        if b == 0 {
            0
        } else {
            leg.cols[1 + leg.bodies.iter().position(|&x| x == b).expect("body of this leg")]
        }
    }

    /// The modal data of body `b` (legs' bodies are main strut, spring rod, auxiliary part in
    /// turn), `None` for the cabin and the rigid model.
    pub fn flex_part_of(&self, b: usize) -> Option<&ModalBody> {
        if b == 0 || self.modal_parts.is_empty() {
            None
        } else {
            self.modal_parts.get((b - 1) % 3)
        }
    }

    /// Evaluate a full row at the current kinematics (deformed vectors on flexible bodies).
    #[inline]
    pub fn row_eval(&self, fr: &FullRow, with_gamma: bool) -> FlexRowEval {
        let mut out = FlexRowEval::zero();
        self.row_eval_into(fr, with_gamma, &mut out);
        out
    }

    /// [`row_eval`](Self::row_eval) into a reused `out` (only the bodies' first `n` modal entries
    /// are written).
    fn row_eval_into(&self, fr: &FullRow, with_gamma: bool, out: &mut FlexRowEval) {
        fr.row.eval_flex_offsets_into(&fr.modes, &self.kin[fr.bi], &self.mc[fr.bi], &self.kin[fr.bj], &self.mc[fr.bj], &self.mvec, &self.moff, with_gamma, out)
    }

    fn fill_leg_jacobian(&mut self, k: usize) {
        let leg = &self.legs[k];
        let nr = leg.row_range.len();
        let w = leg.ncols;
        self.jleg.clear();
        self.jleg.resize(nr * w, 0.0);
        for (li, fr) in self.full_rows[leg.row_range.clone()].iter().enumerate() {
            let fe = self.row_eval(fr, false);
            let ev = fe.ev;
            let (ci, cj) = (Self::leg_col(leg, fr.bi), Self::leg_col(leg, fr.bj));
            for c in 0..6 {
                self.jleg[li * w + ci + c] += ev.ji[c];
                self.jleg[li * w + cj + c] += ev.jj[c];
            }
            for c in 0..self.mc[fr.bi].n {
                self.jleg[li * w + ci + 6 + c] += fe.mi[c];
            }
            for c in 0..self.mc[fr.bj].n {
                self.jleg[li * w + cj + 6 + c] += fe.mj[c];
            }
        }
    }

    fn update_kin(&mut self, q: &[f64], v: &[f64]) {
        self.update_kin_with(q, v, true);
    }

    /// Kinematics of every body at `(q, v)`, and with `terms` the flexible bodies' inertia terms
    /// (`fterms`; not needed by the constraints alone, so Newton's constraint check skips them).
    fn update_kin_with(&mut self, q: &[f64], v: &[f64], terms: bool) {
        let same = |a: &[u64], x: &[f64]| a.len() == x.len() && a.iter().zip(x).all(|(b, y)| *b == y.to_bits());
        if same(&self.kin_at.0, q) && same(&self.kin_at.1, v) {
            if terms && !self.terms_ok {
                self.compute_terms();
            }
            return;
        }
        self.kin_at.0.clear();
        self.kin_at.0.extend(q.iter().map(|x| x.to_bits()));
        self.kin_at.1.clear();
        self.kin_at.1.extend(v.iter().map(|x| x.to_bits()));
        for b in 0..BODIES {
            let o = self.off[b];
            self.kin[b] = self.body_kin(b, &q[o..o + 6], &v[o..o + 6]);
            if self.flex[b].is_some() {
                let e = self.off[b + 1];
                self.mc[b].set(&q[o..e], &v[o..e]);
            }
        }
        for (o, (mv, &b)) in self.moff.iter_mut().zip(self.mvec.iter().zip(&self.mvec_body)) {
            *o = mv.offset(&self.mc[b]);
        }
        self.terms_ok = false;
        if terms {
            self.compute_terms();
        }
    }

    fn compute_terms(&mut self) {
        for b in 0..BODIES {
            if let Some(fl) = &self.flex[b] {
                fl.terms(&self.mc[b], &mut self.fterms[b]);
            }
        }
        self.terms_ok = true;
    }

    /// Kinetic energy of flexible body `b` at the current state (the cached terms when computed).
    pub(super) fn flex_kinetic_energy(&self, b: usize, fl: &FlexInertia) -> f64 {
        if self.terms_ok {
            fl.kinetic_energy_with(&self.kin[b], &self.mc[b], &self.fterms[b])
        } else {
            fl.kinetic_energy(&self.kin[b], &self.mc[b])
        }
    }

    /// Deformed body-frame vector `v0` (slot into `mvec`) of body `b` and its body-frame rate.
    #[inline]
    fn deformed(&self, b: usize, slot: u16, v0: &V3) -> (V3, V3) {
        if slot == RIGID_SLOT {
            (*v0, V3::zeros())
        } else {
            debug_assert_eq!(self.mvec_body[slot as usize], b);
            let (d, dd) = self.moff[slot as usize];
            (v0 + d, dd)
        }
    }

    /// Main strut's lower-node deflection `|Phi_P a|` of leg `k` (0 when rigid), m.
    pub fn tip_deflection(&self, k: usize) -> f64 {
        let leg = &self.legs[k];
        self.deformed(leg.bodies[0], leg.p_slot, &V3::zeros()).0.norm()
    }

    /// Modal coordinates of body `b` at the current state.
    pub fn modal_coords(&self, b: usize) -> &ModalCoords {
        &self.mc[b]
    }

    fn active_row(&self, j: usize, with_gamma: bool) -> (FullRow, RowEval) {
        let fr = self.full_rows[self.active[j]];
        (fr, fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], with_gamma))
    }

    /// Centre of mass of body `b` (global).
    fn body_com(&self, b: usize) -> V3 {
        match &self.flex[b] {
            Some(fl) => fl.com(&self.kin[b], &self.mc[b]),
            None => self.inertia[b].com(&self.kin[b]),
        }
    }

    /// Evaluate everything needed for the outputs at state `(t, q, v)`.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) {
        self.update_kin(q, v);
    }

    pub fn kin(&self, b: usize) -> &BodyKin {
        &self.kin[b]
    }

    /// Whole-vehicle centre of mass.
    pub fn vehicle_com(&self) -> V3 {
        let mut s = V3::zeros();
        let mut m = 0.0;
        for b in 0..BODIES {
            s += self.body_com(b) * self.inertia[b].mass;
            m += self.inertia[b].mass;
        }
        s / m
    }

    pub fn total_mass(&self) -> f64 {
        self.inertia.iter().map(|i| i.mass).sum()
    }

    /// Largest residual of the full (including dependent) constraint rows at the current state.
    pub fn max_constraint_violation(&self) -> f64 {
        self.full_rows.iter().map(|fr| self.row_eval(fr, false).ev.phi.abs()).fold(0.0, f64::max)
    }

    // ---- read access (the fields are private: the lander keeps its invariants) ----

    /// Gravitational acceleration, m/s^2.
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// Rigid inertia of every body (for flexible bodies: of the undeformed body).
    pub fn inertia(&self) -> &[RigidInertia] {
        &self.inertia
    }
    /// The joints of all legs.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// The full (redundant) constraint rows, leg by leg.
    pub fn full_rows(&self) -> &[FullRow] {
        &self.full_rows
    }
    /// The independent rows the integrator sees (indices into [`full_rows`](Self::full_rows)).
    pub fn active(&self) -> &[usize] {
        &self.active
    }
    /// Per-leg definitions.
    pub fn legs(&self) -> &[LegDef] {
        &self.legs
    }
    /// The joint set.
    pub fn topology(&self) -> Topology {
        self.topology
    }
    /// The `modes` parameter N (0: the rigid model). A flexible body's modal coordinates are
    /// `coords(b).len() - 6` (Craig-Bampton basis: `6 + N` for the main strut and spring rod,
    /// `12 + N` for the auxiliary frame).
    pub fn modes(&self) -> usize {
        self.modes
    }
    /// Body `b`'s coordinates `[r, theta, a]` in the state vector.
    pub fn coords(&self, b: usize) -> std::ops::Range<usize> {
        self.off[b]..self.off[b + 1]
    }
    /// Number of coordinates.
    pub fn n_coords(&self) -> usize {
        self.off[BODIES]
    }
    /// Modal data of the three flexible parts (leg 1's frame) when flexible: main, rod, aux.
    pub fn modal_parts(&self) -> &[ModalBody] {
        &self.modal_parts
    }
    /// The cabin's contact cylinder.
    pub fn cabin_cylinder(&self) -> &CabinCylinder {
        &self.cabin_cyl
    }
    /// The thrust profile of the aftereffect.
    pub fn profile(&self) -> &ThrustProfile {
        &self.profile
    }
    /// The wind-load model.
    pub fn wind(&self) -> &WindParams {
        &self.wind
    }
    /// Whether the wind load is applied.
    pub fn wind_enabled(&self) -> bool {
        self.wind_enable
    }

    // ---- the environment and the model's state ----

    /// The environment in force and the ledger.
    pub fn state(&self) -> &LanderState {
        &self.st
    }
    /// Put back a state taken with [`state`](Self::state) (from a lander of the same build).
    pub fn restore(&mut self, st: &LanderState) {
        if st.frames != self.st.frames {
            self.clear_caches();
        }
        self.st = *st;
    }
    /// The energy ledger.
    pub fn ledger(&self) -> &Ledger {
        &self.st.ledger
    }
    /// The deck in force.
    pub fn deck(&self) -> &Deck {
        &self.st.deck
    }
    /// The thrust state in force.
    pub fn thrust(&self) -> &ThrustState {
        &self.st.thrust
    }
    /// The wind force in G, N.
    pub fn wind_force(&self) -> V3 {
        self.st.wind_force
    }
    /// Stroke beyond which a leg's spring is on its bottoming stop (`leg[k].bottomed`), m.
    pub fn bottoming_stroke(&self) -> f64 {
        self.s_max
    }
    /// Start a new window of the per-leg contact impulse ([`Ledger::window_impulse`]).
    pub fn reset_window_impulse(&mut self) {
        self.st.ledger.window_impulse = [0.0; LEGS];
    }
    /// Set the deck in force from now on.
    pub fn set_deck(&mut self, deck: Deck) {
        self.st.deck = deck;
    }
    /// Set the thrust state.
    pub fn set_thrust(&mut self, thrust: ThrustState) {
        self.st.thrust = thrust;
    }
    /// Set the wind force (in G, N) and whether the wind load is applied.
    pub fn set_wind(&mut self, enable: bool, force: V3) {
        self.wind_enable = enable;
        self.st.wind_force = force;
    }
}
