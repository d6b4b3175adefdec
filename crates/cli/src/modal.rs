//! `touchdown modal`: write the modal data touchdown computes for the three flexible parts of a
//! leg (main strut, spring rod, auxiliary struts) as modal data files (docs/modal-file.md), in
//! exactly the frames the lander uses, so that a vehicle file whose `[flex.<part>] modal_file`
//! keys name them reproduces the built-in model.
//!
//! The files are `main_strut.toml`, `spring_rod.toml` and `aux_strut.toml` ([`file_name`]). Each
//! is in its part's body frame: origin at the part's centre of mass, axes of B for the leg at
//! azimuth 0 (rho along x_B, t along y_B), interface points in the lander's order
//! ([`FlexPart::interface_names`]), `c_modal` from the vehicle's `flex.damping_ratio`.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::commands::CmdError;
use touchdown_core::body::MAX_MODES;
use touchdown_core::fe::{file::to_toml_string, ModalBody};
use touchdown_model::lander::flexible_parts;
use touchdown_model::vehicle::{FlexPart, Vehicle};

/// Modes written when `--modes` is not given: the most the lander uses ([`MAX_MODES`]).
pub const DEFAULT_MODES: usize = MAX_MODES;

/// Options of `touchdown modal`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalOptions {
    /// Folder for the three files (created if missing).
    pub out_dir: PathBuf,
    /// Deformation modes per part, 1..=[`MAX_MODES`] (`None`: [`DEFAULT_MODES`]).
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

/// touchdown's own modal data of the three parts with `modes` modes each (its FE models, as
/// [`flexible_parts`] builds them; any `modal_file` of `veh` is ignored), in [`FlexPart::ALL`]
/// order.
pub fn computed_parts(veh: &Vehicle, modes: usize) -> Result<Vec<(FlexPart, ModalBody)>, String> {
    let mut own = veh.clone();
    for t in [
        &mut own.flex.main_strut,
        &mut own.flex.spring_rod,
        &mut own.flex.aux_strut,
    ] {
        t.modal_file = None;
        t.modal = None;
    }
    let parts = flexible_parts(&own, modes).map_err(|e| e.to_string())?;
    Ok(FlexPart::ALL.into_iter().zip(parts).collect())
}

/// Writes [`computed_parts`] of `veh` into `dir` (which must exist) as [`file_name`] files.
/// Returns the paths and the bodies. A failing write is a [`CmdError::Runtime`] naming the file.
pub fn write_modal_files(
    veh: &Vehicle,
    modes: usize,
    dir: &Path,
) -> Result<Vec<(PathBuf, ModalBody)>, CmdError> {
    let parts = computed_parts(veh, modes)
        .map_err(|e| CmdError::Runtime(format!("cannot compute the modal data: {e}")))?;
    let mut out = Vec::with_capacity(parts.len());
    for (part, body) in parts {
        let path = dir.join(file_name(part));
        let text = to_toml_string(&body)
            .map_err(|e| CmdError::Runtime(format!("{}: {e}", path.display())))?;
        std::fs::write(&path, text)
            .map_err(|e| CmdError::Runtime(format!("cannot write {}: {e}", path.display())))?;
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
        Some(m) if (1..=MAX_MODES as i32).contains(&m) => m as usize,
        Some(m) => {
            return Err(CmdError::Usage(format!(
                "--modes {m}: must be 1 to {MAX_MODES} (the modes the reduction provides per part)"
            )))
        }
    };
    let (veh, source) = match &opts.vehicle {
        Some(p) => {
            if !p.is_file() {
                return Err(CmdError::Usage(format!(
                    "vehicle file `{}` does not exist or is not a file",
                    p.display()
                )));
            }
            let v = Vehicle::from_file(p)
                .map_err(|e| CmdError::Usage(format!("vehicle file `{}`: {e}", p.display())))?;
            (v, p.display().to_string())
        }
        None => (Vehicle::reference(), "the reference vehicle".to_string()),
    };
    let mut status = Vec::new();
    for part in FlexPart::ALL {
        if let Some(f) = &veh.tube(part).modal_file {
            status.push(format!(
                "note: flex.{}.modal_file = {} ignored: this command writes touchdown's own FE modal data",
                part.key(),
                f.display()
            ));
        }
    }
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| {
        CmdError::Runtime(format!(
            "cannot create --out-dir {}: {e}",
            opts.out_dir.display()
        ))
    })?;
    let written = write_modal_files(&veh, modes, &opts.out_dir)?;
    for ((path, _), part) in written.iter().zip(FlexPart::ALL) {
        status.push(format!(
            "wrote {} ({}, interface points {})",
            path.display(),
            part.name(),
            part.interface_names().join(", ")
        ));
    }
    let mut table = String::new();
    let _ = writeln!(
        table,
        "Modal data of {source}: {modes} modes per part (Craig-Bampton, Timoshenko beams, mass-tuned to legs.*), modal damping ratio {} (flex.damping_ratio)\n",
        veh.flex.damping_ratio
    );
    let _ = write!(table, "| mode |");
    for part in FlexPart::ALL {
        let _ = write!(table, " {}, Hz |", part.name());
    }
    let _ = writeln!(table, "\n|---:|---:|---:|---:|");
    for j in 0..modes {
        let _ = write!(table, "| {} |", j + 1);
        for (_, body) in &written {
            let _ = write!(table, " {:.2} |", body.freqs_hz[j]);
        }
        let _ = writeln!(table);
    }
    Ok(ModalReport {
        status,
        table,
        files: written.into_iter().map(|(p, _)| p).collect(),
    })
}
