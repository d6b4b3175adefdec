//! Landing evidence of the rigid model: case 1 settles on the static solution; the touchdown
//! order of cases 4-6; legs 2 and 4 of case 4 carry the same loads; no tip-over and no bottoming
//! in any case.
//!
//! Run: `cargo test --release --test rigid_landing -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use touchdown_sim::{Outputs, Simulation};

/// Static stroke implied by the spring table and the leg kinematics (vehicle.md section 3), m.
const STATIC_STROKE: f64 = 0.1368;

#[test]
fn case1_settles_on_the_static_solution() {
    let s = setup(1, &[]);
    let mut sim = Simulation::new(&s).unwrap();
    sim.advance_to(10.0).unwrap();
    let o = sim.outputs();
    let weight = TOTAL_MASS * G;
    let fns: Vec<f64> = o.legs.iter().map(|l| l.fn_).collect();
    let strokes: Vec<f64> = o.legs.iter().map(|l| l.stroke).collect();
    let (fmin, fmax) = (fns.iter().cloned().fold(f64::INFINITY, f64::min), fns.iter().cloned().fold(0.0, f64::max));
    let fmean = fns.iter().sum::<f64>() / 4.0;
    println!(
        "case 1 at 10 s: fn.total = {:.2} N, weight = {weight:.2} N, ratio - 1 = {:+.3e}; legs Fn = {fns:.2?} N, spread (max-min)/mean = {:.3e}; strokes = {strokes:.5?} m, vs 0.1368: {:+.3e} .. {:+.3e}; penetration {:.3} mm; |v| = {:.2e} m/s",
        o.fn_total,
        o.fn_total / weight - 1.0,
        (fmax - fmin) / fmean,
        strokes.iter().cloned().fold(f64::INFINITY, f64::min) / STATIC_STROKE - 1.0,
        strokes.iter().cloned().fold(f64::NEG_INFINITY, f64::max) / STATIC_STROKE - 1.0,
        o.legs[0].penetration * 1e3,
        V(o.body_vel).norm(),
    );
    // Measured +2.1e-5: the vehicle still sinks a little as the footpads creep outwards
    // (|v| = 5.3e-4 m/s at 10 s); bound 1e-4, five times that.
    assert!((o.fn_total / weight - 1.0).abs() < 1e-4, "total normal force {} vs weight {weight}", o.fn_total);
    // The four legs are equal by symmetry (case 1 is axisymmetric up to the legs' 90 deg
    // spacing): measured spread 1.3e-12 with faer's LU, 1.9e-11 with the fixed-order LU kernel
    // (round-off: the legs' blocks hold the sines and cosines of their azimuths, so the legs see
    // different rounding); bound 5e-11.
    assert!((fmax - fmin) / fmean < 5e-11, "legs unequal: {fns:?}");
    // vehicle.md's 0.1368 m is rounded to 0.1 mm (3.7e-4 relative) and assumes no friction force
    // left; measured -8.6e-4 (the feet still creep): bound 2e-3.
    for (k, s) in strokes.iter().enumerate() {
        assert!((s / STATIC_STROKE - 1.0).abs() < 2e-3, "leg {} stroke {s} vs {STATIC_STROKE}", k + 1);
    }
}

#[allow(non_snake_case)]
fn V(a: [f64; 3]) -> touchdown_core::math::V3 {
    touchdown_core::math::V3::from(a)
}

/// Output times: every `fine` s over the first 20 ms (touchdown of the first legs at t = 0+),
/// then every `dt` s to `t_end`.
fn touchdown_grid(fine: f64, dt: f64, t_end: f64) -> Vec<f64> {
    let mut times = grid(fine, 0.02);
    times.extend(grid(dt, t_end - 0.02).iter().map(|t| 0.02 + t));
    times
}

/// First-contact time of each leg: the first sample at which its contact impulse is positive or
/// it is in contact (resolution: the sample spacing), over the first `t_end` seconds.
fn first_contacts(case: i32, fine: f64, dt: f64, t_end: f64) -> [f64; 4] {
    let s = setup(case, &[]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut first = [f64::NAN; 4];
    run(&mut sim, &touchdown_grid(fine, dt, t_end), |s| {
        let o = s.outputs();
        for k in 0..4 {
            if first[k].is_nan() && (o.legs[k].in_contact || o.legs[k].impulse > 0.0) {
                first[k] = o.time;
            }
        }
    });
    assert!(first.iter().all(|t| t.is_finite()), "case {case}: not all legs touched within {t_end} s: {first:?}");
    first
}

#[test]
fn case4_lands_1_2_1() {
    let dt = 1e-3;
    let t = first_contacts(4, 1e-5, dt, 0.6);
    println!("case 4 first contacts (resolution 1e-5 s to 20 ms, then {dt} s): legs 1..4 at {t:.5?} s; |t2 - t4| = {:.1e} s", (t[1] - t[3]).abs());
    assert!(t[0] < t[1] - 5.0 * dt && t[0] < t[3] - 5.0 * dt, "leg 1 first");
    assert!((t[1] - t[3]).abs() <= dt, "legs 2 and 4 together");
    assert!(t[2] > t[1].max(t[3]) + 5.0 * dt, "leg 3 last");
}

fn two_two(case: i32, dt: f64) {
    let t = first_contacts(case, 1e-5, dt, 0.6);
    println!(
        "case {case} first contacts (resolution 1e-5 s to 20 ms, then {dt} s): legs 1..4 at {t:.5?} s; |t1 - t4| = {:.1e} s, |t2 - t3| = {:.1e} s",
        (t[0] - t[3]).abs(),
        (t[1] - t[2]).abs()
    );
    let first_pair = t[0].max(t[3]);
    let second_pair = t[1].min(t[2]);
    assert!(first_pair + 5.0 * dt < second_pair, "legs 1 and 4 before legs 2 and 3");
    assert!((t[0] - t[3]).abs() < 5e-3, "legs 1 and 4 within a few ms");
    if case == 5 {
        // Mirror-symmetric about the vertical plane through the velocity: pairs exactly together.
        // (Within one sample: `dt` up to the rounding of the difference of two sample times.)
        assert!((t[0] - t[3]).abs() <= 1e-5 && (t[1] - t[2]).abs() <= dt * (1.0 + 1e-9), "case 5 pairs together");
    }
}

#[test]
fn case5_lands_2_2() {
    two_two(5, 1e-3);
}

#[test]
fn case6_lands_2_2() {
    two_two(6, 1e-3);
}

/// The same touchdown-order measurement at 0.1 ms output spacing (interface-level use: an FMU
/// master stepping at 0.1 ms). Exposes the event-relocation failure of the integrator (see
/// docs/evidence-rigid.md): the run must complete.
#[test]
fn case5_lands_2_2_at_fine_output_spacing() {
    two_two(5, 1e-4);
}

/// Case 4 outputs: every 0.5 ms over the first 1 s, then every 2.5 ms to 10 s (so the centred
/// 5 ms window of the leg load has samples at both ends everywhere).
fn case4_history() -> Vec<Outputs> {
    let s = setup(4, &[]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut times = grid(5e-4, 1.0);
    times.extend(grid(2.5e-3, 9.0).iter().map(|t| 1.0 + t));
    record(&mut sim, &times)
}

#[test]
fn case4_legs_2_and_4_carry_the_same_loads() {
    let h = case4_history();
    let l2 = leg_load(&h, 1, 5e-3);
    let l4 = leg_load(&h, 3, 5e-3);
    assert_eq!(l2.len(), l4.len());
    let pk = peak(&l2).max(peak(&l4));
    let dload = l2.iter().zip(&l4).map(|(a, b)| (a.1 - b.1).abs()).fold(0.0, f64::max);
    println!("case 4 legs 2/4: peak 5 ms leg load {pk:.1} N, max |difference| {dload:.3e} N = {:.3e} of the peak", dload / pk);
    // Legs 2 and 4 are mirror images (case 4 is symmetric about the x-z plane: pitch about y,
    // velocity and wind along x); they differ by round-off amplified by the stiff contact.
    // Measured 3.0e-8 of the peak for the 5 ms leg load; bounds below about 3x each series'
    // figure (measured: Fn 4.3e-7, spring 6.3e-9, main joint 2.3e-8, aux joint 5.8e-7, foot
    // joint 3.1e-8). Before issue 13 every bound was 1 %.
    assert!(dload < 1e-7 * pk, "leg loads differ by {dload} N (peak {pk} N)");
    type Get = fn(&touchdown_sim::LegOutputs) -> f64;
    let series: [(&str, Get, f64); 5] = [
        ("Fn (raw)", |l| l.fn_, 1.5e-6),
        ("springForce", |l| l.spring_force, 3e-8),
        ("mainJointForce", |l| l.main_joint_force, 1e-7),
        ("auxJointForce", |l| l.aux_joint_force, 2e-6),
        ("footJointForce", |l| l.foot_joint_force, 1e-7),
    ];
    for (name, get, bound) in series {
        let pk = h.iter().map(|o| get(&o.legs[1]).abs().max(get(&o.legs[3]).abs())).fold(0.0, f64::max);
        let d = h.iter().map(|o| (get(&o.legs[1]) - get(&o.legs[3])).abs()).fold(0.0, f64::max);
        println!("case 4 legs 2/4 {name}: peak {pk:.1} N, max |difference| {d:.3e} N = {:.3e} of the peak", d / pk);
        assert!(d < bound * pk, "{name}: legs 2 and 4 differ by {d} N = {:e} of the peak {pk} N (bound {bound:e})", d / pk);
    }
}

/// No tip-over, no bottoming, positive stability margin after touchdown, over 10 s; the cabin
/// never touches the ground and no angle coordinate is re-based.
fn stable(case: i32) {
    let s = setup(case, &[]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut min_margin = f64::INFINITY;
    let mut touched = false;
    let mut max_stroke: f64 = 0.0;
    run(&mut sim, &grid(0.01, 10.0), |s| {
        let o = s.outputs();
        assert!(!o.tipped_over, "case {case}: tipped over at {} s", o.time);
        assert_eq!(o.tipped_over_time, -1.0);
        assert_eq!(o.body_contact_fn, 0.0, "case {case}: the cabin stays clear of the ground");
        for (k, l) in o.legs.iter().enumerate() {
            assert!(!l.bottomed, "case {case}: leg {} bottomed at {} s", k + 1, o.time);
            max_stroke = max_stroke.max(l.stroke);
        }
        touched |= o.legs.iter().any(|l| l.impulse > 0.0);
        if touched {
            min_margin = min_margin.min(o.stability_margin);
        }
    });
    println!(
        "case {case} rigid: min stability margin after touchdown {min_margin:.3} m, max stroke {max_stroke:.4} m (s_max 0.30), tilt at 10 s {:.3} deg",
        sim.outputs().body_tilt_deg
    );
    assert!(touched);
    // Upright landings never re-base an angle coordinate (|theta2| <= 9.5 deg against the 45 deg
    // threshold): they run exactly the code path they ran before re-basing existed.
    assert_eq!(sim.lander().frames().switches, 0, "case {case}: no re-basing");
    // The claims themselves (no tip-over, no bottoming): margin > 0 and stroke < s_max are
    // the definitions, asserted with the figures beside them (min margin 1.97-2.41 m, largest
    // stroke 0.137-0.212 m; s_max 0.30 m).
    assert!(min_margin > 0.0, "case {case}: stability margin {min_margin}");
    assert!(max_stroke < 0.30);
    if case <= 3 {
        // The vertical cases end at the static stroke (vehicle.md 0.1368 m; measured -8.6e-4
        // relative at 10 s, see case1_settles_on_the_static_solution): their largest stroke is
        // the final one, within 2e-3 (a stroke beyond it would be a dynamic overshoot).
        assert!((max_stroke / STATIC_STROKE - 1.0).abs() < 2e-3, "case {case}: largest stroke {max_stroke} vs static {STATIC_STROKE}");
    }
}

macro_rules! stable_test {
    ($name:ident, $case:expr) => {
        #[test]
        fn $name() {
            stable($case);
        }
    };
}
stable_test!(no_tip_over_no_bottoming_case1, 1);
stable_test!(no_tip_over_no_bottoming_case2, 2);
stable_test!(no_tip_over_no_bottoming_case3, 3);
stable_test!(no_tip_over_no_bottoming_case4, 4);
stable_test!(no_tip_over_no_bottoming_case5, 5);
stable_test!(no_tip_over_no_bottoming_case6, 6);
