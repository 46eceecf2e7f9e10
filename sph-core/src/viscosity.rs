//! Viscosity: Müller's Laplacian form, and Monaghan's artificial viscosity.

use crate::Vector;
use serde::{Deserialize, Serialize};

/// The viscous acceleration of particle i from neighbour j. Both forms give pair forces
/// `m_i a_i` that are equal and opposite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", try_from = "ViscositySpec")]
pub enum Viscosity {
    /// No viscosity.
    None,
    /// Müller et al. 2003, eq. 14: `a_i = (mu/rho_i) sum_j m_j (v_j - v_i)/rho_j lapW_ij`,
    /// with the kernel set's viscosity Laplacian.
    Muller {
        /// Dynamic viscosity mu (Pa s in 3D); the kinematic viscosity is mu/rho0.
        mu: f64,
    },
    /// Monaghan 1992 (Annu. Rev. Astron. Astrophys. 30, eq. 4.1): `a_i = -sum_j m_j Pi_ij
    /// gradW_ij` with `Pi_ij = (-alpha c mu_ij + beta mu_ij^2) / rho_bar_ij` for approaching
    /// pairs (`v_ij . r_ij < 0`), else 0, `mu_ij = s v_ij . r_ij / (r_ij^2 + 0.01 s^2)`,
    /// `rho_bar_ij = (rho_i + rho_j)/2`, v_ij = v_i - v_j, r_ij = x_i - x_j. Monaghan's
    /// smoothing length s is taken as half the support radius, s = h/2.
    Artificial {
        /// Linear (bulk) coefficient alpha, typically 0.01 to 0.1 for water.
        alpha: f64,
        /// Quadratic (shock) coefficient beta, typically 0 for water.
        beta: f64,
    },
}

/// The scene-file form of [`Viscosity`], read through a strict struct so that a key that does
/// not belong to the kind (`{ kind = "none", mu = 1 }`) is an error, not silently dropped.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ViscositySpec {
    kind: ViscosityKind,
    mu: Option<f64>,
    alpha: Option<f64>,
    beta: Option<f64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "kebab-case")]
enum ViscosityKind {
    None,
    Muller,
    Artificial,
}

impl TryFrom<ViscositySpec> for Viscosity {
    type Error = String;
    fn try_from(spec: ViscositySpec) -> Result<Self, String> {
        match (spec.kind, spec.mu, spec.alpha, spec.beta) {
            (ViscosityKind::None, None, None, None) => Ok(Viscosity::None),
            (ViscosityKind::Muller, Some(mu), None, None) => Ok(Viscosity::Muller { mu }),
            (ViscosityKind::Artificial, None, Some(alpha), beta) => Ok(Viscosity::Artificial {
                alpha,
                beta: beta.unwrap_or(0.0),
            }),
            (ViscosityKind::None, ..) => {
                Err("viscosity: kind = \"none\" takes no mu, alpha or beta".into())
            }
            (ViscosityKind::Muller, ..) => {
                Err("viscosity: kind = \"muller\" takes exactly mu (Pa s)".into())
            }
            (ViscosityKind::Artificial, ..) => Err(
                "viscosity: kind = \"artificial\" takes alpha (and optionally beta), not mu".into(),
            ),
        }
    }
}

impl Default for Viscosity {
    /// Artificial viscosity with alpha = 0.05, beta = 0: a common choice for WCSPH water.
    fn default() -> Self {
        Viscosity::Artificial {
            alpha: 0.05,
            beta: 0.0,
        }
    }
}

/// What a pair needs to know for its viscous term.
#[derive(Debug, Clone, Copy)]
pub struct ViscousPair<V> {
    /// r_ij = x_i - x_j.
    pub r_ij: V,
    /// r_ij . r_ij.
    pub r2: f64,
    /// |r_ij|.
    pub r: f64,
    /// v_ij = v_i - v_j.
    pub v_ij: V,
    /// rho_i, rho_j.
    pub rho: (f64, f64),
    /// 1/rho_i, 1/rho_j.
    pub inv_rho: (f64, f64),
    /// m_j.
    pub m_j: f64,
}

/// One viscosity as the force pass evaluates it, pair by pair; one type per kind, so that the
/// pair loop is compiled once per kind with no branch on it.
pub trait PairViscosity: Copy + Send + Sync {
    /// The viscous acceleration of i from j, given `grad_w` = grad_i W(r_ij) of the pressure
    /// kernel and `lap_w`, the viscosity kernel's Laplacian (called only where needed).
    fn acceleration<V: Vector>(
        self,
        pair: &ViscousPair<V>,
        grad_w: V,
        lap_w: impl Fn(f64) -> f64,
    ) -> V;
}

/// [`Viscosity::None`].
#[derive(Debug, Clone, Copy)]
pub struct NoViscosity;

impl PairViscosity for NoViscosity {
    #[inline]
    fn acceleration<V: Vector>(self, _: &ViscousPair<V>, _: V, _: impl Fn(f64) -> f64) -> V {
        V::ZERO
    }
}

/// [`Viscosity::Muller`]: `(mu/rho_i) m_j (v_j - v_i)/rho_j lapW_ij`.
#[derive(Debug, Clone, Copy)]
pub struct MullerViscosity {
    /// Dynamic viscosity mu.
    pub mu: f64,
}

impl PairViscosity for MullerViscosity {
    #[inline]
    fn acceleration<V: Vector>(self, pair: &ViscousPair<V>, _: V, lap_w: impl Fn(f64) -> f64) -> V {
        let (inv_i, inv_j) = pair.inv_rho;
        pair.v_ij * (-self.mu * pair.m_j * lap_w(pair.r) * (inv_i * inv_j))
    }
}

/// [`Viscosity::Artificial`] with its constants folded: `alpha c`, beta, `s = h/2` and
/// `0.01 s^2`.
#[derive(Debug, Clone, Copy)]
pub struct ArtificialViscosity {
    alpha_c: f64,
    beta: f64,
    s: f64,
    eps2: f64,
}

impl ArtificialViscosity {
    /// Monaghan's term with coefficients alpha, beta, sound speed c and support radius h.
    pub fn new(alpha: f64, beta: f64, c: f64, h: f64) -> Self {
        let s = 0.5 * h;
        Self {
            alpha_c: alpha * c,
            beta,
            s,
            eps2: 0.01 * s * s,
        }
    }
}

impl PairViscosity for ArtificialViscosity {
    #[inline]
    fn acceleration<V: Vector>(
        self,
        pair: &ViscousPair<V>,
        grad_w: V,
        _: impl Fn(f64) -> f64,
    ) -> V {
        // Receding pairs (v_ij . r_ij >= 0) get mu_ij = 0, hence Pi_ij = 0: computed rather
        // than branched on, since the sign is as good as random from pair to pair. With
        // e = r^2 + 0.01 s^2 and mu_ij = s (v_ij . r_ij) / e, Pi_ij = mu_ij (beta mu_ij -
        // alpha c) / rho_bar is evaluated over one common denominator: one division per pair.
        let approach = pair.v_ij.dot(pair.r_ij).min(0.0);
        let e = pair.r2 + self.eps2;
        let mu_e = self.s * approach;
        let rho_bar = 0.5 * (pair.rho.0 + pair.rho.1);
        let pi_ij = mu_e * (self.beta * mu_e - self.alpha_c * e) / (e * e * rho_bar);
        grad_w * (-pair.m_j * pi_ij)
    }
}

impl Viscosity {
    /// The kinematic viscosity (m^2/s) that limits the time step, `0.125 h^2/nu`. For the
    /// artificial form the effective value `alpha c s/(2 (D + 2))` with s = h/2 (Monaghan
    /// 2005, Rep. Prog. Phys. 68, sec. 4.6).
    pub fn kinematic(self, rho0: f64, c: f64, h: f64, dim: usize) -> f64 {
        match self {
            Viscosity::None => 0.0,
            Viscosity::Muller { mu } => mu / rho0,
            Viscosity::Artificial { alpha, .. } => alpha * c * 0.5 * h / (2.0 * (dim as f64 + 2.0)),
        }
    }
}
