//! Implicit incompressible pressure solvers beside WCSPH's equation of state: IISPH (Ihmsen
//! et al. 2014) and DFSPH (Bender & Koschier 2015, 2017), on the same neighbour lists,
//! kernels, walls and viscosity as the explicit step.
//!
//! Both solvers find a pressure field that makes the next step's predicted density rho0 (and
//! DFSPH also its velocity divergence zero), instead of computing pressure from an equation
//! of state. They share two passes over the step's [`PairLists`](crate::passes::PairLists):
//!
//! - the **density rate** of a vector field u, `R_i(u) = sum_j m_j (u_i - u_j) . gradW_ij`
//!   (the continuity equation's `D rho_i/Dt` for u = v; walls have u = 0), and
//! - the **pressure acceleration** of the form under test ([`PairPressure`]),
//!   `a_i = -sum_j m_j C_ij gradW_ij`,
//!
//! both with the kernel set's pressure-gradient kernel, so that the solve's operator is the
//! divergence of the same gradient the step applies. The summed density uses the density
//! kernel, as in WCSPH.
//!
//! **Walls.** The wall particles are the same full layers as in WCSPH (one support radius,
//! on the fluid's lattice, with the fluid's mass), so they enter the summed density as
//! `m_w W`, and a near-wall particle's density is complete without Akinci's boundary volumes
//! (the wall masses play the part of Akinci's `psi_b = rho0 V_b`). They carry Adami's
//! extrapolated pressure, as in WCSPH ([`crate::boundary`]; S. Adami, X. Y. Hu, N. A. Adams,
//! J. Comput. Phys. 231 (2012), eq. 27):
//!
//! `p_w = (sum_f p_f W_wf + g . sum_f rho_f (x_w - x_f) W_wf) / sum_f W_wf`,
//!
//! clamped at 0 like the fluid's, with `rho_w = rho0` (Adami's `rho(p_w)` of an infinitely
//! stiff fluid), and the pressure force between fluid particle i and wall w is the form's
//! full pair term `C(p_i, rho_i; p_w, rho0)`. The wall pressure is affine in the fluid's,
//! `p_w = sum_f beta_wf p_f + h_w` with `beta_wf = W_wf / sum_f W_wf` and a hydrostatic term
//! `h_w` of the positions and densities alone, so the solves keep the fluid's pressures as
//! their only unknowns: after every sweep each wetted wall's pressure is extrapolated again
//! from the fluid's new pressures (one pass over the wetted walls' list, [`walls`]); the
//! share of p_i in it enters i's diagonal (below), and `h_w` acts as part of the right-hand
//! side (it is in the pressure acceleration of every sweep, so in the residual the sweep
//! reduces). DFSPH's divergence solve extrapolates without `h_w`: gravity is balanced by the
//! density solve's pressure, and the divergence pressure only corrects the velocities that
//! solve left. Band et al. ("Pressure boundaries for implicit incompressible SPH", ACM TOG
//! 37(2), 2018) also give IISPH's boundary samples a pressure inside the solve, as further
//! unknowns of an extended pressure equation; Adami's extrapolation needs none.
//!
//! The walls' pressures were first mirrored from the fluid particle (`p_w = p_i`,
//! `rho_w = rho_i`), which is not a constraint force: a 2D column at rest at a 1 ms step
//! gained energy from it (IISPH reached 0.88 m/s at t = 0.68 s, DFSPH 0.62 m/s). Then the
//! walls carried no pressure of their own, the pair term from i's own pressure only,
//! `C(p_i, rho_i; 0, rho_i)` (Akinci et al. 2012, "Versatile rigid-fluid coupling for
//! incompressible SPH", eq. 9; SPlisHSPlasH's factor 1): a constraint force, but with only
//! half the pair term at the floor the first fluid layer carried the column at 1.7 times its
//! hydrostatic pressure and settled 0.2 dx above the floor instead of 0.5 dx, the solvers
//! check's column never settled, and its pressure error within h of the floor was 0.65 to
//! 0.74 (2D, H/dx = 40; WCSPH's 0.155). With Adami's walls the column settles with 0.147 to
//! 0.151 there, its floor walls and first layer hold `rho0 g (H - y)` within the lattice's
//! error (the tests of [`walls`]), and at the 1 ms step it stays calmer than with either
//! earlier term: at most 0.15 m/s (IISPH) and 0.12 m/s (DFSPH) in 0.7 s, against 0.38 m/s
//! with Akinci's.
//!
//! **The diagonal.** A pressure p_i alone changes particle i's velocity by
//! `-dt p_i e_i`, `e_i = sum_j m_j c_ij gradW_ij` (walls included), and each fluid
//! neighbour's by `+dt m_i c_ji p_i gradW_ij`, where `c_ij = dC_ij/dp_i` and
//! `c_ji = dC_ji/dp_i` (form A: both `1/rho_i^2`). It also raises the pressure of each wall
//! neighbour w by `beta_wi p_i`, which changes i's velocity by
//! `-dt beta_wi m_w c'_iw p_i gradW_iw` and that of each fluid particle j beside the same
//! wall by `-dt beta_wi m_w c'_jw p_i gradW_jw`, with `c'_jw = dC_jw/dp_w` (form A:
//! `1/rho0^2`). So its own density rate changes by `-dt D_i p_i` with
//!
//! `D_i = e_i . g_i + m_i sum_fluid m_j c_ji |gradW_ij|^2
//!        + g_i . sum_w beta_wi m_w c'_iw gradW_iw
//!        - sum_w beta_wi m_w sum_{fluid j != i} m_j c'_jw gradW_ij . gradW_jw`,
//!
//! `g_i = sum_j m_j gradW_ij`. The first two terms are DFSPH's factor (`alpha_i =
//! 1/(rho_i D_i)` for form A; Bender & Koschier 2017, eq. 8) and IISPH's diagonal (`a_ii =
//! -dt^2 D_i`; Ihmsen et al. 2014, eq. 12), derived once for any pairing: the pressure-sum
//! pairing (`c_ij = 1/(rho_i rho_j)`) is as well defined as form A, and the checks measure
//! the difference. The last two are the walls' part (up to 16 % of `D_i` beside a wall in
//! 2D, 27 % in 3D; the tests of `passes` measure the whole). The clamp of `p_w` at 0 is left
//! out of the diagonal.
//!
//! **Errors.** The density error is the mean over the fluid of
//! `max(0, rho_pred - rho0)/rho0`: compression only, since a free surface may expand
//! (SPlisHSPlasH's measure). The divergence error is the density change one step of the
//! remaining divergence would give, the mean of `dt max(0, R_i(v))/rho0`. Means are summed
//! in fixed chunks, so they are the same for any number of threads.
//!
//! **Warm start.** The density solves (IISPH's, DFSPH's first) start from half the previous
//! step's pressure (Ihmsen et al. 2014, section 3.3; SPlisHSPlasH's DFSPH likewise, on the
//! particles whose predicted density is above rho0). More of it would hold a deep column in
//! fewer iterations, but carries the pressure's particle-scale noise from step to step: from
//! the whole previous pressure (on the particles predicted within the tolerance of rho0 or
//! above it, and with DFSPH's increments allowed to lower it) a 2D column at rest at a 1 ms
//! step reached 0.40 m/s with IISPH in 0.7 s, against 0.15 m/s from half, and 0.47 m/s with
//! DFSPH (its divergence solve started from zero; 0.37 m/s so from half).
//!
//! DFSPH's divergence solve starts from half its previous pressure only on the particles
//! whose summed density is at least `rho0 (1 - eta)`, eta the density tolerance (at rest
//! density to the density solve's accuracy), and from zero elsewhere. Its pressure is a
//! Lagrange multiplier that grows as `1/|gradW|` for a particle whose only neighbours are at
//! the edge of its support, and applied again in the next step, when the particle has come
//! closer, it throws the particle off: in the 2D Lobovsky dam break at dx = 5 mm a spray
//! particle running up the far wall at 7 m/s with one wall neighbour at 0.99 h got a
//! divergence pressure whose half, applied at 0.97 h where the Wendland gradient is 26 times
//! larger, turned its 0.7 m/s towards the wall into 16 m/s away from it (t = 0.73 s, the
//! run's blow-up; with no divergence solve in that step it keeps its 7 m/s). The solvers
//! check's example dam break, which blew up with the pressure-sum pairing (t = 0.16 s) and,
//! with Adami's walls and this warm start everywhere, with both pairings (t = 0.28 and
//! 0.43 s), runs to its end with the condition. A particle with so few neighbours has a
//! density far below rho0 (that one 537 kg/m^2, of rho0 = 1000), so the condition leaves it
//! out; SPlisHSPlasH instead leaves every particle with fewer than 7 neighbours (2D; 20 in
//! 3D) out of the divergence solve itself, where here the solve still acts on every
//! particle. Started from zero everywhere the solve was as safe, but a 2D column at rest at
//! a 1 ms step then reached 0.37 m/s (DFSPH), against 0.12 m/s with the condition (0.09 m/s
//! warm-started everywhere). The solvers check's dam breaks take 1.04 (2D) and 2.40 (3D)
//! divergence iterations per step with it, against 1.03 and 1.60 warm-started everywhere.

mod dfsph;
mod iisph;
mod passes;
mod walls;

pub use passes::ImplicitPasses;

use crate::forces::{ForcePasses, gravity};
use crate::params::{Params, PressureSolver};
use crate::pressure::{
    DensityWeightedPair, MeanPressurePair, NonConservativePair, PairPressure, PressureSumPair,
};
use crate::{Particles, PressureForm, Vector};
use sph_kernels::{KernelSet, KernelSetVisitor};

/// Which solve of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveKind {
    /// The constant-density solve (IISPH's, DFSPH's first).
    Density,
    /// DFSPH's divergence-free solve.
    Divergence,
}

impl std::fmt::Display for SolveKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SolveKind::Density => "density",
            SolveKind::Divergence => "divergence",
        })
    }
}

/// What one step's implicit solves did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveReport {
    /// Iterations of the density solve.
    pub iterations: u32,
    /// The mean predicted compression it left.
    pub density_error: f64,
    /// Iterations of DFSPH's divergence solve (0 for IISPH).
    pub divergence_iterations: u32,
    /// The mean density change per step its remaining divergence implies (0 for IISPH).
    pub divergence_error: f64,
    /// Whether both solves reached their tolerances.
    pub converged: bool,
}

/// What the solver asks of the implicit passes, run for one kernel set and pressure form.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stage {
    /// Densities, `1/rho` and the diagonal at the current positions and lists.
    Prepare,
    /// Gravity and viscosity into the accelerations.
    NonPressure,
    /// The density solve of a step of `dt` (IISPH's, DFSPH's constant-density solve).
    Density(f64),
    /// DFSPH's divergence-free solve of a step of `dt`.
    Divergence(f64),
}

/// One [`Stage`], monomorphised per kernel set and pressure form.
pub(crate) struct Implicit<'a, V> {
    pub(crate) implicit: &'a mut ImplicitPasses<V>,
    pub(crate) forces: &'a mut ForcePasses<V>,
    pub(crate) particles: &'a mut Particles<V>,
    pub(crate) params: &'a Params,
    pub(crate) stage: Stage,
}

impl<V: Vector> KernelSetVisitor<V> for Implicit<'_, V> {
    /// Iterations and the mean error left (zeros for the stages that do not solve).
    type Output = (u32, f64);
    fn visit<S: KernelSet<V>>(self, set: S) -> (u32, f64) {
        match self.params.pressure_form {
            PressureForm::DensityWeighted => self.run(&set, DensityWeightedPair),
            PressureForm::MeanPressure => self.run(&set, MeanPressurePair),
            PressureForm::PressureSum => self.run(&set, PressureSumPair),
            PressureForm::NonConservative => self.run(&set, NonConservativePair),
        }
    }
}

impl<V: Vector> Implicit<'_, V> {
    fn run<S: KernelSet<V>, P: PairPressure>(self, set: &S, form: P) -> (u32, f64) {
        let Implicit {
            implicit,
            forces,
            particles,
            params,
            stage,
        } = self;
        if let Stage::NonPressure = stage {
            forces.non_pressure_accelerations(set, particles, params);
            return (0, 0.0);
        }
        let lists = forces.lists();
        let (list, k) = (&lists.fluid, &set.pressure());
        let walls = walls::Walls {
            list: &lists.walls,
            kernel: set.density(),
            treatment: params.walls,
            h: params.h,
            gravity: gravity::<V>(params),
            rho0: params.rho0,
        };
        match stage {
            Stage::Prepare => {
                forces.density(&set.density(), particles);
                implicit.prepare(list, &walls, k, form, particles);
                (0, 0.0)
            }
            Stage::NonPressure => (0, 0.0),
            Stage::Density(dt) => match params.solver {
                PressureSolver::Iisph => {
                    iisph::solve(implicit, list, &walls, k, form, particles, params, dt)
                }
                _ => {
                    let mut total = std::mem::take(&mut particles.pressure);
                    let solve = dfsph::Solve::density(params);
                    let outcome = dfsph::solve(
                        implicit, list, &walls, k, form, particles, params, dt, solve, &mut total,
                    );
                    particles.pressure = total;
                    outcome
                }
            },
            Stage::Divergence(dt) => {
                let mut total = std::mem::take(&mut implicit.divergence_pressure);
                let solve = dfsph::Solve::divergence(params);
                let outcome = dfsph::solve(
                    implicit, list, &walls, k, form, particles, params, dt, solve, &mut total,
                );
                implicit.divergence_pressure = total;
                outcome
            }
        }
    }
}
