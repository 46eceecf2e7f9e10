//! The quadrature rules and finite differences the checks integrate and differentiate with.

use sph_verify::quadrature::*;

#[test]
fn gauss_legendre_is_exact_to_degree_2n_minus_1_and_not_beyond() {
    let rule = gauss_legendre(8);
    let moment = |k: i32| integrate(|x| x.powi(k), 0.0, 1.0, 1, &rule);
    for k in 0..=15 {
        let exact = 1.0 / (k as f64 + 1.0);
        assert!(
            (moment(k) - exact).abs() < 1e-15,
            "x^{k}: {} vs {exact}",
            moment(k)
        );
    }
    // Degree 16 is beyond an 8-point rule: the error must be visible.
    assert!((moment(16) - 1.0 / 17.0).abs() > 1e-12);
}

#[test]
fn finite_differences_are_fourth_order() {
    let (x, d) = (0.7_f64, 1e-2);
    let d1 = first_derivative(f64::sin, x, d) - x.cos();
    let d2 = second_derivative(f64::sin, x, d) + x.sin();
    // Truncation d^4/30 |f^(5)| <= 3.4e-10 and d^4/90 |f^(6)| <= 1.2e-10.
    assert!(d1.abs() < 4e-10 && d2.abs() < 2e-10, "{d1} {d2}");
    // Control: a second-order formula at the same d misses by about d^2/6 |f'''| ~ 1e-5.
    let second_order = ((x + d).sin() - (x - d).sin()) / (2.0 * d);
    assert!((second_order - x.cos()).abs() > 4e-10);
}
