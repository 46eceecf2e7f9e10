//! Smoothing-length advice. (Skeleton: to be written.)

use sph_kernels::KernelSetName;

/// What a support radius h/dx gives on the ideal lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothingAdvice {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// 2 or 3.
    pub dim: usize,
    /// h/dx.
    pub h_over_dx: f64,
    /// Lattice neighbours within h (self excluded).
    pub neighbours: usize,
    /// `sum_j dx^D W_ij` of the density kernel (ideally 1).
    pub lattice_sum: f64,
    /// The pressure kernel's lattice gradient moment (ideally 1).
    pub gradient_moment: f64,
    /// `m W(0) / rho0` at the lattice mass, `W(0) / sum_j W_ij`.
    pub self_ratio_lattice_mass: f64,
    /// `m W(0) / rho0` at `m = rho0 dx^D`, `dx^D W(0)`.
    pub self_ratio_volume_mass: f64,
}

/// The lattice figures of `kernel_set` at `h_over_dx` in `dim` dimensions.
pub fn smoothing_at(kernel_set: KernelSetName, dim: usize, h_over_dx: f64) -> SmoothingAdvice {
    let _ = (kernel_set, dim, h_over_dx);
    todo!()
}

/// The h/dx whose support holds `neighbours` lattice neighbours on average, and its figures.
pub fn smoothing_for_neighbours(
    kernel_set: KernelSetName,
    dim: usize,
    neighbours: f64,
) -> SmoothingAdvice {
    let _ = (kernel_set, dim, neighbours);
    todo!()
}

/// The h/dx below which `m = rho0 dx^D` breaks the bound `m W(0) <= rho0`.
pub fn volume_mass_crossing(kernel_set: KernelSetName, dim: usize) -> f64 {
    let _ = (kernel_set, dim);
    todo!()
}
