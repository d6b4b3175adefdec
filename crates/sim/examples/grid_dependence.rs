//! Measure the dependence of results on the communication (output) grid: FnTotal at t = 0.5 s
//! and at the end for communication steps h = 0.1, 1, 10, 50 ms and one step to the end.
//! `cargo run --release -p touchdown-sim --example grid_dependence [-- MODES TOL MAXSTEP T_END]`
use touchdown_sim::config::Config;
use touchdown_sim::Simulation;

fn main() {
    let mut args = std::env::args().skip(1);
    let modes: i32 = args.next().map(|s| s.parse().unwrap()).unwrap_or(3);
    let tol: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(1e-6);
    let max_step: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(1e-2);
    let t_end: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(10.0);
    let hs: Vec<f64> = args.next().map(|s| s.split(',').map(|x| x.parse().unwrap()).collect()).unwrap_or(vec![1e-4, 1e-3, 1e-2, 5e-2, t_end]);
    let mut c = Config::reference();
    c.set_from_str("modes", &modes.to_string()).unwrap();
    c.set_from_str("solver.tolerance", &tol.to_string()).unwrap();
    c.set_from_str("solver.maxStep", &max_step.to_string()).unwrap();
    let setup = c.resolve().unwrap();
    for h in hs {
        let mut s = Simulation::new(&setup).unwrap();
        let n = (t_end / h).round() as usize;
        let mut f05 = f64::NAN;
        let t0 = std::time::Instant::now();
        for i in 1..=n {
            let t = i as f64 * h;
            s.advance_to(t).unwrap();
            if (t - 0.5).abs() < 1e-9 {
                f05 = s.outputs().fn_total;
            }
        }
        println!(
            "modes {modes} tol {tol:e} maxStep {max_step:e} h {h:e}: FnTotal(0.5) {f05:.3} FnTotal({t_end}) {:.3} steps {} wall {:.2}",
            s.outputs().fn_total,
            s.stats().steps,
            t0.elapsed().as_secs_f64()
        );
    }
}
