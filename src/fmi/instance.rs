//! One FMU instance: the FMI state machine over a `Config` and a `Simulation`. Safe code; the C
//! boundary (pointers, panics) is in `super`.
use std::ffi::CString;
use std::path::{Path, PathBuf};

use super::state::{self, apply_params, is_fmu_parameter, tolerance_in_force, Experiment, FmuState, ParamSet, Val, ACCEPT_MASTER_TOLERANCE};
use super::types::*;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, Outputs, SimError, SimState, Simulation};
use crate::vars::{self, Causality, VarType, VARIABLES};

// FMI state-machine states, one bit each (as the Modelica Reference FMUs).
pub const INSTANTIATED: u32 = 1 << 0;
pub const INIT_MODE: u32 = 1 << 1;
pub const STEP_COMPLETE: u32 = 1 << 2;
pub const STEP_IN_PROGRESS: u32 = 1 << 3;
pub const STEP_FAILED: u32 = 1 << 4;
pub const STEP_CANCELED: u32 = 1 << 5;
pub const TERMINATED: u32 = 1 << 6;
pub const ERROR: u32 = 1 << 7;
pub const FATAL: u32 = 1 << 8;

/// States in which each function may be called (FMI 2.0 standard, section 4.2.4, table of the
/// co-simulation state machine).
pub mod mask {
    use super::*;
    pub const ALIVE: u32 =
        INSTANTIATED | INIT_MODE | STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const SET_DEBUG_LOGGING: u32 = ALIVE;
    pub const SETUP_EXPERIMENT: u32 = INSTANTIATED;
    pub const ENTER_INIT: u32 = INSTANTIATED;
    pub const EXIT_INIT: u32 = INIT_MODE;
    pub const TERMINATE: u32 = STEP_COMPLETE | STEP_FAILED | STEP_CANCELED;
    pub const RESET: u32 = ALIVE & !STEP_IN_PROGRESS;
    pub const GET: u32 = INIT_MODE | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const SET: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE;
    pub const FMU_STATE: u32 = ALIVE & !STEP_IN_PROGRESS;
    pub const DIRECTIONAL: u32 = INIT_MODE | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const SET_INPUT_DERIVATIVES: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE;
    pub const GET_OUTPUT_DERIVATIVES: u32 = STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const DO_STEP: u32 = STEP_COMPLETE;
    pub const CANCEL_STEP: u32 = STEP_IN_PROGRESS;
    pub const STATUS: u32 = STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | STEP_CANCELED | TERMINATED;
}

/// Name of a state (for messages).
pub fn phase_name(p: u32) -> &'static str {
    match p {
        INSTANTIATED => "instantiated",
        INIT_MODE => "initializationMode",
        STEP_COMPLETE => "stepComplete",
        STEP_IN_PROGRESS => "stepInProgress",
        STEP_FAILED => "stepFailed",
        STEP_CANCELED => "stepCanceled",
        TERMINATED => "terminated",
        ERROR => "error",
        FATAL => "fatal",
        _ => "invalid",
    }
}

/// Phases a saved state may carry.
pub fn restorable_phase(p: u32) -> bool {
    [INSTANTIATED, INIT_MODE, STEP_COMPLETE, STEP_FAILED, STEP_CANCELED, TERMINATED, ERROR].contains(&p)
}

// Log category bits (order of `vars::LOG_CATEGORIES`).
pub const CAT_EVENTS: u32 = 1 << 0;
pub const CAT_WARNING: u32 = 1 << 1;
pub const CAT_DISCARD: u32 = 1 << 2;
pub const CAT_ERROR: u32 = 1 << 3;
pub const CAT_FATAL: u32 = 1 << 4;
pub const CAT_ALL: u32 = 1 << 5;
pub const CAT_CONTACT: u32 = 1 << 6;
pub const CAT_SOLVER: u32 = 1 << 7;
const CAT_EVERY: u32 = (1 << vars::LOG_CATEGORIES.len()) - 1;

/// The importer's logger, copied at instantiation.
pub struct Logger {
    pub(crate) cb: fmi2CallbackLogger,
    pub(crate) env: fmi2ComponentEnvironment,
    pub(crate) name: CString,
    pub(crate) on: bool,
    pub(crate) mask: u32,
}

impl Logger {
    /// Send `msg` (as data: the format is "%s") with `status` in category bit `cat`.
    /// Messages with a non-OK status are always sent; others only with debug logging on and the
    /// category enabled.
    pub fn log(&self, status: fmi2Status, cat: u32, msg: &str) {
        let important = status != fmi2OK;
        if !(important || self.enabled(cat)) {
            return;
        }
        let Some(f) = self.cb else { return };
        let idx = cat.trailing_zeros() as usize;
        let cat_name = vars::LOG_CATEGORIES.get(idx).copied().unwrap_or("logAll");
        let cat_c = CString::new(cat_name).unwrap_or_default();
        let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        super::call_logger(f, self.env, &self.name, status, &cat_c, &text);
    }
    /// Whether messages of category `cat` would be sent (to skip formatting them).
    pub fn enabled(&self, cat: u32) -> bool {
        self.on && (self.mask & (cat | CAT_ALL)) != 0
    }
}

pub(crate) const INSTANCE_MAGIC: u64 = 0x544f_5543_4844_574e; // "TOUCHDWN"

/// One FMU instance.
pub struct Instance {
    pub(crate) magic: u64,
    pub(crate) log: Logger,
    pub(crate) phase: u32,
    resources: Option<PathBuf>,
    params: ParamSet,
    config: Config,
    exp: Experiment,
    sim: Option<Simulation>,
    inputs: Inputs,
    last_successful_time: f64,
    strings: Vec<CString>,
    scratch: Option<SimState>,
    /// Addresses of the FMU states this instance made (fmi2GetFMUstate/fmi2DeSerializeFMUstate)
    /// and has not freed: a state is recognised by this list alone, never by dereferencing a
    /// pointer first, on every platform; the instance frees what is left when it is freed.
    pub(crate) states: Vec<usize>,
}

type R = Result<fmi2Status, String>;

impl Instance {
    /// A new instance in state `instantiated`, with the vehicle of `resources/vehicle.toml`.
    pub fn new(log: Logger, resources: Option<PathBuf>) -> Result<Instance, String> {
        let params = ParamSet::default();
        let exp = Experiment::default();
        let (config, warn) = build_config(resources.as_deref(), &params, &exp)?;
        match warn {
            Some(w) => log.log(fmi2Warning, CAT_WARNING, &w),
            None if log.enabled(CAT_EVENTS) => {
                if let Some(f) = resources.as_deref().map(|r| r.join("vehicle.toml")) {
                    log.log(fmi2OK, CAT_EVENTS, &format!("vehicle description read from {}", f.display()));
                }
            }
            None => {}
        }
        Ok(Instance {
            magic: INSTANCE_MAGIC,
            log,
            phase: INSTANTIATED,
            resources,
            params,
            config,
            exp,
            sim: None,
            inputs: Inputs::default(),
            last_successful_time: 0.0,
            strings: Vec::new(),
            scratch: None,
            states: Vec::new(),
        })
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> R {
        let mut m = 0;
        for c in categories {
            let i = vars::LOG_CATEGORIES
                .iter()
                .position(|k| k == c)
                .ok_or_else(|| format!("unknown log category `{c}` (known: {})", vars::LOG_CATEGORIES.join(", ")))?;
            m |= 1 << i;
        }
        self.log.on = on;
        if categories.is_empty() {
            self.log.mask = CAT_EVERY;
        } else if on {
            self.log.mask = m;
        } else {
            self.log.mask &= !m;
            self.log.on = self.log.mask != 0 && self.log.on;
        }
        Ok(fmi2OK)
    }

    pub fn setup_experiment(&mut self, tol: Option<f64>, start: f64, stop: Option<f64>) -> R {
        if !start.is_finite() {
            return Err(format!("startTime = {start} is not finite"));
        }
        if let Some(s) = stop {
            if !s.is_finite() || s < start {
                return Err(format!("stopTime = {s} must be finite and >= startTime = {start}"));
            }
        }
        if let Some(t) = tol {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("tolerance = {t} must be finite and > 0"));
            }
        }
        let exp = Experiment { start, stop, tolerance: tol };
        if tol != self.exp.tolerance && !self.params.is_explicit("solver.tolerance") {
            // the experiment's tolerance may replace the parameter's default (tolerance_in_force)
            let (config, _) = build_config(self.resources.as_deref(), &self.params, &exp)?;
            self.config = config;
            self.sim = None;
        }
        self.exp = exp;
        if self.log.enabled(CAT_EVENTS) {
            let msg = self.tolerance_choice().1;
            self.log.log(fmi2OK, CAT_EVENTS, &format!("fmi2SetupExperiment: {msg}"));
        }
        Ok(fmi2OK)
    }

    /// The integrator tolerance in force and why (interface.md `solver.tolerance`).
    fn tolerance_choice(&self) -> (f64, String) {
        let explicit = self.params.explicit.iter().find(|(i, _)| VARIABLES[*i].name == "solver.tolerance").and_then(|(_, v)| match v {
            Val::Real(x) => Some(*x),
            _ => None,
        });
        let default = touchdown_sim::config::Config::reference().get("solver.tolerance").ok().and_then(|v| v.as_real()).unwrap_or(f64::NAN);
        tolerance_in_force(default, explicit, &self.params, &self.exp)
    }

    pub fn enter_initialization_mode(&mut self) -> R {
        self.phase = INIT_MODE;
        Ok(fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> R {
        self.ensure_sim()?;
        self.phase = STEP_COMPLETE;
        self.last_successful_time = self.exp.start;
        if self.log.enabled(CAT_EVENTS) {
            let sim = self.sim.as_mut().unwrap();
            let gaps = sim.footpad_gaps();
            let low = (0..4).min_by(|&a, &b| gaps[a].total_cmp(&gaps[b])).unwrap_or(0);
            let (i, b) = (&self.inputs, sim.outputs().body_pos);
            self.log.log(
                fmi2OK,
                CAT_EVENTS,
                &format!(
                    "vehicle placed on the deck pose in force: lowest footpad leg {} is {} m above the deck plane (init.clearance = {} m; deck origin ({}, {}, {}) m, roll {} rad, pitch {} rad, yaw {} rad); cabin CoM at ({}, {}, {}) m; initial velocities in G",
                    low + 1,
                    gaps[low],
                    sim.setup().run.init_clearance,
                    i.deck_pos[0],
                    i.deck_pos[1],
                    i.deck_pos[2],
                    i.deck_rpy[0],
                    i.deck_rpy[1],
                    i.deck_rpy[2],
                    b[0],
                    b[1],
                    b[2]
                ),
            );
            self.log.log(fmi2OK, CAT_EVENTS, &format!("integrator tolerance: {}", self.tolerance_choice().1));
            let sim = self.sim.as_ref().unwrap();
            let r = &sim.setup().run;
            self.log.log(
                fmi2OK,
                CAT_EVENTS,
                &format!(
                    "initialized: case {}, modes {}, thrust.mode {}, wind {}; {} dependent constraint equations found and eliminated",
                    r.case,
                    r.modes,
                    r.thrust_mode,
                    r.wind_enable,
                    sim.lander().dependent_rows()
                ),
            );
        }
        Ok(fmi2OK)
    }

    pub fn terminate(&mut self) -> R {
        self.phase = TERMINATED;
        Ok(fmi2OK)
    }

    /// Back to a fresh `instantiated` instance (same name, logger, resources and logging settings).
    pub fn reset(&mut self) -> R {
        let params = ParamSet::default();
        let exp = Experiment::default();
        let (config, _) = build_config(self.resources.as_deref(), &params, &exp)?;
        self.params = params;
        self.exp = exp;
        self.config = config;
        self.sim = None;
        self.inputs = Inputs::default();
        self.last_successful_time = 0.0;
        self.phase = INSTANTIATED;
        Ok(fmi2OK)
    }

    /// Build the simulation from the current configuration and inputs if there is none: the
    /// vehicle is placed relative to the deck pose of the inputs in force (interface.md
    /// `init.clearance`).
    fn ensure_sim(&mut self) -> Result<(), String> {
        if self.sim.is_none() {
            let setup = self.config.resolve().map_err(|e| e.to_string())?;
            self.sim = Some(Simulation::with_inputs(&setup, self.inputs).map_err(|e| e.to_string())?);
        }
        Ok(())
    }

    fn outputs(&mut self) -> Result<&Outputs, String> {
        if self.sim.is_none() {
            if self.phase == INIT_MODE {
                self.ensure_sim()?;
            } else {
                return Err("no simulation (initialisation failed or not done)".into());
            }
        }
        Ok(self.sim.as_ref().unwrap().outputs())
    }

    fn lookup(ty: VarType, vr: u32) -> Result<usize, String> {
        vars::index_of(ty, vr).ok_or_else(|| format!("no {ty:?} variable has value reference {vr}"))
    }

    fn param(&self, idx: usize) -> Result<ParamValue, String> {
        let v = &VARIABLES[idx];
        if v.name == "vehicle" {
            return Ok(ParamValue::String(self.params.vehicle.clone()));
        }
        if v.name == ACCEPT_MASTER_TOLERANCE {
            return Ok(ParamValue::Boolean(self.params.accept_master_tolerance()));
        }
        self.config.get(v.name).map_err(|e| e.to_string())
    }

    pub fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> R {
        if vr.iter().any(|&r| vars::get_real_output(&Outputs::default(), r).is_some()) {
            self.outputs()?;
        }
        for (k, &r) in vr.iter().enumerate() {
            let idx = Self::lookup(VarType::Real, r)?;
            out[k] = match VARIABLES[idx].causality {
                Causality::Parameter => match self.param(idx)? {
                    ParamValue::Real(x) => x,
                    p => return Err(format!("`{}`: Config returned {p:?}", VARIABLES[idx].name)),
                },
                Causality::Input => vars::get_real_input(&self.inputs, r).unwrap_or(f64::NAN),
                Causality::Output => vars::get_real_output(self.sim.as_ref().unwrap().outputs(), r).unwrap_or(f64::NAN),
            };
        }
        Ok(fmi2OK)
    }

    pub fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> R {
        if vr.iter().any(|&r| vars::get_integer_output(&Outputs::default(), r).is_some()) {
            self.outputs()?;
        }
        for (k, &r) in vr.iter().enumerate() {
            let idx = Self::lookup(VarType::Integer, r)?;
            out[k] = match VARIABLES[idx].causality {
                Causality::Parameter => match self.param(idx)? {
                    ParamValue::Integer(x) => x,
                    p => return Err(format!("`{}`: Config returned {p:?}", VARIABLES[idx].name)),
                },
                Causality::Input => vars::get_integer_input(&self.inputs, r).unwrap_or(0),
                Causality::Output => vars::get_integer_output(self.sim.as_ref().unwrap().outputs(), r).unwrap_or(0),
            };
        }
        Ok(fmi2OK)
    }

    pub fn get_boolean(&mut self, vr: &[u32], out: &mut [fmi2Boolean]) -> R {
        if vr.iter().any(|&r| vars::get_boolean_output(&Outputs::default(), r).is_some()) {
            self.outputs()?;
        }
        for (k, &r) in vr.iter().enumerate() {
            let idx = Self::lookup(VarType::Boolean, r)?;
            let b = match VARIABLES[idx].causality {
                Causality::Parameter => match self.param(idx)? {
                    ParamValue::Boolean(x) => x,
                    p => return Err(format!("`{}`: Config returned {p:?}", VARIABLES[idx].name)),
                },
                Causality::Input => vars::get_boolean_input(&self.inputs, r).unwrap_or(false),
                Causality::Output => vars::get_boolean_output(self.sim.as_ref().unwrap().outputs(), r).unwrap_or(false),
            };
            out[k] = b as fmi2Boolean;
        }
        Ok(fmi2OK)
    }

    /// String values; the pointers stay valid until the next `get_string` on this instance.
    pub fn get_string(&mut self, vr: &[u32], out: &mut [fmi2String]) -> R {
        let mut strings = Vec::with_capacity(vr.len());
        for &r in vr {
            let idx = Self::lookup(VarType::String, r)?;
            let s = match self.param(idx)? {
                ParamValue::String(s) => s,
                p => return Err(format!("`{}`: Config returned {p:?}", VARIABLES[idx].name)),
            };
            strings.push(CString::new(s).map_err(|_| "string contains NUL".to_string())?);
        }
        self.strings = strings;
        for (k, s) in self.strings.iter().enumerate() {
            out[k] = s.as_ptr();
        }
        Ok(fmi2OK)
    }

    /// Check that variable `idx` may be set now.
    fn settable(&self, idx: usize) -> Result<(), String> {
        let v = &VARIABLES[idx];
        match v.causality {
            Causality::Output => Err(format!("`{}` is an output and cannot be set", v.name)),
            Causality::Parameter if self.phase & (INSTANTIATED | INIT_MODE) == 0 => Err(format!(
                "`{}` is a fixed parameter: it can be set only before fmi2ExitInitializationMode (state is {})",
                v.name,
                phase_name(self.phase)
            )),
            _ => Ok(()),
        }
    }

    /// Apply new parameter values atomically (all or none).
    fn set_params(&mut self, new: Vec<(usize, Val)>) -> Result<(), String> {
        if new.is_empty() {
            return Ok(());
        }
        let old = self.params.clone();
        let mut failed = None;
        let mut fmu_level = false;
        for (idx, v) in &new {
            let name = VARIABLES[*idx].name;
            if is_fmu_parameter(name) {
                fmu_level = true;
            } else if let Err(e) = self.config.set(name, v.to_param()) {
                failed = Some(e.to_string());
                break;
            }
            self.params.record(*idx, v.clone());
        }
        if failed.is_none() && fmu_level {
            // an FMU-level parameter changes how the settings map onto the model: rebuild
            match build_config(self.resources.as_deref(), &self.params, &self.exp) {
                Ok((c, _)) => self.config = c,
                Err(e) => failed = Some(e),
            }
        }
        if let Some(e) = failed {
            // rebuild the configuration as it was before this call
            self.params = old;
            if let Ok((c, _)) = build_config(self.resources.as_deref(), &self.params, &self.exp) {
                self.config = c;
            }
            return Err(e);
        }
        self.sim = None; // rebuilt from the new configuration when needed
        Ok(())
    }

    fn set_inputs_checked(&mut self, cand: Inputs) -> Result<(), String> {
        if self.phase & (INSTANTIATED | INIT_MODE) != 0 {
            // Before the end of initialisation the inputs are initial values: a simulation built
            // already (outputs read in initialisation mode) is built again with them, so the
            // vehicle is placed on the deck pose in force when initialisation ends.
            touchdown_sim::check_inputs(&cand).map_err(|e| e.to_string())?;
            self.sim = None;
        } else if let Some(sim) = self.sim.as_mut() {
            sim.set_inputs(cand).map_err(|e| e.to_string())?;
        }
        self.inputs = cand;
        Ok(())
    }

    pub fn set_real(&mut self, vr: &[u32], val: &[f64]) -> R {
        let mut cand = self.inputs;
        let mut new = Vec::new();
        for (&r, &x) in vr.iter().zip(val) {
            let idx = Self::lookup(VarType::Real, r)?;
            self.settable(idx)?;
            if !x.is_finite() {
                return Err(format!("`{}` = {x} rejected: not a finite number", VARIABLES[idx].name));
            }
            match VARIABLES[idx].causality {
                Causality::Input => {
                    vars::set_real_input(&mut cand, r, x);
                }
                _ => new.push((idx, Val::Real(x))),
            }
        }
        if cand != self.inputs {
            self.set_inputs_checked(cand)?;
        }
        self.set_params(new)?;
        Ok(fmi2OK)
    }

    pub fn set_integer(&mut self, vr: &[u32], val: &[i32]) -> R {
        let mut cand = self.inputs;
        let mut new = Vec::new();
        for (&r, &x) in vr.iter().zip(val) {
            let idx = Self::lookup(VarType::Integer, r)?;
            self.settable(idx)?;
            match VARIABLES[idx].causality {
                Causality::Input => {
                    vars::set_integer_input(&mut cand, r, x);
                }
                _ => new.push((idx, Val::Integer(x))),
            }
        }
        if cand != self.inputs {
            self.set_inputs_checked(cand)?;
        }
        self.set_params(new)?;
        Ok(fmi2OK)
    }

    pub fn set_boolean(&mut self, vr: &[u32], val: &[fmi2Boolean]) -> R {
        let mut cand = self.inputs;
        let mut new = Vec::new();
        for (&r, &x) in vr.iter().zip(val) {
            let idx = Self::lookup(VarType::Boolean, r)?;
            self.settable(idx)?;
            match VARIABLES[idx].causality {
                Causality::Input => {
                    vars::set_boolean_input(&mut cand, r, x != 0);
                }
                _ => new.push((idx, Val::Boolean(x != 0))),
            }
        }
        if cand != self.inputs {
            self.set_inputs_checked(cand)?;
        }
        self.set_params(new)?;
        Ok(fmi2OK)
    }

    pub fn set_string(&mut self, vr: &[u32], val: &[String]) -> R {
        let mut new = Vec::new();
        let mut vehicle = None;
        for (&r, x) in vr.iter().zip(val) {
            let idx = Self::lookup(VarType::String, r)?;
            self.settable(idx)?;
            if VARIABLES[idx].name == "vehicle" {
                vehicle = Some(x.clone());
            } else {
                new.push((idx, Val::String(x.clone())));
            }
        }
        if let Some(v) = vehicle {
            let mut p = self.params.clone();
            p.vehicle = v;
            let (config, warn) = build_config(self.resources.as_deref(), &p, &self.exp).map_err(|e| format!("`vehicle`: {e}"))?;
            if let Some(w) = warn {
                self.log.log(fmi2Warning, CAT_WARNING, &w);
            }
            self.params = p;
            self.config = config;
            self.sim = None;
        }
        self.set_params(new)?;
        Ok(fmi2OK)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> R {
        if !t.is_finite() || !h.is_finite() {
            return Err(format!("currentCommunicationPoint = {t}, communicationStepSize = {h}: not finite"));
        }
        if h <= 0.0 {
            return Err(format!("communicationStepSize = {h} must be > 0"));
        }
        let start = self.exp.start;
        let sim = self.sim.as_mut().ok_or("no simulation")?;
        let now = start + sim.time();
        let tol = 1e-9 * now.abs().max(1.0);
        if (t - now).abs() > tol {
            return Err(format!("currentCommunicationPoint = {t} s does not match the FMU's time {now} s"));
        }
        if let Some(stop) = self.exp.stop {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!("t + h = {} s is beyond the stop time {stop} s", t + h));
            }
        }
        let target = (t - start) + h;
        if target <= sim.time() {
            // h is below the resolution of the time at t (e.g. 1e-17 s at t = 3 s): time cannot
            // advance, so neither does the state. Every h > 0 succeeds (interface.md).
            if self.log.enabled(CAT_SOLVER) {
                self.log.log(fmi2OK, CAT_SOLVER, &format!("step of {h} s at t = {t} s is below the time resolution: nothing to integrate"));
            }
            return Ok(fmi2OK);
        }
        let contacts_before = contacts(sim.outputs());
        let steps_before = sim.outputs().solver_steps;
        match sim.advance_to(target) {
            Ok(()) => {
                self.phase = STEP_COMPLETE;
                self.last_successful_time = start + sim.time();
                let o = sim.outputs();
                if self.log.enabled(CAT_CONTACT) {
                    let after = contacts(o);
                    for k in 0..4 {
                        if after[k] != contacts_before[k] {
                            let what = if after[k] { "touched down" } else { "lifted off" };
                            let msg = format!("leg {} {what} in ({t}, {}] s, Fn = {} N", k + 1, t + h, o.legs[k].fn_);
                            self.log.log(fmi2OK, CAT_CONTACT, &msg);
                        }
                    }
                }
                if self.log.enabled(CAT_SOLVER) {
                    let msg = format!(
                        "step to {} s: {} internal steps ({} in total)",
                        t + h,
                        o.solver_steps.saturating_sub(steps_before),
                        o.solver_steps
                    );
                    self.log.log(fmi2OK, CAT_SOLVER, &msg);
                }
                Ok(fmi2OK)
            }
            Err(SimError::StepFailed { t_good, t_fail, reason }) => {
                self.last_successful_time = start + sim.time();
                self.phase = STEP_FAILED;
                self.log.log(
                    fmi2Discard,
                    CAT_DISCARD,
                    &format!(
                        "fmi2DoStep: integration failed at t = {} s ({reason}); the FMU stays at its last good state t = {} s (fmi2LastSuccessfulTime)",
                        start + t_fail,
                        start + t_good
                    ),
                );
                Ok(fmi2Discard)
            }
            Err(e) => Err(e.to_string()),
        }
    }

    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    // ------------------------------ FMU state ------------------------------

    /// Whether the instance's current simulation was built from the same settings as `p`/`exp`.
    fn same_setup(&self, p: &ParamSet, exp: &Experiment) -> bool {
        self.sim.is_some() && self.params == *p && self.exp.tolerance == exp.tolerance
    }

    /// Save the complete state into `dst` (reusing its allocations).
    pub fn get_state(&mut self, dst: &mut FmuState) -> R {
        dst.phase = self.phase;
        dst.params.clone_from(&self.params);
        dst.exp = self.exp;
        dst.inputs = self.inputs;
        dst.last_successful_time = self.last_successful_time;
        dst.cache_valid = false;
        match (&self.sim, &mut dst.sim) {
            (Some(sim), Some(s)) => {
                sim.save_state_into(s);
                dst.has_sim = true;
            }
            (Some(sim), slot) => {
                *slot = Some(sim.save_state());
                dst.has_sim = true;
            }
            (None, _) => dst.has_sim = false,
        }
        Ok(fmi2OK)
    }

    /// Restore a saved state (all or nothing).
    pub fn set_state(&mut self, st: &FmuState) -> R {
        if st.has_sim {
            let s = st.sim.as_ref().ok_or("corrupt FMU state (no simulation)")?;
            if self.same_setup(&st.params, &st.exp) {
                let sim = self.sim.as_mut().unwrap();
                sim.restore_state(s).map_err(|e| e.to_string())?;
                if *sim.inputs() != st.inputs {
                    sim.set_inputs(st.inputs).map_err(|e| e.to_string())?;
                }
            } else {
                let (config, _) = build_config(self.resources.as_deref(), &st.params, &st.exp)?;
                let mut sim = make_sim(&config)?;
                sim.restore_state(s).map_err(|e| e.to_string())?;
                if *sim.inputs() != st.inputs {
                    sim.set_inputs(st.inputs).map_err(|e| e.to_string())?;
                }
                self.config = config;
                self.sim = Some(sim);
            }
        } else {
            if self.params != st.params || self.exp.tolerance != st.exp.tolerance {
                let (config, _) = build_config(self.resources.as_deref(), &st.params, &st.exp)?;
                self.config = config;
            }
            self.sim = None;
        }
        self.params.clone_from(&st.params);
        self.exp = st.exp;
        self.inputs = st.inputs;
        self.last_successful_time = st.last_successful_time;
        self.phase = st.phase;
        Ok(fmi2OK)
    }

    /// Fill `st.cache` with the serialized image of `st`.
    pub fn serialize_state(&mut self, st: &mut FmuState) -> Result<(), String> {
        if st.cache_valid {
            return Ok(());
        }
        let mut sim_bytes = Vec::new();
        if st.has_sim {
            let s = st.sim.as_ref().ok_or("corrupt FMU state (no simulation)")?;
            if self.same_setup(&st.params, &st.exp) {
                let sim = self.sim.as_mut().unwrap();
                let mut backup = self.scratch.take().unwrap_or_else(|| sim.save_state());
                sim.save_state_into(&mut backup);
                let r = sim.restore_state(s);
                if r.is_ok() {
                    sim.serialize_state(&mut sim_bytes);
                }
                let back = sim.restore_state(&backup);
                self.scratch = Some(backup);
                r.and(back).map_err(|e| e.to_string())?;
            } else {
                let (config, _) = build_config(self.resources.as_deref(), &st.params, &st.exp)?;
                let mut tmp = make_sim(&config)?;
                tmp.restore_state(s).map_err(|e| e.to_string())?;
                tmp.serialize_state(&mut sim_bytes);
            }
        }
        let mut out = std::mem::take(&mut st.cache);
        state::encode(st, &sim_bytes, &mut out);
        st.cache = out;
        st.cache_valid = true;
        Ok(())
    }

    /// Decode and check an image into `dst` (reusing its allocations).
    pub fn deserialize_state(&mut self, bytes: &[u8], dst: &mut FmuState) -> R {
        let d = state::decode(bytes, restorable_phase)?;
        if d.has_sim && d.phase == INSTANTIATED {
            return Err("state in `instantiated` cannot have a simulation".into());
        }
        if d.has_sim {
            if self.same_setup(&d.params, &d.exp) {
                let sim = self.sim.as_mut().unwrap();
                let mut backup = self.scratch.take().unwrap_or_else(|| sim.save_state());
                sim.save_state_into(&mut backup);
                let r = sim.deserialize_state(d.sim_bytes);
                if r.is_ok() {
                    match &mut dst.sim {
                        Some(s) => sim.save_state_into(s),
                        slot => *slot = Some(sim.save_state()),
                    }
                }
                let back = sim.restore_state(&backup);
                self.scratch = Some(backup);
                r.and(back).map_err(|e| e.to_string())?;
            } else {
                let (config, _) = build_config(self.resources.as_deref(), &d.params, &d.exp)?;
                let mut tmp = make_sim(&config)?;
                tmp.deserialize_state(d.sim_bytes).map_err(|e| e.to_string())?;
                dst.sim = Some(tmp.save_state());
            }
        } else {
            // check that the settings are usable here
            build_config(self.resources.as_deref(), &d.params, &d.exp)?;
        }
        dst.phase = d.phase;
        dst.has_sim = d.has_sim;
        dst.params = d.params;
        dst.exp = d.exp;
        dst.inputs = d.inputs;
        dst.last_successful_time = d.last_successful_time;
        dst.cache.clear();
        dst.cache.extend_from_slice(bytes);
        dst.cache_valid = true;
        Ok(fmi2OK)
    }
}

fn contacts(o: &Outputs) -> [bool; 4] {
    [o.legs[0].in_contact, o.legs[1].in_contact, o.legs[2].in_contact, o.legs[3].in_contact]
}

fn make_sim(config: &Config) -> Result<Simulation, String> {
    let setup = config.resolve().map_err(|e| e.to_string())?;
    Simulation::new(&setup).map_err(|e| e.to_string())
}

/// Where a `vehicle` parameter value points: absolute as given; relative to the working directory,
/// or else to the FMU's resources directory.
fn vehicle_path(resources: Option<&Path>, v: &str) -> PathBuf {
    let p = PathBuf::from(v);
    if p.is_relative() && !p.exists() {
        if let Some(r) = resources {
            return r.join(p);
        }
    }
    p
}

/// The configuration for these settings: the vehicle file (the `vehicle` parameter, else
/// `resources/vehicle.toml`, else the built-in reference, with a warning), then the explicit
/// settings, then the experiment's tolerance.
pub fn build_config(resources: Option<&Path>, p: &ParamSet, exp: &Experiment) -> Result<(Config, Option<String>), String> {
    let mut warn = None;
    let mut config = if !p.vehicle.is_empty() {
        Config::from_vehicle_file(&vehicle_path(resources, &p.vehicle)).map_err(|e| e.to_string())?
    } else {
        match resources.map(|r| r.join("vehicle.toml")) {
            Some(f) if f.exists() => Config::from_vehicle_file(&f).map_err(|e| e.to_string())?,
            Some(f) => {
                warn = Some(format!("{} not found: using the built-in reference vehicle", f.display()));
                Config::reference()
            }
            None => {
                warn = Some("no fmuResourceLocation: using the built-in reference vehicle".to_string());
                Config::reference()
            }
        }
    };
    apply_params(&mut config, p, exp).map_err(|e| e.to_string())?;
    Ok((config, warn))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vars::vr;

    fn inst() -> Instance {
        let log = Logger { cb: None, env: std::ptr::null_mut(), name: CString::new("t").unwrap(), on: false, mask: 0 };
        Instance::new(log, Some(crate::packaging::repo_resources())).unwrap()
    }

    fn real(i: &mut Instance, r: u32) -> f64 {
        let mut x = [0.0];
        i.get_real(&[r], &mut x).unwrap();
        x[0]
    }

    /// interface.md's rule: a master's tolerance replaces the default only when tighter, or with
    /// `solver.acceptMasterTolerance`; an explicit `solver.tolerance` always wins; a tolerance
    /// outside the usable range is rejected at setup. (Before: OMSimulator's 1e-4 replaced 1e-6.)
    #[test]
    fn a_master_tolerance_replaces_the_default_only_when_tighter_or_accepted() {
        let tol_after = |explicit: Option<f64>, accept: bool, master: Option<f64>| {
            let mut a = inst();
            if accept {
                a.set_boolean(&[vr::SOLVER_ACCEPT_MASTER_TOLERANCE], &[1]).unwrap();
            }
            if let Some(x) = explicit {
                a.set_real(&[vr::SOLVER_TOLERANCE], &[x]).unwrap();
            }
            a.setup_experiment(master, 0.0, None).unwrap();
            a.enter_initialization_mode().unwrap();
            let mut b = [0];
            a.get_boolean(&[vr::SOLVER_ACCEPT_MASTER_TOLERANCE], &mut b).unwrap();
            assert_eq!(b[0] != 0, accept);
            real(&mut a, vr::SOLVER_TOLERANCE)
        };
        assert_eq!(tol_after(None, false, None), 1e-6);
        assert_eq!(tol_after(None, false, Some(1e-4)), 1e-6, "looser: kept the default");
        assert_eq!(tol_after(None, false, Some(1e-8)), 1e-8, "tighter: adopted");
        assert_eq!(tol_after(None, true, Some(1e-4)), 1e-4, "accepted");
        assert_eq!(tol_after(Some(1e-7), true, Some(1e-4)), 1e-7, "explicit wins");
        assert_eq!(tol_after(Some(1e-7), false, Some(1e-9)), 1e-7, "explicit wins");
        // the parameter set after the experiment takes effect too
        let mut a = inst();
        a.setup_experiment(Some(1e-4), 0.0, None).unwrap();
        a.set_boolean(&[vr::SOLVER_ACCEPT_MASTER_TOLERANCE], &[1]).unwrap();
        a.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut a, vr::SOLVER_TOLERANCE), 1e-4);
        // unusable tolerances are rejected at setup, naming the range
        let e = inst().setup_experiment(Some(1e-12), 0.0, None).unwrap_err();
        assert!(e.contains("1e-12") && e.contains("1e-10..1e-1"), "{e}");
        let e = inst().set_real(&[vr::SOLVER_TOLERANCE], &[1e-14]).unwrap_err();
        assert!(e.contains("solver.tolerance") && e.contains("1e-10..1e-1"), "{e}");
        // a looser master tolerance outside the range is not used, so not an error
        assert_eq!(tol_after(None, false, Some(0.5)), 1e-6);
    }

    #[test]
    fn a_failing_parameter_call_changes_nothing() {
        let mut a = inst();
        let e = a.set_integer(&[vr::MODES, vr::CASE], &[1, 99]).unwrap_err();
        assert!(e.contains("case"), "{e}");
        a.enter_initialization_mode().unwrap();
        let mut m = [0];
        a.get_integer(&[vr::MODES], &mut m).unwrap();
        assert_eq!(m[0], 3, "modes = 1 was rolled back");
        let e = a.set_real(&[vr::INIT_VZ, vr::DECK_Z], &[-2.0, f64::INFINITY]).unwrap_err();
        assert!(e.contains("deck.z"), "{e}");
        assert_eq!(real(&mut a, vr::INIT_VZ), -1.8);
    }

    #[test]
    fn vehicle_parameter_errors_name_it_and_keep_the_old_vehicle() {
        let mut a = inst();
        let e = a.set_string(&[vr::VEHICLE], &["/nonexistent/v.toml".into()]).unwrap_err();
        assert!(e.contains("vehicle") && e.contains("/nonexistent/v.toml"), "{e}");
        assert_eq!(a.params.vehicle, "");
    }

    #[test]
    fn start_time_offsets_the_fmi_time() {
        let mut a = inst();
        a.set_integer(&[vr::MODES], &[0]).unwrap(); // rigid: the test is about time, not physics
        a.setup_experiment(None, 5.0, Some(6.0)).unwrap();
        a.enter_initialization_mode().unwrap();
        a.exit_initialization_mode().unwrap();
        assert!(a.do_step(0.0, 0.1).unwrap_err().contains("does not match"));
        a.do_step(5.0, 0.1).unwrap();
        assert_eq!(a.last_successful_time(), 5.1);
        assert!(a.do_step(5.1, 1.0).unwrap_err().contains("stop time"));
    }

    #[test]
    fn a_state_saved_before_init_restores_parameters() {
        let mut a = inst();
        a.set_real(&[vr::INIT_VZ], &[-2.0]).unwrap();
        let mut st = FmuState::empty();
        a.get_state(&mut st).unwrap();
        a.set_real(&[vr::INIT_VZ], &[-3.0]).unwrap();
        a.set_state(&st).unwrap();
        a.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut a, vr::INIT_VZ), -2.0);
        // and through the byte format, into another instance
        a.serialize_state(&mut st).unwrap();
        let bytes = st.cache.clone();
        let mut b = inst();
        let mut st2 = FmuState::empty();
        b.deserialize_state(&bytes, &mut st2).unwrap();
        b.set_state(&st2).unwrap();
        b.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut b, vr::INIT_VZ), -2.0);
    }
}
