//! Density error of a fluid, |rho/rho0 - 1| and compression only, at one instant and over a
//! run: the accuracy side of the collapse measure.

/// The density error of the fluid at one instant, from each particle's rho/rho0.
///
/// Two measures: the deviation |rho/rho0 - 1| (counts a free surface's missing neighbours
/// as error, and salva's 0.8-volume lattice as 15 %), and the compression
/// max(rho/rho0 - 1, 0), which is what salva's pressure solvers drive below their target
/// and what a weakly compressible EOS keeps small with its sound speed: the one the two
/// solvers can be compared on.
///
/// ```
/// let error = sph_bench::density_error::DensityError::of(&[1.02, 0.96, 1.0, 1.0]);
/// assert!((error.max_deviation - 0.04).abs() < 1e-12);
/// assert!((error.mean_compression - 0.005).abs() < 1e-12);
/// assert!((error.max_compression - 0.02).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityError {
    /// Mean over the fluid of |rho/rho0 - 1|.
    pub mean_deviation: f64,
    /// Largest |rho/rho0 - 1| (NaN if any ratio is NaN).
    pub max_deviation: f64,
    /// Mean over the fluid of max(rho/rho0 - 1, 0).
    pub mean_compression: f64,
    /// Largest max(rho/rho0 - 1, 0) (NaN if any ratio is NaN).
    pub max_compression: f64,
}

impl DensityError {
    /// The error of the particles with density ratios `ratios` (NaN for none).
    pub fn of(ratios: &[f64]) -> Self {
        let count = ratios.len() as f64;
        let deviation = ratios.iter().map(|r| (r - 1.0).abs());
        // f64::max returns the other operand for a NaN: pass a NaN ratio through.
        let compression = ratios
            .iter()
            .map(|r| if r.is_nan() { *r } else { (r - 1.0).max(0.0) });
        Self {
            mean_deviation: deviation.clone().sum::<f64>() / count,
            max_deviation: deviation.fold(f64::NEG_INFINITY, max_or_nan),
            mean_compression: compression.clone().sum::<f64>() / count,
            max_compression: compression.fold(f64::NEG_INFINITY, max_or_nan),
        }
    }
}

/// The larger of two numbers, NaN if either is.
fn max_or_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The density error over a run, sampled at instants: the time mean of the instants' means
/// and the largest of their maxima.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DensityErrorHistory {
    samples: usize,
    sum: [f64; 2],
    max: Option<[f64; 2]>,
}

impl DensityErrorHistory {
    /// Adds the error at one instant.
    pub fn record(&mut self, error: DensityError) {
        self.samples += 1;
        self.sum[0] += error.mean_deviation;
        self.sum[1] += error.mean_compression;
        let now = [error.max_deviation, error.max_compression];
        self.max = Some(match self.max {
            None => now,
            Some([d, c]) => [max_or_nan(d, now[0]), max_or_nan(c, now[1])],
        });
    }

    /// The number of instants recorded.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The run's error: means of the instants' means, maxima of their maxima (all NaN for
    /// no instant).
    ///
    /// ```
    /// use sph_bench::density_error::{DensityError, DensityErrorHistory};
    /// let mut history = DensityErrorHistory::default();
    /// history.record(DensityError::of(&[1.01, 1.0]));
    /// history.record(DensityError::of(&[1.03, 0.99]));
    /// let run = history.summary();
    /// assert!((run.mean_compression - 0.01).abs() < 1e-12); // (0.005 + 0.015) / 2
    /// assert!((run.max_compression - 0.03).abs() < 1e-12);
    /// ```
    pub fn summary(&self) -> DensityError {
        let count = self.samples as f64;
        let [max_deviation, max_compression] = self.max.unwrap_or([f64::NAN; 2]);
        DensityError {
            mean_deviation: self.sum[0] / count,
            max_deviation,
            mean_compression: self.sum[1] / count,
            max_compression,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_density_makes_the_maxima_nan() {
        let error = DensityError::of(&[1.0, f64::NAN, 1.2]);
        assert!(error.max_deviation.is_nan() && error.max_compression.is_nan());
        let mut history = DensityErrorHistory::default();
        history.record(DensityError::of(&[1.0]));
        history.record(error);
        assert!(history.summary().max_compression.is_nan());
    }

    #[test]
    fn expansion_is_a_deviation_but_no_compression() {
        let error = DensityError::of(&[0.8, 0.9]);
        assert!((error.mean_deviation - 0.15).abs() < 1e-12, "{error:?}");
        assert_eq!(error.max_compression, 0.0);
        assert_eq!(error.mean_compression, 0.0);
    }
}
