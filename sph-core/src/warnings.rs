//! Scenes that run but are known to give wrong water: a warning for each, printed before the
//! run and written to its summary, never an error (the user may be studying exactly that).
//!
//! - **Sound speed.** Weakly compressible SPH lets the density vary by about `(u/c)^2` for a
//!   flow of speed u at sound speed c (Monaghan 1994, "Simulating free surface flows with
//!   SPH", J. Comput. Phys. 110, section 3: `delta rho / rho ~ (v/c)^2`). The usual rule,
//!   `c >= 10 u_max`, keeps it near 1 %. The flow speed scale of a scene is its fall speed
//!   `u = sqrt(2 g H) + v0` (H the fluid's height, v0 its largest initial speed), the one
//!   [`Scene::run_params`] uses for its blow-up limits. Below `10 u` the warning says the
//!   variation implied; below `u` itself the flow is supersonic, a stronger warning. Only
//!   for WCSPH: the implicit solvers do not take their pressure from c.
//! - **Truncated fluid.** The fluid is a whole number of lattice cells along each axis,
//!   `floor(size / dx)`: a size that is not a multiple of dx loses up to one dx. More than
//!   `dx / 2` lost is reported with the size asked for and the size built.
//! - **Few particles.** Fewer than [`MIN_PARTICLES_ACROSS`] particles across the fluid on an
//!   axis: a kernel support of h = 2 dx then spans a fifth of it or more, and nothing of the
//!   fluid's interior is resolved.
//! - **Frames.** More frames asked for than the run's estimated steps: a frame is written at
//!   most once per step.

use crate::{Geometry, PressureSolver, Scene};

/// The fewest particles across the fluid on any axis before [`SceneWarning::FewParticles`].
pub const MIN_PARTICLES_ACROSS: f64 = 10.0;

/// The factor of the usual rule `c >= 10 u`.
const SOUND_SPEED_FACTOR: f64 = 10.0;

/// A scene that runs but is known to be wrong.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneWarning {
    /// `c < 10 u`: the density will vary by more than about 1 %.
    LowSoundSpeed {
        /// The scene's sound speed (m/s).
        sound_speed: f64,
        /// The flow speed scale `sqrt(2 g H) + v0` (m/s).
        flow_speed: f64,
    },
    /// `c < u`: supersonic flow.
    SupersonicFlow {
        /// The scene's sound speed (m/s).
        sound_speed: f64,
        /// The flow speed scale (m/s).
        flow_speed: f64,
    },
    /// The fluid's lattice lost more than dx/2 of a size.
    TruncatedFluid {
        /// The axis (0 = x).
        axis: usize,
        /// The size asked for (m).
        asked: f64,
        /// The size built, particles times dx (m).
        built: f64,
    },
    /// Fewer than [`MIN_PARTICLES_ACROSS`] particles across the fluid.
    FewParticles {
        /// The axis (0 = x).
        axis: usize,
        /// Particles across it.
        count: f64,
    },
    /// More frames than estimated steps.
    FramesAboveSteps {
        /// Frames asked for.
        frames: usize,
        /// The estimated steps.
        steps: f64,
    },
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl std::fmt::Display for SceneWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::LowSoundSpeed {
                sound_speed,
                flow_speed,
            } => write!(
                f,
                "sound_speed = {sound_speed} m/s is below 10 times the flow speed sqrt(2 g H) = \
                 {flow_speed:.3} m/s: the density will vary by about (u/c)^2 = {:.1} % (the usual \
                 rule c >= 10 u keeps it near 1 %; raise sound_speed to {:.3} m/s)",
                100.0 * (flow_speed / sound_speed).powi(2),
                SOUND_SPEED_FACTOR * flow_speed
            ),
            Self::SupersonicFlow {
                sound_speed,
                flow_speed,
            } => write!(
                f,
                "sound_speed = {sound_speed} m/s is below the flow speed sqrt(2 g H) = \
                 {flow_speed:.3} m/s itself: the flow is supersonic, and the density will vary by \
                 about (u/c)^2 = {:.0} % (raise sound_speed to {:.3} m/s, 10 times the flow speed)",
                100.0 * (flow_speed / sound_speed).powi(2),
                SOUND_SPEED_FACTOR * flow_speed
            ),
            Self::TruncatedFluid { axis, asked, built } => write!(
                f,
                "the fluid is {asked} m along {} but its lattice holds only {built:.6} m (a whole \
                 number of spacings): choose a size that is a multiple of spacing, or a spacing \
                 that divides it",
                AXES[axis]
            ),
            Self::FewParticles { axis, count } => write!(
                f,
                "only {count} particles across the fluid along {}: with fewer than \
                 {MIN_PARTICLES_ACROSS} nothing of its interior is resolved (use a smaller \
                 spacing)",
                AXES[axis]
            ),
            Self::FramesAboveSteps { frames, steps } => write!(
                f,
                "{frames} frames asked for, more than the run's about {steps:.0} steps: a frame is \
                 written at most once per step"
            ),
        }
    }
}

impl Scene {
    /// What is known to be wrong with this (valid) scene; see the [module documentation].
    ///
    /// [module documentation]: crate::warnings
    ///
    /// ```
    /// use sph_core::{Scene, warnings::SceneWarning};
    /// let text = |c: f64| format!(r#"
    ///     dim = 2
    ///     spacing = 0.02
    ///     end_time = 0.1
    ///     [geometry]
    ///     kind = "column"
    ///     width = [0.4]
    ///     height = 0.6
    ///     [params]
    ///     h = 0.04
    ///     rho0 = 1000.0
    ///     sound_speed = {c}
    ///     kernel_set = "wendland-c2"
    ///     gravity = 9.81
    ///     time_step = {{ kind = "adaptive", max_dt = 1e-3 }}
    /// "#);
    /// // sqrt(2 g H) = 3.43 m/s: c = 3 is supersonic, c = 35 follows the rule.
    /// let slow = Scene::from_toml_str(&text(3.0))?;
    /// assert!(matches!(slow.warnings()[..], [SceneWarning::SupersonicFlow { .. }]));
    /// assert!(Scene::from_toml_str(&text(35.0))?.warnings().is_empty());
    /// # Ok::<(), sph_core::SceneError>(())
    /// ```
    pub fn warnings(&self) -> Vec<SceneWarning> {
        let mut warnings = Vec::new();
        let flow_speed = (2.0 * self.params.gravity.abs() * self.geometry.fluid_height()).sqrt()
            + self.geometry.initial_speed(self.dim);
        let sound_speed = self.params.sound_speed;
        if self.params.solver == PressureSolver::Wcsph && flow_speed > 0.0 {
            if sound_speed < flow_speed {
                warnings.push(SceneWarning::SupersonicFlow {
                    sound_speed,
                    flow_speed,
                });
            } else if sound_speed < SOUND_SPEED_FACTOR * flow_speed {
                warnings.push(SceneWarning::LowSoundSpeed {
                    sound_speed,
                    flow_speed,
                });
            }
        }
        let counts = self.geometry.fluid_counts(self.dim, self.spacing);
        let block = !matches!(self.geometry, Geometry::Blob(_));
        for (axis, (&asked, &count)) in self
            .geometry
            .fluid_size(self.dim)
            .iter()
            .zip(&counts)
            .enumerate()
        {
            let built = count * self.spacing;
            if block && asked - built > 0.5 * self.spacing {
                warnings.push(SceneWarning::TruncatedFluid { axis, asked, built });
            }
        }
        if let Some((axis, &count)) = counts
            .iter()
            .enumerate()
            .find(|&(_, &n)| n < MIN_PARTICLES_ACROSS)
        {
            warnings.push(SceneWarning::FewParticles { axis, count });
        }
        let steps = self.estimate().steps;
        if self.frames as f64 > steps {
            warnings.push(SceneWarning::FramesAboveSteps {
                frames: self.frames,
                steps,
            });
        }
        warnings
    }
}
