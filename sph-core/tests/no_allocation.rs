//! Once its buffers have grown, a step allocates nothing, and the memory a run holds is what
//! a scene's estimate says: counted with a global allocator (its own test binary, its tests
//! one at a time, so no other test allocates meanwhile). With the scene fuzz test's, the only
//! unsafe code of the workspace: a global allocator cannot be written without it.
#![allow(unsafe_code)]

use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::{Scene, Solver, bytes_per_particle};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts every allocation and reallocation, and the bytes held.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static HELD: AtomicUsize = AtomicUsize::new(0);
/// The tests of this binary run one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        HELD.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        HELD.fetch_add(new_size, Ordering::Relaxed);
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A dam break in a walled tank (the walls fix the grid's bounding box), with the particle
/// arrays re-sorted every 5 steps, symplectic Euler and leapfrog, and the implicit solvers
/// IISPH and DFSPH (symplectic Euler only). Control: building a new solver inside the loop
/// must be counted, proving the counter sees the solver's allocations.
#[test]
fn steps_after_the_first_do_not_allocate() {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let densities = [
        "",
        "density = \"continuity\"\n density_diffusion = { kind = \"fourtakas\", delta = 0.1 }",
    ];
    let explicit = ["symplectic-euler", "leapfrog"]
        .into_iter()
        .flat_map(|i| densities.map(|d| (i, d)));
    let implicit = ["solver = \"iisph\"", "solver = \"dfsph\""].map(|s| ("symplectic-euler", s));
    for (integrator, extra) in explicit.chain(implicit) {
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
            {extra}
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
        assert_eq!(
            during, 0,
            "{integrator} {extra}: {during} allocations in 50 steps"
        );

        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let mut fresh = Solver::<DVec2>::new(&scene.params).unwrap();
        fresh.step(&mut particles, &scene.params).unwrap();
        assert!(
            ALLOCATIONS.load(Ordering::Relaxed) > before,
            "control: a first step must allocate"
        );
    }
}

/// The bytes a built scene and its solver hold after a few steps, over the scene's
/// `estimate().memory_bytes`.
fn held_over_estimate<V: Space>(scene: &Scene) -> f64 {
    let before = HELD.load(Ordering::Relaxed);
    let mut particles = scene.build::<V>().unwrap();
    let mut solver = Solver::<V>::new(&scene.params).unwrap();
    for _ in 0..3 {
        solver.step(&mut particles, &scene.params).unwrap();
    }
    let held = HELD.load(Ordering::Relaxed) - before;
    drop((particles, solver));
    held as f64 / scene.estimate().memory_bytes
}

/// A scene's memory estimate (the particle limit's "about 11.5 GB") is what a run holds: a
/// 2D and a 3D dam break of some 50,000 particles after three steps (the grid and the
/// permutation scratch built) hold between 0.5 and 1.1 times the estimate. The estimate
/// counts the dense grid's full cell budget of 8 cells per particle, which a compact tank
/// does not use, hence the low side; above 1.1 would mean a buffer the estimate misses.
/// Control: an estimate of the particle arrays alone (3 vectors, 3 f64, a kind and a u32 id
/// per particle), missing the solver's grid and scratch, is exceeded by far.
#[test]
fn the_memory_estimate_is_what_a_run_holds() {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let scene = |dim: usize, fluid: &str, tank: &str| {
        Scene::from_toml_str(&format!(
            "dim = {dim}\nspacing = 0.01\nend_time = 1.0\n[geometry]\nkind = \"dam-break\"\n\
             fluid = {fluid}\ntank = {tank}\n[params]\nh = 0.02\nrho0 = 1000.0\n\
             sound_speed = 20.0\nkernel_set = \"cubic\"\n\
             time_step = {{ kind = \"adaptive\", max_dt = 1e-3 }}\n"
        ))
        .unwrap()
    };
    let ratios = [
        held_over_estimate::<DVec2>(&scene(2, "[1.6, 2.4]", "[4.0, 2.8]")),
        held_over_estimate::<DVec3>(&scene(3, "[0.3, 0.4, 0.3]", "[0.8, 0.5, 0.3]")),
    ];
    for (dim, ratio) in [2, 3].into_iter().zip(ratios) {
        assert!(
            (0.5..=1.1).contains(&ratio),
            "{dim}D: held {ratio:.3} times the estimate"
        );
        let arrays_only = (3 * 8 * dim + 3 * 8 + 1 + 4) as f64;
        let over_arrays = ratio * bytes_per_particle(dim) as f64 / arrays_only;
        assert!(
            over_arrays > 1.1,
            "control: {dim}D held {over_arrays:.3} times the particle arrays alone"
        );
    }
}

/// The same in a periodic box: a lattice filling the unit square with a shear flow (so that
/// particles cross the seams and the cell re-sort has work), 50 steps without an
/// allocation. Control: a fresh periodic solver's first step allocates.
#[test]
fn periodic_steps_after_the_first_do_not_allocate() {
    use sph_core::periodic::PeriodicBox;
    use sph_core::{Kind, Params, Particles, TimeStep, Viscosity};
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (side, dx) = (20, 0.05);
    let params = Params {
        h: 2.0 * dx,
        rho0: 1.0,
        sound_speed: 10.0,
        viscosity: Viscosity::Muller { mu: 0.01 },
        gravity: 0.0,
        time_step: TimeStep::Fixed {
            dt: 1e-3,
            allow_unstable: false,
        },
        reorder_interval: 5,
        ..Params::default()
    };
    let mut particles = Particles::<DVec2>::new();
    for x in sph_core::lattice::block_points(DVec2::ZERO, &[side, side], dx) {
        let shear = DVec2::new((2.0 * std::f64::consts::PI * x.y).sin(), 0.0);
        particles.push(Kind::Fluid, x, shear, 1.0 / (side * side) as f64, 1.0);
    }
    let unit = PeriodicBox::new(DVec2::ZERO, DVec2::ONE).unwrap();
    let new_solver = || {
        Solver::new(&params)
            .unwrap()
            .with_periodic_box(unit)
            .unwrap()
    };
    let mut solver = new_solver();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.broadcast(|_| ());
    pool.install(|| {
        for _ in 0..10 {
            solver.step(&mut particles, &params).unwrap();
        }
    });
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    pool.install(|| {
        for _ in 0..50 {
            solver.step(&mut particles, &params).unwrap();
        }
    });
    let during = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(during, 0, "periodic: {during} allocations in 50 steps");

    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut fresh = new_solver();
    fresh.step(&mut particles, &params).unwrap();
    assert!(
        ALLOCATIONS.load(Ordering::Relaxed) > before,
        "control: a first step must allocate"
    );
}
