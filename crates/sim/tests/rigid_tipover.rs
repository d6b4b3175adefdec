//! A vehicle that tips over (issue 17): the cabin's contact with the deck (a cylinder with end
//! caps) against a brute-force oracle and finite differences, and case 4 rigid with lateral
//! touchdown velocities of -8 and -12 m/s simulated to rest: the bodies' angle coordinates are
//! re-based before the Cardan singularity, the cabin comes to lie on the deck, the energy ledger
//! closes, a state saved across the re-basings continues bit-identically.
//!
//! Run: `cargo test --release -p touchdown-sim --test rigid_tipover -- --nocapture`.
mod rigid_common;
mod tipover_common;

use rigid_common::*;
use tipover_common::*;
use touchdown_core::integrator::DaeModel;
use touchdown_core::math::V3;
use touchdown_model::lander::{Deck, Lander, Topology, CABIN_CONTACTS};
use touchdown_model::vehicle::Vehicle;
use touchdown_sim::Simulation;

/// The reference lander with the cabin turned to the Cardan angles `th` (plain, as the
/// coordinates of a body that was never re-based) and moving with `v`; the legs stay at their
/// reference coordinates (the joints are not closed: only the cabin's contact is evaluated).
fn lander_with_cabin(th: V3, z: f64, v: &[f64; 6]) -> (Lander, Vec<f64>, Vec<f64>) {
    let (mut l, q_ref) = Lander::new(&Vehicle::reference(), Topology::Redundant).unwrap();
    let mut q = q_ref.clone();
    q[2] = z;
    q[3..6].copy_from_slice(th.as_slice());
    let mut vv = vec![0.0; q.len()];
    vv[..6].copy_from_slice(v);
    l.set_state(&q, &vv);
    (l, q, vv)
}

/// The lowest point of each end-cap rim, as the contact finds it, against the lowest of 200 000
/// points sampled on that rim; the penetration's gradient (the envelope theorem: the material
/// point's Jacobian at the lowest point) and rate against finite differences, on a tilted deck.
#[test]
fn cabin_contact_matches_brute_force_and_finite_differences() {
    let v = [0.3, -0.2, -1.1, 0.4, -0.7, 0.25];
    for th in [V3::new(0.3, 1.2, -0.4), V3::new(-1.4, 0.2, 0.9), V3::new(0.05, -1.5, 2.0)] {
        let (mut l, q, vv) = lander_with_cabin(th, 1.4, &v);
        l.set_deck(Deck::from_inputs(0.0, [0.1, -0.2, 0.05], [0.03, -0.05, 0.4], [0.0; 3], [0.0; 3]));
        l.set_state(&q, &vv);
        let (o, n) = l.deck().plane(0.0);
        let cyl = *l.cabin_cylinder();
        let r = cyl.contact.radius;
        for e in 0..CABIN_CONTACTS {
            let ce = l.cabin_contact_eval(e, 0.0);
            // Oracle: sample the rim.
            let kc = *l.kin(0);
            let nsamp = 200_000;
            let lowest = (0..nsamp)
                .map(|i| {
                    let phi = i as f64 / nsamp as f64 * std::f64::consts::TAU;
                    let p = kc.point(&(cyl.caps[e] + V3::new(phi.cos(), phi.sin(), 0.0) * r));
                    (p - o).dot(&n)
                })
                .fold(f64::INFINITY, f64::min);
            // Sampling error <= r (dphi)^2 / 8 = 1.5e-10 m.
            assert!((ce.delta + lowest).abs() < 1e-9, "cap {e} at {th}: delta {} vs sampled {}", ce.delta, -lowest);
            // Gradient: d delta / dq_cabin = -n^T jp.
            let h = 1e-6;
            let grad = -(n.transpose() * ce.jp);
            for c in 0..6 {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[c] += h;
                qm[c] -= h;
                l.set_state(&qp, &vv);
                let dp = l.cabin_contact_eval(e, 0.0).delta;
                l.set_state(&qm, &vv);
                let dm = l.cabin_contact_eval(e, 0.0).delta;
                let fd = (dp - dm) / (2.0 * h);
                assert!((fd - grad[c]).abs() < 1e-7 * (1.0 + grad[c].abs()), "cap {e} at {th}: d delta/dq[{c}] {} vs {fd}", grad[c]);
            }
            // Rate along q + v t.
            let path = |l: &mut Lander, s: f64| {
                let qs: Vec<f64> = q.iter().zip(&vv).map(|(a, b)| a + b * s).collect();
                l.set_state(&qs, &vv);
                l.cabin_contact_eval(e, 0.0).delta
            };
            let fd = (path(&mut l, h) - path(&mut l, -h)) / (2.0 * h);
            l.set_state(&q, &vv);
            assert!((fd - ce.delta_dot).abs() < 1e-7, "cap {e} at {th}: delta_dot {} vs {fd}", ce.delta_dot);
            println!("cabin at theta {th:?}, cap {e}: delta {:.6} m (sampled {:.6}), delta_dot {:.6} m/s", ce.delta, -lowest, ce.delta_dot);
        }
    }
    // Lying along a generator line (axis horizontal), both rims touch at the same depth.
    let (l, _, _) = lander_with_cabin(V3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0), 1.49, &[0.0; 6]);
    let (d0, d1) = (l.cabin_contact_eval(0, 0.0).delta, l.cabin_contact_eval(1, 0.0).delta);
    assert!((d0 - 0.01).abs() < 1e-12 && (d1 - 0.01).abs() < 1e-12, "{d0} {d1}");
}

/// The Newton matrix's cabin block holds the contact's analytic stiffness and damping: with the
/// cabin's rim in the deck (its other rows see no force element), `[M + cv C + ck K]` minus `M`
/// against central differences of the residual in the cabin's positions and velocities. The
/// geometric term (the force held fixed while its Jacobian turns and its point moves along the
/// rim) is left out of the quasi-Newton matrix, as for the footpads (docs/formulation.md
/// section 6): it is computed here by differences of `jp^T F` at fixed `F` and added back.
#[test]
fn cabin_contact_newton_blocks_match_finite_differences() {
    // Cabin lying at 80 deg, its lower rim 5 mm in the ground; for the damping, sliding and
    // sinking.
    let th = V3::new(0.1, 80f64.to_radians(), 0.2);
    let v = [0.4, 0.1, -0.05, 0.02, -0.03, 0.01];
    let (mut l, mut q, vv) = lander_with_cabin(th, 2.0, &v);
    let d = (0..CABIN_CONTACTS).map(|e| l.cabin_contact_eval(e, 0.0).delta).fold(f64::NEG_INFINITY, f64::max);
    q[2] -= d + 5e-3;
    // The stiffness at rest (moving, the force also changes with q through the velocity of the
    // contact point, a velocity-dependent term the quasi-Newton matrix leaves out as well).
    let v0 = vec![0.0; vv.len()];
    l.set_state(&q, &v0);
    let ce: Vec<_> = (0..CABIN_CONTACTS).map(|e| l.cabin_contact_eval(e, 0.0)).collect();
    assert!(ce.iter().any(|c| c.fn_ > 1e3), "the cabin is in contact");
    let (n, m) = (l.n(), l.m());
    let nt = n + m;
    let zq = vec![0.0; n];
    let zl = vec![0.0; m];
    let mut m0 = vec![0.0; nt * nt];
    let mut mk = vec![0.0; nt * nt];
    let mut m0v = vec![0.0; nt * nt];
    let mut mc = vec![0.0; nt * nt];
    l.iteration_matrix(0.0, &q, &v0, &zq, &zl, 0.0, 0.0, &mut m0);
    l.iteration_matrix(0.0, &q, &v0, &zq, &zl, 0.0, 1.0, &mut mk);
    l.iteration_matrix(0.0, &q, &vv, &zq, &zl, 0.0, 0.0, &mut m0v);
    l.iteration_matrix(0.0, &q, &vv, &zq, &zl, 1.0, 0.0, &mut mc);
    let mut r = vec![0.0; nt];
    let mut res = |l: &mut Lander, q: &[f64], v: &[f64]| -> Vec<f64> {
        l.residual(0.0, q, v, &zq, &zl, &mut r);
        r[..6].to_vec()
    };
    // The generalized contact force with the forces frozen at q.
    let geo = |l: &mut Lander, q: &[f64]| -> Vec<f64> {
        l.set_state(q, &v0);
        let mut g = vec![0.0; 6];
        for (e, c0) in ce.iter().enumerate() {
            let qf = l.cabin_contact_eval(e, 0.0).jp.transpose() * c0.force;
            for i in 0..6 {
                g[i] += qf[i];
            }
        }
        g
    };
    let (mut kerr, mut kmax, mut cerr, mut cmax, mut gmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for c in 0..6 {
        let hq = 1e-7;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[c] += hq;
        qm[c] -= hq;
        let (gp, gm) = (geo(&mut l, &qp), geo(&mut l, &qm));
        let (rp, rm) = (res(&mut l, &qp, &v0), res(&mut l, &qm, &v0));
        let (mut vp, mut vm) = (vv.clone(), vv.clone());
        vp[c] += hq;
        vm[c] -= hq;
        let (sp, sm) = (res(&mut l, &q, &vp), res(&mut l, &q, &vm));
        for i in 0..6 {
            let kgeo = -(gp[i] - gm[i]) / (2.0 * hq);
            gmax = gmax.max(kgeo.abs());
            let kfd = (rp[i] - rm[i]) / (2.0 * hq) - kgeo;
            let cfd = (sp[i] - sm[i]) / (2.0 * hq);
            let kan = mk[i * nt + c] - m0[i * nt + c];
            let can = mc[i * nt + c] - m0v[i * nt + c];
            kerr = kerr.max((kan - kfd).abs());
            kmax = kmax.max(kfd.abs());
            cerr = cerr.max((can - cfd).abs());
            cmax = cmax.max(cfd.abs());
        }
    }
    println!("cabin contact blocks: stiffness max |K_an - (K_fd - K_geometric)| = {kerr:.3e} of max |K| {kmax:.3e} (geometric term up to {gmax:.3e}, not in the matrix); damping max |C_an - C_fd| = {cerr:.3e} of {cmax:.3e}");
    assert!(kmax > 1e6 && cmax > 1e5, "the contact is stiff and damped");
    // Both to the differences' noise (measured: stiffness 7e-10, damping 3.7e-6 relative; the
    // geometric term left out is 4 % of the largest stiffness entry here).
    assert!(kerr < 5e-9 * kmax, "stiffness block");
    assert!(cerr < 2e-5 * cmax, "damping block");
}

// Measured (tol 1e-6, 10 ms samples): -8 m/s: tipped over at 1.993 s; at 10 s tilt 97.27 deg,
// balanced on footpad 3 and the nose rim, both right below the axis (the symmetric case 4 stays
// in that unstable balance until round-off rolls it, after 10 s), nose axis 1.471 m, bottom
// 3.421 m, ledger within 1.7e-4 of KE0, 26 re-basings (every body at 45 and at 90 deg).
// -12 m/s: tipped over at 1.696 s, the same pose at 10 s (the roll has begun: 4.8e-2 m/s),
// ledger 1.6e-4.
#[test]
fn tip_over_at_8_m_per_s_comes_to_rest_on_its_side() {
    check_tip_over("case 4 rigid, vx = -8 m/s", &tip_over(-8.0, 0.0, 0, 10.0));
}

#[test]
fn tip_over_at_12_m_per_s_comes_to_rest_on_its_side() {
    check_tip_over("case 4 rigid, vx = -12 m/s", &tip_over(-12.0, 0.0, 0, 10.0));
}

/// With a small asymmetry (init.vy = 0.1 m/s), the -12 m/s vehicle does not stay in the
/// symmetric balance: it rolls onto footpads 2 and 3 (about 4 s) and rests on them and the nose
/// rim. Measured at 10 s: tilt 93.86 deg, bottom axis 2.52 m, nose 1.48 m, footpads 28.8 and
/// 28.6 kN, cabin 34.7 kN, ledger 2.2e-4 of KE0, creeping at 3.3 mm/s (the Adams friction law has no sticking,
/// vehicle.md section 5). (Without it the round-off of the symmetric case rolls it the same way
/// between 11 and 14 s.)
#[test]
fn asymmetric_tip_over_at_12_m_per_s_rests_on_two_footpads() {
    let r = tip_over(-12.0, 0.1, 0, 10.0);
    check_tip_over("case 4 rigid, vx = -12 m/s, vy = 0.1 m/s", &r);
    let o = &r.last;
    let on: Vec<usize> = (0..4).filter(|&k| o.legs[k].fn_ > 1e3).collect();
    assert_eq!(on.len(), 2, "two footpads carry the bottom end: {on:?}");
    let (f1, f2) = (o.legs[on[0]].fn_, o.legs[on[1]].fn_);
    assert!((f1 - f2).abs() < 0.05 * (f1 + f2), "nearly equal: {f1} {f2}");
    assert!(o.body_tilt_deg > 92.0 && o.body_tilt_deg < 96.0, "tilt {}", o.body_tilt_deg);
    assert!(r.max_speed_last_s < 0.01, "at rest but for the friction creep: {}", r.max_speed_last_s);
}

/// A state saved before the tip-over, restored (in memory and through bytes, into a fresh
/// simulation) continues bit-identically through the re-basings and the cabin's impact; a
/// reference orientation that is not a rotation is rejected.
#[test]
fn state_round_trip_across_re_basings_is_bit_identical() {
    let s = setup(4, &[("init.vx", "-8")]);
    let times: Vec<f64> = grid(0.05, 4.5).into_iter().filter(|&t| t > 1.0 + 1e-9).collect();
    let mut a = Simulation::new(&s).unwrap();
    a.advance_to(1.0).unwrap();
    let saved = a.save_state();
    let mut bytes = Vec::new();
    a.serialize_state(&mut bytes);
    let f0 = a.lander().frames().switches;
    let mut max_cabin_fn = 0.0f64;
    let ref_out: Vec<String> = times
        .iter()
        .map(|&t| {
            a.advance_to(t).unwrap();
            max_cabin_fn = max_cabin_fn.max(a.outputs().body_contact_fn);
            format!("{:?}", a.outputs())
        })
        .collect();
    let f1 = a.lander().frames().switches;
    assert!(f1 >= f0 + 13, "every body re-based between the save and the end ({f0} -> {f1})");
    assert!(max_cabin_fn > 1e4, "the cabin hits the deck after the save");
    // In memory, after running on.
    let mut b = Simulation::new(&s).unwrap();
    b.advance_to(3.0).unwrap();
    b.restore_state(&saved).unwrap();
    // Through bytes, into a fresh simulation.
    let mut c = Simulation::new(&s).unwrap();
    c.deserialize_state(&bytes).unwrap();
    for (sim, what) in [(&mut b, "save/restore"), (&mut c, "serialize/deserialize")] {
        for (&t, r) in times.iter().zip(&ref_out) {
            sim.advance_to(t).unwrap();
            assert_eq!(&format!("{:?}", sim.outputs()), r, "{what}: outputs differ at {t} s");
        }
        assert_eq!(sim.lander().frames(), a.lander().frames(), "{what}: frames");
    }
    println!(
        "state saved at 1.0 s (before the tip-over), {} samples to 4.5 s bit-identical after restore and deserialize; {} re-basings after the save",
        times.len(),
        f1 - f0
    );
    // An image whose cabin reference orientation is scaled (not a rotation) is rejected and
    // leaves the simulation as it was.
    let mut image = Vec::new();
    a.serialize_state(&mut image);
    let x = a.lander().frames().base[0][(0, 0)];
    assert!(x.abs() > 1e-3 && x.abs() < 0.999, "a generic entry to find: {x}");
    let at = image.windows(8).position(|w| w == x.to_le_bytes()).expect("the entry is in the image");
    image[at..at + 8].copy_from_slice(&(2.0 * x).to_le_bytes());
    let before = format!("{:?}", c.outputs());
    let err = c.deserialize_state(&image).expect_err("not a rotation");
    println!("corrupt reference orientation: {err}");
    assert!(err.to_string().contains("not a rotation"), "{err}");
    assert_eq!(format!("{:?}", c.outputs()), before);
}
