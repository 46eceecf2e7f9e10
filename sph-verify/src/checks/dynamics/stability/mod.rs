//! The largest stable time step: for every configuration ([`Configuration::all`]: kernel set
//! x symmetric form x equation of state) and both integrators, on two small 2D scenes, the
//! largest fixed dt for which a run stays stable for a set physical time, found by
//! [`largest_stable`] to [`TOLERANCE`] between [`LOW`] and [`HIGH`] acoustic steps h/c
//! (`TimeStep::Fixed` with `allow_unstable = true`, so that the engine runs past its CFL bound).
//!
//! The scenes ([`StabilityScene`]):
//! - the example dam break ([`dam_break_scene`]) at a/dx = [`DAM_BREAK_A_OVER_DX`] (200 fluid
//!   particles, h = 2 dx, c = 40 m/s, artificial viscosity alpha = 0.05) run to
//!   `T = t sqrt(2 g / a)` = [`DAM_BREAK_END`], before the front reaches the far wall;
//! - a settling column of the same block, width a = 0.4 m and height H = 0.8 m on the same
//!   lattice (10 x 20 particles), in a tank of its own width, started on the lattice at rest,
//!   at c = [`COLUMN_SOUND_SPEED_FACTOR`] sqrt(g H) (28.0 m/s), run for
//!   [`COLUMN_END_CROSSINGS`] acoustic crossings H/c: it compresses under gravity and rings.
//!
//! **The stability criterion.** A run is stable if, at the end of every step to the end time:
//! 1. the engine reports no error (a blow-up by the scene-relative limits of
//!    `Scene::run_params`, or a non-finite value);
//! 2. the largest fluid speed is at most [`SPEED_BOUND`] times the free-fall speed
//!    `sqrt(2 g H)` (H the fluid's height);
//! 3. the mean density error `mean |rho/rho0 - 1|` over the fluid is at most
//!    [`DENSITY_ERROR_BOUND`];
//! 4. no fluid particle has gone through a wall: none is more than [`WALL_TOLERANCE`] dx
//!    outside the tank's inner box `[0, width] x [0, tank height]` at its sides and floor (the
//!    centres of the first wall layer), nor above the top of the walls.
//!
//! Stability is taken as monotone in dt (the bisection's assumption): the bracket is a stable
//! step beside an unstable one 5 % above it, and three probes above the unstable end
//! ([`PROBE_FACTORS`]) show where that assumption fails. The study reports dt over h/c and over the
//! engine's CFL bound `lambda h / (c + v_max)` (lambda = 0.2; v_max the largest fluid speed of
//! the stable run), so dt/CFL = 1 is what the adaptive step would take.

pub mod blow_up;
mod report;

pub use report::{default_limit_rows, write_stability_report};

use super::bisection::{Bracket, largest_stable};
use super::configuration::{Configuration, dam_break_scene};
use crate::checks::Size;
use crate::progress::Progress;
use blow_up::{BlowUpConfig, BlowUpStudy};
use rayon::prelude::*;
use serde::Serialize;
use sph_core::geometry::Column;
use sph_core::glam::DVec2;
use sph_core::simulation::{self, RunError, watch};
use sph_core::{
    Eos, Geometry, Integrator, Kind, Params, Particles, Scene, StepReport, TimeStep, WallTreatment,
};

/// The study's section of the summary.
pub const SECTION: &str = "dynamics-stability";

/// Resolution of the dam break, a/dx: 10 x 20 fluid particles, so that the 144 searches of
/// about ten runs each take seconds.
pub const DAM_BREAK_A_OVER_DX: usize = 10;
/// End of the dam-break runs in Martin & Moyce's time `T = t sqrt(2 g / a)`: 0.21 s for
/// a = 0.4 m, half the time the front takes to the far wall (Z = x/a = 4 at T ~ 3.1, 0.44 s,
/// in the example), so every run is the collapse and the surge, without the impact.
pub const DAM_BREAK_END: f64 = 1.5;
/// The column's sound speed over `sqrt(g H)`: a Mach number of about 0.1 for the free-fall
/// speed, the usual weakly compressible choice (density varies by ~1 %).
pub const COLUMN_SOUND_SPEED_FACTOR: f64 = 10.0;
/// The column's run length in acoustic crossings H/c (H/c = 10 h/c at h = H/10): 1.25
/// periods `4 H/c` of its fundamental (closed bottom, free top), 250 steps at the CFL bound
/// at rest.
pub const COLUMN_END_CROSSINGS: f64 = 5.0;
/// The lower end of the search, in acoustic steps h/c: a quarter of the CFL bound at rest
/// (0.2 h/c).
pub const LOW: f64 = 0.05;
/// The upper end of the search, in acoustic steps h/c: 25 times the CFL bound at rest, far
/// beyond the explicit limit of any SPH scheme (about h/c).
pub const HIGH: f64 = 5.0;
/// The steps above a search's unstable end that are tried too, as multiples of it: the
/// bisection assumes stability monotone in dt, and a stable probe shows where it is not.
pub const PROBE_FACTORS: [f64; 3] = [
    std::f64::consts::SQRT_2,
    2.0,
    2.0 * std::f64::consts::SQRT_2,
];
/// The bisection's relative width, 5 %.
pub const TOLERANCE: f64 = 0.05;
/// Criterion 2, the largest fluid speed over the free-fall speed `sqrt(2 g H)`. The ideal
/// dam-break flow's fastest water is Ritter's dry-bed front, `2 sqrt(g H) = 1.41 sqrt(2 g H)`.
/// Measured at dt = 0.1 h/c (half the CFL bound at rest): the clamped dam breaks reach 0.7 to
/// 1.0 by T = 1.5, the clamped columns at most 0.3, the unclamped columns, whose surface the
/// tension pulls in, up to 1.4 (except muller's, thrown apart). Twice the free-fall speed, 40 %
/// above Ritter's, is no flow of either scene before the impact. (After it, a lone splash
/// particle of the full example reaches 3.8: that is for the engine's limit, see
/// [`blow_up`], not for these short runs.)
pub const SPEED_BOUND: f64 = 2.0;
/// Criterion 3, the mean `|rho/rho0 - 1|` over the fluid. The study's runs start at 0.02 to
/// 0.03 (the lattice block's free-surface deficit with summation density); the most a healthy
/// adaptive run of the bench reaches is the example dam break's to 1 s, through the impact
/// and the splash, whose spray particles see few neighbours (0.16 at a/dx = 10, 0.13 at 20,
/// 0.12 at 40: see [`blow_up`]). Twice that is no water. (Stable runs near their largest step
/// come closer: up to 0.23, the clamped dam breaks at 1.3 h/c.)
pub const DENSITY_ERROR_BOUND: f64 = 0.3;

/// Criterion 4's tolerance at the walls and the floor, in particle spacings: the first layer
/// of wall particles has its centres dx/2 beyond the tank's inner face, and a fluid particle
/// beyond them has passed between the wall's particles. (Closer in it is a fluid particle
/// pressed against the wall: the unclamped laws' tension pulls the top corner's particles
/// 0.3 mm, 0.01 dx, past the face in the settling column.)
pub const WALL_TOLERANCE: f64 = 0.5;

/// A scene of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StabilityScene {
    /// The example dam break at a/dx = [`DAM_BREAK_A_OVER_DX`], to T = [`DAM_BREAK_END`].
    DamBreak,
    /// The settling column (see the module documentation).
    Column,
}

impl StabilityScene {
    /// Both scenes, in report order.
    pub const ALL: [StabilityScene; 2] = [StabilityScene::DamBreak, StabilityScene::Column];

    /// The name used in files.
    pub const fn as_str(self) -> &'static str {
        match self {
            StabilityScene::DamBreak => "dam-break",
            StabilityScene::Column => "column",
        }
    }

    /// The scene with `configuration` and `integrator`, at the fixed step `dt` (s) with
    /// `allow_unstable = true`.
    pub fn scene(self, configuration: &Configuration, integrator: Integrator, dt: f64) -> Scene {
        let mut scene = match self {
            StabilityScene::DamBreak => short_dam_break_scene(configuration),
            StabilityScene::Column => settling_column_scene(configuration),
        };
        scene.params.integrator = integrator;
        scene.params.time_step = TimeStep::Fixed {
            dt,
            allow_unstable: true,
        };
        scene
    }

    /// The acoustic step h/c of the scene (s).
    pub fn acoustic_step(self) -> f64 {
        let scene = self.scene(&Configuration::example(), Integrator::SymplecticEuler, 1.0);
        scene.params.h / scene.params.sound_speed
    }
}

impl std::fmt::Display for StabilityScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The example dam break at a/dx = [`DAM_BREAK_A_OVER_DX`], to T = [`DAM_BREAK_END`].
fn short_dam_break_scene(configuration: &Configuration) -> Scene {
    let example = dam_break_scene(DAM_BREAK_A_OVER_DX, 2, configuration, 1.0);
    let a = column_width(&example);
    let end_time = DAM_BREAK_END * (a / (2.0 * example.params.gravity)).sqrt();
    dam_break_scene(DAM_BREAK_A_OVER_DX, 2, configuration, end_time)
}

/// The dam break's block settling in a tank of its own width (see the module documentation).
fn settling_column_scene(configuration: &Configuration) -> Scene {
    let mut scene = dam_break_scene(DAM_BREAK_A_OVER_DX, 2, configuration, 1.0);
    let (width, height) = (column_width(&scene), scene.geometry.fluid_height());
    let g = scene.params.gravity;
    scene.geometry = Geometry::Column(Column {
        width: vec![width],
        height,
        tank_height: None,
        wall_layers: None,
    });
    // The dam break's far-wall probes lie outside the column's tank.
    scene.probes.clear();
    scene.params.sound_speed = COLUMN_SOUND_SPEED_FACTOR * (g * height).sqrt();
    scene.end_time = COLUMN_END_CROSSINGS * height / scene.params.sound_speed;
    scene
}

/// The width a of a dam break's fluid block (m).
fn column_width(scene: &Scene) -> f64 {
    match &scene.geometry {
        Geometry::DamBreak(dam) => dam.fluid[0],
        _ => unreachable!("the example scene is a dam break"),
    }
}

/// Which part of the stability criterion a run failed first.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// 1: the engine stopped the run; its message.
    Engine(String),
    /// 2: the largest fluid speed over `sqrt(2 g H)` went above [`SPEED_BOUND`].
    Speed {
        /// When (s).
        time: f64,
        /// The speed over `sqrt(2 g H)`.
        ratio: f64,
    },
    /// 3: the mean density error went above [`DENSITY_ERROR_BOUND`].
    DensityError {
        /// When (s).
        time: f64,
        /// The mean `|rho/rho0 - 1|`.
        mean: f64,
    },
    /// 4: a fluid particle left the tank.
    OutsideTank {
        /// When (s).
        time: f64,
        /// Where the first such particle was (m).
        position: [f64; 2],
    },
}

impl Failure {
    /// Which criterion: `engine`, `speed`, `density` or `outside-tank`.
    pub fn criterion(&self) -> &'static str {
        match self {
            Failure::Engine(_) => "engine",
            Failure::Speed { .. } => "speed",
            Failure::DensityError { .. } => "density",
            Failure::OutsideTank { .. } => "outside-tank",
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Engine(message) => write!(f, "engine: {message}"),
            Failure::Speed { time, ratio } => write!(
                f,
                "speed {ratio:.3} sqrt(2 g H) > {SPEED_BOUND} at t = {time:.4e} s"
            ),
            Failure::DensityError { time, mean } => write!(
                f,
                "mean |rho/rho0 - 1| {mean:.3} > {DENSITY_ERROR_BOUND} at t = {time:.4e} s"
            ),
            Failure::OutsideTank { time, position } => write!(
                f,
                "fluid particle outside the tank at ({:.4}, {:.4}) m at t = {time:.4e} s",
                position[0], position[1]
            ),
        }
    }
}

/// What a run went through, over every step it took.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// What stopped it: the engine's error, or the failure its watcher reported; `None` if it
    /// reached the end time.
    pub failure: Option<Failure>,
    /// Steps taken.
    pub steps: u64,
    /// Time reached (s).
    pub reached_time: f64,
    /// The largest fluid speed over `sqrt(2 g H)`.
    pub max_speed_ratio: f64,
    /// The largest mean `|rho/rho0 - 1|` over the fluid.
    pub max_density_error: f64,
    /// The smallest CFL bound `lambda h / (c + v_max)` at the start of a step (s).
    pub min_cfl_bound: f64,
}

/// One run of a search, at a fixed step.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// The step (s).
    pub dt: f64,
    /// The run, stopped at its first failure of the criterion.
    pub run: Run,
}

impl Trial {
    /// Whether the run met the criterion.
    pub fn stable(&self) -> bool {
        self.run.failure.is_none()
    }
}

/// The state's figures the criterion reads, over the fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidState {
    /// The largest speed (m/s).
    pub max_speed: f64,
    /// The mean `|rho/rho0 - 1|`.
    pub mean_density_error: f64,
    /// The first fluid particle (in index order) outside the tank (see [`Tank::contains`]).
    pub outside: Option<[f64; 2]>,
}

/// Where the fluid may be by criterion 4: the tank's inner box, widened by [`WALL_TOLERANCE`]
/// dx at the walls and the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tank {
    /// The inner width (m).
    pub width: f64,
    /// The height of the walls (m).
    pub height: f64,
    /// The particle spacing dx (m).
    pub spacing: f64,
}

impl Tank {
    /// The tank of a 2D scene with walls; `None` for a blob.
    pub fn of(scene: &Scene) -> Option<Self> {
        let tank = scene.geometry.tank()?;
        Some(Self {
            width: tank[0],
            height: tank[1],
            spacing: scene.spacing,
        })
    }

    /// Whether `x` is inside: `-t <= x <= width + t` and `-t <= y <= height`, t =
    /// [`WALL_TOLERANCE`] dx.
    ///
    /// ```
    /// # use sph_verify::checks::dynamics::stability::Tank;
    /// # use sph_core::glam::DVec2;
    /// let tank = Tank { width: 1.6, height: 1.0, spacing: 0.04 };
    /// assert!(tank.contains(DVec2::new(-0.01, 0.5))); // against the wall
    /// assert!(!tank.contains(DVec2::new(-0.03, 0.5))); // past the first wall layer
    /// ```
    pub fn contains(&self, x: DVec2) -> bool {
        let t = WALL_TOLERANCE * self.spacing;
        (-t..=self.width + t).contains(&x.x) && (-t..=self.height).contains(&x.y)
    }
}

impl FluidState {
    /// The figures of `particles`' fluid with rest density `rho0` in `tank` (a serial pass in
    /// index order: the same for any thread count).
    pub fn of(particles: &Particles<DVec2>, rho0: f64, tank: &Tank) -> Self {
        let (mut max_speed, mut sum, mut count, mut outside) = (0.0_f64, 0.0, 0usize, None);
        for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
            let x = particles.position[i];
            max_speed = max_speed.max(particles.velocity[i].length());
            sum += (particles.density[i] / rho0 - 1.0).abs();
            count += 1;
            if !tank.contains(x) && outside.is_none() {
                outside = Some([x.x, x.y]);
            }
        }
        Self {
            max_speed,
            mean_density_error: sum / count.max(1) as f64,
            outside,
        }
    }
}

/// The first failure of the criterion's parts 2 to 4 in `state` at `time`, for free-fall
/// speed `free_fall` (m/s); a NaN figure fails.
pub fn criterion_failure(state: &FluidState, free_fall: f64, time: f64) -> Option<Failure> {
    let ratio = state.max_speed / free_fall;
    if exceeds(ratio, SPEED_BOUND) {
        return Some(Failure::Speed { time, ratio });
    }
    if exceeds(state.mean_density_error, DENSITY_ERROR_BOUND) {
        return Some(Failure::DensityError {
            time,
            mean: state.mean_density_error,
        });
    }
    state
        .outside
        .map(|position| Failure::OutsideTank { time, position })
}

/// Whether `value` is above `bound` or NaN (a NaN figure must not pass a bound).
///
/// ```
/// # use sph_verify::checks::dynamics::stability::exceeds;
/// assert!(exceeds(2.1, 2.0) && exceeds(f64::NAN, 2.0));
/// assert!(!exceeds(2.0, 2.0));
/// ```
pub fn exceeds(value: f64, bound: f64) -> bool {
    value.is_nan() || value > bound
}

/// The free-fall speed `sqrt(2 g H)` of a scene (m/s).
pub fn free_fall_speed(scene: &Scene) -> f64 {
    (2.0 * scene.params.gravity.abs() * scene.geometry.fluid_height()).sqrt()
}

/// Runs `scene` (2D, a fixed step) to its end time by the stability criterion, stopping at
/// the first failure.
///
/// # Panics
/// If the scene does not build or its parameters are invalid (the study's scenes are valid).
pub fn run_trial(scene: &Scene) -> Trial {
    let params = scene.run_params();
    let TimeStep::Fixed { dt, .. } = params.time_step else {
        unreachable!("the study's scenes run at a fixed step")
    };
    let free_fall = free_fall_speed(scene);
    let run = run_watched(scene, &params, |time, state| {
        criterion_failure(state, free_fall, time)
    });
    Trial { dt, run }
}

/// Runs `scene` (2D, with walls) with `params` to its end time or the engine's first error,
/// handing the time and the fluid's state after every step to `stop`, which stops the run
/// by returning a failure.
///
/// # Panics
/// If the scene does not build, has no tank, or `params` are invalid.
pub fn run_watched(
    scene: &Scene,
    params: &Params,
    mut stop: impl FnMut(f64, &FluidState) -> Option<Failure>,
) -> Run {
    let particles = scene.build::<DVec2>().expect("the study's scenes build");
    let mut simulation =
        simulation::Run::new(particles, *params).expect("the study's parameters are valid");
    let tank = Tank::of(scene).expect("the study's scenes have a tank");
    let free_fall = free_fall_speed(scene);
    let mut run = Run {
        failure: None,
        steps: 0,
        reached_time: 0.0,
        max_speed_ratio: 0.0,
        max_density_error: 0.0,
        min_cfl_bound: f64::INFINITY,
    };
    let mut observe = watch(
        |simulation: &mut simulation::Run<DVec2>, report: &StepReport| {
            run.min_cfl_bound = run.min_cfl_bound.min(report.bounds.cfl);
            run.steps += 1;
            run.reached_time = simulation.time();
            let state = FluidState::of(simulation.particles(), params.rho0, &tank);
            run.max_speed_ratio = run.max_speed_ratio.max(state.max_speed / free_fall);
            run.max_density_error = run.max_density_error.max(state.mean_density_error);
            stop(simulation.time(), &state).map_or(Ok(()), Err)
        },
    );
    let end = simulation.run_until(scene.end_time, &mut observe);
    run.failure = end.err().map(|error| match error {
        RunError::Step(error) => Failure::Engine(error.to_string()),
        RunError::Observer(failure) => failure,
    });
    run
}

/// One search: a scene, a configuration, an integrator, and its bracket.
#[derive(Debug, Clone, PartialEq)]
pub struct Search {
    /// The scene.
    pub scene: StabilityScene,
    /// The configuration.
    pub configuration: Configuration,
    /// The integrator.
    pub integrator: Integrator,
    /// The scene's acoustic step h/c (s).
    pub acoustic_step: f64,
    /// The scene's CFL number lambda.
    pub cfl: f64,
    /// The bisection's bracket.
    pub bracket: Bracket,
    /// Every trial of the bisection, in the order run.
    pub trials: Vec<Trial>,
    /// Trials above the unstable end, at [`PROBE_FACTORS`] times it (up to [`HIGH`] h/c):
    /// a stable one shows that stability is not monotone in dt here.
    pub probes: Vec<Trial>,
}

impl Search {
    /// The trial at the bracket's stable end, if any.
    pub fn stable_trial(&self) -> Option<&Trial> {
        self.trial_at(self.bracket.stable?)
    }

    /// The trial at the bracket's unstable end, if any.
    pub fn unstable_trial(&self) -> Option<&Trial> {
        self.trial_at(self.bracket.unstable?)
    }

    fn trial_at(&self, dt: f64) -> Option<&Trial> {
        self.trials.iter().find(|t| t.dt == dt)
    }

    /// Whether every probe above the unstable end was unstable too (true without probes).
    pub fn monotone(&self) -> bool {
        self.probes.iter().all(|t| !t.stable())
    }

    /// The largest stable step over h/c; 0 if none in range was stable.
    pub fn stable_over_acoustic(&self) -> f64 {
        self.bracket
            .stable
            .map_or(0.0, |dt| dt / self.acoustic_step)
    }

    /// The largest stable step over the engine's CFL bound `lambda h / (c + v_max)`, v_max
    /// the largest fluid speed of the stable run; `None` if none was stable.
    pub fn stable_over_cfl(&self) -> Option<f64> {
        self.stable_trial().map(|t| t.dt / t.run.min_cfl_bound)
    }
}

/// Runs the search of `scene` with `configuration` and `integrator`.
pub fn search(
    scene: StabilityScene,
    configuration: &Configuration,
    integrator: Integrator,
) -> Search {
    let acoustic_step = scene.acoustic_step();
    let mut trials = Vec::new();
    let bracket = largest_stable(LOW * acoustic_step, HIGH * acoustic_step, TOLERANCE, |dt| {
        let trial = run_trial(&scene.scene(configuration, integrator, dt));
        let stable = trial.stable();
        trials.push(trial);
        stable
    });
    let probes = bracket.unstable.map_or(Vec::new(), |unstable| {
        PROBE_FACTORS
            .iter()
            .map(|factor| factor * unstable)
            .filter(|&dt| dt <= HIGH * acoustic_step)
            .map(|dt| run_trial(&scene.scene(configuration, integrator, dt)))
            .collect()
    });
    Search {
        scene,
        configuration: *configuration,
        integrator,
        acoustic_step,
        cfl: scene.scene(configuration, integrator, 1.0).params.cfl,
        bracket,
        trials,
        probes,
    }
}

/// What to search.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityConfig {
    /// The scenes.
    pub scenes: Vec<StabilityScene>,
    /// The configurations.
    pub configurations: Vec<Configuration>,
    /// The first-order walls' configurations, searched beside their Adami counterparts
    /// ([`Configuration::first_order_walls`]).
    pub wall_configurations: Vec<Configuration>,
    /// The integrators.
    pub integrators: Vec<Integrator>,
    /// The limit study's example dam breaks.
    pub blow_up: BlowUpConfig,
}

impl StabilityConfig {
    /// Default: both scenes, all 36 configurations and the 4 of the first-order walls, both
    /// integrators (160 searches), and the limit study's example dam breaks at a/dx = 10, 20
    /// and 40. Quick: the linear-clamped law only (12 configurations, 48 searches; the other
    /// laws' searches are short, most fail within a few steps, but the clamped ones carry the
    /// comparison of the kernel sets), Adami's walls only, and the example dam breaks at
    /// a/dx = 10.
    pub fn new(size: Size) -> Self {
        let (configurations, wall_configurations) = match size {
            Size::Default | Size::Full => {
                (Configuration::all(), Configuration::first_order_walls())
            }
            Size::Quick => (Configuration::with_eoses(&[Eos::LinearClamped]), Vec::new()),
        };
        Self {
            scenes: StabilityScene::ALL.to_vec(),
            configurations,
            wall_configurations,
            integrators: Integrator::ALL.to_vec(),
            blow_up: BlowUpConfig::new(size),
        }
    }
}

/// Every search, scenes outermost, then configurations in [`Configuration::all`] order, then
/// integrators.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityCheck {
    /// The searches with Adami's walls.
    pub searches: Vec<Search>,
    /// The searches of [`StabilityConfig::wall_configurations`], in the same order.
    pub wall_searches: Vec<Search>,
    /// The engine's blow-up limits against the runs.
    pub blow_up: BlowUpStudy,
}

/// Runs every search of `config` and the limit study ([`blow_up`]): in parallel over searches
/// and runs (each is deterministic, and they are collected in order), the example dam breaks
/// beside the searches, then every search's unstable end.
pub fn run(config: &StabilityConfig, progress: &Progress) -> StabilityCheck {
    let mut jobs = Vec::new();
    for &scene in &config.scenes {
        for configuration in config
            .configurations
            .iter()
            .chain(&config.wall_configurations)
        {
            for &integrator in &config.integrators {
                jobs.push((scene, *configuration, integrator));
            }
        }
    }
    let examples = 2 * config.blow_up.resolutions.len();
    progress.set_length((jobs.len() + examples) as u64);
    let (searches, examples) = rayon::join(
        || {
            jobs.par_iter()
                .map(|(scene, configuration, integrator)| {
                    let found = search(*scene, configuration, *integrator);
                    progress.inc(1);
                    found
                })
                .collect::<Vec<_>>()
        },
        || blow_up::run_examples(&config.blow_up, progress),
    );
    let (searches, wall_searches): (Vec<Search>, Vec<Search>) = searches
        .into_iter()
        .partition(|s| s.configuration.walls == WallTreatment::Adami);
    let unstable = searches.iter().filter(|s| s.bracket.unstable.is_some());
    progress.set_length((jobs.len() + examples.len() + unstable.count()) as u64);
    let unstable_ends = blow_up::run_unstable_ends(&searches, progress);
    let blow_up = BlowUpStudy {
        examples,
        unstable_ends,
    };
    StabilityCheck {
        searches,
        wall_searches,
        blow_up,
    }
}
