//! Calibration: the notes' cure for too-dense water, the mass lowered until the mean
//! density is close to rho0, found by `sph_core::survival::calibration::calibrate_mass` (a
//! secant iteration over settling runs, tolerance [`TOLERANCE`]) per kernel set and sound
//! speed, starting from the lattice mass: the calibrated mass over the lattice mass, the
//! iterations, and the mean density error and hydrostatic pressure error it achieves against
//! the lattice mass's (the first iterate). A calibration that does not converge, whose walls
//! let fluid through (the calibration's settling columns keep their walls at the lattice
//! mass, and it stops at the first run in which fluid escapes), or whose settling run fails,
//! is an outcome with every iterate it made, not a crash.

use super::{LitreColumn, SettlingCase, SoundSpeed, SurvivalConfig};
use crate::parallel;
use crate::progress::Progress;
use sph_core::survival::calibration::{
    CalibrationError, CalibrationOptions, Settled, calibrate_mass,
};
use sph_kernels::KernelSetName;

/// The study's section of the summary.
pub const SECTION: &str = "survival-calibration";

/// The largest accepted `|rho_mean / rho0 - 1|`.
pub const TOLERANCE: f64 = 0.005;

/// How a calibration ended.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationOutcome {
    /// The last iterate is within the tolerance.
    Converged,
    /// The iteration used all its runs (`CalibrationError::NotConverged`).
    NotConverged,
    /// Fluid escaped through a wall in the last run, which ends the calibration
    /// (`CalibrationError::WallsBreached`): its density is not that of a settled column.
    WallsBreached,
    /// A settling run failed or had no interior: the error's message.
    Failed(String),
}

impl CalibrationOutcome {
    /// "converged", "not converged", "walls breached" or "failed".
    pub fn as_str(&self) -> &'static str {
        match self {
            CalibrationOutcome::Converged => "converged",
            CalibrationOutcome::NotConverged => "not converged",
            CalibrationOutcome::WallsBreached => "walls breached",
            CalibrationOutcome::Failed(_) => "failed",
        }
    }
}

/// One calibration: its kernel set and sound speed, every settling run it made (the first
/// with the lattice mass), and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationRun {
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The sound speed.
    pub sound_speed: SoundSpeed,
    /// The lattice mass (kg/m), where the iteration starts.
    pub lattice_mass: f64,
    /// Every settling run, in order.
    pub iterates: Vec<Settled>,
    /// How it ended.
    pub outcome: CalibrationOutcome,
}

impl CalibrationRun {
    /// The lattice mass's settling run (the first iterate), if it ran to the end.
    pub fn lattice(&self) -> Option<&Settled> {
        self.iterates.first()
    }

    /// The calibrated run (the last iterate) of a converged calibration.
    pub fn calibrated(&self) -> Option<&Settled> {
        match self.outcome {
            CalibrationOutcome::Converged => self.iterates.last(),
            _ => None,
        }
    }
}

/// The study's calibrations.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationStudy {
    /// The base column.
    pub column: LitreColumn,
    /// Kernel sets outermost, then sound speeds, slowest first.
    pub runs: Vec<CalibrationRun>,
}

impl CalibrationStudy {
    /// The calibration of one kernel set and sound speed.
    pub fn of(
        &self,
        kernel_set: KernelSetName,
        sound_speed: SoundSpeed,
    ) -> Option<&CalibrationRun> {
        self.runs
            .iter()
            .find(|r| r.kernel_set == kernel_set && r.sound_speed == sound_speed)
    }
}

/// Calibrates every kernel set at every sound speed (in parallel), with at most
/// `config.calibration_runs` settling runs each.
pub fn run(config: &SurvivalConfig, progress: &Progress) -> CalibrationStudy {
    let cases = super::too_dense::cases(config);
    let options = CalibrationOptions {
        tolerance: TOLERANCE,
        max_runs: config.calibration_runs,
        settling: config.settling,
        ..CalibrationOptions::default()
    };
    progress.set_length((cases.len() * options.max_runs) as u64);
    let runs = parallel::by_cost(
        &cases,
        |case| u64::from(case.sound_speed == SoundSpeed::Notes),
        |case| {
            let run = calibrate(&config.column, case, &options, progress);
            progress.inc((options.max_runs - run.iterates.len()) as u64);
            run
        },
    );
    CalibrationStudy {
        column: config.column,
        runs,
    }
}

/// One calibration of `case`'s scene, moving `progress` by one per settling run.
pub fn calibrate(
    column: &LitreColumn,
    case: &SettlingCase,
    options: &CalibrationOptions,
    progress: &Progress,
) -> CalibrationRun {
    // Every iterate, also those of a calibration that fails with a settling run's error.
    let mut iterates = Vec::new();
    let result = calibrate_mass(&case.scene(column), options, |settled| {
        progress.inc(1);
        iterates.push(*settled);
    });
    let outcome = match result {
        Ok(_) => CalibrationOutcome::Converged,
        Err(CalibrationError::NotConverged { .. }) => CalibrationOutcome::NotConverged,
        Err(CalibrationError::WallsBreached { .. }) => CalibrationOutcome::WallsBreached,
        Err(other) => CalibrationOutcome::Failed(other.to_string()),
    };
    CalibrationRun {
        kernel_set: case.kernel_set,
        sound_speed: case.sound_speed,
        lattice_mass: column.lattice_mass(case.kernel_set),
        iterates,
        outcome,
    }
}
