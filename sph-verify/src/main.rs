//! `sph-verify`: runs sph-lab's checks and writes the comparison report.

use anyhow::Context;
use clap::{Parser, Subcommand};
use sph_core::{Scene, SceneError};
use sph_verify::checks::hydrostatic::{self, HydrostaticCheckConfig, write_hydrostatic_report};
use sph_verify::checks::kernels::{self, KernelCheckConfig, write_kernel_report};
use sph_verify::checks::momentum::drift::{self, DriftCheckConfig, write_drift_report};
use sph_verify::checks::momentum::{self, MomentumCheckConfig, write_momentum_report};
use sph_verify::progress::Progress;
use sph_verify::report::{Report, ReportError};
use sph_verify::simulate::{RunOutput, run_scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs sph-lab's verification checks and writes CSV tables (results/), plots as PNG and SVG
/// (plots/) and results/summary.md into the output folder.
#[derive(Debug, Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    /// Which check to run (default: all).
    #[command(subcommand)]
    command: Option<Command>,
    /// Output folder: results/ and plots/ go inside it [default: the workspace's data/; for
    /// `simulate`, data/runs/SCENE-NAME/].
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    /// Smaller sweeps, for a fast look (seconds instead of minutes).
    #[arg(long, global = true)]
    quick: bool,
}

#[derive(Debug, Clone, Subcommand)]
enum Command {
    /// Every check, in order.
    All,
    /// Kernel normalisation, derivatives against finite differences, lattice sums.
    Kernels,
    /// Momentum conservation: force and torque sums of every pressure form and viscosity on
    /// random clouds, then the drift of momentum, angular momentum and energy over a free
    /// blob for every form, kernel set and integrator.
    Momentum,
    /// The settled hydrostatic column: pressure against depth for every form and kernel set,
    /// 2D at three resolutions and 3D at one.
    Hydrostatic,
    /// Runs a scene file: VTK frames + ParaView series (frames/frame.pvd), final.csv and
    /// summary.csv in the output folder, replacing those of a previous run there. A folder
    /// that holds anything else is refused (see --overwrite).
    Simulate {
        /// The scene file (TOML; examples in data/scenes/).
        scene: PathBuf,
        /// Frames to write over the run after the initial one, at least 1 (default: the
        /// scene's `frames`).
        #[arg(long, value_parser = frame_count())]
        frames: Option<usize>,
        /// Write into an output folder that holds files simulate did not write: they are kept,
        /// and only simulate's own files (frames/frame_NNNNN.vtk, frames/frame.pvd, final.csv,
        /// summary.csv) are replaced.
        #[arg(long)]
        overwrite: bool,
    },
}

/// `--frames`: a whole number, at least 1 (0 used to become 1 silently).
fn frame_count() -> impl clap::builder::TypedValueParser<Value = usize> {
    use clap::builder::TypedValueParser;
    clap::builder::RangedU64ValueParser::<usize>::new().try_map(|frames| match frames {
        0 => Err("at least 1 frame is needed after the initial one (use --frames 1 for the initial and final states only)"),
        frames => Ok(frames),
    })
}

/// The workspace's `data/` folder.
fn default_out() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("data"), |root| root.join("data"))
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let command = cli.command.unwrap_or(Command::All);
    if let Command::Simulate {
        scene,
        frames,
        overwrite,
    } = &command
    {
        let output = RunOutput {
            folder: cli
                .out
                .unwrap_or_else(|| default_out().join("runs").join(scene_name(scene))),
            frames: *frames,
            overwrite: *overwrite,
        };
        return simulate(scene, &output);
    }
    let out = cli.out.unwrap_or_else(default_out);
    let report = Report::new(&out).with_context(|| format!("output folder {}", out.display()))?;
    if matches!(command, Command::All | Command::Kernels) {
        let config = KernelCheckConfig::new(cli.quick);
        run_check(
            &report,
            "kernels",
            |p| kernels::run(&config, p),
            write_kernel_report,
        )?;
    }
    if matches!(command, Command::All | Command::Momentum) {
        let config = MomentumCheckConfig::default();
        run_check(
            &report,
            "momentum",
            |p| momentum::run(&config, p),
            write_momentum_report,
        )?;
        let config = DriftCheckConfig::new(cli.quick);
        run_check(
            &report,
            "momentum-drift",
            |p| drift::run(&config, p),
            write_drift_report,
        )?;
    }
    if matches!(command, Command::All | Command::Hydrostatic) {
        let config = HydrostaticCheckConfig::new(cli.quick);
        run_check(
            &report,
            "hydrostatic",
            |p| hydrostatic::run(&config, p),
            write_hydrostatic_report,
        )?;
    }
    println!("summary: {}", report.results().join("summary.md").display());
    Ok(())
}

/// The scene file's name without its extension, which names its default output folder.
fn scene_name(scene_path: &Path) -> String {
    scene_path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
}

fn simulate(scene_path: &Path, output: &RunOutput) -> anyhow::Result<()> {
    let scene = Scene::from_file(scene_path).map_err(|error| match error {
        // These already name the file.
        SceneError::Read { .. } | SceneError::Parse { .. } => anyhow::Error::new(error),
        other => anyhow::Error::new(other).context(format!("scene file {}", scene_path.display())),
    })?;
    let name = scene_name(scene_path);
    let progress = Progress::bar(&name);
    let s = run_scene(&scene, output, &progress)?;
    println!(
        "{name}: {}D, {} fluid + {} wall particles, {} steps to t = {:.3} s, \
         mean |rho/rho0 - 1| = {:.2e}, max {:.2e}, max speed {:.3} m/s, {:.1} s wall ({:.2} ms/step)",
        s.dim,
        s.fluid_particles,
        s.wall_particles,
        s.steps,
        s.sim_time,
        s.mean_density_error,
        s.max_density_error,
        s.max_speed,
        s.wall_time,
        s.ms_per_step
    );
    println!(
        "output: {} (open frames/frame.pvd in ParaView)",
        output.folder.display()
    );
    Ok(())
}

/// Runs one check with a progress bar, writes its report and says how long it took.
fn run_check<C>(
    report: &Report,
    name: &str,
    check: impl FnOnce(&Progress) -> C,
    write: impl FnOnce(&Report, &C) -> Result<Vec<PathBuf>, ReportError>,
) -> anyhow::Result<()> {
    let start = Instant::now();
    let progress = Progress::bar(name);
    let result = check(&progress);
    progress.finish();
    let files = write(report, &result).with_context(|| format!("writing the {name} report"))?;
    let seconds = start.elapsed().as_secs_f64();
    println!("{name}: {} files in {seconds:.1} s", files.len());
    Ok(())
}
