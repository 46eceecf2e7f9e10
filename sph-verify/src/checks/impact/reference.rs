//! The experiment: Lobovsky et al. (2014)'s mean pressure curves for H = 300 mm.
//!
//! L. Lobovsky, E. Botia-Vera, F. Castellana, J. Mas-Soler, A. Souto-Iglesias, "Experimental
//! investigation of dynamic pressure loads during dam break", J. Fluids Struct. 48 (2014)
//! 407-434. A 600 mm x 300 mm column in a tank 1610 mm long and 150 mm wide, pressure
//! sensors on the downstream wall at 3, 15, 30 and 80 mm above the floor.
//!
//! The curves of sensors 1, 3 and 4 are the digitisation in PySPH
//! (`pysph/examples/db_exp_data.py`, github.com/pypr/pysph, commit
//! a57e6534aff39018f18e30066252ac1a8ca8ae50), copied number for number into
//! `data/reference/lobovsky_2014_h300.csv`, whose header says how its time scaling was
//! resolved: T = t sqrt(g/H) (the file's own comment says sqrt(2g/H), copied from other
//! helpers; PySPH's Lobovsky example scales by sqrt(g/H), and under sqrt(2g/H) the front
//! would have crossed the tank at Ritter's ideal speed). p is p / (rho g H), gauge.

/// The column's height H (m).
pub const HEIGHT: f64 = 0.3;

/// Gravity of the scaling (m/s^2).
pub const GRAVITY: f64 = 9.81;

/// The reference file, read at build time.
const FILE: &str = include_str!("../../../../data/reference/lobovsky_2014_h300.csv");

/// One sensor's curve: (T, p / (rho g H)) points in the file's order (T non-decreasing).
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The sensor, e.g. "P1".
    pub sensor: String,
    /// Its height above the floor (m).
    pub height: f64,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

impl Curve {
    /// The curve's value at `t` (T), linear between points, held constant beyond its ends;
    /// on a vertical step (repeated T) the later point.
    pub fn at(&self, t: f64) -> f64 {
        let points = &self.points;
        let after = points.partition_point(|&(x, _)| x <= t);
        match after {
            0 => points[0].1,
            n if n == points.len() => points[n - 1].1,
            n => {
                let ((t0, p0), (t1, p1)) = (points[n - 1], points[n]);
                p0 + (p1 - p0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// The largest value.
    pub fn peak(&self) -> f64 {
        self.points.iter().map(|p| p.1).fold(f64::MIN, f64::max)
    }

    /// The first T at which the curve exceeds `level`.
    pub fn first_above(&self, level: f64) -> Option<f64> {
        self.points.iter().find(|p| p.1 > level).map(|p| p.0)
    }
}

/// The curves of the reference file, in its order.
///
/// # Panics
/// If the file is malformed (it is part of the source).
pub fn curves() -> Vec<Curve> {
    let mut curves: Vec<Curve> = Vec::new();
    let rows = FILE
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1);
    for line in rows {
        let fields: Vec<&str> = line.split(',').collect();
        let number = |k: usize| -> f64 { fields[k].trim().parse().expect("a number") };
        let (sensor, height, point) = (fields[0], number(1), (number(2), number(3)));
        match curves.last_mut() {
            Some(c) if c.sensor == sensor => c.points.push(point),
            _ => curves.push(Curve {
                sensor: sensor.to_owned(),
                height,
                points: vec![point],
            }),
        }
    }
    curves
}

/// The curve of `sensor`.
///
/// # Panics
/// If the file has none.
pub fn curve(sensor: &str) -> Curve {
    curves()
        .into_iter()
        .find(|c| c.sensor == sensor)
        .unwrap_or_else(|| panic!("no curve for {sensor}"))
}
