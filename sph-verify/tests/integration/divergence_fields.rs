//! The divergence check's analytic fields: their exact derivatives against finite differences,
//! and the no-flux split on the faces.

use sph_core::Vector;
use sph_core::glam::{DVec2, DVec3};
use sph_verify::checks::divergence::fields::*;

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
