//! A second model on the generic layer: a tiny counter FMU (x' = rate + u, one count per step;
//! it provides input interpolation and first output derivatives, not directional derivatives),
//! exported with `export_fmi2!` into this test binary and driven through the exported functions
//! (the macro's shims and the generic bodies, without dlopen): instantiation checks, the state
//! machine, the four value types, a discarded step, FMU states (get/set, serialize/deserialize,
//! every corruption refused), panics, foreign pointers, the unsupported functions.
#![allow(clippy::missing_safety_doc)]
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use touchdown_fmi2::envelope::{put_str, Reader};
use touchdown_fmi2::*;

const GUID: &str = "{c0a7e700-0000-4000-8000-000000000001}";
const LOG_CATEGORIES: [&str; 7] = ["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll", "logCounter"];
const CAT_COUNTER: u32 = 1 << 6;

// value references: Real parameter rate 0, Real input u 1000, Real output x 2000; Integer
// output steps 2000; Boolean parameter panicky 0; String parameter label 0.
const RATE: u32 = 0;
const U: u32 = 1000;
const X: u32 = 2000;
const STEPS: u32 = 2000;
const PANICKY: u32 = 0;
const LABEL: u32 = 0;

/// The counter: x integrates `rate + u` exactly over each step; a step longer than 1 s is
/// discarded (the counter stays where it was).
#[derive(Clone, Debug, Default, PartialEq)]
struct Counter {
    rate: f64,
    u: f64,
    /// du/dt over the next step (fmi2SetRealInputDerivatives, order 1): u is the polynomial
    /// `u + du (t - t0)` from the step's start t0, so it advances with the step.
    du: f64,
    x: f64,
    steps: i32,
    time: f64,
    panicky: bool,
    label: String,
    resources: Option<PathBuf>,
}

/// The counter's saved state (everything but the resources).
#[derive(Clone, Debug, Default, PartialEq)]
struct CounterState {
    rate: f64,
    u: f64,
    du: f64,
    x: f64,
    steps: i32,
    time: f64,
    panicky: bool,
    label: String,
}

impl FmuModel for Counter {
    const NAME: &'static str = "counter";
    const GUID: &'static str = GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &LOG_CATEGORIES;
    const STATE_MAGIC: [u8; 8] = *b"COUNTER!";
    const STATE_VERSION: u32 = 1;
    const CAN_INTERPOLATE_INPUTS: bool = true;
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 1;
    type State = CounterState;

    fn instantiate(resources: Option<PathBuf>, log: &Logger) -> Result<Self, String> {
        log.log(fmi2OK, CAT_EVENTS, "counter instantiated");
        Ok(Counter { rate: 1.0, resources, ..Counter::default() })
    }
    fn setup_experiment(&mut self, _: &Context, exp: Experiment) -> Result<(), String> {
        self.time = exp.start;
        Ok(())
    }
    fn exit_initialization_mode(&mut self, cx: &Context) -> Result<(), String> {
        cx.log.log(fmi2OK, CAT_COUNTER, &format!("starting at x = {}", self.x));
        Ok(())
    }
    fn reset(&mut self, _: &Context) -> Result<(), String> {
        *self = Counter { rate: 1.0, resources: self.resources.take(), ..Counter::default() };
        Ok(())
    }
    fn get_real(&mut self, _: &Context, vr: &[u32], out: &mut [f64]) -> Result<(), String> {
        for (o, &r) in out.iter_mut().zip(vr) {
            *o = match r {
                RATE => self.rate,
                U => self.u,
                X => self.x,
                _ => return Err(no_variable("Real", r)),
            };
        }
        Ok(())
    }
    fn get_integer(&mut self, _: &Context, vr: &[u32], out: &mut [i32]) -> Result<(), String> {
        for (o, &r) in out.iter_mut().zip(vr) {
            *o = match r {
                STEPS => self.steps,
                _ => return Err(no_variable("Integer", r)),
            };
        }
        Ok(())
    }
    fn get_boolean(&mut self, _: &Context, vr: &[u32], out: &mut [bool]) -> Result<(), String> {
        for (o, &r) in out.iter_mut().zip(vr) {
            *o = match r {
                PANICKY => self.panicky,
                _ => return Err(no_variable("Boolean", r)),
            };
        }
        Ok(())
    }
    fn get_string(&mut self, _: &Context, vr: &[u32], out: &mut [String]) -> Result<(), String> {
        for (o, &r) in out.iter_mut().zip(vr) {
            *o = match r {
                LABEL => self.label.clone(),
                _ => return Err(no_variable("String", r)),
            };
        }
        Ok(())
    }
    fn set_real(&mut self, cx: &Context, vr: &[u32], v: &[f64]) -> Result<(), String> {
        let mut next = self.clone();
        for (&r, &x) in vr.iter().zip(v) {
            match r {
                RATE if cx.phase.is_in(Phase::Instantiated.bit() | Phase::InitializationMode.bit()) => next.rate = x,
                RATE => return Err(format!("`rate` is fixed after initialisation (state is {})", cx.phase.name())),
                U if x.is_finite() => {
                    next.u = x;
                    next.du = 0.0; // a new value: constant until derivatives are given again
                }
                U => return Err(format!("`u` = {x} rejected: not finite")),
                _ => return Err(no_variable("Real", r)),
            }
        }
        *self = next;
        Ok(())
    }
    fn set_boolean(&mut self, _: &Context, vr: &[u32], v: &[bool]) -> Result<(), String> {
        for (&r, &x) in vr.iter().zip(v) {
            match r {
                PANICKY => self.panicky = x,
                _ => return Err(no_variable("Boolean", r)),
            }
        }
        Ok(())
    }
    fn set_string(&mut self, _: &Context, vr: &[u32], v: &[String]) -> Result<(), String> {
        for (&r, x) in vr.iter().zip(v) {
            match r {
                LABEL => self.label = x.clone(),
                _ => return Err(no_variable("String", r)),
            }
        }
        Ok(())
    }
    fn do_step(&mut self, _: &Context, t: f64, h: f64, _: bool) -> Result<StepOutcome, String> {
        if self.panicky {
            panic!("the counter panics on request");
        }
        if (t - self.time).abs() > 1e-12 {
            return Err(format!("currentCommunicationPoint = {t} s does not match the counter's time {} s", self.time));
        }
        if h > 1.0 {
            return Ok(StepOutcome::Discard { message: format!("step of {h} s refused; the counter stays at t = {t} s") });
        }
        // the exact integral of rate + u + du (t - t0) over the step
        self.x += (self.rate + self.u) * h + 0.5 * self.du * h * h;
        self.u += self.du * h;
        self.steps += 1;
        self.time = t + h;
        Ok(StepOutcome::Completed)
    }
    fn last_successful_time(&self) -> f64 {
        self.time
    }
    fn set_real_input_derivatives(&mut self, _: &Context, vr: InArray<'_, u32>, order: InArray<'_, i32>, value: InArray<'_, f64>) -> Result<(), String> {
        self.set_real_input_derivatives_checked(vr.get()?, order.get()?, value.get()?)
    }
    fn get_real_output_derivatives(&mut self, _: &Context, vr: InArray<'_, u32>, order: InArray<'_, i32>, value: OutArray<'_, f64>) -> Result<(), String> {
        let (vr, order) = (vr.get()?, order.get()?);
        let out = value.get()?;
        for ((o, &r), &k) in out.iter_mut().zip(vr).zip(order) {
            debug_assert_eq!(k, 1, "the layer passes only orders 1..=MAX_OUTPUT_DERIVATIVE_ORDER");
            *o = self.derivative_of(r)?;
        }
        Ok(())
    }
    fn save_state(&mut self, _: &Context, dst: &mut CounterState) -> Result<(), String> {
        dst.rate = self.rate;
        dst.u = self.u;
        dst.du = self.du;
        dst.x = self.x;
        dst.steps = self.steps;
        dst.time = self.time;
        dst.panicky = self.panicky;
        dst.label.clone_from(&self.label);
        Ok(())
    }
    fn restore_state(&mut self, _: &Context, s: &CounterState) -> Result<(), String> {
        self.rate = s.rate;
        self.u = s.u;
        self.du = s.du;
        self.x = s.x;
        self.steps = s.steps;
        self.time = s.time;
        self.panicky = s.panicky;
        self.label.clone_from(&s.label);
        Ok(())
    }
    fn serialize_state(&mut self, _: &Context, s: &CounterState, out: &mut Vec<u8>) -> Result<(), String> {
        for v in [s.rate, s.u, s.du, s.x, s.time] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&s.steps.to_le_bytes());
        out.push(s.panicky as u8);
        put_str(out, &s.label);
        Ok(())
    }
    fn deserialize_state(&mut self, _: &Context, payload: &[u8], _: Phase, dst: &mut CounterState) -> Result<(), String> {
        let mut r = Reader::new(payload);
        let s = CounterState {
            rate: r.f64("rate")?,
            u: r.f64("u")?,
            du: r.f64("du")?,
            x: r.f64("x")?,
            time: r.f64("time")?,
            steps: r.u32("steps")? as i32,
            panicky: match r.u8("panicky")? {
                0 => false,
                1 => true,
                b => return Err(format!("bad boolean {b}")),
            },
            label: r.string("label")?,
        };
        if r.remaining() != 0 {
            return Err(format!("{} trailing bytes", r.remaining()));
        }
        *dst = s;
        Ok(())
    }
}

impl Counter {
    fn set_real_input_derivatives_checked(&mut self, vr: &[u32], order: &[i32], value: &[f64]) -> Result<(), String> {
        let mut du = self.du;
        for ((&r, &k), &v) in vr.iter().zip(order).zip(value) {
            match (r, k) {
                (U, 1) if v.is_finite() => du = v,
                (U, 1) => return Err(format!("du/dt = {v} rejected: not finite")),
                (U, k) => return Err(format!("order {k}: the counter interpolates its input linearly (order 1)")),
                (r, _) => return Err(format!("value reference {r} is no Real input")),
            }
        }
        self.du = du;
        Ok(())
    }
}

// (the capabilities' callbacks, outside the main impl block for reading)
trait CounterDerivatives {
    fn derivative_of(&self, vr: u32) -> Result<f64, String>;
}
impl CounterDerivatives for Counter {
    /// d/dt of output `vr` now: x' = rate + u.
    fn derivative_of(&self, vr: u32) -> Result<f64, String> {
        match vr {
            X => Ok(self.rate + self.u),
            r => Err(format!("value reference {r} is no Real output")),
        }
    }
}

touchdown_fmi2::export_fmi2!(Counter);

// ------------------------------ the importer's side ------------------------------

type Log = Mutex<Vec<(fmi2Status, String, String)>>;
/// The importer's (variadic) logger type.
type LoggerFn = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

/// Logger receiving (env, instance, status, category, format, one argument): the layer always
/// passes "%s" and the text, so this non-variadic definition reads it correctly on x86_64/aarch64.
unsafe extern "C" fn logger(env: *mut c_void, _name: *const c_char, status: fmi2Status, cat: *const c_char, fmt: *const c_char, arg: *const c_char) {
    let log = unsafe { &*(env as *const Log) };
    assert_eq!(unsafe { CStr::from_ptr(fmt) }.to_str().unwrap(), "%s", "the message is passed as data");
    let cat = unsafe { CStr::from_ptr(cat) }.to_string_lossy().into_owned();
    let msg = unsafe { CStr::from_ptr(arg) }.to_string_lossy().into_owned();
    log.lock().unwrap().push((status, cat, msg));
}

struct Inst {
    c: fmi2Component,
    log: Box<Log>,
    _cb: Box<fmi2CallbackFunctions>,
}

impl Inst {
    fn try_new(guid: &str, fmu_type: fmi2Type) -> (Option<Inst>, Vec<(fmi2Status, String, String)>) {
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let f: unsafe extern "C" fn(*mut c_void, *const c_char, fmi2Status, *const c_char, *const c_char, *const c_char) = logger;
        let cb = Box::new(fmi2CallbackFunctions {
            // SAFETY: see `logger`: the FMU calls it with exactly one vararg, a string.
            logger: Some(unsafe { std::mem::transmute::<*const c_void, LoggerFn>(f as *const c_void) }),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*log as *const Log as *mut c_void,
        });
        let name = CString::new("counter-test").unwrap();
        let g = CString::new(guid).unwrap();
        let res = CString::new("file:///tmp/counter%20resources/").unwrap();
        let c = unsafe { fmi2Instantiate(name.as_ptr(), fmu_type, g.as_ptr(), res.as_ptr(), &*cb, 0, 1) };
        let msgs = log.lock().unwrap().clone();
        if c.is_null() {
            (None, msgs)
        } else {
            (Some(Inst { c, log, _cb: cb }), msgs)
        }
    }
    fn new() -> Inst {
        Inst::try_new(GUID, fmi2CoSimulation).0.expect("instantiate")
    }
    fn last(&self) -> (fmi2Status, String, String) {
        self.log.lock().unwrap().last().cloned().expect("a message")
    }
    fn init(&self) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), fmi2OK);
        }
    }
    fn real(&self, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr, 1, &mut x) }, fmi2OK);
        x
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

#[test]
fn instantiation_checks_the_guid_the_type_and_passes_the_resources() {
    let (i, msgs) = Inst::try_new("{00000000-0000-0000-0000-000000000000}", fmi2CoSimulation);
    assert!(i.is_none());
    assert!(msgs.iter().any(|(s, c, m)| *s == fmi2Error && c == "logStatusError" && m.contains("fmuGUID") && m.contains(GUID)), "{msgs:?}");
    let (i, msgs) = Inst::try_new(GUID, fmi2ModelExchange);
    assert!(i.is_none());
    assert!(msgs.iter().any(|(_, _, m)| m.contains("counter is a co-simulation FMU")), "{msgs:?}");
    let (i, msgs) = Inst::try_new(GUID, fmi2CoSimulation);
    let i = i.unwrap();
    assert!(msgs.iter().any(|(s, c, m)| *s == fmi2OK && c == "logEvents" && m == "counter instantiated"), "{msgs:?}");
    // the layer parsed the resource URI (percent-encoded, trailing slash) for the model
    let inst = unsafe { &*(i.c as *const Instance<Counter>) };
    assert_eq!(inst.model().resources.as_deref(), Some(std::path::Path::new("/tmp/counter resources")));
    assert_eq!(inst.phase(), Phase::Instantiated);
}

#[test]
fn the_state_machine_is_checked_before_the_model_is_called() {
    let i = Inst::new();
    assert_eq!(unsafe { fmi2DoStep(i.c, 0.0, 0.1, 1) }, fmi2Error);
    assert_eq!(i.last().2, "fmi2DoStep must not be called in state instantiated");
    assert_eq!(unsafe { fmi2Reset(i.c) }, fmi2OK);
    i.init();
    assert_eq!(unsafe { fmi2SetupExperiment(i.c, 0, 0.0, 0.0, 0, 0.0) }, fmi2Error, "only in instantiated");
    assert_eq!(unsafe { fmi2DoStep(i.c, 0.0, 0.1, 1) }, fmi2Error, "the error state refuses a step");
    assert_eq!(i.last().2, "fmi2DoStep must not be called in state error");
    assert_eq!(unsafe { fmi2Reset(i.c) }, fmi2OK);
    // checked arguments: the model never sees a bad experiment or step
    assert_eq!(unsafe { fmi2SetupExperiment(i.c, 1, -1.0, 0.0, 0, 0.0) }, fmi2Error);
    assert_eq!(i.last().2, "fmi2SetupExperiment: tolerance = -1 must be finite and > 0");
    assert_eq!(unsafe { fmi2Reset(i.c) }, fmi2OK);
    i.init();
    assert_eq!(unsafe { fmi2DoStep(i.c, 0.0, 0.0, 1) }, fmi2Error);
    assert_eq!(i.last().2, "fmi2DoStep: communicationStepSize = 0 must be > 0");
    assert_eq!(unsafe { fmi2Reset(i.c) }, fmi2OK);
    i.init();
    assert_eq!(unsafe { fmi2DoStep(i.c, f64::NAN, 0.1, 1) }, fmi2Error);
    assert!(i.last().2.contains("not finite"));
    // the model's own error, prefixed with the function
    assert_eq!(unsafe { fmi2Reset(i.c) }, fmi2OK);
    i.init();
    assert_eq!(unsafe { fmi2DoStep(i.c, 5.0, 0.1, 1) }, fmi2Error);
    assert_eq!(i.last().2, "fmi2DoStep: currentCommunicationPoint = 5 s does not match the counter's time 0 s");
}

#[test]
fn the_four_value_types_through_one_generic_getter_and_setter() {
    let i = Inst::new();
    unsafe {
        assert_eq!(fmi2SetReal(i.c, [RATE, U].as_ptr(), 2, [2.0, 0.5].as_ptr()), fmi2OK);
        assert_eq!(fmi2SetBoolean(i.c, &PANICKY, 1, &7), fmi2OK, "any nonzero is true");
        let label = CString::new("deck 3").unwrap();
        assert_eq!(fmi2SetString(i.c, &LABEL, 1, &label.as_ptr()), fmi2OK);
        assert_eq!(fmi2SetInteger(i.c, &STEPS, 1, &3), fmi2Error, "the counter has no settable Integer");
        assert_eq!(i.last().2, "fmi2SetInteger: no Integer variable has value reference 2000");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        assert_eq!(fmi2SetReal(i.c, [RATE, U].as_ptr(), 2, [2.0, 0.5].as_ptr()), fmi2OK);
        assert_eq!(fmi2SetString(i.c, &LABEL, 1, &label.as_ptr()), fmi2OK);
        assert_eq!(fmi2SetBoolean(i.c, &PANICKY, 1, &7), fmi2OK);
        i.init();
        assert_eq!(i.real(RATE), 2.0);
        let mut b = -1;
        assert_eq!(fmi2GetBoolean(i.c, &PANICKY, 1, &mut b), fmi2OK);
        assert_eq!(b, fmi2True);
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(fmi2GetString(i.c, &LABEL, 1, &mut s), fmi2OK);
        assert_eq!(CStr::from_ptr(s).to_str().unwrap(), "deck 3");
        let mut n = -1;
        assert_eq!(fmi2GetInteger(i.c, &STEPS, 1, &mut n), fmi2OK);
        assert_eq!(n, 0);
        // a failing set changes nothing (the model's rule) and says why
        assert_eq!(fmi2SetReal(i.c, [U, RATE].as_ptr(), 2, [1.0, 3.0].as_ptr()), fmi2Error);
        assert_eq!(i.last().2, "fmi2SetReal: `rate` is fixed after initialisation (state is stepComplete)");
        // NULL arrays: legal with n = 0, an error naming the array otherwise
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        i.init();
        assert_eq!(fmi2GetReal(i.c, std::ptr::null(), 0, std::ptr::null_mut()), fmi2OK);
        assert_eq!(fmi2GetReal(i.c, &X, 1, std::ptr::null_mut()), fmi2Error);
        assert_eq!(i.last().2, "fmi2GetReal: `value` is NULL with 1 elements");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        assert_eq!(fmi2SetString(i.c, &LABEL, 1, &std::ptr::null()), fmi2Error);
        assert_eq!(i.last().2, "fmi2SetString: `value[i]` is NULL");
    }
}

#[test]
fn steps_a_discarded_step_and_the_status_functions() {
    let i = Inst::new();
    i.init();
    unsafe {
        assert_eq!(fmi2SetReal(i.c, &U, 1, &0.5), fmi2OK);
        assert_eq!(fmi2DoStep(i.c, 0.0, 0.5, 1), fmi2OK);
        assert_eq!(fmi2DoStep(i.c, 0.5, 0.5, 1), fmi2OK);
        assert_eq!(i.real(X), 1.5);
        assert_eq!(fmi2DoStep(i.c, 1.0, 2.0, 1), fmi2Discard);
        let (s, cat, msg) = i.last();
        assert_eq!((s, cat.as_str()), (fmi2Discard, "logStatusDiscard"));
        assert!(msg.contains("stays at t = 1"), "{msg}");
        let inst = &*(i.c as *const Instance<Counter>);
        assert_eq!(inst.phase(), Phase::StepFailed);
        let mut t = -1.0;
        assert_eq!(fmi2GetRealStatus(i.c, fmi2LastSuccessfulTime, &mut t), fmi2OK);
        assert_eq!(t, 1.0);
        let mut b = 7;
        assert_eq!(fmi2GetBooleanStatus(i.c, fmi2Terminated, &mut b), fmi2OK);
        assert_eq!(b, fmi2False);
        let mut st = fmi2OK;
        assert_eq!(fmi2GetStatus(i.c, fmi2DoStepStatus, &mut st), fmi2Discard);
        assert_eq!(fmi2DoStep(i.c, 1.0, 0.5, 1), fmi2Error, "stepFailed allows no step");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        assert_eq!(fmi2Terminate(i.c), fmi2Error, "not in instantiated");
    }
}

#[test]
fn fmu_states_round_trip_and_every_corruption_is_refused() {
    let i = Inst::new();
    let label = CString::new("saved").unwrap();
    unsafe {
        assert_eq!(fmi2SetString(i.c, &LABEL, 1, &label.as_ptr()), fmi2OK);
        i.init();
        assert_eq!(fmi2DoStep(i.c, 0.0, 0.25, 1), fmi2OK);
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(i.c, &mut st), fmi2OK);
        let mut n = 0;
        assert_eq!(fmi2SerializedFMUstateSize(i.c, st, &mut n), fmi2OK);
        let mut buf = vec![0 as fmi2Byte; n];
        assert_eq!(fmi2SerializeFMUstate(i.c, st, buf.as_mut_ptr(), n), fmi2OK);
        assert_eq!(fmi2DoStep(i.c, 0.25, 0.25, 1), fmi2OK);
        let after = i.real(X);
        assert_eq!(fmi2SetFMUstate(i.c, st), fmi2OK);
        assert_eq!(i.real(X), 0.25);
        assert_eq!(fmi2DoStep(i.c, 0.25, 0.25, 1), fmi2OK);
        assert_eq!(i.real(X), after);
        // into another instance, through the bytes; the phase comes with it
        let j = Inst::new();
        let mut st2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(j.c, buf.as_ptr(), n, &mut st2), fmi2OK);
        assert_eq!(fmi2SetFMUstate(j.c, st2), fmi2OK);
        assert_eq!((*(j.c as *const Instance<Counter>)).phase(), Phase::StepComplete);
        assert_eq!(j.real(X), 0.25);
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(fmi2GetString(j.c, &LABEL, 1, &mut s), fmi2OK);
        assert_eq!(CStr::from_ptr(s).to_str().unwrap(), "saved");
        // an existing state object is reused
        let again = st2;
        assert_eq!(fmi2DeSerializeFMUstate(j.c, buf.as_ptr(), n, &mut st2), fmi2OK);
        assert_eq!(st2, again);
        // a state belongs to the instance that made it: another instance refuses it (no pointer
        // probe: the instance's list of its states decides, on every platform)
        assert_eq!(fmi2SetFMUstate(i.c, st2), fmi2Error);
        assert_eq!(i.last().2, "fmi2SetFMUstate: FMUstate is not a state of this instance (or was freed)");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(i.c, &mut st2), fmi2Error, "not i's to free");
        assert!(!st2.is_null());
        for (c, s) in [(i.c, &mut st), (j.c, &mut st2)] {
            let freed = *s;
            assert_eq!(fmi2FreeFMUstate(c, s), fmi2OK);
            assert!(s.is_null());
            assert_eq!(fmi2SetFMUstate(c, freed), fmi2Error, "a freed state");
            assert_eq!(fmi2Reset(c), fmi2OK);
        }
        // an instance freed with its states still live frees them (j is freed when dropped)
        let mut live: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(j.c, &mut live), fmi2OK);
        assert_eq!((*(j.c as *const Instance<Counter>)).live_states(), 1);
        // every truncation and every single bit flip is refused (through the safe instance)
        let bytes: Vec<u8> = buf.iter().map(|&b| b as u8).collect();
        let mut inst = Instance::<Counter>::new(Logger::silent(&LOG_CATEGORIES), None).unwrap();
        let mut dst = FmuState::<Counter>::new();
        inst.deserialize_state(&bytes, &mut dst).unwrap();
        assert_eq!(dst.image(), Some(&bytes[..]));
        for k in 0..bytes.len() {
            assert!(inst.deserialize_state(&bytes[..k], &mut dst).is_err(), "truncated to {k}");
        }
        for k in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[k] ^= 1 << bit;
                assert!(inst.deserialize_state(&b, &mut dst).is_err(), "byte {k} bit {bit}");
            }
        }
        assert_eq!(dst.payload().label, "saved", "a refused image leaves the state as it was");
        let e = inst.deserialize_state(&[], &mut dst).unwrap_err();
        assert_eq!(e, "empty serialized state");
        let e = inst.deserialize_state(b"TOUCHDWN\x03\0\0\0", &mut dst).unwrap_err();
        assert_eq!(e, "not a counter FMU state (bad magic)");
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert_eq!(inst.deserialize_state(&v2, &mut dst).unwrap_err(), "format version 2, this FMU reads version 3");
    }
}

#[test]
fn a_panic_in_the_model_is_fatal_not_an_abort() {
    let i = Inst::new();
    unsafe {
        assert_eq!(fmi2SetBoolean(i.c, &PANICKY, 1, &1), fmi2OK);
        i.init();
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(i.c, &mut st), fmi2OK);
        assert_eq!(fmi2DoStep(i.c, 0.0, 0.1, 1), fmi2Fatal);
        let (s, cat, msg) = i.last();
        assert_eq!((s, cat.as_str()), (fmi2Fatal, "logStatusFatal"));
        assert_eq!(msg, "fmi2DoStep: internal error (panic): the counter panics on request");
        assert_eq!(fmi2Reset(i.c), fmi2Error, "nothing but freeing after fatal");
        assert_eq!(fmi2FreeFMUstate(i.c, &mut st), fmi2OK, "states can still be freed");
    }
}

#[test]
fn foreign_pointers_are_refused_and_the_unsupported_functions_say_so() {
    let i = Inst::new();
    let junk = [0u64; 32];
    let p = junk.as_ptr() as fmi2Component;
    unsafe {
        assert_eq!(fmi2Reset(p), fmi2Error);
        assert_eq!(fmi2SetFMUstate(i.c, p), fmi2Error);
        assert_eq!(i.last().2, "fmi2SetFMUstate: FMUstate is not a state of this instance (or was freed)");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        // an instance pointer is no state, a state pointer no instance
        assert_eq!(fmi2SetFMUstate(i.c, i.c), fmi2Error);
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        i.init();
        let mut x = 0.0;
        // the defaults: not supported, before any look at the (here NULL) arrays
        assert_eq!(fmi2GetDirectionalDerivative(i.c, &X, 1, &U, 1, std::ptr::null(), &mut x), fmi2Error);
        assert_eq!(i.last().2, "fmi2GetDirectionalDerivative: not provided: providesDirectionalDerivative = false");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        i.init();
        // the capabilities the counter provides check their arrays and orders
        assert_eq!(fmi2SetRealInputDerivatives(i.c, std::ptr::null(), 1, std::ptr::null(), std::ptr::null()), fmi2Error);
        assert_eq!(i.last().2, "fmi2SetRealInputDerivatives: `vr` is NULL with 1 elements");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        i.init();
        assert_eq!(fmi2GetRealOutputDerivatives(i.c, &X, 1, &2, &mut x), fmi2Error);
        assert_eq!(i.last().2, "fmi2GetRealOutputDerivatives: order[0] = 2: the orders provided are 1..=1 (maxOutputDerivativeOrder)");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        assert_eq!(fmi2CancelStep(i.c), fmi2Error);
        assert!(i.last().2.starts_with("fmi2CancelStep: not supported: canRunAsynchronuously = false"));
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(), "default");
    }
}

#[test]
fn debug_logging_switches_the_model_categories() {
    let i = Inst::new();
    unsafe {
        let cat = CString::new("logCounter").unwrap();
        assert_eq!(fmi2SetDebugLogging(i.c, 0, 1, &cat.as_ptr()), fmi2OK);
        i.init();
        assert!(!i.log.lock().unwrap().iter().any(|(_, _, m)| m.starts_with("starting")), "logCounter off");
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        assert_eq!(fmi2SetDebugLogging(i.c, 1, 1, &cat.as_ptr()), fmi2OK);
        i.init();
        assert_eq!(i.last(), (fmi2OK, "logCounter".into(), "starting at x = 0".into()));
        let bad = CString::new("logEverything").unwrap();
        assert_eq!(fmi2SetDebugLogging(i.c, 1, 1, &bad.as_ptr()), fmi2Error);
        assert!(i.last().2.contains("unknown log category `logEverything` (known: logEvents,"));
    }
}

/// The optional capabilities the counter declares (CAN_INTERPOLATE_INPUTS, order-1 output
/// derivatives) reach its callbacks; the oracle is the exact integral of the input polynomial:
/// x(h) = (rate + u) h + du h^2 / 2 and x' = rate + u(h) with u(h) = u + du h.
#[test]
fn input_and_output_derivatives_reach_the_model_that_provides_them() {
    let i = Inst::new();
    i.init();
    unsafe {
        let mut d = f64::NAN;
        assert_eq!(fmi2GetRealOutputDerivatives(i.c, &X, 1, &1, &mut d), fmi2OK);
        assert_eq!(d, 1.0, "rate 1, u 0");
        assert_eq!(fmi2SetReal(i.c, &U, 1, &0.5), fmi2OK);
        assert_eq!(fmi2SetRealInputDerivatives(i.c, &U, 1, &1, &2.0), fmi2OK);
        assert_eq!(fmi2DoStep(i.c, 0.0, 0.5, 1), fmi2OK);
        assert_eq!(i.real(X), 1.5 * 0.5 + 0.5 * 2.0 * 0.25);
        assert_eq!(i.real(U), 1.5);
        assert_eq!(fmi2GetRealOutputDerivatives(i.c, &X, 1, &1, &mut d), fmi2OK);
        assert_eq!(d, 2.5);
        // the model's own refusals come back as errors, naming the problem
        assert_eq!(fmi2SetRealInputDerivatives(i.c, &U, 1, &2, &1.0), fmi2Error);
        assert!(i.last().2.contains("order 2: the counter interpolates its input linearly"), "{:?}", i.last());
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        i.init();
        assert_eq!(fmi2GetRealOutputDerivatives(i.c, &U, 1, &1, &mut d), fmi2Error);
        assert!(i.last().2.ends_with("value reference 1000 is no Real output"), "{:?}", i.last());
    }
}
