//! `touchdown package`: an FMU archive (zip, deflate) from a model's variable table and its built
//! libraries, for any FMU built on touchdown-fmi2 (touchdown.fmu by default). It holds
//! `modelDescription.xml` (generated here from the model's `variables.toml` by
//! touchdown-vartable, the same generator the FMU's build script runs, so the GUID is the one
//! compiled into the binary: each binary is checked to contain it), one binary per platform
//! (`binaries/linux64/<modelIdentifier>.so` by default; several, e.g. `win64/...dll` and
//! `aarch64-linux/...so` from `scripts/cross/build.sh`), `resources/` (the files of a resources
//! directory) and `documentation/index.html` (a template filled with the variable table, the
//! GUID, the platforms with the glibc each Linux binary needs, and the resource files).
//!
//! The FMU crates themselves link no zip code: packaging is this command's (issue 10).
use std::io::Write;
use std::path::{Path, PathBuf};

use touchdown_vartable::gen::Generated;
use zip::write::SimpleFileOptions;

/// Errors of packaging; each names the file concerned.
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
    /// The variable table or the documentation template is not usable.
    #[error("{path}: {reason}")]
    Table {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// The repository's root (compile-time location of this crate: `crates/cli/../..`).
pub fn repo_root() -> PathBuf {
    let cli = Path::new(env!("CARGO_MANIFEST_DIR"));
    cli.ancestors().nth(2).unwrap_or(cli).to_path_buf()
}

/// The repository's `resources/` directory (touchdown's vehicle file and tables).
pub fn repo_resources() -> PathBuf {
    repo_root().join("resources")
}

/// What an FMU archive is made of besides its binaries: the model description and the
/// documentation page's parts, from one variable table.
#[derive(Debug, Clone)]
pub struct FmuSource {
    /// The `modelIdentifier`: the binaries' file name (`touchdown` -> `touchdown.so`).
    pub model_identifier: String,
    /// The GUID (a hash of the table's text); every binary must contain it.
    pub guid: String,
    /// The FMU's version (modelDescription.xml's `version`, the documentation's).
    pub version: String,
    /// modelDescription.xml.
    pub model_description: String,
    /// The variable table of the documentation page (HTML).
    pub variables_html: String,
    /// The documentation page's template (placeholders `{{VERSION}}`, `{{GUID}}`,
    /// `{{PLATFORMS}}`, `{{RESOURCES}}`, `{{VARIABLES}}`).
    pub doc_template: String,
}

impl FmuSource {
    /// touchdown.fmu's: the repository's `modelDescription/variables.toml` and
    /// `modelDescription/documentation.html`, this workspace's version.
    pub fn touchdown() -> Result<FmuSource, PackageError> {
        let md = repo_root().join("modelDescription");
        FmuSource::from_files(&md.join("variables.toml"), &md.join("documentation.html"), env!("CARGO_PKG_VERSION"))
    }

    /// From a model's variable table and documentation template (files), for FMU version
    /// `version`. A table the generator refuses is an error naming the table and the problem.
    pub fn from_files(table: &Path, doc_template: &Path, version: &str) -> Result<FmuSource, PackageError> {
        let read = |p: &Path| std::fs::read_to_string(p).map_err(|source| PackageError::Io { path: p.into(), source });
        let text = read(table)?;
        let doc_template = read(doc_template)?;
        let name = table.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned());
        let g = generate(&text, &name).map_err(|reason| PackageError::Table { path: table.into(), reason })?;
        Ok(FmuSource {
            model_identifier: g.model_identifier().to_string(),
            guid: g.guid().to_string(),
            version: version.to_string(),
            model_description: g.model_description(version),
            variables_html: g.html_table(),
            doc_template,
        })
    }
}

/// The generator's output for a table. The generator is made for build scripts, where it panics
/// with a message naming the problem; here the message becomes the error (the default panic
/// report is silenced meanwhile: the command reports the error itself).
fn generate(text: &str, name: &str) -> Result<Generated, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = std::panic::catch_unwind(|| Generated::from_str(text, name));
    std::panic::set_hook(hook);
    r.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "the variable table generator failed".into())
    })
}

/// `touchdown package`'s options; every `None` takes touchdown.fmu's default.
#[derive(Debug, Clone, Default)]
pub struct PackageOptions {
    /// The model's variable table (default: the repository's `modelDescription/variables.toml`).
    pub table: Option<PathBuf>,
    /// The documentation template (default: `documentation.html` beside the table).
    pub doc: Option<PathBuf>,
    /// The resources directory (default: the repository's `resources/` for touchdown's table,
    /// none for another table).
    pub resources: Option<PathBuf>,
    /// `(folder, library)` pairs (default: `linux64` = the repository's
    /// `target/release/lib<modelIdentifier>.so`).
    pub binaries: Vec<(String, PathBuf)>,
    /// The archive (default: the repository's `target/fmu/<modelIdentifier>.fmu`).
    pub out: Option<PathBuf>,
    /// The FMU version (default: this workspace's).
    pub version: Option<String>,
}

/// `touchdown package`: write the FMU; the path written. Bad inputs (tables, binaries, folders)
/// are usage errors naming the file; a failure to write the archive a runtime error.
pub fn package(o: &PackageOptions) -> Result<PathBuf, crate::commands::CmdError> {
    use crate::commands::CmdError;
    let err = |e: PackageError| match e {
        PackageError::Zip { .. } => CmdError::Runtime(e.to_string()),
        e => CmdError::Usage(e.to_string()),
    };
    let root = repo_root();
    let table = o.table.clone().unwrap_or_else(|| root.join("modelDescription/variables.toml"));
    let doc = o.doc.clone().unwrap_or_else(|| table.with_file_name("documentation.html"));
    let version = o.version.clone().unwrap_or_else(|| env!("CARGO_PKG_VERSION").to_string());
    let src = FmuSource::from_files(&table, &doc, &version).map_err(err)?;
    let resources = match (&o.resources, &o.table) {
        (Some(r), _) => {
            if !r.is_dir() {
                return Err(CmdError::Usage(format!("--resources {}: not a directory", r.display())));
            }
            r.clone()
        }
        (None, None) => repo_resources(),
        (None, Some(_)) => PathBuf::new(), // none
    };
    let mut binaries = o.binaries.clone();
    if binaries.is_empty() {
        binaries.push(("linux64".into(), root.join(format!("target/release/lib{}.so", src.model_identifier))));
    }
    let out = o.out.clone().unwrap_or_else(|| root.join(format!("target/fmu/{}.fmu", src.model_identifier)));
    let pairs: Vec<(&str, &Path)> = binaries.iter().map(|(f, p)| (f.as_str(), p.as_path())).collect();
    package_fmu_platforms(&src, &pairs, &resources, &out).map_err(err)?;
    Ok(out)
}

/// Write touchdown.fmu at `out` from the built cdylib `cdylib` (`target/release/libtouchdown.so`,
/// packaged as `binaries/linux64/touchdown.so`) and the repository's `resources/`.
pub fn package_fmu(cdylib: &Path, out: &Path) -> Result<(), PackageError> {
    package_fmu_platforms(&FmuSource::touchdown()?, &[("linux64", cdylib)], &repo_resources(), out)
}

/// A platform folder of `binaries/` this packager knows: the library's file extension, the
/// container format (`true` ELF, `false` PE) and the machine code the binary must carry.
struct PlatformKind {
    folder: &'static str,
    ext: &'static str,
    elf: bool,
    machine: u16,
    description: &'static str,
}

/// `linux64`/`win64` are FMI 2.0's names; FMI 2.0 names no ARM Linux folder, so aarch64 takes
/// FMI 3.0's platform tuple (`aarch64-linux`), which FMI 3.0 also uses for the others.
const PLATFORMS: &[PlatformKind] = &[
    PlatformKind { folder: "linux64", ext: "so", elf: true, machine: 0x3e, description: "Linux x86-64" },
    PlatformKind { folder: "x86_64-linux", ext: "so", elf: true, machine: 0x3e, description: "Linux x86-64" },
    PlatformKind { folder: "aarch64-linux", ext: "so", elf: true, machine: 0xb7, description: "Linux aarch64" },
    PlatformKind { folder: "win64", ext: "dll", elf: false, machine: 0x8664, description: "Windows x64" },
    PlatformKind { folder: "x86_64-windows", ext: "dll", elf: false, machine: 0x8664, description: "Windows x64" },
];

/// Check that `bin` is a shared library of the platform of `binaries/<folder>`.
fn check_binary(kind: &PlatformKind, path: &Path, bin: &[u8]) -> Result<(), PackageError> {
    let bad = |reason: String| PackageError::Binary { path: path.into(), reason };
    let u16_at = |i: usize| bin.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let machine = if kind.elf {
        if bin.len() < 20 || &bin[..4] != b"\x7fELF" {
            return Err(bad(format!("not an ELF shared library (binaries/{} needs one)", kind.folder)));
        }
        u16_at(18)
    } else {
        let pe = bin.get(0x3c..0x40).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        match pe {
            Some(pe) if &bin[..2] == b"MZ" && bin.get(pe..pe + 4) == Some(b"PE\0\0") => u16_at(pe + 4),
            _ => return Err(bad(format!("not a PE (Windows) DLL (binaries/{} needs one)", kind.folder))),
        }
    };
    if machine != Some(kind.machine) {
        return Err(bad(format!(
            "machine type {:#x} is not the one of binaries/{} ({}, {:#x})",
            machine.unwrap_or(0),
            kind.folder,
            kind.description,
            kind.machine
        )));
    }
    Ok(())
}

/// Write the FMU of `src` at `out` with one binary per platform: `(folder, library)` pairs, the
/// folder a name under `binaries/` (`linux64`, `aarch64-linux`, `win64`, or FMI 3.0's
/// `x86_64-linux`, `x86_64-windows`), the library packaged there as `<modelIdentifier>.so` /
/// `.dll`. Each binary is checked to be a shared library for its folder's platform and to carry
/// the model description's GUID (a binary of another model or of another version of the table is
/// refused); `resources` (if it is a directory) is packaged as `resources/`.
pub fn package_fmu_platforms(src: &FmuSource, binaries: &[(&str, &Path)], resources: &Path, out: &Path) -> Result<(), PackageError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    if binaries.is_empty() {
        return Err(PackageError::Binary { path: out.into(), reason: "no binary to package".into() });
    }
    let mut bins = Vec::new();
    let mut platforms = Vec::new();
    for &(folder, path) in binaries {
        let Some(kind) = PLATFORMS.iter().find(|k| k.folder == folder) else {
            let known: Vec<_> = PLATFORMS.iter().map(|k| k.folder).collect();
            return Err(PackageError::Binary { path: path.into(), reason: format!("unknown platform folder `{folder}` (known: {})", known.join(", ")) });
        };
        if bins.iter().any(|(k, _): &(&PlatformKind, _)| k.folder == folder) {
            return Err(PackageError::Binary { path: path.into(), reason: format!("binaries/{folder} given twice") });
        }
        let bin = std::fs::read(path).map_err(io(path))?;
        check_binary(kind, path, &bin)?;
        if !contains(&bin, src.guid.as_bytes()) {
            return Err(PackageError::Binary {
                path: path.into(),
                reason: format!(
                    "does not contain the GUID {} of the variable table: not a `{}` binary built from this table (rebuild it, or package it with its own table)",
                    src.guid, src.model_identifier
                ),
            });
        }
        // The release build of this machine keeps its debug line tables (touchdown bench,
        // profiling): the shipped x86-64 Linux binary is stripped of them (the cross builds have
        // none).
        let bin = if kind.elf && kind.machine == 0x3e && contains(&bin, b".debug_info\0") { strip_debug_info(path, out)? } else { bin };
        platforms.push(Platform {
            file: format!("binaries/{folder}/{}.{}", src.model_identifier, kind.ext),
            description: kind.description.to_string(),
            glibc: if kind.elf { required_glibc(path, &bin) } else { None },
            libgcc_s: kind.elf && contains(&bin, b"libgcc_s.so.1\0"),
            dlls: if kind.elf { None } else { dll_imports(path) },
        });
        bins.push((kind, bin));
    }
    let mut files = Vec::new();
    if !resources.as_os_str().is_empty() && resources.is_dir() {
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
    add(&mut zip, "modelDescription.xml", src.model_description.as_bytes())?;
    for ((_, bin), p) in bins.iter().zip(&platforms) {
        add(&mut zip, &p.file, bin)?;
    }
    for rel in &files {
        let data = std::fs::read(resources.join(rel)).map_err(io(&resources.join(rel)))?;
        add(&mut zip, &format!("resources/{}", rel.replace('\\', "/")), &data)?;
    }
    let doc = documentation(src, &platforms, &files);
    add(&mut zip, "documentation/index.html", doc.as_bytes())?;
    zip.finish().map_err(zerr)?;
    std::fs::rename(&tmp, out).map_err(io(out))?;
    Ok(())
}

/// The cdylib without its debug information (`objcopy --strip-debug`): the release profile keeps
/// line tables for `touchdown bench` and profiling (about 4.6 times the stripped size), the
/// shipped binary does not need them. Symbols and the FMI exports are untouched.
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

fn contains(hay: &[u8], needle: &[u8]) -> bool {
    hay.windows(needle.len()).any(|w| w == needle)
}

/// One binary of the FMU, as the documentation page describes it.
#[derive(Debug, Clone)]
pub struct Platform {
    /// Its path in the FMU (`binaries/linux64/touchdown.so`).
    pub file: String,
    /// The platform (`Linux x86-64`).
    pub description: String,
    /// The highest `GLIBC_` symbol version a Linux binary references.
    pub glibc: Option<String>,
    /// Whether a Linux binary needs `libgcc_s.so.1`.
    pub libgcc_s: bool,
    /// The DLLs a Windows binary imports (from `objdump -p`; `None` when objdump is missing).
    pub dlls: Option<Vec<String>>,
}

/// The DLLs a PE file imports, from `objdump -p` (Debian's binutils read PE) or
/// `x86_64-w64-mingw32-objdump -p`; `None` if neither runs.
pub fn dll_imports(path: &Path) -> Option<Vec<String>> {
    ["objdump", "x86_64-w64-mingw32-objdump"].iter().find_map(|tool| {
        let o = std::process::Command::new(tool).arg("-p").arg(path).output().ok().filter(|o| o.status.success())?;
        let mut dlls: Vec<String> =
            String::from_utf8_lossy(&o.stdout).lines().filter_map(|l| l.trim().strip_prefix("DLL Name: ").map(str::to_string)).collect();
        dlls.sort_by_key(|d| d.to_ascii_lowercase());
        dlls.dedup_by(|a, b| a.eq_ignore_ascii_case(b));
        Some(dlls)
    })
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
/// platforms (with the glibc each Linux binary needs) and the list of resource files filled in.
pub fn documentation(src: &FmuSource, platforms: &[Platform], resources: &[String]) -> String {
    let res: String = resources.iter().map(|r| format!("<li><code>resources/{r}</code></li>\n")).collect();
    let plat: String = platforms
        .iter()
        .map(|p| {
            let needs = if p.file.ends_with(".dll") {
                let dlls = match &p.dlls {
                    Some(d) => d.iter().map(|d| format!("<code>{d}</code>")).collect::<Vec<_>>().join(", "),
                    None => "not determined (objdump not available at packaging time)".into(),
                };
                format!(
                    "Windows 10 or later (Rust's minimum for this target). The GCC unwinder and \
                     threading support are linked in statically; it imports only DLLs of Windows \
                     itself: {dlls}."
                )
            } else {
                let glibc = p.glibc.as_deref().unwrap_or("unknown (objdump not available at packaging time)");
                let gcc = if p.libgcc_s { "and <code>libgcc_s.so.1</code>" } else { "and no <code>libgcc_s</code> (the unwinder is linked in)" };
                format!("It needs <b>glibc {glibc}</b> or newer (the highest <code>GLIBC_</code> symbol version it references) {gcc}.")
            };
            format!("<li><code>{}</code> ({}). {needs}</li>\n", p.file, p.description)
        })
        .collect();
    src.doc_template
        .replace("{{VERSION}}", &src.version)
        .replace("{{GUID}}", &src.guid)
        .replace("{{PLATFORMS}}", &plat)
        .replace("{{RESOURCES}}", &res)
        .replace("{{VARIABLES}}", &src.variables_html)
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

    fn linux64(glibc: &str, libgcc_s: bool) -> Platform {
        Platform { file: "binaries/linux64/touchdown.so".into(), description: "Linux x86-64".into(), glibc: Some(glibc.into()), libgcc_s, dlls: None }
    }

    #[test]
    fn documentation_has_every_variable_and_the_glibc() {
        let d = documentation(&FmuSource::touchdown().unwrap(), &[linux64("2.34", true)], &["vehicle.toml".into()]);
        assert!(d.contains("glibc 2.34"));
        assert!(d.contains("<code>binaries/linux64/touchdown.so</code> (Linux x86-64)"));
        assert!(d.contains("<code>libgcc_s.so.1</code>"));
        assert!(d.contains("resources/vehicle.toml"));
        for v in touchdown_sim::vars::VARIABLES.iter() {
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

    #[test]
    fn documentation_lists_every_platform() {
        let win = Platform {
            file: "binaries/win64/touchdown.dll".into(),
            description: "Windows x64".into(),
            glibc: None,
            libgcc_s: false,
            dlls: Some(vec!["KERNEL32.dll".into(), "msvcrt.dll".into()]),
        };
        let arm = Platform { file: "binaries/aarch64-linux/touchdown.so".into(), description: "Linux aarch64".into(), ..linux64("2.17", false) };
        let d = documentation(&FmuSource::touchdown().unwrap(), &[linux64("2.17", false), arm, win], &[]);
        assert_eq!(d.matches("glibc 2.17</b>").count(), 2, "both Linux binaries state the floor");
        assert!(d.contains("<code>binaries/aarch64-linux/touchdown.so</code> (Linux aarch64)"));
        assert!(d.contains("<code>binaries/win64/touchdown.dll</code> (Windows x64)"));
        assert!(d.contains("<code>KERNEL32.dll</code>, <code>msvcrt.dll</code>"));
        assert!(!d.contains("libgcc_s.so.1"), "neither Linux binary needs libgcc_s here");
    }

    /// A minimal file with the header fields `check_binary` reads.
    fn fake_elf(machine: u16) -> Vec<u8> {
        let mut b = b"\x7fELF".to_vec();
        b.resize(64, 0);
        b[18..20].copy_from_slice(&machine.to_le_bytes());
        b
    }

    fn fake_pe(machine: u16) -> Vec<u8> {
        let mut b = vec![0u8; 0x100];
        b[..2].copy_from_slice(b"MZ");
        b[0x3c..0x40].copy_from_slice(&0x80u32.to_le_bytes());
        b[0x80..0x84].copy_from_slice(b"PE\0\0");
        b[0x84..0x86].copy_from_slice(&machine.to_le_bytes());
        b
    }

    #[test]
    fn each_folder_takes_only_its_platforms_binary() {
        let kind = |f: &str| PLATFORMS.iter().find(|k| k.folder == f).unwrap();
        let p = Path::new("x");
        assert!(check_binary(kind("linux64"), p, &fake_elf(0x3e)).is_ok());
        assert!(check_binary(kind("aarch64-linux"), p, &fake_elf(0xb7)).is_ok());
        assert!(check_binary(kind("win64"), p, &fake_pe(0x8664)).is_ok());
        let e = check_binary(kind("linux64"), p, &fake_elf(0xb7)).unwrap_err().to_string();
        assert!(e.contains("machine type 0xb7") && e.contains("binaries/linux64"), "{e}");
        let e = check_binary(kind("aarch64-linux"), p, &fake_elf(0x3e)).unwrap_err().to_string();
        assert!(e.contains("aarch64"), "{e}");
        let e = check_binary(kind("win64"), p, &fake_elf(0x3e)).unwrap_err().to_string();
        assert!(e.contains("not a PE"), "{e}");
        let e = check_binary(kind("linux64"), p, &fake_pe(0x8664)).unwrap_err().to_string();
        assert!(e.contains("not an ELF"), "{e}");
    }

    #[test]
    fn unknown_or_repeated_folders_are_errors() {
        let dir = std::env::temp_dir().join(format!("td-pkg-plat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let src = FmuSource::touchdown().unwrap();
        let so = dir.join("lib.so");
        let mut bin = fake_elf(0x3e);
        bin.extend_from_slice(src.guid.as_bytes());
        std::fs::write(&so, bin).unwrap();
        let out = dir.join("x.fmu");
        let e = package_fmu_platforms(&src, &[("linux", &so)], &dir, &out).unwrap_err().to_string();
        assert!(e.contains("unknown platform folder `linux`") && e.contains("aarch64-linux"), "{e}");
        let e = package_fmu_platforms(&src, &[("linux64", &so), ("linux64", &so)], &dir, &out).unwrap_err().to_string();
        assert!(e.contains("given twice"), "{e}");
        let e = package_fmu_platforms(&src, &[], &dir, &out).unwrap_err().to_string();
        assert!(e.contains("no binary"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// The model description generated here at run time has the GUID touchdown-sim's build
    /// script generated from the same table (the one compiled into the FMU: fmi2Instantiate
    /// refuses any other).
    #[test]
    fn the_packaged_description_is_the_compiled_ones() {
        let src = FmuSource::touchdown().unwrap();
        assert_eq!(src.guid, touchdown_sim::vars::GUID);
        assert_eq!(src.model_identifier, "touchdown");
        assert!(src.model_description.contains(&format!("guid=\"{}\"", touchdown_sim::vars::GUID)));
        assert_eq!(src.model_description.matches("<ScalarVariable").count(), touchdown_sim::vars::VARIABLES.len());
    }

    /// A binary with the GUID is packaged with the description, the resources and the page; one
    /// without it (another model, another table) is refused, naming the GUID.
    #[test]
    fn a_binary_is_packaged_only_with_its_own_table() {
        let dir = std::env::temp_dir().join(format!("td-pkg-guid-{}", std::process::id()));
        let res = dir.join("res");
        std::fs::create_dir_all(res.join("sub")).unwrap();
        std::fs::write(res.join("a.txt"), "a").unwrap();
        std::fs::write(res.join("sub/b.csv"), "1,2").unwrap();
        let src = FmuSource::touchdown().unwrap();
        let so = dir.join("lib.so");
        let mut bin = fake_elf(0x3e);
        std::fs::write(&so, &bin).unwrap();
        let out = dir.join("x.fmu");
        let e = package_fmu_platforms(&src, &[("linux64", &so)], &res, &out).unwrap_err().to_string();
        assert!(e.contains("does not contain the GUID") && e.contains(&src.guid), "{e}");
        assert!(!out.exists());
        bin.extend_from_slice(src.guid.as_bytes());
        std::fs::write(&so, &bin).unwrap();
        package_fmu_platforms(&src, &[("linux64", &so)], &res, &out).unwrap();
        let mut z = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
        let mut names: Vec<String> = z.file_names().map(|n| n.unwrap().into_owned()).collect();
        names.sort();
        assert_eq!(names, ["binaries/linux64/touchdown.so", "documentation/index.html", "modelDescription.xml", "resources/a.txt", "resources/sub/b.csv"]);
        let mut md = String::new();
        std::io::Read::read_to_string(&mut z.by_name("modelDescription.xml").unwrap(), &mut md).unwrap();
        assert_eq!(md, src.model_description);
        let mut packed = Vec::new();
        std::io::Read::read_to_end(&mut z.by_name("binaries/linux64/touchdown.so").unwrap(), &mut packed).unwrap();
        assert_eq!(packed, bin);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_bad_table_is_an_error_naming_it_and_the_problem() {
        let dir = std::env::temp_dir().join(format!("td-pkg-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = std::fs::read_to_string(repo_root().join("modelDescription/variables.toml")).unwrap();
        let table = dir.join("variables.toml");
        std::fs::write(&table, good.replacen("causality = \"output\"", "causality = \"outptu\"", 1)).unwrap();
        let doc = repo_root().join("modelDescription/documentation.html");
        let e = FmuSource::from_files(&table, &doc, "1").unwrap_err().to_string();
        assert!(e.contains("variables.toml") && e.contains("unknown causality `outptu`"), "{e}");
        let e = FmuSource::from_files(&dir.join("none.toml"), &doc, "1").unwrap_err().to_string();
        assert!(e.contains("none.toml"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
