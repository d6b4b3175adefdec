//! FMU-level state: the parameter settings of an instance, a saved FMU state, and the versioned,
//! pointer-free, checked byte format of a serialized FMU state. No unsafe here.
use touchdown_sim::config::{Config, ConfigError, ParamValue};
use touchdown_sim::{Inputs, SimState};
use crate::vars::{self, Causality, VarType, VARIABLES};

/// A parameter value set explicitly by the importer (FMI level; converted to [`ParamValue`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    /// Real.
    Real(f64),
    /// Integer.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

impl Val {
    pub(crate) fn to_param(&self) -> ParamValue {
        match self {
            Val::Real(v) => ParamValue::Real(*v),
            Val::Integer(v) => ParamValue::Integer(*v),
            Val::Boolean(v) => ParamValue::Boolean(*v),
            Val::String(v) => ParamValue::String(v.clone()),
        }
    }
}

/// Everything that determines an instance's `Config`: the vehicle file and the explicit settings
/// in the order they were made (one entry per parameter, the latest value).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParamSet {
    /// The `vehicle` parameter ("" = resources/vehicle.toml or the built-in reference).
    pub vehicle: String,
    /// (index into `VARIABLES`, value).
    pub explicit: Vec<(usize, Val)>,
}

impl ParamSet {
    /// Record an explicit setting (replacing an earlier one of the same parameter).
    pub fn record(&mut self, index: usize, v: Val) {
        self.explicit.retain(|(i, _)| *i != index);
        self.explicit.push((index, v));
    }
    /// Whether the parameter `name` was set explicitly.
    pub fn is_explicit(&self, name: &str) -> bool {
        self.explicit.iter().any(|(i, _)| VARIABLES[*i].name == name)
    }
}

/// FMU-level parameter (not a model parameter: no `Config` slot): adopt the master's tolerance
/// even when it is looser than `solver.tolerance`'s default.
pub const ACCEPT_MASTER_TOLERANCE: &str = "solver.acceptMasterTolerance";

/// Whether `name` is a parameter of the FMU layer rather than of the model (`Config`).
pub fn is_fmu_parameter(name: &str) -> bool {
    name == ACCEPT_MASTER_TOLERANCE
}

impl ParamSet {
    /// `solver.acceptMasterTolerance` (false unless set).
    pub fn accept_master_tolerance(&self) -> bool {
        self.explicit.iter().any(|(i, v)| VARIABLES[*i].name == ACCEPT_MASTER_TOLERANCE && *v == Val::Boolean(true))
    }
}

/// The integrator tolerance in force for these settings, with the reason (for the log).
/// `default` is `solver.tolerance`'s value when not set explicitly. Rule (interface.md): an
/// explicit `solver.tolerance` wins; else the master's tolerance is taken when it is tighter than
/// the default or `solver.acceptMasterTolerance` is set (masters pass loose defaults: OMSimulator
/// always 1e-4, which cost a factor 24 in FnTotal accuracy); else the default stays.
pub fn tolerance_in_force(default: f64, explicit: Option<f64>, p: &ParamSet, exp: &Experiment) -> (f64, String) {
    match (explicit, exp.tolerance) {
        (Some(x), Some(m)) => (x, format!("solver.tolerance = {x:e}, set explicitly (the master's tolerance {m:e} is not used)")),
        (Some(x), None) => (x, format!("solver.tolerance = {x:e}, set explicitly")),
        (None, None) => (default, format!("solver.tolerance = {default:e}, the default (the master gave no tolerance)")),
        (None, Some(m)) if p.accept_master_tolerance() => {
            (m, format!("solver.tolerance = {m:e}, the master's tolerance (solver.acceptMasterTolerance = true; the default is {default:e})"))
        }
        (None, Some(m)) if m < default => (m, format!("solver.tolerance = {m:e}, the master's tolerance, tighter than the default {default:e}")),
        (None, Some(m)) => (
            default,
            format!("solver.tolerance = {default:e}, the default: the master's tolerance {m:e} is looser and is not used (set solver.acceptMasterTolerance = true to use it, or solver.tolerance)"),
        ),
    }
}

/// `fmi2SetupExperiment` values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Experiment {
    /// Start time, s (FMI time = start + simulation time).
    pub start: f64,
    /// Stop time, if defined.
    pub stop: Option<f64>,
    /// Tolerance, if defined: replaces `solver.tolerance` unless that was set explicitly.
    pub tolerance: Option<f64>,
}

/// Apply the parameter settings and the experiment's tolerance (by [`tolerance_in_force`]) to a
/// base configuration. A master's tolerance outside the usable range is an error naming it.
pub fn apply_params(base: &mut Config, p: &ParamSet, exp: &Experiment) -> Result<(), ConfigError> {
    let default = base.get("solver.tolerance")?.as_real().unwrap_or(f64::NAN);
    for (i, v) in &p.explicit {
        let name = VARIABLES[*i].name;
        if !is_fmu_parameter(name) {
            base.set(name, v.to_param())?;
        }
    }
    if let Some(m) = exp.tolerance {
        if !p.is_explicit("solver.tolerance") {
            let (tol, _) = tolerance_in_force(default, None, p, exp);
            if tol == m {
                base.set("solver.tolerance", ParamValue::Real(tol)).map_err(|e| match e {
                    ConfigError::InvalidValue { name, reason } => ConfigError::InvalidValue {
                        name,
                        reason: format!("the tolerance {m:e} of fmi2SetupExperiment would replace it: {reason}"),
                    },
                    e => e,
                })?;
            }
        }
    }
    Ok(())
}

pub(crate) const STATE_MAGIC: u64 = 0x5444_5354_4154_4531; // "TDSTATE1"

/// A saved FMU state (what `fmi2FMUstate` points to).
pub struct FmuState {
    pub(crate) magic: u64,
    pub(crate) phase: u32,
    pub(crate) params: ParamSet,
    pub(crate) exp: Experiment,
    pub(crate) inputs: Inputs,
    pub(crate) last_successful_time: f64,
    /// Simulation state, meaningful when `has_sim` (kept allocated for reuse otherwise).
    pub(crate) sim: Option<SimState>,
    pub(crate) has_sim: bool,
    /// Serialized image, valid when `cache_valid` (filled by `fmi2SerializedFMUstateSize`).
    pub(crate) cache: Vec<u8>,
    pub(crate) cache_valid: bool,
}

impl FmuState {
    pub(crate) fn empty() -> FmuState {
        FmuState {
            magic: STATE_MAGIC,
            phase: 0,
            params: ParamSet::default(),
            exp: Experiment::default(),
            inputs: Inputs::default(),
            last_successful_time: 0.0,
            sim: None,
            has_sim: false,
            cache: Vec::new(),
            cache_valid: false,
        }
    }
}

// ------------------------------ byte format ------------------------------
//
// little endian throughout:
//   magic        8 bytes  b"TOUCHDWN"
//   version      u32      FORMAT_VERSION
//   guid         u32 length + bytes (must equal this build's GUID)
//   total size   u64      (whole image, checksum included)
//   phase        u32      FMI state-machine state (one bit)
//   flags        u32      bit 0 has simulation, bit 1 stop time defined, bit 2 tolerance defined
//   start, stop, tolerance, last successful time: 4 x f64
//   inputs       14 x f64 + 1 byte (thrust_command, cutoff, deck pos/rpy/vel/omega, wind speed/direction)
//   vehicle      u32 length + UTF-8
//   explicit     u32 count, each: type u8, value reference u32, value (f64 | i32 | u8 | u32 len + UTF-8)
//   simulation   u64 length + the bytes of Simulation::serialize_state
//   checksum     u64 `checksum` (word-wise, see there) of everything before it

const MAGIC: &[u8; 8] = b"TOUCHDWN";
/// Version of the serialized-state layout.
pub const FORMAT_VERSION: u32 = 2; // 2: word-wise checksum (1: byte-wise FNV-1a)
const MAX_STRING: usize = 1 << 16;

/// Checksum of a state image: over 8-byte little-endian words (the tail zero-padded, the length
/// mixed into the seed), `h = rotl((h ^ w) * K, 31)`. For a fixed word each step is a bijection
/// of `h` (odd multiplier, rotation), so changing any one word, in particular flipping any single
/// bit, always changes the sum. Word-wise: 8x fewer dependent multiplications than byte-wise FNV-1a
/// (a 6.4 kB image: about 1 us instead of 8).
fn checksum(bytes: &[u8]) -> u64 {
    const K: u64 = 0x9e37_79b9_7f4a_7c15;
    let step = |h: u64, w: u64| (h ^ w).wrapping_mul(K).rotate_left(31);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for c in &mut words {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        h = step(h, u64::from_le_bytes(w));
    }
    let rem = words.remainder();
    if !rem.is_empty() {
        let mut w = [0u8; 8];
        w[..rem.len()].copy_from_slice(rem);
        h = step(h, u64::from_le_bytes(w));
    }
    h
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

fn ty_code(t: VarType) -> u8 {
    match t {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

/// Write the image of a state whose simulation part is `sim_bytes` (empty if none).
pub fn encode(st: &FmuState, sim_bytes: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    put_str(out, vars::GUID);
    let size_at = out.len();
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&st.phase.to_le_bytes());
    let flags = st.has_sim as u32 | (st.exp.stop.is_some() as u32) << 1 | (st.exp.tolerance.is_some() as u32) << 2;
    out.extend_from_slice(&flags.to_le_bytes());
    for v in [st.exp.start, st.exp.stop.unwrap_or(0.0), st.exp.tolerance.unwrap_or(0.0), st.last_successful_time] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let u = &st.inputs;
    out.extend_from_slice(&u.thrust_command.to_le_bytes());
    out.push(u.thrust_cutoff as u8);
    for a in [u.deck_pos, u.deck_rpy, u.deck_vel, u.deck_omega] {
        for v in a {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out.extend_from_slice(&u.wind_speed.to_le_bytes());
    out.extend_from_slice(&u.wind_direction_deg.to_le_bytes());
    put_str(out, &st.params.vehicle);
    out.extend_from_slice(&(st.params.explicit.len() as u32).to_le_bytes());
    for (i, v) in &st.params.explicit {
        let var = &VARIABLES[*i];
        out.push(ty_code(var.ty));
        out.extend_from_slice(&var.vr.to_le_bytes());
        match v {
            Val::Real(x) => out.extend_from_slice(&x.to_le_bytes()),
            Val::Integer(x) => out.extend_from_slice(&x.to_le_bytes()),
            Val::Boolean(x) => out.push(*x as u8),
            Val::String(s) => put_str(out, s),
        }
    }
    out.extend_from_slice(&(sim_bytes.len() as u64).to_le_bytes());
    out.extend_from_slice(sim_bytes);
    let total = (out.len() + 8) as u64;
    out[size_at..size_at + 8].copy_from_slice(&total.to_le_bytes());
    let sum = checksum(out);
    out.extend_from_slice(&sum.to_le_bytes());
}

/// A decoded image; `sim_bytes` borrows from the input.
#[derive(Debug)]
pub struct Decoded<'a> {
    pub phase: u32,
    pub has_sim: bool,
    pub exp: Experiment,
    pub last_successful_time: f64,
    pub inputs: Inputs,
    pub params: ParamSet,
    pub sim_bytes: &'a [u8],
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.b.len() - self.pos < n {
            return Err(format!("truncated (while reading {what})"));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)? as usize;
        if n > MAX_STRING {
            return Err(format!("{what}: implausible length {n}"));
        }
        let s = self.take(n, what)?;
        String::from_utf8(s.to_vec()).map_err(|_| format!("{what}: not UTF-8"))
    }
}

/// Decode and check an image: magic, version, GUID, size, checksum and every field.
/// `valid_phase` tells which phase values are acceptable.
pub fn decode(bytes: &[u8], valid_phase: impl Fn(u32) -> bool) -> Result<Decoded<'_>, String> {
    if bytes.is_empty() {
        return Err("empty serialized state".into());
    }
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not a touchdown FMU state (bad magic)".into());
    }
    let mut r = Reader { b: bytes, pos: MAGIC.len() };
    let version = r.u32("format version")?;
    if version != FORMAT_VERSION {
        return Err(format!("format version {version}, this FMU reads version {FORMAT_VERSION}"));
    }
    let guid = r.string("GUID")?;
    if guid != vars::GUID {
        return Err(format!("state of another model description (GUID {guid}, this FMU {})", vars::GUID));
    }
    let total = r.u64("size")?;
    if total != bytes.len() as u64 {
        return Err(format!("size field says {total} bytes, got {}", bytes.len()));
    }
    let body = &bytes[..bytes.len() - 8];
    let sum = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().unwrap());
    if checksum(body) != sum {
        return Err("checksum mismatch (corrupt state)".into());
    }
    let mut r = Reader { b: body, pos: r.pos };
    let phase = r.u32("phase")?;
    if !valid_phase(phase) {
        return Err(format!("invalid FMI state {phase:#x}"));
    }
    let flags = r.u32("flags")?;
    if flags & !7 != 0 {
        return Err(format!("unknown flags {flags:#x}"));
    }
    let start = r.f64("start time")?;
    let stop = r.f64("stop time")?;
    let tol = r.f64("tolerance")?;
    let lst = r.f64("last successful time")?;
    let exp = Experiment {
        start,
        stop: (flags & 2 != 0).then_some(stop),
        tolerance: (flags & 4 != 0).then_some(tol),
    };
    let mut inputs = Inputs { thrust_command: r.f64("inputs")?, ..Inputs::default() };
    inputs.thrust_cutoff = match r.u8("inputs")? {
        0 => false,
        1 => true,
        b => return Err(format!("bad boolean {b} for thrust.cutoff")),
    };
    for a in [&mut inputs.deck_pos, &mut inputs.deck_rpy, &mut inputs.deck_vel, &mut inputs.deck_omega] {
        for v in a.iter_mut() {
            *v = r.f64("inputs")?;
        }
    }
    inputs.wind_speed = r.f64("inputs")?;
    inputs.wind_direction_deg = r.f64("inputs")?;
    let reals = [start, lst, inputs.thrust_command, inputs.wind_speed, inputs.wind_direction_deg];
    let arrays = [inputs.deck_pos, inputs.deck_rpy, inputs.deck_vel, inputs.deck_omega];
    if reals.iter().chain(arrays.iter().flatten()).any(|v| !v.is_finite()) {
        return Err("non-finite time or input value".into());
    }
    let vehicle = r.string("vehicle")?;
    let n = r.u32("parameter count")? as usize;
    if n > VARIABLES.len() {
        return Err(format!("implausible parameter count {n}"));
    }
    let mut params = ParamSet { vehicle, explicit: Vec::with_capacity(n) };
    for _ in 0..n {
        let code = r.u8("parameter type")?;
        let ty = match code {
            0 => VarType::Real,
            1 => VarType::Integer,
            2 => VarType::Boolean,
            3 => VarType::String,
            c => return Err(format!("bad parameter type code {c}")),
        };
        let vr = r.u32("value reference")?;
        let idx = vars::index_of(ty, vr).ok_or_else(|| format!("no {ty:?} variable with value reference {vr}"))?;
        if VARIABLES[idx].causality != Causality::Parameter {
            return Err(format!("`{}` is not a parameter", VARIABLES[idx].name));
        }
        let name = VARIABLES[idx].name;
        let v = match ty {
            VarType::Real => {
                let x = r.f64(name)?;
                if !x.is_finite() {
                    return Err(format!("`{name}` is not finite"));
                }
                Val::Real(x)
            }
            VarType::Integer => Val::Integer(r.u32(name)? as i32),
            VarType::Boolean => match r.u8(name)? {
                0 => Val::Boolean(false),
                1 => Val::Boolean(true),
                b => return Err(format!("bad boolean {b} for `{name}`")),
            },
            VarType::String => Val::String(r.string(name)?),
        };
        if params.explicit.iter().any(|(i, _)| *i == idx) {
            return Err(format!("`{name}` appears twice"));
        }
        params.explicit.push((idx, v));
    }
    let m = r.u64("simulation size")?;
    let has_sim = flags & 1 != 0;
    if m > (body.len() - r.pos) as u64 {
        return Err("truncated (simulation state)".into());
    }
    let sim_bytes = r.take(m as usize, "simulation state")?;
    if has_sim == sim_bytes.is_empty() {
        return Err("simulation flag and simulation state disagree".into());
    }
    if r.pos != body.len() {
        return Err(format!("{} trailing bytes", body.len() - r.pos));
    }
    Ok(Decoded { phase, has_sim, exp, last_successful_time: lst, inputs, params, sim_bytes })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> FmuState {
        let mut st = FmuState::empty();
        st.phase = 4;
        st.has_sim = true;
        st.exp = Experiment { start: 0.5, stop: Some(10.0), tolerance: None };
        st.inputs.deck_pos[2] = 0.3;
        st.inputs.thrust_cutoff = true;
        st.params.vehicle = "/tmp/v.toml".into();
        st.params.record(vars::index_of(VarType::Integer, vars::vr::CASE).unwrap(), Val::Integer(4));
        st.params.record(vars::index_of(VarType::Real, vars::vr::INIT_VZ).unwrap(), Val::Real(-2.0));
        st.last_successful_time = 1.25;
        st
    }

    #[test]
    fn round_trip() {
        let st = sample();
        let mut out = Vec::new();
        encode(&st, &[1, 2, 3, 4], &mut out);
        let d = decode(&out, |p| p == 4).unwrap();
        assert_eq!(d.phase, 4);
        assert!(d.has_sim);
        assert_eq!(d.exp, st.exp);
        assert_eq!(d.inputs, st.inputs);
        assert_eq!(d.params, st.params);
        assert_eq!(d.sim_bytes, &[1, 2, 3, 4]);
        assert_eq!(d.last_successful_time, 1.25);
    }

    #[test]
    fn every_truncation_and_every_single_bit_flip_is_rejected() {
        let mut out = Vec::new();
        encode(&sample(), &[9; 16], &mut out);
        for n in 0..out.len() {
            assert!(decode(&out[..n], |p| p == 4).is_err(), "truncated to {n}");
        }
        for i in 0..out.len() {
            for bit in 0..8 {
                let mut b = out.clone();
                b[i] ^= 1 << bit;
                assert!(decode(&b, |p| p == 4).is_err(), "flip byte {i} bit {bit}");
            }
        }
        assert!(decode(&[], |_| true).unwrap_err().contains("empty"));
    }

    #[test]
    fn garbage_is_rejected() {
        let mut x: u64 = 12345;
        for len in [1usize, 7, 8, 64, 1000] {
            let g: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            assert!(decode(&g, |_| true).is_err());
            let mut h = MAGIC.to_vec();
            h.extend_from_slice(&g);
            assert!(decode(&h, |_| true).is_err());
        }
    }
}
