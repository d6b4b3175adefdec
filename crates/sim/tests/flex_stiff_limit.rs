//! The flexible model tends to the rigid one as the struts stiffen (issue 13, item 1): the
//! oracle of `modes > 0` is the rigid model (`modes = 0`, a separate code path for every body),
//! not a recorded value. With E and G of all three flexible parts multiplied by f, the struts'
//! deflections under a given load scale as 1/f, so every difference between the flexible and
//! the rigid model must fall as 1/f until it reaches the integration's own noise.
//!
//! Run: `cargo test --release -p touchdown-sim --test flex_stiff_limit -- --nocapture`.
use touchdown_sim::config::{Config, ParamValue, Setup};
use touchdown_sim::{Inputs, SimOptions, Simulation};

fn setup(modes: i32, stiffen: f64, tol: &str) -> Setup {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(1)).unwrap();
    c.set_from_str("init.vz", "0").unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set_from_str("solver.tolerance", tol).unwrap();
    let mut s = c.resolve().unwrap();
    let f = &mut s.vehicle.flex;
    for t in [&mut f.main_strut, &mut f.spring_rod, &mut f.aux_strut] {
        t.youngs_modulus *= stiffen;
        t.shear_modulus *= stiffen;
    }
    s
}

/// Over 0..t1 at 1 ms samples: body z, stroke of leg 1, FnTotalMean. The integrator lands on
/// each sample (`advance_exactly_to`): outputs interpolated within a step (`advance_to`) carry
/// the interpolant's error, which differs between the two models' step sequences (7.7e-8 m at
/// f = 1e6, above the integration's noise this test resolves).
fn history(modes: i32, stiffen: f64, t1: f64) -> Vec<[f64; 3]> {
    let mut sim = Simulation::build(&setup(modes, stiffen, "1e-8"), Inputs::default(), &SimOptions::default()).unwrap();
    let n = (t1 / 1e-3).round() as usize;
    (1..=n)
        .map(|i| {
            sim.advance_exactly_to(i as f64 * 1e-3).unwrap();
            let o = sim.outputs();
            [o.body_pos[2], o.legs[0].stroke, o.fn_total_mean]
        })
        .collect()
}

/// The vehicle is set down at rest (`init.vz = 0`, the footpads touching): the legs take the
/// weight smoothly over ~1 s, so every strut load is of the order of the weight and the struts'
/// deflections scale as 1/f. (A 1.8 m/s touchdown does not show the rate: its contact spike, tens
/// of microseconds, is resolved by different step sequences in the two models, and the
/// differences at f >= 1e4 are those of the step sequences; measured, not asserted.)
#[test]
fn stiffened_struts_converge_to_the_rigid_model_as_one_over_e() {
    let t1 = 1.0;
    let rigid = history(0, 1.0, t1);
    let mut dz = Vec::new();
    let fs = [1.0, 1e1, 1e2, 1e3, 1e6];
    for f in fs {
        let x = history(3, f, t1);
        let mut d = [0.0f64; 3];
        for (a, b) in x.iter().zip(&rigid) {
            for i in 0..3 {
                d[i] = d[i].max((a[i] - b[i]).abs());
            }
        }
        println!(
            "E, G x {f:e}: max over 0-{t1} s of |z_flex - z_rigid| {:.3e} m, |stroke difference| {:.3e} m, |FnTotalMean difference| {:.3e} N",
            d[0], d[1], d[2]
        );
        dz.push(d);
    }
    // 1/f: measured f dz(f) / dz(1) = 1.02, 1.01, 1.02 (f = 10, 100, 1000) for z, 1.12, 1.09, 1.09
    // for the stroke; bound 0.8..1.25 (the deviation from 1/f: the dynamic part of the response,
    // a few %).
    for (k, &f) in fs.iter().enumerate().skip(1).take(3) {
        for (i, name) in [(0, "body z"), (1, "stroke")] {
            let r = f * dz[k][i] / dz[0][i];
            assert!((0.8..1.25).contains(&r), "{name}: f = {f:e}: f d(f) / d(1) = {r} (1/f expected)");
        }
    }
    // f = 1e6: the 1/f prediction (5e-10 m) is below the integration's own noise at tol 1e-8
    // (measured 4.9e-9 m, and 2.1e-8 m at f = 1e5): bound 2e-8 m, 4x the figure.
    assert!(dz[4][0] < 2e-8 && dz[4][1] < 2e-8, "f = 1e6: {:?}", dz[4]);
    // The unstiffened flexible model differs visibly (measured 0.53 mm): the test can fail.
    assert!(dz[0][0] > 1e-4, "f = 1: {:?}", dz[0]);
}
