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
}

/// A step's energy residual may reach `STEP_ENERGY_FACTOR * tol * energy_scale` (measured
/// choice: with 3 the ledger closes within 5e-4 of KE0 in every case at 1e-6, at 80 % of the
/// cost of a factor 1 for the 5-mode model; docs/flexible-bodies.md, "Step size and accuracy").
pub(super) const STEP_ENERGY_FACTOR: f64 = 3.0;

impl Lander {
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
            se += self.spring_eval(k).stored + self.contact_eval(k, t).stored;
        }
        for e in 0..CABIN_CONTACTS {
            let ce = self.cabin_contact_eval(e, t);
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
