//! The FMI 2.0 Co-Simulation boundary of the touchdown FMUs: everything an FMU needs that does not
//! depend on its model. An FMU crate implements [`FmuModel`] for its model (safe Rust) and exports
//! the 34 functions with one macro invocation, [`export_fmi2!`]. This crate (and that one
//! invocation's expansion) is the only `unsafe` code of an FMU.
//!
//! What is here:
//! - [`types`]: the C types of `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`;
//! - [`uri`]: `fmuResourceLocation` to a local directory;
//! - [`Logger`]: the importer's logger, always called with the format `"%s"` and the text as its
//!   argument, with the log-category masks of `fmi2SetDebugLogging`;
//! - [`Phase`] and [`mask`]: the co-simulation state machine (FMI 2.0, section 4.2.4), checked
//!   before every call;
//! - [`bodies`]: the generic bodies of the 34 functions: the registry of live instances (a
//!   component is looked up before it is dereferenced; on unix an unknown pointer is probed
//!   without a dereference, for a host that reloaded the library), the states of each instance
//!   (a state is recognised by its instance's list of the states it made, never by a probe;
//!   `fmi2FreeInstance` frees those left), the checks of NULL pointers and arrays, the panic guard (`catch_unwind`: a
//!   panic gives `fmi2Fatal`, never an abort of the host), error reporting (`fmi2Error` logged in
//!   `logStatusError`, the instance goes to the `error` state);
//! - [`Instance`]: one instance, safe: the state machine's transitions around the model's
//!   callbacks, the generic getter and setter ([`FmiValue`]: one small trait per value type);
//! - [`FmuState`] and [`envelope`]: saved FMU states and their serialized envelope (magic, format
//!   version, GUID, phase, the model's payload with its own version, checksum; pointer-free;
//!   a state object's allocations are reused when it is saved into again).
//!
//! # Writing an FMU with it
//!
//! ```ignore
//! // src/fmi/mod.rs of the FMU crate (crate-type = ["cdylib", "rlib"])
//! pub struct DeckFmu { /* the model's data */ }
//!
//! impl touchdown_fmi2::FmuModel for DeckFmu {
//!     const NAME: &'static str = "shipdeck";
//!     const GUID: &'static str = vars::GUID;              // generated from its variables.toml
//!     const LOG_CATEGORIES: &'static [&'static str] = &vars::LOG_CATEGORIES;
//!     const STATE_MAGIC: [u8; 8] = *b"SHIPDECK";
//!     const STATE_VERSION: u32 = 1;
//!     type State = DeckState;                              // Default: an empty saved state
//!     fn instantiate(resources: Option<PathBuf>, log: &Logger) -> Result<Self, String> { .. }
//!     fn setup_experiment(&mut self, cx: &Context, exp: Experiment) -> Result<(), String> { .. }
//!     fn exit_initialization_mode(&mut self, cx: &Context) -> Result<(), String> { .. }
//!     fn reset(&mut self, cx: &Context) -> Result<(), String> { .. }
//!     fn get_real(&mut self, cx: &Context, vr: &[u32], out: &mut [f64]) -> Result<(), String> { .. }
//!     fn set_real(&mut self, cx: &Context, vr: &[u32], v: &[f64]) -> Result<(), String> { .. }
//!     fn do_step(&mut self, cx: &Context, t: f64, h: f64, no_set_prior: bool)
//!         -> Result<StepOutcome, String> { .. }
//!     fn last_successful_time(&self) -> f64 { .. }
//!     fn save_state(&mut self, cx: &Context, dst: &mut DeckState) -> Result<(), String> { .. }
//!     fn restore_state(&mut self, cx: &Context, src: &DeckState) -> Result<(), String> { .. }
//!     fn serialize_state(&mut self, cx: &Context, st: &DeckState, out: &mut Vec<u8>)
//!         -> Result<(), String> { .. }
//!     fn deserialize_state(&mut self, cx: &Context, payload: &[u8], phase: Phase,
//!         dst: &mut DeckState) -> Result<(), String> { .. }
//!     // optional, with defaults: enter_initialization_mode, terminate, the Integer, Boolean and
//!     // String getters and setters (default: "no ... variable has value reference ..."),
//!     // terminated, and the three derivative functions with their capability flags
//!     // (CAN_INTERPOLATE_INPUTS, MAX_OUTPUT_DERIVATIVE_ORDER, PROVIDES_DIRECTIONAL_DERIVATIVE:
//!     // default false/0, so the functions answer "not provided"; set them from vars::*).
//! }
//!
//! touchdown_fmi2::export_fmi2!(DeckFmu);
//! ```
//!
//! The build script of the FMU crate writes the linker version script of
//! `touchdown_vartable::gen::exports_map` (`-Wl,--version-script`), so that the cdylib exports
//! exactly the 34 functions. Messages returned as `Err(text)` by the model are logged as
//! `"<fmi2Function>: <text>"` with `fmi2Error`; the model logs its own events through
//! [`Context::log`] (categories by bit: the six standard ones, [`CAT_EVENTS`] ..
//! [`CAT_ALL`], then the model's own in the order of its `LOG_CATEGORIES`).
//!
//! A model's `LOG_CATEGORIES` must begin with [`STANDARD_LOG_CATEGORIES`] (checked at compile time
//! by the macro). In-memory magic numbers of instances and states are derived from the GUID, so
//! two FMUs built on this crate never take each other's pointers.
#![allow(clippy::missing_safety_doc)]

pub mod bodies;
pub mod envelope;
mod export;
mod instance;
mod logger;
mod phase;
mod registry;
pub mod types;
pub mod uri;
mod value;

use std::path::PathBuf;

pub use envelope::FmuState;
pub use instance::Instance;
pub use logger::{Logger, CAT_ALL, CAT_DISCARD, CAT_ERROR, CAT_EVENTS, CAT_FATAL, CAT_WARNING, STANDARD_LOG_CATEGORIES};
pub use phase::{mask, Phase};
pub use types::*;
pub use value::{FmiValue, InArray, OutArray};

/// `fmi2SetupExperiment`'s values, checked (finite start; a stop time finite and not before the
/// start; a tolerance finite and positive) before the model sees them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Experiment {
    /// Start time, s.
    pub start: f64,
    /// Stop time, if defined.
    pub stop: Option<f64>,
    /// Tolerance, if defined.
    pub tolerance: Option<f64>,
}

/// What a model's callback may use besides its own data: the instance's state-machine phase and
/// the importer's logger.
pub struct Context<'a> {
    /// The phase of the instance when the function was called.
    pub phase: Phase,
    /// The importer's logger (with the instance's debug-logging settings).
    pub log: &'a Logger,
}

/// The result of a model's communication step that did not fail outright.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step reached `t + h`: `fmi2OK`, state `stepComplete`.
    Completed,
    /// The step could not be completed; the model stays at its last good state, which
    /// [`FmuModel::last_successful_time`] reports. `message` is logged with `fmi2Discard` in
    /// `logStatusDiscard`; `fmi2DoStep` returns `fmi2Discard`, state `stepFailed`.
    Discard {
        /// Why, and where the model stays.
        message: String,
    },
}

/// The error of a getter or setter given a value reference that is no variable of this type.
pub fn no_variable(type_name: &str, vr: u32) -> String {
    format!("no {type_name} variable has value reference {vr}")
}

fn no_variable_in(type_name: &str, vr: &[u32]) -> Result<(), String> {
    match vr.first() {
        Some(&r) => Err(no_variable(type_name, r)),
        None => Ok(()),
    }
}

/// A model served through FMI 2.0 Co-Simulation by this crate (see the crate documentation).
///
/// Every callback is safe Rust; the generic layer has checked the pointers, the arrays and the
/// state machine before, and catches a panic. A callback returning `Err(text)` makes the
/// function return `fmi2Error` with `"<fmi2Function>: <text>"` logged, and puts the instance in
/// the `error` state; it must leave the model's data as they were before the call.
pub trait FmuModel: Sized + 'static {
    /// The model's name in messages (e.g. `touchdown`).
    const NAME: &'static str;
    /// The GUID of the model description; `fmi2Instantiate` refuses any other.
    const GUID: &'static str;
    /// The log categories of modelDescription.xml, in order (the bit of each in the masks); they
    /// begin with [`STANDARD_LOG_CATEGORIES`].
    const LOG_CATEGORIES: &'static [&'static str];
    /// The first 8 bytes of a serialized FMU state.
    const STATE_MAGIC: [u8; 8];
    /// The version of the model's payload in a serialized FMU state (a state with another one is
    /// refused).
    const STATE_VERSION: u32;

    /// `canInterpolateInputs` of the model description (set it from the generated table:
    /// `vars::CAN_INTERPOLATE_INPUTS`). While false, `fmi2SetRealInputDerivatives` is refused
    /// ("not provided") without calling [`set_real_input_derivatives`](FmuModel::set_real_input_derivatives).
    const CAN_INTERPOLATE_INPUTS: bool = false;
    /// `maxOutputDerivativeOrder` (`vars::MAX_OUTPUT_DERIVATIVE_ORDER`). A call of
    /// `fmi2GetRealOutputDerivatives` with an order outside `1..=` this is refused ("not
    /// provided" when 0) without calling [`get_real_output_derivatives`](FmuModel::get_real_output_derivatives).
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 0;
    /// `providesDirectionalDerivative` (`vars::PROVIDES_DIRECTIONAL_DERIVATIVE`). While false,
    /// `fmi2GetDirectionalDerivative` is refused ("not provided") without calling
    /// [`get_directional_derivative`](FmuModel::get_directional_derivative).
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = false;

    /// The model's part of a saved FMU state. `Default` is an empty one, which
    /// [`save_state`](FmuModel::save_state) or [`deserialize_state`](FmuModel::deserialize_state)
    /// fill; filled again, it should reuse its allocations.
    type State: Default;

    /// A new model (`fmi2Instantiate`), with the FMU's resources directory if the importer gave
    /// one. Warnings (e.g. a missing resource) go to `log`.
    fn instantiate(resources: Option<PathBuf>, log: &Logger) -> Result<Self, String>;

    /// `fmi2SetupExperiment` (in `instantiated`), with checked values.
    fn setup_experiment(&mut self, cx: &Context, exp: Experiment) -> Result<(), String>;

    /// `fmi2EnterInitializationMode`; then the phase is `initializationMode`.
    fn enter_initialization_mode(&mut self, cx: &Context) -> Result<(), String> {
        let _ = cx;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`; then the phase is `stepComplete`.
    fn exit_initialization_mode(&mut self, cx: &Context) -> Result<(), String>;

    /// `fmi2Terminate`; then the phase is `terminated`.
    fn terminate(&mut self, cx: &Context) -> Result<(), String> {
        let _ = cx;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after `instantiate`; then the phase is `instantiated`.
    fn reset(&mut self, cx: &Context) -> Result<(), String>;

    /// `fmi2GetReal`: the values of the variables `vr` into `out` (same length).
    fn get_real(&mut self, cx: &Context, vr: &[u32], out: &mut [f64]) -> Result<(), String>;
    /// `fmi2GetInteger` (default: the model has no Integer variable).
    fn get_integer(&mut self, cx: &Context, vr: &[u32], out: &mut [i32]) -> Result<(), String> {
        let _ = (cx, out);
        no_variable_in("Integer", vr)
    }
    /// `fmi2GetBoolean` (default: the model has no Boolean variable).
    fn get_boolean(&mut self, cx: &Context, vr: &[u32], out: &mut [bool]) -> Result<(), String> {
        let _ = (cx, out);
        no_variable_in("Boolean", vr)
    }
    /// `fmi2GetString` (default: the model has no String variable). The generic layer keeps the
    /// C strings until the next `fmi2GetString` of the instance.
    fn get_string(&mut self, cx: &Context, vr: &[u32], out: &mut [String]) -> Result<(), String> {
        let _ = (cx, out);
        no_variable_in("String", vr)
    }
    /// `fmi2SetReal`: all values or none (on `Err` nothing may have changed).
    fn set_real(&mut self, cx: &Context, vr: &[u32], v: &[f64]) -> Result<(), String>;
    /// `fmi2SetInteger` (default: the model has no Integer variable).
    fn set_integer(&mut self, cx: &Context, vr: &[u32], v: &[i32]) -> Result<(), String> {
        let _ = (cx, v);
        no_variable_in("Integer", vr)
    }
    /// `fmi2SetBoolean` (default: the model has no Boolean variable).
    fn set_boolean(&mut self, cx: &Context, vr: &[u32], v: &[bool]) -> Result<(), String> {
        let _ = (cx, v);
        no_variable_in("Boolean", vr)
    }
    /// `fmi2SetString` (default: the model has no String variable).
    fn set_string(&mut self, cx: &Context, vr: &[u32], v: &[String]) -> Result<(), String> {
        let _ = (cx, v);
        no_variable_in("String", vr)
    }

    /// `fmi2DoStep` from the communication point `t` (finite) by `h` (finite, > 0).
    fn do_step(&mut self, cx: &Context, t: f64, h: f64, no_set_prior: bool) -> Result<StepOutcome, String>;

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    fn last_successful_time(&self) -> f64;

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: whether the model asks to end the simulation
    /// (default: never).
    fn terminated(&self) -> bool {
        false
    }

    /// `fmi2GetFMUstate`: save the model's complete state into `dst`.
    fn save_state(&mut self, cx: &Context, dst: &mut Self::State) -> Result<(), String>;
    /// `fmi2SetFMUstate`: restore a saved state (all or nothing); the generic layer then sets the
    /// phase saved with it.
    fn restore_state(&mut self, cx: &Context, src: &Self::State) -> Result<(), String>;
    /// Append the pointer-free image of `st` to `out` (the payload of the serialized envelope).
    fn serialize_state(&mut self, cx: &Context, st: &Self::State, out: &mut Vec<u8>) -> Result<(), String>;
    /// Decode and check a payload written by [`serialize_state`](FmuModel::serialize_state)
    /// (the envelope, including the phase it was saved in, is checked already) into `dst`; on
    /// `Err`, `dst` must be unchanged.
    fn deserialize_state(&mut self, cx: &Context, payload: &[u8], phase: Phase, dst: &mut Self::State) -> Result<(), String>;

    /// `fmi2GetDirectionalDerivative`, called only when
    /// [`PROVIDES_DIRECTIONAL_DERIVATIVE`](FmuModel::PROVIDES_DIRECTIONAL_DERIVATIVE): the
    /// derivatives of the outputs `unknown` with respect to the inputs `known` times `dv_known`.
    /// The arrays are checked when read. (Default: an error saying the flag is set but the model
    /// does not implement it.)
    fn get_directional_derivative(
        &mut self,
        cx: &Context,
        unknown: InArray<'_, u32>,
        known: InArray<'_, u32>,
        dv_known: InArray<'_, f64>,
        dv_unknown: OutArray<'_, f64>,
    ) -> Result<(), String> {
        let _ = (cx, unknown, known, dv_known, dv_unknown);
        Err(not_implemented("providesDirectionalDerivative = true", "get_directional_derivative"))
    }
    /// `fmi2SetRealInputDerivatives`, called only when
    /// [`CAN_INTERPOLATE_INPUTS`](FmuModel::CAN_INTERPOLATE_INPUTS): the `order`-th time
    /// derivatives of the Real inputs `vr` for the next step (on `Err` nothing may have changed).
    /// (Default: an error saying the flag is set but the model does not implement it.)
    fn set_real_input_derivatives(&mut self, cx: &Context, vr: InArray<'_, u32>, order: InArray<'_, i32>, value: InArray<'_, f64>) -> Result<(), String> {
        let _ = (cx, vr, order, value);
        Err(not_implemented("canInterpolateInputs = true", "set_real_input_derivatives"))
    }
    /// `fmi2GetRealOutputDerivatives`, called only when every order is in
    /// `1..=`[`MAX_OUTPUT_DERIVATIVE_ORDER`](FmuModel::MAX_OUTPUT_DERIVATIVE_ORDER) (`order` is
    /// checked already). (Default: an error saying the flag is set but the model does not
    /// implement it.)
    fn get_real_output_derivatives(&mut self, cx: &Context, vr: InArray<'_, u32>, order: InArray<'_, i32>, value: OutArray<'_, f64>) -> Result<(), String> {
        let _ = (cx, vr, order, value);
        Err(not_implemented("maxOutputDerivativeOrder > 0", "get_real_output_derivatives"))
    }
}

fn not_implemented(flag: &str, method: &str) -> String {
    format!("the model description says {flag}, but the model does not implement FmuModel::{method} (a defect of the FMU)")
}

/// Whether `cats` begins with [`STANDARD_LOG_CATEGORIES`] (a `const fn`: [`export_fmi2!`]
/// checks a model's categories at compile time).
pub const fn has_standard_log_categories(cats: &[&str]) -> bool {
    if cats.len() < STANDARD_LOG_CATEGORIES.len() {
        return false;
    }
    let mut i = 0;
    while i < STANDARD_LOG_CATEGORIES.len() {
        let (a, b) = (cats[i].as_bytes(), STANDARD_LOG_CATEGORIES[i].as_bytes());
        if a.len() != b.len() {
            return false;
        }
        let mut k = 0;
        while k < a.len() {
            if a[k] != b[k] {
                return false;
            }
            k += 1;
        }
        i += 1;
    }
    true
}

/// A nonzero 64-bit tag of `text` and `salt` (FNV-1a), for the in-memory magic numbers.
pub(crate) const fn tag_of(text: &str, salt: u64) -> u64 {
    let b = text.as_bytes();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ salt;
    let mut i = 0;
    while i < b.len() {
        h ^= b[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h | 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_log_categories_are_checked() {
        assert!(has_standard_log_categories(&STANDARD_LOG_CATEGORIES));
        let mut more = STANDARD_LOG_CATEGORIES.to_vec();
        more.push("logContact");
        assert!(has_standard_log_categories(&more));
        assert!(!has_standard_log_categories(&STANDARD_LOG_CATEGORIES[..5]));
        let mut swapped = STANDARD_LOG_CATEGORIES;
        swapped.swap(0, 1);
        assert!(!has_standard_log_categories(&swapped));
        let mut renamed = STANDARD_LOG_CATEGORIES;
        renamed[5] = "logEvery";
        assert!(!has_standard_log_categories(&renamed));
    }

    #[test]
    fn tags_differ_by_text_and_salt_and_are_nonzero() {
        let g = "{0c2a1f3e-0000-0000-0000-000000000000}";
        assert_ne!(tag_of(g, 1), tag_of(g, 2));
        assert_ne!(tag_of(g, 1), tag_of("{0c2a1f3e-0000-0000-0000-000000000001}", 1));
        assert_ne!(tag_of("", 0), 0);
    }
}
