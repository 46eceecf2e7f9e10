//! sph-core: a weakly compressible SPH engine in 2D and 3D.
//!
//! Particles are a plain structure of arrays ([`Particles`]); a [`Solver`] advances them
//! with [`Params`]: density by summation, an equation of state ([`Eos`]), a pressure
//! symmetrisation ([`PressureForm`]), viscosity ([`Viscosity`]), gravity, wall particles or a
//! reflecting box ([`boundary`]), and symplectic Euler or leapfrog. Every pass is parallel in
//! gather form, so results are bit-identical for any number of threads.
//!
//! Re-exports the kernel crate so that every crate names one vector trait and one set of
//! kernels.

pub mod boundary;
pub mod diagnostics;
mod eos;
pub mod forces;
pub mod io;
pub mod lattice;
pub mod neighbours;
pub mod params;
mod particles;
mod pressure;
mod scene;
mod solver;
mod viscosity;

pub use boundary::ReflectingBox;
pub use eos::Eos;
pub use params::{Integrator, ParamError, Params, StepBounds, TimeStep, lattice_mass};
pub use particles::{Kind, Particles, PermuteScratch};
pub use pressure::PressureForm;
pub use scene::{Geometry, Mass, MassRule, Scene, SceneError};
pub use solver::{Solver, StepError, StepReport};
pub use sph_kernels as kernels;
pub use sph_kernels::Vector;
pub use sph_kernels::glam;
pub use viscosity::{Viscosity, ViscousPair};
