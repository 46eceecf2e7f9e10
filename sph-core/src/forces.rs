//! The force passes of a step, each in gather form (particle i sums over its own neighbours
//! and writes only its own entries): density, equation of state, wall pressure,
//! accelerations. Public so that checks can evaluate forces for imposed fields.

use crate::boundary::WallSums;
use crate::continuity::DensityFormulation;
use crate::neighbours::NeighbourGrid;
use crate::params::Params;
use crate::viscosity::ViscousPair;
use crate::{Kind, Particles, Vector, Viscosity};
use rayon::prelude::*;
use sph_kernels::{Kernel, KernelSet, KernelSetVisitor};

/// The force computation for one kernel set (monomorphised per set).
pub(crate) struct Forces<'a, V> {
    pub(crate) grid: &'a NeighbourGrid<V>,
    pub(crate) particles: &'a mut Particles<V>,
    pub(crate) params: &'a Params,
    pub(crate) wall_scratch: &'a mut Vec<f64>,
}

impl<V: Vector> KernelSetVisitor<V> for Forces<'_, V> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        let Forces {
            grid,
            particles,
            params,
            wall_scratch,
        } = self;
        if params.density == DensityFormulation::Summation {
            density_pass(grid, &set.density(), particles);
        }
        pressure_pass(particles, params);
        wall_pass(grid, &set.density(), particles, params, wall_scratch);
        acceleration_pass(grid, &set, particles, params);
    }
}

/// The gravity vector, `-g` along y.
pub fn gravity<V: Vector>(params: &Params) -> V {
    V::from_fn(|axis| if axis == 1 { -params.gravity } else { 0.0 })
}

/// `rho_i = sum_j m_j W(r_ij)` over every neighbour including i itself, fluid particles only.
pub fn density_pass<V: Vector, K: Kernel<V>>(
    grid: &NeighbourGrid<V>,
    k: &K,
    particles: &mut Particles<V>,
) {
    let Particles {
        mass,
        density,
        kind,
        ..
    } = particles;
    density.par_iter_mut().enumerate().for_each(|(i, rho)| {
        if kind[i] == Kind::Fluid {
            let mut sum = 0.0;
            grid.for_each_neighbour(i, |j, _, r2| sum += mass[j] * k.w(r2.sqrt()));
            *rho = sum;
        }
    });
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

/// Wall pressure by Adami's extrapolation from fluid neighbours (gathered into `scratch`,
/// since it reads the fluid's entries of the same arrays), then the matching wall density.
pub fn wall_pass<V: Vector, K: Kernel<V>>(
    grid: &NeighbourGrid<V>,
    k: &K,
    particles: &mut Particles<V>,
    params: &Params,
    scratch: &mut Vec<f64>,
) {
    let Particles {
        density,
        pressure,
        kind,
        ..
    } = particles;
    let g = gravity::<V>(params);
    let (eos, rho0, c) = (params.eos, params.rho0, params.sound_speed);
    scratch.resize(kind.len(), 0.0);
    scratch.par_iter_mut().enumerate().for_each(|(w, p_w)| {
        if kind[w] == Kind::Wall {
            let mut sums = WallSums::default();
            grid.for_each_neighbour(w, |f, r_wf, r2| {
                if kind[f] == Kind::Fluid {
                    sums.add(pressure[f], density[f], r_wf, k.w(r2.sqrt()), g);
                }
            });
            *p_w = if eos.clamps_tension() {
                sums.pressure().max(0.0)
            } else {
                sums.pressure()
            };
        }
    });
    let walls = pressure
        .par_iter_mut()
        .zip(density.par_iter_mut())
        .zip(kind.par_iter())
        .zip(scratch.par_iter());
    walls.for_each(|(((p, rho), &kind), &p_w)| {
        if kind == Kind::Wall {
            *p = p_w;
            *rho = eos.density(p_w, rho0, c);
        }
    });
}

/// Pressure, viscous and gravity accelerations of fluid particles; walls get zero.
pub fn acceleration_pass<V: Vector, S: KernelSet<V>>(
    grid: &NeighbourGrid<V>,
    set: &S,
    particles: &mut Particles<V>,
    params: &Params,
) {
    let Particles {
        velocity,
        mass,
        density,
        pressure,
        acceleration,
        kind,
        ..
    } = particles;
    let (gradient, laplacian) = (set.pressure(), set.viscosity());
    let (form, viscosity, c, h) = (
        params.pressure_form,
        params.viscosity,
        params.sound_speed,
        params.h,
    );
    let g = gravity::<V>(params);
    acceleration
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, a_i)| {
            if kind[i] != Kind::Fluid {
                *a_i = V::ZERO;
                return;
            }
            let (p_i, rho_i, v_i) = (pressure[i], density[i], velocity[i]);
            let mut a = g;
            grid.for_each_neighbour(i, |j, r_ij, r2| {
                if j == i {
                    return;
                }
                let r = r2.sqrt();
                let grad = gradient.grad_w_at(r_ij, r);
                a -= grad * (mass[j] * form.coefficient(p_i, rho_i, pressure[j], density[j]));
                let pair = ViscousPair {
                    r_ij,
                    v_ij: v_i - velocity[j],
                    rho: (rho_i, density[j]),
                    m_j: mass[j],
                };
                match viscosity {
                    Viscosity::None => {}
                    Viscosity::Muller { mu } => {
                        a += Viscosity::muller_term(mu, &pair, laplacian.laplacian(r))
                    }
                    Viscosity::Artificial { alpha, beta } => {
                        a += Viscosity::artificial_term(alpha, beta, c, h, &pair, grad)
                    }
                }
            });
            *a_i = a;
        });
}
