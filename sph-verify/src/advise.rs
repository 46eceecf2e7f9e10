//! `sph-verify advise`: a complete parameter set for a volume or a block of water
//! ([`sph_core::survival::advice`]) as a readable table, a measured cost per step, and the
//! scene file that `sph-verify simulate` runs.
//!
//! # The run-time estimate
//!
//! The cost of a step is measured, not modelled, and the estimate charges every step of the
//! run at the cost of the state it is taken in ([`run_time`]):
//!
//! `t_run = (N_relax + N_run - N_impact) s_rest + N_impact s_spray`
//!
//! - the step counts of [`Advice::step_estimate`]: the relaxation's and a column's at the
//!   bound at rest, a dam break's at the bound at `sqrt(2 g H)` (its dt shrinks in motion),
//!   and `N_impact` of them after the dam break's surge meets the far wall;
//! - `s_rest`: the seconds per step of the scene as built, timed over its first
//!   [`TIMING_STEPS`] steps (at most [`TIMING_BUDGET`] seconds) after the first (which sizes
//!   the buffers) on this machine ([`time_steps`]);
//! - `s_spray`: a dam break's seconds per step with spray above its tank, timed the same way
//!   on the scene with one fluid particle lifted to the top of its domain (the highest a
//!   particle may rise before it leaves the run). The neighbour grid spans the particles'
//!   bounding box and takes a hashed layout once that box has more than 8 cells a particle,
//!   which makes a step dearer; one particle that high is enough for that layout, whatever
//!   else the spray does.
//!
//! Why: the estimate used to time the first steps only and count the steps at rest. For
//! the example's proportions at 3200 particles in 2D (0.4 x 0.8 m in 1.6 x 1.0 m), timed
//! state by state (the best of seven 50-step samples from states saved along one run, so
//! that other work on the machine weighs on every state alike), a step cost 1.0 times the
//! first steps' until the surge formed, 1.3 times while it ran along the floor, and 2.9
//! times from t = 0.67 s (`tau = t sqrt(g/a)` = 3.3) to the end, once the run-up's spray had
//! lifted the particles' box above 2.1 m and the grid went hashed; with 11,409 steps against
//! the 10,000 counted at rest, the run cost about 2.1 times the old estimate (the 2.4 times
//! of 4.5 s against 10.8 s). The new estimate charges the steps from the surge's arrival at
//! the far wall (0.43 s, before the grid's change) at `s_spray` and the others at `s_rest`
//! (below the moving surge's 1.3): per step, 2.1 times `s_rest` on the example against 1.9
//! measured, and 1.8 against 1.8 on a 0.33 x 0.5 m block in a 1.0 x 0.7 m tank (a step 1.35
//! times the first steps' in motion, 2.7 times after t = 0.6 s). It errs high, by at most
//! about 1.6 times, for a dam break whose spray never leaves the dense grid; a tank of more
//! than 8 cells a particle is hashed from the start (then `s_spray` is `s_rest`). A column
//! stays at rest: its relaxation's and its run's steps cost its first steps' (measured
//! within 7 %). Building the scene and writing the frames and probes are left out: under 2 %
//! of the example's run. End to end, release build on two cores shared with other work: the
//! example dam break 43.6 s estimated against 47.6 s run (the old estimate: 20.0 s), the
//! 1 l column at 2048 particles 7.4 s against 7.8 s; the timing and the run each see the load
//! of their own time, so a busier machine during the run than during `advise` makes the run
//! longer than the estimate. Scenes above [`TIMING_MAX_PARTICLES`] are not built (their
//! estimate says so).

use crate::progress::Progress;
use sph_core::io::{OutputError, write_atomically, write_new_atomically};
use sph_core::simulation::{Run, RunVisitor};
use sph_core::survival::advice::{Advice, AdviceOption, AdviceRequest, Shape, Water};
use sph_core::survival::calibration::{CalibrationOptions, Settled};
use sph_core::{
    BoundKind, Geometry, Kind, Scene, SceneError, Simulation, Space, StepBounds, StepError,
    StepReport,
};
use std::fmt::{self, Write as _};
use std::path::Path;
use std::time::Instant;

/// Steps [`time_steps`] takes at most, for each state it times.
pub const TIMING_STEPS: u64 = 100;
/// Wall-clock seconds after which [`time_steps`] stops timing a state (after at least two
/// steps).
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
        AdviceOption::Fluid => "--fluid",
        AdviceOption::Tank => "--tank",
        AdviceOption::Particles => "--particles",
        AdviceOption::Dim => "--dim",
        AdviceOption::SoundSpeed => "--sound-speed",
        AdviceOption::HOverDx => "--h-over-dx",
        AdviceOption::DensityVariation => "--density-variation",
        AdviceOption::Calibration => "--no-calibrate",
    }
}

/// Steps of one state, timed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCost {
    /// Steps timed (after the first, which also sizes the buffers).
    pub steps: u64,
    /// Wall-clock seconds per step over them.
    pub seconds_per_step: f64,
}

/// The first steps of a scene, timed (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTiming {
    /// The first step (its dt and the bounds it was chosen from).
    pub first: StepReport,
    /// The scene as built: `s_rest`.
    pub at_rest: StepCost,
    /// A dam break's with a particle lifted to the top of its domain: `s_spray` (`None` for
    /// a column).
    pub spray: Option<StepCost>,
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

/// Times the first steps of `scene`'s run as built (the relaxation's, for a scene with one:
/// the same parameters) and, for a dam break, with spray above its tank; `None` for a scene
/// above [`TIMING_MAX_PARTICLES`].
pub fn time_steps(scene: &Scene) -> Result<Option<StepTiming>, TimingError> {
    if scene.estimate().particles() > TIMING_MAX_PARTICLES {
        return Ok(None);
    }
    let (first, at_rest) = time_first_steps(&mut Simulation::new(scene)?)?;
    let spray = match (&scene.geometry, scene.domain()) {
        (Geometry::DamBreak(_), Some(domain)) => {
            let mut simulation = Simulation::new(scene)?;
            simulation.visit(LiftHighest {
                height: domain.max[1] - scene.params.h,
            });
            Some(time_first_steps(&mut simulation)?.1)
        }
        _ => None,
    };
    Ok(Some(StepTiming {
        first,
        at_rest,
        spray,
    }))
}

/// The first step of `simulation`, and the cost of the next ones: at most [`TIMING_STEPS`]
/// in all, stopping after [`TIMING_BUDGET`] seconds.
fn time_first_steps(simulation: &mut Simulation) -> Result<(StepReport, StepCost), StepError> {
    let first = simulation.step()?;
    let start = Instant::now();
    let mut steps = 0;
    while steps < TIMING_STEPS - 1 && (steps == 0 || start.elapsed().as_secs_f64() < TIMING_BUDGET)
    {
        simulation.step()?;
        steps += 1;
    }
    let cost = StepCost {
        steps,
        seconds_per_step: start.elapsed().as_secs_f64() / steps as f64,
    };
    Ok((first, cost))
}

/// Moves the highest fluid particle up to y = `height` (m), at rest: a particle of spray.
struct LiftHighest {
    height: f64,
}

impl RunVisitor for LiftHighest {
    type Output = ();

    fn visit<V: Space>(self, run: &mut Run<V>) {
        let particles = run.particles_mut();
        let y = |i: usize| particles.position[i].component(1);
        let highest = (0..particles.len())
            .filter(|&i| particles.kind[i] == Kind::Fluid)
            .max_by(|&i, &j| y(i).total_cmp(&y(j)));
        if let Some(i) = highest {
            let x = particles.position[i];
            particles.position[i] = V::from_fn(|axis| {
                if axis == 1 {
                    self.height
                } else {
                    x.component(axis)
                }
            });
        }
    }
}

/// The estimated wall time of the run (s): each step at the cost of its state (see the module
/// documentation).
pub fn run_time(advice: &Advice, timing: &StepTiming) -> f64 {
    let steps = advice.step_estimate();
    let rest = timing.at_rest.seconds_per_step;
    let spray = timing.spray.map_or(rest, |cost| cost.seconds_per_step);
    (steps.total() - steps.after_impact) * rest + steps.after_impact * spray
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

/// Sizes as `0.3 x 0.6 m`.
fn sizes_text(sizes: &[f64]) -> String {
    let text: Vec<String> = sizes.iter().map(|&s| Sig(s).to_string()).collect();
    format!("{} m", text.join(" x "))
}

/// What the lattice did to sizes asked for: "as asked" or each axis's relative change.
fn change_text(changes: &[f64]) -> String {
    // Round-off of the products and quotients between the sizes asked and the lattice's.
    const ROUND_OFF: f64 = 1e-9;
    if changes.iter().all(|c| c.abs() <= ROUND_OFF) {
        return "as asked (whole spacings)".to_owned();
    }
    const AXES: [&str; 3] = ["x", "y", "z"];
    let each: Vec<String> = changes
        .iter()
        .zip(AXES)
        .filter(|(c, _)| c.abs() > ROUND_OFF)
        .map(|(c, axis)| format!("{axis} {:+.2} %", 100.0 * c))
        .collect();
    format!("rounded to whole spacings: {}", each.join(", "))
}

/// The water asked for, in words: `1 l of water` or `a 0.3 x 0.6 m block of water`.
fn water_text(water: &Water) -> String {
    match water {
        Water::Volume { volume_litres, .. } => format!("{} l of water", Sig(*volume_litres)),
        Water::Block { fluid, .. } => {
            format!("a {} block of water", sizes_text(fluid.as_slice()))
        }
    }
}

fn geometry_section(advice: &Advice) -> String {
    let (g, request) = (&advice.geometry, &advice.request);
    let mut out = format!(
        "{} as a {}D {}, {} fluid particles asked for\n",
        water_text(&request.water),
        request.dim,
        shape_name(g.shape),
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
    let wide = match g.shape {
        Shape::Column => "wide",
        Shape::DamBreak => "wide (a)",
    };
    let rule = match (request.water, g.shape) {
        (Water::Volume { .. }, Shape::Column) => "H = (4 V)^(1/3)".to_owned(),
        (Water::Volume { .. }, Shape::DamBreak) => "H = 2a, a = (V/2)^(1/3)".to_owned(),
        (Water::Block { .. }, _) => format!(
            "asked {}, {}",
            sizes_text(&g.fluid_asked),
            change_text(&g.fluid_change())
        ),
    };
    row(
        &mut out,
        "fluid",
        format!("{}; {rule}", size.replacen("{}", wide, 1)),
    );
    let tank_rule = match request.water {
        Water::Volume { .. } => String::new(),
        Water::Block { .. } => format!(
            "; asked {}, {}",
            sizes_text(&g.tank_asked),
            change_text(&g.tank_change())
        ),
    };
    row(
        &mut out,
        "tank",
        format!(
            "{} (inner; open at the top){tank_rule}",
            sizes_text(&g.tank)
        ),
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
    let time_scale = (advice.geometry.width / scene.params.gravity).sqrt();
    let scale = match advice.geometry.shape {
        Shape::Column => format!("{} H/c", Sig(scene.end_time / crossing)),
        Shape::DamBreak => format!("{} sqrt(a/g)", Sig(scene.end_time / time_scale)),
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
    if let Some(impact) = advice.impact_time() {
        row(
            &mut out,
            "impact",
            format!(
                "the surge meets the far wall at about {} s = {} sqrt(a/g): (L - a)/sqrt(g H)",
                Sig(impact),
                Sig(impact / time_scale)
            ),
        );
    }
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
    row(&mut out, "steps", steps_text(advice));
    let cost = match timing {
        Some(t) => run_time_text(advice, t),
        None => format!(
            "not measured (more than {TIMING_MAX_PARTICLES:.0e} particles): time a few frames \
             with simulate"
        ),
    };
    row(&mut out, "run time", cost);
    out
}

/// The step estimate in words: how many, at which bound, and a dam break's after the impact.
fn steps_text(advice: &Advice) -> String {
    let steps = advice.step_estimate();
    let relaxing = match steps.relaxation {
        0.0 => String::new(),
        relaxing => format!("{relaxing:.0} relaxing, then "),
    };
    let run = match advice.geometry.shape {
        Shape::Column => format!("{:.0} at the bound at rest", steps.run),
        Shape::DamBreak => format!(
            "{:.0} at the bound at sqrt(2 g H), {:.0} of them after the impact",
            steps.run, steps.after_impact
        ),
    };
    format!("about {:.0} ({relaxing}{run})", steps.total())
}

/// The run-time estimate with the costs it is made of.
fn run_time_text(advice: &Advice, timing: &StepTiming) -> String {
    let cost = |c: &StepCost| format!("{} ms/step", Sig(1e3 * c.seconds_per_step));
    let spray = match &timing.spray {
        Some(spray) => format!(
            " before the impact and {} after it (timed with spray above the tank)",
            cost(spray)
        ),
        None => String::new(),
    };
    format!(
        "about {}: {}{spray}, measured over {} steps here",
        Duration(run_time(advice, timing)),
        cost(&timing.at_rest),
        timing.at_rest.steps
    )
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
         # {} as a {}D {} ({} l): {} fluid particles, dx = {} m, h = {} m, c = {} m/s \
         (density variation {:.2} %), {mass}.\n\
         {relax}# Run: sph-verify simulate THIS-FILE\n{}",
        water_text(&advice.request.water),
        advice.request.dim,
        shape_name(g.shape),
        Sig(1e3 * g.volume()),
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
    let water = match request.water {
        Water::Volume {
            volume_litres,
            shape,
        } => format!("--volume {volume_litres} --shape {shape}"),
        Water::Block { fluid, tank } => format!("--fluid {fluid} --tank {tank}"),
    };
    let mut command = format!(
        "sph-verify advise {water} --particles {} --dim {} --kernel-set {} --h-over-dx {} \
         --density-variation {}",
        request.particles,
        request.dim,
        request.kernel_set,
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
