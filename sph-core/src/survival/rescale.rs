//! Rescaling a scene to another volume of water.
//!
//! A volume ratio `V' / V` scales every length by `s = (V' / V)^(1/3)` (in 2D too: a 2D scene
//! stands for a slice of a 3D volume whose depth scales with its other sides). Two modes:
//!
//! - [`RescaleMode::KeepCount`], **Froude scaling**: the scene is the same dimensionless
//!   problem at another size. Lengths (spacing and h included) scale by s; times and
//!   velocities by `sqrt(s)` (the Froude number `v / sqrt(g L)` is kept at the same g), so
//!   the sound speed by `sqrt(s)` (the Mach number `v / c`, hence the density variation
//!   `(v/c)^2`, is kept), a given mass by `s^D` (the lattice mass follows by itself), Müller's
//!   viscosity mu by `s^(3/2)` (the Reynolds number `v L / nu` is kept; the artificial
//!   viscosity's alpha and beta are dimensionless and its `nu ~ alpha c h` follows by itself),
//!   a relaxation's time by `sqrt(s)` and its rate by `1/sqrt(s)`. The particle count is the
//!   same, and every dimensionless result of the run should be too, up to round-off and
//!   chaos. (Real water does not scale its viscosity: a Froude-scaled run with water's mu is
//!   not this scene.)
//! - [`RescaleMode::KeepSpacing`]: the same particles (spacing, h, mass) fill a larger or
//!   smaller volume, so the count scales by `s^D`; the sound speed is re-derived to keep the
//!   density variation (`c sqrt(s)`), and the time steps to keep their ratio to the CFL bound
//!   `lambda h / c` (`dt / sqrt(s)`); times of the flow scale by `sqrt(s)` as before. The
//!   resolution `H / dx` changes by s, so results agree only as far as they are converged.
//!
//! The rescaled scene is validated: a rescaling that breaks a bound (more particles or steps
//! than the scene's limits, a fluid thinner than a spacing) is refused with the reason.
//!
//! ```
//! use sph_core::Scene;
//! use sph_core::survival::rescale::{RescaleMode, rescale};
//! let scene = Scene::from_file("../data/scenes/column_2d.toml".as_ref())?;
//! // 8 times the volume: every length twice, times and speeds sqrt(2) times.
//! let big = rescale(&scene, 8.0, RescaleMode::KeepCount)?;
//! assert!((big.length_scale - 2.0).abs() < 1e-12);
//! assert!((big.scene.spacing - 2.0 * scene.spacing).abs() < 1e-15);
//! assert!((big.scene.params.sound_speed - 2f64.sqrt() * scene.params.sound_speed).abs() < 1e-12);
//! assert_eq!(big.scene.estimate().fluid_particles, scene.estimate().fluid_particles);
//! let finer = rescale(&scene, 8.0, RescaleMode::KeepSpacing)?;
//! assert_eq!(finer.scene.estimate().fluid_particles, 4.0 * scene.estimate().fluid_particles);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::geometry::Geometry;
use crate::survival::sound_speed::{density_variation, free_fall_speed};
use crate::{Mass, Scene, SceneError, StepBounds, TimeStep, Viscosity};

/// What a rescaling keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RescaleMode {
    /// Froude scaling: the particle count is kept.
    KeepCount,
    /// The spacing is kept: more (or fewer) particles.
    KeepSpacing,
}

impl RescaleMode {
    /// Both modes, in report order.
    pub const ALL: [RescaleMode; 2] = [RescaleMode::KeepCount, RescaleMode::KeepSpacing];

    /// The mode's name in reports.
    pub const fn as_str(self) -> &'static str {
        match self {
            RescaleMode::KeepCount => "count-kept",
            RescaleMode::KeepSpacing => "spacing-kept",
        }
    }
}

/// A rescaled scene with its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Rescaled {
    /// The scene.
    pub scene: Scene,
    /// The length scale s.
    pub length_scale: f64,
    /// Its time-step bounds at rest under gravity.
    pub bounds: StepBounds,
    /// `(v_max / c)^2` with `v_max = sqrt(2 g H)` plus the initial speed.
    pub density_variation: f64,
}

/// Why a rescaling is refused.
#[derive(Debug, thiserror::Error)]
pub enum RescaleError {
    /// The volume ratio is not positive and finite.
    #[error("volume ratio {0:?} must be positive and finite (the new volume over the old)")]
    Ratio(f64),
    /// The rescaled scene is invalid.
    #[error("the rescaled scene is invalid: {0}")]
    Invalid(#[from] SceneError),
}

/// `scene` rescaled to `volume_ratio` times its volume of water in `mode` (see the module
/// documentation).
pub fn rescale(
    scene: &Scene,
    volume_ratio: f64,
    mode: RescaleMode,
) -> Result<Rescaled, RescaleError> {
    if !(volume_ratio.is_finite() && volume_ratio > 0.0) {
        return Err(RescaleError::Ratio(volume_ratio));
    }
    let s = volume_ratio.cbrt();
    let t = s.sqrt();
    let mut out = scene.clone();
    scale_geometry(&mut out.geometry, s, t);
    for probe in &mut out.probes {
        probe.position.iter_mut().for_each(|x| *x *= s);
    }
    if let Some(b) = &mut out.params.reflecting_box {
        b.min.iter_mut().chain(&mut b.max).for_each(|x| *x *= s);
    }
    out.end_time *= t;
    out.probe_interval = out.probe_interval.map(|i| i * t);
    if let Some(relax) = &mut out.relax {
        relax.time = relax.time.map(|time| time * t);
        relax.damping = relax.damping.map(|rate| rate / t);
    }
    let p = &mut out.params;
    p.sound_speed *= t;
    p.max_speed = p.max_speed.map(|v| v * t);
    if let Viscosity::Muller { mu } = &mut p.viscosity {
        *mu *= s * t;
    }
    match mode {
        RescaleMode::KeepCount => {
            out.spacing *= s;
            p.h *= s;
            if let Mass::Value(m) = &mut out.mass {
                *m *= s.powi(scene.dim as i32);
            }
            scale_steps(&mut p.time_step, t);
        }
        RescaleMode::KeepSpacing => scale_steps(&mut p.time_step, 1.0 / t),
    }
    out.validate()?;
    let v_max = free_fall_speed(out.params.gravity, out.geometry.fluid_height())
        + out.geometry.initial_speed(out.dim);
    Ok(Rescaled {
        bounds: out
            .params
            .step_bounds(out.dim, 0.0, out.params.gravity.abs()),
        density_variation: density_variation(out.params.sound_speed, v_max),
        length_scale: s,
        scene: out,
    })
}

/// Lengths of `geometry` by `s`, its velocities by `t` and its spin by `1/t`.
fn scale_geometry(geometry: &mut Geometry, s: f64, t: f64) {
    match geometry {
        Geometry::Column(c) => {
            c.width.iter_mut().for_each(|w| *w *= s);
            c.height *= s;
            c.tank_height = c.tank_height.map(|h| h * s);
        }
        Geometry::DamBreak(d) => d.fluid.iter_mut().chain(&mut d.tank).for_each(|x| *x *= s),
        Geometry::Blob(b) => {
            b.radius *= s;
            b.spin /= t;
            b.random_velocity *= t;
        }
    }
}

/// Every step size of `rule` by `factor`.
fn scale_steps(rule: &mut TimeStep, factor: f64) {
    match rule {
        TimeStep::Fixed { dt, .. } => *dt *= factor,
        TimeStep::Adaptive { max_dt, min_dt } => {
            *max_dt *= factor;
            *min_dt = min_dt.map(|m| m * factor);
        }
    }
}
