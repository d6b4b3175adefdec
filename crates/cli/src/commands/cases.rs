//! `touchdown cases`: the paper's six cases and the mode study — planned, run (on `--jobs`
//! threads), summarised in `summary.md`, and drawn as the paper's figures from a catalogue.
use super::*;
use crate::figures::{self, Lateral, Vertical};
use crate::parallel::map_parallel;
use crate::plot::{write_png, write_svg, Figure};
use touchdown_model::cases::PAPER_CASES;

/// Options of `touchdown cases`.
#[derive(Clone, Debug, PartialEq)]
pub struct CasesOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Mode count for every case (`None`: each case's own).
    pub modes: Option<i32>,
    /// End time, s.
    pub t_end: f64,
    /// Output interval, s.
    pub dt: f64,
    /// No progress bar and no per-case lines.
    pub quiet: bool,
    /// Runs in parallel (each on its own thread with its own simulation; results do not depend
    /// on it).
    pub jobs: usize,
    /// Extra `NAME=VALUE` overrides applied to every case.
    pub sets: Vec<String>,
    /// Base vehicle file.
    pub vehicle: Option<PathBuf>,
    /// Land the integrator on every output time (`--exact-grid`, see [`simulate_paced`]).
    pub exact_grid: bool,
}

/// One run of the plan: a paper case with its own (or the given) mode count, or a mode-study run
/// of case 2.
struct Planned {
    setup: Setup,
    /// The inputs in force from t = 0 (`--set` of input names).
    inputs: Inputs,
    /// File stem of its CSV.
    stem: String,
    /// A mode-study run (case 2 at another N).
    study: bool,
    /// Whether the mode count was chosen (for the `--modes 0` hint of a failed build).
    modes_given: bool,
}

/// The six cases in order, then the mode study of case 2 (paper Fig. 9: N = 1, 3 and 10 — the
/// converged reference of the Craig-Bampton basis — beside case 2's own N = 5 and the rigid case
/// 1), only when each case runs its own model (no `--modes`).
/// Every setup is validated before anything runs.
fn plan(opts: &CasesOptions) -> Result<Vec<Planned>, CmdError> {
    let spec = |case, modes| ModelSpec { case, modes, sets: opts.sets.clone(), vehicle: opts.vehicle.clone() };
    let inputs = build_inputs(&spec(0, None))?;
    let mut plan = Vec::new();
    for c in &PAPER_CASES {
        let setup = build_setup(&spec(c.number, opts.modes))?;
        plan.push(Planned { stem: format!("case{}", c.number), setup, inputs, study: false, modes_given: opts.modes.is_some() });
    }
    if opts.modes.is_none() {
        for n in [1, 3, 10] {
            plan.push(Planned { setup: build_setup(&spec(2, Some(n)))?, inputs, stem: format!("case2_modes{n}"), study: true, modes_given: true });
        }
    }
    Ok(plan)
}

/// One finished item of the plan: its record, or why it could not run.
struct CaseRun {
    case: i32,
    modes: i32,
    study: bool,
    result: Result<RunRecord, String>,
}

impl CaseRun {
    /// (status, internal steps, wall time) cells of the summary's run table.
    fn status_cells(&self) -> (String, String, String) {
        match &self.result {
            Ok(r) => (
                match &r.failure {
                    None => "ran".to_string(),
                    Some(_) => format!("failed at t = {} s", r.t_last()),
                },
                r.stats.steps.to_string(),
                format!("{:.2}", r.wall.as_secs_f64()),
            ),
            Err(_) => ("could not run".to_string(), "-".into(), "-".into()),
        }
    }
    /// The record of a run that completed.
    fn done(&self) -> Option<&RunRecord> {
        match &self.result {
            Ok(r) if r.failure.is_none() => Some(r),
            _ => None,
        }
    }
    /// Why the run did not complete, if it did not.
    fn failure(&self) -> Option<String> {
        match &self.result {
            Ok(r) => r.failure.as_ref().map(|f| format!("case {}: integration failed (samples up to t = {} s written): {f}", self.case, r.t_last())),
            Err(m) => Some(format!("case {}: could not run: {m}", self.case)),
        }
    }
}

/// Run one planned item, write `<stem>.csv`, print its line.
fn run_one(p: &Planned, opts: &CasesOptions, n_times: usize, bar: &indicatif::ProgressBar) -> Result<(CaseRun, PathBuf), CmdError> {
    let case = p.setup.run.case;
    if !opts.quiet && opts.jobs <= 1 {
        bar.set_message(format!("case {case}, {}", model_label(p.setup.run.modes)));
    }
    let mut reported = 0u64;
    let result = simulate_paced(&p.setup, &p.inputs, opts.t_end, opts.dt, p.modes_given, opts.exact_grid, &mut || {
        reported += 1;
        bar.inc(1)
    });
    // A failed run stops early: count its remaining samples as done.
    bar.inc((n_times as u64).saturating_sub(reported));
    let path = opts.out_dir.join(format!("{}.csv", p.stem));
    let result = match result {
        Ok(r) => {
            let w = create(&path).map_err(|e| runtime(e.message()))?;
            write_table(&r.table, Format::Csv, w, &path)?;
            Ok(r)
        }
        Err(e) => Err(e.message().to_string()),
    };
    if !opts.quiet {
        let line = match &result {
            Ok(r) => match &r.failure {
                None => format!("case {case}, {}: {}", model_label(r.modes), r.summary_line()),
                Some(f) => format!("case {case}: FAILED at t = {}: {f}", r.t_last()),
            },
            Err(m) => format!("case {case}: could not run: {m}"),
        };
        bar.suspend(|| eprintln!("{line}"));
    }
    Ok((CaseRun { case, modes: p.setup.run.modes, study: p.study, result }, path))
}

/// The completed runs, for the figures: a case's own run by number, and the mode-study set.
struct Runs<'a> {
    done: Vec<(&'a CaseRun, &'a RunRecord)>,
}

impl<'a> Runs<'a> {
    /// The completed run of case `n` (its own mode count, not a study run).
    fn case(&self, n: i32) -> Option<(&'a CaseRun, &'a RunRecord)> {
        self.done.iter().find(|(c, _)| c.case == n && !c.study).copied()
    }
}

/// What a figure group needs besides the runs.
struct Ctx {
    t_end: f64,
    /// Leg-load window, s.
    window: f64,
}

fn label(c: &CaseRun, extra: &str) -> String {
    format!("case {}{extra}, {}", c.case, model_label(c.modes))
}

/// Figures a group draws: (file stem, figure).
type Drawn<'a> = Vec<(String, Result<Figure<'a>, CliError>)>;

/// A group of the paper's figures: drawn from the runs it needs (`None`: not available, reported
/// as `skipped` with the group's message).
struct FigureGroup {
    skipped: &'static str,
    draw: for<'a> fn(&Runs<'a>, &Ctx) -> Option<Drawn<'a>>,
}

/// The catalogue, in the order the files are written.
const FIGURES: [FigureGroup; 8] = [
    FigureGroup { skipped: "Figs. 6-8 (rigid vs flexible): need case 1 rigid and case 2 flexible", draw: rigid_vs_flexible },
    FigureGroup { skipped: "Fig. 9 (mode truncation): needs case 2 flexible at several mode counts (run `touchdown cases` without --modes)", draw: mode_study },
    FigureGroup { skipped: "Fig. 10 (1.8 vs 2.45 m/s): needs cases 2 and 3", draw: speed_comparison },
    FigureGroup { skipped: "Figs. 11-12 (lateral motion): need one of cases 4, 5, 6", draw: lateral },
    FigureGroup { skipped: "fig13_case4_contact_forces: needs case 4", draw: |r, x| contact_forces(r, x, 4, "fig13_case4_contact_forces") },
    FigureGroup { skipped: "fig14_case4_leg1_forces: needs case 4", draw: leg1_forces },
    FigureGroup { skipped: "fig15_case5_contact_forces: needs case 5", draw: |r, x| contact_forces(r, x, 5, "fig15_case5_contact_forces") },
    FigureGroup { skipped: "fig16_case6_contact_forces: needs case 6", draw: |r, x| contact_forces(r, x, 6, "fig16_case6_contact_forces") },
];

fn rigid_vs_flexible<'a>(runs: &Runs<'a>, _: &Ctx) -> Option<Drawn<'a>> {
    let ((c1, r1), (c2, r2)) = (runs.case(1)?, runs.case(2)?);
    if !(c1.modes == 0 && c2.modes > 0) {
        return None;
    }
    let (l1, l2) = (label(c1, ""), label(c2, ""));
    Some(
        [
            (Vertical::Displacement, "fig06_vertical_displacement"),
            (Vertical::Velocity, "fig07_vertical_velocity"),
            (Vertical::Acceleration, "fig08_vertical_acceleration"),
        ]
        .into_iter()
        .map(|(q, stem)| (stem.to_string(), figures::rigid_vs_flexible((&l1, &r1.table), (&l2, &r2.table), q)))
        .collect(),
    )
}

/// N = 0 (the rigid case 1), the study runs and case 2 itself; the reference is the largest N.
fn mode_study<'a>(runs: &Runs<'a>, _: &Ctx) -> Option<Drawn<'a>> {
    let mut ms: Vec<(i32, String, &'a Table)> = Vec::new();
    if let Some((c1, r1)) = runs.case(1) {
        if c1.modes == 0 {
            ms.push((0, "N = 0 (rigid)".to_string(), &r1.table));
        }
    }
    for (c, r) in &runs.done {
        if c.study || (c.case == 2 && c.modes > 0 && !ms.iter().any(|m| m.0 == c.modes)) {
            ms.push((c.modes, format!("N = {}", c.modes), &r.table));
        }
    }
    ms.sort_by_key(|m| m.0);
    if ms.iter().filter(|m| m.0 > 0).count() < 2 {
        return None;
    }
    let refs: Vec<(&str, &Table)> = ms.iter().map(|(_, l, t)| (l.as_str(), *t)).collect();
    // The figure owns copies of the labels' text through `Figure`; build it here.
    let fig = figures::mode_study(&refs, refs.len() - 1);
    Some(vec![("fig09_mode_study".to_string(), fig)])
}

fn speed_comparison<'a>(runs: &Runs<'a>, x: &Ctx) -> Option<Drawn<'a>> {
    let ((c2, r2), (c3, r3)) = (runs.case(2)?, runs.case(3)?);
    let (l2, l3) = (label(c2, ", 1.8 m/s"), label(c3, ", 2.45 m/s"));
    let fig = figures::speed_comparison(&[(&l2, &r2.table), (&l3, &r3.table)], 1, x.window, Some((0.0, x.t_end.min(0.5))));
    Some(vec![("fig10_speed_comparison".to_string(), fig)])
}

fn lateral<'a>(runs: &Runs<'a>, _: &Ctx) -> Option<Drawn<'a>> {
    let lat: Vec<(String, &Table)> = [4, 5, 6].iter().filter_map(|&n| runs.case(n).map(|(c, r)| (label(c, ""), &r.table))).collect();
    if lat.is_empty() {
        return None;
    }
    let refs: Vec<(&str, &Table)> = lat.iter().map(|(l, t)| (l.as_str(), *t)).collect();
    Some(vec![
        ("fig11_lateral_displacement".to_string(), figures::lateral(&refs, Lateral::Displacement)),
        ("fig12_lateral_velocity".to_string(), figures::lateral(&refs, Lateral::Velocity)),
    ])
}

fn contact_forces<'a>(runs: &Runs<'a>, x: &Ctx, case: i32, stem: &str) -> Option<Drawn<'a>> {
    let (c, r) = runs.case(case)?;
    let l = label(c, "");
    Some(vec![
        (stem.to_string(), figures::leg_contact_forces((&l, &r.table), x.window, None)),
        (format!("{stem}_detail"), figures::leg_contact_forces((&l, &r.table), x.window, Some((0.0, x.t_end.min(0.3))))),
    ])
}

fn leg1_forces<'a>(runs: &Runs<'a>, x: &Ctx) -> Option<Drawn<'a>> {
    let (c, r) = runs.case(4)?;
    let l = label(c, "");
    Some(vec![("fig14_case4_leg1_forces".to_string(), figures::leg_forces((&l, &r.table), 1, x.window, None))])
}

fn figure_files(fig: &Figure, dir: &Path, stem: &str, written: &mut Vec<PathBuf>) -> Result<(), CliError> {
    let svg = dir.join(format!("{stem}.svg"));
    write_svg(fig, &svg)?;
    written.push(svg);
    let png = dir.join(format!("{stem}.png"));
    write_png(fig, &png)?;
    written.push(png);
    Ok(())
}

/// `summary.md`: the model and status of every run, then the metrics of the completed ones.
fn write_summary(opts: &CasesOptions, runs: &[CaseRun], failures: &[String], done: &[(&CaseRun, &RunRecord)]) -> Result<PathBuf, CmdError> {
    let mut summaries = Vec::new();
    for (c, r) in done {
        let s = RunSummary::from_table(&r.table, &SummaryOptions::default()).map_err(|e| runtime(format!("summary of case {}: {e}", c.case)))?;
        let l = if c.study { format!("case {}, N = {}", c.case, c.modes) } else { format!("case {}", c.case) };
        summaries.push((l, s));
    }
    let path = opts.out_dir.join("summary.md");
    let mut s = String::new();
    s.push_str("# touchdown: the paper's six cases\n\n");
    let _ = writeln!(s, "Simulated to t = {} s, outputs every {} s. Model of each run:\n", opts.t_end, opts.dt);
    s.push_str("| case | description | model | status | internal steps | wall time (s) |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for c in runs {
        let (status, steps, wall) = c.status_cells();
        let (case, description) = if c.study {
            ("2 (mode study)".to_string(), format!("case 2 with N = {} modes per flexible body", c.modes))
        } else {
            let pc = PAPER_CASES.iter().find(|p| p.number == c.case).map_or("", |p| p.description);
            (c.case.to_string(), pc.to_string())
        };
        let _ = writeln!(s, "| {case} | {description} | {} | {status} | {steps} | {wall} |", model_label(c.modes));
    }
    if !failures.is_empty() {
        s.push_str("\nRuns that did not complete (not in the tables below):\n\n");
        for f in failures {
            let _ = writeln!(s, "- {f}");
        }
    }
    s.push('\n');
    let f = File::create(&path).map_err(|e| runtime(format!("cannot create `{}`: {e}", path.display())))?;
    let mut w = BufWriter::new(f);
    w.write_all(s.as_bytes()).map_err(|e| runtime(format!("writing `{}`: {e}", path.display())))?;
    let refs: Vec<(&str, &RunSummary)> = summaries.iter().map(|(l, s)| (l.as_str(), s)).collect();
    if !refs.is_empty() {
        write_summary_md(&refs, &mut w).map_err(rt)?;
    }
    w.flush().map_err(|e| runtime(format!("writing `{}`: {e}", path.display())))?;
    Ok(path)
}

/// `touchdown cases`: run the paper's six cases, write `case<N>.csv`, `summary.md` and the
/// figures the available runs allow. Returns the report (files written, figures skipped and why);
/// when a case could not run or failed, everything possible is still written and the error lists
/// the cases and reasons.
pub fn cases(opts: &CasesOptions) -> Result<String, CmdError> {
    if opts.jobs == 0 {
        return Err(usage("--jobs 0: at least one job"));
    }
    let times = output_times(opts.t_end, opts.dt).map_err(|e| usage(format!("--t-end/--dt: {e}")))?;
    let plan = plan(opts)?;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| usage(format!("cannot create output folder `{}`: {e}", opts.out_dir.display())))?;

    let bar = progress_bar((times.len() * plan.len()) as u64, opts.quiet);
    if !opts.quiet && opts.jobs > 1 {
        bar.set_message(format!("{} runs on {} threads", plan.len(), opts.jobs.min(plan.len())));
    }
    let outcomes = map_parallel(opts.jobs, &plan, |_, p| run_one(p, opts, times.len(), &bar));
    bar.finish_and_clear();
    let mut written: Vec<PathBuf> = Vec::new();
    let mut runs = Vec::new();
    for o in outcomes {
        let (run, csv) = o?;
        if run.result.is_ok() {
            written.push(csv);
        }
        runs.push(run);
    }

    let done: Vec<(&CaseRun, &RunRecord)> = runs.iter().filter_map(|c| c.done().map(|r| (c, r))).collect();
    let failures: Vec<String> = runs.iter().filter_map(CaseRun::failure).collect();
    written.push(write_summary(opts, &runs, &failures, &done)?);

    let (catalogue_runs, ctx) = (Runs { done }, Ctx { t_end: opts.t_end, window: SummaryOptions::default().leg_load_window });
    let mut skipped: Vec<&str> = Vec::new();
    let mut errors = failures;
    for group in &FIGURES {
        match (group.draw)(&catalogue_runs, &ctx) {
            None => skipped.push(group.skipped),
            Some(figs) => {
                for (stem, fig) in figs {
                    if let Err(e) = fig.and_then(|f| figure_files(&f, &opts.out_dir, &stem, &mut written)) {
                        errors.push(format!("{stem}: {e}"));
                    }
                }
            }
        }
    }

    let mut report = String::new();
    let _ = writeln!(report, "wrote {} files to {}:", written.len(), opts.out_dir.display());
    for p in &written {
        let _ = writeln!(report, "  {}", p.display());
    }
    for s in &skipped {
        let _ = writeln!(report, "skipped {s}");
    }
    if errors.is_empty() {
        Ok(report.trim_end().to_string())
    } else {
        Err(runtime(format!("{}\n{} problem(s):\n  {}", report.trim_end(), errors.len(), errors.join("\n  "))))
    }
}
