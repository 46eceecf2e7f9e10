//! sph-core: a weakly compressible SPH engine in 2D and 3D.
//!
//! Particles are a plain structure of arrays ([`Particles`]); a [`Solver`] advances them
//! with [`Params`]: density by summation, an equation of state ([`Eos`]), a pressure
//! symmetrisation ([`PressureForm`]), viscosity ([`Viscosity`]), gravity, wall particles or a
//! reflecting box ([`boundary`]), and symplectic Euler or leapfrog. Every pass is parallel in
//! gather form, so results are bit-identical for any number of threads. Each particle keeps a
//! stable id across the solver's re-sorts ([`Particles::id`]); [`probes`] samples the fluid's
//! pressure and velocity at fixed points; [`io`] writes states, frame series and probe series.
//!
//! ```
//! use sph_core::{Scene, Solver, glam::DVec2};
//! let scene = Scene::from_toml_str(r#"
//!     dim = 2
//!     spacing = 0.01
//!     end_time = 0.01
//!     [geometry]
//!     kind = "column"
//!     width = [0.1]
//!     height = 0.1
//!     [params]
//!     h = 0.02
//!     rho0 = 1000.0
//!     sound_speed = 20.0
//!     kernel_set = "wendland-c2"
//!     gravity = 9.81
//!     time_step = { kind = "fixed", dt = 1e-4 }
//! "#)?;
//! let mut particles = scene.build::<DVec2>()?;
//! let mut solver = Solver::new(&scene.params)?;
//! while solver.time() < scene.end_time {
//!     solver.step(&mut particles, &scene.params)?;
//! }
//! assert!(solver.steps() >= 100); // 100 steps of 1e-4 s, give or take round-off in the sum
//! // The wall particles hold the fluid up: no fluid particle reaches the floor y = 0.
//! let fluid = (0..particles.len()).filter(|&i| particles.kind[i] == sph_core::Kind::Fluid);
//! assert!(fluid.map(|i| particles.position[i].y).all(|y| y > 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Re-exports the kernel crate so that every crate names one vector trait and one set of
//! kernels.

pub mod boundary;
pub mod continuity;
pub mod diagnostics;
pub mod domain;
mod eos;
pub mod forces;
pub mod geometry;
pub mod incompressible;
pub mod io;
pub mod lattice;
mod mls;
pub mod neighbour_list;
pub mod neighbours;
pub mod params;
mod particles;
pub mod periodic;
mod pressure;
pub mod probes;
pub mod relaxation;
mod scene;
pub mod simulation;
mod solver;
pub mod survival;
mod viscosity;
pub mod warnings;

pub use domain::Domain;
pub use eos::Eos;
pub use geometry::Geometry;
pub use incompressible::{SolveKind, SolveReport};
pub use params::{
    BoundKind, DensityDiffusion, DensityFormulation, Integrator, OnNonConvergence, ParamError,
    Params, PressureSolve, PressureSolver, ReflectingBox, StepBounds, TimeStep, WallTreatment,
    lattice_mass, lattice_neighbours,
};
pub use particles::{Kind, Particles, PermuteScratch};
pub use pressure::PressureForm;
pub use scene::{InitialDensity, Limits, Mass, MassRule, Scene, SceneError, SceneEstimate};
pub use simulation::Simulation;
pub use solver::{
    BlowUpHint, BlowUpQuantity, Solver, Space, StepError, StepReport, bytes_per_particle,
};
pub use sph_kernels as kernels;
pub use sph_kernels::Vector;
pub use sph_kernels::glam;
pub use viscosity::{PairViscosity, Viscosity, ViscousPair};
