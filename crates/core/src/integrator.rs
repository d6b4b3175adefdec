//! Generalized-alpha integrator for the index-3 constrained equations of motion
//! `M(q) q_ddot + Phi_q^T lambda = Q(t, q, q_dot)`, `Phi(q) = 0` (paper eq. 23), after Chung &
//! Hulbert (1993) and Arnold & Brüls (2007): constraints at position level, the constraint rows
//! scaled by `1 / (beta' h^2)` so the Newton matrix stays well conditioned as `h -> 0`.
//!
//! Per step, unknowns `(q_ddot_{n+1}, lambda_{n+1})`:
//! ```text
//! (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q_ddot_{n+1} + alpha_f q_ddot_n
//! q_{n+1} = q_n + h v_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}
//! v_{n+1} = v_n + h (1 - gamma) a_n + h gamma a_{n+1}
//! ```
//! Newton matrix `[M + gamma' h C + beta' h^2 K, Phi_q^T; Phi_q, 0]` with
//! `beta' = beta (1 - alpha_f) / (1 - alpha_m)`, `gamma' = gamma (1 - alpha_f) / (1 - alpha_m)`.
//! The matrix is reused across iterations and steps while convergence is fast (modified Newton);
//! the linearization point is part of the state so a restored state continues bit-identically.
//!
//! Newton: converged when the update, or the error estimated to remain after it
//! (`theta / (1 - theta) |dx|`, `theta` the contraction rate), is below 1 % of the error scales
//! and the constraints hold to `constraint_tol` at the new iterate (evaluated alone); the matrix
//! is refactorized at the next step when a stale matrix contracted slower than 0.1.
//!
//! Error control, on positions (as the HHT/Newmark integrators of Adams): the Newmark indicator
//! `e_q = h^2 |beta - 1/6| |q_ddot_{n+1} - q_ddot_n|` per coordinate, weighted by
//! `tol (1/w_i + |q_i|)` with the model's error weights `w_i` (m per unit coordinate); the step is
//! rejected when the RMS norm exceeds 1. Velocities follow to one order lower: the velocity
//! indicator `h/12 |q_ddot_{n+1} - q_ddot_n|` is `1 / (12 |beta - 1/6| h)` times `e_q`, so for a
//! structural vibration the relative velocity error matches the relative position error.
//! (Testing the velocities against the same absolute tolerance in m/s costs ~20 times the steps
//! on the flexible model's 24 Hz strut ringing for no gain in the loads; see
//! docs/flexible-bodies.md, "Step size and accuracy".) The next step comes from a PI controller,
//! `h * clamp(0.97 err^(-0.7/3) err_prev^(0.4/3), 0.2, 2)`; a rejected step is retried with
//! `h * clamp(0.9 err^(-1/3), 0.2, 0.9)`.
//! Events: sign changes of the model's event functions within a step are located on the cubic
//! Hermite interpolant of (g, g_dot) and the step is retaken to end on the root.
//! Changes of coordinates: before every step the model may re-coordinate the current state
//! ([`DaeModel::recoordinate`], [`GenAlpha::prepare`]); the cached matrix and the predictor
//! history are then dropped. (Before the step, not after the previous one: both ends of an
//! accepted step are in the same coordinates, so that [`interpolate`] holds over it.)
//! Dense output: [`GenAlpha::step`] takes one step at the controller's own pace and
//! [`interpolate`] gives the state at any time inside it (quintic Hermite).
use crate::fmath;
use crate::linalg::{BlockArrowLu, LinalgError};

/// Newton stops when the update, or the error estimated to remain after it, is below this
/// fraction of the error scales (positions and velocities).
const NEWTON_KAPPA: f64 = 1e-2;
/// The Newton test's velocity scales are this many times the error test's: velocities need not
/// converge further than the position test checks them (it admits velocity errors of order
/// `tol / (2.7 h)`), while a fixed factor keeps them tight at the small steps after events.
const NEWTON_VELOCITY_SLACK: f64 = 10.0;
/// Safety factor of the step-size controller. With the PI controller's integral exponent 0.1,
/// steady steps settle at an error estimate of `0.97^10 = 0.74`.
const STEP_SAFETY: f64 = 0.97;

/// Steps shorter than this are not taken by the implicit method but by the second-order Taylor
/// update at the current acceleration ([`GenAlpha::advance_to`]). Measured on the lander in
/// contact: implicit steps of 1e-9 s failed in 9 of 30 flexible states (the `1/(beta h^2)`
/// scaled Newton drowns in round-off), none of 3e-9 s or longer; 1e-8 s keeps a margin of 3. At
/// this length the Taylor update is exact to round-off for positions (error `h^3 |jerk| / 6`) and
/// to `h^2 |jerk| / 2` for velocities, and explicitly stable (`h` is 1/300 of the 3 us time
/// constant of a footpad on the contact damper).
pub const H_TAYLOR: f64 = 1e-8;

/// The model side of the integrator.
pub trait DaeModel {
    /// Number of coordinates `n`.
    fn n(&self) -> usize;
    /// Number of (independent) constraint rows `m`.
    fn m(&self) -> usize;
    /// Partition of the `n + m` Newton unknowns into block-arrow groups and a border.
    fn partition(&self) -> (Vec<Vec<usize>>, Vec<usize>);
    /// `r[..n] = M q_ddot + Phi_q^T lambda - Q(t, q, v)`, `r[n..] = Phi(q)`.
    fn residual(&mut self, t: f64, q: &[f64], v: &[f64], qdd: &[f64], lam: &[f64], r: &mut [f64]);
    /// Write `[M + cv C + ck K, Phi_q^T; Phi_q, 0]` row-major into `mat` (`(n+m)^2`, overwrite all).
    #[allow(clippy::too_many_arguments)]
    fn iteration_matrix(&mut self, t: f64, q: &[f64], v: &[f64], qdd: &[f64], lam: &[f64], cv: f64, ck: f64, mat: &mut [f64]);
    /// The constraint values `Phi(q)` alone (the last `m` entries of [`residual`](Self::residual)).
    fn constraints(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]);
    /// `gamma` of the constraints: `Phi_q q_ddot = gamma`.
    fn gamma(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]);
    /// Number of event functions.
    fn n_events(&self) -> usize;
    /// Event functions and their time derivatives.
    ///
    /// (`event_resolution`: magnitude below which an event function counts as zero.)
    fn events(&mut self, t: f64, q: &[f64], v: &[f64], g: &mut [f64], gdot: &mut [f64]);
    /// Resolution of the event functions (in their units): values within it count as zero.
    fn event_resolution(&self) -> f64 {
        1e-9
    }
    /// Error weights `w_i`: length (m) per unit of coordinate `i`, so that the error tests judge
    /// every coordinate by the displacement it causes (1 for metres and radians; a modal
    /// coordinate's largest nodal displacement per unit). Default: all 1.
    fn error_weights(&self, w: &mut [f64]) {
        w.fill(1.0);
    }
    /// A model's own error measure of a converged trial step from `s0` to `s1` (1 = at the
    /// tolerance `tol`), combined with the position test by the maximum. Default: none (0).
    fn step_error(&mut self, _s0: &StepState, _s1: &StepState, _tol: f64) -> f64 {
        0.0
    }
    /// Called once per accepted step with the states at both ends.
    fn accept(&mut self, s0: &StepState, s1: &StepState);
    /// Called before a step attempt from `s0` (e.g. to set the deck or thrust for the step).
    fn begin_step(&mut self, _s0: &StepState) {}
    /// Called before every step ([`GenAlpha::prepare`]) with the current state (the end of the
    /// last accepted step): the model may change its coordinates there (e.g. re-base a body's orientation
    /// angles before they reach a singularity). A model that does maps `q`, `v`, `qdd` and the
    /// acceleration-like `a` into the new coordinates (the multipliers keep their meaning) and
    /// returns true; the integrator then drops its cached Newton matrix and its predictor
    /// history (both in the old coordinates): the next step refactorizes and predicts constant
    /// accelerations, as after an event. Default: never.
    fn recoordinate(&mut self, _s: &mut StepState) -> bool {
        false
    }
}

/// Integrator settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaSettings {
    /// Spectral radius at infinite frequency (numerical damping of high frequencies), in [0, 1].
    pub rho_inf: f64,
    /// Local error tolerance (relative, and absolute in SI units).
    pub tol: f64,
    pub h_max: f64,
    pub h_min: f64,
    /// First step and step after an event.
    pub h_restart: f64,
    /// Constraint residual accepted at a converged step (m, or rad for orientation rows).
    pub constraint_tol: f64,
    pub max_newton: usize,
    /// Adaptive steps (false: the step is `h_max` always, for fixed-step comparisons).
    pub adaptive: bool,
}

impl Default for GaSettings {
    fn default() -> Self {
        GaSettings { rho_inf: 0.6, tol: 1e-6, h_max: 1e-2, h_min: 1e-12, h_restart: 1e-6, constraint_tol: 1e-10, max_newton: 10, adaptive: true }
    }
}

/// The integrator state at one instant (complete and restorable).
#[derive(Debug, PartialEq)]
pub struct StepState {
    pub t: f64,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    /// Generalized-alpha acceleration-like variable.
    pub a: Vec<f64>,
    pub qdd: Vec<f64>,
    pub lam: Vec<f64>,
}

impl StepState {
    pub fn new(n: usize, m: usize) -> Self {
        StepState { t: 0.0, q: vec![0.0; n], v: vec![0.0; n], a: vec![0.0; n], qdd: vec![0.0; n], lam: vec![0.0; m] }
    }
    /// Copy `o` into this state of the same dimensions (no allocation).
    pub fn copy_from(&mut self, o: &StepState) {
        self.t = o.t;
        self.q.copy_from_slice(&o.q);
        self.v.copy_from_slice(&o.v);
        self.a.copy_from_slice(&o.a);
        self.qdd.copy_from_slice(&o.qdd);
        self.lam.copy_from_slice(&o.lam);
    }
}

/// Counters (part of the state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GaStats {
    pub steps: u64,
    pub rejected: u64,
    pub newton_iterations: u64,
    pub factorizations: u64,
    pub events: u64,
}

/// Linearization point of the cached Newton matrix (part of the state, see module docs).
#[derive(Debug, PartialEq)]
struct LinPoint {
    valid: bool,
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    qdd: Vec<f64>,
    lam: Vec<f64>,
    cv: f64,
    ck: f64,
    h: f64,
}

/// Restorable integrator state.
#[derive(Debug, PartialEq)]
pub struct GaState {
    pub cur: StepState,
    /// Accelerations and multipliers of the step before `cur`, and that step's size (0: none), for
    /// the predictor.
    qdd_prev: Vec<f64>,
    lam_prev: Vec<f64>,
    h_prev: f64,
    /// Preferred next step size.
    pub h_next: f64,
    /// Error estimate of the last accepted step (0: none since the start or an event), for the
    /// PI step-size controller.
    pub err_prev: f64,
    pub stats: GaStats,
    lin: LinPoint,
}

// `Clone` by hand so that `clone_from` (a state saved into an existing one: `restore`, the
// simulation's backup at every communication step) reuses the vectors' storage instead of
// allocating (the derived `clone_from` is `*self = source.clone()`): no allocation in the stepping
// loop (ARCHITECTURE.md; `crates/sim/tests/no_alloc.rs` counts them).
impl Clone for StepState {
    fn clone(&self) -> Self {
        StepState { t: self.t, q: self.q.clone(), v: self.v.clone(), a: self.a.clone(), qdd: self.qdd.clone(), lam: self.lam.clone() }
    }
    fn clone_from(&mut self, o: &Self) {
        self.t = o.t;
        self.q.clone_from(&o.q);
        self.v.clone_from(&o.v);
        self.a.clone_from(&o.a);
        self.qdd.clone_from(&o.qdd);
        self.lam.clone_from(&o.lam);
    }
}

impl Clone for LinPoint {
    fn clone(&self) -> Self {
        LinPoint {
            valid: self.valid,
            t: self.t,
            q: self.q.clone(),
            v: self.v.clone(),
            qdd: self.qdd.clone(),
            lam: self.lam.clone(),
            cv: self.cv,
            ck: self.ck,
            h: self.h,
        }
    }
    fn clone_from(&mut self, o: &Self) {
        (self.valid, self.t, self.cv, self.ck, self.h) = (o.valid, o.t, o.cv, o.ck, o.h);
        self.q.clone_from(&o.q);
        self.v.clone_from(&o.v);
        self.qdd.clone_from(&o.qdd);
        self.lam.clone_from(&o.lam);
    }
}

impl Clone for GaState {
    fn clone(&self) -> Self {
        GaState {
            cur: self.cur.clone(),
            qdd_prev: self.qdd_prev.clone(),
            lam_prev: self.lam_prev.clone(),
            h_prev: self.h_prev,
            h_next: self.h_next,
            err_prev: self.err_prev,
            stats: self.stats,
            lin: self.lin.clone(),
        }
    }
    fn clone_from(&mut self, o: &Self) {
        self.cur.clone_from(&o.cur);
        self.qdd_prev.clone_from(&o.qdd_prev);
        self.lam_prev.clone_from(&o.lam_prev);
        (self.h_prev, self.h_next, self.err_prev, self.stats) = (o.h_prev, o.h_next, o.err_prev, o.stats);
        self.lin.clone_from(&o.lin);
    }
}

impl GaState {
    /// Append a pointer-free image (see [`crate::bytes`]).
    pub fn write(&self, w: &mut crate::bytes::ByteWriter<'_>) {
        let c = &self.cur;
        w.f64(c.t);
        for v in [&c.q, &c.v, &c.a, &c.qdd, &c.lam] {
            w.f64s(v);
        }
        w.f64s(&self.qdd_prev);
        w.f64s(&self.lam_prev);
        w.f64(self.h_prev);
        w.f64(self.h_next);
        w.f64(self.err_prev);
        let s = &self.stats;
        for x in [s.steps, s.rejected, s.newton_iterations, s.factorizations, s.events] {
            w.u64(x);
        }
        let l = &self.lin;
        w.bool(l.valid);
        w.f64(l.t);
        for v in [&l.q, &l.v, &l.qdd, &l.lam] {
            w.f64s(v);
        }
        w.f64(l.cv);
        w.f64(l.ck);
        w.f64(l.h);
    }
    /// Read an image written by [`write`](Self::write) into a state of the same dimensions.
    pub fn read(&mut self, r: &mut crate::bytes::ByteReader<'_>) -> Result<(), String> {
        let c = &mut self.cur;
        c.t = r.finite()?;
        for v in [&mut c.q, &mut c.v, &mut c.a, &mut c.qdd, &mut c.lam] {
            r.f64s_into(v)?;
        }
        r.f64s_into(&mut self.qdd_prev)?;
        r.f64s_into(&mut self.lam_prev)?;
        self.h_prev = r.finite()?;
        self.h_next = r.finite()?;
        if self.h_next <= 0.0 || self.h_prev < 0.0 {
            return Err("non-positive step size".into());
        }
        self.err_prev = r.finite()?;
        if self.err_prev < 0.0 {
            return Err("negative error estimate".into());
        }
        let s = &mut self.stats;
        for x in [&mut s.steps, &mut s.rejected, &mut s.newton_iterations, &mut s.factorizations, &mut s.events] {
            *x = r.u64()?;
        }
        let l = &mut self.lin;
        l.valid = r.bool()?;
        l.t = r.finite()?;
        for v in [&mut l.q, &mut l.v, &mut l.qdd, &mut l.lam] {
            r.f64s_into(v)?;
        }
        l.cv = r.finite()?;
        l.ck = r.finite()?;
        l.h = r.finite()?;
        Ok(())
    }
}

/// Integration failure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    #[error("step size fell below {h_min:e} s at t = {t} s ({reason})")]
    StepTooSmall { t: f64, h_min: f64, reason: String },
    #[error("non-finite state at t = {t} s")]
    NonFinite { t: f64 },
    #[error("consistent initial accelerations: {0}")]
    Initial(LinalgError),
    #[error("model: {0}")]
    Model(String),
}

/// Generalized-alpha integrator with all work arrays sized at construction.
pub struct GenAlpha {
    pub settings: GaSettings,
    alpha_m: f64,
    alpha_f: f64,
    beta: f64,
    gamma: f64,
    n: usize,
    m: usize,
    pub st: GaState,
    lu: BlockArrowLu,
    lu_generation_matches: bool,
    mat: Vec<f64>,
    res: Vec<f64>,
    dx: Vec<f64>,
    trial: StepState,
    /// `1 / w_i` of the model's error weights (fixed at construction).
    inv_w: Vec<f64>,
    g0: Vec<f64>,
    gd0: Vec<f64>,
    g1: Vec<f64>,
    gd1: Vec<f64>,
}

impl std::fmt::Debug for GenAlpha {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GenAlpha").field("settings", &self.settings).field("t", &self.st.cur.t).finish()
    }
}

impl Clone for GenAlpha {
    fn clone(&self) -> Self {
        GenAlpha {
            settings: self.settings,
            alpha_m: self.alpha_m,
            alpha_f: self.alpha_f,
            beta: self.beta,
            gamma: self.gamma,
            n: self.n,
            m: self.m,
            st: self.st.clone(),
            lu: self.lu.clone(),
            lu_generation_matches: self.lu_generation_matches,
            mat: self.mat.clone(),
            res: self.res.clone(),
            dx: self.dx.clone(),
            trial: self.trial.clone(),
            inv_w: self.inv_w.clone(),
            g0: self.g0.clone(),
            gd0: self.gd0.clone(),
            g1: self.g1.clone(),
            gd1: self.gd1.clone(),
        }
    }
}

impl GenAlpha {
    /// Set up for `model`, starting from positions and velocities `q0`, `v0` at `t0` (which must
    /// satisfy the constraints); computes consistent initial accelerations and multipliers.
    pub fn new<M: DaeModel>(model: &mut M, settings: GaSettings, t0: f64, q0: &[f64], v0: &[f64]) -> Result<Self, IntegrationError> {
        let (n, m) = (model.n(), model.m());
        let rho = settings.rho_inf.clamp(0.0, 1.0);
        let alpha_m = (2.0 * rho - 1.0) / (rho + 1.0);
        let alpha_f = rho / (rho + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
        let (groups, border) = model.partition();
        let nt = n + m;
        let mut cur = StepState::new(n, m);
        cur.t = t0;
        cur.q.copy_from_slice(q0);
        cur.v.copy_from_slice(v0);
        let lin = LinPoint { valid: false, t: 0.0, q: vec![0.0; n], v: vec![0.0; n], qdd: vec![0.0; n], lam: vec![0.0; m], cv: 0.0, ck: 0.0, h: 0.0 };
        let ne = model.n_events();
        let mut w = vec![1.0; n];
        model.error_weights(&mut w);
        if let Some(i) = w.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(IntegrationError::Model(format!("error weight of coordinate {i} is {} (must be finite and positive)", w[i])));
        }
        let inv_w = w.iter().map(|x| 1.0 / x).collect();
        let mut ga = GenAlpha {
            settings,
            alpha_m,
            alpha_f,
            beta,
            gamma,
            n,
            m,
            st: GaState {
                cur: cur.clone(),
                qdd_prev: vec![0.0; n],
                lam_prev: vec![0.0; m],
                h_prev: 0.0,
                err_prev: 0.0,
                h_next: settings.h_restart.min(settings.h_max),
                stats: GaStats::default(),
                lin,
            },
            lu: BlockArrowLu::new(nt, groups, border),
            lu_generation_matches: false,
            mat: vec![0.0; nt * nt],
            res: vec![0.0; nt],
            dx: vec![0.0; nt],
            trial: cur,
            inv_w,
            g0: vec![0.0; ne],
            gd0: vec![0.0; ne],
            g1: vec![0.0; ne],
            gd1: vec![0.0; ne],
        };
        ga.consistent_accelerations(model)?;
        Ok(ga)
    }

    /// Solve the index-1 system `[M, Phi_q^T; Phi_q, 0] [q_ddot; lambda] = [Q; gamma]`.
    fn consistent_accelerations<M: DaeModel>(&mut self, model: &mut M) -> Result<(), IntegrationError> {
        let (n, m) = (self.n, self.m);
        let c = &mut self.st.cur;
        c.qdd.fill(0.0);
        c.lam.fill(0.0);
        model.iteration_matrix(c.t, &c.q, &c.v, &c.qdd, &c.lam, 0.0, 0.0, &mut self.mat);
        self.lu.factor(&self.mat).map_err(IntegrationError::Initial)?;
        model.residual(c.t, &c.q, &c.v, &c.qdd, &c.lam, &mut self.res);
        for i in 0..n {
            self.dx[i] = -self.res[i];
        }
        model.gamma(c.t, &c.q, &c.v, &mut self.dx[n..n + m]);
        self.lu.solve_in_place(&mut self.dx);
        c.qdd.copy_from_slice(&self.dx[..n]);
        c.lam.copy_from_slice(&self.dx[n..]);
        c.a.copy_from_slice(&c.qdd);
        if c.qdd.iter().chain(c.lam.iter()).any(|x| !x.is_finite()) {
            return Err(IntegrationError::NonFinite { t: c.t });
        }
        self.lu_generation_matches = false;
        Ok(())
    }

    pub fn time(&self) -> f64 {
        self.st.cur.t
    }

    /// Restore a saved state (the cached matrix is rebuilt lazily at the saved linearization point).
    pub fn restore(&mut self, s: &GaState) {
        self.st.clone_from(s);
        self.lu_generation_matches = false;
    }

    /// Error scale of coordinate `i` (or its velocity) at value `x`: `tol (1/w_i + |x|)`.
    #[inline]
    fn scale(&self, i: usize, x: f64) -> f64 {
        self.settings.tol * (self.inv_w[i] + x.abs())
    }

    fn coeffs(&self, h: f64) -> (f64, f64) {
        let f = (1.0 - self.alpha_f) / (1.0 - self.alpha_m);
        (self.gamma * f * h, self.beta * f * h * h)
    }

    /// Update trial q, v, a from trial qdd.
    fn update_trial(&mut self, h: f64) {
        let c = &self.st.cur;
        let (am, af, b, g) = (self.alpha_m, self.alpha_f, self.beta, self.gamma);
        for i in 0..self.n {
            let a1 = ((1.0 - af) * self.trial.qdd[i] + af * c.qdd[i] - am * c.a[i]) / (1.0 - am);
            self.trial.a[i] = a1;
            self.trial.q[i] = c.q[i] + h * c.v[i] + h * h * ((0.5 - b) * c.a[i] + b * a1);
            self.trial.v[i] = c.v[i] + h * ((1.0 - g) * c.a[i] + g * a1);
        }
    }

    fn refactor<M: DaeModel>(&mut self, model: &mut M, h: f64) -> Result<(), LinalgError> {
        let (cv, ck) = self.coeffs(h);
        let tr = &self.trial;
        model.iteration_matrix(tr.t, &tr.q, &tr.v, &tr.qdd, &tr.lam, cv, ck, &mut self.mat);
        self.st.stats.factorizations += 1;
        let lin = &mut self.st.lin;
        lin.valid = true;
        lin.t = tr.t;
        lin.q.copy_from_slice(&tr.q);
        lin.v.copy_from_slice(&tr.v);
        lin.qdd.copy_from_slice(&tr.qdd);
        lin.lam.copy_from_slice(&tr.lam);
        lin.cv = cv;
        lin.ck = ck;
        lin.h = h;
        let r = self.lu.factor(&self.mat);
        self.lu_generation_matches = r.is_ok();
        if r.is_err() {
            lin.valid = false;
        }
        r
    }

    /// Rebuild the cached factorization at the stored linearization point (after a restore).
    fn rebuild_cached<M: DaeModel>(&mut self, model: &mut M) -> Result<(), LinalgError> {
        let lin = &self.st.lin;
        model.iteration_matrix(lin.t, &lin.q, &lin.v, &lin.qdd, &lin.lam, lin.cv, lin.ck, &mut self.mat);
        let r = self.lu.factor(&self.mat);
        self.lu_generation_matches = r.is_ok();
        r
    }

    /// Newton iteration for one step of size `h` from `cur` into `trial`.
    /// Returns Ok(true) when converged.
    fn newton<M: DaeModel>(&mut self, model: &mut M, h: f64) -> bool {
        let (n, m) = (self.n, self.m);
        let (cv, ck) = self.coeffs(h);
        self.trial.t = self.st.cur.t + h;
        // Predictor: linear extrapolation of q_ddot and lambda through the last two accepted steps
        // (constant after a restart or an event).
        let c = &self.st.cur;
        let r = if self.st.h_prev > 0.0 { (h / self.st.h_prev).min(1.0) } else { 0.0 };
        for i in 0..n {
            self.trial.qdd[i] = c.qdd[i] + r * (c.qdd[i] - self.st.qdd_prev[i]);
        }
        for i in 0..m {
            self.trial.lam[i] = c.lam[i] + r * (c.lam[i] - self.st.lam_prev[i]);
        }
        // The trial state must be a function of the saved state only (bit-identical restore):
        // build it from the predictor before any matrix is formed at it.
        self.update_trial(h);
        let mut fresh = false;
        let lin_ok = self.st.lin.valid && fmath::ln(self.st.lin.h / h).abs() <= fmath::ln(1.0 + 0.5);
        if !lin_ok {
            if self.refactor(model, h).is_err() {
                return false;
            }
            fresh = true;
        } else if !self.lu_generation_matches && self.rebuild_cached(model).is_err() {
            return false;
        }
        // Convergence is measured on the position AND velocity updates in units of the error
        // scales: in an index-3 formulation a loose position test leaves acceleration errors of
        // order eps / (beta' h^2), i.e. velocity noise of order eps / h at small h.
        let mut last = f64::INFINITY;
        let mut it = 0;
        // Largest contraction rate seen on this matrix (slow convergence: refactorize next step).
        let mut max_rate = 0.0f64;
        loop {
            self.update_trial(h);
            let tr = &self.trial;
            model.residual(tr.t, &tr.q, &tr.v, &tr.qdd, &tr.lam, &mut self.res);
            if self.res.iter().any(|x| !x.is_finite()) {
                return false;
            }
            if it >= self.settings.max_newton {
                // Too many iterations: once more with a fresh matrix at the current iterate.
                if fresh || self.refactor(model, h).is_err() {
                    return false;
                }
                fresh = true;
                it = 0;
                last = f64::INFINITY;
            }
            for i in 0..n {
                self.dx[i] = -self.res[i];
            }
            for i in n..n + m {
                self.dx[i] = -self.res[i] / ck;
            }
            self.lu.solve_in_place(&mut self.dx);
            let mut d = 0.0f64;
            for i in 0..n {
                let dqdd = self.dx[i];
                if !dqdd.is_finite() {
                    return false;
                }
                self.trial.qdd[i] += dqdd;
                // Velocity updates are judged against the tolerance or, if larger, the accuracy an
                // index-3 step can attain: a position round-off of 16 eps |q| becomes a velocity
                // noise of (gamma'/beta') 16 eps |q| / h. (A fixed slack, not the velocity error
                // that the position test admits, ~ sc(q) / (2.7 h): at the small steps after an
                // event that would leave velocity errors of 1e-5 m/s.)
                let sq = self.scale(i, self.trial.q[i]);
                let v_floor = (cv / ck) * 16.0 * f64::EPSILON * (1.0 + self.trial.q[i].abs());
                d = d.max((ck * dqdd).abs() / sq).max((cv * dqdd).abs() / (NEWTON_VELOCITY_SLACK * self.scale(i, self.trial.v[i]) + v_floor));
            }
            for i in 0..m {
                self.trial.lam[i] += self.dx[n + i];
            }
            it += 1;
            if it > 2 && d > 0.5 && d > 0.9 * last {
                // Diverging or too slow with this matrix: let the next pass of the loop retry
                // with a fresh one.
                it = self.settings.max_newton;
                last = f64::INFINITY;
                continue;
            }
            let prev = last;
            last = d;
            if it >= 2 {
                max_rate = max_rate.max(last / prev);
            }
            // Converged: tiny update, small estimated remaining error, or stagnation at the
            // round-off floor. (Below half the error tolerance, an update that no longer shrinks
            // is round-off: constraint residuals of 1e-16 m become velocity noise of order
            // 1e-16 / h.) The error left after the update is estimated from the contraction rate
            // `theta = |dx_k| / |dx_(k-1)|` as `theta / (1 - theta) |dx_k|` (Hairer & Wanner,
            // section IV.8), in units of the error scales.
            let stagnated = it > 1 && last <= 0.5 && last >= 0.5 * prev;
            let rate = last / prev;
            let remaining = if it >= 2 && rate < 0.9 { last * rate / (1.0 - rate) } else { f64::INFINITY };
            if last <= NEWTON_KAPPA || remaining <= NEWTON_KAPPA || stagnated {
                // The constraints must hold at the new iterate itself: evaluate them alone (the
                // full residual is not needed to accept it).
                self.update_trial(h);
                let tr = &self.trial;
                model.constraints(tr.t, &tr.q, &tr.v, &mut self.res[n..n + m]);
                let phi = &self.res[n..n + m];
                if phi.iter().any(|x| !x.is_finite()) {
                    return false;
                }
                let phimax = phi.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                if phimax <= self.settings.constraint_tol {
                    self.st.stats.newton_iterations += it as u64;
                    // Slow convergence on a stale matrix: refactorize at the next step.
                    if max_rate > 0.1 && !fresh {
                        self.st.lin.valid = false;
                    }
                    return true;
                }
            }
        }
    }

    /// Advance to exactly `t_end`. On error the state is left at the last accepted step.
    /// An advance shorter than [`H_TAYLOR`] (a master's sliver step, e.g. 2.2e-13 s from the
    /// rounding of its time grid) is one Taylor step ([`taylor_step`](Self::taylor_step)).
    pub fn advance_to<M: DaeModel>(&mut self, model: &mut M, t_end: f64) -> Result<(), IntegrationError> {
        if t_end > self.st.cur.t && t_end - self.st.cur.t < H_TAYLOR {
            return self.taylor_step(model, t_end);
        }
        while self.st.cur.t < t_end {
            self.step(model, Some(t_end))?;
        }
        Ok(())
    }

    /// The step size the next [`step`](Self::step) tries first (before any stretching onto a
    /// target, rejection or event location, which can only shorten a free step).
    pub fn planned_step(&self) -> f64 {
        if self.settings.adaptive {
            self.st.h_next.min(self.settings.h_max)
        } else {
            self.settings.h_max
        }
    }

    /// Let the model change the coordinates of the current state before the next step
    /// ([`DaeModel::recoordinate`]); the cached matrix and the predictor history are then void.
    /// [`step`](Self::step) calls it first; a caller that keeps the state at the start of a
    /// step (for the step's interpolant or a roll-back) calls it before taking that copy, so
    /// that both ends of the step are in the same coordinates. Idempotent.
    pub fn prepare<M: DaeModel>(&mut self, model: &mut M) {
        if model.recoordinate(&mut self.st.cur) {
            // New coordinates: the cached matrix and the predictor's history are void.
            self.st.lin.valid = false;
            self.st.h_prev = 0.0;
        }
    }

    /// Take one accepted step. With `t_end = Some(t)` the step ends on `t` or leaves at least a
    /// quarter of a step before it (the landing rules of [`advance_to`](Self::advance_to)); with
    /// `None` the step is the controller's own (at most [`planned_step`](Self::planned_step)):
    /// a free step whose sequence does not depend on any caller's time grid. On error the state
    /// is left at the last accepted step.
    pub fn step<M: DaeModel>(&mut self, model: &mut M, t_end: Option<f64>) -> Result<(), IntegrationError> {
        self.prepare(model);
        let tol = self.settings.tol;
        let ne = model.n_events();
        let t0 = self.st.cur.t;
        let mut h = self.planned_step();
        // Never leave a sliver before the target: stretch the step by up to 25 % to land on
        // it, or split what remains into two equal steps. (A sliver of 1e-9 s is numerically
        // hostile in an index-3 method: velocity noise grows like 1/h.)
        let mut clamped = false;
        if let Some(t_end) = t_end {
            let remaining = t_end - t0;
            if h * 1.25 >= remaining || remaining - h < 1e-12 * (1.0 + t_end.abs()) {
                h = remaining;
                clamped = true;
            } else if h * 2.0 > remaining {
                h = 0.5 * remaining;
            }
        }
        if ne > 0 {
            let c = &self.st.cur;
            model.events(c.t, &c.q, &c.v, &mut self.g0, &mut self.gd0);
        }
        let mut event_step = false;
        let err_acc;
        loop {
            if h < self.settings.h_min {
                return Err(IntegrationError::StepTooSmall {
                    t: t0,
                    h_min: self.settings.h_min,
                    reason: "Newton failed to converge or error test failed repeatedly".into(),
                });
            }
            model.begin_step(&self.st.cur);
            let ok = self.newton(model, h);
            if !ok {
                self.st.stats.rejected += 1;
                h *= 0.25;
                clamped = false;
                continue;
            }
            // Error estimate.
            let mut err = 0.0f64;
            if self.settings.adaptive {
                // Weighted RMS norm of the position error (as Adams' HHT and Newmark
                // integrators: velocities follow to one order lower, see the module docs).
                let cq = h * h * (self.beta - 1.0 / 6.0).abs();
                let c = &self.st.cur;
                let mut sum = 0.0;
                for i in 0..self.n {
                    let eq = cq * (self.trial.qdd[i] - c.qdd[i]).abs() / self.scale(i, self.trial.q[i]);
                    sum += eq * eq;
                }
                err = (sum / self.n as f64).sqrt().max(model.step_error(&self.st.cur, &self.trial, tol));
            }
            if err > 1.0 {
                self.st.stats.rejected += 1;
                h *= (0.9 * fmath::powf(err, -1.0 / 3.0)).clamp(0.2, 0.9);
                clamped = false;
                continue;
            }
            // Events: locate the earliest sign change and retake the step to end on it.
            if ne > 0 && !event_step {
                let tr = &self.trial;
                model.events(tr.t, &tr.q, &tr.v, &mut self.g1, &mut self.gd1);
                let mut tau_min = f64::INFINITY;
                for k in 0..ne {
                    let (a, b) = (self.g0[k], self.g1[k]);
                    // An event function within its resolution of zero at the step start has
                    // already crossed (an event step may end a hair short of the root).
                    if a.abs() <= model.event_resolution() {
                        continue;
                    }
                    if (a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0) {
                        let tau = hermite_root(a, self.gd0[k] * h, b, self.gd1[k] * h);
                        tau_min = tau_min.min(tau);
                    }
                }
                if tau_min.is_finite() && tau_min * h > (self.settings.h_min * 10.0).max(1e-10) && tau_min < 1.0 - 1e-6 {
                    // Land just past the root so the event state is on the far side.
                    h *= (tau_min + 1e-9).min(1.0);
                    event_step = true;
                    clamped = false;
                    continue;
                }
            }
            err_acc = err;
            break;
        }
        // Accept (a non-finite trial is never booked into the model's ledger).
        if self.trial.q.iter().chain(&self.trial.v).any(|x| !x.is_finite()) {
            return Err(IntegrationError::NonFinite { t: self.trial.t });
        }
        model.accept(&self.st.cur, &self.trial);
        self.st.qdd_prev.copy_from_slice(&self.st.cur.qdd);
        self.st.lam_prev.copy_from_slice(&self.st.cur.lam);
        self.st.h_prev = if event_step { 0.0 } else { h };
        self.st.cur.copy_from(&self.trial);
        if let Some(t_end) = t_end {
            if (t_end - self.st.cur.t).abs() < 1e-12 * (1.0 + t_end.abs()) {
                self.st.cur.t = t_end;
            }
        }
        self.st.stats.steps += 1;
        if event_step {
            self.st.stats.events += 1;
            self.st.h_next = self.settings.h_restart;
            // The restart's error history starts afresh (plain control for one step).
            self.st.err_prev = 0.0;
        } else if self.settings.adaptive {
            // PI step-size control (Gustafsson 1991; exponents 0.3/k and 0.4/k of the error
            // and of its change, k = 3 for the h^3 position indicator): smooth steps on
            // oscillating error estimates, where the plain controller grows h into rejections.
            let e = err_acc.max(1e-10);
            let ep = self.st.err_prev;
            let fac = if ep > 0.0 { STEP_SAFETY * fmath::powf(e, -0.7 / 3.0) * fmath::powf(ep, 0.4 / 3.0) } else { STEP_SAFETY * fmath::powf(e, -1.0 / 3.0) };
            let fac = fac.clamp(0.2, 2.0);
            self.st.err_prev = e;
            let hn = (h * fac).min(self.settings.h_max);
            self.st.h_next = if clamped { self.st.h_next.max(hn) } else { hn };
        }
        Ok(())
    }
}

impl GenAlpha {
    /// One step of `h = t_end - t < H_TAYLOR` by the second-order Taylor update at the current
    /// acceleration: `q += h v + h^2/2 q_ddot`, `v += h q_ddot`; `q_ddot`, `a`, `lambda`, the
    /// predictor history and the step controller are kept (they describe the motion at the same
    /// instant to within `h`). The constraints stay satisfied to `O(h^3)` at position level and
    /// `O(h^2)` at velocity level, since `Phi_q v = 0` and `Phi_q q_ddot = gamma` hold at the start.
    /// The model books the step as any other (`accept`: ledger, impulses).
    fn taylor_step<M: DaeModel>(&mut self, model: &mut M, t_end: f64) -> Result<(), IntegrationError> {
        self.prepare(model);
        let h = t_end - self.st.cur.t;
        model.begin_step(&self.st.cur);
        self.trial.copy_from(&self.st.cur);
        self.trial.t = t_end;
        let c = &self.st.cur;
        for i in 0..self.n {
            self.trial.q[i] = c.q[i] + h * c.v[i] + 0.5 * h * h * c.qdd[i];
            self.trial.v[i] = c.v[i] + h * c.qdd[i];
        }
        if self.trial.q.iter().chain(&self.trial.v).any(|x| !x.is_finite()) {
            return Err(IntegrationError::NonFinite { t: t_end });
        }
        model.accept(&self.st.cur, &self.trial);
        self.st.cur.copy_from(&self.trial);
        self.st.stats.steps += 1;
        Ok(())
    }
}

/// Dense output of one step: the state at `t` in `[s0.t, s1.t]` from the quintic Hermite
/// polynomial of each coordinate through `q`, `v` and `q_ddot` at both ends (exact for
/// polynomials of degree 5; error `O(h^6)` for smooth motion, below the method's own local
/// error `O(h^3)`), its derivatives for `v` and `q_ddot` (so the accelerations are continuous
/// from step to step and equal the integrator's at the ends); multipliers and `a` linear.
/// At `t == s1.t` the result is `s1` bit for bit (and `s0` at `s0.t`). The constraints hold
/// only to the interpolation error: for outputs, never for restarting the integration.
pub fn interpolate(s0: &StepState, s1: &StepState, t: f64, out: &mut StepState) {
    if t == s1.t {
        out.copy_from(s1);
        return;
    }
    if t == s0.t {
        out.copy_from(s0);
        return;
    }
    let h = s1.t - s0.t;
    let s = ((t - s0.t) / h).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    let (s4, s5) = (s3 * s, s3 * s2);
    // Basis (value): q0, h v0, h^2 a0, h^2 a1, h v1, q1.
    let b = [
        1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
        s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
        0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5,
        0.5 * s3 - s4 + 0.5 * s5,
        -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
        10.0 * s3 - 15.0 * s4 + 6.0 * s5,
    ];
    // First derivatives (per unit s).
    let d = [
        -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
        1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
        s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4,
        1.5 * s2 - 4.0 * s3 + 2.5 * s4,
        -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
        30.0 * s2 - 60.0 * s3 + 30.0 * s4,
    ];
    // Second derivatives (per unit s^2).
    let e = [
        -60.0 * s + 180.0 * s2 - 120.0 * s3,
        -36.0 * s + 96.0 * s2 - 60.0 * s3,
        1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3,
        3.0 * s - 12.0 * s2 + 10.0 * s3,
        -24.0 * s + 84.0 * s2 - 60.0 * s3,
        60.0 * s - 180.0 * s2 + 120.0 * s3,
    ];
    let (h2, ih, ih2) = (h * h, 1.0 / h, 1.0 / (h * h));
    out.t = t;
    for i in 0..s0.q.len() {
        let c = [s0.q[i], h * s0.v[i], h2 * s0.qdd[i], h2 * s1.qdd[i], h * s1.v[i], s1.q[i]];
        let (mut q, mut v, mut a) = (0.0, 0.0, 0.0);
        for k in 0..6 {
            q += b[k] * c[k];
            v += d[k] * c[k];
            a += e[k] * c[k];
        }
        out.q[i] = q;
        out.v[i] = v * ih;
        out.qdd[i] = a * ih2;
        out.a[i] = s0.a[i] + s * (s1.a[i] - s0.a[i]);
    }
    for i in 0..s0.lam.len() {
        out.lam[i] = s0.lam[i] + s * (s1.lam[i] - s0.lam[i]);
    }
}

/// Earliest root in (0, 1) of the cubic Hermite interpolant with end values `g0`, `g1` and end
/// slopes (per unit of the normalised step) `d0`, `d1`; bisection on a sign change.
pub fn hermite_root(g0: f64, d0: f64, g1: f64, d1: f64) -> f64 {
    let p = |s: f64| {
        let h00 = 2.0 * s * s * s - 3.0 * s * s + 1.0;
        let h10 = s * s * s - 2.0 * s * s + s;
        let h01 = -2.0 * s * s * s + 3.0 * s * s;
        let h11 = s * s * s - s * s;
        h00 * g0 + h10 * d0 + h01 * g1 + h11 * d1
    };
    // Scan for the first sign change (the cubic may cross more than once).
    let nscan = 16;
    let mut a = 0.0;
    let mut fa = g0;
    for k in 1..=nscan {
        let b = k as f64 / nscan as f64;
        let fb = p(b);
        if fa == 0.0 {
            return a;
        }
        if fa.signum() != fb.signum() {
            let (mut lo, mut hi, mut flo) = (a, b, fa);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let fm = p(mid);
                if fm.signum() == flo.signum() {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            return hi;
        }
        a = b;
        fa = fb;
    }
    1.0
}
