//! The divergence check: operator exactness and lattice moments (with a wrong kernel gradient
//! and a wrong correction as controls), convergence on the periodic lattice, the report's
//! numbers recomputed by an independent O(n^2) loop, the mean-pressure scale factor, and the
//! projection (with the gradient's sign flipped as the control).

use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{CubicSpline, Kernel, KernelSetName, Vector, WendlandC2};
use sph_verify::checks::divergence::errors::{Errors, Sample};
use sph_verify::checks::divergence::fields::ScalarField;
use sph_verify::checks::divergence::operators::{
    Divergence, Gradient, Matrix, corrections, gradient,
};
use sph_verify::checks::divergence::particles::{
    Boundary, Density, Layout, ParticleSet, RHO0, Region,
};
use sph_verify::checks::divergence::projection::{Laplacian, MAX_ITERATIONS, TOLERANCE, project};
use sph_verify::checks::divergence::{self, DivergenceCheckConfig, Operator};
use sph_verify::checks::kernels::lattice_figures;
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::report::{Criterion, SummaryRow, Verdict};

use super::table::{Table, assert_printed, assert_same};

/// A kernel whose gradient constant is off by 5 % (W itself is right).
#[derive(Debug, Clone, Copy)]
struct WrongGradient<K>(K);

impl<V: Vector, K: Kernel<V>> Kernel<V> for WrongGradient<K> {
    fn from_valid_support(h: f64) -> Self {
        Self(K::from_valid_support(h))
    }
    fn support(&self) -> f64 {
        self.0.support()
    }
    fn w(&self, r: f64) -> f64 {
        self.0.w(r)
    }
    fn dw_dr(&self, r: f64) -> f64 {
        1.05 * self.0.dw_dr(r)
    }
    fn laplacian(&self, r: f64) -> f64 {
        self.0.laplacian(r)
    }
}

fn layout(n: usize, h_over_dx: f64, perturbation: f64, boundary: Boundary) -> Layout {
    Layout {
        n,
        h_over_dx,
        perturbation,
        boundary,
        seed: divergence::SEED,
    }
}

/// Relative round-off bound of a neighbour sum: the terms are O(f/h) and there are at most
/// ~120 of them (h/dx = 3 in 3D), each with a relative error of a few ulp, and the moment
/// matrix's condition number is below 10 here: 120 * 10 * 1e-16 ~ 1e-13, so 1e-11.
const SUM_ROUND_OFF: f64 = 1e-11;

/// The largest |G_i - g| / |g| over all fluid particles of a set, for the linear field.
fn linear_error<V: Vector, K: Kernel<V>>(
    set: &ParticleSet<V>,
    kernel: &K,
    op: Gradient,
    correction: &[Matrix],
    members: &[usize],
    expected: impl Fn(V) -> V,
) -> f64 {
    let f = set.scalar(|x| ScalarField::Linear.value(x));
    let g = gradient(set, kernel, op, &f, correction);
    members
        .iter()
        .map(|&i| {
            let exact = expected(ScalarField::Linear.gradient(set.positions[i]));
            (g[i] - exact).length() / exact.length()
        })
        .fold(0.0, f64::max)
}

fn corrected_is_exact<V: Vector>() {
    for perturbation in [0.0, 0.1, 0.3] {
        let l = layout(12, 2.0, perturbation, Boundary::FreeSurface);
        let kernel = CubicSpline::<V>::new(l.h());
        let set = ParticleSet::<V>::new(l, Density::Summation, &kernel);
        let all: Vec<usize> = (0..set.fluid).collect();
        let correction = corrections(&set, &kernel);
        let error = linear_error(&set, &kernel, Gradient::Corrected, &correction, &all, |g| g);
        assert!(
            error < SUM_ROUND_OFF,
            "{}D eps {perturbation}: {error:e}",
            V::DIM
        );
        // The same set with a 5 % wrong kernel gradient stays exact: the correction
        // reproduces linear fields for any gradient weights (M^-T M^T g = g), so its control
        // is a wrong correction: the diagonal of M only (normalising each axis by its own
        // moment), which drops the off-diagonal moments of an edge or a disordered support.
        let wrong = WrongGradient(kernel);
        let error = linear_error(
            &set,
            &wrong,
            Gradient::Corrected,
            &corrections(&set, &wrong),
            &all,
            |g| g,
        );
        assert!(error < SUM_ROUND_OFF, "wrong kernel, corrected: {error:e}");
        let diagonal: Vec<Matrix> = correction
            .iter()
            .map(|m| diagonal_correction::<V>(m))
            .collect();
        let error = linear_error(&set, &kernel, Gradient::Corrected, &diagonal, &all, |g| g);
        assert!(
            error > 1e-2,
            "a diagonal-only correction must fail: {error:e}"
        );
    }
}

/// The diagonal-only correction `diag(1 / M_aa)` from the full `M^-T`, by inverting it back.
fn diagonal_correction<V: Vector>(inverse_t: &Matrix) -> Matrix {
    let m = inverse_t.inverse_transpose(V::DIM);
    Matrix(std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            if a == b && a < V::DIM {
                1.0 / m.0[a][a]
            } else {
                0.0
            }
        })
    }))
}

#[test]
fn the_corrected_gradient_is_exact_on_linear_fields() {
    corrected_is_exact::<DVec2>();
    corrected_is_exact::<DVec3>();
}

/// On a regular lattice, more than 2h from the faces (so that no neighbour's own support
/// reaches them, and every neighbour has the full lattice's density), the difference
/// gradient of `g . x` is `(M / S) g`, with Check 1's gradient moment M and lattice sum S
/// (the summation volume is `dx^D / S`); a 5 % wrong gradient misses it by its 5 %.
fn difference_is_the_lattice_moment<V: Vector>() {
    for h_over_dx in [1.5, 2.0, 3.0] {
        let l = layout(16, h_over_dx, 0.0, Boundary::FreeSurface);
        let kernel = WendlandC2::<V>::new(l.h());
        let set = ParticleSet::<V>::new(l, Density::Summation, &kernel);
        let figures = lattice_figures(&kernel, l.dx(), sph_core::kernels::KernelName::WendlandC2);
        let factor = figures.gradient_moment / figures.lattice_sum;
        let interior: Vec<usize> = (0..set.fluid)
            .filter(|&i| set.sites[i].edge_distance > 2.0 * h_over_dx)
            .collect();
        assert!(!interior.is_empty());
        let error = linear_error(&set, &kernel, Gradient::Difference, &[], &interior, |g| {
            g * factor
        });
        assert!(
            error < SUM_ROUND_OFF,
            "{}D h/dx {h_over_dx}: {error:e}",
            V::DIM
        );
        let wrong = WrongGradient(kernel);
        let error = linear_error(&set, &wrong, Gradient::Difference, &[], &interior, |g| {
            g * factor
        });
        assert!(
            (error - 0.05).abs() < 1e-9,
            "the wrong gradient is off by its 5 %: {error:e}"
        );
    }
}

#[test]
fn the_difference_gradient_is_the_lattice_moment_times_the_gradient() {
    difference_is_the_lattice_moment::<DVec2>();
    difference_is_the_lattice_moment::<DVec3>();
}

/// The interior L2 error of `op` on phi, regular periodic lattice, h/dx = 2, at N.
fn periodic_phi_error(n: usize, op: Gradient) -> Errors {
    let l = layout(n, 2.0, 0.0, Boundary::Periodic);
    let kernel = WendlandC2::<DVec2>::new(l.h());
    let set = ParticleSet::<DVec2>::new(l, Density::Summation, &kernel);
    let f = set.scalar(|x| ScalarField::Phi.value(x));
    let correction = corrections(&set, &kernel);
    let g = gradient(&set, &kernel, op, &f, &correction);
    let samples: Vec<Sample> = set
        .members(Region::Interior)
        .iter()
        .map(|&i| {
            let exact = ScalarField::Phi.gradient(set.positions[i]);
            Sample {
                computed: [g[i].x, g[i].y, 0.0],
                exact: [exact.x, exact.y, 0.0],
                reference: exact.length(),
            }
        })
        .collect();
    Errors::of(&samples)
}

/// The corrected gradient converges at second order in kh on the periodic lattice (the
/// symbol of a symmetric stencil errs by O((kh)^2)); the uncorrected difference form stops
/// at the lattice floor `1 - M/S` (Quinlan et al. 2006), which is the control.
#[test]
fn interior_errors_fall_with_n_on_the_periodic_lattice() {
    let errors: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| periodic_phi_error(n, Gradient::Corrected).l2)
        .collect();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (1.8..2.2).contains(&order),
            "corrected: order {order} from {pair:?}"
        );
    }
    let difference = periodic_phi_error(64, Gradient::Difference).l2;
    let kernel = WendlandC2::<DVec2>::new(2.0 / 64.0);
    let figures = lattice_figures(
        &kernel,
        1.0 / 64.0,
        sph_core::kernels::KernelName::WendlandC2,
    );
    let floor = 1.0 - figures.gradient_moment / figures.lattice_sum;
    // The floor, plus the symbol's own O((kh)^2) error, which is the corrected form's error
    // (errors[2]) to first order: the difference form sits on its floor, far above zero.
    assert!(
        floor > 0.05,
        "Wendland's lattice moment at h/dx = 2 is {floor} off"
    );
    assert!(
        (difference - floor).abs() < 2.0 * errors[2],
        "{difference} against floor {floor}"
    );
}

/// On the regular periodic lattice every density is equal, so mean-pressure is exactly half
/// of form A and pressure-sum exactly form A: their scale factors' ratios to form A's are 1/2
/// and 1 to round-off; each is the other's control.
#[test]
fn the_mean_pressure_scale_factor_is_one_half() {
    for n in [16, 32] {
        let a = periodic_phi_error(n, Gradient::FormA).scale_factor;
        let b = periodic_phi_error(n, Gradient::MeanPressure).scale_factor;
        let b_prime = periodic_phi_error(n, Gradient::PressureSum).scale_factor;
        assert!(
            (b / a - 0.5).abs() < SUM_ROUND_OFF,
            "mean-pressure: {}",
            b / a
        );
        assert!(
            (b_prime / a - 1.0).abs() < SUM_ROUND_OFF,
            "pressure-sum: {}",
            b_prime / a
        );
        assert!((b / a - 1.0).abs() > 0.4 && (b_prime / a - 0.5).abs() > 0.4);
    }
}

/// The form-A gradient of the linear field on the free-surface square (N = 12, h/dx = 2,
/// cubic set, perturbed 0.3) by an O(n^2) loop over every pair with the kernel directly, and
/// the boundary-layer L2 by the formula: equal to the check's row to round-off.
#[test]
fn the_reported_numbers_are_recomputed_by_a_direct_loop() {
    let l = layout(12, 2.0, 0.3, Boundary::FreeSurface);
    let config = DivergenceCheckConfig {
        n_2d: vec![12],
        n_3d: vec![],
        h_over_dx: vec![2.0],
        perturbations: vec![0.3],
        kernel_sets: vec![KernelSetName::Cubic],
        projection_n_2d: vec![],
        projection_n_3d: vec![],
        projection_h_over_dx: vec![],
        projection_perturbations: vec![],
    };
    let check = divergence::run(&config, &Progress::hidden());
    let row = check
        .operators
        .iter()
        .find(|r| {
            r.case.layout == l
                && r.case.density == Density::Summation
                && r.operator == Operator::Gradient(Gradient::FormA)
                && r.field == "linear"
                && r.region == Region::BoundaryLayer
        })
        .expect("the check has the row");
    let kernel = CubicSpline::<DVec2>::new(l.h());
    let set = ParticleSet::<DVec2>::new(l, Density::Summation, &kernel);
    let x = &set.positions;
    let m = RHO0 * l.dx() * l.dx();
    let rho: Vec<f64> = x
        .iter()
        .map(|&xi| x.iter().map(|&xj| m * kernel.w((xi - xj).length())).sum())
        .collect();
    let f: Vec<f64> = x.iter().map(|&p| 2.0 + 3.0 * p.x - 2.0 * p.y).collect();
    let (mut e2, mut g2) = (0.0, 0.0);
    for i in set.members(Region::BoundaryLayer) {
        let mut g = DVec2::ZERO;
        for j in 0..x.len() {
            g += kernel.grad_w(x[i] - x[j])
                * (rho[i] * m * (f[i] / (rho[i] * rho[i]) + f[j] / (rho[j] * rho[j])));
        }
        e2 += (g - DVec2::new(3.0, -2.0)).length_squared();
        g2 += 13.0;
    }
    let direct = (e2 / g2).sqrt();
    assert!(
        (row.errors.l2 - direct).abs() < SUM_ROUND_OFF * direct,
        "check {} against direct {direct}",
        row.errors.l2
    );
}

/// CG stops at `||r||_V <= TOLERANCE ||b||_V`; with D G the residual is `D u` itself, so the
/// unweighted RMS ratio is at most TOLERANCE sqrt(max V / min V) (the weights' spread).
fn derived_reduction(set: &ParticleSet<DVec2>) -> f64 {
    let (lo, hi) = set
        .volume
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    TOLERANCE * (hi / lo).sqrt()
}

/// With `L = D G` on the particles psi lives on, the divergence left is the solver's
/// residual: reduced by at least [`derived_reduction`] (periodic, free surface). With walls,
/// D u* takes the walls and L does not (the discrete Neumann condition), so only the
/// approach to u_df is asserted there.
#[test]
fn the_projection_removes_the_divergence_and_approaches_u_df() {
    let pair = (Divergence::PressureSum, Gradient::Difference);
    for boundary in Boundary::ALL {
        let mut u_errors = Vec::new();
        for n in [16, 32] {
            let l = layout(n, 2.0, 0.0, boundary);
            let kernel = WendlandC2::<DVec2>::new(l.h());
            let set = ParticleSet::<DVec2>::new(l, Density::Summation, &kernel);
            let p = project(&set, &kernel, pair, Laplacian::Composed, 1.0);
            assert!(p.iterations < MAX_ITERATIONS && p.residual <= TOLERANCE);
            let interior = &p.regions[0];
            if !matches!(boundary, Boundary::Walls(_)) {
                let bound = derived_reduction(&set);
                assert!(
                    interior.div_after <= bound * interior.div_before,
                    "{boundary:?} N {n}: {} / {} above {bound:e}",
                    interior.div_after,
                    interior.div_before
                );
            }
            u_errors.push(interior.u_error);
            // The control: the update with its sign flipped adds grad psi instead.
            let flipped = project(&set, &kernel, pair, Laplacian::Composed, -1.0);
            let f = &flipped.regions[0];
            assert!(
                f.u_error > 1.0,
                "{boundary:?}: flipped u error {}",
                f.u_error
            );
            assert!(
                f.div_after > f.div_before,
                "{boundary:?}: flipped divergence fell"
            );
        }
        // u* is 100 % off u_df (|grad phi| = |u_df| in the mean); the projection must be
        // far closer, and closer at the finer resolution. On the regular periodic lattice
        // each component of u_df and grad phi is a Fourier mode, an eigenvector of every
        // operator here, and the discrete D annihilates u_df (the symbol is the same on both
        // axes), so the split is exact to round-off there.
        match boundary {
            Boundary::Periodic => assert!(u_errors.iter().all(|&e| e < 1e-10), "{u_errors:?}"),
            _ => assert!(
                u_errors[1] < 0.5 && u_errors[1] < u_errors[0],
                "{boundary:?}: {u_errors:?}"
            ),
        }
    }
}

#[test]
fn the_report_writes_its_tables_plots_and_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let report = sph_verify::report::Report::new(dir.path(), sections()).unwrap();
    let mut config = DivergenceCheckConfig::new(sph_verify::checks::Size::Quick);
    config.n_2d = vec![8, 16];
    config.n_3d = vec![8];
    config.h_over_dx = vec![2.0];
    config.kernel_sets = vec![KernelSetName::WendlandC2, KernelSetName::Muller];
    config.projection_n_2d = vec![8, 16];
    config.projection_n_3d = vec![];
    let check = divergence::run(&config, &Progress::hidden());
    let files = divergence::write_divergence_report(&report, &check).unwrap();
    for name in [
        "divergence.csv.gz",
        "projection.csv",
        "divergence_orders.csv.gz",
        "divergence.md",
        "summary.md",
    ] {
        assert!(files.iter().any(|f| f.ends_with(name)), "{name} missing");
    }
    let operators = Table::read(&dir.path().join("results/divergence.csv.gz"));
    let header = operators.header.join(",");
    for column in [
        "dim",
        "layout",
        "perturbation",
        "boundary",
        "h_over_dx",
        "n",
        "kernel_set",
        "operator",
        "field",
        "region",
        "l2_error",
        "linf_error",
        "scale_factor",
        "l2_error_rescaled",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "column {column} missing from {header}"
        );
    }
    let projection = std::fs::read_to_string(dir.path().join("results/projection.csv")).unwrap();
    let header = projection.lines().next().unwrap();
    for column in [
        "divergence",
        "laplacian",
        "div_before",
        "div_after",
        "u_error",
        "psi_error",
        "iterations",
        "residual",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "column {column} missing from {header}"
        );
    }
    // The tables hold the check's numbers, row by row, to their four printed digits.
    assert_eq!(operators.len(), check.operators.len());
    let of = |f: fn(&Errors) -> f64| -> Vec<f64> {
        check.operators.iter().map(|r| f(&r.errors)).collect()
    };
    assert_printed("l2_error", &operators.numbers("l2_error"), &of(|e| e.l2));
    assert_printed(
        "linf_error",
        &operators.numbers("linf_error"),
        &of(|e| e.linf),
    );
    assert_printed(
        "scale_factor",
        &operators.numbers("scale_factor"),
        &of(|e| e.scale_factor),
    );
    let particles: Vec<f64> = of(|e| e.particles as f64);
    assert_same("particles", &operators.numbers("particles"), &particles);
    let projections = Table::read(&dir.path().join("results/projection.csv"));
    let regions: Vec<_> = check
        .projections
        .iter()
        .flat_map(|p| p.projection.regions.iter())
        .collect();
    assert_eq!(projections.len(), regions.len());
    let (before, after, u): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        regions.iter().map(|f| f.div_before).collect(),
        regions.iter().map(|f| f.div_after).collect(),
        regions.iter().map(|f| f.u_error).collect(),
    );
    assert_printed("div_before", &projections.numbers("div_before"), &before);
    assert_printed("div_after", &projections.numbers("div_after"), &after);
    assert_printed("u_error", &projections.numbers("u_error"), &u);
    // The summary rows, typed: the claim rows give the share of the comparisons in which the
    // candidate is below form A, recounted here for pressure-sum from the check's numbers.
    let rows: Vec<SummaryRow> = report
        .summary_rows()
        .unwrap()
        .into_iter()
        .filter(|r| r.check == "divergence")
        .collect();
    let claims: Vec<&SummaryRow> = rows
        .iter()
        .filter(|r| r.item.starts_with("notes' claim near a free surface"))
        .collect();
    assert_eq!(claims.len(), 3);
    for row in &claims {
        assert_eq!((row.verdict, row.unit.as_str()), (Verdict::Finding, "%"));
        assert!((0.0..=100.0).contains(&row.value), "{row:?}");
    }
    let compared: Vec<(f64, f64)> = check
        .operators
        .iter()
        .filter(|a| {
            a.case.is_valid()
                && a.case.density == Density::Summation
                && a.case.layout.boundary == Boundary::FreeSurface
                && a.region == Region::BoundaryLayer
                && a.operator == Operator::Gradient(Gradient::FormA)
        })
        .filter_map(|a| {
            let b = check.operators.iter().find(|b| {
                b.operator == Operator::Gradient(Gradient::PressureSum)
                    && b.case == a.case
                    && b.field == a.field
                    && b.region == a.region
            })?;
            Some((b.errors.l2, a.errors.l2))
        })
        .collect();
    assert!(!compared.is_empty());
    let below = compared.iter().filter(|(b, a)| b < a).count();
    let pressure_sum = claims
        .iter()
        .find(|r| r.item.contains("pressure-sum"))
        .expect("the pressure-sum claim row");
    assert_eq!(
        pressure_sum.value,
        100.0 * below as f64 / compared.len() as f64
    );
    // The round-off rows: judged below 1e-10, and passing.
    let judged: Vec<&SummaryRow> = rows.iter().filter(|r| r.criterion().is_some()).collect();
    assert_eq!(judged.len(), 3);
    for row in &judged {
        assert_eq!(row.criterion(), Some(Criterion::below(1e-10)), "{row:?}");
        assert!(row.value < 1e-10, "{row:?}");
        assert_eq!(row.verdict, Verdict::Pass, "{row:?}");
    }
    assert!(rows.iter().all(|r| r.verdict != Verdict::Fail), "{rows:?}");
    assert!(
        rows.iter().all(|r| r.text.chars().count() <= 160),
        "{rows:?}"
    );
    // The page's findings table shows the same rows as the summary.
    let page = std::fs::read_to_string(dir.path().join("results/divergence.md")).unwrap();
    for row in &rows {
        let line = format!(
            "| {} | {} | {} | {} | {} |",
            row.item,
            row.value_markdown(),
            row.criterion_markdown(),
            row.verdict.as_markdown(),
            row.text
        );
        assert!(page.contains(&line), "{line} not on the page");
    }
    assert!(dir.path().join("plots/divergence_error_maps.png").exists());
}
