//! Tests of the deck motion against independent oracles: the target spectrum (DNV's formulas
//! written out here again, and the analytic RAOs of a table this test writes), Welch's estimate of
//! the generated heave, the Hs of a 3 h record, finite differences of the pose, the physics of the
//! default barge in long waves, and the errors of bad parameters and files.
use std::f64::consts::PI;

use touchdown_deckmotion::rao::{RaoSource, RaoTable, C64};
use touchdown_deckmotion::replay::Record;
use touchdown_deckmotion::spectrum::{SpectrumKind, Spreading, WaveSpectrum};
use touchdown_deckmotion::{DeckMotion, DeckParams, Source, DEFAULT_BARGE, G};

/// JONSWAP as DNV-RP-C205 eq. 3.5.5 writes it (an oracle written apart from crates/deckmotion).
fn jonswap(w: f64, hs: f64, tp: f64, gamma: f64) -> f64 {
    let wp = 2.0 * PI / tp;
    let sigma = if w <= wp { 0.07 } else { 0.09 };
    let spm = 5.0 / 16.0 * hs * hs * wp.powi(4) * w.powi(-5) * (-5.0 / 4.0 * (w / wp).powi(-4)).exp();
    (1.0 - 0.287 * gamma.ln()) * spm * gamma.powf((-0.5 * ((w - wp) / (sigma * wp)).powi(2)).exp())
}

/// The analytic heave RAO of the test table: a damped oscillator at 0.8 rad/s whose response
/// depends on the heading.
fn test_heave(w: f64, beta: f64) -> C64 {
    let r = w / 0.8;
    let den = C64::new(1.0 - r * r, 2.0 * 0.3 * r);
    C64::new(1.0 + 0.3 * beta.cos(), 0.0) / den
}

/// An RAO table in the documented CSV format, heave from `test_heave`, the other motions small
/// analytic functions, headings 0..180 deg (mirrored by the reader).
fn test_table_csv() -> String {
    let mut s = String::from("# test table\nomega,heading,surge_amp,surge_phase,sway_amp,sway_phase,heave_amp,heave_phase,roll_amp,roll_phase,pitch_amp,pitch_phase,yaw_amp,yaw_phase\n");
    for i in 1..=100 {
        let w = 0.04 * i as f64;
        for b in (0..=180).step_by(15) {
            let beta = (b as f64).to_radians();
            let h = test_heave(w, beta);
            let k = w * w / G;
            s.push_str(&format!(
                "{w},{b},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                0.5 * beta.cos().abs(),
                90.0,
                0.5 * beta.sin(),
                90.0,
                h.abs(),
                h.arg().to_degrees(),
                0.8 * k * beta.sin(),
                -90.0,
                0.8 * k * beta.cos().abs(),
                if beta.cos() < 0.0 { -90.0 } else { 90.0 },
                0.01 * k * beta.sin(),
                0.0
            ));
        }
    }
    s
}

fn sea(hs: f64, tp: f64, heading: f64, spreading: Spreading) -> DeckParams {
    DeckParams { hs, tp, heading_deg: heading, spreading, ramp: 0.0, ..DeckParams::default() }
}

/// Welch's one-sided PSD (m^2 s/rad) of `x` sampled at `dt`: Hann segments of `n` samples, 50 %
/// overlap; returns (angular frequencies, densities, number of segments), up to `w_max`.
fn welch(x: &[f64], dt: f64, n: usize, w_max: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let win: Vec<f64> = (0..n).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos()).collect();
    let u: f64 = win.iter().map(|w| w * w).sum();
    let df = 1.0 / (n as f64 * dt);
    let nb = ((w_max / (2.0 * PI)) / df) as usize + 1;
    let mut p = vec![0.0; nb];
    let mut segs = 0;
    let mut start = 0;
    while start + n <= x.len() {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for (b, pb) in p.iter_mut().enumerate().skip(1) {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, &v) in seg.iter().enumerate() {
                let ph = 2.0 * PI * (b * i) as f64 / n as f64;
                re += (v - mean) * win[i] * ph.cos();
                im -= (v - mean) * win[i] * ph.sin();
            }
            // one-sided PSD per Hz: 2 |X|^2 dt / U; per rad/s: divide by 2 pi
            *pb += 2.0 * (re * re + im * im) * dt / u / (2.0 * PI);
        }
        segs += 1;
        start += n / 2;
    }
    let w: Vec<f64> = (0..nb).map(|b| 2.0 * PI * b as f64 * df).collect();
    (w, p.iter().map(|v| v / segs as f64).collect(), segs)
}

#[test]
fn the_spectrum_integrates_to_hs_and_peaks_at_tp() {
    // m0 = Hs^2/16 (the definition of Hs): DNV's A_gamma normalisation is accurate to about 1 %
    for (hs, tp) in [(1.88, 7.5), (3.25, 9.7)] {
        let spec = WaveSpectrum::new(SpectrumKind::Jonswap, hs, tp, 0.0);
        let (mut m0, mut peak, mut wpk) = (0.0, 0.0, 0.0);
        let dw = 1e-4;
        for i in 1..200_000 {
            let w = i as f64 * dw;
            let s = spec.density(w);
            assert!((s - jonswap(w, hs, tp, spec.gamma)).abs() <= 1e-12 * s.max(1e-300) + 1e-300);
            m0 += s * dw;
            if s > peak {
                peak = s;
                wpk = w;
            }
        }
        assert!((4.0 * m0.sqrt() / hs - 1.0).abs() < 0.01, "Hs {hs}: {}", 4.0 * m0.sqrt());
        assert!((wpk - 2.0 * PI / tp).abs() < 2e-4, "peak at {wpk}");
    }
    // DNV's peak-shape parameter: 5 below Tp/sqrt(Hs) = 3.6, 1 above 5, exp(5.75 - 1.15 r) between
    assert_eq!(WaveSpectrum::new(SpectrumKind::Jonswap, 4.0, 7.0, 0.0).gamma, 5.0);
    assert_eq!(WaveSpectrum::new(SpectrumKind::Jonswap, 1.0, 6.0, 0.0).gamma, 1.0);
    let g = WaveSpectrum::new(SpectrumKind::Jonswap, 2.5, 7.0, 0.0).gamma;
    assert!((g - (5.75 - 1.15 * 7.0 / 2.5f64.sqrt()).exp()).abs() < 1e-12 && g > 1.0 && g < 5.0);
    assert_eq!(WaveSpectrum::new(SpectrumKind::PiersonMoskowitz, 2.5, 8.0, 3.3).gamma, 1.0);
}

#[test]
fn wave_elevation_hs_within_3_percent_over_3_hours() {
    for (hs, tp, spreading) in [(1.88, 7.5, Spreading::CosN(4.0)), (3.25, 9.7, Spreading::Cos2s(10.0)), (2.5, 8.0, Spreading::None)] {
        let m = DeckMotion::new(&sea(hs, tp, 180.0, spreading)).unwrap();
        let dt = 0.5;
        let n = (3.0 * 3600.0 / dt) as usize;
        let x: Vec<f64> = (0..n).map(|i| m.sample(i as f64 * dt).wave_elevation).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let hs_rec = 4.0 * var.sqrt();
        // measured: -0.71, -0.46, -0.27 % for these three seas (the discretisation over 0.4..5 wp keeps
        // > 99.5 % of m0; the 3 h record's sampling error of a sum of 1500 sinusoids is small)
        eprintln!("Hs {hs} m: 3 h record {hs_rec:.4} m ({:+.2} %)", 100.0 * (hs_rec / hs - 1.0));
        assert!((hs_rec / hs - 1.0).abs() < 0.03, "Hs {hs}: record {hs_rec:.4}");
    }
}

#[test]
fn heave_spectrum_equals_target_times_rao_squared_within_welch_error() {
    let table = RaoTable::parse(&test_table_csv(), "test").unwrap();
    let (hs, tp, head, n_exp) = (2.5, 8.0, 150.0, 4.0);
    // two seeds (measured worst band errors: 8.7 % for seed 1, 10.3 % for seed 3)
    for seed in [1, 3] {
        let p = DeckParams { rao: RaoSource::Table(table.clone()), lever: [0.0; 3], seed, ..sea(hs, tp, head, Spreading::CosN(n_exp)) };
        let m = DeckMotion::new(&p).unwrap();
        let gamma = m.gamma();
        let dt = 0.5;
        let n = (3.0 * 3600.0 / dt) as usize;
        let z: Vec<f64> = (0..n).map(|i| m.sample(i as f64 * dt).pos[2]).collect();
        let nseg = 512;
        let (w, s, segs) = welch(&z, dt, nseg, 2.6);
        // target: S(w) Int |H3(w, b)|^2 D(b) db, with D = cos^n normalised on a fine grid (2000 points)
        let mean = head.to_radians();
        let nfine = 2000;
        let dirs: Vec<(f64, f64)> = (0..nfine)
            .map(|j| {
                let t = -PI / 2.0 + (j as f64 + 0.5) * PI / nfine as f64;
                (t, t.cos().powf(n_exp))
            })
            .collect();
        let norm: f64 = dirs.iter().map(|d| d.1).sum();
        let target = |w: f64| -> f64 { jonswap(w, hs, tp, gamma) * dirs.iter().map(|&(t, d)| test_heave(w, mean + t).abs().powi(2) * d).sum::<f64>() / norm };
        // bands of 0.2 rad/s where the target carries energy: each spans 8 Welch bins of 2 pi/256 s
        // rad/s; with `segs` Hann segments at 50 % overlap the band estimate has about
        // nu = 2 * 8 * segs * 0.5 degrees of freedom (the 0.5 for the correlation of overlapping
        // segments and adjacent Hann bins), a relative standard error sqrt(2/nu): the bound is 3 of them.
        let dw = w[1] - w[0];
        let nu = 2.0 * 8.0 * segs as f64 * 0.5;
        let tol = 3.0 * (2.0 / nu).sqrt();
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for band in 0..8 {
            let (lo, hi) = (0.5 + 0.2 * band as f64, 0.7 + 0.2 * band as f64);
            // each bin stands for [w - dw/2, w + dw/2]: weight it by its overlap with the band
            let est: f64 = w.iter().zip(&s).map(|(x, v)| v * ((x + dw / 2.0).min(hi) - (x - dw / 2.0).max(lo)).max(0.0)).sum();
            let k = 200;
            let tgt: f64 = (0..k).map(|i| target(lo + (i as f64 + 0.5) * (hi - lo) / k as f64) * (hi - lo) / k as f64).sum();
            let rel = est / tgt - 1.0;
            worst = worst.max(rel.abs());
            assert!(
                rel.abs() < tol,
                "seed {seed}, band {lo:.1}..{hi:.1} rad/s: Welch {est:.5} target {tgt:.5} ({:.1} %, bound {:.1} %)",
                100.0 * rel,
                100.0 * tol
            );
            checked += 1;
        }
        assert_eq!(checked, 8);
        eprintln!("heave spectrum: {segs} segments, worst band error {:.2} % (bound {:.1} %)", 100.0 * worst, 100.0 * tol);
        // and the heave variance against the target's m0 over the whole band of the components
        let var = z.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let (lo, hi) = p.omega_range();
        let k = 4000;
        let m0: f64 = (0..k).map(|i| target(lo + (i as f64 + 0.5) * (hi - lo) / k as f64) * (hi - lo) / k as f64).sum();
        // 15 directions against the fine grid and the table's bilinear interpolation: measured -0.8 % and -1.4 %
        eprintln!("seed {seed}: heave variance {var:.5} m^2, target {m0:.5} m^2 ({:+.2} %)", 100.0 * (var / m0 - 1.0));
        assert!((var / m0 - 1.0).abs() < 0.04, "heave variance {var:.5} target {m0:.5}");
    }
}

#[test]
fn encounter_frequency_shortens_the_period_in_head_seas() {
    // Mean zero up-crossing period of the wave elevation at the moving CG against the oracle
    // 2 pi sqrt(m0 / m2e), m2e = Int (w - w^2 U cos(beta)/g)^2 S(w) dw (long-crested head sea).
    let (hs, tp, u) = (2.5, 8.0, 5.0);
    let p = DeckParams { speed: u, ..sea(hs, tp, 180.0, Spreading::None) };
    let m = DeckMotion::new(&p).unwrap();
    let dt = 0.1;
    let n = (3.0 * 3600.0 / dt) as usize;
    let mut ups = 0;
    let mut prev = m.sample(0.0).wave_elevation;
    for i in 1..n {
        let z = m.sample(i as f64 * dt).wave_elevation;
        if prev < 0.0 && z >= 0.0 {
            ups += 1;
        }
        prev = z;
    }
    let tz = n as f64 * dt / ups as f64;
    let gamma = m.gamma();
    let (lo, hi) = p.omega_range();
    let k = 20_000;
    let (mut m0, mut m2e, mut m2) = (0.0, 0.0, 0.0);
    for i in 0..k {
        let w = lo + (i as f64 + 0.5) * (hi - lo) / k as f64;
        let s = jonswap(w, hs, tp, gamma) * (hi - lo) / k as f64;
        let we = w + w * w * u / G;
        m0 += s;
        m2 += w * w * s;
        m2e += we * we * s;
    }
    let tz_e = 2.0 * PI * (m0 / m2e).sqrt();
    let tz_0 = 2.0 * PI * (m0 / m2).sqrt();
    // about 1900 up-crossings in 3 h: the count's relative error is a few per cent (measured +2.0 %)
    eprintln!("Tz {tz:.3} s, oracle {tz_e:.3} s, at rest {tz_0:.3} s");
    assert!((tz / tz_e - 1.0).abs() < 0.05, "Tz {tz:.3} s, oracle {tz_e:.3} s (at rest {tz_0:.3} s)");
    assert!(tz < 0.8 * tz_0);
}

/// `R_x(a) R_y(b) R_z(c)`, written out separately from the crate.
fn rot(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    let rx = [[1.0, 0.0, 0.0], [0.0, a.cos(), -a.sin()], [0.0, a.sin(), a.cos()]];
    let ry = [[b.cos(), 0.0, b.sin()], [0.0, 1.0, 0.0], [-b.sin(), 0.0, b.cos()]];
    let rz = [[c.cos(), -c.sin(), 0.0], [c.sin(), c.cos(), 0.0], [0.0, 0.0, 1.0]];
    let mul = |x: [[f64; 3]; 3], y: [[f64; 3]; 3]| {
        let mut o = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                o[i][j] = (0..3).map(|k| x[i][k] * y[k][j]).sum();
            }
        }
        o
    };
    mul(mul(rx, ry), rz)
}

#[test]
fn pose_twist_and_acceleration_agree_with_finite_differences() {
    // a rough beam sea on the default barge, the deck point far from the CG so the rotation terms
    // dominate; times inside the ramp and after it
    let p = DeckParams { lever: [20.0, -15.0, 6.0], ramp: 20.0, ..sea(4.0, 8.0, 90.0, Spreading::CosN(2.0)) };
    let m = DeckMotion::new(&p).unwrap();
    let h = 1e-4;
    let mut max_rot = 0.0f64;
    for t in [3.7, 12.0, 25.3, 61.0, 300.5] {
        let s = m.sample(t);
        let (a, b) = (m.sample(t - h), m.sample(t + h));
        let fd = |x: [f64; 3], y: [f64; 3]| -> [f64; 3] { std::array::from_fn(|k| (y[k] - x[k]) / (2.0 * h)) };
        let close = |name: &str, got: [f64; 3], want: [f64; 3], scale: f64| {
            for k in 0..3 {
                // central differences: error h^2/6 x'''; with |x'''| < 10 the error is < 2e-8
                assert!((got[k] - want[k]).abs() < 1e-6 * scale.max(1.0), "t {t}: {name}[{k}] {} against finite difference {}", got[k], want[k]);
            }
        };
        close("vel", s.vel, fd(a.pos, b.pos), 1.0);
        close("acc", s.acc, fd(a.vel, b.vel), 1.0);
        close("rpy_rate", s.rpy_rate, fd(a.rpy, b.rpy), 1.0);
        close("alpha", s.alpha, fd(a.omega, b.omega), 1.0);
        // omega from the rotation matrices: skew(omega) = dR/dt R^T
        let (ra, rb, r) = (rot(a.rpy[0], a.rpy[1], a.rpy[2]), rot(b.rpy[0], b.rpy[1], b.rpy[2]), rot(s.rpy[0], s.rpy[1], s.rpy[2]));
        let mut w = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                w[i][j] = (0..3).map(|k| (rb[i][k] - ra[i][k]) / (2.0 * h) * r[j][k]).sum();
            }
        }
        close("omega", s.omega, [w[2][1], w[0][2], w[1][0]], 1.0);
        // the deck point moves rigidly with the ship: p - p_CG = R r - r
        let (x, _, _) = m.ship_motion(t);
        for k in 0..3 {
            let rr: f64 = (0..3).map(|j| r[k][j] * p.lever[j]).sum();
            assert!((s.pos[k] - (x[k] + rr - p.lever[k])).abs() < 1e-12);
        }
        max_rot = max_rot.max(s.rpy[0].abs()).max(s.omega[0].abs());
    }
    assert!(max_rot > 1e-3, "the test needs rotation: {max_rot}");
    // before the ramp the deck is still
    let s0 = m.sample(0.0);
    assert!(s0.pos.iter().chain(&s0.vel).chain(&s0.omega).all(|v| v.abs() < 1e-15));
}

#[test]
fn same_seed_same_motion_other_seed_other_motion() {
    let p = sea(2.5, 8.0, 135.0, Spreading::CosN(4.0));
    let (a, b) = (DeckMotion::new(&p).unwrap(), DeckMotion::new(&p).unwrap());
    let c = DeckMotion::new(&DeckParams { seed: 2, ..p.clone() }).unwrap();
    let mut differs = false;
    for i in 0..200 {
        let t = 0.37 * i as f64;
        assert_eq!(a.sample(t), b.sample(t));
        differs |= (a.sample(t).pos[2] - c.sample(t).pos[2]).abs() > 1e-3;
    }
    assert!(differs);
    assert_eq!(a.components().len(), 100 * 15);
}

#[test]
fn the_default_barge_follows_long_waves_and_resonates_where_its_natural_frequencies_are() {
    let b = DEFAULT_BARGE;
    let w = 0.05;
    let k = w * w / G;
    let h = b.eval(w, w, PI);
    // phases within 0.05 rad: the damping's lag is about 2 zeta w / wn = 0.03 rad at w = 0.05
    assert!((h[2].abs() - 1.0).abs() < 0.01 && h[2].arg().abs() < 0.05, "heave {h:?}");
    // pitch in head seas: the wave slope k at -90 deg, times GM_L(waterplane) / GM_L (KG above
    // KB lowers the restoring: 1.024 here)
    let gml_wp = b.length * b.length / (12.0 * b.draft);
    let gml = gml_wp + b.draft / 2.0 - b.kg;
    assert!((h[4].abs() / (k * gml_wp / gml) - 1.0).abs() < 0.01 && (h[4].arg() + PI / 2.0).abs() < 0.05, "pitch {:?}", h[4]);
    assert!((h[0].abs() - 1.0).abs() < 0.01, "surge {:?}", h[0]);
    let h = b.eval(w, w, PI / 2.0);
    // roll in beam seas: above the slope by C44(waterplane)/C44 (KG above KB): 1.04 here
    let gm_wp = b.beam * b.beam / (12.0 * b.draft);
    let gm = gm_wp + b.draft / 2.0 - b.kg;
    assert!((h[3].abs() / (k * gm_wp / gm) - 1.0).abs() < 0.01 && (h[3].arg() + PI / 2.0).abs() < 0.05, "roll {:?}", h[3]);
    // the oscillators: the response over the quasi-static one (encounter frequency 0) peaks at
    // wn sqrt(1 - 2 zeta^2) with the height 1 / (2 zeta sqrt(1 - zeta^2)) (one-degree-of-freedom
    // theory), wn from the documented hydrostatics and inertia: heave sqrt(g / (T + 0.6 pi B / 8)),
    // roll sqrt(g GM / (1.2 (0.35 B)^2))
    let wn3 = (G / (b.draft + 0.6 * PI * b.beam / 8.0)).sqrt();
    let wn4 = (G * gm / (1.2 * (0.35 * b.beam).powi(2))).sqrt();
    assert!((b.natural_frequencies()[0] / wn3 - 1.0).abs() < 1e-12 && (b.natural_frequencies()[1] / wn4 - 1.0).abs() < 1e-12);
    for (dof, beta, wn, zeta) in [(2, PI, wn3, 0.20f64), (3, PI / 2.0, wn4, 0.15)] {
        let (mut best, mut wbest) = (0.0, 0.0);
        for i in 1..20000 {
            let w = i as f64 * 1e-4;
            let amp = b.eval(w, w, beta)[dof].abs() / b.eval(w, 0.0, beta)[dof].abs();
            if amp > best {
                best = amp;
                wbest = w;
            }
        }
        let (w_pk, a_pk) = (wn * (1.0 - 2.0 * zeta * zeta).sqrt(), 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()));
        assert!(
            (wbest / w_pk - 1.0).abs() < 1e-3 && (best / a_pk - 1.0).abs() < 1e-6,
            "dof {dof}: peak {best:.4} at {wbest:.4}, theory {a_pk:.4} at {w_pk:.4}"
        );
    }
    // short waves average out over the 90 m x 50 m plan: heave below 5 %
    assert!(b.eval(2.5, 2.5, PI)[2].abs() < 0.05);
}

#[test]
fn replay_interpolates_the_record_with_consistent_derivatives() {
    let mut csv = String::from("time,surge,sway,heave,roll,pitch,yaw\n");
    let f = |t: f64| [0.1 * (0.3 * t).sin(), 0.0, 0.8 * (0.7 * t).sin(), 0.03 * (0.9 * t).cos(), 0.01 * (0.6 * t).sin(), 0.0];
    for i in 0..=2000 {
        let t = i as f64 * 0.05;
        let v = f(t);
        csv.push_str(&format!("{t},{},{},{},{},{},{}\n", v[0], v[1], v[2], v[3], v[4], v[5]));
    }
    let rec = Record::parse(&csv, "test").unwrap();
    let p = DeckParams { source: Source::Replay(rec), lever: [5.0, 3.0, 2.0], ..DeckParams::default() };
    let m = DeckMotion::new(&p).unwrap();
    assert_eq!(m.time_range(), Some((0.0, 100.0)));
    for t in [10.02, 33.3, 71.77] {
        let (x, v, a) = m.ship_motion(t);
        // heave 0.8 sin(0.7 t): spline accuracy at h = 0.05 s
        assert!((x[2] - 0.8 * (0.7 * t).sin()).abs() < 1e-6);
        assert!((v[2] - 0.56 * (0.7 * t).cos()).abs() < 1e-5);
        assert!((a[2] + 0.392 * (0.7 * t).sin()).abs() < 1e-3);
        let s = m.sample(t);
        let (sa, sb) = (m.sample(t - 1e-4), m.sample(t + 1e-4));
        for k in 0..3 {
            assert!((s.vel[k] - (sb.pos[k] - sa.pos[k]) / 2e-4).abs() < 1e-6);
            assert!((s.acc[k] - (sb.vel[k] - sa.vel[k]) / 2e-4).abs() < 1e-4);
        }
    }
}

#[test]
fn bad_parameters_name_the_problem() {
    let cases: Vec<(DeckParams, &str)> = vec![
        (DeckParams { hs: -1.0, ..DeckParams::default() }, "sea.Hs"),
        (DeckParams { hs: 20.0, tp: 5.0, ..DeckParams::default() }, "steeper than breaking"),
        (DeckParams { tp: f64::NAN, ..DeckParams::default() }, "sea.Tp"),
        (DeckParams { gamma: 9.0, ..DeckParams::default() }, "sea.gamma"),
        (DeckParams { n_freq: 20, ..DeckParams::default() }, "sea.frequencies"),
        (DeckParams { n_dir: 5, ..DeckParams::default() }, "sea.directions"),
        (DeckParams { spreading: Spreading::CosN(0.0), ..DeckParams::default() }, "sea.spreadingExponent"),
        (DeckParams { omega_min: 2.0, omega_max: 1.0, ..DeckParams::default() }, "sea.omegaMax"),
        (DeckParams { speed: 50.0, ..DeckParams::default() }, "ship.speed"),
        (DeckParams { ramp: -1.0, ..DeckParams::default() }, "ramp"),
        (DeckParams { lever: [0.0, f64::INFINITY, 0.0], ..DeckParams::default() }, "lever.y"),
        (DeckParams { rao: RaoSource::Barge(touchdown_deckmotion::rao::Barge { kg: 60.0, ..DEFAULT_BARGE }), ..DeckParams::default() }, "unstable in roll"),
    ];
    for (p, want) in cases {
        let e = DeckMotion::new(&p).unwrap_err().to_string();
        assert!(e.contains(want), "`{e}` should name `{want}`");
    }
}

#[test]
fn bad_files_name_the_problem() {
    let good = test_table_csv();
    let header = good.lines().nth(1).unwrap();
    let cases = [
        (String::new(), "no header"),
        ("omega,heading\n1,0\n".to_string(), "the header must be"),
        (format!("{header}\n0.5,0,1,0,1,0,1,0,1,0,1,0,1\n"), "14 columns expected"),
        (format!("{header}\n0.5,0,1,0,1,0,x,0,1,0,1,0,1,0\n"), "column `heave_amp`: `x` is not a number"),
        (format!("{header}\n0.5,0,1,0,1,0,-1,0,1,0,1,0,1,0\n1,0,1,0,1,0,1,0,1,0,1,0,1,0\n"), "an amplitude must be >= 0"),
        (format!("{header}\n0.5,400,1,0,1,0,1,0,1,0,1,0,1,0\n"), "heading must be in [0, 360)"),
        (
            format!("{header}\n0.5,0,1,0,1,0,1,0,1,0,1,0,1,0\n1,0,1,0,1,0,1,0,1,0,1,0,1,0\n1,90,1,0,1,0,1,0,1,0,1,0,1,0\n"),
            "not a full grid: omega 0.5 with heading 90 is missing",
        ),
        (format!("{header}\n0.5,0,1,0,1,0,1,0,1,0,1,0,1,0\n"), "at least 2 frequencies"),
        (format!("{header}\n0.5,0,1,0,1,0,1,0,1,0,1,0,1,0\n0.5,0,1,0,1,0,1,0,1,0,1,0,1,0\n1,0,1,0,1,0,1,0,1,0,1,0,1,0\n"), "appears twice"),
    ];
    for (text, want) in cases {
        let e = RaoTable::parse(&text, "ship.csv").unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("ship.csv"), "`{e}` should say `{want}`");
    }
    let h = "time,surge,sway,heave,roll,pitch,yaw";
    let rows = "0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n";
    let cases = [
        ("time,heave\n0,1\n".to_string(), "the header must be"),
        (format!("{h}\n{rows}1.5,0,0,0,0,0,0\n"), "line 5: times must increase strictly"),
        (format!("{h}\n{rows}"), "at least 4 rows"),
        (format!("{h}\n{rows}3,0,0,inf,0,0,0\n"), "column `heave`: inf is not finite"),
        (format!("{h}\n{rows}3,0,0,0,0,0\n"), "7 columns expected"),
    ];
    for (text, want) in cases {
        let e = Record::parse(&text, "deck.csv").unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("deck.csv"), "`{e}` should say `{want}`");
    }
}

#[test]
fn a_table_mirrors_port_and_starboard_and_returns_its_grid_values() {
    // the mirrored table: sway, roll and yaw change sign from heading b to 360 - b
    let t = RaoTable::parse(&test_table_csv(), "test").unwrap();
    let (a, b) = (t.eval(0.9, 60f64.to_radians()), t.eval(0.9, 300f64.to_radians()));
    for m in 0..6 {
        let s = if [1, 3, 5].contains(&m) { -1.0 } else { 1.0 };
        assert!((a[m].re - s * b[m].re).abs() < 1e-12 && (a[m].im - s * b[m].im).abs() < 1e-12, "dof {m}");
    }
    // at a grid point the table returns the written value
    let h = t.eval(0.8, 30f64.to_radians())[2];
    let want = test_heave(0.8, 30f64.to_radians());
    assert!((h.re - want.re).abs() < 1e-9 && (h.im - want.im).abs() < 1e-9);
}

#[test]
fn the_default_barge_written_as_a_table_reads_back_to_the_same_raos() {
    // RaoSource::to_csv writes the documented format; the reader gives back the closed form at
    // the grid points (amplitude and phase printed in full precision)
    let barge = RaoSource::Barge(DEFAULT_BARGE);
    let omegas: Vec<f64> = (1..=60).map(|i| 0.05 * i as f64).collect();
    let heads: Vec<f64> = (0..24).map(|j| 15.0 * j as f64).collect();
    let t = RaoTable::parse(&barge.to_csv(&omegas, &heads), "barge.csv").unwrap();
    for &w in &[0.35, 0.8, 1.5] {
        for &b in &[0.0, 90.0, 150.0, 270.0] {
            let (x, y) = (barge.eval(w, w, f64::to_radians(b)), t.eval(w, f64::to_radians(b)));
            for m in 0..6 {
                assert!((x[m].re - y[m].re).abs() < 1e-9 && (x[m].im - y[m].im).abs() < 1e-9, "w {w} b {b} dof {m}: {:?} {:?}", x[m], y[m]);
            }
        }
    }
}
