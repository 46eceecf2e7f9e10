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
