//! Properties every kernel must have, stamped out for each kernel and dimension by a macro.

use proptest::prelude::*;
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::*;
use std::any::type_name;

/// Round-off allowance for comparing two evaluations of the same closed form.
const ROUND_OFF: f64 = 1e-12;

macro_rules! kernel_properties {
    ($($name:ident: $kernel:ty, $vec:ty;)*) => {$(
        mod $name {
            use super::*;

            proptest! {
                #[test]
                fn non_negative_inside_and_zero_outside(h in 0.01f64..10.0, q in 0.0f64..2.0) {
                    let k = <$kernel>::new(h);
                    let w = k.w(q * h);
                    if q >= 1.0 {
                        prop_assert_eq!(w, 0.0);
                        prop_assert_eq!(k.dw_dr(q * h), 0.0);
                        prop_assert_eq!(k.laplacian(q * h), 0.0);
                    } else {
                        prop_assert!(w >= 0.0, "W({q} h) = {w} < 0");
                        prop_assert!(k.dw_dr(q * h) <= 0.0, "W must not increase with r");
                    }
                }

                #[test]
                fn gradient_is_radial_antisymmetric_and_matches_dw_dr(
                    h in 0.01f64..10.0,
                    dir in prop::array::uniform3(-1.0f64..1.0),
                    q in 0.01f64..0.99,
                ) {
                    let k = <$kernel>::new(h);
                    let dir = <$vec as Vector>::from_fn(|i| dir[i]);
                    prop_assume!(dir.length() > 1e-3);
                    let r_ij = dir * (q * h / dir.length());
                    let g = k.grad_w(r_ij);
                    let expected = r_ij * (k.dw_dr(r_ij.length()) / r_ij.length());
                    prop_assert!((g - expected).length() <= ROUND_OFF * expected.length());
                    prop_assert_eq!(k.grad_w(-r_ij), -g);
                    // W decreases outwards, so grad_i W points from i towards j: against r_ij.
                    prop_assert!(g.dot(r_ij) <= 0.0);
                    prop_assert_eq!(k.grad_i(r_ij, <$vec as Vector>::ZERO), g);
                }
            }

            #[test]
            fn gradient_is_zero_at_the_origin_and_outside() {
                let k = <$kernel>::new(1.0);
                assert_eq!(k.grad_w(<$vec as Vector>::ZERO), <$vec as Vector>::ZERO);
                assert_eq!(k.grad_w(<$vec as Vector>::splat(1.0)), <$vec as Vector>::ZERO);
            }

            #[test]
            fn invalid_support_is_an_error() {
                for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
                    let err = <$kernel>::try_new(h).unwrap_err();
                    assert!(err.to_string().contains("positive and finite"), "{err}");
                }
            }
        }
    )*};
}

kernel_properties! {
    poly6_2d: Poly6<DVec2>, DVec2;
    poly6_3d: Poly6<DVec3>, DVec3;
    spiky_2d: Spiky<DVec2>, DVec2;
    spiky_3d: Spiky<DVec3>, DVec3;
    viscosity_2d: ViscosityKernel<DVec2>, DVec2;
    viscosity_3d: ViscosityKernel<DVec3>, DVec3;
    cubic_2d: CubicSpline<DVec2>, DVec2;
    cubic_3d: CubicSpline<DVec3>, DVec3;
    wendland_2d: WendlandC2<DVec2>, DVec2;
    wendland_3d: WendlandC2<DVec3>, DVec3;
}

/// The notes' sign convention: with r_ij = r_i - r_j the 3D spiky gradient is
/// -45/(pi h^6) (h - r)^2 r_hat. Checked against the formula typed out independently.
#[test]
fn spiky_gradient_has_the_notes_sign_and_constant() {
    let h = 0.2;
    let spiky = Spiky::<DVec3>::new(h);
    let x_i = DVec3::new(0.05, -0.02, 0.07);
    let x_j = DVec3::new(0.01, 0.03, 0.0);
    let r_ij = x_i - x_j;
    let r = r_ij.length();
    let expected = -45.0 / (std::f64::consts::PI * h.powi(6)) * (h - r).powi(2) * (r_ij / r);
    let got = spiky.grad_i(x_i, x_j);
    assert!(
        (got - expected).length() < ROUND_OFF * expected.length(),
        "{got} vs {expected}"
    );
    // Swapping the positions flips the sign: that is the r_ij = r_j - r_i convention.
    assert_eq!(spiky.grad_i(x_j, x_i), -got);
}

#[test]
fn names_round_trip_and_unknown_names_list_the_valid_ones() {
    for set in KernelSetName::ALL {
        assert_eq!(set.as_str().parse::<KernelSetName>().unwrap(), set);
    }
    for kernel in KernelName::ALL {
        assert_eq!(kernel.as_str().parse::<KernelName>().unwrap(), kernel);
    }
    let err = "spikey".parse::<KernelName>().unwrap_err().to_string();
    assert!(err.contains("spikey") && err.contains("spiky"), "{err}");
}

/// Each named set puts the documented kernel in each role.
#[test]
fn kernel_sets_assign_the_documented_kernels() {
    struct RoleTypes;
    impl KernelSetVisitor<DVec3> for RoleTypes {
        type Output = [&'static str; 3];
        fn visit<S: KernelSet<DVec3>>(self, _: S) -> [&'static str; 3] {
            [
                type_name::<S::Density>(),
                type_name::<S::Pressure>(),
                type_name::<S::Viscosity>(),
            ]
        }
    }
    let roles = |name: KernelSetName| name.visit(1.0, RoleTypes);
    let poly6 = type_name::<Poly6<DVec3>>();
    let cubic = type_name::<CubicSpline<DVec3>>();
    let wendland = type_name::<WendlandC2<DVec3>>();
    assert_eq!(roles(KernelSetName::Poly6Only), [poly6; 3]);
    assert_eq!(
        roles(KernelSetName::Muller),
        [
            poly6,
            type_name::<Spiky<DVec3>>(),
            type_name::<ViscosityKernel<DVec3>>()
        ]
    );
    assert_eq!(roles(KernelSetName::Cubic), [cubic; 3]);
    assert_eq!(roles(KernelSetName::WendlandC2), [wendland; 3]);
}
