//! The implicit incompressible solvers (IISPH and DFSPH, issue 14): a column at rest stays at
//! rest within its tolerance, DFSPH's divergence solve leaves the divergence its tolerance
//! claims, the implicit pressure conserves momentum, a solve that does not converge is a
//! typed error or a reported warning, invalid settings are typed errors, and every example
//! scene runs with both solvers. Each claim has a control that must fail it.
//! (Bit-identity across thread counts is in `integration/determinism.rs`, the allocation
//! count in `no_allocation.rs`.)

use super::scene::example_scenes;
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{Kernel, KernelSet, KernelSetVisitor};
use sph_core::lattice::block_points;
use sph_core::*;

/// The two implicit solvers.
const IMPLICIT: [PressureSolver; 2] = [PressureSolver::Iisph, PressureSolver::Dfsph];

/// A column of water H = 0.25 m high at rest in its tank, lattice mass, cubic spline at
/// h = 2 dx: 15 x 25 = 375 fluid particles in 2D (dx = 0.01 m), 6 x 6 x 12 = 432 in 3D
/// (dx = 0.02 m); symplectic Euler, an adaptive step of at most 2 ms, artificial viscosity
/// (alpha = 0.05), then `extra` (more `[params]` keys).
///
/// Every column here raises `pressure_solve.max_iterations` from 100 to 1000: the first solves
/// that have to build the hydrostatic pressure (steps 4 and 5, once the compression the first
/// steps leave below the tolerance has added up) take 57 and 93 IISPH and 55 and 94 DFSPH
/// iterations in 2D, since relaxed Jacobi spreads a correction by about one neighbour per
/// iteration through the 25 rows. The 250 steps take 23 on average with either solver.
fn column(dim: usize, solver: PressureSolver, max_dt: f64, extra: &str) -> Scene {
    let (width, spacing) = if dim == 2 {
        ("[0.15]", 0.01)
    } else {
        ("[0.12, 0.12]", 0.02)
    };
    let text = format!(
        r#"
        dim = {dim}
        spacing = {spacing}
        mass = "lattice"
        end_time = 0.5
        [geometry]
        kind = "column"
        width = {width}
        height = 0.25
        [params]
        solver = "{solver}"
        h = {h}
        rho0 = 1000.0
        sound_speed = 20.0
        kernel_set = "cubic"
        gravity = 9.81
        viscosity = {{ kind = "artificial", alpha = 0.05, beta = 0.0 }}
        time_step = {{ kind = "adaptive", max_dt = {max_dt:e} }}
        integrator = "symplectic-euler"
        {extra}
        "#,
        h = 2.0 * spacing
    );
    Scene::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// `pressure_solve` of the columns (see [`column`]).
const COLUMN_SOLVE: &str = "pressure_solve = { max_iterations = 1000 }";

fn max_fluid_speed<V: Vector>(p: &Particles<V>) -> f64 {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.velocity[i].length())
        .fold(0.0, f64::max)
}

/// What a run of a scene did, step by step.
#[derive(Debug)]
struct Run {
    steps: u32,
    /// The largest fluid speed after any step (m/s), and when (s).
    max_speed: (f64, f64),
    /// The largest `report.solve.density_error` of any step.
    max_density_error: f64,
    /// Steps whose density error is above the density tolerance.
    above_tolerance: u32,
    /// Steps reported as not converged.
    unconverged: u32,
    /// The largest [`predicted_compression`] of any step, recomputed here.
    max_measured_error: f64,
    /// Steps whose recomputed compression is above the density tolerance.
    measured_above_tolerance: u32,
}

/// The mean predicted compression of the velocities a step applied, recomputed from the
/// states before and after it, not read from the solver: both solvers drift by
/// `x_{n+1} = x_n + dt u` with the velocity u their density solve leaves (symplectic Euler;
/// DFSPH's divergence solve comes after the drift), so `u = (x_{n+1} - x_n)/dt`, and the
/// density it predicts is `rho_i + dt sum_j m_j (u_i - u_j) . gradW_ij` at the old positions,
/// `rho_i = sum_j m_j W_ij` summed here too (the density kernel, walls included, self
/// included; the pressure kernel's gradient, walls at u = 0). The measure is the mean over the
/// fluid of `max(0, rho_pred - rho0)/rho0`. Particles are matched by id (the solver may
/// reorder them).
fn predicted_compression<V: Vector>(
    before: &Particles<V>,
    after: &Particles<V>,
    params: &Params,
    dt: f64,
) -> f64 {
    struct Predicted<'a, V> {
        before: &'a Particles<V>,
        u: &'a [V],
        grid: &'a neighbours::NeighbourGrid<V>,
        dt: f64,
    }
    impl<V: Vector> KernelSetVisitor<V> for Predicted<'_, V> {
        type Output = Vec<f64>;
        fn visit<S: KernelSet<V>>(self, set: S) -> Vec<f64> {
            let (w, g, p) = (set.density(), set.pressure(), self.before);
            (0..p.len())
                .map(|i| {
                    let (mut rho, mut rate) = (0.0, 0.0);
                    self.grid.for_each_neighbour(i, |j, r_ij, r2| {
                        rho += p.mass[j] * w.w(r2.sqrt());
                        if j != i {
                            rate += p.mass[j] * (self.u[i] - self.u[j]).dot(g.grad_w(r_ij));
                        }
                    });
                    rho + self.dt * rate
                })
                .collect()
        }
    }
    let index: std::collections::HashMap<u32, usize> = after
        .id
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k))
        .collect();
    let u: Vec<V> = (0..before.len())
        .map(|i| match before.kind[i] {
            Kind::Fluid => (after.position[index[&before.id[i]]] - before.position[i]) * (1.0 / dt),
            Kind::Wall => V::ZERO,
        })
        .collect();
    let mut grid = neighbours::NeighbourGrid::new(params.h);
    grid.build(&before.position);
    let predicted = params.kernel_set.visit::<V, _>(
        params.h,
        Predicted {
            before,
            u: &u,
            grid: &grid,
            dt,
        },
    );
    let sum: f64 = (0..before.len())
        .filter(|&i| before.kind[i] == Kind::Fluid)
        .map(|i| (predicted[i] - params.rho0).max(0.0) / params.rho0)
        .sum();
    sum / before.fluid_count() as f64
}

/// Runs `scene` (with its run parameters) to its end time, every step's report checked for
/// a solve.
fn run_scene<V: Space>(scene: &Scene) -> Run {
    let params = scene.run_params();
    let mut particles = scene.build::<V>().unwrap();
    let mut solver = Solver::<V>::new(&params).unwrap();
    let mut run = Run {
        steps: 0,
        max_speed: (0.0, 0.0),
        max_density_error: 0.0,
        above_tolerance: 0,
        unconverged: 0,
        max_measured_error: 0.0,
        measured_above_tolerance: 0,
    };
    while solver.time() < scene.end_time {
        let before = particles.clone();
        let report = solver
            .step(&mut particles, &params)
            .unwrap_or_else(|e| panic!("{}D {}: {e}", V::DIM, params.solver));
        let solve = report.solve.expect("an implicit step reports its solve");
        run.steps += 1;
        let speed = max_fluid_speed(&particles);
        if speed > run.max_speed.0 {
            run.max_speed = (speed, report.time);
        }
        run.max_density_error = run.max_density_error.max(solve.density_error);
        run.above_tolerance +=
            u32::from(solve.density_error > params.pressure_solve.density_tolerance);
        run.unconverged += u32::from(!solve.converged);
        let measured = predicted_compression(&before, &particles, &params, report.dt);
        run.max_measured_error = run.max_measured_error.max(measured);
        run.measured_above_tolerance +=
            u32::from(measured > params.pressure_solve.density_tolerance);
    }
    run
}

/// The largest speed a particle of a column at rest may reach: `sqrt(2 g dx)`, the speed of a
/// fall through one particle spacing (0.44 m/s at dx = 0.01 m, 0.63 m/s at 0.02 m; 0.28 and
/// 0.40 of sqrt(g H)). At rest the only energy a particle can draw on is a rearrangement of
/// its neighbourhood by about a spacing: the compression the density tolerance eta = 1e-3
/// allows is eta H = 0.25 mm, whose fall `sqrt(2 g eta H)` = 0.07 m/s would be the bound of a
/// perfect solve, and the runs below reach 1.2 to 2.1 times that (0.085 to 0.15 m/s; with
/// the walls' earlier term, the fluid particle's own pressure only, they reached 0.32 to
/// 0.39 m/s, beside the side walls). So the bound is a physical scale chosen above the
/// measured speeds (see [`a_column_at_rest_stays_at_rest`]), not derived from the method; the
/// weak-solve control shows a falling column exceeds it.
fn rest_speed_bound(scene: &Scene) -> f64 {
    (2.0 * scene.params.gravity * scene.spacing).sqrt()
}

/// The claims of a column at rest: no particle above [`rest_speed_bound`], and every step's
/// mean predicted compression within the density tolerance: as the solver reports it (and
/// converged), and as [`predicted_compression`] recomputes it from the velocities the step
/// applied.
fn assert_at_rest<V: Space>(scene: &Scene) {
    let run = run_scene::<V>(scene);
    let (bound, tolerance) = (
        rest_speed_bound(scene),
        scene.params.pressure_solve.density_tolerance,
    );
    let what = format!("{}D {}, {} steps", V::DIM, scene.params.solver, run.steps);
    eprintln!("{what}: {run:?}");
    assert!(
        run.max_speed.0 < bound,
        "{what}: a fluid speed of {:.3} m/s at t = {:.3} s, above sqrt(2 g dx) = {bound:.3} m/s",
        run.max_speed.0,
        run.max_speed.1
    );
    assert!(
        run.above_tolerance == 0 && run.unconverged == 0,
        "{what}: {} steps above the density tolerance {tolerance:e} (largest error {:.3e}), {} \
         not converged",
        run.above_tolerance,
        run.max_density_error,
        run.unconverged
    );
    assert!(
        run.measured_above_tolerance == 0,
        "{what}: recomputed from the applied velocities, {} steps above the density tolerance \
         {tolerance:e} (largest {:.3e}; the solver reported at most {:.3e})",
        run.measured_above_tolerance,
        run.max_measured_error,
        run.max_density_error
    );
}

/// 2D with both solvers and 3D with DFSPH (IISPH's 3D column, at twice the cost, is left
/// out), 0.5 s at the 2 ms step: 250 steps each. Measured with Adami's walls: 2D 0.094 m/s
/// (IISPH) and 0.096 m/s (DFSPH), 3D 0.085 m/s (DFSPH; with the walls' earlier term 0.322,
/// 0.376 and 0.391 m/s); largest errors just below 1e-3, as reported and as recomputed
/// (DFSPH's agree to 1e-17; IISPH's recomputed error is a little lower, 9.970e-4 against
/// 9.99986e-4, since it reports the error of the pressure before its last update). Controls:
/// [`a_column_whose_solve_is_capped_misses_the_tolerance_and_falls`].
#[test]
fn a_column_at_rest_stays_at_rest() {
    for solver in IMPLICIT {
        assert_at_rest::<DVec2>(&column(2, solver, 2e-3, COLUMN_SOLVE));
    }
    assert_at_rest::<DVec3>(&column(3, PressureSolver::Dfsph, 2e-3, COLUMN_SOLVE));
}

/// The column at half the step, over 0.7 s. With the walls' mirrored pressure (twice the
/// own-pressure term, the first wall model) both solvers threw particles beside the side
/// walls at speeds far above the bound (IISPH 1.47 m/s at t = 0.635 s, about sqrt(g H);
/// DFSPH 0.62 m/s at t = 0.529 s), while every step reported a converged solve. In
/// IISPH's run the column's kinetic energy grows from 0.05 to 1.9 J/m between t = 0.60 and
/// 0.636 s while its centre of mass rises: energy from the solver, not from gravity. The
/// growth follows steps whose solve takes many iterations (35 to 61) after runs of
/// two-iteration steps at an error just below the tolerance, with pressures of 10 to 26 kPa
/// beside the walls (the hydrostatic pressure at the floor is 2.5 kPa) and local densities
/// up to 1.4 % above rho0 while the mean stays below 0.1 %. It is the same with
/// `reorder_interval = 0` (bit for bit) and gone with density_tolerance = 1e-4 (0.16 m/s).
/// With the walls' term from the fluid particle's own pressure only (Akinci's factor 1, a
/// constraint force) both stayed below the bound, at 0.384 m/s at most, in the first
/// 0.06 s; with Adami's walls (`sph_core::incompressible`) at 0.149 m/s (IISPH) and
/// 0.117 m/s (DFSPH).
#[test]
fn a_column_at_rest_stays_at_rest_at_a_1_ms_step() {
    for solver in IMPLICIT {
        let mut scene = column(2, solver, 1e-3, COLUMN_SOLVE);
        scene.end_time = 0.7;
        assert_at_rest::<DVec2>(&scene);
    }
}

/// Controls of the column at rest, one for each of its claims, on the 2D column:
/// - capped at one iteration (and going on with a warning), the solve misses its tolerance:
///   measured in 246 (IISPH) and 247 (DFSPH) of 250 steps, errors up to 4.9e-2 and 3.4e-2
///   (the same as recomputed from the applied velocities);
/// - with a solve too weak to hold the column (one iteration at relaxation 0.01), the fluid
///   falls faster than the speed bound within 0.08 s.
#[test]
fn a_column_whose_solve_is_capped_misses_the_tolerance_and_falls() {
    let capped = "pressure_solve = { min_iterations = 1, max_iterations = 1, \
                  on_non_convergence = \"warn\" }";
    let weak = "pressure_solve = { min_iterations = 1, max_iterations = 1, relaxation = 0.01, \
                on_non_convergence = \"warn\" }";
    for solver in IMPLICIT {
        let scene = column(2, solver, 2e-3, capped);
        let run = run_scene::<DVec2>(&scene);
        eprintln!("capped {solver}: {run:?}");
        let tolerance = scene.params.pressure_solve.density_tolerance;
        assert!(
            run.above_tolerance > 0 && run.max_density_error > tolerance,
            "control, {solver} capped at one iteration: {} steps above {tolerance:e}, largest \
             error {:.3e}: the solve's iterations would not matter",
            run.above_tolerance,
            run.max_density_error
        );
        assert_eq!(
            run.unconverged, run.above_tolerance,
            "control, {solver}: the steps above the tolerance are those reported as not converged"
        );
        assert!(
            run.measured_above_tolerance > 0 && run.max_measured_error > tolerance,
            "control, {solver} capped at one iteration: recomputed, {} steps above {tolerance:e} \
             (largest {:.3e}): the recomputed measure would not see a missed tolerance",
            run.measured_above_tolerance,
            run.max_measured_error
        );

        let mut scene = column(2, solver, 2e-3, weak);
        // Falling freely it would reach g t = 0.78 m/s; the weak IISPH run blows up (the mean
        // density 50 % off) at t = 0.124 s.
        scene.end_time = 0.08;
        let run = run_scene::<DVec2>(&scene);
        eprintln!("weak {solver}: {run:?}");
        assert!(
            run.max_speed.0 > rest_speed_bound(&scene),
            "control, {solver} with a weak solve: {:.3} m/s is within the bound {:.3} m/s, \
             which would then not show a column that falls",
            run.max_speed.0,
            rest_speed_bound(&scene)
        );
    }
}

/// `R_i(u) = sum_j m_j (u_i - u_j) . gradW_ij` of every fluid particle with the kernel set's
/// pressure kernel (the density rate the solvers use), brute force over all pairs, walls at
/// u = 0; 0 for a wall particle.
struct DensityRates<'a, V>(&'a Particles<V>);

impl<V: Vector> KernelSetVisitor<V> for DensityRates<'_, V> {
    type Output = Vec<f64>;
    fn visit<S: KernelSet<V>>(self, set: S) -> Vec<f64> {
        let (k, p) = (set.pressure(), self.0);
        let u = |j: usize| match p.kind[j] {
            Kind::Fluid => p.velocity[j],
            Kind::Wall => V::ZERO,
        };
        (0..p.len())
            .map(|i| match p.kind[i] {
                Kind::Fluid => (0..p.len())
                    .filter(|&j| j != i)
                    .map(|j| {
                        let grad = k.grad_w(p.position[i] - p.position[j]);
                        p.mass[j] * (u(i) - u(j)).dot(grad)
                    })
                    .sum(),
                Kind::Wall => 0.0,
            })
            .collect()
    }
}

/// The mean over the fluid of `dt max(0, R_i(v))/rho0`: the density change one step of the
/// velocity divergence would make (the divergence solve's error measure, see
/// `sph_core::incompressible`).
fn divergence_error<V: Vector>(particles: &Particles<V>, params: &Params, dt: f64) -> f64 {
    let rates = params
        .kernel_set
        .visit::<V, _>(params.h, DensityRates(particles));
    let sum: f64 = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| dt * rates[i].max(0.0) / params.rho0)
        .sum();
    sum / particles.fluid_count() as f64
}

/// A free lattice block of 20 x 20 particles (dx = 0.01 m, h = 2 dx, lattice mass) at rest
/// positions, with the velocity `velocity(x - x_c)` about `x_c = centre` (fractions of the
/// side, 0.2 m).
fn free_block(
    params: &Params,
    centre: DVec2,
    velocity: impl Fn(DVec2) -> DVec2,
) -> Particles<DVec2> {
    let (n, dx) = (20, 0.01);
    let x_c = centre * (n as f64 * dx);
    let mass = params.lattice_mass::<DVec2>(dx);
    let mut particles = Particles::new();
    for x in block_points(DVec2::ZERO, &[n, n], dx) {
        particles.push(Kind::Fluid, x, velocity(x - x_c), mass, params.rho0);
    }
    particles
}

/// The free block's parameters: no walls, no gravity, no viscosity, the muller set, an
/// adaptive step of at most 5 ms.
fn free_params(solver: PressureSolver, form: PressureForm) -> Params {
    Params {
        h: 0.02,
        viscosity: Viscosity::None,
        gravity: 0.0,
        solver,
        pressure_form: form,
        time_step: TimeStep::Adaptive {
            max_dt: 5e-3,
            min_dt: None,
        },
        ..Params::default()
    }
}

/// DFSPH's divergence solve: a free block compressed uniformly, `v = -s (x - x_c)` with
/// s = 1/s (divergence -2 s), one DFSPH step without gravity or viscosity (dt = 5 ms, the
/// cap: the CFL bound 0.2 h/v_max is 28 ms). Before the step the divergence error is 8.2e-3,
/// 82 times the divergence tolerance 1e-4 set here; the density solve leaves the free
/// surface's compression alone (its density is below rho0), so after it 1.8e-3 remains; the
/// divergence solve must end at most at the tolerance (measured 9.56e-5, 51 iterations). The
/// measure here (brute-force pairs, summed in index order) and the solver's (neighbour
/// lists, summed in chunks) add the same 400 x 8 terms in different orders: they agree to a
/// few hundred ulps, 1e-12 relative (measured within 1e-14).
/// Control: `max_divergence_iterations = 0` (the solve turned off) leaves 1.8e-3, 18 times the
/// tolerance, and reports that error (not 0) without counting the step as unconverged.
#[test]
fn dfsph_leaves_the_divergence_its_tolerance_claims() {
    let tolerance = 1e-4;
    let after = |max_divergence_iterations: u32| {
        let mut params = free_params(PressureSolver::Dfsph, PressureForm::DensityWeighted);
        params.pressure_solve.divergence_tolerance = tolerance;
        params.pressure_solve.max_divergence_iterations = max_divergence_iterations;
        let mut particles = free_block(&params, DVec2::splat(0.5), |r| -r);
        let start = particles.clone();
        let report = Solver::new(&params)
            .unwrap()
            .step(&mut particles, &params)
            .unwrap();
        let before = divergence_error(&start, &params, report.dt);
        let after = divergence_error(&particles, &params, report.dt);
        (before, after, report.solve.unwrap())
    };
    let (before, measured, solve) = after(100);
    eprintln!("divergence: before {before:.4e}, after {measured:.4e}, {solve:?}");
    assert!(
        before > 50.0 * tolerance,
        "the imposed field must start far above the tolerance: {before:.3e} vs {tolerance:e}"
    );
    assert!(
        measured <= tolerance && solve.converged,
        "after the divergence solve: {measured:.4e} above the tolerance {tolerance:e} ({solve:?})"
    );
    let agreement = (solve.divergence_error - measured).abs() / measured;
    assert!(
        agreement < 1e-12,
        "reported {:.15e}, measured {measured:.15e}: relative difference {agreement:.2e}, above \
         the 1e-12 of summation order",
        solve.divergence_error
    );

    let (_, left, solve) = after(0);
    eprintln!("divergence solve off: after {left:.4e}, {solve:?}");
    assert!(
        left > 10.0 * tolerance && solve.divergence_iterations == 0,
        "control: without the divergence solve {left:.3e} should remain, far above {tolerance:e}"
    );
    // The solve turned off still reports the divergence it leaves (the same measure), and a
    // solve the scene turned off does not make the step unconverged.
    let agreement = (solve.divergence_error - left).abs() / left;
    assert!(
        agreement < 1e-12 && solve.converged,
        "solve off: reported {:.6e} against measured {left:.6e} ({solve:?})",
        solve.divergence_error
    );
}

/// `(sum_i m_i v_i, sum_i m_i |v_i|)`: the momentum and its scale.
fn momentum<V: Vector>(p: &Particles<V>) -> (V, f64) {
    (0..p.len()).fold((V::ZERO, 0.0), |(sum, scale), i| {
        (
            sum + p.velocity[i] * p.mass[i],
            scale + p.mass[i] * p.velocity[i].length(),
        )
    })
}

/// The momentum change over three steps of a free block relative to `sum m |v|`, and how much
/// the velocities changed (`sum m |dv| / sum m |v|`), and the first step's iterations.
fn momentum_change(solver: PressureSolver, form: PressureForm) -> (f64, f64, u32) {
    let params = free_params(solver, form);
    // A compression about an off-centre point, growing with the distance from it, so that the
    // pressure field has no symmetry that would cancel its net force (with the uniform
    // compression of the divergence test even the non-conservative form keeps momentum to
    // round-off, by the block's symmetry).
    let mut particles = free_block(&params, DVec2::new(0.3, 0.6), |r| -r * (r.length() / 0.2));
    let start = particles.clone();
    let mut solver = Solver::new(&params).unwrap();
    let first = solver.step(&mut particles, &params).unwrap();
    for _ in 0..2 {
        solver.step(&mut particles, &params).unwrap();
    }
    let ((before, scale), (after, _)) = (momentum(&start), momentum(&particles));
    let changed: f64 = (0..particles.len())
        .map(|i| particles.mass[i] * (particles.velocity[i] - start.velocity[i]).length())
        .sum();
    (
        (after - before).length() / scale,
        changed / scale,
        first.solve.unwrap().iterations,
    )
}

/// The implicit pressure accelerations conserve linear momentum to round-off: a free block
/// (no walls, gravity or viscosity) compressed towards an off-centre point, three steps,
/// with both solvers and the three conservative forms. The pressure does real work (the
/// first solve takes 11 to 23 iterations and the velocities change by about their own size,
/// the block bouncing back).
///
/// Round-off: a pair's two terms are exact negatives (the same coefficient, `gradW_ji =
/// -gradW_ij` exactly, equal masses), so momentum is lost only in rounding each particle's
/// sum of about 8 terms, its `v += dt a` (once for IISPH, up to about 40 times for DFSPH's
/// corrections) and the final sum of 400 momenta: of order `eps sqrt(400 x 40)` = 3e-14 of
/// the momentum scale `sum m |v|`; the bound is 1e-13 (measured up to 8e-16).
/// Control: the non-conservative form `p_j/(rho_i rho_j)` breaks it by orders of magnitude
/// (measured 1.1e-2 for IISPH, 9.6e-4 for DFSPH).
#[test]
fn the_implicit_pressure_conserves_momentum() {
    let bound = 1e-13;
    for solver in IMPLICIT {
        for form in [
            PressureForm::DensityWeighted,
            PressureForm::MeanPressure,
            PressureForm::PressureSum,
        ] {
            let (drift, changed, iterations) = momentum_change(solver, form);
            eprintln!(
                "{solver} {form}: {drift:.3e}, changed {changed:.3}, {iterations} iterations"
            );
            assert!(
                iterations >= 2 && changed > 0.5,
                "{solver} {form}: the solve must work ({iterations} iterations, velocities \
                 changed by {changed:.3} of their scale)"
            );
            assert!(
                drift < bound,
                "{solver} {form}: momentum changed by {drift:.3e} of sum m|v|, above the \
                 round-off bound {bound:e}"
            );
        }
        let (drift, ..) = momentum_change(solver, PressureForm::NonConservative);
        assert!(
            drift > 1e6 * bound,
            "control: the non-conservative form changed momentum by only {drift:.3e}"
        );
    }
}

/// A solve that reaches its iteration limit above its tolerance: with `on_non_convergence =
/// "error"` the step is `StepError::PressureSolve` naming the step, the solve, its iterations
/// and error; with "warn" it goes on, reported as not converged. On the 2D column's first
/// step, capped at one iteration against a tolerance of 1e-5 (measured errors 6.2e-5 IISPH,
/// 6.9e-5 DFSPH). Control: the same tolerance with 1000 iterations converges (measured 557
/// IISPH and 568 DFSPH iterations). DFSPH's divergence solve likewise, capped at one
/// iteration against 1e-9 (measured 7.1e-5), and its control with 1000 iterations at 1e-5
/// (576 iterations).
#[test]
fn a_solve_that_does_not_converge_is_an_error_or_a_reported_warning() {
    let first_step = |solver, settings: &str| {
        let scene = column(
            2,
            solver,
            2e-3,
            &format!("pressure_solve = {{ {settings} }}"),
        );
        let params = scene.run_params();
        let mut particles = scene.build::<DVec2>().unwrap();
        Solver::new(&params).unwrap().step(&mut particles, &params)
    };
    let cases = IMPLICIT
        .map(|s| {
            (
                s,
                SolveKind::Density,
                "max_iterations",
                "density_tolerance",
                1e-5,
                1e-5,
            )
        })
        .into_iter()
        .chain([(
            PressureSolver::Dfsph,
            SolveKind::Divergence,
            "max_divergence_iterations",
            "divergence_tolerance",
            1e-9,
            1e-5,
        )]);
    for (solver, kind, limit, field, tight, reachable) in cases {
        let what = format!("{solver}, {kind} solve");
        // One iteration: the density solve's minimum (default 2) lowered with it.
        let capped = format!("min_iterations = 1, {limit} = 1, {field} = {tight:e}");
        let error = first_step(solver, &capped).expect_err(&what);
        let message = error.to_string();
        let StepError::PressureSolve {
            step,
            solve,
            iterations,
            error,
            tolerance,
            ..
        } = error
        else {
            panic!("{what}: expected StepError::PressureSolve, got {error:?}");
        };
        assert!(
            step == 1 && solve == kind && iterations == 1 && tolerance == tight && error > tight,
            "{what}: step {step}, {solve} solve, {iterations} iterations, error {error:e}, \
             tolerance {tolerance:e}"
        );
        for part in [
            "step 1 ",
            &format!("the {kind} solve"),
            "on_non_convergence",
        ] {
            assert!(message.contains(part), "{what}: {part:?} in {message:?}");
        }

        let warned = first_step(solver, &format!("{capped}, on_non_convergence = \"warn\""))
            .unwrap_or_else(|e| panic!("{what} with warn: {e}"))
            .solve
            .unwrap();
        let left = match kind {
            SolveKind::Density => (warned.iterations, warned.density_error),
            SolveKind::Divergence => (warned.divergence_iterations, warned.divergence_error),
        };
        assert!(
            !warned.converged && left.0 == 1 && left.1 > tight,
            "{what} with warn: {warned:?}"
        );

        let control = format!("{limit} = 1000, {field} = {reachable:e}");
        let converged = first_step(solver, &control)
            .unwrap_or_else(|e| panic!("control, {what} with 1000 iterations: {e}"))
            .solve
            .unwrap();
        eprintln!("{what}: capped at {:e}, control {converged:?}", left.1);
        assert!(converged.converged, "control, {what}: {converged:?}");
    }
}

/// Settings an implicit solver cannot run with are typed `ParamError`s, from the scene and
/// from `Solver::new`, each naming what to change. Control: the same scene with the valid
/// neighbouring value (or with the WCSPH solver, which takes continuity density and
/// leapfrog) is accepted.
#[test]
fn invalid_implicit_settings_are_typed_param_errors() {
    // (invalid keys, their valid neighbour, what the message must name)
    let cases = [
        (
            "solver = \"dfsph\"\ndensity = \"continuity\"",
            "solver = \"wcsph\"\ndensity = \"continuity\"",
            "density = \"summation\"",
        ),
        (
            "solver = \"dfsph\"\nintegrator = \"leapfrog\"",
            "solver = \"wcsph\"\nintegrator = \"leapfrog\"",
            "integrator = \"leapfrog\"",
        ),
        (
            "solver = \"dfsph\"\npressure_solve = { max_iterations = 0 }",
            "solver = \"dfsph\"\npressure_solve = { min_iterations = 1, max_iterations = 1 }",
            "pressure_solve.max_iterations >= 1",
        ),
        (
            "solver = \"dfsph\"\npressure_solve = { min_iterations = 200, max_iterations = 10 }",
            "solver = \"dfsph\"\npressure_solve = { min_iterations = 10, max_iterations = 10 }",
            "min_iterations <= max_iterations",
        ),
        (
            "solver = \"dfsph\"\npressure_solve = { max_divergence_iterations = 10001 }",
            "solver = \"dfsph\"\npressure_solve = { max_divergence_iterations = 10000 }",
            "at most 10000 iterations",
        ),
        (
            "solver = \"dfsph\"\npressure_solve = { relaxation = 1.5 }",
            "solver = \"dfsph\"\npressure_solve = { relaxation = 1.0 }",
            "pressure_solve.relaxation in (0, 1]",
        ),
        (
            "solver = \"dfsph\"\npressure_solve = { density_tolerance = 0.0 }",
            "solver = \"dfsph\"\npressure_solve = { density_tolerance = 1e-6 }",
            "pressure_solve.density_tolerance",
        ),
    ];
    let text = |params: &str| {
        format!(
            "dim = 2\nspacing = 0.01\nend_time = 0.1\n[geometry]\nkind = \"column\"\n\
             width = [0.1]\nheight = 0.1\n[params]\nh = 0.02\nrho0 = 1000.0\n\
             sound_speed = 20.0\nkernel_set = \"cubic\"\n\
             time_step = {{ kind = \"adaptive\", max_dt = 2e-3 }}\n{params}\n"
        )
    };
    for (invalid, valid, names) in cases {
        let what = invalid.replace('\n', ", ");
        let error = Scene::from_toml_str(&text(invalid)).expect_err(&what);
        let SceneError::Param(param) = &error else {
            panic!("{what}: expected SceneError::Param, got {error:?}");
        };
        assert!(
            matches!(
                param,
                ParamError::ImplicitSolver {
                    solver: PressureSolver::Dfsph,
                    ..
                } | ParamError::NotPositive {
                    field: "pressure_solve.density_tolerance",
                    ..
                }
            ),
            "{what}: {param:?}"
        );
        assert!(
            error.to_string().contains(names),
            "{what}: {names:?} in {error}"
        );
        // The solver refuses the same parameters on its own (the scene read unvalidated).
        let unchecked: Scene = toml::from_str(&text(invalid)).unwrap();
        match Solver::<DVec2>::new(&unchecked.params) {
            Err(e) => assert_eq!(&e, param, "{what}: Solver::new"),
            other => panic!("{what}: Solver::new gave {other:?}"),
        }
        Scene::from_toml_str(&text(valid)).unwrap_or_else(|e| panic!("control {valid}: {e}"));
    }
}

/// The fluid's total momentum `sum m v`, and `sum m |v|` (the scale of its round-off).
fn fluid_momentum<V: Vector>(p: &Particles<V>) -> (V, f64) {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .fold((V::ZERO, 0.0), |(sum, scale), i| {
            (
                sum + p.velocity[i] * p.mass[i],
                scale + p.mass[i] * p.velocity[i].length(),
            )
        })
}

/// `steps` steps of `scene`; panics (naming `what`) on an error, a missing solve report, a
/// non-finite state, or a momentum that gravity and the walls cannot explain. Fluid pairs
/// exchange equal and opposite forces (pressure, viscosity), so only gravity and the walls
/// change the fluid's momentum P; the walls only push the fluid away from them (the
/// pair term of non-negative pressures, the fluid's and the walls' extrapolated ones, see
/// `sph_core::incompressible`),
/// and in these scenes the fluid starts at rest on a floor or in free space, so:
/// - without walls (the blob, without gravity) P is conserved: `|P(t) - P(0)| <= 1e-12 sum m|v|`,
///   the round-off of the pair sums (a few hundred ulps of each particle's term);
/// - with walls, nothing pulls the fluid down faster than gravity:
///   `P_y(t) - P_y(0) >= -M g t (1 + 1e-12)`.
fn run_steps<V: Space>(scene: &Scene, steps: u32, what: &str) {
    let params = scene.run_params();
    let mut particles = scene.build::<V>().unwrap();
    let (start, _) = fluid_momentum(&particles);
    let mass: f64 = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| particles.mass[i])
        .sum();
    let walled = particles.fluid_count() < particles.len();
    let mut solver = Solver::<V>::new(&params).unwrap();
    for step in 1..=steps {
        let report = solver
            .step(&mut particles, &params)
            .unwrap_or_else(|e| panic!("{what}, step {step}: {e}"));
        assert!(
            report.solve.is_some(),
            "{what}, step {step}: no solve report"
        );
    }
    let finite = |v: V| (0..V::DIM).all(|a| v.component(a).is_finite());
    assert!(
        (0..particles.len()).all(|i| finite(particles.position[i])
            && finite(particles.velocity[i])
            && particles.density[i].is_finite()
            && particles.pressure[i].is_finite()),
        "{what}: a non-finite state after {steps} steps"
    );
    let (end, scale) = fluid_momentum(&particles);
    let t = solver.time();
    if walled {
        let floor = -mass * params.gravity * t * (1.0 + 1e-12);
        let change = end.component(1) - start.component(1);
        assert!(
            change >= floor,
            "{what}: the fluid's vertical momentum changed by {change:.6e} kg m/s in {t:.3e} s, \
             more downward than gravity's -M g t = {floor:.6e}"
        );
    } else {
        assert_eq!(
            params.gravity, 0.0,
            "{what}: a free scene here has no gravity"
        );
        let change = (end - start).length();
        assert!(
            change <= 1e-12 * scale,
            "{what}: the momentum of a free fluid changed by {change:.3e} kg m/s, above 1e-12 \
             sum m|v| = {:.3e} (round-off)",
            1e-12 * scale
        );
    }
}

/// Every example scene runs a few steps with both solvers (symplectic Euler, max_dt = 2 ms,
/// on_non_convergence = "warn": the convergence is the column's and the failure test's
/// concern, here it is that each scene type runs): 5 steps in 2D, 2 in 3D (the 3D dam break
/// has 16,000 fluid particles). Scenes with continuity density get the typed error instead,
/// from the scene and from the solver. Each run's momentum is bounded by gravity and the walls
/// ([`run_steps`]). Control: the test sees every kind of scene (a column, a dam break, a
/// blob, 2D and 3D, a continuity scene).
#[test]
fn every_example_scene_runs_with_both_solvers() {
    let files = example_scenes();
    let (mut kinds, mut refused) = (Vec::new(), 0);
    for file in &files {
        for solver in IMPLICIT {
            let mut scene = Scene::from_file(file).unwrap();
            scene.params.solver = solver;
            scene.params.integrator = Integrator::SymplecticEuler;
            scene.params.time_step = TimeStep::Adaptive {
                max_dt: 2e-3,
                min_dt: None,
            };
            scene.params.pressure_solve.on_non_convergence = OnNonConvergence::Warn;
            let what = format!("{} with {solver}", file.display());
            if scene.params.density == DensityFormulation::Continuity {
                let expected = |e: &ParamError| matches!(e, ParamError::ImplicitSolver { solver: s, .. } if *s == solver);
                assert!(
                    matches!(scene.validate(), Err(SceneError::Param(ref e)) if expected(e)),
                    "{what}: the scene must refuse continuity density"
                );
                assert!(
                    matches!(Solver::<DVec2>::new(&scene.params), Err(ref e) if expected(e)),
                    "{what}: the solver must refuse continuity density"
                );
                refused += 1;
                continue;
            }
            let kind = match scene.geometry {
                Geometry::Column(_) => "column",
                Geometry::DamBreak(_) => "dam break",
                Geometry::Blob(_) => "blob",
            };
            kinds.push(format!("{}D {kind}", scene.dim));
            match scene.dim {
                2 => run_steps::<DVec2>(&scene, 5, &what),
                _ => run_steps::<DVec3>(&scene, 2, &what),
            }
        }
    }
    kinds.sort();
    kinds.dedup();
    assert!(
        kinds.len() >= 4 && refused >= 2,
        "control: the examples should hold a 2D column and dam break, a 3D blob and dam break, \
         and a continuity scene; saw {kinds:?}, {refused} refused"
    );
}
