//! The viscosity kernel (Müller, Charypar & Gross 2003, eq. 22).

use crate::kernel::per_dim;
use crate::{Kernel, Vector};
use std::f64::consts::PI;
use std::marker::PhantomData;

/// Müller's viscosity kernel: `W(r) = K P(r)` for 0 < r < h with
/// `P(r) = -r^3/(2 h^3) + r^2/h^2 + h/(2 r) - 1`, `K = 15/(2 pi h^3)` in 3D and
/// `K = 10/(3 pi h^2)` in 2D. W is singular (+infinity) at r = 0, so it is only ever used
/// for its Laplacian, never for density.
///
/// - `dW/dr = K (-3 r^2/(2 h^3) + 2 r/h^2 - h/(2 r^2))`
/// - **3D Laplacian** (exact): `W'' + 2/r W' = 45/(pi h^6) (h - r)`, positive everywhere, which
///   is why Müller et al. chose it: viscosity then only ever damps relative velocity.
/// - **2D Laplacian** (a substitute, not exact): this kernel returns the customary
///   `40/(pi h^5) (h - r)`. The true 2D Laplacian of this W is
///   `K (4/h^2 - 9 r/(2 h^3) + h/(2 r^3))`, with a singular `1/r^3` term; the substitute is
///   the Laplacian of no kernel in this crate. [`Kernel::laplacian_is_exact`] says so, and the
///   kernel check in sph-verify measures the mismatch.
///
/// Source: M. Müller, D. Charypar, M. Gross, "Particle-based fluid simulation for interactive
/// applications", SCA 2003. The 2D constant normalises the same P(r) over a disc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViscosityKernel<V> {
    h: f64,
    norm: f64,
    laplacian_norm: f64,
    dim: PhantomData<fn() -> V>,
}

impl<V: Vector> Kernel<V> for ViscosityKernel<V> {
    fn from_valid_support(h: f64) -> Self {
        Self {
            h,
            norm: per_dim::<V>(10.0 / (3.0 * PI * h * h), 15.0 / (2.0 * PI * h.powi(3))),
            laplacian_norm: per_dim::<V>(40.0 / (PI * h.powi(5)), 45.0 / (PI * h.powi(6))),
            dim: PhantomData,
        }
    }

    #[inline]
    fn support(&self) -> f64 {
        self.h
    }

    #[inline]
    fn w(&self, r: f64) -> f64 {
        let h = self.h;
        if r >= h {
            return 0.0;
        }
        if r == 0.0 {
            return f64::INFINITY;
        }
        let q = r / h;
        self.norm * (-0.5 * q * q * q + q * q + 0.5 / q - 1.0)
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        let h = self.h;
        if r >= h {
            return 0.0;
        }
        if r == 0.0 {
            return f64::NEG_INFINITY;
        }
        let q = r / h;
        self.norm / h * (-1.5 * q * q + 2.0 * q - 0.5 / (q * q))
    }

    #[inline]
    fn laplacian(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        self.laplacian_norm * (self.h - r)
    }

    fn laplacian_is_exact(&self) -> bool {
        V::DIM == 3
    }
}
