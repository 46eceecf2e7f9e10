//! Study 1 of the dynamics check: clustering (the tensile and pairing instabilities), to test
//! the notes' claim that the `muller` set's spiky gradient "gives more repulsive pressure at
//! short distances and thus avoids clustering".
//!
//! **Scenes** (2D), each from a lattice with small seeded random velocities (components
//! uniform in `+-` [`RANDOM_VELOCITY`] c, so that nothing but an instability moves a
//! particle by a sizeable part of dx within a run):
//!
//! - [`SceneKind::Tension`]: a square block of fluid on a lattice of spacing `(1 + e) dx`
//!   ([`STRAIN`] e) with the lattice mass of spacing dx, so its summation density is about
//!   `rho0 / (1 + e)^2` and the unclamped linear law gives it a uniform tension. Wall
//!   particles continue the same lattice on all four sides (a closed box, [`wall_layers`]
//!   covering one support radius), so the tension is uniform up to the walls and persists;
//!   no gravity. Linear law, and the clamped law as the control that removes the tension.
//! - [`SceneKind::Compression`]: the same block at spacing `(1 - e) dx`, under a uniform
//!   pressure; every equation of state of [`configuration::EOSES`].
//! - [`SceneKind::DamBreak`]: the example dam break ([`configuration::dam_break_scene`]) at a
//!   small a/dx, a free surface where summation density is deficient; every equation of state.
//!
//! Every kernel set x the three symmetric forms. The blocks use h = 2 dx, symplectic Euler,
//! an adaptive step capped at the CFL bound at rest `cfl h / c`, and the example scene's
//! artificial viscosity (alpha = 0.05); their dynamics depend only on the strain, the
//! perturbation in units of c, alpha, h/dx and the block's size, so the run length is given
//! in acoustic times h/c. The dam break is the example scene as it stands (c = 40 m/s).
//!
//! **Metrics** ([`metrics`]), over the fluid particles with fluid and wall particles as
//! neighbours, every 1/[`SAMPLES`] of the run: the nearest-neighbour distance over dx
//! (minimum, 1st and 5th percentile), the fraction of particles with a neighbour closer than
//! 0.5 dx (the *clustering fraction*), the number of pairs closer than 0.3 dx; at the end,
//! the nearest-neighbour histogram and the pair-correlation function g(r), normalised by the
//! starting lattice's number density (`1/s^2`; see [`metrics::pair_correlation`]). A run
//! that blows up is a result: its samples up to the failure, the failing step and the
//! error; its end state is the last sample's.
//!
//! **Verdict rule** (the verdict follows from it, not from a reading of the numbers; the 5 %
//! was set after a first look at prototype runs, so the summary also states the range of
//! thresholds over which the verdict holds): a run *clusters* if its largest clustering
//! fraction over the run exceeds [`CLUSTERED_FRACTION`] (5 %). The claim is tested in every
//! scene and equation of state where the naive set it is contrasted with, `poly6-only`,
//! clusters in at least one form (the clamped tension block, the control, is left out: it
//! has no tension). In each, `muller` *avoids clustering* if none of its three forms
//! clusters. The claim is **supported** if muller avoids clustering in every tested case,
//! **not supported** if in none, **mixed** otherwise. The summary also counts the cases in
//! which muller clusters less than poly6-only. The control passes if no set clusters
//! without tension.
//!
//! **Measured** (default size, largest clustering fraction, worst of the three forms):
//! under compression poly6-only pairs up (0.94 to 0.96 of the particles) and muller, cubic
//! and Wendland C2 not at all (0.000): there the spiky gradient's repulsion at short range
//! does what the notes say. Under tension every set clusters but Wendland C2 (poly6-only
//! 0.74, muller 0.64, cubic 0.21, Wendland 0.036): the pressure force is then attractive,
//! and spiky's gradient, largest at r = 0, pulls pairs together as hard as poly6's (muller's
//! tension block also shoots tightly bound pairs through the walls). In the dam break with
//! the unclamped law or Tait muller clusters as much as poly6-only (0.80 to 0.85 against
//! 0.77 to 0.79) and 5 of its 6 runs blow up; with the clamped law (no tension) it stays at
//! 0.022 while poly6-only reaches 0.70. So the claim holds where the pressure is positive
//! and fails where there is tension: **mixed** by the rule, for any threshold from 0.022 to
//! 0.64. The clamped tension block (the control) does not move off its lattice.

pub mod metrics;
mod report;

pub use report::write_clustering_report;

use super::configuration::{self, Configuration, EOSES, FORMS};
use crate::checks::Size;
use crate::progress::Progress;
use metrics::NeighbourStatistics;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use sph_core::glam::DVec2;
use sph_core::lattice::block_points;
use sph_core::simulation::{Run, every_step};
use sph_core::{
    Eos, Integrator, Kind, Params, Particles, PressureForm, StepError, StepReport, TimeStep,
    Viscosity, lattice_mass,
};
use sph_kernels::{KernelSet, KernelSetName, KernelSetVisitor};

/// The study's section of the summary.
pub const SECTION: &str = "dynamics-clustering";

/// The blocks' lattice spacing dx (m), whose lattice mass the particles get.
pub const DX: f64 = 0.01;
/// The blocks' support radius h = 2 dx (m), as in the example scene.
pub const H: f64 = 2.0 * DX;
/// Rest density (kg/m^2).
pub const RHO0: f64 = 1000.0;
/// The blocks' sound speed (m/s); times are given in h/c, so its value sets only the units.
pub const SOUND_SPEED: f64 = 10.0;
/// The blocks' strain e: spacing `(1 + e) dx` in tension, `(1 - e) dx` in compression, a
/// density change of about `-+2e` = 10 % and a pressure of about `-+0.1 rho0 c^2`.
pub const STRAIN: f64 = 0.05;
/// Amplitude of the random velocity components, in units of c. Over a block run of
/// `T = 200 h/c` a particle moving freely at this speed goes `1e-4 x 200 h = 0.04 dx`, so
/// the perturbation alone brings no pair within 0.5 dx: clustering needs an instability.
pub const RANDOM_VELOCITY: f64 = 1e-4;
/// Monaghan's alpha of the blocks (beta = 0): the example scene's.
pub const ARTIFICIAL_ALPHA: f64 = 0.05;
/// A run *clusters* if at some sample more than this fraction of its fluid particles have a
/// neighbour closer than 0.5 dx (its [`ClusteringRun::max_close_fraction`]). A lattice has
/// none, and the perturbation alone brings none that close ([`RANDOM_VELOCITY`]); 5 % is 10
/// of the 200 particles of the quick dam break and 29 of a default block's 576, above the
/// few pairs an impact pushes together for a moment. The report states the range of
/// thresholds over which its verdict would stay the same.
pub const CLUSTERED_FRACTION: f64 = 0.05;
/// Samples per run (plus the start).
pub const SAMPLES: usize = 40;
/// Width of the bins of g(r) and of the nearest-neighbour histograms (in dx).
pub const BIN_WIDTH: f64 = 0.05;
/// Bins of g(r), to `40 x 0.05 = 2 dx` (the support radius).
pub const PAIR_CORRELATION_BINS: usize = 40;
/// Bins of the nearest-neighbour histograms, to `30 x 0.05 = 1.5 dx` (the last one also
/// takes the particles beyond).
pub const HISTOGRAM_BINS: usize = 30;

/// The three scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    /// A block in uniform tension, held by walls on all sides.
    Tension,
    /// A block in uniform compression, held by walls on all sides.
    Compression,
    /// The example dam break at a small a/dx.
    DamBreak,
}

impl SceneKind {
    /// Every scene, in report order.
    pub const ALL: [SceneKind; 3] = [
        SceneKind::Tension,
        SceneKind::Compression,
        SceneKind::DamBreak,
    ];

    /// The name used in files.
    pub const fn as_str(self) -> &'static str {
        match self {
            SceneKind::Tension => "tension",
            SceneKind::Compression => "compression",
            SceneKind::DamBreak => "dam-break",
        }
    }

    /// The equations of state the scene runs with: in tension the linear law and the
    /// clamped one (the control, no tension); otherwise all of [`EOSES`].
    pub fn eoses(self) -> &'static [Eos] {
        match self {
            SceneKind::Tension => &[Eos::Linear, Eos::LinearClamped],
            SceneKind::Compression | SceneKind::DamBreak => &EOSES,
        }
    }

    /// The blocks' starting spacing over dx, `1 + e` or `1 - e`; 1 for the dam break.
    pub fn spacing_ratio(self) -> f64 {
        match self {
            SceneKind::Tension => 1.0 + STRAIN,
            SceneKind::Compression => 1.0 - STRAIN,
            SceneKind::DamBreak => 1.0,
        }
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusteringConfig {
    /// Fluid particles along each side of the blocks.
    pub block_side: usize,
    /// The blocks' run length in acoustic times h/c.
    pub block_duration: f64,
    /// The dam break's resolution a/dx (the column's width over the spacing).
    pub dam_break_a_over_dx: usize,
    /// The dam break's simulated time (s).
    pub dam_break_end_time: f64,
    /// Seed of the random velocities.
    pub seed: u64,
    /// The scenes.
    pub scenes: Vec<SceneKind>,
    /// The kernel sets.
    pub kernel_sets: Vec<KernelSetName>,
    /// The pressure forms.
    pub forms: Vec<PressureForm>,
}

impl ClusteringConfig {
    /// Every scene, kernel set and symmetric form: blocks of 24 x 24 (16 x 16 quick) for
    /// 200 h/c (quick 120), the dam break at a/dx = 20 to 0.6 s (quick a/dx = 10 to 0.3 s;
    /// the front reaches the far wall at about 0.45 s).
    pub fn new(size: Size) -> Self {
        let (block_side, block_duration, dam_break_a_over_dx, dam_break_end_time) = match size {
            Size::Quick => (16, 120.0, 10, 0.3),
            Size::Default | Size::Full => (24, 200.0, 20, 0.6),
        };
        Self {
            block_side,
            block_duration,
            dam_break_a_over_dx,
            dam_break_end_time,
            seed: 11,
            scenes: SceneKind::ALL.to_vec(),
            kernel_sets: KernelSetName::ALL.to_vec(),
            forms: FORMS.to_vec(),
        }
    }

    /// Every case, scenes outermost, then as [`Configuration::with_eoses`] orders them.
    pub fn cases(&self) -> Vec<Case> {
        self.scenes
            .iter()
            .flat_map(|&scene| {
                Configuration::with_eoses(scene.eoses())
                    .into_iter()
                    .filter(|c| self.kernel_sets.contains(&c.kernel_set))
                    .filter(|c| self.forms.contains(&c.form))
                    .map(move |configuration| Case {
                        scene,
                        configuration,
                    })
            })
            .collect()
    }
}

/// One run: a scene with a configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Case {
    /// The scene.
    pub scene: SceneKind,
    /// Kernel set, form and equation of state.
    pub configuration: Configuration,
}

/// One sample of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Steps taken.
    pub step: u64,
    /// Time (s).
    pub time: f64,
    /// The nearest-neighbour statistics.
    pub statistics: NeighbourStatistics,
}

/// The step that failed and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The step that failed (1 for the first).
    pub step: u64,
    /// The time reached before it (s).
    pub time: f64,
    /// The engine's error.
    pub message: String,
}

/// One run's measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusteringRun {
    /// What ran.
    pub case: Case,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// The lattice spacing dx the distances are given in (m).
    pub dx: f64,
    /// The acoustic time h/c (s).
    pub acoustic_time: f64,
    /// The simulated time asked for (s).
    pub end_time: f64,
    /// The start and every 1/[`SAMPLES`] of the run up to the end or the failure.
    pub samples: Vec<Sample>,
    /// Why the run stopped early, if it did.
    pub failure: Option<Failure>,
    /// The fluid positions at the last sample (m).
    pub end_positions: Vec<DVec2>,
    /// Their nearest-neighbour distances over dx.
    pub end_nearest: Vec<f64>,
    /// g(r) at the last sample, on bins of [`BIN_WIDTH`] dx.
    pub pair_correlation: Vec<f64>,
    /// The number density g(r) is normalised by, the starting lattice's `1/s^2` (1/m^2).
    pub number_density: f64,
}

impl ClusteringRun {
    /// The largest clustering fraction over the samples (NaN if any is NaN).
    pub fn max_close_fraction(&self) -> f64 {
        crate::report::max_nan(self.samples.iter().map(|s| s.statistics.close_fraction))
    }

    /// Whether the run clusters ([`CLUSTERED_FRACTION`]); a NaN fraction counts as clustered.
    pub fn clusters(&self) -> bool {
        let fraction = self.max_close_fraction();
        fraction.is_nan() || fraction > CLUSTERED_FRACTION
    }

    /// The statistics at the last sample.
    pub fn last(&self) -> &Sample {
        self.samples.last().expect("every run has its start sample")
    }
}

/// Everything the study measured.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusteringStudy {
    /// What was asked.
    pub config: ClusteringConfig,
    /// The runs, in [`ClusteringConfig::cases`] order.
    pub runs: Vec<ClusteringRun>,
}

impl ClusteringStudy {
    /// The runs of one scene and equation of state.
    pub fn of(&self, scene: SceneKind, eos: Eos) -> impl Iterator<Item = &ClusteringRun> {
        self.runs
            .iter()
            .filter(move |r| r.case.scene == scene && r.case.configuration.eos == eos)
    }

    /// The largest clustering fraction of a kernel set in one scene and equation of state,
    /// the worst of its forms (NaN if it did not run).
    pub fn worst_close_fraction(&self, scene: SceneKind, eos: Eos, set: KernelSetName) -> f64 {
        crate::report::max_nan(
            self.of(scene, eos)
                .filter(|r| r.case.configuration.kernel_set == set)
                .map(ClusteringRun::max_close_fraction),
        )
    }

    /// The scene and equation-of-state pairs that ran, in report order.
    pub fn scene_eoses(&self) -> Vec<(SceneKind, Eos)> {
        let mut pairs: Vec<(SceneKind, Eos)> = Vec::new();
        for run in &self.runs {
            let pair = (run.case.scene, run.case.configuration.eos);
            if !pairs.contains(&pair) {
                pairs.push(pair);
            }
        }
        pairs
    }
}

/// Runs every case, in parallel over the cases (each deterministic, so the results do not
/// depend on the thread count).
pub fn run(config: &ClusteringConfig, progress: &Progress) -> ClusteringStudy {
    let cases = config.cases();
    progress.set_length(cases.len() as u64);
    let runs = cases
        .par_iter()
        .map(|case| {
            let run = run_case(case, config);
            progress.inc(1);
            run
        })
        .collect();
    ClusteringStudy {
        config: config.clone(),
        runs,
    }
}

/// The starting state of a case: particles, parameters, dx, end time and g's number density.
struct Start {
    particles: Particles<DVec2>,
    params: Params,
    dx: f64,
    end_time: f64,
    number_density: f64,
}

/// Runs one case to its end time or its failure, sampling every 1/[`SAMPLES`] of it.
pub fn run_case(case: &Case, config: &ClusteringConfig) -> ClusteringRun {
    let Start {
        particles,
        params,
        dx,
        end_time,
        number_density,
    } = match case.scene {
        SceneKind::DamBreak => dam_break(case, config),
        SceneKind::Tension | SceneKind::Compression => block(case, config),
    };
    let sample = |particles: &Particles<DVec2>, step, time| Sample {
        step,
        time,
        statistics: NeighbourStatistics::measure(particles, dx),
    };
    let mut samples = vec![sample(&particles, 0, 0.0)];
    let mut last = particles.clone();
    let mut failure = None;
    // `Run::new` validates what the study built; the parameters are fixed and valid.
    let mut run = Run::new(particles, params).expect("the study's parameters are valid");
    let interval = end_time / SAMPLES as f64;
    let (mut next, mut reached) = (interval, (0, 0.0));
    let mut observe = every_step(|run: &mut Run<DVec2>, report: &StepReport| {
        reached = (report.step, report.time);
        let (step, time) = reached;
        if time >= next * (1.0 - 1e-12) || time >= end_time * (1.0 - 1e-12) {
            samples.push(sample(run.particles(), step, time));
            last.clone_from(run.particles());
            next += interval;
        }
    });
    if let Err(error) = run.run_until(end_time * (1.0 - 1e-12), &mut observe) {
        let error = error.into_step();
        failure = Some(Failure {
            step: failed_step(&error).unwrap_or(reached.0 + 1),
            time: reached.1,
            message: error.to_string(),
        });
    }
    let fluid: Vec<usize> = (0..last.len())
        .filter(|&i| last.kind[i] == Kind::Fluid)
        .collect();
    ClusteringRun {
        case: *case,
        fluid_particles: fluid.len(),
        dx,
        acoustic_time: params.h / params.sound_speed,
        end_time,
        samples,
        failure,
        end_positions: fluid.iter().map(|&i| last.position[i]).collect(),
        end_nearest: metrics::nearest_neighbour_distances(&last, dx),
        pair_correlation: metrics::pair_correlation(
            &last,
            dx,
            number_density,
            BIN_WIDTH,
            PAIR_CORRELATION_BINS,
        ),
        number_density,
    }
}

/// The step an error names, if it names one.
fn failed_step(error: &StepError) -> Option<u64> {
    match *error {
        StepError::BlowUp { step, .. }
        | StepError::TimeStepTooLarge { step, .. }
        | StepError::StepCollapsed { step, .. }
        | StepError::PressureSolve { step, .. }
        | StepError::TooManyExcluded { step, .. } => Some(step),
        StepError::Params(_) | StepError::NoFluid => None,
    }
}

/// The example dam break at the configured a/dx, with the random velocities added.
fn dam_break(case: &Case, config: &ClusteringConfig) -> Start {
    let scene = configuration::dam_break_scene(
        config.dam_break_a_over_dx,
        2,
        &case.configuration,
        config.dam_break_end_time,
    );
    let mut particles = scene
        .build::<DVec2>()
        .expect("the example scene builds at any a/dx");
    let params = scene.run_params();
    add_random_velocities(&mut particles, params.sound_speed, config.seed);
    Start {
        particles,
        params,
        dx: scene.spacing,
        end_time: scene.end_time,
        number_density: scene.spacing.powi(-2),
    }
}

/// The wall layers of a block at spacing `spacing`: enough to cover one support radius,
/// `ceil(h / spacing)`.
pub fn wall_layers(spacing: f64) -> usize {
    (H / spacing - 1e-9).ceil() as usize
}

/// The block of a tension or compression case: `side x side` fluid particles on a lattice
/// of spacing `s` (the scene's ratio times dx) with the lattice mass of dx, walls continuing
/// the lattice on every side, and the random velocities.
fn block(case: &Case, config: &ClusteringConfig) -> Start {
    let spacing = case.scene.spacing_ratio() * DX;
    let mass = case
        .configuration
        .kernel_set
        .visit::<DVec2, _>(H, LatticeMass);
    let (side, layers) = (config.block_side, wall_layers(spacing));
    let outer = side + 2 * layers;
    let origin = DVec2::splat(-(layers as f64) * spacing);
    let extent = side as f64 * spacing;
    let mut particles = Particles::with_capacity(outer * outer);
    for x in block_points(origin, &[outer, outer], spacing) {
        let inside = x.x > 0.0 && x.x < extent && x.y > 0.0 && x.y < extent;
        let kind = if inside { Kind::Fluid } else { Kind::Wall };
        particles.push(kind, x, DVec2::ZERO, mass, RHO0);
    }
    add_random_velocities(&mut particles, SOUND_SPEED, config.seed);
    let rest_step = Params::default().cfl * H / SOUND_SPEED;
    let mut params = Params {
        h: H,
        rho0: RHO0,
        sound_speed: SOUND_SPEED,
        viscosity: Viscosity::Artificial {
            alpha: ARTIFICIAL_ALPHA,
            beta: 0.0,
        },
        gravity: 0.0,
        time_step: TimeStep::Adaptive {
            max_dt: rest_step,
            min_dt: None,
        },
        integrator: Integrator::SymplecticEuler,
        ..Params::default()
    };
    case.configuration.apply(&mut params);
    Start {
        particles,
        params,
        dx: DX,
        end_time: config.block_duration * H / SOUND_SPEED,
        number_density: spacing.powi(-2),
    }
}

/// Gives every fluid particle velocity components uniform in `+-` [`RANDOM_VELOCITY`] c,
/// from `seed`, in index order.
fn add_random_velocities(particles: &mut Particles<DVec2>, sound_speed: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let amplitude = RANDOM_VELOCITY * sound_speed;
    for i in 0..particles.len() {
        if particles.kind[i] == Kind::Fluid {
            particles.velocity[i] = DVec2::new(
                amplitude * rng.random_range(-1.0..1.0),
                amplitude * rng.random_range(-1.0..1.0),
            );
        }
    }
}

/// The lattice mass of spacing [`DX`] with a kernel set's density kernel.
struct LatticeMass;

impl KernelSetVisitor<DVec2> for LatticeMass {
    type Output = f64;
    fn visit<S: KernelSet<DVec2>>(self, set: S) -> f64 {
        lattice_mass(&set.density(), RHO0, DX)
    }
}
