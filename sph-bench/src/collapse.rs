//! The user's measure: wall time per simulated second of the 3D block collapse, each solver
//! at the time step it needs for about 1 % density error (issue 13, section 2).
//!
//! One run steps the benchmark block ([`block_scene(3, n)`](crate::block_scene)) from rest
//! to `end_time` on a fixed number of threads and times the steps only (a stopwatch around
//! each step call). Every [`SAMPLE_INTERVAL`] of simulated time, outside the timed part, it
//! records the fluid's [`DensityError`]; the run's error is the time mean of the instants'
//! means and the largest of their maxima ([`DensityErrorHistory`]).
//!
//! - **ours** ([`run_ours`]): `sph_core::Solver` at the scene's adaptive step, the CFL bound
//!   `dt = 0.2 h / (c + v_max)` (c = 10 sqrt(2 g H), which keeps the compression near 1 %).
//!   rho is the solver's own summation density of the last step.
//! - **salva DFSPH** ([`run_salva`], feature `peers`): a fixed dt (salva has no CFL step),
//!   rho recomputed as salva-bench does ([`crate::salva`]).
//!
//! A run whose fluid passes the scene's blow-up speed `6 sqrt(2 g H)` (ours: any
//! [`StepError`](sph_core::StepError)) stops there and is recorded with its reason.

use crate::density_error::{DensityError, DensityErrorHistory};
use sph_core::glam::DVec3;
use sph_core::io::{OutputError, write_atomically};
use sph_core::{Kind, Solver};
use std::path::Path;
use std::time::{Duration, Instant};

/// Simulated time between two density-error samples (s).
pub const SAMPLE_INTERVAL: f64 = 5e-3;

/// One run of the collapse: a row of `bench_collapse.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseRun {
    /// `ours` or a peer's variant name (`salva-dfsph`).
    pub solver: String,
    /// Fluid particles.
    pub n_fluid: usize,
    /// Boundary (wall) particles.
    pub n_boundary: usize,
    /// rayon threads.
    pub threads: usize,
    /// How dt was chosen.
    pub dt_rule: String,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached (s).
    pub simulated_seconds: f64,
    /// Wall time of the steps alone (s).
    pub wall_seconds: f64,
    /// The density error over the run.
    pub density: DensityError,
    /// The largest fluid speed at the end (m/s).
    pub max_speed: f64,
    /// `ok`, or why the run stopped early.
    pub outcome: String,
}

impl CollapseRun {
    /// The mean step (s).
    pub fn mean_dt(&self) -> f64 {
        self.simulated_seconds / self.steps as f64
    }

    /// Wall seconds per simulated second: the measure.
    pub fn wall_seconds_per_simulated_second(&self) -> f64 {
        self.wall_seconds / self.simulated_seconds
    }
}

/// The columns of `bench_collapse.csv`: the issue's, the boundary count, both density
/// measures ([`DensityError`]: `*_density_error` is |rho/rho0 - 1|, `*_compression` is
/// max(rho/rho0 - 1, 0)), the final maximum speed and the outcome.
pub const CSV_COLUMNS: [&str; 16] = [
    "solver",
    "n_fluid",
    "n_boundary",
    "threads",
    "dt_rule",
    "mean_dt",
    "steps",
    "simulated_seconds",
    "wall_seconds",
    "wall_seconds_per_simulated_second",
    "mean_density_error",
    "max_density_error",
    "mean_compression",
    "max_compression",
    "max_speed",
    "outcome",
];

impl CollapseRun {
    /// The run's fields in the order of [`CSV_COLUMNS`].
    fn record(&self) -> [String; 16] {
        let d = self.density;
        [
            self.solver.clone(),
            self.n_fluid.to_string(),
            self.n_boundary.to_string(),
            self.threads.to_string(),
            self.dt_rule.clone(),
            format!("{:.6e}", self.mean_dt()),
            self.steps.to_string(),
            format!("{:.6}", self.simulated_seconds),
            format!("{:.4}", self.wall_seconds),
            format!("{:.3}", self.wall_seconds_per_simulated_second()),
            format!("{:.6}", d.mean_deviation),
            format!("{:.6}", d.max_deviation),
            format!("{:.6}", d.mean_compression),
            format!("{:.6}", d.max_compression),
            format!("{:.4}", self.max_speed),
            self.outcome.clone(),
        ]
    }
}

/// Writes `runs` to `path` (atomically) under [`CSV_COLUMNS`].
pub fn write_csv(path: &Path, runs: &[CollapseRun]) -> Result<(), OutputError> {
    write_atomically(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(CSV_COLUMNS)?;
        for run in runs {
            csv.write_record(run.record())?;
        }
        csv.flush()
    })
}

/// The columns of `bench_collapse.csv` the bench report reads back.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct CollapseRecord {
    /// `ours` or the peer's variant.
    pub solver: String,
    /// Fluid particles.
    pub n_fluid: usize,
    /// Threads.
    pub threads: usize,
    /// How dt was chosen.
    pub dt_rule: String,
    /// Mean step (s).
    pub mean_dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// The measure.
    pub wall_seconds_per_simulated_second: f64,
    /// Largest compression max(rho/rho0 - 1, 0) over the run.
    pub max_compression: f64,
    /// `ok` or why the run stopped.
    pub outcome: String,
}

/// Reads a `bench_collapse.csv` written by [`write_csv`].
pub fn read_csv(path: &Path) -> Result<Vec<CollapseRecord>, csv::Error> {
    csv::Reader::from_path(path)?.deserialize().collect()
}

/// Told the simulated time (s) after each step, e.g. to move a progress bar.
pub type OnStep<'a> = &'a mut (dyn FnMut(f64) + Send);

/// The steps' stopwatch, the density samples and the progress of one run.
struct RunClock<'a> {
    stepping: Duration,
    next_sample: f64,
    history: DensityErrorHistory,
    progress: OnStep<'a>,
}

impl<'a> RunClock<'a> {
    fn new(progress: OnStep<'a>) -> Self {
        Self {
            stepping: Duration::ZERO,
            next_sample: SAMPLE_INTERVAL,
            history: DensityErrorHistory::default(),
            progress,
        }
    }

    /// Runs `step`, adding its wall time to the stopwatch.
    fn time<T>(&mut self, step: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let result = step();
        self.stepping += start.elapsed();
        result
    }

    /// After a step that reached `time`: records the density error (from `ratios`, called
    /// only when a sample is due) and reports the time.
    fn after_step(&mut self, time: f64, ratios: impl FnOnce() -> Vec<f64>) {
        if time >= self.next_sample {
            self.history.record(DensityError::of(&ratios()));
            while self.next_sample <= time {
                self.next_sample += SAMPLE_INTERVAL;
            }
        }
        (self.progress)(time);
    }
}

/// Our solver on `block_scene(3, n)` from rest to `end_time` (s) on `threads` threads, at
/// the scene's adaptive CFL step, calling `progress` with the simulated time after each step.
///
/// # Panics
/// If the block scene does not build (it is fixed and tested, so this is a bug).
pub fn run_ours(n: usize, end_time: f64, threads: usize, progress: OnStep<'_>) -> CollapseRun {
    let scene = crate::block_scene(3, n);
    let params = scene.run_params();
    let mut particles = scene
        .build::<DVec3>()
        .unwrap_or_else(|e| panic!("benchmark block n = {n}: {e}"));
    let mut solver =
        Solver::<DVec3>::new(&params).unwrap_or_else(|e| panic!("benchmark block n = {n}: {e}"));
    let mut clock = RunClock::new(progress);
    let mut outcome = String::from("ok");
    crate::thread_pool(threads).install(|| {
        while solver.time() < end_time {
            if let Err(error) = clock.time(|| solver.step(&mut particles, &params)) {
                outcome = format!("stopped: {error}");
                break;
            }
            let fluid = (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid);
            let ratios = || fluid.map(|i| particles.density[i] / params.rho0).collect();
            clock.after_step(solver.time(), ratios);
        }
    });
    let max_speed = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| particles.velocity[i].length())
        .fold(0.0, f64::max);
    CollapseRun {
        solver: "ours".into(),
        n_fluid: particles.fluid_count(),
        n_boundary: particles.len() - particles.fluid_count(),
        threads,
        dt_rule: format!(
            "adaptive: CFL dt = {} h / (c + v_max), c = {:.2} m/s",
            params.cfl, params.sound_speed
        ),
        steps: solver.steps(),
        simulated_seconds: solver.time(),
        wall_seconds: clock.stepping.as_secs_f64(),
        density: clock.history.summary(),
        max_speed,
        outcome,
    }
}

/// salva's `solver` on the block with `n^3` fluid particles from rest to `end_time` (s) at
/// the fixed step `dt` (s) on `threads` threads. It stops early if the fluid passes our
/// scene's blow-up speed, 6 sqrt(2 g H). `progress` is told the simulated time after each step.
#[cfg(feature = "peers")]
pub fn run_salva(
    solver: crate::salva::SalvaSolver,
    n: usize,
    end_time: f64,
    dt: f64,
    threads: usize,
    progress: OnStep<'_>,
) -> CollapseRun {
    let speed_limit = crate::block_scene(3, n).run_params().speed_limit();
    let mut block = crate::salva::SalvaBlock::new(solver, n);
    let steps = (end_time / dt - 1e-9).ceil() as u64;
    let mut clock = RunClock::new(progress);
    let mut outcome = String::from("ok");
    let mut taken = 0;
    crate::thread_pool(threads).install(|| {
        while taken < steps {
            clock.time(|| block.step(dt));
            taken += 1;
            clock.after_step(taken as f64 * dt, || block.density_ratios());
            let speed = block.max_speed();
            if speed.is_nan() || speed > speed_limit {
                outcome = format!(
                    "unstable: max speed {speed:.3e} m/s above 6 sqrt(2 g H) = {speed_limit:.2} m/s at t = {:.4} s",
                    taken as f64 * dt
                );
                break;
            }
        }
    });
    CollapseRun {
        solver: solver.variant().into(),
        n_fluid: block.fluid_count(),
        n_boundary: block.boundary_count(),
        threads,
        dt_rule: format!("fixed dt = {dt:e} s"),
        steps: taken,
        simulated_seconds: taken as f64 * dt,
        wall_seconds: clock.stepping.as_secs_f64(),
        density: clock.history.summary(),
        max_speed: block.max_speed(),
        outcome,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_collapse_of_ours_is_timed_sampled_and_read_back() {
        let run = run_ours(6, 0.02, 1, &mut |_| {});
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bench_collapse.csv");
        write_csv(&path, std::slice::from_ref(&run)).unwrap();
        let record = &read_csv(&path).unwrap()[0];
        assert_eq!((record.solver.as_str(), record.steps), ("ours", run.steps));
        assert_eq!(
            record.dt_rule, run.dt_rule,
            "a rule with commas survives the CSV"
        );
        assert_eq!(run.outcome, "ok");
        assert_eq!(run.n_fluid, 216);
        assert!(run.simulated_seconds >= 0.02 && run.steps > 0, "{run:?}");
        // dt is the CFL bound 0.2 h / (c + v) with c = 10 sqrt(2 g H) = 7.67 m/s at
        // H = 0.12 m: at most 0.2 * 0.04 / 7.67 = 1.04e-3 s.
        assert!(run.mean_dt() <= 1.05e-3, "mean dt {}", run.mean_dt());
        assert!(run.wall_seconds > 0.0);
        // 4 samples in 0.02 s; the fluid is compressed by about its hydrostatic
        // (rho0 g H / c^2 = 2 %) at the bottom, well below 10 %, and above zero.
        assert!(
            run.density.max_compression > 0.0 && run.density.max_compression < 0.1,
            "{:?}",
            run.density
        );
    }
}
