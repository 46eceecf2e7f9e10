//! The hydrostatic check's tables, plots and summary rows.

use super::{
    CONTINUITY_DIFFUSION, Column, ColumnCase, ColumnMetrics, ColumnRun, H_OVER_DX,
    HydrostaticCheck, NAME, Outcome, SETTLED_TOLERANCE, convergence_order, density_name,
};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, form_colour};
use serde::Serialize;
use sph_core::{DensityFormulation, PressureForm};
use sph_kernels::KernelSetName;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The pressure axis of the profile plots, in units of rho0 g H: room for MeanPressure's
/// doubled profile, clipping the non-conservative control's runaway values.
const PRESSURE_AXIS: std::ops::Range<f64> = -0.2..2.6;

/// The regions the pressure error is measured in.
#[derive(Debug, Clone, Copy)]
enum Region {
    Interior,
    Wall,
    Surface,
}

impl Region {
    const ALL: [Region; 3] = [Region::Interior, Region::Wall, Region::Surface];

    fn as_str(self) -> &'static str {
        match self {
            Region::Interior => "interior",
            Region::Wall => "wall",
            Region::Surface => "surface",
        }
    }

    fn description(self) -> &'static str {
        match self {
            Region::Interior => "in the interior",
            Region::Wall => "within h of the bottom wall",
            Region::Surface => "within h of the free surface",
        }
    }

    fn error(self, m: &ColumnMetrics) -> f64 {
        match self {
            Region::Interior => m.l2_interior,
            Region::Wall => m.l2_wall,
            Region::Surface => m.l2_surface,
        }
    }
}

/// One row of `hydrostatic.csv`.
#[derive(Debug, Serialize)]
struct RunRow {
    dim: usize,
    /// "summation" or "continuity".
    density: &'static str,
    form: &'static str,
    kernel_set: KernelSetName,
    walls: &'static str,
    h_over_dx: f64,
    resolution: usize,
    fluid_particles: usize,
    steps: u64,
    settled: bool,
    outcome: &'static str,
    l2_interior: f64,
    l2_wall: f64,
    l2_surface: f64,
    mean_density_ratio: f64,
    reference_density_ratio: f64,
    gradient_ratio: f64,
    /// The gradient ratio a column settled on the lattice would hold, S/(f mu) (see
    /// `ColumnCase::lattice_gradient_ratio`).
    lattice_gradient_ratio: f64,
    surface_drift: f64,
    compression_ratio: f64,
    profile_change: f64,
    max_speed_ratio: f64,
    kinetic_ratio: f64,
    /// The highest rise of a fluid particle above H over the run, over h.
    peak_rise: f64,
    /// Why a run failed (empty otherwise).
    reason: String,
}

impl RunRow {
    fn new(run: &ColumnRun, column: &Column) -> Self {
        let m = run.metrics;
        let get = |f: fn(&ColumnMetrics) -> f64| m.as_ref().map_or(f64::NAN, f);
        Self {
            dim: run.case.dim,
            density: density_name(run.case.density),
            form: run.case.form.as_str(),
            kernel_set: run.case.kernel_set,
            walls: run.case.walls.as_str(),
            h_over_dx: H_OVER_DX,
            resolution: run.case.resolution,
            fluid_particles: run.fluid_particles,
            steps: run.steps,
            settled: run.outcome == Outcome::Settled,
            outcome: run.outcome.as_str(),
            l2_interior: get(|m| m.l2_interior),
            l2_wall: get(|m| m.l2_wall),
            l2_surface: get(|m| m.l2_surface),
            mean_density_ratio: get(|m| m.mean_density_ratio),
            reference_density_ratio: column.mean_density_ratio(),
            gradient_ratio: get(|m| m.gradient_ratio),
            lattice_gradient_ratio: run.case.lattice_gradient_ratio(),
            surface_drift: get(|m| m.surface_drift),
            compression_ratio: get(|m| m.compression_ratio),
            profile_change: get(|m| m.profile_change),
            max_speed_ratio: get(|m| m.max_speed_ratio),
            kinetic_ratio: get(|m| m.kinetic_ratio),
            peak_rise: get(|m| m.peak_rise),
            reason: match &run.outcome {
                Outcome::Failed { reason } => reason.clone(),
                _ => String::new(),
            },
        }
    }
}

/// One bin of `hydrostatic_profile.csv`.
#[derive(Debug, Serialize)]
struct ProfileRow {
    dim: usize,
    /// "summation" or "continuity" (the column `density` is the bin's mean density).
    density_formulation: &'static str,
    form: &'static str,
    kernel_set: KernelSetName,
    resolution: usize,
    y: f64,
    depth_over_h: f64,
    pressure: f64,
    reference: f64,
    pressure_over_rho0_g_h: f64,
    density: f64,
}

/// One row of `hydrostatic_order.csv`: the fitted order over the 2D resolutions.
#[derive(Debug, Serialize)]
struct OrderRow {
    /// "summation" or "continuity".
    density: &'static str,
    form: &'static str,
    kernel_set: KernelSetName,
    region: &'static str,
    resolutions: String,
    errors: String,
    order: f64,
}

/// Writes `hydrostatic.csv`, `hydrostatic_profile.csv`, `hydrostatic_order.csv`,
/// `hydrostatic_walls.csv` (the other wall treatments' runs beside their Adami
/// counterparts), the plots and the summary rows.
pub fn write_hydrostatic_report(
    report: &Report,
    check: &HydrostaticCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let column = &check.column;
    let mut files = vec![
        report.write_csv(
            "hydrostatic.csv",
            check.runs.iter().map(|r| RunRow::new(r, column)),
        )?,
        report.write_csv("hydrostatic_profile.csv", profile_rows(check))?,
        report.write_csv("hydrostatic_order.csv", order_rows(check))?,
        report.write_csv(
            "hydrostatic_walls.csv",
            wall_pairs(check)
                .into_iter()
                .flat_map(|(adami, other)| [adami, other])
                .map(|r| RunRow::new(r, column)),
        )?,
    ];
    // One set of figures per density formulation: summation's under the names they had
    // before continuity density was added, continuity's with a suffix.
    for density in check.densities() {
        let one = check.with_density(density);
        let suffix = match density {
            DensityFormulation::Summation => "",
            DensityFormulation::Continuity => "_continuity",
        };
        for (dim, resolution) in configurations(&one) {
            files.extend(report.save_figure(
                &format!("hydrostatic_pressure_{dim}d_h{resolution}{suffix}"),
                &pressure_figure(&one, dim, resolution),
            )?);
        }
        files.extend(report.save_figure(
            &format!("hydrostatic_convergence{suffix}"),
            &convergence_figure(&one),
        )?);
        files.extend(report.save_figure(
            &format!("hydrostatic_density{suffix}"),
            &density_figure(&one),
        )?);
    }
    let mut rows = summary_rows(&check.with_density(DensityFormulation::Summation));
    rows.extend(continuity_rows(check));
    rows.extend(
        check
            .densities()
            .into_iter()
            .filter_map(|d| wall_row(check, d)),
    );
    files.push(report.update_summary(NAME, &rows)?);
    Ok(files)
}

/// The density formulation of a figure's runs, for its title (kept short: the titles fill
/// the figure's width): "summation density" or "continuity density".
fn density_title(check: &HydrostaticCheck) -> String {
    let names: Vec<&str> = check.densities().into_iter().map(density_name).collect();
    format!("{} density", names.join(" and "))
}

/// The finest resolution run in `dim` dimensions.
fn finest(check: &HydrostaticCheck, dim: usize) -> Option<usize> {
    check
        .runs
        .iter()
        .filter(|r| r.case.dim == dim)
        .map(|r| r.case.resolution)
        .max()
}

/// The (dimension, resolution) pairs that were run, 2D first, coarse to fine.
fn configurations(check: &HydrostaticCheck) -> Vec<(usize, usize)> {
    let mut pairs: Vec<(usize, usize)> = check
        .runs
        .iter()
        .map(|r| (r.case.dim, r.case.resolution))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The 2D resolutions, coarse to fine.
fn resolutions_2d(check: &HydrostaticCheck) -> Vec<usize> {
    configurations(check)
        .into_iter()
        .filter(|&(dim, _)| dim == 2)
        .map(|(_, resolution)| resolution)
        .collect()
}

/// The metrics of a run that settled.
fn settled(run: &ColumnRun) -> Option<ColumnMetrics> {
    run.metrics.filter(|_| run.outcome == Outcome::Settled)
}

/// The metrics of a run that settled or is still moving, but not unstable or failed.
fn reached_window(run: &ColumnRun) -> Option<ColumnMetrics> {
    run.metrics
        .filter(|_| matches!(run.outcome, Outcome::Settled | Outcome::Moving { .. }))
}

/// " (moving / settled)" if any of `runs` did not settle, else "".
fn outcomes_unless_settled(runs: &[&ColumnRun]) -> String {
    if runs.iter().all(|r| r.outcome == Outcome::Settled) {
        return String::new();
    }
    let names: Vec<&str> = runs.iter().map(|r| r.outcome.as_str()).collect();
    format!(" ({})", names.join(" / "))
}

fn profile_rows(check: &HydrostaticCheck) -> impl Iterator<Item = ProfileRow> + '_ {
    let column = check.column;
    check.runs.iter().flat_map(move |run| {
        run.profile.iter().map(move |b| ProfileRow {
            dim: run.case.dim,
            density_formulation: density_name(run.case.density),
            form: run.case.form.as_str(),
            kernel_set: run.case.kernel_set,
            resolution: run.case.resolution,
            y: b.y,
            depth_over_h: (column.height - b.y) / column.height,
            pressure: b.pressure,
            reference: b.reference,
            pressure_over_rho0_g_h: b.pressure / column.pressure_scale(),
            density: b.density,
        })
    })
}

/// The (dx / H, error) points of one form, set and region over the 2D resolutions at
/// which it settled.
fn error_points(
    check: &HydrostaticCheck,
    form: PressureForm,
    kernel_set: KernelSetName,
    region: Region,
) -> Vec<(f64, f64)> {
    check
        .of(2, form, kernel_set)
        .filter_map(|r| Some((1.0 / r.case.resolution as f64, region.error(&settled(r)?))))
        .collect()
}

fn order_rows(check: &HydrostaticCheck) -> Vec<OrderRow> {
    let mut rows = Vec::new();
    for density in check.densities() {
        let one = check.with_density(density);
        for kernel_set in KernelSetName::ALL {
            for form in PressureForm::ALL {
                for region in Region::ALL {
                    let points = error_points(&one, form, kernel_set, region);
                    let join = |f: &dyn Fn(&(f64, f64)) -> String| {
                        points.iter().map(f).collect::<Vec<_>>().join(" ")
                    };
                    rows.push(OrderRow {
                        density: density_name(density),
                        form: form.as_str(),
                        kernel_set,
                        region: region.as_str(),
                        resolutions: join(&|p| format!("{:.0}", 1.0 / p.0)),
                        errors: join(&|p| format!("{:.4e}", p.1)),
                        order: convergence_order(&points),
                    });
                }
            }
        }
    }
    rows
}

/// Pressure against depth at `resolution`, one panel per kernel set, forms as series, with
/// the reference profile.
fn pressure_figure(check: &HydrostaticCheck, dim: usize, resolution: usize) -> Figure {
    let column = check.column;
    let scale = column.pressure_scale();
    // The reference surface of the figure's runs (one density formulation per figure).
    let density = check.densities().first().copied().unwrap_or_default();
    let surface = column.reference_surface(density);
    let reference = Series {
        label: "exact (linear EOS)".into(),
        points: (0..=50)
            .map(|i| {
                let y = surface * i as f64 / 50.0;
                (
                    (column.height - y) / column.height,
                    column.pressure_below(surface, y) / scale,
                )
            })
            .collect(),
        colour: PressureForm::ALL.len(),
    };
    let panels = KernelSetName::ALL
        .iter()
        .map(|&kernel_set| {
            let mut series = vec![reference.clone()];
            for form in PressureForm::ALL {
                let Some(run) = check
                    .of(dim, form, kernel_set)
                    .find(|r| r.case.resolution == resolution)
                else {
                    continue;
                };
                series.push(Series {
                    label: format!("{form} ({})", run.outcome.as_str()),
                    points: run
                        .profile
                        .iter()
                        .map(|b| ((column.height - b.y) / column.height, b.pressure / scale))
                        .collect(),
                    colour: form_colour(form),
                });
            }
            Panel {
                title: format!("{kernel_set}"),
                x_label: "depth (H - y) / H".into(),
                y_label: "p / (rho0 g H)".into(),
                series,
                y_range: Some(PRESSURE_AXIS),
                ..Panel::default()
            }
        })
        .collect();
    Figure {
        title: format!(
            "Hydrostatic column {dim}D, H/dx = {resolution}, h = {H_OVER_DX} dx, {}: mean pressure (outcome)",
            density_title(check)
        ),
        panels,
        columns: 2,
    }
}

/// log10 of the 2D pressure error of the settled runs against log10 (dx/H), so that the
/// drawn slope is the fitted order: one row of panels per region, one panel per kernel set,
/// forms as series labelled with the order.
fn convergence_figure(check: &HydrostaticCheck) -> Figure {
    let mut panels = Vec::new();
    for region in Region::ALL {
        for kernel_set in KernelSetName::ALL {
            let series = PressureForm::ALL
                .iter()
                .map(|&form| {
                    let points = error_points(check, form, kernel_set, region);
                    Series {
                        label: format!("{form} (order {:.2})", convergence_order(&points)),
                        points: points
                            .iter()
                            .map(|(dx, e)| (dx.log10(), e.log10()))
                            .collect(),
                        colour: form_colour(form),
                    }
                })
                .collect();
            panels.push(Panel {
                title: format!("{kernel_set}, {}", region.as_str()),
                x_label: "log10(dx/H)".into(),
                y_label: "log10(rel. L2 pressure error)".into(),
                series,
                y_range: Some(-3.0..1.0),
                markers: true,
                ..Panel::default()
            });
        }
    }
    Figure {
        title: format!(
            "Hydrostatic pressure error of the settled runs, 2D, {} (slope = order)",
            density_title(check)
        ),
        panels,
        columns: KernelSetName::ALL.len(),
    }
}

/// Mean density over rho0 of every configuration (x: its index in [`configurations`]), one
/// panel per kernel set, forms as series; unstable and failed runs are left out.
fn density_figure(check: &HydrostaticCheck) -> Figure {
    let reference = check.column.mean_density_ratio();
    let configurations = configurations(check);
    let x_label = configurations
        .iter()
        .enumerate()
        .map(|(i, (dim, resolution))| format!("{}: {dim}D H/dx {resolution}", i + 1))
        .collect::<Vec<_>>()
        .join(", ");
    let panels = KernelSetName::ALL
        .iter()
        .map(|&kernel_set| Panel {
            title: format!("{kernel_set}"),
            x_label: x_label.clone(),
            y_label: "mean rho / rho0".into(),
            series: PressureForm::ALL
                .iter()
                .map(|&form| Series {
                    label: form.to_string(),
                    points: configurations
                        .iter()
                        .enumerate()
                        .filter_map(|(i, &(dim, resolution))| {
                            let run = check
                                .of(dim, form, kernel_set)
                                .find(|r| r.case.resolution == resolution)?;
                            Some(((i + 1) as f64, reached_window(run)?.mean_density_ratio))
                        })
                        .collect(),
                    colour: form_colour(form),
                })
                .collect(),
            y_range: Some(0.995..1.02),
            reference: Some((reference, format!("exact {reference:.4}"))),
            markers: true,
        })
        .collect();
    Figure {
        title: format!(
            "Mean core density, {} (time-averaged; unstable runs left out)",
            density_title(check)
        ),
        panels,
        columns: 2,
    }
}

fn summary_rows(check: &HydrostaticCheck) -> Vec<SummaryRow> {
    let mut rows = vec![row(
        format!(
            "outcomes of all configurations (settled: half-window profiles within \
             {SETTLED_TOLERANCE} rho0 g H; unstable: a speed above sqrt(2 g H))"
        ),
        outcome_counts(check),
        "reported".into(),
    )];
    rows.extend(Region::ALL.map(|region| form_ratio_row(check, region)));
    if let Some(resolution) = finest(check, 2) {
        rows.extend(Region::ALL.map(|region| region_row(check, resolution, region)));
        rows.push(mean_pressure_row(check, resolution));
        rows.push(lattice_prediction_row(check, resolution));
    }
    rows.extend(
        [PressureForm::DensityWeighted, PressureForm::PressureSum].map(|f| order_row(check, f)),
    );
    rows
}

/// Each run of another wall treatment with its Adami counterpart (the same case
/// otherwise).
fn wall_pairs(check: &HydrostaticCheck) -> Vec<(&ColumnRun, &ColumnRun)> {
    check
        .wall_runs
        .iter()
        .filter_map(|other| {
            let adami = ColumnCase {
                walls: sph_core::WallTreatment::Adami,
                ..other.case
            };
            Some((check.runs.iter().find(|r| r.case == adami)?, other))
        })
        .collect()
}

/// The wall-region error of each other wall treatment against Adami's, 2D, form A, per
/// kernel set and resolution, with `density`; which is lower is counted over the pairs in
/// which both settled (the runs are deterministic: any difference is the treatment's).
fn wall_row(check: &HydrostaticCheck, density: DensityFormulation) -> Option<SummaryRow> {
    let pairs: Vec<_> = wall_pairs(check)
        .into_iter()
        .filter(|(a, _)| a.case.density == density)
        .collect();
    let treatment = pairs.first()?.1.case.walls;
    let mut parts = Vec::new();
    let mut ratios = Vec::new();
    for (adami, other) in &pairs {
        let case = &adami.case;
        let error = |r: &ColumnRun| settled(r).map(|m| Region::Wall.error(&m));
        let text = |e: Option<f64>| e.map_or("not settled".to_string(), |e| format!("{e:.3}"));
        let (a, o) = (error(adami), error(other));
        parts.push(format!(
            "H/dx {} {}: {} -> {}",
            case.resolution,
            case.kernel_set,
            text(a),
            text(o)
        ));
        if let (Some(a), Some(o)) = (a, o) {
            ratios.push(o / a);
        }
    }
    Some(row(
        format!(
            "wall treatment, {} density: the pressure error {} (relative L2), adami -> \
             {treatment}, 2D, form A",
            density_name(density),
            Region::Wall.description()
        ),
        format!(
            "{}; {treatment} over adami, where both settled: {}",
            parts.join(", "),
            ratio_summary(&mut ratios)
        ),
        "the lower error is the better wall treatment at rest; deterministic runs, so \
         any difference is the treatment's"
            .into(),
    ))
}

/// A finding of this check.
fn row(item: String, measured: String, criterion: String) -> SummaryRow {
    SummaryRow::new(NAME, item, measured, criterion, Verdict::Finding)
}

/// The 2D run of `form` and `kernel_set` at `resolution`.
fn run_at(
    check: &HydrostaticCheck,
    form: PressureForm,
    kernel_set: KernelSetName,
    resolution: usize,
) -> Option<&ColumnRun> {
    check
        .of(2, form, kernel_set)
        .find(|r| r.case.resolution == resolution)
}

/// The forms the accuracy rows compare (the control is left out).
const COMPARED: [PressureForm; 3] = [
    PressureForm::DensityWeighted,
    PressureForm::MeanPressure,
    PressureForm::PressureSum,
];

/// The error in `region` of each compared form at the finest 2D resolution, per kernel set,
/// and which form is lowest, counted over the kernel sets in which all three settled.
fn region_row(check: &HydrostaticCheck, resolution: usize, region: Region) -> SummaryRow {
    let mut measured = String::new();
    let mut wins = [0usize; 3];
    for kernel_set in KernelSetName::ALL {
        let runs: Vec<Option<&ColumnRun>> = COMPARED
            .iter()
            .map(|&f| run_at(check, f, kernel_set, resolution))
            .collect();
        let texts: Vec<String> = runs
            .iter()
            .map(|r| match r {
                Some(run) => settled(run).map_or_else(
                    || run.outcome.as_str().to_owned(),
                    |m| format!("{:.3}", region.error(&m)),
                ),
                None => "-".into(),
            })
            .collect();
        let _ = write!(measured, "{kernel_set}: {}; ", texts.join(" / "));
        let errors: Option<Vec<f64>> = runs
            .iter()
            .map(|r| settled((*r)?).map(|m| region.error(&m)))
            .collect();
        if let Some(best) = errors.and_then(|e| {
            (0..3)
                .filter(|&i| e[i].is_finite())
                .min_by(|&a, &b| e[a].total_cmp(&e[b]))
        }) {
            wins[best] += 1;
        }
    }
    let ranked = COMPARED
        .iter()
        .zip(wins)
        .filter(|(_, w)| *w > 0)
        .map(|(f, w)| format!("{f} lowest in {w}"))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = write!(
        measured,
        "{} (kernel sets where all three settled)",
        if ranked.is_empty() {
            "none ranked"
        } else {
            &ranked
        }
    );
    row(
        format!(
            "rel. L2 pressure error {}, 2D H/dx = {resolution} \
             (density-weighted / mean-pressure / pressure-sum)",
            region.description()
        ),
        measured,
        "exact linear-EOS column; lower is better".into(),
    )
}

/// What MeanPressure's 1/2 does to the settled column, against DensityWeighted.
fn mean_pressure_row(check: &HydrostaticCheck, resolution: usize) -> SummaryRow {
    let mut parts = Vec::new();
    for kernel_set in KernelSetName::ALL {
        let pair = (
            run_at(check, PressureForm::MeanPressure, kernel_set, resolution),
            run_at(check, PressureForm::DensityWeighted, kernel_set, resolution),
        );
        let (Some(b), Some(a)) = pair else { continue };
        parts.push(match (reached_window(b), reached_window(a)) {
            (Some(mb), Some(ma)) => format!(
                "{kernel_set}{}: gradient {:.2} vs {:.2}, mean rho/rho0 - 1 {:.4} vs {:.4} \
                 (x{:.2}), centre-of-mass drop x{:.2} vs x{:.2}",
                outcomes_unless_settled(&[b, a]),
                mb.gradient_ratio,
                ma.gradient_ratio,
                mb.mean_density_ratio - 1.0,
                ma.mean_density_ratio - 1.0,
                (mb.mean_density_ratio - 1.0) / (ma.mean_density_ratio - 1.0),
                mb.compression_ratio,
                ma.compression_ratio,
            ),
            _ => format!(
                "{kernel_set}: not compared ({} / {})",
                b.outcome.as_str(),
                a.outcome.as_str()
            ),
        });
    }
    row(
        format!(
            "mean-pressure (with the 1/2) against density-weighted, 2D H/dx = {resolution}: \
             interior pressure gradient / exact, compression, centre-of-mass drop / exact"
        ),
        parts.join("; "),
        format!(
            "exact: gradient 1, mean rho/rho0 - 1 = {:.4}, drop 1",
            check.column.mean_density_ratio() - 1.0
        ),
    )
}

/// The settled runs' interior gradient against the lattice prediction S/(f mu).
fn lattice_prediction_row(check: &HydrostaticCheck, resolution: usize) -> SummaryRow {
    let predictions: Vec<String> = check
        .runs
        .iter()
        .filter(|r| r.case.form != PressureForm::PressureSum)
        .filter(|r| r.case.dim == 3 || r.case.resolution == resolution)
        .filter_map(|r| {
            let m = settled(r)?;
            Some(format!(
                "{}D {} {}: {:.3} vs {:.3}",
                r.case.dim,
                r.case.kernel_set,
                r.case.form,
                m.gradient_ratio,
                r.case.lattice_gradient_ratio()
            ))
        })
        .collect();
    row(
        format!(
            "interior pressure gradient / exact against the lattice prediction S/(f mu) \
             (settled runs, 2D H/dx = {resolution} and 3D; pressure-sum as density-weighted)"
        ),
        predictions.join("; "),
        "S: the density kernel's lattice sum, mu: the pressure kernel's lattice gradient \
         moment, at h = 2 dx (Check 1); f = 1/2 for mean-pressure"
            .into(),
    )
}

/// The fitted order of the interior error of `form`, per kernel set.
fn order_row(check: &HydrostaticCheck, form: PressureForm) -> SummaryRow {
    let orders: Vec<String> = KernelSetName::ALL
        .iter()
        .map(|&k| {
            let points = error_points(check, form, k, Region::Interior);
            format!(
                "{k} {:.2} ({} resolutions)",
                convergence_order(&points),
                points.len()
            )
        })
        .collect();
    row(
        format!(
            "{form}: fitted order of the interior pressure error over the settled 2D runs, \
             H/dx = {:?}, h = {H_OVER_DX} dx",
            resolutions_2d(check)
        ),
        orders.join(", "),
        "h/dx fixed: no convergence expected from the kernel's lattice error".into(),
    )
}

/// The pressure-sum error over the density-weighted one in `region`, over every
/// configuration (dimension, resolution, kernel set) in which both settled: median and range.
fn form_ratio_row(check: &HydrostaticCheck, region: Region) -> SummaryRow {
    let settled_error = |form, case: &ColumnCase| {
        check
            .runs
            .iter()
            .find(|r| r.case == ColumnCase { form, ..*case })
            .and_then(settled)
            .map(|m| region.error(&m))
    };
    let mut ratios: Vec<f64> = check
        .runs
        .iter()
        .filter(|r| r.case.form == PressureForm::DensityWeighted)
        .filter_map(|r| {
            let a = settled_error(PressureForm::DensityWeighted, &r.case)?;
            let b = settled_error(PressureForm::PressureSum, &r.case)?;
            Some(b / a).filter(|x| x.is_finite())
        })
        .collect();
    let measured = ratio_summary(&mut ratios);
    row(
        format!(
            "pressure-sum / density-weighted rel. L2 pressure error {}, every configuration \
             where both settled",
            region.description()
        ),
        measured,
        "below 1: pressure-sum (form B without the 1/2) more accurate".into(),
    )
}

/// "median 1.00, range 0.87 to 1.81; lower in 3 of 8" of the ratios (sorted in place).
fn ratio_summary(ratios: &mut [f64]) -> String {
    ratios.sort_by(f64::total_cmp);
    match (ratios.first(), ratios.last()) {
        (Some(lo), Some(hi)) => format!(
            "median {:.2}, range {lo:.2} to {hi:.2}; lower in {} of {}",
            (ratios[(ratios.len() - 1) / 2] + ratios[ratios.len() / 2]) / 2.0,
            ratios.iter().filter(|&&x| x < 1.0).count(),
            ratios.len()
        ),
        _ => "no configuration where both settled".into(),
    }
}

/// "settled 40, moving 12, unstable 10, failed 2 of 64: unstable ...".
fn outcome_counts(check: &HydrostaticCheck) -> String {
    let count = |name: &str| {
        check
            .runs
            .iter()
            .filter(|r| r.outcome.as_str() == name)
            .count()
    };
    let mut text = format!(
        "settled {}, moving {}, unstable {}, failed {} of {}",
        count("settled"),
        count("moving"),
        count("unstable"),
        count("failed"),
        check.runs.len()
    );
    let unsettled: Vec<String> = check
        .runs
        .iter()
        .filter(|r| r.outcome != Outcome::Settled && r.case.form.conserves_momentum())
        .map(|r| {
            format!(
                "{}D/{}/{}/{}: {}",
                r.case.dim,
                r.case.resolution,
                r.case.kernel_set,
                r.case.form,
                r.outcome.as_str()
            )
        })
        .collect();
    if !unsettled.is_empty() {
        let _ = write!(
            text,
            "; not settled (conservative forms): {}",
            unsettled.join(", ")
        );
    }
    text
}

/// The forms of the free-surface finding, forms A and pressure-sum: mean-pressure's surface
/// error is that of its doubled gradient, the non-conservative control's that of its
/// instability.
const SURFACE_FORMS: [PressureForm; 2] = [PressureForm::DensityWeighted, PressureForm::PressureSum];

/// A continuity-density finding.
fn continuity_row(item: String, measured: String, criterion: String) -> SummaryRow {
    row(format!("continuity density: {item}"), measured, criterion)
}

/// The surface stayed intact over the whole run: no fluid particle rose h above H.
fn intact(run: &ColumnRun) -> bool {
    run.metrics.is_some_and(|m| m.peak_rise < 1.0)
}

/// The run of `check` with `case`'s configuration but the density formulation `density`.
fn counterpart<'a>(
    check: &'a HydrostaticCheck,
    case: &ColumnCase,
    density: DensityFormulation,
) -> Option<&'a ColumnRun> {
    check
        .runs
        .iter()
        .find(|r| r.case == ColumnCase { density, ..*case })
}

/// The continuity-density rows, each against the summation runs of the same configuration.
fn continuity_rows(check: &HydrostaticCheck) -> Vec<SummaryRow> {
    let continuity = check.with_density(DensityFormulation::Continuity);
    if continuity.runs.is_empty() {
        return Vec::new();
    }
    let summation = check.with_density(DensityFormulation::Summation);
    let mut rows = vec![
        continuity_row(
            format!(
                "outcomes of all configurations (Fourtakas diffusion delta = {}, hydrostatic \
                 initial density, pressure against the exact column with its surface at H; \
                 settled and unstable as for summation density; surface intact: no fluid \
                 particle rose h above H over the whole run)",
                CONTINUITY_DIFFUSION.delta()
            ),
            format!(
                "{}; surface intact in {} of {} (summation density: {} of {})",
                outcome_counts(&continuity),
                continuity.runs.iter().filter(|r| intact(r)).count(),
                continuity.runs.len(),
                summation.runs.iter().filter(|r| intact(r)).count(),
                summation.runs.len(),
            ),
            "reported".into(),
        ),
        settle_row(&summation, &continuity),
    ];
    rows.extend(Region::ALL.map(|region| density_ratio_row(check, region)));
    if let Some(resolution) = finest(&continuity, 2) {
        rows.extend(
            Region::ALL.map(|region| finest_region_row(check, &continuity, resolution, region)),
        );
        rows.push(column_shape_row(check, &continuity, resolution));
    }
    rows.push(tension_row(&summation, &continuity));
    rows
}

/// Per kernel set and form: how many configurations settled with continuity density, and with
/// summation density.
fn settle_row(summation: &HydrostaticCheck, continuity: &HydrostaticCheck) -> SummaryRow {
    let count = |check: &HydrostaticCheck, form, kernel_set| {
        let runs: Vec<&ColumnRun> = check
            .runs
            .iter()
            .filter(|r| r.case.form == form && r.case.kernel_set == kernel_set)
            .collect();
        let settled = runs
            .iter()
            .filter(|r| r.outcome == Outcome::Settled)
            .count();
        format!("{settled}/{}", runs.len())
    };
    let parts: Vec<String> = KernelSetName::ALL
        .iter()
        .map(|&kernel_set| {
            let forms: Vec<String> = PressureForm::ALL
                .iter()
                .map(|&form| {
                    format!(
                        "{form} {} ({})",
                        count(continuity, form, kernel_set),
                        count(summation, form, kernel_set)
                    )
                })
                .collect();
            format!("{kernel_set}: {}", forms.join(", "))
        })
        .collect();
    continuity_row(
        "configurations settled per kernel set and form, continuity (summation) density".into(),
        parts.join("; "),
        format!("settled: half-window profiles within {SETTLED_TOLERANCE} rho0 g H"),
    )
}

/// The continuity error over the summation error in `region`, over every configuration in
/// which both settled: median and range.
fn density_ratio_row(check: &HydrostaticCheck, region: Region) -> SummaryRow {
    let mut ratios: Vec<f64> = check
        .runs
        .iter()
        .filter(|r| r.case.density == DensityFormulation::Continuity)
        .filter_map(|r| {
            let c = region.error(&settled(r)?);
            let s = region.error(&settled(counterpart(
                check,
                &r.case,
                DensityFormulation::Summation,
            )?)?);
            Some(c / s).filter(|x| x.is_finite())
        })
        .collect();
    continuity_row(
        format!(
            "continuity / summation rel. L2 pressure error {}, every configuration (form, \
             kernel set, dimension, resolution) where both settled",
            region.description()
        ),
        ratio_summary(&mut ratios),
        "below 1: continuity density more accurate".into(),
    )
}

/// "0.123" for a settled run, "0.123 (moving)" for one still moving, else its outcome.
fn error_text(run: Option<&ColumnRun>, region: Region) -> String {
    let Some(run) = run else { return "-".into() };
    match (reached_window(run), &run.outcome) {
        (Some(m), Outcome::Settled) => format!("{:.3}", region.error(&m)),
        (Some(m), outcome) => format!("{:.3} ({})", region.error(&m), outcome.as_str()),
        (None, outcome) => outcome.as_str().to_owned(),
    }
}

/// The error in `region` of each compared form at the finest 2D resolution, continuity
/// density against summation density, per kernel set.
fn finest_region_row(
    check: &HydrostaticCheck,
    continuity: &HydrostaticCheck,
    resolution: usize,
    region: Region,
) -> SummaryRow {
    let parts: Vec<String> = KernelSetName::ALL
        .iter()
        .map(|&kernel_set| {
            let forms: Vec<String> = COMPARED
                .iter()
                .map(|&form| {
                    let c = run_at(continuity, form, kernel_set, resolution);
                    let s =
                        c.and_then(|c| counterpart(check, &c.case, DensityFormulation::Summation));
                    format!("{} vs {}", error_text(c, region), error_text(s, region))
                })
                .collect();
            format!("{kernel_set}: {}", forms.join(" / "))
        })
        .collect();
    continuity_row(
        format!(
            "rel. L2 pressure error {}, 2D H/dx = {resolution}, continuity vs summation \
             (density-weighted / mean-pressure / pressure-sum)",
            region.description()
        ),
        parts.join("; "),
        "exact linear-EOS column; lower is better; a run still moving is marked".into(),
    )
}

/// Mean density, surface drift and centre-of-mass drop over the exact column's at the finest
/// 2D resolution, continuity against summation, for forms A and pressure-sum.
fn column_shape_row(
    check: &HydrostaticCheck,
    continuity: &HydrostaticCheck,
    resolution: usize,
) -> SummaryRow {
    let mut parts = Vec::new();
    for kernel_set in KernelSetName::ALL {
        for form in SURFACE_FORMS {
            let Some(c) = run_at(continuity, form, kernel_set, resolution) else {
                continue;
            };
            let s = counterpart(check, &c.case, DensityFormulation::Summation);
            let text = |run: Option<&ColumnRun>| match run.and_then(reached_window) {
                Some(m) => format!(
                    "rho/rho0 {:.4}, drift {:+.1e} H, drop x{:.2}",
                    m.mean_density_ratio, m.surface_drift, m.compression_ratio
                ),
                None => run.map_or("-", |r| r.outcome.as_str()).to_owned(),
            };
            parts.push(format!(
                "{kernel_set} {form}{}: {} vs {}",
                outcomes_unless_settled(&[Some(c), s].into_iter().flatten().collect::<Vec<_>>()),
                text(Some(c)),
                text(s)
            ));
        }
    }
    continuity_row(
        format!(
            "mean density, surface drift over the window and centre-of-mass drop / exact, 2D \
             H/dx = {resolution}, continuity vs summation"
        ),
        parts.join("; "),
        format!(
            "exact: mean rho/rho0 {:.4}, drift 0, drop 1 (a continuity column starts at the \
             hydrostatic density, so it need not move to hold its pressure: drop 0 is its \
             equilibrium)",
            check.column.mean_density_ratio()
        ),
    )
}

/// The verdict on "continuity density removes the free-surface tension", by the rule in the
/// row's item.
fn tension_row(summation: &HydrostaticCheck, continuity: &HydrostaticCheck) -> SummaryRow {
    let broken: Vec<String> = continuity
        .runs
        .iter()
        .filter(|r| r.case.form.conserves_momentum())
        .filter(|r| !intact(r) || !matches!(r.outcome, Outcome::Settled | Outcome::Moving { .. }))
        .map(|r| {
            format!(
                "{}D/{}/{}/{}: {}{}",
                r.case.dim,
                r.case.resolution,
                r.case.kernel_set,
                r.case.form,
                r.outcome.as_str(),
                if intact(r) { "" } else { ", surface broken" }
            )
        })
        .collect();
    let surface_errors = |check: &HydrostaticCheck| -> Vec<f64> {
        let mut errors: Vec<f64> = check
            .runs
            .iter()
            .filter(|r| SURFACE_FORMS.contains(&r.case.form))
            .filter_map(|r| Some(settled(r)?.l2_surface))
            .collect();
        errors.sort_by(f64::total_cmp);
        errors
    };
    let (c, s) = (surface_errors(continuity), surface_errors(summation));
    let range = |e: &[f64]| match (e.first(), e.last()) {
        (Some(lo), Some(hi)) => format!("{lo:.3} to {hi:.3} ({} runs)", e.len()),
        _ => "no settled run".into(),
    };
    let intact_all = broken.is_empty();
    let below = match (c.last(), s.first()) {
        (Some(worst), Some(best)) => worst < best,
        _ => false,
    };
    let verdict = match (intact_all, below) {
        (true, true) => "removed",
        (false, false) => "not removed",
        _ => "partly removed",
    };
    let measured = format!(
        "(a) {}{}; (b) {}: surface error with continuity {} against summation {}; {verdict}",
        if intact_all { "yes" } else { "no" },
        if intact_all {
            String::new()
        } else {
            format!(" ({})", broken.join(", "))
        },
        if below { "yes" } else { "no" },
        range(&c),
        range(&s),
    );
    continuity_row(
        "does continuity density remove the free-surface tension finding? Rule, stated before \
         the numbers: removed if (a) every run of a conservative form (all but the \
         non-conservative control; every kernel set, muller included, dimension and \
         resolution) keeps its surface intact and is neither unstable nor failed, and (b) \
         the largest surface error of the settled form-A and pressure-sum runs with \
         continuity density is below the smallest with summation density; partly removed if \
         one of (a), (b) holds"
            .into(),
        measured,
        "the summation-density finding: the muller set thrown apart, forms A and pressure-sum \
         off by 11 % to 45 % near the surface"
            .into(),
    )
}
