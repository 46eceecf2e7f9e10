//! The kernel check's tables, plots and summary rows.

use super::{
    ContinuousFigures, DERIVATIVE_TOLERANCE, INTEGRAL_TOLERANCE, KernelCheck, LatticeFigures, NAME,
};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow, format_figure, max_nan};
use serde::Serialize;
use sph_kernels::glam::{DVec2, DVec3};
use sph_kernels::{Kernel, KernelName, KernelVisitor, Vector};
use std::path::PathBuf;

/// The h/dx at which the summary quotes the lattice figures.
const QUOTED_H_OVER_DX: f64 = 2.0;

/// A figure of one lattice measurement.
type LatticeValue = fn(&LatticeFigures) -> f64;

/// One row of `kernels.csv`.
#[derive(Debug, Serialize)]
struct KernelRow {
    kernel: KernelName,
    dim: usize,
    quantity: &'static str,
    value: f64,
    reference: f64,
    error: f64,
    tolerance: Option<f64>,
    pass: &'static str,
    note: &'static str,
}

/// Writes `kernels.csv`, `kernel_lattice.csv`, the kernel plots and the summary rows.
pub fn write_kernel_report(
    report: &Report,
    check: &KernelCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut rows: Vec<KernelRow> = check.continuous.iter().flat_map(continuous_rows).collect();
    rows.extend(
        check
            .lattice
            .iter()
            .filter(|l| is_quoted(l))
            .flat_map(lattice_rows),
    );
    let mut files = vec![
        report.write_csv("kernels.csv", rows)?,
        report.write_csv("kernel_lattice.csv", &check.lattice)?,
    ];
    files.extend(report.save_figure("kernel_shapes", &shapes_figure())?);
    for dim in [2, 3] {
        files.extend(report.save_figure(
            &format!("kernel_lattice_{dim}d"),
            &lattice_figure(check, dim),
        )?);
    }
    files.push(report.update_summary(NAME, &summary_rows(check))?);
    Ok(files)
}

fn is_quoted(l: &LatticeFigures) -> bool {
    (l.h_over_dx - QUOTED_H_OVER_DX).abs() < 1e-9
}

fn pass_text(ok: bool) -> &'static str {
    if ok { "yes" } else { "no" }
}

fn continuous_rows(c: &ContinuousFigures) -> [KernelRow; 3] {
    let row = |quantity, value: f64, reference: f64, tolerance: f64, note| KernelRow {
        kernel: c.kernel,
        dim: c.dim,
        quantity,
        value,
        reference,
        error: (value - reference).abs(),
        tolerance: Some(tolerance),
        pass: pass_text((value - reference).abs() < tolerance),
        note,
    };
    let laplacian_note = if c.laplacian_declared_exact {
        "true Laplacian of W"
    } else {
        "declared substitute 40/(pi h^5)(h-r): not the Laplacian of W"
    };
    [
        row(
            "integral",
            c.integral,
            1.0,
            INTEGRAL_TOLERANCE,
            "Gauss-Legendre, 16x8 points",
        ),
        row(
            "dw_dr_vs_fd",
            c.dw_dr_error,
            0.0,
            DERIVATIVE_TOLERANCE,
            "scaled max error",
        ),
        row(
            "laplacian_vs_fd",
            c.laplacian_error,
            0.0,
            DERIVATIVE_TOLERANCE,
            laplacian_note,
        ),
    ]
}

fn lattice_rows(l: &LatticeFigures) -> [KernelRow; 2] {
    let row = |quantity, value: f64| KernelRow {
        kernel: l.kernel,
        dim: l.dim,
        quantity,
        value,
        reference: 1.0,
        error: (value - 1.0).abs(),
        tolerance: None,
        pass: "n/a",
        note: "ideal lattice, h = 2 dx",
    };
    [
        row("lattice_sum", l.lattice_sum),
        row("gradient_moment", l.gradient_moment),
    ]
}

/// The summary rows: the three judged figures of (a) and (b), each the worst over the
/// kernels and dimensions it covers (NaN if any is NaN, or none is covered, so that neither
/// passes); the mismatch of every declared substitute Laplacian; and, per kernel, the lattice
/// sum and the gradient moment at h = 2 dx (2D as the value, 3D in the note).
fn summary_rows(check: &KernelCheck) -> Vec<SummaryRow> {
    let worst = |error: fn(&ContinuousFigures) -> f64, exact_only: bool| {
        let of: Vec<&ContinuousFigures> = check
            .continuous
            .iter()
            .filter(|c| !exact_only || c.laplacian_declared_exact)
            .collect();
        let max = max_nan(of.iter().map(|c| error(c)));
        let at = of
            .iter()
            .max_by(|a, b| error(a).total_cmp(&error(b)))
            .map_or_else(String::new, |c| format!("{} {}D", c.kernel, c.dim));
        (max, at, of.len())
    };
    let (integral, integral_at, _) = worst(|c| (c.integral - 1.0).abs(), false);
    let (dw_dr, dw_dr_at, _) = worst(|c| c.dw_dr_error, false);
    let (laplacian, laplacian_at, exact) = worst(|c| c.laplacian_error, true);
    let mut rows = vec![
        SummaryRow::judged(
            NAME,
            "integral of W over its support, I: max abs(I - 1) (5 kernels, 2D and 3D)",
            integral,
            "",
            Criterion::below(INTEGRAL_TOLERANCE),
            format!(
                "worst: {integral_at}; Gauss-Legendre, 16 panels of 8 points, exact for these \
                 piecewise polynomials: round-off only"
            ),
        ),
        SummaryRow::judged(
            NAME,
            "max scaled error of dW/dr against finite differences of W (5 kernels, 2D and 3D)",
            dw_dr,
            "",
            Criterion::below(DERIVATIVE_TOLERANCE),
            format!("worst: {dw_dr_at}; 4th-order differences, d = 1e-4 h"),
        ),
        SummaryRow::judged(
            NAME,
            format!(
                "max scaled error of the Laplacian against finite differences of W ({exact} \
                 kernel-dimension pairs that declare it exact)"
            ),
            laplacian,
            "",
            Criterion::below(DERIVATIVE_TOLERANCE),
            format!("worst: {laplacian_at}; W'' + (D-1)/r W', both differenced from W"),
        ),
    ];
    for c in check
        .continuous
        .iter()
        .filter(|c| !c.laplacian_declared_exact)
    {
        rows.push(SummaryRow::finding(
            NAME,
            format!(
                "scaled mismatch of the {} {}D Laplacian against finite differences of W",
                c.kernel, c.dim
            ),
            c.laplacian_error,
            "",
            "a declared substitute, not the Laplacian of W: stated, and not held to the \
             tolerance",
        ));
    }
    let quantities: [(&str, LatticeValue); 2] = [
        ("lattice sum (sum_j V W_ij)", |l| l.lattice_sum),
        (
            "gradient moment (sum_j V (x_j - x_i) gradW_ij, diagonal)",
            |l| l.gradient_moment,
        ),
    ];
    for kernel in KernelName::ALL {
        let at = |dim| check.lattice_at(kernel, dim, QUOTED_H_OVER_DX);
        let (Some(two), Some(three)) = (at(2), at(3)) else {
            continue;
        };
        for (quantity, value) in quantities {
            rows.push(SummaryRow::finding(
                NAME,
                format!("{kernel}: {quantity} on an ideal lattice at h = 2 dx, 2D"),
                value(two),
                "",
                if value(two).is_infinite() {
                    format!(
                        "3D: {}; ideal 1 (infinite: W(0) is)",
                        format_figure(value(three))
                    )
                } else {
                    format!("3D: {}; ideal 1", format_figure(value(three)))
                },
            ));
        }
    }
    rows
}

/// W, dW/dr and the Laplacian of every kernel, dimensionless (h = 1: `h^D W`,
/// `h^(D+1) dW/dr`, `h^(D+2) lap W`), 2D on the first row and 3D on the second.
fn shapes_figure() -> Figure {
    let mut panels = shape_panels::<DVec2>();
    panels.extend(shape_panels::<DVec3>());
    Figure {
        title: "Kernel shapes, h = 1 (singular curves are clipped)".into(),
        panels,
        columns: 3,
    }
}

fn shape_panels<V: Vector>() -> Vec<Panel> {
    let quantities = ["W", "dW/dr", "Laplacian"];
    let curves: Vec<[Series; 3]> = KernelName::ALL
        .iter()
        .map(|&kernel| kernel.visit::<V, _>(1.0, ShapeCurves(kernel)))
        .collect();
    (0..3)
        .map(|q| Panel {
            title: format!("{} ({}D)", quantities[q], V::DIM),
            x_label: "r / h".into(),
            y_label: quantities[q].into(),
            series: curves.iter().map(|c| c[q].clone()).collect(),
            reference: Some((0.0, "zero".into())),
            ..Panel::default()
        })
        .collect()
}

/// Samples a kernel's W, dW/dr and Laplacian on r in [0, h].
struct ShapeCurves(KernelName);

impl<V: Vector> KernelVisitor<V> for ShapeCurves {
    type Output = [Series; 3];
    fn visit<K: Kernel<V>>(self, k: K) -> [Series; 3] {
        let samples = (0..=200).map(|i| i as f64 / 200.0);
        let curve = |f: &dyn Fn(f64) -> f64| Series {
            label: self.0.to_string(),
            points: samples.clone().map(|r| (r, f(r))).collect(),
            colour: colour(self.0),
        };
        [
            curve(&|r| k.w(r)),
            curve(&|r| k.dw_dr(r)),
            curve(&|r| k.laplacian(r)),
        ]
    }
}

/// The lattice sweep in `dim` dimensions: sum, gradient moment, self ratio, neighbours.
fn lattice_figure(check: &KernelCheck, dim: usize) -> Figure {
    let series = |value: fn(&LatticeFigures) -> f64, skip_singular: bool| -> Vec<Series> {
        KernelName::ALL
            .iter()
            .filter(|&&k| !(skip_singular && k == KernelName::Viscosity))
            .map(|&kernel| Series {
                label: kernel.to_string(),
                colour: colour(kernel),
                points: check
                    .lattice
                    .iter()
                    .filter(|l| l.kernel == kernel && l.dim == dim)
                    .map(|l| (l.h_over_dx, value(l)))
                    .collect(),
            })
            .collect()
    };
    let panel = |title: &str, y_label: &str, series, reference: Option<(f64, &str)>| Panel {
        title: format!("{title} ({dim}D)"),
        x_label: "h / dx".into(),
        y_label: y_label.into(),
        series,
        reference: reference.map(|(v, l)| (v, l.to_owned())),
        ..Panel::default()
    };
    Figure {
        title: format!(
            "What a {dim}D lattice sees (viscosity kernel left out where W(0) is infinite)"
        ),
        columns: 2,
        panels: vec![
            panel(
                "Lattice sum  sum V W",
                "sum V W",
                series(|l| l.lattice_sum, true),
                Some((1.0, "ideal")),
            ),
            panel(
                "Gradient moment  sum V (x_j - x_i) gradW",
                "diagonal",
                series(|l| l.gradient_moment, false),
                Some((1.0, "ideal")),
            ),
            panel(
                "Self contribution  V W(0) = m W(0) / rho0",
                "m W(0) / rho0",
                series(|l| l.self_ratio, true),
                Some((1.0, "bound: m W(0) <= rho0")),
            ),
            panel(
                "Neighbours (0 < r < h)",
                "count",
                vec![neighbour_series(check, dim)],
                None,
            ),
        ],
    }
}

/// One colour per kernel across every plot.
fn colour(kernel: KernelName) -> usize {
    KernelName::ALL
        .iter()
        .position(|&k| k == kernel)
        .unwrap_or(0)
}

/// The neighbour count depends on the lattice only, not on the kernel: one curve.
fn neighbour_series(check: &KernelCheck, dim: usize) -> Series {
    Series {
        label: "every kernel".into(),
        points: check
            .lattice
            .iter()
            .filter(|l| l.kernel == KernelName::Poly6 && l.dim == dim)
            .map(|l| (l.h_over_dx, l.neighbours as f64))
            .collect(),
        colour: KernelName::ALL.len(),
    }
}
