//! Sound-speed and time-step advice. (Skeleton: to be written.)

use crate::{BoundKind, Params, StepBounds};

/// The free-fall speed `sqrt(2 g H)` (m/s).
pub fn free_fall_speed(gravity: f64, height: f64) -> f64 {
    let _ = (gravity, height);
    todo!()
}

/// The sound speed for a relative density variation `eta`: `v_max / sqrt(eta)` (m/s).
pub fn sound_speed_for(v_max: f64, eta: f64) -> f64 {
    let _ = (v_max, eta);
    todo!()
}

/// The relative density variation a sound speed implies: `(v_max / c)^2`.
pub fn density_variation(sound_speed: f64, v_max: f64) -> f64 {
    let _ = (sound_speed, v_max);
    todo!()
}

/// The time-step bounds of a parameter set at rest and at speed `v_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepAdvice {
    /// At rest under gravity.
    pub at_rest: StepBounds,
    /// At `v_max` under gravity.
    pub in_motion: StepBounds,
    /// The smallest bound in motion (s).
    pub dt: f64,
    /// Which bound it is.
    pub limit: BoundKind,
    /// `(v_max / c)^2`.
    pub density_variation: f64,
}

/// The step advice for `params` in `dim` dimensions at speed `v_max`.
pub fn step_advice(params: &Params, dim: usize, v_max: f64) -> StepAdvice {
    let _ = (params, dim, v_max);
    todo!()
}
