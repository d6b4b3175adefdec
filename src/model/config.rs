//! SHIM (written by the FMI helper so the FMI layer compiles; replaced by the vehicle helper's real
//! `Config` on merge). It has exactly the final API: parameters by their interface.md names, the
//! `case` defaults with explicit settings taking precedence, resolution into a [`Setup`].
use std::collections::BTreeMap;
use std::path::Path;

use crate::model::vehicle::Vehicle;
use crate::sim::RunParams;

/// A resolved setup: the vehicle (with parameter overrides applied) and the run parameters
/// (with the case's defaults applied).
#[derive(Clone, Debug)]
pub struct Setup {
    pub vehicle: Vehicle,
    pub run: RunParams,
}

/// The value of one parameter, by FMI type.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A Real parameter, in the unit of interface.md.
    Real(f64),
    /// An Integer parameter.
    Integer(i32),
    /// A Boolean parameter.
    Boolean(bool),
    /// A String parameter.
    String(String),
}

/// Errors of the parameter set; each names the parameter.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// No parameter of that name.
    #[error("unknown parameter `{0}`")]
    Unknown(String),
    /// Wrong type or unusable value.
    #[error("invalid value for parameter `{name}`: {reason}")]
    Invalid { name: String, reason: String },
    /// The vehicle file could not be read or parsed.
    #[error("vehicle file `{path}`: {reason}")]
    File { path: String, reason: String },
}

/// The parameter set of a run: reference values, a vehicle file's values, explicit settings.
#[derive(Clone, Debug)]
pub struct Config {
    values: BTreeMap<String, ParamValue>,
    explicit: std::collections::BTreeSet<String>,
}

fn defaults() -> BTreeMap<String, ParamValue> {
    use ParamValue::*;
    let mut m = BTreeMap::new();
    let mut r = |n: &str, v: f64| {
        m.insert(n.to_string(), Real(v));
    };
    for (n, v) in [
        ("init.vx", 0.0),
        ("init.vy", 0.0),
        ("init.vz", -1.8),
        ("init.yaw", 0.0),
        ("init.pitch", 0.0),
        ("init.roll", 0.0),
        ("init.wx", 0.0),
        ("init.wy", 0.0),
        ("init.wz", 0.0),
        ("init.clearance", 0.0),
        ("thrust.T0", 92020.0),
        ("thrust.p0", 0.5),
        ("thrust.p[1]", -0.25),
        ("thrust.p[2]", -0.15),
        ("thrust.p[3]", -0.10),
        ("thrust.alpha[1]", 28.7),
        ("thrust.alpha[2]", 24.5),
        ("thrust.alpha[3]", 17.0),
        ("thrust.beta[1]", -8.61),
        ("thrust.beta[2]", -22.05),
        ("thrust.beta[3]", -27.2),
        ("wind.Cw", 0.9),
        ("wind.area", 45.3),
        ("wind.density", 1.29),
        ("wind.height", 7.70),
        ("contact.stiffness", 1e8),
        ("contact.exponent", 2.0),
        ("contact.damping", 1e7),
        ("contact.dmax", 1e-4),
        ("contact.radius", 0.2),
        ("contact.muStatic", 0.6),
        ("contact.muDynamic", 0.4),
        ("contact.vStiction", 0.1),
        ("contact.vFriction", 1.0),
        ("solver.tolerance", 1e-6),
        ("solver.maxStep", 1e-2),
    ] {
        r(n, v);
    }
    m.insert("case".into(), Integer(0));
    m.insert("modes".into(), Integer(3));
    m.insert("thrust.mode".into(), Integer(0));
    m.insert("wind.enable".into(), Boolean(false));
    m.insert("vehicle".into(), String(std::string::String::new()));
    m
}

impl Config {
    /// The reference vehicle of vehicle.md with interface.md's defaults.
    pub fn reference() -> Config {
        Config { values: defaults(), explicit: Default::default() }
    }

    /// Read a vehicle description file (the FMU's `resources/vehicle.toml`).
    pub fn from_vehicle_file(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        text.parse::<toml::Table>().map_err(|e| ConfigError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Ok(Config::reference())
    }

    /// Set a parameter by its interface.md name; it then keeps this value whatever `case` says.
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<(), ConfigError> {
        let slot = self.values.get(name).ok_or_else(|| ConfigError::Unknown(name.into()))?;
        if std::mem::discriminant(slot) != std::mem::discriminant(&value) {
            return Err(ConfigError::Invalid { name: name.into(), reason: "wrong type".into() });
        }
        match &value {
            ParamValue::Real(v) if !v.is_finite() => {
                return Err(ConfigError::Invalid { name: name.into(), reason: "not finite".into() })
            }
            ParamValue::Integer(v) if name == "case" && !(0..=6).contains(v) => {
                return Err(ConfigError::Invalid { name: name.into(), reason: "must be 0..6".into() })
            }
            ParamValue::Integer(v) if name == "modes" && *v < 0 => {
                return Err(ConfigError::Invalid { name: name.into(), reason: "must be >= 0".into() })
            }
            ParamValue::Integer(v) if name == "thrust.mode" && !(0..=2).contains(v) => {
                return Err(ConfigError::Invalid { name: name.into(), reason: "must be 0, 1 or 2".into() })
            }
            _ => {}
        }
        self.values.insert(name.into(), value);
        self.explicit.insert(name.into());
        Ok(())
    }

    /// Set a parameter from text (parsed by the parameter's type).
    pub fn set_from_str(&mut self, name: &str, text: &str) -> Result<(), ConfigError> {
        let bad = |r: &str| ConfigError::Invalid { name: name.into(), reason: r.into() };
        let v = match self.values.get(name).ok_or_else(|| ConfigError::Unknown(name.into()))? {
            ParamValue::Real(_) => ParamValue::Real(text.trim().parse().map_err(|_| bad("not a number"))?),
            ParamValue::Integer(_) => ParamValue::Integer(text.trim().parse().map_err(|_| bad("not an integer"))?),
            ParamValue::Boolean(_) => ParamValue::Boolean(text.trim().parse().map_err(|_| bad("not a boolean"))?),
            ParamValue::String(_) => ParamValue::String(text.into()),
        };
        self.set(name, v)
    }

    /// The effective value of a parameter (the case's default where not set explicitly).
    pub fn get(&self, name: &str) -> Result<ParamValue, ConfigError> {
        let v = self.values.get(name).cloned().ok_or_else(|| ConfigError::Unknown(name.into()))?;
        if self.explicit.contains(name) {
            return Ok(v);
        }
        let r = self.resolve()?.run;
        Ok(match name {
            "modes" => ParamValue::Integer(r.modes),
            "init.vx" => ParamValue::Real(r.init_v[0]),
            "init.vz" => ParamValue::Real(r.init_v[2]),
            "init.yaw" => ParamValue::Real(r.init_yaw_deg),
            "init.pitch" => ParamValue::Real(r.init_pitch_deg),
            "init.wx" => ParamValue::Real(r.init_w_deg[0]),
            "init.wy" => ParamValue::Real(r.init_w_deg[1]),
            "thrust.mode" => ParamValue::Integer(r.thrust_mode),
            "wind.enable" => ParamValue::Boolean(r.wind_enable),
            _ => v,
        })
    }

    /// Apply the case and build the setup.
    pub fn resolve(&self) -> Result<Setup, ConfigError> {
        let r = |n: &str| match self.values.get(n) {
            Some(ParamValue::Real(v)) => *v,
            _ => f64::NAN,
        };
        let i = |n: &str| match self.values.get(n) {
            Some(ParamValue::Integer(v)) => *v,
            _ => 0,
        };
        let mut run = RunParams {
            case: i("case"),
            modes: i("modes"),
            init_v: [r("init.vx"), r("init.vy"), r("init.vz")],
            init_yaw_deg: r("init.yaw"),
            init_pitch_deg: r("init.pitch"),
            init_roll_deg: r("init.roll"),
            init_w_deg: [r("init.wx"), r("init.wy"), r("init.wz")],
            init_clearance: r("init.clearance"),
            thrust_mode: i("thrust.mode"),
            thrust_t0: r("thrust.T0"),
            wind_enable: matches!(self.values.get("wind.enable"), Some(ParamValue::Boolean(true))),
            solver_tolerance: r("solver.tolerance"),
            solver_max_step: r("solver.maxStep"),
        };
        let ex = |n: &str| self.explicit.contains(n);
        if run.case > 0 {
            let c = run.case;
            if !ex("modes") {
                run.modes = [0, 5, 3, 3, 3, 3][(c - 1) as usize];
            }
            if !ex("init.vz") {
                run.init_v[2] = if c == 3 { -2.45 } else { -1.8 };
            }
            if !ex("init.vx") && c >= 4 {
                run.init_v[0] = -1.5;
            }
            if !ex("init.pitch") && c >= 4 {
                run.init_pitch_deg = 4.0;
            }
            if !ex("init.yaw") && c >= 5 {
                run.init_yaw_deg = 45.0;
            }
            if !ex("init.wy") && c >= 4 {
                run.init_w_deg[1] = 4.0;
            }
            if !ex("init.wx") && c == 6 {
                run.init_w_deg[0] = 3.0;
            }
            if !ex("thrust.mode") && c >= 5 {
                run.thrust_mode = 1;
            }
            if !ex("wind.enable") && c >= 4 {
                run.wind_enable = true;
            }
        }
        Ok(Setup { vehicle: Vehicle::default(), run })
    }
}
