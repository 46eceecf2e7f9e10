//! The engine's passes one by one on the benchmark block ([`sph_bench::block_scene`]) after
//! three steps of its collapse, 2D and 3D, 8k, 64k and 512k fluid particles: the neighbour
//! lists' build, the limit pass over them, the density pass (with the equation of state),
//! the wall pass and the acceleration pass, per kernel set on 2 threads and for the cubic set
//! on 1 thread too. `cargo bench -p sph-bench --bench passes`; `bench-report` turns the
//! results into `data/results/bench.csv`.

use criterion::{BenchmarkGroup, BenchmarkId, Criterion, Throughput, measurement::WallTime};
use sph_bench::{BLOCK_SIDES_2D, BLOCK_SIDES_3D, function_id, limit_pass, thread_pool};
use sph_core::forces::ForcePasses;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{KernelSet, KernelSetName, KernelSetVisitor};
use sph_core::neighbours::NeighbourGrid;
use sph_core::{Params, Particles, Solver, Vector};
use std::time::Duration;

/// The block after three steps, its grid and its force passes with the lists found.
struct Prepared<V> {
    particles: Particles<V>,
    params: Params,
    grid: NeighbourGrid<V>,
    passes: ForcePasses<V>,
}

impl<V: Vector> Prepared<V> {
    fn new(n: usize) -> Self {
        let scene = sph_bench::block_scene(V::DIM, n);
        let params = scene.params.clone();
        let mut particles = scene.build::<V>().expect("the benchmark block builds");
        let mut solver = Solver::<V>::new(&params).expect("valid parameters");
        for _ in 0..3 {
            solver.step(&mut particles, &params).expect("a stable step");
        }
        let mut grid = NeighbourGrid::new(params.h);
        grid.par_build(&particles.position);
        let mut passes = ForcePasses::default();
        passes.find_neighbours(&grid, &particles);
        Self {
            particles,
            params,
            grid,
            passes,
        }
    }
}

/// Runs the passes of one kernel set.
struct Passes<'a, 'c, V> {
    prepared: &'a mut Prepared<V>,
    groups: &'a mut Groups<'c>,
    threads: usize,
}

/// One criterion group per pass.
struct Groups<'c> {
    density: BenchmarkGroup<'c, WallTime>,
    wall: BenchmarkGroup<'c, WallTime>,
    acceleration: BenchmarkGroup<'c, WallTime>,
}

impl<V: Vector> KernelSetVisitor<V> for Passes<'_, '_, V> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        let Prepared {
            particles,
            params,
            passes,
            ..
        } = self.prepared;
        let n = particles.fluid_count();
        let id = BenchmarkId::new(function_id(set.name().as_str(), V::DIM, self.threads), n);
        let pool = thread_pool(self.threads);
        pool.install(|| {
            let density = set.density();
            self.groups.density.bench_function(id.clone(), |b| {
                b.iter(|| passes.density_and_pressure(&density, particles, params))
            });
            self.groups.wall.bench_function(id.clone(), |b| {
                b.iter(|| passes.wall_pressure(&density, particles, params))
            });
            self.groups.acceleration.bench_function(id, |b| {
                b.iter(|| passes.accelerations(&set, particles, params))
            });
        });
    }
}

fn configure<'c>(c: &'c mut Criterion, name: &str) -> BenchmarkGroup<'c, WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    group
}

/// The list build and the limit pass at 1 and 2 threads, then every kernel set's passes.
fn bench_size<V: Vector>(c: &mut Criterion, n: usize) {
    let mut prepared = Prepared::<V>::new(n);
    let fluid = prepared.particles.fluid_count();
    let mut out = vec![0.0; prepared.particles.len()];
    for threads in sph_bench::THREADS {
        let id = BenchmarkId::new(function_id("list", V::DIM, threads), fluid);
        let pool = thread_pool(threads);
        let mut group = configure(c, "neighbour_build");
        group.throughput(Throughput::Elements(fluid as u64));
        let Prepared {
            particles,
            grid,
            passes,
            ..
        } = &mut prepared;
        pool.install(|| {
            group.bench_function(id.clone(), |b| {
                b.iter(|| passes.find_neighbours(grid, particles))
            })
        });
        group.finish();
        let mut group = configure(c, "limit_pass");
        group.throughput(Throughput::Elements(fluid as u64));
        let list = &passes.lists().fluid;
        pool.install(|| group.bench_function(id, |b| b.iter(|| limit_pass(list, &mut out))));
        group.finish();
    }
    let mut groups = Groups {
        density: configure(c, "density_pass"),
        wall: configure(c, "wall_pass"),
        acceleration: configure(c, "acceleration_pass"),
    };
    for group in [
        &mut groups.density,
        &mut groups.wall,
        &mut groups.acceleration,
    ] {
        group.throughput(Throughput::Elements(fluid as u64));
    }
    let runs = KernelSetName::ALL
        .map(|set| (set, 2))
        .into_iter()
        .chain([(KernelSetName::Cubic, 1)]);
    for (set, threads) in runs {
        let h = prepared.params.h;
        let passes = Passes {
            prepared: &mut prepared,
            groups: &mut groups,
            threads,
        };
        set.visit::<V, _>(h, passes);
    }
}

fn passes(c: &mut Criterion) {
    for n in BLOCK_SIDES_2D {
        bench_size::<DVec2>(c, n);
    }
    for n in BLOCK_SIDES_3D {
        bench_size::<DVec3>(c, n);
    }
}

criterion::criterion_group!(benches, passes);
criterion::criterion_main!(benches);
