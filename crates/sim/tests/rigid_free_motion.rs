//! Evidence for the equations of motion without contact: free flight of the whole vehicle follows
//! the analytic parabola; a torque-free spinning rigid body conserves angular momentum (and,
//! for rho_inf = 1, kinetic energy).
//!
//! Run: `cargo test --release --test rigid_free_motion -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use touchdown_core::body::{BodyKin, RigidInertia};
use touchdown_core::integrator::{DaeModel, GaSettings, GenAlpha, StepState};
use touchdown_core::math::{cardan_b, rot_x, rot_y, rot_z, M3, V3};
use touchdown_sim::Simulation;

/// Whole-vehicle centre-of-mass velocity from the body states.
fn com_velocity(sim: &Simulation) -> V3 {
    let l = sim.lander();
    let mut p = V3::zeros();
    for (b, ine) in l.inertia().iter().enumerate() {
        p += l.kin(b).point_vel(&(ine.first_moment / ine.mass)) * ine.mass;
    }
    p / l.total_mass()
}

/// Case 4 set 20 m above the ground (tilted, pitching, moving sideways): over 1 s the CoM follows
/// `c0 + v0 t + a t^2 / 2` with `a = (0, 0, -g)` (no wind) or `a = g + F_wind / M` (wind on).
fn free_flight(wind: bool) -> f64 {
    let s = setup(4, &[("init.clearance", "20.0"), ("wind.enable", if wind { "true" } else { "false" })]);
    let mut sim = Simulation::new(&s).unwrap();
    let c0 = sim.lander().vehicle_com();
    let v0 = com_velocity(&sim);
    let m = sim.lander().total_mass();
    let fw = if wind { sim.lander().wind_force() } else { V3::zeros() };
    let acc = V3::new(0.0, 0.0, -G) + fw / m;
    let mut worst: f64 = 0.0;
    let mut worst_v: f64 = 0.0;
    let times = grid(0.01, 1.0);
    run(&mut sim, &times, |s| {
        let t = s.time();
        let expect = c0 + v0 * t + acc * (0.5 * t * t);
        worst = worst.max((s.lander().vehicle_com() - expect).norm());
        worst_v = worst_v.max((com_velocity(s) - (v0 + acc * t)).norm());
        for k in 0..4 {
            assert!(!s.outputs().legs[k].in_contact, "no contact expected in free flight");
        }
    });
    println!(
        "free flight (case 4, clearance 20 m, wind {wind}): |F_w| = {:.3} N, max |CoM - parabola| = {worst:.3e} m, max |v_CoM - analytic| = {worst_v:.3e} m/s over 1 s, {} steps",
        fw.norm(),
        sim.stats().steps
    );
    assert!(worst < 1e-6, "CoM departs from the parabola by {worst:e} m");
    assert!(worst_v < 1e-6, "CoM velocity departs by {worst_v:e} m/s");
    worst
}

#[test]
fn free_flight_com_follows_parabola() {
    free_flight(false);
}

#[test]
fn free_flight_with_wind_com_follows_parabola() {
    free_flight(true);
}

/// One free rigid body, no constraints, no gravity: `M(q) q_ddot = Q_v(q, v)`.
struct Spinner {
    body: RigidInertia,
}

impl Spinner {
    fn res6(&self, q: &[f64], v: &[f64], qdd: &[f64]) -> [f64; 6] {
        let kin = BodyKin::new(q, v);
        let m = self.body.mass_matrix(&kin);
        let qv = self.body.quadratic_velocity(&kin);
        let mut r = [0.0; 6];
        for i in 0..6 {
            r[i] = (0..6).map(|j| m[(i, j)] * qdd[j]).sum::<f64>() - qv[i];
        }
        r
    }
}

impl DaeModel for Spinner {
    fn n(&self) -> usize {
        6
    }
    fn m(&self) -> usize {
        0
    }
    fn partition(&self) -> (Vec<Vec<usize>>, Vec<usize>) {
        (vec![], (0..6).collect())
    }
    fn residual(&mut self, _t: f64, q: &[f64], v: &[f64], qdd: &[f64], _lam: &[f64], r: &mut [f64]) {
        r[..6].copy_from_slice(&self.res6(q, v, qdd));
    }
    /// `M + cv dR/dv + ck dR/dq` (the derivatives by central differences: a test oracle).
    fn iteration_matrix(&mut self, _t: f64, q: &[f64], v: &[f64], qdd: &[f64], _lam: &[f64], cv: f64, ck: f64, mat: &mut [f64]) {
        let kin = BodyKin::new(q, v);
        let m = self.body.mass_matrix(&kin);
        let h = 1e-7;
        for j in 0..6 {
            let (mut qp, mut qm, mut vp, mut vm) = (q.to_vec(), q.to_vec(), v.to_vec(), v.to_vec());
            qp[j] += h;
            qm[j] -= h;
            vp[j] += h;
            vm[j] -= h;
            let (rqp, rqm) = (self.res6(&qp, v, qdd), self.res6(&qm, v, qdd));
            let (rvp, rvm) = (self.res6(q, &vp, qdd), self.res6(q, &vm, qdd));
            for i in 0..6 {
                mat[i * 6 + j] = m[(i, j)] + cv * (rvp[i] - rvm[i]) / (2.0 * h) + ck * (rqp[i] - rqm[i]) / (2.0 * h);
            }
        }
    }
    fn constraints(&mut self, _t: f64, _q: &[f64], _v: &[f64], _out: &mut [f64]) {}
    fn gamma(&mut self, _t: f64, _q: &[f64], _v: &[f64], _out: &mut [f64]) {}
    fn n_events(&self) -> usize {
        0
    }
    fn events(&mut self, _t: f64, _q: &[f64], _v: &[f64], _g: &mut [f64], _gdot: &mut [f64]) {}
    fn accept(&mut self, _s0: &StepState, _s1: &StepState) {}
}

/// Angular momentum about the CoM in G (`A J omega_bar`) and kinetic energy.
fn momentum_energy(body: &RigidInertia, q: &[f64], v: &[f64]) -> (V3, f64) {
    let kin = BodyKin::new(q, v);
    (kin.a * (body.inertia * kin.wb), body.kinetic_energy(&kin))
}

/// Integrate the spinner for 10 s; returns (max relative drift of H, max relative drift of T,
/// steps, largest |theta_2| seen).
fn spin(rho_inf: f64, tol: f64) -> (f64, f64, u64, f64) {
    // Asymmetric inertia whose principal axes are not the body axes.
    let jp = M3::from_diagonal(&V3::new(2.0, 3.0, 5.0));
    let r = rot_x(0.3) * rot_y(-0.2) * rot_z(0.5);
    let body = RigidInertia::from_com(7.0, V3::zeros(), r * jp * r.transpose());
    assert!(body.inertia[(0, 1)].abs() > 0.1 && body.inertia[(1, 2)].abs() > 0.1);
    // Spin mostly about body z, not a principal axis (omega not parallel to J omega).
    let wb = V3::new(0.4, -0.3, 3.0);
    let jw = body.inertia * wb;
    assert!(jw.cross(&wb).norm() / (jw.norm() * wb.norm()) > 0.05, "spin axis must not be principal");
    let th0 = V3::new(0.05, -0.1, 0.2);
    let thd0 = cardan_b(&th0).try_inverse().unwrap() * wb;
    let q0 = [0.1, -0.2, 0.3, th0.x, th0.y, th0.z];
    let v0 = [0.5, 0.0, -0.25, thd0.x, thd0.y, thd0.z];
    let (h0, t0) = momentum_energy(&body, &q0, &v0);
    let mut model = Spinner { body };
    let settings = GaSettings { rho_inf, tol, h_max: 1e-2, ..GaSettings::default() };
    let mut ga = GenAlpha::new(&mut model, settings, 0.0, &q0, &v0).unwrap();
    let (mut dh, mut dt, mut th2): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for t in grid(0.01, 10.0) {
        ga.advance_to(&mut model, t).unwrap();
        let c = &ga.st.cur;
        let (h, e) = momentum_energy(&body, &c.q, &c.v);
        dh = dh.max((h - h0).norm() / h0.norm());
        dt = dt.max((e - t0).abs() / t0);
        th2 = th2.max(c.q[4].abs());
        // Free translation: the CoM moves uniformly.
        for i in 0..3 {
            assert!((c.q[i] - (q0[i] + v0[i] * t)).abs() < 1e-9 * (1.0 + t), "translation drifts");
        }
    }
    (dh, dt, ga.st.stats.steps, th2)
}

#[test]
fn torque_free_spinning_body_conserves_angular_momentum() {
    // The error test is on positions (the attitude angles): the angular velocity, and with it
    // the momentum, is one order less accurate and converges as ~tol^0.6 (measured: 1.3e-4 at
    // 1e-6, 1.5e-5 at 1e-8, 3.7e-6 at 1e-9 over 10 s of tumbling).
    for rho in [1.0, 0.6] {
        let mut last: Option<(f64, f64)> = None;
        for tol in [1e-6, 1e-7, 1e-8, 1e-9] {
            let (dh, dt, steps, th2) = spin(rho, tol);
            println!("spinner rho_inf {rho}, tol {tol:e}: max |H - H0|/|H0| = {dh:.3e}, max |T - T0|/T0 = {dt:.3e}, {steps} steps, max |theta2| = {th2:.3} rad, 10 s");
            assert!(th2 < 1.2, "stayed clear of the Cardan singularity");
            if tol == 1e-6 {
                assert!(dh < 2e-4, "angular momentum drift {dh:e} at the default tolerance");
                assert!(dt < if rho == 1.0 { 1e-4 } else { 3e-4 }, "kinetic energy drift {dt:e} at the default tolerance");
            }
            if tol == 1e-9 {
                assert!(dh < 1e-5, "angular momentum drift {dh:e} at tol 1e-9");
                assert!(dt < 1e-5, "kinetic energy drift {dt:e} at tol 1e-9");
            }
            if let Some((h0, _)) = last {
                assert!(dh < h0 / 1.8, "momentum drift must fall with the tolerance: {h0:e} -> {dh:e}");
            }
            last = Some((dh, dt));
        }
    }
}
