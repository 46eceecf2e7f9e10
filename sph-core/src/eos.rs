//! Equations of state: pressure from density for weakly compressible SPH.

use serde::{Deserialize, Serialize};

/// How pressure follows from density, with rest density rho0 and speed of sound c.
///
/// ```
/// use sph_core::Eos;
/// let (rho0, c) = (1000.0, 10.0);
/// assert_eq!(Eos::Linear.pressure(1001.0, rho0, c), 100.0);
/// assert_eq!(Eos::LinearClamped.pressure(999.0, rho0, c), 0.0);
/// let tait = Eos::Tait { gamma: 7.0 };
/// assert!((tait.pressure(1001.0, rho0, c) - 100.0).abs() < 0.5); // = linear to first order
/// assert!((tait.density(tait.pressure(1003.0, rho0, c), rho0, c) - 1003.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", try_from = "EosSpec")]
pub enum Eos {
    /// `p = c^2 (rho - rho0)`, the notes' form: pressure fluctuates around zero when the
    /// mean density is rho0.
    #[default]
    Linear,
    /// `p = max(0, c^2 (rho - rho0))`: no tension, so a sparse free surface does not pull
    /// particles into clumps (Müller et al. 2003 clamp in the same spirit).
    LinearClamped,
    /// Tait (Batchelor 1967; Monaghan 1994): `p = rho0 c^2 / gamma ((rho/rho0)^gamma - 1)`,
    /// usually with gamma = 7. Stiffer under compression than the linear form.
    Tait {
        /// The exponent gamma (> 0).
        gamma: f64,
    },
}

/// The scene-file form of [`Eos`]: serde ignores unknown keys of an internally tagged unit
/// variant (`{ kind = "linear", gamma = 7 }` would load), so files are read through this
/// struct, which rejects them.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EosSpec {
    kind: EosKind,
    gamma: Option<f64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "kebab-case")]
enum EosKind {
    Linear,
    LinearClamped,
    Tait,
}

impl TryFrom<EosSpec> for Eos {
    type Error = String;
    fn try_from(spec: EosSpec) -> Result<Self, String> {
        match (spec.kind, spec.gamma) {
            (EosKind::Linear, None) => Ok(Eos::Linear),
            (EosKind::LinearClamped, None) => Ok(Eos::LinearClamped),
            (EosKind::Tait, Some(gamma)) => Ok(Eos::Tait { gamma }),
            (EosKind::Tait, None) => Err("eos: kind = \"tait\" needs gamma (7 for water)".into()),
            (_, Some(_)) => Err("eos: gamma only applies to kind = \"tait\"; remove it".into()),
        }
    }
}

impl Eos {
    /// Pressure at density `rho`.
    #[inline]
    pub fn pressure(self, rho: f64, rho0: f64, c: f64) -> f64 {
        match self {
            Eos::Linear => c * c * (rho - rho0),
            Eos::LinearClamped => (c * c * (rho - rho0)).max(0.0),
            Eos::Tait { gamma } => rho0 * c * c / gamma * ((rho / rho0).powf(gamma) - 1.0),
        }
    }

    /// The density at which the (unclamped) law gives pressure `p`: the inverse, used to give
    /// wall particles a density that matches their extrapolated pressure.
    #[inline]
    pub fn density(self, p: f64, rho0: f64, c: f64) -> f64 {
        match self {
            Eos::Linear | Eos::LinearClamped => rho0 + p / (c * c),
            Eos::Tait { gamma } => {
                rho0 * (1.0 + gamma * p / (rho0 * c * c))
                    .max(0.0)
                    .powf(1.0 / gamma)
            }
        }
    }

    /// Whether negative pressures are clamped to zero.
    pub const fn clamps_tension(self) -> bool {
        matches!(self, Eos::LinearClamped)
    }

    /// Internal (elastic) energy per unit mass stored at density `rho`,
    /// `e(rho) = integral_rho0^rho p(s)/s^2 ds` (so that `de/drho = p/rho^2`), for energy
    /// balances. With x = rho/rho0: linear `c^2 (ln x + 1/x - 1)` (zero below rho0 when
    /// clamped); Tait `c^2/gamma ((x^(gamma-1) - 1)/(gamma - 1) + 1/x - 1)`.
    pub fn internal_energy(self, rho: f64, rho0: f64, c: f64) -> f64 {
        let c2 = c * c;
        match self {
            Eos::LinearClamped if rho <= rho0 => 0.0,
            Eos::Linear | Eos::LinearClamped => c2 * ((rho / rho0).ln() + rho0 / rho - 1.0),
            Eos::Tait { gamma } => {
                // integral of rho0 c^2/gamma ((s/rho0)^gamma - 1) / s^2 ds from rho0 to rho
                let x = rho / rho0;
                c2 / gamma * ((x.powf(gamma - 1.0) - 1.0) / (gamma - 1.0) + 1.0 / x - 1.0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// de/drho = p/rho^2 by a central difference (error ~ d^2 e''' ~ 1e-10 relative).
    #[test]
    fn internal_energy_is_the_integral_of_p_over_rho_squared() {
        let (rho0, c, d) = (1000.0, 20.0, 1e-3);
        for eos in [Eos::Linear, Eos::LinearClamped, Eos::Tait { gamma: 7.0 }] {
            for rho in [980.0, 1000.5, 1030.0] {
                let de = (eos.internal_energy(rho + d, rho0, c)
                    - eos.internal_energy(rho - d, rho0, c))
                    / (2.0 * d);
                let expected = eos.pressure(rho, rho0, c) / (rho * rho);
                assert!(
                    (de - expected).abs() < 1e-6 * expected.abs().max(1e-3),
                    "{eos:?} at {rho}: {de} vs {expected}"
                );
            }
            assert_eq!(eos.internal_energy(rho0, rho0, c), 0.0);
        }
    }

    /// Point checks against the laws, by hand at rho0 = 1000 kg/m^3, c = 15 m/s (c^2 = 225):
    /// linear `c^2 (rho - rho0)` = 225 x 20 = 4500 Pa at 1020 and -2250 Pa at 990; Tait
    /// (gamma = 7) `rho0 c^2/7 ((rho/rho0)^7 - 1)` with 1.02^7 = 1.14868566764928 (exact, 14
    /// decimals) gives 225000/7 x 0.14868566764928 = 4779.182174441143 Pa, and with
    /// 0.99^7 = 0.93206534790699 (exact), -2183.6138172753213 Pa. The inverse maps each back. The
    /// bound 1e-12 relative is round-off (a few ulps of a powf and three products). These fail a
    /// wrong c^2 used in both directions, which [`density_inverts_pressure`] cannot see.
    #[test]
    fn pressure_and_its_inverse_match_hand_values_of_the_laws() {
        let (rho0, c) = (1000.0, 15.0);
        let tait = Eos::Tait { gamma: 7.0 };
        for (eos, rho, p) in [
            (Eos::Linear, 1020.0, 4500.0),
            (Eos::Linear, 990.0, -2250.0),
            (Eos::LinearClamped, 1020.0, 4500.0),
            (Eos::LinearClamped, 990.0, 0.0),
            (tait, 1020.0, 4779.182174441143),
            (tait, 990.0, -2183.6138172753213),
        ] {
            let got = eos.pressure(rho, rho0, c);
            assert!(
                (got - p).abs() <= 1e-12 * p.abs(),
                "{eos:?} at {rho}: p = {got} Pa, by hand {p} Pa (bound: 1e-12 relative, round-off)"
            );
            if p != 0.0 {
                let back = eos.density(p, rho0, c);
                assert!(
                    (back - rho).abs() <= 1e-12 * rho,
                    "{eos:?}: density({p}) = {back}, by hand {rho} (bound: 1e-12 relative)"
                );
            }
        }
    }

    /// The round trip density(pressure(rho)) = rho to 1e-9 kg/m^3 (round-off of a powf pair);
    /// on its own it would pass a wrong c^2 used both ways: the hand values above pin the law.
    #[test]
    fn density_inverts_pressure() {
        for eos in [Eos::Linear, Eos::Tait { gamma: 7.0 }] {
            for rho in [990.0, 1000.0, 1020.0] {
                let back = eos.density(eos.pressure(rho, 1000.0, 15.0), 1000.0, 15.0);
                assert!((back - rho).abs() < 1e-9, "{eos:?}: {back} vs {rho}");
            }
        }
    }
}
