//! Modal data file (docs/modal-file.md): TOML text of a [`ModalBody`]. No file access here:
//! `to_toml_string` / `from_toml_str` only.
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::assembly::{arr3, mat3};
use super::basis::ModalDamping;
use super::body::{InterfacePoint, Invariants, ModalBody};
use super::FeError;

/// Format tag written in every file.
pub const FORMAT: &str = "touchdown-modal";
/// Format version written (version 1 files, whose damping is a `damping_ratio`, are read too).
pub const VERSION: u32 = 2;

/// Relative decrease of `freqs_hz` tolerated between consecutive modes (the members of a
/// degenerate pair, e.g. the two bending planes of a tube, may be ordered either way by rounding).
pub const FREQ_ORDER_TOL: f64 = 1e-6;
/// Largest asymmetry of I6 accepted, relative to its largest entry.
pub const SYM_TOL: f64 = 1e-9;

/// A 3 x N matrix stored as three rows of N values.
type Rows3 = [Vec<f64>; 3];

/// One interface point in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceRecord {
    /// Node id (informative).
    pub node: usize,
    /// Position in the body frame, m.
    pub pos: [f64; 3],
    /// Phi, 3 rows of N, m.
    pub phi: Rows3,
    /// Psi, 3 rows of N, rad.
    pub psi: Rows3,
}

/// The invariants in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InvariantsRecord {
    /// I1, kg.
    pub i1: f64,
    /// I2, kg m.
    pub i2: [f64; 3],
    /// I3, 3 rows of N.
    pub i3: Rows3,
    /// I4, 3 rows of N.
    pub i4: Rows3,
    /// I5_j, N entries of 3 rows of N.
    pub i5: Vec<Rows3>,
    /// I6, N rows of N.
    pub i6: Vec<Vec<f64>>,
    /// I7, kg m^2.
    pub i7: [[f64; 3]; 3],
    /// I8_j, N 3x3.
    pub i8: Vec<[[f64; 3]; 3]>,
    /// I9_jk, N x N 3x3.
    pub i9: Vec<Vec<[[f64; 3]; 3]>>,
}

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalFile {
    /// Must be "touchdown-modal".
    pub format: String,
    /// 1 or 2.
    pub version: u32,
    /// Mass, kg.
    pub mass: f64,
    /// CoM in the body frame, m.
    pub com: [f64; 3],
    /// Inertia about the CoM, body axes, kg m^2.
    pub inertia: [[f64; 3]; 3],
    /// The damping model `c_modal` was computed with (informative; version 2): `"adams"` or
    /// `"constant"` (then with `damping_ratio`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<String>,
    /// Modal damping ratio of a constant-ratio model (informative; required in version 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Frequencies, Hz.
    pub freqs_hz: Vec<f64>,
    /// Modal masses.
    pub m_modal: Vec<f64>,
    /// Modal stiffnesses, omega^2 per unit modal mass.
    pub k_modal: Vec<f64>,
    /// Modal damping coefficients.
    pub c_modal: Vec<f64>,
    /// Interface points.
    pub interface: Vec<InterfaceRecord>,
    /// Invariants.
    pub invariants: InvariantsRecord,
}

fn rows3(m: &DMatrix<f64>) -> Rows3 {
    [0, 1, 2].map(|r| m.row(r).iter().copied().collect())
}

fn from_rows3(r: &Rows3, n: usize, what: &str) -> Result<DMatrix<f64>, FeError> {
    if r.iter().any(|row| row.len() != n) {
        return Err(FeError::File(format!("{what}: each of the 3 rows must have {n} values")));
    }
    Ok(DMatrix::from_fn(3, n, |i, j| r[i][j]))
}

fn check_finite<'a>(vals: impl IntoIterator<Item = &'a f64>, what: &str) -> Result<(), FeError> {
    if vals.into_iter().any(|x| !x.is_finite()) {
        return Err(FeError::File(format!("{what} has a non-finite value")));
    }
    Ok(())
}

/// Serialises a modal body to TOML text.
pub fn to_toml_string(b: &ModalBody) -> Result<String, FeError> {
    let inv = &b.inv;
    let f = ModalFile {
        format: FORMAT.into(),
        version: VERSION,
        mass: b.mass,
        com: b.com.into(),
        inertia: arr3(&b.inertia),
        damping: Some(
            match b.damping {
                ModalDamping::Adams => "adams",
                ModalDamping::Constant(_) => "constant",
            }
            .into(),
        ),
        damping_ratio: match b.damping {
            ModalDamping::Adams => None,
            ModalDamping::Constant(z) => Some(z),
        },
        freqs_hz: b.freqs_hz.clone(),
        m_modal: b.m_modal.iter().copied().collect(),
        k_modal: b.k_modal.iter().copied().collect(),
        c_modal: b.c_modal.iter().copied().collect(),
        interface: b.interface.iter().map(|p| InterfaceRecord { node: p.node, pos: p.pos.into(), phi: rows3(&p.phi), psi: rows3(&p.psi) }).collect(),
        invariants: InvariantsRecord {
            i1: inv.i1,
            i2: inv.i2.into(),
            i3: rows3(&inv.i3),
            i4: rows3(&inv.i4),
            i5: inv.i5.iter().map(rows3).collect(),
            i6: (0..inv.i6.nrows()).map(|r| inv.i6.row(r).iter().copied().collect()).collect(),
            i7: arr3(&inv.i7),
            i8: inv.i8.iter().map(arr3).collect(),
            i9: inv.i9.iter().map(|row| row.iter().map(arr3).collect()).collect(),
        },
    };
    toml::to_string(&f).map_err(|e| FeError::File(format!("cannot serialise: {e}")))
}

/// Parses and checks TOML text (format tag, version, consistent N, finite values, positive mass,
/// physical inertia, ascending frequencies, symmetric positive definite I6; docs/modal-file.md).
pub fn from_toml_str(s: &str) -> Result<ModalBody, FeError> {
    let f: ModalFile = toml::from_str(s).map_err(|e| FeError::File(format!("cannot parse: {e}")))?;
    if f.format != FORMAT {
        return Err(FeError::File(format!("format is '{}', expected '{FORMAT}'", f.format)));
    }
    if f.version != 1 && f.version != VERSION {
        return Err(FeError::File(format!("version {} not supported (expected 1 or {VERSION})", f.version)));
    }
    let damping = match (f.version, f.damping.as_deref(), f.damping_ratio) {
        (1, None, Some(z)) => ModalDamping::Constant(z),
        (1, Some(_), _) => return Err(FeError::File("`damping` is a version 2 key (version 1 gives `damping_ratio`)".into())),
        (1, None, None) => return Err(FeError::File("missing `damping_ratio`".into())),
        (_, Some("adams"), None) => ModalDamping::Adams,
        (_, Some("adams"), Some(_)) => return Err(FeError::File("`damping_ratio` is given with damping = \"adams\"".into())),
        (_, Some("constant"), Some(z)) => ModalDamping::Constant(z),
        (_, Some("constant"), None) => return Err(FeError::File("damping = \"constant\" needs `damping_ratio`".into())),
        (_, Some(other), _) => return Err(FeError::File(format!("damping = \"{other}\": expected \"adams\" or \"constant\""))),
        (_, None, _) => return Err(FeError::File("missing `damping` (\"adams\" or \"constant\")".into())),
    };
    if let ModalDamping::Constant(z) = damping {
        check_finite([z].iter(), "damping_ratio")?;
        if z < 0.0 {
            return Err(FeError::File(format!("damping_ratio {z} must be >= 0")));
        }
    }
    let n = f.k_modal.len();
    for (len, what) in [(f.freqs_hz.len(), "freqs_hz"), (f.m_modal.len(), "m_modal"), (f.c_modal.len(), "c_modal")] {
        if len != n {
            return Err(FeError::File(format!("{what} has {len} entries, k_modal has {n}")));
        }
    }
    let iv = &f.invariants;
    if iv.i5.len() != n || iv.i8.len() != n || iv.i9.len() != n || iv.i6.len() != n {
        return Err(FeError::File(format!("invariants I5, I6, I8, I9 must have N = {n} entries")));
    }
    if iv.i6.iter().any(|r| r.len() != n) || iv.i9.iter().any(|r| r.len() != n) {
        return Err(FeError::File(format!("invariants I6 and I9 must be {n} x {n}")));
    }
    check_finite([f.mass, iv.i1].iter(), "mass/I1")?;
    check_finite(f.com.iter().chain(f.inertia.iter().flatten()).chain(iv.i2.iter()).chain(iv.i7.iter().flatten()), "com/inertia/I2/I7")?;
    check_finite(f.freqs_hz.iter().chain(&f.m_modal).chain(&f.k_modal).chain(&f.c_modal), "modal data")?;
    check_finite(
        iv.i3
            .iter()
            .chain(&iv.i4)
            .flatten()
            .chain(iv.i5.iter().flatten().flatten())
            .chain(iv.i6.iter().flatten())
            .chain(iv.i8.iter().flatten().flatten())
            .chain(iv.i9.iter().flatten().flatten().flatten()),
        "invariants",
    )?;
    if !(f.mass > 0.0) || !(iv.i1 > 0.0) {
        return Err(FeError::File(format!("mass {} and I1 {} must be > 0", f.mass, iv.i1)));
    }
    if f.m_modal.iter().any(|&x| x <= 0.0) || f.k_modal.iter().any(|&x| x < 0.0) || f.c_modal.iter().any(|&x| x < 0.0) {
        return Err(FeError::File("modal masses must be > 0, stiffness and damping >= 0".into()));
    }
    if let Some(j) = (1..n).find(|&j| f.freqs_hz[j] < f.freqs_hz[j - 1] * (1.0 - FREQ_ORDER_TOL)) {
        return Err(FeError::File(format!(
            "freqs_hz must be ascending (the first N modes are the lowest): freqs_hz[{j}] = {} Hz after freqs_hz[{}] = {} Hz",
            f.freqs_hz[j],
            j - 1,
            f.freqs_hz[j - 1]
        )));
    }
    let i6 = DMatrix::from_fn(n, n, |i, j| iv.i6[i][j]);
    if n > 0 {
        let asym = (&i6 - i6.transpose()).amax();
        if asym > SYM_TOL * i6.amax() {
            return Err(FeError::File(format!(
                "invariants I6 (generalised mass) is not symmetric: largest |I6 - I6^T| = {asym:e} against max |I6| = {:e}",
                i6.amax()
            )));
        }
        if (0.5 * (&i6 + i6.transpose())).cholesky().is_none() {
            return Err(FeError::File("invariants I6 (generalised mass) is not positive definite".into()));
        }
    }
    let inertia = mat3(&f.inertia);
    if !super::is_physical_inertia(&inertia, 1e-9) {
        return Err(FeError::File("inertia is not a physical inertia tensor".into()));
    }
    let mut interface = Vec::with_capacity(f.interface.len());
    for (k, p) in f.interface.iter().enumerate() {
        check_finite(p.pos.iter().chain(p.phi.iter().flatten()).chain(p.psi.iter().flatten()), &format!("interface {k}"))?;
        interface.push(InterfacePoint {
            node: p.node,
            pos: Vector3::from(p.pos),
            phi: from_rows3(&p.phi, n, &format!("interface {k} phi"))?,
            psi: from_rows3(&p.psi, n, &format!("interface {k} psi"))?,
        });
    }
    let i5 = iv.i5.iter().enumerate().map(|(j, r)| from_rows3(r, n, &format!("I5[{j}]"))).collect::<Result<Vec<_>, _>>()?;
    let inv = Invariants {
        i1: iv.i1,
        i2: Vector3::from(iv.i2),
        i3: from_rows3(&iv.i3, n, "I3")?,
        i4: from_rows3(&iv.i4, n, "I4")?,
        i5,
        i6,
        i7: mat3(&iv.i7),
        i8: iv.i8.iter().map(mat3).collect(),
        i9: iv.i9.iter().map(|r| r.iter().map(mat3).collect::<Vec<Matrix3<f64>>>()).collect(),
    };
    Ok(ModalBody {
        mass: f.mass,
        com: Vector3::from(f.com),
        inertia,
        freqs_hz: f.freqs_hz,
        m_modal: DVector::from_vec(f.m_modal),
        k_modal: DVector::from_vec(f.k_modal),
        c_modal: DVector::from_vec(f.c_modal),
        damping,
        interface,
        inv,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{aux_frame, build_modal_body, BeamTheory, BodyFrame, Material, ModalDamping, Reduction, Tube};

    fn body() -> ModalBody {
        let tube = Tube { outer_diameter: 0.11, wall: 0.01, material: Material::steel() };
        let (model, an) =
            aux_frame(Vector3::new(1.5, 0.4, 0.3), Vector3::new(1.5, -0.4, 0.3), Vector3::new(3.4, 0.0, -1.0), 6, &tube, BeamTheory::Timoshenko).unwrap();
        let frame = BodyFrame { origin: Vector3::new(2.0, 0.0, -0.2), axes: Matrix3::identity() };
        build_modal_body(&model, &frame, &[an.a_plus, an.a_minus, an.c], Reduction::default(), 4, ModalDamping::Constant(0.02)).unwrap()
    }

    fn err(b: &ModalBody) -> String {
        from_toml_str(&to_toml_string(b).unwrap()).unwrap_err().to_string()
    }

    #[test]
    fn reader_checks_mode_order_and_generalised_mass() {
        let good = body();
        assert_eq!(from_toml_str(&to_toml_string(&good).unwrap()).unwrap(), good);
        let mut b = good.clone();
        b.freqs_hz.swap(0, 3);
        assert!(err(&b).contains("freqs_hz must be ascending"), "{}", err(&b));
        // a decrease within the tolerance (a degenerate pair's rounding) is accepted
        let mut b = good.clone();
        b.freqs_hz[1] = b.freqs_hz[0] * (1.0 - 0.5 * FREQ_ORDER_TOL);
        assert!(from_toml_str(&to_toml_string(&b).unwrap()).is_ok());
        let mut b = good.clone();
        b.inv.i6[(0, 1)] = 0.1;
        assert!(err(&b).contains("I6 (generalised mass) is not symmetric"), "{}", err(&b));
        let mut b = good.clone();
        b.inv.i6[(2, 2)] = -1.0;
        assert!(err(&b).contains("not positive definite"), "{}", err(&b));
    }
}
