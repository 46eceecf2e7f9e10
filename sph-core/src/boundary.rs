//! Boundaries: fixed wall particles with extrapolated pressure (Adami et al. 2012), and a
//! reflecting box for interactive use.
//!
//! Wall particles sit on the fluid's lattice in layers that cover one support radius, so
//! that a fluid particle next to a wall has a full neighbourhood. They add `m W` to the fluid
//! density and take part in the pressure and viscous sums (with zero velocity: no slip).
//!
//! Their pressure is **extrapolated from the fluid with the hydrostatic term** (S. Adami,
//! X. Y. Hu, N. A. Adams, "A generalized wall boundary condition for smoothed particle
//! hydrodynamics", J. Comput. Phys. 231 (2012), eq. 27):
//!
//! `p_w = (sum_f p_f W_wf + g . sum_f rho_f (x_w - x_f) W_wf) / sum_f W_wf`
//!
//! (walls at rest, so the wall acceleration term vanishes), and their density follows from
//! the equation of state, `rho_w = rho(p_w)`. This was chosen over mirroring the fluid
//! particle's own pressure (Akinci et al. 2012) because the hydrostatic column is one of the
//! checks: a mirrored wall pressure has no pressure increase with depth across the wall
//! layers, while the extrapolation adds `rho g dy` for each layer and so continues the
//! hydrostatic profile into the wall.

use crate::{ParamError, Vector};
use serde::{Deserialize, Serialize};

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

    /// Puts `x` back inside the box and reflects the normal velocity component of a particle
    /// that left it. Returns whether it did.
    #[inline]
    pub fn apply<V: Vector>(&self, x: &mut V, v: &mut V) -> bool {
        let mut hit = false;
        let (mut xs, mut vs) = ([0.0; 3], [0.0; 3]);
        for axis in 0..V::DIM {
            xs[axis] = x.component(axis);
            vs[axis] = v.component(axis);
            if xs[axis] < self.min[axis] {
                xs[axis] = self.min[axis];
                vs[axis] = self.restitution * vs[axis].abs();
                hit = true;
            } else if xs[axis] > self.max[axis] {
                xs[axis] = self.max[axis];
                vs[axis] = -self.restitution * vs[axis].abs();
                hit = true;
            }
        }
        if hit {
            *x = V::from_fn(|a| xs[a]);
            *v = V::from_fn(|a| vs[a]);
        }
        hit
    }
}

/// Sums of one wall particle's fluid neighbours for Adami's extrapolation.
#[derive(Debug, Clone, Copy, Default)]
pub struct WallSums {
    /// sum_f p_f W_wf
    pub pressure: f64,
    /// g . sum_f rho_f (x_w - x_f) W_wf
    pub hydrostatic: f64,
    /// sum_f W_wf
    pub weight: f64,
}

impl WallSums {
    /// Adds fluid neighbour f: its pressure, density, `x_w - x_f`, W_wf, and gravity g.
    #[inline]
    pub fn add<V: Vector>(&mut self, p_f: f64, rho_f: f64, r_wf: V, w: f64, gravity: V) {
        self.pressure += p_f * w;
        self.hydrostatic += rho_f * w * gravity.dot(r_wf);
        self.weight += w;
    }

    /// The extrapolated wall pressure, 0 with no fluid neighbour.
    #[inline]
    pub fn pressure(&self) -> f64 {
        if self.weight > 0.0 {
            (self.pressure + self.hydrostatic) / self.weight
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn the_box_clamps_and_reflects_with_restitution() {
        let b = ReflectingBox {
            min: [0.0; 3],
            max: [1.0; 3],
            restitution: 0.5,
        };
        let (mut x, mut v) = (DVec2::new(-0.1, 0.5), DVec2::new(-2.0, 1.0));
        assert!(b.apply(&mut x, &mut v));
        assert_eq!((x, v), (DVec2::new(0.0, 0.5), DVec2::new(1.0, 1.0)));
        let (mut x, mut v) = (DVec2::new(0.5, 0.5), DVec2::new(-2.0, 1.0));
        assert!(!b.apply(&mut x, &mut v));
    }

    /// A wall particle dy below a fluid column at hydrostatic pressure gets p_f + rho g dy.
    #[test]
    fn the_extrapolation_adds_the_hydrostatic_term() {
        let (rho, g, dy, p_f) = (1000.0, 9.81, 0.02, 500.0);
        let mut sums = WallSums::default();
        sums.add(p_f, rho, DVec2::new(0.0, -dy), 0.7, DVec2::new(0.0, -g));
        assert!((sums.pressure() - (p_f + rho * g * dy)).abs() < 1e-9);
    }
}
