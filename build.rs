//! Build script of the FMU: `modelDescription.xml`, the documentation's variable table and the
//! linker version script, generated from the one variable table `modelDescription/variables.toml`
//! (crates/vartable). The value references and the dispatch onto `Inputs` / `Outputs` are
//! generated from the same table by touchdown-sim's build script.
use std::path::PathBuf;

use touchdown_vartable::gen::{exports_map, Generated};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let table = Generated::from_file_for_build(&manifest.join("modelDescription/variables.toml"));
    let version = std::env::var("CARGO_PKG_VERSION").unwrap();
    std::fs::write(out.join("modelDescription.xml"), table.model_description(&version)).unwrap();
    std::fs::write(out.join("variables.html"), table.html_table()).unwrap();
    std::fs::write(out.join("guid.txt"), table.guid()).unwrap();
    // Export only the FMI functions from the cdylib (and keep the Rust runtime's symbols local).
    let map_path = out.join("exports.map");
    std::fs::write(&map_path, exports_map()).unwrap();
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os == "linux" {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", map_path.display());
        // Never unmapped by dlclose: a thread that called the FMU registered thread-local
        // destructors (faer's gemm scratch), and if it exits after the importer unloaded the
        // library, glibc 2.17 (no __cxa_thread_atexit_impl, so std's pthread-key fallback) would
        // call them in unmapped code (rust-lang/rust#91979). glibc >= 2.18 pins such a library
        // anyway. Tested by fmu-tests/cross/harness.c (`unload ... threads`, HARNESS_TLS_NO_PIN=1).
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}
