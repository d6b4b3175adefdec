//! `touchdown deck-study`: the landing window on a moving ship deck (docs/deck-landing.md).
//!
//! For each sea (significant height, peak period, heading relative to the ship) the deck motion
//! comes from touchdown-deckmotion; the vehicle touches down at many phases of it: landing `k` starts
//! at motion time `t_first + k * spacing` with the lowest footpad on the deck (`init.clearance`, 0 by
//! default), and the Simulation's deck inputs (pose and twist) are set from the deck motion at the
//! start of every communication step of `dt` (5 ms: `leg[k].FnMean` is then the 5 ms mean load).
//! Per landing: the deck's heave velocity, roll and pitch at touchdown, the peak 5 ms leg load, the
//! minimum stability margin and the outcome. Per sea: the RMS deck roll, pitch and heave velocity
//! over a 30 min record against STANAG 4154's limits (roll 2.5 deg, pitch 1.5 deg, heave velocity
//! 1.0 m/s). Writes deck_study.csv, deck_study.md and three figures (SVG and PNG).
use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{build_inputs, build_setup, runtime, usage, CmdError, ModelSpec};
use crate::parallel::map_parallel;
use crate::plot::{write_png, write_svg, Figure, Legend, Panel, Series};
use touchdown_deckmotion::config::DeckConfig;
use touchdown_deckmotion::{DeckMotion, DeckSample};
use touchdown_sim::config::Setup;
use touchdown_sim::{Inputs, Simulation};

/// STANAG 4154's deck-motion limits used as reference lines: roll (deg), pitch (deg), heave
/// velocity (m/s).
pub const STANAG_ROLL_DEG: f64 = 2.5;
pub const STANAG_PITCH_DEG: f64 = 1.5;
pub const STANAG_HEAVE_VEL: f64 = 1.0;

/// One sea of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct SeaCase {
    /// Label, e.g. `SS4 head`.
    pub name: String,
    /// Significant wave height, m.
    pub hs: f64,
    /// Peak period, s.
    pub tp: f64,
    /// Mean wave direction relative to the bow (towards which the waves travel), deg.
    pub heading: f64,
}

impl SeaCase {
    /// The worked study's seas: sea states 4 and 5 (NATO: Hs 1.88 m, Tp 8.8 s; Hs 3.25 m, Tp 9.7 s),
    /// head (180 deg) and beam (90 deg) seas.
    pub fn worked() -> Vec<SeaCase> {
        let mut v = Vec::new();
        for (ss, hs, tp) in [(4, 1.88, 8.8), (5, 3.25, 9.7)] {
            for (h, name) in [(180.0, "head"), (90.0, "beam")] {
                v.push(SeaCase { name: format!("SS{ss} {name}"), hs, tp, heading: h });
            }
        }
        v
    }
}

/// Options of `touchdown deck-study`.
#[derive(Clone, Debug, PartialEq)]
pub struct DeckStudyOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// The seas.
    pub seas: Vec<SeaCase>,
    /// Landings per sea.
    pub phases: usize,
    /// Motion time of the first touchdown, s (after the deck motion's start ramp).
    pub t_first: f64,
    /// Motion time between touchdowns, s.
    pub spacing: f64,
    /// Simulated time of each landing, s.
    pub t_land: f64,
    /// Communication step (deck input update and load window), s.
    pub dt: f64,
    /// Parallel jobs.
    pub jobs: usize,
    /// The vehicle (case, modes, --set).
    pub model: ModelSpec,
    /// deckmotion parameters `NAME=VALUE` (crates/deckmotion/variables.toml), applied before each
    /// sea's Hs, Tp and heading.
    pub deck_sets: Vec<String>,
}

impl Default for DeckStudyOptions {
    fn default() -> Self {
        DeckStudyOptions {
            out_dir: PathBuf::from("out/deck"),
            seas: SeaCase::worked(),
            phases: 24,
            t_first: 60.0,
            spacing: 7.3,
            t_land: 3.0,
            dt: 5e-3,
            jobs: 1,
            model: ModelSpec { case: 1, modes: Some(0), sets: Vec::new(), vehicle: None },
            deck_sets: Vec::new(),
        }
    }
}

/// How a landing ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// On its legs, no spring bottomed, no cabin contact.
    Landed,
    /// A spring reached its bottoming stop.
    Bottomed,
    /// The cabin touched the deck.
    CabinContact,
    /// The stability margin became negative.
    TippedOver,
    /// The simulation failed.
    Failed,
}

impl Outcome {
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Landed => "landed",
            Outcome::Bottomed => "bottomed",
            Outcome::CabinContact => "cabin contact",
            Outcome::TippedOver => "tipped over",
            Outcome::Failed => "failed",
        }
    }
}

/// One landing.
#[derive(Clone, Debug, PartialEq)]
pub struct Landing {
    /// Index of the sea.
    pub sea: usize,
    /// Motion time of the touchdown, s.
    pub t0: f64,
    /// Deck at touchdown: heave velocity (m/s, up positive), roll and pitch (deg).
    pub deck_vz: f64,
    pub deck_roll_deg: f64,
    pub deck_pitch_deg: f64,
    /// Vertical velocity of the vehicle relative to the deck point at touchdown, m/s (negative:
    /// closing).
    pub rel_vz: f64,
    /// Largest 5 ms (one communication step) mean contact force of any leg, N.
    pub peak_leg_load: f64,
    /// Largest 5 ms mean total contact force, N.
    pub peak_total_load: f64,
    /// Smallest stability margin over the landing, m.
    pub min_margin: f64,
    /// Legs in contact at the end.
    pub legs_in_contact: usize,
    pub outcome: Outcome,
    pub failure: Option<String>,
}

/// RMS deck motion of a sea over a 30 min record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeaStats {
    pub rms_roll_deg: f64,
    pub rms_pitch_deg: f64,
    pub rms_heave_vel: f64,
    pub rms_heave: f64,
}

/// The study's results.
#[derive(Clone, Debug)]
pub struct DeckStudyReport {
    pub landings: Vec<Landing>,
    pub stats: Vec<SeaStats>,
    pub written: Vec<PathBuf>,
    /// The markdown summary (also written to deck_study.md).
    pub summary: String,
}

/// The deck motion of `sea` with the extra settings.
pub fn sea_motion(sea: &SeaCase, deck_sets: &[String]) -> Result<DeckMotion, CmdError> {
    let mut c = DeckConfig::default();
    for s in deck_sets {
        let (n, v) = s.split_once('=').ok_or_else(|| usage(format!("--deck-set {s}: expected NAME=VALUE")))?;
        c.set_from_str(n.trim(), v.trim()).map_err(|e| usage(format!("--deck-set {s}: {e}")))?;
    }
    for (n, v) in [("sea.Hs", sea.hs), ("sea.Tp", sea.tp), ("sea.heading", sea.heading)] {
        c.set_from_str(n, &v.to_string()).map_err(|e| usage(format!("sea {}: {e}", sea.name)))?;
    }
    let p = c.resolve(Path::new(".")).map_err(|e| usage(format!("sea {}: {e}", sea.name)))?;
    DeckMotion::new(&p).map_err(|e| usage(format!("sea {}: {e}", sea.name)))
}

/// The inputs `base` with the deck pose and twist of `s`.
pub fn deck_inputs(base: &Inputs, s: &DeckSample) -> Inputs {
    Inputs { deck_pos: s.pos, deck_rpy: s.rpy, deck_vel: s.vel, deck_omega: s.omega, ..*base }
}

/// One landing at motion time `t0`: the deck inputs set from `motion` at the start of every step.
pub fn land(setup: &Setup, base: &Inputs, motion: &DeckMotion, sea: usize, t0: f64, t_land: f64, dt: f64) -> Landing {
    let s0 = motion.sample(t0);
    let mut l = Landing {
        sea,
        t0,
        deck_vz: s0.vel[2],
        deck_roll_deg: s0.rpy[0].to_degrees(),
        deck_pitch_deg: s0.rpy[1].to_degrees(),
        rel_vz: setup.run.init_v[2] - s0.vel[2],
        peak_leg_load: 0.0,
        peak_total_load: 0.0,
        min_margin: f64::INFINITY,
        legs_in_contact: 0,
        outcome: Outcome::Failed,
        failure: None,
    };
    let mut sim = match Simulation::with_inputs(setup, deck_inputs(base, &s0)) {
        Ok(s) => s,
        Err(e) => {
            l.failure = Some(e.to_string());
            return l;
        }
    };
    let n = (t_land / dt).round().max(1.0) as usize;
    let mut cabin = false;
    for k in 1..=n {
        if k > 1 {
            let s = motion.sample(t0 + (k - 1) as f64 * dt);
            if let Err(e) = sim.set_inputs(deck_inputs(base, &s)) {
                l.failure = Some(format!("t = {:.3} s: {e}", (k - 1) as f64 * dt));
                return l;
            }
        }
        if let Err(e) = sim.advance_to(k as f64 * dt) {
            l.failure = Some(format!("t = {:.3} s: {e}", k as f64 * dt));
            return l;
        }
        let o = sim.outputs();
        for leg in &o.legs {
            l.peak_leg_load = l.peak_leg_load.max(leg.fn_mean);
        }
        l.peak_total_load = l.peak_total_load.max(o.fn_total_mean);
        l.min_margin = l.min_margin.min(o.stability_margin);
        cabin |= o.body_contact_fn > 0.0;
    }
    let o = sim.outputs();
    l.legs_in_contact = o.legs.iter().filter(|g| g.in_contact).count();
    l.outcome = if o.tipped_over {
        Outcome::TippedOver
    } else if cabin {
        Outcome::CabinContact
    } else if o.legs.iter().any(|g| g.bottomed) {
        Outcome::Bottomed
    } else {
        Outcome::Landed
    };
    l
}

/// RMS roll, pitch, heave and heave velocity of the deck point over `[t_first, t_first + 1800 s]`
/// sampled every 0.25 s.
pub fn sea_stats(motion: &DeckMotion, t_first: f64) -> SeaStats {
    let n = 7200;
    let (mut r, mut p, mut v, mut z) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let s = motion.sample(t_first + 0.25 * i as f64);
        r += s.rpy[0].powi(2);
        p += s.rpy[1].powi(2);
        v += s.vel[2].powi(2);
        z += s.pos[2].powi(2);
    }
    let n = n as f64;
    SeaStats { rms_roll_deg: (r / n).sqrt().to_degrees(), rms_pitch_deg: (p / n).sqrt().to_degrees(), rms_heave_vel: (v / n).sqrt(), rms_heave: (z / n).sqrt() }
}

fn check(opts: &DeckStudyOptions) -> Result<(), CmdError> {
    if opts.seas.is_empty() {
        return Err(usage("deck-study: no sea given"));
    }
    if opts.phases == 0 {
        return Err(usage("--phases 0: at least one landing per sea"));
    }
    if opts.jobs == 0 {
        return Err(usage("--jobs 0: at least one job"));
    }
    for (n, v) in [("--t-first", opts.t_first), ("--spacing", opts.spacing)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(usage(format!("{n} {v}: must be a finite time >= 0 s")));
        }
    }
    if !(opts.t_land.is_finite() && opts.t_land > 0.0 && opts.t_land <= 60.0) {
        return Err(usage(format!("--t-land {}: must be in (0, 60] s", opts.t_land)));
    }
    if !(opts.dt.is_finite() && opts.dt >= 1e-4 && opts.dt <= 0.05) {
        return Err(usage(format!("--dt {}: must be in [1e-4, 0.05] s", opts.dt)));
    }
    Ok(())
}

/// Run the study and write its files.
pub fn deck_study(opts: &DeckStudyOptions) -> Result<DeckStudyReport, CmdError> {
    check(opts)?;
    let setup = build_setup(&opts.model)?;
    let base = build_inputs(&opts.model)?;
    let motions: Vec<DeckMotion> = opts.seas.iter().map(|s| sea_motion(s, &opts.deck_sets)).collect::<Result<_, _>>()?;
    let plan: Vec<(usize, f64)> = (0..opts.seas.len()).flat_map(|s| (0..opts.phases).map(move |k| (s, opts.t_first + k as f64 * opts.spacing))).collect();
    let landings = map_parallel(opts.jobs, &plan, |_, &(s, t0)| land(&setup, &base, &motions[s], s, t0, opts.t_land, opts.dt));
    let stats: Vec<SeaStats> = map_parallel(opts.jobs, &motions, |_, m| sea_stats(m, opts.t_first));
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| runtime(format!("cannot create {}: {e}", opts.out_dir.display())))?;
    let mut written = Vec::new();
    let csv = opts.out_dir.join("deck_study.csv");
    std::fs::write(&csv, landings_csv(&opts.seas, &landings)).map_err(|e| runtime(format!("cannot write {}: {e}", csv.display())))?;
    written.push(csv);
    for (stem, fig) in figures(&opts.seas, &landings) {
        for (ext, svg) in [("svg", true), ("png", false)] {
            let p = opts.out_dir.join(format!("{stem}.{ext}"));
            if svg { write_svg(&fig, &p) } else { write_png(&fig, &p) }.map_err(|e| runtime(e.to_string()))?;
            written.push(p);
        }
    }
    let summary = summary_md(opts, &setup, &landings, &stats);
    let md = opts.out_dir.join("deck_study.md");
    std::fs::write(&md, &summary).map_err(|e| runtime(format!("cannot write {}: {e}", md.display())))?;
    written.push(md);
    let failed: Vec<String> =
        landings.iter().filter_map(|l| l.failure.as_ref().map(|f| format!("{} t0 = {:.1} s: {f}", opts.seas[l.sea].name, l.t0))).collect();
    if !failed.is_empty() {
        return Err(runtime(format!("{} of {} landings failed (results written): {}", failed.len(), landings.len(), failed.join("; "))));
    }
    Ok(DeckStudyReport { landings, stats, written, summary })
}

/// deck_study.csv: one row per landing.
pub fn landings_csv(seas: &[SeaCase], ls: &[Landing]) -> String {
    let mut s = String::from("sea,Hs_m,Tp_s,heading_deg,t0_s,deck_vz_m_s,deck_roll_deg,deck_pitch_deg,rel_vz_m_s,peak_leg_load_5ms_N,peak_total_load_5ms_N,min_stability_margin_m,legs_in_contact_end,outcome\n");
    for l in ls {
        let sea = &seas[l.sea];
        let _ = writeln!(
            s,
            "{},{},{},{},{:.3},{:.5},{:.5},{:.5},{:.5},{:.1},{:.1},{:.5},{},{}",
            sea.name,
            sea.hs,
            sea.tp,
            sea.heading,
            l.t0,
            l.deck_vz,
            l.deck_roll_deg,
            l.deck_pitch_deg,
            l.rel_vz,
            l.peak_leg_load,
            l.peak_total_load,
            l.min_margin,
            l.legs_in_contact,
            l.outcome.label()
        );
    }
    s
}

/// A series owning its data (markers or a line).
fn owned(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, markers: bool) -> Series<'static> {
    Series { label: label.into(), x: Cow::Owned(x), y: Cow::Owned(y), markers }
}

/// Two vertical lines at `-x` and `x` from `lo` to `hi` (one legend entry: a NaN breaks the line).
fn vlines(label: &str, x: f64, lo: f64, hi: f64) -> Series<'static> {
    owned(label, vec![-x, -x, f64::NAN, x, x], vec![lo, hi, f64::NAN, lo, hi], false)
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if lo > hi {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

/// The study's figures: peak 5 ms leg load against the deck's heave velocity at touchdown; the
/// minimum stability margin against the deck's roll at touchdown; the outcome over heave
/// velocity and roll; STANAG 4154's limits as reference lines.
pub fn figures(seas: &[SeaCase], ls: &[Landing]) -> Vec<(String, Figure<'static>)> {
    let ok: Vec<&Landing> = ls.iter().filter(|l| l.failure.is_none()).collect();
    let per_sea = |f: &dyn Fn(&Landing) -> (f64, f64)| -> Vec<(String, Vec<f64>, Vec<f64>)> {
        seas.iter()
            .enumerate()
            .map(|(i, s)| {
                let pts: Vec<(f64, f64)> = ok.iter().filter(|l| l.sea == i).map(|l| f(l)).collect();
                (s.name.clone(), pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect())
            })
            .collect()
    };
    let mut out = Vec::new();
    // 1. peak leg load vs heave velocity
    let data = per_sea(&|l| (l.deck_vz, l.peak_leg_load * 1e-3));
    let (lo, hi) = range(ok.iter().map(|l| l.peak_leg_load * 1e-3));
    let mut p = Panel::new("peak 5 ms leg load (kN)").legend(Legend::UpperLeft);
    for (n, x, y) in data {
        p = p.with(owned(n, x, y, true));
    }
    p = p.with(vlines("STANAG 4154 heave velocity +-1.0 m/s", STANAG_HEAVE_VEL, lo, hi));
    out.push((
        "deck_load_vs_heave_velocity".to_string(),
        Figure::new("Peak 5 ms leg load against the deck heave velocity", "deck heave velocity at touchdown (m/s, up positive)").panel(p),
    ));
    // 2. min stability margin vs roll
    let data = per_sea(&|l| (l.deck_roll_deg, l.min_margin));
    let (lo, hi) = range(ok.iter().map(|l| l.min_margin));
    let mut p = Panel::new("minimum stability margin (m)").legend(Legend::LowerLeft);
    for (n, x, y) in data {
        p = p.with(owned(n, x, y, true));
    }
    p = p.with(vlines("STANAG 4154 roll +-2.5 deg", STANAG_ROLL_DEG, lo, hi));
    out.push(("deck_margin_vs_roll".to_string(), Figure::new("Minimum stability margin against the deck roll", "deck roll at touchdown (deg)").panel(p)));
    // 3. outcome over heave velocity and roll
    let mut p = Panel::new("deck roll at touchdown (deg)").legend(Legend::UpperLeft);
    for o in [Outcome::Landed, Outcome::Bottomed, Outcome::CabinContact, Outcome::TippedOver] {
        let pts: Vec<(f64, f64)> = ok.iter().filter(|l| l.outcome == o).map(|l| (l.deck_vz, l.deck_roll_deg)).collect();
        if pts.is_empty() {
            continue;
        }
        let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        p = p.with(owned(format!("{} ({})", o.label(), pts.len()), x, y, true));
    }
    let v = STANAG_HEAVE_VEL;
    let r = STANAG_ROLL_DEG;
    p = p.with(owned("STANAG 4154 limits (heave velocity 1.0 m/s, roll 2.5 deg)", vec![-v, v, v, -v, -v], vec![-r, -r, r, r, -r], false));
    out.push((
        "deck_outcome".to_string(),
        Figure::new("Outcome against the deck's heave velocity and roll", "deck heave velocity at touchdown (m/s, up positive)").panel(p),
    ));
    out
}

/// deck_study.md: the seas, their RMS motion against STANAG 4154, and the landings' statistics.
pub fn summary_md(opts: &DeckStudyOptions, setup: &Setup, ls: &[Landing], stats: &[SeaStats]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Deck-landing study\n");
    let _ = writeln!(
        s,
        "Vehicle: case {} ({}), initial vz {} m/s in G. {} landings per sea at motion times {} + k x {} s, {} s each, deck inputs every {} s.\n",
        setup.run.case,
        super::model_label(setup.run.modes),
        setup.run.init_v[2],
        opts.phases,
        opts.t_first,
        opts.spacing,
        opts.t_land,
        opts.dt
    );
    let _ = writeln!(
        s,
        "| sea | Hs (m) | Tp (s) | heading (deg) | RMS roll (deg) | RMS pitch (deg) | RMS heave (m) | RMS heave velocity (m/s) | within STANAG 4154 (RMS) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (i, sea) in opts.seas.iter().enumerate() {
        let st = &stats[i];
        let within = st.rms_roll_deg <= STANAG_ROLL_DEG && st.rms_pitch_deg <= STANAG_PITCH_DEG && st.rms_heave_vel <= STANAG_HEAVE_VEL;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.2} | {:.2} | {:.3} | {:.3} | {} |",
            sea.name,
            sea.hs,
            sea.tp,
            sea.heading,
            st.rms_roll_deg,
            st.rms_pitch_deg,
            st.rms_heave,
            st.rms_heave_vel,
            if within { "yes" } else { "no" }
        );
    }
    let _ = writeln!(s, "\n| sea | landings | landed | bottomed | cabin contact | tipped over | failed | peak leg load max (kN) | peak leg load min (kN) | min stability margin (m) | touchdowns beyond a STANAG limit |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (i, sea) in opts.seas.iter().enumerate() {
        let v: Vec<&Landing> = ls.iter().filter(|l| l.sea == i).collect();
        let count = |o: Outcome| v.iter().filter(|l| l.outcome == o).count();
        let ok: Vec<&&Landing> = v.iter().filter(|l| l.failure.is_none()).collect();
        let (pmin, pmax) = range(ok.iter().map(|l| l.peak_leg_load * 1e-3));
        let (mmin, _) = range(ok.iter().map(|l| l.min_margin));
        let beyond = ok
            .iter()
            .filter(|l| l.deck_roll_deg.abs() > STANAG_ROLL_DEG || l.deck_pitch_deg.abs() > STANAG_PITCH_DEG || l.deck_vz.abs() > STANAG_HEAVE_VEL)
            .count();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.3} | {} |",
            sea.name,
            v.len(),
            count(Outcome::Landed),
            count(Outcome::Bottomed),
            count(Outcome::CabinContact),
            count(Outcome::TippedOver),
            count(Outcome::Failed),
            pmax,
            pmin,
            mmin,
            beyond
        );
    }
    s
}
