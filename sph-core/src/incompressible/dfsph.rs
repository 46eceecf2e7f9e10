//! DFSPH's two solves (Bender & Koschier 2017, Algorithms 2 and 3).
//!
//! Both correct the velocities directly with pressure increments. A sweep finds, for every
//! fluid particle, the density error one step of the current velocities leaves, in density
//! units,
//!
//! - constant density: `e_i = max(0, rho_i + dt R_i(v) - rho0)` (the predicted compression),
//! - divergence-free: `e_i = dt max(0, R_i(v))` (the compression one more step of the
//!   current divergence would make),
//!
//! and the increment `dp_i = omega e_i / (dt^2 D_i)` that removes it locally (with form A and
//! omega = 1, `dp_i/rho_i = kappa_i`, the paper's stiffness `kappa_i = e_i alpha_i / dt^2`,
//! eq. 9 and 12; the default omega = 0.5 is SPlisHSPlasH's relaxation of it); the
//! correction is `v_i += dt a^p_i(dp)`. It repeats until the mean of `e_i/rho0` is at
//! most the tolerance (after at least 2 sweeps for the density, 1 for the divergence) or the
//! iteration limit. The pressures of all increments are summed: the density solve's sum is the
//! step's pressure (`particles.pressure`), and half of each sum warm-starts the same solve of
//! the next step (applied as a first correction; the divergence solve's only where the
//! density is at rho0 within the density tolerance, see the [module documentation](super)).
//!
//! The walls' pressures are extrapolated from the fluid's sums after every increment
//! ([`super::walls`]), with the hydrostatic term in the density solve and without it in the
//! divergence solve, and each correction applies the change of the walls' pressures with the
//! fluid's increments: what the walls have applied at any time is the extrapolation of what
//! the fluid has, so the hydrostatic term enters once per solve.
//!
//! The step: non-pressure kick, constant-density solve, drift, neighbours and densities at
//! the new positions, divergence-free solve (whose corrected velocities are the step's end).

use super::passes::{ImplicitPasses, density_rate, set_pressures};
use super::walls::{Hydrostatic, Walls};
use crate::neighbour_list::NeighbourList;
use crate::pressure::PairPressure;
use crate::{Kind, Params, Particles, Vector};
use sph_kernels::Kernel;

/// Which of the two solves.
#[derive(Debug, Clone, Copy)]
pub(super) struct Solve {
    /// The density solve (true) or the divergence solve.
    pub(super) density: bool,
    /// The tolerance on the mean `e_i/rho0`.
    pub(super) tolerance: f64,
    /// Sweeps at least.
    pub(super) min_iterations: u32,
    /// Corrections at most.
    pub(super) max_iterations: u32,
}

impl Solve {
    /// The constant-density solve of `params`.
    pub(super) fn density(params: &Params) -> Self {
        let s = params.pressure_solve;
        Self {
            density: true,
            tolerance: s.density_tolerance,
            min_iterations: s.min_iterations,
            max_iterations: s.max_iterations,
        }
    }

    /// The divergence-free solve of `params`.
    pub(super) fn divergence(params: &Params) -> Self {
        let s = params.pressure_solve;
        Self {
            density: false,
            tolerance: s.divergence_tolerance,
            min_iterations: 1,
            max_iterations: s.max_divergence_iterations,
        }
    }
}

/// Runs one solve on the velocities, accumulating its pressure into `total` (the previous
/// step's sum on entry, the warm start; the density solve also writes the walls' pressures
/// there). Returns the corrections applied and the mean error `e_i/rho0` they left.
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
    solve: Solve,
    total: &mut [f64],
) -> (u32, f64) {
    let fluid = particles.fluid_count();
    let measure = |passes: &mut ImplicitPasses<V>, particles: &Particles<V>| {
        sweep(
            passes,
            list,
            k,
            form,
            particles,
            params,
            dt,
            solve.density,
            fluid,
        )
    };
    if solve.max_iterations == 0 {
        // Turned off: no pressure, but the error it would have started from is reported.
        total.fill(0.0);
        return (0, measure(passes, particles));
    }
    let hydrostatic = if solve.density {
        Hydrostatic::With
    } else {
        Hydrostatic::Without
    };
    passes.walls.reset();
    // Warm start: half the previous sum (the divergence solve's only where the density is
    // at rho0 within the density tolerance), applied as a first correction (skipped when
    // zero).
    let (rho0, eta) = (params.rho0, params.pressure_solve.density_tolerance);
    let mut warm = false;
    for (i, p) in total.iter_mut().enumerate() {
        let warmed = particles.kind[i] == Kind::Fluid
            && (solve.density || passes.warm_divergence(particles.density[i], rho0, eta));
        *p = if warmed { 0.5 * *p } else { 0.0 };
        warm |= *p != 0.0;
    }
    if warm {
        set_pressures(&mut passes.factors, form, particles, |i| total[i]);
        update_walls(passes, walls, form, particles, hydrostatic, total);
        passes.kick_with_pressure(list, k, form, particles, dt);
    }
    let mut error = measure(passes, particles);
    let mut iterations = 0;
    while (error > solve.tolerance || iterations < solve.min_iterations)
        && iterations < solve.max_iterations
    {
        for (p, s) in total.iter_mut().zip(&passes.sweep) {
            *p += s[0];
        }
        update_walls(passes, walls, form, particles, hydrostatic, total);
        passes.kick_with_pressure(list, k, form, particles, dt);
        error = measure(passes, particles);
        iterations += 1;
    }
    if solve.density {
        passes.walls.write_pressures(walls, &particles.kind, total);
    }
    (iterations, error)
}

/// The walls' pressures extrapolated from the fluid's sums `total`, their changes into the
/// factors (the increments the next correction applies).
fn update_walls<V: Vector, W: Kernel<V>, P: PairPressure>(
    passes: &mut ImplicitPasses<V>,
    walls: &Walls<'_, V, W>,
    form: P,
    particles: &Particles<V>,
    hydrostatic: Hydrostatic,
    total: &[f64],
) {
    let density = &particles.density;
    passes
        .walls
        .update(walls, density, hydrostatic, |f| total[f]);
    passes.walls.scatter(walls, form, true, &mut passes.factors);
}

/// One sweep: every fluid particle's error `e_i` and increment `dp_i` into `passes.sweep`,
/// the factors of the increments, and the mean of `e_i/rho0`.
#[allow(clippy::too_many_arguments)]
fn sweep<V: Vector, K: Kernel<V>, P: PairPressure>(
    passes: &mut ImplicitPasses<V>,
    list: &NeighbourList<V>,
    k: &K,
    form: P,
    particles: &Particles<V>,
    params: &Params,
    dt: f64,
    density_solve: bool,
    fluid: usize,
) -> f64 {
    let (rho0, dt2) = (params.rho0, dt * dt);
    let omega = params.pressure_solve.relaxation;
    let Particles {
        velocity,
        mass,
        density,
        kind,
        ..
    } = particles;
    let ImplicitPasses {
        factors,
        diagonal,
        sweep,
        ..
    } = &mut *passes;
    list.par_gather2(factors, sweep, |i, f, s| {
        if kind[i] != Kind::Fluid {
            *s = [0.0; 2];
            return;
        }
        let rate = density_rate(list, k, mass, kind, velocity, i);
        let e = if density_solve {
            (density[i] + dt * rate - rho0).max(0.0)
        } else {
            dt * rate.max(0.0)
        };
        let d = diagonal[i];
        let dp = if d > 0.0 { omega * e / (dt2 * d) } else { 0.0 };
        *s = [dp, e / rho0];
        f[0] = form.factor(dp, density[i]);
    });
    passes.mean_error(fluid)
}

#[cfg(test)]
mod tests {
    use crate::{PressureSolver, Scene, Solver, StepError};
    use glam::DVec2;

    /// The 2D dam break of Lobovsky et al. (2014): a water column H = 0.3 m high and 0.6 m
    /// wide in a tank 1.61 m long, to T = t sqrt(g/H) = 7 (1.22 s), at dx = 10 mm (1,800
    /// fluid particles; h = 2 dx, Wendland C2, lattice mass, artificial viscosity alpha =
    /// 0.02, symplectic Euler at the implicit solvers' CFL step, at most 1 ms), with the
    /// default pressure solve (tolerances 1e-3, at most 100 iterations, a solve that does not
    /// converge stops the run).
    fn lobovsky(solver: PressureSolver) -> Scene {
        Scene::from_toml_str(&format!(
            r#"
            dim = 2
            spacing = 0.01
            mass = "lattice"
            end_time = 1.22
            [geometry]
            kind = "dam-break"
            fluid = [0.6, 0.3]
            tank = [1.61, 0.6]
            [params]
            solver = "{solver}"
            h = 0.02
            rho0 = 1000.0
            sound_speed = 24.0
            kernel_set = "wendland-c2"
            gravity = 9.81
            eos = {{ kind = "linear-clamped" }}
            viscosity = {{ kind = "artificial", alpha = 0.02, beta = 0.0 }}
            time_step = {{ kind = "adaptive", max_dt = 1e-3 }}
            integrator = "symplectic-euler"
            "#
        ))
        .unwrap()
    }

    /// Runs `scene` to its end (`everywhere`: DFSPH's divergence solve warm-started on every
    /// particle, as before); the first error, if any.
    fn run(scene: &Scene, everywhere: bool) -> Result<(), StepError> {
        let params = scene.run_params();
        let mut particles = scene.build::<DVec2>().unwrap();
        let mut solver = Solver::<DVec2>::new(&params).unwrap();
        if everywhere {
            solver.warm_start_everywhere();
        }
        while solver.time() < scene.end_time {
            solver.step(&mut particles, &params)?;
        }
        Ok(())
    }

    /// The Lobovsky dam break runs to its end with both solvers and the default pressure
    /// solve: no blow-up (the scene's limit is 6 `sqrt(2 g H)` = 14.6 m/s), no solve that
    /// misses its tolerance. Measured: 1,221 DFSPH steps at 3.8 iterations (and 1.0
    /// divergence iterations) per step, largest speed 3.9 m/s; 1,221 IISPH steps at 4.1,
    /// 3.8 m/s. Control: DFSPH with its divergence solve warm-started from half its previous
    /// sum on every particle, as before, blows up (measured: at t = 0.71 s, a particle at
    /// 1,700 m/s by the far wall; the blow-up the [module documentation](crate::incompressible)
    /// traces at dx = 5 mm).
    #[test]
    fn the_lobovsky_dam_break_runs_to_its_end() {
        for solver in [PressureSolver::Iisph, PressureSolver::Dfsph] {
            let outcome = run(&lobovsky(solver), false);
            assert!(outcome.is_ok(), "{solver}: {outcome:?}");
        }
        let control = run(&lobovsky(PressureSolver::Dfsph), true);
        eprintln!("control: {control:?}");
        assert!(
            matches!(control, Err(StepError::BlowUp { .. })),
            "control: with the divergence solve warm-started the dam break gave {control:?}"
        );
    }
}
