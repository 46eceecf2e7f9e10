//! Check 5: density formulations in motion. The 2D dam break of
//! `data/scenes/dam_break_2d.toml` (a 0.4 m x 0.8 m column at the left wall of a 1.6 m tank,
//! muller set, form A, c = 40 m/s, symplectic Euler) with summation and with continuity
//! density (Fourtakas diffusion, delta = 0.1, hydrostatic initial density), each with the
//! linear equation of state clamped (the example scene) and unclamped (the notes' law).
//!
//! With summation density the surface particles start at about 0.6 rho0 (the top corner), so
//! the unclamped law pulls them in violently; the example scene had to clamp negative
//! pressure. With continuity density every particle starts at its hydrostatic density, the
//! surface at rho0, and nothing pulls it. Measured every [`SAMPLE_INTERVAL`]: the surge front
//! (the largest x of a fluid particle), in Martin & Moyce's units `Z = x/a` against
//! `T = t sqrt(2 g / a)` with a the column's width; the largest fluid speed against the
//! free-fall speed `sqrt(2 g H)` from the column's height; the mean density error. The largest
//! speed is also reported up to the front's arrival at the far wall (before the splash).
//! A run that blows up (by the scene-relative limits `simulate` uses, `Scene::run_params`)
//! is a result: its samples up to then and the error.

mod report;

pub use report::{SPEED_MARGIN, summary_rows, write_density_report};

use super::{Check, Size, run_part};
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use sph_core::glam::DVec2;
use sph_core::simulation::{self, every_step};
use sph_core::{DensityDiffusion, DensityFormulation, Eos, Kind, Particles, Scene, StepReport};

/// The check's subcommand and summary section.
const NAME: &str = "density";

/// The density check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Density;

impl Check for Density {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "Density formulations in motion: the 2D dam break with summation and continuity \
         density, with the linear EOS clamped and unclamped"
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = DensityCheckConfig::new(size);
        run_part(report, NAME, |p| run(&config, p), write_density_report)
    }
}

/// The example scene, read at build time so that the check does not depend on the working
/// folder.
const SCENE: &str = include_str!("../../../../data/scenes/dam_break_2d.toml");
/// Time between samples (s).
pub const SAMPLE_INTERVAL: f64 = 0.01;
/// Density diffusion of the continuity runs.
pub const DIFFUSION: DensityDiffusion = DensityDiffusion::Fourtakas { delta: 0.1 };

/// How long the dam breaks run.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityCheckConfig {
    /// Simulated time (s).
    pub end_time: f64,
}

impl DensityCheckConfig {
    /// 0.6 s by default (the front reaches the far wall at about 0.45 s), 0.15 s quick.
    pub fn new(size: Size) -> Self {
        Self {
            end_time: match size {
                Size::Quick => 0.15,
                Size::Default | Size::Full => 0.6,
            },
        }
    }
}

/// One configuration: density formulation and equation of state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// Summation or continuity.
    pub density: DensityFormulation,
    /// Linear, clamped or not.
    pub eos: Eos,
}

impl Variant {
    /// The four runs, the example scene first.
    pub const ALL: [Variant; 4] = [
        Variant {
            density: DensityFormulation::Summation,
            eos: Eos::LinearClamped,
        },
        Variant {
            density: DensityFormulation::Summation,
            eos: Eos::Linear,
        },
        Variant {
            density: DensityFormulation::Continuity,
            eos: Eos::Linear,
        },
        Variant {
            density: DensityFormulation::Continuity,
            eos: Eos::LinearClamped,
        },
    ];

    /// "summation" or "continuity".
    pub fn density_name(&self) -> &'static str {
        match self.density {
            DensityFormulation::Summation => "summation",
            DensityFormulation::Continuity => "continuity",
        }
    }

    /// "linear-clamped" or "linear".
    pub fn eos_name(&self) -> &'static str {
        match self.eos {
            Eos::LinearClamped => "linear-clamped",
            _ => "linear",
        }
    }

    /// The example scene with this variant, run to `end_time`.
    pub fn scene(&self, end_time: f64) -> Scene {
        let mut scene = Scene::from_toml_str(SCENE).expect("the example scene is valid");
        scene.end_time = end_time;
        scene.params.eos = self.eos;
        scene.params.density = self.density;
        scene.params.density_diffusion =
            (self.density == DensityFormulation::Continuity).then_some(DIFFUSION);
        scene
    }
}

/// One sample of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// The largest x of a fluid particle (m).
    pub front: f64,
    /// The largest fluid speed (m/s).
    pub max_speed: f64,
    /// Mean `|rho/rho0 - 1|` over the fluid.
    pub mean_density_error: f64,
}

/// One run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Its configuration.
    pub variant: Variant,
    /// Samples every [`SAMPLE_INTERVAL`] and at the end.
    pub samples: Vec<Sample>,
    /// Steps taken.
    pub steps: u64,
    /// The error that stopped it, if any.
    pub failure: Option<String>,
    /// The largest speed over every step (m/s).
    pub max_speed: f64,
    /// The largest speed before the front reached the far wall (m/s).
    pub max_speed_before_impact: f64,
    /// When the front reached the far wall (s), if it did.
    pub impact_time: Option<f64>,
}

/// The dam breaks, and the scene's scales.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityCheck {
    /// The runs, in [`Variant::ALL`] order.
    pub runs: Vec<Run>,
    /// The column's width a (m).
    pub width: f64,
    /// The column's height H (m).
    pub height: f64,
    /// The tank's inner width (m).
    pub tank: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// The simulated time asked for (s).
    pub end_time: f64,
}

impl DensityCheck {
    /// The free-fall speed `sqrt(2 g H)` (m/s).
    pub fn free_fall_speed(&self) -> f64 {
        (2.0 * self.gravity * self.height).sqrt()
    }
}

/// Runs the four dam breaks.
pub fn run(config: &DensityCheckConfig, progress: &Progress) -> DensityCheck {
    let reference = Variant::ALL[0].scene(config.end_time);
    let samples = (config.end_time / SAMPLE_INTERVAL).round() as u64;
    progress.set_length(samples * Variant::ALL.len() as u64);
    let runs = Variant::ALL
        .iter()
        .map(|v| run_one(v, config.end_time, progress))
        .collect();
    let fluid = &reference.geometry;
    let (tank, height) = (fluid.tank().map_or(0.0, |t| t[0]), fluid.fluid_height());
    let width = match fluid {
        sph_core::Geometry::DamBreak(d) => d.fluid[0],
        _ => 0.0,
    };
    DensityCheck {
        runs,
        width,
        height,
        tank,
        gravity: reference.params.gravity,
        end_time: config.end_time,
    }
}

fn run_one(variant: &Variant, end_time: f64, progress: &Progress) -> Run {
    let scene = variant.scene(end_time);
    let particles = scene.build::<DVec2>().expect("the example scene builds");
    // The blow-up limits `simulate` uses: scene-relative (see `Scene::run_params`).
    let mut simulation =
        simulation::Run::new(particles, scene.run_params()).expect("valid parameters");
    let tank = scene.geometry.tank().map_or(f64::INFINITY, |t| t[0]);
    let dx = scene.spacing;
    let mut run = Run {
        variant: *variant,
        samples: vec![sample(simulation.particles(), &scene, 0.0)],
        steps: 0,
        failure: None,
        max_speed: 0.0,
        max_speed_before_impact: 0.0,
        impact_time: None,
    };
    let mut next = SAMPLE_INTERVAL;
    let mut observe = every_step(|simulation: &mut simulation::Run<DVec2>, _: &StepReport| {
        let time = simulation.time();
        run.steps += 1;
        let now = sample(simulation.particles(), &scene, time);
        run.max_speed = run.max_speed.max(now.max_speed);
        if run.impact_time.is_none() {
            run.max_speed_before_impact = run.max_speed;
            if now.front >= tank - dx {
                run.impact_time = Some(now.time);
            }
        }
        if time >= next - 1e-12 || time >= end_time {
            run.samples.push(now);
            next += SAMPLE_INTERVAL;
            progress.inc(1);
        }
    });
    if let Err(error) = simulation.run_until(end_time, &mut observe) {
        run.failure = Some(error.to_string());
    }
    run
}

fn sample(particles: &Particles<DVec2>, scene: &Scene, time: f64) -> Sample {
    let rho0 = scene.params.rho0;
    let fluid = || (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid);
    let count = fluid().count() as f64;
    Sample {
        time,
        front: fluid()
            .map(|i| particles.position[i].x)
            .fold(f64::MIN, f64::max),
        max_speed: fluid()
            .map(|i| particles.velocity[i].length())
            .fold(0.0, f64::max),
        mean_density_error: fluid()
            .map(|i| (particles.density[i] / rho0 - 1.0).abs())
            .sum::<f64>()
            / count,
    }
}
