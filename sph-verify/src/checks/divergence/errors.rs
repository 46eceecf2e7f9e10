//! Error norms of an operator's result against the exact values, over a set of particles.
//!
//! With `e_i = G_i - G(x_i)` and a reference magnitude `r_i` (|G(x_i)|, or for a field whose
//! exact divergence vanishes, the size of its velocity gradient, see
//! [`VectorField::gradient_scale`](super::fields::VectorField::gradient_scale)):
//! - relative L2 `sqrt(sum_i |e_i|^2 / sum_i r_i^2)` (unweighted, as the issue states it;
//!   on a lattice all volumes are equal, so the volume-weighted norm of the protocol differs
//!   only on perturbed sets, by the spread of V_i);
//! - relative L-infinity `max_i |e_i| / max_i r_i`;
//! - absolute L1 `mean_i |e_i|` (P. Negi's norm, for comparison with that harness);
//! - the best-fit scale factor `s = sum_i G_i . G(x_i) / sum_i |G(x_i)|^2` (NaN when the
//!   exact values vanish), and the relative L2 error of `G_i / s`, so that an operator that
//!   is right up to a constant factor (mean-pressure's 1/2) is measured both ways.

/// One particle's computed and exact value (up to three components) and reference size.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// The operator's value.
    pub computed: [f64; 3],
    /// The exact value.
    pub exact: [f64; 3],
    /// The reference magnitude r_i.
    pub reference: f64,
}

/// The error figures of one operator on one field in one region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Errors {
    /// Relative L2.
    pub l2: f64,
    /// Relative L-infinity.
    pub linf: f64,
    /// Absolute mean |e|.
    pub l1: f64,
    /// Best-fit scale factor.
    pub scale_factor: f64,
    /// Relative L2 of the result divided by the scale factor.
    pub l2_rescaled: f64,
    /// Particles in the region.
    pub particles: usize,
}

impl Errors {
    /// The figures of `samples` (NaN figures when there are none).
    pub fn of(samples: &[Sample]) -> Self {
        let dot = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| a[k] * b[k]).sum::<f64>();
        let diff = |s: &Sample, scale: f64| -> f64 {
            (0..3)
                .map(|k| (s.computed[k] / scale - s.exact[k]).powi(2))
                .sum::<f64>()
        };
        let reference2: f64 = samples.iter().map(|s| s.reference * s.reference).sum();
        let exact2: f64 = samples.iter().map(|s| dot(&s.exact, &s.exact)).sum();
        let fit: f64 = samples.iter().map(|s| dot(&s.computed, &s.exact)).sum();
        let scale_factor = if exact2 > 0.0 { fit / exact2 } else { f64::NAN };
        let l2_of =
            |scale: f64| (samples.iter().map(|s| diff(s, scale)).sum::<f64>() / reference2).sqrt();
        let abs_errors = || samples.iter().map(|s| diff(s, 1.0).sqrt());
        let max_reference = samples.iter().map(|s| s.reference).fold(0.0, f64::max);
        let count = samples.len();
        Self {
            l2: l2_of(1.0),
            linf: crate::report::max_nan(abs_errors()) / max_reference,
            l1: abs_errors().sum::<f64>() / count as f64,
            scale_factor,
            l2_rescaled: l2_of(scale_factor),
            particles: count,
        }
    }
}
