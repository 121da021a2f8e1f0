//! A step allocates nothing: the workspace is made once, when the simulation is set up.
//!
//! A counting global allocator counts this thread's allocations while the simulation
//! advances, for every integrator, with and without Rayleigh drag, a tip mass and a point
//! force (each takes its own branches of the step). The test binary holds this one test, so
//! no other test's allocations are counted, and the count is per thread besides.

mod common;
use common::integrators;
use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams, PointForce};
use slewlab::sim::{InitialState, SimConfig, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counter is a
// const-initialized thread-local without a destructor, which itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn steps_allocate_nothing() {
    let schemes = integrators();
    for (name, integrator) in schemes {
        for variant in ["plain", "drag, tip mass and point force"] {
            let mut params = PlantParams::benchmark();
            if variant != "plain" {
                params.rayleigh_alpha = 0.05;
                params.rayleigh_beta = 1e-4;
                params.tip_mass = 0.02;
                params.tip_inertia = 1e-5;
                params.force = Some(PointForce { f: -0.01, x_f: 0.6 });
            }
            let mut cfg = SimConfig::new(1e-3, 1.0);
            cfg.integrator = integrator;
            let init = InitialState {
                theta: -1.0,
                theta_dot: 0.0,
            };
            // 18 elements: the four-lane loops' blocks and their portable tails.
            let mut sim = Simulation::new(
                Plant::new(params, 18),
                Box::new(ConstantGain::paper()),
                init,
                cfg,
            )
            .expect("simulation set-up");
            // The first step forms what later steps are handed (the Newmark forces, Radau
            // IIA's stage forces); it allocates nothing either.
            let before = allocations();
            sim.advance(200);
            let during = allocations() - before;
            assert_eq!(
                during, 0,
                "{name}, {variant}: {during} allocations in 200 steps"
            );
        }
    }
    // Not a test that cannot fail: the counter sees this thread's allocations.
    let before = allocations();
    let v = std::hint::black_box(vec![1.0f64; 8]);
    assert!(allocations() > before && v.len() == 8);
}
