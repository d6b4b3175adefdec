//! The paper's findings on flexibility (vehicle.md section 11, issue 4), as tests:
//! 1. cases 1 (rigid) and 2 (flexible, 5 modes) give nearly the same vertical displacement and
//!    velocity (within a few % of the peak) but clearly different accelerations (RMS difference of
//!    `body.az` over 0-0.2 s, in % of the rigid RMS), whose spectrum peaks at the assembled
//!    vehicle's linearised modes (`model::linear`), reported with the parts that carry them;
//! 2. the mode study of case 2 (N = 0, 1, 3, 5 against N = 5, the paper's comparison, and against
//!    the converged Craig-Bampton N = 10), for both bases (`flex.basis`): the RMS of the difference
//!    of `body.az` low-passed at 100 Hz (zero-phase Butterworth, `core::signal`) over 0-0.5 s, in
//!    % of the reference's RMS (the RMS, not the standard deviation); and the assembled struts'
//!    bending frequency against N.
//!
//! The runs use tolerance 1e-8, where the numerical error of `body.az` is checked to be far below
//! the differences measured (at the default 1e-6 it is ~3 % of the RMS: phase errors of the
//! ringing, which the position error test admits).
//!
//! Run: `cargo test --release --test flex_paper -- --nocapture` (the figures are printed; the
//! numbers are quoted in docs/reproduction.md).
use touchdown_core::signal::lowpass_zero_phase;
use touchdown_model::linear::{part_shares, system_modes, SystemModes};
use touchdown_model::vehicle::FlexBasis;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::Simulation;

const DT: f64 = 5e-4;

fn setup(case: i32, modes: i32, tol: f64) -> touchdown_sim::config::Setup {
    setup_basis(case, modes, tol, FlexBasis::CraigBampton)
}

fn setup_basis(case: i32, modes: i32, tol: f64, basis: FlexBasis) -> touchdown_sim::config::Setup {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set("solver.tolerance", ParamValue::Real(tol)).unwrap();
    let mut s = c.resolve().unwrap();
    s.vehicle.flex.basis = basis;
    s
}

/// (t, z, vz, az) every `DT` up to `t_end`.
fn run(case: i32, modes: i32, tol: f64, t_end: f64) -> [Vec<f64>; 4] {
    run_basis(case, modes, tol, t_end, FlexBasis::CraigBampton)
}

fn run_basis(case: i32, modes: i32, tol: f64, t_end: f64, basis: FlexBasis) -> [Vec<f64>; 4] {
    let mut sim = Simulation::new(&setup_basis(case, modes, tol, basis)).unwrap();
    let mut out: [Vec<f64>; 4] = Default::default();
    let n = (t_end / DT).round() as usize;
    for i in 0..=n {
        let t = i as f64 * DT;
        // Landing on the samples: body.az at the integrator's states. (At the default pace,
        // interpolated inside the steps, the numerical error of the low-passed az of CB N = 5,
        // tol 1e-7 vs 1e-8, is 0.53 % instead of 0.17 %: the interpolant's acceleration is
        // less accurate than the integrator's own at the steps' ends.)
        sim.advance_exactly_to(t).unwrap();
        let o = sim.outputs();
        for (v, x) in out.iter_mut().zip([t, o.body_pos[2], o.body_vel[2], o.body_acc[2]]) {
            v.push(x);
        }
    }
    out
}

fn modes_at(case: i32, modes: i32, t: f64) -> SystemModes {
    modes_at_basis(case, modes, t, FlexBasis::CraigBampton)
}

fn modes_at_basis(case: i32, modes: i32, t: f64, basis: FlexBasis) -> SystemModes {
    let mut sim = Simulation::new(&setup_basis(case, modes, 1e-6, basis)).unwrap();
    sim.advance_exactly_to(t).unwrap(); // the linearisation needs the integrator's state at t
    let sm = system_modes(&sim.lander(), sim.step_state()).unwrap();
    sm
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn demean(x: &[f64]) -> Vec<f64> {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - m).collect()
}

/// Amplitude spectrum (Hann window, direct DFT) of `x` sampled at `DT`, at `f` (Hz).
fn spectrum(x: &[f64], freqs: &[f64]) -> Vec<f64> {
    let n = x.len();
    let x = demean(x);
    let w: Vec<f64> = (0..n).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64).cos()).collect();
    freqs
        .iter()
        .map(|&f| {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..n {
                let ph = 2.0 * std::f64::consts::PI * f * i as f64 * DT;
                re += w[i] * x[i] * ph.cos();
                im -= w[i] * x[i] * ph.sin();
            }
            re.hypot(im)
        })
        .collect()
}

/// The `k` strongest local maxima (frequency, amplitude relative to the strongest).
fn peaks(freqs: &[f64], amp: &[f64], k: usize) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = (1..amp.len() - 1).filter(|&i| amp[i] > amp[i - 1] && amp[i] >= amp[i + 1]).map(|i| (freqs[i], amp[i])).collect();
    p.sort_by(|a, b| b.1.total_cmp(&a.1));
    p.truncate(k);
    let top = p[0].1;
    p.iter().map(|&(f, a)| (f, a / top)).collect()
}

#[test]
fn rigid_and_flexible_differ_in_acceleration_at_the_vehicles_modes() {
    let t_end = 1.0;
    let r = run(1, 0, 1e-8, t_end);
    let f = run(2, 5, 1e-8, t_end);
    let f9 = run(2, 5, 1e-9, 0.2);
    let n02 = (0.2 / DT).round() as usize + 1;
    // Displacement and velocity: nearly equal.
    let z0 = r[1][0];
    let dz_peak = r[1].iter().map(|z| (z - z0).abs()).fold(0.0, f64::max);
    let vz_peak = r[2].iter().map(|v| v.abs()).fold(0.0, f64::max);
    let dz = r[1].iter().zip(&f[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / dz_peak;
    let dv = r[2].iter().zip(&f[2]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / vz_peak;
    // Acceleration: clearly different over 0-0.2 s.
    let d_az: Vec<f64> = r[3][..n02].iter().zip(&f[3][..n02]).map(|(a, b)| b - a).collect();
    let rel_az = rms(&d_az) / rms(&r[3][..n02]);
    let num_az: Vec<f64> = f[3][..n02].iter().zip(&f9[3]).map(|(a, b)| a - b).collect();
    let rel_num = rms(&num_az) / rms(&f[3][..n02]);
    // the same low-passed at 100 Hz (the structural vibration below 100 Hz)
    let (lr, lf) = (lowpass_zero_phase(&r[3], DT, 100.0, 4), lowpass_zero_phase(&f[3], DT, 100.0, 4));
    let d_lp: Vec<f64> = lr[..n02].iter().zip(&lf[..n02]).map(|(a, b)| b - a).collect();
    let rel_lp = rms(&d_lp) / rms(&lr[..n02]);
    println!("cases 1 vs 2 (N = 5), tol 1e-8, {DT} s samples, 0-{t_end} s:");
    println!(
        "  max |z2 - z1| = {:.3} % of the peak displacement ({dz_peak:.4} m); max |vz2 - vz1| = {:.3} % of the peak speed ({vz_peak:.3} m/s)",
        100.0 * dz,
        100.0 * dv
    );
    println!(
        "  body.az over 0-0.2 s: RMS difference = {:.1} % of the rigid RMS ({:.1} % low-passed at 100 Hz); numerical error of case 2 (1e-8 vs 1e-9) {:.2} %",
        100.0 * rel_az,
        100.0 * rel_lp,
        100.0 * rel_num
    );
    // Measured 1.2 % and 4.3 % (the Craig-Bampton basis carries the legs' static flexibility:
    // the flexible vehicle rides ~2 mm lower), against 64 % for the acceleration: bounds ~2x.
    assert!(dz < 0.025 && dv < 0.08, "displacement and velocity nearly equal: {dz:e}, {dv:e} of the peaks");
    assert!(rel_az > 0.3 && rel_az > 10.0 * dv, "accelerations clearly differ: {rel_az:e}");
    assert!(rel_num < 0.1 * rel_az, "the difference is physics, not integration error: {rel_num:e} vs {rel_az:e}");

    // Spectrum of the difference over 0-1 s (1 Hz resolution) against the system modes of the
    // landed vehicle (case 2 linearised at 5 s).
    let d: Vec<f64> = r[3].iter().zip(&f[3]).map(|(a, b)| b - a).collect();
    let freqs: Vec<f64> = (0..=3950).map(|i| 5.0 + 0.1 * i as f64).collect();
    let amp = spectrum(&d, &freqs);
    let pk = peaks(&freqs, &amp, 4);
    assert!(pk.iter().filter(|p| p.1 >= 0.25).count() >= 2, "at least two strong peaks: {pk:?}");
    let sm = modes_at(2, 5, 5.0);
    println!("  system modes of case 2 at 5 s ({} dof; f Hz, damping, kinetic-energy share cabin / main struts / spring rods / aux parts):", sm.dof);
    for m in sm.modes.iter().filter(|m| m.freq_hz < 120.0) {
        let (p, _) = part_shares(m);
        println!("    {:8.2} {:.4} {:.2} {:.2} {:.2} {:.2}", m.freq_hz, m.damping_ratio, p[0], p[1], p[2], p[3]);
    }
    let vib: Vec<_> = sm.modes.iter().filter(|m| m.freq_hz > 5.0).collect();
    for &(fp, a) in &pk {
        let near = vib.iter().min_by(|x, y| (x.freq_hz - fp).abs().total_cmp(&(y.freq_hz - fp).abs())).unwrap();
        let (p, _) = part_shares(near);
        let rel = (fp - near.freq_hz) / near.freq_hz;
        println!("  spectral peak {fp:.1} Hz (relative amplitude {a:.2}): nearest system mode {:.2} Hz ({:+.1} %), kinetic energy cabin / main / rod / aux {:.0} / {:.0} / {:.0} / {:.0} %", near.freq_hz, 100.0 * rel, 100.0 * p[0], 100.0 * p[1], 100.0 * p[2], 100.0 * p[3]);
        // The strong peaks (a quarter of the strongest or more) within 5 % of a mode of the
        // settled vehicle (the landing's state differs: measured within 3.4 %); weaker ones
        // (side lobes of the decaying ringing) are reported.
        if a >= 0.25 {
            assert!(rel.abs() < 0.05, "peak at {fp} Hz is not within 5 % of a system mode (nearest {} Hz)", near.freq_hz);
        }
    }
    // Component (free-free) FE frequencies of the parts, for the record.
    let sim = Simulation::new(&setup(2, 5, 1e-6)).unwrap();
    for (name, p) in ["main strut", "spring rod", "aux part"].iter().zip(sim.lander().modal_parts()) {
        println!("  {name}: component modes {:?} Hz", p.freqs_hz.iter().map(|x| (x * 10.0).round() / 10.0).collect::<Vec<_>>());
    }
}

/// RMS of `x - reference` over the first `n` samples, both low-passed at 100 Hz, relative to the
/// reference's (low-passed) RMS.
fn rel_lp(x: &[f64], reference: &[f64], n: usize) -> f64 {
    let (a, b) = (lowpass_zero_phase(x, DT, 100.0, 4), lowpass_zero_phase(reference, DT, 100.0, 4));
    let d: Vec<f64> = a[..n].iter().zip(&b[..n]).map(|(p, q)| p - q).collect();
    rms(&d) / rms(&b[..n])
}

/// The lowest system mode carried by the main struts and spring rods (> 5 Hz), Hz.
fn strut_bending(sm: &SystemModes) -> f64 {
    sm.modes
        .iter()
        .find(|m| {
            let (p, _) = part_shares(m);
            m.freq_hz > 5.0 && p[1] + p[2] >= 0.5
        })
        .unwrap()
        .freq_hz
}

#[test]
fn mode_study_of_case_2() {
    // Tolerance 1e-7 (the literal basis fails to start the first contact at 1e-8 with N = 5: the
    // step falls below 1e-12 s; see docs/flexible-bodies.md); its numerical error is measured.
    let (t_end, tol) = (0.5, 1e-7);
    let n = (t_end / DT).round() as usize + 1;
    let az = |modes: i32, tol: f64, basis: FlexBasis| {
        let [_, _, _, a] = run_basis(2, modes, tol, t_end, basis);
        a
    };
    let (cb, lo) = (FlexBasis::CraigBampton, FlexBasis::Lowest);
    let cb10 = az(10, tol, cb);
    let cb5 = az(5, tol, cb);
    let num = rel_lp(&cb5, &az(5, 1e-8, cb), n);
    println!("case 2, body.az low-passed at 100 Hz over 0-{t_end} s, tol {tol:e}: RMS of the difference in % of the reference's RMS (numerical error of CB N = 5, {tol:e} vs 1e-8: {:.3} %)", 100.0 * num);
    let mut table = Vec::new();
    for basis in [cb, lo] {
        let ns: &[i32] = match basis {
            FlexBasis::CraigBampton => &[0, 1, 3, 5, 10, 14, 20],
            FlexBasis::Lowest => &[1, 3, 5, 10, 20],
        };
        let ref5 = if basis == cb { cb5.clone() } else { az(5, tol, basis) };
        for &m in ns {
            let x = match (basis, m) {
                (FlexBasis::CraigBampton, 5) => cb5.clone(),
                (FlexBasis::CraigBampton, 10) => cb10.clone(),
                _ => az(m, tol, basis),
            };
            let (e5, e10) = (rel_lp(&x, &ref5, n), rel_lp(&x, &cb10, n));
            println!("  {basis:?} N = {m:2}: vs N = 5 of the basis {:6.2} %, vs Craig-Bampton N = 10 {:6.2} %", 100.0 * e5, 100.0 * e10);
            table.push((basis, m, e5, e10));
        }
    }
    let get = |b: FlexBasis, m: i32| table.iter().find(|r| r.0 == b && r.1 == m).map(|r| (r.2, r.3)).unwrap();
    // measured 0.17 %: a tenth of N = 5's difference from N = 10, half of N = 14's
    assert!(num < 0.1 * get(cb, 5).1 && num < 0.5 * get(cb, 14).1, "numerical error {num:e} below the differences");
    // Findings (measured figures in docs/reproduction.md; bounds about twice them):
    // - N = 1 and 3 coincide in both bases (the added modes are out of the leg plane or
    //   torsion, which the symmetric landing does not excite);
    // - Craig-Bampton: N = 1-3 are 33 % off N = 5 and N = 5 is 11 % off N = 10; N = 14 and 20
    //   are within 0.8 % and 1.7 % of N = 10: the auxiliary frame's own modes (80-150 Hz: the
    //   73 kg tuning masses with their rotary inertia on the tubes' mid-spans) need about ten
    //   fixed-interface modes, the struts' bending one;
    // - lowest modes: N = 1-5 agree with each other within 5 % (the paper's "consistent"), but
    //   all are 34 % off the converged response, and N = 10 changes the answer by 35 %.
    for basis in [cb, lo] {
        let (e1, e3) = (get(basis, 1), get(basis, 3));
        assert!((e1.0 - e3.0).abs() < 0.1 * e1.0, "{basis:?}: N = 1 and 3 coincide ({e1:?}, {e3:?})");
    }
    assert!(get(cb, 1).0 > 0.15 && (0.05..0.2).contains(&get(cb, 5).1), "Craig-Bampton N = 1, 5");
    assert!(get(cb, 14).1 < 0.02 && get(cb, 20).1 < 0.04, "Craig-Bampton N = 14, 20 near N = 10");
    assert!(get(lo, 1).0 < 0.1 && get(lo, 5).1 > 0.2 && get(lo, 10).0 > 0.2, "lowest: consistent among N = 1-5, far from converged");
    // Rayleigh-Ritz: each added mode enlarges the basis, so the assembled strut-bending frequency
    // can only fall; with the Craig-Bampton basis it is converged from N = 1.
    for basis in [cb, lo] {
        let mut last = f64::INFINITY;
        let mut first = 0.0;
        for m in [1, 3, 5, 10] {
            let f = strut_bending(&modes_at_basis(2, m, 5.0, basis));
            println!("  {basis:?} N = {m}: lowest strut-bending system mode {f:.2} Hz");
            // (each N is linearised at its own settled state: 2e-5 apart for the Craig-Bampton basis)
            assert!(f <= last * (1.0 + 1e-4), "{basis:?} N = {m}: {f} Hz above the previous {last} Hz");
            if m == 1 {
                first = f;
            }
            last = f;
        }
        if basis == cb {
            assert!(first / last - 1.0 < 0.01, "Craig-Bampton: N = 1 within 1 % of N = 10 ({first}, {last})");
        } else {
            assert!(first / last - 1.0 > 0.05, "lowest: N = 1 far above N = 10 ({first}, {last})");
        }
    }
}
