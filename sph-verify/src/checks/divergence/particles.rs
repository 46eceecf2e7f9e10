//! The particle sets of the divergence check: a lattice on the unit square (cube), perturbed
//! or not, with one of three boundary situations, its densities, volumes and regions.
//!
//! - Fluid particles sit at `((i + 1/2) dx, ..)`, `dx = 1/N`, displaced (perturbed layout)
//!   by independent uniform amounts in `[-eps dx, eps dx]` on each axis, from a fixed seed.
//! - [`Boundary::Periodic`]: nothing else; the grid wraps the unit box (minimum-image
//!   neighbours), positions are wrapped into it.
//! - [`Boundary::FreeSurface`]: nothing outside the box, so summation density is deficient
//!   within h of the edge.
//! - [`Boundary::Walls`]: the engine's wall particles, `ceil(h/dx)` lattice layers outside
//!   the box (unperturbed), of mass m and density rho0. A field is extended to them as the
//!   engine extends pressure with the [`WallTreatment`] (without the hydrostatic term, there
//!   being no gravity here), for each component of a vector field: Adami et al. (2012)'s
//!   Shepard average of the fluid values with the density kernel, `f_w = sum_f f_f W_wf /
//!   sum_f W_wf`, or its first-order (linear MLS) fit, `f_w = sum_f beta_wf f_f`.
//!
//! Regions are those of the unperturbed lattice site, so that the perturbation does not move
//! particles between them: the distance d of the site to the nearest face of the box;
//! interior `d > h`, boundary layer `d <= h`, first row `d < dx` (the outermost particles),
//! corner: within h of two faces or more. Periodic sets use the same regions, where they
//! show that the seams carry no error.

use crate::parallel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sph_core::boundary::WallFit;
use sph_core::kernels::Kernel;
use sph_core::lattice::block_points;
use sph_core::neighbours::NeighbourGrid;
use sph_core::periodic::PeriodicBox;
use sph_core::{Vector, WallTreatment};

/// The reference density rho0 (kg/m^3); every result is relative, so its value only sets
/// the units.
pub const RHO0: f64 = 1000.0;

/// What lies outside the unit box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Boundary {
    /// Periodic in every axis: no boundary, the reference case.
    Periodic,
    /// Nothing: a free surface, with the deficient summation density the notes mean.
    FreeSurface,
    /// The engine's wall particles, with the fields extrapolated to them by this treatment.
    Walls(WallTreatment),
}

impl Boundary {
    /// Every boundary, in report order.
    pub const ALL: [Boundary; 4] = [
        Boundary::Periodic,
        Boundary::FreeSurface,
        Boundary::Walls(WallTreatment::Adami),
        Boundary::Walls(WallTreatment::AdamiMls),
    ];

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Boundary::Periodic => "periodic",
            Boundary::FreeSurface => "free_surface",
            Boundary::Walls(WallTreatment::Adami) => "walls",
            Boundary::Walls(WallTreatment::AdamiMls) => "walls_adami_mls",
        }
    }
}

impl Serialize for Boundary {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

/// How the particles' densities are set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Density {
    /// `rho_i = sum_j m W_ij` with the set's density kernel, walls included (walls: rho0).
    #[serde(rename = "summation")]
    Summation,
    /// Every density rho0: the control where form A and pressure-sum are one operator.
    #[serde(rename = "rest")]
    Rest,
}

/// The regions errors are reported in (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Region {
    /// Sites farther than h from every face.
    #[serde(rename = "interior")]
    Interior,
    /// Sites within h of a face.
    #[serde(rename = "boundary_layer")]
    BoundaryLayer,
    /// The outermost row of sites (within dx of a face).
    #[serde(rename = "first_row")]
    FirstRow,
    /// Sites within h of two faces or more.
    #[serde(rename = "corner")]
    Corner,
}

impl Region {
    /// Every region, in report order.
    pub const ALL: [Region; 4] = [
        Region::Interior,
        Region::BoundaryLayer,
        Region::FirstRow,
        Region::Corner,
    ];

    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Region::Interior => "interior",
            Region::BoundaryLayer => "boundary_layer",
            Region::FirstRow => "first_row",
            Region::Corner => "corner",
        }
    }
}

/// Where a fluid particle's lattice site lies, in units of dx (exact: the site of index k
/// on an axis is `min(k, N - 1 - k) + 1/2` spacings from the nearest face).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Distance of the site to the nearest face of the unit box, over dx.
    pub edge_distance: f64,
    /// How many axes have a face within h of the site.
    pub faces_within_h: usize,
}

impl Site {
    /// The site of lattice index `index` (per axis) of `n` per side, for h = `h_over_dx` dx.
    fn new(index: &[usize], n: usize, h_over_dx: f64) -> Self {
        let distance = |k: usize| k.min(n - 1 - k) as f64 + 0.5;
        Self {
            edge_distance: index
                .iter()
                .map(|&k| distance(k))
                .fold(f64::INFINITY, f64::min),
            faces_within_h: index.iter().filter(|&&k| distance(k) <= h_over_dx).count(),
        }
    }

    /// Whether the site belongs to `region`, for h = `h_over_dx` dx.
    pub fn is_in(&self, region: Region, h_over_dx: f64) -> bool {
        match region {
            Region::Interior => self.edge_distance > h_over_dx,
            Region::BoundaryLayer => self.edge_distance <= h_over_dx,
            Region::FirstRow => self.edge_distance < 1.0,
            Region::Corner => self.faces_within_h >= 2,
        }
    }
}

/// One particle set: which lattice, how it is bounded and its densities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Particles per side of the unit box.
    pub n: usize,
    /// Support radius over spacing.
    pub h_over_dx: f64,
    /// Largest displacement per axis, in units of dx (0: the regular lattice).
    pub perturbation: f64,
    /// What lies outside the box.
    pub boundary: Boundary,
    /// Seed of the displacements.
    pub seed: u64,
}

impl Layout {
    /// The spacing 1/N (m).
    pub fn dx(&self) -> f64 {
        1.0 / self.n as f64
    }

    /// The support radius (m).
    pub fn h(&self) -> f64 {
        self.h_over_dx * self.dx()
    }

    /// "regular" or "perturbed".
    pub fn name(&self) -> &'static str {
        if self.perturbation == 0.0 {
            "regular"
        } else {
            "perturbed"
        }
    }
}

/// The particles of a [`Layout`] with their neighbour grid, densities and volumes.
#[derive(Debug, Clone)]
pub struct ParticleSet<V> {
    /// The layout it was built from.
    pub layout: Layout,
    /// Fluid particles first (`..fluid`), then wall particles.
    pub positions: Vec<V>,
    /// The number of fluid particles.
    pub fluid: usize,
    /// The lattice site of each fluid particle.
    pub sites: Vec<Site>,
    /// The mass of every particle, `rho0 dx^D` (kg).
    pub mass: f64,
    /// Density of every particle (kg/m^3).
    pub density: Vec<f64>,
    /// `m / rho` of every particle (m^D).
    pub volume: Vec<f64>,
    /// Neighbours within h (periodic for [`Boundary::Periodic`]).
    pub grid: NeighbourGrid<V>,
    /// The extrapolation weights of each wall particle (index `w - fluid`): its fluid
    /// neighbours f with `beta_wf`.
    wall_sources: Vec<Vec<(usize, f64)>>,
}

impl<V: Vector> ParticleSet<V> {
    /// The particles of `layout`, with densities by `density` and density kernel `kernel`.
    pub fn new<K: Kernel<V>>(layout: Layout, density: Density, kernel: &K) -> Self {
        let (dx, h, n) = (layout.dx(), layout.h(), layout.n);
        let mut rng = ChaCha8Rng::seed_from_u64(layout.seed);
        let eps = layout.perturbation * dx;
        let unit = PeriodicBox::new(V::ZERO, V::splat(1.0)).expect("the unit box is valid");
        let lattice: Vec<V> = block_points(V::ZERO, &vec![n; V::DIM], dx).collect();
        let sites = (0..lattice.len())
            .map(|flat| {
                let index: Vec<usize> = (0..V::DIM).map(|a| flat / n.pow(a as u32) % n).collect();
                Site::new(&index, n, layout.h_over_dx)
            })
            .collect();
        let mut positions: Vec<V> = lattice
            .iter()
            .map(|&x| {
                let shift = V::from_fn(|_| {
                    if eps > 0.0 {
                        rng.random_range(-eps..=eps)
                    } else {
                        0.0
                    }
                });
                x + shift
            })
            .collect();
        let mut grid = NeighbourGrid::new(h);
        match layout.boundary {
            Boundary::Periodic => {
                positions.iter_mut().for_each(|x| *x = unit.wrap(*x));
                grid = grid
                    .with_periodic_box(unit)
                    .expect("h <= 3/16 is below half the unit box");
            }
            Boundary::Walls(_) => positions.extend(wall_points::<V>(n, h, dx)),
            Boundary::FreeSurface => {}
        }
        grid.par_build(&positions);
        let fluid = lattice.len();
        let mass = RHO0 * dx.powi(V::DIM as i32);
        let mut set = Self {
            layout,
            positions,
            fluid,
            sites,
            mass,
            density: Vec::new(),
            volume: Vec::new(),
            grid,
            wall_sources: Vec::new(),
        };
        set.density = set.densities(density, kernel);
        set.volume = set.density.iter().map(|rho| mass / rho).collect();
        set.wall_sources =
            parallel::map(set.len() - fluid, |k| set.wall_weights(fluid + k, kernel));
        set
    }

    /// The number of particles, walls included.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True if there is no particle.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The fluid particles' indices whose site is in `region`.
    pub fn members(&self, region: Region) -> Vec<usize> {
        (0..self.fluid)
            .filter(|&i| self.sites[i].is_in(region, self.layout.h_over_dx))
            .collect()
    }

    /// A scalar field at every particle: its value at the fluid particles, the walls'
    /// extrapolation at the walls.
    pub fn scalar(&self, f: impl Fn(V) -> f64 + Sync) -> Vec<f64> {
        let fluid = parallel::map(self.fluid, |i| f(self.positions[i]));
        let walls = parallel::map(self.wall_sources.len(), |w| {
            self.wall_sources[w]
                .iter()
                .map(|&(j, w)| w * fluid[j])
                .sum::<f64>()
        });
        [fluid, walls].concat()
    }

    /// A vector field at every particle, extended to the walls component by component.
    pub fn vector(&self, u: impl Fn(V) -> V + Sync) -> Vec<V> {
        self.extend(&parallel::map(self.fluid, |i| u(self.positions[i])))
    }

    /// Vector values at the fluid particles, extended to the walls component by component.
    pub fn extend(&self, fluid: &[V]) -> Vec<V> {
        let walls = parallel::map(self.wall_sources.len(), |w| {
            self.wall_sources[w]
                .iter()
                .fold(V::ZERO, |sum, &(j, w)| sum + fluid[j] * w)
        });
        [fluid, &walls].concat()
    }

    /// The fluid particles alone, with their densities and volumes (a copy; itself where
    /// there are no walls).
    pub fn without_walls(&self) -> Self {
        if self.fluid == self.len() {
            return self.clone();
        }
        let positions = self.positions[..self.fluid].to_vec();
        let mut grid = NeighbourGrid::new(self.layout.h());
        grid.par_build(&positions);
        Self {
            layout: self.layout,
            positions,
            fluid: self.fluid,
            sites: self.sites.clone(),
            mass: self.mass,
            density: self.density[..self.fluid].to_vec(),
            volume: self.volume[..self.fluid].to_vec(),
            grid,
            wall_sources: Vec::new(),
        }
    }

    /// The fluid neighbours f of wall particle w with their weights `beta_wf` in the
    /// engine's extrapolation ([`WallFit`]).
    fn wall_weights<K: Kernel<V>>(&self, w: usize, kernel: &K) -> Vec<(usize, f64)> {
        let Boundary::Walls(treatment) = self.layout.boundary else {
            return Vec::new();
        };
        let mut sources = Vec::new();
        self.grid.for_each_neighbour(w, |j, r_wj, r2| {
            if j < self.fluid {
                sources.push((j, r_wj, kernel.w(r2.sqrt())));
            }
        });
        let mut fit = WallFit::new::<V>(self.layout.h());
        sources.iter().for_each(|&(_, r, w)| fit.add(r, w, 0.0));
        let weights = fit.weights(treatment);
        sources
            .iter()
            .map(|&(j, r, w)| (j, weights.beta(r, w)))
            .collect()
    }

    fn densities<K: Kernel<V>>(&self, density: Density, kernel: &K) -> Vec<f64> {
        match density {
            Density::Rest => vec![RHO0; self.len()],
            Density::Summation => parallel::map(self.len(), |i| {
                if i >= self.fluid {
                    return RHO0;
                }
                let mut rho = 0.0;
                self.grid
                    .for_each_neighbour(i, |_, _, r2| rho += self.mass * kernel.w(r2.sqrt()));
                rho
            }),
        }
    }
}

/// The wall lattice: `ceil(h/dx)` layers of sites around the unit box.
fn wall_points<V: Vector>(n: usize, h: f64, dx: f64) -> Vec<V> {
    let layers = (h / dx).ceil() as usize;
    let side = n + 2 * layers;
    let origin = V::splat(-(layers as f64) * dx);
    let inside = |x: V| (0..V::DIM).all(|a| (0.0..1.0).contains(&x.component(a)));
    block_points(origin, &vec![side; V::DIM], dx)
        .filter(|&x| !inside(x))
        .collect()
}
