//! The one small trait that makes kernels and the engine generic over 2D and 3D.
//!
//! It is implemented for glam's [`DVec2`] and [`DVec3`] (f64 throughout) and exposes just
//! what SPH needs: arithmetic, dot product, length, component access and an embedding in
//! 3D (for torques and output files).

use glam::{DVec2, DVec3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A 2D or 3D vector of f64.
///
/// ```
/// use sph_kernels::{Vector, glam::DVec2};
/// let v = DVec2::new(3.0, 4.0);
/// assert_eq!(v.length(), 5.0);
/// assert_eq!(<DVec2 as Vector>::DIM, 2);
/// assert_eq!(v.embed3().z, 0.0);
/// ```
pub trait Vector:
    Copy
    + Debug
    + Default
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
{
    /// Number of spatial dimensions (2 or 3).
    const DIM: usize;
    /// The zero vector.
    const ZERO: Self;

    /// Dot product.
    fn dot(self, other: Self) -> f64;
    /// Component `axis` (0 = x, 1 = y, 2 = z).
    ///
    /// # Panics
    /// If `axis >= DIM`.
    fn component(self, axis: usize) -> f64;
    /// Builds a vector from its components, `f(0)`, `f(1)`, ...
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The vector in 3D (z = 0 for a 2D vector): for torques and output files.
    fn embed3(self) -> DVec3;

    /// Squared Euclidean length.
    #[inline]
    fn length_squared(self) -> f64 {
        self.dot(self)
    }
    /// Euclidean length.
    #[inline]
    fn length(self) -> f64 {
        self.length_squared().sqrt()
    }
    /// All components equal to `value`.
    #[inline]
    fn splat(value: f64) -> Self {
        Self::from_fn(|_| value)
    }
    /// True if every component is finite (neither NaN nor infinite).
    #[inline]
    fn is_finite(self) -> bool {
        (0..Self::DIM).all(|axis| self.component(axis).is_finite())
    }
}

impl Vector for DVec2 {
    const DIM: usize = 2;
    const ZERO: Self = DVec2::ZERO;

    #[inline]
    fn dot(self, other: Self) -> f64 {
        DVec2::dot(self, other)
    }
    #[inline]
    fn component(self, axis: usize) -> f64 {
        self[axis]
    }
    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        DVec2::new(f(0), f(1))
    }
    #[inline]
    fn embed3(self) -> DVec3 {
        self.extend(0.0)
    }
}

impl Vector for DVec3 {
    const DIM: usize = 3;
    const ZERO: Self = DVec3::ZERO;

    #[inline]
    fn dot(self, other: Self) -> f64 {
        DVec3::dot(self, other)
    }
    #[inline]
    fn component(self, axis: usize) -> f64 {
        self[axis]
    }
    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        DVec3::new(f(0), f(1), f(2))
    }
    #[inline]
    fn embed3(self) -> DVec3 {
        self
    }
}
