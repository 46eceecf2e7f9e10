//! A run that owns its state: [`Simulation`] for a scene in either dimension, [`Run`] for one
//! in a dimension known at compile time.
//!
//! A run holds its parameters, its particles and its solver together, so that every step is
//! taken with the parameters the solver was made for. Built from a [`Scene`], it takes the
//! scene's run parameters ([`Scene::run_params`]: the parameters with the blow-up limits
//! resolved for the scene), its domain and its relaxation phase; [`Run::from_scene_with`]
//! overrides the parameters. [`Run::run_until`] steps to a time and hands the run to an
//! [`Observer`] at the start and after every step: frames, probes, statistics and the
//! checks' measurements are observers.
//!
//! In a dimension known at compile time, [`Run`] gives the particles in their own vector
//! type; a closure observes through [`every_step`] (or [`watch`], which can stop the run):
//!
//! ```
//! use sph_core::glam::DVec2;
//! use sph_core::simulation::{Run, every_step};
//! use sph_core::{Kind, Scene, StepReport};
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
//! let mut run = Run::<DVec2>::from_scene(&scene)?;
//! let mut lowest = f64::INFINITY; // the lowest fluid particle over the run (m)
//! let mut observe = every_step(|run: &mut Run<DVec2>, _: &StepReport| {
//!     let p = run.particles();
//!     let fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
//!     lowest = fluid.map(|i| p.position[i].y).fold(lowest, f64::min);
//! });
//! run.run_until(scene.end_time, &mut observe)?;
//! assert!(run.steps() >= 100); // 100 steps of 1e-4 s, give or take round-off in the sum
//! assert!(lowest > 0.0); // the wall particles hold the column up
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod observer;
mod output;

pub use observer::{EveryStep, Observer, RunStatistics, Watch, every_step, watch};
pub use output::{FrameWriter, ProbeLog};

use crate::glam::{DVec2, DVec3};
use crate::neighbours::GridError;
use crate::periodic::PeriodicBox;
use crate::relaxation::{RelaxPhase, RelaxReport, damp, fluid_kinetic_energy};
use crate::{
    Domain, Kind, ParamError, Params, Particles, Scene, SceneError, Solver, StepError, StepReport,
};
use crate::{Vector, solver::Space};

/// A run in `V`'s dimension: parameters, particles and the solver that steps them.
#[derive(Debug, Clone)]
pub struct Run<V: Vector> {
    params: Params,
    particles: Particles<V>,
    solver: Solver<V>,
    relaxation: Option<RelaxPhase>,
}

/// Why [`Run::run_until`] stopped before its end time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError<E> {
    /// A step failed (a blow-up, a time step above its bound, too many particles lost).
    #[error(transparent)]
    Step(#[from] StepError),
    /// The observer stopped the run with this error (an output that could not be written, or
    /// a check's own stop condition).
    #[error("{0}")]
    Observer(E),
}

impl<V: Space> Run<V> {
    /// A run of `particles` with `params` (validated as [`Solver::new`] does), from time 0.
    pub fn new(particles: Particles<V>, params: Params) -> Result<Self, ParamError> {
        Ok(Self {
            solver: Solver::new(&params)?,
            params,
            particles,
            relaxation: None,
        })
    }

    /// The run of `scene`: its particles, its run parameters ([`Scene::run_params`]), its
    /// domain and its relaxation phase.
    pub fn from_scene(scene: &Scene) -> Result<Self, SceneError> {
        Self::from_scene_with(scene, scene.run_params())
    }

    /// The run of `scene` with `params` instead of its run parameters (the relaxation
    /// phase, if any, steps with them too).
    pub fn from_scene_with(scene: &Scene, params: Params) -> Result<Self, SceneError> {
        let mut run = Self::new(scene.build::<V>()?, params)?;
        if let Some(domain) = scene.domain() {
            run = run.with_domain(domain);
        }
        Ok(run.with_relaxation(scene.relaxation()))
    }

    /// The same run, starting with the relaxation phase `phase` ([`Run::relax`]).
    pub fn with_relaxation(mut self, phase: Option<RelaxPhase>) -> Self {
        self.relaxation = phase;
        self
    }

    /// The same run in `domain`: fluid particles that leave it are taken out of the run
    /// ([`Solver::with_domain`]).
    pub fn with_domain(mut self, domain: Domain) -> Self {
        self.solver = self.solver.with_domain(domain);
        self
    }

    /// The same run in the periodic box `domain` ([`Solver::with_periodic_box`]).
    pub fn with_periodic_box(mut self, domain: PeriodicBox<V>) -> Result<Self, GridError> {
        self.solver = self.solver.with_periodic_box(domain)?;
        Ok(self)
    }

    /// The parameters every step is taken with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The particles, in the solver's current (cell-sorted) order: an index is not a
    /// particle's name across steps, its [`Particles::id`] is.
    pub fn particles(&self) -> &Particles<V> {
        &self.particles
    }

    /// The particles to change; the solver's stored forces are then recomputed before the
    /// next step ([`Solver::invalidate`]).
    pub fn particles_mut(&mut self) -> &mut Particles<V> {
        self.solver.invalidate();
        &mut self.particles
    }

    /// The particles, giving up the run.
    pub fn into_particles(self) -> Particles<V> {
        self.particles
    }

    /// The solver (its clock, domain and counters).
    pub fn solver(&self) -> &Solver<V> {
        &self.solver
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.solver.time()
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.solver.steps()
    }

    /// Fluid particles that left the domain and were taken out of the run.
    pub fn excluded(&self) -> u64 {
        self.solver.excluded()
    }

    /// The relaxation phase the run starts with (the scene's `[relax]`), if any.
    pub fn relaxation(&self) -> Option<&RelaxPhase> {
        self.relaxation.as_ref()
    }

    /// Takes one step.
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        self.solver.step(&mut self.particles, &self.params)
    }

    /// Computes densities, pressures and accelerations for the current state without moving
    /// anything ([`Solver::compute_forces`]): a frame written before the first step then
    /// shows them.
    pub fn compute_forces(&mut self) {
        self.solver
            .compute_forces(&mut self.particles, &self.params);
    }

    /// Scales every fluid velocity by `exp(-rate dt)` ([`damp`]).
    pub fn damp(&mut self, rate: f64, dt: f64) {
        damp(self.particles_mut(), rate, dt);
    }

    /// Runs the relaxation phase, if the run has one ([`crate::relaxation`]): steps with
    /// damping, with a dam break's gate closed, until the phase's length, handing each step
    /// to `observer` (before the damping); then the clock restarts at zero for the run
    /// proper. `None` without a phase.
    pub fn relax<O: Observer<V>>(
        &mut self,
        observer: &mut O,
    ) -> Result<Option<RelaxReport>, RunError<O::Error>> {
        let Some(phase) = self.relaxation else {
            return Ok(None);
        };
        let mut report = RelaxReport::default();
        let run_params = self.params;
        self.params = phase.params(&run_params);
        let result = self.relax_steps(&phase, &mut report, observer);
        self.params = run_params;
        result?;
        self.solver.restart_clock();
        Ok(Some(report))
    }

    fn relax_steps<O: Observer<V>>(
        &mut self,
        phase: &RelaxPhase,
        report: &mut RelaxReport,
        observer: &mut O,
    ) -> Result<(), RunError<O::Error>> {
        while self.time() < phase.time {
            let step = self.step()?;
            observer.observe(self, &step).map_err(RunError::Observer)?;
            self.damp(phase.rate, step.dt);
            let kinetic = fluid_kinetic_energy(&self.particles);
            report.peak_kinetic_energy = report.peak_kinetic_energy.max(kinetic);
            report.final_kinetic_energy = kinetic;
            report.steps = step.step;
            report.time = step.time;
        }
        Ok(())
    }

    /// Steps until the clock reaches `end_time` (s): `observer` sees the run first
    /// ([`Observer::start`]), then after every step, then at the end
    /// ([`Observer::finish`], only if every step succeeded). The first error, of a step or
    /// of the observer, stops the run.
    pub fn run_until<O: Observer<V>>(
        &mut self,
        end_time: f64,
        observer: &mut O,
    ) -> Result<(), RunError<O::Error>> {
        self.run_while(|run| run.time() < end_time, observer)
    }

    /// Takes `steps` more steps, with `observer` as in [`run_until`](Self::run_until): a
    /// fixed-step study's `ceil(T / dt)` steps, which a clock summed in floating point may
    /// not reach T in.
    pub fn run_steps<O: Observer<V>>(
        &mut self,
        steps: u64,
        observer: &mut O,
    ) -> Result<(), RunError<O::Error>> {
        let last = self.steps() + steps;
        self.run_while(|run| run.steps() < last, observer)
    }

    /// The run loop: steps while `go_on`, with `observer`.
    fn run_while<O: Observer<V>>(
        &mut self,
        go_on: impl Fn(&Self) -> bool,
        observer: &mut O,
    ) -> Result<(), RunError<O::Error>> {
        observer.start(self).map_err(RunError::Observer)?;
        while go_on(self) {
            let report = self.step()?;
            observer
                .observe(self, &report)
                .map_err(RunError::Observer)?;
        }
        observer.finish(self).map_err(RunError::Observer)
    }
}

/// A run in either dimension: the dimension is the scene's, chosen once here, and the
/// caller's code is the same for both.
///
/// Its methods are compiled once, in sph-core, for both dimensions; code that needs the
/// particles in their own dimension goes through [`Simulation::visit`].
#[derive(Debug, Clone)]
pub enum Simulation {
    /// A 2D run.
    TwoD(Run<DVec2>),
    /// A 3D run.
    ThreeD(Run<DVec3>),
}

/// Code generic over the dimension, run on a [`Simulation`]'s [`Run`] by
/// [`Simulation::visit`].
pub trait RunVisitor {
    /// What the visit returns.
    type Output;
    /// Works on the run in its dimension.
    fn visit<V: Space>(self, run: &mut Run<V>) -> Self::Output;
}

/// Calls `$method` on the run in its dimension.
macro_rules! either {
    ($simulation:expr, $run:ident => $body:expr) => {
        match $simulation {
            Simulation::TwoD($run) => $body,
            Simulation::ThreeD($run) => $body,
        }
    };
}

impl Simulation {
    /// The run of `scene` in its dimension, with its run parameters ([`Run::from_scene`]).
    pub fn new(scene: &Scene) -> Result<Self, SceneError> {
        Self::with_params(scene, scene.run_params())
    }

    /// The run of `scene` with `params` instead of its run parameters
    /// ([`Run::from_scene_with`]).
    pub fn with_params(scene: &Scene, params: Params) -> Result<Self, SceneError> {
        Ok(match scene.dim {
            2 => Self::TwoD(Run::from_scene_with(scene, params)?),
            _ => Self::ThreeD(Run::from_scene_with(scene, params)?),
        })
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        either!(self, run => dim_of(run))
    }

    /// The parameters every step is taken with.
    pub fn params(&self) -> &Params {
        either!(self, run => run.params())
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        either!(self, run => run.time())
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        either!(self, run => run.steps())
    }

    /// Fluid particles that left the domain and were taken out of the run.
    pub fn excluded(&self) -> u64 {
        either!(self, run => run.excluded())
    }

    /// Particles (fluid and walls).
    pub fn len(&self) -> usize {
        either!(self, run => run.particles.len())
    }

    /// True if there are no particles at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Fluid particles.
    pub fn fluid_count(&self) -> usize {
        either!(self, run => run.particles.fluid_count())
    }

    /// Particle `index` (in the current order) as seen from either dimension.
    ///
    /// # Panics
    /// If `index` is not below [`len`](Self::len).
    pub fn particle(&self, index: usize) -> ParticleState {
        either!(self, run => ParticleState::of(&run.particles, index))
    }

    /// Takes one step.
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        either!(self, run => run.step())
    }

    /// Runs the relaxation phase, if the scene has one ([`Run::relax`]).
    pub fn relax(&mut self) -> Result<Option<RelaxReport>, StepError> {
        either!(self, run => run.relax(&mut ()).map_err(RunError::into_step))
    }

    /// Steps until the clock reaches `end_time` (s), with `observer` ([`Run::run_until`]).
    pub fn run_until<O, E>(&mut self, end_time: f64, observer: &mut O) -> Result<(), RunError<E>>
    where
        O: Observer<DVec2, Error = E> + Observer<DVec3, Error = E>,
    {
        either!(self, run => run.run_until(end_time, observer))
    }

    /// Runs `visitor` on the run in its dimension.
    pub fn visit<R: RunVisitor>(&mut self, visitor: R) -> R::Output {
        either!(self, run => visitor.visit(run))
    }
}

fn dim_of<V: Vector>(_: &Run<V>) -> usize {
    V::DIM
}

impl RunError<std::convert::Infallible> {
    /// The step's error: an infallible observer never stops a run.
    pub fn into_step(self) -> StepError {
        match self {
            Self::Step(error) => error,
            Self::Observer(never) => match never {},
        }
    }
}

/// One particle's state, its vectors in three components (the third zero in 2D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleState {
    /// Fluid or wall.
    pub kind: Kind,
    /// Its stable id ([`Particles::id`]).
    pub id: u32,
    /// Position (m).
    pub position: [f64; 3],
    /// Velocity (m/s).
    pub velocity: [f64; 3],
    /// Density (kg/m^3 in 3D, kg/m^2 in 2D).
    pub density: f64,
    /// Pressure (Pa).
    pub pressure: f64,
}

impl ParticleState {
    fn of<V: Vector>(particles: &Particles<V>, i: usize) -> Self {
        let three = |v: V| std::array::from_fn(|a| if a < V::DIM { v.component(a) } else { 0.0 });
        Self {
            kind: particles.kind[i],
            id: particles.id[i],
            position: three(particles.position[i]),
            velocity: three(particles.velocity[i]),
            density: particles.density[i],
            pressure: particles.pressure[i],
        }
    }
}
