//! Ideal square (2D) and cubic (3D) lattices: the starting state of every scene, and the
//! reference for lattice mass and the kernel check.

use crate::Vector;

/// Calls `f` with every lattice point `dx * (i_0, .., i_{D-1})` with every `i_a` in
/// `-reach..=reach`: the neighbourhood of the lattice point at the origin.
///
/// ```
/// use sph_core::{glam::DVec2, lattice::for_each_point_around_origin};
/// let mut count = 0;
/// for_each_point_around_origin::<DVec2>(2, 0.1, |_| count += 1);
/// assert_eq!(count, 25);
/// ```
pub fn for_each_point_around_origin<V: Vector>(reach: usize, dx: f64, mut f: impl FnMut(V)) {
    let side = 2 * reach + 1;
    for flat in 0..side.pow(V::DIM as u32) {
        let index = |axis: usize| ((flat / side.pow(axis as u32)) % side) as f64 - reach as f64;
        f(V::from_fn(|axis| index(axis) * dx));
    }
}

/// The points `origin + dx (i + 1/2)` of a box of `counts[a]` points along each axis
/// (cell-centred, so a block of n points spans exactly n dx), x fastest; lazily, so that a
/// caller that filters them (the blob) allocates only what it keeps.
pub fn block_points<V: Vector>(
    origin: V,
    counts: &[usize],
    dx: f64,
) -> impl Iterator<Item = V> + '_ {
    debug_assert_eq!(counts.len(), V::DIM);
    let total: usize = counts.iter().product();
    (0..total).map(move |flat| {
        let mut rest = flat;
        origin
            + V::from_fn(|axis| {
                let i = rest % counts[axis];
                rest /= counts[axis];
                (i as f64 + 0.5) * dx
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn a_block_is_cell_centred_and_complete() {
        let points: Vec<_> = block_points(DVec3::ZERO, &[3, 2, 4], 0.5).collect();
        assert_eq!(points.len(), 24);
        assert_eq!(points[0], DVec3::splat(0.25));
        assert_eq!(points[23], DVec3::new(1.25, 0.75, 1.75));
        let mut unique: Vec<_> = points
            .iter()
            .map(|p| (p * 4.0).as_ivec3().to_array())
            .collect();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), 24);
    }
}
