//! The energy ledger against oracles that are not the ledger (issue 13, item 2).
//!
//! With the energy step test on (the default), `Lander::step_error` retakes every step whose
//! ledger residual exceeds `3 tol E`, so the residual the other ledger tests read is
//! error-controlled by construction. Here the step test is switched off
//! (`SimOptions::energy_step_test = false`) and the ledger is checked against
//! - the integration's own convergence: the residual must fall as the tolerance falls;
//! - a closed-form dissipation: a parked vehicle pushed by a steady wind creeps on its four
//!   footpads (regularised Coulomb friction has no true sticking); in steady creep the footpads
//!   slide at the body's speed v under a total friction force equal to the wind force F_w, so
//!   the friction dissipates `mu N v = F_w v`, and `mu(v) M g = F_w` gives v in closed form from
//!   Adams' friction law (`mu = mu_s w (3 - w^2) / 2`, `w = v / v_s`).
//!
//! Run: `cargo test --release -p touchdown-sim --test ledger_oracle -- --nocapture`.
mod rigid_common;

use rigid_common::*;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, SimOptions, Simulation};

/// Max |energy.residual| / KE0 over `t_end` at 10 ms samples, energy step test off.
fn residual_without_step_test(case: i32, modes: i32, tol: &str, t_end: f64) -> (f64, u64) {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set_from_str("solver.tolerance", tol).unwrap();
    let s = c.resolve().unwrap();
    let opts = SimOptions { energy_step_test: false, ..SimOptions::default() };
    let mut sim = Simulation::build(&s, Inputs::default(), &opts).unwrap();
    let ke0 = sim.outputs().energy.kinetic;
    let mut worst: f64 = 0.0;
    run(&mut sim, &grid(0.01, t_end), |s| worst = worst.max(s.outputs().energy.residual.abs() / ke0));
    (worst, sim.stats().steps)
}

fn converges(case: i32, modes: i32, t_end: f64) -> Vec<f64> {
    let mut r = Vec::new();
    for tol in ["1e-5", "1e-6", "1e-7", "1e-8", "1e-9"] {
        let (w, n) = residual_without_step_test(case, modes, tol, t_end);
        println!("case {case}, modes {modes}, energy step test off, tol {tol}: max |residual|/KE0 = {w:.3e} over {t_end} s ({n} steps)");
        r.push(w);
    }
    r
}

/// From tol 1e-6 on, each decade must cut the residual at least in half (measured: rigid 3.5x,
/// 4.0x, flexible 2.3x, 3.8x per decade; see the figures below). From 1e-5 to 1e-6 it need not
/// fall: without the energy step test the position test alone passes over the contacts' first
/// tens of microseconds (dae.rs, `step_error`), which is why the step test exists.
fn assert_converges(r: &[f64]) {
    for i in 2..r.len() {
        assert!(r[i] < 0.5 * r[i - 1], "the ledger residual must fall with the tolerance: {r:?}");
    }
}

#[test]
fn residual_converges_with_the_tolerance_rigid_case1() {
    let r = converges(1, 0, 2.0);
    assert_converges(&r);
}

#[test]
fn residual_converges_with_the_tolerance_flexible_case4() {
    let r = converges(4, 3, 0.5);
    assert_converges(&r);
}

const T0: f64 = 20.0;
const SPAN: f64 = 10.0;

#[test]
fn parked_vehicle_creeps_and_friction_dissipates_the_wind_power() {
    // The default wind input: 10 m/s towards -x (interface.md).
    let s = setup(1, &[("wind.enable", "true")]);
    assert_eq!((Inputs::default().wind_speed, Inputs::default().wind_direction_deg), (10.0, 180.0));
    let p = s.vehicle.wind.load;
    let fw = 0.5 * p.density * p.cw * p.area * 10.0 * 10.0;
    let fr = s.vehicle.friction;
    let mu_needed = fw / (TOTAL_MASS * G);
    // mu_s w (3 - w^2) / 2 = mu_needed, w in (0, 1): bisection.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..100 {
        let w = 0.5 * (lo + hi);
        if 0.5 * fr.mu_static * w * (3.0 - w * w) < mu_needed {
            lo = w;
        } else {
            hi = w;
        }
    }
    let v_pred = 0.5 * (lo + hi) * fr.v_stiction;
    let calm = setup(1, &[]);
    let mut sim = sim_with(&calm, &SimOptions::default());
    sim.advance_to(T0).unwrap();
    let d0 = sim.outputs().energy.dissipated;
    sim.advance_to(T0 + SPAN).unwrap();
    let p_calm = (sim.outputs().energy.dissipated - d0) / SPAN;
    println!(
        "parked without wind, {T0}-{} s: dissipation {p_calm:.4} W (the footpads creep outwards), body speed {:.2e} m/s",
        T0 + SPAN,
        sim.outputs().body_vel[0].hypot(sim.outputs().body_vel[1])
    );
    for opts in [SimOptions::default(), SimOptions { energy_step_test: false, ..SimOptions::default() }] {
        let mut sim = sim_with(&s, &opts);
        sim.advance_to(T0).unwrap();
        let (x0, d0) = (sim.outputs().body_pos[0], sim.outputs().energy.dissipated);
        let mut vmin = f64::INFINITY;
        let mut vmax: f64 = 0.0;
        for t in grid(0.1, SPAN) {
            sim.advance_to(T0 + t).unwrap();
            let v = -sim.outputs().body_vel[0];
            vmin = vmin.min(v);
            vmax = vmax.max(v);
        }
        let o = sim.outputs();
        let v_mean = -(o.body_pos[0] - x0) / SPAN;
        let p_diss = (o.energy.dissipated - d0) / SPAN;
        println!(
            "parked, wind {fw:.1} N towards -x (step test {}): creep {T0}-{} s {:.4} mm/s (samples {:.4}..{:.4}), closed form {:.4} mm/s ({:+.3e}); dissipation {p_diss:.4} W, minus the calm run's {:.4} W, vs F_w v {:.4} W ({:+.3e}); steps {}",
            opts.energy_step_test,
            T0 + SPAN,
            v_mean * 1e3,
            vmin * 1e3,
            vmax * 1e3,
            v_pred * 1e3,
            v_mean / v_pred - 1.0,
            p_diss - p_calm,
            fw * v_mean,
            (p_diss - p_calm) / (fw * v_mean) - 1.0,
            sim.stats().steps
        );
        // Measured: creep 2.4e-3 below the closed form, dissipation 2.5e-3 above F_w v (the
        // closed form takes all four footpads sliding at the body's speed in the linear part of
        // the friction law; the vehicle leans downwind and the samples vary by 0.6 %): bounds
        // 1e-2, four times the figures. "Millimetres per second" (README) is this 3.17 mm/s.
        assert!((v_mean / v_pred - 1.0).abs() < 1e-2, "creep {v_mean} m/s vs closed form {v_pred} m/s");
        assert!(((p_diss - p_calm) / (fw * v_mean) - 1.0).abs() < 1e-2, "friction dissipation {p_diss} W vs F_w v {} W", fw * v_mean);
        // The calm run's own dissipation (feet creeping outwards) is negligible by then
        // (measured 0.0026 W, 3e-4 of the wind's).
        assert!(p_calm < 1e-3 * fw * v_mean * 3.0, "calm dissipation {p_calm} W");
    }
}
