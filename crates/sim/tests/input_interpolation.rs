//! Input interpolation (issue 12 item 3): inputs that follow the time polynomial a master gives
//! (`Simulation::set_inputs_with_derivatives`, `fmi2SetRealInputDerivatives`) inside a
//! communication step.
//!
//! Oracles:
//! - a deck moving on a cubic polynomial inside 50 ms steps against the same polynomial sampled
//!   by held inputs (value and twist set at every sub-step) on sub-steps of 1, 0.4 and 0.1 ms: the
//!   held runs converge to the interpolated one (independent path: no derivative is used);
//! - a thrust ramp in free flight against the closed form of the vertical velocity
//!   `vz0 + (T0 tau + T1 tau^2 / 2) / M - g tau`;
//! - the serialized state with polynomials in force continues bit-identically;
//! - derivatives set inside an internal step (roll-back) against a run that landed there;
//! - the chain-rule output rate (`outputs_shifted`) against a central difference of the
//!   trajectory.
//!
//! Run: `cargo test --release -p touchdown-sim --test input_interpolation -- --nocapture`.
mod rigid_common;

use rigid_common::*;
use std::f64::consts::PI;
use touchdown_sim::{InputDerivatives, Inputs, SimOptions, Simulation};

const A: f64 = 0.02;
const W: f64 = 4.0 * PI;
const H: f64 = 0.05;
const T_END: f64 = 0.4;
/// The runs compared take the same fixed internal steps (10 us, a divisor of every sub-step):
/// the generalized-alpha method's numerical damping of the stiff contact modes depends on the
/// step size, so runs at different paces differ in FnTotal by ~2 % whatever the inputs.
const FIXED: f64 = 1e-5;

fn fixed_sim() -> Simulation {
    sim_with(&setup(1, &[]), &SimOptions { fixed_step: Some(FIXED), ..SimOptions::default() })
}

/// The deck heave and its derivatives of orders 0..=3 at `t`.
fn heave(t: f64) -> [f64; 4] {
    let (s, c) = (W * t).sin_cos();
    [A * s, A * W * c, -A * W * W * s, -A * W * W * W * c]
}

/// Inputs and derivatives that make the deck follow the cubic Taylor polynomial of the heave at
/// `t0` (pose derivatives and the consistent twist with its derivatives).
fn poly_inputs(t0: f64) -> (Inputs, InputDerivatives) {
    let h = heave(t0);
    let mut u = Inputs::default();
    u.deck_pos[2] = h[0];
    u.deck_vel[2] = h[1];
    let mut d = InputDerivatives::default();
    for k in 0..3 {
        d.deck_pos[k][2] = h[k + 1];
    }
    d.deck_vel[0][2] = h[2];
    d.deck_vel[1][2] = h[3];
    (u, d)
}

/// The cubic of the step starting at `t0`, value and rate at `t`.
fn cubic(t0: f64, t: f64) -> (f64, f64) {
    let h = heave(t0);
    let x = t - t0;
    (h[0] + h[1] * x + h[2] * x * x / 2.0 + h[3] * x * x * x / 6.0, h[1] + h[2] * x + h[3] * x * x / 2.0)
}

/// body.z and FnTotal at the communication points, deck following the step's cubic.
fn run_interpolated() -> Vec<(f64, f64)> {
    let mut sim = fixed_sim();
    let n = (T_END / H).round() as usize;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (u, d) = poly_inputs(i as f64 * H);
        sim.set_inputs_with_derivatives(u, &d).unwrap();
        sim.advance_to((i + 1) as f64 * H).unwrap();
        let o = sim.outputs();
        out.push((o.body_pos[2], o.fn_total));
    }
    out
}

/// The same with held inputs sampled every `dt` (pose and twist of the step's cubic).
fn run_held(dt: f64) -> Vec<(f64, f64)> {
    let mut sim = fixed_sim();
    let n = (T_END / H).round() as usize;
    let m = (H / dt).round() as usize;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let t0 = i as f64 * H;
        for j in 0..m {
            let t = t0 + j as f64 * dt;
            let (z, vz) = cubic(t0, t);
            let mut u = Inputs::default();
            u.deck_pos[2] = z;
            u.deck_vel[2] = vz;
            sim.set_inputs(u).unwrap();
            let te = if j + 1 == m { (i + 1) as f64 * H } else { t0 + (j + 1) as f64 * dt };
            sim.advance_to(te).unwrap();
        }
        let o = sim.outputs();
        out.push((o.body_pos[2], o.fn_total));
    }
    out
}

fn max_diff(a: &[(f64, f64)], b: &[(f64, f64)]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(dz, df), (x, y)| (dz.max((x.0 - y.0).abs()), df.max((x.1 - y.1).abs())))
}

#[test]
fn a_deck_polynomial_inside_a_step_is_the_limit_of_held_inputs_on_fine_sub_steps() {
    let interp = run_interpolated();
    let peak_f = interp.iter().map(|p| p.1).fold(0.0, f64::max);
    assert!(peak_f > 1e5, "the vehicle stands on the deck ({peak_f} N)");
    let mut errs = Vec::new();
    for dt in [1e-3, 1e-4, 2e-5] {
        let held = run_held(dt);
        let (dz, df) = max_diff(&interp, &held);
        println!("held on {:.2} ms sub-steps vs the polynomial: max |d body.z| {dz:.3e} m, max |d FnTotal| {df:.3e} N (peak {peak_f:.0} N)", dt * 1e3);
        errs.push((dz, df));
    }
    // The held deck is off the cubic by at most |z''| dt^2 / 2 in position and |z''| dt in
    // velocity in each sub-step: body.z converges at first order (measured 1.95e-4, 2.13e-5,
    // 5.9e-6 m: 33 x from 1 to 0.02 ms; bound 15 x). FnTotal converges only once the sub-step
    // is well below the period of the stiff footpad-contact mode, which the held deck's velocity
    // jumps excite (measured 3.85e3, 3.34e3, 7.0e2 N; bound 3 x from 1 to 0.02 ms), to 0.39 %
    // of the peak load at 0.02 ms (bound 1 %).
    let (e0, e1, e2) = (errs[0], errs[1], errs[2]);
    assert!(e2.0 < e0.0 / 15.0 && e1.0 < e0.0 && e2.0 < e1.0, "body.z does not converge towards the polynomial: {errs:?}");
    assert!(e2.1 < e0.1 / 3.0 && e2.1 < e1.1, "FnTotal does not converge towards the polynomial: {errs:?}");
    assert!(e2.0 < 1e-3 * A, "body.z: {errs:?}");
    assert!(e2.1 < 1e-2 * peak_f, "FnTotal: {errs:?}");
}

/// Largest |body.vz - closed form| over 0.2 s of free flight with the command `t0c + t1c tau`.
fn free_flight_deviation(t0c: f64, t1c: f64) -> f64 {
    // Commanded thrust (mode 2), 2 m above the deck: no contact, no wind.
    let s = setup(0, &[("thrust.mode", "2"), ("init.clearance", "2.0"), ("init.vz", "-1.0")]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut u = Inputs { thrust_command: t0c, ..Inputs::default() };
    u.wind_speed = 0.0;
    let mut d = InputDerivatives::default();
    d.thrust_command[0] = t1c;
    sim.set_inputs_with_derivatives(u, &d).unwrap();
    let vz0 = sim.outputs().body_vel[2];
    let mut worst: f64 = 0.0;
    for i in 1..=20 {
        let tau = i as f64 * 0.01;
        sim.advance_to(tau).unwrap();
        let o = sim.outputs();
        assert!(o.fn_total == 0.0, "no contact");
        let want = vz0 + (t0c * tau + t1c * tau * tau / 2.0) / TOTAL_MASS - G * tau;
        assert!((o.thrust - (t0c + t1c * tau)).abs() < 1e-9 * o.thrust, "thrust.T {} vs the ramp {}", o.thrust, t0c + t1c * tau);
        worst = worst.max((o.body_vel[2] - want).abs());
    }
    worst
}

#[test]
fn a_thrust_ramp_in_free_flight_gives_the_closed_form_velocity() {
    let (t0c, t1c) = (8.0e4, 2.0e5); // N, N/s
    let ramp = free_flight_deviation(t0c, t1c);
    // Control: the same with a held command (the closed form then is a line). body.vz is the
    // cabin's velocity, not the centre of mass's: the legs' struts oscillate against the cabin
    // when the thrust comes on, in both runs.
    let held = free_flight_deviation(t0c, 0.0);
    println!("free flight: max |vz - closed form| with the ramp {ramp:.3e} m/s, held command {held:.3e} m/s");
    // A held command where a ramp is given would be off by T1 tau^2 / (2 M) = 0.43 m/s at
    // 0.2 s; the ramp is followed to the cabin's own oscillation about the centre of mass (the
    // control's deviation): bound 3 x the control's (both measured printed).
    assert!(ramp < 3.0 * held.max(1e-6), "vz off the closed form by {ramp} (held control {held})");
}

#[test]
fn a_state_with_input_polynomials_continues_bit_identically() {
    let s = setup(1, &[]);
    let mut a = Simulation::new(&s).unwrap();
    let (u, d) = poly_inputs(0.0);
    a.set_inputs_with_derivatives(u, &d).unwrap();
    a.advance_to(0.0237).unwrap(); // inside an internal step, polynomial in force
    let mut image = Vec::new();
    a.serialize_state(&mut image);
    let mut b = Simulation::new(&s).unwrap();
    b.deserialize_state(&image).unwrap();
    assert_eq!(b.input_derivatives(), &d);
    for t in [0.031, 0.05, 0.077] {
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        assert_eq!(a.outputs(), b.outputs(), "t = {t}");
    }
    // Derivatives alone (same values) change the motion: the deck is not held.
    let mut c = Simulation::new(&s).unwrap();
    c.set_inputs(u).unwrap();
    c.advance_to(0.077).unwrap();
    assert_ne!(c.outputs().body_pos[2], a.outputs().body_pos[2]);
    // A non-finite derivative is refused by name and changes nothing.
    let mut bad = d;
    bad.deck_vel[1][2] = f64::NAN;
    let e = a.set_inputs_with_derivatives(u, &bad).unwrap_err().to_string();
    assert!(e.contains("der(deck.vz, 2)"), "{e}");
    assert_eq!(a.input_derivatives(), &d);
}

#[test]
fn output_derivatives_along_the_motion_match_finite_differences_of_the_outputs() {
    // The chain rule of `outputs_shifted` against a difference of outputs advanced in time
    // (the trajectory itself), inside the landing with the deck on a polynomial.
    let s = setup(1, &[]);
    let mut sim = Simulation::new(&s).unwrap();
    let (u, d) = poly_inputs(0.0);
    sim.set_inputs_with_derivatives(u, &d).unwrap();
    let (tc, h) = (0.05, 2e-5);
    sim.advance_to(tc - h).unwrap();
    let fm = sim.outputs().fn_total;
    sim.advance_to(tc).unwrap();
    let dt = 1e-6;
    let (p, m) = (sim.outputs_shifted(dt), sim.outputs_shifted(-dt));
    let rate = (p.fn_total - m.fn_total) / (2.0 * dt);
    let zrate = (p.body_pos[2] - m.body_pos[2]) / (2.0 * dt);
    // body.z's chain-rule rate is body.vz to the difference's rounding.
    assert!((zrate - sim.outputs().body_vel[2]).abs() < 1e-7, "{zrate} vs {}", sim.outputs().body_vel[2]);
    sim.advance_to(tc + h).unwrap();
    let fp = sim.outputs().fn_total;
    let fd = (fp - fm) / (2.0 * h);
    println!("d FnTotal/dt at {tc} s: chain rule {rate:.6e} N/s, central difference of the trajectory over +-{h} s {fd:.6e} N/s");
    // The central difference has error h^2/6 |F^(3)| (and the interpolant's): measured 0.16 %;
    // bound 0.5 %.
    assert!((rate - fd).abs() < 5e-3 * rate.abs().max(1e5), "{rate} vs {fd}");
}

#[test]
fn the_deck_heave_derivatives_are_consistent() {
    // The test's own polynomial: its derivatives are those of the heave (guards the oracle).
    let t0 = 0.13;
    let (z, vz) = cubic(t0, t0 + 1e-3);
    let h = heave(t0 + 1e-3);
    assert!((z - h[0]).abs() < A * (W * 1e-3f64).powi(4));
    assert!((vz - h[1]).abs() < A * W * (W * 1e-3f64).powi(3));
}

#[test]
fn derivatives_set_inside_an_internal_step_act_from_that_time() {
    // At its own pace the integrator is past the current time: a change of the derivatives
    // alone rolls back and lands on it, as if the run had landed there (the oracle run).
    let s = setup(1, &[]);
    let (u, d) = poly_inputs(0.0);
    let t_set = 0.0123;
    let mut a = Simulation::new(&s).unwrap();
    a.set_inputs(u).unwrap();
    a.advance_to(0.005).unwrap(); // (lands: inputs were set)
    a.advance_to(t_set).unwrap();
    assert!(a.frontier_time() > a.time(), "the set must fall inside an internal step");
    a.set_inputs_with_derivatives(u, &d).unwrap();
    assert_eq!(a.frontier_time(), a.time(), "rolled back to the current time");
    let mut b = Simulation::new(&s).unwrap();
    b.set_inputs(u).unwrap();
    b.advance_to(0.005).unwrap();
    b.advance_exactly_to(t_set).unwrap();
    b.set_inputs_with_derivatives(u, &d).unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for t in [0.02, 0.05, 0.1] {
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        let (oa, ob) = (a.outputs(), b.outputs());
        worst.0 = worst.0.max((oa.body_pos[2] - ob.body_pos[2]).abs());
        worst.1 = worst.1.max((oa.fn_total - ob.fn_total).abs() / ob.fn_total.abs().max(1.0));
    }
    // Control: the derivatives ignored (held deck from t_set on).
    let mut c = Simulation::new(&s).unwrap();
    c.set_inputs(u).unwrap();
    c.advance_to(0.005).unwrap();
    c.advance_to(0.1).unwrap();
    let control = (c.outputs().body_pos[2] - b.outputs().body_pos[2]).abs();
    println!("roll-back vs landing run: max |d body.z| {:.3e} m, max relative |d FnTotal| {:.3e}; held control off by {control:.3e} m", worst.0, worst.1);
    // The two runs differ by their internal step sequences only (tolerance 1e-6): measured
    // 1.33e-7 m and 2.2e-3; bounds 4 x and 3 x. The control shows the derivatives act.
    assert!(worst.0 < 5e-7 && worst.1 < 7e-3, "{worst:?}");
    assert!(control > 100.0 * worst.0, "control {control} vs {worst:?}");
}
