//! The Helmholtz-Hodge projection, the task of Colin, Egli & Lin (2006): given
//! `u* = u_df + grad phi`, solve the SPH Poisson problem `L psi = D u*` and set
//! `u = u* - G psi`, which should be divergence-free and close to `u_df`.
//!
//! **Operators.** D is a divergence of [`operators`](super::operators) and G the gradient
//! paired with it (its negative adjoint in `<a, b> = sum_i V_i a_i b_i`, see
//! [`PAIRINGS`]); L is either
//! - Brookshaw's Laplacian (Brookshaw 1985; Cummins & Rudman 1999, eq. 20)
//!   `(L psi)_i = 2 sum_j V_j (psi_i - psi_j) (r_ij . gradW_ij) / (|r_ij|^2 + 0.01 h^2)`,
//!   symmetric in the V inner product; or
//! - the composition `D G` ([`Laplacian::Composed`]), symmetric because G = -D*, for which
//!   the projected `D u` vanishes to the solver's tolerance. The corrected pair is not
//!   adjoint, so it is run with Brookshaw's Laplacian only.
//!
//! **Solver.** A matrix-free conjugate gradient in the V inner product on `-L` (symmetric
//! positive semi-definite there), written here in a few lines rather than taken from a crate:
//! the operators are neighbour sums, so no matrix is assembled, and the inner product is
//! the one in which they are symmetric, which a general sparse solver would not know. No
//! preconditioner: the iteration counts (a few hundred at N = 64) do not call for one.
//! Stops at a relative residual of [`TOLERANCE`] or after [`MAX_ITERATIONS`].
//!
//! **Boundary conditions** (Bhatia et al. 2013: the split depends on them).
//! - Periodic: psi is fixed up to a constant; the right-hand side is made V-orthogonal to
//!   the constants (the discrete compatibility condition) and psi is compared with phi with
//!   both means removed.
//! - Free surface: `psi = 0` on the first particle row, as projection SPH (Cummins & Rudman
//!   1999; Shao & Lo 2003) sets it on surface particles; the row is taken from the lattice
//!   rather than by a density threshold, so that the detector's error is not in the figures.
//!   phi = sin 2 pi x sin 2 pi y vanishes on the box's edges, so it is the exact potential
//!   (the first row sits dx/2 inside, where phi is O(dx): the condition's own error).
//! - Walls: the no-flux split of [`super::fields::NoFluxSplit`] (the 2 pi pair
//!   has normal flux), D u* with the walls (u* extended to them as in the operator study),
//!   and L and G on the fluid particles alone: a pair that is missing carries no flux, the
//!   discrete Neumann condition `d psi/dn = 0`; compatibility and means as for periodic.

use super::fields::{NoFluxSplit, ScalarField, VectorField};
use super::operators::{Divergence, Gradient, Matrix, corrections, divergence, gradient};
use super::particles::{Boundary, ParticleSet, Region};
use crate::parallel;
use serde::Serialize;
use sph_core::Vector;
use sph_core::kernels::Kernel;

/// Relative residual `||b - A x||_V / ||b||_V` at which the conjugate gradient stops.
pub const TOLERANCE: f64 = 1e-10;
/// Iteration limit of the conjugate gradient.
pub const MAX_ITERATIONS: usize = 20_000;

/// The Laplacian of the Poisson problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Laplacian {
    /// Brookshaw's / Cummins & Rudman's approximate Laplacian.
    #[serde(rename = "brookshaw")]
    Brookshaw,
    /// `D G`, the exact discrete pair.
    #[serde(rename = "composed")]
    Composed,
}

/// (divergence, gradient) pairs: each gradient is minus the adjoint of its divergence,
/// except the corrected pair (which is not adjoint). The mean-pressure gradient is half the
/// pressure-sum gradient, so its pair is the difference divergence too: with Brookshaw's
/// Laplacian it removes only half of grad psi, the factor 1/2 at work.
pub const PAIRINGS: [(Divergence, Gradient); 5] = [
    (Divergence::Continuity, Gradient::FormA),
    (Divergence::Difference, Gradient::PressureSum),
    (Divergence::Difference, Gradient::MeanPressure),
    (Divergence::PressureSum, Gradient::Difference),
    (Divergence::Corrected, Gradient::Corrected),
];

impl Laplacian {
    /// The Laplacians that make a symmetric problem with `pair`.
    pub fn for_pair(pair: (Divergence, Gradient)) -> &'static [Laplacian] {
        match pair.1 {
            Gradient::Corrected => &[Laplacian::Brookshaw],
            _ => &[Laplacian::Brookshaw, Laplacian::Composed],
        }
    }

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Laplacian::Brookshaw => "brookshaw",
            Laplacian::Composed => "composed",
        }
    }
}

/// What a projection achieved, per region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionFigures {
    /// Root mean square of `D u*` (1/s).
    pub div_before: f64,
    /// Root mean square of `D u` after the projection (1/s).
    pub div_after: f64,
    /// `||u - u_df|| / ||u_df||`.
    pub u_error: f64,
    /// `||psi - phi|| / ||phi||` (means removed where psi is fixed up to a constant).
    pub psi_error: f64,
}

/// One projection: its figures per region and the solver's record.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    /// [`ProjectionFigures`] for each of [`Region::ALL`], in order.
    pub regions: Vec<ProjectionFigures>,
    /// Conjugate-gradient iterations.
    pub iterations: usize,
    /// Final relative residual.
    pub residual: f64,
}

/// The exact fields of the projection on `boundary`: (u*, u_df, phi) at x.
fn exact<V: Vector>(boundary: Boundary, x: V) -> (V, V, f64) {
    match boundary {
        Boundary::Walls(_) => {
            let split = NoFluxSplit;
            let u_df = split.u_df(x);
            (u_df + split.grad_phi(x), u_df, split.phi(x))
        }
        _ => (
            VectorField::Sum.value(x),
            VectorField::DivergenceFree.value(x),
            ScalarField::Phi.value(x),
        ),
    }
}

/// Projects u* on `set` with `pair` and `laplacian`, the kernel `kernel` throughout;
/// `sign` is +1, or -1 for the control with the sign of the update flipped,
/// `u = u* + G psi` (flipping G in L too would cancel: psi would change sign with it).
pub fn project<V: Vector, K: Kernel<V>>(
    set: &ParticleSet<V>,
    kernel: &K,
    pair: (Divergence, Gradient),
    laplacian: Laplacian,
    sign: f64,
) -> Projection {
    let boundary = set.layout.boundary;
    let problem = Problem::new(set, kernel, pair, laplacian);
    let u_star = set.vector(|x| exact(boundary, x).0);
    let div_before = problem.outer_divergence(&u_star);
    let mut b: Vec<f64> = div_before.iter().map(|v| -v).collect();
    if problem.fix_mean {
        remove_mean(&mut b, problem.weights());
    }
    let solution = conjugate_gradient(
        |psi| problem.minus_laplacian(psi),
        &b,
        problem.weights(),
        &problem.dirichlet,
    );
    let g = problem.gradient(&solution.x);
    let u: Vec<V> = (0..set.fluid).map(|i| u_star[i] - g[i] * sign).collect();
    let div_after = problem.outer_divergence(&set.extend(&u));
    let mut psi = solution.x;
    let mut phi: Vec<f64> = set.positions[..set.fluid]
        .iter()
        .map(|&x| exact(boundary, x).2)
        .collect();
    if problem.fix_mean {
        remove_mean(&mut psi, problem.weights());
        remove_mean(&mut phi, problem.weights());
    }
    let u_df: Vec<V> = set.positions[..set.fluid]
        .iter()
        .map(|&x| exact(boundary, x).1)
        .collect();
    let regions = Region::ALL
        .iter()
        .map(|&region| {
            let members = set.members(region);
            ProjectionFigures {
                div_before: rms(&div_before, &members),
                div_after: rms(&div_after, &members),
                u_error: relative(&members, |i| {
                    ((u[i] - u_df[i]).length_squared(), u_df[i].length_squared())
                }),
                psi_error: relative(&members, |i| ((psi[i] - phi[i]).powi(2), phi[i] * phi[i])),
            }
        })
        .collect();
    Projection {
        regions,
        iterations: solution.iterations,
        residual: solution.residual,
    }
}

/// The discrete Poisson problem of one projection.
struct Problem<'a, V, K> {
    /// The particles D u* is taken on (walls included).
    outer: &'a ParticleSet<V>,
    /// The particles psi lives on: `outer` without its walls.
    inner: ParticleSet<V>,
    kernel: &'a K,
    pair: (Divergence, Gradient),
    laplacian: Laplacian,
    outer_correction: Vec<Matrix>,
    inner_correction: Vec<Matrix>,
    /// psi = 0 here (the free surface's first row).
    dirichlet: Vec<bool>,
    /// psi is fixed up to a constant (periodic, walls).
    fix_mean: bool,
}

impl<'a, V: Vector, K: Kernel<V>> Problem<'a, V, K> {
    fn new(
        outer: &'a ParticleSet<V>,
        kernel: &'a K,
        pair: (Divergence, Gradient),
        laplacian: Laplacian,
    ) -> Self {
        let boundary = outer.layout.boundary;
        let inner = outer.without_walls();
        let dirichlet = inner
            .sites
            .iter()
            .map(|site| {
                boundary == Boundary::FreeSurface
                    && site.is_in(Region::FirstRow, inner.layout.h_over_dx)
            })
            .collect();
        Self {
            outer_correction: corrections(outer, kernel),
            inner_correction: corrections(&inner, kernel),
            outer,
            inner,
            kernel,
            pair,
            laplacian,
            dirichlet,
            fix_mean: boundary != Boundary::FreeSurface,
        }
    }

    /// The V_i of the unknowns.
    fn weights(&self) -> &[f64] {
        &self.inner.volume
    }

    /// `D u` on the outer set (u given at every particle, walls included).
    fn outer_divergence(&self, u: &[V]) -> Vec<f64> {
        divergence(
            self.outer,
            self.kernel,
            self.pair.0,
            u,
            &self.outer_correction,
        )
    }

    /// `G psi` on the inner set.
    fn gradient(&self, psi: &[f64]) -> Vec<V> {
        gradient(
            &self.inner,
            self.kernel,
            self.pair.1,
            psi,
            &self.inner_correction,
        )
    }

    /// `-L psi`.
    fn minus_laplacian(&self, psi: &[f64]) -> Vec<f64> {
        let l = match self.laplacian {
            Laplacian::Brookshaw => brookshaw(&self.inner, self.kernel, psi),
            Laplacian::Composed => divergence(
                &self.inner,
                self.kernel,
                self.pair.0,
                &self.gradient(psi),
                &self.inner_correction,
            ),
        };
        l.into_iter().map(|v| -v).collect()
    }
}

/// Brookshaw's Laplacian of psi at every particle of `set` (no walls).
fn brookshaw<V: Vector, K: Kernel<V>>(set: &ParticleSet<V>, kernel: &K, psi: &[f64]) -> Vec<f64> {
    let eta2 = 0.01 * set.layout.h() * set.layout.h();
    parallel::map(set.fluid, |i| {
        let mut sum = 0.0;
        set.grid.for_each_neighbour(i, |j, r_ij, r2| {
            if j != i {
                let grad = kernel.grad_w_at(r_ij, r2.sqrt());
                sum += set.volume[j] * (psi[i] - psi[j]) * r_ij.dot(grad) / (r2 + eta2);
            }
        });
        2.0 * sum
    })
}

/// The conjugate gradient's result.
struct Solution {
    x: Vec<f64>,
    iterations: usize,
    residual: f64,
}

/// Solves `A x = b` for a symmetric positive (semi-)definite A in the inner product
/// `<a, b> = sum_i w_i a_i b_i`, with `x_i = 0` where `fixed[i]` (Dirichlet), from x = 0.
fn conjugate_gradient(
    apply: impl Fn(&[f64]) -> Vec<f64>,
    b: &[f64],
    weights: &[f64],
    fixed: &[bool],
) -> Solution {
    let dot =
        |a: &[f64], c: &[f64]| -> f64 { (0..a.len()).map(|i| weights[i] * a[i] * c[i]).sum() };
    let masked = |mut v: Vec<f64>| {
        v.iter_mut()
            .zip(fixed)
            .filter(|(_, f)| **f)
            .for_each(|(v, _)| *v = 0.0);
        v
    };
    let mut x = vec![0.0; b.len()];
    let mut r = masked(b.to_vec());
    let norm_b = dot(&r, &r).sqrt();
    let mut p = r.clone();
    let mut rr = dot(&r, &r);
    let mut iterations = 0;
    while rr.sqrt() > TOLERANCE * norm_b && iterations < MAX_ITERATIONS {
        let ap = masked(apply(&p));
        let alpha = rr / dot(&p, &ap);
        for i in 0..x.len() {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let rr_next = dot(&r, &r);
        let beta = rr_next / rr;
        for i in 0..p.len() {
            p[i] = r[i] + beta * p[i];
        }
        rr = rr_next;
        iterations += 1;
    }
    Solution {
        x,
        iterations,
        residual: if norm_b > 0.0 {
            rr.sqrt() / norm_b
        } else {
            0.0
        },
    }
}

/// Subtracts the V-weighted mean.
fn remove_mean(v: &mut [f64], weights: &[f64]) {
    let mean = v.iter().zip(weights).map(|(v, w)| v * w).sum::<f64>() / weights.iter().sum::<f64>();
    v.iter_mut().for_each(|v| *v -= mean);
}

/// Root mean square of `d` over `members`.
fn rms(d: &[f64], members: &[usize]) -> f64 {
    (members.iter().map(|&i| d[i] * d[i]).sum::<f64>() / members.len() as f64).sqrt()
}

/// `sqrt(sum_i e_i / sum_i r_i)` over `members`, with `(e_i, r_i) = terms(i)`.
fn relative(members: &[usize], terms: impl Fn(usize) -> (f64, f64)) -> f64 {
    let (e, r) = members
        .iter()
        .map(|&i| terms(i))
        .fold((0.0, 0.0), |(e, r), (de, dr)| (e + de, r + dr));
    (e / r).sqrt()
}
