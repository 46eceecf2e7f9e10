//! The cubic spline kernel (Monaghan & Lattanzio 1985), written for support radius h.

use crate::kernel::per_dim;
use crate::{Kernel, Vector};
use std::f64::consts::PI;
use std::marker::PhantomData;

/// Cubic spline: `W(r) = K f(q)`, q = r/h, with
/// `f(q) = 6 (q^3 - q^2) + 1` for q <= 1/2 and `2 (1 - q)^3` for 1/2 < q < 1,
/// `K = 8/(pi h^3)` in 3D and `K = 40/(7 pi h^2)` in 2D.
///
/// - `dW/dr = K/h f'(q)`, `f'(q) = 18 q^2 - 12 q` (q <= 1/2), `-6 (1 - q)^2` (q > 1/2)
/// - Laplacian `K/h^2 (f''(q) + (D-1) f'(q)/q)` with `f'' = 36 q - 12` (q <= 1/2),
///   `12 (1 - q)` (q > 1/2); finite at r = 0.
///
/// Source: J. J. Monaghan, J. C. Lattanzio, A&A 149 (1985). Their smoothing length is half
/// this support radius (`h_ML = h/2`); with that substitution their `1/(pi h_ML^3)` becomes
/// the 8/(pi h^3) here, as in SPlisHSPlasH's `CubicKernel`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicSpline<V> {
    h: f64,
    /// 1/h.
    inv_h: f64,
    norm: f64,
    dim: PhantomData<fn() -> V>,
}

impl<V: Vector> Kernel<V> for CubicSpline<V> {
    fn from_valid_support(h: f64) -> Self {
        let norm = per_dim::<V>(40.0 / (7.0 * PI * h * h), 8.0 / (PI * h.powi(3)));
        Self {
            h,
            inv_h: 1.0 / h,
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
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        // Both pieces, then a select: whether a neighbour is inside h/2 is as good as random.
        let d = 1.0 - q;
        let inner = 6.0 * (q * q * q - q * q) + 1.0;
        let outer = 2.0 * d * d * d;
        self.norm * if q <= 0.5 { inner } else { outer }
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let df = if q >= 1.0 {
            0.0
        } else if q <= 0.5 {
            18.0 * q * q - 12.0 * q
        } else {
            let d = 1.0 - q;
            -6.0 * d * d
        };
        self.norm * self.inv_h * df
    }

    /// `norm/h^2 (18 q - 12)` inside q = 1/2, `-6 norm/h^2 (1 - q)^2 / q` outside.
    #[inline]
    fn dw_dr_over_r(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let d = 1.0 - q;
        let inner = 18.0 * q - 12.0;
        let outer = -6.0 * d * d / q;
        self.norm * self.inv_h * self.inv_h * if q <= 0.5 { inner } else { outer }
    }

    #[inline]
    fn laplacian(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let radial_terms = V::DIM as f64 - 1.0;
        let value = if q >= 1.0 {
            0.0
        } else if q <= 0.5 {
            (36.0 * q - 12.0) + radial_terms * (18.0 * q - 12.0)
        } else {
            let d = 1.0 - q;
            12.0 * d - radial_terms * 6.0 * d * d / q
        };
        self.norm * self.inv_h * self.inv_h * value
    }
}
