//! The points of the benchmark block ([`block_scene`](crate::block_scene)) in the order the
//! solver keeps them: the input of the neighbour benchmarks and of the pair counts.

use sph_core::neighbours::NeighbourGrid;
use sph_core::{Kind, PermuteScratch, Vector};

/// The positions of every particle (fluid and wall) of `block_scene(V::DIM, n)`, sorted by
/// grid cell as [`Solver`](sph_core::Solver) sorts them in its first step, the indices of
/// the fluid particles among them, and the support radius h.
#[derive(Debug, Clone)]
pub struct BlockPoints<V> {
    /// Fluid and wall positions (m), in grid-cell order.
    pub positions: Vec<V>,
    /// The indices of the fluid particles in `positions`, increasing.
    pub fluid: Vec<usize>,
    /// The indices of the wall particles in `positions`, increasing.
    pub wall: Vec<usize>,
    /// The support radius h (m).
    pub h: f64,
}

impl<V: Vector> BlockPoints<V> {
    /// The block of `n^D` fluid particles.
    ///
    /// ```
    /// use sph_core::glam::DVec2;
    /// let block = sph_bench::BlockPoints::<DVec2>::new(6);
    /// assert_eq!(block.fluid.len(), 36);
    /// assert_eq!(block.fluid.len() + block.wall.len(), block.positions.len());
    /// ```
    ///
    /// # Panics
    /// If the block scene does not build (it is fixed and tested, so this is a bug).
    pub fn new(n: usize) -> Self {
        let scene = crate::block_scene(V::DIM, n);
        let mut particles = scene
            .build::<V>()
            .unwrap_or_else(|e| panic!("benchmark block n = {n}: {e}"));
        let mut grid = NeighbourGrid::new(scene.params.h);
        grid.par_build(&particles.position);
        particles.permute(grid.sort_order(), &mut PermuteScratch::default());
        let of_kind = |kind| {
            (0..particles.len())
                .filter(|&i| particles.kind[i] == kind)
                .collect()
        };
        Self {
            fluid: of_kind(Kind::Fluid),
            wall: of_kind(Kind::Wall),
            positions: particles.position,
            h: scene.params.h,
        }
    }
}
