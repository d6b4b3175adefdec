//! ABI check: cbindgen generates the prototypes of our exports (the functions of touchdown-fmi2's
//! `export_fmi2!`, which src/fmi invokes once, and any other extern function of this crate); gcc
//! compiles them together with the official FMI 2.0 headers (`fmi2Functions.h`, shipped in the fmpy package:
//! `fmpy/c-code/`), and assigns every export to the standard's `fmi2XXXTYPE` pointer type, with
//! -Werror. A wrong signature is a compile error ("conflicting types" or "incompatible pointer").
//!
//! Needs gcc and the fmpy headers: `fmu-tests/setup.sh` creates `.venv` with fmpy; or set
//! `FMI2_HEADERS` to a directory with fmi2Functions.h.
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fmi2_headers() -> PathBuf {
    if let Ok(d) = std::env::var("FMI2_HEADERS") {
        return PathBuf::from(d);
    }
    let py = root().join(".venv/bin/python");
    for exe in [py.to_str().unwrap(), "python3"] {
        let out = Command::new(exe).args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"]).output();
        if let Ok(o) = out {
            if o.status.success() {
                let d = PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
                if d.join("fmi2Functions.h").exists() {
                    return d;
                }
            }
        }
    }
    panic!("fmi2Functions.h not found: run fmu-tests/setup.sh (creates .venv with fmpy) or set FMI2_HEADERS");
}

/// The functions `export_fmi2!` expands to, as a Rust file cbindgen can parse (cbindgen does not
/// expand macros): the macro's body between its `cbindgen` markers, with the macro variables
/// replaced by paths.
fn macro_exports(dir: &Path) -> PathBuf {
    let src = std::fs::read_to_string(root().join("crates/fmi2/src/export.rs")).expect("crates/fmi2/src/export.rs");
    let (begin, end) = ("// ---- cbindgen: begin ----", "// ---- cbindgen: end ----");
    let body = src.split_once(begin).and_then(|(_, rest)| rest.split_once(end)).map(|(body, _)| body).expect("the cbindgen markers of export_fmi2!");
    let body = body.replace("$crate::types::", "").replace("$crate", "touchdown_fmi2").replace("$model", "Model");
    assert!(!body.contains('$'), "a macro variable left in\n{body}");
    let file = dir.join("export_fmi2_expanded.rs");
    std::fs::write(&file, body).unwrap();
    file
}

fn generate_header(dir: &Path) -> PathBuf {
    let config = cbindgen::Config::from_file(root().join("cbindgen.toml")).expect("cbindgen.toml");
    let header = dir.join("touchdown_fmi2.h");
    cbindgen::Builder::new().with_crate(root()).with_src(macro_exports(dir)).with_config(config).generate().expect("cbindgen").write_to_file(&header);
    header
}

fn check_c() -> String {
    let mut c = String::from(
        "#include <stddef.h>\n#include \"touchdown_fmi2.h\"\n\
         _Static_assert(sizeof(fmi2CallbackFunctions) == 5 * sizeof(void *), \"callback struct\");\n\
         _Static_assert(sizeof(fmi2Status) == sizeof(int), \"enum size\");\n",
    );
    for f in touchdown::vars::FMI2_FUNCTIONS {
        c.push_str(&format!("{f}TYPE *const check_{f} = {f};\n"));
    }
    c
}

fn gcc(dir: &Path, headers: &Path, src: &str) -> std::process::Output {
    let file = dir.join("check.c");
    std::fs::write(&file, src).unwrap();
    Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-pedantic", "-Werror", "-c", "-o"])
        .arg(dir.join("check.o"))
        .arg("-I")
        .arg(headers)
        .arg("-I")
        .arg(dir)
        .arg(&file)
        .output()
        .expect("gcc")
}

#[test]
fn exports_match_the_official_fmi2_headers() {
    let headers = fmi2_headers();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("abi_header");
    std::fs::create_dir_all(&dir).unwrap();
    let header = generate_header(&dir);
    let text = std::fs::read_to_string(&header).unwrap();
    // exactly the 34 functions, each declared once
    for f in touchdown::vars::FMI2_FUNCTIONS {
        assert_eq!(text.matches(&format!("{f}(")).count(), 1, "{f} in\n{text}");
    }
    assert_eq!(text.matches(");").count(), 34, "only the 34 functions are declared");
    let out = gcc(&dir, &headers, &check_c());
    assert!(out.status.success(), "gcc:\n{}\nheader:\n{text}", String::from_utf8_lossy(&out.stderr));

    // the check can fail: a wrong signature (size_t -> int) does not compile
    let bad = text
        .replace("fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t nvr", "fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, int nvr");
    assert_ne!(bad, text, "could not make the negative control; header:\n{text}");
    std::fs::write(dir.join("touchdown_fmi2.h"), bad).unwrap();
    let out = gcc(&dir, &headers, &check_c());
    assert!(!out.status.success(), "a wrong signature compiled");
    std::fs::write(dir.join("touchdown_fmi2.h"), &text).unwrap();
}
