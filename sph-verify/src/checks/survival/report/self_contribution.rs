//! The self contribution: `survival_self_contribution.csv` (the curve),
//! `survival_bound_runs.csv` (the runs beside the bound), their plots and the summary rows.

use super::{Metric, failure, range_text, set_colour};
use crate::checks::survival::self_contribution::{
    BoundRun, BoundState, SECTION, SelfContribution, Side,
};
use crate::checks::survival::{LitreColumn, Outcome};
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel, Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, max_nan, min_nan};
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
    let above_dx = study.curve.iter().filter(|p| p.h_over_dx > 1.0);
    let lattice_max = max_nan(above_dx.map(|p| p.lattice_mass));
    rows.push(SummaryRow::new(
        SECTION,
        "largest m W(0)/rho0 at the lattice mass over 1 < h/dx <= 3 (every kernel set)".into(),
        format!("1 - {:.2e} (at h/dx just above 1)", 1.0 - lattice_max),
        "below 1: the lattice sum holds the self term, so the lattice mass never breaks the bound"
            .into(),
        Verdict::from_pass(lattice_max < 1.0),
    ));
    rows.push(bound_claim_row(study));
    rows
}

/// A density kernel's crossing against the closed form `C^(1/D)`.
fn crossing_row(study: &SelfContribution, group: &[KernelSetName]) -> SummaryRow {
    let measured = crossing(study, group[0]);
    let closed = closed_form_crossing(group[0]);
    let names: Vec<&str> = group.iter().map(|s| s.as_str()).collect();
    SummaryRow::new(
        SECTION,
        format!(
            "h/dx where m = rho0 dx^2 reaches m W(0) = rho0, {} (2D)",
            names.join(", ")
        ),
        format!("{measured:.6}"),
        format!("closed form sqrt(C) with W(0) = C/h^2: {closed:.6} (to 1e-12)"),
        Verdict::from_pass((measured - closed).abs() <= 1e-12),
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

/// The notes' bound: what happens inside and outside it. It holds if the water outside the
/// bound is denser than any inside it (or fails): past the bound it cannot reach rho0.
fn bound_claim_row(study: &SelfContribution) -> SummaryRow {
    let column = &study.column;
    let density = |side: Side| {
        study
            .runs
            .iter()
            .filter(move |r| r.case.side == side)
            .filter_map(|r| r.result.as_ref().ok())
            .map(|s| s.mean_density_ratio)
    };
    let holds = min_nan(density(Side::Outside)) > max_nan(density(Side::Inside));
    let side_text = |side: Side| {
        let runs: Vec<&BoundRun> = study.runs.iter().filter(|r| r.case.side == side).collect();
        let states: Vec<&BoundState> = runs.iter().filter_map(|r| r.result.as_ref().ok()).collect();
        let outcomes: Vec<String> = runs
            .iter()
            .map(|r| format!("{} {}", r.case.kernel_set, outcome(r, column).as_str()))
            .collect();
        let refused = runs.iter().filter(|r| r.refusal.is_some()).count();
        format!(
            "{} (m W(0)/rho0 = {}; the engine refuses {refused} of {} scenes as asked): {}; \
             rho/rho0 {}, p/(rho0 g H) {}, escaped {}, isolated {}, top of the fluid {} H",
            side.as_str(),
            range_text(runs.iter().map(|r| r.self_ratio), 3),
            runs.len(),
            outcomes.join(", "),
            range_text(states.iter().map(|s| s.mean_density_ratio), 4),
            range_text(
                states
                    .iter()
                    .map(|s| s.mean_pressure / column.pressure_scale()),
                2
            ),
            range_text(states.iter().map(|s| s.escaped_fraction), 3),
            range_text(states.iter().map(|s| s.isolated_fraction), 3),
            range_text(states.iter().map(|s| s.top_height), 2),
        )
    };
    SummaryRow::new(
        SECTION,
        "notes: m W(0) must not exceed rho0 (m = rho0 dx^2, h/dx 5 % above and below the \
         crossing, c = 10 sqrt(gH))"
            .into(),
        format!(
            "{}: {}; {}",
            if holds { "holds" } else { "not supported" },
            side_text(Side::Inside),
            side_text(Side::Outside)
        ),
        "holds if the water outside is denser than any inside: past the bound no particle's \
         density can fall below m W(0) > rho0, so the pressure is positive everywhere"
            .into(),
        Verdict::Finding,
    )
}
