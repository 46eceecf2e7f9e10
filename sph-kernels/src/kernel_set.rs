//! Kernel sets: which kernel serves density, the pressure gradient and the viscosity Laplacian.

use crate::kernel::UnknownName;
use crate::{CubicSpline, Kernel, Poly6, Spiky, Vector, ViscosityKernel, WendlandC2};
use serde::{Deserialize, Serialize};
use std::fmt::{self, Debug, Display};
use std::str::FromStr;

/// The kernels a simulation uses, one per role, all with the same support radius.
///
/// Engine code is generic over this trait, so each role's kernel is statically dispatched.
pub trait KernelSet<V: Vector>: Copy + Debug + Send + Sync + 'static {
    /// The kernel of the density summation `rho_i = sum_j m_j W(r_ij)`.
    type Density: Kernel<V>;
    /// The kernel whose gradient drives the pressure acceleration.
    type Pressure: Kernel<V>;
    /// The kernel whose Laplacian drives Müller's viscosity.
    type Viscosity: Kernel<V>;

    /// Which named set this is.
    fn name(&self) -> KernelSetName;
    /// The density kernel.
    fn density(&self) -> Self::Density;
    /// The pressure-gradient kernel.
    fn pressure(&self) -> Self::Pressure;
    /// The viscosity-Laplacian kernel.
    fn viscosity(&self) -> Self::Viscosity;
    /// The common support radius h.
    fn support(&self) -> f64 {
        self.density().support()
    }
}

/// A kernel set as three kernels, one per role (the one implementation of [`KernelSet`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roles<D, P, L> {
    /// The set's name.
    pub name: KernelSetName,
    /// Density kernel.
    pub density: D,
    /// Pressure-gradient kernel.
    pub pressure: P,
    /// Viscosity-Laplacian kernel.
    pub viscosity: L,
}

impl<V: Vector, D: Kernel<V>, P: Kernel<V>, L: Kernel<V>> KernelSet<V> for Roles<D, P, L> {
    type Density = D;
    type Pressure = P;
    type Viscosity = L;

    fn name(&self) -> KernelSetName {
        self.name
    }
    #[inline]
    fn density(&self) -> D {
        self.density
    }
    #[inline]
    fn pressure(&self) -> P {
        self.pressure
    }
    #[inline]
    fn viscosity(&self) -> L {
        self.viscosity
    }
}

/// Something to do with a kernel set chosen at run time; monomorphised per set.
pub trait KernelSetVisitor<V: Vector> {
    /// What the visit returns.
    type Output;
    /// Called once with the chosen set.
    fn visit<S: KernelSet<V>>(self, set: S) -> Self::Output;
}

/// The kernel sets compared everywhere, by name.
///
/// ```
/// use sph_kernels::{KernelSet, KernelSetName, KernelSetVisitor, Vector, glam::DVec3};
/// struct Support;
/// impl<V: Vector> KernelSetVisitor<V> for Support {
///     type Output = f64;
///     fn visit<S: KernelSet<V>>(self, set: S) -> f64 { set.support() }
/// }
/// let set: KernelSetName = "muller".parse().unwrap();
/// assert_eq!(set.visit::<DVec3, _>(0.1, Support), 0.1);
/// assert!("poly7".parse::<KernelSetName>().unwrap_err().to_string().contains("wendland-c2"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum KernelSetName {
    /// Poly6 for all three roles (the naive choice the notes warn against).
    #[serde(rename = "poly6-only")]
    Poly6Only,
    /// Müller et al. 2003: poly6 density, spiky pressure gradient, viscosity-kernel Laplacian.
    #[serde(rename = "muller")]
    Muller,
    /// The cubic spline for all three roles (a modern baseline).
    #[serde(rename = "cubic")]
    Cubic,
    /// Wendland C2 for all three roles (a modern baseline).
    #[serde(rename = "wendland-c2")]
    WendlandC2,
}

impl KernelSetName {
    /// Every set, in report order.
    pub const ALL: [KernelSetName; 4] = [
        KernelSetName::Poly6Only,
        KernelSetName::Muller,
        KernelSetName::Cubic,
        KernelSetName::WendlandC2,
    ];

    /// The name used in files and on the command line.
    pub const fn as_str(self) -> &'static str {
        match self {
            KernelSetName::Poly6Only => "poly6-only",
            KernelSetName::Muller => "muller",
            KernelSetName::Cubic => "cubic",
            KernelSetName::WendlandC2 => "wendland-c2",
        }
    }

    /// Builds this set with support radius `h` and hands it to `visitor`.
    ///
    /// # Panics
    /// If `h` is not positive and finite.
    pub fn visit<V: Vector, Vis: KernelSetVisitor<V>>(self, h: f64, visitor: Vis) -> Vis::Output {
        match self {
            KernelSetName::Poly6Only => visitor.visit(Roles {
                name: self,
                density: Poly6::<V>::new(h),
                pressure: Poly6::<V>::new(h),
                viscosity: Poly6::<V>::new(h),
            }),
            KernelSetName::Muller => visitor.visit(Roles {
                name: self,
                density: Poly6::<V>::new(h),
                pressure: Spiky::<V>::new(h),
                viscosity: ViscosityKernel::<V>::new(h),
            }),
            KernelSetName::Cubic => visitor.visit(Roles {
                name: self,
                density: CubicSpline::<V>::new(h),
                pressure: CubicSpline::<V>::new(h),
                viscosity: CubicSpline::<V>::new(h),
            }),
            KernelSetName::WendlandC2 => visitor.visit(Roles {
                name: self,
                density: WendlandC2::<V>::new(h),
                pressure: WendlandC2::<V>::new(h),
                viscosity: WendlandC2::<V>::new(h),
            }),
        }
    }
}

impl Display for KernelSetName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for KernelSetName {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| UnknownName::new("kernel set", s, Self::ALL.map(Self::as_str)))
    }
}
