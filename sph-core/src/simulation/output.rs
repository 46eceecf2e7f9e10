//! Observers that write a run's output: VTK frames and probe time series.

use super::{Observer, Run};
use crate::StepReport;
use crate::io::{FrameSeries, OutputError, ProbeFile};
use crate::probes::ProbeSampler;
use crate::solver::Space;

/// A time counts as reaching a due time `t` from `t (1 - DUE)`, so that a clock that sums
/// steps of `t / n` reaches `t` despite its round-off (about n ulp).
const DUE: f64 = 1e-12;

/// When something is due: every `interval` seconds of simulation time, at the first step end
/// at or after each multiple.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    interval: f64,
    next: f64,
}

impl Schedule {
    fn every(interval: f64) -> Self {
        Self {
            interval,
            next: interval,
        }
    }

    /// True (and the next time moved on by one interval) if `time` reached the next time.
    fn due(&mut self, time: f64) -> bool {
        let due = time >= self.next * (1.0 - DUE);
        if due {
            self.next += self.interval;
        }
        due
    }
}

/// Writes the run as a VTK frame series that ParaView opens (`STEM.pvd`): a frame at the
/// start (with the forces of the initial state computed first) and one at the first step
/// end at or after every `interval` seconds.
#[derive(Debug)]
pub struct FrameWriter {
    series: FrameSeries,
    schedule: Schedule,
}

impl FrameWriter {
    /// Frames into `series`, one every `interval` seconds.
    pub fn new(series: FrameSeries, interval: f64) -> Self {
        Self {
            series,
            schedule: Schedule::every(interval),
        }
    }

    /// Frames written so far.
    pub fn len(&self) -> usize {
        self.series.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.series.is_empty()
    }
}

impl<V: Space> Observer<V> for FrameWriter {
    type Error = OutputError;

    fn start(&mut self, run: &mut Run<V>) -> Result<(), OutputError> {
        run.compute_forces();
        self.series.write_frame(run.particles(), run.time())?;
        self.schedule.next = run.time() + self.schedule.interval;
        Ok(())
    }

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), OutputError> {
        if self.schedule.due(report.time) {
            self.series.write_frame(run.particles(), report.time)?;
        }
        Ok(())
    }
}

/// Samples the probes into a probe file ([`ProbeFile`]): at the start and at the first step
/// end at or after every multiple of `interval`; the rows are appended and synced every
/// `commit_interval` seconds and at the end, so an interrupted run keeps the rows up to its
/// last commit, each one whole.
#[derive(Debug)]
pub struct ProbeLog<V> {
    sampler: ProbeSampler<V>,
    file: ProbeFile<V>,
    interval: f64,
    next: f64,
    commits: Schedule,
}

impl<V: Space> ProbeLog<V> {
    /// The log of `sampler`'s probes into `file`.
    pub fn new(
        sampler: ProbeSampler<V>,
        file: ProbeFile<V>,
        interval: f64,
        commit_interval: f64,
    ) -> Self {
        Self {
            sampler,
            file,
            interval,
            next: 0.0,
            commits: Schedule::every(commit_interval),
        }
    }

    /// Samples the probes if `time` (s) has reached the next sampling time, which then moves
    /// to the first multiple of the interval after `time` (every step, if the interval is too
    /// small for that multiple to be told from `time`).
    fn sample_if_due(&mut self, run: &Run<V>, time: f64) {
        if time < self.next * (1.0 - DUE) {
            return;
        }
        self.file.record(time, self.sampler.sample(run.particles()));
        let multiple = ((time / self.interval) * (1.0 + DUE)).floor() + 1.0;
        self.next = multiple * self.interval;
        if !self.next.is_finite() {
            self.next = time;
        }
    }
}

impl<V: Space> Observer<V> for ProbeLog<V> {
    type Error = OutputError;

    fn start(&mut self, run: &mut Run<V>) -> Result<(), OutputError> {
        self.sample_if_due(run, run.time());
        self.commits.next = run.time() + self.commits.interval;
        self.file.commit()
    }

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), OutputError> {
        self.sample_if_due(run, report.time);
        if self.commits.due(report.time) {
            self.file.commit()?;
        }
        Ok(())
    }

    fn finish(&mut self, _: &mut Run<V>) -> Result<(), OutputError> {
        self.file.commit()
    }
}
