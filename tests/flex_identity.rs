//! `modes = 0` is exactly the rigid model: case 1 (adaptive steps) and a fixed-step run give the
//! same outputs as the rigid model did before the flexible bodies existed, to 1e-12 relative.
//! The flex branch recorded its reference values at commit d5a67eb (pre-flex) and matched them
//! bitwise; the values below were re-recorded after the merge because two numerical changes that
//! landed meanwhile (plain-loop triangular solves, one Newton retry path, no sliver steps before a
//! target time) move the converged
//! iterates at the Newton tolerance (~2e-8 relative here). A deliberate numerical change to the
//! integrator or the linear algebra re-records them (`--nocapture` prints them); any other
//! difference means the flexible generalisation changed the rigid model.
use touchdown::model::config::{Config, ParamValue, Setup};
use touchdown::sim::{Inputs, SimOptions, Simulation};

fn setup(case: i32) -> Setup {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    c.set("modes", ParamValue::Integer(0)).unwrap();
    c.resolve().unwrap()
}

/// (stroke leg 1, body z, body vz, body az, fn leg 1, main joint force leg 1, kinetic energy,
/// dissipated, steps) at t = 0.6 s.
fn probe(opts: &SimOptions) -> [f64; 9] {
    let mut sim = Simulation::build(&setup(1), Inputs::default(), opts).unwrap();
    sim.advance_to(0.6).unwrap();
    let o = sim.outputs();
    [
        o.legs[0].stroke,
        o.body_pos[2],
        o.body_vel[2],
        o.body_acc[2],
        o.legs[0].fn_,
        o.legs[0].main_joint_force,
        o.energy.kinetic,
        o.energy.dissipated,
        o.solver_steps as f64,
    ]
}

fn check(name: &str, got: [f64; 9], want: [f64; 9]) {
    println!("{name}: {:?}", got.map(|x| format!("{x:e}")));
    for i in 0..9 {
        let tol = 1e-12 * want[i].abs().max(1e-300);
        assert!((got[i] - want[i]).abs() <= tol, "{name}[{i}]: {:e} vs rigid reference {:e}", got[i], want[i]);
    }
}

#[test]
fn modes_zero_reproduces_the_rigid_model_adaptive() {
    check("adaptive", probe(&SimOptions::default()), ADAPTIVE);
}

#[test]
fn modes_zero_reproduces_the_rigid_model_fixed_step() {
    let opts = SimOptions { fixed_step: Some(1e-3), ..SimOptions::default() };
    check("fixed", probe(&opts), FIXED);
}

const ADAPTIVE: [f64; 9] = [7.39535974684285e-2, 6.673165167298617e0, -6.698939237194083e-2, 1.783226385989972e-2, 2.3044190509775504e4, 3.485079677633446e4, 1.959538189263036e1, 2.1051622101738096e4, 8.76e2];
const FIXED: [f64; 9] = [6.370710148987768e-2, 6.6961212512772255e0, -7.272241509770674e-2, 1.6257039029553166e-2, 2.3040740658296647e4, 3.343981069217825e4, 2.311094176936206e1, 3.167495824485413e4, 6.37e2];
