//! `modes = 0` is exactly the rigid model: case 1 (adaptive steps) and a fixed-step run give the
//! same outputs as the rigid model did before the flexible bodies existed (reference values
//! recorded from commit d5a67eb with this same test, printed by `--nocapture`), to 1e-12 relative.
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

const ADAPTIVE: [f64; 9] = [7.395359883335179e-2, 6.673165164313545e0, -6.698939397244047e-2, 1.7835338781547368e-2, 2.304419610068244e4, 3.485079651976956e4, 1.9595383467060792e1, 2.1051622188372374e4, 8.76e2];
const FIXED: [f64; 9] = [6.370710301711152e-2, 6.6961212464794375e0, -7.272241604968734e-2, 1.6255225707613244e-2, 2.3040731720378793e4, 3.343981099018534e4, 2.311094238393366e1, 3.16749575031674e4, 6.38e2];
