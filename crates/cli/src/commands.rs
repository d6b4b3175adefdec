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

use super::writer::{write_csv, write_json};
use super::{output_times, progress::progress_bar, write_summary_md, CliError, Recorder};
use super::{RunSummary, SummaryOptions, Table};
use touchdown_core::integrator::GaStats;
use touchdown_sim::config::{Config, ConfigError, Setup};
use touchdown_sim::vars::{self, Causality, VarType};
use touchdown_sim::{Inputs, SimError, Simulation};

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
                return Err(usage(format!("vehicle file `{}` does not exist or is not a file", p.display())));
            }
            Config::from_vehicle_file(p).map_err(config_error)?
        }
        None => Config::reference(),
    };
    cfg.set_from_str("case", &spec.case.to_string()).map_err(|e| usage(format!("--case {}: {e}", spec.case)))?;
    if let Some(m) = spec.modes {
        cfg.set_from_str("modes", &m.to_string()).map_err(|e| usage(format!("--modes {m}: {e}")))?;
    }
    for s in &spec.sets {
        let (name, value) = split_set(s)?;
        if input_variable(name).is_some() {
            continue; // an input's start value: see `build_inputs`
        }
        cfg.set_from_str(name, value).map_err(|e| {
            let hint = match e {
                ConfigError::UnknownName { .. } => format!(" (nor an input: {})", input_names().join(", ")),
                _ => String::new(),
            };
            usage(format!("--set {s}: {e}{hint}"))
        })?;
    }
    cfg.resolve().map_err(config_error)
}

fn split_set(s: &str) -> Result<(&str, &str), CmdError> {
    match s.split_once('=') {
        Some((name, value)) => Ok((name.trim(), value)),
        None => Err(usage(format!("--set `{s}`: expected NAME=VALUE (see `touchdown params` for the names)"))),
    }
}

/// The input variable (interface.md's inputs) called `name`, if there is one.
fn input_variable(name: &str) -> Option<&'static vars::Variable> {
    vars::find_by_name(name).filter(|v| v.causality == Causality::Input)
}

fn input_names() -> Vec<&'static str> {
    vars::VARIABLES.iter().filter(|v| v.causality == Causality::Input).map(|v| v.name).collect()
}

/// The inputs in force at t = 0: interface.md's start values, with each `--set NAME=VALUE` of
/// `spec` that names an input (`thrust.command`, `thrust.cutoff`, `deck.*`, `wind.speed`,
/// `wind.direction`) applied. The vehicle is placed relative to this deck pose, as the FMU places
/// it on the deck inputs in force when initialisation ends (`--set deck.z=0.2`: the lowest
/// footpad starts `init.clearance` above a deck at 0.2 m). Inputs stay constant during the run.
pub fn build_inputs(spec: &ModelSpec) -> Result<Inputs, CmdError> {
    let mut u = Inputs::default();
    for s in &spec.sets {
        let (name, value) = split_set(s)?;
        let Some(v) = input_variable(name) else { continue };
        let t = value.trim();
        let ok = match v.ty {
            VarType::Real => t.parse::<f64>().ok().filter(|x| x.is_finite()).map(|x| vars::set_real_input(&mut u, v.vr, x)),
            VarType::Boolean => match t.to_ascii_lowercase().as_str() {
                "true" | "1" => Some(vars::set_boolean_input(&mut u, v.vr, true)),
                "false" | "0" => Some(vars::set_boolean_input(&mut u, v.vr, false)),
                _ => None,
            },
            _ => None,
        };
        if ok != Some(true) {
            let what = if v.ty == VarType::Boolean { "a Boolean (true/false/1/0)" } else { "a finite number" };
            return Err(usage(format!("--set {s}: input `{name}`: `{value}` is not {what}")));
        }
    }
    touchdown_sim::check_inputs(&u).map_err(|e| usage(format!("--set: {e}")))?;
    Ok(u)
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
            let _ = write!(m, "; case {} uses {} modes by default — pass --modes 0 to run it rigid", setup.run.case, setup.run.modes);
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
        self.table.get("time").and_then(|t| t.last().copied()).unwrap_or(0.0)
    }

    /// One line: samples, steps, wall time and the energy residual (at the end and largest,
    /// absolute and relative to the initial kinetic energy).
    pub fn summary_line(&self) -> String {
        let col = |n: &str| self.table.get(n).unwrap_or(&[]);
        let res = col("energy.residual");
        let last = res.last().copied().unwrap_or(f64::NAN);
        let max = res.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let ke0 = col("energy.kinetic").first().copied().unwrap_or(0.0);
        let rel = if ke0 > 0.0 { format!(" = {:.2e} of the initial kinetic energy {:.0} J", max / ke0, ke0) } else { String::new() };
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

/// Simulate `setup` from 0 to `t_end` with `inputs` (placed and held from t = 0), recording the
/// outputs every `dt` (and at `t_end`) at the integrator's own pace: the internal steps do not
/// depend on `dt`, the samples come from the steps' interpolants
/// ([`Simulation::advance_to`]). See [`simulate_paced`] for the other pacing.
/// `on_sample` is called after each recorded sample. A simulation that cannot be built is an
/// error; one that fails while integrating returns the record so far with `failure` set.
pub fn simulate(setup: &Setup, inputs: &Inputs, t_end: f64, dt: f64, modes_given: bool, on_sample: &mut dyn FnMut()) -> Result<RunRecord, CmdError> {
    simulate_paced(setup, inputs, t_end, dt, modes_given, false, on_sample)
}

/// [`simulate`], with `exact_grid`: the integrator lands exactly on every output time
/// ([`Simulation::advance_exactly_to`], `--exact-grid`: the internal steps are shortened or split
/// to end on the grid, as before issue 12; slower, and the results move with `dt` at the
/// tolerance level).
pub fn simulate_paced(
    setup: &Setup,
    inputs: &Inputs,
    t_end: f64,
    dt: f64,
    modes_given: bool,
    exact_grid: bool,
    on_sample: &mut dyn FnMut(),
) -> Result<RunRecord, CmdError> {
    let times = output_times(t_end, dt).map_err(|e| usage(format!("--t-end/--dt: {e}")))?;
    let start = Instant::now();
    let mut sim = Simulation::with_inputs(setup, *inputs).map_err(|e| {
        let m = sim_error_message(&e, setup, modes_given);
        match e {
            SimError::InvalidValue { .. } => usage(m),
            _ => runtime(m),
        }
    })?;
    let (table, failure) = record_outputs(&mut sim, &times, exact_grid, on_sample);
    let dependent_equations = sim.lander().dependent_rows();
    Ok(RunRecord { table, stats: sim.stats(), wall: start.elapsed(), modes: setup.run.modes, dependent_equations, failure })
}

/// Record the outputs of `sim` at `times` (the first one its current time), advancing to each at
/// the integrator's own pace or, with `exact_grid`, landing on it; `on_sample` after each. An
/// integration failure ends the table early and is returned.
pub fn record_outputs(sim: &mut Simulation, times: &[f64], exact_grid: bool, on_sample: &mut dyn FnMut()) -> (Table, Option<String>) {
    let mut rec = Recorder::with_capacity(times.len());
    rec.record(sim.outputs());
    on_sample();
    let mut failure = None;
    for &t in &times[1..] {
        let r = if exact_grid { sim.advance_exactly_to(t) } else { sim.advance_to(t) };
        if let Err(e) = r {
            failure = Some(e.to_string());
            break;
        }
        rec.record(sim.outputs());
        on_sample();
    }
    (rec.into_table(), failure)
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
    /// Land the integrator on every output time (`--exact-grid`, see [`simulate_paced`]).
    pub exact_grid: bool,
}

fn create(path: &Path) -> Result<BufWriter<File>, CmdError> {
    File::create(path).map(BufWriter::new).map_err(|e| usage(format!("cannot create output file `{}`: {e}", path.display())))
}

fn write_table(table: &Table, format: Format, w: BufWriter<File>, path: &Path) -> Result<(), CmdError> {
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
    let inputs = build_inputs(&opts.model)?;
    output_times(opts.t_end, opts.dt).map_err(|e| usage(format!("--t-end/--dt: {e}")))?;
    let format = Format::for_path(opts.format, &opts.out);
    let w = create(&opts.out)?; // before simulating: a bad path fails at once
    let r = simulate_paced(&setup, &inputs, opts.t_end, opts.dt, opts.model.modes.is_some(), opts.exact_grid, &mut || {})?;
    write_table(&r.table, format, w, &opts.out)?;
    let head = format!("case {}, {}: {}", setup.run.case, model_label(r.modes), r.summary_line());
    match &r.failure {
        None => Ok(format!("{head}; wrote {}", opts.out.display())),
        Some(f) => Err(runtime(format!("{f}\n{head}; the samples up to t = {} s were written to {}", r.t_last(), opts.out.display()))),
    }
}

mod bench;
mod cases;
pub mod deck_study;
pub mod envelope;
mod fit;
mod tables;

pub use bench::{bench, pace_bench, BenchOptions, PaceBenchOptions};
pub use cases::{cases, CasesOptions};
pub use deck_study::{deck_study, DeckStudyOptions};
pub use envelope::{envelope, EnvelopeOptions};
pub use fit::{fit, fit_figure, profile_toml, read_two_columns, FitOptions, FitReport};
pub use tables::{outputs_table, params_table};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_errors_are_usage_and_name_the_parameter() {
        let spec = |s: &str| ModelSpec { case: 1, modes: Some(0), sets: vec![s.into()], vehicle: None };
        let e = build_setup(&spec("contact.stifness=1e8")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.message().contains("contact.stifness") && e.message().contains("contact.stiffness"), "{e}");
        let e = build_setup(&spec("contact.stiffness=abc")).unwrap_err();
        assert!(e.message().contains("contact.stiffness") && e.message().contains("abc"), "{e}");
        let e = build_setup(&spec("nonsense")).unwrap_err();
        assert!(e.message().contains("NAME=VALUE"), "{e}");
        let s = build_setup(&spec("init.vz=-2.45")).unwrap();
        assert_eq!(s.run.init_v[2], -2.45);
        assert_eq!(s.run.modes, 0);
    }

    #[test]
    fn case_default_modes_run_the_flexible_model() {
        let setup = build_setup(&ModelSpec { case: 3, ..Default::default() }).unwrap();
        assert_eq!(setup.run.modes, 3);
        // 30 ms into case 3's 2.45 m/s landing the flexible main struts have deflected (measured
        // 3.1 mm in case 2 by 50 ms; the rigid model reports exactly 0)
        let r = simulate(&setup, &Inputs::default(), 0.03, 0.01, false, &mut || {}).unwrap();
        assert!(r.failure.is_none());
        let d = *r.table.get("leg[1].peakDeflection").unwrap().last().unwrap();
        assert!(d > 1e-3 && d < 1e-2, "peak deflection {d} m");
    }

    #[test]
    fn simulate_records_every_output_time() {
        let setup = build_setup(&ModelSpec { case: 1, ..Default::default() }).unwrap();
        let mut n = 0;
        let r = simulate(&setup, &Inputs::default(), 0.02, 0.01, false, &mut || n += 1).unwrap();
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
        assert_eq!(read_two_columns(&p).unwrap(), (vec![0.0, 0.5], vec![1.0, 0.25]));
        std::fs::write(&p, "0 1\n0.5 0.25\n").unwrap();
        assert_eq!(read_two_columns(&p).unwrap().1, vec![1.0, 0.25]);
        std::fs::write(&p, "t,y\n0,1\n0.5,x\n").unwrap();
        let e = read_two_columns(&p).unwrap_err();
        assert!(e.message().contains("line 3"), "{e}");
        std::fs::write(&p, "0,1,2\n").unwrap();
        assert!(read_two_columns(&p).unwrap_err().message().contains("2 columns"));
        std::fs::write(&p, "t,y\n").unwrap();
        assert!(read_two_columns(&p).unwrap_err().message().contains("no data"));
        assert_eq!(read_two_columns(&dir.join("missing.csv")).unwrap_err().exit_code(), 2);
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
        assert_eq!(Format::for_path(Some(Format::Csv), Path::new("a.json")), Format::Csv);
    }
}
