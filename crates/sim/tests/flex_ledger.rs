//! Flexible lander evidence: the redundancy left by flexible auxiliary struts, the energy ledger
//! (now with modal strain energy and modal damping) in cases 2-6 with their default modes, and
//! the peak-deflection output.
use touchdown_core::linalg::independent_rows;
use touchdown_model::lander::{Lander, Topology, LEGS};
use touchdown_model::vehicle::Vehicle;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, SimOptions, Simulation};

/// Dependent rows per leg for N = 1, 3, 5, and the rank decision's robustness: the same count at
/// relative pivot tolerances 1e-6 .. 1e-12 (a clear gap in the pivots). With the Craig-Bampton
/// basis none is left: the auxiliary frame's constraint modes move and turn A+ and A-
/// independently (the lowest-modes basis leaves 6, 2, 0 per leg).
#[test]
fn flexible_aux_struts_remove_most_of_the_redundancy() {
    let veh = Vehicle::reference();
    for n in [1usize, 3, 5] {
        let (mut l, q_ref) = Lander::with_modes(&veh, Topology::Redundant, n).expect("build");
        l.set_state(&q_ref, &vec![0.0; q_ref.len()]);
        let per_leg: Vec<usize> = l.legs().iter().map(|g| g.n_dependent).collect();
        println!("N = {n}: dependent rows per leg {per_leg:?}, total {} (rigid: 7 per leg, 28)", l.dependent_rows());
        for k in 0..LEGS {
            let leg = l.legs()[k].clone();
            let nr = leg.row_range.len();
            let w = leg.ncols;
            let mut j = vec![0.0; nr * w];
            for (li, fr) in l.full_rows()[leg.row_range.clone()].iter().enumerate() {
                let e = l.row_eval(fr, false);
                let col = |b: usize| if b == 0 { 0 } else { leg.cols[1 + leg.bodies.iter().position(|&x| x == b).unwrap()] };
                let (ci, cj) = (col(fr.bi), col(fr.bj));
                for c in 0..6 {
                    j[li * w + ci + c] += e.ev.ji[c];
                    j[li * w + cj + c] += e.ev.jj[c];
                }
                // modal columns: each body's own count (Craig-Bampton: 6 + N, 6 + N, 12 + N)
                let nmodes = |b: usize| l.coords(b).len() - 6;
                for c in 0..nmodes(fr.bi) {
                    j[li * w + ci + 6 + c] += e.mi[c];
                }
                for c in 0..nmodes(fr.bj) {
                    j[li * w + cj + 6 + c] += e.mj[c];
                }
            }
            let counts: Vec<usize> = [1e-6, 1e-9, 1e-12].iter().map(|&tol| independent_rows(&j, nr, w, tol).1.len()).collect();
            assert!(
                counts.iter().all(|&c| c == per_leg[k]),
                "N = {n} leg {}: dependent rows {counts:?} at tolerances 1e-6/1e-9/1e-12 vs {}",
                k + 1,
                per_leg[k]
            );
            assert_eq!(per_leg[k], 0, "the constraint modes remove the A+/A- redundancy");
        }
    }
    // With the lowest modes (`flex.basis = "lowest"`) 6, 2 and 0 rows per leg stay dependent
    // for N = 1, 3, 5 (the rigid leg's 7 less those the modes free). ARCHITECTURE.md said
    // 6/2/1 until this test measured N = 5 (issue 13).
    let mut low = Vehicle::reference();
    low.flex.basis = touchdown_model::vehicle::FlexBasis::Lowest;
    for (n, want) in [(1usize, 6usize), (3, 2), (5, 0)] {
        let (l, _) = Lander::with_modes(&low, Topology::Redundant, n).expect("build");
        let per_leg: Vec<usize> = l.legs().iter().map(|g| g.n_dependent).collect();
        println!("lowest modes, N = {n}: dependent rows per leg {per_leg:?} (ARCHITECTURE.md: {want})");
        assert_eq!(per_leg, vec![want; LEGS], "lowest modes, N = {n}");
    }
}

fn ledger(case: i32) {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    let s = c.resolve().unwrap();
    let modes = s.run.modes;
    let mut sim = Simulation::build(&s, Inputs::default(), &SimOptions::default()).expect("build");
    let ke0 = sim.outputs().energy.kinetic;
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    let mut prev = [0.0f64; LEGS];
    for i in 1..=100 {
        sim.advance_to(i as f64 * 0.1).expect("advance");
        let o = sim.outputs();
        worst = worst.max(o.energy.residual.abs());
        for (k, l) in o.legs.iter().enumerate() {
            // `peakDeflection` is a running maximum: it never falls
            assert!(l.peak_deflection >= prev[k] && l.peak_deflection.is_finite(), "leg {}: peak deflection {} after {}", k + 1, l.peak_deflection, prev[k]);
            prev[k] = l.peak_deflection;
            peak = peak.max(l.peak_deflection);
            assert!(l.main_joint_force.is_finite() && l.aux_joint_force.is_finite() && l.foot_joint_force.is_finite());
        }
    }
    let o = sim.outputs();
    println!(
        "case {case} (N = {modes}): worst |ledger residual| {worst:.3e} J = {:.2e} of KE0 {ke0:.1} J; strain {:.3e} J, dissipated {:.1} J; peak deflection {:.3} mm; steps {}",
        worst / ke0,
        o.energy.strain,
        o.energy.dissipated,
        peak * 1e3,
        o.solver_steps
    );
    assert!(modes > 0);
    assert!(worst < 1e-3 * ke0, "case {case}: ledger residual {worst} J vs KE0 {ke0} J");
    // Measured 3.1-4.2 mm in cases 2-6 (no closed-form oracle: a regression bound of 0.5x..2x
    // the figures; the struts' static stiffness itself is checked against the unreduced FE
    // model in flex_convergence.rs). The old band 1e-5..0.05 m spanned 3.7 decades.
    assert!(peak > 1.5e-3 && peak < 8e-3, "case {case}: peak deflection {peak} m");
}

#[test]
fn ledger_closes_case_2() {
    ledger(2);
}
#[test]
fn ledger_closes_case_3() {
    ledger(3);
}
#[test]
fn ledger_closes_case_4() {
    ledger(4);
}
#[test]
fn ledger_closes_case_5() {
    ledger(5);
}
#[test]
fn ledger_closes_case_6() {
    ledger(6);
}

/// The spring's stroke gradient (rigid and modal parts) and the footpad centre's modal Jacobian
/// against finite differences at a deformed, rotated state.
#[test]
fn spring_and_contact_gradients_match_finite_differences() {
    let veh = Vehicle::reference();
    let n = 3;
    let (mut l, q_ref) = Lander::with_modes(&veh, Topology::Redundant, n).expect("build");
    let mut q = q_ref.clone();
    for (i, x) in q.iter_mut().enumerate() {
        *x += 1e-2 * (((i as f64) * 0.618).fract() - 0.5);
    }
    let v = vec![0.0; q.len()];
    let k = 1;
    let [im, ir, ia] = l.legs()[k].bodies;
    l.set_state(&q, &v);
    let sp = l.spring_eval(k);
    let ce = l.contact_eval(k, 0.0);
    let h = 1e-7;
    let s_at = |l: &mut Lander, q: &[f64]| {
        l.set_state(q, &v);
        (l.spring_eval(k).s, l.contact_eval(k, 0.0).centre)
    };
    // d s / d q = -grad (g = (Q - P).u, s = g_ref - g).
    let cols: Vec<(usize, f64)> = (0..6)
        .map(|c| (l.coords(im).start + c, sp.grad[c]))
        .chain((0..6).map(|c| (l.coords(ir).start + c, sp.grad[6 + c])))
        .chain((0..l.coords(im).len() - 6).map(|j| (l.coords(im).start + 6 + j, sp.gm[j])))
        .chain((0..l.coords(ir).len() - 6).map(|j| (l.coords(ir).start + 6 + j, sp.gr[j])))
        .collect();
    for (i, an) in cols {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += h;
        qm[i] -= h;
        let d = (s_at(&mut l, &qp).0 - s_at(&mut l, &qm).0) / (2.0 * h);
        assert!((d + an).abs() < 1e-6, "spring gradient at q[{i}]: {} vs {}", -an, d);
    }
    for j in 0..l.coords(ia).len() - 6 {
        let i = l.coords(ia).start + 6 + j;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += h;
        qm[i] -= h;
        let d = (s_at(&mut l, &qp).1 - s_at(&mut l, &qm).1) / (2.0 * h);
        assert!((d - ce.jm[j]).norm() < 1e-6, "contact modal column {j}: {} vs {d}", ce.jm[j]);
    }
}

/// A serialized flexible state restored into a fresh simulation continues bit-identically.
#[test]
fn flexible_state_round_trip_is_bit_identical() {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(4)).unwrap();
    let s = c.resolve().unwrap();
    let mut a = Simulation::build(&s, Inputs::default(), &SimOptions::default()).expect("build");
    a.advance_to(0.3).unwrap();
    let mut bytes = Vec::new();
    a.serialize_state(&mut bytes);
    a.advance_to(0.35).unwrap();
    let mut b = Simulation::build(&s, Inputs::default(), &SimOptions::default()).expect("build");
    b.deserialize_state(&bytes).expect("restore");
    b.advance_to(0.35).unwrap();
    let (oa, ob) = (a.outputs(), b.outputs());
    assert_eq!(oa.body_acc, ob.body_acc);
    assert_eq!(oa.body_pos, ob.body_pos);
    for k in 0..LEGS {
        assert_eq!(oa.legs[k].peak_deflection, ob.legs[k].peak_deflection);
        assert_eq!(oa.legs[k].main_joint_force, ob.legs[k].main_joint_force);
    }
    assert!(oa.legs.iter().any(|l| l.peak_deflection > 1e-4), "struts deflect during the impact");
}

/// The minimum-norm reactions of the full (redundant) row set carry the same force on the
/// auxiliary-strut body as the integrator's independent rows, during the impact (N = 3).
#[test]
fn min_norm_reactions_reproduce_the_active_constraint_forces() {
    use touchdown_core::integrator::{GaSettings, GenAlpha};
    use touchdown_core::math::{M3, V3};
    let veh = Vehicle::reference();
    let (mut l, q_ref) = Lander::with_modes(&veh, Topology::Redundant, 3).expect("build");
    let (q0, v0) = l.initial_state(&q_ref, &M3::identity(), 0.0, V3::new(0.0, 0.0, -1.8), V3::zeros(), 0.0).unwrap();
    let mut ga = GenAlpha::new(&mut l, GaSettings::default(), 0.0, &q0, &v0).unwrap();
    ga.advance_to(&mut l, 0.05).unwrap();
    let (q, v, lam) = (ga.st.cur.q.clone(), ga.st.cur.v.clone(), ga.st.cur.lam.clone());
    l.set_state(&q, &v);
    for k in 0..LEGS {
        let ia = l.legs()[k].bodies[2];
        // Translational force on the aux body from the independent rows: -sum J_t^T lambda.
        let mut f_act = V3::zeros();
        for (j, &r) in l.active().iter().enumerate() {
            let fr = l.full_rows()[r];
            if fr.leg != k || (fr.bi != ia && fr.bj != ia) {
                continue;
            }
            let e = l.row_eval(&fr, false).ev;
            let jt = if fr.bj == ia { e.jj } else { e.ji };
            f_act -= V3::new(jt[0], jt[1], jt[2]) * lam[j];
        }
        let (_, fa, fc) = l.joint_forces(k, &lam);
        let f_full = fa + fc;
        assert!(f_act.norm() > 1e3, "leg {}: the legs carry load at 0.05 s", k + 1);
        assert!((f_full - f_act).norm() < 1e-6 * f_act.norm(), "leg {}: {f_full} vs {f_act}", k + 1);
    }
}
