//! docs/reproduction.md, rows 3, 4, 6, 7, 8 and 11 (the rigid model, `modes = 0`), as tests
//! (issue 13, item 7). The oracle of each row is the paper's finding (a comparison between
//! cases: asserted as such); the numbers the document quotes are asserted to the digits it
//! quotes them with (half a unit of the last digit), so the document and the build cannot drift
//! apart. Outputs every 1 ms over 10 s, as `touchdown cases --modes 0` records them; leg load =
//! contact force averaged over a centred 5 ms window from `leg[k].impulse`.
//!
//! Run: `cargo test --release -p touchdown-sim --test reproduction_rigid -- --nocapture`.
mod rigid_common;

use rigid_common::*;
use touchdown_sim::{Outputs, Simulation};

struct Run {
    out: Vec<Outputs>,
}

fn run_case(case: i32) -> Run {
    let mut sim = Simulation::new(&setup(case, &[])).unwrap();
    Run { out: record(&mut sim, &grid(1e-3, 10.0)) }
}

impl Run {
    fn max_over_legs(&self, legs: &[usize], f: impl Fn(&touchdown_sim::LegOutputs) -> f64) -> f64 {
        self.out.iter().flat_map(|o| legs.iter().map(|&k| f(&o.legs[k])).collect::<Vec<_>>()).fold(f64::NEG_INFINITY, f64::max)
    }
    /// Peak 5 ms leg load as the CLI's summary takes it on a 1 ms record: the window's ends on
    /// samples, `max_i (J(t_i + 5 ms) - J(t_i)) / 5 ms` (exact: `J` is the exact impulse).
    fn peak_leg_load(&self, legs: &[usize]) -> f64 {
        let o = &self.out;
        legs.iter().flat_map(|&k| (0..o.len() - 5).map(move |i| (o[i + 5].legs[k].impulse - o[i].legs[k].impulse) / 5e-3)).fold(f64::NEG_INFINITY, f64::max)
    }
    /// Peak of `f` over the legs and the samples outside the footpads' touchdown spikes: a
    /// sample is inside one when some leg's contact force exceeds twice its 5 ms mean (from the
    /// impulse, the window [t - 2 ms, t + 3 ms] shifted inside the record at its ends) plus
    /// 1 kN. Such spikes (up to MN, tens of microseconds: row 8) are sampled by chance; the
    /// chance decides the raw peak (case 6: 1.04 MN at 1.814 s from the step's interpolant,
    /// 176 kN at 1.907 s landing on the grid, both samples inside a touchdown), not the model.
    fn max_outside_spikes(&self, f: impl Fn(&touchdown_sim::LegOutputs) -> f64) -> f64 {
        let o = &self.out;
        let n = o.len();
        let mut best = f64::NEG_INFINITY;
        for i in 0..n {
            let a = i.saturating_sub(2).min(n - 6);
            let spike = (0..4).any(|k| o[i].legs[k].fn_ > 2.0 * (o[a + 5].legs[k].impulse - o[a].legs[k].impulse) / 5e-3 + 1e3);
            if !spike {
                best = o[i].legs.iter().map(&f).fold(best, f64::max);
            }
        }
        best
    }
    /// Earliest time after which the cabin speed stays below 0.01 m/s and its rate below
    /// 0.1 deg/s (the summary's settle time).
    fn settle_time(&self) -> f64 {
        let ok = |o: &Outputs| {
            let v = o.body_vel.iter().map(|x| x * x).sum::<f64>().sqrt();
            let w = o.body_omega.iter().map(|x| x * x).sum::<f64>().sqrt().to_degrees();
            v < 0.01 && w < 0.1
        };
        let last_bad = self.out.iter().rposition(|o| !ok(o)).expect("moves at first");
        assert!(last_bad + 1 < self.out.len(), "not settled by 10 s");
        self.out[last_bad + 1].time
    }
}

thread_local! {
    static MISMATCHES: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// `got` rounds to the document's `quoted` at `unit` (its last digit); mismatches are collected
/// and reported together at the end.
fn quoted(name: &str, got: f64, doc: f64, unit: f64) {
    let ok = (got - doc).abs() <= 0.5 * unit + 1e-12 * doc.abs();
    println!("  {name}: {got:.6} (docs/reproduction.md {doc}){}", if ok { "" } else { "  <-- MISMATCH" });
    if !ok {
        MISMATCHES.with(|m| m.borrow_mut().push(format!("{name}: measured {got}, the document says {doc}")));
    }
}

#[test]
fn reproduction_rows_3_4_6_7_8_11() {
    let runs: Vec<Run> = (1..=6).map(run_case).collect();
    let r = |c: usize| &runs[c - 1];
    let all = [0, 1, 2, 3];
    // Row 3: 2.45 m/s (case 3) gives larger contact forces and spring compression than 1.8 m/s
    // (case 1), with the same static stroke.
    println!("row 3:");
    let (l1, l3) = (r(1).peak_leg_load(&all), r(3).peak_leg_load(&all));
    let (s1, s3) = (r(1).max_over_legs(&all, |l| l.spring_force), r(3).max_over_legs(&all, |l| l.spring_force));
    let (st1, st3) = (r(1).out.last().unwrap().legs[0].stroke, r(3).out.last().unwrap().legs[0].stroke);
    quoted("case 3 peak leg load, kN", l3 * 1e-3, 233.3, 0.1);
    quoted("case 1 peak leg load, kN", l1 * 1e-3, 164.6, 0.1);
    quoted("case 3 peak spring force, kN", s3 * 1e-3, 179.2, 0.1);
    quoted("case 1 peak spring force, kN", s1 * 1e-3, 114.5, 0.1);
    quoted("case 1 stroke at 10 s, mm", st1 * 1e3, 136.7, 0.1);
    quoted("case 3 stroke at 10 s, mm", st3 * 1e3, 136.7, 0.1);
    assert!(l3 > 1.2 * l1 && s3 > 1.2 * s1, "the faster landing loads the legs more");
    // Row 4: 1-2-1 (case 4) gives larger peak contact and joint forces than 2-2 (cases 5, 6).
    println!("row 4:");
    let l4 = r(4).peak_leg_load(&[1, 3]);
    let (l5, l6) = (r(5).peak_leg_load(&all), r(6).peak_leg_load(&all));
    let mj = |c: usize| r(c).max_over_legs(&all, |l| l.main_joint_force);
    quoted("case 4 peak leg load (legs 2/4), kN", l4 * 1e-3, 158.2, 0.1);
    quoted("case 5 peak leg load, kN", l5 * 1e-3, 127.9, 0.1);
    quoted("case 6 peak leg load, kN", l6 * 1e-3, 133.2, 0.1);
    quoted("case 4 peak main-joint force, kN", mj(4) * 1e-3, 159.8, 0.1);
    quoted("case 5 peak main-joint force, kN", mj(5) * 1e-3, 143.4, 0.1);
    quoted("case 6 peak main-joint force, kN", mj(6) * 1e-3, 157.7, 0.1);
    assert!(l4 > l5.max(l6) && mj(4) > mj(5).max(mj(6)), "1-2-1 loads the legs more than 2-2");
    // Row 6: the auxiliary-strut reaction, of the order of the contact force (outside the
    // touchdown spikes, whose samples are chance: see max_outside_spikes).
    println!("row 6:");
    let aux: Vec<f64> = (1..=6).map(|c| r(c).max_outside_spikes(|l| l.aux_joint_force)).collect();
    println!("  peak aux joint force per case outside the spikes, kN: {:?}", aux.iter().map(|a| (a * 1e-2).round() * 0.1).collect::<Vec<_>>());
    // of the order of the contact force: the peak 5 ms leg load of the same case
    for c in 1..=6 {
        let ratio = aux[c - 1] / r(c).peak_leg_load(&all);
        assert!((0.2..2.0).contains(&ratio), "case {c}: peak aux joint force / peak leg load = {ratio}");
    }
    let (amin, amax) = (aux.iter().cloned().fold(f64::INFINITY, f64::min), aux.iter().cloned().fold(0.0, f64::max));
    // The statistic does not depend on where the samples fall inside the steps: case 6
    // landing on every sample (advance_exactly_to: other internal steps, other touchdown
    // instants by microseconds) gives the same peak (measured 1.0e-6 apart; bound 5e-6), while its raw peak is 176 kN
    // against the interpolated run's 1.04 MN.
    let exact6 = {
        let mut sim = Simulation::new(&setup(6, &[])).unwrap();
        let mut out = vec![*sim.outputs()];
        for &t in &grid(1e-3, 10.0) {
            sim.advance_exactly_to(t).unwrap();
            out.push(*sim.outputs());
        }
        Run { out }
    };
    let (raw_i, raw_e) = (r(6).max_over_legs(&all, |l| l.aux_joint_force), exact6.max_over_legs(&all, |l| l.aux_joint_force));
    let (sp_i, sp_e) = (aux[5], exact6.max_outside_spikes(|l| l.aux_joint_force));
    println!(
        "  case 6 peak aux joint force: raw {:.1} kN (interpolated) vs {:.1} kN (on the grid); outside the spikes {:.2} vs {:.2} kN ({:+.2e})",
        raw_i * 1e-3,
        raw_e * 1e-3,
        sp_i * 1e-3,
        sp_e * 1e-3,
        sp_i / sp_e - 1.0
    );
    assert!((sp_i / sp_e - 1.0).abs() < 5e-6, "outside the spikes the peaks agree: {sp_i} vs {sp_e}");
    quoted("smallest peak aux joint force of the six cases, kN", amin * 1e-3, 43.0, 1.0);
    quoted("largest peak aux joint force of the six cases, kN", amax * 1e-3, 141.0, 1.0);
    // Row 7: the 2-2 cases oscillate laterally more; the contact forces settle to steady,
    // unequal values under the wind (downwind leg 3 highest).
    println!("row 7:");
    let over = |c: usize| r(c).out.iter().map(|o| o.body_vel[0]).fold(f64::NEG_INFINITY, f64::max);
    quoted("case 4 lateral velocity overshoot, m/s", over(4), 0.14, 0.01);
    quoted("case 5 lateral velocity overshoot, m/s", over(5), 0.74, 0.01);
    quoted("case 6 lateral velocity overshoot, m/s", over(6), 0.66, 0.01);
    assert!(over(5) > 3.0 * over(4) && over(6) > 3.0 * over(4));
    let fin = r(4).out.last().unwrap();
    for (k, want) in [19.0, 22.7, 27.6, 22.7].iter().enumerate() {
        quoted(&format!("case 4 steady Fn leg {}, kN", k + 1), fin.legs[k].fn_ * 1e-3, *want, 0.1);
    }
    assert!(fin.legs[2].fn_ > fin.legs[1].fn_.max(fin.legs[3].fn_) && fin.legs[1].fn_ > fin.legs[0].fn_, "downwind leg 3 highest");
    // Row 8: the first contact is a spike that 1 ms samples of the raw force miss; the leg
    // load from the impulse captures it.
    println!("row 8:");
    let raw1 = r(1).max_over_legs(&all, |l| l.fn_);
    quoted("case 1 raw Fn peak at 1 ms samples, kN", raw1 * 1e-3, 75.9, 0.1);
    // the spike (several MN over tens of microseconds) carries most of the first 5 ms' impulse
    assert!(l1 > 2.0 * raw1, "the 1 ms samples miss the spike: raw {raw1} N, leg load {l1} N");
    // Row 11: settle times.
    println!("row 11:");
    let st: Vec<f64> = (1..=6).map(|c| r(c).settle_time()).collect();
    println!("  settle times {st:?} s");
    let (tmin, tmax) = (st.iter().cloned().fold(f64::INFINITY, f64::min), st.iter().cloned().fold(0.0, f64::max));
    quoted("shortest settle time, s", tmin, 4.1, 0.1);
    quoted("longest settle time, s", tmax, 5.2, 0.1);
    let bad = MISMATCHES.with(|m| m.borrow().clone());
    assert!(bad.is_empty(), "docs/reproduction.md disagrees with this build:\n{}", bad.join("\n"));
}
