//! [`export_fmi2!`]: the 34 exported functions of an FMU, as shims over [`crate::bodies`].

/// Export the 34 FMI 2.0 common and co-simulation functions for the model type `$model` (which
/// implements [`FmuModel`](crate::FmuModel)): one invocation in the FMU crate, e.g.
/// `touchdown_fmi2::export_fmi2!(TouchdownFmu);` in `src/fmi/mod.rs`.
///
/// It expands, where it is invoked, to `#[no_mangle] pub extern "C"` functions with the
/// signatures of `fmi2Functions.h` calling the generic bodies (one cdylib serves one model: a
/// second invocation in the same library would define the symbols twice). It also checks at
/// compile time that the model's `LOG_CATEGORIES` begin with the standard six.
///
/// The functions between the `cbindgen` markers are read by the FMU crate's ABI test
/// (tests/abi_header.rs): cbindgen generates their C prototypes, which are compiled against the
/// official FMI 2.0 headers.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        const _: () = ::core::assert!(
            $crate::has_standard_log_categories(<$model as $crate::FmuModel>::LOG_CATEGORIES),
            "the model's LOG_CATEGORIES must begin with touchdown_fmi2::STANDARD_LOG_CATEGORIES"
        );

        // ---- cbindgen: begin ----

        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const $crate::types::fmi2Char {
            $crate::bodies::get_types_platform()
        }

        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const $crate::types::fmi2Char {
            $crate::bodies::get_version()
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::types::fmi2Component,
            loggingOn: $crate::types::fmi2Boolean,
            nCategories: usize,
            categories: *const $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set_debug_logging::<$model>(c, loggingOn, nCategories, categories) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instanceName: $crate::types::fmi2String,
            fmuType: $crate::types::fmi2Type,
            fmuGUID: $crate::types::fmi2String,
            fmuResourceLocation: $crate::types::fmi2String,
            functions: *const $crate::types::fmi2CallbackFunctions,
            visible: $crate::types::fmi2Boolean,
            loggingOn: $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Component {
            unsafe { $crate::bodies::instantiate::<$model>(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::types::fmi2Component) {
            unsafe { $crate::bodies::free_instance::<$model>(c) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::types::fmi2Component,
            toleranceDefined: $crate::types::fmi2Boolean,
            tolerance: $crate::types::fmi2Real,
            startTime: $crate::types::fmi2Real,
            stopTimeDefined: $crate::types::fmi2Boolean,
            stopTime: $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::setup_experiment::<$model>(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::enter_initialization_mode::<$model>(c) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::exit_initialization_mode::<$model>(c) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::terminate::<$model>(c) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::reset::<$model>(c) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get::<$model, f64>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get::<$model, i32>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get::<$model, bool>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get::<$model, ::std::string::String>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set::<$model, f64>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set::<$model, i32>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set::<$model, bool>(c, vr, nvr, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set::<$model, ::std::string::String>(c, vr, nvr, value) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetFMUstate(c: $crate::types::fmi2Component, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_fmu_state::<$model>(c, FMUstate) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetFMUstate(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set_fmu_state::<$model>(c, FMUstate) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(c: $crate::types::fmi2Component, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::free_fmu_state::<$model>(c, FMUstate) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::types::fmi2Component,
            FMUstate: $crate::types::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::serialized_fmu_state_size::<$model>(c, FMUstate, size) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::types::fmi2Component,
            FMUstate: $crate::types::fmi2FMUstate,
            serializedState: *mut $crate::types::fmi2Byte,
            size: usize,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::serialize_fmu_state::<$model>(c, FMUstate, serializedState, size) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::types::fmi2Component,
            serializedState: *const $crate::types::fmi2Byte,
            size: usize,
            FMUstate: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::deserialize_fmu_state::<$model>(c, serializedState, size, FMUstate) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::types::fmi2Component,
            vUnknown_ref: *const $crate::types::fmi2ValueReference,
            nUnknown: usize,
            vKnown_ref: *const $crate::types::fmi2ValueReference,
            nKnown: usize,
            dvKnown: *const $crate::types::fmi2Real,
            dvUnknown: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_directional_derivative::<$model>(c, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::types::fmi2Integer,
            value: *const $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::set_real_input_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::types::fmi2Integer,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_real_output_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        #[no_mangle]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::types::fmi2Component,
            currentCommunicationPoint: $crate::types::fmi2Real,
            communicationStepSize: $crate::types::fmi2Real,
            noSetFMUStatePriorToCurrentPoint: $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::do_step::<$model>(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::cancel_step::<$model>(c) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::types::fmi2Component,
            s: $crate::types::fmi2StatusKind,
            value: *mut $crate::types::fmi2Status,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_status::<$model>(c, s, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::types::fmi2Component,
            s: $crate::types::fmi2StatusKind,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_real_status::<$model>(c, s, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::types::fmi2Component,
            s: $crate::types::fmi2StatusKind,
            value: *mut $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_integer_status::<$model>(c, s, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::types::fmi2Component,
            s: $crate::types::fmi2StatusKind,
            value: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_boolean_status::<$model>(c, s, value) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::types::fmi2Component,
            s: $crate::types::fmi2StatusKind,
            value: *mut $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            unsafe { $crate::bodies::get_string_status::<$model>(c, s, value) }
        }

        // ---- cbindgen: end ----
    };
}
