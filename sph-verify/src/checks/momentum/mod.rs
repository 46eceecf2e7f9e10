//! Check 2 (static part): momentum conservation of every pressure form and viscosity.
//!
//! On a jittered lattice block with a free surface (every particle fluid, no walls), with
//! densities by summation and random pressures of both signs and random velocities imposed,
//! one force pass with gravity off gives the accelerations. Pair forces that are equal and
//! opposite sum to zero (`sum_i m_i a_i = 0`); if each pair force is also along r_ij, the
//! torques sum to zero too (`sum_i r_i x m_i a_i = 0`). Both are measured relative to the sum
//! of magnitudes, so the round-off floor is ~N eps whatever the force scale:
//!
//! - `rel_force_sum = |sum_i m_i a_i| / sum_i |m_i a_i|`
//! - `rel_torque_sum = |sum_i r_i x m_i a_i| / sum_i |r_i| |m_i a_i|`, r_i from the cloud's
//!   centre (the mean position), embedded in 3D.
//!
//! The viscosities do not read the pressure form (their pressures are zero, so the pressure
//! term vanishes for every form), so each viscosity runs once per kernel set and dimension,
//! with `form = None` ("-" in the table), rather than four identical times.

pub mod drift;
mod report;

pub use report::write_momentum_report;

use super::{Check, Size, run_part};
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sph_core::lattice::block_points;
use sph_core::neighbours::NeighbourGrid;
use sph_core::passes::ForcePasses;
use sph_core::{Kind, Params, Particles, PressureForm, Viscosity, lattice_mass};
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::{KernelSet, KernelSetName, KernelSetVisitor, Vector};

/// The check's subcommand and the summary section of its force sums.
const NAME: &str = "momentum";

/// The momentum check in [`super::CHECKS`]: the force sums, then the [`drift`].
#[derive(Debug)]
pub struct Momentum;

impl Check for Momentum {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "Momentum conservation: force and torque sums of every pressure form and viscosity on \
         random clouds, then the drift of momentum, angular momentum and energy over a free \
         blob for every form, kernel set and integrator"
    }

    fn sections(&self) -> Vec<&'static str> {
        vec![NAME, drift::SECTION]
    }

    /// The force sums take a moment and have one size; the drift runs at `size`.
    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = MomentumCheckConfig::default();
        run_part(report, NAME, |p| run(&config, p), write_momentum_report)?;
        let config = drift::DriftCheckConfig::new(size);
        run_part(
            report,
            drift::SECTION,
            |p| drift::run(&config, p),
            drift::write_drift_report,
        )
    }
}

/// The bound on the relative force and torque sums of a conservative force: the pair forces
/// cancel exactly pair by pair (the coefficient is symmetric, `gradW_ji = -gradW_ij` bit for
/// bit since `x_j - x_i = -(x_i - x_j)` exactly), so only the summation's round-off remains,
/// ~N eps ~ 150 x 1.1e-16 ~ 2e-14 relative to the sum of magnitudes.
pub const CONSERVATION_TOLERANCE: f64 = 1e-12;
/// The bound a non-conservative control's relative momentum figure must exceed, here and in
/// the drift check ([`drift`]), whose figures are relative the same way (to a
/// sum of magnitudes, so that round-off is ~eps per operation): far above round-off (~2e-14
/// here, at most [`drift::round_off_tolerance`] = 2.2e-11 over the drift
/// check's 1000 steps), far below what the control's unbalanced pair forces give (measured
/// ~2e-2 here with random pressures, 0.1 to 1 over a drift run).
pub const CONTROL_THRESHOLD: f64 = 1e-6;

/// Lattice spacing dx (m).
pub const DX: f64 = 0.01;
/// Support radius h = 2 dx (m).
pub const H: f64 = 2.0 * DX;
/// Rest density (kg/m^D), for the lattice mass.
const RHO0: f64 = 1000.0;
/// Jitter of each coordinate, uniform in ±`JITTER` dx.
const JITTER: f64 = 0.2;
/// Imposed pressures, uniform in this range (Pa).
const PRESSURE_RANGE: (f64, f64) = (-500.0, 1500.0);
/// Imposed velocity components, uniform in ±`SPEED` (m/s).
const SPEED: f64 = 0.5;
/// Müller viscosity's dynamic viscosity mu.
const MU: f64 = 1.0;
/// Artificial viscosity's alpha and beta.
const ALPHA_BETA: (f64, f64) = (0.1, 0.1);

/// The cloud sizes and the seed.
#[derive(Debug, Clone)]
pub struct MomentumCheckConfig {
    /// Points per side of the 2D block.
    pub side_2d: usize,
    /// Points per side of the 3D block.
    pub side_3d: usize,
    /// Seed of the ChaCha8 generator for jitter, pressures and velocities.
    pub seed: u64,
}

impl Default for MomentumCheckConfig {
    /// 12^2 particles in 2D, 7^3 in 3D, seed 2026.
    fn default() -> Self {
        Self {
            side_2d: 12,
            side_3d: 7,
            seed: 2026,
        }
    }
}

/// Which force one measurement evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ForceKind {
    /// The pressure acceleration, no viscosity.
    Pressure,
    /// Müller's viscosity, with zero pressures.
    MullerViscosity,
    /// Monaghan's artificial viscosity, with zero pressures.
    ArtificialViscosity,
}

impl ForceKind {
    /// Every force, in report order.
    pub const ALL: [ForceKind; 3] = [
        ForceKind::Pressure,
        ForceKind::MullerViscosity,
        ForceKind::ArtificialViscosity,
    ];

    /// The name used in files.
    pub const fn as_str(self) -> &'static str {
        match self {
            ForceKind::Pressure => "pressure",
            ForceKind::MullerViscosity => "muller-viscosity",
            ForceKind::ArtificialViscosity => "artificial-viscosity",
        }
    }

    /// The viscosity model the force pass uses.
    pub const fn viscosity(self) -> Viscosity {
        match self {
            ForceKind::Pressure => Viscosity::None,
            ForceKind::MullerViscosity => Viscosity::Muller { mu: MU },
            ForceKind::ArtificialViscosity => Viscosity::Artificial {
                alpha: ALPHA_BETA.0,
                beta: ALPHA_BETA.1,
            },
        }
    }
}

impl std::fmt::Display for ForceKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One measurement: one force, pressure form (pressure only), kernel set and dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct MomentumFigures {
    /// 2 or 3.
    pub dim: usize,
    /// The pressure form; `None` for the viscosities, which do not read it.
    pub form: Option<PressureForm>,
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The force.
    pub force: ForceKind,
    /// Number of particles in the cloud.
    pub particles: usize,
    /// `|sum_i m_i a_i| / sum_i |m_i a_i|`.
    pub rel_force_sum: f64,
    /// `|sum_i r_i x m_i a_i| / sum_i |r_i| |m_i a_i|`.
    pub rel_torque_sum: f64,
}

/// Everything the momentum check measured.
#[derive(Debug, Clone)]
pub struct MomentumCheck {
    /// One entry per dimension, kernel set, and force (pressure once per form).
    pub figures: Vec<MomentumFigures>,
}

impl MomentumCheck {
    /// The measurements of `force`, with pressure form `form` (`None` for the viscosities).
    pub fn of(
        &self,
        force: ForceKind,
        form: Option<PressureForm>,
    ) -> impl Iterator<Item = &MomentumFigures> {
        self.figures
            .iter()
            .filter(move |f| f.force == force && f.form == form)
    }
}

/// The forces in report order: pressure once per form, then each viscosity once.
fn cases() -> Vec<(ForceKind, Option<PressureForm>)> {
    let mut cases: Vec<_> = PressureForm::ALL
        .into_iter()
        .map(|form| (ForceKind::Pressure, Some(form)))
        .collect();
    cases.push((ForceKind::MullerViscosity, None));
    cases.push((ForceKind::ArtificialViscosity, None));
    cases
}

/// Runs the check in 2D and 3D for every kernel set, pressure form and viscosity.
pub fn run(config: &MomentumCheckConfig, progress: &Progress) -> MomentumCheck {
    progress.set_length((2 * KernelSetName::ALL.len() * cases().len()) as u64);
    let mut figures = Vec::new();
    figures.extend(run_dim(
        &cloud::<DVec2>(config.side_2d, config.seed),
        progress,
    ));
    figures.extend(run_dim(
        &cloud::<DVec3>(config.side_3d, config.seed),
        progress,
    ));
    MomentumCheck { figures }
}

fn run_dim<V: Vector>(cloud: &Particles<V>, progress: &Progress) -> Vec<MomentumFigures> {
    KernelSetName::ALL
        .into_iter()
        .flat_map(|set| set.visit::<V, _>(H, Measure { cloud, progress }))
        .collect()
}

/// A block of `side^D` fluid particles at spacing [`DX`], each coordinate jittered by
/// ±0.2 dx, with random pressures in [-500, 1500] Pa and velocity components in ±0.5 m/s,
/// all drawn from ChaCha8 seeded with `seed`. Masses and densities are set per kernel set.
pub fn cloud<V: Vector>(side: usize, seed: u64) -> Particles<V> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = Particles::new();
    for x in block_points(V::ZERO, &vec![side; V::DIM], DX) {
        let jitter = V::from_fn(|_| rng.random_range(-JITTER..=JITTER) * DX);
        let velocity = V::from_fn(|_| rng.random_range(-SPEED..=SPEED));
        p.push(Kind::Fluid, x + jitter, velocity, 1.0, RHO0);
    }
    for pressure in &mut p.pressure {
        *pressure = rng.random_range(PRESSURE_RANGE.0..=PRESSURE_RANGE.1);
    }
    p
}

/// Measures every force on one cloud with one kernel set.
struct Measure<'a, V> {
    cloud: &'a Particles<V>,
    progress: &'a Progress,
}

impl<V: Vector> KernelSetVisitor<V> for Measure<'_, V> {
    type Output = Vec<MomentumFigures>;
    fn visit<S: KernelSet<V>>(self, set: S) -> Vec<MomentumFigures> {
        let mut base = self.cloud.clone();
        base.mass.fill(lattice_mass(&set.density(), RHO0, DX));
        let mut grid = NeighbourGrid::new(H);
        grid.build(&base.position);
        let mut passes = ForcePasses::default();
        passes.find_neighbours(&grid, &base);
        passes.density(&set.density(), &mut base);
        cases()
            .into_iter()
            .map(|(force, form)| {
                let mut p = base.clone();
                if force != ForceKind::Pressure {
                    p.pressure.fill(0.0);
                }
                let params = Params {
                    h: H,
                    rho0: RHO0,
                    kernel_set: set.name(),
                    pressure_form: form.unwrap_or_default(),
                    viscosity: force.viscosity(),
                    gravity: 0.0,
                    ..Params::default()
                };
                passes.accelerations(&set, &mut p, &params);
                let (rel_force_sum, rel_torque_sum) = momentum_sums(&p);
                self.progress.inc(1);
                MomentumFigures {
                    dim: V::DIM,
                    form,
                    kernel_set: set.name(),
                    force,
                    particles: p.len(),
                    rel_force_sum,
                    rel_torque_sum,
                }
            })
            .collect()
    }
}

/// `(|sum m a| / sum |m a|, |sum r x m a| / sum |r| |m a|)` with r from the mean position.
pub fn momentum_sums<V: Vector>(p: &Particles<V>) -> (f64, f64) {
    let centre = p
        .position
        .iter()
        .fold(DVec3::ZERO, |sum, x| sum + x.embed3())
        / p.len() as f64;
    let (mut force, mut force_scale) = (DVec3::ZERO, 0.0);
    let (mut torque, mut torque_scale) = (DVec3::ZERO, 0.0);
    for i in 0..p.len() {
        let f = p.acceleration[i].embed3() * p.mass[i];
        let r = p.position[i].embed3() - centre;
        force += f;
        force_scale += f.length();
        torque += r.cross(f);
        torque_scale += r.length() * f.length();
    }
    (force.length() / force_scale, torque.length() / torque_scale)
}
