//! The self contribution: `survival_self_contribution.csv` (the curve),
//! `survival_bound_runs.csv` (the runs beside the bound), their plots and the summary rows.

use super::{Metric, failure, range_text, set_colour};
use crate::checks::survival::self_contribution::{
    BoundRun, BoundState, SECTION, SelfContribution, Side,
};
use crate::checks::survival::{LitreColumn, Outcome};
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel, Figure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow, max_nan, min_nan};
use serde::Serialize;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// One row of `survival_self_contribution.csv`.
#[derive(Debug, Serialize)]
struct SelfRatioRow {
    kernel_set: KernelSetName,
    h_over_dx: f64,
    self_ratio_lattice_mass: f64,
    self_ratio_volume_mass: f64,
    volume_mass_crossing: f64,
}

/// One row of `survival_bound_runs.csv`.
#[derive(Debug, Serialize)]
struct BoundRow {
    kernel_set: KernelSetName,
    side: &'static str,
    h_over_dx: f64,
    volume_mass_crossing: f64,
    self_ratio: f64,
    engine_accepts: bool,
    refusal: String,
    outcome: &'static str,
    failure: String,
    mean_density_ratio: f64,
    mean_pressure_over_rho0_g_h: f64,
    max_speed: f64,
    max_speed_over_free_fall: f64,
    escaped_fraction: f64,
    top_height_over_h: f64,
    isolated_fraction: f64,
    steps: Option<u64>,
}

/// How a run beside the bound ended, by the settling runs' criteria.
fn outcome(run: &BoundRun, column: &LitreColumn) -> Outcome {
    match &run.result {
        Err(_) => Outcome::Failed,
        Ok(s) => Outcome::of_end(s.escaped_fraction, s.max_speed, column.free_fall_speed()),
    }
}

fn bound_row(study: &SelfContribution, run: &BoundRun) -> BoundRow {
    let column = &study.column;
    let state = run.result.as_ref().ok();
    let figure = |f: fn(&BoundState) -> f64| state.map_or(f64::NAN, f);
    BoundRow {
        kernel_set: run.case.kernel_set,
        side: run.case.side.as_str(),
        h_over_dx: run.h_over_dx,
        volume_mass_crossing: crossing(study, run.case.kernel_set),
        self_ratio: run.self_ratio,
        engine_accepts: run.refusal.is_none(),
        refusal: run.refusal.clone().unwrap_or_default(),
        outcome: outcome(run, column).as_str(),
        failure: failure(&run.result),
        mean_density_ratio: figure(|s| s.mean_density_ratio),
        mean_pressure_over_rho0_g_h: figure(|s| s.mean_pressure) / column.pressure_scale(),
        max_speed: figure(|s| s.max_speed),
        max_speed_over_free_fall: figure(|s| s.max_speed) / column.free_fall_speed(),
        escaped_fraction: figure(|s| s.escaped_fraction),
        top_height_over_h: figure(|s| s.top_height),
        isolated_fraction: figure(|s| s.isolated_fraction),
        steps: state.map(|s| s.steps),
    }
}

/// A kernel set's crossing h/dx (NaN if the study has none for it).
fn crossing(study: &SelfContribution, kernel_set: KernelSetName) -> f64 {
    study
        .crossings
        .iter()
        .find(|(set, _)| *set == kernel_set)
        .map_or(f64::NAN, |c| c.1)
}

/// Writes `results/survival_self_contribution.csv`, `survival_bound_runs.csv`,
/// `plots/survival_self_contribution.{png,svg}`, `plots/survival_bound_runs.{png,svg}` and
/// the summary rows.
pub fn write_self_contribution(
    report: &Report,
    study: &SelfContribution,
) -> Result<Vec<PathBuf>, ReportError> {
    let curve = study.curve.iter().map(|p| SelfRatioRow {
        kernel_set: p.kernel_set,
        h_over_dx: p.h_over_dx,
        self_ratio_lattice_mass: p.lattice_mass,
        self_ratio_volume_mass: p.volume_mass,
        volume_mass_crossing: crossing(study, p.kernel_set),
    });
    let mut files = vec![
        report.write_csv("survival_self_contribution.csv", curve)?,
        report.write_csv(
            "survival_bound_runs.csv",
            study.runs.iter().map(|r| bound_row(study, r)),
        )?,
    ];
    files.extend(report.save_figure("survival_self_contribution", &curve_figure(study))?);
    files.extend(report.save_figure("survival_bound_runs", &runs_figure(study))?);
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

/// The kernel sets of the curve, each with the sets whose density kernel gives the same
/// curve (poly6-only and muller share poly6).
fn curve_groups(study: &SelfContribution) -> Vec<Vec<KernelSetName>> {
    let of = |set: KernelSetName| -> Vec<(f64, f64)> {
        study
            .curve
            .iter()
            .filter(|p| p.kernel_set == set)
            .map(|p| (p.lattice_mass, p.volume_mass))
            .collect()
    };
    let mut groups: Vec<Vec<KernelSetName>> = Vec::new();
    for &(set, _) in &study.crossings {
        match groups.iter_mut().find(|g| of(g[0]) == of(set)) {
            Some(group) => group.push(set),
            None => groups.push(vec![set]),
        }
    }
    groups
}

/// `m W(0) / rho0` against h/dx at the lattice mass and at `rho0 dx^D`, with the bound.
fn curve_figure(study: &SelfContribution) -> Figure {
    let groups = curve_groups(study);
    let panel = |title: &str, lattice: bool| Panel {
        title: title.into(),
        x_label: "h / dx".into(),
        y_label: "m W(0) / rho0".into(),
        series: groups
            .iter()
            .map(|group| {
                let names: Vec<&str> = group.iter().map(|s| s.as_str()).collect();
                let label = if lattice {
                    names.join(", ")
                } else {
                    format!(
                        "{}: crosses at h/dx = {:.3}",
                        names.join(", "),
                        crossing(study, group[0])
                    )
                };
                Series {
                    label,
                    points: study
                        .curve
                        .iter()
                        .filter(|p| p.kernel_set == group[0])
                        .map(|p| {
                            let ratio = if lattice {
                                p.lattice_mass
                            } else {
                                p.volume_mass
                            };
                            (p.h_over_dx, ratio)
                        })
                        .collect(),
                    colour: set_colour(group[0]),
                }
            })
            .collect(),
        reference: Some((1.0, "the bound m W(0) = rho0".into())),
        ..Panel::default()
    };
    Figure {
        title: "The self contribution m W(0) / rho0 against h/dx, 2D lattice".into(),
        panels: vec![
            panel("at the lattice mass rho0 / sum_j W_ij", true),
            panel("at m = rho0 dx^2 (the common shortcut)", false),
        ],
        columns: 2,
    }
}

/// Palette index of a side's bars.
fn side_colour(side: Side) -> usize {
    match side {
        Side::Inside => 2,
        Side::Outside => 3,
    }
}

/// The runs beside the bound: density, speed, escaped and isolated fractions, inside and
/// outside per kernel set (a cross for a run that failed).
fn runs_figure(study: &SelfContribution) -> BarFigure {
    let column = &study.column;
    let floor = study
        .runs
        .iter()
        .find(|r| r.case.side == Side::Outside)
        .map_or(f64::NAN, |r| r.self_ratio - 1.0);
    let scale = column.pressure_scale();
    let metrics = [
        Metric::new(
            "window mean rho / rho0 - 1, whole fluid",
            |s: &BoundState| s.mean_density_ratio - 1.0,
        )
        .with_reference(floor, "outside: m W(0)/rho0 - 1"),
        Metric::new(
            "window mean p / (rho0 g H), whole fluid",
            |s: &BoundState| s.mean_pressure / scale,
        ),
        Metric::new("largest speed in the window (m/s)", |s: &BoundState| {
            s.max_speed
        })
        .with_reference(column.free_fall_speed(), "free fall sqrt(2 g H)"),
        Metric::new("fraction escaped from the tank", |s: &BoundState| {
            s.escaped_fraction
        }),
        Metric::new(
            "fraction isolated (no neighbour within h)",
            |s: &BoundState| s.isolated_fraction,
        ),
    ];
    let panels = metrics
        .into_iter()
        .map(|metric| BarPanel {
            title: metric.label.into(),
            x_label: "kernel set".into(),
            y_label: metric.label.into(),
            groups: study
                .crossings
                .iter()
                .map(|&(set, _)| BarGroup {
                    label: set.to_string(),
                    bars: Side::ALL
                        .into_iter()
                        .map(|side| {
                            let run = study
                                .runs
                                .iter()
                                .find(|r| r.case.kernel_set == set && r.case.side == side)?;
                            Some(Bar {
                                value: run.result.as_ref().ok().map(&metric.value),
                                colour: side_colour(side),
                            })
                        })
                        .collect(),
                })
                .collect(),
            legend: Side::ALL
                .into_iter()
                .map(|side| {
                    let ratio = study
                        .runs
                        .iter()
                        .find(|r| r.case.side == side)
                        .map_or(f64::NAN, |r| r.self_ratio);
                    (
                        format!("{} (m W(0)/rho0 = {ratio:.3})", side.as_str()),
                        side_colour(side),
                    )
                })
                .collect(),
            missing_label: "failed (blow-up)".into(),
            reference: metric.reference,
        })
        .collect();
    BarFigure {
        title: format!(
            "Settling runs with m = rho0 dx^2, h/dx 5 % inside and outside the bound, c = 10 \
             sqrt(gH), H/dx = {}",
            column.resolution
        ),
        panels,
        columns: 3,
    }
}

fn summary_rows(study: &SelfContribution) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = curve_groups(study)
        .into_iter()
        .map(|group| crossing_row(study, &group))
        .collect();
    rows.push(lattice_row(study));
    rows.push(bound_claim_row(study));
    rows.extend(Side::ALL.map(|side| side_row(study, side)));
    rows
}

/// The lattice mass keeps `m W(0) / rho0` below 1 for h/dx above 1: its margin, 1 minus the
/// largest ratio over the curve (NaN if the curve has no point there), must be positive.
fn lattice_row(study: &SelfContribution) -> SummaryRow {
    let above_dx = study.curve.iter().filter(|p| p.h_over_dx > 1.0);
    let lattice_max = max_nan(above_dx.clone().map(|p| p.lattice_mass));
    let at = above_dx
        .filter(|p| p.lattice_mass == lattice_max)
        .map(|p| p.h_over_dx)
        .next()
        .unwrap_or(f64::NAN);
    SummaryRow::judged(
        SECTION,
        "1 - largest m W(0)/rho0 at the lattice mass over 1 < h/dx <= 3 (every kernel set)",
        1.0 - lattice_max,
        "",
        Criterion::above(0.0),
        format!(
            "the largest at h/dx = {at:.2}; the lattice sum holds the self term, so the lattice \
             mass never breaks the bound"
        ),
    )
}

/// A density kernel's crossing against the closed form `C^(1/D)`, to 1e-12.
fn crossing_row(study: &SelfContribution, group: &[KernelSetName]) -> SummaryRow {
    let measured = crossing(study, group[0]);
    let closed = closed_form_crossing(group[0]);
    let names: Vec<&str> = group.iter().map(|s| s.as_str()).collect();
    SummaryRow::judged(
        SECTION,
        format!(
            "h/dx where m = rho0 dx^2 reaches m W(0) = rho0, {} (2D): abs(measured - closed form \
             sqrt(C))",
            names.join(", ")
        ),
        (measured - closed).abs(),
        "",
        Criterion::at_most(1e-12),
        format!("h/dx = {measured:.6}; the closed form sqrt(C) with W(0) = C/h^2: {closed:.6}"),
    )
}

/// `sqrt(C)` for the 2D density kernel's `W(0) = C / h^2` (the kernels' constants): poly6
/// `4/pi`, cubic `40/(7 pi)`, Wendland C2 `7/pi`.
fn closed_form_crossing(kernel_set: KernelSetName) -> f64 {
    use std::f64::consts::PI;
    let c = match kernel_set {
        KernelSetName::Poly6Only | KernelSetName::Muller => 4.0 / PI,
        KernelSetName::Cubic => 40.0 / (7.0 * PI),
        KernelSetName::WendlandC2 => 7.0 / PI,
    };
    c.sqrt()
}

/// The runs beside the bound on `side`.
fn on(study: &SelfContribution, side: Side) -> impl Iterator<Item = &BoundRun> + Clone {
    study.runs.iter().filter(move |r| r.case.side == side)
}

/// The runs on `side` that reached the end of their window.
fn states(study: &SelfContribution, side: Side) -> impl Iterator<Item = &BoundState> + Clone {
    on(study, side).filter_map(|r| r.result.as_ref().ok())
}

/// The notes' bound: what happens inside and outside it. Its figure is the smallest window
/// mean density outside the bound minus the largest inside; the bound holds if it is
/// positive (the water outside is denser than any inside: past the bound it cannot reach
/// rho0).
fn bound_claim_row(study: &SelfContribution) -> SummaryRow {
    let density = |side: Side| states(study, side).map(|s| s.mean_density_ratio);
    let difference = min_nan(density(Side::Outside)) - max_nan(density(Side::Inside));
    SummaryRow::finding(
        SECTION,
        "notes: m W(0) must not exceed rho0: smallest window mean rho/rho0 outside the bound \
         minus the largest inside (m = rho0 dx^2, h/dx 5 % either side, c = 10 sqrt(gH))",
        difference,
        "",
        format!(
            "{} (holds above 0): past the bound no density can fall below m W(0) > rho0, so the \
             pressure is positive everywhere",
            if difference > 0.0 {
                "holds"
            } else {
                "not supported"
            }
        ),
    )
}

/// The runs on one side of the bound: how many settled, with their figures' ranges.
fn side_row(study: &SelfContribution, side: Side) -> SummaryRow {
    let column = &study.column;
    let runs: Vec<&BoundRun> = on(study, side).collect();
    let settled = runs
        .iter()
        .filter(|r| outcome(r, column) == Outcome::Settled)
        .count();
    let others: Vec<String> = runs
        .iter()
        .filter(|r| outcome(r, column) != Outcome::Settled)
        .map(|r| format!("{} {}", r.case.kernel_set, outcome(r, column).as_str()))
        .collect();
    let refused = runs.iter().filter(|r| r.refusal.is_some()).count();
    let range = |f: fn(&BoundState) -> f64, digits| range_text(states(study, side).map(f), digits);
    let scale = column.pressure_scale();
    SummaryRow::finding(
        SECTION,
        format!(
            "runs {} the bound (m W(0)/rho0 = {}): settled (of {} kernel sets)",
            side.as_str(),
            range_text(runs.iter().map(|r| r.self_ratio), 3),
            runs.len()
        ),
        settled as f64,
        "",
        format!(
            "{}rho/rho0 {}, p/(rho0 g H) {}, isolated {}; the engine refuses {refused} as \
             asked",
            match others.len() {
                0 => String::new(),
                _ => format!("{}; ", others.join(", ")),
            },
            range(|s| s.mean_density_ratio, 4),
            range_text(states(study, side).map(|s| s.mean_pressure / scale), 2),
            range(|s| s.isolated_fraction, 3),
        ),
    )
}
