//! Too-dense water: the notes say that with a sound speed far below the real 1500 m/s (1 m/s
//! in their example) the fluid settles too dense. Settling runs of the base column with the
//! lattice mass and the linear EOS at each [`SoundSpeed`], per kernel set: the settled mean
//! density, the interior's time-mean pressure (does it fluctuate around zero?), the
//! hydrostatic pressure error, the settled height, the escaped fraction and the largest
//! speed.
//!
//! **Continuum reference**: the exact column of the linear EOS holding the initial mass
//! (the hydrostatic check's [`Column`](crate::checks::hydrostatic::Column)), `rho(y) = rho0 +
//! p(y)/c^2` with `p(y) = rho0 c^2 (exp(g (H_s - y)/c^2) - 1)` and surface
//! `H_s = c^2/g ln(1 + g H/c^2)`. Over the settling run's interior `h <= y <= H_s - h`, with
//! equal-mass particles sampling `rho` with weight `rho`, its mean density is
//! `int rho^2 dy / int rho dy = (rho(h) + rho(H_s - h)) / 2` (for an exponential profile), and
//! its mean pressure `c^2 (rho_mean - rho0)`; over the whole column the mean density is
//! exactly `rho0 (1 + g H / (2 c^2))`. "Too dense" at a low c is the column's own
//! compression, which holds its weight: `g H / (2 c^2)` = 78 % at 1 m/s, 8.7 % at 3 m/s and
//! 0.5 % at `10 sqrt(g H)`.

use super::{
    H_OVER_DX, LitreColumn, SettlingCase, SettlingRun, SoundSpeed, SurvivalConfig, settle_cases,
};
use crate::progress::Progress;

/// The study's section of the summary.
pub const SECTION: &str = "survival-too-dense";

/// The study's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct TooDense {
    /// The base column.
    pub column: LitreColumn,
    /// Kernel sets outermost, then sound speeds, slowest first.
    pub runs: Vec<SettlingRun>,
}

/// Every kernel set at every sound speed, lattice mass, linear EOS.
pub fn cases(config: &SurvivalConfig) -> Vec<SettlingCase> {
    config
        .kernel_sets
        .iter()
        .flat_map(|&set| {
            SoundSpeed::ALL
                .into_iter()
                .map(move |c| SettlingCase::lattice(set, c))
        })
        .collect()
}

/// Runs the study.
pub fn run(config: &SurvivalConfig, progress: &Progress) -> TooDense {
    TooDense {
        column: config.column,
        runs: settle_cases(config, &cases(config), &[], progress),
    }
}

/// The continuum column's mean `rho / rho0` over the settling run's interior
/// `h <= y <= H_s - h` at sound speed `sound_speed` (see the module documentation).
pub fn exact_interior_density_ratio(column: &LitreColumn, sound_speed: f64) -> f64 {
    let exact = column.physical(sound_speed);
    let h = H_OVER_DX * column.spacing();
    let top = exact.surface() - h;
    let rho_c2 = exact.rho0 * sound_speed * sound_speed;
    1.0 + (exact.pressure(h) + exact.pressure(top)) / (2.0 * rho_c2)
}

/// The continuum column's mean pressure over the same interior, over `rho0 g H`.
pub fn exact_interior_pressure(column: &LitreColumn, sound_speed: f64) -> f64 {
    let excess = exact_interior_density_ratio(column, sound_speed) - 1.0;
    excess * super::RHO0 * sound_speed * sound_speed / column.pressure_scale()
}
