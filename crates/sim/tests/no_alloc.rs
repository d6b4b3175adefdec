//! ARCHITECTURE.md's invariant "no allocation in the stepping loop" (issue 13, item 7), checked
//! by a counting global allocator: after a warm-up (workspaces sized at initialisation, the
//! first contacts met), `Simulation::advance_to` through landings, communication steps, events
//! and input changes, with the outputs read at every communication step, makes no heap allocation, rigid and flexible; so does a state save into a
//! sized `SimState`. The counter counts only on the thread that switched it on, into that
//! thread's own count (tests of this file run on parallel threads: with one shared count, a test
//! counting at the same time as another saw the other's allocations, 1 in a flexible run).
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::Ordering;
use touchdown_sim::config::{Config, ParamValue};
use touchdown_sim::{Inputs, SimOptions, Simulation};

struct Counting;
/// `NO_ALLOC_TRACE=1`: print a backtrace of every 1000th counted allocation (to find them).
static TRACE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if ON.with(|c| c.get()) {
        let n = COUNT.with(|c| {
            let n = c.get();
            c.set(n + 1);
            n
        });
        if TRACE.load(Ordering::Relaxed) && n.is_multiple_of(1000) {
            ON.with(|c| c.set(false));
            eprintln!("allocation {n}:\n{}", std::backtrace::Backtrace::force_capture());
            ON.with(|c| c.set(true));
        }
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    // Other threads' allocations are not counted (ON is per thread); this thread's are all.
    TRACE.store(std::env::var_os("NO_ALLOC_TRACE").is_some(), Ordering::Relaxed);
    let before = COUNT.with(|c| c.get());
    ON.with(|c| c.set(true));
    let r = f();
    ON.with(|c| c.set(false));
    (COUNT.with(|c| c.get()) - before, r)
}

fn sim(case: i32, modes: i32, wind: bool) -> Simulation {
    let mut c = Config::reference();
    c.set("case", ParamValue::Integer(case)).unwrap();
    c.set("modes", ParamValue::Integer(modes)).unwrap();
    c.set("wind.enable", ParamValue::Boolean(wind)).unwrap();
    Simulation::build(&c.resolve().unwrap(), Inputs::default(), &SimOptions::default()).unwrap()
}

/// The counter sees allocations (else a zero below would prove nothing).
#[test]
fn the_counter_counts() {
    let (n, v) = count(|| vec![1.0f64; 16]);
    assert_eq!(v.len(), 16);
    assert!(n >= 1, "{n}");
}

fn stepping_allocates_nothing(case: i32, modes: i32) {
    let mut s = sim(case, modes, true);
    // Warm-up: first communication steps (first contact of the leading legs within 20 ms in
    // the oblique cases) size any lazily sized buffer.
    for i in 1..=20 {
        s.advance_to(i as f64 * 1e-3).unwrap();
    }
    let mut st = s.save_state();
    let (n, steps) = count(|| {
        let n0 = s.stats().steps;
        let mut inp = Inputs::default();
        for i in 21..=600 {
            if i % 50 == 0 {
                // an input change (the deck moves, the wind turns)
                inp.deck_vel[2] = 0.01 * (i as f64 * 0.01).sin();
                inp.wind_direction_deg = 180.0 + i as f64 * 0.01;
                // with input polynomials (issue 12 item 3) every other time
                let mut d = touchdown_sim::InputDerivatives::default();
                if i % 100 == 0 {
                    d.deck_pos[1][2] = 0.05;
                    d.deck_vel[1][2] = -0.3;
                }
                s.set_inputs_with_derivatives(inp, &d).unwrap();
            }
            s.advance_to(i as f64 * 1e-3).unwrap();
            // every output read at every communication step, as an FMU master does (the
            // outputs are evaluated lazily at the interpolated state)
            std::hint::black_box(s.outputs());
            if i % 100 == 0 {
                s.save_state_into(&mut st);
            }
        }
        s.stats().steps - n0
    });
    println!("case {case}, modes {modes}: {n} allocations in {steps} internal steps (0.02-0.6 s, 580 communication steps, input changes, state saves)");
    assert!(steps > 200 && s.outputs().legs.iter().all(|l| l.impulse > 0.0), "the landing happened: {steps} steps");
    assert_eq!(n, 0, "case {case}, modes {modes}: {n} heap allocations in the stepping loop");
}

#[test]
fn rigid_stepping_allocates_nothing() {
    stepping_allocates_nothing(4, 0);
}

#[test]
fn flexible_stepping_allocates_nothing() {
    stepping_allocates_nothing(4, 3);
}

/// The feedthrough Jacobian (`Simulation::input_sensitivity`, behind fmi2GetDirectionalDerivative)
/// allocates nothing: one tangent per input at a paced (interpolated) state in contact, flexible.
#[test]
fn input_sensitivity_allocates_nothing() {
    let mut s = sim(4, 3, true);
    s.advance_to(0.05).unwrap();
    assert!(s.outputs().fn_total > 0.0, "in contact");
    let seeds: Vec<Inputs> = (0..12)
        .map(|k| {
            let mut d = Inputs { wind_speed: 0.0, wind_direction_deg: 0.0, ..Inputs::default() };
            [&mut d.deck_pos, &mut d.deck_rpy, &mut d.deck_vel, &mut d.deck_omega][k / 3][k % 3] = 1.0;
            d
        })
        .collect();
    std::hint::black_box(s.input_sensitivity(&seeds[0]));
    let (n, sum) = count(|| seeds.iter().map(|d| s.input_sensitivity(d).fn_total).sum::<f64>());
    assert!(sum != 0.0, "the contact forces depend on the deck");
    assert_eq!(n, 0, "{n} heap allocations in 12 input_sensitivity calls");
}
