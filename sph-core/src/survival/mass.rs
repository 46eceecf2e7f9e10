//! Particle masses: the lattice mass beside the shortcuts that libraries use.
//! (Skeleton: to be written.)

use crate::Params;

/// A rule that gives a particle mass from the spacing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MassShortcut {
    /// `rho0 / sum_j W(r_ij)` over the lattice: an interior lattice particle has exactly rho0.
    Lattice,
    /// `rho0 dx^D`.
    Volume,
    /// `0.8 rho0 dx^D`.
    ReducedVolume,
}

/// A mass by one rule, against the lattice mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassEstimate {
    /// The rule.
    pub rule: MassShortcut,
    /// The mass (kg; kg/m in 2D).
    pub mass: f64,
    /// Over the lattice mass.
    pub over_lattice: f64,
    /// `m W(0) / rho0` with the density kernel.
    pub self_ratio: f64,
}

/// The mass by every rule for `params` at spacing `dx` in `dim` dimensions.
pub fn mass_estimates(params: &Params, dx: f64, dim: usize) -> Vec<MassEstimate> {
    let _ = (params, dx, dim);
    todo!()
}
