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
    /// Time from which `command` and `rate` hold, s.
    pub t_ref: f64,
    /// Time derivatives of the command (orders 1..=3) at `t_ref` (input interpolation, issue 12
    /// item 3): the command at `t` is `command + sum_k rate[k-1] (t - t_ref)^k / k!`, never
    /// below 0. All zero: held.
    pub rate: [f64; INPUT_ORDERS],
}

/// Highest order of the input derivatives the environment follows (`fmi2SetRealInputDerivatives`).
pub const INPUT_ORDERS: usize = 3;

/// `sum_k c[k-1] dt^k / k!` for k = 1..=N (Horner), and 0 without an evaluation when all are 0
/// (so that held inputs stay bit-identical to the model without input derivatives).
#[inline]
fn taylor_tail<const N: usize>(c: &[f64; N], dt: f64) -> f64 {
    if c.iter().all(|&x| x == 0.0) {
        return 0.0;
    }
    let mut acc = 0.0;
    for k in (1..=N).rev() {
        acc = (acc + c[k - 1]) * dt / k as f64;
    }
    acc
}

impl ThrustState {
    /// A held command from `t_ref` (no derivatives).
    pub fn held(mode: i32, t0: f64, command: f64, t_ref: f64) -> ThrustState {
        ThrustState { mode, t0, command, cutoff: None, t_ref, rate: [0.0; INPUT_ORDERS] }
    }
    /// The commanded thrust at `t` (its polynomial from `t_ref`, clamped at 0), N.
    #[inline]
    pub fn command_at(&self, t: f64) -> f64 {
        let tail = taylor_tail(&self.rate, t - self.t_ref);
        if tail == 0.0 {
            self.command
        } else {
            (self.command + tail).max(0.0)
        }
    }
    /// Thrust acting at time `t`, N.
    pub fn thrust(&self, profile: &ThrustProfile, t: f64) -> f64 {
        match self.mode {
            1 => self.t0 * profile.f(t),
            2 => match self.cutoff {
                Some((tc, tv)) => tv * profile.f(t - tc),
                None => self.command_at(t),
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
    /// Higher coefficients of the origin's motion (input interpolation, issue 12 item 3):
    /// `hi[j]` is the time derivative of order `j + 2` of the origin's position at `t_ref`, so
    /// that `o(t) = pos + vel dt + sum_j hi[j] dt^(j+2) / (j+2)!` and the deck's velocity is
    /// its time derivative. All zero: the motion with a constant twist.
    pub hi: [V3; INPUT_ORDERS],
}

impl Default for Deck {
    fn default() -> Self {
        Deck { t_ref: 0.0, pos: V3::zeros(), rot: M3::identity(), vel: V3::zeros(), omega: V3::zeros(), hi: [V3::zeros(); INPUT_ORDERS] }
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
            hi: [V3::zeros(); INPUT_ORDERS],
        }
    }
    /// Whether the origin moves with more than its constant velocity.
    #[inline]
    fn accelerates(&self) -> bool {
        self.hi.iter().any(|h| *h != V3::zeros())
    }
    /// Position of the origin at `t`.
    #[inline]
    pub fn origin(&self, t: f64) -> V3 {
        let dt = t - self.t_ref;
        let o = self.pos + self.vel * dt;
        if !self.accelerates() {
            return o;
        }
        // sum_j hi[j] dt^(j+2) / (j+2)! = dt * sum_{k>=1} hi[k-1] dt^k / (k+1)!, by Horner.
        let mut acc = V3::zeros();
        for k in (1..=INPUT_ORDERS).rev() {
            acc = (acc + self.hi[k - 1]) * (dt / (k + 1) as f64);
        }
        o + acc * dt
    }
    /// Velocity of the origin at `t` (the time derivative of [`origin`](Self::origin)).
    #[inline]
    pub fn velocity(&self, t: f64) -> V3 {
        if !self.accelerates() {
            return self.vel;
        }
        let dt = t - self.t_ref;
        let mut acc = V3::zeros();
        for k in (1..=INPUT_ORDERS).rev() {
            acc = (acc + self.hi[k - 1]) * (dt / k as f64);
        }
        self.vel + acc
    }
    /// Origin and unit normal at time `t`.
    #[inline]
    pub fn plane(&self, t: f64) -> (V3, V3) {
        let dt = t - self.t_ref;
        let o = self.origin(t);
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
        // The origin's polynomial re-centred at `t`: the coefficient of order m there is
        // sum_{j >= m} c_j dt^(j-m) / (j-m)!.
        let c: [V3; INPUT_ORDERS + 2] = std::array::from_fn(|j| match j {
            0 => self.pos,
            1 => self.vel,
            _ => self.hi[j - 2],
        });
        let mut hi = [V3::zeros(); INPUT_ORDERS];
        if self.accelerates() {
            for (m, h) in hi.iter_mut().enumerate() {
                let m = m + 2;
                let (mut f, mut sum) = (1.0, V3::zeros());
                for (i, cj) in c.iter().enumerate().skip(m) {
                    if i > m {
                        f *= dt / (i - m) as f64;
                    }
                    sum += cj * f;
                }
                *h = sum;
            }
        }
        Deck { t_ref: t, pos: self.origin(t), rot, vel: self.velocity(t), omega: self.omega, hi }
    }
    /// Velocity of the deck point at global position `x` at time `t`.
    #[inline]
    pub fn point_velocity(&self, t: f64, x: &V3) -> V3 {
        let (o, _) = self.plane(t);
        self.velocity(t) + self.omega.cross(&(x - o))
    }
}
