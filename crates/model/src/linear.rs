//! Linearised vibration modes of the lander at a state ("system modes"): the frequencies and
//! damping ratios of the assembled vehicle, against which the structural vibration in the
//! outputs (e.g. the spectrum of `body.az`) is read.
//!
//! At a state `(t, q, v, q_ddot, lambda)` of the equations `r(q, v, q_ddot, lambda) = 0`:
//! `M` and `Phi_q` from the iteration matrix, `K = dr/dq` and `C = dr/dv` by central
//! differences of the residual (so `K` holds every stiffness: springs, contacts, modal
//! stiffness, and the geometric terms `(M q_ddot + Phi_q^T lambda)_q`; `C` the damping, friction
//! and gyroscopic terms). The motion is restricted to the constraints' null space `N`
//! (`Phi_q N = 0`, orthonormal), `M_r = N^T M N` etc., and the modes are the complex eigenvalues
//! `lambda = -zeta omega +- i omega sqrt(1 - zeta^2)` of the first-order system
//! `[0, E; -M_r^-1 K_r, -M_r^-1 C_r]`. Each mode reports the share of its kinetic energy
//! (`x^H M_b x` per body) carried by each body.
//!
//! A linearisation: the contacts' penalty laws and the friction regularisation are smooth, so
//! it is well defined, but it describes small motion about the state (use a settled state for
//! the ringing after a landing).
use nalgebra::DMatrix;
use touchdown_core::fmath;

use crate::lander::{Lander, BODIES, LEGS};
use touchdown_core::integrator::{DaeModel, StepState};
use touchdown_core::linalg::eigen::spd_solve;
use touchdown_core::linalg::general::{general_eigen, null_space};

/// One linearised mode.
#[derive(Clone, Debug)]
pub struct SystemMode {
    /// Undamped natural frequency `|lambda| / (2 pi)`, Hz.
    pub freq_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|`.
    pub damping_ratio: f64,
    /// Kinetic-energy share of each body (index as `Lander::off`: 0 the cabin, then main strut,
    /// spring rod, aux part of leg 1, 2, ...), summing to 1.
    pub shares: [f64; BODIES],
}

/// The linearised modes, ascending in frequency, and the count of non-oscillatory (real)
/// eigenvalues (overdamped or rigid-body motion).
#[derive(Clone, Debug)]
pub struct SystemModes {
    pub modes: Vec<SystemMode>,
    pub real_eigenvalues: usize,
    /// Degrees of freedom after the constraints (`n - rank Phi_q`).
    pub dof: usize,
}

/// The modes of `lander` linearised at state `s` (the lander is cloned: `lander` is not changed).
pub fn system_modes(lander: &Lander, s: &StepState) -> Result<SystemModes, String> {
    let mut l = lander.clone();
    let (n, m) = (l.n(), l.m());
    let nt = n + m;
    let mut mat = vec![0.0; nt * nt];
    l.iteration_matrix(s.t, &s.q, &s.v, &s.qdd, &s.lam, 0.0, 0.0, &mut mat);
    let mm = DMatrix::from_fn(n, n, |i, j| mat[i * nt + j]);
    let phi_q = DMatrix::from_fn(m, n, |i, j| mat[(n + i) * nt + j]);
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let (mut rp, mut rm) = (vec![0.0; nt], vec![0.0; nt]);
    let (mut q, mut v) = (s.q.clone(), s.v.clone());
    for j in 0..n {
        let hq = 1e-7 * (1.0 + s.q[j].abs());
        q[j] = s.q[j] + hq;
        l.residual(s.t, &q, &s.v, &s.qdd, &s.lam, &mut rp);
        q[j] = s.q[j] - hq;
        l.residual(s.t, &q, &s.v, &s.qdd, &s.lam, &mut rm);
        q[j] = s.q[j];
        for i in 0..n {
            k[(i, j)] = (rp[i] - rm[i]) / (2.0 * hq);
        }
        let hv = 1e-6 * (1.0 + s.v[j].abs());
        v[j] = s.v[j] + hv;
        l.residual(s.t, &s.q, &v, &s.qdd, &s.lam, &mut rp);
        v[j] = s.v[j] - hv;
        l.residual(s.t, &s.q, &v, &s.qdd, &s.lam, &mut rm);
        v[j] = s.v[j];
        for i in 0..n {
            c[(i, j)] = (rp[i] - rm[i]) / (2.0 * hv);
        }
    }
    let nb = null_space(&phi_q, 1e-10).map_err(|e| e.to_string())?;
    let d = nb.ncols();
    let nbt = nb.transpose();
    let mr = &nbt * &mm * &nb;
    let mr = (&mr + mr.transpose()) * 0.5;
    let kr = &nbt * &k * &nb;
    let cr = &nbt * &c * &nb;
    let mk = spd_solve(&mr, &kr).map_err(|e| format!("reduced mass matrix: {e}"))?;
    let mc = spd_solve(&mr, &cr).map_err(|e| format!("reduced mass matrix: {e}"))?;
    let mut a = DMatrix::zeros(2 * d, 2 * d);
    for i in 0..d {
        a[(i, d + i)] = 1.0;
        for j in 0..d {
            a[(d + i, j)] = -mk[(i, j)];
            a[(d + i, d + j)] = -mc[(i, j)];
        }
    }
    let e = general_eigen(&a).map_err(|e| e.to_string())?;
    let mut modes = Vec::new();
    let mut real_eigenvalues = 0;
    let block = |b: usize| l.coords(b);
    for idx in 0..2 * d {
        let (re, im) = (e.re[idx], e.im[idx]);
        let mag = fmath::hypot(re, im);
        if im.abs() <= 1e-9 * mag.max(1e-300) {
            real_eigenvalues += 1;
            continue;
        }
        if im < 0.0 {
            continue; // the conjugate of a mode already listed
        }
        let xr = &nb * e.vec_re.column(idx).rows(0, d);
        let xi = &nb * e.vec_im.column(idx).rows(0, d);
        let shares: [f64; BODIES] = std::array::from_fn(|b| {
            let r = block(b);
            let (br, bi) = (xr.rows(r.start, r.len()), xi.rows(r.start, r.len()));
            let mbb = mm.view((r.start, r.start), (r.len(), r.len()));
            (br.transpose() * mbb * br)[(0, 0)] + (bi.transpose() * mbb * bi)[(0, 0)]
        });
        let total: f64 = shares.iter().sum();
        let shares = if total > 0.0 { shares.map(|x| x / total) } else { shares };
        modes.push(SystemMode { freq_hz: mag / (2.0 * std::f64::consts::PI), damping_ratio: -re / mag, shares });
    }
    modes.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    Ok(SystemModes { modes, real_eigenvalues, dof: d })
}

/// Kinetic-energy shares of a mode summed by part over the legs: (cabin, main struts, spring
/// rods, auxiliary parts), and per leg (its three bodies).
pub fn part_shares(mode: &SystemMode) -> ([f64; 4], [f64; LEGS]) {
    let mut parts = [0.0; 4];
    let mut legs = [0.0; LEGS];
    parts[0] = mode.shares[0];
    for (b, x) in mode.shares.iter().enumerate().skip(1) {
        parts[1 + (b - 1) % 3] += x;
        legs[(b - 1) / 3] += x;
    }
    (parts, legs)
}
