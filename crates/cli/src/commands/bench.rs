//! `touchdown bench`: wall time of the reference cases in one `advance_to`.
use super::*;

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
        return Err(usage(format!("--t-end must be finite and > 0, got {}", opts.t_end)));
    }
    if opts.cases.is_empty() {
        return Err(usage("--cases: no case given"));
    }
    let mut setups = Vec::new();
    for &c in &opts.cases {
        if !(1..=6).contains(&c) {
            return Err(usage(format!("--cases: case {c} is not one of the paper's cases 1..6")));
        }
        setups.push(build_setup(&ModelSpec { case: c, modes: opts.modes, ..Default::default() })?);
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
            let mut sim = Simulation::new(setup).map_err(|e| runtime(format!("case {}: {}", setup.run.case, sim_error_message(&e, setup, true))))?;
            let t0 = Instant::now();
            sim.advance_to(opts.t_end).map_err(|e| runtime(format!("case {}: {e}", setup.run.case)))?;
            walls.push(t0.elapsed().as_secs_f64());
            stats = Some(sim.stats());
        }
        walls.sort_by(f64::total_cmp);
        let n = walls.len();
        let median = if n % 2 == 1 { walls[n / 2] } else { 0.5 * (walls[n / 2 - 1] + walls[n / 2]) };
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

/// Options of `touchdown bench --pace` (issue 12: co-simulation at a master's pace).
#[derive(Clone, Debug, PartialEq)]
pub struct PaceBenchOptions {
    /// The case (the paper's 1..6): exactly one.
    pub cases: Vec<i32>,
    /// Mode counts to time (0: rigid).
    pub modes: Vec<i32>,
    /// Repeats of each run (the median is reported).
    pub repeat: usize,
    /// Simulated time, s.
    pub t_end: f64,
}

/// One way of driving the simulation over `[0, t_end]`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Drive {
    /// One `advance_to(t_end)`.
    Free,
    /// `touchdown run`'s loop: every output recorded every `dt` (exact: landing on the grid).
    Cli { dt: f64, exact: bool },
    /// A master's loop as `fmi2DoStep` + `fmi2GetReal` drive the `Simulation`: advance by `dt`,
    /// evaluate the outputs (exact: landing on every communication point).
    CoSim { dt: f64, exact: bool },
}

impl Drive {
    fn label(&self) -> String {
        let ms = |dt: f64| format!("{} ms", dt * 1e3);
        match *self {
            Drive::Free => "free run (one advance_to)".into(),
            Drive::Cli { dt, exact: false } => format!("CLI, outputs every {}", ms(dt)),
            Drive::Cli { dt, exact: true } => format!("CLI, outputs every {}, --exact-grid", ms(dt)),
            Drive::CoSim { dt, exact: false } => format!("co-simulation at {} (DoStep + all outputs read)", ms(dt)),
            Drive::CoSim { dt, exact: true } => format!("co-simulation at {}, landing on each point (the pace before issue 12)", ms(dt)),
        }
    }
}

fn drive(sim: &mut Simulation, d: Drive, t_end: f64) -> Result<(), CmdError> {
    let fail = |e: SimError| runtime(format!("bench: {e}"));
    match d {
        Drive::Free => sim.advance_to(t_end).map_err(fail),
        Drive::Cli { dt, exact } => {
            let times = output_times(t_end, dt).map_err(|e| usage(format!("--t-end: {e}")))?;
            let (table, failure) = record_outputs(sim, &times, exact, &mut || {});
            std::hint::black_box(&table);
            match failure {
                Some(f) => Err(runtime(format!("bench: {f}"))),
                None => Ok(()),
            }
        }
        Drive::CoSim { dt, exact } => {
            let n = (t_end / dt).round() as usize;
            for i in 1..=n {
                // the master's communication points, as fmi2DoStep computes its target
                let t = (i - 1) as f64 * dt + dt;
                if exact { sim.advance_exactly_to(t) } else { sim.advance_to(t) }.map_err(fail)?;
                std::hint::black_box(sim.outputs());
            }
            Ok(())
        }
    }
}

/// `touchdown bench --pace`: for each mode count, the free run, the CLI with 1 ms outputs, a
/// co-simulation master's loop at 1 ms and 10 ms communication steps, and the two 1 ms runs
/// landing on every grid point (the pace before issue 12), each timed (simulation built outside
/// the timing) `repeat` times; a markdown table with the medians, the ratios to the free run and
/// the integrator's counts.
pub fn pace_bench(opts: &PaceBenchOptions) -> Result<String, CmdError> {
    if opts.repeat == 0 {
        return Err(usage("--repeat must be at least 1"));
    }
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return Err(usage(format!("--t-end must be finite and > 0, got {}", opts.t_end)));
    }
    let case = match opts.cases.as_slice() {
        [c] if (1..=6).contains(c) => *c,
        [c] => return Err(usage(format!("--cases: case {c} is not one of the paper's cases 1..6"))),
        _ => return Err(usage(format!("--pace times one case, --cases gave {:?}", opts.cases))),
    };
    if opts.modes.is_empty() {
        return Err(usage("--modes: no mode count given"));
    }
    let drives = [
        Drive::Free,
        Drive::Cli { dt: 1e-3, exact: false },
        Drive::CoSim { dt: 1e-3, exact: false },
        Drive::CoSim { dt: 1e-2, exact: false },
        Drive::Cli { dt: 1e-3, exact: true },
        Drive::CoSim { dt: 1e-3, exact: true },
    ];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "touchdown bench --pace: case {}, {} s simulated, median of {} repeat(s), {} build\n",
        case,
        opts.t_end,
        opts.repeat,
        if cfg!(debug_assertions) { "debug" } else { "release" }
    );
    s.push_str("| model | run | median wall (s) | min (s) | max (s) | / free run | internal steps | Newton iterations |\n");
    s.push_str("|---|---|---|---|---|---|---|---|\n");
    for &m in &opts.modes {
        let setup = build_setup(&ModelSpec { case, modes: Some(m), ..Default::default() })?;
        let inputs = build_inputs(&ModelSpec { case, modes: Some(m), ..Default::default() })?;
        let mut free = f64::NAN;
        for d in drives {
            let mut walls = Vec::with_capacity(opts.repeat);
            let mut stats = None;
            for _ in 0..opts.repeat {
                let mut sim =
                    Simulation::with_inputs(&setup, inputs).map_err(|e| runtime(format!("case {}: {}", case, sim_error_message(&e, &setup, true))))?;
                let t0 = Instant::now();
                drive(&mut sim, d, opts.t_end)?;
                walls.push(t0.elapsed().as_secs_f64());
                stats = Some(sim.stats());
            }
            walls.sort_by(f64::total_cmp);
            let n = walls.len();
            let median = if n % 2 == 1 { walls[n / 2] } else { 0.5 * (walls[n / 2 - 1] + walls[n / 2]) };
            if d == Drive::Free {
                free = median;
            }
            let st = stats.unwrap_or_default();
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {:.3} | {:.3} | {:.2} | {} | {} |",
                model_label(m),
                d.label(),
                median,
                walls[0],
                walls[n - 1],
                median / free,
                st.steps,
                st.newton_iterations
            );
        }
    }
    Ok(s)
}
