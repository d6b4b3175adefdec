//! `touchdown envelope`: rows against single runs, the boundary against single runs, resume and
//! `--jobs` give the same table, bad plans are usage errors (docs/envelope.md, *Evidence*).
mod cli_common;
use cli_common::*;

use std::collections::HashMap;
use std::path::Path;

use touchdown_cli::summary::{RunSummary, SummaryOptions};
use touchdown_cli::writer::{interface_unit, read_csv};
use touchdown_sim::config::Config;
use touchdown_sim::{Inputs, Simulation};

/// The rows of a landings.csv as maps column -> text.
fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    rd.records().map(|r| h.iter().cloned().zip(r.unwrap().iter().map(String::from)).collect()).collect()
}

fn num(r: &HashMap<String, String>, k: &str) -> f64 {
    let s = &r[k];
    if s.is_empty() {
        f64::NAN
    } else {
        s.parse().unwrap_or_else(|_| panic!("{k} = {s}"))
    }
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Equal as f64 bit patterns (NaN equals NaN: an absent value on both sides).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn rows_equal_single_touchdown_runs() {
    let dir = tmp("env", "rows");
    // Uniform sampling (dt_quiet = dt): the samples are those of `touchdown run --dt 0.002`.
    let plan = write(
        &dir,
        "plan.toml",
        r#"
[model]
case = 4
modes = 0
[fixed]
"contact.muStatic" = 0.5
[design]
kind = "grid"
[[vary]]
name = "init.vx"
values = [-2.5, 0.0]
[[vary]]
name = "init.vz"
values = [-1.8, -3.0]
[run]
t_end = 7.0
dt = 0.002
dt_quiet = 0.002
[limits]
leg_load = 3.5e5
"#,
    );
    let out = dir.join("out");
    let o = td(&["envelope", s(&plan), "--out-dir", s(&out), "--jobs", "2", "--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let table = rows(&out.join("landings.csv"));
    assert_eq!(table.len(), 4);
    // some landing settled before 7 s and was stopped early (the comparison covers the early stop)
    assert!(table.iter().any(|r| r["stop"] == "settled"), "{table:?}");
    for r in [&table[0], &table[3]] {
        let t_stop = num(r, "t_stop");
        let csv = dir.join(format!("run{}.csv", r["index"]));
        let args = [
            "run",
            "--case",
            "4",
            "--modes",
            "0",
            "--set",
            "contact.muStatic=0.5",
            "--set",
            &format!("init.vx={}", r["init.vx"]),
            "--set",
            &format!("init.vz={}", r["init.vz"]),
            "--t-end",
            &r["t_stop"],
            "--dt",
            "0.002",
            "--out",
            s(&csv),
        ];
        let o = td(&args);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let tab = read_csv(std::fs::File::open(&csv).unwrap(), interface_unit).unwrap();
        let t = tab.column("time").unwrap();
        assert_eq!(*t.last().unwrap(), t_stop);
        let sum = RunSummary::from_table(&tab, &SummaryOptions::default()).unwrap();
        let k = r["index"].clone();
        for (leg, l) in sum.legs.iter().enumerate() {
            let n = leg + 1;
            assert!(same(num(r, &format!("leg_load_{n}")), l.peak_leg_load.unwrap()), "row {k} leg {n} leg load");
            assert!(same(num(r, &format!("stroke_{n}")), l.peak_stroke), "row {k} leg {n} stroke");
            assert!(same(num(r, &format!("main_joint_{n}")), l.peak_main_joint), "row {k} leg {n} main joint");
            assert!(same(num(r, &format!("aux_joint_{n}")), l.peak_aux_joint), "row {k} leg {n} aux joint");
        }
        assert!(same(num(r, "min_margin"), sum.min_stability_margin), "row {k} margin");
        assert!(same(num(r, "max_tilt"), sum.max_tilt_deg), "row {k} tilt");
        assert!(same(num(r, "settle_time"), sum.settle_time.unwrap_or(f64::NAN)), "row {k} settle time");
        assert_eq!(r["tipped"] == "1", sum.tipped_over);
        assert_eq!(r["bottomed"] == "1", sum.any_bottomed);
        let (x, y) = (tab.column("body.x").unwrap(), tab.column("body.y").unwrap());
        let n = x.len() - 1;
        let (dx, dy) = (x[n] - x[0], y[n] - y[0]);
        assert!(same(num(r, "drift"), (dx * dx + dy * dy).sqrt()), "row {k} drift");
        assert_eq!(num(r, "steps"), *tab.column("solver.steps").unwrap().last().unwrap(), "row {k} steps");
        // the classification follows from the metrics and the plan's limit
        let ll = (1..=4).map(|n| num(r, &format!("leg_load_{n}"))).fold(f64::NAN, f64::max);
        let expect = if sum.tipped_over {
            "tipped_over"
        } else if sum.any_bottomed {
            "bottomed"
        } else if ll > 3.5e5 {
            "leg_overload"
        } else {
            "stable"
        };
        assert_eq!(r["outcome"], expect, "row {k}");
    }
    // the heavy landing (3 m/s, lateral 2.5 m/s) is the overload, the gentle one is stable
    assert_eq!(table[0]["outcome"], "stable");
    assert_eq!(table[3]["outcome"], "leg_overload");
}

/// Tipped over in a plain run of 10 s (outputs every 10 ms, no early stop): the oracle of the
/// boundary test, through the Simulation API directly (the deck pitch is an input).
fn tips_in_a_plain_run(vx: f64, vz: f64, pitch: f64) -> bool {
    let mut cfg = Config::reference();
    cfg.set_from_str("modes", "0").unwrap();
    cfg.set_from_str("init.vx", &format!("{vx:?}")).unwrap();
    cfg.set_from_str("init.vz", &format!("{vz:?}")).unwrap();
    let setup = cfg.resolve().unwrap();
    let inputs = Inputs { deck_rpy: [0.0, pitch, 0.0], ..Inputs::default() };
    let mut sim = Simulation::with_inputs(&setup, inputs).unwrap();
    let mut tipped = sim.outputs().tipped_over;
    for i in 1..=1000 {
        // a vehicle on its side may reach the Cardan singularity after tipping: the latched
        // flag is already set by then
        if sim.advance_to(i as f64 * 0.01).is_err() {
            break;
        }
        tipped |= sim.outputs().tipped_over;
    }
    tipped
}

#[test]
fn boundary_matches_single_runs() {
    let dir = tmp("env", "boundary");
    // Tip-over as the lateral (downhill) touchdown velocity grows on a 5 deg deck.
    let plan = write(
        &dir,
        "plan.toml",
        r#"
[model]
modes = 0
[fixed]
"deck.pitch" = 0.0873
[design]
kind = "boundary"
[[vary]]
name = "init.vz"
values = [-1.5, -2.5]
[boundary]
name = "init.vx"
lo = 2.0
hi = 8.0
tol = 0.25
failure = "tipped_over"
"#,
    );
    let out = dir.join("out");
    let o = td(&["envelope", s(&plan), "--out-dir", s(&out), "--jobs", "2", "--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let b = rows(&out.join("boundary.csv"));
    assert_eq!(b.len(), 2);
    for p in &b {
        assert_eq!(p["bracketed"], "1", "{p:?}");
        let (lo, hi) = (num(p, "init.vx_lo_side"), num(p, "init.vx_hi_side"));
        let vz = num(p, "init.vz");
        assert!(hi - lo <= 0.25 && hi > lo, "{lo} {hi}");
        // the boundary lies between 4 and 6 m/s on this deck (the grid study of docs/envelope.md)
        assert!(lo > 3.0 && hi < 7.0, "{lo} {hi}");
        assert!(!tips_in_a_plain_run(lo, vz, 0.0873), "vz {vz}: {lo} m/s tips in a plain run");
        assert!(tips_in_a_plain_run(hi, vz, 0.0873), "vz {vz}: {hi} m/s does not tip in a plain run");
    }
    // a bisection costs 2 + ceil(log2(6 / 0.25)) = 7 landings per point, not a dense line
    assert_eq!(rows(&out.join("landings.csv")).len(), 14);
}

#[test]
fn killed_and_resumed_run_gives_the_same_table() {
    let dir = tmp("env", "resume");
    let plan = write(
        &dir,
        "plan.toml",
        r#"
[model]
case = 4
modes = 0
[design]
kind = "monte_carlo"
samples = 16
seed = 42
[[vary]]
name = "init.vx"
dist = "normal"
mean = -1.5
sd = 0.5
[[vary]]
name = "init.pitch"
dist = "truncnormal"
mean = 4.0
sd = 2.0
min = 0.0
max = 8.0
[[vary]]
name = "contact.muDynamic"
min = 0.3
max = 0.5
[run]
t_end = 3.0
"#,
    );
    let full = dir.join("full");
    let o = td(&["envelope", s(&plan), "--out-dir", s(&full), "--jobs", "2", "--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let want = std::fs::read(full.join("landings.csv")).unwrap();

    // Kill a run once it has written a few rows, tear its last line, then resume with --jobs 1.
    let part = dir.join("part");
    let mut child = std::process::Command::new(EXE).args(["envelope", s(&plan), "--out-dir", s(&part), "--jobs", "2", "--quiet"]).spawn().unwrap();
    let table = part.join("landings.csv");
    let t0 = std::time::Instant::now();
    loop {
        let lines = std::fs::read_to_string(&table).map(|t| t.lines().count()).unwrap_or(0);
        if lines >= 6 || t0.elapsed().as_secs() > 600 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = std::fs::read_to_string(&table).unwrap();
    let done = before.lines().count() - 1;
    assert!((5..16).contains(&done), "{done} rows when killed");
    // a write cut short by the kill
    std::fs::write(&table, format!("{before}15,-1.2")).unwrap();
    let o = td(&["envelope", s(&plan), "--out-dir", s(&part), "--jobs", "1", "--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{} simulated now", 16 - done)), "{}", stderr(&o));
    assert_eq!(std::fs::read(&table).unwrap(), want, "resumed table differs");
    assert_eq!(std::fs::read(part.join("summary.json")).unwrap(), std::fs::read(full.join("summary.json")).unwrap());
    // a rerun of a complete table simulates nothing
    let o = td(&["envelope", s(&plan), "--out-dir", s(&part), "--quiet"]);
    assert!(stderr(&o).contains("0 simulated now"), "{}", stderr(&o));
    // another plan in the same folder is refused
    let other = write(&dir, "other.toml", &std::fs::read_to_string(&plan).unwrap().replace("seed = 42", "seed = 43"));
    let o = td(&["envelope", s(&other), "--out-dir", s(&part), "--quiet"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("another plan"), "{}", stderr(&o));
}

#[test]
fn early_stop_keeps_the_metrics_of_a_full_run() {
    // Case 4 rigid: stopped once settled for 0.5 s vs simulated to 10 s with the same schedule.
    let dir = tmp("env", "early");
    let text = |early: bool| {
        format!("[model]\ncase = 4\nmodes = 0\n[design]\nkind = \"grid\"\n[[vary]]\nname = \"init.vx\"\nvalues = [-1.5, 0.0]\n[run]\nearly_stop = {early}\n")
    };
    let (a, b) = (write(&dir, "early.toml", &text(true)), write(&dir, "full.toml", &text(false)));
    for (p, o) in [(&a, "a"), (&b, "b")] {
        let r = td(&["envelope", s(p), "--out-dir", s(&dir.join(o)), "--jobs", "2", "--quiet"]);
        assert_eq!(code(&r), 0, "{}", stderr(&r));
    }
    let (ra, rb) = (rows(&dir.join("a/landings.csv")), rows(&dir.join("b/landings.csv")));
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(x["stop"], "settled");
        assert_eq!(y["stop"], "t_end");
        assert!(num(x, "t_stop") < 8.0, "{}", x["t_stop"]);
        for k in ["settle_time", "max_leg_load", "max_stroke", "min_margin", "max_tilt", "max_main_joint", "max_aux_joint", "outcome"] {
            assert_eq!(x[k], y[k], "{k}");
        }
        // the parked vehicle creeps (Adams friction, vehicle.md section 5): drift differs by
        // less than 1 cm over the rest of the 10 s (creep of millimetres per second)
        assert!((num(x, "drift") - num(y, "drift")).abs() < 0.01);
    }
}

#[test]
fn bad_plans_are_usage_errors_naming_the_key() {
    let dir = tmp("env", "bad");
    let cases = [
        ("[design]\nkind = \"grid\"\n[[vary]]\nname = \"init.vzz\"\nvalues = [1.0]\n", "init.vzz"),
        ("[design]\nkind = \"grid\"\n[[vary]]\nname = \"vehicle.legs.aux.mas\"\nvalues = [1.0]\n", "legs.aux.mas"),
        ("[design]\nkind = \"monte_carlo\"\nsamples = 5\n[[vary]]\nname = \"init.vx\"\nmin = 0.0\nmax = 1.0\n", "seed"),
        ("[design]\nkind = \"grid\"\n[[vary]]\nname = \"init.vx\"\nvalues = [1.0]\n[run]\ndt_quiet = 0.0015\n", "dt_quiet"),
        ("[design]\nkind = \"grid\"\nsampels = 3\n", "sampels"),
        ("[design]\nkind = \"grid\"\n[[vary]]\nname = \"modes\"\nvalues = [1.5]\n", "modes"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let p = write(&dir, &format!("bad{i}.toml"), text);
        let o = td(&["envelope", s(&p), "--out-dir", s(&dir.join(format!("o{i}"))), "--quiet"]);
        assert_eq!(code(&o), 2, "{text}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{text}: {}", stderr(&o));
    }
}
