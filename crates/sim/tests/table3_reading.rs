//! README / vehicle.md section 1: "Table 3's attitude triples are read as (yaw, pitch, roll);
//! only that reading gives the paper's 1-2-1 and 2-2 landing modes" (issue 13, item 7). Every
//! assignment of the triple's three numbers to (yaw, pitch, roll) is run for cases 4 ([0, 4, 0])
//! and 5 ([45, 4, 0]) with the rigid model, and the landing mode is read from the footpads'
//! first contacts: the legs grouped by touchdown within 5 ms, in order (e.g. "1-2-1"). The
//! oracle is the paper's reported modes (case 4 1-2-1, case 5 2-2), not this code.
//!
//! Run: `cargo test --release -p touchdown-sim --test table3_reading -- --nocapture`.
mod rigid_common;

use rigid_common::*;
use touchdown_sim::Simulation;

/// The landing mode: groups of legs touching within 5 ms of the group's first, in time order,
/// over the first `t_end` s (legs that never touch are left out).
fn landing_mode(case: i32, yaw: f64, pitch: f64, roll: f64) -> String {
    let (y, p, r) = (yaw.to_string(), pitch.to_string(), roll.to_string());
    let s = setup(case, &[("init.yaw", &y), ("init.pitch", &p), ("init.roll", &r)]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut first = [f64::NAN; 4];
    let mut times = grid(1e-5, 0.02);
    times.extend(grid(5e-4, 0.78).iter().map(|t| 0.02 + t));
    run(&mut sim, &times, |s| {
        for (k, l) in s.outputs().legs.iter().enumerate() {
            if first[k].is_nan() && (l.in_contact || l.impulse > 0.0) {
                first[k] = s.outputs().time;
            }
        }
    });
    let mut legs: Vec<(f64, usize)> = (0..4).filter(|&k| first[k].is_finite()).map(|k| (first[k], k)).collect();
    legs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut groups: Vec<usize> = Vec::new();
    let mut t0 = f64::NEG_INFINITY;
    for (t, _) in legs {
        if t > t0 + 5e-3 {
            groups.push(1);
            t0 = t;
        } else {
            *groups.last_mut().unwrap() += 1;
        }
    }
    groups.iter().map(|g| g.to_string()).collect::<Vec<_>>().join("-")
}

#[test]
fn only_the_yaw_pitch_roll_reading_gives_the_papers_landing_modes() {
    // The six assignments of the triple [a, b, c]: positions of (yaw, pitch, roll).
    let perms: [([usize; 3], &str); 6] = [
        ([0, 1, 2], "(yaw, pitch, roll)"),
        ([0, 2, 1], "(yaw, roll, pitch)"),
        ([1, 0, 2], "(pitch, yaw, roll)"),
        ([1, 2, 0], "(roll, yaw, pitch)"),
        ([2, 0, 1], "(pitch, roll, yaw)"),
        ([2, 1, 0], "(roll, pitch, yaw)"),
    ];
    let table = [(4, [0.0, 4.0, 0.0], "1-2-1"), (5, [45.0, 4.0, 0.0], "2-2")];
    let mut giving_both = Vec::new();
    for (idx, name) in perms {
        let mut both = true;
        for (case, tri, want) in table {
            let m = landing_mode(case, tri[idx[0]], tri[idx[1]], tri[idx[2]]);
            println!(
                "reading {name}: case {case} {tri:?} -> yaw {}, pitch {}, roll {}: landing mode {m} (paper {want})",
                tri[idx[0]], tri[idx[1]], tri[idx[2]]
            );
            both &= m == want;
        }
        if both {
            giving_both.push(name);
        }
    }
    assert_eq!(giving_both, ["(yaw, pitch, roll)"], "readings that give both of the paper's modes");
}
