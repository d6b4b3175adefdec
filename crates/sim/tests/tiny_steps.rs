//! Every communication step h > 0 succeeds (interface.md), however small. Masters produce slivers:
//! OMSimulator's last step of a 3 s run at 1 ms is 2.2e-13 s (its time grid accumulated as
//! `t += h`). Before, in contact, an advance of h <= 1e-10 s failed (the implicit step's Newton,
//! scaled by 1/(beta h^2), drowns in round-off: measured on 30 contact states, 1e-10 s failed in 5
//! rigid and 21 flexible ones, 1e-9 s in 9 flexible ones) and the FMU refused every further step.
//! Steps below `H_TAYLOR` = 1e-8 s are now one Taylor step at the current acceleration.
//!
//! Oracles: the constraints (they must still hold to the integrator's constraint tolerance), the
//! energy ledger (a sliver must not create or destroy energy), and the run without the sliver (the
//! motion after it is the same to the tolerance level).
use touchdown_core::integrator::H_TAYLOR;
use touchdown_sim::config::Config;
use touchdown_sim::{Inputs, Simulation};

fn sim(modes: i32, clearance: f64) -> Simulation {
    let mut c = Config::reference();
    c.set_from_str("modes", &modes.to_string()).unwrap();
    c.set_from_str("init.clearance", &clearance.to_string()).unwrap();
    Simulation::with_inputs(&c.resolve().unwrap(), Inputs::default()).unwrap()
}

#[test]
fn steps_from_1e_15_to_1e_7_succeed_in_and_out_of_contact_rigid_and_flexible() {
    for modes in [0, 3] {
        // out of contact: 0.1 m above the deck at t = 0.01 s; in contact: compressing at 0.1 s
        for (clearance, t0, contact) in [(0.1, 0.01, false), (0.0, 0.1, true)] {
            let mut base = sim(modes, clearance);
            let mut t = 0.0;
            while t < t0 - 1e-12 {
                t += 1e-3;
                base.advance_to(t).unwrap();
            }
            assert_eq!(base.outputs().fn_total > 0.0, contact, "modes {modes}, t {t}");
            let mut direct = base.clone();
            direct.advance_to(t + 1e-3).unwrap();
            let ke = base.outputs().energy.kinetic;
            let f0 = base.outputs().fn_total;
            for h in [1e-15, 1e-13, 1e-10, 1e-9, 1e-8, 1e-7] {
                let mut s = base.clone();
                let res0 = s.outputs().energy.residual;
                s.advance_to(t + h).unwrap_or_else(|e| panic!("modes {modes}, contact {contact}, h {h}: {e}"));
                assert_eq!(s.time(), t + h);
                // constraint tolerance of the integrator: 1e-10
                let phi = s.lander_frontier().max_constraint_violation();
                assert!(phi < 1e-10, "modes {modes}, h {h}: constraint violation {phi}");
                let dres = (s.outputs().energy.residual - res0).abs();
                let (s_mean, s_fn) = (s.outputs().fn_total_mean, s.outputs().fn_total);
                // ... and the FMU goes on from it
                s.advance_to(t + 1e-3).unwrap_or_else(|e| panic!("modes {modes}, contact {contact}, after h {h}: {e}"));
                let dz = (s.outputs().body_pos[2] - direct.outputs().body_pos[2]).abs();
                let dfn = (s.outputs().fn_total - direct.outputs().fn_total).abs();
                if contact {
                    // FnTotalMean over the sliver is finite and the force there (exact at
                    // h = 1e-15 s too, where a difference of the running impulse would be lost to
                    // round-off). Inside an internal step the window's mean is the ledger's
                    // force, linear between the step's ends (so that windows add up to the
                    // booked impulse), while FnTotal is the force at the interpolated state:
                    // they differ by the force's departure from linear within the step,
                    // measured 4.3e-4 (rigid) and 1.2e-3 (3 modes) relative here (bound: 2.5x).
                    let f = 0.5 * (f0 + s_fn);
                    assert!((s_mean - f).abs() <= 3e-3 * f, "modes {modes}, h {h}: FnTotalMean {s_mean} N, trapezoid {f} N");
                }
                if t + h <= base.frontier_time() {
                    // Inside the integrator's current step (the pace of issue 12): nothing is
                    // integrated, the sliver's state is the step's interpolant, and the motion
                    // after it is the run without it bit for bit (the internal steps do not
                    // depend on the communication grid). The ledger's residual there moves with
                    // the interpolant inside the step (its powers linear between the step's
                    // ends, the energies at the interpolated state): measured a drift of up to
                    // 81 W rigid and 2.3e3 W with 3 modes (in contact; the modes' vibration within
                    // the step), on energies of 1e4..1e5 J; bound about twice, plus round-off.
                    assert!(dres < 5e-7 + 5e3 * h, "modes {modes}, contact {contact}, h {h}: residual changed by {dres} J (KE {ke} J)");
                    assert!(dz == 0.0 && dfn == 0.0, "modes {modes}, contact {contact}, h {h}: dz {dz} m, dFn {dfn} N");
                } else if h < H_TAYLOR {
                    // A Taylor sliver books no energy error and leaves the motion as it was:
                    // measured over the cases here dres <= 2.4e-8 J (of a kinetic energy of
                    // 1.5e3..1.5e4 J), dz <= 6e-13 m, dFn <= 1.2e-3 N one millisecond later.
                    assert!(dres < 1e-7, "modes {modes}, contact {contact}, h {h}: residual changed by {dres} J (KE {ke} J)");
                    assert!(dz < 3e-12 && dfn < 5e-3, "modes {modes}, contact {contact}, h {h}: dz {dz} m, dFn {dfn} N");
                } else {
                    // An implicit step of its own: a different step sequence, the same motion to
                    // the tolerance level (measured dz <= 3.4e-9 m; the contact force's
                    // dependence on the step sequence is issue 9 item 3)
                    assert!(dz < 2e-8, "modes {modes}, contact {contact}, h {h}: dz {dz} m");
                }
            }
        }
    }
}

/// A master's time grid: 3000 steps of 1 ms accumulated as `t += h`, then the sliver to 3 s.
#[test]
fn an_accumulated_grid_and_its_final_sliver_reach_the_stop_time() {
    let mut s = sim(0, 0.0);
    let mut t = 0.0f64;
    for _ in 0..3000 {
        t += 1e-3;
        s.advance_to(t).unwrap();
    }
    let sliver = 3.0 - t;
    assert!(sliver > 0.0 && sliver < 1e-12, "sliver {sliver}");
    s.advance_to(3.0).unwrap();
    assert_eq!(s.time(), 3.0);
    assert!(s.lander_frontier().max_constraint_violation() < 1e-10);
}
