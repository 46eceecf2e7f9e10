//! The full solver step (grid, neighbour lists, density with the EOS, walls, forces, time-step
//! choice, integration, blow-up check) on the benchmark block ([`sph_bench::block_scene`])
//! as it collapses, 2D and 3D, 8k, 64k and 512k fluid particles, per kernel set on 2 threads
//! and for the cubic set on 1 thread too. `cargo bench -p sph-bench --bench step`.

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_bench::{BLOCK_SIDES_2D, BLOCK_SIDES_3D, function_id, thread_pool};
use sph_core::Solver;
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::KernelSetName;
use std::time::Duration;

fn bench_size<V: Space>(c: &mut Criterion, n: usize) {
    let mut group = common::group(c, "step", Duration::from_secs(3));
    let runs = KernelSetName::ALL
        .map(|set| (set, 2))
        .into_iter()
        .chain([(KernelSetName::Cubic, 1)]);
    for (set, threads) in runs {
        let mut scene = sph_bench::block_scene(V::DIM, n);
        scene.params.kernel_set = set;
        let params = scene.params;
        let mut particles = scene.build::<V>().expect("the benchmark block builds");
        let mut solver = Solver::<V>::new(&params).expect("valid parameters");
        let fluid = particles.fluid_count();
        group.throughput(Throughput::Elements(fluid as u64));
        let id = BenchmarkId::new(function_id(set.as_str(), V::DIM, threads), fluid);
        let pool = thread_pool(threads);
        // Buffers reach their size and the block starts to move.
        pool.install(|| {
            for _ in 0..3 {
                solver.step(&mut particles, &params).expect("a stable step");
            }
        });
        group.bench_function(id, |b| {
            pool.install(|| b.iter(|| solver.step(&mut particles, &params).expect("a stable step")))
        });
    }
    group.finish();
}

fn steps(c: &mut Criterion) {
    for n in BLOCK_SIDES_2D {
        bench_size::<DVec2>(c, n);
    }
    for n in BLOCK_SIDES_3D {
        bench_size::<DVec3>(c, n);
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
