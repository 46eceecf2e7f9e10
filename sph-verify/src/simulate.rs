//! `sph-verify simulate SCENE.toml`: runs a user's scene (after its relaxation phase, if it has
//! a `[relax]` table: [`sph_core::relaxation`]), writing VTK frames with a ParaView
//! series file, the probes' time series (if the scene lists `[[probes]]`), the final state as
//! CSV, and a run summary into a [`RunFolder`], which first removes the previous run's files
//! there (and only those its manifest lists).
//!
//! Before the run, the scene's warnings ([`sph_core::warnings`]) are printed; they go into
//! `summary.csv` too. Fluid particles that leave the scene's domain ([`Scene::domain`]) are
//! taken out of the run and counted. A run that fails (a blow-up, too many particles lost, an
//! unconverged solve) still writes `summary.csv`, with `outcome = failed` and the error, but
//! no `final.csv`: a broken state is never written as data.
//!
//! `probes.csv` ([`ProbeFile`]'s columns) holds a sample of every probe at t = 0 and at the
//! end of the first step at or after each multiple of the scene's probe interval; the rows
//! are appended and synced at every frame and at the end, so an interrupted run leaves the
//! samples up to its last frame, every row whole.

use crate::progress::Progress;
use crate::run_folder::{RunFolder, RunFolderError, RunPlan};
use serde::Serialize;
use sph_core::io::{OutputError, write_csv_rows};
use sph_core::probes::ProbeError;
use sph_core::relaxation::RelaxReport;
use sph_core::simulation::{
    FrameWriter, Observer, ProbeLog, Run, RunError, RunStatistics, RunVisitor, every_step,
};
use sph_core::{Scene, SceneError, Simulation, Space, StepError, StepReport};
use std::convert::Infallible;
use std::path::PathBuf;
use std::time::Instant;

/// A run that could not be completed.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A step failed (blow-up, time step above the bound, too many particles lost).
    #[error(transparent)]
    Step(#[from] StepError),
    /// The output folder holds something else, or the previous run cannot be removed.
    #[error(transparent)]
    Folder(#[from] RunFolderError),
    /// No frames were asked for (`frames` must be at least 1).
    #[error("frames = 0: ask for at least 1 frame after the initial one")]
    NoFrames,
    /// Output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The probes cannot be sampled (a scene that validated has none such).
    #[error(transparent)]
    Probe(#[from] ProbeError),
}

impl From<RunError<OutputError>> for SimulateError {
    fn from(error: RunError<OutputError>) -> Self {
        match error {
            RunError::Step(error) => Self::Step(error),
            RunError::Observer(error) => Self::Output(error),
        }
    }
}

/// What a run did, as printed and written to `summary.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// 2 or 3.
    pub dim: usize,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Mean over the run of the mean fluid |rho/rho0 - 1|.
    pub mean_density_error: f64,
    /// Largest |rho/rho0 - 1| of any fluid particle during the run.
    pub max_density_error: f64,
    /// Largest fluid speed during the run (m/s).
    pub max_speed: f64,
    /// Frames written.
    pub frames: usize,
    /// Wall-clock time, relaxation included (s).
    pub wall_time: f64,
    /// Wall-clock time per step, relaxation steps included (ms).
    pub ms_per_step: f64,
    /// Probes sampled (written to `probes.csv` if any).
    pub probes: usize,
    /// Steps of the relaxation phase before the run (0 without `[relax]`).
    pub relax_steps: u64,
    /// Time relaxed (s; 0 without `[relax]`).
    pub relax_time: f64,
    /// The fluid's kinetic energy at the end of the relaxation over its peak during it (0
    /// without `[relax]`).
    pub relax_kinetic_ratio: f64,
    /// The pressure solver (`wcsph`, `iisph`, `dfsph`).
    pub solver: String,
    /// Implicit solvers: density-solve iterations per step, mean over the run (0 for WCSPH).
    pub iterations_per_step: f64,
    /// The largest number of density-solve iterations of a step.
    pub max_iterations: u32,
    /// DFSPH: divergence-solve iterations per step, mean over the run.
    pub divergence_iterations_per_step: f64,
    /// Implicit solvers: the mean over the run of the predicted compression each density
    /// solve left (the solver's own error measure).
    pub solve_density_error: f64,
    /// The largest predicted compression a density solve left.
    pub max_solve_density_error: f64,
    /// DFSPH: the mean over the run of the divergence error each divergence solve left.
    pub solve_divergence_error: f64,
    /// Steps whose solves did not reach their tolerance (`on_non_convergence = "warn"`).
    pub unconverged_steps: u64,
    /// Fluid particles that left the domain and were taken out of the run.
    pub excluded_particles: u64,
    /// `completed`, or `failed` (then `error` says why).
    pub outcome: &'static str,
    /// The error that ended a failed run (empty for a completed one).
    pub error: String,
    /// The scene's warnings ([`Scene::warnings`]), separated by ` | ` (empty if none).
    pub warnings: String,
}

/// Where a run writes.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The output folder.
    pub folder: PathBuf,
    /// Number of frames over the run (plus the initial one); `None`: the scene's.
    pub frames: Option<usize>,
    /// Write into a folder that holds entries this command did not write (they are left as
    /// they are); without it such a folder is refused ([`RunFolderError::Foreign`]). A file
    /// with a name the run writes is refused either way ([`RunFolderError::Collision`]).
    pub overwrite: bool,
}

/// Runs `scene` to its end time and writes its output. A failed run's error is returned
/// after its summary is written.
pub fn run_scene(
    scene: &Scene,
    output: &RunOutput,
    progress: &Progress,
) -> Result<RunSummary, SimulateError> {
    let mut scene = scene.clone();
    if let Some(frames) = output.frames {
        if frames == 0 {
            return Err(SimulateError::NoFrames);
        }
        scene.frames = frames;
        scene.validate()?;
    }
    run(&scene, output, progress)
}

fn run(
    scene: &Scene,
    output: &RunOutput,
    progress: &Progress,
) -> Result<RunSummary, SimulateError> {
    let start = Instant::now();
    let mut simulation = Simulation::new(scene)?;
    let warnings: Vec<String> = scene.warnings().iter().map(ToString::to_string).collect();
    for warning in &warnings {
        progress.warn(warning);
    }
    let plan = RunPlan {
        frames: scene.frames,
        probes: !scene.probes.is_empty(),
    };
    let folder = RunFolder::prepare(&output.folder, plan, output.overwrite)?;
    let mut record = Record::default();
    let result = simulation.visit(Go {
        scene,
        folder: &folder,
        progress,
        record: &mut record,
    });
    progress.finish();
    let summary = record.summary(&simulation, scene, start, &warnings, result.as_ref().err());
    let written = folder.write_summary(|w| write_summary(w, &summary));
    result?;
    written?;
    Ok(summary)
}

/// What a run has done so far, for its summary.
#[derive(Debug, Default)]
struct Record {
    statistics: RunStatistics,
    relaxed: Option<RelaxReport>,
    /// Frames written.
    frames: usize,
}

/// The run in its dimension: relaxes (with `[relax]`), then runs to the end time, writing
/// frames, probe rows and the final state.
struct Go<'a> {
    scene: &'a Scene,
    folder: &'a RunFolder,
    progress: &'a Progress,
    record: &'a mut Record,
}

impl RunVisitor for Go<'_> {
    type Output = Result<(), SimulateError>;

    fn visit<V: Space>(self, run: &mut Run<V>) -> Result<(), SimulateError> {
        let Self {
            scene,
            folder,
            progress,
            record,
        } = self;
        let relax_time = run.relaxation().map_or(0.0, |phase| phase.time);
        let mut bar = Bar::new(scene, progress, relax_time);
        if run.relaxation().is_some() {
            bar.phase = Phase::Relaxing;
            let mut relaxing = every_step(|run: &mut Run<V>, step: &StepReport| {
                bar.show(run.excluded(), step);
            });
            record.relaxed = run.relax(&mut relaxing).map_err(RunError::into_step)?;
            bar.phase = Phase::Running;
        }
        let frame_interval = scene.end_time / scene.frames as f64;
        let frames = FrameWriter::new(folder.frame_series()?, frame_interval);
        let probes = match scene.probes.is_empty() {
            true => None,
            false => Some(ProbeLog::new(
                scene.probe_sampler(run.params())?,
                folder.probe_file(&scene.probes)?,
                scene.probe_sampling_interval(),
                frame_interval,
            )),
        };
        let last = FinalState(folder);
        let mut observers = (frames, (probes, (last, (&mut record.statistics, bar))));
        let result = run.run_until(scene.end_time, &mut observers);
        record.frames = observers.0.len();
        Ok(result?)
    }
}

/// Writes `final.csv` at the end of a run that completed (a failed run's broken state is
/// never written as data).
struct FinalState<'a>(&'a RunFolder);

impl<V: Space> Observer<V> for FinalState<'_> {
    type Error = OutputError;

    fn observe(&mut self, _: &mut Run<V>, _: &StepReport) -> Result<(), OutputError> {
        Ok(())
    }

    fn finish(&mut self, run: &mut Run<V>) -> Result<(), OutputError> {
        self.0.write_final(|w| write_csv_rows(w, run.particles()))?;
        Ok(())
    }
}

/// Which part of a run the progress bar follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The damped phase before t = 0 (its own clock, from 0 to the relaxation time).
    Relaxing,
    /// The run proper, from t = 0 to the end time.
    Running,
}

/// The progress bar of a run: over the relaxation's time and then the run's, in
/// thousandths; its line shows the simulated time, the last step's dt, the step and the
/// particles that left the domain, refreshed whenever the bar moves a thousandth (so at most
/// a thousand times in a run, whatever its step count).
struct Bar<'a> {
    progress: &'a Progress,
    particles: f64,
    relax_time: f64,
    end_time: f64,
    phase: Phase,
    shown: Option<(u64, u64)>,
}

impl<'a> Bar<'a> {
    const TICKS: u64 = 1000;

    fn new(scene: &Scene, progress: &'a Progress, relax_time: f64) -> Self {
        let particles = scene.estimate().particles();
        progress.set_length(Self::TICKS);
        progress.set_message(&format!("{particles:.0} particles"));
        Self {
            progress,
            particles,
            relax_time,
            end_time: scene.end_time,
            phase: Phase::Running,
            shown: None,
        }
    }

    /// The bar's position, in thousandths of the relaxation and the run together.
    fn tick(&self, step: &StepReport) -> u64 {
        let done = match self.phase {
            Phase::Relaxing => step.time,
            Phase::Running => self.relax_time + step.time,
        };
        let total = self.relax_time + self.end_time;
        (done / total * Self::TICKS as f64).min(Self::TICKS as f64) as u64
    }

    fn show(&mut self, excluded: u64, step: &StepReport) {
        let tick = self.tick(step);
        if self.shown == Some((tick, excluded)) {
            return;
        }
        self.shown = Some((tick, excluded));
        let (clock, of) = match self.phase {
            Phase::Relaxing => ("relaxing, t", self.relax_time),
            Phase::Running => ("t", self.end_time),
        };
        self.progress.set_message(&format!(
            "{clock} = {:.4} of {of:.4} s, dt {:.2e} s, step {}, {:.0} particles, {excluded} left \
             the domain",
            step.time, step.dt, step.step, self.particles
        ));
        self.progress.set_position(tick);
    }
}

impl<V: Space> Observer<V> for Bar<'_> {
    type Error = Infallible;

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), Infallible> {
        self.show(run.excluded(), report);
        Ok(())
    }
}

impl Record {
    /// The summary of the run so far; `error` for a run that failed.
    fn summary(
        &self,
        simulation: &Simulation,
        scene: &Scene,
        start: Instant,
        warnings: &[String],
        error: Option<&SimulateError>,
    ) -> RunSummary {
        let wall_time = start.elapsed().as_secs_f64();
        let (stats, relaxed) = (&self.statistics, self.relaxed);
        let relax_steps = relaxed.map_or(0, |r| r.steps);
        let steps = simulation.steps();
        RunSummary {
            dim: simulation.dim(),
            fluid_particles: simulation.fluid_count(),
            wall_particles: simulation.len() - simulation.fluid_count(),
            steps,
            sim_time: simulation.time(),
            mean_density_error: stats.mean_density_error(),
            max_density_error: stats.max_density_error,
            max_speed: stats.max_speed,
            frames: self.frames,
            wall_time,
            ms_per_step: 1e3 * wall_time / (steps + relax_steps).max(1) as f64,
            probes: scene.probes.len(),
            relax_steps,
            relax_time: relaxed.map_or(0.0, |r| r.time),
            relax_kinetic_ratio: relaxed.map_or(0.0, |r| {
                r.final_kinetic_energy / r.peak_kinetic_energy.max(f64::MIN_POSITIVE)
            }),
            solver: simulation.params().solver.to_string(),
            iterations_per_step: stats.per_solve(stats.iterations as f64),
            max_iterations: stats.max_iterations,
            divergence_iterations_per_step: stats.per_solve(stats.divergence_iterations as f64),
            solve_density_error: stats.per_solve(stats.solve_density_error_sum),
            max_solve_density_error: stats.max_solve_density_error,
            solve_divergence_error: stats.per_solve(stats.solve_divergence_error_sum),
            unconverged_steps: stats.unconverged,
            excluded_particles: simulation.excluded(),
            outcome: if error.is_some() {
                "failed"
            } else {
                "completed"
            },
            error: error.map_or_else(String::new, ToString::to_string),
            warnings: warnings.join(" | "),
        }
    }
}

fn write_summary(w: &mut dyn std::io::Write, summary: &RunSummary) -> std::io::Result<()> {
    let mut table = csv::Writer::from_writer(w);
    table.serialize(summary).map_err(std::io::Error::other)?;
    table.flush()
}
