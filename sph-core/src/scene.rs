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

use crate::lattice::block_points;
use crate::params::{ParamError, Params};
use crate::{Kind, Particles, Vector, lattice_mass};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sph_kernels::{KernelSet, KernelSetVisitor};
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
    /// [`lattice_mass`] with the density kernel.
    Lattice,
}

impl Default for Mass {
    fn default() -> Self {
        Mass::Named(MassRule::Lattice)
    }
}

/// Where the particles are. Sizes are in metres, one entry per dimension (x, y[, z]); y is up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Geometry {
    /// A column filling the tank's width to `height`, in a tank of walls up to `tank_height`.
    Column {
        /// Width (and depth in 3D) of the tank and the column: D - 1 entries.
        width: Vec<f64>,
        /// Height of the water column.
        height: f64,
        /// Height of the tank walls (default: 1.25 times the column).
        #[serde(default)]
        tank_height: Option<f64>,
        /// Wall layers (default: enough to cover one support radius).
        #[serde(default)]
        wall_layers: Option<usize>,
    },
    /// A block of fluid against the tank's x = 0 wall of a longer tank.
    DamBreak {
        /// The fluid block's size.
        fluid: Vec<f64>,
        /// The tank's inner size.
        tank: Vec<f64>,
        /// Wall layers (default: enough to cover one support radius).
        #[serde(default)]
        wall_layers: Option<usize>,
    },
    /// A disc (2D) or ball (3D) of fluid with no walls, centred at the origin, with a
    /// rigid spin about z and seeded random velocities: for conservation checks.
    Blob {
        /// Radius of the blob.
        radius: f64,
        /// Angular velocity about the z axis (rad/s).
        #[serde(default)]
        spin: f64,
        /// Amplitude of the random velocity components (m/s).
        #[serde(default)]
        random_velocity: f64,
        /// Seed of the random velocities.
        #[serde(default)]
        seed: u64,
    },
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
    /// Simulated time (s).
    pub end_time: f64,
    /// Output frames over the run (default 50).
    #[serde(default = "default_frames")]
    pub frames: usize,
    /// Where the fluid and walls are.
    pub geometry: Geometry,
    /// Physical and numerical parameters.
    pub params: Params,
}

fn default_frames() -> usize {
    50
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
        /// The parser's message, with line and field.
        message: String,
    },
    /// A parameter is invalid.
    #[error("invalid [params]: {0}")]
    Param(ParamError),
    /// The top-level mass is invalid (not positive, or its self contribution exceeds rho0).
    #[error("invalid mass: {0}")]
    Mass(ParamError),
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
}

impl Scene {
    /// Parses and validates a scene from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, SceneError> {
        Self::parse(text, Path::new("<string>"))
    }

    /// Reads, parses and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Writes the scene as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| panic!("a scene always serialises: {e}"))
    }

    /// Checks every field: dimension, spacing, sizes, run length, parameters, h against the
    /// spacing, wall thickness, and the self-contribution bound for the resolved mass.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.dim != 2 && self.dim != 3 {
            return Err(field("dim", self.dim, "use 2 or 3"));
        }
        positive("spacing", self.spacing)?;
        positive("end_time", self.end_time)?;
        self.params.validate(self.dim)?;
        self.params.check_spacing(self.spacing)?;
        self.validate_geometry()?;
        match self.dim {
            2 => self.check_mass::<glam::DVec2>(),
            _ => self.check_mass::<glam::DVec3>(),
        }
    }

    /// The resolved mass against the self-contribution bound, in `V`'s dimension.
    fn check_mass<V: Vector>(&self) -> Result<(), SceneError> {
        self.params
            .check_self_contribution::<V>(self.mass_value::<V>())
            .map_err(SceneError::Mass)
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
        let layers = match &self.geometry {
            Geometry::Column {
                width,
                height,
                tank_height,
                wall_layers,
            } => {
                sizes("width", width, self.dim - 1)?;
                positive("geometry.height", *height)?;
                if let Some(t) = tank_height {
                    positive("geometry.tank_height", *t)?;
                    if t < height {
                        return Err(field(
                            "geometry.tank_height",
                            t,
                            "make the tank at least as high as the column",
                        ));
                    }
                }
                *wall_layers
            }
            Geometry::DamBreak {
                fluid,
                tank,
                wall_layers,
            } => {
                sizes("fluid", fluid, self.dim)?;
                sizes("tank", tank, self.dim)?;
                if let Some(k) = fluid.iter().zip(tank).position(|(f, t)| f > t) {
                    return Err(field(
                        &format!("geometry.fluid[{k}]"),
                        fluid[k],
                        "the fluid must fit inside the tank",
                    ));
                }
                *wall_layers
            }
            Geometry::Blob {
                radius,
                spin,
                random_velocity,
                ..
            } => {
                positive("geometry.radius", *radius)?;
                finite("geometry.spin", *spin)?;
                finite("geometry.random_velocity", *random_velocity)?;
                None
            }
        };
        if let Some(layers) = layers {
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
        if self.fluid_counts().contains(&0) {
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

    /// The geometry's wall layers, or the minimum.
    fn wall_layers(&self) -> usize {
        match &self.geometry {
            Geometry::Column { wall_layers, .. } | Geometry::DamBreak { wall_layers, .. } => {
                wall_layers.unwrap_or_else(|| self.min_wall_layers())
            }
            Geometry::Blob { .. } => 0,
        }
    }

    /// The particle mass this scene resolves to in `V`'s dimension.
    pub fn mass_value<V: Vector>(&self) -> f64 {
        match self.mass {
            Mass::Value(m) => m,
            Mass::Named(MassRule::Lattice) => self.params.kernel_set.visit::<V, _>(
                self.params.h,
                LatticeMass {
                    rho0: self.params.rho0,
                    dx: self.spacing,
                },
            ),
        }
    }

    /// Fluid particle counts along each axis (the blob's bounding block).
    fn fluid_counts(&self) -> Vec<usize> {
        let count = |size: f64| (size / self.spacing + 1e-9).floor() as usize;
        match &self.geometry {
            Geometry::Column { width, height, .. } => {
                let mut counts: Vec<usize> = width.iter().map(|&w| count(w)).collect();
                counts.insert(1, count(*height));
                counts
            }
            Geometry::DamBreak { fluid, .. } => fluid.iter().map(|&f| count(f)).collect(),
            Geometry::Blob { radius, .. } => vec![count(2.0 * radius); self.dim],
        }
    }

    /// Builds the particles: fluid on a cell-centred lattice, walls on the same lattice
    /// continued outwards, everything with the scene's mass and at rest density.
    ///
    /// # Errors
    /// If the scene's dimension is not `V::DIM`.
    pub fn build<V: Vector>(&self) -> Result<Particles<V>, SceneError> {
        if self.dim != V::DIM {
            return Err(field(
                "dim",
                self.dim,
                "the scene's dimension does not match the simulation's",
            ));
        }
        let (dx, rho0, mass) = (self.spacing, self.params.rho0, self.mass_value::<V>());
        let counts = self.fluid_counts();
        let mut particles = Particles::new();
        match &self.geometry {
            Geometry::Column {
                width,
                height,
                tank_height,
                ..
            } => {
                let mut tank: Vec<f64> = width.clone();
                tank.insert(1, tank_height.unwrap_or(1.25 * height));
                self.add_tank::<V>(&mut particles, &tank, mass);
                for x in block_points(V::ZERO, &counts, dx) {
                    particles.push(Kind::Fluid, x, V::ZERO, mass, rho0);
                }
            }
            Geometry::DamBreak { tank, .. } => {
                self.add_tank::<V>(&mut particles, tank, mass);
                for x in block_points(V::ZERO, &counts, dx) {
                    particles.push(Kind::Fluid, x, V::ZERO, mass, rho0);
                }
            }
            Geometry::Blob {
                radius,
                spin,
                random_velocity,
                seed,
            } => {
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                let corner = V::splat(-(counts[0] as f64) * dx / 2.0);
                for x in block_points(corner, &counts, dx)
                    .into_iter()
                    .filter(|x| x.length() <= *radius)
                {
                    let swirl = V::from_fn(|a| match a {
                        0 => -spin * x.component(1),
                        1 => spin * x.component(0),
                        _ => 0.0,
                    });
                    let noise = V::from_fn(|_| random_velocity * rng.random_range(-1.0..1.0));
                    particles.push(Kind::Fluid, x, swirl + noise, mass, rho0);
                }
            }
        }
        if particles.fluid_count() == 0 {
            return Err(SceneError::EmptyFluid { spacing: dx });
        }
        Ok(particles)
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

impl From<ParamError> for SceneError {
    /// A parameter error, reported under [params] in one line (not also as its cause).
    fn from(error: ParamError) -> Self {
        SceneError::Param(error)
    }
}

struct LatticeMass {
    rho0: f64,
    dx: f64,
}

impl<V: Vector> KernelSetVisitor<V> for LatticeMass {
    type Output = f64;
    fn visit<S: KernelSet<V>>(self, set: S) -> f64 {
        lattice_mass(&set.density(), self.rho0, self.dx)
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
