//! What watches a run: the [`Observer`] trait, its combinations, and the run's statistics.

use super::Run;
use crate::solver::Space;
use crate::{Kind, StepReport};
use std::convert::Infallible;

/// Sees a [`Run`] at the start of [`Run::run_until`], after each of its steps, and at its
/// end; an error stops the run ([`super::RunError::Observer`]).
///
/// The run is lent mutably, so an observer may also act on it (damp it, compute its forces
/// before a first frame). The particle arrays are re-sorted between steps: an observer
/// that follows particles keeps their ids, not their indices.
///
/// `()` observes nothing, `None` neither; a pair observes with both (the first, then the
/// second); a closure observes through [`every_step`], or [`watch`] to be able to stop the run.
pub trait Observer<V: Space> {
    /// Why the observer stops a run.
    type Error;

    /// Before the first step.
    fn start(&mut self, run: &mut Run<V>) -> Result<(), Self::Error> {
        let _ = run;
        Ok(())
    }

    /// After each step, with its report.
    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), Self::Error>;

    /// After the last step, if every step succeeded.
    fn finish(&mut self, run: &mut Run<V>) -> Result<(), Self::Error> {
        let _ = run;
        Ok(())
    }
}

impl<V: Space> Observer<V> for () {
    type Error = Infallible;

    fn observe(&mut self, _: &mut Run<V>, _: &StepReport) -> Result<(), Infallible> {
        Ok(())
    }
}

impl<V: Space, A, B> Observer<V> for (A, B)
where
    A: Observer<V>,
    B: Observer<V>,
    B::Error: Into<A::Error>,
{
    type Error = A::Error;

    fn start(&mut self, run: &mut Run<V>) -> Result<(), Self::Error> {
        self.0.start(run)?;
        self.1.start(run).map_err(Into::into)
    }

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), Self::Error> {
        self.0.observe(run, report)?;
        self.1.observe(run, report).map_err(Into::into)
    }

    fn finish(&mut self, run: &mut Run<V>) -> Result<(), Self::Error> {
        self.0.finish(run)?;
        self.1.finish(run).map_err(Into::into)
    }
}

impl<V: Space, O: Observer<V> + ?Sized> Observer<V> for &mut O {
    type Error = O::Error;

    fn start(&mut self, run: &mut Run<V>) -> Result<(), O::Error> {
        (**self).start(run)
    }

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), O::Error> {
        (**self).observe(run, report)
    }

    fn finish(&mut self, run: &mut Run<V>) -> Result<(), O::Error> {
        (**self).finish(run)
    }
}

/// An observer that may be absent (a run without probes).
impl<V: Space, O: Observer<V>> Observer<V> for Option<O> {
    type Error = O::Error;

    fn start(&mut self, run: &mut Run<V>) -> Result<(), O::Error> {
        self.as_mut().map_or(Ok(()), |o| o.start(run))
    }

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), O::Error> {
        self.as_mut().map_or(Ok(()), |o| o.observe(run, report))
    }

    fn finish(&mut self, run: &mut Run<V>) -> Result<(), O::Error> {
        self.as_mut().map_or(Ok(()), |o| o.finish(run))
    }
}

/// A closure called after every step: `every_step(|run, report| ...)`. It cannot stop the
/// run; an observer that can implements [`Observer`] with its own error.
#[derive(Debug, Clone, Copy)]
pub struct EveryStep<F>(F);

/// The observer that calls `f(run, report)` after every step.
pub fn every_step<F>(f: F) -> EveryStep<F> {
    EveryStep(f)
}

impl<V: Space, F: FnMut(&mut Run<V>, &StepReport)> Observer<V> for EveryStep<F> {
    type Error = Infallible;

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), Infallible> {
        (self.0)(run, report);
        Ok(())
    }
}

/// A closure called after every step that may stop the run: `watch(|run, report| ...)`
/// returns `Err(reason)` to stop it with [`super::RunError::Observer`]`(reason)`.
#[derive(Debug, Clone, Copy)]
pub struct Watch<F>(F);

/// The observer that calls `f(run, report)` after every step and stops the run at its first
/// error.
pub fn watch<F>(f: F) -> Watch<F> {
    Watch(f)
}

impl<V: Space, E, F> Observer<V> for Watch<F>
where
    F: FnMut(&mut Run<V>, &StepReport) -> Result<(), E>,
{
    type Error = E;

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), E> {
        (self.0)(run, report)
    }
}

/// What a run's fluid and solves did, recorded after every step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunStatistics {
    /// Steps recorded.
    pub steps: u64,
    /// The sum over the steps of the mean fluid `|rho/rho0 - 1|`.
    pub density_error_sum: f64,
    /// The largest `|rho/rho0 - 1|` of any fluid particle after any step.
    pub max_density_error: f64,
    /// The largest fluid speed after any step (m/s).
    pub max_speed: f64,
    /// Steps with an implicit solve (none for WCSPH).
    pub solve_steps: u64,
    /// Density-solve iterations, summed over the steps.
    pub iterations: u64,
    /// The most density-solve iterations of one step.
    pub max_iterations: u32,
    /// DFSPH's divergence-solve iterations, summed.
    pub divergence_iterations: u64,
    /// The predicted compressions the density solves left, summed.
    pub solve_density_error_sum: f64,
    /// The largest predicted compression a density solve left.
    pub max_solve_density_error: f64,
    /// The divergence errors the divergence solves left, summed.
    pub solve_divergence_error_sum: f64,
    /// Steps whose solves did not reach their tolerance.
    pub unconverged: u64,
}

impl RunStatistics {
    /// The mean over the steps of the mean fluid `|rho/rho0 - 1|` (0 before any step).
    pub fn mean_density_error(&self) -> f64 {
        self.density_error_sum / self.steps.max(1) as f64
    }

    /// A sum over the solves as a mean per solve (0 before any).
    pub fn per_solve(&self, sum: f64) -> f64 {
        sum / self.solve_steps.max(1) as f64
    }

    /// Adds one step's solve report (nothing for WCSPH).
    pub fn record_solve(&mut self, report: &StepReport) {
        let Some(solve) = report.solve else { return };
        self.solve_steps += 1;
        self.iterations += u64::from(solve.iterations);
        self.max_iterations = self.max_iterations.max(solve.iterations);
        self.divergence_iterations += u64::from(solve.divergence_iterations);
        self.solve_density_error_sum += solve.density_error;
        self.max_solve_density_error = self.max_solve_density_error.max(solve.density_error);
        self.solve_divergence_error_sum += solve.divergence_error;
        self.unconverged += u64::from(!solve.converged);
    }
}

impl<V: Space> Observer<V> for RunStatistics {
    type Error = Infallible;

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), Infallible> {
        let (particles, rho0) = (run.particles(), run.params().rho0);
        let (mut sum, mut count) = (0.0, 0);
        for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
            let error = (particles.density[i] / rho0 - 1.0).abs();
            sum += error;
            count += 1;
            self.max_density_error = self.max_density_error.max(error);
            self.max_speed = self.max_speed.max(particles.velocity[i].length());
        }
        self.density_error_sum += sum / count.max(1) as f64;
        self.steps += 1;
        self.record_solve(report);
        Ok(())
    }
}
