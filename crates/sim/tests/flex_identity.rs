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
//! integrator or the linear algebra re-records them (`--nocapture` prints them; re-recorded after
//! main's 86eda8d, the blocks' LU written in LAPACK getf2 order and fmath: adaptive values moved by
//! ~7e-6, one step more); any other
//! difference means the flexible generalisation changed the rigid model.
//!
//! These recorded values pin the code path only; the physics oracle of the flexible model's
//! rigid limit is `flex_stiff_limit.rs` (issue 13): with the struts' E and G multiplied by
//! 10 .. 1e3 the flexible model converges to this rigid one as 1/E, and at 1e6 to the
//! integration's noise. Re-recorded for the fixed-order LU kernel and `core::fmath` (issue 16:
//! the same bits on every platform): the adaptive values moved by up to 2.5e-4 (body.az, 1 step
//! more), the fixed-step run by up to 8e-4 (stroke; 10 steps more).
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
    // Landing on 0.6 s (the pinned code path: the steps as the rigid model took them).
    sim.advance_exactly_to(0.6).unwrap();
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

const ADAPTIVE: [f64; 9] = [
    7.395543923064163e-2,
    6.67316120475819e0,
    -6.698825379902529e-2,
    1.783723486820577e-2,
    2.3044251122024234e4,
    3.4851060738072796e4,
    1.95947126600516e1,
    2.1052827340178712e4,
    2.37e2,
];
const FIXED: [f64; 9] = [
    6.542402315168366e-2,
    6.692352160979511e0,
    -7.182386984616532e-2,
    1.660419053754726e-2,
    2.3035626846578765e4,
    3.366727058272996e4,
    2.2540552905074186e1,
    2.9151954446084048e4,
    6.68e2,
];
