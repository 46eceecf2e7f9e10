//! The k-d tree peer of the neighbour benchmarks: kiddo's immutable tree (f64 coordinates)
//! on the same points as the engine's grid, and the same sum as the
//! [limit pass over the grid](crate::grid_limit_pass) with kiddo's fixed-radius query.
//!
//! The query is kiddo 6's fastest fixed-radius form: `within` in squared Euclidean distance
//! with radius h^2, `unsorted` (no sort of the results), `exclusive_boundaries` (r^2 < h^2,
//! the grid's test) and `visit` (a callback per neighbour, no result vector). Each query
//! point is one call, in parallel gather form over the fluid particles like the grid's pass.

use kiddo::SquaredEuclidean;
use rayon::prelude::*;
use sph_core::Vector;

/// kiddo's recommended immutable tree of f64 points in K dimensions (u32 items: the index
/// of each point in the slice it was built from).
pub type Tree<const K: usize> = kiddo::ImmutableKdTree<f64, K>;

/// The points as the coordinate arrays kiddo takes.
///
/// # Panics
/// If `K` is not `V::DIM`.
pub fn to_points<V: Vector, const K: usize>(positions: &[V]) -> Vec<[f64; K]> {
    assert_eq!(K, V::DIM, "kiddo's dimension K must be the vector's");
    positions
        .iter()
        .map(|x| std::array::from_fn(|axis| x.component(axis)))
        .collect()
}

/// A tree of `points`, built on rayon's current pool (kiddo builds in parallel above its
/// threshold of points).
///
/// # Panics
/// If there are more than `u32::MAX` points (kiddo's items are u32).
pub fn build<const K: usize>(points: &[[f64; K]]) -> Tree<K> {
    Tree::new_from_slice(points)
        .unwrap_or_else(|e| panic!("a k-d tree of {} points: {e:?}", points.len()))
}

/// Writes s_k = sum of r^2 over the tree's points within r^2 < h^2 of `queries[k]` into
/// `out[k]` (the point itself included when it is in the tree), in parallel.
///
/// ```
/// let points = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
/// let tree = sph_bench::kd_tree::build(&points);
/// let mut out = [0.0; 2];
/// sph_bench::kd_tree::sum_r2_within(&tree, &[points[1], points[0]], 1.5, &mut out);
/// assert_eq!(out, [2.0, 1.0]);
/// ```
///
/// # Panics
/// If `out` and `queries` differ in length.
pub fn sum_r2_within<const K: usize>(
    tree: &Tree<K>,
    queries: &[[f64; K]],
    h: f64,
    out: &mut [f64],
) {
    assert_eq!(out.len(), queries.len(), "one output per query point");
    let h2 = h * h;
    out.par_iter_mut().zip(queries).for_each(|(sum, x)| {
        let mut s = 0.0;
        tree.query(x)
            .within::<SquaredEuclidean<f64>>(h2)
            .exclusive_boundaries()
            .unsorted()
            .visit(|neighbour| s += neighbour.distance);
        *sum = s;
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BlockPoints;
    use sph_core::glam::{DVec2, DVec3};
    use sph_core::neighbours::NeighbourGrid;

    /// Neighbour counts of each fluid particle: from the grid, and from the tree with the
    /// squared radius `radius2`.
    fn counts<V: Vector, const K: usize>(block: &BlockPoints<V>, radius2: f64) -> [Vec<usize>; 2] {
        let mut grid = NeighbourGrid::new(block.h);
        grid.build(&block.positions);
        let points = to_points::<V, K>(&block.positions);
        let tree = build(&points);
        let grid_counts = block.fluid.iter().map(|&i| {
            let mut count = 0;
            grid.for_each_neighbour(i, |_, _, _| count += 1);
            count
        });
        let tree_counts = block.fluid.iter().map(|&i| {
            let mut count = 0;
            tree.query(&points[i])
                .within::<SquaredEuclidean<f64>>(radius2)
                .exclusive_boundaries()
                .unsorted()
                .visit(|_| count += 1);
            count
        });
        [grid_counts.collect(), tree_counts.collect()]
    }

    fn same_counts<V: Vector, const K: usize>(n: usize) {
        let block = BlockPoints::<V>::new(n);
        let [grid, tree] = counts::<V, K>(&block, block.h * block.h);
        assert_eq!(
            grid,
            tree,
            "{}D block n = {n}: grid and kiddo neighbour counts",
            V::DIM
        );
        // Control: the lattice has pairs at r = 2 dx = h exactly (up to round-off), so a
        // radius larger by one part in 1e9 must find more neighbours; if it did not, the
        // test could not tell the boundary conventions apart.
        let wider = block.h * (1.0 + 1e-9);
        let [grid, tree] = counts::<V, K>(&block, wider * wider);
        let (grid, tree): (usize, usize) = (grid.iter().sum(), tree.iter().sum());
        assert!(
            tree > grid,
            "a wider radius found {tree} pairs, the grid {grid}"
        );
    }

    #[test]
    fn kiddo_and_the_grid_find_the_same_neighbours_2d() {
        same_counts::<DVec2, 2>(24);
    }

    #[test]
    fn kiddo_and_the_grid_find_the_same_neighbours_3d() {
        same_counts::<DVec3, 3>(8);
    }

    #[test]
    fn kiddo_and_the_grid_give_the_same_sums() {
        let block = BlockPoints::<DVec3>::new(8);
        let mut grid = NeighbourGrid::new(block.h);
        grid.build(&block.positions);
        let mut by_grid = vec![0.0; block.fluid.len()];
        crate::grid_limit_pass(&grid, &block.fluid, &mut by_grid);
        let points = to_points::<DVec3, 3>(&block.positions);
        let queries: Vec<_> = block.fluid.iter().map(|&i| points[i]).collect();
        let mut by_tree = vec![0.0; queries.len()];
        sum_r2_within(&build(&points), &queries, block.h, &mut by_tree);
        // The same r^2 values summed in another order: equal to a few ulps of the sum
        // (about 30 terms, so 1e-13 relative is generous and still far below any real
        // difference, one missing neighbour being at least (dx)^2 / sum ~ 1e-2).
        for (k, (g, t)) in by_grid.iter().zip(&by_tree).enumerate() {
            assert!(
                (g - t).abs() <= 1e-13 * g.abs(),
                "fluid particle {k}: grid {g}, kiddo {t} (tolerance 1e-13 relative: summation order)"
            );
        }
    }
}
