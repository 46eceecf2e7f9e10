//! sph-core: the weakly compressible SPH engine (particles, neighbour grid, density,
//! equations of state, forces, boundaries, integrators, scenes and parameters).
//!
//! The engine itself is built on top of the kernel crate; for now this crate re-exports the
//! shared pieces so that every crate names one vector trait and one set of kernels.

pub use sph_kernels as kernels;
pub use sph_kernels::Vector;
pub use sph_kernels::glam;
