//! The README's performance table, as deterministic step counts (issue 13, item 7): wall time
//! is a benchmark (`touchdown bench --repeat 5`), never a test, but the internal step count of
//! each 10 s case is deterministic on a platform, and the cost per step is roughly fixed for a
//! model, so a step budget guards the table's figures. Each case runs with its own model as
//! `touchdown bench` runs it (one `advance_to(10)`); the counts must be the README's within
//! 2 % (measured: equal on this machine; a step-control change that moves them updates the
//! README's table in the same commit; another platform's last bits change step decisions,
//! README *Platforms*, by an amount not measured here: the 2 % leaves room for that).
//!
//! Run: `cargo test --release -p touchdown-sim --test step_budget -- --nocapture`.
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::Simulation;

/// README, *Evidence and measured performance*: internal steps of cases 1..6 (own models).
const README_STEPS: [u64; 6] = [1176, 3269, 3452, 3313, 3422, 3470];
/// README: all six cases rigid (`--modes 0`) take 1 176 - 1 414 steps.
const README_RIGID_RANGE: (u64, u64) = (1176, 1414);

fn steps(case: i32, modes: Option<i32>) -> u64 {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    if let Some(m) = modes {
        c.set("modes", ParamValue::Integer(m)).unwrap();
    }
    let mut sim = Simulation::new(&c.resolve().unwrap()).unwrap();
    sim.advance_to(10.0).unwrap();
    sim.stats().steps
}

fn check(case: i32) {
    let n = steps(case, None);
    let want = README_STEPS[case as usize - 1];
    println!("case {case} (own model), 10 s in one advance_to: {n} internal steps (README {want}, {:+.2} %)", 100.0 * (n as f64 / want as f64 - 1.0));
    assert!((n as f64 / want as f64 - 1.0).abs() < 0.02, "case {case}: {n} steps vs README {want}");
}

#[test]
fn case1_step_count() {
    check(1);
}
#[test]
fn case2_step_count() {
    check(2);
}
#[test]
fn case3_step_count() {
    check(3);
}
#[test]
fn case4_step_count() {
    check(4);
}
#[test]
fn case5_step_count() {
    check(5);
}
#[test]
fn case6_step_count() {
    check(6);
}

#[test]
fn rigid_cases_step_range() {
    let n: Vec<u64> = (1..=6).map(|c| steps(c, Some(0))).collect();
    println!("all six cases rigid, 10 s: {n:?} steps (README {README_RIGID_RANGE:?})");
    let (lo, hi) = (*n.iter().min().unwrap(), *n.iter().max().unwrap());
    assert!((lo as f64 / README_RIGID_RANGE.0 as f64 - 1.0).abs() < 0.02 && (hi as f64 / README_RIGID_RANGE.1 as f64 - 1.0).abs() < 0.02, "{n:?}");
}
