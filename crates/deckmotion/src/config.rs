//! The parameters by their variable-table names (crates/deckmotion/variables.toml), for the FMU
//! wrapper and the command line: set and get by name, then [`DeckConfig::resolve`] reads the files
//! the string parameters name and gives the [`DeckParams`].
use std::path::Path;

use crate::rao::{Barge, RaoSource};
use crate::spectrum::{SpectrumKind, Spreading};
use crate::{file, DeckError, DeckParams, Source, DEFAULT_BARGE};

/// A parameter's value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Integer(i32),
    String(String),
}

/// Every parameter as set by name (defaults: the table's start values).
#[derive(Clone, Debug, PartialEq)]
pub struct DeckConfig {
    pub mode: i32,
    pub spectrum: i32,
    pub hs: f64,
    pub tp: f64,
    pub gamma: f64,
    pub heading: f64,
    pub spreading: i32,
    pub spreading_exponent: f64,
    pub frequencies: i32,
    pub directions: i32,
    pub omega_min: f64,
    pub omega_max: f64,
    pub seed: i32,
    pub speed: f64,
    pub rao_file: String,
    pub barge: Barge,
    pub lever: [f64; 3],
    pub ramp: f64,
    pub time_offset: f64,
    pub replay_file: String,
}

impl Default for DeckConfig {
    fn default() -> Self {
        let p = DeckParams::default();
        DeckConfig {
            mode: 0,
            spectrum: 0,
            hs: p.hs,
            tp: p.tp,
            gamma: p.gamma,
            heading: p.heading_deg,
            spreading: 2,
            spreading_exponent: 4.0,
            frequencies: p.n_freq as i32,
            directions: p.n_dir as i32,
            omega_min: p.omega_min,
            omega_max: p.omega_max,
            seed: p.seed as i32,
            speed: p.speed,
            rao_file: String::new(),
            barge: DEFAULT_BARGE,
            lever: p.lever,
            ramp: p.ramp,
            time_offset: p.time_offset,
            replay_file: String::new(),
        }
    }
}

fn unknown(name: &str) -> DeckError {
    DeckError::param(name, "no such parameter (see crates/deckmotion/variables.toml)")
}

impl DeckConfig {
    fn real_slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "sea.Hs" => &mut self.hs,
            "sea.Tp" => &mut self.tp,
            "sea.gamma" => &mut self.gamma,
            "sea.heading" => &mut self.heading,
            "sea.spreadingExponent" => &mut self.spreading_exponent,
            "sea.omegaMin" => &mut self.omega_min,
            "sea.omegaMax" => &mut self.omega_max,
            "ship.speed" => &mut self.speed,
            "barge.length" => &mut self.barge.length,
            "barge.beam" => &mut self.barge.beam,
            "barge.draft" => &mut self.barge.draft,
            "barge.KG" => &mut self.barge.kg,
            "lever.x" => &mut self.lever[0],
            "lever.y" => &mut self.lever[1],
            "lever.z" => &mut self.lever[2],
            "ramp" => &mut self.ramp,
            "time.offset" => &mut self.time_offset,
            _ => return None,
        })
    }
    fn int_slot(&mut self, name: &str) -> Option<&mut i32> {
        Some(match name {
            "mode" => &mut self.mode,
            "sea.spectrum" => &mut self.spectrum,
            "sea.spreading" => &mut self.spreading,
            "sea.frequencies" => &mut self.frequencies,
            "sea.directions" => &mut self.directions,
            "seed" => &mut self.seed,
            _ => return None,
        })
    }
    fn string_slot(&mut self, name: &str) -> Option<&mut String> {
        Some(match name {
            "ship.rao" => &mut self.rao_file,
            "replay.file" => &mut self.replay_file,
            _ => return None,
        })
    }

    /// Set the parameter `name` (its type must match the table's).
    pub fn set(&mut self, name: &str, v: ParamValue) -> Result<(), DeckError> {
        let ty = match &v {
            ParamValue::Real(_) => "Real",
            ParamValue::Integer(_) => "Integer",
            ParamValue::String(_) => "String",
        };
        let err = self.type_error(name, ty);
        match v {
            ParamValue::Real(x) => *self.real_slot(name).ok_or(err)? = x,
            ParamValue::Integer(x) => *self.int_slot(name).ok_or(err)? = x,
            ParamValue::String(x) => *self.string_slot(name).ok_or(err)? = x,
        }
        Ok(())
    }

    fn type_error(&self, name: &str, ty: &str) -> DeckError {
        match crate::vars::find_by_name(name) {
            Some(v) => DeckError::param(name, format!("is {:?}, not {ty}", v.ty)),
            None => unknown(name),
        }
    }

    /// Set `name` from text (`name=value` on a command line), parsed by the parameter's type.
    pub fn set_from_str(&mut self, name: &str, text: &str) -> Result<(), DeckError> {
        let v = crate::vars::find_by_name(name).filter(|v| v.causality == crate::vars::Causality::Parameter).ok_or_else(|| unknown(name))?;
        let val = match v.ty {
            crate::vars::VarType::Real => ParamValue::Real(text.trim().parse().map_err(|_| DeckError::param(name, format!("`{text}` is not a number")))?),
            crate::vars::VarType::Integer => {
                ParamValue::Integer(text.trim().parse().map_err(|_| DeckError::param(name, format!("`{text}` is not an integer")))?)
            }
            _ => ParamValue::String(text.to_string()),
        };
        self.set(name, val)
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Result<ParamValue, DeckError> {
        let mut c = self.clone();
        if let Some(x) = c.real_slot(name) {
            return Ok(ParamValue::Real(*x));
        }
        if let Some(x) = c.int_slot(name) {
            return Ok(ParamValue::Integer(*x));
        }
        if let Some(x) = c.string_slot(name) {
            return Ok(ParamValue::String(x.clone()));
        }
        Err(unknown(name))
    }

    /// The parameters, with the files read (relative paths against `base`).
    pub fn resolve(&self, base: &Path) -> Result<DeckParams, DeckError> {
        let source = match self.mode {
            0 => Source::Waves,
            1 => {
                if self.replay_file.is_empty() {
                    return Err(DeckError::param("replay.file", "mode = 1 (replay) needs a record file"));
                }
                Source::Replay(file::read_replay(&base.join(&self.replay_file))?)
            }
            m => return Err(DeckError::param("mode", format!("must be 0 (waves) or 1 (replay), got {m}"))),
        };
        let spectrum = match self.spectrum {
            0 => SpectrumKind::Jonswap,
            1 => SpectrumKind::PiersonMoskowitz,
            s => return Err(DeckError::param("sea.spectrum", format!("must be 0 (JONSWAP) or 1 (Pierson-Moskowitz), got {s}"))),
        };
        let spreading = match self.spreading {
            0 => Spreading::None,
            1 => Spreading::Cos2s(self.spreading_exponent),
            2 => Spreading::CosN(self.spreading_exponent),
            s => return Err(DeckError::param("sea.spreading", format!("must be 0 (none), 1 (cos-2s) or 2 (cos^n), got {s}"))),
        };
        let count = |n: &str, v: i32| usize::try_from(v).map_err(|_| DeckError::param(n, format!("must be >= 0, got {v}")));
        let seed = u64::try_from(self.seed).map_err(|_| DeckError::param("seed", format!("must be >= 0, got {}", self.seed)))?;
        let rao = if self.rao_file.is_empty() { RaoSource::Barge(self.barge) } else { RaoSource::Table(file::read_rao(&base.join(&self.rao_file))?) };
        let p = DeckParams {
            source,
            spectrum,
            hs: self.hs,
            tp: self.tp,
            gamma: self.gamma,
            heading_deg: self.heading,
            spreading,
            n_freq: count("sea.frequencies", self.frequencies)?,
            n_dir: count("sea.directions", self.directions)?,
            omega_min: self.omega_min,
            omega_max: self.omega_max,
            seed,
            speed: self.speed,
            rao,
            lever: self.lever,
            ramp: self.ramp,
            time_offset: self.time_offset,
        };
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vars::{Causality, VarType, VARIABLES};

    #[test]
    fn every_parameter_of_the_table_has_a_slot_and_its_start_value() {
        let c = DeckConfig::default();
        let mut n = 0;
        for v in VARIABLES.iter().filter(|v| v.causality == Causality::Parameter) {
            let s = v.start.unwrap();
            let got = c.get(v.name).unwrap_or_else(|e| panic!("{e}"));
            match (v.ty, got) {
                (VarType::Real, ParamValue::Real(x)) => {
                    assert_eq!(x, s.parse::<f64>().unwrap(), "{}", v.name)
                }
                (VarType::Integer, ParamValue::Integer(x)) => {
                    assert_eq!(x, s.parse::<i32>().unwrap(), "{}", v.name)
                }
                (VarType::String, ParamValue::String(x)) => assert_eq!(x, s, "{}", v.name),
                (t, g) => panic!("{}: table {t:?}, config {g:?}", v.name),
            }
            n += 1;
        }
        assert_eq!(n, 25);
        // and the defaults resolve to DeckParams::default()
        assert_eq!(c.resolve(Path::new(".")).unwrap(), DeckParams::default());
    }

    #[test]
    fn outputs_dispatch_onto_the_sample_fields() {
        let mut s = crate::DeckSample::default();
        s.vel[2] = 1.5;
        s.alpha[0] = -2.0;
        assert_eq!(crate::vars::get_real_output(&s, crate::vars::vr::DECK_VZ), Some(1.5));
        assert_eq!(crate::vars::get_real_output(&s, crate::vars::vr::DECK_ALPHAX), Some(-2.0));
        assert!(crate::vars::MODEL_DESCRIPTION.contains("name=\"deck.wz\""));
    }

    #[test]
    fn bad_settings_name_the_parameter() {
        let mut c = DeckConfig::default();
        let e = c.set_from_str("sea.Hz", "2").unwrap_err().to_string();
        assert!(e.contains("sea.Hz") && e.contains("no such parameter"), "{e}");
        let e = c.set("sea.Hs", ParamValue::Integer(2)).unwrap_err().to_string();
        assert!(e.contains("sea.Hs") && e.contains("Real"), "{e}");
        c.set_from_str("sea.spreading", "7").unwrap();
        let e = c.resolve(Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("sea.spreading") && e.contains("got 7"), "{e}");
        let mut c = DeckConfig::default();
        c.set_from_str("mode", "1").unwrap();
        let e = c.resolve(Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("replay.file"), "{e}");
        c.set_from_str("replay.file", "/nonexistent/deck.csv").unwrap();
        let e = c.resolve(Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/deck.csv"), "{e}");
    }
}
