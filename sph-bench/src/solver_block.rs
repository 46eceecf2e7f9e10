//! The benchmark block with each of our pressure solvers: WCSPH as [`block_scene`] has it,
//! and IISPH and DFSPH with the settings the bench compares them at (issue 14).
//!
//! The implicit solvers keep [`block_scene`]'s particles, kernels, walls and viscosity (whose
//! `alpha c h` still uses the block's sound speed), and step at the flow's CFL bound
//! `dt = cfl h / v_max` with `cfl =` [`SOLVER_CFL`], up to [`SOLVER_MAX_DT`], solving to a mean
//! compression (and, for DFSPH, a mean density change per step from the divergence) of
//! [`SOLVER_TOLERANCE`]: SPlisHSPlasH's dam-break settings, those of
//! `data/scenes/dam_break_2d_dfsph.toml`.
//!
//! A solve that stops at `max_iterations` (100) above its tolerance does not stop the run
//! (`on_non_convergence = "warn"`): the bench counts such steps instead (the collapse in
//! [`crate::collapse`], the step windows in [`crate::step_window`]), since a capped solve is a
//! cost like any other, and salva, the peer, goes on at its own cap too. A blow-up still stops
//! a run.

use crate::block_scene;
use sph_core::{OnNonConvergence, PressureSolve, PressureSolver, Scene, TimeStep};

/// The implicit solvers' density and divergence tolerance (mean relative compression).
pub const SOLVER_TOLERANCE: f64 = 1e-3;
/// The implicit solvers' CFL number, `dt <= cfl h / v_max` (h the support radius).
pub const SOLVER_CFL: f64 = 0.2;
/// The implicit solvers' largest step (s).
pub const SOLVER_MAX_DT: f64 = 5e-3;

/// [`block_scene(dim, n)`](block_scene) stepped by `solver`: unchanged for WCSPH; for IISPH
/// and DFSPH the settings of the module documentation.
///
/// ```
/// use sph_core::{PressureSolver, TimeStep};
/// let scene = sph_bench::solver_block::solver_block_scene(2, 4, PressureSolver::Dfsph);
/// assert_eq!(scene.params.solver, PressureSolver::Dfsph);
/// assert_eq!(scene.params.pressure_solve.density_tolerance, 1e-3);
/// assert!(matches!(scene.params.time_step, TimeStep::Adaptive { max_dt, .. } if max_dt == 5e-3));
/// let wcsph = sph_bench::solver_block::solver_block_scene(2, 4, PressureSolver::Wcsph);
/// assert_eq!(wcsph, sph_bench::block_scene(2, 4));
/// ```
pub fn solver_block_scene(dim: usize, n: usize, solver: PressureSolver) -> Scene {
    let mut scene = block_scene(dim, n);
    if solver.is_implicit() {
        let params = &mut scene.params;
        params.solver = solver;
        params.cfl = SOLVER_CFL;
        params.time_step = TimeStep::Adaptive {
            max_dt: SOLVER_MAX_DT,
            min_dt: None,
        };
        params.pressure_solve = PressureSolve {
            density_tolerance: SOLVER_TOLERANCE,
            divergence_tolerance: SOLVER_TOLERANCE,
            on_non_convergence: OnNonConvergence::Warn,
            ..PressureSolve::default()
        };
    }
    scene
}

/// The name of our run with `solver` in the bench's tables: `ours` for WCSPH (the name the
/// collapse measure had before the implicit solvers), `ours-iisph`, `ours-dfsph`.
///
/// ```
/// use sph_core::PressureSolver;
/// use sph_bench::solver_block::ours;
/// assert_eq!(ours(PressureSolver::Wcsph), "ours");
/// assert_eq!(ours(PressureSolver::Dfsph), "ours-dfsph");
/// ```
pub fn ours(solver: PressureSolver) -> String {
    match solver {
        PressureSolver::Wcsph => "ours".into(),
        implicit => format!("ours-{implicit}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::Solver;
    use sph_core::glam::DVec2;

    #[test]
    fn the_implicit_blocks_validate_and_step_at_the_flow_bound() {
        for solver in [PressureSolver::Iisph, PressureSolver::Dfsph] {
            let scene = solver_block_scene(2, 6, solver);
            let params = scene.run_params();
            let mut particles = scene.build::<DVec2>().unwrap();
            let mut stepper = Solver::<DVec2>::new(&params).unwrap();
            let report = stepper.step(&mut particles, &params).unwrap();
            // At rest the flow bound is infinite: the first step is max_dt, about 10 times
            // WCSPH's acoustic 0.2 h / c = 5.2e-4 s at c = 10 sqrt(2 g 0.12 m) = 15.3 m/s.
            assert_eq!(report.dt, SOLVER_MAX_DT, "{solver}");
            assert!(report.solve.is_some(), "{solver}: no solve report");
        }
        // Control: the WCSPH block's first step is that acoustic bound, below max_dt / 5.
        let scene = solver_block_scene(2, 6, PressureSolver::Wcsph);
        let params = scene.run_params();
        let mut particles = scene.build::<DVec2>().unwrap();
        let report = Solver::<DVec2>::new(&params)
            .unwrap()
            .step(&mut particles, &params)
            .unwrap();
        assert!(
            report.dt < 0.2 * SOLVER_MAX_DT && report.solve.is_none(),
            "{report:?}"
        );
    }
}
