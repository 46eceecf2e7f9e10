//! The dam break against the experiment: Martin & Moyce's (1952) column of width a and
//! height 2a at the back wall of a tank 4a long (`data/scenes/dam_break_2d.toml`, built at
//! any resolution by [`dam_break_scene`]), for
//!
//! - the example configuration ([`Configuration::example`]) at several resolutions a/dx
//!   (20, 40, 80 by default);
//! - every configuration ([`Configuration::all`]: kernel set x symmetric form x equation of
//!   state) at one resolution (a/dx = 40);
//! - the example configuration in 3D (the column and the tank a deep), at a coarse
//!   resolution;
//! - each kernel set with the example's form and equation of state and the first-order
//!   walls ([`Configuration::first_order_walls`]) at the sweep's resolution, beside their
//!   Adami counterparts in the sweep.
//!
//! Every [`SAMPLE_INTERVAL`] a run records the surge front and the residual column height at
//! the back wall (defined in [`surface`] so that lone spray does not count), in the usual
//! dimensionless form `Z = x_front / a` against `T = t sqrt(2 g / a)` and `H = height / (2a)`
//! against `tau = t sqrt(g / a)`, and the horizontal velocity of the fluid's centre of mass,
//! whose initial slope is checked against the potential-flow value of [`release`]. The runs
//! stop at `T = 3.2` (the front reaches the far wall, Z = 4, at about T = 3); the example's
//! runs up to [`DamBreakConfig::long_resolution`] go on to `tau = 5.3`, the end of the
//! experiment's height table but one point. [`experiment`] compares the curves with the
//! measurements. A run that blows up (by the scene-relative limits of
//! [`Scene::run_params`]) is a result: its samples up to then and the error.
//!
//! The example's runs (the resolutions and 3D, not the sweep) also sample the scene's
//! far-wall pressure probes every `probe_interval` ([`probes`]).
//!
//! The run loop [`simulate`] calls an observer after the start and after every step, so
//! that a study can record what it needs (the surface here, frames for the animation, and
//! probe time series) without a loop of its own.

mod animation;
pub mod experiment;
pub mod probes;
pub mod release;
mod report;
pub mod surface;

pub use report::write_dam_break_report;

use super::configuration::{Configuration, dam_break_scene};
use crate::checks::Size;
use crate::progress::Progress;
use probes::{ProbeRecorder, ProbeTrace};
use rayon::prelude::*;
use serde::Serialize;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::NeighbourGrid;
use sph_core::simulation::{self, every_step};
use sph_core::{Kind, Particles, Scene, Space, StepReport, Vector};
use std::time::Instant;
use surface::Surface;

/// The summary section of the dam break.
pub const SECTION: &str = "dynamics-dam-break";
/// Time between samples (s): 0.035 in T, 0.025 in tau for the example's a = 0.4 m.
pub const SAMPLE_INTERVAL: f64 = 0.005;
/// Where the front runs stop, in T: the front meets the far wall (Z = 4) at about T = 3.
pub const FRONT_END: f64 = 3.2;
/// Where the long runs stop, in tau: past the experiment's height table up to tau = 5.25
/// (its last point, tau = 7.4, would double the cost for one point).
pub const HEIGHT_END: f64 = 5.3;

/// Which runs the check makes.
#[derive(Debug, Clone, PartialEq)]
pub struct DamBreakConfig {
    /// The resolutions a/dx of the example configuration, in 2D.
    pub resolutions: Vec<usize>,
    /// The configurations run at [`DamBreakConfig::sweep_resolution`].
    pub configurations: Vec<Configuration>,
    /// The resolution of the sweep over configurations.
    pub sweep_resolution: usize,
    /// The first-order walls' configurations, run at the sweep's resolution beside their
    /// Adami counterparts in the sweep ([`Configuration::first_order_walls`]).
    pub wall_configurations: Vec<Configuration>,
    /// The resolution of the 3D run (none: no 3D run).
    pub resolution_3d: Option<usize>,
    /// The example's 2D runs up to this resolution run to [`HEIGHT_END`], the others to
    /// [`FRONT_END`].
    pub long_resolution: usize,
    /// The resolution of the animated run (one of `resolutions`).
    pub animation_resolution: usize,
    /// The resolution whose probes the summary quotes (one of `resolutions`).
    pub probe_resolution: usize,
    /// Frames of the animation.
    pub frames: usize,
}

impl DamBreakConfig {
    /// Default: a/dx = 20, 40, 80, every configuration at 40, 3D at 10, the animation and
    /// the quoted probes at 40. Quick: a/dx = 10 and 20, the four kernel sets with the
    /// example's form and equation of state at 10, 3D at 6, the animation and the probes at
    /// 20.
    pub fn new(size: Size) -> Self {
        let example = Configuration::example();
        match size {
            Size::Default | Size::Full => Self {
                resolutions: vec![20, 40, 80],
                configurations: Configuration::all(),
                sweep_resolution: 40,
                wall_configurations: Configuration::first_order_walls(),
                resolution_3d: Some(10),
                long_resolution: 40,
                animation_resolution: 40,
                probe_resolution: 40,
                frames: 40,
            },
            Size::Quick => Self {
                resolutions: vec![10, 20],
                configurations: sph_kernels::KernelSetName::ALL
                    .iter()
                    .map(|&kernel_set| Configuration {
                        kernel_set,
                        ..example
                    })
                    .collect(),
                sweep_resolution: 10,
                wall_configurations: Vec::new(),
                resolution_3d: Some(6),
                long_resolution: 20,
                animation_resolution: 20,
                probe_resolution: 20,
                frames: 30,
            },
        }
    }

    /// The runs, each once: the example at every resolution, then the sweep (the example at
    /// the sweep's resolution is the resolution study's run), then 3D.
    pub fn cases(&self) -> Vec<Case> {
        let example = Configuration::example();
        let mut cases: Vec<Case> = self
            .resolutions
            .iter()
            .map(|&a_over_dx| Case {
                study: Study::Resolution,
                configuration: example,
                dim: 2,
                a_over_dx,
                long: a_over_dx <= self.long_resolution,
            })
            .collect();
        let swept = self
            .configurations
            .iter()
            .filter(|&&c| !(c == example && self.resolutions.contains(&self.sweep_resolution)))
            .map(|&configuration| Case {
                study: Study::Configurations,
                configuration,
                dim: 2,
                a_over_dx: self.sweep_resolution,
                long: false,
            });
        cases.extend(swept);
        cases.extend(self.wall_configurations.iter().map(|&configuration| Case {
            study: Study::Walls,
            configuration,
            dim: 2,
            a_over_dx: self.sweep_resolution,
            long: false,
        }));
        cases.extend(self.resolution_3d.map(|a_over_dx| Case {
            study: Study::ThreeD,
            configuration: example,
            dim: 3,
            a_over_dx,
            long: false,
        }));
        cases
    }
}

/// The study a run was made for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Study {
    /// The example configuration at several resolutions.
    #[serde(rename = "resolution")]
    Resolution,
    /// Every configuration at one resolution.
    #[serde(rename = "configuration")]
    Configurations,
    /// The example configuration in 3D.
    #[serde(rename = "3d")]
    ThreeD,
    /// The first-order walls at the sweep's resolution.
    #[serde(rename = "walls")]
    Walls,
}

/// One run's setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Why it is run.
    pub study: Study,
    /// Kernel set, form, equation of state.
    pub configuration: Configuration,
    /// 2 or 3.
    pub dim: usize,
    /// Resolution: the column's width over the spacing.
    pub a_over_dx: usize,
    /// Runs on to [`HEIGHT_END`] in tau (else it stops at [`FRONT_END`] in T).
    pub long: bool,
}

impl Case {
    /// Whether the run samples its scene's probes: the example's runs, not the sweep's or
    /// the wall treatment's.
    pub fn samples_probes(&self) -> bool {
        matches!(self.study, Study::Resolution | Study::ThreeD)
    }

    /// Its scene, to its end time.
    pub fn scene(&self) -> Scene {
        let scene = dam_break_scene(self.a_over_dx, self.dim, &self.configuration, 1.0);
        let scales = Scales::of(&scene);
        let end_time = if self.long {
            HEIGHT_END / scales.tau_rate()
        } else {
            FRONT_END / scales.t_rate()
        };
        dam_break_scene(self.a_over_dx, self.dim, &self.configuration, end_time)
    }
}

/// The dam break's scales: the column's width a, its height and gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// The column's width a (m).
    pub width: f64,
    /// The column's height (m), 2a.
    pub height: f64,
    /// The tank's inner length (m), 4a.
    pub tank: f64,
    /// g (m/s^2).
    pub gravity: f64,
    /// The rest density rho0 (kg/m^2 in 2D, kg/m^3 in 3D).
    pub density: f64,
    /// The numerical sound speed c (m/s).
    pub sound_speed: f64,
}

impl Scales {
    /// The scales of a dam-break scene.
    ///
    /// # Panics
    /// If the scene is not a dam break.
    pub fn of(scene: &Scene) -> Self {
        let sph_core::Geometry::DamBreak(dam) = &scene.geometry else {
            panic!("a dam-break scene")
        };
        Self {
            width: dam.fluid[0],
            height: dam.fluid[1],
            tank: dam.tank[0],
            gravity: scene.params.gravity,
            density: scene.params.rho0,
            sound_speed: scene.params.sound_speed,
        }
    }

    /// `rho0 g 2a`, the column's hydrostatic pressure at the floor (N/m in 2D, Pa in 3D):
    /// the scale of the wall pressures.
    pub fn pressure(&self) -> f64 {
        self.density * self.gravity * self.height
    }

    /// The depth of the water once it has settled over the whole floor (m): the column's
    /// area spread over the tank's length, `a 2a / 4a = a/2`.
    pub fn settled_depth(&self) -> f64 {
        self.width * self.height / self.tank
    }

    /// `sqrt(2 g / a)`: T per second.
    pub fn t_rate(&self) -> f64 {
        (2.0 * self.gravity / self.width).sqrt()
    }

    /// `sqrt(g / a)`: tau per second.
    pub fn tau_rate(&self) -> f64 {
        (self.gravity / self.width).sqrt()
    }
}

/// One sample of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Front and height (m).
    pub surface: Surface,
    /// The fluid's centre-of-mass velocity along x, `sum m v_x / sum m` (m/s).
    pub mean_velocity_x: f64,
    /// The largest fluid speed (m/s).
    pub max_speed: f64,
}

/// One frame of the animation: every fluid particle's position (x, y) and speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time (s).
    pub time: f64,
    /// (x, y, |v|) per fluid particle (m, m, m/s).
    pub particles: Vec<(f64, f64, f64)>,
}

/// One run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Its setting.
    pub case: Case,
    /// Its scales.
    pub scales: Scales,
    /// Samples every [`SAMPLE_INTERVAL`] from t = 0.
    pub samples: Vec<Sample>,
    /// Steps taken.
    pub steps: u64,
    /// The error that stopped it, if any.
    pub failure: Option<String>,
    /// Animation frames (the animated run only).
    pub frames: Vec<Frame>,
    /// The probes' time series, in the scene's order (none if [`Case::samples_probes`] is
    /// false or the scene has no probes).
    pub probes: Vec<ProbeTrace>,
}

impl Run {
    /// `(T, Z)` per sample.
    pub fn front_curve(&self) -> Vec<(f64, f64)> {
        let s = self.scales;
        self.samples
            .iter()
            .map(|x| (x.time * s.t_rate(), x.surface.front / s.width))
            .collect()
    }

    /// `(tau, H)` per sample.
    pub fn height_curve(&self) -> Vec<(f64, f64)> {
        let s = self.scales;
        self.samples
            .iter()
            .map(|x| (x.time * s.tau_rate(), x.surface.height / s.height))
            .collect()
    }

    /// Whether fluid left the tank through the far wall: a fluid particle more than a
    /// spacing beyond the wall's inner face (the run is broken even if the blow-up limits
    /// did not stop it).
    pub fn left_tank(&self) -> bool {
        let dx = self.scales.width / self.case.a_over_dx as f64;
        self.samples
            .iter()
            .any(|x| x.surface.front_any > self.scales.tank + dx)
    }

    /// Completed, with its fluid in the tank: the runs compared with the experiment.
    pub fn is_sound(&self) -> bool {
        self.failure.is_none() && !self.left_tank()
    }

    /// Z at `t_scaled` (T), if the run got there.
    pub fn front_at(&self, t_scaled: f64) -> Option<f64> {
        let curve = self.front_curve();
        (curve.last()?.0 >= t_scaled).then(|| experiment::interpolate(&curve, t_scaled))
    }
}

/// The runs and the experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct DamBreakCheck {
    /// The configuration of the check.
    pub config: DamBreakConfig,
    /// The runs, in [`DamBreakConfig::cases`] order.
    pub runs: Vec<Run>,
    /// Martin & Moyce's tables.
    pub experiment: experiment::Experiment,
}

impl DamBreakCheck {
    /// The example's run at `a_over_dx` in 2D, if made.
    pub fn example_at(&self, a_over_dx: usize) -> Option<&Run> {
        self.runs.iter().find(|r| {
            r.case.dim == 2
                && r.case.a_over_dx == a_over_dx
                && r.case.configuration == Configuration::example()
        })
    }

    /// The runs of the sweep over configurations (the example's included), in
    /// configuration order.
    pub fn sweep(&self) -> Vec<&Run> {
        self.config
            .configurations
            .iter()
            .filter_map(|c| {
                self.runs.iter().find(|r| {
                    r.case.dim == 2
                        && r.case.a_over_dx == self.config.sweep_resolution
                        && r.case.configuration == *c
                })
            })
            .collect()
    }
}

/// Makes every run of `config`, in parallel (each run is deterministic, and the results are
/// collected in order, so the check is the same for any number of threads).
pub fn run(config: &DamBreakConfig, progress: &Progress) -> DamBreakCheck {
    let cases = config.cases();
    progress.set_length(cases.len() as u64);
    let runs = cases
        .par_iter()
        .map(|case| {
            let animated = case.dim == 2
                && case.a_over_dx == config.animation_resolution
                && case.configuration == Configuration::example();
            let frames = if animated { config.frames } else { 0 };
            let run = run_case(case, frames);
            progress.inc(1);
            run
        })
        .collect();
    DamBreakCheck {
        config: config.clone(),
        runs,
        experiment: experiment::Experiment::martin_moyce(),
    }
}

/// Runs one case, recording `frames` animation frames evenly over its time (none if 0).
pub fn run_case(case: &Case, frames: usize) -> Run {
    let scene = case.scene();
    match case.dim {
        2 => run_scene::<DVec2>(case, &scene, frames),
        _ => run_scene::<DVec3>(case, &scene, frames),
    }
}

/// Runs `scene` (a dam break, e.g. [`Case::scene`] changed by a test) as `case`, recording
/// `frames` animation frames and, if the case samples them, the scene's probes.
///
/// # Panics
/// If the scene's probes do not make a sampler (a scene that validates always does).
pub fn run_scene<V: Space>(case: &Case, scene: &Scene, frames: usize) -> Run {
    let sampled = case.samples_probes() && !scene.probes.is_empty();
    let mut recorder = Recorder::<V>::new(scene, frames, sampled);
    let outcome = simulate::<V>(scene, |time, particles, _| {
        recorder.observe(time, particles)
    });
    Run {
        case: *case,
        scales: Scales::of(scene),
        samples: recorder.samples,
        steps: outcome.steps,
        failure: outcome.failure,
        frames: recorder.frames,
        probes: recorder
            .probes
            .map_or(Vec::new(), ProbeRecorder::into_traces),
    }
}

/// How a simulation ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Steps taken.
    pub steps: u64,
    /// The error that stopped it before its end time, if any.
    pub failure: Option<String>,
    /// Wall-clock seconds spent stepping (the observer's time left out).
    pub step_seconds: f64,
}

/// Runs `scene` to its end time with the scene-relative blow-up limits
/// ([`Scene::run_params`]), calling `observe(time, particles, report)` at the start (with no
/// report) and after every step (the arrays are re-sorted between steps: an observer must
/// not keep indices).
///
/// # Panics
/// If the scene does not build in `V`'s dimension or its parameters are invalid.
pub fn simulate<V: Space>(
    scene: &Scene,
    mut observe: impl FnMut(f64, &Particles<V>, Option<&StepReport>),
) -> Outcome {
    let particles = scene.build::<V>().expect("the dam-break scene builds");
    let mut run = simulation::Run::new(particles, scene.run_params()).expect("valid parameters");
    observe(0.0, run.particles(), None);
    let mut observer_seconds = 0.0;
    let mut watch = every_step(|run: &mut simulation::Run<V>, report: &StepReport| {
        let start = Instant::now();
        observe(run.time(), run.particles(), Some(report));
        observer_seconds += start.elapsed().as_secs_f64();
    });
    let start = Instant::now();
    let result = run.run_until(scene.end_time, &mut watch);
    let seconds = start.elapsed().as_secs_f64();
    Outcome {
        steps: run.steps(),
        failure: result.err().map(|error| error.to_string()),
        step_seconds: seconds - observer_seconds,
    }
}

/// The observer of a run: samples every [`SAMPLE_INTERVAL`], animation frames and probes.
pub(crate) struct Recorder<V> {
    dx: f64,
    h: f64,
    min_neighbours: usize,
    grid: NeighbourGrid<V>,
    pub(crate) samples: Vec<Sample>,
    next_sample: f64,
    frames: Vec<Frame>,
    frame_interval: f64,
    frame_count: usize,
    probes: Option<ProbeRecorder<V>>,
}

impl<V: Vector> Recorder<V> {
    pub(crate) fn new(scene: &Scene, frames: usize, probes: bool) -> Self {
        let (dx, h) = (scene.spacing, scene.params.h);
        Self {
            dx,
            h,
            min_neighbours: surface::min_neighbours::<V>(h, dx),
            grid: NeighbourGrid::new(h),
            samples: Vec::new(),
            next_sample: 0.0,
            frames: Vec::new(),
            frame_interval: scene.end_time / frames.saturating_sub(1).max(1) as f64,
            frame_count: frames,
            probes: probes.then(|| ProbeRecorder::new(scene)),
        }
    }

    /// Samples at the first step at or past each sample time (times within a round-off of
    /// it count), and a frame and the probes likewise.
    pub(crate) fn observe(&mut self, time: f64, particles: &Particles<V>) {
        let due = |next: f64| time >= next - 1e-9 * SAMPLE_INTERVAL;
        if due(self.next_sample) {
            let sample = self.sample(time, particles);
            self.samples.push(sample);
            self.next_sample += SAMPLE_INTERVAL;
        }
        let next_frame = self.frames.len() as f64 * self.frame_interval;
        if self.frames.len() < self.frame_count && due(next_frame) {
            self.frames.push(frame(time, particles));
        }
        if let Some(probes) = &mut self.probes {
            probes.observe(time, particles);
        }
    }

    fn sample(&mut self, time: f64, particles: &Particles<V>) -> Sample {
        let fluid = || (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid);
        let mass: f64 = fluid().map(|i| particles.mass[i]).sum();
        let momentum_x: f64 = fluid()
            .map(|i| particles.mass[i] * particles.velocity[i].component(0))
            .sum();
        Sample {
            time,
            surface: surface::measure(
                particles,
                self.dx,
                self.h,
                self.min_neighbours,
                &mut self.grid,
            ),
            mean_velocity_x: momentum_x / mass,
            max_speed: fluid()
                .map(|i| particles.velocity[i].length())
                .fold(0.0, f64::max),
        }
    }
}

fn frame<V: Vector>(time: f64, particles: &Particles<V>) -> Frame {
    Frame {
        time,
        particles: (0..particles.len())
            .filter(|&i| particles.kind[i] == Kind::Fluid)
            .map(|i| {
                let (x, v) = (particles.position[i], particles.velocity[i]);
                (x.component(0), x.component(1), v.length())
            })
            .collect(),
    }
}
