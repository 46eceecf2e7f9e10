//! Once its buffers have grown, a step allocates nothing: counted with a global allocator
//! (its own test binary, so no other test allocates meanwhile). The only unsafe code of the
//! workspace: a global allocator cannot be written without it.
#![allow(unsafe_code)]

use sph_core::glam::DVec2;
use sph_core::{Scene, Solver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts every allocation and reallocation.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A dam break in a walled tank (the walls fix the grid's bounding box), with the particle
/// arrays re-sorted every 5 steps, symplectic Euler and leapfrog. Control: building a new
/// solver inside the loop must be counted, proving the counter sees the solver's allocations.
#[test]
fn steps_after_the_first_do_not_allocate() {
    for integrator in ["symplectic-euler", "leapfrog"] {
        let scene = Scene::from_toml_str(&format!(
            r#"
            dim = 2
            spacing = 0.01
            end_time = 1.0
            [geometry]
            kind = "dam-break"
            fluid = [0.2, 0.3]
            tank = [0.6, 0.4]
            [params]
            h = 0.02
            rho0 = 1000.0
            sound_speed = 20.0
            kernel_set = "muller"
            gravity = 9.81
            eos = {{ kind = "linear-clamped" }}
            viscosity = {{ kind = "artificial", alpha = 0.05, beta = 0.0 }}
            time_step = {{ kind = "adaptive", max_dt = 1e-3 }}
            integrator = "{integrator}"
            reorder_interval = 5
            "#
        ))
        .unwrap();
        let mut particles = scene.build::<DVec2>().unwrap();
        let mut solver = Solver::<DVec2>::new(&scene.params).unwrap();
        for _ in 0..10 {
            solver.step(&mut particles, &scene.params).unwrap();
        }
        // Stepping from inside the pool: a job injected from outside it goes through rayon's
        // global queue, which allocates a block per 63 injected jobs (rayon's cost, not the
        // engine's; an application steps from inside `install` to avoid it).
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        // Every worker must have started (and registered with rayon's queues, which
        // allocates) before counting: a thread starting inside the window was counted.
        pool.broadcast(|_| ());
        pool.install(|| solver.step(&mut particles, &scene.params).unwrap());
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        pool.install(|| {
            for _ in 0..50 {
                solver.step(&mut particles, &scene.params).unwrap();
            }
        });
        let during = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert_eq!(during, 0, "{integrator}: {during} allocations in 50 steps");

        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let mut fresh = Solver::<DVec2>::new(&scene.params).unwrap();
        fresh.step(&mut particles, &scene.params).unwrap();
        assert!(
            ALLOCATIONS.load(Ordering::Relaxed) > before,
            "control: a first step must allocate"
        );
    }
}
