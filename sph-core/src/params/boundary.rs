//! How the fluid is bounded (`walls` and `reflecting_box` in `[params]`): the treatment of
//! wall particles, and a reflecting box. Both act in [`boundary`](crate::boundary).

use super::ParamError;
use serde::{Deserialize, Serialize};

/// How wall particles take their pressure from the fluid beside them (`walls` in
/// `[params]`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallTreatment {
    /// Adami et al. (2012), eq. 27: the Shepard mean of `p_f + rho_f g . (x_w - x_f)` over
    /// the wall's fluid neighbours (zeroth order).
    #[default]
    Adami,
    /// The same values fitted by a linear moving-least-squares plane, evaluated at the wall
    /// particle (first order; see the [`boundary` module documentation](crate::boundary)).
    AdamiMls,
}

impl WallTreatment {
    /// Both treatments, in report order.
    pub const ALL: [WallTreatment; 2] = [WallTreatment::Adami, WallTreatment::AdamiMls];

    /// The name used in scene files and reports.
    pub const fn as_str(self) -> &'static str {
        match self {
            WallTreatment::Adami => "adami",
            WallTreatment::AdamiMls => "adami-mls",
        }
    }
}

impl std::fmt::Display for WallTreatment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A box that clamps particles inside and reflects their normal velocity with restitution
/// (the interactive alternative to wall particles).
///
/// In a scene file `min` and `max` have exactly three entries (x, y, z; z is not used in 2D):
/// read through a spec struct of vectors, since serde's fixed-size arrays ignore entries past
/// the third (`max = [5.0, 5.0, 5.0, "junk?"]` would load).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "ReflectingBoxSpec")]
pub struct ReflectingBox {
    /// Lower corner (m); only the first D components are used.
    pub min: [f64; 3],
    /// Upper corner (m).
    pub max: [f64; 3],
    /// Fraction of the normal speed kept on reflection, in [0, 1].
    pub restitution: f64,
}

/// The scene-file form of [`ReflectingBox`]: corners of any length, checked to have three.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReflectingBoxSpec {
    min: Vec<f64>,
    max: Vec<f64>,
    restitution: f64,
}

impl TryFrom<ReflectingBoxSpec> for ReflectingBox {
    type Error = String;
    fn try_from(spec: ReflectingBoxSpec) -> Result<Self, String> {
        let corner = |name: &str, values: Vec<f64>| -> Result<[f64; 3], String> {
            let count = values.len();
            values.try_into().map_err(|_| {
                format!(
                    "reflecting_box.{name} has {count} entries: give exactly 3 (x, y, z; z is \
                     not used in 2D)"
                )
            })
        };
        Ok(Self {
            min: corner("min", spec.min)?,
            max: corner("max", spec.max)?,
            restitution: spec.restitution,
        })
    }
}

impl ReflectingBox {
    /// Checks min < max on the first `dim` axes and restitution in [0, 1].
    pub fn validate(&self, dim: usize) -> Result<(), ParamError> {
        let error =
            |field: String, value, fix| Err(ParamError::ReflectingBox { field, value, fix });
        if !(0.0..=1.0).contains(&self.restitution) {
            return error(
                "restitution".into(),
                self.restitution,
                "use a value in [0, 1] (above 1 every bounce adds energy)",
            );
        }
        for axis in 0..dim {
            let (lo, hi) = (self.min[axis], self.max[axis]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return error(
                    format!("max[{axis}]"),
                    hi,
                    "make every max finite and above its min",
                );
            }
        }
        Ok(())
    }
}
