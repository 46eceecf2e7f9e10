//! Kernel evaluation throughput: W and grad W of every kernel in 2D and 3D.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_bench::separations;
use sph_core::Vector;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{Kernel, KernelName, KernelVisitor};
use std::hint::black_box;

const PAIRS: usize = 10_000;
const H: f64 = 0.1;

/// Sums W and grad W over the separations, as a density and a force pass would.
struct Evaluate<'a, V>(&'a [V]);

impl<V: Vector> KernelVisitor<V> for Evaluate<'_, V> {
    type Output = (f64, V);
    fn visit<K: Kernel<V>>(self, k: K) -> (f64, V) {
        self.0.iter().fold((0.0, V::ZERO), |(w, g), &r| {
            (w + k.w(r.length()), g + k.grad_w(r))
        })
    }
}

fn bench_dim<V: Vector>(c: &mut Criterion) {
    let mut group = c.benchmark_group(format!("kernel_eval_{}d", V::DIM));
    group.throughput(Throughput::Elements(PAIRS as u64));
    let r = separations::<V>(PAIRS, H);
    for kernel in KernelName::ALL {
        group.bench_with_input(BenchmarkId::from_parameter(kernel), &r, |b, r| {
            b.iter(|| kernel.visit::<V, _>(H, Evaluate(black_box(r))))
        });
    }
    group.finish();
}

fn kernels(c: &mut Criterion) {
    bench_dim::<DVec2>(c);
    bench_dim::<DVec3>(c);
}

criterion_group!(benches, kernels);
criterion_main!(benches);
