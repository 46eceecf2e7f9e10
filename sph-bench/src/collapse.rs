//! The user's measure: wall time per simulated second of the 3D block collapse, each solver
//! at the time step it needs for about 1 % density error (issue 13, section 2).
//!
//! One run steps the benchmark block ([`block_scene(3, n)`](crate::block_scene)) from rest
//! to `end_time` on a fixed number of threads and times the steps only (a stopwatch around
//! each step call). Every [`SAMPLE_INTERVAL`] of simulated time, outside the timed part, it
//! records the fluid's [`DensityError`]; the run's error is the time mean of the instants'
//! means and the largest of their maxima ([`DensityErrorHistory`]).
//!
//! - **ours** ([`run_ours`]): `sph_core::Solver` at the scene's adaptive step. WCSPH (`ours`)
//!   at the CFL bound `dt = 0.2 h / (c + v_max)` (c = 10 sqrt(2 g H), which keeps the
//!   compression near 1 %); IISPH and DFSPH (`ours-iisph`, `ours-dfsph`) with the settings of
//!   [`solver_block`](crate::solver_block): a mean compression of 0.1 %, at
//!   `dt = 0.2 h / v_max` up to 5 ms, and their iterations per step and capped solves
//!   counted ([`SolveSummary`]). rho is the solver's own summation density of the last step
//!   (for WCSPH and IISPH at the positions the step started from, for DFSPH at those it
//!   ended at).
//! - **salva DFSPH and IISPH** ([`run_salva`], feature `peers`): a fixed dt (salva has no
//!   CFL step), rho recomputed as salva-bench does ([`crate::salva`]); salva does not report
//!   its iterations.
//!
//! A run whose fluid passes the scene's blow-up speed `6 sqrt(2 g H)` (ours: any
//! [`StepError`](sph_core::StepError)) stops there and is recorded with its reason.

use crate::density_error::{DensityError, DensityErrorHistory};
use crate::solve_tally::{SolveSummary, SolveTally};
use crate::solver_block::{ours, solver_block_scene};
use sph_core::glam::DVec3;
use sph_core::io::{OutputError, write_atomically};
use sph_core::simulation::Run;
use sph_core::{Kind, PressureSolver};
use std::path::Path;
use std::time::{Duration, Instant};

/// Simulated time between two density-error samples (s).
pub const SAMPLE_INTERVAL: f64 = 5e-3;

/// One run of the collapse: a row of `bench_collapse.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseRun {
    /// `ours` (WCSPH), `ours-iisph`, `ours-dfsph` or a peer's variant name (`salva-dfsph`).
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
    /// What our implicit solves did (`None` for WCSPH and the peers).
    pub solve: Option<SolveSummary>,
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
/// max(rho/rho0 - 1, 0)), the final maximum speed and the outcome; then our implicit
/// solvers' [`SolveSummary`] (empty for WCSPH and the peers): iterations per step of the
/// density and the divergence solve, the most iterations of one solve, the steps whose solve
/// was capped above its tolerance, and the solver's own mean predicted compression.
pub const CSV_COLUMNS: [&str; 21] = [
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
    "iterations_per_step",
    "divergence_iterations_per_step",
    "max_iterations",
    "non_converged_steps",
    "solver_density_error",
];

impl CollapseRun {
    /// The run's fields in the order of [`CSV_COLUMNS`].
    fn record(&self) -> [String; 21] {
        let d = self.density;
        let solve = |field: fn(&SolveSummary) -> String| {
            self.solve.as_ref().map_or_else(String::new, field)
        };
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
            solve(|s| format!("{:.3}", s.iterations_per_step)),
            solve(|s| format!("{:.3}", s.divergence_iterations_per_step)),
            solve(|s| s.max_iterations.to_string()),
            solve(|s| s.non_converged_steps.to_string()),
            solve(|s| format!("{:.3e}", s.mean_density_error)),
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
    /// Our implicit solvers' mean density-solve iterations per step (empty otherwise, and in
    /// files written before the implicit solvers).
    #[serde(default)]
    pub iterations_per_step: Option<f64>,
    /// Their steps with a capped solve.
    #[serde(default)]
    pub non_converged_steps: Option<u64>,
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

/// Our `solver` on [`solver_block_scene(3, n, solver)`](solver_block_scene) from rest to
/// `end_time` (s) on `threads` threads, at the scene's adaptive CFL step, calling `progress`
/// with the simulated time after each step.
///
/// # Panics
/// If the block scene does not build (it is fixed and tested, so this is a bug).
pub fn run_ours(
    solver: PressureSolver,
    n: usize,
    end_time: f64,
    threads: usize,
    progress: OnStep<'_>,
) -> CollapseRun {
    let scene = solver_block_scene(3, n, solver);
    run_scene(ours(solver), &scene, end_time, threads, progress)
}

/// [`run_ours`] on any `scene`, recorded as `name` (the tests' controls change one parameter).
fn run_scene(
    name: String,
    scene: &sph_core::Scene,
    end_time: f64,
    threads: usize,
    progress: OnStep<'_>,
) -> CollapseRun {
    let params = scene.run_params();
    let particles = scene
        .build::<DVec3>()
        .unwrap_or_else(|e| panic!("benchmark block: {e}"));
    let mut run = Run::new(particles, params).unwrap_or_else(|e| panic!("benchmark block: {e}"));
    let mut clock = RunClock::new(progress);
    let mut tally = SolveTally::default();
    let mut outcome = String::from("ok");
    crate::thread_pool(threads).install(|| {
        // Each step timed alone: the loop calls `Run::step` itself.
        while run.time() < end_time {
            match clock.time(|| run.step()) {
                Ok(report) => report.solve.iter().for_each(|s| tally.add(s)),
                Err(error) => {
                    outcome = format!("stopped: {error}");
                    break;
                }
            }
            let particles = run.particles();
            let fluid = (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid);
            let ratios = || fluid.map(|i| particles.density[i] / params.rho0).collect();
            clock.after_step(run.time(), ratios);
        }
    });
    let particles = run.particles();
    let max_speed = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| particles.velocity[i].length())
        .fold(0.0, f64::max);
    CollapseRun {
        solver: name,
        n_fluid: particles.fluid_count(),
        n_boundary: particles.len() - particles.fluid_count(),
        threads,
        dt_rule: dt_rule(&params),
        steps: run.steps(),
        simulated_seconds: run.time(),
        wall_seconds: clock.stepping.as_secs_f64(),
        density: clock.history.summary(),
        max_speed,
        outcome,
        solve: tally.summary(),
    }
}

/// How our adaptive step is chosen with `params`.
fn dt_rule(params: &sph_core::Params) -> String {
    let max_dt = match params.time_step {
        sph_core::TimeStep::Adaptive { max_dt, .. } => max_dt,
        sph_core::TimeStep::Fixed { dt, .. } => dt,
    };
    if params.solver.is_implicit() {
        format!(
            "adaptive: CFL dt = {} h / v_max up to {max_dt:e} s, mean compression tolerance {:e}",
            params.cfl, params.pressure_solve.density_tolerance
        )
    } else {
        format!(
            "adaptive: CFL dt = {} h / (c + v_max), c = {:.2} m/s",
            params.cfl, params.sound_speed
        )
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
        solve: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block of 6^3 (H = 0.12 m, c = 10 sqrt(2 g H) = 15.3 m/s, so `g H / c^2` = 1/200)
    /// for 0.02 s, timed by a clock of its own here too. Bounds, derived:
    ///
    /// - **Compression.** A block released at the lattice density overshoots its static
    ///   compression `rho0 g H / c^2` (0.5 %) by at most as much again: an undamped linear
    ///   spring released from its unloaded length swings to twice its static stretch. So the
    ///   largest compression is below 2 g H / c^2 = 1 % (measured 0.61 %).
    /// - **Speed.** No particle is faster than free fall over the run, `g t` = 0.196 m/s,
    ///   plus the acoustic velocity `c drho/rho0` of that compression, `2 g H / c` =
    ///   0.154 m/s. The bound is 0.35 m/s (measured 0.28 m/s).
    /// - **Stepping time.** It is the steps only. It and the progress calls (each sleeps 1 ms
    ///   here and times itself) are disjoint parts of the call, so together they fit in the
    ///   call's own time.
    ///
    /// Controls, each the same assertion on a variant with one defect:
    /// - The same block stepped with gravity 4 g (a harness that passes the wrong g) fails
    ///   both physical bounds, which are still computed from the scene's g. Its compression
    ///   and its free fall scale with g: measured 2.4 % against 1 %, and 1.13 m/s against
    ///   0.35 m/s. Its steps are unchanged (c dominates the CFL bound) and it runs to its end.
    /// - The reading of a stopwatch that also timed the progress calls, `wall_seconds +
    ///   progress`, fails the same sum: it counts the progress time twice, far more than the
    ///   call's untimed rest. `the_stopwatch_times_the_steps_only` runs such a clock.
    #[test]
    fn a_short_collapse_of_ours_is_timed_sampled_and_read_back() {
        let mut outside = Duration::ZERO;
        let mut progress = |_: f64| {
            let start = Instant::now();
            std::thread::sleep(Duration::from_millis(1));
            outside += start.elapsed();
        };
        let outer = Instant::now();
        let run = run_ours(PressureSolver::Wcsph, 6, 0.02, 1, &mut progress);
        let elapsed = outer.elapsed().as_secs_f64();
        let outside = outside.as_secs_f64();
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
        // dt is the CFL bound 0.2 h / (c + v) with c = 10 sqrt(2 g H) = 15.3 m/s at
        // H = 0.12 m: at most 0.2 * 0.04 / 15.3 = 5.2e-4 s.
        assert!(run.mean_dt() <= 5.25e-4, "mean dt {}", run.mean_dt());
        // The steps only: the stepping time and the progress calls fit in the call's time.
        assert!(
            run.wall_seconds > 0.0 && run.wall_seconds + outside <= elapsed,
            "stepping {} s and progress {outside} s, the whole call {elapsed} s",
            run.wall_seconds
        );
        // Control: a stopwatch that had timed the progress calls too would have read
        // wall_seconds + outside, and fails the same sum.
        assert!(
            run.wall_seconds + 2.0 * outside > elapsed,
            "control: progress {outside} s counted twice fits in {elapsed} s"
        );
        let (g, h): (f64, f64) = (9.81, 0.12);
        let c = 10.0 * (2.0 * g * h).sqrt();
        let compression = 2.0 * g * h / (c * c);
        let speed = g * 0.02 + 2.0 * g * h / c;
        let within = |run: &CollapseRun| {
            (
                run.density.max_compression > 0.0 && run.density.max_compression < compression,
                run.max_speed < speed,
            )
        };
        assert_eq!(
            within(&run),
            (true, true),
            "{:?} and {} m/s against 2 g H / c^2 = {compression:.4} and g t + 2 g H / c = \
             {speed:.3} m/s",
            run.density,
            run.max_speed
        );
        // WCSPH has no solve: its solve columns are empty.
        assert_eq!(run.solve, None);
        assert_eq!(record.iterations_per_step, None);

        // Control: the same block and bounds, stepped with gravity 4 g.
        let mut scene = solver_block_scene(3, 6, PressureSolver::Wcsph);
        scene.params.gravity = 4.0 * g;
        let control = run_scene("control".into(), &scene, 0.02, 1, &mut |_| {});
        assert_eq!(control.outcome, "ok", "the control runs to its end");
        assert!(
            control.mean_dt() <= 5.25e-4,
            "mean dt {}",
            control.mean_dt()
        );
        assert_eq!(
            within(&control),
            (false, false),
            "control: 4 g gives {:?} and {} m/s",
            control.density,
            control.max_speed
        );
    }

    /// The stopwatch adds a step's own time and not the sampling after it: a step that sleeps
    /// 20 ms and a sample that sleeps 20 ms leave between 20 ms and the outer time minus the
    /// sample's own time. Control: the clock used as a broken run would use it, the sample
    /// timed inside the step, fails the same bound by the sample's time.
    #[test]
    fn the_stopwatch_times_the_steps_only() {
        let nap = || std::thread::sleep(Duration::from_millis(20));
        let timed = |broken: bool| {
            let mut progress = |_: f64| {};
            let mut clock = RunClock::new(&mut progress);
            let mut sampling = Duration::ZERO;
            let mut sample = || {
                let start = Instant::now();
                nap();
                sampling += start.elapsed();
                vec![1.0]
            };
            let outer = Instant::now();
            if broken {
                clock.time(|| {
                    nap();
                    let _ = sample();
                });
                clock.after_step(SAMPLE_INTERVAL, Vec::new);
            } else {
                clock.time(nap);
                clock.after_step(SAMPLE_INTERVAL, sample);
            }
            let elapsed = outer.elapsed();
            assert_eq!(clock.history.samples(), 1);
            (clock.stepping, sampling, elapsed)
        };
        let (stepping, sampling, elapsed) = timed(false);
        assert!(
            stepping >= Duration::from_millis(20) && stepping + sampling <= elapsed,
            "stepping {stepping:?}, sampling {sampling:?}, the whole {elapsed:?}"
        );
        let (stepping, sampling, elapsed) = timed(true);
        assert!(
            stepping + sampling > elapsed,
            "control: stepping {stepping:?} with the sample {sampling:?} inside fits in {elapsed:?}"
        );
    }

    #[test]
    fn an_implicit_collapse_counts_its_iterations() {
        let run = run_ours(PressureSolver::Dfsph, 6, 0.02, 1, &mut |_| {});
        assert_eq!(
            (run.solver.as_str(), run.outcome.as_str()),
            ("ours-dfsph", "ok")
        );
        // At rest the flow bound is infinite and dt is max_dt = 5 ms: the 0.02 s take about
        // 4 steps, where WCSPH's acoustic bound of 5.2e-4 s (the test above) needs 39.
        assert!(run.mean_dt() > 2.0 * 5.25e-4, "mean dt {}", run.mean_dt());
        let solve = run.solve.expect("DFSPH's solves are counted");
        // Every density solve takes at least min_iterations = 2, the divergence solve 1.
        assert!(solve.iterations_per_step >= 2.0, "{solve:?}");
        assert!(solve.divergence_iterations_per_step >= 1.0, "{solve:?}");
        assert!(f64::from(solve.max_iterations) >= solve.iterations_per_step);
        // The tolerance 1e-3 bounds the solver's error wherever the solve converged.
        assert_eq!(solve.non_converged_steps, 0, "{solve:?}");
        assert!(solve.mean_density_error <= 1e-3, "{solve:?}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bench_collapse.csv");
        write_csv(&path, std::slice::from_ref(&run)).unwrap();
        let record = &read_csv(&path).unwrap()[0];
        let read = record.iterations_per_step.expect("the column is filled");
        // Written with 3 decimals.
        assert!((read - solve.iterations_per_step).abs() <= 5e-4, "{read}");
        assert_eq!(record.non_converged_steps, Some(0));
    }

    /// Copies the CSV `from` to `to` with only the columns whose names `keep` accepts.
    fn copy_columns(from: &Path, to: &Path, keep: impl Fn(&str) -> bool) {
        let mut reader = csv::Reader::from_path(from).unwrap();
        let headers = reader.headers().unwrap().clone();
        let kept: Vec<usize> = (0..headers.len()).filter(|&i| keep(&headers[i])).collect();
        let mut writer = csv::Writer::from_path(to).unwrap();
        writer
            .write_record(kept.iter().map(|&i| &headers[i]))
            .unwrap();
        for row in reader.records() {
            let row = row.unwrap();
            writer.write_record(kept.iter().map(|&i| &row[i])).unwrap();
        }
        writer.flush().unwrap();
    }

    #[test]
    fn a_csv_without_the_solve_columns_still_reads() {
        let run = run_ours(PressureSolver::Dfsph, 4, 0.01, 1, &mut |_| {});
        let dir = tempfile::tempdir().unwrap();
        let (path, old) = (dir.path().join("new.csv"), dir.path().join("old.csv"));
        write_csv(&path, std::slice::from_ref(&run)).unwrap();
        // bench_collapse.csv as written before the implicit solvers: the first 16 columns.
        copy_columns(&path, &old, |name| CSV_COLUMNS[..16].contains(&name));
        let records = read_csv(&old).unwrap();
        assert_eq!(records.len(), 1);
        let record = &records[0];
        assert_eq!(
            (record.iterations_per_step, record.non_converged_steps),
            (None, None)
        );
        assert_eq!(record.steps, run.steps);
        // Control: a file without one of the older columns is refused.
        let broken = dir.path().join("broken.csv");
        copy_columns(&path, &broken, |name| name != "steps");
        assert!(read_csv(&broken).is_err());
    }
}
