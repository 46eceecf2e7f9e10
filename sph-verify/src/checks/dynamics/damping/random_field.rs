//! A random velocity field in a closed box: how each kernel set's viscosity (Müller's form,
//! the set's Laplacian kernel, one mu for all) damps it, whether the kinetic energy falls
//! monotonically, and the fixed dt above which the run becomes unstable.
//!
//! The box: a square of fluid, [`SIDE`] x [`SIDE`] particles on the cell-centred lattice of
//! spacing dx = L/N (L = 1 m), h = 2 dx, inside wall particles on all four sides (closed: the
//! scene geometries leave the top open), `ceil(h/dx)` layers on the same lattice, every
//! particle at the lattice mass; rho0 = 1, c = 10 m/s, the linear EOS, no gravity,
//! symplectic Euler. The fluid starts with seeded random velocity components, uniform in
//! `[-A, A]` ([`AMPLITUDE`] = 1 m/s, Mach <= 0.14): white noise on the lattice, so it holds
//! every wave number up to the lattice's, also those a kernel's Laplacian treats worst.
//!
//! One viscosity for every set: `mu = rho0 nu` with nu = 0.05 m^2/s ([`NU`]), a particle
//! Reynolds number `c h / nu = 20`, the regime of Müller et al. 2003's interactive water
//! (h = 0.0457 m, mu = 3.5 Pa s, rho0 = 998 kg/m^3, gas stiffness k = 3 m^2/s^2 so c = sqrt(k)
//! = 1.73 m/s: c h / nu = 22.6).
//!
//! Why a sign matters: Müller's term pulls v_i towards v_j with weight `lapW(r_ij)`; where
//! the Laplacian is negative it pushes them apart. poly6's 2D Laplacian
//! `4/(pi h^8) (h^2 - r^2) (36 r^2 - 12 h^2)` is negative for `r < h/sqrt(3) = 0.577 h`,
//! which at h = 2 dx holds the four nearest lattice neighbours (r = dx = 0.5 h). For the
//! checkerboard velocity mode `v_i = (-1)^(i_x + i_y) e`, whose pressure gradient vanishes on
//! the lattice (sin(k . r) = 0 at every lattice vector), Müller's operator then has the
//! eigenvalue `-2 V sum_(4 nearest) lapW(dx) > 0`: the viscosity makes it grow. The
//! viscosity kernel's Laplacian (`40/(pi h^5) (h - r)`) is positive everywhere; cubic's
//! (negative for q < 0.44) and Wendland C2's (negative for q < 0.4) are positive at every
//! lattice neighbour at h = 2 dx.
//!
//! **Monotone**: the kinetic energy sampled every step never rises by more than
//! [`MONOTONE_TOLERANCE`](super::decay::MONOTONE_TOLERANCE) of its initial value ([`Rise`]). A compressible field also trades
//! kinetic for elastic energy in its sound waves, so a rise can be acoustic as well as the
//! viscosity's; the largest rise and when it came are reported with the verdict.
//!
//! **Stable** at a fixed dt (run with `allow_unstable = true`, to [`STABILITY_TIME`]): no step
//! error (no non-finite value, no speed above `10 max(c, sqrt(2) A)` (10 c = 100 m/s here, the
//! engine's default), no mean density error above 0.5) and the kinetic energy never above its initial value (a damped field that gains
//! energy is unstable). The largest stable dt is bisected to 5 % between
//! [`DT_RANGE`] (in units of h/c).

use super::LatticeMass;
use super::decay::{Rise, fitted_rate};
use crate::checks::dynamics::bisection::{Bracket, largest_stable};
use crate::progress::Progress;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sph_core::glam::DVec2;
use sph_core::lattice::block_points;
use sph_core::simulation::{Run, every_step};
use sph_core::{
    Eos, Integrator, Kind, Params, Particles, PressureForm, StepReport, TimeStep, Viscosity,
};
use sph_kernels::KernelSetName;

/// Fluid particles per side, N.
pub const SIDE: usize = 20;
/// The box's inner side L (m).
pub const LENGTH: f64 = 1.0;
/// Support radius over spacing, h = 2 dx.
pub const SUPPORT_RATIO: f64 = 2.0;
/// Rest density (kg/m^2).
pub const RHO0: f64 = 1.0;
/// Speed of sound (m/s).
pub const SOUND_SPEED: f64 = 10.0;
/// Amplitude A of the random velocity components (m/s).
pub const AMPLITUDE: f64 = 1.0;
/// The kinematic viscosity of every set (m^2/s).
pub const NU: f64 = 0.05;
/// The seed of the random velocities.
pub const SEED: u64 = 2026;
/// How long the time series runs (s): five sound crossings of the box.
pub const END_TIME: f64 = 0.5;
/// How long a stability trial runs (s).
pub const STABILITY_TIME: f64 = 0.5;
/// The bisection's range of dt, in units of h/c (the CFL bound at rest is 0.2 h/c).
pub const DT_RANGE: (f64, f64) = (0.02, 5.0);
/// The bisection's relative width.
pub const DT_TOLERANCE: f64 = 0.05;

/// The largest possible initial speed, `sqrt(2) A` (m/s).
pub fn initial_speed() -> f64 {
    2.0_f64.sqrt() * AMPLITUDE
}

/// The spacing dx (m).
pub fn spacing(side: usize) -> f64 {
    LENGTH / side as f64
}

/// One random-field configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomFieldCase {
    /// The kernel set (its Laplacian serves the viscosity).
    pub kernel_set: KernelSetName,
    /// Fluid particles per side.
    pub side: usize,
    /// The kinematic viscosity (m^2/s).
    pub nu: f64,
    /// The speed of sound (m/s): [`SOUND_SPEED`], or far below the flow's for the tests,
    /// where the pressure must not act.
    pub sound_speed: f64,
}

impl RandomFieldCase {
    /// The support radius (m).
    pub fn h(&self) -> f64 {
        SUPPORT_RATIO * spacing(self.side)
    }

    /// The acoustic time-step scale h/c (s).
    pub fn acoustic_step(&self) -> f64 {
        self.h() / self.sound_speed
    }

    /// The time series' fixed dt: the CFL bound `cfl h / (c + v_max(0))` at the largest
    /// possible initial speed `sqrt(2) A`, or half the viscous bound `0.125 h^2 / nu` if that
    /// is smaller.
    pub fn dt(&self) -> f64 {
        let cfl = Params::default().cfl * self.h() / (self.sound_speed + initial_speed());
        cfl.min(0.5 * 0.125 * self.h() * self.h() / self.nu)
    }

    /// The parameters with a fixed step `dt`, allowed past the stable bound.
    pub fn params(&self, dt: f64) -> Params {
        Params {
            h: self.h(),
            rho0: RHO0,
            sound_speed: self.sound_speed,
            eos: Eos::Linear,
            pressure_form: PressureForm::DensityWeighted,
            kernel_set: self.kernel_set,
            viscosity: Viscosity::Muller { mu: RHO0 * self.nu },
            gravity: 0.0,
            time_step: TimeStep::Fixed {
                dt,
                allow_unstable: true,
            },
            integrator: Integrator::SymplecticEuler,
            max_speed: Some(10.0 * self.sound_speed.max(initial_speed())),
            ..Params::default()
        }
    }

    /// The closed box: walls first, then the fluid with its seeded random velocities.
    pub fn particles(&self) -> Particles<DVec2> {
        let (side, dx, h) = (self.side, spacing(self.side), self.h());
        let mass = self
            .kernel_set
            .visit::<DVec2, _>(h, LatticeMass { rho0: RHO0, dx });
        let layers = (h / dx - 1e-9).ceil() as usize;
        let outer = side + 2 * layers;
        let mut particles = Particles::with_capacity(outer * outer);
        let origin = DVec2::splat(-(layers as f64) * dx);
        for x in block_points(origin, &[outer, outer], dx) {
            let inside = x.x > 0.0 && x.y > 0.0 && x.x < LENGTH && x.y < LENGTH;
            if !inside {
                particles.push(Kind::Wall, x, DVec2::ZERO, mass, RHO0);
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        for x in block_points(DVec2::ZERO, &[side, side], dx) {
            let v = DVec2::new(
                rng.random_range(-AMPLITUDE..AMPLITUDE),
                rng.random_range(-AMPLITUDE..AMPLITUDE),
            );
            particles.push(Kind::Fluid, x, v, mass, RHO0);
        }
        particles
    }
}

/// The kinetic energy of the fluid (J/m in 2D).
pub fn kinetic_energy(particles: &Particles<DVec2>) -> f64 {
    (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| 0.5 * particles.mass[i] * particles.velocity[i].length_squared())
        .sum()
}

/// A run at a fixed dt: the kinetic energy after every step, and the failure if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// `(t, KE)` from t = 0, every step.
    pub kinetic: Vec<(f64, f64)>,
    /// The step error that ended the run, if one did.
    pub failure: Option<String>,
}

impl Trajectory {
    /// Runs `case` at `dt` to `end_time`.
    pub fn run(case: &RandomFieldCase, dt: f64, end_time: f64, progress: &Progress) -> Self {
        let particles = case.particles();
        let mut trajectory = Self {
            kinetic: vec![(0.0, kinetic_energy(&particles))],
            failure: None,
        };
        let mut run = match Run::new(particles, case.params(dt)) {
            Ok(run) => run,
            Err(error) => {
                trajectory.failure = Some(error.to_string());
                return trajectory;
            }
        };
        let mut observe = every_step(|run: &mut Run<DVec2>, _: &StepReport| {
            progress.inc(1);
            let energy = kinetic_energy(run.particles());
            trajectory.kinetic.push((run.time(), energy));
        });
        let steps = (end_time / dt).ceil() as u64;
        if let Err(error) = run.run_steps(steps, &mut observe) {
            trajectory.failure = Some(error.to_string());
        }
        trajectory
    }

    /// The stability criterion of the module documentation.
    pub fn is_stable(&self) -> bool {
        let initial = self.kinetic[0].1;
        self.failure.is_none() && self.kinetic.iter().all(|&(_, ke)| ke <= initial)
    }
}

/// What the random field measured for one kernel set.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomFieldRun {
    /// What ran.
    pub case: RandomFieldCase,
    /// The time series' dt (s).
    pub dt: f64,
    /// The time series at [`RandomFieldCase::dt`] to [`END_TIME`].
    pub trajectory: Trajectory,
    /// Its rises.
    pub rise: Rise,
    /// The bisection of the largest stable dt.
    pub stability: Bracket,
}

impl RandomFieldRun {
    /// The kinetic energy's fitted decay rate over the whole series (1/s).
    pub fn decay_rate(&self) -> f64 {
        if self.trajectory.failure.is_some() {
            return f64::NAN;
        }
        fitted_rate(&self.trajectory.kinetic, (0.0, f64::INFINITY))
    }

    /// KE at the end over KE(0) (NaN if the run failed).
    pub fn final_ratio(&self) -> f64 {
        if self.trajectory.failure.is_some() {
            return f64::NAN;
        }
        let series = &self.trajectory.kinetic;
        series[series.len() - 1].1 / series[0].1
    }

    /// Whether the series never rises (see [`Rise::is_monotone`]).
    pub fn is_monotone(&self) -> bool {
        self.trajectory.failure.is_none() && self.rise.is_monotone()
    }
}

/// The time series and the stability bisection of `case`.
pub fn run_case(case: &RandomFieldCase, progress: &Progress) -> RandomFieldRun {
    let dt = case.dt();
    let trajectory = Trajectory::run(case, dt, END_TIME, progress);
    let rise = Rise::of(&trajectory.kinetic);
    let scale = case.acoustic_step();
    let stability = largest_stable(DT_RANGE.0 * scale, DT_RANGE.1 * scale, DT_TOLERANCE, |dt| {
        Trajectory::run(case, dt, STABILITY_TIME, &Progress::hidden()).is_stable()
    });
    RandomFieldRun {
        case: *case,
        dt,
        trajectory,
        rise,
        stability,
    }
}
