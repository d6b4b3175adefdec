//! The model's code calls the transcendental functions of `touchdown_core::fmath` (one
//! implementation on every platform), never the `f64` methods that call the platform's C
//! library: one such call makes the FMU's bits differ between Linux and Windows (issue 16).

use std::path::{Path, PathBuf};

/// Method names of `f64` that call the C library (sqrt, abs, powi, ... are exact or
/// deterministic and allowed; `f64::log(base)` is left out: its name is the FMU logger's method).
const PLATFORM_LIBM: &[&str] = &[
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh", "exp", "exp2", "exp_m1", "ln", "log2", "log10",
    "ln_1p", "powf", "hypot", "cbrt", "sin_cos",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") && p.file_name().is_some_and(|n| n != "tests.rs") {
            out.push(p);
        }
    }
}

/// `.name(` call sites of the listed methods in `code` (1-based line numbers). A method call on
/// a receiver is `.name(` preceded by an identifier character, `)` or `]`; `fmath::name(` and
/// `libm::name(` are paths, not method calls.
fn platform_calls(code: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (ln, line) in code.lines().enumerate() {
        let text = line.split("//").next().unwrap_or("");
        let b = text.as_bytes();
        for name in PLATFORM_LIBM {
            let pat = format!(".{name}(");
            let mut from = 0;
            while let Some(k) = text[from..].find(&pat) {
                let at = from + k;
                let prev = if at > 0 { b[at - 1] } else { b' ' };
                if prev.is_ascii_alphanumeric() || prev == b'_' || prev == b')' || prev == b']' {
                    found.push((ln + 1, format!("{name}: {}", line.trim())));
                }
                from = at + pat.len();
            }
        }
    }
    found
}

#[test]
fn the_scanner_finds_a_method_call_and_ignores_paths_and_comments() {
    assert_eq!(platform_calls("let y = x.sin();").len(), 1);
    assert_eq!(platform_calls("let y = (a * b).powf(2.5) + v[0].exp();").len(), 2);
    assert!(platform_calls("let y = fmath::sin(x); // x.cos() in a comment").is_empty());
    assert!(platform_calls("let y = x.sqrt().abs().powi(2);").is_empty());
}

#[test]
fn model_code_calls_no_platform_libm() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in ["crates/core/src", "crates/model/src", "crates/sim/src", "crates/deckmotion/src", "src"] {
        let d = root.join(dir);
        if d.is_dir() {
            rust_files(&d, &mut files);
        }
    }
    assert!(files.len() > 20, "found only {} source files under {}", files.len(), root.display());
    let mut bad = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        // Test modules (at the end of a file by this project's convention) may use the methods.
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (ln, what) in platform_calls(code) {
            bad.push(format!("{}:{ln}: {what}", f.strip_prefix(&root).unwrap_or(f).display()));
        }
    }
    assert!(bad.is_empty(), "calls of the platform's libm (use touchdown_core::fmath):\n{}", bad.join("\n"));
}
