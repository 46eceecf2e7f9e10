//! SPH smoothing kernels in 2D and 3D, and the kernel sets that assign them to roles.
//!
//! Every kernel is a small `Copy` value built from its **support radius** h (W = 0 for
//! r >= h) that implements [`Kernel`]; engine code is generic over [`Kernel`] and
//! [`KernelSet`], and [`KernelName`] / [`KernelSetName`] choose one at run time.
//! No dependency on the engine.

mod cubic_spline;
mod kernel;
mod kernel_set;
mod poly6;
mod spiky;
mod vector;
mod viscosity;
mod wendland_c2;

pub use cubic_spline::CubicSpline;
pub use glam;
pub use kernel::{InvalidSupport, Kernel, KernelName, KernelVisitor, UnknownName};
pub use kernel_set::{KernelSet, KernelSetName, KernelSetVisitor, Roles};
pub use poly6::Poly6;
pub use spiky::Spiky;
pub use vector::Vector;
pub use viscosity::ViscosityKernel;
pub use wendland_c2::WendlandC2;
