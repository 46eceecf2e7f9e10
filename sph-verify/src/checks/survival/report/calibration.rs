//! Calibration: `survival_calibration.csv`, `survival_calibration_iterates.csv`, the bar
//! chart of the lattice mass's errors against the calibrated mass's, and the summary rows.

use super::{Metric, SettledFigures, grouped_text, pressure_scale, range_text};
use crate::checks::survival::calibration::{
    CalibrationOutcome, CalibrationRun, CalibrationStudy, SECTION, TOLERANCE,
};
use crate::checks::survival::{ESCAPE_LIMIT, SoundSpeed};
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel};
use crate::report::{Report, ReportError, SummaryRow, max_nan};
use serde::Serialize;
use sph_core::survival::calibration::Settled;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// One row of `survival_calibration.csv`.
#[derive(Debug, Serialize)]
struct CalibrationRow {
    kernel_set: KernelSetName,
    sound_speed_rule: &'static str,
    sound_speed: f64,
    tolerance: f64,
    outcome: &'static str,
    failure: String,
    iterations: usize,
    lattice_mass: f64,
    calibrated_mass: Option<f64>,
    calibrated_over_lattice: Option<f64>,
    lattice_density_error: Option<f64>,
    calibrated_density_error: Option<f64>,
    lattice_pressure_error: Option<f64>,
    calibrated_pressure_error: Option<f64>,
    lattice_mean_pressure_over_rho0_g_h: Option<f64>,
    calibrated_mean_pressure_over_rho0_g_h: Option<f64>,
    lattice_height_over_h: Option<f64>,
    calibrated_height_over_h: Option<f64>,
    lattice_escaped_fraction: Option<f64>,
    calibrated_escaped_fraction: Option<f64>,
    last_mass_over_lattice: Option<f64>,
    last_density_error: Option<f64>,
}

fn calibration_row(study: &CalibrationStudy, run: &CalibrationRun) -> CalibrationRow {
    let (lattice, calibrated, last) = (run.lattice(), run.calibrated(), run.iterates.last());
    let both = |f: fn(&Settled) -> f64| (lattice.map(f), calibrated.map(f));
    let (lattice_density_error, calibrated_density_error) = both(Settled::density_error);
    let (lattice_pressure_error, calibrated_pressure_error) = both(|s| s.pressure_error);
    let (lattice_mean_pressure, calibrated_mean_pressure) =
        both(|s| s.mean_pressure / pressure_scale(s));
    let (lattice_height, calibrated_height) = both(|s| s.settled_height / s.initial_height);
    let (lattice_escaped, calibrated_escaped) = both(|s| s.escaped_fraction);
    CalibrationRow {
        kernel_set: run.kernel_set,
        sound_speed_rule: run.sound_speed.as_str(),
        sound_speed: run.sound_speed.value(&study.column),
        tolerance: TOLERANCE,
        outcome: run.outcome.as_str(),
        failure: match &run.outcome {
            CalibrationOutcome::Failed(reason) => reason.clone(),
            _ => String::new(),
        },
        iterations: run.iterates.len(),
        lattice_mass: run.lattice_mass,
        calibrated_mass: calibrated.map(|s| s.mass),
        calibrated_over_lattice: calibrated.map(|s| s.mass / run.lattice_mass),
        lattice_density_error,
        calibrated_density_error,
        lattice_pressure_error,
        calibrated_pressure_error,
        lattice_mean_pressure_over_rho0_g_h: lattice_mean_pressure,
        calibrated_mean_pressure_over_rho0_g_h: calibrated_mean_pressure,
        lattice_height_over_h: lattice_height,
        calibrated_height_over_h: calibrated_height,
        lattice_escaped_fraction: lattice_escaped,
        calibrated_escaped_fraction: calibrated_escaped,
        last_mass_over_lattice: last.map(|s| s.mass / run.lattice_mass),
        last_density_error: last.map(Settled::density_error),
    }
}

/// The first columns of `survival_calibration_iterates.csv`, before the iterate's
/// [`SettledFigures`].
#[derive(Debug, Serialize)]
struct IterateRow {
    kernel_set: KernelSetName,
    sound_speed_rule: &'static str,
    iterate: usize,
    mass: f64,
    mass_over_lattice: f64,
    density_error: f64,
}

/// Writes `results/survival_calibration.csv`, `survival_calibration_iterates.csv`,
/// `plots/survival_calibration.{png,svg}` and the summary rows.
pub fn write_calibration(
    report: &Report,
    study: &CalibrationStudy,
) -> Result<Vec<PathBuf>, ReportError> {
    let iterates = study.runs.iter().flat_map(|run| {
        run.iterates.iter().enumerate().map(|(k, s)| {
            let row = IterateRow {
                kernel_set: run.kernel_set,
                sound_speed_rule: run.sound_speed.as_str(),
                iterate: k,
                mass: s.mass,
                mass_over_lattice: s.mass / run.lattice_mass,
                density_error: s.density_error(),
            };
            (row, SettledFigures::of_settled(s))
        })
    });
    let mut files = vec![
        report.write_csv(
            "survival_calibration.csv",
            study.runs.iter().map(|r| calibration_row(study, r)),
        )?,
        report.write_csv("survival_calibration_iterates.csv", iterates)?,
    ];
    files.extend(report.save_figure("survival_calibration", &figure(study))?);
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

/// Palette indices of the lattice mass's and the calibrated mass's bars.
const LATTICE: usize = 0;
const CALIBRATED: usize = 2;

/// Per sound speed, |density error| and pressure error of the lattice mass and the
/// calibrated mass, per kernel set (a cross where there is none).
fn figure(study: &CalibrationStudy) -> BarFigure {
    let metrics = [
        Metric::new("|rho_mean / rho0 - 1|", |s: &Settled| {
            s.density_error().abs()
        })
        .with_reference(TOLERANCE, format!("tolerance {TOLERANCE}")),
        Metric::new("pressure error / (rho0 g H)", |s: &Settled| {
            s.pressure_error
        }),
    ];
    let mut panels = Vec::new();
    for metric in &metrics {
        let label = metric.label;
        for speed in SoundSpeed::ALL {
            let groups = study
                .runs
                .iter()
                .filter(|r| r.sound_speed == speed)
                .map(|run| BarGroup {
                    label: run.kernel_set.to_string(),
                    bars: vec![
                        Some(Bar {
                            value: run.lattice().map(&metric.value),
                            colour: LATTICE,
                        }),
                        Some(Bar {
                            value: run.calibrated().map(&metric.value),
                            colour: CALIBRATED,
                        }),
                    ],
                })
                .collect();
            panels.push(BarPanel {
                title: format!("{label}, c = {}", speed.as_str()),
                x_label: "kernel set".into(),
                y_label: label.into(),
                groups,
                legend: vec![
                    ("lattice mass".into(), LATTICE),
                    ("calibrated mass".into(), CALIBRATED),
                ],
                missing_label: "none (failed, walls breached or not converged)".into(),
                reference: metric.reference.clone(),
            });
        }
    }
    BarFigure {
        title: format!(
            "Calibrated mass (secant on settling runs, tolerance {TOLERANCE}) against the lattice \
             mass, 1-litre column (H/dx = {})",
            study.column.resolution
        ),
        panels,
        columns: 3,
    }
}

/// The calibrations at one sound speed, grouped by how they ended, for a summary note:
/// "converged: cubic 1.000 m_lat (1 run); walls breached: poly6-only".
fn outcome_note(runs: &[&CalibrationRun]) -> String {
    grouped_text(
        runs.iter()
            .map(|run| match (&run.outcome, run.calibrated()) {
                (CalibrationOutcome::Converged, Some(s)) => (
                    "converged".to_owned(),
                    format!(
                        "{} {:.3} m_lat ({} run{})",
                        run.kernel_set,
                        s.mass / run.lattice_mass,
                        run.iterates.len(),
                        if run.iterates.len() == 1 { "" } else { "s" }
                    ),
                ),
                (CalibrationOutcome::Failed(reason), _) => {
                    (super::failure_kind(reason), run.kernel_set.to_string())
                }
                (other, _) => (other.as_str().to_owned(), run.kernel_set.to_string()),
            }),
    )
}

fn summary_rows(study: &CalibrationStudy) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = SoundSpeed::ALL
        .into_iter()
        .map(|speed| {
            let runs: Vec<&CalibrationRun> = study
                .runs
                .iter()
                .filter(|r| r.sound_speed == speed)
                .collect();
            let converged = runs.iter().filter(|r| r.calibrated().is_some()).count();
            SummaryRow::finding(
                SECTION,
                format!(
                    "calibrations converged to abs(rho_mean/rho0 - 1) <= {TOLERANCE} (of {} kernel \
                     sets), c = {} (secant from the lattice mass)",
                    runs.len(),
                    speed.as_str()
                ),
                converged as f64,
                "",
                outcome_note(&runs),
            )
        })
        .collect();
    rows.extend(claim_rows(study));
    rows
}

/// A calibrated run's interior time-mean pressure within this fraction of `rho0 g H`
/// fluctuates around zero (a fifth of the hydrostatic mean 0.5).
const NEAR_ZERO: f64 = 0.1;

/// The notes' cure: the calibrated mass brings the mean density to rho0 and p fluctuates
/// around zero. A calibration supports it if it converged and its interior mean pressure is
/// within [`NEAR_ZERO`] of zero; the claim holds if every calibration at the sound speeds
/// where the walls hold the lattice column (3 m/s and 10 sqrt(gH)) supports it, partly if
/// some do. Two rows: the calibrations that support it, and the largest interior mean
/// pressure at a calibrated mass.
fn claim_rows(study: &CalibrationStudy) -> [SummaryRow; 2] {
    let converged: Vec<&CalibrationRun> = study
        .runs
        .iter()
        .filter(|r| r.calibrated().is_some())
        .collect();
    let breached = study
        .runs
        .iter()
        .filter(|r| r.outcome == CalibrationOutcome::WallsBreached)
        .count();
    let mean_pressure = |s: &Settled| s.mean_pressure / pressure_scale(s);
    let supports = |run: &CalibrationRun| {
        run.calibrated()
            .is_some_and(|s| mean_pressure(s).abs() <= NEAR_ZERO)
    };
    let holding: Vec<&CalibrationRun> = study
        .runs
        .iter()
        .filter(|r| r.sound_speed != SoundSpeed::Notes)
        .collect();
    let supporting = holding.iter().filter(|run| supports(run)).count();
    let verdict = match supporting {
        0 => "not supported",
        n if n == holding.len() => "holds",
        _ => "partly",
    };
    let claim = "notes: lowering the mass to the calibrated one brings the mean density to rho0 \
                 and p fluctuates around zero";
    let pressures = converged
        .iter()
        .filter_map(|r| r.calibrated())
        .map(mean_pressure);
    [
        SummaryRow::finding(
            SECTION,
            format!(
                "{claim}: calibrations that support it (of {} at 3 m/s and 10 sqrt(gH))",
                holding.len()
            ),
            supporting as f64,
            "",
            format!(
                "{verdict} (holds if all do: converged, abs(mean p) <= {NEAR_ZERO} rho0 g H); {} of \
                 {} converged, {breached} stopped by more than {:.0} % of the fluid through the \
                 walls",
                converged.len(),
                study.runs.len(),
                100.0 * ESCAPE_LIMIT
            ),
        ),
        SummaryRow::finding(
            SECTION,
            format!("{claim}: largest abs(interior time-mean p) at a calibrated mass"),
            max_nan(pressures.clone().map(f64::abs)),
            "rho0 g H",
            format!(
                "{} over the {} converged calibrations; around zero if within {NEAR_ZERO}",
                range_text(pressures, 3),
                converged.len()
            ),
        ),
    ]
}
