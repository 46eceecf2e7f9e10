//! Conserved quantities of the fluid: momentum, angular momentum and energy.

use crate::{Kind, Params, Particles, Vector};
use glam::DVec3;

/// Totals over the fluid particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Totals {
    /// Linear momentum `sum_i m_i v_i` (embedded in 3D).
    pub momentum: DVec3,
    /// Angular momentum about the origin `sum_i m_i x_i x v_i`.
    pub angular_momentum: DVec3,
    /// Kinetic energy `sum_i m_i |v_i|^2 / 2`.
    pub kinetic: f64,
    /// Gravitational potential energy `sum_i m_i g y_i`.
    pub potential: f64,
    /// Internal (elastic) energy of the equation of state `sum_i m_i e(rho_i)`.
    pub internal: f64,
}

impl Totals {
    /// Kinetic + potential + internal.
    pub fn energy(&self) -> f64 {
        self.kinetic + self.potential + self.internal
    }
}

/// The fluid's totals, with the parameters' gravity and equation of state (densities as last
/// computed).
pub fn totals<V: Vector>(particles: &Particles<V>, params: &Params) -> Totals {
    let mut t = Totals {
        momentum: DVec3::ZERO,
        angular_momentum: DVec3::ZERO,
        kinetic: 0.0,
        potential: 0.0,
        internal: 0.0,
    };
    for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
        let (m, x, v) = (
            particles.mass[i],
            particles.position[i].embed3(),
            particles.velocity[i].embed3(),
        );
        t.momentum += m * v;
        t.angular_momentum += m * x.cross(v);
        t.kinetic += 0.5 * m * v.length_squared();
        t.potential += m * params.gravity * x.y;
        t.internal +=
            m * params
                .eos
                .internal_energy(particles.density[i], params.rho0, params.sound_speed);
    }
    t
}
