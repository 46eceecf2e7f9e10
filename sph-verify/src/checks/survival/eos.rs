//! The equation of state at the free surface: the engine found the `muller` set thrown apart
//! in a column with the notes' unclamped linear EOS (it blew up at 12.5 m/s in a quick test
//! of this column). Settling runs of the base column with the lattice mass at
//! `10 sqrt(g H)` with the linear EOS, the same clamped at zero (no tension) and Tait with
//! gamma = 7, per kernel set: if a set fails with the linear EOS only, the unclamped
//! tension at the free surface is the cause; if it fails with all three, the kernel set is.

use super::{LitreColumn, SettlingCase, SettlingRun, SoundSpeed, SurvivalConfig, settle_cases};
use crate::checks::dynamics::configuration::EOSES;
use crate::progress::Progress;

/// The study's section of the summary.
pub const SECTION: &str = "survival-eos";

/// The study's sound speed.
pub const SOUND_SPEED: SoundSpeed = SoundSpeed::TenRootGh;

/// The study's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EosStudy {
    /// The base column.
    pub column: LitreColumn,
    /// Kernel sets outermost, then the equations of state of [`EOSES`].
    pub runs: Vec<SettlingRun>,
}

/// Every kernel set x equation of state, lattice mass, [`SOUND_SPEED`].
pub fn cases(config: &SurvivalConfig) -> Vec<SettlingCase> {
    config
        .kernel_sets
        .iter()
        .flat_map(|&kernel_set| {
            EOSES.into_iter().map(move |eos| SettlingCase {
                eos,
                ..SettlingCase::lattice(kernel_set, SOUND_SPEED)
            })
        })
        .collect()
}

/// Runs the study; the cases among `known` (the too-dense study's runs) are taken from it.
pub fn run(config: &SurvivalConfig, known: &[SettlingRun], progress: &Progress) -> EosStudy {
    EosStudy {
        column: config.column,
        runs: settle_cases(config, &cases(config), known, progress),
    }
}
