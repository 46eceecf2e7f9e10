//! The calibrated mass: the particle mass for which a scene's settled fluid has a mean
//! density within a tolerance of rho0 at its sound speed and time step.
//!
//! The notes' cure for water that settles too dense at a low sound speed is to lower the mass
//! until the mean density is close to rho0, so that `p = c^2 (rho - rho0)` fluctuates around
//! zero. The dependence is not linear: a lighter particle also lets the column sink further
//! (its particles pack closer), which raises the density again. So the mass is found by
//! iteration over short **settling runs** ([`settle`]) of the scene's fluid as a column in its
//! tank (a dam break's block behind a closed gate):
//!
//! 1. a [relaxation](crate::relaxation) of [`SettlingOptions::relax_crossings`] acoustic
//!    crossing times `H / c` at the default rate `pi c / H`;
//! 2. [`SettlingOptions::gap_crossings`] free crossings (the scheme's own viscosity only);
//! 3. a window of [`SettlingOptions::window_crossings`] free crossings (one period `4 H / c` of
//!    the slowest acoustic mode, so its oscillation averages out), sampled after every step.
//!
//! The settling column's wall particles keep the scene's `wall_mass`, by default the lattice
//! mass: lighter fluid particles pack closer than the walls' lattice, and walls as light as
//! they are would hold only half the density of a wall at rest, which lets the fluid through.
//!
//! **Interior**: fluid particles at least h from the side walls and the floor and at least h
//! below the surface, where the surface is the mean height of the top lattice layer's worth
//! of fluid particles (the highest `n` of them, `n` the particles in one layer) plus dx/2.
//! **Settled mean density**: the window's mean of the interior's mean `rho / rho0`.
//!
//! [`calibrate_mass`] starts from the scene's mass `m_0` (the lattice mass by default), then
//! takes the proportional step `m_1 = m_0 (1 + f*) / (rho_mean / rho0)` (density proportional
//! to mass at fixed positions), then secant steps on `f(m) = rho_mean(m) / rho0 - 1`, each
//! limited to between half the mass and [`MAX_MASS_RISE`] times it, until
//! `|f| <= tolerance`. The steps aim at `f* = tolerance / 2` on
//! the side of the start: the smallest change of mass that meets the tolerance, with a
//! margin for the window's noise. Every iterate is returned, so that the non-linear curve is
//! visible. A run in which more than [`CalibrationOptions::max_escaped`] of the fluid escaped
//! through a wall ends the calibration with [`CalibrationError::WallsBreached`]: its mean
//! density is not that of a settled column.
//!
//! **What to expect.** In a settled column with a free surface the pressure is the weight of
//! the water above, `p = rho g (H - y)`, so the equation of state fixes the density,
//! `rho = rho0 (1 + g (H - y) / c^2)`, whatever the particle mass: the mean is
//! `rho0 (1 + g H / (2 c^2))`. A lighter particle makes the column lighter and so shallower
//! (its particles pack closer), and the mean density falls only with the column's height.
//! Lowering the mass to bring the density to rho0 therefore shrinks the water; the sound
//! speed is what sets the compression. (In a closed box filled to its lid the mass does set
//! the density.)

use crate::geometry;
use crate::relaxation::Relaxation;
use crate::simulation::{Run, every_step};
use crate::{Geometry, Kind, Mass, MassRule, Particles, Scene, SceneError, Space, StepError};
use crate::{StepReport, Vector};
use sph_kernels::glam::{DVec2, DVec3};

/// The phases of a settling run, in acoustic crossing times `H / c` of the fluid's height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettlingOptions {
    /// Damped relaxation (default 7, as [`crate::relaxation::DEFAULT_RELAX_CROSSINGS`]).
    pub relax_crossings: f64,
    /// The relaxation's damping rate (1/s); default (`None`) `pi c / H`, and `Some(0.0)` runs
    /// the same time undamped.
    pub relax_damping: Option<f64>,
    /// Free phase before the window (default 2).
    pub gap_crossings: f64,
    /// Averaging window (default 4, one period of the slowest acoustic mode).
    pub window_crossings: f64,
}

impl Default for SettlingOptions {
    fn default() -> Self {
        Self {
            relax_crossings: crate::relaxation::DEFAULT_RELAX_CROSSINGS,
            relax_damping: None,
            gap_crossings: 2.0,
            window_crossings: 4.0,
        }
    }
}

/// What a settling run measured over its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// The particle mass (kg; kg/m in 2D).
    pub mass: f64,
    /// The interior's mean `rho / rho0`, averaged over the window.
    pub mean_density_ratio: f64,
    /// The interior's mean pressure (Pa), averaged over the window.
    pub mean_pressure: f64,
    /// The interior's hydrostatic pressure error: the root mean square over height bins of
    /// one spacing of the window-mean `p - rho0 g (H_s - y)`, with `H_s` the settled height,
    /// over `rho0 g H`.
    pub pressure_error: f64,
    /// The settled height `H_s` (m): the window's mean surface height.
    pub settled_height: f64,
    /// The fluid's height H at the start (m).
    pub initial_height: f64,
    /// The largest fluid speed in the window (m/s).
    pub max_speed: f64,
    /// Steps of the whole run, relaxation included.
    pub steps: u64,
    /// Fluid particles outside the tank's inner box at the end (through a wall), over all
    /// fluid particles: a sound speed too low for the walls to hold the column.
    pub escaped_fraction: f64,
}

impl Settled {
    /// `rho_mean / rho0 - 1`.
    pub fn density_error(&self) -> f64 {
        self.mean_density_ratio - 1.0
    }
}

/// The default largest fraction of the fluid that may leave the tank in a settling run of
/// the calibration: 1 %, a few particles of a column of hundreds (a column whose walls let
/// more through is not a settled column).
pub const MAX_ESCAPED_FRACTION: f64 = 0.01;

/// The largest factor by which one step may raise the mass: a lattice of `f` times the mass
/// starts at `f rho0`, and above 1.5 the first step would already count as a blow-up (mean
/// density error above 0.5); 1.25 keeps it a quarter off.
pub const MAX_MASS_RISE: f64 = 1.25;

/// The calibration's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationOptions {
    /// The largest accepted `|rho_mean / rho0 - 1|` (default 0.005).
    pub tolerance: f64,
    /// The most settling runs (default 8).
    pub max_runs: usize,
    /// The largest fraction of the fluid that may escape through the walls in a settling
    /// run before the calibration stops with [`CalibrationError::WallsBreached`] (default
    /// [`MAX_ESCAPED_FRACTION`]).
    pub max_escaped: f64,
    /// The settling runs' phases.
    pub settling: SettlingOptions,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            tolerance: 0.005,
            max_runs: 8,
            max_escaped: MAX_ESCAPED_FRACTION,
            settling: SettlingOptions::default(),
        }
    }
}

/// A converged calibration: every iterate, the last one within the tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The scene's own mass, where the iteration started (kg; kg/m in 2D).
    pub start_mass: f64,
    /// Every settling run, in order.
    pub iterates: Vec<Settled>,
}

impl Calibration {
    /// The calibrated run (the last iterate).
    pub fn calibrated(&self) -> &Settled {
        self.iterates
            .last()
            .unwrap_or_else(|| unreachable!("a calibration has at least one iterate"))
    }

    /// The calibrated mass.
    pub fn mass(&self) -> f64 {
        self.calibrated().mass
    }
}

/// Why a settling run or a calibration failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The scene has no tank to settle in.
    #[error(
        "a blob has no tank to settle in: calibrate the mass with a column or a dam-break scene \
         of the same spacing, h and sound speed"
    )]
    NoTank,
    /// The settling scene is invalid (its mass, most likely).
    #[error("the settling run's scene is invalid: {0}")]
    Scene(#[from] SceneError),
    /// A settling run blew up.
    #[error("the settling run with mass {mass:e} failed: {source}")]
    Run {
        /// The mass.
        mass: f64,
        /// The step error.
        source: Box<StepError>,
    },
    /// The window held no interior particle (a column thinner than 2 h, or thrown apart).
    #[error(
        "the settling run with mass {mass:e} has no interior particles (h from every wall and \
         the surface): use a fluid at least 3 h wide and high"
    )]
    NoInterior {
        /// The mass.
        mass: f64,
    },
    /// Fluid escaped through a wall in a settling run: lighter particles pack closer than the
    /// wall particles' spacing and the walls no longer hold them.
    #[error(
        "the walls did not hold the settling column with mass {mass:e}: {:.1} % of the fluid \
         escaped through them (at mean density {:.4} rho0): the mass cannot be lowered that far \
         with these walls; raise the sound speed instead (the settled density of a column is \
         rho0 (1 + g H / (2 c^2)) whatever the mass)",
        100.0 * iterates.last().map_or(f64::NAN, |s| s.escaped_fraction),
        iterates.last().map_or(f64::NAN, |s| s.mean_density_ratio)
    )]
    WallsBreached {
        /// The mass of the run that leaked.
        mass: f64,
        /// Every settling run, the leaking one last.
        iterates: Vec<Settled>,
    },
    /// The iteration did not reach the tolerance.
    #[error(
        "the mass did not converge to |rho_mean/rho0 - 1| <= {tolerance:e} in {} settling runs \
         (last: mass {:e}, error {:.3e}): allow more runs, loosen the tolerance, or raise the \
         sound speed (a low one makes the density depend strongly on the mass)",
        iterates.len(), iterates.last().map_or(f64::NAN, |s| s.mass),
        iterates.last().map_or(f64::NAN, |s| s.density_error())
    )]
    NotConverged {
        /// The tolerance.
        tolerance: f64,
        /// Every settling run.
        iterates: Vec<Settled>,
    },
}

/// The column a scene's fluid settles in: a column as it is; a dam break's block in a tank of
/// its own width (the gate closed) one support radius higher than the water.
pub fn settling_column(scene: &Scene) -> Result<Scene, CalibrationError> {
    let column = match &scene.geometry {
        Geometry::Column(c) => c.clone(),
        Geometry::DamBreak(d) => {
            let mut width = d.fluid.clone();
            let height = width.remove(1);
            geometry::Column {
                width,
                height,
                tank_height: Some(height + scene.params.h),
                wall_layers: d.wall_layers,
            }
        }
        Geometry::Blob(_) => return Err(CalibrationError::NoTank),
    };
    Ok(Scene {
        geometry: Geometry::Column(column),
        probes: Vec::new(),
        probe_interval: None,
        frames: 1,
        ..scene.clone()
    })
}

/// A settling run of `scene`'s fluid (see [`settling_column`]) with particle mass `mass`.
pub fn settle(
    scene: &Scene,
    mass: f64,
    options: &SettlingOptions,
) -> Result<Settled, CalibrationError> {
    match scene.dim {
        2 => settle_in::<DVec2>(scene, mass, options),
        _ => settle_in::<DVec3>(scene, mass, options),
    }
}

fn settle_in<V: Space>(
    scene: &Scene,
    mass: f64,
    options: &SettlingOptions,
) -> Result<Settled, CalibrationError> {
    let height = scene.geometry.fluid_height();
    let crossing = height / scene.params.sound_speed;
    let column = Scene {
        mass: Mass::Value(mass),
        wall_mass: Some(scene.wall_mass.unwrap_or(Mass::Named(MassRule::Lattice))),
        end_time: (options.gap_crossings + options.window_crossings) * crossing,
        relax: Some(Relaxation {
            time: Some(options.relax_crossings * crossing),
            damping: options.relax_damping,
        }),
        ..settling_column(scene)?
    };
    let failed = |source| CalibrationError::Run {
        mass,
        source: Box::new(source),
    };
    let mut run = Run::<V>::new(column.build()?, column.run_params())
        .map_err(|e| failed(e.into()))?
        .with_relaxation(column.relaxation());
    let relaxed = run.relax(&mut ()).map_err(|e| failed(e.into_step()))?;
    let relaxed = relaxed.expect("the settling column has a [relax] table");
    let mut window = Window::new(&column, run.particles());
    let window_from = options.gap_crossings * crossing;
    let mut sample = every_step(|run: &mut Run<V>, report: &StepReport| {
        if report.time >= window_from {
            window.sample(run.particles());
        }
    });
    run.run_until(column.end_time, &mut sample)
        .map_err(|e| failed(e.into_step()))?;
    let (steps, particles) = (run.steps(), run.into_particles());
    let settled = window
        .settled(mass, relaxed.steps + steps)
        .ok_or(CalibrationError::NoInterior { mass })?;
    Ok(Settled {
        escaped_fraction: escaped_fraction(&column, &particles),
        ..settled
    })
}

/// The fraction of the fluid particles outside the tank's inner box (below its floor or
/// beyond a side wall; the top is open).
fn escaped_fraction<V: Vector>(column: &Scene, particles: &Particles<V>) -> f64 {
    let tank = column.geometry.tank().unwrap_or_default();
    let outside = |x: V| {
        (0..V::DIM).any(|a| {
            let c = x.component(a);
            c < 0.0 || (a != 1 && c > tank[a])
        })
    };
    let escaped = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid && outside(particles.position[i]))
        .count();
    escaped as f64 / particles.fluid_count() as f64
}

/// The calibrated mass of `scene` (see the module documentation); `on_run` is called after
/// every settling run.
pub fn calibrate_mass(
    scene: &Scene,
    options: &CalibrationOptions,
    mut on_run: impl FnMut(&Settled),
) -> Result<Calibration, CalibrationError> {
    let start_mass = match scene.dim {
        2 => scene.mass_value::<DVec2>(),
        _ => scene.mass_value::<DVec3>(),
    };
    let mut iterates: Vec<Settled> = Vec::new();
    let mut mass = start_mass;
    while iterates.len() < options.max_runs {
        let run = settle(scene, mass, &options.settling)?;
        on_run(&run);
        iterates.push(run);
        if run.escaped_fraction > options.max_escaped {
            return Err(CalibrationError::WallsBreached { mass, iterates });
        }
        if run.density_error().abs() <= options.tolerance {
            return Ok(Calibration {
                start_mass,
                iterates,
            });
        }
        mass = next_mass(&iterates, 0.5 * options.tolerance);
    }
    Err(CalibrationError::NotConverged {
        tolerance: options.tolerance,
        iterates,
    })
}

/// The next mass: a secant step through the last two iterates towards the density error
/// `target` (signed like the first iterate's error), or the proportional step from the last
/// one where there is no usable secant; limited to between half the last mass and
/// [`MAX_MASS_RISE`] times it.
fn next_mass(iterates: &[Settled], target: f64) -> f64 {
    let target = target.copysign(iterates[0].density_error());
    let last = iterates[iterates.len() - 1];
    let miss = last.density_error() - target;
    let proportional = last.mass * (1.0 + target) / last.mean_density_ratio;
    let step = match iterates.len() {
        1 => proportional,
        n => {
            let before = iterates[n - 2];
            let slope = (last.density_error() - before.density_error()) / (last.mass - before.mass);
            let secant = last.mass - miss / slope;
            if secant.is_finite() && secant > 0.0 {
                secant
            } else {
                proportional
            }
        }
    };
    step.clamp(0.5 * last.mass, MAX_MASS_RISE * last.mass)
}

/// The window's sums.
struct Window {
    dx: f64,
    h: f64,
    rho0: f64,
    gravity: f64,
    height: f64,
    /// The tank's inner widths along the horizontal axes.
    widths: Vec<f64>,
    /// Fluid particles in one lattice layer.
    layer: usize,
    /// Per height bin of one spacing: sum of p, of the reference pressure, samples.
    bins: Vec<(f64, f64, u64)>,
    density_ratio: f64,
    pressure: f64,
    surface: f64,
    samples: u64,
    max_speed: f64,
    heights: Vec<f64>,
}

impl Window {
    fn new<V: Vector>(column: &Scene, particles: &Particles<V>) -> Self {
        let height = column.geometry.fluid_height();
        let counts = column.geometry.fluid_counts(column.dim, column.spacing);
        let layer = counts.iter().product::<f64>() / counts[1];
        let mut widths = column.geometry.tank().unwrap_or_default();
        widths.remove(1);
        Self {
            dx: column.spacing,
            h: column.params.h,
            rho0: column.params.rho0,
            gravity: column.params.gravity,
            height,
            widths,
            layer: layer as usize,
            bins: vec![(0.0, 0.0, 0); (height / column.spacing).ceil() as usize + 1],
            density_ratio: 0.0,
            pressure: 0.0,
            surface: 0.0,
            samples: 0,
            max_speed: 0.0,
            heights: Vec::with_capacity(particles.fluid_count()),
        }
    }

    fn sample<V: Vector>(&mut self, particles: &Particles<V>) {
        self.heights.clear();
        for i in 0..particles.len() {
            if particles.kind[i] == Kind::Fluid {
                self.heights.push(particles.position[i].component(1));
                self.max_speed = self.max_speed.max(particles.velocity[i].length());
            }
        }
        let layer = self.layer.clamp(1, self.heights.len());
        let split = self.heights.len() - layer;
        self.heights.select_nth_unstable_by(split, f64::total_cmp);
        let surface = self.heights[split..].iter().sum::<f64>() / layer as f64 + 0.5 * self.dx;
        let (mut ratio, mut pressure, mut count) = (0.0, 0.0, 0usize);
        for i in 0..particles.len() {
            let x = particles.position[i];
            let y = x.component(1);
            let inside = (0..V::DIM).filter(|&a| a != 1).enumerate().all(|(k, a)| {
                let c = x.component(a);
                c >= self.h && c <= self.widths[k] - self.h
            });
            if particles.kind[i] != Kind::Fluid || !inside || y < self.h || y > surface - self.h {
                continue;
            }
            ratio += particles.density[i] / self.rho0;
            pressure += particles.pressure[i];
            count += 1;
            if let Some(bin) = self.bins.get_mut((y / self.dx) as usize) {
                bin.0 += particles.pressure[i];
                bin.1 += self.rho0 * self.gravity * (surface - y);
                bin.2 += 1;
            }
        }
        if count > 0 {
            self.density_ratio += ratio / count as f64;
            self.pressure += pressure / count as f64;
            self.surface += surface;
            self.samples += 1;
        }
    }

    fn settled(&self, mass: f64, steps: u64) -> Option<Settled> {
        if self.samples == 0 {
            return None;
        }
        let samples = self.samples as f64;
        let scale = self.rho0 * self.gravity * self.height;
        let (squares, bins) = self.bins.iter().filter(|b| b.2 > 0).fold(
            (0.0, 0usize),
            |(sum, n), &(p, reference, count)| {
                let error = (p - reference) / count as f64 / scale;
                (sum + error * error, n + 1)
            },
        );
        Some(Settled {
            mass,
            mean_density_ratio: self.density_ratio / samples,
            mean_pressure: self.pressure / samples,
            pressure_error: (squares / bins as f64).sqrt(),
            settled_height: self.surface / samples,
            initial_height: self.height,
            max_speed: self.max_speed,
            steps,
            escaped_fraction: 0.0,
        })
    }
}
