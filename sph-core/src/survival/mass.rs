//! Particle masses: the lattice mass beside the shortcuts that libraries use.
//!
//! - **Lattice**: `m = rho0 / sum_j W(r_ij)` over the ideal lattice, self included
//!   ([`crate::lattice_mass`]): an interior lattice particle has exactly rho0.
//! - **Volume**: `m = rho0 dx^D`, each particle the mass of its lattice cell (DualSPHysics'
//!   and PySPH's usual set-up). Its density on the lattice is rho0 times the kernel's lattice
//!   sum, which differs from 1 by the discretisation (Check 1: up to 27 % for spiky at
//!   h = 2 dx).
//! - **Reduced volume**: `m = 0.8 rho0 dx^D` (SPlisHSPlasH's `FluidModel::initMasses`, "mass
//!   is slightly reduced to prevent pressure at the beginning of the simulation", with the
//!   particle diameter 2r as the spacing).
//!
//! ```
//! use sph_core::{Params, survival::mass::{MassShortcut, mass_estimates}};
//! use sph_core::kernels::KernelSetName;
//! let params = Params { h: 0.02, kernel_set: KernelSetName::WendlandC2, ..Params::default() };
//! let masses = mass_estimates(&params, 0.01, 2);
//! assert_eq!(masses[0].rule, MassShortcut::Lattice);
//! assert_eq!(masses[0].over_lattice, 1.0);
//! let volume = masses[1];
//! assert!((volume.mass - 1000.0 * 0.01 * 0.01).abs() < 1e-15);
//! // Every rule respects the bound m W(0) <= rho0 at h = 2 dx.
//! assert!(masses.iter().all(|m| m.self_ratio < 1.0));
//! ```

use crate::Params;
use sph_kernels::glam::{DVec2, DVec3};

/// SPlisHSPlasH's factor on `rho0 dx^D`.
pub const REDUCED_VOLUME_FACTOR: f64 = 0.8;

/// A rule that gives a particle mass from the spacing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MassShortcut {
    /// `rho0 / sum_j W(r_ij)` over the lattice: an interior lattice particle has exactly rho0.
    Lattice,
    /// `rho0 dx^D`.
    Volume,
    /// `0.8 rho0 dx^D` ([`REDUCED_VOLUME_FACTOR`]).
    ReducedVolume,
}

impl MassShortcut {
    /// Every rule, in report order.
    pub const ALL: [MassShortcut; 3] = [
        MassShortcut::Lattice,
        MassShortcut::Volume,
        MassShortcut::ReducedVolume,
    ];

    /// The rule's name in reports.
    pub const fn as_str(self) -> &'static str {
        match self {
            MassShortcut::Lattice => "lattice",
            MassShortcut::Volume => "rho0 dx^D",
            MassShortcut::ReducedVolume => "0.8 rho0 dx^D",
        }
    }
}

/// A mass by one rule, against the lattice mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassEstimate {
    /// The rule.
    pub rule: MassShortcut,
    /// The mass (kg; kg/m in 2D).
    pub mass: f64,
    /// Over the lattice mass: the density an interior lattice particle starts with, over rho0.
    pub over_lattice: f64,
    /// `m W(0) / rho0` with the density kernel (the bound is 1).
    pub self_ratio: f64,
}

/// The mass by every rule ([`MassShortcut::ALL`]) for `params` at spacing `dx` in `dim`
/// dimensions (2 or 3; anything else counts as 3).
pub fn mass_estimates(params: &Params, dx: f64, dim: usize) -> Vec<MassEstimate> {
    let (lattice, w0) = match dim {
        2 => (
            params.lattice_mass::<DVec2>(dx),
            params.density_kernel_at_zero::<DVec2>(),
        ),
        _ => (
            params.lattice_mass::<DVec3>(dx),
            params.density_kernel_at_zero::<DVec3>(),
        ),
    };
    let volume = params.rho0 * dx.powi(dim as i32);
    MassShortcut::ALL
        .iter()
        .map(|&rule| {
            let mass = match rule {
                MassShortcut::Lattice => lattice,
                MassShortcut::Volume => volume,
                MassShortcut::ReducedVolume => REDUCED_VOLUME_FACTOR * volume,
            };
            MassEstimate {
                rule,
                mass,
                over_lattice: mass / lattice,
                self_ratio: mass * w0 / params.rho0,
            }
        })
        .collect()
}
