//! The subcommands of the `touchdown` binary, as library functions taking plain option structs
//! (the binary only parses the command line with clap and maps [`CmdError`] to an exit code).
//!
//! Exit-code contract: success 0; [`CmdError::Runtime`] 1 (the simulation could not be built or
//! failed while integrating, a file could not be written); [`CmdError::Usage`] 2 (bad option
//! values, unknown or invalid parameters, unreadable or invalid input files).
//!
//! Status lines go to standard error; primary results (tables, fit reports) are returned as text
//! for the binary to print on standard output.
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::figures::{self, Lateral, Vertical};
use super::plot::{axis_label, write_png, write_svg, Figure, Panel, Series};
use super::writer::{write_csv, write_json};
use super::{output_times, progress::progress_bar, write_summary_md, CliError, Recorder};
use super::{RunSummary, SummaryOptions, Table, COLUMNS};
use touchdown_core::fit::{fit_thrust, ThrustFit};
use touchdown_core::integrator::GaStats;
use touchdown_model::cases::PAPER_CASES;
use touchdown_sim::config::{Config, ConfigError, Setup};
use touchdown_sim::{SimError, Simulation};

/// Why a command failed. The message names the option, parameter, file or case at fault.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CmdError {
    /// Bad input: option values, parameters, input files (exit code 2).
    Usage(String),
    /// The work itself failed: simulation build or integration, writing results (exit code 1).
    Runtime(String),
}

impl CmdError {
    /// The process exit code for this error: 2 for [`CmdError::Usage`], 1 for
    /// [`CmdError::Runtime`].
    pub fn exit_code(&self) -> i32 {
        match self {
            CmdError::Usage(_) => 2,
            CmdError::Runtime(_) => 1,
        }
    }
    /// The message.
    pub fn message(&self) -> &str {
        match self {
            CmdError::Usage(m) | CmdError::Runtime(m) => m,
        }
    }
}

impl std::fmt::Display for CmdError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for CmdError {}

pub(crate) fn usage(m: impl Into<String>) -> CmdError {
    CmdError::Usage(m.into())
}
pub(crate) fn runtime(m: impl Into<String>) -> CmdError {
    CmdError::Runtime(m.into())
}

/// A [`CliError`] of the output side (writing, plotting, summarising) is a runtime failure.
fn rt(e: CliError) -> CmdError {
    CmdError::Runtime(e.to_string())
}

/// Output file format of `touchdown run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// CSV: a header line `time,body.x,...` then one line per output time.
    Csv,
    /// JSON: `{"units": {...}, "columns": {name: [values...]}}`.
    Json,
}

impl Format {
    /// The format named by `--format`, or inferred from the file name (`.json` -> JSON, else CSV).
    pub fn for_path(explicit: Option<Format>, path: &Path) -> Format {
        explicit.unwrap_or_else(|| match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Format::Json,
            _ => Format::Csv,
        })
    }
}

/// What to simulate: a case, optional mode count, `NAME=VALUE` overrides and a vehicle file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelSpec {
    /// `case` parameter: 0 = custom, 1..=6 = the paper's cases.
    pub case: i32,
    /// `modes` when given on the command line (`None`: the case's default).
    pub modes: Option<i32>,
    /// `NAME=VALUE` texts of `--set`, applied in order after `case` and `modes`.
    pub sets: Vec<String>,
    /// Base vehicle file (`None`: the compiled-in reference vehicle).
    pub vehicle: Option<PathBuf>,
}

fn config_error(e: ConfigError) -> CmdError {
    usage(e.to_string())
}

/// Build the [`Config`] of `spec` (vehicle file, `case`, `modes`, each `--set`) and resolve it.
/// Every problem is a [`CmdError::Usage`] naming the parameter or file.
pub fn build_setup(spec: &ModelSpec) -> Result<Setup, CmdError> {
    let mut cfg = match &spec.vehicle {
        Some(p) => {
            if !p.is_file() {
                return Err(usage(format!(
                    "vehicle file `{}` does not exist or is not a file",
                    p.display()
                )));
            }
            Config::from_vehicle_file(p).map_err(config_error)?
        }
        None => Config::reference(),
    };
    cfg.set_from_str("case", &spec.case.to_string())
        .map_err(|e| usage(format!("--case {}: {e}", spec.case)))?;
    if let Some(m) = spec.modes {
        cfg.set_from_str("modes", &m.to_string())
            .map_err(|e| usage(format!("--modes {m}: {e}")))?;
    }
    for s in &spec.sets {
        let Some((name, value)) = s.split_once('=') else {
            return Err(usage(format!(
                "--set `{s}`: expected NAME=VALUE (see `touchdown params` for the names)"
            )));
        };
        let name = name.trim();
        cfg.set_from_str(name, value)
            .map_err(|e| usage(format!("--set {s}: {e}")))?;
    }
    cfg.resolve().map_err(config_error)
}

/// "rigid (modes 0)" or "flexible (N modes)".
pub fn model_label(modes: i32) -> String {
    if modes == 0 {
        "rigid (modes 0)".into()
    } else {
        format!("flexible ({modes} modes)")
    }
}

/// The message for a simulation that could not be built or run, with the `--modes 0` hint when
/// the failure is the missing flexible model and the user did not choose the mode count.
fn sim_error_message(e: &SimError, setup: &Setup, modes_given: bool) -> String {
    let mut m = e.to_string();
    if matches!(e, SimError::Build(_)) && setup.run.modes > 0 {
        if modes_given {
            let _ = write!(m, "; pass --modes 0 for the rigid model");
        } else {
            let _ = write!(
                m,
                "; case {} uses {} modes by default — pass --modes 0 to run it rigid",
                setup.run.case, setup.run.modes
            );
        }
    }
    m
}

/// A finished (or failed) simulation run.
#[derive(Debug)]
pub struct RunRecord {
    /// The outputs at every output time reached (all of them unless `failure` is set).
    pub table: Table,
    /// Integrator statistics at the end.
    pub stats: GaStats,
    /// Wall time of building and integrating.
    pub wall: Duration,
    /// Mode count the model used.
    pub modes: i32,
    /// Dependent (redundant) constraint equations the solver found and eliminated.
    pub dependent_equations: usize,
    /// The integration error that stopped the run early, if any.
    pub failure: Option<String>,
}

impl RunRecord {
    /// Last recorded time, s.
    pub fn t_last(&self) -> f64 {
        self.table
            .get("time")
            .and_then(|t| t.last().copied())
            .unwrap_or(0.0)
    }

    /// One line: samples, steps, wall time and the energy residual (at the end and largest,
    /// absolute and relative to the initial kinetic energy).
    pub fn summary_line(&self) -> String {
        let col = |n: &str| self.table.get(n).unwrap_or(&[]);
        let res = col("energy.residual");
        let last = res.last().copied().unwrap_or(f64::NAN);
        let max = res.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let ke0 = col("energy.kinetic").first().copied().unwrap_or(0.0);
        let rel = if ke0 > 0.0 {
            format!(
                " = {:.2e} of the initial kinetic energy {:.0} J",
                max / ke0,
                ke0
            )
        } else {
            String::new()
        };
        format!(
            "{} samples to t = {} s, {} steps ({} rejected, {} Newton iterations, {} factorizations, {} dependent constraint equations eliminated), wall {:.3} s; energy residual {:.3e} J at the end, max |residual| {:.3e} J{}",
            self.table.len(),
            self.t_last(),
            self.stats.steps,
            self.stats.rejected,
            self.stats.newton_iterations,
            self.stats.factorizations,
            self.dependent_equations,
            self.wall.as_secs_f64(),
            last,
            max,
            rel
        )
    }
}

/// Simulate `setup` from 0 to `t_end`, recording the outputs every `dt` (and at `t_end`).
/// `on_sample` is called after each recorded sample. A simulation that cannot be built is an
/// error; one that fails while integrating returns the record so far with `failure` set.
pub fn simulate(
    setup: &Setup,
    t_end: f64,
    dt: f64,
    modes_given: bool,
    on_sample: &mut dyn FnMut(),
) -> Result<RunRecord, CmdError> {
    let times = output_times(t_end, dt).map_err(|e| usage(format!("--t-end/--dt: {e}")))?;
    let start = Instant::now();
    let mut sim = Simulation::new(setup).map_err(|e| {
        let m = sim_error_message(&e, setup, modes_given);
        match e {
            SimError::InvalidValue { .. } => usage(m),
            _ => runtime(m),
        }
    })?;
    let mut rec = Recorder::with_capacity(times.len());
    rec.record(sim.outputs());
    on_sample();
    let mut failure = None;
    for &t in &times[1..] {
        if let Err(e) = sim.advance_to(t) {
            failure = Some(e.to_string());
            break;
        }
        rec.record(sim.outputs());
        on_sample();
    }
    Ok(RunRecord {
        table: rec.into_table(),
        stats: sim.stats(),
        wall: start.elapsed(),
        modes: setup.run.modes,
        dependent_equations: sim.lander().dependent_rows(),
        failure,
    })
}

/// Options of `touchdown run`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Model to simulate.
    pub model: ModelSpec,
    /// End time, s.
    pub t_end: f64,
    /// Output interval, s.
    pub dt: f64,
    /// `--format` (`None`: from the file name).
    pub format: Option<Format>,
    /// Output file.
    pub out: PathBuf,
}

fn create(path: &Path) -> Result<BufWriter<File>, CmdError> {
    File::create(path).map(BufWriter::new).map_err(|e| {
        usage(format!(
            "cannot create output file `{}`: {e}",
            path.display()
        ))
    })
}

fn write_table(
    table: &Table,
    format: Format,
    w: BufWriter<File>,
    path: &Path,
) -> Result<(), CmdError> {
    match format {
        Format::Csv => write_csv(table, w),
        Format::Json => write_json(table, w),
    }
    .map_err(|e| runtime(format!("writing `{}`: {e}", path.display())))
}

/// `touchdown run`: simulate one case and write its outputs. Returns the summary line. A run that
/// fails while integrating still writes the samples it reached, then returns a
/// [`CmdError::Runtime`] saying so.
pub fn run(opts: &RunOptions) -> Result<String, CmdError> {
    let setup = build_setup(&opts.model)?;
    output_times(opts.t_end, opts.dt).map_err(|e| usage(format!("--t-end/--dt: {e}")))?;
    let format = Format::for_path(opts.format, &opts.out);
    let w = create(&opts.out)?; // before simulating: a bad path fails at once
    let r = simulate(
        &setup,
        opts.t_end,
        opts.dt,
        opts.model.modes.is_some(),
        &mut || {},
    )?;
    write_table(&r.table, format, w, &opts.out)?;
    let head = format!(
        "case {}, {}: {}",
        setup.run.case,
        model_label(r.modes),
        r.summary_line()
    );
    match &r.failure {
        None => Ok(format!("{head}; wrote {}", opts.out.display())),
        Some(f) => Err(runtime(format!(
            "{f}\n{head}; the samples up to t = {} s were written to {}",
            r.t_last(),
            opts.out.display()
        ))),
    }
}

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
    /// Parallel jobs (only 1 is supported).
    pub jobs: usize,
    /// Extra `NAME=VALUE` overrides applied to every case.
    pub sets: Vec<String>,
    /// Base vehicle file.
    pub vehicle: Option<PathBuf>,
}

/// One case of `touchdown cases`: its number and either its record or why it could not run.
struct CaseRun {
    case: i32,
    modes: i32,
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
}

fn figure_files(
    fig: &Figure,
    dir: &Path,
    stem: &str,
    written: &mut Vec<PathBuf>,
) -> Result<(), CliError> {
    let svg = dir.join(format!("{stem}.svg"));
    write_svg(fig, &svg)?;
    written.push(svg);
    let png = dir.join(format!("{stem}.png"));
    write_png(fig, &png)?;
    written.push(png);
    Ok(())
}

/// Run one case of `touchdown cases`, write `<stem>.csv`, print its line.
fn run_case(
    setup: &Setup,
    opts: &CasesOptions,
    n_times: usize,
    bar: &indicatif::ProgressBar,
    written: &mut Vec<PathBuf>,
    stem: &str,
    modes_given: bool,
) -> Result<CaseRun, CmdError> {
    let case = setup.run.case;
    bar.set_message(format!("case {case}, {}", model_label(setup.run.modes)));
    let before = bar.position();
    let result = simulate(setup, opts.t_end, opts.dt, modes_given, &mut || bar.inc(1));
    bar.set_position(before + n_times as u64);
    let result = match result {
        Ok(r) => {
            let path = opts.out_dir.join(format!("{stem}.csv"));
            let w = create(&path).map_err(|e| runtime(e.message()))?;
            write_table(&r.table, Format::Csv, w, &path)?;
            written.push(path);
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
    Ok(CaseRun { case, modes: setup.run.modes, result })
}

/// `touchdown cases`: run the paper's six cases, write `case<N>.csv`, `summary.md` and the
/// figures the available runs allow. Returns the report (files written, figures skipped and why);
/// when a case could not run or failed, everything possible is still written and the error lists
/// the cases and reasons.
pub fn cases(opts: &CasesOptions) -> Result<String, CmdError> {
    if opts.jobs != 1 {
        return Err(usage(format!(
            "--jobs {}: only --jobs 1 is supported (the simulation library uses no threads)",
            opts.jobs
        )));
    }
    let times =
        output_times(opts.t_end, opts.dt).map_err(|e| usage(format!("--t-end/--dt: {e}")))?;
    // Validate every case's setup before running anything.
    let mut setups = Vec::new();
    for c in &PAPER_CASES {
        let spec = ModelSpec {
            case: c.number,
            modes: opts.modes,
            sets: opts.sets.clone(),
            vehicle: opts.vehicle.clone(),
        };
        setups.push(build_setup(&spec)?);
    }
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| {
        usage(format!(
            "cannot create output folder `{}`: {e}",
            opts.out_dir.display()
        ))
    })?;
    // The mode study of case 2 (paper Fig. 9): N = 1, 3 and 10 (the converged reference of the
    // Craig-Bampton basis) beside case 2's own N = 5 (and the rigid case 1 as N = 0); only when
    // each case runs its own model (no --modes).
    let mut study_setups = Vec::new();
    if opts.modes.is_none() {
        for n in [1, 3, 10] {
            study_setups.push(build_setup(&ModelSpec {
                case: 2,
                modes: Some(n),
                sets: opts.sets.clone(),
                vehicle: opts.vehicle.clone(),
            })?);
        }
    }
    let bar = progress_bar((times.len() * (setups.len() + study_setups.len())) as u64, opts.quiet);
    let mut written: Vec<PathBuf> = Vec::new();
    let mut runs = Vec::new();
    for setup in &setups {
        let stem = format!("case{}", setup.run.case);
        runs.push(run_case(setup, opts, times.len(), &bar, &mut written, &stem, opts.modes.is_some())?);
    }
    let mut study = Vec::new();
    for setup in &study_setups {
        let stem = format!("case2_modes{}", setup.run.modes);
        study.push(run_case(setup, opts, times.len(), &bar, &mut written, &stem, true)?);
    }
    bar.finish_and_clear();

    // Runs that completed feed the summary and the figures.
    let done: Vec<(&CaseRun, &RunRecord)> = runs
        .iter()
        .chain(study.iter())
        .filter_map(|c| match &c.result {
            Ok(r) if r.failure.is_none() => Some((c, r)),
            _ => None,
        })
        .collect();
    let failures: Vec<String> = runs
        .iter()
        .chain(study.iter())
        .filter_map(|c| match &c.result {
            Ok(r) => r.failure.as_ref().map(|f| {
                format!(
                    "case {}: integration failed (samples up to t = {} s written): {f}",
                    c.case,
                    r.t_last()
                )
            }),
            Err(m) => Some(format!("case {}: could not run: {m}", c.case)),
        })
        .collect();

    let mut summaries = Vec::new();
    for (c, r) in &done {
        let s = RunSummary::from_table(&r.table, &SummaryOptions::default())
            .map_err(|e| runtime(format!("summary of case {}: {e}", c.case)))?;
        let is_study = study.iter().any(|x| std::ptr::eq(x, *c));
        let l = if is_study { format!("case {}, N = {}", c.case, c.modes) } else { format!("case {}", c.case) };
        summaries.push((l, s));
    }
    let summary_path = opts.out_dir.join("summary.md");
    {
        let mut s = String::new();
        s.push_str("# touchdown: the paper's six cases\n\n");
        let _ = writeln!(
            s,
            "Simulated to t = {} s, outputs every {} s. Model of each run:\n",
            opts.t_end, opts.dt
        );
        s.push_str("| case | description | model | status | internal steps | wall time (s) |\n");
        s.push_str("|---|---|---|---|---|---|\n");
        for (c, pc) in runs.iter().zip(&PAPER_CASES) {
            let (status, steps, wall) = c.status_cells();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                c.case,
                pc.description,
                model_label(c.modes),
                status,
                steps,
                wall
            );
        }
        for c in &study {
            let (status, steps, wall) = c.status_cells();
            let _ = writeln!(
                s,
                "| 2 (mode study) | case 2 with N = {} modes per flexible body | {} | {} | {} | {} |",
                c.modes,
                model_label(c.modes),
                status,
                steps,
                wall
            );
        }
        if !failures.is_empty() {
            s.push_str("\nRuns that did not complete (not in the tables below):\n\n");
            for f in &failures {
                let _ = writeln!(s, "- {f}");
            }
        }
        s.push('\n');
        let f = File::create(&summary_path)
            .map_err(|e| runtime(format!("cannot create `{}`: {e}", summary_path.display())))?;
        let mut w = BufWriter::new(f);
        w.write_all(s.as_bytes())
            .map_err(|e| runtime(format!("writing `{}`: {e}", summary_path.display())))?;
        let refs: Vec<(&str, &RunSummary)> =
            summaries.iter().map(|(l, s)| (l.as_str(), s)).collect();
        if !refs.is_empty() {
            write_summary_md(&refs, &mut w).map_err(rt)?;
        }
        w.flush()
            .map_err(|e| runtime(format!("writing `{}`: {e}", summary_path.display())))?;
        written.push(summary_path);
    }

    // Figures.
    let get = |n: i32| {
        done.iter()
            .find(|(c, _)| c.case == n)
            .map(|(c, r)| (*c, *r))
    };
    let label =
        |c: &CaseRun, extra: &str| format!("case {}{extra}, {}", c.case, model_label(c.modes));
    let mut skipped: Vec<String> = Vec::new();
    let mut fig_errors: Vec<String> = Vec::new();
    let dir = &opts.out_dir;
    let mut emit = |res: Result<Figure, CliError>, stem: &str, written: &mut Vec<PathBuf>| {
        if let Err(e) = res.and_then(|f| figure_files(&f, dir, stem, written)) {
            fig_errors.push(format!("{stem}: {e}"));
        }
    };
    let window = SummaryOptions::default().leg_load_window;
    match (get(1), get(2)) {
        (Some((c1, r1)), Some((c2, r2))) if c1.modes == 0 && c2.modes > 0 => {
            let (l1, l2) = (label(c1, ""), label(c2, ""));
            for (q, stem) in [
                (Vertical::Displacement, "fig06_vertical_displacement"),
                (Vertical::Velocity, "fig07_vertical_velocity"),
                (Vertical::Acceleration, "fig08_vertical_acceleration"),
            ] {
                emit(
                    figures::rigid_vs_flexible((&l1, &r1.table), (&l2, &r2.table), q),
                    stem,
                    &mut written,
                );
            }
        }
        _ => skipped
            .push("Figs. 6-8 (rigid vs flexible): need case 1 rigid and case 2 flexible".into()),
    }
    {
        // N = 0 (rigid case 1), the study runs, and case 2 itself; the reference is the largest N.
        let mut ms: Vec<(i32, String, &Table)> = Vec::new();
        if let Some((c1, r1)) = get(1) {
            if c1.modes == 0 {
                ms.push((0, "N = 0 (rigid)".to_string(), &r1.table));
            }
        }
        for (c, r) in &done {
            let is_study = study.iter().any(|x| std::ptr::eq(x, *c));
            if is_study || (c.case == 2 && c.modes > 0 && !ms.iter().any(|m| m.0 == c.modes)) {
                ms.push((c.modes, format!("N = {}", c.modes), &r.table));
            }
        }
        ms.sort_by_key(|m| m.0);
        if ms.iter().filter(|m| m.0 > 0).count() >= 2 {
            let refs: Vec<(&str, &Table)> = ms.iter().map(|(_, l, t)| (l.as_str(), *t)).collect();
            emit(figures::mode_study(&refs, refs.len() - 1), "fig09_mode_study", &mut written);
        } else {
            skipped.push("Fig. 9 (mode truncation): needs case 2 flexible at several mode counts (run `touchdown cases` without --modes)".into());
        }
    }
    match (get(2), get(3)) {
        (Some((c2, r2)), Some((c3, r3))) => {
            let (l2, l3) = (label(c2, ", 1.8 m/s"), label(c3, ", 2.45 m/s"));
            let xr = Some((0.0, opts.t_end.min(0.5)));
            emit(
                figures::speed_comparison(&[(&l2, &r2.table), (&l3, &r3.table)], 1, window, xr),
                "fig10_speed_comparison",
                &mut written,
            );
        }
        _ => skipped.push("Fig. 10 (1.8 vs 2.45 m/s): needs cases 2 and 3".into()),
    }
    let lat: Vec<(String, &Table)> = [4, 5, 6]
        .iter()
        .filter_map(|&n| get(n).map(|(c, r)| (label(c, ""), &r.table)))
        .collect();
    if lat.is_empty() {
        skipped.push("Figs. 11-12 (lateral motion): need one of cases 4, 5, 6".into());
    } else {
        let refs: Vec<(&str, &Table)> = lat.iter().map(|(l, t)| (l.as_str(), *t)).collect();
        emit(
            figures::lateral(&refs, Lateral::Displacement),
            "fig11_lateral_displacement",
            &mut written,
        );
        emit(
            figures::lateral(&refs, Lateral::Velocity),
            "fig12_lateral_velocity",
            &mut written,
        );
    }
    for (n, stem) in [
        (4, "fig13_case4_contact_forces"),
        (5, "fig15_case5_contact_forces"),
        (6, "fig16_case6_contact_forces"),
    ] {
        match get(n) {
            Some((c, r)) => {
                let l = label(c, "");
                emit(
                    figures::leg_contact_forces((&l, &r.table), window, None),
                    stem,
                    &mut written,
                );
                emit(
                    figures::leg_contact_forces((&l, &r.table), window, Some((0.0, opts.t_end.min(0.3)))),
                    &format!("{stem}_detail"),
                    &mut written,
                );
            }
            None => skipped.push(format!("{stem}: needs case {n}")),
        }
        if n == 4 {
            match get(4) {
                Some((c, r)) => {
                    let l = label(c, "");
                    emit(
                        figures::leg_forces((&l, &r.table), 1, window, None),
                        "fig14_case4_leg1_forces",
                        &mut written,
                    );
                }
                None => skipped.push("fig14_case4_leg1_forces: needs case 4".into()),
            }
        }
    }

    let mut report = String::new();
    let _ = writeln!(
        report,
        "wrote {} files to {}:",
        written.len(),
        opts.out_dir.display()
    );
    for p in &written {
        let _ = writeln!(report, "  {}", p.display());
    }
    for s in &skipped {
        let _ = writeln!(report, "skipped {s}");
    }
    let mut errors = failures;
    errors.extend(fig_errors);
    if errors.is_empty() {
        Ok(report.trim_end().to_string())
    } else {
        Err(runtime(format!(
            "{}\n{} problem(s):\n  {}",
            report.trim_end(),
            errors.len(),
            errors.join("\n  ")
        )))
    }
}

/// Read a two-column CSV of `(time, value)`: header line optional, blank lines and lines starting
/// with `#` ignored, fields separated by commas (or by white space / semicolons). Errors name the
/// file and the line.
pub fn read_two_columns(path: &Path) -> Result<(Vec<f64>, Vec<f64>), CmdError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| usage(format!("cannot read `{}`: {e}", path.display())))?;
    let (mut t, mut y) = (Vec::new(), Vec::new());
    let mut seen_data = false;
    let mut seen_header = false;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim().trim_start_matches('\u{feff}');
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = if l.contains(',') {
            l.split(',').map(str::trim).collect()
        } else {
            l.split(|c: char| c.is_whitespace() || c == ';')
                .filter(|s| !s.is_empty())
                .collect()
        };
        let nums: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let where_ = || format!("`{}` line {}", path.display(), i + 1);
        if !seen_data && !seen_header && nums.iter().any(Option::is_none) {
            if fields.len() != 2 {
                return Err(usage(format!(
                    "{}: expected 2 columns (time, normalised thrust), found {}: `{l}`",
                    where_(),
                    fields.len()
                )));
            }
            seen_header = true;
            continue;
        }
        if fields.len() != 2 {
            return Err(usage(format!(
                "{}: expected 2 columns (time, normalised thrust), found {}",
                where_(),
                fields.len()
            )));
        }
        match (nums[0], nums[1]) {
            (Some(a), Some(b)) => {
                t.push(a);
                y.push(b);
                seen_data = true;
            }
            _ => {
                return Err(usage(format!("{}: `{l}` is not two numbers", where_())));
            }
        }
    }
    if t.is_empty() {
        return Err(usage(format!("`{}`: no data rows", path.display())));
    }
    Ok((t, y))
}

/// The `[thrust.profile]` table of a vehicle file for a fitted profile (with a comment header).
pub fn profile_toml(fit: &ThrustFit, source: &str, n: usize) -> String {
    let p = &fit.profile;
    let arr = |a: &[f64; 3]| format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2]);
    format!(
        "# Thrust aftereffect profile fitted by `touchdown fit-thrust` to {source} ({n} points):\n\
         # RMS residual {:.6}, f(0) = {:.6}. Replace the [thrust.profile] table of a vehicle file\n\
         # (docs/vehicle-file.md) with this one.\n\
         [thrust.profile]                   # f(t) = p0 + sum_i p_i tanh(alpha_i t + beta_i)\n\
         p0 = {:?}\n\
         p = {}\n\
         alpha = {} # 1/s\n\
         beta = {}\n",
        fit.rms,
        p.f(0.0),
        p.p0,
        arr(&p.p),
        arr(&p.alpha),
        arr(&p.beta),
    )
}

/// Options of `touchdown fit-thrust`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// The data file.
    pub input: PathBuf,
    /// Where to write the TOML snippet (`None`: standard output).
    pub out: Option<PathBuf>,
    /// Where to draw data vs fit (`.svg` or `.png`).
    pub plot: Option<PathBuf>,
}

/// Output of `touchdown fit-thrust`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// The fit.
    pub fit: ThrustFit,
    /// The report, as TOML comment lines (`# p0 = ...`).
    pub report: String,
    /// The `[thrust.profile]` snippet.
    pub toml: String,
}

/// `touchdown fit-thrust`: fit the aftereffect profile to a data file, write the snippet to
/// `out` (when given) and the plot (when asked for).
pub fn fit(opts: &FitOptions) -> Result<FitReport, CmdError> {
    if let Some(p) = &opts.plot {
        plot_kind(p)?;
    }
    let (t, y) = read_two_columns(&opts.input)?;
    let fit = fit_thrust(&t, &y).map_err(|e| usage(format!("`{}`: {e}", opts.input.display())))?;
    let p = &fit.profile;
    let mut r = String::new();
    let _ = writeln!(
        r,
        "# fit-thrust: {} ({} points, t = {} .. {} s)",
        opts.input.display(),
        t.len(),
        t[0],
        t[t.len() - 1]
    );
    let _ = writeln!(r, "# f(t) = p0 + sum_i p_i tanh(alpha_i t + beta_i)");
    let _ = writeln!(r, "# p0 = {:.6}", p.p0);
    for i in 0..3 {
        let _ = writeln!(
            r,
            "# stage {}: p = {:.6}, alpha = {:.4} 1/s, beta = {:.4} (drop at t = {:.4} s)",
            i + 1,
            p.p[i],
            p.alpha[i],
            p.beta[i],
            -p.beta[i] / p.alpha[i]
        );
    }
    let _ = writeln!(r, "# RMS residual = {:.6}", fit.rms);
    let _ = writeln!(r, "# f(0) = {:.6}", p.f(0.0));
    let _ = writeln!(
        r,
        "# {} Levenberg-Marquardt iterations, {}",
        fit.iterations,
        if fit.converged {
            "converged"
        } else {
            "NOT converged (best parameters found)"
        }
    );
    let toml = profile_toml(&fit, &opts.input.display().to_string(), t.len());
    if let Some(out) = &opts.out {
        std::fs::write(out, &toml)
            .map_err(|e| runtime(format!("cannot write `{}`: {e}", out.display())))?;
    }
    if let Some(pp) = &opts.plot {
        let fig = fit_figure(&t, &y, &fit);
        let res = if plot_kind(pp)? {
            write_png(&fig, pp)
        } else {
            write_svg(&fig, pp)
        };
        res.map_err(rt)?;
    }
    Ok(FitReport {
        fit,
        report: r,
        toml,
    })
}

/// `true` for `.png`, `false` for `.svg`; other names are a usage error.
fn plot_kind(p: &Path) -> Result<bool, CmdError> {
    match p
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => Ok(false),
        Some("png") => Ok(true),
        _ => Err(usage(format!(
            "--plot `{}`: the file name must end in .svg or .png",
            p.display()
        ))),
    }
}

/// Paper Fig. 3: the data, the fitted curve and the residual.
pub fn fit_figure<'a>(t: &'a [f64], y: &'a [f64], fit: &ThrustFit) -> Figure<'a> {
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let n = 600;
    let tf: Vec<f64> = (0..=n)
        .map(|i| t0 + (t1 - t0) * i as f64 / n as f64)
        .collect();
    let yf: Vec<f64> = tf.iter().map(|&x| fit.profile.f(x)).collect();
    let res: Vec<f64> = t
        .iter()
        .zip(y)
        .map(|(&x, &v)| v - fit.profile.f(x))
        .collect();
    let fitted = Series {
        label: format!("fit, RMS {:.4}", fit.rms),
        x: tf.into(),
        y: yf.into(),
        markers: false,
    };
    Figure::new(
        "Thrust aftereffect: data and fitted profile",
        axis_label("time", "s"),
    )
    .panel(
        Panel::new(axis_label("normalised thrust", ""))
            .with(Series::points("data", t, y))
            .with(fitted),
    )
    .panel(
        Panel::new(axis_label("residual (data - fit)", ""))
            .with(Series::with_y("residual", t, res)),
    )
}

/// Options of `touchdown bench`.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// Cases to time.
    pub cases: Vec<i32>,
    /// Repeats per case (the median is reported).
    pub repeat: usize,
    /// Mode count (0: rigid; `None`: each case's own).
    pub modes: Option<i32>,
    /// Simulated time, s.
    pub t_end: f64,
}

/// `touchdown bench`: time `advance_to(t_end)` of each case (one call, simulation built outside
/// the timing), median over the repeats, and return a markdown table with the integrator counts.
pub fn bench(opts: &BenchOptions) -> Result<String, CmdError> {
    if opts.repeat == 0 {
        return Err(usage("--repeat must be at least 1"));
    }
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return Err(usage(format!(
            "--t-end must be finite and > 0, got {}",
            opts.t_end
        )));
    }
    if opts.cases.is_empty() {
        return Err(usage("--cases: no case given"));
    }
    let mut setups = Vec::new();
    for &c in &opts.cases {
        if !(1..=6).contains(&c) {
            return Err(usage(format!(
                "--cases: case {c} is not one of the paper's cases 1..6"
            )));
        }
        setups.push(build_setup(&ModelSpec {
            case: c,
            modes: opts.modes,
            ..Default::default()
        })?);
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "touchdown bench: {} s simulated in one advance_to call, median of {} repeat(s), {} build{}\n",
        opts.t_end,
        opts.repeat,
        if cfg!(debug_assertions) { "debug" } else { "release" },
        if cfg!(debug_assertions) { " (use `cargo run --release -- bench` for meaningful times)" } else { "" }
    );
    s.push_str("| case | model | median wall (s) | min (s) | max (s) | steps | rejected | Newton iterations | factorizations | steps per second |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for setup in &setups {
        let mut walls = Vec::with_capacity(opts.repeat);
        let mut stats = None;
        for _ in 0..opts.repeat {
            let mut sim = Simulation::new(setup).map_err(|e| {
                runtime(format!(
                    "case {}: {}",
                    setup.run.case,
                    sim_error_message(&e, setup, true)
                ))
            })?;
            let t0 = Instant::now();
            sim.advance_to(opts.t_end)
                .map_err(|e| runtime(format!("case {}: {e}", setup.run.case)))?;
            walls.push(t0.elapsed().as_secs_f64());
            stats = Some(sim.stats());
        }
        walls.sort_by(f64::total_cmp);
        let n = walls.len();
        let median = if n % 2 == 1 {
            walls[n / 2]
        } else {
            0.5 * (walls[n / 2 - 1] + walls[n / 2])
        };
        let st = stats.unwrap_or_default();
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} | {:.3} | {:.3} | {} | {} | {} | {} | {:.0} |",
            setup.run.case,
            model_label(setup.run.modes),
            median,
            walls[0],
            walls[n - 1],
            st.steps,
            st.rejected,
            st.newton_iterations,
            st.factorizations,
            st.steps as f64 / median
        );
    }
    Ok(s)
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// `touchdown params`: a markdown table of every parameter (name, type, unit, default,
/// description).
pub fn params_table() -> String {
    let mut s = String::from(
        "Parameters (set with `touchdown run --set NAME=VALUE`). Defaults are the reference vehicle's \
         and case 0's; `--case N` changes the defaults of init.*, thrust.mode, wind.enable and modes.\n\n\
         | name | type | unit | default | description |\n|---|---|---|---|---|\n",
    );
    for p in Config::parameters() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            p.name,
            p.param_type,
            p.unit,
            if p.default.is_empty() {
                "(empty)"
            } else {
                p.default
            },
            md_escape(p.description)
        );
    }
    s
}

/// `touchdown outputs`: a markdown table of the output columns (name, unit) in file order.
pub fn outputs_table() -> String {
    let mut s = String::from(
        "Output columns of `touchdown run` (CSV header and JSON keys, in this order). Booleans are 0/1.\n\n\
         | name | unit |\n|---|---|\n",
    );
    for c in COLUMNS {
        let _ = writeln!(s, "| {} | {} |", c.name, c.unit);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_errors_are_usage_and_name_the_parameter() {
        let spec = |s: &str| ModelSpec {
            case: 1,
            modes: Some(0),
            sets: vec![s.into()],
            vehicle: None,
        };
        let e = build_setup(&spec("contact.stifness=1e8")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.message().contains("contact.stifness") && e.message().contains("contact.stiffness"),
            "{e}"
        );
        let e = build_setup(&spec("contact.stiffness=abc")).unwrap_err();
        assert!(
            e.message().contains("contact.stiffness") && e.message().contains("abc"),
            "{e}"
        );
        let e = build_setup(&spec("nonsense")).unwrap_err();
        assert!(e.message().contains("NAME=VALUE"), "{e}");
        let s = build_setup(&spec("init.vz=-2.45")).unwrap();
        assert_eq!(s.run.init_v[2], -2.45);
        assert_eq!(s.run.modes, 0);
    }

    #[test]
    fn case_default_modes_run_the_flexible_model() {
        let setup = build_setup(&ModelSpec {
            case: 3,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(setup.run.modes, 3);
        assert!(simulate(&setup, 0.01, 0.01, false, &mut || {}).is_ok());
    }

    #[test]
    fn simulate_records_every_output_time() {
        let setup = build_setup(&ModelSpec {
            case: 1,
            ..Default::default()
        })
        .unwrap();
        let mut n = 0;
        let r = simulate(&setup, 0.02, 0.01, false, &mut || n += 1).unwrap();
        assert!(r.failure.is_none());
        assert_eq!(r.table.len(), 3);
        assert_eq!(n, 3);
        assert_eq!(r.table.get("time").unwrap(), &[0.0, 0.01, 0.02]);
        assert!(r.stats.steps > 0);
        assert!(r.summary_line().contains("3 samples to t = 0.02 s"));
    }

    #[test]
    fn two_column_reader() {
        let dir = std::env::temp_dir().join(format!("touchdown-cmd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        std::fs::write(&p, "t,y\n0,1\n\n# note\n0.5, 0.25\n").unwrap();
        assert_eq!(
            read_two_columns(&p).unwrap(),
            (vec![0.0, 0.5], vec![1.0, 0.25])
        );
        std::fs::write(&p, "0 1\n0.5 0.25\n").unwrap();
        assert_eq!(read_two_columns(&p).unwrap().1, vec![1.0, 0.25]);
        std::fs::write(&p, "t,y\n0,1\n0.5,x\n").unwrap();
        let e = read_two_columns(&p).unwrap_err();
        assert!(e.message().contains("line 3"), "{e}");
        std::fs::write(&p, "0,1,2\n").unwrap();
        assert!(read_two_columns(&p)
            .unwrap_err()
            .message()
            .contains("2 columns"));
        std::fs::write(&p, "t,y\n").unwrap();
        assert!(read_two_columns(&p)
            .unwrap_err()
            .message()
            .contains("no data"));
        assert_eq!(
            read_two_columns(&dir.join("missing.csv"))
                .unwrap_err()
                .exit_code(),
            2
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn tables_list_everything() {
        let p = params_table();
        for info in Config::parameters() {
            assert!(p.contains(&format!("| {} |", info.name)), "{}", info.name);
        }
        let o = outputs_table();
        assert!(o.contains("| leg[4].footJointForce | N |") && o.contains("| time | s |"));
    }

    #[test]
    fn format_from_name() {
        assert_eq!(Format::for_path(None, Path::new("a.JSON")), Format::Json);
        assert_eq!(Format::for_path(None, Path::new("a.csv")), Format::Csv);
        assert_eq!(
            Format::for_path(Some(Format::Csv), Path::new("a.json")),
            Format::Csv
        );
    }
}
