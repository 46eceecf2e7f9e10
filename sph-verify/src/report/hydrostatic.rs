//! The hydrostatic check's tables, plots and summary rows.

use super::{Report, ReportError, SummaryRow, Verdict, form_colour};
use crate::checks::hydrostatic::{
    Column, ColumnMetrics, ColumnRun, H_OVER_DX, HydrostaticCheck, Outcome, convergence_order,
};
use crate::plot::{Figure, Panel, Series};
use serde::Serialize;
use sph_core::PressureForm;
use sph_kernels::KernelSetName;
use std::fmt::Write as _;
use std::path::PathBuf;

const CHECK: &str = "hydrostatic";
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
    form: &'static str,
    kernel_set: KernelSetName,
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
    /// The gradient ratio a column settled on the lattice would hold, 1/(f mu).
    lattice_gradient_ratio: f64,
    surface_drift: f64,
    compression_ratio: f64,
    max_speed_ratio: f64,
    kinetic_ratio: f64,
    /// Why a run failed (empty otherwise).
    reason: String,
}

impl RunRow {
    fn new(run: &ColumnRun, column: &Column) -> Self {
        let m = run.metrics;
        let get = |f: fn(&ColumnMetrics) -> f64| m.as_ref().map_or(f64::NAN, f);
        Self {
            dim: run.case.dim,
            form: run.case.form.as_str(),
            kernel_set: run.case.kernel_set,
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
            max_speed_ratio: get(|m| m.max_speed_ratio),
            kinetic_ratio: get(|m| m.kinetic_ratio),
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
    form: &'static str,
    kernel_set: KernelSetName,
    region: &'static str,
    resolutions: String,
    errors: String,
    order: f64,
}

/// Writes `hydrostatic.csv`, `hydrostatic_profile.csv`, `hydrostatic_order.csv`, the plots
/// and the summary rows.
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
    ];
    for dim in [2, 3] {
        if let Some(resolution) = finest(check, dim) {
            files.extend(report.save_figure(
                &format!("hydrostatic_pressure_{dim}d"),
                &pressure_figure(check, dim, resolution),
            )?);
        }
    }
    files.extend(report.save_figure("hydrostatic_convergence", &convergence_figure(check))?);
    files.extend(report.save_figure("hydrostatic_density", &density_figure(check))?);
    files.push(report.update_summary(CHECK, &summary_rows(check))?);
    Ok(files)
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

/// The 2D resolutions, coarse to fine.
fn resolutions_2d(check: &HydrostaticCheck) -> Vec<usize> {
    let mut resolutions: Vec<usize> = check
        .runs
        .iter()
        .filter(|r| r.case.dim == 2)
        .map(|r| r.case.resolution)
        .collect();
    resolutions.sort_unstable();
    resolutions.dedup();
    resolutions
}

fn profile_rows(check: &HydrostaticCheck) -> impl Iterator<Item = ProfileRow> + '_ {
    let column = check.column;
    check.runs.iter().flat_map(move |run| {
        run.profile.iter().map(move |b| ProfileRow {
            dim: run.case.dim,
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

/// The (dx / H, error) points of one form, set and region over the 2D resolutions.
fn error_points(
    check: &HydrostaticCheck,
    form: PressureForm,
    kernel_set: KernelSetName,
    region: Region,
) -> Vec<(f64, f64)> {
    check
        .of(2, form, kernel_set)
        .filter_map(|r| {
            let m = r.metrics.as_ref()?;
            Some((1.0 / r.case.resolution as f64, region.error(m)))
        })
        .collect()
}

fn order_rows(check: &HydrostaticCheck) -> Vec<OrderRow> {
    let mut rows = Vec::new();
    for kernel_set in KernelSetName::ALL {
        for form in PressureForm::ALL {
            for region in Region::ALL {
                let points = error_points(check, form, kernel_set, region);
                let join = |f: &dyn Fn(&(f64, f64)) -> String| {
                    points.iter().map(f).collect::<Vec<_>>().join(" ")
                };
                rows.push(OrderRow {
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
    rows
}

/// Pressure against depth at `resolution`, one panel per kernel set, forms as series, with
/// the reference profile.
fn pressure_figure(check: &HydrostaticCheck, dim: usize, resolution: usize) -> Figure {
    let column = check.column;
    let scale = column.pressure_scale();
    let reference = Series {
        label: "exact (linear EOS)".into(),
        points: (0..=50)
            .map(|i| {
                let y = column.surface() * i as f64 / 50.0;
                (
                    (column.height - y) / column.height,
                    column.pressure(y) / scale,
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
                reference: None,
            }
        })
        .collect();
    Figure {
        title: format!(
            "Settled column, {dim}D, H/dx = {resolution}, h = {H_OVER_DX} dx: time-averaged pressure"
        ),
        panels,
        columns: 2,
    }
}

/// log10 of the 2D pressure error against log10 (H/dx): one row of panels per region, one
/// panel per kernel set, forms as series labelled with the fitted order.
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
                            .map(|(dx, e)| ((1.0 / dx).log10(), e.log10()))
                            .collect(),
                        colour: form_colour(form),
                    }
                })
                .collect();
            panels.push(Panel {
                title: format!("{kernel_set}, {}", region.as_str()),
                x_label: "log10(H/dx)".into(),
                y_label: "log10(rel. L2 pressure error)".into(),
                series,
                y_range: Some(-3.0..1.0),
                reference: None,
            });
        }
    }
    Figure {
        title: "Hydrostatic pressure error against resolution (2D; order fitted to ln e vs ln dx)"
            .into(),
        panels,
        columns: KernelSetName::ALL.len(),
    }
}

/// Mean density over rho0 against resolution (2D), one panel per kernel set.
fn density_figure(check: &HydrostaticCheck) -> Figure {
    let reference = check.column.mean_density_ratio();
    let panels = KernelSetName::ALL
        .iter()
        .map(|&kernel_set| Panel {
            title: format!("{kernel_set} (2D)"),
            x_label: "H/dx".into(),
            y_label: "mean rho / rho0".into(),
            series: PressureForm::ALL
                .iter()
                .map(|&form| Series {
                    label: form.to_string(),
                    points: check
                        .of(2, form, kernel_set)
                        .filter_map(|r| {
                            let m = r.metrics.as_ref()?;
                            Some((r.case.resolution as f64, m.mean_density_ratio))
                        })
                        .collect(),
                    colour: form_colour(form),
                })
                .collect(),
            y_range: Some(0.99..1.02),
            reference: Some((reference, format!("exact {reference:.4}"))),
        })
        .collect();
    Figure {
        title: "Mean density of the settled column (core particles, time-averaged)".into(),
        panels,
        columns: 2,
    }
}

fn summary_rows(check: &HydrostaticCheck) -> Vec<SummaryRow> {
    let row = |item, measured, criterion, verdict| {
        SummaryRow::new(CHECK, item, measured, criterion, verdict)
    };
    let mut rows = vec![row(
        "outcomes of all configurations (settled: mean kinetic energy < 1e-3 M g H)".into(),
        outcome_counts(check),
        "reported".into(),
        Verdict::Finding,
    )];
    let Some(resolution) = finest(check, 2) else {
        return rows;
    };
    let at = |form, kernel_set| {
        check
            .of(2, form, kernel_set)
            .find(|r| r.case.resolution == resolution)
            .and_then(|r| r.metrics.map(|m| (r, m)))
    };
    let compared = [
        PressureForm::DensityWeighted,
        PressureForm::MeanPressure,
        PressureForm::PressureSum,
    ];
    for region in Region::ALL {
        let mut measured = String::new();
        let mut wins = [0usize; 3];
        for kernel_set in KernelSetName::ALL {
            // The error of each compared form, if its run settled (only those are ranked).
            let errors: Vec<(String, Option<f64>)> = compared
                .iter()
                .map(|&f| match at(f, kernel_set) {
                    Some((run, m)) if run.outcome == Outcome::Settled => {
                        let e = region.error(&m);
                        (format!("{e:.3}"), Some(e).filter(|e| e.is_finite()))
                    }
                    Some((run, _)) => (run.outcome.as_str().to_owned(), None),
                    None => ("-".to_owned(), None),
                })
                .collect();
            let texts: Vec<&str> = errors.iter().map(|(t, _)| t.as_str()).collect();
            let _ = write!(measured, "{kernel_set}: {}; ", texts.join(" / "));
            if let Some(best) = (0..3)
                .filter_map(|i| errors[i].1.map(|e| (i, e)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            {
                wins[best.0] += 1;
            }
        }
        let verdict_text = compared
            .iter()
            .zip(wins)
            .filter(|(_, w)| *w > 0)
            .map(|(f, w)| format!("{f} best in {w}"))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = write!(measured, "{verdict_text} (of the settled runs)");
        rows.push(row(
            format!(
                "rel. L2 pressure error {}, 2D H/dx = {resolution} \
                 (density-weighted / mean-pressure / pressure-sum)",
                region.description()
            ),
            measured,
            "exact linear-EOS column; lower is better".into(),
            Verdict::Finding,
        ));
    }
    let mut measured = String::new();
    for kernel_set in KernelSetName::ALL {
        let (Some((ra, a)), Some((rb, b))) = (
            at(PressureForm::DensityWeighted, kernel_set),
            at(PressureForm::MeanPressure, kernel_set),
        ) else {
            continue;
        };
        if ra.outcome != Outcome::Settled || rb.outcome != Outcome::Settled {
            let _ = write!(
                measured,
                "{kernel_set}: not compared ({} / {}); ",
                rb.outcome.as_str(),
                ra.outcome.as_str()
            );
        } else {
            let _ = write!(
                measured,
                "{kernel_set}: gradient {:.2} vs {:.2}, mean rho/rho0 - 1 {:.4} vs {:.4} (x{:.2}), \
                 surface drop x{:.2} vs x{:.2}; ",
                b.gradient_ratio,
                a.gradient_ratio,
                b.mean_density_ratio - 1.0,
                a.mean_density_ratio - 1.0,
                (b.mean_density_ratio - 1.0) / (a.mean_density_ratio - 1.0),
                b.compression_ratio,
                a.compression_ratio,
            );
        }
    }
    rows.push(row(
        format!(
            "mean-pressure (with the 1/2) against density-weighted, 2D H/dx = {resolution}: \
             interior pressure gradient / exact, compression, surface drop / exact"
        ),
        measured.trim_end_matches("; ").to_owned(),
        format!(
            "exact: gradient 1, mean rho/rho0 - 1 = {:.4}, surface drop 1",
            check.column.mean_density_ratio() - 1.0
        ),
        Verdict::Finding,
    ));
    let predictions: Vec<String> = check
        .runs
        .iter()
        .filter(|r| r.outcome == Outcome::Settled && r.case.form != PressureForm::PressureSum)
        .filter(|r| r.case.dim == 3 || r.case.resolution == resolution)
        .filter_map(|r| {
            let m = r.metrics?;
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
    rows.push(row(
        format!(
            "interior pressure gradient / exact against the lattice prediction 1/(f mu) \
             (settled runs, 2D H/dx = {resolution} and 3D; pressure-sum as density-weighted)"
        ),
        predictions.join("; "),
        "mu: the pressure kernel's lattice gradient moment at h = 2 dx (Check 1); f = 1/2 for mean-pressure".into(),
        Verdict::Finding,
    ));
    for form in [PressureForm::DensityWeighted, PressureForm::PressureSum] {
        let orders: Vec<String> = KernelSetName::ALL
            .iter()
            .map(|&k| {
                let order = convergence_order(&error_points(check, form, k, Region::Interior));
                format!("{k} {order:.2}")
            })
            .collect();
        rows.push(row(
            format!(
                "{form}: fitted order of the interior pressure error, 2D H/dx = {:?}, h = {H_OVER_DX} dx",
                resolutions_2d(check)
            ),
            orders.join(", "),
            "h/dx fixed: no convergence expected from the kernel's lattice error".into(),
            Verdict::Finding,
        ));
    }
    rows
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
