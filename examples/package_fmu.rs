//! Package `touchdown.fmu` from a built cdylib.
//!
//! `cargo build --release --lib && cargo run --release --example package_fmu [-- CDYLIB [OUT]]`
//! (defaults: `target/release/libtouchdown.so`, `target/fmu/touchdown.fmu`).
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut args = std::env::args().skip(1);
    let so = args.next().map(PathBuf::from).unwrap_or_else(|| root.join("target/release/libtouchdown.so"));
    let out = args.next().map(PathBuf::from).unwrap_or_else(|| root.join("target/fmu/touchdown.fmu"));
    match touchdown::packaging::package_fmu(&so, &out) {
        Ok(()) => println!("wrote {}", out.display()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
