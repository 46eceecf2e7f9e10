//! How fluid densities are found (`density` and `density_diffusion` in `[params]`): by
//! summation or by the continuity equation, with optional density diffusion. The equations
//! are in [`continuity`](crate::continuity).

use super::ParamError;
use serde::{Deserialize, Serialize};

/// How the density of a fluid particle is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum DensityFormulation {
    /// `rho_i = sum_j m_j W_ij` every step.
    #[default]
    #[serde(rename = "summation")]
    Summation,
    /// Advanced by the continuity equation paired with the pressure form.
    #[serde(rename = "continuity")]
    Continuity,
}

/// Density diffusion for continuity density, with coefficient `delta` (typically 0.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
pub enum DensityDiffusion {
    /// Molteni & Colagrossi (2009).
    #[serde(rename = "molteni-colagrossi")]
    MolteniColagrossi {
        /// The coefficient delta.
        delta: f64,
    },
    /// Fourtakas et al. (2019): Molteni & Colagrossi less the hydrostatic density difference.
    #[serde(rename = "fourtakas")]
    Fourtakas {
        /// The coefficient delta.
        delta: f64,
    },
}

impl DensityDiffusion {
    /// The coefficient delta.
    pub fn delta(self) -> f64 {
        match self {
            DensityDiffusion::MolteniColagrossi { delta }
            | DensityDiffusion::Fourtakas { delta } => delta,
        }
    }

    /// [`ParamError`] unless delta is in [0, 1] and the density is by continuity.
    pub fn validate(self, density: DensityFormulation) -> Result<(), ParamError> {
        let delta = self.delta();
        if !(0.0..=1.0).contains(&delta) {
            return Err(ParamError::DiffusionCoefficient { delta });
        }
        if density != DensityFormulation::Continuity {
            return Err(ParamError::DiffusionWithoutContinuity);
        }
        Ok(())
    }
}
