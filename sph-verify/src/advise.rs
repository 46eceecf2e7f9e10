//! `sph-verify advise`: a complete parameter set for a volume of water
//! ([`sph_core::survival::advice`]) as a readable table, a measured cost per step, and the
//! scene file that `sph-verify simulate` runs.
//!
//! The run time is not modelled but measured: [`time_steps`] builds the scene and times its
//! first [`TIMING_STEPS`] steps (at most [`TIMING_BUDGET`] seconds of them) on this machine,
//! and the table multiplies the cost per step by the estimated step counts. Scenes above
//! [`TIMING_MAX_PARTICLES`] are not built (their estimate says so).

use crate::progress::Progress;
use sph_core::io::{OutputError, write_atomically, write_new_atomically};
use sph_core::survival::advice::{Advice, AdviceOption, AdviceRequest, Shape};
use sph_core::survival::calibration::{CalibrationOptions, Settled};
use sph_core::{BoundKind, Scene, SceneError, Simulation, StepBounds, StepError, StepReport};
use std::fmt::{self, Write as _};
use std::path::Path;
use std::time::Instant;

/// Steps [`time_steps`] takes at most.
pub const TIMING_STEPS: u64 = 100;
/// Wall-clock seconds after which [`time_steps`] stops (after at least two steps).
pub const TIMING_BUDGET: f64 = 2.0;
/// The most particles (fluid and wall) a scene may have for its steps to be timed: about 70
/// ms a step at the engine's 350 ns per particle and step.
pub const TIMING_MAX_PARTICLES: f64 = 2e5;

/// How much lower than with the lattice mass the calibrated water may settle (as a fraction of
/// its height) before the table notes it: 1 %, four times the lattice mass's own compression
/// at the default 1 % density variation (a column's mean compression is `g H / (2 c^2)`, a
/// quarter of `(sqrt(2 g H)/c)^2`).
pub const VOLUME_NOTE: f64 = 0.01;

/// The flag by which `advise` takes a request's option (`--no-calibrate` leaves the
/// calibration out), and names it in errors
/// ([`AdviceError::named`](sph_core::survival::advice::AdviceError::named)).
pub fn flag(option: AdviceOption) -> &'static str {
    match option {
        AdviceOption::Volume => "--volume",
        AdviceOption::Particles => "--particles",
        AdviceOption::Dim => "--dim",
        AdviceOption::SoundSpeed => "--sound-speed",
        AdviceOption::HOverDx => "--h-over-dx",
        AdviceOption::DensityVariation => "--density-variation",
        AdviceOption::Calibration => "--no-calibrate",
    }
}

/// The first steps of a scene, timed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTiming {
    /// The first step (its dt and the bounds it was chosen from).
    pub first: StepReport,
    /// Steps timed (after the first, which also builds the neighbour grid).
    pub timed_steps: u64,
    /// Wall-clock seconds per step over them.
    pub seconds_per_step: f64,
}

/// Why the steps could not be timed.
#[derive(Debug, thiserror::Error)]
pub enum TimingError {
    /// The scene does not build.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A step failed.
    #[error(transparent)]
    Step(#[from] StepError),
}

/// Times the first steps of `scene`'s run (the relaxation's, for a scene with one: the same
/// parameters), or `None` for a scene above [`TIMING_MAX_PARTICLES`].
pub fn time_steps(scene: &Scene) -> Result<Option<StepTiming>, TimingError> {
    if scene.estimate().particles() > TIMING_MAX_PARTICLES {
        return Ok(None);
    }
    let mut simulation = Simulation::new(scene)?;
    let first = simulation.step()?;
    let start = Instant::now();
    let mut timed_steps = 0;
    while timed_steps < TIMING_STEPS - 1
        && (timed_steps == 0 || start.elapsed().as_secs_f64() < TIMING_BUDGET)
    {
        simulation.step()?;
        timed_steps += 1;
    }
    Ok(Some(StepTiming {
        first,
        timed_steps,
        seconds_per_step: start.elapsed().as_secs_f64() / timed_steps as f64,
    }))
}

/// A progress bar over a calibration's settling runs (none without a calibration), and the
/// callback that advances it after each run with the run's mass and density.
pub fn calibration_progress(
    calibration: Option<&CalibrationOptions>,
) -> (Progress, impl FnMut(&Settled)) {
    let progress = match calibration {
        Some(options) => {
            let bar = Progress::bar("calibration");
            bar.set_length(options.max_runs as u64);
            bar
        }
        None => Progress::hidden(),
    };
    progress.set_message("settling runs (relax, free, window)");
    let bar = progress.clone();
    let mut runs = 0;
    let on_run = move |run: &Settled| {
        runs += 1;
        bar.inc(1);
        bar.set_message(&format!(
            "run {runs}: m = {}, rho/rho0 = {:.5}",
            Sig(run.mass),
            run.mean_density_ratio
        ));
    };
    (progress, on_run)
}

/// `x` to four significant digits without trailing zeros: plainly from 1e-3 to 1e5, in
/// scientific notation else (padded to a width like a string, so it lines up in columns).
struct Sig(f64);

impl fmt::Display for Sig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let magnitude = x.abs().log10().floor();
        let text = if (-3.0..5.0).contains(&magnitude) {
            let decimals = (3.0 - magnitude).max(0.0) as usize;
            format!("{x:.decimals$}")
        } else {
            format!("{x:.3e}")
        };
        let (mantissa, exponent) = text.split_at(text.find('e').unwrap_or(text.len()));
        let mantissa = match mantissa.contains('.') {
            true => mantissa.trim_end_matches('0').trim_end_matches('.'),
            false => mantissa,
        };
        f.pad(&format!("{mantissa}{exponent}"))
    }
}

/// A seconds count as `1.2 s`, `3 min 20 s` or `2.1 h`.
struct Duration(f64);

impl fmt::Display for Duration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.0;
        if s < 60.0 {
            write!(f, "{} s", Sig(s))
        } else if s < 3600.0 {
            write!(f, "{} min {:.0} s", (s / 60.0).floor(), s % 60.0)
        } else {
            write!(f, "{:.1} h", s / 3600.0)
        }
    }
}

/// The table `sph-verify advise` prints.
pub fn advice_table(advice: &Advice, timing: Option<&StepTiming>) -> String {
    let mut out = String::new();
    for section in [
        geometry_section(advice),
        resolution_section(advice),
        mass_section(advice),
        sound_section(advice),
        step_section(advice, timing),
        run_section(advice, timing),
    ] {
        out.push_str(&section);
        out.push('\n');
    }
    out
}

/// A row: a label column, then the text.
fn row(out: &mut String, label: &str, text: impl fmt::Display) {
    let _ = writeln!(out, "  {label:<18} {text}");
}

/// The shape in words.
fn shape_name(shape: Shape) -> &'static str {
    match shape {
        Shape::Column => "column",
        Shape::DamBreak => "dam break",
    }
}

fn geometry_section(advice: &Advice) -> String {
    let (g, request) = (&advice.geometry, &advice.request);
    let mut out = format!(
        "{} l of water as a {}D {}, {} fluid particles asked for\n",
        Sig(request.volume_litres),
        request.dim,
        shape_name(request.shape),
        request.particles
    );
    let litres = Sig(1e3 * g.volume());
    let size = match request.dim {
        2 => format!(
            "{} m {{}} x {} m high, a 2D slice {} m deep (area x depth = {litres} l)",
            Sig(g.width),
            Sig(g.height),
            Sig(g.depth)
        ),
        _ => format!(
            "{} m {{}} x {} m high x {} m deep ({litres} l)",
            Sig(g.width),
            Sig(g.height),
            Sig(g.depth)
        ),
    };
    let (wide, rule) = match request.shape {
        Shape::Column => ("wide", "H = (4 V)^(1/3)"),
        Shape::DamBreak => ("wide (a)", "H = 2a, a = (V/2)^(1/3)"),
    };
    row(
        &mut out,
        "fluid",
        format!("{}; {rule}", size.replacen("{}", wide, 1)),
    );
    let tank: Vec<String> = g.tank.iter().map(|&t| Sig(t).to_string()).collect();
    row(
        &mut out,
        "tank",
        format!("{} m (inner; open at the top)", tank.join(" x ")),
    );
    let counts: Vec<String> = g.counts.iter().map(usize::to_string).collect();
    let estimate = advice.scene().estimate();
    row(
        &mut out,
        "lattice",
        format!(
            "{} = {} fluid particles ({:+.2} % of the {} asked for), {:.0} wall particles",
            counts.join(" x "),
            g.fluid_particles,
            100.0 * advice.count_error(),
            request.particles,
            estimate.wall_particles
        ),
    );
    out
}

fn resolution_section(advice: &Advice) -> String {
    let (s, g) = (&advice.smoothing, &advice.geometry);
    let mut out = String::from("resolution\n");
    row(
        &mut out,
        "spacing dx",
        format!("{} m (H/dx = {})", Sig(advice.spacing), g.counts[1]),
    );
    row(
        &mut out,
        "support radius h",
        format!(
            "{} m = {} dx, kernel set {}",
            Sig(advice.h),
            Sig(s.h_over_dx),
            s.kernel_set
        ),
    );
    row(
        &mut out,
        "neighbours",
        format!("{} within h on the lattice (self excluded)", s.neighbours),
    );
    row(
        &mut out,
        "lattice sum",
        format!(
            "sum_j dx^D W_ij = {:.4}, gradient moment {:.4} (ideally 1)",
            s.lattice_sum, s.gradient_moment
        ),
    );
    row(
        &mut out,
        "self ratio",
        format!(
            "m W(0)/rho0 = {:.4} at the lattice mass, {:.4} at rho0 dx^D (bound: 1)",
            s.self_ratio_lattice_mass, s.self_ratio_volume_mass
        ),
    );
    out
}

fn mass_section(advice: &Advice) -> String {
    let unit = match advice.request.dim {
        2 => "kg/m, per metre of depth",
        _ => "kg",
    };
    let mut out = format!("mass ({unit})\n");
    for estimate in &advice.masses {
        row(
            &mut out,
            estimate.rule.as_str(),
            format!(
                "{:<11} {:.4} x lattice, m W(0)/rho0 = {:.4}",
                Sig(estimate.mass).to_string(),
                estimate.over_lattice,
                estimate.self_ratio
            ),
        );
    }
    match (&advice.calibration, &advice.request.calibration) {
        (Some(calibration), Some(options)) => {
            let lattice = calibration.start_mass;
            row(
                &mut out,
                "calibration",
                format!(
                    "secant on settling runs to |rho/rho0 - 1| <= {} (interior, window mean)",
                    Sig(options.tolerance)
                ),
            );
            out.push_str(&iterate_table(&calibration.iterates));
            let (settled, first) = (calibration.calibrated(), &calibration.iterates[0]);
            row(
                &mut out,
                "calibrated",
                format!(
                    "{} ({:.4} x lattice): rho/rho0 - 1 = {:+.2e}, H_s/H = {:.4} (lattice \
                     mass: {:+.2e}, {:.4})",
                    Sig(calibration.mass()),
                    calibration.mass() / lattice,
                    settled.density_error(),
                    settled.settled_height / settled.initial_height,
                    first.density_error(),
                    first.settled_height / first.initial_height
                ),
            );
            let sunk = 1.0 - settled.settled_height / first.settled_height;
            if sunk > VOLUME_NOTE {
                row(
                    &mut out,
                    "note",
                    format!(
                        "the calibrated water stands {:.1} % lower than with the lattice mass: \
                         the mass changed its volume more than its density; a higher \
                         --sound-speed (lower --density-variation) needs less of either",
                        100.0 * sunk
                    ),
                );
            }
        }
        _ => row(
            &mut out,
            "calibration",
            "not run (--no-calibrate): the scene uses the lattice mass",
        ),
    }
    out
}

/// The calibration's settling runs, one row each, the mass over the first run's (the lattice
/// mass, where the iteration starts).
pub fn iterate_table(iterates: &[Settled]) -> String {
    let mut out = format!(
        "  {:<18} {:>4} {:>11} {:>9} {:>10} {:>9} {:>8} {:>8} {:>7}\n",
        "", "run", "mass", "/lattice", "rho/rho0", "H_s/H", "p error", "escaped", "steps"
    );
    let start = iterates.first().map_or(f64::NAN, |run| run.mass);
    for (k, run) in iterates.iter().enumerate() {
        let _ = writeln!(
            out,
            "  {:<18} {:>4} {:>11} {:>9.5} {:>10.6} {:>9.5} {:>8.4} {:>7.1}% {:>7}",
            "",
            k + 1,
            Sig(run.mass),
            run.mass / start,
            run.mean_density_ratio,
            run.settled_height / run.initial_height,
            run.pressure_error,
            100.0 * run.escaped_fraction,
            run.steps
        );
    }
    out
}

fn sound_section(advice: &Advice) -> String {
    let mut out = String::from("sound speed\n");
    let rule = match advice.request.sound_speed {
        Some(_) => "as given".to_owned(),
        None => format!(
            "= sqrt(2 g H / eta) for eta = {}",
            Sig(advice.request.density_variation)
        ),
    };
    row(
        &mut out,
        "c",
        format!(
            "{} m/s {rule}; free-fall speed sqrt(2 g H) = {} m/s ({:.1} x)",
            Sig(advice.sound_speed),
            Sig(advice.free_fall_speed),
            advice.sound_speed / advice.free_fall_speed
        ),
    );
    row(
        &mut out,
        "density variation",
        format!(
            "(sqrt(2 g H)/c)^2 = {:.3} % (at most {:.0} % accepted)",
            100.0 * advice.density_variation,
            100.0 * sph_core::survival::advice::MAX_DENSITY_VARIATION
        ),
    );
    out
}

/// The bounds' rows: each bound at rest and at the free-fall speed (and at the first step,
/// if it was timed).
fn step_section(advice: &Advice, timing: Option<&StepTiming>) -> String {
    let steps = &advice.steps;
    let cfl = advice.scene().params.cfl;
    let mut out = String::from(
        "time step (adaptive: each step takes the smallest bound, capped at max_dt)\n",
    );
    let first = timing.map(|t| &t.first.bounds);
    let _ = writeln!(
        out,
        "  {:<26} {:>11} {:>13} {:>11}",
        "bound (s)",
        "at rest",
        "at sqrt(2gH)",
        if first.is_some() { "1st step" } else { "" }
    );
    let bound = |b: &StepBounds, kind: BoundKind| match kind {
        BoundKind::Cfl => b.cfl,
        BoundKind::Viscous => b.viscous,
        BoundKind::Force => b.force,
    };
    for (kind, label) in [
        (BoundKind::Cfl, format!("CFL {cfl} h/(c + v)")),
        (BoundKind::Viscous, "viscous 0.125 h^2/nu".to_owned()),
        (BoundKind::Force, "force 0.25 sqrt(h/a)".to_owned()),
    ] {
        let _ = writeln!(
            out,
            "  {label:<26} {:>11} {:>13} {:>11}",
            Sig(bound(&steps.at_rest, kind)).to_string(),
            Sig(bound(&steps.in_motion, kind)).to_string(),
            first.map_or(String::new(), |b| Sig(bound(b, kind)).to_string())
        );
    }
    let (at_rest, _) = steps.at_rest.smallest();
    row(
        &mut out,
        "dt",
        format!(
            "{} s at sqrt(2 g H) ({}) to {} s at rest; max_dt = {} s",
            Sig(steps.dt),
            steps.limit.formula(),
            Sig(at_rest),
            Sig(at_rest)
        ),
    );
    if let Some(t) = timing {
        row(
            &mut out,
            "first step",
            format!("dt = {} s (measured)", Sig(t.first.dt)),
        );
    }
    out
}

fn run_section(advice: &Advice, timing: Option<&StepTiming>) -> String {
    let scene = advice.scene();
    let estimate = scene.estimate();
    let steps = advice.step_estimate();
    let mut out = String::from("run\n");
    let crossing = advice.geometry.height / advice.sound_speed;
    if scene.relax.is_some() {
        row(
            &mut out,
            "relaxation",
            format!(
                "{} s = {} H/c, damped ([relax] with its defaults)",
                Sig(advice.relaxation_time()),
                Sig(advice.relaxation_time() / crossing)
            ),
        );
    }
    let scale = match advice.request.shape {
        Shape::Column => format!("{} H/c", Sig(scene.end_time / crossing)),
        Shape::DamBreak => format!(
            "{} sqrt(a/g)",
            Sig(scene.end_time / (advice.geometry.width / scene.params.gravity).sqrt())
        ),
    };
    row(
        &mut out,
        "end time",
        format!(
            "{} s = {scale}, {} frames",
            Sig(scene.end_time),
            scene.frames
        ),
    );
    if !scene.probes.is_empty() {
        let names: Vec<&str> = scene.probes.iter().map(|p| p.name.as_str()).collect();
        row(&mut out, "probes", names.join(", "));
    }
    row(
        &mut out,
        "particles",
        format!(
            "{:.0} ({:.0} fluid + {:.0} wall)",
            estimate.particles(),
            estimate.fluid_particles,
            estimate.wall_particles
        ),
    );
    let (fewest, most) = (
        steps.relaxation + steps.run_at_rest,
        steps.relaxation + steps.run_in_motion,
    );
    let relaxing = match steps.relaxation {
        0.0 => String::new(),
        relaxing => format!("{relaxing:.0} relaxing, then "),
    };
    row(
        &mut out,
        "steps",
        format!(
            "{fewest:.0} to {most:.0} ({relaxing}{:.0} at rest to {:.0} at sqrt(2 g H))",
            steps.run_at_rest, steps.run_in_motion
        ),
    );
    let cost = match timing {
        Some(t) => format!(
            "{} ms/step measured over {} steps here: about {} to {}",
            Sig(1e3 * t.seconds_per_step),
            t.timed_steps,
            Duration(fewest * t.seconds_per_step),
            Duration(most * t.seconds_per_step)
        ),
        None => format!(
            "not measured (more than {TIMING_MAX_PARTICLES:.0e} particles): time a few frames \
             with simulate"
        ),
    };
    row(&mut out, "run time", cost);
    out
}

/// The scene file: a comment naming the command and the advice's key figures, then the
/// scene as TOML.
pub fn scene_file(advice: &Advice, command: &str) -> String {
    let g = &advice.geometry;
    let mass = match &advice.calibration {
        Some(c) => format!(
            "calibrated to rho/rho0 - 1 = {:+.2e}",
            c.calibrated().density_error()
        ),
        None => "the lattice mass".to_owned(),
    };
    let relax = match advice.scene().relax {
        Some(_) => format!(
            "# [relax] (its defaults): damped for {} s = {} H/c before the run's t = 0.\n",
            Sig(advice.relaxation_time()),
            Sig(advice.relaxation_time() * advice.sound_speed / advice.geometry.height)
        ),
        None => String::new(),
    };
    format!(
        "# Written by `{command}`.\n\
         # {} l as a {}D {}: {} fluid particles, dx = {} m, h = {} m, c = {} m/s \
         (density variation {:.2} %), {mass}.\n\
         {relax}# Run: sph-verify simulate THIS-FILE\n{}",
        Sig(advice.request.volume_litres),
        advice.request.dim,
        shape_name(advice.request.shape),
        g.fluid_particles,
        Sig(advice.spacing),
        Sig(advice.h),
        Sig(advice.sound_speed),
        100.0 * advice.density_variation,
        advice.scene().to_toml_string()
    )
}

/// Writes `text` to `path` atomically; an existing `path` is [`OutputError::Exists`] unless
/// `overwrite` (which replaces it, or a link of that name, never writing through the link).
pub fn write_scene(path: &Path, text: &str, overwrite: bool) -> Result<(), OutputError> {
    let write = |w: &mut dyn std::io::Write| w.write_all(text.as_bytes());
    if overwrite {
        write_atomically(path, write)
    } else {
        write_new_atomically(path, write)
    }
}

/// The request as a command line, for the scene file's header.
pub fn command_line(request: &AdviceRequest) -> String {
    let mut command = format!(
        "sph-verify advise --volume {} --particles {} --dim {} --kernel-set {} --shape {} \
         --h-over-dx {} --density-variation {}",
        request.volume_litres,
        request.particles,
        request.dim,
        request.kernel_set,
        request.shape,
        request.h_over_dx,
        request.density_variation
    );
    if let Some(c) = request.sound_speed {
        let _ = write!(command, " --sound-speed {c}");
    }
    if request.calibration.is_none() {
        command.push_str(" --no-calibrate");
    }
    command
}
