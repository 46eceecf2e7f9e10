//! The plots: log axes whose labels read as numbers, with ticks at 1, 2 and 5, and curves
//! cut at the edges of their panels.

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

/// A curve that leaves the rectangle is cut where it crosses the edge, and what lies outside
/// is not drawn; the exact crossings are the rectangle's edge values (round-off only).
#[test]
fn a_curve_is_cut_at_the_edges_of_its_panel() {
    let (x, y) = (0.0..4.0, 0.0..1.0);
    // Up to a spike at x = 2 and back: cut at y = 1 on both flanks.
    let spike = [(0.0, 0.5), (1.0, 0.5), (2.0, 10.5), (3.0, 0.5), (4.0, 0.5)];
    let runs = clipped(&spike, (&x, &y), Axis::Linear);
    assert_eq!(runs.len(), 2, "{runs:?}");
    let close = |run: &[(f64, f64)], expected: &[(f64, f64)]| {
        run.len() == expected.len()
            && run
                .iter()
                .zip(expected)
                .all(|(a, b)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12)
    };
    assert!(
        close(&runs[0], &[(0.0, 0.5), (1.0, 0.5), (1.05, 1.0)]),
        "{runs:?}"
    );
    assert!(
        close(&runs[1], &[(2.95, 1.0), (3.0, 0.5), (4.0, 0.5)]),
        "{runs:?}"
    );
    // Control: a curve inside is one run, unchanged; one wholly outside is nothing.
    let inside = [(0.0, 0.2), (4.0, 0.8)];
    assert_eq!(clipped(&inside, (&x, &y), Axis::Linear), [inside.to_vec()]);
    let outside = [(0.0, 2.0), (4.0, 3.0)];
    assert!(clipped(&outside, (&x, &y), Axis::Linear).is_empty());
    // On log axes the cut is where the drawn (log) segment crosses: 1 to 100 crosses 10 at
    // its middle in log space, the point (10, 10).
    let log = clipped(
        &[(1.0, 1.0), (100.0, 100.0)],
        (&(1.0..100.0), &(1.0..10.0)),
        Axis::Log,
    );
    let (cx, cy) = log[0][1];
    assert!(
        (cx - 10.0).abs() < 1e-12 && (cy - 10.0).abs() < 1e-12,
        "{log:?}"
    );
}

/// Drawn, a noisy signal with spikes beyond the panel's range stays inside its panel: no
/// coloured pixel lies in the title band above it. Drawn two pixels wide, the bitmap
/// backend's unlimited miters at the signal's sharp turns ran up through the title (the probe
/// plots), and this test failed.
#[test]
fn a_spike_beyond_a_fixed_range_stays_in_its_panel() {
    let dir = tempfile::tempdir().unwrap();
    let figure = Figure {
        title: "clipping".into(),
        panels: vec![Panel {
            title: "p".into(),
            series: vec![Series {
                label: "spike".into(),
                points: noisy(),
                colour: 0,
            }],
            y_range: Some(0.0..1.0),
            ..Panel::default()
        }],
        columns: 1,
    };
    let png = figure.save(&dir.path().join("clip")).unwrap().remove(0);
    let image = image::open(png).unwrap().to_rgb8();
    // Coloured: not a shade of grey (the title, axes and grid are black or grey).
    let coloured = |y: u32| {
        (0..image.width()).any(|x| {
            let [r, g, b] = image.get_pixel(x, y).0.map(i32::from);
            (r - g).abs() > 40 || (g - b).abs() > 40
        })
    };
    // The title band is 44 px high, and each panel has a 12 px margin.
    let band = 44 + 12;
    assert!(!(0..band).any(coloured), "the curve reaches the title band");
    // Control: the curve is drawn in its panel.
    assert!((band..image.height()).any(coloured));
}

/// 3,000 samples, one in ten a spike up to 3 (a seeded linear congruential generator).
fn noisy() -> Vec<(f64, f64)> {
    let mut state = 12345_u64;
    (0..3000)
        .map(|i| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            (i as f64 * 0.001, if u < 0.1 { 3.0 * u / 0.1 } else { 0.0 })
        })
        .collect()
}

/// A colour map of dots is written as PNG only; a line figure as PNG and SVG (the control).
#[test]
fn a_colour_map_has_no_svg_and_a_line_figure_has_one() {
    let dir = tempfile::tempdir().unwrap();
    let map = MapFigure {
        title: "map".into(),
        panels: vec![ColourMap {
            title: "dots".into(),
            points: (0..100).map(|i| (i as f64, 0.0, i as f64)).collect(),
            range: 0.0..100.0,
            value_label: "i".into(),
        }],
        columns: 1,
    };
    let files = map.save(&dir.path().join("map")).unwrap();
    assert_eq!(files, [dir.path().join("map.png")]);
    assert!(!dir.path().join("map.svg").exists());
    let lines = Figure {
        title: "lines".into(),
        panels: vec![Panel::default()],
        columns: 1,
    };
    let files = lines.save(&dir.path().join("lines")).unwrap();
    assert_eq!(files.len(), 2);
    assert!(files[1].ends_with("lines.svg") && files[1].exists());
}
