//! Parameters by name (interface.md's parameter table), shared by the FMU and the command line.
//!
//! A [`Config`] holds a base vehicle and the values set explicitly by name. Everything not set
//! has a default: the run parameters `init.*`, `thrust.mode`, `wind.enable` and `modes` take the
//! defaults of the selected `case` (src/model/cases.rs); the model parameters (thrust profile and
//! `thrust.T0`, wind model, contact, friction) take the vehicle's values. An explicit value always
//! wins, whatever the order of setting. [`Config::resolve`] loads the `vehicle` file (if one is
//! named), applies the explicit model overrides on top and returns the [`Setup`].
use std::fmt;
use std::path::Path;

use crate::RunParams;
use touchdown_model::cases;
use touchdown_model::vehicle::{Vehicle, VehicleError};

/// A resolved setup: the vehicle (with parameter overrides applied) and the run parameters
/// (with the case's defaults applied).
#[derive(Clone, Debug)]
pub struct Setup {
    /// The vehicle, overrides applied and validated.
    pub vehicle: Vehicle,
    /// The run parameters.
    pub run: RunParams,
}

/// The type of a parameter (FMI's four scalar types).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    /// f64.
    Real,
    /// i32.
    Integer,
    /// bool.
    Boolean,
    /// Text.
    String,
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamType::Real => "Real",
            ParamType::Integer => "Integer",
            ParamType::Boolean => "Boolean",
            ParamType::String => "String",
        })
    }
}

/// A parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A Real parameter's value (in the parameter's unit).
    Real(f64),
    /// An Integer parameter's value.
    Integer(i32),
    /// A Boolean parameter's value.
    Boolean(bool),
    /// A String parameter's value.
    String(String),
}

impl ParamValue {
    /// The type of this value.
    pub fn param_type(&self) -> ParamType {
        match self {
            ParamValue::Real(_) => ParamType::Real,
            ParamValue::Integer(_) => ParamType::Integer,
            ParamValue::Boolean(_) => ParamType::Boolean,
            ParamValue::String(_) => ParamType::String,
        }
    }
    /// The value if Real.
    pub fn as_real(&self) -> Option<f64> {
        if let ParamValue::Real(v) = self {
            Some(*v)
        } else {
            None
        }
    }
    /// The value if Integer.
    pub fn as_integer(&self) -> Option<i32> {
        if let ParamValue::Integer(v) = self {
            Some(*v)
        } else {
            None
        }
    }
    /// The value if Boolean.
    pub fn as_bool(&self) -> Option<bool> {
        if let ParamValue::Boolean(v) = self {
            Some(*v)
        } else {
            None
        }
    }
    /// The value if String.
    pub fn as_str(&self) -> Option<&str> {
        if let ParamValue::String(v) = self {
            Some(v)
        } else {
            None
        }
    }
}

impl fmt::Display for ParamValue {
    /// Text that [`Config::set_from_str`] parses back to the same value (Reals round-trip exactly).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Real(v) => write!(f, "{v:?}"),
            ParamValue::Integer(v) => write!(f, "{v}"),
            ParamValue::Boolean(v) => write!(f, "{v}"),
            ParamValue::String(v) => f.write_str(v),
        }
    }
}

/// Errors of the parameter layer. Every message names the parameter and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// No parameter has this name.
    #[error("unknown parameter `{name}`{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    UnknownName {
        /// The name given.
        name: String,
        /// The closest parameter name, if one is close.
        suggestion: Option<String>,
    },
    /// The value's type is not the parameter's.
    #[error("parameter `{name}` is {expected}, not {given}")]
    WrongType {
        /// The parameter.
        name: String,
        /// Its type.
        expected: ParamType,
        /// The type given.
        given: ParamType,
    },
    /// The value is unusable (unparsable text, NaN/Inf, out of range, inconsistent).
    #[error("invalid value for `{name}`: {reason}")]
    InvalidValue {
        /// The parameter.
        name: String,
        /// Why.
        reason: String,
    },
    /// The vehicle description file could not be loaded, or the vehicle is invalid.
    #[error("vehicle `{path}`: {source}")]
    Vehicle {
        /// The vehicle file (empty: the base vehicle).
        path: String,
        /// What is wrong with it.
        source: VehicleError,
    },
}

/// Description of one parameter.
#[derive(Debug)]
pub struct ParamInfo {
    /// The name, as in interface.md.
    pub name: &'static str,
    /// Its type.
    pub param_type: ParamType,
    /// Its unit ("" for dimensionless or non-numeric).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
    /// The default of the reference configuration (case 0, reference vehicle), as text that
    /// [`Config::set_from_str`] accepts.
    pub default: &'static str,
    slot: Slot,
}

/// What a parameter controls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    Case,
    Modes,
    InitV(usize),
    InitYaw,
    InitPitch,
    InitRoll,
    InitW(usize),
    Clearance,
    ThrustMode,
    ThrustT0,
    P0,
    P(usize),
    Alpha(usize),
    Beta(usize),
    WindEnable,
    WindCw,
    WindArea,
    WindDensity,
    WindHeight,
    Stiffness,
    Exponent,
    Damping,
    Dmax,
    Radius,
    MuStatic,
    MuDynamic,
    VStiction,
    VFriction,
    Tolerance,
    MaxStep,
    VehiclePath,
}

/// The parameters that the FMU handles itself (not part of a `Setup`).
pub const FMU_LEVEL_PARAMETERS: [&str; 1] = ["solver.acceptMasterTolerance"];

/// What each parameter of the variable table sets (the one binding of interface.md's names to
/// the run parameters and the vehicle's fields); `None` for the FMU-level parameters.
fn slot_of(name: &str) -> Option<Slot> {
    Some(match name {
        "case" => Slot::Case,
        "modes" => Slot::Modes,
        "init.vx" => Slot::InitV(0),
        "init.vy" => Slot::InitV(1),
        "init.vz" => Slot::InitV(2),
        "init.yaw" => Slot::InitYaw,
        "init.pitch" => Slot::InitPitch,
        "init.roll" => Slot::InitRoll,
        "init.wx" => Slot::InitW(0),
        "init.wy" => Slot::InitW(1),
        "init.wz" => Slot::InitW(2),
        "init.clearance" => Slot::Clearance,
        "thrust.mode" => Slot::ThrustMode,
        "thrust.T0" => Slot::ThrustT0,
        "thrust.p0" => Slot::P0,
        "thrust.p[1]" => Slot::P(0),
        "thrust.p[2]" => Slot::P(1),
        "thrust.p[3]" => Slot::P(2),
        "thrust.alpha[1]" => Slot::Alpha(0),
        "thrust.alpha[2]" => Slot::Alpha(1),
        "thrust.alpha[3]" => Slot::Alpha(2),
        "thrust.beta[1]" => Slot::Beta(0),
        "thrust.beta[2]" => Slot::Beta(1),
        "thrust.beta[3]" => Slot::Beta(2),
        "wind.enable" => Slot::WindEnable,
        "wind.Cw" => Slot::WindCw,
        "wind.area" => Slot::WindArea,
        "wind.density" => Slot::WindDensity,
        "wind.height" => Slot::WindHeight,
        "contact.stiffness" => Slot::Stiffness,
        "contact.exponent" => Slot::Exponent,
        "contact.damping" => Slot::Damping,
        "contact.dmax" => Slot::Dmax,
        "contact.radius" => Slot::Radius,
        "contact.muStatic" => Slot::MuStatic,
        "contact.muDynamic" => Slot::MuDynamic,
        "contact.vStiction" => Slot::VStiction,
        "contact.vFriction" => Slot::VFriction,
        "solver.tolerance" => Slot::Tolerance,
        "solver.maxStep" => Slot::MaxStep,
        "vehicle" => Slot::VehiclePath,
        _ => return None,
    })
}

/// The parameters: the variable table's (`modelDescription/variables.toml`, through the
/// generated [`crate::vars::VARIABLES`]: names, types, units, descriptions and defaults), each with
/// what it sets. Built once; immutable.
static PARAMS: std::sync::LazyLock<Vec<ParamInfo>> = std::sync::LazyLock::new(|| {
    crate::vars::VARIABLES
        .iter()
        .filter(|v| v.causality == crate::vars::Causality::Parameter)
        .filter_map(|v| {
            slot_of(v.name).map(|slot| ParamInfo {
                name: v.name,
                param_type: match v.ty {
                    crate::vars::VarType::Real => ParamType::Real,
                    crate::vars::VarType::Integer => ParamType::Integer,
                    crate::vars::VarType::Boolean => ParamType::Boolean,
                    crate::vars::VarType::String => ParamType::String,
                },
                unit: v.unit.unwrap_or(""),
                description: v.description,
                default: v.start.unwrap_or(""),
                slot,
            })
        })
        .collect()
});

/// Parameter values by name over a base vehicle. See the module documentation for the rules.
#[derive(Clone, Debug)]
pub struct Config {
    base: Vehicle,
    /// Explicit values, indexed like [`Config::parameters`].
    explicit: Vec<Option<ParamValue>>,
}

impl Config {
    /// The reference vehicle (compiled in) with interface.md's defaults; nothing set explicitly.
    pub fn reference() -> Config {
        Config::with_vehicle(Vehicle::reference())
    }

    /// A configuration over the given base vehicle; nothing set explicitly.
    pub fn with_vehicle(base: Vehicle) -> Config {
        Config { base, explicit: vec![None; PARAMS.len()] }
    }

    /// A configuration whose base vehicle is read from `path` (e.g. the FMU's
    /// `resources/vehicle.toml`); its CSV tables are read relative to the file's folder.
    pub fn from_vehicle_file(path: &Path) -> Result<Config, ConfigError> {
        let v = Vehicle::from_file(path).map_err(|source| ConfigError::Vehicle { path: path.display().to_string(), source })?;
        Ok(Config::with_vehicle(v))
    }

    /// All parameters, in interface.md's order.
    pub fn parameters() -> &'static [ParamInfo] {
        PARAMS.as_slice()
    }

    /// The description of parameter `name`.
    pub fn info(name: &str) -> Result<&'static ParamInfo, ConfigError> {
        Ok(&PARAMS[index(name)?])
    }

    /// The base vehicle (before the `vehicle` file and the overrides).
    pub fn base_vehicle(&self) -> &Vehicle {
        &self.base
    }

    /// Whether `name` has been set explicitly.
    pub fn is_set(&self, name: &str) -> Result<bool, ConfigError> {
        Ok(self.explicit[index(name)?].is_some())
    }

    /// Set a parameter. The value must have the parameter's type and pass its range check;
    /// on error nothing changes. Checks that involve two parameters (e.g.
    /// `contact.vFriction > contact.vStiction`) are made by [`Config::resolve`].
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<(), ConfigError> {
        let i = index(name)?;
        let info = &PARAMS[i];
        if value.param_type() != info.param_type {
            return Err(ConfigError::WrongType { name: info.name.into(), expected: info.param_type, given: value.param_type() });
        }
        check(info.slot, &value).map_err(|reason| ConfigError::InvalidValue { name: info.name.into(), reason })?;
        self.explicit[i] = Some(value);
        Ok(())
    }

    /// Set a parameter from text (the CLI's `--set NAME=VALUE`), parsed per the parameter's type:
    /// Real as a decimal number (`1e8`, `-2.45`), Integer as a whole number, Boolean as
    /// `true`/`false`/`1`/`0` (any case), String as given.
    pub fn set_from_str(&mut self, name: &str, text: &str) -> Result<(), ConfigError> {
        let info = &PARAMS[index(name)?];
        let bad = |what: &str| ConfigError::InvalidValue { name: info.name.into(), reason: format!("`{text}` is not {what}") };
        let t = text.trim();
        let value = match info.param_type {
            ParamType::Real => ParamValue::Real(t.parse::<f64>().map_err(|_| bad("a number"))?),
            ParamType::Integer => ParamValue::Integer(t.parse::<i32>().map_err(|_| bad("an integer"))?),
            ParamType::Boolean => ParamValue::Boolean(match t.to_ascii_lowercase().as_str() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("a Boolean (true/false/1/0)")),
            }),
            ParamType::String => ParamValue::String(text.to_string()),
        };
        self.set(name, value)
    }

    /// The current value of `name`: its explicit value, else its default (the case's for case
    /// parameters; the base vehicle's for model parameters — a `vehicle` file named but not yet
    /// loaded is not read here).
    pub fn get(&self, name: &str) -> Result<ParamValue, ConfigError> {
        let i = index(name)?;
        Ok(match &self.explicit[i] {
            Some(v) => v.clone(),
            None => self.default_of(PARAMS[i].slot, &self.base),
        })
    }

    /// Load the `vehicle` file (if named), apply the explicit model overrides, validate the result
    /// and fill the run parameters from the explicit values and the case's defaults.
    pub fn resolve(&self) -> Result<Setup, ConfigError> {
        let path = self.value(Slot::VehiclePath, &self.base);
        let path = path.as_str().unwrap_or("");
        let mut vehicle = if path.is_empty() {
            self.base.clone()
        } else {
            Vehicle::from_file(Path::new(path)).map_err(|source| ConfigError::Vehicle { path: path.into(), source })?
        };
        let real = |s: Slot, v: &Vehicle| self.value(s, v).as_real().unwrap_or(f64::NAN);
        // Model overrides (the vehicle's own values where not set).
        let v0 = vehicle.clone();
        {
            let th = &mut vehicle.thrust;
            th.t0 = real(Slot::ThrustT0, &v0);
            th.profile.p0 = real(Slot::P0, &v0);
            for k in 0..3 {
                th.profile.p[k] = real(Slot::P(k), &v0);
                th.profile.alpha[k] = real(Slot::Alpha(k), &v0);
                th.profile.beta[k] = real(Slot::Beta(k), &v0);
            }
            let w = &mut vehicle.wind.load;
            w.cw = real(Slot::WindCw, &v0);
            w.area = real(Slot::WindArea, &v0);
            w.density = real(Slot::WindDensity, &v0);
            w.height = real(Slot::WindHeight, &v0);
            let c = &mut vehicle.contact;
            c.stiffness = real(Slot::Stiffness, &v0);
            c.exponent = real(Slot::Exponent, &v0);
            c.damping = real(Slot::Damping, &v0);
            c.dmax = real(Slot::Dmax, &v0);
            c.radius = real(Slot::Radius, &v0);
            let f = &mut vehicle.friction;
            f.mu_static = real(Slot::MuStatic, &v0);
            f.mu_dynamic = real(Slot::MuDynamic, &v0);
            f.v_stiction = real(Slot::VStiction, &v0);
            f.v_friction = real(Slot::VFriction, &v0);
        }
        if let Err(e) = vehicle.validate() {
            // Report a rejected model value under its parameter name when it has one.
            if let VehicleError::Invalid { field, reason } = &e {
                if let Some(info) = PARAMS.iter().find(|p| field_of(p.slot) == Some(field.as_str())) {
                    return Err(ConfigError::InvalidValue { name: info.name.into(), reason: reason.clone() });
                }
            }
            return Err(ConfigError::Vehicle { path: path.into(), source: e });
        }
        let int = |s: Slot| self.value(s, &vehicle).as_integer().unwrap_or(0);
        let real = |s: Slot| self.value(s, &vehicle).as_real().unwrap_or(f64::NAN);
        let run = RunParams {
            case: int(Slot::Case),
            modes: int(Slot::Modes),
            init_v: [real(Slot::InitV(0)), real(Slot::InitV(1)), real(Slot::InitV(2))],
            init_yaw_deg: real(Slot::InitYaw),
            init_pitch_deg: real(Slot::InitPitch),
            init_roll_deg: real(Slot::InitRoll),
            init_w_deg: [real(Slot::InitW(0)), real(Slot::InitW(1)), real(Slot::InitW(2))],
            init_clearance: real(Slot::Clearance),
            thrust_mode: int(Slot::ThrustMode),
            thrust_t0: vehicle.thrust.t0,
            wind_enable: self.value(Slot::WindEnable, &vehicle).as_bool().unwrap_or(false),
            solver_tolerance: real(Slot::Tolerance),
            solver_max_step: real(Slot::MaxStep),
        };
        Ok(Setup { vehicle, run })
    }

    /// Explicit value of a slot, else its default over vehicle `v`.
    fn value(&self, slot: Slot, v: &Vehicle) -> ParamValue {
        let i = PARAMS.iter().position(|p| p.slot == slot).unwrap_or(0);
        match &self.explicit[i] {
            Some(x) => x.clone(),
            None => self.default_of(slot, v),
        }
    }

    fn default_of(&self, slot: Slot, v: &Vehicle) -> ParamValue {
        let case_no = match &self.explicit[0] {
            Some(ParamValue::Integer(n)) => *n,
            _ => 0,
        };
        let c = cases::case(case_no).unwrap_or(&cases::CUSTOM);
        let d = RunParams::default();
        use ParamValue::{Boolean, Integer, Real};
        match slot {
            Slot::Case => Integer(0),
            Slot::Modes => Integer(c.modes),
            Slot::InitV(k) => Real(c.init_v[k]),
            Slot::InitYaw => Real(c.yaw_deg),
            Slot::InitPitch => Real(c.pitch_deg),
            Slot::InitRoll => Real(c.roll_deg),
            Slot::InitW(k) => Real(c.init_w_deg[k]),
            Slot::Clearance => Real(d.init_clearance),
            Slot::ThrustMode => Integer(c.thrust_mode),
            Slot::ThrustT0 => Real(v.thrust.t0),
            Slot::P0 => Real(v.thrust.profile.p0),
            Slot::P(k) => Real(v.thrust.profile.p[k]),
            Slot::Alpha(k) => Real(v.thrust.profile.alpha[k]),
            Slot::Beta(k) => Real(v.thrust.profile.beta[k]),
            Slot::WindEnable => Boolean(c.wind_enable),
            Slot::WindCw => Real(v.wind.load.cw),
            Slot::WindArea => Real(v.wind.load.area),
            Slot::WindDensity => Real(v.wind.load.density),
            Slot::WindHeight => Real(v.wind.load.height),
            Slot::Stiffness => Real(v.contact.stiffness),
            Slot::Exponent => Real(v.contact.exponent),
            Slot::Damping => Real(v.contact.damping),
            Slot::Dmax => Real(v.contact.dmax),
            Slot::Radius => Real(v.contact.radius),
            Slot::MuStatic => Real(v.friction.mu_static),
            Slot::MuDynamic => Real(v.friction.mu_dynamic),
            Slot::VStiction => Real(v.friction.v_stiction),
            Slot::VFriction => Real(v.friction.v_friction),
            Slot::Tolerance => Real(d.solver_tolerance),
            Slot::MaxStep => Real(d.solver_max_step),
            Slot::VehiclePath => ParamValue::String(String::new()),
        }
    }
}

/// The vehicle-file field path a model parameter overrides.
fn field_of(slot: Slot) -> Option<&'static str> {
    const P: [&str; 3] = ["thrust.profile.p[1]", "thrust.profile.p[2]", "thrust.profile.p[3]"];
    const A: [&str; 3] = ["thrust.profile.alpha[1]", "thrust.profile.alpha[2]", "thrust.profile.alpha[3]"];
    const BE: [&str; 3] = ["thrust.profile.beta[1]", "thrust.profile.beta[2]", "thrust.profile.beta[3]"];
    Some(match slot {
        Slot::ThrustT0 => "thrust.t0",
        Slot::P0 => "thrust.profile.p0",
        Slot::P(k) => P[k],
        Slot::Alpha(k) => A[k],
        Slot::Beta(k) => BE[k],
        Slot::WindCw => "wind.load.cw",
        Slot::WindArea => "wind.load.area",
        Slot::WindDensity => "wind.load.density",
        Slot::WindHeight => "wind.load.height",
        Slot::Stiffness => "contact.stiffness",
        Slot::Exponent => "contact.exponent",
        Slot::Damping => "contact.damping",
        Slot::Dmax => "contact.dmax",
        Slot::Radius => "contact.radius",
        Slot::MuStatic => "friction.mu_static",
        Slot::MuDynamic => "friction.mu_dynamic",
        Slot::VStiction => "friction.v_stiction",
        Slot::VFriction => "friction.v_friction",
        _ => return None,
    })
}

fn index(name: &str) -> Result<usize, ConfigError> {
    PARAMS.iter().position(|p| p.name == name).ok_or_else(|| ConfigError::UnknownName { name: name.into(), suggestion: suggest(name) })
}

/// The parameter name closest to `name` (case-insensitive edit distance), if reasonably close.
fn suggest(name: &str) -> Option<String> {
    let lower = name.to_ascii_lowercase();
    let (best, dist) = PARAMS.iter().map(|p| (p.name, edit_distance(&lower, &p.name.to_ascii_lowercase()))).min_by_key(|&(_, d)| d)?;
    (dist <= (name.chars().count() / 3).max(2)).then(|| best.to_string())
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Range check of one value (type already checked).
fn check(slot: Slot, v: &ParamValue) -> Result<(), String> {
    match *v {
        ParamValue::Integer(n) => {
            let (lo, hi) = match slot {
                Slot::Case => (0, 6),
                Slot::Modes => (0, 20),
                Slot::ThrustMode => (0, 2),
                _ => (i32::MIN, i32::MAX),
            };
            if n < lo || n > hi {
                return Err(format!("{n} is outside {lo}..={hi}"));
            }
            Ok(())
        }
        ParamValue::Real(x) => {
            if !x.is_finite() {
                return Err(format!("{x} is not finite"));
            }
            let positive = |what: &str| {
                if x > 0.0 {
                    Ok(())
                } else {
                    Err(format!("{x} must be positive ({what})"))
                }
            };
            let nonneg = || {
                if x >= 0.0 {
                    Ok(())
                } else {
                    Err(format!("{x} must not be negative"))
                }
            };
            match slot {
                Slot::InitPitch | Slot::InitRoll => {
                    if x.abs() < 90.0 {
                        Ok(())
                    } else {
                        Err(format!("{x} deg is not within (-90, 90)"))
                    }
                }
                Slot::Clearance | Slot::ThrustT0 | Slot::WindCw | Slot::WindArea | Slot::WindDensity => nonneg(),
                Slot::Damping | Slot::MuStatic | Slot::MuDynamic => nonneg(),
                Slot::Stiffness => positive("contact stiffness"),
                Slot::Dmax => positive("penetration depth"),
                Slot::Radius => positive("sphere radius"),
                Slot::VStiction | Slot::VFriction => positive("transition speed"),
                Slot::MaxStep => positive("step size"),
                Slot::Exponent => {
                    if x >= 1.0 {
                        Ok(())
                    } else {
                        Err(format!("{x} must be at least 1"))
                    }
                }
                Slot::Tolerance => {
                    let (lo, hi) = crate::TOLERANCE_RANGE;
                    if (lo..=hi).contains(&x) {
                        Ok(())
                    } else {
                        Err(format!("{x} is outside the usable range {lo:e}..{hi:e} (tighter tolerances cannot be integrated, looser ones give wrong loads)"))
                    }
                }
                _ => Ok(()),
            }
        }
        ParamValue::Boolean(_) => Ok(()),
        ParamValue::String(ref s) => {
            if s.contains('\0') {
                Err("contains a NUL character".into())
            } else {
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn res_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../resources")
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("touchdown-config-test-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A valid value of type `t` for parameter `info` that differs from its default.
    fn sample(info: &ParamInfo, t: ParamType) -> ParamValue {
        match t {
            ParamType::Real => {
                let d: f64 = info.default.parse().unwrap_or(0.0);
                ParamValue::Real(if d == 0.0 { 0.5 } else { 1.25 * d })
            }
            ParamType::Integer => ParamValue::Integer(1),
            ParamType::Boolean => ParamValue::Boolean(true),
            ParamType::String => ParamValue::String(String::new()),
        }
    }

    #[test]
    fn names_match_interface_md() {
        let names: Vec<&str> = Config::parameters().iter().map(|p| p.name).collect();
        let mut expected = vec!["case", "modes"];
        expected.extend(["init.vx", "init.vy", "init.vz", "init.yaw", "init.pitch", "init.roll", "init.wx", "init.wy", "init.wz", "init.clearance"]);
        expected.extend(["thrust.mode", "thrust.T0", "thrust.p0", "thrust.p[1]", "thrust.p[2]", "thrust.p[3]"]);
        expected.extend(["thrust.alpha[1]", "thrust.alpha[2]", "thrust.alpha[3]", "thrust.beta[1]", "thrust.beta[2]", "thrust.beta[3]"]);
        expected.extend(["wind.enable", "wind.Cw", "wind.area", "wind.density", "wind.height"]);
        expected.extend(["contact.stiffness", "contact.exponent", "contact.damping", "contact.dmax", "contact.radius"]);
        expected.extend(["contact.muStatic", "contact.muDynamic", "contact.vStiction", "contact.vFriction"]);
        expected.extend(["solver.tolerance", "solver.maxStep", "vehicle"]);
        assert_eq!(names, expected);
        // Every slot distinct.
        for (i, a) in PARAMS.iter().enumerate() {
            for b in &PARAMS[i + 1..] {
                assert_ne!(a.slot, b.slot, "{} / {}", a.name, b.name);
            }
        }
    }

    #[test]
    fn every_table_parameter_is_bound_but_the_fmu_level_ones() {
        for v in crate::vars::VARIABLES.iter().filter(|v| v.causality == crate::vars::Causality::Parameter) {
            assert_eq!(slot_of(v.name).is_none(), FMU_LEVEL_PARAMETERS.contains(&v.name), "{}", v.name);
        }
    }

    #[test]
    fn every_name_accepted_with_its_type_only() {
        let all = [ParamType::Real, ParamType::Integer, ParamType::Boolean, ParamType::String];
        for info in Config::parameters() {
            let mut c = Config::reference();
            let v = sample(info, info.param_type);
            c.set(info.name, v.clone()).unwrap_or_else(|e| panic!("{}: {e}", info.name));
            assert_eq!(c.get(info.name).unwrap(), v);
            assert!(c.is_set(info.name).unwrap());
            for t in all.iter().filter(|t| **t != info.param_type) {
                let before = c.get(info.name).unwrap();
                match c.set(info.name, sample(info, *t)) {
                    Err(ConfigError::WrongType { name, expected, given }) => {
                        assert_eq!((name.as_str(), expected, given), (info.name, info.param_type, *t));
                    }
                    other => panic!("{}: {other:?}", info.name),
                }
                assert_eq!(c.get(info.name).unwrap(), before);
            }
        }
    }

    #[test]
    fn defaults_text_matches_reference_values() {
        let r = Config::reference();
        for info in Config::parameters() {
            let mut c = Config::reference();
            c.set_from_str(info.name, info.default).unwrap_or_else(|e| panic!("{}: {e}", info.name));
            assert_eq!(c.get(info.name).unwrap(), r.get(info.name).unwrap(), "{}", info.name);
            assert!(!info.description.is_empty());
        }
        // And interface.md's defaults.
        let real = |n: &str| r.get(n).unwrap().as_real().unwrap();
        assert_eq!(real("init.vz"), -1.8);
        assert_eq!(real("thrust.T0"), 92020.0);
        assert_eq!(real("contact.stiffness"), 1e8);
        assert_eq!(real("wind.height"), 7.70);
        assert_eq!(r.get("modes").unwrap(), ParamValue::Integer(3));
        assert_eq!(r.get("wind.enable").unwrap(), ParamValue::Boolean(false));
        assert_eq!(r.get("vehicle").unwrap(), ParamValue::String(String::new()));
    }

    #[test]
    fn reference_resolves_to_run_params_default() {
        let s = Config::reference().resolve().unwrap();
        assert_eq!(s.run, RunParams::default());
        assert_eq!(s.vehicle, Vehicle::reference());
    }

    fn case_run(c: &Config) -> RunParams {
        c.resolve().unwrap().run
    }

    #[test]
    fn case_sets_defaults() {
        for n in 1..=6 {
            let mut c = Config::reference();
            c.set("case", ParamValue::Integer(n)).unwrap();
            let r = case_run(&c);
            let k = cases::case(n).unwrap();
            assert_eq!(r.case, n);
            assert_eq!(r.modes, k.modes);
            assert_eq!(r.init_v, k.init_v);
            assert_eq!((r.init_yaw_deg, r.init_pitch_deg, r.init_roll_deg), (k.yaw_deg, k.pitch_deg, k.roll_deg));
            assert_eq!(r.init_w_deg, k.init_w_deg);
            assert_eq!(r.thrust_mode, k.thrust_mode);
            assert_eq!(r.wind_enable, k.wind_enable);
            assert_eq!(r.thrust_t0, 92020.0);
            assert_eq!(c.get("modes").unwrap(), ParamValue::Integer(k.modes));
        }
        let mut c = Config::reference();
        c.set_from_str("case", "6").unwrap();
        let r = case_run(&c);
        assert_eq!(r.init_v, [-1.5, 0.0, -1.8]);
        assert_eq!(r.init_w_deg, [3.0, 4.0, 0.0]);
        assert_eq!(r.init_yaw_deg, 45.0);
        assert_eq!(r.thrust_mode, 1);
        assert!(r.wind_enable);
        c.set_from_str("case", "3").unwrap();
        assert_eq!(case_run(&c).init_v, [0.0, 0.0, -2.45]);
        assert_eq!(case_run(&c).modes, 3);
    }

    #[test]
    fn explicit_values_win_in_either_order() {
        let mut a = Config::reference();
        a.set("case", ParamValue::Integer(2)).unwrap();
        a.set("modes", ParamValue::Integer(3)).unwrap();
        a.set("init.vz", ParamValue::Real(-1.0)).unwrap();
        a.set("wind.enable", ParamValue::Boolean(true)).unwrap();
        let mut b = Config::reference();
        b.set_from_str("wind.enable", "true").unwrap();
        b.set_from_str("init.vz", "-1.0").unwrap();
        b.set_from_str("modes", "3").unwrap();
        b.set_from_str("case", "2").unwrap();
        let (ra, rb) = (case_run(&a), case_run(&b));
        assert_eq!(ra, rb);
        assert_eq!(ra.case, 2);
        assert_eq!(ra.modes, 3);
        assert_eq!(ra.init_v[2], -1.0);
        assert!(ra.wind_enable);
        // Switching the case later still keeps the explicit values, and changes the rest.
        b.set("case", ParamValue::Integer(6)).unwrap();
        let r = case_run(&b);
        assert_eq!((r.modes, r.init_v), (3, [-1.5, 0.0, -1.0]));
        assert_eq!(r.thrust_mode, 1);
        // An explicit value equal to the custom default still overrides the case.
        let mut c = Config::reference();
        c.set("thrust.mode", ParamValue::Integer(0)).unwrap();
        c.set("case", ParamValue::Integer(5)).unwrap();
        assert_eq!(case_run(&c).thrust_mode, 0);
        assert_eq!(case_run(&c).init_yaw_deg, 45.0);
    }

    #[test]
    fn model_overrides_apply_to_the_vehicle() {
        let mut c = Config::reference();
        c.set_from_str("contact.stiffness", "2e8").unwrap();
        c.set_from_str("contact.muStatic", "0.8").unwrap();
        c.set_from_str("thrust.T0", "90000").unwrap();
        c.set_from_str("thrust.beta[2]", "-20").unwrap();
        c.set_from_str("wind.Cw", "1.1").unwrap();
        let s = c.resolve().unwrap();
        assert_eq!(s.vehicle.contact.stiffness, 2e8);
        assert_eq!(s.vehicle.friction.mu_static, 0.8);
        assert_eq!(s.vehicle.thrust.t0, 90000.0);
        assert_eq!(s.run.thrust_t0, 90000.0);
        assert_eq!(s.vehicle.thrust.profile.beta, [-8.61, -20.0, -27.2]);
        assert_eq!(s.vehicle.wind.load.cw, 1.1);
        // Untouched values stay the vehicle's.
        assert_eq!(s.vehicle.contact.damping, 1e7);
        assert_eq!(s.vehicle.spring, Vehicle::reference().spring);
    }

    #[test]
    fn unknown_names_suggest() {
        let mut c = Config::reference();
        let e = c.set("contact.mustatic", ParamValue::Real(0.5)).unwrap_err();
        assert_eq!(e, ConfigError::UnknownName { name: "contact.mustatic".into(), suggestion: Some("contact.muStatic".into()) });
        assert!(e.to_string().contains("did you mean `contact.muStatic`"));
        match c.get("init.vzz") {
            Err(ConfigError::UnknownName { suggestion, .. }) => {
                assert_eq!(suggestion.as_deref(), Some("init.vz"))
            }
            other => panic!("{other:?}"),
        }
        match c.set_from_str("thrust.p[4]", "1") {
            Err(ConfigError::UnknownName { suggestion: Some(s), .. }) => assert!(s.starts_with("thrust.p["), "{s}"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(c.get("completely.unrelated.thing"), Err(ConfigError::UnknownName { suggestion: None, .. })));
    }

    #[test]
    fn bad_values_rejected_and_config_unchanged() {
        let cases: &[(&str, &str)] = &[
            ("contact.stiffness", "-1e8"),
            ("contact.stiffness", "0"),
            ("contact.stiffness", "nan"),
            ("init.vz", "inf"),
            ("init.vz", "-1.8x"),
            ("modes", "-1"),
            ("modes", "21"),
            ("modes", "3.5"),
            ("case", "7"),
            ("case", "-1"),
            ("thrust.mode", "3"),
            ("solver.tolerance", "0"),
            ("solver.tolerance", "-1e-6"),
            ("solver.tolerance", "1e-12"),
            ("solver.tolerance", "0.5"),
            ("solver.maxStep", "0"),
            ("contact.exponent", "0.9"),
            ("contact.dmax", "0"),
            ("contact.muDynamic", "-0.1"),
            ("init.clearance", "-0.01"),
            ("init.pitch", "90"),
            ("wind.enable", "maybe"),
            ("thrust.T0", "-5"),
        ];
        for (name, text) in cases {
            let mut c = Config::reference();
            c.set_from_str("case", "4").unwrap();
            let before = c.get(name).unwrap();
            match c.set_from_str(name, text) {
                Err(ConfigError::InvalidValue { name: n, reason }) => {
                    assert_eq!(n, *name);
                    assert!(!reason.is_empty());
                }
                other => panic!("{name}={text}: {other:?}"),
            }
            assert_eq!(c.get(name).unwrap(), before);
            assert_eq!(c.is_set(name).unwrap(), *name == "case");
        }
        // Typed set rejects NaN too.
        let mut c = Config::reference();
        assert!(matches!(c.set("init.wx", ParamValue::Real(f64::NAN)), Err(ConfigError::InvalidValue { .. })));
        assert!(!c.is_set("init.wx").unwrap());
    }

    #[test]
    fn cross_checks_at_resolve_name_the_parameter() {
        let mut c = Config::reference();
        c.set_from_str("contact.vFriction", "0.05").unwrap();
        match c.resolve() {
            Err(ConfigError::InvalidValue { name, reason }) => {
                assert_eq!(name, "contact.vFriction");
                assert!(reason.contains("exceed"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn round_trip_get_set() {
        let mut a = Config::reference();
        let values = [
            ("case", ParamValue::Integer(5)),
            ("modes", ParamValue::Integer(1)),
            ("init.vx", ParamValue::Real(0.1 + 0.2)),
            ("init.clearance", ParamValue::Real(0.05)),
            ("contact.damping", ParamValue::Real(1.234567890123e6)),
            ("wind.enable", ParamValue::Boolean(false)),
            ("vehicle", ParamValue::String("some dir/v.toml".into())),
        ];
        for (n, v) in &values {
            a.set(n, v.clone()).unwrap();
            assert_eq!(&a.get(n).unwrap(), v);
        }
        // Text round trip: get -> Display -> set_from_str gives the same value, for every name.
        let mut b = Config::reference();
        for info in Config::parameters() {
            let text = a.get(info.name).unwrap().to_string();
            b.set_from_str(info.name, &text).unwrap_or_else(|e| panic!("{}={text}: {e}", info.name));
        }
        for info in Config::parameters() {
            assert_eq!(a.get(info.name).unwrap(), b.get(info.name).unwrap(), "{}", info.name);
        }
    }

    #[test]
    fn vehicle_file_loading() {
        // From the resources file: equals the reference.
        let c = Config::from_vehicle_file(&res_dir().join("vehicle.toml")).unwrap();
        assert_eq!(c.base_vehicle(), &Vehicle::reference());
        // A missing file.
        match Config::from_vehicle_file(Path::new("/nonexistent/dir/vehicle.toml")) {
            Err(ConfigError::Vehicle { path, source: VehicleError::Io { .. } }) => assert!(path.contains("nonexistent")),
            other => panic!("{other:?}"),
        }
        // A `vehicle` path naming a file with other values, loaded at resolve, overrides on top.
        let d = scratch("vehicle");
        let text = touchdown_model::vehicle::REFERENCE_TOML.replacen("mu_static = 0.6", "mu_static = 0.7", 1).replacen("damping = 1.0e7", "damping = 2.0e7", 1);
        std::fs::create_dir_all(d.join("data")).unwrap();
        for f in ["spring_stiffness.csv", "spring_damping.csv"] {
            std::fs::copy(res_dir().join("data").join(f), d.join("data").join(f)).unwrap();
        }
        std::fs::write(d.join("v.toml"), &text).unwrap();
        let mut c = Config::reference();
        c.set("vehicle", ParamValue::String(d.join("v.toml").display().to_string())).unwrap();
        c.set("contact.damping", ParamValue::Real(3e6)).unwrap();
        let s = c.resolve().unwrap();
        assert_eq!(s.vehicle.friction.mu_static, 0.7);
        assert_eq!(s.vehicle.contact.damping, 3e6);
        // A vehicle file with an impossible inertia: the error names the file and the field.
        std::fs::write(d.join("bad.toml"), text.replacen("inertia = [65.8, 55.3, 10.5]", "inertia = [65.8, 55.3, 1.18]", 1)).unwrap();
        c.set("vehicle", ParamValue::String(d.join("bad.toml").display().to_string())).unwrap();
        match c.resolve() {
            Err(e @ ConfigError::Vehicle { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("bad.toml") && msg.contains("legs.aux.inertia"), "{msg}");
            }
            other => panic!("{other:?}"),
        }
        // A syntax error in it: line and column in the message.
        std::fs::write(d.join("syntax.toml"), "gravity = 9.81\n[cabin\n").unwrap();
        c.set("vehicle", ParamValue::String(d.join("syntax.toml").display().to_string())).unwrap();
        match c.resolve() {
            Err(ConfigError::Vehicle { source: VehicleError::Toml { line: Some(2), column: Some(_), .. }, .. }) => {}
            other => panic!("{other:?}"),
        }
        // Empty path: back to the base vehicle.
        c.set("vehicle", ParamValue::String(String::new())).unwrap();
        assert_eq!(c.resolve().unwrap().vehicle.contact.damping, 3e6);
        assert_eq!(c.resolve().unwrap().vehicle.friction.mu_static, 0.6);
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn edit_distance_values() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
    }

    /// (Moved from the model crate, which cannot see `RunParams`: case 0 is `RunParams`'s default.)
    #[test]
    fn custom_matches_run_params_default() {
        let r = RunParams::default();
        let c = cases::case(0).unwrap();
        assert_eq!(c.modes, r.modes);
        assert_eq!(c.init_v, r.init_v);
        assert_eq!([c.yaw_deg, c.pitch_deg, c.roll_deg], [r.init_yaw_deg, r.init_pitch_deg, r.init_roll_deg]);
        assert_eq!(c.init_w_deg, r.init_w_deg);
        assert_eq!(c.thrust_mode, r.thrust_mode);
        assert_eq!(c.wind_enable, r.wind_enable);
    }
}
