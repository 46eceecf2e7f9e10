//! Probes: the pressure and velocity of the fluid at fixed points, interpolated from the
//! particles, as a pressure sensor on a tank wall measures them.
//!
//! At a point x the probe reports the Shepard-normalised SPH interpolant over the fluid
//! particles, with the density kernel W of the run's kernel set and V_j = m_j / rho_j:
//!
//! `f(x) = sum_j V_j f_j W(x - x_j) / sum_j V_j W(x - x_j)`, f = p or v,
//!
//! and the kernel sum `S(x) = sum_j V_j W(x - x_j)` itself, which says how much of the
//! support is filled with fluid: about 1 inside the fluid, about 1/2 on a flat wall face or
//! free surface, about 1/4 in a wall-floor corner, 0 in air.
//!
//! **Why fluid only.** Wall particles carry a pressure that is a boundary device (mirrored or
//! extrapolated from the fluid, Adami et al. 2012) and a velocity of zero; counting them would
//! blend that device into the measurement. DualSPHysics' MeasureTool is run the same way in
//! its dam-break example (`-onlytype:-all,+fluid`, DualSPHysics/DualSPHysics,
//! `examples/main/01_DamBreak/CaseDambreak_linux64_CPU.sh`).
//!
//! **Why Shepard.** Where the support is cut by a wall or the free surface, the plain
//! interpolant `sum_j V_j f_j W` falls with S, to about half the fluid's value on a wall face;
//! dividing by S (Shepard 1968, "A two-dimensional interpolation function for
//! irregularly-spaced data", Proc. 23rd ACM National Conference) reproduces a constant field
//! exactly wherever there is fluid. MeasureTool's kernel correction is this division. The
//! result is a weighted mean of particle values with weights V_j W >= 0 (every kernel here is
//! non-negative), so it lies between their extremes however small S is; what remains is the
//! bias of a mean over a lopsided support: within h of a free surface the probe reads the
//! pressure of the fluid below it, at most `|grad p| h` too high.
//!
//! **Dry probes.** Below [`DRY_KERNEL_SUM`] a probe is dry: it reports pressure 0 (the gauge
//! pressure a sensor in air reads) and velocity 0, and [`ProbeSample::is_wet`] is false.
//!
//! Sampling uses the current positions with the pressures and densities of the last force
//! evaluation, as the frames do (with symplectic Euler those are from the start of the step,
//! one dt behind the positions).
//!
//! ```
//! use sph_core::{Kind, Params, Particles, glam::DVec2, lattice::block_points};
//! use sph_core::probes::{Probe, ProbeSampler};
//! let params = Params { h: 0.02, ..Params::default() };
//! // A block of fluid at a uniform 500 Pa, 0 < x < 0.2, 0 < y < 0.2 (no walls).
//! let mut particles = Particles::<DVec2>::new();
//! for x in block_points(DVec2::ZERO, &[20, 20], 0.01) {
//!     particles.push(Kind::Fluid, x, DVec2::new(0.1, 0.0), 1e-4 * params.rho0, params.rho0);
//! }
//! particles.pressure.fill(500.0);
//! let probes = [
//!     Probe::new("face", [0.2, 0.1]),   // on the block's right face
//!     Probe::new("inside", [0.1, 0.1]),
//!     Probe::new("air", [0.3, 0.1]),    // more than h from the fluid
//! ];
//! let mut sampler = ProbeSampler::new(&probes, &params)?;
//! let [face, inside, air] = sampler.sample(&particles) else { unreachable!() };
//! // Shepard reproduces the constant on the face, where only half the support is fluid.
//! assert!((face.pressure - 500.0).abs() < 1e-9 && (face.velocity.x - 0.1).abs() < 1e-12);
//! assert!((0.4..0.6).contains(&face.kernel_sum), "{}", face.kernel_sum);
//! assert!(inside.kernel_sum > 0.9 && inside.is_wet());
//! assert_eq!((air.pressure, air.kernel_sum, air.is_wet()), (0.0, 0.0, false));
//! # Ok::<(), sph_core::probes::ProbeError>(())
//! ```

use crate::neighbours::{GridError, NeighbourGrid};
use crate::{Kind, Params, Particles, Vector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_kernels::{Kernel, KernelSet, KernelSetName, KernelSetVisitor};

/// The kernel sum `sum_j V_j W(x - x_j)` below which a probe is dry.
///
/// A single fluid particle at the probe gives `V W(0)`, 0.32 (poly6) to 0.56 (Wendland C2) at
/// h = 2 dx in 2D and 0.20 to 0.42 in 3D; a wet probe on a flat wall face gives about 0.5 and
/// in a wall-floor corner about 0.25. At 0.1 all of these count as wet, and a probe that only
/// the rim of one particle's support reaches counts as dry.
pub const DRY_KERNEL_SUM: f64 = 0.1;

/// A named point where a run samples the fluid: a `[[probes]]` table of a scene file.
///
/// ```
/// let probe: sph_core::probes::Probe =
///     toml::from_str("name = \"wall-0.05\"\nposition = [1.6, 0.05]").unwrap();
/// assert_eq!(probe, sph_core::probes::Probe::new("wall-0.05", [1.6, 0.05]));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Labels the probe's rows in the output; non-empty and unique within a scene.
    pub name: String,
    /// Where (m): one coordinate per dimension, x, y[, z].
    pub position: Vec<f64>,
}

impl Probe {
    /// A probe named `name` at `position` (m).
    pub fn new(name: impl Into<String>, position: impl Into<Vec<f64>>) -> Self {
        Self {
            name: name.into(),
            position: position.into(),
        }
    }
}

/// The most probes a scene may list: a run samples each of them every probe interval, and
/// writes a row for each (DualSPHysics' examples use tens to hundreds of gauges).
pub const MAX_PROBES: usize = 10_000;

/// The longest probe name (bytes): it is written on every row of the probes' file.
pub const MAX_PROBE_NAME_BYTES: usize = 100;

/// A list of probes that cannot be sampled: names the probe and says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbeError {
    /// A probe has no name.
    #[error("probes[{index}] has an empty name: give every probe a name (it labels its rows)")]
    EmptyName {
        /// Its place in the list.
        index: usize,
    },
    /// More probes than [`MAX_PROBES`].
    #[error("{count} probes: at most {MAX_PROBES} may be listed (sample fewer points)")]
    TooMany {
        /// How many the scene lists.
        count: usize,
    },
    /// A name longer than [`MAX_PROBE_NAME_BYTES`].
    #[error(
        "probes[{index}] has a name of {length} bytes, {:?}...: use at most {MAX_PROBE_NAME_BYTES} (it is written on every row)",
        start
    )]
    LongName {
        /// Its place in the list.
        index: usize,
        /// The name's length in bytes.
        length: usize,
        /// Its first characters.
        start: String,
    },
    /// Two probes share a name.
    #[error("probes[{index}] is named {name:?} like probes[{first}]: give each probe its own name")]
    DuplicateName {
        /// The later probe's place in the list.
        index: usize,
        /// The earlier one's.
        first: usize,
        /// The shared name.
        name: String,
    },
    /// A position with the wrong number of coordinates.
    #[error(
        "probe {name:?} has position {position:?}: give {dim} coordinates (x, y{}) in metres",
        if *dim == 3 { ", z" } else { "" }
    )]
    Dimension {
        /// The probe.
        name: String,
        /// Its position.
        position: Vec<f64>,
        /// The scene's dimension.
        dim: usize,
    },
    /// A coordinate that is NaN or infinite.
    #[error(
        "probe {name:?} has position {position:?}: every coordinate must be a finite number of metres"
    )]
    NotFinite {
        /// The probe.
        name: String,
        /// Its position.
        position: Vec<f64>,
    },
    /// A position outside the tank.
    #[error(
        "probe {name:?} has {axis} = {value} m, outside the tank's {low} to {high} m: move it inside (the inner faces of the walls count as inside)"
    )]
    OutsideTank {
        /// The probe.
        name: String,
        /// The axis, `x`, `y` or `z`.
        axis: &'static str,
        /// The coordinate (m).
        value: f64,
        /// The tank's inner lower face on that axis (m).
        low: f64,
        /// Its inner upper face (m).
        high: f64,
    },
    /// The support radius cannot make a neighbour grid.
    #[error(transparent)]
    Support(#[from] GridError),
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Checks `probes` for a run in `dim` dimensions: at most [`MAX_PROBES`], non-empty unique
/// names of at most [`MAX_PROBE_NAME_BYTES`], `dim` finite coordinates each, and, if there is
/// a tank of inner size `tank` (its inner faces at 0 and `tank[a]` on each axis), every probe
/// inside it or on a face. The first problem in list order is the error. Linear in the
/// number of probes (names are looked up in a hash map).
pub fn validate_probes(
    probes: &[Probe],
    dim: usize,
    tank: Option<&[f64]>,
) -> Result<(), ProbeError> {
    if probes.len() > MAX_PROBES {
        return Err(ProbeError::TooMany {
            count: probes.len(),
        });
    }
    let mut seen = std::collections::HashMap::with_capacity(probes.len());
    for (index, probe) in probes.iter().enumerate() {
        let name = || probe.name.clone();
        if probe.name.is_empty() {
            return Err(ProbeError::EmptyName { index });
        }
        if probe.name.len() > MAX_PROBE_NAME_BYTES {
            let start = probe.name.chars().take(20).collect();
            let length = probe.name.len();
            return Err(ProbeError::LongName {
                index,
                length,
                start,
            });
        }
        if let Some(&first) = seen.get(probe.name.as_str()) {
            let name = name();
            return Err(ProbeError::DuplicateName { index, first, name });
        }
        seen.insert(probe.name.as_str(), index);
        let position = || probe.position.clone();
        if probe.position.len() != dim {
            let (name, position) = (name(), position());
            return Err(ProbeError::Dimension {
                name,
                position,
                dim,
            });
        }
        if !probe.position.iter().all(|c| c.is_finite()) {
            let (name, position) = (name(), position());
            return Err(ProbeError::NotFinite { name, position });
        }
        for (axis, (&value, &high)) in probe.position.iter().zip(tank.unwrap_or(&[])).enumerate() {
            if !(0.0..=high).contains(&value) {
                return Err(ProbeError::OutsideTank {
                    name: name(),
                    axis: AXES[axis],
                    value,
                    low: 0.0,
                    high,
                });
            }
        }
    }
    Ok(())
}

/// What a probe measured at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeSample<V> {
    /// Shepard-interpolated fluid pressure (Pa in 3D, N/m in 2D); 0 if dry.
    pub pressure: f64,
    /// Shepard-interpolated fluid velocity (m/s); zero if dry.
    pub velocity: V,
    /// `sum_j V_j W(x - x_j)` over the fluid particles: how much of the support is fluid
    /// (also when dry).
    pub kernel_sum: f64,
}

impl<V: Vector> ProbeSample<V> {
    /// The sample of a probe no fluid reaches.
    const DRY: Self = Self {
        pressure: 0.0,
        velocity: V::ZERO,
        kernel_sum: 0.0,
    };

    /// Whether the probe is in the fluid: kernel sum at least [`DRY_KERNEL_SUM`].
    pub fn is_wet(&self) -> bool {
        self.kernel_sum >= DRY_KERNEL_SUM
    }
}

/// Samples a fixed list of probes from particle states (see the [module documentation](self)).
///
/// It owns a neighbour grid, rebuilt from the particles at every sample (the particles may
/// have been re-sorted since), and its sample buffer: after the first sample, sampling does
/// not allocate. The probes are sampled in parallel, each summing its own neighbours in the
/// grid's fixed order, so samples are bit-identical for any number of threads.
#[derive(Debug, Clone)]
pub struct ProbeSampler<V> {
    probes: Vec<Probe>,
    points: Vec<V>,
    kernel_set: KernelSetName,
    grid: NeighbourGrid<V>,
    samples: Vec<ProbeSample<V>>,
}

impl<V: Vector> ProbeSampler<V> {
    /// A sampler of `probes` with the support radius and the density kernel of `params`.
    ///
    /// # Errors
    /// The first probe that [`validate_probes`] rejects in `V::DIM` dimensions (no tank is
    /// known here: a scene checks that), or [`ProbeError::Support`] for an invalid `params.h`.
    pub fn new(probes: &[Probe], params: &Params) -> Result<Self, ProbeError> {
        validate_probes(probes, V::DIM, None)?;
        Ok(Self {
            probes: probes.to_vec(),
            points: probes
                .iter()
                .map(|probe| V::from_fn(|axis| probe.position[axis]))
                .collect(),
            kernel_set: params.kernel_set,
            grid: NeighbourGrid::try_new(params.h)?,
            samples: vec![ProbeSample::DRY; probes.len()],
        })
    }

    /// The probes, in the order of the samples.
    pub fn probes(&self) -> &[Probe] {
        &self.probes
    }

    /// The probes' positions, in the order of the samples.
    pub fn points(&self) -> &[V] {
        &self.points
    }

    /// Samples every probe from `particles` (their current positions, pressures, densities and
    /// velocities); the result is in probe order and stays until the next call.
    pub fn sample(&mut self, particles: &Particles<V>) -> &[ProbeSample<V>] {
        self.grid.par_build(&particles.position);
        let interpolation = Interpolation {
            grid: &self.grid,
            particles,
            points: &self.points,
            samples: &mut self.samples,
        };
        self.kernel_set.visit::<V, _>(self.grid.h(), interpolation);
        &self.samples
    }
}

/// One sampling pass with the density kernel of one kernel set.
struct Interpolation<'a, V> {
    grid: &'a NeighbourGrid<V>,
    particles: &'a Particles<V>,
    points: &'a [V],
    samples: &'a mut [ProbeSample<V>],
}

impl<V: Vector> KernelSetVisitor<V> for Interpolation<'_, V> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        let kernel = set.density();
        let (grid, particles) = (self.grid, self.particles);
        self.samples
            .par_iter_mut()
            .zip(self.points)
            .for_each(|(sample, &x)| *sample = shepard(grid, particles, &kernel, x));
    }
}

/// The Shepard interpolant of pressure and velocity at `x` over the fluid particles.
fn shepard<V: Vector, K: Kernel<V>>(
    grid: &NeighbourGrid<V>,
    particles: &Particles<V>,
    kernel: &K,
    x: V,
) -> ProbeSample<V> {
    let (mut kernel_sum, mut pressure, mut velocity) = (0.0, 0.0, V::ZERO);
    grid.for_each_neighbour_of_point(x, |j, _, r2| {
        if particles.kind[j] == Kind::Fluid {
            let weight = particles.mass[j] / particles.density[j] * kernel.w(r2.sqrt());
            kernel_sum += weight;
            pressure += weight * particles.pressure[j];
            velocity += particles.velocity[j] * weight;
        }
    });
    if kernel_sum < DRY_KERNEL_SUM {
        return ProbeSample {
            kernel_sum,
            ..ProbeSample::DRY
        };
    }
    ProbeSample {
        pressure: pressure / kernel_sum,
        velocity: velocity / kernel_sum,
        kernel_sum,
    }
}
