//! The co-simulation state machine (FMI 2.0 standard, section 4.2.4): the phase of an instance,
//! and for each function the phases it may be called in, as bit masks (as the Modelica Reference
//! FMUs do).

/// The state-machine state of an instance. Each has one bit (its discriminant), so that the sets
/// of [`mask`] are unions of phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated = 1 << 0,
    /// After `fmi2EnterInitializationMode`.
    InitializationMode = 1 << 1,
    /// After `fmi2ExitInitializationMode` or a completed `fmi2DoStep`.
    StepComplete = 1 << 2,
    /// During an asynchronous `fmi2DoStep` (never: the functions are synchronous).
    StepInProgress = 1 << 3,
    /// After `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 1 << 4,
    /// After `fmi2CancelStep` (never: there is nothing to cancel).
    StepCanceled = 1 << 5,
    /// After `fmi2Terminate`.
    Terminated = 1 << 6,
    /// After a function returned `fmi2Error`.
    Error = 1 << 7,
    /// After a function returned `fmi2Fatal` (a panic was caught).
    Fatal = 1 << 8,
}

const ALL: [Phase; 9] = [
    Phase::Instantiated,
    Phase::InitializationMode,
    Phase::StepComplete,
    Phase::StepInProgress,
    Phase::StepFailed,
    Phase::StepCanceled,
    Phase::Terminated,
    Phase::Error,
    Phase::Fatal,
];

impl Phase {
    /// The phase's bit.
    pub const fn bit(self) -> u32 {
        self as u32
    }

    /// The phase whose bit is `bit` (`None` for anything else).
    pub fn from_bit(bit: u32) -> Option<Phase> {
        ALL.into_iter().find(|p| p.bit() == bit)
    }

    /// The standard's name of the state (for messages).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initializationMode",
            Phase::StepComplete => "stepComplete",
            Phase::StepInProgress => "stepInProgress",
            Phase::StepFailed => "stepFailed",
            Phase::StepCanceled => "stepCanceled",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
            Phase::Fatal => "fatal",
        }
    }

    /// Whether a saved FMU state may carry this phase (not `stepInProgress` nor `fatal`).
    pub fn is_restorable(self) -> bool {
        !matches!(self, Phase::StepInProgress | Phase::Fatal)
    }

    /// Whether the phase is in the set `mask` (a union of [`Phase::bit`]s).
    pub fn is_in(self, mask: u32) -> bool {
        self.bit() & mask != 0
    }
}

/// The phases in which each function may be called (FMI 2.0 standard, section 4.2.4, table of the
/// co-simulation state machine).
pub mod mask {
    use super::Phase::*;

    /// Every phase but `fatal`.
    pub const ALIVE: u32 = Instantiated.bit()
        | InitializationMode.bit()
        | StepComplete.bit()
        | StepInProgress.bit()
        | StepFailed.bit()
        | StepCanceled.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SET_DEBUG_LOGGING: u32 = ALIVE;
    pub const SETUP_EXPERIMENT: u32 = Instantiated.bit();
    pub const ENTER_INIT: u32 = Instantiated.bit();
    pub const EXIT_INIT: u32 = InitializationMode.bit();
    pub const TERMINATE: u32 = StepComplete.bit() | StepFailed.bit() | StepCanceled.bit();
    pub const RESET: u32 = ALIVE & !StepInProgress.bit();
    pub const GET: u32 = InitializationMode.bit() | StepComplete.bit() | StepFailed.bit() | StepCanceled.bit() | Terminated.bit() | Error.bit();
    pub const SET: u32 = Instantiated.bit() | InitializationMode.bit() | StepComplete.bit();
    pub const FMU_STATE: u32 = ALIVE & !StepInProgress.bit();
    /// `fmi2FreeFMUstate`: also in `fatal` (the importer may free what it holds).
    pub const FREE_FMU_STATE: u32 = FMU_STATE | Fatal.bit();
    pub const DIRECTIONAL: u32 = InitializationMode.bit() | StepComplete.bit() | StepFailed.bit() | StepCanceled.bit() | Terminated.bit() | Error.bit();
    pub const SET_INPUT_DERIVATIVES: u32 = Instantiated.bit() | InitializationMode.bit() | StepComplete.bit();
    pub const GET_OUTPUT_DERIVATIVES: u32 = StepComplete.bit() | StepFailed.bit() | StepCanceled.bit() | Terminated.bit() | Error.bit();
    pub const DO_STEP: u32 = StepComplete.bit();
    pub const CANCEL_STEP: u32 = StepInProgress.bit();
    pub const STATUS: u32 = StepComplete.bit() | StepInProgress.bit() | StepFailed.bit() | StepCanceled.bit() | Terminated.bit();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_are_distinct_and_round_trip() {
        let mut seen = 0;
        for p in ALL {
            assert_eq!(p.bit().count_ones(), 1, "{p:?}");
            assert_eq!(seen & p.bit(), 0);
            seen |= p.bit();
            assert_eq!(Phase::from_bit(p.bit()), Some(p));
        }
        assert_eq!(Phase::from_bit(0), None);
        assert_eq!(Phase::from_bit(3), None);
        assert_eq!(Phase::from_bit(1 << 9), None);
    }

    #[test]
    fn the_masks_follow_the_standard_table() {
        use Phase::*;
        assert!(!Fatal.is_in(mask::ALIVE) && !Fatal.is_in(mask::RESET) && Fatal.is_in(mask::FREE_FMU_STATE));
        assert!(Instantiated.is_in(mask::SET) && !Instantiated.is_in(mask::GET));
        assert!(Error.is_in(mask::GET) && Error.is_in(mask::FMU_STATE) && !Error.is_in(mask::DO_STEP));
        assert_eq!(mask::DO_STEP, StepComplete.bit());
        let restorable: Vec<Phase> = ALL.into_iter().filter(|p| p.is_restorable()).collect();
        assert_eq!(restorable, [Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    }
}
