//! sph-core: the weakly compressible SPH engine (particles, neighbour grid, density,
//! equations of state, forces, boundaries, integrators, scenes and parameters).
//!
//! Re-exports the kernel crate so that every crate names one vector trait and one set of
//! kernels.

pub mod io;
pub mod neighbours;
mod particles;

pub use particles::{Kind, Particles, PermuteScratch};
pub use sph_kernels as kernels;
pub use sph_kernels::Vector;
pub use sph_kernels::glam;
