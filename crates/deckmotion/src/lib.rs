//! touchdown-deckmotion: the motion of a landing point on a ship's deck, in touchdown's frames and
//! units, for the deck inputs of touchdown.fmu (docs/deck-landing.md).
//!
//! Two modes:
//! - **waves**: a directional sea (JONSWAP with DNV's peak-shape parameter or Pierson-Moskowitz,
//!   cos-2s or cos^n spreading, [`spectrum`]) discretised into `N` frequencies x `M` directions;
//!   each component has a random frequency within its frequency bin and a random phase
//!   ([`prng::SplitMix64`] from the seed), amplitude `sqrt(2 S(w) dw D_j)`, and moves the ship's CG
//!   through the ship's RAOs ([`rao`]) at its encounter frequency `w_e = w - w^2 U cos(beta) / g`;
//!   a start ramp `(1 - cos(pi t / T_ramp)) / 2` brings the motion in smoothly;
//! - **replay**: a measured record of the six motions of the CG, interpolated by natural cubic
//!   splines ([`replay`]).
//!
//! In both, the angles are touchdown's Cardan 1-2-3 angles (`R_GD = R_x(roll) R_y(pitch) R_z(yaw)`,
//! the linear ship motions' roll, pitch and yaw taken as these angles), the angular velocity is the
//! exact `omega = K(theta) theta_dot` of that parametrisation, and the deck point at the lever arm
//! `r` (ship axes) from the CG moves rigidly with the ship: `p = p_CG + R r - r` (G's origin at the
//! deck point's mean position), `v = v_CG + omega x R r`, `a = a_CG + alpha x R r + omega x (omega x
//! R r)`. G: z up, x along the ship's bow at its mean heading, moving with the ship's mean speed.
//!
//! No I/O here except [`file`], which reads the RAO and replay files named by the parameters.
//! [`DeckMotion::sample`] allocates nothing.
#![forbid(unsafe_code)]

pub mod config;
pub mod file;
pub mod prng;
pub mod rao;
pub mod replay;
pub mod spectrum;
pub mod vars;

use rao::{Barge, RaoSource, C64};
use replay::{CubicSpline, Record};
use spectrum::{SpectrumKind, Spreading, WaveSpectrum};

/// Gravity, m/s^2 (touchdown's value: vehicle.md section 1).
pub const G: f64 = 9.81;

/// The pure-Rust libm's functions as methods, so the motion is the same on every platform (the
/// standard library's `exp`, `sin`, ... call the platform's C library, whose last bits differ).
pub(crate) trait Lm {
    fn lexp(self) -> f64;
    fn lcos(self) -> f64;
    fn lsin(self) -> f64;
    fn lln(self) -> f64;
    fn lpow(self, y: f64) -> f64;
    fn latan2(self, x: f64) -> f64;
    fn lhypot(self, y: f64) -> f64;
}

impl Lm for f64 {
    fn lexp(self) -> f64 {
        libm::exp(self)
    }
    fn lcos(self) -> f64 {
        libm::cos(self)
    }
    fn lsin(self) -> f64 {
        libm::sin(self)
    }
    fn lln(self) -> f64 {
        libm::log(self)
    }
    fn lpow(self, y: f64) -> f64 {
        libm::pow(self, y)
    }
    fn latan2(self, x: f64) -> f64 {
        libm::atan2(self, x)
    }
    fn lhypot(self, y: f64) -> f64 {
        libm::hypot(self, y)
    }
}

/// An error of the parameters or of a file, naming the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeckError {
    /// A parameter is out of its range.
    #[error("parameter `{name}`: {msg}")]
    Param { name: String, msg: String },
    /// An RAO table is malformed (`line` 0: the file as a whole).
    #[error("RAO file {file}, line {line}: {msg}")]
    Rao { file: String, line: usize, msg: String },
    /// A replay record is malformed (`line` 0: the file as a whole).
    #[error("replay file {file}, line {line}: {msg}")]
    Replay { file: String, line: usize, msg: String },
    /// A file could not be read.
    #[error("cannot read {path}: {msg}")]
    Io { path: String, msg: String },
}

impl DeckError {
    pub(crate) fn param(name: &str, msg: impl Into<String>) -> DeckError {
        DeckError::Param { name: name.to_string(), msg: msg.into() }
    }
}

/// Where the motion comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// The directional sea and the RAOs.
    Waves,
    /// A measured record.
    Replay(Record),
}

/// Every parameter of the deck motion (the defaults are those of crates/deckmotion/variables.toml).
#[derive(Clone, Debug, PartialEq)]
pub struct DeckParams {
    pub source: Source,
    pub spectrum: SpectrumKind,
    /// Significant wave height, m.
    pub hs: f64,
    /// Peak period, s.
    pub tp: f64,
    /// JONSWAP peak-shape parameter, 0 = DNV's value.
    pub gamma: f64,
    /// Mean wave direction relative to the bow (towards which the waves travel), deg.
    pub heading_deg: f64,
    pub spreading: Spreading,
    /// Frequencies per direction.
    pub n_freq: usize,
    /// Directions (spread seas).
    pub n_dir: usize,
    /// Frequency range of the components, rad/s (0 = automatic: 0.4 and 5 x the peak frequency).
    pub omega_min: f64,
    pub omega_max: f64,
    pub seed: u64,
    /// Ship speed, m/s.
    pub speed: f64,
    pub rao: RaoSource,
    /// Deck point from the CG in ship axes, m.
    pub lever: [f64; 3],
    /// Start ramp duration, s (0 = none).
    pub ramp: f64,
    /// Motion time at t = 0, s.
    pub time_offset: f64,
}

/// The default barge [assumed] (rao::Barge).
pub const DEFAULT_BARGE: Barge = Barge { length: 90.0, beam: 50.0, draft: 4.0, kg: 6.0 };

impl Default for DeckParams {
    fn default() -> Self {
        DeckParams {
            source: Source::Waves,
            spectrum: SpectrumKind::Jonswap,
            hs: 2.5,
            tp: 8.0,
            gamma: 0.0,
            heading_deg: 180.0,
            spreading: Spreading::CosN(4.0),
            n_freq: 100,
            n_dir: 15,
            omega_min: 0.0,
            omega_max: 0.0,
            seed: 1,
            speed: 0.0,
            rao: RaoSource::Barge(DEFAULT_BARGE),
            lever: [0.0, 0.0, 1.0],
            ramp: 20.0,
            time_offset: 0.0,
        }
    }
}

/// The most components a sea may have (the cost of a sample grows with them).
pub const MAX_COMPONENTS: usize = 100_000;

impl DeckParams {
    /// The frequency range in force, rad/s.
    pub fn omega_range(&self) -> (f64, f64) {
        let wp = 2.0 * std::f64::consts::PI / self.tp;
        let lo = if self.omega_min == 0.0 { 0.4 * wp } else { self.omega_min };
        let hi = if self.omega_max == 0.0 { 5.0 * wp } else { self.omega_max };
        (lo, hi)
    }

    /// Check every parameter (the error names it).
    pub fn validate(&self) -> Result<(), DeckError> {
        let pos = |n: &str, v: f64, unit: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DeckError::param(n, format!("must be > 0 {unit}, got {v}")))
            }
        };
        let fin = |n: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(DeckError::param(n, format!("must be finite, got {v}")))
            }
        };
        for (n, v) in [("lever.x", self.lever[0]), ("lever.y", self.lever[1]), ("lever.z", self.lever[2]), ("time.offset", self.time_offset)] {
            fin(n, v)?;
        }
        if !(self.ramp.is_finite() && self.ramp >= 0.0) {
            return Err(DeckError::param("ramp", format!("must be >= 0 s, got {}", self.ramp)));
        }
        if let Source::Replay(_) = self.source {
            return Ok(());
        }
        pos("sea.Hs", self.hs, "m")?;
        pos("sea.Tp", self.tp, "s")?;
        // DNV-RP-C205 3.5.5.1: JONSWAP is a reasonable model for 3.6 < Tp/sqrt(Hs) < 5; beyond
        // the steepness limit of breaking waves (Hs/Lp > 1/7 with Lp = g Tp^2 / 2 pi) no sea exists.
        let lp = G * self.tp * self.tp / (2.0 * std::f64::consts::PI);
        if self.hs > lp / 7.0 {
            return Err(DeckError::param(
                "sea.Hs",
                format!("{} m is steeper than breaking waves allow for Tp = {} s (Hs <= g Tp^2 / (14 pi) = {:.2} m)", self.hs, self.tp, lp / 7.0),
            ));
        }
        if self.spectrum == SpectrumKind::Jonswap && self.gamma != 0.0 && !(1.0..=7.0).contains(&self.gamma) {
            return Err(DeckError::param("sea.gamma", format!("must be in [1, 7] (or 0 for DNV's value), got {}", self.gamma)));
        }
        fin("sea.heading", self.heading_deg)?;
        match self.spreading {
            Spreading::None => {}
            Spreading::Cos2s(e) | Spreading::CosN(e) => {
                if !(1.0..=100.0).contains(&e) {
                    return Err(DeckError::param("sea.spreadingExponent", format!("must be in [1, 100], got {e}")));
                }
                if self.n_dir < 15 {
                    return Err(DeckError::param("sea.directions", format!("a spread sea needs at least 15 directions, got {}", self.n_dir)));
                }
            }
        }
        if self.n_freq < 50 {
            return Err(DeckError::param("sea.frequencies", format!("at least 50 frequencies are needed, got {}", self.n_freq)));
        }
        let dirs = if self.spreading == Spreading::None { 1 } else { self.n_dir };
        if self.n_freq.saturating_mul(dirs) > MAX_COMPONENTS {
            return Err(DeckError::param("sea.frequencies", format!("{} x {dirs} components exceed the limit of {MAX_COMPONENTS}", self.n_freq)));
        }
        let (lo, hi) = self.omega_range();
        if !(lo.is_finite() && lo > 0.0) {
            return Err(DeckError::param("sea.omegaMin", format!("must be > 0 rad/s (or 0 for automatic), got {lo}")));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(DeckError::param("sea.omegaMax", format!("must be above sea.omegaMin ({lo} rad/s), got {hi}")));
        }
        if !(self.speed.is_finite() && self.speed.abs() <= 20.0) {
            return Err(DeckError::param("ship.speed", format!("must be within +-20 m/s, got {}", self.speed)));
        }
        if let RaoSource::Barge(b) = &self.rao {
            b.validate()?;
        }
        Ok(())
    }
}

/// The deck point's motion at one instant, in G (touchdown's deck inputs and more).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeckSample {
    pub t: f64,
    /// Deck point (the deck frame's origin), m.
    pub pos: [f64; 3],
    /// Cardan 1-2-3 angles (roll, pitch, yaw), rad.
    pub rpy: [f64; 3],
    /// Their time derivatives, rad/s.
    pub rpy_rate: [f64; 3],
    /// Deck-point velocity, m/s.
    pub vel: [f64; 3],
    /// Angular velocity in G, rad/s.
    pub omega: [f64; 3],
    /// Deck-point acceleration, m/s^2.
    pub acc: [f64; 3],
    /// Angular acceleration in G, rad/s^2.
    pub alpha: [f64; 3],
    /// Wave elevation at the CG, m (0 in replay).
    pub wave_elevation: f64,
}

/// One wave component: encounter frequency and the complex amplitudes of the six motions and of
/// the wave elevation at the CG (`x(t) = Re(c e^{i w_e t})`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Component {
    /// Wave frequency, rad/s.
    pub w: f64,
    /// Encounter frequency, rad/s.
    pub we: f64,
    /// Direction of travel relative to the bow, rad.
    pub beta: f64,
    /// Amplitude, m.
    pub a: f64,
    /// Motions 0..6 and the wave elevation (index 6).
    pub c: [C64; 7],
}

#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per DeckMotion
enum Kind {
    Waves(Vec<Component>),
    Replay([CubicSpline; 6]),
}

/// A deck motion, built once from its parameters; [`DeckMotion::sample`] gives the motion at any
/// time, allocation-free.
#[derive(Clone, Debug)]
pub struct DeckMotion {
    kind: Kind,
    lever: [f64; 3],
    ramp: f64,
    time_offset: f64,
    time_range: Option<(f64, f64)>,
    gamma: f64,
}

impl DeckMotion {
    /// Build the motion (checks the parameters first).
    pub fn new(p: &DeckParams) -> Result<DeckMotion, DeckError> {
        p.validate()?;
        let (kind, range, gamma) = match &p.source {
            Source::Replay(rec) => (Kind::Replay(rec.splines()), Some((rec.time[0], *rec.time.last().unwrap())), 0.0),
            Source::Waves => {
                let spec = WaveSpectrum::new(p.spectrum, p.hs, p.tp, p.gamma);
                let (lo, hi) = p.omega_range();
                let dw = (hi - lo) / p.n_freq as f64;
                let (dirs, weights) = p.spreading.discretise(p.n_dir);
                let mean = p.heading_deg.to_radians();
                let mut rng = prng::SplitMix64::new(p.seed);
                let mut comps = Vec::with_capacity(p.n_freq * dirs.len());
                for i in 0..p.n_freq {
                    for (j, &d) in dirs.iter().enumerate() {
                        // documented order of the random numbers: per component (frequency-major),
                        // first its place in the frequency bin, then its phase
                        let u = rng.next_f64();
                        let phase = 2.0 * std::f64::consts::PI * rng.next_f64();
                        let w = lo + (i as f64 + u) * dw;
                        let beta = mean + d;
                        let a = (2.0 * spec.density(w) * dw * weights[j]).sqrt();
                        let we = w - w * w * p.speed * beta.lcos() / G;
                        let h = p.rao.eval(w, we, beta);
                        let z = C64::polar(a, phase);
                        let mut c = [C64::default(); 7];
                        for m in 0..6 {
                            c[m] = h[m] * z;
                        }
                        c[6] = z;
                        comps.push(Component { w, we, beta, a, c });
                    }
                }
                (Kind::Waves(comps), None, spec.gamma)
            }
        };
        Ok(DeckMotion { kind, lever: p.lever, ramp: p.ramp, time_offset: p.time_offset, time_range: range, gamma })
    }

    /// The wave components (empty in replay).
    pub fn components(&self) -> &[Component] {
        match &self.kind {
            Kind::Waves(c) => c,
            Kind::Replay(_) => &[],
        }
    }

    /// The JONSWAP peak-shape parameter in force (0 in replay).
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The record's time range in motion time (replay), outside which the motion is held.
    pub fn time_range(&self) -> Option<(f64, f64)> {
        self.time_range
    }

    /// The six motions of the CG and the wave elevation (index 6) at simulation time `t`: values,
    /// first and second time derivatives (ramp included).
    pub fn ship_motion(&self, t: f64) -> ([f64; 7], [f64; 7], [f64; 7]) {
        let tau = t + self.time_offset;
        let mut x = [0.0; 7];
        let mut v = [0.0; 7];
        let mut a = [0.0; 7];
        match &self.kind {
            Kind::Replay(s) => {
                for m in 0..6 {
                    (x[m], v[m], a[m]) = s[m].eval(tau);
                }
            }
            Kind::Waves(comps) => {
                for c in comps {
                    let ph = c.we * tau;
                    let (s, co) = (ph.lsin(), ph.lcos());
                    let w2 = c.we * c.we;
                    for m in 0..7 {
                        let (re, im) = (c.c[m].re, c.c[m].im);
                        let val = re * co - im * s;
                        x[m] += val;
                        v[m] -= c.we * (re * s + im * co);
                        a[m] -= w2 * val;
                    }
                }
                if self.ramp > 0.0 && tau < self.ramp {
                    let (r, dr, ddr) = if tau <= 0.0 {
                        (0.0, 0.0, 0.0)
                    } else {
                        let k = std::f64::consts::PI / self.ramp;
                        (0.5 * (1.0 - (k * tau).lcos()), 0.5 * k * (k * tau).lsin(), 0.5 * k * k * (k * tau).lcos())
                    };
                    for m in 0..7 {
                        let (x0, v0, a0) = (x[m], v[m], a[m]);
                        x[m] = r * x0;
                        v[m] = dr * x0 + r * v0;
                        a[m] = ddr * x0 + 2.0 * dr * v0 + r * a0;
                    }
                }
            }
        }
        (x, v, a)
    }

    /// The deck point's motion at simulation time `t`.
    pub fn sample(&self, t: f64) -> DeckSample {
        let (x, v, a) = self.ship_motion(t);
        let (ph, th, ps) = (x[3], x[4], x[5]);
        let (dph, dth, dps) = (v[3], v[4], v[5]);
        let (ddph, ddth, ddps) = (a[3], a[4], a[5]);
        let (sf, cf) = (ph.lsin(), ph.lcos());
        let (st, ct) = (th.lsin(), th.lcos());
        let (ss, cs) = (ps.lsin(), ps.lcos());
        // omega = e_x dph + Rx e_y dth + Rx Ry e_z dps (in G)
        let omega = [dph + dps * st, dth * cf - dps * sf * ct, dth * sf + dps * cf * ct];
        let alpha = [
            ddph + ddps * st + dps * dth * ct,
            ddth * cf - dth * dph * sf - ddps * sf * ct - dps * (dph * cf * ct - dth * sf * st),
            ddth * sf + dth * dph * cf + ddps * cf * ct - dps * (dph * sf * ct + dth * cf * st),
        ];
        // R = Rx(ph) Ry(th) Rz(ps)
        let r =
            [[ct * cs, -ct * ss, st], [cf * ss + sf * st * cs, cf * cs - sf * st * ss, -sf * ct], [sf * ss - cf * st * cs, sf * cs + cf * st * ss, cf * ct]];
        let l = self.lever;
        let rho = [
            r[0][0] * l[0] + r[0][1] * l[1] + r[0][2] * l[2],
            r[1][0] * l[0] + r[1][1] * l[1] + r[1][2] * l[2],
            r[2][0] * l[0] + r[2][1] * l[1] + r[2][2] * l[2],
        ];
        let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let wr = cross(omega, rho);
        let ar = cross(alpha, rho);
        let wwr = cross(omega, wr);
        DeckSample {
            t,
            pos: std::array::from_fn(|k| x[k] + rho[k] - l[k]),
            rpy: [ph, th, ps],
            rpy_rate: [dph, dth, dps],
            vel: std::array::from_fn(|k| v[k] + wr[k]),
            omega,
            acc: std::array::from_fn(|k| a[k] + ar[k] + wwr[k]),
            alpha,
            wave_elevation: x[6],
        }
    }
}
