//! Linear moving-least-squares (MLS) fits: the value at a point x0 of the weighted
//! least-squares plane through nearby values `f_j` at `x_j` with weights `w_j`,
//!
//! `min_(a, b) sum_j w_j (f_j - a - b . (r_j - r_mean))^2`,  `r_j = (x_j - x0) / h`,
//!
//! which reproduces every linear field exactly, where the weighted (Shepard) mean
//! `f_mean = sum_j w_j f_j / sum_j w_j` reproduces constants only (Liu & Liu, "Smoothed
//! particle hydrodynamics (SPH): an overview and recent developments", Arch. Comput. Methods
//! Eng. 17 (2010), section 4.2). About the weighted mean position `r_mean` the constant and
//! the slope decouple: `a = f_mean`, and the slope solves `C b = sum_j w_j (f_j - f_mean)
//! (r_j - r_mean) / sum_j w_j` with the weighted covariance C of the positions. The value at
//! x0 is `f_mean - b . r_mean`.
//!
//! **Directions the positions do not determine.** C is inverted only on its eigendirections
//! `e_k` along which x0 lies within [`MAX_REACH`] spreads of the mean position,
//! `|r_mean . e_k| <= MAX_REACH sqrt(lambda_k)` (and `lambda_k > 1e-12`, the round-off of a
//! zero spread); along the others the slope is 0 and the fit is the mean there (a
//! pseudo-inverse). So a fit over one lattice row, as a wall particle's first layer sees at
//! h = 2 dx, is linear along the row and constant across it; a fit over a single point is
//! that point's value; and a fit about a point among its neighbours (`r_mean` near 0) is
//! linear in every direction they span.
//!
//! The value is linear in the `f_j`: `sum_j w_j (c . B_j) f_j` with `B_j = [1, r_j]`
//! ([`LinearWeights`]), which is how a solve that updates the values applies the fit again.

use crate::Vector;

/// How far, in spreads of the positions, a fit may carry its slope from their mean to x0.
/// A slope fitted over spread sigma carries a noise delta in the values as `delta / sigma`,
/// so a value extrapolated a distance d from the mean carries about `(d / sigma) delta`: at
/// most 5 delta here. For a wall particle of the first layer (d about dx, Wendland C2) the
/// fluid rows above it give `d / sigma` = 4.0 at h = 3 dx (fitted across) and 6.9 at
/// h = 2.6 dx (not); a single row perturbed by a few per cent of dx gives about 30 (not).
pub(crate) const MAX_REACH: f64 = 5.0;

/// The sums of one linear fit about x0: `sum w`, `sum w r`, `sum w r r^T`, `sum w f` and
/// `sum w f r` (r in units of h).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinearFit {
    weight: f64,
    position: [f64; 3],
    second: [[f64; 3]; 3],
    value: f64,
    value_position: [f64; 3],
    /// D.
    dim: usize,
    /// 1/h, the scale of the basis.
    inv_h: f64,
}

impl LinearFit {
    /// An empty fit in `V::DIM` dimensions, its basis scaled by `h`.
    pub(crate) fn new<V: Vector>(h: f64) -> Self {
        Self {
            weight: 0.0,
            position: [0.0; 3],
            second: [[0.0; 3]; 3],
            value: 0.0,
            value_position: [0.0; 3],
            dim: V::DIM,
            inv_h: 1.0 / h,
        }
    }

    /// Adds point j: its weight `w_j`, its offset `x_j - x0` and its value `f_j`.
    #[inline]
    pub(crate) fn add<V: Vector>(&mut self, w: f64, offset: V, value: f64) {
        let r = scaled(offset, self.inv_h);
        self.weight += w;
        self.value += w * value;
        for a in 0..self.dim {
            self.position[a] += w * r[a];
            self.value_position[a] += w * value * r[a];
            for b in 0..self.dim {
                self.second[a][b] += w * r[a] * r[b];
            }
        }
    }

    /// The sum of the weights.
    pub(crate) fn weight(&self) -> f64 {
        self.weight
    }

    /// The fit's value at x0 (0 with no weight).
    pub(crate) fn value(&self) -> f64 {
        if self.weight <= 0.0 {
            return 0.0;
        }
        let (mean, inverse) = self.moments();
        let f_mean = self.value / self.weight;
        let mut slope_rhs = [0.0; 3];
        for a in 0..self.dim {
            slope_rhs[a] = self.value_position[a] / self.weight - f_mean * mean[a];
        }
        let slope = apply(&inverse, &slope_rhs, self.dim);
        f_mean - dot(&slope, &mean, self.dim)
    }

    /// The weights of the value, for values given later: see [`LinearWeights`].
    pub(crate) fn weights(&self) -> LinearWeights {
        if self.weight <= 0.0 {
            return self.mean_weights();
        }
        // value = sum_j (w_j / W) (1 - (C^+ r_mean) . (r_j - r_mean)) f_j
        let (mean, inverse) = self.moments();
        let pulled = apply(&inverse, &mean, self.dim);
        let mut c = [0.0; 4];
        c[0] = (1.0 + dot(&pulled, &mean, self.dim)) / self.weight;
        for a in 0..self.dim {
            c[a + 1] = -pulled[a] / self.weight;
        }
        LinearWeights {
            c,
            inv_h: self.inv_h,
        }
    }

    /// The weights of the weighted mean (zeroth order), all 0 with no weight.
    pub(crate) fn mean_weights(&self) -> LinearWeights {
        let c0 = if self.weight > 0.0 {
            1.0 / self.weight
        } else {
            0.0
        };
        LinearWeights {
            c: [c0, 0.0, 0.0, 0.0],
            inv_h: self.inv_h,
        }
    }

    /// `r_mean` and the pseudo-inverse of the covariance C (see the [module
    /// documentation](self)).
    fn moments(&self) -> ([f64; 3], [[f64; 3]; 3]) {
        let mean = self.position.map(|x| x / self.weight);
        let mut covariance = [[0.0; 3]; 3];
        for a in 0..self.dim {
            for b in 0..self.dim {
                covariance[a][b] = self.second[a][b] / self.weight - mean[a] * mean[b];
            }
        }
        (mean, pseudo_inverse(covariance, &mean, self.dim))
    }
}

/// The fit of a [`LinearFit`]'s positions as weights: its value is `sum_j weight(w_j,
/// x_j - x0) f_j` for any values `f_j` at those positions.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LinearWeights {
    /// The coefficients of `[1, r_j]`.
    c: [f64; 4],
    /// 1/h.
    inv_h: f64,
}

impl LinearWeights {
    /// The weight of point j in the value: `w_j c . [1, r_j]`.
    #[inline]
    pub(crate) fn weight<V: Vector>(&self, w: f64, offset: V) -> f64 {
        let r = scaled(offset, self.inv_h);
        w * (self.c[0] + (0..V::DIM).map(|a| self.c[a + 1] * r[a]).sum::<f64>())
    }
}

/// `offset / h` in three entries (zero-padded).
#[inline]
fn scaled<V: Vector>(offset: V, inv_h: f64) -> [f64; 3] {
    let mut r = [0.0; 3];
    for (axis, r) in r.iter_mut().enumerate().take(V::DIM) {
        *r = offset.component(axis) * inv_h;
    }
    r
}

fn dot(a: &[f64; 3], b: &[f64; 3], n: usize) -> f64 {
    (0..n).map(|k| a[k] * b[k]).sum()
}

fn apply(m: &[[f64; 3]; 3], v: &[f64; 3], n: usize) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (a, out) in out.iter_mut().enumerate().take(n) {
        *out = dot(&m[a], v, n);
    }
    out
}

/// The inverse of the symmetric `n x n` (n <= 3) covariance `m` on the eigendirections
/// that determine the fit at x0 (see the [module documentation](self)), `sum_k e_k e_k^T /
/// lambda_k`, by cyclic Jacobi rotations (Golub & Van Loan, "Matrix Computations", 4th ed.,
/// section 8.5), which converge quadratically; 50 sweeps is far more than a 3 x 3 needs.
fn pseudo_inverse(mut m: [[f64; 3]; 3], mean: &[f64; 3], n: usize) -> [[f64; 3]; 3] {
    let mut vectors = [[0.0; 3]; 3];
    for (k, row) in vectors.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    for _ in 0..50 {
        let off: f64 = (0..n)
            .flat_map(|p| (p + 1..n).map(move |q| (p, q)))
            .map(|(p, q)| m[p][q] * m[p][q])
            .sum();
        if off <= 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if m[p][q] == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // Columns (m J), then rows (J^T m), then the eigenvectors (v J).
                for row in m.iter_mut().take(n) {
                    let (kp, kq) = (row[p], row[q]);
                    row[p] = c * kp - s * kq;
                    row[q] = s * kp + c * kq;
                }
                let (rp, rq) = (m[p], m[q]);
                for (k, (a, b)) in rp.iter().zip(&rq).enumerate().take(n) {
                    m[p][k] = c * a - s * b;
                    m[q][k] = s * a + c * b;
                }
                for row in vectors.iter_mut().take(n) {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut inverse = [[0.0; 3]; 3];
    for k in 0..n {
        let lambda = m[k][k];
        let reach: f64 = (0..n).map(|a| mean[a] * vectors[a][k]).sum();
        if lambda <= 1e-12 || reach * reach > MAX_REACH * MAX_REACH * lambda {
            continue;
        }
        for a in 0..n {
            for b in 0..n {
                inverse[a][b] += vectors[a][k] * vectors[b][k] / lambda;
            }
        }
    }
    inverse
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    /// A symmetric 3 x 3 matrix of full rank (eigenvalues 1, 2 and 4 in a rotated frame) is
    /// inverted to round-off about x0 at the mean; with x0 more than [`MAX_REACH`] spreads
    /// off the mean along the second eigendirection, the inverse on the other two.
    #[test]
    fn the_pseudo_inverse_inverts_the_determined_directions_only() {
        let (c, s) = (0.6f64, 0.8f64);
        let frame = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let matrix = |lambda: [f64; 3]| {
            let mut m = [[0.0; 3]; 3];
            for a in 0..3 {
                for b in 0..3 {
                    m[a][b] = (0..3).map(|k| frame[a][k] * lambda[k] * frame[b][k]).sum();
                }
            }
            m
        };
        let full = pseudo_inverse(matrix([1.0, 2.0, 4.0]), &[0.0; 3], 3);
        let want = matrix([1.0, 0.5, 0.25]);
        // The second eigenvector is (-s, c, 0): x0 at 0.8 along it, spread 0.1 (8 spreads).
        let off = [-s * 0.8, c * 0.8, 0.0];
        let partial = pseudo_inverse(matrix([1.0, 1e-2, 4.0]), &off, 3);
        let want_partial = matrix([1.0, 0.0, 0.25]);
        for a in 0..3 {
            for b in 0..3 {
                assert!((full[a][b] - want[a][b]).abs() < 1e-14, "{full:?}");
                assert!(
                    (partial[a][b] - want_partial[a][b]).abs() < 1e-14,
                    "{partial:?}"
                );
            }
        }
    }

    /// Points on one side of x0 only (an extrapolation, as at a wall particle), uneven
    /// weights: the fit and its weights give a linear field's value at x0 to round-off
    /// (values of order 10, a dozen terms: 1e-12), and the weighted mean misses it by the
    /// field's slope times the mean offset (the control: measured 0.34).
    #[test]
    fn a_linear_field_is_extrapolated_exactly_and_the_mean_is_not() {
        let field = |x: DVec3| 3.0 + 2.0 * x.x - 1.5 * x.y + 0.5 * x.z;
        let x0 = DVec3::new(0.1, -0.2, 0.3);
        let (mut fit, mut points) = (LinearFit::new::<DVec3>(0.5), Vec::new());
        for k in 0..12 {
            let k = f64::from(k);
            let x = x0 + DVec3::new(0.1 * (k % 3.0), 0.2 + 0.05 * k, 0.1 * (k % 4.0));
            let w = 1.0 / (1.0 + k);
            fit.add(w, x - x0, field(x));
            points.push((w, x));
        }
        let weights = fit.weights();
        let weighted: f64 = points
            .iter()
            .map(|&(w, x)| weights.weight(w, x - x0) * field(x))
            .sum();
        assert!((fit.value() - field(x0)).abs() < 1e-12, "{}", fit.value());
        assert!((weighted - field(x0)).abs() < 1e-12, "{weighted}");
        let mean = fit.value / fit.weight();
        assert!(
            (mean - field(x0)).abs() > 0.3,
            "the mean {mean} reads the field"
        );
    }

    /// Points on a line off x0: the fit is linear along it and the mean across it; a
    /// single point gives its value; no point gives 0.
    #[test]
    fn a_row_is_fitted_along_and_not_across() {
        let field = |x: DVec2| 1.0 + 4.0 * x.x + 7.0 * x.y;
        let mut fit = LinearFit::new::<DVec2>(1.0);
        let row: Vec<DVec2> = (0..4)
            .map(|k| DVec2::new(0.3 * f64::from(k) - 0.2, 0.5))
            .collect();
        for (k, &x) in row.iter().enumerate() {
            fit.add(1.0 + k as f64, x, field(x));
        }
        // Along the row the fit is exact; across it, it is the row's value at x = 0.
        let want = field(DVec2::new(0.0, 0.5));
        assert!(
            (fit.value() - want).abs() < 1e-13,
            "{} against {want}",
            fit.value()
        );
        let w = fit.weights();
        let weighted: f64 = row
            .iter()
            .enumerate()
            .map(|(k, &x)| w.weight(1.0 + k as f64, x) * field(x))
            .sum();
        assert!((weighted - want).abs() < 1e-13, "{weighted}");
        let mut single = LinearFit::new::<DVec2>(1.0);
        single.add(2.0, DVec2::new(0.4, 0.1), 5.0);
        assert!((single.value() - 5.0).abs() < 1e-15);
        assert_eq!(LinearFit::new::<DVec2>(1.0).value(), 0.0);
    }
}
