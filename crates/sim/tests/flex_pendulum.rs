//! A single flexible body (the main strut's Craig-Bampton modal body, 3 modes, no damping)
//! swinging as a pendulum about its interface node B under gravity, with an initial modal
//! velocity: the total energy (kinetic + potential + modal strain) is conserved within 0.1 % of
//! the kinetic energy over 2 s. Exercises the full-coupling mass matrix, the quadratic velocity
//! vector, the modal stiffness and the joint rows at a deformed point (eval_flex).
use touchdown_core::body::{BodyKin, FlexInertia, ModalCoords, ModalVec, MAX_MODES};
use touchdown_core::integrator::{DaeModel, GaSettings, GenAlpha, StepState};
use touchdown_core::joint::{Row, RowModes, RIGID_SLOT};
use touchdown_core::math::{M3, V3};
use touchdown_model::lander::{flex_inertia, flexible_parts};
use touchdown_model::vehicle::Vehicle;

const N: usize = 3;
const G: f64 = 9.81;

struct Pendulum {
    fl: FlexInertia,
    rows: Vec<Row>,
    table: Vec<ModalVec>,
    ground: BodyKin,
}

impl Pendulum {
    fn kin(&self, q: &[f64], v: &[f64]) -> (BodyKin, ModalCoords) {
        (BodyKin::new(&q[..6], &v[..6]), ModalCoords::new(q, v))
    }
    fn modes(&self) -> RowModes {
        RowModes { i: [0, RIGID_SLOT], j: RIGID_SLOT }
    }
    fn energy(&self, q: &[f64], v: &[f64]) -> (f64, f64) {
        let (k, m) = self.kin(q, v);
        let ke = self.fl.kinetic_energy(&k, &m);
        (ke, ke + self.fl.rigid.mass * G * self.fl.com(&k, &m).z + self.fl.strain_energy(&m))
    }
}

impl DaeModel for Pendulum {
    fn n(&self) -> usize {
        6 + N
    }
    fn m(&self) -> usize {
        3
    }
    fn partition(&self) -> (Vec<Vec<usize>>, Vec<usize>) {
        (vec![(0..12).collect()], vec![])
    }
    fn residual(&mut self, _t: f64, q: &[f64], v: &[f64], qdd: &[f64], lam: &[f64], r: &mut [f64]) {
        let (k, m) = self.kin(q, v);
        let nb = 6 + N;
        let mut mm = vec![0.0; nb * nb];
        self.fl.mass_matrix(&k, &m, &mut mm);
        let mut qv = vec![0.0; nb];
        let mut qg = vec![0.0; nb];
        self.fl.quadratic_velocity(&k, &m, &mut qv);
        self.fl.gravity(&k, &m, &V3::new(0.0, 0.0, -G), &mut qg);
        for i in 0..nb {
            r[i] = -(qv[i] + qg[i]) + (0..nb).map(|j| mm[i * nb + j] * qdd[j]).sum::<f64>();
        }
        for j in 0..N {
            r[6 + j] += self.fl.k[j] * m.a[j];
        }
        let none = ModalCoords::none();
        for (l, row) in self.rows.iter().enumerate() {
            let e = row.eval_flex(&self.modes(), &k, &m, &self.ground, &none, &self.table, false);
            for c in 0..6 {
                r[c] += e.ev.ji[c] * lam[l];
            }
            for c in 0..N {
                r[6 + c] += e.mi[c] * lam[l];
            }
            r[nb + l] = e.ev.phi;
        }
    }
    fn constraints(&mut self, _t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        let (k, m) = self.kin(q, v);
        let none = ModalCoords::none();
        for (l, row) in self.rows.iter().enumerate() {
            out[l] = row.eval_flex(&self.modes(), &k, &m, &self.ground, &none, &self.table, false).ev.phi;
        }
    }
    fn iteration_matrix(&mut self, _t: f64, q: &[f64], v: &[f64], _qdd: &[f64], _lam: &[f64], _cv: f64, ck: f64, mat: &mut [f64]) {
        let (k, m) = self.kin(q, v);
        let nb = 6 + N;
        let nt = nb + 3;
        mat.fill(0.0);
        let mut mm = vec![0.0; nb * nb];
        self.fl.mass_matrix(&k, &m, &mut mm);
        for i in 0..nb {
            for j in 0..nb {
                mat[i * nt + j] = mm[i * nb + j];
            }
        }
        for j in 0..N {
            mat[(6 + j) * nt + 6 + j] += ck * self.fl.k[j];
        }
        let none = ModalCoords::none();
        for (l, row) in self.rows.iter().enumerate() {
            let e = row.eval_flex(&self.modes(), &k, &m, &self.ground, &none, &self.table, false);
            for c in 0..nb {
                let x = if c < 6 { e.ev.ji[c] } else { e.mi[c - 6] };
                mat[(nb + l) * nt + c] = x;
                mat[c * nt + nb + l] = x;
            }
        }
    }
    fn gamma(&mut self, _t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        let (k, m) = self.kin(q, v);
        let none = ModalCoords::none();
        for (l, row) in self.rows.iter().enumerate() {
            out[l] = row.eval_flex(&self.modes(), &k, &m, &self.ground, &none, &self.table, true).ev.gamma;
        }
    }
    fn n_events(&self) -> usize {
        0
    }
    fn events(&mut self, _t: f64, _q: &[f64], _v: &[f64], _g: &mut [f64], _gdot: &mut [f64]) {}
    fn accept(&mut self, _s0: &StepState, _s1: &StepState) {}
}

#[test]
fn flexible_pendulum_without_damping_conserves_energy() {
    // The main strut's 3 lowest modes (`flex.basis = "lowest"`): the test is about the floating
    // frame's energy consistency, for which any modes do; these keep it cheap (the default
    // Craig-Bampton basis adds the 6 constraint modes, up to 2.8 kHz).
    let mut veh = Vehicle::reference();
    veh.flex.basis = touchdown_model::vehicle::FlexBasis::Lowest;
    let parts = flexible_parts(&veh, N).expect("modal parts");
    assert_eq!(parts[0].n_modes(), N);
    let main = &parts[0];
    let mut fl = flex_inertia(main, &M3::identity());
    fl.c.iter_mut().for_each(|c| *c = 0.0);
    let b = &main.interface[0];
    let mut mv = ModalVec { n: N, cols: [V3::zeros(); MAX_MODES] };
    for j in 0..N {
        mv.cols[j] = V3::new(b.phi[(0, j)], b.phi[(1, j)], b.phi[(2, j)]);
    }
    let ui = b.pos;
    let rows = (0..3).map(|axis| Row::Point { axis, ui, uj: V3::zeros() }).collect();
    let mut p = Pendulum { fl, rows, table: vec![mv], ground: BodyKin::new(&[0.0; 6], &[0.0; 6]) };
    // Pivot at the origin; swinging about y at 1 rad/s (angles stay below 60 deg), modes excited (consistent velocities).
    let w = V3::new(0.0, 1.0, 0.0);
    let ad = [0.3, -0.2, 0.25];
    let mut q0 = vec![0.0; 6 + N];
    q0[..3].copy_from_slice((-ui).as_slice());
    let mut v0 = vec![0.0; 6 + N];
    let phi_ad = mv.cols[0] * ad[0] + mv.cols[1] * ad[1] + mv.cols[2] * ad[2];
    let rd = -(w.cross(&ui) + phi_ad);
    v0[..3].copy_from_slice(rd.as_slice());
    v0[3..6].copy_from_slice(w.as_slice());
    v0[6..].copy_from_slice(&ad);
    let (ke0, e0) = p.energy(&q0, &v0);
    let settings = GaSettings { rho_inf: 0.95, tol: 1e-6, h_max: 1e-3, ..GaSettings::default() };
    let mut ga = GenAlpha::new(&mut p, settings, 0.0, &q0, &v0).expect("init");
    let mut worst: f64 = 0.0;
    let mut max_a: f64 = 0.0;
    for i in 1..=200 {
        ga.advance_to(&mut p, i as f64 * 0.01).expect("step");
        let (q, v) = (ga.st.cur.q.clone(), ga.st.cur.v.clone());
        worst = worst.max((p.energy(&q, &v).1 - e0).abs());
        max_a = max_a.max(q[6..].iter().fold(0.0f64, |m, x| m.max(x.abs())));
    }
    println!("KE0 {ke0:.6} J, E0 {e0:.6} J, worst |dE| {worst:.3e} J ({:.4} % of KE0), max |a| {max_a:.3e}, steps {}", 100.0 * worst / ke0, ga.st.stats.steps);
    assert!(max_a > 1e-4, "the modes must actually vibrate");
    // measured 2.9e-5 of KE0 (README: 3e-5); bound 1e-4, 3.4x (was 1e-3)
    assert!(worst < 1e-4 * ke0, "energy drift {worst} J of KE0 {ke0} J");
}
