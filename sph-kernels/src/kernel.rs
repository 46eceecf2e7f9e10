//! The kernel trait, the checked support radius, and the run-time kernel name.

use crate::{CubicSpline, Poly6, Spiky, Vector, ViscosityKernel, WendlandC2};
use serde::{Deserialize, Serialize};
use std::fmt::{self, Debug, Display};
use std::str::FromStr;

/// A radially symmetric SPH smoothing kernel W(r) with compact support.
///
/// `h` is the **support radius** everywhere: W(r) = 0 for r >= h. (Literature that uses a
/// "smoothing length" equal to half the support is converted where a formula is taken.)
///
/// Sign convention, as the source notes state it: with `r_ij = x_i - x_j` the gradient with
/// respect to `x_i` is `grad_i W = dW/dr * r_ij / |r_ij|`. Use [`Kernel::grad_i`], which takes
/// the two positions in that order, where the difference is not already at hand.
///
/// ```
/// use sph_kernels::{Kernel, Spiky, glam::DVec3};
/// let h = 0.1;
/// let spiky = Spiky::<DVec3>::new(h);
/// let (x_i, x_j) = (DVec3::new(0.03, 0.0, 0.0), DVec3::ZERO);
/// // grad_i W points from i towards j (W falls off with distance): -45/(pi h^6) (h - r)^2 r_hat
/// let expected = -45.0 / (std::f64::consts::PI * h.powi(6)) * (h - 0.03_f64).powi(2);
/// assert!((spiky.grad_i(x_i, x_j).x - expected).abs() < 1e-9 * expected.abs());
/// ```
pub trait Kernel<V: Vector>: Copy + Debug + Send + Sync + 'static {
    /// Builds the kernel for a support radius already known to be positive and finite.
    /// Prefer [`Kernel::new`] or [`Kernel::try_new`], which check it.
    fn from_valid_support(h: f64) -> Self;

    /// The support radius h (W = 0 for r >= h).
    fn support(&self) -> f64;

    /// The kernel value W(r), for a distance r >= 0.
    fn w(&self, r: f64) -> f64;

    /// The radial derivative dW/dr at distance r >= 0 (zero for r >= h).
    fn dw_dr(&self, r: f64) -> f64;

    /// The Laplacian used for viscosity at distance r >= 0 (zero for r >= h). For most
    /// kernels this is the true Laplacian `W'' + (D - 1)/r W'`; see
    /// [`Kernel::laplacian_is_exact`].
    fn laplacian(&self, r: f64) -> f64;

    /// Whether [`Kernel::laplacian`] is the true Laplacian of [`Kernel::w`]. It is not for the
    /// 2D viscosity kernel, which uses the customary substitute (see [`ViscosityKernel`]).
    fn laplacian_is_exact(&self) -> bool {
        true
    }

    /// `(dW/dr)/r` for 0 < r < h, the factor of `grad_i W = r_ij (dW/dr)/r`. The default
    /// divides; a kernel whose `dW/dr` has the factor r (poly6, Wendland C2, the inner part of
    /// the cubic spline) overrides it with the closed form, so a gradient costs no division.
    #[inline]
    fn dw_dr_over_r(&self, r: f64) -> f64 {
        self.dw_dr(r) / r
    }

    /// Builds the kernel for support radius `h`.
    ///
    /// # Panics
    /// If `h` is not positive and finite; use [`Kernel::try_new`] to get an error instead.
    fn new(h: f64) -> Self {
        Self::try_new(h).unwrap_or_else(|err| panic!("{err}"))
    }

    /// Builds the kernel for support radius `h`, or says why `h` cannot be one.
    fn try_new(h: f64) -> Result<Self, InvalidSupport> {
        if h.is_finite() && h > 0.0 {
            Ok(Self::from_valid_support(h))
        } else {
            Err(InvalidSupport(h))
        }
    }

    /// `grad_i W(r_ij)` for `r_ij = x_i - x_j`: `dW/dr * r_ij / |r_ij|`, zero at `r_ij = 0`
    /// and outside the support.
    #[inline]
    fn grad_w(&self, r_ij: V) -> V {
        self.grad_w_at(r_ij, r_ij.length())
    }

    /// [`Kernel::grad_w`] when the distance `r = |r_ij|` is already known (a neighbour
    /// search has it), saving its square root in the hot loop.
    #[inline]
    fn grad_w_at(&self, r_ij: V, r: f64) -> V {
        debug_assert!(
            (r - r_ij.length()).abs() <= 1e-12 * r.max(1e-300),
            "r must be |r_ij|"
        );
        if r == 0.0 || r >= self.support() {
            return V::ZERO;
        }
        r_ij * self.dw_dr_over_r(r)
    }

    /// The gradient with respect to `x_i` of `W(x_i - x_j)`: the argument order fixes the sign.
    #[inline]
    fn grad_i(&self, x_i: V, x_j: V) -> V {
        self.grad_w(x_i - x_j)
    }
}

/// A support radius that is not positive and finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvalidSupport(pub f64);

impl Display for InvalidSupport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "kernel support radius h = {} must be positive and finite",
            self.0
        )
    }
}

impl std::error::Error for InvalidSupport {}

/// Something to do with a kernel whose type is only known at run time: the visitor is
/// monomorphised for each kernel, so the work inside runs with static dispatch.
pub trait KernelVisitor<V: Vector> {
    /// What the visit returns.
    type Output;
    /// Called once with the chosen kernel.
    fn visit<K: Kernel<V>>(self, kernel: K) -> Self::Output;
}

/// The five kernels by name, for reports, command lines and scene files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum KernelName {
    /// [`Poly6`]
    #[serde(rename = "poly6")]
    Poly6,
    /// [`Spiky`]
    #[serde(rename = "spiky")]
    Spiky,
    /// [`ViscosityKernel`]
    #[serde(rename = "viscosity")]
    Viscosity,
    /// [`CubicSpline`]
    #[serde(rename = "cubic-spline")]
    CubicSpline,
    /// [`WendlandC2`]
    #[serde(rename = "wendland-c2")]
    WendlandC2,
}

impl KernelName {
    /// Every kernel, in report order.
    pub const ALL: [KernelName; 5] = [
        KernelName::Poly6,
        KernelName::Spiky,
        KernelName::Viscosity,
        KernelName::CubicSpline,
        KernelName::WendlandC2,
    ];

    /// The name used in files and on the command line.
    pub const fn as_str(self) -> &'static str {
        match self {
            KernelName::Poly6 => "poly6",
            KernelName::Spiky => "spiky",
            KernelName::Viscosity => "viscosity",
            KernelName::CubicSpline => "cubic-spline",
            KernelName::WendlandC2 => "wendland-c2",
        }
    }

    /// Builds this kernel with support radius `h` and hands it to `visitor`.
    ///
    /// # Panics
    /// If `h` is not positive and finite.
    pub fn visit<V: Vector, Vis: KernelVisitor<V>>(self, h: f64, visitor: Vis) -> Vis::Output {
        match self {
            KernelName::Poly6 => visitor.visit(Poly6::<V>::new(h)),
            KernelName::Spiky => visitor.visit(Spiky::<V>::new(h)),
            KernelName::Viscosity => visitor.visit(ViscosityKernel::<V>::new(h)),
            KernelName::CubicSpline => visitor.visit(CubicSpline::<V>::new(h)),
            KernelName::WendlandC2 => visitor.visit(WendlandC2::<V>::new(h)),
        }
    }
}

impl Display for KernelName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for KernelName {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| UnknownName::new("kernel", s, Self::ALL.map(Self::as_str)))
    }
}

/// A name that matches none of the known ones; the message lists the valid names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownName {
    what: &'static str,
    given: String,
    valid: Vec<&'static str>,
}

impl UnknownName {
    pub(crate) fn new(
        what: &'static str,
        given: &str,
        valid: impl IntoIterator<Item = &'static str>,
    ) -> Self {
        Self {
            what,
            given: given.to_owned(),
            valid: valid.into_iter().collect(),
        }
    }
}

impl Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} '{}': use one of {}",
            self.what,
            self.given,
            self.valid.join(", ")
        )
    }
}

impl std::error::Error for UnknownName {}

/// Picks the 2D or the 3D constant of a kernel formula by the vector type's dimension.
#[inline]
pub(crate) fn per_dim<V: Vector>(two_d: f64, three_d: f64) -> f64 {
    match V::DIM {
        2 => two_d,
        3 => three_d,
        dim => unreachable!("kernels are defined in 2D and 3D, not {dim}D"),
    }
}
