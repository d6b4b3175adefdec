//! One instance, in safe Rust: the state machine's transitions around the model's callbacks.
//! The checks of the C boundary (pointers, arrays, the phases a function may be called in, panics)
//! are in [`crate::bodies`]; these methods are what the bodies call once those passed, and what a
//! model's tests can drive directly.
use std::ffi::CString;
use std::path::PathBuf;

use crate::envelope::{self, FmuState};
use crate::types::*;
use crate::{Context, Experiment, FmiValue, FmuModel, Logger, Phase, StepOutcome, CAT_DISCARD};

/// Result of a function's body: the status to return, or the message of an `fmi2Error`.
pub type Outcome = Result<fmi2Status, String>;

/// One FMU instance (what an `fmi2Component` points to).
#[repr(C)]
pub struct Instance<M: FmuModel> {
    /// [`Instance::MAGIC`] while the instance lives (first, for the probe of `bodies`).
    pub(crate) magic: u64,
    pub(crate) phase: Phase,
    pub(crate) log: Logger,
    /// The C strings of the last `fmi2GetString` (valid until the next one).
    strings: Vec<CString>,
    /// Scratch of the Boolean getter and setter (`fmi2Boolean` is an int).
    bools: Vec<bool>,
    /// Addresses of the FMU states this instance made (fmi2GetFMUstate/fmi2DeSerializeFMUstate)
    /// and has not freed: a state is recognised by this list alone, never by dereferencing a
    /// pointer first, on every platform; the instance frees what is left when it is freed.
    pub(crate) states: Vec<usize>,
    model: M,
}

impl<M: FmuModel> Instance<M> {
    /// The magic number of a live instance of model `M` (derived from its GUID).
    pub const MAGIC: u64 = crate::tag_of(M::GUID, 0x494e_5354_414e_4345); // "INSTANCE"

    /// A new instance in `instantiated` (the model's `instantiate`).
    pub fn new(log: Logger, resources: Option<PathBuf>) -> Result<Instance<M>, String> {
        let model = M::instantiate(resources, &log)?;
        Ok(Instance::with_model(log, model))
    }

    /// An instance in `instantiated` of an instantiated model.
    pub fn with_model(log: Logger, model: M) -> Instance<M> {
        Instance { magic: Self::MAGIC, phase: Phase::Instantiated, log, strings: Vec::new(), bools: Vec::new(), states: Vec::new(), model }
    }

    /// The state-machine phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }
    /// The importer's logger.
    pub fn log(&self) -> &Logger {
        &self.log
    }
    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }
    /// The number of FMU states this instance made and the importer has not freed (they are
    /// freed with the instance).
    pub fn live_states(&self) -> usize {
        self.states.len()
    }
    /// The model, mutable.
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// The model and its context (split borrows).
    pub(crate) fn parts(&mut self) -> (&mut M, Context<'_>) {
        (&mut self.model, Context { phase: self.phase, log: &self.log })
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Outcome {
        self.log.set_debug_logging(on, categories)?;
        Ok(fmi2OK)
    }

    /// `fmi2SetupExperiment`: the values are checked, then given to the model.
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
        if !start.is_finite() {
            return Err(format!("startTime = {start} is not finite"));
        }
        if let Some(s) = stop {
            if !s.is_finite() || s < start {
                return Err(format!("stopTime = {s} must be finite and >= startTime = {start}"));
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("tolerance = {t} must be finite and > 0"));
            }
        }
        let (m, cx) = self.parts();
        m.setup_experiment(&cx, Experiment { start, stop, tolerance })?;
        Ok(fmi2OK)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Outcome {
        let (m, cx) = self.parts();
        m.enter_initialization_mode(&cx)?;
        self.phase = Phase::InitializationMode;
        Ok(fmi2OK)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        let (m, cx) = self.parts();
        m.exit_initialization_mode(&cx)?;
        self.phase = Phase::StepComplete;
        Ok(fmi2OK)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Outcome {
        let (m, cx) = self.parts();
        m.terminate(&cx)?;
        self.phase = Phase::Terminated;
        Ok(fmi2OK)
    }

    /// `fmi2Reset`: the model back to a fresh instance (same name, logger, resources and logging
    /// settings), in `instantiated`.
    pub fn reset(&mut self) -> Outcome {
        let (m, cx) = self.parts();
        m.reset(&cx)?;
        self.phase = Phase::Instantiated;
        Ok(fmi2OK)
    }

    /// `fmi2Get<Type>` of one of the four value types.
    pub fn get<T: FmiValue>(&mut self, vr: &[u32], out: &mut [T]) -> Outcome {
        let (m, cx) = self.parts();
        T::model_get(m, &cx, vr, out)?;
        Ok(fmi2OK)
    }

    /// `fmi2Set<Type>` of one of the four value types.
    pub fn set<T: FmiValue>(&mut self, vr: &[u32], v: &[T]) -> Outcome {
        let (m, cx) = self.parts();
        T::model_set(m, &cx, vr, v)?;
        Ok(fmi2OK)
    }

    /// `fmi2DoStep`: `fmi2OK` in `stepComplete`, or `fmi2Discard` (logged) in `stepFailed`.
    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Outcome {
        if !t.is_finite() || !h.is_finite() {
            return Err(format!("currentCommunicationPoint = {t}, communicationStepSize = {h}: not finite"));
        }
        if h <= 0.0 {
            return Err(format!("communicationStepSize = {h} must be > 0"));
        }
        let (m, cx) = self.parts();
        match m.do_step(&cx, t, h, no_set_prior)? {
            StepOutcome::Completed => {
                self.phase = Phase::StepComplete;
                Ok(fmi2OK)
            }
            StepOutcome::Discard { message } => {
                self.phase = Phase::StepFailed;
                self.log.log(fmi2Discard, CAT_DISCARD, &message);
                Ok(fmi2Discard)
            }
        }
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> f64 {
        self.model.last_successful_time()
    }

    /// `fmi2GetFMUstate` into `dst` (reusing its allocations).
    pub fn get_state(&mut self, dst: &mut FmuState<M>) -> Outcome {
        dst.phase = self.phase;
        dst.image_valid = false;
        let (m, cx) = self.parts();
        m.save_state(&cx, &mut dst.payload)?;
        Ok(fmi2OK)
    }

    /// `fmi2SetFMUstate`: the model's state, then the phase saved with it.
    pub fn set_state(&mut self, st: &FmuState<M>) -> Outcome {
        let (m, cx) = self.parts();
        m.restore_state(&cx, &st.payload)?;
        self.phase = st.phase;
        Ok(fmi2OK)
    }

    /// Fill the serialized image of `st` (`fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`);
    /// kept until the state is saved into again.
    pub fn serialize_state(&mut self, st: &mut FmuState<M>) -> Result<(), String> {
        if st.image_valid {
            return Ok(());
        }
        let mut out = std::mem::take(&mut st.image);
        let (m, cx) = self.parts();
        let r = envelope::encode(m, &cx, st.phase, &st.payload, &mut out);
        st.image = out;
        r?;
        st.image_valid = true;
        Ok(())
    }

    /// `fmi2DeSerializeFMUstate`: decode and check `bytes` into `dst` (reusing its allocations);
    /// on error `dst` is unchanged.
    pub fn deserialize_state(&mut self, bytes: &[u8], dst: &mut FmuState<M>) -> Outcome {
        let (phase, payload) = envelope::decode::<M>(bytes)?;
        let (m, cx) = self.parts();
        m.deserialize_state(&cx, payload, phase, &mut dst.payload)?;
        dst.phase = phase;
        dst.image.clear();
        dst.image.extend_from_slice(bytes);
        dst.image_valid = true;
        Ok(fmi2OK)
    }

    pub(crate) fn take_bools(&mut self, n: usize) -> Vec<bool> {
        let mut b = std::mem::take(&mut self.bools);
        b.clear();
        b.resize(n, false);
        b
    }
    pub(crate) fn put_bools(&mut self, b: Vec<bool>) {
        self.bools = b;
    }
    pub(crate) fn keep_strings(&mut self, s: Vec<CString>) {
        self.strings = s;
    }
}
