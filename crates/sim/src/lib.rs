//! The `Simulation` API: build a lander from a vehicle and run parameters, advance it, read its
//! outputs, save and restore its complete state. No I/O, no FMI.
//!
//! Invariants:
//! - `advance_to` either reaches the target time or leaves the simulation exactly at its last
//!   good state (integrator, ledger and environment restored from a preallocated backup);
//! - `set_inputs` validates every field first and changes nothing on error;
//! - the complete state is `SimState`; serialization is versioned and pointer-free, and a state
//!   restored in another process continues bit-identically (the integrator's cached Newton
//!   matrix is rebuilt at the saved linearization point).
#![forbid(unsafe_code)]
pub mod config;
pub mod io;
pub mod vars;

pub use io::{Energy, InputDerivatives, Inputs, LegOutputs, Outputs, RunParams, INPUT_DERIVATIVE_ORDER, TOLERANCE_RANGE};
pub use touchdown_model::lander::Topology;

use crate::config::Setup;
use std::cell::{Cell, OnceCell, RefCell};
use touchdown_core::bytes::{ByteReader, ByteWriter};
use touchdown_core::fmath;
use touchdown_core::integrator::{interpolate, GaSettings, GaState, GenAlpha, StepState};
use touchdown_core::math::{cardan_from_matrix, rot_x, rot_y, rot_z, V3};
use touchdown_model::lander::{BodyFrames, ContactEval, Deck, Lander, LanderState, LedgerAt, SpringEval, StepBooking, ThrustState, CABIN_CONTACTS, LEGS};

/// Errors of the simulation API. Every message names the offending item.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An input or parameter value is unusable (NaN, out of range...). Nothing was changed.
    #[error("invalid value for `{name}`: {reason}")]
    InvalidValue { name: String, reason: String },
    /// The model could not be built from the setup.
    #[error("cannot build the model: {0}")]
    Build(String),
    /// The integrator failed; the simulation is left at its last good state `t_good`.
    #[error("integration failed at t = {t_fail} s (state kept at t = {t_good} s): {reason}")]
    StepFailed { t_good: f64, t_fail: f64, reason: String },
    /// A requested time is not ahead of the current time, or not finite.
    #[error("bad target time {t}: {reason}")]
    BadTime { t: f64, reason: String },
    /// A serialized state is not one of ours, or is corrupt.
    #[error("bad serialized state: {0}")]
    BadState(String),
}

/// Expert options of a simulation (not part of the FMI interface): for studies and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Leg joint set (the paper's redundant one by default).
    pub topology: Topology,
    /// `Some(h)`: fixed step `h` without error control (for step-sequence comparisons).
    pub fixed_step: Option<f64>,
    /// Spectral radius at infinity of the generalized-alpha method (numerical damping).
    pub rho_inf: f64,
    /// The energy step test (on by default; `false` leaves the ledger residual uncontrolled,
    /// for the ledger's own evidence, issue 13).
    pub energy_step_test: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { topology: Topology::Redundant, fixed_step: None, rho_inf: GaSettings::default().rho_inf, energy_step_test: true }
    }
}

/// Reaction forces of one leg (main joint B on the main strut, A+ plus A- on the aux struts, C
/// on the footpad), N, in G.
type LegReactions = [[f64; 3]; 3];

/// How the state at the current time is obtained (see [`Simulation`]'s docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ViewKind {
    /// The current time is the end of the last internal step: the integrator's state.
    Frontier,
    /// Inside the last internal step: its interpolant between the step's start and the frontier.
    Interpolated,
    /// Held after a roll-back (inputs set inside a step): the interpolated state the outputs
    /// showed at this time, kept until the next advance (the integration restarted from the
    /// re-integrated state at the same time).
    Held,
}

/// The state at the current time when it is held (see [`ViewKind::Held`]).
#[derive(Debug)]
struct HeldView {
    state: StepState,
    ledger: LedgerAt,
    frames: BodyFrames,
    reactions: [LegReactions; LEGS],
}

// By hand so that `clone_from` (the backup at every communication step) reuses the state's
// vectors: the derived one allocates (tests/no_alloc.rs).
impl Clone for HeldView {
    fn clone(&self) -> Self {
        HeldView { state: self.state.clone(), ledger: self.ledger, frames: self.frames, reactions: self.reactions }
    }
    fn clone_from(&mut self, o: &Self) {
        self.state.clone_from(&o.state);
        self.ledger = o.ledger;
        self.frames = o.frames;
        self.reactions = o.reactions;
    }
}

/// Complete restorable state of a [`Simulation`] (opaque). Reuse one with
/// [`Simulation::save_state_into`] to avoid allocation.
#[derive(Clone, Debug)]
pub struct SimState {
    /// The integrator at the end of its last accepted step (the frontier, `>= now`).
    ga: GaState,
    lander: LanderState,
    /// The integrator and the model at the start of that step (for its interpolant and a
    /// roll-back), valid while `now` is inside it.
    start_valid: bool,
    start_ga: GaState,
    start_lander: LanderState,
    /// The current time: the target of the last advance.
    now: f64,
    kind: ViewKind,
    held: HeldView,
    /// Mean normal forces over the last advance.
    fn_mean: [f64; LEGS],
    fn_total_mean: f64,
    /// The inputs changed at `now`: the next advance lands on its target.
    land: bool,
    inputs: Inputs,
    /// The inputs' time derivatives in force since the last setting (issue 12 item 3).
    derivs: InputDerivatives,
}

impl SimState {
    fn capture(&mut self, ga: &GaState, lander: &LanderState, own: &SimState) {
        self.ga.clone_from(ga);
        self.lander = *lander;
        self.copy_own(own);
    }
    /// The parts of the simulation's own state (all but the integrator and the model) from `o`.
    fn copy_own(&mut self, o: &SimState) {
        self.start_valid = o.start_valid;
        if o.start_valid {
            self.start_ga.clone_from(&o.start_ga);
            self.start_lander = o.start_lander;
        }
        self.now = o.now;
        self.kind = o.kind;
        if o.kind == ViewKind::Held {
            self.held.clone_from(&o.held);
        }
        self.fn_mean = o.fn_mean;
        self.fn_total_mean = o.fn_total_mean;
        self.land = o.land;
        self.inputs = o.inputs;
        self.derivs = o.derivs;
    }
}

/// Scratch of the output evaluation (not state): a model to evaluate at the current time
/// without touching the integrator's, the interpolated state, and the joint reactions at the
/// ends of the last step (a cache keyed by the step count of the state they belong to).
#[derive(Clone, Debug)]
struct Evaluator {
    lander: Lander,
    state: StepState,
    /// The state moved along its Taylor expansion ([`Simulation::outputs_shifted`]).
    shifted: StepState,
    react: [Option<(u64, f64, [LegReactions; LEGS])>; 2],
}

/// A running lander simulation.
///
/// **Pace.** The integrator steps at its own pace: [`advance_to`](Self::advance_to) integrates
/// past the target when its next step does, and the state at the target comes from that step's
/// interpolant (quintic Hermite of the coordinates, see
/// [`touchdown_core::integrator::interpolate`]); the outputs are evaluated there (forces and
/// energies at the interpolated state, the ledger's running quantities integrated consistently
/// inside the step, joint reactions linear between the step's ends). With unchanged inputs the
/// internal steps therefore do not depend on the times asked for. When the inputs change
/// ([`set_inputs`](Self::set_inputs)) inside an internal step, the simulation rolls back to
/// that step's start and integrates exactly to the current time, so the new inputs act from it
/// on; the next advance then lands exactly on its target (the inputs' sampling is a
/// discontinuity). [`advance_exactly_to`](Self::advance_exactly_to) always lands on the target
/// (the previous behaviour: outputs on a grid force the steps onto it).
///
/// **Lazy outputs.** [`outputs`](Self::outputs) evaluates the outputs at the current time on
/// first use after a change; advancing within an internal step costs a few arithmetic
/// operations.
#[derive(Clone, Debug)]
pub struct Simulation {
    setup: Setup,
    lander: Lander,
    ga: GenAlpha,
    /// The simulation's own state besides the integrator and the model (`st.ga`, `st.lander`
    /// are unused here: they live in `ga` and `lander`).
    st: SimState,
    backup: SimState,
    /// Length of `serialize_state`'s image: fixed by the model's dimensions, measured once.
    serialized_len: usize,
    eval: RefCell<Evaluator>,
    out: OnceCell<Outputs>,
    /// The outputs without the joint reactions (their fields NaN), when only those were asked
    /// for ([`outputs_except_reactions`](Simulation::outputs_except_reactions)).
    out_base: OnceCell<Outputs>,
    /// The lander with its kinematics at the current time ([`lander`](Simulation::lander)),
    /// synchronised on first use after a change (`now_ok`; a change needs `&mut self`, so no
    /// guard of it is alive then).
    now_lander: RefCell<Lander>,
    now_ok: Cell<bool>,
}

const STATE_MAGIC: u64 = 0x5344_4e57_4f44_4854; // "THDOWNDS" little-endian-ish tag
/// 4: the bodies' reference orientations, the tip-over time, the cabin contact; 5: mean contact
/// forces of the last step in the outputs; 6: the pace (issue 12): the current time inside the
/// last internal step, the state at that step's start, the ledger's step booking, the held view
/// and the landing flag; the outputs themselves are no longer stored (evaluated on demand);
/// 7: the input polynomials (issue 12 item 3): the inputs' derivatives, the deck's higher
/// coefficients and the thrust command's reference time and derivatives.
const STATE_VERSION: u64 = 7;

fn check_finite(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::InvalidValue { name: name.into(), reason: format!("{v} is not a finite number") })
    }
}

impl Simulation {
    /// Build the model and its consistent initial state at t = 0 on a fixed ground.
    pub fn new(setup: &Setup) -> Result<Simulation, SimError> {
        Self::with_inputs(setup, Inputs::default())
    }

    /// Build with the given inputs in force at t = 0: the vehicle is placed relative to the deck
    /// pose of `inputs` (its lowest footpad sphere `init.clearance` above the deck plane; the
    /// initial velocities stay in G), and the consistent initial accelerations include the
    /// inputs' thrust command. Inputs set later with [`set_inputs`](Self::set_inputs) move the
    /// deck but never the vehicle: a deck pose meant for t = 0 belongs here.
    pub fn with_inputs(setup: &Setup, inputs: Inputs) -> Result<Simulation, SimError> {
        Self::build(setup, inputs, &SimOptions::default())
    }

    /// Build with expert options (topology, fixed step, numerical damping).
    pub fn build(setup: &Setup, inputs: Inputs, opts: &SimOptions) -> Result<Simulation, SimError> {
        validate_inputs(&inputs)?;
        let r = &setup.run;
        if r.modes < 0 {
            return Err(SimError::InvalidValue { name: "modes".into(), reason: format!("{} must be >= 0", r.modes) });
        }
        for (name, v) in [("solver.tolerance", r.solver_tolerance), ("solver.maxStep", r.solver_max_step)] {
            check_finite(name, v)?;
            if v <= 0.0 {
                return Err(SimError::InvalidValue { name: name.into(), reason: format!("{v} must be positive") });
            }
        }
        let (lo, hi) = TOLERANCE_RANGE;
        if !(lo..=hi).contains(&r.solver_tolerance) {
            return Err(SimError::InvalidValue {
                name: "solver.tolerance".into(),
                reason: format!(
                    "{} is outside the usable range {lo:e}..{hi:e} (tighter tolerances cannot be integrated, looser ones give wrong loads)",
                    r.solver_tolerance
                ),
            });
        }
        let (mut lander, q_ref) = Lander::with_modes(&setup.vehicle, opts.topology, r.modes as usize).map_err(|e| SimError::Build(e.to_string()))?;
        lander.set_energy_step_test(opts.energy_step_test);
        lander.set_thrust(ThrustState::held(r.thrust_mode, r.thrust_t0, inputs.thrust_command, 0.0));
        apply_environment(&mut lander, r.wind_enable, &inputs, 0.0);
        let r_gb = rot_x(r.init_roll_deg.to_radians()) * rot_y(r.init_pitch_deg.to_radians()) * rot_z(r.init_yaw_deg.to_radians());
        let w = V3::from(r.init_w_deg).map(f64::to_radians);
        let (q0, v0) = lander.initial_state(&q_ref, &r_gb, r.init_clearance, V3::from(r.init_v), w, 0.0).map_err(|e| SimError::Build(e.to_string()))?;
        let mut settings = GaSettings { tol: r.solver_tolerance, h_max: r.solver_max_step, rho_inf: opts.rho_inf, ..GaSettings::default() };
        if let Some(h) = opts.fixed_step {
            settings.adaptive = false;
            settings.h_max = h;
        }
        let ga = GenAlpha::new(&mut lander, settings, 0.0, &q0, &v0).map_err(|e| SimError::Build(e.to_string()))?;
        lander.set_state(&q0, &v0);
        let (n, m) = (ga.st.cur.q.len(), ga.st.cur.lam.len());
        let st = SimState {
            ga: ga.st.clone(),
            lander: *lander.state(),
            start_valid: false,
            start_ga: ga.st.clone(),
            start_lander: *lander.state(),
            now: 0.0,
            kind: ViewKind::Frontier,
            held: HeldView { state: StepState::new(n, m), ledger: LedgerAt::default(), frames: BodyFrames::default(), reactions: [[[0.0; 3]; 3]; LEGS] },
            fn_mean: [0.0; LEGS],
            fn_total_mean: 0.0,
            land: false,
            inputs,
            derivs: InputDerivatives::default(),
        };
        let eval = Evaluator { lander: lander.clone(), state: StepState::new(n, m), shifted: StepState::new(n, m), react: [None, None] };
        let now_lander = RefCell::new(lander.clone());
        let mut s = Simulation {
            setup: setup.clone(),
            lander,
            ga,
            backup: st.clone(),
            st,
            serialized_len: 0,
            eval: RefCell::new(eval),
            out: OnceCell::new(),
            out_base: OnceCell::new(),
            now_lander,
            now_ok: Cell::new(false),
        };
        // No step yet: the mean forces are the instantaneous ones.
        let o = *s.outputs();
        if let Some(n) = o.first_non_finite() {
            return Err(SimError::Build(format!("the initial `{n}` is not finite")));
        }
        for k in 0..LEGS {
            s.st.fn_mean[k] = o.legs[k].fn_;
        }
        s.st.fn_total_mean = o.fn_total;
        s.invalidate();
        let mut image = Vec::new();
        s.serialize_state(&mut image);
        s.serialized_len = image.len();
        Ok(s)
    }

    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// Current simulated time, s: the target of the last advance (the integrator's own state
    /// may be up to one internal step ahead, see [`frontier_time`](Self::frontier_time)).
    pub fn time(&self) -> f64 {
        self.st.now
    }
    /// Time of the integrator's last accepted step (`>= time()`), s.
    pub fn frontier_time(&self) -> f64 {
        self.ga.time()
    }
    pub fn inputs(&self) -> &Inputs {
        &self.st.inputs
    }
    /// The inputs' time derivatives in force (see [`set_inputs_with_derivatives`](Self::set_inputs_with_derivatives)).
    pub fn input_derivatives(&self) -> &InputDerivatives {
        &self.st.derivs
    }
    /// The lander model (read-only: bodies, joints, the redundancy found), with its kinematics
    /// (bodies' positions, velocities) and environment at the current time [`time`](Self::time):
    /// the interpolated state when the current time lies inside an internal step (the
    /// constraints hold there to the interpolation error only). The guard may be kept while
    /// [`outputs`](Self::outputs) is read. For the integrator's own state at the end of its last
    /// step, [`lander_frontier`](Self::lander_frontier).
    pub fn lander(&self) -> std::cell::Ref<'_, Lander> {
        if !self.now_ok.get() {
            // No guard is alive here: `now_ok` is reset only through `&mut self`.
            let mut l = self.now_lander.borrow_mut();
            let mut ev = self.eval.borrow_mut();
            let ev = &mut *ev;
            self.sync_view(&mut l, &mut ev.state);
            let s = self.view_state(&ev.state);
            l.set_state(&s.q, &s.v);
            self.now_ok.set(true);
        }
        self.now_lander.borrow()
    }
    /// The lander with its kinematics at the integrator's last accepted state, at
    /// [`frontier_time`](Self::frontier_time) (`>= time()`): a consistent state, the constraints
    /// hold to the integrator's tolerance.
    pub fn lander_frontier(&self) -> &Lander {
        &self.lander
    }
    /// Drop what was evaluated at the current time (outputs, the lander's view).
    fn invalidate(&mut self) {
        self.out = OnceCell::new();
        self.out_base = OnceCell::new();
        self.now_ok.set(false);
    }
    /// The integrator's current state (coordinates, velocities, accelerations, multipliers): the
    /// end of its last accepted step, at [`frontier_time`](Self::frontier_time) (a consistent
    /// state: the constraints hold; [`advance_exactly_to`](Self::advance_exactly_to) puts it at
    /// a given time).
    pub fn step_state(&self) -> &touchdown_core::integrator::StepState {
        &self.ga.st.cur
    }
    /// The state at the current time (interpolated inside an internal step: the constraints
    /// hold to the interpolation error only).
    pub fn state_now(&self) -> StepState {
        let mut ev = self.eval.borrow_mut();
        let ev = &mut *ev;
        self.sync_view(&mut ev.lander, &mut ev.state);
        self.view_state(&ev.state).clone()
    }
    /// Gap between each footpad sphere and the deck plane at the current state, m (negative:
    /// penetration). At t = 0 the smallest is `init.clearance` (see [`with_inputs`](Self::with_inputs)).
    pub fn footpad_gaps(&mut self) -> [f64; LEGS] {
        let t = self.time();
        let l = self.lander();
        std::array::from_fn(|k| -l.contact_eval(k, t).delta)
    }
    /// Integrator statistics (the steps taken so far, including those past the current time).
    pub fn stats(&self) -> touchdown_core::integrator::GaStats {
        self.ga.st.stats
    }

    /// Replace the inputs. Validates every field (finite, in range); on error nothing changes.
    /// The deck moves on from the given pose with the given twist until the next call; a rising
    /// `thrust_cutoff` in thrust mode 2 starts the aftereffect from the commanded thrust.
    ///
    /// New inputs act from the current time exactly: when it lies inside the integrator's last
    /// step, the simulation rolls back to that step's start and integrates to the current time
    /// first (the outputs that depend on no input keep the values they had; see
    /// [`ViewKind::Held`]), and the next advance lands on its target. Inputs equal to those in
    /// force change nothing.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), SimError> {
        self.set_inputs_with_derivatives(inputs, &InputDerivatives::default())
    }

    /// Replace the inputs and their time derivatives (input interpolation): from the current
    /// time `t0` on, each input with derivatives follows its Taylor polynomial
    /// (see [`InputDerivatives`] for the deck's rule), evaluated wherever the model is (every
    /// residual and Jacobian evaluation inside the internal steps), until the next call.
    /// [`set_inputs`](Self::set_inputs) is this with zero derivatives (held inputs). As there,
    /// a change inside an internal step rolls back and the next advance lands on its target;
    /// values and derivatives equal to those in force change nothing. Every derivative must be
    /// finite; on error nothing changes.
    pub fn set_inputs_with_derivatives(&mut self, inputs: Inputs, derivs: &InputDerivatives) -> Result<(), SimError> {
        validate_inputs(&inputs)?;
        validate_derivatives(derivs)?;
        if inputs == self.st.inputs && *derivs == self.st.derivs {
            return Ok(());
        }
        self.save_into_backup();
        if self.st.now < self.ga.time() {
            if let Err(e) = self.roll_back_to_now() {
                self.restore_backup();
                return Err(e);
            }
        }
        self.apply_inputs(inputs, derivs);
        self.st.land = true;
        self.invalidate();
        if let Some(n) = self.outputs().first_non_finite() {
            self.restore_backup();
            return Err(SimError::InvalidValue { name: "inputs".into(), reason: format!("at these inputs `{n}` would not be finite; nothing changed") });
        }
        Ok(())
    }

    /// Roll the integration back to the start of the last internal step and integrate exactly
    /// to the current time; the view is held at the interpolated state shown before.
    fn roll_back_to_now(&mut self) -> Result<(), SimError> {
        let now = self.st.now;
        // Hold what the outputs showed: the interpolated state, the ledger, the frames and the
        // joint reactions at this time.
        if self.st.kind != ViewKind::Held {
            let reactions = {
                let mut ev = self.eval.borrow_mut();
                let ev = &mut *ev;
                let frames = self.sync_view(&mut ev.lander, &mut ev.state);
                let r = self.view_reactions(ev);
                if self.st.kind == ViewKind::Interpolated {
                    self.st.held.state.copy_from(&ev.state);
                } else {
                    self.st.held.state.copy_from(&self.ga.st.cur);
                }
                self.st.held.frames = frames;
                r
            };
            self.st.held.ledger = self.view_ledger();
            self.st.held.reactions = reactions;
            self.st.kind = ViewKind::Held;
        }
        self.ga.restore(&self.st.start_ga);
        self.lander.restore(&self.st.start_lander);
        self.st.start_valid = false;
        self.eval.get_mut().react = [None, None];
        self.lander.reset_window_impulse();
        self.ga.advance_to(&mut self.lander, now).map_err(|e| SimError::StepFailed { t_good: now, t_fail: self.ga.time(), reason: e.to_string() })?;
        self.check_frontier()
    }

    fn apply_inputs(&mut self, inputs: Inputs, d: &InputDerivatives) {
        let t = self.time();
        let mut lt = *self.lander.thrust();
        if lt.mode == 2 && inputs.thrust_cutoff && !self.st.inputs.thrust_cutoff && lt.cutoff.is_none() {
            lt.cutoff = Some((t, inputs.thrust_command));
        }
        lt.command = inputs.thrust_command;
        lt.t_ref = t;
        lt.rate = d.thrust_command;
        self.lander.set_thrust(lt);
        // The deck moves on with its twist from the pose last set. A new position input places
        // its origin, a new attitude input its attitude, the twist inputs replace the twist; what
        // is not changed stays where the motion has brought it (setting thrust, wind or the deck
        // velocity alone must not snap the deck back to the pose given at its last update). This
        // keeps the declared output dependencies exact (<ModelStructure>).
        let mut deck = self.lander.deck().moved_to(t);
        let i0 = self.st.inputs;
        let wind = self.lander.wind_enabled();
        apply_environment(&mut self.lander, wind, &inputs, t);
        let given = *self.lander.deck();
        if i0.deck_pos != inputs.deck_pos {
            deck.pos = given.pos;
        }
        if i0.deck_rpy != inputs.deck_rpy {
            deck.rot = given.rot;
        }
        deck.vel = given.vel;
        deck.omega = given.omega;
        // The input polynomials from `t` (the rule of `InputDerivatives`): per axis, the
        // coefficient of order k of the origin's motion is the pose's derivative when non-zero,
        // else the twist's (its value for k = 1, its derivative of order k - 1 above).
        for a in 0..3 {
            if d.deck_pos[0][a] != 0.0 {
                deck.vel[a] = d.deck_pos[0][a];
            }
            for j in 0..INPUT_DERIVATIVE_ORDER {
                let k = j + 2;
                let from_pose = if k <= INPUT_DERIVATIVE_ORDER { d.deck_pos[k - 1][a] } else { 0.0 };
                deck.hi[j][a] = if from_pose != 0.0 { from_pose } else { d.deck_vel[k - 2][a] };
            }
        }
        self.lander.set_deck(deck);
        self.st.inputs = inputs;
        self.st.derivs = *d;
    }

    /// Advance to time `t` (> current time) at the integrator's own pace: the internal steps go
    /// on as they would without this call (possibly past `t`), and the state at `t` is the last
    /// step's interpolant (see the type's docs). After new inputs, lands exactly on `t`. On
    /// error the simulation stays at its last good state.
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        let exact = self.st.land;
        self.advance(t, exact)
    }

    /// Advance to time `t` (> current time) with the integrator landing exactly on it (internal
    /// steps shortened or split to end there): outputs on a grid of such calls force the steps
    /// onto it (the behaviour before the pace of issue 12; `touchdown run --exact-grid`).
    pub fn advance_exactly_to(&mut self, t: f64) -> Result<(), SimError> {
        self.advance(t, true)
    }

    fn advance(&mut self, t: f64, exact: bool) -> Result<(), SimError> {
        let now = self.time();
        if !t.is_finite() {
            return Err(SimError::BadTime { t, reason: "not finite".into() });
        }
        if t < now {
            return Err(SimError::BadTime { t, reason: format!("before the current time {now}") });
        }
        if t == now {
            return Ok(());
        }
        let front = self.ga.time();
        let b0 = self.lander.ledger().step;
        if t <= front && (!exact || t == front) {
            // Inside the last internal step (or at its end): no integration.
            for k in 0..LEGS {
                self.st.fn_mean[k] = b0.fn_integral(k, now, t) / (t - now);
            }
            self.finish_means();
            self.st.now = t;
            self.st.kind = if t == front { ViewKind::Frontier } else { ViewKind::Interpolated };
            self.invalidate();
            return Ok(());
        }
        self.save_into_backup();
        match self.integrate(t, exact, now, front, &b0) {
            Ok(()) => {
                self.st.now = t;
                self.st.land = false;
                self.invalidate();
                Ok(())
            }
            Err(e) => {
                self.restore_backup();
                Err(e)
            }
        }
    }

    fn integrate(&mut self, t: f64, exact: bool, now: f64, front: f64, b0: &StepBooking) -> Result<(), SimError> {
        let fail = |s: &Self, e: touchdown_core::integrator::IntegrationError| SimError::StepFailed { t_good: now, t_fail: s.ga.time(), reason: e.to_string() };
        let mut window = [0.0; LEGS];
        if exact {
            let rolled_back = now < front;
            if rolled_back {
                // The last step went past the current time: land from its start.
                self.ga.restore(&self.st.start_ga);
                self.lander.restore(&self.st.start_lander);
                self.eval.get_mut().react = [None, None];
            }
            self.st.start_valid = false;
            self.lander.reset_window_impulse();
            self.ga.advance_to(&mut self.lander, t).map_err(|e| fail(self, e))?;
            let acc = self.lander.ledger().window_impulse;
            for k in 0..LEGS {
                // Rolled back: the window from the step's start, less its part before `now` as
                // the outputs showed it (the interpolant of the step now retaken).
                window[k] = if rolled_back { acc[k] - b0.fn_integral(k, b0.t0, now) } else { acc[k] };
            }
            self.st.kind = ViewKind::Frontier;
        } else {
            for k in 0..LEGS {
                window[k] = if now < front { b0.fn_integral(k, now, front) } else { 0.0 };
            }
            self.lander.reset_window_impulse();
            while self.ga.time() < t {
                self.ga.prepare(&mut self.lander);
                if self.ga.time() + self.ga.planned_step() >= t {
                    // This step may be the one that passes `t`: keep its start.
                    self.st.start_ga.clone_from(&self.ga.st);
                    self.st.start_lander = *self.lander.state();
                    self.st.start_valid = true;
                }
                self.ga.step(&mut self.lander, None).map_err(|e| fail(self, e))?;
            }
            let acc = self.lander.ledger().window_impulse;
            let b1 = self.lander.ledger().step;
            let past = self.ga.time() > t;
            for k in 0..LEGS {
                window[k] += if past {
                    // The last step up to `t` only (its booked trapezoid taken out exactly as
                    // the ledger added it).
                    let last = 0.5 * (b1.t1 - b1.t0) * (b1.fn0[k] + b1.fn1[k]);
                    (acc[k] - last) + b1.fn_integral(k, b1.t0, t)
                } else {
                    acc[k]
                };
            }
            self.st.kind = if past { ViewKind::Interpolated } else { ViewKind::Frontier };
            let e = self.eval.get_mut();
            // Reactions cached at the old frontier serve as the new step's start when one step
            // was taken from it.
            if let Some((steps, tt, r)) = e.react[1] {
                e.react = [None, None];
                if steps + 1 == self.ga.st.stats.steps && self.st.start_valid && tt == self.st.start_ga.cur.t {
                    e.react[0] = Some((steps, tt, r));
                }
            } else {
                e.react = [None, None];
            }
        }
        self.check_frontier()?;
        for k in 0..LEGS {
            self.st.fn_mean[k] = window[k] / (t - now);
        }
        self.finish_means();
        Ok(())
    }

    fn finish_means(&mut self) {
        self.st.fn_total_mean = self.st.fn_mean.iter().sum();
        if self.st.fn_mean.iter().any(|x| !x.is_finite()) {
            // (A window of a length that underflows: the forces at the time.)
            let b = &self.lander.ledger().step;
            self.st.fn_mean = b.fn1;
            self.st.fn_total_mean = b.fn1.iter().sum();
        }
    }

    /// After a successful step no output is ever non-finite: the integrator's state at the end
    /// of its last step and the ledger's terms there (forces, powers, energies, the stability
    /// margin) must be finite, else the step fails and leaves the last good state. (Every output
    /// is a function of these, evaluated at the ends or inside the step.)
    fn check_frontier(&self) -> Result<(), SimError> {
        let c = &self.ga.st.cur;
        let b = &self.lander.ledger().step;
        let finite = c.q.iter().chain(&c.v).chain(&c.qdd).chain(&c.lam).all(|x| x.is_finite())
            && b.fn1.iter().chain(&b.p_absorbed).chain(&b.p_ext).all(|x| x.is_finite())
            && b.margin1.is_finite();
        if finite {
            Ok(())
        } else {
            Err(SimError::StepFailed { t_good: self.backup.now, t_fail: c.t, reason: "an output at the end of the step is not finite".into() })
        }
    }

    fn save_into_backup(&mut self) {
        self.backup.capture(&self.ga.st, self.lander.state(), &self.st);
    }
    fn restore_backup(&mut self) {
        self.ga.restore(&self.backup.ga);
        self.lander.restore(&self.backup.lander);
        self.st.copy_own(&self.backup);
        self.forget_evaluations();
    }
    fn apply_state(&mut self, s: &SimState) {
        self.ga.restore(&s.ga);
        self.lander.restore(&s.lander);
        self.st.copy_own(s);
        self.forget_evaluations();
    }
    /// Drop the outputs and the reactions cached for a trajectory that is no longer the one.
    fn forget_evaluations(&mut self) {
        self.eval.get_mut().react = [None, None];
        self.invalidate();
    }

    /// The outputs at the current time (evaluated on first use after a change).
    pub fn outputs(&self) -> &Outputs {
        self.out.get_or_init(|| match self.out_base.get() {
            Some(b) => {
                let mut o = *b;
                let mut ev = self.eval.borrow_mut();
                let reactions = self.view_reactions(&mut ev);
                for (lo, r) in o.legs.iter_mut().zip(&reactions) {
                    set_reactions(lo, r);
                }
                o
            }
            None => self.evaluate(true),
        })
    }

    /// The outputs at the current time but the joint reactions (`main_joint_force`,
    /// `aux_joint_force`, `foot_joint_force`: NaN here unless [`outputs`](Self::outputs) was
    /// called at this time). The reactions take the minimum-norm multipliers of each leg's
    /// redundant joints at both ends of the internal step: most of the cost of the outputs in a
    /// rigid run (a master at 10 ms: 2.1x the free run's instructions with them, 1.1x without;
    /// README, *Co-simulation pace*), so the FMU computes them only when one is read.
    pub fn outputs_except_reactions(&self) -> &Outputs {
        if let Some(o) = self.out.get() {
            return o;
        }
        self.out_base.get_or_init(|| self.evaluate(false))
    }

    pub fn save_state(&self) -> SimState {
        let mut s = self.backup.clone();
        self.save_state_into(&mut s);
        s
    }
    /// Copy the state into `dst` (no allocation once `dst` has been sized by a previous save).
    pub fn save_state_into(&self, dst: &mut SimState) {
        dst.capture(&self.ga.st, self.lander.state(), &self.st);
    }
    /// Restore a state saved from a simulation with the same setup.
    pub fn restore_state(&mut self, s: &SimState) -> Result<(), SimError> {
        if s.ga.cur.q.len() != self.ga.st.cur.q.len() || s.ga.cur.lam.len() != self.ga.st.cur.lam.len() {
            return Err(SimError::BadState("the state belongs to a model of another size".into()));
        }
        self.apply_state(s);
        Ok(())
    }

    /// Number of bytes `serialize_state` writes.
    pub fn serialized_size(&self) -> usize {
        self.serialized_len
    }

    /// Append a versioned, pointer-free image of the complete state to `out`.
    pub fn serialize_state(&self, out: &mut Vec<u8>) {
        let mut w = ByteWriter(out);
        w.u64(STATE_MAGIC);
        w.u64(STATE_VERSION);
        w.u64(self.ga.st.cur.q.len() as u64);
        w.u64(self.ga.st.cur.lam.len() as u64);
        self.ga.st.write(&mut w);
        write_lander_state(self.lander.state(), &mut w);
        let s = &self.st;
        // The step's start is written whether valid or not (a fixed image size).
        w.bool(s.start_valid);
        let (sg, sl) = if s.start_valid { (&s.start_ga, &s.start_lander) } else { (&self.ga.st, self.lander.state()) };
        sg.write(&mut w);
        write_lander_state(sl, &mut w);
        w.f64(s.now);
        w.u64(match s.kind {
            ViewKind::Frontier => 0,
            ViewKind::Interpolated => 1,
            ViewKind::Held => 2,
        });
        // The held view is written whether held or not (canonical filler: the frontier).
        let held = s.kind == ViewKind::Held;
        let h = &s.held;
        let hs = if held { &h.state } else { &self.ga.st.cur };
        w.f64(hs.t);
        for v in [&hs.q, &hs.v, &hs.a, &hs.qdd, &hs.lam] {
            w.f64s(v);
        }
        let filler = LedgerAt::default();
        write_ledger_at(if held { &h.ledger } else { &filler }, &mut w);
        write_frames(if held { &h.frames } else { &self.lander.state().frames }, &mut w);
        for leg in &h.reactions {
            for f in leg {
                f.iter().for_each(|&x| w.f64(if held { x } else { 0.0 }));
            }
        }
        s.fn_mean.iter().for_each(|&x| w.f64(x));
        w.f64(s.fn_total_mean);
        w.bool(s.land);
        let i = &s.inputs;
        w.f64(i.thrust_command);
        w.bool(i.thrust_cutoff);
        for x in i.deck_pos.iter().chain(&i.deck_rpy).chain(&i.deck_vel).chain(&i.deck_omega) {
            w.f64(*x);
        }
        w.f64(i.wind_speed);
        w.f64(i.wind_direction_deg);
        let d = &s.derivs;
        for x in d.thrust_command.iter().chain(d.deck_pos.iter().flatten()).chain(d.deck_vel.iter().flatten()) {
            w.f64(*x);
        }
    }

    /// Restore from bytes written by `serialize_state` of a simulation with the same setup.
    /// On error nothing changes.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<(), SimError> {
        let mut st = self.save_state();
        let bad = SimError::BadState;
        let mut r = ByteReader::new(bytes);
        let magic = r.u64().map_err(bad)?;
        if magic != STATE_MAGIC {
            return Err(SimError::BadState("not a touchdown simulation state (bad magic)".into()));
        }
        let ver = r.u64().map_err(bad)?;
        if ver != STATE_VERSION {
            return Err(SimError::BadState(format!("state format version {ver}, this build reads {STATE_VERSION}")));
        }
        let (n, m) = (r.u64().map_err(bad)?, r.u64().map_err(bad)?);
        if n != st.ga.cur.q.len() as u64 || m != st.ga.cur.lam.len() as u64 {
            return Err(SimError::BadState(format!(
                "state of a model with {n} coordinates and {m} constraints, this one has {} and {}",
                st.ga.cur.q.len(),
                st.ga.cur.lam.len()
            )));
        }
        let res: Result<(), String> = (|| {
            st.ga.read(&mut r)?;
            read_lander_state(&mut st.lander, &mut r)?;
            st.start_valid = r.bool()?;
            st.start_ga.read(&mut r)?;
            read_lander_state(&mut st.start_lander, &mut r)?;
            st.now = r.finite()?;
            st.kind = match r.u64()? {
                0 => ViewKind::Frontier,
                1 => ViewKind::Interpolated,
                2 => ViewKind::Held,
                k => return Err(format!("bad view kind {k}")),
            };
            let h = &mut st.held;
            h.state.t = r.finite()?;
            for v in [&mut h.state.q, &mut h.state.v, &mut h.state.a, &mut h.state.qdd, &mut h.state.lam] {
                r.f64s_into(v)?;
            }
            read_ledger_at(&mut h.ledger, &mut r)?;
            read_frames(&mut h.frames, &mut r)?;
            for leg in h.reactions.iter_mut() {
                for f in leg.iter_mut() {
                    for x in f.iter_mut() {
                        *x = r.finite()?;
                    }
                }
            }
            for x in st.fn_mean.iter_mut() {
                *x = r.finite()?;
            }
            st.fn_total_mean = r.finite()?;
            st.land = r.bool()?;
            let i = &mut st.inputs;
            i.thrust_command = r.finite()?;
            i.thrust_cutoff = r.bool()?;
            for x in i.deck_pos.iter_mut().chain(i.deck_rpy.iter_mut()).chain(i.deck_vel.iter_mut()).chain(i.deck_omega.iter_mut()) {
                *x = r.finite()?;
            }
            i.wind_speed = r.finite()?;
            i.wind_direction_deg = r.finite()?;
            let d = &mut st.derivs;
            for x in d.thrust_command.iter_mut().chain(d.deck_pos.iter_mut().flatten()).chain(d.deck_vel.iter_mut().flatten()) {
                *x = r.finite()?;
            }
            if r.remaining() != 0 {
                return Err(format!("{} trailing bytes", r.remaining()));
            }
            // Consistency of the times: the current time within the last step.
            let front = st.ga.cur.t;
            let ok = match st.kind {
                ViewKind::Frontier => st.now == front,
                ViewKind::Interpolated => st.start_valid && st.start_ga.cur.t <= st.now && st.now < front,
                ViewKind::Held => st.held.state.t == st.now && st.now <= front,
            };
            if !ok || (st.start_valid && st.start_ga.cur.t >= front) {
                return Err(format!("inconsistent times: current {}, step {}..{}", st.now, st.start_ga.cur.t, front));
            }
            Ok(())
        })();
        res.map_err(SimError::BadState)?;
        self.apply_state(&st);
        Ok(())
    }

    // ---- evaluation at the current time ----

    /// The state at the current time: the frontier, the interpolant (computed into `scratch`)
    /// or the held state. Call [`sync_view`](Self::sync_view) first.
    fn view_state<'a>(&'a self, scratch: &'a StepState) -> &'a StepState {
        match self.st.kind {
            ViewKind::Frontier => &self.ga.st.cur,
            ViewKind::Interpolated => scratch,
            ViewKind::Held => &self.st.held.state,
        }
    }

    /// Put the model state of the view into `lander` (the environment in force; the reference
    /// orientations of the view's step) and the interpolated state into `scratch`; returns the
    /// view's reference orientations.
    fn sync_view(&self, lander: &mut Lander, scratch: &mut StepState) -> BodyFrames {
        let mut ls = *self.lander.state();
        if self.st.kind == ViewKind::Held {
            ls.frames = self.st.held.frames;
        }
        lander.restore(&ls);
        if self.st.kind == ViewKind::Interpolated {
            interpolate(&self.st.start_ga.cur, &self.ga.st.cur, self.st.now, scratch);
        }
        ls.frames
    }

    /// The ledger at the current time.
    fn view_ledger(&self) -> LedgerAt {
        match self.st.kind {
            ViewKind::Frontier => {
                let mut l = self.lander.ledger_at(f64::INFINITY);
                l.t = self.st.now;
                l
            }
            ViewKind::Interpolated => self.lander.ledger_at(self.st.now),
            ViewKind::Held => self.st.held.ledger,
        }
    }

    /// Joint reactions at the current time: at the frontier, the reactions there; inside the
    /// last step, linear between the reactions at its ends (as the multipliers); held.
    fn view_reactions(&self, ev: &mut Evaluator) -> [LegReactions; LEGS] {
        let at = |lander: &mut Lander, s: &StepState| -> [LegReactions; LEGS] {
            lander.set_state(&s.q, &s.v);
            std::array::from_fn(|k| {
                let (fb, fa, fc) = lander.joint_forces(k, &s.lam);
                [fb.into(), fa.into(), fc.into()]
            })
        };
        let front = &self.ga.st.cur;
        let key_end = (self.ga.st.stats.steps, front.t);
        let end = match ev.react[1] {
            Some((n, t, r)) if (n, t) == key_end => r,
            _ => {
                let r = at(&mut ev.lander, front);
                ev.react[1] = Some((key_end.0, key_end.1, r));
                r
            }
        };
        match self.st.kind {
            ViewKind::Frontier => end,
            ViewKind::Held => self.st.held.reactions,
            ViewKind::Interpolated => {
                let s0 = &self.st.start_ga.cur;
                let key_start = (self.st.start_ga.stats.steps, s0.t);
                let start = match ev.react[0] {
                    Some((n, t, r)) if (n, t) == key_start => r,
                    _ => {
                        let r = at(&mut ev.lander, s0);
                        ev.react[0] = Some((key_start.0, key_start.1, r));
                        r
                    }
                };
                let s = (self.st.now - s0.t) / (front.t - s0.t);
                std::array::from_fn(|k| std::array::from_fn(|j| std::array::from_fn(|c| start[k][j][c] + s * (end[k][j][c] - start[k][j][c]))))
            }
        }
    }

    /// The feedthrough of the inputs at the current time: the first-order change of every
    /// output when the inputs change by `d` (its Real fields are the changes; `thrust_cutoff` is
    /// ignored), at the state the outputs are read at ([`outputs`](Self::outputs): the
    /// frontier, the interpolated or the held state; the lander's state fixed), analytic: the
    /// deck's pose and twist through the contact geometry into the contact law's derivatives
    /// (`Lander::contact_tangent`), the deck wrench and the stability margin
    /// (`Lander::stability_margin_tangent`); `thrust.T` with respect to `thrust.command`. A new
    /// pose input re-anchors the deck at the current time as [`set_inputs`](Self::set_inputs)
    /// does (the derivative is at the deck's pose now; the attitude inputs turn it about the axes
    /// of `Lander::deck_attitude_axes`). Outputs that depend on no input at the same instant
    /// (state, accelerations, joint reactions, means, integrals) have zero change; so have
    /// Boolean and Integer outputs. No allocation.
    pub fn input_sensitivity(&self, d: &Inputs) -> Outputs {
        use touchdown_model::lander::{ContactTangent, DeckTangent};
        let mut ev = self.eval.borrow_mut();
        let ev = &mut *ev;
        self.sync_view(&mut ev.lander, &mut ev.state);
        let led = self.view_ledger();
        let st = match self.st.kind {
            ViewKind::Frontier => &self.ga.st.cur,
            ViewKind::Interpolated => &ev.state,
            ViewKind::Held => &self.st.held.state,
        };
        let t = self.st.now;
        let lander = &mut ev.lander;
        lander.set_state(&st.q, &st.v);
        let axes = lander.deck_attitude_axes(t);
        let dt = DeckTangent {
            d_pos: V3::from(d.deck_pos),
            d_rot: axes[0] * d.deck_rpy[0] + axes[1] * d.deck_rpy[1] + axes[2] * d.deck_rpy[2],
            d_vel: V3::from(d.deck_vel),
            d_omega: V3::from(d.deck_omega),
        };
        let contacts: [ContactEval; LEGS] = std::array::from_fn(|k| lander.contact_eval(k, t));
        let cabin: [ContactEval; CABIN_CONTACTS] = std::array::from_fn(|e| lander.cabin_contact_eval(e, t));
        let dc: [ContactTangent; LEGS] = std::array::from_fn(|k| lander.contact_tangent(k, t, &contacts[k], &dt));
        let dcab: [ContactTangent; CABIN_CONTACTS] = std::array::from_fn(|e| lander.cabin_contact_tangent(&cabin[e], t, &dt));
        let mut o = Outputs { time: 0.0, ..Outputs::default() };
        let mut dse = 0.0;
        for k in 0..LEGS {
            let (ce, ct) = (&contacts[k], &dc[k]);
            let lo = &mut o.legs[k];
            lo.fn_ = ct.d_fn;
            let ftn = ce.ft.norm();
            lo.ft = if ftn > 0.0 { ce.ft.dot(&ct.d_ft) / ftn } else { 0.0 };
            lo.penetration = if ce.delta > 0.0 { ct.d_delta } else { 0.0 };
            o.fn_total += ct.d_fn;
            dse += ct.d_stored;
        }
        for e in 0..CABIN_CONTACTS {
            o.body_contact_fn += dcab[e].d_fn;
            if cabin[e].delta > 0.0 {
                dse += dcab[e].d_stored;
            }
        }
        let (df, dm) = lander.deck_wrench_tangent(&dt, contacts.iter().chain(&cabin).zip(dc.iter().chain(&dcab)), t);
        o.deck_force = df.into();
        o.deck_moment = dm.into();
        let th = lander.thrust();
        o.thrust = if th.mode == 2 && th.cutoff.is_none() { d.thrust_command } else { 0.0 };
        o.stability_margin = lander.stability_margin_tangent(t, &dt.d_rot).1;
        // energy.strain holds the contacts' elastic energy; energy.dissipated is the absorbed
        // work minus the stored energy's change inside a step (`LedgerAt::dissipated`).
        let dd = if led.stored0.is_nan() { 0.0 } else { -dse };
        o.energy = Energy { kinetic: 0.0, potential: 0.0, strain: dse, dissipated: dd, work: 0.0, residual: -(dse + dd) };
        o
    }

    /// All outputs at the current time (the joint reactions NaN without `reactions`).
    fn evaluate(&self, reactions: bool) -> Outputs {
        let mut ev = self.eval.borrow_mut();
        let ev = &mut *ev;
        let frames = self.sync_view(&mut ev.lander, &mut ev.state);
        let reactions = if reactions { self.view_reactions(ev) } else { [[[f64::NAN; 3]; 3]; LEGS] };
        let led = self.view_ledger();
        let st = match self.st.kind {
            ViewKind::Frontier => &self.ga.st.cur,
            ViewKind::Interpolated => &ev.state,
            ViewKind::Held => &self.st.held.state,
        };
        self.evaluate_with(&mut ev.lander, st, self.st.now, &frames, &reactions, &led)
    }

    /// The outputs at the current state moved along its Taylor expansion to `time() + dt`:
    /// coordinates `q + v dt + q_ddot dt^2/2`, velocities `v + q_ddot dt`, the inputs'
    /// polynomials at `time() + dt` (accelerations, ledger and joint reactions as at the current
    /// time). A central difference of two of these over `2 dt` is the time derivative of an
    /// output along the motion — the chain rule `y_q v + y_v q_ddot + y_t` — to `O(dt^2)`
    /// (`fmi2GetRealOutputDerivatives` of the continuous outputs; the ledger's running
    /// quantities and the joint reactions are not differentiated this way: the reactions are NaN).
    pub fn outputs_shifted(&self, dt: f64) -> Outputs {
        let mut ev = self.eval.borrow_mut();
        let ev = &mut *ev;
        let frames = self.sync_view(&mut ev.lander, &mut ev.state);
        let reactions = [[[f64::NAN; 3]; 3]; LEGS];
        let led = self.view_ledger();
        let st = match self.st.kind {
            ViewKind::Frontier => &self.ga.st.cur,
            ViewKind::Interpolated => &ev.state,
            ViewKind::Held => &self.st.held.state,
        };
        let sh = &mut ev.shifted;
        sh.copy_from(st);
        sh.t = st.t + dt;
        for i in 0..sh.q.len() {
            sh.q[i] = st.q[i] + dt * (st.v[i] + 0.5 * dt * st.qdd[i]);
            sh.v[i] = st.v[i] + dt * st.qdd[i];
        }
        self.evaluate_with(&mut ev.lander, &ev.shifted, self.st.now + dt, &frames, &reactions, &led)
    }

    /// All outputs of the model state `st` at time `t` (the view's reference orientations,
    /// joint reactions and ledger).
    fn evaluate_with(&self, lander: &mut Lander, st: &StepState, t: f64, frames: &BodyFrames, reactions: &[LegReactions; LEGS], led: &LedgerAt) -> Outputs {
        lander.set_state(&st.q, &st.v);
        let mut o = Outputs { time: t, ..Outputs::default() };
        let kc = *lander.kin(0);
        o.body_pos = kc.r.into();
        o.body_vel = kc.rd.into();
        o.body_acc = [st.qdd[0], st.qdd[1], st.qdd[2]];
        // The cabin's Cardan 1-2-3 angles in G (of its full rotation, once its angle
        // coordinates have been re-based; `math::cardan_from_matrix` for their range).
        o.body_theta = if frames.based[0] { cardan_from_matrix(&kc.a).into() } else { kc.th.into() };
        let zb = kc.a * V3::z();
        o.body_tilt_deg = fmath::acos(zb.z.clamp(-1.0, 1.0)).to_degrees();
        o.body_omega = kc.omega().into();
        // Each force element evaluated once (outputs, deck wrench, energies).
        let springs: [SpringEval; LEGS] = std::array::from_fn(|k| lander.spring_eval(k));
        let contacts: [ContactEval; LEGS] = std::array::from_fn(|k| lander.contact_eval(k, t));
        let cabin: [ContactEval; CABIN_CONTACTS] = std::array::from_fn(|e| lander.cabin_contact_eval(e, t));
        o.body_contact_fn = cabin.iter().map(|c| c.fn_).sum();
        let mut fn_total = 0.0;
        let s_bottom = lander.bottoming_stroke();
        for k in 0..LEGS {
            let sp = &springs[k];
            let ce = &contacts[k];
            let lo = &mut o.legs[k];
            set_reactions(lo, &reactions[k]);
            lo.fn_ = ce.fn_;
            lo.ft = ce.ft.norm();
            lo.penetration = ce.delta.max(0.0);
            lo.in_contact = ce.delta > 0.0;
            lo.foot = ce.centre.into();
            lo.stroke = sp.s;
            lo.stroke_rate = sp.sdot;
            lo.spring_force = sp.force;
            lo.impulse = led.impulse[k];
            lo.bottomed = led.bottomed[k] || (led.bottoming[k] && sp.s > s_bottom);
            lo.peak_deflection = led.peak_deflection[k].max(lander.tip_deflection(k));
            lo.fn_mean = self.st.fn_mean[k];
            fn_total += ce.fn_;
        }
        o.fn_total = fn_total;
        o.fn_total_mean = self.st.fn_total_mean;
        let (df, dm) = lander.deck_wrench_from(t, contacts.iter().chain(&cabin));
        o.deck_force = df.into();
        o.deck_moment = dm.into();
        o.thrust = lander.thrust().thrust(lander.profile(), t);
        o.stability_margin = lander.stability_margin(t);
        o.tipped_over = led.tipped || o.stability_margin < 0.0;
        o.tipped_over_time = if led.tipped {
            led.tipped_time
        } else if o.tipped_over {
            t
        } else {
            -1.0
        };
        let (ke, pe, se) = lander.energies_from(&springs, &contacts, &cabin);
        let dissipated = led.dissipated(se);
        let initial_total = lander.ledger().initial_total;
        o.energy =
            Energy { kinetic: ke, potential: pe, strain: se, dissipated, work: led.work, residual: initial_total + led.work - (ke + pe + se + dissipated) };
        o.solver_steps = self.ga.st.stats.steps;
        o
    }
}

fn write_frames(f: &BodyFrames, w: &mut ByteWriter<'_>) {
    for b in 0..f.based.len() {
        w.bool(f.based[b]);
        for x in f.base[b].iter() {
            w.f64(*x);
        }
    }
    w.u64(f.switches);
}

fn read_frames(f: &mut BodyFrames, r: &mut ByteReader<'_>) -> Result<(), String> {
    for b in 0..f.based.len() {
        f.based[b] = r.bool()?;
        for x in f.base[b].iter_mut() {
            *x = r.finite()?;
        }
    }
    f.switches = r.u64()?;
    f.validate()
}

fn write_ledger_at(l: &LedgerAt, w: &mut ByteWriter<'_>) {
    w.f64(l.t);
    l.impulse.iter().for_each(|&x| w.f64(x));
    w.f64(l.work);
    w.f64(l.dissipated_lin);
    w.f64(l.stored0);
    for k in 0..LEGS {
        w.bool(l.bottomed[k]);
        w.bool(l.bottoming[k]);
        w.f64(l.peak_deflection[k]);
    }
    w.bool(l.tipped);
    w.f64(l.tipped_time);
}

fn read_ledger_at(l: &mut LedgerAt, r: &mut ByteReader<'_>) -> Result<(), String> {
    l.t = r.finite()?;
    for x in l.impulse.iter_mut() {
        *x = r.finite()?;
    }
    l.work = r.finite()?;
    l.dissipated_lin = r.finite()?;
    l.stored0 = r.f64()?; // NaN: at a step's end
    for k in 0..LEGS {
        l.bottomed[k] = r.bool()?;
        l.bottoming[k] = r.bool()?;
        l.peak_deflection[k] = r.finite()?;
    }
    l.tipped = r.bool()?;
    l.tipped_time = r.finite()?;
    Ok(())
}

fn write_lander_state(s: &LanderState, w: &mut ByteWriter<'_>) {
    let l = &s.ledger;
    for k in 0..LEGS {
        w.f64(l.impulse[k]);
        w.bool(l.bottomed[k]);
        w.f64(l.peak_deflection[k]);
        w.f64(l.window_impulse[k]);
    }
    w.f64(l.dissipated);
    w.f64(l.work);
    w.bool(l.tipped);
    w.f64(l.tipped_time);
    w.f64(l.initial_total);
    w.f64(l.energy_scale);
    let b = &l.step;
    w.f64(b.t0);
    w.f64(b.t1);
    for k in 0..LEGS {
        for x in [b.fn0[k], b.fn1[k], b.impulse0[k], b.peak_deflection0[k]] {
            w.f64(x);
        }
        w.bool(b.bottomed0[k]);
    }
    for x in [b.p_absorbed[0], b.p_absorbed[1], b.p_ext[0], b.p_ext[1], b.stored0, b.dissipated0, b.work0, b.margin1] {
        w.f64(x);
    }
    w.bool(b.tipped0);
    write_frames(&s.frames, w);
    let d = &s.deck;
    w.f64(d.t_ref);
    for x in d.pos.iter().chain(d.rot.iter()).chain(d.vel.iter()).chain(d.omega.iter()).chain(d.hi.iter().flatten()) {
        w.f64(*x);
    }
    let th = &s.thrust;
    w.u64(th.mode as u64);
    w.f64(th.t0);
    w.f64(th.command);
    w.bool(th.cutoff.is_some());
    let (tc, tv) = th.cutoff.unwrap_or((0.0, 0.0));
    w.f64(tc);
    w.f64(tv);
    w.f64(th.t_ref);
    th.rate.iter().for_each(|&x| w.f64(x));
    for x in s.wind_force.iter() {
        w.f64(*x);
    }
}

fn read_lander_state(s: &mut LanderState, r: &mut ByteReader<'_>) -> Result<(), String> {
    let l = &mut s.ledger;
    for k in 0..LEGS {
        l.impulse[k] = r.finite()?;
        l.bottomed[k] = r.bool()?;
        l.peak_deflection[k] = r.finite()?;
        l.window_impulse[k] = r.finite()?;
    }
    l.dissipated = r.finite()?;
    l.work = r.finite()?;
    l.tipped = r.bool()?;
    l.tipped_time = r.finite()?;
    l.initial_total = r.finite()?;
    l.energy_scale = r.finite()?;
    if l.energy_scale <= 0.0 {
        return Err("non-positive energy scale".into());
    }
    let b = &mut l.step;
    b.t0 = r.finite()?;
    b.t1 = r.finite()?;
    if b.t1 < b.t0 {
        return Err("step booking ends before it starts".into());
    }
    for k in 0..LEGS {
        for x in [&mut b.fn0[k], &mut b.fn1[k], &mut b.impulse0[k], &mut b.peak_deflection0[k]] {
            *x = r.finite()?;
        }
        b.bottomed0[k] = r.bool()?;
    }
    for p in [&mut b.p_absorbed, &mut b.p_ext] {
        for x in p.iter_mut() {
            *x = r.finite()?;
        }
    }
    for x in [&mut b.stored0, &mut b.dissipated0, &mut b.work0] {
        *x = r.finite()?;
    }
    b.margin1 = r.f64()?; // non-finite for a degenerate footprint
    b.tipped0 = r.bool()?;
    read_frames(&mut s.frames, r)?;
    let d = &mut s.deck;
    d.t_ref = r.finite()?;
    for x in d.pos.iter_mut().chain(d.rot.iter_mut()).chain(d.vel.iter_mut()).chain(d.omega.iter_mut()).chain(d.hi.iter_mut().flatten()) {
        *x = r.finite()?;
    }
    let th = &mut s.thrust;
    let mode = r.u64()?;
    if mode > 2 {
        return Err(format!("bad thrust mode {mode}"));
    }
    th.mode = mode as i32;
    th.t0 = r.finite()?;
    th.command = r.finite()?;
    let has = r.bool()?;
    let (tc, tv) = (r.finite()?, r.finite()?);
    th.cutoff = if has { Some((tc, tv)) } else { None };
    th.t_ref = r.finite()?;
    for x in th.rate.iter_mut() {
        *x = r.finite()?;
    }
    for x in s.wind_force.iter_mut() {
        *x = r.finite()?;
    }
    Ok(())
}

/// Accepted magnitudes of the inputs (beyond them [`Simulation::set_inputs`] rejects the value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputLimits {
    /// |deck.x|, |deck.y|, |deck.z|, m: 100 km (position resolution there 1.5e-11 m, 1e-7 of the
    /// contact's damping depth `dmax`).
    pub deck_position: f64,
    /// |deck.vx..vz|, m/s (a ship deck moves at a few m/s).
    pub deck_velocity: f64,
    /// |deck.wx..wz|, rad/s.
    pub deck_rate: f64,
    /// |deck.yaw|, rad (roll and pitch are limited to 1 rad).
    pub deck_yaw: f64,
    /// thrust.command, N (1000 times the landing weight).
    pub thrust: f64,
    /// |wind.direction|, deg.
    pub wind_direction: f64,
}

/// The input limits of interface.md's inputs.
pub const INPUT_LIMITS: InputLimits =
    InputLimits { deck_position: 1e5, deck_velocity: 100.0, deck_rate: 10.0, deck_yaw: 1e4, thrust: 1e8, wind_direction: 1e6 };

/// Check inputs as [`Simulation::set_inputs`] and [`Simulation::with_inputs`] do, without a
/// simulation (e.g. to accept inputs before one is built).
pub fn check_inputs(i: &Inputs) -> Result<(), SimError> {
    validate_inputs(i)
}

fn validate_inputs(i: &Inputs) -> Result<(), SimError> {
    check_finite("thrust.command", i.thrust_command)?;
    if i.thrust_command < 0.0 {
        return Err(SimError::InvalidValue { name: "thrust.command".into(), reason: format!("{} N: thrust cannot be negative", i.thrust_command) });
    }
    let names = [["deck.x", "deck.y", "deck.z"], ["deck.roll", "deck.pitch", "deck.yaw"], ["deck.vx", "deck.vy", "deck.vz"], ["deck.wx", "deck.wy", "deck.wz"]];
    for (vals, nm) in [i.deck_pos, i.deck_rpy, i.deck_vel, i.deck_omega].iter().zip(names) {
        for (v, n) in vals.iter().zip(nm) {
            check_finite(n, *v)?;
        }
    }
    for (v, n) in i.deck_rpy[..2].iter().zip(["deck.roll", "deck.pitch"]) {
        if v.abs() >= 1.0 {
            return Err(SimError::InvalidValue {
                name: n.into(),
                reason: format!("{v} rad: a deck tilted by more than 1 rad (57 deg) is outside the model's range"),
            });
        }
    }
    // Finite but extreme inputs overflow the contact and projection arithmetic (deck.x = 1e20
    // gave stability.margin = -inf, deck.z >= 1e155 inf and NaN forces): each input has a range
    // far beyond any landing and far inside the floating-point range.
    for (vals, nm, lim, why) in [
        (&i.deck_pos, &names[0], INPUT_LIMITS.deck_position, "m from G's origin: beyond it positions lose the resolution the contact needs"),
        (&i.deck_vel, &names[2], INPUT_LIMITS.deck_velocity, "m/s"),
        (&i.deck_omega, &names[3], INPUT_LIMITS.deck_rate, "rad/s"),
    ] {
        for (v, n) in vals.iter().zip(nm) {
            if v.abs() > lim {
                return Err(SimError::InvalidValue { name: (*n).into(), reason: format!("{v}: outside the accepted range |{n}| <= {lim:e} {why}") });
            }
        }
    }
    if i.deck_rpy[2].abs() > INPUT_LIMITS.deck_yaw {
        return Err(SimError::InvalidValue {
            name: "deck.yaw".into(),
            reason: format!("{} rad: outside the accepted range |deck.yaw| <= {:e} rad", i.deck_rpy[2], INPUT_LIMITS.deck_yaw),
        });
    }
    if i.thrust_command > INPUT_LIMITS.thrust {
        return Err(SimError::InvalidValue {
            name: "thrust.command".into(),
            reason: format!("{} N: outside the accepted range 0..{:e} N", i.thrust_command, INPUT_LIMITS.thrust),
        });
    }
    if i.wind_direction_deg.abs() > INPUT_LIMITS.wind_direction {
        return Err(SimError::InvalidValue {
            name: "wind.direction".into(),
            reason: format!("{} deg: outside the accepted range |wind.direction| <= {:e} deg", i.wind_direction_deg, INPUT_LIMITS.wind_direction),
        });
    }
    check_finite("wind.speed", i.wind_speed)?;
    if i.wind_speed < 0.0 || i.wind_speed > 100.0 {
        return Err(SimError::InvalidValue { name: "wind.speed".into(), reason: format!("{} m/s is outside 0..100 m/s", i.wind_speed) });
    }
    check_finite("wind.direction", i.wind_direction_deg)?;
    Ok(())
}

fn validate_derivatives(d: &InputDerivatives) -> Result<(), SimError> {
    // (Names formatted only on error: no allocation for valid derivatives, tests/no_alloc.rs.)
    let finite = |name: &dyn Fn() -> String, v: f64| if v.is_finite() { Ok(()) } else { check_finite(&name(), v) };
    for k in 0..INPUT_DERIVATIVE_ORDER {
        finite(&|| format!("der(thrust.command, {})", k + 1), d.thrust_command[k])?;
        for (a, (n, nv)) in ["deck.x", "deck.y", "deck.z"].iter().zip(["deck.vx", "deck.vy", "deck.vz"]).enumerate() {
            finite(&|| format!("der({n}, {})", k + 1), d.deck_pos[k][a])?;
            finite(&|| format!("der({nv}, {})", k + 1), d.deck_vel[k][a])?;
        }
    }
    Ok(())
}

/// Deck pose/twist and wind force from the inputs, in force from time `t`.
/// The joint-reaction outputs of a leg from its joint forces (B, auxiliary, C).
fn set_reactions(lo: &mut LegOutputs, r: &LegReactions) {
    let [fb, fa, fc] = r.map(V3::from);
    lo.main_joint_force = fb.norm();
    lo.aux_joint_force = fa.norm();
    lo.foot_joint_force = fc.norm();
}

fn apply_environment(lander: &mut Lander, wind_enable: bool, i: &Inputs, t: f64) {
    lander.set_deck(Deck::from_inputs(t, i.deck_pos, i.deck_rpy, i.deck_vel, i.deck_omega));
    let dir = i.wind_direction_deg.to_radians();
    let f = lander.wind().force(i.wind_speed);
    lander.set_wind(wind_enable, V3::new(fmath::cos(dir), fmath::sin(dir), 0.0) * f);
}
