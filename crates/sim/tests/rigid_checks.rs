//! The check values of vehicle.md reproduced at the model level (3-D lander, `Simulation`): masses,
//! the wind force applied in case 4, the thrust aftereffect of mode 1, the contact force law at
//! 15.17 mm, the leg kinematics, and the rejection of an impossible inertia.
//!
//! Run: `cargo test --release --test rigid_checks -- --nocapture` (figures are printed).
mod rigid_common;

use rigid_common::*;
use std::path::PathBuf;
use touchdown_core::math::V3;
use touchdown_model::lander::{Deck, Lander, Topology};
use touchdown_model::vehicle::{Vehicle, VehicleError, REFERENCE_TOML};
use touchdown_sim::Simulation;

#[test]
fn masses_of_the_assembled_model() {
    let v = Vehicle::reference();
    let (l, _) = Lander::new(&v, Topology::Redundant).unwrap();
    assert_eq!(l.inertia().len(), 13);
    let m = l.total_mass();
    println!("model total mass {m:.6} kg (vehicle.md 9380.26), weight {:.2} N", m * G);
    assert!((m - TOTAL_MASS).abs() < 1e-9);
    assert!((l.inertia()[0].mass - 8325.38).abs() < 1e-12, "cabin");
    // Every leg has the same three parts, the same as the vehicle description.
    for k in 0..4 {
        let ms: f64 = (1..4).map(|i| l.inertia()[3 * k + i].mass).sum();
        let expect = v.legs.main_strut.mass + v.legs.spring_rod.mass + v.legs.aux.mass;
        assert!((ms - expect).abs() < 1e-12);
    }
    // The simulation sees the same mass.
    let sim = Simulation::new(&setup(1, &[])).unwrap();
    assert!((sim.lander().total_mass() - TOTAL_MASS).abs() < 1e-9);
}

#[test]
fn wind_force_applied_in_case4() {
    let sim = Simulation::new(&setup(4, &[])).unwrap();
    let l = sim.lander();
    assert!(l.wind_enabled(), "case 4 has wind");
    let f = l.wind_force();
    println!("case 4 wind force applied: {:?} N, |F| = {:.3} N (vehicle.md 2629.7)", f.as_slice(), f.norm());
    assert!((f.norm() - 2629.7).abs() < 0.05);
    // Blowing towards -x (direction 180 deg), horizontal.
    assert!(f.x < 0.0 && f.y.abs() < 1e-9 && f.z == 0.0);
    // Case 1 has none.
    let sim1 = Simulation::new(&setup(1, &[])).unwrap();
    assert!(!sim1.lander().wind_enabled());
}

#[test]
fn thrust_aftereffect_mode1_in_case5() {
    let s = setup(5, &[]);
    assert_eq!(s.run.thrust_mode, 1);
    let mut sim = Simulation::new(&s).unwrap();
    // vehicle.md section 6 check values of f(t).
    let checks = [(0.0, 1.0), (0.3, 0.75), (1.0, 0.20222), (2.0, 2.5e-7)];
    for (t, f) in checks {
        if t > 0.0 {
            sim.advance_to(t).unwrap();
        }
        let thrust = sim.outputs().thrust;
        println!("case 5 thrust.T at {t} s = {thrust:.3} N, 92020 f(t) = {:.3} N, f = {:.6}", 92020.0 * f, thrust / 92020.0);
        assert!((thrust - 92020.0 * f).abs() < 92020.0 * 5e-6 + 0.05, "T({t}) = {thrust}");
    }
}

#[test]
fn contact_force_law_at_15_17_mm_on_the_model() {
    let v = Vehicle::reference();
    let (mut l, q_ref) = Lander::new(&v, Topology::Redundant).unwrap();
    let zero = vec![0.0; q_ref.len()];
    l.set_state(&q_ref, &zero);
    // Reference configuration: footpad sphere centres at z_B = -1.0, lowest points at -1.2. Raise
    // the deck so every sphere penetrates 15.17 mm; feet at rest.
    let delta = 15.17e-3;
    l.set_deck(Deck::from_inputs(0.0, [0.0, 0.0, -1.2 + delta], [0.0; 3], [0.0; 3], [0.0; 3]));
    for k in 0..4 {
        let c = l.contact_eval(k, 0.0);
        println!("leg {} at 15.17 mm: delta = {:.6e} m, Fn = {:.2} N (vehicle.md 23.0 kN)", k + 1, c.delta, c.fn_);
        assert!((c.delta - delta).abs() < 1e-12);
        assert!((c.fn_ - 23.0e3).abs() < 50.0, "Fn = {}", c.fn_);
        assert!(c.ft.norm() == 0.0, "no slip, no friction");
        assert!((c.n - V3::z()).norm() < 1e-15);
    }
}

/// Foot centre of leg `k` in the leg-plane coordinates (rho, t, z) of frame B.
fn foot_in_leg_plane(sim: &Simulation, k: usize) -> (f64, f64, f64) {
    let l = sim.lander();
    let kc = l.kin(0);
    let cab_com = V3::from(sim.setup().vehicle.cabin.com);
    let p = kc.a.transpose() * (V3::from(sim.outputs().legs[k].foot) - kc.r) + cab_com;
    let psi = sim.setup().vehicle.geometry.azimuths_deg[k].to_radians();
    let rho = V3::new(psi.cos(), psi.sin(), 0.0);
    let t = V3::new(-psi.sin(), psi.cos(), 0.0);
    (p.dot(&rho), p.dot(&t), p.z)
}

/// The 3-D model's footpad centre, in the leg plane, against the stroke through the first 0.3 s of
/// case 4 (the legs stroke at different times and rates, the cabin pitches): it lies on the planar
/// closure curve of vehicle.md section 3 and its slopes at s = 0 are the check values.
#[test]
fn leg_kinematics_measured_on_the_3d_model() {
    let s = setup(4, &[]);
    let v = s.vehicle.clone();
    let mut sim = Simulation::new(&s).unwrap();
    let mut worst: f64 = 0.0;
    let mut worst_t: f64 = 0.0;
    let mut samples: Vec<(f64, f64, f64)> = Vec::new();
    // The integrator's states (landing on the samples): the closure holds there to the
    // constraint tolerance (at an interpolated state only to the interpolation error, 1.6e-7 m).
    run_exact(&mut sim, &grid(1e-3, 0.3), |sim| {
        for k in 0..4 {
            let st = sim.outputs().legs[k].stroke;
            let (r, t, z) = foot_in_leg_plane(sim, k);
            let (rp, zp) = v.planar_foot(st);
            worst = worst.max((r - rp).abs()).max((z - zp).abs());
            worst_t = worst_t.max(t.abs());
            if k == 0 && (-0.002..=0.012).contains(&st) {
                samples.push((st, r, z));
            }
        }
    });
    // Local quadratic least-squares fits z(s), rho(s) over -2..12 mm: slope at s = 0.
    let fit = |pick: fn(&(f64, f64, f64)) -> f64| -> f64 {
        let mut a = [[0.0f64; 3]; 3];
        let mut b = [0.0f64; 3];
        for p in &samples {
            let x = [1.0, p.0, p.0 * p.0];
            for i in 0..3 {
                for j in 0..3 {
                    a[i][j] += x[i] * x[j];
                }
                b[i] += x[i] * pick(p);
            }
        }
        // Solve 3x3 by Cramer's rule.
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let mut m1 = a;
        for i in 0..3 {
            m1[i][1] = b[i];
        }
        det(m1) / det(a)
    };
    let dz = fit(|p| p.2);
    let dr = fit(|p| p.1);
    println!(
        "3-D leg kinematics (case 4, 0.3 s, {} samples of leg 1 in -2..12 mm): d(C_z)/ds = {dz:.5} (2.256), d(C_rho)/ds = {dr:.5} (1.543); max |foot - planar closure(s)| = {worst:.3e} m, max |out-of-plane t| = {worst_t:.3e} m (all legs)",
        samples.len()
    );
    assert!(samples.len() >= 5, "enough samples near s = 0");
    // The 3-D joints hold the planar closure to the constraint tolerance: measured 1.4e-11 m in
    // the plane, 2.3e-13 m out of it (all 96 rows stay within 1e-10 over 10 s,
    // rigid_redundancy.rs); bound 1e-10 (was 1e-8).
    assert!(worst < 1e-10, "foot off the planar closure curve by {worst} m");
    assert!(worst_t < 1e-10, "foot out of its leg plane by {worst_t} m");
    // vehicle.md rounds the slopes to 1e-3 (+-5e-4); measured 1.4e-4 and 3.4e-4 off them, with
    // the quadratic fit's own error: bound 1e-3 (was 2e-3).
    assert!((dz - 2.256).abs() < 1e-3, "d(C_z)/ds = {dz}");
    assert!((dr - 1.543).abs() < 1e-3, "d(C_rho)/ds = {dr}");
}

#[test]
fn impossible_aux_inertia_rejected() {
    let from = "inertia = [65.8, 55.3, 10.5]";
    assert!(REFERENCE_TOML.contains(from));
    let text = REFERENCE_TOML.replacen(from, "inertia = [65.8, 55.3, 1.18]", 1);
    let res_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../resources");
    match Vehicle::from_toml_str(&text, Some(&res_dir)) {
        Err(e @ VehicleError::Invalid { .. }) => {
            let msg = e.to_string();
            println!("aux Izz = 1.18 rejected: {msg}");
            assert!(msg.contains("legs.aux.inertia"), "{msg}");
        }
        other => panic!("expected an error naming legs.aux.inertia, got {other:?}"),
    }
    // Through a vehicle file and the configuration, too.
    let dir = std::env::temp_dir().join(format!("touchdown-rigid-checks-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("data")).unwrap();
    for f in ["spring_stiffness.csv", "spring_damping.csv"] {
        std::fs::copy(res_dir.join("data").join(f), dir.join("data").join(f)).unwrap();
    }
    let path = dir.join("vehicle.toml");
    std::fs::write(&path, &text).unwrap();
    let r = touchdown_sim::config::Config::from_vehicle_file(&path);
    let _ = std::fs::remove_dir_all(&dir);
    let msg = r.expect_err("the file must be rejected").to_string();
    println!("  via Config::from_vehicle_file: {msg}");
    assert!(msg.contains("legs.aux.inertia"), "{msg}");
}
