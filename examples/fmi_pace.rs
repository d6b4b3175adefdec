//! The FMU at a master's pace (issue 12): case 4 over STOP_TIME (default 10 s), rigid and with 3
//! modes, through the exported FMI functions: `fmi2DoStep` at 1 ms and 10 ms communication steps
//! with every real output read by `fmi2GetReal` after each step, beside the free run (one
//! `Simulation::advance_to`); medians of ROUNDS (default 3), ratios to the free run, internal
//! steps.
//!
//! `cargo run --release --example fmi_pace [-- STOP_TIME [ROUNDS]]`
use std::ffi::CString;
use std::time::Instant;

use touchdown::fmi::*;
use touchdown::vars::{self, vr};
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::Simulation;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A case-4 instance with `modes` through the exported C functions, initialised with stop time
/// `stop`.
///
/// # Safety
/// Calls the FMI functions as an importer would, with valid pointers; the returned component is
/// freed by the caller with `fmi2FreeInstance`.
unsafe fn instance(stop: f64, modes: i32) -> fmi2Component {
    let cb = Box::leak(Box::new(fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }));
    let name = CString::new("pace").unwrap();
    let guid = CString::new(vars::GUID).unwrap();
    let res = CString::new(format!("file://{}", std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources").display())).unwrap();
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), res.as_ptr(), cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetInteger(c, &vr::CASE, 1, &4), fmi2OK);
        assert_eq!(fmi2SetInteger(c, &vr::MODES, 1, &modes), fmi2OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        c
    }
}

/// Wall time of `n` DoSteps of `h`, all real outputs read after each (or all but the joint
/// reactions, which the FMU then does not compute), and the internal steps.
fn fmu_run(stop: f64, modes: i32, h: f64, reactions: bool) -> (f64, i32) {
    let outs: Vec<u32> = vars::VARIABLES
        .iter()
        .filter(|v| v.causality == vars::Causality::Output && v.ty == vars::VarType::Real && (reactions || !v.name.ends_with("JointForce")))
        .map(|v| v.vr)
        .collect();
    let mut vals = vec![0.0; outs.len()];
    let n = (stop / h).round() as usize;
    // SAFETY: valid component from `instance`, freed once; buffers of the right lengths.
    unsafe {
        let c = instance(stop, modes);
        let t0 = Instant::now();
        for i in 0..n {
            assert_eq!(fmi2DoStep(c, i as f64 * h, h, 1), fmi2OK);
            assert_eq!(fmi2GetReal(c, outs.as_ptr(), outs.len(), vals.as_mut_ptr()), fmi2OK);
        }
        let wall = t0.elapsed().as_secs_f64();
        let mut steps = 0;
        assert_eq!(fmi2GetInteger(c, &vr::SOLVER_STEPS, 1, &mut steps), fmi2OK);
        fmi2FreeInstance(c);
        (wall, steps)
    }
}

fn free_run(stop: f64, modes: i32) -> (f64, u64) {
    let mut cfg =
        Config::from_vehicle_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources").join("vehicle.toml")).expect("resources/vehicle.toml");
    cfg.set("case", ParamValue::Integer(4)).unwrap();
    cfg.set("modes", ParamValue::Integer(modes)).unwrap();
    let mut sim = Simulation::new(&cfg.resolve().unwrap()).unwrap();
    let t0 = Instant::now();
    sim.advance_to(stop).unwrap();
    (t0.elapsed().as_secs_f64(), sim.stats().steps)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let stop: f64 = args.next().map(|s| s.parse().expect("STOP_TIME")).unwrap_or(10.0);
    let rounds: usize = args.next().map(|s| s.parse().expect("ROUNDS")).unwrap_or(3);
    println!("case 4, {stop} s, median of {rounds} rounds (rounds interleaved across the runs)");
    println!("| model | run | median wall (s) | / free run | internal steps |");
    println!("|---|---|---|---|---|");
    for modes in [0, 3] {
        let runs = [(1e-3, true), (1e-2, true), (1e-3, false), (1e-2, false)];
        let mut free = Vec::new();
        let mut walls = vec![Vec::new(); runs.len()];
        let (mut s_free, mut steps) = (0, vec![0; runs.len()]);
        for _ in 0..rounds {
            let (w, s) = free_run(stop, modes);
            free.push(w);
            s_free = s;
            for (k, &(h, r)) in runs.iter().enumerate() {
                let (w, s) = fmu_run(stop, modes, h, r);
                walls[k].push(w);
                steps[k] = s;
            }
        }
        let label = if modes == 0 { "rigid".to_string() } else { format!("{modes} modes") };
        let mf = median(free);
        println!("| {label} | free run (one advance_to) | {mf:.3} | 1.00 | {s_free} |");
        for (k, &(h, r)) in runs.iter().enumerate() {
            let m = median(walls[k].clone());
            let what = if r { "all real outputs" } else { "all real outputs but the joint reactions" };
            println!("| {label} | FMU, fmi2DoStep {} ms + fmi2GetReal of {what} | {m:.3} | {:.2} | {} |", h * 1e3, m / mf, steps[k]);
        }
    }
}
