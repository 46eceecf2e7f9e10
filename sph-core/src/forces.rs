//! The force passes of a step, each in gather form (particle i sums over its own neighbours
//! and writes only its own entries): density with the equation of state, wall pressure,
//! accelerations. Public so that checks can evaluate forces for imposed fields.
//!
//! Every pass reads the step's [`PairLists`], found once from the grid, so a pass visits
//! true neighbours only (no distance test against candidates) and the wall pass visits only
//! walls with fluid neighbours. The acceleration pass first computes each particle's
//! pressure factor and `1/rho` ([`PairPressure`]), so that a pair costs no division for
//! the pressure term, and it is compiled once per kernel set, pressure form and viscosity
//! kind ([`PairViscosity`]), with no branch on them in the pair loop.
//!
//! ```
//! use sph_core::passes::ForcePasses;
//! use sph_core::kernels::{Kernel, Poly6};
//! use sph_core::neighbours::NeighbourGrid;
//! use sph_core::{Kind, Particles, glam::DVec2};
//!
//! let mut particles = Particles::new();
//! for k in 0..25 {
//!     let x = DVec2::new((k % 5) as f64, (k / 5) as f64) * 0.01;
//!     particles.push(Kind::Fluid, x, DVec2::ZERO, 0.1, 1000.0);
//! }
//! let h = 0.02;
//! let mut grid = NeighbourGrid::new(h);
//! grid.build(&particles.position);
//! let mut passes = ForcePasses::default();
//! passes.find_neighbours(&grid, &particles);
//! passes.density(&Poly6::new(h), &mut particles);
//! // The middle particle: its own term and 8 neighbours at dx and sqrt(2) dx.
//! let w = Poly6::<DVec2>::new(h);
//! let expected = 0.1 * (w.w(0.0) + 4.0 * w.w(0.01) + 4.0 * w.w(0.01 * 2f64.sqrt()));
//! assert!((particles.density[12] - expected).abs() < 1e-12 * expected);
//! ```

use crate::boundary::{WallFit, WallSums, wall_value};
use crate::neighbour_list::{NeighbourList, PairLists, par_each};
use crate::neighbours::NeighbourGrid;
use crate::params::{DensityFormulation, Params, WallTreatment};
use crate::pressure::{
    DensityWeightedPair, MeanPressurePair, NoPressurePair, NonConservativePair, PairPressure,
    PressureSumPair,
};
use crate::viscosity::{
    ArtificialViscosity, MullerViscosity, NoViscosity, PairViscosity, ViscousPair,
};
use crate::{Kind, Particles, PressureForm, Vector, Viscosity};
use rayon::prelude::*;
use sph_kernels::{Kernel, KernelSet, KernelSetVisitor};

/// The force computation for one kernel set (monomorphised per set).
pub(crate) struct Forces<'a, V> {
    pub(crate) passes: &'a mut ForcePasses<V>,
    pub(crate) particles: &'a mut Particles<V>,
    pub(crate) params: &'a Params,
}

impl<V: Vector> KernelSetVisitor<V> for Forces<'_, V> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        let Forces {
            passes,
            particles,
            params,
        } = self;
        if params.density == DensityFormulation::Summation {
            passes.density_and_pressure(&set.density(), particles, params);
        } else {
            pressure_pass(particles, params);
        }
        passes.wall_pressure(&set.density(), particles, params);
        passes.accelerations(&set, particles, params);
    }
}

/// The gravity vector, `-g` along y.
pub fn gravity<V: Vector>(params: &Params) -> V {
    V::from_fn(|axis| if axis == 1 { -params.gravity } else { 0.0 })
}

/// The equation of state on fluid particles.
pub fn pressure_pass<V: Vector>(particles: &mut Particles<V>, params: &Params) {
    let Particles {
        density,
        pressure,
        kind,
        ..
    } = particles;
    let (eos, rho0, c) = (params.eos, params.rho0, params.sound_speed);
    pressure
        .par_iter_mut()
        .zip(density.par_iter())
        .zip(kind.par_iter())
        .for_each(|((p, &rho), &k)| {
            if k == Kind::Fluid {
                *p = eos.pressure(rho, rho0, c);
            }
        });
}

/// The force passes and their scratch: the step's neighbour lists, each particle's pressure
/// factor and `1/rho`, and the extrapolated wall states. Reaches its size on the first step;
/// later steps allocate nothing.
#[derive(Debug, Clone, Default)]
pub struct ForcePasses<V> {
    lists: PairLists<V>,
    /// `[F_i, 1/rho_i]` of every particle, for the acceleration pass.
    factors: Vec<[f64; 2]>,
    /// `(p_w, rho_w)` of each wall slot.
    wall_states: Vec<(f64, f64)>,
}

impl<V: Vector> ForcePasses<V> {
    /// Lists the neighbours of the grid's last build, which must be of `particles`'
    /// positions.
    pub fn find_neighbours(&mut self, grid: &NeighbourGrid<V>, particles: &Particles<V>) {
        self.lists.build(grid, &particles.kind);
    }

    /// The neighbour lists of the last [`find_neighbours`](Self::find_neighbours).
    pub fn lists(&self) -> &PairLists<V> {
        &self.lists
    }

    /// `rho_i = m_i W(0) + sum_j m_j W(r_ij)` over the neighbours of every fluid particle.
    pub fn density<K: Kernel<V>>(&self, k: &K, particles: &mut Particles<V>) {
        let Particles {
            mass,
            density,
            kind,
            ..
        } = particles;
        let list = &self.lists.fluid;
        list.par_gather(density, |i, rho| {
            if kind[i] == Kind::Fluid {
                *rho = density_sum(list, k, mass, i);
            }
        });
    }

    /// [`density`](Self::density) and, in the same pass, the equation of state.
    pub fn density_and_pressure<K: Kernel<V>>(
        &self,
        k: &K,
        particles: &mut Particles<V>,
        params: &Params,
    ) {
        let Particles {
            mass,
            density,
            pressure,
            kind,
            ..
        } = particles;
        let (eos, rho0, c) = (params.eos, params.rho0, params.sound_speed);
        let list = &self.lists.fluid;
        list.par_gather2(density, pressure, |i, rho, p| {
            if kind[i] == Kind::Fluid {
                *rho = density_sum(list, k, mass, i);
                *p = eos.pressure(*rho, rho0, c);
            }
        });
    }

    /// Wall pressure by Adami's extrapolation from the fluid neighbours of each wall that has
    /// any (see [`WallSums`]; to first order with [`WallTreatment::AdamiMls`]), and the matching wall density `rho(p_w)`; a wall with no fluid
    /// neighbour gets p = 0.
    pub fn wall_pressure<K: Kernel<V>>(
        &mut self,
        k: &K,
        particles: &mut Particles<V>,
        params: &Params,
    ) {
        let g = gravity::<V>(params);
        let (eos, rho0, c) = (params.eos, params.rho0, params.sound_speed);
        let state = |p_w: f64| {
            let p_w = if eos.clamps_tension() {
                p_w.max(0.0)
            } else {
                p_w
            };
            (p_w, eos.density(p_w, rho0, c))
        };
        let walls = &self.lists.walls;
        self.wall_states.resize(walls.len(), (0.0, 0.0));
        let (pressure, density) = (&particles.pressure, &particles.density);
        let (treatment, h) = (params.walls, params.h);
        walls.par_gather(&mut self.wall_states, |slot, out| {
            *out = state(match treatment {
                WallTreatment::Adami => {
                    let mut sums = WallSums::default();
                    walls.for_each_neighbour(slot, |f, r_wf, r2| {
                        sums.add(pressure[f], density[f], r_wf, k.w(r2.sqrt()), g);
                    });
                    sums.pressure()
                }
                WallTreatment::AdamiMls => {
                    let mut fit = WallFit::new::<V>(h);
                    walls.for_each_neighbour(slot, |f, r_wf, r2| {
                        let q_f = wall_value(pressure[f], density[f], r_wf, g);
                        fit.add(r_wf, k.w(r2.sqrt()), q_f);
                    });
                    fit.linear_pressure()
                }
            });
        });
        dry_walls(particles, state(0.0));
        for (&w, &(p, rho)) in self.lists.walls.owners().iter().zip(&self.wall_states) {
            (
                particles.pressure[w as usize],
                particles.density[w as usize],
            ) = (p, rho);
        }
    }

    /// Pressure, viscous and gravity accelerations of fluid particles; walls get zero.
    pub fn accelerations<S: KernelSet<V>>(
        &mut self,
        set: &S,
        particles: &mut Particles<V>,
        params: &Params,
    ) {
        match params.pressure_form {
            PressureForm::DensityWeighted => {
                self.with_form(DensityWeightedPair, set, particles, params)
            }
            PressureForm::MeanPressure => self.with_form(MeanPressurePair, set, particles, params),
            PressureForm::PressureSum => self.with_form(PressureSumPair, set, particles, params),
            PressureForm::NonConservative => {
                self.with_form(NonConservativePair, set, particles, params)
            }
        }
    }

    /// Viscous and gravity accelerations of fluid particles, without pressure (an implicit
    /// solver's first stage); walls get zero.
    pub fn non_pressure_accelerations<S: KernelSet<V>>(
        &mut self,
        set: &S,
        particles: &mut Particles<V>,
        params: &Params,
    ) {
        self.with_form(NoPressurePair, set, particles, params);
    }

    fn with_form<P: PairPressure, S: KernelSet<V>>(
        &mut self,
        form: P,
        set: &S,
        particles: &mut Particles<V>,
        params: &Params,
    ) {
        self.factors.resize(particles.len(), [0.0; 2]);
        let (pressure, density) = (&particles.pressure, &particles.density);
        par_each(&mut self.factors, |i, f| {
            let (p, rho) = (pressure[i], density[i]);
            *f = [form.factor(p, rho), 1.0 / rho];
        });
        let pass = AccelerationPass {
            list: &self.lists.fluid,
            factors: &self.factors,
            gravity: gravity::<V>(params),
        };
        match params.viscosity {
            Viscosity::None => pass.run(set, form, NoViscosity, particles),
            Viscosity::Muller { mu } => pass.run(set, form, MullerViscosity { mu }, particles),
            Viscosity::Artificial { alpha, beta } => {
                let viscosity = ArtificialViscosity::new(alpha, beta, params.sound_speed, params.h);
                pass.run(set, form, viscosity, particles)
            }
        }
    }
}

/// Sets every wall particle's (pressure, density) to `dry`, the state of a wall without
/// fluid neighbours (those with neighbours are set after).
fn dry_walls<V: Vector>(particles: &mut Particles<V>, dry: (f64, f64)) {
    let Particles {
        pressure,
        density,
        kind,
        ..
    } = particles;
    let walls = pressure
        .par_iter_mut()
        .zip(density.par_iter_mut())
        .zip(kind.par_iter());
    walls.for_each(|((p, rho), &kind)| {
        if kind == Kind::Wall {
            (*p, *rho) = dry;
        }
    });
}

/// `m_i W(0) + sum_j m_j W(r_ij)` over the listed neighbours of particle i.
#[inline]
fn density_sum<V: Vector, K: Kernel<V>>(
    list: &NeighbourList<V>,
    k: &K,
    mass: &[f64],
    i: usize,
) -> f64 {
    let mut sum = mass[i] * k.w(0.0);
    list.for_each_neighbour(i, |j, _, r2| sum += mass[j] * k.w(r2.sqrt()));
    sum
}

/// What the acceleration pass reads besides the particles.
struct AccelerationPass<'a, V> {
    list: &'a NeighbourList<V>,
    factors: &'a [[f64; 2]],
    gravity: V,
}

impl<V: Vector> AccelerationPass<'_, V> {
    fn run<S: KernelSet<V>, P: PairPressure, Vi: PairViscosity>(
        &self,
        set: &S,
        form: P,
        viscosity: Vi,
        particles: &mut Particles<V>,
    ) {
        let Particles {
            velocity,
            mass,
            density,
            acceleration,
            kind,
            ..
        } = particles;
        let (gradient, laplacian) = (set.pressure(), set.viscosity());
        let factors = self.factors;
        self.list.par_gather(acceleration, |i, a_i| {
            if kind[i] != Kind::Fluid {
                *a_i = V::ZERO;
                return;
            }
            let ([f_i, inv_i], rho_i, v_i) = (factors[i], density[i], velocity[i]);
            let mut a = self.gravity;
            self.list.for_each_neighbour(i, |j, r_ij, r2| {
                let r = r2.sqrt();
                let grad = gradient.grad_w_at(r_ij, r);
                let [f_j, inv_j] = factors[j];
                a -= grad * (mass[j] * form.coefficient(f_i, inv_i, f_j, inv_j));
                let pair = ViscousPair {
                    r_ij,
                    r2,
                    r,
                    v_ij: v_i - velocity[j],
                    rho: (rho_i, density[j]),
                    inv_rho: (inv_i, inv_j),
                    m_j: mass[j],
                };
                a += viscosity.acceleration(&pair, grad, |r| laplacian.laplacian(r));
            });
            *a_i = a;
        });
    }
}
