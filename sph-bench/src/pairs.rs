//! Neighbour pairs of the benchmark block, the divisor of the bench report's ns per pair.
//!
//! Counted on the initial state of [`block_scene`](crate::block_scene) with the engine's
//! grid (r^2 < h^2, [`sph_core::neighbours`]), as ordered pairs (i, j) with j != i:
//! - `fluid_any`: i fluid, j fluid or wall: the pairs of the density, acceleration, limit and
//!   query passes (each fluid particle visits its own neighbours);
//! - `wall_fluid`: i wall, j fluid: the pairs of the wall pass (a wall particle's pressure is
//!   extrapolated from its fluid neighbours).

use crate::BlockPoints;
use rayon::prelude::*;
use sph_core::Vector;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::NeighbourGrid;

/// The pair counts of one block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairCounts {
    /// Ordered pairs (i fluid, j any, j != i).
    pub fluid_any: u64,
    /// Ordered pairs (i wall, j fluid).
    pub wall_fluid: u64,
}

/// The pair counts of `block_scene(V::DIM, n)`.
///
/// ```
/// use sph_core::glam::DVec3;
/// let pairs = sph_bench::pairs::block_pairs::<DVec3>(4);
/// assert!(pairs.fluid_any > 0 && pairs.wall_fluid > 0);
/// ```
pub fn block_pairs<V: Vector>(n: usize) -> PairCounts {
    let block = BlockPoints::<V>::new(n);
    let mut grid = NeighbourGrid::new(block.h);
    grid.par_build(&block.positions);
    let is_fluid = fluid_mask(&block);
    let count = |particles: &[usize], counts: fn(bool) -> bool| -> u64 {
        particles
            .par_iter()
            .map(|&i| {
                let mut pairs = 0;
                grid.for_each_neighbour(i, |j, _, _| {
                    pairs += u64::from(j != i && counts(is_fluid[j]));
                });
                pairs
            })
            .sum()
    };
    PairCounts {
        fluid_any: count(&block.fluid, |_| true),
        wall_fluid: count(&block.wall, |fluid| fluid),
    }
}

/// The pair counts of the block with `fluid` fluid particles in `dim` dimensions (the
/// benchmarks' parameter), or `None` if `fluid` is not n^dim or `dim` is not 2 or 3.
pub fn block_pairs_of(dim: usize, fluid: usize) -> Option<PairCounts> {
    let n = (fluid as f64).powf(1.0 / dim as f64).round() as usize;
    if n.checked_pow(dim as u32) != Some(fluid) {
        return None;
    }
    match dim {
        2 => Some(block_pairs::<DVec2>(n)),
        3 => Some(block_pairs::<DVec3>(n)),
        _ => None,
    }
}

fn fluid_mask<V>(block: &BlockPoints<V>) -> Vec<bool> {
    let mut is_fluid = vec![false; block.positions.len()];
    for &i in &block.fluid {
        is_fluid[i] = true;
    }
    is_fluid
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::neighbours::brute_force_neighbours;

    /// The counts by testing every pair.
    fn brute_force<V: Vector>(n: usize) -> PairCounts {
        let block = BlockPoints::<V>::new(n);
        let is_fluid = fluid_mask(&block);
        let others = |i: usize| {
            brute_force_neighbours(&block.positions, block.h, i)
                .into_iter()
                .filter(move |&j| j != i)
        };
        PairCounts {
            fluid_any: block.fluid.iter().map(|&i| others(i).count() as u64).sum(),
            wall_fluid: block
                .wall
                .iter()
                .map(|&i| others(i).filter(|&j| is_fluid[j]).count() as u64)
                .sum(),
        }
    }

    #[test]
    fn pair_counts_match_brute_force() {
        assert_eq!(
            block_pairs::<DVec2>(9),
            brute_force::<DVec2>(9),
            "2D, n = 9"
        );
        assert_eq!(
            block_pairs::<DVec3>(5),
            brute_force::<DVec3>(5),
            "3D, n = 5"
        );
    }

    #[test]
    fn block_pairs_of_rejects_a_count_that_is_not_a_power() {
        assert_eq!(block_pairs_of(3, 64), Some(block_pairs::<DVec3>(4)));
        assert_eq!(block_pairs_of(3, 65), None);
        assert_eq!(block_pairs_of(4, 16), None);
    }
}
