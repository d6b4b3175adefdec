//! Wave spectra and directional spreading (DNV-RP-C205, section 3.5).
//!
//! One-sided spectral densities in m^2 s/rad over the angular frequency `w` (rad/s):
//! - Pierson-Moskowitz: `S_PM(w) = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4)`, `wp = 2 pi / Tp`;
//! - JONSWAP: `S_J(w) = A_gamma S_PM(w) gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2))`,
//!   `A_gamma = 1 - 0.287 ln(gamma)`, `sigma = 0.07` for `w <= wp`, `0.09` above;
//! - DNV's peak-shape parameter when none is given: `gamma = 5` for `Tp/sqrt(Hs) <= 3.6`,
//!   `exp(5.75 - 1.15 Tp/sqrt(Hs))` between 3.6 and 5, `1` from 5 (Hs in m, Tp in s).
//!
//! Spreading functions `D(theta)` of the direction relative to the mean direction:
//! `cos-2s`: proportional to `cos^(2s)(theta/2)` over the full circle; `cos^n`: proportional to
//! `cos^n(theta)` for `|theta| <= pi/2`. The discrete weights of the components are normalised to
//! sum to one, so the directional discretisation keeps the variance (the continuous normalising
//! constants, ratios of Gamma functions, are not needed).
use std::f64::consts::PI;

use crate::Lm;

/// Spectrum type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpectrumKind {
    /// JONSWAP with a peak-shape parameter.
    Jonswap,
    /// Pierson-Moskowitz (JONSWAP with gamma = 1).
    PiersonMoskowitz,
}

/// DNV-RP-C205's recommended JONSWAP peak-shape parameter for `Tp` (s) and `Hs` (m).
pub fn dnv_gamma(hs: f64, tp: f64) -> f64 {
    let r = tp / hs.sqrt();
    if r <= 3.6 {
        5.0
    } else if r < 5.0 {
        (5.75 - 1.15 * r).lexp()
    } else {
        1.0
    }
}

/// A point spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveSpectrum {
    pub hs: f64,
    pub tp: f64,
    /// Peak-shape parameter in force (1 for Pierson-Moskowitz).
    pub gamma: f64,
}

impl WaveSpectrum {
    /// The spectrum of `kind` with `gamma` (JONSWAP; `gamma = 0`: DNV's value).
    pub fn new(kind: SpectrumKind, hs: f64, tp: f64, gamma: f64) -> WaveSpectrum {
        let gamma = match kind {
            SpectrumKind::PiersonMoskowitz => 1.0,
            SpectrumKind::Jonswap if gamma == 0.0 => dnv_gamma(hs, tp),
            SpectrumKind::Jonswap => gamma,
        };
        WaveSpectrum { hs, tp, gamma }
    }

    /// Peak frequency, rad/s.
    pub fn wp(&self) -> f64 {
        2.0 * PI / self.tp
    }

    /// Spectral density at `w` (rad/s), m^2 s/rad.
    pub fn density(&self, w: f64) -> f64 {
        if w <= 0.0 {
            return 0.0;
        }
        let wp = self.wp();
        let r = wp / w;
        let pm = 5.0 / 16.0 * self.hs * self.hs * wp.powi(4) / w.powi(5) * (-1.25 * r.powi(4)).lexp();
        if self.gamma == 1.0 {
            return pm;
        }
        let sigma = if w <= wp { 0.07 } else { 0.09 };
        let a = 1.0 - 0.287 * self.gamma.lln();
        let ex = (-(w - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).lexp();
        a * pm * self.gamma.lpow(ex)
    }
}

/// Directional spreading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spreading {
    /// Long-crested: every component travels in the mean direction.
    None,
    /// `cos^(2s)(theta/2)` over the full circle.
    Cos2s(f64),
    /// `cos^n(theta)` within +-90 deg.
    CosN(f64),
}

impl Spreading {
    /// The `m` directions (rad, relative to the mean direction, midpoints of equal sectors of the
    /// spreading's support) and their weights (summing to 1) into `dirs` and `weights`.
    pub fn discretise(&self, m: usize) -> (Vec<f64>, Vec<f64>) {
        let (half, f): (f64, Box<dyn Fn(f64) -> f64>) = match *self {
            Spreading::None => return (vec![0.0], vec![1.0]),
            Spreading::Cos2s(s) => (PI, Box::new(move |t: f64| (t / 2.0).lcos().abs().lpow(2.0 * s))),
            Spreading::CosN(n) => (PI / 2.0, Box::new(move |t: f64| t.lcos().max(0.0).lpow(n))),
        };
        let d = 2.0 * half / m as f64;
        let dirs: Vec<f64> = (0..m).map(|j| -half + (j as f64 + 0.5) * d).collect();
        let raw: Vec<f64> = dirs.iter().map(|&t| f(t)).collect();
        let sum: f64 = raw.iter().sum();
        (dirs, raw.iter().map(|r| r / sum).collect())
    }
}
