//! The Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012).

use crate::kernel::per_dim;
use crate::{Kernel, Vector};
use std::f64::consts::PI;
use std::marker::PhantomData;

/// Wendland C2: `W(r) = K (1 - q)^4 (1 + 4 q)`, q = r/h < 1, with `K = 21/(2 pi h^3)` in 3D
/// and `K = 7/(pi h^2)` in 2D.
///
/// - `dW/dr = -20 K/h q (1 - q)^3`
/// - Laplacian `W'' + (D-1)/r W' = 20 K/h^2 (1 - q)^2 ((D + 3) q - D)`, finite at r = 0.
///
/// Source: H. Wendland, Adv. Comput. Math. 4 (1995); constants for support radius h as in
/// W. Dehnen, H. Aly, MNRAS 425 (2012), table 1. Positive-definite Fourier transform: no
/// pairing instability, which makes it the modern baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WendlandC2<V> {
    h: f64,
    /// 1/h.
    inv_h: f64,
    norm: f64,
    dim: PhantomData<fn() -> V>,
}

impl<V: Vector> Kernel<V> for WendlandC2<V> {
    fn from_valid_support(h: f64) -> Self {
        let norm = per_dim::<V>(7.0 / (PI * h * h), 21.0 / (2.0 * PI * h.powi(3)));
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
        let d = 1.0 - q;
        self.norm * d * d * d * d * (1.0 + 4.0 * q)
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let d = 1.0 - q;
        -20.0 * self.norm * self.inv_h * q * d * d * d
    }

    /// `-20 norm / h^2 (1 - q)^3`.
    #[inline]
    fn dw_dr_over_r(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let d = 1.0 - q;
        -20.0 * self.norm * self.inv_h * self.inv_h * d * d * d
    }

    #[inline]
    fn laplacian(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let d = 1.0 - q;
        let dim = V::DIM as f64;
        20.0 * self.norm * self.inv_h * self.inv_h * d * d * ((dim + 3.0) * q - dim)
    }
}
