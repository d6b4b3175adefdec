//! Line / frame models of beam elements with lumped masses, assembly of the global stiffness and
//! consistent mass matrices (6 DOF per node: `u_x u_y u_z theta_x theta_y theta_z`, global axes),
//! boundary conditions and rigid-body mode shapes.
use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::beam::{global_matrices, BeamTheory, Material, Section};
use super::{skew, FeError};

/// A beam element between two nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamElement {
    /// First node index.
    pub n1: usize,
    /// Second node index.
    pub n2: usize,
    /// Cross-section.
    pub section: Section,
    /// Material.
    pub material: Material,
    /// Direction (model axes) fixing the section's local y axis; `None`: any perpendicular
    /// (only for axisymmetric sections).
    pub y_ref: Option<[f64; 3]>,
}

/// A rigid point mass with rotary inertia, rigidly attached to a node with an offset
/// (like a Nastran CONM2 with offset).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMass {
    /// Node it is attached to.
    pub node: usize,
    /// Offset of its centre of mass from the node, m (model axes).
    pub offset: [f64; 3],
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about its own centre of mass, kg m^2 (model axes, row-major 3x3).
    pub inertia: [[f64; 3]; 3],
}

/// A finite-element line/frame model: nodes (model coordinates, m), beam elements, point masses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeModel {
    /// Node positions, m.
    pub nodes: Vec<[f64; 3]>,
    /// Beam elements.
    pub elements: Vec<BeamElement>,
    /// Point masses.
    pub masses: Vec<PointMass>,
    /// Beam theory used for all elements.
    pub theory: BeamTheory,
}

/// Number of DOF per node.
pub const NODE_DOF: usize = 6;

/// Converts a row-major array to a matrix.
pub fn mat3(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

/// Converts a matrix to a row-major array.
pub fn arr3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
}

impl FeModel {
    /// A straight line of `n_elem` equal elements from `a` to `b` (nodes `0..=n_elem`).
    pub fn line(a: Vector3<f64>, b: Vector3<f64>, n_elem: usize, section: Section, material: Material, theory: BeamTheory) -> Result<Self, FeError> {
        let mut m = Self { nodes: vec![], elements: vec![], masses: vec![], theory };
        m.add_line(a, b, n_elem, section, material, None, None)?;
        Ok(m)
    }

    /// Adds a straight line of `n_elem` equal elements from `a` to `b`. `start` / `end` reuse
    /// existing nodes (their positions must equal `a` / `b` within 1e-9 m); otherwise new nodes are
    /// created. Returns the node indices along the line.
    #[allow(clippy::too_many_arguments)]
    pub fn add_line(
        &mut self,
        a: Vector3<f64>,
        b: Vector3<f64>,
        n_elem: usize,
        section: Section,
        material: Material,
        start: Option<usize>,
        end: Option<usize>,
    ) -> Result<Vec<usize>, FeError> {
        if n_elem == 0 {
            return Err(FeError::InvalidInput("a line needs at least one element".into()));
        }
        let mut ids = Vec::with_capacity(n_elem + 1);
        for i in 0..=n_elem {
            let p = a + (b - a) * (i as f64 / n_elem as f64);
            let reuse = if i == 0 {
                start
            } else if i == n_elem {
                end
            } else {
                None
            };
            match reuse {
                Some(id) => {
                    let q = self.node(id)?;
                    if (q - p).norm() > 1e-9 {
                        return Err(FeError::InvalidInput(format!("node {id} is not at the line end")));
                    }
                    ids.push(id);
                }
                None => {
                    self.nodes.push([p.x, p.y, p.z]);
                    ids.push(self.nodes.len() - 1);
                }
            }
        }
        for w in ids.windows(2) {
            self.elements.push(BeamElement { n1: w[0], n2: w[1], section, material, y_ref: None });
        }
        Ok(ids)
    }

    /// Position of node `i`, m.
    pub fn node(&self, i: usize) -> Result<Vector3<f64>, FeError> {
        self.nodes
            .get(i)
            .map(|p| Vector3::new(p[0], p[1], p[2]))
            .ok_or_else(|| FeError::InvalidInput(format!("node index {i} out of range ({} nodes)", self.nodes.len())))
    }

    /// Index of the node nearest to `p`.
    pub fn nearest_node(&self, p: &Vector3<f64>) -> Option<usize> {
        (0..self.nodes.len()).min_by(|&a, &b| {
            let da = (self.node(a).unwrap() - p).norm();
            let db = (self.node(b).unwrap() - p).norm();
            da.total_cmp(&db)
        })
    }

    /// Total number of DOF (6 per node).
    pub fn n_dof(&self) -> usize {
        NODE_DOF * self.nodes.len()
    }

    /// Checks indices and values.
    pub fn validate(&self) -> Result<(), FeError> {
        if self.nodes.is_empty() {
            return Err(FeError::InvalidInput("FE model has no nodes".into()));
        }
        for (i, p) in self.nodes.iter().enumerate() {
            if p.iter().any(|x| !x.is_finite()) {
                return Err(FeError::InvalidInput(format!("node {i} has a non-finite coordinate")));
            }
        }
        for (i, e) in self.elements.iter().enumerate() {
            if e.n1 >= self.nodes.len() || e.n2 >= self.nodes.len() || e.n1 == e.n2 {
                return Err(FeError::InvalidInput(format!("element {i} has invalid nodes ({}, {})", e.n1, e.n2)));
            }
        }
        for (i, pm) in self.masses.iter().enumerate() {
            if pm.node >= self.nodes.len() {
                return Err(FeError::InvalidInput(format!("point mass {i} on missing node {}", pm.node)));
            }
            if !(pm.mass.is_finite() && pm.mass >= 0.0) || pm.offset.iter().chain(pm.inertia.iter().flatten()).any(|x| !x.is_finite()) {
                return Err(FeError::InvalidInput(format!("point mass {i} has an invalid mass, offset or inertia")));
            }
            let j = mat3(&pm.inertia);
            if (j - j.transpose()).amax() > 1e-9 * j.amax().max(1e-300) {
                return Err(FeError::InvalidInput(format!("point mass {i} inertia is not symmetric")));
            }
            if j.symmetric_eigenvalues().min() < -1e-9 * j.trace().abs() {
                return Err(FeError::InvalidInput(format!("point mass {i} inertia is not positive semi-definite")));
            }
        }
        Ok(())
    }

    /// Global stiffness `K` (N/m, N/rad, N m/m, N m/rad) and consistent mass `M` (kg, kg m, kg m^2).
    pub fn assemble(&self) -> Result<(DMatrix<f64>, DMatrix<f64>), FeError> {
        self.validate()?;
        let n = self.n_dof();
        let mut k = DMatrix::zeros(n, n);
        let mut m = DMatrix::zeros(n, n);
        for e in &self.elements {
            let p1 = self.node(e.n1)?;
            let p2 = self.node(e.n2)?;
            let (ke, me) = global_matrices(&p1, &p2, e.y_ref.map(Vector3::from), &e.section, &e.material, self.theory)?;
            let map = |a: usize| {
                if a < 6 {
                    6 * e.n1 + a
                } else {
                    6 * e.n2 + a - 6
                }
            };
            for a in 0..12 {
                for b in 0..12 {
                    k[(map(a), map(b))] += ke[(a, b)];
                    m[(map(a), map(b))] += me[(a, b)];
                }
            }
        }
        for pm in &self.masses {
            // rigid offset: u_mass = u_node + theta x d = u_node - skew(d) theta
            let d = Vector3::from(pm.offset);
            let sd = skew(&d);
            let j = mat3(&pm.inertia);
            let mm = pm.mass;
            let o = 6 * pm.node;
            // [E, -S]^T m [E, -S] + [0, E]^T J [0, E]
            let tt = Matrix3::identity() * mm;
            let tr = -sd * mm;
            let rr = sd.transpose() * sd * mm + j;
            for a in 0..3 {
                for b in 0..3 {
                    m[(o + a, o + b)] += tt[(a, b)];
                    m[(o + a, o + 3 + b)] += tr[(a, b)];
                    m[(o + 3 + b, o + a)] += tr[(a, b)];
                    m[(o + 3 + a, o + 3 + b)] += rr[(a, b)];
                }
            }
        }
        Ok((k, m))
    }

    /// Rigid-body modes about `origin` (model coordinates): n_dof x 6 matrix, columns
    /// translations x, y, z (unit, m) then rotations about x, y, z through `origin` (unit, rad):
    /// node translation `omega x (p - origin)`, node rotation `omega`.
    pub fn rigid_modes(&self, origin: &Vector3<f64>) -> DMatrix<f64> {
        let n = self.n_dof();
        let mut r = DMatrix::zeros(n, 6);
        for i in 0..self.nodes.len() {
            let s = Vector3::from(self.nodes[i]) - origin;
            let ms = -skew(&s); // u = omega x s = -skew(s) omega
            for a in 0..3 {
                r[(6 * i + a, a)] = 1.0;
                r[(6 * i + 3 + a, 3 + a)] = 1.0;
                for b in 0..3 {
                    r[(6 * i + a, 3 + b)] = ms[(a, b)];
                }
            }
        }
        r
    }

    /// Rigid-body mass properties from the consistent mass matrix: (mass kg, centre of mass m,
    /// inertia tensor about the centre of mass kg m^2, model axes).
    pub fn mass_properties(&self) -> Result<(f64, Vector3<f64>, Matrix3<f64>), FeError> {
        let (_, m) = self.assemble()?;
        Ok(mass_properties_of(self, &m))
    }
}

/// Mass, CoM and inertia about the CoM from an assembled mass matrix of `model`.
pub(crate) fn mass_properties_of(model: &FeModel, m: &DMatrix<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let r = model.rigid_modes(&Vector3::zeros());
    let mr = r.transpose() * m * &r;
    let mass = mr[(0, 0)];
    // M_tr = S_t^T M S_r = -skew(m c)
    let mtr = mr.fixed_view::<3, 3>(0, 3).into_owned();
    let mc = Vector3::new(mtr[(2, 1)] - mtr[(1, 2)], mtr[(0, 2)] - mtr[(2, 0)], mtr[(1, 0)] - mtr[(0, 1)]) * -0.5;
    let com = if mass > 0.0 { mc / mass } else { Vector3::zeros() };
    let i0 = mr.fixed_view::<3, 3>(3, 3).into_owned();
    let sc = skew(&com);
    let ic = i0 - sc.transpose() * sc * mass;
    (mass, com, 0.5 * (ic + ic.transpose()))
}

/// Which DOF of a node to fix: translations x, y, z then rotations x, y, z.
pub type DofMask = [bool; 6];

/// Boundary conditions: the list of (node, mask) to fix.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fixity {
    /// Fixed DOF per node.
    pub fixed: Vec<(usize, DofMask)>,
}

impl Fixity {
    /// Indices of the free DOF (ascending), for a model with `n_nodes` nodes.
    pub fn free_dofs(&self, n_nodes: usize) -> Result<Vec<usize>, FeError> {
        let mut fixed = vec![false; NODE_DOF * n_nodes];
        for (node, mask) in &self.fixed {
            if *node >= n_nodes {
                return Err(FeError::InvalidInput(format!("boundary condition on missing node {node}")));
            }
            for d in 0..6 {
                fixed[6 * node + d] |= mask[d];
            }
        }
        Ok((0..fixed.len()).filter(|&i| !fixed[i]).collect())
    }
}

/// Sub-matrix on the given rows and columns.
pub fn select(a: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::beam::tube_section;

    #[test]
    fn mass_properties_of_tube_with_offset_point_mass() {
        let mat = Material::steel();
        let s = tube_section(0.12, 0.008, mat.poisson()).unwrap();
        let l = 2.0;
        let mut m = FeModel::line(Vector3::zeros(), Vector3::new(0.0, 0.0, l), 4, s, mat, BeamTheory::EulerBernoulli).unwrap();
        m.masses.push(PointMass { node: 4, offset: [0.1, 0.0, 0.0], mass: 10.0, inertia: [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.5]] });
        let (mass, com, i) = m.mass_properties().unwrap();
        let mt = mat.density * s.area * l;
        assert!((mass - mt - 10.0).abs() < 1e-9 * mass);
        let c = (Vector3::new(0.0, 0.0, 1.0) * mt + Vector3::new(0.1, 0.0, l) * 10.0) / (mt + 10.0);
        assert!((com - c).norm() < 1e-12);
        // Izz: tube polar rho*Ip*L (EB keeps torsional inertia) + point mass 2.5 + 10*(0.1-cx)^2 + mt*cx^2
        let ip = mat.density * (s.iy + s.iz) * l;
        let izz = ip + 2.5 + 10.0 * (0.1 - c.x).powi(2) + mt * c.x * c.x;
        assert!((i[(2, 2)] - izz).abs() < 1e-9 * izz, "{} vs {}", i[(2, 2)], izz);
        // Ixx: line mass mt L^2/12 + mt (1-cz)^2 + 1.0 + 10 (L - cz)^2 (EB: no section rotary inertia)
        let ixx = mt * l * l / 12.0 + mt * (1.0 - c.z).powi(2) + 1.0 + 10.0 * (l - c.z).powi(2);
        assert!((i[(0, 0)] - ixx).abs() < 1e-9 * ixx, "{} vs {}", i[(0, 0)], ixx);
    }
}
