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
