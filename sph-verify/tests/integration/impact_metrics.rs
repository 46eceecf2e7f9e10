//! The impact check's figures: the moving mean, and the scores of a series against a curve.

use sph_verify::checks::impact::metrics::*;
use sph_verify::checks::impact::reference::Curve;

/// A step of height 1 at T = 1 sampled every 0.01: the centred mean over a window of 0.1
/// is 0 up to 0.95, 1 from 1.05, and the fraction of the window past the step between.
#[test]
fn the_moving_mean_of_a_step_ramps_over_one_window() {
    let times: Vec<f64> = (0..300).map(|k| k as f64 * 0.01).collect();
    let values: Vec<f64> = times.iter().map(|&t| f64::from(t >= 1.0 - 1e-9)).collect();
    let mean = moving_mean(&times, &values, 0.1 + 1e-9);
    assert_eq!(mean[90], 0.0);
    assert_eq!(mean[110], 1.0);
    // At T = 1: 5 samples of 11 are past the step (1.00 to 1.05).
    assert!((mean[100] - 6.0 / 11.0).abs() < 1e-12, "{}", mean[100]);
}

/// A run that reproduces the curve exactly has zero RMS and the curve's peak and impact
/// (to the sampling); the same run scaled by 2 has an RMS of the curve's RMS.
#[test]
fn a_series_equal_to_the_curve_scores_zero_and_a_doubled_one_does_not() {
    let curve = Curve {
        sensor: "P".into(),
        height: 0.0,
        points: vec![(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (8.0, 1.0)],
    };
    let times: Vec<f64> = (0..8000).map(|k| k as f64 * 1e-3).collect();
    let exact: Vec<f64> = times.iter().map(|&t| curve.at(t)).collect();
    let f = figures(&times, &exact, 1.0, &curve, true);
    assert!(
        (f.impact.unwrap() - 3.0).abs() <= 1e-3 + PEAK_WINDOW,
        "{f:?}"
    );
    assert_eq!(f.peak, 1.0);
    // Only the 50 ms mean's ramp over the step differs: 51 samples within 25 of the step.
    let ramp = f.history_rms.unwrap();
    assert!(ramp > 0.0 && ramp < 0.03, "{ramp}");
    let doubled: Vec<f64> = exact.iter().map(|p| 2.0 * p).collect();
    let g = figures(&times, &doubled, 1.0, &curve, true);
    // The curve is 1 over [3, 7] of the window [2.2, 7]: RMS sqrt(4 / 4.8) of a unit gap.
    let want = (4.0_f64 / 4.8).sqrt();
    assert!((g.history_rms.unwrap() - want).abs() < 0.02, "{g:?}");
    assert_eq!(g.peak, 2.0);
    let negative: Vec<f64> = exact.iter().map(|p| p - 0.5).collect();
    let h = figures(&times, &negative, 1.0, &curve, true);
    assert_eq!(h.non_positive, 0.0, "every sample after the impact is +0.5");
    let dry = vec![0.0; times.len()];
    assert_eq!(figures(&times, &dry, 1.0, &curve, true).impact, None);
}
