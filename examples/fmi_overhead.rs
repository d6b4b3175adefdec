//! Measure the FMI layer's overhead: mean time per `fmi2DoStep` at 1 ms communication steps over
//! 10 s of case 4 (rigid, as the overhead is per call), beside the `Simulation` API
//! advanced over the same grid; and the time of a state get/set round trip and of a
//! serialize/deserialize round trip.
//!
//! `cargo run --release --example fmi_overhead [-- STOP_TIME [ROUNDS]]`
//! Each of the two stepping loops runs ROUNDS times (default 3), alternating; the minimum is
//! reported (the machine is shared: the minimum is the least disturbed run).
use std::ffi::CString;
use std::time::Instant;

use touchdown::fmi::*;
use touchdown::vars::{self, vr};
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::Simulation;

/// The case-4 rigid simulation through the `Simulation` API.
fn api_sim() -> Simulation {
    let mut cfg =
        Config::from_vehicle_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources").join("vehicle.toml")).expect("resources/vehicle.toml");
    cfg.set("case", ParamValue::Integer(4)).unwrap();
    cfg.set("modes", ParamValue::Integer(0)).unwrap(); // rigid: the overhead is per call
    Simulation::new(&cfg.resolve().unwrap()).unwrap()
}

/// Seconds per step of `Simulation::advance_to` and of `fmi2DoStep` over `n` steps of `h`,
/// the two interleaved step by step (so that the machine's load drifts affect both alike), in
/// alternating order (so that neither always runs on caches warmed by the other). Checks that
/// both did the same work (same internal steps, bit-identical outputs).
fn interleaved_run(n: usize, h: f64) -> (f64, f64) {
    let mut sim = api_sim();
    let (mut api, mut fmi) = (0.0, 0.0);
    // SAFETY: valid component from `instance`, freed once.
    unsafe {
        let c = instance(n as f64 * h);
        for i in 0..n {
            let api_step = |sim: &mut Simulation| {
                let t0 = Instant::now();
                // the target fmi2DoStep computes from (currentCommunicationPoint, step size)
                sim.advance_to(i as f64 * h + h).unwrap();
                t0.elapsed().as_secs_f64()
            };
            let fmi_step = || {
                let t0 = Instant::now();
                assert_eq!(fmi2DoStep(c, i as f64 * h, h, 1), fmi2OK);
                t0.elapsed().as_secs_f64()
            };
            if i % 2 == 0 {
                api += api_step(&mut sim);
                fmi += fmi_step();
            } else {
                fmi += fmi_step();
                api += api_step(&mut sim);
            }
        }
        let mut z = [0.0; 2];
        assert_eq!(fmi2GetReal(c, [vr::BODY_Z, vr::BODY_VZ].as_ptr(), 2, z.as_mut_ptr()), fmi2OK);
        let mut steps = 0;
        assert_eq!(fmi2GetInteger(c, &vr::SOLVER_STEPS, 1, &mut steps), fmi2OK);
        let o = sim.outputs();
        assert_eq!(steps as u64, o.solver_steps, "same internal steps");
        assert_eq!([z[0].to_bits(), z[1].to_bits()], [o.body_pos[2].to_bits(), o.body_vel[2].to_bits()], "same results");
        fmi2FreeInstance(c);
    }
    (api / n as f64, fmi / n as f64)
}

/// A case-4 rigid instance through the exported C functions, initialised with stop time `stop`.
///
/// # Safety
/// Calls the FMI functions as an importer would, with valid pointers; the returned component is
/// freed by the caller with `fmi2FreeInstance`.
unsafe fn instance(stop: f64) -> fmi2Component {
    let cb = Box::leak(Box::new(fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }));
    let name = CString::new("bench").unwrap();
    let guid = CString::new(vars::GUID).unwrap();
    let res = CString::new(format!("file://{}", std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources").display())).unwrap();
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), res.as_ptr(), cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetInteger(c, &vr::CASE, 1, &4), fmi2OK);
        assert_eq!(fmi2SetInteger(c, &vr::MODES, 1, &0), fmi2OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        c
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let stop: f64 = args.next().map(|s| s.parse().expect("STOP_TIME")).unwrap_or(10.0);
    let rounds: usize = args.next().map(|s| s.parse().expect("ROUNDS")).unwrap_or(3);
    let h = 1e-3;
    let n = (stop / h).round() as usize;

    let (mut api, mut fmi) = (f64::INFINITY, f64::INFINITY);
    let (mut api_all, mut fmi_all) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (a, f) = interleaved_run(n, h);
        api = api.min(a);
        fmi = fmi.min(f);
        api_all.push(a * 1e6);
        fmi_all.push(f * 1e6);
    }

    // SAFETY (whole block): the FMI functions are called as an importer would, with valid pointers.
    unsafe {
        let c = instance(stop.max(2.0));
        // a state in contact with history: 2 s into case 4
        for i in 0..2000 {
            assert_eq!(fmi2DoStep(c, i as f64 * h, h, 1), fmi2OK);
        }
        let outs: Vec<u32> = vars::VARIABLES.iter().filter(|v| v.causality == vars::Causality::Output && v.ty == vars::VarType::Real).map(|v| v.vr).collect();
        let mut vals = vec![0.0; outs.len()];
        let reps = 2000;
        let t0 = Instant::now();
        for _ in 0..reps {
            fmi2GetReal(c, outs.as_ptr(), outs.len(), vals.as_mut_ptr());
        }
        let get = t0.elapsed().as_secs_f64() / reps as f64;

        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2OK);
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2OK);
        }
        let get_state = t0.elapsed().as_secs_f64() / reps as f64;
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2SetFMUstate(c, st), fmi2OK);
        }
        let set_state = t0.elapsed().as_secs_f64() / reps as f64;
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2OK);
            assert_eq!(fmi2SetFMUstate(c, st), fmi2OK);
        }
        let getset = t0.elapsed().as_secs_f64() / reps as f64;
        let mut size = 0usize;
        let mut buf = Vec::new();
        let mut st2: fmi2FMUstate = std::ptr::null_mut();
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(c, st, &mut size), fmi2OK);
            buf.resize(size, 0);
            assert_eq!(fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), size), fmi2OK);
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), size, &mut st2), fmi2OK);
            assert_eq!(fmi2SetFMUstate(c, st2), fmi2OK);
        }
        let serde = t0.elapsed().as_secs_f64() / reps as f64;
        // the pieces
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(c, st, &mut size), fmi2OK);
            assert_eq!(fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), size), fmi2OK);
        }
        let ser = t0.elapsed().as_secs_f64() / reps as f64;
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), size, &mut st2), fmi2OK);
        }
        let de = t0.elapsed().as_secs_f64() / reps as f64;
        let t0 = Instant::now();
        for _ in 0..reps {
            assert_eq!(fmi2SetFMUstate(c, st2), fmi2OK);
        }
        let set2 = t0.elapsed().as_secs_f64() / reps as f64;
        assert_eq!(fmi2FreeFMUstate(c, &mut st), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut st2), fmi2OK);
        fmi2FreeInstance(c);

        let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ");
        println!("case 4 (rigid), {n} communication steps of {h} s, min of {rounds} rounds (API and FMI interleaved step by step)");
        println!("Simulation::advance_to  {:10.3} us/step   (rounds: {})", api * 1e6, fmt(&api_all));
        println!("fmi2DoStep              {:10.3} us/step   (rounds: {})", fmi * 1e6, fmt(&fmi_all));
        println!("FMI overhead            {:10.3} us/step = {:+.2} %", (fmi - api) * 1e6, 100.0 * (fmi - api) / api);
        println!("fmi2GetReal, {} outputs {:10.3} us", outs.len(), get * 1e6);
        println!("fmi2GetFMUstate         {:10.3} us (reusing the state object)", get_state * 1e6);
        println!("fmi2SetFMUstate         {:10.3} us", set_state * 1e6);
        println!("get + set FMU state     {:10.3} us", getset * 1e6);
        println!("get + size + serialize + deserialize + set ({size} bytes) {:10.3} us", serde * 1e6);
        println!("  of which get + size + serialize {:10.3} us, deserialize {:10.3} us, set {:10.3} us", ser * 1e6, de * 1e6, set2 * 1e6);
    }
}
