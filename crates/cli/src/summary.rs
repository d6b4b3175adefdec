//! Per-run metrics of a recorded landing (vehicle.md section 11, issue 5) and the `summary.md`
//! table of many runs.
//!
//! All metrics are computed from the sampled output columns of a [`Table`] (as recorded by
//! [`super::Recorder`] or read back from CSV). Sampled peaks (`peak_fn`, strokes, joint forces,
//! tilt) are maxima over the output samples, so they resolve what the output interval resolves;
//! in particular the raw first-contact spike of a footpad (tens of microseconds) is seen only with
//! a fine output interval. The **leg load** does not have that problem: it is computed from the
//! cumulative contact impulse, which the simulation integrates exactly over its internal steps (see
//! [`leg_load_peak`]).
use super::{CliError, Table};
use std::fmt;
use std::io::Write;

/// Parameters of the metrics.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SummaryOptions {
    /// Width of the centred averaging window of the leg load, s (vehicle.md: 5 ms).
    pub leg_load_window: f64,
    /// First contacts closer than this to the first contact of their group form one group of the
    /// landing mode, s.
    pub mode_grouping: f64,
    /// Settled: cabin CoM speed below this, m/s.
    pub settle_speed: f64,
    /// Settled: cabin angular rate below this, deg/s.
    pub settle_rate_deg: f64,
}

impl Default for SummaryOptions {
    fn default() -> Self {
        SummaryOptions { leg_load_window: 0.005, mode_grouping: 0.005, settle_speed: 0.01, settle_rate_deg: 0.1 }
    }
}

/// Metrics of one leg.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LegSummary {
    /// Leg number, 1..=4.
    pub leg: usize,
    /// First output time at which the leg has touched down (`inContact`, or a positive impulse,
    /// so a contact shorter than the output interval is not missed), s. The touchdown itself lies
    /// within the output interval before it. `None`: never touched.
    pub first_contact: Option<f64>,
    /// Largest sampled contact normal force, N, and its time, s.
    pub peak_fn: f64,
    /// Time of `peak_fn`, s.
    pub peak_fn_time: f64,
    /// Peak leg load: the largest contact force averaged over a centred window of
    /// [`SummaryOptions::leg_load_window`], N (see [`leg_load_peak`]); `None` when the record is
    /// shorter than the window.
    pub peak_leg_load: Option<f64>,
    /// Centre time of the window of `peak_leg_load`, s.
    pub peak_leg_load_time: Option<f64>,
    /// Largest spring stroke, m.
    pub peak_stroke: f64,
    /// Largest |spring force|, N.
    pub peak_spring_force: f64,
    /// Largest main-strut joint reaction (joint at B), N.
    pub peak_main_joint: f64,
    /// Largest auxiliary-strut joint reaction (A+ and A-), N.
    pub peak_aux_joint: f64,
    /// Largest footpad joint reaction (joint at C), N.
    pub peak_foot_joint: f64,
    /// The spring reached its bottoming stop at some time.
    pub bottomed: bool,
    /// Largest main-strut modal tip deflection, m (0 for a rigid model).
    pub peak_deflection: f64,
}

/// The order in which the legs touched down, grouped.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LandingMode {
    /// Groups of legs (1-based numbers, ascending within a group) in touchdown order.
    pub groups: Vec<Vec<usize>>,
    /// First-contact time of each group's first leg, s.
    pub times: Vec<f64>,
}

impl LandingMode {
    /// The group sizes joined by `-`, e.g. `1-2-1` or `2-2`; `none` when no leg touched.
    pub fn code(&self) -> String {
        if self.groups.is_empty() {
            return "none".to_string();
        }
        self.groups.iter().map(|g| g.len().to_string()).collect::<Vec<_>>().join("-")
    }
    /// The groups spelled out, e.g. `1, 2+4, 3`.
    pub fn order(&self) -> String {
        self.groups.iter().map(|g| g.iter().map(|k| k.to_string()).collect::<Vec<_>>().join("+")).collect::<Vec<_>>().join(", ")
    }
}

impl fmt::Display for LandingMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.code())
    }
}

/// Metrics of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// The options the metrics were computed with.
    pub options: SummaryOptions,
    /// Last output time, s.
    pub t_end: f64,
    /// Per leg, legs 1..=4.
    pub legs: Vec<LegSummary>,
    /// Touchdown order.
    pub landing_mode: LandingMode,
    /// Largest tilt of the vehicle axis from the vertical, deg.
    pub max_tilt_deg: f64,
    /// Horizontal distance of the cabin CoM from the G origin at the end, `sqrt(x^2 + y^2)`, m.
    pub final_lateral_offset: f64,
    /// Earliest time after which the cabin CoM speed stays below `settle_speed` and its angular
    /// rate below `settle_rate_deg` (see [`settle_time`]), s; `None`: not settled by the end.
    /// Speeds are relative to G, so on a moving deck the vehicle does not settle.
    pub settle_time: Option<f64>,
    /// Smallest stability margin over the run, m (negative: the CoM left the footprint).
    pub min_stability_margin: f64,
    /// Time of `min_stability_margin`, s.
    pub min_stability_margin_time: f64,
    /// Largest |energy residual| over the run, J.
    pub max_abs_energy_residual: f64,
    /// `max_abs_energy_residual` divided by the kinetic energy at the first sample; `None` when
    /// that is 0.
    pub energy_residual_rel: Option<f64>,
    /// The vehicle tipped over (latched flag set at some sample).
    pub tipped_over: bool,
    /// Some leg bottomed.
    pub any_bottomed: bool,
}

fn max_with_time(t: &[f64], v: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64) {
    let mut best = (f64::NEG_INFINITY, t.first().copied().unwrap_or(0.0));
    for (ti, vi) in t.iter().zip(v) {
        let x = f(*vi);
        if x > best.0 {
            best = (x, *ti);
        }
    }
    best
}

fn max_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Linear interpolation of samples `(t, y)` at `x` (clamped to the ends). `t` increasing.
fn interp(t: &[f64], y: &[f64], x: f64) -> f64 {
    let n = t.len();
    if x <= t[0] {
        return y[0];
    }
    if x >= t[n - 1] {
        return y[n - 1];
    }
    let j = t.partition_point(|&ti| ti <= x); // t[j-1] <= x < t[j], 1 <= j <= n-1
    let (t0, t1) = (t[j - 1], t[j]);
    let s = (x - t0) / (t1 - t0);
    y[j - 1] + s * (y[j] - y[j - 1])
}

fn check_pair(t: &[f64], y: &[f64], name: &str) -> Result<(), CliError> {
    if t.len() != y.len() {
        return Err(CliError::bad(name, format!("{} values for {} times", y.len(), t.len())));
    }
    if t.len() < 2 {
        return Err(CliError::bad(name, "needs at least 2 samples"));
    }
    for w in t.windows(2) {
        if !w[0].is_finite() || !w[1].is_finite() || w[1] <= w[0] {
            return Err(CliError::bad("time", "not finite and strictly increasing"));
        }
    }
    Ok(())
}

/// Peak over `t` of the contact force averaged over the centred window `[t - w/2, t + w/2]`,
/// `(J(t + w/2) - J(t - w/2)) / w`, from the cumulative impulse `J` sampled at times `t`
/// (`leg[k].impulse`, N s). Returns `(peak force N, window centre s)`, or `None` when the record
/// is shorter than `w`. Only windows inside the record are considered.
///
/// Exactness: the simulation's impulse is the exact time integral of the contact force over its
/// internal steps, so `J` is exact at every sample, and the window average is exact whenever both
/// window ends fall on samples. Between samples `J` is interpolated linearly (the force taken as
/// its mean over that output interval); then an end inside an interval is off by at most that
/// interval's share of the impulse. The maximum over every centre `t` of this piecewise-linear
/// function is attained where an end meets a sample, so it is found exactly by evaluating the
/// centres `t_i - w/2`, `t_i + w/2` and the two extreme centres. When `w` is a multiple of the
/// output interval every candidate window has both ends on samples. A pulse entirely inside the
/// window is always counted in full: a 1 ms pulse of 1 MN gives 200 kN for `w` = 5 ms, whatever the
/// sampling.
pub fn leg_load_peak(t: &[f64], impulse: &[f64], w: f64) -> Result<Option<(f64, f64)>, CliError> {
    check_pair(t, impulse, "impulse")?;
    if !(w.is_finite() && w > 0.0) {
        return Err(CliError::bad("leg-load window", format!("must be finite and > 0, got {w}")));
    }
    let h = 0.5 * w;
    let n = t.len();
    let (lo, hi) = (t[0] + h, t[n - 1] - h);
    if lo > hi {
        return Ok(None);
    }
    let avg = |c: f64| (interp(t, impulse, c + h) - interp(t, impulse, c - h)) / w;
    let mut best = (avg(lo), lo);
    let mut consider = |c: f64| {
        if (lo..=hi).contains(&c) {
            let a = avg(c);
            if a > best.0 {
                best = (a, c);
            }
        }
    };
    consider(hi);
    for &ti in t {
        consider(ti - h);
        consider(ti + h);
    }
    Ok(Some(best))
}

/// The centred window average `(J(t_i + w/2) - J(t_i - w/2)) / w` at every sample time, N (for
/// plotting the leg load); NaN where the window leaves the record.
pub fn leg_load_series(t: &[f64], impulse: &[f64], w: f64) -> Result<Vec<f64>, CliError> {
    check_pair(t, impulse, "impulse")?;
    if !(w.is_finite() && w > 0.0) {
        return Err(CliError::bad("leg-load window", format!("must be finite and > 0, got {w}")));
    }
    let h = 0.5 * w;
    let (lo, hi) = (t[0] + h, t[t.len() - 1] - h);
    Ok(t.iter().map(|&c| if c >= lo && c <= hi { (interp(t, impulse, c + h) - interp(t, impulse, c - h)) / w } else { f64::NAN }).collect())
}

/// Earliest time after which `speed < speed_max` and `rate < rate_max` hold at every remaining
/// sample (any units, as long as they match). The crossing inside the last output interval where a
/// criterion failed is interpolated linearly; `Some(t[0])` when both hold throughout; `None` when
/// they fail at the last sample (not settled by the end). NaN counts as failing.
pub fn settle_time(t: &[f64], speed: &[f64], rate: &[f64], speed_max: f64, rate_max: f64) -> Result<Option<f64>, CliError> {
    check_pair(t, speed, "speed")?;
    check_pair(t, rate, "angular rate")?;
    let ok = |i: usize| speed[i] < speed_max && rate[i] < rate_max;
    let n = t.len();
    let Some(k) = (0..n).rev().find(|&i| !ok(i)) else {
        return Ok(Some(t[0]));
    };
    if k == n - 1 {
        return Ok(None);
    }
    let cross = |v: &[f64], thr: f64| -> f64 {
        let (a, b) = (v[k], v[k + 1]);
        if a < thr {
            t[k] // this criterion held at k already
        } else if a.is_finite() && a > b {
            t[k] + (a - thr) / (a - b) * (t[k + 1] - t[k])
        } else {
            t[k + 1]
        }
    };
    let tc = cross(speed, speed_max).max(cross(rate, rate_max));
    Ok(Some(tc.clamp(t[k], t[k + 1])))
}

/// Group first-contact times (`None`: never touched) into the landing mode: legs in order of
/// touchdown; a leg joins the current group when it touched within `grouping` of that group's
/// first leg (anchored at the group's first contact, so a chain of close contacts cannot grow a
/// group without bound). Equal times keep leg order.
pub fn landing_mode(first_contact: &[Option<f64>], grouping: f64) -> LandingMode {
    let mut legs: Vec<(f64, usize)> = first_contact.iter().enumerate().filter_map(|(i, t)| t.filter(|x| x.is_finite()).map(|x| (x, i + 1))).collect();
    legs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut m = LandingMode::default();
    for (t, k) in legs {
        match m.times.last() {
            Some(&t0) if t - t0 <= grouping => m.groups.last_mut().unwrap().push(k),
            _ => {
                m.groups.push(vec![k]);
                m.times.push(t);
            }
        }
    }
    for g in &mut m.groups {
        g.sort_unstable();
    }
    m
}

impl RunSummary {
    /// Compute every metric from a recorded run (columns named as [`super::COLUMNS`]). Errors
    /// name a missing column or bad data (fewer than 2 samples, time not increasing, bad options).
    pub fn from_table(table: &Table, opts: &SummaryOptions) -> Result<RunSummary, CliError> {
        for (name, v) in [
            ("leg-load window", opts.leg_load_window),
            ("mode grouping", opts.mode_grouping),
            ("settle speed", opts.settle_speed),
            ("settle rate", opts.settle_rate_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CliError::bad(name, format!("must be finite and >= 0, got {v}")));
            }
        }
        let t = table.time()?;
        if t.len() < 2 {
            return Err(CliError::bad("time", "a run needs at least 2 samples"));
        }
        let n = t.len();
        let col = |name: &str| table.column(name);
        let mut legs = Vec::with_capacity(4);
        for k in 1..=4 {
            let c = |s: &str| col(&format!("leg[{k}].{s}"));
            let fnc = c("Fn")?;
            let imp = c("impulse")?;
            let inc = c("inContact")?;
            let first_contact = (0..n).find(|&i| inc[i] > 0.5 || imp[i] > 0.0).map(|i| t[i]);
            let (peak_fn, peak_fn_time) = max_with_time(t, fnc, |x| x);
            let ll = if opts.leg_load_window > 0.0 { leg_load_peak(t, imp, opts.leg_load_window)? } else { None };
            legs.push(LegSummary {
                leg: k,
                first_contact,
                peak_fn,
                peak_fn_time,
                peak_leg_load: ll.map(|x| x.0),
                peak_leg_load_time: ll.map(|x| x.1),
                peak_stroke: max_of(c("stroke")?),
                peak_spring_force: max_of(&c("springForce")?.iter().map(|x| x.abs()).collect::<Vec<_>>()),
                peak_main_joint: max_of(c("mainJointForce")?),
                peak_aux_joint: max_of(c("auxJointForce")?),
                peak_foot_joint: max_of(c("footJointForce")?),
                bottomed: c("bottomed")?.iter().any(|&x| x > 0.5),
                peak_deflection: max_of(c("peakDeflection")?),
            });
        }
        let firsts: Vec<Option<f64>> = legs.iter().map(|l| l.first_contact).collect();
        let landing_mode = landing_mode(&firsts, opts.mode_grouping);

        let (x, y) = (col("body.x")?, col("body.y")?);
        let (vx, vy, vz) = (col("body.vx")?, col("body.vy")?, col("body.vz")?);
        let (wx, wy, wz) = (col("body.wx")?, col("body.wy")?, col("body.wz")?);
        let speed: Vec<f64> = (0..n).map(|i| (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]).sqrt()).collect();
        let rate_deg: Vec<f64> = (0..n).map(|i| (wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i]).sqrt().to_degrees()).collect();
        let settle = settle_time(t, &speed, &rate_deg, opts.settle_speed, opts.settle_rate_deg)?;
        let margin = col("stability.margin")?;
        let (neg_min, min_t) = max_with_time(t, margin, |m| -m);
        let res = col("energy.residual")?;
        let max_res = res.iter().map(|r| r.abs()).fold(0.0, f64::max);
        let ke0 = col("energy.kinetic")?[0];
        Ok(RunSummary {
            options: *opts,
            t_end: t[n - 1],
            landing_mode,
            max_tilt_deg: max_of(col("body.tilt")?),
            final_lateral_offset: x[n - 1].hypot(y[n - 1]),
            settle_time: settle,
            min_stability_margin: -neg_min,
            min_stability_margin_time: min_t,
            max_abs_energy_residual: max_res,
            energy_residual_rel: if ke0 > 0.0 { Some(max_res / ke0) } else { None },
            tipped_over: col("tippedOver")?.iter().any(|&v| v > 0.5),
            any_bottomed: legs.iter().any(|l| l.bottomed),
            legs,
        })
    }
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or_else(|| "-".to_string(), f)
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Write the markdown summary of several runs (`(label, summary)`): a table of vehicle metrics
/// (one row per run) and a table of leg metrics (one row per run and leg). Forces in kN, strokes
/// in mm.
pub fn write_summary_md<W: Write>(runs: &[(&str, &RunSummary)], mut out: W) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::Io { what: "summary".into(), source: e };
    let ms = |s: f64| format!("{:.1}", s * 1e3);
    let mut s = String::new();
    s.push_str("## Vehicle\n\n");
    s.push_str(
        "| run | landing mode | touchdown order | first contacts (s) | max tilt (deg) | final lateral offset (m) | settle time (s) | min stability margin (m) | max abs energy residual / initial KE | tipped over | bottomed |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (label, r) in runs {
        let times = r.landing_mode.times.iter().map(|t| format!("{t:.4}")).collect::<Vec<_>>().join(", ");
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.3} | {:.4} | {} | {:.4} | {} | {} | {} |\n",
            label,
            r.landing_mode.code(),
            r.landing_mode.order(),
            if times.is_empty() { "-".into() } else { times },
            r.max_tilt_deg,
            r.final_lateral_offset,
            opt(r.settle_time, |v| format!("{v:.3}")),
            r.min_stability_margin,
            opt(r.energy_residual_rel, |v| format!("{v:.2e}")),
            yes_no(r.tipped_over),
            yes_no(r.any_bottomed),
        ));
    }
    let w = runs.first().map_or(0.005, |r| r.1.options.leg_load_window);
    s.push_str("\n## Legs\n\n");
    s.push_str(&format!(
        "| run | leg | first contact (s) | peak contact force, raw (kN) | peak leg load, {} ms window (kN) | at (s) | peak stroke (mm) | peak spring force (kN) | peak main joint (kN) | peak aux joint (kN) | peak foot joint (kN) | bottomed |\n",
        ms(w)
    ));
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (label, r) in runs {
        for l in &r.legs {
            s.push_str(&format!(
                "| {} | {} | {} | {:.1} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} |\n",
                label,
                l.leg,
                opt(l.first_contact, |v| format!("{v:.4}")),
                l.peak_fn * 1e-3,
                opt(l.peak_leg_load, |v| format!("{:.1}", v * 1e-3)),
                opt(l.peak_leg_load_time, |v| format!("{v:.4}")),
                l.peak_stroke * 1e3,
                l.peak_spring_force * 1e-3,
                l.peak_main_joint * 1e-3,
                l.peak_aux_joint * 1e-3,
                l.peak_foot_joint * 1e-3,
                yes_no(l.bottomed),
            ));
        }
    }
    s.push_str(&format!(
        "\nFirst contact: first output sample after touchdown. Raw peaks are maxima over the output \
         samples; the leg load is the contact force averaged over a centred {} ms window, computed \
         from the exact contact impulse. Settled: cabin CoM speed < {} m/s and angular rate < {} \
         deg/s from then on.\n",
        ms(w),
        runs.first().map_or(0.01, |r| r.1.options.settle_speed),
        runs.first().map_or(0.1, |r| r.1.options.settle_rate_deg),
    ));
    out.write_all(s.as_bytes()).map_err(io)?;
    out.flush().map_err(io)
}

/// Write the summaries of several runs as a JSON array of
/// `{"run": label, "landing_mode": "1-2-1", "summary": {...every RunSummary field...}}`
/// (SI units as the field docs say; non-finite numbers as `null`).
pub fn write_summary_json<W: Write>(runs: &[(&str, &RunSummary)], out: W) -> Result<(), CliError> {
    #[derive(serde::Serialize)]
    struct Entry<'a> {
        run: &'a str,
        landing_mode: String,
        summary: &'a RunSummary,
    }
    let entries: Vec<Entry> = runs.iter().map(|(run, s)| Entry { run, landing_mode: s.landing_mode.code(), summary: s }).collect();
    let mut out = std::io::BufWriter::new(out);
    serde_json::to_writer_pretty(&mut out, &entries).map_err(|e| CliError::Json(e.to_string()))?;
    out.write_all(b"\n").and_then(|_| out.flush()).map_err(|e| CliError::Io { what: "summary JSON".into(), source: e })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Recorder;
    use touchdown_sim::Outputs;

    fn grid(t_end: f64, dt: f64) -> Vec<f64> {
        crate::output_times(t_end, dt).unwrap()
    }

    /// Cumulative impulse of a rectangular pulse of `f` N on `[a, b]`, sampled exactly.
    fn pulse_impulse(t: &[f64], a: f64, b: f64, f: f64) -> Vec<f64> {
        t.iter().map(|&x| f * (x.clamp(a, b) - a)).collect()
    }

    #[test]
    fn leg_load_of_a_short_pulse_is_its_impulse_over_the_window() {
        // 1 ms pulse of 1 MN: 1000 N s over 5 ms = 200 kN, for fine and coarse sampling, and
        // with the pulse not aligned to samples.
        for (dt, a) in [(1e-4, 0.0100), (1e-3, 0.0100), (1e-3, 0.01037), (2e-3, 0.0213)] {
            let t = grid(0.1, dt);
            let j = pulse_impulse(&t, a, a + 1e-3, 1e6);
            // the sampled impulse must be exact at samples; a pulse inside one interval is
            // a jump from J(t_i) to J(t_i+1): linear interpolation spreads it over the interval.
            let (peak, at) = leg_load_peak(&t, &j, 5e-3).unwrap().unwrap();
            assert!((peak - 2e5).abs() < 1e-6 * 2e5, "dt {dt}: {peak}");
            assert!((at - (a + 5e-4)).abs() <= 2.5e-3 + dt, "centre {at}");
            // raw sampled force would have been 1 MN; a window narrower than the pulse sees it all
            let (p1, _) = leg_load_peak(&grid(0.1, 1e-4), &pulse_impulse(&grid(0.1, 1e-4), a, a + 1e-3, 1e6), 5e-4).unwrap().unwrap();
            assert!((p1 - 1e6).abs() < 1e-3, "{p1}");
        }
    }

    #[test]
    fn leg_load_of_constant_force_is_the_force() {
        let t = grid(1.0, 1e-3);
        let j: Vec<f64> = t.iter().map(|x| 12345.0 * x).collect();
        let (peak, _) = leg_load_peak(&t, &j, 5e-3).unwrap().unwrap();
        assert!((peak - 12345.0).abs() < 1e-6, "{peak}");
        let s = leg_load_series(&t, &j, 5e-3).unwrap();
        assert!(s[0].is_nan() && s[2].is_nan() && s[t.len() - 1].is_nan());
        assert!((s[500] - 12345.0).abs() < 1e-6);
    }

    #[test]
    fn leg_load_ramp_peak_and_errors() {
        // F = 1000 t on [0, 1]: the centred average is exact for a linear force, peak at the end
        // of the admissible range, F(1 - 0.0025).
        let t = grid(1.0, 1e-3);
        let j: Vec<f64> = t.iter().map(|x| 500.0 * x * x).collect();
        let (peak, at) = leg_load_peak(&t, &j, 5e-3).unwrap().unwrap();
        assert!((at - 0.9975).abs() < 1e-9, "{at}");
        assert!((peak - 997.5).abs() < 1e-3, "{peak}");
        assert_eq!(leg_load_peak(&[0.0, 0.001], &[0.0, 1.0], 5e-3).unwrap(), None);
        assert!(leg_load_peak(&[0.0, 0.001], &[0.0], 5e-3).is_err());
        assert!(leg_load_peak(&[0.0, 0.0], &[0.0, 1.0], 5e-4).is_err());
        assert!(leg_load_peak(&t, &j, -1.0).is_err());
    }

    #[test]
    fn settle_time_of_a_decaying_signal() {
        let t = grid(10.0, 1e-3);
        let tau = 0.5;
        let speed: Vec<f64> = t.iter().map(|x| 1.8 * (-x / tau).exp()).collect();
        let zero = vec![0.0; t.len()];
        let ts = settle_time(&t, &speed, &zero, 0.01, 0.1).unwrap().unwrap();
        let exact = tau * (1.8f64 / 0.01).ln();
        assert!((ts - exact).abs() < 1e-5, "{ts} vs {exact}");
        // the angular rate decays more slowly and decides
        let rate: Vec<f64> = t.iter().map(|x| 5.0 * (-x / 1.0).exp()).collect();
        let ts = settle_time(&t, &speed, &rate, 0.01, 0.1).unwrap().unwrap();
        assert!((ts - (50.0f64).ln()).abs() < 1e-5, "{ts}");
        // a late disturbance above the threshold postpones settling past it
        let mut bumped = speed.clone();
        for (i, x) in t.iter().enumerate() {
            if (6.0..6.2).contains(x) {
                bumped[i] = 0.05;
            }
        }
        let ts = settle_time(&t, &bumped, &zero, 0.01, 0.1).unwrap().unwrap();
        assert!(ts > 6.19 && ts <= 6.201, "{ts}");
        // still moving at the end: not settled
        let creeping = vec![0.02; t.len()];
        assert_eq!(settle_time(&t, &creeping, &zero, 0.01, 0.1).unwrap(), None);
        // at rest throughout
        assert_eq!(settle_time(&t, &zero, &zero, 0.01, 0.1).unwrap(), Some(0.0));
        // a NaN is not "below"
        let mut nan = zero.clone();
        nan[5000] = f64::NAN;
        assert_eq!(settle_time(&t, &nan, &zero, 0.01, 0.1).unwrap(), Some(t[5001]));
    }

    #[test]
    fn landing_modes() {
        let m = landing_mode(&[Some(0.010), Some(0.050), Some(0.120), Some(0.052)], 0.005);
        assert_eq!(m.code(), "1-2-1");
        assert_eq!(m.groups, vec![vec![1], vec![2, 4], vec![3]]);
        assert_eq!(m.order(), "1, 2+4, 3");
        assert_eq!(m.times, vec![0.010, 0.050, 0.120]);
        let m = landing_mode(&[Some(0.010), Some(0.090), Some(0.091), Some(0.013)], 0.005);
        assert_eq!(m.code(), "2-2");
        assert_eq!(m.groups, vec![vec![1, 4], vec![2, 3]]);
        let m = landing_mode(&[Some(0.0), Some(0.0), Some(0.0), Some(0.0)], 0.005);
        assert_eq!(m.code(), "4");
        // anchored grouping: 0, 4, 8 ms with 5 ms gives 2-1, not one chained group of 3
        let m = landing_mode(&[Some(0.0), Some(0.004), Some(0.008), None], 0.005);
        assert_eq!(m.code(), "2-1");
        assert_eq!(landing_mode(&[None, None, None, None], 0.005).code(), "none");
    }

    /// A synthetic run: leg 1 touches at 10 ms with a 0.5 ms spike of 2 MN, legs 2 and 4 at 50 ms,
    /// leg 3 at 100 ms; the vehicle decelerates and comes to rest at 2 s.
    fn synthetic_run(dt: f64) -> crate::Table {
        let t = grid(4.0, dt);
        let mut r = Recorder::with_capacity(t.len());
        let touch = [0.010, 0.050, 0.100, 0.050];
        for &x in &t {
            let mut o = Outputs { time: x, ..Default::default() };
            let v = if x < 2.0 { -1.8 * (1.0 - x / 2.0) } else { 0.0 };
            o.body_vel = [0.0, 0.0, v];
            o.body_pos = [0.3 * x.min(1.0), -0.4 * x.min(1.0), 5.0];
            o.body_omega = [0.0, if x < 1.0 { 0.01 } else { 0.0 }, 0.0];
            o.body_tilt_deg = 4.0 * (-x).exp();
            o.stability_margin = 1.5 - 0.5 * (x / 1.2).min(1.0);
            o.energy.kinetic = 0.5 * 1e4 * v * v;
            o.energy.residual = if x > 1.0 { -81.0 } else { 3.0 };
            for (k, &tk) in touch.iter().enumerate() {
                let l = &mut o.legs[k];
                // spike [tk, tk + 0.5 ms] of 2 MN then 50 kN steady
                let spike = 2e6 * ((x.clamp(tk, tk + 5e-4) - tk).max(0.0));
                let steady = 5e4 * (x - tk).max(0.0);
                l.impulse = spike + steady;
                l.in_contact = x >= tk;
                l.fn_ = if x >= tk { 5e4 } else { 0.0 };
                l.stroke = 0.1 * (x - tk).clamp(0.0, 0.3);
                l.spring_force = -3e4 * l.stroke;
                l.main_joint_force = 7e4 * l.stroke;
                l.aux_joint_force = 2e4 * l.stroke;
                l.foot_joint_force = 5e4 * l.stroke;
                l.bottomed = k == 2 && x > 1.0;
            }
            r.record(&o);
        }
        r.into_table()
    }

    #[test]
    fn summary_of_a_synthetic_run() {
        let tab = synthetic_run(1e-3);
        let s = RunSummary::from_table(&tab, &SummaryOptions::default()).unwrap();
        assert_eq!(s.landing_mode.code(), "1-2-1");
        assert_eq!(s.landing_mode.order(), "1, 2+4, 3");
        assert_eq!(s.legs[0].first_contact, Some(0.010));
        assert_eq!(s.legs[2].first_contact, Some(0.1));
        // leg load: 1000 N s spike + 50 kN over the 5 ms window = 250 kN
        let ll = s.legs[0].peak_leg_load.unwrap();
        assert!((ll - 2.5e5).abs() < 1e-3, "{ll}");
        assert!((s.legs[0].peak_fn - 5e4).abs() < 1e-9);
        assert!((s.legs[1].peak_stroke - 0.03).abs() < 1e-12);
        assert!((s.legs[1].peak_spring_force - 900.0).abs() < 1e-9);
        assert!((s.legs[3].peak_main_joint - 2100.0).abs() < 1e-9);
        assert!(s.legs[2].bottomed && !s.legs[0].bottomed && s.any_bottomed);
        assert!((s.max_tilt_deg - 4.0).abs() < 1e-12);
        assert!((s.final_lateral_offset - 0.5).abs() < 1e-12);
        let st = s.settle_time.unwrap();
        // speed 1.8 (1 - t/2) < 0.01 from t = 2 (1 - 0.01/1.8) = 1.98889 s
        assert!((st - 2.0 * (1.0 - 0.01 / 1.8)).abs() < 1e-9, "{st}");
        assert!((s.min_stability_margin - 1.0).abs() < 1e-12);
        assert!((1.19..1.21).contains(&s.min_stability_margin_time));
        assert_eq!(s.max_abs_energy_residual, 81.0);
        let rel = s.energy_residual_rel.unwrap();
        assert!((rel - 81.0 / (0.5 * 1e4 * 1.8 * 1.8)).abs() < 1e-15);
        assert!(!s.tipped_over);
        // the summary does not depend on the output interval for the leg load
        let coarse = RunSummary::from_table(&synthetic_run(2e-3), &SummaryOptions::default()).unwrap();
        assert!((coarse.legs[0].peak_leg_load.unwrap() - 2.5e5).abs() < 1e-3);

        let mut md = Vec::new();
        write_summary_md(&[("case 4", &s), ("case 4 coarse", &coarse)], &mut md).unwrap();
        let md = String::from_utf8(md).unwrap();
        assert!(md.contains("| case 4 | 1-2-1 | 1, 2+4, 3 |"), "{md}");
        assert!(md.contains("| case 4 | 1 | 0.0100 | 50.0 | 250.0 |"), "{md}");
        assert!(md.contains("5.0 ms window"));
        assert_eq!(md.lines().filter(|l| l.starts_with("| case 4 coarse |")).count(), 5);
    }

    #[test]
    fn summary_errors_name_the_problem() {
        let tab = synthetic_run(1e-2);
        let mut missing = crate::Table::new(&[("time", "s")], 0).unwrap();
        missing.push_row(&[0.0]).unwrap();
        missing.push_row(&[1.0]).unwrap();
        let e = RunSummary::from_table(&missing, &SummaryOptions::default()).unwrap_err();
        assert!(e.to_string().contains("leg[1].Fn"), "{e}");
        let bad = SummaryOptions { leg_load_window: f64::NAN, ..Default::default() };
        let e = RunSummary::from_table(&tab, &bad).unwrap_err();
        assert!(e.to_string().contains("leg-load window"), "{e}");
    }
}
