//! Convergence evidence: tightening the integrator tolerance tenfold (1e-6 -> 1e-7) changes the
//! peak stroke by 2e-5 to 3e-5 and the peak leg load (contact force averaged over a centred 5 ms
//! window, from `leg[k].impulse`) by ~1e-4 (README, docs/evidence-rigid.md): asserted at about
//! three times the measured figures (issue 13; the bounds were 0.5 % and 1 % before). Since
//! issue 12 the integrator steps at its own pace and the 0.25 ms samples come from its
//! interpolant: it takes 228 steps in case 1 where landing on every sample took ~2000, so the
//! figures are the integrator's own error at the tolerance (a tenth of a tolerance-sized error
//! on a 0.07-0.16 m stroke: 1.4e-6 to 3.5e-6 m), no longer that of a grid-forced step.
//!
//! Run: `cargo test --release --test rigid_convergence -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use touchdown_sim::Simulation;

/// Peak stroke and peak 5 ms leg load of each leg over the first 0.5 s (0.25 ms samples).
fn peaks(case: i32, tol: &str) -> ([f64; 4], [f64; 4], u64) {
    let s = setup(case, &[("solver.tolerance", tol)]);
    let mut sim = Simulation::new(&s).unwrap();
    let out = record(&mut sim, &grid(2.5e-4, 0.5));
    let mut stroke = [0.0f64; 4];
    let mut load = [0.0f64; 4];
    for k in 0..4 {
        stroke[k] = out.iter().map(|o| o.legs[k].stroke).fold(f64::NEG_INFINITY, f64::max);
        load[k] = peak(&leg_load(&out, k, 5e-3));
    }
    (stroke, load, sim.stats().steps)
}

fn tenfold(case: i32, loose: &str, tight: &str, stroke_bound: f64, load_bound: f64) {
    let (s6, l6, n6) = peaks(case, loose);
    let (s7, l7, n7) = peaks(case, tight);
    println!("case {case}, first 0.5 s: tol {loose} ({n6} steps) vs {tight} ({n7} steps)");
    for k in 0..4 {
        let ds = s7[k] / s6[k] - 1.0;
        let dl = l7[k] / l6[k] - 1.0;
        println!("  leg {}: peak stroke {:.6} -> {:.6} m ({ds:+.3e}); peak 5 ms leg load {:.1} -> {:.1} N ({dl:+.3e})", k + 1, s6[k], s7[k], l6[k], l7[k]);
        assert!(ds.abs() < stroke_bound, "leg {}: peak stroke changes by {ds:e} (bound {stroke_bound:e})", k + 1);
        assert!(dl.abs() < load_bound, "leg {}: peak leg load changes by {dl:e} (bound {load_bound:e})", k + 1);
    }
}

#[test]
fn tolerance_tenfold_case1() {
    // measured: strokes 2.03e-5, leg loads 4.5e-6 (the peak sits on a smooth maximum)
    tenfold(1, "1e-6", "1e-7", 6e-5, 1.5e-5);
}

#[test]
fn tolerance_tenfold_case4() {
    // measured: strokes 3.2e-5, leg loads 1.46e-4 (leg 1: its 5 ms window straddles the first
    // contact's spike, which the tolerance resolves differently)
    tenfold(4, "1e-6", "1e-7", 1e-4, 5e-4);
}

/// Supplementary: the same measure one decade looser, 1e-5 -> 1e-6.
#[test]
fn tolerance_tenfold_from_1e5_case4() {
    // measured: strokes 2.5e-5, leg loads 6.1e-4
    tenfold(4, "1e-5", "1e-6", 1e-4, 2e-3);
}

#[test]
fn tolerance_tenfold_from_1e5_case1() {
    // measured: strokes 8.8e-5 (4.3 times the decade below: the method's tol^(2/3)), leg loads 4.9e-5
    tenfold(1, "1e-5", "1e-6", 3e-4, 2e-4);
}
