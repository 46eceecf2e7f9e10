//! A full solver step (grid, density, EOS, walls, forces, integration) on a settling
//! column, 2D and 3D, at several particle counts, on all cores and on one.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_bench::column_scene;
use sph_core::glam::{DVec2, DVec3};
use sph_core::{Solver, Vector};

fn bench_dim<V: Vector>(c: &mut Criterion, sides: &[usize]) {
    let mut group = c.benchmark_group(format!("step_{}d", V::DIM));
    group.sample_size(10);
    for &n in sides {
        let scene = column_scene(V::DIM, n);
        let mut particles = scene.build::<V>().unwrap();
        let mut solver = Solver::<V>::new(&scene.params).unwrap();
        // Warm up: buffers reach their size, the column starts moving.
        for _ in 0..3 {
            solver.step(&mut particles, &scene.params).unwrap();
        }
        group.throughput(Throughput::Elements(particles.fluid_count() as u64));
        let label = particles.fluid_count();
        group.bench_function(BenchmarkId::new("parallel", label), |b| {
            b.iter(|| solver.step(&mut particles, &scene.params).unwrap())
        });
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        group.bench_function(BenchmarkId::new("serial", label), |b| {
            one.install(|| b.iter(|| solver.step(&mut particles, &scene.params).unwrap()))
        });
    }
    group.finish();
}

fn steps(c: &mut Criterion) {
    bench_dim::<DVec2>(c, &[50, 100, 200]);
    bench_dim::<DVec3>(c, &[12, 20, 31]);
}

criterion_group!(benches, steps);
criterion_main!(benches);
