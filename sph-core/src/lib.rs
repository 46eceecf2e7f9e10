//! sph-core: a weakly compressible SPH engine in 2D and 3D, with implicit pressure solvers
//! (IISPH, DFSPH).
//!
//! Start from five types:
//! - [`Scene`]: a scene file (TOML) or a scene built in code: geometry, [`Params`], probes,
//!   relaxation, domain;
//! - [`Simulation`]: the run of a scene in its dimension, which owns the parameters, the
//!   particles and the solver: [`relax`](Simulation::relax), [`step`](Simulation::step),
//!   [`run_until`](Simulation::run_until);
//! - [`simulation::Observer`]: what watches a run, after every step: frames for ParaView
//!   ([`simulation::FrameWriter`]), probe series ([`simulation::ProbeLog`]), statistics
//!   ([`simulation::RunStatistics`]), or a closure ([`simulation::every_step`]);
//! - [`Params`]: the scheme: kernel set, pressure form, equation of state, viscosity, walls,
//!   solver, time step;
//! - [`Particles`]: the state, a structure of arrays, each particle with a stable id.
//!
//! [`simulation::Run`] is a run in a dimension known at compile time (its particles typed as
//! [`glam::DVec2`] or [`glam::DVec3`]); [`Solver`] is the stepper inside it. Every pass is
//! parallel in gather form, so results are bit-identical for any number of threads.
//!
//! ```
//! use sph_core::{Kind, Scene, Simulation, simulation::RunStatistics};
//!
//! let scene = Scene::from_toml_str(r#"
//!     dim = 2
//!     spacing = 0.01
//!     end_time = 0.05
//!     [geometry]
//!     kind = "dam-break"
//!     fluid = [0.1, 0.2]
//!     tank = [0.4, 0.3]
//!     [params]
//!     h = 0.02
//!     rho0 = 1000.0
//!     sound_speed = 20.0
//!     kernel_set = "wendland-c2"
//!     gravity = 9.81
//!     time_step = { kind = "adaptive", max_dt = 1e-3 }
//! "#)?;
//! let mut simulation = Simulation::new(&scene)?;
//! let mut statistics = RunStatistics::default();
//! simulation.run_until(scene.end_time, &mut statistics)?;
//! assert!(simulation.time() >= 0.05 && statistics.steps == simulation.steps());
//! // The wall particles hold the water up: no fluid particle reaches the floor y = 0.
//! let fluid = (0..simulation.len()).map(|i| simulation.particle(i)).filter(|p| p.kind == Kind::Fluid);
//! assert!(fluid.map(|p| p.position[1]).all(|y| y > 0.0));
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
mod forces;
pub mod geometry;
pub mod incompressible;
pub mod io;
pub mod lattice;
mod mls;
mod neighbour_list;
pub mod neighbours;
/// Pass-level building blocks, for benchmarks and for checks that measure one pass: the
/// fluid's neighbour lists and the force passes over them. A run needs none of them
/// ([`Simulation`] steps them all).
pub mod passes {
    pub use crate::forces::{ForcePasses, gravity, pressure_pass};
    pub use crate::neighbour_list::{CHUNK, NeighbourList, PairLists};
}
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
