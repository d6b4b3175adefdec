//! Integration tests of the `touchdown` binary: they run the built executable and check its exit
//! codes, messages and files. Simulations are kept short (`--t-end 0.05 --dt 0.01`).
use std::path::{Path, PathBuf};

use touchdown_cli::COLUMNS;
use touchdown_model::vehicle::Vehicle;

mod cli_common;
use cli_common::{code, s, stderr, stdout, td, ROOT};

/// A fresh temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    cli_common::tmp("cli", name)
}

const SHORT: [&str; 4] = ["--t-end", "0.05", "--dt", "0.01"];

fn run_args<'a>(extra: &[&'a str], out: &'a str) -> Vec<&'a str> {
    let mut v = vec!["run", "--case", "1"];
    v.extend_from_slice(&SHORT);
    v.extend_from_slice(extra);
    v.extend_from_slice(&["--out", out]);
    v
}

#[test]
fn run_writes_csv_with_the_interface_header() {
    let d = tmp("run-csv");
    let out = d.join("case1.csv");
    let o = td(&run_args(&[], s(&out)));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // one summary line on stderr with steps, wall time and energy residual
    let e = stderr(&o);
    assert!(e.contains("steps") && e.contains("wall") && e.contains("energy residual"), "{e}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    assert_eq!(header[0], "time");
    assert_eq!(header, names);
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 6); // 0, 0.01, ..., 0.05
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        assert!((r[0] - 0.01 * i as f64).abs() < 1e-12, "time {}", r[0]);
        assert!(r.iter().all(|v| v.is_finite()));
    }
    // the vehicle starts descending at 1.8 m/s
    let vz = header.iter().position(|h| *h == "body.vz").unwrap();
    assert!((rows[0][vz] + 1.8).abs() < 1e-9, "{}", rows[0][vz]);
}

#[test]
fn run_json_parses() {
    let d = tmp("run-json");
    let out = d.join("run.dat");
    let o = td(&run_args(&["--format", "json"], s(&out)));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let cols = v["columns"].as_object().unwrap();
    assert_eq!(cols.len(), COLUMNS.len());
    let t = cols["time"].as_array().unwrap();
    assert_eq!(t.len(), 6);
    assert_eq!(t[5].as_f64(), Some(0.05));
    assert_eq!(v["units"]["leg[1].Fn"].as_str(), Some("N"));
}

#[test]
fn unknown_set_name_is_a_usage_error_with_suggestion() {
    let d = tmp("set-name");
    let out = d.join("x.csv");
    let o = td(&run_args(&["--set", "contact.stifness=1e8"], s(&out)));
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(e.contains("contact.stifness") && e.contains("did you mean `contact.stiffness`"), "{e}");
    let o = td(&run_args(&["--set", "no-equals-sign"], s(&out)));
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("NAME=VALUE"));
}

#[test]
fn bad_set_values_are_usage_errors_naming_the_parameter() {
    let d = tmp("set-value");
    let out = d.join("x.csv");
    for v in ["contact.stiffness=-1", "contact.stiffness=abc", "modes=1.5", "wind.enable=maybe"] {
        let o = td(&run_args(&["--set", v], s(&out)));
        assert_eq!(code(&o), 2, "{v}");
        let name = v.split('=').next().unwrap();
        assert!(stderr(&o).contains(&format!("`{name}`")), "{v}: {}", stderr(&o));
    }
    // a value check across two parameters, made at resolve time
    let o = td(&run_args(&["--set", "contact.vFriction=0.05"], s(&out)));
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("contact.vFriction"), "{}", stderr(&o));
    // bad option values
    let o = td(&["run", "--case", "1", "--dt", "-1", "--out", s(&out)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--dt"), "{}", stderr(&o));
    let o = td(&["run", "--case", "9", "--out", s(&out)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("case"), "{}", stderr(&o));
    let o = td(&["run", "--case", "1"]); // no --out
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--out"));
}

#[test]
fn missing_vehicle_file_names_the_path() {
    let d = tmp("vehicle-missing");
    let out = d.join("x.csv");
    let missing = d.join("no-such-vehicle.toml");
    let o = td(&run_args(&["--vehicle", s(&missing)], s(&out)));
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains(s(&missing)), "{}", stderr(&o));
}

#[test]
fn paper_aux_inertia_is_rejected_by_name() {
    let d = tmp("vehicle-aux");
    std::fs::create_dir_all(d.join("data")).unwrap();
    for f in ["spring_stiffness.csv", "spring_damping.csv"] {
        std::fs::copy(Path::new(ROOT).join("resources/data").join(f), d.join("data").join(f)).unwrap();
    }
    let text = std::fs::read_to_string(Path::new(ROOT).join("resources/vehicle.toml")).unwrap();
    let bad = text.replace("inertia = [65.8, 55.3, 10.5]", "inertia = [65.8, 55.3, 1.18]");
    assert_ne!(bad, text);
    // the unmodified copy runs
    std::fs::write(d.join("good.toml"), &text).unwrap();
    let out = d.join("x.csv");
    let o = td(&run_args(&["--vehicle", s(&d.join("good.toml"))], s(&out)));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    std::fs::write(d.join("bad.toml"), bad).unwrap();
    let o = td(&run_args(&["--vehicle", s(&d.join("bad.toml"))], s(&out)));
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("legs.aux.inertia"), "{}", stderr(&o));
}

#[test]
fn flexible_default_runs() {
    let d = tmp("flex");
    let out = d.join("x.csv");
    let mut a = vec!["run", "--case", "2"];
    a.extend_from_slice(&SHORT);
    a.extend_from_slice(&["--out", s(&out)]);
    let o = td(&a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // Case 2 is the flexible model (5 modes): its main struts deflect in the first 50 ms of the
    // landing (measured 3.1 mm at 0.05 s, the impact's peak; 0 would mean the rigid model ran):
    // band 0.5x..2.5x.
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = head.iter().position(|h| *h == "leg[1].peakDeflection").expect("peakDeflection column");
    let last: Vec<f64> = lines.last().unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    assert!((last[0] - 0.05).abs() < 1e-12, "last row at t_end: {}", last[0]);
    assert!(last[col] > 1.5e-3 && last[col] < 8e-3, "peak deflection {} m at 0.05 s", last[col]);
}

fn rms_of(report: &str) -> f64 {
    let line = report.lines().find(|l| l.contains("RMS residual =")).unwrap_or_else(|| panic!("no RMS line in {report}"));
    line.rsplit('=').next().unwrap().trim().parse().unwrap()
}

/// The vehicle file with its `[thrust.profile]` table replaced by `snippet`.
fn vehicle_with_profile(snippet: &str) -> Vehicle {
    let text = std::fs::read_to_string(Path::new(ROOT).join("resources/vehicle.toml")).unwrap();
    let start = text.find("[thrust.profile]").unwrap();
    let end = start + text[start..].find("\n[wind]").unwrap();
    let new = format!("{}{}\n{}", &text[..start], snippet, &text[end..]);
    Vehicle::from_toml_str(&new, Some(&Path::new(ROOT).join("resources"))).unwrap_or_else(|e| panic!("{e}\n{new}"))
}

#[test]
fn fit_thrust_on_the_shared_curve() {
    let d = tmp("fit");
    let data = Path::new(ROOT).join("resources/data/thrust_aftereffect_measured.csv");
    let (toml_path, svg) = (d.join("profile.toml"), d.join("fig03.svg"));
    let o = td(&["fit-thrust", s(&data), "--out", s(&toml_path), "--plot", s(&svg)]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let report = stdout(&o);
    let rms = rms_of(&report);
    assert!((rms - 0.008).abs() <= 0.1 * 0.008, "RMS {rms}");
    assert!(report.contains("p0 =") && report.contains("alpha =") && report.contains("f(0) ="));
    let snippet = std::fs::read_to_string(&toml_path).unwrap();
    let v = vehicle_with_profile(&snippet);
    let p = v.thrust.profile;
    // the paper-shape profile: stages of 0.25, 0.15, 0.10 amplitude, f(0) near 1
    assert!((p.p0 - 0.5).abs() < 0.01 && (p.f(0.0) - 1.0).abs() < 0.01, "{p:?}");
    assert!((p.p[0] + 0.25).abs() < 0.01 && (p.p[2] + 0.10).abs() < 0.01, "{p:?}");
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") && svg_text.contains("residual"));

    // without --out the whole standard output is valid TOML with the same table
    let o = td(&["fit-thrust", s(&data)]);
    assert_eq!(code(&o), 0);
    let v2 = vehicle_with_profile(&stdout(&o));
    assert_eq!(v2.thrust.profile, p);
}

#[test]
fn fit_thrust_rejects_bad_input() {
    let d = tmp("fit-bad");
    let garbage = d.join("garbage.csv");
    std::fs::write(&garbage, "hello world\nthis is not, data\n\u{1}\u{2}\n").unwrap();
    let o = td(&["fit-thrust", s(&garbage)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("garbage.csv"), "{}", stderr(&o));
    // too few points: the fit's own error
    let short = d.join("short.csv");
    std::fs::write(&short, "t,f\n0,1\n0.1,0.9\n0.2,0.5\n").unwrap();
    let o = td(&["fit-thrust", s(&short)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("at least"), "{}", stderr(&o));
    let o = td(&["fit-thrust", s(&d.join("missing.csv"))]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("missing.csv"));
    let data = Path::new(ROOT).join("resources/data/thrust_aftereffect_measured.csv");
    let o = td(&["fit-thrust", s(&data), "--plot", s(&d.join("fig.gif"))]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains(".svg or .png"));
}

#[test]
fn cases_rigid_writes_everything() {
    let d = tmp("cases");
    let mut a = vec!["cases", "--modes", "0", "--quiet", "--out-dir", s(&d)];
    a.extend_from_slice(&SHORT);
    let o = td(&a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for n in 1..=6 {
        let csv = std::fs::read_to_string(d.join(format!("case{n}.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 7, "case {n}");
    }
    let summary = std::fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(summary.contains("rigid (modes 0)") && summary.contains("## Legs"), "{summary}");
    for n in 1..=6 {
        assert!(summary.contains(&format!("| case {n} |")), "case {n} missing in\n{summary}");
    }
    for stem in [
        "fig10_speed_comparison",
        "fig11_lateral_displacement",
        "fig12_lateral_velocity",
        "fig13_case4_contact_forces",
        "fig14_case4_leg1_forces",
        "fig15_case5_contact_forces",
        "fig16_case6_contact_forces",
    ] {
        let svg = std::fs::read_to_string(d.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{stem}");
        let png = std::fs::read(d.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{stem}");
    }
    // rigid vs flexible needs a flexible run: skipped, and said so
    assert!(!d.join("fig06_vertical_displacement.svg").exists());
    assert!(stderr(&o).contains("skipped Figs. 6-8"), "{}", stderr(&o));
}

#[test]
fn cases_run_with_their_default_models() {
    let d = tmp("cases-default");
    let mut a = vec!["cases", "--quiet", "--out-dir", s(&d)];
    a.extend_from_slice(&SHORT);
    let o = td(&a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for n in 1..=6 {
        assert!(d.join(format!("case{n}.csv")).exists(), "case {n}");
    }
    let summary = std::fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(summary.contains("flexible (5 modes)"), "{summary}");
    // Parallel runs give the same files, to the bit (each run has its own simulation).
    let d2 = tmp("cases-jobs2");
    let mut a = vec!["cases", "--quiet", "--jobs", "2", "--out-dir", s(&d2)];
    a.extend_from_slice(&SHORT);
    let o = td(&a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for f in ["case1.csv", "case2.csv", "case4.csv", "case2_modes1.csv", "case2_modes3.csv"] {
        assert_eq!(std::fs::read(d.join(f)).unwrap(), std::fs::read(d2.join(f)).unwrap(), "{f}");
    }
    let o = td(&["cases", "--jobs", "0", "--out-dir", s(&d)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--jobs"));
}

#[test]
fn bench_prints_a_table() {
    let o = td(&["bench", "--cases", "1", "--repeat", "1", "--t-end", "0.01"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let t = stdout(&o);
    let row = t.lines().find(|l| l.starts_with("| 1 |")).unwrap_or_else(|| panic!("{t}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert!(cells[6].parse::<u64>().unwrap() > 0, "steps in {row}");
    let o = td(&["bench", "--cases", "1,7"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("case 7"));
}

#[test]
fn params_and_outputs_list_everything() {
    let o = td(&["params"]);
    assert_eq!(code(&o), 0);
    let t = stdout(&o);
    for p in touchdown_sim::config::Config::parameters() {
        assert!(t.contains(&format!("| {} | {} |", p.name, p.param_type)), "{}", p.name);
    }
    // unit, default and description as the variable table writes them (its unit is in the
    // description: FMI's unit definitions cannot express N/m^e)
    assert!(t.contains("| contact.stiffness | Real |  | 100000000 | IMPACT contact stiffness k, N/m^e"), "{t}");
    let o = td(&["outputs"]);
    assert_eq!(code(&o), 0);
    let t = stdout(&o);
    for c in COLUMNS.iter() {
        assert!(t.contains(&format!("| {} | {} |", c.name, c.unit)), "{}", c.name);
    }
}

#[test]
fn help_and_version() {
    for sub in ["run", "cases", "fit-thrust", "bench", "system-modes", "modal", "params", "outputs"] {
        let o = td(&[sub, "--help"]);
        assert_eq!(code(&o), 0, "{sub}");
        assert!(stdout(&o).contains("Usage: touchdown"), "{sub}");
    }
    let o = td(&["--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("fit-thrust") && stdout(&o).contains("Exit codes"));
    let o = td(&["--version"]);
    assert_eq!(code(&o), 0);
    assert_eq!(stdout(&o).trim(), format!("touchdown {}", env!("CARGO_PKG_VERSION")));
    let o = td(&["no-such-command"]);
    assert_eq!(code(&o), 2);
    let o = td(&[]);
    assert_eq!(code(&o), 2);
}

#[test]
fn system_modes_lists_the_struts_bending_and_rejects_bad_input() {
    // Case 2 with N = 1 (Craig-Bampton basis), linearised after 0.5 s: the assembled strut
    // bending near 19 Hz is listed, carried by the main struts and spring rods.
    let o = td(&["system-modes", "--case", "2", "--modes", "1", "--at", "0.5", "--max-freq", "100"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("| # | frequency (Hz) | damping ratio |"), "{out}");
    let rows: Vec<Vec<String>> = out
        .lines()
        .filter(|l| l.starts_with("| ") && l.chars().nth(2).is_some_and(|c| c.is_ascii_digit()))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    assert!(!rows.is_empty(), "{out}");
    // "cabin / main / rod / aux %": a mode between 15 and 25 Hz that the struts carry.
    let shares = |r: &Vec<String>| -> Vec<f64> { r[4].trim_end_matches('%').split('/').map(|x| x.trim().parse().unwrap()).collect() };
    let bending = rows.iter().find(|r| {
        let f: f64 = r[2].parse().unwrap();
        let sh = shares(r);
        (15.0..25.0).contains(&f) && sh[1] + sh[2] > 90.0
    });
    assert!(bending.is_some(), "no strut mode between 15 and 25 Hz: {out}");
    for bad in [["--at", "-1"], ["--max-freq", "0"]] {
        let o = td(&["system-modes", "--case", "1", bad[0], bad[1]]);
        assert_eq!(code(&o), 2, "{}", stderr(&o));
        assert!(stderr(&o).contains(bad[0]), "{}", stderr(&o));
    }
}

/// `--set` takes input start values too: `deck.z=0.2` places the vehicle on a deck at 0.2 m (the
/// footpad sphere centres start at deck.z + radius + init.clearance = 0.4 m, no penetration), as
/// the FMU does with the deck inputs in force at the end of initialisation. Bad input values and
/// unknown names are usage errors naming them.
#[test]
fn set_gives_inputs_their_start_value_and_places_the_vehicle_on_the_deck() {
    let d = tmp("set-input");
    let out = d.join("deck.csv");
    let o = td(&["run", "--case", "0", "--modes", "0", "--t-end", "0.01", "--dt", "0.01", "--set", "deck.z=0.2", "--out", s(&out)]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row0: Vec<f64> = lines.next().unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    let col = |n: &str| row0[header.iter().position(|h| *h == n).unwrap()];
    for k in 1..=4 {
        assert!((col(&format!("leg[{k}].footZ")) - 0.4).abs() < 1e-12, "leg {k}: footZ {}", col(&format!("leg[{k}].footZ")));
        assert_eq!(col(&format!("leg[{k}].penetration")), 0.0);
    }
    assert_eq!(col("FnTotal"), 0.0);
    assert_eq!(col("energy.residual"), 0.0);
    for (v, what) in [("deck.z=abc", "`deck.z`"), ("deck.roll=2", "deck.roll"), ("thrust.cutoff=maybe", "thrust.cutoff"), ("deck.q=1", "deck.q")] {
        let o = td(&run_args(&["--set", v], s(&out)));
        assert_eq!(code(&o), 2, "{v}");
        assert!(stderr(&o).contains(what), "{v}: {}", stderr(&o));
    }
    // an unknown name lists the inputs as well as suggesting a parameter
    let o = td(&run_args(&["--set", "deck.q=1"], s(&out)));
    assert!(stderr(&o).contains("nor an input") && stderr(&o).contains("deck.vz"), "{}", stderr(&o));
}

/// `touchdown package`: bad inputs are usage errors (exit 2) naming the file or the option; a
/// binary that is not of this table (it lacks the GUID) is refused.
#[test]
fn package_rejects_bad_binaries_and_options() {
    let d = tmp("package");
    let out = d.join("x.fmu");
    let missing = d.join("missing.so");
    let o = td(&["package", "--binary", &format!("linux64={}", s(&missing)), "--out", s(&out)]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("missing.so"), "{}", stderr(&o));
    let o = td(&["package", "--binary", "linux64", "--out", s(&out)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("expected FOLDER=LIB"), "{}", stderr(&o));
    // an x86-64 ELF header without touchdown's GUID: the library of another model (or table)
    let mut elf = b"\x7fELF".to_vec();
    elf.resize(64, 0);
    elf[18..20].copy_from_slice(&0x3eu16.to_le_bytes());
    let other = d.join("other.so");
    std::fs::write(&other, &elf).unwrap();
    let o = td(&["package", "--binary", &format!("linux64={}", s(&other)), "--out", s(&out)]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("does not contain the GUID"), "{}", stderr(&o));
    assert!(!out.exists());
    let o = td(&["package", "--table", s(&d.join("none.toml")), "--out", s(&out)]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("none.toml"), "{}", stderr(&o));
}
