//! The self contribution: the notes say that `m W(0)`, a particle's contribution to its own
//! density, depends strongly on h and must not exceed rho0.
//!
//! **The curve**: `m W(0) / rho0` against h/dx from 1.0 to 3.0 per kernel set
//! (`sph_core::survival::smoothing::smoothing_at`) at the lattice mass, `W(0) / sum_j W_ij`
//! (the sum including self), and at the common shortcut `m = rho0 dx^D`, `W(0) dx^D`. With
//! `W(0) = C / h^D` the shortcut's ratio is `C (dx/h)^D`, which crosses the bound 1 at
//! `h/dx = C^(1/D)` (`volume_mass_crossing`): 1.128 for poly6 (`4/pi` in 2D), 1.349 for the
//! cubic spline (`40/(7 pi)`), 1.493 for Wendland C2 (`7/pi`). The lattice mass's ratio is
//! below 1 at every h (the sum holds the self term) and reaches it where h <= dx leaves no
//! neighbour.
//!
//! **The runs**: the base column with `m = rho0 dx^D` and h/dx [`MARGIN`] above the crossing
//! (inside the bound) and [`MARGIN`] below it (outside), at `10 sqrt(g H)`, per kernel set,
//! so that it is seen what happens past the bound; the walls keep the lattice mass at that
//! h, as the settling runs' walls do. The engine refuses a scene outside the bound
//! (`m W(0) > rho0`), and any scene with `h < 1.2 dx` (which the poly6 sets' inside run has
//! too), so every run, inside or outside, is set up the same way: the scene is built with
//! h = max(h, 1.2 dx) and the lattice mass (the particles' positions depend on the spacing
//! and the wall layers only, and both scenes have the same, `ceil(h/dx)` = 2 layers), then
//! every fluid particle's mass is set to `rho0 dx^D`, every wall particle's to the lattice
//! mass at the asked h, and the run uses the asked h. Each run records
//! whether the engine accepts the scene as asked, and why not. The run is a settling run
//! (relaxation, free phase, window, as `settle`), measured over the whole fluid: the window's
//! mean `rho / rho0`, the largest speed, and at the end the fraction that left the tank, the
//! highest particle, and the fraction of isolated particles (no neighbour within h, so that
//! their density is the self contribution alone). A blow-up is a row with its reason.
//!
//! Past the bound the self contribution alone is above rho0: no arrangement of particles
//! gives a density below it, so the linear EOS's pressure `c^2 (rho - rho0)` is positive
//! everywhere and grows with every neighbour, and nothing but the walls holds the fluid
//! together.

use super::{LitreColumn, RHO0, SoundSpeed, SurvivalConfig};
use crate::parallel;
use crate::progress::Progress;
use sph_core::geometry::Geometry;
use sph_core::glam::DVec2;
use sph_core::params::MIN_SUPPORT_RATIO;
use sph_core::relaxation::Relaxation;
use sph_core::simulation::{Run, every_step};
use sph_core::survival::calibration::SettlingOptions;
use sph_core::survival::smoothing::{smoothing_at, volume_mass_crossing};
use sph_core::{Eos, Kind, Mass, MassRule, Particles, Scene, StepReport};
use sph_kernels::KernelSetName;

/// The study's section of the summary.
pub const SECTION: &str = "survival-self-contribution";

/// How far from the crossing the runs are, relative to its h/dx.
pub const MARGIN: f64 = 0.05;

/// The runs' sound speed (the walls hold the column there).
pub const SOUND_SPEED: SoundSpeed = SoundSpeed::TenRootGh;

/// The dimension of every study.
const DIM: usize = 2;

/// One point of the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfRatioPoint {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// h/dx.
    pub h_over_dx: f64,
    /// `m W(0) / rho0` at the lattice mass.
    pub lattice_mass: f64,
    /// `m W(0) / rho0` at `m = rho0 dx^D`.
    pub volume_mass: f64,
}

/// Which side of the bound a run is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// h/dx [`MARGIN`] above the crossing: `m W(0) < rho0`.
    Inside,
    /// h/dx [`MARGIN`] below the crossing: `m W(0) > rho0`.
    Outside,
}

impl Side {
    /// Both, inside first.
    pub const ALL: [Side; 2] = [Side::Inside, Side::Outside];

    /// h/dx over the crossing's.
    pub fn factor(self) -> f64 {
        match self {
            Side::Inside => 1.0 + MARGIN,
            Side::Outside => 1.0 - MARGIN,
        }
    }

    /// "inside" or "outside".
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Inside => "inside",
            Side::Outside => "outside",
        }
    }
}

/// One run beside the bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundCase {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The side of the bound.
    pub side: Side,
}

impl BoundCase {
    /// The run's h/dx.
    pub fn h_over_dx(&self) -> f64 {
        volume_mass_crossing(self.kernel_set, DIM) * self.side.factor()
    }

    /// The mass `rho0 dx^D` (kg/m).
    pub fn mass(&self, column: &LitreColumn) -> f64 {
        RHO0 * column.spacing().powi(DIM as i32)
    }

    /// The scene as asked: the base column at [`SOUND_SPEED`] with the run's h (the walls one
    /// h above the water), `m = rho0 dx^D` for the fluid and the lattice mass for the walls
    /// (as in `settle`), and the settling run's phases.
    pub fn scene(&self, column: &LitreColumn, options: &SettlingOptions) -> Scene {
        let c = SOUND_SPEED.value(column);
        let mut scene = column.scene(self.kernel_set, c, Eos::Linear);
        let h = self.h_over_dx() * scene.spacing;
        scene.params.h = h;
        if let Geometry::Column(tank) = &mut scene.geometry {
            tank.tank_height = Some(tank.height + h);
            tank.wall_layers = Some((h / scene.spacing).ceil() as usize);
        }
        let crossing = column.height() / c;
        scene.mass = Mass::Value(self.mass(column));
        // The walls keep the lattice mass, as the settling runs' walls do.
        scene.wall_mass = Some(Mass::Named(MassRule::Lattice));
        scene.end_time = (options.gap_crossings + options.window_crossings) * crossing;
        scene.relax = Some(Relaxation {
            time: Some(options.relax_crossings * crossing),
            damping: None,
        });
        scene
    }
}

/// What a run beside the bound measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundState {
    /// The window's mean over the whole fluid of `rho / rho0`.
    pub mean_density_ratio: f64,
    /// The window's mean over the whole fluid of the pressure (Pa).
    pub mean_pressure: f64,
    /// The largest fluid speed in the window (m/s).
    pub max_speed: f64,
    /// The fraction of the fluid outside the tank's inner box at the end.
    pub escaped_fraction: f64,
    /// The highest fluid particle at the end over H.
    pub top_height: f64,
    /// The fraction of the fluid with no neighbour within h at the end (density = the self
    /// contribution).
    pub isolated_fraction: f64,
    /// Steps, relaxation included.
    pub steps: u64,
}

/// One run beside the bound.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundRun {
    /// The case.
    pub case: BoundCase,
    /// The run's h/dx.
    pub h_over_dx: f64,
    /// `m W(0) / rho0`.
    pub self_ratio: f64,
    /// Why the engine refuses the scene as asked (`None`: it accepts it).
    pub refusal: Option<String>,
    /// The measurement, or the error's message.
    pub result: Result<BoundState, String>,
}

/// The study's curve and runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfContribution {
    /// The base column.
    pub column: LitreColumn,
    /// Kernel sets outermost, then h/dx.
    pub curve: Vec<SelfRatioPoint>,
    /// Each kernel set's crossing h/dx of `m = rho0 dx^D`.
    pub crossings: Vec<(KernelSetName, f64)>,
    /// Kernel sets outermost, then [`Side::ALL`].
    pub runs: Vec<BoundRun>,
}

/// The curve of `kernel_sets` at `support_ratios`.
pub fn curve(kernel_sets: &[KernelSetName], support_ratios: &[f64]) -> Vec<SelfRatioPoint> {
    kernel_sets
        .iter()
        .flat_map(|&kernel_set| {
            support_ratios.iter().map(move |&h_over_dx| {
                let advice = smoothing_at(kernel_set, DIM, h_over_dx);
                SelfRatioPoint {
                    kernel_set,
                    h_over_dx,
                    lattice_mass: advice.self_ratio_lattice_mass,
                    volume_mass: advice.self_ratio_volume_mass,
                }
            })
        })
        .collect()
}

/// Runs the study: the curve, the crossings and the runs beside the bound (in parallel).
pub fn run(config: &SurvivalConfig, progress: &Progress) -> SelfContribution {
    let cases: Vec<BoundCase> = config
        .kernel_sets
        .iter()
        .flat_map(|&kernel_set| Side::ALL.map(|side| BoundCase { kernel_set, side }))
        .collect();
    progress.set_length(cases.len() as u64);
    let runs = parallel::by_cost(
        &cases,
        |_| 1,
        |case| {
            let run = run_bound(&config.column, case, &config.settling);
            progress.inc(1);
            run
        },
    );
    SelfContribution {
        column: config.column,
        curve: curve(&config.kernel_sets, &config.support_ratios),
        crossings: config
            .kernel_sets
            .iter()
            .map(|&set| (set, volume_mass_crossing(set, DIM)))
            .collect(),
        runs,
    }
}

/// One run beside the bound (see the module documentation for how its scene is set up).
pub fn run_bound(column: &LitreColumn, case: &BoundCase, options: &SettlingOptions) -> BoundRun {
    let scene = case.scene(column, options);
    let h_over_dx = case.h_over_dx();
    let self_ratio = smoothing_at(case.kernel_set, DIM, h_over_dx).self_ratio_volume_mass;
    BoundRun {
        case: *case,
        h_over_dx,
        self_ratio,
        refusal: scene.validate().err().map(|e| e.to_string()),
        result: settle_unchecked(&scene, options, self_ratio * RHO0),
    }
}

/// The settling run of `scene` without the engine's checks of h against the spacing and of
/// the self contribution (see [`build_unchecked`]). `self_density` is `m W(0)`, the density
/// of a particle without neighbours.
fn settle_unchecked(
    scene: &Scene,
    options: &SettlingOptions,
    self_density: f64,
) -> Result<BoundState, String> {
    let mut run = Run::<DVec2>::new(build_unchecked(scene)?, scene.run_params())
        .map_err(|e| e.to_string())?
        .with_relaxation(scene.relaxation());
    let relaxed = run.relax(&mut ()).map_err(|e| e.to_string())?;
    let relaxed = relaxed.expect("the bound runs' scenes have a [relax] table");
    let crossing = scene.crossing_time();
    let mut window = WindowMeans::default();
    let mut sample = every_step(|run: &mut Run<DVec2>, report: &StepReport| {
        if report.time >= options.gap_crossings * crossing {
            window.sample(run.particles());
        }
    });
    run.run_until(scene.end_time, &mut sample)
        .map_err(|e| e.to_string())?;
    let steps = run.steps();
    let particles = run.into_particles();
    let fluid_count = particles.fluid_count() as f64;
    let share = |keep: &dyn Fn(usize) -> bool| {
        fluid(&particles).filter(|&i| keep(i)).count() as f64 / fluid_count
    };
    let width = scene.geometry.tank().map_or(f64::NAN, |tank| tank[0]);
    let samples = window.samples as f64;
    Ok(BoundState {
        mean_density_ratio: window.density / (RHO0 * samples),
        mean_pressure: window.pressure / samples,
        max_speed: window.max_speed,
        escaped_fraction: share(&|i| {
            let x = particles.position[i];
            x.y < 0.0 || x.x < 0.0 || x.x > width
        }),
        top_height: fluid(&particles)
            .map(|i| particles.position[i].y)
            .fold(f64::NEG_INFINITY, f64::max)
            / scene.geometry.fluid_height(),
        isolated_fraction: share(&|i| particles.density[i] <= self_density * (1.0 + 1e-12)),
        steps: relaxed.steps + steps,
    })
}

/// The particles of `scene` without the engine's checks of h and of the self contribution:
/// built with h = max(h, [`MIN_SUPPORT_RATIO`] dx) and the lattice mass (the positions
/// depend only on the spacing and the wall layers, which the scene sets), then every fluid
/// particle given the scene's mass and every wall particle its wall mass (both at the
/// scene's h).
fn build_unchecked(scene: &Scene) -> Result<Particles<DVec2>, String> {
    let legal = Scene {
        mass: Mass::Named(MassRule::Lattice),
        wall_mass: None,
        params: sph_core::Params {
            h: scene.params.h.max(MIN_SUPPORT_RATIO * scene.spacing),
            ..scene.params
        },
        ..scene.clone()
    };
    let mut particles = legal.build::<DVec2>().map_err(|e| e.to_string())?;
    let (fluid, wall) = (
        scene.mass_value::<DVec2>(),
        scene.wall_mass_value::<DVec2>(),
    );
    for (m, kind) in particles.mass.iter_mut().zip(&particles.kind) {
        *m = if *kind == Kind::Fluid { fluid } else { wall };
    }
    Ok(particles)
}

/// Sums over the window of the fluid's mean density and pressure, and its largest speed.
#[derive(Debug, Default)]
struct WindowMeans {
    density: f64,
    pressure: f64,
    max_speed: f64,
    samples: usize,
}

impl WindowMeans {
    fn sample(&mut self, particles: &Particles<DVec2>) {
        let count = particles.fluid_count() as f64;
        for i in fluid(particles) {
            self.density += particles.density[i] / count;
            self.pressure += particles.pressure[i] / count;
            self.max_speed = self.max_speed.max(particles.velocity[i].length());
        }
        self.samples += 1;
    }
}

/// The indices of the fluid particles.
fn fluid<V>(particles: &Particles<V>) -> impl Iterator<Item = usize> + Clone + '_ {
    (0..particles.kind.len()).filter(|&i| particles.kind[i] == Kind::Fluid)
}
