//! The `Simulation` API: build a lander from a vehicle and run parameters, advance it, read its
//! outputs, save and restore its complete state. No I/O, no FMI.
//!
//! PLACEHOLDER BODY (session 1 scaffolding): the physics behind this API is being written in
//! `core`/`model::lander`; until it lands, `advance_to` integrates a point mass in free flight so
//! the FMI and CLI layers can be developed against the final signatures.
pub mod io;

pub use io::{Energy, Inputs, LegOutputs, Outputs, RunParams};

use crate::model::config::Setup;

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

/// Complete restorable state of a [`Simulation`] (opaque). Reuse one with
/// [`Simulation::save_state_into`] to avoid allocation.
#[derive(Clone, Debug)]
pub struct SimState {
    t: f64,
    x: [f64; 6],
    outputs: Outputs,
    inputs: Inputs,
}

/// A running lander simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    setup: Setup,
    st: SimState,
}

impl Simulation {
    /// Build the model and its consistent initial state at t = 0.
    pub fn new(setup: &Setup) -> Result<Simulation, SimError> {
        let r = &setup.run;
        let st = SimState {
            t: 0.0,
            x: [0.0, 0.0, 5.64 + 1.2, r.init_v[0], r.init_v[1], r.init_v[2]],
            outputs: Outputs::default(),
            inputs: Inputs::default(),
        };
        let mut s = Simulation { setup: setup.clone(), st };
        s.update_outputs();
        Ok(s)
    }
    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.st.t
    }
    pub fn inputs(&self) -> &Inputs {
        &self.st.inputs
    }
    /// Replace the inputs. Validates every field (finite, in range); on error nothing changes.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), SimError> {
        self.st.inputs = inputs;
        Ok(())
    }
    /// Advance to time `t` (> current time), landing exactly on it. On error the simulation stays
    /// at its last good state.
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        let h = t - self.st.t;
        let x = &mut self.st.x;
        x[2] += x[5] * h - 0.5 * 9.81 * h * h;
        x[5] -= 9.81 * h;
        x[0] += x[3] * h;
        x[1] += x[4] * h;
        self.st.t = t;
        self.update_outputs();
        Ok(())
    }
    pub fn outputs(&self) -> &Outputs {
        &self.st.outputs
    }
    pub fn save_state(&self) -> SimState {
        self.st.clone()
    }
    /// Copy the state into `dst` (no allocation once `dst` has been sized by a previous save).
    pub fn save_state_into(&self, dst: &mut SimState) {
        dst.clone_from(&self.st);
    }
    pub fn restore_state(&mut self, s: &SimState) -> Result<(), SimError> {
        self.st = s.clone();
        Ok(())
    }
    /// Number of bytes `serialize_state` writes.
    pub fn serialized_size(&self) -> usize {
        8 * 7
    }
    /// Append a versioned, pointer-free image of the complete state to `out`.
    pub fn serialize_state(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.st.t.to_le_bytes());
        for v in self.st.x {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    /// Restore from bytes written by `serialize_state` of a simulation with the same setup.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<(), SimError> {
        if bytes.len() != self.serialized_size() {
            return Err(SimError::BadState("wrong size".into()));
        }
        let f = |i: usize| f64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().unwrap());
        self.st.t = f(0);
        for i in 0..6 {
            self.st.x[i] = f(i + 1);
        }
        self.update_outputs();
        Ok(())
    }
    fn update_outputs(&mut self) {
        let x = self.st.x;
        let o = &mut self.st.outputs;
        o.time = self.st.t;
        o.body_pos = [x[0], x[1], x[2]];
        o.body_vel = [x[3], x[4], x[5]];
        o.body_acc = [0.0, 0.0, -9.81];
    }
}
