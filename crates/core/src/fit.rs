//! Levenberg-Marquardt fit of the thrust-aftereffect profile (paper eq. 1, n = 3) to `(t, y)` data.
//!
//! # Method
//! The model `f(t) = p0 + sum_i p_i tanh(alpha_i t + beta_i)` is fitted in the equivalent form
//! `p0 + sum_i p_i tanh(alpha_i (t - tau_i))` (`beta_i = -alpha_i tau_i`): the drop times `tau_i` are
//! nearly uncorrelated with the sharpnesses, while `(alpha_i, beta_i)` are strongly correlated, so the
//! Gauss-Newton matrix is far better conditioned. The Jacobian is analytic.
//!
//! The minimiser is the `levenberg-marquardt` crate (pinned `=0.15.0`, built on the nalgebra 0.34
//! the crate pins anyway): a maintained Rust port of MINPACK's `LMDER` — Moré's (1978) trust-region
//! LM with column scaling, pivoted QR and the standard `ftol`/`xtol`/`gtol` tests. That is exactly
//! the algorithm the project would otherwise write by hand, and it is the field's reference
//! implementation, so there is no reason to duplicate it.
//!
//! # Starting values
//! 1. Binary segmentation of the data into four constant levels (three greedy splits, each the one
//!    that lowers the sum of squares most; prefix sums, linear time): drop times `tau_i`.
//! 2. Sharpness: for each stage in turn, a geometric grid of `alpha_i` from `2/gap_i` (`gap_i` the
//!    distance to the neighbouring drop or data end) to `2/dt` is scanned; for each candidate the
//!    linear amplitudes `(p0, p_i)` are solved by linear least squares and the best is kept.
//!
//! After the fit, the terms are put in canonical form (`alpha_i > 0`, sorted by drop time).
//! The fit allocates (it is not used inside the stepping loop).

use crate::fmath;
use std::cell::Cell;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{storage::Owned, Dyn, OMatrix, OVector, SVector, U10};
use thiserror::Error;

use super::forces::ThrustProfile;

/// Minimum number of data points (number of parameters plus one).
pub const MIN_POINTS: usize = 11;

/// Result of a thrust-profile fit.
#[derive(Clone, Debug, PartialEq)]
pub struct ThrustFit {
    /// The fitted profile (canonical: `alpha_i > 0`, stages sorted by drop time `-beta_i/alpha_i`).
    pub profile: ThrustProfile,
    /// Root-mean-square residual `sqrt(mean((f(t_k) - y_k)^2))`, in the units of `y`.
    pub rms: f64,
    /// Number of Levenberg-Marquardt iterations (Jacobian evaluations).
    pub iterations: usize,
    /// True when the minimiser stopped on a convergence test (`ftol`, `xtol`, `gtol`, zero
    /// residual, or a tolerance no longer reachable in floating point), false when it ran out of
    /// evaluations (the best parameters found are still returned).
    pub converged: bool,
}

/// Why a fit could not be done.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum FitError {
    /// Fewer points than [`MIN_POINTS`].
    #[error("thrust fit needs at least {min} points, got {n}")]
    TooFewPoints {
        /// Points given.
        n: usize,
        /// Points needed.
        min: usize,
    },
    /// `t` and `y` have different lengths.
    #[error("thrust fit: t has {t} entries but y has {y}")]
    LengthMismatch {
        /// Length of `t`.
        t: usize,
        /// Length of `y`.
        y: usize,
    },
    /// A NaN or infinite entry.
    #[error("thrust fit: {column}[{index}] is not finite")]
    NonFinite {
        /// `"t"` or `"y"`.
        column: &'static str,
        /// Zero-based row index.
        index: usize,
    },
    /// Time not strictly increasing at `index` (`t[index] <= t[index - 1]`).
    #[error("thrust fit: time must be strictly increasing, but t[{index}] = {value} <= t[{}] = {previous}", index - 1)]
    NotIncreasing {
        /// Zero-based index of the offending entry.
        index: usize,
        /// `t[index]`.
        value: f64,
        /// `t[index - 1]`.
        previous: f64,
    },
    /// The minimiser hit a NaN/Inf or another numerical failure.
    #[error("thrust fit failed numerically: {0}")]
    Numerical(String),
}

/// Fits `f(t) = p0 + sum_{i=1..3} p_i tanh(alpha_i t + beta_i)` to the samples `(t_k, y_k)`
/// (`t` in s, strictly increasing; `y` normalised thrust) by Levenberg-Marquardt with automatic
/// starting values (module documentation).
pub fn fit_thrust(t: &[f64], y: &[f64]) -> Result<ThrustFit, FitError> {
    check_data(t, y)?;
    let start = starting_values(t, y);
    let problem = ThrustProblem { t: t.to_vec(), y: y.to_vec(), x: start, jacobians: Cell::new(0) };
    let (problem, report) = LevenbergMarquardt::new().with_ftol(1e-12).with_xtol(1e-10).with_gtol(1e-12).with_patience(200).minimize(problem);
    let converged = report.termination.was_successful() || matches!(report.termination, TerminationReason::NoImprovementPossible(_));
    match report.termination {
        TerminationReason::Numerical(what) | TerminationReason::User(what) => {
            return Err(FitError::Numerical(what.to_string()));
        }
        TerminationReason::WrongDimensions(what) => return Err(FitError::Numerical(what.to_string())),
        _ => {}
    }
    let profile = canonical(&problem.x);
    let ssr: f64 = t.iter().zip(y).map(|(&tk, &yk)| (profile.f(tk) - yk).powi(2)).sum();
    let rms = (ssr / t.len() as f64).sqrt();
    if !rms.is_finite() || profile.validate().is_err() {
        return Err(FitError::Numerical("non-finite fitted parameters".to_string()));
    }
    Ok(ThrustFit { profile, rms, iterations: problem.jacobians.get(), converged })
}

fn check_data(t: &[f64], y: &[f64]) -> Result<(), FitError> {
    if t.len() != y.len() {
        return Err(FitError::LengthMismatch { t: t.len(), y: y.len() });
    }
    if t.len() < MIN_POINTS {
        return Err(FitError::TooFewPoints { n: t.len(), min: MIN_POINTS });
    }
    for (i, (&tk, &yk)) in t.iter().zip(y).enumerate() {
        if !tk.is_finite() {
            return Err(FitError::NonFinite { column: "t", index: i });
        }
        if !yk.is_finite() {
            return Err(FitError::NonFinite { column: "y", index: i });
        }
    }
    for i in 1..t.len() {
        if t[i] <= t[i - 1] {
            return Err(FitError::NotIncreasing { index: i, value: t[i], previous: t[i - 1] });
        }
    }
    Ok(())
}

/// Internal parameter vector: `[p0, p1, p2, p3, alpha1, alpha2, alpha3, tau1, tau2, tau3]`.
type Params = SVector<f64, 10>;

/// Least-squares problem with residuals `r_k = f(t_k) - y_k`.
struct ThrustProblem {
    t: Vec<f64>,
    y: Vec<f64>,
    x: Params,
    /// Counts Jacobian evaluations (= LM outer iterations).
    jacobians: Cell<usize>,
}

/// Model value for internal parameters.
fn model(x: &Params, t: f64) -> f64 {
    let mut s = x[0];
    for i in 0..3 {
        s += x[1 + i] * fmath::tanh(x[4 + i] * (t - x[7 + i]));
    }
    s
}

impl LeastSquaresProblem<f64, Dyn, U10> for ThrustProblem {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, U10>;
    type ParameterStorage = Owned<f64, U10>;

    fn set_params(&mut self, x: &Params) {
        self.x = *x;
    }

    fn params(&self) -> Params {
        self.x
    }

    fn residuals(&self) -> Option<OVector<f64, Dyn>> {
        Some(OVector::<f64, Dyn>::from_iterator(self.t.len(), self.t.iter().zip(&self.y).map(|(&t, &y)| model(&self.x, t) - y)))
    }

    fn jacobian(&self) -> Option<OMatrix<f64, Dyn, U10>> {
        self.jacobians.set(self.jacobians.get() + 1);
        let x = &self.x;
        let mut j = OMatrix::<f64, Dyn, U10>::zeros(self.t.len());
        for (k, &t) in self.t.iter().enumerate() {
            j[(k, 0)] = 1.0;
            for i in 0..3 {
                let (p, a, tau) = (x[1 + i], x[4 + i], x[7 + i]);
                let z = a * (t - tau);
                let th = fmath::tanh(z);
                let c = fmath::cosh(z);
                let sech2 = 1.0 / (c * c);
                j[(k, 1 + i)] = th;
                j[(k, 4 + i)] = p * sech2 * (t - tau);
                j[(k, 7 + i)] = -p * a * sech2;
            }
        }
        Some(j)
    }
}

/// Canonical profile: `alpha_i >= 0` (a sign flip of alpha is absorbed by `p_i`), sorted by tau.
fn canonical(x: &Params) -> ThrustProfile {
    let mut terms: Vec<(f64, f64, f64)> = (0..3)
        .map(|i| {
            let (p, a, tau) = (x[1 + i], x[4 + i], x[7 + i]);
            if a < 0.0 {
                (-p, -a, tau)
            } else {
                (p, a, tau)
            }
        })
        .collect();
    terms.sort_by(|u, v| u.2.total_cmp(&v.2));
    ThrustProfile {
        p0: x[0],
        p: [terms[0].0, terms[1].0, terms[2].0],
        alpha: [terms[0].1, terms[1].1, terms[2].1],
        beta: [-terms[0].1 * terms[0].2, -terms[1].1 * terms[1].2, -terms[2].1 * terms[2].2],
    }
}

/// Sum of squared deviations from the mean of `y[a..b]`, from prefix sums.
fn seg_sse(s1: &[f64], s2: &[f64], a: usize, b: usize) -> f64 {
    let n = (b - a) as f64;
    let sum = s1[b] - s1[a];
    (s2[b] - s2[a]) - sum * sum / n
}

/// Three change points by greedy binary segmentation into constant levels. Returns the drop
/// times (midpoints between the neighbouring samples), sorted.
fn change_times(t: &[f64], y: &[f64]) -> [f64; 3] {
    let n = y.len();
    let mut s1 = vec![0.0; n + 1];
    let mut s2 = vec![0.0; n + 1];
    for k in 0..n {
        s1[k + 1] = s1[k] + y[k];
        s2[k + 1] = s2[k] + y[k] * y[k];
    }
    let min_len = 2;
    let mut segments = vec![(0usize, n)];
    let mut cuts = Vec::with_capacity(3);
    for _ in 0..3 {
        // Best (gain, segment index, cut) over all segments.
        let mut best: Option<(f64, usize, usize)> = None;
        for (si, &(a, b)) in segments.iter().enumerate() {
            if b - a < 2 * min_len {
                continue;
            }
            let whole = seg_sse(&s1, &s2, a, b);
            for c in (a + min_len)..=(b - min_len) {
                let gain = whole - seg_sse(&s1, &s2, a, c) - seg_sse(&s1, &s2, c, b);
                if best.is_none_or(|(g, _, _)| gain > g) {
                    best = Some((gain, si, c));
                }
            }
        }
        match best {
            Some((_, si, c)) => {
                let (a, b) = segments[si];
                segments[si] = (a, c);
                segments.push((c, b));
                cuts.push(c);
            }
            None => break,
        }
    }
    // With very few points fewer cuts may be possible: spread the missing ones evenly.
    let mut taus: Vec<f64> = cuts.iter().map(|&c| 0.5 * (t[c - 1] + t[c])).collect();
    let (t0, tn) = (t[0], t[n - 1]);
    while taus.len() < 3 {
        let k = taus.len();
        taus.push(t0 + (tn - t0) * (k as f64 + 1.0) / 4.0);
    }
    taus.sort_by(f64::total_cmp);
    [taus[0], taus[1], taus[2]]
}

/// Solves the linear amplitudes `(p0, p1, p2, p3)` for fixed `alpha`, `tau` by least squares
/// (4x4 normal equations, pseudo-inverse via SVD so degenerate columns do no harm); returns them
/// with the sum of squared residuals. Allocation-free in the data length.
fn linear_amplitudes(t: &[f64], y: &[f64], alpha: &[f64; 3], tau: &[f64; 3]) -> ([f64; 4], f64) {
    let row = |tk: f64| {
        nalgebra::Vector4::new(1.0, fmath::tanh(alpha[0] * (tk - tau[0])), fmath::tanh(alpha[1] * (tk - tau[1])), fmath::tanh(alpha[2] * (tk - tau[2])))
    };
    let mut ata = nalgebra::Matrix4::<f64>::zeros();
    let mut aty = nalgebra::Vector4::<f64>::zeros();
    for (&tk, &yk) in t.iter().zip(y) {
        let a = row(tk);
        ata += a * a.transpose();
        aty += a * yk;
    }
    let tol = 1e-13 * ata.norm();
    let sol = ata.svd(true, true).solve(&aty, tol).unwrap_or_else(|_| nalgebra::Vector4::zeros());
    let sse = t.iter().zip(y).map(|(&tk, &yk)| (row(tk).dot(&sol) - yk).powi(2)).sum();
    ([sol[0], sol[1], sol[2], sol[3]], sse)
}

/// Automatic starting values (module documentation).
fn starting_values(t: &[f64], y: &[f64]) -> Params {
    let n = t.len();
    let tau = change_times(t, y);
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let mut bounds = [t[0]; 5];
    bounds[1..4].copy_from_slice(&tau);
    bounds[4] = t[n - 1];
    let gaps: Vec<f64> = (0..3).map(|i| (bounds[i + 1] - bounds[i]).min(bounds[i + 2] - bounds[i + 1]).max(dt)).collect();
    let mut alpha = [0.0; 3];
    for i in 0..3 {
        alpha[i] = 4.0 / gaps[i];
    }
    const GRID: usize = 24;
    for _sweep in 0..2 {
        for i in 0..3 {
            let lo = 2.0 / gaps[i];
            let hi = (2.0 / dt).max(lo);
            let mut best = (f64::INFINITY, alpha[i]);
            for g in 0..GRID {
                let cand = lo * fmath::powf(hi / lo, g as f64 / (GRID - 1) as f64);
                let mut al = alpha;
                al[i] = cand;
                let (_, sse) = linear_amplitudes(t, y, &al, &tau);
                if sse < best.0 {
                    best = (sse, cand);
                }
            }
            alpha[i] = best.1;
        }
    }
    let (p, _) = linear_amplitudes(t, y, &alpha, &tau);
    Params::from_column_slice(&[p[0], p[1], p[2], p[3], alpha[0], alpha[1], alpha[2], tau[0], tau[1], tau[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 generator with Box-Muller normals: deterministic test noise.
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn uniform(&mut self) -> f64 {
            ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * fmath::ln(u1)).sqrt() * fmath::cos(2.0 * std::f64::consts::PI * u2)
        }
    }

    fn synthetic(truth: &ThrustProfile, sigma: f64, seed: u64, n: usize, tmax: f64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = Rng(seed);
        let t: Vec<f64> = (0..n).map(|k| tmax * k as f64 / (n - 1) as f64).collect();
        let y = t.iter().map(|&tk| truth.f(tk) + sigma * rng.normal()).collect();
        (t, y)
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let (t, y) = synthetic(&ThrustProfile::reference(), 0.01, 3, 60, 3.0);
        let x = Params::from_column_slice(&[0.5, -0.25, -0.15, -0.1, 28.7, 24.5, 17.0, 0.31, 0.88, 1.62]);
        let mut pr = ThrustProblem { t, y, x, jacobians: Cell::new(0) };
        let j = pr.jacobian().unwrap();
        for c in 0..10 {
            let h = 1e-6 * x[c].abs().max(1e-3);
            let mut xp = x;
            xp[c] += h;
            pr.set_params(&xp);
            let rp = pr.residuals().unwrap();
            let mut xm = x;
            xm[c] -= h;
            pr.set_params(&xm);
            let rm = pr.residuals().unwrap();
            let fd = (rp - rm) / (2.0 * h);
            let err = (fd - j.column(c)).norm();
            assert!(err < 1e-6 * j.column(c).norm().max(1e-3), "column {c}: {err}");
        }
        assert_eq!(pr.jacobians.get(), 1);
    }

    #[test]
    fn recovers_known_curve_within_noise() {
        let truth = ThrustProfile::reference();
        let sigma = 0.008;
        let (t, y) = synthetic(&truth, sigma, 42, 301, 3.0);
        let fit = fit_thrust(&t, &y).unwrap();
        assert!(fit.converged, "{fit:?}");
        assert!(fit.iterations > 0);
        assert!((fit.rms / sigma - 1.0).abs() < 0.1, "rms {} vs sigma {sigma}", fit.rms);
        let max_dev = (0..=3000).map(|k| 3e-3 * k as f64).map(|tt| (fit.profile.f(tt) - truth.f(tt)).abs()).fold(0.0, f64::max);
        assert!(max_dev < 3.0 * sigma, "max |f_fit - f_true| = {max_dev}");
        // Drop times and heights close to the truth.
        for i in 0..3 {
            let tau = -fit.profile.beta[i] / fit.profile.alpha[i];
            let tau0 = -truth.beta[i] / truth.alpha[i];
            assert!((tau - tau0).abs() < 0.01, "stage {i}: tau {tau} vs {tau0}");
            assert!((fit.profile.p[i] - truth.p[i]).abs() < 0.01, "stage {i}: p {}", fit.profile.p[i]);
        }
    }

    #[test]
    fn recovers_a_different_rising_and_falling_curve() {
        // Not the reference shape: a rise then two drops of unequal size, other times and widths.
        let truth = ThrustProfile { p0: 0.3, p: [0.2, -0.35, -0.1], alpha: [10.0, 40.0, 6.0], beta: [-2.0, -30.0, -15.0] };
        let sigma = 0.005;
        let (t, y) = synthetic(&truth, sigma, 7, 400, 4.0);
        let fit = fit_thrust(&t, &y).unwrap();
        assert!(fit.converged);
        assert!((fit.rms / sigma - 1.0).abs() < 0.1, "rms {}", fit.rms);
        let max_dev = (0..=4000).map(|k| 1e-3 * k as f64).map(|tt| (fit.profile.f(tt) - truth.f(tt)).abs()).fold(0.0, f64::max);
        assert!(max_dev < 3.0 * sigma, "max dev {max_dev}");
    }

    #[test]
    fn irregular_sampling_with_offset_start() {
        // Jittered, non-uniform sample times that start late (0.12 s) and end early (2.4 s).
        let truth = ThrustProfile::reference();
        let sigma = 0.008;
        let mut rng = Rng(99);
        let mut t = Vec::new();
        let mut tk = 0.12;
        while tk < 2.4 {
            t.push(tk);
            tk += 0.004 + 0.012 * rng.uniform();
        }
        let y: Vec<f64> = t.iter().map(|&tk| truth.f(tk) + sigma * rng.normal()).collect();
        let fit = fit_thrust(&t, &y).unwrap();
        assert!(fit.converged);
        assert!((fit.rms / sigma - 1.0).abs() < 0.1, "rms {}", fit.rms);
        let max_dev = t.iter().map(|&tt| (fit.profile.f(tt) - truth.f(tt)).abs()).fold(0.0, f64::max);
        assert!(max_dev < 3.0 * sigma, "max dev {max_dev}");
    }

    #[test]
    fn noise_free_data_fit_exactly() {
        let truth = ThrustProfile::reference();
        let (t, y) = synthetic(&truth, 0.0, 1, 200, 3.0);
        let fit = fit_thrust(&t, &y).unwrap();
        assert!(fit.converged);
        assert!(fit.rms < 1e-9, "rms {}", fit.rms);
        for i in 0..3 {
            assert!((fit.profile.alpha[i] - truth.alpha[i]).abs() < 1e-5 * truth.alpha[i]);
            assert!((fit.profile.beta[i] - truth.beta[i]).abs() < 1e-5 * truth.beta[i].abs());
        }
    }

    #[test]
    fn fits_the_shipped_measured_curve() {
        let text = include_str!("../../../resources/data/thrust_aftereffect_measured.csv");
        let (t, y): (Vec<f64>, Vec<f64>) = text
            .lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let mut it = l.split(',').map(|v| v.trim().parse::<f64>().unwrap());
                (it.next().unwrap(), it.next().unwrap())
            })
            .unzip();
        let fit = fit_thrust(&t, &y).unwrap();
        let r = ThrustProfile::reference();
        println!("measured-curve fit: {fit:?}");
        assert!(fit.converged);
        assert!((fit.rms - 0.0080).abs() < 0.0005, "rms {}", fit.rms);
        for i in 0..3 {
            assert!((fit.profile.p[i] - r.p[i]).abs() < 0.01, "p[{i}] = {}", fit.profile.p[i]);
            assert!((fit.profile.alpha[i] / r.alpha[i] - 1.0).abs() < 0.15, "alpha[{i}] = {}", fit.profile.alpha[i]);
            let (tau, tau0) = (-fit.profile.beta[i] / fit.profile.alpha[i], -r.beta[i] / r.alpha[i]);
            assert!((tau - tau0).abs() < 0.01, "tau[{i}] = {tau}");
        }
        assert!((fit.profile.p0 - r.p0).abs() < 0.01);
        // The fitted curve stays within the noise of the reference curve.
        let max_dev = (0..=300).map(|k| 0.01 * k as f64).map(|tt| (fit.profile.f(tt) - r.f(tt)).abs()).fold(0.0, f64::max);
        assert!(max_dev < 0.02, "max |f_fit - f_ref| = {max_dev}");
    }

    #[test]
    fn bad_data_are_errors_naming_the_problem() {
        let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.1).collect();
        let y = vec![1.0; 20];
        assert_eq!(fit_thrust(&t[..5], &y[..5]), Err(FitError::TooFewPoints { n: 5, min: MIN_POINTS }));
        assert_eq!(fit_thrust(&t, &y[..19]), Err(FitError::LengthMismatch { t: 20, y: 19 }));
        let mut yb = y.clone();
        yb[7] = f64::NAN;
        assert_eq!(fit_thrust(&t, &yb), Err(FitError::NonFinite { column: "y", index: 7 }));
        let mut tb = t.clone();
        tb[3] = f64::INFINITY;
        assert_eq!(fit_thrust(&tb, &y), Err(FitError::NonFinite { column: "t", index: 3 }));
        let mut tu = t.clone();
        tu.swap(10, 11);
        let e = fit_thrust(&tu, &y).unwrap_err();
        assert!(matches!(e, FitError::NotIncreasing { index: 11, .. }), "{e:?}");
        assert!(e.to_string().contains("t[11]"), "{e}");
    }

    #[test]
    fn constant_data_do_not_fail() {
        let t: Vec<f64> = (0..30).map(|k| k as f64 * 0.1).collect();
        let y = vec![0.7; 30];
        let fit = fit_thrust(&t, &y).unwrap();
        assert!(fit.rms < 1e-9);
        assert!((fit.profile.f(1.3) - 0.7).abs() < 1e-9);
    }
}
