//! The oracle of fmu-tests/test_deckmotion.py: `DeckMotion::sample` of touchdown-deckmotion
//! (not the FMU) for parameters given by name, at the times t0 + (k + 1) h, k = 0 .. n - 1 (the
//! times fmpy's fixed-step master gives the FMU: `t + h` from the communication point
//! `t = t0 + k h` computed the same way), one line per time: the time and the outputs of
//! crates/deckmotion/variables.toml in table order, in Rust's shortest round-trip form.
//!
//!     deck_samples T0 H N [NAME=VALUE ...]
use std::path::Path;

use touchdown_deckmotion::config::DeckConfig;
use touchdown_deckmotion::vars::{self, Causality, VARIABLES};
use touchdown_deckmotion::DeckMotion;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: deck_samples T0 H N [NAME=VALUE ...]");
        std::process::exit(2);
    }
    let num = |s: &str| s.parse::<f64>().unwrap_or_else(|_| panic!("`{s}` is not a number"));
    let (t0, h) = (num(&args[0]), num(&args[1]));
    let n: usize = args[2].parse().expect("N: an integer");
    let mut c = DeckConfig::default();
    for a in &args[3..] {
        let (k, v) = a.split_once('=').expect("NAME=VALUE");
        c.set_from_str(k, v).unwrap_or_else(|e| panic!("{e}"));
    }
    let m = DeckMotion::new(&c.resolve(Path::new("")).unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}"));
    let outs: Vec<_> = VARIABLES.iter().filter(|v| v.causality == Causality::Output).collect();
    println!("time,{}", outs.iter().map(|v| v.name).collect::<Vec<_>>().join(","));
    for k in 0..n {
        let t = (t0 + k as f64 * h) + h;
        let s = m.sample(t);
        let vals: Vec<String> = outs.iter().map(|v| format!("{:?}", vars::get_real_output(&s, v.vr).expect("a Real output"))).collect();
        println!("{t:?},{}", vals.join(","));
    }
}
