//! Scenes: a fluid column or a dam break in a walled tank, or a free blob; built in code or
//! loaded from a TOML file, and validated with errors that name the field.
//!
//! ```
//! use sph_core::{Scene, glam::DVec2};
//! let scene = Scene::from_toml_str(r#"
//!     dim = 2
//!     spacing = 0.02
//!     end_time = 0.5
//!     [geometry]
//!     kind = "dam-break"
//!     fluid = [0.4, 0.6]
//!     tank = [1.2, 0.8]
//!     [params]
//!     h = 0.04
//!     rho0 = 1000.0
//!     sound_speed = 35.0
//!     kernel_set = "muller"
//!     gravity = 9.81
//!     time_step = { kind = "adaptive", max_dt = 1e-3 }
//! "#).unwrap();
//! let particles = scene.build::<DVec2>().unwrap();
//! assert_eq!(particles.fluid_count(), 20 * 30);
//! ```

use crate::continuity::hydrostatic_density;
use crate::domain::{DEFAULT_MAX_EXCLUDED_FRACTION, Domain, DomainTable};
use crate::geometry::{Blob, Geometry};
use crate::lattice::block_points;
use crate::params::{
    DEFAULT_MAX_DENSITY_ERROR, DensityFormulation, ParamError, Params, PressureSolver,
    ReflectingBox,
};
use crate::probes::{Probe, ProbeError, ProbeSampler, WallFaces, validate_probes};
use crate::relaxation::{RelaxPhase, Relaxation};
use crate::solver::bytes_per_particle;
use crate::{Kind, Particles, Vector, lattice_neighbours};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The particle mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a mass in kg (a number) or \"lattice\"")]
pub enum Mass {
    /// `"lattice"`: the mass that gives an interior lattice particle exactly rho0.
    Named(MassRule),
    /// A mass in kg (kg/m in 2D).
    Value(f64),
}

/// Named mass rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MassRule {
    /// [`lattice_mass`](crate::lattice_mass) with the density kernel.
    Lattice,
}

impl Default for Mass {
    fn default() -> Self {
        Mass::Named(MassRule::Lattice)
    }
}

/// A complete scene: geometry, resolution, parameters and run length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// 2 or 3.
    pub dim: usize,
    /// Particle spacing dx (m).
    pub spacing: f64,
    /// Particle mass (default: lattice mass).
    #[serde(default)]
    pub mass: Mass,
    /// The wall particles' mass, if it differs from the fluid's `mass` (default: the same).
    /// A fluid made lighter than the lattice mass packs closer than the walls' spacing; walls
    /// of the lattice mass (`wall_mass = "lattice"`) keep the density of a wall at rest, which
    /// a calibrated mass needs ([`crate::survival::calibration`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_mass: Option<Mass>,
    /// Simulated time (s).
    pub end_time: f64,
    /// Output frames over the run, at least 1 (default 50).
    #[serde(default = "default_frames")]
    pub frames: usize,
    /// Where the fluid and walls are.
    pub geometry: Geometry,
    /// Physical and numerical parameters.
    pub params: Params,
    /// How large a run the scene may ask for (a `[limits]` table; defaults in [`Limits`]).
    #[serde(default)]
    pub limits: Limits,
    /// The fluid density a continuity-density run starts from (summation density ignores
    /// it): `hydrostatic` (default) or `rest`.
    #[serde(default)]
    pub initial_density: InitialDensity,
    /// Points where a run samples the fluid's pressure and velocity: `[[probes]]` tables,
    /// each with a `name` (non-empty, unique) and a `position` of D coordinates (m) inside the
    /// tank if there is one (see [`probes`](crate::probes); default none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<Probe>,
    /// Time between probe samples (s), default `end_time / 1000` (`DEFAULT_PROBE_SAMPLES`);
    /// a run samples at the end of the first step at or after each multiple of it (and at
    /// t = 0), so at most once per step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe_interval: Option<f64>,
    /// A relaxation phase before the run proper (a `[relax]` table with optional `time` and
    /// `damping`, see [`relaxation`](crate::relaxation)); default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax: Option<Relaxation>,
    /// The box fluid particles may not leave (a `[domain]` table with optional `min`, `max`
    /// and `max_excluded_fraction`; default: the tank's, see [`Scene::domain`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<DomainTable>,
}

/// The largest scene file read (64 MB).
pub const MAX_SCENE_FILE_BYTES: u64 = 64 << 20;

/// Probe samples over a run when the scene gives no `probe_interval`.
pub const DEFAULT_PROBE_SAMPLES: f64 = 1000.0;

/// The density a continuity-density run starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum InitialDensity {
    /// `rho(p = rho0 g (H - y))` below the fluid's top H for a column or a dam break, so that
    /// water at rest starts in equilibrium; rho0 for a blob (no surface at rest).
    #[default]
    #[serde(rename = "hydrostatic")]
    Hydrostatic,
    /// rho0 everywhere.
    #[serde(rename = "rest")]
    Rest,
}

fn default_frames() -> usize {
    50
}

/// How large a run a scene may ask for; a scene above a limit is refused at load time with
/// its estimate, and opts in by raising the limit in its `[limits]` table. The defaults keep
/// a run within this project's 2-core, 24 GiB machine and a working day.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Fluid + wall particles, default 1e7 (about 3.6 GB in 2D, 5.4 GB in 3D by
    /// [`bytes_per_particle`]; a step of 1e7 particles takes seconds on two cores).
    pub max_particles: f64,
    /// Neighbours per particle, default 1000 (h up to 17.8 dx in 2D, 6.2 dx in 3D; SPH
    /// practice is 1.5 to 4 dx, 7 to 50 neighbours in 2D and 14 to 270 in 3D).
    pub max_neighbours: f64,
    /// Steps, estimated as `end_time` (plus the `[relax]` phase's time) over the first step's
    /// bound, default 1e6 (a 10 s dam break at the example's resolution takes about 1.2e5).
    pub max_steps: f64,
    /// Frames after the initial one (the scene's `frames` or `--frames`), default 1e4 (a
    /// frame every 0.1 ms of a 1 s run).
    pub max_frames: f64,
    /// Bytes of output (frames and probe rows, at most one frame and one probe sample per
    /// estimated step), default 1e10 (10 GB).
    pub max_output_bytes: f64,
    /// Pressure-solve iterations over the run at the cap of every step (`max_iterations`,
    /// plus `max_divergence_iterations` for DFSPH, times the estimated steps), default 1e8:
    /// the worst case an implicit run may reach before its iteration caps end every solve.
    pub max_solve_iterations: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_particles: 1e7,
            max_neighbours: 1e3,
            max_steps: 1e6,
            max_frames: 1e4,
            max_output_bytes: 1e10,
            max_solve_iterations: 1e8,
        }
    }
}

/// Bytes of one particle in a VTK frame: position, velocity, density, pressure and mass as
/// f64 (9 x 8), kind and id (2 x 4), and its vertex cell (3 x 4).
const FRAME_BYTES_PER_PARTICLE: f64 = 92.0;

/// Bytes of one number in a CSV row (Rust's shortest round-trip form of an f64 is at most 24
/// characters, and a comma).
const CSV_NUMBER_BYTES: f64 = 25.0;

/// What a scene will cost, estimated from its geometry and parameters before anything is
/// allocated (see [`Scene::estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneEstimate {
    /// Fluid particles (exact for blocks; the ball's volume for a blob).
    pub fluid_particles: f64,
    /// Wall particles.
    pub wall_particles: f64,
    /// Memory of the particles and the solver's buffers (bytes).
    pub memory_bytes: f64,
    /// Lattice neighbours per particle within h.
    pub neighbours: f64,
    /// The first step's size (s): see [`Params::initial_step`]; for an implicit solver, whose
    /// step follows the flow speed, the step at the fluid's fall speed `sqrt(2 g H)`.
    pub initial_dt: f64,
    /// `end_time / initial_dt`, rounded up: the steps of a run whose step stays that size.
    pub steps: f64,
    /// The `[relax]` phase's time over `initial_dt`, rounded up (0 without one).
    pub relax_steps: f64,
    /// Pressure-solve iterations if every solve of every step ran to its cap (0 for WCSPH).
    pub solve_iterations: f64,
    /// Bytes of frames and probe rows the run writes (at most one frame and one probe
    /// sample per step).
    pub output_bytes: f64,
}

impl SceneEstimate {
    /// Fluid + wall particles.
    pub fn particles(&self) -> f64 {
        self.fluid_particles + self.wall_particles
    }
}

/// A scene that cannot be run: names the field and says what to change.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for a scene (unknown field, kernel set or form, wrong type).
    #[error("scene file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and field (quoted input cut to a readable length).
        message: String,
    },
    /// A parameter is invalid.
    #[error("invalid [params]: {0}")]
    Param(ParamError),
    /// The top-level mass is invalid (not positive, or its self contribution exceeds rho0).
    #[error("invalid mass: {0}")]
    Mass(ParamError),
    /// A probe is invalid.
    #[error("invalid [[probes]]: {0}")]
    Probe(#[from] ProbeError),
    /// A scene value is invalid.
    #[error("scene field {field} = {value}: {fix}")]
    Field {
        /// The field, e.g. `geometry.fluid[1]`.
        field: String,
        /// Its value.
        value: String,
        /// What to change.
        fix: &'static str,
    },
    /// The scene has no fluid particles.
    #[error(
        "the scene has no fluid particles: make the fluid at least one spacing ({spacing} m) in every direction"
    )]
    EmptyFluid {
        /// The spacing.
        spacing: f64,
    },
    /// The walls are thinner than the support radius.
    #[error(
        "geometry.wall_layers = {layers} gives walls {thickness} m thick, thinner than h = {h} m: \
         use at least {needed} layers (or leave wall_layers out)"
    )]
    WallsTooThin {
        /// Requested layers.
        layers: usize,
        /// layers * dx.
        thickness: f64,
        /// Support radius.
        h: f64,
        /// Layers needed.
        needed: usize,
    },
    /// More particles than [`Limits::max_particles`].
    #[error(
        "this scene needs about {:.3e} particles ({:.3e} fluid + {:.3e} wall, about {}); the \
         limit is limits.max_particles = {limit:.3e}: coarsen the spacing, shrink the geometry \
         or the wall layers, or raise limits.max_particles",
        estimate.particles(), estimate.fluid_particles, estimate.wall_particles,
        Bytes(estimate.memory_bytes)
    )]
    TooManyParticles {
        /// The scene's estimate.
        estimate: SceneEstimate,
        /// The limit.
        limit: f64,
    },
    /// More neighbours per particle than [`Limits::max_neighbours`].
    #[error(
        "h = {h} m is {ratio:.3} dx, about {:.3e} neighbours per particle; the limit is \
         limits.max_neighbours = {limit:.3e}: lower h (1.5 to 4 dx is usual), or raise \
         limits.max_neighbours",
        estimate.neighbours
    )]
    TooManyNeighbours {
        /// The scene's estimate.
        estimate: SceneEstimate,
        /// Support radius (m).
        h: f64,
        /// h/dx.
        ratio: f64,
        /// The limit.
        limit: f64,
    },
    /// More steps than [`Limits::max_steps`].
    #[error(
        "this scene needs about {:.3e} steps ({:.3e} of end_time = {end_time:.3e} s and {:.3e} \
         of [relax], over a first step of {:.3e} s); the limit is limits.max_steps = \
         {limit:.3e}: shorten end_time or relax.time, check sound_speed, gravity and \
         time_step, or raise limits.max_steps",
        estimate.steps + estimate.relax_steps, estimate.steps, estimate.relax_steps,
        estimate.initial_dt
    )]
    TooManySteps {
        /// The scene's estimate.
        estimate: SceneEstimate,
        /// The run length (s).
        end_time: f64,
        /// The limit.
        limit: f64,
    },
    /// More frames, output or solve iterations than the limits allow.
    #[error("this scene asks for about {value:.3e} {what}; the limit is {limit:.3e}: {fix}")]
    TooLarge {
        /// What, with the limit's name.
        what: &'static str,
        /// The scene's value.
        value: f64,
        /// The limit.
        limit: f64,
        /// What to change.
        fix: &'static str,
    },
    /// The `[domain]` table is invalid or does not hold the fluid.
    #[error("[domain]: {0}")]
    Domain(String),
}

impl SceneError {
    fn too_much(what: &'static str, value: f64, limit: f64, fix: &'static str) -> Self {
        SceneError::TooLarge {
            what,
            value,
            limit,
            fix,
        }
    }
}

/// A byte count in decimal units, `2.2 GB` (scientific notation past exabytes).
struct Bytes(f64);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
        let mut value = self.0;
        for unit in units {
            if value < 1000.0 {
                return write!(f, "{value:.1} {unit}");
            }
            value /= 1000.0;
        }
        write!(f, "{:.1e} B", self.0)
    }
}

/// The longest line of a parse error that is quoted whole; longer ones (a 1 MB string value)
/// are cut, saying how much was left out.
const MESSAGE_LINE_LIMIT: usize = 200;

impl Scene {
    /// Parses and validates a scene from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, SceneError> {
        Self::parse(text, Path::new("<string>"))
    }

    /// Reads, parses and validates a scene file of at most [`MAX_SCENE_FILE_BYTES`]: a
    /// longer one (`/dev/zero`) is refused after reading that much, and one that is not
    /// UTF-8 names the line of the first bad byte.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        use std::io::Read;
        let read_error = |source| SceneError::Read {
            path: path.to_owned(),
            source,
        };
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|file| file.take(MAX_SCENE_FILE_BYTES + 1).read_to_end(&mut bytes))
            .map_err(read_error)?;
        let parse_error = |message: String| SceneError::Parse {
            path: path.to_owned(),
            message,
        };
        if bytes.len() as u64 > MAX_SCENE_FILE_BYTES {
            return Err(parse_error(format!(
                "longer than {} MB: a scene file is a few kB of TOML (is this the right file?)",
                MAX_SCENE_FILE_BYTES >> 20
            )));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
            parse_error(format!(
                "line {line} is not valid UTF-8 text: save the scene file as UTF-8"
            ))
        })?;
        Self::parse(&text, path)
    }

    fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.to_owned(),
            message: parse_message(&e, text),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Writes the scene as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| panic!("a scene always serialises: {e}"))
    }

    /// Checks every field: dimension, spacing, sizes, run length, parameters, h against the
    /// spacing, wall thickness, the probes (see [`validate_probes`]) and their interval, the
    /// estimated size against [`Limits`], and the self-contribution bound for the resolved
    /// mass. Nothing is allocated in proportion to
    /// the scene's size.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.dim != 2 && self.dim != 3 {
            return Err(field("dim", self.dim, "use 2 or 3"));
        }
        positive("spacing", self.spacing)?;
        positive("end_time", self.end_time)?;
        if self.frames == 0 {
            return Err(field("frames", self.frames, "use at least 1"));
        }
        for (name, value) in [
            ("limits.max_particles", self.limits.max_particles),
            ("limits.max_neighbours", self.limits.max_neighbours),
            ("limits.max_steps", self.limits.max_steps),
            ("limits.max_frames", self.limits.max_frames),
            ("limits.max_output_bytes", self.limits.max_output_bytes),
            (
                "limits.max_solve_iterations",
                self.limits.max_solve_iterations,
            ),
        ] {
            positive(name, value)?;
        }
        if let Some(interval) = self.probe_interval {
            positive("probe_interval", interval)?;
        }
        if let Some(relax) = &self.relax {
            relax
                .validate()
                .map_err(|(name, value, fix)| field(name, value, fix))?;
        }
        self.params.validate(self.dim)?;
        self.params.check_spacing(self.spacing, self.dim)?;
        self.validate_geometry()?;
        validate_probes(&self.probes, self.dim, self.wall_faces().as_ref())?;
        self.validate_domain()?;
        self.check_size()?;
        match self.dim {
            2 => self.check_mass::<glam::DVec2>(),
            _ => self.check_mass::<glam::DVec3>(),
        }
    }

    /// The relaxation phase the scene asks for (`[relax]`), resolved with its defaults, and
    /// for a dam break the gate: a reflecting box with restitution 0 whose face
    /// `x = fluid[0]` holds the block (its other faces lie outside the tank).
    pub fn relaxation(&self) -> Option<RelaxPhase> {
        let relaxation = self.relax.as_ref()?;
        let crossing = self.crossing_time();
        Some(RelaxPhase {
            time: relaxation.duration(crossing),
            rate: relaxation.rate(crossing),
            gate: self.gate(),
        })
    }

    /// The acoustic crossing time `H / c` of the fluid's height H (s).
    pub fn crossing_time(&self) -> f64 {
        self.geometry.fluid_height() / self.params.sound_speed
    }

    /// A dam break's gate, closed while it relaxes (`None` for other geometries).
    fn gate(&self) -> Option<ReflectingBox> {
        let Geometry::DamBreak(d) = &self.geometry else {
            return None;
        };
        let outside = 10.0 * self.params.h;
        let mut max = [0.0; 3];
        for (axis, m) in max.iter_mut().enumerate().take(self.dim) {
            *m = if axis == 0 {
                d.fluid[0]
            } else {
                d.tank[axis] + outside
            };
        }
        Some(ReflectingBox {
            min: [-outside; 3],
            max,
            restitution: 0.0,
        })
    }

    /// The tank's wall faces, where probes read wall sensors (`None` without walls).
    pub fn wall_faces(&self) -> Option<WallFaces> {
        self.geometry.tank().map(|size| WallFaces {
            size,
            spacing: self.spacing,
        })
    }

    /// A sampler of the scene's probes for a run with `params` (the scene's own, or its
    /// [`run_params`](Self::run_params)): probes on a wall face read the wall sensor.
    ///
    /// # Errors
    /// As [`ProbeSampler::with_walls`]; none for a scene that validated and the same `h`.
    pub fn probe_sampler<V: Vector>(&self, params: &Params) -> Result<ProbeSampler<V>, ProbeError> {
        match self.wall_faces() {
            Some(faces) => ProbeSampler::with_walls(&self.probes, params, &faces),
            None => ProbeSampler::new(&self.probes, params),
        }
    }

    /// The time between probe samples (s): `probe_interval`, or `end_time /`
    /// `DEFAULT_PROBE_SAMPLES`.
    pub fn probe_sampling_interval(&self) -> f64 {
        self.probe_interval
            .unwrap_or(self.end_time / DEFAULT_PROBE_SAMPLES)
    }

    /// What the scene will cost: particles, memory, neighbours and steps, from the geometry
    /// and parameters alone (valid ones: see [`Scene::validate`]).
    pub fn estimate(&self) -> SceneEstimate {
        let (fluid_particles, wall_particles) =
            self.geometry
                .particle_estimate(self.dim, self.spacing, self.wall_layers());
        let mut speed = self.geometry.initial_speed(self.dim);
        if self.params.solver.is_implicit() {
            // The step follows the flow speed: take the fall speed sqrt(2 g H) of the fluid.
            speed =
                speed.max((2.0 * self.params.gravity.abs() * self.geometry.fluid_height()).sqrt());
        }
        let initial_dt = self
            .params
            .initial_step(self.dim, speed, self.params.gravity.abs());
        let steps = (self.end_time / initial_dt).ceil();
        let relax_steps = self.relax.map_or(0.0, |relax| {
            (relax.duration(self.crossing_time()) / initial_dt).ceil()
        });
        SceneEstimate {
            fluid_particles,
            wall_particles,
            memory_bytes: (fluid_particles + wall_particles) * bytes_per_particle(self.dim) as f64,
            neighbours: lattice_neighbours(self.params.h / self.spacing, self.dim),
            initial_dt,
            steps,
            relax_steps,
            solve_iterations: self.solve_iterations(steps + relax_steps),
            output_bytes: self.output_bytes(steps, fluid_particles + wall_particles),
        }
    }

    /// Pressure-solve iterations over `steps` steps at every solve's cap.
    fn solve_iterations(&self, steps: f64) -> f64 {
        let solve = &self.params.pressure_solve;
        let per_step = match self.params.solver {
            PressureSolver::Wcsph => 0.0,
            PressureSolver::Iisph => f64::from(solve.max_iterations),
            PressureSolver::Dfsph => {
                f64::from(solve.max_iterations) + f64::from(solve.max_divergence_iterations)
            }
        };
        per_step * steps
    }

    /// Bytes of the frames (at most one per step) and the probe rows (at most one sample per
    /// step) of a run of `steps` steps with `particles` particles.
    fn output_bytes(&self, steps: f64, particles: f64) -> f64 {
        let frames = (self.frames as f64).min(steps) + 1.0;
        let samples = (self.end_time / self.probe_sampling_interval()).min(steps) + 1.0;
        let columns = (4 + 2 * self.dim) as f64;
        let row: f64 = self
            .probes
            .iter()
            .map(|p| p.name.len() as f64 + columns * CSV_NUMBER_BYTES)
            .sum();
        frames * particles * FRAME_BYTES_PER_PARTICLE + samples * row
    }

    /// The box the fluid may not leave: `[domain]`'s `min` and `max` if given, otherwise the
    /// tank's outer walls (its inner box widened by the wall layers) plus h on every side
    /// and the bottom, and above the tank's top the height `max_speed^2 / (2 g)` that a
    /// particle below the blow-up speed limit can rise to (a tank's height without gravity):
    /// a particle beyond the walls falls outside the tank for ever, while spray above it
    /// falls back in, so only the first leaves. None for a blob without `min` and `max`. Its
    /// `max_excluded_fraction` is the table's, default [`DEFAULT_MAX_EXCLUDED_FRACTION`].
    pub fn domain(&self) -> Option<Domain> {
        let table = self.domain.clone().unwrap_or_default();
        let fraction = table
            .max_excluded_fraction
            .unwrap_or(DEFAULT_MAX_EXCLUDED_FRACTION);
        let corner = |values: &[f64]| {
            let mut c = [0.0; 3];
            c[..values.len().min(3)].copy_from_slice(&values[..values.len().min(3)]);
            c
        };
        if let (Some(min), Some(max)) = (&table.min, &table.max) {
            return Some(Domain::new(corner(min), corner(max), fraction));
        }
        let tank = self.geometry.tank()?;
        let outside = self.wall_layers() as f64 * self.spacing + self.params.h;
        let g = self.params.gravity.abs();
        let rise = if g > 0.0 {
            self.run_params().speed_limit().powi(2) / (2.0 * g)
        } else {
            tank[1]
        };
        let mut min = [-outside; 3];
        let mut max = corner(&tank);
        for (axis, value) in max.iter_mut().enumerate().take(self.dim) {
            *value += if axis == 1 { rise } else { outside };
        }
        min[self.dim..].fill(0.0);
        if let Some(low) = &table.min {
            min = corner(low);
        }
        if let Some(high) = &table.max {
            max = corner(high);
        }
        Some(Domain::new(min, max, fraction))
    }

    /// `[domain]`: corners of D finite coordinates with min < max, a fraction in [0, 1], a
    /// blob's domain given whole, and the fluid's initial block inside the domain.
    fn validate_domain(&self) -> Result<(), SceneError> {
        let Some(table) = &self.domain else {
            return Ok(());
        };
        let problem = |text: String| Err(SceneError::Domain(text));
        for (name, corner) in [("min", &table.min), ("max", &table.max)] {
            if let Some(values) = corner
                && (values.len() != self.dim || !values.iter().all(|v| v.is_finite()))
            {
                return problem(format!(
                    "domain.{name} = {values:?}: give {} finite coordinates in metres",
                    self.dim
                ));
            }
        }
        if let Some(f) = table.max_excluded_fraction
            && !(0.0..=1.0).contains(&f)
        {
            return problem(format!(
                "domain.max_excluded_fraction = {f:?}: use a fraction from 0 to 1 (default {DEFAULT_MAX_EXCLUDED_FRACTION})"
            ));
        }
        let Some(domain) = self.domain() else {
            return problem(
                "a blob has no tank: give both domain.min and domain.max (or leave [domain] out)"
                    .into(),
            );
        };
        if let Some(axis) = (0..self.dim).find(|&a| domain.min[a] >= domain.max[a]) {
            return problem(format!(
                "min[{axis}] = {} is not below max[{axis}] = {}: make min the lower corner",
                domain.min[axis], domain.max[axis]
            ));
        }
        let (low, high) = self.fluid_box();
        if let Some(axis) =
            (0..self.dim).find(|&a| low[a] < domain.min[a] || high[a] > domain.max[a])
        {
            return problem(format!(
                "the fluid spans {} to {} m on axis {axis}, outside the domain's {} to {} m: \
                 enlarge the domain so that it holds the fluid",
                low[axis], high[axis], domain.min[axis], domain.max[axis]
            ));
        }
        Ok(())
    }

    /// The fluid's initial bounding box (m): the block from the origin, or the blob's
    /// bounding block about it.
    fn fluid_box(&self) -> ([f64; 3], [f64; 3]) {
        let size = self.geometry.fluid_size(self.dim);
        let mut low = [0.0; 3];
        let mut high = [0.0; 3];
        for axis in 0..self.dim {
            if matches!(self.geometry, Geometry::Blob(_)) {
                low[axis] = -size[axis] / 2.0;
                high[axis] = size[axis] / 2.0;
            } else {
                high[axis] = size[axis];
            }
        }
        (low, high)
    }

    /// The estimate against the limits.
    fn check_size(&self) -> Result<(), SceneError> {
        let (estimate, limits) = (self.estimate(), &self.limits);
        // A NaN estimate is above every limit.
        let above = |value: f64, limit: f64| value.is_nan() || value > limit;
        if above(estimate.particles(), limits.max_particles) {
            return Err(SceneError::TooManyParticles {
                estimate,
                limit: limits.max_particles,
            });
        }
        if above(estimate.neighbours, limits.max_neighbours) {
            return Err(SceneError::TooManyNeighbours {
                estimate,
                h: self.params.h,
                ratio: self.params.h / self.spacing,
                limit: limits.max_neighbours,
            });
        }
        if above(estimate.steps + estimate.relax_steps, limits.max_steps) {
            return Err(SceneError::TooManySteps {
                estimate,
                end_time: self.end_time,
                limit: limits.max_steps,
            });
        }
        if above(self.frames as f64, limits.max_frames) {
            return Err(SceneError::too_much(
                "frames (limits.max_frames)",
                self.frames as f64,
                limits.max_frames,
                "ask for fewer frames (frames or --frames), or raise limits.max_frames",
            ));
        }
        if above(estimate.output_bytes, limits.max_output_bytes) {
            return Err(SceneError::too_much(
                "bytes of frames and probe rows (limits.max_output_bytes)",
                estimate.output_bytes,
                limits.max_output_bytes,
                "write fewer frames, sample the probes less often (probe_interval) or list \
                 fewer, or raise limits.max_output_bytes",
            ));
        }
        if above(estimate.solve_iterations, limits.max_solve_iterations) {
            return Err(SceneError::too_much(
                "pressure-solve iterations at the caps (limits.max_solve_iterations)",
                estimate.solve_iterations,
                limits.max_solve_iterations,
                "lower pressure_solve.max_iterations (or max_divergence_iterations), shorten \
                 the run, or raise limits.max_solve_iterations",
            ));
        }
        Ok(())
    }

    /// The parameters a run of this scene uses: the scene's, with the blow-up limits that it
    /// leaves out set from its own speed scale `v_s = sqrt(2 g H) + v0` (H the fluid's
    /// height, v0 its largest initial speed): `max_speed = 6 v_s` (c for a scene with
    /// v_s = 0), and `max_density_error = max(0.5, 10 (v_s/c)^2)`, ten times the density variation
    /// `(v/c)^2` that a flow at v_s gives at sound speed c. A limit that overflows (a sound
    /// speed of 1e-300 m/s) is the largest f64, i.e. no limit. (Without a scene, [`Params`]
    /// falls back to 10 c and 0.5.)
    ///
    /// The speed limit is the stability study's (`sph-verify dynamics`, section
    /// dynamics-stability): healthy runs of the example dam break reach at most 3.85 v_s
    /// (spray after the far-wall impact, a/dx = 40; 3.5 v_s at a/dx = 80), while the runaway
    /// of the unclamped law passes 6 v_s within 0.03 to 0.05 s; the earlier `max(c, 10 v_s)`
    /// was 40 m/s = 10.1 v_s there (set by c) and missed the runaway at a/dx = 10.
    pub fn run_params(&self) -> Params {
        let c = self.params.sound_speed;
        let v_s = (2.0 * self.params.gravity.abs() * self.geometry.fluid_height()).sqrt()
            + self.geometry.initial_speed(self.dim);
        let representable = |limit: f64| Some(limit.min(f64::MAX));
        let speed = if v_s > 0.0 { 6.0 * v_s } else { c };
        let density_error = DEFAULT_MAX_DENSITY_ERROR.max(10.0 * (v_s / c).powi(2));
        Params {
            max_speed: self.params.max_speed.or(representable(speed)),
            max_density_error: self
                .params
                .max_density_error
                .or(representable(density_error)),
            ..self.params
        }
    }

    /// The resolved masses (fluid and walls) against the self-contribution bound, in `V`'s
    /// dimension.
    fn check_mass<V: Vector>(&self) -> Result<(), SceneError> {
        for (name, rule) in [("mass", self.mass), ("wall_mass", self.wall_rule())] {
            let mass = self.resolve::<V>(rule);
            if rule == Mass::Named(MassRule::Lattice) && !(mass.is_finite() && mass > 0.0) {
                return Err(field(
                    name,
                    "lattice",
                    "the lattice mass of these h, spacing and rho0 is not a positive finite \
                     number: check their magnitudes (SI units)",
                ));
            }
            self.params
                .check_self_contribution::<V>(mass)
                .map_err(SceneError::Mass)?;
        }
        Ok(())
    }

    fn wall_rule(&self) -> Mass {
        self.wall_mass.unwrap_or(self.mass)
    }

    fn resolve<V: Vector>(&self, rule: Mass) -> f64 {
        match rule {
            Mass::Value(m) => m,
            Mass::Named(MassRule::Lattice) => self.params.lattice_mass::<V>(self.spacing),
        }
    }

    fn validate_geometry(&self) -> Result<(), SceneError> {
        let sizes = |name: &str, values: &[f64], count: usize| -> Result<(), SceneError> {
            if values.len() != count {
                return Err(field(
                    &format!("geometry.{name}"),
                    format!("{values:?}"),
                    "give one size per dimension (x, y[, z]), in metres",
                ));
            }
            values
                .iter()
                .enumerate()
                .try_for_each(|(k, &v)| positive(&format!("geometry.{name}[{k}]"), v))
        };
        match &self.geometry {
            Geometry::Column(c) => {
                sizes("width", &c.width, self.dim - 1)?;
                positive("geometry.height", c.height)?;
                if let Some(t) = c.tank_height {
                    positive("geometry.tank_height", t)?;
                    if t < c.height {
                        return Err(field(
                            "geometry.tank_height",
                            t,
                            "make the tank at least as high as the column",
                        ));
                    }
                }
            }
            Geometry::DamBreak(d) => {
                sizes("fluid", &d.fluid, self.dim)?;
                sizes("tank", &d.tank, self.dim)?;
                if let Some(k) = d.fluid.iter().zip(&d.tank).position(|(f, t)| f > t) {
                    return Err(field(
                        &format!("geometry.fluid[{k}]"),
                        d.fluid[k],
                        "the fluid must fit inside the tank",
                    ));
                }
            }
            Geometry::Blob(b) => {
                positive("geometry.radius", b.radius)?;
                finite("geometry.spin", b.spin)?;
                finite("geometry.random_velocity", b.random_velocity)?;
            }
        }
        if let Some(layers) = self.geometry.wall_layers() {
            let needed = self.min_wall_layers();
            if layers < needed {
                return Err(SceneError::WallsTooThin {
                    layers,
                    thickness: layers as f64 * self.spacing,
                    h: self.params.h,
                    needed,
                });
            }
        }
        if self
            .geometry
            .fluid_counts(self.dim, self.spacing)
            .contains(&0.0)
        {
            return Err(SceneError::EmptyFluid {
                spacing: self.spacing,
            });
        }
        Ok(())
    }

    /// Wall layers covering one support radius: `ceil(h/dx)`.
    fn min_wall_layers(&self) -> usize {
        (self.params.h / self.spacing - 1e-9).ceil() as usize
    }

    /// The geometry's wall layers, or the minimum; none for the blob.
    fn wall_layers(&self) -> usize {
        match self.geometry {
            Geometry::Blob(_) => 0,
            _ => self
                .geometry
                .wall_layers()
                .unwrap_or_else(|| self.min_wall_layers()),
        }
    }

    /// The particle mass this scene resolves to in `V`'s dimension.
    pub fn mass_value<V: Vector>(&self) -> f64 {
        self.resolve::<V>(self.mass)
    }

    /// The wall particles' mass this scene resolves to in `V`'s dimension.
    pub fn wall_mass_value<V: Vector>(&self) -> f64 {
        self.resolve::<V>(self.wall_rule())
    }

    /// Builds the particles: fluid on a cell-centred lattice, walls on the same lattice
    /// continued outwards, everything with the scene's mass and at rest density. Validates
    /// the scene first, so that nothing is allocated for a scene above its [`Limits`].
    ///
    /// # Errors
    /// If the scene is invalid, or its dimension is not `V::DIM`.
    pub fn build<V: Vector>(&self) -> Result<Particles<V>, SceneError> {
        if self.dim != V::DIM {
            return Err(field(
                "dim",
                self.dim,
                "the scene's dimension does not match the simulation's",
            ));
        }
        self.validate()?;
        let (dx, rho0, mass) = (self.spacing, self.params.rho0, self.mass_value::<V>());
        // Validation bounded the counts by the particle limit, so they fit a usize.
        let counts: Vec<usize> = self
            .geometry
            .fluid_counts(self.dim, dx)
            .iter()
            .map(|&n| n as usize)
            .collect();
        let estimate = self.estimate();
        let mut particles = Particles::with_capacity(estimate.particles().ceil() as usize);
        if let Some(tank) = self.geometry.tank() {
            self.add_tank::<V>(&mut particles, &tank, self.wall_mass_value::<V>());
        }
        match &self.geometry {
            Geometry::Column(_) | Geometry::DamBreak(_) => {
                for x in block_points(V::ZERO, &counts, dx) {
                    particles.push(Kind::Fluid, x, V::ZERO, mass, rho0);
                }
            }
            Geometry::Blob(blob) => add_blob(&mut particles, blob, &counts, dx, mass, rho0),
        }
        if particles.fluid_count() == 0 {
            return Err(SceneError::EmptyFluid { spacing: dx });
        }
        self.set_initial_density(&mut particles);
        Ok(particles)
    }

    /// The hydrostatic initial state of a column or a dam break: the density of a
    /// continuity-density run, and the pressure `rho0 g (H - y)` an implicit solver starts
    /// its first solve from (its warm start; WCSPH computes its pressure from the density).
    fn set_initial_density<V: Vector>(&self, particles: &mut Particles<V>) {
        let hydrostatic = self.initial_density == InitialDensity::Hydrostatic
            && matches!(self.geometry, Geometry::Column(_) | Geometry::DamBreak(_));
        let continuity = self.params.density == DensityFormulation::Continuity;
        let implicit = self.params.solver.is_implicit();
        if !hydrostatic || !(continuity || implicit) {
            return;
        }
        let surface = self.geometry.fluid_height();
        for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
            let y = particles.position[i].component(1);
            if continuity {
                particles.density[i] = hydrostatic_density(&self.params, surface, y);
            } else {
                particles.pressure[i] = self.params.rho0 * self.params.gravity * (surface - y);
            }
        }
    }

    /// Wall particles around the tank [0, tank] (open at the top), `layers` thick, on the
    /// fluid's lattice.
    fn add_tank<V: Vector>(&self, particles: &mut Particles<V>, tank: &[f64], mass: f64) {
        let (dx, layers) = (self.spacing, self.wall_layers());
        let inner: Vec<usize> = tank
            .iter()
            .map(|&t| (t / dx + 1e-9).round() as usize)
            .collect();
        // The wall block spans the inner box plus `layers` on every side but the top.
        let counts: Vec<usize> = inner
            .iter()
            .enumerate()
            .map(|(axis, &n)| {
                if axis == 1 {
                    n + layers
                } else {
                    n + 2 * layers
                }
            })
            .collect();
        let origin = V::from_fn(|_| -(layers as f64) * dx);
        for x in block_points(origin, &counts, dx) {
            let inside = (0..V::DIM).all(|a| {
                let c = x.component(a);
                c > 0.0 && (a == 1 || c < inner[a] as f64 * dx)
            });
            if !inside {
                particles.push(Kind::Wall, x, V::ZERO, mass, self.params.rho0);
            }
        }
    }
}

/// The blob's particles: the lattice points of its bounding block within its radius, with
/// the rigid spin about z plus seeded random components.
fn add_blob<V: Vector>(
    particles: &mut Particles<V>,
    blob: &Blob,
    counts: &[usize],
    dx: f64,
    mass: f64,
    rho0: f64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(blob.seed);
    let corner = V::splat(-(counts[0] as f64) * dx / 2.0);
    for x in block_points(corner, counts, dx).filter(|x| x.length() <= blob.radius) {
        let swirl = V::from_fn(|a| match a {
            0 => -blob.spin * x.component(1),
            1 => blob.spin * x.component(0),
            _ => 0.0,
        });
        let noise = V::from_fn(|_| blob.random_velocity * rng.random_range(-1.0..1.0));
        particles.push(Kind::Fluid, x, swirl + noise, mass, rho0);
    }
}

/// toml's message for a scene that does not parse, made readable: a duplicate key is named
/// (toml says only "duplicate key" and shows the line), and every line is cut to
/// [`MESSAGE_LINE_LIMIT`] characters.
fn parse_message(error: &toml::de::Error, text: &str) -> String {
    let message = error.to_string();
    let message = match error.span().and_then(|span| text.get(span)) {
        Some(key) if error.message() == "duplicate key" => message.replacen(
            "duplicate key",
            &format!("duplicate key `{}`: give each key once", key.trim()),
            1,
        ),
        _ => message,
    };
    message
        .lines()
        .map(|line| {
            let length = line.chars().count();
            if length <= MESSAGE_LINE_LIMIT {
                line.to_owned()
            } else {
                let kept: String = line.chars().take(MESSAGE_LINE_LIMIT).collect();
                format!(
                    "{kept}... ({} more characters)",
                    length - MESSAGE_LINE_LIMIT
                )
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

impl From<ParamError> for SceneError {
    /// A parameter error, reported under `[params]` in one line (not also as its cause).
    fn from(error: ParamError) -> Self {
        SceneError::Param(error)
    }
}

fn field(name: &str, value: impl std::fmt::Debug, fix: &'static str) -> SceneError {
    SceneError::Field {
        field: name.to_owned(),
        value: format!("{value:?}"),
        fix,
    }
}

fn positive(name: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(field(name, value, "must be positive and finite"))
    }
}

fn finite(name: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(field(name, value, "must be a finite number"))
    }
}
