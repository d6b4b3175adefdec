//! The rigid lander (13 bodies, 10 degrees of freedom) assembled from a [`Vehicle`]: bodies in
//! reference-point coordinates, the leg joints with their redundant constraints, and the force
//! elements (gravity, hydro-pneumatic spring with end stops, IMPACT contact with regularised
//! Coulomb friction against a moving deck, thrust aftereffect, wind). It implements
//! [`DaeModel`] for the generalized-alpha integrator and keeps the energy ledger.
//!
//! Invariants:
//! - body 0 is the cabin; leg `k` owns bodies `1 + 3k` (main strut), `2 + 3k` (spring rod),
//!   `3 + 3k` (auxiliary struts + footpad); each body's reference point is its centre of mass and
//!   its frame is parallel to B in the reference configuration (upright, stroke 0);
//! - the full constraint rows are stored leg by leg; the integrator sees only the independent
//!   rows (`active`), found once by a rank-revealing QR at the reference configuration; the
//!   dependent rows are implied (constant rank: all hinge axes of a leg stay parallel);
//! - the Newton matrix is block-arrow: a leg couples only to itself and to the cabin.
use crate::core::body::{BodyKin, FlexInertia, ModalCoords, ModalVec, RigidInertia, MAX_MODES};
use crate::core::fe::{self, BeamTheory, BodyFrame, DensityScale, Material, MassTarget, ModalBody, Reduction, Tube};
use crate::core::forces::{friction_force, impact, ContactParams, FrictionParams, ThrustProfile, WindParams};
use crate::core::integrator::{DaeModel, StepState};
use crate::core::joint::{FlexRowEval, Joint, Row, RowEval, RowModes, RIGID_SLOT};
use crate::core::linalg::{independent_rows, DenseLu, MinNormProjector};
use crate::core::math::{cardan_a, cardan_from_matrix, rot_x, rot_y, rot_z, M3, V3};
use crate::core::spline::Akima;
use crate::model::vehicle::Vehicle;
use nalgebra::{Matrix3x6, Matrix6, Vector6};

/// Number of legs.
pub const LEGS: usize = 4;
/// Bodies: cabin + 3 per leg.
pub const BODIES: usize = 1 + 3 * LEGS;

/// Which joint set models each leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topology {
    /// The paper's joints: revolutes at A+, A-, B, C and a cylindrical joint (7 dependent rows per leg).
    Redundant,
    /// Hand-reduced: one revolute at A, revolutes at B and C, and the cylindrical joint reduced to its
    /// two in-plane equations (17 independent rows per leg, no redundancy).
    Reduced,
}

/// Thrust mode (interface.md `thrust.mode`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustState {
    pub mode: i32,
    /// T0 of mode 1, N.
    pub t0: f64,
    /// Commanded thrust (mode 2 before cut-off), N.
    pub command: f64,
    /// Cut-off time and the thrust at that instant (mode 2), once the cut-off has risen.
    pub cutoff: Option<(f64, f64)>,
}

impl ThrustState {
    /// Thrust acting at time `t`, N.
    pub fn thrust(&self, profile: &ThrustProfile, t: f64) -> f64 {
        match self.mode {
            1 => self.t0 * profile.f(t),
            2 => match self.cutoff {
                Some((tc, tv)) => tv * profile.f(t - tc),
                None => self.command,
            },
            _ => 0.0,
        }
    }
}

/// The deck: pose at `t_ref` and its twist (first-order motion within a communication step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deck {
    pub t_ref: f64,
    pub pos: V3,
    pub rot: M3,
    pub vel: V3,
    pub omega: V3,
}

impl Default for Deck {
    fn default() -> Self {
        Deck { t_ref: 0.0, pos: V3::zeros(), rot: M3::identity(), vel: V3::zeros(), omega: V3::zeros() }
    }
}

impl Deck {
    /// From interface.md inputs: position, (roll, pitch, yaw), velocity, angular velocity.
    pub fn from_inputs(t_ref: f64, pos: [f64; 3], rpy: [f64; 3], vel: [f64; 3], omega: [f64; 3]) -> Deck {
        Deck {
            t_ref,
            pos: V3::from(pos),
            rot: rot_x(rpy[0]) * rot_y(rpy[1]) * rot_z(rpy[2]),
            vel: V3::from(vel),
            omega: V3::from(omega),
        }
    }
    /// Origin and unit normal at time `t`.
    #[inline]
    pub fn plane(&self, t: f64) -> (V3, V3) {
        let dt = t - self.t_ref;
        let o = self.pos + self.vel * dt;
        let n0 = self.rot * V3::z();
        let w = self.omega.norm();
        let n = if w * dt.abs() > 0.0 {
            // Rodrigues rotation of the normal by angle w dt about omega.
            let k = self.omega / w;
            let (s, c) = (w * dt).sin_cos();
            n0 * c + k.cross(&n0) * s + k * k.dot(&n0) * (1.0 - c)
        } else {
            n0
        };
        (o, n)
    }
    /// The deck as it has moved on to time `t` (pose advanced with the twist), anchored at `t`.
    pub fn moved_to(&self, t: f64) -> Deck {
        let dt = t - self.t_ref;
        let w = self.omega.norm();
        let rot = if w * dt.abs() > 0.0 {
            // Rodrigues rotation by angle w dt about omega (as `plane` turns the normal).
            let k = self.omega / w;
            let (s, c) = (w * dt).sin_cos();
            let kx = M3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
            (M3::identity() * c + kx * s + k * k.transpose() * (1.0 - c)) * self.rot
        } else {
            self.rot
        };
        Deck { t_ref: t, pos: self.pos + self.vel * dt, rot, vel: self.vel, omega: self.omega }
    }
    /// Velocity of the deck point at global position `x` at time `t`.
    #[inline]
    pub fn point_velocity(&self, t: f64, x: &V3) -> V3 {
        let (o, _) = self.plane(t);
        self.vel + self.omega.cross(&(x - o))
    }
}

/// Spring of one leg, evaluated.
#[derive(Clone, Copy, Debug)]
pub struct SpringEval {
    pub s: f64,
    pub sdot: f64,
    /// Total force pushing B and C apart, N.
    pub force: f64,
    pub df_ds: f64,
    pub df_dsdot: f64,
    /// Elastic energy (gas spring integral + stops), J.
    pub stored: f64,
    /// Gradient of `g = (Q - P) . u` w.r.t. main-strut then spring-rod coordinates.
    pub grad: [f64; 12],
    /// Gradient of `g` w.r.t. the main strut's modal coordinates (flexible; first N used).
    pub gm: [f64; MAX_MODES],
    /// Gradient of `g` w.r.t. the spring rod's modal coordinates.
    pub gr: [f64; MAX_MODES],
}

/// Contact of one footpad, evaluated.
#[derive(Clone, Copy, Debug)]
pub struct ContactEval {
    pub delta: f64,
    pub delta_dot: f64,
    pub fn_: f64,
    pub dfn_dd: f64,
    pub dfn_ddot: f64,
    pub ft: V3,
    pub dft_dvt: M3,
    pub dft_dfn: V3,
    pub n: V3,
    /// Total contact force on the footpad (normal + friction), N.
    pub force: V3,
    pub stored: f64,
    /// Velocity of the footpad's contact point relative to the deck, and of the deck point.
    pub v_rel: V3,
    pub v_deck: V3,
    /// Jacobians of the sphere centre and of the contact material point (3x6, footpad coordinates).
    pub jc: Matrix3x6<f64>,
    pub jp: Matrix3x6<f64>,
    pub centre: V3,
    /// Contact point (sphere's lowest point w.r.t. the deck).
    pub point: V3,
    /// Modal columns of both Jacobians (global, first `nm` used): `A Phi_C`, m per unit modal
    /// coordinate.
    pub jm: [V3; MAX_MODES],
    /// Number of modal columns (0: rigid footpad body).
    pub nm: usize,
}

/// Per-leg definitions.
#[derive(Clone, Debug)]
pub struct LegDef {
    pub bodies: [usize; 3],
    /// Spring: P on the main strut, Q on the spring rod, axis u on the main strut (body frames).
    pub p_main: V3,
    pub q_rod: V3,
    pub u_main: V3,
    pub g_ref: f64,
    /// Sphere centre in the footpad body's frame.
    pub c_aux: V3,
    /// Indices into `Lander::joints`: for reporting [main (B), aux (A+, A- or A), foot (C)].
    pub joint_b: usize,
    pub joint_aux: Vec<usize>,
    pub joint_c: usize,
    /// Full rows of this leg: `full_rows[row_range]`.
    pub row_range: std::ops::Range<usize>,
    pub n_dependent: usize,
    /// Modal-vector slots (indices into `Lander::mvec`, `RIGID_SLOT` if rigid): spring point P and
    /// axis u on the main strut's lower node, Q on the spring rod's upper node, sphere centre C.
    pub p_slot: u16,
    /// Slot of the spring axis u at P.
    pub u_slot: u16,
    /// Slot of the spring rod's node Q.
    pub q_slot: u16,
    /// Slot of the footpad sphere centre (aux node C).
    pub c_slot: u16,
    /// Start columns of [cabin, main, rod, aux] in the leg's Jacobian block, and its width.
    pub cols: [usize; 4],
    pub ncols: usize,
}

/// One scalar row of the full (redundant) constraint set.
#[derive(Clone, Copy, Debug)]
pub struct FullRow {
    pub joint: usize,
    pub bi: usize,
    pub bj: usize,
    pub row: Row,
    pub leg: usize,
    /// Deforming vectors of the row (flexible bodies).
    pub modes: RowModes,
}

/// Ledger inputs at one state (see `Lander::ledger_terms`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct LedgerTerms {
    /// Kinetic plus gravitational potential energy of the bodies.
    mech: f64,
    stored: f64,
    p_absorbed: f64,
    p_ext: f64,
    fns: [f64; LEGS],
    strokes: [f64; LEGS],
}

/// The ledger terms of the last accepted step's end state (a memo, not state: it is used only
/// when the next step starts from exactly that state).
#[derive(Clone, Debug, Default)]
struct LedgerMemo {
    valid: bool,
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    terms: LedgerTerms,
}

/// Accumulated quantities (part of the state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ledger {
    pub impulse: [f64; LEGS],
    pub dissipated: f64,
    pub work: f64,
    pub bottomed: [bool; LEGS],
    pub tipped: bool,
    pub initial_total: f64,
    /// Energy that the step error test relates the ledger's per-step residual to, J:
    /// `max(KE0, m_total (1 m/s)^2 / 2)` (the floor set at construction, KE0 by
    /// `Lander::initial_state`).
    pub energy_scale: f64,
    /// Running maximum of the main strut's lower-node deflection `|Phi_P a|` per leg, m.
    pub peak_deflection: [f64; LEGS],
    /// Contact impulse per leg since the caller last reset it, N s (the `Simulation` resets it at
    /// each `advance_to`: the mean force over a communication step, exact even for a sliver of
    /// 1e-15 s, where a difference of the running `impulse` would be lost to round-off).
    pub window_impulse: [f64; LEGS],
}

/// A step's energy residual may reach `STEP_ENERGY_FACTOR * tol * energy_scale` (measured
/// choice: with 3 the ledger closes within 5e-4 of KE0 in every case at 1e-6, at 80 % of the
/// cost of a factor 1 for the 5-mode model; docs/flexible-bodies.md, "Step size and accuracy").
const STEP_ENERGY_FACTOR: f64 = 3.0;

/// The lander model.
#[derive(Clone, Debug)]
pub struct Lander {
    pub gravity: f64,
    pub inertia: Vec<RigidInertia>,
    pub joints: Vec<Joint>,
    pub full_rows: Vec<FullRow>,
    /// Independent rows (indices into `full_rows`), in leg order: the integrator's constraints.
    pub active: Vec<usize>,
    /// Rows independent in the rigid coordinates (17 per leg; = `active` when rigid).
    pub rigid_active: Vec<usize>,
    pub legs: Vec<LegDef>,
    pub stiffness: Akima,
    pub damping: Akima,
    pub s_max: f64,
    pub ext_stop: (f64, f64),
    pub bot_stop: (f64, f64),
    pub contact: ContactParams,
    pub friction: FrictionParams,
    pub profile: ThrustProfile,
    pub wind: WindParams,
    /// Cabin points relative to its CoM (body frame): thrust point (bottom centre), wind point.
    pub thrust_point: V3,
    pub wind_point: V3,
    pub topology: Topology,
    // Environment (set per step by the simulation; part of the state).
    pub deck: Deck,
    pub thrust: ThrustState,
    pub wind_enable: bool,
    pub wind_force: V3,
    pub ledger: Ledger,
    /// Deformation modes per flexible body (0: the rigid model).
    pub modes: usize,
    /// Coordinate offsets: body `b` owns `q[off[b]..off[b + 1]]` (`[r, theta, a]`).
    pub off: Vec<usize>,
    /// Flexible-body data per body (`None`: rigid).
    pub flex: Vec<Option<FlexInertia>>,
    /// Modal vectors of the joint/force points (rows' and legs' slots index into it).
    pub mvec: Vec<ModalVec>,
    /// Modal data of the three flexible parts (leg 1 frame), when flexible: main, rod, aux.
    pub modal_parts: Vec<ModalBody>,
    // Workspaces.
    kin: Vec<BodyKin>,
    /// The `(q, v)` that `kin` and `mc` were computed from (bit patterns), so that repeated
    /// updates at the same state (Newton's constraint check, the step and energy tests, events,
    /// the ledger) skip the recomputation.
    kin_at: (Vec<u64>, Vec<u64>),
    mc: Vec<ModalCoords>,
    mbuf: Vec<f64>,
    projectors: Vec<MinNormProjector>,
    jleg: Vec<f64>,
    lam_leg: Vec<f64>,
    ledger_memo: LedgerMemo,
    /// The ledger terms of the last trial state the step error test evaluated.
    trial_memo: LedgerMemo,
}

/// Body-frame/part-frame helper: rotation whose columns are (x_p, y_p, z_p) with z along `axis`
/// and y along `t`.
fn part_frame(axis: V3, t: V3) -> M3 {
    let z = axis.normalize();
    let y = t.normalize();
    let x = y.cross(&z);
    M3::from_columns(&[x, y, z])
}

/// Leg-plane point (rho, t, z) of leg with azimuth `psi` in the body frame B.
fn leg_point(p: [f64; 3], psi: f64) -> V3 {
    let rho = V3::new(psi.cos(), psi.sin(), 0.0);
    let t = V3::new(-psi.sin(), psi.cos(), 0.0);
    rho * p[0] + t * p[1] + V3::z() * p[2]
}

/// The three flexible parts of a leg (vehicle.md section 9) in leg 1's frame (azimuth 0, B axes:
/// rho along x, t along y): FE models (Timoshenko; main strut 20, spring rod 16, each auxiliary
/// tube 20 elements), mass-tuned to section 2 (default density fraction), reduced by
/// Craig-Bampton with interface nodes [B, lower end], [C, upper end], [A+, A-, C] to
/// [`MAX_MODES`] modes each, of which the first `modes` are kept ([`ModalBody::truncated`]);
/// body frames at the parts' centres of mass, parallel to B.
///
/// A part whose `[flex.<part>]` names a `modal_file` takes that file's data instead (checked
/// against the vehicle and reordered by [`Vehicle::file_modal_part`], its first `modes` modes;
/// its `c_modal` as given, `flex.damping_ratio` does not apply); error when the file has fewer
/// than `modes` modes.
pub fn flexible_parts(veh: &Vehicle, modes: usize) -> Result<Vec<ModalBody>, String> {
    let g = &veh.geometry;
    let t = V3::y();
    let (a, b, c) = (leg_point(g.a, 0.0), leg_point(g.b, 0.0), leg_point(g.c, 0.0));
    let ap = a + t * g.aux_half_spacing;
    let am = a - t * g.aux_half_spacing;
    let u = (c - b).normalize();
    let uac = (c - a).normalize();
    let tube = |ts: &crate::model::vehicle::TubeSection| Tube {
        outer_diameter: ts.outer_diameter,
        wall: ts.wall,
        material: Material { youngs: ts.youngs_modulus, shear: ts.shear_modulus, density: ts.density },
    };
    let target = |pm: &crate::model::vehicle::PartMass, com: V3, frame: M3| MassTarget {
        mass: pm.mass,
        com,
        inertia: frame * M3::from_diagonal(&V3::from(pm.inertia)) * frame.transpose(),
    };
    let th = BeamTheory::Timoshenko;
    let err = |what: &'static str| move |e: fe::FeError| format!("{what}: {e}");
    let (main, _) = fe::tube_strut(b, b + u * g.main_strut_length, 20, &tube(&veh.flex.main_strut), th).map_err(err("flex.main_strut"))?;
    let (rod, _) = fe::tube_strut(c, c - u * g.spring_rod_length, 16, &tube(&veh.flex.spring_rod), th).map_err(err("flex.spring_rod"))?;
    let (aux, an) = fe::aux_frame(ap, am, c, 20, &tube(&veh.flex.aux_strut), th).map_err(err("flex.aux_strut"))?;
    let com_m = b + u * veh.legs.main_strut.com_distance;
    let com_r = c - u * veh.legs.spring_rod.com_distance;
    let com_a = a + uac * veh.legs.aux.com_distance;
    let pair = an.mirror_pair_nearest(&aux, &com_a).map_err(err("flex.aux_strut"))?;
    let specs = [
        ("main strut", main, target(&veh.legs.main_strut, com_m, part_frame(u, t)), vec![0, 20], vec![]),
        ("spring rod", rod, target(&veh.legs.spring_rod, com_r, part_frame(-u, t)), vec![0, 16], vec![]),
        ("auxiliary struts", aux, target(&veh.legs.aux, com_a, part_frame(uac, t)), vec![an.a_plus, an.a_minus, an.c], pair.to_vec()),
    ];
    let mut out = Vec::new();
    for (part, (name, model, tg, iface, attach)) in crate::model::vehicle::FlexPart::ALL.into_iter().zip(specs) {
        if let Some(body) = veh.file_modal_part(part).map_err(|e| e.to_string())? {
            let have = body.n_modes();
            if modes > have {
                let file = veh.tube(part).modal_file.as_ref().map_or_else(|| "modal data".into(), |f| f.display().to_string());
                return Err(format!("flex.{}.modal_file: {file}: modes = {modes}, but the file has only {have} modes (use modes <= {have}, or a file with more modes)", part.key()));
            }
            out.push(body.truncated(modes).map_err(|e| format!("{name}: {e}"))?);
            continue;
        }
        let frame = BodyFrame { origin: tg.com, axes: M3::identity() };
        // Always the MAX_MODES-mode reduction, truncated: the products that clean and
        // canonicalise the mode shapes and form the invariants round differently for different
        // column counts (1e-16 relative), so reducing to `modes` directly would not be bitwise
        // the first `modes` modes of a MAX_MODES-mode modal file (tests/modal_file.rs).
        let (body, _, _) = fe::tuned_modal_body(&model, &tg, DensityScale::default(), &attach, &frame, &iface, Reduction::default(), MAX_MODES.max(modes), veh.flex.damping_ratio)
            .map_err(|e| format!("{name}: {e}"))?;
        out.push(body.truncated(modes).map_err(|e| format!("{name}: {e}"))?);
    }
    Ok(out)
}

/// Floating-frame inertia of a modal body whose data are rotated by `rot` into the lander's body
/// frame (B axes of the leg). `I9_jk` is symmetrised to `I9_kj = I9_jk^T` (rounding only).
pub fn flex_inertia(p: &ModalBody, rot: &M3) -> FlexInertia {
    let inv = &p.inv;
    let n = p.n_modes();
    let col = |m: &nalgebra::DMatrix<f64>, j: usize| rot * V3::new(m[(0, j)], m[(1, j)], m[(2, j)]);
    let rr = |m: &M3| rot * m * rot.transpose();
    let mut i9 = vec![M3::zeros(); n * n];
    for j in 0..n {
        for k in 0..n {
            i9[j * n + k] = rr(&((inv.i9[j][k] + inv.i9[k][j].transpose()) * 0.5));
        }
    }
    let rigid = RigidInertia { mass: inv.i1, first_moment: rot * inv.i2, inertia: rr(&((inv.i7 + inv.i7.transpose()) * 0.5)) };
    FlexInertia {
        rigid,
        n,
        i3: (0..n).map(|j| col(&inv.i3, j)).collect(),
        i4: (0..n).map(|j| col(&inv.i4, j)).collect(),
        i5: (0..n * n).map(|jk| col(&inv.i5[jk / n], jk % n)).collect(),
        i6: (0..n * n).map(|jk| 0.5 * (inv.i6[(jk / n, jk % n)] + inv.i6[(jk % n, jk / n)])).collect(),
        i8: (0..n).map(|j| rr(&inv.i8[j])).collect(),
        i9,
        k: p.k_modal.iter().copied().collect(),
        c: p.c_modal.iter().copied().collect(),
    }
}

impl Lander {

    /// Build the rigid model from a vehicle. Returns the model and the reference configuration
    /// `q_ref` (B frame, cabin CoM at its B-frame position, all orientations zero, stroke 0).
    pub fn new(veh: &Vehicle, topology: Topology) -> Result<(Lander, Vec<f64>), String> {
        Self::with_modes(veh, topology, 0)
    }

    /// Build with `modes` deformation modes per flexible body (main strut, spring rod, auxiliary
    /// struts + footpad of every leg; vehicle.md section 9); `modes = 0` is exactly [`Lander::new`].
    /// Flexible bodies need the paper's (redundant) joint set: their joints sit on FE nodes.
    pub fn with_modes(veh: &Vehicle, topology: Topology, modes: usize) -> Result<(Lander, Vec<f64>), String> {
        if modes > MAX_MODES {
            return Err(format!("modes = {modes}: at most {MAX_MODES} modes per flexible body"));
        }
        if modes > 0 && topology != Topology::Redundant {
            return Err("flexible bodies (modes > 0) need the paper's joint topology (Redundant): their joints sit on the FE interface nodes A+, A-, B, C".into());
        }
        let parts = if modes > 0 { flexible_parts(veh, modes)? } else { Vec::new() };
        let g = &veh.geometry;
        let cab_com = V3::from(veh.cabin.com);
        let mut inertia = vec![RigidInertia::from_com(veh.cabin.mass, V3::zeros(), M3::from_diagonal(&V3::from(veh.cabin.inertia)))];
        let mut flex: Vec<Option<FlexInertia>> = vec![None];
        let mut off = vec![0usize; BODIES + 1];
        for b in 0..BODIES {
            let nb = if b == 0 { 6 } else { 6 + modes };
            off[b + 1] = off[b] + nb;
        }
        let mut q_ref = vec![0.0; off[BODIES]];
        q_ref[..3].copy_from_slice(cab_com.as_slice());
        let mut joints = Vec::new();
        let mut full_rows = Vec::new();
        let mut legs = Vec::new();
        let mut mvec: Vec<ModalVec> = Vec::new();
        let part = |pm: &crate::model::vehicle::PartMass, frame: M3| {
            let j = frame * M3::from_diagonal(&V3::from(pm.inertia)) * frame.transpose();
            RigidInertia::from_com(pm.mass, V3::zeros(), j)
        };
        for k in 0..LEGS {
            let psi = g.azimuths_deg[k].to_radians();
            let t = V3::new(-psi.sin(), psi.cos(), 0.0);
            let a = leg_point(g.a, psi);
            let b = leg_point(g.b, psi);
            let c = leg_point(g.c, psi);
            let ap = a + t * g.aux_half_spacing;
            let am = a - t * g.aux_half_spacing;
            let ubc = (c - b).normalize();
            let (im, ir, ia) = (1 + 3 * k, 2 + 3 * k, 3 + 3 * k);
            let com_m = b + ubc * veh.legs.main_strut.com_distance;
            let com_r = c - ubc * veh.legs.spring_rod.com_distance;
            let uac = (c - a).normalize();
            let com_a = a + uac * veh.legs.aux.com_distance;
            let rot = rot_z(psi);
            if modes > 0 {
                for p in &parts {
                    let fi = flex_inertia(p, &rot);
                    inertia.push(fi.rigid);
                    flex.push(Some(fi));
                }
            } else {
                inertia.push(part(&veh.legs.main_strut, part_frame(ubc, t)));
                inertia.push(part(&veh.legs.spring_rod, part_frame(-ubc, t)));
                inertia.push(part(&veh.legs.aux, part_frame(uac, t)));
                flex.extend([None, None, None]);
            }
            for (i, com) in [(im, com_m), (ir, com_r), (ia, com_a)] {
                q_ref[off[i]..off[i] + 3].copy_from_slice(com.as_slice());
            }
            let p_node = b + ubc * g.main_strut_length;
            let q_node = c - ubc * g.spring_rod_length;
            let first_joint = joints.len();
            let jl = |name: &str| format!("leg[{}].{}", k + 1, name);
            let (joint_aux, joint_b, joint_c);
            match topology {
                Topology::Redundant => {
                    joints.push(Joint::revolute(&jl("A+"), 0, ia, ap, t, cab_com, com_a));
                    joints.push(Joint::revolute(&jl("A-"), 0, ia, am, t, cab_com, com_a));
                    joints.push(Joint::revolute(&jl("B"), 0, im, b, t, cab_com, com_m));
                    // Flexible: the line through the main strut's lower node (where the cylinder
                    // guides the rod); rigid: the same line, through B (kept for N = 0 identity).
                    let line_pt = if modes > 0 { p_node } else { b };
                    joints.push(Joint::cylindrical(&jl("cyl"), im, ir, line_pt, q_node, ubc, com_m, com_r));
                    joints.push(Joint::revolute(&jl("C"), ir, ia, c, t, com_r, com_a));
                    joint_aux = vec![first_joint, first_joint + 1];
                    joint_b = first_joint + 2;
                    joint_c = first_joint + 4;
                }
                Topology::Reduced => {
                    joints.push(Joint::revolute(&jl("A"), 0, ia, a, t, cab_com, com_a));
                    joints.push(Joint::revolute(&jl("B"), 0, im, b, t, cab_com, com_m));
                    joints.push(Joint::planar_cylindrical(&jl("cyl"), im, ir, b, q_node, ubc, t, com_m, com_r));
                    joints.push(Joint::revolute(&jl("C"), ir, ia, c, t, com_r, com_a));
                    joint_aux = vec![first_joint];
                    joint_b = first_joint + 1;
                    joint_c = first_joint + 3;
                }
            }
            // Modal vectors: a point on interface `ip` of part `pi` (0 main, 1 rod, 2 aux), or a
            // direction `v0` rotating with that node.
            let push_pt = |pi: usize, ip: usize, mvec: &mut Vec<ModalVec>| -> u16 {
                if modes == 0 {
                    return RIGID_SLOT;
                }
                let f = &parts[pi].interface[ip];
                let mut mv = ModalVec { n: modes, cols: [V3::zeros(); MAX_MODES] };
                for j in 0..modes {
                    mv.cols[j] = rot * V3::new(f.phi[(0, j)], f.phi[(1, j)], f.phi[(2, j)]);
                }
                mvec.push(mv);
                (mvec.len() - 1) as u16
            };
            let mut slots = Vec::new();
            let r0 = full_rows.len();
            for (ji, jt) in joints.iter().enumerate().skip(first_joint) {
                for row in &jt.rows {
                    let role = ji - first_joint;
                    // (part, interface) of body i and body j of this joint, if flexible.
                    let (si, sj): (Option<(usize, usize)>, Option<(usize, usize)>) = match role {
                        0 => (None, Some((2, 0))),
                        1 => (None, Some((2, 1))),
                        2 => (None, Some((0, 0))),
                        3 => (Some((0, 1)), Some((1, 1))),
                        _ => (Some((1, 0)), Some((2, 2))),
                    };
                    slots.push((full_rows.len(), *row, si, sj));
                    full_rows.push(FullRow { joint: ji, bi: jt.bi, bj: jt.bj, row: *row, leg: k, modes: RowModes::RIGID });
                }
            }
            let (mut p_slot, mut u_slot, mut q_slot, mut c_slot) = (RIGID_SLOT, RIGID_SLOT, RIGID_SLOT, RIGID_SLOT);
            if modes > 0 {
                let push_dir = |pi: usize, ip: usize, v0: V3, mvec: &mut Vec<ModalVec>| -> u16 {
                    let f = &parts[pi].interface[ip];
                    let mut mv = ModalVec { n: modes, cols: [V3::zeros(); MAX_MODES] };
                    for j in 0..modes {
                        mv.cols[j] = (rot * V3::new(f.psi[(0, j)], f.psi[(1, j)], f.psi[(2, j)])).cross(&v0);
                    }
                    mvec.push(mv);
                    (mvec.len() - 1) as u16
                };
                for (fi, row, si, sj) in slots {
                    let m = match row {
                        Row::Point { .. } => RowModes {
                            i: [si.map_or(RIGID_SLOT, |(p, i)| push_pt(p, i, &mut mvec)), RIGID_SLOT],
                            j: sj.map_or(RIGID_SLOT, |(p, i)| push_pt(p, i, &mut mvec)),
                        },
                        Row::Perp { a: va, b: vb } => RowModes {
                            i: [si.map_or(RIGID_SLOT, |(p, i)| push_dir(p, i, va, &mut mvec)), RIGID_SLOT],
                            j: sj.map_or(RIGID_SLOT, |(p, i)| push_dir(p, i, vb, &mut mvec)),
                        },
                        Row::Offset { f, .. } => {
                            let (p, i) = si.expect("offset rows are on the main strut");
                            let fs = push_dir(p, i, f, &mut mvec);
                            let ps = push_pt(p, i, &mut mvec);
                            RowModes { i: [fs, ps], j: sj.map_or(RIGID_SLOT, |(p, i)| push_pt(p, i, &mut mvec)) }
                        }
                    };
                    full_rows[fi].modes = m;
                }
                p_slot = push_pt(0, 1, &mut mvec);
                u_slot = push_dir(0, 1, ubc, &mut mvec);
                q_slot = push_pt(1, 1, &mut mvec);
                c_slot = push_pt(2, 2, &mut mvec);
            }
            let nb = 6 + modes;
            legs.push(LegDef {
                bodies: [im, ir, ia],
                p_main: p_node - com_m,
                q_rod: q_node - com_r,
                u_main: ubc,
                g_ref: (q_node - p_node).dot(&ubc),
                c_aux: c - com_a,
                joint_b,
                joint_aux,
                joint_c,
                row_range: r0..full_rows.len(),
                n_dependent: 0,
                p_slot,
                u_slot,
                q_slot,
                c_slot,
                cols: [0, 6, 6 + nb, 6 + 2 * nb],
                ncols: 6 + 3 * nb,
            });
        }
        let stiffness = Akima::new(&veh.spring.stiffness.x, &veh.spring.stiffness.y).map_err(|e| format!("spring.stiffness: {e}"))?;
        let damping = Akima::new(&veh.spring.damping.x, &veh.spring.damping.y).map_err(|e| format!("spring.damping: {e}"))?;
        let nbmax = 6 + modes;
        let mut lander = Lander {
            gravity: veh.gravity,
            inertia,
            joints,
            full_rows,
            active: Vec::new(),
            rigid_active: Vec::new(),
            legs,
            stiffness,
            damping,
            s_max: veh.spring.s_max,
            ext_stop: (veh.spring.extension_stop.stiffness, veh.spring.extension_stop.damping),
            bot_stop: (veh.spring.bottoming_stop.stiffness, veh.spring.bottoming_stop.damping),
            contact: veh.contact,
            friction: veh.friction,
            profile: veh.thrust.profile,
            wind: veh.wind.load,
            thrust_point: -cab_com,
            wind_point: V3::new(0.0, 0.0, veh.wind.load.height) - cab_com,
            topology,
            deck: Deck::default(),
            thrust: ThrustState { mode: 0, t0: veh.thrust.t0, command: 0.0, cutoff: None },
            wind_enable: false,
            wind_force: V3::zeros(),
            ledger: Ledger::default(),
            modes,
            off,
            flex,
            mvec,
            modal_parts: parts,
            kin: vec![BodyKin::new(&[0.0; 6], &[0.0; 6]); BODIES],
            kin_at: (Vec::new(), Vec::new()),
            mc: vec![ModalCoords::none(); BODIES],
            mbuf: vec![0.0; nbmax * nbmax],
            projectors: Vec::new(),
            jleg: Vec::new(),
            lam_leg: Vec::new(),
            ledger_memo: LedgerMemo::default(),
            trial_memo: LedgerMemo::default(),
        };
        // The floor of the step error test's energy scale; `initial_state` raises it to KE0.
        lander.ledger.energy_scale = 0.5 * lander.total_mass();
        lander.detect_redundancy(&q_ref)?;
        Ok((lander, q_ref))
    }

    /// Total number of dependent constraint rows found (28 for the paper's topology).
    pub fn dependent_rows(&self) -> usize {
        self.legs.iter().map(|l| l.n_dependent).sum()
    }

    /// Local start column of body `b` in a leg's Jacobian block [cabin, main, rod, aux].
    fn leg_col(leg: &LegDef, b: usize) -> usize {
        if b == 0 {
            0
        } else {
            leg.cols[1 + leg.bodies.iter().position(|&x| x == b).expect("body of this leg")]
        }
    }

    /// Evaluate a full row at the current kinematics (deformed vectors on flexible bodies).
    #[inline]
    /// The modal data of body `b` (legs' bodies are main strut, spring rod, auxiliary part in
    /// turn), `None` for the cabin and the rigid model.
    pub fn flex_part_of(&self, b: usize) -> Option<&ModalBody> {
        if b == 0 || self.modal_parts.is_empty() {
            None
        } else {
            self.modal_parts.get((b - 1) % 3)
        }
    }

    pub fn row_eval(&self, fr: &FullRow, with_gamma: bool) -> FlexRowEval {
        fr.row.eval_flex(&fr.modes, &self.kin[fr.bi], &self.mc[fr.bi], &self.kin[fr.bj], &self.mc[fr.bj], &self.mvec, with_gamma)
    }

    /// [`row_eval`](Self::row_eval) into a reused `out` (only the bodies' first `n` modal entries
    /// are written).
    fn row_eval_into(&self, fr: &FullRow, with_gamma: bool, out: &mut FlexRowEval) {
        fr.row.eval_flex_into(&fr.modes, &self.kin[fr.bi], &self.mc[fr.bi], &self.kin[fr.bj], &self.mc[fr.bj], &self.mvec, with_gamma, out)
    }

    fn fill_leg_jacobian(&mut self, k: usize) {
        let leg = &self.legs[k];
        let nr = leg.row_range.len();
        let w = leg.ncols;
        self.jleg.clear();
        self.jleg.resize(nr * w, 0.0);
        for (li, fr) in self.full_rows[leg.row_range.clone()].iter().enumerate() {
            let fe = self.row_eval(fr, false);
            let ev = fe.ev;
            let (ci, cj) = (Self::leg_col(leg, fr.bi), Self::leg_col(leg, fr.bj));
            for c in 0..6 {
                self.jleg[li * w + ci + c] += ev.ji[c];
                self.jleg[li * w + cj + c] += ev.jj[c];
            }
            for c in 0..self.mc[fr.bi].n {
                self.jleg[li * w + ci + 6 + c] += fe.mi[c];
            }
            for c in 0..self.mc[fr.bj].n {
                self.jleg[li * w + cj + 6 + c] += fe.mj[c];
            }
        }
    }

    fn detect_redundancy(&mut self, q_ref: &[f64]) -> Result<(), String> {
        let v0 = vec![0.0; q_ref.len()];
        self.update_kin(q_ref, &v0);
        self.active.clear();
        self.rigid_active.clear();
        self.projectors.clear();
        for k in 0..LEGS {
            self.fill_leg_jacobian(k);
            let nr = self.legs[k].row_range.len();
            let w = self.legs[k].ncols;
            // Relative pivot tolerance: the Jacobian's entries are O(1) (unit directions, lever
            // arms of metres, mode slices of 0.01-1 m per unit modal coordinate).
            let (ind, dep) = independent_rows(&self.jleg, nr, w, 1e-9);
            if self.modes == 0 && ind.len() != 17 {
                return Err(format!("leg {}: the joints leave {} independent constraint equations, expected 17 (1 degree of freedom per leg)", k + 1, ind.len()));
            }
            if self.modes > 0 && (ind.len() < 17 || ind.len() >= w - 6) {
                return Err(format!("leg {}: the joints leave {} independent constraint equations for {} leg coordinates", k + 1, ind.len(), w - 6));
            }
            let r0 = self.legs[k].row_range.start;
            if self.modes > 0 {
                // Rows independent in the rigid coordinates alone (modal coordinates frozen): the
                // 17 equations of the initial-state kinematics.
                let cols = self.legs[k].cols;
                let mut jr = vec![0.0; nr * 24];
                for r in 0..nr {
                    for (bi, &c0) in cols.iter().enumerate() {
                        for c in 0..6 {
                            jr[r * 24 + 6 * bi + c] = self.jleg[r * w + c0 + c];
                        }
                    }
                }
                let (ind_r, _) = independent_rows(&jr, nr, 24, 1e-9);
                if ind_r.len() != 17 {
                    return Err(format!("leg {}: {} independent rigid constraint equations, expected 17", k + 1, ind_r.len()));
                }
                self.rigid_active.extend(ind_r.iter().map(|&i| r0 + i));
            } else {
                self.rigid_active.extend(ind.iter().map(|&i| r0 + i));
            }
            self.active.extend(ind.iter().map(|&i| r0 + i));
            self.legs[k].n_dependent = dep.len();
            self.projectors.push(MinNormProjector::new(nr, w, ind, dep));
        }
        self.lam_leg = vec![0.0; self.full_rows.len()];
        let n = q_ref.len();
        self.ledger_memo = LedgerMemo { q: vec![0.0; n], v: vec![0.0; n], ..LedgerMemo::default() };
        self.trial_memo = self.ledger_memo.clone();
        Ok(())
    }

    fn update_kin(&mut self, q: &[f64], v: &[f64]) {
        let same = |a: &[u64], x: &[f64]| a.len() == x.len() && a.iter().zip(x).all(|(b, y)| *b == y.to_bits());
        if same(&self.kin_at.0, q) && same(&self.kin_at.1, v) {
            return;
        }
        self.kin_at.0.clear();
        self.kin_at.0.extend(q.iter().map(|x| x.to_bits()));
        self.kin_at.1.clear();
        self.kin_at.1.extend(v.iter().map(|x| x.to_bits()));
        for b in 0..BODIES {
            let o = self.off[b];
            self.kin[b] = BodyKin::new(&q[o..o + 6], &v[o..o + 6]);
            if self.flex[b].is_some() {
                let e = self.off[b + 1];
                self.mc[b].set(&q[o..e], &v[o..e]);
            }
        }
    }

    /// Deformed body-frame vector `v0` (slot into `mvec`) of body `b` and its body-frame rate.
    #[inline]
    fn deformed(&self, b: usize, slot: u16, v0: &V3) -> (V3, V3) {
        if slot == RIGID_SLOT {
            (*v0, V3::zeros())
        } else {
            let (d, dd) = self.mvec[slot as usize].offset(&self.mc[b]);
            (v0 + d, dd)
        }
    }

    /// Main strut's lower-node deflection `|Phi_P a|` of leg `k` (0 when rigid), m.
    pub fn tip_deflection(&self, k: usize) -> f64 {
        let leg = &self.legs[k];
        self.deformed(leg.bodies[0], leg.p_slot, &V3::zeros()).0.norm()
    }

    /// Modal coordinates of body `b` at the current state.
    pub fn modal_coords(&self, b: usize) -> &ModalCoords {
        &self.mc[b]
    }

    /// Spring of leg `k` at the current kinematics.
    pub fn spring_eval(&self, k: usize) -> SpringEval {
        let leg = &self.legs[k];
        let (bm, br) = (leg.bodies[0], leg.bodies[1]);
        let (km, kr) = (&self.kin[bm], &self.kin[br]);
        let (pl, _) = self.deformed(bm, leg.p_slot, &leg.p_main);
        let (ul, _) = self.deformed(bm, leg.u_slot, &leg.u_main);
        let (ql, _) = self.deformed(br, leg.q_slot, &leg.q_rod);
        let p = km.point(&pl);
        let q = kr.point(&ql);
        let u = km.a * ul;
        let d = q - p;
        let gval = d.dot(&u);
        let mut grad = [0.0; 12];
        let gm_th = -(u.transpose() * km.vector_jac(&pl)) + d.transpose() * km.vector_jac(&ul);
        let gr_th = u.transpose() * kr.vector_jac(&ql);
        let mut gm = [0.0; MAX_MODES];
        let mut gr = [0.0; MAX_MODES];
        let (mm, mr) = (&self.mc[bm], &self.mc[br]);
        if leg.p_slot != RIGID_SLOT {
            let (ub, db) = (km.a.transpose() * u, km.a.transpose() * d);
            let (cp, cu) = (&self.mvec[leg.p_slot as usize], &self.mvec[leg.u_slot as usize]);
            for j in 0..mm.n {
                gm[j] = -ub.dot(&cp.cols[j]) + db.dot(&cu.cols[j]);
            }
        }
        if leg.q_slot != RIGID_SLOT {
            let ur = kr.a.transpose() * u;
            let cq = &self.mvec[leg.q_slot as usize];
            for j in 0..mr.n {
                gr[j] = ur.dot(&cq.cols[j]);
            }
        }
        for c in 0..3 {
            grad[c] = -u[c];
            grad[3 + c] = gm_th[c];
            grad[6 + c] = u[c];
            grad[9 + c] = gr_th[c];
        }
        let mut gdot = 0.0;
        for c in 0..3 {
            gdot += grad[c] * km.rd[c] + grad[3 + c] * km.thd[c] + grad[6 + c] * kr.rd[c] + grad[9 + c] * kr.thd[c];
        }
        for j in 0..mm.n {
            gdot += gm[j] * mm.ad[j];
        }
        for j in 0..mr.n {
            gdot += gr[j] * mr.ad[j];
        }
        let s = leg.g_ref - gval;
        let sdot = -gdot;
        let (fk, dfk) = self.stiffness.eval(s);
        let (fc, dfc) = self.damping.eval(sdot);
        let mut force = fk + fc;
        let (mut df_ds, mut df_dsdot) = (dfk, dfc);
        let mut stored = self.stiffness.integral_from_start(s) - self.stiffness.integral_from_start(0.0);
        if s < 0.0 {
            let (ks, cs) = self.ext_stop;
            let f = ks * s + cs * sdot;
            if f < 0.0 {
                force += f;
                df_ds += ks;
                df_dsdot += cs;
            }
            stored += 0.5 * ks * s * s;
        } else if s > self.s_max {
            let (ks, cs) = self.bot_stop;
            let x = s - self.s_max;
            let f = ks * x + cs * sdot;
            if f > 0.0 {
                force += f;
                df_ds += ks;
                df_dsdot += cs;
            }
            stored += 0.5 * ks * x * x;
        }
        SpringEval { s, sdot, force, df_ds, df_dsdot, stored, grad, gm, gr }
    }

    /// Contact of leg `k`'s footpad at time `t` at the current kinematics.
    pub fn contact_eval(&self, k: usize, t: f64) -> ContactEval {
        let leg = &self.legs[k];
        let bf = leg.bodies[2];
        let kf = &self.kin[bf];
        let (o, n) = self.deck.plane(t);
        let (cl, cld) = self.deformed(bf, leg.c_slot, &leg.c_aux);
        let centre = kf.point(&cl);
        let r = self.contact.radius;
        let delta = r - (centre - o).dot(&n);
        let point = centre - n * r;
        let rho = point - kf.r;
        let mut v_p = kf.rd + kf.omega().cross(&rho);
        let mut jm = [V3::zeros(); MAX_MODES];
        let mut nm = 0;
        if leg.c_slot != RIGID_SLOT {
            // The footpad (rigid, on node C) moves with the node: its deformation velocity
            // `A Phi_C a_dot`; the node's rotation rate is neglected in the lever (-n r).
            v_p += kf.a * cld;
            let cc = &self.mvec[leg.c_slot as usize];
            nm = cc.n;
            for j in 0..nm {
                jm[j] = kf.a * cc.cols[j];
            }
        }
        let v_deck = self.deck.vel + self.deck.omega.cross(&(point - o));
        let v_rel = v_p - v_deck;
        let delta_dot = -v_rel.dot(&n);
        let imp = impact(delta, delta_dot, &self.contact);
        let (ft, dft_dvt, dft_dfn) = if imp.force > 0.0 {
            let vt = v_rel - n * v_rel.dot(&n);
            let fr = friction_force(&vt, imp.force, &self.friction);
            (fr.force, fr.d_dvt, fr.d_dfn)
        } else {
            (V3::zeros(), M3::zeros(), V3::zeros())
        };
        ContactEval {
            delta,
            delta_dot,
            fn_: imp.force,
            dfn_dd: imp.d_ddelta,
            dfn_ddot: imp.d_ddot,
            ft,
            dft_dvt,
            dft_dfn,
            n,
            force: n * imp.force + ft,
            stored: imp.stored,
            v_rel,
            v_deck,
            jc: kf.point_jac(&cl),
            jp: kf.offset_jac(&rho),
            centre,
            point,
            jm,
            nm,
        }
    }

    fn thrust_force(&self, t: f64) -> V3 {
        let kc = &self.kin[0];
        kc.a * V3::z() * self.thrust.thrust(&self.profile, t)
    }

    /// Generalized applied forces `Q` (gravity, quadratic velocity, force elements) into `out`.
    fn applied_forces(&self, t: f64, out: &mut [f64]) {
        let gvec = V3::new(0.0, 0.0, -self.gravity);
        for b in 0..BODIES {
            let o = self.off[b];
            let kin = &self.kin[b];
            if let Some(fl) = &self.flex[b] {
                let nb = 6 + fl.n;
                let mc = &self.mc[b];
                let mut qg = [0.0; 6 + MAX_MODES];
                fl.quadratic_velocity(kin, mc, &mut out[o..o + nb]);
                fl.gravity(kin, mc, &gvec, &mut qg);
                for c in 0..nb {
                    out[o + c] += qg[c];
                }
                for j in 0..fl.n {
                    out[o + 6 + j] -= fl.k[j] * mc.a[j] + fl.c[j] * mc.ad[j];
                }
                continue;
            }
            let ine = &self.inertia[b];
            let mut qb = ine.quadratic_velocity(kin);
            let jcom = kin.point_jac(&(ine.first_moment / ine.mass));
            qb += jcom.transpose() * (gvec * ine.mass);
            out[o..o + 6].copy_from_slice(qb.as_slice());
        }
        for k in 0..LEGS {
            let sp = self.spring_eval(k);
            let (im, ir) = (self.legs[k].bodies[0], self.legs[k].bodies[1]);
            let (om, or) = (self.off[im], self.off[ir]);
            for c in 0..6 {
                out[om + c] += sp.force * sp.grad[c];
                out[or + c] += sp.force * sp.grad[6 + c];
            }
            for j in 0..self.mc[im].n {
                out[om + 6 + j] += sp.force * sp.gm[j];
            }
            for j in 0..self.mc[ir].n {
                out[or + 6 + j] += sp.force * sp.gr[j];
            }
            let ce = self.contact_eval(k, t);
            if ce.fn_ > 0.0 {
                let ia = self.legs[k].bodies[2];
                let oa = self.off[ia];
                let qf = ce.jp.transpose() * ce.force;
                for c in 0..6 {
                    out[oa + c] += qf[c];
                }
                for j in 0..ce.nm {
                    out[oa + 6 + j] += ce.jm[j].dot(&ce.force);
                }
            }
        }
        let kc = &self.kin[0];
        let ft = self.thrust_force(t);
        if ft.norm_squared() > 0.0 {
            let q = kc.point_jac(&self.thrust_point).transpose() * ft;
            for c in 0..6 {
                out[c] += q[c];
            }
        }
        if self.wind_enable {
            let q = kc.point_jac(&self.wind_point).transpose() * self.wind_force;
            for c in 0..6 {
                out[c] += q[c];
            }
        }
    }

    fn active_row(&self, j: usize, with_gamma: bool) -> (FullRow, RowEval) {
        let fr = self.full_rows[self.active[j]];
        (fr, fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], with_gamma))
    }

    /// Body `b`'s kinetic energy, potential energy (gravity) and modal strain energy.
    fn body_energies(&self, b: usize) -> (f64, f64, f64) {
        let kin = &self.kin[b];
        if let Some(fl) = &self.flex[b] {
            let mc = &self.mc[b];
            (fl.kinetic_energy(kin, mc), fl.rigid.mass * self.gravity * fl.com(kin, mc).z, fl.strain_energy(mc))
        } else {
            let ine = &self.inertia[b];
            (ine.kinetic_energy(kin), ine.mass * self.gravity * ine.com(kin).z, 0.0)
        }
    }

    /// Centre of mass of body `b` (global).
    fn body_com(&self, b: usize) -> V3 {
        match &self.flex[b] {
            Some(fl) => fl.com(&self.kin[b], &self.mc[b]),
            None => self.inertia[b].com(&self.kin[b]),
        }
    }

    /// Energy: kinetic, potential, stored (strain).
    pub fn energies(&self, t: f64) -> (f64, f64, f64) {
        let mut ke = 0.0;
        let mut pe = 0.0;
        let mut se = 0.0;
        for b in 0..BODIES {
            let (k, p, s) = self.body_energies(b);
            ke += k;
            pe += p;
            se += s;
        }
        for k in 0..LEGS {
            se += self.spring_eval(k).stored + self.contact_eval(k, t).stored;
        }
        (ke, pe, se)
    }

    /// What the ledger needs at the current kinematics, with each leg's spring and contact
    /// evaluated once: stored energy (modal strain, springs and stops, contacts), the power the
    /// force elements absorb (`sum F s_dot - F_contact . v_rel` + modal damping and stiffness), the
    /// external power (thrust, wind, moving deck), contact forces and strokes.
    fn ledger_terms(&self, t: f64) -> LedgerTerms {
        let mut stored = 0.0;
        let mut mech = 0.0;
        for b in 0..BODIES {
            let (ke, pe, se) = self.body_energies(b);
            mech += ke + pe;
            stored += se;
        }
        let mut p_absorbed = 0.0;
        let mut p_ext = 0.0;
        let mut fns = [0.0; LEGS];
        let mut strokes = [0.0; LEGS];
        for k in 0..LEGS {
            let sp = self.spring_eval(k);
            p_absorbed += sp.force * sp.sdot;
            let ce = self.contact_eval(k, t);
            p_absorbed -= ce.force.dot(&ce.v_rel);
            p_ext += ce.force.dot(&ce.v_deck);
            fns[k] = ce.fn_;
            strokes[k] = sp.s;
            stored += sp.stored + ce.stored;
        }
        for b in 0..BODIES {
            if let Some(fl) = &self.flex[b] {
                let (pd, pe) = fl.modal_powers(&self.mc[b]);
                p_absorbed += pd + pe;
            }
        }
        let kc = &self.kin[0];
        p_ext += self.thrust_force(t).dot(&kc.point_vel(&self.thrust_point));
        if self.wind_enable {
            p_ext += self.wind_force.dot(&kc.point_vel(&self.wind_point));
        }
        LedgerTerms { mech, stored, p_absorbed, p_ext, fns, strokes }
    }

    /// Evaluate everything needed for the outputs at state `(t, q, v)`.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) {
        self.update_kin(q, v);
    }

    pub fn kin(&self, b: usize) -> &BodyKin {
        &self.kin[b]
    }

    /// Whole-vehicle centre of mass.
    pub fn vehicle_com(&self) -> V3 {
        let mut s = V3::zeros();
        let mut m = 0.0;
        for b in 0..BODIES {
            s += self.body_com(b) * self.inertia[b].mass;
            m += self.inertia[b].mass;
        }
        s / m
    }

    pub fn total_mass(&self) -> f64 {
        self.inertia.iter().map(|i| i.mass).sum()
    }

    /// Stability margin (interface.md) at time `t`.
    pub fn stability_margin(&self, t: f64) -> f64 {
        let (o, n) = self.deck.plane(t);
        let down = V3::new(0.0, 0.0, -1.0);
        // Project x along gravity onto the deck plane, then express in 2-D deck coordinates.
        let e1 = {
            let h = if n.x.abs() < 0.9 { V3::x() } else { V3::y() };
            (h - n * h.dot(&n)).normalize()
        };
        let e2 = n.cross(&e1);
        let proj = |x: V3| {
            let s = (o - x).dot(&n) / down.dot(&n);
            let p = x + down * s - o;
            (p.dot(&e1), p.dot(&e2))
        };
        let com = proj(self.vehicle_com());
        let mut pts = [(0.0, 0.0); LEGS];
        for (k, p) in pts.iter_mut().enumerate() {
            let leg = &self.legs[k];
            let centre = self.kin[leg.bodies[2]].point(&self.deformed(leg.bodies[2], leg.c_slot, &leg.c_aux).0);
            *p = proj(centre - n * self.contact.radius);
        }
        signed_distance_to_hull(com, &mut pts)
    }

    /// Joint reaction forces of leg `k` from the integrator multipliers `lam` (independent rows),
    /// using the minimum-norm multipliers of the full redundant set:
    /// (main joint B on the main strut, A+ plus A- on the aux struts, C on the footpad).
    pub fn joint_forces(&mut self, k: usize, lam: &[f64]) -> (V3, V3, V3) {
        let range = self.legs[k].row_range.clone();
        let nr = range.len();
        self.lam_leg[..nr].fill(0.0);
        for (j, &r) in self.active.iter().enumerate() {
            if range.contains(&r) {
                self.lam_leg[r - range.start] = lam[j];
            }
        }
        self.fill_leg_jacobian(k);
        let mut lam_leg = std::mem::take(&mut self.lam_leg);
        let jleg = std::mem::take(&mut self.jleg);
        let _ = self.projectors[k].project(&jleg, &mut lam_leg[..nr]);
        self.jleg = jleg;
        let leg = &self.legs[k];
        let force_on = |joint: usize, body: usize, lam_leg: &[f64]| -> V3 {
            let mut f = V3::zeros();
            for (li, fr) in self.full_rows[range.clone()].iter().enumerate() {
                if fr.joint != joint {
                    continue;
                }
                let ev = self.row_eval(fr, false).ev;
                let jt = if fr.bj == body { ev.jj } else { ev.ji };
                f -= V3::new(jt[0], jt[1], jt[2]) * lam_leg[li];
            }
            f
        };
        let fb = force_on(leg.joint_b, leg.bodies[0], &lam_leg);
        let mut fa = V3::zeros();
        for &j in &leg.joint_aux {
            fa += force_on(j, leg.bodies[2], &lam_leg);
        }
        let fc = force_on(leg.joint_c, leg.bodies[2], &lam_leg);
        self.lam_leg = lam_leg;
        (fb, fa, fc)
    }

    /// Largest residual of the full (including dependent) constraint rows at the current state.
    pub fn max_constraint_violation(&self) -> f64 {
        self.full_rows
            .iter()
            .map(|fr| self.row_eval(fr, false).ev.phi.abs())
            .fold(0.0, f64::max)
    }

    /// Place the vehicle for the start of a run: each leg hanging in its own equilibrium, the
    /// vehicle rotated by `r_gb`, its lowest footpad sphere `clearance` above the deck, moving
    /// as a rigid body with CoM velocity `vel` and angular velocity `omega` (about the cabin CoM).
    pub fn initial_state(&mut self, q_ref: &[f64], r_gb: &M3, clearance: f64, vel: V3, omega: V3, t0: f64) -> Result<(Vec<f64>, Vec<f64>), String> {
        let n = q_ref.len();
        let mut q = q_ref.to_vec();
        let g_body = r_gb.transpose() * V3::new(0.0, 0.0, -self.gravity);
        for k in 0..LEGS {
            self.leg_equilibrium(k, &mut q, g_body)?;
        }
        // Rigid placement.
        let cab_b = V3::new(q_ref[0], q_ref[1], q_ref[2]);
        let mut qg = vec![0.0; n];
        for b in 0..BODIES {
            let rb = V3::new(q[self.off[b]], q[self.off[b] + 1], q[self.off[b] + 2]);
            let rg = r_gb * (rb - cab_b);
            let ab = cardan_a(&V3::new(q[self.off[b] + 3], q[self.off[b] + 4], q[self.off[b] + 5]));
            let th = cardan_from_matrix(&(r_gb * ab));
            qg[self.off[b]..self.off[b] + 3].copy_from_slice(rg.as_slice());
            qg[self.off[b] + 3..self.off[b] + 6].copy_from_slice(th.as_slice());
        }
        // Height above the deck.
        let (_, nrm) = self.deck.plane(t0);
        if nrm.z.abs() < 1e-6 {
            return Err("the deck plane is vertical".into());
        }
        let dmin = self.lowest_gap(&qg, t0);
        let dz = (clearance - dmin) / nrm.z;
        for b in 0..BODIES {
            qg[self.off[b] + 2] += dz;
        }
        // Round-off can leave the lowest footpad a few 1e-16 m inside the deck (in contact at
        // t = 0 with clearance 0): lift by the deficit, at least a few ulps of the heights.
        for _ in 0..4 {
            let d = self.lowest_gap(&qg, t0);
            if d >= clearance {
                break;
            }
            let lift = ((clearance - d) / nrm.z).max(8.0 * f64::EPSILON * (1.0 + qg[2].abs()));
            for b in 0..BODIES {
                qg[self.off[b] + 2] += lift;
            }
        }
        // Rigid velocity field about the cabin CoM.
        let c = V3::new(qg[0], qg[1], qg[2]);
        let mut v = vec![0.0; n];
        for b in 0..BODIES {
            let r = V3::new(qg[self.off[b]], qg[self.off[b] + 1], qg[self.off[b] + 2]);
            let vb = vel + omega.cross(&(r - c));
            let th = V3::new(qg[self.off[b] + 3], qg[self.off[b] + 4], qg[self.off[b] + 5]);
            let kmat = crate::core::math::cardan_k(&th);
            let thd = kmat.try_inverse().ok_or("attitude at the Cardan singularity")? * omega;
            v[self.off[b]..self.off[b] + 3].copy_from_slice(vb.as_slice());
            v[self.off[b] + 3..self.off[b] + 6].copy_from_slice(thd.as_slice());
        }
        self.update_kin(&qg, &v);
        // The energy the step error test measures the ledger's per-step residual against.
        let ke0: f64 = (0..BODIES).map(|b| self.body_energies(b).0).sum();
        self.ledger.energy_scale = ke0.max(0.5 * self.total_mass());
        Ok((qg, v))
    }

    /// Smallest gap between a footpad sphere and the deck plane at time `t`, with the bodies at
    /// `q` (undeformed footpad points). Leaves the kinematics at `(q, 0)`.
    fn lowest_gap(&mut self, q: &[f64], t: f64) -> f64 {
        self.update_kin(q, &vec![0.0; q.len()]);
        let (o, nrm) = self.deck.plane(t);
        let mut dmin = f64::INFINITY;
        for k in 0..LEGS {
            let leg = &self.legs[k];
            let c = self.kin[leg.bodies[2]].point(&leg.c_aux);
            dmin = dmin.min((c - o).dot(&nrm) - self.contact.radius);
        }
        dmin
    }

    /// Fill `lu` with the 18x18 Jacobian of leg `k`'s independent rows plus the stroke equation
    /// w.r.t. the leg's coordinates (cabin fixed) at the current kinematics; `phi` gets the row
    /// residuals (stroke row: `s - target`). Returns the spring evaluation.
    fn leg_jacobian(&self, k: usize, target: f64, lu: &mut DenseLu, phi: &mut [f64; 18]) -> SpringEval {
        let bodies = self.legs[k].bodies;
        let col = |b: usize| bodies.iter().position(|&x| x == b);
        lu.clear();
        let mut i = 0;
        for &r in self.rigid_active.iter().filter(|&&r| self.full_rows[r].leg == k) {
            let fr = self.full_rows[r];
            let ev = self.row_eval(&fr, false).ev;
            phi[i] = ev.phi;
            for (b, jr) in [(fr.bi, ev.ji), (fr.bj, ev.jj)] {
                if let Some(c) = col(b) {
                    for d in 0..6 {
                        lu.set(i, 6 * c + d, lu.get(i, 6 * c + d) + jr[d]);
                    }
                }
            }
            i += 1;
        }
        let sp = self.spring_eval(k);
        phi[i] = sp.s - target;
        for d in 0..6 {
            lu.set(i, d, -sp.grad[d]);
            lu.set(i, 6 + d, -sp.grad[6 + d]);
        }
        sp
    }

    /// Solve leg `k`'s kinematics for stroke `s` (cabin fixed) by Newton on the independent rows
    /// plus the stroke equation. Updates `q` (leg coordinates) and the kinematics.
    fn leg_kinematics(&mut self, k: usize, s: f64, q: &mut [f64], lu: &mut DenseLu) -> Result<(), String> {
        let v0 = vec![0.0; q.len()];
        let bodies = self.legs[k].bodies;
        let mut phi = [0.0; 18];
        for _ in 0..50 {
            self.update_kin(q, &v0);
            self.leg_jacobian(k, s, lu, &mut phi);
            if phi.iter().all(|x| x.abs() < 1e-13) {
                return Ok(());
            }
            lu.factor().map_err(|e| format!("leg {} kinematics: {e}", k + 1))?;
            for x in phi.iter_mut() {
                *x = -*x;
            }
            lu.solve_in_place(&mut phi);
            for (c, &b) in bodies.iter().enumerate() {
                for d in 0..6 {
                    q[self.off[b] + d] += phi[6 * c + d];
                }
            }
        }
        Err(format!("leg {}: kinematics did not converge for stroke {s} m", k + 1))
    }

    /// Virtual power of gravity (`g_body`, in the frame the leg is solved in) and the spring along
    /// the leg's stroke motion (`s_dot = 1`, cabin fixed).
    fn leg_virtual_power(&mut self, k: usize, q: &[f64], g_body: V3, lu: &mut DenseLu) -> Result<f64, String> {
        self.update_kin(q, &vec![0.0; q.len()]);
        let bodies = self.legs[k].bodies;
        let mut rhs = [0.0; 18];
        let sp = self.leg_jacobian(k, 0.0, lu, &mut rhs);
        rhs.fill(0.0);
        rhs[17] = 1.0;
        lu.factor().map_err(|e| format!("leg {} velocity: {e}", k + 1))?;
        lu.solve_in_place(&mut rhs);
        let mut p = 0.0;
        for (c, &b) in bodies.iter().enumerate() {
            let ine = &self.inertia[b];
            let jcom = self.kin[b].point_jac(&(ine.first_moment / ine.mass));
            let qg = jcom.transpose() * (g_body * ine.mass);
            for d in 0..6 {
                p += qg[d] * rhs[6 * c + d];
            }
        }
        // Spring: Q = F grad g, and grad g . q_dot = -s_dot = -1.
        Ok(p - sp.force)
    }

    fn leg_equilibrium(&mut self, k: usize, q: &mut [f64], g_body: V3) -> Result<(), String> {
        let mut lu = DenseLu::new(18, 1);
        let mut s0 = -4e-4;
        let mut s1 = -6e-4;
        self.leg_kinematics(k, s0, q, &mut lu)?;
        let mut p0 = self.leg_virtual_power(k, q, g_body, &mut lu)?;
        for _ in 0..60 {
            self.leg_kinematics(k, s1, q, &mut lu)?;
            let p1 = self.leg_virtual_power(k, q, g_body, &mut lu)?;
            // Converged to a relative 1e-9 of the spring force, or at the round-off floor.
            let scale = self.spring_eval(k).force.abs().max(1.0);
            if p1.abs() <= 1e-9 * scale || (s1 - s0).abs() < 1e-14 || p1 == p0 {
                return Ok(());
            }
            let s2 = s1 - p1 * (s1 - s0) / (p1 - p0);
            s0 = s1;
            p0 = p1;
            s1 = s2;
        }
        Err(format!("leg {}: hanging equilibrium not found", k + 1))
    }

    /// Update the ledger over an accepted step (trapezoidal rule on the powers).
    /// Ledger terms at `s`, from a memo when `s` is to the bit the state it holds (the end of the
    /// last accepted step, or the last trial the error test saw), else evaluated. Leaves the
    /// kinematics at `s` only when evaluated.
    fn terms_at(&mut self, s: &StepState) -> LedgerTerms {
        for c in [&self.ledger_memo, &self.trial_memo] {
            if c.valid && c.t == s.t && c.q == s.q && c.v == s.v {
                return c.terms;
            }
        }
        self.update_kin(&s.q, &s.v);
        self.ledger_terms(s.t)
    }

    fn remember(memo: &mut LedgerMemo, s: &StepState, terms: LedgerTerms) {
        memo.valid = true;
        memo.t = s.t;
        memo.q.copy_from_slice(&s.q);
        memo.v.copy_from_slice(&s.v);
        memo.terms = terms;
    }

    /// The ledger's residual over one step, J: the external work minus the absorbed energy minus
    /// the change of kinetic and potential energy (trapezoidal rule, as the ledger books it; the
    /// stored energy cancels).
    fn step_residual(a: &LedgerTerms, b: &LedgerTerms, h: f64) -> f64 {
        0.5 * h * (a.p_ext + b.p_ext) - 0.5 * h * (a.p_absorbed + b.p_absorbed) - (b.mech - a.mech)
    }

    fn ledger_step(&mut self, s0: &StepState, s1: &StepState) {
        let h = s1.t - s0.t;
        // The start of this step is usually the end of the previous one, and its end the trial
        // the error test evaluated: reuse their terms when the states are the same to the bit
        // (a restore or a retaken step simply misses the memo).
        let a = self.terms_at(s0);
        let b = self.terms_at(s1);
        // Kinematics at the step's end (for the deflection and stability checks below).
        self.update_kin(&s1.q, &s1.v);
        Self::remember(&mut self.ledger_memo, s1, b);
        self.ledger.dissipated += 0.5 * h * (a.p_absorbed + b.p_absorbed) - (b.stored - a.stored);
        self.ledger.work += 0.5 * h * (a.p_ext + b.p_ext);
        for k in 0..LEGS {
            self.ledger.impulse[k] += 0.5 * h * (a.fns[k] + b.fns[k]);
            self.ledger.window_impulse[k] += 0.5 * h * (a.fns[k] + b.fns[k]);
            if b.strokes[k] > self.s_max {
                self.ledger.bottomed[k] = true;
            }
            let d = self.tip_deflection(k);
            if d > self.ledger.peak_deflection[k] {
                self.ledger.peak_deflection[k] = d;
            }
        }
        if self.stability_margin(s1.t) < 0.0 {
            self.ledger.tipped = true;
        }
    }
}

/// Signed distance from `p` to the boundary of the convex hull of `pts` (positive inside).
pub fn signed_distance_to_hull(p: (f64, f64), pts: &mut [(f64, f64)]) -> f64 {
    // Sort by angle about the centroid (4 points: the hull of a leg pattern).
    let n = pts.len() as f64;
    let cx = pts.iter().map(|q| q.0).sum::<f64>() / n;
    let cy = pts.iter().map(|q| q.1).sum::<f64>() / n;
    pts.sort_by(|a, b| (a.1 - cy).atan2(a.0 - cx).total_cmp(&(b.1 - cy).atan2(b.0 - cx)));
    // Drop points that are not hull vertices (reflex).
    let m = pts.len();
    let mut hull: [(f64, f64); LEGS] = [(0.0, 0.0); LEGS];
    let mut hn = 0;
    for i in 0..m {
        let a = pts[(i + m - 1) % m];
        let b = pts[i];
        let c = pts[(i + 1) % m];
        let cross = (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0);
        if cross > 0.0 && hn < LEGS {
            hull[hn] = b;
            hn += 1;
        }
    }
    if hn < 3 {
        return f64::NEG_INFINITY;
    }
    let mut dmin = f64::INFINITY;
    let mut inside = true;
    for i in 0..hn {
        let a = hull[i];
        let b = hull[(i + 1) % hn];
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = (ex * ex + ey * ey).sqrt();
        // Signed distance to the edge's line, positive on the inner (left) side.
        let d = (ex * (p.1 - a.1) - ey * (p.0 - a.0)) / len;
        if d < 0.0 {
            inside = false;
        }
        dmin = dmin.min(d.abs());
    }
    if inside {
        dmin
    } else {
        // Outside: distance to the polygon (the nearest edge segment).
        let mut best = f64::INFINITY;
        for i in 0..hn {
            let a = hull[i];
            let b = hull[(i + 1) % hn];
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * ex + (p.1 - a.1) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
            let (dx, dy) = (p.0 - a.0 - t * ex, p.1 - a.1 - t * ey);
            best = best.min((dx * dx + dy * dy).sqrt());
        }
        -best
    }
}

impl DaeModel for Lander {
    fn n(&self) -> usize {
        self.off[BODIES]
    }
    fn m(&self) -> usize {
        self.active.len()
    }
    fn partition(&self) -> (Vec<Vec<usize>>, Vec<usize>) {
        let n = self.n();
        let mut groups = vec![Vec::new(); LEGS];
        for (k, leg) in self.legs.iter().enumerate() {
            for &b in &leg.bodies {
                groups[k].extend(self.off[b]..self.off[b + 1]);
            }
        }
        for (j, &r) in self.active.iter().enumerate() {
            groups[self.full_rows[r].leg].push(n + j);
        }
        (groups, (0..6).collect())
    }
    fn residual(&mut self, t: f64, q: &[f64], v: &[f64], qdd: &[f64], lam: &[f64], r: &mut [f64]) {
        let n = self.n();
        self.update_kin(q, v);
        self.applied_forces(t, &mut r[..n]);
        for x in r[..n].iter_mut() {
            *x = -*x;
        }
        let mut mbuf = std::mem::take(&mut self.mbuf);
        for b in 0..BODIES {
            let o = self.off[b];
            if let Some(fl) = &self.flex[b] {
                let nb = 6 + fl.n;
                fl.mass_matrix(&self.kin[b], &self.mc[b], &mut mbuf);
                for rr in 0..nb {
                    let mut acc = 0.0;
                    for c in 0..nb {
                        acc += mbuf[rr * nb + c] * qdd[o + c];
                    }
                    r[o + rr] += acc;
                }
                continue;
            }
            let m = self.inertia[b].mass_matrix(&self.kin[b]);
            let a = Vector6::from_column_slice(&qdd[o..o + 6]);
            let ma = m * a;
            for c in 0..6 {
                r[o + c] += ma[c];
            }
        }
        self.mbuf = mbuf;
        let mut fe = FlexRowEval::zero();
        for j in 0..self.active.len() {
            let fr = self.full_rows[self.active[j]];
            let (oi, oj) = (self.off[fr.bi], self.off[fr.bj]);
            if fr.modes.is_rigid() {
                let ev = fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], false);
                for c in 0..6 {
                    r[oi + c] += ev.ji[c] * lam[j];
                    r[oj + c] += ev.jj[c] * lam[j];
                }
                r[n + j] = ev.phi;
            } else {
                self.row_eval_into(&fr, false, &mut fe);
                for c in 0..6 {
                    r[oi + c] += fe.ev.ji[c] * lam[j];
                    r[oj + c] += fe.ev.jj[c] * lam[j];
                }
                for c in 0..self.mc[fr.bi].n {
                    r[oi + 6 + c] += fe.mi[c] * lam[j];
                }
                for c in 0..self.mc[fr.bj].n {
                    r[oj + 6 + c] += fe.mj[c] * lam[j];
                }
                r[n + j] = fe.ev.phi;
            }
        }
    }
    fn constraints(&mut self, _t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        self.update_kin(q, v);
        let mut fe = FlexRowEval::zero();
        for (j, o) in out.iter_mut().enumerate() {
            let fr = &self.full_rows[self.active[j]];
            *o = if fr.modes.is_rigid() {
                fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], false).phi
            } else {
                self.row_eval_into(fr, false, &mut fe);
                fe.ev.phi
            };
        }
    }
    fn iteration_matrix(&mut self, t: f64, q: &[f64], v: &[f64], _qdd: &[f64], _lam: &[f64], cv: f64, ck: f64, mat: &mut [f64]) {
        let n = self.n();
        let nt = n + self.m();
        mat.fill(0.0);
        self.update_kin(q, v);
        let off = &self.off;
        let add6 = |mat: &mut [f64], bi: usize, bj: usize, blk: &Matrix6<f64>, s: f64| {
            for r in 0..6 {
                for c in 0..6 {
                    mat[(off[bi] + r) * nt + off[bj] + c] += s * blk[(r, c)];
                }
            }
        };
        let mut mbuf = std::mem::take(&mut self.mbuf);
        for b in 0..BODIES {
            if let Some(fl) = &self.flex[b] {
                let nb = 6 + fl.n;
                let o = off[b];
                fl.mass_matrix(&self.kin[b], &self.mc[b], &mut mbuf);
                for r in 0..nb {
                    for c in 0..nb {
                        mat[(o + r) * nt + o + c] += mbuf[r * nb + c];
                    }
                }
                for j in 0..fl.n {
                    mat[(o + 6 + j) * nt + o + 6 + j] += ck * fl.k[j] + cv * fl.c[j];
                }
                continue;
            }
            let m = self.inertia[b].mass_matrix(&self.kin[b]);
            add6(mat, b, b, &m, 1.0);
        }
        self.mbuf = mbuf;
        if cv != 0.0 || ck != 0.0 {
            for k in 0..LEGS {
                let sp = self.spring_eval(k);
                let (im, ir) = (self.legs[k].bodies[0], self.legs[k].bodies[1]);
                let w = ck * sp.df_ds + cv * sp.df_dsdot;
                let (nm, nr) = (self.mc[im].n, self.mc[ir].n);
                // Gradient entries: 12 rigid (main, rod), then the modal ones.
                let idx = |i: usize| {
                    if i < 6 {
                        off[im] + i
                    } else if i < 12 {
                        off[ir] + i - 6
                    } else if i < 12 + nm {
                        off[im] + 6 + i - 12
                    } else {
                        off[ir] + 6 + i - 12 - nm
                    }
                };
                let gv = |i: usize| {
                    if i < 12 {
                        sp.grad[i]
                    } else if i < 12 + nm {
                        sp.gm[i - 12]
                    } else {
                        sp.gr[i - 12 - nm]
                    }
                };
                let ng = 12 + nm + nr;
                for a in 0..ng {
                    for b in 0..ng {
                        mat[idx(a) * nt + idx(b)] += w * gv(a) * gv(b);
                    }
                }
                let ce = self.contact_eval(k, t);
                if ce.fn_ > 0.0 || ce.dfn_dd != 0.0 || ce.dfn_ddot != 0.0 {
                    let ia = self.legs[k].bodies[2];
                    let ntc = ce.n.transpose() * ce.jc; // 1x6: d delta/dq = -ntc
                    let jcn = ce.jc.transpose() * ce.n; // 6x1
                    let jpd = ce.jp.transpose() * ce.dft_dfn; // 6x1
                    let tproj = M3::identity() - ce.n * ce.n.transpose();
                    let kmat: Matrix6<f64> = (jcn + jpd) * ntc * ce.dfn_dd;
                    let cmat: Matrix6<f64> = (jcn + jpd) * ntc * ce.dfn_ddot - ce.jp.transpose() * ce.dft_dvt * tproj * ce.jp;
                    let blk = kmat * ck + cmat * cv;
                    add6(mat, ia, ia, &blk, 1.0);
                    if ce.nm > 0 {
                        // Modal columns of the contact Jacobians (both A Phi_C): the pairs not in
                        // the 6x6 block above.
                        let oa = off[ia];
                        let nb = 6 + ce.nm;
                        let jcx = |x: usize| if x < 6 { V3::new(ce.jc[(0, x)], ce.jc[(1, x)], ce.jc[(2, x)]) } else { ce.jm[x - 6] };
                        let jpx = |x: usize| if x < 6 { V3::new(ce.jp[(0, x)], ce.jp[(1, x)], ce.jp[(2, x)]) } else { ce.jm[x - 6] };
                        let wn = ck * ce.dfn_dd + cv * ce.dfn_ddot;
                        let dtp = ce.dft_dvt * tproj;
                        for x in 0..nb {
                            for y in 0..nb {
                                if x < 6 && y < 6 {
                                    continue;
                                }
                                let val = (ce.n.dot(&jcx(x)) + ce.dft_dfn.dot(&jpx(x))) * ce.n.dot(&jcx(y)) * wn - cv * jpx(x).dot(&(dtp * jpx(y)));
                                mat[(oa + x) * nt + oa + y] += val;
                            }
                        }
                    }
                }
            }
        }
        for j in 0..self.active.len() {
            let fr = self.full_rows[self.active[j]];
            let (oi, oj) = (off[fr.bi], off[fr.bj]);
            if fr.modes.is_rigid() {
                let ev = fr.row.eval(&self.kin[fr.bi], &self.kin[fr.bj], false);
                for c in 0..6 {
                    mat[(n + j) * nt + oi + c] += ev.ji[c];
                    mat[(n + j) * nt + oj + c] += ev.jj[c];
                    mat[(oi + c) * nt + n + j] += ev.ji[c];
                    mat[(oj + c) * nt + n + j] += ev.jj[c];
                }
            } else {
                let fe = self.row_eval(&fr, false);
                for c in 0..6 {
                    mat[(n + j) * nt + oi + c] += fe.ev.ji[c];
                    mat[(n + j) * nt + oj + c] += fe.ev.jj[c];
                    mat[(oi + c) * nt + n + j] += fe.ev.ji[c];
                    mat[(oj + c) * nt + n + j] += fe.ev.jj[c];
                }
                for c in 0..self.mc[fr.bi].n {
                    mat[(n + j) * nt + oi + 6 + c] += fe.mi[c];
                    mat[(oi + 6 + c) * nt + n + j] += fe.mi[c];
                }
                for c in 0..self.mc[fr.bj].n {
                    mat[(n + j) * nt + oj + 6 + c] += fe.mj[c];
                    mat[(oj + 6 + c) * nt + n + j] += fe.mj[c];
                }
            }
        }
    }
    fn gamma(&mut self, _t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        self.update_kin(q, v);
        for j in 0..self.active.len() {
            let fr = self.full_rows[self.active[j]];
            out[j] = if fr.modes.is_rigid() { self.active_row(j, true).1.gamma } else { self.row_eval(&fr, true).ev.gamma };
        }
    }
    /// Rigid coordinates: 1 (m, rad). Modal coordinate `j` of a flexible body: the largest
    /// displacement per unit coordinate of its interface nodes, `max_p |Phi_p e_j|` (m), so that
    /// the tolerance is a deflection in metres at the joints, as it is a displacement for the
    /// rigid coordinates (a mass-normalised coordinate is ~ 1/sqrt(m_part) m per unit).
    fn error_weights(&self, w: &mut [f64]) {
        w.fill(1.0);
        for b in 0..BODIES {
            if let Some(p) = self.flex_part_of(b) {
                let o = self.off[b] + 6;
                for j in 0..p.n_modes() {
                    let m = p.interface.iter().map(|ip| ip.phi.column(j).norm()).fold(0.0f64, f64::max);
                    w[o + j] = m;
                }
            }
        }
    }
    fn n_events(&self) -> usize {
        LEGS
    }
    fn events(&mut self, t: f64, q: &[f64], v: &[f64], g: &mut [f64], gdot: &mut [f64]) {
        self.update_kin(q, v);
        for k in 0..LEGS {
            let ce = self.contact_eval(k, t);
            g[k] = ce.delta;
            gdot[k] = ce.delta_dot;
        }
    }
    /// The energy ledger's residual over the step, relative to `tol * energy_scale`: a step that
    /// does not close the energy balance is retaken smaller. (This resolves the contacts' first
    /// tens of microseconds, where the damping stops the footpad, which the position test
    /// alone passes over; elsewhere the position test is the stricter.)
    fn step_error(&mut self, s0: &StepState, s1: &StepState, tol: f64) -> f64 {
        let a = self.terms_at(s0);
        self.update_kin(&s1.q, &s1.v);
        let b = self.ledger_terms(s1.t);
        Self::remember(&mut self.trial_memo, s1, b);
        Self::step_residual(&a, &b, s1.t - s0.t).abs() / (STEP_ENERGY_FACTOR * tol * self.ledger.energy_scale)
    }
    fn accept(&mut self, s0: &StepState, s1: &StepState) {
        self.ledger_step(s0, s1);
    }
}

