//! The FMI 2.0 Co-Simulation interface: the 34 common and co-simulation functions, exported
//! unprefixed from the cdylib (`#[no_mangle] extern "C"`; a linker version script written by
//! `build.rs` keeps every other symbol local). All `unsafe` code of the crate is in this module.
//!
//! Every function: checks its pointers (a NULL array with n = 0 is legal), checks the state machine
//! (the FMI 2.0 co-simulation table, bit masks as in the Modelica Reference FMUs), runs its body
//! under `catch_unwind` so no panic reaches the importer (a panic gives `fmi2Fatal`), reports
//! problems through the importer's logger with the format `"%s"` and the text as the argument, and
//! returns the status. A function returning `fmi2Error` puts the instance in the `error` state,
//! from which `fmi2SetFMUstate`, `fmi2Reset`, the getters and `fmi2FreeInstance` are allowed; the
//! instance's data are left as they were before the failing call.
//!
//! Not supported (logged, `fmi2Error`): directional derivatives (`providesDirectionalDerivative =
//! false`), input derivatives (`canInterpolateInputs = false`), output derivatives
//! (`maxOutputDerivativeOrder = 0`), `fmi2CancelStep` (`canRunAsynchronuously = false`).
#![allow(non_snake_case, clippy::missing_safety_doc)]

pub mod instance;
pub mod state;
pub use touchdown_fmi2::{types, uri};

use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use instance::{mask, phase_name, Instance, Logger, CAT_ERROR, CAT_FATAL, ERROR, FATAL, INSTANCE_MAGIC};
use state::{FmuState, STATE_MAGIC};
pub use types::*;

/// Call the importer's variadic logger with `"%s"` and the message as its argument.
pub(crate) fn call_logger(
    f: unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
    env: fmi2ComponentEnvironment,
    name: &CStr,
    status: fmi2Status,
    category: &CStr,
    text: &CStr,
) {
    // SAFETY: `f` is the importer's fmi2CallbackLogger; all strings are valid NUL-terminated
    // strings that outlive the call, and the format "%s" consumes exactly the one vararg given.
    unsafe { f(env, name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), text.as_ptr()) }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Addresses of the live instances (returned by `fmi2Instantiate`, not yet freed).
///
/// The one piece of global mutable state in the crate, and it holds no model data: without it a
/// foreign non-NULL pointer passed as `fmi2Component` would be dereferenced to read the magic
/// number (a zeroed 256-byte buffer made the magic check read 12 kB past it: SIGSEGV). With it a
/// component is checked before any dereference. A `Mutex` (held only for the lookup, insertion or
/// removal) keeps it correct when instances live on several threads.
static LIVE_INSTANCES: std::sync::Mutex<Vec<usize>> = std::sync::Mutex::new(Vec::new());

fn live_instances() -> std::sync::MutexGuard<'static, Vec<usize>> {
    // A panic while the lock was held cannot leave the Vec inconsistent (push/retain/contains).
    LIVE_INSTANCES.lock().unwrap_or_else(|e| e.into_inner())
}

fn register_instance(c: fmi2Component) {
    let mut live = live_instances();
    if !live.contains(&(c as usize)) {
        live.push(c as usize);
    }
}

/// Remove `c` from the live instances; `false` if it was not one.
fn unregister_instance(c: fmi2Component) -> bool {
    let mut live = live_instances();
    let n = live.len();
    live.retain(|&a| a != c as usize);
    live.len() != n
}

/// The 8 bytes at `addr`, read without dereferencing: written through a pipe, which fails with
/// EFAULT (instead of a SIGSEGV) when the memory is not readable. `None` if unreadable.
fn probe_u64(addr: usize) -> Option<u64> {
    let mut fds = [0 as libc::c_int; 2];
    // SAFETY: pipe2 writes two descriptors into `fds`.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return None;
    }
    let mut v = 0u64;
    // SAFETY: the kernel checks `addr` (EFAULT when unreadable); `v` is 8 writable bytes; both
    // descriptors are ours and closed here.
    let ok = unsafe {
        libc::write(fds[1], addr as *const libc::c_void, 8) == 8
            && libc::read(fds[0], &mut v as *mut u64 as *mut libc::c_void, 8) == 8
    };
    unsafe {
        libc::close(fds[0]);
        libc::close(fds[1]);
    }
    ok.then_some(v)
}

/// The instance behind `c`, if `c` is a live instance of ours (NULL, foreign and freed pointers
/// are rejected without being dereferenced).
///
/// A component not in the registry is not necessarily foreign: a host may unload and reload this
/// library while its instances live (ecos 0.7.2 does between two instances of one FMU), which
/// empties the registry. Such a component is recognised by its magic number, read without a
/// dereference ([`probe_u64`]), and registered again.
unsafe fn instance_mut<'a>(c: fmi2Component) -> Option<&'a mut Instance> {
    if c.is_null() || (c as usize) % std::mem::align_of::<Instance>() != 0 {
        return None;
    }
    if !live_instances().contains(&(c as usize)) {
        let magic_at = (c as usize).checked_add(std::mem::offset_of!(Instance, magic))?;
        if probe_u64(magic_at) != Some(INSTANCE_MAGIC) {
            return None;
        }
        register_instance(c);
    }
    // SAFETY: `c` was returned by fmi2Instantiate (Box::into_raw) and not yet freed: it is in the
    // registry, or carries the magic number a free clears. The importer must not use one instance
    // from two threads at once (FMI 2.0).
    let inst = unsafe { &mut *(c as *mut Instance) };
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
}

/// Common frame of every function taking an instance: state check, panic guard, error reporting.
unsafe fn guard(
    c: fmi2Component,
    fname: &str,
    allowed: u32,
    f: impl FnOnce(&mut Instance) -> Result<fmi2Status, String>,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance_mut(c) }) else {
        return fmi2Error;
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if inst.phase & allowed == 0 {
            return Err(format!("{fname} must not be called in state {}", phase_name(inst.phase)));
        }
        f(&mut *inst).map_err(|e| format!("{fname}: {e}"))
    }));
    match outcome {
        Ok(Ok(s)) => s,
        Ok(Err(msg)) => {
            let _ = catch_unwind(AssertUnwindSafe(|| inst.log.log(fmi2Error, CAT_ERROR, &msg)));
            if inst.phase != FATAL {
                inst.phase = ERROR;
            }
            fmi2Error
        }
        Err(p) => {
            inst.phase = FATAL;
            let msg = format!("{fname}: internal error (panic): {}", panic_text(&*p));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.log.log(fmi2Fatal, CAT_FATAL, &msg)));
            fmi2Fatal
        }
    }
}

/// Input array of `n` elements (NULL allowed when `n == 0`).
unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("`{what}` is NULL with {n} elements"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) || (p as usize) % std::mem::align_of::<T>() != 0 {
        return Err(format!("`{what}`: bad array ({n} elements)"));
    }
    // SAFETY: non-NULL, aligned, and the importer guarantees n readable elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Output array of `n` elements (NULL allowed when `n == 0`).
unsafe fn slice_out<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("`{what}` is NULL with {n} elements"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) || (p as usize) % std::mem::align_of::<T>() != 0 {
        return Err(format!("`{what}`: bad array ({n} elements)"));
    }
    // SAFETY: non-NULL, aligned, and the importer guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A saved state behind `s`, if it is one of ours.
unsafe fn state_mut<'a>(s: fmi2FMUstate) -> Result<&'a mut FmuState, String> {
    if s.is_null() {
        return Err("FMUstate is NULL".into());
    }
    if (s as usize) % std::mem::align_of::<FmuState>() != 0 {
        return Err("FMUstate is not a state of this FMU".into());
    }
    // A foreign pointer is refused without a dereference (as a foreign component): its magic is
    // read through a pipe first.
    let magic_at = (s as usize).checked_add(std::mem::offset_of!(FmuState, magic));
    if magic_at.and_then(probe_u64) != Some(STATE_MAGIC) {
        return Err("FMUstate is not a state of this FMU (or was freed)".into());
    }
    // SAFETY: a pointer returned by fmi2GetFMUstate/fmi2DeSerializeFMUstate and not yet freed
    // (its magic number, cleared when it is freed, is there).
    let st = unsafe { &mut *(s as *mut FmuState) };
    if st.magic != STATE_MAGIC {
        return Err("FMUstate is not a state of this FMU (or was freed)".into());
    }
    Ok(st)
}

unsafe fn c_string(p: fmi2String, what: &str) -> Result<String, String> {
    if p.is_null() {
        return Err(format!("`{what}` is NULL"));
    }
    // SAFETY: a NUL-terminated string from the importer.
    unsafe { CStr::from_ptr(p) }.to_str().map(str::to_owned).map_err(|_| format!("`{what}` is not UTF-8"))
}

// =============================== common functions ===============================

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
            let cats = slice_in(categories, nCategories, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                names.push(c_string(p, "categories[i]")?);
            }
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            inst.set_debug_logging(loggingOn != 0, &refs)
        })
    }
}

unsafe fn instantiate(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() || (functions as usize) % std::mem::align_of::<fmi2CallbackFunctions>() != 0 {
        return ptr::null_mut();
    }
    // SAFETY: non-NULL; copied, since the importer's struct may not outlive this call.
    let cb: fmi2CallbackFunctions = unsafe { *functions };
    let name = if instance_name.is_null() {
        None
    } else {
        // SAFETY: NUL-terminated string from the importer.
        Some(unsafe { CStr::from_ptr(instance_name) }.to_owned())
    };
    let log = Logger {
        cb: cb.logger,
        env: cb.componentEnvironment,
        name: name.clone().unwrap_or_default(),
        on: logging_on != 0,
        mask: (1 << crate::vars::LOG_CATEGORIES.len()) - 1,
    };
    let fail = |msg: &str| {
        log.log(fmi2Error, CAT_ERROR, &format!("fmi2Instantiate: {msg}"));
        ptr::null_mut()
    };
    if name.is_none() {
        return fail("instanceName is NULL");
    }
    if fmu_type != fmi2CoSimulation {
        return fail(&format!(
            "fmuType = {fmu_type}: touchdown is a co-simulation FMU (fmi2CoSimulation = 1) only; Model Exchange is not provided"
        ));
    }
    let guid = match unsafe { c_string(guid, "fmuGUID") } {
        Ok(g) => g,
        Err(e) => return fail(&e),
    };
    if guid != crate::vars::GUID {
        return fail(&format!(
            "fmuGUID {guid} does not match this binary's {} (modelDescription.xml and binary from different builds)",
            crate::vars::GUID
        ));
    }
    let resources = if resource_location.is_null() {
        None
    } else {
        let loc = match unsafe { c_string(resource_location, "fmuResourceLocation") } {
            Ok(l) => l,
            Err(e) => return fail(&e),
        };
        match uri::resource_dir_from_uri(&loc) {
            Ok(p) => Some(p),
            Err(e) => return fail(&e),
        }
    };
    match Instance::new(log, resources) {
        Ok(inst) => {
            let c = Box::into_raw(Box::new(inst)) as fmi2Component;
            register_instance(c);
            c
        }
        Err(e) => {
            // `log` moved into Instance::new only on success; rebuild a logger to report
            let l = Logger {
                cb: cb.logger,
                env: cb.componentEnvironment,
                name: name.unwrap_or_default(),
                on: logging_on != 0,
                mask: 0,
            };
            l.log(fmi2Error, CAT_ERROR, &format!("fmi2Instantiate: {e}"));
            ptr::null_mut()
        }
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = visible; // no user interface
    catch_unwind(AssertUnwindSafe(|| unsafe {
        instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, loggingOn)
    }))
    .unwrap_or(ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
        if let Some(inst) = instance_mut(c) {
            inst.magic = 0;
            unregister_instance(c);
            // SAFETY: allocated by Box::into_raw in fmi2Instantiate; freed once (it has left the
            // registry and its magic is cleared, so no later call reaches it).
            drop(Box::from_raw(c as *mut Instance));
        }
    }));
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            inst.setup_experiment(
                (toleranceDefined != 0).then_some(tolerance),
                startTime,
                (stopTimeDefined != 0).then_some(stopTime),
            )
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { guard(c, "fmi2EnterInitializationMode", mask::ENTER_INIT, |i| i.enter_initialization_mode()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { guard(c, "fmi2ExitInitializationMode", mask::EXIT_INIT, |i| i.exit_initialization_mode()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe { guard(c, "fmi2Terminate", mask::TERMINATE, |i| i.terminate()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { guard(c, "fmi2Reset", mask::RESET, |i| i.reset()) }
}

// ------------------------------ getters and setters ------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetReal", mask::GET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let out = slice_out(value, nvr, "value")?;
            i.get_real(vr, out)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetInteger", mask::GET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let out = slice_out(value, nvr, "value")?;
            i.get_integer(vr, out)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetBoolean", mask::GET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let out = slice_out(value, nvr, "value")?;
            i.get_boolean(vr, out)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetString", mask::GET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let out = slice_out(value, nvr, "value")?;
            i.get_string(vr, out)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SetReal", mask::SET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let v = slice_in(value, nvr, "value")?;
            i.set_real(vr, v)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SetInteger", mask::SET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let v = slice_in(value, nvr, "value")?;
            i.set_integer(vr, v)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SetBoolean", mask::SET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let v = slice_in(value, nvr, "value")?;
            i.set_boolean(vr, v)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SetString", mask::SET, |i| {
            let vr = slice_in(vr, nvr, "vr")?;
            let v = slice_in(value, nvr, "value")?;
            let mut s = Vec::with_capacity(v.len());
            for &p in v {
                s.push(c_string(p, "value[i]")?);
            }
            i.set_string(vr, &s)
        })
    }
}

// ---------------------------------- FMU state ----------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetFMUstate", mask::FMU_STATE, |i| {
            if FMUstate.is_null() {
                return Err("FMUstate is NULL".into());
            }
            if (*FMUstate).is_null() {
                let mut st = Box::new(FmuState::empty());
                let s = i.get_state(&mut st)?;
                *FMUstate = Box::into_raw(st) as fmi2FMUstate;
                Ok(s)
            } else {
                i.get_state(state_mut(*FMUstate)?)
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    unsafe { guard(c, "fmi2SetFMUstate", mask::FMU_STATE, |i| i.set_state(state_mut(FMUstate)?)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard(c, "fmi2FreeFMUstate", mask::FMU_STATE | FATAL, |_| {
            if FMUstate.is_null() {
                return Err("FMUstate is NULL".into());
            }
            if (*FMUstate).is_null() {
                return Ok(fmi2OK);
            }
            let st = state_mut(*FMUstate)?;
            st.magic = 0;
            // SAFETY: allocated by Box::into_raw in fmi2GetFMUstate/fmi2DeSerializeFMUstate.
            drop(Box::from_raw(*FMUstate as *mut FmuState));
            *FMUstate = ptr::null_mut();
            Ok(fmi2OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, |i| {
            if size.is_null() {
                return Err("size is NULL".into());
            }
            let st = state_mut(FMUstate)?;
            i.serialize_state(st)?;
            *size = st.cache.len();
            Ok(fmi2OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2SerializeFMUstate", mask::FMU_STATE, |i| {
            let st = state_mut(FMUstate)?;
            i.serialize_state(st)?;
            let n = st.cache.len();
            if size < n {
                return Err(format!("buffer of {size} bytes, the state needs {n} (fmi2SerializedFMUstateSize)"));
            }
            let out = slice_out(serializedState as *mut u8, n, "serializedState")?;
            out.copy_from_slice(&st.cache);
            Ok(fmi2OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, |i| {
            if FMUstate.is_null() {
                return Err("FMUstate is NULL".into());
            }
            let bytes = slice_in(serializedState as *const u8, size, "serializedState")?;
            if (*FMUstate).is_null() {
                let mut st = Box::new(FmuState::empty());
                let s = i.deserialize_state(bytes, &mut st)?;
                *FMUstate = Box::into_raw(st) as fmi2FMUstate;
                Ok(s)
            } else {
                i.deserialize_state(bytes, state_mut(*FMUstate)?)
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown);
    unsafe {
        guard(c, "fmi2GetDirectionalDerivative", mask::DIRECTIONAL, |_| {
            Err("not supported: providesDirectionalDerivative = false".into())
        })
    }
}

// ---------------------------- co-simulation functions ----------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    unsafe {
        guard(c, "fmi2SetRealInputDerivatives", mask::SET_INPUT_DERIVATIVES, |_| {
            Err("not supported: canInterpolateInputs = false (inputs are held over a communication step; the deck moves on with its twist inputs)".into())
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    unsafe {
        guard(c, "fmi2GetRealOutputDerivatives", mask::GET_OUTPUT_DERIVATIVES, |_| {
            Err("not supported: maxOutputDerivativeOrder = 0".into())
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint; // states are kept by the importer, nothing to drop
    unsafe {
        guard(c, "fmi2DoStep", mask::DO_STEP, |i| i.do_step(currentCommunicationPoint, communicationStepSize))
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard(c, "fmi2CancelStep", mask::ALIVE, |_| {
            Err("not supported: canRunAsynchronuously = false, fmi2DoStep completes before it returns, so no step is ever in progress".into())
        })
    }
}

fn status_unavailable(i: &Instance, fname: &str, kind: fmi2StatusKind) -> Result<fmi2Status, String> {
    i.log.log(fmi2Discard, instance::CAT_DISCARD, &format!("{fname}: status kind {kind} is not available"));
    Ok(fmi2Discard)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            // fmi2DoStep never returns fmi2Pending, so fmi2DoStepStatus has nothing to report
            status_unavailable(i, "fmi2GetStatus", s)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetRealStatus", mask::STATUS, |i| {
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

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetIntegerStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            status_unavailable(i, "fmi2GetIntegerStatus", s)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetBooleanStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            if s == fmi2Terminated {
                *value = fmi2False; // the FMU never asks to end the simulation
                Ok(fmi2OK)
            } else {
                status_unavailable(i, "fmi2GetBooleanStatus", s)
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    unsafe {
        guard(c, "fmi2GetStringStatus", mask::STATUS, |i| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            status_unavailable(i, "fmi2GetStringStatus", s)
        })
    }
}
