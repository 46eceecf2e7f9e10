//! Smoothing-length advice: what a support radius h/dx gives on the ideal lattice.
//!
//! For a kernel set and h/dx: the lattice neighbours within h, the density kernel's lattice
//! sum `sum_j dx^D W_ij` and the pressure kernel's lattice gradient moment (both ideally 1;
//! Check 1 measures them), and the self-contribution ratio `m W(0) / rho0` at the lattice mass
//! (`W(0) / sum_j W_ij`, always below 1 and tending to 1 as h falls to dx, where a particle's
//! support holds only itself) and at the common mass `rho0 dx^D` (`dx^D W(0)`, which crosses
//! the notes' bound 1 at [`volume_mass_crossing`]).
//!
//! Every kernel's `W(0)` is a constant over `h^D` (2D poly6 `4 / (pi h^2)`, spiky
//! `10 / (pi h^2)`, cubic `40 / (7 pi h^2)`, Wendland C2 `7 / (pi h^2)`), so the self ratio at
//! a fixed mass falls as `(dx / h)^D`: sparser particles at a fixed h/dx keep it, a smaller h
//! at a fixed mass raises it.
//!
//! ```
//! use sph_core::kernels::KernelSetName;
//! use sph_core::survival::smoothing::{smoothing_at, smoothing_for_neighbours, volume_mass_crossing};
//! let at_two = smoothing_at(KernelSetName::Cubic, 2, 2.0);
//! assert_eq!(at_two.neighbours, 8); // the 3 x 3 block: (2, 0) lies at r = h, outside
//! assert!(at_two.self_ratio_lattice_mass < 1.0);
//! // The cubic spline's 2D W(0) = 40/(7 pi h^2): rho0 dx^2 breaks the bound below h = 1.349 dx.
//! let crossing = volume_mass_crossing(KernelSetName::Cubic, 2);
//! assert!((crossing - (40.0 / (7.0 * std::f64::consts::PI)).sqrt()).abs() < 1e-12);
//! // About 30 neighbours in 2D: h = sqrt(30 / pi) dx.
//! let advice = smoothing_for_neighbours(KernelSetName::WendlandC2, 2, 30.0);
//! assert!((advice.h_over_dx - (30.0 / std::f64::consts::PI).sqrt()).abs() < 1e-12);
//! ```

use crate::lattice::{gradient_moment, lattice_sum, neighbour_count};
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::{Kernel, KernelSet, KernelSetName, KernelSetVisitor, Vector};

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
    /// `sum_j dx^D W_ij` of the density kernel, self included (ideally 1).
    pub lattice_sum: f64,
    /// The pressure kernel's lattice gradient moment (ideally 1).
    pub gradient_moment: f64,
    /// `m W(0) / rho0` at the lattice mass, `W(0) / sum_j W_ij`.
    pub self_ratio_lattice_mass: f64,
    /// `m W(0) / rho0` at `m = rho0 dx^D`, `dx^D W(0)`.
    pub self_ratio_volume_mass: f64,
}

/// The lattice figures of `kernel_set` at `h_over_dx` in `dim` dimensions (2, or 3 for any
/// other value).
pub fn smoothing_at(kernel_set: KernelSetName, dim: usize, h_over_dx: f64) -> SmoothingAdvice {
    let make = |f: Figures| SmoothingAdvice {
        kernel_set,
        dim,
        h_over_dx,
        neighbours: f.neighbours,
        lattice_sum: f.lattice_sum,
        gradient_moment: f.gradient_moment,
        self_ratio_lattice_mass: f.w0 / f.lattice_sum,
        self_ratio_volume_mass: f.w0,
    };
    make(match dim {
        2 => kernel_set.visit::<DVec2, _>(h_over_dx, AtUnitSpacing),
        _ => kernel_set.visit::<DVec3, _>(h_over_dx, AtUnitSpacing),
    })
}

/// The h/dx whose support holds `neighbours` lattice neighbours on average (`pi (h/dx)^2` in
/// 2D, `(4/3) pi (h/dx)^3` in 3D: the support's volume over a cell's), and its figures.
pub fn smoothing_for_neighbours(
    kernel_set: KernelSetName,
    dim: usize,
    neighbours: f64,
) -> SmoothingAdvice {
    use std::f64::consts::PI;
    let h_over_dx = match dim {
        2 => (neighbours / PI).sqrt(),
        _ => (0.75 * neighbours / PI).cbrt(),
    };
    smoothing_at(kernel_set, dim, h_over_dx)
}

/// The h/dx below which `m = rho0 dx^D` breaks the bound `m W(0) <= rho0`: `C^(1/D)` for the
/// density kernel's `W(0) = C / h^D`.
pub fn volume_mass_crossing(kernel_set: KernelSetName, dim: usize) -> f64 {
    let unit = smoothing_at(kernel_set, dim, 1.0);
    unit.self_ratio_volume_mass.powf(1.0 / dim as f64)
}

/// A kernel set's lattice figures at unit spacing (so h = h/dx).
struct Figures {
    neighbours: usize,
    lattice_sum: f64,
    gradient_moment: f64,
    /// The density kernel's W(0) at unit spacing: `dx^D W(0)`.
    w0: f64,
}

/// Computes [`Figures`] for the visited kernel set.
struct AtUnitSpacing;

impl<V: Vector> KernelSetVisitor<V> for AtUnitSpacing {
    type Output = Figures;
    fn visit<S: KernelSet<V>>(self, set: S) -> Figures {
        let density = set.density();
        let h = density.support();
        Figures {
            neighbours: neighbour_count::<V>(h, 1.0),
            lattice_sum: lattice_sum(&density, 1.0),
            gradient_moment: gradient_moment(&set.pressure(), 1.0),
            w0: density.w(0.0),
        }
    }
}
