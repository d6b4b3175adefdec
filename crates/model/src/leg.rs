//! One leg, described once: its points, frames and parts at stroke 0 (vehicle.md section 3) and
//! its joints as declarative specifications (which bodies, which interface nodes, which role).
//! The lander's construction, the flexible parts' FE models, the vehicle's modal-file checks and
//! the tests all take the geometry from here.
//!
//! Frames: points are in the body frame B; leg `k` sits at azimuth `psi_k` about `z_B` with the
//! leg-plane unit vectors `rho_hat = (cos psi, sin psi, 0)` and `t_hat = z_B x rho_hat` (all hinge
//! axes are parallel to `t_hat`).
use touchdown_core::fmath;
use touchdown_core::math::{M3, V3};

use crate::vehicle::{FlexPart, Vehicle};

/// The leg's points, directions and parts at stroke 0, in B.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegLayout {
    /// Azimuth about `z_B`, rad.
    pub psi: f64,
    /// Radial leg-plane direction.
    pub rho_hat: V3,
    /// Tangential direction (the hinge axes).
    pub t_hat: V3,
    /// Auxiliary hinge axis midpoint.
    pub a: V3,
    /// The two auxiliary-strut joints, `a +- t_hat * aux_half_spacing`.
    pub a_plus: V3,
    pub a_minus: V3,
    /// Main-strut joint.
    pub b: V3,
    /// Spring-rod-to-footpad joint, the footpad sphere's centre.
    pub c: V3,
    /// Unit vector from B to C (the spring axis) and from A to C.
    pub u_bc: V3,
    pub u_ac: V3,
    /// The main strut's lower end P (`main_strut_length` from B along BC, where the cylinder
    /// guides the rod) and the spring rod's upper end Q (`spring_rod_length` from C along CB).
    pub p: V3,
    pub q: V3,
    /// Centres of mass of the parts, in [`FlexPart::ALL`] order (main strut, spring rod, aux).
    pub com: [V3; 3],
    /// Part frames (vehicle.md section 2: z along the part's axis, y along `t_hat`), same order.
    pub part_frame: [M3; 3],
}

/// Rotation whose columns are `(x_p, y_p, z_p)` with `z_p` along `axis` and `y_p` along `t`.
pub fn part_frame(axis: V3, t: V3) -> M3 {
    let z = axis.normalize();
    let y = t.normalize();
    let x = y.cross(&z);
    M3::from_columns(&[x, y, z])
}

impl LegLayout {
    /// Leg `k` (0..=3) of `veh`.
    ///
    /// # Panics
    /// If `k > 3` (an index error, like slice indexing).
    pub fn new(veh: &Vehicle, k: usize) -> LegLayout {
        let psi = veh.geometry.azimuths_deg[k].to_radians();
        Self::at_azimuth(veh, psi, V3::new(-fmath::sin(psi), fmath::cos(psi), 0.0))
    }

    /// The leg at azimuth 0 (`rho_hat = x_B`, `t_hat = y_B`): the frame the parts' modal data are
    /// expressed in (the lander rotates them about `z_B` to each leg's azimuth).
    pub fn modal_frame(veh: &Vehicle) -> LegLayout {
        Self::at_azimuth(veh, 0.0, V3::y())
    }

    fn at_azimuth(veh: &Vehicle, psi: f64, t_hat: V3) -> LegLayout {
        let g = &veh.geometry;
        let rho_hat = V3::new(fmath::cos(psi), fmath::sin(psi), 0.0);
        let at = |p: [f64; 3]| {
            let t = V3::new(-fmath::sin(psi), fmath::cos(psi), 0.0);
            rho_hat * p[0] + t * p[1] + V3::z() * p[2]
        };
        let (a, b, c) = (at(g.a), at(g.b), at(g.c));
        let u_bc = (c - b).normalize();
        let u_ac = (c - a).normalize();
        let l = &veh.legs;
        let com = [b + u_bc * l.main_strut.com_distance, c - u_bc * l.spring_rod.com_distance, a + u_ac * l.aux.com_distance];
        LegLayout {
            psi,
            rho_hat,
            t_hat,
            a,
            a_plus: a + t_hat * g.aux_half_spacing,
            a_minus: a - t_hat * g.aux_half_spacing,
            b,
            c,
            u_bc,
            u_ac,
            p: b + u_bc * g.main_strut_length,
            q: c - u_bc * g.spring_rod_length,
            com,
            part_frame: [part_frame(u_bc, t_hat), part_frame(-u_bc, t_hat), part_frame(u_ac, t_hat)],
        }
    }

    /// The interface points of a part, in the order of [`FlexPart::interface_names`]: main strut
    /// `[B, P]`, spring rod `[C, Q]`, auxiliary struts `[A+, A-, C]`.
    pub fn interface(&self, part: FlexPart) -> Vec<V3> {
        match part {
            FlexPart::MainStrut => vec![self.b, self.p],
            FlexPart::SpringRod => vec![self.c, self.q],
            FlexPart::AuxStruts => vec![self.a_plus, self.a_minus, self.c],
        }
    }

    /// Centre of mass of a part.
    pub fn com_of(&self, part: FlexPart) -> V3 {
        self.com[part.index()]
    }

    /// Part frame of a part.
    pub fn frame_of(&self, part: FlexPart) -> M3 {
        self.part_frame[part.index()]
    }
}

/// Where a joint sits on one of its two bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Attach {
    /// The cabin (always rigid).
    Cabin,
    /// A leg part, at its interface node `node` (an index into [`LegLayout::interface`]; the
    /// joint's frame moves with that node when the part is flexible).
    Part { part: FlexPart, node: usize },
}

impl Attach {
    /// Body index in the lander: 0 for the cabin, `1 + 3 k + part` for leg `k`'s parts.
    pub fn body(self, k: usize) -> usize {
        match self {
            Attach::Cabin => 0,
            Attach::Part { part, .. } => 1 + 3 * k + part.index(),
        }
    }
    /// The (part, interface node) of a flexible attachment; `None` on the cabin.
    pub fn node(self) -> Option<(FlexPart, usize)> {
        match self {
            Attach::Cabin => None,
            Attach::Part { part, node } => Some((part, node)),
        }
    }
}

/// What a joint is in the leg (its reactions are reported by role: interface.md's
/// `mainJointForce`, `auxJointForce`, `footJointForce`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointRole {
    /// Cabin to auxiliary struts (A+, A-, or A in the reduced set).
    Aux,
    /// Cabin to main strut (B).
    Main,
    /// Main strut to spring rod (the spring stroke).
    Cylinder,
    /// Spring rod to footpad (C).
    Foot,
}

/// The kind and geometry of a joint (points in B at stroke 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Revolute at `at` about `axis`.
    Revolute { at: V3, axis: V3 },
    /// Cylindrical along `axis`: point `line` of body i's line, point `q` of body j.
    Cylindrical { line: V3, q: V3, axis: V3 },
    /// The cylindrical joint reduced to its two in-plane equations (`normal`: the plane's normal).
    PlanarCylindrical { line: V3, q: V3, axis: V3, normal: V3 },
}

/// One joint of a leg, declaratively: its name (`leg[k].<name>`), role, geometry and the two
/// attachments (body i, body j).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpec {
    pub name: &'static str,
    pub role: JointRole,
    pub kind: JointKind,
    pub i: Attach,
    pub j: Attach,
}

/// Which joint set models each leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topology {
    /// The paper's joints: revolutes at A+, A-, B, C and a cylindrical joint (7 dependent rows per leg).
    Redundant,
    /// Hand-reduced: one revolute at A, revolutes at B and C, and the cylindrical joint reduced to its
    /// two in-plane equations (17 independent rows per leg, no redundancy).
    Reduced,
}

/// The joints of a leg in `topology`. With flexible parts the cylinder's line runs through the
/// main strut's lower node P (where the cylinder guides the rod); rigid, the same line through B
/// (kept for the N = 0 identity with the rigid model).
pub fn joint_specs(lay: &LegLayout, topology: Topology, flexible: bool) -> Vec<JointSpec> {
    use FlexPart::{AuxStruts as Aux, MainStrut as Main, SpringRod as Rod};
    let part = |part, node| Attach::Part { part, node };
    let t = lay.t_hat;
    let u = lay.u_bc;
    match topology {
        Topology::Redundant => vec![
            JointSpec { name: "A+", role: JointRole::Aux, kind: JointKind::Revolute { at: lay.a_plus, axis: t }, i: Attach::Cabin, j: part(Aux, 0) },
            JointSpec { name: "A-", role: JointRole::Aux, kind: JointKind::Revolute { at: lay.a_minus, axis: t }, i: Attach::Cabin, j: part(Aux, 1) },
            JointSpec { name: "B", role: JointRole::Main, kind: JointKind::Revolute { at: lay.b, axis: t }, i: Attach::Cabin, j: part(Main, 0) },
            JointSpec {
                name: "cyl",
                role: JointRole::Cylinder,
                kind: JointKind::Cylindrical { line: if flexible { lay.p } else { lay.b }, q: lay.q, axis: u },
                i: part(Main, 1),
                j: part(Rod, 1),
            },
            JointSpec { name: "C", role: JointRole::Foot, kind: JointKind::Revolute { at: lay.c, axis: t }, i: part(Rod, 0), j: part(Aux, 2) },
        ],
        // (Rigid only: the reduced set's A is not an FE interface node.)
        Topology::Reduced => vec![
            JointSpec { name: "A", role: JointRole::Aux, kind: JointKind::Revolute { at: lay.a, axis: t }, i: Attach::Cabin, j: part(Aux, 0) },
            JointSpec { name: "B", role: JointRole::Main, kind: JointKind::Revolute { at: lay.b, axis: t }, i: Attach::Cabin, j: part(Main, 0) },
            JointSpec {
                name: "cyl",
                role: JointRole::Cylinder,
                kind: JointKind::PlanarCylindrical { line: lay.b, q: lay.q, axis: u, normal: t },
                i: part(Main, 1),
                j: part(Rod, 1),
            },
            JointSpec { name: "C", role: JointRole::Foot, kind: JointKind::Revolute { at: lay.c, axis: t }, i: part(Rod, 0), j: part(Aux, 2) },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn points_in_body_frame() {
        let v = Vehicle::reference();
        let e = 1e-12;
        let l = |k| LegLayout::new(&v, k);
        assert_relative_eq!(l(0).c, V3::new(3.4, 0.0, -1.0), epsilon = e);
        assert_relative_eq!(l(1).c, V3::new(0.0, 3.4, -1.0), epsilon = e);
        assert_relative_eq!(l(2).b, V3::new(-1.5, 0.0, 1.8), epsilon = e);
        assert_relative_eq!(l(3).a, V3::new(0.0, -1.5, 0.3), epsilon = e);
        // t = z_B x rho_hat: for leg 1 that is +y_B, for leg 2 it is -x_B.
        assert_relative_eq!(l(0).a_plus, V3::new(1.5, 0.4, 0.3), epsilon = e);
        assert_relative_eq!(l(0).a_minus, V3::new(1.5, -0.4, 0.3), epsilon = e);
        assert_relative_eq!(l(1).a_plus, V3::new(-0.4, 1.5, 0.3), epsilon = e);
        // The lowest footpad point is 1.20 m below the cabin bottom (vehicle.md section 3).
        assert_relative_eq!(l(0).c.z - v.contact.radius, -1.2, epsilon = e);
        // |AC| = 2.3022 m, |BC| = 3.3838 m at stroke 0; P 2.00 m from B, Q 1.60 m from C.
        assert_relative_eq!((l(0).c - l(0).a).norm(), 2.3022, epsilon = 5e-5);
        assert_relative_eq!((l(0).c - l(0).b).norm(), 3.3838, epsilon = 5e-5);
        assert_relative_eq!((l(2).p - l(2).b).norm(), 2.0, epsilon = e);
        assert_relative_eq!((l(2).q - l(2).c).norm(), 1.6, epsilon = e);
    }

    #[test]
    fn legs_are_the_modal_frame_turned_about_z() {
        let v = Vehicle::reference();
        let m = LegLayout::modal_frame(&v);
        for k in 0..4 {
            let l = LegLayout::new(&v, k);
            let r = touchdown_core::math::rot_z(l.psi);
            for (x, y) in [(m.a_plus, l.a_plus), (m.b, l.b), (m.c, l.c), (m.p, l.p), (m.q, l.q), (m.com[2], l.com[2])] {
                assert_relative_eq!(r * x, y, epsilon = 1e-12);
            }
            for i in 0..3 {
                assert_relative_eq!(r * m.part_frame[i], l.part_frame[i], epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn part_frames_follow_section_2() {
        let v = Vehicle::reference();
        let l = LegLayout::new(&v, 1);
        for (i, axis) in [l.u_bc, -l.u_bc, l.u_ac].into_iter().enumerate() {
            let f = l.part_frame[i];
            assert_relative_eq!(f.column(2).into_owned(), axis, epsilon = 1e-12);
            assert_relative_eq!(f.column(1).into_owned(), l.t_hat, epsilon = 1e-12);
            assert_relative_eq!(f.determinant(), 1.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn joint_specs_attach_to_the_interface_nodes_they_sit_on() {
        let v = Vehicle::reference();
        let l = LegLayout::new(&v, 2);
        for spec in joint_specs(&l, Topology::Redundant, true) {
            let at = match spec.kind {
                JointKind::Revolute { at, .. } => at,
                JointKind::Cylindrical { line, .. } | JointKind::PlanarCylindrical { line, .. } => line,
            };
            // Body i's node is the joint's point; for the cylinder body j's node is Q.
            if let Some((part, node)) = spec.i.node() {
                assert_relative_eq!(l.interface(part)[node], at, epsilon = 1e-12);
            }
            let pj = match spec.kind {
                JointKind::Cylindrical { q, .. } => q,
                _ => at,
            };
            let (part, node) = spec.j.node().expect("every joint's body j is a leg part");
            assert_relative_eq!(l.interface(part)[node], pj, epsilon = 1e-12);
        }
        let roles: Vec<_> = joint_specs(&l, Topology::Redundant, false).iter().map(|s| s.role).collect();
        assert_eq!(roles, [JointRole::Aux, JointRole::Aux, JointRole::Main, JointRole::Cylinder, JointRole::Foot]);
    }
}
