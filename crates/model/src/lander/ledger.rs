//! The energy ledger: kinetic, potential and stored energy, the powers of the force elements,
//! and their trapezoidal integration over each accepted step.
use super::*;
use touchdown_core::integrator::StepState;

/// Ledger inputs at one state (see `Lander::ledger_terms`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct LedgerTerms {
    /// Kinetic plus gravitational potential energy of the bodies.
    pub(super) mech: f64,
    pub(super) stored: f64,
    pub(super) p_absorbed: f64,
    pub(super) p_ext: f64,
    pub(super) fns: [f64; LEGS],
    pub(super) strokes: [f64; LEGS],
}

/// The ledger terms of the last accepted step's end state (a memo, not state: it is used only
/// when the next step starts from exactly that state).
#[derive(Clone, Debug, Default)]
pub(super) struct LedgerMemo {
    pub(super) valid: bool,
    pub(super) t: f64,
    pub(super) q: Vec<f64>,
    pub(super) v: Vec<f64>,
    pub(super) terms: LedgerTerms,
}

/// Accumulated quantities (part of the state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ledger {
    pub impulse: [f64; LEGS],
    pub dissipated: f64,
    pub work: f64,
    pub bottomed: [bool; LEGS],
    pub tipped: bool,
    /// When `tipped` was set: the time the stability margin crossed zero (linear between the
    /// ends of the step that found it negative), s; -1 while not tipped.
    pub tipped_time: f64,
    pub initial_total: f64,
    /// Energy that the step error test relates the ledger's per-step residual to, J:
    /// `max(KE0, m_total (1 m/s)^2 / 2)` (the floor set at construction, KE0 by
    /// `Lander::initial_state`).
    pub energy_scale: f64,
    /// Running maximum of the main strut's lower-node deflection `|Phi_P a|` per leg, m.
    pub peak_deflection: [f64; LEGS],
    /// Contact impulse per leg since the caller last reset it, N s (the `Simulation` resets it at
    /// each `advance_to`: the mean force over a communication step, exact even for a sliver of
    /// 1e-15 s, where a difference of the running `impulse` would be lost to round-off).
    pub window_impulse: [f64; LEGS],
    /// The last accepted step: the ledger's values at its start and its terms at both ends, from
    /// which [`Lander::ledger_at`] gives the running quantities at any time inside it (dense
    /// output of the ledger, consistent with its trapezoidal booking).
    pub step: StepBooking,
}

/// The booking of one accepted step `[t0, t1]` (part of the state, see [`Ledger::step`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepBooking {
    pub t0: f64,
    pub t1: f64,
    /// Contact normal force per leg at `t0` and at `t1`, N.
    pub fn0: [f64; LEGS],
    pub fn1: [f64; LEGS],
    /// Power absorbed by the force elements and external power at `t0` and `t1`, W.
    pub p_absorbed: [f64; 2],
    pub p_ext: [f64; 2],
    /// Stored energy at `t0`, J.
    pub stored0: f64,
    /// The ledger's values at `t0`.
    pub impulse0: [f64; LEGS],
    pub dissipated0: f64,
    pub work0: f64,
    pub bottomed0: [bool; LEGS],
    pub peak_deflection0: [f64; LEGS],
    pub tipped0: bool,
    /// The stability margin at `t1` (non-finite for a degenerate footprint), m.
    pub margin1: f64,
}

impl StepBooking {
    /// `int Fn_k dt` over `[ta, tb]` (inside the step) of the force linear between the step's
    /// ends: the trapezoidal rule the ledger books, continued inside the step, so that windows
    /// add up exactly to the booked impulse. Computed as `(tb - ta) * mean` (no difference of
    /// running sums: exact for a window of 1e-15 s too).
    pub fn fn_integral(&self, k: usize, ta: f64, tb: f64) -> f64 {
        let h = self.t1 - self.t0;
        if !(h > 0.0) || tb == ta {
            return 0.0;
        }
        let (sa, sb) = ((ta - self.t0) / h, (tb - self.t0) / h);
        (tb - ta) * (self.fn0[k] + (self.fn1[k] - self.fn0[k]) * 0.5 * (sa + sb))
    }
    /// `int p dt` over `[t0, t]` of a power linear between its end values `p`.
    fn power_integral(&self, p: [f64; 2], t: f64) -> f64 {
        let h = self.t1 - self.t0;
        if !(h > 0.0) {
            return 0.0;
        }
        let s = (t - self.t0) / h;
        (t - self.t0) * (p[0] + (p[1] - p[0]) * 0.5 * s)
    }
}

/// The ledger's running quantities at a time `t` inside the last accepted step (see
/// [`Lander::ledger_at`]); at its end, the ledger itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LedgerAt {
    pub t: f64,
    /// Contact impulse per leg so far, N s.
    pub impulse: [f64; LEGS],
    /// Work of thrust, wind and deck so far, J.
    pub work: f64,
    /// Dissipated energy so far, J: inside a step `D(t0) + int p_absorbed` before the change of
    /// the stored energy since `t0`, see [`dissipated`](Self::dissipated).
    pub dissipated_lin: f64,
    /// Stored energy at the step's start (`NaN` at the step's end: `dissipated_lin` is final).
    pub stored0: f64,
    /// Latches as of `t`: bottomed before this step; bottoming during it (then bottomed once
    /// the stroke passes the stop).
    pub bottomed: [bool; LEGS],
    pub bottoming: [bool; LEGS],
    /// Largest main-strut tip deflection at the step ends so far, m.
    pub peak_deflection: [f64; LEGS],
    /// Tipped over by `t` (the margin's zero crossing, linear within the step, is before `t`),
    /// and when.
    pub tipped: bool,
    pub tipped_time: f64,
}

impl LedgerAt {
    /// `energy.dissipated` at `t`, given the stored energy `stored` at the state at `t`: the
    /// work the force elements absorbed minus what they store.
    pub fn dissipated(&self, stored: f64) -> f64 {
        if self.stored0.is_nan() {
            self.dissipated_lin
        } else {
            self.dissipated_lin - (stored - self.stored0)
        }
    }
}

/// A step's energy residual may reach `STEP_ENERGY_FACTOR * tol * energy_scale` (measured
/// choice: with 3 the ledger closes within 5e-4 of KE0 in every case at 1e-6, at 80 % of the
/// cost of a factor 1 for the 5-mode model; docs/flexible-bodies.md, "Step size and accuracy").
pub(super) const STEP_ENERGY_FACTOR: f64 = 3.0;

impl Lander {
    /// The ledger at time `t` of the last accepted step `[t0, t1]` (`t0 <= t <= t1`): the
    /// impulses, work and absorbed energy integrated over `[t0, t]` with the powers linear
    /// between the step's ends (the trapezoidal rule of the booking, continued inside the step:
    /// reading at `t1` gives the booked values, and every reading is a function of `t` alone,
    /// whatever the times read before). At `t1` (or with no step booked) the ledger itself.
    pub fn ledger_at(&self, t: f64) -> LedgerAt {
        let l = &self.st.ledger;
        let b = &l.step;
        if t >= b.t1 || !(b.t1 > b.t0) || t < b.t0 {
            return LedgerAt {
                t,
                impulse: l.impulse,
                work: l.work,
                dissipated_lin: l.dissipated,
                stored0: f64::NAN,
                bottomed: l.bottomed,
                bottoming: [false; LEGS],
                peak_deflection: l.peak_deflection,
                tipped: l.tipped,
                tipped_time: l.tipped_time,
            };
        }
        let impulse = std::array::from_fn(|k| b.impulse0[k] + b.fn_integral(k, b.t0, t));
        let tipped = b.tipped0 || (l.tipped && t >= l.tipped_time);
        LedgerAt {
            t,
            impulse,
            work: b.work0 + b.power_integral(b.p_ext, t),
            dissipated_lin: b.dissipated0 + b.power_integral(b.p_absorbed, t),
            stored0: b.stored0,
            bottomed: b.bottomed0,
            bottoming: std::array::from_fn(|k| l.bottomed[k] && !b.bottomed0[k]),
            peak_deflection: b.peak_deflection0,
            tipped,
            tipped_time: if tipped { l.tipped_time } else { -1.0 },
        }
    }

    /// Body `b`'s kinetic energy, potential energy (gravity) and modal strain energy.
    pub(super) fn body_energies(&self, b: usize) -> (f64, f64, f64) {
        let kin = &self.kin[b];
        if let Some(fl) = &self.flex[b] {
            let mc = &self.mc[b];
            (self.flex_kinetic_energy(b, fl), fl.rigid.mass * self.gravity * fl.com(kin, mc).z, fl.strain_energy(mc))
        } else {
            let ine = &self.inertia[b];
            (ine.kinetic_energy(kin), ine.mass * self.gravity * ine.com(kin).z, 0.0)
        }
    }

    /// Energy: kinetic, potential, stored (strain).
    pub fn energies(&self, t: f64) -> (f64, f64, f64) {
        let springs: [SpringEval; LEGS] = std::array::from_fn(|k| self.spring_eval(k));
        let contacts: [ContactEval; LEGS] = std::array::from_fn(|k| self.contact_eval(k, t));
        let cabin: [ContactEval; CABIN_CONTACTS] = std::array::from_fn(|e| self.cabin_contact_eval(e, t));
        self.energies_from(&springs, &contacts, &cabin)
    }

    /// [`energies`](Self::energies) from the springs', footpads' and cabin contacts' evaluations
    /// at the current kinematics (for a caller that has them already).
    pub fn energies_from(&self, springs: &[SpringEval; LEGS], contacts: &[ContactEval; LEGS], cabin: &[ContactEval; CABIN_CONTACTS]) -> (f64, f64, f64) {
        let mut ke = 0.0;
        let mut pe = 0.0;
        let mut se = 0.0;
        for b in 0..BODIES {
            let (k, p, s) = self.body_energies(b);
            ke += k;
            pe += p;
            se += s;
        }
        for k in 0..LEGS {
            se += springs[k].stored + contacts[k].stored;
        }
        for ce in cabin {
            if ce.delta > 0.0 {
                se += ce.stored;
            }
        }
        (ke, pe, se)
    }

    /// What the ledger needs at the current kinematics, with each leg's spring and contact
    /// evaluated once: stored energy (modal strain, springs and stops, contacts), the power the
    /// force elements absorb (`sum F s_dot - F_contact . v_rel` + modal damping and stiffness), the
    /// external power (thrust, wind, moving deck), contact forces and strokes.
    pub(super) fn ledger_terms(&self, t: f64) -> LedgerTerms {
        let mut stored = 0.0;
        let mut mech = 0.0;
        for b in 0..BODIES {
            let (ke, pe, se) = self.body_energies(b);
            mech += ke + pe;
            stored += se;
        }
        let mut p_absorbed = 0.0;
        let mut p_ext = 0.0;
        let mut fns = [0.0; LEGS];
        let mut strokes = [0.0; LEGS];
        for k in 0..LEGS {
            let sp = self.spring_eval(k);
            p_absorbed += sp.force * sp.sdot;
            let ce = self.contact_eval(k, t);
            p_absorbed -= ce.force.dot(&ce.v_rel);
            p_ext += ce.force.dot(&ce.v_deck);
            fns[k] = ce.fn_;
            strokes[k] = sp.s;
            stored += sp.stored + ce.stored;
        }
        // The cabin's contacts, booked as the footpads' (nothing while it is clear of the deck).
        for e in 0..CABIN_CONTACTS {
            let ce = self.cabin_contact_eval(e, t);
            if ce.delta > 0.0 {
                p_absorbed -= ce.force.dot(&ce.v_rel);
                p_ext += ce.force.dot(&ce.v_deck);
                stored += ce.stored;
            }
        }
        for b in 0..BODIES {
            if let Some(fl) = &self.flex[b] {
                let (pd, pe) = fl.modal_powers(&self.mc[b]);
                p_absorbed += pd + pe;
            }
        }
        let kc = &self.kin[0];
        p_ext += self.thrust_force(t).dot(&kc.point_vel(&self.thrust_point));
        if self.wind_enable {
            p_ext += self.st.wind_force.dot(&kc.point_vel(&self.wind_point));
        }
        LedgerTerms { mech, stored, p_absorbed, p_ext, fns, strokes }
    }

    /// Ledger terms at `s`, from a memo when `s` is to the bit the state it holds (the end of the
    /// last accepted step, or the last trial the error test saw), else evaluated. Leaves the
    /// kinematics at `s` only when evaluated.
    pub(super) fn terms_at(&mut self, s: &StepState) -> LedgerTerms {
        for c in [&self.ledger_memo, &self.trial_memo] {
            if c.valid && c.t == s.t && c.q == s.q && c.v == s.v {
                return c.terms;
            }
        }
        self.update_kin(&s.q, &s.v);
        self.ledger_terms(s.t)
    }

    pub(super) fn remember(memo: &mut LedgerMemo, s: &StepState, terms: LedgerTerms) {
        memo.valid = true;
        memo.t = s.t;
        memo.q.copy_from_slice(&s.q);
        memo.v.copy_from_slice(&s.v);
        memo.terms = terms;
    }

    /// The ledger's residual over one step, J: the external work minus the absorbed energy minus
    /// the change of kinetic and potential energy (trapezoidal rule, as the ledger books it; the
    /// stored energy cancels).
    pub(super) fn step_residual(a: &LedgerTerms, b: &LedgerTerms, h: f64) -> f64 {
        0.5 * h * (a.p_ext + b.p_ext) - 0.5 * h * (a.p_absorbed + b.p_absorbed) - (b.mech - a.mech)
    }

    /// Update the ledger over an accepted step (trapezoidal rule on the powers).
    pub(super) fn ledger_step(&mut self, s0: &StepState, s1: &StepState) {
        let h = s1.t - s0.t;
        // The start of this step is usually the end of the previous one, and its end the trial
        // the error test evaluated: reuse their terms when the states are the same to the bit
        // (a restore or a retaken step simply misses the memo).
        let a = self.terms_at(s0);
        let b = self.terms_at(s1);
        // Kinematics at the step's end (for the deflection and stability checks below).
        self.update_kin(&s1.q, &s1.v);
        Self::remember(&mut self.ledger_memo, s1, b);
        let l = &self.st.ledger;
        let mut booking = StepBooking {
            t0: s0.t,
            t1: s1.t,
            fn0: a.fns,
            fn1: b.fns,
            p_absorbed: [a.p_absorbed, b.p_absorbed],
            p_ext: [a.p_ext, b.p_ext],
            stored0: a.stored,
            impulse0: l.impulse,
            dissipated0: l.dissipated,
            work0: l.work,
            bottomed0: l.bottomed,
            peak_deflection0: l.peak_deflection,
            tipped0: l.tipped,
            margin1: 0.0,
        };
        self.st.ledger.dissipated += 0.5 * h * (a.p_absorbed + b.p_absorbed) - (b.stored - a.stored);
        self.st.ledger.work += 0.5 * h * (a.p_ext + b.p_ext);
        for k in 0..LEGS {
            self.st.ledger.impulse[k] += 0.5 * h * (a.fns[k] + b.fns[k]);
            self.st.ledger.window_impulse[k] += 0.5 * h * (a.fns[k] + b.fns[k]);
            if b.strokes[k] > self.s_max {
                self.st.ledger.bottomed[k] = true;
            }
            let d = self.tip_deflection(k);
            if d > self.st.ledger.peak_deflection[k] {
                self.st.ledger.peak_deflection[k] = d;
            }
        }
        let m1 = self.stability_margin(s1.t);
        booking.margin1 = m1;
        self.st.ledger.step = booking;
        if m1 < 0.0 && !self.st.ledger.tipped {
            self.st.ledger.tipped = true;
            // The crossing, linear in the margin over the step (at its end if the margin
            // was already negative or is not finite: a degenerate footprint).
            self.update_kin(&s0.q, &s0.v);
            let m0 = self.stability_margin(s0.t);
            self.update_kin(&s1.q, &s1.v);
            self.st.ledger.tipped_time = if m0 >= 0.0 && m1.is_finite() { s0.t + (s1.t - s0.t) * m0 / (m0 - m1) } else { s1.t };
        }
    }
}
