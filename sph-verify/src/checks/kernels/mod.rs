//! Check 1: kernel normalisation, derivative consistency, and what a lattice sees.
//!
//! (a) `integral_{|r|<h} W dV = 1` by quadrature; (b) `dW/dr` and the Laplacian against finite
//! differences of `W`; (c) on an ideal lattice of spacing dx: the interior sum `sum_j V W_ij`,
//! the gradient moment `sum_j V (x_j - x_i) (x) grad_i W_ij` (the difference-form SPH
//! gradient of f = x, ideally the identity), the neighbour count and the self-contribution
//! ratio `V W(0)` (= m W(0)/rho0 at the mass rho0 dx^D).

mod report;

pub use report::write_kernel_report;

use super::{Check, Size, run_part};
use crate::progress::Progress;
use crate::quadrature::{first_derivative, gauss_legendre, integrate, second_derivative};
use crate::report::{Report, ReportError};
use serde::Serialize;
use sph_core::lattice::{gradient_moment, lattice_sum, neighbour_count};
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::{Kernel, KernelName, KernelVisitor, Vector};
use std::f64::consts::PI;

/// The check's subcommand and summary section.
const NAME: &str = "kernels";

/// The kernel check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Kernels;

impl Check for Kernels {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "Kernel normalisation, derivatives against finite differences, lattice sums"
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = KernelCheckConfig::new(size);
        run_part(report, NAME, |p| run(&config, p), write_kernel_report)
    }
}

/// Tolerance on `|integral W - 1|`: the composite Gauss rule is exact for the piecewise
/// polynomial integrands (break points on panel edges), so only round-off remains (~1e-15).
pub const INTEGRAL_TOLERANCE: f64 = 1e-10;
/// Tolerance on the derivative errors: 4th-order differences with d = 1e-4 h leave
/// truncation ~d^4 ~ 1e-16 and round-off ~5 eps / (d/h)^2 ~ 5e-8, relative to the curve's scale.
pub const DERIVATIVE_TOLERANCE: f64 = 1e-6;
/// Finite-difference step, as a fraction of h.
const FD_STEP: f64 = 1e-4;
/// Samples of r for the derivative checks: r_k = (0.05 + 0.9 (k + 1/2)/N) h, which keeps
/// every stencil (width 4 d) at least 2e-3 h away from the cubic spline's break at h/2.
const DERIVATIVE_SAMPLES: usize = 200;

/// What the check measures, and at which h/dx.
#[derive(Debug, Clone)]
pub struct KernelCheckConfig {
    /// h/dx values of the lattice sweep.
    pub h_over_dx: Vec<f64>,
}

impl KernelCheckConfig {
    /// The report's sweep: h/dx from 1 to 4 in steps of 0.02 ([`Size::Quick`]: steps of 0.1).
    pub fn new(size: Size) -> Self {
        let step: f64 = match size {
            Size::Quick => 0.1,
            Size::Default | Size::Full => 0.02,
        };
        let count = (3.0 / step).round() as usize;
        Self {
            h_over_dx: (0..=count).map(|k| 1.0 + k as f64 * step).collect(),
        }
    }
}

/// Continuous figures of one kernel in one dimension.
#[derive(Debug, Clone, Serialize)]
pub struct ContinuousFigures {
    /// Which kernel.
    pub kernel: KernelName,
    /// 2 or 3.
    pub dim: usize,
    /// Quadrature of W over its support (ideally 1).
    pub integral: f64,
    /// max |dW/dr - FD| / max |FD| over r in (0.05 h, 0.95 h).
    pub dw_dr_error: f64,
    /// max |lap - FD(W'' + (D-1)/r W')| / max |FD| over the same r.
    pub laplacian_error: f64,
    /// Whether the kernel declares its Laplacian to be the true Laplacian of its W.
    pub laplacian_declared_exact: bool,
}

/// One lattice measurement (dx = 1, so h = h/dx).
#[derive(Debug, Clone, Serialize)]
pub struct LatticeFigures {
    /// Which kernel.
    pub kernel: KernelName,
    /// 2 or 3.
    pub dim: usize,
    /// Support radius over lattice spacing.
    pub h_over_dx: f64,
    /// `sum_j V W(r_ij)` including self (ideally 1; infinite for the viscosity kernel,
    /// whose W(0) is).
    pub lattice_sum: f64,
    /// Diagonal of `sum_j V (x_j - x_i) (x) grad_i W_ij` (ideally 1; equal on every axis by
    /// the lattice's symmetry).
    pub gradient_moment: f64,
    /// Neighbours with 0 < r < h.
    pub neighbours: usize,
    /// `V W(0)`: the self contribution `m W(0)` relative to rho0 at the mass `rho0 dx^D`
    /// (at the lattice mass it is this over `lattice_sum`).
    pub self_ratio: f64,
}

/// Everything the kernel check measured.
#[derive(Debug, Clone)]
pub struct KernelCheck {
    /// (a) and (b) for every kernel and dimension.
    pub continuous: Vec<ContinuousFigures>,
    /// (c) for every kernel, dimension and h/dx.
    pub lattice: Vec<LatticeFigures>,
}

impl KernelCheck {
    /// The lattice figures of `kernel` in `dim` dimensions at the h/dx nearest `h_over_dx`.
    pub fn lattice_at(
        &self,
        kernel: KernelName,
        dim: usize,
        h_over_dx: f64,
    ) -> Option<&LatticeFigures> {
        self.lattice
            .iter()
            .filter(|l| l.kernel == kernel && l.dim == dim)
            .min_by(|a, b| {
                (a.h_over_dx - h_over_dx)
                    .abs()
                    .total_cmp(&(b.h_over_dx - h_over_dx).abs())
            })
    }
}

/// Runs the whole check for every kernel in 2D and 3D.
pub fn run(config: &KernelCheckConfig, progress: &Progress) -> KernelCheck {
    progress.set_length((KernelName::ALL.len() * 2 * (config.h_over_dx.len() + 1)) as u64);
    let mut check = KernelCheck {
        continuous: Vec::new(),
        lattice: Vec::new(),
    };
    for kernel in KernelName::ALL {
        run_kernel::<DVec2>(kernel, config, progress, &mut check);
        run_kernel::<DVec3>(kernel, config, progress, &mut check);
    }
    check
}

fn run_kernel<V: Vector>(
    kernel: KernelName,
    config: &KernelCheckConfig,
    progress: &Progress,
    check: &mut KernelCheck,
) {
    check
        .continuous
        .push(kernel.visit::<V, _>(1.0, Continuous(kernel)));
    progress.inc(1);
    for &h_over_dx in &config.h_over_dx {
        check
            .lattice
            .push(kernel.visit::<V, _>(h_over_dx, LatticeSums(kernel)));
        progress.inc(1);
    }
}

/// Visits a kernel to compute its continuous figures.
struct Continuous(KernelName);

impl<V: Vector> KernelVisitor<V> for Continuous {
    type Output = ContinuousFigures;
    fn visit<K: Kernel<V>>(self, k: K) -> ContinuousFigures {
        continuous_figures::<V, K>(&k, self.0)
    }
}

/// Visits a kernel to compute its lattice figures with dx = 1 (so h/dx = its support).
struct LatticeSums(KernelName);

impl<V: Vector> KernelVisitor<V> for LatticeSums {
    type Output = LatticeFigures;
    fn visit<K: Kernel<V>>(self, k: K) -> LatticeFigures {
        lattice_figures::<V, K>(&k, 1.0, self.0)
    }
}

/// (a) and (b) for any kernel, labelled `name` (generic so that deliberately wrong kernels
/// can be checked too).
pub fn continuous_figures<V: Vector, K: Kernel<V>>(k: &K, name: KernelName) -> ContinuousFigures {
    ContinuousFigures {
        kernel: name,
        dim: V::DIM,
        integral: integral::<V, K>(k),
        dw_dr_error: dw_dr_error::<V, K>(k),
        laplacian_error: laplacian_error::<V, K>(k),
        laplacian_declared_exact: k.laplacian_is_exact(),
    }
}

/// `integral_0^h W(r) S_D r^(D-1) dr` with S_2 = 2 pi, S_3 = 4 pi (the surface of the unit
/// sphere), by 16 panels of 8-point Gauss-Legendre: exact for polynomials of degree 15 on
/// each panel, and the only break point of any kernel here (h/2) is a panel edge.
pub fn integral<V: Vector, K: Kernel<V>>(k: &K) -> f64 {
    let h = k.support();
    let surface = if V::DIM == 2 { 2.0 * PI } else { 4.0 * PI };
    let rule = gauss_legendre(8);
    integrate(
        |r| k.w(r) * surface * r.powi(V::DIM as i32 - 1),
        0.0,
        h,
        16,
        &rule,
    )
}

fn derivative_samples(h: f64) -> impl Iterator<Item = f64> {
    (0..DERIVATIVE_SAMPLES)
        .map(move |k| (0.05 + 0.9 * (k as f64 + 0.5) / DERIVATIVE_SAMPLES as f64) * h)
}

/// `max_r |a(r) - b(r)| / max_r |b(r)|`: an error relative to the curve's scale, so that zero
/// crossings of b do not blow it up.
fn scaled_max_error(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (diff, scale) = pairs.fold((0.0_f64, 0.0_f64), |(d, s), (a, b)| {
        (d.max((a - b).abs()), s.max(b.abs()))
    });
    diff / scale
}

/// (b) `dW/dr` against the fourth-order central difference of W.
pub fn dw_dr_error<V: Vector, K: Kernel<V>>(k: &K) -> f64 {
    let d = FD_STEP * k.support();
    scaled_max_error(
        derivative_samples(k.support()).map(|r| (k.dw_dr(r), first_derivative(|s| k.w(s), r, d))),
    )
}

/// (b) the Laplacian against `W'' + (D-1)/r W'` with both derivatives differenced from W.
pub fn laplacian_error<V: Vector, K: Kernel<V>>(k: &K) -> f64 {
    let d = FD_STEP * k.support();
    let radial_terms = V::DIM as f64 - 1.0;
    scaled_max_error(derivative_samples(k.support()).map(|r| {
        let w = |s| k.w(s);
        let fd = second_derivative(w, r, d) + radial_terms / r * first_derivative(w, r, d);
        (k.laplacian(r), fd)
    }))
}

/// (c) the lattice sums around the particle at the origin of an infinite lattice of spacing
/// `dx`, labelled `name`.
pub fn lattice_figures<V: Vector, K: Kernel<V>>(
    k: &K,
    dx: f64,
    name: KernelName,
) -> LatticeFigures {
    LatticeFigures {
        kernel: name,
        dim: V::DIM,
        h_over_dx: k.support() / dx,
        lattice_sum: lattice_sum(k, dx),
        gradient_moment: gradient_moment(k, dx),
        neighbours: neighbour_count::<V>(k.support(), dx),
        self_ratio: dx.powi(V::DIM as i32) * k.w(0.0),
    }
}
