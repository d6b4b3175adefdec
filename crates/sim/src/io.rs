//! Plain data exchanged with a [`crate::Simulation`]: the run parameters, the time-varying
//! inputs and the outputs. Names follow `shared/spec/interface.md`; this module is the single Rust
//! spelling of that contract (the FMI variable table maps onto these fields).

/// The tolerances the integrator can work with (`solver.tolerance`, inclusive). Measured on the
/// reference landing (1 s, 1 ms steps): with 1e-11 the flexible model's first step fails (with
/// 1e-12 already in the first 20 ms, the rigid model's with 1e-13), 1e-10 completes it (rigid
/// 15 373 internal steps, flexible 91 500); above 0.1 the loads are wrong by a factor (0.5: peak
/// FnTotal 8.9e5 N instead of 3.06e5 N).
pub const TOLERANCE_RANGE: (f64, f64) = (1e-10, 0.1);

/// Parameters fixed at initialisation that are not part of the vehicle description
/// (the physical model parameters — contact, friction, wind model, thrust profile — live in
/// [`touchdown_model::vehicle::Vehicle`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RunParams {
    /// 0 = custom, 1..=6 = the paper's cases (already applied when a `Simulation` sees this).
    pub case: i32,
    /// Deformation modes per flexible body (0 = rigid).
    pub modes: i32,
    /// CoM velocity at t = 0 in G, m/s (`vz < 0` descending).
    pub init_v: [f64; 3],
    /// Attitude at t = 0, degrees: yaw, pitch, roll (vehicle.md section 1).
    pub init_yaw_deg: f64,
    pub init_pitch_deg: f64,
    pub init_roll_deg: f64,
    /// Angular velocity at t = 0 in G, deg/s.
    pub init_w_deg: [f64; 3],
    /// Gap between the lowest footpad sphere and the deck plane at t = 0, m (the vehicle is placed
    /// relative to the deck pose of the initial inputs).
    pub init_clearance: f64,
    /// 0 = none, 1 = aftereffect from t = 0 with `thrust_t0`, 2 = commanded until cut-off.
    pub thrust_mode: i32,
    /// Thrust at cut-off for mode 1, N.
    pub thrust_t0: f64,
    /// Apply the wind load.
    pub wind_enable: bool,
    /// Local error tolerance of the integrator.
    pub solver_tolerance: f64,
    /// Largest internal step, s.
    pub solver_max_step: f64,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            case: 0,
            modes: 3,
            init_v: [0.0, 0.0, -1.8],
            init_yaw_deg: 0.0,
            init_pitch_deg: 0.0,
            init_roll_deg: 0.0,
            init_w_deg: [0.0; 3],
            init_clearance: 0.0,
            thrust_mode: 0,
            thrust_t0: 92020.0,
            wind_enable: false,
            solver_tolerance: 1e-6,
            solver_max_step: 1e-2,
        }
    }
}

/// Time-varying inputs (held over a communication step; the deck moves on with its twist).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// Thrust along +z_B while `thrust_mode == 2` and before cut-off, N.
    pub thrust_command: f64,
    /// Engine cut-off command; its rising edge starts the aftereffect.
    pub thrust_cutoff: bool,
    /// Deck-frame origin in G, m.
    pub deck_pos: [f64; 3],
    /// Deck attitude (roll, pitch, yaw), rad: `R_GD = R_x(roll) R_y(pitch) R_z(yaw)`.
    pub deck_rpy: [f64; 3],
    /// Deck-origin velocity in G, m/s.
    pub deck_vel: [f64; 3],
    /// Deck angular velocity in G, rad/s.
    pub deck_omega: [f64; 3],
    /// Mean wind speed, m/s.
    pub wind_speed: f64,
    /// Azimuth in G towards which the wind blows, deg (180 = towards -x).
    pub wind_direction_deg: f64,
}

impl Inputs {
    /// Every field zero (not the defaults: no wind, the wind from 0 deg): the seed of one input's
    /// change for `Simulation::input_sensitivity`.
    pub const ZERO: Inputs = Inputs {
        thrust_command: 0.0,
        thrust_cutoff: false,
        deck_pos: [0.0; 3],
        deck_rpy: [0.0; 3],
        deck_vel: [0.0; 3],
        deck_omega: [0.0; 3],
        wind_speed: 0.0,
        wind_direction_deg: 0.0,
    };
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            thrust_command: 0.0,
            thrust_cutoff: false,
            deck_pos: [0.0; 3],
            deck_rpy: [0.0; 3],
            deck_vel: [0.0; 3],
            deck_omega: [0.0; 3],
            wind_speed: 10.0,
            wind_direction_deg: 180.0,
        }
    }
}

/// Highest order of the input derivatives a [`crate::Simulation`] follows.
pub const INPUT_DERIVATIVE_ORDER: usize = touchdown_model::lander::INPUT_ORDERS;

/// Time derivatives of the continuous inputs at the time they are set (input interpolation,
/// `fmi2SetRealInputDerivatives`): `[order - 1][axis]`. Between two settings an input follows
/// `u(t) = u(t0) + sum_k u^(k)(t0) (t - t0)^k / k!` from the time `t0` of the last setting (of
/// values or derivatives). All zero (the default): held inputs (the deck moves on with its twist).
///
/// The deck's origin follows one polynomial per axis whose coefficient of order `k` is
/// `deck_pos[k-1]` when that is non-zero, else the twist's: `deck.v` itself for `k = 1`,
/// `deck_vel[k-2]` for `k >= 2`; the deck's velocity is the time derivative of that polynomial
/// (so pose and twist stay consistent whichever of them the master differentiates; a master
/// that gives both consistently gets the same motion either way). The deck's attitude, angular
/// velocity and the wind have no derivatives (held over a step; the rotation still turns with
/// `deck.w`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InputDerivatives {
    pub thrust_command: [f64; INPUT_DERIVATIVE_ORDER],
    pub deck_pos: [[f64; 3]; INPUT_DERIVATIVE_ORDER],
    pub deck_vel: [[f64; 3]; INPUT_DERIVATIVE_ORDER],
}

impl InputDerivatives {
    /// Whether every derivative is zero (held inputs).
    pub fn is_zero(&self) -> bool {
        *self == InputDerivatives::default()
    }
}

/// Outputs of one leg (`leg[k].*`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegOutputs {
    pub fn_: f64,
    pub ft: f64,
    pub penetration: f64,
    pub in_contact: bool,
    /// Footpad sphere centre in G.
    pub foot: [f64; 3],
    pub stroke: f64,
    pub stroke_rate: f64,
    pub spring_force: f64,
    pub impulse: f64,
    pub main_joint_force: f64,
    pub aux_joint_force: f64,
    pub foot_joint_force: f64,
    pub bottomed: bool,
    /// Largest magnitude of the main strut's modal tip deflection so far, m (0 when rigid).
    pub peak_deflection: f64,
    /// Contact normal force averaged over the last `advance_to` (communication step): its impulse
    /// divided by its length, N (at t = 0 before any step: the instantaneous force). Unlike
    /// `fn_`, it does not change when inputs are set before the next step.
    pub fn_mean: f64,
}

/// Energy ledger, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    pub kinetic: f64,
    pub potential: f64,
    pub strain: f64,
    pub dissipated: f64,
    pub work: f64,
    pub residual: f64,
}

/// All outputs of interface.md.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    pub time: f64,
    pub body_pos: [f64; 3],
    pub body_vel: [f64; 3],
    pub body_acc: [f64; 3],
    pub body_theta: [f64; 3],
    pub body_tilt_deg: f64,
    pub body_omega: [f64; 3],
    /// Normal force of the cabin's contact with the deck (both end-cap rims), N.
    pub body_contact_fn: f64,
    pub legs: [LegOutputs; 4],
    pub fn_total: f64,
    /// Sum of the legs' `fn_mean`, N.
    pub fn_total_mean: f64,
    pub thrust: f64,
    pub stability_margin: f64,
    pub tipped_over: bool,
    /// When the vehicle tipped over (the stability margin crossed zero), s; -1 while it has not.
    pub tipped_over_time: f64,
    pub energy: Energy,
    pub solver_steps: u64,
    /// The force the lander applies to the deck (minus the footpads' and the cabin's contact
    /// forces, normal and friction), in G, N.
    pub deck_force: [f64; 3],
    /// Its moment about the deck-frame origin, in G, N m.
    pub deck_moment: [f64; 3],
}

impl Outputs {
    /// The name of the first output that is not finite (interface.md names), if any.
    pub fn first_non_finite(&self) -> Option<String> {
        let vec3 = [
            ("body.x/y/z", self.body_pos),
            ("body.vx/vy/vz", self.body_vel),
            ("body.ax/ay/az", self.body_acc),
            ("body.theta", self.body_theta),
            ("body.wx/wy/wz", self.body_omega),
            ("deck.Fx/Fy/Fz", self.deck_force),
            ("deck.Mx/My/Mz", self.deck_moment),
        ];
        for (n, v) in vec3 {
            if v.iter().any(|x| !x.is_finite()) {
                return Some(n.into());
            }
        }
        for (k, l) in self.legs.iter().enumerate() {
            let f = [
                ("Fn", l.fn_),
                ("Ft", l.ft),
                ("penetration", l.penetration),
                ("footX", l.foot[0]),
                ("footY", l.foot[1]),
                ("footZ", l.foot[2]),
                ("stroke", l.stroke),
                ("strokeRate", l.stroke_rate),
                ("springForce", l.spring_force),
                ("impulse", l.impulse),
                ("mainJointForce", l.main_joint_force),
                ("auxJointForce", l.aux_joint_force),
                ("footJointForce", l.foot_joint_force),
                ("peakDeflection", l.peak_deflection),
                ("FnMean", l.fn_mean),
            ];
            if let Some((n, _)) = f.iter().find(|(_, x)| !x.is_finite()) {
                return Some(format!("leg[{}].{n}", k + 1));
            }
        }
        let e = &self.energy;
        let f = [
            ("time", self.time),
            ("body.tilt", self.body_tilt_deg),
            ("FnTotal", self.fn_total),
            ("FnTotalMean", self.fn_total_mean),
            ("thrust.T", self.thrust),
            ("stability.margin", self.stability_margin),
            ("energy.kinetic", e.kinetic),
            ("energy.potential", e.potential),
            ("energy.strain", e.strain),
            ("energy.dissipated", e.dissipated),
            ("energy.work", e.work),
            ("energy.residual", e.residual),
        ];
        f.iter().find(|(_, x)| !x.is_finite()).map(|(n, _)| n.to_string())
    }
}
