//! State round trips mid-run: save/restore and serialize/deserialize at 0.02 s of case 4 (leg 1
//! in contact), then continuing gives bit-identical outputs to an uninterrupted run; corrupt bytes
//! are rejected and leave the simulation unchanged.
//!
//! Run: `cargo test --release --test rigid_state -- --nocapture`.
mod rigid_common;

use rigid_common::*;
use touchdown_sim::{Outputs, SimOptions, Simulation, Topology};

const T_SAVE: f64 = 0.02;

fn later_times() -> Vec<f64> {
    grid(0.005, 0.3).into_iter().filter(|&t| t > T_SAVE + 1e-12).collect()
}

/// A simulation of case 4 advanced to the save time.
fn at_save_time() -> Simulation {
    let mut sim = Simulation::new(&setup(4, &[])).unwrap();
    sim.advance_to(T_SAVE).unwrap();
    assert!(sim.outputs().legs[0].in_contact, "leg 1 in contact at the save time");
    sim
}

/// Uninterrupted run: the outputs at the save time and at the later times.
fn reference_run() -> (Outputs, Vec<Outputs>) {
    let mut sim = at_save_time();
    let snap = *sim.outputs();
    let out: Vec<Outputs> = later_times()
        .iter()
        .map(|&t| {
            sim.advance_to(t).unwrap();
            *sim.outputs()
        })
        .collect();
    (snap, out)
}

fn continue_from(sim: &mut Simulation) -> Vec<Outputs> {
    later_times()
        .iter()
        .map(|&t| {
            sim.advance_to(t).unwrap();
            *sim.outputs()
        })
        .collect()
}

fn assert_bit_identical(a: &[Outputs], b: &[Outputs], what: &str) {
    assert_eq!(a.len(), b.len());
    // Size of any departure, for the report: cabin position and leg-1 contact force.
    let mut first = None;
    let (mut dpos, mut dfn) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        // Debug formatting of f64 is exact (shortest round-trip), so equal strings mean equal bits
        // (and NaN-safe, unlike ==).
        if format!("{x:?}") != format!("{y:?}") && first.is_none() {
            first = Some(x.time);
        }
        for i in 0..3 {
            dpos = dpos.max((x.body_pos[i] - y.body_pos[i]).abs());
        }
        dfn = dfn.max((x.legs[0].fn_ - y.legs[0].fn_).abs());
    }
    println!("{what}: first differing sample {first:?}; max |d body.pos| = {dpos:.3e} m, max |d leg[1].Fn| = {dfn:.3e} N over {} samples", a.len());
    assert!(first.is_none(), "{what}: outputs differ from t = {} s (max |d body.pos| {dpos:e} m)", first.unwrap());
}

#[test]
fn save_restore_mid_run_continues_bit_identically() {
    let (snap, reference) = reference_run();
    let mut sim = at_save_time();
    let saved = sim.save_state();
    // Wander off: run further, then restore and continue. (A single advance_to(0.25) from here
    // fails at 0.1231 s, the touchdown of legs 2 and 4: the event-relocation failure, see
    // docs/evidence-rigid.md; 0.1 s stays clear of it.)
    sim.advance_to(0.1).unwrap();
    assert_ne!(sim.outputs().time, T_SAVE);
    sim.restore_state(&saved).unwrap();
    assert_eq!(sim.time(), T_SAVE);
    assert_eq!(format!("{:?}", sim.outputs()), format!("{snap:?}"));
    let out = continue_from(&mut sim);
    assert_bit_identical(&reference, &out, "save/restore");
    println!("save/restore at {T_SAVE} s: {} samples to 0.3 s bit-identical", out.len());
}

#[test]
fn serialize_deserialize_mid_run_continues_bit_identically() {
    let (_, reference) = reference_run();
    let snap = at_save_time();
    let mut bytes = Vec::new();
    snap.serialize_state(&mut bytes);
    assert_eq!(bytes.len(), snap.serialized_size());
    // A fresh simulation of the same setup (as in another process) takes the state.
    let mut fresh = Simulation::new(&setup(4, &[])).unwrap();
    fresh.deserialize_state(&bytes).unwrap();
    assert_eq!(fresh.time(), T_SAVE);
    let out = continue_from(&mut fresh);
    assert_bit_identical(&reference, &out, "serialize/deserialize into a fresh simulation");
    // And into the same simulation after it ran on.
    let mut sim = snap;
    sim.advance_to(0.1).unwrap();
    sim.deserialize_state(&bytes).unwrap();
    let out2 = continue_from(&mut sim);
    assert_bit_identical(&reference, &out2, "serialize/deserialize into the same simulation");
    println!("serialize/deserialize at {T_SAVE} s: {} bytes, {} samples to 0.3 s bit-identical (fresh and reused simulation)", bytes.len(), out.len());
}

#[test]
fn corrupt_states_rejected_and_simulation_unchanged() {
    let mut good = Vec::new();
    at_save_time().serialize_state(&mut good);
    let mut sim = at_save_time();
    let before_out = format!("{:?}", sim.outputs());
    let mut before_bytes = Vec::new();
    sim.serialize_state(&mut before_bytes);
    let mut garbage: Vec<u8> = (0..good.len()).map(|i| (i * 7919 % 251) as u8).collect();
    garbage[0] ^= 0x5a;
    let mut bad_version = good.clone();
    bad_version[8] ^= 0xff;
    let mut trailing = good.clone();
    trailing.push(0);
    let mut nan_inside = good.clone();
    // The first f64 after the 32-byte header is the time: make it NaN.
    nan_inside[32..40].copy_from_slice(&f64::NAN.to_le_bytes());
    let mut other_bytes = Vec::new();
    sim_with(&setup(4, &[]), &SimOptions { topology: Topology::Reduced, ..SimOptions::default() }).serialize_state(&mut other_bytes);
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", vec![]),
        ("garbage", garbage),
        ("truncated by one byte", good[..good.len() - 1].to_vec()),
        ("truncated to half", good[..good.len() / 2].to_vec()),
        ("header only", good[..32].to_vec()),
        ("bad version", bad_version),
        ("trailing byte", trailing),
        ("NaN time", nan_inside),
    ];
    for (what, bytes) in cases {
        let r = sim.deserialize_state(&bytes);
        println!("deserialize {what}: {:?}", r.as_ref().err().map(|e| e.to_string()));
        assert!(r.is_err(), "{what} must be rejected");
        assert_eq!(format!("{:?}", sim.outputs()), before_out, "{what}: outputs changed");
        let mut after = Vec::new();
        sim.serialize_state(&mut after);
        assert_eq!(after, before_bytes, "{what}: state changed");
    }
    // Not asserted (the API's contract is "a state of a simulation with the same setup"): a state
    // of the reduced-topology model has the same sizes (78 coordinates, 68 rows) and is accepted.
    let r = sim.clone_free_check(&other_bytes);
    println!("deserialize a reduced-topology state into the redundant model -> {r}");
    // Still runs on bit-identically to an untouched simulation after all the rejected attempts.
    let mut a = at_save_time();
    let mut b = sim;
    a.advance_to(0.05).unwrap();
    b.advance_to(0.05).unwrap();
    assert_eq!(format!("{:?}", a.outputs()), format!("{:?}", b.outputs()));
}

trait CloneFreeCheck {
    fn clone_free_check(&self, bytes: &[u8]) -> String;
}
impl CloneFreeCheck for Simulation {
    /// Try `bytes` on a separate simulation of the same setup (leaves `self` alone).
    fn clone_free_check(&self, bytes: &[u8]) -> String {
        let mut other = Simulation::new(self.setup()).unwrap();
        match other.deserialize_state(bytes) {
            Ok(()) => "accepted".into(),
            Err(e) => format!("rejected: {e}"),
        }
    }
}

/// `Simulation` is `Clone`: a clone continues exactly like the original.
#[test]
fn cloned_simulation_continues_like_the_original() {
    let (_, reference) = reference_run();
    let sim = at_save_time();
    let mut c = sim.clone();
    let out = continue_from(&mut c);
    assert_bit_identical(&reference, &out, "clone");
}

/// `serialized_size` (measured once at build) is the length of every later image, rigid and
/// flexible.
#[test]
fn serialized_size_matches_the_image_mid_run() {
    use touchdown_sim::config::{Config, ParamValue};
    for modes in [0, 3] {
        let mut c = Config::reference();
        c.set("case", ParamValue::Integer(4)).unwrap();
        c.set("modes", ParamValue::Integer(modes)).unwrap();
        let mut sim = touchdown_sim::Simulation::new(&c.resolve().unwrap()).unwrap();
        sim.advance_to(0.02).unwrap();
        let mut image = Vec::new();
        sim.serialize_state(&mut image);
        assert_eq!(sim.serialized_size(), image.len(), "modes = {modes}");
    }
}
