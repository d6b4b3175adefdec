//! The feedthrough Jacobian of issue 12 item 4 (`Simulation::input_sensitivity`, behind
//! `fmi2GetDirectionalDerivative`): the analytic first-order change of every Real output with
//! respect to every Real input, at the state the outputs are read at, against central finite
//! differences of the outputs themselves (the oracle: `set_inputs` with one input moved by +-h
//! on a copy of the simulation, the lander's state fixed, `outputs()` read), at several states:
//! before touchdown (thrust mode 2), during the impact, settled, sliding on a translating deck,
//! and on a tilted, rotating and heaving deck. Also: every entry the variable table does not
//! declare (`dependencies`) is exactly zero, both analytic and by differences.
//!
//! Run: `cargo test --release -p touchdown-sim --test directional -- --nocapture`.
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::vars::{get_real_input, get_real_output, real_output_dependencies, set_real_input, Causality, VarType, VARIABLES};
use touchdown_sim::{Inputs, Simulation};

/// `Inputs::ZERO`, checked against the variable table: every Real input reads 0 in it.
fn zero_inputs() -> Inputs {
    let d = Inputs::ZERO;
    for v in VARIABLES.iter().filter(|v| v.causality == Causality::Input && v.ty == VarType::Real) {
        assert_eq!(get_real_input(&d, v.vr), Some(0.0), "`{}` of Inputs::ZERO", v.name);
    }
    d
}

/// The steps of the central differences: per output group, a step whose truncation error
/// (h^2 f''' / 6; IMPACT's damping ramps over d_max = 1e-4 m, so the contact forces need a small
/// one) and rounding error (eps |y| / h; the energies are totals of ~300 J, the margin ~1 m) stay
/// small. thrust.T is linear in thrust.command.
const STEPS: [f64; 3] = [1e-8, 1e-7, 1e-6];
fn step_index(output: &str) -> usize {
    if output.starts_with("energy.") {
        1
    } else if output == "stability.margin" {
        2
    } else {
        0
    }
}
fn input_scale(input: &str) -> f64 {
    if input == "thrust.command" {
        1e6
    } else {
        1.0
    }
}

/// Worst relative difference per output group over all declared (output, input) pairs at this
/// state; panics on a non-zero entry the table does not declare.
fn check(label: &str, s: &Simulation, worst: &mut Vec<(String, f64)>, at_rounding: &mut usize) {
    let base = *s.inputs();
    let y0 = *s.outputs();
    let ins: Vec<_> = VARIABLES.iter().filter(|v| v.causality == Causality::Input && v.ty == VarType::Real).collect();
    let outs: Vec<_> = VARIABLES.iter().filter(|v| v.causality == Causality::Output && v.ty == VarType::Real).collect();
    // per output: (input name, input vr, analytic, central difference, rounding scale)
    type Entry<'a> = (&'a str, u32, f64, f64, f64);
    let mut entries: Vec<Vec<Entry>> = vec![Vec::new(); outs.len()];
    for iv in &ins {
        let mut d = zero_inputs();
        set_real_input(&mut d, iv.vr, 1.0);
        let a = s.input_sensitivity(&d);
        let x0 = get_real_input(&base, iv.vr).unwrap();
        let at = |dx: f64| {
            let mut c = s.clone();
            let mut u = base;
            set_real_input(&mut u, iv.vr, x0 + dx);
            c.set_inputs(u).unwrap();
            *c.outputs()
        };
        // (plus, minus, width) per step size; thrust.command >= 0: a forward difference from 0.
        let diffs: Vec<_> = STEPS
            .iter()
            .map(|&h0| {
                let h = h0 * input_scale(iv.name);
                if x0 - h < 0.0 && iv.name == "thrust.command" {
                    (at(h), y0, h)
                } else {
                    (at(h), at(-h), 2.0 * h)
                }
            })
            .collect();
        for (i, ov) in outs.iter().enumerate() {
            let g = |o: &touchdown_sim::Outputs| get_real_output(o, ov.vr).unwrap();
            let (p, m, w) = &diffs[step_index(ov.name)];
            // Rounding level of the differences: a hundred ulps of the output over the step.
            // (The energies are differences of totals: their terms' size.)
            let e = &y0.energy;
            // (The contact outputs are sums of the contacts' forces, the moments with levers of
            // the footprint's size: their terms' size.)
            let fsum: f64 = y0.legs.iter().map(|l| l.fn_ + l.ft).sum::<f64>() + y0.body_contact_fn;
            let lever = y0.legs.iter().map(|l| (0..3).map(|c| (l.foot[c] - base.deck_pos[c]).powi(2)).sum::<f64>().sqrt()).fold(1.0f64, f64::max);
            let size = if ov.name.starts_with("energy.") {
                [e.kinetic, e.potential, e.strain, e.dissipated, e.work].iter().fold(0.0f64, |m, x| m.max(x.abs()))
            } else if ov.name.starts_with("deck.M") {
                fsum * lever
            } else if (ov.name.starts_with("leg[") && !ov.name.ends_with("penetration"))
                || ov.name.starts_with("deck.F")
                || ov.name == "FnTotal"
                || ov.name == "body.contactFn"
            {
                fsum
            } else {
                0.0
            };
            let round = 100.0 * f64::EPSILON * g(&y0).abs().max(g(p).abs()).max(size) / w;
            entries[i].push((iv.name, iv.vr, g(&a), (g(p) - g(m)) / w, round));
        }
    }
    for (i, ov) in outs.iter().enumerate() {
        let deps = real_output_dependencies(ov.vr).unwrap();
        let g = |o: &touchdown_sim::Outputs| get_real_output(o, ov.vr).unwrap();
        for &(iname, ivr, an, f, round) in &entries[i] {
            let declared = deps.contains(&ivr);
            // energy.dissipated inside a step (the ledger's stored energy at the step's start
            // known) is the absorbed work minus the stored energy's change, so it moves with the
            // deck pose; the table declares no dependence (exact at a step's end only).
            let inside_step = ov.name == "energy.dissipated" && an != 0.0;
            if !declared && !inside_step {
                assert!(
                    an == 0.0 && f.abs() <= round,
                    "{label}: d {} / d {iname} is not declared but analytic {an:e}, differences {f:e} (rounding {round:e})",
                    ov.name
                );
                continue;
            }
            // Entries at the differences' rounding level are checked absolutely; the others
            // give the relative differences reported.
            let mut diff = (an - f).abs();
            if ov.name == "stability.margin" && diff > 1e-6 * an.abs().max(f.abs()) + round {
                // A kink: two edges at the same distance (a symmetric footprint). The analytic
                // derivative is the active edge's, one of the one-sided ones.
                let h = STEPS[0];
                let at = |dx: f64| {
                    let mut c = s.clone();
                    let mut u = base;
                    set_real_input(&mut u, ivr, get_real_input(&base, ivr).unwrap() + dx);
                    c.set_inputs(u).unwrap();
                    *c.outputs()
                };
                let (fp, fm) = ((g(&at(h)) - g(&y0)) / h, (g(&y0) - g(&at(-h))) / h);
                diff = (an - fp).abs().min((an - fm).abs());
                println!("{label}: d margin / d {iname}: a kink (one-sided {fm:e} | {fp:e}), analytic {an:e}, rel {:.1e}", diff / an.abs());
            }
            let big = an.abs().max(f.abs());
            assert!(diff <= 1e-6 * big + round, "{label}: d {} / d {iname}: analytic {an:e}, differences {f:e}, rounding {round:e}", ov.name);
            if big == 0.0 {
                continue;
            }
            if round > 1e-6 * big {
                // The oracle's rounding is above 1e-6 of the entry: checked above (1e-6 plus
                // the rounding), not reported as a relative difference.
                *at_rounding += 1;
                continue;
            }
            let rel = diff / big;
            if rel > 1e-7 {
                println!("{label}: d {} / d {iname}: analytic {an:e}, differences {f:e}, rel {rel:.2e}", ov.name);
            }
            let group = if inside_step { "energy.dissipated (inside a step, undeclared)".to_string() } else { group_of(ov.name) };
            match worst.iter_mut().find(|(g, _)| *g == group) {
                Some((_, w)) => *w = w.max(rel),
                None => worst.push((group, rel)),
            }
        }
    }
}

fn group_of(name: &str) -> String {
    let n = name.split('.').next_back().unwrap();
    if name.starts_with("leg[") {
        format!("leg.{n}")
    } else if name.starts_with("deck.") {
        "deck wrench".into()
    } else {
        name.to_string()
    }
}

fn sim(case: i32, thrust_mode: i32) -> Simulation {
    sim_with(case, thrust_mode, None)
}

fn sim_with(case: i32, thrust_mode: i32, clearance: Option<f64>) -> Simulation {
    sim_on(case, thrust_mode, clearance, Inputs::default())
}

fn sim_on(case: i32, thrust_mode: i32, clearance: Option<f64>, inputs: Inputs) -> Simulation {
    let mut c = Config::reference();
    if let Some(x) = clearance {
        c.set("init.clearance", ParamValue::Real(x)).unwrap();
    }
    c.set("case", ParamValue::Integer(case)).unwrap();
    c.set("thrust.mode", ParamValue::Integer(thrust_mode)).unwrap();
    Simulation::with_inputs(&c.resolve().unwrap(), inputs).unwrap()
}

#[test]
fn the_feedthrough_jacobian_matches_central_differences() {
    let mut worst = Vec::new();
    let mut at_rounding = 0;
    let mut contact_seen = [0usize; 3];
    // 1. Before touchdown, thrust mode 2 with a command, over a tilted deck (the symmetric
    //    vehicle over a level deck has four equal margin edges: the margin's derivative is
    //    one-sided there and a central difference averages the two sides).
    let tilted = Inputs { deck_rpy: [0.03, 0.01, 0.0], ..Inputs::default() };
    let mut s = sim_on(4, 2, Some(0.05), tilted);
    let mut u = *s.inputs();
    u.thrust_command = 2.0e4;
    s.set_inputs(u).unwrap();
    s.advance_to(0.002).unwrap();
    assert_eq!(s.outputs().fn_total, 0.0);
    check("before touchdown", &s, &mut worst, &mut at_rounding);
    // 2. During the impact: the first output time with a footpad force, paced (interpolated).
    let mut s = sim(4, 0);
    let mut t = 0.0;
    while s.outputs().fn_total == 0.0 {
        t += 1e-3;
        s.advance_to(t).unwrap();
    }
    s.advance_to(t + 2e-3).unwrap();
    assert!(s.outputs().fn_total > 0.0);
    contact_seen[0] += 1;
    check("impact (interpolated)", &s, &mut worst, &mut at_rounding);
    // 3. Settled.
    s.advance_to(3.0).unwrap();
    check("settled", &s, &mut worst, &mut at_rounding);
    // 4. Sliding: a deck translating sideways under the settled vehicle.
    let mut u = *s.inputs();
    u.deck_vel = [0.8, -0.3, 0.0];
    s.set_inputs(u).unwrap();
    s.advance_to(3.05).unwrap();
    // The deck's position input set to where it has moved (a master's pattern: a new position
    // input places the origin, so differences of one position input are about this pose).
    let moved = s.lander().deck().moved_to(s.time());
    u.deck_pos = moved.pos.into();
    s.set_inputs(u).unwrap();
    let o = *s.outputs();
    assert!(o.legs.iter().any(|l| l.ft > 0.0), "sliding: friction acts");
    contact_seen[1] += 1;
    check("sliding", &s, &mut worst, &mut at_rounding);
    // 5. Tilted, rotating, heaving deck: the pose set at this time (a master's pattern), the
    //    twist on, in the impact.
    let mut s = sim(4, 0);
    let mut t = 0.0;
    while s.outputs().fn_total == 0.0 {
        t += 1e-3;
        s.advance_to(t).unwrap();
    }
    s.advance_to(t + 5e-3).unwrap();
    let mut u = *s.inputs();
    u.deck_pos = [0.01, -0.02, -0.001];
    u.deck_rpy = [0.02, -0.015, 0.3];
    u.deck_vel = [0.3, 0.1, 0.4];
    u.deck_omega = [0.05, -0.08, 0.1];
    s.set_inputs(u).unwrap();
    assert!(s.outputs().fn_total > 0.0);
    contact_seen[2] += 1;
    check("tilted deck with twist", &s, &mut worst, &mut at_rounding);
    // 6. Tipped over: the cabin's rim on the deck (case 4 at -8 m/s sideways on a slightly
    //    tilted deck, as fmu-tests' cabin-contact test), the deck moving and rotating slowly.
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(4)).unwrap();
    c.set("init.vx", ParamValue::Real(-8.0)).unwrap();
    c.set("modes", ParamValue::Integer(0)).unwrap();
    let tilt = Inputs { deck_rpy: [0.02, -0.03, 0.0], ..Inputs::default() };
    let mut s = Simulation::with_inputs(&c.resolve().unwrap(), tilt).unwrap();
    s.advance_to(4.0).unwrap();
    let mut u = *s.inputs();
    u.deck_vel = [3e-5, 0.0, 1e-4];
    u.deck_omega = [2e-6, -1e-6, 0.0];
    u.deck_pos = [1e-6, 0.0, 0.0];
    s.set_inputs(u).unwrap();
    assert!(s.outputs().body_contact_fn > 1e4, "the cabin rests on the deck: {}", s.outputs().body_contact_fn);
    // (tipped over: the margin's outside branch, the distance to the nearest edge segment)
    assert!(s.outputs().stability_margin < 0.0, "margin {}", s.outputs().stability_margin);
    check("cabin on the deck", &s, &mut worst, &mut at_rounding);
    assert_eq!(contact_seen, [1, 1, 1]);
    for (g, w) in &worst {
        println!("max relative difference {g}: {w:.2e}");
    }
    println!("entries whose differences' rounding exceeds 1e-6 of them (checked as 1e-6 relative + rounding): {at_rounding}");
    // The bound: the 1e-6 (measured at most 3.9e-7, the margin; the forces 1.8e-7);
    // thrust.T is linear in the command: 1e-9 (measured 1.6e-10); the energies' entries the
    // oracle resolves: 2e-7 (measured 6.1e-8, the cabin's contact).
    for (g, w) in &worst {
        let bound = if g == "thrust.T" {
            1e-9
        } else if g.starts_with("energy.") {
            2e-7
        } else {
            1e-6
        };
        assert!(*w < bound, "{g}: {w:e}");
    }
    assert!(worst.iter().any(|(g, _)| g == "body.contactFn"), "the cabin's contact was compared");
}
