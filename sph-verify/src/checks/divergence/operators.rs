//! The SPH gradient and divergence operators under test, each with a kernel's gradient
//! `gradW_ij = grad_i W(x_i - x_j)`, `V_j = m_j / rho_j`, sums over the neighbours j != i
//! (the wall particles included).
//!
//! Gradients of a scalar f:
//! - basic `sum_j V_j f_j gradW_ij`;
//! - difference `sum_j V_j (f_j - f_i) gradW_ij`;
//! - form A `rho_i sum_j m_j (f_i/rho_i^2 + f_j/rho_j^2) gradW_ij`;
//! - mean-pressure `rho_i sum_j m_j (f_i + f_j)/(2 rho_i rho_j) gradW_ij` (the notes' form B);
//! - pressure-sum, the same without the 1/2, `sum_j V_j (f_i + f_j) gradW_ij`;
//! - corrected: the difference form with the renormalised kernel gradient
//!   `L_i gradW_ij`, `L_i = M_i^-T`, `M_i = sum_j V_j (x_j - x_i) (x) gradW_ij` (Bonet & Lok
//!   1999; the form SPHinXsys and TrixiParticles use): exact for a linear field, since the
//!   difference form of `f = g . x` is `M_i^T g`.
//!
//! The pressure forms are written as gradients, the accelerations of the engine being
//! `-(1/rho_i)` times them. Divergences of a vector field u, the same family:
//! - basic `sum_j V_j u_j . gradW_ij`;
//! - difference `sum_j V_j (u_j - u_i) . gradW_ij`;
//! - continuity `(1/rho_i) sum_j m_j (u_j - u_i) . gradW_ij` (the continuity equation's
//!   `-(1/rho) d rho/dt`);
//! - form A `rho_i sum_j m_j (u_i/rho_i^2 + u_j/rho_j^2) . gradW_ij`;
//! - mean-pressure `sum_j m_j (u_i + u_j)/(2 rho_j) . gradW_ij`, pressure-sum without the 1/2;
//! - corrected `sum_j V_j (u_j - u_i) . L_i gradW_ij` (the trace of the corrected velocity
//!   gradient).
//!
//! Adjoint pairs in the inner product `<a, b> = sum_i V_i a_i b_i` (used by the projection,
//! where `L = D G` must be symmetric): `<u, G f> = -<f, D u>` holds for (gradient basic,
//! divergence basic), (difference, pressure-sum), (pressure-sum, difference) and (form A,
//! continuity), by the antisymmetry `gradW_ji = -gradW_ij` (swap i and j in the double sum).

use super::particles::ParticleSet;
use crate::parallel;
use serde::Serialize;
use sph_core::Vector;
use sph_core::kernels::Kernel;

/// A gradient operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Gradient {
    /// `sum_j V_j f_j gradW_ij`.
    #[serde(rename = "basic")]
    Basic,
    /// `sum_j V_j (f_j - f_i) gradW_ij`.
    #[serde(rename = "difference")]
    Difference,
    /// `rho_i sum_j m_j (f_i/rho_i^2 + f_j/rho_j^2) gradW_ij`.
    #[serde(rename = "form_a")]
    FormA,
    /// `rho_i sum_j m_j (f_i + f_j)/(2 rho_i rho_j) gradW_ij`.
    #[serde(rename = "mean_pressure")]
    MeanPressure,
    /// `rho_i sum_j m_j (f_i + f_j)/(rho_i rho_j) gradW_ij`.
    #[serde(rename = "pressure_sum")]
    PressureSum,
    /// The difference form with the kernel gradient renormalised by `M_i^-T`.
    #[serde(rename = "corrected")]
    Corrected,
}

impl Gradient {
    /// Every gradient operator, in report order.
    pub const ALL: [Gradient; 6] = [
        Gradient::Basic,
        Gradient::Difference,
        Gradient::FormA,
        Gradient::MeanPressure,
        Gradient::PressureSum,
        Gradient::Corrected,
    ];

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Gradient::Basic => "basic",
            Gradient::Difference => "difference",
            Gradient::FormA => "form_a",
            Gradient::MeanPressure => "mean_pressure",
            Gradient::PressureSum => "pressure_sum",
            Gradient::Corrected => "corrected",
        }
    }

    /// Form A, mean-pressure or pressure-sum: the engine's pressure symmetrisations.
    pub fn is_pressure_form(self) -> bool {
        matches!(
            self,
            Gradient::FormA | Gradient::MeanPressure | Gradient::PressureSum
        )
    }

    /// The weight of `gradW_ij` (or of `L_i gradW_ij`) in the sum.
    #[inline]
    fn weight(self, set: &Sums, i: usize, j: usize, f: &[f64]) -> f64 {
        let (m, rho_i, rho_j) = (set.mass, set.density[i], set.density[j]);
        match self {
            Gradient::Basic => set.volume[j] * f[j],
            Gradient::Difference | Gradient::Corrected => set.volume[j] * (f[j] - f[i]),
            Gradient::FormA => rho_i * m * (f[i] / (rho_i * rho_i) + f[j] / (rho_j * rho_j)),
            Gradient::MeanPressure => m * (f[i] + f[j]) / (2.0 * rho_j),
            Gradient::PressureSum => m * (f[i] + f[j]) / rho_j,
        }
    }
}

/// A divergence operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Divergence {
    /// `sum_j V_j u_j . gradW_ij`.
    #[serde(rename = "basic")]
    Basic,
    /// `sum_j V_j (u_j - u_i) . gradW_ij`.
    #[serde(rename = "difference")]
    Difference,
    /// `(1/rho_i) sum_j m_j (u_j - u_i) . gradW_ij`.
    #[serde(rename = "continuity")]
    Continuity,
    /// `rho_i sum_j m_j (u_i/rho_i^2 + u_j/rho_j^2) . gradW_ij`.
    #[serde(rename = "form_a")]
    FormA,
    /// `sum_j m_j (u_i + u_j)/(2 rho_j) . gradW_ij`.
    #[serde(rename = "mean_pressure")]
    MeanPressure,
    /// `sum_j m_j (u_i + u_j)/rho_j . gradW_ij`.
    #[serde(rename = "pressure_sum")]
    PressureSum,
    /// `sum_j V_j (u_j - u_i) . L_i gradW_ij`.
    #[serde(rename = "corrected")]
    Corrected,
}

impl Divergence {
    /// Every divergence operator, in report order.
    pub const ALL: [Divergence; 7] = [
        Divergence::Basic,
        Divergence::Difference,
        Divergence::Continuity,
        Divergence::FormA,
        Divergence::MeanPressure,
        Divergence::PressureSum,
        Divergence::Corrected,
    ];

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Divergence::Basic => "basic",
            Divergence::Difference => "difference",
            Divergence::Continuity => "continuity",
            Divergence::FormA => "form_a",
            Divergence::MeanPressure => "mean_pressure",
            Divergence::PressureSum => "pressure_sum",
            Divergence::Corrected => "corrected",
        }
    }

    /// Form A, mean-pressure or pressure-sum, the divergences of the pressure forms' family.
    pub fn is_pressure_form(self) -> bool {
        matches!(
            self,
            Divergence::FormA | Divergence::MeanPressure | Divergence::PressureSum
        )
    }

    /// The term of pair (i, j) that multiplies `gradW_ij` (or `L_i gradW_ij`) in a dot
    /// product.
    #[inline]
    fn term<V: Vector>(self, set: &Sums, i: usize, j: usize, u: &[V]) -> V {
        let (m, rho_i, rho_j) = (set.mass, set.density[i], set.density[j]);
        match self {
            Divergence::Basic => u[j] * set.volume[j],
            Divergence::Difference | Divergence::Corrected => (u[j] - u[i]) * set.volume[j],
            Divergence::Continuity => (u[j] - u[i]) * (m / rho_i),
            Divergence::FormA => {
                (u[i] * (1.0 / (rho_i * rho_i)) + u[j] * (1.0 / (rho_j * rho_j))) * (rho_i * m)
            }
            Divergence::MeanPressure => (u[i] + u[j]) * (m / (2.0 * rho_j)),
            Divergence::PressureSum => (u[i] + u[j]) * (m / rho_j),
        }
    }
}

/// The particle data the sums read: a view of a [`ParticleSet`].
struct Sums<'a> {
    mass: f64,
    density: &'a [f64],
    volume: &'a [f64],
}

impl<'a> Sums<'a> {
    fn of<V: Vector>(set: &'a ParticleSet<V>) -> Self {
        Self {
            mass: set.mass,
            density: &set.density,
            volume: &set.volume,
        }
    }
}

/// A D x D matrix (D <= 3) stored as 3 x 3, row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Matrix(pub [[f64; 3]; 3]);

impl Matrix {
    const ZERO: Self = Self([[0.0; 3]; 3]);
    const NAN: Self = Self([[f64::NAN; 3]; 3]);

    /// `M v` on the first D components.
    #[inline]
    pub fn apply<V: Vector>(&self, v: V) -> V {
        V::from_fn(|a| (0..V::DIM).map(|b| self.0[a][b] * v.component(b)).sum())
    }

    /// `M^-T` of the leading D x D block, NaN everywhere if it is singular.
    pub fn inverse_transpose(&self, dim: usize) -> Self {
        let m = &self.0;
        let det = match dim {
            2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
            _ => (0..3).map(|c| m[0][c] * cofactor(m, 0, c)).sum(),
        };
        if !det.is_normal() {
            return Self::NAN;
        }
        let mut inverse_t = Self::ZERO;
        for (r, row) in inverse_t.0.iter_mut().enumerate().take(dim) {
            for (c, entry) in row.iter_mut().enumerate().take(dim) {
                // (M^-1)^T_rc = (M^-1)_cr = cofactor(r, c) / det.
                *entry = match dim {
                    2 => [[m[1][1], -m[1][0]], [-m[0][1], m[0][0]]][r][c],
                    _ => cofactor(m, r, c),
                } / det;
            }
        }
        inverse_t
    }
}

/// The (r, c) cofactor of a 3 x 3 matrix.
fn cofactor(m: &[[f64; 3]; 3], r: usize, c: usize) -> f64 {
    let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
    let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
    m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]
}

/// Calls `f(j, r_ij, gradW_ij)` for every neighbour j != i of fluid particle i.
#[inline]
fn for_each_gradient<V: Vector, K: Kernel<V>>(
    set: &ParticleSet<V>,
    kernel: &K,
    i: usize,
    mut f: impl FnMut(usize, V, V),
) {
    set.grid.for_each_neighbour(i, |j, r_ij, r2| {
        if j != i {
            f(j, r_ij, kernel.grad_w_at(r_ij, r2.sqrt()));
        }
    });
}

/// The renormalisation `L_i = M_i^-T` of every fluid particle (NaN where `M_i` is singular).
pub fn corrections<V: Vector, K: Kernel<V>>(set: &ParticleSet<V>, kernel: &K) -> Vec<Matrix> {
    parallel::map(set.fluid, |i| {
        let mut moment = Matrix::ZERO;
        for_each_gradient(set, kernel, i, |j, r_ij, grad| {
            // x_j - x_i = -r_ij.
            for a in 0..V::DIM {
                for b in 0..V::DIM {
                    moment.0[a][b] -= set.volume[j] * r_ij.component(a) * grad.component(b);
                }
            }
        });
        moment.inverse_transpose(V::DIM)
    })
}

/// The gradient `op` of `f` (given at every particle) at every fluid particle; `correction`
/// from [`corrections`] (read by [`Gradient::Corrected`] only).
pub fn gradient<V: Vector, K: Kernel<V>>(
    set: &ParticleSet<V>,
    kernel: &K,
    op: Gradient,
    f: &[f64],
    correction: &[Matrix],
) -> Vec<V> {
    let sums = Sums::of(set);
    parallel::map(set.fluid, |i| {
        let mut sum = V::ZERO;
        for_each_gradient(set, kernel, i, |j, _, grad| {
            sum += grad * op.weight(&sums, i, j, f);
        });
        match op {
            Gradient::Corrected => correction[i].apply(sum),
            _ => sum,
        }
    })
}

/// The divergence `op` of `u` (given at every particle) at every fluid particle.
pub fn divergence<V: Vector, K: Kernel<V>>(
    set: &ParticleSet<V>,
    kernel: &K,
    op: Divergence,
    u: &[V],
    correction: &[Matrix],
) -> Vec<f64> {
    let sums = Sums::of(set);
    parallel::map(set.fluid, |i| {
        let mut sum = 0.0;
        for_each_gradient(set, kernel, i, |j, _, grad| {
            let grad = match op {
                Divergence::Corrected => correction[i].apply(grad),
                _ => grad,
            };
            sum += op.term(&sums, i, j, u).dot(grad);
        });
        sum
    })
}
