//! The vehicle description: every physical number of the lander (shared/spec/vehicle.md) as a
//! parameter, read from a TOML file (format: `docs/vehicle-file.md`), with the reference vehicle
//! compiled in ([`Vehicle::reference`]).
//!
//! Units are SI throughout (m, kg, s, N); fields whose name ends in `_deg` are in degrees.
//! Leg-plane coordinates `(rho, t, z)` are those of vehicle.md section 1: `rho` radial outwards
//! along `cos psi_k x_B + sin psi_k y_B`, `t = z_B x rho_hat`, `z` along `z_B`.
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use touchdown_core::fe::{file as modal_file, ModalBody};
use touchdown_core::forces::{ContactParams, FrictionParams, ThrustProfile, WindParams};

/// The reference vehicle description (TOML), compiled in.
pub const REFERENCE_TOML: &str = include_str!("../../../resources/vehicle.toml");
/// The reference spring stiffness table (stroke m -> force N), compiled in.
pub const REFERENCE_STIFFNESS_CSV: &str = include_str!("../../../resources/data/spring_stiffness.csv");
/// The reference spring damping table (stroke rate m/s, positive compressing -> force N), compiled in.
pub const REFERENCE_DAMPING_CSV: &str = include_str!("../../../resources/data/spring_damping.csv");
/// File names under which the reference TOML refers to its two tables.
const REFERENCE_STIFFNESS_NAME: &str = "data/spring_stiffness.csv";
const REFERENCE_DAMPING_NAME: &str = "data/spring_damping.csv";

/// Fewest points a spring table may have (an Akima spline needs at least three to be a cubic).
pub const MIN_TABLE_POINTS: usize = 3;

/// Errors reading or validating a vehicle description. Every message names the file, line or
/// field path concerned and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A file could not be read.
    #[error("cannot read `{}`: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// The TOML text is malformed, or a key is unknown, missing or of the wrong type.
    #[error("{}{}: {message}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default(), fmt_pos(*line, *column))]
    Toml {
        /// The file, when the text came from one.
        file: Option<PathBuf>,
        /// 1-based line of the error, when known.
        line: Option<usize>,
        /// 1-based column of the error, when known.
        column: Option<usize>,
        /// What is wrong (toml's message).
        message: String,
    },
    /// A CSV table is malformed.
    #[error("{}:{line}: {reason}", file.display())]
    Csv {
        /// The CSV file (as resolved).
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A value is present but physically or geometrically unusable.
    #[error("invalid vehicle `{field}`: {reason}")]
    Invalid {
        /// Field path in the TOML layout, e.g. `legs.aux.inertia`.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
}

fn fmt_pos(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!("TOML error at line {l}, column {c}"),
        (Some(l), None) => format!("TOML error at line {l}"),
        _ => "TOML error".to_string(),
    }
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> VehicleError {
    VehicleError::Invalid { field: field.into(), reason: reason.into() }
}

/// The main body cabin (vehicle.md section 2, frame B).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cabin {
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia (Ixx, Iyy, Izz) about the cabin's CoM, axes parallel to B, kg m^2.
    pub inertia: [f64; 3],
    /// Centre of mass in B (origin: bottom centre of the cabin), m.
    pub com: [f64; 3],
    /// Length along z_B, m.
    pub length: f64,
    /// Outer diameter, m.
    pub diameter: f64,
}

/// Contact of the cabin with the deck (a vehicle that tips over): the cabin as a cylinder with
/// end caps, axis `z_B`, from the cabin bottom (`z_B = 0`) to `z_B = length`, against the deck
/// plane, with an IMPACT law and regularised Coulomb friction as the footpads'. The optional
/// `[cabin_contact]` section of a vehicle file (all keys required when present); a file without
/// it gets the cabin's `diameter / 2` and `length` and the footpads' `[contact]` and
/// `[friction]` values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CabinContact {
    /// Cylinder radius, m.
    pub radius: f64,
    /// Cylinder length along `z_B` from the cabin bottom, m.
    pub length: f64,
    /// IMPACT stiffness k, N/m^e.
    pub stiffness: f64,
    /// IMPACT exponent e (>= 1).
    pub exponent: f64,
    /// IMPACT maximum damping c_max, N s/m.
    pub damping: f64,
    /// Penetration of full damping d_max, m.
    pub dmax: f64,
    /// Static friction coefficient.
    pub mu_static: f64,
    /// Dynamic friction coefficient.
    pub mu_dynamic: f64,
    /// Stiction transition speed, m/s.
    pub v_stiction: f64,
    /// Dynamic friction transition speed, m/s.
    pub v_friction: f64,
}

impl CabinContact {
    /// The default of a vehicle file without `[cabin_contact]`: the cabin's dimensions, the
    /// footpads' contact and friction.
    pub fn from_cabin(cabin: &Cabin, contact: &ContactParams, friction: &FrictionParams) -> Self {
        CabinContact {
            radius: 0.5 * cabin.diameter,
            length: cabin.length,
            stiffness: contact.stiffness,
            exponent: contact.exponent,
            damping: contact.damping,
            dmax: contact.dmax,
            mu_static: friction.mu_static,
            mu_dynamic: friction.mu_dynamic,
            v_stiction: friction.v_stiction,
            v_friction: friction.v_friction,
        }
    }
    /// The IMPACT parameters (`radius`: the cylinder's).
    pub fn contact_params(&self) -> ContactParams {
        ContactParams { stiffness: self.stiffness, exponent: self.exponent, damping: self.damping, dmax: self.dmax, radius: self.radius }
    }
    /// The friction parameters.
    pub fn friction_params(&self) -> FrictionParams {
        FrictionParams { mu_static: self.mu_static, mu_dynamic: self.mu_dynamic, v_stiction: self.v_stiction, v_friction: self.v_friction }
    }
}

/// Mass properties of one leg part (vehicle.md section 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartMass {
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia (Ixx, Iyy, Izz) about the part's CoM in its part frame
    /// (z along the part axis, y along t), kg m^2.
    pub inertia: [f64; 3],
    /// Distance of the CoM along the part axis from the part's origin point (main strut: from B
    /// towards C; spring rod: from C towards B; auxiliary struts + footpad: from A towards C), m.
    pub com_distance: f64,
}

/// The three bodies of each leg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegParts {
    /// Main strut with the spring cylinder (part frame z along B->C, origin B).
    pub main_strut: PartMass,
    /// Spring rod, the lower end of the spring (part frame z along C->B, origin C).
    pub spring_rod: PartMass,
    /// Both auxiliary struts with the footpad, one body (part frame z along A->C, origin A).
    pub aux: PartMass,
}

/// Leg geometry (vehicle.md section 3) at full spring extension (stroke 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegGeometry {
    /// Point A, midpoint of the auxiliary-strut hinge axis, leg-plane (rho, t, z), m.
    pub a: [f64; 3],
    /// Point B, main-strut revolute joint, leg-plane (rho, t, z), m.
    pub b: [f64; 3],
    /// Point C, spring-rod-to-footpad joint and footpad sphere centre, leg-plane (rho, t, z), m.
    pub c: [f64; 3],
    /// Half the spacing of the auxiliary-strut joints A+ and A- along t, m.
    pub aux_half_spacing: f64,
    /// Azimuth psi_k of each leg about z_B, measured from x_B towards y_B, deg.
    pub azimuths_deg: [f64; 4],
    /// Main strut length from B along BC, m.
    pub main_strut_length: f64,
    /// Spring rod length from C along CB, m.
    pub spring_rod_length: f64,
}

/// A one-sided spring-damper end stop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStop {
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping, N s/m.
    pub damping: f64,
}

/// A measured curve `y(x)` for an Akima spline: `x` strictly increasing, at least
/// [`MIN_TABLE_POINTS`] points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Abscissae (stroke in m, or stroke rate in m/s).
    pub x: Vec<f64>,
    /// Ordinates (force, N).
    pub y: Vec<f64>,
}

/// The hydro-pneumatic spring (vehicle.md section 4).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spring {
    /// Stiffness force F_k(s): stroke s in m (compression positive) -> force in N pushing B and C apart.
    pub stiffness: Table,
    /// Damping force F_c(s_dot): stroke rate in m/s (positive compressing) -> force in N.
    pub damping: Table,
    /// Stroke limit s_max where the bottoming stop begins, m.
    pub s_max: f64,
    /// Extension stop acting for s < 0.
    pub extension_stop: EndStop,
    /// Bottoming stop acting for s > s_max.
    pub bottoming_stop: EndStop,
}

/// Thrust aftereffect (vehicle.md section 6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thrust {
    /// Thrust at cut-off T0, N.
    pub t0: f64,
    /// Normalised decay profile f(t) (dimensionless; alpha in 1/s).
    pub profile: ThrustProfile,
}

/// Wind (vehicle.md section 7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Default mean wind speed, m/s.
    pub speed: f64,
    /// Default azimuth in G towards which the wind blows, deg (180 = towards -x).
    pub direction_deg: f64,
    /// Wind-load model (density kg/m^3, C_w, area m^2, height z_B m).
    pub load: WindParams,
}

/// A thin-walled circular tube section and its material (vehicle.md section 9).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeSection {
    /// Outer diameter, m.
    pub outer_diameter: f64,
    /// Wall thickness, m (at most half the outer diameter; equal = solid bar).
    pub wall: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus: f64,
    /// Material density, kg/m^3.
    pub density: f64,
    /// Modal data file (docs/modal-file.md) that replaces the built-in FE model of this part
    /// when the struts are flexible; the tube values above are then unused (still required and
    /// checked). In the TOML a relative path is relative to the vehicle file's folder; here it
    /// is the path as resolved when the vehicle was read (absolute), so that
    /// [`Vehicle::to_toml_string`] reads back from anywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_file: Option<PathBuf>,
    /// The modal data read from `modal_file` (all of the file's modes, interface points in the
    /// file's order); checked against the part by [`Vehicle::validate`] and used by the lander
    /// through [`Vehicle::file_modal_part`]. Not serialised (the file is read again).
    #[serde(skip)]
    pub modal: Option<ModalBody>,
}

impl TubeSection {
    /// Inner diameter, m.
    pub fn inner_diameter(&self) -> f64 {
        self.outer_diameter - 2.0 * self.wall
    }
    /// Cross-section area, m^2.
    pub fn area(&self) -> f64 {
        let (o, i) = (self.outer_diameter, self.inner_diameter());
        std::f64::consts::PI / 4.0 * (o * o - i * i)
    }
    /// Second moment of area about a diameter, m^4.
    pub fn second_moment(&self) -> f64 {
        let (o, i) = (self.outer_diameter, self.inner_diameter());
        std::f64::consts::PI / 64.0 * (o.powi(4) - i.powi(4))
    }
    /// Polar moment of area (torsion constant of a circular tube), m^4.
    pub fn polar_moment(&self) -> f64 {
        2.0 * self.second_moment()
    }
}

/// The modal basis of the flexible parts (vehicle.md section 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlexBasis {
    /// Craig-Bampton: every interface constraint mode (rigid-body content removed) plus `modes`
    /// fixed-interface normal modes per part, orthonormalised (`6 n_p - 6 + modes` coordinates
    /// for `n_p` interface points). The default.
    CraigBampton,
    /// The paper's literal reading: the `modes` lowest orthonormalised modes of the part's
    /// Craig-Bampton data (no constraint modes unless they are among the lowest).
    Lowest,
}

/// The modal damping model (vehicle.md section 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlexDamping {
    /// MSC Adams' default: 1 % of critical below 100 Hz, 10 % from 100 to 1000 Hz, 100 % above.
    Adams,
    /// `damping_ratio` for every mode.
    Constant,
}

/// The footpad: a lumped mass with rotary inertia at C, part of the auxiliary frame's FE model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Footpad {
    /// Mass, kg (>= 0, less than `legs.aux.mass`).
    pub mass: f64,
    /// Principal moments of inertia about C along the leg-plane axes (rho, t, z), kg m^2.
    pub inertia: [f64; 3],
}

/// Flexible-body data (vehicle.md section 9).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flex {
    /// The modal basis.
    pub basis: FlexBasis,
    /// The modal damping model.
    pub damping: FlexDamping,
    /// Modal damping ratio of the `constant` model (fraction of critical, dimensionless).
    pub damping_ratio: f64,
    /// The footpad's lumped mass at C in the auxiliary frame's FE model.
    pub footpad: Footpad,
    /// Main strut tube.
    pub main_strut: TubeSection,
    /// Spring rod tube.
    pub spring_rod: TubeSection,
    /// Each of the two auxiliary strut tubes (A+ -> C and A- -> C).
    pub aux_strut: TubeSection,
}

impl Flex {
    /// The modal damping model as the FE code takes it.
    pub fn modal_damping(&self) -> touchdown_core::fe::ModalDamping {
        match self.damping {
            FlexDamping::Adams => touchdown_core::fe::ModalDamping::Adams,
            FlexDamping::Constant => touchdown_core::fe::ModalDamping::Constant(self.damping_ratio),
        }
    }
}

/// A complete vehicle description (vehicle.md). Build it with [`Vehicle::reference`],
/// [`Vehicle::from_toml_str`] or [`Vehicle::from_file`]; those validate it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Vehicle {
    /// Gravitational acceleration g (along -z of G), m/s^2.
    pub gravity: f64,
    /// Main body cabin.
    pub cabin: Cabin,
    /// Mass properties of the leg parts (the same for all four legs).
    pub legs: LegParts,
    /// Leg geometry (the same for all four legs).
    pub geometry: LegGeometry,
    /// Hydro-pneumatic spring.
    pub spring: Spring,
    /// Footpad-ground contact (IMPACT).
    pub contact: ContactParams,
    /// Footpad-ground friction.
    pub friction: FrictionParams,
    /// Cabin-deck contact (a vehicle that tips over).
    pub cabin_contact: CabinContact,
    /// Thrust aftereffect.
    pub thrust: Thrust,
    /// Wind.
    pub wind: Wind,
    /// Flexible-body data.
    pub flex: Flex,
}

// ---------------------------------------------------------------------------------------------
// File format (private): the same as `Vehicle`, except that a spring table may name a CSV file.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    gravity: f64,
    cabin: Cabin,
    legs: LegParts,
    geometry: LegGeometry,
    spring: RawSpring,
    contact: ContactParams,
    friction: FrictionParams,
    cabin_contact: Option<CabinContact>,
    thrust: Thrust,
    wind: Wind,
    flex: Flex,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpring {
    stiffness: RawTable,
    damping: RawTable,
    s_max: f64,
    extension_stop: EndStop,
    bottoming_stop: EndStop,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    file: Option<String>,
    x: Option<Vec<f64>>,
    y: Option<Vec<f64>>,
}

/// Where CSV files named in the TOML come from.
enum Loader<'a> {
    /// Read from disk, relative to this folder (None: the current directory).
    Disk(Option<&'a Path>),
    /// The compiled-in reference tables.
    Embedded,
}

impl Loader<'_> {
    fn load(&self, name: &str) -> Result<(PathBuf, String), VehicleError> {
        match self {
            Loader::Disk(base) => {
                let p = Path::new(name);
                let path = match base {
                    Some(b) if p.is_relative() => b.join(p),
                    _ => p.to_path_buf(),
                };
                let text = std::fs::read_to_string(&path).map_err(|e| VehicleError::Io { path: path.clone(), reason: e.to_string() })?;
                Ok((path, text))
            }
            Loader::Embedded => match name {
                REFERENCE_STIFFNESS_NAME => Ok((name.into(), REFERENCE_STIFFNESS_CSV.to_string())),
                REFERENCE_DAMPING_NAME => Ok((name.into(), REFERENCE_DAMPING_CSV.to_string())),
                _ => Err(VehicleError::Io { path: name.into(), reason: "not one of the embedded reference tables".into() }),
            },
        }
    }
}

fn resolve_table(raw: RawTable, field: &str, loader: &Loader) -> Result<Table, VehicleError> {
    match (raw.file, raw.x, raw.y) {
        (Some(f), None, None) => {
            let (path, text) = loader.load(&f)?;
            parse_csv_table(&text, &path)
        }
        (None, Some(x), Some(y)) => Ok(Table { x, y }),
        (Some(_), _, _) => Err(invalid(field, "give either `file` or `x` and `y`, not both")),
        (None, _, _) => Err(invalid(field, "needs `file = \"...csv\"` or both `x = [...]` and `y = [...]`")),
    }
}

/// Parse a two-column numeric CSV (`x,y` per line). Empty lines and lines starting with `#` are
/// skipped; a first line that is not numeric is a header. `file` is used in error messages only.
pub fn parse_csv_table(text: &str, file: &Path) -> Result<Table, VehicleError> {
    let mut x = Vec::new();
    let mut y = Vec::new();
    let mut seen_first = false;
    for (i, line) in text.lines().enumerate() {
        let err = |reason: String| VehicleError::Csv { file: file.to_path_buf(), line: i + 1, reason };
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        let first = !seen_first;
        seen_first = true;
        let parsed: Vec<Result<f64, _>> = fields.iter().map(|f| f.parse::<f64>()).collect();
        if first && parsed.iter().any(|p| p.is_err()) {
            if fields.len() != 2 {
                return Err(err(format!("header has {} columns, expected 2", fields.len())));
            }
            continue; // header
        }
        if fields.len() != 2 {
            return Err(err(format!("{} columns, expected 2 (x,y)", fields.len())));
        }
        let mut v = [0.0; 2];
        for (k, p) in parsed.into_iter().enumerate() {
            v[k] = p.map_err(|_| err(format!("column {}: `{}` is not a number", k + 1, fields[k])))?;
            if !v[k].is_finite() {
                return Err(err(format!("column {}: `{}` is not finite", k + 1, fields[k])));
            }
        }
        x.push(v[0]);
        y.push(v[1]);
    }
    if x.is_empty() {
        return Err(VehicleError::Csv { file: file.to_path_buf(), line: text.lines().count().max(1), reason: "no data rows".into() });
    }
    Ok(Table { x, y })
}

fn toml_error(e: &toml::de::Error, text: &str, file: Option<&Path>) -> VehicleError {
    let (line, column) = match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let before = &text[..start];
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().map(|s| s.chars().count()).unwrap_or(0) + 1;
            (Some(line), Some(col))
        }
        None => (None, None),
    };
    VehicleError::Toml { file: file.map(Path::to_path_buf), line, column, message: e.message().trim().to_string() }
}

impl Vehicle {
    /// The reference vehicle of vehicle.md, parsed from the compiled-in `resources/vehicle.toml`
    /// and its two CSV tables (needs no files at run time).
    pub fn reference() -> Vehicle {
        // The embedded text is covered by tests; failing here would be a build defect.
        Self::parse(REFERENCE_TOML, None, &Loader::Embedded).expect("the embedded reference vehicle is valid")
    }

    /// Parse and validate a vehicle description. CSV tables named in it (`file = "..."`) are read
    /// relative to `base_dir` (None: relative to the current directory; absolute paths as given).
    pub fn from_toml_str(text: &str, base_dir: Option<&Path>) -> Result<Vehicle, VehicleError> {
        Self::parse(text, None, &Loader::Disk(base_dir))
    }

    /// Read, parse and validate a vehicle description file; its CSV tables are read relative to
    /// the file's folder.
    pub fn from_file(path: &Path) -> Result<Vehicle, VehicleError> {
        let text = std::fs::read_to_string(path).map_err(|e| VehicleError::Io { path: path.to_path_buf(), reason: e.to_string() })?;
        let base = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        Self::parse(&text, Some(path), &Loader::Disk(Some(base)))
    }

    fn parse(text: &str, file: Option<&Path>, loader: &Loader) -> Result<Vehicle, VehicleError> {
        let raw: RawVehicle = toml::from_str(text).map_err(|e| toml_error(&e, text, file))?;
        let stiffness = resolve_table(raw.spring.stiffness, "spring.stiffness", loader)?;
        let damping = resolve_table(raw.spring.damping, "spring.damping", loader)?;
        let cabin_contact = raw.cabin_contact.unwrap_or_else(|| CabinContact::from_cabin(&raw.cabin, &raw.contact, &raw.friction));
        let v = Vehicle {
            gravity: raw.gravity,
            cabin: raw.cabin,
            legs: raw.legs,
            geometry: raw.geometry,
            spring: Spring {
                stiffness,
                damping,
                s_max: raw.spring.s_max,
                extension_stop: raw.spring.extension_stop,
                bottoming_stop: raw.spring.bottoming_stop,
            },
            contact: raw.contact,
            friction: raw.friction,
            cabin_contact,
            thrust: raw.thrust,
            wind: raw.wind,
            flex: raw.flex,
        };
        let mut v = v;
        for part in FlexPart::ALL {
            let field = format!("flex.{}.modal_file", part.key());
            let tube = v.tube_mut(part);
            tube.modal = None;
            if let Some(name) = tube.modal_file.take() {
                let name = name.to_string_lossy().into_owned();
                let (path, text) = loader.load(&name).map_err(|e| invalid(&field, e.to_string()))?;
                let path = std::path::absolute(&path).unwrap_or(path);
                let body = modal_file::from_toml_str(&text).map_err(|e| invalid(&field, format!("{}: {e}", path.display())))?;
                tube.modal_file = Some(path);
                tube.modal = Some(body);
            }
        }
        v.validate()?;
        Ok(v)
    }

    /// This description as TOML text (tables inline), which [`Vehicle::from_toml_str`] reads back
    /// to an equal vehicle.
    pub fn to_toml_string(&self) -> String {
        // Only plain numbers and fixed-size tables: serialization cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Check every value: finite, positive where physical, physically possible inertias, usable
    /// tables and a closable leg geometry. The error names the field path and the reason.
    pub fn validate(&self) -> Result<(), VehicleError> {
        nonneg("gravity", self.gravity)?;
        // Cabin.
        pos("cabin.mass", self.cabin.mass)?;
        inertia("cabin.inertia", &self.cabin.inertia)?;
        finite3("cabin.com", &self.cabin.com)?;
        pos("cabin.length", self.cabin.length)?;
        pos("cabin.diameter", self.cabin.diameter)?;
        // Leg parts.
        for (name, p) in [("main_strut", &self.legs.main_strut), ("spring_rod", &self.legs.spring_rod), ("aux", &self.legs.aux)] {
            pos(&format!("legs.{name}.mass"), p.mass)?;
            inertia(&format!("legs.{name}.inertia"), &p.inertia)?;
            finite(&format!("legs.{name}.com_distance"), p.com_distance)?;
        }
        pos("spring.s_max", self.spring.s_max)?;
        self.validate_geometry()?;
        // Spring.
        table("spring.stiffness", &self.spring.stiffness)?;
        table("spring.damping", &self.spring.damping)?;
        for (name, st) in [("extension_stop", &self.spring.extension_stop), ("bottoming_stop", &self.spring.bottoming_stop)] {
            pos(&format!("spring.{name}.stiffness"), st.stiffness)?;
            nonneg(&format!("spring.{name}.damping"), st.damping)?;
        }
        validate_contact(&self.contact, "contact.")?;
        validate_friction(&self.friction, "friction.")?;
        pos("cabin_contact.length", self.cabin_contact.length)?;
        validate_contact(&self.cabin_contact.contact_params(), "cabin_contact.")?;
        validate_friction(&self.cabin_contact.friction_params(), "cabin_contact.")?;
        // Thrust.
        nonneg("thrust.t0", self.thrust.t0)?;
        validate_thrust_profile(&self.thrust.profile, "thrust.profile.")?;
        // Wind.
        nonneg("wind.speed", self.wind.speed)?;
        finite("wind.direction_deg", self.wind.direction_deg)?;
        validate_wind(&self.wind.load, "wind.load.")?;
        // Flexible bodies.
        let z = self.flex.damping_ratio;
        if !(z.is_finite() && (0.0..1.0).contains(&z)) {
            return Err(invalid("flex.damping_ratio", format!("{z} is not in [0, 1)")));
        }
        let fp = &self.flex.footpad;
        if !(fp.mass.is_finite() && fp.mass >= 0.0 && fp.mass < self.legs.aux.mass) {
            return Err(invalid("flex.footpad.mass", format!("{} kg is not in [0, legs.aux.mass = {} kg)", fp.mass, self.legs.aux.mass)));
        }
        let jf = Matrix3::from_diagonal(&Vector3::from(fp.inertia));
        if fp.inertia.iter().any(|x| !(x.is_finite() && *x >= 0.0)) || !touchdown_core::fe::is_physical_inertia(&jf, 1e-9) {
            return Err(invalid(
                "flex.footpad.inertia",
                format!("{:?} kg m^2 is not a physical inertia (each >= 0, none above the sum of the other two)", fp.inertia),
            ));
        }
        for (name, t) in [("main_strut", &self.flex.main_strut), ("spring_rod", &self.flex.spring_rod), ("aux_strut", &self.flex.aux_strut)] {
            let f = |k: &str| format!("flex.{name}.{k}");
            pos(&f("outer_diameter"), t.outer_diameter)?;
            pos(&f("wall"), t.wall)?;
            if t.wall > 0.5 * t.outer_diameter {
                return Err(invalid(f("wall"), format!("{} m exceeds half the outer diameter {} m", t.wall, t.outer_diameter)));
            }
            pos(&f("youngs_modulus"), t.youngs_modulus)?;
            pos(&f("shear_modulus"), t.shear_modulus)?;
            pos(&f("density"), t.density)?;
        }
        for part in FlexPart::ALL {
            self.file_modal_part(part)?;
        }
        Ok(())
    }

    fn validate_geometry(&self) -> Result<(), VehicleError> {
        let g = &self.geometry;
        for (name, p) in [("a", &g.a), ("b", &g.b), ("c", &g.c)] {
            let field = format!("geometry.{name}");
            finite3(&field, p)?;
            if p[1] != 0.0 {
                return Err(invalid(field, format!("t = {} m: the leg is planar, its points must have t = 0", p[1])));
            }
        }
        pos("geometry.aux_half_spacing", g.aux_half_spacing)?;
        for (k, az) in g.azimuths_deg.iter().enumerate() {
            finite(&format!("geometry.azimuths_deg[{}]", k + 1), *az)?;
        }
        pos("geometry.main_strut_length", g.main_strut_length)?;
        pos("geometry.spring_rod_length", g.spring_rod_length)?;
        let (ab, ac, bc) = (self.ab_length(), self.ac_length(), self.bc_length());
        if ab <= 1e-9 || ac <= 1e-9 || bc <= 1e-9 {
            return Err(invalid("geometry", "points A, B and C must be distinct"));
        }
        let cross = (g.b[0] - g.a[0]) * (g.c[2] - g.a[2]) - (g.b[2] - g.a[2]) * (g.c[0] - g.a[0]);
        if cross.abs() <= 1e-9 * ab * ac {
            return Err(invalid("geometry.c", "A, B and C are collinear: the leg cannot stroke"));
        }
        let s_max = self.spring.s_max;
        let (lm, lr) = (g.main_strut_length, g.spring_rod_length);
        if lm + lr <= bc {
            return Err(invalid(
                "geometry.spring_rod_length",
                format!("main strut {lm} m + spring rod {lr} m do not overlap at full extension (|BC| = {bc:.4} m)"),
            ));
        }
        let bc_min = bc - s_max;
        if lm >= bc_min {
            return Err(invalid("geometry.main_strut_length", format!("{lm} m is not shorter than |BC| at full stroke ({bc_min:.4} m)")));
        }
        if lr >= bc_min {
            return Err(invalid("geometry.spring_rod_length", format!("{lr} m is not shorter than |BC| at full stroke ({bc_min:.4} m)")));
        }
        // The triangle ABC must close over the whole stroke 0..s_max.
        if bc_min <= (ac - ab).abs() {
            return Err(invalid(
                "spring.s_max",
                format!("at s = {s_max} m the triangle ABC cannot close (|BC| {bc_min:.4} <= ||AC| - |AB|| {:.4})", (ac - ab).abs()),
            ));
        }
        Ok(())
    }

    /// Total mass: cabin plus four legs of three parts each, kg (reference: 9380.26 kg).
    pub fn total_mass(&self) -> f64 {
        let l = &self.legs;
        self.cabin.mass + 4.0 * (l.main_strut.mass + l.spring_rod.mass + l.aux.mass)
    }

    /// Landing weight `total_mass * gravity`, N (reference: 92 020 N).
    pub fn weight(&self) -> f64 {
        self.total_mass() * self.gravity
    }

    /// |AB| in the leg plane, m.
    pub fn ab_length(&self) -> f64 {
        dist2(self.geometry.a, self.geometry.b)
    }
    /// |AC| (fixed: A and C are on one body), m (reference 2.3022 m).
    pub fn ac_length(&self) -> f64 {
        dist2(self.geometry.a, self.geometry.c)
    }
    /// |BC| at stroke 0, m (reference 3.3838 m).
    pub fn bc_length(&self) -> f64 {
        dist2(self.geometry.b, self.geometry.c)
    }

    /// Rigid planar kinematics of the leg: position `(rho, z)` of C in the leg plane at stroke `s`
    /// (m, compression positive), with A and B fixed to the body, |AC| fixed and
    /// |BC| = |BC(0)| - s. The branch is the one containing C(0). Returns NaN where the triangle
    /// cannot close. No production code calls it, by design: it is the independent planar oracle
    /// of the 3-D leg kinematics (`crates/sim/tests/rigid_checks.rs` checks the lander's footpads
    /// against it), itself checked against vehicle.md's check values by `planar_foot_kinematics`.
    pub fn planar_foot(&self, s: f64) -> (f64, f64) {
        let (p, _) = self.planar_foot_with_rate(s);
        p
    }

    /// [`Vehicle::planar_foot`] and its analytic derivative `(d rho/ds, d z/ds)` at stroke `s`
    /// (dimensionless). Reference at s = 0: (1.543, 2.256): C moves outwards and up towards the
    /// body as the spring compresses.
    pub fn planar_foot_with_rate(&self, s: f64) -> ((f64, f64), (f64, f64)) {
        let g = &self.geometry;
        let (a, b, c0) = ([g.a[0], g.a[2]], [g.b[0], g.b[2]], [g.c[0], g.c[2]]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let dl = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let e = [d[0] / dl, d[1] / dl];
        let n = [-e[1], e[0]];
        let side = ((c0[0] - a[0]) * n[0] + (c0[1] - a[1]) * n[1]).signum();
        let r1 = self.ac_length();
        let r2 = self.bc_length() - s;
        // Along AB from A, and perpendicular.
        let along = (r1 * r1 - r2 * r2 + dl * dl) / (2.0 * dl);
        let h = side * (r1 * r1 - along * along).sqrt();
        let pos = (a[0] + along * e[0] + h * n[0], a[1] + along * e[1] + h * n[1]);
        let d_along = r2 / dl; // d(along)/ds, since d r2/ds = -1
        let d_h = -along / h * d_along;
        let rate = (d_along * e[0] + d_h * n[0], d_along * e[1] + d_h * n[1]);
        (pos, rate)
    }
}

/// Largest relative difference between a modal file's rigid data (`mass`, `inertia`, and the
/// invariants `i1`, `i7`) and the part of section 2 (`legs.*`): the lander's rigid model of the
/// part must be the body of the modal data.
pub const MODAL_MASS_TOL: f64 = 1e-6;
/// Largest distance of a modal file's CoM (`com`, and `i2 / i1`) from the body-frame origin, m.
pub const MODAL_COM_TOL: f64 = 1e-6;
/// Largest distance between an interface point the lander needs and the modal file's point, m.
pub const MODAL_POINT_TOL: f64 = 1e-3;

/// One of the three flexible parts of a leg (vehicle.md section 9), as the lander orders them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlexPart {
    /// The main strut (with the spring cylinder).
    MainStrut,
    /// The spring rod.
    SpringRod,
    /// The two auxiliary struts and the footpad (one body).
    AuxStruts,
}

impl FlexPart {
    /// The parts in the lander's order.
    pub const ALL: [FlexPart; 3] = [FlexPart::MainStrut, FlexPart::SpringRod, FlexPart::AuxStruts];

    /// Its position in [`FlexPart::ALL`] (and among a leg's three bodies).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its table under `[flex]`: `main_strut`, `spring_rod`, `aux_strut`.
    pub fn key(self) -> &'static str {
        match self {
            FlexPart::MainStrut => "main_strut",
            FlexPart::SpringRod => "spring_rod",
            FlexPart::AuxStruts => "aux_strut",
        }
    }

    /// Its table under `[legs]`: `main_strut`, `spring_rod`, `aux`.
    pub fn legs_key(self) -> &'static str {
        match self {
            FlexPart::MainStrut => "main_strut",
            FlexPart::SpringRod => "spring_rod",
            FlexPart::AuxStruts => "aux",
        }
    }

    /// A readable name.
    pub fn name(self) -> &'static str {
        match self {
            FlexPart::MainStrut => "main strut",
            FlexPart::SpringRod => "spring rod",
            FlexPart::AuxStruts => "auxiliary struts",
        }
    }

    /// Names of the interface points the lander uses, in its order: main strut `[B, P]` (P: the
    /// lower end, `main_strut_length` from B along BC), spring rod `[C, Q]` (Q: the upper end,
    /// `spring_rod_length` from C along CB), auxiliary struts `[A+, A-, C]`.
    pub fn interface_names(self) -> &'static [&'static str] {
        match self {
            FlexPart::MainStrut => &["B", "P (main strut lower end)"],
            FlexPart::SpringRod => &["C", "Q (spring rod upper end)"],
            FlexPart::AuxStruts => &["A+", "A-", "C"],
        }
    }
}

/// A flexible part's rigid data and interface points in the frame of the lander's modal data
/// (the leg at azimuth 0: rho along x_B, t along y_B), from sections 2 and 3.
#[derive(Clone, Debug, PartialEq)]
pub struct PartReference {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in B for the leg at azimuth 0 (the origin of the part's body frame), m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the CoM in B axes, kg m^2.
    pub inertia: Matrix3<f64>,
    /// The interface points ([`FlexPart::interface_names`]) in the part's body frame (origin at
    /// the CoM, axes of B, leg at azimuth 0), m.
    pub interface: Vec<Vector3<f64>>,
}

impl Vehicle {
    /// The tube section (and modal file) of `part`.
    pub fn tube(&self, part: FlexPart) -> &TubeSection {
        match part {
            FlexPart::MainStrut => &self.flex.main_strut,
            FlexPart::SpringRod => &self.flex.spring_rod,
            FlexPart::AuxStruts => &self.flex.aux_strut,
        }
    }

    fn tube_mut(&mut self, part: FlexPart) -> &mut TubeSection {
        match part {
            FlexPart::MainStrut => &mut self.flex.main_strut,
            FlexPart::SpringRod => &mut self.flex.spring_rod,
            FlexPart::AuxStruts => &mut self.flex.aux_strut,
        }
    }

    /// The section-2 mass properties of `part`.
    pub fn part_mass(&self, part: FlexPart) -> &PartMass {
        match part {
            FlexPart::MainStrut => &self.legs.main_strut,
            FlexPart::SpringRod => &self.legs.spring_rod,
            FlexPart::AuxStruts => &self.legs.aux,
        }
    }

    /// Mass, CoM, inertia and interface points of `part` at stroke 0, in the frame of the
    /// lander's modal data: the leg at azimuth 0 (leg 1 of the reference vehicle), i.e. B axes
    /// with the leg plane's rho along x_B and t along y_B (the lander rotates the data about z_B
    /// to each leg's azimuth).
    pub fn part_reference(&self, part: FlexPart) -> PartReference {
        let lay = crate::leg::LegLayout::modal_frame(self);
        let pm = self.part_mass(part);
        let (com, frame) = (lay.com_of(part), lay.frame_of(part));
        PartReference {
            mass: pm.mass,
            com,
            inertia: frame * Matrix3::from_diagonal(&Vector3::from(pm.inertia)) * frame.transpose(),
            interface: lay.interface(part).into_iter().map(|q| q - com).collect(),
        }
    }

    /// The modal data of `part` from its `modal_file`, checked against the vehicle and with its
    /// interface points in the lander's order ([`FlexPart::interface_names`]; the file's other
    /// points dropped); all of the file's modes. `None` when the part has no modal file (the
    /// lander builds its FE model). Checks (docs/modal-file.md): mass, `inertia`, `i1` and `i7`
    /// equal section 2's within [`MODAL_MASS_TOL`] (relative), `com` and `i2 / i1` at the
    /// body-frame origin within [`MODAL_COM_TOL`], each interface point found within
    /// [`MODAL_POINT_TOL`] (exactly one file point). Errors name
    /// `flex.<part>.modal_file`, the file and the mismatch.
    pub fn file_modal_part(&self, part: FlexPart) -> Result<Option<ModalBody>, VehicleError> {
        let field = format!("flex.{}.modal_file", part.key());
        let tube = self.tube(part);
        let body = match (&tube.modal, &tube.modal_file) {
            (None, None) => return Ok(None),
            (None, Some(f)) => {
                return Err(invalid(field, format!("{}: set but not read (build the vehicle with Vehicle::from_file or from_toml_str)", f.display())))
            }
            (Some(b), _) => b,
        };
        let label = tube.modal_file.as_ref().map_or_else(|| "modal data".to_string(), |f| f.display().to_string());
        let fail = |reason: String| invalid(&field, format!("{label}: {reason}"));
        let r = self.part_reference(part);
        let legs = format!("legs.{}", part.legs_key());
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        // NaN (never accepted) counts as outside.
        let outside = |x: f64, tol: f64| x.is_nan() || x > tol;
        for (what, m) in [("mass", body.mass), ("invariants.i1", body.inv.i1)] {
            if outside(rel(m, r.mass), MODAL_MASS_TOL) {
                return Err(fail(format!(
                    "{what} = {m} kg differs from {legs}.mass = {} kg (relative difference {:.3e}, tolerance {MODAL_MASS_TOL:e}): the modal data must describe the part of section 2",
                    r.mass,
                    rel(m, r.mass)
                )));
            }
        }
        for (what, c) in [("com", body.com), ("invariants.i2 / i1", body.inv.i2 / body.inv.i1)] {
            if outside(c.norm(), MODAL_COM_TOL) {
                return Err(fail(format!(
                    "{what} = [{}, {}, {}] m is not at the body-frame origin, the part's centre of mass ({legs}.com_distance) (distance {:.3e} m, tolerance {MODAL_COM_TOL:e} m)",
                    c.x, c.y, c.z, c.norm()
                )));
            }
        }
        let scale = r.inertia.amax();
        for (what, j) in [("inertia", body.inertia), ("invariants.i7", body.inv.i7)] {
            let d = (j - r.inertia).amax() / scale;
            if outside(d, MODAL_MASS_TOL) {
                let row = |m: &Matrix3<f64>, i: usize| format!("[{:.6}, {:.6}, {:.6}]", m[(i, 0)], m[(i, 1)], m[(i, 2)]);
                let show = |m: &Matrix3<f64>| format!("[{}, {}, {}]", row(m, 0), row(m, 1), row(m, 2));
                return Err(fail(format!(
                    "{what} = {} kg m^2 differs from {legs}.inertia in B axes (leg at azimuth 0) = {} kg m^2 (largest difference {d:.3e} of the largest entry, tolerance {MODAL_MASS_TOL:e})",
                    show(&j),
                    show(&r.inertia)
                )));
            }
        }
        let mut interface = Vec::with_capacity(r.interface.len());
        let mut used = vec![false; body.interface.len()];
        for (name, want) in part.interface_names().iter().zip(&r.interface) {
            let near: Vec<usize> = (0..body.interface.len()).filter(|&i| (body.interface[i].pos - want).norm() <= MODAL_POINT_TOL).collect();
            let pos = format!("[{:.4}, {:.4}, {:.4}] m", want.x, want.y, want.z);
            match near.as_slice() {
                [i] if !used[*i] => {
                    used[*i] = true;
                    interface.push(body.interface[*i].clone());
                }
                [i] => return Err(fail(format!("interface point {i} of the file is within {MODAL_POINT_TOL} m of two of the part's interface points"))),
                [] => {
                    let nearest = body.interface.iter().map(|p| (p.pos - want).norm()).fold(f64::INFINITY, f64::min);
                    let hint = if nearest.is_finite() {
                        format!("the nearest of the file's {} interface points is {:.4} m away", body.interface.len(), nearest)
                    } else {
                        "the file has no interface points".to_string()
                    };
                    return Err(fail(format!(
                        "interface point {name} of the {} at {pos} in the body frame (origin at the CoM, B axes, leg at azimuth 0) not found within {MODAL_POINT_TOL} m: {hint}",
                        part.name()
                    )));
                }
                many => {
                    return Err(fail(format!(
                        "interface point {name} at {pos}: {} of the file's points lie within {MODAL_POINT_TOL} m (indices {many:?}); it must be exactly one",
                        many.len()
                    )))
                }
            }
        }
        Ok(Some(ModalBody { interface, ..body.clone() }))
    }
}

fn dist2(p: [f64; 3], q: [f64; 3]) -> f64 {
    ((p[0] - q[0]).powi(2) + (p[2] - q[2]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
}

fn finite(field: &str, v: f64) -> Result<(), VehicleError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("{v} is not finite")))
    }
}
fn pos(field: &str, v: f64) -> Result<(), VehicleError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("{v} must be positive")))
    }
}
fn nonneg(field: &str, v: f64) -> Result<(), VehicleError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("{v} must not be negative")))
    }
}
fn finite3(field: &str, v: &[f64; 3]) -> Result<(), VehicleError> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(field, format!("component {} = {x} is not finite", i + 1)));
        }
    }
    Ok(())
}

/// Principal moments: positive (positive definite) and each at most the sum of the other two
/// (triangle inequality, to a relative 1e-9: equality is a flat body).
fn inertia(field: &str, i: &[f64; 3]) -> Result<(), VehicleError> {
    finite3(field, i)?;
    if let Some(k) = i.iter().position(|&x| x <= 0.0) {
        return Err(invalid(field, format!("{} = {} kg m^2: the inertia tensor must be positive definite", ["Ixx", "Iyy", "Izz"][k], i[k])));
    }
    let sum: f64 = i.iter().sum();
    for k in 0..3 {
        let others = sum - i[k];
        if i[k] > others + 1e-9 * sum {
            return Err(invalid(
                field,
                format!(
                    "{} = {} kg m^2 exceeds the sum of the other two ({}): physically impossible (triangle inequality)",
                    ["Ixx", "Iyy", "Izz"][k],
                    i[k],
                    others
                ),
            ));
        }
    }
    Ok(())
}

fn table(field: &str, t: &Table) -> Result<(), VehicleError> {
    if t.x.len() != t.y.len() {
        return Err(invalid(field, format!("x has {} values but y has {}", t.x.len(), t.y.len())));
    }
    if t.x.len() < MIN_TABLE_POINTS {
        return Err(invalid(field, format!("{} points: at least {MIN_TABLE_POINTS} are needed", t.x.len())));
    }
    for (i, (x, y)) in t.x.iter().zip(&t.y).enumerate() {
        if !x.is_finite() || !y.is_finite() {
            return Err(invalid(field, format!("point {} ({x}, {y}) is not finite", i + 1)));
        }
        if i > 0 && *x <= t.x[i - 1] {
            return Err(invalid(field, format!("x is not strictly increasing: x[{}] = {x} after x[{}] = {}", i + 1, i, t.x[i - 1])));
        }
    }
    Ok(())
}

/// Check IMPACT contact parameters; `prefix` starts the field path (e.g. `contact.`).
pub(crate) fn validate_contact(c: &ContactParams, prefix: &str) -> Result<(), VehicleError> {
    pos(&format!("{prefix}stiffness"), c.stiffness)?;
    finite(&format!("{prefix}exponent"), c.exponent)?;
    if c.exponent < 1.0 {
        return Err(invalid(format!("{prefix}exponent"), format!("{} must be at least 1", c.exponent)));
    }
    nonneg(&format!("{prefix}damping"), c.damping)?;
    pos(&format!("{prefix}dmax"), c.dmax)?;
    pos(&format!("{prefix}radius"), c.radius)
}

/// Check friction parameters; `prefix` starts the field path (e.g. `friction.`).
pub(crate) fn validate_friction(f: &FrictionParams, prefix: &str) -> Result<(), VehicleError> {
    nonneg(&format!("{prefix}mu_static"), f.mu_static)?;
    nonneg(&format!("{prefix}mu_dynamic"), f.mu_dynamic)?;
    pos(&format!("{prefix}v_stiction"), f.v_stiction)?;
    pos(&format!("{prefix}v_friction"), f.v_friction)?;
    if f.v_friction <= f.v_stiction {
        return Err(invalid(format!("{prefix}v_friction"), format!("{} m/s must exceed v_stiction = {} m/s", f.v_friction, f.v_stiction)));
    }
    Ok(())
}

/// Check a thrust profile (all values finite).
pub(crate) fn validate_thrust_profile(p: &ThrustProfile, prefix: &str) -> Result<(), VehicleError> {
    finite(&format!("{prefix}p0"), p.p0)?;
    for i in 0..3 {
        finite(&format!("{prefix}p[{}]", i + 1), p.p[i])?;
        finite(&format!("{prefix}alpha[{}]", i + 1), p.alpha[i])?;
        finite(&format!("{prefix}beta[{}]", i + 1), p.beta[i])?;
    }
    Ok(())
}

/// Check the wind-load model.
pub(crate) fn validate_wind(w: &WindParams, prefix: &str) -> Result<(), VehicleError> {
    nonneg(&format!("{prefix}density"), w.density)?;
    nonneg(&format!("{prefix}cw"), w.cw)?;
    nonneg(&format!("{prefix}area"), w.area)?;
    finite(&format!("{prefix}height"), w.height)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn res_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../resources")
    }

    /// A scratch directory unique to one test (no shared state between parallel tests).
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("touchdown-vehicle-test-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn expect_invalid(text: &str, field: &str, reason_part: &str) {
        match Vehicle::from_toml_str(text, Some(&res_dir())) {
            Err(VehicleError::Invalid { field: f, reason }) => {
                assert_eq!(f, field, "reason: {reason}");
                assert!(reason.contains(reason_part), "reason `{reason}` lacks `{reason_part}`");
            }
            other => panic!("expected Invalid({field}), got {other:?}"),
        }
    }

    fn replace(from: &str, to: &str) -> String {
        assert!(REFERENCE_TOML.contains(from), "reference TOML lacks `{from}`");
        REFERENCE_TOML.replacen(from, to, 1)
    }

    #[test]
    fn reference_values() {
        let v = Vehicle::reference();
        assert_eq!(v.gravity, 9.81);
        assert_eq!(v.cabin.mass, 8325.38);
        assert_eq!(v.cabin.inertia, [1.628e5, 1.629e5, 9.37e3]);
        assert_eq!(v.cabin.com, [0.0, 0.0, 5.64]);
        assert_eq!(v.legs.aux.inertia, [65.8, 55.3, 10.5]);
        assert_eq!(v.legs.aux.com_distance, 1.45);
        assert_eq!(v.legs.main_strut.com_distance, 1.00);
        assert_eq!(v.legs.spring_rod.com_distance, 0.80);
        assert_eq!(v.geometry.azimuths_deg, [0.0, 90.0, 180.0, 270.0]);
        assert_eq!(v.spring.stiffness.x.len(), 16);
        assert_eq!(v.spring.damping.x.len(), 33);
        assert_eq!(v.spring.stiffness.y[0], 25000.0);
        assert_eq!(v.spring.damping.x[0], -1.5);
        assert_eq!(v.spring.s_max, 0.30);
        assert_eq!(v.spring.extension_stop, EndStop { stiffness: 5e7, damping: 5e4 });
        assert_eq!(v.spring.bottoming_stop, EndStop { stiffness: 1e8, damping: 1e5 });
        assert_eq!(v.contact, ContactParams { stiffness: 1e8, exponent: 2.0, damping: 1e7, dmax: 1e-4, radius: 0.2 });
        assert_eq!(v.friction, FrictionParams { mu_static: 0.6, mu_dynamic: 0.4, v_stiction: 0.1, v_friction: 1.0 });
        assert_eq!(v.thrust.t0, 92020.0);
        assert_eq!(v.thrust.profile.p, [-0.25, -0.15, -0.10]);
        assert_eq!(v.wind.speed, 10.0);
        assert_eq!(v.wind.direction_deg, 180.0);
        assert_eq!(v.wind.load, WindParams { density: 1.29, cw: 0.9, area: 45.3, height: 7.70 });
        assert_eq!(v.flex.damping_ratio, 0.02);
        assert_eq!((v.flex.basis, v.flex.damping), (FlexBasis::CraigBampton, FlexDamping::Adams));
        assert_eq!(v.flex.footpad, Footpad { mass: 20.0, inertia: [0.3125, 0.3125, 0.625] });
        assert_eq!(v.flex.aux_strut.outer_diameter, 0.110);
        assert_eq!(v.flex.spring_rod.wall, 0.008);
    }

    #[test]
    fn reference_wind_force_and_thrust_checks() {
        let v = Vehicle::reference();
        let w = v.wind.load;
        let f = 0.5 * w.density * v.wind.speed.powi(2) * w.cw * w.area;
        assert_relative_eq!(f, 2629.7, epsilon = 0.05);
        let p = v.thrust.profile;
        let fp = |t: f64| p.p0 + (0..3).map(|i| p.p[i] * (p.alpha[i] * t + p.beta[i]).tanh()).sum::<f64>();
        assert_relative_eq!(fp(0.0), 1.0, epsilon = 5e-6);
        assert_relative_eq!(fp(0.3), 0.75, epsilon = 5e-6);
        assert_relative_eq!(fp(1.0), 0.20222, epsilon = 5e-6);
        assert!(fp(2.0).abs() < 1e-6);
    }

    #[test]
    fn reference_file_equals_embedded() {
        let v = Vehicle::from_file(&res_dir().join("vehicle.toml")).unwrap();
        assert_eq!(v, Vehicle::reference());
        let v2 = Vehicle::from_toml_str(REFERENCE_TOML, Some(&res_dir())).unwrap();
        assert_eq!(v2, v);
    }

    #[test]
    fn mass_and_weight() {
        let v = Vehicle::reference();
        assert_relative_eq!(v.total_mass(), 9380.26, epsilon = 1e-9);
        assert_relative_eq!(v.weight(), 92020.35, epsilon = 0.01);
    }

    #[test]
    fn derived_lengths() {
        let v = Vehicle::reference();
        assert_relative_eq!(v.ac_length(), 2.3022, epsilon = 5e-5);
        assert_relative_eq!(v.bc_length(), 3.3838, epsilon = 5e-5);
        assert_relative_eq!(v.ac_length(), 5.3f64.sqrt(), epsilon = 1e-12);
        assert_relative_eq!(v.bc_length(), 11.45f64.sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn planar_foot_kinematics() {
        let v = Vehicle::reference();
        let (r0, z0) = v.planar_foot(0.0);
        assert_relative_eq!(r0, 3.4, epsilon = 1e-12);
        assert_relative_eq!(z0, -1.0, epsilon = 1e-12);
        // Constraint check along the stroke.
        for s in [0.05, 0.1368, 0.3] {
            let (r, z) = v.planar_foot(s);
            let ac = ((r - 1.5f64).powi(2) + (z - 0.3f64).powi(2)).sqrt();
            let bc = ((r - 1.5f64).powi(2) + (z - 1.8f64).powi(2)).sqrt();
            assert_relative_eq!(ac, v.ac_length(), epsilon = 1e-12);
            assert_relative_eq!(bc, v.bc_length() - s, epsilon = 1e-12);
            assert!(r > 3.4 && z > -1.0, "C moves outwards and up as the spring compresses");
        }
        // Derivatives at 0: analytic vs central differences vs vehicle.md's check values.
        let ((_, _), (dr, dz)) = v.planar_foot_with_rate(0.0);
        let h = 1e-6;
        let (rp, zp) = v.planar_foot(h);
        let (rm, zm) = v.planar_foot(-h);
        assert_relative_eq!(dr, (rp - rm) / (2.0 * h), epsilon = 1e-7);
        assert_relative_eq!(dz, (zp - zm) / (2.0 * h), epsilon = 1e-7);
        assert_relative_eq!(dz, 2.256, epsilon = 5e-4);
        assert_relative_eq!(dr, 1.543, epsilon = 5e-4);
        // For A and B on one vertical, dz/ds = 2 |BC| / (2 |AB|) exactly.
        assert_relative_eq!(dz, v.bc_length() / 1.5, epsilon = 1e-12);
        // Rates at mid-stroke also match finite differences.
        let s = 0.2;
        let (_, (dr2, dz2)) = v.planar_foot_with_rate(s);
        let (rp, zp) = v.planar_foot(s + h);
        let (rm, zm) = v.planar_foot(s - h);
        assert_relative_eq!(dr2, (rp - rm) / (2.0 * h), epsilon = 1e-7);
        assert_relative_eq!(dz2, (zp - zm) / (2.0 * h), epsilon = 1e-7);
        // Beyond closure: NaN, no panic.
        assert!(v.planar_foot(3.0).0.is_nan());
    }

    #[test]
    fn to_toml_round_trip() {
        let v = Vehicle::reference();
        let text = v.to_toml_string();
        let back = Vehicle::from_toml_str(&text, None).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn paper_aux_inertia_rejected() {
        expect_invalid(&replace("inertia = [65.8, 55.3, 10.5]", "inertia = [65.8, 55.3, 1.18]"), "legs.aux.inertia", "triangle");
    }

    #[test]
    fn non_positive_inertia_and_mass_rejected() {
        expect_invalid(&replace("inertia = [7.47, 7.46, 0.16]", "inertia = [7.47, 7.46, -0.16]"), "legs.main_strut.inertia", "positive definite");
        expect_invalid(&replace("mass = 28.38", "mass = 0.0"), "legs.spring_rod.mass", "positive");
        expect_invalid(&replace("mass = 8325.38", "mass = nan"), "cabin.mass", "not finite");
        expect_invalid(&replace("mass = 8325.38", "mass = inf"), "cabin.mass", "not finite");
    }

    #[test]
    fn bad_geometry_rejected() {
        expect_invalid(&replace("main_strut_length = 2.00", "main_strut_length = 1.70"), "geometry.spring_rod_length", "overlap");
        expect_invalid(&replace("spring_rod_length = 1.60", "spring_rod_length = 3.2"), "geometry.spring_rod_length", "shorter");
        expect_invalid(&replace("main_strut_length = 2.00", "main_strut_length = 3.1"), "geometry.main_strut_length", "shorter");
        expect_invalid(&replace("c = [3.40, 0.0, -1.00]", "c = [1.50, 0.0, -1.00]"), "geometry.c", "collinear");
        expect_invalid(&replace("c = [3.40, 0.0, -1.00]", "c = [3.40, 0.1, -1.00]"), "geometry.c", "planar");
        expect_invalid(&replace("aux_half_spacing = 0.40", "aux_half_spacing = 0.0"), "geometry.aux_half_spacing", "positive");
    }

    /// `[cabin_contact]`: the reference values (the cabin's dimensions, the footpads' laws); a
    /// file without the section gets the same from its own cabin, contact and friction; bad
    /// values and unknown keys are rejected naming the field.
    #[test]
    fn cabin_contact_section() {
        let v = Vehicle::reference();
        let c = v.cabin_contact;
        assert_eq!((c.radius, c.length), (1.5, 15.4));
        assert_eq!(c, CabinContact::from_cabin(&v.cabin, &v.contact, &v.friction));
        let start = REFERENCE_TOML.find("[cabin_contact]").unwrap();
        let end = start + REFERENCE_TOML[start..].find("[thrust]").unwrap();
        let without = format!("{}{}", &REFERENCE_TOML[..start], &REFERENCE_TOML[end..]).replacen("diameter = 3.0", "diameter = 2.8", 1).replacen(
            "damping = 1.0e7",
            "damping = 2.0e7",
            1,
        );
        let w = Vehicle::from_toml_str(&without, Some(&res_dir())).unwrap();
        assert_eq!(w.cabin_contact.radius, 1.4);
        assert_eq!(w.cabin_contact.damping, 2.0e7);
        assert_eq!(w.cabin_contact, CabinContact::from_cabin(&w.cabin, &w.contact, &w.friction));
        let cab = |from: &str, to: &str| {
            let i = REFERENCE_TOML.find("[cabin_contact]").unwrap();
            let (a, b) = REFERENCE_TOML.split_at(i);
            format!("{a}{}", b.replacen(from, to, 1))
        };
        expect_invalid(&cab("radius = 1.5", "radius = 0.0"), "cabin_contact.radius", "positive");
        expect_invalid(&cab("length = 15.4", "length = -1.0"), "cabin_contact.length", "positive");
        expect_invalid(&cab("exponent = 2.0", "exponent = 0.9"), "cabin_contact.exponent", "at least 1");
        expect_invalid(&cab("v_friction = 1.0", "v_friction = 0.01"), "cabin_contact.v_friction", "exceed");
        let unknown = cab("radius = 1.5", "radius = 1.5\nradus = 1.5");
        assert!(Vehicle::from_toml_str(&unknown, Some(&res_dir())).is_err());
        // Written back and read again, equal.
        assert_eq!(Vehicle::from_toml_str(&w.to_toml_string(), None).unwrap().cabin_contact, w.cabin_contact);
    }

    #[test]
    fn bad_contact_friction_rejected() {
        expect_invalid(&replace("stiffness = 1.0e8", "stiffness = -1.0e8"), "contact.stiffness", "positive");
        expect_invalid(&replace("exponent = 2.0", "exponent = 0.5"), "contact.exponent", "at least 1");
        expect_invalid(&replace("v_friction = 1.0", "v_friction = 0.05"), "friction.v_friction", "exceed");
        expect_invalid(&replace("mu_static = 0.6", "mu_static = -0.6"), "friction.mu_static", "negative");
        expect_invalid(&replace("damping_ratio = 0.02", "damping_ratio = 1.5"), "flex.damping_ratio", "[0, 1)");
        expect_invalid(&replace("wall = 0.008", "wall = 0.08"), "flex.main_strut.wall", "half");
        expect_invalid(&replace("mass = 20.0 ", "mass = 200.0 "), "flex.footpad.mass", "legs.aux.mass = 191.7 kg");
        expect_invalid(&replace("inertia = [0.3125, 0.3125, 0.625]", "inertia = [0.31, 0.31, 0.63]"), "flex.footpad.inertia", "not a physical inertia");
        // the basis and the damping model are named; a misspelt one is an error naming the line
        // and the valid values
        for (from, to, valid) in [
            ("basis = \"craig_bampton\"", "basis = \"craig-bampton\"", "`craig_bampton` or `lowest`"),
            ("damping = \"adams\"", "damping = \"rayleigh\"", "`adams` or `constant`"),
        ] {
            let e = Vehicle::from_toml_str(&replace(from, to), Some(&res_dir())).unwrap_err().to_string();
            assert!(e.contains("unknown variant") && e.contains(valid) && e.contains("line"), "{e}");
        }
        let v = Vehicle::from_toml_str(&replace("basis = \"craig_bampton\"", "basis = \"lowest\""), Some(&res_dir())).unwrap();
        assert_eq!(v.flex.basis, FlexBasis::Lowest);
        let v = Vehicle::from_toml_str(&replace("damping = \"adams\"", "damping = \"constant\""), Some(&res_dir())).unwrap();
        assert_eq!(v.flex.modal_damping(), touchdown_core::fe::ModalDamping::Constant(0.02));
        assert_eq!(Vehicle::reference().flex.modal_damping(), touchdown_core::fe::ModalDamping::Adams);
    }

    fn inline_tables(stiff: &str, damp: &str) -> String {
        replace("stiffness = { file = \"data/spring_stiffness.csv\" }", stiff).replacen("damping = { file = \"data/spring_damping.csv\" }", damp, 1)
    }

    #[test]
    fn inline_tables_accepted_and_checked() {
        let d = "damping = { x = [-1.0, 0.0, 1.0], y = [-1e5, 0.0, 1e5] }";
        let text = inline_tables("stiffness = { x = [0.0, 0.1, 0.3], y = [25000, 38000, 256000] }", d);
        let v = Vehicle::from_toml_str(&text, None).unwrap();
        assert_eq!(v.spring.stiffness.y, vec![25000.0, 38000.0, 256000.0]);
        assert_eq!(v.spring.damping.x, vec![-1.0, 0.0, 1.0]);
        let bad = |s: &str, reason: &str| match Vehicle::from_toml_str(&inline_tables(s, d), None) {
            Err(VehicleError::Invalid { field, reason: r }) => {
                assert_eq!(field, "spring.stiffness");
                assert!(r.contains(reason), "{r}");
            }
            other => panic!("{other:?}"),
        };
        bad("stiffness = { x = [0.0, 0.1, 0.1], y = [1, 2, 3] }", "strictly increasing");
        bad("stiffness = { x = [0.0, 0.2, 0.1], y = [1, 2, 3] }", "strictly increasing");
        bad("stiffness = { x = [0.0, 0.1], y = [1, 2] }", "at least 3");
        bad("stiffness = { x = [0.0, 0.1, 0.2], y = [1, 2] }", "y has 2");
        bad("stiffness = { x = [0.0, 0.1, 0.2], y = [1, nan, 3] }", "not finite");
        bad("stiffness = { file = \"a.csv\", x = [0.0, 0.1, 0.2], y = [1, 2, 3] }", "not both");
        bad("stiffness = { x = [0.0, 0.1, 0.2] }", "both");
    }

    #[test]
    fn toml_errors_give_line_and_column() {
        let text = "gravity = 9.81\n[cabin]\nmass = = 3\n";
        match Vehicle::from_toml_str(text, None) {
            Err(VehicleError::Toml { line, column, .. }) => {
                assert_eq!(line, Some(3));
                assert!(column.is_some());
            }
            other => panic!("{other:?}"),
        }
        // Unknown key (deny_unknown_fields) is located too.
        let text = replace("length = 15.4", "length = 15.4\nlenght = 15.4");
        let line_no = text.lines().position(|l| l.starts_with("lenght")).unwrap() + 1;
        match Vehicle::from_toml_str(&text, Some(&res_dir())) {
            Err(e @ VehicleError::Toml { .. }) => {
                let VehicleError::Toml { line, ref message, .. } = e else { unreachable!() };
                assert_eq!(line, Some(line_no));
                assert!(message.contains("lenght"), "{message}");
                assert!(e.to_string().contains(&format!("line {line_no}")));
            }
            other => panic!("{other:?}"),
        }
        // Wrong type.
        let text = replace("gravity = 9.81", "gravity = \"9.81\"");
        assert!(matches!(Vehicle::from_toml_str(&text, Some(&res_dir())), Err(VehicleError::Toml { line: Some(_), .. })));
    }

    #[test]
    fn csv_files_relative_to_toml_folder() {
        let d = scratch("csv");
        std::fs::create_dir_all(d.join("tables")).unwrap();
        std::fs::write(d.join("tables/k.csv"), "s,F\n0,1\n0.1,2\n\n0.2,3\n").unwrap();
        std::fs::write(d.join("tables/c.csv"), "# comment\n-1,-5\n0,0\n1,5\n").unwrap();
        let text = inline_tables("stiffness = { file = \"tables/k.csv\" }", "damping = { file = \"tables/c.csv\" }");
        std::fs::write(d.join("v.toml"), &text).unwrap();
        let v = Vehicle::from_file(&d.join("v.toml")).unwrap();
        assert_eq!(v.spring.stiffness, Table { x: vec![0.0, 0.1, 0.2], y: vec![1.0, 2.0, 3.0] });
        assert_eq!(v.spring.damping.y, vec![-5.0, 0.0, 5.0]);
        // A bad row: file and line in the error.
        std::fs::write(d.join("tables/k.csv"), "s,F\n0,1\n0.1,x2\n0.2,3\n").unwrap();
        match Vehicle::from_file(&d.join("v.toml")) {
            Err(e @ VehicleError::Csv { .. }) => {
                let msg = e.to_string();
                let VehicleError::Csv { file, line, .. } = e else { unreachable!() };
                assert_eq!(line, 3);
                assert!(file.ends_with("tables/k.csv"));
                assert!(msg.contains("k.csv:3"), "{msg}");
            }
            other => panic!("{other:?}"),
        }
        std::fs::write(d.join("tables/k.csv"), "0,1\n0.1,2,7\n").unwrap();
        assert!(matches!(Vehicle::from_file(&d.join("v.toml")), Err(VehicleError::Csv { line: 2, .. })));
        // A missing table file.
        std::fs::remove_file(d.join("tables/k.csv")).unwrap();
        match Vehicle::from_file(&d.join("v.toml")) {
            Err(VehicleError::Io { path, .. }) => assert!(path.ends_with("tables/k.csv")),
            other => panic!("{other:?}"),
        }
        // A missing vehicle file.
        assert!(matches!(Vehicle::from_file(&d.join("nope.toml")), Err(VehicleError::Io { .. })));
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn csv_parser_edge_cases() {
        let p = Path::new("t.csv");
        assert!(matches!(parse_csv_table("", p), Err(VehicleError::Csv { .. })));
        assert!(matches!(parse_csv_table("a,b\n", p), Err(VehicleError::Csv { .. })));
        assert!(matches!(parse_csv_table("1,2\n3,inf\n", p), Err(VehicleError::Csv { line: 2, .. })));
        let t = parse_csv_table(" 1 , 2 \r\n3,4\n", p).unwrap();
        assert_eq!(t, Table { x: vec![1.0, 3.0], y: vec![2.0, 4.0] });
    }

    #[test]
    fn tube_section_properties() {
        let t = Vehicle::reference().flex.main_strut;
        let (o, i) = (0.120f64, 0.104f64);
        assert_relative_eq!(t.area(), std::f64::consts::PI / 4.0 * (o * o - i * i), epsilon = 1e-15);
        assert_relative_eq!(t.second_moment(), std::f64::consts::PI / 64.0 * (o.powi(4) - i.powi(4)), epsilon = 1e-15);
    }
}
