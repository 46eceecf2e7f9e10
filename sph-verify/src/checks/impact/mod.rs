//! Check 9: wall pressures of a dam break against experiment. The dam break of Lobovsky et
//! al. (2014), H = 300 mm (`data/scenes/lobovsky_2d.toml`), in 2D, with the experiment's
//! sensors on the downstream wall at 3, 30 and 80 mm (P1, P3, P4), against the experiment's
//! digitised curves (`data/reference/lobovsky_2014_h300.csv`, see [`reference`]).
//!
//! **Runs.** The shipped scene at dx = 10 and 5 mm, and one-factor-at-a-time variations of
//! it at dx = 10 mm ([`Change`]): each other kernel set; the pressure-sum and mean-pressure
//! forms; summation density with the clamped EOS (the example dam break's); each implicit
//! solver, with each wall treatment; the sound speed at 35 and 50 m/s; Molteni–Colagrossi and
//! no density diffusion; the first-order wall treatment (`walls = "adami-mls"`); and
//! [`ENSEMBLE`] runs of the shipped scene at dx = 10 mm with the fluid lattice jittered
//! by 1e-3 dx (the flow after impact is chaotic, and the experiment was repeated about 100
//! times: their spread is the run-to-run noise). Every run carries every sensor three times,
//! once per [`ProbeReading`], sampled every step. `--quick`: the shipped scene at dx = 10 mm
//! to T = 4 (10 mm is the coarsest spacing of which 1610, 600 and 300 mm are multiples).
//! `--full` (about an hour on two cores) adds the shipped scene at dx = 2.5 mm, every
//! one-factor variation at dx = 5 mm too, and the shipped scene in 3D at dx = 10 mm (the
//! tank's 150 mm width, the sensors on its middle plane; 27 times the particles of the 2D
//! run, which is why the default size leaves it out). Left out: the combinations of two or
//! more changes (one factor at a time).
//!
//! **Figures** ([`metrics`]), in the experiment's units, p / (rho0 g H) against
//! T = t sqrt(g/H): the impact time (the first 1 ms mean above 0.1 at P1); the P1 peak, the
//! largest 1 ms mean, and its ratio to the experiment's 2.84; the RMS difference of each
//! sensor's 50 ms mean history from the experiment's curve over T in [2.2, 7]; the fraction
//! of samples after each sensor's own impact that read p <= 0.
//!
//! **Verdicts**, each rule stated before the numbers: within each factor, the variant with
//! the lowest history RMS (the mean over the three sensors) comes closest; a difference
//! within the ensemble's spread of that mean (its largest minus its smallest) is a tie. The
//! goals of the shipped scene (impact within 0.1 of the experiment's, P1 peak within 0.7 to
//! 1.6 of 2.84, every RMS at most 0.15, at most 5 % non-positive samples) are pass or fail.

pub mod metrics;
pub mod reference;
mod report;

pub use report::write_impact_report;

use super::{Check, Size, run_part};
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::KernelSetName;
use sph_core::probes::{Probe, ProbeReading};
use sph_core::simulation::{self, every_step};
use sph_core::{
    DensityDiffusion, DensityFormulation, Eos, Kind, PressureForm, PressureSolver, Scene, Space,
    StepReport, Vector, WallTreatment,
};

/// The check's subcommand and summary section.
const NAME: &str = "impact";

/// The impact check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Impact;

impl Check for Impact {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "Wall pressures of the Lobovsky et al. (2014) dam break against the experiment: \
         impact time, peak, histories, by wall reading, kernel set, form, density, solver"
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = ImpactConfig::new(size);
        run_part(report, NAME, |p| run(&config, p), write_impact_report)
    }
}

/// The shipped scene, read at build time so that the check does not depend on the working
/// folder.
pub const SCENE: &str = include_str!("../../../../data/scenes/lobovsky_2d.toml");

/// Jittered runs of the shipped scene at dx = 10 mm, besides the unjittered one.
pub const ENSEMBLE: u64 = 2;

/// The jitter of the ensemble's fluid lattice, over dx.
pub const JITTER: f64 = 1e-3;

/// The experiment's sensors: name and height above the floor (m).
pub const SENSORS: [(&str, f64); 3] = [("P1", 0.003), ("P3", 0.03), ("P4", 0.08)];

/// What one run changes from the shipped scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Nothing: the shipped scene.
    Shipped,
    /// Another kernel set.
    KernelSet(KernelSetName),
    /// Another pressure form.
    Form(PressureForm),
    /// Summation density with the clamped linear EOS and no diffusion.
    Summation,
    /// An implicit solver at tolerance 1e-3 (summation density, clamped EOS: its pressure
    /// comes from the solve), with a wall treatment.
    Solver(PressureSolver, WallTreatment),
    /// Another wall treatment.
    Walls(WallTreatment),
    /// Another sound speed (m/s).
    SoundSpeed(f64),
    /// Another density diffusion (`None`: none).
    Diffusion(Option<DensityDiffusion>),
    /// The fluid lattice jittered with this seed.
    Jitter(u64),
    /// The scene in 3D: the column and the tank [`DEPTH`] deep, the sensors on the middle
    /// plane.
    ThreeD,
}

/// The experiment's tank width, the 3D scene's depth (m).
pub const DEPTH: f64 = 0.15;

impl Change {
    /// The factor it varies: the group of its verdict.
    pub fn factor(&self) -> &'static str {
        match self {
            Change::Shipped | Change::Jitter(_) => "ensemble",
            Change::KernelSet(_) => "kernel set",
            Change::Form(_) => "pressure form",
            Change::Summation => "density",
            Change::Solver(..) => "solver",
            Change::Walls(_) => "wall treatment",
            Change::ThreeD => "dimension",
            Change::SoundSpeed(_) => "sound speed",
            Change::Diffusion(_) => "density diffusion",
        }
    }

    /// The variant's value of its factor, as files and plots name it.
    pub fn label(&self) -> String {
        match self {
            Change::Shipped => "shipped".into(),
            Change::KernelSet(k) => k.as_str().into(),
            Change::Form(f) => f.as_str().into(),
            Change::Summation => "summation, clamped EOS".into(),
            Change::Solver(s, WallTreatment::Adami) => s.as_str().into(),
            Change::Solver(s, walls) => format!("{s}, {walls}"),
            Change::Walls(w) => w.as_str().into(),
            Change::SoundSpeed(c) => format!("c = {c} m/s"),
            Change::Diffusion(None) => "no diffusion".into(),
            Change::Diffusion(Some(DensityDiffusion::MolteniColagrossi { .. })) => {
                "molteni-colagrossi".into()
            }
            Change::Diffusion(Some(DensityDiffusion::Fourtakas { .. })) => "fourtakas".into(),
            Change::Jitter(seed) => format!("jitter {seed}"),
            Change::ThreeD => "3D".into(),
        }
    }

    /// The shipped scene's value of this variant's factor, for the verdict's comparison.
    pub fn shipped_label(&self, scene: &Scene) -> String {
        let params = &scene.params;
        match self {
            Change::Shipped | Change::Jitter(_) => "shipped".into(),
            Change::KernelSet(_) => params.kernel_set.as_str().into(),
            Change::Form(_) => params.pressure_form.as_str().into(),
            Change::Summation => "continuity, linear EOS".into(),
            Change::Solver(..) => params.solver.as_str().into(),
            Change::Walls(_) => params.walls.as_str().into(),
            Change::ThreeD => format!("{}D", scene.dim),
            Change::SoundSpeed(_) => format!("c = {} m/s", params.sound_speed),
            Change::Diffusion(_) => Change::Diffusion(params.density_diffusion).label(),
        }
    }

    fn apply(&self, scene: &mut Scene) {
        let params = &mut scene.params;
        match *self {
            Change::Shipped | Change::Jitter(_) => {}
            Change::KernelSet(k) => params.kernel_set = k,
            Change::Form(f) => params.pressure_form = f,
            Change::Summation => {
                params.density = DensityFormulation::Summation;
                params.density_diffusion = None;
                params.eos = Eos::LinearClamped;
            }
            Change::Solver(s, walls) => {
                params.solver = s;
                params.walls = walls;
                params.density = DensityFormulation::Summation;
                params.density_diffusion = None;
                params.eos = Eos::LinearClamped;
                params.pressure_solve.density_tolerance = 1e-3;
                params.pressure_solve.divergence_tolerance = 1e-3;
            }
            Change::SoundSpeed(c) => params.sound_speed = c,
            Change::Diffusion(d) => params.density_diffusion = d,
            Change::Walls(w) => params.walls = w,
            Change::ThreeD => {
                scene.dim = 3;
                let sph_core::Geometry::DamBreak(dam) = &mut scene.geometry else {
                    unreachable!("the shipped scene is a dam break")
                };
                dam.fluid.push(DEPTH);
                dam.tank.push(DEPTH);
            }
        }
    }
}

/// One run: its spacing and its change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// Particle spacing dx (m); h = 2 dx.
    pub spacing: f64,
    /// What it changes.
    pub change: Change,
}

impl Variant {
    /// The shipped scene with this variant's spacing and change, to `end_time`, with every
    /// sensor once per reading (probes named `SENSOR-READING`).
    pub fn scene(&self, end_time: f64) -> Scene {
        let mut scene = shipped();
        scene.end_time = end_time;
        scene.spacing = self.spacing;
        scene.params.h = 2.0 * self.spacing;
        self.change.apply(&mut scene);
        let face = scene.geometry.tank().expect("the scene has a tank")[0];
        let at = |y: f64| [face, y, DEPTH / 2.0][..scene.dim].to_vec();
        scene.probes = SENSORS
            .iter()
            .flat_map(|&(name, y)| {
                ProbeReading::ALL
                    .map(|reading| Probe::new(format!("{name}-{reading}"), at(y)).read_by(reading))
            })
            .collect();
        scene
    }
}

/// The shipped scene.
pub fn shipped() -> Scene {
    Scene::from_toml_str(SCENE).expect("the shipped Lobovsky scene is valid")
}

/// How large a study.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactConfig {
    /// The runs.
    pub variants: Vec<Variant>,
    /// Simulated time (s).
    pub end_time: f64,
}

impl ImpactConfig {
    /// The runs of `size` (see the [module documentation](self)).
    pub fn new(size: Size) -> Self {
        let t = |scaled: f64| scaled * (reference::HEIGHT / reference::GRAVITY).sqrt();
        let at = |spacing, change| Variant { spacing, change };
        if size == Size::Quick {
            return Self {
                variants: vec![at(0.01, Change::Shipped)],
                end_time: t(4.0),
            };
        }
        let coarse = 0.01;
        let mut variants = vec![at(0.005, Change::Shipped), at(coarse, Change::Shipped)];
        if size == Size::Full {
            variants.insert(0, at(0.0025, Change::Shipped));
        }
        let shipped = shipped();
        let changes = KernelSetName::ALL
            .into_iter()
            .filter(|&k| k != shipped.params.kernel_set)
            .map(Change::KernelSet)
            .chain([
                Change::Form(PressureForm::PressureSum),
                Change::Form(PressureForm::MeanPressure),
                Change::Summation,
            ])
            .chain(
                [PressureSolver::Iisph, PressureSolver::Dfsph]
                    .into_iter()
                    .flat_map(|solver| {
                        WallTreatment::ALL.map(|walls| Change::Solver(solver, walls))
                    }),
            )
            .chain(
                WallTreatment::ALL
                    .into_iter()
                    .filter(|&w| w != shipped.params.walls)
                    .map(Change::Walls),
            )
            .chain([
                Change::SoundSpeed(35.0),
                Change::SoundSpeed(50.0),
                Change::Diffusion(Some(DensityDiffusion::MolteniColagrossi { delta: 0.1 })),
                Change::Diffusion(None),
            ])
            .chain((1..=ENSEMBLE).map(Change::Jitter));
        let changes: Vec<Change> = changes.collect();
        variants.extend(changes.iter().map(|&change| at(coarse, change)));
        if size == Size::Full {
            let unjittered = changes.iter().filter(|c| !matches!(c, Change::Jitter(_)));
            variants.extend(unjittered.map(|&change| at(0.005, change)));
            variants.push(at(coarse, Change::ThreeD));
        }
        Self {
            variants,
            end_time: t(7.0),
        }
    }
}

/// One run's record: every probe's pressure at every step.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Its configuration.
    pub variant: Variant,
    /// The probes' names, in the order of each sample's pressures.
    pub probes: Vec<String>,
    /// The sample times (s).
    pub times: Vec<f64>,
    /// The probes' pressures at each sample (Pa, 2D: N/m), probe-major: `pressures[k]` is
    /// probe k's series.
    pub pressures: Vec<Vec<f64>>,
    /// The time steps taken (s), one per sample after the first.
    pub steps: Vec<f64>,
    /// The error that stopped it, if any.
    pub failure: Option<String>,
    /// Wall-clock seconds of its steps.
    pub seconds: f64,
}

impl Run {
    /// The series of probe `name`, if it has one.
    pub fn series(&self, name: &str) -> Option<&[f64]> {
        let k = self.probes.iter().position(|p| p == name)?;
        Some(&self.pressures[k])
    }
}

/// The study: the runs in [`ImpactConfig::variants`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactCheck {
    /// The runs.
    pub runs: Vec<Run>,
    /// The simulated time asked for (s).
    pub end_time: f64,
    /// The shipped scene.
    pub scene: Scene,
}

/// Runs every variant, two at a time on the thread pool (each run's own passes are
/// parallel too; a run's results do not depend on the thread count).
pub fn run(config: &ImpactConfig, progress: &Progress) -> ImpactCheck {
    let millis = |t: f64| (t * 1e3) as u64;
    progress.set_length(millis(config.end_time) * config.variants.len() as u64);
    let runs = config
        .variants
        .par_iter()
        .with_max_len(1)
        .map(|v| run_one(v, config.end_time, progress))
        .collect();
    ImpactCheck {
        runs,
        end_time: config.end_time,
        scene: shipped(),
    }
}

/// Runs one variant to `end_time`, sampling its probes after every step.
pub fn run_one(variant: &Variant, end_time: f64, progress: &Progress) -> Run {
    let scene = variant.scene(end_time);
    match scene.dim {
        2 => run_scene::<DVec2>(variant, &scene, progress),
        _ => run_scene::<DVec3>(variant, &scene, progress),
    }
}

/// [`run_one`] in `V::DIM` dimensions, `scene` the variant's.
fn run_scene<V: Space>(variant: &Variant, scene: &Scene, progress: &Progress) -> Run {
    let end_time = scene.end_time;
    let mut particles = scene.build::<V>().expect("the variant's scene builds");
    if let Change::Jitter(seed) = variant.change {
        jitter(&mut particles, JITTER * scene.spacing, seed);
    }
    // The blow-up limits and the domain `simulate` uses.
    let mut simulation =
        simulation::Run::new(particles, scene.run_params()).expect("valid parameters");
    if let Some(domain) = scene.domain() {
        simulation = simulation.with_domain(domain);
    }
    let mut sampler = scene
        .probe_sampler(simulation.params())
        .expect("the probes are valid");
    let probes: Vec<String> = scene.probes.iter().map(|p| p.name.clone()).collect();
    let mut run = Run {
        variant: *variant,
        pressures: vec![Vec::new(); probes.len()],
        probes,
        times: Vec::new(),
        steps: Vec::new(),
        failure: None,
        seconds: 0.0,
    };
    let mut record = |run: &mut Run, particles: &_, time: f64| {
        run.times.push(time);
        for (series, sample) in run.pressures.iter_mut().zip(sampler.sample(particles)) {
            series.push(sample.pressure);
        }
    };
    record(&mut run, simulation.particles(), 0.0);
    let start = std::time::Instant::now();
    let mut shown = 0;
    let mut observe = every_step(|simulation: &mut simulation::Run<V>, report: &StepReport| {
        run.steps.push(report.dt);
        record(&mut run, simulation.particles(), simulation.time());
        let now = (simulation.time().min(end_time) * 1e3) as u64;
        progress.inc(now - shown);
        shown = now;
    });
    if let Err(error) = simulation.run_until(end_time, &mut observe) {
        run.failure = Some(error.to_string());
    }
    progress.inc(((end_time * 1e3) as u64).saturating_sub(shown));
    run.seconds = start.elapsed().as_secs_f64();
    run
}

/// Moves every fluid particle by a uniform random offset in `[-amount, amount]` on each axis.
fn jitter<V: Vector>(particles: &mut sph_core::Particles<V>, amount: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for i in 0..particles.len() {
        if particles.kind[i] == Kind::Fluid {
            let offset = V::from_fn(|_| rng.random_range(-amount..=amount));
            particles.position[i] += offset;
        }
    }
}
