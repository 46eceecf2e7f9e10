//! The log axes of the plots: their labels read as numbers, their ticks at 1, 2 and 5.

use plotters::coord::ranged1d::BoldPoints;
use plotters::coord::ranged1d::Ranged;
use sph_verify::plot::*;
use std::ops::Range;

#[test]
fn log_axis_labels_read_as_numbers() {
    let labels: Vec<String> = [1e4, 2e4, 2.5e4, 5e5, 200.0, 0.5, 1e-3]
        .into_iter()
        .map(log_axis_label)
        .collect();
    assert_eq!(labels, ["1e4", "2e4", "2.5e4", "5e5", "200", "0.5", "1e-3"]);
}

#[test]
fn log_axis_ticks_are_one_two_five_or_every_multiple_in_a_short_range() {
    let bold = |range: Range<f64>| log_axis(&range).key_points(BoldPoints(100));
    assert_eq!(bold(7e3..6e5), [1e4, 2e4, 5e4, 1e5, 2e5, 5e5]);
    assert_eq!(bold(25.0..95.0), [30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0]);
}
