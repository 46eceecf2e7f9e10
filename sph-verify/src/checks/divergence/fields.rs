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
