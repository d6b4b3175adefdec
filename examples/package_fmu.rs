//! Package `touchdown.fmu` from built cdylibs.
//!
//! `cargo build --release --lib && cargo run --release --example package_fmu [-- CDYLIB [OUT]]`
//! (defaults: `target/release/libtouchdown.so` as `binaries/linux64`, `target/fmu/touchdown.fmu`).
//!
//! Several platforms (`scripts/cross/build.sh`):
//! `cargo run --release --example package_fmu -- --out OUT --binary linux64=LIB.so
//!  --binary aarch64-linux=LIB.so --binary win64=LIB.dll`.
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut out = None;
    let mut binaries: Vec<(String, PathBuf)> = Vec::new();
    let mut positional = Vec::new();
    let mut args = std::env::args().skip(1);
    let usage = "usage: package_fmu [CDYLIB [OUT]] | package_fmu --out OUT --binary FOLDER=LIB [--binary FOLDER=LIB ...]";
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().unwrap_or_else(|| fail(usage)))),
            "--binary" => {
                let b = args.next().unwrap_or_else(|| fail(usage));
                let Some((folder, lib)) = b.split_once('=') else {
                    fail(&format!("--binary {b}: expected FOLDER=LIB, e.g. win64=target/x86_64-pc-windows-gnu/release/touchdown.dll"))
                };
                binaries.push((folder.to_string(), PathBuf::from(lib)));
            }
            "-h" | "--help" => {
                println!("{usage}");
                return;
            }
            _ => positional.push(PathBuf::from(a)),
        }
    }
    if !binaries.is_empty() && !positional.is_empty() {
        fail(usage);
    }
    if binaries.is_empty() {
        let so = positional.first().cloned().unwrap_or_else(|| root.join("target/release/libtouchdown.so"));
        binaries.push(("linux64".into(), so));
        if out.is_none() {
            out = positional.get(1).cloned();
        }
    }
    let out = out.unwrap_or_else(|| root.join("target/fmu/touchdown.fmu"));
    let pairs: Vec<(&str, &std::path::Path)> = binaries.iter().map(|(f, p)| (f.as_str(), p.as_path())).collect();
    match touchdown::packaging::package_fmu_platforms(&pairs, &touchdown::packaging::repo_resources(), &out) {
        Ok(()) => println!("wrote {}", out.display()),
        Err(e) => fail(&format!("error: {e}")),
    }
}

fn fail(msg: &str) -> ! {
    eprintln!("{msg}");
    std::process::exit(1);
}
