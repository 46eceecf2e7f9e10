//! The passes both implicit solvers share (see the [module documentation](super)): the
//! density rate of a vector field, the pressure acceleration with mirrored walls, the
//! diagonal, and the mean error of a sweep.

use crate::neighbour_list::{CHUNK, NeighbourList};
use crate::pressure::PairPressure;
use crate::{Kind, Particles, Vector};
use rayon::prelude::*;
use sph_kernels::Kernel;

/// The implicit solvers' per-particle scratch. Reaches its size on the first step; later
/// steps allocate nothing.
#[derive(Debug, Clone, Default)]
pub struct ImplicitPasses<V> {
    /// `[F_i, 1/rho_i]`: the pressure factor ([`PairPressure::factor`]) of the pressure the
    /// next acceleration pass applies, and the inverse density.
    pub(super) factors: Vec<[f64; 2]>,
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
    /// Sums of the errors of each chunk of [`CHUNK`] particles.
    chunk_sums: Vec<f64>,
}

impl<V: Vector> ImplicitPasses<V> {
    /// Reorders the stored pressures with the particles (`order` as in
    /// [`Particles::permute`]).
    pub fn permute(&mut self, order: &[usize]) {
        if self.divergence_pressure.len() == order.len() {
            self.permuted.clear();
            self.permuted
                .extend(order.iter().map(|&old| self.divergence_pressure[old]));
            std::mem::swap(&mut self.divergence_pressure, &mut self.permuted);
        }
    }

    /// `1/rho` of every particle and `D_i` of every fluid particle, for the densities and
    /// lists of the current positions.
    pub(crate) fn prepare<K: Kernel<V>, P: PairPressure>(
        &mut self,
        list: &NeighbourList<V>,
        k: &K,
        form: P,
        particles: &Particles<V>,
    ) {
        let n = particles.len();
        self.factors.resize(n, [0.0; 2]);
        self.diagonal.resize(n, 0.0);
        self.sweep.resize(n, [0.0; 2]);
        self.divergence_pressure.resize(n, 0.0);
        self.factors
            .par_iter_mut()
            .zip(particles.density.par_iter())
            .for_each(|(f, &rho)| *f = [0.0, 1.0 / rho]);
        let Particles {
            mass,
            density,
            kind,
            ..
        } = particles;
        let factors = &self.factors;
        list.par_gather(&mut self.diagonal, |i, d| {
            *d = if kind[i] == Kind::Fluid {
                diagonal(list, k, form, mass, density, kind, factors, i)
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
                let a_p = pressure_acceleration(list, k, form, mass, kind, factors, i);
                *v += a_p * dt;
                *a += a_p;
            }
        });
    }
}

/// Sets `factors[i][0]` for the pressure `p_i = value(i)` (`factors[i][1]` is `1/rho_i`).
pub(super) fn set_pressures(
    factors: &mut [[f64; 2]],
    form: impl PairPressure,
    density: &[f64],
    value: impl Fn(usize) -> f64 + Sync,
) {
    factors
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, f)| f[0] = form.factor(value(i), density[i]));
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

/// `a_i = -sum_j m_j C_ij gradW_ij` from the factors, a wall taking particle i's own factor
/// and density (mirrored pressure).
#[inline]
pub(super) fn pressure_acceleration<V: Vector, K: Kernel<V>, P: PairPressure>(
    list: &NeighbourList<V>,
    k: &K,
    form: P,
    mass: &[f64],
    kind: &[Kind],
    factors: &[[f64; 2]],
    i: usize,
) -> V {
    let [f_i, inv_i] = factors[i];
    let mut a = V::ZERO;
    list.for_each_neighbour(i, |j, r_ij, r2| {
        let [f_j, inv_j] = if kind[j] == Kind::Fluid {
            factors[j]
        } else {
            [f_i, inv_i]
        };
        let grad = k.grad_w_at(r_ij, r2.sqrt());
        a -= grad * (mass[j] * form.coefficient(f_i, inv_i, f_j, inv_j));
    });
    a
}

/// `D_i = e_i . g_i + m_i sum_fluid m_j c_ji |gradW_ij|^2` (see the [module
/// documentation](super)), the coefficients `c` from the form at unit pressure.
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
) -> f64 {
    let inv_i = factors[i][1];
    let unit = form.factor(1.0, density[i]);
    let (mut e, mut g, mut squares) = (V::ZERO, V::ZERO, 0.0);
    list.for_each_neighbour(i, |j, r_ij, r2| {
        let grad = k.grad_w_at(r_ij, r2.sqrt());
        let weighted = grad * mass[j];
        g += weighted;
        if kind[j] == Kind::Fluid {
            let inv_j = factors[j][1];
            e += weighted * form.coefficient(unit, inv_i, 0.0, inv_j);
            squares += mass[j] * form.coefficient(0.0, inv_j, unit, inv_i) * grad.length_squared();
        } else {
            e += weighted * form.coefficient(unit, inv_i, unit, inv_i);
        }
    });
    e.dot(g) + mass[i] * squares
}
