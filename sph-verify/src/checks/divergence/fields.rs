//! The analytic fields of the divergence check, with their exact gradients and divergences.
//!
//! With k = 2 pi on the unit square (cube):
//! - `linear`: `f = 2 + 3x - 2y (+ z)`, gradient `(3, -2, 1)`: not zero on the edges, and
//!   not periodic (so it is left out of the periodic runs);
//! - `phi`: `sin kx sin ky (sin kz)`, zero on every edge (the free-surface condition p = 0);
//! - `wave`: `sin k(x + y (+ z))`, the field of P. Negi's pysphApproximator harness;
//! - `u_df`: divergence-free, `(-cos kx sin ky, sin kx cos ky)` in 2D and the Taylor-Green
//!   field `(sin kx cos ky cos kz, cos kx sin ky cos kz, -2 cos kx cos ky sin kz)` in 3D;
//! - `grad_phi`: curl-free, divergence `-D k^2 phi`;
//! - `u_star`: `u_df + grad phi`, the field the projection starts from.
//!
//! The walled projection needs a split whose parts both satisfy the no-flux condition
//! (`u_df . n = 0` and `d phi/dn = 0` on the walls): [`NoFluxSplit`], with wavenumber pi,
//! `phi = cos pi x cos pi y (cos pi z)` and the Taylor-Green field
//! `u_df = (sin pi x cos pi y, -cos pi x sin pi y)` (3D: `(sin cos cos, cos sin cos,
//! -2 cos cos sin)`).

use serde::Serialize;
use sph_core::Vector;
use std::f64::consts::PI;

/// A scalar field and its exact gradient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum ScalarField {
    /// `2 + 3x - 2y (+ z)`.
    #[serde(rename = "linear")]
    Linear,
    /// `sin 2 pi x sin 2 pi y (sin 2 pi z)`.
    #[serde(rename = "phi")]
    Phi,
    /// `sin 2 pi (x + y (+ z))`.
    #[serde(rename = "wave")]
    Wave,
}

/// A vector field and its exact divergence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum VectorField {
    /// Divergence-free.
    #[serde(rename = "u_df")]
    DivergenceFree,
    /// `grad phi`, curl-free.
    #[serde(rename = "grad_phi")]
    GradPhi,
    /// `u_df + grad phi`.
    #[serde(rename = "u_star")]
    Sum,
}

/// The wavenumber of the sine fields on the unit box.
const K: f64 = 2.0 * PI;

impl ScalarField {
    /// Every scalar field, in report order.
    pub const ALL: [ScalarField; 3] = [ScalarField::Linear, ScalarField::Phi, ScalarField::Wave];

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            ScalarField::Linear => "linear",
            ScalarField::Phi => "phi",
            ScalarField::Wave => "wave",
        }
    }

    /// Whether the field is periodic on the unit box (the linear field is not).
    pub fn is_periodic(self) -> bool {
        self != ScalarField::Linear
    }

    /// The value at x.
    pub fn value<V: Vector>(self, x: V) -> f64 {
        match self {
            ScalarField::Linear => {
                let slope = [3.0, -2.0, 1.0];
                2.0 + (0..V::DIM).map(|a| slope[a] * x.component(a)).sum::<f64>()
            }
            ScalarField::Phi => sine_product(x, K, &[false; 3]),
            ScalarField::Wave => (K * (0..V::DIM).map(|a| x.component(a)).sum::<f64>()).sin(),
        }
    }

    /// The exact gradient at x.
    pub fn gradient<V: Vector>(self, x: V) -> V {
        match self {
            ScalarField::Linear => V::from_fn(|a| [3.0, -2.0, 1.0][a]),
            ScalarField::Phi => V::from_fn(|a| {
                let mut cosine = [false; 3];
                cosine[a] = true;
                K * sine_product(x, K, &cosine)
            }),
            ScalarField::Wave => {
                V::splat(K * (K * (0..V::DIM).map(|a| x.component(a)).sum::<f64>()).cos())
            }
        }
    }
}

impl VectorField {
    /// Every vector field, in report order.
    pub const ALL: [VectorField; 3] = [
        VectorField::DivergenceFree,
        VectorField::GradPhi,
        VectorField::Sum,
    ];

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            VectorField::DivergenceFree => "u_df",
            VectorField::GradPhi => "grad_phi",
            VectorField::Sum => "u_star",
        }
    }

    /// The value at x.
    pub fn value<V: Vector>(self, x: V) -> V {
        match self {
            VectorField::DivergenceFree => solenoidal(x, K),
            VectorField::GradPhi => ScalarField::Phi.gradient(x),
            VectorField::Sum => solenoidal(x, K) + ScalarField::Phi.gradient(x),
        }
    }

    /// The exact divergence at x: 0 for `u_df`, `-D k^2 phi` otherwise.
    pub fn divergence<V: Vector>(self, x: V) -> f64 {
        match self {
            VectorField::DivergenceFree => 0.0,
            VectorField::GradPhi | VectorField::Sum => {
                -(V::DIM as f64) * K * K * ScalarField::Phi.value(x)
            }
        }
    }

    /// The scale against which a divergence error is relative where the exact divergence
    /// vanishes (`u_df`): k |u(x)|, the size of the field's velocity gradient.
    pub fn gradient_scale<V: Vector>(self, x: V) -> f64 {
        K * self.value(x).length()
    }
}

/// `prod_a s_a(k x_a)` with `s_a` = cos where `cosine[a]`, sin elsewhere.
fn sine_product<V: Vector>(x: V, k: f64, cosine: &[bool; 3]) -> f64 {
    (0..V::DIM)
        .map(|a| {
            let t = k * x.component(a);
            if cosine[a] { t.cos() } else { t.sin() }
        })
        .product()
}

/// The divergence-free field of the 2 pi fields: `(-cos kx sin ky, sin kx cos ky)` in 2D
/// (the field), the Taylor-Green field in 3D.
fn solenoidal<V: Vector>(x: V, k: f64) -> V {
    if V::DIM == 2 {
        let ((sx, cx), (sy, cy)) = (
            (k * x.component(0)).sin_cos(),
            (k * x.component(1)).sin_cos(),
        );
        V::from_fn(|a| [-cx * sy, sx * cy][a])
    } else {
        taylor_green(x, k)
    }
}

/// The Taylor-Green field `(sin kx cos ky, -cos kx sin ky)` (2D) and
/// `(sin kx cos ky cos kz, cos kx sin ky cos kz, -2 cos kx cos ky sin kz)` (3D): divergence-free,
/// and with k = pi without normal flux through the unit box's faces (each component holds the
/// sine of its own coordinate).
fn taylor_green<V: Vector>(x: V, k: f64) -> V {
    let sin_cos = |a: usize| (k * x.component(a)).sin_cos();
    let ((sx, cx), (sy, cy)) = (sin_cos(0), sin_cos(1));
    if V::DIM == 2 {
        V::from_fn(|a| [sx * cy, -cx * sy][a])
    } else {
        let (sz, cz) = sin_cos(2);
        V::from_fn(|a| [sx * cy * cz, cx * sy * cz, -2.0 * cx * cy * sz][a])
    }
}

/// The Helmholtz-Hodge split used with walls: `u* = u_df + grad phi` with `u_df . n = 0`
/// and `d phi / dn = 0` on the unit box's faces, so that the no-flux (Neumann) problem has
/// phi as its exact potential.
#[derive(Debug, Clone, Copy)]
pub struct NoFluxSplit;

impl NoFluxSplit {
    /// `phi = prod_a cos(pi x_a)`.
    pub fn phi<V: Vector>(self, x: V) -> f64 {
        (0..V::DIM).map(|a| (PI * x.component(a)).cos()).product()
    }

    /// `grad phi`.
    pub fn grad_phi<V: Vector>(self, x: V) -> V {
        V::from_fn(|a| {
            -PI * (0..V::DIM)
                .map(|b| {
                    let t = PI * x.component(b);
                    if a == b { t.sin() } else { t.cos() }
                })
                .product::<f64>()
        })
    }

    /// `u_df`: the Taylor-Green field at k = pi.
    pub fn u_df<V: Vector>(self, x: V) -> V {
        taylor_green(x, PI)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::glam::{DVec2, DVec3};

    /// Central differences of step e = 1e-5: truncation error (third derivative) e^2 / 6
    /// <= 3 k^3 e^2 / 6 ~ 1.2e-8 for k = 2 pi, round-off |f| 1e-16 / e <= 1e-10; 1e-7
    /// covers both with a margin, and a wrong factor or sign is off by O(1).
    const FD_TOLERANCE: f64 = 1e-7;
    const STEP: f64 = 1e-5;

    fn fd_gradient<V: Vector>(f: impl Fn(V) -> f64, x: V) -> V {
        V::from_fn(|a| {
            let e = V::from_fn(|b| if a == b { STEP } else { 0.0 });
            (f(x + e) - f(x - e)) / (2.0 * STEP)
        })
    }

    fn fd_divergence<V: Vector>(u: impl Fn(V) -> V, x: V) -> f64 {
        (0..V::DIM)
            .map(|a| {
                let e = V::from_fn(|b| if a == b { STEP } else { 0.0 });
                (u(x + e).component(a) - u(x - e).component(a)) / (2.0 * STEP)
            })
            .sum()
    }

    fn check_fields<V: Vector>(x: V) {
        for f in ScalarField::ALL {
            let error = (f.gradient(x) - fd_gradient(|y| f.value(y), x)).length();
            assert!(error < FD_TOLERANCE, "{f:?} at {x:?}: {error}");
        }
        for u in VectorField::ALL {
            let error = (u.divergence(x) - fd_divergence(|y| u.value(y), x)).abs();
            assert!(error < FD_TOLERANCE, "{u:?} at {x:?}: {error}");
        }
        let split = NoFluxSplit;
        let error = (split.grad_phi(x) - fd_gradient(|y| split.phi(y), x)).length();
        assert!(error < FD_TOLERANCE, "no-flux phi: {error}");
        let div = fd_divergence(|y| split.u_df(y), x);
        assert!(div.abs() < FD_TOLERANCE, "no-flux u_df: {div}");
    }

    #[test]
    fn exact_derivatives_match_finite_differences() {
        for x in [[0.13, 0.71, 0.4], [0.5, 0.25, 0.9], [0.97, 0.02, 0.33]] {
            check_fields(DVec2::new(x[0], x[1]));
            check_fields(DVec3::from_array(x));
        }
    }

    #[test]
    fn the_no_flux_split_has_no_normal_flux_on_the_faces() {
        let split = NoFluxSplit;
        for t in [0.1, 0.37, 0.8] {
            for face in [0.0, 1.0] {
                let on_x = DVec3::new(face, t, 0.6);
                let on_z = DVec3::new(t, 0.3, face);
                assert!(split.u_df(on_x).x.abs() < 1e-15 && split.grad_phi(on_x).x.abs() < 1e-15);
                assert!(split.u_df(on_z).z.abs() < 1e-15 && split.grad_phi(on_z).z.abs() < 1e-15);
                let on_y = DVec2::new(t, face);
                assert!(split.u_df(on_y).y.abs() < 1e-15 && split.grad_phi(on_y).y.abs() < 1e-15);
            }
        }
        // The 2 pi split does not (the reason the walled projection uses this one).
        assert!(
            VectorField::DivergenceFree
                .value(DVec2::new(0.0, 0.3))
                .x
                .abs()
                > 0.5
        );
    }
}
