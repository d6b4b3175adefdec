//! Ship response amplitude operators (RAOs): the complex response of each degree of freedom
//! (surge, sway, heave in m/m; roll, pitch, yaw in rad/m) of the ship's CG to a regular wave of
//! unit amplitude, over the wave frequency and the wave heading.
//!
//! Convention: a wave of elevation `zeta(t) = a cos(w_e t + phi)` at the CG gives the response
//! `eta_m(t) = a |H_m| cos(w_e t + phi + arg H_m)`. Headings are the direction the waves travel
//! towards, relative to the bow, counter-clockwise (180 deg = head seas, 90 deg = beam seas from
//! starboard). Ship axes: x forward, y to port, z up; roll about x, pitch about y (bow down
//! positive), yaw about z. Check values under this convention (long waves, any ship that follows the
//! surface): heave -> 1 at phase 0; pitch in head seas -> k at -90 deg; roll in beam seas -> k at
//! -90 deg (`k = w^2/g`).
//!
//! Two sources: a table (the CSV format of docs/deck-landing.md, parsed here from text; the file is
//! read by [`crate::file`]) interpolated bilinearly in frequency and heading on the complex values,
//! or the default landing barge, [`Barge`], in closed form.
use std::f64::consts::PI;

use crate::{DeckError, Lm, G};

/// Sea-water density used by the default barge, kg/m^3 [assumed].
pub const RHO: f64 = 1025.0;

/// A complex number (re, im).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct C64 {
    pub re: f64,
    pub im: f64,
}

impl C64 {
    pub fn new(re: f64, im: f64) -> C64 {
        C64 { re, im }
    }
    pub fn polar(amp: f64, phase: f64) -> C64 {
        C64 { re: amp * phase.lcos(), im: amp * phase.lsin() }
    }
    pub fn abs(self) -> f64 {
        self.re.lhypot(self.im)
    }
    pub fn arg(self) -> f64 {
        self.im.latan2(self.re)
    }
    pub fn scale(self, s: f64) -> C64 {
        C64 { re: self.re * s, im: self.im * s }
    }
}

impl std::ops::Mul for C64 {
    type Output = C64;
    fn mul(self, o: C64) -> C64 {
        C64 { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
}

impl std::ops::Add for C64 {
    type Output = C64;
    fn add(self, o: C64) -> C64 {
        C64 { re: self.re + o.re, im: self.im + o.im }
    }
}

impl std::ops::Div for C64 {
    type Output = C64;
    fn div(self, o: C64) -> C64 {
        let d = o.re * o.re + o.im * o.im;
        C64 { re: (self.re * o.re + self.im * o.im) / d, im: (self.im * o.re - self.re * o.im) / d }
    }
}

/// Names of the six degrees of freedom, in order (the CSV's column stems).
pub const DOF: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// The CSV header of an RAO table.
pub const RAO_HEADER: &str =
    "omega,heading,surge_amp,surge_phase,sway_amp,sway_phase,heave_amp,heave_phase,roll_amp,roll_phase,pitch_amp,pitch_phase,yaw_amp,yaw_phase";

/// An RAO table on a full grid of wave frequencies (ascending, rad/s) and headings (ascending, rad,
/// covering the circle: a table given over 0..180 deg is mirrored about the ship's centre plane).
#[derive(Clone, Debug, PartialEq)]
pub struct RaoTable {
    omegas: Vec<f64>,
    headings: Vec<f64>,
    /// `h[i * headings.len() + j]`: the six RAOs at `omegas[i]`, `headings[j]`.
    h: Vec<[C64; 6]>,
}

fn rao_err(source: &str, line: usize, msg: impl Into<String>) -> DeckError {
    DeckError::Rao { file: source.to_string(), line, msg: msg.into() }
}

impl RaoTable {
    /// Parse the CSV text `text` (`source`: its name, for messages). Format: `#` comment lines and
    /// blank lines ignored; the header line [`RAO_HEADER`]; then one row per (frequency, heading):
    /// omega (rad/s, > 0), heading (deg, in [0, 360)), then amplitude (m/m or rad/m, >= 0) and phase
    /// (deg) for surge, sway, heave, roll, pitch, yaw. Every frequency must appear with every heading
    /// (a full grid, at least 2 frequencies); if the largest heading is at most 180 deg, the table is
    /// completed by port-starboard symmetry (sway, roll and yaw change sign).
    pub fn parse(text: &str, source: &str) -> Result<RaoTable, DeckError> {
        let mut header_seen = false;
        let mut rows: Vec<(f64, f64, [C64; 6], usize)> = Vec::new();
        for (n, raw) in text.lines().enumerate() {
            let line = n + 1;
            let l = raw.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if !header_seen {
                let h: Vec<String> = l.split(',').map(|c| c.trim().to_string()).collect();
                if h.join(",") != RAO_HEADER {
                    return Err(rao_err(source, line, format!("the header must be `{RAO_HEADER}`, found `{l}`")));
                }
                header_seen = true;
                continue;
            }
            let cells: Vec<&str> = l.split(',').map(str::trim).collect();
            if cells.len() != 14 {
                return Err(rao_err(source, line, format!("14 columns expected, found {}", cells.len())));
            }
            let names: Vec<&str> = RAO_HEADER.split(',').collect();
            let mut v = [0.0; 14];
            for (k, c) in cells.iter().enumerate() {
                v[k] = c.parse::<f64>().map_err(|_| rao_err(source, line, format!("column `{}`: `{c}` is not a number", names[k])))?;
                if !v[k].is_finite() {
                    return Err(rao_err(source, line, format!("column `{}`: {c} is not finite", names[k])));
                }
            }
            if v[0] <= 0.0 {
                return Err(rao_err(source, line, format!("omega must be > 0 rad/s, found {}", v[0])));
            }
            if !(0.0..360.0).contains(&v[1]) {
                return Err(rao_err(source, line, format!("heading must be in [0, 360) deg, found {}", v[1])));
            }
            let mut h = [C64::default(); 6];
            for m in 0..6 {
                let amp = v[2 + 2 * m];
                if amp < 0.0 {
                    return Err(rao_err(source, line, format!("column `{}_amp`: an amplitude must be >= 0, found {amp}", DOF[m])));
                }
                h[m] = C64::polar(amp, v[3 + 2 * m].to_radians());
            }
            rows.push((v[0], v[1], h, line));
        }
        if !header_seen {
            return Err(rao_err(source, 0, format!("no header line `{RAO_HEADER}` (empty file?)")));
        }
        let mut omegas: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let mut heads: Vec<f64> = rows.iter().map(|r| r.1).collect();
        omegas.sort_by(f64::total_cmp);
        omegas.dedup();
        heads.sort_by(f64::total_cmp);
        heads.dedup();
        if omegas.len() < 2 {
            return Err(rao_err(source, 0, format!("at least 2 frequencies needed, found {}", omegas.len())));
        }
        let (ni, nj) = (omegas.len(), heads.len());
        let mut grid: Vec<Option<[C64; 6]>> = vec![None; ni * nj];
        for (w, b, h, line) in &rows {
            let i = omegas.binary_search_by(|x| x.total_cmp(w)).unwrap();
            let j = heads.binary_search_by(|x| x.total_cmp(b)).unwrap();
            if grid[i * nj + j].is_some() {
                return Err(rao_err(source, *line, format!("omega {w}, heading {b} appears twice")));
            }
            grid[i * nj + j] = Some(*h);
        }
        if let Some(k) = grid.iter().position(Option::is_none) {
            return Err(rao_err(
                source,
                0,
                format!("not a full grid: omega {} with heading {} is missing ({ni} frequencies x {nj} headings expected)", omegas[k / nj], heads[k % nj]),
            ));
        }
        let grid: Vec<[C64; 6]> = grid.into_iter().map(Option::unwrap).collect();
        let max_head = *heads.last().unwrap();
        let (headings, h) = if max_head <= 180.0 {
            // mirror: heading b -> 360 - b; sway, roll, yaw change sign
            let mut full: Vec<(f64, usize, bool)> = heads.iter().enumerate().map(|(j, &b)| (b, j, false)).collect();
            for (j, &b) in heads.iter().enumerate() {
                if b > 0.0 && b < 180.0 {
                    full.push((360.0 - b, j, true));
                }
            }
            full.sort_by(|a, b| a.0.total_cmp(&b.0));
            let nf = full.len();
            let mut h = vec![[C64::default(); 6]; ni * nf];
            for i in 0..ni {
                for (jf, &(_, j, mirrored)) in full.iter().enumerate() {
                    let mut r = grid[i * nj + j];
                    if mirrored {
                        for m in [1, 3, 5] {
                            r[m] = r[m].scale(-1.0);
                        }
                    }
                    h[i * nf + jf] = r;
                }
            }
            (full.iter().map(|f| f.0.to_radians()).collect(), h)
        } else {
            (heads.iter().map(|b| b.to_radians()).collect(), grid)
        };
        Ok(RaoTable { omegas, headings, h })
    }

    /// Frequency range of the table, rad/s.
    pub fn omega_range(&self) -> (f64, f64) {
        (self.omegas[0], *self.omegas.last().unwrap())
    }

    /// The six RAOs at wave frequency `w` (clamped to the table's range) and heading `beta` (rad,
    /// any value: periodic), bilinear on the complex values.
    pub fn eval(&self, w: f64, beta: f64) -> [C64; 6] {
        let (lo, hi) = self.omega_range();
        let w = w.clamp(lo, hi);
        let i = match self.omegas.binary_search_by(|x| x.total_cmp(&w)) {
            Ok(i) => i.min(self.omegas.len() - 2),
            Err(i) => i - 1,
        };
        let fw = (w - self.omegas[i]) / (self.omegas[i + 1] - self.omegas[i]);
        let nj = self.headings.len();
        let b = beta.rem_euclid(2.0 * PI);
        let (j0, j1, fb) = if nj == 1 {
            (0, 0, 0.0)
        } else {
            // the interval [h_j, h_j+1] containing b, wrapping from the last heading to the first
            let j = self.headings.iter().rposition(|&h| h <= b);
            match j {
                Some(j) if j + 1 < nj => (j, j + 1, (b - self.headings[j]) / (self.headings[j + 1] - self.headings[j])),
                _ => {
                    let j0 = nj - 1;
                    let span = self.headings[0] + 2.0 * PI - self.headings[j0];
                    let d = (b - self.headings[j0]).rem_euclid(2.0 * PI);
                    (j0, 0, d / span)
                }
            }
        };
        let mut out = [C64::default(); 6];
        for (m, o) in out.iter_mut().enumerate() {
            let a = self.h[i * nj + j0][m].scale((1.0 - fw) * (1.0 - fb));
            let b_ = self.h[i * nj + j1][m].scale((1.0 - fw) * fb);
            let c = self.h[(i + 1) * nj + j0][m].scale(fw * (1.0 - fb));
            let d = self.h[(i + 1) * nj + j1][m].scale(fw * fb);
            *o = a + b_ + c + d;
        }
        out
    }
}

/// The default landing barge [assumed]: a rectangular box, length `L`, beam `B`, draft `T`, CG `KG`
/// above the keel, in closed form (docs/deck-landing.md derives it):
/// - excitation: the Froude-Krylov pressure of the undisturbed wave, `rho g zeta e^{-kT}`, on the
///   flat bottom, integrated in closed form over the `L x B` rectangle (sinc functions of
///   `k L cos(beta)/2` and `k B sin(beta)/2`): heave force, roll and pitch moments;
/// - heave, roll and pitch each a one-degree-of-freedom oscillator at the encounter frequency:
///   hydrostatic restoring `C33 = rho g L B`, `C44 = rho g L B^3/12 + M g (KB - KG)`,
///   `C55 = rho g B L^3/12 + M g (KB - KG)`; inertia `M = rho L B T`, radii of gyration `0.35 B`
///   (roll) and `0.25 L` (pitch); added mass of a strip (half-circle of diameter B) with a 3-D
///   reduction of 0.6, `A33 = 0.6 rho pi B^2 L / 8`, `A55 = A33 L^2/12`, `A44 = 0.2 I44`; damping
///   ratios 0.20 (heave, pitch) and 0.15 (roll);
/// - surge and sway follow the horizontal wave-particle displacement averaged over the draft and
///   the plan, `-i cos(beta)` / `-i sin(beta)` times `sinc sinc (1 - e^{-kT})/(kT)` (a free-floating
///   body in long waves);
/// - yaw zero (its excitation is neglected).
///
/// In long waves this ship follows the surface (heave -> 1, pitch -> wave slope; roll a little above
/// the slope since KG > KB): the check values of the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barge {
    pub length: f64,
    pub beam: f64,
    pub draft: f64,
    pub kg: f64,
}

fn sinc(u: f64) -> f64 {
    if u.abs() < 1e-4 {
        1.0 - u * u / 6.0
    } else {
        u.lsin() / u
    }
}

/// d sinc / du
fn dsinc(u: f64) -> f64 {
    if u.abs() < 1e-3 {
        -u / 3.0 + u * u * u / 30.0
    } else {
        (u * u.lcos() - u.lsin()) / (u * u)
    }
}

impl Barge {
    /// The RAOs at wave frequency `w`, encounter frequency `we` (rad/s) and heading `beta` (rad).
    pub fn eval(&self, w: f64, we: f64, beta: f64) -> [C64; 6] {
        let (l, b, t) = (self.length, self.beam, self.draft);
        let k = w * w / G;
        let (cb, sb) = (beta.lcos(), beta.lsin());
        let (ux, uy) = (k * l * cb / 2.0, k * b * sb / 2.0);
        let att = (-k * t).lexp();
        let rg = RHO * G;
        let m = RHO * l * b * t;
        let kb = t / 2.0;
        // Froude-Krylov: F3 = rg att Int Int e^{-i k (x cb + y sb)} dx dy; with the plan integrals
        // Int e^{-i kappa x} dx = L sinc(kappa L/2) and Int x e^{-i kappa x} dx = i L (L/2) sinc'(kappa L/2)
        let ix0 = l * sinc(ux);
        let iy0 = b * sinc(uy);
        let ix1 = C64::new(0.0, l * l / 2.0 * dsinc(ux));
        let iy1 = C64::new(0.0, b * b / 2.0 * dsinc(uy));
        let f3 = C64::new(rg * att * ix0 * iy0, 0.0);
        // roll: M4 = + Int y dF; pitch: M5 = - Int x dF
        let m4 = iy1.scale(rg * att * ix0);
        let m5 = ix1.scale(-rg * att * iy0);
        let wd = we.abs();
        let osc = |c: f64, inertia: f64, zeta: f64| -> C64 {
            let bdamp = 2.0 * zeta * (c * inertia).sqrt();
            C64::new(c - wd * wd * inertia, wd * bdamp)
        };
        let a33 = 0.6 * RHO * PI * b * b * l / 8.0;
        let c33 = rg * l * b;
        let i44 = m * (0.35 * b).powi(2);
        let c44 = rg * l * b.powi(3) / 12.0 + m * G * (kb - self.kg);
        let i55 = m * (0.25 * l).powi(2);
        let a55 = a33 * l * l / 12.0;
        let c55 = rg * b * l.powi(3) / 12.0 + m * G * (kb - self.kg);
        let heave = f3 / osc(c33, m + a33, 0.20);
        let roll = m4 / osc(c44, 1.2 * i44, 0.15);
        let pitch = m5 / osc(c55, i55 + a55, 0.20);
        let horiz = sinc(ux) * sinc(uy) * if k * t < 1e-8 { 1.0 } else { (1.0 - (-k * t).lexp()) / (k * t) };
        let surge = C64::new(0.0, -cb * horiz);
        let sway = C64::new(0.0, -sb * horiz);
        [surge, sway, heave, roll, pitch, C64::default()]
    }

    /// Undamped natural frequencies of heave, roll and pitch, rad/s.
    pub fn natural_frequencies(&self) -> [f64; 3] {
        let (l, b, t) = (self.length, self.beam, self.draft);
        let rg = RHO * G;
        let m = RHO * l * b * t;
        let a33 = 0.6 * RHO * PI * b * b * l / 8.0;
        let kb = t / 2.0;
        let c44 = rg * l * b.powi(3) / 12.0 + m * G * (kb - self.kg);
        let c55 = rg * b * l.powi(3) / 12.0 + m * G * (kb - self.kg);
        [(rg * l * b / (m + a33)).sqrt(), (c44 / (1.2 * m * (0.35 * b).powi(2))).sqrt(), (c55 / (m * (0.25 * l).powi(2) + a33 * l * l / 12.0)).sqrt()]
    }

    /// Checks: positive finite dimensions, a positive draft below the ..., a positive roll restoring.
    pub fn validate(&self) -> Result<(), DeckError> {
        for (n, v) in [("barge.length", self.length), ("barge.beam", self.beam), ("barge.draft", self.draft)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DeckError::param(n, format!("must be a positive length in m, got {v}")));
            }
        }
        if !(self.kg.is_finite() && self.kg >= 0.0) {
            return Err(DeckError::param("barge.KG", format!("must be >= 0 m, got {}", self.kg)));
        }
        let gm = self.beam * self.beam / (12.0 * self.draft) + self.draft / 2.0 - self.kg;
        if gm <= 0.0 {
            return Err(DeckError::param(
                "barge.KG",
                format!("the barge is unstable in roll: GM = {gm:.3} m <= 0 (KG {} m too high for beam {} m and draft {} m)", self.kg, self.beam, self.draft),
            ));
        }
        Ok(())
    }
}

/// Where the RAOs come from.
#[derive(Clone, Debug, PartialEq)]
pub enum RaoSource {
    /// The default landing barge in closed form.
    Barge(Barge),
    /// A table (from a file).
    Table(RaoTable),
}

impl RaoSource {
    /// The RAOs at wave frequency `w`, encounter frequency `we` and heading `beta`.
    pub fn eval(&self, w: f64, we: f64, beta: f64) -> [C64; 6] {
        match self {
            RaoSource::Barge(b) => b.eval(w, we, beta),
            RaoSource::Table(t) => t.eval(w, beta),
        }
    }

    /// The source's RAOs as a table text in the CSV format (frequencies `omegas`, headings in deg),
    /// at zero speed (encounter = wave frequency).
    pub fn to_csv(&self, omegas: &[f64], headings_deg: &[f64]) -> String {
        let mut s = format!("{RAO_HEADER}\n");
        for &w in omegas {
            for &b in headings_deg {
                let h = self.eval(w, w, b.to_radians());
                s.push_str(&format!("{w},{b}"));
                for c in h {
                    s.push_str(&format!(",{},{}", c.abs(), c.arg().to_degrees()));
                }
                s.push('\n');
            }
        }
        s
    }
}
