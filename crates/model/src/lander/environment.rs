//! The lander's environment within a step: the deck (pose and twist) and the thrust state.
use touchdown_core::fmath;
use touchdown_core::forces::ThrustProfile;
use touchdown_core::math::{rot_x, rot_y, rot_z, M3, V3};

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
            let (s, c) = fmath::sin_cos(w * dt);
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
            let (s, c) = fmath::sin_cos(w * dt);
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
