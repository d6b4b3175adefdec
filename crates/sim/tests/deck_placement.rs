//! The vehicle is placed relative to the deck pose in force at t = 0 (interface.md
//! `init.clearance`): the lowest footpad sphere starts exactly `init.clearance` above the deck
//! plane, with no penetration, whatever the deck's height and tilt; the initial velocities stay in
//! G. The oracle is geometry (the plane's signed distance) and translation invariance: a deck raised
//! by a pure height offset gives the same landing as level ground at z = 0.
//!
//! Before the fix the FMU built its simulation with default inputs and applied the deck inputs
//! afterwards: deck.z = 0.2 m put the footpads 0.2 m inside the deck (FnTotal 88 MN at t = 0 with
//! the rigid model); the FMU-level test is fmu-tests/test_simulate.py::test_vehicle_is_placed_on_the_initial_deck_pose.
mod rigid_common;

use rigid_common::setup;
use touchdown_sim::{Inputs, SimOptions, Simulation};

fn deck(z: f64, roll: f64, pitch: f64) -> Inputs {
    Inputs { deck_pos: [0.0, 0.0, z], deck_rpy: [roll, pitch, 0.0], ..Inputs::default() }
}

#[test]
fn lowest_footpad_starts_init_clearance_above_any_deck_pose() {
    let three = 3f64.to_radians();
    for clearance in ["0", "0.05"] {
        let s = setup(0, &[("init.clearance", clearance)]);
        let c: f64 = clearance.parse().unwrap();
        for z in [-0.5, 0.0, 0.2, 1.0] {
            for (roll, pitch) in [(0.0, 0.0), (three, 0.0), (0.0, three), (three, three)] {
                let mut sim = Simulation::with_inputs(&s, deck(z, roll, pitch)).unwrap();
                let gaps = sim.footpad_gaps();
                let low = gaps.iter().copied().fold(f64::INFINITY, f64::min);
                // Placement is a shift along z by (clearance - gap) / n_z: exact up to the
                // round-off of positions of a few metres (measured <= 4e-16 m).
                assert!((low - c).abs() < 1e-12, "z {z}, roll {roll}, pitch {pitch}: lowest gap {low} m, clearance {c} m");
                let o = sim.outputs();
                for (k, l) in o.legs.iter().enumerate() {
                    assert!(gaps[k] >= c - 1e-12, "leg {}: gap {} below the clearance", k + 1, gaps[k]);
                    assert!(
                        l.penetration == 0.0 && l.fn_ == 0.0 && !l.in_contact,
                        "z {z}, roll {roll}: leg {} penetrates {} m, Fn {} N",
                        k + 1,
                        l.penetration,
                        l.fn_
                    );
                }
                assert_eq!(o.fn_total, 0.0);
                assert_eq!(o.energy.residual, 0.0);
                // The initial velocities stay in G.
                assert!((o.body_vel[2] - s.run.init_v[2]).abs() < 1e-12 && o.body_vel[0].abs() < 1e-12);
                // A tilted deck: one footpad (or two, about the tilt axis) at the clearance.
                if roll != 0.0 || pitch != 0.0 {
                    let higher = gaps.iter().filter(|&&g| g > c + 1e-3).count();
                    assert!(higher >= 2, "tilted deck: gaps {gaps:?}");
                }
            }
        }
    }
    // The flexible model is placed the same way (modal coordinates start at 0).
    let mut c = touchdown_sim::config::Config::reference();
    c.set_from_str("modes", "3").unwrap();
    let mut sim = Simulation::with_inputs(&c.resolve().unwrap(), deck(0.2, three, -three)).unwrap();
    let low = sim.footpad_gaps().iter().copied().fold(f64::INFINITY, f64::min);
    assert!(low.abs() < 1e-12 && low >= 0.0 && sim.outputs().fn_total == 0.0, "flexible: lowest gap {low}");
}

/// A pure height offset of the deck is a translation of the whole problem along gravity: the
/// strokes must be the same as on level ground at z = 0. Fixed steps (the error control scales
/// its tolerance with |q|, so adaptive step sequences differ at the tolerance level), through
/// touchdown and the first compression, 0.3 s. Measured difference: 7e-11 m (round-off of positions
/// offset by up to 1 m); bound 1e-9 m (issue 9).
#[test]
fn a_height_offset_of_the_deck_gives_the_strokes_of_level_ground() {
    let s = setup(0, &[]);
    let opts = SimOptions { fixed_step: Some(2e-5), ..SimOptions::default() };
    let mut level = Simulation::build(&s, deck(0.0, 0.0, 0.0), &opts).unwrap();
    let mut maxd = 0.0f64;
    for dz in [-0.5, 0.2, 1.0] {
        let mut raised = Simulation::build(&s, deck(dz, 0.0, 0.0), &opts).unwrap();
        let z0 = level.outputs().body_pos[2];
        assert!((raised.outputs().body_pos[2] - z0 - dz).abs() < 1e-12);
        let mut lv = level.clone();
        let mut peak = 0.0f64;
        for i in 1..=300 {
            let t = i as f64 * 1e-3;
            lv.advance_to(t).unwrap();
            raised.advance_to(t).unwrap();
            for k in 0..4 {
                let (a, b) = (lv.outputs().legs[k].stroke, raised.outputs().legs[k].stroke);
                maxd = maxd.max((a - b).abs());
                peak = peak.max(a);
            }
        }
        assert!(peak > 0.05, "the legs compressed ({peak} m)");
    }
    eprintln!("largest stroke difference {maxd:e} m");
    assert!(maxd < 1e-9, "height offset changes the strokes by {maxd} m");
    let _ = &mut level;
}
