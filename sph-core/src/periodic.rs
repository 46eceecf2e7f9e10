//! Periodic domains: a box whose chosen axes wrap around, so that a particle leaving through
//! one face comes back through the opposite one and sees the particles there as neighbours.
//!
//! On a periodic axis a of length `L_a = max_a - min_a`, the points x and x + k L_a e_a
//! (k an integer) are the same point. The distance between two particles is that of the
//! **minimum image**: the displacement d = x_i - x_j with each periodic component shifted by
//! a whole period into [-L_a/2, L_a/2],
//!
//! ```text
//! d_a  ->  d_a - L_a round(d_a / L_a)
//! ```
//!
//! A support radius h needs `L_a >= 2 h` on every periodic axis: then at most one image of a
//! particle lies within h of another (two images within h of the same point would be less
//! than 2 h apart, but they are L_a apart), and the minimum image is the only one that
//! counts. [`NeighbourGrid::with_periodic_box`](crate::neighbours::NeighbourGrid::with_periodic_box)
//! checks this.
//!
//! ```
//! use sph_core::{glam::DVec2, periodic::PeriodicBox};
//! let unit = PeriodicBox::new(DVec2::ZERO, DVec2::ONE)?;
//! // Two points near opposite faces are 0.2 apart through the face x = 0 (= x = 1).
//! let d = unit.minimum_image(DVec2::new(0.1, 0.5) - DVec2::new(0.9, 0.5));
//! assert!((d - DVec2::new(0.2, 0.0)).length() < 1e-15);
//! assert_eq!(unit.wrap(DVec2::new(1.25, -0.25)), DVec2::new(0.25, 0.75));
//! # Ok::<(), sph_core::periodic::PeriodicBoxError>(())
//! ```

use crate::Vector;

/// Why a periodic box could not be made.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PeriodicBoxError {
    /// A periodic axis whose bounds are not finite with `min < max`.
    #[error(
        "periodic axis {axis} runs from {min} to {max}: its bounds must be finite with min < max"
    )]
    EmptyAxis {
        /// The axis (0 = x).
        axis: usize,
        /// Its lower bound (m).
        min: f64,
        /// Its upper bound (m).
        max: f64,
    },
    /// A periodic axis shorter than two support radii, where two images of one particle would
    /// both be neighbours.
    #[error(
        "periodic axis {axis} is {length} m long, shorter than 2 h = {} m: enlarge the box or reduce h",
        2.0 * h
    )]
    PeriodTooShort {
        /// The axis (0 = x).
        axis: usize,
        /// Its length (m).
        length: f64,
        /// The support radius (m).
        h: f64,
    },
}

/// A box `[min, max)` whose periodic axes wrap around (the others are open).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicBox<V> {
    min: V,
    max: V,
    /// `periodic[a]`: axis a wraps; entries beyond `V::DIM` are false.
    periodic: [bool; 3],
}

impl<V: Vector> PeriodicBox<V> {
    /// The box `[min, max)`, periodic along every axis.
    pub fn new(min: V, max: V) -> Result<Self, PeriodicBoxError> {
        Self::along(min, max, [true; 3])
    }

    /// The box `[min, max)`, periodic along the axes a with `periodic[a]` (a channel: x only).
    /// Entries beyond the dimension are ignored; open axes' bounds are not used.
    pub fn along(min: V, max: V, periodic: [bool; 3]) -> Result<Self, PeriodicBoxError> {
        let periodic = std::array::from_fn(|a| a < V::DIM && periodic[a]);
        let domain = Self { min, max, periodic };
        for axis in domain.axes() {
            let (lo, hi) = (min.component(axis), max.component(axis));
            if !(lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite()) {
                return Err(PeriodicBoxError::EmptyAxis {
                    axis,
                    min: lo,
                    max: hi,
                });
            }
        }
        Ok(domain)
    }

    /// The lower corner (m).
    pub fn min(&self) -> V {
        self.min
    }

    /// The upper corner (m).
    pub fn max(&self) -> V {
        self.max
    }

    /// Whether `axis` wraps around.
    pub fn is_periodic(&self, axis: usize) -> bool {
        axis < 3 && self.periodic[axis]
    }

    /// The periodic axes, in order.
    pub fn axes(&self) -> impl Iterator<Item = usize> + '_ {
        (0..V::DIM).filter(|&a| self.periodic[a])
    }

    /// The period `L_a = max_a - min_a` of a periodic axis.
    pub fn length(&self, axis: usize) -> f64 {
        self.max.component(axis) - self.min.component(axis)
    }

    /// [`PeriodicBoxError::PeriodTooShort`] unless every periodic axis is at least `2 h` long.
    pub fn check_support(&self, h: f64) -> Result<(), PeriodicBoxError> {
        match self.axes().find(|&a| self.length(a) < 2.0 * h) {
            Some(axis) => Err(PeriodicBoxError::PeriodTooShort {
                axis,
                length: self.length(axis),
                h,
            }),
            None => Ok(()),
        }
    }

    /// `x` moved by whole periods into `[min, max)` on every periodic axis. A point already
    /// inside is returned bit for bit; a non-finite component stays non-finite.
    pub fn wrap(&self, x: V) -> V {
        V::from_fn(|a| {
            let c = x.component(a);
            let (lo, hi) = (self.min.component(a), self.max.component(a));
            if !self.periodic[a] || (lo <= c && c < hi) {
                return c;
            }
            let wrapped = lo + (c - lo).rem_euclid(hi - lo);
            // rem_euclid may round up to the period itself (and NaN must stay NaN).
            if wrapped >= hi { lo } else { wrapped }
        })
    }

    /// The minimum image of a displacement `d`: each periodic component shifted by a whole
    /// period into `[-L_a/2, L_a/2]` (open axes unchanged).
    pub fn minimum_image(&self, d: V) -> V {
        V::from_fn(|a| {
            let c = d.component(a);
            if self.periodic[a] {
                let length = self.length(a);
                c - length * (c / length).round()
            } else {
                c
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    #[test]
    fn wrap_keeps_inside_points_and_folds_outside_ones() {
        let b = PeriodicBox::new(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
        let inside = DVec3::new(-1.0, 0.3, 0.999_999_999);
        assert_eq!(b.wrap(inside), inside);
        assert_eq!(
            b.wrap(DVec3::new(1.0, 3.5, -5.5)),
            DVec3::new(-1.0, -0.5, 0.5)
        );
        // A tiny negative offset rounds up to the period: it must land on min, not max.
        let unit = PeriodicBox::new(DVec3::ZERO, DVec3::ONE).unwrap();
        assert_eq!((-1e-20_f64).rem_euclid(1.0), 1.0);
        assert_eq!(unit.wrap(DVec3::new(-1e-20, 0.5, 0.5)).x, 0.0);
        assert!(b.wrap(DVec3::new(f64::NAN, 0.0, 0.0)).x.is_nan());
        assert!(b.wrap(DVec3::new(f64::INFINITY, 0.0, 0.0)).x.is_nan());
    }

    #[test]
    fn open_axes_are_left_alone() {
        let channel = PeriodicBox::along(DVec2::ZERO, DVec2::ONE, [true, false, true]).unwrap();
        assert_eq!(channel.axes().collect::<Vec<_>>(), vec![0]);
        assert_eq!(channel.wrap(DVec2::new(1.5, 7.0)), DVec2::new(0.5, 7.0));
        assert_eq!(
            channel.minimum_image(DVec2::new(0.9, 0.9)),
            DVec2::new(0.9 - 1.0, 0.9)
        );
    }

    #[test]
    fn bad_boxes_and_short_periods_are_refused() {
        let empty = PeriodicBox::new(DVec2::ZERO, DVec2::new(1.0, 0.0));
        assert_eq!(
            empty,
            Err(PeriodicBoxError::EmptyAxis {
                axis: 1,
                min: 0.0,
                max: 0.0
            })
        );
        let open_y = PeriodicBox::along(DVec2::ZERO, DVec2::new(1.0, 0.0), [true, false, false]);
        assert!(open_y.is_ok(), "an open axis may have any bounds");
        let unit = PeriodicBox::new(DVec2::ZERO, DVec2::ONE).unwrap();
        assert!(unit.check_support(0.5).is_ok());
        let error = unit.check_support(0.51).unwrap_err();
        assert!(
            error.to_string().contains("shorter than 2 h = 1.02"),
            "{error}"
        );
    }
}
