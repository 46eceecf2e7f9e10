//! IISPH's pressure solve (Ihmsen et al. 2014, Algorithm 2, in the form of Koschier et al.,
//! "Smoothed particle hydrodynamics techniques for the physics based simulation of fluids and
//! solids", Eurographics tutorial 2019, section 4.2).
//!
//! With the non-pressure velocities `v*` already applied, the predicted density is
//! `rho*_i = rho_i + dt R_i(v*)`, and the pressure must make the density after the step rho0:
//!
//! `dt^2 R_i(a^p) = rho0 - rho*_i` (the pressure Poisson equation, with `a^p` the pressure
//! acceleration of the pressures p). Relaxed Jacobi with the diagonal `a_ii = -dt^2 D_i`:
//!
//! `p_i <- max(0, p_i + omega (rho*_i + dt^2 R_i(a^p) - rho0) / (dt^2 D_i))`,
//!
//! from `p_i = p_i(t - dt)/2`. Each iteration is two passes (the accelerations, then their
//! density rate) and the walls' extrapolation from the new pressures ([`super::walls`]); it
//! stops when the mean predicted compression is at most the tolerance (after at least
//! `min_iterations`) or after `max_iterations`. Pressure is clamped at zero, so the free
//! surface may expand.

use super::passes::{ImplicitPasses, density_rate, pressure_acceleration, set_pressures};
use super::walls::{Hydrostatic, Walls};
use crate::neighbour_list::NeighbourList;
use crate::pressure::PairPressure;
use crate::{Kind, Params, Particles, Vector};
use sph_kernels::Kernel;

/// Solves for the pressure, then applies it: `v += dt a^p`, `acceleration += a^p`, and the
/// pressures (the walls' too) into `particles.pressure`. Returns the iterations and the mean
/// predicted compression of the last one.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve<V: Vector, K: Kernel<V>, W: Kernel<V>, P: PairPressure>(
    passes: &mut ImplicitPasses<V>,
    list: &NeighbourList<V>,
    walls: &Walls<'_, V, W>,
    k: &K,
    form: P,
    particles: &mut Particles<V>,
    params: &Params,
    dt: f64,
) -> (u32, f64) {
    let settings = params.pressure_solve;
    let (rho0, omega, dt2) = (params.rho0, settings.relaxation, dt * dt);
    let fluid = particles.fluid_count();
    let n = particles.len();
    passes.predicted.resize(n, 0.0);
    passes.pressure_acceleration.resize(n, V::ZERO);
    {
        let Particles {
            velocity,
            mass,
            density,
            pressure,
            kind,
            ..
        } = &*particles;
        list.par_gather2(
            &mut passes.predicted,
            &mut passes.sweep,
            |i, rho_star, s| {
                if kind[i] == Kind::Fluid {
                    *rho_star = density[i] + dt * density_rate(list, k, mass, kind, velocity, i);
                    *s = [0.5 * pressure[i], 0.0];
                } else {
                    (*rho_star, *s) = (0.0, [0.0; 2]);
                }
            },
        );
    }
    let sweep = &passes.sweep;
    set_pressures(&mut passes.factors, form, particles, |i| sweep[i][0]);
    update_walls(passes, walls, form, particles);
    let (mut iterations, mut error) = (0, f64::INFINITY);
    while iterations < settings.max_iterations {
        let ImplicitPasses {
            factors,
            diagonal,
            sweep,
            predicted,
            pressure_acceleration: acceleration,
            ..
        } = &mut *passes;
        let Particles {
            mass,
            density,
            kind,
            ..
        } = &*particles;
        let read = &*factors;
        list.par_gather(acceleration, |i, a| {
            *a = if kind[i] == Kind::Fluid {
                pressure_acceleration(list, k, form, mass, read, i)
            } else {
                V::ZERO
            };
        });
        let acceleration = &*acceleration;
        list.par_gather2(factors, sweep, |i, f, s| {
            if kind[i] != Kind::Fluid {
                *s = [0.0; 2];
                return;
            }
            let rho = predicted[i] + dt2 * density_rate(list, k, mass, kind, acceleration, i);
            let d = diagonal[i];
            let p = if d > 0.0 {
                (s[0] + omega * (rho - rho0) / (dt2 * d)).max(0.0)
            } else {
                0.0
            };
            *s = [p, (rho - rho0).max(0.0) / rho0];
            f[0] = form.factor(p, density[i]);
        });
        update_walls(passes, walls, form, particles);
        iterations += 1;
        error = passes.mean_error(fluid);
        if iterations >= settings.min_iterations && error <= settings.density_tolerance {
            break;
        }
    }
    passes.kick_with_pressure(list, k, form, particles, dt);
    let Particles { pressure, kind, .. } = particles;
    for ((p, s), &kind) in pressure.iter_mut().zip(&passes.sweep).zip(kind.iter()) {
        if kind == Kind::Fluid {
            *p = s[0];
        }
    }
    passes.walls.write_pressures(walls, kind, pressure);
    (iterations, error)
}

/// The walls' pressures extrapolated from the fluid's current ones (`sweep[f][0]`), with the
/// hydrostatic term, into the factors.
fn update_walls<V: Vector, W: Kernel<V>, P: PairPressure>(
    passes: &mut ImplicitPasses<V>,
    walls: &Walls<'_, V, W>,
    form: P,
    particles: &Particles<V>,
) {
    let sweep = &passes.sweep;
    let density = &particles.density;
    passes
        .walls
        .update(walls, density, Hydrostatic::With, |f| sweep[f][0]);
    passes
        .walls
        .scatter(walls, form, false, &mut passes.factors);
}
