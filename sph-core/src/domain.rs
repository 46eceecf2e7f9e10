//! The simulation domain: fluid particles that leave it are taken out of the run.
//!
//! A spray particle that flies over a tank's wall falls freely for ever: in a run of a few
//! seconds it reaches tens of metres per second, and the blow-up check (`max_speed`) would end
//! a healthy run for it, with advice that cannot help. DualSPHysics handles such particles as
//! *excluded* (its `PartsOut`): a particle outside the domain box is removed from the
//! computation and counted, and a run that loses too many stops. The solver does the same
//! ([`Solver::with_domain`](crate::Solver::with_domain)): after every drift, a fluid particle
//! whose position is finite and outside the box is removed from the particle arrays (the rest
//! keep their order and ids), and a run whose excluded particles exceed
//! [`Domain::max_excluded_fraction`] of the fluid it started with stops with
//! [`StepError::TooManyExcluded`](crate::StepError::TooManyExcluded). A non-finite position,
//! or a speed above the blow-up limit (`max_speed`), is a blow-up, never an exclusion: a
//! runaway flung out of the tank is reported as what it is.
//!
//! ```
//! use sph_core::{Domain, glam::DVec2};
//! let tank = Domain::new([0.0, 0.0, 0.0], [1.0, 2.0, 0.0], 0.01);
//! assert!(tank.contains(DVec2::new(0.5, 1.0)));
//! assert!(!tank.contains(DVec2::new(1.5, 1.0)));
//! ```

use crate::Vector;
use serde::{Deserialize, Serialize};

/// A scene's `[domain]` table; every field is optional. Without `min` and `max` the domain is
/// the tank's (see `Scene::domain`); a blob has none unless both are given.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainTable {
    /// Lower corner (m), D coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<Vec<f64>>,
    /// Upper corner (m), D coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Vec<f64>>,
    /// The largest fraction of the fluid that may leave, in [0, 1] (default
    /// [`DEFAULT_MAX_EXCLUDED_FRACTION`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_excluded_fraction: Option<f64>,
}

/// The default [`Domain::max_excluded_fraction`]: 1 % of the fluid may leave a run.
pub const DEFAULT_MAX_EXCLUDED_FRACTION: f64 = 0.01;

/// An axis-aligned box (m) that the fluid may not leave, and how much of it may.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Lower corner (m); only the first D components are used.
    pub min: [f64; 3],
    /// Upper corner (m).
    pub max: [f64; 3],
    /// The largest fraction of the fluid particles at the first step that may be excluded
    /// before the run stops, in [0, 1].
    pub max_excluded_fraction: f64,
}

impl Domain {
    /// The box `min`..`max` (m), with at most `max_excluded_fraction` of the fluid excluded.
    pub fn new(min: [f64; 3], max: [f64; 3], max_excluded_fraction: f64) -> Self {
        Self {
            min,
            max,
            max_excluded_fraction,
        }
    }

    /// Whether `x` lies in the box (faces included). A NaN coordinate is not in it.
    pub fn contains<V: Vector>(&self, x: V) -> bool {
        (0..V::DIM).all(|a| (self.min[a]..=self.max[a]).contains(&x.component(a)))
    }

    /// Whether `x` is finite and outside the box: a particle to exclude.
    pub fn excludes<V: Vector>(&self, x: V) -> bool {
        (0..V::DIM).all(|a| x.component(a).is_finite()) && !self.contains(x)
    }
}
