//! Mass tuning (vehicle.md section 9): make an FE model's total mass, centre of mass and inertia
//! tensor equal a rigid part's (vehicle.md section 2) by scaling the beam density by `alpha` and
//! adding one rigid point mass with rotary inertia.
//!
//! With second moments about the target CoM `c*` (`C = tr(J)/2 E - J` for an inertia `J` about a
//! body's own CoM, plus `m d d^T` for its offset `d`), the beams scaled by `alpha` contribute
//! `alpha m_t`, first moment `alpha h_t` and `alpha C_t`; fixed point masses already in the model
//! `m_f, h_f, C_f`. The added mass then has `m_L = m* - alpha m_t - m_f`, offset from `c*`
//! `d = -(alpha h_t + h_f) / m_L`, and own second moment `C_L = C* - alpha C_t - C_f - m_L d d^T`,
//! and inertia `J_L = tr(C_L) E - C_L`. `alpha` is feasible when `m_L > 0` and `J_L` is positive
//! semi-definite (needed for a positive definite FE mass matrix); `J_L` is moreover physically
//! realisable (triangle inequalities) iff `C_L` is positive semi-definite, which is reported, not
//! required: the auxiliary-strut target's `Izz = 10.5` sits exactly on the triangle limit (a flat
//! body in the plane of the two tubes), which tubes of finite wall thickness cannot match with a
//! realisable point mass. The set of feasible `alpha` is an interval `[0, alpha_max]` (`J_L` is
//! concave in alpha); `alpha_max` is found by bisection. The point mass is attached rigidly (with offset) to the node nearest to its
//! centre (or split over given nodes, see [`tune_mass`]), so it adds no DOF. When the beams' CoM
//! is at `c*` (main strut, spring rod) the point mass sits at `c*`.
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::assembly::{arr3, mass_properties_of, FeModel, PointMass};
use super::FeError;

/// Target rigid-body mass properties (model coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassTarget {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, model axes, kg m^2.
    pub inertia: Matrix3<f64>,
}

/// How the beam density scale `alpha` is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DensityScale {
    /// A given `alpha > 0` (1 = the material's density); error if infeasible.
    Fixed(f64),
    /// `alpha = f * alpha_max`, `0 < f < 1`. The default is `f = 0.5`: half of the largest
    /// density scale for which the remaining point mass stays a physical rigid body, which keeps
    /// both the beams' share and the point mass's inertia well away from their limits.
    FractionOfMax(f64),
}

impl Default for DensityScale {
    fn default() -> Self {
        DensityScale::FractionOfMax(0.5)
    }
}

/// What the tuning did.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneReport {
    /// Density scale applied to every beam element.
    pub alpha: f64,
    /// Largest feasible density scale.
    pub alpha_max: f64,
    /// The point masses added (last entries of the model's `masses`).
    pub point_masses: Vec<PointMass>,
    /// Mass of the beams after scaling, kg.
    pub beam_mass: f64,
    /// Smallest eigenvalue of each added point mass's second-moment tensor `tr(J_L)/2 E - J_L`, kg m^2:
    /// `>= 0` when its inertia is physically realisable (triangle inequalities), negative by how
    /// much it is not (e.g. a flat target body that tubes of finite wall thickness cannot match).
    pub point_mass_realisability: f64,
}

struct Moments {
    m: f64,
    h: Vector3<f64>,
    c: Matrix3<f64>,
}

fn moments(mass: f64, com: &Vector3<f64>, j: &Matrix3<f64>, about: &Vector3<f64>) -> Moments {
    let d = com - about;
    Moments { m: mass, h: d * mass, c: Matrix3::identity() * (0.5 * j.trace()) - j + d * d.transpose() * mass }
}

/// Mass `m_L`, offset `d` from the target CoM and own second moment of the added masses (about
/// their common centre, less the spread `m_L s_u` of a split over several nodes).
fn residual(alpha: f64, t: &Moments, f: &Moments, target: &Moments, s_u: &Matrix3<f64>) -> Option<(f64, Vector3<f64>, Matrix3<f64>)> {
    let ml = target.m - alpha * t.m - f.m;
    if !(ml > 0.0) {
        return None;
    }
    let d = -(t.h * alpha + f.h) / ml;
    let cl = target.c - t.c * alpha - f.c - d * d.transpose() * ml - s_u * ml;
    Some((ml, d, 0.5 * (cl + cl.transpose())))
}

/// Feasible: mass left and the point mass's inertia `J_L = tr(C_L) E - C_L` positive
/// semi-definite (what a positive definite FE mass matrix needs).
fn feasible(alpha: f64, t: &Moments, f: &Moments, target: &Moments, s_u: &Matrix3<f64>) -> bool {
    match residual(alpha, t, f, target, s_u) {
        Some((_, _, cl)) => {
            let jl = Matrix3::identity() * cl.trace() - cl;
            jl.symmetric_eigenvalues().min() >= -1e-12 * target.c.trace().abs()
        }
        None => false,
    }
}

/// Tunes `model` (beam elements plus any fixed point masses) to `target` and returns the tuned
/// model (densities scaled, the added point masses appended) and a report.
///
/// `attach`: empty -> one point mass on the node nearest to its centre; one node -> one point
/// mass on that node; `k >= 2` nodes (e.g. mirror-image nodes of two symmetric tubes) -> `k`
/// equal point masses `m_L / k`, centred at `x_L + (p_i - p_mean)` (all with the same offset
/// `x_L - p_mean` from their node), each with inertia `J(C_L - m_L S) / k` where `S` is the
/// nodes' spread `mean (p_i - p_mean)(p_i - p_mean)^T`: the group has exactly the mass, centre and
/// inertia of the single point mass. Errors name why the target cannot be met (e.g. the fixed
/// masses alone exceed the target mass or inertia, or a fixed `alpha` is too large).
pub fn tune_mass(model: &FeModel, target: &MassTarget, scale: DensityScale, attach: &[usize]) -> Result<(FeModel, TuneReport), FeError> {
    model.validate()?;
    let mut p_mean = Vector3::zeros();
    let mut s_u = Matrix3::zeros();
    for &n in attach {
        p_mean += model.node(n)? / attach.len() as f64;
    }
    for &n in attach {
        let q = model.node(n)? - p_mean;
        s_u += q * q.transpose() / attach.len() as f64;
    }
    if !(target.mass.is_finite() && target.mass > 0.0) || target.com.iter().any(|x| !x.is_finite()) {
        return Err(FeError::Tuning(format!("target mass {} must be > 0 and the CoM finite", target.mass)));
    }
    if target.inertia.iter().any(|x| !x.is_finite())
        || (target.inertia - target.inertia.transpose()).amax() > 1e-9 * target.inertia.amax()
        || !super::is_physical_inertia(&target.inertia, 0.0)
        || target.inertia.symmetric_eigenvalues().min() <= 0.0
    {
        return Err(FeError::Tuning("target inertia is not symmetric positive definite and physical".into()));
    }
    let c0 = target.com;
    let beams = FeModel { masses: vec![], ..model.clone() };
    let (_, mb) = beams.assemble()?;
    let (mt, ct, jt) = mass_properties_of(&beams, &mb);
    let fixed = FeModel { elements: vec![], ..model.clone() };
    let (_, mf_mat) = fixed.assemble()?;
    let (mf, cf, jf) = mass_properties_of(&fixed, &mf_mat);
    let t = moments(mt, &ct, &jt, &c0);
    let f = if mf > 0.0 { moments(mf, &cf, &jf, &c0) } else { Moments { m: 0.0, h: Vector3::zeros(), c: Matrix3::zeros() } };
    let tg = moments(target.mass, &c0, &target.inertia, &c0);
    if !feasible(0.0, &t, &f, &tg, &s_u) {
        return Err(FeError::Tuning("the fixed point masses alone exceed the target mass or inertia (no feasible density scale, even 0)".into()));
    }
    if !(mt > 0.0) {
        return Err(FeError::Tuning("the model has no beam mass to scale".into()));
    }
    // bisection for alpha_max in [0, alpha_mass)
    let alpha_mass = (target.mass - f.m) / t.m;
    let (mut lo, mut hi) = (0.0, alpha_mass);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if feasible(mid, &t, &f, &tg, &s_u) {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * alpha_mass {
            break;
        }
    }
    let alpha_max = lo;
    let alpha = match scale {
        DensityScale::Fixed(a) => {
            if !(a.is_finite() && a > 0.0) {
                return Err(FeError::Tuning(format!("density scale {a} must be > 0")));
            }
            if a * t.m + f.m >= target.mass {
                return Err(FeError::Tuning(format!(
                    "beams at density scale {a} weigh {:.4} kg, the target is {:.4} kg: the tubes alone exceed the target mass",
                    a * t.m + f.m,
                    target.mass
                )));
            }
            if !feasible(a, &t, &f, &tg, &s_u) {
                return Err(FeError::Tuning(format!("at density scale {a} the beams exceed the target inertia (largest feasible scale {alpha_max:.6})")));
            }
            a
        }
        DensityScale::FractionOfMax(fr) => {
            if !(fr.is_finite() && fr > 0.0 && fr < 1.0) {
                return Err(FeError::Tuning(format!("density fraction {fr} must be in (0, 1)")));
            }
            fr * alpha_max
        }
    };
    let (ml, d, cl) = residual(alpha, &t, &f, &tg, &s_u).ok_or_else(|| FeError::Tuning("no mass left for the point mass".into()))?;
    let pos = c0 + d;
    let nodes: Vec<usize> =
        if attach.is_empty() { vec![model.nearest_node(&pos).ok_or_else(|| FeError::Tuning("model has no nodes".into()))?] } else { attach.to_vec() };
    let k = nodes.len() as f64;
    let centre = if attach.is_empty() { model.node(nodes[0])? } else { p_mean };
    let off = pos - centre;
    let jl = (Matrix3::identity() * cl.trace() - cl) / k;
    let pms: Vec<PointMass> = nodes.iter().map(|&n| PointMass { node: n, offset: [off.x, off.y, off.z], mass: ml / k, inertia: arr3(&jl) }).collect();
    let mut out = model.clone();
    for e in &mut out.elements {
        e.material.density *= alpha;
    }
    out.masses.extend(pms.iter().cloned());
    let point_mass_realisability = cl.symmetric_eigenvalues().min() / k;
    Ok((out, TuneReport { alpha, alpha_max, point_masses: pms, beam_mass: alpha * mt, point_mass_realisability }))
}
