//! Density by the continuity equation, with optional density diffusion.
//!
//! With [`DensityFormulation::Summation`](crate::params::DensityFormulation::Summation) (the
//! default) a fluid particle's density is `rho_i = sum_j m_j W_ij` at every step. With
//! [`DensityFormulation::Continuity`](crate::params::DensityFormulation::Continuity) it is a
//! state variable advanced by the discrete continuity equation, in the form that pairs
//! variationally with the step's pressure form (the energy `sum m v^2/2 + sum m e(rho)` with
//! `de/drho = p/rho^2` is conserved by the semi-discrete system; Bonet & Lok 1999; the pairing
//! TrixiParticles uses):
//!
//! - form A `p_i/rho_i^2 + p_j/rho_j^2` (and the non-conservative control) with
//!   `d rho_i/dt = sum_j m_j (v_i - v_j) . gradW_ij`, the time derivative of the summation
//!   density;
//! - pressure-sum `(p_i + p_j)/(rho_i rho_j)` with
//!   `d rho_i/dt = rho_i sum_j V_j (v_i - v_j) . gradW_ij`, `V_j = m_j/rho_j`;
//! - mean-pressure `(p_i + p_j)/(2 rho_i rho_j)` pairs only with half that rate, which is no
//!   consistent continuity equation (a uniform compression would change the density at half
//!   the true rate), so it is given the pressure-sum form's rate and is not variational.
//!
//! Proof of the pairing for pressure-sum: `d/dt sum_i m_i e(rho_i) = sum_i m_i p_i/rho_i^2
//! d rho_i/dt = sum_ij m_i m_j p_i/(rho_i rho_j) v_ij . gradW_ij`, and by `gradW_ji = -gradW_ij`
//! this is `sum_i m_i v_i . sum_j m_j (p_i + p_j)/(rho_i rho_j) gradW_ij`, minus the work of
//! the pressure-sum force; the same steps with `m_j v_ij . gradW_ij` give form A.
//!
//! gradW is the kernel set's **pressure-gradient** kernel's, the one the force uses, so that
//! each pair is variational for every kernel set (with summation density that holds only where
//! the density and pressure kernels are the same, not for the `muller` set).
//!
//! **Walls.** Wall particles keep their density from the equation of state at their Adami
//! pressure, as with summation density; only fluid densities are integrated. What changes is
//! how a wall enters a fluid particle's density: with summation it adds `m_w W_iw` at once
//! (a particle next to a wall has a full support), with continuity it adds only through the
//! rate, `m_w (v_i - 0) . gradW_iw` (or with `V_w = m_w/rho_w`), so a particle compresses
//! only as it moves towards the wall. The solver's rate buffer adds 8 bytes per particle (16 with
//! leapfrog's iterated update) to
//! [`bytes_per_particle`](crate::bytes_per_particle) in this mode.
//!
//! **Density diffusion** (added to the rate of fluid particles, over fluid neighbours only)
//! damps the high-frequency density noise of continuity density:
//!
//! `D_i = delta h_s c sum_j psi_ij . gradW_ij V_j`,
//! `psi_ij = 2 (rho_j - rho_i - drho^H_ji) (x_j - x_i) / (|x_ij|^2 + 0.01 h_s^2)`
//!
//! with `h_s = h/2` the smoothing length of a support radius h (the convention of the papers,
//! whose kernels reach 2 h_s) and
//! - Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861: `drho^H = 0`;
//! - Fourtakas et al. (2019), Comput. Fluids 190, 346: `drho^H_ji`, the hydrostatic density
//!   difference, `rho(p = rho0 g (y_i - y_j)) - rho0` by the step's equation of state, so that
//!   a column at hydrostatic rest is not diffused (Molteni & Colagrossi's term would move mass
//!   up it, towards the lower density).

use crate::neighbour_list::par_each;
use crate::neighbours::NeighbourGrid;
use crate::params::{DensityDiffusion, Params};
use crate::{Kind, Particles, PressureForm, Vector};
use rayon::prelude::*;
use sph_kernels::Kernel;

/// Which continuity equation a pressure form pairs with (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContinuityForm {
    /// `d rho_i/dt = sum_j m_j (v_i - v_j) . gradW_ij` (form A).
    MassWeighted,
    /// `d rho_i/dt = rho_i sum_j V_j (v_i - v_j) . gradW_ij` (pressure-sum, mean-pressure).
    VolumeWeighted,
}

impl ContinuityForm {
    /// The form paired with `pressure_form`.
    pub fn paired_with(pressure_form: PressureForm) -> Self {
        match pressure_form {
            PressureForm::DensityWeighted | PressureForm::NonConservative => {
                ContinuityForm::MassWeighted
            }
            PressureForm::MeanPressure | PressureForm::PressureSum => {
                ContinuityForm::VolumeWeighted
            }
        }
    }
}

/// `d rho_i/dt` of every fluid particle (zero for walls) into `rate`: the continuity equation
/// paired with the pressure form, plus the density diffusion if any, with the pressure-gradient
/// kernel `k`. Reads the current positions (through `grid`, which must be built for them),
/// velocities and densities; gather form, no allocation once `rate` has its length.
pub fn density_rate_pass<V: Vector, K: Kernel<V>>(
    grid: &NeighbourGrid<V>,
    k: &K,
    particles: &Particles<V>,
    params: &Params,
    rate: &mut Vec<f64>,
) {
    let Particles {
        velocity,
        mass,
        density,
        kind,
        ..
    } = particles;
    let form = ContinuityForm::paired_with(params.pressure_form);
    let diffusion = params.density_diffusion.map(|d| Diffusion::new(d, params));
    rate.resize(kind.len(), 0.0);
    par_each(rate, |i, rate_i| {
        if kind[i] != Kind::Fluid {
            *rate_i = 0.0;
            return;
        }
        let (v_i, rho_i) = (velocity[i], density[i]);
        let (mut flux, mut diffused) = (0.0, 0.0);
        grid.for_each_neighbour(i, |j, r_ij, r2| {
            if j == i {
                return;
            }
            let grad = k.grad_w_at(r_ij, r2.sqrt());
            let v_ij_grad = (v_i - velocity[j]).dot(grad);
            flux += match form {
                ContinuityForm::MassWeighted => mass[j] * v_ij_grad,
                ContinuityForm::VolumeWeighted => mass[j] / density[j] * v_ij_grad,
            };
            if let Some(d) = &diffusion
                && kind[j] == Kind::Fluid
            {
                diffused += d.pair(rho_i, density[j], mass[j], r_ij, r2, grad);
            }
        });
        let continuity = match form {
            ContinuityForm::MassWeighted => flux,
            ContinuityForm::VolumeWeighted => rho_i * flux,
        };
        *rate_i = continuity + diffusion.as_ref().map_or(0.0, |d| d.scale * diffused);
    });
}

/// `rho_i += dt rate_i` for fluid particles.
pub fn advance_density<V: Vector>(particles: &mut Particles<V>, rate: &[f64], dt: f64) {
    let Particles { density, kind, .. } = particles;
    density
        .par_iter_mut()
        .zip(rate.par_iter())
        .zip(kind.par_iter())
        .for_each(|((rho, &r), &k)| {
            if k == Kind::Fluid {
                *rho += dt * r;
            }
        });
}

/// The constants of one step's density diffusion.
struct Diffusion {
    /// `delta h_s c`.
    scale: f64,
    /// `0.01 h_s^2`.
    eta2: f64,
    /// `rho0 g / c^2`-type hydrostatic correction: `Some` for Fourtakas.
    hydrostatic: Option<Hydrostatic>,
}

/// What the hydrostatic density difference needs.
struct Hydrostatic {
    eos: crate::Eos,
    rho0: f64,
    c: f64,
    /// rho0 g.
    weight: f64,
}

impl Diffusion {
    fn new(d: DensityDiffusion, params: &Params) -> Self {
        let h_s = 0.5 * params.h;
        let hydrostatic = match d {
            DensityDiffusion::MolteniColagrossi { .. } => None,
            DensityDiffusion::Fourtakas { .. } => Some(Hydrostatic {
                eos: params.eos,
                rho0: params.rho0,
                c: params.sound_speed,
                weight: params.rho0 * params.gravity,
            }),
        };
        Self {
            scale: d.delta() * h_s * params.sound_speed,
            eta2: 0.01 * h_s * h_s,
            hydrostatic,
        }
    }

    /// `psi_ij . gradW_ij V_j` for the pair (i, j).
    #[inline]
    fn pair<V: Vector>(&self, rho_i: f64, rho_j: f64, m_j: f64, r_ij: V, r2: f64, grad: V) -> f64 {
        // x_j - x_i = -r_ij, and y_i - y_j = r_ij.y.
        let hydrostatic = self.hydrostatic.as_ref().map_or(0.0, |h| {
            h.eos.density(h.weight * r_ij.component(1), h.rho0, h.c) - h.rho0
        });
        let psi = 2.0 * (rho_j - rho_i - hydrostatic) / (r2 + self.eta2);
        -psi * r_ij.dot(grad) * m_j / rho_j
    }
}

/// The hydrostatic density `rho(p = rho0 g (H - y))` at height y under a surface at H, by the
/// equation of state of `params`: the initial density of a column at rest with continuity
/// density.
pub fn hydrostatic_density(params: &Params, surface: f64, y: f64) -> f64 {
    let p = params.rho0 * params.gravity * (surface - y);
    params.eos.density(p, params.rho0, params.sound_speed)
}
