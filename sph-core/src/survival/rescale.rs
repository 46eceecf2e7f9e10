//! Rescaling a scene to another volume of water. (Skeleton: to be written.)

use crate::{Scene, SceneError, StepBounds};

/// What a rescaling keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RescaleMode {
    /// Froude scaling: the particle count is kept.
    KeepCount,
    /// The spacing is kept: more (or fewer) particles.
    KeepSpacing,
}

/// A rescaled scene with its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Rescaled {
    /// The scene.
    pub scene: Scene,
    /// The length scale s.
    pub length_scale: f64,
    /// Its time-step bounds at rest.
    pub bounds: StepBounds,
    /// `(v_max / c)^2` with `v_max = sqrt(2 g H)`.
    pub density_variation: f64,
}

/// Why a rescaling is refused.
#[derive(Debug, thiserror::Error)]
pub enum RescaleError {
    /// The volume ratio is not positive and finite.
    #[error("volume ratio {0:?} must be positive and finite")]
    Ratio(f64),
    /// The rescaled scene is invalid.
    #[error("the rescaled scene is invalid: {0}")]
    Invalid(#[from] SceneError),
}

/// `scene` rescaled to `volume_ratio` times its volume of water.
pub fn rescale(
    scene: &Scene,
    volume_ratio: f64,
    mode: RescaleMode,
) -> Result<Rescaled, RescaleError> {
    let _ = (scene, volume_ratio, mode);
    todo!()
}
