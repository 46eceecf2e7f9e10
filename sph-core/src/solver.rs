//! One explicit WCSPH step: neighbours, density, equation of state, wall pressure, forces,
//! time-step choice, integration, blow-up detection.
//!
//! Every pass is in gather form: particle i sums over its own neighbours and writes only its
//! own entries, so the passes run in parallel with rayon and give bit-identical results for
//! any number of threads. The solver owns only scratch buffers (grid, permutation), which
//! reach their size on the first step: later steps do not allocate.

use crate::forces::Forces;
use crate::neighbours::NeighbourGrid;
use crate::params::{Integrator, ParamError, Params, StepBounds, TimeStep};
use crate::{Kind, Particles, PermuteScratch, Vector};
use rayon::prelude::*;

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
        "blow-up at step {step} (t = {time:.6} s): particle {particle} at {position:?} has {quantity} = {value} \
         (lower dt or raise viscosity)"
    )]
    BlowUp {
        /// The step number.
        step: u64,
        /// Simulation time (s).
        time: f64,
        /// Index of the particle in the current (cell-sorted) order.
        particle: usize,
        /// Its position, as far as it is known.
        position: [f64; 3],
        /// The quantity that went bad: "position", "velocity", "density" or "speed".
        quantity: &'static str,
        /// Its value (the non-finite component, or the speed).
        value: f64,
    },
    /// There is no fluid to simulate.
    #[error("the scene has no fluid particles: add a fluid block")]
    NoFluid,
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
    wall_scratch: Vec<f64>,
    step: u64,
    time: f64,
    forces_current: bool,
}

impl<V: Vector> Solver<V> {
    /// A solver for support radius `params.h`, after checking the parameters.
    pub fn new(params: &Params) -> Result<Self, StepError> {
        params.validate(V::DIM)?;
        Ok(Self {
            grid: NeighbourGrid::new(params.h),
            scratch: PermuteScratch::default(),
            wall_scratch: Vec::new(),
            step: 0,
            time: 0.0,
            forces_current: false,
        })
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Simulation time so far (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Marks the stored forces as stale, after the particles were changed from outside.
    pub fn invalidate(&mut self) {
        self.forces_current = false;
    }

    /// Computes density, pressure and acceleration of every particle for the current
    /// positions and velocities, without moving anything.
    pub fn compute_forces(&mut self, particles: &mut Particles<V>, params: &Params) {
        if params.reorder_interval > 0 && self.step % params.reorder_interval as u64 == 0 {
            self.grid.par_build(&particles.position);
            particles.permute(self.grid.sort_order(), &mut self.scratch);
        }
        self.grid.par_build(&particles.position);
        let forces = Forces {
            grid: &self.grid,
            particles,
            params,
            wall_scratch: &mut self.wall_scratch,
        };
        params.kernel_set.visit::<V, _>(params.h, forces);
        self.forces_current = true;
    }

    /// Takes one step with the parameters' integrator and step-size rule.
    pub fn step(
        &mut self,
        particles: &mut Particles<V>,
        params: &Params,
    ) -> Result<StepReport, StepError> {
        if particles.fluid_count() == 0 {
            return Err(StepError::NoFluid);
        }
        if !self.forces_current || params.integrator == Integrator::SymplecticEuler {
            self.compute_forces(particles, params);
        }
        let bounds = self.bounds(particles, params);
        let dt = self.choose_dt(params, &bounds)?;
        match params.integrator {
            Integrator::SymplecticEuler => {
                kick(particles, dt);
                drift(particles, params, dt);
                self.forces_current = false;
            }
            Integrator::Leapfrog => {
                kick(particles, 0.5 * dt);
                drift(particles, params, dt);
                // Check before the forces are evaluated on a state that may be broken.
                check_blow_up(particles, params, self.step + 1, self.time + dt)?;
                self.compute_forces(particles, params);
                kick(particles, 0.5 * dt);
            }
        }
        self.step += 1;
        self.time += dt;
        check_blow_up(particles, params, self.step, self.time)?;
        Ok(StepReport {
            step: self.step,
            dt,
            time: self.time,
            bounds,
        })
    }

    fn bounds(&self, particles: &Particles<V>, params: &Params) -> StepBounds {
        let fluid = |i: &usize| particles.kind[*i] == Kind::Fluid;
        let (v_max, a_max) = (0..particles.len())
            .into_par_iter()
            .filter(fluid)
            .map(|i| {
                (
                    particles.velocity[i].length(),
                    particles.acceleration[i].length(),
                )
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        params.step_bounds(V::DIM, v_max, a_max)
    }

    fn choose_dt(&self, params: &Params, bounds: &StepBounds) -> Result<f64, StepError> {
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
            TimeStep::Adaptive { max_dt } => Ok(bound.min(max_dt)),
        }
    }
}

/// The first fluid particle (in index order, whatever the thread count) with a non-finite
/// position, velocity or density, or a speed above the limit.
fn check_blow_up<V: Vector>(
    particles: &Particles<V>,
    params: &Params,
    step: u64,
    time: f64,
) -> Result<(), StepError> {
    let limit = params.speed_limit();
    let bad = (0..particles.len()).into_par_iter().find_map_first(|i| {
        if particles.kind[i] != Kind::Fluid {
            return None;
        }
        let (x, v) = (particles.position[i], particles.velocity[i]);
        let first_non_finite = |u: V| (0..V::DIM).map(|a| u.component(a)).find(|c| !c.is_finite());
        let found = if let Some(c) = first_non_finite(x) {
            Some(("position", c))
        } else if let Some(c) = first_non_finite(v) {
            Some(("velocity", c))
        } else if !particles.density[i].is_finite() {
            Some(("density", particles.density[i]))
        } else if v.length() > limit {
            Some(("speed", v.length()))
        } else {
            None
        };
        found.map(|(quantity, value)| (i, quantity, value))
    });
    match bad {
        None => Ok(()),
        Some((particle, quantity, value)) => Err(StepError::BlowUp {
            step,
            time,
            particle,
            position: particles.position[particle].embed3().to_array(),
            quantity,
            value,
        }),
    }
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

/// `x += dt v` for fluid particles, then the reflecting box if there is one.
fn drift<V: Vector>(particles: &mut Particles<V>, params: &Params, dt: f64) {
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
            }
        });
}
