//! Build script of touchdown-deckmotion: value references, variable descriptors and the output
//! dispatch generated from this crate's variable table `variables.toml` (crates/vartable), as
//! crates/sim/build.rs does for touchdown.
use std::path::PathBuf;

use touchdown_vartable::gen::Generated;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let table = Generated::from_file_for_build(&manifest.join("variables.toml"));
    std::fs::write(out.join("vars_gen.rs"), table.rust_code()).unwrap();
    std::fs::write(out.join("modelDescription.xml"), table.model_description(env!("CARGO_PKG_VERSION"))).unwrap();
}
