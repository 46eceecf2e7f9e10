//! The Lobovsky et al. (2014) reference curves: the sensors, their order, the interpolation.

use sph_verify::checks::impact::reference::*;

/// The file holds the three sensors at their heights, each curve in non-decreasing T.
#[test]
fn the_file_holds_three_sensors_in_time_order() {
    let curves = curves();
    let found: Vec<(&str, f64)> = curves
        .iter()
        .map(|c| (c.sensor.as_str(), c.height))
        .collect();
    assert_eq!(found, [("P1", 0.003), ("P3", 0.03), ("P4", 0.08)]);
    for c in &curves {
        assert!(
            c.points.windows(2).all(|w| w[0].0 <= w[1].0),
            "{} out of order",
            c.sensor
        );
    }
}

/// Linear between points, constant beyond the ends, the later point on a vertical step.
#[test]
fn a_curve_interpolates_linearly_and_takes_the_top_of_a_step() {
    let c = Curve {
        sensor: "P".into(),
        height: 0.0,
        points: vec![(1.0, 0.0), (2.0, 1.0), (2.0, 3.0), (4.0, 1.0)],
    };
    assert_eq!(c.at(0.0), 0.0);
    assert_eq!(c.at(1.5), 0.5);
    assert_eq!(c.at(2.0), 3.0);
    assert_eq!(c.at(3.0), 2.0);
    assert_eq!(c.at(9.0), 1.0);
    assert_eq!((c.peak(), c.first_above(0.5)), (3.0, Some(2.0)));
}
