//! The dam break with every contender, timed: the example scene (`dam_break_2d.toml`, its
//! kernel set, form-A walls and viscosity) at one resolution in 2D and in 3D, each contender
//! run alone on the global thread pool, so that its wall time is its own.
//!
//! Every step is tallied: the solves' iterations and the compression they left (the mean
//! predicted `max(0, rho*/rho0 - 1)`, [`SolveReport::density_error`]), and for every
//! contender alike the **compression** of the summed densities the step left (stored by the
//! step: at the new positions for the implicit solvers, at the step's start for WCSPH),
//! `mean_i max(0, rho_i/rho0 - 1)` over the fluid and its largest particle value. The
//! positive part is what the notes call too dense; the free surface's deficit (a surface
//! particle lacks neighbours) is left out, as the solvers leave it. The front is sampled as
//! the dam-break check samples it ([`Recorder`]).

use super::contender::Contender;
use crate::checks::dynamics::configuration::{Configuration, dam_break_scene};
use crate::checks::dynamics::dam_break::{Case, Recorder, Run, Scales, Study, simulate};
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::{Kind, Particles, Scene, SolveReport, StepReport};

/// One contender's dam break.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRun {
    /// Who ran.
    pub contender: Contender,
    /// Its sound speed (m/s).
    pub sound_speed: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// The run as the dam-break check sees it: front samples, steps, failure.
    pub run: Run,
    /// Simulated time reached (s).
    pub time: f64,
    /// Wall-clock seconds spent stepping.
    pub step_seconds: f64,
    /// Per-step tallies.
    pub tally: Tally,
}

impl SolverRun {
    /// Wall-clock seconds per simulated second.
    pub fn seconds_per_simulated_second(&self) -> f64 {
        self.step_seconds / self.time
    }

    /// Wall-clock nanoseconds per fluid particle and step.
    pub fn ns_per_particle_step(&self) -> f64 {
        1e9 * self.step_seconds / (self.run.steps as f64 * self.fluid_particles as f64)
    }

    /// Ran to its end time with its fluid in the tank.
    pub fn is_sound(&self) -> bool {
        self.run.is_sound()
    }
}

/// Sums over the steps of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Steps tallied.
    pub steps: u64,
    /// Density-solve iterations, summed.
    pub iterations: u64,
    /// The most in one step.
    pub max_iterations: u32,
    /// DFSPH's divergence-solve iterations, summed.
    pub divergence_iterations: u64,
    /// The solves' predicted compression, summed over steps.
    pub solve_error: f64,
    /// Its largest value.
    pub max_solve_error: f64,
    /// Steps whose solves missed a tolerance.
    pub unconverged: u64,
    /// The mean compression of the summed densities, summed over steps.
    pub compression: f64,
    /// The largest particle compression of any step.
    pub max_compression: f64,
}

impl Tally {
    /// Adds a step: its solve report (none for WCSPH) and the densities it left.
    pub fn add<V: Space>(
        &mut self,
        particles: &Particles<V>,
        rho0: f64,
        solve: Option<SolveReport>,
    ) {
        self.steps += 1;
        if let Some(s) = solve {
            self.iterations += u64::from(s.iterations);
            self.max_iterations = self.max_iterations.max(s.iterations);
            self.divergence_iterations += u64::from(s.divergence_iterations);
            self.solve_error += s.density_error;
            self.max_solve_error = self.max_solve_error.max(s.density_error);
            self.unconverged += u64::from(!s.converged);
        }
        let (mut sum, mut count) = (0.0, 0usize);
        for (rho, kind) in particles.density.iter().zip(&particles.kind) {
            if *kind == Kind::Fluid {
                let excess = (rho / rho0 - 1.0).max(0.0);
                sum += excess;
                count += 1;
                self.max_compression = self.max_compression.max(excess);
            }
        }
        self.compression += sum / count.max(1) as f64;
    }

    /// `sum / steps` (NaN for no steps).
    pub fn per_step(&self, sum: f64) -> f64 {
        sum / self.steps as f64
    }
}

/// The example dam break at `a_over_dx` in `dim` dimensions to `end_time`, with the
/// example's configuration.
pub fn case(dim: usize, a_over_dx: usize) -> Case {
    Case {
        study: if dim == 2 {
            Study::Resolution
        } else {
            Study::ThreeD
        },
        configuration: Configuration::example(),
        dim,
        a_over_dx,
        long: false,
    }
}

/// The example scene of `case` to `end_time` with `contender` set.
pub fn scene(case: &Case, contender: &Contender, end_time: f64) -> Scene {
    let mut scene = dam_break_scene(case.a_over_dx, case.dim, &case.configuration, end_time);
    let height = Scales::of(&scene).height;
    contender.apply(&mut scene, height);
    scene
}

/// Runs `contender` on the dam break of `case` to `end_time`.
pub fn run(case: &Case, contender: &Contender, end_time: f64) -> SolverRun {
    let scene = scene(case, contender, end_time);
    match case.dim {
        2 => run_scene::<DVec2>(case, contender, &scene),
        _ => run_scene::<DVec3>(case, contender, &scene),
    }
}

fn run_scene<V: Space>(case: &Case, contender: &Contender, scene: &Scene) -> SolverRun {
    let mut recorder = Recorder::<V>::new(scene, 0, false);
    let mut tally = Tally::default();
    let (mut time, mut fluid_particles) = (0.0, 0);
    let rho0 = scene.params.rho0;
    let outcome = simulate::<V>(scene, |t, particles, report: Option<&StepReport>| {
        recorder.observe(t, particles);
        time = t;
        fluid_particles = particles.fluid_count();
        if let Some(report) = report {
            tally.add(particles, rho0, report.solve);
        }
    });
    SolverRun {
        contender: *contender,
        sound_speed: scene.params.sound_speed,
        fluid_particles,
        run: Run {
            case: *case,
            scales: Scales::of(scene),
            samples: recorder.samples,
            steps: outcome.steps,
            failure: outcome.failure,
            frames: Vec::new(),
            probes: Vec::new(),
        },
        time,
        step_seconds: outcome.step_seconds,
        tally,
    }
}
