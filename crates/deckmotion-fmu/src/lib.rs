//! deckmotion.fmu: the ship deck motion of touchdown-deckmotion ([`DeckMotion`]) as an FMI 2.0
//! Co-Simulation FMU, served by the generic FMI layer touchdown-fmi2 (the 34 functions, the
//! state machine, the pointer and array checks, the panic guard and the FMU-state envelope are
//! its). This crate is safe Rust: the one `export_fmi2!` call below expands to the only unsafe
//! code of the binary.
//!
//! The variables are those of `crates/deckmotion/variables.toml` (modelIdentifier `deckmotion`;
//! touchdown-deckmotion's build script generates the value references, the GUID and the output
//! dispatch from it). The model:
//! - parameters (all `fixed`) are set by name through [`DeckConfig`] until
//!   `fmi2ExitInitializationMode`; a Real must be finite; the ranges are checked when the motion
//!   is built, and an error names the parameter (logged, `fmi2Error`);
//! - `fmi2ExitInitializationMode` builds the motion ([`DeckMotion::new`] on
//!   [`DeckConfig::resolve`]; the files `ship.rao` and `replay.file` are read then, relative
//!   paths against the FMU's `resources/` directory);
//! - the outputs are [`DeckMotion::sample`] at the FMU's time (the start time, then `t + h` after
//!   each `fmi2DoStep(t, h)`): the motion is a closed-form function of time, so a step has
//!   nothing to integrate and never fails; outputs read during initialisation come from a motion
//!   built from the parameters in force then;
//! - a saved FMU state is the time, whether the motion is built, and the parameters (the motion
//!   is rebuilt from them on restore if they differ from the instance's).
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use touchdown_deckmotion::config::{DeckConfig, ParamValue};
use touchdown_deckmotion::vars::{self, Causality, VarType, Variable, VARIABLES};
use touchdown_deckmotion::{DeckMotion, DeckSample};
use touchdown_fmi2::envelope::{put_str, Reader};
use touchdown_fmi2::types::*;
use touchdown_fmi2::{Context, Experiment, FmuModel, Logger, Phase, StepOutcome, CAT_EVENTS};

/// One deckmotion instance.
pub struct DeckFmu {
    resources: Option<PathBuf>,
    config: DeckConfig,
    exp: Experiment,
    /// The motion built from `config` (dropped when a parameter changes).
    motion: Option<DeckMotion>,
    /// Whether initialisation has ended (the time then advances with the steps).
    initialized: bool,
    /// The FMU's time: the outputs are the motion at it.
    time: f64,
    /// `motion.sample(time)`, once computed.
    sample: Option<DeckSample>,
}

/// deckmotion's part of a saved FMU state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DeckState {
    pub time: f64,
    pub initialized: bool,
    pub config: DeckConfig,
}

type R = Result<(), String>;

/// The payload version of a serialized state (its layout: the time (f64), initialized (u8), then
/// every parameter of the table in table order: Real f64, Integer i32 as u32, String as
/// `put_str`).
pub const PAYLOAD_VERSION: u32 = 1;

fn lookup(ty: VarType, vr: u32) -> Result<&'static Variable, String> {
    vars::index_of(ty, vr).map(|i| &VARIABLES[i]).ok_or_else(|| touchdown_fmi2::no_variable(&format!("{ty:?}"), vr))
}

fn parameters() -> impl Iterator<Item = &'static Variable> {
    VARIABLES.iter().filter(|v| v.causality == Causality::Parameter)
}

impl DeckFmu {
    fn fresh(resources: Option<PathBuf>) -> DeckFmu {
        DeckFmu { resources, config: DeckConfig::default(), exp: Experiment::default(), motion: None, initialized: false, time: 0.0, sample: None }
    }

    fn base(&self) -> &Path {
        self.resources.as_deref().unwrap_or(Path::new(""))
    }

    fn build(&self, config: &DeckConfig) -> Result<DeckMotion, String> {
        let p = config.resolve(self.base()).map_err(|e| e.to_string())?;
        DeckMotion::new(&p).map_err(|e| e.to_string())
    }

    /// The outputs at the FMU's time (the motion built first if needed).
    fn outputs(&mut self) -> Result<DeckSample, String> {
        if self.motion.is_none() {
            self.motion = Some(self.build(&self.config)?);
            self.sample = None;
        }
        if self.sample.is_none() {
            self.sample = self.motion.as_ref().map(|m| m.sample(self.time));
        }
        self.sample.ok_or_else(|| "no deck motion".to_string())
    }

    fn param_value(&self, v: &Variable) -> Result<ParamValue, String> {
        self.config.get(v.name).map_err(|e| e.to_string())
    }

    /// A parameter may be set only before the end of initialisation (they are all `fixed`).
    fn settable(&self, cx: &Context, v: &Variable) -> R {
        if v.causality != Causality::Parameter {
            return Err(format!("`{}` is an output and cannot be set", v.name));
        }
        if !matches!(cx.phase, Phase::Instantiated | Phase::InitializationMode) {
            return Err(format!("`{}` is a fixed parameter: it can be set only before fmi2ExitInitializationMode (state is {})", v.name, cx.phase.name()));
        }
        Ok(())
    }

    /// Set parameters (all or none).
    fn set_params(&mut self, cx: &Context, vr: &[u32], ty: VarType, vals: Vec<ParamValue>) -> R {
        let mut c = self.config.clone();
        for (&r, x) in vr.iter().zip(vals) {
            let v = lookup(ty, r)?;
            self.settable(cx, v)?;
            if let ParamValue::Real(f) = x {
                if !f.is_finite() {
                    return Err(format!("parameter `{}` = {f} rejected: not a finite number", v.name));
                }
            }
            c.set(v.name, x).map_err(|e| e.to_string())?;
        }
        if c != self.config {
            self.config = c;
            self.motion = None;
            self.sample = None;
        }
        Ok(())
    }

    fn get_params<T>(
        &mut self,
        vr: &[u32],
        ty: VarType,
        out: &mut [T],
        conv: impl Fn(ParamValue) -> Option<T>,
        output: impl Fn(&DeckSample, u32) -> Option<T>,
    ) -> R {
        let need_outputs = vr.iter().any(|&r| lookup(ty, r).map(|v| v.causality == Causality::Output).unwrap_or(false));
        let sample = if need_outputs { Some(self.outputs()?) } else { None };
        for (k, &r) in vr.iter().enumerate() {
            let v = lookup(ty, r)?;
            out[k] = match v.causality {
                Causality::Output => sample.as_ref().and_then(|s| output(s, r)),
                _ => conv(self.param_value(v)?),
            }
            .ok_or_else(|| format!("`{}`: no {ty:?} value (a defect of the FMU)", v.name))?;
        }
        Ok(())
    }
}

impl FmuModel for DeckFmu {
    const NAME: &'static str = "deckmotion";
    const GUID: &'static str = vars::GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &vars::LOG_CATEGORIES;
    const STATE_MAGIC: [u8; 8] = *b"DECKMOTN";
    const STATE_VERSION: u32 = PAYLOAD_VERSION;
    const CAN_INTERPOLATE_INPUTS: bool = vars::CAN_INTERPOLATE_INPUTS;
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = vars::MAX_OUTPUT_DERIVATIVE_ORDER;
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = vars::PROVIDES_DIRECTIONAL_DERIVATIVE;
    type State = DeckState;

    fn instantiate(resources: Option<PathBuf>, _log: &Logger) -> Result<DeckFmu, String> {
        Ok(DeckFmu::fresh(resources))
    }

    fn setup_experiment(&mut self, _cx: &Context, exp: Experiment) -> R {
        self.exp = exp;
        self.time = exp.start;
        self.sample = None;
        Ok(())
    }

    fn exit_initialization_mode(&mut self, cx: &Context) -> R {
        if self.motion.is_none() {
            self.motion = Some(self.build(&self.config)?);
        }
        self.time = self.exp.start;
        self.sample = None;
        self.initialized = true;
        if cx.log.enabled(CAT_EVENTS) {
            if let Some(m) = &self.motion {
                let what = match m.time_range() {
                    Some((a, b)) => format!("replay of a record over [{a}, {b}] s"),
                    None => format!("{} wave components, JONSWAP gamma {}", m.components().len(), m.gamma()),
                };
                cx.log.log(fmi2OK, CAT_EVENTS, &format!("deck motion built: {what}; start time {} s", self.time));
            }
        }
        Ok(())
    }

    fn reset(&mut self, _cx: &Context) -> R {
        *self = DeckFmu::fresh(self.resources.take());
        Ok(())
    }

    fn get_real(&mut self, _cx: &Context, vr: &[u32], out: &mut [f64]) -> R {
        self.get_params(
            vr,
            VarType::Real,
            out,
            |p| {
                if let ParamValue::Real(x) = p {
                    Some(x)
                } else {
                    None
                }
            },
            vars::get_real_output,
        )
    }
    fn get_integer(&mut self, _cx: &Context, vr: &[u32], out: &mut [i32]) -> R {
        self.get_params(
            vr,
            VarType::Integer,
            out,
            |p| {
                if let ParamValue::Integer(x) = p {
                    Some(x)
                } else {
                    None
                }
            },
            vars::get_integer_output,
        )
    }
    fn get_string(&mut self, _cx: &Context, vr: &[u32], out: &mut [String]) -> R {
        self.get_params(
            vr,
            VarType::String,
            out,
            |p| {
                if let ParamValue::String(x) = p {
                    Some(x)
                } else {
                    None
                }
            },
            |_, _| None,
        )
    }
    fn set_real(&mut self, cx: &Context, vr: &[u32], v: &[f64]) -> R {
        self.set_params(cx, vr, VarType::Real, v.iter().map(|&x| ParamValue::Real(x)).collect())
    }
    fn set_integer(&mut self, cx: &Context, vr: &[u32], v: &[i32]) -> R {
        self.set_params(cx, vr, VarType::Integer, v.iter().map(|&x| ParamValue::Integer(x)).collect())
    }
    fn set_string(&mut self, cx: &Context, vr: &[u32], v: &[String]) -> R {
        self.set_params(cx, vr, VarType::String, v.iter().map(|x| ParamValue::String(x.clone())).collect())
    }

    fn do_step(&mut self, _cx: &Context, t: f64, h: f64, _no_set_prior: bool) -> Result<StepOutcome, String> {
        let tol = 1e-9 * self.time.abs().max(1.0);
        if (t - self.time).abs() > tol {
            return Err(format!("currentCommunicationPoint = {t} s does not match the FMU's time {} s", self.time));
        }
        if let Some(stop) = self.exp.stop {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!("t + h = {} s is beyond the stop time {stop} s", t + h));
            }
        }
        let m = self.motion.as_ref().ok_or("no deck motion")?;
        // the outputs at t + h of the master's communication point (bit for bit DeckMotion::sample)
        self.time = t + h;
        self.sample = Some(m.sample(self.time));
        Ok(StepOutcome::Completed)
    }

    fn last_successful_time(&self) -> f64 {
        self.time
    }

    fn save_state(&mut self, _cx: &Context, dst: &mut DeckState) -> R {
        dst.time = self.time;
        dst.initialized = self.initialized;
        dst.config.clone_from(&self.config);
        Ok(())
    }

    fn restore_state(&mut self, _cx: &Context, src: &DeckState) -> R {
        // all or nothing: the motion is rebuilt (and may fail) before anything changes
        let motion = if src.config == self.config && self.motion.is_some() {
            None
        } else if src.initialized {
            Some(self.build(&src.config)?)
        } else {
            None
        };
        if src.config != self.config {
            self.motion = motion;
            self.config = src.config.clone();
        } else if let Some(m) = motion {
            self.motion = Some(m);
        }
        self.time = src.time;
        self.initialized = src.initialized;
        self.sample = None;
        Ok(())
    }

    fn serialize_state(&mut self, _cx: &Context, st: &DeckState, out: &mut Vec<u8>) -> R {
        out.extend_from_slice(&st.time.to_le_bytes());
        out.push(st.initialized as u8);
        for v in parameters() {
            match st.config.get(v.name).map_err(|e| e.to_string())? {
                ParamValue::Real(x) => out.extend_from_slice(&x.to_le_bytes()),
                ParamValue::Integer(x) => out.extend_from_slice(&(x as u32).to_le_bytes()),
                ParamValue::String(s) => put_str(out, &s),
            }
        }
        Ok(())
    }

    fn deserialize_state(&mut self, _cx: &Context, payload: &[u8], _phase: Phase, dst: &mut DeckState) -> R {
        let mut r = Reader::new(payload);
        let time = r.f64("time")?;
        if !time.is_finite() {
            return Err(format!("serialized state: time {time} is not finite"));
        }
        let initialized = match r.u8("initialized")? {
            0 => false,
            1 => true,
            b => return Err(format!("serialized state: initialized flag {b} is neither 0 nor 1")),
        };
        let mut config = DeckConfig::default();
        for v in parameters() {
            let x = match v.ty {
                VarType::Real => ParamValue::Real(r.f64(v.name)?),
                VarType::Integer => ParamValue::Integer(r.u32(v.name)? as i32),
                VarType::String => ParamValue::String(r.string(v.name)?),
                VarType::Boolean => return Err(format!("`{}`: deckmotion has no Boolean parameter", v.name)),
            };
            config.set(v.name, x).map_err(|e| format!("serialized state: {e}"))?;
        }
        if r.remaining() != 0 {
            return Err(format!("serialized state: {} bytes left after the parameters", r.remaining()));
        }
        *dst = DeckState { time, initialized, config };
        Ok(())
    }
}

touchdown_fmi2::export_fmi2!(DeckFmu);

#[cfg(test)]
mod tests {
    use super::*;

    /// Every parameter type (the strings too) survives serialize -> deserialize; a payload with
    /// bytes missing or left over is refused and leaves the destination unchanged.
    #[test]
    fn serialized_state_round_trips_every_parameter() {
        let log = Logger::silent(&vars::LOG_CATEGORIES);
        let cx = Context { phase: Phase::StepComplete, log: &log };
        let mut m = DeckFmu::instantiate(None, &log).unwrap();
        let mut st = DeckState { time: 12.345, initialized: true, config: DeckConfig::default() };
        st.config.set("sea.Hs", ParamValue::Real(1.88)).unwrap();
        st.config.set("seed", ParamValue::Integer(-3)).unwrap();
        st.config.set("ship.rao", ParamValue::String("my ship.csv".into())).unwrap();
        st.config.set("replay.file", ParamValue::String("räcord.csv".into())).unwrap();
        let mut bytes = Vec::new();
        m.serialize_state(&cx, &st, &mut bytes).unwrap();
        let mut back = DeckState::default();
        m.deserialize_state(&cx, &bytes, Phase::StepComplete, &mut back).unwrap();
        assert_eq!(back, st);
        for bad in [&bytes[..bytes.len() - 1], &[bytes.as_slice(), &[0u8]].concat()[..]] {
            let mut dst = DeckState::default();
            assert!(m.deserialize_state(&cx, bad, Phase::StepComplete, &mut dst).is_err());
            assert_eq!(dst, DeckState::default());
        }
    }
}
