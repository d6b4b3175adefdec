//! The pace of issue 12 in one run, for profiling (callgrind, perf): case 4 advanced by
//! communication steps of H to T_END, the outputs read after each step (`read`), landing on every
//! point (`exact`: the pace before issue 12); prints the integrator's counters and the wall time.
//! `read`: all outputs (`Simulation::outputs`); `base`: all but the joint reactions
//! (`outputs_except_reactions`, what the FMU evaluates unless a reaction is read).
//! `cargo run --release -p touchdown-sim --example pace_probe -- [MODES [H [T_END [read|base [exact]]]]]`
use touchdown_sim::config::Config;
use touchdown_sim::Simulation;
fn main() {
    let mut args = std::env::args().skip(1);
    let modes: i32 = args.next().map(|s| s.parse().unwrap()).unwrap_or(0);
    let h: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(1e-3);
    let t_end: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(10.0);
    let what = args.next().unwrap_or_default();
    let (read, base) = (what == "read", what == "base");
    let exact: bool = args.next().map(|s| s == "exact").unwrap_or(false);
    let mut c = Config::reference();
    c.set_from_str("case", "4").unwrap();
    c.set_from_str("modes", &modes.to_string()).unwrap();
    let setup = c.resolve().unwrap();
    let mut s = Simulation::new(&setup).unwrap();
    let n = (t_end / h).round() as usize;
    let t0 = std::time::Instant::now();
    for i in 1..=n {
        if exact {
            s.advance_exactly_to(i as f64 * h).unwrap();
        } else {
            s.advance_to(i as f64 * h).unwrap();
        }
        if read {
            std::hint::black_box(s.outputs().fn_total);
        }
        if base {
            std::hint::black_box(s.outputs_except_reactions().fn_total);
        }
    }
    println!("modes {modes} h {h}: {} steps {:?} wall {:.3}", s.stats().steps, s.stats(), t0.elapsed().as_secs_f64());
}
