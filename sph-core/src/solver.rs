//! One explicit WCSPH step: neighbours, density, equation of state, wall pressure, forces,
//! time-step choice, integration, blow-up detection.
//!
//! Every pass is in gather form: particle i sums over its own neighbours and writes only its
//! own entries, so the passes run in parallel with rayon and give bit-identical results for
//! any number of threads. The solver owns only scratch buffers (grid, permutation), which
//! reach their size on the first step: later steps do not allocate.
//!
//! A solver made [`with_periodic_box`](Solver::with_periodic_box) finds minimum-image
//! neighbours across the box's periodic faces (every pass takes `r_ij` from the grid) and
//! wraps the fluid's positions back into the box after each drift; without a box every step
//! is what it was, bit for bit.

use crate::continuity::{ContinuityForm, advance_density, density_rate_pass};
use crate::forces::{ForcePasses, Forces};
use crate::incompressible::{Implicit, ImplicitPasses, SolveKind, SolveReport, Stage};
use crate::neighbours::{GridError, NeighbourGrid};
use crate::params::{
    BoundKind, DensityFormulation, Integrator, OnNonConvergence, ParamError, Params,
    PressureSolver, StepBounds, TimeStep,
};
use crate::periodic::PeriodicBox;
use crate::{Domain, Eos, Kind, Particles, PermuteScratch, Vector};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use sph_kernels::{KernelSet, KernelSetVisitor};

/// About how many bytes a particle takes in a run of dimension `dim`, for the memory estimate
/// of a scene: its arrays in [`Particles`] (three vectors of D f64, three f64, a kind, a u32
/// id), the permutation scratch (a vector, an f64, two flags, an id), the neighbour grid's
/// per-particle arrays (key, sorted index, rank, a sorted position) and its cell table (the
/// dense layout keeps up to 8 cells of 8 bytes per particle), the neighbour lists (two
/// position copies, a slot end and a flag, and a u32 per listed neighbour: about 13 in 2D and
/// 34 in 3D at h = 2 dx, in buffers that growth by doubling leaves 1 to 2 times full, counted
/// as 1.5) and the force scratch (pressure factor, 1/rho, the wall state): 358 bytes in 2D,
/// 540 in 3D.
pub const fn bytes_per_particle(dim: usize) -> usize {
    let vector = 8 * dim;
    let particles = 3 * vector + 3 * 8 + 1 + 4;
    let permute = vector + 8 + 2 + 4;
    let grid = 3 * 8 + vector + 8 * 8;
    let listed = if dim == 2 { 13 } else { 34 };
    let lists = 2 * vector + 4 + 1 + 4 * listed * 3 / 2;
    let forces = 2 * 8 + 16;
    particles + permute + grid + lists + forces
}

/// A step that could not be taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// A fixed dt exceeded the stable bound during the run.
    #[error(
        "step {step}: dt = {dt} s exceeds the stable bound {bound:.3e} s ({limit}); lower dt, \
         use an adaptive step, or set time_step.allow_unstable = true"
    )]
    TimeStepTooLarge {
        /// The step number.
        step: u64,
        /// The fixed step.
        dt: f64,
        /// The bound.
        bound: f64,
        /// Which bound.
        limit: &'static str,
    },
    /// The simulation blew up.
    #[error(
        "blow-up at step {step} (t = {time:.4e} s): particle id {id} (index {particle}) at {} has {quantity}; {hint}",
        Sci3(position)
    )]
    BlowUp {
        /// The step number.
        step: u64,
        /// Simulation time (s).
        time: f64,
        /// Index of the particle in the current (cell-sorted) order.
        particle: usize,
        /// Its stable id ([`Particles::id`]), the one the frames carry.
        id: u32,
        /// Its position, as far as it is known.
        position: [f64; 3],
        /// What went bad, with its value and the bound it crossed.
        quantity: BlowUpQuantity,
        /// What to change, from the state the run was in.
        hint: BlowUpHint,
    },
    /// The stable step bound is zero, infinite, NaN or below the adaptive step's `min_dt`:
    /// time would stop advancing.
    #[error(
        "step {step}: the stable time step {bound:.3e} s ({limit}) is {}; {cause}",
        if bound.is_finite() && *bound > 0.0 { format!("below time_step.min_dt = {min_dt:.3e} s") }
        else { "not a positive finite number".to_owned() }
    )]
    StepCollapsed {
        /// The step that could not be taken.
        step: u64,
        /// The smallest bound (s).
        bound: f64,
        /// Which bound it is.
        limit: &'static str,
        /// The smallest step allowed (s).
        min_dt: f64,
        /// What made the bound collapse and what to change.
        cause: String,
    },
    /// More fluid particles left the domain than it allows ([`Domain`]).
    #[error(
        "step {step} (t = {time:.4e} s): {excluded} of the {fluid} fluid particles ({:.3} %) have left the domain {} to {}, more than its max_excluded_fraction = {limit}: the water is leaving the tank (raise its walls, enlarge [domain], or raise domain.max_excluded_fraction)",
        100.0 * *excluded as f64 / (*fluid).max(1) as f64, Sci3(&domain.min), Sci3(&domain.max)
    )]
    TooManyExcluded {
        /// The step number.
        step: u64,
        /// Simulation time (s).
        time: f64,
        /// Fluid particles excluded so far.
        excluded: u64,
        /// Fluid particles at the first step.
        fluid: usize,
        /// The allowed fraction.
        limit: f64,
        /// The domain.
        domain: Domain,
    },
    /// There is no fluid to simulate.
    #[error("the scene has no fluid particles: add a fluid block")]
    NoFluid,
    /// An implicit pressure solve reached its iteration limit above its tolerance, with
    /// `pressure_solve.on_non_convergence = "error"`.
    #[error(
        "step {step} (t = {time:.4e} s): the {solve} solve left a mean error of {error:.3e} \
         after {iterations} iterations, above its tolerance {tolerance:.3e}; raise \
         pressure_solve.max_iterations, lower cfl or max_dt, or set \
         pressure_solve.on_non_convergence = \"warn\" to go on"
    )]
    PressureSolve {
        /// The step number.
        step: u64,
        /// Simulation time at the start of the step (s).
        time: f64,
        /// Which solve.
        solve: SolveKind,
        /// Iterations taken.
        iterations: u32,
        /// The mean error left.
        error: f64,
        /// The tolerance.
        tolerance: f64,
    },
}

/// The quantity that marked a blow-up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BlowUpQuantity {
    /// A position component is NaN or infinite.
    NonFinitePosition(f64),
    /// A velocity component is NaN or infinite.
    NonFiniteVelocity(f64),
    /// The density is NaN or infinite.
    NonFiniteDensity(f64),
    /// The speed (m/s) is above the limit (m/s), `max_speed`.
    Speed {
        /// The particle's speed (m/s).
        speed: f64,
        /// The limit (m/s).
        limit: f64,
    },
    /// The mean `|rho/rho0 - 1|` over the fluid is above `max_density_error`; the particle
    /// named is the one with the largest error.
    MeanDensityError {
        /// The particle's `rho/rho0`.
        ratio: f64,
        /// The mean error over the fluid.
        mean: f64,
        /// The limit.
        limit: f64,
    },
}

impl std::fmt::Display for BlowUpQuantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::NonFinitePosition(c) => write!(f, "a position component of {c}"),
            Self::NonFiniteVelocity(c) => write!(f, "a velocity component of {c}"),
            Self::NonFiniteDensity(rho) => write!(f, "density {rho}"),
            Self::Speed { speed, limit } => {
                let (speed, limit) = distinct(speed, limit);
                write!(f, "speed {speed} m/s, above max_speed = {limit} m/s")
            }
            Self::MeanDensityError { ratio, mean, limit } => {
                let (mean, limit) = distinct(mean, limit);
                write!(
                    f,
                    "rho/rho0 = {ratio:.3e}, the largest error, and the mean |rho/rho0 - 1| over \
                     the fluid is {mean}, above max_density_error = {limit}"
                )
            }
        }
    }
}

/// What to change after a blow-up, chosen from the state the run was in; the first that
/// applies, in the order of the variants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BlowUpHint {
    /// A wall particle's density is zero or not finite: the Tait inverse clamps it to 0 when
    /// the extrapolated wall pressure is below `-rho0 c^2 / gamma`, i.e. the fluid beside it is
    /// far below rho0, which a mass far below the lattice mass gives from the start.
    WallDensityClamped {
        /// The wall particle.
        particle: usize,
        /// Mean `rho/rho0` of the fluid.
        fluid_density_ratio: f64,
    },
    /// A fixed dt above the stable bound (run with `allow_unstable = true`).
    TimeStepAboveBound {
        /// The fixed step (s).
        dt: f64,
        /// The bound at the last healthy step (s).
        bound: f64,
        /// Which bound.
        limit: BoundKind,
    },
    /// The fluid moved faster than the sound speed at the last healthy step: the weakly
    /// compressible model needs c of about 10 times the flow speed.
    SoundSpeedBelowFlow {
        /// The largest fluid speed at the last healthy step (m/s).
        speed: f64,
        /// The sound speed (m/s).
        sound_speed: f64,
    },
    /// None of the above: the step or the damping is too small for the flow.
    General,
}

impl std::fmt::Display for BlowUpHint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::WallDensityClamped {
                particle,
                fluid_density_ratio,
            } => write!(
                f,
                "wall particle {particle} has density 0: the Tait inverse clamps it when the \
                 fluid beside the wall is far below rho0 (the fluid's mean rho/rho0 is \
                 {fluid_density_ratio:.3}); use mass = \"lattice\" or a mass closer to it, or the \
                 linear EOS"
            ),
            Self::TimeStepAboveBound { dt, bound, limit } => write!(
                f,
                "the fixed dt = {dt:.3e} s is {:.3} times the stable bound {bound:.3e} s ({}): \
                 lower dt or use an adaptive step",
                dt / bound,
                limit.formula()
            ),
            Self::SoundSpeedBelowFlow { speed, sound_speed } => write!(
                f,
                "the fluid moved at {speed:.3e} m/s, faster than sound_speed = {sound_speed:.3e} m/s: \
                 raise sound_speed to about 10 times the flow speed ({:.3e} m/s)",
                10.0 * speed
            ),
            Self::General => write!(f, "lower dt (or cfl) or raise viscosity"),
        }
    }
}

/// `a` and `b` in scientific notation with the fewest digits (at least 4) that tell them apart,
/// so that a value just above its limit does not print as equal to it.
fn distinct(a: f64, b: f64) -> (String, String) {
    let at = |digits: usize| (format!("{a:.digits$e}"), format!("{b:.digits$e}"));
    (3..17)
        .map(at)
        .find(|(a, b)| a != b)
        .unwrap_or_else(|| at(16))
}

/// Three numbers in scientific notation, `(x, y, z)`.
struct Sci3<'a>(&'a [f64; 3]);

impl std::fmt::Display for Sci3<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, z] = self.0;
        write!(f, "({x:.4e}, {y:.4e}, {z:.4e})")
    }
}

/// What a step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The step number (1 for the first).
    pub step: u64,
    /// The step size taken (s).
    pub dt: f64,
    /// Simulation time after the step (s).
    pub time: f64,
    /// The bounds at the start of the step.
    pub bounds: StepBounds,
    /// What the implicit solves did (`None` for WCSPH).
    pub solve: Option<SolveReport>,
}

/// Advances particles in time. Holds only the neighbour grid and scratch buffers.
///
/// The solver assumes that particles change only through [`Solver::step`]; after changing
/// them yourself, call [`Solver::invalidate`] (the leapfrog integrator reuses the forces of the
/// previous step's end).
///
/// After the first step, a step allocates nothing (tested with a counting allocator). Rayon
/// itself allocates a small block per 63 jobs sent into its pool from a thread outside it;
/// step from inside `ThreadPool::install` to avoid even that.
#[derive(Debug, Clone)]
pub struct Solver<V> {
    grid: NeighbourGrid<V>,
    scratch: PermuteScratch<V>,
    passes: ForcePasses<V>,
    /// The implicit solvers' scratch and warm starts.
    implicit: ImplicitPasses<V>,
    /// `d rho/dt` of every particle (continuity density).
    density_rate: Vec<f64>,
    /// The densities at the start of a density update that is iterated.
    density_start: Vec<f64>,
    /// Fluid particles leave the run outside it ([`Domain`]).
    domain: Option<Domain>,
    /// The particles a step keeps when some left the domain.
    kept: Vec<usize>,
    /// Fluid particles excluded so far.
    excluded: u64,
    /// Fluid particles at the first step (the base of the excluded fraction).
    initial_fluid: Option<usize>,
    step: u64,
    time: f64,
    forces_current: bool,
}

/// The dimensions the engine runs in: 2D ([`DVec2`]) and 3D ([`DVec3`]).
///
/// A step is compiled once, here in sph-core, for each of them: crates that step a
/// [`Solver`] link these two copies instead of compiling the engine again for themselves
/// (a generic function is compiled in every crate that names it with a type). The trait is
/// sealed: the engine is only built for these two.
pub trait Space: Vector + sealed::Sealed {
    /// [`Solver::step`] in this dimension.
    #[doc(hidden)]
    fn step(
        solver: &mut Solver<Self>,
        particles: &mut Particles<Self>,
        params: &Params,
    ) -> Result<StepReport, StepError>;

    /// [`Solver::compute_forces`] in this dimension.
    #[doc(hidden)]
    fn compute_forces(solver: &mut Solver<Self>, particles: &mut Particles<Self>, params: &Params);
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::DVec2 {}
    impl Sealed for super::DVec3 {}
}

macro_rules! space {
    ($vector:ty) => {
        impl Space for $vector {
            fn step(
                solver: &mut Solver<Self>,
                particles: &mut Particles<Self>,
                params: &Params,
            ) -> Result<StepReport, StepError> {
                solver.step_in_place(particles, params)
            }

            fn compute_forces(
                solver: &mut Solver<Self>,
                particles: &mut Particles<Self>,
                params: &Params,
            ) {
                solver.compute_forces_in_place(particles, params);
            }
        }
    };
}
space!(DVec2);
space!(DVec3);

impl<V: Space> Solver<V> {
    /// Takes one step with the parameters' integrator and step-size rule.
    pub fn step(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
    ) -> Result<StepReport, StepError> {
        V::step(self, particles, params)
    }

    /// Computes density (by summation; a continuity density is kept as it is), pressure and
    /// acceleration of every particle for the current positions and velocities, without
    /// moving anything.
    /// With an implicit solver: the neighbours and densities, and the non-pressure
    /// accelerations (the pressures are those of the last solve).
    pub fn compute_forces(&mut self, particles: &mut Particles<V>, params: &Params) {
        V::compute_forces(self, particles, params);
    }
}

impl<V: Vector> Solver<V> {
    /// A solver for support radius `params.h`, after checking the parameters.
    pub fn new(params: &Params) -> Result<Self, ParamError> {
        params.validate(V::DIM)?;
        Ok(Self {
            grid: NeighbourGrid::new(params.h),
            scratch: PermuteScratch::default(),
            passes: ForcePasses::default(),
            implicit: ImplicitPasses::default(),
            density_rate: Vec::new(),
            density_start: Vec::new(),
            domain: None,
            kept: Vec::new(),
            excluded: 0,
            initial_fluid: None,
            step: 0,
            time: 0.0,
            forces_current: false,
        })
    }

    /// The same solver in the domain `domain`: after every drift, fluid particles outside it
    /// are removed from the particle arrays (see [`crate::domain`]), and a step after which
    /// more than its `max_excluded_fraction` of the fluid has left is
    /// [`StepError::TooManyExcluded`].
    ///
    /// ```
    /// use sph_core::{Domain, Kind, Params, Particles, Solver, glam::DVec2};
    /// // Two lone particles: no density limit (their density is far below rho0).
    /// let params = Params { h: 0.1, gravity: 0.0, max_density_error: Some(1e9), ..Params::default() };
    /// let mut particles = Particles::<DVec2>::new();
    /// particles.push(Kind::Fluid, DVec2::new(0.5, 0.5), DVec2::ZERO, 1.0, 1000.0);
    /// particles.push(Kind::Fluid, DVec2::new(0.99, 0.5), DVec2::new(50.0, 0.0), 1.0, 1000.0);
    /// let domain = Domain::new([0.0; 3], [1.0, 1.0, 0.0], 0.5);
    /// let mut solver = Solver::new(&params)?.with_domain(domain);
    /// solver.step(&mut particles, &params)?;
    /// assert_eq!((particles.len(), particles.id[0], solver.excluded()), (1, 0, 1));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn with_domain(mut self, domain: Domain) -> Self {
        self.domain = Some(domain);
        self
    }

    /// The domain, if the solver has one.
    pub fn domain(&self) -> Option<&Domain> {
        self.domain.as_ref()
    }

    /// Fluid particles excluded so far (they left the domain).
    pub fn excluded(&self) -> u64 {
        self.excluded
    }

    /// The same solver in the periodic box `domain`: neighbours are found across its periodic
    /// faces by minimum image, and fluid particles that leave through one face come back
    /// through the opposite one ([`PeriodicBox::wrap`] after each drift). Wall particles are
    /// not moved. [`GridError::Periodic`] if a periodic axis is shorter than 2 h.
    ///
    /// ```
    /// use sph_core::{Params, Solver, glam::DVec2, periodic::PeriodicBox};
    /// let params = Params { h: 0.1, ..Params::default() };
    /// let unit = PeriodicBox::new(DVec2::ZERO, DVec2::ONE)?;
    /// let solver = Solver::<DVec2>::new(&params)?.with_periodic_box(unit)?;
    /// assert_eq!(solver.periodic_box(), Some(&unit));
    /// // A box shorter than two support radii would let one particle be a neighbour twice.
    /// let small = PeriodicBox::new(DVec2::ZERO, DVec2::splat(0.15))?;
    /// assert!(Solver::<DVec2>::new(&params)?.with_periodic_box(small).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn with_periodic_box(mut self, domain: PeriodicBox<V>) -> Result<Self, GridError> {
        self.grid = NeighbourGrid::new(self.grid.h()).with_periodic_box(domain)?;
        self.forces_current = false;
        Ok(self)
    }

    /// The periodic box, if the solver has one.
    pub fn periodic_box(&self) -> Option<&PeriodicBox<V>> {
        self.grid.periodic_box()
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Simulation time so far (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Tests only: the implicit solvers' walls carry no pressure of their own (see
    /// `WallPressures::silent`).
    #[cfg(test)]
    pub(crate) fn silence_walls(&mut self) {
        self.implicit.silence_walls();
    }

    /// Tests only: DFSPH's divergence solve warm-started everywhere, as before (see
    /// `ImplicitPasses::warm_start_everywhere`).
    #[cfg(test)]
    pub(crate) fn warm_start_everywhere(&mut self) {
        self.implicit.warm_start_everywhere();
    }

    /// Starts the clock again at step 0, time 0 (the run proper after a relaxation phase,
    /// [`crate::relaxation`]); the stored forces are marked stale.
    pub fn restart_clock(&mut self) {
        self.step = 0;
        self.time = 0.0;
        self.forces_current = false;
    }

    /// Marks the stored forces as stale, after the particles were changed from outside.
    pub fn invalidate(&mut self) {
        self.forces_current = false;
    }

    /// [`Solver::compute_forces`] for any vector type ([`Space`] compiles it per dimension).
    fn compute_forces_in_place(&mut self, particles: &mut Particles<V>, params: &Params) {
        if params.solver.is_implicit() {
            self.refresh_implicit(particles, params);
            self.implicit_stage(particles, params, Stage::NonPressure);
        } else {
            self.compute_forces_advancing(particles, params, 0.0);
        }
    }

    /// [`compute_forces`](Self::compute_forces), with a continuity density first advanced by
    /// `density_dt` at the current positions and velocities (the second half of a leapfrog
    /// drift, which needs the grid of the new positions that the forces build anyway).
    fn compute_forces_advancing(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
        density_dt: f64,
    ) {
        if params.reorder_interval > 0 && self.step % params.reorder_interval as u64 == 0 {
            self.grid.par_build(&particles.position);
            particles.permute(self.grid.sort_order(), &mut self.scratch);
        }
        self.grid.par_build(&particles.position);
        if density_dt != 0.0 {
            self.advance_density_to_end(particles, params, density_dt);
        }
        self.passes.find_neighbours(&self.grid, particles);
        let forces = Forces {
            passes: &mut self.passes,
            particles,
            params,
        };
        params.kernel_set.visit::<V, _>(params.h, forces);
        self.forces_current = true;
    }

    /// [`Solver::step`] for any vector type ([`Space`] compiles it per dimension).
    fn step_in_place(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
    ) -> Result<StepReport, StepError> {
        let fluid = particles.fluid_count();
        if fluid == 0 {
            return Err(StepError::NoFluid);
        }
        if self.domain.is_some() && self.initial_fluid.is_none() {
            self.initial_fluid = Some(fluid);
            self.kept.reserve(particles.len());
        }
        if params.solver.is_implicit() {
            return self.implicit_step(particles, params);
        }
        if !self.forces_current || params.integrator == Integrator::SymplecticEuler {
            self.compute_forces_in_place(particles, params);
        }
        let extremes = Extremes::of(particles);
        let bounds = params.step_bounds(V::DIM, extremes.speed, extremes.acceleration);
        let dt = self.choose_dt(particles, params, &bounds, &extremes)?;
        // The state at the start of the step passed the checks: the hint of a blow-up in this
        // step is read from it.
        let hint = |particles: &Particles<V>| blow_up_hint(particles, params, &bounds, &extremes);
        // A continuity density moves with the positions (it is a function of them for
        // summation density): symplectic Euler advances both with the new velocity at the
        // old positions; leapfrog's drift advances it by the trapezoidal rule along the
        // drift, with the half-step velocity at the old and at the new positions (and, where
        // the rate depends on the densities, at the new densities by one fixed-point
        // iteration), which keeps the step of second order.
        let continuity = params.density == DensityFormulation::Continuity;
        match params.integrator {
            Integrator::SymplecticEuler => {
                kick(particles, dt);
                if continuity {
                    self.advance_density(particles, params, dt);
                }
                drift(particles, params, self.grid.periodic_box(), dt);
                self.exclude_outside(particles, params, dt)?;
                self.forces_current = false;
            }
            Integrator::Leapfrog => {
                kick(particles, 0.5 * dt);
                if continuity {
                    self.advance_density(particles, params, 0.5 * dt);
                }
                drift(particles, params, self.grid.periodic_box(), dt);
                self.exclude_outside(particles, params, dt)?;
                // Check before the forces are evaluated on a state that may be broken.
                check_blow_up(particles, params, self.step + 1, self.time + dt, hint)?;
                let density_dt = if continuity { 0.5 * dt } else { 0.0 };
                self.compute_forces_advancing(particles, params, density_dt);
                kick(particles, 0.5 * dt);
            }
        }
        self.step += 1;
        self.time += dt;
        check_blow_up(particles, params, self.step, self.time, hint)?;
        Ok(StepReport {
            step: self.step,
            dt,
            time: self.time,
            bounds,
            solve: None,
        })
    }

    /// One step of an implicit solver: non-pressure kick, the density solve, drift, the
    /// neighbours and densities of the new positions (kept for the next step), and for DFSPH
    /// the divergence-free solve on them.
    fn implicit_step(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
    ) -> Result<StepReport, StepError> {
        if !self.forces_current {
            self.refresh_implicit(particles, params);
        }
        self.implicit_stage(particles, params, Stage::NonPressure);
        let extremes = Extremes::of(particles);
        let bounds = params.step_bounds(V::DIM, extremes.speed, extremes.acceleration);
        let dt = self.choose_dt(particles, params, &bounds, &extremes)?;
        let hint = |particles: &Particles<V>| blow_up_hint(particles, params, &bounds, &extremes);
        let settings = params.pressure_solve;
        kick(particles, dt);
        let (iterations, density_error) =
            self.implicit_stage(particles, params, Stage::Density(dt));
        let density_converged = density_error <= settings.density_tolerance;
        if !density_converged {
            self.non_convergence(params, SolveKind::Density, iterations, density_error)?;
        }
        drift(particles, params, self.grid.periodic_box(), dt);
        self.exclude_outside(particles, params, dt)?;
        // The neighbours and densities of the new positions, for the blow-up check (a
        // broken state stops here, before a solve iterates on it) and the next step.
        self.refresh_implicit(particles, params);
        check_blow_up(particles, params, self.step + 1, self.time + dt, hint)?;
        let (divergence_iterations, divergence_error) = if params.solver == PressureSolver::Dfsph {
            self.implicit_stage(particles, params, Stage::Divergence(dt))
        } else {
            (0, 0.0)
        };
        // A divergence solve turned off (`max_divergence_iterations = 0`) reports its
        // error but is not judged by it.
        let divergence_converged = divergence_error <= settings.divergence_tolerance
            || settings.max_divergence_iterations == 0;
        if !divergence_converged {
            let error = divergence_error;
            self.non_convergence(params, SolveKind::Divergence, divergence_iterations, error)?;
        }
        self.step += 1;
        self.time += dt;
        if params.solver == PressureSolver::Dfsph {
            check_blow_up(particles, params, self.step, self.time, hint)?;
        }
        Ok(StepReport {
            step: self.step,
            dt,
            time: self.time,
            bounds,
            solve: Some(SolveReport {
                iterations,
                density_error,
                divergence_iterations,
                divergence_error,
                converged: density_converged && divergence_converged,
            }),
        })
    }

    /// [`StepError::PressureSolve`] for a solve that did not converge, unless the scene asks
    /// only for the report.
    fn non_convergence(
        &self,
        params: &Params,
        solve: SolveKind,
        iterations: u32,
        error: f64,
    ) -> Result<(), StepError> {
        let settings = params.pressure_solve;
        if settings.on_non_convergence == OnNonConvergence::Warn {
            return Ok(());
        }
        let tolerance = match solve {
            SolveKind::Density => settings.density_tolerance,
            SolveKind::Divergence => settings.divergence_tolerance,
        };
        Err(StepError::PressureSolve {
            step: self.step + 1,
            time: self.time,
            solve,
            iterations,
            error,
            tolerance,
        })
    }

    /// Neighbours, densities and the solvers' diagonal at the current positions, re-sorting
    /// the particles (and the stored pressures) first when due.
    fn refresh_implicit(&mut self, particles: &mut Particles<V>, params: &Params) {
        if params.reorder_interval > 0 && self.step % params.reorder_interval as u64 == 0 {
            self.grid.par_build(&particles.position);
            particles.permute(self.grid.sort_order(), &mut self.scratch);
            self.implicit
                .permute(self.grid.sort_order(), particles.len());
        }
        self.grid.par_build(&particles.position);
        self.passes.find_neighbours(&self.grid, particles);
        self.implicit_stage(particles, params, Stage::Prepare);
        self.forces_current = true;
    }

    /// Runs one stage of an implicit step for the parameters' kernel set and pressure form.
    fn implicit_stage(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
        stage: Stage,
    ) -> (u32, f64) {
        let stage = Implicit {
            implicit: &mut self.implicit,
            forces: &mut self.passes,
            particles,
            params,
            stage,
        };
        params.kernel_set.visit::<V, _>(params.h, stage)
    }

    /// The second half of leapfrog's density drift, `rho_{n+1} = rho_{n+1/2} + dt R(x_{n+1},
    /// rho_{n+1})`. Where the rate depends on the densities (the volume-weighted form, or any
    /// diffusion) it is evaluated at a predicted `rho_{n+1}` and taken again from
    /// `rho_{n+1/2}`: one fixed-point iteration, without which the rate would be taken at the
    /// half-step densities and the step would be of first order only (measured: an energy
    /// error falling 2.2 to 2.9 times per halving of dt instead of 4).
    fn advance_density_to_end(&mut self, particles: &mut Particles<V>, params: &Params, dt: f64) {
        let depends_on_density = params.density_diffusion.is_some()
            || ContinuityForm::paired_with(params.pressure_form) == ContinuityForm::VolumeWeighted;
        if !depends_on_density {
            self.advance_density(particles, params, dt);
            return;
        }
        self.density_start.clone_from(&particles.density);
        self.advance_density(particles, params, dt);
        self.evaluate_density_rate(particles, params);
        particles.density.clone_from(&self.density_start);
        advance_density(particles, &self.density_rate, dt);
    }

    /// `rho += dt d rho/dt` for the fluid, the rate taken at the current positions (through
    /// the grid, which must be built for them) and velocities.
    fn advance_density(&mut self, particles: &mut Particles<V>, params: &Params, dt: f64) {
        self.evaluate_density_rate(particles, params);
        advance_density(particles, &self.density_rate, dt);
    }

    /// `d rho/dt` into the rate buffer, at the current state.
    fn evaluate_density_rate(&mut self, particles: &Particles<V>, params: &Params) {
        let pass = RatePass {
            grid: &self.grid,
            particles,
            params,
            rate: &mut self.density_rate,
        };
        params.kernel_set.visit::<V, _>(params.h, pass);
    }

    /// Removes the fluid particles that the drift took out of the domain (if there is one),
    /// keeping the others in their order with the implicit solvers' stored pressures; an
    /// error if too many have left. `dt` is the step's, for the error's time.
    ///
    /// A particle faster than the blow-up limit (`max_speed`) is not excluded: a runaway
    /// that leaves the domain is a blow-up, and the step's blow-up check reports it as one.
    fn exclude_outside(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
        dt: f64,
    ) -> Result<(), StepError> {
        let Some(domain) = self.domain else {
            return Ok(());
        };
        let limit = params.speed_limit();
        let outside = |i: usize| {
            particles.kind[i] == Kind::Fluid
                && domain.excludes(particles.position[i])
                && particles.velocity[i].length() <= limit
        };
        let n = particles.len();
        if !(0..n).into_par_iter().any(outside) {
            return Ok(());
        }
        self.kept.clear();
        self.kept.extend((0..n).filter(|&i| !outside(i)));
        self.excluded += (n - self.kept.len()) as u64;
        particles.keep_only(&self.kept, &mut self.scratch);
        self.implicit.permute(&self.kept, n);
        self.forces_current = false;
        let fluid = self.initial_fluid.unwrap_or(n);
        if self.excluded as f64 > domain.max_excluded_fraction * fluid as f64 {
            return Err(StepError::TooManyExcluded {
                step: self.step + 1,
                time: self.time + dt,
                excluded: self.excluded,
                fluid,
                limit: domain.max_excluded_fraction,
                domain,
            });
        }
        Ok(())
    }

    fn choose_dt(
        &self,
        particles: &Particles<V>,
        params: &Params,
        bounds: &StepBounds,
        extremes: &Extremes,
    ) -> Result<f64, StepError> {
        let (bound, limit) = bounds.limit();
        match params.time_step {
            TimeStep::Fixed { dt, allow_unstable } => {
                if dt > bound && !allow_unstable {
                    return Err(StepError::TimeStepTooLarge {
                        step: self.step + 1,
                        dt,
                        bound,
                        limit,
                    });
                }
                Ok(dt)
            }
            TimeStep::Adaptive { max_dt, .. } => {
                // An implicit solver's bound is infinite at rest without viscosity.
                let bound = if params.solver.is_implicit() && bound == f64::INFINITY {
                    max_dt
                } else {
                    bound
                };
                let min_dt = params.min_dt(V::DIM);
                // `!(bound >= min_dt)` also catches NaN.
                if !(bound.is_finite() && bound > 0.0 && bound >= min_dt) {
                    return Err(StepError::StepCollapsed {
                        step: self.step + 1,
                        bound,
                        limit,
                        min_dt,
                        cause: collapse_cause(particles, params, bounds, extremes),
                    });
                }
                Ok(bound.min(max_dt))
            }
        }
    }
}

/// The continuity rate pass for one kernel set, with its pressure-gradient kernel.
struct RatePass<'a, V> {
    grid: &'a NeighbourGrid<V>,
    particles: &'a Particles<V>,
    params: &'a Params,
    rate: &'a mut Vec<f64>,
}

impl<V: Vector> KernelSetVisitor<V> for RatePass<'_, V> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        density_rate_pass(
            self.grid,
            &set.pressure(),
            self.particles,
            self.params,
            self.rate,
        );
    }
}

/// The largest fluid speed and acceleration, and which particles have them (the first in
/// index order among equals, so the same for any thread count). NaN values are skipped, as
/// by `f64::max`: a NaN velocity is caught by the blow-up check after the step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Extremes {
    speed: f64,
    fastest: usize,
    acceleration: f64,
    strongest: usize,
}

impl Extremes {
    fn of<V: Vector>(particles: &Particles<V>) -> Self {
        let larger = |a: (f64, usize), b: (f64, usize)| {
            if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                b
            } else {
                a
            }
        };
        let ((speed, fastest), (acceleration, strongest)) = (0..particles.len())
            .into_par_iter()
            .filter(|&i| particles.kind[i] == Kind::Fluid)
            .map(|i| {
                (
                    (particles.velocity[i].length(), i),
                    (particles.acceleration[i].length(), i),
                )
            })
            .reduce(
                || ((0.0, 0), (0.0, 0)),
                |a, b| (larger(a.0, b.0), larger(a.1, b.1)),
            );
        Self {
            speed,
            fastest,
            acceleration,
            strongest,
        }
    }
}

/// Why the step bound collapsed, and what to change: a clamped wall density first (its
/// division by zero is what makes the force infinite), then by the bound that collapsed.
fn collapse_cause<V: Vector>(
    particles: &Particles<V>,
    params: &Params,
    bounds: &StepBounds,
    extremes: &Extremes,
) -> String {
    if let Some(hint) = clamped_wall_hint(particles, params) {
        return hint.to_string();
    }
    match bounds.smallest().1 {
        BoundKind::Force => format!(
            "the largest acceleration is {:.3e} m/s^2, at particle {} (gravity = {:.3e} m/s^2): \
             the forces are out of range; check gravity, the mass and the sound speed",
            extremes.acceleration, extremes.strongest, params.gravity
        ),
        BoundKind::Cfl => format!(
            "the largest speed is {:.3e} m/s, at particle {} (sound_speed = {:.3e} m/s): the flow \
             is out of range; lower dt or raise viscosity",
            extremes.speed, extremes.fastest, params.sound_speed
        ),
        BoundKind::Viscous => "the viscosity is too large for the support radius: lower it".into(),
    }
}

/// [`BlowUpHint::WallDensityClamped`] if the EOS is Tait and a wall particle's density is
/// zero or not finite.
fn clamped_wall_hint<V: Vector>(particles: &Particles<V>, params: &Params) -> Option<BlowUpHint> {
    if !matches!(params.eos, Eos::Tait { .. }) {
        return None;
    }
    let particle = (0..particles.len()).find(|&i| {
        let rho = particles.density[i];
        particles.kind[i] == Kind::Wall && !(rho > 0.0 && rho.is_finite())
    })?;
    let (sum, count) = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .fold((0.0, 0usize), |(s, n), i| (s + particles.density[i], n + 1));
    Some(BlowUpHint::WallDensityClamped {
        particle,
        fluid_density_ratio: sum / (count.max(1) as f64 * params.rho0),
    })
}

/// What to change after a blow-up in a step that started from a healthy state with these
/// bounds and extremes (see [`BlowUpHint`] for the order).
fn blow_up_hint<V: Vector>(
    particles: &Particles<V>,
    params: &Params,
    bounds: &StepBounds,
    extremes: &Extremes,
) -> BlowUpHint {
    if let Some(hint) = clamped_wall_hint(particles, params) {
        return hint;
    }
    let (bound, limit) = bounds.smallest();
    if let TimeStep::Fixed { dt, .. } = params.time_step
        && dt > bound
    {
        return BlowUpHint::TimeStepAboveBound { dt, bound, limit };
    }
    if extremes.speed > params.sound_speed && !params.solver.is_implicit() {
        return BlowUpHint::SoundSpeedBelowFlow {
            speed: extremes.speed,
            sound_speed: params.sound_speed,
        };
    }
    BlowUpHint::General
}

/// The first fluid particle (in index order, whatever the thread count) with a non-finite
/// position, velocity or density, or a speed above the limit; then the mean density error
/// against its limit (summed in index order, so the same for any thread count), naming the
/// particle with the largest error.
fn check_blow_up<V: Vector>(
    particles: &Particles<V>,
    params: &Params,
    step: u64,
    time: f64,
    hint: impl Fn(&Particles<V>) -> BlowUpHint,
) -> Result<(), StepError> {
    let blow_up = |particle: usize, quantity| StepError::BlowUp {
        step,
        time,
        particle,
        id: particles.id[particle],
        position: particles.position[particle].embed3().to_array(),
        quantity,
        hint: hint(particles),
    };
    if let Some((particle, quantity)) = first_bad_particle(particles, params) {
        return Err(blow_up(particle, quantity));
    }
    let limit = params.density_error_limit();
    let (mut sum, mut count, mut worst) = (0.0, 0usize, (0.0, 0usize));
    for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
        let error = (particles.density[i] / params.rho0 - 1.0).abs();
        sum += error;
        count += 1;
        if error > worst.0 {
            worst = (error, i);
        }
    }
    let mean = sum / count.max(1) as f64;
    if mean > limit {
        let particle = worst.1;
        let ratio = particles.density[particle] / params.rho0;
        return Err(blow_up(
            particle,
            BlowUpQuantity::MeanDensityError { ratio, mean, limit },
        ));
    }
    Ok(())
}

/// The first fluid particle with a non-finite position, velocity or density, or a speed
/// above the limit.
fn first_bad_particle<V: Vector>(
    particles: &Particles<V>,
    params: &Params,
) -> Option<(usize, BlowUpQuantity)> {
    let limit = params.speed_limit();
    (0..particles.len()).into_par_iter().find_map_first(|i| {
        if particles.kind[i] != Kind::Fluid {
            return None;
        }
        let (x, v) = (particles.position[i], particles.velocity[i]);
        let first_non_finite = |u: V| (0..V::DIM).map(|a| u.component(a)).find(|c| !c.is_finite());
        let found = if let Some(c) = first_non_finite(x) {
            Some(BlowUpQuantity::NonFinitePosition(c))
        } else if let Some(c) = first_non_finite(v) {
            Some(BlowUpQuantity::NonFiniteVelocity(c))
        } else if !particles.density[i].is_finite() {
            Some(BlowUpQuantity::NonFiniteDensity(particles.density[i]))
        } else if v.length() > limit {
            Some(BlowUpQuantity::Speed {
                speed: v.length(),
                limit,
            })
        } else {
            None
        };
        found.map(|quantity| (i, quantity))
    })
}

/// `v += dt a` for fluid particles.
fn kick<V: Vector>(particles: &mut Particles<V>, dt: f64) {
    let Particles {
        velocity,
        acceleration,
        kind,
        ..
    } = particles;
    velocity
        .par_iter_mut()
        .zip(acceleration.par_iter())
        .zip(kind.par_iter())
        .for_each(|((v, &a), &k)| {
            if k == Kind::Fluid {
                *v += a * dt;
            }
        });
}

/// `x += dt v` for fluid particles, then the reflecting box if there is one, then the
/// periodic wrap if there is a periodic box.
fn drift<V: Vector>(
    particles: &mut Particles<V>,
    params: &Params,
    periodic: Option<&PeriodicBox<V>>,
    dt: f64,
) {
    let Particles {
        position,
        velocity,
        kind,
        ..
    } = particles;
    let reflecting = params.reflecting_box;
    position
        .par_iter_mut()
        .zip(velocity.par_iter_mut())
        .zip(kind.par_iter())
        .for_each(|((x, v), &k)| {
            if k == Kind::Fluid {
                *x += *v * dt;
                if let Some(b) = &reflecting {
                    b.apply(x, v);
                }
                if let Some(domain) = periodic {
                    *x = domain.wrap(*x);
                }
            }
        });
}
