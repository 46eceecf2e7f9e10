//! The parameter survival kit: the advice the notes' first section gives for SPH water, as
//! functions that return numbers.
//!
//! - [`mass`]: the lattice mass beside the shortcuts libraries use (`rho0 dx^D`,
//!   `0.8 rho0 dx^D`), and the self contribution `m W(0) / rho0` each gives.
//! - [`calibration`]: the mass for which a scene's settled fluid has a mean density within a
//!   tolerance of rho0 at its sound speed and time step, by a secant iteration over short
//!   settling runs, with every iterate.
//! - [`smoothing`]: the support radius h/dx for a target neighbour count, with the lattice
//!   errors of the kernel check and the self-contribution ratio.
//! - [`sound_speed`]: the sound speed a target density variation needs, what a chosen one
//!   implies, and the time-step bounds.
//! - [`rescale`]: a parameter set mapped to another volume of water, with the particle count
//!   kept (Froude scaling) or the spacing kept.
//! - [`advice`]: a complete parameter set for a volume of water and a particle count, as
//!   `sph-verify advise` prints it.
//!
//! The relaxation phase that the settling runs use is a scene option of its own
//! ([`crate::relaxation`]).

pub mod advice;
pub mod calibration;
pub mod mass;
pub mod rescale;
pub mod smoothing;
pub mod sound_speed;
