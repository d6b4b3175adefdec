//! The pace of issue 12: `Simulation::advance_to` steps at the integrator's own pace and gives the
//! outputs at the asked times from the last step's interpolant.
//!
//! Oracles: (1) the internal steps do not depend on the times asked for: outputs at common times
//! of a 1 ms, a 10 ms and a 0.37 s grid are bit-identical, and so is one call to the end;
//! (2) the interpolated outputs are as accurate as landing on the grid: both against a run at a
//! 100 times tighter tolerance (the reference), the paced outputs' error is of the size of the
//! landed outputs' own; (3) inputs changed inside an internal step act from that time exactly (the
//! run rolls back and lands there): the motion after it agrees with a run that landed on that
//! time to the tolerance; (4) a state saved inside an internal step continues bit-identically.
//!
//! Run: `cargo test --release -p touchdown-sim --test pace -- --nocapture`.
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, Outputs, Simulation};

fn sim(modes: i32, tol: f64) -> Simulation {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(4)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set("solver.tolerance", ParamValue::Real(tol)).unwrap();
    Simulation::new(&c.resolve().unwrap()).unwrap()
}

/// The outputs at `times` (after those at t = 0), paced (`advance_to`) or landing on each time;
/// the internal steps taken, and the integrator's step ends seen after each advance.
fn series_at(modes: i32, tol: f64, times: &[f64], exact: bool) -> (Vec<Outputs>, u64, Vec<f64>) {
    let mut s = sim(modes, tol);
    let mut v = vec![*s.outputs()];
    let mut ends = Vec::new();
    for &t in times {
        if exact { s.advance_exactly_to(t) } else { s.advance_to(t) }.unwrap();
        v.push(*s.outputs());
        ends.push(s.frontier_time());
    }
    (v, s.stats().steps, ends)
}

fn grid(dt: f64, t_end: f64) -> Vec<f64> {
    (1..=(t_end / dt).round() as usize).map(|i| i as f64 * dt).collect()
}

/// The outputs' bits (all but the mean forces, which are means over the last advance).
fn bits(o: &Outputs) -> Vec<u64> {
    let mut v = [o.body_pos, o.body_vel, o.body_acc, o.body_theta, o.body_omega, o.deck_force, o.deck_moment].concat();
    for l in &o.legs {
        v.extend([l.fn_, l.ft, l.stroke, l.stroke_rate, l.spring_force, l.impulse, l.main_joint_force, l.aux_joint_force, l.foot_joint_force]);
    }
    v.extend([o.fn_total, o.stability_margin, o.energy.kinetic, o.energy.dissipated, o.energy.work, o.energy.residual]);
    v.into_iter().map(f64::to_bits).collect()
}

#[test]
fn the_internal_steps_do_not_depend_on_the_output_grid() {
    for modes in [0, 3] {
        let t_end = 1.48;
        // The coarser grids are subsets of the fine one (the same floating-point times).
        let fine_t = grid(1e-3, t_end);
        let coarse_t: Vec<f64> = fine_t.iter().copied().skip(9).step_by(10).collect();
        let odd_t: Vec<f64> = fine_t.iter().copied().skip(369).step_by(370).collect();
        let (fine, steps_fine, _) = series_at(modes, 1e-6, &fine_t, false);
        let (coarse, steps_coarse, _) = series_at(modes, 1e-6, &coarse_t, false);
        let (odd, steps_odd, _) = series_at(modes, 1e-6, &odd_t, false);
        let mut one = sim(modes, 1e-6);
        one.advance_to(t_end).unwrap();
        println!(
            "modes {modes}: internal steps to {t_end} s with 1 ms / 10 ms / 0.37 s outputs / one call: {steps_fine} / {steps_coarse} / {steps_odd} / {}",
            one.stats().steps
        );
        assert_eq!(steps_fine, steps_coarse);
        assert_eq!(steps_fine, steps_odd);
        assert_eq!(steps_fine, one.stats().steps);
        for (i, c) in coarse.iter().enumerate() {
            assert_eq!(bits(c), bits(&fine[if i == 0 { 0 } else { 10 * i }]), "modes {modes}: 10 ms and 1 ms grids differ at t = {} s", c.time);
        }
        for (i, c) in odd.iter().enumerate() {
            assert_eq!(bits(c), bits(&fine[if i == 0 { 0 } else { 370 * i }]), "modes {modes}: 0.37 s and 1 ms grids differ at t = {} s", c.time);
        }
        assert_eq!(bits(one.outputs()), bits(fine.last().unwrap()), "modes {modes}: one call and the 1 ms grid differ at the end");
    }
}

/// Largest difference of the strokes (m), body height (m), vertical velocity (m/s) and the
/// contact forces (relative to their peak) between two series on the same grid.
fn diff(a: &[Outputs], b: &[Outputs]) -> [f64; 4] {
    let peak = b.iter().flat_map(|o| o.legs.iter().map(|l| l.fn_)).fold(0.0, f64::max);
    let mut d = [0.0f64; 4];
    for (x, y) in a.iter().zip(b) {
        for k in 0..4 {
            d[0] = d[0].max((x.legs[k].stroke - y.legs[k].stroke).abs());
            d[3] = d[3].max((x.legs[k].fn_ - y.legs[k].fn_).abs() / peak);
        }
        d[1] = d[1].max((x.body_pos[2] - y.body_pos[2]).abs());
        d[2] = d[2].max((x.body_vel[2] - y.body_vel[2]).abs());
    }
    d
}

#[test]
fn paced_outputs_are_as_accurate_as_the_integrators_own_steps() {
    for modes in [0, 3] {
        let times = grid(1e-3, 1.0);
        let (paced, sp, ends) = series_at(modes, 1e-6, &times, false);
        let (landed, sl, _) = series_at(modes, 1e-6, &times, true);
        // The reference (tolerance 100 times tighter) at the grid times and at the paced run's
        // step ends.
        let mut all: Vec<f64> = times.iter().chain(ends.iter().filter(|&&e| e <= 1.0)).copied().collect();
        all.sort_by(f64::total_cmp);
        all.dedup();
        let (reference, _, _) = series_at(modes, 1e-8, &all, true);
        let at = |t: f64| &reference[1 + all.iter().position(|&x| x == t).unwrap()];
        let refs_grid: Vec<Outputs> = times.iter().map(|&t| *at(t)).collect();
        // The paced run's step ends seen after each advance: a run landing there (nearly the
        // same steps: the landing rules split a step now and then) gives the integrator's own
        // accuracy at its step ends.
        let mut ends_u: Vec<f64> = ends.iter().copied().filter(|&e| e <= 1.0).collect();
        ends_u.dedup();
        let (at_ends, se, _) = series_at(modes, 1e-6, &ends_u, true);
        let refs_ends: Vec<Outputs> = ends_u.iter().map(|&t| *at(t)).collect();
        let e_grid = diff(&paced[1..], &refs_grid);
        let e_ends = diff(&at_ends[1..], &refs_ends);
        let e_landed = diff(&landed[1..], &refs_grid);
        let pl = diff(&paced[1..], &landed[1..]);
        println!("modes {modes}, case 4, 1 s at tol 1e-6, error against tol 1e-8 (max of stroke m, body.z m, body.vz m/s, Fn / its peak):");
        println!("  paced, at the 1 ms outputs (interpolated; {sp} steps): {e_grid:?}");
        println!("  paced, at its {} step ends ({se} steps when landing there): {e_ends:?}", ends_u.len());
        println!("  landing on every 1 ms ({sl} steps): {e_landed:?}; paced vs landed {pl:?}");
        // The interpolated outputs have the accuracy of the integrator's states at its step ends
        // (the tolerance's): positions the same (measured 1.0x), velocities and contact forces
        // within 4x (measured 3.8x and 3.7x rigid: the interpolant inside impacts). Landing on
        // every 1 ms forces 3x the steps and is more accurate than the tolerance asks. Bound: 5x
        // the step ends' error (floors for a vanishing component: 1e-7 m, 1e-7 m, 1e-5 m/s, 1e-4).
        for (i, name) in ["stroke", "body.z", "body.vz", "Fn"].iter().enumerate() {
            let floor = [1e-7, 1e-7, 1e-5, 1e-4][i];
            assert!(e_grid[i] <= 5.0 * e_ends[i].max(floor), "modes {modes}: {name}: interpolated error {:e} vs step ends' {:e}", e_grid[i], e_ends[i]);
        }
    }
}

/// Bounds of the input-change test (m), about twice the largest measured figure.
/// Measured: paced body.z 1.5e-5 (rigid) and 7.4e-6 m (3 modes), strokes 7.4e-6 and 1.3e-5 m.
const BOUND_Z: f64 = 3e-5;
const BOUND_S: f64 = 3e-5;

#[test]
fn inputs_changed_inside_a_step_act_from_that_time() {
    for modes in [0, 3] {
        let mut reference = sim(modes, 1e-8);
        reference.advance_exactly_to(0.2345).unwrap();
        let t_change = 0.2345;
        let new = Inputs { deck_vel: [0.0, 0.0, 0.4], thrust_command: 1e5, ..Inputs::default() };
        let mut paced = sim(modes, 1e-6);
        paced.advance_to(t_change).unwrap();
        assert!(paced.frontier_time() > t_change, "the paced run is inside a step at {t_change} s");
        let before = *paced.outputs();
        paced.set_inputs(new).unwrap();
        assert_eq!(paced.frontier_time(), t_change, "rolled back and landed on {t_change} s");
        let held = *paced.outputs();
        // What depends on no input is unchanged by the new inputs at this time.
        assert_eq!(before.body_pos, held.body_pos);
        assert_eq!(before.legs[0].stroke, held.legs[0].stroke);
        let mut landed = sim(modes, 1e-6);
        landed.advance_exactly_to(t_change).unwrap();
        landed.set_inputs(new).unwrap();
        reference.set_inputs(new).unwrap();
        let (mut worst, mut worst_landed) = ([0.0f64; 2], [0.0f64; 2]);
        for i in 1..=300 {
            let t = t_change + i as f64 * 1e-3;
            paced.advance_to(t).unwrap();
            landed.advance_exactly_to(t).unwrap();
            reference.advance_exactly_to(t).unwrap();
            let r = reference.outputs();
            for (w, a) in [(&mut worst, paced.outputs()), (&mut worst_landed, landed.outputs())] {
                w[0] = w[0].max((a.body_pos[2] - r.body_pos[2]).abs());
                w[1] = w[1].max((0..4).map(|k| (a.legs[k].stroke - r.legs[k].stroke).abs()).fold(0.0, f64::max));
            }
        }
        println!("modes {modes}: inputs changed at {t_change} s inside a step: error against tol 1e-8 over 0.3 s after (body.z m, strokes m): paced {worst:?}, landing on every 1 ms {worst_landed:?}");
        // The tolerance's accuracy (the paced run's error without an input change is of the same
        // size, test above); bound at about twice the measured figures.
        assert!(worst[0] < BOUND_Z && worst[1] < BOUND_S, "modes {modes}: {worst:?}");
    }
}

#[test]
fn a_state_saved_inside_a_step_continues_bit_identically() {
    for modes in [0, 3] {
        let mut a = sim(modes, 1e-6);
        a.advance_to(0.1234).unwrap();
        assert!(a.frontier_time() > a.time(), "inside a step");
        let saved = a.save_state();
        let mut image = Vec::new();
        a.serialize_state(&mut image);
        let mut outs = Vec::new();
        for i in 1..=50 {
            a.advance_to(0.1234 + i as f64 * 1e-3).unwrap();
            outs.push(bits(a.outputs()));
        }
        let mut b = sim(modes, 1e-6);
        b.restore_state(&saved).unwrap();
        let mut c = sim(modes, 1e-6);
        c.deserialize_state(&image).unwrap();
        for (i, o) in outs.iter().enumerate() {
            let t = 0.1234 + (i + 1) as f64 * 1e-3;
            b.advance_to(t).unwrap();
            c.advance_to(t).unwrap();
            assert_eq!(&bits(b.outputs()), o, "modes {modes}: restored state at {t} s");
            assert_eq!(&bits(c.outputs()), o, "modes {modes}: deserialized state at {t} s");
        }
    }
}

/// The outputs without the joint reactions (what the FMU evaluates unless a reaction is read)
/// are the full outputs' other fields bit for bit, the reactions NaN there; asking for the full
/// outputs afterwards gives the same bits as asking for them at once.
#[test]
fn outputs_except_reactions_are_the_outputs_but_the_reactions() {
    for modes in [0, 3] {
        let (mut a, mut b) = (sim(modes, 1e-6), sim(modes, 1e-6));
        for t in grid(7e-3, 0.7) {
            a.advance_to(t).unwrap();
            b.advance_to(t).unwrap();
            let base = *a.outputs_except_reactions();
            let full = *b.outputs();
            assert!(base.legs.iter().all(|l| l.main_joint_force.is_nan() && l.aux_joint_force.is_nan() && l.foot_joint_force.is_nan()));
            let mut patched = base;
            for (p, f) in patched.legs.iter_mut().zip(&full.legs) {
                (p.main_joint_force, p.aux_joint_force, p.foot_joint_force) = (f.main_joint_force, f.aux_joint_force, f.foot_joint_force);
            }
            assert_eq!(bits(&patched), bits(&full), "modes {modes}, t {t}: other fields differ");
            assert_eq!(bits(a.outputs()), bits(&full), "modes {modes}, t {t}: full outputs after the partial ones differ");
            assert!(full.legs.iter().all(|l| l.main_joint_force.is_finite()));
        }
    }
}
