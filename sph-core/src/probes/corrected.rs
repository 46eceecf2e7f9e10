//! The corrected reading: the fluid pressure h inside the fluid, interpolated to first
//! order, carried to the face by the hydrostatic term.
//!
//! At the point `x_s = x_face - h n` (n out of the fluid) the pressure is the constant term
//! `a` of the linear moving-least-squares fit over the fluid particles j,
//!
//! `min_(a, b) sum_j V_j W(x_s - x_j) (p_j - a - b . (x_j - x_s) / h)^2`,
//!
//! which reproduces any linear field exactly (Shepard reproduces constants only), so the
//! lopsided support near a free surface or a dry patch does not bias it. The face reads
//! `a + rho0 g . (x_face - x_s)`: the hydrostatic pressure of the last h (0 on a side wall,
//! `rho0 g h` on the floor). A point whose kernel sum is below
//! [`DRY_KERNEL_SUM`](super::DRY_KERNEL_SUM) reads 0; along a direction the fluid does not
//! span (fluid on a line or plane), the fit is constant (see `crate::mls`). Over a sensor's patch the reading is the mean
//! of such points at most dx/2 apart.
//!
//! This is DualSPHysics' mDBC extrapolation (English et al. 2022, "Modified dynamic boundary
//! conditions (mDBC) for general-purpose smoothed particle hydrodynamics (SPH)", Comp. Part.
//! Mech. 9) used as a gauge rather than as a boundary condition.

use super::{DRY_KERNEL_SUM, Patch};
use crate::mls::LinearFit;
use crate::neighbours::NeighbourGrid;
use crate::{Kind, Particles, Vector};
use sph_kernels::Kernel;

/// The corrected reading of `patch` (Pa in 3D, N/m in 2D): see the [module
/// documentation](self).
pub(super) fn reading<V: Vector, K: Kernel<V>>(
    grid: &NeighbourGrid<V>,
    particles: &Particles<V>,
    kernel: &K,
    patch: &Patch<V>,
    gravity: V,
    rho0: f64,
) -> f64 {
    let h = grid.h();
    let lift = patch.face.normal::<V>() * h;
    let (mut sum, mut points) = (0.0, 0);
    patch.for_each_point(patch.side / 2.0, patch.cell / 2.0, -h, |x_s, _| {
        if let Some(p) = linear_fit(grid, particles, kernel, x_s) {
            sum += p + rho0 * gravity.dot(lift);
        }
        points += 1;
    });
    sum / points as f64
}

/// The value at `x` of the linear MLS fit of the fluid pressure, `None` if dry.
fn linear_fit<V: Vector, K: Kernel<V>>(
    grid: &NeighbourGrid<V>,
    particles: &Particles<V>,
    kernel: &K,
    x: V,
) -> Option<f64> {
    let mut fit = LinearFit::new::<V>(grid.h());
    grid.for_each_neighbour_of_point(x, |j, r, r2| {
        if particles.kind[j] == Kind::Fluid {
            let weight = particles.mass[j] / particles.density[j] * kernel.w(r2.sqrt());
            fit.add(weight, -r, particles.pressure[j]);
        }
    });
    (fit.weight() >= DRY_KERNEL_SUM).then(|| fit.value())
}
