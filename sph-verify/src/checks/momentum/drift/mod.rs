//! Check 2 (dynamic part): drift of linear momentum, angular momentum and energy over a long
//! free run, for every pressure form, kernel set, integrator and density formulation
//! (summation, and continuity: see the last section).
//!
//! The scene is a free blob (a disc in 2D, a ball in 3D, [`Geometry::Blob`]) centred at the
//! origin, with no gravity and no walls, at the lattice mass. With summation density its
//! surface layer is short of neighbours (rho ~ 0.6 rho0 at the edge), so under any equation
//! of state with tension the surface is first pulled in: a transient that holds several
//! times the kinetic energy of the imposed velocities and drives speeds to ~0.4 c. So the
//! blob is first relaxed at rest ([`RELAX_STEPS`] steps of symplectic Euler with the run's
//! form, kernel set and density formulation, velocities damped by [`RELAX_DAMPING`] after each step), then given
//! the blob's velocities: a rigid spin about z ([`SPIN`], re-evaluated at the relaxed
//! positions) plus the seeded random velocities of [`Geometry::Blob`] ([`RANDOM_VELOCITY`]).
//! The kinetic energy left from the relaxation is recorded (`relaxation_residual`: 1e-5 to
//! 2e-3 of KE(0) for the symmetric forms with the variational kernel sets; more for `muller`
//! and the control, which do not settle). Every run takes the same number of steps with a
//! fixed dt, [`DT_FRACTION`] of the CFL bound `cfl h / (c + v_max(0))` of the imposed
//! velocities (symplectic integrators conserve energy best with a fixed step), and measures
//! the totals of [`sph_core::diagnostics::totals`] after every step (the maxima are over
//! every step; the stored time series keeps every step at first, then every few). The
//! largest energy errors come in the first ~10 steps (~h/c), the acoustic response to the
//! divergence of the imposed velocities; after it the integrator's error settles several
//! times lower (see `final_rel_energy_drift`). The drifts are normalised so that runs of
//! different size and speed compare:
//!
//! - linear momentum: `|P(t) - P(0)| / sum_i m_i |v_i(0)|` (the sum of the momenta's
//!   magnitudes, so that round-off of the sum is ~eps per operation whatever P(0) is);
//! - angular momentum about the centre of mass x_c: `L_c = sum_i m_i (x_i - x_c) x (v_i - v_c)`
//!   `= L_origin - x_c x P`, drift `|L_c(t) - L_c(0)| / sum_i m_i |x_i(0) - x_c(0)| |v_i(0)|`.
//!   The blob moves (the random velocities have a nonzero mean); with P conserved, L about
//!   the origin differs from L_c by the constant `x_c(0) x P`, so both are conserved, but
//!   about the centre of mass the control form's momentum drift does not leak into its
//!   angular momentum figure, which then measures only its net torque;
//! - energy: kinetic plus the EOS's internal energy `sum_i m_i e(rho_i)`, with summation
//!   densities recomputed at the sampled positions (symplectic Euler's stored densities lag
//!   one drift behind; a continuity density is the state and is used as stored), drift `(E(t) - E(0)) / KE(0)`, signed, relative to the initial kinetic
//!   energy: the energy of the motion, which is what is conserved, exchanged or lost (the
//!   relaxed blob starts with almost no internal energy, so E(0) ~ KE(0)).
//!
//! Linear momentum is conserved to round-off by the three symmetric forms (pair forces equal
//! and opposite), with or without artificial viscosity; angular momentum too, since each pair
//! force is along r_ij and both integrators conserve `sum m x x v` exactly for such forces
//! (symplectic Euler: `x' x v' = x x v' + dt v' x v'`). Energy is conserved only by a
//! variational semi-discretisation, which with summation density is `DensityWeighted` with
//! the pressure gradient taken from the density kernel (de/drho = p/rho^2 makes the
//! internal-energy rate cancel the kinetic one pair by pair); `muller` uses poly6 for density
//! and spiky for the gradient, so it is not variational even with form A. What remains is the
//! integrator's error (O(dt) fluctuation for symplectic Euler, O(dt^2) for leapfrog) and, in
//! the viscous variant, the viscosity's dissipation. Runs at dt/2 (the refinement runs) tell
//! the integrator's part from the form's. The check reports what it measures.
//!
//! Equation of state: Tait with gamma = 7 ([`EOS`]). The notes' unclamped linear law gives
//! the surface layer a tension of -0.4 rho0 c^2 that makes a free surface violent (see the
//! README's finding); the clamped law has a kink at rho0 (p' jumps from 0 to c^2), a
//! non-smooth Hamiltonian that spoils the symplectic integrators' long-time energy
//! behaviour, and no tension at all, so a spinning blob would evaporate into free particles
//! and stop interacting. Tait is smooth, and its tension (bounded by rho0 c^2/gamma) holds
//! the relaxed drop together.
//!
//! A run that fails (a blow-up or a time step above the stable bound) is a result: it keeps
//! the samples taken before the failure and the error's message.
//!
//! **Continuity density** ([`DensityFormulation::Continuity`], issue 10) is the test of the
//! pairing argument of `sph_core::continuity`: the energy `sum m v^2/2 + sum m e(rho)` is
//! conserved by the semi-discrete system of form A with the mass-weighted continuity
//! equation, and of pressure-sum with the volume-weighted one, for every kernel set (both use
//! the pressure kernel's gradient, so `muller` too), while mean-pressure, given the
//! volume-weighted rate, has half the force of its partner and is not variational. Every
//! inviscid case (form, kernel set, integrator, 2D and 3D) runs with it beside its summation
//! run, and the 2D dt refinement covers every symmetric form and kernel set
//! ([`DriftCheckConfig::continuity_refinement_forms`]). The runs use no density diffusion:
//! diffusion is dissipative, and would hide whether the pair is variational behind the energy
//! it removes. The relaxation uses the run's formulation too. A continuity blob starts at
//! rho0 (the scene's initial density for a blob: it has no surface at rest, so no surface
//! deficit), where every pressure is exactly zero: the relaxation has no force to act on and
//! leaves the lattice and rho0 as they are (its measured residual is 0), and that is the
//! start the velocities are imposed on. The density is then the state: the energy is
//! `sum m e(rho_i)` of the stored `particles.density`, which both integrators advance with
//! the positions (symplectic Euler with the new velocity at the old positions, leapfrog by
//! the trapezoid over the drift), so it is never recomputed. The viscous variant stays a
//! summation run (it measures the viscosity's dissipation).
//!
//! Measured (2D, the refinement ratio max |E - E0| at dt over at dt/2, every kernel set):
//! form A with continuity 1.9 to 3.1 with symplectic Euler and 4.0 with leapfrog, `muller`
//! included (with summation its energy grows to ~1e2 KE0); pressure-sum 2.1 to 3.7 and 4.0;
//! mean-pressure 1.0. So both pairings are variational and form B is not. (This check found
//! that the engine's first leapfrog took the second density half-step at the half-advanced
//! densities, which for the volume-weighted rate, which depends on them, made it first
//! order: ratios 2.2 to 2.9. The engine now iterates that half-step once.)

mod report;

pub use report::write_drift_report;

use crate::checks::Size;
use crate::progress::Progress;
use rayon::prelude::*;
use serde::Serialize;
use sph_core::diagnostics::{Totals, totals};
use sph_core::geometry::Blob;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::NeighbourGrid;
use sph_core::passes::ForcePasses;
use sph_core::simulation::{Run, every_step};
use sph_core::{
    DensityFormulation, Eos, Geometry, Integrator, Mass, Params, Particles, PressureForm, Scene,
    Space, StepReport, TimeStep, Vector, Viscosity,
};
use sph_kernels::{KernelSet, KernelSetName, KernelSetVisitor};

/// The drift's section of the summary.
pub(super) const SECTION: &str = "momentum-drift";

/// Lattice spacing dx (m).
pub const DX: f64 = 0.01;
/// Support radius h = 2 dx (m).
pub const H: f64 = 2.0 * DX;
/// Rest density (kg/m^D).
pub const RHO0: f64 = 1000.0;
/// Speed of sound c (m/s): about ten times the fastest imposed velocity (~1.2 m/s), a Mach
/// number of ~0.1.
pub const SOUND_SPEED: f64 = 10.0;
/// Tait's law with gamma = 7 (see the module documentation for why).
pub const EOS: Eos = Eos::Tait { gamma: 7.0 };
/// Angular velocity of the blob's rigid spin about z (rad/s).
pub const SPIN: f64 = 5.0;
/// Amplitude of the random velocity components (m/s).
pub const RANDOM_VELOCITY: f64 = 0.5;
/// The fixed dt as a fraction of the CFL bound `cfl h / (c + v_max(0))` of the initial
/// state: half, so that the bound the solver checks every step (CFL with the current v_max,
/// and the force bound) is not reached as the blob's speeds and accelerations change.
pub const DT_FRACTION: f64 = 0.5;
/// Steps of the relaxation at rest that precedes every run (see [`RELAX_DAMPING`]).
pub const RELAX_STEPS: u64 = 300;
/// Velocities are multiplied by this after each relaxation step: an e-folding time of 33
/// steps (~0.006 s, a third of a sound crossing of the 2D disc), so that 300 steps (~1.5
/// crossings) let the surface layer's pull-in happen and damp it to 1e-5 to 2e-3 of the
/// imposed kinetic energy (symmetric forms, variational kernel sets).
pub const RELAX_DAMPING: f64 = 0.97;
/// Monaghan's alpha of the viscous variant (beta = 0), the engine's default for water.
pub const ARTIFICIAL_ALPHA: f64 = 0.05;
/// Round-off of one step relative to the momentum scale `sum_i m_i |v_i|` (or the angular
/// one), with u = eps/2 = 1.1e-16. The pair forces cancel exactly, so only rounding is left:
/// a kick `v_i += dt a_i` rounds v_i by at most u |v_i|, and a_i, a sum of n neighbour
/// terms, carries at most n u sum_j |term_ij|. The terms' magnitudes add up to
/// `sum_j |term_ij| ~ 2 |p_i|/rho h sum_j V_j |gradW_ij| ~ 4 |p_i|/(rho h)` (the lattice
/// sum `h sum_j V_j |gradW_ij|` is ~2), and an acoustic pressure is `|p| ~ rho c |v|`, so
/// `dt sum_j |term_ij| ~ 4 (c dt/h) |v_i| ~ 0.4 |v_i|` at c dt/h = 0.09: below |v_i|. A
/// kick then rounds by at most (1 + n) u relative, leapfrog kicks twice, and n <= 45
/// neighbours inside h = 2 dx in 3D (33 on an ideal lattice, more where the drop is
/// compressed): 2 x 46 x 1.1e-16 ~ 1e-14 per step, rounded up to 100 eps = 2.2e-14. The
/// summation of the totals themselves adds ~N u ~ 1e-13 once, well inside `steps x` this.
pub const ROUND_OFF_PER_STEP: f64 = 100.0 * f64::EPSILON;

/// The tolerance on the relative linear and angular momentum drift of a conservative run of
/// `steps` steps: the worst case in which every step's round-off adds up in the same
/// direction, `steps x` [`ROUND_OFF_PER_STEP`].
pub fn round_off_tolerance(steps: u64) -> f64 {
    steps as f64 * ROUND_OFF_PER_STEP
}

/// Whether a run has viscosity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityCase {
    /// No viscosity: the energy drift is the integrator's (and the form's).
    None,
    /// Monaghan's artificial viscosity with alpha = [`ARTIFICIAL_ALPHA`], beta = 0: the
    /// energy it dissipates is reported.
    Artificial,
}

impl ViscosityCase {
    /// Both cases, in report order.
    pub const ALL: [ViscosityCase; 2] = [ViscosityCase::None, ViscosityCase::Artificial];

    /// The name used in files.
    pub const fn as_str(self) -> &'static str {
        match self {
            ViscosityCase::None => "none",
            ViscosityCase::Artificial => "artificial",
        }
    }

    /// The engine's viscosity model for this case.
    pub const fn viscosity(self) -> Viscosity {
        match self {
            ViscosityCase::None => Viscosity::None,
            ViscosityCase::Artificial => Viscosity::Artificial {
                alpha: ARTIFICIAL_ALPHA,
                beta: 0.0,
            },
        }
    }
}

impl std::fmt::Display for ViscosityCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What to run: blob sizes, run length, sampling, and which cases.
#[derive(Debug, Clone)]
pub struct DriftCheckConfig {
    /// Radius of the 2D disc (m); `None` skips 2D.
    pub radius_2d: Option<f64>,
    /// Radius of the 3D ball (m); `None` skips 3D.
    pub radius_3d: Option<f64>,
    /// Steps per run (at the base dt).
    pub steps: u64,
    /// The time series keeps every step up to this one (the acoustic response to the
    /// imposed velocities, where the largest energy errors come), then every this many steps
    /// and the last; the maxima cover every step.
    pub sample_interval: u64,
    /// Seed of the blob's random velocities.
    pub seed: u64,
    /// The pressure forms.
    pub forms: Vec<PressureForm>,
    /// The kernel sets.
    pub kernel_sets: Vec<KernelSetName>,
    /// The integrators of the inviscid runs (every form and kernel set).
    pub integrators: Vec<Integrator>,
    /// The density formulations of the inviscid runs (every form, kernel set and
    /// integrator, and the relaxation before them): summation, and continuity without
    /// diffusion (see the module documentation). The viscous variant and
    /// [`refinement_forms`](Self::refinement_forms) are summation runs.
    pub densities: Vec<DensityFormulation>,
    /// The integrators of the viscous variant (every form and kernel set, artificial
    /// viscosity with alpha = [`ARTIFICIAL_ALPHA`], summation density); empty for none.
    pub viscous_integrators: Vec<Integrator>,
    /// The dimensions (2, 3) of the viscous variant.
    pub viscous_dims: Vec<usize>,
    /// Forms of the dt-refinement runs with summation density: 2D (if 2D runs),
    /// [`REFINEMENT_KERNEL_SET`], no viscosity, every integrator, at dt/2 for twice the steps
    /// from the same start; the ratio of the energy drifts tells an integrator's error (which
    /// shrinks with dt, by 2 for symplectic Euler and 4 for leapfrog) from a form's (which
    /// does not). Empty for none.
    pub refinement_forms: Vec<PressureForm>,
    /// Forms of the dt-refinement runs with continuity density (run only if
    /// [`densities`](Self::densities) holds continuity, whose base runs they are compared
    /// with): 2D, every kernel set of
    /// [`continuity_refinement_kernel_sets`](Self::continuity_refinement_kernel_sets), no
    /// viscosity, every integrator. Empty for none.
    pub continuity_refinement_forms: Vec<PressureForm>,
    /// The kernel sets of the continuity refinement runs.
    pub continuity_refinement_kernel_sets: Vec<KernelSetName>,
}

/// The kernel set of the summation dt-refinement runs: a variational one (one kernel for
/// density and pressure gradient), smooth (C2), so that form A's energy error is the
/// integrator's alone.
pub const REFINEMENT_KERNEL_SET: KernelSetName = KernelSetName::WendlandC2;

impl DriftCheckConfig {
    /// The report's runs, 1000 steps each, sampled every 20 steps, seed 2026: every form and
    /// kernel set, without viscosity with both integrators and both density formulations,
    /// and with artificial viscosity with leapfrog and summation density (the dissipation
    /// does not depend on the integrator), plus the 2D dt refinement. Full: a disc of radius
    /// 0.1 m (316 particles) and a ball of radius 0.04 m (280 particles), refinement of the
    /// three symmetric forms, with continuity density for every kernel set; about 25 s of
    /// release build on two cores. [`Size::Quick`]: the disc only, radius 0.07 m (156
    /// particles), still 1000 steps, refinement of form A with summation density and of form
    /// A and pressure-sum with continuity density, [`REFINEMENT_KERNEL_SET`] only; about 4 s.
    pub fn new(size: Size) -> Self {
        let quick = size == Size::Quick;
        let symmetric: Vec<PressureForm> = PressureForm::ALL
            .into_iter()
            .filter(|f| f.conserves_momentum())
            .collect();
        Self {
            radius_2d: Some(if quick { 0.07 } else { 0.1 }),
            radius_3d: if quick { None } else { Some(0.04) },
            steps: 1000,
            sample_interval: 20,
            seed: 2026,
            forms: PressureForm::ALL.to_vec(),
            kernel_sets: KernelSetName::ALL.to_vec(),
            integrators: Integrator::ALL.to_vec(),
            densities: vec![
                DensityFormulation::Summation,
                DensityFormulation::Continuity,
            ],
            viscous_integrators: vec![Integrator::Leapfrog],
            viscous_dims: if quick { vec![2] } else { vec![2, 3] },
            refinement_forms: if quick {
                vec![PressureForm::DensityWeighted]
            } else {
                symmetric.clone()
            },
            continuity_refinement_forms: if quick {
                vec![PressureForm::DensityWeighted, PressureForm::PressureSum]
            } else {
                symmetric
            },
            continuity_refinement_kernel_sets: if quick {
                vec![REFINEMENT_KERNEL_SET]
            } else {
                KernelSetName::ALL.to_vec()
            },
        }
    }

    /// The cases in report order: the summation runs (dimension, viscosity, integrator,
    /// kernel set, form; then the refinement runs), then the continuity runs in the same
    /// order, so that the summation runs come first, as they did before continuity density.
    fn cases(&self) -> Vec<Case> {
        let mut blocks = Vec::new();
        for density in [
            DensityFormulation::Summation,
            DensityFormulation::Continuity,
        ] {
            if !self.densities.contains(&density) {
                continue;
            }
            let summation = density == DensityFormulation::Summation;
            for (dim, radius) in [(2, self.radius_2d), (3, self.radius_3d)] {
                let Some(radius) = radius else { continue };
                blocks.push(Block {
                    dim,
                    radius,
                    density,
                    viscosity: ViscosityCase::None,
                    integrators: &self.integrators,
                    kernel_sets: &self.kernel_sets,
                    forms: &self.forms,
                    refinement: 1,
                });
                if summation && self.viscous_dims.contains(&dim) {
                    blocks.push(Block {
                        viscosity: ViscosityCase::Artificial,
                        integrators: &self.viscous_integrators,
                        ..blocks[blocks.len() - 1]
                    });
                }
            }
            if let Some(radius) = self.radius_2d {
                let (kernel_sets, forms) = if summation {
                    (
                        std::slice::from_ref(&REFINEMENT_KERNEL_SET),
                        &self.refinement_forms,
                    )
                } else {
                    (
                        &self.continuity_refinement_kernel_sets[..],
                        &self.continuity_refinement_forms,
                    )
                };
                blocks.push(Block {
                    dim: 2,
                    radius,
                    density,
                    viscosity: ViscosityCase::None,
                    integrators: &self.integrators,
                    kernel_sets,
                    forms,
                    refinement: 2,
                });
            }
        }
        blocks.iter().flat_map(Block::cases).collect()
    }
}

/// Every combination of some integrators, kernel sets and forms, in one dimension and
/// viscosity case.
#[derive(Debug, Clone, Copy)]
struct Block<'a> {
    dim: usize,
    radius: f64,
    density: DensityFormulation,
    viscosity: ViscosityCase,
    integrators: &'a [Integrator],
    kernel_sets: &'a [KernelSetName],
    forms: &'a [PressureForm],
    refinement: u64,
}

impl Block<'_> {
    fn cases(&self) -> Vec<Case> {
        let mut cases = Vec::new();
        for &integrator in self.integrators {
            for &kernel_set in self.kernel_sets {
                for &form in self.forms {
                    cases.push(Case {
                        dim: self.dim,
                        radius: self.radius,
                        density: self.density,
                        form,
                        kernel_set,
                        integrator,
                        viscosity: self.viscosity,
                        refinement: self.refinement,
                    });
                }
            }
        }
        cases
    }
}

/// One run's identity.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Case {
    dim: usize,
    radius: f64,
    density: DensityFormulation,
    form: PressureForm,
    kernel_set: KernelSetName,
    integrator: Integrator,
    viscosity: ViscosityCase,
    /// dt is the base dt divided by this, and the steps multiplied by it.
    refinement: u64,
}

impl Case {
    /// Whether two cases start from the same relaxed blob.
    fn same_blob(&self, other: &Case) -> bool {
        self.dim == other.dim
            && self.density == other.density
            && self.kernel_set == other.kernel_set
            && self.form == other.form
    }
}

/// The totals at one sampled step, as relative drifts from the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftSample {
    /// Steps taken.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// `|P(t) - P(0)| / sum_i m_i |v_i(0)|`.
    pub momentum: f64,
    /// `|L_c(t) - L_c(0)| / sum_i m_i |x_i(0) - x_c(0)| |v_i(0)|`, about the centre of mass.
    pub angular_momentum: f64,
    /// `(E(t) - E(0)) / KE(0)`, E kinetic plus internal, signed.
    pub energy: f64,
    /// Largest particle speed (m/s).
    pub max_speed: f64,
}

/// The normalisations of one run, from its initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftScales {
    /// `sum_i m_i |v_i(0)|`.
    pub momentum: f64,
    /// `sum_i m_i |x_i(0) - x_c(0)| |v_i(0)|`.
    pub angular_momentum: f64,
    /// Kinetic energy KE(0).
    pub kinetic_energy: f64,
    /// Internal energy of the EOS at the start: what the relaxation left, near zero.
    pub internal_energy: f64,
}

/// One run: its case, its time series and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct DriftRun {
    /// 2 or 3.
    pub dim: usize,
    /// How the density is found: by summation, or advanced by the continuity equation
    /// paired with the form (no diffusion).
    pub density: DensityFormulation,
    /// The pressure form.
    pub form: PressureForm,
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The integrator.
    pub integrator: Integrator,
    /// Without or with viscosity.
    pub viscosity: ViscosityCase,
    /// 1 for the base dt; 2 for a refinement run at dt/2 with twice the steps.
    pub refinement: u64,
    /// Fluid particles (0 if the scene could not be built).
    pub particles: usize,
    /// Steps taken (fewer than asked if the run failed).
    pub steps: u64,
    /// The fixed step (s).
    pub dt: f64,
    /// The normalisations.
    pub scales: DriftScales,
    /// Kinetic energy left at the end of the relaxation, relative to KE(0) after the
    /// velocities are imposed.
    pub relaxation_residual: f64,
    /// The drifts at step 0, every step up to `sample_interval`, then every
    /// `sample_interval` steps (times the refinement) and at the last step taken.
    pub samples: Vec<DriftSample>,
    /// The largest drifts over every step (not only the samples).
    pub maxima: DriftMaxima,
    /// `None` if the run completed; else the error's message.
    pub failure: Option<String>,
}

impl DriftRun {
    /// Whether the run took every step.
    pub fn completed(&self) -> bool {
        self.failure.is_none()
    }

    /// Largest relative linear momentum drift over every step.
    pub fn max_momentum_drift(&self) -> f64 {
        self.maxima.momentum
    }

    /// Largest relative angular momentum drift over every step.
    pub fn max_angular_momentum_drift(&self) -> f64 {
        self.maxima.angular_momentum
    }

    /// Largest |relative energy drift| over every step.
    pub fn max_energy_drift(&self) -> f64 {
        self.maxima.energy
    }

    /// The relative energy drift at the last sample (the last step taken), signed
    /// (negative: energy lost).
    pub fn final_energy_drift(&self) -> f64 {
        self.samples.last().map_or(f64::NAN, |s| s.energy)
    }

    /// Largest particle speed over every step (m/s).
    pub fn max_speed(&self) -> f64 {
        self.maxima.speed
    }
}

/// The largest drifts of a run, over every step (a NaN, which the blow-up detection should
/// make impossible, propagates instead of passing as small).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriftMaxima {
    /// Largest [`DriftSample::momentum`].
    pub momentum: f64,
    /// Largest [`DriftSample::angular_momentum`].
    pub angular_momentum: f64,
    /// Largest |[`DriftSample::energy`]|.
    pub energy: f64,
    /// Largest [`DriftSample::max_speed`] (m/s).
    pub speed: f64,
}

impl DriftMaxima {
    /// Takes one more step's figures into account.
    pub fn include(&mut self, s: &DriftSample) {
        let max = |a: f64, b: f64| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        };
        self.momentum = max(self.momentum, s.momentum);
        self.angular_momentum = max(self.angular_momentum, s.angular_momentum);
        self.energy = max(self.energy, s.energy.abs());
        self.speed = max(self.speed, s.max_speed);
    }
}

/// Everything the drift check measured.
#[derive(Debug, Clone)]
pub struct DriftCheck {
    /// Steps asked of every run.
    pub steps: u64,
    /// One entry per case, in the configuration's order (density formulation, summation
    /// first; in each, dimension, viscosity, integrator, kernel set, form; then the
    /// refinement runs).
    pub runs: Vec<DriftRun>,
}

impl DriftCheck {
    /// The tolerance on the conservative runs' momentum drifts, [`round_off_tolerance`] of
    /// the steps asked.
    pub fn tolerance(&self) -> f64 {
        round_off_tolerance(self.steps)
    }

    /// The runs at the base dt (every case but the refinement runs).
    pub fn base_runs(&self) -> impl Iterator<Item = &DriftRun> {
        self.runs.iter().filter(|r| r.refinement == 1)
    }

    /// The base-dt runs of one pressure form.
    pub fn of_form(&self, form: PressureForm) -> impl Iterator<Item = &DriftRun> {
        self.base_runs().filter(move |r| r.form == form)
    }

    /// The base-dt runs of one density formulation.
    pub fn of_density(&self, density: DensityFormulation) -> impl Iterator<Item = &DriftRun> {
        self.base_runs().filter(move |r| r.density == density)
    }

    /// The base-dt run matching a refinement run (same dimension, density formulation,
    /// form, kernel set, integrator and viscosity).
    pub fn base_of(&self, fine: &DriftRun) -> Option<&DriftRun> {
        self.base_runs().find(|r| {
            r.dim == fine.dim
                && r.density == fine.density
                && r.form == fine.form
                && r.kernel_set == fine.kernel_set
                && r.integrator == fine.integrator
                && r.viscosity == fine.viscosity
        })
    }
}

/// Runs every configured case. The blob is relaxed once per dimension, density formulation,
/// kernel set and form (a group), and every integrator, viscosity and refinement case of the group starts from
/// that relaxed state. The groups run in parallel on rayon's pool: at a few hundred
/// particles a step is short enough that sending each of its parallel passes into the pool
/// from outside and waiting for it costs as much as the work, while from inside the pool
/// the passes are split among its threads directly. Each run is deterministic, so the
/// results do not depend on the thread count.
pub fn run(config: &DriftCheckConfig, progress: &Progress) -> DriftCheck {
    let cases = config.cases();
    progress.set_length(cases.len() as u64);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        match groups.iter_mut().find(|g| cases[g[0]].same_blob(case)) {
            Some(group) => group.push(k),
            None => groups.push(vec![k]),
        }
    }
    let done: Vec<Vec<(usize, DriftRun)>> = groups
        .par_iter()
        .map(|group| {
            let group_cases: Vec<Case> = group.iter().map(|&k| cases[k]).collect();
            let runs = match group_cases[0].dim {
                2 => run_group::<DVec2>(&group_cases, config, progress),
                _ => run_group::<DVec3>(&group_cases, config, progress),
            };
            group.iter().copied().zip(runs).collect()
        })
        .collect();
    let mut indexed: Vec<(usize, DriftRun)> = done.into_iter().flatten().collect();
    indexed.sort_by_key(|(k, _)| *k);
    DriftCheck {
        steps: config.steps,
        runs: indexed.into_iter().map(|(_, run)| run).collect(),
    }
}

/// The parameters of a case, with an adaptive placeholder step until dt is known.
fn params(case: &Case) -> Params {
    Params {
        h: H,
        rho0: RHO0,
        sound_speed: SOUND_SPEED,
        eos: EOS,
        pressure_form: case.form,
        kernel_set: case.kernel_set,
        viscosity: case.viscosity.viscosity(),
        gravity: 0.0,
        time_step: TimeStep::Adaptive {
            max_dt: 1e-3,
            min_dt: None,
        },
        integrator: case.integrator,
        reflecting_box: None,
        // Particle i stays particle i, so that the relaxed blob gets back its own velocity.
        reorder_interval: 0,
        density: case.density,
        ..Params::default()
    }
}

/// A run record with nothing measured yet.
fn empty_run(case: &Case) -> DriftRun {
    DriftRun {
        dim: case.dim,
        density: case.density,
        form: case.form,
        kernel_set: case.kernel_set,
        integrator: case.integrator,
        viscosity: case.viscosity,
        refinement: case.refinement,
        particles: 0,
        steps: 0,
        dt: f64::NAN,
        scales: DriftScales {
            momentum: f64::NAN,
            angular_momentum: f64::NAN,
            kinetic_energy: f64::NAN,
            internal_energy: f64::NAN,
        },
        relaxation_residual: f64::NAN,
        samples: Vec::new(),
        maxima: DriftMaxima::default(),
        failure: None,
    }
}

/// The blob of one dimension, density formulation, kernel set and form, relaxed, with its velocities imposed.
struct Start<V> {
    particles: Particles<V>,
    dt: f64,
    residual: f64,
}

/// Relaxes the group's blob once, then runs each of its cases from it.
fn run_group<V: Space>(
    cases: &[Case],
    config: &DriftCheckConfig,
    progress: &Progress,
) -> Vec<DriftRun> {
    let start = relaxed_blob::<V>(&cases[0], config);
    cases
        .iter()
        .map(|case| {
            let mut run = empty_run(case);
            let result = start
                .as_ref()
                .map_err(|message| format!("relaxation: {message}"))
                .and_then(|start| simulate(case, config, start, &mut run));
            if let Err(message) = result {
                run.failure = Some(message);
            }
            progress.inc(1);
            run
        })
        .collect()
}

/// Builds the blob with [`Geometry::Blob`], relaxes it at rest (see [`RELAX_STEPS`]), then
/// gives each particle its blob velocity, with the spin re-evaluated at its relaxed position.
fn relaxed_blob<V: Space>(case: &Case, config: &DriftCheckConfig) -> Result<Start<V>, String> {
    let scene = Scene {
        dim: V::DIM,
        spacing: DX,
        mass: Mass::default(),
        end_time: 1.0,
        frames: 1,
        geometry: Geometry::Blob(Blob {
            radius: case.radius,
            spin: SPIN,
            random_velocity: RANDOM_VELOCITY,
            seed: config.seed,
        }),
        params: params(case),
        limits: Default::default(),
        initial_density: Default::default(),
        probes: Vec::new(),
        probe_interval: None,
        relax: None,
        wall_mass: None,
        domain: None,
    };
    scene.validate().map_err(|e| e.to_string())?;
    let mut particles = scene.build::<V>().map_err(|e| e.to_string())?;
    let v_max = particles
        .velocity
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max);
    let dt = DT_FRACTION * scene.params.cfl * H / (SOUND_SPEED + v_max);
    let spin = |x: V| {
        V::from_fn(|a| match a {
            0 => -SPIN * x.component(1),
            1 => SPIN * x.component(0),
            _ => 0.0,
        })
    };
    let noise: Vec<V> = (0..particles.len())
        .map(|i| particles.velocity[i] - spin(particles.position[i]))
        .collect();
    let relax = Params {
        integrator: Integrator::SymplecticEuler,
        viscosity: Viscosity::None,
        time_step: TimeStep::Fixed {
            dt,
            allow_unstable: false,
        },
        ..scene.params
    };
    particles.velocity.fill(V::ZERO);
    let mut run = Run::new(particles, relax).map_err(|e| e.to_string())?;
    let mut damp = every_step(|run: &mut Run<V>, _: &StepReport| {
        for v in &mut run.particles_mut().velocity {
            *v *= RELAX_DAMPING;
        }
    });
    run.run_steps(RELAX_STEPS, &mut damp)
        .map_err(|e| e.to_string())?;
    let mut particles = run.into_particles();
    let residual_ke = totals(&particles, &relax).kinetic;
    for (i, n) in noise.into_iter().enumerate() {
        particles.velocity[i] = spin(particles.position[i]) + n;
    }
    Ok(Start {
        dt,
        residual: residual_ke / totals(&particles, &relax).kinetic,
        particles,
    })
}

/// Runs a case from its relaxed start, filling `run` as it goes, so that a failure keeps
/// what came before it.
fn simulate<V: Space>(
    case: &Case,
    config: &DriftCheckConfig,
    start: &Start<V>,
    run: &mut DriftRun,
) -> Result<(), String> {
    let dt = start.dt / case.refinement as f64;
    let params = Params {
        time_step: TimeStep::Fixed {
            dt,
            allow_unstable: false,
        },
        ..params(case)
    };
    let mut simulation = Run::new(start.particles.clone(), params).map_err(|e| e.to_string())?;
    let particles = simulation.particles();
    run.particles = particles.fluid_count();
    run.dt = dt;
    run.relaxation_residual = start.residual;
    let mut meter = Meter::new(particles);
    // A continuity density is the state: its energy is `sum m e(rho)` of the stored
    // densities, which both integrators advance with the positions.
    let continuity = case.density == DensityFormulation::Continuity;
    // A summation start's densities lag its last drift: recompute them.
    let first = meter.measure(particles, &params, continuity);
    // Leapfrog evaluates summation densities at the positions it ends a step with;
    // symplectic Euler's lag one drift behind.
    let densities_current = continuity || params.integrator == Integrator::Leapfrog;
    run.scales = DriftScales {
        momentum: sum_over(particles, |m, _, v| m * v.length()),
        angular_momentum: sum_over(particles, |m, x, v| {
            m * (x.embed3() - first.centre).length() * v.length()
        }),
        kinetic_energy: first.totals.kinetic,
        internal_energy: first.totals.internal,
    };
    let scales = run.scales;
    let sample = |now: &State, step: u64, time: f64| DriftSample {
        step,
        time,
        momentum: (now.totals.momentum - first.totals.momentum).length() / scales.momentum,
        angular_momentum: (now.angular_momentum() - first.angular_momentum()).length()
            / scales.angular_momentum,
        energy: (now.totals.energy() - first.totals.energy()) / scales.kinetic_energy,
        max_speed: now.max_speed,
    };
    let zero = sample(&first, 0, 0.0);
    run.maxima.include(&zero);
    run.samples.push(zero);
    let interval = config.sample_interval.max(1) * case.refinement;
    let steps = config.steps * case.refinement;
    let mut observe = every_step(|simulation: &mut Run<V>, report: &StepReport| {
        let step = report.step;
        run.steps = step;
        let state = meter.measure(
            simulation.particles(),
            simulation.params(),
            densities_current,
        );
        let now = sample(&state, step, report.time);
        run.maxima.include(&now);
        if step < interval || step % interval == 0 || step == steps {
            run.samples.push(now);
        }
    });
    simulation
        .run_steps(steps, &mut observe)
        .map_err(|e| e.to_string())
}

/// `sum_i f(m_i, x_i, v_i)` over the particles: the sums of magnitudes that normalise the
/// drifts, which [`totals`] (sums of vectors) does not give.
fn sum_over<V: Vector>(p: &Particles<V>, f: impl Fn(f64, V, V) -> f64) -> f64 {
    (0..p.len())
        .map(|i| f(p.mass[i], p.position[i], p.velocity[i]))
        .sum()
}

/// The totals of one state, with its centre of mass and top speed.
struct State {
    totals: Totals,
    centre: DVec3,
    max_speed: f64,
}

impl State {
    /// `L_c = L_origin - x_c x P`, the angular momentum about the centre of mass.
    fn angular_momentum(&self) -> DVec3 {
        self.totals.angular_momentum - self.centre.cross(self.totals.momentum)
    }
}

/// Measures states without touching the run: where the run's densities lag its positions,
/// they are recomputed on a copy, so that the energy pairs x, v and rho of the same instant.
struct Meter<V> {
    copy: Particles<V>,
    grid: NeighbourGrid<V>,
    passes: ForcePasses<V>,
}

impl<V: Vector> Meter<V> {
    fn new(particles: &Particles<V>) -> Self {
        Self {
            copy: particles.clone(),
            grid: NeighbourGrid::new(H),
            passes: ForcePasses::default(),
        }
    }

    /// The state of `particles`, with their own densities if `densities_current`, else with
    /// densities recomputed at their positions.
    fn measure(
        &mut self,
        particles: &Particles<V>,
        params: &Params,
        densities_current: bool,
    ) -> State {
        if densities_current {
            return state(particles, params);
        }
        self.copy.clone_from(particles);
        self.grid.par_build(&self.copy.position);
        self.passes.find_neighbours(&self.grid, &self.copy);
        params.kernel_set.visit::<V, _>(
            params.h,
            Densities {
                passes: &self.passes,
                particles: &mut self.copy,
            },
        );
        state(&self.copy, params)
    }
}

/// The totals, centre of mass and top speed of `p`, with its stored densities.
fn state<V: Vector>(p: &Particles<V>, params: &Params) -> State {
    let mass: f64 = p.mass.iter().sum();
    let centre = (0..p.len()).fold(DVec3::ZERO, |sum, i| {
        sum + p.position[i].embed3() * p.mass[i]
    }) / mass;
    State {
        totals: totals(p, params),
        centre,
        max_speed: p.velocity.iter().map(|v| v.length()).fold(0.0, f64::max),
    }
}

/// The density pass with a kernel set's density kernel.
struct Densities<'a, V> {
    passes: &'a ForcePasses<V>,
    particles: &'a mut Particles<V>,
}

impl<V: Vector> KernelSetVisitor<V> for Densities<'_, V> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        self.passes.density(&set.density(), self.particles);
    }
}
