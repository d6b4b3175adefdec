//! Modal data files in use (docs/modal-file.md): touchdown writes its own modal data of the three
//! flexible parts (the Craig-Bampton basis with N fixed-interface modes), a vehicle whose
//! `[flex.<part>] modal_file` keys name those files runs exactly the built-in model, files with
//! 20 fixed-interface modes give the built-in model for every `modes` and both bases, and every
//! bad file is a clear error naming the vehicle field and the file.
//! Run with `cargo test --release --test modal_file` (the simulations are slow in debug).
use std::path::{Path, PathBuf};

use touchdown_cli::modal::{file_name, write_modal_files};
use touchdown_core::fe::file::{from_toml_str, to_toml_string};
use touchdown_model::lander::flexible_parts;
use touchdown_model::vehicle::{FlexBasis, FlexPart, Vehicle, VehicleError, REFERENCE_TOML};
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, Outputs, SimOptions, Simulation};

/// The workspace root (this crate is crates/cli).
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// A fresh temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchdown-modal-file-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The reference vehicle's TOML with its CSV tables by absolute path and `modal_file = "..."`
/// (as given: relative paths resolve against the vehicle file's folder) in the named parts.
fn vehicle_text(files: &[(FlexPart, &str)]) -> String {
    let mut t = REFERENCE_TOML.replace("file = \"data/", &format!("file = \"{ROOT}/resources/data/"));
    for (part, f) in files {
        let header = format!("[flex.{}]", part.key());
        assert!(t.contains(&header), "{header}");
        t = t.replacen(&header, &format!("{header}\nmodal_file = \"{f}\""), 1);
    }
    t
}

/// Writes `text` as `dir/vehicle.toml` and reads it back with `Vehicle::from_file`.
fn load(dir: &Path, text: &str) -> Result<Vehicle, VehicleError> {
    let p = dir.join("vehicle.toml");
    std::fs::write(&p, text).unwrap();
    Vehicle::from_file(&p)
}

/// A vehicle whose three parts name the files touchdown wrote into `dir` (relative paths).
fn vehicle_with_all_files(dir: &Path) -> Vehicle {
    let names: Vec<(FlexPart, String)> = FlexPart::ALL.iter().map(|&p| (p, file_name(p))).collect();
    let refs: Vec<(FlexPart, &str)> = names.iter().map(|(p, n)| (*p, n.as_str())).collect();
    load(dir, &vehicle_text(&refs)).expect("vehicle with modal files")
}

/// Case 2 with `modes` modes for 0.3 s, outputs every 10 ms.
fn run_case2(veh: Vehicle, modes: i32) -> Vec<Outputs> {
    let mut c = Config::with_vehicle(veh);
    c.set("case", ParamValue::Integer(2)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    let setup = c.resolve().unwrap();
    let mut sim = Simulation::build(&setup, Inputs::default(), &SimOptions::default()).expect("build");
    (1..=30)
        .map(|i| {
            sim.advance_to(i as f64 * 0.01).expect("advance");
            *sim.outputs()
        })
        .collect()
}

/// Every number of an output record (from its Debug text, which prints the shortest round-trip
/// decimal of each f64, so equal texts are bitwise equal values).
fn numbers(o: &Outputs) -> Vec<f64> {
    format!("{o:?}").split(|c: char| " ,[]{}:()".contains(c)).filter_map(|t| t.parse::<f64>().ok()).collect()
}

/// Largest relative difference between two runs over every output number (scale: the largest
/// magnitude of that number over the run, so near-zero values do not inflate it).
fn max_rel_diff(a: &[Outputs], b: &[Outputs]) -> f64 {
    let (na, nb): (Vec<Vec<f64>>, Vec<Vec<f64>>) = (a.iter().map(numbers).collect(), b.iter().map(numbers).collect());
    let n = na[0].len();
    let mut worst = 0.0f64;
    for k in 0..n {
        let scale = na.iter().map(|v| v[k].abs()).fold(1e-300, f64::max);
        for (x, y) in na.iter().zip(&nb) {
            worst = worst.max((x[k] - y[k]).abs() / scale);
        }
    }
    worst
}

fn assert_bitwise(a: &[Outputs], b: &[Outputs], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(
            format!("{x:?}"),
            format!("{y:?}"),
            "{what}: outputs differ at sample {i} (t = {} s); max relative difference {:e}",
            x.time,
            max_rel_diff(a, b)
        );
    }
    // The run did something: the legs touched down and the struts deformed.
    let last = a.last().unwrap();
    assert!(last.legs.iter().all(|l| l.stroke > 1e-3), "{what}: the legs must stroke");
    assert!(last.legs[0].peak_deflection > 0.0 && last.energy.strain > 0.0, "{what}: the struts must deform");
}

#[test]
fn written_files_reproduce_the_built_in_model_bitwise() {
    let dir = tmp("round-trip");
    let written = write_modal_files(&Vehicle::reference(), 3, &dir).expect("write");
    // The files hold exactly the lander's data (TOML floats round-trip).
    let built_in = flexible_parts(&Vehicle::reference(), 3).unwrap();
    for ((path, body), want) in written.iter().zip(&built_in) {
        assert_eq!(body, want);
        assert_eq!(&from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap(), want, "{}", path.display());
    }
    let veh = vehicle_with_all_files(&dir);
    for p in FlexPart::ALL {
        let f = veh.tube(p).modal_file.as_ref().expect("modal_file kept");
        assert!(f.is_absolute() && f.starts_with(&dir), "{} resolved against the vehicle's folder: {}", p.key(), f.display());
    }
    assert_eq!(flexible_parts(&veh, 3).unwrap(), built_in);
    let from_files = run_case2(veh, 3);
    let reference = run_case2(Vehicle::reference(), 3);
    assert_bitwise(&from_files, &reference, "files vs built-in, 3 modes");
}

#[test]
fn twenty_mode_files_truncate_to_the_built_in_model() {
    let dir = tmp("truncate");
    write_modal_files(&Vehicle::reference(), 20, &dir).expect("write");
    let veh = vehicle_with_all_files(&dir);
    for basis in [FlexBasis::CraigBampton, FlexBasis::Lowest] {
        let (mut v, mut r) = (veh.clone(), Vehicle::reference());
        v.flex.basis = basis;
        r.flex.basis = basis;
        for n in [1usize, 3, 5] {
            let from_file = flexible_parts(&v, n).unwrap();
            let built_in = flexible_parts(&r, n).unwrap();
            assert_eq!(from_file, built_in, "modal data, {basis:?}, {n} modes");
        }
    }
    let from_files = run_case2(veh, 3);
    let reference = run_case2(Vehicle::reference(), 3);
    println!("20-mode files used with 3 modes vs built-in 3 modes: max relative output difference {:e}", max_rel_diff(&from_files, &reference));
    assert_bitwise(&from_files, &reference, "20-mode files truncated to 3 vs built-in");
}

#[test]
fn interface_points_are_found_by_position_in_any_order_among_extra_points() {
    let dir = tmp("order");
    let body = flexible_parts(&Vehicle::reference(), 3).unwrap().remove(2); // aux: [A+, A-, C]
    let mut shuffled = body.clone();
    let mut extra = body.interface[0].clone();
    extra.node = 99;
    extra.pos.z += 0.05; // 50 mm from A+: an extra point, not a match
    shuffled.interface = vec![body.interface[2].clone(), extra, body.interface[1].clone(), body.interface[0].clone()];
    // within the 1 mm tolerance
    shuffled.interface[3].pos.x += 0.0009;
    std::fs::write(dir.join("aux.toml"), to_toml_string(&shuffled).unwrap()).unwrap();
    let veh = load(&dir, &vehicle_text(&[(FlexPart::AuxStruts, "aux.toml")])).expect("reordered file accepted");
    let parts = flexible_parts(&veh, 3).unwrap();
    assert_eq!(parts[2].interface.len(), 3);
    assert_eq!(parts[2].interface[0].phi, body.interface[0].phi);
    assert_eq!(parts[2].interface[0].node, body.interface[0].node);
    let mut want = body.clone();
    want.interface[0].pos.x += 0.0009;
    assert_eq!(parts[2], want, "reordered to [A+, A-, C], the extra point dropped");
    // the other two parts still come from the FE models
    let built_in = flexible_parts(&Vehicle::reference(), 3).unwrap();
    assert_eq!(parts[..2], built_in[..2]);
}

/// The error text of loading a vehicle whose `part` names `file` (relative to `dir`).
fn load_error(dir: &Path, part: FlexPart, file: &str) -> String {
    match load(dir, &vehicle_text(&[(part, file)])) {
        Ok(_) => panic!("{file} must be rejected"),
        Err(e) => e.to_string(),
    }
}

fn assert_has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "`{msg}` lacks `{p}`");
    }
}

#[test]
fn bad_modal_files_are_clear_errors() {
    let dir = tmp("errors");
    write_modal_files(&Vehicle::reference(), 3, &dir).expect("write");
    let good = |p: FlexPart| std::fs::read_to_string(dir.join(file_name(p))).unwrap();
    let path = |n: &str| dir.join(n).display().to_string();

    // missing file
    let e = load_error(&dir, FlexPart::MainStrut, "nowhere.toml");
    assert_has(&e, &["flex.main_strut.modal_file", &path("nowhere.toml"), "cannot read"]);

    // malformed TOML
    std::fs::write(dir.join("broken.toml"), "format = \"touchdown-modal\"\nmass = [1.0,\n").unwrap();
    let e = load_error(&dir, FlexPart::SpringRod, "broken.toml");
    assert_has(&e, &["flex.spring_rod.modal_file", &path("broken.toml"), "cannot parse"]);

    // wrong mass: names the field, both values and the tolerance
    let mut b = from_toml_str(&good(FlexPart::MainStrut)).unwrap();
    b.mass *= 1.001;
    b.inv.i1 *= 1.001;
    std::fs::write(dir.join("heavy.toml"), to_toml_string(&b).unwrap()).unwrap();
    let e = load_error(&dir, FlexPart::MainStrut, "heavy.toml");
    assert_has(&e, &["flex.main_strut.modal_file", &path("heavy.toml"), "mass = 43.68", "legs.main_strut.mass = 43.64", "1e-6"]);

    // consistent rigid data but inconsistent invariants (the lander uses I1, I2, I7)
    let mut b = from_toml_str(&good(FlexPart::SpringRod)).unwrap();
    b.inv.i7[(0, 0)] += 0.01;
    std::fs::write(dir.join("i7.toml"), to_toml_string(&b).unwrap()).unwrap();
    assert_has(&load_error(&dir, FlexPart::SpringRod, "i7.toml"), &["invariants.i7", "legs.spring_rod.inertia"]);
    let mut b = from_toml_str(&good(FlexPart::SpringRod)).unwrap();
    b.com.z = 0.01;
    std::fs::write(dir.join("com.toml"), to_toml_string(&b).unwrap()).unwrap();
    assert_has(&load_error(&dir, FlexPart::SpringRod, "com.toml"), &["com = ", "not at the body-frame origin"]);

    // interface point not found: names the point, the part and the nearest distance
    let mut b = from_toml_str(&good(FlexPart::AuxStruts)).unwrap();
    b.interface[1].pos.y -= 0.002;
    std::fs::write(dir.join("moved.toml"), to_toml_string(&b).unwrap()).unwrap();
    let e = load_error(&dir, FlexPart::AuxStruts, "moved.toml");
    assert_has(&e, &["flex.aux_strut.modal_file", "interface point A-", "not found within 0.001 m", "0.0020 m away"]);
    // a point matched twice
    let mut b = from_toml_str(&good(FlexPart::AuxStruts)).unwrap();
    let dup = b.interface[2].clone();
    b.interface.push(dup);
    std::fs::write(dir.join("dup.toml"), to_toml_string(&b).unwrap()).unwrap();
    assert_has(&load_error(&dir, FlexPart::AuxStruts, "dup.toml"), &["interface point C", "2 of the file's points"]);

    // a file the reader rejects: modes not ascending
    let mut b = from_toml_str(&good(FlexPart::MainStrut)).unwrap();
    b.freqs_hz.swap(1, 2);
    std::fs::write(dir.join("order.toml"), to_toml_string(&b).unwrap()).unwrap();
    assert_has(&load_error(&dir, FlexPart::MainStrut, "order.toml"), &["flex.main_strut.modal_file", "freqs_hz must be ascending"]);

    // too few modes: the vehicle loads, building the flexible lander names both counts
    let veh = vehicle_with_all_files(&dir);
    let e = flexible_parts(&veh, 5).unwrap_err().to_string();
    assert_has(&e, &["flex.main_strut.modal_file", &path("main_strut.toml"), "modes = 5", "the file has only 3"]);
    let mut c = Config::with_vehicle(veh.clone());
    c.set("case", ParamValue::Integer(2)).unwrap(); // case 2: 5 modes
    let setup = c.resolve().unwrap();
    let e = match Simulation::build(&setup, Inputs::default(), &SimOptions::default()) {
        Ok(_) => panic!("5 modes from 3-mode files must fail"),
        Err(e) => e.to_string(),
    };
    assert_has(&e, &["flex.main_strut.modal_file", "the file has only 3"]);
    // the rigid model does not use the modal data
    let mut c = Config::with_vehicle(veh);
    c.set("case", ParamValue::Integer(2)).unwrap();
    c.set("modes", ParamValue::Integer(0)).unwrap();
    assert!(Simulation::build(&c.resolve().unwrap(), Inputs::default(), &SimOptions::default()).is_ok());
}

#[test]
fn a_vehicle_with_modal_files_round_trips_through_toml() {
    let dir = tmp("to-toml");
    write_modal_files(&Vehicle::reference(), 3, &dir).expect("write");
    let veh = vehicle_with_all_files(&dir);
    // the resolved (absolute) paths are written, so the text reads back from any folder
    let text = veh.to_toml_string();
    let back = Vehicle::from_toml_str(&text, Some(Path::new("/"))).expect("read back");
    assert_eq!(back, veh);
    // the reference vehicle has no modal files
    let r = Vehicle::reference();
    assert!(FlexPart::ALL.iter().all(|&p| r.tube(p).modal_file.is_none() && r.file_modal_part(p).unwrap().is_none()));
    assert!(!r.to_toml_string().contains("modal_file"));
}

#[test]
fn editing_the_part_after_loading_invalidates_its_file() {
    // Validation and the lander re-check the file against legs.* and the geometry.
    let dir = tmp("edit");
    write_modal_files(&Vehicle::reference(), 3, &dir).expect("write");
    let veh = vehicle_with_all_files(&dir);
    let mut heavier = veh.clone();
    heavier.legs.aux.mass += 1.0;
    assert_has(&heavier.validate().unwrap_err().to_string(), &["flex.aux_strut.modal_file", "legs.aux.mass = 192.7"]);
    assert_has(&flexible_parts(&heavier, 3).unwrap_err().to_string(), &["flex.aux_strut.modal_file", "legs.aux.mass"]);
    // moving the CoM moves the body frame: the file's interface points no longer sit on the joints
    let mut moved = veh;
    moved.legs.aux.com_distance += 0.01;
    assert_has(&moved.validate().unwrap_err().to_string(), &["flex.aux_strut.modal_file", "interface point A+", "0.0100 m away"]);
}
