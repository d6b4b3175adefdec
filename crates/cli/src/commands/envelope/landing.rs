//! One landing of the envelope: its setup from the plan's values, the simulation with the
//! sampling schedule and the early stop, and the metrics.
//!
//! Sampling schedule (docs/envelope.md): the outputs are sampled every `dt` for `impact_window`
//! after every touchdown of a leg (a leg off the deck at one sample that has touched it by the
//! next) and while some stroke rate is above `active_stroke_rate` (and for `active_hold` after),
//! else every `dt_quiet`. A quiet interval in which a leg that was off the deck touches down is
//! undone (the state saved before it restored) and sampled every `dt`, so every touchdown is
//! sampled finely. The sample times are whole multiples of `dt` (`n dt`, plus `t_end` and the
//! cut-off time); the simulation is advanced to `t + (t_next - t)`,
//! the target an FMI master's `doStep(t, t_next - t)` gives, so that the FMU reproduces every
//! sample bit for bit. With `dt_quiet = dt` the samples are those of `touchdown run --dt`.
//!
//! Metrics are computed from the samples by the same functions as `touchdown run`'s summary
//! ([`crate::summary`]): the 5 ms leg load from the exact contact impulse, the settle time, and
//! sampled peaks.
use touchdown_model::vehicle::Vehicle;
use touchdown_sim::config::{Config, ParamType, Setup};
use touchdown_sim::{Inputs, Outputs, Simulation};

use super::names::{self, SpringTable, Target};
use super::plan::{Checked, RunSection};
use crate::summary::{leg_load_peak, settle_time};

/// What one landing runs: the resolved setup, the inputs' start values, the cut-off time.
#[derive(Clone, Debug)]
pub struct LandingSetup {
    pub setup: Setup,
    pub inputs: Inputs,
    /// Time of the thrust cut-off command (thrust mode 2), s.
    pub cutoff: Option<f64>,
}

/// The setup of the landing with `values` (in [`Checked::vars`] order; fewer values than
/// variables leave the rest unset, for validating the fixed part alone). `base` is the plan's
/// base vehicle.
pub fn landing_setup(c: &Checked, base: &Vehicle, values: &[(usize, f64)]) -> Result<LandingSetup, String> {
    let mut params: Vec<(&str, ParamType, f64)> = Vec::new();
    let mut veh: Vec<(&str, f64)> = Vec::new();
    let mut scales: Vec<(SpringTable, f64)> = Vec::new();
    let mut inputs = Inputs::default();
    let mut command_given = false;
    let mut cutoff = None;
    let all = c.fixed.iter().map(|(n, t, v)| (n.as_str(), t, *v)).chain(values.iter().map(|&(k, v)| (c.vars[k].0.as_str(), &c.vars[k].1, v)));
    for (name, t, v) in all {
        if !v.is_finite() {
            return Err(format!("`{name}` = {v}: not a finite number"));
        }
        match t {
            Target::Param(n, ty) => params.push((n, *ty, v)),
            Target::Input(n) => {
                names::set_input(&mut inputs, n, v);
                command_given |= *n == "thrust.command";
            }
            Target::CutoffTime => {
                if v < 0.0 {
                    return Err(format!("`{}` = {v} s: the cut-off time must be >= 0", names::CUTOFF_TIME));
                }
                cutoff = Some(v);
            }
            Target::VehicleKey(k) => veh.push((k.as_str(), v)),
            Target::SpringScale(s) => scales.push((*s, v)),
        }
    }
    let vehicle = if veh.is_empty() && scales.is_empty() { base.clone() } else { names::override_vehicle(base, &veh, &scales)? };
    let mut cfg = Config::with_vehicle(vehicle);
    let m = &c.plan.model;
    cfg.set_from_str("case", &m.case.to_string()).map_err(|e| format!("[model] case: {e}"))?;
    cfg.set_from_str("modes", &m.modes.to_string()).map_err(|e| format!("[model] modes: {e}"))?;
    for (n, ty, v) in params {
        let text = names::param_text(n, ty, v)?;
        cfg.set_from_str(n, &text).map_err(|e| e.to_string())?;
    }
    if cutoff.is_some() {
        match cfg.get("thrust.mode").ok().and_then(|v| v.as_integer()) {
            Some(2) => {}
            _ if cfg.is_set("thrust.mode").unwrap_or(false) => {
                return Err(format!("`{}` drives thrust mode 2, but thrust.mode is set to another mode", names::CUTOFF_TIME));
            }
            _ => cfg.set_from_str("thrust.mode", "2").map_err(|e| e.to_string())?,
        }
    }
    let setup = cfg.resolve().map_err(|e| e.to_string())?;
    if cutoff.is_some() && !command_given {
        inputs.thrust_command = setup.vehicle.thrust.t0;
    }
    Ok(LandingSetup { setup, inputs, cutoff })
}

/// Why the simulation of a landing ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Settled (vehicle.md section 11) for `settle_hold`.
    Settled,
    /// Clearly tipped: margin below `tip_margin` and tilt beyond `tip_tilt_deg`.
    Tipped,
    /// Reached `t_end`.
    End,
    /// The integration failed, or the simulation could not be built.
    Failed,
}

impl Stop {
    pub fn name(self) -> &'static str {
        match self {
            Stop::Settled => "settled",
            Stop::Tipped => "tipped",
            Stop::End => "t_end",
            Stop::Failed => "failed",
        }
    }
}

/// The metrics of one landing. Peaks are over the samples (NaN when there are none).
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    pub stop: Stop,
    /// The error that ended the landing early (integration or build), if any.
    pub failure: Option<String>,
    /// Last sample time, s.
    pub t_stop: f64,
    /// Internal integration steps.
    pub steps: u64,
    /// Smallest stability margin, m.
    pub min_margin: f64,
    /// Largest tilt of the vehicle axis, deg.
    pub max_tilt: f64,
    /// Settle time (vehicle.md section 11), s; `None`: not settled in the record.
    pub settle_time: Option<f64>,
    /// Horizontal distance of the cabin CoM at the end from its position at t = 0, m.
    pub drift: f64,
    /// Peak leg load per leg (centred window average of the contact force, from the impulse), N;
    /// `None` when the record is shorter than the window.
    pub leg_load: [Option<f64>; 4],
    /// Peak stroke per leg, m.
    pub stroke: [f64; 4],
    /// Peak main-joint (B) reaction per leg, N.
    pub main_joint: [f64; 4],
    /// Peak auxiliary-joint (A+ and A-) reaction per leg, N.
    pub aux_joint: [f64; 4],
    /// `tippedOver` at some sample (the stability margin became negative).
    pub tipped: bool,
    /// Some leg reached its bottoming stop.
    pub bottomed: bool,
}

impl Metrics {
    /// The largest of the legs' peak leg loads (NaN when none).
    pub fn max_leg_load(&self) -> f64 {
        self.leg_load.iter().flatten().copied().fold(f64::NAN, f64::max)
    }
    /// The largest peak stroke.
    pub fn max_stroke(&self) -> f64 {
        self.stroke.iter().copied().fold(f64::NAN, f64::max)
    }
    /// The metrics of a landing that could not run at all.
    pub fn failed(failure: String) -> Metrics {
        Metrics {
            stop: Stop::Failed,
            failure: Some(failure),
            t_stop: 0.0,
            steps: 0,
            min_margin: f64::NAN,
            max_tilt: f64::NAN,
            settle_time: None,
            drift: f64::NAN,
            leg_load: [None; 4],
            stroke: [f64::NAN; 4],
            main_joint: [f64::NAN; 4],
            aux_joint: [f64::NAN; 4],
            tipped: false,
            bottomed: false,
        }
    }
}

/// The sampled series one landing keeps (reused from landing to landing by a worker).
#[derive(Debug, Default)]
pub struct Record {
    time: Vec<f64>,
    impulse: [Vec<f64>; 4],
    speed: Vec<f64>,
    rate_deg: Vec<f64>,
}

/// Running state of the observation of one landing.
struct Watch {
    stroke: [f64; 4],
    main_joint: [f64; 4],
    aux_joint: [f64; 4],
    max_tilt: f64,
    /// `-min margin` as `RunSummary` keeps it (strictly greater replaces).
    neg_margin: f64,
    tipped: bool,
    bottomed: bool,
    last_active: f64,
    /// Time of the last sample at which a leg had touched down since the sample before.
    last_touchdown: f64,
    in_contact: [bool; 4],
    impulse: [f64; 4],
    settled_since: Option<f64>,
    start_xy: [f64; 2],
    last_xy: [f64; 2],
}

impl Watch {
    fn new(o: &Outputs) -> Watch {
        Watch {
            stroke: [f64::NEG_INFINITY; 4],
            main_joint: [f64::NEG_INFINITY; 4],
            aux_joint: [f64::NEG_INFINITY; 4],
            max_tilt: f64::NEG_INFINITY,
            neg_margin: f64::NEG_INFINITY,
            tipped: false,
            bottomed: false,
            last_active: f64::NEG_INFINITY,
            last_touchdown: o.time,
            in_contact: [false; 4],
            impulse: [0.0; 4],
            settled_since: None,
            start_xy: [o.body_pos[0], o.body_pos[1]],
            last_xy: [o.body_pos[0], o.body_pos[1]],
        }
    }

    fn observe(&mut self, o: &Outputs, r: &RunSection, rec: &mut Record) {
        let t = o.time;
        rec.time.push(t);
        let [vx, vy, vz] = o.body_vel;
        let [wx, wy, wz] = o.body_omega;
        // As RunSummary::from_table computes them.
        let speed = (vx * vx + vy * vy + vz * vz).sqrt();
        let rate = (wx * wx + wy * wy + wz * wz).sqrt().to_degrees();
        rec.speed.push(speed);
        rec.rate_deg.push(rate);
        let mut active = false;
        let mut touched = false;
        for (k, l) in o.legs.iter().enumerate() {
            touched |= touched_down(self.in_contact[k], self.impulse[k], l);
            self.in_contact[k] = l.in_contact;
            self.impulse[k] = l.impulse;
            rec.impulse[k].push(l.impulse);
            self.stroke[k] = self.stroke[k].max(l.stroke);
            self.main_joint[k] = self.main_joint[k].max(l.main_joint_force);
            self.aux_joint[k] = self.aux_joint[k].max(l.aux_joint_force);
            self.bottomed |= l.bottomed;
            active |= l.stroke_rate.abs() > r.active_stroke_rate;
        }
        if active {
            self.last_active = t;
        }
        if touched {
            self.last_touchdown = t;
        }
        self.max_tilt = self.max_tilt.max(o.body_tilt_deg);
        if -o.stability_margin > self.neg_margin {
            self.neg_margin = -o.stability_margin;
        }
        self.tipped |= o.tipped_over;
        if speed < r.settle_speed && rate < r.settle_rate_deg {
            self.settled_since.get_or_insert(t);
        } else {
            self.settled_since = None;
        }
        self.last_xy = [o.body_pos[0], o.body_pos[1]];
    }
}

/// A leg off the deck at the previous sample (`was_in`, impulse `j0`) that has touched it since.
fn touched_down(was_in: bool, j0: f64, l: &touchdown_sim::LegOutputs) -> bool {
    !was_in && (l.in_contact || l.impulse > j0)
}

/// The metrics of the samples so far.
fn metrics(w: &Watch, rec: &Record, r: &RunSection, stop: Stop, failure: Option<String>, steps: u64) -> Metrics {
    let n = rec.time.len();
    let mut leg_load = [None; 4];
    let mut settle = None;
    if n >= 2 {
        for (k, l) in leg_load.iter_mut().enumerate() {
            *l = leg_load_peak(&rec.time, &rec.impulse[k], r.leg_load_window).ok().flatten().map(|x| x.0);
        }
        settle = settle_time(&rec.time, &rec.speed, &rec.rate_deg, r.settle_speed, r.settle_rate_deg).ok().flatten();
    }
    let (dx, dy) = (w.last_xy[0] - w.start_xy[0], w.last_xy[1] - w.start_xy[1]);
    Metrics {
        stop,
        failure,
        t_stop: rec.time.last().copied().unwrap_or(0.0),
        steps,
        min_margin: -w.neg_margin,
        max_tilt: w.max_tilt,
        settle_time: settle,
        drift: (dx * dx + dy * dy).sqrt(),
        leg_load,
        stroke: w.stroke,
        main_joint: w.main_joint,
        aux_joint: w.aux_joint,
        tipped: w.tipped,
        bottomed: w.bottomed,
    }
}

/// Simulate one landing with the plan's schedule and early stop. Never fails: a simulation that
/// cannot be built or fails while integrating gives [`Stop::Failed`] with the message (and the
/// metrics of the samples it reached).
pub fn run_landing(ls: &LandingSetup, r: &RunSection, rec: &mut Record) -> Metrics {
    rec.time.clear();
    rec.speed.clear();
    rec.rate_deg.clear();
    rec.impulse.iter_mut().for_each(Vec::clear);
    let mut sim = match Simulation::with_inputs(&ls.setup, ls.inputs) {
        Ok(s) => s,
        Err(e) => return Metrics::failed(format!("could not build the simulation: {e}")),
    };
    let mut cut_pending = ls.cutoff;
    if cut_pending.is_some_and(|tc| tc <= 0.0) {
        if let Err(e) = sim.set_inputs(Inputs { thrust_cutoff: true, ..ls.inputs }) {
            return Metrics::failed(format!("thrust cut-off at t = 0: {e}"));
        }
        cut_pending = None;
    }
    let mut w = Watch::new(sim.outputs());
    w.observe(sim.outputs(), r, rec);
    let every = (r.dt_quiet / r.dt).round().max(1.0) as u64;
    let mut n: u64 = 0;
    let mut t = sim.time();
    let mut failure = None;
    let mut saved = sim.save_state();
    let mut fine_until = f64::NEG_INFINITY;
    let stop = loop {
        if t >= r.t_end {
            break Stop::End;
        }
        let fine = t - w.last_active <= r.active_hold || t - w.last_touchdown <= r.impact_window || t < fine_until;
        let n_next = n + if fine { 1 } else { every - n % every };
        let mut t_next = n_next as f64 * r.dt;
        let mut on_grid = true;
        if t_next >= r.t_end - 1e-9 * r.dt {
            t_next = r.t_end;
        }
        if let Some(tc) = cut_pending {
            if tc < t_next {
                t_next = tc;
                on_grid = false;
            }
        }
        let h = t_next - t;
        if !fine {
            sim.save_state_into(&mut saved);
        }
        if let Err(e) = sim.advance_to(t + h) {
            failure = Some(e.to_string());
            break Stop::Failed;
        }
        if !fine && sim.outputs().legs.iter().enumerate().any(|(k, l)| touched_down(w.in_contact[k], w.impulse[k], l)) {
            // A touchdown inside a quiet interval: undo it and sample it finely.
            if let Err(e) = sim.restore_state(&saved) {
                failure = Some(format!("restoring the state at t = {t}: {e}"));
                break Stop::Failed;
            }
            fine_until = t_next;
            continue;
        }
        if on_grid {
            n = n_next;
        }
        t = sim.time();
        if cut_pending.is_some_and(|tc| t >= tc) {
            let now = *sim.inputs();
            if let Err(e) = sim.set_inputs(Inputs { thrust_cutoff: true, ..now }) {
                failure = Some(format!("thrust cut-off at t = {t}: {e}"));
                break Stop::Failed;
            }
            cut_pending = None;
        }
        let o = sim.outputs();
        w.observe(o, r, rec);
        if r.early_stop {
            if w.settled_since.is_some_and(|s| t - s >= r.settle_hold) {
                break Stop::Settled;
            }
            if o.stability_margin < r.tip_margin && o.body_tilt_deg > r.tip_tilt_deg {
                break Stop::Tipped;
            }
        }
    };
    metrics(&w, rec, r, stop, failure, sim.outputs().solver_steps)
}
