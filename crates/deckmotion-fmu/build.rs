//! Build script of deckmotion.fmu's binary: the linker version script (exactly the 34 FMI
//! functions exported) and `-z nodelete` (ARCHITECTURE.md, the unload invariant). The value
//! references, descriptors, GUID and dispatch come from touchdown-deckmotion's build script, which
//! generates them from the same table, crates/deckmotion/variables.toml.
use std::path::PathBuf;

use touchdown_vartable::gen::exports_map;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let map_path = out.join("exports.map");
    std::fs::write(&map_path, exports_map()).unwrap();
    if std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default() == "linux" {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", map_path.display());
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}
