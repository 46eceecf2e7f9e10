//! A window of consecutive steps that a benchmark replays: the cost of an implicit step
//! depends on its iterations, which depend on the state, so the `solver_step` benchmarks
//! time the same steps of the same collapse whatever criterion's iteration count.
//!
//! [`StepWindow::new`] steps a block from rest for `settle_steps` steps (an implicit solver
//! builds its pressure field from zero in the first ones and needs many more iterations there
//! than later), keeps that state, and takes the next `window_steps` steps once, recording
//! their [`WindowStats`] (mean dt, iterations per step, capped solves). [`StepWindow::time_steps`]
//! then takes steps on, going back to the kept state after every `window_steps` steps, and
//! times the steps alone: over whole passes, the mean step it times is the mean step of the
//! window. The steps are the same in every pass (the solver's sums are taken in fixed chunks,
//! so a step is the same for any number of threads; tested below), so the recorded stats hold
//! for every pass, on any number of threads.
//!
//! The stats go beside criterion's own files ([`write_record`], [`read_records`]), where the
//! bench report reads them with the estimates.

use crate::solve_tally::{SolveSummary, SolveTally};
use serde::{Deserialize, Serialize};
use sph_core::io::{OutputError, ensure_folder, write_atomically};
use sph_core::simulation::{Run, RunError};
use sph_core::{Params, Particles, Space, StepError, StepReport};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What the steps of a window did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowStats {
    /// Steps from rest before the window.
    pub settle_steps: usize,
    /// Steps in the window.
    pub window_steps: usize,
    /// Simulated time at the window's start (s).
    pub start_time: f64,
    /// Simulated time at its end (s).
    pub end_time: f64,
    /// The implicit solves of its steps (`None` for WCSPH).
    pub solve: Option<SolveSummary>,
}

impl WindowStats {
    /// The window's mean step (s).
    pub fn mean_dt(&self) -> f64 {
        (self.end_time - self.start_time) / self.window_steps as f64
    }

    /// The stats of `reports`, the window's steps, after `settle_steps` steps that ended at
    /// `start_time` (s).
    ///
    /// # Panics
    /// If `reports` is empty.
    pub fn of(settle_steps: usize, start_time: f64, reports: &[StepReport]) -> Self {
        let last = reports.last().expect("a window of at least one step");
        let mut tally = SolveTally::default();
        reports
            .iter()
            .filter_map(|r| r.solve)
            .for_each(|s| tally.add(&s));
        Self {
            settle_steps,
            window_steps: reports.len(),
            start_time,
            end_time: last.time,
            solve: tally.summary(),
        }
    }
}

/// A run that replays one window of steps (module documentation).
#[derive(Debug)]
pub struct StepWindow<V: Space> {
    /// The run at the window's start.
    start: Run<V>,
    run: Run<V>,
    /// Steps taken since the last return to the start.
    taken: usize,
    stats: WindowStats,
}

impl<V: Space> StepWindow<V> {
    /// Steps `particles` `settle_steps` steps with `params`, keeps the state, and takes the
    /// `window_steps` steps of the window once to record their stats, on rayon's current pool.
    ///
    /// # Errors
    /// The first step that fails, in the settling or in the window.
    ///
    /// # Panics
    /// If `window_steps` is 0.
    pub fn new(
        params: &Params,
        particles: Particles<V>,
        settle_steps: usize,
        window_steps: usize,
    ) -> Result<Self, StepError> {
        assert!(window_steps > 0, "a window of at least one step");
        let mut run = Run::new(particles, *params)?;
        run.run_steps(settle_steps as u64, &mut ())
            .map_err(RunError::into_step)?;
        let start = run.clone();
        let reports = (0..window_steps)
            .map(|_| run.step())
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            stats: WindowStats::of(settle_steps, start.time(), &reports),
            run,
            taken: window_steps,
            start,
        })
    }

    /// The window's stats, recorded by [`StepWindow::new`].
    pub fn stats(&self) -> &WindowStats {
        &self.stats
    }

    /// The number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.run.particles().fluid_count()
    }

    /// Takes the next step of the window, first going back to its start if the last pass is
    /// complete.
    ///
    /// # Panics
    /// If the step fails: it did not when the window was recorded, and the steps repeat.
    pub fn step(&mut self) -> StepReport {
        self.rewind_if_done();
        let result = self.run.step();
        self.count(result)
    }

    /// The wall time of the next `steps` steps of the window ([`StepWindow::step`]), the
    /// returns to its start excluded: criterion's `iter_custom` routine.
    ///
    /// # Panics
    /// As [`StepWindow::step`].
    pub fn time_steps(&mut self, steps: u64) -> Duration {
        let mut total = Duration::ZERO;
        for _ in 0..steps {
            self.rewind_if_done();
            let start = Instant::now();
            let result = self.run.step();
            total += start.elapsed();
            self.count(result);
        }
        total
    }

    /// Back to the window's start after a complete pass.
    fn rewind_if_done(&mut self) {
        if self.taken == self.stats.window_steps {
            self.run.clone_from(&self.start);
            self.taken = 0;
        }
    }

    /// Counts a step taken.
    fn count(&mut self, result: Result<StepReport, StepError>) -> StepReport {
        self.taken += 1;
        result.unwrap_or_else(|e| panic!("a step of the window, which passed when recorded: {e}"))
    }
}

/// What became of one benchmark's window: its stats, or why it could not be recorded (a
/// step that failed in the settling or the window; criterion then has no estimate for it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "kebab-case")]
pub enum WindowRecord {
    /// The window was recorded and timed.
    Measured(WindowStats),
    /// A step failed before the window was complete.
    Failed {
        /// Steps from rest before the window.
        settle_steps: usize,
        /// Steps in the window.
        window_steps: usize,
        /// The step's error.
        reason: String,
    },
}

/// The record of one benchmark of criterion's folder `root`: a `window.json` in the
/// benchmark's folder `root/group/function/parameter`, beside criterion's `new/`.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchmarkWindow {
    /// criterion's function id (`dfsph-2d-2t`).
    pub function: String,
    /// criterion's parameter (the fluid particle count).
    pub parameter: String,
    /// The window.
    pub record: WindowRecord,
}

/// The name of a benchmark's record file.
const RECORD_FILE: &str = "window.json";

/// Writes `record` for benchmark `group/function/parameter` under criterion's folder `root`
/// (atomically), creating the folders.
pub fn write_record(
    root: &Path,
    group: &str,
    function: &str,
    parameter: &str,
    record: &WindowRecord,
) -> Result<(), OutputError> {
    let folder = root.join(group).join(function).join(parameter);
    ensure_folder(&folder)?;
    write_atomically(&folder.join(RECORD_FILE), |w| {
        serde_json::to_writer_pretty(&mut *w, record).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// Why the window records could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file or folder could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file is not the JSON [`write_record`] writes.
    #[error("{path} is not a step window's record (rerun its benchmark): {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
}

/// Every record of group `group` under criterion's folder `root`, in path order; none if
/// the group has no folder.
pub fn read_records(root: &Path, group: &str) -> Result<Vec<BenchmarkWindow>, RecordError> {
    let mut found = Vec::new();
    for function in subfolders(&root.join(group))? {
        for parameter in subfolders(&function)? {
            let path = parameter.join(RECORD_FILE);
            if !path.is_file() {
                continue;
            }
            let text = std::fs::read_to_string(&path).map_err(|source| RecordError::Read {
                path: path.clone(),
                source,
            })?;
            let record = serde_json::from_str(&text)
                .map_err(|source| RecordError::Parse { path, source })?;
            let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
            found.push(BenchmarkWindow {
                function: name(&function).unwrap_or_default(),
                parameter: name(&parameter).unwrap_or_default(),
                record,
            });
        }
    }
    Ok(found)
}

/// The folders in `folder`, sorted; none if it does not exist.
fn subfolders(folder: &Path) -> Result<Vec<PathBuf>, RecordError> {
    let read_error = |source| RecordError::Read {
        path: folder.to_owned(),
        source,
    };
    let entries = match std::fs::read_dir(folder) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(read_error(e)),
    };
    let mut folders = Vec::new();
    for entry in entries {
        let path = entry.map_err(read_error)?.path();
        if path.is_dir() {
            folders.push(path);
        }
    }
    folders.sort();
    Ok(folders)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver_block::solver_block_scene;
    use crate::thread_pool;
    use sph_core::PressureSolver;
    use sph_core::glam::DVec2;

    /// The DFSPH block of 24^2 = 576 fluid particles (3 chunks of the solver's 256, so that
    /// its sums really are split between threads), 6 steps from rest, a window of 4.
    fn window(threads: usize) -> StepWindow<DVec2> {
        let scene = solver_block_scene(2, 24, PressureSolver::Dfsph);
        let particles = scene.build::<DVec2>().unwrap();
        thread_pool(threads)
            .install(|| StepWindow::new(&scene.run_params(), particles, 6, 4))
            .unwrap()
    }

    fn pass(window: &mut StepWindow<DVec2>, threads: usize) -> Vec<StepReport> {
        let steps = window.stats().window_steps;
        thread_pool(threads).install(|| (0..steps).map(|_| window.step()).collect())
    }

    #[test]
    fn a_window_replays_the_steps_it_recorded() {
        let mut window = window(2);
        let stats = *window.stats();
        // Continuing from the end of the recording instead of going back (the control):
        // a later step, from t = end_time on.
        let later = window.run.clone().step().unwrap();
        let first = pass(&mut window, 2);
        let second = pass(&mut window, 2);
        assert_eq!(first, second, "two passes of the window differ");
        assert_eq!(WindowStats::of(6, stats.start_time, &first), stats);
        assert!(
            first[0].time < stats.end_time && later.time > stats.end_time,
            "the replay starts at {} s, the continuation at {} s, the window ends at {} s",
            first[0].time,
            later.time,
            stats.end_time
        );
        assert_eq!((first[0].step, later.step), (7, 11));
        // DFSPH's steps report their solves, with at least min_iterations = 2.
        let solve = stats.solve.expect("DFSPH's solves");
        assert!(solve.iterations_per_step >= 2.0, "{stats:?}");
        assert!(solve.divergence_iterations_per_step >= 1.0, "{stats:?}");
        assert!(
            stats.mean_dt() > 0.0 && stats.mean_dt() <= 5e-3,
            "{stats:?}"
        );
    }

    #[test]
    fn the_window_steps_are_the_same_on_one_and_two_threads() {
        let mut window = window(2);
        let two = pass(&mut window, 2);
        let one = pass(&mut window, 1);
        // Exactly equal: every sum is taken in the same chunks in the same order.
        assert_eq!(one, two);
        // Control: a fluid particle's start velocity perturbed by 1e-9 m/s, far below
        // anything physical (the block falls at 0.3 m/s), changes the steps, so that the
        // equality above is not the comparison of a constant.
        let start = window.start.particles_mut();
        let fluid = (0..start.len()).find(|&i| start.kind[i] == sph_core::Kind::Fluid);
        start.velocity[fluid.unwrap()].x += 1e-9;
        let perturbed = pass(&mut window, 2);
        assert_ne!(perturbed, two);
    }

    #[test]
    fn time_steps_times_whole_passes_and_counts_the_steps() {
        let mut window = window(1);
        let steps = 2 * window.stats().window_steps as u64 + 1;
        let elapsed = window.time_steps(steps);
        assert!(elapsed > Duration::ZERO);
        // 9 steps are two passes of 4 and one step: the next is the window's second.
        let next = window.step();
        assert_eq!(next.step, 6 + 2);
    }

    #[test]
    fn records_are_written_beside_criterion_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let stats = WindowStats {
            settle_steps: 40,
            window_steps: 20,
            start_time: 0.1,
            end_time: 0.14,
            solve: Some(SolveSummary {
                iterations_per_step: 7.5,
                divergence_iterations_per_step: 1.25,
                max_iterations: 31,
                non_converged_steps: 1,
                mean_density_error: 9.5e-4,
            }),
        };
        assert!(
            (stats.mean_dt() - 2e-3).abs() < 1e-15,
            "{}",
            stats.mean_dt()
        );
        let failed = WindowRecord::Failed {
            settle_steps: 40,
            window_steps: 20,
            reason: "blow-up at step 11".into(),
        };
        let root = dir.path();
        write_record(
            root,
            "solver_step",
            "dfsph-2d-2t",
            "8100",
            &WindowRecord::Measured(stats),
        )
        .unwrap();
        write_record(root, "solver_step", "iisph-2d-2t", "65536", &failed).unwrap();
        // criterion's own folders and another group's are no records.
        std::fs::create_dir_all(root.join("solver_step/dfsph-2d-2t/8100/new")).unwrap();
        std::fs::create_dir_all(root.join("step/cubic-2d-2t/8100")).unwrap();
        let records = read_records(root, "solver_step").unwrap();
        assert_eq!(
            records,
            [
                BenchmarkWindow {
                    function: "dfsph-2d-2t".into(),
                    parameter: "8100".into(),
                    record: WindowRecord::Measured(stats),
                },
                BenchmarkWindow {
                    function: "iisph-2d-2t".into(),
                    parameter: "65536".into(),
                    record: failed,
                },
            ]
        );
        assert_eq!(read_records(root, "step").unwrap(), []);
        assert_eq!(
            read_records(&root.join("nothing"), "solver_step").unwrap(),
            []
        );
        // A broken record is named.
        let broken = root.join("solver_step/dfsph-2d-2t/8100/window.json");
        std::fs::write(&broken, "{\"outcome\": \"measured\"}").unwrap();
        let error = read_records(root, "solver_step").unwrap_err();
        assert!(
            matches!(&error, RecordError::Parse { path, .. } if *path == broken),
            "{error}"
        );
    }
}
