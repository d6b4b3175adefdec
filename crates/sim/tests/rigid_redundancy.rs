//! Redundant constraints: the paper's leg joints leave 28 dependent equations, which the solver
//! finds; the redundant topology and a hand-reduced non-redundant one give the same motion; the
//! full constraint set (dependent rows included) holds at every output sample.
//!
//! Run: `cargo test --release --test rigid_redundancy -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use touchdown_model::lander::{Lander, BODIES};
use touchdown_model::vehicle::Vehicle;
use touchdown_sim::{SimOptions, Simulation, Topology};

#[test]
fn dependent_rows_found() {
    let v = Vehicle::reference();
    let (l, _) = Lander::new(&v, Topology::Redundant).unwrap();
    let (lr, _) = Lander::new(&v, Topology::Reduced).unwrap();
    println!(
        "redundant: {} full rows, {} independent, {} dependent; reduced: {} full rows, {} dependent",
        l.full_rows().len(),
        l.active().len(),
        l.dependent_rows(),
        lr.full_rows().len(),
        lr.dependent_rows()
    );
    assert_eq!(l.dependent_rows(), 28);
    assert_eq!(l.full_rows().len(), 4 * (5 + 5 + 5 + 4 + 5));
    assert_eq!(l.active().len(), 4 * 17);
    for leg in l.legs() {
        assert_eq!(leg.n_dependent, 7);
    }
    assert_eq!(lr.dependent_rows(), 0);
    assert_eq!(lr.active().len(), 4 * 17);
    // 13 bodies x 6 - 68 = 10 degrees of freedom.
    assert_eq!(6 * BODIES - l.active().len(), 10);
}

/// Generalized coordinates and velocities of all bodies.
fn body_state(sim: &Simulation) -> Vec<f64> {
    let l = sim.lander();
    let mut x = Vec::new();
    for b in 0..BODIES {
        let k = l.kin(b);
        x.extend(k.r.iter().chain(k.th.iter()).chain(k.rd.iter()).chain(k.thd.iter()));
    }
    x
}

/// Max |a - b| / (1 + |a|) over all components.
fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / (1.0 + x.abs())).fold(0.0, f64::max)
}

/// (max |dq| over positions and angles, max |dv| over velocities and angle rates).
fn split_diff(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut p, mut v) = (0.0f64, 0.0f64);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if i % 12 < 6 {
            p = p.max((x - y).abs());
        } else {
            v = v.max((x - y).abs());
        }
    }
    (p, v)
}

/// Compare the two topologies on case 4 at the output times; returns (max rel diff of body
/// states, max |stroke diff| m, max rel |spring force diff|, max rel |Fn diff|, max joint-force
/// rel diffs [B, aux, C], max constraint violation of each run).
type Comparison = ([f64; 4], [f64; 3], (f64, f64), (f64, f64, f64));

fn compare(extra: &[(&str, &str)], opts_red: SimOptions, opts_min: SimOptions, times: &[f64]) -> Comparison {
    let s = setup(4, extra);
    let mut a = sim_with(&s, &opts_red);
    let mut b = sim_with(&s, &opts_min);
    let (mut dq, mut ds, mut dsf, mut dfn) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut dj = [0.0f64; 3];
    let (mut va, mut vb) = (0.0f64, 0.0f64);
    let mut dpv = (0.0f64, 0.0f64);
    let mut vmax = 0.0f64;
    let (mut pk_sf, mut pk_fn) = (0.0f64, 0.0f64);
    for &t in times {
        // Both land on the samples (the topologies compared on their integrators' states).
        a.advance_exactly_to(t).unwrap();
        b.advance_exactly_to(t).unwrap();
        let (xa, xb) = (body_state(&a), body_state(&b));
        dq = dq.max(rel_diff(&xa, &xb));
        let (p, v) = split_diff(&xa, &xb);
        if p > dpv.0 || v > dpv.1 {
            dpv = (dpv.0.max(p), dpv.1.max(v));
        }
        vmax = vmax.max(xa.iter().enumerate().filter(|(i, _)| i % 12 >= 6).map(|(_, x)| x.abs()).fold(0.0, f64::max));
        va = va.max(a.lander_frontier().max_constraint_violation());
        vb = vb.max(b.lander_frontier().max_constraint_violation());
        for k in 0..4 {
            let (la, lb) = (&a.outputs().legs[k], &b.outputs().legs[k]);
            ds = ds.max((la.stroke - lb.stroke).abs());
            dsf = dsf.max((la.spring_force - lb.spring_force).abs());
            dfn = dfn.max((la.fn_ - lb.fn_).abs());
            pk_sf = pk_sf.max(la.spring_force.abs());
            pk_fn = pk_fn.max(la.fn_.abs());
            for (d, (x, y)) in dj.iter_mut().zip([
                (la.main_joint_force, lb.main_joint_force),
                (la.aux_joint_force, lb.aux_joint_force),
                (la.foot_joint_force, lb.foot_joint_force),
            ]) {
                *d = d.max((x - y).abs() / (1.0 + x.abs()));
            }
        }
    }
    println!(
        "  split: max |dq| positions/angles = {:.3e} (m, rad), max |dv| = {:.3e} (m/s, rad/s), largest |v| component seen {vmax:.3} -> {:.3e} relative to it",
        dpv.0,
        dpv.1,
        dpv.1 / vmax
    );
    ([dq, ds, dsf / pk_sf, dfn / pk_fn], dj, (va, vb), (dpv.0, dpv.1, vmax))
}

const TOL: &str = "1e-6";

#[test]
fn reduced_topology_same_motion_fixed_steps() {
    let h = 1e-5;
    let mk = |topology| SimOptions { topology, fixed_step: Some(h), ..SimOptions::default() };
    let times = grid(1e-3, 0.05);
    let ([dq, ds, dsf, dfn], dj, (va, vb), (dp, dv, vmax)) = compare(&[("solver.tolerance", TOL)], mk(Topology::Redundant), mk(Topology::Reduced), &times);
    println!("fixed step h = {h} s, case 4, 0..50 ms (leg 1 touchdown), 1 ms samples: max rel diff of all body q and q_dot = {dq:.3e}; strokes {ds:.3e} m; spring force diff / its peak {dsf:.3e}; Fn diff / its peak (raw samples) {dfn:.3e}");
    println!(
        "  joint reactions rel diff (B, aux, C): {:.3e} {:.3e} {:.3e} (min-norm multipliers of different joint sets: reported, not asserted)",
        dj[0], dj[1], dj[2]
    );
    println!("  max constraint violation: redundant {va:.3e}, reduced {vb:.3e}");
    // 1e-9 relative to the scale of each kind of quantity (positions: 1 m; velocities: the
    // largest speed in the run: 1e-8, the Newton iteration stopping at 1 % of the 1e-6
    // tolerance, its velocity test 10 times looser). Per component with 1 + |x| the figure
    // printed above is reported.
    assert!(dp < 1e-9, "positions/angles differ by {dp:e}");
    assert!(dv < 1e-8 * vmax, "velocities differ by {dv:e} (largest speed {vmax})");
    assert!(ds < 1e-9, "strokes differ by {ds:e} m");
    // Forces amplify velocity differences (contact damping 1e7 N s/m): 1e-6 of their peaks.
    assert!(dsf < 1e-6 && dfn < 1e-6, "forces differ: spring {dsf:e}, Fn {dfn:e} of their peaks");
    assert!(va < 1e-9 && vb < 1e-9);
}

#[test]
fn reduced_topology_same_motion_adaptive_steps() {
    let mk = |topology| SimOptions { topology, ..SimOptions::default() };
    let times = grid(1e-3, 0.5);
    let ([dq, ds, dsf, dfn], dj, (va, vb), _) = compare(&[], mk(Topology::Redundant), mk(Topology::Reduced), &times);
    println!("adaptive steps (tol 1e-6), case 4, 0..0.5 s, 1 ms samples: max rel diff of all body q and q_dot = {dq:.3e}; strokes {ds:.3e} m; spring force diff / its peak {dsf:.3e}; Fn diff / its peak (raw samples) {dfn:.3e}");
    println!("  joint reactions rel diff (B, aux, C): {:.3e} {:.3e} {:.3e}", dj[0], dj[1], dj[2]);
    println!("  max constraint violation: redundant {va:.3e}, reduced {vb:.3e}");
    // Within the integration tolerance: a local tolerance of 1e-6 through four impacts.
    assert!(dq < 1e-4, "body states differ by {dq:e}");
    assert!(ds < 1e-4, "strokes differ by {ds} m");
    assert!(va < 1e-9 && vb < 1e-9);
}

/// The full constraint set holds to 1e-9 at every 10 ms sample of every case over 10 s.
#[test]
fn constraints_hold_at_every_sample_all_cases() {
    for case in 1..=6 {
        let mut sim = Simulation::new(&setup(case, &[])).unwrap();
        let mut worst: f64 = 0.0;
        run(&mut sim, &grid(0.01, 10.0), |s| worst = worst.max(s.lander_frontier().max_constraint_violation()));
        println!("case {case}: max constraint violation (all 96 rows incl. dependent) over 10 s = {worst:.3e}");
        assert!(worst < 1e-9, "case {case}: {worst:e}");
    }
}
