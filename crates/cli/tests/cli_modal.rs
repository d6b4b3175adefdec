//! `touchdown modal` (docs/cli.md): writes the three modal data files, which a vehicle file's
//! `modal_file` keys then use in `touchdown run` with outputs identical to the built-in model;
//! exit codes and messages of bad options.
use std::path::{Path, PathBuf};

use touchdown_core::fe::file::from_toml_str;
use touchdown_model::vehicle::REFERENCE_TOML;

mod cli_common;
use cli_common::{code, s, stderr, stdout, td, ROOT};

/// A fresh temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    cli_common::tmp("cli-modal", name)
}

const FILES: [&str; 3] = ["main_strut.toml", "spring_rod.toml", "aux_strut.toml"];

/// The reference vehicle with absolute CSV paths and the three parts' `modal_file` keys set to
/// `modal/<part>.toml` (relative to the vehicle file), written into `dir`.
fn vehicle_file(dir: &Path) -> PathBuf {
    let mut t = REFERENCE_TOML.replace("file = \"data/", &format!("file = \"{ROOT}/resources/data/"));
    for (key, f) in ["main_strut", "spring_rod", "aux_strut"].iter().zip(FILES) {
        let h = format!("[flex.{key}]");
        t = t.replacen(&h, &format!("{h}\nmodal_file = \"modal/{f}\""), 1);
    }
    let p = dir.join("vehicle.toml");
    std::fs::write(&p, t).unwrap();
    p
}

#[test]
fn modal_writes_files_that_run_reproduces_bitwise() {
    let d = tmp("round-trip");
    let mdir = d.join("modal");
    let o = td(&["modal", "--out-dir", s(&mdir), "--modes", "3"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // the Craig-Bampton basis with 3 fixed-interface modes: 6 + 3, 6 + 3 and 12 + 3 modes
    for (f, n) in FILES.iter().zip([9, 9, 15]) {
        let body = from_toml_str(&std::fs::read_to_string(mdir.join(f)).unwrap()).unwrap();
        assert_eq!(body.n_modes(), n, "{f}");
        assert!(stderr(&o).contains(&format!("wrote {}", s(&mdir.join(f)))), "{}", stderr(&o));
    }
    let out = stdout(&o);
    assert!(out.contains("| mode | main strut, Hz | spring rod, Hz | auxiliary struts, Hz |"), "{out}");
    assert!(out.contains("\n| 15 |") && !out.contains("\n| 16 |"), "{out}");
    // run case 2 (3 modes) with the files and with the built-in model: identical CSVs
    let veh = vehicle_file(&d);
    let (a, b) = (d.join("files.csv"), d.join("built_in.csv"));
    let common = ["run", "--case", "2", "--modes", "3", "--t-end", "0.1", "--dt", "0.01"];
    let o = td(&[&common[..], &["--vehicle", s(&veh), "--out", s(&a)]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = td(&[&common[..], &["--out", s(&b)]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let (ta, tb) = (std::fs::read_to_string(&a).unwrap(), std::fs::read_to_string(&b).unwrap());
    assert_eq!(ta.lines().count(), 12, "header + 11 samples");
    assert!(ta == tb, "outputs from the modal files differ from the built-in model");
    // 5 modes from 3-mode files: an error naming the file and both counts
    let o = td(&["run", "--case", "2", "--modes", "5", "--t-end", "0.01", "--vehicle", s(&veh), "--out", s(&d.join("x.csv"))]);
    assert_ne!(code(&o), 0);
    assert!(
        stderr(&o).contains("touchdown: error:") && stderr(&o).contains("modes = 5") && stderr(&o).contains("the file has only 3 fixed-interface modes"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn modal_defaults_to_twenty_modes_and_ignores_the_vehicles_modal_files() {
    let d = tmp("default");
    let mdir = d.join("modal");
    let o = td(&["modal", "--out-dir", s(&mdir), "--modes", "2"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // a vehicle naming the 2-mode files: the command still writes its own FE data, 20 modes
    let veh = vehicle_file(&d);
    let out2 = d.join("out2");
    let o = td(&["modal", "--out-dir", s(&out2), "--vehicle", s(&veh)]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("note: flex.main_strut.modal_file") && stderr(&o).contains("ignored"), "{}", stderr(&o));
    assert!(stdout(&o).contains("\n| 32 |"), "{}", stdout(&o));
    for (f, n) in FILES.iter().zip([26, 26, 32]) {
        let body = from_toml_str(&std::fs::read_to_string(out2.join(f)).unwrap()).unwrap();
        assert_eq!(body.n_modes(), n, "{f}");
    }
}

#[test]
fn modal_rejects_bad_options_with_exit_codes() {
    let d = tmp("errors");
    for m in ["0", "21", "-3"] {
        let o = td(&["modal", "--out-dir", s(&d.join("m")), "--modes", m]);
        assert_eq!(code(&o), 2, "--modes {m}");
        assert!(stderr(&o).contains(&format!("touchdown: error: --modes {m}: must be 1 to 20")), "{}", stderr(&o));
    }
    let o = td(&["modal", "--out-dir", s(&d.join("m")), "--vehicle", s(&d.join("none.toml"))]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("none.toml") && stderr(&o).contains("does not exist"), "{}", stderr(&o));
    // a vehicle whose modal file is broken: usage error naming the field and the file
    let bad = d.join("bad");
    std::fs::create_dir_all(bad.join("modal")).unwrap();
    let veh = vehicle_file(&bad);
    std::fs::write(bad.join("modal/main_strut.toml"), "format = 1").unwrap();
    let o = td(&["modal", "--out-dir", s(&d.join("m")), "--vehicle", s(&veh)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("flex.main_strut.modal_file") && stderr(&o).contains("main_strut.toml"), "{}", stderr(&o));
    // the output folder cannot be created (a file is in the way): runtime failure
    let blocker = d.join("file");
    std::fs::write(&blocker, "x").unwrap();
    let o = td(&["modal", "--out-dir", s(&blocker.join("sub"))]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot create --out-dir"), "{}", stderr(&o));
    // missing --out-dir is a usage error (clap)
    assert_eq!(code(&td(&["modal"])), 2);
    let h = stdout(&td(&["modal", "--help"]));
    assert!(h.contains("touchdown modal --out-dir modal") && h.contains("modal_file"), "{h}");
}
