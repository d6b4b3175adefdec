//! The variable table of an FMU: the descriptor types the generated code uses at run time, and
//! (feature `gen`) the generator that turns a `variables.toml` into `modelDescription.xml`, the
//! Rust value-reference constants with the get/set dispatch, the documentation's variable list
//! and the linker version script — so that a name, unit or value reference is written once.
//!
//! Used by the build scripts of `touchdown-sim` (the dispatch onto `Inputs`/`Outputs`, the names
//! the CLI and `Config` use) and of the FMU packages (modelDescription.xml, exports), and by the
//! packaging command (the XML at run time, identical to the one built in).
#![forbid(unsafe_code)]

#[cfg(feature = "gen")]
pub mod gen;

/// FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real` (f64).
    Real,
    /// `fmi2Integer` (i32).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

/// FMI causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Set before initialisation.
    Parameter,
    /// Set by the importer between communication steps.
    Input,
    /// Computed by the model.
    Output,
}

/// FMI variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Fixed after initialisation.
    Fixed,
    /// Changeable after initialisation.
    Tunable,
    /// Changes only at communication points / events.
    Discrete,
    /// Changes continuously in time.
    Continuous,
}

/// Descriptor of one FMU variable (one row of the table, expanded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Structured FMI name, as in interface.md (e.g. `leg[1].Fn`).
    pub name: &'static str,
    /// Value reference (unique per type).
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value as written in modelDescription.xml (parameters and inputs).
    pub start: Option<&'static str>,
    /// Unit name (a `UnitDefinitions` entry), Real variables only.
    pub unit: Option<&'static str>,
    /// One-line meaning.
    pub description: &'static str,
}

/// The 34 FMI 2.0 common and co-simulation functions an FMU exports (and nothing else).
pub const FMI2_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
