//! Diagnostic: linearised system modes of a case at time T (dump M, C, K, Phi_q for numpy).
use touchdown::core::integrator::DaeModel;
use touchdown::model::config::{Config, ParamValue};
use touchdown::sim::Simulation;
use std::io::Write;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let case: i32 = a[1].parse().unwrap();
    let modes: i32 = a[2].parse().unwrap();
    let t: f64 = a[3].parse().unwrap();
    let out = &a[4];
    let mut cfg = Config::from_vehicle_file(&touchdown::packaging::repo_resources().join("vehicle.toml")).unwrap();
    cfg.set("case", ParamValue::Integer(case)).unwrap();
    cfg.set("modes", ParamValue::Integer(modes)).unwrap();
    let mut sim = Simulation::new(&cfg.resolve().unwrap()).unwrap();
    sim.advance_to(t).unwrap();
    let s = sim.step_state().clone();
    let mut l = sim.lander().clone();
    let (n, m) = (l.n(), l.m());
    let mut w = vec![0.0; n];
    l.error_weights(&mut w);
    eprintln!("weights leg1: {:?}", &w[6..33]);
    let mut r0 = vec![0.0; n + m];
    let zero = vec![0.0; n];
    // M from the iteration matrix with cv = ck = 0.
    let mut mat = vec![0.0; (n + m) * (n + m)];
    l.iteration_matrix(s.t, &s.q, &s.v, &s.qdd, &s.lam, 0.0, 0.0, &mut mat);
    let mut f = std::fs::File::create(format!("{out}_M.txt")).unwrap();
    for i in 0..n + m {
        let row: Vec<String> = (0..n + m).map(|j| format!("{:e}", mat[i * (n + m) + j])).collect();
        writeln!(f, "{}", row.join(" ")).unwrap();
    }
    // K, C by central differences of the residual (lambda, qdd fixed).
    let mut kf = std::fs::File::create(format!("{out}_K.txt")).unwrap();
    let mut cf = std::fs::File::create(format!("{out}_C.txt")).unwrap();
    let mut kcols = vec![vec![0.0; n + m]; n];
    let mut ccols = vec![vec![0.0; n + m]; n];
    let (mut rp, mut rm) = (vec![0.0; n + m], vec![0.0; n + m]);
    for j in 0..n {
        let hq = 1e-7 * (1.0 + s.q[j].abs());
        let mut q = s.q.clone();
        q[j] += hq;
        l.residual(s.t, &q, &s.v, &s.qdd, &s.lam, &mut rp);
        q[j] -= 2.0 * hq;
        l.residual(s.t, &q, &s.v, &s.qdd, &s.lam, &mut rm);
        for i in 0..n + m { kcols[j][i] = (rp[i] - rm[i]) / (2.0 * hq); }
        let hv = 1e-6 * (1.0 + s.v[j].abs());
        let mut v = s.v.clone();
        v[j] += hv;
        l.residual(s.t, &s.q, &v, &s.qdd, &s.lam, &mut rp);
        v[j] -= 2.0 * hv;
        l.residual(s.t, &s.q, &v, &s.qdd, &s.lam, &mut rm);
        for i in 0..n + m { ccols[j][i] = (rp[i] - rm[i]) / (2.0 * hv); }
    }
    for i in 0..n + m {
        let row: Vec<String> = (0..n).map(|j| format!("{:e}", kcols[j][i])).collect();
        writeln!(kf, "{}", row.join(" ")).unwrap();
        let row: Vec<String> = (0..n).map(|j| format!("{:e}", ccols[j][i])).collect();
        writeln!(cf, "{}", row.join(" ")).unwrap();
    }
    l.residual(s.t, &s.q, &s.v, &s.qdd, &s.lam, &mut r0);
    let _ = zero;
    let mut qf = std::fs::File::create(format!("{out}_q.txt")).unwrap();
    for i in 0..n { writeln!(qf, "{:e} {:e} {:e}", s.q[i], s.v[i], s.qdd[i]).unwrap(); }
    eprintln!("n {n} m {m} t {} max|r0| {:e}", s.t, r0.iter().fold(0.0f64, |a, x| a.max(x.abs())));
}
#[allow(dead_code)]
fn weights() {}
