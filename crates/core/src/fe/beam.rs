//! 3-D two-node beam element (12 DOF: `u, v, w, theta_x, theta_y, theta_z` per node), Euler-Bernoulli
//! or Timoshenko, consistent mass, axial and torsion. Local axes: `x` from node 1 to node 2, `y`, `z`
//! principal axes of the section.
use nalgebra::{Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use super::FeError;

/// 12x12 element matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;

/// Linear-elastic isotropic material.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub youngs: f64,
    /// Shear modulus G, Pa.
    pub shear: f64,
    /// Density, kg/m^3.
    pub density: f64,
}

impl Material {
    /// Steel of vehicle.md section 9: E 206 GPa, G 79.3 GPa, 7850 kg/m^3.
    pub fn steel() -> Self {
        Self { youngs: 206e9, shear: 79.3e9, density: 7850.0 }
    }
    /// Poisson's ratio `E / (2 G) - 1`.
    pub fn poisson(&self) -> f64 {
        self.youngs / (2.0 * self.shear) - 1.0
    }
    /// Checks all values are finite and positive.
    pub fn validate(&self) -> Result<(), FeError> {
        for (v, n) in [(self.youngs, "Young's modulus"), (self.shear, "shear modulus"), (self.density, "density")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(FeError::InvalidInput(format!("material {n} must be finite and > 0, got {v}")));
            }
        }
        Ok(())
    }
}

/// Cross-section properties (principal axes `y`, `z`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// Area A, m^2.
    pub area: f64,
    /// Second moment of area about local y (bending in the x-z plane), m^4.
    pub iy: f64,
    /// Second moment of area about local z (bending in the x-y plane), m^4.
    pub iz: f64,
    /// Torsion constant J, m^4 (polar moment `iy + iz` is used for the torsional mass).
    pub j: f64,
    /// Shear correction factor for shear along local y (Timoshenko), dimensionless.
    pub kappa_y: f64,
    /// Shear correction factor for shear along local z (Timoshenko), dimensionless.
    pub kappa_z: f64,
}

/// Circular tube: `A = pi (ro^2 - ri^2)`, `I = pi/4 (ro^4 - ri^4)`, `J = 2 I`, and Cowper's (1966)
/// shear correction factor for a hollow circle with `m = ri / ro`:
/// `kappa = 6 (1+nu)(1+m^2)^2 / ((7+6 nu)(1+m^2)^2 + (20+12 nu) m^2)` (solid: `6(1+nu)/(7+6nu)`,
/// thin-walled limit: `2(1+nu)/(4+3nu)`).
///
/// `outer_diameter` and `wall` in m; `poisson` dimensionless.
pub fn tube_section(outer_diameter: f64, wall: f64, poisson: f64) -> Result<Section, FeError> {
    if !(outer_diameter.is_finite() && wall.is_finite() && outer_diameter > 0.0 && wall > 0.0 && 2.0 * wall <= outer_diameter) {
        return Err(FeError::InvalidInput(format!("tube section needs 0 < wall <= OD/2, got OD {outer_diameter} m, wall {wall} m")));
    }
    if !(poisson.is_finite() && poisson > -1.0 && poisson < 0.5) {
        return Err(FeError::InvalidInput(format!("Poisson's ratio {poisson} outside (-1, 0.5)")));
    }
    let ro = 0.5 * outer_diameter;
    let ri = ro - wall;
    let area = std::f64::consts::PI * (ro * ro - ri * ri);
    let i = std::f64::consts::PI / 4.0 * (ro.powi(4) - ri.powi(4));
    let m = ri / ro;
    let m2 = m * m;
    let nu = poisson;
    let kappa = 6.0 * (1.0 + nu) * (1.0 + m2).powi(2) / ((7.0 + 6.0 * nu) * (1.0 + m2).powi(2) + (20.0 + 12.0 * nu) * m2);
    Ok(Section { area, iy: i, iz: i, j: 2.0 * i, kappa_y: kappa, kappa_z: kappa })
}

/// Beam theory of the elements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BeamTheory {
    /// Classical Euler-Bernoulli: no shear deformation and no rotary inertia of bending (the
    /// theory of the analytic `(beta L)^2` frequencies). Torsional inertia is kept.
    EulerBernoulli,
    /// Timoshenko: shear deformation (`Phi = 12 E I / (kappa G A L^2)`) and rotary inertia of the
    /// section, with the interdependent interpolation (exact for static end loads).
    #[default]
    Timoshenko,
}

fn check_section(s: &Section) -> Result<(), FeError> {
    for (v, n) in [(s.area, "area"), (s.iy, "iy"), (s.iz, "iz"), (s.j, "j"), (s.kappa_y, "kappa_y"), (s.kappa_z, "kappa_z")] {
        if !(v.is_finite() && v > 0.0) {
            return Err(FeError::InvalidInput(format!("section {n} must be finite and > 0, got {v}")));
        }
    }
    Ok(())
}

/// Planar bending blocks in the DOF order (v1, rz1, v2, rz2) with the x-y sign convention
/// `rz = dv/dx`: (stiffness, mass).
fn bending_plane(e: f64, i: f64, rho: f64, a: f64, l: f64, phi: f64, rotary: bool) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
    let c = e * i / ((1.0 + phi) * l.powi(3));
    let l2 = l * l;
    let k = [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [6.0 * l * c, (4.0 + phi) * l2 * c, -6.0 * l * c, (2.0 - phi) * l2 * c],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [6.0 * l * c, (2.0 - phi) * l2 * c, -6.0 * l * c, (4.0 + phi) * l2 * c],
    ];
    let p = phi;
    let p2 = p * p;
    let d = (1.0 + p).powi(2);
    let mt = rho * a * l / d;
    let m11 = (13.0 / 35.0 + 7.0 / 10.0 * p + p2 / 3.0) * mt;
    let m12 = (11.0 / 210.0 + 11.0 / 120.0 * p + p2 / 24.0) * l * mt;
    let m13 = (9.0 / 70.0 + 3.0 / 10.0 * p + p2 / 6.0) * mt;
    let m14 = -(13.0 / 420.0 + 3.0 / 40.0 * p + p2 / 24.0) * l * mt;
    let m22 = (1.0 / 105.0 + p / 60.0 + p2 / 120.0) * l2 * mt;
    let m24 = -(1.0 / 140.0 + p / 60.0 + p2 / 120.0) * l2 * mt;
    let mut m = [[m11, m12, m13, m14], [m12, m22, -m14, m24], [m13, -m14, m11, -m12], [m14, m24, -m12, m22]];
    if rotary {
        let mr = rho * i / (d * l);
        let r11 = 6.0 / 5.0 * mr;
        let r12 = (0.1 - 0.5 * p) * l * mr;
        let r22 = (2.0 / 15.0 + p / 6.0 + p2 / 3.0) * l2 * mr;
        let r24 = (-1.0 / 30.0 - p / 6.0 + p2 / 6.0) * l2 * mr;
        let r = [[r11, r12, -r11, r12], [r12, r22, -r12, r24], [-r11, -r12, r11, -r12], [r12, r24, -r12, r22]];
        for a in 0..4 {
            for b in 0..4 {
                m[a][b] += r[a][b];
            }
        }
    }
    (k, m)
}

/// Element stiffness and consistent mass matrices in local coordinates (length `l` m), DOF order
/// `[u1 v1 w1 rx1 ry1 rz1 u2 v2 w2 rx2 ry2 rz2]`. Units: N/m, N, N m/rad for K; kg, kg m, kg m^2 for M.
pub fn local_matrices(section: &Section, material: &Material, l: f64, theory: BeamTheory) -> Result<(Mat12, Mat12), FeError> {
    check_section(section)?;
    material.validate()?;
    if !(l.is_finite() && l > 0.0) {
        return Err(FeError::InvalidInput(format!("element length must be > 0, got {l}")));
    }
    let (e, g, rho) = (material.youngs, material.shear, material.density);
    let a = section.area;
    let mut k = Mat12::zeros();
    let mut m = Mat12::zeros();
    // axial
    let ka = e * a / l;
    let ma = rho * a * l / 6.0;
    // torsion
    let kt = g * section.j / l;
    let mtor = rho * (section.iy + section.iz) * l / 6.0;
    for (d1, d2, kk, mm) in [(0usize, 6usize, ka, ma), (3, 9, kt, mtor)] {
        k[(d1, d1)] += kk;
        k[(d2, d2)] += kk;
        k[(d1, d2)] -= kk;
        k[(d2, d1)] -= kk;
        m[(d1, d1)] += 2.0 * mm;
        m[(d2, d2)] += 2.0 * mm;
        m[(d1, d2)] += mm;
        m[(d2, d1)] += mm;
    }
    let (phi_y, phi_z, rotary) = match theory {
        BeamTheory::EulerBernoulli => (0.0, 0.0, false),
        BeamTheory::Timoshenko => (12.0 * e * section.iz / (section.kappa_y * g * a * l * l), 12.0 * e * section.iy / (section.kappa_z * g * a * l * l), true),
    };
    // x-y plane: (v, rz), rz = +dv/dx
    let (kb, mb) = bending_plane(e, section.iz, rho, a, l, phi_y, rotary);
    let dofs = [1usize, 5, 7, 11];
    for p in 0..4 {
        for q in 0..4 {
            k[(dofs[p], dofs[q])] += kb[p][q];
            m[(dofs[p], dofs[q])] += mb[p][q];
        }
    }
    // x-z plane: (w, ry), ry = -dw/dx: use (w, -ry) in the planar formulas
    let (kb, mb) = bending_plane(e, section.iy, rho, a, l, phi_z, rotary);
    let dofs = [2usize, 4, 8, 10];
    let sgn = [1.0, -1.0, 1.0, -1.0];
    for p in 0..4 {
        for q in 0..4 {
            k[(dofs[p], dofs[q])] += sgn[p] * sgn[q] * kb[p][q];
            m[(dofs[p], dofs[q])] += sgn[p] * sgn[q] * mb[p][q];
        }
    }
    Ok((k, m))
}

/// Rotation whose rows are the local axes (x along `p2 - p1`, y perpendicular to x in the plane
/// of `y_ref`, z = x cross y) in global components: `v_local = R v_global`. When `y_ref` is
/// `None` or parallel to the axis, a perpendicular direction is chosen (fine for tubes).
pub fn local_frame(p1: &Vector3<f64>, p2: &Vector3<f64>, y_ref: Option<Vector3<f64>>) -> Result<Matrix3<f64>, FeError> {
    let d = p2 - p1;
    let l = d.norm();
    if !(l.is_finite() && l > 0.0) {
        return Err(FeError::InvalidInput("beam element with coincident or non-finite nodes".into()));
    }
    let ex = d / l;
    let pick = |r: Vector3<f64>| {
        let y = r - ex * ex.dot(&r);
        if y.norm() > 1e-6 * r.norm().max(1e-300) {
            Some(y.normalize())
        } else {
            None
        }
    };
    let ey = y_ref
        .and_then(pick)
        .or_else(|| {
            let a = ex.abs();
            let r = if a.x <= a.y && a.x <= a.z {
                Vector3::x()
            } else if a.y <= a.z {
                Vector3::y()
            } else {
                Vector3::z()
            };
            pick(r)
        })
        .ok_or_else(|| FeError::InvalidInput("cannot build a beam local frame".into()))?;
    let ez = ex.cross(&ey);
    Ok(Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()]))
}

/// Element matrices in global coordinates: `T^T K_local T` with `T = diag(R, R, R, R)`.
pub fn global_matrices(
    p1: &Vector3<f64>,
    p2: &Vector3<f64>,
    y_ref: Option<Vector3<f64>>,
    section: &Section,
    material: &Material,
    theory: BeamTheory,
) -> Result<(Mat12, Mat12), FeError> {
    let r = local_frame(p1, p2, y_ref)?;
    let (kl, ml) = local_matrices(section, material, (p2 - p1).norm(), theory)?;
    let mut t = Mat12::zeros();
    for b in 0..4 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(&r);
    }
    Ok((t.transpose() * kl * t, t.transpose() * ml * t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tube_section_values() {
        let s = tube_section(0.12, 0.008, 0.3).unwrap();
        let a = std::f64::consts::PI * (0.06f64.powi(2) - 0.052f64.powi(2));
        assert!((s.area - a).abs() < 1e-15);
        assert!((s.iy - std::f64::consts::PI / 4.0 * (0.06f64.powi(4) - 0.052f64.powi(4))).abs() < 1e-18);
        // thin tube: kappa between the thin-wall limit 2(1+nu)/(4+3nu) = 0.5306 and solid 0.886
        assert!(s.kappa_y > 0.53 && s.kappa_y < 0.56, "{}", s.kappa_y);
        let solid = tube_section(0.1, 0.05, 0.3).unwrap();
        assert!((solid.kappa_y - 6.0 * 1.3 / (7.0 + 1.8)).abs() < 1e-12);
        assert!(tube_section(0.1, 0.06, 0.3).is_err());
    }

    #[test]
    fn element_rigid_motions_are_stress_free_and_mass_exact() {
        let s = tube_section(0.12, 0.008, 0.3).unwrap();
        let mat = Material::steel();
        let p1 = Vector3::new(0.1, -0.2, 0.3);
        let p2 = Vector3::new(0.5, 0.4, -0.2);
        for th in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let (k, m) = global_matrices(&p1, &p2, None, &s, &mat, th).unwrap();
            assert!((k - k.transpose()).amax() < 1e-6 * k.amax());
            // rigid translation and rotation about origin
            for i in 0..6 {
                let mut x = SMatrix::<f64, 12, 1>::zeros();
                let mut om = Vector3::zeros();
                if i < 3 {
                    x[i] = 1.0;
                    x[6 + i] = 1.0;
                } else {
                    om[i - 3] = 1.0;
                    for (n, p) in [(0usize, p1), (1, p2)] {
                        let u = om.cross(&p);
                        for c in 0..3 {
                            x[6 * n + c] = u[c];
                            x[6 * n + 3 + c] = om[c];
                        }
                    }
                }
                let f = k * x;
                assert!(f.amax() < 1e-6 * k.amax(), "rigid mode {i} strains the element");
                if i < 3 {
                    let l = (p2 - p1).norm();
                    let mass = (x.transpose() * m * x)[(0, 0)];
                    assert!((mass - mat.density * s.area * l).abs() < 1e-9 * mass);
                }
            }
        }
    }
}
