//! Pressure accelerations: the symmetrisations under test, and a non-conservative control.

use serde::{Deserialize, Serialize};

/// How the pressure acceleration of particle i sums its neighbours j, with
/// `gradW_ij = grad_i W(x_i - x_j)`:
///
/// | form | `a_i =` | conserves momentum |
/// |---|---|---|
/// | [`DensityWeighted`](Self::DensityWeighted) (form A, Monaghan 1992) | `-sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) gradW_ij` | yes |
/// | [`MeanPressure`](Self::MeanPressure) (form B as the notes write it, Müller et al. 2003) | `-sum_j m_j (p_i + p_j)/(2 rho_i rho_j) gradW_ij` | yes |
/// | [`PressureSum`](Self::PressureSum) (form B without the 1/2, DualSPHysics, SPHinXsys) | `-sum_j m_j (p_i + p_j)/(rho_i rho_j) gradW_ij` | yes |
/// | [`NonConservative`](Self::NonConservative) (control only) | `-(1/rho_i) sum_j m_j (p_j/rho_j) gradW_ij` | no |
///
/// The first three give pair forces `m_i a_i` that are equal and opposite (the coefficient
/// is symmetric in i and j and `gradW_ji = -gradW_ij`). In the interior of a uniform fluid,
/// `sum_j V_j gradW_ij ~ 0`, so `MeanPressure` yields about half of `-grad p / rho` while the
/// other two yield all of it; the checks measure this rather than assume it.
///
/// ```
/// use sph_core::PressureForm;
/// let (p_i, rho_i, p_j, rho_j) = (200.0, 1010.0, 100.0, 1005.0);
/// let a = PressureForm::PressureSum.coefficient(p_i, rho_i, p_j, rho_j);
/// let b = PressureForm::MeanPressure.coefficient(p_i, rho_i, p_j, rho_j);
/// assert_eq!(b, a / 2.0);
/// // symmetric in i and j, so the pair forces cancel
/// assert_eq!(a, PressureForm::PressureSum.coefficient(p_j, rho_j, p_i, rho_i));
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureForm {
    /// Form A: `(p_i/rho_i^2 + p_j/rho_j^2)`.
    #[default]
    DensityWeighted,
    /// Form B exactly as written in the notes: `(p_i + p_j)/(2 rho_i rho_j)`.
    MeanPressure,
    /// Form B without the 1/2: `(p_i + p_j)/(rho_i rho_j)`.
    PressureSum,
    /// The deliberately non-conservative control: `p_j/(rho_i rho_j)`.
    NonConservative,
}

impl PressureForm {
    /// Every form, in report order.
    pub const ALL: [PressureForm; 4] = [
        PressureForm::DensityWeighted,
        PressureForm::MeanPressure,
        PressureForm::PressureSum,
        PressureForm::NonConservative,
    ];

    /// The name used in files and on the command line.
    pub const fn as_str(self) -> &'static str {
        match self {
            PressureForm::DensityWeighted => "density-weighted",
            PressureForm::MeanPressure => "mean-pressure",
            PressureForm::PressureSum => "pressure-sum",
            PressureForm::NonConservative => "non-conservative",
        }
    }

    /// Whether the pair forces of this form are equal and opposite.
    pub const fn conserves_momentum(self) -> bool {
        !matches!(self, PressureForm::NonConservative)
    }

    /// The coefficient C_ij in `a_i = -sum_j m_j C_ij gradW_ij`, evaluated as the force pass
    /// does (through [`PairPressure`]).
    #[inline]
    pub fn coefficient(self, p_i: f64, rho_i: f64, p_j: f64, rho_j: f64) -> f64 {
        fn pair<P: PairPressure>(form: P, p_i: f64, rho_i: f64, p_j: f64, rho_j: f64) -> f64 {
            form.coefficient(
                form.factor(p_i, rho_i),
                1.0 / rho_i,
                form.factor(p_j, rho_j),
                1.0 / rho_j,
            )
        }
        match self {
            PressureForm::DensityWeighted => pair(DensityWeightedPair, p_i, rho_i, p_j, rho_j),
            PressureForm::MeanPressure => pair(MeanPressurePair, p_i, rho_i, p_j, rho_j),
            PressureForm::PressureSum => pair(PressureSumPair, p_i, rho_i, p_j, rho_j),
            PressureForm::NonConservative => pair(NonConservativePair, p_i, rho_i, p_j, rho_j),
        }
    }
}

/// One pressure form as the force pass evaluates it: a per-particle factor `F(p, rho)`, computed
/// once per particle and step, and the pair coefficient `C_ij` from the factors and `1/rho` of
/// both particles, so that a pair costs multiplications and no division. One type per form,
/// so the pair loop is compiled once per form with no branch on it.
pub trait PairPressure: Copy + Send + Sync + 'static {
    /// The per-particle factor.
    fn factor(self, p: f64, rho: f64) -> f64;
    /// `C_ij` from `F_i`, `1/rho_i`, `F_j`, `1/rho_j`.
    fn coefficient(self, f_i: f64, inv_rho_i: f64, f_j: f64, inv_rho_j: f64) -> f64;
}

/// Form A: `F = p/rho^2`, `C_ij = F_i + F_j`.
#[derive(Debug, Clone, Copy)]
pub struct DensityWeightedPair;

impl PairPressure for DensityWeightedPair {
    #[inline]
    fn factor(self, p: f64, rho: f64) -> f64 {
        p / (rho * rho)
    }
    #[inline]
    fn coefficient(self, f_i: f64, _: f64, f_j: f64, _: f64) -> f64 {
        f_i + f_j
    }
}

/// The notes' form B: `F = p`, `C_ij = (p_i + p_j) (1/rho_i)(1/rho_j) / 2`.
#[derive(Debug, Clone, Copy)]
pub struct MeanPressurePair;

impl PairPressure for MeanPressurePair {
    #[inline]
    fn factor(self, p: f64, _: f64) -> f64 {
        p
    }
    #[inline]
    fn coefficient(self, p_i: f64, inv_rho_i: f64, p_j: f64, inv_rho_j: f64) -> f64 {
        0.5 * ((p_i + p_j) * (inv_rho_i * inv_rho_j))
    }
}

/// Form B without the 1/2: `F = p`, `C_ij = (p_i + p_j) (1/rho_i)(1/rho_j)`.
#[derive(Debug, Clone, Copy)]
pub struct PressureSumPair;

impl PairPressure for PressureSumPair {
    #[inline]
    fn factor(self, p: f64, _: f64) -> f64 {
        p
    }
    #[inline]
    fn coefficient(self, p_i: f64, inv_rho_i: f64, p_j: f64, inv_rho_j: f64) -> f64 {
        (p_i + p_j) * (inv_rho_i * inv_rho_j)
    }
}

/// The non-conservative control: `F = p/rho`, `C_ij = F_j / rho_i`.
#[derive(Debug, Clone, Copy)]
pub struct NonConservativePair;

impl PairPressure for NonConservativePair {
    #[inline]
    fn factor(self, p: f64, rho: f64) -> f64 {
        p / rho
    }
    #[inline]
    fn coefficient(self, _: f64, inv_rho_i: f64, f_j: f64, _: f64) -> f64 {
        f_j * inv_rho_i
    }
}

/// No pressure term: the non-pressure accelerations (gravity, viscosity) an implicit solver
/// applies before its pressure solve.
#[derive(Debug, Clone, Copy)]
pub struct NoPressurePair;

impl PairPressure for NoPressurePair {
    #[inline]
    fn factor(self, _: f64, _: f64) -> f64 {
        0.0
    }
    #[inline]
    fn coefficient(self, _: f64, _: f64, _: f64, _: f64) -> f64 {
        0.0
    }
}

impl std::fmt::Display for PressureForm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for PressureForm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|f| f.as_str()).collect();
                format!(
                    "unknown pressure form '{s}': use one of {}",
                    names.join(", ")
                )
            })
    }
}
