//! `touchdown`: command line of the four-legged rocket landing simulation (see docs/cli.md).
//!
//! This file only parses the command line (clap) and maps results to exit codes; the commands
//! themselves are `touchdown_cli::commands`. Exit codes: 0 success, 1 runtime failure, 2 usage or
//! bad input.
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use touchdown_cli::commands::{self, CmdError, Format, ModelSpec};
use touchdown_cli::modal;

/// Simulate the vertical landing of a four-legged reusable rocket (flexible-rigid multibody model
/// of Li et al., Aerospace 2025, 12(4), 280).
#[derive(Parser, Debug)]
#[command(
    name = "touchdown",
    version,
    about,
    long_about = "Simulate the vertical landing of a four-legged reusable rocket (flexible-rigid \
                  multibody model of Li et al., Aerospace 2025, 12(4), 280).\n\n\
                  Exit codes: 0 success, 1 runtime failure (the simulation could not be built or \
                  failed while integrating, results could not be written), 2 usage error or bad \
                  input (options, parameters, input files).",
    after_help = "Run `touchdown <COMMAND> --help` for the options of a command. Documentation: docs/cli.md"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate one landing and write its outputs (CSV or JSON).
    #[command(
        long_about = "Simulate one landing and write every output of interface.md at a fixed \
                      output interval, as CSV (header `time` then the output names; see `touchdown \
                      outputs`) or JSON. Parameters start from the reference vehicle (or --vehicle) \
                      and the case's defaults; --modes and each --set override them. A one-line \
                      summary (samples, internal steps, wall time, energy residual) goes to \
                      standard error.\n\n\
                      Cases 2-6 default to flexible struts (5 or 3 modes per flexible body); \
                      `--modes 0` runs any case rigid.",
        after_help = "Examples:\n  touchdown run --case 1 --out case1.csv\n  touchdown run --case 4 --modes 0 --t-end 3 --dt 0.005 --set wind.enable=false --out c4.json\n  touchdown run --case 0 --modes 0 --set init.vz=-2.45 --set contact.muDynamic=0.3 --out custom.csv"
    )]
    Run(RunArgs),
    /// Run the paper's six cases; write CSVs, summary.md and the paper's figures.
    #[command(
        long_about = "Run the paper's six cases (vehicle.md section 10) one after the other with a \
                      progress bar, and write into the output folder: case<N>.csv for each run, \
                      summary.md (the model each run used, landing mode, peak loads, settling) and \
                      the paper's figures (SVG and PNG) that the runs allow. Each case uses its own \
                      mode count unless --modes is given (and case 2 also runs with N = 1, 3, 10 \
                      for the mode study). Cases that cannot run are reported (exit code 1) and the \
                      others are still written.",
        after_help = "Examples:\n  touchdown cases --modes 0\n  touchdown cases --modes 0 --t-end 2 --dt 0.002 --out-dir out/short --quiet"
    )]
    Cases(CasesArgs),
    /// Landing-stability envelope: many landings from a plan (grid, Monte Carlo, Latin
    /// hypercube, boundary search), classified, tabulated, summarised and drawn.
    #[command(
        long_about = "Run the landings of a plan file (TOML, docs/envelope.md): a full-factorial grid, \
                      a Monte Carlo or Latin-hypercube sample (seeded), or a boundary search by \
                      bisection along one parameter at each point of a grid of the others. Each \
                      landing is classified (stable, tipped_over, bottomed, leg_overload, \
                      excessive_slide, solver_failure) and written as a row of landings.csv as it \
                      finishes; a rerun skips the landings already in the table. At the end: \
                      summary.md and summary.json (probability of a stable landing with its Wilson \
                      95 % interval, counts, worst cases, parameter ranking) and the figures \
                      (outcome maps with the stability boundary and margin contours, histograms, \
                      ranking).",
        after_help = "Examples:\n  touchdown envelope examples/envelope/velocity_level.toml --out-dir out/env --jobs 2\n  touchdown envelope examples/envelope/case4_monte_carlo.toml --out-dir out/mc --jobs 2"
    )]
    Envelope(EnvelopeArgs),
    /// Linearised vibration modes of the assembled vehicle at a time of a landing.
    #[command(
        name = "system-modes",
        long_about = "Simulate a case up to --at, linearise the equations of motion there (mass, \
                      stiffness and damping by central differences of the residual, restricted to \
                      the constraints' null space) and list the vibration modes of the assembled \
                      vehicle: undamped frequency, damping ratio, and the bodies that carry the \
                      mode's kinetic energy. Read a spectrum of body.az or of a joint force against \
                      it; use a settled time (the default 5 s) for the ringing after the landing. \
                      Documentation: docs/flexible-bodies.md.",
        after_help = "Examples:\n  touchdown system-modes --case 2\n  touchdown system-modes --case 4 --modes 3 --at 8 --max-freq 200\n  touchdown system-modes --case 1 --at 0 --set init.clearance=0.5"
    )]
    SystemModes(SystemModesArgs),
    /// Fit the thrust-aftereffect profile to measured data (paper eq. 1, Fig. 3).
    #[command(
        name = "fit-thrust",
        long_about = "Fit f(t) = p0 + sum_i p_i tanh(alpha_i t + beta_i) (three stages) to a \
                      two-column CSV of time (s) and normalised thrust (header line optional) by \
                      Levenberg-Marquardt. Prints the parameters, each stage's drop time, the RMS \
                      residual and f(0) as TOML comment lines, then writes the [thrust.profile] table \
                      of the vehicle file format (docs/vehicle-file.md) to --out, or to standard \
                      output after the report (the whole output is then valid TOML).",
        after_help = "Example:\n  touchdown fit-thrust resources/data/thrust_aftereffect_measured.csv --out profile.toml --plot fig03.svg"
    )]
    FitThrust(FitArgs),
    /// Time the simulation of each case (run with a release build).
    #[command(
        long_about = "Benchmark: for each case (with its own model unless --modes is given), build the simulation (not timed) and time one \
                      advance_to(t-end) call; report the median, min and max wall time over the \
                      repeats and the integrator's counters (steps, rejected steps, Newton iterations, \
                      matrix factorizations) as a markdown table. Build with --release \
                      (`cargo run --release -- bench`) for meaningful numbers.",
        after_help = "Example:\n  cargo run --release -- bench --repeat 3\n  touchdown bench --cases 1,4 --repeat 5 --t-end 2"
    )]
    Bench(BenchArgs),
    /// Write the flexible parts' modal data files (main strut, spring rod, auxiliary struts).
    #[command(
        long_about = "Write the modal data touchdown computes for the three flexible parts of a leg \
                      (FE models of vehicle.md section 9, mass-tuned to the vehicle's legs.*, \
                      Craig-Bampton reduction keeping every interface constraint mode and --modes \
                      fixed-interface modes, orthonormalised: 6 + N, 6 + N and 12 + N modes) as \
                      modal data files (docs/modal-file.md): \
                      main_strut.toml, spring_rod.toml and aux_strut.toml in --out-dir. Each is in \
                      the frame the lander uses (origin at the part's centre of mass, axes of B for \
                      the leg at azimuth 0), so a vehicle file whose [flex.main_strut], \
                      [flex.spring_rod] and [flex.aux_strut] tables set modal_file to them \
                      reproduces the built-in model (with the default 20 for every modes and basis; \
                      with --modes N for modes = N). \
                      Prints the parts' natural frequencies. modal_file keys of --vehicle are \
                      ignored (the FE models are always used).",
        after_help = "Examples:\n  touchdown modal --out-dir modal\n  touchdown modal --out-dir modal5 --modes 5 --vehicle my_vehicle.toml"
    )]
    Modal(ModalArgs),
    /// Package an FMU (zip): modelDescription.xml from the variable table, the binaries,
    /// resources/ and documentation/index.html.
    #[command(
        long_about = "Package an FMU archive from its variable table and its built libraries: \
                      modelDescription.xml (generated from the table, as the FMU's build script \
                      does), one binary per platform folder (each checked to be a shared library \
                      of that platform and to carry the table's GUID; an x86-64 ELF with debug \
                      information is stripped of it), the resources directory as resources/, and \
                      documentation/index.html (the template filled with the variables, the GUID, \
                      the platforms and the resource files). Without options: touchdown.fmu from \
                      target/release/libtouchdown.so into target/fmu/touchdown.fmu.",
        after_help = "Examples:\n  cargo build --release --workspace && touchdown package\n  touchdown package --out target/cross/touchdown.fmu --binary linux64=stage/linux64/touchdown.so --binary aarch64-linux=stage/aarch64-linux/touchdown.so --binary win64=stage/win64/touchdown.dll\n  touchdown package --table crates/deckmotion/variables.toml --doc crates/deckmotion-fmu/documentation.html --binary linux64=target/release/libdeckmotion.so"
    )]
    Package(PackageArgs),
    /// List the parameters accepted by `run --set NAME=VALUE` (type, unit, default, description).
    Params,
    /// List the output columns written by `run` (name and unit).
    Outputs,
    /// Landings at many phases of a ship's deck motion in a sea state (docs/deck-landing.md).
    #[command(
        name = "deck-study",
        long_about = "Touch down at many phases of a ship's deck motion: for each sea (--sea \
                      NAME:HS:TP:HEADING, default the worked study's sea states 4 and 5 in head \
                      and beam seas) the deck motion of touchdown-deckmotion (default: the 90 m x 50 m \
                      landing barge [assumed]) drives the simulation's deck inputs every --dt; each \
                      landing starts with the lowest footpad on the deck. Writes deck_study.csv (deck \
                      heave velocity, roll and pitch at touchdown, peak 5 ms leg load, minimum \
                      stability margin, outcome), deck_study.md (RMS deck motion against STANAG \
                      4154's limits, outcome counts) and three figures (SVG and PNG).",
        after_help = "Examples:\n  touchdown deck-study --jobs 2\n  touchdown deck-study --sea 'SS5 quartering:3.25:9.7:135' --phases 24 --deck-set ship.speed=3\n  touchdown deck-study --deck-set ship.rao=my_ship.csv --deck-set lever.x=-30"
    )]
    DeckStudy(DeckStudyArgs),
}

#[derive(Args, Debug)]
struct DeckStudyArgs {
    /// Output folder (created if missing).
    #[arg(long = "out-dir", value_name = "DIR", default_value = "out/deck")]
    out_dir: PathBuf,
    /// A sea `NAME:HS:TP:HEADING` (m, s, deg; heading = direction the waves travel relative to the
    /// bow: 180 head, 90 beam), repeatable. Default: SS4 (1.88 m, 8.8 s) and SS5 (3.25 m, 9.7 s),
    /// head and beam.
    #[arg(long = "sea", value_name = "NAME:HS:TP:HEADING")]
    seas: Vec<String>,
    /// Landings per sea.
    #[arg(long, value_name = "N", default_value_t = 24)]
    phases: usize,
    /// Motion time of the first touchdown, s (after the deck motion's start ramp).
    #[arg(long = "t-first", value_name = "T", default_value_t = 60.0)]
    t_first: f64,
    /// Motion time between touchdowns, s.
    #[arg(long, value_name = "T", default_value_t = 7.3)]
    spacing: f64,
    /// Simulated time per landing, s.
    #[arg(long = "t-land", value_name = "T", default_value_t = 3.0)]
    t_land: f64,
    /// Communication step: deck input update and load-averaging window, s.
    #[arg(long, value_name = "DT", default_value_t = 5e-3)]
    dt: f64,
    /// Case whose vehicle and initial state land (vehicle.md section 10).
    #[arg(long, value_name = "N", default_value_t = 1)]
    case: i32,
    /// Modes per flexible body (0 = rigid).
    #[arg(long, value_name = "M", default_value_t = 0)]
    modes: i32,
    /// A deckmotion parameter NAME=VALUE (crates/deckmotion/variables.toml), repeatable.
    #[arg(long = "deck-set", value_name = "NAME=VALUE")]
    deck_sets: Vec<String>,
    /// Landings in parallel (the results do not depend on it).
    #[arg(long, value_name = "N", default_value_t = 1)]
    jobs: usize,
    #[command(flatten)]
    model: ModelArgs,
}

fn parse_sea(s: &str) -> Result<commands::deck_study::SeaCase, CmdError> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || CmdError::Usage(format!("--sea {s}: expected NAME:HS:TP:HEADING (m, s, deg)"));
    if parts.len() != 4 {
        return Err(bad());
    }
    let num = |t: &str| t.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(bad);
    Ok(commands::deck_study::SeaCase { name: parts[0].to_string(), hs: num(parts[1])?, tp: num(parts[2])?, heading: num(parts[3])? })
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FormatArg {
    /// Comma-separated values, one header line.
    Csv,
    /// One JSON object {"units": {...}, "columns": {...}}.
    Json,
}

/// Model selection shared by `run` and `cases`.
#[derive(Args, Debug)]
struct ModelArgs {
    /// Override a parameter, e.g. `--set contact.stiffness=2e8` (repeatable; applied last, so it
    /// wins over --case/--modes), or give an input its value from t = 0, e.g. `--set deck.z=0.2`
    /// (the vehicle starts init.clearance above that deck). Names: `touchdown params`; inputs:
    /// thrust.command, thrust.cutoff, deck.x/y/z/roll/pitch/yaw/vx/vy/vz/wx/wy/wz, wind.speed,
    /// wind.direction.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// Base vehicle description file (TOML, docs/vehicle-file.md) instead of the compiled-in
    /// reference vehicle.
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
}

/// Model and time options shared by `run` and `cases`.
#[derive(Args, Debug)]
struct SimArgs {
    /// Modes per flexible body (0 = rigid): fixed-interface modes on top of the interface constraint modes (or the lowest modes with flex.basis = "lowest"). Default: each case's own.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    modes: Option<i32>,
    /// End time of the simulation, s.
    #[arg(long = "t-end", value_name = "T", default_value_t = 10.0, allow_negative_numbers = true)]
    t_end: f64,
    /// Output interval, s (the end time is always written too).
    #[arg(long, value_name = "DT", default_value_t = 1e-3, allow_negative_numbers = true)]
    dt: f64,
    /// Land the integrator exactly on every output time (internal steps shortened or split to
    /// end on the grid). Default: the integrator steps at its own pace and the outputs at the
    /// grid times come from each step's interpolant (faster; the internal steps do not depend
    /// on --dt; the two agree within the tolerance).
    #[arg(long = "exact-grid")]
    exact_grid: bool,
}

#[derive(Args, Debug)]
struct RunArgs {
    /// Case: 0 = custom (interface.md defaults), 1..6 = the paper's cases (vehicle.md section 10).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    case: i32,
    #[command(flatten)]
    sim: SimArgs,
    #[command(flatten)]
    model: ModelArgs,
    /// Output format. Default: json when --out ends in .json, else csv.
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Output file.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct CasesArgs {
    /// Output folder (created if missing).
    #[arg(long = "out-dir", value_name = "DIR", default_value = "out")]
    out_dir: PathBuf,
    #[command(flatten)]
    sim: SimArgs,
    /// No progress bar and no per-case lines (only the final report).
    #[arg(long)]
    quiet: bool,
    /// Runs in parallel, each on its own thread with its own simulation (the results do not
    /// depend on it). Default: 1.
    #[arg(long, value_name = "N", default_value_t = 1)]
    jobs: usize,
    #[command(flatten)]
    model: ModelArgs,
}

#[derive(Args, Debug)]
struct EnvelopeArgs {
    /// The plan file (TOML, docs/envelope.md).
    #[arg(value_name = "PLAN.toml")]
    plan: PathBuf,
    /// Output folder (created if missing; an existing table of the same plan is resumed).
    #[arg(long = "out-dir", value_name = "DIR")]
    out_dir: PathBuf,
    /// Landings in parallel, each worker thread with its own simulations (the table does not
    /// depend on it).
    #[arg(long, value_name = "N", default_value_t = 1)]
    jobs: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Discard an existing table in the output folder instead of resuming it.
    #[arg(long)]
    restart: bool,
    /// Simulate at most N new landings, then stop (rerun to continue).
    #[arg(long, value_name = "N")]
    limit: Option<usize>,
}

#[derive(Args, Debug)]
struct SystemModesArgs {
    /// Case: 0 = custom (interface.md defaults), 1..6 = the paper's cases (vehicle.md section 10).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    case: i32,
    /// Modes per flexible body (0 = rigid): fixed-interface modes on top of the interface constraint modes (or the lowest modes with flex.basis = "lowest"). Default: the case's own.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    modes: Option<i32>,
    /// Time of the linearisation, s (the landing is simulated up to it).
    #[arg(long, value_name = "T", default_value_t = 5.0, allow_negative_numbers = true)]
    at: f64,
    /// List the modes up to this frequency, Hz.
    #[arg(long = "max-freq", value_name = "F", default_value_t = 500.0, allow_negative_numbers = true)]
    max_freq: f64,
    #[command(flatten)]
    model: ModelArgs,
}

#[derive(Args, Debug)]
struct FitArgs {
    /// Two-column CSV: time (s), normalised thrust.
    #[arg(value_name = "FILE.csv")]
    input: PathBuf,
    /// Write the [thrust.profile] TOML snippet here instead of standard output.
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
    /// Plot data, fit and residual (paper Fig. 3); .svg or .png.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ModalArgs {
    /// Output folder for main_strut.toml, spring_rod.toml, aux_strut.toml (created if missing).
    #[arg(long = "out-dir", value_name = "DIR")]
    out_dir: PathBuf,
    /// Fixed-interface modes per part (on top of its interface constraint modes), 1 to 20.
    #[arg(long, value_name = "N", default_value_t = modal::DEFAULT_MODES as i32, allow_negative_numbers = true)]
    modes: i32,
    /// Vehicle description file (TOML, docs/vehicle-file.md) instead of the compiled-in
    /// reference vehicle.
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct PackageArgs {
    /// The archive to write [default: target/fmu/<modelIdentifier>.fmu].
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// A platform folder and its library, FOLDER=LIB (repeatable; folders linux64, aarch64-linux,
    /// win64, x86_64-linux, x86_64-windows) [default: linux64=target/release/lib<modelIdentifier>.so].
    #[arg(long = "binary", value_name = "FOLDER=LIB", value_parser = parse_binary)]
    binaries: Vec<(String, PathBuf)>,
    /// The model's variable table [default: modelDescription/variables.toml, touchdown's].
    #[arg(long, value_name = "FILE")]
    table: Option<PathBuf>,
    /// The documentation page's template [default: documentation.html beside the table].
    #[arg(long, value_name = "FILE")]
    doc: Option<PathBuf>,
    /// The resources directory, packaged as resources/ [default: resources/ for touchdown's
    /// table, none for another table].
    #[arg(long, value_name = "DIR")]
    resources: Option<PathBuf>,
    /// The FMU's version in modelDescription.xml [default: this build's].
    #[arg(long = "fmu-version", value_name = "VERSION")]
    fmu_version: Option<String>,
}

fn parse_binary(s: &str) -> Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((f, p)) if !f.is_empty() && !p.is_empty() => Ok((f.to_string(), PathBuf::from(p))),
        _ => Err(format!("`{s}`: expected FOLDER=LIB, e.g. win64=target/x86_64-pc-windows-gnu/release/touchdown.dll")),
    }
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Cases to time, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "N,...", default_value = "1,2,3,4,5,6")]
    cases: Vec<i32>,
    /// Repeats per case; the median is reported.
    #[arg(long, value_name = "N", default_value_t = 5)]
    repeat: usize,
    /// Deformation modes per flexible body for every case (0 = rigid). Default: each case's own
    /// (case 1 rigid, case 2 five modes, cases 3-6 three).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    modes: Option<i32>,
    /// Co-simulation pace (issue 12): for one case (default 4), rigid and with 3 modes unless
    /// --modes is given, time the free run, the CLI with 1 ms outputs, a master's loop at 1 ms and
    /// 10 ms communication steps, and the 1 ms runs landing on every point (the pace before).
    #[arg(long)]
    pace: bool,
    /// Simulated time per run, s.
    #[arg(long = "t-end", value_name = "T", default_value_t = 10.0, allow_negative_numbers = true)]
    t_end: f64,
}

fn format_of(f: Option<FormatArg>) -> Option<Format> {
    f.map(|f| match f {
        FormatArg::Csv => Format::Csv,
        FormatArg::Json => Format::Json,
    })
}

fn dispatch(cmd: Command) -> Result<(), CmdError> {
    match cmd {
        Command::Run(a) => {
            let line = commands::run(&commands::RunOptions {
                model: ModelSpec { case: a.case, modes: a.sim.modes, sets: a.model.sets, vehicle: a.model.vehicle },
                t_end: a.sim.t_end,
                dt: a.sim.dt,
                format: format_of(a.format),
                out: a.out,
                exact_grid: a.sim.exact_grid,
            })?;
            eprintln!("{line}");
        }
        Command::Cases(a) => {
            let report = commands::cases(&commands::CasesOptions {
                out_dir: a.out_dir,
                modes: a.sim.modes,
                t_end: a.sim.t_end,
                dt: a.sim.dt,
                quiet: a.quiet,
                jobs: a.jobs,
                sets: a.model.sets,
                vehicle: a.model.vehicle,
                exact_grid: a.sim.exact_grid,
            })?;
            eprintln!("{report}");
        }
        Command::Envelope(a) => {
            let r = commands::envelope(&commands::EnvelopeOptions {
                plan: a.plan,
                out_dir: a.out_dir,
                jobs: a.jobs,
                quiet: a.quiet,
                restart: a.restart,
                limit: a.limit,
            })?;
            eprintln!("{}", r.text);
        }
        Command::FitThrust(a) => {
            let to_stdout = a.out.is_none();
            let r = commands::fit(&commands::FitOptions { input: a.input, out: a.out.clone(), plot: a.plot })?;
            print!("{}", r.report);
            if to_stdout {
                print!("\n{}", r.toml);
            } else if let Some(o) = a.out {
                println!("# wrote {}", o.display());
            }
        }
        Command::Bench(a) => {
            let t = if a.pace {
                // One case: the one given, case 4 by default (the --cases default is all six).
                let cases = if a.cases == [1, 2, 3, 4, 5, 6] { vec![4] } else { a.cases };
                commands::pace_bench(&commands::PaceBenchOptions {
                    cases,
                    modes: match a.modes {
                        Some(m) => vec![m],
                        None => vec![0, 3],
                    },
                    repeat: a.repeat,
                    t_end: a.t_end,
                })?
            } else {
                commands::bench(&commands::BenchOptions { cases: a.cases, repeat: a.repeat, modes: a.modes, t_end: a.t_end })?
            };
            print!("{t}");
        }
        Command::SystemModes(a) => {
            let t = touchdown_cli::system_modes::run(&touchdown_cli::system_modes::SystemModesOptions {
                spec: commands::ModelSpec { case: a.case, modes: a.modes, sets: a.model.sets, vehicle: a.model.vehicle },
                at: a.at,
                max_freq: a.max_freq,
            })?;
            print!("{t}");
        }
        Command::Modal(a) => {
            let r = modal::modal(&modal::ModalOptions { out_dir: a.out_dir, modes: Some(a.modes), vehicle: a.vehicle })?;
            for line in &r.status {
                eprintln!("{line}");
            }
            print!("{}", r.table);
        }
        Command::Package(a) => {
            let out = touchdown_cli::package::package(&touchdown_cli::package::PackageOptions {
                table: a.table,
                doc: a.doc,
                resources: a.resources,
                binaries: a.binaries,
                out: a.out,
                version: a.fmu_version,
            })?;
            println!("wrote {}", out.display());
        }
        Command::Params => print!("{}", commands::params_table()),
        Command::Outputs => print!("{}", commands::outputs_table()),
        Command::DeckStudy(a) => {
            let seas =
                if a.seas.is_empty() { commands::deck_study::SeaCase::worked() } else { a.seas.iter().map(|s| parse_sea(s)).collect::<Result<_, _>>()? };
            let r = commands::deck_study(&commands::DeckStudyOptions {
                out_dir: a.out_dir,
                seas,
                phases: a.phases,
                t_first: a.t_first,
                spacing: a.spacing,
                t_land: a.t_land,
                dt: a.dt,
                jobs: a.jobs,
                model: ModelSpec { case: a.case, modes: Some(a.modes), sets: a.model.sets, vehicle: a.model.vehicle },
                deck_sets: a.deck_sets,
            })?;
            print!("{}", r.summary);
            for p in &r.written {
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        // clap prints help/version (exit 0) and usage errors (exit 2) itself.
        Err(e) => e.exit(),
    };
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("touchdown: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
