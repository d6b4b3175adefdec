//! A heaving deck (issue 13, item 3): after the landing the vehicle rides on a deck heaving
//! `z = A sin(w t)` (A = 0.3 m, 8 s period), driven as an FMU master drives it (deck z and vz set
//! at each 5 ms communication step). Oracles: the body follows the deck (its height above the
//! deck is the same at crests and troughs), and the deck carries `m (g + a_deck)` with
//! `a_deck = -A w^2 sin(w t)` (quasi-static: 0.125 Hz against the legs' Hz-range modes). The
//! deck's acceleration is 1.9 % of g, so a model that ignored the deck would fail the 0.3 % bound.
//!
//! Run: `cargo test --release -p touchdown-sim --test deck_heave -- --nocapture`.
mod rigid_common;

use rigid_common::*;
use std::f64::consts::PI;
use touchdown_sim::{Inputs, Simulation};

const A: f64 = 0.3;
const PERIOD: f64 = 8.0;
const H: f64 = 5e-3;

/// Mean of `a_deck = -A w^2 sin(w t)` over `[t0, t1]`, exact.
fn mean_deck_acc(t0: f64, t1: f64) -> f64 {
    let w = 2.0 * PI / PERIOD;
    A * w * ((w * t1).cos() - (w * t0).cos()) / (t1 - t0)
}

#[test]
fn vehicle_rides_a_heaving_deck_and_the_deck_carries_m_g_plus_a() {
    let w = 2.0 * PI / PERIOD;
    let s = setup(1, &[]);
    let mut sim = Simulation::new(&s).unwrap();
    let n = (22.0 / H).round() as usize;
    // (time, FnTotalMean over the step, body z - deck z at the step end)
    let mut hist = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * H;
        let mut inp = Inputs::default();
        inp.deck_pos[2] = A * (w * t).sin();
        inp.deck_vel[2] = A * w * (w * t).cos();
        sim.set_inputs(inp).unwrap();
        sim.advance_to((i + 1) as f64 * H).unwrap();
        let o = sim.outputs();
        let te = (i + 1) as f64 * H;
        let deck_z = A * (w * t).sin() + A * w * (w * t).cos() * H;
        assert!(o.legs.iter().all(|l| l.penetration < 0.05), "t = {te}: penetration");
        hist.push((te, o.fn_total_mean, o.body_pos[2] - deck_z));
    }
    // Crests (a_deck = -A w^2) at t = 2 + 8 k, troughs at 6 + 8 k; from 10 s on the landing has
    // settled (settle time 4.1-5.2 s in the paper's cases).
    let mut rel = Vec::new();
    let mut heights = Vec::new();
    let (mut forces, mut accs) = (Vec::new(), Vec::new());
    for (name, tc) in [("crest", 10.0), ("trough", 14.0), ("crest", 18.0)] {
        let half = 0.25;
        let sel: Vec<&(f64, f64, f64)> = hist.iter().filter(|p| p.0 > tc - half + 1e-9 && p.0 <= tc + half + 1e-9).collect();
        // FnTotalMean of each step is the exact mean over the step: their mean is the mean
        // force over the window (t_c - half, t_c + half].
        let f = sel.iter().map(|p| p.1).sum::<f64>() / sel.len() as f64;
        let a = mean_deck_acc(tc - half, tc + half);
        let want = TOTAL_MASS * (G + a);
        let hgt = sel.iter().map(|p| p.2).sum::<f64>() / sel.len() as f64;
        println!("{name} t = {tc} s: mean FnTotal over +-{half} s {f:.2} N, m (g + a_deck) = {want:.2} N (a_deck {a:+.4} m/s^2): {:+.3e}; body z above the deck {hgt:.6} m", f / want - 1.0);
        rel.push(f / want - 1.0);
        forces.push(f);
        accs.push(a);
        heights.push(hgt);
    }
    let dh = heights.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - heights.iter().cloned().fold(f64::INFINITY, f64::min);
    println!("body height above the deck varies by {dh:.3e} m over crests and trough (deck travel {} m)", 2.0 * A);
    // Measured -1.9e-4, +2.1e-4, -2.1e-4 (the legs' slow creep and the step-wise linear deck
    // path); bound 1e-3, five times that (issue 13 asked for 0.3 %). Ignoring the deck would be
    // off by 1.9 %.
    for r in &rel {
        assert!(r.abs() < 1e-3, "carried force vs m (g + a_deck): {rel:?}");
    }
    // The body rides 0.6 m up and down with the deck; its height above the deck changes only by
    // the legs' extra compression under the 3.8 % larger load at the trough (measured 8.1 mm);
    // bound 2 cm.
    assert!(dh < 2e-2, "the body follows the deck: {heights:?}");
    // and the force differs between crest and trough by m (a_trough - a_crest) (3.45 kN, 3.8 %
    // of the weight), which a deck ignored would not give: measured +1.1 %, bound 5 %.
    let (df, want) = (forces[1] - forces[0], TOTAL_MASS * (accs[1] - accs[0]));
    println!("trough - crest: {df:.1} N vs m (a_trough - a_crest) {want:.1} N ({:+.3e})", df / want - 1.0);
    assert!((df / want - 1.0).abs() < 0.05, "crest-trough force difference {df} N vs {want} N");
}
