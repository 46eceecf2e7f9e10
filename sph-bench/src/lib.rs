//! Shared, seeded inputs for the sph-lab benchmarks, so that runs compare.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sph_core::Vector;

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

/// A fluid column of `n` particles per side (n^D fluid particles) in a walled tank, with
/// the `muller` set, form A, artificial viscosity and a fixed stable dt: the scene of the
/// step benchmarks.
pub fn column_scene(dim: usize, n: usize) -> sph_core::Scene {
    let dx = 0.01;
    let side = n as f64 * dx;
    let width = vec![side; dim - 1];
    let text = format!(
        r#"
        dim = {dim}
        spacing = {dx}
        end_time = 1.0
        [geometry]
        kind = "column"
        width = {width:?}
        height = {side}
        [params]
        h = 0.02
        rho0 = 1000.0
        sound_speed = 20.0
        kernel_set = "muller"
        gravity = 9.81
        eos = {{ kind = "linear-clamped" }}
        viscosity = {{ kind = "artificial", alpha = 0.05, beta = 0.0 }}
        time_step = {{ kind = "fixed", dt = 1e-4 }}
        "#
    );
    sph_core::Scene::from_toml_str(&text).unwrap_or_else(|e| panic!("benchmark scene: {e}"))
}
