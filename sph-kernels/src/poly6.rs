//! The poly6 kernel (Müller, Charypar & Gross 2003, eq. 20).

use crate::kernel::per_dim;
use crate::{Kernel, Vector};
use std::f64::consts::PI;
use std::marker::PhantomData;

/// Poly6: `W(r) = K (h^2 - r^2)^3` for r < h, with `K = 315/(64 pi h^9)` in 3D and
/// `K = 4/(pi h^8)` in 2D.
///
/// - `dW/dr = -6 K r (h^2 - r^2)^2`
/// - Laplacian `W'' + (D-1)/r W' = -6 K (h^2 - r^2) (D (h^2 - r^2) - 4 r^2)`, in 3D the
///   familiar `-945/(32 pi h^9) (h^2 - r^2)(3 h^2 - 7 r^2)`.
///
/// Source: M. Müller, D. Charypar, M. Gross, "Particle-based fluid simulation for interactive
/// applications", SCA 2003; the 2D constant normalises the same polynomial over a disc.
/// Its gradient vanishes as r -> 0, so used for pressure it lets particles cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly6<V> {
    h: f64,
    h2: f64,
    norm: f64,
    dim: PhantomData<fn() -> V>,
}

impl<V: Vector> Kernel<V> for Poly6<V> {
    fn from_valid_support(h: f64) -> Self {
        let norm = per_dim::<V>(4.0 / (PI * h.powi(8)), 315.0 / (64.0 * PI * h.powi(9)));
        Self {
            h,
            h2: h * h,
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
        let d = self.h2 - r * r;
        self.norm * d * d * d
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h2 - r * r;
        -6.0 * self.norm * r * d * d
    }

    /// `-6 norm (h^2 - r^2)^2`.
    #[inline]
    fn dw_dr_over_r(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h2 - r * r;
        -6.0 * self.norm * d * d
    }

    #[inline]
    fn laplacian(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h2 - r * r;
        -6.0 * self.norm * d * (V::DIM as f64 * d - 4.0 * r * r)
    }
}
