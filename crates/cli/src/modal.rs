//! `touchdown modal`: write the modal data touchdown computes for the three flexible parts of a
//! leg (main strut, spring rod, auxiliary struts) as modal data files (docs/modal-file.md), in
//! exactly the frames the lander uses, so that a vehicle file whose `[flex.<part>] modal_file`
//! keys name them reproduces the built-in model.
//!
//! The files are `main_strut.toml`, `spring_rod.toml` and `aux_strut.toml` ([`file_name`]). Each
//! is in its part's body frame: origin at the part's centre of mass, axes of B for the leg at
//! azimuth 0 (rho along x_B, t along y_B), interface points in the lander's order
//! ([`FlexPart::interface_names`]), `c_modal` from the vehicle's `flex.damping`.
//!
//! `--modes N` (default 20) is the number of fixed-interface modes: a file is the part's
//! Craig-Bampton basis (every interface constraint mode plus N fixed-interface modes,
//! orthonormalised: `6 + N`, `6 + N`, `12 + N` modes), as an FE tool's Craig-Bampton export
//! would be. With N = 20 the files are exactly the data the lander reduces from, so a run
//! on them is bitwise the built-in model for every `modes` and both bases; with N < 20 a run with
//! `modes = N` (Craig-Bampton basis) is.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::commands::CmdError;
use touchdown_core::fe::{file::to_toml_string, interface_basis, ModalBody};
use touchdown_model::lander::{full_modal_parts, FIXED_INTERFACE_MODES};
use touchdown_model::vehicle::{FlexPart, Vehicle};

/// Fixed-interface modes written when `--modes` is not given: the built-in reduction's
/// ([`FIXED_INTERFACE_MODES`]).
pub const DEFAULT_MODES: usize = FIXED_INTERFACE_MODES;

/// Options of `touchdown modal`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalOptions {
    /// Folder for the three files (created if missing).
    pub out_dir: PathBuf,
    /// Fixed-interface modes per part, 1..=[`FIXED_INTERFACE_MODES`] (`None`: [`DEFAULT_MODES`]).
    pub modes: Option<i32>,
    /// Vehicle file (`None`: the compiled-in reference vehicle).
    pub vehicle: Option<PathBuf>,
}

/// What `touchdown modal` did.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalReport {
    /// Status lines (files written, notes), for standard error.
    pub status: Vec<String>,
    /// The frequency table (markdown), for standard output.
    pub table: String,
    /// The files written, in [`FlexPart::ALL`] order.
    pub files: Vec<PathBuf>,
}

/// The file name of `part`'s modal data: `main_strut.toml`, `spring_rod.toml`, `aux_strut.toml`.
pub fn file_name(part: FlexPart) -> String {
    format!("{}.toml", part.key())
}

/// touchdown's own modal data of the three parts (its FE models, as [`full_modal_parts`] builds
/// them; any `modal_file` of `veh` is ignored): the Craig-Bampton basis with `modes`
/// fixed-interface modes ([`interface_basis`]; the full data themselves for
/// [`FIXED_INTERFACE_MODES`]), in [`FlexPart::ALL`] order.
pub fn computed_parts(veh: &Vehicle, modes: usize) -> Result<Vec<(FlexPart, ModalBody)>, String> {
    let mut own = veh.clone();
    for t in [&mut own.flex.main_strut, &mut own.flex.spring_rod, &mut own.flex.aux_strut] {
        t.modal_file = None;
        t.modal = None;
    }
    let full = full_modal_parts(&own).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for (part, body) in FlexPart::ALL.into_iter().zip(full) {
        let b = if modes == FIXED_INTERFACE_MODES {
            body
        } else {
            interface_basis(&body, modes, own.flex.modal_damping()).map_err(|e| format!("{}: {e}", part.name()))?
        };
        out.push((part, b));
    }
    Ok(out)
}

/// Writes [`computed_parts`] of `veh` into `dir` (which must exist) as [`file_name`] files.
/// Returns the paths and the bodies. A failing write is a [`CmdError::Runtime`] naming the file.
pub fn write_modal_files(veh: &Vehicle, modes: usize, dir: &Path) -> Result<Vec<(PathBuf, ModalBody)>, CmdError> {
    let parts = computed_parts(veh, modes).map_err(|e| CmdError::Runtime(format!("cannot compute the modal data: {e}")))?;
    let mut out = Vec::with_capacity(parts.len());
    for (part, body) in parts {
        let path = dir.join(file_name(part));
        let text = to_toml_string(&body).map_err(|e| CmdError::Runtime(format!("{}: {e}", path.display())))?;
        std::fs::write(&path, text).map_err(|e| CmdError::Runtime(format!("cannot write {}: {e}", path.display())))?;
        out.push((path, body));
    }
    Ok(out)
}

/// `touchdown modal`: check the options, load the vehicle, write the three files into
/// `out_dir` and tabulate the frequencies. Bad `--modes` or vehicle: [`CmdError::Usage`];
/// computing or writing failed: [`CmdError::Runtime`].
pub fn modal(opts: &ModalOptions) -> Result<ModalReport, CmdError> {
    let modes = match opts.modes {
        None => DEFAULT_MODES,
        Some(m) if (1..=FIXED_INTERFACE_MODES as i32).contains(&m) => m as usize,
        Some(m) => {
            return Err(CmdError::Usage(format!(
                "--modes {m}: must be 1 to {FIXED_INTERFACE_MODES} (the fixed-interface modes the reduction provides per part)"
            )))
        }
    };
    let (veh, source) = match &opts.vehicle {
        Some(p) => {
            if !p.is_file() {
                return Err(CmdError::Usage(format!("vehicle file `{}` does not exist or is not a file", p.display())));
            }
            let v = Vehicle::from_file(p).map_err(|e| CmdError::Usage(format!("vehicle file `{}`: {e}", p.display())))?;
            (v, p.display().to_string())
        }
        None => (Vehicle::reference(), "the reference vehicle".to_string()),
    };
    let mut status = Vec::new();
    for part in FlexPart::ALL {
        if let Some(f) = &veh.tube(part).modal_file {
            status.push(format!("note: flex.{}.modal_file = {} ignored: this command writes touchdown's own FE modal data", part.key(), f.display()));
        }
    }
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| CmdError::Runtime(format!("cannot create --out-dir {}: {e}", opts.out_dir.display())))?;
    let written = write_modal_files(&veh, modes, &opts.out_dir)?;
    for ((path, _), part) in written.iter().zip(FlexPart::ALL) {
        status.push(format!("wrote {} ({}, interface points {})", path.display(), part.name(), part.interface_names().join(", ")));
    }
    let mut table = String::new();
    let damping = match veh.flex.modal_damping() {
        touchdown_core::fe::ModalDamping::Adams => "Adams' default (flex.damping)".to_string(),
        touchdown_core::fe::ModalDamping::Constant(z) => format!("ratio {z} (flex.damping_ratio)"),
    };
    let counts: Vec<String> = written.iter().map(|(_, b)| b.n_modes().to_string()).collect();
    let _ = writeln!(
        table,
        "Modal data of {source}: Craig-Bampton with every interface constraint mode and {modes} fixed-interface modes per part, orthonormalised ({} modes; Timoshenko beams, mass-tuned to legs.*), modal damping {damping}\n",
        counts.join(", ")
    );
    let _ = write!(table, "| mode |");
    for part in FlexPart::ALL {
        let _ = write!(table, " {}, Hz |", part.name());
    }
    let _ = writeln!(table, "\n|---:|---:|---:|---:|");
    let rows = written.iter().map(|(_, b)| b.n_modes()).max().unwrap_or(0);
    for j in 0..rows {
        let _ = write!(table, "| {} |", j + 1);
        for (_, body) in &written {
            match body.freqs_hz.get(j) {
                Some(f) => {
                    let _ = write!(table, " {f:.2} |");
                }
                None => {
                    let _ = write!(table, " |");
                }
            }
        }
        let _ = writeln!(table);
    }
    Ok(ModalReport { status, table, files: written.into_iter().map(|(p, _)| p).collect() })
}
