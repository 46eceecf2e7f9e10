//! Density against mass: the notes say that lowering the particle mass brings the mean
//! density towards rho0, and that the dependence is non-linear because the mass also changes
//! the volume. Settling runs of the base column with the linear EOS at masses from 0.80 to
//! 1.05 of the lattice mass, per kernel set, at 3 m/s and `10 sqrt(g H)`: the settled mean
//! density and the settled height. The notes' 1 m/s is left out: below the free-fall speed
//! `sqrt(2 g H)` = 1.76 m/s the two-layer floor does not hold the column (most of the fluid
//! escapes, see [`super::too_dense`]), so its "settled" density is that of what is left.
//!
//! **Linearity**: at fixed positions the summed density is proportional to the mass,
//! `rho(m) = rho(m_lat) m / m_lat`; the curve's deviation from that line, and its
//! elasticity `d ln rho / d ln m` (1 for proportionality, 0 for a density the mass does not
//! change), say how much of a change of mass goes into the volume instead.

use super::{LitreColumn, SettlingCase, SettlingRun, SoundSpeed, SurvivalConfig, settle_cases};
use crate::progress::Progress;
use sph_core::Eos;
use sph_kernels::KernelSetName;

/// The study's section of the summary.
pub const SECTION: &str = "survival-mass-curve";

/// The sound speeds of the study (the walls do not hold the column at 1 m/s).
pub const SOUND_SPEEDS: [SoundSpeed; 2] = [SoundSpeed::Three, SoundSpeed::TenRootGh];

/// The study's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct MassCurve {
    /// The base column.
    pub column: LitreColumn,
    /// Kernel sets outermost, then [`SOUND_SPEEDS`], then the masses in increasing order.
    pub runs: Vec<SettlingRun>,
}

impl MassCurve {
    /// The runs of one kernel set and sound speed, by mass.
    pub fn curve(
        &self,
        kernel_set: KernelSetName,
        sound_speed: SoundSpeed,
    ) -> impl Iterator<Item = &SettlingRun> {
        self.runs
            .iter()
            .filter(move |r| r.case.kernel_set == kernel_set && r.case.sound_speed == sound_speed)
    }

    /// The curve's measured points `(m / m_lat, rho / rho0, H_s / H)`, failed runs left out.
    pub fn points(
        &self,
        kernel_set: KernelSetName,
        sound_speed: SoundSpeed,
    ) -> Vec<(f64, f64, f64)> {
        self.curve(kernel_set, sound_speed)
            .filter_map(|r| {
                let s = r.result.as_ref().ok()?;
                Some((
                    r.case.mass_factor,
                    s.mean_density_ratio,
                    s.settled_height / s.initial_height,
                ))
            })
            .collect()
    }
}

/// Every kernel set x [`SOUND_SPEEDS`] x mass factor, linear EOS.
pub fn cases(config: &SurvivalConfig) -> Vec<SettlingCase> {
    let mut cases = Vec::new();
    for &kernel_set in &config.kernel_sets {
        for sound_speed in SOUND_SPEEDS {
            for &mass_factor in &config.mass_factors {
                cases.push(SettlingCase {
                    kernel_set,
                    sound_speed,
                    eos: Eos::Linear,
                    mass_factor,
                });
            }
        }
    }
    cases
}

/// Runs the study; the cases among `known` (the too-dense study's runs) are taken from it.
pub fn run(config: &SurvivalConfig, known: &[SettlingRun], progress: &Progress) -> MassCurve {
    MassCurve {
        column: config.column,
        runs: settle_cases(config, &cases(config), known, progress),
    }
}

/// How far a curve `(m / m_lat, rho / rho0)` is from proportionality and from a straight line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearity {
    /// The least-squares slope of `ln rho` against `ln m`: 1 for `rho` proportional to `m`.
    pub elasticity: f64,
    /// The largest `|rho / rho_prop - 1|` with `rho_prop = rho(m_lat) m / m_lat`, the
    /// density at fixed positions (NaN without a point at the lattice mass).
    pub proportionality_deviation: f64,
    /// The largest distance of a point from the least-squares straight line of `rho / rho0`
    /// against `m / m_lat`: the curvature.
    pub line_residual: f64,
}

/// The linearity of the points `(m / m_lat, value)` (NaN with fewer than two).
pub fn linearity(points: &[(f64, f64)]) -> Linearity {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(m, r)| (m.ln(), r.ln())).collect();
    let (elasticity, _) = least_squares(&logs);
    let at_lattice = points.iter().find(|p| p.0 == 1.0).map_or(f64::NAN, |p| p.1);
    let proportionality_deviation = crate::report::max_nan(
        points
            .iter()
            .map(|&(m, r)| (r / (at_lattice * m) - 1.0).abs()),
    );
    let (slope, intercept) = least_squares(points);
    let line_residual = crate::report::max_nan(
        points
            .iter()
            .map(|&(m, r)| (r - (intercept + slope * m)).abs()),
    );
    Linearity {
        elasticity,
        proportionality_deviation,
        line_residual,
    }
}

/// The least-squares line `y = a + b x` through `points` as `(b, a)` (NaN with fewer than
/// two points).
fn least_squares(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    if points.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(sxy, sxx), p| {
        (sxy + (p.0 - mx) * (p.1 - my), sxx + (p.0 - mx).powi(2))
    });
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}
