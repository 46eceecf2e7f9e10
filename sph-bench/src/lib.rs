//! Shared, seeded inputs for the sph-lab benchmarks, so that runs compare, the passes and
//! peers the benchmarks time, and the bench report's parts.

pub mod bench_filter;
mod block_points;
pub mod collapse;
pub mod density_error;
pub mod kd_tree;
pub mod pairs;
pub mod report;
#[cfg(feature = "peers")]
pub mod salva;
pub mod solve_tally;
pub mod solver_block;
pub mod step_window;

pub use block_points::BlockPoints;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sph_core::Vector;
use std::path::{Path, PathBuf};

/// `relative` inside the workspace's root folder (the default of the binaries' `data/` and
/// of criterion's `target/criterion`), wherever the binary is started from.
pub fn workspace_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from(relative), |root| root.join(relative))
}

/// criterion's output folder, found as criterion 0.8 finds it: `$CRITERION_HOME`, else
/// `$CARGO_TARGET_DIR/criterion`, else the workspace's `target/criterion` (where `cargo
/// metadata` puts it by default). The bench report reads it; the `solver_step` benchmarks
/// write their window records into it ([`step_window`]).
pub fn criterion_folder() -> PathBuf {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        PathBuf::from(home)
    } else if let Some(target) = std::env::var_os("CARGO_TARGET_DIR") {
        PathBuf::from(target).join("criterion")
    } else {
        workspace_path("target/criterion")
    }
}

/// The seed of every benchmark input.
pub const SEED: u64 = 0x5eed_5eed;

/// `count` random separations r_ij with |r_ij| uniform-ish inside a ball of radius `h`
/// (components uniform in [-h, h], kept if inside), from [`SEED`].
pub fn separations<V: Vector>(count: usize, h: f64) -> Vec<V> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    std::iter::repeat_with(|| V::from_fn(|_| rng.random_range(-h..h)))
        .filter(|r| r.length() < h)
        .take(count)
        .collect()
}

/// Fluid particles per side of the benchmark block in 2D: 8,100, 65,536 and 524,176 fluid
/// particles (the issue's 8k, 64k and 512k).
pub const BLOCK_SIDES_2D: [usize; 3] = [90, 256, 724];
/// Fluid particles per side of the benchmark block in 3D: 8,000, 64,000 and 512,000.
pub const BLOCK_SIDES_3D: [usize; 3] = [20, 40, 80];

/// The benchmark block: an `n^D` lattice of fluid (spacing dx = 0.02 m, h = 2 dx) against the
/// x = 0 wall of a tank of inner size `(2, 1.5, 1) n dx` (salva-bench's box, so that the peers
/// run the same scene), with two layers of wall particles, the cubic set, form A, artificial
/// viscosity (alpha = 0.05), the clamped linear EOS and `c = 10 sqrt(2 g H)` with H = n dx
/// (about 1 % density variation in the collapse). Adaptive step at the CFL bound.
///
/// ```
/// use sph_core::glam::DVec3;
/// let particles = sph_bench::block_scene(3, 4).build::<DVec3>()?;
/// assert_eq!(particles.fluid_count(), 64);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn block_scene(dim: usize, n: usize) -> sph_core::Scene {
    let dx = 0.02;
    let side = n as f64 * dx;
    let sound_speed = 10.0 * (2.0 * 9.81 * side).sqrt();
    let fluid = vec![side; dim];
    let tank: Vec<f64> = [2.0, 1.5, 1.0][..dim].iter().map(|f| f * side).collect();
    let text = format!(
        r#"
        dim = {dim}
        spacing = {dx}
        end_time = 1.0
        [geometry]
        kind = "dam-break"
        fluid = {fluid:?}
        tank = {tank:?}
        wall_layers = 2
        [params]
        h = {h}
        rho0 = 1000.0
        sound_speed = {sound_speed}
        kernel_set = "cubic"
        pressure_form = "density-weighted"
        gravity = 9.81
        eos = {{ kind = "linear-clamped" }}
        viscosity = {{ kind = "artificial", alpha = 0.05, beta = 0.0 }}
        time_step = {{ kind = "adaptive", max_dt = 1.0 }}
        "#,
        h = 2.0 * dx,
    );
    sph_core::Scene::from_toml_str(&text).unwrap_or_else(|e| panic!("benchmark block: {e}"))
}

/// The thread counts every scaling benchmark runs at.
pub const THREADS: [usize; 2] = [1, 2];

/// The criterion function id of a benchmark variant, `{variant}-{dim}d-{threads}t`, under a
/// group named after the concept (`neighbour_build`, `density_pass`, `step`, ...) and with
/// the fluid particle count as the parameter: the convention `bench-report` reads back with
/// [`parse_function_id`].
///
/// ```
/// let id = sph_bench::function_id("wendland-c2", 3, 2);
/// assert_eq!(id, "wendland-c2-3d-2t");
/// assert_eq!(sph_bench::parse_function_id(&id), Some(("wendland-c2".into(), 3, 2)));
/// assert_eq!(sph_bench::parse_function_id("parallel"), None);
/// ```
pub fn function_id(variant: &str, dim: usize, threads: usize) -> String {
    format!("{variant}-{dim}d-{threads}t")
}

/// The variant, dimension and thread count of a [`function_id`], or `None` for another form.
pub fn parse_function_id(id: &str) -> Option<(String, usize, usize)> {
    let mut parts = id.rsplitn(3, '-');
    let threads = parts.next()?.strip_suffix('t')?.parse().ok()?;
    let dim = parts.next()?.strip_suffix('d')?.parse().ok()?;
    let variant = parts.next().filter(|v| !v.is_empty())?;
    Some((variant.to_owned(), dim, threads))
}

/// A rayon pool of `threads` threads, for running a benchmark at a fixed thread count.
pub fn thread_pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap_or_else(|e| panic!("a pool of {threads} threads: {e}"))
}

/// The limit pass: for every slot of `list`, the sum of r^2 over its neighbours, in gather
/// form on rayon's threads. It reads what every pass reads (the list and the neighbours'
/// positions) and does the least arithmetic a pass can, so it is the floor of a pass over the
/// engine's neighbour structure on this machine. `out` has one entry per slot.
///
/// ```
/// use sph_core::glam::DVec2;
/// use sph_core::passes::NeighbourList;
/// use sph_core::neighbours::NeighbourGrid;
/// let positions = [DVec2::ZERO, DVec2::new(0.5, 0.0), DVec2::new(3.0, 0.0)];
/// let mut grid = NeighbourGrid::new(1.0);
/// grid.build(&positions);
/// let mut list = NeighbourList::default();
/// list.build_all(&grid, |_| true, |_, _| true);
/// let mut out = [0.0; 3];
/// sph_bench::limit_pass(&list, &mut out);
/// assert_eq!(out, [0.25, 0.25, 0.0]);
/// ```
pub fn limit_pass<V: Vector>(list: &sph_core::passes::NeighbourList<V>, out: &mut [f64]) {
    list.par_gather(out, |slot, sum| {
        let mut total = 0.0;
        list.for_each_neighbour(slot, |_, _, r2| total += r2);
        *sum = total;
    });
}

/// The limit pass over the grid instead of the list: for every fluid particle `fluid[k]`,
/// the sum of r^2 over its neighbours found with [`NeighbourGrid::for_each_neighbour`]
/// (fluid and wall, itself included), written to `out[k]`, in gather form on rayon's
/// threads. The `grid` variant of `limit_pass` and of `neighbour_query`, the query that
/// kiddo's ([`kd_tree::sum_r2_within`]) is compared with.
///
/// [`NeighbourGrid::for_each_neighbour`]: sph_core::neighbours::NeighbourGrid::for_each_neighbour
///
/// ```
/// use sph_core::{glam::DVec2, neighbours::NeighbourGrid};
/// // Three particles on a line, 1 apart, h = 1.5: the middle one sees both others.
/// let positions = [DVec2::ZERO, DVec2::X, 2.0 * DVec2::X];
/// let mut grid = NeighbourGrid::new(1.5);
/// grid.build(&positions);
/// let mut out = [0.0; 2];
/// sph_bench::grid_limit_pass(&grid, &[1, 0], &mut out);
/// assert_eq!(out, [2.0, 1.0]);
/// ```
///
/// # Panics
/// If `out` and `fluid` differ in length, or an index is not a particle of the last build.
pub fn grid_limit_pass<V: Vector>(
    grid: &sph_core::neighbours::NeighbourGrid<V>,
    fluid: &[usize],
    out: &mut [f64],
) {
    use rayon::prelude::*;
    assert_eq!(out.len(), fluid.len(), "one output per fluid particle");
    out.par_iter_mut().zip(fluid).for_each(|(sum, &i)| {
        let mut s = 0.0;
        grid.for_each_neighbour(i, |_, _, r2| s += r2);
        *sum = s;
    });
}
