//! Issue 9 item 3: the results do not depend on the master's communication step more than on the
//! tolerance. Before issue 12 every communication point forced an internal step onto it, and the
//! flexible model's FnTotal at 0.5 s was 119 417 / 115 520 / 113 328 / 113 060 N for h = 0.1 / 1
//! / 10 / 50 ms (3.4 % off the converged value at 1 ms); now the integrator steps at its own pace
//! and the outputs at a communication point come from its step's interpolant.
//!
//! Oracles: (1) driven as a master drives an FMU (`t += h`, h = 0.1, 1, 10, 50 ms, and one call
//! to 10 s), the default vehicle (interface.md's defaults), rigid and with 3 modes, gives FnTotal
//! and the contact impulses (whose 5 ms differences are the leg loads) at the common times every
//! 50 ms and at the end within 5e-11 (FnTotal) and 3e-9 (leg loads) of their peak of each other
//! (the issue asked 0.5 %; measured at rounding level: the internal steps are the same); (2) each converges to the tolerance-1e-10
//! result as the tolerance falls (FnTotal at 0.5 s and the peak 5 ms leg load over 0-0.5 s).
//!
//! Run: `cargo test --release -p touchdown-sim --test grid_independence -- --nocapture`.
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Outputs, Simulation};

fn sim(modes: i32, tol: f64) -> Simulation {
    let mut c = Config::reference();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set("solver.tolerance", ParamValue::Real(tol)).unwrap();
    Simulation::new(&c.resolve().unwrap()).unwrap()
}

/// Drive to `t_end` with communication steps `h` accumulated as a master does (`t += h`, the
/// last step cut to end at `t_end`); the outputs after every step.
fn drive(modes: i32, tol: f64, h: f64, t_end: f64) -> (Vec<Outputs>, u64) {
    let mut s = sim(modes, tol);
    let mut out = vec![*s.outputs()];
    let mut t = 0.0f64;
    while t < t_end - 1e-12 {
        let step = h.min(t_end - t);
        t += step;
        s.advance_to(t).unwrap_or_else(|e| panic!("h {h}: advance_to({t}): {e}"));
        out.push(*s.outputs());
    }
    (out, s.stats().steps)
}

/// The sample nearest to `t`.
fn at(out: &[Outputs], t: f64) -> &Outputs {
    out.iter().min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs())).unwrap()
}

#[test]
fn the_master_step_does_not_change_the_results() {
    for modes in [0, 3] {
        let t_end = 10.0;
        let (fine, steps_fine) = drive(modes, 1e-6, 1e-4, t_end);
        let peak_fn = fine.iter().map(|o| o.fn_total).fold(0.0, f64::max);
        // the peak 5 ms leg load, from the 0.1 ms record
        let peak_load = (0..4).flat_map(|k| fine.windows(51).map(move |w| (w[50].legs[k].impulse - w[0].legs[k].impulse) / 5e-3)).fold(0.0, f64::max);
        let common: Vec<f64> = (1..=200).map(|i| i as f64 * 0.05).collect();
        for h in [1e-3, 1e-2, 5e-2, t_end] {
            let (run, steps) = drive(modes, 1e-6, h, t_end);
            let times: &[f64] = if h == t_end { &common[199..] } else { &common };
            let (mut dfn, mut dimp) = (0.0f64, 0.0f64);
            for &t in times {
                let (a, b) = (at(&fine, t), at(&run, t));
                assert!((a.time - t).abs() < 1e-9 && (b.time - t).abs() < 1e-9, "common time {t}: {} / {}", a.time, b.time);
                dfn = dfn.max((a.fn_total - b.fn_total).abs());
                for k in 0..4 {
                    dimp = dimp.max((a.legs[k].impulse - b.legs[k].impulse).abs());
                }
            }
            // an impulse difference dI changes a 5 ms leg load by at most 2 dI / 5 ms
            let dload = 2.0 * dimp / 5e-3;
            println!(
                "modes {modes}: h {h} s vs 0.1 ms: FnTotal within {:.2e} of its peak ({peak_fn:.0} N), 5 ms leg loads within {:.2e} of theirs ({peak_load:.0} N); internal steps {steps} / {steps_fine}",
                dfn / peak_fn,
                dload / peak_load
            );
            // the bound is 0.5 % of the peaks; measured: FnTotal 3.3e-13 rigid, 1.5e-11
            // with 3 modes, loads 5.5e-10 / 7.7e-10 (the times accumulated as t += h differ in
            // their last bits): bounds about 3-4x the larger
            assert!(dfn <= 5e-11 * peak_fn, "modes {modes}, h {h}: FnTotal differs by {dfn} N at a common time");
            assert!(dload <= 3e-9 * peak_load, "modes {modes}, h {h}: 5 ms leg loads differ by up to {dload} N");
            // the reason: the internal steps are the integrator's own, whatever the master's grid
            assert_eq!(steps, steps_fine, "modes {modes}, h {h}: other internal steps");
        }
    }
}

/// FnTotal at 0.5 s and the peak 5 ms leg load over 0-0.5 s (1 ms communication steps).
fn figures(modes: i32, tol: f64) -> (f64, f64) {
    let (out, _) = drive(modes, tol, 1e-3, 0.5);
    let load = (0..4).flat_map(|k| out.windows(6).map(move |w| (w[5].legs[k].impulse - w[0].legs[k].impulse) / 5e-3)).fold(0.0, f64::max);
    (out.last().unwrap().fn_total, load)
}

#[test]
fn the_results_converge_to_the_tolerance_1e10_result() {
    // measured (FnTotal at 0.5 s, rigid): 92 173.690 (1e-6) / 92 173.696 / 92 173.847 (1e-8) /
    // 92 173.864 N (1e-10);
    // 3 modes: 89 475.1 (1e-6), 89 003.9, 88 842.7, 88 813.3, 88 809.1 N (1e-10): the error falls
    // 3.4x, 5.8x, 8x per decade
    for (modes, tols) in [(0, &[1e-6, 1e-7, 1e-8][..]), (3, &[1e-6, 1e-7, 1e-8, 1e-9][..])] {
        let (f_ref, l_ref) = figures(modes, 1e-10);
        let mut errs = Vec::new();
        for &tol in tols {
            let (f, l) = figures(modes, tol);
            let (ef, el) = ((f / f_ref - 1.0).abs(), (l / l_ref - 1.0).abs());
            println!("modes {modes}, tol {tol:e}: FnTotal(0.5 s) {f:.3} N ({ef:.2e} from tol 1e-10), peak 5 ms leg load {l:.1} N ({el:.2e})");
            errs.push((ef, el));
        }
        // falling with the tolerance: the tightest at least 3x closer than the loosest, unless
        // already within 1e-5 at the loosest (the rigid leg load: 1.9e-6 at 1e-6, then wandering
        // at that level: its 5 ms window starts on the touchdown spike)
        let (first, last) = (errs[0], errs[errs.len() - 1]);
        assert!(last.0 < first.0 / 3.0 || first.0 < 1e-5, "modes {modes}: FnTotal errors {errs:?}");
        assert!(last.1 < first.1 / 3.0 || first.1 < 1e-5, "modes {modes}: leg load errors {errs:?}");
        // at the default tolerance within the tolerance's share: measured 1.9e-6 rigid, 7.5e-3
        // with 3 modes (the struts' ringing in phase error); bounds about 3x
        let (f6, _) = figures(modes, 1e-6);
        let bound = if modes == 0 { 6e-6 } else { 2e-2 };
        assert!((f6 / f_ref - 1.0).abs() < bound, "modes {modes}: FnTotal at tol 1e-6 is {:e} off", f6 / f_ref - 1.0);
    }
}
