//! Evidence for the equations of motion without contact: free flight of the whole vehicle follows
//! the analytic parabola; a torque-free spinning rigid body conserves angular momentum (and,
//! for rho_inf = 1, kinetic energy); tumbling through many turns about a horizontal axis (its
//! angles re-based before every approach to the Cardan singularity), a single body and the whole
//! vehicle, rigid and flexible, conserve angular momentum and energy.
//!
//! Run: `cargo test --release --test rigid_free_motion -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use touchdown_core::body::{BodyKin, RigidInertia};
use touchdown_core::integrator::{DaeModel, GaSettings, GenAlpha, StepState};
use touchdown_core::math::{cardan_b, needs_rebase, rebase_cardan, rot_x, rot_y, rot_z, M3, V3};
use touchdown_sim::config::{Config, ParamValue};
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

/// The spinner with its angles relative to a reference orientation, re-based between steps
/// (`math::rebase_cardan`, as the lander's bodies): the same equations in every chart.
struct BasedSpinner {
    body: RigidInertia,
    base: M3,
    switches: u64,
}

impl BasedSpinner {
    fn kin(&self, q: &[f64], v: &[f64]) -> BodyKin {
        BodyKin::with_base(q, v, &self.base)
    }
    fn res6(&self, q: &[f64], v: &[f64], qdd: &[f64]) -> [f64; 6] {
        let kin = self.kin(q, v);
        let m = self.body.mass_matrix(&kin);
        let qv = self.body.quadratic_velocity(&kin);
        let mut r = [0.0; 6];
        for i in 0..6 {
            r[i] = (0..6).map(|j| m[(i, j)] * qdd[j]).sum::<f64>() - qv[i];
        }
        r
    }
}

impl DaeModel for BasedSpinner {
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
    /// `M + cv dR/dv + ck dR/dq` (central differences, as the plain spinner's).
    fn iteration_matrix(&mut self, _t: f64, q: &[f64], v: &[f64], qdd: &[f64], _lam: &[f64], cv: f64, ck: f64, mat: &mut [f64]) {
        let m = self.body.mass_matrix(&self.kin(q, v));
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
    fn recoordinate(&mut self, s: &mut StepState) -> bool {
        let th = V3::new(s.q[3], s.q[4], s.q[5]);
        if !needs_rebase(&th) {
            return false;
        }
        let rb = rebase_cardan(&self.base, &th, &V3::new(s.v[3], s.v[4], s.v[5]));
        let qdd = rb.accel(&V3::new(s.qdd[3], s.qdd[4], s.qdd[5]));
        let a = rb.accel(&V3::new(s.a[3], s.a[4], s.a[5]));
        for c in 0..3 {
            s.q[3 + c] = 0.0;
            s.v[3 + c] = rb.thd[c];
            s.qdd[3 + c] = qdd[c];
            s.a[3 + c] = a[c];
        }
        self.base = rb.base;
        self.switches += 1;
        true
    }
}

/// The asymmetric body of `spin`, tumbling mostly about the global y axis (horizontal) at
/// 3 rad/s from theta = 0: over 10 s about 5 turns, the plain Cardan angles' theta2 would pass
/// +-90 deg every half turn. Returns (max relative drift of H, of T, steps, re-basings).
fn tumble(rho_inf: f64, tol: f64) -> (f64, f64, u64, u64) {
    let jp = M3::from_diagonal(&V3::new(2.0, 3.0, 5.0));
    let r = rot_x(0.3) * rot_y(-0.2) * rot_z(0.5);
    let body = RigidInertia::from_com(7.0, V3::zeros(), r * jp * r.transpose());
    let w = V3::new(0.2, 3.0, -0.3); // global = body frame at theta = 0
    let q0 = [0.1, -0.2, 0.3, 0.0, 0.0, 0.0];
    let v0 = [0.5, 0.0, -0.25, w.x, w.y, w.z];
    let mut model = BasedSpinner { body, base: M3::identity(), switches: 0 };
    let mom = |m: &BasedSpinner, q: &[f64], v: &[f64]| {
        let kin = m.kin(q, v);
        (kin.a * (m.body.inertia * kin.wb), m.body.kinetic_energy(&kin))
    };
    let (h0, t0) = mom(&model, &q0, &v0);
    let settings = GaSettings { rho_inf, tol, h_max: 1e-2, ..GaSettings::default() };
    let mut ga = GenAlpha::new(&mut model, settings, 0.0, &q0, &v0).unwrap();
    let (mut dh, mut dt): (f64, f64) = (0.0, 0.0);
    let mut turned = 0.0f64;
    let mut last_a = M3::identity();
    for t in grid(0.01, 10.0) {
        ga.advance_to(&mut model, t).unwrap_or_else(|e| panic!("tumble at {t}: {e}"));
        let c = &ga.st.cur;
        let (h, e) = mom(&model, &c.q, &c.v);
        dh = dh.max((h - h0).norm() / h0.norm());
        dt = dt.max((e - t0).abs() / t0);
        let a = model.kin(&c.q, &c.v).a;
        turned += ((last_a.transpose() * a).trace() - 1.0).mul_add(0.5, 0.0).clamp(-1.0, 1.0).acos();
        last_a = a;
        for i in 0..3 {
            assert!((c.q[i] - (q0[i] + v0[i] * t)).abs() < 1e-9 * (1.0 + t), "translation drifts");
        }
    }
    assert!(turned > 4.0 * std::f64::consts::TAU, "turned {turned} rad");
    (dh, dt, ga.st.stats.steps, model.switches)
}

#[test]
fn tumbling_body_through_many_turns_conserves_momentum_and_energy() {
    // Measured (tol 1e-6, 21 re-basings over 10 s): rho_inf 1: |dH|/H 3.3e-4, |dT|/T 1.6e-4;
    // rho_inf 0.6: 4.7e-4, 3.4e-4; converging with the tolerance as ~tol^0.6 like the spinner
    // above (the error test is on the angles; the angular velocity is one order less accurate):
    // at 1e-9 below 7.4e-6.
    let mut res = Vec::new();
    for rho in [1.0, 0.6] {
        for tol in [1e-6, 1e-7, 1e-8, 1e-9] {
            let (dh, dt, steps, switches) = tumble(rho, tol);
            println!("tumbling body rho_inf {rho}, tol {tol:e}: max |H - H0|/|H0| = {dh:.3e}, max |T - T0|/T0 = {dt:.3e}, {steps} steps, {switches} re-basings, 10 s");
            res.push((rho, tol, dh, dt, switches));
        }
    }
    for rho in [1.0, 0.6] {
        let mut last: Option<f64> = None;
        for &(_, tol, dh, dt, switches) in res.iter().filter(|r| r.0 == rho) {
            assert!(switches > 15, "re-based through the turns ({switches})");
            if tol == 1e-6 {
                assert!(dh < 1e-3, "angular momentum drift {dh:e} at the default tolerance");
                assert!(dt < if rho == 1.0 { 5e-4 } else { 1e-3 }, "kinetic energy drift {dt:e} at the default tolerance");
            }
            if tol == 1e-9 {
                assert!(dh < 3e-5 && dt < 3e-5, "drifts {dh:e}, {dt:e} at tol 1e-9");
            }
            if let Some(h0) = last {
                assert!(dh < h0, "momentum drift must fall with the tolerance: {h0:e} -> {dh:e}");
            }
            last = Some(dh);
        }
    }
}

/// The whole vehicle's angular momentum about its centre of mass, in G, from the generalized
/// momenta `p = M v` (the residual is linear in the accelerations: `M v = r(v) - r(0)`): a
/// rigid rotation `e eps` of the whole vehicle about the CoM moves body `b` by
/// `dr = e x (r_b - C) eps`, `dtheta = K_b^-1 e eps` and leaves the modal coordinates, so
/// `H . e = sum_b p_b . (e x (r_b - C), K_b^-1 e, 0)` — for flexible bodies too.
fn vehicle_momentum(sim: &mut Simulation) -> V3 {
    let st = sim.step_state().clone();
    let com = sim.lander().vehicle_com();
    let mut l = sim.lander().clone();
    let (n, m) = (l.n(), l.m());
    let (mut r1, mut r0) = (vec![0.0; n + m], vec![0.0; n + m]);
    let lam = vec![0.0; m];
    l.residual(st.t, &st.q, &st.v, &st.v, &lam, &mut r1);
    l.residual(st.t, &st.q, &st.v, &vec![0.0; n], &lam, &mut r0);
    l.set_state(&st.q, &st.v);
    let mut h = V3::zeros();
    for b in 0..touchdown_model::lander::BODIES {
        let o = l.coords(b).start;
        let p = |i: usize| r1[o + i] - r0[o + i];
        let kin = l.kin(b);
        let kinv = kin.k.try_inverse().expect("K invertible (re-based before the singularity)");
        for (ax, e) in [V3::x(), V3::y(), V3::z()].iter().enumerate() {
            let dr = e.cross(&(kin.r - com));
            let dth = kinv * e;
            h[ax] += (0..3).map(|i| p(i) * dr[i] + p(3 + i) * dth[i]).sum::<f64>();
        }
    }
    h
}

/// The whole vehicle tumbling in free flight, 2 km up (no contact in 10 s), at 180 deg/s about
/// the horizontal y axis (plus 10 and 20 deg/s about x and z): 5 turns, every body crossing the
/// old singularity ten times. Returns (max |H - H0| / |H0|, max |ledger residual| / KE0,
/// re-basings, steps).
fn vehicle_tumble(modes: i32) -> (f64, f64, u64, u64) {
    let mut c = Config::reference();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    for (k, v) in [("init.clearance", "2000"), ("init.vz", "0"), ("init.wx", "10"), ("init.wy", "180"), ("init.wz", "20")] {
        c.set_from_str(k, v).unwrap();
    }
    let mut sim = Simulation::new(&c.resolve().unwrap()).unwrap();
    let h0 = vehicle_momentum(&mut sim);
    if modes == 0 {
        // The formula against the rigid bodies' momenta `m (r - C) x r_dot + A J omega_bar`.
        let l = sim.lander();
        let com = l.vehicle_com();
        let direct: V3 = (0..touchdown_model::lander::BODIES)
            .map(|b| {
                let (k, ine) = (l.kin(b), &l.inertia()[b]);
                (k.r - com).cross(&k.rd) * ine.mass + k.a * (ine.inertia * k.wb)
            })
            .sum();
        assert!((direct - h0).norm() < 1e-10 * h0.norm(), "{direct} vs {h0}");
    }
    let ke0 = sim.outputs().energy.kinetic;
    let (mut dh, mut de) = (0.0f64, 0.0f64);
    for t in grid(0.05, 10.0) {
        sim.advance_to(t).unwrap_or_else(|e| panic!("modes {modes}, t {t}: {e}"));
        dh = dh.max((vehicle_momentum(&mut sim) - h0).norm() / h0.norm());
        de = de.max(sim.outputs().energy.residual.abs() / ke0);
        assert!(sim.outputs().legs.iter().all(|l| !l.in_contact) && sim.outputs().body_contact_fn == 0.0);
    }
    (dh, de, sim.lander().frames().switches, sim.stats().steps)
}

#[test]
fn tumbling_vehicle_in_free_flight_conserves_momentum_and_energy() {
    let res: Vec<_> = [0, 3].iter().map(|&modes| (modes, vehicle_tumble(modes))).collect();
    for &(modes, (dh, de, switches, steps)) in &res {
        println!("tumbling vehicle, modes {modes}: max |H - H0|/|H0| = {dh:.3e}, max |ledger residual| = {de:.3e} of KE0, {switches} re-basings, {steps} steps, 10 s");
    }
    // Measured (tol 1e-6, 221 re-basings, 17 per body): rigid |dH|/H 8.4e-5, ledger 1.1e-4 of
    // KE0; 3 modes 7.5e-5, 1.2e-4. Bounds about 3 times the larger.
    for &(modes, (dh, de, switches, _)) in &res {
        assert!(switches > 13 * 10, "every body re-based through the turns ({switches})");
        assert!(dh < 3e-4, "modes {modes}: angular momentum drift {dh:e}");
        assert!(de < 3e-4, "modes {modes}: ledger residual {de:e} of KE0");
    }
}
