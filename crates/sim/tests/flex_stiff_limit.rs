//! The flexible model tends to the rigid one as the struts stiffen (issue 13, item 1): the
//! oracle of `modes > 0` is the rigid model (`modes = 0`, a separate code path for every body),
//! not a recorded value. With E and G of all three flexible parts multiplied by f, the struts'
//! deflections under a given load scale as 1/f, so every difference between the flexible and
//! the rigid model must fall as 1/f until it reaches the integration's own noise.
//!
//! Run: `cargo test --release -p touchdown-sim --test flex_stiff_limit -- --nocapture`.
use touchdown_sim::config::{Config, ParamValue, Setup};
use touchdown_sim::{Inputs, SimOptions, Simulation};

fn setup(modes: i32, stiffen: f64, tol: &str) -> Setup {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(1)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set_from_str("solver.tolerance", tol).unwrap();
    let mut s = c.resolve().unwrap();
    let f = &mut s.vehicle.flex;
    for t in [&mut f.main_strut, &mut f.spring_rod, &mut f.aux_strut] {
        t.youngs_modulus *= stiffen;
        t.shear_modulus *= stiffen;
    }
    s
}

/// (body z at t = 0, i.e. the hanging legs' static deflection; then at t = `t1`: stroke leg 1,
/// body z, body vz, Fn leg 1, main-joint force leg 1, kinetic energy)
fn probe(modes: i32, stiffen: f64, opts: &SimOptions, tol: &str, t1: f64) -> [f64; 7] {
    let mut sim = Simulation::build(&setup(modes, stiffen, tol), Inputs::default(), opts).unwrap();
    let z0 = sim.outputs().body_pos[2];
    sim.advance_to(t1).unwrap();
    let o = sim.outputs();
    [z0, o.legs[0].stroke, o.body_pos[2], o.body_vel[2], o.legs[0].fn_, o.legs[0].main_joint_force, o.energy.kinetic]
}

#[test]
fn explore() {
    for (name, opts, tol, t1) in [
        ("fixed 0.1 ms", SimOptions { fixed_step: Some(1e-4), ..SimOptions::default() }, "1e-6", 0.3),
        ("adaptive 1e-8", SimOptions::default(), "1e-8", 0.3),
    ] {
        let r = probe(0, 1.0, &opts, tol, t1);
        println!("{name} rigid: {r:?}");
        for f in [1.0, 10.0, 1e2, 1e3, 1e4, 1e6] {
            let x = probe(3, f, &opts, tol, t1);
            let d: Vec<String> = (0..7).map(|i| format!("{:.3e}", (x[i] - r[i]).abs() / r[i].abs())).collect();
            println!("{name} f = {f:e}: rel diff {d:?}");
        }
    }
}
