//! A complete, validated parameter set for a volume of water and a particle count: what
//! `sph-verify advise` prints, as an API.
//!
//! [`advise`] turns an [`AdviceRequest`] (litres, fluid particles, dimension, kernel set, shape,
//! optionally the sound speed, h/dx and the target density variation) into an [`Advice`]:
//!
//! - **Geometry.** Both shapes hold a block of fluid `b` wide and `2b` high (`b` deep in 3D),
//!   so `V = 2 b^3` and `b = (V/2)^(1/3)`. A **column** fills a tank of its own width: its
//!   height is `H = 2b = (4V)^(1/3)` (width and depth `H/2`, `V = H^3/4`). A **dam break**
//!   is Martin & Moyce's block of width `a = b` and height `2a` against the x = 0 wall of a
//!   tank `4a` long and `2.5a` high (`a` deep in 3D): the proportions of
//!   `data/scenes/dam_break_2d.toml` (0.4 x 0.8 in 1.6 x 1.0) and `dam_break_3d.toml`. A 2D
//!   scene is a slice of the volume, `b` deep ([`AdvisedGeometry::depth`]): its area times
//!   that depth is V.
//! - **Spacing.** `dx = b/m`, so the block is a whole lattice of `m x 2m (x m)` particles,
//!   `2 m^D`, with the whole number m whose count is nearest the request
//!   ([`AdvisedGeometry::fluid_particles`]; consecutive counts differ by `2 ((m+1)^D - m^D)`,
//!   so the count is within half of that of the request). `h = (h/dx) dx`.
//! - **Sound speed.** The given one, or [`sound_speed_for`]`(sqrt(2 g H), eta)` =
//!   `sqrt(2 g H / eta)` for the target relative density variation eta (default
//!   [`DEFAULT_DENSITY_VARIATION`]); either way the variation it implies,
//!   `(sqrt(2 g H)/c)^2` ([`density_variation`]), must not exceed
//!   [`MAX_DENSITY_VARIATION`]: a lower c is refused ([`AdviceError::SoundSpeedTooLow`]).
//! - **Time step.** Adaptive: dt is the smallest of the CFL, viscous and force bounds each
//!   step ([`step_advice`]: at rest under gravity and at `v = sqrt(2 g H)`), capped at the
//!   bound at rest, so that a run never steps beyond what the advice prints.
//! - **Lattice figures** ([`smoothing_at`]: neighbours, lattice sum and gradient moment, self
//!   ratio) and **masses** ([`mass_estimates`]: the lattice mass and the shortcuts).
//! - **Calibration** (on request): [`calibrate_mass`] on the scene with its lattice mass, with
//!   every settling run passed to a callback as it ends; its error is passed through. Expect
//!   it to change the water's height more than its density (see
//!   [`calibration`](super::calibration)): measured for 1 l in 2D at 2048 particles, the
//!   lattice mass settles to `rho/rho0 = 1.0027` at the default c = 10 sqrt(2 g H), inside the
//!   tolerance at once, while at c = 6 m/s (an 8.6 % variation, `rho/rho0 = 1.0228` at the
//!   lattice mass) eight settling runs down to 0.81 of the lattice mass left `rho/rho0` at
//!   1.0061 with the column standing at 0.81 of its height, and the calibration did not
//!   converge.
//! - **The scene** ([`Advice::scene`]): the calibrated mass with walls of the lattice mass
//!   (`wall_mass = "lattice"`, as in the settling runs), or `"lattice"` for both; form A, the
//!   clamped linear EOS ([`ADVISED_EOS`]), artificial viscosity alpha = 0.05, symplectic
//!   Euler, and
//!   - a column: a `[relax]` phase of the default
//!     [`DEFAULT_RELAX_CROSSINGS`](crate::relaxation::DEFAULT_RELAX_CROSSINGS) (7) crossings
//!     `H/c` at the default damping, then
//!     [`COLUMN_END_CROSSINGS`] crossings (five periods `4H/c` of its slowest acoustic mode)
//!     to show the settled state;
//!   - a dam break: no relaxation (the experiment's block starts at rest on the lattice, as in
//!     the example), an end time of [`DAM_BREAK_END_TAU`] `sqrt(a/g)` (the example's 1 s at
//!     a = 0.4 m; the surge meets the far wall at `T = t sqrt(2 g/a)` of about 3, `tau = t
//!     sqrt(g/a)` of 2.1, so the run covers the impact and the run-up after it), and the
//!     example's four far-wall pressure probes at heights
//!     [`FAR_WALL_PROBES`] times `H = 2a` (on the middle plane in 3D).
//!
//! A bad request is refused with an error that names the option ([`AdviceOption`]) and says
//! what to change.
//!
//! ```
//! use sph_core::survival::advice::{AdviceRequest, advise};
//! let request = AdviceRequest { calibration: None, ..AdviceRequest::new(1.0, 800) };
//! let advice = advise(&request, |_| {})?;
//! // 1 litre as a column: H = (4 V)^(1/3), a 20 x 40 lattice for the 800 particles asked.
//! assert!((advice.geometry.height - (4.0f64 * 1e-3).cbrt()).abs() < 1e-12);
//! assert_eq!(advice.geometry.counts, [20, 40]);
//! assert_eq!(advice.geometry.fluid_particles, 800);
//! // c for a 1 % density variation: (sqrt(2 g H) / c)^2 = 0.01.
//! assert!((advice.density_variation - 0.01).abs() < 1e-12);
//! let particles = advice.scene().build::<sph_core::glam::DVec2>()?;
//! assert_eq!(particles.fluid_count(), 800);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::calibration::{
    Calibration, CalibrationError, CalibrationOptions, Settled, calibrate_mass,
};
use super::mass::{MassEstimate, mass_estimates};
use super::smoothing::{SmoothingAdvice, smoothing_at};
use super::sound_speed::{
    StepAdvice, density_variation, free_fall_speed, sound_speed_for, step_advice,
};
use crate::params::{MAX_SUPPORT_RATIO, MIN_SUPPORT_RATIO, STANDARD_GRAVITY};
use crate::probes::Probe;
use crate::relaxation::Relaxation;
use crate::{Eos, Geometry, Mass, MassRule, Params, PressureForm, Scene, SceneError, TimeStep};
use crate::{Viscosity, geometry};
use sph_kernels::KernelSetName;
use std::fmt;

/// The dimension when none is asked for.
pub const DEFAULT_DIM: usize = 2;
/// The kernel set when none is asked for: Wendland C2, which settled in every column and
/// dam-break configuration of the stability study with the clamped EOS and in every
/// density-weighted column of the hydrostatic check (the `muller` set was thrown apart there
/// with the unclamped EOS).
pub const DEFAULT_KERNEL_SET: KernelSetName = KernelSetName::WendlandC2;
/// h/dx when none is asked for (the example scenes' and the checks' 2).
pub const DEFAULT_H_OVER_DX: f64 = 2.0;
/// The target relative density variation `(v_max/c)^2` when none is asked for: 1 %, the usual
/// aim of weakly compressible SPH (`c = 10 v_max`).
pub const DEFAULT_DENSITY_VARIATION: f64 = 0.01;
/// The largest relative density variation `(sqrt(2 g H)/c)^2` a sound speed may imply: 10 %,
/// ten times the usual aim. Below `sqrt(10)` times the free-fall speed the water is visibly
/// compressible; below the free-fall speed itself (a variation above 1) the settling runs
/// measured 80 to 85 % of a column escaping through its floor.
pub const MAX_DENSITY_VARIATION: f64 = 0.1;
/// Water's rest density (kg/m^3; kg/m^2 in 2D, per metre of depth).
pub const WATER_DENSITY: f64 = 1000.0;
/// The equation of state of the advised scene: the linear law clamped at zero pressure, as
/// in the example scenes. The stability study (`sph-verify dynamics`) found a stable step
/// for every kernel set and form with it, while the unclamped law had none down to 0.05 h/c
/// in 22 of 24 dam-break searches.
pub const ADVISED_EOS: Eos = Eos::LinearClamped;
/// The column's run after its relaxation, in acoustic crossing times `H/c`: five periods of
/// the slowest acoustic mode (`4H/c`).
pub const COLUMN_END_CROSSINGS: f64 = 20.0;
/// The dam break's end time in `tau = t sqrt(g/a)`: the example's 1 s at a = 0.4 m is 4.95.
pub const DAM_BREAK_END_TAU: f64 = 5.0;
/// The far-wall probes' heights over the dam break's fluid height `H = 2a`: the example
/// scene's 0.02, 0.05, 0.1 and 0.2 m over 0.8 m (the range of the wall sensors of dam-break
/// experiments).
pub const FAR_WALL_PROBES: [f64; 4] = [0.025, 0.0625, 0.125, 0.25];
/// Output frames of the advised scene.
pub const FRAMES: usize = 50;
/// The smallest fluid extent in support radii: the calibration's interior is h from every
/// wall and the surface, so a block narrower than 3 h has none to speak of.
pub const MIN_FLUID_SUPPORTS: f64 = 3.0;
/// Litres per cubic metre.
const LITRES_PER_CUBIC_METRE: f64 = 1e3;

/// The shape of the water.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A column at rest filling a tank of its own width.
    Column,
    /// A block released against one end of a tank four times its width.
    DamBreak,
}

impl Shape {
    /// Both shapes.
    pub const ALL: [Shape; 2] = [Shape::Column, Shape::DamBreak];

    /// The name on the command line (and in scene files' `geometry.kind`).
    pub const fn as_str(self) -> &'static str {
        match self {
            Shape::Column => "column",
            Shape::DamBreak => "dam-break",
        }
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Shape {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|shape| shape.as_str() == s)
            .ok_or_else(|| format!("unknown shape {s:?}: use \"column\" or \"dam-break\""))
    }
}

/// What a user asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdviceRequest {
    /// The volume of water (litres).
    pub volume_litres: f64,
    /// The fluid particles wanted.
    pub particles: usize,
    /// 2 or 3.
    pub dim: usize,
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The sound speed (m/s); `None`: the one that gives `density_variation`.
    pub sound_speed: Option<f64>,
    /// Column or dam break.
    pub shape: Shape,
    /// h/dx.
    pub h_over_dx: f64,
    /// The target relative density variation eta = `(sqrt(2 g H)/c)^2`.
    pub density_variation: f64,
    /// Calibrate the mass by settling runs with these settings (seconds to minutes), or
    /// `None` to keep the lattice mass.
    pub calibration: Option<CalibrationOptions>,
}

impl AdviceRequest {
    /// `volume_litres` of water in `particles` fluid particles, with the defaults: a 2D column,
    /// [`DEFAULT_KERNEL_SET`], h = 2 dx, a 1 % density variation, the mass calibrated with the
    /// default [`CalibrationOptions`] (to 0.5 %).
    pub fn new(volume_litres: f64, particles: usize) -> Self {
        Self {
            volume_litres,
            particles,
            dim: DEFAULT_DIM,
            kernel_set: DEFAULT_KERNEL_SET,
            sound_speed: None,
            shape: Shape::Column,
            h_over_dx: DEFAULT_H_OVER_DX,
            density_variation: DEFAULT_DENSITY_VARIATION,
            calibration: Some(CalibrationOptions::default()),
        }
    }
}

/// A request's option. Errors name it by its field of [`AdviceRequest`] ([`field`](Self::field),
/// also its `Display`); a front end that takes the options under names of its own shows an
/// error with [`AdviceError::named`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdviceOption {
    /// `volume_litres`.
    Volume,
    /// `particles`.
    Particles,
    /// `dim`.
    Dim,
    /// `sound_speed`.
    SoundSpeed,
    /// `h_over_dx`.
    HOverDx,
    /// `density_variation`.
    DensityVariation,
    /// `calibration` (`None` leaves it out).
    Calibration,
}

impl AdviceOption {
    /// The request's field.
    pub const fn field(self) -> &'static str {
        match self {
            AdviceOption::Volume => "volume_litres",
            AdviceOption::Particles => "particles",
            AdviceOption::Dim => "dim",
            AdviceOption::SoundSpeed => "sound_speed",
            AdviceOption::HOverDx => "h_over_dx",
            AdviceOption::DensityVariation => "density_variation",
            AdviceOption::Calibration => "calibration",
        }
    }
}

impl fmt::Display for AdviceOption {
    /// The request's field.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.field())
    }
}

/// A request that cannot be advised, or a calibration that failed.
#[derive(Debug)]
pub enum AdviceError {
    /// An option's value is out of range.
    Invalid {
        /// The option.
        option: AdviceOption,
        /// Its value.
        value: String,
        /// What to change.
        fix: String,
    },
    /// Too few particles for [`MIN_FLUID_SUPPORTS`] support radii across the block.
    TooFewParticles {
        /// The particles asked for.
        particles: usize,
        /// The block's width in spacings that they give.
        across: usize,
        /// h/dx.
        h_over_dx: f64,
        /// The fewest particles that give a wide enough block.
        needed: usize,
    },
    /// A sound speed whose density variation exceeds [`MAX_DENSITY_VARIATION`].
    SoundSpeedTooLow {
        /// The sound speed asked for (m/s).
        sound_speed: f64,
        /// The free-fall speed `sqrt(2 g H)` (m/s).
        free_fall_speed: f64,
        /// The density variation it implies.
        variation: f64,
        /// The sound speed at [`MAX_DENSITY_VARIATION`] (m/s).
        minimum: f64,
        /// The sound speed at the target variation (m/s).
        target: f64,
        /// The target variation.
        target_variation: f64,
    },
    /// The advised scene is above one of the engine's size limits ([`crate::Limits`]).
    Limit {
        /// The option that sets the size.
        option: AdviceOption,
        /// The limit's error (the scene's estimate).
        error: SceneError,
    },
    /// The advised scene is invalid for another reason (a bug in the advice if it happens).
    Scene(SceneError),
    /// The calibration failed (did not converge, or a settling run blew up).
    Calibration(CalibrationError),
}

impl From<CalibrationError> for AdviceError {
    /// The calibration's error, in one line (its message is part of this one's, not also
    /// its cause).
    fn from(error: CalibrationError) -> Self {
        AdviceError::Calibration(error)
    }
}

impl std::error::Error for AdviceError {}

impl fmt::Display for AdviceError {
    /// The message, naming the options by their fields.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write(f, None)
    }
}

impl AdviceError {
    /// The message with the options named by `name` as well (a front end's names for them,
    /// such as command-line flags): where an option's value is quoted, as `field (name)`;
    /// where the message says what to change, as `name`.
    pub fn named(&self, name: fn(AdviceOption) -> &'static str) -> impl fmt::Display + '_ {
        struct Named<'a>(&'a AdviceError, fn(AdviceOption) -> &'static str);
        impl fmt::Display for Named<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.write(f, Some(self.1))
            }
        }
        Named(self, name)
    }

    /// The message, with the options named by their fields and by `name` if given (see
    /// [`named`](Self::named)).
    fn write(
        &self,
        f: &mut fmt::Formatter<'_>,
        name: Option<fn(AdviceOption) -> &'static str>,
    ) -> fmt::Result {
        let quoted = |option: AdviceOption| match name {
            Some(name) => format!("{option} ({})", name(option)),
            None => option.to_string(),
        };
        let to_change = |option: AdviceOption| match (name, option) {
            (Some(name), _) => name(option).to_owned(),
            (None, AdviceOption::Calibration) => "calibration = None".to_owned(),
            (None, _) => option.to_string(),
        };
        match self {
            AdviceError::Invalid { option, value, fix } => {
                write!(f, "{} = {value}: {fix}", quoted(*option))
            }
            AdviceError::TooFewParticles {
                particles,
                across,
                h_over_dx,
                needed,
            } => write!(
                f,
                "{} = {particles}: the block would be {across} particles ({:.2} h) wide, \
                 narrower than {MIN_FLUID_SUPPORTS} h = {:.1} spacings at h/dx = {h_over_dx}: \
                 ask for at least {needed} particles, or lower {}",
                quoted(AdviceOption::Particles),
                *across as f64 / h_over_dx,
                MIN_FLUID_SUPPORTS * h_over_dx,
                to_change(AdviceOption::HOverDx),
            ),
            AdviceError::SoundSpeedTooLow {
                sound_speed,
                free_fall_speed,
                variation,
                minimum,
                target,
                target_variation,
            } => write!(
                f,
                "{} = {sound_speed} m/s implies a density variation (sqrt(2 g H)/c)^2 = {:.1} % \
                 with sqrt(2 g H) = {free_fall_speed:.4} m/s, above the {:.0} % the advice \
                 accepts: use at least {minimum:.4} m/s ({target:.4} m/s gives the target \
                 {:.2} %), or leave {} out",
                quoted(AdviceOption::SoundSpeed),
                100.0 * variation,
                100.0 * MAX_DENSITY_VARIATION,
                100.0 * target_variation,
                to_change(AdviceOption::SoundSpeed),
            ),
            AdviceError::Limit { option, error } => write!(
                f,
                "{} makes the scene too large for the engine's default limits; change {}: \
                 {error}",
                quoted(*option),
                to_change(*option),
            ),
            AdviceError::Scene(error) => write!(f, "the advised scene is invalid: {error}"),
            AdviceError::Calibration(error) => write!(
                f,
                "calibrating the mass (leave it out with {}): {error}",
                to_change(AdviceOption::Calibration),
            ),
        }
    }

    /// The option the error names, if it is about one.
    pub fn option(&self) -> Option<AdviceOption> {
        match self {
            AdviceError::Invalid { option, .. } | AdviceError::Limit { option, .. } => {
                Some(*option)
            }
            AdviceError::TooFewParticles { .. } => Some(AdviceOption::Particles),
            AdviceError::SoundSpeedTooLow { .. } => Some(AdviceOption::SoundSpeed),
            AdviceError::Calibration(_) => Some(AdviceOption::Calibration),
            AdviceError::Scene(_) => None,
        }
    }

    /// The settling runs of a calibration that failed after some (did not converge, or its
    /// walls were breached), so that the curve it saw can be shown.
    pub fn settling_runs(&self) -> Option<&[Settled]> {
        match self {
            AdviceError::Calibration(
                CalibrationError::NotConverged { iterates, .. }
                | CalibrationError::WallsBreached { iterates, .. },
            ) => Some(iterates),
            _ => None,
        }
    }
}

/// Where the water is.
#[derive(Debug, Clone, PartialEq)]
pub struct AdvisedGeometry {
    /// Column or dam break.
    pub shape: Shape,
    /// The fluid's height H = 2b (m).
    pub height: f64,
    /// The block's width b (m): the column's width, the dam break's a.
    pub width: f64,
    /// The block's depth b (m): along z in 3D; in 2D the depth of the slice whose area times
    /// it is the volume.
    pub depth: f64,
    /// Lattice particles along x, y[, z].
    pub counts: Vec<usize>,
    /// Fluid particles, the product of `counts`.
    pub fluid_particles: usize,
    /// The tank's inner size (m), x, y[, z].
    pub tank: Vec<f64>,
}

impl AdvisedGeometry {
    /// The water's volume (m^3): width x height x depth, in 2D with the slice's depth.
    pub fn volume(&self) -> f64 {
        self.width * self.height * self.depth
    }
}

/// A complete parameter set (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Advice {
    /// What was asked for.
    pub request: AdviceRequest,
    /// The geometry.
    pub geometry: AdvisedGeometry,
    /// The particle spacing dx (m).
    pub spacing: f64,
    /// The support radius h (m).
    pub h: f64,
    /// The free-fall speed `sqrt(2 g H)` (m/s), the flow's speed scale.
    pub free_fall_speed: f64,
    /// The sound speed c (m/s).
    pub sound_speed: f64,
    /// The relative density variation c implies, `(sqrt(2 g H)/c)^2`.
    pub density_variation: f64,
    /// The time-step bounds at rest and at `sqrt(2 g H)`.
    pub steps: StepAdvice,
    /// The lattice figures at h/dx.
    pub smoothing: SmoothingAdvice,
    /// The lattice mass and the shortcuts.
    pub masses: Vec<MassEstimate>,
    /// The calibration, if asked for.
    pub calibration: Option<Calibration>,
    scene: Scene,
}

/// Steps a run of the advised scene takes (see [`Advice::step_estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepEstimate {
    /// The relaxation's, at the step bound at rest (the fluid barely moves).
    pub relaxation: f64,
    /// The run's if every step is the bound at rest.
    pub run_at_rest: f64,
    /// The run's if every step is the bound at `sqrt(2 g H)`.
    pub run_in_motion: f64,
}

impl Advice {
    /// The scene: ready to run, and to write with [`Scene::to_toml_string`].
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The fluid particles over the particles asked for, minus 1.
    pub fn count_error(&self) -> f64 {
        self.geometry.fluid_particles as f64 / self.request.particles as f64 - 1.0
    }

    /// The relaxation's length (s), zero without one.
    pub fn relaxation_time(&self) -> f64 {
        self.scene
            .relax
            .map_or(0.0, |relax| relax.duration(self.scene.crossing_time()))
    }

    /// The steps of a run: the relaxation's at the bound at rest, the run proper's between the
    /// bound at rest and the one at `sqrt(2 g H)` (a dam break's spray, faster than that,
    /// takes smaller steps still).
    pub fn step_estimate(&self) -> StepEstimate {
        let (at_rest, _) = self.steps.at_rest.smallest();
        let end = self.scene.end_time;
        StepEstimate {
            relaxation: (self.relaxation_time() / at_rest).ceil(),
            run_at_rest: (end / at_rest).ceil(),
            run_in_motion: (end / self.steps.dt).ceil(),
        }
    }
}

/// The advice for `request`; with `request.calibration`, `on_run` is called after every settling
/// run of the calibration.
pub fn advise(
    request: &AdviceRequest,
    on_run: impl FnMut(&Settled),
) -> Result<Advice, AdviceError> {
    check_request(request)?;
    let geometry = advised_geometry(request)?;
    let spacing = geometry.width / geometry.counts[0] as f64;
    let h = request.h_over_dx * spacing;
    let free_fall_speed = free_fall_speed(STANDARD_GRAVITY, geometry.height);
    let sound_speed = advised_sound_speed(request, free_fall_speed)?;
    let mut params = advised_params(request, h, sound_speed);
    let steps = step_advice(&params, request.dim, free_fall_speed);
    let (at_rest, _) = steps.at_rest.smallest();
    params.time_step = TimeStep::Adaptive {
        max_dt: at_rest,
        min_dt: None,
    };
    let mut scene = advised_scene(request, &geometry, spacing, params);
    validate(&scene, request)?;
    let calibration = match &request.calibration {
        Some(options) => {
            let calibration = calibrate_mass(&scene, options, on_run)?;
            scene.mass = Mass::Value(calibration.mass());
            // The settling runs kept the walls at the lattice mass.
            scene.wall_mass = Some(Mass::Named(MassRule::Lattice));
            validate(&scene, request)?;
            Some(calibration)
        }
        None => None,
    };
    Ok(Advice {
        request: *request,
        spacing,
        h,
        free_fall_speed,
        sound_speed,
        density_variation: density_variation(sound_speed, free_fall_speed),
        steps,
        smoothing: smoothing_at(request.kernel_set, request.dim, request.h_over_dx),
        masses: mass_estimates(&params, spacing, request.dim),
        calibration,
        geometry,
        scene,
    })
}

/// The options' ranges, before anything is derived from them.
fn check_request(request: &AdviceRequest) -> Result<(), AdviceError> {
    let invalid = |option, value: f64, fix: &str| AdviceError::Invalid {
        option,
        value: format!("{value:?}"),
        fix: fix.to_owned(),
    };
    let volume = request.volume_litres;
    if !(volume.is_finite() && volume > 0.0) {
        return Err(invalid(
            AdviceOption::Volume,
            volume,
            "give a positive volume in litres",
        ));
    }
    if request.dim != 2 && request.dim != 3 {
        return Err(AdviceError::Invalid {
            option: AdviceOption::Dim,
            value: request.dim.to_string(),
            fix: "use 2 or 3".to_owned(),
        });
    }
    let ratio = request.h_over_dx;
    if !(MIN_SUPPORT_RATIO..=MAX_SUPPORT_RATIO).contains(&ratio) {
        return Err(invalid(
            AdviceOption::HOverDx,
            ratio,
            &format!(
                "use h/dx from {MIN_SUPPORT_RATIO} to {MAX_SUPPORT_RATIO} (2 is usual): the \
                 engine's range"
            ),
        ));
    }
    let eta = request.density_variation;
    if !(eta > 0.0 && eta <= MAX_DENSITY_VARIATION) {
        return Err(invalid(
            AdviceOption::DensityVariation,
            eta,
            &format!(
                "use a relative density variation above 0 and at most {MAX_DENSITY_VARIATION} \
                 (0.01, i.e. 1 %, is usual)"
            ),
        ));
    }
    if let Some(c) = request.sound_speed
        && !(c.is_finite() && c > 0.0)
    {
        return Err(invalid(
            AdviceOption::SoundSpeed,
            c,
            "give a positive sound speed in m/s, or leave it out",
        ));
    }
    Ok(())
}

/// Fluid particles of a block `m` spacings wide: `m x 2m (x m)`, `2 m^D`.
fn block_count(m: usize, dim: usize) -> f64 {
    2.0 * (m as f64).powi(dim as i32)
}

/// The geometry: the block `b = (V/2)^(1/3)` wide on the whole lattice nearest the requested
/// count, in its shape's tank.
fn advised_geometry(request: &AdviceRequest) -> Result<AdvisedGeometry, AdviceError> {
    let (dim, wanted) = (request.dim, request.particles as f64);
    let estimate = (wanted / 2.0).powf(1.0 / dim as f64);
    let lower = estimate.floor() as usize;
    let m = [lower, lower + 1]
        .into_iter()
        .min_by(|&a, &b| {
            let miss = |m| (block_count(m, dim) - wanted).abs();
            miss(a).total_cmp(&miss(b))
        })
        .unwrap_or(lower);
    let fewest = (MIN_FLUID_SUPPORTS * request.h_over_dx - 1e-9).ceil() as usize;
    if m < fewest {
        return Err(AdviceError::TooFewParticles {
            particles: request.particles,
            across: m,
            h_over_dx: request.h_over_dx,
            needed: block_count(fewest, dim) as usize,
        });
    }
    let width = (request.volume_litres / LITRES_PER_CUBIC_METRE / 2.0).cbrt();
    let height = 2.0 * width;
    let mut counts = vec![m, 2 * m];
    let mut tank = match request.shape {
        Shape::Column => vec![width, 1.25 * height],
        Shape::DamBreak => vec![4.0 * width, 2.5 * width],
    };
    if dim == 3 {
        counts.push(m);
        tank.push(width);
    }
    Ok(AdvisedGeometry {
        shape: request.shape,
        height,
        width,
        depth: width,
        // Saturating: a count past usize is refused by the particle limit when validated.
        fluid_particles: counts.iter().fold(1, |n: usize, &c| n.saturating_mul(c)),
        counts,
        tank,
    })
}

/// The requested sound speed, or the one for the target variation; refused if it implies more
/// than [`MAX_DENSITY_VARIATION`].
fn advised_sound_speed(request: &AdviceRequest, free_fall_speed: f64) -> Result<f64, AdviceError> {
    let target = sound_speed_for(free_fall_speed, request.density_variation);
    let Some(c) = request.sound_speed else {
        return Ok(target);
    };
    let variation = density_variation(c, free_fall_speed);
    if variation > MAX_DENSITY_VARIATION {
        return Err(AdviceError::SoundSpeedTooLow {
            sound_speed: c,
            free_fall_speed,
            variation,
            minimum: sound_speed_for(free_fall_speed, MAX_DENSITY_VARIATION),
            target,
            target_variation: request.density_variation,
        });
    }
    Ok(c)
}

/// The parameters (the time step's cap is set once its bounds are known).
fn advised_params(request: &AdviceRequest, h: f64, sound_speed: f64) -> Params {
    Params {
        h,
        rho0: WATER_DENSITY,
        sound_speed,
        eos: ADVISED_EOS,
        pressure_form: PressureForm::DensityWeighted,
        kernel_set: request.kernel_set,
        viscosity: Viscosity::default(),
        gravity: STANDARD_GRAVITY,
        ..Params::default()
    }
}

/// The scene with the lattice mass.
fn advised_scene(
    request: &AdviceRequest,
    geometry: &AdvisedGeometry,
    spacing: f64,
    params: Params,
) -> Scene {
    let mut fluid = vec![geometry.width, geometry.height];
    if request.dim == 3 {
        fluid.push(geometry.depth);
    }
    let crossing = geometry.height / params.sound_speed;
    let (kind, end_time, relax, probes) = match request.shape {
        Shape::Column => (
            Geometry::Column(geometry::Column {
                width: vec![geometry.width; request.dim - 1],
                height: geometry.height,
                tank_height: Some(geometry.tank[1]),
                wall_layers: None,
            }),
            COLUMN_END_CROSSINGS * crossing,
            Some(Relaxation::default()),
            Vec::new(),
        ),
        Shape::DamBreak => (
            Geometry::DamBreak(geometry::DamBreak {
                fluid,
                tank: geometry.tank.clone(),
                wall_layers: None,
            }),
            DAM_BREAK_END_TAU * (geometry.width / params.gravity).sqrt(),
            None,
            far_wall_probes(geometry),
        ),
    };
    Scene {
        dim: request.dim,
        spacing,
        mass: Mass::Named(MassRule::Lattice),
        wall_mass: None,
        end_time,
        frames: FRAMES,
        geometry: kind,
        params,
        limits: Default::default(),
        initial_density: Default::default(),
        probes,
        probe_interval: None,
        relax,
        domain: None,
    }
}

/// The dam break's pressure probes on the far wall at [`FAR_WALL_PROBES`] of H (on the middle
/// plane in 3D), named by that fraction.
fn far_wall_probes(geometry: &AdvisedGeometry) -> Vec<Probe> {
    FAR_WALL_PROBES
        .iter()
        .map(|&fraction| {
            let mut position = vec![geometry.tank[0], fraction * geometry.height];
            if geometry.counts.len() == 3 {
                position.push(geometry.depth / 2.0);
            }
            Probe::new(format!("far-wall-{fraction}H"), position)
        })
        .collect()
}

/// Validates the scene, naming the option behind a size limit: the particles, h/dx for the
/// neighbours, and for the steps the sound speed if one was given (a column's steps,
/// `100 H/h`, do not depend on it; a dam break's grow with it), else the particles.
fn validate(scene: &Scene, request: &AdviceRequest) -> Result<(), AdviceError> {
    scene.validate().map_err(|error| {
        let option = match error {
            SceneError::TooManyParticles { .. } => AdviceOption::Particles,
            SceneError::TooManyNeighbours { .. } => AdviceOption::HOverDx,
            SceneError::TooManySteps { .. } if request.sound_speed.is_some() => {
                AdviceOption::SoundSpeed
            }
            SceneError::TooManySteps { .. } => AdviceOption::Particles,
            other => return AdviceError::Scene(other),
        };
        AdviceError::Limit { option, error }
    })
}
