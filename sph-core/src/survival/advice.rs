//! A complete, validated parameter set for a volume or a block of water and a particle count:
//! what `sph-verify advise` prints, as an API.
//!
//! [`advise`] turns an [`AdviceRequest`] (the water, [`Water`]: litres in a [`Shape`]'s
//! proportions or a block's and a tank's sizes; fluid particles, dimension, kernel set,
//! optionally the sound speed, h/dx and the target density variation) into an [`Advice`]:
//!
//! - **Geometry.** A block of fluid `W` wide and `H` high (`D` deep in 3D) stands against the
//!   x = 0 wall of a tank `L` long and `H_t` high (`D_t` deep), open at the top. The block
//!   is a **column** if it fills the tank's length (and depth), a **dam break** if it is
//!   shorter than the tank (in 3D its depth at most the tank's).
//!   - **By volume** ([`Water::Volume`]): both shapes hold a block `b` wide and `2b` high (`b`
//!     deep in 3D), so `V = 2 b^3` and `b = (V/2)^(1/3)`, in the shape's tank for it
//!     ([`Shape::tank_for`]). A column fills a tank of its own width, [`TANK_HEIGHT_OVER_FLUID`]
//!     times its height high: `H = 2b = (4V)^(1/3)` (width and depth `H/2`, `V = H^3/4`). A dam
//!     break is Martin & Moyce's block of width `a = b` and height `2a` in a tank `4a` long
//!     ([`DAM_BREAK_TANK_LENGTH`]) and `2.5a` high (`a` deep in 3D): the proportions of
//!     `data/scenes/dam_break_2d.toml` (0.4 x 0.8 in 1.6 x 1.0) and `dam_break_3d.toml`.
//!   - **By sizes** ([`Water::Block`]): the block and the tank as given (m), the general case.
//!     Both must be positive and finite, with as many sizes as dimensions; the block must fit
//!     in the tank, and a dam break's tank must be higher than its block (room above for the
//!     surge's run-up; refused on the lattice below, so by at least a spacing). A block as long
//!     as the tank but shallower than it (3D) is refused: the surge would run along z.
//!     A block without a tank (`sph-verify advise --fluid` without `--tank`) is in its
//!     shape's tank ([`Water::block_in`]): by default a column in a tank of its own width, as
//!     the same shape by volume.
//!
//!   The volume of a 2D scene is that of a slice as deep as the block is wide
//!   ([`AdvisedGeometry::depth`]): its area times that depth is V, for either request.
//! - **Spacing.** The height is kept, `dx = H/n_y`, and the width (and depth) are the nearest
//!   whole numbers of spacings, `n_a = round(W_a/dx)`: the block is a whole lattice of
//!   `n_x x n_y (x n_z)` particles with its other sizes rounded by at most `dx/2`, and the tank
//!   likewise (the scene builder places its walls on the fluid's lattice). `n_y` is the count
//!   whose lattice is nearest the request, or one of its two neighbours if that rounds the
//!   block's sizes less (the count then moves by about one row, a relative `D/n_y`): the sizes
//!   are what a user measured, the count a resolution asked for roughly. The height is the
//!   one kept because it sets the free-fall speed `sqrt(2 g H)`, hence the sound speed and the
//!   step, the hydrostatic pressure and the probes' heights; a width off by under half a
//!   spacing moves a dam break's time scale `sqrt(a/g)` by under `dx/(4a)`. The sizes asked for
//!   are kept beside the lattice's ([`AdvisedGeometry::fluid_asked`], `tank_asked`) and the
//!   table prints the change. A volume's proportions `W = H/2` are exact for every even
//!   `n_y = 2m` (one of any two neighbours): its block is the whole lattice `m x 2m (x m)` with
//!   `dx = b/m`, `2 m^D` particles, with the whole m whose count is nearest the request
//!   (consecutive counts differ by `2 ((m+1)^D - m^D)`, so the count is within half of that of
//!   the request). The block needs at least [`MIN_FLUID_SUPPORTS`] support radii across its
//!   narrowest side ([`AdviceError::TooFewParticles`]). `h = (h/dx) dx`.
//! - **Sound speed.** The given one, or [`sound_speed_for`]`(sqrt(2 g H), eta)` =
//!   `sqrt(2 g H / eta)` for the target relative density variation eta (default
//!   [`DEFAULT_DENSITY_VARIATION`]); either way the variation it implies,
//!   `(sqrt(2 g H)/c)^2` ([`density_variation`]), must not exceed
//!   [`MAX_DENSITY_VARIATION`]: a lower c is refused ([`AdviceError::SoundSpeedTooLow`]).
//! - **Time step.** Adaptive: dt is the smallest of the CFL, viscous and force bounds each
//!   step ([`step_advice`]: at rest under gravity and at `v = sqrt(2 g H)`), capped at the
//!   bound at rest, so that a run never steps beyond what the advice prints.
//! - **Steps** ([`Advice::step_estimate`]): the relaxation's and a column's at the bound at
//!   rest (the column stays at rest), a dam break's at the bound at `sqrt(2 g H)`, the speed
//!   scale of its flow; and of those, the dam break's after its surge meets the far wall
//!   ([`Advice::impact_time`]), when the run-up throws spray above the tank (which makes its
//!   steps dearer: see `sph-verify advise`'s run-time estimate).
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
//!   Euler, the block and the tank at their lattice sizes, and
//!   - a column: a `[relax]` phase of the default
//!     [`DEFAULT_RELAX_CROSSINGS`](crate::relaxation::DEFAULT_RELAX_CROSSINGS) (7) crossings
//!     `H/c` at the default damping, then
//!     [`COLUMN_END_CROSSINGS`] crossings (five periods `4H/c` of its slowest acoustic mode)
//!     to show the settled state;
//!   - a dam break: no relaxation (the experiment's block starts at rest on the lattice, as in
//!     the example), an end time of [`DAM_BREAK_END_TAU`] `sqrt(a/g)` with a the block's width
//!     (the example's 1 s at a = 0.4 m; there the surge meets the far wall at `T = t
//!     sqrt(2 g/a)` of about 3, `tau = t sqrt(g/a)` of 2.1, so the run covers the impact and the
//!     run-up after it), and the example's four far-wall pressure probes at heights
//!     [`FAR_WALL_PROBES`] times the block's height H (on the block's middle plane in 3D).
//!
//! A bad request is refused with an error that names the option ([`AdviceOption`]) and says
//! what to change.
//!
//! ```
//! use sph_core::survival::advice::{AdviceRequest, Shape, Sizes, Water, advise};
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
//!
//! // A 0.3 m x 0.6 m block in a 1.2 m x 0.75 m tank: a dam break on a 30 x 60 lattice.
//! let block = Water::Block { fluid: "0.3x0.6".parse()?, tank: "1.2x0.75".parse()? };
//! let request = AdviceRequest { water: block, calibration: None, ..AdviceRequest::new(1.0, 1800) };
//! let advice = advise(&request, |_| {})?;
//! assert_eq!(advice.geometry.shape, Shape::DamBreak);
//! assert_eq!(advice.geometry.counts, [30, 60]);
//! // A 2D slice as deep as the block is wide: 0.3 x 0.6 x 0.3 m^3 = 54 l.
//! assert!((advice.geometry.volume() - 0.054).abs() < 1e-12);
//! # let _: Sizes = "1x2".parse()?;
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
/// A tank's height over its block's when the tank is the shape's own ([`Shape::tank_for`]):
/// the column's default `tank_height` (1.25 H) and the example dam break's 1.0 m over 0.8 m.
pub const TANK_HEIGHT_OVER_FLUID: f64 = 1.25;
/// A dam break's tank length over its block's width when the tank is the shape's own: the
/// example's 1.6 m over 0.4 m.
pub const DAM_BREAK_TANK_LENGTH: f64 = 4.0;
/// Litres per cubic metre.
const LITRES_PER_CUBIC_METRE: f64 = 1e3;

/// The shape of the water.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A column at rest filling a tank of its own width.
    Column,
    /// A block released against one end of a longer tank.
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

    /// The shape's tank for a block `fluid` (W x H [x D]): a column's is the block's width
    /// (and depth), a dam break's [`DAM_BREAK_TANK_LENGTH`] times it long; both
    /// [`TANK_HEIGHT_OVER_FLUID`] times the block's height high and as deep as the block.
    pub fn tank_for(self, fluid: Sizes) -> Sizes {
        let mut tank = fluid;
        tank.values[1] *= TANK_HEIGHT_OVER_FLUID;
        if self == Shape::DamBreak {
            tank.values[0] *= DAM_BREAK_TANK_LENGTH;
        }
        tank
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

/// Sizes along x, y and, in 3D, z (m): a block's width, height and depth, or a tank's length,
/// height and depth. Written `WxH` or `WxHxD` ([`FromStr`](std::str::FromStr), `Display`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    values: [f64; 3],
    len: usize,
}

impl Sizes {
    /// 2D sizes: along x and y.
    pub const fn new_2d(x: f64, y: f64) -> Self {
        Self {
            values: [x, y, 0.0],
            len: 2,
        }
    }

    /// 3D sizes: along x, y and z.
    pub const fn new_3d(x: f64, y: f64, z: f64) -> Self {
        Self {
            values: [x, y, z],
            len: 3,
        }
    }

    /// The sizes, x first.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

impl std::str::FromStr for Sizes {
    type Err = String;

    /// `WxH` or `WxHxD`: two or three numbers (m) separated by `x`. Any number is read
    /// (`-1`, `NaN`); [`advise`] says which are not sizes.
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split('x').collect();
        let values = parts
            .iter()
            .map(|part| {
                part.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("{part:?} in {s:?} is not a number of metres"))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        match values[..] {
            [x, y] => Ok(Self::new_2d(x, y)),
            [x, y, z] => Ok(Self::new_3d(x, y, z)),
            _ => Err(format!(
                "{s:?} has {} sizes: give 2 (WxH, in 2D) or 3 (WxHxD, in 3D) in metres, \
                 separated by x",
                values.len()
            )),
        }
    }
}

impl fmt::Display for Sizes {
    /// `WxH` or `WxHxD`, each size as Rust prints it (the shortest text that reads back).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text: Vec<String> = self.as_slice().iter().map(f64::to_string).collect();
        f.write_str(&text.join("x"))
    }
}

/// How much water, and where (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Water {
    /// `volume_litres` of water in `shape`'s fixed proportions: a block `b` wide, `2b` high
    /// (`b` deep in 3D) in the shape's tank for it.
    Volume {
        /// The volume (litres).
        volume_litres: f64,
        /// Column or dam break.
        shape: Shape,
    },
    /// A block `fluid` (W x H [x D], m) against the x = 0 wall of a tank `tank` (its inner
    /// L x H_t [x D_t], m): a column if the block fills the tank's length (and depth), a dam
    /// break if it is shorter. In 2D the volume is that of a slice W deep.
    Block {
        /// The block's width, height [and depth] (m).
        fluid: Sizes,
        /// The tank's inner length, height [and depth] (m).
        tank: Sizes,
    },
}

impl Water {
    /// A block `fluid` in `shape`'s tank for it ([`Shape::tank_for`]): what `--fluid` without
    /// `--tank` asks for (a column by default).
    pub fn block_in(fluid: Sizes, shape: Shape) -> Self {
        Water::Block {
            fluid,
            tank: shape.tank_for(fluid),
        }
    }
}

/// What a user asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdviceRequest {
    /// The water: a volume in a shape's proportions, or a block and its tank.
    pub water: Water,
    /// The fluid particles wanted.
    pub particles: usize,
    /// 2 or 3.
    pub dim: usize,
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// The sound speed (m/s); `None`: the one that gives `density_variation`.
    pub sound_speed: Option<f64>,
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
            water: Water::Volume {
                volume_litres,
                shape: Shape::Column,
            },
            particles,
            dim: DEFAULT_DIM,
            kernel_set: DEFAULT_KERNEL_SET,
            sound_speed: None,
            h_over_dx: DEFAULT_H_OVER_DX,
            density_variation: DEFAULT_DENSITY_VARIATION,
            calibration: Some(CalibrationOptions::default()),
        }
    }
}

/// A request's option. Errors name it by its field of [`AdviceRequest`] or [`Water`]
/// ([`field`](Self::field), also its `Display`); a front end that takes the options under
/// names of its own shows an error with [`AdviceError::named`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdviceOption {
    /// `volume_litres` ([`Water::Volume`]).
    Volume,
    /// `fluid` ([`Water::Block`]).
    Fluid,
    /// `tank` ([`Water::Block`]).
    Tank,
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
            AdviceOption::Fluid => "fluid",
            AdviceOption::Tank => "tank",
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
        /// The block's narrowest side in spacings that they give.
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
                "{} = {particles}: the block would be {across} particles ({:.2} h) across its \
                 narrowest side, fewer than {MIN_FLUID_SUPPORTS} h = {:.1} spacings at h/dx = \
                 {h_over_dx}: ask for at least {needed} particles, or lower {}",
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

/// Where the water is: the block and the tank on the lattice, beside the sizes asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct AdvisedGeometry {
    /// Column or dam break.
    pub shape: Shape,
    /// The fluid's height H (m), as asked (a volume's `2b`).
    pub height: f64,
    /// The block's width (m), a whole number of spacings: the column's width, the dam break's
    /// a.
    pub width: f64,
    /// The block's depth (m): along z in 3D (a whole number of spacings); in 2D the depth of
    /// the slice whose area times it is the volume, the block's width.
    pub depth: f64,
    /// Lattice particles along x, y[, z].
    pub counts: Vec<usize>,
    /// Fluid particles, the product of `counts`.
    pub fluid_particles: usize,
    /// The tank's inner size (m), x, y[, z], a whole number of spacings on each axis.
    pub tank: Vec<f64>,
    /// The block's sizes asked for (m), x, y[, z], before the lattice rounding (a volume's
    /// `b`, `2b`[, `b`]).
    pub fluid_asked: Vec<f64>,
    /// The tank's inner size asked for (m), before the lattice rounding.
    pub tank_asked: Vec<f64>,
}

impl AdvisedGeometry {
    /// The water's volume (m^3): width x height x depth, in 2D with the slice's depth.
    pub fn volume(&self) -> f64 {
        self.width * self.height * self.depth
    }

    /// The block's lattice sizes (m), x, y[, z]: what the scene builds.
    pub fn fluid(&self) -> Vec<f64> {
        let mut fluid = vec![self.width, self.height];
        if self.counts.len() == 3 {
            fluid.push(self.depth);
        }
        fluid
    }

    /// The relative change of each of the block's sizes from the one asked for to the
    /// lattice's, `(lattice - asked) / asked`, x first (zero for the height).
    pub fn fluid_change(&self) -> Vec<f64> {
        relative_changes(&self.fluid(), &self.fluid_asked)
    }

    /// The relative change of each of the tank's sizes from the one asked for to the
    /// lattice's, x first.
    pub fn tank_change(&self) -> Vec<f64> {
        relative_changes(&self.tank, &self.tank_asked)
    }
}

/// `(lattice - asked) / asked` for each pair.
fn relative_changes(lattice: &[f64], asked: &[f64]) -> Vec<f64> {
    lattice
        .iter()
        .zip(asked)
        .map(|(lattice, asked)| lattice / asked - 1.0)
        .collect()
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
    /// The run's: a column's at the bound at rest, a dam break's at the bound at
    /// `sqrt(2 g H)`.
    pub run: f64,
    /// Of the run's, those after a dam break's surge meets the far wall
    /// ([`Advice::impact_time`]), at the bound at `sqrt(2 g H)`; zero for a column.
    pub after_impact: f64,
}

impl StepEstimate {
    /// The relaxation's and the run's.
    pub fn total(&self) -> f64 {
        self.relaxation + self.run
    }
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

    /// When a dam break's surge meets the far wall (s): `t_i = (L - a) / sqrt(g H)`, the
    /// distance from the block's face to the far wall at the front's mean speed `sqrt(g H)`
    /// (Martin & Moyce 1952, Phil. Trans. R. Soc. A 244: the front of their `H = 2a` column
    /// reaches `x = 4a` at `T = t sqrt(2 g/a)` of about 3, a mean `3a / (3 sqrt(a/(2g))) =
    /// sqrt(g H)`; the example dam break's first far-wall probe reads the impact at 0.444 s
    /// against `t_i` = 0.428 s). At most the end time; `None` for a column.
    pub fn impact_time(&self) -> Option<f64> {
        let g = &self.geometry;
        let front_speed = (self.scene.params.gravity.abs() * g.height).sqrt();
        (g.shape == Shape::DamBreak)
            .then(|| ((g.tank[0] - g.width) / front_speed).min(self.scene.end_time))
    }

    /// The steps of a run: the relaxation's at the bound at rest; the run's at the bound at
    /// rest for a column (it stays at rest: measured 3203 steps against 3200 for 1 l at 2048
    /// particles) and at the bound at `sqrt(2 g H)` for a dam break, the speed scale of its
    /// flow (measured 11,409 steps against 11,000 for the example's proportions at 3200
    /// particles, 10,000 at rest: the surge's front and its spray, up to 2.8 `sqrt(2 g H)`,
    /// take smaller steps still, the bulk larger ones); and of those, the dam break's after
    /// [`impact_time`](Self::impact_time).
    pub fn step_estimate(&self) -> StepEstimate {
        let (at_rest, _) = self.steps.at_rest.smallest();
        let end = self.scene.end_time;
        let (run, after_impact) = match self.impact_time() {
            None => ((end / at_rest).ceil(), 0.0),
            Some(impact) => (
                (end / self.steps.dt).ceil(),
                ((end - impact) / self.steps.dt).ceil(),
            ),
        };
        StepEstimate {
            relaxation: (self.relaxation_time() / at_rest).ceil(),
            run,
            after_impact,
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
    // dx = H / n_y, as the geometry computed it.
    let spacing = geometry.height / geometry.counts[1] as f64;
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

/// An option's value out of range, with what to change.
fn invalid(option: AdviceOption, value: impl fmt::Debug, fix: &str) -> AdviceError {
    AdviceError::Invalid {
        option,
        value: format!("{value:?}"),
        fix: fix.to_owned(),
    }
}

/// The options' ranges, before anything is derived from them.
fn check_request(request: &AdviceRequest) -> Result<(), AdviceError> {
    if request.dim != 2 && request.dim != 3 {
        return Err(AdviceError::Invalid {
            option: AdviceOption::Dim,
            value: request.dim.to_string(),
            fix: "use 2 or 3".to_owned(),
        });
    }
    check_water(&request.water, request.dim)?;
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

/// A positive finite volume, or a block and a tank of `dim` positive finite sizes with the
/// block inside the tank.
fn check_water(water: &Water, dim: usize) -> Result<(), AdviceError> {
    match *water {
        Water::Volume { volume_litres, .. } => {
            if !(volume_litres.is_finite() && volume_litres > 0.0) {
                return Err(invalid(
                    AdviceOption::Volume,
                    volume_litres,
                    "give a positive volume in litres",
                ));
            }
            Ok(())
        }
        Water::Block { fluid, tank } => {
            check_sizes(AdviceOption::Fluid, fluid, dim, ["WxH", "WxHxD"])?;
            check_sizes(AdviceOption::Tank, tank, dim, ["LxH", "LxHxD"])?;
            check_fit(fluid, tank)
        }
    }
}

/// `dim` sizes, each positive and finite; `patterns` are the option's 2D and 3D forms.
fn check_sizes(
    option: AdviceOption,
    sizes: Sizes,
    dim: usize,
    patterns: [&str; 2],
) -> Result<(), AdviceError> {
    let wrong = |fix: String| AdviceError::Invalid {
        option,
        value: sizes.to_string(),
        fix,
    };
    let given = sizes.as_slice().len();
    if given != dim {
        return Err(wrong(format!(
            "{given} sizes for a {dim}D scene: give {dim}, {} in metres (or change dim)",
            patterns[dim - 2]
        )));
    }
    if let Some(bad) = sizes
        .as_slice()
        .iter()
        .find(|s| !(s.is_finite() && **s > 0.0))
    {
        return Err(wrong(format!(
            "{bad} is not a size: give positive lengths in metres, {}",
            patterns[dim - 2]
        )));
    }
    Ok(())
}

/// The block no larger than the tank on any axis.
fn check_fit(fluid: Sizes, tank: Sizes) -> Result<(), AdviceError> {
    const EXTENTS: [&str; 3] = ["long", "high", "deep"];
    let outside = fluid
        .as_slice()
        .iter()
        .zip(tank.as_slice())
        .position(|(f, t)| f > t);
    match outside {
        Some(axis) => Err(AdviceError::Invalid {
            option: AdviceOption::Tank,
            value: tank.to_string(),
            fix: format!(
                "the block ({fluid} m) must fit inside the tank: make the tank at least {} m \
                 {}, or the block smaller",
                fluid.as_slice()[axis],
                EXTENTS[axis]
            ),
        }),
        None => Ok(()),
    }
}

/// The block and the tank asked for: a volume's block `b x 2b (x b)` with `b = (V/2)^(1/3)` in
/// its shape's tank, or the sizes as given.
fn asked_sizes(request: &AdviceRequest) -> (Sizes, Sizes) {
    match request.water {
        Water::Volume {
            volume_litres,
            shape,
        } => {
            let b = (volume_litres / LITRES_PER_CUBIC_METRE / 2.0).cbrt();
            let fluid = match request.dim {
                2 => Sizes::new_2d(b, 2.0 * b),
                _ => Sizes::new_3d(b, 2.0 * b, b),
            };
            (fluid, shape.tank_for(fluid))
        }
        Water::Block { fluid, tank } => (fluid, tank),
    }
}

/// Lattice counts of the block `fluid` with `n_y` spacings in its height: `dx = H/n_y`,
/// `n_a = round(W_a/dx)` on the other axes.
fn block_counts(fluid: &[f64], n_y: usize) -> Vec<usize> {
    let dx = fluid[1] / n_y as f64;
    fluid
        .iter()
        .enumerate()
        .map(|(axis, &size)| match axis {
            1 => n_y,
            _ => (size / dx).round() as usize,
        })
        .collect()
}

/// The particles of a lattice (a float: a huge request gives a large number, not an
/// overflow).
fn particle_count(counts: &[usize]) -> f64 {
    counts.iter().map(|&n| n as f64).product()
}

/// The largest relative change `|n_a dx / W_a - 1|` of the block's sizes on the lattice with
/// `n_y` spacings in its height (zero when every size is a whole number of spacings).
fn size_rounding(fluid: &[f64], n_y: usize) -> f64 {
    let dx = fluid[1] / n_y as f64;
    block_counts(fluid, n_y)
        .iter()
        .zip(fluid)
        .map(|(&n, &size)| (n as f64 * dx / size - 1.0).abs())
        .fold(0.0, f64::max)
}

/// The height's spacing count whose block has the particle count nearest `wanted` (the
/// smaller block on a tie). The count grows with `n_y` (as about `n_y^D` times the block's
/// aspect ratios), so the search starts from that estimate and moves to the last count not
/// above `wanted`, then takes it or the next.
fn nearest_height_count(fluid: &[f64], wanted: f64) -> usize {
    let count = |n_y: usize| particle_count(&block_counts(fluid, n_y));
    let aspect: f64 = fluid
        .iter()
        .enumerate()
        .filter(|&(axis, _)| axis != 1)
        .map(|(_, size)| size / fluid[1])
        .product();
    let estimate = (wanted / aspect).powf(1.0 / fluid.len() as f64);
    let mut n_y = (estimate.floor() as usize).max(1);
    while n_y > 1 && count(n_y) > wanted {
        n_y -= 1;
    }
    while count(n_y + 1) <= wanted {
        n_y += 1;
    }
    let miss = |n_y: usize| (count(n_y) - wanted).abs();
    if miss(n_y + 1) < miss(n_y) {
        n_y + 1
    } else {
        n_y
    }
}

/// The height's spacing count of the advised lattice: the count-nearest one
/// ([`nearest_height_count`]) or a neighbour, whichever rounds the other sizes least
/// ([`size_rounding`]), the count-nearer on a tie. A volume's `W = H/2` is then exact (one of
/// any two neighbours is even), with the even count nearest the request: `dx = b/m`.
fn height_count(fluid: &[f64], wanted: f64) -> usize {
    let nearest = nearest_height_count(fluid, wanted);
    let miss = |n_y: usize| (particle_count(&block_counts(fluid, n_y)) - wanted).abs();
    // Rounding differences below this are round-off (a few operations on f64s).
    const ROUND_OFF: f64 = 1e-12;
    [nearest, nearest - 1, nearest + 1]
        .into_iter()
        .filter(|&n_y| n_y >= 1)
        .min_by(|&a, &b| {
            let (ra, rb) = (size_rounding(fluid, a), size_rounding(fluid, b));
            if (ra - rb).abs() <= ROUND_OFF {
                miss(a).total_cmp(&miss(b)).then(a.cmp(&b))
            } else {
                ra.total_cmp(&rb)
            }
        })
        .unwrap_or(nearest)
}

/// The fewest particles for which the advised block is at least `fewest` spacings across
/// every side: the count of the lattice [`height_count`] advises for the smallest wide-enough
/// lattice's count. The narrowest side `W_min` is wide enough for `round(W_min n_y / H) >=
/// fewest`, i.e. `n_y >= (fewest - 1/2) H / W_min` (and the height for `n_y >= fewest`); if
/// the advice for that count takes the narrower neighbour (whose sizes round better), the
/// advice for the next count, whose neighbours are all wide enough.
fn fewest_particles(fluid: &[f64], fewest: usize) -> usize {
    let narrowest = fluid.iter().copied().fold(f64::INFINITY, f64::min);
    let wide_enough = |n_y: usize| block_counts(fluid, n_y).iter().all(|&n| n >= fewest);
    let bound = (fewest as f64).max((fewest as f64 - 0.5) * fluid[1] / narrowest);
    let mut n_y = (bound.ceil() as usize).max(1);
    while !wide_enough(n_y) {
        n_y += 1;
    }
    while n_y > 1 && wide_enough(n_y - 1) {
        n_y -= 1;
    }
    let count = |n_y: usize| particle_count(&block_counts(fluid, n_y));
    let advised = |n_y: usize| height_count(fluid, count(n_y));
    let chosen = match advised(n_y) {
        chosen if wide_enough(chosen) => chosen,
        _ => advised(n_y + 1),
    };
    count(chosen) as usize
}

/// `count` spacings of `dx`, or `asked` if that is the same length to round-off (1e-10 of a
/// spacing, well inside the scene builder's 1e-9 when it counts the spacings back), so that a
/// size already on the lattice is written as given.
fn lattice_size(asked: f64, count: usize, dx: f64) -> f64 {
    let lattice = count as f64 * dx;
    if (asked / dx - count as f64).abs() <= 1e-10 {
        asked
    } else {
        lattice
    }
}

/// The geometry: the block asked for on the lattice of [`height_count`] (height kept, the
/// other sizes rounded to whole spacings), in the tank on the same lattice, with
/// its shape; refused if the block is too narrow for [`MIN_FLUID_SUPPORTS`] support radii, as
/// long as the tank but shallower, or a dam break without room above it.
fn advised_geometry(request: &AdviceRequest) -> Result<AdvisedGeometry, AdviceError> {
    let (fluid_asked, tank_asked) = asked_sizes(request);
    let (fluid, tank) = (fluid_asked.as_slice(), tank_asked.as_slice());
    let n_y = height_count(fluid, request.particles as f64);
    let counts = block_counts(fluid, n_y);
    let fewest = (MIN_FLUID_SUPPORTS * request.h_over_dx - 1e-9).ceil() as usize;
    let across = counts.iter().copied().min().unwrap_or(0);
    if across < fewest {
        return Err(AdviceError::TooFewParticles {
            particles: request.particles,
            across,
            h_over_dx: request.h_over_dx,
            needed: fewest_particles(fluid, fewest),
        });
    }
    let dx = fluid[1] / n_y as f64;
    let tank_counts: Vec<usize> = tank.iter().map(|&t| (t / dx).round() as usize).collect();
    let shape = lattice_shape(fluid_asked, tank_asked, &counts, &tank_counts, dx)?;
    let on_lattice = |asked: &[f64], counts: &[usize]| -> Vec<f64> {
        asked
            .iter()
            .zip(counts)
            .map(|(&size, &n)| lattice_size(size, n, dx))
            .collect()
    };
    // The height is n_y spacings of H / n_y: H itself, to round-off.
    let block = on_lattice(fluid, &counts);
    let tank = on_lattice(tank, &tank_counts);
    Ok(AdvisedGeometry {
        shape,
        height: block[1],
        width: block[0],
        depth: block.get(2).copied().unwrap_or(block[0]),
        // Saturating: a count past usize is refused by the particle limit when validated.
        fluid_particles: counts.iter().fold(1, |n: usize, &c| n.saturating_mul(c)),
        counts,
        tank,
        fluid_asked: fluid.to_vec(),
        tank_asked: tank_asked.as_slice().to_vec(),
    })
}

/// The shape of a block of `counts` spacings in a tank of `tank_counts`: a column if it fills
/// the tank's length (and depth), a dam break if it is shorter, with the tank at least a
/// spacing higher than the block; a block as long as the tank but shallower is refused.
fn lattice_shape(
    fluid: Sizes,
    tank: Sizes,
    counts: &[usize],
    tank_counts: &[usize],
    dx: f64,
) -> Result<Shape, AdviceError> {
    let longer = tank_counts[0] > counts[0];
    let deeper = counts.len() == 3 && tank_counts[2] > counts[2];
    let wrong = |option, value: Sizes, fix: String| AdviceError::Invalid {
        option,
        value: value.to_string(),
        fix,
    };
    match (longer, deeper) {
        (false, false) => Ok(Shape::Column),
        (false, true) => Err(wrong(
            AdviceOption::Fluid,
            fluid,
            format!(
                "the block fills the tank's length ({} m, to the spacing dx = {dx:.4e} m) but \
                 not its depth: make it as deep as the tank for a column, or shorter than the \
                 tank for a dam break",
                tank.as_slice()[0]
            ),
        )),
        (true, _) if tank_counts[1] <= counts[1] => Err(wrong(
            AdviceOption::Tank,
            tank,
            format!(
                "a dam break needs room above its block: make the tank higher than the block's \
                 {} m, by at least a spacing ({dx:.4e} m)",
                fluid.as_slice()[1]
            ),
        )),
        (true, _) => Ok(Shape::DamBreak),
    }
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

/// The scene with the lattice mass: the block and the tank at their lattice sizes.
fn advised_scene(
    request: &AdviceRequest,
    geometry: &AdvisedGeometry,
    spacing: f64,
    params: Params,
) -> Scene {
    let fluid = geometry.fluid();
    let crossing = geometry.height / params.sound_speed;
    let (kind, end_time, relax, probes) = match geometry.shape {
        Shape::Column => {
            // The column's width and depth are its tank's.
            let mut width = fluid.clone();
            width.remove(1);
            (
                Geometry::Column(geometry::Column {
                    width,
                    height: geometry.height,
                    tank_height: Some(geometry.tank[1]),
                    wall_layers: None,
                }),
                COLUMN_END_CROSSINGS * crossing,
                Some(Relaxation::default()),
                Vec::new(),
            )
        }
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

/// The dam break's pressure probes on the far wall at [`FAR_WALL_PROBES`] of H (on the block's
/// middle plane in 3D), named by that fraction.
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
