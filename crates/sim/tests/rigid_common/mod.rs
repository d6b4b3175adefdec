//! Shared helpers of the rigid-model evidence tests (`tests/rigid_*.rs`).
#![allow(dead_code)]

use touchdown_sim::config::{Config, ParamValue, Setup};
use touchdown_sim::{Inputs, Outputs, SimOptions, Simulation};

/// Standard gravity of the reference vehicle, m/s^2.
pub const G: f64 = 9.81;
/// Total mass of the reference vehicle (vehicle.md section 2), kg.
pub const TOTAL_MASS: f64 = 9380.26;

/// The setup of paper case `case` with the rigid model (`modes = 0`) and extra `name = value`
/// settings (interface.md parameter names, text values).
pub fn setup(case: i32, extra: &[(&str, &str)]) -> Setup {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).expect("case");
    c.set("modes", ParamValue::Integer(0)).expect("modes");
    for (n, v) in extra {
        c.set_from_str(n, v).unwrap_or_else(|e| panic!("{n} = {v}: {e}"));
    }
    c.resolve().expect("resolve")
}

/// Simulation with expert options.
pub fn sim_with(setup: &Setup, opts: &SimOptions) -> Simulation {
    Simulation::build(setup, Inputs::default(), opts).expect("build")
}

/// Uniform output grid `dt, 2 dt, ... <= t_end` (exact multiples, no accumulation).
pub fn grid(dt: f64, t_end: f64) -> Vec<f64> {
    let n = (t_end / dt + 1e-9).floor() as usize;
    (1..=n).map(|i| i as f64 * dt).collect()
}

/// Advance through `times`, calling `f` after each sample (and once at t = 0 before).
pub fn run(sim: &mut Simulation, times: &[f64], mut f: impl FnMut(&Simulation)) {
    f(sim);
    for &t in times {
        sim.advance_to(t).unwrap_or_else(|e| panic!("advance_to({t}): {e}"));
        f(sim);
    }
}

/// [`run`] with the integrator landing on every time of `times` (`advance_exactly_to`): for
/// checks of the integrator's own (consistent) states, where an interpolated state would hold
/// the constraints to the interpolation error only.
#[allow(dead_code)]
pub fn run_exact(sim: &mut Simulation, times: &[f64], mut f: impl FnMut(&Simulation)) {
    f(sim);
    for &t in times {
        sim.advance_exactly_to(t).unwrap_or_else(|e| panic!("advance_exactly_to({t}): {e}"));
        f(sim);
    }
}

/// Record the outputs at t = 0 and at every time of `times`.
pub fn record(sim: &mut Simulation, times: &[f64]) -> Vec<Outputs> {
    let mut v = Vec::with_capacity(times.len() + 1);
    run(sim, times, |s| v.push(*s.outputs()));
    v
}

/// Leg load: contact force of leg `k` averaged over a centred window of `w` seconds, computed
/// from the contact impulse at the samples (`out` on a uniform grid of spacing `dt`, the window
/// a whole even number of spacings). Returns (time, load) pairs where the window fits.
pub fn leg_load(out: &[Outputs], k: usize, w: f64) -> Vec<(f64, f64)> {
    let mut res = Vec::new();
    // Index by time: find j with t_j = t_i + w/2 and l with t_l = t_i - w/2.
    let times: Vec<f64> = out.iter().map(|o| o.time).collect();
    let find = |t: f64| -> Option<usize> {
        let i = times.partition_point(|&x| x < t - 1e-12);
        (i < times.len() && (times[i] - t).abs() < 1e-9).then_some(i)
    };
    for (i, o) in out.iter().enumerate() {
        if let (Some(a), Some(b)) = (find(o.time - 0.5 * w), find(o.time + 0.5 * w)) {
            let _ = i;
            res.push((o.time, (out[b].legs[k].impulse - out[a].legs[k].impulse) / w));
        }
    }
    res
}

/// Largest value of a leg load series.
pub fn peak(series: &[(f64, f64)]) -> f64 {
    series.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max)
}
