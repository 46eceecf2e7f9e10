//! Adami's wall pressure inside the implicit solves (see the [module documentation](super)):
//! after every sweep, each wetted wall's pressure is extrapolated from its fluid
//! neighbours' current pressures with the hydrostatic term, as WCSPH does once per step
//! (Adami et al. 2012, eq. 27, or its first-order fit, [`WallTreatment`]), and the part of
//! it that a fluid particle's own pressure makes enters that particle's diagonal. Either
//! extrapolation is a fixed weighted sum `p_w = sum_f beta_wf q_f` while the positions do
//! not move ([`WallWeights`]), so the weights are found once per step.

use crate::Vector;
use crate::boundary::{WallFit, WallWeights, wall_value};
use crate::neighbour_list::NeighbourList;
use crate::params::WallTreatment;
use crate::pressure::PairPressure;
use crate::{Kind, Particles};
use sph_kernels::Kernel;

/// What the wall passes read: the wetted walls' list (`lists.walls`), the density kernel of
/// the extrapolation's weights, the extrapolation, gravity and the walls' density rho0.
#[derive(Debug, Clone, Copy)]
pub(super) struct Walls<'a, V, W> {
    /// The fluid neighbours of each wetted wall, one slot per wall.
    pub(super) list: &'a NeighbourList<V>,
    /// The kernel of the weights `W_wf` (the density kernel, as WCSPH's wall pass).
    pub(super) kernel: W,
    /// The extrapolation.
    pub(super) treatment: WallTreatment,
    /// The support radius h, which scales the fit's basis.
    pub(super) h: f64,
    /// The gravity vector of the hydrostatic term.
    pub(super) gravity: V,
    /// The walls' density: an incompressible wall has `rho_w = rho0` (Adami's `rho(p_w)` of
    /// an infinitely stiff equation of state).
    pub(super) rho0: f64,
}

/// Whether an extrapolation adds Adami's hydrostatic term: the density solve's pressure
/// balances gravity, so its walls continue the hydrostatic profile; DFSPH's divergence
/// pressure is a correction of a velocity field gravity has already acted on, so its walls
/// carry the fluid's pressure alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Hydrostatic {
    /// `p_w = sum_f beta_wf (p_f + rho_f g . (x_w - x_f))`.
    With,
    /// `p_w = sum_f beta_wf p_f`.
    Without,
}

/// The walls' scratch, per wetted wall slot. Sized for every wall particle on the first
/// step, so that a flow wetting more walls allocates nothing.
#[derive(Debug, Clone, Default)]
pub(super) struct WallPressures {
    /// The extrapolation's weights `beta_wf` of each wetted wall.
    weights: Vec<WallWeights>,
    /// `[p_w, dp_w]`: the pressure of the last update, and how much that update changed it.
    state: Vec<[f64; 2]>,
    /// Tests only: walls that carry no pressure of their own (every `p_w = 0`, no walls'
    /// part of the diagonal), the wall term the solvers had before Adami's (Akinci et al.
    /// 2012, factor 1), for the controls of the wall tests.
    #[cfg(test)]
    pub(super) silent: bool,
}

impl WallPressures {
    /// The extrapolation's weights of every wetted wall at the current positions, and every
    /// wall's pressure 0 (nothing applied yet).
    pub(super) fn prepare<V: Vector, W: Kernel<V>>(
        &mut self,
        walls: &Walls<'_, V, W>,
        particles: &Particles<V>,
    ) {
        let (room, len) = (particles.len() - particles.fluid_count(), walls.list.len());
        self.weights
            .reserve_exact(room.saturating_sub(self.weights.len()));
        self.weights.resize(len, WallWeights::default());
        self.state
            .reserve_exact(room.saturating_sub(self.state.len()));
        self.state.resize(len, [0.0; 2]);
        let list = walls.list;
        list.par_gather(&mut self.weights, |slot, weights| {
            let mut fit = WallFit::new::<V>(walls.h);
            list.for_each_neighbour(slot, |_, r_wf, r2| {
                fit.add(r_wf, walls.kernel.w(r2.sqrt()), 0.0);
            });
            *weights = fit.weights(walls.treatment);
        });
        self.reset();
    }

    /// Every wall's pressure back to 0, at the start of a solve that applies its pressure
    /// in increments (DFSPH).
    pub(super) fn reset(&mut self) {
        self.state.fill([0.0; 2]);
    }

    /// Extrapolates every wetted wall's pressure from the fluid pressures `pressure(f)`,
    /// clamped at 0 like the fluid's (a wall does not pull the fluid onto it), and the change
    /// from the last update.
    pub(super) fn update<V: Vector, W: Kernel<V>>(
        &mut self,
        walls: &Walls<'_, V, W>,
        density: &[f64],
        hydrostatic: Hydrostatic,
        pressure: impl Fn(usize) -> f64 + Sync,
    ) {
        let g = match hydrostatic {
            Hydrostatic::With => walls.gravity,
            Hydrostatic::Without => V::ZERO,
        };
        #[cfg(test)]
        if self.silent {
            return;
        }
        let list = walls.list;
        let weights = &self.weights;
        list.par_gather(&mut self.state, |slot, state| {
            let mut p_w = 0.0;
            list.for_each_neighbour(slot, |f, r_wf, r2| {
                let beta = weights[slot].beta(r_wf, walls.kernel.w(r2.sqrt()));
                p_w += beta * wall_value(pressure(f), density[f], r_wf, g);
            });
            let p_w = p_w.max(0.0);
            *state = [p_w, p_w - state[0]];
        });
    }

    /// Writes the walls' pressure factors `F(p_w, rho0)` into `factors` (the pressure of the
    /// last update, or with `increments` its change, for a solve that applies increments).
    pub(super) fn scatter<V: Vector, W: Kernel<V>>(
        &self,
        walls: &Walls<'_, V, W>,
        form: impl PairPressure,
        increments: bool,
        factors: &mut [[f64; 2]],
    ) {
        let column = usize::from(increments);
        for (&w, state) in walls.list.owners().iter().zip(&self.state) {
            factors[w as usize][0] = form.factor(state[column], walls.rho0);
        }
    }

    /// The walls' pressures of the last update into `pressure` (0 for a dry wall); fluid
    /// entries are left alone.
    pub(super) fn write_pressures<V: Vector, W: Kernel<V>>(
        &self,
        walls: &Walls<'_, V, W>,
        kind: &[Kind],
        pressure: &mut [f64],
    ) {
        for (p, &kind) in pressure.iter_mut().zip(kind) {
            if kind == Kind::Wall {
                *p = 0.0;
            }
        }
        for (&w, state) in walls.list.owners().iter().zip(&self.state) {
            pressure[w as usize] = state[0];
        }
    }

    /// The walls' part of fluid particle i's diagonal `D_i` (see the [module
    /// documentation](super)): with `beta_wi` the share of p_i in the pressure of each wall
    /// neighbour w (`W_wi / sum_f W_wf` for Adami's mean) and `c'_jw = dC_jw/dp_w`,
    ///
    /// `g_i . sum_w m_w c'_iw beta_wi gradW_iw
    ///  - sum_w beta_wi m_w sum_{fluid j != i} m_j c'_jw gradW_ij . gradW_jw`,
    ///
    /// the first from i's own acceleration, the second from its fluid neighbours' (j runs
    /// over the wall's fluid neighbours; `gradW_ij` is 0 for those beyond i's support).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn diagonal<V: Vector, K: Kernel<V>, W: Kernel<V>, P: PairPressure>(
        &self,
        walls: &Walls<'_, V, W>,
        fluid: &NeighbourList<V>,
        k: &K,
        form: P,
        mass: &[f64],
        kind: &[Kind],
        factors: &[[f64; 2]],
        i: usize,
        g_i: V,
    ) -> f64 {
        #[cfg(test)]
        if self.silent {
            return 0.0;
        }
        let inv_w = 1.0 / walls.rho0;
        let unit_w = form.factor(1.0, walls.rho0);
        let c_iw = form.coefficient(0.0, factors[i][1], unit_w, inv_w);
        let x_i = fluid.position(i);
        let (mut own, mut neighbours) = (V::ZERO, 0.0);
        fluid.for_each_neighbour(i, |w, r_iw, r2| {
            if kind[w] != Kind::Wall {
                return;
            }
            let slot = walls
                .list
                .owners()
                .binary_search(&(w as u32))
                .expect("a wall beside a fluid particle is wetted");
            let beta = self.weights[slot].beta(-r_iw, walls.kernel.w(r2.sqrt()));
            own += k.grad_w_at(r_iw, r2.sqrt()) * (mass[w] * c_iw * beta);
            walls.list.for_each_neighbour(slot, |j, r_wj, r2_wj| {
                if j == i {
                    return;
                }
                let r_ij = fluid.separation(x_i, j);
                let grad_ij = k.grad_w_at(r_ij, r_ij.length());
                let grad_jw = -k.grad_w_at(r_wj, r2_wj.sqrt());
                let c_jw = form.coefficient(0.0, factors[j][1], unit_w, inv_w);
                neighbours += mass[j] * c_jw * grad_ij.dot(grad_jw) * (beta * mass[w]);
            });
        });
        g_i.dot(own) - neighbours
    }
}

#[cfg(test)]
mod tests {
    use crate::lattice::{gradient_moment, lattice_sum};
    use crate::{Kind, PressureSolver, Scene, Solver, WallTreatment};
    use glam::DVec2;
    use sph_kernels::{CubicSpline, Kernel};

    /// The column's spacing, support radius, width and height (m).
    const DX: f64 = 0.01;
    const H: f64 = 0.02;
    const WIDTH: f64 = 0.15;
    const HEIGHT: f64 = 0.25;
    /// The averaging window starts here (s); the run ends at 1 s.
    const SETTLED: f64 = 0.5;

    /// A 2D column of water at rest in its tank, 15 x 25 particles (the column of
    /// `tests/integration/incompressible.rs`): cubic spline at h = 2 dx, lattice mass, artificial
    /// viscosity alpha = 0.05, symplectic Euler at an adaptive step of at most 2 ms, the
    /// default tolerance 1e-3 with up to 1000 iterations (the first solve that builds the
    /// hydrostatic pressure needs more than 100).
    fn column(solver: PressureSolver, walls: WallTreatment) -> Scene {
        Scene::from_toml_str(&format!(
            r#"
            dim = 2
            spacing = {DX}
            mass = "lattice"
            end_time = 1.0
            [geometry]
            kind = "column"
            width = [{WIDTH}]
            height = {HEIGHT}
            [params]
            solver = "{solver}"
            walls = "{walls}"
            h = {H}
            rho0 = 1000.0
            sound_speed = 20.0
            kernel_set = "cubic"
            gravity = 9.81
            viscosity = {{ kind = "artificial", alpha = 0.05, beta = 0.0 }}
            time_step = {{ kind = "adaptive", max_dt = 2e-3 }}
            integrator = "symplectic-euler"
            pressure_solve = {{ max_iterations = 1000 }}
            "#
        ))
        .unwrap()
    }

    /// `[walls, fluid]`: the mean of `p - rho0 g (H - y)` over the floor's first wall layer
    /// (`-dx < y < 0`) and over the first fluid layer (`0 < y < dx`), both at least h from
    /// the side walls, over `rho0 g H`, time-averaged over every step from [`SETTLED`] to the
    /// end; with `silent` walls, the wall term the solvers had before (walls without
    /// pressure of their own).
    fn floor_errors(solver: PressureSolver, walls: WallTreatment, silent: bool) -> [f64; 2] {
        let scene = column(solver, walls);
        let params = scene.run_params();
        let mut particles = scene.build::<DVec2>().unwrap();
        let mut stepper = Solver::<DVec2>::new(&params).unwrap();
        if silent {
            stepper.silence_walls();
        }
        let (rho_g, scale) = (
            params.rho0 * params.gravity,
            params.rho0 * params.gravity * HEIGHT,
        );
        let (mut sums, mut samples) = ([0.0; 2], 0);
        while stepper.time() < scene.end_time {
            stepper.step(&mut particles, &params).unwrap();
            if stepper.time() < SETTLED {
                continue;
            }
            let mut layers = [[0.0; 2]; 2];
            for i in 0..particles.len() {
                let x = particles.position[i];
                let layer = match particles.kind[i] {
                    Kind::Wall if (-DX..0.0).contains(&x.y) => 0,
                    Kind::Fluid if x.y < DX => 1,
                    _ => continue,
                };
                if (H..WIDTH - H).contains(&x.x) {
                    let error = particles.pressure[i] - rho_g * (HEIGHT - x.y);
                    layers[layer][0] += error / scale;
                    layers[layer][1] += 1.0;
                }
            }
            for (sum, [error, count]) in sums.iter_mut().zip(layers) {
                *sum += error / count;
            }
            samples += 1;
        }
        sums.map(|sum| sum / samples as f64)
    }

    /// The walls hold the column at its hydrostatic pressure: in a 2D column at rest, both
    /// solvers with either wall treatment, the floor's wall layer and the first fluid layer have `rho0 g (H - y)`
    /// within `|1 - S/mu| + dx/H + eta` of `rho0 g H` (5.3 %), from three sources:
    /// - the lattice: on a lattice of volumes `dx^D/S` (lattice mass, S the density
    ///   kernel's lattice sum) the pressure acceleration of a linear pressure is `mu/S` of
    ///   `-grad p/rho` (mu the pressure kernel's lattice gradient moment; `sum_j V_j gradW_ij
    ///   = 0` on a lattice), so the settled column holds `grad p = rho0 g S/mu` and its floor
    ///   pressure is off by `|1 - S/mu| rho0 g H` (1.2 % for the cubic spline at h = 2 dx);
    /// - the free surface: the top layer, whose summed density is short of rho0, carries no
    ///   pressure (the solves clamp it at 0), where the continuum has `rho0 g dx/2` at its
    ///   centre: the profile shifts by up to one layer's weight, `rho0 g dx` (dx/H = 4 %);
    /// - the tolerance: a mean compression of at most eta = 1e-3 lowers the column by at
    ///   most `eta H`, and its pressure by `eta rho0 g H` (0.1 %).
    ///
    /// Measured with Adami's walls: IISPH +0.05 % (walls) and +1.0 % (fluid), DFSPH -2.3 % and
    /// -2.3 %; with the first-order walls IISPH -0.3 % and +0.5 %, DFSPH +1.8 % and +1.8 %.
    /// Control: with walls that carry no pressure of their own (the term the solvers had
    /// before, Akinci et al. 2012, factor 1) the wall layer is at 0, an error of
    /// `-(1 + dx/(2H))` = -102 %, and the first fluid layer carries the column at 1.7 times
    /// its hydrostatic pressure (+70 % IISPH, +72 % DFSPH), over ten times the bound.
    #[test]
    fn the_walls_hold_a_column_at_its_hydrostatic_pressure() {
        let k = CubicSpline::<DVec2>::new(H);
        let lattice = 1.0 - lattice_sum(&k, DX) / gradient_moment(&k, DX);
        let bound = lattice.abs() + DX / HEIGHT + 1e-3;
        for solver in [PressureSolver::Iisph, PressureSolver::Dfsph] {
            for treatment in WallTreatment::ALL {
                let [walls, fluid] = floor_errors(solver, treatment, false);
                eprintln!(
                    "{solver} {treatment}: walls {walls:+.4}, first layer {fluid:+.4}, bound \
                     {bound:.4}"
                );
                assert!(
                    walls.abs() < bound && fluid.abs() < bound,
                    "{solver} {treatment}: the floor's walls are off rho0 g (H - y) by \
                     {walls:+.4} of rho0 g H, the first fluid layer by {fluid:+.4}, beyond \
                     the bound {bound:.4}"
                );
            }
            let [walls, fluid] = floor_errors(solver, WallTreatment::Adami, true);
            eprintln!("control, {solver}: walls {walls:+.4}, first layer {fluid:+.4}");
            assert!(
                walls.abs() > 10.0 * bound && fluid.abs() > 10.0 * bound,
                "control, {solver}: with walls without pressure the floor's walls are off by \
                 only {walls:+.4}, the first fluid layer by {fluid:+.4}"
            );
        }
    }
}
