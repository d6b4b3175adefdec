//! Plan variable names and what they set: an FMU parameter (interface.md, through `Config`), an
//! input's start value (`Inputs`), the thrust cut-off time, or a vehicle-file key.
//!
//! The mapping from input names to `Inputs` fields is here, in [`set_input`], and nowhere else.
//! Vehicle-file keys are set at the TOML level: the base vehicle is written as TOML
//! (`Vehicle::to_toml_string`), the dotted key replaced, and the text read back with
//! `Vehicle::from_toml_str`, which validates it (errors name the key).
use touchdown_model::vehicle::Vehicle;
use touchdown_sim::config::{Config, ParamType};
use touchdown_sim::Inputs;

/// What a plan variable sets.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// An FMU parameter by its interface.md name.
    Param(&'static str, ParamType),
    /// An FMU input's start value (held for the whole landing).
    Input(&'static str),
    /// `thrust.cutoffTime`: thrust mode 2 with `thrust.command` (default: the vehicle's
    /// `thrust.T0`) until this time, then the cut-off and the aftereffect.
    CutoffTime,
    /// `vehicle.<key>`: a number in the vehicle file (dotted path, array elements as `key[i]`,
    /// 1-based).
    VehicleKey(String),
    /// `vehicle.spring.stiffness.scale` / `vehicle.spring.damping.scale`: every force of that
    /// spring table multiplied by the value.
    SpringScale(SpringTable),
}

/// A spring table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpringTable {
    Stiffness,
    Damping,
}

/// The FMU inputs a plan can set (interface.md, *Inputs*; `thrust.cutoff` is driven by
/// `thrust.cutoffTime`).
pub const INPUTS: [&str; 15] = [
    "thrust.command",
    "deck.x",
    "deck.y",
    "deck.z",
    "deck.roll",
    "deck.pitch",
    "deck.yaw",
    "deck.vx",
    "deck.vy",
    "deck.vz",
    "deck.wx",
    "deck.wy",
    "deck.wz",
    "wind.speed",
    "wind.direction",
];

/// The cut-off time variable.
pub const CUTOFF_TIME: &str = "thrust.cutoffTime";

/// Set input `name` (one of [`INPUTS`]) in `i`.
pub fn set_input(i: &mut Inputs, name: &str, v: f64) {
    match name {
        "thrust.command" => i.thrust_command = v,
        "deck.x" => i.deck_pos[0] = v,
        "deck.y" => i.deck_pos[1] = v,
        "deck.z" => i.deck_pos[2] = v,
        "deck.roll" => i.deck_rpy[0] = v,
        "deck.pitch" => i.deck_rpy[1] = v,
        "deck.yaw" => i.deck_rpy[2] = v,
        "deck.vx" => i.deck_vel[0] = v,
        "deck.vy" => i.deck_vel[1] = v,
        "deck.vz" => i.deck_vel[2] = v,
        "deck.wx" => i.deck_omega[0] = v,
        "deck.wy" => i.deck_omega[1] = v,
        "deck.wz" => i.deck_omega[2] = v,
        "wind.speed" => i.wind_speed = v,
        "wind.direction" => i.wind_direction_deg = v,
        _ => {}
    }
}

/// What `name` sets; the error names it and lists the kinds of names.
pub fn target(name: &str) -> Result<Target, String> {
    if let Some(key) = name.strip_prefix("vehicle.") {
        return Ok(match key {
            "spring.stiffness.scale" => Target::SpringScale(SpringTable::Stiffness),
            "spring.damping.scale" => Target::SpringScale(SpringTable::Damping),
            _ => {
                check_vehicle_key(&Vehicle::reference(), key)?;
                Target::VehicleKey(key.to_string())
            }
        });
    }
    if name == CUTOFF_TIME {
        return Ok(Target::CutoffTime);
    }
    if let Some(&n) = INPUTS.iter().find(|&&n| n == name) {
        return Ok(Target::Input(n));
    }
    match Config::info(name) {
        Ok(info) if info.param_type == ParamType::String => {
            Err(format!("`{name}`: a String parameter cannot be varied (name the base vehicle in [model] vehicle)"))
        }
        Ok(info) => Ok(Target::Param(info.name, info.param_type)),
        Err(e) => Err(format!(
            "`{name}`: {e}; a plan variable is an FMU parameter (`touchdown params`), an input ({}), `{CUTOFF_TIME}`, or a vehicle-file key `vehicle.<key>` (docs/vehicle-file.md, e.g. `vehicle.legs.aux.mass`, `vehicle.spring.stiffness.scale`)",
            INPUTS.join(", ")
        )),
    }
}

/// The text `Config::set_from_str` reads for value `v` of a parameter of type `t`.
pub fn param_text(name: &str, t: ParamType, v: f64) -> Result<String, String> {
    match t {
        ParamType::Real => Ok(format!("{v:?}")),
        ParamType::Integer => {
            if v.fract() == 0.0 && v.abs() <= i32::MAX as f64 {
                Ok(format!("{}", v as i32))
            } else {
                Err(format!("`{name}` is an Integer parameter, {v} is not a whole number"))
            }
        }
        ParamType::Boolean => match v {
            0.0 => Ok("false".into()),
            1.0 => Ok("true".into()),
            _ => Err(format!("`{name}` is a Boolean parameter: use true/false (or 1/0), not {v}")),
        },
        ParamType::String => Err(format!("`{name}` is a String parameter")),
    }
}

/// Split `a.b[2].c` into steps (`Key("a")`, `Key("b")`, `Index(1)`, `Key("c")`).
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn steps(key: &str) -> Result<Vec<Step<'_>>, String> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (k, rest) = match part.find('[') {
            Some(p) => (&part[..p], &part[p..]),
            None => (part, ""),
        };
        if k.is_empty() {
            return Err(format!("`vehicle.{key}`: empty key segment"));
        }
        out.push(Step::Key(k));
        let mut r = rest;
        while !r.is_empty() {
            let close = r.find(']').ok_or_else(|| format!("`vehicle.{key}`: unclosed `[`"))?;
            let i: usize = r[1..close].parse().map_err(|_| format!("`vehicle.{key}`: `{}` is not an index (1-based)", &r[1..close]))?;
            if i == 0 {
                return Err(format!("`vehicle.{key}`: indices are 1-based"));
            }
            out.push(Step::Index(i - 1));
            r = &r[close + 1..];
            if !r.is_empty() && !r.starts_with('[') {
                return Err(format!("`vehicle.{key}`: unexpected `{r}`"));
            }
        }
    }
    Ok(out)
}

/// The number at `key` in `doc`, mutable; errors name the key and what is there instead.
fn number_at<'a>(doc: &'a mut toml::Table, key: &str) -> Result<&'a mut toml::Value, String> {
    let st = steps(key)?;
    let Some(Step::Key(first)) = st.first() else { return Err(format!("`vehicle.{key}`: starts with an index")) };
    let mut path = first.to_string();
    if !doc.contains_key(*first) {
        let keys = doc.keys().cloned().collect::<Vec<_>>().join(", ");
        return Err(format!("`vehicle.{key}`: the vehicle file has no key `{first}` (top-level keys: {keys})"));
    }
    let mut cur: &'a mut toml::Value = doc.get_mut(*first).ok_or("unreachable")?;
    for s in &st[1..] {
        cur = match (s, cur) {
            (Step::Key(k), toml::Value::Table(t)) => {
                if !t.contains_key(*k) {
                    let keys = t.keys().cloned().collect::<Vec<_>>().join(", ");
                    return Err(format!("`vehicle.{key}`: the vehicle file has no key `{path}.{k}` (keys of `{path}`: {keys})"));
                }
                path = format!("{path}.{k}");
                t.get_mut(*k).ok_or("unreachable")?
            }
            (Step::Index(i), toml::Value::Array(a)) => {
                let n = a.len();
                path = format!("{path}[{}]", i + 1);
                a.get_mut(*i).ok_or_else(|| format!("`vehicle.{key}`: `{path}` is past the end (the array has {n} elements)"))?
            }
            (_, other) => return Err(format!("`vehicle.{key}`: `{path}` is a {}, not what the key continues into", other.type_str())),
        };
    }
    match cur {
        v @ (toml::Value::Float(_) | toml::Value::Integer(_)) => Ok(v),
        other => Err(format!("`vehicle.{key}` is a {} in the vehicle file, not a number (a table or array needs a deeper key, e.g. `[1]`)", other.type_str())),
    }
}

fn vehicle_doc(v: &Vehicle) -> Result<toml::Table, String> {
    v.to_toml_string().parse::<toml::Table>().map_err(|e| format!("the vehicle's own TOML does not parse: {e}"))
}

/// Check that `key` names a number in the vehicle file.
pub fn check_vehicle_key(v: &Vehicle, key: &str) -> Result<(), String> {
    let mut doc = vehicle_doc(v)?;
    number_at(&mut doc, key).map(|_| ())
}

/// `base` with the vehicle-file numbers `sets` (key, value) and spring-table scales replaced,
/// validated. Errors name the key.
pub fn override_vehicle(base: &Vehicle, sets: &[(&str, f64)], scales: &[(SpringTable, f64)]) -> Result<Vehicle, String> {
    let mut v = if sets.is_empty() {
        base.clone()
    } else {
        let mut doc = vehicle_doc(base)?;
        for (key, val) in sets {
            *number_at(&mut doc, key)? = toml::Value::Float(*val);
        }
        let names = sets.iter().map(|(k, x)| format!("vehicle.{k} = {x}")).collect::<Vec<_>>().join(", ");
        Vehicle::from_toml_str(&doc.to_string(), None).map_err(|e| format!("{names}: {e}"))?
    };
    for (t, s) in scales {
        let (name, table) = match t {
            SpringTable::Stiffness => ("vehicle.spring.stiffness.scale", &mut v.spring.stiffness),
            SpringTable::Damping => ("vehicle.spring.damping.scale", &mut v.spring.damping),
        };
        if !(s.is_finite() && *s > 0.0) {
            return Err(format!("`{name}` = {s}: a table scale must be > 0"));
        }
        for y in table.y.iter_mut() {
            *y *= s;
        }
        v.validate().map_err(|e| format!("`{name}` = {s}: {e}"))?;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve_to_their_kind() {
        assert_eq!(target("init.vz").unwrap(), Target::Param("init.vz", ParamType::Real));
        assert_eq!(target("deck.pitch").unwrap(), Target::Input("deck.pitch"));
        assert_eq!(target("thrust.cutoffTime").unwrap(), Target::CutoffTime);
        assert_eq!(target("vehicle.legs.aux.mass").unwrap(), Target::VehicleKey("legs.aux.mass".into()));
        assert_eq!(target("vehicle.geometry.c[1]").unwrap(), Target::VehicleKey("geometry.c[1]".into()));
        assert_eq!(target("vehicle.spring.damping.scale").unwrap(), Target::SpringScale(SpringTable::Damping));
        let e = target("init.vzz").unwrap_err();
        assert!(e.contains("init.vzz") && e.contains("init.vz"), "{e}");
        let e = target("vehicle.legs.aux.mas").unwrap_err();
        assert!(e.contains("legs.aux.mas") && e.contains("mass"), "{e}");
        let e = target("vehicle.legs.aux").unwrap_err();
        assert!(e.contains("not a number"), "{e}");
        let e = target("vehicle.geometry.c[4]").unwrap_err();
        assert!(e.contains("past the end"), "{e}");
        assert!(target("vehicle").is_err());
    }

    #[test]
    fn every_input_name_sets_its_own_field() {
        // The same value through each name: results differ from the default and from each other,
        // so no two names share a field and none is ignored.
        let set: Vec<Inputs> = INPUTS
            .iter()
            .map(|n| {
                let mut i = Inputs::default();
                set_input(&mut i, n, 0.125);
                i
            })
            .collect();
        for (a, ia) in set.iter().enumerate() {
            assert_ne!(*ia, Inputs::default(), "{}", INPUTS[a]);
            for ib in &set[a + 1..] {
                assert_ne!(ia, ib, "{}", INPUTS[a]);
            }
        }
    }

    #[test]
    fn vehicle_overrides_change_only_their_key() {
        let base = Vehicle::reference();
        let v = override_vehicle(&base, &[("legs.aux.mass", 200.0), ("geometry.c[1]", 3.5)], &[]).unwrap();
        assert_eq!(v.legs.aux.mass, 200.0);
        assert_eq!(v.geometry.c[0], 3.5);
        let mut expect = base.clone();
        expect.legs.aux.mass = 200.0;
        expect.geometry.c[0] = 3.5;
        assert_eq!(v, expect);
        let s = override_vehicle(&base, &[], &[(SpringTable::Stiffness, 1.5)]).unwrap();
        for (a, b) in s.spring.stiffness.y.iter().zip(&base.spring.stiffness.y) {
            assert_eq!(*a, b * 1.5);
        }
        assert_eq!(s.spring.damping, base.spring.damping);
        let e = override_vehicle(&base, &[("legs.aux.mass", -1.0)], &[]).unwrap_err();
        assert!(e.contains("legs.aux.mass"), "{e}");
    }
}
