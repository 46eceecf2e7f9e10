//! What the implicit solves of a run of steps did, from each step's
//! [`SolveReport`](sph_core::SolveReport): the iterations per step beside the cost.

use serde::{Deserialize, Serialize};
use sph_core::SolveReport;

/// The solves of a run of steps, summed as they come.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveTally {
    steps: u64,
    iterations: u64,
    divergence_iterations: u64,
    max_iterations: u32,
    non_converged: u64,
    density_error: f64,
}

/// The mean solve of a run of steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveSummary {
    /// Mean density-solve iterations per step.
    pub iterations_per_step: f64,
    /// Mean divergence-solve iterations per step (0 for IISPH).
    pub divergence_iterations_per_step: f64,
    /// The most iterations of one density solve.
    pub max_iterations: u32,
    /// Steps whose solves stopped above their tolerance (at `max_iterations`).
    pub non_converged_steps: u64,
    /// Mean over the steps of the density solve's mean predicted compression,
    /// `max(0, rho/rho0 - 1)` (the solver's own error, not a measured density).
    pub mean_density_error: f64,
}

impl SolveTally {
    /// Adds one step's solves.
    pub fn add(&mut self, solve: &SolveReport) {
        self.steps += 1;
        self.iterations += u64::from(solve.iterations);
        self.divergence_iterations += u64::from(solve.divergence_iterations);
        self.max_iterations = self.max_iterations.max(solve.iterations);
        self.non_converged += u64::from(!solve.converged);
        self.density_error += solve.density_error;
    }

    /// The means, or `None` if no step solved (WCSPH).
    ///
    /// ```
    /// use sph_bench::solve_tally::SolveTally;
    /// use sph_core::SolveReport;
    /// let mut tally = SolveTally::default();
    /// assert_eq!(tally.summary(), None);
    /// for (iterations, converged) in [(4, true), (100, false)] {
    ///     let density_error = if converged { 5e-4 } else { 1.5e-3 };
    ///     tally.add(&SolveReport { iterations, density_error, converged, ..Default::default() });
    /// }
    /// let summary = tally.summary().unwrap();
    /// assert_eq!((summary.iterations_per_step, summary.max_iterations), (52.0, 100));
    /// assert_eq!(summary.non_converged_steps, 1);
    /// assert!((summary.mean_density_error - 1e-3).abs() < 1e-15);
    /// ```
    pub fn summary(&self) -> Option<SolveSummary> {
        (self.steps > 0).then(|| {
            let per_step = |total: f64| total / self.steps as f64;
            SolveSummary {
                iterations_per_step: per_step(self.iterations as f64),
                divergence_iterations_per_step: per_step(self.divergence_iterations as f64),
                max_iterations: self.max_iterations,
                non_converged_steps: self.non_converged,
                mean_density_error: per_step(self.density_error),
            }
        })
    }
}
