//! The engine's passes one by one on the benchmark block ([`sph_bench::block_scene`]) after
//! three steps of its collapse, 2D and 3D, 8k, 64k and 512k fluid particles: the neighbour
//! lists' build, the limit pass over them, the density pass (with the equation of state),
//! the wall pass and the acceleration pass, per kernel set on 2 threads and for the cubic set
//! on 1 thread too. `cargo bench -p sph-bench --bench passes`; `bench-report` turns the
//! results into `data/results/bench.csv`.

mod common;

use criterion::{BenchmarkGroup, BenchmarkId, Criterion, Throughput, measurement::WallTime};
use sph_bench::{BLOCK_SIDES_2D, BLOCK_SIDES_3D, function_id, limit_pass, thread_pool};
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{KernelSet, KernelSetName, KernelSetVisitor};
use sph_core::neighbours::NeighbourGrid;
use sph_core::passes::ForcePasses;
use sph_core::{Params, Particles, Solver, Vector};
use std::time::Duration;

/// The block after three steps, its grid and its force passes with the lists found.
struct Prepared<V> {
    particles: Particles<V>,
    params: Params,
    grid: NeighbourGrid<V>,
    passes: ForcePasses<V>,
}

impl<V: Space> Prepared<V> {
    fn new(n: usize) -> Self {
        let scene = sph_bench::block_scene(V::DIM, n);
        let params = scene.params;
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

/// The passes timed one by one, each in its own criterion group.
#[derive(Clone, Copy)]
enum Pass {
    Density,
    Wall,
    Acceleration,
}

impl Pass {
    const ALL: [Pass; 3] = [Pass::Density, Pass::Wall, Pass::Acceleration];

    fn group(self) -> &'static str {
        match self {
            Pass::Density => "density_pass",
            Pass::Wall => "wall_pass",
            Pass::Acceleration => "acceleration_pass",
        }
    }
}

/// Times one pass with one kernel set.
struct Timed<'a, 'c, V> {
    prepared: &'a mut Prepared<V>,
    group: &'a mut BenchmarkGroup<'c, WallTime>,
    pass: Pass,
    threads: usize,
}

impl<V: Vector> KernelSetVisitor<V> for Timed<'_, '_, V> {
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
        let density = set.density();
        self.group.bench_function(id, |b| {
            pool.install(|| match self.pass {
                Pass::Density => {
                    b.iter(|| passes.density_and_pressure(&density, particles, params))
                }
                Pass::Wall => b.iter(|| passes.wall_pressure(&density, particles, params)),
                Pass::Acceleration => b.iter(|| passes.accelerations(&set, particles, params)),
            })
        });
    }
}

fn configure<'c>(c: &'c mut Criterion, name: &str) -> BenchmarkGroup<'c, WallTime> {
    common::group(c, name, Duration::from_secs(2))
}

/// The list build and the limit pass at 1 and 2 threads, then every kernel set's passes.
fn bench_size<V: Space>(c: &mut Criterion, n: usize) {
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
        group.bench_function(id.clone(), |b| {
            pool.install(|| b.iter(|| passes.find_neighbours(grid, particles)))
        });
        group.finish();
        let mut group = configure(c, "limit_pass");
        group.throughput(Throughput::Elements(fluid as u64));
        let list = &passes.lists().fluid;
        group.bench_function(id, |b| {
            pool.install(|| b.iter(|| limit_pass(list, &mut out)))
        });
        group.finish();
    }
    for pass in Pass::ALL {
        let mut group = configure(c, pass.group());
        group.throughput(Throughput::Elements(fluid as u64));
        let runs = KernelSetName::ALL
            .map(|set| (set, 2))
            .into_iter()
            .chain([(KernelSetName::Cubic, 1)]);
        for (set, threads) in runs {
            let h = prepared.params.h;
            let timed = Timed {
                prepared: &mut prepared,
                group: &mut group,
                pass,
                threads,
            };
            set.visit::<V, _>(h, timed);
        }
        group.finish();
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
