//! The Taylor-Green vortex: a periodic array of counter-rotating vortices whose exact
//! Navier-Stokes solution decays as a whole at a known rate, the standard test of an SPH
//! viscosity's accuracy.
//!
//! On the periodic unit square (L = 1), with U = 1, `k = 2 pi / L` per axis,
//!
//! ```text
//! u = U sin(k x) cos(k y) F(t),   v = -U cos(k x) sin(k y) F(t),   F(t) = exp(-2 nu k^2 t)
//! p = p0 - rho0 U^2/4 (cos(2 k x) + cos(2 k y)) F(t)^2
//! ```
//!
//! (Taylor & Green 1937; e.g. Adami, Hu & Adams, J. Comput. Phys. 241, 2013, sec. 4.1): the
//! velocity is an eigenfunction of the Laplacian with eigenvalue `-2 k^2`, and its non-linear
//! term is a pure gradient balanced by the pressure. With `nu = U L / Re` and `2 k^2 = 8
//! pi^2 / L^2`, the largest speed decays as `exp(-8 pi^2 t / Re)` and the kinetic energy as
//! its square, `exp(-16 pi^2 t / Re)`: at Re = 100, rates of 0.790 and 1.579 per second.
//!
//! The run: Re = 100 (nu = 0.01 m^2/s), rho0 = 1, c = 10 U (Mach 0.1, density variations of
//! ~1 %), no gravity, the particles on the cell-centred lattice of N x N points at the
//! lattice mass (so every particle starts at exactly rho0), h = 2 dx (the notes' and the
//! examples'; h = 4 dx too, to see what a wider support changes), the exact velocity
//! and no initial pressure: with summation density the pressure can only come from the
//! particles' positions, and a lattice at rho0 has none, so the pressure field builds up
//! acoustically, in about the sound crossing of a vortex pair's pressure wave (1/(2 sqrt(2)
//! k c) = 6 ms), which is short against the decay. Rates are fitted over two windows
//! ([`Window`]): before and after [`strain_time`], the time the flow takes to strain the
//! lattice by a factor e. The equation of state is the notes' linear law: the pressure of the
//! vortex is negative in half the domain (p0 = 0: there is no background pressure), so the
//! clamped law would remove the pressure minimum that holds the vortices' centripetal
//! acceleration, and at Mach 0.1 Tait's law is the linear law to 1 %. Zero background
//! pressure is known to leave SPH's Taylor-Green vortex open to the tensile instability
//! (Adami et al. 2013 add a background pressure and a transport velocity for that reason);
//! the check runs without and reports what happens.
//!
//! Viscosities, both at the same kinematic viscosity nu:
//! - Müller's, `mu = rho0 nu`, with the kernel set's Laplacian kernel;
//! - Monaghan's artificial viscosity with `alpha = 2 (D + 2) nu / (c s)`, s = h/2, beta = 0:
//!   the inverse of the engine's [`Viscosity::kinematic`], `nu = alpha c s / (2 (D + 2))`
//!   (Monaghan 2005, Rep. Prog. Phys. 68, sec. 4.6). That relation is derived for a term
//!   acting on every pair; the engine's (Monaghan 1992) acts only on approaching pairs, so
//!   about half the effective viscosity is to be expected in a shear flow. Measured, not
//!   assumed.
//!
//! Every run also reports the rate Müller's term gives on the initial lattice,
//! `-nu V sum_j (cos(k . r_ij) - 1) lapW(r_ij)` (the TGV velocity is an eigenfunction of the
//! discrete operator on a periodic lattice, since it is a sum of four plane waves
//! `exp(i (+-k x +- k y))` with one eigenvalue by the lattice's symmetry): the part of the
//! decay-rate error that is the operator's (kernel and resolution), before the particles
//! move.

use crate::checks::dynamics::damping::LatticeMass;
use crate::checks::dynamics::damping::decay::fitted_rate;
use crate::progress::Progress;
use serde::Serialize;
use sph_core::glam::DVec2;
use sph_core::lattice::{block_points, for_each_point_around_origin};
use sph_core::periodic::PeriodicBox;
use sph_core::simulation::{Run, every_step};
use sph_core::{
    Eos, Integrator, Kind, Params, Particles, PressureForm, StepReport, TimeStep, Viscosity,
};
use sph_kernels::{Kernel, KernelSet, KernelSetName, KernelSetVisitor};
use std::f64::consts::PI;

/// The Reynolds number `U L / nu`.
pub const REYNOLDS: f64 = 100.0;
/// The velocity scale U (m/s), the largest initial speed.
pub const SPEED: f64 = 1.0;
/// The period L (m) of the box.
pub const LENGTH: f64 = 1.0;
/// The kinematic viscosity `nu = U L / Re` (m^2/s).
pub const NU: f64 = SPEED * LENGTH / REYNOLDS;
/// Rest density (kg/m^2).
pub const RHO0: f64 = 1.0;
/// Speed of sound c = 10 U (m/s).
pub const SOUND_SPEED: f64 = 10.0 * SPEED;
/// Time between samples (s).
pub const SAMPLE_INTERVAL: f64 = 0.01;
/// The fixed dt is the CFL bound `cfl h / (c + v)` for a speed v of this many U: the run's
/// speeds stay below U unless noise or an instability makes them grow, and a speed above 2 U
/// stops the run (the fixed dt exceeds the bound) rather than stepping on past CFL.
pub const DT_SPEED_MARGIN: f64 = 2.0;

/// The wave number per axis, `k = 2 pi / L` (1/m).
pub fn wave_number() -> f64 {
    2.0 * PI / LENGTH
}

/// The end of the early fit window and the start of the late one, `1/(k U)` = 0.159 s (s):
/// the time in which the flow strains the lattice at the vortices' hyperbolic points by a
/// factor e (the strain rate there is k U). Until then the particles are close to the
/// lattice they started on; after it they are not, and the decay measures the particles'
/// disorder as well as the viscosity.
pub fn strain_time() -> f64 {
    1.0 / (wave_number() * SPEED)
}

/// The exact decay rate of the largest speed, `2 nu k^2 = 8 pi^2 / Re` (1/s, with U = L = 1).
pub fn exact_speed_rate() -> f64 {
    2.0 * NU * wave_number().powi(2)
}

/// The exact decay rate of the kinetic energy, twice the speed's: `16 pi^2 / Re` (1/s).
pub fn exact_energy_rate() -> f64 {
    2.0 * exact_speed_rate()
}

/// The exact velocity at x at t = 0.
pub fn exact_velocity(x: DVec2) -> DVec2 {
    let k = wave_number();
    SPEED
        * DVec2::new(
            (k * x.x).sin() * (k * x.y).cos(),
            -(k * x.x).cos() * (k * x.y).sin(),
        )
}

/// The viscosity model of a run, both at the kinematic viscosity [`NU`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityModel {
    /// Müller's, `mu = rho0 nu`, with the kernel set's Laplacian.
    Muller,
    /// Monaghan's artificial viscosity with `alpha = 2 (D + 2) nu / (c h/2)`.
    Artificial,
}

impl ViscosityModel {
    /// Both, in report order.
    pub const ALL: [ViscosityModel; 2] = [ViscosityModel::Muller, ViscosityModel::Artificial];

    /// The name in files.
    pub const fn as_str(self) -> &'static str {
        match self {
            ViscosityModel::Muller => "muller",
            ViscosityModel::Artificial => "artificial",
        }
    }

    /// The engine's viscosity with kinematic viscosity `nu` at support radius `h` in 2D.
    pub fn viscosity(self, nu: f64, h: f64) -> Viscosity {
        match self {
            ViscosityModel::Muller => Viscosity::Muller { mu: RHO0 * nu },
            ViscosityModel::Artificial => Viscosity::Artificial {
                alpha: artificial_alpha(nu, h),
                beta: 0.0,
            },
        }
    }
}

impl std::fmt::Display for ViscosityModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Monaghan's alpha for kinematic viscosity `nu` at support radius h in 2D: `alpha = 2 (D +
/// 2) nu / (c s)` with s = h/2, the inverse of [`Viscosity::kinematic`].
pub fn artificial_alpha(nu: f64, h: f64) -> f64 {
    2.0 * (2.0 + 2.0) * nu / (SOUND_SPEED * 0.5 * h)
}

/// One Taylor-Green run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaylorGreenCase {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The pressure form.
    pub form: PressureForm,
    /// The viscosity model.
    pub viscosity: ViscosityModel,
    /// Particles per side, N.
    pub side: usize,
    /// The kinematic viscosity the model is given (m^2/s): [`NU`], or another value for the
    /// tests' controls.
    pub nu: f64,
    /// Support radius over spacing, h/dx: 2 (the notes' and the examples'), or more.
    pub support_ratio: f64,
}

impl TaylorGreenCase {
    /// The spacing `dx = L / N` (m).
    pub fn spacing(&self) -> f64 {
        LENGTH / self.side as f64
    }

    /// The support radius h (m).
    pub fn h(&self) -> f64 {
        self.support_ratio * self.spacing()
    }

    /// The fixed step: the CFL bound at [`DT_SPEED_MARGIN`] U.
    pub fn dt(&self) -> f64 {
        let cfl = Params::default().cfl;
        cfl * self.h() / (SOUND_SPEED + DT_SPEED_MARGIN * SPEED)
    }

    /// The run's parameters.
    pub fn params(&self) -> Params {
        Params {
            h: self.h(),
            rho0: RHO0,
            sound_speed: SOUND_SPEED,
            eos: Eos::Linear,
            pressure_form: self.form,
            kernel_set: self.kernel_set,
            viscosity: self.viscosity.viscosity(self.nu, self.h()),
            gravity: 0.0,
            time_step: TimeStep::Fixed {
                dt: self.dt(),
                allow_unstable: false,
            },
            integrator: Integrator::SymplecticEuler,
            ..Params::default()
        }
    }

    /// The lattice at the lattice mass with the exact initial velocity.
    pub fn particles(&self) -> Particles<DVec2> {
        let params = self.params();
        let (dx, side) = (self.spacing(), self.side);
        let mass = self
            .kernel_set
            .visit::<DVec2, _>(params.h, LatticeMass { rho0: RHO0, dx });
        let mut particles = Particles::with_capacity(side * side);
        for x in block_points(DVec2::ZERO, &[side, side], dx) {
            particles.push(Kind::Fluid, x, exact_velocity(x), mass, RHO0);
        }
        particles
    }

    /// The rate of Müller's term on the initial lattice over the exact speed rate (see the
    /// module documentation); for Müller's viscosity only (NaN for the artificial one).
    pub fn lattice_rate_ratio(&self) -> f64 {
        if self.viscosity != ViscosityModel::Muller {
            return f64::NAN;
        }
        let operator = self.kernel_set.visit::<DVec2, _>(
            self.h(),
            LatticeSymbol {
                dx: self.spacing(),
                k: DVec2::splat(wave_number()),
            },
        );
        -self.nu * operator / (2.0 * NU * wave_number().powi(2))
    }
}

/// `V sum_j (cos(k . r_j) - 1) lapW(r_j)` over the lattice points r_j != 0 within h, with V
/// the lattice volume `m / rho0` of the set's lattice mass: the eigenvalue of Müller's
/// operator (over nu) for the plane wave of wave vector k.
struct LatticeSymbol {
    dx: f64,
    k: DVec2,
}

impl KernelSetVisitor<DVec2> for LatticeSymbol {
    type Output = f64;
    fn visit<S: KernelSet<DVec2>>(self, set: S) -> f64 {
        let laplacian = set.viscosity();
        let volume = sph_core::lattice_mass(&set.density(), 1.0, self.dx);
        let reach = (set.support() / self.dx).ceil() as usize;
        let mut sum = 0.0;
        for_each_point_around_origin::<DVec2>(reach, self.dx, |r| {
            let length = r.length();
            if length > 0.0 && length < laplacian.support() {
                sum += ((self.k.dot(r)).cos() - 1.0) * laplacian.laplacian(length);
            }
        });
        volume * sum
    }
}

/// One sample of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Kinetic energy `sum m |v|^2 / 2` (J/m in 2D).
    pub kinetic: f64,
    /// The largest speed (m/s).
    pub max_speed: f64,
}

impl Sample {
    fn of(particles: &Particles<DVec2>, t: f64) -> Self {
        let (mut kinetic, mut max_speed) = (0.0, 0.0_f64);
        for (v, m) in particles.velocity.iter().zip(&particles.mass) {
            kinetic += 0.5 * m * v.length_squared();
            max_speed = max_speed.max(v.length());
        }
        Self {
            t,
            kinetic,
            max_speed,
        }
    }
}

/// What a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct TaylorGreenRun {
    /// What ran.
    pub case: TaylorGreenCase,
    /// The fixed step (s).
    pub dt: f64,
    /// Samples every [`SAMPLE_INTERVAL`], from t = 0.
    pub samples: Vec<Sample>,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
    /// The simulated time the run was to reach (s).
    pub end_time: f64,
}

/// Which part of a run a rate is fitted over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Window {
    /// From 0 to [`strain_time`]: the particles near their lattice.
    Early,
    /// From [`strain_time`] to the end.
    Late,
}

impl Window {
    /// Both, in report order.
    pub const ALL: [Window; 2] = [Window::Early, Window::Late];

    /// The name in files.
    pub const fn as_str(self) -> &'static str {
        match self {
            Window::Early => "early",
            Window::Late => "late",
        }
    }

    /// The window's bounds (s) for a run to `end_time` (half a sample beyond, so that the
    /// sample at the end, taken at the first step at or after it, is inside).
    pub fn bounds(self, end_time: f64) -> (f64, f64) {
        let half = 0.5 * SAMPLE_INTERVAL;
        match self {
            Window::Early => (0.0, strain_time() + half),
            Window::Late => (strain_time(), end_time + half),
        }
    }
}

impl TaylorGreenRun {
    /// The fitted decay rate of the kinetic energy over `window` (1/s; NaN if the run
    /// stopped before the window's end).
    pub fn energy_rate(&self, window: Window) -> f64 {
        self.rate(window, |s| s.kinetic)
    }

    /// The fitted decay rate of the largest speed over `window` (1/s).
    pub fn speed_rate(&self, window: Window) -> f64 {
        self.rate(window, |s| s.max_speed)
    }

    /// The fitted energy rate over the exact one.
    pub fn energy_rate_ratio(&self, window: Window) -> f64 {
        self.energy_rate(window) / exact_energy_rate()
    }

    /// The fitted speed rate over the exact one.
    pub fn speed_rate_ratio(&self, window: Window) -> f64 {
        self.speed_rate(window) / exact_speed_rate()
    }

    /// Whether the run went past `window`'s end.
    pub fn covers(&self, window: Window) -> bool {
        let last = self.samples[self.samples.len() - 1].t;
        let end = window.bounds(self.end_time).1 - SAMPLE_INTERVAL;
        self.failure.is_none() || last >= end
    }

    fn rate(&self, window: Window, quantity: impl Fn(&Sample) -> f64) -> f64 {
        if !self.covers(window) {
            return f64::NAN;
        }
        let series: Vec<(f64, f64)> = self.samples.iter().map(|s| (s.t, quantity(s))).collect();
        fitted_rate(&series, window.bounds(self.end_time))
    }
}

/// The number of fixed steps of `dt` that reach `end_time`.
pub fn step_count(dt: f64, end_time: f64) -> u64 {
    (end_time / dt).ceil() as u64
}

/// Runs `case` to `end_time`, sampling every [`SAMPLE_INTERVAL`] (the first step at or after
/// each sample time); a step error ends the run and is recorded.
pub fn run_case(case: &TaylorGreenCase, end_time: f64, progress: &Progress) -> TaylorGreenRun {
    let particles = case.particles();
    let mut run = TaylorGreenRun {
        case: *case,
        dt: case.dt(),
        samples: vec![Sample::of(&particles, 0.0)],
        failure: None,
        end_time,
    };
    let mut simulation = match periodic_run(particles, case.params()) {
        Ok(simulation) => simulation,
        Err(failure) => {
            run.failure = Some(failure);
            return run;
        }
    };
    let steps = step_count(run.dt, end_time);
    let mut next_sample = SAMPLE_INTERVAL;
    let mut observe = every_step(|simulation: &mut Run<DVec2>, _: &StepReport| {
        progress.inc(1);
        if simulation.time() >= next_sample {
            let sample = Sample::of(simulation.particles(), simulation.time());
            run.samples.push(sample);
            next_sample += SAMPLE_INTERVAL;
        }
    });
    if let Err(error) = simulation.run_steps(steps, &mut observe) {
        run.failure = Some(error.to_string());
    }
    run
}

/// A run of `particles` in the periodic box [0, L)^2.
fn periodic_run(particles: Particles<DVec2>, params: Params) -> Result<Run<DVec2>, String> {
    let domain = PeriodicBox::new(DVec2::ZERO, DVec2::splat(LENGTH)).map_err(|e| e.to_string())?;
    Run::new(particles, params)
        .map_err(|e| e.to_string())?
        .with_periodic_box(domain)
        .map_err(|e| e.to_string())
}
