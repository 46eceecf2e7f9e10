//! How a step finds its pressure (`solver` and `pressure_solve` in `[params]`): WCSPH's
//! equation of state or an implicit solve, and the implicit solves' tolerances and
//! iteration limits. The solvers are in [`incompressible`](crate::incompressible).

use serde::{Deserialize, Serialize};

/// How a step finds its pressure.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureSolver {
    /// Weakly compressible SPH: pressure from the equation of state, walls by Adami's
    /// extrapolation, an explicit step bounded by the sound speed.
    #[default]
    Wcsph,
    /// Implicit incompressible SPH (M. Ihmsen, J. Cornelis, B. Solenthaler, C. Horvath,
    /// M. Teschner, "Implicit incompressible SPH", IEEE TVCG 20 (2014)): a pressure Poisson
    /// equation from the predicted density, solved by relaxed Jacobi.
    Iisph,
    /// Divergence-free SPH (J. Bender, D. Koschier, "Divergence-free smoothed particle
    /// hydrodynamics", SCA 2015, and "Divergence-free SPH for incompressible and viscous
    /// fluids", IEEE TVCG 23 (2017)): a constant-density solve and a divergence-free solve
    /// with DFSPH's factor, each warm-started (the divergence solve where the density is at
    /// rho0).
    Dfsph,
}

impl PressureSolver {
    /// Every solver, in report order.
    pub const ALL: [PressureSolver; 3] = [
        PressureSolver::Wcsph,
        PressureSolver::Iisph,
        PressureSolver::Dfsph,
    ];

    /// The name used in scene files and reports.
    pub const fn as_str(self) -> &'static str {
        match self {
            PressureSolver::Wcsph => "wcsph",
            PressureSolver::Iisph => "iisph",
            PressureSolver::Dfsph => "dfsph",
        }
    }

    /// Whether the pressure comes from an implicit solve (the time step is then bounded by
    /// the flow speed, not the sound speed).
    pub const fn is_implicit(self) -> bool {
        !matches!(self, PressureSolver::Wcsph)
    }
}

impl std::fmt::Display for PressureSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for PressureSolver {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| format!("unknown solver '{s}': use wcsph, iisph or dfsph"))
    }
}

/// What a step does when a solve reaches its iteration limit above its tolerance.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnNonConvergence {
    /// Stop with [`StepError::PressureSolve`](crate::StepError::PressureSolve).
    #[default]
    Error,
    /// Go on, and report the step as not converged
    /// ([`SolveReport::converged`](crate::SolveReport::converged)).
    Warn,
}

/// The most iterations a solve may be given (`pressure_solve.max_iterations` and
/// `max_divergence_iterations`): a solve that has not converged in 10^4 Jacobi sweeps (100
/// times the default cap) will not, and a step with 10^4 sweeps of 10^5 particles already
/// takes minutes on two cores.
pub const MAX_SOLVE_ITERATIONS: u32 = 10_000;

/// The implicit solvers' settings, `pressure_solve = { ... }` in a scene's `[params]`; the
/// defaults are SPlisHSPlasH's shipped dam-break settings (0.1 % on both errors, 2 to 100
/// iterations of the density solve, 1 to 100 of the divergence solve).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PressureSolve {
    /// The largest mean predicted compression `max(0, rho/rho0 - 1)` a density solve may
    /// leave.
    pub density_tolerance: f64,
    /// DFSPH: the largest mean density change per step, `dt max(0, D rho/Dt)/rho0`, the
    /// divergence solve may leave.
    pub divergence_tolerance: f64,
    /// Iterations a density solve takes at least (2: one pass cannot measure its own effect
    /// on the neighbours).
    pub min_iterations: u32,
    /// Iterations a density solve takes at most.
    pub max_iterations: u32,
    /// DFSPH: iterations the divergence solve takes at most (at least 1; 0 turns it off:
    /// the step then reports the divergence error it leaves, and does not count it as
    /// unconverged).
    pub max_divergence_iterations: u32,
    /// The Jacobi relaxation omega in (0, 1], default 0.5 for both solvers: IISPH's
    /// (Ihmsen et al. 2014), and SPlisHSPlasH's for both DFSPH solves since 2022. DFSPH's
    /// paper update is omega = 1: with it the example 2D dam break blew up at t = 0.28 s (a
    /// spray particle at 274 m/s after the impact), with 0.5 it runs to its end.
    pub relaxation: f64,
    /// What a solve that does not converge does.
    pub on_non_convergence: OnNonConvergence,
}

impl Default for PressureSolve {
    fn default() -> Self {
        Self {
            density_tolerance: 1e-3,
            divergence_tolerance: 1e-3,
            min_iterations: 2,
            max_iterations: 100,
            max_divergence_iterations: 100,
            relaxation: 0.5,
            on_non_convergence: OnNonConvergence::Error,
        }
    }
}
