//! Rescaling: the notes say that parameters must be re-derived when a scene is rescaled, e.g.
//! from 0.1 litre to 10 litres. The base column (lattice mass, linear EOS, `c = 10 sqrt(g H)`)
//! rescaled with `sph_core::survival::rescale::rescale` to 0.1 l and 10 l in both modes:
//!
//! - **count kept** (Froude scaling): lengths by `s = (V'/V)^(1/3)`, velocities and c by
//!   `sqrt(s)`, masses by `s^D`. Every dimensionless group of the run (`g H / c^2`, h/dx, the
//!   CFL number, alpha) is the same, so the dimensionless results must agree up to the
//!   round-off that the changed numbers carry through the run;
//! - **spacing kept**: dx and h kept, more (or fewer) particles, c and dt re-derived: the same
//!   `g H / c^2` at another resolution H/dx, so the results differ by the resolution error;
//!
//! and a **control** with the count-kept geometry but the 1-litre scene's sound speed, whose
//! `g H / c^2` is s times the base's: the column compresses by s times as much, so it must
//! disagree. Compared: the settled mean density error, the hydrostatic pressure error and the
//! interior's mean pressure over `rho0 g H`, and the settled height over H, each with its own
//! H.

use super::{LitreColumn, SoundSpeed, SurvivalConfig};
use crate::parallel;
use crate::progress::Progress;
use sph_core::glam::DVec2;
use sph_core::survival::calibration::{Settled, SettlingOptions, settle};
use sph_core::survival::rescale::{RescaleMode, rescale};
use sph_core::{Eos, Scene};
use sph_kernels::KernelSetName;

/// The study's section of the summary.
pub const SECTION: &str = "survival-rescaling";

/// The volumes the base column is rescaled to, over its own.
pub const VOLUME_RATIOS: [f64; 2] = [0.1, 10.0];

/// The largest difference of a count-kept run's dimensionless figures from the base run's
/// that still counts as agreement. A count-kept run is the base run with every input
/// multiplied by a power of s, so the two differ only by the rounding of those products (one
/// ulp, `eps = 2.2e-16` relative, in each input) carried through the run. The settling run
/// is damped (the relaxation) and then free for 6 acoustic crossings with artificial
/// viscosity, so a perturbation is not amplified by more than the run's number of steps
/// (about 1e3 at H/dx = 40) times the number of particles a sum adds (about 1e2): `1e5 eps`,
/// about 2e-11. 1e-9 leaves a factor 50 above that; a chaotic run, whose differences grow
/// exponentially to the size of the particle noise (1e-4 and more), would exceed it.
pub const ROUND_OFF: f64 = 1e-9;

/// The base scene's sound speed.
pub const SOUND_SPEED: SoundSpeed = SoundSpeed::TenRootGh;

/// What a run is: the base scene, a rescaling, or the control.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The 1-litre scene itself.
    Base,
    /// Rescaled in one mode.
    Rescaled(RescaleMode),
    /// Rescaled with the count kept, then given the base scene's sound speed.
    UnscaledSoundSpeed,
}

impl Variant {
    /// "base", "count kept", "spacing kept" or "c unscaled".
    pub fn as_str(self) -> &'static str {
        match self {
            Variant::Base => "base",
            Variant::Rescaled(RescaleMode::KeepCount) => "count kept",
            Variant::Rescaled(RescaleMode::KeepSpacing) => "spacing kept",
            Variant::UnscaledSoundSpeed => "c unscaled",
        }
    }
}

/// One run of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RescaleCase {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The volume over the base scene's (1 for the base).
    pub volume_ratio: f64,
    /// What the run is.
    pub variant: Variant,
}

impl RescaleCase {
    /// The case's scene, or why it cannot be made.
    pub fn scene(&self, column: &LitreColumn) -> Result<Scene, String> {
        let base = column.scene(self.kernel_set, SOUND_SPEED.value(column), Eos::Linear);
        let mode = match self.variant {
            Variant::Base => return Ok(base),
            Variant::Rescaled(mode) => mode,
            Variant::UnscaledSoundSpeed => RescaleMode::KeepCount,
        };
        let mut scene = rescale(&base, self.volume_ratio, mode)
            .map_err(|e| e.to_string())?
            .scene;
        if self.variant == Variant::UnscaledSoundSpeed {
            scene.params.sound_speed = base.params.sound_speed;
        }
        Ok(scene)
    }
}

/// One run: its case, its scene's figures and what it measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RescaleRun {
    /// The case.
    pub case: RescaleCase,
    /// Its scene's fluid particles (0 if there is no scene).
    pub fluid_particles: usize,
    /// H/dx.
    pub resolution: f64,
    /// The sound speed over `sqrt(g H)`.
    pub sound_speed_ratio: f64,
    /// The settled state, or why there is none.
    pub result: Result<Settled, String>,
}

/// The study's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Rescaling {
    /// The base column.
    pub column: LitreColumn,
    /// Kernel sets outermost, then [`cases`]' order.
    pub runs: Vec<RescaleRun>,
}

impl Rescaling {
    /// The run of one kernel set, volume and variant.
    pub fn find(
        &self,
        kernel_set: KernelSetName,
        volume_ratio: f64,
        variant: Variant,
    ) -> Option<&RescaleRun> {
        self.runs.iter().find(|r| {
            r.case.kernel_set == kernel_set
                && r.case.volume_ratio == volume_ratio
                && r.case.variant == variant
        })
    }
}

/// Per kernel set: the base, then per volume ratio count kept, spacing kept and the control.
pub fn cases(kernel_sets: &[KernelSetName]) -> Vec<RescaleCase> {
    let mut cases = Vec::new();
    for &kernel_set in kernel_sets {
        cases.push(RescaleCase {
            kernel_set,
            volume_ratio: 1.0,
            variant: Variant::Base,
        });
        for volume_ratio in VOLUME_RATIOS {
            for variant in [
                Variant::Rescaled(RescaleMode::KeepCount),
                Variant::Rescaled(RescaleMode::KeepSpacing),
                Variant::UnscaledSoundSpeed,
            ] {
                cases.push(RescaleCase {
                    kernel_set,
                    volume_ratio,
                    variant,
                });
            }
        }
    }
    cases
}

/// Runs the study (in parallel, the largest scenes first).
pub fn run(config: &SurvivalConfig, progress: &Progress) -> Rescaling {
    let cases = cases(&config.rescale_sets);
    progress.set_length(cases.len() as u64);
    let column = config.column;
    let cost = |case: &RescaleCase| match case.variant {
        // Particles by s^2 and steps by s: s^3, the volume ratio.
        Variant::Rescaled(RescaleMode::KeepSpacing) => (1e3 * case.volume_ratio) as u64,
        _ => 1000,
    };
    let runs = parallel::by_cost(&cases, cost, |case| {
        let run = run_case(&column, case, &config.settling);
        progress.inc(1);
        run
    });
    Rescaling { column, runs }
}

/// One run of the study.
pub fn run_case(column: &LitreColumn, case: &RescaleCase, options: &SettlingOptions) -> RescaleRun {
    let mut run = RescaleRun {
        case: *case,
        fluid_particles: 0,
        resolution: f64::NAN,
        sound_speed_ratio: f64::NAN,
        result: Err(String::new()),
    };
    match case.scene(column) {
        Ok(scene) => {
            let height = scene.geometry.fluid_height();
            run.fluid_particles = scene.estimate().fluid_particles as usize;
            run.resolution = height / scene.spacing;
            run.sound_speed_ratio =
                scene.params.sound_speed / (scene.params.gravity * height).sqrt();
            let mass = scene.mass_value::<DVec2>();
            run.result = settle(&scene, mass, options).map_err(|e| e.to_string());
        }
        Err(reason) => run.result = Err(reason),
    }
    run
}
