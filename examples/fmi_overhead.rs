//! Measure the FMI layer's overhead: mean time per `fmi2DoStep` at 1 ms communication steps over
//! 10 s of case 4, beside the `Simulation` API advanced over the same grid; and the time of a state
//! get/set round trip and of a serialize/deserialize round trip.
//!
//! `cargo run --release --example fmi_overhead [-- STOP_TIME]`
use std::ffi::CString;
use std::time::Instant;

use touchdown::fmi::*;
use touchdown::model::config::{Config, ParamValue};
use touchdown::sim::Simulation;
use touchdown::vars::{self, vr};

fn main() {
    let stop: f64 = std::env::args().nth(1).map(|s| s.parse().expect("STOP_TIME")).unwrap_or(10.0);
    let h = 1e-3;
    let n = (stop / h).round() as usize;

    // Simulation API over the grid
    let mut cfg = Config::from_vehicle_file(&touchdown::packaging::repo_resources().join("vehicle.toml"))
        .unwrap_or_else(|_| Config::reference());
    cfg.set("case", ParamValue::Integer(4)).unwrap();
    let setup = cfg.resolve().unwrap();
    let mut sim = Simulation::new(&setup).unwrap();
    let t0 = Instant::now();
    for i in 0..n {
        sim.advance_to((i + 1) as f64 * h).unwrap();
    }
    let api = t0.elapsed().as_secs_f64() / n as f64;

    // the same through the exported C functions
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let name = CString::new("bench").unwrap();
    let guid = CString::new(vars::GUID).unwrap();
    let res = CString::new(format!("file://{}", touchdown::packaging::repo_resources().display())).unwrap();
    // SAFETY (whole block): the FMI functions are called as an importer would, with valid pointers.
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), res.as_ptr(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetInteger(c, &vr::CASE, 1, &4), fmi2OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let outs: Vec<u32> = vars::VARIABLES
            .iter()
            .filter(|v| v.causality == vars::Causality::Output && v.ty == vars::VarType::Real)
            .map(|v| v.vr)
            .collect();
        let mut vals = vec![0.0; outs.len()];
        let t0 = Instant::now();
        for i in 0..n {
            assert_eq!(fmi2DoStep(c, i as f64 * h, h, 1), fmi2OK);
        }
        let fmi = t0.elapsed().as_secs_f64() / n as f64;
        let t0 = Instant::now();
        for _ in 0..1000 {
            fmi2GetReal(c, outs.as_ptr(), outs.len(), vals.as_mut_ptr());
        }
        let get = t0.elapsed().as_secs_f64() / 1000.0;

        let mut st: fmi2FMUstate = std::ptr::null_mut();
        fmi2GetFMUstate(c, &mut st);
        let reps = 1000;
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
        fmi2FreeFMUstate(c, &mut st);
        fmi2FreeFMUstate(c, &mut st2);
        fmi2FreeInstance(c);

        println!("case 4, {n} steps of {h} s");
        println!("Simulation::advance_to  {:10.3} us/step", api * 1e6);
        println!("fmi2DoStep              {:10.3} us/step  (overhead {:.3} us/step, {:+.2} %)", fmi * 1e6, (fmi - api) * 1e6, 100.0 * (fmi - api) / api);
        println!("fmi2GetReal, {} outputs {:10.3} us", outs.len(), get * 1e6);
        println!("get + set FMU state     {:10.3} us", getset * 1e6);
        println!("get + serialize + deserialize + set ({size} bytes) {:10.3} us", serde * 1e6);
    }
}
