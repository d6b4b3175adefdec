//! Build script of touchdown-sim: the value references, the variable descriptors and the get/set
//! dispatch onto `Inputs` / `Outputs` (`src/vars.rs` includes them), generated from the FMU's one
//! variable table `modelDescription/variables.toml` at the workspace root (crates/vartable).
use std::path::PathBuf;

use touchdown_vartable::gen::Generated;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let table = Generated::from_file_for_build(&manifest.join("../../modelDescription/variables.toml"));
    std::fs::write(out.join("vars_gen.rs"), table.rust_code()).unwrap();
}
