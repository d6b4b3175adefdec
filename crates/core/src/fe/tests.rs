//! Tests of the FE / modal code against analytic results.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]
use std::f64::consts::PI;

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::assembly::Fixity;
use super::body::invariants;
use super::file::{from_toml_str, to_toml_string};
use super::modal::{constrained_modes, reduce};
use super::*;

fn steel_tube(od: f64, wall: f64) -> (Section, Material) {
    let mat = Material::steel();
    (tube_section(od, wall, mat.poisson()).unwrap(), mat)
}

/// Planar x-y bending only: fix u, w, rx, ry everywhere (beam along x).
fn planar(n_nodes: usize) -> Fixity {
    Fixity { fixed: (0..n_nodes).map(|i| (i, [true, false, true, true, true, false])).collect() }
}

fn hz(w2: f64) -> f64 {
    w2.max(0.0).sqrt() / (2.0 * PI)
}

fn eb_freq(bl: f64, l: f64, s: &Section, m: &Material) -> f64 {
    bl * bl / (2.0 * PI * l * l) * (m.youngs * s.iz / (m.density * s.area)).sqrt()
}

#[test]
fn euler_bernoulli_matches_analytic_bending_frequencies() {
    let (s, mat) = steel_tube(0.12, 0.008);
    let l = 2.0;
    let ne = 40;
    let model = FeModel::line(Vector3::zeros(), Vector3::new(l, 0.0, 0.0), ne, s, mat, BeamTheory::EulerBernoulli).unwrap();
    let cases: [(&str, Vec<(usize, [bool; 6])>, usize, [f64; 3]); 3] = [
        ("free-free", vec![], 2, [4.7300, 7.8532, 10.9956]),
        ("pinned-pinned", vec![(0, [false, true, false, false, false, false]), (ne, [false, true, false, false, false, false])], 0, [PI, 2.0 * PI, 3.0 * PI]),
        ("cantilever", vec![(0, [false, true, false, false, false, true])], 0, [1.8751, 4.6941, 7.8548]),
    ];
    for (name, extra, n_rigid, bl) in cases {
        let mut fx = planar(ne + 1);
        fx.fixed.extend(extra);
        let (w2, _) = constrained_modes(&model, &fx).unwrap();
        for r in 0..n_rigid {
            assert!(hz(w2[r]) < 0.1, "{name}: rigid mode {r} at {} Hz", hz(w2[r]));
        }
        for (i, b) in bl.iter().enumerate() {
            let f = hz(w2[n_rigid + i]);
            let fa = eb_freq(*b, l, &s, &mat);
            let rel = (f - fa).abs() / fa;
            println!("EB {name} mode {}: FE {f:.3} Hz, analytic {fa:.3} Hz, rel {rel:.2e}", i + 1);
            assert!(rel < 0.005, "{name} mode {}: FE {f} Hz vs analytic {fa} Hz ({rel:e})", i + 1);
        }
    }
}

/// Exact Timoshenko simply-supported frequency (rad/s) of mode n: smaller root of
/// `(kGA k^2 - rho A w^2)(EI k^2 + kGA - rho I w^2) = (kGA k)^2`, `k = n pi / L`.
fn timoshenko_ss(n: usize, l: f64, s: &Section, m: &Material) -> f64 {
    let k = n as f64 * PI / l;
    let kga = s.kappa_y * m.shear * s.area;
    let ei = m.youngs * s.iz;
    let ra = m.density * s.area;
    let ri = m.density * s.iz;
    let a = ra * ri;
    let b = -(ra * (ei * k * k + kga) + ri * kga * k * k);
    let c = kga * ei * k.powi(4);
    ((-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)).sqrt()
}

#[test]
fn timoshenko_lowers_pinned_pinned_frequencies_as_exact_theory() {
    let (s, mat) = steel_tube(0.12, 0.008);
    let l = 0.5; // stubby: r_g / L = 0.08
    let ne = 40;
    let pin = [false, true, false, false, false, false];
    let run = |th| {
        let model = FeModel::line(Vector3::zeros(), Vector3::new(l, 0.0, 0.0), ne, s, mat, th).unwrap();
        let mut fx = planar(ne + 1);
        fx.fixed.push((0, pin));
        fx.fixed.push((ne, pin));
        constrained_modes(&model, &fx).unwrap().0
    };
    let wt = run(BeamTheory::Timoshenko);
    let we = run(BeamTheory::EulerBernoulli);
    for n in 1..=3 {
        let exact = timoshenko_ss(n, l, &s, &mat) / (2.0 * PI);
        let f = hz(wt[n - 1]);
        let feb = hz(we[n - 1]);
        let rel = (f - exact).abs() / exact;
        println!("Timoshenko pinned-pinned L=0.5 mode {n}: FE {f:.2} Hz, exact {exact:.2} Hz (rel {rel:.2e}), FE EB {feb:.2} Hz");
        assert!(rel < 0.01, "mode {n}: FE Timoshenko {f} vs exact {exact} ({rel:e})");
        // the effect is visible: more than 5 % below Euler-Bernoulli from mode 1 on
        assert!(f < 0.95 * feb, "mode {n}: Timoshenko {f} vs EB {feb}");
        // and the FE drop matches the exact drop within 1 % of the EB value
        let eb_exact = eb_freq(n as f64 * PI, l, &s, &mat);
        assert!(((feb - f) - (eb_exact - exact)).abs() < 0.01 * eb_exact);
    }
}

#[test]
fn craig_bampton_matches_full_free_free_model() {
    let (s, mat) = steel_tube(0.12, 0.008);
    let model = FeModel::line(Vector3::zeros(), Vector3::new(0.3, -0.4, 1.9), 30, s, mat, BeamTheory::Timoshenko).unwrap();
    let (k, m) = model.assemble().unwrap();
    let n = 10;
    let full = reduce(&model, &k, &m, &[], Reduction::FreeFree, n).unwrap();
    let cb = reduce(&model, &k, &m, &[0, 30], Reduction::CraigBampton { fixed_interface_modes: 40 }, n).unwrap();
    let (ff, fc) = (full.freqs_hz(), cb.freqs_hz());
    println!("CB {fc:?}\nFF {ff:?}");
    for i in 0..n {
        let rel = (fc[i] - ff[i]) / ff[i];
        assert!((0.0..0.005).contains(&(rel + 1e-12)), "mode {i}: CB {} vs full {} ({rel:e})", fc[i], ff[i]);
    }
    // the first free-free bending pair agrees with Euler-Bernoulli-ish analytic value within 3 %
    let fa = eb_freq(4.7300, (0.3f64.powi(2) + 0.16 + 1.9f64.powi(2)).sqrt(), &s, &mat);
    assert!(ff[0] < fa && ff[0] > 0.95 * fa, "first free-free {} vs EB {fa}", ff[0]);
    assert!((ff[1] - ff[0]).abs() / ff[0] < 1e-6, "bending pair {} {}", ff[0], ff[1]);
    // too many modes: an error, not a panic
    assert!(reduce(&model, &k, &m, &[0, 30], Reduction::CraigBampton { fixed_interface_modes: 2 }, 20).is_err());
    // a constrained model has no 6 rigid modes: error
    let mut mc = model.clone();
    mc.masses.clear();
    assert!(reduce(&model, &(k.clone() + DMatrix::identity(k.nrows(), k.nrows()) * 1e3), &m, &[], Reduction::FreeFree, 3).is_err());
}

fn part_axes(z_dir: Vector3<f64>, y_dir: Vector3<f64>) -> Matrix3<f64> {
    let z = z_dir.normalize();
    let y = (y_dir - z * z.dot(&y_dir)).normalize();
    let x = y.cross(&z);
    Matrix3::from_columns(&[x, y, z])
}

/// Leg-plane coordinates (rho, t, z) of vehicle.md section 3.
fn pt(rho: f64, t: f64, z: f64) -> Vector3<f64> {
    Vector3::new(rho, t, z)
}

struct Strut {
    name: &'static str,
    model: FeModel,
    target: MassTarget,
    interface: Vec<usize>,
    /// nodes for the tuning point masses (empty: nearest)
    attach: Vec<usize>,
}

/// FE test data: three parts shaped like the reference vehicle's (a 2.0 m main strut, a 1.6 m
/// spring rod, a two-tube auxiliary frame with a large off-axis mass), with literal numbers. The
/// numerical core cannot see the vehicle (layering): these tests need realistic struts, not the
/// vehicle's own. The vehicle's legs are built from `touchdown_model::leg::LegLayout` alone.
fn sample_struts(theory: BeamTheory) -> Vec<Strut> {
    let b = pt(1.5, 0.0, 1.8);
    let c = pt(3.4, 0.0, -1.0);
    let a = pt(1.5, 0.0, 0.3);
    let ap = pt(1.5, 0.4, 0.3);
    let am = pt(1.5, -0.4, 0.3);
    let t = Vector3::y();
    let u = (c - b).normalize();
    let target = |mass: f64, com: Vector3<f64>, axes: Matrix3<f64>, ixx: f64, iyy: f64, izz: f64| MassTarget {
        mass,
        com,
        inertia: axes * Matrix3::from_diagonal(&Vector3::new(ixx, iyy, izz)) * axes.transpose(),
    };
    let tube = |od, wall| parts::Tube { outer_diameter: od, wall, material: Material::steel() };
    let (main, _) = tube_strut(b, b + u * 2.0, 20, &tube(0.120, 0.008), theory).unwrap();
    let (rod, _) = tube_strut(c, c - u * 1.6, 16, &tube(0.090, 0.008), theory).unwrap();
    let (mut aux, an) = aux_frame(ap, am, c, 20, &tube(0.110, 0.010), theory).unwrap();
    // the footpad: a lumped mass with rotary inertia at C (a 0.5 m disc, axis along z)
    aux.masses.push(PointMass { node: an.c, offset: [0.0; 3], mass: 20.0, inertia: [[0.31, 0.0, 0.0], [0.0, 0.31, 0.0], [0.0, 0.0, 0.63]] });
    let uac = (c - a).normalize();
    let pair = an.mirror_pair_nearest(&aux, &(a + uac * 1.45)).unwrap();
    vec![
        Strut {
            name: "main strut",
            model: main,
            target: target(43.64, b + u * 1.0, part_axes(u, t), 7.47, 7.46, 0.16),
            interface: vec![0, 20],
            attach: vec![],
        },
        Strut {
            name: "spring rod",
            model: rod,
            target: target(28.38, c - u * 0.8, part_axes(-u, t), 2.55, 2.54, 0.075),
            interface: vec![0, 16],
            attach: vec![],
        },
        Strut {
            name: "aux struts + footpad",
            model: aux,
            target: target(191.70, a + uac * 1.45, part_axes(uac, t), 65.8, 55.3, 10.5),
            interface: vec![an.a_plus, an.a_minus, an.c],
            attach: pair.to_vec(),
        },
    ]
}

impl Strut {
    fn clone_for_report(&self) -> Strut {
        Strut { name: self.name, model: self.model.clone(), target: self.target, interface: self.interface.clone(), attach: self.attach.clone() }
    }
}

fn rel_err_mat(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

#[test]
fn mass_tuning_reproduces_targets_exactly() {
    for st in sample_struts(BeamTheory::Timoshenko) {
        for scale in [DensityScale::default(), DensityScale::FractionOfMax(0.05), DensityScale::FractionOfMax(0.95)] {
            let (tuned, rep) = tune_mass(&st.model, &st.target, scale, &st.attach).unwrap();
            assert!(rep.alpha >= 0.0 && rep.alpha <= rep.alpha_max && rep.alpha_max > 0.0, "{}", st.name);
            let (m, c, j) = tuned.mass_properties().unwrap();
            assert!((m - st.target.mass).abs() < 1e-9 * st.target.mass, "{}: mass {m}", st.name);
            assert!((c - st.target.com).norm() < 1e-9 * st.target.com.norm(), "{}: com {c}", st.name);
            assert!(rel_err_mat(&j, &st.target.inertia) < 1e-9, "{}: inertia {j}", st.name);
            let jl = assembly::mat3(&rep.point_masses[0].inertia);
            assert!(jl.symmetric_eigenvalues().min() >= -1e-9 * jl.trace());
            assert_eq!(is_physical_inertia(&jl, 1e-9), rep.point_mass_realisability >= -1e-9 * jl.trace(), "{}", st.name);
            if st.name != "aux struts + footpad" {
                assert!(rep.point_mass_realisability > 0.0, "{}: point mass not realisable", st.name);
            }
        }
        // just past alpha_max the point mass would be unphysical
        let (_, rep) = tune_mass(&st.model, &st.target, DensityScale::default(), &st.attach).unwrap();
        let err = tune_mass(&st.model, &st.target, DensityScale::Fixed(rep.alpha_max * 1.01), &st.attach).unwrap_err();
        assert!(matches!(err, FeError::Tuning(_)), "{}", st.name);
    }
    // main strut: steel tube alone (44.2 kg) is heavier than the 43.64 kg target
    let st = &sample_struts(BeamTheory::Timoshenko)[0];
    match tune_mass(&st.model, &st.target, DensityScale::Fixed(1.0), &st.attach) {
        Err(FeError::Tuning(msg)) => assert!(msg.contains("exceed the target mass"), "{msg}"),
        other => panic!("expected a tuning error, got {other:?}"),
    }
}

#[test]
fn invariants_match_rigid_properties_and_orthogonality() {
    let st = sample_struts(BeamTheory::Timoshenko).remove(2);
    let (tuned, _) = tune_mass(&st.model, &st.target, DensityScale::default(), &st.attach).unwrap();
    // a rotated, offset body frame
    let axes = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.7).into_inner();
    let frame = BodyFrame { origin: Vector3::new(1.4, 0.1, 0.2), axes };
    for red in [Reduction::FreeFree, Reduction::default()] {
        let body = build_modal_body(&tuned, &frame, &st.interface, red, 5, ModalDamping::Constant(0.02)).unwrap();
        let inv = &body.inv;
        let com_b = axes.transpose() * (st.target.com - frame.origin);
        let j_b = axes.transpose() * st.target.inertia * axes;
        assert!((inv.i1 - st.target.mass).abs() < 1e-9 * st.target.mass);
        assert!((body.mass - st.target.mass).abs() < 1e-9 * st.target.mass);
        assert!((inv.i2 - com_b * st.target.mass).norm() < 1e-9 * st.target.mass * com_b.norm());
        assert!((body.com - com_b).norm() < 1e-9 * com_b.norm());
        let sc = skew(&com_b);
        let i7 = j_b + sc.transpose() * sc * st.target.mass;
        assert!(rel_err_mat(&inv.i7, &i7) < 1e-9, "{red:?}");
        assert!(rel_err_mat(&body.inertia, &j_b) < 1e-9);
        assert!((&inv.i6 - DMatrix::identity(5, 5)).amax() < 1e-9, "{red:?}: I6 {}", inv.i6);
        // orthogonality to rigid-body modes: I3 = 0 and I4 = 0 (then about any frame)
        let scale = st.target.mass.sqrt();
        assert!(inv.i3.amax() < 1e-8 * scale, "{red:?}: I3 {}", inv.i3);
        assert!(inv.i4.amax() < 1e-8 * scale * 3.0, "{red:?}: I4 {}", inv.i4);
        // modal data
        for j in 0..5 {
            let w = (2.0 * PI * body.freqs_hz[j]).powi(2);
            assert!((body.k_modal[j] - w).abs() < 1e-9 * w);
            assert!((body.c_modal[j] - 2.0 * 0.02 * w.sqrt()).abs() < 1e-9 * w.sqrt());
            assert!((body.m_modal[j] - 1.0).abs() < 1e-9);
        }
        // interface slices are the shapes at the nodes, in body axes
        assert_eq!(body.interface.len(), 3);
        let c = &body.interface[2];
        assert!((c.pos - axes.transpose() * (tuned.node(c.node).unwrap() - frame.origin)).norm() < 1e-12);
    }
    // N = 0: the rigid body exactly
    let rigid = build_modal_body(&tuned, &frame, &st.interface, Reduction::default(), 0, ModalDamping::Constant(0.02)).unwrap();
    assert_eq!(rigid.n_modes(), 0);
    assert!((rigid.mass - st.target.mass).abs() < 1e-9 * st.target.mass);
}

#[test]
fn invariant_formulas_equal_lumped_sums_for_a_lumped_mass_matrix() {
    // deterministic pseudo-random data
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let np = 4;
    let n = 3;
    let pos: Vec<Vector3<f64>> = (0..np).map(|_| Vector3::new(rnd(), rnd(), rnd())).collect();
    let masses: Vec<f64> = (0..np).map(|_| 1.0 + rnd()).collect();
    let inert: Vec<Matrix3<f64>> = (0..np)
        .map(|_| {
            let a = Matrix3::from_fn(|_, _| rnd());
            a * a.transpose() + Matrix3::identity() * 0.1
        })
        .collect();
    let mut m = DMatrix::zeros(6 * np, 6 * np);
    for p in 0..np {
        for a in 0..3 {
            m[(6 * p + a, 6 * p + a)] = masses[p];
            for b in 0..3 {
                m[(6 * p + 3 + a, 6 * p + 3 + b)] = inert[p][(a, b)];
            }
        }
    }
    let phi = DMatrix::from_fn(6 * np, n, |_, _| rnd());
    let inv = invariants(&m, &pos, &phi);
    let sl = |p: usize, off: usize| phi.rows(6 * p + off, 3).into_owned();
    let col = |p: usize, j: usize| Vector3::new(phi[(6 * p, j)], phi[(6 * p + 1, j)], phi[(6 * p + 2, j)]);
    let mut i1 = 0.0;
    let mut i2 = Vector3::zeros();
    let mut i3 = DMatrix::zeros(3, n);
    let mut i4 = DMatrix::zeros(3, n);
    let mut i6 = DMatrix::zeros(n, n);
    let mut i7 = Matrix3::zeros();
    for p in 0..np {
        let (mp, s, ip) = (masses[p], pos[p], inert[p]);
        let (ph, ps) = (sl(p, 0), sl(p, 3));
        i1 += mp;
        i2 += s * mp;
        i3 += &ph * mp;
        i4 += skew(&s) * &ph * mp + ip * &ps;
        i6 += ph.transpose() * &ph * mp + ps.transpose() * ip * &ps;
        i7 += skew(&s).transpose() * skew(&s) * mp + ip;
    }
    assert!((inv.i1 - i1).abs() < 1e-12);
    assert!((inv.i2 - i2).norm() < 1e-12);
    assert!((&inv.i3 - i3).amax() < 1e-12);
    assert!((&inv.i4 - i4).amax() < 1e-12);
    assert!((&inv.i6 - i6).amax() < 1e-12);
    assert!((inv.i7 - i7).amax() < 1e-12);
    for j in 0..n {
        let mut i5 = DMatrix::zeros(3, n);
        let mut i8 = Matrix3::zeros();
        for p in 0..np {
            i5 += skew(&col(p, j)) * sl(p, 0) * masses[p];
            i8 += skew(&pos[p]) * skew(&col(p, j)) * masses[p];
        }
        assert!((&inv.i5[j] - i5).amax() < 1e-12, "I5[{j}]");
        assert!((inv.i8[j] - i8).amax() < 1e-12, "I8[{j}]");
        for k in 0..n {
            let mut i9 = Matrix3::zeros();
            for p in 0..np {
                i9 += skew(&col(p, j)) * skew(&col(p, k)) * masses[p];
            }
            assert!((inv.i9[j][k] - i9).amax() < 1e-12, "I9[{j}][{k}]");
        }
    }
}

#[test]
fn modal_file_round_trip_and_errors() {
    let st = sample_struts(BeamTheory::Timoshenko).remove(0);
    let (tuned, _) = tune_mass(&st.model, &st.target, DensityScale::default(), &st.attach).unwrap();
    let frame = BodyFrame { origin: st.target.com, axes: Matrix3::identity() };
    let body = build_modal_body(&tuned, &frame, &st.interface, Reduction::default(), 3, ModalDamping::Constant(0.02)).unwrap();
    let text = to_toml_string(&body).unwrap();
    let back = from_toml_str(&text).unwrap();
    assert_eq!(back, body);
    assert!(matches!(from_toml_str(&text.replace("touchdown-modal", "other")), Err(FeError::File(_))));
    assert!(matches!(from_toml_str(&text.replace("version = 2", "version = 7")), Err(FeError::File(_))));
    assert!(matches!(from_toml_str("mass = 1.0"), Err(FeError::File(_))));
    // drop one modal stiffness: inconsistent N
    let bad = {
        let mut b = body.clone();
        b.k_modal = nalgebra::DVector::from_vec(vec![1.0, 2.0]);
        to_toml_string(&b).unwrap()
    };
    assert!(matches!(from_toml_str(&bad), Err(FeError::File(_))));
    let rigid = build_modal_body(&tuned, &frame, &st.interface, Reduction::default(), 0, ModalDamping::Constant(0.02)).unwrap();
    assert_eq!(from_toml_str(&to_toml_string(&rigid).unwrap()).unwrap(), rigid);
}

#[test]
fn reference_strut_frequencies() {
    // The figures of the report (run with --nocapture to see them).
    for (st, frac) in sample_struts(BeamTheory::Timoshenko).into_iter().flat_map(|s| [(s.clone_for_report(), 0.5), (s, 0.9)]) {
        let (tuned, rep) = tune_mass(&st.model, &st.target, DensityScale::FractionOfMax(frac), &st.attach).unwrap();
        print!("[fraction {frac}] ");
        let frame = BodyFrame { origin: st.target.com, axes: Matrix3::identity() };
        let (cb, tuned2, _) = tuned_modal_body(
            &st.model,
            &st.target,
            DensityScale::FractionOfMax(frac),
            &st.attach,
            &frame,
            &st.interface,
            Reduction::default(),
            5,
            ModalDamping::Constant(0.02),
        )
        .unwrap();
        assert_eq!(tuned2, tuned);
        let ff = build_modal_body(&tuned, &frame, &st.interface, Reduction::FreeFree, 5, ModalDamping::Constant(0.02)).unwrap();
        println!(
            "{}: alpha {:.4} (max {:.4}), beams {:.3} kg, point masses {:.3} kg at nodes {:?} offset {:?} J {:?} realisability {:.4}; CB f = {:?} Hz; free-free f = {:?} Hz",
            st.name, rep.alpha, rep.alpha_max, rep.beam_mass, rep.point_masses.iter().map(|p| p.mass).sum::<f64>(), rep.point_masses.iter().map(|p| p.node).collect::<Vec<_>>(), rep.point_masses[0].offset, rep.point_masses[0].inertia, rep.point_mass_realisability,
            cb.freqs_hz.iter().map(|f| (f * 10.0).round() / 10.0).collect::<Vec<_>>(),
            ff.freqs_hz.iter().map(|f| (f * 10.0).round() / 10.0).collect::<Vec<_>>()
        );
        for i in 0..5 {
            assert!(cb.freqs_hz[i] > 10.0 && cb.freqs_hz[i].is_finite());
            // CB modes converge from above to the free-free modes
            assert!(cb.freqs_hz[i] >= ff.freqs_hz[i] * (1.0 - 1e-9), "{}", st.name);
            assert!(cb.freqs_hz[i] <= ff.freqs_hz[i] * 1.01, "{}", st.name);
        }
    }
}
#[test]
fn oblique_free_beam_rigid_modes_and_degenerate_pairs_are_accurate() {
    // block equilibration of M keeps rigid modes near 0 and bending pairs degenerate in
    // oblique axes (with plain Cholesky of M the rigid modes came out at ~1 Hz)
    let (s, mat) = steel_tube(0.12, 0.008);
    for dir in [Vector3::new(0.0, 0.0, 1.9), Vector3::new(0.3, -0.4, 1.9)] {
        for th in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let model = FeModel::line(Vector3::zeros(), dir, 30, s, mat, th).unwrap();
            let (k, m) = model.assemble().unwrap();
            let e = crate::linalg::eigen::sym_generalized_eigen_blocked(&k, &m, 3).unwrap();
            let f: Vec<f64> = e.values.iter().take(8).map(|x| hz(*x)).collect();
            assert!(f[5] < 0.5, "{dir:?} {th:?}: rigid mode at {} Hz", f[5]);
            assert!((f[7] - f[6]).abs() < 1e-5 * f[6], "{dir:?} {th:?}: pair {} {}", f[6], f[7]);
        }
    }
}

#[test]
fn degenerate_bending_pair_is_resolved_into_definite_planes() {
    // main strut in the leg plane (x-z): of its first bending pair, one mode must move only
    // in-plane (no y translation), the other only out of plane (y), for N = 1 and N = 2 alike
    let st = sample_struts(BeamTheory::Timoshenko).remove(0);
    let (tuned, _) = tune_mass(&st.model, &st.target, DensityScale::default(), &st.attach).unwrap();
    let (k, m) = tuned.assemble().unwrap();
    for red in [Reduction::FreeFree, Reduction::default()] {
        let b2 = reduce(&tuned, &k, &m, &st.interface, red, 2).unwrap();
        let b1 = reduce(&tuned, &k, &m, &st.interface, red, 1).unwrap();
        let diff = (b1.shapes.column(0) - b2.shapes.column(0)).amax() / b2.shapes.amax();
        println!("{red:?} diff {diff:e} w2 {:?} {:?}", b1.omega2, b2.omega2);
        assert!(diff < 1e-9);
        let y_content = |j: usize| -> f64 {
            let c = b2.shapes.column(j);
            let y: f64 = (0..tuned.nodes.len()).map(|p| c[6 * p + 1].powi(2)).sum();
            let all: f64 = (0..tuned.nodes.len()).map(|p| (0..3).map(|d| c[6 * p + d].powi(2)).sum::<f64>()).sum();
            y / all
        };
        let (y0, y1) = (y_content(0), y_content(1));
        assert!(y0 < 1e-9 && (y1 - 1.0).abs() < 1e-9, "{red:?}: y content {y0} {y1}");
        assert!((b2.omega2[0] - b2.omega2[1]).abs() < 1e-6 * b2.omega2[0]);
        // still M-orthonormal
        let i6 = b2.shapes.transpose() * &m * &b2.shapes;
        assert!((i6 - DMatrix::identity(2, 2)).amax() < 1e-9);
    }
}

#[test]
fn tuning_rejects_bad_targets_with_errors() {
    let st = sample_struts(BeamTheory::EulerBernoulli).remove(1);
    let mut bad = st.target;
    bad.inertia[(0, 0)] = f64::NAN;
    assert!(matches!(tune_mass(&st.model, &bad, DensityScale::default(), &[]), Err(FeError::Tuning(_))));
    assert!(!is_physical_inertia(&bad.inertia, 0.0));
    // an unphysical target (triangle inequality violated)
    let mut bad = st.target;
    bad.inertia = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0));
    assert!(matches!(tune_mass(&st.model, &bad, DensityScale::default(), &[]), Err(FeError::Tuning(_))));
    // fixed point masses alone heavier than the target
    let mut heavy = st.model.clone();
    heavy.masses.push(PointMass { node: 3, offset: [0.0; 3], mass: 40.0, inertia: [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]] });
    match tune_mass(&heavy, &st.target, DensityScale::default(), &[]) {
        Err(FeError::Tuning(msg)) => assert!(msg.contains("fixed point masses"), "{msg}"),
        other => panic!("expected an error, got {other:?}"),
    }
    // fraction out of range
    assert!(tune_mass(&st.model, &st.target, DensityScale::FractionOfMax(1.0), &[]).is_err());
    // Euler-Bernoulli models tune exactly as well
    let (tuned, _) = tune_mass(&st.model, &st.target, DensityScale::default(), &[]).unwrap();
    let (m, c, j) = tuned.mass_properties().unwrap();
    assert!((m - st.target.mass).abs() < 1e-9 * m && (c - st.target.com).norm() < 1e-9 && rel_err_mat(&j, &st.target.inertia) < 1e-9);
}

#[test]
fn deformation_invariants_are_the_derivatives_of_the_rigid_ones() {
    // Beams only, M fixed: moving every node by eps * phi_j (translations) changes the rigid
    // invariants exactly as the floating-frame mass matrix expands (field-notes.md):
    // I4 -> I4 + eps I5_j, I7 -> I7 - eps (I8_j + I8_j^T) - eps^2 I9_jj.
    let st = sample_struts(BeamTheory::Timoshenko).remove(2);
    let beams = st.model.clone();
    let (k, m) = beams.assemble().unwrap();
    for red in [Reduction::FreeFree, Reduction::default()] {
        let basis = reduce(&beams, &k, &m, &st.interface, red, 3).unwrap();
        let nodes: Vec<Vector3<f64>> = beams.nodes.iter().map(|p| Vector3::from(*p) - st.target.com).collect();
        let inv = invariants(&m, &nodes, &basis.shapes);
        let eps = 0.05;
        for j in 0..3 {
            let moved: Vec<Vector3<f64>> = nodes
                .iter()
                .enumerate()
                .map(|(p, s)| s + eps * Vector3::new(basis.shapes[(6 * p, j)], basis.shapes[(6 * p + 1, j)], basis.shapes[(6 * p + 2, j)]))
                .collect();
            let iv = invariants(&m, &moved, &basis.shapes);
            assert!((&iv.i4 - (&inv.i4 + &inv.i5[j] * eps)).amax() < 1e-9 * inv.i5[j].amax().max(1.0), "{red:?} I5[{j}]");
            let pred = inv.i7 - (inv.i8[j] + inv.i8[j].transpose()) * eps - inv.i9[j][j] * eps * eps;
            assert!((iv.i7 - pred).amax() < 1e-9 * inv.i7.amax(), "{red:?} I8/I9[{j}]");
            // the first moment should move by eps I3_j (= 0): with the consistent beam mass this
            // holds only approximately (translational mass not isotropic): report its size
            let i3j = Vector3::new(inv.i3[(0, j)], inv.i3[(1, j)], inv.i3[(2, j)]);
            let d2 = (iv.i2 - (inv.i2 + i3j * eps)).norm() / eps;
            println!("{red:?} beams-only mode {j}: |dI2/dq - I3_j| = {d2:.3e} kg m (I1 = {:.1} kg)", inv.i1);
            assert!(d2 < 0.01 * inv.i1.sqrt());
            assert!(inv.i9[j][j].amax() > 1e-3 && inv.i5[j].amax() > 1e-3);
        }
    }
}

#[test]
fn point_mass_deformation_invariants_follow_their_node_rotation() {
    // beams of negligible density (1e-4 of steel, 0.01 kg against 90 kg) carrying offset point
    // masses: I5, I8, I9 must equal (to the beams' share, < 0.5 %) the
    // lumped sums over the point masses at their own centres, moving with u_p + psi_p x d.
    let st = sample_struts(BeamTheory::Timoshenko).remove(2);
    let mut model = st.model.clone();
    for e in &mut model.elements {
        e.material.density *= 1e-4;
    }
    let eye = [[0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.25]];
    model.masses.push(PointMass { node: st.interface[2], offset: [0.1, 0.05, -0.2], mass: 40.0, inertia: eye });
    model.masses.push(PointMass { node: 10, offset: [-0.15, 0.0, 0.1], mass: 25.0, inertia: eye });
    model.masses.push(PointMass { node: 30, offset: [0.0, 0.2, 0.0], mass: 25.0, inertia: eye });
    let axes = nalgebra::Rotation3::from_euler_angles(-0.1, 0.4, 0.2).into_inner();
    let frame = BodyFrame { origin: Vector3::new(2.0, 0.0, -0.3), axes };
    let body = build_modal_body(&model, &frame, &st.interface, Reduction::FreeFree, 3, ModalDamping::Constant(0.02)).unwrap();
    let (k, m) = model.assemble().unwrap();
    let basis = reduce(&model, &k, &m, &st.interface, Reduction::FreeFree, 3).unwrap();
    let n = 3;
    let mut i5 = vec![DMatrix::zeros(3, n); n];
    let mut i8 = vec![Matrix3::zeros(); n];
    let mut i9 = vec![vec![Matrix3::zeros(); n]; n];
    for pm in &model.masses {
        let p = pm.node;
        let d = Vector3::from(pm.offset);
        let s = axes.transpose() * (model.node(p).unwrap() + d - frame.origin);
        let ph = DMatrix::from_fn(3, n, |r, j| {
            let u = Vector3::new(basis.shapes[(6 * p, j)], basis.shapes[(6 * p + 1, j)], basis.shapes[(6 * p + 2, j)]);
            let th = Vector3::new(basis.shapes[(6 * p + 3, j)], basis.shapes[(6 * p + 4, j)], basis.shapes[(6 * p + 5, j)]);
            (axes.transpose() * (u + th.cross(&d)))[r]
        });
        let c = |j: usize| Vector3::new(ph[(0, j)], ph[(1, j)], ph[(2, j)]);
        for j in 0..n {
            i5[j] += skew(&c(j)) * &ph * pm.mass;
            i8[j] += skew(&s) * skew(&c(j)) * pm.mass;
            for kk in 0..n {
                i9[j][kk] += skew(&c(j)) * skew(&c(kk)) * pm.mass;
            }
        }
    }
    for j in 0..n {
        let sc = i5[j].amax().max(1e-3);
        assert!((&body.inv.i5[j] - &i5[j]).amax() < 5e-3 * sc, "I5[{j}] {} vs {}", body.inv.i5[j], i5[j]);
        assert!((body.inv.i8[j] - i8[j]).amax() < 5e-3 * i8[j].amax(), "I8[{j}]");
        for kk in 0..n {
            assert!((body.inv.i9[j][kk] - i9[j][kk]).amax() < 5e-3 * i9[j][j].amax(), "I9[{j}][{kk}] {} vs {}", body.inv.i9[j][kk], i9[j][kk]);
        }
    }
}

/// The full Craig-Bampton data of a tuned sample strut (20 fixed-interface modes, all modes kept)
/// in a frame at its centre of mass.
fn full_cb_body(st: &Strut) -> (ModalBody, FeModel, BodyFrame) {
    let (tuned, _) = tune_mass(&st.model, &st.target, DensityScale::default(), &st.attach).unwrap();
    let frame = BodyFrame { origin: st.target.com, axes: Matrix3::identity() };
    let n_all = 6 * st.interface.len() - 6 + 20;
    let body = build_modal_body(&tuned, &frame, &st.interface, Reduction::default(), n_all, ModalDamping::Adams).unwrap();
    (body, tuned, frame)
}

/// Interface flexibility `B K^-1 B^T` of a body's modes (B: the interface DOF of the modes):
/// independent of the basis chosen within the span (rotations of degenerate pairs, signs).
fn interface_flexibility(b: &ModalBody) -> DMatrix<f64> {
    let bm = basis::interface_matrix(b);
    let kinv = DMatrix::from_diagonal(&b.k_modal.map(|k| 1.0 / k));
    &bm * kinv * bm.transpose()
}

#[test]
fn interface_basis_equals_a_direct_craig_bampton_reduction() {
    // Oracle: the FE model reduced directly by Craig-Bampton with N fixed-interface modes, all
    // modes kept (`reduce`, which works on K and M of the FE model). `interface_basis` works on
    // the 20-fixed-interface-mode data alone (slices, modal stiffness, invariants).
    for st in sample_struts(BeamTheory::Timoshenko) {
        let (full, tuned, frame) = full_cb_body(&st);
        let nb = 6 * st.interface.len();
        for n in [0, 1, 2, 5, 20] {
            let sub = interface_basis(&full, n, ModalDamping::Adams).unwrap();
            let direct =
                build_modal_body(&tuned, &frame, &st.interface, Reduction::CraigBampton { fixed_interface_modes: n }, nb - 6 + n, ModalDamping::Adams).unwrap();
            assert_eq!(sub.n_modes(), nb - 6 + n, "{} N = {n}", st.name);
            let fe = sub.freqs_hz.iter().zip(&direct.freqs_hz).map(|(a, b)| (a - b).abs() / b).fold(0.0, f64::max);
            let (gs, gd) = (interface_flexibility(&sub), interface_flexibility(&direct));
            let ge = (&gs - &gd).amax() / gd.amax();
            // invariants are basis-dependent; their basis-free content: I6 = E, I3 = I4 = 0,
            // and the rigid data unchanged
            let i6e = (&sub.inv.i6 - DMatrix::identity(sub.n_modes(), sub.n_modes())).amax();
            println!(
                "{} N = {n}: {} modes, f = {:.1}..{:.1} Hz; max rel. frequency difference {fe:.2e}, interface flexibility {ge:.2e}, |I6 - E| {i6e:.1e}",
                st.name,
                sub.n_modes(),
                sub.freqs_hz[0],
                sub.freqs_hz[sub.n_modes() - 1]
            );
            // measured: frequencies within 1.2e-11, except a pair at 18 kHz split by 5e-7 in the
            // FE data, whose members the clustering (1e-6) mixes: 2.5e-7; flexibility 4e-12
            assert!(fe < 1e-6, "{} N = {n}: frequencies differ by {fe:e}", st.name);
            assert!(ge < 1e-10, "{} N = {n}: flexibility differs by {ge:e}", st.name);
            assert!(i6e < 1e-9, "{} N = {n}", st.name);
            assert!(sub.inv.i3.amax() < 1e-9 && sub.inv.i4.amax() < 1e-9);
            assert_eq!((sub.inv.i1, sub.inv.i2, sub.inv.i7), (full.inv.i1, full.inv.i2, full.inv.i7));
            // Adams' damping on the new frequencies
            for j in 0..sub.n_modes() {
                let w = 2.0 * PI * sub.freqs_hz[j];
                let z = ModalDamping::Adams.ratio(sub.freqs_hz[j]);
                assert!((sub.c_modal[j] - 2.0 * z * w).abs() <= 1e-9 * 2.0 * z * w);
            }
        }
        // The spans are the same and the transformed deformation invariants are the direct
        // reduction's: with the full mode shapes S of the 20-mode data (the same `reduce` call
        // as `build_modal_body`; frame axes = model axes) the sub-basis is S X, the direct one D,
        // both M-orthonormal, so Q = (S X)^T M D must be orthogonal and D = S X Q.
        let n = 5;
        let (k, m) = tuned.assemble().unwrap();
        let s_full = reduce(&tuned, &k, &m, &st.interface, Reduction::default(), nb - 6 + 20).unwrap().shapes;
        let d = reduce(&tuned, &k, &m, &st.interface, Reduction::CraigBampton { fixed_interface_modes: n }, nb - 6 + n).unwrap().shapes;
        let (x, _) = basis::interface_transform(&full, n).unwrap();
        let q = (&s_full * &x).transpose() * &m * &d;
        let qe = (q.transpose() * &q - DMatrix::identity(q.ncols(), q.ncols())).amax();
        assert!(qe < 1e-8, "{}: the spans differ: |Q^T Q - E| = {qe:e}", st.name);
        let sub = interface_basis(&full, n, ModalDamping::Adams).unwrap();
        let direct =
            build_modal_body(&tuned, &frame, &st.interface, Reduction::CraigBampton { fixed_interface_modes: n }, nb - 6 + n, ModalDamping::Adams).unwrap();
        let moved = basis_change(&sub, &q);
        let (mut d5, mut d8, mut d9) = (0.0f64, 0.0f64, 0.0f64);
        for j in 0..sub.n_modes() {
            d8 = d8.max((moved.inv.i8[j] - direct.inv.i8[j]).amax() / direct.inv.i7.amax().sqrt());
            d5 = d5.max((&moved.inv.i5[j] - &direct.inv.i5[j]).amax());
            for kk in 0..sub.n_modes() {
                d9 = d9.max((moved.inv.i9[j][kk] - direct.inv.i9[j][kk]).amax());
            }
        }
        println!("{}: |Q^T Q - E| = {qe:.1e}; I5, I8, I9 of the sub-basis vs the direct one: {d5:.1e}, {d8:.1e}, {d9:.1e}", st.name);
        assert!(d5 < 1e-6 && d8 < 1e-6 && d9 < 1e-6, "{}", st.name);
    }
}

/// `b`'s deformation invariants in the basis `b.modes * q` (for comparisons only).
fn basis_change(b: &ModalBody, q: &DMatrix<f64>) -> ModalBody {
    let n = q.ncols();
    let inv = &b.inv;
    let i5 = (0..n).map(|j| (0..b.n_modes()).fold(DMatrix::zeros(3, n), |acc, a| acc + &inv.i5[a] * q * q[(a, j)])).collect();
    let i8 = (0..n).map(|j| (0..b.n_modes()).fold(Matrix3::zeros(), |acc, a| acc + inv.i8[a] * q[(a, j)])).collect();
    let i9 = (0..n)
        .map(|j| {
            (0..n)
                .map(|k| {
                    let mut acc = Matrix3::zeros();
                    for a in 0..b.n_modes() {
                        for c in 0..b.n_modes() {
                            acc += inv.i9[a][c] * (q[(a, j)] * q[(c, k)]);
                        }
                    }
                    acc
                })
                .collect()
        })
        .collect();
    ModalBody { inv: Invariants { i5, i8, i9, ..inv.clone() }, ..b.clone() }
}

#[test]
fn interface_basis_errors_name_the_problem() {
    let st = sample_struts(BeamTheory::Timoshenko).remove(0);
    let (full, _, _) = full_cb_body(&st);
    // 26 modes = 6 constraint-mode directions + 20 fixed-interface modes
    let e = interface_basis(&full, 21, ModalDamping::Adams).unwrap_err().to_string();
    assert!(e.contains("21 fixed-interface modes requested") && e.contains("only 20"), "{e}");
    // the 4 lowest modes cannot represent the 12 interface DOF
    let e = interface_basis(&full.truncated(4).unwrap(), 0, ModalDamping::Adams).unwrap_err().to_string();
    assert!(e.contains("represent only 10 of the 12 interface displacements"), "{e}");
    let mut bad = full.clone();
    bad.inv.i3[(0, 0)] = 0.5;
    let e = interface_basis(&bad, 2, ModalDamping::Adams).unwrap_err().to_string();
    assert!(e.contains("not orthogonal to rigid-body motion"), "{e}");
    let mut none = full.clone();
    none.interface.clear();
    assert!(interface_basis(&none, 2, ModalDamping::Adams).is_err());
}

#[test]
fn adams_damping_bands() {
    let d = ModalDamping::Adams;
    assert_eq!([d.ratio(20.0), d.ratio(99.9), d.ratio(100.0), d.ratio(999.0), d.ratio(1000.0), d.ratio(5e3)], [0.01, 0.01, 0.1, 0.1, 1.0, 1.0]);
    assert_eq!(ModalDamping::Constant(0.02).ratio(5e3), 0.02);
    assert!(ModalDamping::Constant(-0.1).validate().is_err());
    assert!(ModalDamping::Constant(f64::NAN).validate().is_err());
}
