//! Simulation parameters, their validation, and the time-step bounds: the configuration
//! layer, below the algorithms that read it. The options of the density, pressure-solve and
//! boundary algorithms live in submodules of their own, re-exported here.

mod boundary;
mod density;
mod solve;

pub use boundary::{ReflectingBox, WallTreatment};
pub use density::{DensityDiffusion, DensityFormulation};
pub use solve::{MAX_SOLVE_ITERATIONS, OnNonConvergence, PressureSolve, PressureSolver};

use crate::lattice::for_each_point_around_origin;
use crate::{Eos, PressureForm, Viscosity};
use serde::{Deserialize, Serialize};
use sph_kernels::{Kernel, KernelSetName, Vector};

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TimeStep {
    /// A fixed dt (s), checked against the stable bound every step: exceeding it is an error
    /// unless `allow_unstable` is set (the stability studies need to go past it).
    Fixed {
        /// The step (s).
        dt: f64,
        /// Run on even when dt exceeds the bound.
        #[serde(default)]
        allow_unstable: bool,
    },
    /// dt = the smallest bound each step, capped at `max_dt` (s). A bound that falls below
    /// `min_dt` (or is zero, infinite or NaN) stops the run with [`crate::StepError::StepCollapsed`]
    /// instead of stepping on with a vanishing dt (DualSPHysics' `DtMin` plays the same role).
    Adaptive {
        /// Upper limit on dt (s).
        max_dt: f64,
        /// Lower limit on dt (s); default [`MIN_DT_FRACTION`] times the smallest bound at
        /// rest (see [`Params::min_dt`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min_dt: Option<f64>,
    },
}

/// The default `min_dt` of an adaptive step, as a fraction of the smallest step bound at rest
/// under gravity (see [`Params::min_dt`]). The example scenes' steps never fall below 0.72 of
/// that bound (the dam break's impact), nor below 0.49 in the violent unclamped dam break; a
/// step a thousand times smaller means speeds of about 1000 c or accelerations a million
/// times the acoustic scale c^2/h: the state is broken.
pub const MIN_DT_FRACTION: f64 = 1e-3;

/// Standard gravity (m/s^2): the default of [`Params::gravity`], in code and in scene files.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The default [`Params::max_density_error`]: a mean `|rho/rho0 - 1|` over the fluid of 50 %.
/// The example scenes stay below 0.26 (the free blob, whose thin surface layer is short of
/// neighbours) and weakly compressible runs aim at about 1 %.
pub const DEFAULT_MAX_DENSITY_ERROR: f64 = 0.5;

/// The smallest support radius in particle spacings, `h >= 1.2 dx`. At 1.2 dx the nearest
/// lattice neighbours (at dx) carry at most 3 % of a particle's own weight W(0) (poly6: 2.9 %;
/// cubic 0.9 %, spiky 0.5 %, Wendland C2 0.3 %), so below it a particle's density is little
/// more than its self contribution.
pub const MIN_SUPPORT_RATIO: f64 = 1.2;

/// The largest support radius in particle spacings, `h <= 20 dx`. The lattice mass sums the
/// kernel over `(2 ceil(h/dx) + 1)^D` lattice points and a run has about `(4/3) pi (h/dx)^3`
/// neighbours per particle (`pi (h/dx)^2` in 2D): at 20 dx that is 68,921 points and 33,500
/// neighbours in 3D, where SPH practice uses 1.5 to 4 dx. (Scenes also limit the neighbour
/// count itself, more tightly, with an option to lift it: see `Limits`.)
pub const MAX_SUPPORT_RATIO: f64 = 20.0;

/// The range of support radii (m) the engine accepts: the kernels' normalisations go as
/// h^-9 (3D poly6) and their gradients as h^-4, so outside about 1e-12 m to 1e12 m their
/// products with masses and pressures leave f64's range. Give lengths in metres.
pub const SUPPORT_RANGE: (f64, f64) = (1e-12, 1e12);

/// The time integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// `v += dt a(x, v); x += dt v` (the interactive default; first order, symplectic).
    #[default]
    SymplecticEuler,
    /// Kick-drift-kick leapfrog (velocity Verlet): `v += dt/2 a; x += dt v; v += dt/2 a(x')`.
    /// Second order and symplectic for conservative forces.
    Leapfrog,
}

impl Integrator {
    /// Both integrators, in report order.
    pub const ALL: [Integrator; 2] = [Integrator::SymplecticEuler, Integrator::Leapfrog];

    /// The name used in scene files and reports.
    pub const fn as_str(self) -> &'static str {
        match self {
            Integrator::SymplecticEuler => "symplectic-euler",
            Integrator::Leapfrog => "leapfrog",
        }
    }
}

/// Every parameter of a simulation, in SI units (lengths m, times s; densities kg/m^D, so
/// kg/m^2 in 2D). h is the kernel **support radius** (W = 0 for r >= h).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Kernel support radius h (m).
    pub h: f64,
    /// Rest density rho0 (kg/m^D).
    pub rho0: f64,
    /// Speed of sound c (m/s): far below 1500 m/s in weakly compressible SPH.
    pub sound_speed: f64,
    /// Equation of state.
    #[serde(default)]
    pub eos: Eos,
    /// Pressure symmetrisation.
    #[serde(default)]
    pub pressure_form: PressureForm,
    /// Which kernel serves density, pressure and viscosity.
    pub kernel_set: KernelSetName,
    /// Viscosity model.
    #[serde(default)]
    pub viscosity: Viscosity,
    /// Gravitational acceleration g (m/s^2), acting along -y; default [`STANDARD_GRAVITY`]
    /// (9.81) in code and in scene files alike: write `gravity = 0.0` for none.
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Step-size rule.
    pub time_step: TimeStep,
    /// CFL number lambda in `dt <= lambda h/(c + v_max)`; relative to the support radius, so
    /// 0.2 here is 0.4 relative to a smoothing length of h/2.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Time integrator.
    #[serde(default)]
    pub integrator: Integrator,
    /// A fluid speed above this (m/s) counts as a blow-up; default 10 c, and for a scene
    /// `6 v_s` with the scene's own speed scale v_s (see `Scene::run_params`).
    #[serde(default)]
    pub max_speed: Option<f64>,
    /// A mean `|rho/rho0 - 1|` over the fluid above this counts as a blow-up; default
    /// [`DEFAULT_MAX_DENSITY_ERROR`], and for a scene `max(0.5, 10 (v_s/c)^2)`, ten times the
    /// density variation its speed scale v_s implies at sound speed c (see `Scene::run_params`).
    #[serde(default)]
    pub max_density_error: Option<f64>,
    /// A reflecting box around the fluid (interactive use), in addition to any wall particles.
    #[serde(default)]
    pub reflecting_box: Option<ReflectingBox>,
    /// Re-sort the particle arrays by grid cell every this many steps (0: never).
    #[serde(default = "default_reorder")]
    pub reorder_interval: usize,
    /// How fluid densities are found: `summation` (default) or `continuity` (see
    /// [`continuity`](crate::continuity)).
    #[serde(default)]
    pub density: DensityFormulation,
    /// Density diffusion, with continuity density only (default none).
    #[serde(default)]
    pub density_diffusion: Option<DensityDiffusion>,
    /// How pressure is found: `wcsph` (default: the equation of state), or the implicit
    /// `iisph` or `dfsph` (see [`crate::incompressible`]). The implicit solvers need summation
    /// density and symplectic Euler, and their step is bounded by `cfl h / v_max`, not by the
    /// sound speed (which then only scales the artificial viscosity).
    #[serde(default)]
    pub solver: PressureSolver,
    /// The implicit solvers' tolerances and iteration limits.
    #[serde(default)]
    pub pressure_solve: PressureSolve,
    /// How wall particles take their pressure from the fluid beside them: `"adami"` (the
    /// default, Adami et al. 2012's Shepard mean) or `"adami-mls"` (the same values fitted
    /// to first order); see [`WallTreatment`].
    #[serde(default)]
    pub walls: WallTreatment,
}

fn default_cfl() -> f64 {
    0.2
}

fn default_reorder() -> usize {
    20
}

fn default_gravity() -> f64 {
    STANDARD_GRAVITY
}

impl Default for Params {
    /// Water-like defaults: h = 0.04 m (2 dx at dx = 0.02 m), rho0 = 1000 kg/m^3, c = 20 m/s,
    /// the `muller` set, form A, artificial viscosity, g = 9.81 m/s^2, adaptive dt.
    fn default() -> Self {
        Self {
            h: 0.04,
            rho0: 1000.0,
            sound_speed: 20.0,
            eos: Eos::Linear,
            pressure_form: PressureForm::DensityWeighted,
            kernel_set: KernelSetName::Muller,
            viscosity: Viscosity::default(),
            gravity: STANDARD_GRAVITY,
            time_step: TimeStep::Adaptive {
                max_dt: 1e-3,
                min_dt: None,
            },
            cfl: default_cfl(),
            integrator: Integrator::SymplecticEuler,
            max_speed: None,
            max_density_error: None,
            reflecting_box: None,
            reorder_interval: default_reorder(),
            density: DensityFormulation::Summation,
            density_diffusion: None,
            solver: PressureSolver::Wcsph,
            pressure_solve: PressureSolve::default(),
            walls: WallTreatment::Adami,
        }
    }
}

/// A parameter that cannot give a valid simulation: names the field and says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A density diffusion coefficient outside [0, 1].
    #[error("density_diffusion.delta = {delta:?} must lie in [0, 1] (0.1 is the usual value)")]
    DiffusionCoefficient {
        /// The coefficient.
        delta: f64,
    },
    /// Density diffusion asked for with summation density, where it has nothing to act on.
    #[error(
        "density_diffusion needs density = \"continuity\": summation density is recomputed every step; remove density_diffusion or set density = \"continuity\""
    )]
    DiffusionWithoutContinuity,
    /// A value that must be positive and finite is not.
    #[error("{field} = {value:?} must be positive and finite")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be zero or positive is negative, NaN or infinite.
    #[error("{field} = {value:?} must be zero or positive and finite")]
    Negative {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{field} = {value:?} must be a finite number")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The self contribution m W(0) exceeds rho0 (the notes' bound).
    #[error(
        "mass m = {mass:?} gives a self contribution m W(0) = {self_density:.4e} above rho0 = {rho0:?} \
         (ratio {ratio:.3}): lower the mass below {max_mass:.4e}, or raise h from {h:?} to at \
         least {min_h:.4e} (W(0) falls as h^-D)"
    )]
    SelfContribution {
        /// The particle mass.
        mass: f64,
        /// m W(0) with the density kernel.
        self_density: f64,
        /// The rest density.
        rho0: f64,
        /// m W(0)/rho0.
        ratio: f64,
        /// The support radius.
        h: f64,
        /// The smallest support radius at which this mass satisfies the bound, rounded up in
        /// its fourth significant digit: `h ratio^(1/D)`, since every kernel's W(0) is a
        /// constant over h^D.
        min_h: f64,
        /// The largest mass that satisfies the bound at this h, `rho0 / W(0)`, rounded down in
        /// its fourth significant digit.
        max_mass: f64,
    },
    /// The reflecting box is empty or its restitution is outside [0, 1].
    #[error("reflecting_box.{field} = {value:?}: {fix}")]
    ReflectingBox {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
        /// What to change.
        fix: &'static str,
    },
    /// h is below [`MIN_SUPPORT_RATIO`] particle spacings: particles see almost no neighbours.
    #[error(
        "h = {h:?} is {ratio:.4} times the particle spacing dx = {dx:?}: use h >= 1.2 dx (2 dx is \
         usual); below 1.2 dx a particle's density is little more than its self contribution"
    )]
    SupportBelowSpacing {
        /// Support radius.
        h: f64,
        /// Particle spacing.
        dx: f64,
        /// h/dx.
        ratio: f64,
    },
    /// h is above [`MAX_SUPPORT_RATIO`] particle spacings.
    #[error(
        "h = {h:?} is {ratio:.3e} times the particle spacing dx = {dx:?}: use h <= 20 dx (1.5 to 4 dx \
         is usual); each particle would have about {neighbours:.1e} neighbours"
    )]
    SupportAboveSpacing {
        /// Support radius.
        h: f64,
        /// Particle spacing.
        dx: f64,
        /// h/dx.
        ratio: f64,
        /// Lattice neighbours within h in the scene's dimension.
        neighbours: f64,
    },
    /// h outside [`SUPPORT_RANGE`].
    #[error(
        "h = {h:?} m is outside 1e-12 m to 1e12 m, where the kernels' normalisations (up to \
         h^-9) stay within f64's range: give lengths in metres"
    )]
    SupportOutOfRange {
        /// Support radius.
        h: f64,
    },
    /// The adaptive step's lower limit is above its upper limit.
    #[error(
        "time_step.min_dt = {min_dt:?} s is above time_step.max_dt = {max_dt:?} s: lower min_dt"
    )]
    MinDtAboveMaxDt {
        /// The lower limit.
        min_dt: f64,
        /// The upper limit.
        max_dt: f64,
    },
    /// An implicit solver asked for with a setting it does not support.
    #[error("solver = \"{solver}\" {problem}")]
    ImplicitSolver {
        /// The solver.
        solver: PressureSolver,
        /// What is wrong and what to change.
        problem: &'static str,
    },
    /// A fixed dt above the stable bound, not explicitly allowed.
    #[error(
        "time_step.dt = {dt:?} s exceeds the stable bound {bound:.3e} s ({limit}): lower dt, or set \
         time_step.allow_unstable = true to run past it"
    )]
    TimeStepTooLarge {
        /// The requested step.
        dt: f64,
        /// The smallest bound.
        bound: f64,
        /// Which bound it is.
        limit: &'static str,
    },
}

/// The three time-step limits of explicit WCSPH.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBounds {
    /// CFL: `lambda h / (c + v_max)`.
    pub cfl: f64,
    /// Viscous: `0.125 h^2 / nu` (infinite without viscosity).
    pub viscous: f64,
    /// Force: `0.25 sqrt(h / a_max)` (infinite at zero acceleration).
    pub force: f64,
}

/// Which of the [`StepBounds`] it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundKind {
    /// `lambda h / (c + v_max)`.
    Cfl,
    /// `0.125 h^2 / nu`.
    Viscous,
    /// `0.25 sqrt(h / a_max)`.
    Force,
}

impl BoundKind {
    /// The bound's formula, for messages.
    pub const fn formula(self) -> &'static str {
        match self {
            BoundKind::Cfl => "CFL lambda h/(c + v_max)",
            BoundKind::Viscous => "viscous 0.125 h^2/nu",
            BoundKind::Force => "force 0.25 sqrt(h/a_max)",
        }
    }
}

impl StepBounds {
    /// The smallest bound and which it is (a NaN bound counts as the smallest).
    pub fn smallest(&self) -> (f64, BoundKind) {
        [
            (self.cfl, BoundKind::Cfl),
            (self.viscous, BoundKind::Viscous),
            (self.force, BoundKind::Force),
        ]
        .into_iter()
        .min_by(|a, b| match (a.0.is_nan(), b.0.is_nan()) {
            (true, false) => std::cmp::Ordering::Less,
            (false, true) => std::cmp::Ordering::Greater,
            _ => a.0.total_cmp(&b.0),
        })
        .unwrap_or((f64::INFINITY, BoundKind::Cfl))
    }

    /// The smallest bound and its formula.
    pub fn limit(&self) -> (f64, &'static str) {
        let (bound, kind) = self.smallest();
        (bound, kind.formula())
    }
}

impl Params {
    /// The time-step bounds for the current maximum fluid speed and acceleration.
    pub fn step_bounds(&self, dim: usize, v_max: f64, a_max: f64) -> StepBounds {
        let nu = self
            .viscosity
            .kinematic(self.rho0, self.sound_speed, self.h, dim);
        StepBounds {
            cfl: self.cfl * self.h / (self.signal_speed() + v_max),
            viscous: if nu > 0.0 {
                0.125 * self.h * self.h / nu
            } else {
                f64::INFINITY
            },
            force: if a_max > 0.0 && !self.solver.is_implicit() {
                0.25 * (self.h / a_max).sqrt()
            } else {
                f64::INFINITY
            },
        }
    }

    /// The speed the CFL bound adds to the flow's: the sound speed c for WCSPH, 0 for an
    /// implicit solver (whose pressure is not carried by sound waves).
    pub fn signal_speed(&self) -> f64 {
        if self.solver.is_implicit() {
            0.0
        } else {
            self.sound_speed
        }
    }

    /// The speed above which a run is stopped as blown up.
    pub fn speed_limit(&self) -> f64 {
        self.max_speed.unwrap_or(10.0 * self.sound_speed)
    }

    /// The mean `|rho/rho0 - 1|` above which a run is stopped as blown up.
    pub fn density_error_limit(&self) -> f64 {
        self.max_density_error.unwrap_or(DEFAULT_MAX_DENSITY_ERROR)
    }

    /// The CFL bound at rest, `lambda h / c` (s): the acoustic time-step scale.
    pub fn rest_step(&self) -> f64 {
        self.cfl * self.h / self.sound_speed
    }

    /// The smallest step an adaptive run may take (s) in `dim` dimensions: `time_step.min_dt`,
    /// or [`MIN_DT_FRACTION`] of the smallest bound at rest under gravity (the CFL bound at
    /// rest `lambda h / c`, the viscous bound, the force bound `0.25 sqrt(h/g)`); zero for a
    /// fixed step.
    pub fn min_dt(&self, dim: usize) -> f64 {
        match self.time_step {
            TimeStep::Fixed { .. } => 0.0,
            TimeStep::Adaptive { min_dt, max_dt } => min_dt.unwrap_or_else(|| {
                let (at_rest, _) = self.step_bounds(dim, 0.0, self.gravity.abs()).limit();
                // An implicit solver's bounds at rest are infinite without viscosity.
                let at_rest = if self.solver.is_implicit() {
                    at_rest.min(max_dt)
                } else {
                    at_rest
                };
                MIN_DT_FRACTION * at_rest
            }),
        }
    }

    /// The step a run starts with (s), before any force is known: the smallest of the bounds
    /// for speed `v_max` and acceleration `a_max` (gravity, for a scene at rest) and of the
    /// requested step (a fixed dt, or `max_dt`).
    pub fn initial_step(&self, dim: usize, v_max: f64, a_max: f64) -> f64 {
        let (bound, _) = self.step_bounds(dim, v_max, a_max).limit();
        match self.time_step {
            TimeStep::Fixed { dt, .. } => dt,
            TimeStep::Adaptive { max_dt, .. } => bound.min(max_dt),
        }
    }

    /// Checks every field for a `dim`-dimensional simulation (h, rho0, c, viscosity and step
    /// values positive and finite; gravity finite; a reflecting box with min < max and
    /// restitution in [0, 1]; a fixed dt within the CFL and viscous bounds at rest).
    pub fn validate(&self, dim: usize) -> Result<(), ParamError> {
        positive("h", self.h)?;
        if !(SUPPORT_RANGE.0..=SUPPORT_RANGE.1).contains(&self.h) {
            return Err(ParamError::SupportOutOfRange { h: self.h });
        }
        positive("rho0", self.rho0)?;
        positive("sound_speed", self.sound_speed)?;
        positive("cfl", self.cfl)?;
        finite("gravity", self.gravity)?;
        if let Some(v) = self.max_speed {
            positive("max_speed", v)?;
        }
        if let Some(e) = self.max_density_error {
            positive("max_density_error", e)?;
        }
        if let Some(diffusion) = self.density_diffusion {
            diffusion.validate(self.density)?;
        }
        match self.eos {
            Eos::Tait { gamma } => positive("eos.gamma", gamma)?,
            Eos::Linear | Eos::LinearClamped => {}
        }
        match self.viscosity {
            Viscosity::None => {}
            Viscosity::Muller { mu } => non_negative("viscosity.mu", mu)?,
            Viscosity::Artificial { alpha, beta } => {
                non_negative("viscosity.alpha", alpha)?;
                non_negative("viscosity.beta", beta)?;
            }
        }
        match self.time_step {
            TimeStep::Fixed { dt, allow_unstable } => {
                positive("time_step.dt", dt)?;
                // At rest (v_max = 0) with the viscous bound; the force bound needs a state.
                let (bound, limit) = StepBounds {
                    force: f64::INFINITY,
                    ..self.step_bounds(dim, 0.0, 0.0)
                }
                .limit();
                if dt > bound && !allow_unstable {
                    return Err(ParamError::TimeStepTooLarge { dt, bound, limit });
                }
            }
            TimeStep::Adaptive { max_dt, min_dt } => {
                positive("time_step.max_dt", max_dt)?;
                if let Some(min_dt) = min_dt {
                    positive("time_step.min_dt", min_dt)?;
                    if min_dt > max_dt {
                        return Err(ParamError::MinDtAboveMaxDt { min_dt, max_dt });
                    }
                }
            }
        }
        if let Some(b) = &self.reflecting_box {
            b.validate(dim)?;
        }
        self.validate_solver()
    }

    /// The implicit solvers' requirements and settings.
    fn validate_solver(&self) -> Result<(), ParamError> {
        let solver = self.solver;
        if !solver.is_implicit() {
            return Ok(());
        }
        let problem = |problem| Err(ParamError::ImplicitSolver { solver, problem });
        if self.density != DensityFormulation::Summation {
            return problem(
                "needs density = \"summation\": its pressure solve predicts the summed density; \
                 remove density = \"continuity\" or use solver = \"wcsph\"",
            );
        }
        if self.integrator != Integrator::SymplecticEuler {
            return problem(
                "integrates with its own symplectic Euler step (kick, solve, drift): remove \
                 integrator = \"leapfrog\" or use solver = \"wcsph\"",
            );
        }
        let s = &self.pressure_solve;
        positive("pressure_solve.density_tolerance", s.density_tolerance)?;
        positive(
            "pressure_solve.divergence_tolerance",
            s.divergence_tolerance,
        )?;
        if s.max_iterations == 0 {
            return problem("needs pressure_solve.max_iterations >= 1 (100 is usual)");
        }
        if s.max_iterations > MAX_SOLVE_ITERATIONS
            || s.max_divergence_iterations > MAX_SOLVE_ITERATIONS
        {
            return problem(
                "allows at most 10000 iterations per solve (pressure_solve.max_iterations and \
                 max_divergence_iterations; 100 is usual): a solve that has not converged by \
                 then will not, so lower the cap or loosen the tolerance",
            );
        }
        if s.min_iterations > s.max_iterations {
            return problem(
                "needs pressure_solve.min_iterations <= max_iterations (the minimum would be \
                 cut to the maximum): lower min_iterations or raise max_iterations",
            );
        }
        if !(s.relaxation > 0.0 && s.relaxation <= 1.0) {
            return problem("needs pressure_solve.relaxation in (0, 1] (0.5 is usual)");
        }
        Ok(())
    }

    /// Checks the notes' bound on the self contribution, `m W(0) <= rho0`, with the density
    /// kernel (poly6 for `poly6-only` and `muller`).
    pub fn check_self_contribution<V: Vector>(&self, mass: f64) -> Result<(), ParamError> {
        positive("mass", mass)?;
        let self_density = mass * self.density_kernel_at_zero::<V>();
        if self_density > self.rho0 {
            let ratio = self_density / self.rho0;
            return Err(ParamError::SelfContribution {
                mass,
                self_density,
                rho0: self.rho0,
                ratio,
                h: self.h,
                min_h: round_significant(self.h * ratio.powf(1.0 / V::DIM as f64), f64::ceil),
                max_mass: round_significant(mass / ratio, f64::floor),
            });
        }
        Ok(())
    }

    /// W(0) of the density kernel (poly6 for `poly6-only` and `muller`) at support radius h:
    /// `m W(0)` is a particle's own contribution to its summed density.
    pub fn density_kernel_at_zero<V: Vector>(&self) -> f64 {
        self.kernel_set.visit::<V, _>(self.h, DensityAtZero)
    }

    /// The lattice mass of these h, rho0 and kernel set at spacing `dx` ([`lattice_mass`] with
    /// the density kernel).
    pub fn lattice_mass<V: Vector>(&self, dx: f64) -> f64 {
        self.kernel_set.visit::<V, _>(
            self.h,
            LatticeMass {
                rho0: self.rho0,
                dx,
            },
        )
    }

    /// Checks h against the particle spacing dx in a `dim`-dimensional scene:
    /// [`MIN_SUPPORT_RATIO`] `<= h/dx <=` [`MAX_SUPPORT_RATIO`].
    pub fn check_spacing(&self, dx: f64, dim: usize) -> Result<(), ParamError> {
        positive("spacing", dx)?;
        let (h, ratio) = (self.h, self.h / dx);
        if ratio < MIN_SUPPORT_RATIO {
            return Err(ParamError::SupportBelowSpacing { h, dx, ratio });
        }
        if ratio > MAX_SUPPORT_RATIO {
            let neighbours = lattice_neighbours(ratio, dim);
            return Err(ParamError::SupportAboveSpacing {
                h,
                dx,
                ratio,
                neighbours,
            });
        }
        Ok(())
    }
}

/// About how many lattice neighbours a particle has within h = `ratio` dx: the volume of the
/// support over a lattice cell, `pi ratio^2` in 2D and `(4/3) pi ratio^3` in 3D.
pub fn lattice_neighbours(ratio: f64, dim: usize) -> f64 {
    use std::f64::consts::PI;
    match dim {
        2 => PI * ratio * ratio,
        _ => 4.0 / 3.0 * PI * ratio.powi(3),
    }
}

/// `value` rounded in its fourth significant digit by `round` (`f64::ceil` up, `f64::floor`
/// down), so that a suggested value printed with four digits still satisfies the bound; a
/// value that is zero, not finite, or so small or large that the rounding would leave f64's
/// range is returned as it is.
fn round_significant(value: f64, round: fn(f64) -> f64) -> f64 {
    if !(value.is_finite() && value != 0.0) {
        return value;
    }
    // A finite non-zero f64 has a decimal exponent within -324..=308.
    let unit = 10f64.powi(value.abs().log10().floor() as i32 - 3);
    let rounded = round(value / unit) * unit;
    if rounded.is_finite() && rounded != 0.0 {
        rounded
    } else {
        value
    }
}

/// The lattice mass of a kernel set's density kernel.
struct LatticeMass {
    rho0: f64,
    dx: f64,
}

impl<V: Vector> sph_kernels::KernelSetVisitor<V> for LatticeMass {
    type Output = f64;
    fn visit<S: sph_kernels::KernelSet<V>>(self, set: S) -> f64 {
        lattice_mass(&set.density(), self.rho0, self.dx)
    }
}

/// W(0) of a kernel set's density kernel.
struct DensityAtZero;

impl<V: Vector> sph_kernels::KernelSetVisitor<V> for DensityAtZero {
    type Output = f64;
    fn visit<S: sph_kernels::KernelSet<V>>(self, set: S) -> f64 {
        set.density().w(0.0)
    }
}

/// The lattice mass: the particle mass that gives an interior particle of an ideal lattice
/// of spacing dx exactly rho0 with density kernel `k`, `m = rho0 / sum_j W(r_ij)` (the sum
/// over the lattice including self). It differs from `rho0 dx^D` by the kernel's lattice sum
/// (see the kernel check: up to 27 % for spiky at h = 2 dx).
pub fn lattice_mass<V: Vector, K: Kernel<V>>(k: &K, rho0: f64, dx: f64) -> f64 {
    let reach = (k.support() / dx).ceil() as usize;
    let mut sum = 0.0;
    for_each_point_around_origin::<V>(reach, dx, |x| sum += k.w(x.length()));
    rho0 / sum
}

fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::NotPositive { field, value })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::Negative { field, value })
    }
}

fn finite(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::NotFinite { field, value })
    }
}

#[cfg(test)]
mod tests {
    use super::round_significant;

    #[test]
    fn rounding_in_the_fourth_digit_goes_the_asked_way_and_leaves_the_extremes_alone() {
        // Up and down in the fourth digit, to the round-off of the product by the unit.
        let up = round_significant(0.040000002, f64::ceil);
        assert!(up > 0.040000002 && (up - 0.04001).abs() < 1e-17, "{up:e}");
        let down = round_significant(1.2566370626, f64::floor);
        assert!(
            down < 1.2566370626 && (down - 1.256).abs() < 1e-15,
            "{down:e}"
        );
        // Found by the scene fuzz test: a self contribution of zero, infinity or a subnormal
        // once overflowed the exponent; they come back unchanged.
        for value in [0.0, f64::INFINITY, f64::NAN, 5e-324, f64::MAX] {
            let rounded = round_significant(value, f64::ceil);
            assert!(
                rounded == value || (rounded.is_nan() && value.is_nan()),
                "{value:e}"
            );
        }
    }
}
