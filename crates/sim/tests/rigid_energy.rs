//! Energy evidence of the rigid model: with all damping and friction off the total energy
//! (kinetic + potential + strain) is conserved through a landing; with everything on the energy
//! ledger closes (`energy.residual`) in every case.
//!
//! Run: `cargo test --release --test rigid_energy -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use touchdown_sim::{SimOptions, Topology};

/// Case 1 (rigid) with contact damping, spring damping table, stop dampings and friction all
/// zero, over 2 s: returns (max |E - E0| / KE0, KE0, E drift / KE0 at the end, steps, the
/// integration error if the run stopped early (with the time reached)).
fn conservative_landing(rho_inf: f64, tol: &str) -> (f64, f64, f64, u64, Option<String>) {
    let mut s = setup(1, &[("contact.damping", "0"), ("contact.muStatic", "0"), ("contact.muDynamic", "0"), ("solver.tolerance", tol)]);
    let v = &mut s.vehicle;
    v.spring.damping.y.iter_mut().for_each(|y| *y = 0.0);
    v.spring.extension_stop.damping = 0.0;
    v.spring.bottoming_stop.damping = 0.0;
    assert_eq!(v.contact.damping, 0.0);
    assert_eq!(v.friction.mu_static, 0.0);
    let mut sim = sim_with(&s, &SimOptions { rho_inf, ..SimOptions::default() });
    let e = sim.outputs().energy;
    let (ke0, e0) = (e.kinetic, e.kinetic + e.potential + e.strain);
    let mut worst: f64 = 0.0;
    let mut last = 0.0;
    let mut touched = false;
    let mut failure = None;
    for t in grid(0.001, 2.0) {
        if let Err(e) = sim.advance_to(t) {
            failure = Some(format!("stopped at t = {} s: {e}", sim.time()));
            break;
        }
        let e = sim.outputs().energy;
        let d = (e.kinetic + e.potential + e.strain - e0) / ke0;
        worst = worst.max(d.abs());
        last = d;
        touched |= sim.outputs().legs.iter().any(|l| l.in_contact);
    }
    assert!(touched, "the vehicle must land");
    (worst, ke0, last, sim.stats().steps, failure)
}

#[test]
fn energy_conserved_without_damping_and_friction() {
    // The total energy can only drift by the integrator's error: the generalized-alpha method's
    // numerical dissipation of the stiff, undamped contact and stop oscillations, which the
    // position error test (as Adams') admits at the level of the tolerance. The evidence of a
    // conservative formulation is that the drift is a loss that vanishes with the tolerance.
    let mut drift = Vec::new();
    let mut ke0 = 0.0;
    for tol in ["1e-6", "1e-7", "1e-8"] {
        let (w, k, l, st, f) = conservative_landing(0.6, tol);
        ke0 = k;
        println!("  rho_inf 0.6, tol {tol}: max |E - E0|/KE0 = {w:.3e} (at the end: {l:+.3e}), {st} steps; {}", f.as_deref().unwrap_or("completed 2 s"));
        assert!(f.is_none(), "rho_inf 0.6 (default), tol {tol}: the 2 s run must complete: {}", f.unwrap());
        assert!(l <= 0.0 || l.abs() < 1e-6, "tol {tol}: the integrator may dissipate energy, never create it ({l:e})");
        drift.push(w);
    }
    println!("conservative landing, case 1 rigid, 2 s, KE0 = {ke0:.1} J (above)");
    assert!(drift[0] < 3e-3, "default tolerance: energy drift {:e} of KE0", drift[0]);
    assert!(drift[1] < 5e-4, "tol 1e-7: energy drift {:e} of KE0", drift[1]);
    for i in 1..drift.len() {
        assert!(drift[i] < drift[i - 1] / 3.0, "the drift must fall with the tolerance: {drift:?}");
    }
    // Less numerical damping: before issue 12 rho_inf 0.8 stopped at 0.06 s (the index-3
    // method's spurious algebraic oscillations at the stiff contact, with steps forced onto the
    // 10 ms samples); at the integrator's own pace 0.8 and 0.9 complete the 2 s (measured drift
    // 7.8e-4 and 2.25e-3 of KE0; bounds 3x). rho_inf = 1 (no numerical damping) still fails
    // (step size collapse at 0.142 s, measured once: 1.4 M steps, too slow for a test; README,
    // docs/formulation.md).
    for (rho, bound) in [(0.8, 2.5e-3), (0.9, 7e-3)] {
        let (w1, _, l1, st1, f1) = conservative_landing(rho, "1e-6");
        println!("  rho_inf {rho}, tol 1e-6: max |E - E0|/KE0 = {w1:.3e} (at the end: {l1:+.3e}), {st1} steps; {}", f1.as_deref().unwrap_or("completed 2 s"));
        assert!(f1.is_none(), "rho_inf {rho}: the 2 s run must complete: {}", f1.unwrap());
        assert!(w1 < bound, "rho_inf {rho}: energy drift {w1:e} of KE0");
        assert!(l1 <= 0.0, "rho_inf {rho}: the integrator may dissipate energy, never create it ({l1:e})");
    }
}

/// Max |energy.residual| / KE0 over 10 s at 10 ms samples, case `case` rigid, with everything on.
fn ledger_residual(case: i32, topology: Topology) -> (f64, f64, f64) {
    let s = setup(case, &[]);
    let mut sim = sim_with(&s, &SimOptions { topology, ..SimOptions::default() });
    let ke0 = sim.outputs().energy.kinetic;
    let mut worst: f64 = 0.0;
    let mut diss = 0.0;
    run(&mut sim, &grid(0.01, 10.0), |s| {
        let e = s.outputs().energy;
        assert!(e.residual.is_finite());
        worst = worst.max(e.residual.abs() / ke0);
        diss = e.dissipated;
    });
    (worst, ke0, diss)
}

macro_rules! ledger_test {
    ($name:ident, $case:expr) => {
        #[test]
        fn $name() {
            let (w, ke0, diss) = ledger_residual($case, Topology::Redundant);
            println!("case {} rigid: KE0 = {ke0:.1} J, dissipated at 10 s = {diss:.1} J, max |energy.residual|/KE0 = {w:.3e}", $case);
            // measured 8.4e-5 .. 1.45e-4 (cases 1-6); bound 5e-4. The energy step test holds each
            // step's residual to 3 tol E, so this shows consistent bookkeeping; the oracle with the
            // step test off is ledger_oracle.rs.
            assert!(w < 5e-4, "case {}: energy residual {w:e} of KE0", $case);
        }
    };
}
ledger_test!(ledger_closes_case1, 1);
ledger_test!(ledger_closes_case2, 2);
ledger_test!(ledger_closes_case3, 3);
ledger_test!(ledger_closes_case4, 4);
ledger_test!(ledger_closes_case5, 5);
ledger_test!(ledger_closes_case6, 6);
