//! Check 3: the hydrostatic column, every pressure form against every kernel set, with
//! summation and with continuity density.
//!
//! A column of water of height H fills a walled tank of width H/2 (H/2 by H/2 in 3D). It
//! starts on the lattice at rest density with the lattice mass, under gravity g, with the
//! linear equation of state `p = c^2 (rho - rho0)` at `c = 10 sqrt(g H)`, and is run in two
//! phases of symplectic Euler at the adaptive CFL step:
//!
//! 1. **Damping** for [`DAMPING_CROSSINGS`] acoustic crossing times H/c: after every step the
//!    fluid velocities are scaled by `exp(-gamma dt)` with `gamma = pi c / H`. The slowest
//!    acoustic mode of the column (a quarter wave: closed bottom, free top) has
//!    `omega = pi c / (2 H)`, so gamma = 2 omega damps it critically and every faster mode at
//!    least at the rate omega: the energy falls by `e^-pi` per crossing (the rate and the
//!    damping of the engine's relaxation phase, `sph_core::relaxation`). Damping does not move
//!    the equilibrium, only the way to it.
//! 2. **Free** for [`FREE_CROSSINGS`] crossings with nothing but the scheme's own artificial
//!    viscosity; the last [`WINDOW_CROSSINGS`] of them are the averaging window, sampled every
//!    step: two periods `4 H / c` of the slowest mode, so that its oscillation averages out.
//!
//! **Settled** means the time-averaged profile has stopped changing: the pressure profiles
//! of the window's two halves (one period of the slowest mode each) differ by less than
//! [`SETTLED_TOLERANCE`] of `rho0 g H` (root mean square over the bins). The column never
//! comes fully to rest: started on a square lattice, the particles keep rearranging at a few
//! per cent of `sqrt(g H)`, which the report gives as the window's largest speed and its
//! kinetic energy over the elastic energy of the compression, `E_el = M g^2 H^2 / (6 c^2)`
//! (`integral p^2 / (2 rho0 c^2) dV` for `p = rho0 g (H - y)`). **Unstable** means a fluid
//! particle in the window was faster than the free-fall speed `sqrt(2 g H)` from the full
//! height, which nothing in a settling column can reach.
//!
//! **Reference**: the exact hydrostatic column of the linear EOS, `dp/dy = -rho g` with
//! `rho = rho0 + p/c^2`, holding the mass of the initial column (rho0 H per unit area):
//! `p(y) = rho0 c^2 (exp(g (H_s - y) / c^2) - 1)` with surface `H_s = c^2/g ln(1 + g H / c^2)`.
//! Its bottom pressure is exactly `rho0 g H`, and as c -> infinity it becomes the
//! incompressible `rho0 g (H - y)`, from which it differs by at most `g H / (2 c^2)` = 0.5 % of
//! `rho0 g H` at the chosen c. Its particle-averaged density is exactly
//! `rho0 (1 + g H / (2 c^2))` (equal-mass particles sample `rho` with weight `rho`:
//! `integral rho^2 dy / integral rho dy`), and its centre of mass is at
//! `H (e - ln(1 + e)) / e^2` with `e = g H / c^2`, about `H/2 - e H / 3`.
//!
//! **Reference of the continuity runs**: their particles start on the uncompressed lattice,
//! filling the height H, with the density of a compressed column, `rho(p = rho0 g (H - y))`:
//! the column that density describes has its surface at H, not at `H_s`, and it needs no
//! motion to hold its pressure. Its pressure differs from the reference's by
//! `rho0 g (H - H_s)`, about `g H / (2 c^2)` = 0.5 % of `rho0 g H` everywhere, which within h
//! of the surface is about a third of the pressure there at H/dx = 80 and would be counted as
//! the scheme's error. The continuity runs' pressure is therefore measured against the exact
//! column with its surface at H (`rho0 c^2 (exp(g (H - y) / c^2) - 1)`); their mean density
//! and centre-of-mass drop against the same references as summation density's.
//!
//! **Metrics**, over the *core* (fluid particles at least one support radius h from the side
//! walls) and time-averaged over the window, binned by height in bins of one spacing dx from
//! the bottom to the initial surface H (particles thrown above it are left out): the relative
//! L2 error `sqrt(sum_b (p_b - p(y_b))^2 / sum_b p(y_b)^2)` of the bin-mean pressure `p_b` at
//! the bin-mean height `y_b`, separately for the bins within h of the bottom wall, the bins
//! within h of the surface, and the interior between them; the mean density;
//! the interior pressure gradient against the reference's; the compression, as the drop of
//! the fluid's centre of mass (H/2 at the start, every particle counts) over the
//! reference's; the drift of the surface height (mean height of the top layer) from the
//! first half of the window to the second; the largest speed in the window against
//! `sqrt(g H)`. The surface regions are measured from that surface height plus dx/2 (H at the
//! start): a column that sinks further than the reference is measured at its own surface.
//! Over the whole run, damping included, the **peak rise**: how far the highest fluid particle
//! rose above H, in support radii h. The surface is **intact** if it stayed below 1: no
//! particle left the top layer's support, nor the tank, whose walls end h above the water.
//!
//! **Density formulation**: every configuration runs with summation density (the engine's
//! default, `rho_i = sum_j m_j W_ij`) and with continuity density (`d rho_i/dt` by the
//! continuity equation that pairs with the pressure form, `sph_core::continuity`), at the same
//! resolutions and with the same unclamped linear EOS. The continuity runs make two choices:
//!
//! - **Fourtakas density diffusion, delta = 0.1** ([`CONTINUITY_DIFFUSION`]): continuity density
//!   alone accumulates particle-scale density noise (nothing ties the density back to the
//!   positions), and delta = 0.1 is the usual value (Fourtakas et al. 2019). Of the two
//!   diffusion terms, Molteni & Colagrossi's is not zero in the hydrostatic density field
//!   itself: it would diffuse mass up the column, towards the lower density, and so move the
//!   very equilibrium this check measures. Fourtakas' term subtracts the hydrostatic density
//!   difference and vanishes on it.
//! - **Hydrostatic initial density** (`InitialDensity::Hydrostatic`, the scene default):
//!   `rho(p = rho0 g (H - y))` of the linear EOS. With continuity density the density is a
//!   state variable, not a function of the positions, so a column started at rho0 would hold
//!   no pressure until it had compressed by the continuity equation; started hydrostatic, it
//!   starts within the lattice error of its equilibrium. This also means the positions need
//!   not compress: the centre-of-mass drop of a continuity column measures how far the
//!   particles moved, not the compression that its density holds (its mean density starts at
//!   about the reference's, `1 + g H / (2 c^2)`).
//!
//! The free surface is where the two differ most: with summation density a top-layer particle
//! has about half its neighbours, so its summed density is short of rho0 (0.79 rho0 with the
//! muller set's poly6 at h = 2 dx) and the unclamped EOS turns that into a tension; with
//! continuity density the top layer keeps the density it started with, which no neighbour
//! deficit changes. The report asks whether that removes the summation runs' surface error
//! and the muller set's blow-up.

mod report;

pub use report::write_hydrostatic_report;

use super::{Check, Size, run_part};
use crate::parallel;
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use sph_core::geometry;
use sph_core::lattice::gradient_moment;
use sph_core::simulation::{self, every_step};
use sph_core::{
    DensityDiffusion, DensityFormulation, Eos, Geometry, InitialDensity, Integrator, Kind, Mass,
    MassRule, Params, Particles, PressureForm, Scene, Space, StepReport, TimeStep, Viscosity,
    WallTreatment, lattice_mass,
};
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::{KernelSet, KernelSetName, KernelSetVisitor, Vector};

/// The check's subcommand and summary section.
const NAME: &str = "hydrostatic";

/// The hydrostatic check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Hydrostatic;

impl Check for Hydrostatic {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "The settled hydrostatic column: pressure against depth for every form and kernel set, \
         with summation and continuity density, 2D at three resolutions and 3D at one"
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = HydrostaticCheckConfig::new(size);
        run_part(report, NAME, |p| run(&config, p), write_hydrostatic_report)
    }
}

/// Acoustic crossing times H/c of the damping phase.
pub const DAMPING_CROSSINGS: f64 = 7.0;
/// Acoustic crossing times H/c of the free phase after the damping.
pub const FREE_CROSSINGS: f64 = 10.0;
/// Acoustic crossing times H/c at the end of the free phase that are averaged over: two
/// periods of the slowest acoustic mode.
pub const WINDOW_CROSSINGS: f64 = 8.0;
/// Settled: the two half-window pressure profiles differ by less than this fraction of
/// `rho0 g H` (root mean square over the bins): the time-averaged profile is reproducible to
/// well within the 6 % to which the tests hold the settled profile.
pub const SETTLED_TOLERANCE: f64 = 0.02;
/// Support radius over spacing, for every configuration.
pub const H_OVER_DX: f64 = 2.0;
/// Sound speed over sqrt(g H) (the issue asks for at least 10).
pub const SOUND_SPEED_FACTOR: f64 = 10.0;
/// Artificial viscosity alpha of every run (beta = 0), a usual WCSPH value. At rest it adds
/// nothing to the equilibrium; in the free phase it damps the particle-scale noise.
pub const ALPHA: f64 = 0.02;
/// The density diffusion of the continuity-density runs (see the module documentation).
pub const CONTINUITY_DIFFUSION: DensityDiffusion = DensityDiffusion::Fourtakas { delta: 0.1 };

/// "summation" or "continuity", the name the scene file and the CSV tables use.
pub fn density_name(density: DensityFormulation) -> &'static str {
    match density {
        DensityFormulation::Summation => "summation",
        DensityFormulation::Continuity => "continuity",
    }
}

/// The physical column: height, gravity, rest density (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    /// Water height H (m).
    pub height: f64,
    /// Gravitational acceleration g (m/s^2).
    pub gravity: f64,
    /// Rest density rho0 (kg/m^D).
    pub rho0: f64,
    /// Speed of sound c (m/s).
    pub sound_speed: f64,
}

impl Column {
    /// H = 1 m, g = 9.81 m/s^2, rho0 = 1000, c = 10 sqrt(g H).
    pub fn water() -> Self {
        let (height, gravity) = (1.0, 9.81);
        Self {
            height,
            gravity,
            rho0: 1000.0,
            sound_speed: SOUND_SPEED_FACTOR * (gravity * height).sqrt(),
        }
    }

    /// The acoustic crossing time H/c (s).
    pub fn crossing_time(&self) -> f64 {
        self.height / self.sound_speed
    }

    /// `g H / c^2`, the column's relative compression scale.
    fn epsilon(&self) -> f64 {
        self.gravity * self.height / (self.sound_speed * self.sound_speed)
    }

    /// The reference surface height `H_s = c^2/g ln(1 + g H / c^2)` (m).
    pub fn surface(&self) -> f64 {
        self.height * self.epsilon().ln_1p() / self.epsilon()
    }

    /// The reference pressure at height y, `rho0 c^2 (exp(g (H_s - y) / c^2) - 1)` (Pa).
    pub fn pressure(&self, y: f64) -> f64 {
        self.pressure_below(self.surface(), y)
    }

    /// The pressure at height y of the linear-EOS column with its surface at `surface`,
    /// `rho0 c^2 (exp(g (surface - y) / c^2) - 1)` (Pa).
    pub fn pressure_below(&self, surface: f64, y: f64) -> f64 {
        let c2 = self.sound_speed * self.sound_speed;
        self.rho0 * c2 * (self.gravity * (surface - y) / c2).exp_m1()
    }

    /// The surface of the reference column a run with `density` is measured against (m):
    /// the column holding the initial mass, `H_s`, for summation density; the column the
    /// hydrostatic initial density describes, with its surface at H, for continuity density
    /// (see the module documentation).
    pub fn reference_surface(&self, density: DensityFormulation) -> f64 {
        match density {
            DensityFormulation::Summation => self.surface(),
            DensityFormulation::Continuity => self.height,
        }
    }

    /// The reference centre-of-mass height `H (e - ln(1 + e)) / e^2`, `e = g H / c^2` (m).
    pub fn centre_of_mass(&self) -> f64 {
        let e = self.epsilon();
        self.height * (e - e.ln_1p()) / (e * e)
    }

    /// The elastic energy per unit mass of the compressed column, `g^2 H^2 / (6 c^2)`
    /// (J/kg), to leading order in `g H / c^2`.
    pub fn elastic_energy_per_mass(&self) -> f64 {
        (self.gravity * self.height / self.sound_speed).powi(2) / 6.0
    }

    /// The reference particle-averaged density over rho0, `1 + g H / (2 c^2)`.
    pub fn mean_density_ratio(&self) -> f64 {
        1.0 + 0.5 * self.epsilon()
    }

    /// The pressure scale `rho0 g H` (Pa), the bottom pressure.
    pub fn pressure_scale(&self) -> f64 {
        self.rho0 * self.gravity * self.height
    }

    /// The speed scale `sqrt(g H)` (m/s).
    pub fn speed_scale(&self) -> f64 {
        (self.gravity * self.height).sqrt()
    }
}

/// One configuration: dimension, density formulation, pressure form, kernel set, resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnCase {
    /// 2 or 3.
    pub dim: usize,
    /// Summation or continuity density (the latter with [`CONTINUITY_DIFFUSION`] and the
    /// hydrostatic initial density).
    pub density: DensityFormulation,
    /// The pressure form.
    pub form: PressureForm,
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// H / dx, particles across the height.
    pub resolution: usize,
    /// How the walls take their pressure.
    pub walls: WallTreatment,
}

impl ColumnCase {
    /// The lattice spacing dx for a column of height `height` (m).
    pub fn spacing(&self, height: f64) -> f64 {
        height / self.resolution as f64
    }

    /// The width of the column (and its depth in 3D) (m): H/2.
    pub fn width(&self, height: f64) -> f64 {
        0.5 * height
    }

    /// The scene: the column in its tank (walls one support radius above the water, enough
    /// layers to cover h), with the case's density formulation, form and kernel set and the
    /// check's fixed choices.
    pub fn scene(&self, column: &Column) -> Scene {
        let continuity = self.density == DensityFormulation::Continuity;
        let dx = self.spacing(column.height);
        let h = H_OVER_DX * dx;
        let crossing = column.crossing_time();
        Scene {
            dim: self.dim,
            spacing: dx,
            mass: Mass::Named(MassRule::Lattice),
            end_time: (DAMPING_CROSSINGS + FREE_CROSSINGS) * crossing,
            frames: 1,
            geometry: Geometry::Column(geometry::Column {
                width: vec![self.width(column.height); self.dim - 1],
                height: column.height,
                tank_height: Some(column.height + h),
                wall_layers: None,
            }),
            params: Params {
                h,
                rho0: column.rho0,
                sound_speed: column.sound_speed,
                eos: Eos::Linear,
                pressure_form: self.form,
                kernel_set: self.kernel_set,
                viscosity: Viscosity::Artificial {
                    alpha: ALPHA,
                    beta: 0.0,
                },
                gravity: column.gravity,
                // dt = the smallest bound each step (the CFL bound, at these speeds).
                time_step: TimeStep::Adaptive {
                    max_dt: crossing,
                    min_dt: None,
                },
                integrator: Integrator::SymplecticEuler,
                density: self.density,
                density_diffusion: continuity.then_some(CONTINUITY_DIFFUSION),
                walls: self.walls,
                ..Params::default()
            },
            limits: Default::default(),
            // Used by continuity density only.
            initial_density: InitialDensity::Hydrostatic,
            probes: Vec::new(),
            probe_interval: None,
            relax: None,
            wall_mass: None,
            domain: None,
        }
    }

    /// The interior pressure gradient over the exact one that a column settled on the lattice
    /// would hold. With the lattice mass `m = rho0 dx^D / S` (S the density kernel's lattice
    /// sum of V W at h = [`H_OVER_DX`] dx) the particle volumes are `dx^D / S`, and with
    /// `sum_j V_j gradW_ij = 0` on a lattice the pressure acceleration of a linear pressure
    /// field is `-(f mu / S) grad p / rho` (mu the pressure kernel's lattice gradient moment,
    /// as in Check 1; f = 1/2 for MeanPressure, 1 for the others): the column is in equilibrium
    /// at `grad p = -rho g S / (f mu)`.
    pub fn lattice_gradient_ratio(&self) -> f64 {
        let f = if self.form == PressureForm::MeanPressure {
            0.5
        } else {
            1.0
        };
        let sum_over_moment = match self.dim {
            2 => self.kernel_set.visit::<DVec2, _>(H_OVER_DX, LatticeRatio),
            _ => self.kernel_set.visit::<DVec3, _>(H_OVER_DX, LatticeRatio),
        };
        sum_over_moment / f
    }

    /// Steps the run takes at rest, for progress bars: `t_end c / (cfl h)`.
    pub fn estimated_steps(&self, column: &Column) -> u64 {
        let scene = self.scene(column);
        let dt = scene.params.cfl * scene.params.h / column.sound_speed;
        (scene.end_time / dt).ceil() as u64
    }
}

/// The density kernel's lattice sum S over the pressure kernel's lattice gradient moment mu,
/// at unit spacing (`lattice_mass` at rho0 = 1 is 1/S).
struct LatticeRatio;

impl<V: Vector> KernelSetVisitor<V> for LatticeRatio {
    type Output = f64;
    fn visit<S: KernelSet<V>>(self, set: S) -> f64 {
        let sum = 1.0 / lattice_mass(&set.density(), 1.0, 1.0);
        sum / gradient_moment(&set.pressure(), 1.0)
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The two half-window profiles agree within [`SETTLED_TOLERANCE`].
    Settled,
    /// A fluid particle in the window was faster than the free-fall speed `sqrt(2 g H)` from
    /// the full height, which nothing in a settling column can reach: the scheme is unstable
    /// (the blow-up detector's limit, 10 c, is far above this).
    Unstable {
        /// The largest speed in the window over sqrt(g H).
        max_speed_ratio: f64,
    },
    /// Ran to the end, but the profile still changes.
    Moving {
        /// The rms difference of the two half-window profiles over rho0 g H.
        profile_change: f64,
    },
    /// Stopped with an error (a blow-up names the step and particle).
    Failed {
        /// The error message.
        reason: String,
    },
}

impl Outcome {
    /// The outcome of a run that reached the end of its window with `metrics`.
    fn of(metrics: &ColumnMetrics) -> Self {
        if metrics.max_speed_ratio > std::f64::consts::SQRT_2 {
            Outcome::Unstable {
                max_speed_ratio: metrics.max_speed_ratio,
            }
        } else if metrics.profile_change < SETTLED_TOLERANCE {
            Outcome::Settled
        } else {
            Outcome::Moving {
                profile_change: metrics.profile_change,
            }
        }
    }

    /// "settled", "unstable", "moving" or "failed".
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::Settled => "settled",
            Outcome::Unstable { .. } => "unstable",
            Outcome::Moving { .. } => "moving",
            Outcome::Failed { .. } => "failed",
        }
    }
}

/// One height bin of the time-averaged profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileBin {
    /// Mean height of the bin's samples (m).
    pub y: f64,
    /// Mean pressure (Pa).
    pub pressure: f64,
    /// Mean density (kg/m^D).
    pub density: f64,
    /// The reference pressure at `y` (Pa).
    pub reference: f64,
}

/// The metrics of a run that reached its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnMetrics {
    /// Relative L2 pressure error in the interior (more than h from wall and surface).
    pub l2_interior: f64,
    /// Relative L2 pressure error within h of the bottom wall.
    pub l2_wall: f64,
    /// Relative L2 pressure error within h of the surface.
    pub l2_surface: f64,
    /// Mean over core particles and window of rho / rho0.
    pub mean_density_ratio: f64,
    /// Interior pressure gradient (least-squares slope over the interior bins) over the
    /// reference's slope on the same bins: 1 is right, 2 a column holding twice the pressure.
    pub gradient_ratio: f64,
    /// Change of the surface height from the window's first half to its second, over H.
    pub surface_drift: f64,
    /// Drop of the centre of mass from H/2 over the reference's drop: the compression shown
    /// over the reference's.
    pub compression_ratio: f64,
    /// The rms difference of the two half-window pressure profiles over rho0 g H.
    pub profile_change: f64,
    /// Largest fluid speed in the window over sqrt(g H).
    pub max_speed_ratio: f64,
    /// Mean kinetic energy in the window over the elastic energy `M g^2 H^2 / (6 c^2)`.
    pub kinetic_ratio: f64,
    /// The highest any fluid particle rose over the whole run (damping included) above the
    /// initial surface H, over the support radius h. Below 1 no particle left the top layer's
    /// support or the tank (whose walls end h above the water): the surface stayed intact.
    pub peak_rise: f64,
}

/// One run of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnRun {
    /// The configuration.
    pub case: ColumnCase,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// The metrics, if the run reached its window.
    pub metrics: Option<ColumnMetrics>,
    /// The time-averaged pressure profile over the core, bottom to top.
    pub profile: Vec<ProfileBin>,
}

/// Which configurations the check runs.
#[derive(Debug, Clone)]
pub struct HydrostaticCheckConfig {
    /// H/dx of the 2D runs.
    pub resolutions_2d: Vec<usize>,
    /// H/dx of the 3D runs.
    pub resolutions_3d: Vec<usize>,
    /// The density formulations, each run at every resolution.
    pub densities: Vec<DensityFormulation>,
    /// Wall treatments besides Adami's, each run in 2D with form A, every kernel set and
    /// density, at the 2D resolutions up to H/dx = 40 ([`HydrostaticCheckConfig::wall_cases`]).
    pub wall_treatments: Vec<WallTreatment>,
    /// The physical column.
    pub column: Column,
}

impl HydrostaticCheckConfig {
    /// Full: 2D at H/dx = 20, 40, 80 and 3D at 16, and the first-order walls. [`Size::Quick`]:
    /// 2D at 20 and 3D at 10, Adami's walls only. Both density formulations at each.
    pub fn new(size: Size) -> Self {
        let (resolutions_2d, resolutions_3d, wall_treatments) = match size {
            Size::Quick => (vec![20], vec![10], vec![]),
            Size::Default | Size::Full => {
                (vec![20, 40, 80], vec![16], vec![WallTreatment::AdamiMls])
            }
        };
        Self {
            resolutions_2d,
            resolutions_3d,
            densities: vec![
                DensityFormulation::Summation,
                DensityFormulation::Continuity,
            ],
            column: Column::water(),
            wall_treatments,
        }
    }

    /// The runs of the other wall treatments: treatment x density x 2D resolution (up to
    /// H/dx = 40: the finest, 80, costs as much as the rest, and at 20 and 40 the treatments
    /// already agree to a few per cent) x kernel set, form A.
    pub fn wall_cases(&self) -> Vec<ColumnCase> {
        let mut cases = Vec::new();
        for &walls in &self.wall_treatments {
            for &density in &self.densities {
                for &resolution in self.resolutions_2d.iter().filter(|&&r| r <= 40) {
                    for kernel_set in KernelSetName::ALL {
                        cases.push(ColumnCase {
                            dim: 2,
                            density,
                            form: PressureForm::DensityWeighted,
                            kernel_set,
                            resolution,
                            walls,
                        });
                    }
                }
            }
        }
        cases
    }

    /// Every configuration with Adami's walls: density x dimension x resolution x kernel set
    /// x form.
    pub fn cases(&self) -> Vec<ColumnCase> {
        let dims = [(2, &self.resolutions_2d), (3, &self.resolutions_3d)];
        let mut cases = Vec::new();
        for &density in &self.densities {
            for (dim, resolutions) in dims {
                for &resolution in resolutions {
                    for kernel_set in KernelSetName::ALL {
                        for form in PressureForm::ALL {
                            cases.push(ColumnCase {
                                dim,
                                density,
                                form,
                                kernel_set,
                                resolution,
                                walls: WallTreatment::Adami,
                            });
                        }
                    }
                }
            }
        }
        cases
    }
}

/// Everything the hydrostatic check measured.
#[derive(Debug, Clone)]
pub struct HydrostaticCheck {
    /// The physical column.
    pub column: Column,
    /// One run per configuration, in [`HydrostaticCheckConfig::cases`] order.
    pub runs: Vec<ColumnRun>,
    /// The other wall treatments' runs, in [`HydrostaticCheckConfig::wall_cases`] order.
    pub wall_runs: Vec<ColumnRun>,
}

/// Runs every configuration (in parallel, the most expensive first so that no large run is
/// left alone at the end; each run is deterministic) and returns them in
/// [`HydrostaticCheckConfig::cases`] order, then the other wall treatments'.
pub fn run(config: &HydrostaticCheckConfig, progress: &Progress) -> HydrostaticCheck {
    let mut cases = config.cases();
    let adami = cases.len();
    cases.extend(config.wall_cases());
    let column = config.column;
    progress.set_length(cases.iter().map(|c| c.estimated_steps(&column)).sum());
    let cost =
        |c: &ColumnCase| c.estimated_steps(&column) * (c.resolution as u64).pow(c.dim as u32);
    let mut runs = parallel::by_cost(&cases, cost, |case| {
        run_case(case, &column, &column, progress)
    });
    let wall_runs = runs.split_off(adami);
    HydrostaticCheck {
        column,
        runs,
        wall_runs,
    }
}

/// Runs one configuration of `simulated` and measures it against the reference column
/// `reference` (the same column, except in the tests' controls).
pub fn run_case(
    case: &ColumnCase,
    simulated: &Column,
    reference: &Column,
    progress: &Progress,
) -> ColumnRun {
    run_scene(case, &case.scene(simulated), simulated, reference, progress)
}

/// Runs `scene` (the case's scene, or one changed from it, e.g. to another pressure solver
/// or sound speed) as `case`, with the damping and window times of `simulated`, and measures
/// it against `reference`. Moves `progress` by the case's estimated steps.
pub fn run_scene(
    case: &ColumnCase,
    scene: &Scene,
    simulated: &Column,
    reference: &Column,
    progress: &Progress,
) -> ColumnRun {
    match case.dim {
        2 => Runner::<DVec2>::run(case, scene, simulated, reference, progress),
        _ => Runner::<DVec3>::run(case, scene, simulated, reference, progress),
    }
}

/// Sums over one half of the averaging window.
#[derive(Debug, Clone, Default)]
struct HalfWindow {
    bins: Vec<BinSums>,
    samples: usize,
    density_ratio: f64,
    density_count: usize,
    /// Sum over samples of the top layer's mean height plus dx/2.
    surface: f64,
    /// Sum over samples of the fluid's mean height.
    centre: f64,
    kinetic: f64,
}

impl HalfWindow {
    fn new(bins: usize) -> Self {
        Self {
            bins: vec![BinSums::default(); bins],
            ..Self::default()
        }
    }

    fn mean(&self, sum: f64) -> f64 {
        sum / self.samples as f64
    }
}

/// The time-averaged profile of `sums`' bins, with the pressure of the reference column with
/// its surface at `surface` at each bin's mean height.
fn profile(sums: &[BinSums], reference: &Column, surface: f64) -> Vec<ProfileBin> {
    sums.iter()
        .filter(|b| b.count > 0)
        .map(|b| {
            let n = b.count as f64;
            ProfileBin {
                y: b.y / n,
                pressure: b.pressure / n,
                density: b.density / n,
                reference: reference.pressure_below(surface, b.y / n),
            }
        })
        .collect()
}

/// The averaging window: its two halves, the largest speed seen in it, and the highest
/// fluid particle of the whole run.
struct Window {
    halves: [HalfWindow; 2],
    max_speed: f64,
    peak_height: f64,
}

impl Window {
    /// Both halves' bins added up.
    fn bins(&self) -> Vec<BinSums> {
        let [a, b] = &self.halves;
        a.bins.iter().zip(&b.bins).map(|(a, b)| a.plus(b)).collect()
    }

    fn sum(&self, value: impl Fn(&HalfWindow) -> f64) -> f64 {
        self.halves.iter().map(value).sum()
    }

    fn samples(&self) -> f64 {
        self.sum(|h| h.samples as f64)
    }

    /// The rms over the bins of the difference between the halves' mean pressures.
    fn profile_change(&self) -> f64 {
        let [a, b] = &self.halves;
        let (sum, n) = a
            .bins
            .iter()
            .zip(&b.bins)
            .filter(|(a, b)| a.count > 0 && b.count > 0)
            .fold((0.0, 0usize), |(sum, n), (a, b)| {
                let d = a.pressure / a.count as f64 - b.pressure / b.count as f64;
                (sum + d * d, n + 1)
            });
        (sum / n as f64).sqrt()
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct BinSums {
    y: f64,
    pressure: f64,
    density: f64,
    count: usize,
}

impl BinSums {
    fn plus(&self, other: &BinSums) -> BinSums {
        BinSums {
            y: self.y + other.y,
            pressure: self.pressure + other.pressure,
            density: self.density + other.density,
            count: self.count + other.count,
        }
    }
}

struct Runner<V> {
    particles: Particles<V>,
    params: Params,
    dx: f64,
    /// Horizontal extent of the core: [h, width - h].
    core: (f64, f64),
    /// Core particles in one lattice layer, the size of the top layer.
    layer: usize,
    /// Total fluid mass.
    mass: f64,
    heights: Vec<f64>,
}

/// The height of the highest fluid particle (m).
fn highest_fluid<V: Vector>(p: &Particles<V>) -> f64 {
    p.position
        .iter()
        .zip(&p.kind)
        .filter(|(_, kind)| **kind == Kind::Fluid)
        .map(|(x, _)| x.component(1))
        .fold(f64::NEG_INFINITY, f64::max)
}

impl<V: Space> Runner<V> {
    fn run(
        case: &ColumnCase,
        scene: &Scene,
        simulated: &Column,
        reference: &Column,
        progress: &Progress,
    ) -> ColumnRun {
        let estimate = case.estimated_steps(simulated);
        let mut run = ColumnRun {
            case: *case,
            fluid_particles: 0,
            steps: 0,
            outcome: Outcome::Settled,
            metrics: None,
            profile: Vec::new(),
        };
        match scene.validate().and_then(|()| scene.build::<V>()) {
            Ok(particles) => {
                run.fluid_particles = particles.fluid_count();
                let mut runner = Runner::new(particles, scene, case, simulated);
                match runner.simulate(scene, simulated, &mut run.steps, estimate, progress) {
                    Ok(window) => {
                        let (metrics, profile) = runner.measure(&window, simulated, reference);
                        run.outcome = Outcome::of(&metrics);
                        run.metrics = Some(metrics);
                        run.profile = profile;
                    }
                    Err(reason) => run.outcome = Outcome::Failed { reason },
                }
            }
            Err(e) => {
                run.outcome = Outcome::Failed {
                    reason: e.to_string(),
                }
            }
        }
        // Every run moves the bar by its estimate, however many steps it took.
        progress.inc(estimate.saturating_sub(run.steps));
        run
    }

    fn new(particles: Particles<V>, scene: &Scene, case: &ColumnCase, column: &Column) -> Self {
        let (dx, h) = (scene.spacing, scene.params.h);
        let mass = (0..particles.len())
            .filter(|&i| particles.kind[i] == Kind::Fluid)
            .map(|i| particles.mass[i])
            .sum();
        let mut runner = Self {
            particles,
            params: scene.params,
            dx,
            core: (h, case.width(column.height) - h),
            layer: 0,
            mass,
            heights: Vec::new(),
        };
        let top = column.height - dx;
        let p = &runner.particles;
        runner.layer = (0..p.len())
            .filter(|&i| runner.in_core(p, i) && p.position[i].component(1) > top)
            .count();
        runner
    }

    /// A fluid particle at least h from every side wall.
    fn in_core(&self, particles: &Particles<V>, i: usize) -> bool {
        let x = particles.position[i];
        particles.kind[i] == Kind::Fluid
            && (0..V::DIM)
                .filter(|&a| a != 1)
                .all(|a| (self.core.0..=self.core.1).contains(&x.component(a)))
    }

    /// Damping, then the free phase; returns the window's sums or why the run stopped.
    fn simulate(
        &mut self,
        scene: &Scene,
        column: &Column,
        steps: &mut u64,
        estimate: u64,
        progress: &Progress,
    ) -> Result<Window, String> {
        let particles = std::mem::take(&mut self.particles);
        let mut run = simulation::Run::new(particles, self.params).map_err(|e| e.to_string())?;
        let crossing = column.crossing_time();
        let damp_until = DAMPING_CROSSINGS * crossing;
        let window_from = scene.end_time - WINDOW_CROSSINGS * crossing;
        let halfway = scene.end_time - 0.5 * WINDOW_CROSSINGS * crossing;
        let gamma = std::f64::consts::PI / crossing;
        let bins = (column.height / self.dx).round() as usize;
        let mut window = Window {
            halves: [HalfWindow::new(bins), HalfWindow::new(bins)],
            max_speed: 0.0,
            peak_height: f64::NEG_INFINITY,
        };
        let mut observe = every_step(|run: &mut simulation::Run<V>, report: &StepReport| {
            *steps = report.step;
            if report.step <= estimate {
                progress.inc(1);
            }
            window.peak_height = window.peak_height.max(highest_fluid(run.particles()));
            if report.time < damp_until {
                run.damp(gamma, report.dt);
            } else if report.time >= window_from {
                let half = &mut window.halves[usize::from(report.time >= halfway)];
                window.max_speed = window.max_speed.max(self.sample(run.particles(), half));
            }
        });
        let result = run.run_until(scene.end_time, &mut observe);
        self.particles = run.into_particles();
        result.map_err(|e| e.to_string())?;
        if window.halves.iter().any(|h| h.samples == 0) {
            return Err("the run ended before its averaging window".into());
        }
        Ok(window)
    }

    /// Adds the current state to one half-window's sums and returns the largest fluid speed.
    /// Densities and pressures are those the step's forces were computed with, positions
    /// those after it: they differ by one step's motion, far below a bin.
    fn sample(&mut self, p: &Particles<V>, half: &mut HalfWindow) -> f64 {
        self.heights.clear();
        let (mut max_speed, mut kinetic, mut height_sum, mut fluid) = (0.0_f64, 0.0, 0.0, 0usize);
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            let y = p.position[i].component(1);
            let v = p.velocity[i];
            max_speed = max_speed.max(v.length());
            kinetic += 0.5 * p.mass[i] * v.length_squared();
            height_sum += y;
            fluid += 1;
            if !self.in_core(p, i) {
                continue;
            }
            self.heights.push(y);
            // Particles above the initial surface (thrown out of an unstable column) are left
            // out of the profile.
            let Some(bin) = half.bins.get_mut((y / self.dx).floor().max(0.0) as usize) else {
                continue;
            };
            bin.y += y;
            bin.pressure += p.pressure[i];
            bin.density += p.density[i];
            bin.count += 1;
            half.density_ratio += p.density[i] / self.params.rho0;
            half.density_count += 1;
        }
        half.kinetic += kinetic;
        half.centre += height_sum / fluid.max(1) as f64;
        let layer = self.layer.min(self.heights.len());
        if layer > 0 {
            let split = self.heights.len() - layer;
            self.heights.select_nth_unstable_by(split, f64::total_cmp);
            let top = &self.heights[split..];
            half.surface += top.iter().sum::<f64>() / layer as f64 + 0.5 * self.dx;
        }
        half.samples += 1;
        max_speed
    }

    /// The window's averages against the reference column (its pressure with the surface
    /// [`Column::reference_surface`] of the run's density formulation).
    fn measure(
        &self,
        window: &Window,
        simulated: &Column,
        reference: &Column,
    ) -> (ColumnMetrics, Vec<ProfileBin>) {
        let surface = reference.reference_surface(self.params.density);
        let profile = profile(&window.bins(), reference, surface);
        let samples = window.samples();
        let surface_height = window.sum(|h| h.surface) / samples;
        let h = self.params.h;
        let region = |keep: &dyn Fn(f64) -> bool| -> Vec<ProfileBin> {
            profile.iter().filter(|b| keep(b.y)).copied().collect()
        };
        let wall = region(&|y| y < h);
        let surface = region(&|y| y > surface_height - h);
        let interior = region(&|y| y >= h && y <= surface_height - h);
        let [first, second] = &window.halves;
        let half_height = 0.5 * reference.height;
        let metrics = ColumnMetrics {
            l2_interior: relative_l2(&interior),
            l2_wall: relative_l2(&wall),
            l2_surface: relative_l2(&surface),
            mean_density_ratio: window.sum(|h| h.density_ratio)
                / window.sum(|h| h.density_count as f64),
            gradient_ratio: slope(&interior, |b| b.pressure) / slope(&interior, |b| b.reference),
            surface_drift: (second.mean(second.surface) - first.mean(first.surface))
                / reference.height,
            compression_ratio: (half_height - window.sum(|h| h.centre) / samples)
                / (half_height - reference.centre_of_mass()),
            profile_change: window.profile_change() / reference.pressure_scale(),
            max_speed_ratio: window.max_speed / simulated.speed_scale(),
            kinetic_ratio: window.sum(|h| h.kinetic)
                / samples
                / (self.mass * simulated.elastic_energy_per_mass()),
            peak_rise: (window.peak_height - simulated.height) / h,
        };
        (metrics, profile)
    }
}

/// `sqrt(sum (p - p_ref)^2 / sum p_ref^2)` over the bins (NaN for no bins).
fn relative_l2(bins: &[ProfileBin]) -> f64 {
    let error: f64 = bins
        .iter()
        .map(|b| (b.pressure - b.reference).powi(2))
        .sum();
    let scale: f64 = bins.iter().map(|b| b.reference.powi(2)).sum();
    (error / scale).sqrt()
}

/// The least-squares slope of `value` against height over the bins (NaN for fewer than 2).
fn slope(bins: &[ProfileBin], value: impl Fn(&ProfileBin) -> f64) -> f64 {
    least_squares_slope(bins.iter().map(|b| (b.y, value(b))))
}

/// The least-squares slope of `ln error` against `ln dx` over the (dx, error) points: the
/// order of convergence (NaN unless at least two errors are finite and positive).
pub fn convergence_order(points: &[(f64, f64)]) -> f64 {
    least_squares_slope(
        points
            .iter()
            .filter(|(dx, e)| *dx > 0.0 && *e > 0.0 && e.is_finite())
            .map(|(dx, e)| (dx.ln(), e.ln())),
    )
}

/// The slope b of the least-squares line y = a + b x (NaN for fewer than two points).
fn least_squares_slope(points: impl Iterator<Item = (f64, f64)> + Clone) -> f64 {
    let n = points.clone().count() as f64;
    let (sx, sy) = points
        .clone()
        .fold((0.0, 0.0), |(sx, sy), (x, y)| (sx + x, sy + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = points.fold((0.0, 0.0), |(sxy, sxx), (x, y)| {
        (sxy + (x - mx) * (y - my), sxx + (x - mx) * (x - mx))
    });
    if n < 2.0 { f64::NAN } else { sxy / sxx }
}

impl HydrostaticCheck {
    /// The runs with one density formulation, in the same order (the check as it would have
    /// been with that formulation alone).
    pub fn with_density(&self, density: DensityFormulation) -> HydrostaticCheck {
        let only = |runs: &[ColumnRun]| {
            let runs = runs.iter().filter(|r| r.case.density == density);
            runs.cloned().collect()
        };
        HydrostaticCheck {
            column: self.column,
            runs: only(&self.runs),
            wall_runs: only(&self.wall_runs),
        }
    }

    /// The density formulations run, in run order.
    pub fn densities(&self) -> Vec<DensityFormulation> {
        let mut densities: Vec<DensityFormulation> = Vec::new();
        for run in &self.runs {
            if !densities.contains(&run.case.density) {
                densities.push(run.case.density);
            }
        }
        densities
    }

    /// The runs of one dimension, form and kernel set, by resolution (of every density
    /// formulation the check holds: see [`Self::with_density`]).
    pub fn of(
        &self,
        dim: usize,
        form: PressureForm,
        kernel_set: KernelSetName,
    ) -> impl Iterator<Item = &ColumnRun> {
        self.runs.iter().filter(move |r| {
            r.case.dim == dim && r.case.form == form && r.case.kernel_set == kernel_set
        })
    }
}
