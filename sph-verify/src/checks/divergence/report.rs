//! The divergence check's tables, plots, written report and summary rows.

use super::PROJECTED;
use super::particles::{Boundary, Density, Region};
use super::projection::{Laplacian, PAIRINGS};
use super::{
    Case, DivergenceCheck, ErrorMap, MAP_H_OVER_DX, MAP_KERNEL_SET, MAP_N, Operator,
    OperatorResult, ProjectionResult,
};
use crate::checks::divergence::operators::Gradient;
use crate::plot::{ColourMap, Figure, MapFigure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow};
use serde::Serialize;
use sph_core::WallTreatment;
use sph_core::io::write_atomically;
use sph_core::kernels::KernelSetName;
use std::fmt::Write as _;
use std::path::PathBuf;

const CHECK: &str = "divergence";
/// The configuration the summary and the written report quote: N = 64 (the largest 2D
/// resolution), h/dx = 2, 2D.
const QUOTED_H_OVER_DX: f64 = 2.0;
/// The kernel set of the plots (the maps use [`MAP_KERNEL_SET`] too).
const PLOT_KERNEL_SET: KernelSetName = MAP_KERNEL_SET;
/// Round-off bound of the exactness rows: a relative error of a neighbour sum of ~30 terms
/// of size 1/h, times the condition of the moment matrix (below 10 on these sets), is about
/// 1e-14; 1e-10 leaves room for the largest sets and fails for any consistency error (the
/// smallest real error measured is the 3e-3 of a sine field).
const ROUND_OFF: f64 = 1e-10;

/// Writes the CSV tables, the plots, `results/divergence.md` and the summary rows.
pub fn write_divergence_report(
    report: &Report,
    check: &DivergenceCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![
        report.write_csv(
            "divergence.csv.gz",
            check.operators.iter().map(OperatorRow::from),
        )?,
        report.write_csv(
            "divergence_density.csv",
            check.densities.iter().map(DensityRow::from),
        )?,
        report.write_csv("divergence_orders.csv.gz", orders(check))?,
        report.write_csv(
            "projection.csv",
            check.projections.iter().flat_map(projection_rows),
        )?,
    ];
    for perturbed in [false, true] {
        let layout = if perturbed { "perturbed" } else { "regular" };
        files.extend(report.save_figure(
            &format!("divergence_convergence_{layout}"),
            &convergence_figure(check, perturbed, Along::N),
        )?);
        files.extend(report.save_figure(
            &format!("divergence_h_over_dx_{layout}"),
            &convergence_figure(check, perturbed, Along::HOverDx),
        )?);
    }
    files.extend(report.save_figure("divergence_error_maps", &maps_figure(&check.maps))?);
    files.extend(report.save_figure("projection", &projection_figure(check))?);
    let rows = summary_rows(check, &Verdicts::of(check));
    let path = report.results().join("divergence.md");
    let text = written_report(check, &rows);
    write_atomically(&path, |w| w.write_all(text.as_bytes()))?;
    files.push(path);
    files.push(report.update_summary(CHECK, &rows)?);
    Ok(files)
}

/// Writes a figure with four significant digits (the tables are large, and no figure here
/// is known better than that).
fn four_digits<S: serde::Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.collect_str(&format_args!("{value:.3e}"))
}

/// Declares a table row whose first columns describe its [`Case`] (csv cannot flatten a
/// nested struct), and [`with_case!`] fills them.
macro_rules! case_row {
    ($(#[$meta:meta])* struct $name:ident { $($(#[$attr:meta])* $field:ident: $ty:ty,)* }) => {
        $(#[$meta])*
        #[derive(Debug, Serialize)]
        struct $name {
            dim: usize,
            layout: &'static str,
            perturbation: f64,
            boundary: &'static str,
            h_over_dx: f64,
            n: usize,
            kernel_set: KernelSetName,
            valid: bool,
            $($(#[$attr])* $field: $ty,)*
        }
    };
}

/// A [`case_row!`] row from `case` and the remaining fields.
macro_rules! with_case {
    ($name:ident, $case:expr, { $($field:ident: $value:expr,)* }) => {{
        let case: &Case = $case;
        $name {
            dim: case.dim,
            layout: case.layout.name(),
            perturbation: case.layout.perturbation,
            boundary: case.layout.boundary.as_str(),
            h_over_dx: case.layout.h_over_dx,
            n: case.layout.n,
            kernel_set: case.kernel_set,
            valid: case.is_valid(),
            $($field: $value,)*
        }
    }};
}

case_row! {
/// One row of `divergence.csv.gz`.
struct OperatorRow {
    density: Density,
    kind: &'static str,
    operator: &'static str,
    field: &'static str,
    region: Region,
    particles: usize,
    #[serde(serialize_with = "four_digits")]
    l2_error: f64,
    #[serde(serialize_with = "four_digits")]
    linf_error: f64,
    #[serde(serialize_with = "four_digits")]
    l1_error: f64,
    #[serde(serialize_with = "four_digits")]
    scale_factor: f64,
    #[serde(serialize_with = "four_digits")]
    l2_error_rescaled: f64,
}
}

impl From<&OperatorResult> for OperatorRow {
    fn from(r: &OperatorResult) -> Self {
        with_case!(OperatorRow, &r.case, {
            density: r.case.density,
            kind: r.operator.kind(),
            operator: r.operator.as_str(),
            field: r.field,
            region: r.region,
            particles: r.errors.particles,
            l2_error: r.errors.l2,
            linf_error: r.errors.linf,
            l1_error: r.errors.l1,
            scale_factor: r.errors.scale_factor,
            l2_error_rescaled: r.errors.l2_rescaled,
        })
    }
}

case_row! {
/// One row of `divergence_density.csv`.
struct DensityRow {
    #[serde(serialize_with = "four_digits")]
    self_ratio: f64,
    region: Region,
    #[serde(serialize_with = "four_digits")]
    rho_min: f64,
    #[serde(serialize_with = "four_digits")]
    rho_mean: f64,
    #[serde(serialize_with = "four_digits")]
    rho_max: f64,
}
}

impl From<&super::DensityResult> for DensityRow {
    fn from(d: &super::DensityResult) -> Self {
        with_case!(DensityRow, &d.case, {
            self_ratio: d.case.self_ratio,
            region: d.region,
            rho_min: d.min,
            rho_mean: d.mean,
            rho_max: d.max,
        })
    }
}

case_row! {
/// One row of `projection.csv`.
struct ProjectionRow {
    divergence: &'static str,
    gradient: &'static str,
    laplacian: Laplacian,
    region: Region,
    #[serde(serialize_with = "four_digits")]
    div_before: f64,
    #[serde(serialize_with = "four_digits")]
    div_after: f64,
    #[serde(serialize_with = "four_digits")]
    div_reduction: f64,
    #[serde(serialize_with = "four_digits")]
    u_error: f64,
    #[serde(serialize_with = "four_digits")]
    psi_error: f64,
    iterations: usize,
    #[serde(serialize_with = "four_digits")]
    residual: f64,
}
}

fn projection_rows(p: &ProjectionResult) -> Vec<ProjectionRow> {
    Region::ALL
        .iter()
        .zip(&p.projection.regions)
        .map(|(&region, f)| {
            with_case!(ProjectionRow, &p.case, {
                divergence: p.divergence.as_str(),
                gradient: p.gradient.as_str(),
                laplacian: p.laplacian,
                region: region,
                div_before: f.div_before,
                div_after: f.div_after,
                div_reduction: f.div_after / f.div_before,
                u_error: f.u_error,
                psi_error: f.psi_error,
                iterations: p.projection.iterations,
                residual: p.projection.residual,
            })
        })
        .collect()
}

/// Which parameter a convergence order is taken along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
enum Along {
    /// Resolution at fixed h/dx.
    #[serde(rename = "n")]
    N,
    /// h/dx at fixed resolution.
    #[serde(rename = "h_over_dx")]
    HOverDx,
}

impl Along {
    /// The varied value of a case.
    fn value(self, case: &Case) -> f64 {
        match self {
            Along::N => case.layout.n as f64,
            Along::HOverDx => case.layout.h_over_dx,
        }
    }

    /// Whether two cases differ in this parameter only.
    fn same_but(self, a: &Case, b: &Case) -> bool {
        let (la, lb) = (&a.layout, &b.layout);
        let fixed = match self {
            Along::N => la.h_over_dx == lb.h_over_dx,
            Along::HOverDx => la.n == lb.n,
        };
        fixed
            && a.dim == b.dim
            && a.kernel_set == b.kernel_set
            && a.density == b.density
            && la.perturbation == lb.perturbation
            && la.boundary == lb.boundary
    }
}

case_row! {
/// One row of `divergence_orders.csv.gz`: `order = -ln(e_to / e_from) / ln(to / from)`, so
/// positive when the error falls as the parameter grows (an order p means e ~ N^-p).
struct OrderRow {
    kind: &'static str,
    operator: &'static str,
    field: &'static str,
    region: Region,
    along: Along,
    from: f64,
    to: f64,
    #[serde(serialize_with = "four_digits")]
    error_from: f64,
    #[serde(serialize_with = "four_digits")]
    error_to: f64,
    #[serde(serialize_with = "four_digits")]
    order: f64,
}
}

/// The observed orders between neighbouring values of N (fixed h/dx) and of h/dx (fixed N),
/// summation density, interior and boundary layer. `case` columns are those of the `from`
/// configuration.
fn orders(check: &DivergenceCheck) -> Vec<OrderRow> {
    let mut rows = Vec::new();
    let results: Vec<&OperatorResult> = check
        .operators
        .iter()
        .filter(|r| {
            r.case.density == Density::Summation
                && matches!(r.region, Region::Interior | Region::BoundaryLayer)
        })
        .collect();
    for along in [Along::N, Along::HOverDx] {
        for a in &results {
            let next = results
                .iter()
                .filter(|b| {
                    b.operator == a.operator
                        && b.field == a.field
                        && b.region == a.region
                        && along.same_but(&a.case, &b.case)
                        && along.value(&b.case) > along.value(&a.case)
                })
                .min_by(|b, c| along.value(&b.case).total_cmp(&along.value(&c.case)));
            if let Some(b) = next {
                let (from, to) = (along.value(&a.case), along.value(&b.case));
                rows.push(with_case!(OrderRow, &a.case, {
                    kind: a.operator.kind(),
                    operator: a.operator.as_str(),
                    field: a.field,
                    region: a.region,
                    along: along,
                    from: from,
                    to: to,
                    error_from: a.errors.l2,
                    error_to: b.errors.l2,
                    order: -(b.errors.l2 / a.errors.l2).ln() / (to / from).ln(),
                }));
            }
        }
    }
    rows
}

/// What a plotted curve shows: an operator on a field.
const SUBJECTS: [(&str, &str); 3] = [
    ("gradient", "linear"),
    ("gradient", "phi"),
    ("divergence", "u_star"),
];

/// Error against N (fixed h/dx = 2) or against h/dx (fixed N = the largest), 2D, for
/// [`PLOT_KERNEL_SET`]: one panel per subject, boundary and region, one curve per operator.
fn convergence_figure(check: &DivergenceCheck, perturbed: bool, along: Along) -> Figure {
    let largest_n = quoted_n(check);
    let perturbation = if perturbed {
        max_perturbation(check)
    } else {
        0.0
    };
    let in_figure = |r: &&OperatorResult| {
        let l = &r.case.layout;
        r.case.dim == 2
            && r.case.kernel_set == PLOT_KERNEL_SET
            && r.case.density == Density::Summation
            && l.perturbation == perturbation
            && match along {
                Along::N => l.h_over_dx == QUOTED_H_OVER_DX,
                Along::HOverDx => l.n == largest_n,
            }
    };
    let mut panels = Vec::new();
    for (kind, field) in SUBJECTS {
        for boundary in Boundary::ALL {
            for region in [Region::Interior, Region::BoundaryLayer] {
                let selected: Vec<&OperatorResult> = check
                    .operators
                    .iter()
                    .filter(in_figure)
                    .filter(|r| r.operator.kind() == kind && r.field == field)
                    .filter(|r| r.case.layout.boundary == boundary && r.region == region)
                    .collect();
                if selected.is_empty() {
                    continue;
                }
                panels.push(error_panel(&selected, along, kind, field, boundary, region));
            }
        }
    }
    let (layout, x) = (
        if perturbed {
            format!("perturbed {perturbation} dx")
        } else {
            "regular".into()
        },
        match along {
            Along::N => format!("N at h/dx = {QUOTED_H_OVER_DX}"),
            Along::HOverDx => format!("h/dx at N = {largest_n}"),
        },
    );
    Figure {
        title: format!(
            "Operator error against {x}, 2D {layout} lattice, {PLOT_KERNEL_SET}, summation density"
        ),
        panels,
        columns: 4,
    }
}

fn error_panel(
    selected: &[&OperatorResult],
    along: Along,
    kind: &str,
    field: &str,
    boundary: Boundary,
    region: Region,
) -> Panel {
    let mut operators: Vec<Operator> = Vec::new();
    for r in selected {
        if !operators.contains(&r.operator) {
            operators.push(r.operator);
        }
    }
    let series = operators
        .iter()
        .enumerate()
        .map(|(colour, &op)| {
            let mut points: Vec<(f64, f64)> = selected
                .iter()
                .filter(|r| r.operator == op)
                .map(|r| (along.value(&r.case).log10(), r.errors.l2.log10()))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series {
                label: op.as_str().into(),
                points,
                colour,
            }
        })
        .collect();
    Panel {
        title: format!(
            "{kind} of {field}, {}, {}",
            boundary.as_str(),
            region.as_str()
        ),
        x_label: match along {
            Along::N => "log10 N".into(),
            Along::HOverDx => "log10 h/dx".into(),
        },
        y_label: "log10 relative L2 error".into(),
        series,
        markers: true,
        ..Panel::default()
    }
}

/// The error maps, one row per (field, perturbation), one column per form.
fn maps_figure(maps: &[ErrorMap]) -> MapFigure {
    let panels = maps
        .iter()
        .map(|m| {
            let form = match (m.operator, m.rescaled) {
                (Gradient::MeanPressure, true) => "mean_pressure / s".to_owned(),
                (op, _) => op.as_str().to_owned(),
            };
            ColourMap {
                title: format!(
                    "{form}, {} field, perturbation {}",
                    field_name(m),
                    m.perturbation
                ),
                points: m
                    .points
                    .iter()
                    .map(|&(x, y, e)| (x, y, e.log10()))
                    .collect(),
                range: -3.0..0.5,
                value_label: "log10 |error| / max |grad f|".into(),
            }
        })
        .collect();
    MapFigure {
        title: format!(
            "Gradient error on the free-surface square, 2D, N = {MAP_N}, h/dx = {MAP_H_OVER_DX}, {MAP_KERNEL_SET}, summation density"
        ),
        panels,
        columns: 4,
    }
}

fn field_name(m: &ErrorMap) -> &'static str {
    m.field.as_str()
}

/// The projection's u error against N, 2D at h/dx = 2, [`PLOT_KERNEL_SET`]: one panel per
/// boundary, layout and region, one curve per (pair, Laplacian).
fn projection_figure(check: &DivergenceCheck) -> Figure {
    let mut panels = Vec::new();
    let perturbations = {
        let mut p: Vec<f64> = check
            .projections
            .iter()
            .map(|p| p.case.layout.perturbation)
            .collect();
        p.sort_by(f64::total_cmp);
        p.dedup();
        p
    };
    for boundary in PROJECTED {
        for &perturbation in &perturbations {
            for region in [Region::Interior, Region::BoundaryLayer] {
                let index = Region::ALL.iter().position(|&r| r == region).unwrap_or(0);
                let selected: Vec<&ProjectionResult> = check
                    .projections
                    .iter()
                    .filter(|p| {
                        let l = &p.case.layout;
                        p.case.dim == 2
                            && p.case.kernel_set == PLOT_KERNEL_SET
                            && l.boundary == boundary
                            && l.perturbation == perturbation
                    })
                    .collect();
                let mut series = Vec::new();
                for (colour, pair) in PAIRINGS.iter().enumerate() {
                    for &laplacian in Laplacian::for_pair(*pair) {
                        let mut points: Vec<(f64, f64)> = selected
                            .iter()
                            .filter(|p| {
                                (p.divergence, p.gradient) == *pair && p.laplacian == laplacian
                            })
                            .map(|p| {
                                (
                                    (p.case.layout.n as f64).log10(),
                                    p.projection.regions[index].u_error.log10(),
                                )
                            })
                            .collect();
                        points.sort_by(|a, b| a.0.total_cmp(&b.0));
                        series.push(Series {
                            label: format!(
                                "D {} / G {} / {}",
                                pair.0.as_str(),
                                pair.1.as_str(),
                                laplacian.as_str()
                            ),
                            points,
                            colour: 2 * colour + usize::from(laplacian == Laplacian::Composed),
                        });
                    }
                }
                panels.push(Panel {
                    title: format!(
                        "{}, perturbation {perturbation}, {}",
                        boundary.as_str(),
                        region.as_str()
                    ),
                    x_label: "log10 N".into(),
                    y_label: "log10 |u - u_df| / |u_df|".into(),
                    series,
                    markers: true,
                    ..Panel::default()
                });
            }
        }
    }
    Figure {
        title: format!(
            "Helmholtz-Hodge projection: error of u against u_df, 2D, h/dx = {QUOTED_H_OVER_DX}, {PLOT_KERNEL_SET}"
        ),
        panels,
        columns: 4,
    }
}

/// The outcome of the notes' claim for one candidate form against form A.
#[derive(Debug, Clone, PartialEq)]
struct ClaimOutcome {
    /// What is compared ("mean-pressure as written", ...).
    label: &'static str,
    /// supported / refuted / field-dependent / mixed.
    verdict: &'static str,
    /// Per field: (configurations where the candidate's boundary-layer L2 is below form
    /// A's, configurations compared).
    per_field: Vec<(&'static str, usize, usize)>,
}

/// The outcomes of the notes' claim, one per candidate, for the summary rows (which the page
/// shows too).
#[derive(Debug, Clone)]
struct Verdicts {
    claims: Vec<ClaimOutcome>,
}

/// The rule, stated on the page before its findings (the claim rows' notes refer to it).
const RULE: &str = "free surface, summation density, boundary-layer relative L2 of the gradient (for the rescaled comparison, of both forms after each one's best-fit scale is removed), every valid configuration (2D and 3D, every N, h/dx, perturbation and kernel set) and field: supported if the candidate is below form A in all, refuted if in none, field-dependent if the outcome is the same for every configuration of a field but differs between fields, mixed otherwise";

impl Verdicts {
    fn of(check: &DivergenceCheck) -> Self {
        let candidates: [(&'static str, Gradient, bool); 3] = [
            ("mean-pressure as written", Gradient::MeanPressure, false),
            (
                "mean-pressure with the scales removed (its G / s against form A's)",
                Gradient::MeanPressure,
                true,
            ),
            (
                "pressure-sum (mean-pressure without the 1/2)",
                Gradient::PressureSum,
                false,
            ),
        ];
        let claims = candidates
            .iter()
            .map(|&(label, form, rescaled)| claim_outcome(check, label, form, rescaled))
            .collect();
        Self { claims }
    }
}

/// The free-surface, summation-density, boundary-layer gradient rows of valid cases.
fn claim_rows(check: &DivergenceCheck) -> impl Iterator<Item = &OperatorResult> {
    check.operators.iter().filter(|r| {
        r.case.is_valid()
            && r.case.density == Density::Summation
            && r.case.layout.boundary == Boundary::FreeSurface
            && r.region == Region::BoundaryLayer
            && matches!(r.operator, Operator::Gradient(_))
    })
}

fn claim_outcome(
    check: &DivergenceCheck,
    label: &'static str,
    form: Gradient,
    rescaled: bool,
) -> ClaimOutcome {
    let mut per_field: Vec<(&'static str, usize, usize)> = Vec::new();
    for a in claim_rows(check).filter(|r| r.operator == Operator::Gradient(Gradient::FormA)) {
        let candidate = claim_rows(check).find(|r| {
            r.operator == Operator::Gradient(form) && r.field == a.field && r.case == a.case
        });
        let Some(candidate) = candidate else { continue };
        let (error, reference) = if rescaled {
            (candidate.errors.l2_rescaled, a.errors.l2_rescaled)
        } else {
            (candidate.errors.l2, a.errors.l2)
        };
        let entry = match per_field.iter_mut().find(|e| e.0 == a.field) {
            Some(entry) => entry,
            None => {
                per_field.push((a.field, 0, 0));
                per_field.last_mut().expect("just pushed")
            }
        };
        entry.1 += usize::from(error < reference);
        entry.2 += 1;
    }
    let all = |f: fn(&(&str, usize, usize)) -> bool| per_field.iter().all(f);
    let verdict = if all(|e| e.1 == e.2) {
        "supported"
    } else if all(|e| e.1 == 0) {
        "refuted"
    } else if all(|e| e.1 == 0 || e.1 == e.2) {
        "field-dependent"
    } else {
        "mixed"
    };
    ClaimOutcome {
        label,
        verdict,
        per_field,
    }
}

/// The largest 2D resolution (64 in the full check), the one the summary quotes.
fn quoted_n(check: &DivergenceCheck) -> usize {
    check
        .operators
        .iter()
        .filter(|r| r.case.dim == 2)
        .map(|r| r.case.layout.n)
        .max()
        .unwrap_or(0)
}

/// The quoted configuration's row: 2D, N = [`quoted_n`], h/dx = 2.
fn quoted<'a>(
    check: &'a DivergenceCheck,
    boundary: Boundary,
    perturbation: f64,
    kernel_set: KernelSetName,
    operator: Operator,
    field: &str,
    region: Region,
) -> Option<&'a OperatorResult> {
    let at = (QUOTED_H_OVER_DX, boundary, perturbation);
    quoted_at(check, at, kernel_set, operator, field, region)
}

/// [`quoted`] at another `(h/dx, boundary, perturbation)`.
fn quoted_at<'a>(
    check: &'a DivergenceCheck,
    (h_over_dx, boundary, perturbation): (f64, Boundary, f64),
    kernel_set: KernelSetName,
    operator: Operator,
    field: &str,
    region: Region,
) -> Option<&'a OperatorResult> {
    let n = quoted_n(check);
    check.operators.iter().find(|r| {
        let l = &r.case.layout;
        r.case.dim == 2
            && l.n == n
            && l.h_over_dx == h_over_dx
            && l.perturbation == perturbation
            && l.boundary == boundary
            && r.case.kernel_set == kernel_set
            && r.case.density == Density::Summation
            && r.operator == operator
            && r.field == field
            && r.region == region
    })
}

/// The summary rows: the notes' claim per candidate, the most accurate gradients, the wall
/// treatments, the projections, then the pass/fail rows of what must hold to round-off.
fn summary_rows(check: &DivergenceCheck, verdicts: &Verdicts) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = verdicts.claims.iter().map(claim_row).collect();
    rows.extend(best_operator_rows(check));
    rows.extend(wall_treatment_rows(check));
    rows.extend(projection_summary(check));
    rows.extend(exactness_rows(check));
    rows
}

/// The notes' claim for one candidate: the share of the compared (configuration, field)
/// pairs in which the candidate's boundary-layer error is below form A's, the rule's outcome
/// and the per-field counts in the note.
fn claim_row(claim: &ClaimOutcome) -> SummaryRow {
    let (below, of) = claim
        .per_field
        .iter()
        .fold((0, 0), |(b, o), &(_, below, of)| (b + below, o + of));
    let counts: Vec<String> = claim
        .per_field
        .iter()
        .map(|(field, below, of)| format!("{field} {below}/{of}"))
        .collect();
    SummaryRow::finding(
        CHECK,
        format!(
            "notes' claim near a free surface: {} against form A, comparisons with a lower \
             boundary-layer error",
            claim.label
        ),
        100.0 * below as f64 / of as f64,
        "%",
        format!(
            "**{}** by the rule of divergence.md: lower in {}",
            claim.verdict,
            counts.join(", ")
        ),
    )
}

/// The most accurate gradient (operator and kernel set) in the boundary layer of the free
/// surface and of the walls, at the quoted N, h/dx = 2, 2D, on the regular and the most
/// perturbed lattice, by the mean of the L2 errors over the scalar fields: one row each.
fn best_operator_rows(check: &DivergenceCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for boundary in [Boundary::FreeSurface, Boundary::Walls(WallTreatment::Adami)] {
        let near = match boundary {
            Boundary::Walls(_) => "walls",
            _ => "a free surface",
        };
        for perturbation in [0.0, max_perturbation(check)] {
            let best = best_gradient(check, (QUOTED_H_OVER_DX, boundary, perturbation));
            rows.push(SummaryRow::finding(
                CHECK,
                format!(
                    "most accurate gradient near {near}, perturbation {perturbation}: its mean \
                     boundary-layer relative L2"
                ),
                best.map_or(f64::NAN, |(mean, _, _)| mean),
                "",
                match best {
                    Some((_, op, set)) => format!(
                        "{} / {set}; mean over the linear, phi and wave fields, 2D, N = {}, \
                         h/dx = 2, valid configurations",
                        op.as_str(),
                        quoted_n(check)
                    ),
                    None => "no valid configuration".into(),
                },
            ));
        }
    }
    rows
}

/// The gradient (operator and kernel set) with the lowest boundary-layer error at
/// `(h/dx, boundary, perturbation)`, 2D at the quoted N, summation density: the mean of the
/// L2 errors over the linear, phi and wave fields, valid configurations only.
fn best_gradient(
    check: &DivergenceCheck,
    at: (f64, Boundary, f64),
) -> Option<(f64, Gradient, KernelSetName)> {
    let mut best: Option<(f64, Gradient, KernelSetName)> = None;
    for &set in &KernelSetName::ALL {
        for op in Gradient::ALL {
            let errors: Vec<f64> = ["linear", "phi", "wave"]
                .iter()
                .filter_map(|f| {
                    let operator = Operator::Gradient(op);
                    quoted_at(check, at, set, operator, f, Region::BoundaryLayer)
                })
                .filter(|r| r.case.is_valid())
                .map(|r| r.errors.l2)
                .collect();
            if errors.is_empty() {
                continue;
            }
            let mean = errors.iter().sum::<f64>() / errors.len() as f64;
            if best.is_none_or(|b| mean < b.0) {
                best = Some((mean, op, set));
            }
        }
    }
    best
}

/// Per h/dx of the check: the most accurate gradient near walls with adami-mls over that with
/// adami ([`best_gradient`]), the largest ratio over the perturbations.
fn wall_treatment_rows(check: &DivergenceCheck) -> Vec<SummaryRow> {
    let mut settings: Vec<(f64, f64)> = check
        .operators
        .iter()
        .map(|r| (r.case.layout.h_over_dx, r.case.layout.perturbation))
        .collect();
    settings.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    settings.dedup();
    let mut spacings: Vec<f64> = settings.iter().map(|s| s.0).collect();
    spacings.dedup();
    let best = |walls, (h_over_dx, perturbation)| {
        best_gradient(check, (h_over_dx, Boundary::Walls(walls), perturbation))
    };
    spacings
        .into_iter()
        .map(|h_over_dx| {
            let ratios: Vec<f64> = settings
                .iter()
                .filter(|s| s.0 == h_over_dx)
                .map(|&s| {
                    match (
                        best(WallTreatment::AdamiMls, s),
                        best(WallTreatment::Adami, s),
                    ) {
                        (Some(mls), Some(adami)) => mls.0 / adami.0,
                        _ => f64::NAN,
                    }
                })
                .collect();
            let regular = |walls| {
                best(walls, (h_over_dx, 0.0)).map_or("-".to_owned(), |(mean, op, set)| {
                    format!("{walls} {mean:.3} ({} / {set})", op.as_str())
                })
            };
            SummaryRow::finding(
                CHECK,
                format!(
                    "wall treatment, h/dx = {h_over_dx}: best boundary-layer gradient error near \
                     walls, adami-mls over adami, largest over the perturbations"
                ),
                crate::report::max_nan(ratios.iter().copied()),
                "",
                format!(
                    "smallest {:.2}; regular lattice: {}, {}; 2D, N = {}, mean over 3 fields",
                    crate::report::min_nan(ratios.iter().copied()),
                    regular(WallTreatment::Adami),
                    regular(WallTreatment::AdamiMls),
                    quoted_n(check)
                ),
            )
        })
        .collect()
}

fn max_perturbation(check: &DivergenceCheck) -> f64 {
    check
        .operators
        .iter()
        .map(|r| r.case.layout.perturbation)
        .fold(0.0, f64::max)
}

/// Per boundary, at the largest 2D N, h/dx = 2, regular, [`PLOT_KERNEL_SET`]: the smallest
/// interior u error of the projections, with its pairing and the divergence it leaves.
fn projection_summary(check: &DivergenceCheck) -> Vec<SummaryRow> {
    let n = check
        .projections
        .iter()
        .filter(|p| p.case.dim == 2)
        .map(|p| p.case.layout.n)
        .max();
    PROJECTED
        .iter()
        .map(|&boundary| {
            let best = check
                .projections
                .iter()
                .filter(|p| {
                    let l = &p.case.layout;
                    p.case.dim == 2
                        && Some(l.n) == n
                        && l.perturbation == 0.0
                        && l.boundary == boundary
                        && p.case.kernel_set == PLOT_KERNEL_SET
                })
                .min_by(|a, b| {
                    a.projection.regions[0]
                        .u_error
                        .total_cmp(&b.projection.regions[0].u_error)
                });
            let item = format!(
                "projection, {}, 2D N = {}, h/dx = 2, regular, {PLOT_KERNEL_SET}: smallest \
                 interior u error abs(u - u_df) / abs(u_df)",
                boundary.as_str(),
                n.unwrap_or(0)
            );
            match best {
                Some(p) => {
                    let (i, b) = (&p.projection.regions[0], &p.projection.regions[1]);
                    SummaryRow::finding(
                        CHECK,
                        item,
                        i.u_error,
                        "",
                        format!(
                            "D {} / G {} / {}; boundary layer {:.2e}; divergence left x{:.1e} \
                             interior, x{:.1e} boundary layer (1 = no better than u*)",
                            p.divergence.as_str(),
                            p.gradient.as_str(),
                            p.laplacian.as_str(),
                            b.u_error,
                            i.div_after / i.div_before,
                            b.div_after / b.div_before
                        ),
                    )
                }
                None => SummaryRow::finding(CHECK, item, f64::NAN, "", "no projection"),
            }
        })
        .collect()
}

/// The row of gradient `op` with the case, field and region of `r`.
fn partner<'a>(
    check: &'a DivergenceCheck,
    r: &OperatorResult,
    op: Gradient,
) -> Option<&'a OperatorResult> {
    check.operators.iter().find(|p| {
        p.operator == Operator::Gradient(op)
            && p.case == r.case
            && p.field == r.field
            && p.region == r.region
    })
}

/// The pass/fail rows: what must hold to round-off, each below [`ROUND_OFF`].
fn exactness_rows(check: &DivergenceCheck) -> Vec<SummaryRow> {
    let corrected_linear = crate::report::max_nan(
        check
            .operators
            .iter()
            .filter(|r| {
                r.operator == Operator::Gradient(Gradient::Corrected)
                    && r.field == "linear"
                    && r.region == Region::Interior
            })
            .map(|r| r.errors.l2),
    );
    let periodic_regular = |r: &&OperatorResult| {
        r.case.layout.boundary == Boundary::Periodic
            && r.case.layout.perturbation == 0.0
            && r.case.density == Density::Summation
            && r.region == Region::Interior
    };
    let half = crate::report::max_nan(
        check
            .operators
            .iter()
            .filter(periodic_regular)
            .filter(|b| b.operator == Operator::Gradient(Gradient::MeanPressure))
            .map(|b| {
                partner(check, b, Gradient::FormA).map_or(f64::NAN, |a| {
                    (b.errors.scale_factor / a.errors.scale_factor - 0.5).abs()
                })
            }),
    );
    let rest_agreement = crate::report::max_nan(
        check
            .operators
            .iter()
            .filter(|r| {
                r.case.density == Density::Rest && r.operator == Operator::Gradient(Gradient::FormA)
            })
            .map(|a| {
                partner(check, a, Gradient::PressureSum).map_or(f64::NAN, |b| {
                    (b.errors.l2 - a.errors.l2).abs() / a.errors.l2
                })
            }),
    );
    let round_off = Criterion::below(ROUND_OFF);
    vec![
        SummaryRow::judged(
            CHECK,
            "corrected gradient of the linear field, interior, every set: largest relative L2",
            corrected_linear,
            "",
            round_off,
            "exact for linear fields: round-off",
        ),
        SummaryRow::judged(
            CHECK,
            "mean-pressure scale over form A's, regular periodic lattice: largest abs(s_B / s_A - 1/2)",
            half,
            "",
            round_off,
            "equal densities: B = A / 2 exactly",
        ),
        SummaryRow::judged(
            CHECK,
            "form A and pressure-sum with every density rho0 (control): largest relative \
             difference of their L2 errors",
            rest_agreement,
            "",
            round_off,
            "one operator at equal densities",
        ),
    ]
}

/// The summary rows as the page's table, rendered as the other checks' pages render theirs:
/// item, value, criterion, verdict, note.
fn findings_table(rows: &[SummaryRow]) -> String {
    let mut md =
        String::from("| item | value | criterion | verdict | note |\n|---|---|---|---|---|\n");
    for row in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            row.item,
            row.value_markdown(),
            row.criterion_markdown(),
            row.verdict.as_markdown(),
            row.text
        );
    }
    md
}

/// `results/divergence.md`: sources, what could not be established, the rule, the findings
/// (the summary rows), then the numbers the closing note quotes.
fn written_report(check: &DivergenceCheck, rows: &[SummaryRow]) -> String {
    let mut md = String::from(include_str!("preamble.md"));
    let _ = writeln!(md, "\n## The rule\n\n{RULE}.\n\n## Findings\n");
    md.push_str(&findings_table(rows));
    for &set in &KernelSetName::ALL {
        let _ = writeln!(
            md,
            "\n## Gradient errors, 2D, N = {}, h/dx = 2, {set}\n",
            quoted_n(check)
        );
        let _ = writeln!(
            md,
            "Relative L2, interior / boundary layer; s = best-fit scale factor (interior / boundary layer).\n"
        );
        let _ = writeln!(
            md,
            "| boundary | perturbation | field | operator | interior | boundary layer | s interior | s boundary layer | boundary layer after G/s |\n|---|---|---|---|---|---|---|---|---|"
        );
        for boundary in Boundary::ALL {
            for perturbation in [0.0, max_perturbation(check)] {
                for field in ["linear", "phi"] {
                    for op in Gradient::ALL {
                        let get = |region| {
                            quoted(
                                check,
                                boundary,
                                perturbation,
                                set,
                                Operator::Gradient(op),
                                field,
                                region,
                            )
                        };
                        if let (Some(i), Some(b)) =
                            (get(Region::Interior), get(Region::BoundaryLayer))
                        {
                            let _ = writeln!(
                                md,
                                "| {} | {perturbation} | {field} | {} | {:.3e} | {:.3e} | {:.4} | {:.4} | {:.3e} |",
                                boundary.as_str(),
                                op.as_str(),
                                i.errors.l2,
                                b.errors.l2,
                                i.errors.scale_factor,
                                b.errors.scale_factor,
                                b.errors.l2_rescaled
                            );
                        }
                    }
                }
            }
        }
    }
    let n = quoted_n(check);
    let _ = writeln!(
        md,
        "\n## Projection, 2D, N = {n}, h/dx = 2, {PLOT_KERNEL_SET}\n"
    );
    let _ = writeln!(
        md,
        "| boundary | perturbation | D | G | L | div left, interior | div left, boundary layer | u error interior | u error boundary layer | psi error interior | iterations |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for p in check
        .projections
        .iter()
        .filter(|p| p.case.dim == 2 && p.case.layout.n == n && p.case.kernel_set == PLOT_KERNEL_SET)
    {
        let (i, b) = (&p.projection.regions[0], &p.projection.regions[1]);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.2e} | {:.2e} | {:.3e} | {:.3e} | {:.3e} | {} |",
            p.case.layout.boundary.as_str(),
            p.case.layout.perturbation,
            p.divergence.as_str(),
            p.gradient.as_str(),
            p.laplacian.as_str(),
            i.div_after / i.div_before,
            b.div_after / b.div_before,
            i.u_error,
            b.u_error,
            i.psi_error,
            p.projection.iterations
        );
    }
    let _ = writeln!(
        md,
        "\n## Summation density, 2D, N = {n}, h/dx = 2 (rho / rho0: min, mean, max)\n"
    );
    let _ = writeln!(
        md,
        "| kernel set | boundary | perturbation | region | min | mean | max |\n|---|---|---|---|---|---|---|"
    );
    for d in check.densities.iter().filter(|d| {
        d.case.dim == 2
            && d.case.layout.n == n
            && d.case.layout.h_over_dx == QUOTED_H_OVER_DX
            && d.case.layout.boundary != Boundary::Periodic
    }) {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} |",
            d.case.kernel_set,
            d.case.layout.boundary.as_str(),
            d.case.layout.perturbation,
            d.region.as_str(),
            d.min,
            d.mean,
            d.max
        );
    }
    md
}
