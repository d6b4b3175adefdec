//! The touchdown part of the FMU's state: the parameter settings of an instance (`ParamSet`, the
//! tolerance policy), the touchdown payload of a saved FMU state (`SavedState`) and its
//! pointer-free byte format inside touchdown-fmi2's envelope (magic, format version, GUID, phase,
//! checksum are the envelope's). No unsafe here.
use crate::vars::{self, Causality, VarType, VARIABLES};
use touchdown_fmi2::envelope::{put_str, Reader};
pub use touchdown_fmi2::Experiment;
use touchdown_sim::config::{Config, ConfigError, ParamValue};
use touchdown_sim::{InputDerivatives, Inputs, SimState, Simulation, INPUT_DERIVATIVE_ORDER};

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
                    ConfigError::InvalidValue { name, reason } => {
                        ConfigError::InvalidValue { name, reason: format!("the tolerance {m:e} of fmi2SetupExperiment would replace it: {reason}") }
                    }
                    e => e,
                })?;
            }
        }
    }
    Ok(())
}

/// The touchdown payload of a saved FMU state: everything that determines the instance besides
/// the state-machine phase (which the envelope carries). Filled again, it reuses its allocations.
#[derive(Default)]
pub struct SavedState {
    pub(crate) params: ParamSet,
    pub(crate) exp: Experiment,
    pub(crate) inputs: Inputs,
    /// The inputs' derivatives set (fmi2SetRealInputDerivatives), in force until set again.
    pub(crate) derivs: InputDerivatives,
    pub(crate) last_successful_time: f64,
    pub(crate) sim: SavedSim,
}

/// The simulation part of a saved state: a saved simulation state, or none (before
/// initialisation); the allocation of an earlier one is kept for reuse.
#[derive(Default)]
pub struct SavedSim {
    slot: Option<SimState>,
    present: bool,
}

impl SavedSim {
    /// The saved simulation state, if the state has one.
    pub fn get(&self) -> Option<&SimState> {
        self.slot.as_ref().filter(|_| self.present)
    }
    /// Save `sim`'s state (into the kept allocation if there is one).
    pub fn save(&mut self, sim: &Simulation) {
        match &mut self.slot {
            Some(s) => sim.save_state_into(s),
            slot => *slot = Some(sim.save_state()),
        }
        self.present = true;
    }
    /// No simulation state (the allocation is kept).
    pub fn clear(&mut self) {
        self.present = false;
    }
}

// ------------------------------ byte format ------------------------------
//
// The payload inside touchdown-fmi2's envelope (FmuModel::STATE_VERSION 1; the fields are those
// of the serialized state of format version 2 after its phase), little endian throughout:
//   flags        u32      bit 0 has simulation, bit 1 stop time defined, bit 2 tolerance defined
//   start, stop, tolerance, last successful time: 4 x f64
//   inputs       14 x f64 + 1 byte (thrust_command, cutoff, deck pos/rpy/vel/omega, wind speed/direction)
//   derivatives  21 x f64 (orders 1..=3 of thrust_command, then deck pos x/y/z and deck vel x/y/z per order)
//   vehicle      u32 length + UTF-8
//   explicit     u32 count, each: type u8, value reference u32, value (f64 | i32 | u8 | u32 len + UTF-8)
//   simulation   u64 length + the bytes of Simulation::serialize_state

/// Version of the payload's layout (the envelope's `payload version`).
/// 2: the input derivatives (issue 12 item 3).
pub const PAYLOAD_VERSION: u32 = 2;

fn ty_code(t: VarType) -> u8 {
    match t {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

/// Append the payload of `st` to `out`; `sim` appends the bytes of the simulation state (nothing
/// when the state has none).
pub fn encode(st: &SavedState, out: &mut Vec<u8>, sim: impl FnOnce(&mut Vec<u8>) -> Result<(), String>) -> Result<(), String> {
    let has_sim = st.sim.get().is_some();
    let flags = has_sim as u32 | (st.exp.stop.is_some() as u32) << 1 | (st.exp.tolerance.is_some() as u32) << 2;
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
    for v in derivative_fields(&st.derivs) {
        out.extend_from_slice(&v.to_le_bytes());
    }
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
    let len_at = out.len();
    out.extend_from_slice(&0u64.to_le_bytes());
    if has_sim {
        sim(out)?;
    }
    let n = (out.len() - len_at - 8) as u64;
    out[len_at..len_at + 8].copy_from_slice(&n.to_le_bytes());
    Ok(())
}

/// A decoded payload; `sim_bytes` borrows from the input.
#[derive(Debug)]
pub struct Decoded<'a> {
    pub has_sim: bool,
    pub exp: Experiment,
    pub last_successful_time: f64,
    pub inputs: Inputs,
    pub derivs: InputDerivatives,
    pub params: ParamSet,
    pub sim_bytes: &'a [u8],
}

/// Decode and check a payload: every field (the envelope around it is checked already).
pub fn decode(payload: &[u8]) -> Result<Decoded<'_>, String> {
    let mut r = Reader::new(payload);
    let flags = r.u32("flags")?;
    if flags & !7 != 0 {
        return Err(format!("unknown flags {flags:#x}"));
    }
    let start = r.f64("start time")?;
    let stop = r.f64("stop time")?;
    let tol = r.f64("tolerance")?;
    let lst = r.f64("last successful time")?;
    let exp = Experiment { start, stop: (flags & 2 != 0).then_some(stop), tolerance: (flags & 4 != 0).then_some(tol) };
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
    let mut derivs = InputDerivatives::default();
    for k in 0..INPUT_DERIVATIVE_ORDER {
        derivs.thrust_command[k] = r.f64("input derivatives")?;
        for a in 0..3 {
            derivs.deck_pos[k][a] = r.f64("input derivatives")?;
        }
        for a in 0..3 {
            derivs.deck_vel[k][a] = r.f64("input derivatives")?;
        }
    }
    if derivative_fields(&derivs).any(|v| !v.is_finite()) {
        return Err("non-finite input derivative".into());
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
    if m > r.remaining() as u64 {
        return Err("truncated (simulation state)".into());
    }
    let sim_bytes = r.take(m as usize, "simulation state")?;
    if has_sim == sim_bytes.is_empty() {
        return Err("simulation flag and simulation state disagree".into());
    }
    if r.remaining() != 0 {
        return Err(format!("{} trailing bytes", r.remaining()));
    }
    Ok(Decoded { has_sim, exp, last_successful_time: lst, inputs, derivs, params, sim_bytes })
}

/// The derivatives in their serialized order.
fn derivative_fields(d: &InputDerivatives) -> impl Iterator<Item = f64> + '_ {
    (0..INPUT_DERIVATIVE_ORDER).flat_map(move |k| std::iter::once(d.thrust_command[k]).chain(d.deck_pos[k]).chain(d.deck_vel[k]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SavedState {
        let mut st = SavedState { exp: Experiment { start: 0.5, stop: Some(10.0), tolerance: None }, last_successful_time: 1.25, ..SavedState::default() };
        st.inputs.deck_pos[2] = 0.3;
        st.inputs.thrust_cutoff = true;
        st.params.vehicle = "/tmp/v.toml".into();
        st.params.record(vars::index_of(VarType::Integer, vars::vr::CASE).unwrap(), Val::Integer(4));
        st.params.record(vars::index_of(VarType::Real, vars::vr::INIT_VZ).unwrap(), Val::Real(-2.0));
        st
    }

    #[test]
    fn round_trip() {
        let st = sample();
        let mut out = Vec::new();
        encode(&st, &mut out, |_| unreachable!("no simulation in the sample")).unwrap();
        let d = decode(&out).unwrap();
        assert!(!d.has_sim);
        assert_eq!(d.exp, st.exp);
        assert_eq!(d.inputs, st.inputs);
        assert_eq!(d.params, st.params);
        assert!(d.sim_bytes.is_empty());
        assert_eq!(d.last_successful_time, 1.25);
    }

    /// The payload alone (the envelope's checksum aside): every truncation is refused, and so are
    /// trailing bytes and values no field may have.
    #[test]
    fn every_truncation_and_bad_fields_are_rejected() {
        let mut out = Vec::new();
        encode(&sample(), &mut out, |_| Ok(())).unwrap();
        for n in 0..out.len() {
            assert!(decode(&out[..n]).is_err(), "truncated to {n}");
        }
        let mut long = out.clone();
        long.push(0);
        assert_eq!(decode(&long).unwrap_err(), "1 trailing bytes");
        let mut flags = out.clone();
        flags[0] = 8;
        assert!(decode(&flags).unwrap_err().contains("unknown flags"));
        let mut has_sim = out.clone();
        has_sim[0] |= 1;
        assert_eq!(decode(&has_sim).unwrap_err(), "simulation flag and simulation state disagree");
        let mut nan = out.clone();
        nan[4..12].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(decode(&nan).unwrap_err(), "non-finite time or input value");
    }
}
