//! Neighbour structures: the engine's grid against kiddo's k-d tree, and the limit pass.
//!
//! On every particle (fluid and wall) of the benchmark block ([`sph_bench::block_scene`],
//! in the solver's grid order, [`sph_bench::BlockPoints`]), 2D and 3D, at 8k, 64k and 512k
//! fluid particles ([`BLOCK_SIDES_2D`], [`BLOCK_SIDES_3D`]), on 1 and 2 threads:
//!
//! - `neighbour_build`: `grid` = [`NeighbourGrid::par_build`]; `kiddo` = building kiddo's
//!   immutable f64 tree ([`sph_bench::kd_tree::build`]) of the same points.
//! - `neighbour_query`: for every fluid particle, in parallel gather form, the sum of r^2
//!   over its neighbours: `grid` = [`sph_bench::grid_limit_pass`];
//!   `kiddo` = the same sum with kiddo's fixed-radius query
//!   ([`sph_bench::kd_tree::sum_r2_within`]).
//! - `limit_pass`, variant `grid`: the same function as `neighbour_query`/`grid`, registered
//!   under the group every engine pass is reported against.
//!
//! Ids follow [`sph_bench::function_id`]: group = concept, function = `{variant}-{D}d-{T}t`,
//! parameter = fluid particles, throughput = fluid particles. Criterion runs short (10
//! samples, 1 s warm-up, 2.5 s measurement); the scenes are built once per size.
//!
//! Run: `cargo bench -p sph-bench --bench neighbours` (60 benchmarks, 9-10 minutes on 2
//! shared cores, most of it criterion's analysis and plots), then
//! `cargo run --release -p sph-bench --features report --bin bench-report`. Criterion's own
//! options follow `--`, e.g. `-- --warm-up-time 1 --measurement-time 2 neighbour_query`.

mod common;

use criterion::{BenchmarkGroup, BenchmarkId, Criterion, Throughput, measurement::WallTime};
use criterion::{criterion_group, criterion_main};
use sph_bench::{
    BLOCK_SIDES_2D, BLOCK_SIDES_3D, BlockPoints, THREADS, function_id, grid_limit_pass, kd_tree,
    thread_pool,
};
use sph_core::Vector;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::NeighbourGrid;
use std::time::Duration;

/// One size of the block with everything the benchmarks read, built once.
struct Inputs<V, const K: usize> {
    block: BlockPoints<V>,
    /// The grid, built on the block.
    grid: NeighbourGrid<V>,
    /// All points as kiddo's arrays.
    points: Vec<[f64; K]>,
    /// The fluid points as kiddo's arrays (the query points).
    queries: Vec<[f64; K]>,
    /// kiddo's tree of all points.
    tree: kd_tree::Tree<K>,
}

impl<V: Vector, const K: usize> Inputs<V, K> {
    fn new(n: usize) -> Self {
        let block = BlockPoints::<V>::new(n);
        let mut grid = NeighbourGrid::new(block.h);
        grid.par_build(&block.positions);
        let points = kd_tree::to_points::<V, K>(&block.positions);
        let queries = block.fluid.iter().map(|&i| points[i]).collect();
        let tree = kd_tree::build(&points);
        Self {
            block,
            grid,
            points,
            queries,
            tree,
        }
    }

    fn fluid(&self) -> usize {
        self.block.fluid.len()
    }
}

/// A group with the short timings of this file.
fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    common::group(c, name, Duration::from_millis(2500))
}

/// Runs `routine` as benchmark `variant` of `group` at every thread count.
fn at_each_thread_count<V: Vector, const K: usize>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    variant: &str,
    inputs: &Inputs<V, K>,
    mut routine: impl FnMut() + Send,
) {
    group.throughput(Throughput::Elements(inputs.fluid() as u64));
    for threads in THREADS {
        let id = BenchmarkId::new(function_id(variant, V::DIM, threads), inputs.fluid());
        let pool = thread_pool(threads);
        group.bench_function(id, |b| pool.install(|| b.iter(&mut routine)));
    }
}

fn bench_dim<V: Vector, const K: usize>(c: &mut Criterion, sides: &[usize]) {
    for &n in sides {
        let inputs = Inputs::<V, K>::new(n);
        let mut sums = vec![0.0; inputs.fluid()];

        let mut build = group(c, "neighbour_build");
        let mut grid = NeighbourGrid::new(inputs.block.h);
        at_each_thread_count(&mut build, "grid", &inputs, || {
            grid.par_build(&inputs.block.positions)
        });
        at_each_thread_count(&mut build, "kiddo", &inputs, || {
            drop(std::hint::black_box(kd_tree::build(&inputs.points)))
        });
        build.finish();

        let mut query = group(c, "neighbour_query");
        at_each_thread_count(&mut query, "grid", &inputs, || {
            grid_limit_pass(&inputs.grid, &inputs.block.fluid, &mut sums)
        });
        at_each_thread_count(&mut query, "kiddo", &inputs, || {
            kd_tree::sum_r2_within(&inputs.tree, &inputs.queries, inputs.block.h, &mut sums)
        });
        query.finish();

        let mut limit = group(c, "limit_pass");
        at_each_thread_count(&mut limit, "grid", &inputs, || {
            grid_limit_pass(&inputs.grid, &inputs.block.fluid, &mut sums)
        });
        limit.finish();
        std::hint::black_box(&sums);
    }
}

fn neighbours(c: &mut Criterion) {
    bench_dim::<DVec2, 2>(c, &BLOCK_SIDES_2D);
    bench_dim::<DVec3, 3>(c, &BLOCK_SIDES_3D);
}

criterion_group!(benches, neighbours);
criterion_main!(benches);
