//! `touchdown system-modes`: the linearised vibration modes of the assembled vehicle at a time of
//! a landing (`model::linear`), as a markdown table.
use std::fmt::Write as _;

use crate::commands::{build_inputs, build_setup, runtime, usage, CmdError, ModelSpec};
use touchdown_model::linear::{part_shares, system_modes};
use touchdown_sim::Simulation;

/// Options of `touchdown system-modes`.
#[derive(Clone, Debug)]
pub struct SystemModesOptions {
    /// Case, mode count, `--set`s and vehicle file.
    pub spec: ModelSpec,
    /// Time of the linearisation, s (the landing is simulated up to it).
    pub at: f64,
    /// Modes above this frequency are not listed, Hz.
    pub max_freq: f64,
}

/// Run the case to `at`, linearise, and return the table.
pub fn run(opts: &SystemModesOptions) -> Result<String, CmdError> {
    if !(opts.at.is_finite() && opts.at >= 0.0) {
        return Err(usage(format!("--at {}: must be a finite time >= 0", opts.at)));
    }
    if !(opts.max_freq.is_finite() && opts.max_freq > 0.0) {
        return Err(usage(format!("--max-freq {}: must be a positive frequency", opts.max_freq)));
    }
    let setup = build_setup(&opts.spec)?;
    let inputs = build_inputs(&opts.spec)?;
    let mut sim = Simulation::with_inputs(&setup, inputs).map_err(|e| runtime(format!("cannot build the model: {e}")))?;
    sim.advance_to(opts.at).map_err(|e| runtime(format!("case {}: {e}", setup.run.case)))?;
    let sm = system_modes(sim.lander(), sim.step_state()).map_err(|e| runtime(format!("linearisation at t = {} s: {e}", opts.at)))?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "touchdown system-modes: case {}, {} modes per flexible body, linearised at t = {} s: {} degrees of freedom, {} oscillatory modes ({} up to {} Hz), {} real eigenvalues\n",
        setup.run.case,
        setup.run.modes,
        opts.at,
        sm.dof,
        sm.modes.len(),
        sm.modes.iter().filter(|m| m.freq_hz <= opts.max_freq).count(),
        opts.max_freq,
        sm.real_eigenvalues
    );
    let _ = writeln!(s, "| # | frequency (Hz) | damping ratio | kinetic energy: cabin / main struts / spring rods / aux parts | legs moving (share) |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (i, m) in sm.modes.iter().enumerate().filter(|(_, m)| m.freq_hz <= opts.max_freq) {
        let (p, l) = part_shares(m);
        let legs: Vec<String> = (0..4).filter(|&k| l[k] >= 0.05).map(|k| format!("{} ({:.0} %)", k + 1, 100.0 * l[k])).collect();
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.4} | {:.0} / {:.0} / {:.0} / {:.0} % | {} |",
            i + 1,
            m.freq_hz,
            m.damping_ratio,
            100.0 * p[0],
            100.0 * p[1],
            100.0 * p[2],
            100.0 * p[3],
            if legs.is_empty() { "-".into() } else { legs.join(", ") }
        );
    }
    Ok(s)
}
