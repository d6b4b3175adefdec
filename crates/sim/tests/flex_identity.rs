//! `modes = 0` is exactly the rigid model: case 1 (adaptive steps) and a fixed-step run give the
//! same outputs as the rigid model did before the flexible bodies existed, to 1e-12 relative.
//! The flex branch recorded its reference values at commit d5a67eb (pre-flex) and matched them
//! bitwise; the values below were re-recorded after the merge because two numerical changes that
//! landed meanwhile (plain-loop triangular solves, one Newton retry path, no sliver steps before a
//! target time) move the converged
//! iterates at the Newton tolerance (~2e-8 relative here). Re-recorded again in session 2 for the
//! position error test, the energy step test, the PI step control and the Newton stopping rule
//! (adaptive values moved by ~1e-4; the fixed 1 ms steps are far too coarse for the contact's
//! 20 us damping time, so
//! that run amplifies any change of the iterates: it pins the code path, not physics). A
//! deliberate numerical change to the
//! integrator or the linear algebra re-records them (`--nocapture` prints them); any other
//! difference means the flexible generalisation changed the rigid model.
//!
//! These recorded values pin the code path only; the physics oracle of the flexible model's
//! rigid limit is `flex_stiff_limit.rs` (issue 13): with the struts' E and G multiplied by
//! 10 .. 1e3 the flexible model converges to this rigid one as 1/E, and at 1e6 to the
//! integration's noise.
use touchdown_sim::config::{Config, ParamValue, Setup};
use touchdown_sim::{Inputs, SimOptions, Simulation};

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

const ADAPTIVE: [f64; 9] = [7.395598565125416e-2, 6.673160006081952e0, -6.698795307227857e-2, 1.783281852806816e-2, 2.30441916313653e4, 3.485113716198465e4, 1.9594536418006832e1, 2.105293170663659e4, 2.36e2];
const FIXED: [f64; 9] = [6.547698955118697e-2, 6.692360650060842e0, -7.182433657242761e-2, 1.6610574203689457e-2, 2.3049334809044907e4, 3.367763720694051e4, 2.2541028685275297e1, 2.8977506292377486e4, 6.58e2];
