//! `touchdown deck-study` (docs/deck-landing.md): the coupling of the deck motion to the
//! Simulation against Galilean invariance, and the worked study whose numbers and figures the
//! document shows.
use std::path::PathBuf;

use touchdown_cli::commands::deck_study::{self, land, sea_motion, DeckStudyOptions, Outcome, SeaCase};
use touchdown_cli::commands::{build_inputs, build_setup, ModelSpec};
use touchdown_deckmotion::replay::Record;
use touchdown_deckmotion::{DeckMotion, DeckParams, Source};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchdown-deck-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A deck rising at a constant `vz` (a replayed record whose heave is a straight line: the cubic
/// spline reproduces it exactly, acceleration zero).
fn rising_deck(vz: f64) -> DeckMotion {
    let mut csv = String::from("time,surge,sway,heave,roll,pitch,yaw\n");
    for i in 0..=40 {
        let t = i as f64 * 0.25;
        csv.push_str(&format!("{t},0,0,{},0,0,0\n", vz * t));
    }
    let p = DeckParams { source: Source::Replay(Record::parse(&csv, "rising").unwrap()), lever: [0.0; 3], ..DeckParams::default() };
    DeckMotion::new(&p).unwrap()
}

#[test]
fn a_deck_rising_at_constant_speed_gives_the_landing_at_the_relative_speed() {
    // Galilean invariance: gravity is the same in a frame moving at constant velocity, so landing at
    // -1.3 m/s on a deck rising at 0.5 m/s is the fixed-ground landing at -1.8 m/s, with the
    // deck inputs updated every 5 ms as the study does.
    let fixed = ModelSpec { case: 1, modes: Some(0), sets: vec![], vehicle: None };
    let moving = ModelSpec { sets: vec!["init.vz=-1.3".into()], ..fixed.clone() };
    let (sf, sm) = (build_setup(&fixed).unwrap(), build_setup(&moving).unwrap());
    let base = build_inputs(&fixed).unwrap();
    let a = land(&sf, &base, &rising_deck(0.0), 0, 2.0, 2.0, 5e-3);
    let b = land(&sm, &base, &rising_deck(0.5), 0, 2.0, 2.0, 5e-3);
    assert!(a.failure.is_none() && b.failure.is_none(), "{:?} {:?}", a.failure, b.failure);
    assert!((b.rel_vz - a.rel_vz).abs() < 1e-12 && (a.rel_vz + 1.8).abs() < 1e-12);
    assert!((b.deck_vz - 0.5).abs() < 1e-12);
    let rel = |x: f64, y: f64| (x / y - 1.0).abs();
    // the integrator's error control sees other absolute positions and the deck pose is re-set
    // every step: measured 1.4e-5 relative in the loads, 1e-6 m in the margin; bounds 7x that
    assert!(rel(b.peak_leg_load, a.peak_leg_load) < 1e-4, "{} vs {}", b.peak_leg_load, a.peak_leg_load);
    assert!(rel(b.peak_total_load, a.peak_total_load) < 1e-4, "{} vs {}", b.peak_total_load, a.peak_total_load);
    assert!((b.min_margin - a.min_margin).abs() < 1e-5, "{} vs {}", b.min_margin, a.min_margin);
    eprintln!(
        "fixed: peak leg {:.1} N total {:.1} N margin {:.7} m; rising: {:.1} N {:.1} N {:.7} m",
        a.peak_leg_load, a.peak_total_load, a.min_margin, b.peak_leg_load, b.peak_total_load, b.min_margin
    );
    // and the deck's velocity matters: the same vehicle speed on the rising deck hits harder
    let c = land(&sf, &base, &rising_deck(0.5), 0, 2.0, 2.0, 5e-3);
    assert!(c.peak_leg_load > 1.1 * a.peak_leg_load);
}

#[test]
fn bad_study_options_name_the_problem() {
    let o = DeckStudyOptions { phases: 0, ..DeckStudyOptions::default() };
    assert!(deck_study::deck_study(&o).unwrap_err().to_string().contains("--phases 0"));
    let o = DeckStudyOptions { dt: 1.0, ..DeckStudyOptions::default() };
    assert!(deck_study::deck_study(&o).unwrap_err().to_string().contains("--dt 1"));
    let e = sea_motion(&SeaCase { name: "x".into(), hs: 3.0, tp: 8.0, heading: 90.0 }, &["sea.Hz=2".into()]).unwrap_err().to_string();
    assert!(e.contains("sea.Hz"), "{e}");
    let e = sea_motion(&SeaCase { name: "steep".into(), hs: 9.0, tp: 5.0, heading: 90.0 }, &[]).unwrap_err().to_string();
    assert!(e.contains("steep") && e.contains("sea.Hs"), "{e}");
}

/// The worked study of docs/deck-landing.md (the command's defaults: sea states 4 and 5, head and
/// beam seas, 24 landings each, case 1 rigid).
#[test]
fn worked_study_of_docs_deck_landing() {
    let dir = tmp("worked");
    let opts = DeckStudyOptions { out_dir: dir.clone(), jobs: 2, ..DeckStudyOptions::default() };
    let r = deck_study::deck_study(&opts).unwrap();
    eprintln!("{}", r.summary);
    for p in &r.written {
        assert!(std::fs::metadata(p).unwrap().len() > 500, "{}", p.display());
    }
    // physics beside the numbers: the peak leg load grows with the closing speed (Pearson
    // correlation over all 96 landings)
    let x: Vec<f64> = r.landings.iter().map(|l| -l.rel_vz).collect();
    let y: Vec<f64> = r.landings.iter().map(|l| l.peak_leg_load).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let cov: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let corr = cov / (x.iter().map(|a| (a - mx).powi(2)).sum::<f64>().sqrt() * y.iter().map(|b| (b - my).powi(2)).sum::<f64>().sqrt());
    eprintln!("correlation of peak leg load with closing speed: {corr:.4}");
    assert!(corr > 0.9, "{corr}");
    // RMS deck heave velocity of each sea against its spectral value sqrt(sum |c_z|^2 w_e^2 / 2)
    // over the components (the lever arm (0, 0, 1) m adds only second-order terms); a 30 min record
    // of a sum of 1500 sinusoids: measured +1.0 .. +5.7 %
    for (i, sea) in opts.seas.iter().enumerate() {
        let m = sea_motion(sea, &[]).unwrap();
        let spec: f64 = m.components().iter().map(|c| (c.c[2].re.powi(2) + c.c[2].im.powi(2)) * c.we * c.we / 2.0).sum::<f64>().sqrt();
        let got = r.stats[i].rms_heave_vel;
        eprintln!("{}: RMS heave velocity {got:.4} m/s, spectral {spec:.4} m/s", sea.name);
        assert!((got / spec - 1.0).abs() < 0.08, "{}: {got} vs {spec}", sea.name);
    }
    // the numbers docs/deck-landing.md shows (its tables are this summary)
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/deck-landing.md")).unwrap();
    for line in r.summary.lines().filter(|l| l.starts_with("| SS")) {
        assert!(doc.contains(line), "docs/deck-landing.md lacks the study's line\n{line}");
    }
    assert!(r.landings.iter().all(|l| l.outcome != Outcome::Failed));
}

#[test]
fn a_vehicle_parked_on_the_heaving_deck_carries_m_g_plus_a_deck() {
    // Newton: a vehicle resting on its legs on a deck that heaves slowly (periods of 6-12 s, far
    // below the legs' natural frequencies of several Hz) moves with the deck, so the sum of the
    // contact normal forces is m (g + a_z) with the deck point's vertical acceleration a_z (the
    // deck's tilt of about 1 deg changes the normal by 1.5e-4). The deck inputs come from
    // deckmotion (sea state 5, head seas) every 5 ms as in the study; the 5 ms means are compared
    // with m (g + a_z) at the step's middle, after the 20 s ramp and the landing transient.
    let spec = ModelSpec { case: 1, modes: Some(0), sets: vec!["init.vz=0".into()], vehicle: None };
    let setup = build_setup(&spec).unwrap();
    let base = build_inputs(&spec).unwrap();
    let motion = sea_motion(&SeaCase { name: "SS5 head".into(), hs: 3.25, tp: 9.7, heading: 180.0 }, &[]).unwrap();
    let (m, g) = (setup.vehicle.total_mass(), setup.vehicle.gravity);
    let dt = 5e-3;
    let mut sim = touchdown_sim::Simulation::with_inputs(&setup, deck_study::deck_inputs(&base, &motion.sample(0.0))).unwrap();
    let (mut worst, mut amax): (f64, f64) = (0.0, 0.0);
    for k in 1..=(60.0 / dt) as usize {
        let t = (k - 1) as f64 * dt;
        if k > 1 {
            sim.set_inputs(deck_study::deck_inputs(&base, &motion.sample(t))).unwrap();
        }
        sim.advance_to(k as f64 * dt).unwrap();
        if t >= 30.0 {
            let az = motion.sample(t + dt / 2.0).acc[2];
            let want = m * (g + az);
            worst = worst.max((sim.outputs().fn_total_mean - want).abs() / (m * g));
            amax = amax.max(az.abs());
        }
    }
    eprintln!("parked: max |a_z| {amax:.3} m/s^2 ({:.1} % of g), worst |FnTotalMean - m (g + a_z)| = {:.4} % of m g", 100.0 * amax / g, 100.0 * worst);
    assert!(amax > 0.02 * g, "the deck must heave: {amax}");
    // the 0.5 % (measured 0.18 % of m g, with a_z up to 4 % of g)
    assert!(worst < 0.005, "{:.4} % of m g", 100.0 * worst);
}
