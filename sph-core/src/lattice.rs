//! Ideal square (2D) and cubic (3D) lattices: the starting state of every scene, and the
//! reference for lattice mass and the kernel check.

use crate::Vector;
use sph_kernels::Kernel;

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

/// Lattice points per axis on each side of the origin that can lie within `k`'s support.
fn reach<V: Vector, K: Kernel<V>>(k: &K, dx: f64) -> usize {
    (k.support() / dx).ceil() as usize
}

/// The lattice sum `sum_j V W(r_ij)` (V = dx^D, self included) around a point of an ideal
/// lattice of spacing `dx`: ideally 1; a particle of mass `rho0 dx^D` there has this density
/// over rho0.
pub fn lattice_sum<V: Vector, K: Kernel<V>>(k: &K, dx: f64) -> f64 {
    let volume = dx.powi(V::DIM as i32);
    let mut sum = 0.0;
    for_each_point_around_origin::<V>(reach(k, dx), dx, |x_j| sum += volume * k.w(x_j.length()));
    sum
}

/// The lattice gradient moment `sum_j V (x_j - x_i)_x (grad_i W_ij)_x` of `k` on a lattice of
/// spacing `dx` (ideally 1): on a lattice, an SPH gradient of a linear field is this times
/// the true gradient.
pub fn gradient_moment<V: Vector, K: Kernel<V>>(k: &K, dx: f64) -> f64 {
    let volume = dx.powi(V::DIM as i32);
    let mut moment = 0.0;
    for_each_point_around_origin::<V>(reach(k, dx), dx, |x_j| {
        let r_ij = -x_j; // x_i = 0
        moment += volume * x_j.component(0) * k.grad_w(r_ij).component(0);
    });
    moment
}

/// The lattice neighbours of a point, `0 < r < h`, for support radius `h` and spacing `dx`.
pub fn neighbour_count<V: Vector>(h: f64, dx: f64) -> usize {
    let mut count = 0;
    for_each_point_around_origin::<V>((h / dx).ceil() as usize, dx, |x_j| {
        let r = x_j.length();
        count += usize::from(r > 0.0 && r < h);
    });
    count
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
