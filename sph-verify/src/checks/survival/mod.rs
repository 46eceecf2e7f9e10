//! Check 7: the parameter survival kit. Every claim of the notes' first section, measured on
//! settling runs (`sph_core::survival::calibration::settle`) of one scene:
//!
//! **The base scene**: a 2D column of one litre of water, `H = (4 V)^(1/3)` = 0.1587 m high
//! and H/2 wide in a walled tank whose walls end one support radius above the water. A 2D
//! scene is a slice of a 3D volume: here of depth H/2, so that `V = H (H/2) (H/2)` (the
//! convention of `sph_core::survival::rescale`, whose length scale is `volume_ratio^(1/3)` in
//! 2D and 3D alike). H/dx = 40 ([`Size::Default`]) or 20 (`--quick`), h = 2 dx, form A
//! (`DensityWeighted`), Monaghan's artificial viscosity with alpha = 0.02 (as the hydrostatic
//! check), the adaptive CFL step, summation density, the notes' unclamped linear EOS
//! `p = c^2 (rho - rho0)` unless a study varies it, and the lattice mass unless a study varies
//! it; every kernel set. The scene is the hydrostatic check's column
//! ([`ColumnCase::scene`]) at this height; the settling run (7 damped crossings `H/c`,
//! 2 free, a 4-crossing window) is the calibration's.
//!
//! **Sound speeds** ([`SoundSpeed`]): 1 m/s (the notes' example), 3 m/s and `10 sqrt(g H)`
//! = 12.5 m/s. The free-fall speed from the full height is `sqrt(2 g H)` = 1.76 m/s, above
//! the notes' 1 m/s.
//!
//! The studies, one module each, each a section of the summary:
//!
//! - [`too_dense`]: the settled density against sound speed with the lattice mass;
//! - [`mass_curve`]: the settled density and height against the mass;
//! - [`calibration`]: the calibrated mass per kernel set and sound speed;
//! - [`self_contribution`]: `m W(0) / rho0` against h/dx, and settling runs on either side
//!   of the bound `m W(0) = rho0`;
//! - [`eos`]: the linear, clamped and Tait equations of state at the free surface;
//! - [`rescaling`]: the column at 0.1 l and 10 l in both rescaling modes, against a control
//!   that keeps the sound speed.
//!
//! A scene for the same column is built by `sph-verify advise --shape column`
//! (`sph_core::survival::advice`); the two constructions are separate for now.

pub mod calibration;
pub mod eos;
pub mod mass_curve;
mod report;
pub mod rescaling;
pub mod self_contribution;
pub mod too_dense;

use super::hydrostatic::{Column, ColumnCase};
use super::{Check, Size, run_part};
use crate::parallel;
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use sph_core::glam::DVec2;
use sph_core::params::STANDARD_GRAVITY;
use sph_core::survival::calibration::{Settled, SettlingOptions, settle};
use sph_core::survival::sound_speed::free_fall_speed;
use sph_core::{DensityFormulation, Eos, PressureForm, Scene};
use sph_kernels::KernelSetName;

/// The check's subcommand.
const NAME: &str = "survival";

/// The survival check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Survival;

impl Check for Survival {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "The parameter survival kit on a 1-litre 2D column: settled density against sound \
         speed and mass, the calibrated mass, the self-contribution bound, the equation of \
         state at the free surface, and rescaling to 0.1 l and 10 l"
    }

    fn sections(&self) -> Vec<&'static str> {
        vec![
            too_dense::SECTION,
            mass_curve::SECTION,
            calibration::SECTION,
            self_contribution::SECTION,
            eos::SECTION,
            rescaling::SECTION,
        ]
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        run_with(&SurvivalConfig::new(size), report)
    }
}

/// Runs every study of `config` and writes its tables, plots and summary rows into `report`,
/// each study with a progress bar and a line on standard output.
pub fn run_with(config: &SurvivalConfig, report: &Report) -> Result<(), ReportError> {
    // The lattice-mass runs of the too-dense study serve the mass curve and the EOS
    // study too.
    let mut lattice_runs = Vec::new();
    run_part(
        report,
        too_dense::SECTION,
        |p| too_dense::run(config, p),
        |report, study| {
            lattice_runs.clone_from(&study.runs);
            report::write_too_dense(report, study)
        },
    )?;
    // The calibration runs before the mass curve, whose plot marks the calibrated masses.
    let mut calibrated = None;
    run_part(
        report,
        calibration::SECTION,
        |p| calibration::run(config, p),
        |report, study| {
            let files = report::write_calibration(report, study)?;
            calibrated = Some(study.clone());
            Ok(files)
        },
    )?;
    run_part(
        report,
        mass_curve::SECTION,
        |p| mass_curve::run(config, &lattice_runs, p),
        |report, study| report::write_mass_curve(report, study, calibrated.as_ref()),
    )?;
    run_part(
        report,
        self_contribution::SECTION,
        |p| self_contribution::run(config, p),
        report::write_self_contribution,
    )?;
    run_part(
        report,
        eos::SECTION,
        |p| eos::run(config, &lattice_runs, p),
        report::write_eos,
    )?;
    run_part(
        report,
        rescaling::SECTION,
        |p| rescaling::run(config, p),
        report::write_rescaling,
    )
}

/// The notes' volume of water, one litre (m^3).
pub const LITRE: f64 = 1e-3;
/// Support radius over spacing of the base scene.
pub const H_OVER_DX: f64 = 2.0;
/// Rest density (kg/m^3).
pub const RHO0: f64 = 1000.0;
/// A run whose fluid left the tank's inner box by more than this fraction (through a wall)
/// did not settle in it: the walls did not hold (the calibration's own limit).
pub const ESCAPE_LIMIT: f64 = sph_core::survival::calibration::MAX_ESCAPED_FRACTION;

/// What the check runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SurvivalConfig {
    /// The base column.
    pub column: LitreColumn,
    /// The kernel sets of every study.
    pub kernel_sets: Vec<KernelSetName>,
    /// The settling runs' phases.
    pub settling: SettlingOptions,
    /// The masses of the density-against-mass study, over the lattice mass.
    pub mass_factors: Vec<f64>,
    /// The h/dx of the self-ratio curve.
    pub support_ratios: Vec<f64>,
    /// The kernel sets of the rescaling study.
    pub rescale_sets: Vec<KernelSetName>,
    /// The calibration's largest number of settling runs.
    pub calibration_runs: usize,
}

impl SurvivalConfig {
    /// The report's configuration: the 1-litre column at H/dx = 40 (20 with
    /// [`Size::Quick`]), every kernel set; masses 0.80 to 1.05 of the lattice mass in steps
    /// of 0.05; h/dx from 1.0 to 3.0 in steps of 0.01; the rescaling with the
    /// wendland-c2 and cubic sets; at most 8 calibration runs.
    pub fn new(size: Size) -> Self {
        let resolution = match size {
            Size::Quick => 20,
            Size::Default | Size::Full => 40,
        };
        Self {
            column: LitreColumn::new(LITRE, resolution),
            kernel_sets: KernelSetName::ALL.to_vec(),
            settling: SettlingOptions::default(),
            mass_factors: vec![0.80, 0.85, 0.90, 0.95, 1.00, 1.05],
            support_ratios: (0..=200).map(|i| 1.0 + 0.01 * f64::from(i)).collect(),
            rescale_sets: vec![KernelSetName::WendlandC2, KernelSetName::Cubic],
            calibration_runs: 8,
        }
    }
}

/// A 2D column of water of volume V: height `H = (4 V)^(1/3)`, width H/2, and depth H/2 for
/// the volume (a 2D scene is a slice of a 3D column of that depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LitreColumn {
    /// The volume V (m^3).
    pub volume: f64,
    /// H/dx.
    pub resolution: usize,
}

impl LitreColumn {
    /// The column of `volume` m^3 at H/dx = `resolution`.
    pub fn new(volume: f64, resolution: usize) -> Self {
        Self { volume, resolution }
    }

    /// `H = (4 V)^(1/3)` (m).
    pub fn height(&self) -> f64 {
        (4.0 * self.volume).cbrt()
    }

    /// The free-fall speed from the full height, `sqrt(2 g H)` (m/s).
    pub fn free_fall_speed(&self) -> f64 {
        free_fall_speed(STANDARD_GRAVITY, self.height())
    }

    /// The pressure scale `rho0 g H` (Pa).
    pub fn pressure_scale(&self) -> f64 {
        RHO0 * STANDARD_GRAVITY * self.height()
    }

    /// The physical column at sound speed `sound_speed` (m/s), with the exact linear-EOS
    /// column it settles to in the continuum ([`Column::pressure`]).
    pub fn physical(&self, sound_speed: f64) -> Column {
        Column {
            height: self.height(),
            gravity: STANDARD_GRAVITY,
            rho0: RHO0,
            sound_speed,
        }
    }

    /// The spacing dx (m).
    pub fn spacing(&self) -> f64 {
        self.height() / self.resolution as f64
    }

    /// The scene: the hydrostatic check's column at this height with `kernel_set`, sound
    /// speed `sound_speed` and equation of state `eos` (form A, the artificial viscosity's
    /// [`ALPHA`](super::hydrostatic::ALPHA), summation density, the lattice mass,
    /// h = [`H_OVER_DX`] dx, walls one h above the water).
    pub fn scene(&self, kernel_set: KernelSetName, sound_speed: f64, eos: Eos) -> Scene {
        let case = ColumnCase {
            dim: 2,
            density: DensityFormulation::Summation,
            form: PressureForm::DensityWeighted,
            kernel_set,
            resolution: self.resolution,
            walls: sph_core::WallTreatment::Adami,
        };
        let mut scene = case.scene(&self.physical(sound_speed));
        debug_assert_eq!(scene.params.h, H_OVER_DX * scene.spacing);
        scene.params.eos = eos;
        scene
    }

    /// The lattice mass of `kernel_set`'s density kernel at this spacing and h (kg/m; the
    /// sound speed does not enter).
    pub fn lattice_mass(&self, kernel_set: KernelSetName) -> f64 {
        self.scene(kernel_set, 1.0, Eos::Linear)
            .mass_value::<DVec2>()
    }
}

/// The sound speeds the studies compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SoundSpeed {
    /// 1 m/s, the notes' example (below the free-fall speed `sqrt(2 g H)` = 1.76 m/s).
    Notes,
    /// 3 m/s, above the free-fall speed.
    Three,
    /// `10 sqrt(g H)`, the hydrostatic check's (12.5 m/s for one litre).
    TenRootGh,
}

impl SoundSpeed {
    /// All three, slowest first.
    pub const ALL: [SoundSpeed; 3] = [SoundSpeed::Notes, SoundSpeed::Three, SoundSpeed::TenRootGh];

    /// The speed for `column` (m/s).
    pub fn value(self, column: &LitreColumn) -> f64 {
        match self {
            SoundSpeed::Notes => 1.0,
            SoundSpeed::Three => 3.0,
            SoundSpeed::TenRootGh => 10.0 * (STANDARD_GRAVITY * column.height()).sqrt(),
        }
    }

    /// "1 m/s", "3 m/s" or "10 sqrt(gH)", for tables and labels.
    pub fn as_str(self) -> &'static str {
        match self {
            SoundSpeed::Notes => "1 m/s",
            SoundSpeed::Three => "3 m/s",
            SoundSpeed::TenRootGh => "10 sqrt(gH)",
        }
    }
}

/// One settling run of the base scene: kernel set, sound speed, equation of state and mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettlingCase {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The sound speed.
    pub sound_speed: SoundSpeed,
    /// The equation of state.
    pub eos: Eos,
    /// The mass over the lattice mass.
    pub mass_factor: f64,
}

impl SettlingCase {
    /// The lattice mass, with the notes' linear EOS.
    pub fn lattice(kernel_set: KernelSetName, sound_speed: SoundSpeed) -> Self {
        Self {
            kernel_set,
            sound_speed,
            eos: Eos::Linear,
            mass_factor: 1.0,
        }
    }

    /// The case's scene.
    pub fn scene(&self, column: &LitreColumn) -> Scene {
        column.scene(self.kernel_set, self.sound_speed.value(column), self.eos)
    }
}

/// How a settling run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The column settled in its tank.
    Settled,
    /// More than [`ESCAPE_LIMIT`] of the fluid left the tank through a wall.
    Escaped,
    /// A fluid particle in the window was faster than the free-fall speed from the full
    /// height, which nothing in a settling column can reach.
    Unstable,
    /// The run stopped with an error (a blow-up names the step and particle).
    Failed,
}

impl Outcome {
    /// The outcome of a settling run that measured `result`.
    pub fn of(result: &Result<Settled, String>) -> Self {
        match result {
            Err(_) => Outcome::Failed,
            Ok(s) => Self::of_end(
                s.escaped_fraction,
                s.max_speed,
                free_fall_speed(STANDARD_GRAVITY, s.initial_height),
            ),
        }
    }

    /// The outcome of a run that ran to its end with `escaped_fraction` of its fluid out of
    /// the tank and `max_speed` the largest speed in its window, in a column whose
    /// free-fall speed is `free_fall_speed`.
    pub fn of_end(escaped_fraction: f64, max_speed: f64, free_fall_speed: f64) -> Self {
        if escaped_fraction > ESCAPE_LIMIT {
            Outcome::Escaped
        } else if max_speed > free_fall_speed {
            Outcome::Unstable
        } else {
            Outcome::Settled
        }
    }

    /// "settled", "escaped", "unstable" or "failed".
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Settled => "settled",
            Outcome::Escaped => "escaped",
            Outcome::Unstable => "unstable",
            Outcome::Failed => "failed",
        }
    }
}

/// A settling run: its case, its lattice mass and what it measured (or why it failed).
#[derive(Debug, Clone, PartialEq)]
pub struct SettlingRun {
    /// The case.
    pub case: SettlingCase,
    /// The lattice mass of its kernel set (kg/m).
    pub lattice_mass: f64,
    /// The settled state, or the error's message.
    pub result: Result<Settled, String>,
}

/// Every case's settling run of `config`'s column with its settling options, in the cases' order: those in `known` (runs of
/// another study: a run is deterministic, so a known run of the same case is the same run)
/// as they are, the others run in parallel (see [`parallel::by_cost`]), moving `progress` by one each.
pub fn settle_cases(
    config: &SurvivalConfig,
    cases: &[SettlingCase],
    known: &[SettlingRun],
    progress: &Progress,
) -> Vec<SettlingRun> {
    let (column, options) = (&config.column, &config.settling);
    let known_run = |case: &SettlingCase| known.iter().find(|r| r.case == *case);
    let new: Vec<SettlingCase> = cases
        .iter()
        .filter(|case| known_run(case).is_none())
        .copied()
        .collect();
    let mut runs = settle_new(column, &new, options, progress).into_iter();
    cases
        .iter()
        .map(|case| match known_run(case) {
            Some(run) => run.clone(),
            None => runs
                .next()
                .unwrap_or_else(|| unreachable!("a run per new case")),
        })
        .collect()
}

/// Runs every case of `cases` (in parallel), moving `progress` by one per run.
fn settle_new(
    column: &LitreColumn,
    cases: &[SettlingCase],
    options: &SettlingOptions,
    progress: &Progress,
) -> Vec<SettlingRun> {
    progress.set_length(cases.len() as u64);
    // The slowest sound speed's runs take the most steps (the fluid's speed is of the order
    // of c there): they start first.
    parallel::by_cost(
        cases,
        |case| u64::from(case.sound_speed == SoundSpeed::Notes),
        |case| {
            let lattice_mass = column.lattice_mass(case.kernel_set);
            let mass = case.mass_factor * lattice_mass;
            let result = settle(&case.scene(column), mass, options).map_err(|e| e.to_string());
            progress.inc(1);
            SettlingRun {
                case: *case,
                lattice_mass,
                result,
            }
        },
    )
}
