//! Signal processing for the evidence and the figures: a zero-phase Butterworth low-pass.
//!
//! [`lowpass_zero_phase`] filters a uniformly sampled signal forward and backward with a
//! Butterworth low-pass of even order (a cascade of biquads from the bilinear transform with
//! pre-warping, RBJ form), like SciPy's `filtfilt(butter(order, fc, fs=1/dt))`: no phase shift,
//! magnitude `|H(f)|^2` (`-6 dB` at `fc`, `2 x order` roll-off). The ends are padded with the
//! odd reflection of the signal about its end values over six cut-off periods, and each
//! pass starts from the filter's steady state for the first padded value, so that a signal that
//! starts or ends with an offset is not distorted there.

use crate::fmath;

/// One biquad section `y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x`.
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// Runs the section over `x` in place (transposed direct form II), starting from the steady
    /// state of a constant input `x[0]` (unit DC gain).
    fn run(&self, x: &mut [f64]) {
        let Some(&c) = x.first() else { return };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let (mut z1, mut z2) = ((1.0 - b0) * c, (b2 - a2) * c);
        for v in x.iter_mut() {
            let xin = *v;
            let y = b0 * xin + z1;
            z1 = b1 * xin - a1 * y + z2;
            z2 = b2 * xin - a2 * y;
            *v = y;
        }
    }
}

/// The biquads of a Butterworth low-pass of `order` (even) at `fc` for sampling interval `dt`.
fn butterworth(order: usize, fc: f64, dt: f64) -> Vec<Biquad> {
    let k = fmath::tan(std::f64::consts::PI * fc * dt);
    (0..order / 2)
        .map(|i| {
            let q = 1.0 / (2.0 * fmath::cos((2 * i + 1) as f64 * std::f64::consts::PI / (2 * order) as f64));
            let norm = 1.0 / (1.0 + k / q + k * k);
            let b0 = k * k * norm;
            Biquad { b: [b0, 2.0 * b0, b0], a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm] }
        })
        .collect()
}

/// Zero-phase low-pass of `x` (sampled every `dt` s) at `fc` Hz: a Butterworth filter of `order`
/// (even, >= 2) run forward and backward (see the module documentation). `fc` must lie below the
/// Nyquist frequency `1 / (2 dt)`.
///
/// # Panics
/// On an odd or zero `order`, a non-positive `dt` or `fc`, or `fc` at or above Nyquist.
pub fn lowpass_zero_phase(x: &[f64], dt: f64, fc: f64, order: usize) -> Vec<f64> {
    assert!(order >= 2 && order.is_multiple_of(2), "order must be even and >= 2");
    assert!(dt > 0.0 && fc > 0.0 && fc * dt < 0.5, "need 0 < fc < 1 / (2 dt)");
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    let sections = butterworth(order, fc, dt);
    let pad = ((6.0 / (fc * dt)).ceil() as usize).min(n - 1);
    let mut y = Vec::with_capacity(n + 2 * pad);
    y.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    y.extend_from_slice(x);
    y.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    for s in &sections {
        s.run(&mut y);
    }
    y.reverse();
    for s in &sections {
        s.run(&mut y);
    }
    y.reverse();
    y[pad..pad + n].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sine(f: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| (2.0 * PI * f * i as f64 * dt).sin()).collect()
    }

    #[test]
    fn butterworth_gain_and_zero_phase() {
        let (dt, n) = (5e-4, 4000);
        // |H|^2 of a 4th-order Butterworth: 1 / (1 + (f / fc)^8)
        let gain = |f: f64| 1.0 / (1.0 + (f / 100.0).powi(8));
        for f in [10.0, 50.0, 100.0, 200.0, 400.0] {
            let x = sine(f, dt, n);
            let y = lowpass_zero_phase(&x, dt, 100.0, 4);
            // away from the ends (the padding's transient), amplitude and phase
            let mid = &y[n / 4..3 * n / 4];
            let xm = &x[n / 4..3 * n / 4];
            let amp = mid.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // zero phase: y = g x pointwise
            let g = mid.iter().zip(xm).map(|(a, b)| a * b).sum::<f64>() / xm.iter().map(|b| b * b).sum::<f64>();
            let resid = mid.iter().zip(xm).map(|(a, b)| (a - g * b).abs()).fold(0.0, f64::max);
            let want = gain(f);
            println!("{f} Hz: gain {g:.6} (analytic, bilinear-warped at fc: {want:.6}), amplitude {amp:.6}, residual {resid:.1e}");
            // the bilinear transform matches the analog response at 0 and fc exactly, elsewhere
            // within 1e-3 at this sampling (frequency warping)
            assert!((g - want).abs() < 1e-3, "{f} Hz: gain {g} vs {want}");
            assert!(resid < 1e-6 + 1e-3 * g, "{f} Hz: not zero-phase ({resid:e})");
        }
        // constants pass exactly, ramps nearly (odd-reflection padding, steady-state start: the
        // start-up transient of a ramp decays over the six-period padding; measured 3.2e-9 of
        // the range)
        let c = lowpass_zero_phase(&[2.5; 300], dt, 100.0, 4);
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-14));
        let ramp: Vec<f64> = (0..500).map(|i| 3.0 + 0.01 * i as f64).collect();
        let y = lowpass_zero_phase(&ramp, dt, 100.0, 4);
        let e = ramp.iter().zip(&y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / 5.0;
        println!("ramp: largest distortion {e:.1e} of the range");
        assert!(e < 1e-6, "ramp distorted by {e:e} of its range");
    }
}
