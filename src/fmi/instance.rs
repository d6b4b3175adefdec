//! The touchdown model of the FMU: the FMI callbacks (`touchdown_fmi2::FmuModel`) over a `Config`
//! and a `Simulation`. Safe code; the C boundary, the state machine and the FMU-state envelope are
//! touchdown-fmi2's.
use std::path::{Path, PathBuf};

use super::state::{self, apply_params, is_fmu_parameter, tolerance_in_force, Experiment, ParamSet, SavedState, Val, ACCEPT_MASTER_TOLERANCE};
use crate::vars::{self, Causality, VarType, VARIABLES};
use touchdown_fmi2::types::*;
use touchdown_fmi2::{Context, FmuModel, InArray, Logger, OutArray, Phase, StepOutcome, CAT_EVENTS, CAT_WARNING};
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{InputDerivatives, Inputs, Outputs, SimError, SimState, Simulation, INPUT_DERIVATIVE_ORDER};

// Log category bits of touchdown's own categories, after touchdown-fmi2's six standard ones
// (order of `vars::LOG_CATEGORIES`).
pub const CAT_CONTACT: u32 = 1 << 6;
pub const CAT_SOLVER: u32 = 1 << 7;

/// The simulation of an instance: none yet (parameters and initial inputs may still change it),
/// or built from the configuration and the inputs in force.
enum Stage {
    Setup,
    /// Boxed: a `Simulation` is 10 kB, allocated once when it is built.
    Built(Box<Simulation>),
}

impl Stage {
    fn sim(&self) -> Option<&Simulation> {
        match self {
            Stage::Built(sim) => Some(&**sim),
            Stage::Setup => None,
        }
    }

    fn sim_mut(&mut self) -> Option<&mut Simulation> {
        match self {
            Stage::Built(sim) => Some(&mut **sim),
            Stage::Setup => None,
        }
    }

    /// The simulation, built from `config` and `inputs` if there is none: the vehicle is placed
    /// relative to the deck pose of the inputs in force (interface.md `init.clearance`).
    fn build(&mut self, config: &Config, inputs: Inputs) -> Result<&mut Simulation, String> {
        if let Stage::Setup = self {
            let setup = config.resolve().map_err(|e| e.to_string())?;
            *self = Stage::Built(Box::new(Simulation::with_inputs(&setup, inputs).map_err(|e| e.to_string())?));
        }
        self.sim_mut().ok_or_else(|| "no simulation".to_string())
    }
}

/// One touchdown instance's model data.
pub struct TouchdownFmu {
    resources: Option<PathBuf>,
    params: ParamSet,
    config: Config,
    exp: Experiment,
    stage: Stage,
    inputs: Inputs,
    /// The inputs' derivatives set by fmi2SetRealInputDerivatives (in force until set again).
    derivs: InputDerivatives,
    last_successful_time: f64,
    scratch: Option<SimState>,
}

/// A value type of the variable table as the touchdown model reads and writes it: parameters
/// through `Config`, inputs and outputs through the generated dispatch of `vars`.
trait TdValue: Clone {
    const TYPE: VarType;
    /// The value of a variable the dispatch does not know (never read: the table and the
    /// dispatch are generated together).
    fn missing() -> Self;
    fn from_param(p: ParamValue, name: &str) -> Result<Self, String>;
    fn input(u: &Inputs, vr: u32) -> Option<Self>;
    fn output(o: &Outputs, vr: u32) -> Option<Self>;
    fn set_input(u: &mut Inputs, vr: u32, v: Self) -> bool;
    fn to_val(&self) -> Val;
    /// Refuse a value no variable of this type may take.
    fn check(&self, name: &str) -> Result<(), String> {
        let _ = name;
        Ok(())
    }
}

fn config_returned<T>(name: &str, p: ParamValue) -> Result<T, String> {
    Err(format!("`{name}`: Config returned {p:?}"))
}

impl TdValue for f64 {
    const TYPE: VarType = VarType::Real;
    fn missing() -> f64 {
        f64::NAN
    }
    fn from_param(p: ParamValue, name: &str) -> Result<f64, String> {
        match p {
            ParamValue::Real(x) => Ok(x),
            p => config_returned(name, p),
        }
    }
    fn input(u: &Inputs, vr: u32) -> Option<f64> {
        vars::get_real_input(u, vr)
    }
    fn output(o: &Outputs, vr: u32) -> Option<f64> {
        vars::get_real_output(o, vr)
    }
    fn set_input(u: &mut Inputs, vr: u32, v: f64) -> bool {
        vars::set_real_input(u, vr, v)
    }
    fn to_val(&self) -> Val {
        Val::Real(*self)
    }
    fn check(&self, name: &str) -> Result<(), String> {
        if self.is_finite() {
            Ok(())
        } else {
            Err(format!("`{name}` = {self} rejected: not a finite number"))
        }
    }
}

impl TdValue for i32 {
    const TYPE: VarType = VarType::Integer;
    fn missing() -> i32 {
        0
    }
    fn from_param(p: ParamValue, name: &str) -> Result<i32, String> {
        match p {
            ParamValue::Integer(x) => Ok(x),
            p => config_returned(name, p),
        }
    }
    fn input(u: &Inputs, vr: u32) -> Option<i32> {
        vars::get_integer_input(u, vr)
    }
    fn output(o: &Outputs, vr: u32) -> Option<i32> {
        vars::get_integer_output(o, vr)
    }
    fn set_input(u: &mut Inputs, vr: u32, v: i32) -> bool {
        vars::set_integer_input(u, vr, v)
    }
    fn to_val(&self) -> Val {
        Val::Integer(*self)
    }
}

impl TdValue for bool {
    const TYPE: VarType = VarType::Boolean;
    fn missing() -> bool {
        false
    }
    fn from_param(p: ParamValue, name: &str) -> Result<bool, String> {
        match p {
            ParamValue::Boolean(x) => Ok(x),
            p => config_returned(name, p),
        }
    }
    fn input(u: &Inputs, vr: u32) -> Option<bool> {
        vars::get_boolean_input(u, vr)
    }
    fn output(o: &Outputs, vr: u32) -> Option<bool> {
        vars::get_boolean_output(o, vr)
    }
    fn set_input(u: &mut Inputs, vr: u32, v: bool) -> bool {
        vars::set_boolean_input(u, vr, v)
    }
    fn to_val(&self) -> Val {
        Val::Boolean(*self)
    }
}

/// Strings are parameters only (the table has no String input or output).
impl TdValue for String {
    const TYPE: VarType = VarType::String;
    fn missing() -> String {
        String::new()
    }
    fn from_param(p: ParamValue, name: &str) -> Result<String, String> {
        match p {
            ParamValue::String(s) => Ok(s),
            p => config_returned(name, p),
        }
    }
    fn input(_: &Inputs, _: u32) -> Option<String> {
        None
    }
    fn output(_: &Outputs, _: u32) -> Option<String> {
        None
    }
    fn set_input(_: &mut Inputs, _: u32, _: String) -> bool {
        false
    }
    fn to_val(&self) -> Val {
        Val::String(self.clone())
    }
}

type R = Result<(), String>;

impl FmuModel for TouchdownFmu {
    const NAME: &'static str = "touchdown";
    const GUID: &'static str = vars::GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &vars::LOG_CATEGORIES;
    const STATE_MAGIC: [u8; 8] = *b"TOUCHDWN";
    const STATE_VERSION: u32 = state::PAYLOAD_VERSION;
    // The capabilities of the variable table's [model] (modelDescription.xml's <CoSimulation>):
    // input interpolation and output derivatives (issue 12 item 3, `set_real_input_derivatives`
    // and `get_real_output_derivatives` below).
    const CAN_INTERPOLATE_INPUTS: bool = vars::CAN_INTERPOLATE_INPUTS;
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = vars::MAX_OUTPUT_DERIVATIVE_ORDER;
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = vars::PROVIDES_DIRECTIONAL_DERIVATIVE;
    type State = SavedState;

    /// A new instance with the vehicle of `resources/vehicle.toml`.
    fn instantiate(resources: Option<PathBuf>, log: &Logger) -> Result<TouchdownFmu, String> {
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
        Ok(TouchdownFmu {
            resources,
            params,
            config,
            exp,
            stage: Stage::Setup,
            inputs: Inputs::default(),
            derivs: InputDerivatives::default(),
            last_successful_time: 0.0,
            scratch: None,
        })
    }

    fn setup_experiment(&mut self, cx: &Context, exp: Experiment) -> R {
        if exp.tolerance != self.exp.tolerance && !self.params.is_explicit("solver.tolerance") {
            // the experiment's tolerance may replace the parameter's default (tolerance_in_force)
            let (config, _) = build_config(self.resources.as_deref(), &self.params, &exp)?;
            self.config = config;
            self.stage = Stage::Setup;
        }
        self.exp = exp;
        if cx.log.enabled(CAT_EVENTS) {
            let msg = self.tolerance_choice().1;
            cx.log.log(fmi2OK, CAT_EVENTS, &format!("fmi2SetupExperiment: {msg}"));
        }
        Ok(())
    }

    fn exit_initialization_mode(&mut self, cx: &Context) -> R {
        let sim = self.stage.build(&self.config, self.inputs)?;
        if !self.derivs.is_zero() {
            // derivatives set before the end of initialisation act from the start time on
            sim.set_inputs_with_derivatives(self.inputs, &self.derivs).map_err(|e| e.to_string())?;
        }
        self.last_successful_time = self.exp.start;
        if cx.log.enabled(CAT_EVENTS) {
            let gaps = sim.footpad_gaps();
            let low = (0..4).min_by(|&a, &b| gaps[a].total_cmp(&gaps[b])).unwrap_or(0);
            let (i, b) = (&self.inputs, sim.outputs_except_reactions().body_pos);
            cx.log.log(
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
            cx.log.log(fmi2OK, CAT_EVENTS, &format!("integrator tolerance: {}", self.tolerance_choice().1));
            if let Some(sim) = self.stage.sim() {
                let r = &sim.setup().run;
                cx.log.log(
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
        }
        Ok(())
    }

    /// Back to a fresh instance (same resources; the generic layer keeps the name, logger and
    /// logging settings).
    fn reset(&mut self, _: &Context) -> R {
        let params = ParamSet::default();
        let exp = Experiment::default();
        let (config, _) = build_config(self.resources.as_deref(), &params, &exp)?;
        self.params = params;
        self.exp = exp;
        self.config = config;
        self.stage = Stage::Setup;
        self.inputs = Inputs::default();
        self.derivs = InputDerivatives::default();
        self.last_successful_time = 0.0;
        Ok(())
    }

    fn get_real(&mut self, cx: &Context, vr: &[u32], out: &mut [f64]) -> R {
        self.get_values(cx, vr, out)
    }
    fn get_integer(&mut self, cx: &Context, vr: &[u32], out: &mut [i32]) -> R {
        self.get_values(cx, vr, out)
    }
    fn get_boolean(&mut self, cx: &Context, vr: &[u32], out: &mut [bool]) -> R {
        self.get_values(cx, vr, out)
    }
    fn get_string(&mut self, cx: &Context, vr: &[u32], out: &mut [String]) -> R {
        self.get_values(cx, vr, out)
    }
    fn set_real(&mut self, cx: &Context, vr: &[u32], v: &[f64]) -> R {
        self.set_values(cx, vr, v)
    }
    fn set_integer(&mut self, cx: &Context, vr: &[u32], v: &[i32]) -> R {
        self.set_values(cx, vr, v)
    }
    fn set_boolean(&mut self, cx: &Context, vr: &[u32], v: &[bool]) -> R {
        self.set_values(cx, vr, v)
    }
    fn set_string(&mut self, cx: &Context, vr: &[u32], v: &[String]) -> R {
        self.set_values(cx, vr, v)
    }

    fn do_step(&mut self, cx: &Context, t: f64, h: f64, _no_set_prior: bool) -> Result<StepOutcome, String> {
        // (the saved states are kept by the importer: nothing to drop for no_set_prior)
        let start = self.exp.start;
        let sim = self.stage.sim_mut().ok_or("no simulation")?;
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
            if cx.log.enabled(CAT_SOLVER) {
                cx.log.log(fmi2OK, CAT_SOLVER, &format!("step of {h} s at t = {t} s is below the time resolution: nothing to integrate"));
            }
            return Ok(StepOutcome::Completed);
        }
        // (The outputs are evaluated on demand: read them here only for the contact log.)
        let contacts_before = if cx.log.enabled(CAT_CONTACT) { contacts(sim.outputs_except_reactions()) } else { [false; 4] };
        let steps_before = sim.stats().steps;
        match sim.advance_to(target) {
            Ok(()) => {
                self.last_successful_time = start + sim.time();
                if cx.log.enabled(CAT_CONTACT) {
                    let o = sim.outputs_except_reactions();
                    let after = contacts(o);
                    for k in 0..4 {
                        if after[k] != contacts_before[k] {
                            let what = if after[k] { "touched down" } else { "lifted off" };
                            let msg = format!("leg {} {what} in ({t}, {}] s, Fn = {} N", k + 1, t + h, o.legs[k].fn_);
                            cx.log.log(fmi2OK, CAT_CONTACT, &msg);
                        }
                    }
                }
                if cx.log.enabled(CAT_SOLVER) {
                    let steps = sim.stats().steps;
                    let msg = format!("step to {} s: {} internal steps ({} in total)", t + h, steps.saturating_sub(steps_before), steps);
                    cx.log.log(fmi2OK, CAT_SOLVER, &msg);
                }
                Ok(StepOutcome::Completed)
            }
            Err(SimError::StepFailed { t_good, t_fail, reason }) => {
                self.last_successful_time = start + sim.time();
                Ok(StepOutcome::Discard {
                    message: format!(
                        "fmi2DoStep: integration failed at t = {} s ({reason}); the FMU stays at its last good state t = {} s (fmi2LastSuccessfulTime)",
                        start + t_fail,
                        start + t_good
                    ),
                })
            }
            Err(e) => Err(e.to_string()),
        }
    }

    fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    // ------------------------------ directional derivatives ------------------------------

    /// `fmi2GetDirectionalDerivative` (FMI 2.0 section 2.1.9): `dv_unknown = J dv_known` at the
    /// current point, `J` the partial derivatives of the Real outputs `unknown` with respect to
    /// the Real inputs `known`, the state fixed (the feedthrough: `Simulation::input_sensitivity`,
    /// analytic), restricted to each output's declared dependencies (<ModelStructure><Outputs>,
    /// `vars::real_output_dependencies`). Between steps only: in Initialization Mode the inputs
    /// are initial values that place the vehicle (not a feedthrough). Every reference and seed is
    /// checked before anything is written; no allocation.
    fn get_directional_derivative(
        &mut self,
        cx: &Context,
        unknown: InArray<'_, u32>,
        known: InArray<'_, u32>,
        dv_known: InArray<'_, f64>,
        dv_unknown: OutArray<'_, f64>,
    ) -> R {
        if cx.phase == Phase::InitializationMode {
            return Err("not provided in Initialization Mode: the inputs are initial values there (the vehicle is placed on the deck pose they give), not a feedthrough; call it after fmi2ExitInitializationMode".into());
        }
        let (unknown, known, seed) = (unknown.get()?, known.get()?, dv_known.get()?);
        for &r in unknown {
            match vars::find(VarType::Real, r) {
                Some(v) if v.causality == Causality::Output => {}
                Some(v) => return Err(format!("unknown value reference {r} (`{}`) is a {:?}: the unknowns must be Real outputs", v.name, v.causality)),
                None => return Err(format!("unknown value reference {r} is no Real variable: the unknowns must be Real outputs")),
            }
        }
        for (&r, &x) in known.iter().zip(seed) {
            match vars::find(VarType::Real, r) {
                Some(v) if v.causality == Causality::Input => {
                    if !x.is_finite() {
                        return Err(format!("dvKnown of `{}` is {x}: not a finite number", v.name));
                    }
                }
                Some(v) => {
                    return Err(format!(
                        "known value reference {r} (`{}`) is a {:?}: the knowns must be Real inputs (derivatives with respect to parameters are not provided)",
                        v.name, v.causality
                    ))
                }
                None => return Err(format!("known value reference {r} is no Real variable: the knowns must be Real inputs")),
            }
        }
        let sim = self.stage.sim().ok_or_else(|| "no simulation (initialisation failed or not done)".to_string())?;
        let out = dv_unknown.get()?;
        out.fill(0.0);
        for (&r, &x) in known.iter().zip(seed) {
            if x == 0.0 {
                continue;
            }
            let mut d = Inputs::ZERO;
            vars::set_real_input(&mut d, r, x);
            let o = sim.input_sensitivity(&d);
            for (y, &u) in out.iter_mut().zip(unknown) {
                if vars::real_output_dependencies(u).is_some_and(|deps| deps.contains(&r)) {
                    *y += vars::get_real_output(&o, u).unwrap_or(0.0);
                }
            }
        }
        Ok(())
    }

    // ------------------------------ input and output derivatives ------------------------------

    /// `fmi2SetRealInputDerivatives` (issue 12 item 3). FMI 2.0.4, section 4.2.1: the function
    /// "sets the n-th time derivative of real input variables", its restrictions "are the same as
    /// for the fmi2SetReal function", and "inputs and their derivatives are set with respect to
    /// the beginning of a communication time step": from the communication point `tc` at which
    /// they are set, an input follows `u(tc) + u'(tc) (t - tc) + u''(tc) (t - tc)^2 / 2 + ...`
    /// inside the next step. The standard gives no rule that resets derivatives; here they behave
    /// like values: in force until set again (a derivative set to 0 ends it), each setting of a
    /// value or derivative re-anchoring the polynomial at the current time. Provided for
    /// `thrust.command`, `deck.x/y/z` and `deck.vx/vy/vz`, orders 1..=3 (the deck rule of
    /// `touchdown_sim::InputDerivatives`: pose and twist consistent); any other input, a higher
    /// order or a non-finite value is refused by name and nothing changes.
    fn set_real_input_derivatives(&mut self, cx: &Context, vr: InArray<'_, u32>, order: InArray<'_, i32>, value: InArray<'_, f64>) -> R {
        let (vr, order, value) = (vr.get()?, order.get()?, value.get()?);
        let mut cand = self.derivs;
        for k in 0..vr.len() {
            let idx = Self::lookup(VarType::Real, vr[k])?;
            let name = VARIABLES[idx].name;
            if VARIABLES[idx].causality != Causality::Input {
                return Err(format!("`{name}` is not an input: only inputs have derivatives to set"));
            }
            let o = order[k];
            if o < 1 || o as usize > INPUT_DERIVATIVE_ORDER {
                return Err(format!("`{name}`: derivative order {o} (order[{k}]) is not provided: orders 1..={INPUT_DERIVATIVE_ORDER}"));
            }
            let x = value[k];
            if !x.is_finite() {
                return Err(format!("`{name}`: derivative of order {o} = {x} is not a finite number"));
            }
            let j = o as usize - 1;
            let slot = match name {
                "thrust.command" => &mut cand.thrust_command[j],
                "deck.x" => &mut cand.deck_pos[j][0],
                "deck.y" => &mut cand.deck_pos[j][1],
                "deck.z" => &mut cand.deck_pos[j][2],
                "deck.vx" => &mut cand.deck_vel[j][0],
                "deck.vy" => &mut cand.deck_vel[j][1],
                "deck.vz" => &mut cand.deck_vel[j][2],
                _ => {
                    return Err(format!(
                        "`{name}`: input derivatives are provided for thrust.command, deck.x/y/z and deck.vx/vy/vz only (the deck's attitude, its angular velocity and the wind are held over a step)"
                    ))
                }
            };
            *slot = x;
        }
        if !matches!(cx.phase, Phase::Instantiated | Phase::InitializationMode) {
            if let Some(sim) = self.stage.sim_mut() {
                sim.set_inputs_with_derivatives(self.inputs, &cand).map_err(|e| e.to_string())?;
            }
        }
        self.derivs = cand;
        Ok(())
    }

    /// `fmi2GetRealOutputDerivatives` (issue 12 item 3) at the current time. Exact from the
    /// state: `body.x/y/z` order 1 = `body.vx/vy/vz`, order 2 = `body.ax/ay/az`; `body.vx/vy/vz`
    /// order 1 = `body.ax/ay/az`. Order 1 of the other continuous outputs listed in
    /// [`chain_rule_output`]: the chain rule along the motion, `y_q v + y_v q_ddot + y_t` (the
    /// inputs' polynomials included), as a central difference of the outputs on the state's
    /// Taylor expansion over +-[`CHAIN_DT`] (`Simulation::outputs_shifted`; error `O(CHAIN_DT^2)`).
    /// Every other output or order is refused naming the variable (fmi2Error), nothing written.
    fn get_real_output_derivatives(&mut self, cx: &Context, vr: InArray<'_, u32>, order: InArray<'_, i32>, value: OutArray<'_, f64>) -> R {
        let (vr, order) = (vr.get()?, order.get()?);
        let mut chain = false;
        for k in 0..vr.len() {
            let idx = Self::lookup(VarType::Real, vr[k])?;
            let v = &VARIABLES[idx];
            if v.causality != Causality::Output {
                return Err(format!("`{}` is not an output: derivatives are provided for outputs", v.name));
            }
            match output_derivative(v.name, order[k])? {
                OutDer::Chain => chain = true,
                OutDer::Vel(_) | OutDer::Acc(_) => {}
            }
        }
        self.prepare_outputs(cx)?;
        let sim = self.stage.sim().ok_or("no simulation")?;
        let shifted = chain.then(|| (sim.outputs_shifted(CHAIN_DT), sim.outputs_shifted(-CHAIN_DT)));
        // (no joint reaction has a derivative here: refused above)
        let o = sim.outputs_except_reactions();
        let out = value.get()?;
        for k in 0..vr.len() {
            let name = VARIABLES[Self::lookup(VarType::Real, vr[k])?].name;
            out[k] = match output_derivative(name, order[k])? {
                OutDer::Vel(a) => o.body_vel[a],
                OutDer::Acc(a) => o.body_acc[a],
                OutDer::Chain => {
                    let (p, m) = shifted.as_ref().ok_or("no shifted outputs")?;
                    let (yp, ym) = (f64::output(p, vr[k]), f64::output(m, vr[k]));
                    match (yp, ym) {
                        (Some(a), Some(b)) => (a - b) / (2.0 * CHAIN_DT),
                        _ => return Err(format!("`{name}` is not a Real output")),
                    }
                }
            };
        }
        Ok(())
    }

    // ------------------------------ FMU state ------------------------------

    /// Save the complete state into `dst` (reusing its allocations).
    fn save_state(&mut self, _: &Context, dst: &mut SavedState) -> R {
        dst.params.clone_from(&self.params);
        dst.exp = self.exp;
        dst.inputs = self.inputs;
        dst.derivs = self.derivs;
        dst.last_successful_time = self.last_successful_time;
        match self.stage.sim() {
            Some(sim) => dst.sim.save(sim),
            None => dst.sim.clear(),
        }
        Ok(())
    }

    /// Restore a saved state (all or nothing).
    fn restore_state(&mut self, _: &Context, st: &SavedState) -> R {
        if let Some(s) = st.sim.get() {
            if let Some(sim) = same_setup_sim(&mut self.stage, &self.params, &self.exp, &st.params, &st.exp) {
                sim.restore_state(s).map_err(|e| e.to_string())?;
                if *sim.inputs() != st.inputs || *sim.input_derivatives() != st.derivs {
                    sim.set_inputs_with_derivatives(st.inputs, &st.derivs).map_err(|e| e.to_string())?;
                }
            } else {
                let (config, _) = build_config(self.resources.as_deref(), &st.params, &st.exp)?;
                let mut sim = make_sim(&config)?;
                sim.restore_state(s).map_err(|e| e.to_string())?;
                if *sim.inputs() != st.inputs || *sim.input_derivatives() != st.derivs {
                    sim.set_inputs_with_derivatives(st.inputs, &st.derivs).map_err(|e| e.to_string())?;
                }
                self.config = config;
                self.stage = Stage::Built(Box::new(sim));
            }
        } else {
            if self.params != st.params || self.exp.tolerance != st.exp.tolerance {
                let (config, _) = build_config(self.resources.as_deref(), &st.params, &st.exp)?;
                self.config = config;
            }
            self.stage = Stage::Setup;
        }
        self.params.clone_from(&st.params);
        self.exp = st.exp;
        self.inputs = st.inputs;
        self.derivs = st.derivs;
        self.last_successful_time = st.last_successful_time;
        Ok(())
    }

    /// Append the payload of `st` (its simulation part through a simulation of its setup: this
    /// instance's own, moved there and back, or a temporary one).
    fn serialize_state(&mut self, _: &Context, st: &SavedState, out: &mut Vec<u8>) -> R {
        state::encode(st, out, |out| {
            let Some(s) = st.sim.get() else { return Ok(()) };
            if let Some(sim) = same_setup_sim(&mut self.stage, &self.params, &self.exp, &st.params, &st.exp) {
                let mut backup = self.scratch.take().unwrap_or_else(|| sim.save_state());
                sim.save_state_into(&mut backup);
                let r = sim.restore_state(s);
                if r.is_ok() {
                    sim.serialize_state(out);
                }
                let back = sim.restore_state(&backup);
                self.scratch = Some(backup);
                r.and(back).map_err(|e| e.to_string())
            } else {
                let (config, _) = build_config(self.resources.as_deref(), &st.params, &st.exp)?;
                let mut tmp = make_sim(&config)?;
                tmp.restore_state(s).map_err(|e| e.to_string())?;
                tmp.serialize_state(out);
                Ok(())
            }
        })
    }

    /// Decode and check a payload into `dst` (reusing its allocations).
    fn deserialize_state(&mut self, _: &Context, payload: &[u8], phase: Phase, dst: &mut SavedState) -> R {
        let d = state::decode(payload)?;
        if d.has_sim && phase == Phase::Instantiated {
            return Err("state in `instantiated` cannot have a simulation".into());
        }
        if d.has_sim {
            if let Some(sim) = same_setup_sim(&mut self.stage, &self.params, &self.exp, &d.params, &d.exp) {
                let mut backup = self.scratch.take().unwrap_or_else(|| sim.save_state());
                sim.save_state_into(&mut backup);
                let r = sim.deserialize_state(d.sim_bytes);
                if r.is_ok() {
                    dst.sim.save(sim);
                }
                let back = sim.restore_state(&backup);
                self.scratch = Some(backup);
                r.and(back).map_err(|e| e.to_string())?;
            } else {
                let (config, _) = build_config(self.resources.as_deref(), &d.params, &d.exp)?;
                let mut tmp = make_sim(&config)?;
                tmp.deserialize_state(d.sim_bytes).map_err(|e| e.to_string())?;
                dst.sim.save(&tmp);
            }
        } else {
            // check that the settings are usable here
            build_config(self.resources.as_deref(), &d.params, &d.exp)?;
            dst.sim.clear();
        }
        dst.params = d.params;
        dst.exp = d.exp;
        dst.inputs = d.inputs;
        dst.derivs = d.derivs;
        dst.last_successful_time = d.last_successful_time;
        Ok(())
    }
}

/// The instance's simulation (`stage`, built with `params` and `exp`), if it was built from the
/// same settings as `p`/`e`.
fn same_setup_sim<'a>(stage: &'a mut Stage, params: &ParamSet, exp: &Experiment, p: &ParamSet, e: &Experiment) -> Option<&'a mut Simulation> {
    if params == p && exp.tolerance == e.tolerance {
        stage.sim_mut()
    } else {
        None
    }
}

impl TouchdownFmu {
    /// The integrator tolerance in force and why (interface.md `solver.tolerance`).
    fn tolerance_choice(&self) -> (f64, String) {
        let explicit = self.params.explicit.iter().find(|(i, _)| VARIABLES[*i].name == "solver.tolerance").and_then(|(_, v)| match v {
            Val::Real(x) => Some(*x),
            _ => None,
        });
        let default = touchdown_sim::config::Config::reference().get("solver.tolerance").ok().and_then(|v| v.as_real()).unwrap_or(f64::NAN);
        tolerance_in_force(default, explicit, &self.params, &self.exp)
    }

    /// Build the simulation for reading outputs in initialisation mode; before that, or after a
    /// failed initialisation, there are no outputs.
    fn prepare_outputs(&mut self, cx: &Context) -> R {
        match self.stage {
            Stage::Built(_) => Ok(()),
            Stage::Setup if cx.phase == Phase::InitializationMode => self.stage.build(&self.config, self.inputs).map(|_| ()),
            Stage::Setup => Err("no simulation (initialisation failed or not done)".into()),
        }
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

    /// The getter of the four types: parameters from `Config`, inputs as set, outputs of the
    /// simulation (built in initialisation mode if needed).
    fn get_values<T: TdValue>(&mut self, cx: &Context, vr: &[u32], out: &mut [T]) -> R {
        if vr.iter().any(|&r| T::output(&Outputs::default(), r).is_some()) {
            self.prepare_outputs(cx)?;
        }
        // The joint reactions are computed only when one of them is read (most of the outputs'
        // cost in a rigid run: `Simulation::outputs_except_reactions`).
        let reactions = vr
            .iter()
            .any(|&r| vars::index_of(T::TYPE, r).is_some_and(|i| VARIABLES[i].causality == Causality::Output && VARIABLES[i].name.ends_with("JointForce")));
        let outputs = self.stage.sim().map(|s| if reactions { s.outputs() } else { s.outputs_except_reactions() });
        for (k, &r) in vr.iter().enumerate() {
            let idx = Self::lookup(T::TYPE, r)?;
            out[k] = match VARIABLES[idx].causality {
                Causality::Parameter => T::from_param(self.param(idx)?, VARIABLES[idx].name)?,
                Causality::Input => T::input(&self.inputs, r).unwrap_or_else(T::missing),
                Causality::Output => outputs.and_then(|o| T::output(o, r)).unwrap_or_else(T::missing),
            };
        }
        Ok(())
    }

    /// Check that variable `idx` may be set now.
    fn settable(&self, cx: &Context, idx: usize) -> R {
        let v = &VARIABLES[idx];
        match v.causality {
            Causality::Output => Err(format!("`{}` is an output and cannot be set", v.name)),
            Causality::Parameter if !matches!(cx.phase, Phase::Instantiated | Phase::InitializationMode) => {
                Err(format!("`{}` is a fixed parameter: it can be set only before fmi2ExitInitializationMode (state is {})", v.name, cx.phase.name()))
            }
            _ => Ok(()),
        }
    }

    /// The setter of the four types: inputs (checked together), the `vehicle` file, then the
    /// other parameters (atomically).
    fn set_values<T: TdValue>(&mut self, cx: &Context, vr: &[u32], val: &[T]) -> R {
        let mut cand = self.inputs;
        let mut new = Vec::new();
        let mut vehicle = None;
        for (&r, x) in vr.iter().zip(val) {
            let idx = Self::lookup(T::TYPE, r)?;
            self.settable(cx, idx)?;
            x.check(VARIABLES[idx].name)?;
            match VARIABLES[idx].causality {
                Causality::Input => {
                    T::set_input(&mut cand, r, x.clone());
                }
                _ => match x.to_val() {
                    Val::String(s) if VARIABLES[idx].name == "vehicle" => vehicle = Some(s),
                    v => new.push((idx, v)),
                },
            }
        }
        if cand != self.inputs {
            self.set_inputs_checked(cx, cand)?;
        }
        if let Some(v) = vehicle {
            self.set_vehicle(cx, v)?;
        }
        self.set_params(new)
    }

    /// The `vehicle` parameter: the file is read now (an error names it and keeps the old one).
    fn set_vehicle(&mut self, cx: &Context, v: String) -> R {
        let mut p = self.params.clone();
        p.vehicle = v;
        let (config, warn) = build_config(self.resources.as_deref(), &p, &self.exp).map_err(|e| format!("`vehicle`: {e}"))?;
        if let Some(w) = warn {
            cx.log.log(fmi2Warning, CAT_WARNING, &w);
        }
        self.params = p;
        self.config = config;
        self.stage = Stage::Setup;
        Ok(())
    }

    /// Apply new parameter values atomically (all or none).
    fn set_params(&mut self, new: Vec<(usize, Val)>) -> R {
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
        self.stage = Stage::Setup; // rebuilt from the new configuration when needed
        Ok(())
    }

    fn set_inputs_checked(&mut self, cx: &Context, cand: Inputs) -> R {
        if matches!(cx.phase, Phase::Instantiated | Phase::InitializationMode) {
            // Before the end of initialisation the inputs are initial values: a simulation built
            // already (outputs read in initialisation mode) is built again with them, so the
            // vehicle is placed on the deck pose in force when initialisation ends.
            touchdown_sim::check_inputs(&cand).map_err(|e| e.to_string())?;
            self.stage = Stage::Setup;
        } else if let Some(sim) = self.stage.sim_mut() {
            sim.set_inputs_with_derivatives(cand, &self.derivs).map_err(|e| e.to_string())?;
        }
        self.inputs = cand;
        Ok(())
    }
}

/// Half-width of the central difference of the chain-rule output derivatives, s (1e-6 s: the
/// truncation `dt^2 |y'''| / 6` and the rounding `eps |y| / dt` both far below the outputs'
/// integration error).
pub const CHAIN_DT: f64 = 1e-6;

/// How `fmi2GetRealOutputDerivatives` gives a derivative.
enum OutDer {
    /// `body.v` component (exact).
    Vel(usize),
    /// `body.a` component (exact).
    Acc(usize),
    /// The chain rule along the motion.
    Chain,
}

/// The continuous outputs whose first derivative is the chain rule along the motion (functions
/// of the coordinates, velocities, time and inputs only).
pub fn chain_rule_output(name: &str) -> bool {
    let base = match name.strip_prefix("leg[") {
        Some(rest) => rest.split_once("].").map(|(_, b)| b).unwrap_or(name),
        None => name,
    };
    let leg = name.starts_with("leg[");
    if leg {
        matches!(base, "Fn" | "Ft" | "penetration" | "footX" | "footY" | "footZ" | "stroke" | "strokeRate" | "springForce")
    } else {
        name.starts_with("body.theta[")
            || matches!(
                name,
                "body.tilt"
                    | "body.wx"
                    | "body.wy"
                    | "body.wz"
                    | "body.contactFn"
                    | "FnTotal"
                    | "thrust.T"
                    | "stability.margin"
                    | "energy.kinetic"
                    | "energy.potential"
                    | "energy.strain"
                    | "deck.Fx"
                    | "deck.Fy"
                    | "deck.Fz"
                    | "deck.Mx"
                    | "deck.My"
                    | "deck.Mz"
            )
    }
}

/// The derivative of order `o` of output `name`, or why it is not provided.
fn output_derivative(name: &str, o: i32) -> Result<OutDer, String> {
    let axis = |n: &str, names: [&str; 3]| names.iter().position(|x| *x == n);
    if let Some(a) = axis(name, ["body.x", "body.y", "body.z"]) {
        return match o {
            1 => Ok(OutDer::Vel(a)),
            2 => Ok(OutDer::Acc(a)),
            _ => Err(format!("`{name}`: derivative order {o} is not provided (1: body.v, 2: body.a)")),
        };
    }
    if let Some(a) = axis(name, ["body.vx", "body.vy", "body.vz"]) {
        return match o {
            1 => Ok(OutDer::Acc(a)),
            _ => Err(format!("`{name}`: derivative order {o} is not provided (order 1 only: the state has no jerk)")),
        };
    }
    if chain_rule_output(name) {
        return match o {
            1 => Ok(OutDer::Chain),
            _ => Err(format!(
                "`{name}`: derivative order {o} is not provided (order 1 only: the chain rule along the state needs the accelerations' derivative for order 2)"
            )),
        };
    }
    let why = if name.starts_with("body.a") {
        "the accelerations' time derivative (jerk) is not part of the state"
    } else if name.ends_with("JointForce") {
        "joint reactions come from the constraint multipliers, whose time derivative the state does not carry"
    } else {
        "a running, mean or discrete quantity (ledger, step means, peak values, times)"
    };
    Err(format!("`{name}`: no time derivative is provided ({why})"))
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
    use touchdown_fmi2::{FmuState, Instance};

    /// The model in the generic layer's safe instance (the state machine's transitions, the
    /// generic getter and setter), without the C boundary.
    type Inst = Instance<TouchdownFmu>;

    fn inst() -> Inst {
        let resources = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources");
        Inst::new(Logger::silent(&vars::LOG_CATEGORIES), Some(resources)).unwrap()
    }

    fn real(i: &mut Inst, r: u32) -> f64 {
        let mut x = [0.0];
        i.get(&[r], &mut x).unwrap();
        x[0]
    }

    #[test]
    fn the_model_categories_follow_the_standard_ones() {
        assert!(touchdown_fmi2::has_standard_log_categories(&vars::LOG_CATEGORIES));
        assert_eq!(vars::LOG_CATEGORIES[CAT_CONTACT.trailing_zeros() as usize], "logContact");
        assert_eq!(vars::LOG_CATEGORIES[CAT_SOLVER.trailing_zeros() as usize], "logSolver");
    }

    /// interface.md's rule: a master's tolerance replaces the default only when tighter, or with
    /// `solver.acceptMasterTolerance`; an explicit `solver.tolerance` always wins; a tolerance
    /// outside the usable range is rejected at setup. (Before: OMSimulator's 1e-4 replaced 1e-6.)
    #[test]
    fn a_master_tolerance_replaces_the_default_only_when_tighter_or_accepted() {
        let tol_after = |explicit: Option<f64>, accept: bool, master: Option<f64>| {
            let mut a = inst();
            if accept {
                a.set(&[vr::SOLVER_ACCEPT_MASTER_TOLERANCE], &[true]).unwrap();
            }
            if let Some(x) = explicit {
                a.set(&[vr::SOLVER_TOLERANCE], &[x]).unwrap();
            }
            a.setup_experiment(master, 0.0, None).unwrap();
            a.enter_initialization_mode().unwrap();
            let mut b = [false];
            a.get(&[vr::SOLVER_ACCEPT_MASTER_TOLERANCE], &mut b).unwrap();
            assert_eq!(b[0], accept);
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
        a.set(&[vr::SOLVER_ACCEPT_MASTER_TOLERANCE], &[true]).unwrap();
        a.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut a, vr::SOLVER_TOLERANCE), 1e-4);
        // unusable tolerances are rejected at setup, naming the range
        let e = inst().setup_experiment(Some(1e-12), 0.0, None).unwrap_err();
        assert!(e.contains("1e-12") && e.contains("1e-10..1e-1"), "{e}");
        let e = inst().set(&[vr::SOLVER_TOLERANCE], &[1e-14]).unwrap_err();
        assert!(e.contains("solver.tolerance") && e.contains("1e-10..1e-1"), "{e}");
        // a looser master tolerance outside the range is not used, so not an error
        assert_eq!(tol_after(None, false, Some(0.5)), 1e-6);
    }

    #[test]
    fn a_failing_parameter_call_changes_nothing() {
        let mut a = inst();
        let e = a.set(&[vr::MODES, vr::CASE], &[1, 99]).unwrap_err();
        assert!(e.contains("case"), "{e}");
        a.enter_initialization_mode().unwrap();
        let mut m = [0];
        a.get(&[vr::MODES], &mut m).unwrap();
        assert_eq!(m[0], 3, "modes = 1 was rolled back");
        let e = a.set(&[vr::INIT_VZ, vr::DECK_Z], &[-2.0, f64::INFINITY]).unwrap_err();
        assert!(e.contains("deck.z"), "{e}");
        assert_eq!(real(&mut a, vr::INIT_VZ), -1.8);
    }

    #[test]
    fn vehicle_parameter_errors_name_it_and_keep_the_old_vehicle() {
        let mut a = inst();
        let e = a.set(&[vr::VEHICLE], &["/nonexistent/v.toml".to_string()]).unwrap_err();
        assert!(e.contains("vehicle") && e.contains("/nonexistent/v.toml"), "{e}");
        assert_eq!(a.model().params.vehicle, "");
    }

    #[test]
    fn start_time_offsets_the_fmi_time() {
        let mut a = inst();
        a.set(&[vr::MODES], &[0]).unwrap(); // rigid: the test is about time, not physics
        a.setup_experiment(None, 5.0, Some(6.0)).unwrap();
        a.enter_initialization_mode().unwrap();
        a.exit_initialization_mode().unwrap();
        assert!(a.do_step(0.0, 0.1, true).unwrap_err().contains("does not match"));
        a.do_step(5.0, 0.1, true).unwrap();
        assert_eq!(a.last_successful_time(), 5.1);
        assert!(a.do_step(5.1, 1.0, true).unwrap_err().contains("stop time"));
    }

    #[test]
    fn a_state_saved_before_init_restores_parameters() {
        let mut a = inst();
        a.set(&[vr::INIT_VZ], &[-2.0]).unwrap();
        let mut st = FmuState::new();
        a.get_state(&mut st).unwrap();
        a.set(&[vr::INIT_VZ], &[-3.0]).unwrap();
        a.set_state(&st).unwrap();
        a.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut a, vr::INIT_VZ), -2.0);
        // and through the byte format, into another instance
        a.serialize_state(&mut st).unwrap();
        let bytes = st.image().unwrap().to_vec();
        let mut b = inst();
        let mut st2 = FmuState::new();
        b.deserialize_state(&bytes, &mut st2).unwrap();
        b.set_state(&st2).unwrap();
        b.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut b, vr::INIT_VZ), -2.0);
    }

    /// touchdown's image inside the generic envelope: every single bit flip and every truncation
    /// is refused, and so is an image of the previous format (version 2).
    #[test]
    fn a_serialized_state_is_checked_completely() {
        let mut a = inst();
        a.set(&[vr::INIT_VZ, vr::DECK_Z], &[-2.0, 0.25]).unwrap();
        a.set(&[vr::VEHICLE], &[String::new()]).unwrap();
        let mut st = FmuState::new();
        a.get_state(&mut st).unwrap();
        a.serialize_state(&mut st).unwrap();
        let bytes = st.image().unwrap().to_vec();
        assert_eq!(&bytes[..8], b"TOUCHDWN");
        let mut b = inst();
        let mut dst = FmuState::new();
        b.deserialize_state(&bytes, &mut dst).unwrap();
        for n in 0..bytes.len() {
            assert!(b.deserialize_state(&bytes[..n], &mut dst).is_err(), "truncated to {n}");
        }
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut x = bytes.clone();
                x[i] ^= 1 << bit;
                assert!(b.deserialize_state(&x, &mut dst).is_err(), "flip byte {i} bit {bit}");
            }
        }
        // garbage, with and without the magic in front
        let mut x: u64 = 12345;
        for len in [1usize, 7, 8, 64, 1000] {
            let g: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            assert!(b.deserialize_state(&g, &mut dst).is_err());
            let mut h = b"TOUCHDWN".to_vec();
            h.extend_from_slice(&g);
            assert!(b.deserialize_state(&h, &mut dst).is_err());
        }
        let mut v2 = bytes.clone();
        v2[8..12].copy_from_slice(&2u32.to_le_bytes());
        assert_eq!(b.deserialize_state(&v2, &mut dst).unwrap_err(), "format version 2, this FMU reads version 3");
        b.set_state(&dst).unwrap();
        b.enter_initialization_mode().unwrap();
        assert_eq!(real(&mut b, vr::DECK_Z), 0.25);
    }
}
