//! The paper's findings on flexibility (vehicle.md section 11, issue 4), as tests:
//! 1. cases 1 (rigid) and 2 (flexible, 5 modes) give nearly the same vertical displacement and
//!    velocity (< 1 % of the peak) but clearly different accelerations (RMS difference of
//!    `body.az` over 0-0.2 s > 2 % of the rigid RMS), whose spectrum peaks at the struts' computed
//!    frequencies: the assembled vehicle's linearised modes (`model::linear`) in which the main
//!    struts and spring rods move;
//! 2. the mode study of case 2 (N = 1, 3, 5; and beyond, as a report).
//! The runs use tolerance 1e-8, where the numerical error of `body.az` is checked to be far below
//! the differences measured (at the default 1e-6 it is ~3 % of the RMS: phase errors of the
//! ringing, which the position error test admits).
//!
//! Run: `cargo test --release --test flex_paper -- --nocapture` (the figures are printed; the
//! numbers are quoted in docs/reproduction.md).
use touchdown_sim::config::{Config, ParamValue};
use touchdown_model::linear::{part_shares, system_modes, SystemModes};
use touchdown_sim::Simulation;

const DT: f64 = 5e-4;

fn setup(case: i32, modes: i32, tol: f64) -> touchdown_sim::config::Setup {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set("solver.tolerance", ParamValue::Real(tol)).unwrap();
    c.resolve().unwrap()
}

/// (t, z, vz, az) every `DT` up to `t_end`.
fn run(case: i32, modes: i32, tol: f64, t_end: f64) -> [Vec<f64>; 4] {
    let mut sim = Simulation::new(&setup(case, modes, tol)).unwrap();
    let mut out: [Vec<f64>; 4] = Default::default();
    let n = (t_end / DT).round() as usize;
    for i in 0..=n {
        let t = i as f64 * DT;
        sim.advance_to(t).unwrap();
        let o = sim.outputs();
        for (v, x) in out.iter_mut().zip([t, o.body_pos[2], o.body_vel[2], o.body_acc[2]]) {
            v.push(x);
        }
    }
    out
}

fn modes_at(case: i32, modes: i32, t: f64) -> SystemModes {
    let mut sim = Simulation::new(&setup(case, modes, 1e-6)).unwrap();
    sim.advance_to(t).unwrap();
    system_modes(sim.lander(), sim.step_state()).unwrap()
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
fn rigid_and_flexible_differ_in_acceleration_at_the_struts_frequencies() {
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
    let rel_az = rms(&d_az) / rms(&demean(&r[3][..n02]));
    let num_az: Vec<f64> = f[3][..n02].iter().zip(&f9[3]).map(|(a, b)| a - b).collect();
    let rel_num = rms(&num_az) / rms(&demean(&f[3][..n02]));
    println!("cases 1 vs 2 (N = 5), tol 1e-8, {DT} s samples, 0-{t_end} s:");
    println!("  max |z2 - z1| = {:.3} % of the peak displacement ({dz_peak:.4} m); max |vz2 - vz1| = {:.3} % of the peak speed ({vz_peak:.3} m/s)", 100.0 * dz, 100.0 * dv);
    println!("  body.az over 0-0.2 s: RMS difference = {:.1} % of the rigid RMS; numerical error of case 2 (1e-8 vs 1e-9) {:.2} %", 100.0 * rel_az, 100.0 * rel_num);
    assert!(dz < 0.01 && dv < 0.01, "displacement and velocity nearly equal: {dz:e}, {dv:e} of the peaks");
    assert!(rel_az > 0.02, "accelerations clearly differ: {rel_az:e}");
    assert!(rel_num < 0.1 * rel_az, "the difference is physics, not integration error: {rel_num:e} vs {rel_az:e}");

    // Spectrum of the difference over 0-1 s (1 Hz resolution) against the system modes of the
    // landed vehicle (case 2 linearised at 5 s).
    let d: Vec<f64> = r[3].iter().zip(&f[3]).map(|(a, b)| b - a).collect();
    let freqs: Vec<f64> = (0..=3950).map(|i| 5.0 + 0.1 * i as f64).collect();
    let amp = spectrum(&d, &freqs);
    let pk = peaks(&freqs, &amp, 4);
    assert!(pk.iter().filter(|p| p.1 >= 0.25).count() >= 2, "at least two strong peaks: {pk:?}");
    let sm = modes_at(2, 5, 5.0);
    println!("  system modes of case 2 at 5 s ({} dof; f Hz, damping, share in main struts + spring rods):", sm.dof);
    for m in sm.modes.iter().filter(|m| m.freq_hz < 400.0) {
        let (p, _) = part_shares(m);
        println!("    {:8.2} {:.4} {:.2}", m.freq_hz, m.damping_ratio, p[1] + p[2]);
    }
    let strut_modes: Vec<f64> = sm.modes.iter().filter(|m| {
        let (p, _) = part_shares(m);
        p[1] + p[2] >= 0.5
    }).map(|m| m.freq_hz).collect();
    for &(fp, a) in &pk {
        let near = strut_modes.iter().copied().min_by(|x, y| (x - fp).abs().total_cmp(&(y - fp).abs())).unwrap();
        println!("  spectral peak {fp:.1} Hz (relative amplitude {a:.2}): nearest strut mode {near:.2} Hz ({:+.1} %)", 100.0 * (fp - near) / near);
        // The strong peaks (a quarter of the strongest or more) within 10 % (they are within
        // 1 %); weaker ones (side lobes of the decaying, slightly detuning ringing) are reported.
        if a >= 0.25 {
            assert!(((fp - near) / near).abs() < 0.1, "peak at {fp} Hz is not within 10 % of a strut mode (nearest {near} Hz)");
        }
    }
    // Component (free-free) FE frequencies of the parts, for the record.
    let sim = Simulation::new(&setup(2, 5, 1e-6)).unwrap();
    for (name, p) in ["main strut", "spring rod", "aux part"].iter().zip(sim.lander().modal_parts()) {
        println!("  {name}: component modes {:?} Hz", p.freqs_hz.iter().map(|x| (x * 10.0).round() / 10.0).collect::<Vec<_>>());
    }
}

#[test]
fn mode_study_of_case_2() {
    let t_end = 0.2;
    let az = |modes: i32, tol: f64| { let [_, _, _, a] = run(2, modes, tol, t_end); a };
    let ns = [0, 1, 3, 4, 5, 7];
    let runs: Vec<Vec<f64>> = ns.iter().map(|&n| az(n, 1e-8)).collect();
    let ref5 = &runs[4];
    let s5 = rms(&demean(ref5));
    let err = |x: &[f64]| rms(&x.iter().zip(ref5).map(|(a, b)| a - b).collect::<Vec<_>>()) / s5;
    let num = err(&az(5, 1e-9));
    println!("case 2, body.az over 0-{t_end} s, tol 1e-8: RMS difference against N = 5, in % of the N = 5 RMS (numerical error of N = 5: {:.2} %)", 100.0 * num);
    for (n, x) in ns.iter().zip(&runs) {
        println!("  N = {n}: {:.2} %", 100.0 * err(x));
    }
    let (e1, e3, e4) = (err(&runs[1]), err(&runs[2]), err(&runs[3]));
    // What the paper reports is N >= 3 consistent; here (assumed sections and mass tuning,
    // docs/reproduction.md) N = 1 and N = 3 coincide and N = 4 is the step: assert what we find.
    assert!(num < 0.1 * e1, "numerical error {num:e} must be far below the truncation error {e1:e}");
    assert!(e1 > 0.02 && e3 > 0.02, "N = 1, 3 differ from N = 5: {e1:e}, {e3:e}");
    assert!(e4 < 0.1 * e3, "N = 4 is close to N = 5: {e4:e}");
    // Rayleigh-Ritz: each added mode enlarges the basis, so the assembled strut-bending frequency
    // (the lowest mode carried by the main struts and spring rods) can only fall.
    let mut last = f64::INFINITY;
    for n in [1, 3, 5, 7, 10] {
        let sm = modes_at(2, n, 5.0);
        let f = sm.modes.iter().find(|m| {
            let (p, _) = part_shares(m);
            m.freq_hz > 5.0 && p[1] + p[2] >= 0.5
        }).unwrap().freq_hz;
        println!("  N = {n}: lowest strut-bending system mode {f:.2} Hz");
        assert!(f <= last * (1.0 + 1e-6), "N = {n}: {f} Hz above the previous {last} Hz");
        last = f;
    }
}
