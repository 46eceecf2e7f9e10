//! The divergence check's error norms: the scale factor and the rescaled error.

use sph_verify::checks::divergence::errors::*;

fn sample(computed: f64, exact: f64) -> Sample {
    Sample {
        computed: [computed, 0.0, 0.0],
        exact: [exact, 0.0, 0.0],
        reference: exact.abs(),
    }
}

#[test]
fn a_halved_result_has_scale_one_half_and_no_rescaled_error() {
    let samples: Vec<_> = (1..10).map(|k| sample(0.5 * k as f64, k as f64)).collect();
    let e = Errors::of(&samples);
    assert!((e.scale_factor - 0.5).abs() < 1e-15);
    assert!((e.l2 - 0.5).abs() < 1e-15);
    assert!(e.l2_rescaled < 1e-15);
    assert!((e.linf - 0.5).abs() < 1e-15);
    assert!((e.l1 - 2.5).abs() < 1e-14);
}

#[test]
fn vanishing_exact_values_have_no_scale_factor() {
    let samples = [Sample {
        computed: [0.1, 0.0, 0.0],
        exact: [0.0; 3],
        reference: 2.0,
    }];
    let e = Errors::of(&samples);
    assert!(e.scale_factor.is_nan() && e.l2_rescaled.is_nan());
    assert!((e.l2 - 0.05).abs() < 1e-15);
}
