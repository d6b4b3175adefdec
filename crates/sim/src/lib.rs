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

pub use touchdown_model::lander::Topology;
pub use io::{Energy, Inputs, LegOutputs, Outputs, RunParams, TOLERANCE_RANGE};

use touchdown_core::fmath;
use touchdown_core::bytes::{ByteReader, ByteWriter};
use touchdown_core::integrator::{GaSettings, GaState, GenAlpha};
use touchdown_core::math::{cardan_from_matrix, rot_x, rot_y, rot_z, V3};
use crate::config::Setup;
use touchdown_model::lander::{Deck, Lander, LanderState, ThrustState, CABIN_CONTACTS, LEGS};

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

/// Complete restorable state of a [`Simulation`] (opaque). Reuse one with
/// [`Simulation::save_state_into`] to avoid allocation.
#[derive(Clone, Debug)]
pub struct SimState {
    ga: GaState,
    lander: LanderState,
    inputs: Inputs,
    outputs: Outputs,
}

impl SimState {
    /// Copy the simulation's state in (no allocation once sized by a previous capture).
    fn capture(&mut self, ga: &GenAlpha, lander: &Lander, inputs: &Inputs, outputs: &Outputs) {
        self.ga.clone_from(&ga.st);
        self.lander = *lander.state();
        self.inputs = *inputs;
        self.outputs = *outputs;
    }
    /// Put this state back into the simulation's parts.
    fn apply(&self, ga: &mut GenAlpha, lander: &mut Lander, inputs: &mut Inputs, outputs: &mut Outputs) {
        ga.restore(&self.ga);
        lander.restore(&self.lander);
        *inputs = self.inputs;
        *outputs = self.outputs;
    }
}

/// A running lander simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    setup: Setup,
    lander: Lander,
    ga: GenAlpha,
    inputs: Inputs,
    outputs: Outputs,
    backup: SimState,
    /// Length of `serialize_state`'s image: fixed by the model's dimensions, measured once.
    serialized_len: usize,
}

const STATE_MAGIC: u64 = 0x5344_4e57_4f44_4854; // "THDOWNDS" little-endian-ish tag
const STATE_VERSION: u64 = 5; // 4: the bodies' reference orientations, the tip-over time, the cabin contact; 5: mean contact forces of the last step in the outputs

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
            return Err(SimError::InvalidValue { name: "solver.tolerance".into(), reason: format!("{} is outside the usable range {lo:e}..{hi:e} (tighter tolerances cannot be integrated, looser ones give wrong loads)", r.solver_tolerance) });
        }
        let (mut lander, q_ref) = Lander::with_modes(&setup.vehicle, opts.topology, r.modes as usize).map_err(|e| SimError::Build(e.to_string()))?;
        lander.set_energy_step_test(opts.energy_step_test);
        lander.set_thrust(ThrustState { mode: r.thrust_mode, t0: r.thrust_t0, command: inputs.thrust_command, cutoff: None });
        apply_environment(&mut lander, r.wind_enable, &inputs, 0.0);
        let r_gb = rot_x(r.init_roll_deg.to_radians()) * rot_y(r.init_pitch_deg.to_radians()) * rot_z(r.init_yaw_deg.to_radians());
        let w = V3::from(r.init_w_deg).map(f64::to_radians);
        let (q0, v0) = lander
            .initial_state(&q_ref, &r_gb, r.init_clearance, V3::from(r.init_v), w, 0.0)
            .map_err(|e| SimError::Build(e.to_string()))?;
        let mut settings = GaSettings { tol: r.solver_tolerance, h_max: r.solver_max_step, rho_inf: opts.rho_inf, ..GaSettings::default() };
        if let Some(h) = opts.fixed_step {
            settings.adaptive = false;
            settings.h_max = h;
        }
        let ga = GenAlpha::new(&mut lander, settings, 0.0, &q0, &v0).map_err(|e| SimError::Build(e.to_string()))?;
        lander.set_state(&q0, &v0);
        let backup = SimState {
            ga: ga.st.clone(),
            lander: *lander.state(),
            inputs,
            outputs: Outputs::default(),
        };
        let mut s = Simulation { setup: setup.clone(), lander, ga, inputs, outputs: Outputs::default(), backup, serialized_len: 0 };
        s.update_outputs();
        // No step yet: the mean forces are the instantaneous ones.
        for l in s.outputs.legs.iter_mut() {
            l.fn_mean = l.fn_;
        }
        s.outputs.fn_total_mean = s.outputs.fn_total;
        if let Some(n) = s.outputs.first_non_finite() {
            return Err(SimError::Build(format!("the initial `{n}` is not finite")));
        }
        let mut image = Vec::new();
        s.serialize_state(&mut image);
        s.serialized_len = image.len();
        Ok(s)
    }

    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.ga.time()
    }
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }
    /// The lander model (read-only: bodies, joints, the redundancy found).
    pub fn lander(&self) -> &Lander {
        &self.lander
    }
    /// The integrator's current state (coordinates, velocities, accelerations, multipliers).
    pub fn step_state(&self) -> &touchdown_core::integrator::StepState {
        &self.ga.st.cur
    }
    /// Gap between each footpad sphere and the deck plane at the current state, m (negative:
    /// penetration). At t = 0 the smallest is `init.clearance` (see [`with_inputs`](Self::with_inputs)).
    pub fn footpad_gaps(&mut self) -> [f64; LEGS] {
        let st = &self.ga.st.cur;
        self.lander.set_state(&st.q, &st.v);
        let t = st.t;
        std::array::from_fn(|k| -self.lander.contact_eval(k, t).delta)
    }
    /// Integrator statistics.
    pub fn stats(&self) -> touchdown_core::integrator::GaStats {
        self.ga.st.stats
    }

    /// Replace the inputs. Validates every field (finite, in range); on error nothing changes.
    /// The deck moves on from the given pose with the given twist until the next call; a rising
    /// `thrust_cutoff` in thrust mode 2 starts the aftereffect from the commanded thrust.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), SimError> {
        validate_inputs(&inputs)?;
        let before = (*self.lander.state(), self.inputs, self.outputs);
        self.apply_inputs(inputs);
        if let Some(n) = self.outputs.first_non_finite() {
            let st;
            (st, self.inputs, self.outputs) = before;
            self.lander.restore(&st);
            return Err(SimError::InvalidValue { name: "inputs".into(), reason: format!("at these inputs `{n}` would not be finite; nothing changed") });
        }
        Ok(())
    }

    fn apply_inputs(&mut self, inputs: Inputs) {
        let t = self.time();
        let mut lt = *self.lander.thrust();
        if lt.mode == 2 && inputs.thrust_cutoff && !self.inputs.thrust_cutoff && lt.cutoff.is_none() {
            lt.cutoff = Some((t, inputs.thrust_command));
        }
        lt.command = inputs.thrust_command;
        self.lander.set_thrust(lt);
        // The deck moves on with its twist from the pose last set. A new position input places
        // its origin, a new attitude input its attitude, the twist inputs replace the twist; what
        // is not changed stays where the motion has brought it (setting thrust, wind or the deck
        // velocity alone must not snap the deck back to the pose given at its last update). This
        // keeps the declared output dependencies exact (<ModelStructure>).
        let mut deck = self.lander.deck().moved_to(t);
        let i0 = self.inputs;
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
        self.lander.set_deck(deck);
        self.inputs = inputs;
        self.update_outputs();
    }

    /// Advance to time `t` (> current time), landing exactly on it. On error the simulation stays
    /// at its last good state.
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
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
        self.save_into_backup();
        self.lander.reset_window_impulse();
        match self.ga.advance_to(&mut self.lander, t) {
            Ok(()) => {
                self.update_outputs();
                // Mean normal forces over this advance: its impulse (trapezoidal over the internal
                // steps, as leg[k].impulse) over its length, independent of inputs set after it.
                let dt = self.time() - now;
                let mut total = 0.0;
                for (l, w) in self.outputs.legs.iter_mut().zip(self.lander.ledger().window_impulse) {
                    l.fn_mean = w / dt;
                    total += l.fn_mean;
                }
                self.outputs.fn_total_mean = total;
                // After a successful step no output is ever non-finite: a step that would make
                // one fails and leaves the last good state.
                if let Some(n) = self.outputs.first_non_finite() {
                    let t_fail = self.time();
                    self.backup.apply(&mut self.ga, &mut self.lander, &mut self.inputs, &mut self.outputs);
                    return Err(SimError::StepFailed { t_good: self.time(), t_fail, reason: format!("output `{n}` is not finite") });
                }
                Ok(())
            }
            Err(e) => {
                let t_fail = self.time();
                self.backup.apply(&mut self.ga, &mut self.lander, &mut self.inputs, &mut self.outputs);
                Err(SimError::StepFailed { t_good: self.time(), t_fail, reason: e.to_string() })
            }
        }
    }

    fn save_into_backup(&mut self) {
        self.backup.capture(&self.ga, &self.lander, &self.inputs, &self.outputs);
    }

    pub fn outputs(&self) -> &Outputs {
        &self.outputs
    }

    pub fn save_state(&self) -> SimState {
        let mut s = self.backup.clone();
        self.save_state_into(&mut s);
        s
    }
    /// Copy the state into `dst` (no allocation once `dst` has been sized by a previous save).
    pub fn save_state_into(&self, dst: &mut SimState) {
        dst.capture(&self.ga, &self.lander, &self.inputs, &self.outputs);
    }
    fn restore_from(&mut self, s: &SimState) {
        s.apply(&mut self.ga, &mut self.lander, &mut self.inputs, &mut self.outputs);
    }
    /// Restore a state saved from a simulation with the same setup.
    pub fn restore_state(&mut self, s: &SimState) -> Result<(), SimError> {
        if s.ga.cur.q.len() != self.ga.st.cur.q.len() || s.ga.cur.lam.len() != self.ga.st.cur.lam.len() {
            return Err(SimError::BadState("the state belongs to a model of another size".into()));
        }
        self.restore_from(s);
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
        let l = self.lander.ledger();
        for k in 0..LEGS {
            w.f64(l.impulse[k]);
            w.bool(l.bottomed[k]);
            w.f64(l.peak_deflection[k]);
        }
        w.f64(l.dissipated);
        w.f64(l.work);
        w.bool(l.tipped);
        w.f64(l.tipped_time);
        w.f64(l.initial_total);
        w.f64(l.energy_scale);
        let fr = self.lander.frames();
        for b in 0..fr.based.len() {
            w.bool(fr.based[b]);
            for x in fr.base[b].iter() {
                w.f64(*x);
            }
        }
        w.u64(fr.switches);
        let d = self.lander.deck();
        w.f64(d.t_ref);
        for x in d.pos.iter().chain(d.rot.iter()).chain(d.vel.iter()).chain(d.omega.iter()) {
            w.f64(*x);
        }
        let th = self.lander.thrust();
        w.u64(th.mode as u64);
        w.f64(th.t0);
        w.f64(th.command);
        w.bool(th.cutoff.is_some());
        let (tc, tv) = th.cutoff.unwrap_or((0.0, 0.0));
        w.f64(tc);
        w.f64(tv);
        for x in self.lander.wind_force().iter() {
            w.f64(*x);
        }
        let i = &self.inputs;
        w.f64(i.thrust_command);
        w.bool(i.thrust_cutoff);
        for x in i.deck_pos.iter().chain(&i.deck_rpy).chain(&i.deck_vel).chain(&i.deck_omega) {
            w.f64(*x);
        }
        w.f64(i.wind_speed);
        w.f64(i.wind_direction_deg);
        // The outputs are a function of the state; storing them makes deserialization as cheap
        // as an in-memory restore (no recomputation of joint reactions etc.).
        write_outputs(&self.outputs, &mut w);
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
            return Err(SimError::BadState(format!("state of a model with {n} coordinates and {m} constraints, this one has {} and {}", st.ga.cur.q.len(), st.ga.cur.lam.len())));
        }
        let res: Result<(), String> = (|| {
            st.ga.read(&mut r)?;
            let l = &mut st.lander.ledger;
            for k in 0..LEGS {
                l.impulse[k] = r.finite()?;
                l.bottomed[k] = r.bool()?;
                l.peak_deflection[k] = r.finite()?;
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
            let fr = &mut st.lander.frames;
            for b in 0..fr.based.len() {
                fr.based[b] = r.bool()?;
                for x in fr.base[b].iter_mut() {
                    *x = r.finite()?;
                }
            }
            fr.switches = r.u64()?;
            fr.validate()?;
            let d = &mut st.lander.deck;
            d.t_ref = r.finite()?;
            for x in d.pos.iter_mut().chain(d.rot.iter_mut()).chain(d.vel.iter_mut()).chain(d.omega.iter_mut()) {
                *x = r.finite()?;
            }
            let th = &mut st.lander.thrust;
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
            for x in st.lander.wind_force.iter_mut() {
                *x = r.finite()?;
            }
            let i = &mut st.inputs;
            i.thrust_command = r.finite()?;
            i.thrust_cutoff = r.bool()?;
            for x in i.deck_pos.iter_mut().chain(i.deck_rpy.iter_mut()).chain(i.deck_vel.iter_mut()).chain(i.deck_omega.iter_mut()) {
                *x = r.finite()?;
            }
            i.wind_speed = r.finite()?;
            i.wind_direction_deg = r.finite()?;
            read_outputs(&mut st.outputs, &mut r)?;
            if r.remaining() != 0 {
                return Err(format!("{} trailing bytes", r.remaining()));
            }
            Ok(())
        })();
        res.map_err(SimError::BadState)?;
        if st.outputs.time != st.ga.cur.t {
            return Err(SimError::BadState(format!("outputs at t = {} but state at t = {}", st.outputs.time, st.ga.cur.t)));
        }
        self.restore_from(&st);
        Ok(())
    }

    fn update_outputs(&mut self) {
        let st = &self.ga.st.cur;
        let t = st.t;
        let lander = &mut self.lander;
        lander.set_state(&st.q, &st.v);
        let o = &mut self.outputs;
        o.time = t;
        let kc = *lander.kin(0);
        o.body_pos = kc.r.into();
        o.body_vel = kc.rd.into();
        o.body_acc = [st.qdd[0], st.qdd[1], st.qdd[2]];
        // The cabin's Cardan 1-2-3 angles in G (of its full rotation, once its angle
        // coordinates have been re-based; `math::cardan_from_matrix` for their range).
        o.body_theta = if lander.frames().based[0] { cardan_from_matrix(&kc.a).into() } else { kc.th.into() };
        let zb = kc.a * V3::z();
        o.body_tilt_deg = fmath::acos(zb.z.clamp(-1.0, 1.0)).to_degrees();
        o.body_omega = kc.omega().into();
        o.body_contact_fn = (0..CABIN_CONTACTS).map(|e| lander.cabin_contact_eval(e, t).fn_).sum();
        let mut fn_total = 0.0;
        for k in 0..LEGS {
            let sp = lander.spring_eval(k);
            let ce = lander.contact_eval(k, t);
            let (fb, fa, fc) = lander.joint_forces(k, &st.lam);
            let lo = &mut o.legs[k];
            lo.fn_ = ce.fn_;
            lo.ft = ce.ft.norm();
            lo.penetration = ce.delta.max(0.0);
            lo.in_contact = ce.delta > 0.0;
            lo.foot = ce.centre.into();
            lo.stroke = sp.s;
            lo.stroke_rate = sp.sdot;
            lo.spring_force = sp.force;
            lo.impulse = lander.ledger().impulse[k];
            lo.main_joint_force = fb.norm();
            lo.aux_joint_force = fa.norm();
            lo.foot_joint_force = fc.norm();
            lo.bottomed = lander.ledger().bottomed[k];
            lo.peak_deflection = lander.ledger().peak_deflection[k].max(lander.tip_deflection(k));
            fn_total += ce.fn_;
        }
        o.fn_total = fn_total;
        o.thrust = lander.thrust().thrust(lander.profile(), t);
        o.stability_margin = lander.stability_margin(t);
        o.tipped_over = lander.ledger().tipped || o.stability_margin < 0.0;
        o.tipped_over_time = if lander.ledger().tipped { lander.ledger().tipped_time } else if o.tipped_over { t } else { -1.0 };
        let (ke, pe, se) = lander.energies(t);
        let l = lander.ledger();
        o.energy = Energy {
            kinetic: ke,
            potential: pe,
            strain: se,
            dissipated: l.dissipated,
            work: l.work,
            residual: l.initial_total + l.work - (ke + pe + se + l.dissipated),
        };
        o.solver_steps = self.ga.st.stats.steps;
    }
}

fn write_outputs(o: &Outputs, w: &mut ByteWriter<'_>) {
    let mut f = |v: f64| w.f64(v);
    f(o.time);
    for a in [o.body_pos, o.body_vel, o.body_acc, o.body_theta, o.body_omega] {
        a.iter().for_each(|&x| f(x));
    }
    f(o.body_tilt_deg);
    f(o.body_contact_fn);
    f(o.tipped_over_time);
    for l in &o.legs {
        for x in [l.fn_, l.ft, l.penetration, l.stroke, l.stroke_rate, l.spring_force, l.impulse, l.main_joint_force, l.aux_joint_force, l.foot_joint_force, l.peak_deflection, l.fn_mean] {
            f(x);
        }
        l.foot.iter().for_each(|&x| f(x));
    }
    let e = &o.energy;
    for x in [o.fn_total, o.thrust, o.stability_margin, e.kinetic, e.potential, e.strain, e.dissipated, e.work, e.residual, o.fn_total_mean] {
        f(x);
    }
    for l in &o.legs {
        w.bool(l.in_contact);
        w.bool(l.bottomed);
    }
    w.bool(o.tipped_over);
    w.u64(o.solver_steps);
}

/// Outputs are derived values and may be non-finite (e.g. the stability margin of a degenerate
/// footprint); only the time must be finite. The state image itself is checked strictly.
fn read_outputs(o: &mut Outputs, r: &mut ByteReader<'_>) -> Result<(), String> {
    o.time = r.finite()?;
    for a in [&mut o.body_pos, &mut o.body_vel, &mut o.body_acc, &mut o.body_theta, &mut o.body_omega] {
        for x in a.iter_mut() {
            *x = r.f64()?;
        }
    }
    o.body_tilt_deg = r.f64()?;
    o.body_contact_fn = r.f64()?;
    o.tipped_over_time = r.f64()?;
    for l in o.legs.iter_mut() {
        for x in [&mut l.fn_, &mut l.ft, &mut l.penetration, &mut l.stroke, &mut l.stroke_rate, &mut l.spring_force, &mut l.impulse, &mut l.main_joint_force, &mut l.aux_joint_force, &mut l.foot_joint_force, &mut l.peak_deflection, &mut l.fn_mean] {
            *x = r.f64()?;
        }
        for x in l.foot.iter_mut() {
            *x = r.f64()?;
        }
    }
    let e = &mut o.energy;
    for x in [&mut o.fn_total, &mut o.thrust, &mut o.stability_margin, &mut e.kinetic, &mut e.potential, &mut e.strain, &mut e.dissipated, &mut e.work, &mut e.residual, &mut o.fn_total_mean] {
        *x = r.f64()?;
    }
    for l in o.legs.iter_mut() {
        l.in_contact = r.bool()?;
        l.bottomed = r.bool()?;
    }
    o.tipped_over = r.bool()?;
    o.solver_steps = r.u64()?;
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
            return Err(SimError::InvalidValue { name: n.into(), reason: format!("{v} rad: a deck tilted by more than 1 rad (57 deg) is outside the model's range") });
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
        return Err(SimError::InvalidValue { name: "deck.yaw".into(), reason: format!("{} rad: outside the accepted range |deck.yaw| <= {:e} rad", i.deck_rpy[2], INPUT_LIMITS.deck_yaw) });
    }
    if i.thrust_command > INPUT_LIMITS.thrust {
        return Err(SimError::InvalidValue { name: "thrust.command".into(), reason: format!("{} N: outside the accepted range 0..{:e} N", i.thrust_command, INPUT_LIMITS.thrust) });
    }
    if i.wind_direction_deg.abs() > INPUT_LIMITS.wind_direction {
        return Err(SimError::InvalidValue { name: "wind.direction".into(), reason: format!("{} deg: outside the accepted range |wind.direction| <= {:e} deg", i.wind_direction_deg, INPUT_LIMITS.wind_direction) });
    }
    check_finite("wind.speed", i.wind_speed)?;
    if i.wind_speed < 0.0 || i.wind_speed > 100.0 {
        return Err(SimError::InvalidValue { name: "wind.speed".into(), reason: format!("{} m/s is outside 0..100 m/s", i.wind_speed) });
    }
    check_finite("wind.direction", i.wind_direction_deg)?;
    Ok(())
}

/// Deck pose/twist and wind force from the inputs, in force from time `t`.
fn apply_environment(lander: &mut Lander, wind_enable: bool, i: &Inputs, t: f64) {
    lander.set_deck(Deck::from_inputs(t, i.deck_pos, i.deck_rpy, i.deck_vel, i.deck_omega));
    let dir = i.wind_direction_deg.to_radians();
    let f = lander.wind().force(i.wind_speed);
    lander.set_wind(wind_enable, V3::new(fmath::cos(dir), fmath::sin(dir), 0.0) * f);
}
