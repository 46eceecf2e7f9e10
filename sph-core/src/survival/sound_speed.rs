//! Sound-speed and time-step advice.
//!
//! Weakly compressible SPH lets the density vary by about `eta = (v_max / c)^2`: the
//! Bernoulli pressure `rho v^2 / 2` of a flow at speed v needs a density change
//! `rho v^2 / (2 c^2)` with the linear EOS, and the usual rule (Monaghan 1994, "Simulating free
//! surface flows with SPH", J. Comput. Phys. 110) keeps `c >= 10 v_max` for `eta <= 1 %`:
//! `c = v_max / sqrt(eta)`. For water released from height H the speed scale is the free-fall
//! speed `v_max = sqrt(2 g H)`. The time-step bounds are those of [`Params::step_bounds`]:
//! CFL `lambda h / (c + v_max)`, viscous `0.125 h^2 / nu`, force `0.25 sqrt(h / a_max)`.
//!
//! ```
//! use sph_core::survival::sound_speed::{density_variation, free_fall_speed, sound_speed_for};
//! let v = free_fall_speed(9.81, 0.8); // the example dam break's column
//! let c = sound_speed_for(v, 0.01);
//! assert!((c - 10.0 * v).abs() < 1e-12);
//! assert!((density_variation(c, v) - 0.01).abs() < 1e-15);
//! // The notes' 1 m/s lets that column's density vary by (3.96 / 1)^2, about 16 times rho0.
//! assert!(density_variation(1.0, v) > 15.0);
//! ```

use crate::{BoundKind, Params, StepBounds};

/// The free-fall speed from height `height` (m) under `gravity` (m/s^2), `sqrt(2 g H)` (m/s).
pub fn free_fall_speed(gravity: f64, height: f64) -> f64 {
    (2.0 * gravity.abs() * height).sqrt()
}

/// The sound speed for a relative density variation `eta` at speed `v_max`: `v_max /
/// sqrt(eta)` (m/s).
pub fn sound_speed_for(v_max: f64, eta: f64) -> f64 {
    v_max / eta.sqrt()
}

/// The relative density variation that a sound speed implies at speed `v_max`:
/// `(v_max / c)^2`.
pub fn density_variation(sound_speed: f64, v_max: f64) -> f64 {
    (v_max / sound_speed).powi(2)
}

/// The time-step bounds of a parameter set at rest and at speed `v_max`, both under gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepAdvice {
    /// At rest, accelerated by gravity.
    pub at_rest: StepBounds,
    /// At `v_max`, accelerated by gravity.
    pub in_motion: StepBounds,
    /// The smallest bound in motion (s): the step an adaptive run takes at that speed.
    pub dt: f64,
    /// Which bound it is.
    pub limit: BoundKind,
    /// `(v_max / c)^2`.
    pub density_variation: f64,
}

/// The step advice for `params` in `dim` dimensions at speed `v_max` (m/s). The force bound
/// takes gravity as the acceleration: a splash's pressure accelerations are larger, which is
/// why adaptive runs re-evaluate the bounds every step.
pub fn step_advice(params: &Params, dim: usize, v_max: f64) -> StepAdvice {
    let g = params.gravity.abs();
    let in_motion = params.step_bounds(dim, v_max, g);
    let (dt, limit) = in_motion.smallest();
    StepAdvice {
        at_rest: params.step_bounds(dim, 0.0, g),
        in_motion,
        dt,
        limit,
        density_variation: density_variation(params.sound_speed, v_max),
    }
}
