//! The passes both implicit solvers share (see the [module documentation](super)): the
//! density rate of a vector field, the pressure acceleration (walls with their extrapolated
//! pressures, [`super::walls`]), the diagonal, and the mean error of a sweep.

use super::walls::{WallPressures, Walls};
use crate::neighbour_list::{CHUNK, NeighbourList, par_each};
use crate::pressure::PairPressure;
use crate::{Kind, Particles, Vector};
use rayon::prelude::*;
use sph_kernels::Kernel;

/// The implicit solvers' per-particle scratch. Reaches its size on the first step; later
/// steps allocate nothing.
#[derive(Debug, Clone, Default)]
pub struct ImplicitPasses<V> {
    /// `[F_i, 1/rho_i]`: the pressure factor ([`PairPressure::factor`]) of the pressure the
    /// next acceleration pass applies, and the inverse density (a wall's: `F(p_w, rho0)` and
    /// `1/rho0`).
    pub(super) factors: Vec<[f64; 2]>,
    /// The wetted walls' extrapolated pressures.
    pub(super) walls: WallPressures,
    /// `D_i` of every fluid particle (0 for walls).
    pub(super) diagonal: Vec<f64>,
    /// `(value, error)` of each particle's last sweep: the pressure (IISPH) or pressure
    /// increment (DFSPH) it found, and its error term.
    pub(super) sweep: Vec<[f64; 2]>,
    /// IISPH: the density predicted from the non-pressure velocities.
    pub(super) predicted: Vec<f64>,
    /// IISPH: the pressure acceleration of the current pressures.
    pub(super) pressure_acceleration: Vec<V>,
    /// DFSPH: the divergence solve's pressure, the next step's warm start.
    pub(super) divergence_pressure: Vec<f64>,
    /// Scratch of a permutation of `divergence_pressure`.
    permuted: Vec<f64>,
    /// Tests only: the divergence solve warm-started on every particle, as before (for the
    /// control of the dam-break test).
    #[cfg(test)]
    warm_everywhere: bool,
    /// Sums of the errors of each chunk of [`CHUNK`] particles.
    chunk_sums: Vec<f64>,
}

impl<V: Vector> ImplicitPasses<V> {
    /// Reorders the stored pressures with the particles (`order` as in
    /// [`Particles::keep_only`], of the `len` particles before it).
    pub fn permute(&mut self, order: &[usize], len: usize) {
        if self.divergence_pressure.len() == len {
            self.permuted.clear();
            self.permuted
                .extend(order.iter().map(|&old| self.divergence_pressure[old]));
            std::mem::swap(&mut self.divergence_pressure, &mut self.permuted);
        }
    }

    /// Tests only: walls that carry no pressure of their own (see `WallPressures::silent`).
    #[cfg(test)]
    pub(crate) fn silence_walls(&mut self) {
        self.walls.silent = true;
    }

    /// Tests only: the divergence solve warm-started everywhere (see `warm_everywhere`).
    #[cfg(test)]
    pub(crate) fn warm_start_everywhere(&mut self) {
        self.warm_everywhere = true;
    }

    /// Whether the divergence solve's warm start applies to a particle of density `rho`:
    /// where its summed density is at least `rho0 (1 - eta)` (see the [module
    /// documentation](super)).
    pub(super) fn warm_divergence(&self, rho: f64, rho0: f64, eta: f64) -> bool {
        #[cfg(test)]
        if self.warm_everywhere {
            return true;
        }
        rho >= rho0 * (1.0 - eta)
    }

    /// `1/rho` of every particle (`1/rho0` for walls), the walls' extrapolation weights and
    /// `D_i` of every fluid particle, for the densities and lists of the current positions.
    pub(super) fn prepare<K: Kernel<V>, W: Kernel<V>, P: PairPressure>(
        &mut self,
        list: &NeighbourList<V>,
        walls: &Walls<'_, V, W>,
        k: &K,
        form: P,
        particles: &Particles<V>,
    ) {
        let n = particles.len();
        self.factors.resize(n, [0.0; 2]);
        self.diagonal.resize(n, 0.0);
        self.sweep.resize(n, [0.0; 2]);
        self.divergence_pressure.resize(n, 0.0);
        let Particles {
            mass,
            density,
            kind,
            ..
        } = particles;
        let inv_wall = 1.0 / walls.rho0;
        self.factors
            .par_iter_mut()
            .zip(density.par_iter())
            .zip(kind.par_iter())
            .for_each(|((f, &rho), &kind)| {
                *f = match kind {
                    Kind::Fluid => [0.0, 1.0 / rho],
                    Kind::Wall => [0.0, inv_wall],
                }
            });
        self.walls.prepare(walls, particles);
        let (factors, wall_pressures) = (&self.factors, &self.walls);
        list.par_gather(&mut self.diagonal, |i, d| {
            *d = if kind[i] == Kind::Fluid {
                let (fluid, g_i) = diagonal(list, k, form, mass, density, kind, factors, i);
                fluid + wall_pressures.diagonal(walls, list, k, form, mass, kind, factors, i, g_i)
            } else {
                0.0
            };
        });
    }

    /// The mean over `fluid` particles of the error terms of the last sweep (walls' are 0),
    /// summed in fixed chunks in index order: the same for any number of threads.
    pub(super) fn mean_error(&mut self, fluid: usize) -> f64 {
        self.sweep
            .par_chunks(CHUNK)
            .map(|chunk| chunk.iter().map(|s| s[1]).sum::<f64>())
            .collect_into_vec(&mut self.chunk_sums);
        self.chunk_sums.iter().sum::<f64>() / fluid.max(1) as f64
    }

    /// `v_i += dt a_i` and `acceleration_i += a_i` for the pressure acceleration `a_i` of the
    /// current factors (DFSPH's velocity correction).
    pub(super) fn kick_with_pressure<K: Kernel<V>, P: PairPressure>(
        &self,
        list: &NeighbourList<V>,
        k: &K,
        form: P,
        particles: &mut Particles<V>,
        dt: f64,
    ) {
        let Particles {
            velocity,
            acceleration,
            mass,
            kind,
            ..
        } = particles;
        let factors = &self.factors;
        list.par_gather2(velocity, acceleration, |i, v, a| {
            if kind[i] == Kind::Fluid {
                let a_p = pressure_acceleration(list, k, form, mass, factors, i);
                *v += a_p * dt;
                *a += a_p;
            }
        });
    }
}

/// Sets `factors[i][0]` of every fluid particle for the pressure `p_i = value(i)`
/// (`factors[i][1]` is `1/rho_i`); walls' are left alone.
pub(super) fn set_pressures<V: Vector>(
    factors: &mut [[f64; 2]],
    form: impl PairPressure,
    particles: &Particles<V>,
    value: impl Fn(usize) -> f64 + Sync,
) {
    let (density, kind) = (&particles.density, &particles.kind);
    par_each(factors, |i, f| {
        if kind[i] == Kind::Fluid {
            f[0] = form.factor(value(i), density[i]);
        }
    });
}

/// `R_i(u) = sum_j m_j (u_i - u_j) . gradW_ij`, with `u_j = 0` for a wall.
#[inline]
pub(super) fn density_rate<V: Vector, K: Kernel<V>>(
    list: &NeighbourList<V>,
    k: &K,
    mass: &[f64],
    kind: &[Kind],
    u: &[V],
    i: usize,
) -> f64 {
    let u_i = u[i];
    let mut rate = 0.0;
    list.for_each_neighbour(i, |j, r_ij, r2| {
        let u_j = if kind[j] == Kind::Fluid {
            u[j]
        } else {
            V::ZERO
        };
        rate += mass[j] * (u_i - u_j).dot(k.grad_w_at(r_ij, r2.sqrt()));
    });
    rate
}

/// `a_i = -sum_j m_j C_ij gradW_ij` from the factors, walls' included.
#[inline]
pub(super) fn pressure_acceleration<V: Vector, K: Kernel<V>, P: PairPressure>(
    list: &NeighbourList<V>,
    k: &K,
    form: P,
    mass: &[f64],
    factors: &[[f64; 2]],
    i: usize,
) -> V {
    let [f_i, inv_i] = factors[i];
    let mut a = V::ZERO;
    list.for_each_neighbour(i, |j, r_ij, r2| {
        let [f_j, inv_j] = factors[j];
        let grad = k.grad_w_at(r_ij, r2.sqrt());
        a -= grad * (mass[j] * form.coefficient(f_i, inv_i, f_j, inv_j));
    });
    a
}

/// The fluid part of `D_i`, `e_i . g_i + m_i sum_fluid m_j c_ji |gradW_ij|^2` (see the
/// [module documentation](super)), the coefficients `c` from the form at unit pressure, and
/// `g_i`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn diagonal<V: Vector, K: Kernel<V>, P: PairPressure>(
    list: &NeighbourList<V>,
    k: &K,
    form: P,
    mass: &[f64],
    density: &[f64],
    kind: &[Kind],
    factors: &[[f64; 2]],
    i: usize,
) -> (f64, V) {
    let inv_i = factors[i][1];
    let unit = form.factor(1.0, density[i]);
    let (mut e, mut g, mut squares) = (V::ZERO, V::ZERO, 0.0);
    list.for_each_neighbour(i, |j, r_ij, r2| {
        let grad = k.grad_w_at(r_ij, r2.sqrt());
        let weighted = grad * mass[j];
        let inv_j = factors[j][1];
        g += weighted;
        e += weighted * form.coefficient(unit, inv_i, 0.0, inv_j);
        if kind[j] == Kind::Fluid {
            squares += mass[j] * form.coefficient(0.0, inv_j, unit, inv_i) * grad.length_squared();
        }
    });
    (e.dot(g) + mass[i] * squares, g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::ForcePasses;
    use crate::incompressible::walls::Hydrostatic;
    use crate::neighbours::NeighbourGrid;
    use crate::pressure::{
        DensityWeightedPair, MeanPressurePair, NonConservativePair, PressureSumPair,
    };
    use crate::{PressureForm, Scene, WallTreatment};
    use glam::{DVec2, DVec3};
    use sph_kernels::{KernelSet, KernelSetVisitor};

    /// A small column in its tank (cubic spline, h = 2 dx, lattice mass): 8 x 6 fluid
    /// particles in 2D, 4 x 4 x 3 in 3D, with two layers of walls below and beside them.
    fn column<V: Vector>() -> (Particles<V>, f64) {
        let (width, dx) = if V::DIM == 2 {
            ("[0.08]", 0.01)
        } else {
            ("[0.08, 0.08]", 0.02)
        };
        let scene = Scene::from_toml_str(&format!(
            "dim = {}\nspacing = {dx}\nend_time = 1.0\n[geometry]\nkind = \"column\"\n\
             width = {width}\nheight = 0.06\n[params]\nh = {}\nrho0 = 1000.0\n\
             sound_speed = 20.0\nkernel_set = \"cubic\"\n\
             time_step = {{ kind = \"adaptive\", max_dt = 1e-3 }}\n",
            V::DIM,
            2.0 * dx
        ))
        .unwrap();
        (scene.build::<V>().unwrap(), scene.params.h)
    }

    /// One fluid particle's diagonal, measured and computed.
    #[derive(Debug, Clone, Copy)]
    struct Row {
        /// `-R_i(a^p)/delta` for a pressure delta on particle i alone, from the passes the
        /// solvers iterate (the walls' pressures extrapolated from it).
        measured: f64,
        /// `D_i` of [`ImplicitPasses::prepare`].
        diagonal: f64,
        /// `-R_i(u)/delta` with `u` the pressure acceleration of particle i alone (its
        /// neighbours' response left out).
        own: f64,
        /// The fluid part of `D_i` alone (the walls' part left out).
        fluid: f64,
        /// Whether particle i has a wall neighbour.
        near_wall: bool,
    }

    struct Measured<'a, V> {
        particles: &'a mut Particles<V>,
        form: PressureForm,
        treatment: WallTreatment,
    }

    impl<V: Vector> KernelSetVisitor<V> for Measured<'_, V> {
        type Output = Vec<Row>;
        fn visit<S: KernelSet<V>>(self, set: S) -> Vec<Row> {
            let Measured {
                particles,
                form,
                treatment,
            } = self;
            match form {
                PressureForm::DensityWeighted => {
                    measure(&set, DensityWeightedPair, treatment, particles)
                }
                PressureForm::MeanPressure => measure(&set, MeanPressurePair, treatment, particles),
                PressureForm::PressureSum => measure(&set, PressureSumPair, treatment, particles),
                PressureForm::NonConservative => {
                    measure(&set, NonConservativePair, treatment, particles)
                }
            }
        }
    }

    fn measure<V: Vector, S: KernelSet<V>, P: PairPressure>(
        set: &S,
        form: P,
        treatment: WallTreatment,
        particles: &mut Particles<V>,
    ) -> Vec<Row> {
        let mut grid = NeighbourGrid::new(set.support());
        grid.build(&particles.position);
        let mut forces = ForcePasses::default();
        forces.find_neighbours(&grid, particles);
        forces.density(&set.density(), particles);
        let (list, k) = (&forces.lists().fluid, &set.pressure());
        // No gravity: the walls' pressures are then linear in the fluid's (the hydrostatic
        // term is a constant of the right-hand side, not of the diagonal).
        let walls = Walls {
            list: &forces.lists().walls,
            kernel: set.density(),
            treatment,
            h: set.support(),
            gravity: V::ZERO,
            rho0: 1000.0,
        };
        let mut passes = ImplicitPasses::default();
        passes.prepare(list, &walls, k, form, particles);
        let particles = &*particles;
        let Particles {
            mass,
            density,
            kind,
            ..
        } = particles;
        // A pressure of the size the dam break's solves find (rho0 g H ~ 8e3 Pa).
        let delta = 1e4;
        (0..particles.len())
            .filter(|&i| kind[i] == Kind::Fluid)
            .map(|i| {
                let lone = |j: usize| if j == i { delta } else { 0.0 };
                set_pressures(&mut passes.factors, form, particles, lone);
                passes
                    .walls
                    .update(&walls, density, Hydrostatic::Without, lone);
                passes
                    .walls
                    .scatter(&walls, form, false, &mut passes.factors);
                let a: Vec<V> = (0..particles.len())
                    .map(|j| match kind[j] {
                        Kind::Fluid => {
                            pressure_acceleration(list, k, form, mass, &passes.factors, j)
                        }
                        _ => V::ZERO,
                    })
                    .collect();
                let own: Vec<V> = (0..a.len())
                    .map(|j| if j == i { a[i] } else { V::ZERO })
                    .collect();
                let (fluid, _) = diagonal(list, k, form, mass, density, kind, &passes.factors, i);
                let mut near_wall = false;
                list.for_each_neighbour(i, |j, _, _| near_wall |= kind[j] == Kind::Wall);
                Row {
                    measured: -density_rate(list, k, mass, kind, &a, i) / delta,
                    diagonal: passes.diagonal[i],
                    own: -density_rate(list, k, mass, kind, &own, i) / delta,
                    fluid,
                    near_wall,
                }
            })
            .collect()
    }

    /// The diagonal's claim (see the module documentation): a pressure p_i on particle i
    /// alone changes its density rate through the pressure accelerations it gives i and its
    /// neighbours, directly and through the pressures it gives the walls beside it, by
    /// `R_i(a^p) = -D_i p_i`, exactly, since the passes are linear in the pressures. For
    /// every pressure form, on every fluid particle of the column (interior, surface, beside
    /// the floor and the side walls): `D_i` is the measured response to round-off.
    /// Each side is a sum of at most about 30 terms per neighbour sum (h = 2 dx in 3D), the
    /// walls' part a sum over the walls' neighbours of about as many, and the largest part,
    /// the neighbours' `|gradW|^2` terms, has one sign: a relative error of some 30 eps =
    /// 7e-15 at most; the bound is 1e-13 (measured up to 1.0e-15).
    /// Controls: a diagonal that forgets how the neighbours' pressure accelerations change
    /// the density rate (`e_i . g_i` alone, the own acceleration's part) misses by at least
    /// 40 % on every particle (measured at least 57 %); the fluid part alone, without the
    /// walls' part (the diagonal of walls that carry no pressure of their own), misses by
    /// more than 10 % beside the walls (measured up to 16 % in 2D and 27 % in 3D, above 1 %
    /// on 18 of the 23 and 40 of the 46 particles with a wall neighbour); both far above the
    /// bound.
    fn diagonal_is_the_measured_response<V: Vector>(treatment: WallTreatment) {
        for form in PressureForm::ALL {
            let (mut particles, h) = column::<V>();
            let rows = sph_kernels::KernelSetName::Cubic.visit::<V, _>(
                h,
                Measured {
                    particles: &mut particles,
                    form,
                    treatment,
                },
            );
            // The largest relative miss of the fluid part alone beside a wall.
            let mut wall_miss = 0.0f64;
            for row in rows {
                let Row {
                    measured,
                    diagonal,
                    own,
                    fluid,
                    near_wall,
                } = row;
                let error = (measured - diagonal).abs() / diagonal;
                assert!(
                    error < 1e-13,
                    "{}D {form} {treatment}: D_i = {diagonal:e}, measured {measured:e}: \
                     relative error {error:e}, above the round-off bound 1e-13",
                    V::DIM
                );
                let missed = (measured - own).abs() / measured;
                assert!(
                    missed > 0.4,
                    "control, {}D {form}: the own-term diagonal {own:e} misses the measured \
                     {measured:e} by only {missed:.3}",
                    V::DIM
                );
                if near_wall {
                    wall_miss = wall_miss.max((measured - fluid).abs() / measured);
                }
            }
            assert!(
                wall_miss > 0.1,
                "control, {}D {form}: the diagonal without the walls' part misses the measured \
                 response by at most {wall_miss:.3}",
                V::DIM
            );
        }
    }

    #[test]
    fn the_diagonal_is_the_density_rate_response_of_a_lone_pressure() {
        for treatment in WallTreatment::ALL {
            diagonal_is_the_measured_response::<DVec2>(treatment);
            diagonal_is_the_measured_response::<DVec3>(treatment);
        }
    }
}
