//! `touchdown envelope PLAN.toml --out-dir DIR [--jobs N]`: the landing-stability envelope —
//! many landings from a plan (grid, Monte Carlo, Latin hypercube, or a boundary search by
//! bisection), each classified, written to one table, summarised and drawn (docs/envelope.md).
//!
//! The design is sampled up front (the row index identifies the landing), so the table does not
//! depend on `--jobs`; rows are appended as landings finish and the table is rewritten in index
//! order at the end; a rerun reads the table and skips the landings already in it.
use std::collections::BTreeMap;
use std::fs::OpenOptions;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::{runtime, usage, CmdError};
use crate::parallel::map_parallel;
use crate::progress::progress_bar;
use touchdown_model::vehicle::Vehicle;

pub mod landing;
pub mod names;
pub mod plan;
mod plots;
pub mod report;
pub mod table;

use landing::{landing_setup, run_landing, Metrics, Record};
use plan::{Checked, Kind, Plan};
use table::{csv_line, header, read_rows, row_fields, write_sorted, Landing, Rows};

/// How a landing ended, in order of precedence (the first that applies).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Outcome {
    /// Upright, within the limits.
    Stable,
    /// The stability margin became negative (the CoM passed over the footprint's edge).
    TippedOver,
    /// A spring reached its bottoming stop (stroke beyond s_max).
    Bottomed,
    /// A peak 5 ms leg load above `[limits] leg_load`.
    LegOverload,
    /// The CoM drifted more than `[limits] slide`.
    ExcessiveSlide,
    /// The simulation failed (or could not be built); the row's `reason` says why.
    SolverFailure,
}

impl Outcome {
    /// Every outcome, in the summary's order.
    pub const ALL: [Outcome; 6] =
        [Outcome::Stable, Outcome::TippedOver, Outcome::Bottomed, Outcome::LegOverload, Outcome::ExcessiveSlide, Outcome::SolverFailure];

    pub fn name(self) -> &'static str {
        match self {
            Outcome::Stable => "stable",
            Outcome::TippedOver => "tipped_over",
            Outcome::Bottomed => "bottomed",
            Outcome::LegOverload => "leg_overload",
            Outcome::ExcessiveSlide => "excessive_slide",
            Outcome::SolverFailure => "solver_failure",
        }
    }

    pub fn from_name(s: &str) -> Option<Outcome> {
        Outcome::ALL.into_iter().find(|o| o.name() == s)
    }

    /// `[boundary] failure`: `any` (None: every outcome but stable fails) or one outcome.
    pub fn failure_filter(s: &str) -> Result<Option<Outcome>, String> {
        if s == "any" {
            return Ok(None);
        }
        match Outcome::from_name(s) {
            Some(Outcome::Stable) | None => {
                Err(format!("[boundary] failure = `{s}`: expected `any` or one of tipped_over, bottomed, leg_overload, excessive_slide, solver_failure"))
            }
            Some(o) => Ok(Some(o)),
        }
    }

    /// Classify a landing's metrics. Returns the outcome and the overload and slide flags.
    pub fn classify(m: &Metrics, limits: &plan::LimitsSection) -> (Outcome, bool, bool) {
        let overload = limits.leg_load.is_some_and(|l| m.max_leg_load() > l);
        let slide = limits.slide.is_some_and(|l| m.drift > l);
        let o = if m.failure.is_some() {
            Outcome::SolverFailure
        } else if m.tipped || m.min_margin < 0.0 {
            Outcome::TippedOver
        } else if m.bottomed {
            Outcome::Bottomed
        } else if overload {
            Outcome::LegOverload
        } else if slide {
            Outcome::ExcessiveSlide
        } else {
            Outcome::Stable
        };
        (o, overload, slide)
    }
}

/// Options of `touchdown envelope`.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeOptions {
    /// The plan file.
    pub plan: PathBuf,
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Worker threads, each running its own simulations.
    pub jobs: usize,
    /// No progress bar.
    pub quiet: bool,
    /// Discard an existing table in the output folder instead of resuming it.
    pub restart: bool,
    /// Run at most this many new landings, then stop (the table stays resumable); for tests and
    /// for spreading a study over several sessions.
    pub limit: Option<usize>,
}

/// A plan loaded and checked, with its base vehicle and design.
pub struct Study {
    pub c: Checked,
    pub base: Vehicle,
    /// The design rows (for a boundary plan: the grid points of the other variables).
    pub design: Vec<Vec<f64>>,
}

impl Study {
    /// Load and check a plan file (every problem a usage error naming the plan, key or value).
    pub fn load(path: &Path) -> Result<Study, CmdError> {
        let text = std::fs::read_to_string(path).map_err(|e| usage(format!("cannot read plan `{}`: {e}", path.display())))?;
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
        let plan = Plan::from_toml_str(&text, path).map_err(usage)?;
        let c = plan.check(&dir).map_err(|e| usage(format!("plan `{}`: {e}", path.display())))?;
        let base = if c.plan.model.vehicle.is_empty() {
            Vehicle::reference()
        } else {
            let p = dir.join(&c.plan.model.vehicle);
            Vehicle::from_file(&p).map_err(|e| usage(format!("plan `{}`: [model] vehicle `{}`: {e}", path.display(), p.display())))?
        };
        let design = plan::design(&c).map_err(|e| usage(format!("plan `{}`: {e}", path.display())))?;
        // The fixed part, and the first landing, must set up: a bad name or type is the plan's
        // fault, not a landing's.
        landing_setup(&c, &base, &[]).map_err(|e| usage(format!("plan `{}`: {e}", path.display())))?;
        if let Some(first) = design.first() {
            let vals: Vec<(usize, f64)> = first.iter().copied().enumerate().collect();
            landing_setup(&c, &base, &vals).map_err(|e| usage(format!("plan `{}`: the first landing: {e}", path.display())))?;
        }
        Ok(Study { c, base, design })
    }

    /// Landings per boundary point: the two ends, then the bisections down to `tol`.
    pub fn boundary_iterations(&self) -> u64 {
        match &self.c.plan.boundary {
            Some(b) => 2 + ((b.hi - b.lo) / b.tol).log2().ceil().max(0.0) as u64,
            None => 1,
        }
    }

    /// Simulate one landing with these values (in variable order) and return its row fields.
    pub fn run_one(&self, index: u64, boundary: Option<(u64, u64)>, values: &[f64], rec: &mut Record) -> (Vec<String>, Outcome) {
        let vals: Vec<(usize, f64)> = values.iter().copied().enumerate().collect();
        let m = match landing_setup(&self.c, &self.base, &vals) {
            Ok(ls) => run_landing(&ls, &self.c.plan.run, rec),
            Err(e) => Metrics::failed(format!("could not set up the landing: {e}")),
        };
        let (o, overload, slide) = Outcome::classify(&m, &self.c.plan.limits);
        (row_fields(index, boundary, values, o, &m, overload, slide), o)
    }
}

/// The table file of an output folder.
pub fn table_path(dir: &Path) -> PathBuf {
    dir.join("landings.csv")
}

/// Appends rows to the table as landings finish.
struct Appender {
    file: Mutex<std::fs::File>,
    rows: Mutex<Rows>,
    error: Mutex<Option<String>>,
}

impl Appender {
    fn add(&self, fields: Vec<String>) {
        let line = csv_line(&fields);
        let index: u64 = fields[0].parse().unwrap_or(0);
        {
            let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
            if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()) {
                self.error.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(format!("appending to the table: {e}"));
            }
        }
        self.rows.lock().unwrap_or_else(|p| p.into_inner()).insert(index, fields);
    }
}

/// Open the table for appending: check the plan against the folder's, read the rows done, cut a
/// half-written last line.
fn open_table(study: &Study, opts: &EnvelopeOptions) -> Result<(Appender, usize), CmdError> {
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir).map_err(|e| usage(format!("cannot create output folder `{}`: {e}", dir.display())))?;
    let path = table_path(dir);
    let key_path = dir.join("plan.key.json");
    let key = study.c.plan.table_key();
    let header = header(&study.c);
    if opts.restart {
        let _ = std::fs::remove_file(&path);
    }
    let (rows, good_len) = if path.exists() {
        match std::fs::read_to_string(&key_path) {
            Ok(k) if k == key => {}
            Ok(_) => {
                return Err(usage(format!(
                    "`{}` holds the table of another plan (its {} differs from this plan's): use another --out-dir, or --restart to discard that table",
                    dir.display(),
                    key_path.display()
                )))
            }
            Err(_) => {
                return Err(usage(format!(
                    "`{}` exists but `{}` does not: not a table this command wrote (use --restart to replace it)",
                    path.display(),
                    key_path.display()
                )))
            }
        }
        read_rows(&path, &header).map_err(usage)?
    } else {
        (Rows::new(), 0)
    };
    std::fs::write(&key_path, &key).map_err(|e| runtime(format!("writing `{}`: {e}", key_path.display())))?;
    let mut file = OpenOptions::new().create(true).append(true).open(&path).map_err(|e| usage(format!("cannot open `{}`: {e}", path.display())))?;
    let len = file.metadata().map(|m| m.len() as usize).unwrap_or(0);
    if len > good_len || good_len == 0 {
        // Drop a half-written last line (or start a new file with the header).
        file.set_len(good_len as u64).map_err(|e| runtime(format!("truncating `{}`: {e}", path.display())))?;
        if good_len == 0 {
            file.write_all(csv_line(&header).as_bytes()).map_err(|e| runtime(format!("writing `{}`: {e}", path.display())))?;
        }
    }
    let done = rows.len();
    Ok((Appender { file: Mutex::new(file), rows: Mutex::new(rows), error: Mutex::new(None) }, done))
}

/// What a run did (for the final report).
#[derive(Debug)]
pub struct EnvelopeReport {
    /// Landings in the table at the end.
    pub landings: usize,
    /// Landings simulated by this run.
    pub ran: usize,
    /// Wall time of the simulations of this run, s.
    pub wall: f64,
    /// Whether every landing of the plan is in the table.
    pub complete: bool,
    /// The summary's headline and the files written.
    pub text: String,
}

/// `touchdown envelope`.
pub fn envelope(opts: &EnvelopeOptions) -> Result<EnvelopeReport, CmdError> {
    if opts.jobs == 0 {
        return Err(usage("--jobs 0: need at least 1"));
    }
    let study = Study::load(&opts.plan)?;
    let (app, done_before) = open_table(&study, opts)?;
    let start = Instant::now();
    let ran = AtomicUsize::new(0);
    let budget = opts.limit.unwrap_or(usize::MAX);
    let complete = if study.c.kind == Kind::Boundary {
        let per = study.boundary_iterations();
        let total = study.design.len() as u64 * per;
        let bar = progress_bar(total, opts.quiet);
        let points: Vec<usize> = (0..study.design.len()).collect();
        let finished = map_parallel(opts.jobs, &points, |_, &p| {
            let mut rec = Record::default();
            let r = bisect(&study, &app, p as u64, &ran, budget, &mut rec, &bar);
            bar.inc(per.saturating_sub(r.1));
            r.0
        });
        bar.finish_and_clear();
        finished.iter().all(|&f| f)
    } else {
        let pending: Vec<usize> = {
            let rows = app.rows.lock().unwrap_or_else(|p| p.into_inner());
            (0..study.design.len()).filter(|i| !rows.contains_key(&(*i as u64))).collect()
        };
        let todo = &pending[..pending.len().min(budget)];
        let bar = progress_bar(study.design.len() as u64, opts.quiet);
        bar.set_position(done_before as u64);
        map_parallel(opts.jobs, todo, |_, &i| {
            thread_local!(static REC: std::cell::RefCell<Record> = std::cell::RefCell::new(Record::default()));
            let (fields, _) = REC.with(|r| study.run_one(i as u64, None, &study.design[i], &mut r.borrow_mut()));
            app.add(fields);
            ran.fetch_add(1, Ordering::Relaxed);
            bar.inc(1);
        });
        bar.finish_and_clear();
        todo.len() == pending.len()
    };
    let wall = start.elapsed().as_secs_f64();
    if let Some(e) = app.error.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(runtime(e));
    }
    let rows = app.rows.into_inner().unwrap_or_else(|p| p.into_inner());
    let path = table_path(&opts.out_dir);
    if complete {
        write_sorted(&path, &header(&study.c), &rows).map_err(runtime)?;
    }
    let landings: Vec<Landing> =
        rows.values().map(|f| Landing::parse(&study.c, f)).collect::<Result<_, _>>().map_err(|e| runtime(format!("{}: {e}", path.display())))?;
    let ran = ran.into_inner();
    let mut text = format!(
        "touchdown envelope: {} landing(s) in the table ({} simulated now in {:.1} s{}, --jobs {})",
        landings.len(),
        ran,
        wall,
        if ran > 0 { format!(", {:.1} landings/s", ran as f64 / wall.max(1e-9)) } else { String::new() },
        opts.jobs
    );
    if !complete {
        text.push_str(&format!("; stopped after --limit {budget}: run again to continue"));
        return Ok(EnvelopeReport { landings: landings.len(), ran, wall, complete, text });
    }
    let summary = report::Summary::new(&study, &landings);
    let files = report::write(&study, &summary, &landings, &opts.out_dir).map_err(runtime)?;
    let fig_files = plots::draw_all(&study, &summary, &landings, &opts.out_dir);
    text.push('\n');
    text.push_str(&summary.headline());
    text.push_str(&format!("\nwrote {} and {}", path.display(), files.join(", ")));
    match fig_files {
        Ok(f) if !f.is_empty() => text.push_str(&format!("\nfigures: {}", f.join(", "))),
        Ok(_) => {}
        Err(e) => return Err(runtime(format!("{text}\nfigures: {e}"))),
    }
    Ok(EnvelopeReport { landings: landings.len(), ran, wall, complete, text })
}

/// Whether a boundary landing counts as failed.
fn fails(o: Outcome, filter: Option<Outcome>) -> bool {
    match filter {
        None => o != Outcome::Stable,
        Some(f) => o == f,
    }
}

/// The outcome filed in a row's fields.
fn outcome_of(c: &Checked, f: &[String]) -> Outcome {
    let off = 3 + c.vars.len();
    Outcome::from_name(&f[off]).unwrap_or(Outcome::SolverFailure)
}

/// Bisect the boundary at grid point `p`: the ends first, then the midpoint of the bracket until
/// it is narrower than `tol`. Landings already in the table are read, not simulated (the sequence
/// is deterministic, so a resumed search takes the same path). Returns (finished, landings used).
fn bisect(study: &Study, app: &Appender, p: u64, ran: &AtomicUsize, budget: usize, rec: &mut Record, bar: &indicatif::ProgressBar) -> (bool, u64) {
    let c = &study.c;
    let Some(b) = c.plan.boundary.as_ref() else { return (true, 0) };
    let filter = Outcome::failure_filter(&b.failure).unwrap_or(None);
    let per = study.boundary_iterations();
    let mut eval = |iter: u64, x: f64| -> Option<Outcome> {
        let index = p * per + iter;
        if let Some(f) = app.rows.lock().unwrap_or_else(|p| p.into_inner()).get(&index) {
            return Some(outcome_of(c, f));
        }
        if ran.fetch_add(1, Ordering::Relaxed) >= budget {
            ran.fetch_sub(1, Ordering::Relaxed);
            return None;
        }
        let mut values = study.design[p as usize].clone();
        values.push(x);
        let (fields, o) = study.run_one(index, Some((p, iter)), &values, rec);
        app.add(fields);
        bar.inc(1);
        Some(o)
    };
    let Some(lo) = eval(0, b.lo) else { return (false, 0) };
    let Some(hi) = eval(1, b.hi) else { return (false, 1) };
    let (fl, fh) = (fails(lo, filter), fails(hi, filter));
    if fl == fh {
        return (true, 2);
    }
    let (mut a, mut z) = (b.lo, b.hi);
    let mut iter = 2;
    while z - a > b.tol && iter < per {
        let m = 0.5 * (a + z);
        let Some(o) = eval(iter, m) else { return (false, iter) };
        if fails(o, filter) == fl {
            a = m;
        } else {
            z = m;
        }
        iter += 1;
    }
    (true, iter)
}

/// The boundary found at each point, from the table's rows: `(point, values of the other
/// variables, last value on the `lo` side, first value on the `hi` side)`; the two are equal to
/// the ends when the outcome did not change over the interval (then `bracketed` is false).
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryPoint {
    pub point: u64,
    pub others: Vec<f64>,
    pub lo_side: f64,
    pub hi_side: f64,
    /// Outcomes at the two ends.
    pub lo_outcome: Outcome,
    pub hi_outcome: Outcome,
    pub bracketed: bool,
    pub landings: usize,
}

impl BoundaryPoint {
    /// The boundary estimate: the middle of the final bracket.
    pub fn value(&self) -> f64 {
        0.5 * (self.lo_side + self.hi_side)
    }
}

/// Reconstruct each point's final bracket from its landings.
pub fn boundary_points(study: &Study, landings: &[Landing]) -> Vec<BoundaryPoint> {
    let c = &study.c;
    let Some(b) = c.plan.boundary.as_ref() else { return Vec::new() };
    let filter = Outcome::failure_filter(&b.failure).unwrap_or(None);
    let nv = c.vars.len();
    let mut by_point: BTreeMap<u64, Vec<&Landing>> = BTreeMap::new();
    for l in landings {
        if let Some(p) = l.point {
            by_point.entry(p).or_default().push(l);
        }
    }
    let mut out = Vec::new();
    for (p, mut ls) in by_point {
        ls.sort_by_key(|l| l.iteration);
        let (Some(lo), Some(hi)) = (ls.iter().find(|l| l.iteration == Some(0)), ls.iter().find(|l| l.iteration == Some(1))) else { continue };
        let fl = fails(lo.outcome, filter);
        let (mut a, mut z) = (b.lo, b.hi);
        for l in ls.iter().filter(|l| l.iteration.unwrap_or(0) >= 2) {
            let x = l.values[nv - 1];
            if fails(l.outcome, filter) == fl {
                a = x;
            } else {
                z = x;
            }
        }
        out.push(BoundaryPoint {
            point: p,
            others: lo.values[..nv - 1].to_vec(),
            lo_side: a,
            hi_side: z,
            lo_outcome: lo.outcome,
            hi_outcome: hi.outcome,
            bracketed: fl != fails(hi.outcome, filter),
            landings: ls.len(),
        });
    }
    out
}
