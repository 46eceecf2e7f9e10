//! The limit pass: the cheapest pass over the engine's neighbour grid, the floor that any
//! neighbour pass (density, walls, forces) reaches on this machine.
//!
//! For every fluid particle i, in parallel gather form (rayon over the fluid indices, each
//! writing only its own output), visit its neighbours with
//! [`NeighbourGrid::for_each_neighbour`] and sum r_ij^2:
//!
//! ```text
//! s_i = sum_{j : |x_i - x_j| < h} |x_i - x_j|^2      (j over fluid and wall, i included)
//! ```
//!
//! No kernel, no pressure, one add per pair: what is left is the cost of finding the pairs.
//! The `limit_pass` and `neighbour_query` benchmarks (variant `grid`) both run this function.

use rayon::prelude::*;
use sph_core::Vector;
use sph_core::neighbours::NeighbourGrid;

/// Writes s_i = sum of r_ij^2 over the grid neighbours of particle `fluid[k]` into `out[k]`.
///
/// ```
/// use sph_core::{glam::DVec2, neighbours::NeighbourGrid};
/// // Three particles on a line, 1 apart, h = 1.5: the middle one sees both others.
/// let positions = [DVec2::ZERO, DVec2::X, 2.0 * DVec2::X];
/// let mut grid = NeighbourGrid::new(1.5);
/// grid.build(&positions);
/// let mut out = [0.0; 2];
/// sph_bench::limit_pass::sum_r2_over_neighbours(&grid, &[1, 0], &mut out);
/// assert_eq!(out, [2.0, 1.0]);
/// ```
///
/// # Panics
/// If `out` and `fluid` differ in length, or an index is not a particle of the last build.
pub fn sum_r2_over_neighbours<V: Vector>(
    grid: &NeighbourGrid<V>,
    fluid: &[usize],
    out: &mut [f64],
) {
    assert_eq!(out.len(), fluid.len(), "one output per fluid particle");
    out.par_iter_mut().zip(fluid).for_each(|(sum, &i)| {
        let mut s = 0.0;
        grid.for_each_neighbour(i, |_, _, r2| s += r2);
        *sum = s;
    });
}
