//! The deck wrench outputs `deck.Fx..deck.Mz` (issue 12 item 5): the force and moment the lander
//! applies to the deck, at the deck origin, in G.
//!
//! Oracles: the normal force balance (the wrench's component along the deck normal is minus the
//! `leg[k].Fn` and `body.contactFn` outputs), the moment as the contact forces' moment about the
//! deck origin with the contact points' velocities (rigid-body kinematics: the wrench's power
//! `F . v_o + M . w` equals the sum of each contact force times its deck point's velocity), and
//! the energy ledger: with no thrust and no wind the only external work is the deck's, so the
//! time integral of `F . v_o + M . w` is minus `energy.work` (the ledger books it from its own
//! per-step trapezoids of the contact powers).
//!
//! Run: `cargo test --release -p touchdown-sim --test deck_wrench -- --nocapture`.
use touchdown_core::math::V3;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, Simulation};

fn moving_deck(modes: i32) -> Simulation {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(4)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set_from_str("wind.enable", "false").unwrap();
    let setup = c.resolve().unwrap();
    // A deck heaving up at 0.3 m/s, rolling at 0.05 rad/s and drifting sideways (the lander
    // lands on it, so the deck does work on the lander); no thrust.
    let inputs = Inputs { deck_vel: [0.2, 0.0, 0.3], deck_omega: [0.05, -0.02, 0.0], thrust_command: 0.0, ..Inputs::default() };
    Simulation::with_inputs(&setup, inputs).unwrap()
}

/// Sampled every `dt` over 1 s: returns the relative difference of the sampled work integral
/// from the ledger's.
fn check(modes: i32, dt: f64) -> f64 {
    let mut sim = moving_deck(modes);
    let n = (1.0 / dt).round() as usize;
    let (mut worst_n, mut worst_p, mut peak_f, mut peak_p) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut integral = 0.0;
    let mut p_prev = 0.0;
    let mut contacts = 0usize;
    for i in 0..=n {
        let t = i as f64 * dt;
        if i > 0 {
            sim.advance_to(t).unwrap();
        }
        let o = *sim.outputs();
        let f = V3::from(o.deck_force);
        let m = V3::from(o.deck_moment);
        let l = sim.lander();
        let deck = *l.deck();
        let (_, nrm) = deck.plane(t);
        // Normal balance against other outputs.
        let fn_sum: f64 = o.legs.iter().map(|g| g.fn_).sum::<f64>() + o.body_contact_fn;
        worst_n = worst_n.max((f.dot(&nrm) + fn_sum).abs());
        peak_f = peak_f.max(fn_sum);
        // Power of the wrench about the deck origin vs the contact forces at their points.
        let p = f.dot(&deck.vel) + m.dot(&deck.omega);
        let mut p_points = 0.0;
        let evals = (0..4).map(|k| l.contact_eval(k, t)).chain((0..touchdown_model::lander::CABIN_CONTACTS).map(|e| l.cabin_contact_eval(e, t)));
        for ce in evals {
            if ce.fn_ > 0.0 {
                contacts += 1;
                p_points -= ce.force.dot(&deck.point_velocity(t, &ce.point));
            }
        }
        worst_p = worst_p.max((p - p_points).abs());
        peak_p = peak_p.max(p.abs());
        if i > 0 {
            integral += 0.5 * dt * (p + p_prev);
        }
        p_prev = p;
    }
    let work = sim.outputs().energy.work;
    let rel = (integral + work).abs() / work.abs();
    println!(
        "modes {modes} dt {dt:e}: peak Fn {peak_f:.1} N, max |F.n + sum Fn| = {worst_n:.3e} N; peak |F.v + M.w| {peak_p:.1} W, max |F.v + M.w - sum f.v_point| = {worst_p:.3e} W; int(F.v + M.w) = {integral:.3} J, energy.work = {work:.3} J, relative difference {rel:.3e}"
    );
    assert!(contacts > 1000, "the lander is on the deck");
    // Round-off of sums of forces of 1e5 N.
    assert!(worst_n < 1e-6 * peak_f.max(1.0), "normal balance off by {worst_n} N");
    assert!(worst_p < 1e-9 * peak_p.max(1.0), "wrench power off by {worst_p} W");
    assert!(work.abs() > 100.0, "the moving deck does work ({work} J)");
    rel
}

/// The trapezoid of the sampled power converges to the ledger's work as the samples refine
/// (the impacts last tens of microseconds): measured relative differences 4.1e-3 and 1.9e-4
/// (rigid), 3.1e-3 and 1.5e-5 (3 modes) at 0.1 ms and 0.01 ms samples.
fn converges(modes: i32) {
    let coarse = check(modes, 1e-4);
    let fine = check(modes, 1e-5);
    assert!(fine < 5e-4, "modes {modes}: int(F.v + M.w) off -energy.work by {fine:e} (relative) at 0.01 ms samples");
    assert!(fine < 0.2 * coarse, "modes {modes}: no convergence with the sampling ({coarse:e} -> {fine:e})");
}

#[test]
fn deck_wrench_balances_the_contact_forces_and_its_work_is_the_ledgers_rigid() {
    converges(0);
}

#[test]
fn deck_wrench_balances_the_contact_forces_and_its_work_is_the_ledgers_flexible() {
    converges(3);
}
