//! The hydrostatic check's tables, plots and summary rows.

use super::{
    CONTINUITY_DIFFUSION, Column, ColumnCase, ColumnMetrics, ColumnRun, H_OVER_DX,
    HydrostaticCheck, NAME, Outcome, SETTLED_TOLERANCE, convergence_order, density_name,
};
use crate::plot::{Figure, Panel, Series};
use crate::report::{
    Report, ReportError, SummaryRow, form_colour, listed, max_nan, median, min_nan,
};
use serde::Serialize;
use sph_core::{DensityFormulation, PressureForm};
use sph_kernels::KernelSetName;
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

/// The summation-density rows: outcomes, the forms compared, the
/// mean-pressure column, the lattice prediction and the fitted orders.
fn summary_rows(check: &HydrostaticCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::from(outcome_rows(check, ""));
    rows.extend(Region::ALL.map(|region| form_ratio_row(check, region)));
    if let Some(resolution) = finest(check, 2) {
        rows.extend(Region::ALL.map(|region| region_row(check, resolution, region)));
        rows.extend(mean_pressure_rows(check, resolution));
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

/// The wall-region error of each other wall treatment over Adami's, 2D, form A, with
/// `density`: the median over the pairs (kernel set, resolution) in which both settled (the
/// runs are deterministic: any difference is the treatment's).
fn wall_row(check: &HydrostaticCheck, density: DensityFormulation) -> Option<SummaryRow> {
    let pairs: Vec<_> = wall_pairs(check)
        .into_iter()
        .filter(|(a, _)| a.case.density == density)
        .collect();
    let treatment = pairs.first()?.1.case.walls;
    let error = |r: &ColumnRun| settled(r).map(|m| Region::Wall.error(&m));
    let ratios: Vec<f64> = pairs
        .iter()
        .filter_map(|(adami, other)| Some(error(other)? / error(adami)?))
        .collect();
    Some(finding(
        format!(
            "wall treatment, {} density: {treatment} / adami rel. L2 pressure error {}, 2D, \
             form A, median where both settled",
            density_name(density),
            Region::Wall.description()
        ),
        median(ratios.iter().copied()),
        format!(
            "{} ({} run: kernel set x H/dx); lower is better at rest; deterministic runs",
            ratio_spread(&ratios, treatment.as_str(), "pairs where both settled"),
            pairs.len()
        ),
    ))
}

/// A finding of this check: a pure number.
fn finding(item: String, value: f64, text: String) -> SummaryRow {
    SummaryRow::finding(NAME, item, value, "", text)
}

/// "range 0.87 to 1.81; pressure-sum lower in 3 of 8 `compared`" of the ratios (lower: below
/// 1), or "no `compared`".
fn ratio_spread(ratios: &[f64], candidate: &str, compared: &str) -> String {
    if ratios.is_empty() {
        return format!("no {compared}");
    }
    format!(
        "range {:.2} to {:.2}; {candidate} lower in {} of {} {compared}",
        min_nan(ratios.iter().copied()),
        max_nan(ratios.iter().copied()),
        ratios.iter().filter(|&&x| x < 1.0).count(),
        ratios.len()
    )
}

/// "0.12 to 0.45" of `values`, or "none".
fn range(values: &[f64]) -> String {
    if values.is_empty() {
        return "none".into();
    }
    format!(
        "{:.3} to {:.3}",
        min_nan(values.iter().copied()),
        max_nan(values.iter().copied())
    )
}

/// "2D/20/muller/density-weighted": a run's dimension, H/dx, kernel set and form.
fn run_name(run: &ColumnRun) -> String {
    let c = &run.case;
    format!("{}D/{}/{}/{}", c.dim, c.resolution, c.kernel_set, c.form)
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

/// The lowest error in `region` of the compared forms' settled runs at the finest 2D
/// resolution, and per form the kernel sets in which it is the lowest of the three (counted
/// over the kernel sets in which all three settled).
fn region_row(check: &HydrostaticCheck, resolution: usize, region: Region) -> SummaryRow {
    let mut wins = [0usize; 3];
    let mut ranked = 0;
    let mut lowest: Option<(f64, KernelSetName, PressureForm)> = None;
    for kernel_set in KernelSetName::ALL {
        let errors: Vec<Option<f64>> = COMPARED
            .iter()
            .map(|&f| settled(run_at(check, f, kernel_set, resolution)?).map(|m| region.error(&m)))
            .collect();
        for (&form, error) in COMPARED.iter().zip(&errors) {
            if let Some(e) = error.filter(|e| e.is_finite())
                && lowest.is_none_or(|(l, _, _)| e < l)
            {
                lowest = Some((e, kernel_set, form));
            }
        }
        let all: Option<Vec<f64>> = errors.into_iter().collect();
        if let Some(best) = all.and_then(|e| {
            (0..3)
                .filter(|&i| e[i].is_finite())
                .min_by(|&a, &b| e[a].total_cmp(&e[b]))
        }) {
            wins[best] += 1;
            ranked += 1;
        }
    }
    let counts: Vec<String> = COMPARED
        .iter()
        .zip(wins)
        .map(|(f, w)| format!("{f} {w}"))
        .collect();
    finding(
        format!(
            "lowest rel. L2 pressure error {}, 2D H/dx = {resolution}, settled runs of \
             density-weighted, mean-pressure and pressure-sum",
            region.description()
        ),
        lowest.map_or(f64::NAN, |(e, _, _)| e),
        format!(
            "{}; {}",
            lowest.map_or("no settled run".to_owned(), |(_, k, f)| format!("{k} {f}")),
            if ranked == 0 {
                "no kernel set where all three settled, none ranked".to_owned()
            } else {
                format!(
                    "lowest form in the {ranked} kernel sets where all three settled: {}",
                    counts.join(", ")
                )
            }
        ),
    )
}

/// What MeanPressure's 1/2 does to the column at the finest 2D resolution, against
/// DensityWeighted, over the kernel sets in which both reached the window: the interior
/// gradient, and the compression.
fn mean_pressure_rows(check: &HydrostaticCheck, resolution: usize) -> [SummaryRow; 2] {
    let mut pairs = Vec::new();
    let mut moving = 0;
    for kernel_set in KernelSetName::ALL {
        let b = run_at(check, PressureForm::MeanPressure, kernel_set, resolution);
        let a = run_at(check, PressureForm::DensityWeighted, kernel_set, resolution);
        let (Some(b), Some(a)) = (b, a) else { continue };
        if let (Some(mb), Some(ma)) = (reached_window(b), reached_window(a)) {
            pairs.push((mb, ma));
            moving += usize::from(b.outcome != Outcome::Settled || a.outcome != Outcome::Settled);
        }
    }
    let of = |f: fn(&(ColumnMetrics, ColumnMetrics)) -> f64| -> Vec<f64> {
        pairs.iter().map(f).collect()
    };
    let compared = format!(
        "over {} kernel sets ({moving} with a run still moving)",
        pairs.len()
    );
    let gradient = of(|(b, _)| b.gradient_ratio);
    let excess = of(|(b, a)| (b.mean_density_ratio - 1.0) / (a.mean_density_ratio - 1.0));
    [
        finding(
            format!(
                "mean-pressure (with the 1/2): interior pressure gradient / exact, 2D H/dx = \
                 {resolution}, median over kernel sets"
            ),
            median(gradient.iter().copied()),
            format!(
                "range {}, density-weighted {}, {compared}; exact 1",
                range(&gradient),
                range(&of(|(_, a)| a.gradient_ratio))
            ),
        ),
        finding(
            format!(
                "mean-pressure / density-weighted compression (mean rho/rho0 - 1), 2D H/dx = \
                 {resolution}, median over kernel sets"
            ),
            median(excess.iter().copied()),
            format!(
                "range {}; centre-of-mass drop / exact {} against {}; exact rho/rho0 - 1 = {:.4}",
                range(&excess),
                range(&of(|(b, _)| b.compression_ratio)),
                range(&of(|(_, a)| a.compression_ratio)),
                check.column.mean_density_ratio() - 1.0
            ),
        ),
    ]
}

/// The settled runs' interior gradient against the lattice prediction S/(f mu): the largest
/// relative departure.
fn lattice_prediction_row(check: &HydrostaticCheck, resolution: usize) -> SummaryRow {
    let compared: Vec<(&ColumnRun, f64)> = check
        .runs
        .iter()
        .filter(|r| r.case.form != PressureForm::PressureSum)
        .filter(|r| r.case.dim == 3 || r.case.resolution == resolution)
        .filter_map(|r| {
            let m = settled(r)?;
            Some((r, m.gradient_ratio / r.case.lattice_gradient_ratio() - 1.0))
        })
        .collect();
    let worst = compared
        .iter()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    SummaryRow::finding(
        NAME,
        format!(
            "interior pressure gradient / exact against the lattice prediction S/(f mu): \
             largest abs(measured / predicted - 1), settled runs, 2D H/dx = {resolution} and 3D"
        ),
        worst.map_or(f64::NAN, |w| 100.0 * w.1.abs()),
        "%",
        format!(
            "{} of {} runs; S: lattice sum, mu: gradient moment at h = 2 dx (Check 1), f = 1/2 \
             for mean-pressure",
            worst.map_or("none settled".to_owned(), |(r, _)| format!(
                "worst {}D {} {}",
                r.case.dim, r.case.kernel_set, r.case.form
            )),
            compared.len()
        ),
    )
}

/// The fitted order of the interior error of `form`: the highest over the kernel sets.
fn order_row(check: &HydrostaticCheck, form: PressureForm) -> SummaryRow {
    let fits: Vec<(KernelSetName, f64, usize)> = KernelSetName::ALL
        .iter()
        .map(|&k| {
            let points = error_points(check, form, k, Region::Interior);
            (k, convergence_order(&points), points.len())
        })
        .collect();
    let finite: Vec<f64> = fits.iter().map(|f| f.1).filter(|o| o.is_finite()).collect();
    let each: Vec<String> = fits
        .iter()
        .map(|(k, order, n)| format!("{k} {order:.2} ({n})"))
        .collect();
    finding(
        format!(
            "{form}: highest fitted order of the interior pressure error over the settled 2D \
             runs, H/dx = {:?}, h = {H_OVER_DX} dx",
            resolutions_2d(check)
        ),
        max_nan(finite),
        format!(
            "per kernel set (resolutions settled): {}; h/dx fixed: no convergence expected",
            each.join(", ")
        ),
    )
}

/// The pressure-sum error over the density-weighted one in `region`, over every
/// configuration (dimension, resolution, kernel set) in which both settled: the median.
fn form_ratio_row(check: &HydrostaticCheck, region: Region) -> SummaryRow {
    let settled_error = |form, case: &ColumnCase| {
        check
            .runs
            .iter()
            .find(|r| r.case == ColumnCase { form, ..*case })
            .and_then(settled)
            .map(|m| region.error(&m))
    };
    let ratios: Vec<f64> = check
        .runs
        .iter()
        .filter(|r| r.case.form == PressureForm::DensityWeighted)
        .filter_map(|r| {
            let a = settled_error(PressureForm::DensityWeighted, &r.case)?;
            let b = settled_error(PressureForm::PressureSum, &r.case)?;
            Some(b / a).filter(|x| x.is_finite())
        })
        .collect();
    finding(
        format!(
            "pressure-sum / density-weighted rel. L2 pressure error {}, median over the \
             configurations where both settled",
            region.description()
        ),
        median(ratios.iter().copied()),
        format!(
            "{}; below 1: pressure-sum (form B without the 1/2) more accurate",
            ratio_spread(&ratios, "pressure-sum", "configurations where both settled")
        ),
    )
}

/// The outcome rows of `check` (one density formulation), items prefixed with `prefix`: how
/// many configurations settled, and which of the conservative forms' runs were unstable or
/// failed.
fn outcome_rows(check: &HydrostaticCheck, prefix: &str) -> [SummaryRow; 2] {
    let count = |name: &str| {
        check
            .runs
            .iter()
            .filter(|r| r.outcome.as_str() == name)
            .count()
    };
    let conservative: Vec<&ColumnRun> = check
        .runs
        .iter()
        .filter(|r| r.case.form.conserves_momentum())
        .collect();
    let broken: Vec<String> = conservative
        .iter()
        .filter(|r| !matches!(r.outcome, Outcome::Settled | Outcome::Moving { .. }))
        .map(|r| format!("{} {}", run_name(r), r.outcome.as_str()))
        .collect();
    let moving = conservative
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Moving { .. }))
        .count();
    [
        finding(
            format!("{prefix}configurations settled"),
            count("settled") as f64,
            format!(
                "of {}: moving {}, unstable {}, failed {}; settled: half-window profiles within \
                 {SETTLED_TOLERANCE} rho0 g H, unstable: a speed above sqrt(2 g H)",
                check.runs.len(),
                count("moving"),
                count("unstable"),
                count("failed"),
            ),
        ),
        finding(
            format!(
                "{prefix}conservative-form configurations unstable or failed (all forms but the \
                 non-conservative control)"
            ),
            broken.len() as f64,
            format!(
                "of {} ({moving} moving){}",
                conservative.len(),
                if broken.is_empty() {
                    String::new()
                } else {
                    format!(": {}", listed(&broken, 120))
                }
            ),
        ),
    ]
}

/// The forms of the free-surface finding, forms A and pressure-sum: mean-pressure's surface
/// error is that of its doubled gradient, the non-conservative control's that of its
/// instability.
const SURFACE_FORMS: [PressureForm; 2] = [PressureForm::DensityWeighted, PressureForm::PressureSum];

/// The prefix of the continuity-density rows' items.
const CONTINUITY: &str = "continuity density: ";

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
    let prefix = format!(
        "continuity density (Fourtakas diffusion delta = {}, hydrostatic initial density): ",
        CONTINUITY_DIFFUSION.delta()
    );
    let mut rows = Vec::from(outcome_rows(&continuity, &prefix));
    let intact_of = |c: &HydrostaticCheck| c.runs.iter().filter(|r| intact(r)).count();
    rows.push(finding(
        format!(
            "{CONTINUITY}configurations with the surface intact (no fluid particle rose h above H \
             over the whole run)"
        ),
        intact_of(&continuity) as f64,
        format!(
            "of {}; summation density: {} of {}",
            continuity.runs.len(),
            intact_of(&summation),
            summation.runs.len()
        ),
    ));
    rows.extend(KernelSetName::ALL.map(|k| settle_row(&summation, &continuity, k)));
    rows.extend(Region::ALL.map(|region| density_ratio_row(check, region)));
    if let Some(resolution) = finest(&continuity, 2) {
        rows.extend(
            Region::ALL.map(|region| finest_region_row(check, &continuity, resolution, region)),
        );
        rows.extend(column_shape_rows(check, &continuity, resolution));
    }
    rows.extend(tension_rows(&summation, &continuity));
    rows
}

/// For `kernel_set`: how many configurations settled with continuity density (the value),
/// and per form with continuity and with summation density.
fn settle_row(
    summation: &HydrostaticCheck,
    continuity: &HydrostaticCheck,
    kernel_set: KernelSetName,
) -> SummaryRow {
    let count = |check: &HydrostaticCheck, form: Option<PressureForm>| {
        let runs: Vec<&ColumnRun> = check
            .runs
            .iter()
            .filter(|r| r.case.kernel_set == kernel_set && form.is_none_or(|f| r.case.form == f))
            .collect();
        let settled = runs
            .iter()
            .filter(|r| r.outcome == Outcome::Settled)
            .count();
        (settled, runs.len())
    };
    let forms: Vec<String> = PressureForm::ALL
        .iter()
        .map(|&form| {
            let (c, s) = (count(continuity, Some(form)), count(summation, Some(form)));
            format!("{form} {}/{} ({}/{})", c.0, c.1, s.0, s.1)
        })
        .collect();
    let (all, of) = count(continuity, None);
    let (summation_all, summation_of) = count(summation, None);
    finding(
        format!("{CONTINUITY}configurations settled, {kernel_set}"),
        all as f64,
        format!(
            "of {of}, summation density {summation_all} of {summation_of}; {}",
            forms.join(", ")
        ),
    )
}

/// The continuity error over the summation error in `region`, over every configuration in
/// which both settled: the median.
fn density_ratio_row(check: &HydrostaticCheck, region: Region) -> SummaryRow {
    let ratios: Vec<f64> = check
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
    finding(
        format!(
            "{CONTINUITY}continuity / summation rel. L2 pressure error {}, median over the \
             configurations (form, kernel set, dimension, resolution) where both settled",
            region.description()
        ),
        median(ratios.iter().copied()),
        format!(
            "{}; below 1: continuity density more accurate",
            ratio_spread(&ratios, "continuity", "configurations where both settled")
        ),
    )
}

/// The continuity error over the summation error in `region` at the finest 2D resolution,
/// over the compared forms and kernel sets in which both reached the window (a run still
/// moving included): the median.
fn finest_region_row(
    check: &HydrostaticCheck,
    continuity: &HydrostaticCheck,
    resolution: usize,
    region: Region,
) -> SummaryRow {
    let mut ratios = Vec::new();
    let mut moving = 0;
    for kernel_set in KernelSetName::ALL {
        for form in COMPARED {
            let Some(c) = run_at(continuity, form, kernel_set, resolution) else {
                continue;
            };
            let Some(s) = counterpart(check, &c.case, DensityFormulation::Summation) else {
                continue;
            };
            if let (Some(mc), Some(ms)) = (reached_window(c), reached_window(s)) {
                ratios.push(region.error(&mc) / region.error(&ms));
                moving +=
                    usize::from(c.outcome != Outcome::Settled || s.outcome != Outcome::Settled);
            }
        }
    }
    finding(
        format!(
            "{CONTINUITY}continuity / summation rel. L2 pressure error {}, 2D H/dx = \
             {resolution}, median over the runs of the three forms that reached the window",
            region.description()
        ),
        median(ratios.iter().copied()),
        format!(
            "{} ({moving} with a run still moving); lower is better",
            ratio_spread(&ratios, "continuity", "pairs that reached the window")
        ),
    )
}

/// Centre-of-mass drop, mean density and surface drift at the finest 2D resolution,
/// continuity against summation, for forms A and pressure-sum, over the runs that reached the
/// window: one row each, the continuity runs' figure in the value.
fn column_shape_rows(
    check: &HydrostaticCheck,
    continuity: &HydrostaticCheck,
    resolution: usize,
) -> [SummaryRow; 3] {
    let (mut c, mut s) = (Vec::new(), Vec::new());
    for kernel_set in KernelSetName::ALL {
        for form in SURFACE_FORMS {
            let Some(run) = run_at(continuity, form, kernel_set, resolution) else {
                continue;
            };
            c.extend(reached_window(run));
            s.extend(
                counterpart(check, &run.case, DensityFormulation::Summation)
                    .and_then(reached_window),
            );
        }
    }
    let exact = check.column.mean_density_ratio();
    let of = |runs: &[ColumnMetrics], f: &dyn Fn(&ColumnMetrics) -> f64| -> Vec<f64> {
        runs.iter().map(f).collect()
    };
    let drop = |m: &ColumnMetrics| m.compression_ratio;
    let density = |m: &ColumnMetrics| 100.0 * (m.mean_density_ratio / exact - 1.0).abs();
    let drift = |m: &ColumnMetrics| m.surface_drift.abs();
    let at = format!("2D H/dx = {resolution}, forms A and pressure-sum");
    let runs = format!("{} continuity, {} summation runs", c.len(), s.len());
    [
        finding(
            format!("{CONTINUITY}centre-of-mass drop / exact, {at}, median"),
            median(of(&c, &drop)),
            format!(
                "range {}, summation {}; {runs}; 0 is a continuity column's equilibrium (it needs \
                 no motion), 1 summation's",
                range(&of(&c, &drop)),
                range(&of(&s, &drop))
            ),
        ),
        SummaryRow::finding(
            NAME,
            format!("{CONTINUITY}largest abs(mean rho/rho0 / exact - 1), {at}"),
            max_nan(of(&c, &density)),
            "%",
            format!(
                "summation {:.3} %; exact mean rho/rho0 {exact:.4}; {runs}",
                max_nan(of(&s, &density))
            ),
        ),
        SummaryRow::finding(
            NAME,
            format!("{CONTINUITY}largest abs(surface drift) over the window, {at}"),
            max_nan(of(&c, &drift)),
            "H",
            format!(
                "summation {:.1e} H; exact 0; {runs}",
                max_nan(of(&s, &drift))
            ),
        ),
    ]
}

/// "Does continuity density remove the free-surface tension finding?" Rule, stated before the
/// numbers: removed if (a) every run of a conservative form (all but the non-conservative
/// control; every kernel set, muller included, dimension and resolution) keeps its surface
/// intact and is neither unstable nor failed, and (b) the largest surface error of the
/// settled form-A and pressure-sum runs with continuity density is below the smallest with
/// summation density; partly removed if one of (a), (b) holds. One row for each condition,
/// then one for the outcome (the number of conditions met).
fn tension_rows(summation: &HydrostaticCheck, continuity: &HydrostaticCheck) -> [SummaryRow; 3] {
    let conservative = continuity
        .runs
        .iter()
        .filter(|r| r.case.form.conserves_momentum())
        .count();
    let broken: Vec<String> = continuity
        .runs
        .iter()
        .filter(|r| r.case.form.conserves_momentum())
        .filter(|r| !intact(r) || !matches!(r.outcome, Outcome::Settled | Outcome::Moving { .. }))
        .map(|r| {
            format!(
                "{} {}{}",
                run_name(r),
                r.outcome.as_str(),
                if intact(r) { "" } else { ", surface broken" }
            )
        })
        .collect();
    let surface_errors = |check: &HydrostaticCheck| -> Vec<f64> {
        check
            .runs
            .iter()
            .filter(|r| SURFACE_FORMS.contains(&r.case.form))
            .filter_map(|r| Some(settled(r)?.l2_surface))
            .collect()
    };
    let (c, s) = (surface_errors(continuity), surface_errors(summation));
    // NaN (condition b unmet) if either formulation has no settled run.
    let largest_over_smallest = if c.is_empty() || s.is_empty() {
        f64::NAN
    } else {
        max_nan(c.iter().copied()) / min_nan(s.iter().copied())
    };
    let (a, b) = (broken.is_empty(), largest_over_smallest < 1.0);
    let outcome = match (a, b) {
        (true, true) => "removed",
        (false, false) => "not removed",
        _ => "partly removed",
    };
    [
        finding(
            format!(
                "{CONTINUITY}free-surface rule (a): conservative-form runs (every kernel set, \
                 muller included) with the surface broken, unstable or failed"
            ),
            broken.len() as f64,
            format!(
                "of {conservative}; (a) holds at 0{}",
                if broken.is_empty() {
                    String::new()
                } else {
                    format!(": {}", listed(&broken, 120))
                }
            ),
        ),
        finding(
            format!(
                "{CONTINUITY}free-surface rule (b): largest continuity over smallest summation \
                 surface error, settled form-A and pressure-sum runs"
            ),
            largest_over_smallest,
            format!(
                "continuity {} ({} runs), summation {} ({} runs); (b) holds below 1",
                range(&c),
                c.len(),
                range(&s),
                s.len()
            ),
        ),
        finding(
            format!(
                "{CONTINUITY}does continuity density remove the free-surface tension finding? \
                 Conditions (a), (b) met"
            ),
            f64::from(u8::from(a) + u8::from(b)),
            format!(
                "**{outcome}** (both: removed, one: partly); the summation finding: muller thrown \
                 apart, forms A and pressure-sum 11 % to 45 % off near the surface"
            ),
        ),
    ]
}
