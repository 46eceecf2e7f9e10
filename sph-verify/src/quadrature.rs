//! Numerical integration and differentiation used by the checks.

/// Gauss-Legendre nodes and weights on [-1, 1] for `n` points, by Newton iteration on the
/// Legendre polynomial P_n (Golub & Welsch would do as well; Newton is exact to round-off
/// from the Chebyshev starting guesses for the n used here). Exact for polynomials of
/// degree <= 2n - 1.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let mut x = (std::f64::consts::PI * (k as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre(n, x);
                let step = p / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre(n, x);
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let k = k as f64;
        (p0, p1) = (p1, ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k);
    }
    let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, dp)
}

/// Composite Gauss-Legendre integral of `f` over [a, b] with `panels` equal panels of
/// `rule` (from [`gauss_legendre`]). Exact to round-off for a piecewise polynomial of degree
/// <= 2n - 1 whose break points fall on panel boundaries.
pub fn integrate(
    f: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    panels: usize,
    rule: &[(f64, f64)],
) -> f64 {
    let width = (b - a) / panels as f64;
    (0..panels)
        .map(|p| {
            let centre = a + (p as f64 + 0.5) * width;
            rule.iter()
                .map(|&(x, w)| w * f(centre + 0.5 * width * x))
                .sum::<f64>()
                * 0.5
                * width
        })
        .sum()
}

/// Fourth-order central first derivative:
/// `(f(x-2d) - 8 f(x-d) + 8 f(x+d) - f(x+2d)) / (12 d)`, truncation error `d^4/30 f^(5)`.
pub fn first_derivative(f: impl Fn(f64) -> f64, x: f64, d: f64) -> f64 {
    (f(x - 2.0 * d) - 8.0 * f(x - d) + 8.0 * f(x + d) - f(x + 2.0 * d)) / (12.0 * d)
}

/// Fourth-order central second derivative:
/// `(-f(x-2d) + 16 f(x-d) - 30 f(x) + 16 f(x+d) - f(x+2d)) / (12 d^2)`, truncation error
/// `d^4/90 f^(6)`, round-off about `64 eps |f| / (12 d^2)`.
pub fn second_derivative(f: impl Fn(f64) -> f64, x: f64, d: f64) -> f64 {
    (-f(x - 2.0 * d) + 16.0 * f(x - d) - 30.0 * f(x) + 16.0 * f(x + d) - f(x + 2.0 * d))
        / (12.0 * d * d)
}
