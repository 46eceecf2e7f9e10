//! salva3d 0.11's full step (DFSPH and IISPH, `parallel` feature) on the benchmark block,
//! beside our own `step` group (feature `peers`).
//!
//! Group `step`, variants `salva-dfsph` and `salva-iisph`, 3D only (salva3d is the 3D
//! crate), at 8k, 64k and 512k fluid particles ([`BLOCK_SIDES_3D`]), on 1 and 2 threads
//! (salva's rayon loops run on the pool the step is called from). The scene is ours with
//! salva's conventions ([`sph_bench::salva`]: same fluid lattice, one wall layer, Akinci
//! volumes, 0.8 (2r)^3 rho0 masses); the step is salva-bench's fixed
//! [`BENCH_DT`](sph_bench::salva::BENCH_DT) = 1 ms after 3 untimed steps, each world
//! stepped on through warm-up and measurement (the collapse goes on, as in our `step`
//! group). Throughput and parameter = fluid particles, so the report's ns per particle-step
//! compare with ours.
//!
//! A step costs about 25 ms at 8k, 0.35 s at 64k and 2.5 s at 512k on 2 threads (5 s on
//! one), so every size uses criterion's flat sampling with its smallest sample count, 10:
//! at 64k and 512k that is one step per sample. The whole file takes about 5 minutes.
//!
//! Run: `cargo bench -p sph-bench --features peers --bench peers`, then
//! `cargo run --release -p sph-bench --features report --bin bench-report`.

mod common;

use criterion::{BenchmarkId, Criterion, SamplingMode, Throughput};
use criterion::{criterion_group, criterion_main};
use sph_bench::salva::{BENCH_DT, SalvaBlock, SalvaSolver};
use sph_bench::{BLOCK_SIDES_3D, THREADS, function_id, thread_pool};
use std::time::Duration;

/// Untimed steps before a world is measured: salva computes its boundary volumes in the
/// first one, and the fluid starts to move.
const WARM_UP_STEPS: usize = 3;

fn peers(c: &mut Criterion) {
    let mut group = common::group(c, "step", Duration::from_secs(2));
    group.sampling_mode(SamplingMode::Flat);
    for n in BLOCK_SIDES_3D {
        for solver in SalvaSolver::ALL {
            let mut block = SalvaBlock::new(solver, n);
            let fluid = block.fluid_count();
            group.throughput(Throughput::Elements(fluid as u64));
            thread_pool(2).install(|| (0..WARM_UP_STEPS).for_each(|_| block.step(BENCH_DT)));
            for threads in THREADS {
                let id = BenchmarkId::new(function_id(solver.variant(), 3, threads), fluid);
                let pool = thread_pool(threads);
                group.bench_function(id, |b| pool.install(|| b.iter(|| block.step(BENCH_DT))));
            }
        }
    }
    group.finish();
}

criterion_group!(benches, peers);
criterion_main!(benches);
