//! Simulation parameters, their validation, and the time-step bounds.

use crate::lattice::for_each_point_around_origin;
use crate::{Eos, PressureForm, ReflectingBox, Viscosity};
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
    /// dt = the smallest bound each step, capped at `max_dt` (s).
    Adaptive {
        /// Upper limit on dt (s).
        max_dt: f64,
    },
}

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
    /// Gravitational acceleration g (m/s^2), acting along -y.
    #[serde(default)]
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
    /// A fluid speed above this (m/s) counts as a blow-up; default 10 c.
    #[serde(default)]
    pub max_speed: Option<f64>,
    /// A reflecting box around the fluid (interactive use), in addition to any wall particles.
    #[serde(default)]
    pub reflecting_box: Option<ReflectingBox>,
    /// Re-sort the particle arrays by grid cell every this many steps (0: never).
    #[serde(default = "default_reorder")]
    pub reorder_interval: usize,
}

fn default_cfl() -> f64 {
    0.2
}

fn default_reorder() -> usize {
    20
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
            gravity: 9.81,
            time_step: TimeStep::Adaptive { max_dt: 1e-3 },
            cfl: default_cfl(),
            integrator: Integrator::SymplecticEuler,
            max_speed: None,
            reflecting_box: None,
            reorder_interval: default_reorder(),
        }
    }
}

/// A parameter that cannot give a valid simulation: names the field and says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A value that must be positive and finite is not.
    #[error("{field} = {value} must be positive and finite")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be zero or positive is negative, NaN or infinite.
    #[error("{field} = {value} must be zero or positive and finite")]
    Negative {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{field} = {value} must be a finite number")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The self contribution m W(0) exceeds rho0 (the notes' bound).
    #[error(
        "mass m = {mass} gives a self contribution m W(0) = {self_density:.4} above rho0 = {rho0} \
         (ratio {ratio:.3}): lower the mass or raise h (h/dx)"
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
    },
    /// The reflecting box is empty or its restitution is outside [0, 1].
    #[error("reflecting_box.{field} = {value}: {fix}")]
    ReflectingBox {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
        /// What to change.
        fix: &'static str,
    },
    /// h is smaller than the particle spacing: particles would have no neighbours.
    #[error(
        "h = {h} is not larger than the particle spacing dx = {dx}: use h >= 1.2 dx (2 dx is usual)"
    )]
    SupportBelowSpacing {
        /// Support radius.
        h: f64,
        /// Particle spacing.
        dx: f64,
    },
    /// A fixed dt above the stable bound, not explicitly allowed.
    #[error(
        "time_step.dt = {dt} s exceeds the stable bound {bound:.3e} s ({limit}): lower dt, or set \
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

impl StepBounds {
    /// The smallest bound and its name.
    pub fn limit(&self) -> (f64, &'static str) {
        [
            (self.cfl, "CFL lambda h/(c + v_max)"),
            (self.viscous, "viscous 0.125 h^2/nu"),
            (self.force, "force 0.25 sqrt(h/a_max)"),
        ]
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::INFINITY, "none"))
    }
}

impl Params {
    /// The time-step bounds for the current maximum fluid speed and acceleration.
    pub fn step_bounds(&self, dim: usize, v_max: f64, a_max: f64) -> StepBounds {
        let nu = self
            .viscosity
            .kinematic(self.rho0, self.sound_speed, self.h, dim);
        StepBounds {
            cfl: self.cfl * self.h / (self.sound_speed + v_max),
            viscous: if nu > 0.0 {
                0.125 * self.h * self.h / nu
            } else {
                f64::INFINITY
            },
            force: if a_max > 0.0 {
                0.25 * (self.h / a_max).sqrt()
            } else {
                f64::INFINITY
            },
        }
    }

    /// The speed above which a run is stopped as blown up.
    pub fn speed_limit(&self) -> f64 {
        self.max_speed.unwrap_or(10.0 * self.sound_speed)
    }

    /// Checks every field for a `dim`-dimensional simulation (h, rho0, c, viscosity and step
    /// values positive and finite; gravity finite; a reflecting box with min < max and
    /// restitution in [0, 1]; a fixed dt within the CFL and viscous bounds at rest).
    pub fn validate(&self, dim: usize) -> Result<(), ParamError> {
        positive("h", self.h)?;
        positive("rho0", self.rho0)?;
        positive("sound_speed", self.sound_speed)?;
        positive("cfl", self.cfl)?;
        finite("gravity", self.gravity)?;
        if let Some(v) = self.max_speed {
            positive("max_speed", v)?;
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
            TimeStep::Adaptive { max_dt } => positive("time_step.max_dt", max_dt)?,
        }
        if let Some(b) = &self.reflecting_box {
            b.validate(dim)?;
        }
        Ok(())
    }

    /// Checks the notes' bound on the self contribution, `m W(0) <= rho0`, with the density
    /// kernel (poly6 for `poly6-only` and `muller`).
    pub fn check_self_contribution<V: Vector>(&self, mass: f64) -> Result<(), ParamError> {
        positive("mass", mass)?;
        let w0 = self.kernel_set.visit::<V, _>(self.h, DensityAtZero);
        let self_density = mass * w0;
        if self_density > self.rho0 {
            return Err(ParamError::SelfContribution {
                mass,
                self_density,
                rho0: self.rho0,
                ratio: self_density / self.rho0,
            });
        }
        Ok(())
    }

    /// Checks that h exceeds the particle spacing dx.
    pub fn check_spacing(&self, dx: f64) -> Result<(), ParamError> {
        positive("spacing", dx)?;
        if self.h <= dx {
            return Err(ParamError::SupportBelowSpacing { h: self.h, dx });
        }
        Ok(())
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
