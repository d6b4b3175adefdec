//! Packaging of `touchdown.fmu`: a zip with `modelDescription.xml`, `binaries/linux64/touchdown.so`
//! (the cdylib stripped of its debug information),
//! `resources/` (the vehicle file and data tables of the repository's `resources/`) and
//! `documentation/index.html` (generated from the variable table, stating the glibc version the
//! binary needs).
use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::vars;

/// Errors of [`package_fmu`]; each names the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The zip archive could not be written.
    #[error("writing {path}: {source}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The zip error.
        #[source]
        source: zip::result::ZipError,
    },
    /// The binary is not a usable shared library.
    #[error("{path}: {reason}")]
    Binary {
        /// The binary.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// The repository's `resources/` directory (compile-time location of this crate).
pub fn repo_resources() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources")
}

const DOC_TEMPLATE: &str = include_str!("../modelDescription/documentation.html");

/// Write `out` (e.g. `target/fmu/touchdown.fmu`) from the built cdylib `cdylib`
/// (`target/release/libtouchdown.so`) and the repository's `resources/`.
pub fn package_fmu(cdylib: &Path, out: &Path) -> Result<(), PackageError> {
    package_fmu_with_resources(cdylib, &repo_resources(), out)
}

/// [`package_fmu`] with another resources directory.
pub fn package_fmu_with_resources(cdylib: &Path, resources: &Path, out: &Path) -> Result<(), PackageError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    let so = std::fs::read(cdylib).map_err(io(cdylib))?;
    if so.len() < 4 || &so[..4] != b"\x7fELF" {
        return Err(PackageError::Binary { path: cdylib.into(), reason: "not an ELF shared library".into() });
    }
    let glibc = required_glibc(cdylib, &so);
    let so = strip_debug_info(cdylib, out)?;
    let mut files = Vec::new();
    if resources.is_dir() {
        collect_files(resources, resources, &mut files).map_err(io(resources))?;
    }
    files.sort();
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let tmp = out.with_extension("fmu.part");
    let file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
    let zerr = |source| PackageError::Zip { path: out.to_path_buf(), source };
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let add = |zip: &mut zip::ZipWriter<std::fs::File>, name: &str, data: &[u8]| -> Result<(), PackageError> {
        zip.start_file(name, opts).map_err(zerr)?;
        zip.write_all(data).map_err(io(out))
    };
    add(&mut zip, "modelDescription.xml", vars::MODEL_DESCRIPTION_XML.as_bytes())?;
    add(&mut zip, "binaries/linux64/touchdown.so", &so)?;
    for rel in &files {
        let data = std::fs::read(resources.join(rel)).map_err(io(&resources.join(rel)))?;
        add(&mut zip, &format!("resources/{}", rel.replace('\\', "/")), &data)?;
    }
    let doc = documentation(glibc.as_deref(), &files);
    add(&mut zip, "documentation/index.html", doc.as_bytes())?;
    zip.finish().map_err(zerr)?;
    std::fs::rename(&tmp, out).map_err(io(out))?;
    Ok(())
}

/// The cdylib without its debug information (`objcopy --strip-debug`): the release profile keeps
/// line tables for `touchdown bench` and profiling (the .so is 38.6 MB), the shipped binary does
/// not need them (4.7 MB). Symbols and the FMI exports are untouched.
pub fn strip_debug_info(cdylib: &Path, out: &Path) -> Result<Vec<u8>, PackageError> {
    let tmp = out.with_extension("so.stripped");
    if let Some(dir) = tmp.parent() {
        std::fs::create_dir_all(dir).map_err(|source| PackageError::Io { path: dir.into(), source })?;
    }
    let status = std::process::Command::new("objcopy").arg("--strip-debug").arg(cdylib).arg(&tmp).status();
    let fail = |reason: String| PackageError::Binary { path: cdylib.into(), reason };
    match status {
        Ok(s) if s.success() => {}
        Ok(s) => return Err(fail(format!("objcopy --strip-debug failed ({s})"))),
        Err(e) => return Err(fail(format!("objcopy (binutils) is needed to strip the debug information: {e}"))),
    }
    let bytes = std::fs::read(&tmp).map_err(|source| PackageError::Io { path: tmp.clone(), source })?;
    let _ = std::fs::remove_file(&tmp);
    Ok(bytes)
}

fn collect_files(root: &Path, dir: &Path, out: &mut Vec<String>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let p = e.path();
        if p.is_dir() {
            collect_files(root, &p, out)?;
        } else {
            out.push(p.strip_prefix(root).unwrap().to_string_lossy().into_owned());
        }
    }
    Ok(())
}

/// Highest `GLIBC_x.y[.z]` symbol version the shared library needs: from `objdump -T` when
/// available, else from the version strings in the file.
pub fn required_glibc(path: &Path, bytes: &[u8]) -> Option<String> {
    let text = std::process::Command::new("objdump")
        .arg("-T")
        .arg(path)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    match text {
        Some(t) => max_glibc(t.as_bytes()),
        None => max_glibc(bytes),
    }
}

/// Highest `GLIBC_<digits and dots>` version mentioned in `text`.
pub fn max_glibc(text: &[u8]) -> Option<String> {
    let pat = b"GLIBC_";
    let mut best: Option<Vec<u32>> = None;
    let mut i = 0;
    while i + pat.len() <= text.len() {
        if &text[i..i + pat.len()] == pat {
            let mut j = i + pat.len();
            while j < text.len() && (text[j].is_ascii_digit() || text[j] == b'.') {
                j += 1;
            }
            let s = std::str::from_utf8(&text[i + pat.len()..j]).unwrap_or("");
            let v: Option<Vec<u32>> = s.split('.').map(|p| p.parse().ok()).collect();
            if let Some(v) = v.filter(|v| !v.is_empty()) {
                if best.as_ref().is_none_or(|b| v > *b) {
                    best = Some(v);
                }
            }
            i = j;
        } else {
            i += 1;
        }
    }
    best.map(|v| v.iter().map(u32::to_string).collect::<Vec<_>>().join("."))
}

/// The documentation page: the template with the variable table, the GUID, the version, the
/// glibc requirement and the list of resource files filled in.
pub fn documentation(glibc: Option<&str>, resources: &[String]) -> String {
    let res: String = resources.iter().map(|r| format!("<li><code>resources/{r}</code></li>\n")).collect();
    DOC_TEMPLATE
        .replace("{{VERSION}}", env!("CARGO_PKG_VERSION"))
        .replace("{{GUID}}", vars::GUID)
        .replace("{{GLIBC}}", glibc.unwrap_or("unknown (objdump not available at packaging time)"))
        .replace("{{RESOURCES}}", &res)
        .replace("{{VARIABLES}}", vars::VARIABLES_HTML)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_version_is_the_highest() {
        let t = b"0 DF *UND* GLIBC_2.2.5 memcpy\n0 DF *UND* GLIBC_2.34 __libc_start_main\nGLIBC_2.3.4 x GLIBC_PRIVATE";
        assert_eq!(max_glibc(t).as_deref(), Some("2.34"));
        assert_eq!(max_glibc(b"no versions").as_deref(), None);
    }

    #[test]
    fn documentation_has_every_variable_and_the_glibc() {
        let d = documentation(Some("2.34"), &["vehicle.toml".into()]);
        assert!(d.contains("glibc 2.34"));
        assert!(d.contains("resources/vehicle.toml"));
        for v in vars::VARIABLES.iter() {
            assert!(d.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
        }
        assert!(!d.contains("{{"), "unfilled placeholder");
    }

    #[test]
    fn rejects_a_non_elf_binary() {
        let dir = std::env::temp_dir().join(format!("td-pkg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fake = dir.join("lib.so");
        std::fs::write(&fake, b"not elf").unwrap();
        let e = package_fmu(&fake, &dir.join("x.fmu")).unwrap_err();
        assert!(e.to_string().contains("ELF"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
