//! Loads the built cdylib through its C ABI (libloading) and drives it as an FMI importer would:
//! instantiate, set up, initialise, step, get, save/serialize/restore state, reset, free; plus
//! the error paths (wrong GUID, NULL arguments, illegal calls, NaN inputs, garbage states).
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use touchdown::vars::{vr, GUID};

type Comp = *mut c_void;
type Status = c_int;
const OK: Status = 0;
const ERROR: Status = 3;

#[repr(C)]
struct Callbacks {
    logger: *const c_void,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

/// Logger receiving (env, instance, status, category, format, one argument): the FMU always
/// passes "%s" and the text, so the non-variadic definition reads it correctly on x86_64/aarch64.
unsafe extern "C" fn logger(env: *mut c_void, _name: *const c_char, status: Status, _cat: *const c_char, fmt: *const c_char, arg: *const c_char) {
    let log = unsafe { &*(env as *const Mutex<Vec<(Status, String)>>) };
    let fmt = unsafe { CStr::from_ptr(fmt) }.to_string_lossy().into_owned();
    assert_eq!(fmt, "%s", "the message must be passed as data");
    let msg = unsafe { CStr::from_ptr(arg) }.to_string_lossy().into_owned();
    log.lock().unwrap().push((status, msg));
}

fn cdylib() -> PathBuf {
    if let Ok(p) = std::env::var("TOUCHDOWN_CDYLIB") {
        return PathBuf::from(p);
    }
    // target/<profile>/deps/fmi_abi-<hash>: cargo test builds the cdylib into the same deps/
    // (the uplifted target/<profile>/libtouchdown.so may be from an older `cargo build`)
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for d in [deps, deps.parent().unwrap()] {
        let p = d.join("libtouchdown.so");
        if p.exists() {
            return p;
        }
    }
    panic!("libtouchdown.so not found next to {} (cargo builds the cdylib with the tests)", exe.display());
}

struct Fmu {
    lib: libloading::Library,
}

macro_rules! sym {
    ($fmu:expr, $name:literal, $ty:ty) => {{
        let s: libloading::Symbol<$ty> = unsafe { $fmu.lib.get(concat!($name, "\0").as_bytes()) }.expect($name);
        *s
    }};
}

type InstantiateFn = unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> Comp;
type CompFn = unsafe extern "C" fn(Comp) -> Status;
type SetupFn = unsafe extern "C" fn(Comp, c_int, f64, f64, c_int, f64) -> Status;
type GetRealFn = unsafe extern "C" fn(Comp, *const c_uint, usize, *mut f64) -> Status;
type SetRealFn = unsafe extern "C" fn(Comp, *const c_uint, usize, *const f64) -> Status;
type SetIntFn = unsafe extern "C" fn(Comp, *const c_uint, usize, *const c_int) -> Status;
type GetIntFn = unsafe extern "C" fn(Comp, *const c_uint, usize, *mut c_int) -> Status;
type DoStepFn = unsafe extern "C" fn(Comp, f64, f64, c_int) -> Status;
type GetStateFn = unsafe extern "C" fn(Comp, *mut *mut c_void) -> Status;
type SetStateFn = unsafe extern "C" fn(Comp, *mut c_void) -> Status;
type SizeFn = unsafe extern "C" fn(Comp, *mut c_void, *mut usize) -> Status;
type FreeStateFn = unsafe extern "C" fn(Comp, *mut *mut c_void) -> Status;
type SerFn = unsafe extern "C" fn(Comp, *mut c_void, *mut c_char, usize) -> Status;
type DeserFn = unsafe extern "C" fn(Comp, *const c_char, usize, *mut *mut c_void) -> Status;
type RealStatusFn = unsafe extern "C" fn(Comp, c_int, *mut f64) -> Status;

fn resources_uri() -> String {
    format!("file://{}/resources/", env!("CARGO_MANIFEST_DIR"))
}

struct Inst<'a> {
    fmu: &'a Fmu,
    c: Comp,
    _cb: Box<Callbacks>,
    log: Box<Mutex<Vec<(Status, String)>>>,
}

impl<'a> Inst<'a> {
    fn new(fmu: &'a Fmu, guid: &str) -> Option<Inst<'a>> {
        let log = Box::new(Mutex::new(Vec::new()));
        let cb = Box::new(Callbacks {
            logger: logger as *const c_void,
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env: &*log as *const _ as *mut c_void,
        });
        let inst = sym!(fmu, "fmi2Instantiate", InstantiateFn);
        let name = CString::new("abi").unwrap();
        let guid = CString::new(guid).unwrap();
        let res = CString::new(resources_uri()).unwrap();
        let c = unsafe { inst(name.as_ptr(), 1, guid.as_ptr(), res.as_ptr(), &*cb, 0, 0) };
        if c.is_null() {
            let msgs = log.lock().unwrap().clone();
            assert!(!msgs.is_empty(), "a failed fmi2Instantiate must say why");
            return None;
        }
        Some(Inst { fmu, c, _cb: cb, log })
    }
    fn call(&self, f: &str) -> Status {
        let fname = CString::new(f).unwrap();
        let s: libloading::Symbol<CompFn> = unsafe { self.fmu.lib.get(fname.as_bytes_with_nul()) }.unwrap();
        unsafe { s(self.c) }
    }
    /// Set up and initialise the rigid model (fast: these tests are about the ABI)
    /// (`modes > 0` is refused at fmi2ExitInitializationMode), the default is `modes = 3`.
    fn init(&self) {
        let seti = sym!(self.fmu, "fmi2SetInteger", SetIntFn);
        assert_eq!(unsafe { seti(self.c, [vr::MODES].as_ptr(), 1, [0].as_ptr()) }, OK);
        let setup = sym!(self.fmu, "fmi2SetupExperiment", SetupFn);
        assert_eq!(unsafe { setup(self.c, 0, 0.0, 0.0, 1, 10.0) }, OK);
        assert_eq!(self.call("fmi2EnterInitializationMode"), OK);
        assert_eq!(self.call("fmi2ExitInitializationMode"), OK);
    }
    fn get_real(&self, vrs: &[u32]) -> Vec<f64> {
        let f = sym!(self.fmu, "fmi2GetReal", GetRealFn);
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) }, OK);
        v
    }
    fn step(&self, t: f64, h: f64) -> Status {
        let f = sym!(self.fmu, "fmi2DoStep", DoStepFn);
        unsafe { f(self.c, t, h, 1) }
    }
    fn messages(&self) -> Vec<(Status, String)> {
        self.log.lock().unwrap().clone()
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        let free = sym!(self.fmu, "fmi2FreeInstance", unsafe extern "C" fn(Comp));
        unsafe { free(self.c) };
    }
}

fn load() -> Fmu {
    Fmu { lib: unsafe { libloading::Library::new(cdylib()) }.expect("dlopen libtouchdown.so") }
}

#[test]
fn all_34_functions_are_exported() {
    let fmu = load();
    for f in touchdown::vars::FMI2_FUNCTIONS {
        let name = CString::new(f).unwrap();
        let s: Result<libloading::Symbol<*const c_void>, _> = unsafe { fmu.lib.get(name.as_bytes_with_nul()) };
        assert!(s.is_ok(), "{f} not exported");
    }
    let ver = sym!(fmu, "fmi2GetVersion", unsafe extern "C" fn() -> *const c_char);
    assert_eq!(unsafe { CStr::from_ptr(ver()) }.to_str().unwrap(), "2.0");
    let plat = sym!(fmu, "fmi2GetTypesPlatform", unsafe extern "C" fn() -> *const c_char);
    assert_eq!(unsafe { CStr::from_ptr(plat()) }.to_str().unwrap(), "default");
}

#[test]
fn instantiate_step_get_and_free() {
    let fmu = load();
    let a = Inst::new(&fmu, GUID).expect("instantiate");
    a.init();
    let z0 = a.get_real(&[vr::BODY_Z])[0];
    let (mut t, h) = (0.0, 1e-3);
    for _ in 0..20 {
        assert_eq!(a.step(t, h), OK);
        t += h;
    }
    let v = a.get_real(&[vr::BODY_Z, vr::BODY_VZ]);
    assert!(v[0] < z0, "descending: z {} -> {}", z0, v[0]);
    assert!(v[1] < 0.0);
    let lst = sym!(fmu, "fmi2GetRealStatus", RealStatusFn);
    let mut tl = -1.0;
    assert_eq!(unsafe { lst(a.c, 2, &mut tl) }, OK);
    assert!((tl - 0.02).abs() < 1e-12, "last successful time {tl}");
    // parameters read back with the effective value
    assert_eq!(a.get_real(&[vr::INIT_VZ]), vec![-1.8]);
    assert_eq!(a.call("fmi2Terminate"), OK);
}

#[test]
fn wrong_guid_and_null_arguments_are_refused() {
    let fmu = load();
    assert!(Inst::new(&fmu, "{00000000-0000-0000-0000-000000000000}").is_none());
    let get = sym!(fmu, "fmi2GetReal", GetRealFn);
    let mut x = 0.0;
    let r = vr::BODY_Z;
    assert_eq!(unsafe { get(std::ptr::null_mut(), &r, 1, &mut x) }, ERROR);
    let a = Inst::new(&fmu, GUID).unwrap();
    a.init();
    assert_eq!(unsafe { get(a.c, std::ptr::null(), 1, &mut x) }, ERROR);
    let b = Inst::new(&fmu, GUID).unwrap();
    b.init();
    assert_eq!(unsafe { get(b.c, std::ptr::null(), 0, std::ptr::null_mut()) }, OK, "NULL arrays with n = 0 are legal");
    let inst = sym!(fmu, "fmi2Instantiate", InstantiateFn);
    let g = CString::new(GUID).unwrap();
    assert!(unsafe { inst(std::ptr::null(), 1, g.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0) }.is_null());
}

#[test]
fn illegal_calls_nan_inputs_and_parameters_after_init() {
    let fmu = load();
    let a = Inst::new(&fmu, GUID).unwrap();
    assert_eq!(a.step(0.0, 1e-3), ERROR, "fmi2DoStep before initialisation");
    assert!(a.messages().iter().any(|(s, m)| *s == ERROR && m.contains("fmi2DoStep") && m.contains("instantiated")));
    assert_eq!(a.call("fmi2Reset"), OK);
    a.init();
    let set = sym!(fmu, "fmi2SetReal", SetRealFn);
    let vrs = [vr::DECK_Z, vr::THRUST_COMMAND];
    let before = a.get_real(&vrs);
    let vals = [0.5, f64::NAN];
    assert_eq!(unsafe { set(a.c, vrs.as_ptr(), 2, vals.as_ptr()) }, ERROR);
    assert!(a.messages().iter().any(|(_, m)| m.contains("thrust.command")), "{:?}", a.messages());
    assert_eq!(a.get_real(&vrs), before, "a rejected call changes nothing");
    assert_eq!(a.step(0.0, 1e-3), ERROR, "the instance is in the error state now");
    assert_eq!(a.call("fmi2Reset"), OK);
    a.init();
    let p = [vr::INIT_VZ];
    assert_eq!(unsafe { set(a.c, p.as_ptr(), 1, [-3.0].as_ptr()) }, ERROR, "fixed parameter after init");
    assert!(a.messages().iter().any(|(_, m)| m.contains("init.vz") && m.contains("fixed")));
    // the mismatching communication point and non-positive step size
    assert_eq!(a.call("fmi2Reset"), OK);
    a.init();
    assert_eq!(a.step(0.5, 1e-3), ERROR);
    assert_eq!(a.call("fmi2Reset"), OK);
    a.init();
    assert_eq!(a.step(0.0, 0.0), ERROR);
    assert_eq!(a.call("fmi2Reset"), OK);
    a.init();
    assert_eq!(a.step(9.9995, 1.0), ERROR, "beyond stop time (and wrong point)");
}

#[test]
fn state_round_trips_are_bit_identical_and_serialization_is_checked() {
    let fmu = load();
    let a = Inst::new(&fmu, GUID).unwrap();
    let seti = sym!(fmu, "fmi2SetInteger", SetIntFn);
    let geti = sym!(fmu, "fmi2GetInteger", GetIntFn);
    assert_eq!(unsafe { seti(a.c, [vr::CASE].as_ptr(), 1, [3].as_ptr()) }, OK);
    a.init();
    let mut modes = -1;
    assert_eq!(unsafe { geti(a.c, [vr::MODES].as_ptr(), 1, &mut modes) }, OK);
    assert_eq!(modes, 0, "the explicit modes = 0 wins over case 3's default");
    let outs: Vec<u32> = touchdown::vars::VARIABLES
        .iter()
        .filter(|v| v.causality == touchdown::vars::Causality::Output && v.ty == touchdown::vars::VarType::Real)
        .map(|v| v.vr)
        .collect();
    let h = 1e-3;
    for k in 0..5 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    let gets = sym!(fmu, "fmi2GetFMUstate", GetStateFn);
    let sets = sym!(fmu, "fmi2SetFMUstate", SetStateFn);
    let size = sym!(fmu, "fmi2SerializedFMUstateSize", SizeFn);
    let ser = sym!(fmu, "fmi2SerializeFMUstate", SerFn);
    let de = sym!(fmu, "fmi2DeSerializeFMUstate", DeserFn);
    let freest = sym!(fmu, "fmi2FreeFMUstate", GetStateFn);
    let mut st: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { gets(a.c, &mut st) }, OK);
    let mut n = 0usize;
    assert_eq!(unsafe { size(a.c, st, &mut n) }, OK);
    let mut buf = vec![0 as c_char; n];
    assert_eq!(unsafe { ser(a.c, st, buf.as_mut_ptr(), n) }, OK);
    let run = |from: usize| -> Vec<u64> {
        for k in from..from + 10 {
            assert_eq!(a.step(k as f64 * h, h), OK);
        }
        a.get_real(&outs).iter().map(|x| x.to_bits()).collect()
    };
    let first = run(5);
    assert_eq!(unsafe { sets(a.c, st) }, OK);
    assert_eq!(run(5), first, "get/set state round trip");
    // reuse the same state object
    assert_eq!(unsafe { gets(a.c, &mut st) }, OK);
    let mut st2: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { de(a.c, buf.as_ptr(), n, &mut st2) }, OK);
    assert_eq!(unsafe { sets(a.c, st2) }, OK);
    assert_eq!(run(5), first, "serialize/deserialize round trip");
    // a different instance restores it too
    let b = Inst::new(&fmu, GUID).unwrap();
    let mut st3: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { de(b.c, buf.as_ptr(), n, &mut st3) }, OK);
    assert_eq!(unsafe { sets(b.c, st3) }, OK);
    for k in 5..15 {
        assert_eq!(b.step(k as f64 * h, h), OK);
    }
    assert_eq!(b.get_real(&outs).iter().map(|x| x.to_bits()).collect::<Vec<_>>(), first, "restored in another instance");
    // garbage: truncated, flipped, empty
    let c = Inst::new(&fmu, GUID).unwrap();
    let mut bad: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { de(c.c, buf.as_ptr(), n / 2, &mut bad) }, ERROR);
    assert!(bad.is_null());
    assert_eq!(c.call("fmi2Reset"), OK);
    let mut flipped = buf.clone();
    flipped[n / 2] ^= 0x10;
    assert_eq!(unsafe { de(c.c, flipped.as_ptr(), n, &mut bad) }, ERROR);
    assert_eq!(c.call("fmi2Reset"), OK);
    assert_eq!(unsafe { de(c.c, std::ptr::null(), 0, &mut bad) }, ERROR);
    assert!(c.messages().iter().any(|(_, m)| m.contains("empty")));
    for s in [&mut st, &mut st2] {
        assert_eq!(unsafe { freest(a.c, s) }, OK);
        assert!(s.is_null());
    }
    assert_eq!(unsafe { freest(b.c, &mut st3) }, OK);
}

/// Non-NULL pointers that are not instances: a zeroed 256-byte buffer at the end of the one
/// accessible page of a 64-page mapping, and a pointer into the inaccessible rest. Any read past
/// the buffer faults (before the registry of live instances, the magic check dereferenced the
/// pointer and read 12 kB past it: SIGSEGV, reproduced with this layout). Every function must
/// refuse them with fmi2Error without dereferencing them.
#[test]
fn a_foreign_pointer_is_refused_without_dereference() {
    let fmu = load();
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) } as usize;
    let len = 64 * page;
    let base = unsafe { libc::mmap(std::ptr::null_mut(), len, libc::PROT_NONE, libc::MAP_PRIVATE | libc::MAP_ANONYMOUS, -1, 0) };
    assert_ne!(base, libc::MAP_FAILED);
    assert_eq!(unsafe { libc::mprotect(base, page, libc::PROT_READ | libc::PROT_WRITE) }, 0);
    let buf = unsafe { (base as *mut u8).add(page - 256) } as Comp; // zero: a fresh anonymous mapping
    let guard = unsafe { (base as *mut u8).add(page) } as Comp;
    let get = sym!(fmu, "fmi2GetReal", GetRealFn);
    let step = sym!(fmu, "fmi2DoStep", DoStepFn);
    let free = sym!(fmu, "fmi2FreeInstance", unsafe extern "C" fn(Comp));
    let mut x = 0.0;
    let r = vr::BODY_Z;
    for c in [buf, guard] {
        for f in ["fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset"] {
            let s: libloading::Symbol<CompFn> = unsafe { fmu.lib.get(CString::new(f).unwrap().as_bytes_with_nul()) }.unwrap();
            assert_eq!(unsafe { s(c) }, ERROR, "{f}");
        }
        assert_eq!(unsafe { get(c, &r, 1, &mut x) }, ERROR);
        assert_eq!(unsafe { step(c, 0.0, 1e-3, 1) }, ERROR);
        unsafe { free(c) }; // ignored
    }
    // The same for a foreign pointer passed as an FMU state to a live instance.
    let a = Inst::new(&fmu, GUID).unwrap();
    a.init();
    let set_state = sym!(fmu, "fmi2SetFMUstate", SetStateFn);
    let size = sym!(fmu, "fmi2SerializedFMUstateSize", SizeFn);
    let mut n = 0usize;
    for s in [buf, guard] {
        assert_eq!(unsafe { set_state(a.c, s) }, ERROR);
        assert_eq!(a.call("fmi2Reset"), OK);
        a.init();
        assert_eq!(unsafe { size(a.c, s, &mut n) }, ERROR);
        assert_eq!(a.call("fmi2Reset"), OK);
        a.init();
    }
    // A state another instance made is not this instance's (the registry decides, on every
    // platform: the win64 harness caught a pointer probe that is unix-only), nor is a freed one.
    let b = Inst::new(&fmu, GUID).unwrap();
    b.init();
    let get_state = sym!(fmu, "fmi2GetFMUstate", GetStateFn);
    let free_state = sym!(fmu, "fmi2FreeFMUstate", FreeStateFn);
    let mut sb: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { get_state(b.c, &mut sb) }, OK);
    assert_eq!(unsafe { size(b.c, sb, &mut n) }, OK);
    assert!(n > 0);
    assert_eq!(unsafe { size(a.c, sb, &mut n) }, ERROR, "a state of another instance");
    assert_eq!(a.call("fmi2Reset"), OK);
    a.init();
    let freed = sb;
    assert_eq!(unsafe { free_state(b.c, &mut sb) }, OK);
    assert!(sb.is_null());
    assert_eq!(unsafe { set_state(b.c, freed) }, ERROR, "a freed state");
    // An instance freed with its states still live frees them (no use after, no crash).
    let mut sa: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { get_state(a.c, &mut sa) }, OK);
    drop(a);
    drop(b);
    unsafe { libc::munmap(base, len) };
}
