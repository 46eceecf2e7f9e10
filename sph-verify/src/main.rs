//! `sph-verify`: runs sph-lab's checks and writes the comparison report.

use anyhow::Context;
use clap::{Args, FromArgMatches};
use sph_core::kernels::KernelSetName;
use sph_core::survival::advice::{self, AdviceError, AdviceRequest, Shape, Sizes, Water};
use sph_core::survival::calibration::CalibrationOptions;
use sph_core::{Scene, SceneError};
use sph_verify::advise::{
    advice_table, calibration_progress, command_line, flag, iterate_table, scene_file, time_steps,
};
use sph_verify::checks::{CHECKS, Size, sections};
use sph_verify::pages;
use sph_verify::progress::Progress;
use sph_verify::report::Report;
use sph_verify::simulate::{RunOutput, run_scene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Runs sph-lab's verification checks and writes CSV tables (results/), plots as PNG and SVG
/// (plots/) and results/summary.md into the output folder. The subcommands are built in
/// [`command`]: `all`, one per registered check ([`CHECKS`]), and `simulate`.
#[derive(Debug, Args)]
#[command(version, about, long_about = None)]
struct Cli {
    /// Output folder: results/ and plots/ go inside it [default: the workspace's data/; for
    /// `simulate`, data/runs/SCENE-NAME/].
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    /// Smaller sweeps, for a fast look (seconds instead of minutes).
    #[arg(long, global = true, conflicts_with = "full")]
    quick: bool,
    /// Larger sweeps where a check has a longer study (impact: dx = 2.5 mm, every factor at
    /// 5 mm, and 3D; about an hour on two cores).
    #[arg(long, global = true)]
    full: bool,
}

/// Runs a scene file: VTK frames + ParaView series (frames/frame.pvd), probes.csv (if the
/// scene lists [[probes]]), final.csv and summary.csv in the output folder, with
/// sph-run.manifest listing them, replacing those of a previous run there. Only files a
/// manifest lists are ever replaced or removed; a folder that holds anything else is refused
/// (see --overwrite).
#[derive(Debug, Args)]
struct SimulateArgs {
    /// The scene file (TOML; examples in data/scenes/).
    scene: PathBuf,
    /// Frames to write over the run after the initial one, at least 1 (default: the scene's
    /// `frames`).
    #[arg(long, value_parser = frame_count())]
    frames: Option<usize>,
    /// Write into an output folder that holds files simulate did not write: they are kept,
    /// and only the files its manifest lists are replaced. A file with a name simulate
    /// writes (summary.csv, final.csv, probes.csv, frames/) that no manifest lists is refused
    /// even so.
    #[arg(long)]
    overwrite: bool,
}

/// Prints a complete, validated parameter set for a volume or a block of water (spacing, h,
/// mass with its calibration, sound speed and the density variation it implies, the
/// time-step bounds, the run's size and its estimated wall time from steps timed here) and
/// can write it as a scene file that `simulate` runs.
///
/// The water is either a volume (--volume) in a shape's fixed proportions, or a block's
/// sizes (--fluid, with --tank). By volume, both shapes hold a block b wide and 2b high (b
/// deep in 3D), V = 2 b^3: a column fills a tank of its own width (height H = (4 V)^(1/3)); a
/// dam break is the block (a = b) against the end wall of a tank 4a long and 2.5a high, with
/// pressure probes on the far wall. By sizes, the block stands against the x = 0 wall of the
/// tank: a column if it fills the tank's length (and depth), a dam break if it is shorter. A
/// 2D scene is a slice of the volume as deep as the block is wide. The scene uses form A, the
/// clamped linear equation of state and artificial viscosity (alpha 0.05); a column relaxes
/// before its run.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("water").args(["volume", "fluid"]).required(true)))]
struct AdviseArgs {
    /// Volume of water (litres, > 0), in --shape's proportions. Or give --fluid instead.
    #[arg(
        long,
        value_name = "LITRES",
        allow_negative_numbers = true,
        conflicts_with = "fluid"
    )]
    volume: Option<f64>,
    /// The block of water's width and height in metres, WxH (WxHxD in 3D, D its depth), e.g.
    /// 0.3x0.6: it stands against the x = 0 wall of --tank, and its volume follows (in 2D, a
    /// slice W deep). Without --tank, the block is in --shape's tank for it: by default a
    /// column in a tank of its own width, 1.25 H high (what --volume gives); with --shape
    /// dam-break, a tank 4 W long and 1.25 H high. The height is kept and the width (and
    /// depth) rounded to whole particle spacings; the table says by how much. Instead of
    /// --volume.
    #[arg(long, value_name = "WxH[xD]", allow_hyphen_values = true)]
    fluid: Option<Sizes>,
    /// The tank's inner length and height in metres, LxH (LxHxD in 3D), e.g. 1.2x0.75, open
    /// at the top: the block is a column if it fills the tank's length (and depth), a dam
    /// break with far-wall probes if it is shorter. The block must fit, and a dam break's
    /// tank must be higher than its block by at least a spacing. Rounded to whole spacings
    /// like the block.
    #[arg(
        long,
        value_name = "LxH[xD]",
        allow_hyphen_values = true,
        requires = "fluid",
        conflicts_with_all = ["shape", "volume"]
    )]
    tank: Option<Sizes>,
    /// Fluid particles wanted: the spacing makes the block a whole lattice of about this many
    /// (by volume, the m x 2m (x m) lattice nearest it; by sizes, H/dx spacings high with the
    /// count nearest this, or a row from it if that rounds the other sizes less); at least
    /// enough for a block 3 h across its narrowest side (72 in 2D and 432 in 3D by volume at
    /// h = 2 dx).
    #[arg(long, value_name = "N")]
    particles: usize,
    /// Dimension: 2 (a slice) or 3.
    #[arg(long, default_value_t = advice::DEFAULT_DIM, value_parser = dimension())]
    dim: usize,
    /// Kernel set (density / pressure / viscosity kernels).
    #[arg(long, value_name = "NAME", default_value_t = advice::DEFAULT_KERNEL_SET,
          value_parser = kernel_set())]
    kernel_set: KernelSetName,
    /// Sound speed c (m/s) [default: sqrt(2 g H / ETA), the speed for the target density
    /// variation]; one that implies a density variation (sqrt(2 g H)/c)^2 above 10 % is
    /// refused.
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    sound_speed: Option<f64>,
    /// Shape of the water by --volume, or of the tank for --fluid without --tank (a column's
    /// own width, or 4 W long for a dam break).
    #[arg(long, default_value_t = Shape::Column, value_parser = shape())]
    shape: Shape,
    /// Support radius h over the particle spacing (1.2 to 20).
    #[arg(long, value_name = "R", default_value_t = advice::DEFAULT_H_OVER_DX,
          allow_negative_numbers = true)]
    h_over_dx: f64,
    /// Target relative density variation ETA = (sqrt(2 g H)/c)^2, which sets the sound speed
    /// when --sound-speed is not given (above 0, at most 0.1).
    #[arg(long, value_name = "ETA", default_value_t = advice::DEFAULT_DENSITY_VARIATION,
          allow_negative_numbers = true)]
    density_variation: f64,
    /// Keep the lattice mass: skip the calibration, whose settling runs take seconds to
    /// minutes (it lowers or raises the mass until the settled interior's mean density is
    /// within 0.5 % of rho0).
    #[arg(long)]
    no_calibrate: bool,
    /// Write the parameter set as a scene file (atomically), for `sph-verify simulate`. An
    /// existing file is refused unless --overwrite is given.
    #[arg(long, value_name = "SCENE.toml")]
    write: Option<PathBuf>,
    /// With --write: replace an existing file (a link of that name is replaced, its target
    /// left alone).
    #[arg(long, requires = "write")]
    overwrite: bool,
}

impl AdviseArgs {
    /// The water asked for: the volume in its shape, or the block in its tank (or in the
    /// shape's tank for it).
    fn water(&self) -> Water {
        match (self.volume, self.fluid, self.tank) {
            (_, Some(fluid), Some(tank)) => Water::Block { fluid, tank },
            (_, Some(fluid), None) => Water::block_in(fluid, self.shape),
            // clap requires one of --volume and --fluid.
            (volume, None, _) => Water::Volume {
                volume_litres: volume.unwrap_or(f64::NAN),
                shape: self.shape,
            },
        }
    }
}

/// `--dim`: 2 or 3.
fn dimension() -> impl clap::builder::TypedValueParser<Value = usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(2..=3)
}

/// `--kernel-set`: one of the kernel sets' names.
fn kernel_set() -> impl clap::builder::TypedValueParser<Value = KernelSetName> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(KernelSetName::ALL.map(KernelSetName::as_str))
        .try_map(|name| name.parse::<KernelSetName>())
}

/// `--shape`: column or dam-break.
fn shape() -> impl clap::builder::TypedValueParser<Value = Shape> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Shape::ALL.map(Shape::as_str))
        .try_map(|name| name.parse::<Shape>())
}

/// The subcommand that runs every check, in registry order (also the default).
const ALL: &str = "all";
/// The subcommand that runs a scene file.
const SIMULATE: &str = "simulate";
/// The subcommand that advises a parameter set.
const ADVISE: &str = "advise";

/// The command line: `all`, a subcommand per registered check, `simulate`, `advise`, and the
/// global options.
fn command() -> clap::Command {
    let checks = CHECKS
        .iter()
        .map(|check| clap::Command::new(check.name()).about(check.about()));
    let subcommands = clap::Command::new(env!("CARGO_PKG_NAME"))
        .subcommand(clap::Command::new(ALL).about("Every check, in order"))
        .subcommands(checks)
        .subcommand(SimulateArgs::augment_args(clap::Command::new(SIMULATE)))
        .subcommand(AdviseArgs::augment_args(clap::Command::new(ADVISE)));
    // The global options after the subcommands, so that a subcommand's help lists its own
    // options first (clap numbers subcommands and options in the order they are added).
    Cli::augment_args(subcommands)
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

/// Runs the command; a failure prints `error: MESSAGE` and each further cause once (never a
/// backtrace, whatever `RUST_BACKTRACE` says) and exits 1; a usage error exits 2 (clap).
fn main() -> ExitCode {
    let matches = command().get_matches();
    let parsed = Cli::from_arg_matches(&matches).and_then(|cli| {
        let chosen = match matches.subcommand() {
            Some((SIMULATE, args)) => Chosen::Simulate(SimulateArgs::from_arg_matches(args)?),
            Some((ADVISE, args)) => Chosen::Advise(AdviseArgs::from_arg_matches(args)?),
            chosen => Chosen::Checks(chosen.map_or(ALL, |(name, _)| name).to_owned()),
        };
        Ok((cli, chosen))
    });
    let (cli, chosen) = match parsed {
        Ok(parsed) => parsed,
        Err(error) => error.exit(),
    };
    let result = match chosen {
        Chosen::Simulate(args) => simulate(&args, cli.out),
        Chosen::Advise(args) => advise(&args),
        Chosen::Checks(name) => run_checks(&name, cli),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprint!("{}", error_report(&error));
            ExitCode::FAILURE
        }
    }
}

/// What the command line asked for.
enum Chosen {
    Simulate(SimulateArgs),
    Advise(AdviseArgs),
    Checks(String),
}

/// `error: MESSAGE`, then `  caused by: CAUSE` for each cause in the chain whose text the
/// lines before do not already hold (an error that quotes its source would print it twice),
/// one line each, with control characters escaped.
fn error_report(error: &anyhow::Error) -> String {
    let mut shown = Vec::new();
    let mut report = String::new();
    for (k, cause) in error.chain().enumerate() {
        let text = escape_controls(&cause.to_string());
        if shown.iter().any(|earlier: &String| earlier.contains(&text)) {
            continue;
        }
        let label = if k == 0 { "error" } else { "  caused by" };
        report.push_str(&format!("{label}: {text}\n"));
        shown.push(text);
    }
    report
}

/// `text` with control characters other than newline and tab shown as escapes (`\u{0}`), so
/// that raw bytes of a file never reach the terminal.
fn escape_controls(text: &str) -> String {
    text.chars()
        .flat_map(|c| match c {
            '\n' | '\t' => vec![c],
            c if c.is_control() => c.escape_unicode().collect(),
            c => vec![c],
        })
        .collect()
}

/// Runs the check `chosen` (every check for `all`) into the report folder and says where the
/// summary is.
fn run_checks(chosen: &str, cli: Cli) -> anyhow::Result<()> {
    let out = cli.out.unwrap_or_else(default_out);
    let report = Report::new(&out, sections())
        .with_context(|| format!("output folder {}", out.display()))?;
    let size = if cli.quick {
        Size::Quick
    } else if cli.full {
        Size::Full
    } else {
        Size::Default
    };
    let chosen = CHECKS
        .iter()
        .filter(|check| chosen == ALL || check.name() == chosen);
    for check in chosen {
        check
            .run(size, &report)
            .and_then(|()| pages::write_check_page(&report, *check))
            .with_context(|| format!("writing the {} report", check.name()))?;
    }
    report
        .write_timings(size.as_str())
        .context("writing the timings")?;
    let index = pages::write_index(&report).context("writing the index of the pages")?;
    if out == default_out() {
        let readme = out.with_file_name("README.md");
        pages::update_readme(&report, &readme)
            .with_context(|| format!("rewriting the verdicts of {}", readme.display()))?;
    }
    println!("summary: {}", report.results().join("summary.md").display());
    println!("pages: {}", index.display());
    Ok(())
}

/// The scene file's name without its extension, which names its default output folder.
fn scene_name(scene_path: &Path) -> String {
    scene_path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
}

/// Runs `args.scene` into `out` (default: data/runs/SCENE-NAME/) and says what it did.
fn simulate(args: &SimulateArgs, out: Option<PathBuf>) -> anyhow::Result<()> {
    let scene_path = &args.scene;
    let output = RunOutput {
        folder: out.unwrap_or_else(|| default_out().join("runs").join(scene_name(scene_path))),
        frames: args.frames,
        overwrite: args.overwrite,
    };
    let scene = Scene::from_file(scene_path).map_err(|error| match error {
        // These already name the file.
        SceneError::Read { .. } | SceneError::Parse { .. } => anyhow::Error::new(error),
        other => anyhow::Error::new(other).context(format!("scene file {}", scene_path.display())),
    })?;
    let name = scene_name(scene_path);
    let progress = Progress::bar(&name);
    let s = run_scene(&scene, &output, &progress)?;
    println!(
        "{name}: {}D, {} fluid + {} wall particles, {} steps to t = {:.3} s, \
         mean |rho/rho0 - 1| = {:.2e}, max {:.2e}, max speed {:.3} m/s, {} left the domain, \
         {:.1} s wall ({:.2} ms/step)",
        s.dim,
        s.fluid_particles,
        s.wall_particles,
        s.steps,
        s.sim_time,
        s.mean_density_error,
        s.max_density_error,
        s.max_speed,
        s.excluded_particles,
        s.wall_time,
        s.ms_per_step
    );
    if s.solver != "wcsph" {
        println!(
            "{}: {:.2} density-solve iterations per step (at most {}), {:.2} divergence-solve \
             iterations; predicted compression left {:.2e} (mean), {:.2e} (max); divergence \
             error left {:.2e}",
            s.solver,
            s.iterations_per_step,
            s.max_iterations,
            s.divergence_iterations_per_step,
            s.solve_density_error,
            s.max_solve_density_error,
            s.solve_divergence_error
        );
        if s.unconverged_steps > 0 {
            println!(
                "warning: {} of {} steps did not reach the solver's tolerance \
                 (pressure_solve.on_non_convergence = \"warn\")",
                s.unconverged_steps, s.steps
            );
        }
    }
    if s.relax_steps > 0 {
        println!(
            "relaxed for {:.3} s ({} steps) before t = 0: kinetic energy at its end {:.2e} of its peak",
            s.relax_time, s.relax_steps, s.relax_kinetic_ratio
        );
    }
    println!(
        "output: {} (open frames/frame.pvd in ParaView)",
        output.folder.display()
    );
    Ok(())
}

/// Prints the advice for `args` (and writes its scene file with `--write`).
fn advise(args: &AdviseArgs) -> anyhow::Result<()> {
    let request = AdviceRequest {
        water: args.water(),
        particles: args.particles,
        dim: args.dim,
        kernel_set: args.kernel_set,
        sound_speed: args.sound_speed,
        h_over_dx: args.h_over_dx,
        density_variation: args.density_variation,
        calibration: (!args.no_calibrate).then(CalibrationOptions::default),
    };
    let (progress, on_run) = calibration_progress(request.calibration.as_ref());
    let advice = advice::advise(&request, on_run);
    progress.finish();
    if let Some(runs) = advice.as_ref().err().and_then(AdviceError::settling_runs) {
        println!("settling runs of the calibration:\n{}", iterate_table(runs));
    }
    let advice = advice.map_err(|error| anyhow::anyhow!("{}", error.named(flag)))?;
    let timing = time_steps(advice.scene()).context("timing the scene's first steps")?;
    print!("{}", advice_table(&advice, timing.as_ref()));
    if let Some(path) = &args.write {
        let text = scene_file(&advice, &command_line(&request));
        sph_verify::advise::write_scene(path, &text, args.overwrite)?;
        println!(
            "scene: {} (run: sph-verify simulate {})",
            path.display(),
            path.display()
        );
    }
    Ok(())
}
