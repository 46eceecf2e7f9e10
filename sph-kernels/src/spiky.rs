//! The spiky kernel (Desbrun & Gascuel 1996, as used by Müller et al. 2003, eq. 21).

use crate::kernel::per_dim;
use crate::{Kernel, Vector};
use std::f64::consts::PI;
use std::marker::PhantomData;

/// Spiky: `W(r) = K (h - r)^3` for r < h, with `K = 15/(pi h^6)` in 3D and `K = 10/(pi h^5)`
/// in 2D.
///
/// - `dW/dr = -3 K (h - r)^2`, so with `r_ij = x_i - x_j` the 3D gradient is
///   `-45/(pi h^6) (h - r)^2 r_hat` (non-zero as r -> 0: pressure stays repulsive at short range)
/// - Laplacian `W'' + (D-1)/r W' = K (h - r) (6 - 3 (D-1)(h - r)/r)`, singular at r = 0
///   (returned as minus infinity there, the limit).
///
/// Source: M. Desbrun, M.-P. Gascuel, "Smoothed particles", EG CAS 1996; Müller, Charypar &
/// Gross, SCA 2003. The 2D constant normalises the same polynomial over a disc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spiky<V> {
    h: f64,
    norm: f64,
    dim: PhantomData<fn() -> V>,
}

impl<V: Vector> Kernel<V> for Spiky<V> {
    fn from_valid_support(h: f64) -> Self {
        let norm = per_dim::<V>(10.0 / (PI * h.powi(5)), 15.0 / (PI * h.powi(6)));
        Self {
            h,
            norm,
            dim: PhantomData,
        }
    }

    #[inline]
    fn support(&self) -> f64 {
        self.h
    }

    #[inline]
    fn w(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h - r;
        self.norm * d * d * d
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h - r;
        -3.0 * self.norm * d * d
    }

    #[inline]
    fn laplacian(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        if r == 0.0 {
            return f64::NEG_INFINITY;
        }
        let d = self.h - r;
        self.norm * d * (6.0 - 3.0 * (V::DIM as f64 - 1.0) * d / r)
    }
}
