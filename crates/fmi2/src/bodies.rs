//! The generic bodies of the 34 FMI 2.0 common and co-simulation functions, over a model `M`.
//! [`export_fmi2!`](crate::export_fmi2) expands to `#[no_mangle] extern "C"` shims calling them.
//!
//! Every function: finds its instance in the registry of live instances (or probes an unknown
//! pointer's magic number without a dereference), checks its pointers (a NULL array with n = 0 is
//! legal), checks the state machine ([`mask`]), runs its body under `catch_unwind` so no panic
//! reaches the importer (a panic gives `fmi2Fatal`), reports problems through the importer's
//! logger, and returns the status. A function returning `fmi2Error` puts the instance in the
//! `error` state, from which `fmi2SetFMUstate`, `fmi2Reset`, the getters and `fmi2FreeInstance`
//! are allowed; the model's data are left as they were before the failing call.
//!
//! `fmi2CancelStep` is never supported (`canRunAsynchronuously = false`: `fmi2DoStep` completes
//! before it returns); the derivative functions are the model's, called only when the model's capability flags
//! (`FmuModel::CAN_INTERPOLATE_INPUTS`, `MAX_OUTPUT_DERIVATIVE_ORDER`,
//! `PROVIDES_DIRECTIONAL_DERIVATIVE`, from its variable table) provide them; else "not provided".
//!
//! # Safety
//! Each function is to be called as the FMI 2.0 standard says an importer calls it: the pointers
//! are NULL or valid for the sizes given, strings are NUL-terminated, and one instance is not used
//! from two threads at once.
#![allow(clippy::too_many_arguments)]

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use crate::registry::{self, probe_u64};
use crate::types::*;
use crate::value::{c_string, slice_in, slice_out};
use crate::{mask, FmiValue, FmuModel, FmuState, InArray, Instance, Logger, OutArray, Phase, CAT_DISCARD, CAT_ERROR, CAT_FATAL};

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// The instance behind `c`, if `c` is a live instance of model `M` (NULL, foreign and freed
/// pointers are rejected without being dereferenced).
///
/// A component not in the registry is not necessarily foreign: a host may unload and reload this
/// library while its instances live (ecos 0.7.2 does between two instances of one FMU), which
/// empties the registry. Such a component is recognised by its magic number, read without a
/// dereference (`probe_u64`), and registered again.
unsafe fn instance_mut<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    if !registry::is_registered(c as usize) {
        let magic_at = (c as usize).checked_add(std::mem::offset_of!(Instance<M>, magic))?;
        if probe_u64(magic_at) != Some(Instance::<M>::MAGIC) {
            return None;
        }
        registry::register(c as usize);
    }
    // SAFETY: `c` was returned by fmi2Instantiate (Box::into_raw) and not yet freed: it is in the
    // registry, or carries the magic number a free clears. The importer must not use one instance
    // from two threads at once (FMI 2.0).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    (inst.magic == Instance::<M>::MAGIC).then_some(inst)
}

/// Common frame of every function taking an instance: state check, panic guard, error reporting.
unsafe fn guard<M: FmuModel>(c: fmi2Component, fname: &str, allowed: u32, f: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, String>) -> fmi2Status {
    let Some(inst) = (unsafe { instance_mut::<M>(c) }) else {
        return fmi2Error;
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if !inst.phase.is_in(allowed) {
            return Err(format!("{fname} must not be called in state {}", inst.phase.name()));
        }
        f(&mut *inst).map_err(|e| format!("{fname}: {e}"))
    }));
    match outcome {
        Ok(Ok(s)) => s,
        Ok(Err(msg)) => {
            let _ = catch_unwind(AssertUnwindSafe(|| inst.log.log(fmi2Error, CAT_ERROR, &msg)));
            if inst.phase != Phase::Fatal {
                inst.phase = Phase::Error;
            }
            fmi2Error
        }
        Err(p) => {
            inst.phase = Phase::Fatal;
            let msg = format!("{fname}: internal error (panic): {}", panic_text(&*p));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.log.log(fmi2Fatal, CAT_FATAL, &msg)));
            fmi2Fatal
        }
    }
}

/// The saved state behind `s`, if instance `i` made it and has not freed it. The instance's list
/// of its states decides before any dereference, so a NULL, foreign or freed pointer (or a state
/// of another instance) is refused the same way on every platform.
unsafe fn state_mut<'a, M: FmuModel>(i: &Instance<M>, s: fmi2FMUstate) -> Result<&'a mut FmuState<M>, String> {
    if s.is_null() {
        return Err("FMUstate is NULL".into());
    }
    if !i.states.contains(&(s as usize)) {
        return Err("FMUstate is not a state of this instance (or was freed)".into());
    }
    // SAFETY: a pointer this instance returned from fmi2GetFMUstate/fmi2DeSerializeFMUstate
    // (Box::into_raw) and has not freed (fmi2FreeFMUstate removes it from the list).
    let st = unsafe { &mut *(s as *mut FmuState<M>) };
    if st.magic != FmuState::<M>::MAGIC {
        return Err("FMUstate is not a state of this FMU".into());
    }
    Ok(st)
}

/// Hand a new state to the importer: `*out` points to it and the instance lists it as its own.
unsafe fn give_state<M: FmuModel>(i: &mut Instance<M>, st: Box<FmuState<M>>, out: *mut fmi2FMUstate) {
    let p = Box::into_raw(st);
    i.states.push(p as usize);
    // SAFETY: `out` was checked non-NULL by the caller.
    unsafe { *out = p as fmi2FMUstate };
}

// =============================== common functions ===============================

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(c: fmi2Component, logging_on: fmi2Boolean, n_categories: usize, categories: *const fmi2String) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
            let cats = slice_in(categories, n_categories, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                names.push(c_string(p, "categories[i]")?);
            }
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            inst.set_debug_logging(logging_on != 0, &refs)
        })
    }
}

/// Keep this library loaded until the process exits, whatever the importer's `FreeLibrary` calls:
/// the Windows counterpart of the Linux binary's `-z nodelete` (build.rs). Without it every reload
/// of the DLL took a new Windows TLS index for Rust's thread-locals and never gave it back, and a
/// host that loads and unloads the FMU (fmpy's sweeps do, per chunk) aborted after about a
/// thousand reloads: "fatal runtime error: out of TLS indexes" (scripts/cross/check.sh, 2000
/// reloads with threads under wine). Pinned, a reload finds the module still loaded.
#[cfg(windows)]
fn pin_module() {
    #[link(name = "kernel32")]
    extern "system" {
        fn GetModuleHandleExW(flags: u32, module_name: *const u16, module: *mut *mut core::ffi::c_void) -> i32;
    }
    const GET_MODULE_HANDLE_EX_FLAG_PIN: u32 = 0x1;
    const GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS: u32 = 0x4;
    let mut module = ptr::null_mut();
    // SAFETY: with FROM_ADDRESS the name is any address inside this module (this function's);
    // `module` receives the handle, which a pinned module never needs released.
    let _ = unsafe {
        GetModuleHandleExW(GET_MODULE_HANDLE_EX_FLAG_PIN | GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS, pin_module as *const () as *const u16, &mut module)
    };
}

#[cfg(not(windows))]
fn pin_module() {}

unsafe fn instantiate_inner<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() || !(functions as usize).is_multiple_of(std::mem::align_of::<fmi2CallbackFunctions>()) {
        return ptr::null_mut();
    }
    pin_module();
    // SAFETY: non-NULL; copied, since the importer's struct may not outlive this call.
    let cb: fmi2CallbackFunctions = unsafe { *functions };
    let name = if instance_name.is_null() {
        None
    } else {
        // SAFETY: NUL-terminated string from the importer.
        Some(unsafe { CStr::from_ptr(instance_name) }.to_owned())
    };
    let log = Logger::new(cb.logger, cb.componentEnvironment, name.clone().unwrap_or_default(), logging_on != 0, M::LOG_CATEGORIES);
    let fail = |msg: &str| {
        log.log(fmi2Error, CAT_ERROR, &format!("fmi2Instantiate: {msg}"));
        ptr::null_mut()
    };
    if name.is_none() {
        return fail("instanceName is NULL");
    }
    if fmu_type != fmi2CoSimulation {
        return fail(&format!("fmuType = {fmu_type}: {} is a co-simulation FMU (fmi2CoSimulation = 1) only; Model Exchange is not provided", M::NAME));
    }
    let guid = match unsafe { c_string(guid, "fmuGUID") } {
        Ok(g) => g,
        Err(e) => return fail(&e),
    };
    if guid != M::GUID {
        return fail(&format!("fmuGUID {guid} does not match this binary's {} (modelDescription.xml and binary from different builds)", M::GUID));
    }
    let resources = if resource_location.is_null() {
        None
    } else {
        let loc = match unsafe { c_string(resource_location, "fmuResourceLocation") } {
            Ok(l) => l,
            Err(e) => return fail(&e),
        };
        match crate::uri::resource_dir_from_uri(&loc) {
            Ok(p) => Some(p),
            Err(e) => return fail(&e),
        }
    };
    match M::instantiate(resources, &log) {
        Ok(model) => {
            let c = Box::into_raw(Box::new(Instance::with_model(log, model))) as fmi2Component;
            registry::register(c as usize);
            c
        }
        Err(e) => fail(&e),
    }
}

/// `fmi2Instantiate`.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let _ = visible; // no user interface
    catch_unwind(AssertUnwindSafe(|| unsafe { instantiate_inner::<M>(instance_name, fmu_type, guid, resource_location, functions, logging_on) }))
        .unwrap_or(ptr::null_mut())
}

/// `fmi2FreeInstance`.
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
        if let Some(inst) = instance_mut::<M>(c) {
            inst.magic = 0;
            registry::unregister(c as usize);
            for &p in &inst.states {
                // SAFETY: states this instance made and the importer has not freed; their
                // pointers die with the instance (FMI 2.0: fmi2FreeInstance frees all memory).
                let mut st = Box::from_raw(p as *mut FmuState<M>);
                st.magic = 0;
                drop(st);
            }
            // SAFETY: allocated by Box::into_raw in fmi2Instantiate; freed once (it has left the
            // registry and its magic is cleared, so no later call reaches it).
            drop(Box::from_raw(c as *mut Instance<M>));
        }
    }));
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            inst.setup_experiment((tolerance_defined != 0).then_some(tolerance), start_time, (stop_time_defined != 0).then_some(stop_time))
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { guard::<M>(c, "fmi2EnterInitializationMode", mask::ENTER_INIT, |i| i.enter_initialization_mode()) }
}

/// `fmi2ExitInitializationMode`.
pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { guard::<M>(c, "fmi2ExitInitializationMode", mask::EXIT_INIT, |i| i.exit_initialization_mode()) }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { guard::<M>(c, "fmi2Terminate", mask::TERMINATE, |i| i.terminate()) }
}

/// `fmi2Reset`.
pub unsafe fn reset<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { guard::<M>(c, "fmi2Reset", mask::RESET, |i| i.reset()) }
}

// ------------------------------ getters and setters ------------------------------

/// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`, `fmi2GetString` (`T` = `f64`, `i32`,
/// `bool`, `String`).
pub unsafe fn get<M: FmuModel, T: FmiValue>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut T::C) -> fmi2Status {
    unsafe {
        guard::<M>(c, T::GET, mask::GET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let out = slice_out(value, nvr, "value")?;
            T::get_c(i, vr, out)
        })
    }
}

/// `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`, `fmi2SetString` (`T` = `f64`, `i32`,
/// `bool`, `String`).
pub unsafe fn set<M: FmuModel, T: FmiValue>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const T::C) -> fmi2Status {
    unsafe {
        guard::<M>(c, T::SET, mask::SET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let v = slice_in(value, nvr, "value")?;
            T::set_c(i, vr, v)
        })
    }
}

// ---------------------------------- FMU state ----------------------------------

/// `fmi2GetFMUstate`.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetFMUstate", mask::FMU_STATE, |i| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            if (*state).is_null() {
                let mut st = Box::new(FmuState::<M>::new());
                let s = i.get_state(&mut st)?;
                give_state(i, st, state);
                Ok(s)
            } else {
                let st = state_mut(i, *state)?;
                i.get_state(st)
            }
        })
    }
}

/// `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetFMUstate", mask::FMU_STATE, |i| {
            let st = state_mut(i, state)?;
            i.set_state(st)
        })
    }
}

/// `fmi2FreeFMUstate`.
pub unsafe fn free_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2FreeFMUstate", mask::FREE_FMU_STATE, |i| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            if (*state).is_null() {
                return Ok(fmi2OK);
            }
            let st = state_mut(i, *state)?;
            st.magic = 0;
            i.states.retain(|&a| a != *state as usize);
            // SAFETY: allocated by Box::into_raw in fmi2GetFMUstate/fmi2DeSerializeFMUstate.
            drop(Box::from_raw(*state as *mut FmuState<M>));
            *state = ptr::null_mut();
            Ok(fmi2OK)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, |i| {
            if size.is_null() {
                return Err("size is NULL".into());
            }
            let st = state_mut(i, state)?;
            i.serialize_state(st)?;
            *size = st.image.len();
            Ok(fmi2OK)
        })
    }
}

/// `fmi2SerializeFMUstate`.
pub unsafe fn serialize_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate, serialized: *mut fmi2Byte, size: usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SerializeFMUstate", mask::FMU_STATE, |i| {
            let st = state_mut(i, state)?;
            i.serialize_state(st)?;
            let n = st.image.len();
            if size < n {
                return Err(format!("buffer of {size} bytes, the state needs {n} (fmi2SerializedFMUstateSize)"));
            }
            let out = slice_out(serialized as *mut u8, n, "serializedState")?;
            out.copy_from_slice(&st.image);
            Ok(fmi2OK)
        })
    }
}

/// `fmi2DeSerializeFMUstate`.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(c: fmi2Component, serialized: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, |i| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            let bytes = slice_in(serialized as *const u8, size, "serializedState")?;
            if (*state).is_null() {
                let mut st = Box::new(FmuState::<M>::new());
                let s = i.deserialize_state(bytes, &mut st)?;
                give_state(i, st, state);
                Ok(s)
            } else {
                let st = state_mut(i, *state)?;
                i.deserialize_state(bytes, st)
            }
        })
    }
}

// ------------------------------ derivatives (the model's) ------------------------------

/// `fmi2GetDirectionalDerivative`.
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetDirectionalDerivative", mask::DIRECTIONAL, |i| {
            if !M::PROVIDES_DIRECTIONAL_DERIVATIVE {
                return Err("not provided: providesDirectionalDerivative = false".into());
            }
            let (m, cx) = i.parts();
            m.get_directional_derivative(
                &cx,
                InArray::new(v_unknown_ref, n_unknown, "vUnknown_ref"),
                InArray::new(v_known_ref, n_known, "vKnown_ref"),
                InArray::new(dv_known, n_known, "dvKnown"),
                OutArray::new(dv_unknown, n_unknown, "dvUnknown"),
            )?;
            Ok(fmi2OK)
        })
    }
}

/// `fmi2SetRealInputDerivatives`.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetRealInputDerivatives", mask::SET_INPUT_DERIVATIVES, |i| {
            if !M::CAN_INTERPOLATE_INPUTS {
                return Err("not provided: canInterpolateInputs = false".into());
            }
            let (m, cx) = i.parts();
            m.set_real_input_derivatives(&cx, InArray::new(vr, nvr, "vr"), InArray::new(order, nvr, "order"), InArray::new(value, nvr, "value"))?;
            Ok(fmi2OK)
        })
    }
}

/// `fmi2GetRealOutputDerivatives`.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetRealOutputDerivatives", mask::GET_OUTPUT_DERIVATIVES, |i| {
            if M::MAX_OUTPUT_DERIVATIVE_ORDER == 0 {
                return Err("not provided: maxOutputDerivativeOrder = 0".into());
            }
            let orders = slice_in(order, nvr, "order")?;
            if let Some(k) = orders.iter().position(|&o| o < 1 || o as i64 > M::MAX_OUTPUT_DERIVATIVE_ORDER as i64) {
                return Err(format!("order[{k}] = {}: the orders provided are 1..={} (maxOutputDerivativeOrder)", orders[k], M::MAX_OUTPUT_DERIVATIVE_ORDER));
            }
            let (m, cx) = i.parts();
            m.get_real_output_derivatives(&cx, InArray::new(vr, nvr, "vr"), InArray::new(order, nvr, "order"), OutArray::new(value, nvr, "value"))?;
            Ok(fmi2OK)
        })
    }
}

// ---------------------------- co-simulation functions ----------------------------

/// `fmi2DoStep`.
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2DoStep", mask::DO_STEP, |i| {
            i.do_step(current_communication_point, communication_step_size, no_set_fmu_state_prior_to_current_point != 0)
        })
    }
}

/// `fmi2CancelStep`: never a step in progress.
pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2CancelStep", mask::ALIVE, |_| {
            Err("not supported: canRunAsynchronuously = false, fmi2DoStep completes before it returns, so no step is ever in progress".into())
        })
    }
}

fn status_unavailable<M: FmuModel>(i: &Instance<M>, fname: &str, kind: fmi2StatusKind) -> Result<fmi2Status, String> {
    i.log.log(fmi2Discard, CAT_DISCARD, &format!("{fname}: status kind {kind} is not available"));
    Ok(fmi2Discard)
}

/// `fmi2GetStatus`: `fmi2DoStep` never returns `fmi2Pending`, so `fmi2DoStepStatus` has nothing
/// to report.
pub unsafe fn get_status<M: FmuModel>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            status_unavailable(i, "fmi2GetStatus", s)
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
pub unsafe fn get_real_status<M: FmuModel>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetRealStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            if s == fmi2LastSuccessfulTime {
                *value = i.last_successful_time();
                Ok(fmi2OK)
            } else {
                status_unavailable(i, "fmi2GetRealStatus", s)
            }
        })
    }
}

/// `fmi2GetIntegerStatus`: nothing to report.
pub unsafe fn get_integer_status<M: FmuModel>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetIntegerStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            status_unavailable(i, "fmi2GetIntegerStatus", s)
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (the model's [`FmuModel::terminated`]).
pub unsafe fn get_boolean_status<M: FmuModel>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetBooleanStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            if s == fmi2Terminated {
                *value = if i.model().terminated() { fmi2True } else { fmi2False };
                Ok(fmi2OK)
            } else {
                status_unavailable(i, "fmi2GetBooleanStatus", s)
            }
        })
    }
}

/// `fmi2GetStringStatus`: nothing to report.
pub unsafe fn get_string_status<M: FmuModel>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetStringStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            status_unavailable(i, "fmi2GetStringStatus", s)
        })
    }
}
