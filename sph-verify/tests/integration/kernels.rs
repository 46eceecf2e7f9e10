//! The kernel check, each assertion paired with a deliberately wrong kernel that must fail it.

use super::table::row_starting;
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::*;
use sph_verify::checks::Size;
use sph_verify::checks::kernels::{
    self, DERIVATIVE_TOLERANCE, INTEGRAL_TOLERANCE, KernelCheckConfig, continuous_figures,
    integral, lattice_figures,
};
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::report::{Criterion, Report, SummaryRow, Verdict};

/// A kernel whose normalisation constant is off by `FACTOR` (a typo in a constant).
#[derive(Debug, Clone, Copy)]
struct Scaled<K>(K);
const FACTOR: f64 = 1.01;

impl<V: Vector, K: Kernel<V>> Kernel<V> for Scaled<K> {
    fn from_valid_support(h: f64) -> Self {
        Self(K::from_valid_support(h))
    }
    fn support(&self) -> f64 {
        self.0.support()
    }
    fn w(&self, r: f64) -> f64 {
        FACTOR * self.0.w(r)
    }
    fn dw_dr(&self, r: f64) -> f64 {
        FACTOR * self.0.dw_dr(r)
    }
    fn laplacian(&self, r: f64) -> f64 {
        FACTOR * self.0.laplacian(r)
    }
}

/// A kernel whose gradient has the wrong sign (the r_ij = r_j - r_i mix-up).
#[derive(Debug, Clone, Copy)]
struct FlippedGradient<K>(K);

impl<V: Vector, K: Kernel<V>> Kernel<V> for FlippedGradient<K> {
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
        -self.0.dw_dr(r)
    }
    fn laplacian(&self, r: f64) -> f64 {
        self.0.laplacian(r)
    }
}

/// W of one kernel with the Laplacian of another.
#[derive(Debug, Clone, Copy)]
struct WrongLaplacian<K, L>(K, L);

impl<V: Vector, K: Kernel<V>, L: Kernel<V>> Kernel<V> for WrongLaplacian<K, L> {
    fn from_valid_support(h: f64) -> Self {
        Self(K::from_valid_support(h), L::from_valid_support(h))
    }
    fn support(&self) -> f64 {
        self.0.support()
    }
    fn w(&self, r: f64) -> f64 {
        self.0.w(r)
    }
    fn dw_dr(&self, r: f64) -> f64 {
        self.0.dw_dr(r)
    }
    fn laplacian(&self, r: f64) -> f64 {
        self.1.laplacian(r)
    }
}

fn full_check() -> kernels::KernelCheck {
    kernels::run(&KernelCheckConfig::new(Size::Quick), &Progress::hidden())
}

#[test]
fn every_kernel_integrates_to_one() {
    for c in full_check().continuous {
        let error = (c.integral - 1.0).abs();
        assert!(
            error < INTEGRAL_TOLERANCE,
            "{} {}D: |I - 1| = {error:e} >= {INTEGRAL_TOLERANCE:e} (exact quadrature, round-off only)",
            c.kernel,
            c.dim
        );
    }
}

#[test]
fn control_a_constant_off_by_one_percent_fails_the_normalisation() {
    let wrong = integral::<DVec3, _>(&Scaled(Poly6::<DVec3>::new(0.5)));
    assert!((wrong - 1.0).abs() > INTEGRAL_TOLERANCE, "I = {wrong}");
    assert!(
        (wrong - FACTOR).abs() < 1e-12,
        "the quadrature must see exactly the 1 %: {wrong}"
    );
    let wrong_2d = integral::<DVec2, _>(&Scaled(WendlandC2::<DVec2>::new(2.0)));
    assert!(
        (wrong_2d - 1.0).abs() > INTEGRAL_TOLERANCE,
        "I = {wrong_2d}"
    );
}

#[test]
fn derivatives_match_finite_differences_where_they_are_exact() {
    for c in full_check().continuous {
        assert!(
            c.dw_dr_error < DERIVATIVE_TOLERANCE,
            "{} {}D dW/dr: {:e} >= {DERIVATIVE_TOLERANCE:e} (4th-order FD, d = 1e-4 h)",
            c.kernel,
            c.dim,
            c.dw_dr_error
        );
        if c.laplacian_declared_exact {
            assert!(
                c.laplacian_error < DERIVATIVE_TOLERANCE,
                "{} {}D Laplacian: {:e} >= {DERIVATIVE_TOLERANCE:e}",
                c.kernel,
                c.dim,
                c.laplacian_error
            );
        }
    }
}

/// The usual 2D viscosity Laplacian (Müller et al. 2003, eq. 22, written for 3D) is not the
/// Laplacian of its W in 2D. The check must show that, not hide it: the mismatch is of order
/// one, and it is the only such kernel.
#[test]
fn the_2d_viscosity_laplacian_is_shown_to_be_a_substitute() {
    let check = full_check();
    let substitutes: Vec<_> = check
        .continuous
        .iter()
        .filter(|c| !c.laplacian_declared_exact)
        .collect();
    assert_eq!(substitutes.len(), 1);
    let c = substitutes[0];
    assert_eq!((c.kernel, c.dim), (KernelName::Viscosity, 2));
    assert!(
        c.laplacian_error > 0.1,
        "mismatch {} should be of order one",
        c.laplacian_error
    );
}

#[test]
fn control_a_flipped_gradient_and_a_foreign_laplacian_fail_the_derivative_check() {
    let flipped = continuous_figures::<DVec3, _>(
        &FlippedGradient(Spiky::<DVec3>::new(1.0)),
        KernelName::Spiky,
    );
    assert!(
        flipped.dw_dr_error > DERIVATIVE_TOLERANCE,
        "{}",
        flipped.dw_dr_error
    );
    let foreign = continuous_figures::<DVec2, _>(
        &WrongLaplacian(Poly6::<DVec2>::new(1.0), Spiky::<DVec2>::new(1.0)),
        KernelName::Poly6,
    );
    assert!(
        foreign.laplacian_error > DERIVATIVE_TOLERANCE,
        "{}",
        foreign.laplacian_error
    );
}

/// The lattice figures against an independent brute-force sum over explicit particle
/// positions (a finite lattice much wider than the support), for every axis of the moment.
#[test]
fn lattice_figures_match_a_brute_force_sum() {
    struct Compare(KernelName);
    impl<V: Vector> KernelVisitor<V> for Compare {
        type Output = ();
        fn visit<K: Kernel<V>>(self, k: K) {
            let dx = 0.37;
            let fast = lattice_figures::<V, K>(&k, dx, self.0);
            let (sum, moment, neighbours) = brute_force::<V, K>(&k, dx);
            // Same terms, summed in another order: relative round-off ~ n eps.
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0) || a == b;
            assert!(
                close(fast.lattice_sum, sum),
                "{} sum {} vs {sum}",
                self.0,
                fast.lattice_sum
            );
            for (axis, m) in moment.iter().enumerate() {
                assert!(
                    close(fast.gradient_moment, *m),
                    "{} axis {axis}: {} vs {m}",
                    self.0,
                    fast.gradient_moment
                );
            }
            assert_eq!(fast.neighbours, neighbours, "{}", self.0);
        }
    }
    for h_over_dx in [1.0, 1.5, 2.0, 2.7, 4.0] {
        for kernel in KernelName::ALL {
            kernel.visit::<DVec2, _>(h_over_dx * 0.37, Compare(kernel));
            kernel.visit::<DVec3, _>(h_over_dx * 0.37, Compare(kernel));
        }
    }
}

fn brute_force<V: Vector, K: Kernel<V>>(k: &K, dx: f64) -> (f64, Vec<f64>, usize) {
    let n = (k.support() / dx).ceil() as i64 + 3;
    let side = 2 * n + 1;
    let positions: Vec<V> = (0..side.pow(V::DIM as u32))
        .map(|flat| V::from_fn(|a| ((flat / side.pow(a as u32)) % side - n) as f64 * dx))
        .collect();
    let x_i = V::ZERO;
    let volume = dx.powi(V::DIM as i32);
    let mut moment = vec![0.0; V::DIM];
    let (mut sum, mut neighbours) = (0.0, 0);
    for &x_j in &positions {
        sum += volume * k.w((x_i - x_j).length());
        let g = k.grad_i(x_i, x_j);
        for (axis, m) in moment.iter_mut().enumerate() {
            *m += volume * (x_j - x_i).component(axis) * g.component(axis);
        }
        let r = (x_i - x_j).length();
        neighbours += usize::from(r > 0.0 && r < k.support());
    }
    (sum, moment, neighbours)
}

/// The spiky gradient moment at h = 2 dx is 0.88646 in 2D and 0.95629 in 3D: the lattice
/// sums `sum_j x_j^2 |dW/dr|(r_j) / r_j` over the unit lattice points with `0 < r_j < 2`,
/// computed here with the kernel written out (Müller et al. 2003, eq. 21: `|dW/dr| =
/// 30/(pi h^5) (h - r)^2` in 2D, `45/(pi h^6) (h - r)^2` in 3D). The check must give those
/// sums to round-off (1e-12, a hundred terms of order 1e-2), and they are the printed
/// figures to their five digits (5e-6).
#[test]
fn spiky_gradient_moment_at_two_spacings_is_the_lattice_sum() {
    let check = full_check();
    let at = |dim| {
        check
            .lattice_at(KernelName::Spiky, dim, 2.0)
            .unwrap()
            .gradient_moment
    };
    for (dim, printed) in [(2, 0.88646), (3, 0.95629)] {
        let h: f64 = 2.0;
        let slope = if dim == 2 {
            30.0 / (std::f64::consts::PI * h.powi(5))
        } else {
            45.0 / (std::f64::consts::PI * h.powi(6))
        };
        let zs = if dim == 2 { 0..=0 } else { -2..=2 };
        let mut moment = 0.0;
        for i in -2i32..=2 {
            for j in -2i32..=2 {
                for k in zs.clone() {
                    let x = f64::from(i);
                    let r = f64::from(i * i + j * j + k * k).sqrt();
                    if r > 0.0 && r < h {
                        moment += x * x * slope * (h - r) * (h - r) / r;
                    }
                }
            }
        }
        assert!(
            (moment - printed).abs() < 5e-6,
            "{dim}D: the hand sum {moment} is not the printed {printed}"
        );
        assert!(
            (at(dim) - moment).abs() < 1e-12,
            "{dim}D: the check's moment {} against the lattice sum {moment} (bound 1e-12: \
             round-off)",
            at(dim)
        );
    }
}

/// Two particles with positive pressure are pushed apart by form A's pair force for every
/// kernel set, at every separation inside the support: a_i . r_ij > 0 with r_ij = x_i - x_j.
/// Control: the gradient with the wrong sign pulls them together.
#[test]
fn positive_pressure_pushes_two_particles_apart_for_every_kernel_set() {
    struct PairForce;
    impl KernelSetVisitor<DVec3> for PairForce {
        type Output = Vec<f64>;
        fn visit<S: KernelSet<DVec3>>(self, set: S) -> Vec<f64> {
            let (m, rho, p) = (0.01, 1000.0, 50.0);
            (1..100)
                .map(|k| {
                    let x_i = DVec3::new(0.0, 0.0, k as f64 / 100.0 * set.support());
                    let r_ij = x_i - DVec3::ZERO;
                    let a_i = -m
                        * (p / (rho * rho) + p / (rho * rho))
                        * set.pressure().grad_i(x_i, DVec3::ZERO);
                    a_i.dot(r_ij)
                })
                .collect()
        }
    }
    for set in KernelSetName::ALL {
        let push = set.visit(0.1, PairForce);
        assert!(push.iter().all(|&p| p > 0.0), "{set}: {push:?}");
    }
    let flipped = FlippedGradient(Spiky::<DVec3>::new(0.1));
    let x_i = DVec3::new(0.05, 0.0, 0.0);
    assert!((-flipped.grad_i(x_i, DVec3::ZERO)).dot(x_i) < 0.0);
}

/// The kernel summary rows written for `check` (through the report, as a user reads them).
fn summary_of(check: &kernels::KernelCheck) -> Vec<SummaryRow> {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    kernels::write_kernel_report(&report, check).unwrap();
    report.summary_rows().unwrap()
}

const INTEGRAL_ROW: &str = "integral of W over its support, I: max abs(I - 1)";
const DW_DR_ROW: &str = "max scaled error of dW/dr";
const LAPLACIAN_ROW: &str = "max scaled error of the Laplacian";

/// The rows as numbers: (a) and (b) judged against their tolerances (`<`), each the worst of
/// its figures; the declared substitute and the lattice figures findings, with the check's
/// own values.
#[test]
fn summary_rows_judge_the_worst_figures_against_the_tolerances() {
    let check = full_check();
    let rows = summary_of(&check);
    // 3 judged rows, 1 substitute, 5 kernels x 2 lattice figures.
    assert_eq!(rows.len(), 3 + 1 + 10, "{rows:#?}");
    let worst_integral = check
        .continuous
        .iter()
        .map(|c| (c.integral - 1.0).abs())
        .fold(0.0, f64::max);
    for (item, value, tolerance) in [
        (INTEGRAL_ROW, Some(worst_integral), INTEGRAL_TOLERANCE),
        (DW_DR_ROW, None, DERIVATIVE_TOLERANCE),
        (LAPLACIAN_ROW, None, DERIVATIVE_TOLERANCE),
    ] {
        let r = row_starting(&rows, item);
        assert_eq!(r.verdict, Verdict::Pass, "{r:?}");
        assert_eq!(r.criterion(), Some(Criterion::below(tolerance)), "{r:?}");
        assert_eq!(r.unit, "", "{r:?}");
        if let Some(value) = value {
            assert_eq!(r.value, value, "{r:?}");
        }
    }
    let substitute = row_starting(&rows, "scaled mismatch of the viscosity 2D Laplacian");
    assert_eq!(substitute.verdict, Verdict::Finding, "{substitute:?}");
    assert!(substitute.value > 0.1, "{substitute:?}");
    let spiky = row_starting(&rows, "spiky: gradient moment");
    assert_eq!(spiky.verdict, Verdict::Finding, "{spiky:?}");
    assert_eq!(
        spiky.value,
        check
            .lattice_at(KernelName::Spiky, 2, 2.0)
            .unwrap()
            .gradient_moment
    );
    assert!(spiky.text.contains("3D: 0.9563"), "{spiky:?}");
    assert!(
        rows.iter()
            .all(|r| !r.item.contains('|') && !r.text.contains('|'))
    );
}

/// The control: a kernel whose constant is off by 1 % fails the integral row, a flipped
/// gradient the dW/dr row, a foreign Laplacian the Laplacian row; and a NaN figure fails its
/// row (regression: the maxima folded from 0 with `f64::max`, which drops NaN, so a NaN
/// error passed as 0).
#[test]
fn control_wrong_kernels_and_nan_figures_fail_the_summary_rows() {
    let mut check = full_check();
    let scaled = integral::<DVec3, _>(&Scaled(Poly6::<DVec3>::new(1.0)));
    check.continuous[0].integral = scaled;
    check.continuous[1].dw_dr_error = continuous_figures::<DVec3, _>(
        &FlippedGradient(Spiky::<DVec3>::new(1.0)),
        KernelName::Spiky,
    )
    .dw_dr_error;
    let exact = check
        .continuous
        .iter()
        .position(|c| c.laplacian_declared_exact)
        .unwrap();
    check.continuous[exact].laplacian_error = continuous_figures::<DVec2, _>(
        &WrongLaplacian(Poly6::<DVec2>::new(1.0), Spiky::<DVec2>::new(1.0)),
        KernelName::Poly6,
    )
    .laplacian_error;
    let rows = summary_of(&check);
    for item in [INTEGRAL_ROW, DW_DR_ROW, LAPLACIAN_ROW] {
        let r = row_starting(&rows, item);
        assert_eq!(r.verdict, Verdict::Fail, "{r:?}");
    }
    assert!((row_starting(&rows, INTEGRAL_ROW).value - (FACTOR - 1.0)).abs() < 1e-12);

    let mut check = full_check();
    check.continuous[2].integral = f64::NAN;
    check.continuous[2].dw_dr_error = f64::NAN;
    check.continuous[exact].laplacian_error = f64::NAN;
    let rows = summary_of(&check);
    for item in [INTEGRAL_ROW, DW_DR_ROW, LAPLACIAN_ROW] {
        let r = row_starting(&rows, item);
        assert_eq!(r.verdict, Verdict::Fail, "{r:?}");
        assert!(r.value.is_nan(), "{r:?}");
    }
}
