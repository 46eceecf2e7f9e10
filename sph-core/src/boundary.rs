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
//!
//! That average is a Shepard mean, of zeroth order: beside a wall whose fluid varies
//! linearly along it or across it, the wall particles take the mean of a one-sided
//! neighbourhood, not the field's value at their position. [`WallTreatment::AdamiMls`]
//! fits the same values `p_f + rho_f g . (x_w - x_f)` with a linear moving-least-squares
//! plane instead (first order: exact for every linear field), Adami's extrapolation
//! corrected to first order as in the extrapolation step of DualSPHysics' mDBC (English et
//! al. 2022, "Modified dynamic boundary conditions (mDBC) for general-purpose smoothed
//! particle hydrodynamics (SPH)", Comp. Part. Mech. 9), here at the wall particle itself
//! rather than at a ghost node mirrored into the fluid. Along a direction the fluid
//! neighbours do not span well enough to reach the wall particle (see `crate::mls`) the fit
//! is constant: at h = 2 dx a first wall layer sees one fluid row, so it is fitted along the
//! wall, and across it Adami's hydrostatic term alone carries the pressure.

use crate::Vector;
use crate::mls::{LinearFit, LinearWeights};
use crate::params::{ReflectingBox, WallTreatment};

/// One wall particle's extrapolation from its fluid neighbours f, for either
/// [`WallTreatment`]: the pressure `p_w` from the values `q_f` ([`wall_value`]) as they are
/// added, or the weights `beta_wf` of `p_w = sum_f beta_wf q_f` for values that change
/// while the positions do not (an implicit solve).
#[derive(Debug, Clone, Copy)]
pub struct WallFit(LinearFit);

impl WallFit {
    /// An empty fit in `V::DIM` dimensions; `h` (the support radius) scales its basis.
    pub fn new<V: Vector>(h: f64) -> Self {
        Self(LinearFit::new::<V>(h))
    }

    /// Adds fluid neighbour f: its offset `r_wf = x_w - x_f`, kernel value `W_wf` and value
    /// `q_f` (any value, e.g. 0, when only the weights are wanted).
    #[inline]
    pub fn add<V: Vector>(&mut self, r_wf: V, w: f64, q_f: f64) {
        self.0.add(w, -r_wf, q_f);
    }

    /// The first-order wall pressure ([`WallTreatment::AdamiMls`]) of the values added,
    /// 0 with no fluid neighbour.
    pub fn linear_pressure(&self) -> f64 {
        self.0.value()
    }

    /// The weights of `treatment`'s extrapolation at the positions added.
    pub fn weights(&self, treatment: WallTreatment) -> WallWeights {
        WallWeights(match treatment {
            WallTreatment::Adami => self.0.mean_weights(),
            WallTreatment::AdamiMls => self.0.weights(),
        })
    }
}

/// One wall particle's extrapolation weights (see [`WallFit::weights`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct WallWeights(LinearWeights);

impl WallWeights {
    /// `beta_wf` of the fluid neighbour at offset `r_wf = x_w - x_f` with kernel value `w`.
    #[inline]
    pub fn beta<V: Vector>(&self, r_wf: V, w: f64) -> f64 {
        self.0.weight(w, -r_wf)
    }
}

/// Adami's value of fluid neighbour f at wall particle w: its pressure carried to the wall
/// by the hydrostatic term, `q_f = p_f + rho_f g . (x_w - x_f)`.
#[inline]
pub fn wall_value<V: Vector>(p_f: f64, rho_f: f64, r_wf: V, gravity: V) -> f64 {
    p_f + rho_f * gravity.dot(r_wf)
}

impl ReflectingBox {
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
