//! Scene geometries: a column in a tank, a dam break, a free blob. Each kind is its own struct,
//! so that a scene file is read into the kind's own fields and an error names the field; the
//! particle counts are known (estimated, for the blob) before anything is allocated.

use serde::{Deserialize, Serialize};

/// Where the particles are. Sizes are in metres, one entry per dimension (x, y[, z]); y is up.
///
/// In a scene file the `[geometry]` table names its `kind` and that kind's fields:
///
/// ```
/// use sph_core::{Geometry, geometry::DamBreak};
/// let geometry: Geometry = toml::from_str(r#"
///     kind = "dam-break"
///     fluid = [0.4, 0.8]
///     tank = [1.6, 1.0]
/// "#).unwrap();
/// assert!(matches!(geometry, Geometry::DamBreak(DamBreak { wall_layers: None, .. })));
/// let error = toml::from_str::<Geometry>("kind = \"column\"\nwidth = [0.2]\nheight = \"tall\"")
///     .unwrap_err();
/// assert!(error.to_string().contains("geometry.height"), "{error}");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", try_from = "toml::Table")]
pub enum Geometry {
    /// A column filling the tank's width.
    Column(Column),
    /// A block of fluid against the x = 0 wall of a longer tank.
    DamBreak(DamBreak),
    /// A disc or ball of fluid with no walls.
    Blob(Blob),
}

/// A column filling the tank's width to `height`, in a tank of walls up to `tank_height`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    /// Width (and depth in 3D) of the tank and the column: D - 1 entries.
    pub width: Vec<f64>,
    /// Height of the water column.
    pub height: f64,
    /// Height of the tank walls (default: 1.25 times the column).
    #[serde(default)]
    pub tank_height: Option<f64>,
    /// Wall layers (default: enough to cover one support radius).
    #[serde(default)]
    pub wall_layers: Option<usize>,
}

/// A block of fluid against the tank's x = 0 wall of a longer tank.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreak {
    /// The fluid block's size.
    pub fluid: Vec<f64>,
    /// The tank's inner size.
    pub tank: Vec<f64>,
    /// Wall layers (default: enough to cover one support radius).
    #[serde(default)]
    pub wall_layers: Option<usize>,
}

/// A disc (2D) or ball (3D) of fluid with no walls, centred at the origin, with a rigid spin
/// about z and seeded random velocities: for conservation checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blob {
    /// Radius of the blob.
    pub radius: f64,
    /// Angular velocity about the z axis (rad/s).
    #[serde(default)]
    pub spin: f64,
    /// Amplitude of the random velocity components (m/s).
    #[serde(default)]
    pub random_velocity: f64,
    /// Seed of the random velocities.
    #[serde(default)]
    pub seed: u64,
}

/// The geometry kinds, as scene files name them.
const KINDS: &str = "\"column\", \"dam-break\" or \"blob\"";

impl TryFrom<toml::Table> for Geometry {
    type Error = String;

    /// Reads the table's `kind`, then the rest into that kind's struct. (An internally tagged
    /// enum would buffer the fields and lose their names from serde's errors.)
    fn try_from(mut table: toml::Table) -> Result<Self, String> {
        let kind = match table.remove("kind") {
            Some(toml::Value::String(kind)) => kind,
            Some(other) => {
                return Err(format!(
                    "geometry.kind = {other}: use {KINDS} (a quoted string)"
                ));
            }
            None => return Err(format!("geometry needs a kind: {KINDS}")),
        };
        let fields = toml::Value::Table(table);
        match kind.as_str() {
            "column" => fields.try_into().map(Geometry::Column),
            "dam-break" => fields.try_into().map(Geometry::DamBreak),
            "blob" => fields.try_into().map(Geometry::Blob),
            _ => {
                return Err(format!(
                    "geometry.kind = {kind:?} is not a kind: use {KINDS}"
                ));
            }
        }
        .map_err(name_the_field)
    }
}

/// toml's message for a field of a sub-table, `"<what>\nin `<key>`\n"`, as
/// `"geometry.<key>: <what>"`; other messages (an unknown or missing field, which name it
/// themselves) prefixed with `"geometry: "`.
fn name_the_field(error: toml::de::Error) -> String {
    let message = error.to_string();
    let message = message.trim_end();
    match message.rsplit_once("\nin `") {
        Some((what, key)) => format!("geometry.{}: {what}", key.trim_end_matches('`')),
        None => format!("geometry: {message}"),
    }
}

impl Geometry {
    /// The tank's inner size (the column's tank: its width and `tank_height`), or `None` for
    /// the blob, which has no walls.
    pub fn tank(&self) -> Option<Vec<f64>> {
        match self {
            Geometry::Column(c) => {
                let mut tank = c.width.clone();
                tank.insert(1, c.tank_height.unwrap_or(1.25 * c.height));
                Some(tank)
            }
            Geometry::DamBreak(d) => Some(d.tank.clone()),
            Geometry::Blob(_) => None,
        }
    }

    /// The wall layers the scene asks for, if it says.
    pub fn wall_layers(&self) -> Option<usize> {
        match self {
            Geometry::Column(c) => c.wall_layers,
            Geometry::DamBreak(d) => d.wall_layers,
            Geometry::Blob(_) => None,
        }
    }

    /// The fluid's height H (m): the column's, the block's, the blob's diameter.
    pub fn fluid_height(&self) -> f64 {
        match self {
            Geometry::Column(c) => c.height,
            Geometry::DamBreak(d) => d.fluid.get(1).copied().unwrap_or(0.0),
            Geometry::Blob(b) => 2.0 * b.radius,
        }
    }

    /// The largest initial speed (m/s): the blob's spin at its rim plus its random
    /// components (`sqrt(D)` of them at full amplitude); zero for the others, which start at
    /// rest.
    pub fn initial_speed(&self, dim: usize) -> f64 {
        match self {
            Geometry::Blob(b) => {
                b.spin.abs() * b.radius + b.random_velocity.abs() * (dim as f64).sqrt()
            }
            Geometry::Column(_) | Geometry::DamBreak(_) => 0.0,
        }
    }

    /// The fluid's size along each axis (m) as the scene asks for it: the column's width
    /// with its height, the dam break's block, the blob's diameter.
    pub fn fluid_size(&self, dim: usize) -> Vec<f64> {
        match self {
            Geometry::Column(c) => {
                let mut size = c.width.clone();
                size.insert(1.min(size.len()), c.height);
                size
            }
            Geometry::DamBreak(d) => d.fluid.clone(),
            Geometry::Blob(b) => vec![2.0 * b.radius; dim],
        }
    }

    /// Fluid particle counts along each axis at spacing `dx` in `dim` dimensions (the blob's
    /// bounding block), as floats so that a huge geometry gives a large number, not an
    /// overflow.
    pub fn fluid_counts(&self, dim: usize, dx: f64) -> Vec<f64> {
        let count = |size: f64| (size / dx + 1e-9).floor();
        match self {
            Geometry::Column(c) => {
                let mut counts: Vec<f64> = c.width.iter().map(|&w| count(w)).collect();
                counts.insert(1.min(counts.len()), count(c.height));
                counts
            }
            Geometry::DamBreak(d) => d.fluid.iter().map(|&f| count(f)).collect(),
            Geometry::Blob(b) => vec![count(2.0 * b.radius); dim],
        }
    }

    /// About how many fluid and wall particles the geometry has at spacing `dx` with `layers`
    /// wall layers, computed in floating point before anything is allocated: the blob is its
    /// bounding block times the ball's share of it (pi/4 in 2D, pi/6 in 3D); the walls are
    /// the tank's outer block (open at the top) less its inside.
    pub fn particle_estimate(&self, dim: usize, dx: f64, layers: usize) -> (f64, f64) {
        use std::f64::consts::PI;
        let block: f64 = self.fluid_counts(dim, dx).iter().product();
        let fluid = match self {
            Geometry::Blob(_) if dim == 2 => block * PI / 4.0,
            Geometry::Blob(_) => block * PI / 6.0,
            Geometry::Column(_) | Geometry::DamBreak(_) => block,
        };
        let wall = self.tank().map_or(0.0, |tank| {
            let layers = layers as f64;
            let inner: Vec<f64> = tank.iter().map(|&t| (t / dx + 1e-9).round()).collect();
            let outer: f64 = inner
                .iter()
                .enumerate()
                .map(|(axis, &n)| n + if axis == 1 { layers } else { 2.0 * layers })
                .product();
            outer - inner.iter().product::<f64>()
        });
        (fluid, wall)
    }
}
