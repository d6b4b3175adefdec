//! Shared helpers of the tip-over tests (`tests/rigid_tipover.rs`, `tests/flex_tipover.rs`):
//! case 4 with a large lateral touchdown velocity, run until the vehicle lies on its side.
#![allow(dead_code)]

use touchdown_core::math::{cardan_a, V3};
use touchdown_model::vehicle::Vehicle;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Outputs, Simulation};

/// Standard gravity and total mass of the reference vehicle (vehicle.md section 2).
const G: f64 = 9.81;
const TOTAL_MASS: f64 = 9380.26;

/// Axis heights of the cabin (at its bottom end and at its nose) from the outputs.
pub fn axis_heights(o: &Outputs, veh: &Vehicle) -> (f64, f64) {
    let c = o.body_tilt_deg.to_radians().cos();
    let zc = veh.cabin.com[2];
    (o.body_pos[2] - zc * c, o.body_pos[2] + (veh.cabin_contact.length - zc) * c)
}

/// Summary of a tip-over run.
pub struct TipOver {
    pub last: Outputs,
    pub worst_residual: f64,
    pub ke0: f64,
    pub max_speed_last_s: f64,
    /// Mean and largest departure from it of the deck's normal forces (footpads and cabin) over
    /// the last second of samples, N.
    pub fn_mean_last_s: f64,
    pub fn_swing_last_s: f64,
    pub switches: u64,
    pub cabin_based: bool,
}

/// Case 4 with `init.vx = vx`, `init.vy = vy` and `modes` to `t_end`, sampled every 10 ms.
pub fn tip_over(vx: f64, vy: f64, modes: i32, t_end: f64) -> TipOver {
    let s = {
        let mut c = Config::reference();
        c.set("case", ParamValue::Integer(4)).unwrap();
        c.set("modes", ParamValue::Integer(modes)).unwrap();
        c.set_from_str("init.vx", &vx.to_string()).unwrap();
        c.set_from_str("init.vy", &vy.to_string()).unwrap();
        c.resolve().unwrap()
    };
    let mut sim = Simulation::new(&s).unwrap();
    let ke0 = sim.outputs().energy.kinetic;
    let (mut worst, mut vmax) = (0.0f64, 0.0f64);
    let mut fns = Vec::new();
    let mut was_tipped = false;
    let n = (t_end / 0.01 + 1e-9).floor() as usize;
    for i in 0..=n {
        if i > 0 {
            let t = i as f64 * 0.01;
            sim.advance_to(t).unwrap_or_else(|e| panic!("advance_to({t}): {e}"));
        }
        let o = sim.outputs();
        worst = worst.max(o.energy.residual.abs());
        if o.time > t_end - 1.0 {
            vmax = vmax.max(V3::from(o.body_vel).norm());
            fns.push(o.fn_total + o.body_contact_fn);
        }
        // Latched, with a fixed time.
        if was_tipped {
            assert!(o.tipped_over && o.tipped_over_time > 0.0);
        }
        was_tipped = o.tipped_over;
        assert_eq!(o.tipped_over, o.tipped_over_time >= 0.0);
        // The reported angles are the Cardan angles of the cabin's rotation.
        let zb = cardan_a(&V3::from(o.body_theta)) * V3::z();
        assert!((zb.z.clamp(-1.0, 1.0).acos().to_degrees() - o.body_tilt_deg).abs() < 1e-6, "theta vs tilt at {}", o.time);
    }
    let f = *sim.lander().frames();
    let mean = fns.iter().sum::<f64>() / fns.len() as f64;
    let swing = fns.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max);
    TipOver {
        last: *sim.outputs(),
        worst_residual: worst,
        ke0,
        max_speed_last_s: vmax,
        fn_mean_last_s: mean,
        fn_swing_last_s: swing,
        switches: f.switches,
        cabin_based: f.based[0],
    }
}

/// Check a tip-over's end state (measured figures in the callers' comments).
pub fn check_tip_over(what: &str, r: &TipOver) {
    let veh = Vehicle::reference();
    let o = &r.last;
    let (zb, zn) = axis_heights(o, &veh);
    let weight = TOTAL_MASS * G;
    let fn_sum = r.fn_mean_last_s;
    println!(
        "{what}: tipped over at {:.4} s; at {} s tilt {:.3} deg, cabin axis {zb:.3} m above the deck at the bottom, {zn:.3} m at the nose; footpads {:.0} N + cabin {:.0} N; their sum over the last second {:.4} of the weight on average, swinging by {:.2e} of it; max speed in the last second {:.3e} m/s; |ledger residual| <= {:.3e} of KE0 ({:.0} J); {} re-basings (cabin re-based: {}); {} steps",
        o.tipped_over_time, o.time, o.body_tilt_deg, o.fn_total, o.body_contact_fn, fn_sum / weight, r.fn_swing_last_s / weight, r.max_speed_last_s, r.worst_residual / r.ke0, r.ke0, r.switches, r.cabin_based, o.solver_steps
    );
    assert!(o.tipped_over, "{what}: tipped over");
    assert!(o.tipped_over_time > 1.0 && o.tipped_over_time < 3.0, "{what}: tip-over time {}", o.tipped_over_time);
    // On its side: the nose rim on the deck (1.5 m radius less the contact's 19 mm), the bottom
    // held up by the legs; 93.9-97.3 deg measured.
    assert!(o.body_tilt_deg > 88.0 && o.body_tilt_deg < 100.0, "{what}: tilt {}", o.body_tilt_deg);
    assert!((zn - 1.48).abs() < 0.03, "{what}: nose axis height {zn}");
    assert!(zb > 1.5 && zb < 3.7, "{what}: bottom axis height {zb}");
    assert!(o.body_contact_fn > 1e4, "{what}: the cabin lies on the deck");
    // At rest, the deck carries the weight (the Adams friction law lets it creep: mm/s); the
    // flexible vehicle still rocks on leg 3's bending with 2 % modal damping (measured swing 1.1 %
    // of the weight in the last second; rigid at most 1e-4).
    assert!((fn_sum / weight - 1.0).abs() < 2e-3, "{what}: mean normal force {fn_sum} vs weight {weight}");
    assert!(r.fn_swing_last_s < 0.03 * weight, "{what}: normal force swing {}", r.fn_swing_last_s);
    assert!(r.max_speed_last_s < 0.2, "{what}: speed {}", r.max_speed_last_s);
    // The requirement: the ledger closes within 0.1 % of the initial kinetic energy.
    assert!(r.worst_residual < 1e-3 * r.ke0, "{what}: ledger residual {} J", r.worst_residual);
    assert!(r.cabin_based && r.switches >= 13, "{what}: every body re-based ({} re-basings)", r.switches);
}
